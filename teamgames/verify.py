r"""The claims audit: every mathematical claim of the paper's Section 4.1 and Appendix A.2, checked.

Each :class:`Claim` records the paper's statement, its status -- ``"holds"``,
``"holds-conditionally"`` (with the exact condition; for conditions on the discount, the supremum
``gamma_bound``) or ``"fails"`` (with a counterexample) -- the finding (typos and imprecisions
included) and the evidence: the proofs of :mod:`teamgames.symbolic` and the numeric checks of
:func:`verify_report`.  :func:`claims_markdown` renders the registry as the documentation page
``docs/claims.md`` (``python -m teamgames.verify docs/claims.md`` rewrites it).

:func:`verify_report` is what ``teamgames verify`` prints: for given ``m, n, k`` (and optionally
``gamma``) it runs the symbolic proofs, builds the game, solves it with the correlated and the
decentralized solvers, compares every number with the closed forms and assesses every claim at these
parameters.  A claim found false is a finding; ``report["consistent"]`` is False only when the
toolkit's own numbers disagree with its proofs.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from fractions import Fraction
from typing import Any, Callable, Sequence

import numpy as np

from . import symbolic as sym
from .errors import GameValidationError

__all__ = [
    "Claim",
    "Assessment",
    "CLAIMS",
    "STATUSES",
    "PROPOSITIONS",
    "DEFAULT_GAMMA",
    "DEFAULT_GAMMA_GRID",
    "claims_for",
    "assess",
    "verify_report",
    "claims_markdown",
    "agreement_game",
    "repeated_agreement_game",
]

STATUSES = ("holds", "holds-conditionally", "fails")
PROPOSITIONS = ("prop1", "prop2", "prop3", "pou")
DEFAULT_GAMMA = Fraction(9, 10)
DEFAULT_GAMMA_GRID = (Fraction(1, 2), Fraction(9, 10))


@dataclass(frozen=True)
class Assessment:
    """A claim's status at given parameters."""

    claim: str
    status: str
    condition: str | None
    gamma_bound: float | None
    holds_at_gamma: bool | None = None

    def to_json(self) -> dict[str, Any]:
        return {"claim": self.claim, "status": self.status, "condition": self.condition,
                "gamma_bound": self.gamma_bound, "holds_at_gamma": self.holds_at_gamma}


Assessor = Callable[[int, int, int, Fraction | None], Assessment]


@dataclass(frozen=True)
class Claim:
    """One mathematical claim of the paper.

    Attributes
    ----------
    id
        A stable identifier, e.g. ``"prop1.strict-gap"``.
    group
        The ``teamgames verify`` subcommand that checks it (``prop1``, ``prop2``, ``prop3``, ``pou``).
    source
        Where the paper states it.
    statement
        The paper's claim (quoted or closely paraphrased).
    status, condition
        The general verdict over all admissible parameters (``m >= 1``, ``n >= 2``, ``k >= 1``,
        ``0 <= gamma < 1``) and its exact condition.
    finding
        What the audit found, typos and imprecisions included.
    evidence
        The proofs (:func:`teamgames.symbolic.general_proofs` names) and checks behind the verdict.
    assessor
        Computes the status at given ``(m, n, k, gamma)``.
    """

    id: str
    group: str
    source: str
    statement: str
    status: str
    condition: str | None
    finding: str
    evidence: tuple[str, ...]
    assessor: Assessor

    def assess(self, m: int, n: int, k: int, gamma: Fraction | None = None) -> Assessment:
        a = self.assessor(m, n, k, gamma)
        return Assessment(self.id, a.status, a.condition, a.gamma_bound, a.holds_at_gamma)


# ============================================================================ assessors
def _const(cid: str, status: str, condition: str | None = None) -> Assessor:
    def f(m: int, n: int, k: int, gamma: Fraction | None) -> Assessment:
        return Assessment(cid, status, condition, None, True if gamma is not None and status == "holds" else None)
    return f


def _gap_assessor(cid: str, k_of: Callable[[int], int]) -> Assessor:
    """``E_cor/E_dec > m^{n-2}`` in the k-chain: holds exactly for ``0 < gamma < gamma*_k``."""
    def f(m: int, n: int, k: int, gamma: Fraction | None) -> Assessment:
        kk = k_of(k)
        thr = sym.strict_gap_threshold(m, n, kk)
        at = None
        if gamma is not None:
            r = sym.chain_ratio(m, n, kk, gamma)
            at = r is not None and r > m ** (n - 2)
        if thr.empty:
            why = ("n = 2: a team of one has E_cor = E_dec" if n == 2 else
                   "m = 1: E_cor = E_dec = 1 - the ratio is 1" if m == 1 else
                   "k = 1: R <= m^(n-2) with equality only at gamma = 0")
            return Assessment(cid, "fails", f"never for m={m}, n={n}, k={kk} ({why})", None, at)
        return Assessment(cid, "holds-conditionally", thr.condition, thr.sup, at)
    return f


def _paper_bound_assessor(cid: str, k_of: Callable[[int], int]) -> Assessor:
    def f(m: int, n: int, k: int, gamma: Fraction | None) -> Assessment:
        kk = k_of(k)
        thr = sym.paper_bound_threshold(m, n, kk)
        at = None
        if gamma is not None:
            at = sym.paper_bound(m, n, kk, gamma) > m ** (n - 2)
        if thr.empty:
            return Assessment(cid, "fails", f"the bound never exceeds m^(n-2) for m={m}, n={n}, k={kk}",
                              None, at)
        return Assessment(cid, "holds-conditionally", thr.condition, thr.sup, at)
    return f


def _ratio_defined(cid: str, k_of: Callable[[int], int]) -> Assessor:
    def f(m: int, n: int, k: int, gamma: Fraction | None) -> Assessment:
        kk = k_of(k)
        at = None if gamma is None else (gamma > 0 or kk == 1)
        if kk == 1:
            return Assessment(cid, "holds", None, None, at)
        return Assessment(cid, "holds-conditionally", "0 < gamma < 1 (at gamma = 0 both values are 0)",
                          1.0, at)
    return f


def _edec_display(m: int, n: int, k: int, gamma: Fraction | None) -> Assessment:
    cid = "A2.prop1-edec"
    at = None
    if gamma is not None:
        at = sym.paper_edec_formula(m, n, gamma) == sym.chain_value(m, n, 2, gamma, equilibrium="decentralized")
    if m == 1:
        return Assessment(cid, "holds", "m = 1 (q = 1)", None, at)
    return Assessment(cid, "fails", "correct only at gamma = 0", 0.0, at)


def _prop1_exists(m: int, n: int, k: int, gamma: Fraction | None) -> Assessment:
    cid = "prop1.statement"
    if m >= 2 and n >= 3:
        return Assessment(cid, "holds", "m >= 2 and n >= 3 (the Proposition 1 game with "
                          f"{sym.strict_gap_threshold(m, n, 2).condition})", None, None)
    return Assessment(cid, "fails", "n = 2 (team of one: E_cor = E_dec in every game) or m = 1",
                      None, None)


def _m_at_least_2(cid: str, why: str) -> Assessor:
    def f(m: int, n: int, k: int, gamma: Fraction | None) -> Assessment:
        if m >= 2:
            return Assessment(cid, "holds", f"m >= 2 ({why})", None, None if gamma is None else True)
        return Assessment(cid, "fails", "m = 1: the only policy is deterministic", None,
                          None if gamma is None else False)
    return f


def _pou_bound(m: int, n: int, k: int, gamma: Fraction | None) -> Assessment:
    return Assessment("pou.bound", "holds-conditionally",
                      "nonnegative payoffs: v_cor <= m^(n-2) v_dec (prod m_i / max m_i for unequal counts); "
                      "fails for payoffs of both signs", None, None)


