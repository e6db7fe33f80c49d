r"""Closed forms of the paper's chain games and the symbolic proofs behind them.

The games are those of the paper's Proposition 1 (``k = 2``) and Proposition 2 (``k`` states), built
by :func:`teamgames.families.chain`: ``n`` agents (a team of ``T = n - 1`` members and an adversary),
``m`` actions each; in ``S_i`` (``i < k``) agreement of *all* ``n`` agents moves the game to
``S_{i+1}``, in ``S_k`` agreement pays 1 and ends the game; otherwise the reward is 0 and the state
stays.

Derivation (proven by the functions of this module, see :func:`general_proofs`)
-------------------------------------------------------------------------------
Let ``V_i`` be a state value and let the team's play in ``S_i`` make the adversary's action ``b`` agree
with probability ``y_b``.  The stage payoff against ``b`` is

.. math::

    Q_i(b) = \gamma V_i + \gamma (V_{i+1} - V_i)\, y_b \quad (i < k), \qquad
    Q_k(b) = \gamma V_k + (1 - \gamma V_k)\, y_b ,

increasing in ``y_b`` whenever ``V_{i+1} \ge V_i`` (resp. ``\gamma V_k \le 1``).  So the stage problem
is ``max min_b y_b``:

* correlated team: ``y_b = x(b, .., b)`` and ``sum_b y_b <= 1``, so ``min_b y_b <= 1/m``, attained by
  the uniform distribution on the ``m`` agreement joint actions (LP duality certificate: the
  adversary's uniform mixed action caps every joint action at the same value);
* decentralized team: ``y_b = prod_i x_i(b)`` and by AM-GM
  ``min_b prod_i x_i(b) <= prod_i (prod_b x_i(b))^{1/m} <= m^{-T}``, attained only by uniform play.

With ``a = 1/m`` (correlated) or ``a = m^{-T}`` (decentralized) the Bellman equations give

.. math::

    V_k = \frac{a}{1 - (1 - a)\gamma}, \qquad V_i = \frac{\gamma a}{1 - (1-a)\gamma} V_{i+1},
    \qquad E = V_1 = \frac{\gamma^{k-1} a^k}{(1 - (1-a)\gamma)^k},

and the ratio is ``E_cor / E_dec = R^k`` with

.. math::

    R = \frac{m^{n-1}(1-\gamma) + \gamma}{m(1-\gamma) + \gamma} \in [\max(1, m^{n-2}(1-\gamma)),\ m^{n-2}].

``R^k > m^{n-2}`` holds exactly for ``0 < gamma < gamma*_k`` with ``c = m^{(n-2)/k}`` and
``gamma*_k = (m^{n-1} - c m) / (m^{n-1} - c m + c - 1)`` (an empty set when ``m = 1``, ``n = 2`` or
``k = 1``).

Exact values use :class:`fractions.Fraction`; SymPy (imported lazily) is used only for the symbolic
proofs and for irrational thresholds, and is built from Python integers and Rationals only (no string
is ever parsed).  Parameter-free proofs are cached on disk (:func:`general_proofs`).

>>> from fractions import Fraction as F
>>> chain_value(2, 3, 2, F(1, 2), equilibrium="correlated")
Fraction(2, 9)
>>> chain_ratio(2, 3, 2, F(1, 2)) == ratio_factor(2, 3, F(1, 2)) ** 2
True
"""

from __future__ import annotations

import hashlib
import json
import math
import os
from dataclasses import dataclass, field
from fractions import Fraction
from pathlib import Path
from typing import Any, Callable, Literal

from .errors import GameValidationError

__all__ = [
    "ProofStep",
    "Proof",
    "Threshold",
    "agreement_probability",
    "chain_values",
    "chain_value",
    "chain_ratio",
    "ratio_factor",
    "paper_bound",
    "paper_edec_formula",
    "strict_gap_threshold",
    "paper_bound_threshold",
    "signal_agreement_probability",
    "pou_factor",
    "nonnegativity_certificate",
    "general_proofs",
    "prove_chain_bellman",
    "prove_chain_optimality",
    "prove_ratio",
    "prove_threshold",
    "prove_paper_formulas",
    "prove_pou",
    "prove_signal",
    "specialized_threshold_check",
    "CACHE_ENV",
]

Equilibrium = Literal["correlated", "decentralized"]

#: Environment variable naming the cache directory of the parameter-free proofs ("off" disables it).
CACHE_ENV = "TEAMGAMES_CACHE_DIR"


# ============================================================================ proof records
@dataclass(frozen=True)
class ProofStep:
    """One checked step of a proof.

    Attributes
    ----------
    statement
        What the step establishes, in words and formulas.
    method
        How: ``"sympy-identity"`` (an expression simplifies to 0), ``"nonnegative-certificate"``
        (after a substitution onto the domain, a polynomial with nonnegative coefficients),
        ``"sympy-solve"``, ``"sympy-limit"``, ``"exact-rational"``, ``"exhaustive"`` (a stated finite
        range), or ``"classical"`` (a textbook lemma, named, not re-proven by machine).
    detail
        The expression or certificate actually checked.
    ok
        Whether the check succeeded.
    """

    statement: str
    method: str
    detail: str
    ok: bool

    def to_json(self) -> dict[str, Any]:
        return {"statement": self.statement, "method": self.method, "detail": self.detail,
                "ok": bool(self.ok)}


