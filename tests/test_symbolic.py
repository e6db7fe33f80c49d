"""Closed forms of the chain games: hand-derived values, a direct linear solve, the solvers, exact identities."""

from __future__ import annotations

import math
from fractions import Fraction as F

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from strategies import examples

import teamgames.audit as sym
from teamgames.audit import proofs
from teamgames.errors import GameValidationError
from teamgames.families import chain


def test_hand_computed_values() -> None:
    # m=2, n=3, gamma=1/2: a=1/2 -> V2 = (1/2)/(3/4) = 2/3, V1 = (1/3) V2 = 2/9
    assert sym.chain_values(2, 3, 2, F(1, 2)) == (F(2, 9), F(2, 3))
    # a=1/4 -> V2 = (1/4)/(5/8) = 2/5, V1 = (1/5) V2 = 2/25
    assert sym.chain_values(2, 3, 2, F(1, 2), equilibrium="decentralized") == (F(2, 25), F(2, 5))
    assert sym.chain_ratio(2, 3, 2, F(1, 2)) == F(25, 9)
    # the paper's displayed E_dec at the same point: gamma q^2 / (1 - (1-q) gamma) = (1/32)/(5/8)
    assert sym.paper_edec_formula(2, 3, F(1, 2)) == F(1, 20)
    assert sym.paper_bound(2, 3, 2, F(1, 2)) == F(1)


def _direct_chain_value(m: int, n: int, k: int, gamma: float, a: float) -> float:
    """Solve (I - gamma P) V = r for the chain's Markov chain with agreement probability a."""
    P = np.zeros((k, k))
    r = np.zeros(k)
    for i in range(k):
        P[i, i] = 1 - a
        if i + 1 < k:
            P[i, i + 1] = a
    r[k - 1] = a
    return float(np.linalg.solve(np.eye(k) - gamma * P, r)[0])


@given(m=st.integers(1, 4), n=st.integers(2, 4), k=st.integers(1, 5), j=st.integers(0, 19))
@settings(max_examples=examples(25))
def test_closed_form_matches_direct_linear_solve(m: int, n: int, k: int, j: int) -> None:
    g = F(j, 20)
    for eq, a in (("correlated", 1 / m), ("decentralized", m ** -(n - 1))):
        v = sym.chain_value(m, n, k, g, equilibrium=eq)
        assert math.isclose(float(v), _direct_chain_value(m, n, k, float(g), a), rel_tol=1e-10, abs_tol=1e-15)


@given(m=st.integers(1, 5), n=st.integers(2, 5), k=st.integers(1, 4), j=st.integers(1, 99))
@settings(max_examples=examples(40))
def test_ratio_identities_and_bounds_exact(m: int, n: int, k: int, j: int) -> None:
    g = F(j, 100)
    r = sym.chain_ratio(m, n, k, g)
    R = sym.ratio_factor(m, n, g)
    assert r == R**k
    assert max(F(1), m ** (n - 2) * (1 - g)) <= R <= m ** (n - 2)
    assert sym.paper_bound(m, n, k, g) <= r <= m ** (k * (n - 2))


@given(m=st.integers(2, 5), n=st.integers(3, 5), k=st.integers(2, 5), j=st.integers(1, 999))
@settings(max_examples=examples(40))
def test_threshold_separates_exactly(m: int, n: int, k: int, j: int) -> None:
    g = F(j, 1000)
    thr = sym.strict_gap_threshold(m, n, k)
    assert thr.sup is not None and 0 < thr.sup < 1
    if abs(float(g) - thr.sup) < 1e-9:
        return
    gap = sym.chain_ratio(m, n, k, g) > m ** (n - 2)
    assert gap == (float(g) < thr.sup)


def test_threshold_closed_form_by_hand() -> None:
    # m=2, n=3, k=2: c = sqrt 2, gamma* = (4 - 2 sqrt 2)/(3 - sqrt 2)
    c = math.sqrt(2)
    assert math.isclose(sym.strict_gap_threshold(2, 3, 2).sup, (4 - 2 * c) / (3 - c), rel_tol=1e-14)
    assert math.isclose(sym.paper_bound_threshold(2, 3, 2).sup, 1 - 1 / c, rel_tol=1e-14)
    for args in ((2, 2, 3), (1, 4, 3), (3, 4, 1)):
        assert sym.strict_gap_threshold(*args).empty
        assert sym.specialized_threshold_check(*args).ok