def _arbitrary(m: int, n: int, k: int, gamma: Fraction | None) -> Assessment:
    cid = "prop2.arbitrarily-larger"
    if m >= 2 and n >= 3:
        return Assessment(cid, "holds-conditionally", "m >= 2, n >= 3, fixed 0 < gamma < 1, as k -> infinity "
                          "(R > 1); for fixed k the ratio never exceeds m^(k(n-2))", 1.0,
                          None if gamma is None else gamma > 0)
    return Assessment(cid, "fails", "m = 1 or n = 2: the ratio is 1 for every k", None,
                      None if gamma is None else False)


def _ctde_suboptimal(m: int, n: int, k: int, gamma: Fraction | None) -> Assessment:
    cid = "sec4.1.ctde-suboptimal"
    at = None
    if gamma is not None:
        r = sym.chain_ratio(m, n, k, gamma)
        at = r is not None and r > 1
    if m >= 2 and n >= 3:
        return Assessment(cid, "holds-conditionally", "m >= 2, n >= 3 and 0 < gamma < 1 (or k = 1): "
                          "E_dec < E_cor in the chain games", 1.0, at)
    return Assessment(cid, "fails", "m = 1 or n = 2: E_dec = E_cor", None, at)


def _prop2_omega(m: int, n: int, k: int, gamma: Fraction | None) -> Assessment:
    return Assessment("prop2.statement", "holds-conditionally",
                      "read as Omega(m^(k(n-2))) as m -> infinity for fixed gamma in (0, 1), n, k: "
                      "(1-gamma)^k m^(k(n-2)) <= ratio <= m^(k(n-2)); not uniform in gamma (ratio -> 1 as "
                      "gamma -> 1)", 1.0, None if gamma is None else gamma > 0 or k == 1)


# ============================================================================ the registry
def _k2(k: int) -> int:
    return 2


def _kk(k: int) -> int:
    return k