@dataclass(frozen=True)
class Proof:
    """A proof: a statement and its checked steps; it holds when every step is ``ok``."""

    name: str
    statement: str
    steps: tuple[ProofStep, ...]
    notes: tuple[str, ...] = field(default_factory=tuple)

    @property
    def ok(self) -> bool:
        return all(s.ok for s in self.steps)

    def to_json(self) -> dict[str, Any]:
        return {"name": self.name, "statement": self.statement, "ok": self.ok,
                "steps": [s.to_json() for s in self.steps], "notes": list(self.notes)}

    @classmethod
    def from_json(cls, d: dict[str, Any]) -> "Proof":
        return cls(name=str(d["name"]), statement=str(d["statement"]),
                   steps=tuple(ProofStep(str(s["statement"]), str(s["method"]), str(s["detail"]),
                                         bool(s["ok"])) for s in d["steps"]),
                   notes=tuple(str(x) for x in d.get("notes", ())))

    def render(self) -> str:
        """A readable text rendering, one line per step."""
        lines = [f"{self.name}: {self.statement}", f"  verdict: {'PROVEN' if self.ok else 'FAILED'}"]
        for i, s in enumerate(self.steps, 1):
            lines.append(f"  [{'ok' if s.ok else 'FAIL'}] {i}. {s.statement}")
            lines.append(f"        ({s.method}) {s.detail}")
        for note in self.notes:
            lines.append(f"  note: {note}")
        return "\n".join(lines)


# ============================================================================ exact closed forms
def _check_params(m: int, n: int, k: int = 1) -> None:
    for name, v, low in (("m", m, 1), ("n", n, 2), ("k", k, 1)):
        if isinstance(v, bool) or not isinstance(v, int) or v < low:
            raise GameValidationError(f"{name}: expected an integer >= {low}, got {v!r}")


def _gamma(gamma: Any) -> Fraction:
    if isinstance(gamma, bool):
        raise GameValidationError("gamma: expected a number in [0, 1)")
    if isinstance(gamma, float):
        if not math.isfinite(gamma):
            raise GameValidationError(f"gamma: {gamma!r} is not finite")
        g = Fraction(gamma)
    elif isinstance(gamma, (int, Fraction)):
        g = Fraction(gamma)
    else:
        raise GameValidationError(f"gamma: expected an int, float or Fraction, got {type(gamma).__name__}")
    if not 0 <= g < 1:
        raise GameValidationError(f"gamma: {gamma} is outside [0, 1)")
    return g


def agreement_probability(m: int, n: int, *, equilibrium: Equilibrium) -> Fraction:
    """The optimal per-step agreement probability the team can guarantee in a chain state.

    ``1/m`` for the correlated team, ``m^{-(n-1)}`` for the decentralized one.
    """
    _check_params(m, n)
    if equilibrium == "correlated":
        return Fraction(1, m)
    if equilibrium == "decentralized":
        return Fraction(1, m ** (n - 1))
    raise GameValidationError(f"equilibrium: {equilibrium!r} is not 'correlated' or 'decentralized'")


def chain_values(m: int, n: int, k: int, gamma: Any, *, equilibrium: Equilibrium = "correlated",
                 agreement: Fraction | None = None) -> tuple[Fraction, ...]:
    """Exact state values ``(V(S_1), .., V(S_k))`` of the chain game.

    Parameters
    ----------
    m, n, k
        Actions per agent, agents counting the adversary, number of states.
    gamma
        Discount in ``[0, 1)`` (converted exactly; floats by their binary value).
    equilibrium
        ``"correlated"`` (agreement probability ``1/m``) or ``"decentralized"`` (``m^{-(n-1)}``).
    agreement
        Override the guaranteed agreement probability ``a`` (e.g. that of a finite signal).

    Returns
    -------
    tuple of Fraction
        ``V_k = a / (1 - (1-a) gamma)`` and ``V_i = gamma a V_{i+1} / (1 - (1-a) gamma)``.
    """
    _check_params(m, n, k)
    g = _gamma(gamma)
    a = agreement_probability(m, n, equilibrium=equilibrium) if agreement is None else Fraction(agreement)
    den = 1 - (1 - a) * g
    vals = [a / den]
    for _ in range(k - 1):
        vals.append(g * a / den * vals[-1])
    return tuple(reversed(vals))


def chain_value(m: int, n: int, k: int, gamma: Any, *, equilibrium: Equilibrium = "correlated",
                agreement: Fraction | None = None) -> Fraction:
    """``E = V(S_1) = gamma^{k-1} a^k / (1 - (1-a) gamma)^k`` (see :func:`chain_values`)."""
    return chain_values(m, n, k, gamma, equilibrium=equilibrium, agreement=agreement)[0]


def ratio_factor(m: int, n: int, gamma: Any) -> Fraction:
    """``R = (m^{n-1}(1-gamma) + gamma) / (m(1-gamma) + gamma)``, the per-state gain of correlation."""
    _check_params(m, n)
    g = _gamma(gamma)
    return (m ** (n - 1) * (1 - g) + g) / (m * (1 - g) + g)


def chain_ratio(m: int, n: int, k: int, gamma: Any) -> Fraction | None:
    """``E_cor / E_dec`` of the chain game (``R^k``); None when both values are 0 (``gamma = 0 < k-1``)."""
    _check_params(m, n, k)
    g = _gamma(gamma)
    dec = chain_value(m, n, k, g, equilibrium="decentralized")
    if dec == 0:
        return None
    return chain_value(m, n, k, g, equilibrium="correlated") / dec


def paper_bound(m: int, n: int, k: int, gamma: Any) -> Fraction:
    """The paper's lower bound ``m^{k(n-2)} (1 - gamma)^k`` on the ratio (Appendix A.2)."""
    _check_params(m, n, k)
    g = _gamma(gamma)
    return Fraction(m ** (k * (n - 2))) * (1 - g) ** k


def paper_edec_formula(m: int, n: int, gamma: Any) -> Fraction:
    """The paper's displayed ``E_dec`` of Proposition 1 (Appendix A.2), transcribed as printed.

    ``gamma q^2 / (1 - (1 - q) gamma)`` with ``q = m^{-(n-1)}``: one factor
    ``1 / (1 - (1-q) gamma)`` short of the true value (compare :func:`chain_value`).
    """
    _check_params(m, n)
    g = _gamma(gamma)
    q = Fraction(1, m ** (n - 1))
    return g * q * q / (1 - (1 - q) * g)