def test_signal_agreement_and_pou_factor() -> None:
    assert [sym.signal_agreement_probability(3, K) for K in (1, 2, 3, 4, 6, 7)] == [
        0, 0, F(1, 3), F(1, 4), F(1, 3), F(2, 7)]
    assert sym.pou_factor([3, 3, 3]) == 9 and sym.pou_factor([2, 5, 3]) == 6


def test_nonnegativity_certificate_rejects_a_sign_change() -> None:
    import sympy

    h = sympy.Symbol("h", nonnegative=True)
    g = sympy.Symbol("gamma")
    ok, _ = proofs.nonnegativity_certificate(g - sympy.Rational(1, 2), {g: h / (1 + h)}, [h])
    assert not ok
    ok, _ = proofs.nonnegativity_certificate(g * (1 - g), {g: h / (1 + h)}, [h])
    assert ok


def test_general_proofs_all_hold_and_cache_round_trip(tmp_path, monkeypatch) -> None:
    monkeypatch.setenv(sym.CACHE_ENV, str(tmp_path))
    first = sym.general_proofs()
    assert set(first) == {"chain-bellman", "chain-optimality", "ratio", "threshold", "paper-formulas",
                          "pou", "signal"}
    assert all(p.ok for p in first.values())
    files = list(tmp_path.glob("symbolic-*.json"))
    assert len(files) == 1
    second = sym.general_proofs()
    assert {k: v.to_json() for k, v in second.items()} == {k: v.to_json() for k, v in first.items()}
    files[0].write_text("not json")
    assert all(p.ok for p in sym.general_proofs(names=("ratio",)).values())


def test_the_edec_step_records_the_missing_factor() -> None:
    p = proofs.prove_paper_formulas()
    step = next(s for s in p.steps if "displayed E_dec" in s.statement)
    assert step.ok and "NOT" in step.statement


def test_bad_parameters_are_refused() -> None:
    with pytest.raises(GameValidationError):
        sym.chain_value(0, 3, 2, F(1, 2))
    with pytest.raises(GameValidationError):
        sym.chain_value(2, 3, 2, F(1))
    with pytest.raises(GameValidationError):
        sym.chain_value(2, 3, 2, "1/2")  # strings are parsed by the CLI, not here
    with pytest.raises(GameValidationError):
        sym.general_proofs(names=("nope",))


@given(m=st.integers(1, 3), n=st.integers(2, 3), k=st.integers(1, 3), j=st.integers(0, 19))
@settings(max_examples=examples(10))
def test_closed_form_inside_correlated_solver_interval(m: int, n: int, k: int, j: int) -> None:
    from teamgames.correlated import solve_correlated

    g = F(j, 20)
    res = solve_correlated(chain(m, n, k, g))
    e = float(sym.chain_value(m, n, k, g))
    assert res.lower - 1e-9 <= e <= res.upper + 1e-9


def test_the_signal_proof_fails_when_its_checked_facts_do(monkeypatch) -> None:
    """The finite-signal steps are computed: a wrong rounding or a wrong split count is caught."""
    import teamgames.signal as signal

    assert proofs.prove_signal().ok
    real_round = signal.round_to_levels

    def sloppy(policy, levels, **kw):  # claims a total variation of 1 whatever the rounding
        sig, tvs = real_round(policy, levels, **kw)
        return sig, tuple(F(1) for _ in tvs)

    monkeypatch.setattr(signal, "round_to_levels", sloppy)
    failed = [s for s in proofs.prove_signal().steps if not s.ok]
    assert len(failed) == 1 and "rounding" in failed[0].statement
    monkeypatch.setattr(signal, "round_to_levels", real_round)
    monkeypatch.setattr(signal, "compositions", lambda total, parts: np.full((1, parts), total))
    failed = [s for s in proofs.prove_signal().steps if not s.ok]
    assert len(failed) == 1 and "floor(K/m)/K" in failed[0].statement
    assert not proofs.prove_signal().ok