_CLAIM_LIST: list[Claim] = [
    Claim("sec4.1.pou-bound", "pou", "Sec. 4.1 (citing Basilico et al. 2016)",
          "In normal-form team mini-max games the gap between correlated and decentralized equilibrium "
          "is at most O(m^(n-2)).",
          "holds-conditionally", "nonnegative payoffs (exactly: v_cor <= m^(n-2) v_dec)",
          "True with the explicit constant 1 for nonnegative payoffs (members 1..T-1 uniform, member T "
          "plays the marginal of x*). The ratio form needs v_dec > 0; with payoffs of both signs the "
          "inequality fails (agreement game shifted by -1/8, m=2, n=3: v_cor = 3/8 > 2 v_dec = 1/4). "
          "With unequal action counts the factor is prod m_i / max m_i.",
          ("pou", "random search of normal-form games (teamgames verify pou)"), _pou_bound),
    Claim("sec4.1.pou-tight", "pou", "Sec. 4.1", "And the bound is tight.", "holds", None,
          "The agreement game (payoff 1 iff all n agents play the same action) has v_cor = 1/m, "
          "v_dec = m^-(n-1): ratio exactly m^(n-2).",
          ("pou", "chain-optimality", "solvers on the agreement game"), _const("sec4.1.pou-tight", "holds")),
    Claim("sec4.1.repeated", "pou", "Sec. 4.1",
          "Since a repeated normal-form game is a special case of stochastic games, E_cor/E_dec can be at "
          "least m^(n-2) in stochastic games.", "holds", None,
          "Attained with equality by the repeated agreement game (one state, reward 1 on agreement, "
          "forever): values (1/m)/(1-gamma) and m^-(n-1)/(1-gamma) for every gamma.",
          ("chain-bellman", "exact evaluation of the repeated agreement game"),
          _const("sec4.1.repeated", "holds")),
    Claim("prop1.statement", "prop1", "Sec. 4.1, Proposition 1",
          "There exists a stochastic game with E_cor/E_dec > m^(n-2).", "holds-conditionally",
          "m >= 2 and n >= 3",
          "False for n = 2 (a team of one: E_cor = E_dec in every game, ratio 1 = m^0) and for m = 1. "
          "For m >= 2, n >= 3 the Proposition 1 game is a witness, but only for small enough gamma "
          "(prop1.game-gap).", ("ratio", "threshold"), _prop1_exists),
    Claim("prop1.game-gap", "prop1", "Sec. 4.1, Proposition 1 (its example game)",
          "The two-state game of Proposition 1 has E_cor/E_dec > m^(n-2).", "holds-conditionally",
          "0 < gamma < gamma*_2 = (m^(n-1) - c m)/(m^(n-1) - c m + c - 1), c = m^((n-2)/2); never when "
          "m = 1 or n = 2",
          "The paper asserts it for every gamma < 1; it fails for gamma >= gamma*_2 (e.g. m=2, n=3: "
          "gamma* = (8 - 2 sqrt 2)/7 = 0.7388; at gamma = 9/10 the ratio is 169/121 = 1.397 < 2) and at gamma = 0 "
          "(0/0).", ("ratio", "threshold", "exact rationals at gamma* -/+ 1e-12"),
          _gap_assessor("prop1.game-gap", _k2)),
    Claim("prop1.cor-policy", "prop1", "Sec. 4.1, proof of Proposition 1",
          "In each state the team's optimal correlated policy plays (1,..,1), .., (m,..,m) with probability "
          "1/m each (otherwise the adversary plays the under-weighted action).", "holds", None,
          "Proven by LP duality in every state: the team's x* and the adversary's uniform y* give equal "
          "stage values. It is the unique optimum in S_2 (and in S_1 when gamma > 0).",
          ("chain-optimality", "exact stage certificates", "exact worst-case value = adversary-uniform bound"),
          _const("prop1.cor-policy", "holds")),
    Claim("prop1.dec-policy", "prop1", "Sec. 4.1, proof of Proposition 1",
          "If the team plays in a decentralized way, each agent's optimal policy is uniform (1/m).",
          "holds", None,
          "Proven by AM-GM: min_b prod_i x_i(b) <= m^-(n-1), equality only for uniform play, plus "
          "monotonicity of the stage payoff in the agreement probability. Unique when gamma > 0 (at "
          "gamma = 0 every policy is optimal in S_1).",
          ("chain-optimality", "decentralized solver"), _const("prop1.dec-policy", "holds")),
    Claim("prop1.bound", "prop1", "Sec. 4.1, proof of Proposition 1",
          "E_cor/E_dec >= m^(2n-4)(1-r)^2.", "holds", None,
          "Typo: (1-r)^2 stands for (1-gamma)^2. With gamma it holds for all m, n and 0 < gamma < 1 "
          "(at gamma = 0 the ratio is 0/0).", ("ratio",), _const("prop1.bound", "holds")),
    Claim("prop1.proof-gap", "prop1", "Sec. 4.1 / A.2, proof of Proposition 1",
          "The bound m^(2n-4)(1-gamma)^2 proves E_cor/E_dec > m^(n-2).", "holds-conditionally",
          "gamma < 1 - m^(-(n-2)/2) (m >= 2, n >= 3)",
          "The proof is incomplete: the bound exceeds m^(n-2) only for gamma < 1 - m^(-(n-2)/2), a "
          "strictly smaller set than where the claim is true (0 < gamma < gamma*_2).",
          ("threshold",), _paper_bound_assessor("prop1.proof-gap", _k2)),
    Claim("A2.prop1-s2-value", "prop1", "App. A.2, Proposition 1",
          "From S_2 the expected reward is k = (1/m)/(1 - (1 - 1/m) gamma).", "holds", None,
          "Correct (the letter k is reused for a value; Proposition 2 uses k for the chain length).",
          ("paper-formulas", "chain-bellman"), _const("A2.prop1-s2-value", "holds")),
    Claim("A2.prop1-ecor", "prop1", "App. A.2, Proposition 1",
          "E_cor = gamma k / (m (1 - (1 - 1/m) gamma)).", "holds", None,
          "Correct: E_cor = gamma m^-2 / (1 - (1 - 1/m) gamma)^2.", ("paper-formulas", "solvers"),
          _const("A2.prop1-ecor", "holds")),
    Claim("A2.prop1-edec", "prop1", "App. A.2, Proposition 1",
          "E_dec = (1/(1 - (1 - m^-(n-1)) gamma)) gamma m^-(n-1) / m^(n-1).", "fails",
          "correct only at gamma = 0 or m = 1",
          "A factor 1/(1 - (1 - q) gamma) is missing (the analogue of k): E_dec = gamma q^2 / "
          "(1 - (1-q) gamma)^2, q = m^-(n-1). Counterexample m=2, n=3, gamma=1/2: displayed 1/20, true "
          "2/25. The displayed ratio uses the correct value.", ("paper-formulas", "solvers"),
          _edec_display),
    Claim("A2.prop1-ratio", "prop1", "App. A.2, Proposition 1",
          "E_cor/E_dec = ((m^(n-1)(1-gamma) + gamma)/(m(1-gamma) + gamma))^2.", "holds-conditionally",
          "0 < gamma < 1 (at gamma = 0 both values are 0)", "Correct for gamma > 0.",
          ("ratio", "paper-formulas", "solvers"), _ratio_defined("A2.prop1-ratio", _k2)),
    Claim("A2.prop1-ratio-step", "prop1", "App. A.2, Proposition 1",
          "((m^(n-1)(1-gamma)+gamma)/(m(1-gamma)+gamma))^2 >= (m^(n-1)(1-gamma)/(m(1-gamma)+m gamma))^2 "
          "= m^(2n-4)(1-gamma)^2.", "holds", None,
          "Correct (numerator decreased, denominator increased; strict for gamma > 0, m >= 2).",
          ("ratio", "paper-formulas"), _const("A2.prop1-ratio-step", "holds")),
    Claim("prop2.statement", "prop2", "Sec. 4.1, Proposition 2",
          "For every fixed k there is a stochastic game with E_cor/E_dec >= O(m^(k(n-2))).",
          "holds-conditionally",
          "read as Omega(m^(k(n-2))) for fixed gamma in (0,1), n, k as m -> infinity",
          "Imprecise: '>= O(.)' is vacuous (0 is O(anything)); the intended lower bound is Omega. For "
          "fixed gamma the k-chain gives Theta(m^(k(n-2))): (1-gamma)^k m^(k(n-2)) <= R^k <= m^(k(n-2)). "
          "Not uniform in gamma: for fixed m the ratio tends to 1 as gamma -> 1.",
          ("ratio",), _prop2_omega),
    Claim("prop2.bound", "prop2", "App. A.2, Proposition 2",
          "E_cor,k/E_dec,k >= m^(k(n-2))(1-gamma)^k.", "holds", None,
          "True for every k >= 1 and 0 < gamma < 1; the paper's induction starts at k = 2 (from "
          "Proposition 1), so k = 1 is not covered by it (but holds: R >= m^(n-2)(1-gamma)).",
          ("ratio", "solvers"), _const("prop2.bound", "holds")),
    Claim("prop2.recursion", "prop2", "App. A.2, Proposition 2",
          "E_cor,i+1 = gamma E_cor,i / (m(1 - (1-1/m) gamma)) and E_dec,i+1 = gamma E_dec,i / "
          "(m^(n-1)(1 - (1 - m^-(n-1)) gamma)); the ratio grows by the factor R.", "holds", None,
          "Correct (E_cor,i is the value of the i-state chain, entered at its first state).",
          ("paper-formulas", "chain-bellman"), _const("prop2.recursion", "holds")),
    Claim("prop2.game-gap", "prop2", "Sec. 4.1, Proposition 2 (the k-state chain)",
          "The k-state chain has E_cor/E_dec > m^(n-2) (a gap larger than in normal-form games).",
          "holds-conditionally",
          "0 < gamma < gamma*_k = (m^(n-1) - c m)/(m^(n-1) - c m + c - 1), c = m^((n-2)/k), k >= 2, "
          "m >= 2, n >= 3; gamma*_k increases to 1 with k", "Exact set of discounts derived.",
          ("threshold", "exact rationals at gamma* -/+ 1e-12"), _gap_assessor("prop2.game-gap", _kk)),
    Claim("prop2.arbitrarily-larger", "prop2", "Sec. 4.1 (before Proposition 2)",
          "The gap in stochastic team mini-max games can be arbitrarily larger than in normal-form games.",
          "holds-conditionally", "m >= 2, n >= 3, fixed 0 < gamma < 1, letting k grow",
          "R > 1 so R^k is unbounded in k; but for fixed k the ratio is at most m^(k(n-2)), and all "
          "values tend to 0 as k grows.", ("ratio",), _arbitrary),
    Claim("prop3.statement", "prop3", "Sec. 4.2, Proposition 3",
          "If all agents receive a global continuous random variable z, there exist deterministic "
          "mu_i(s, z), i in {1..n}, equivalent to the team's optimal correlated policy pi*(a_1..a_n|s).",
          "holds-conditionally",
          "z hidden from the adversary, drawn afresh each step independently of the past, atomless; "
          "mu_i for the team members i = 1..n-1 only",
          "Imprecise: i ranges over the n agents and pi*(a_1..a_n|s) includes the adversary's action; "
          "the team has n-1 members and m^(n-1) joint actions (the derivation's m^n). If the adversary "
          "observes z the equivalence fails: the value collapses to the pure max-min value (0 in the "
          "Proposition 1 game).",
          ("signal", "exact interval construction", "observed-signal value"),
          _const("prop3.statement", "holds-conditionally", "z hidden from the adversary, fresh each step, "
                 "atomless; team members only")),
    Claim("prop3.partition", "prop3", "App. A.2, Proposition 3",
          "The support of z can be divided into m^n disjoint subsets Z_k with P(z in Z_k) = p_k.",
          "holds", None,
          "True for any atomless z (quantile intervals; m^(n-1) subsets suffice, one per team joint "
          "action); false for a z with atoms or finitely many values (see the finite-signal analysis).",
          ("signal",), _const("prop3.partition", "holds")),
    Claim("sec4.2.uniform-z", "prop3", "Sec. 4.2",
          "With z ~ U[0,1] and action c on [(c-1)/m, c/m), the overall policy is the optimal correlated "
          "policy of the Proposition 1 game.", "holds", None,
          "Exact: the induced joint distribution equals x* and its worst-case value equals E_cor. m "
          "equally likely levels suffice (x* has denominators m).",
          ("signal", "exact interval construction"), _const("sec4.2.uniform-z", "holds")),
    Claim("sec4.2.stochastic", "prop3", "Sec. 4.2",
          "The optimal correlated policy in the example of Proposition 1 must be stochastic.",
          "holds-conditionally", "m >= 2",
          "Every deterministic team policy is held to value 0 by an adversary that avoids agreement "
          "(< E_cor when gamma > 0; in S_2 for every gamma). Trivially false for m = 1.",
          ("pure max-min value = 0",), _m_at_least_2("sec4.2.stochastic", "deterministic policies get 0")),
    Claim("sec4.2.seed", "prop3", "Sec. 4.2",
          "Agents only need to share a random number generator and a seed before the game.",
          "holds-conditionally", "the seed (hence z) stays hidden from the adversary",
          "An adversary that knows the seed observes z and sees every pure joint action in advance: the "
          "team's value falls to the pure max-min value (0 in the Proposition 1 and 2 games).",
          ("observed-signal value", "pure max-min value"),
          _const("sec4.2.seed", "holds-conditionally", "z hidden from the adversary")),
    Claim("sec4.1.ctde-suboptimal", "prop2", "Sec. 4.1 (after Proposition 2)",
          "In robust MARL settings CTDE (decentralized) algorithms may no longer achieve optimal "
          "performance.", "holds-conditionally", "m >= 2, n >= 3, 0 < gamma < 1",
          "E_dec < E_cor strictly in the chain games exactly when m >= 2, n >= 3 and gamma > 0 (ratio "
          "R^k > 1); for a team of one (n = 2) decentralized play loses nothing.",
          ("ratio", "solvers"), _ctde_suboptimal),
    Claim("sec4.1.terminology", "prop1", "Sec. 4.1 (definitions)",
          "'Correlated equilibrium' is the equilibrium of the optimal correlated team policy; "
          "'decentralized equilibrium' that of the optimal decentralized policy.", "holds", None,
          "Imprecise name: this is the team's max-min value with a correlation device (TMECor; the team "
          "acting as one player), not Aumann's correlated equilibrium (no incentive constraints); the "
          "values are max-min values of the team committing first, which is how they are computed here. "
          "E_dec is the value over stationary Markov product policies, the paper's CTDE policies.",
          ("definition",), _const("sec4.1.terminology", "holds")),
    Claim("sec4.2.deterministic", "pou", "Sec. 4.2 (citing Puterman 2014)",
          "In an MDP or a fully observable fully cooperative correlated multi-agent MDP there is an "
          "optimal deterministic policy.", "holds", None,
          "True (an adversary with one action): the pure max-min value equals E_cor; with an adversary it "
          "fails (sec4.2.stochastic).", ("pure max-min value = E_cor on cooperative random games",),
          _const("sec4.2.deterministic", "holds")),
    Claim("sec4.1.cooperative", "pou", "Sec. 4.1 (citing Lauer & Riedmiller 2000)",
          "Decentralized executed policies achieve optimal performance in fully observable fully "
          "cooperative problems.", "holds", None,
          "In this model: with an adversary of one action E_dec = E_cor, since a deterministic optimal "
          "joint action is a product policy.", ("solvers on random games with one adversary action",),
          _const("sec4.1.cooperative", "holds")),
]