def signal_agreement_probability(m: int, levels: int) -> Fraction:
    """Best guaranteed agreement probability with ``levels`` equally likely signal levels.

    Each level plays one joint action, so ``x(b, .., b)`` is a multiple of ``1/K`` and
    ``max min_b x(b, .., b) = floor(K/m) / K``.
    """
    if isinstance(levels, bool) or not isinstance(levels, int) or levels < 1:
        raise GameValidationError(f"levels: expected an integer >= 1, got {levels!r}")
    _check_params(m, 2)
    return Fraction(levels // m, levels)


def pou_factor(team_actions: tuple[int, ...] | list[int]) -> int:
    """The normal-form bound's factor ``prod_i m_i / max_i m_i`` (``m^{n-2}`` for equal counts)."""
    t = [int(x) for x in team_actions]
    if not t or any(x < 1 for x in t):
        raise GameValidationError("team_actions: need at least one member with >= 1 action")
    return math.prod(t) // max(t)


@dataclass(frozen=True)
class Threshold:
    """The set ``{gamma in (0, 1): condition}``, an interval ``(0, sup)`` or empty.

    Attributes
    ----------
    condition
        The readable condition, e.g. ``"0 < gamma < 12/13"``; None when the set is empty.
    expression
        The exact supremum as a string (SymPy form for algebraic numbers); None when empty.
    sup
        The float supremum; None when empty.
    """

    condition: str | None
    expression: str | None
    sup: float | None

    @property
    def empty(self) -> bool:
        return self.sup is None


def _sympy() -> Any:
    import sympy

    return sympy


def _integer_root(x: int, q: int) -> int | None:
    """The integer ``r`` with ``r**q == x``, or None."""
    r = round(x ** (1.0 / q))
    for cand in (r - 1, r, r + 1):
        if cand >= 0 and cand**q == x:
            return cand
    return None


def _power(m: int, e: Fraction) -> tuple[Fraction | None, str, float]:
    """``m^e`` for a rational exponent: (exact value or None if irrational, text, float)."""
    if e.denominator == 1:
        v = Fraction(m) ** int(e)
        return v, _frac_str(v), float(v)
    root = _integer_root(m, e.denominator)
    if root is not None:
        v = Fraction(root) ** e.numerator
        return v, _frac_str(v), float(v)
    if e == Fraction(1, 2):
        text = f"sqrt({m})"
    else:
        text = f"{m}**({e.numerator}/{e.denominator})"
    return None, text, float(m) ** float(e)


def _frac_str(x: Fraction) -> str:
    return str(x.numerator) if x.denominator == 1 else f"{x.numerator}/{x.denominator}"


def strict_gap_threshold(m: int, n: int, k: int) -> Threshold:
    """The exact set of discounts where the chain's ratio beats the normal-form factor ``m^{n-2}``.

    ``R^k > m^{n-2}`` iff ``0 < gamma < gamma*_k = (m^{n-1} - c m) / (m^{n-1} - c m + c - 1)`` with
    ``c = m^{(n-2)/k}``; empty when ``m = 1``, ``n = 2`` or ``k = 1`` (:func:`prove_threshold`).
    Computed in exact integer arithmetic (``gamma*`` is rational iff ``c`` is an integer).

    >>> strict_gap_threshold(2, 3, 2).condition
    '0 < gamma < (4 - 2*sqrt(2))/(3 - 2*sqrt(2) + sqrt(2))'
    >>> strict_gap_threshold(2, 4, 2).expression
    '4/5'
    >>> strict_gap_threshold(2, 2, 3).empty
    True
    """
    _check_params(m, n, k)
    if m == 1 or n == 2 or k == 1:
        return Threshold(None, None, None)
    a = m ** (n - 1)
    cv, ct, cf = _power(m, Fraction(n - 2, k))
    if cv is not None:
        star = (a - cv * m) / (a - cv * m + cv - 1)
        text = _frac_str(star)
        sup = float(star)
    else:
        text = f"({a} - {m}*{ct})/({a - 1} - {m}*{ct} + {ct})"
        sup = (a - cf * m) / (a - cf * m + cf - 1)
    return Threshold(f"0 < gamma < {text}", text, sup)


def paper_bound_threshold(m: int, n: int, k: int) -> Threshold:
    """Where the paper's own bound proves the strict gap: ``(m^{n-2}(1-gamma))^k > m^{n-2}``.

    Iff ``gamma < 1 - m^{-(n-2)(k-1)/k}``; empty when ``m = 1``, ``n = 2`` or ``k = 1``.

    >>> paper_bound_threshold(2, 3, 2).condition
    '0 <= gamma < 1 - 1/sqrt(2)'
    """
    _check_params(m, n, k)
    if m == 1 or n == 2 or k == 1:
        return Threshold(None, None, None)
    cv, ct, cf = _power(m, Fraction((n - 2) * (k - 1), k))
    if cv is not None:
        text = _frac_str(1 - 1 / cv)
        sup = float(1 - 1 / cv)
    else:
        text = f"1 - 1/{ct}"
        sup = 1 - 1 / cf
    return Threshold(f"0 <= gamma < {text}", text, sup)


def specialized_threshold_check(m: int, n: int, k: int, *, digits: int = 12) -> ProofStep:
    """Check :func:`strict_gap_threshold` exactly in rationals just inside and outside the bound.

    At rational discounts ``gamma* -/+ 10^-digits`` (clipped to ``(0, 1)``) the exact ratio ``R^k`` is
    compared with ``m^{n-2}``; for an empty set, the grid ``gamma = j/64`` is checked instead.
    """
    thr = strict_gap_threshold(m, n, k)
    target = Fraction(m ** (n - 2))
    if thr.empty:
        grid = [Fraction(j, 64) for j in range(1, 64)]
        bad = [g for g in grid if ratio_factor(m, n, g) ** k > target]
        return ProofStep(f"no gamma in (0,1) gives ratio > m^(n-2) for m={m}, n={n}, k={k}",
                         "exhaustive", "gamma = j/64, j = 1..63: R^k <= m^(n-2)", not bad)
    assert thr.sup is not None
    eps = Fraction(1, 10**digits)
    star = Fraction(thr.sup).limit_denominator(10 ** (digits + 4))
    inside = [g for g in (star - eps, star / 2, Fraction(1, 10**6)) if 0 < g < 1]
    outside = [g for g in (star + eps, (star + 1) / 2) if 0 < g < 1]
    ok = all(ratio_factor(m, n, g) ** k > target for g in inside) and all(
        ratio_factor(m, n, g) ** k <= target for g in outside)
    return ProofStep(f"at m={m}, n={n}, k={k}: R^k > m^(n-2) just below gamma* = {thr.sup:.12g} and not "
                     f"just above", "exact-rational",
                     f"gamma* -/+ 1e-{digits}, gamma*/2, (gamma*+1)/2 checked in Fractions", ok)


# ============================================================================ symbolic machinery
def _is_zero(expr: Any) -> bool:
    """Whether ``expr`` is identically zero: ``cancel`` decides rational functions, ``simplify`` the rest."""
    sp = _sympy()
    e = sp.together(expr)
    if sp.cancel(e) == 0:
        return True
    return bool(sp.simplify(e) == 0)


def _canon(expr: Any) -> Any:
    """A canonical form of a rational expression (numerator and denominator cancelled)."""
    sp = _sympy()
    return sp.cancel(sp.together(expr))


def nonnegativity_certificate(expr: Any, substitution: dict[Any, Any], variables: list[Any]) -> tuple[bool, str]:
    """Certify ``expr >= 0`` on a domain by a substitution onto the nonnegative orthant.

    After ``substitution`` (e.g. ``m -> 1 + a`` for ``m >= 1`` and ``gamma -> g/(1+g)`` for
    ``gamma in [0, 1)``, with ``a, g >= 0``), ``expr`` becomes ``N / D``; if both ``N`` and ``D``
    expand to polynomials in ``variables`` with nonnegative coefficients (``D`` nonzero), the original
    expression is nonnegative on the whole domain.

    Returns
    -------
    (bool, str)
        Whether the certificate was found, and the factored ``N / D`` it rests on.
    """
    sp = _sympy()
    if not isinstance(expr, (sp.Basic, int, Fraction)):  # never parse text: expressions are built in code
        raise TypeError(f"expr: expected a SymPy expression or an exact number, got {type(expr).__name__}")
    base = expr if isinstance(expr, sp.Basic) else sp.Rational(expr.numerator, expr.denominator)
    e = sp.together(base.subs(substitution))
    num, den = sp.fraction(e)
    num, den = sp.expand(num), sp.expand(den)
    pn, pd = sp.Poly(num, *variables), sp.Poly(den, *variables)
    ok_n = all(c >= 0 for c in pn.coeffs())
    ok_d = all(c >= 0 for c in pd.coeffs()) and not pd.is_zero
    if not (ok_n and ok_d):
        # try the opposite sign convention of sympy's fraction()
        ok_n = all(c <= 0 for c in pn.coeffs())
        ok_d = all(c <= 0 for c in pd.coeffs()) and not pd.is_zero
    detail = f"({sp.factor(num)}) / ({sp.factor(den)}) with {', '.join(map(str, variables))} >= 0"
    return bool(ok_n and ok_d), detail


def _syms() -> dict[str, Any]:
    sp = _sympy()
    return {
        "m": sp.Symbol("m", positive=True),
        "u": sp.Symbol("u", positive=True),       # u = m^(n-2)
        "g": sp.Symbol("gamma", nonnegative=True),
        "a": sp.Symbol("a", positive=True),       # agreement probability
        "V": sp.Symbol("V"),                      # V_i
        "W": sp.Symbol("W"),                      # V_{i+1}
        "s": sp.Symbol("s", nonnegative=True),    # m = 1 + s
        "t": sp.Symbol("t", nonnegative=True),    # u = 1 + t
        "h": sp.Symbol("h", nonnegative=True),    # gamma = h / (1 + h)
        "e": sp.Symbol("e", nonnegative=True),    # a = 1 / (1 + e)
    }


def prove_chain_bellman() -> Proof:
    """The closed-form values solve the chain's Bellman equations for agreement probability ``a``."""
    sp = _sympy()
    z = _syms()
    g, a, W = z["g"], z["a"], z["W"]
    den = 1 - (1 - a) * g
    c = g * a / den
    vk = a / den
    steps = []
    # S_k: V = gamma V + (1 - gamma V) a   (agreement pays 1 and ends; otherwise stay)
    steps.append(ProofStep(
        "V_k = a/(1-(1-a)gamma) solves V = (1-a) gamma V + a * 1 (last state)", "sympy-identity",
        f"{_canon((1 - a) * g * vk + a - vk)} == 0", _is_zero((1 - a) * g * vk + a - vk)))
    # S_i: V = (1-a) gamma V + a gamma W
    vi = c * W
    steps.append(ProofStep(
        "V_i = gamma a V_{i+1}/(1-(1-a)gamma) solves V_i = (1-a) gamma V_i + a gamma V_{i+1}",
        "sympy-identity", f"{_canon((1 - a) * g * vi + a * g * W - vi)} == 0",
        _is_zero((1 - a) * g * vi + a * g * W - vi)))
    # by induction V_1 = c^{k-1} V_k
    k = sp.Symbol("k", positive=True, integer=True)
    closed = g ** (k - 1) * a**k / den**k
    steps.append(ProofStep(
        "hence V(S_1) = c^(k-1) V_k = gamma^(k-1) a^k / (1-(1-a)gamma)^k (product of k-1 equal factors)",
        "sympy-identity", "c**(k-1) * V_k / (gamma**(k-1) a**k/(1-(1-a)gamma)**k) == 1 (k a positive integer)",
        sp.powsimp(sp.expand_power_base(c ** (k - 1) * vk / closed, force=True), force=True) == 1))
    # monotonicity facts used by the optimality proof: 0 <= c <= 1 and gamma V_k <= 1
    ok1, d1 = nonnegativity_certificate(1 - c, {a: 1 / (1 + z["e"]), g: z["h"] / (1 + z["h"])},
                                        [z["e"], z["h"]])
    steps.append(ProofStep("c = gamma a/(1-(1-a)gamma) <= 1, so V_i <= V_{i+1} along the chain",
                           "nonnegative-certificate", f"1 - c = {d1}", ok1))
    ok2, d2 = nonnegativity_certificate(1 - g * vk, {a: 1 / (1 + z["e"]), g: z["h"] / (1 + z["h"])},
                                        [z["e"], z["h"]])
    steps.append(ProofStep("gamma V_k <= 1: agreeing in S_k (reward 1, end) beats staying",
                           "nonnegative-certificate", f"1 - gamma V_k = {d2}", ok2))
    return Proof("chain-bellman",
                 "with a per-step agreement probability a in (0,1], the chain's values are "
                 "V_k = a/(1-(1-a)gamma), V_i = gamma a V_{i+1}/(1-(1-a)gamma)", tuple(steps))


def prove_chain_optimality() -> Proof:
    """Optimality of the uniform policies in every chain stage (LP duality; AM-GM; monotonicity)."""
    sp = _sympy()
    z = _syms()
    g, m, V, W = z["g"], z["m"], z["V"], z["W"]
    steps = []
    stage = g * V + g * (W - V) / m
    # correlated: team uniform on diagonal guarantees `stage` against every b
    steps.append(ProofStep(
        "correlated, state S_i (i<k): team plays (c,..,c) w.p. 1/m; against every adversary action b it "
        "agrees w.p. exactly 1/m, so it guarantees gamma V_i + gamma (V_{i+1}-V_i)/m",
        "sympy-identity", "sum_j x*(j) Q(j,b) = (1/m) gamma V_{i+1} + (1-1/m) gamma V_i",
        _is_zero(W * g / m + (1 - 1 / m) * g * V - stage)))
    ok, d = nonnegativity_certificate(stage - g * V, {m: 1 + z["s"], W: V + z["t"], g: z["h"] / (1 + z["h"])},
                                      [z["s"], z["t"], z["h"], V])
    steps.append(ProofStep(
        "adversary's certificate: uniform b; a diagonal joint action earns the same value, a "
        "non-diagonal one earns gamma V_i <= that value (as V_{i+1} >= V_i): max_j y*.Q(j) = min_b x*.Q(b), "
        "so by LP duality the stage value is exactly gamma V_i + gamma (V_{i+1}-V_i)/m",
        "nonnegative-certificate", f"value - gamma V_i = {d}", ok))
    vk = z["V"]
    stage_k = g * vk + (1 - g * vk) / m
    steps.append(ProofStep(
        "last state S_k: the same pair certifies the value gamma V_k + (1 - gamma V_k)/m (uses gamma V_k <= 1)",
        "sympy-identity", "(1/m)*1 + (1-1/m) gamma V_k", _is_zero(1 / m + (1 - 1 / m) * g * vk - stage_k)))
    # decentralized: AM-GM
    steps.append(ProofStep(
        "decentralized: min_b prod_i x_i(b) <= (prod_b prod_i x_i(b))^(1/m) = prod_i (prod_b x_i(b))^(1/m) "
        "<= prod_i (sum_b x_i(b)/m) = m^(-T); equality iff every x_i is uniform",
        "classical", "min <= geometric mean; AM-GM (Hardy-Littlewood-Polya, Inequalities, Thm 9)", True))
    x = sp.Symbol("x", nonnegative=True)
    steps.append(ProofStep(
        "AM-GM instance m = 2: x(1-x) <= 1/4 with equality only at x = 1/2",
        "sympy-identity", "1/4 - x(1-x) = (x - 1/2)^2",
        _is_zero(sp.Rational(1, 4) - x * (1 - x) - (x - sp.Rational(1, 2)) ** 2)))
    steps.append(ProofStep(
        "monotonicity: the stage payoff gamma V_i + gamma (V_{i+1}-V_i) y_b is nondecreasing in y_b "
        "(V_{i+1} >= V_i, chain-bellman), so the stage problem is max min_b y_b over the team's set",
        "classical", "linear in y_b with slope gamma (V_{i+1} - V_i) >= 0", True))
    steps.append(ProofStep(
        "stationary optimality: the team's best stationary (joint, resp. product) policy value is the "
        "unique fixed point of the monotone gamma-contraction V -> max_x min_b x.Q_V (every policy's "
        "worst-case value W satisfies W = T_x W <= T W, hence W <= V*; the greedy policy attains V*)",
        "classical", "Shapley (1953); Puterman (2014) Thm 6.2.2 for the adversary's MDP", True))
    return Proof("chain-optimality",
                 "in every chain state the correlated optimum is uniform over the m agreement joint "
                 "actions (agreement 1/m) and the decentralized optimum is uniform independent play "
                 "(agreement m^-(n-1)); E_cor and E_dec are the chain values with these a",
                 tuple(steps))


def _ratio_expr() -> tuple[Any, dict[str, Any]]:
    z = _syms()
    m, u, g = z["m"], z["u"], z["g"]
    return (u * m * (1 - g) + g) / (m * (1 - g) + g), z


def prove_ratio() -> Proof:
    """The ratio identity and the inequalities around ``R`` (all ``m >= 1``, ``u = m^{n-2} >= 1``)."""
    sp = _sympy()
    R, z = _ratio_expr()
    m, u, g = z["m"], z["u"], z["g"]
    dom = {m: 1 + z["s"], u: 1 + z["t"], g: z["h"] / (1 + z["h"])}
    dv = [z["s"], z["t"], z["h"]]
    p, q = 1 / m, 1 / (m * u)
    steps = []
    per_state = (p / q) * (1 - (1 - q) * g) / (1 - (1 - p) * g)
    steps.append(ProofStep(
        "per-state factor: (p/q) (1-(1-q)gamma)/(1-(1-p)gamma) = (m^(n-1)(1-gamma)+gamma)/(m(1-gamma)+gamma) "
        "= R with p = 1/m, q = m^-(n-1) (u = m^(n-2), m u = m^(n-1)); the gamma^(k-1) factors cancel, "
        "so E_cor/E_dec = R^k for gamma > 0",
        "sympy-identity", f"{_canon(per_state - R)} == 0", _is_zero(per_state - R)))
    for label, expr in (("R >= m^(n-2) (1-gamma)  [the paper's step]", R - u * (1 - g)),
                        ("R <= m^(n-2)", u - R),
                        ("R >= 1", R - 1),
                        ("m^(n-1)(1-gamma) + gamma >= m^(n-1)(1-gamma)  [numerator step]", g),
                        ("m(1-gamma) + gamma <= m(1-gamma) + m gamma = m  [denominator step]", (m - 1) * g)):
        ok, d = nonnegativity_certificate(expr, dom, dv)
        steps.append(ProofStep(label, "nonnegative-certificate", d, ok))
    dR = sp.together(sp.diff(R, g))
    ok, d = nonnegativity_certificate(-dR, dom, dv)
    steps.append(ProofStep("R is nonincreasing in gamma (dR/dgamma = m(1-u)/den^2 <= 0)",
                           "nonnegative-certificate", f"-dR/dgamma = {d}", ok))
    r0 = _canon(R.subs(g, 0) - u)
    r1 = sp.limit(R, g, 1)
    steps.append(ProofStep("R(0) = m^(n-2) and R -> 1 as gamma -> 1", "sympy-limit",
                           f"R(0) - u = {r0}; lim_(gamma->1) R = {r1}", bool(r0 == 0 and r1 == 1)))
    steps.append(ProofStep(
        "hence for every k: m^(k(n-2)) (1-gamma)^k <= E_cor/E_dec = R^k <= m^(k(n-2)), i.e. "
        "Theta(m^(k(n-2))) as m -> infinity for fixed gamma < 1, while R^k -> 1 as gamma -> 1 for fixed m",
        "classical", "monotonicity of x -> x^k on [0, inf)", True))
    return Proof("ratio", "E_cor/E_dec = R^k with max(1, m^(n-2)(1-gamma)) <= R <= m^(n-2), "
                 "R decreasing from m^(n-2) (gamma=0) to 1 (gamma->1)", tuple(steps))


def prove_threshold() -> Proof:
    """The exact discount set where ``R^k > m^{n-2}``: a linear inequality in ``gamma``."""
    sp = _sympy()
    R, z = _ratio_expr()
    m, g = z["m"], z["g"]
    A, c = sp.Symbol("A", positive=True), sp.Symbol("c", positive=True)  # A = m^(n-1), c = m^((n-2)/k)
    Rm = (A * (1 - g) + g) / (m * (1 - g) + g)
    num = sp.expand(sp.numer(sp.together(Rm - c)))
    lin = sp.expand((A - c * m) - g * (A - c * m + c - 1))
    steps = [ProofStep(
        "R^k > m^(n-2)  <=>  R > c = m^((n-2)/k)  <=>  N(gamma) = (A - c m) - gamma (A - c m + c - 1) > 0 "
        "(A = m^(n-1); the denominator m(1-gamma)+gamma is positive)",
        "sympy-identity", f"numerator(R - c) - N(gamma) = {_canon(num - lin)}", _is_zero(num - lin))]
    sol = sp.solve(sp.Eq(lin, 0), g)
    star = (A - c * m) / (A - c * m + c - 1)
    steps.append(ProofStep("N is linear in gamma with root gamma* = (A - c m)/(A - c m + c - 1)",
                           "sympy-solve", f"solve(N = 0) = {sol}", len(sol) == 1 and _is_zero(sol[0] - star)))
    steps.append(ProofStep(
        "A - c m = m^(n-1) - m^(1+(n-2)/k) > 0 and c - 1 > 0 iff m >= 2, n >= 3, k >= 2 (exponent "
        "comparison n-1 > 1+(n-2)/k); then N decreases from N(0) = A - c m > 0 to N(1) = 1 - c < 0, so "
        "{gamma in (0,1): R^k > m^(n-2)} = (0, gamma*) with 0 < gamma* < 1; otherwise N <= 0 on [0,1) "
        "and the set is empty (n = 2: c = 1, A = m; m = 1: R = 1; k = 1: A = c m)",
        "classical", "sign of a linear function on an interval", True))
    u = sp.Symbol("u", positive=True)
    kk = sp.Symbol("k", positive=True)
    at_root = (u * u ** (-(kk - 1) / kk)) ** kk - u
    steps.append(ProofStep(
        "the paper's bound (u(1-gamma))^k (u = m^(n-2)) is decreasing in gamma and equals u at "
        "gamma = 1 - u^(-(k-1)/k): it exceeds m^(n-2) iff gamma < 1 - m^(-(n-2)(k-1)/k)",
        "sympy-identity", f"(u * u^(-(k-1)/k))^k - u = {_canon(sp.powsimp(at_root, force=True))}",
        _is_zero(sp.powsimp(at_root, force=True))))
    return Proof("threshold", "E_cor/E_dec = R^k > m^(n-2) exactly for 0 < gamma < gamma*_k = "
                 "(m^(n-1) - c m)/(m^(n-1) - c m + c - 1), c = m^((n-2)/k), when m >= 2, n >= 3, k >= 2; "
                 "never otherwise", tuple(steps))


def prove_paper_formulas() -> Proof:
    """Each displayed formula of Appendix A.2 compared with the derived closed forms."""
    sp = _sympy()
    z = _syms()
    m, u, g = z["m"], z["u"], z["g"]
    p, q = 1 / m, 1 / (m * u)
    dp, dq = 1 - (1 - p) * g, 1 - (1 - q) * g
    true_cor, true_dec = g * p**2 / dp**2, g * q**2 / dq**2
    steps = []
    kval = p / dp
    steps.append(ProofStep("A.2: the value of S_2, 'k' = (1/m)/(1-(1-1/m)gamma), equals V_k (a = 1/m)",
                           "sympy-identity", "k - V_k == 0", _is_zero(kval - p / dp)))
    paper_cor = (1 / dp) * (g * kval / m)
    steps.append(ProofStep("A.2: E_cor = gamma k / (m (1-(1-1/m)gamma)) equals gamma p^2/(1-(1-p)gamma)^2",
                           "sympy-identity", "E_cor(paper) - E_cor == 0", _is_zero(paper_cor - true_cor)))
    paper_dec = (1 / dq) * (g * q / (m * u))
    diff = sp.factor(_canon(paper_dec / true_dec))
    steps.append(ProofStep(
        "A.2: the displayed E_dec = gamma q^2/(1-(1-q)gamma) (q = m^-(n-1)) is NOT the value: "
        "E_dec(paper)/E_dec = 1-(1-q)gamma != 1 for gamma > 0, q < 1 (the inner 1/(1-(1-q)gamma) of "
        "'k' is missing); the displayed ratio is nevertheless that of the true E_dec",
        "sympy-identity", f"E_dec(paper)/E_dec = {diff}", _is_zero(diff - dq)))
    paper_ratio = ((m * u * (1 - g) + g) / (m * (1 - g) + g)) ** 2
    steps.append(ProofStep("A.2: E_cor/E_dec (true values) = ((m^(n-1)(1-gamma)+gamma)/(m(1-gamma)+gamma))^2",
                           "sympy-identity", "E_cor/E_dec - displayed ratio == 0",
                           _is_zero(true_cor / true_dec - paper_ratio)))
    steps.append(ProofStep("A.2: (m^(n-1)(1-gamma)/(m(1-gamma)+m gamma))^2 = m^(2n-4)(1-gamma)^2",
                           "sympy-identity", "difference == 0",
                           _is_zero((m * u * (1 - g) / (m * (1 - g) + m * g)) ** 2 - u**2 * (1 - g) ** 2)))
    # Proposition 2 recursion: adding a state in front multiplies the value by gamma a/(1-(1-a)gamma)
    Ei = sp.Symbol("E_i", positive=True)
    rec_cor = (1 / dp) * g * Ei / m
    steps.append(ProofStep(
        "A.2 (Prop. 2): E_cor,i+1 = gamma E_cor,i / (m (1-(1-1/m)gamma)) is chain-bellman's V_i = c V_{i+1} "
        "with a = 1/m (the (i+1)-chain from S_1 continues as the i-chain from S_2); likewise for E_dec",
        "sympy-identity", "difference == 0", _is_zero(rec_cor - g * p / dp * Ei)))
    ratio_rec = ((g * p / dp) / (g * q / dq))
    steps.append(ProofStep("A.2 (Prop. 2): the ratio grows by the factor R per added state",
                           "sympy-identity", "difference == 0",
                           _is_zero(ratio_rec - (m * u * (1 - g) + g) / (m * (1 - g) + g))))
    return Proof("paper-formulas", "every displayed formula of Appendix A.2 is correct except the "
                 "displayed E_dec of Proposition 1 (a missing factor)", tuple(steps))


def prove_pou() -> Proof:
    """The normal-form bound ``v_cor <= m^{n-2} v_dec`` for nonnegative payoffs; tightness; failure."""
    sp = _sympy()
    steps = []
    steps.append(ProofStep(
        "construction: members 1..T-1 play uniformly, member T plays the marginal x*_T of an optimal "
        "correlated x*; then prod(a) = x*_T(a_T) / m^(T-1) >= x*(a) / m^(T-1) since the marginal sums "
        "x*(a_-T, a_T) over a_-T", "classical", "x*_T(a_T) = sum_(a_-T) x*(a_-T, a_T) >= x*(a)", True))
    steps.append(ProofStep(
        "for nonnegative payoffs U >= 0 and every b: sum_a prod(a) U(a,b) >= m^-(T-1) sum_a x*(a) U(a,b) "
        ">= m^-(T-1) v_cor, so v_dec >= v_cor / m^(n-2) (with unequal counts: m^(n-2) -> prod m_i / max m_i, "
        "member T the one with most actions)", "classical", "termwise comparison of nonnegative sums", True))
    m, u, cc = sp.Symbol("m", positive=True), sp.Symbol("u", positive=True), sp.Symbol("c", positive=True)
    # agreement game: v_cor = 1/m, v_dec = m^-T = 1/(m u)
    vc, vd = 1 / m, 1 / (m * u)
    steps.append(ProofStep("tight: the agreement game (payoff 1 iff all n agents agree) has v_cor = 1/m, "
                           "v_dec = m^-(n-1) (chain-optimality with gamma = 0), ratio exactly m^(n-2)",
                           "sympy-identity", "v_cor/v_dec - u == 0", _is_zero(vc / vd - u)))
    gap = sp.factor(_canon((vc - cc) - u * (vd - cc)))
    steps.append(ProofStep(
        "fails with negative payoffs: shifting the agreement game by -c (c > 0) shifts both values by -c, "
        "and v_cor - m^(n-2) v_dec = c (m^(n-2) - 1) > 0 for m >= 2, n >= 3; e.g. m = 2, n = 3, c = 1/8: "
        "v_cor = 3/8 > 2 v_dec = 1/4",
        "sympy-identity", f"(v_cor - c) - u (v_dec - c) = {gap}", _is_zero(gap - cc * (u - 1))))
    return Proof("pou", "for nonnegative payoffs v_cor <= m^(n-2) v_dec (Basilico et al. 2017), tight "
                 "for the agreement game; false for payoffs of both signs", tuple(steps))


def prove_signal() -> Proof:
    """Proposition 3 and the finite-signal bounds (the parameter-free parts)."""
    steps = [
        ProofStep("interval construction: for state s list the joint actions j_1..j_J, cut [0,1) at the "
                  "cumulative sums F_l = x(j_1)+..+x(j_l); mu_i(s,z) = (j_l)_i for z in [F_(l-1), F_l). "
                  "With z ~ U[0,1) hidden from the adversary, P(all members play j_l) = x(j_l)",
                  "classical", "length of [F_(l-1), F_l) = x(j_l); any atomless z: apply its CDF first", True),
        ProofStep("the adversary who does not observe z faces the joint distribution x in every state, so "
                  "the worst-case value of (mu_i) equals that of x (the value depends on the team only "
                  "through x(.|s))", "classical", "definition of the worst-case value", True),
        ProofStep("K equally likely levels: joint probabilities are multiples of 1/K. Largest-remainder "
                  "rounding of x* gives per state TV(x~, x*) <= min(r, J_s - r)/K <= floor(J_s/2)/K "
                  "(r rounded-up entries, each off by < 1/K; J_s = |support|), exactly 0 when K x* is "
                  "integral (K a multiple of the LCM of x*'s denominators)",
                  "classical", "sum of positive deviations = sum of negative deviations = TV", True),
        ProofStep("value loss: with Q* = r + gamma P V*, T_x~ V* >= V* - eps, eps = max_s TV_s span_s(Q*), "
                  "and T_x~ is a monotone gamma-contraction, so W(x~) >= V* - eps/(1-gamma); for rewards "
                  "in [0,1], span <= 1/(1-gamma), so loss <= floor(J/2) / (K (1-gamma)^2)",
                  "classical", "|sum_j (x~-x*)(j) Q(j,b)| <= TV span_j Q(., b)", True),
        ProofStep("chain game with K levels: x(b,..,b) in (1/K)Z, so max min_b x(b,..,b) = floor(K/m)/K "
                  "and the best K-level value is the chain value with a = floor(K/m)/K (0 when K < m, "
                  "E_cor when m divides K)", "classical", "pigeonhole on K levels among m diagonal actions",
                  True),
        ProofStep("adversary observing z: at each z the team's play is a pure joint action the adversary "
                  "sees before acting, so the stage value is E_z min_b Q(mu(s,z), b) <= max_j min_b Q(j, b): "
                  "the value collapses to the pure (team-first, no randomization) max-min value, 0 in the "
                  "chain games for m >= 2", "classical", "min_b inside the expectation over z", True),
    ]
    return Proof("signal", "a shared signal hidden from the adversary realizes every correlated policy "
                 "with deterministic mu_i(s, z); K levels lose at most floor(J/2)/K in TV per state",
                 tuple(steps))


# ============================================================================ cache of general proofs
_GENERAL: dict[str, Callable[[], Proof]] = {
    "chain-bellman": prove_chain_bellman,
    "chain-optimality": prove_chain_optimality,
    "ratio": prove_ratio,
    "threshold": prove_threshold,
    "paper-formulas": prove_paper_formulas,
    "pou": prove_pou,
    "signal": prove_signal,
}


def _cache_key() -> str:
    from importlib.metadata import PackageNotFoundError, version

    from . import __version__

    try:
        sympy_version = version("sympy")
    except PackageNotFoundError:  # pragma: no cover - sympy is a declared dependency
        sympy_version = "unknown"
    src = Path(__file__).read_bytes()
    return hashlib.sha256(src + sympy_version.encode() + __version__.encode()).hexdigest()[:16]


def _cache_dir() -> Path | None:
    env = os.environ.get(CACHE_ENV)
    if env is not None:
        return None if env.strip().lower() in ("", "off", "0", "none") else Path(env)
    try:
        import platformdirs

        return Path(platformdirs.user_cache_dir("teamgames"))
    except ImportError:  # pragma: no cover - platformdirs ships with pip tooling
        return Path.home() / ".cache" / "teamgames"


def general_proofs(*, use_cache: bool = True, names: tuple[str, ...] | None = None) -> dict[str, Proof]:
    """Run (or load from the on-disk cache) the parameter-free symbolic proofs.

    Parameters
    ----------
    use_cache
        Read and write the cache (keyed by this module's source, the SymPy version and the package
        version; never needed for correctness: a missing or stale cache is simply recomputed).
    names
        A subset of ``("chain-bellman", "chain-optimality", "ratio", "threshold", "paper-formulas",
        "pou", "signal")``; default all.

    Returns
    -------
    dict
        Name to :class:`Proof`.
    """
    wanted = tuple(_GENERAL) if names is None else names
    for nm in wanted:
        if nm not in _GENERAL:
            raise GameValidationError(f"names: unknown proof {nm!r}")
    cache_file: Path | None = None
    cached: dict[str, Any] = {}
    if use_cache:
        d = _cache_dir()
        if d is not None:
            cache_file = d / f"symbolic-{_cache_key()}.json"
            try:
                cached = json.loads(cache_file.read_text())
            except (OSError, ValueError):
                cached = {}
    out: dict[str, Proof] = {}
    dirty = False
    for nm in wanted:
        if nm in cached:
            try:
                out[nm] = Proof.from_json(cached[nm])
                continue
            except (KeyError, TypeError):
                pass
        out[nm] = _GENERAL[nm]()
        cached[nm] = out[nm].to_json()
        dirty = True
    if dirty and cache_file is not None:
        try:
            cache_file.parent.mkdir(parents=True, exist_ok=True)
            tmp = cache_file.with_suffix(f".{os.getpid()}.tmp")
            tmp.write_text(json.dumps(cached))
            tmp.replace(cache_file)
        except OSError:
            pass
    return out