CLAIMS: tuple[Claim, ...] = tuple(_CLAIM_LIST)


def claims_for(group: str) -> tuple[Claim, ...]:
    """The claims ``teamgames verify GROUP`` checks (``"all"``: every claim)."""
    if group == "all":
        return CLAIMS
    if group not in PROPOSITIONS:
        raise GameValidationError(f"proposition: {group!r} is not one of {', '.join(PROPOSITIONS)}, all")
    return tuple(c for c in CLAIMS if c.group == group)


def assess(group: str, m: int, n: int, k: int, gamma: Fraction | None = None) -> list[Assessment]:
    """Every claim of ``group`` assessed at ``(m, n, k, gamma)``."""
    return [c.assess(m, n, k, gamma) for c in claims_for(group)]


# ============================================================================ games
def agreement_game(m: int, n: int, *, shift: Fraction = Fraction(0)) -> Any:
    """The normal-form agreement game: payoff ``1 - shift`` iff all ``n`` agents agree, else ``-shift``."""
    from .families import normal_form

    pay = np.full((m,) * n, Fraction(0) - shift, dtype=object)
    for c in range(m):
        pay[(c,) * n] = Fraction(1) - shift
    return normal_form(pay, name=f"agreement-m{m}-n{n}")


def repeated_agreement_game(m: int, n: int, gamma: Fraction) -> Any:
    """One state, reward 1 on agreement, the game always continues: a repeated normal-form game."""
    from .game import TeamGame

    rew = np.full((1,) + (m,) * n, Fraction(0), dtype=object)
    for c in range(m):
        rew[(0,) + (c,) * n] = Fraction(1)
    trans = np.full((1,) + (m,) * n + (1,), Fraction(1), dtype=object)
    return TeamGame.from_arrays(reward=rew, transition=trans, discount=gamma, initial=0,
                                name=f"repeated-agreement-m{m}-n{n}")


def _diag_policy(game: Any, m: int, n: int) -> Any:
    from .policy import JointPolicy

    x = np.full((game.n_states, game.n_joint), Fraction(0), dtype=object)
    for c in range(m):
        x[:, int(np.ravel_multi_index([c] * (n - 1), [m] * (n - 1)))] = Fraction(1, m)
    return JointPolicy.from_array(x, game.team_actions)


def _uniform_adversary(game: Any) -> Any:
    from .policy import AdversaryPolicy

    B = game.adversary_actions
    return AdversaryPolicy.from_array([[Fraction(1, B)] * B for _ in range(game.n_states)])


# ============================================================================ checks
@dataclass
class _Checks:
    items: list[dict[str, Any]]

    def add(self, name: str, ok: bool, detail: str = "", **data: Any) -> bool:
        self.items.append({"check": name, "ok": bool(ok), "detail": detail, **data})
        return bool(ok)

    @property
    def ok(self) -> bool:
        return all(c["ok"] for c in self.items)


def _fstr(x: Fraction | None) -> str | None:
    if x is None:
        return None
    return str(x.numerator) if x.denominator == 1 else f"{x.numerator}/{x.denominator}"


def _solve_dec(game: Any, time_limit: float) -> Any:
    """The decentralized solver with a time budget (None if the solver is not available)."""
    from .decentralized import solve_decentralized

    return solve_decentralized(game, time_limit=time_limit)


def _stage_certificate(game: Any, values: Sequence[Fraction], team: Any, adv: Any) -> bool:
    """Exact LP-duality certificate in every state: ``min_b x.Q(.,b) = V(s) = max_j Q(j,.).y``."""
    from .signal import exact_q_values

    Q = exact_q_values(game, values)
    x = team.joint(exact=True)
    y = adv.exact_probs
    for s in range(game.n_states):
        guar = min(sum((x[s, j] * Q[s, j, b] for j in range(game.n_joint)), Fraction(0))
                   for b in range(game.adversary_actions))
        conc = max(sum((y[s, b] * Q[s, j, b] for b in range(game.adversary_actions)), Fraction(0))
                   for j in range(game.n_joint))
        if not (guar == values[s] == conc):
            return False
    return True


def _chain_numerics(m: int, n: int, k: int, gamma: Fraction, checks: _Checks, *,
                    dec_time: float) -> dict[str, Any]:
    """Build the k-chain at ``gamma``, check the closed forms exactly and against both solvers."""
    from .correlated import solve_correlated
    from .evaluate import team_best_response_value, worst_case_value
    from .families import chain
    from .policy import uniform_product_policy

    game = chain(m, n, k, gamma)
    e_cor = sym.chain_value(m, n, k, gamma, equilibrium="correlated")
    e_dec = sym.chain_value(m, n, k, gamma, equilibrium="decentralized")
    v_cor = sym.chain_values(m, n, k, gamma, equilibrium="correlated")
    tag = f"gamma={_fstr(gamma)}"
    x_star, y_star = _diag_policy(game, m, n), _uniform_adversary(game)
    lo = worst_case_value(game, x_star, exact=True)
    checks.add(f"{tag}: exact worst-case value of the uniform-agreement policy = closed-form E_cor",
               lo.exact == e_cor, f"{_fstr(lo.exact)} vs {_fstr(e_cor)}")
    up = team_best_response_value(game, y_star, exact=True)
    checks.add(f"{tag}: exact team best response to the uniform adversary = closed-form E_cor (upper bound)",
               up.exact == e_cor, f"{_fstr(up.exact)} vs {_fstr(e_cor)}")
    checks.add(f"{tag}: exact LP-duality stage certificate in every state at the closed-form values",
               _stage_certificate(game, v_cor, x_star, y_star))
    wd = worst_case_value(game, uniform_product_policy(game), exact=True)
    checks.add(f"{tag}: exact worst-case value of uniform independent play = closed-form E_dec",
               wd.exact == e_dec, f"{_fstr(wd.exact)} vs {_fstr(e_dec)}")
    t0 = time.perf_counter()
    rc = solve_correlated(game, exact=True)
    t_cor = time.perf_counter() - t0
    tol = 1e-9 * max(1.0, abs(float(e_cor)))
    checks.add(f"{tag}: correlated solver's certified interval contains E_cor",
               rc.lower - tol <= float(e_cor) <= rc.upper + tol, f"[{rc.lower:.12g}, {rc.upper:.12g}]")
    if rc.exact is not None:
        checks.add(f"{tag}: correlated solver's exact value = closed form", rc.exact == e_cor,
                   f"{_fstr(rc.exact)}")
    out: dict[str, Any] = {
        "gamma": float(gamma), "gamma_exact": _fstr(gamma),
        "e_cor": float(e_cor), "e_cor_exact": _fstr(e_cor),
        "e_dec": float(e_dec), "e_dec_exact": _fstr(e_dec),
        "correlated_solver": {"lower": rc.lower, "upper": rc.upper, "status": rc.status,
                              "exact": _fstr(rc.exact), "seconds": t_cor},
    }
    try:
        t0 = time.perf_counter()
        rd = _solve_dec(game, dec_time)
        t_dec = time.perf_counter() - t0
    except ImportError:
        rd = None
    if rd is None:
        checks.add(f"{tag}: decentralized solver available", False, "teamgames.decentralized.solve_decentralized missing")
    else:
        tol_d = 1e-7 * max(1.0, abs(float(e_dec)))
        # E_dec <= E_cor: the correlated certificate caps the decentralized upper bound (a solver
        # stopped by its time limit may not have one yet)
        dec_up = float(rd.upper) if math.isfinite(float(rd.upper)) else math.inf
        up_eff = min(dec_up, float(rc.upper))
        checks.add(f"{tag}: decentralized solver's certified interval (capped by E_cor's) contains E_dec",
                   float(rd.lower) - tol_d <= float(e_dec) <= up_eff + tol_d,
                   f"[{float(rd.lower):.12g}, {up_eff:.12g}] ({rd.status})")
        out["decentralized_solver"] = {"lower": float(rd.lower),
                                       "upper": dec_up if math.isfinite(dec_up) else None,
                                       "upper_with_correlated_cap": up_eff, "status": rd.status,
                                       "seconds": t_dec}
    r = sym.chain_ratio(m, n, k, gamma)
    out["ratio"] = None if r is None else float(r)
    out["ratio_exact"] = _fstr(r)
    if r is not None:
        checks.add(f"{tag}: ratio = R^k exactly", r == sym.ratio_factor(m, n, gamma) ** k)
        checks.add(f"{tag}: m^(k(n-2))(1-gamma)^k <= ratio <= m^(k(n-2))",
                   sym.paper_bound(m, n, k, gamma) <= r <= m ** (k * (n - 2)))
    return out


def _proofs_section(names: Sequence[str], checks: _Checks) -> list[dict[str, Any]]:
    proofs = sym.general_proofs(names=tuple(names))
    for nm, p in proofs.items():
        checks.add(f"symbolic proof '{nm}' (all parameters)", p.ok)
    return [p.to_json() for p in proofs.values()]


def _grid(gamma: Fraction | None) -> tuple[Fraction, ...]:
    return (gamma,) if gamma is not None else DEFAULT_GAMMA_GRID


def _chain_report(group: str, m: int, n: int, k: int, gamma: Fraction | None, checks: _Checks, *,
                  dec_time: float) -> dict[str, Any]:
    kk = 2 if group == "prop1" else k
    proofs = _proofs_section(("chain-bellman", "chain-optimality", "ratio", "threshold", "paper-formulas"),
                             checks)
    step = sym.specialized_threshold_check(m, n, kk)
    checks.add(step.statement, step.ok, step.detail)
    g0 = gamma if gamma is not None else DEFAULT_GAMMA
    grid = _grid(gamma)
    # the decentralized budget is shared in order: time a solve leaves unused passes to the next
    # ones (stages of one chain at another gamma are affine images of each other and are answered
    # from the solver's certificate store, so later solves are usually quick)
    per_gamma = []
    deadline = time.perf_counter() + dec_time
    for i, g in enumerate(grid):
        share = max(0.05, (deadline - time.perf_counter()) / (len(grid) - i))
        per_gamma.append(_chain_numerics(m, n, kk, g, checks, dec_time=share))
    thr = sym.strict_gap_threshold(m, n, kk)
    pb = sym.paper_bound_threshold(m, n, kk)
    r = sym.chain_ratio(m, n, kk, g0)
    e_cor = sym.chain_value(m, n, kk, g0)
    e_dec = sym.chain_value(m, n, kk, g0, equilibrium="decentralized")
    return {
        "game": f"chain-m{m}-n{n}-k{kk}",
        "closed_forms": {
            "E_cor": "gamma^(k-1) m^-k / (1 - (1 - 1/m) gamma)^k",
            "E_dec": "gamma^(k-1) m^(-k(n-1)) / (1 - (1 - m^-(n-1)) gamma)^k",
            "ratio": "R^k, R = (m^(n-1)(1-gamma) + gamma)/(m(1-gamma) + gamma)",
            "strict_gap_set": thr.condition, "strict_gap_sup": thr.sup,
            "paper_bound_proves_gap_set": pb.condition, "paper_bound_proves_gap_sup": pb.sup,
        },
        "e_cor": float(e_cor), "e_cor_exact": _fstr(e_cor),
        "e_dec": float(e_dec), "e_dec_exact": _fstr(e_dec),
        "ratio": None if r is None else float(r), "ratio_exact": _fstr(r),
        "paper_bound": float(sym.paper_bound(m, n, kk, g0)),
        "numerics": per_gamma,
        "proofs": proofs,
    }


def _prop3_report(m: int, n: int, k: int, gamma: Fraction | None, checks: _Checks, *,
                  seed: int, samples: int) -> dict[str, Any]:
    from .correlated import solve_correlated
    from .evaluate import worst_case_value
    from .exact import rationalize_policy_array
    from .families import chain
    from .policy import JointPolicy
    from .signal import (
        best_signal_value,
        chain_signal_policy,
        finite_signal_report,
        interval_signal_policy,
        observed_signal_value,
        pure_maxmin_value,
    )

    proofs = _proofs_section(("signal",), checks)
    g0 = gamma if gamma is not None else DEFAULT_GAMMA
    game = chain(m, n, k, g0)
    e_cor = sym.chain_value(m, n, k, g0)
    x_star = _diag_policy(game, m, n)
    sig = interval_signal_policy(x_star)
    same = bool((sig.policy.joint(exact=True) == x_star.joint(exact=True)).all())
    checks.add("chain: the interval signal policy's joint distribution equals x* exactly", same,
               f"{sig.policy.n_levels} levels, breakpoints {[_fstr(b) for b in sig.breakpoints]}")
    wv = worst_case_value(game, sig.policy, exact=True)
    checks.add("chain: its exact worst-case value equals E_cor", wv.exact == e_cor,
               f"{_fstr(wv.exact)} vs {_fstr(e_cor)}")
    # Sec. 4.2's explicit mu: action c on [(c-1)/m, c/m)
    ok_mu = all(sig.mu(0, Fraction(2 * c + 1, 2 * m)) == (c,) * (n - 1) for c in range(m))
    checks.add("Sec. 4.2: mu_i(s, z) = c on [c/m, (c+1)/m) (0-based) is the constructed policy", ok_mu)
    finite = []
    for K in sorted({1, max(1, m - 1), m, m + 1, 2 * m, 2 * m + 1}):
        a_k = sym.signal_agreement_probability(m, K)
        best = sym.chain_value(m, n, k, g0, agreement=a_k)
        got = worst_case_value(game, chain_signal_policy(m, n, k, K), exact=True).exact
        checks.add(f"chain, K={K} levels: the floor(K/m)/K policy's exact value = closed form", got == best,
                   f"{_fstr(got)}")
        if math.comb(K + game.n_joint - 1, game.n_joint - 1) <= 5000:
            bs = best_signal_value(game, K)
            checks.add(f"chain, K={K} levels: the best K-level value (exact enumeration and improvement "
                       f"check) = closed form", bs.proven and bs.exact == best, f"{_fstr(bs.exact)}")
        rep = finite_signal_report(game, x_star, [float(v) for v in sym.chain_values(m, n, k, g0)], K)
        checks.add(f"chain, K={K}: rounding loss within the certified bound", rep.bound_holds,
                   f"loss {float(e_cor) - rep.value:.6g} <= {rep.loss_bound:.6g}")
        finite.append({"levels": K, "best_value": float(best), "best_value_exact": _fstr(best),
                       "rounding": rep.to_json()})
    pm = pure_maxmin_value(game)
    obs, obs_exact = observed_signal_value(game, sig.policy)
    checks.add("adversary observing z: pure max-min value of the chain is 0 (m >= 2) / E_cor (m = 1)",
               pm.exact == (0 if m >= 2 else e_cor), f"{_fstr(pm.exact)}")
    checks.add("adversary observing z: the interval policy's observed-signal value <= pure max-min value",
               obs_exact is not None and pm.exact is not None and obs_exact <= pm.exact, f"{_fstr(obs_exact)}")
    # random rational games: the construction from the solver's policy
    from .game import TeamGame

    rng = np.random.default_rng(seed)
    rand = []
    for i in range(samples):
        S, t = 3, (2, 2)
        rew = np.vectorize(lambda v: Fraction(int(v), 8), otypes=[object])(rng.integers(0, 9, size=(S, *t, 2)))
        tr = rng.integers(0, 4, size=(S, *t, 2, S)).astype(object)
        tot = tr.sum(axis=-1, keepdims=True) + 1  # leave some mass to end the game
        tr = np.vectorize(Fraction, otypes=[object])(tr) / tot
        g = TeamGame.from_arrays(reward=rew, transition=tr, discount=g0, initial=0, name=f"random-{i}")
        rc = solve_correlated(g)
        # the solver's policy, rounded to an exact distribution: Proposition 3 must reproduce it exactly
        x_rat = JointPolicy.from_array(rationalize_policy_array(rc.team_policy.joint()), g.team_actions)
        sg = interval_signal_policy(x_rat)
        eq = bool((sg.policy.joint(exact=True) == x_rat.joint(exact=True)).all())
        wj = worst_case_value(g, x_rat, exact=True)
        wv = worst_case_value(g, sg.policy, exact=True)
        slack = rc.upper - rc.lower + 1e-6
        checks.add(f"random game {i}: the interval signal reproduces the solver's policy exactly, with the "
                   f"same exact worst-case value, within the certified interval of E_cor",
                   eq and wv.exact == wj.exact and rc.lower - slack <= wv.value <= rc.upper + 1e-9,
                   f"{wv.value:.12g} in [{rc.lower:.12g}, {rc.upper:.12g}]")
        reps = {}
        for K in (1, 2, 3, 5, 8):
            rep = finite_signal_report(g, x_rat, wj.values, K, e_cor=float(wj.value))
            checks.add(f"random game {i}, K={K}: rounding loss within the certified bound", rep.bound_holds,
                       f"loss {rep.e_cor - rep.value:.6g} <= {rep.loss_bound:.6g}")
            reps[K] = rep
        rep = reps[3]
        best_k: dict[int, float] = {}
        for K in (1, 2, 3):
            bs = best_signal_value(g, K)
            checks.add(f"random game {i}, K={K}: rounding value <= best K-level value <= E_cor, and best >= "
                       f"E_cor - loss bound", bs.proven and reps[K].value - 1e-12 <= bs.value <= rc.upper + 1e-9
                       and bs.value >= rc.lower - reps[K].loss_bound - 1e-9,
                       f"best {bs.value:.8g}, rounded {reps[K].value:.8g}, E_cor {rc.value:.8g}")
            best_k[K] = bs.value
        pmr = pure_maxmin_value(g)
        ob, obx = observed_signal_value(g, sg.policy)
        checks.add(f"random game {i}: observed-signal value <= pure max-min value <= E_cor",
                   obx is not None and pmr.exact is not None and obx <= pmr.exact
                   and float(pmr.exact) <= rc.upper + 1e-9)
        rand.append({"game": g.name, "e_cor": rc.value, "levels": sg.policy.n_levels,
                     "k3_value": rep.value, "k3_loss_bound": rep.loss_bound, "pure_maxmin": pmr.value,
                     "observed_signal_value": ob,
                     "finite": {K: {"rounded_value": r.value, "loss_bound": r.loss_bound,
                                    "best_value": best_k.get(K)} for K, r in reps.items()}})
    ratio = sym.chain_ratio(m, n, k, g0)
    return {
        "game": f"chain-m{m}-n{n}-k{k}",
        "e_cor": float(e_cor), "e_cor_exact": _fstr(e_cor),
        "e_dec": float(sym.chain_value(m, n, k, g0, equilibrium="decentralized")),
        "e_dec_exact": _fstr(sym.chain_value(m, n, k, g0, equilibrium="decentralized")),
        "ratio": None if ratio is None else float(ratio),
        "ratio_exact": _fstr(ratio),
        "signal": {"levels": sig.policy.n_levels, "breakpoints": [_fstr(b) for b in sig.breakpoints]},
        "finite_signal": finite,
        "finite_signal_bound": "TV_s <= floor(J_s/2)/K; loss <= max_s TV_s span_s(Q*) / (1-gamma) "
                               "<= floor(J/2)/(K (1-gamma)^2) for rewards in [0,1]; 0 when K x* is integral",
        "observed_signal": {"pure_maxmin": pm.value, "pure_maxmin_exact": _fstr(pm.exact),
                            "interval_policy_value": obs},
        "random_games": rand,
        "proofs": proofs,
    }


def _pou_report(m: int, n: int, checks: _Checks, *, seed: int, samples: int, dec_time: float
                ) -> dict[str, Any]:
    from .correlated import solve_stage_correlated
    from .decentralized import solve_stage_decentralized

    proofs = _proofs_section(("pou",), checks)
    t = n - 1
    factor = sym.pou_factor([m] * t)
    g = agreement_game(m, n)
    Q = g.reward_matrix[0]
    sc = solve_stage_correlated(Q)
    sd = solve_stage_decentralized(Q, g.team_actions, time_limit=max(0.2, dec_time / 4))
    v_cor, v_dec = Fraction(1, m), Fraction(1, m**t)
    checks.add("agreement game: correlated stage value = 1/m", sc.lower - 1e-9 <= v_cor <= sc.upper + 1e-9,
               f"[{sc.lower:.12g}, {sc.upper:.12g}]")
    checks.add("agreement game: decentralized stage value = m^-(n-1)",
               sd.lower - 1e-7 <= v_dec <= sd.upper + 1e-7, f"[{sd.lower:.12g}, {sd.upper:.12g}] ({sd.status})")
    c = Fraction(1, 8)
    gs = agreement_game(m, n, shift=c)
    Qs = gs.reward_matrix[0]
    scs = solve_stage_correlated(Qs)
    sds = solve_stage_decentralized(Qs, gs.team_actions, time_limit=max(0.2, dec_time / 4))
    vcs, vds = v_cor - c, v_dec - c
    fails = vcs > factor * vds
    checks.add("shifted agreement game (payoffs 7/8, -1/8): solvers agree with v - 1/8",
               scs.lower - 1e-9 <= vcs <= scs.upper + 1e-9 and sds.lower - 1e-7 <= vds <= sds.upper + 1e-7)
    # the repeated agreement game: ratio exactly m^(n-2) at every discount
    from .evaluate import worst_case_value
    from .policy import ProductPolicy, uniform_product_policy

    for gam in (Fraction(1, 2), Fraction(9, 10)):
        rg = repeated_agreement_game(m, n, gam)
        wc = worst_case_value(rg, _diag_policy(rg, m, n), exact=True).exact
        wd = worst_case_value(rg, uniform_product_policy(rg), exact=True).exact
        checks.add(f"repeated agreement game, gamma={_fstr(gam)}: values (1/m)/(1-gamma), m^-(n-1)/(1-gamma), "
                   f"ratio m^(n-2)", wc == v_cor / (1 - gam) and wd == v_dec / (1 - gam)
                   and wc == factor * wd, f"{_fstr(wc)}, {_fstr(wd)}")
    # fully cooperative (one adversary action): a deterministic optimal joint policy is a product policy
    from .correlated import solve_correlated
    from .families import random_game
    from .signal import pure_maxmin_value

    for i in range(2):
        cg = random_game(3, [2, 2], 1, gamma=0.8, rng=seed + 100 + i)
        rc = solve_correlated(cg)
        jbest = np.argmax(rc.team_policy.joint(), axis=1)
        acts = cg.joint_actions()[jbest]
        prod = ProductPolicy.from_arrays([np.eye(2)[acts[:, i_]] for i_ in range(2)])
        wv = worst_case_value(cg, prod).value
        checks.add(f"cooperative random game {i} (one adversary action): a pure product policy attains E_cor",
                   rc.lower - 1e-7 <= wv <= rc.upper + 1e-9, f"{wv:.12g} in [{rc.lower:.12g}, {rc.upper:.12g}]")
        pm = pure_maxmin_value(cg)
        checks.add(f"cooperative random game {i}: the pure max-min value (deterministic policies) equals E_cor",
                   rc.lower - 1e-7 <= pm.value <= rc.upper + 1e-7, f"{pm.value:.12g}")
    # random nonnegative normal-form games
    mm, tt = m, t
    if m**t > 16:
        mm, tt = 2, 2
    rng = np.random.default_rng(seed)
    worst: dict[str, Any] | None = None
    rows: list[dict[str, Any]] = []
    budget = dec_time / max(1, samples)
    for i in range(samples):
        shape = (mm,) * tt + (mm,)
        # sparse nonnegative payoffs: agreement-like structures are where correlation gains most
        U = (rng.random(shape) < rng.uniform(0.1, 0.5)) * rng.random(shape)
        if not U.any():
            U[(0,) * len(shape)] = 1.0
        Uf = U.reshape(mm**tt, mm)
        c_sol = solve_stage_correlated(Uf)
        d_sol = solve_stage_decentralized(Uf, [mm] * tt, time_limit=max(0.05, budget))
        f = sym.pou_factor([mm] * tt)
        # the constructive product policy: members 1..T-1 uniform, member T the marginal of x*
        x = np.asarray(c_sol.team, dtype=np.float64).reshape((mm,) * tt)
        marg = x.sum(axis=tuple(range(tt - 1)))
        prod = np.ones((mm,) * tt) / mm ** (tt - 1) * marg.reshape((1,) * (tt - 1) + (mm,))
        guar = float((prod.reshape(-1) @ Uf).min())
        ok = guar >= c_sol.lower / f - 1e-12 and c_sol.lower <= f * d_sol.upper + 1e-9
        checks.add(f"random nonnegative game {i}: v_cor <= m^(n-2) v_dec and the constructive product "
                   f"policy guarantees v_cor/m^(n-2)", ok)
        ratio_lo = c_sol.lower / d_sol.upper if d_sol.upper > 0 else math.inf
        rows.append({"game": i, "v_cor": c_sol.lower, "v_dec_lower": d_sol.lower, "v_dec_upper": d_sol.upper,
                     "ratio_at_least": ratio_lo, "status": d_sol.status})
        if worst is None or ratio_lo > worst["ratio_at_least"]:
            worst = rows[-1]
    # unequal action counts: the factor is prod m_i / max m_i (the largest member plays the marginal)
    unequal = []
    counts = (2, 3)
    f_u = sym.pou_factor(counts)
    for i in range(min(samples, 3)):
        shape = (*counts, 2)
        U = (rng.random(shape) < rng.uniform(0.2, 0.6)) * rng.random(shape)
        U[(0,) * len(shape)] += 1e-3  # some positive payoff
        Uf = U.reshape(-1, 2)
        c_sol = solve_stage_correlated(Uf)
        d_sol = solve_stage_decentralized(Uf, list(counts), time_limit=max(0.05, budget))
        x = np.asarray(c_sol.team, dtype=np.float64).reshape(counts)
        top = int(np.argmax(counts))
        marg = x.sum(axis=tuple(a for a in range(len(counts)) if a != top))
        shape_m = [1] * len(counts)
        shape_m[top] = counts[top]
        prod = np.ones(counts) / f_u * marg.reshape(shape_m)
        guar = float((prod.reshape(-1) @ Uf).min())
        checks.add(f"random nonnegative game with team actions {list(counts)} #{i}: v_cor <= "
                   f"(prod m_i / max m_i) v_dec, the constructive product policy guarantees v_cor / {f_u}",
                   guar >= c_sol.lower / f_u - 1e-12 and c_sol.lower <= f_u * d_sol.upper + 1e-9)
        unequal.append({"v_cor": c_sol.lower, "v_dec_upper": d_sol.upper, "constructive": guar})
    return {
        "game": f"agreement-m{m}-n{n}",
        "e_cor": float(v_cor), "e_cor_exact": _fstr(v_cor),
        "e_dec": float(v_dec), "e_dec_exact": _fstr(v_dec),
        "ratio": float(v_cor / v_dec), "ratio_exact": _fstr(v_cor / v_dec),
        "factor": factor,
        "negative_payoffs": {"shift": _fstr(c), "v_cor": _fstr(vcs), "v_dec": _fstr(vds),
                             "bound_fails": bool(fails)},
        "search": {"team_actions": [mm] * tt, "adversary_actions": mm, "samples": samples, "seed": seed,
                   "factor": sym.pou_factor([mm] * tt), "worst": worst, "games": rows},
        "unequal_counts": {"team_actions": list(counts), "factor": f_u, "games": unequal},
        "proofs": proofs,
    }


def verify_report(proposition: str, *, m: int = 2, n: int = 3, k: int = 3, gamma: Any = None,
                  dec_time: float = 3.5, seed: int = 0, samples: int = 5) -> dict[str, Any]:
    """Run the proofs, the solvers and the closed-form comparisons of one proposition (or ``"all"``).

    Parameters
    ----------
    proposition
        ``"prop1"``, ``"prop2"``, ``"prop3"``, ``"pou"`` or ``"all"``.
    m, n, k
        Actions per agent, agents counting the adversary, chain length (``prop2``, ``prop3``).
    gamma
        A discount in ``[0, 1)`` (Fraction, int or float); None: the symbolic statements for all
        ``gamma`` and numerics on :data:`DEFAULT_GAMMA_GRID`, headline numbers at :data:`DEFAULT_GAMMA`.
    dec_time
        Time budget in seconds of the decentralized solves, shared over the discounts checked in
        order (what one solve leaves unused passes to the next); a solve stops once certified.
    seed, samples
        Random games for ``prop3`` and ``pou``.

    Returns
    -------
    dict
        JSON-ready: ``proposition``, ``params``, ``e_cor``, ``e_dec``, ``ratio`` (floats, exact strings
        beside them), ``claims`` (``claim``, ``status``, ``condition``, ``gamma_bound``), ``checks``,
        ``consistent`` (every check agrees with the proofs) and ``seconds``.
    """
    t0 = time.perf_counter()
    for name, v, low in (("m", m, 1), ("n", n, 2), ("k", k, 1)):
        if isinstance(v, bool) or not isinstance(v, int) or v < low:
            raise GameValidationError(f"{name}: expected an integer >= {low}, got {v!r}")
    if not (isinstance(dec_time, (int, float)) and math.isfinite(dec_time) and dec_time > 0):
        raise GameValidationError(f"dec_time: expected a positive number of seconds, got {dec_time!r}")
    if isinstance(samples, bool) or not isinstance(samples, int) or samples < 0:
        raise GameValidationError(f"samples: expected an integer >= 0, got {samples!r}")
    if m ** (n - 1) * m * k > 200_000:
        raise GameValidationError(f"m={m}, n={n}, k={k}: the chain game is too large to verify numerically")
    g = None
    if gamma is not None:
        from .families import parse_discount

        gp = parse_discount(gamma)
        g = Fraction(gp)
        if not 0 <= g < 1:
            raise GameValidationError(f"gamma: {gamma} is outside [0, 1)")
    if proposition == "all":
        parts = {p: verify_report(p, m=m, n=n, k=k, gamma=g, dec_time=dec_time / 4, seed=seed,
                                  samples=samples) for p in PROPOSITIONS}
        head = parts["prop2"]
        return {
            "proposition": "all", "params": head["params"],
            "e_cor": head["e_cor"], "e_cor_exact": head["e_cor_exact"],
            "e_dec": head["e_dec"], "e_dec_exact": head["e_dec_exact"],
            "ratio": head["ratio"], "ratio_exact": head["ratio_exact"],
            "claims": [c for p in PROPOSITIONS for c in parts[p]["claims"]],
            "checks": [dict(c, proposition=p) for p in PROPOSITIONS for c in parts[p]["checks"]],
            "consistent": all(parts[p]["consistent"] for p in PROPOSITIONS),
            "parts": parts, "seconds": time.perf_counter() - t0,
        }
    if proposition not in PROPOSITIONS:
        raise GameValidationError(f"proposition: {proposition!r} is not one of {', '.join(PROPOSITIONS)}, all")
    checks = _Checks([])
    if proposition in ("prop1", "prop2"):
        body = _chain_report(proposition, m, n, k, g, checks, dec_time=dec_time)
    elif proposition == "prop3":
        body = _prop3_report(m, n, k, g, checks, seed=seed, samples=samples)
    else:
        body = _pou_report(m, n, checks, seed=seed, samples=samples, dec_time=dec_time)
    kk = 2 if proposition == "prop1" else k
    g_head = g if g is not None else DEFAULT_GAMMA
    claims = [a.to_json() for a in assess(proposition, m, n, kk, g_head)]
    report = {
        "proposition": proposition,
        "params": {"m": m, "n": n, "k": kk, "gamma": float(g_head), "gamma_exact": _fstr(g_head),
                   "gamma_given": g is not None,
                   "gamma_grid": [_fstr(x) for x in _grid(g)]},
        **{key: body.pop(key) for key in ("e_cor", "e_cor_exact", "e_dec", "e_dec_exact", "ratio",
                                          "ratio_exact")},
        "claims": claims,
        **body,
        "checks": checks.items,
        "consistent": checks.ok,
        "seconds": time.perf_counter() - t0,
    }
    return report


# ============================================================================ docs page
def _md_escape(text: str) -> str:
    return text.replace("|", "\\|").replace("*", "\\*").replace("_", "\\_")


def claims_markdown() -> str:
    """The audit table of ``docs/claims.md``, generated from :data:`CLAIMS`."""
    lines = [
        "# The paper's claims, audited",
        "",
        "<!-- generated by `python -m teamgames.verify docs/claims.md` from teamgames/verify.py; "
        "do not edit -->",
        "",
        "Every mathematical claim of Section 4.1 and Appendix A.2 of the paper (and the remarks of "
        "Section 4.2 that rest on them), with its verdict over all admissible parameters "
        "(m >= 1 actions, n >= 2 agents counting the adversary, k >= 1 states, 0 <= gamma < 1). "
        "`teamgames verify prop1|prop2|prop3|pou|all` re-runs the proofs and the numeric checks and "
        "evaluates every condition at given parameters.",
        "",
        "Status: **holds** (as stated, possibly after fixing a typo named in the finding), "
        "**holds-conditionally** (exactly under the condition given), **fails** (counterexample in the "
        "finding).",
        "",
        "| id | where | claim | status | condition | finding | evidence |",
        "|---|---|---|---|---|---|---|",
    ]
    for c in CLAIMS:
        lines.append("| " + " | ".join(_md_escape(x) for x in (
            c.id, c.source, c.statement, c.status, c.condition or "-", c.finding,
            "; ".join(c.evidence))) + " |")
    lines += [
        "",
        "## Closed forms",
        "",
        "For the k-state chain (k = 2 is the game of Proposition 1), with p = 1/m and q = m^-(n-1):",
        "",
        "- E_cor = gamma^(k-1) p^k / (1 - (1-p) gamma)^k, E_dec = gamma^(k-1) q^k / (1 - (1-q) gamma)^k;",
        "- E_cor / E_dec = R^k, R = (m^(n-1)(1-gamma) + gamma) / (m(1-gamma) + gamma), decreasing from "
        "m^(n-2) at gamma = 0 to 1 as gamma -> 1;",
        "- R^k > m^(n-2) exactly for 0 < gamma < gamma\\*\\_k = (m^(n-1) - c m) / (m^(n-1) - c m + c - 1), "
        "c = m^((n-2)/k) (m >= 2, n >= 3, k >= 2; never otherwise).",
        "",
        "## Finite and observed signals",
        "",
        "- With K equally likely signal levels, largest-remainder rounding of an optimal correlated "
        "policy x\\* is within total variation floor(J\\_s/2)/K of it in every state, and loses at most "
        "max\\_s TV\\_s span(Q\\*\\_s) / (1 - gamma) <= floor(J/2) / (K (1-gamma)^2) (rewards in [0, 1]); "
        "nothing when K is a multiple of the LCM of x\\*'s denominators.",
        "- In the chain games the best K-level value is the chain value with agreement probability "
        "floor(K/m)/K: 0 for K < m (worse than decentralized play), E_cor when m divides K.",
        "- In general the best K-level value is the fixed point of V -> max over count vectors c "
        "(sum c = K) of min\\_b (1/K) sum\\_j c\\_j Q\\_V(s, j, b); `teamgames.signal.best_signal_value` "
        "computes it for small games (enumeration, then an exact improvement check). It is "
        "nondecreasing along multiples of K (duplicate every level), equals the pure max-min value for "
        "K = 1, and rounding x\\* is not optimal in general (on random games it can lose more than the "
        "best K-level policy, and its value is not monotone in K).",
        "- If the adversary also observes z, every level is a pure joint action it sees: the value "
        "collapses to the pure max-min value V(s) = max\\_j min\\_b Q\\_V(s, j, b), which is 0 in the "
        "chain games for m >= 2.",
        "",
        "## Reproduce",
        "",
        "- `python -m proofs.prop1` (and `prop2`, `prop3`, `pou`): the symbolic proofs, step by step; "
        "exit 0 iff every step is proven.",
        "- `teamgames verify prop2 --m 3 --n 4 --k 5 [--gamma 9/10] [--format json]`: the proofs, the "
        "game solved by both solvers, every number compared with the closed forms, each claim assessed "
        "at these parameters. Without `--gamma` the statements are proven for all gamma and the "
        "numerics run on gamma in {1/2, 9/10}.",
        "- JSON: `proposition`, `params`, `e_cor`, `e_dec`, `ratio` (floats at the headline gamma, with "
        "`e_cor_exact`, `e_dec_exact`, `ratio_exact` as \"p/q\" strings), `claims` (each `claim`, "
        "`status`, `condition`, `gamma_bound`, `holds_at_gamma`), `checks` (each `check`, `ok`, "
        "`detail`), `consistent` and `seconds`. Exit 0 when the toolkit's numbers agree with its "
        "proofs (false claims are findings), 1 when they do not, 2 on bad input.",
        "",
    ]
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m teamgames.verify [PATH]``: write (or print) the audit page."""
    import sys

    args = list(sys.argv[1:] if argv is None else argv)
    text = claims_markdown()
    if args:
        with open(args[0], "w", encoding="utf-8") as fh:
            fh.write(text)
    else:
        sys.stdout.write(text)
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
