"""Laying an OpenSpiel walk's outcomes out as a team game's data, exactly, once, on arrays.

:class:`~teamgames.openspiel_enumerate.Enumerator` keeps every outcome of every profile as four
integers (profile, next node or end, chance path code, team returns code).  :func:`layout` turns
them into the inputs of :meth:`teamgames.game.TeamGame.from_arrays`:

* every distinct float is read once as a small-denominator rational
  (:func:`~teamgames.openspiel_enumerate.rational`);
* with ``D_p`` the least common multiple of the probabilities' denominators, ``D_r`` that of the
  returns' and ``d`` the longest chain of chance nodes, a chance path of probabilities
  ``p_1 .. p_k`` has the integer weight ``N = prod(p_i D_p) D_p^(d-k)`` over ``Q = D_p^d``, and an
  outcome's reward change the integer ``R = sum(ret D_r) - sum(base D_r)`` over ``D_r``; a
  transition entry is then ``sum N / Q`` over the profile's outcomes that reach the node, and a
  profile's reward ``sum N R / (Q D_r)`` -- sums of integers, done with NumPy (``int64`` when the
  bound ``Q max|R| K`` on them, ``K`` the most outcomes of a profile, is below ``2^62``; Python
  integers in object arrays otherwise), so each value is exactly the rational that step-by-step
  Fraction arithmetic gives, with one Fraction made per distinct value;
* if some float is no small-denominator rational, the game is a float game and the entries are
  computed profile by profile in the order of the step-by-step arithmetic (innermost chance
  probability first, then the sum over the outcomes in OpenSpiel's order).

The rows of the imported game repeat a node's profiles on the fixed action sets (the duplication
rule of :mod:`teamgames.openspiel`); that expansion is done with index arrays.
"""

from __future__ import annotations

import math
from fractions import Fraction
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .coded_values import CodedValues
from .errors import GameValidationError
from .openspiel_enumerate import Enumerator, rational

__all__ = ["Layout", "layout"]

#: Integer sums below this bound are done in ``int64``.
_INT64_BOUND = 2**62


class Layout:
    """The data of the imported game (inputs of :meth:`teamgames.game.TeamGame.from_arrays`).

    Attributes
    ----------
    reward
        Shape ``(S, m_1, .., m_T, m_adv)``: Fractions as a
        :class:`~teamgames.coded_values.CodedValues` (codes into the distinct values, which
        :meth:`~teamgames.game.TeamGame.from_arrays` converts once each), or a float array.
    rows, cols, values
        The flat transition's entries (``values``: Fractions as a ``CodedValues``, or floats).
    initial
        The initial distribution (Fractions as a ``CodedValues``, or a list of floats).
    exact
        Whether the data are exact.
    """

    def __init__(self, reward: Any, rows: NDArray[np.int64], cols: NDArray[np.int64],
                 values: Any, initial: Any, exact: bool) -> None:
        self.reward, self.rows, self.cols = reward, rows, cols
        self.values, self.initial, self.exact = values, initial, exact


class _Profiles:
    """Per profile (nodes in order, each in radix order): a reward code; the transition entries
    sorted by profile then next node, as ``(profile, next, value code)`` arrays; the two tables
    of values; the initial distribution."""

    def __init__(self, reward: NDArray[np.int64], reward_table: list[Any], entries: NDArray[np.int64],
                 value_table: list[Any], initial: Any) -> None:
        self.reward, self.reward_table = reward, reward_table
        self.entries, self.value_table, self.initial = entries, value_table, initial


def layout(en: Enumerator) -> Layout:
    """The game's data from a finished walk (see the module docstring)."""
    where = en.where
    atoms_p = {p: rational(float(p), "probability", where) for ps in en.paths for p in ps}
    atoms_r = {r: rational(float(r), "return", where) for rs in en.returns for r in rs}
    exact = all(isinstance(v, Fraction) for v in (*atoms_p.values(), *atoms_r.values()))
    out = en.outcomes.reshape(-1, 4)
    profiles = _exact_profiles(en, out, atoms_p, atoms_r) if exact else _float_profiles(
        en, out, {**atoms_p, **atoms_r})
    return _expand(en, profiles, exact)


def _node_of_profile(en: Enumerator) -> NDArray[np.int64]:
    return np.repeat(np.arange(len(en.sizes), dtype=np.int64), np.asarray(en.sizes, dtype=np.int64))


def _group_starts(sorted_keys: NDArray[np.int64]) -> NDArray[np.int64]:
    """The first position of each run of equal keys in a sorted array."""
    if sorted_keys.size == 0:
        return np.zeros(0, dtype=np.int64)
    return np.flatnonzero(np.r_[True, sorted_keys[1:] != sorted_keys[:-1]])


def _exact_profiles(en: Enumerator, out: NDArray[np.int64], atoms_p: dict[float, Any],
                    atoms_r: dict[float, Any]) -> _Profiles:
    """The exact rewards, entries and initial distribution, by integer arithmetic on arrays."""
    d_p = math.lcm(*(q.denominator for q in atoms_p.values())) if atoms_p else 1
    d_r = math.lcm(*(q.denominator for q in atoms_r.values())) if atoms_r else 1
    used = np.zeros(len(en.paths), dtype=bool)
    used[out[:, 2]] = True
    used[[pc for _, pc in en.initial]] = True
    depth = max((len(en.paths[c]) for c in np.flatnonzero(used).tolist()), default=0)
    q_den = d_p ** depth
    int_p = {p: q.numerator * (d_p // q.denominator) for p, q in atoms_p.items()}
    int_r = {r: q.numerator * (d_r // q.denominator) for r, q in atoms_r.items()}
    weights = [math.prod(int_p[p] for p in ps) * d_p ** (depth - len(ps)) for ps in en.paths]
    if any(w > q_den for w, u in zip(weights, used.tolist(), strict=True) if u):
        raise GameValidationError(f"openspiel: {en.where}: chance probabilities above 1")
    sums = [sum(int_r[r] for r in rs) for rs in en.returns]
    g, t = out[:, 0], out[:, 1]
    n_prof = int(sum(en.sizes))
    per_profile = max(int(np.bincount(g, minlength=n_prof).max()) if g.size else 0, 1)
    top_w = max((abs(w) for w in weights), default=0)
    top_r = 2 * max((abs(x) for x in sums), default=0)  # |a reward change|
    small = top_w * max(top_r, 1) * per_profile < _INT64_BOUND
    dtype: Any = np.int64 if small else object
    w = np.array(weights, dtype=dtype)[out[:, 2]]
    r_of = np.array(sums, dtype=dtype)
    base = np.asarray(en.base, dtype=np.int64)[_node_of_profile(en)]
    change = r_of[out[:, 3]] - r_of[base[g]]
    order = np.argsort(g, kind="stable")
    starts = _group_starts(g[order])
    if starts.size != n_prof:  # every profile has an outcome (a node or the end)
        raise AssertionError("a profile without outcomes")
    r_num = np.add.reduceat((w * change)[order], starts)
    # transition entries: outcomes that reach a node, summed per (profile, next node)
    keep = np.flatnonzero(t >= 0)
    by = keep[np.lexsort((t[keep], g[keep]))]
    pairs = g[by] * (len(en.states) + 1) + t[by]
    first = _group_starts(pairs)
    e_num = np.add.reduceat(w[by], first) if first.size else np.zeros(0, dtype=dtype)
    e_prof, e_next = g[by][first], t[by][first]
    if e_prof.size:
        per = _group_starts(e_prof)
        if any(x > q_den for x in np.add.reduceat(e_num, per).tolist()):
            raise GameValidationError(f"openspiel: {en.where}: chance probabilities sum above 1")
    r_codes, r_table = _codes(r_num, q_den * d_r)
    v_codes, v_table = _codes(e_num, q_den)
    init: dict[int, int] = {}
    for node, pc in en.initial:
        init[node] = init.get(node, 0) + weights[pc]
    nums = [init.get(s, 0) for s in range(len(en.states))]
    small_init = all(abs(x) < _INT64_BOUND for x in init.values())
    i_codes, i_table = _codes(np.array(nums, dtype=np.int64 if small_init else object), q_den)
    initial = CodedValues(i_codes, i_table)
    entries = np.stack([e_prof, e_next, v_codes]).astype(np.int64).reshape(3, -1)
    return _Profiles(r_codes, r_table, entries, v_table, initial)


def _codes(numerators: NDArray[Any], denominator: int) -> tuple[NDArray[np.int64], list[Fraction]]:
    """Each numerator's code among the distinct ones, and the distinct values as Fractions."""
    if numerators.size == 0:
        return np.zeros(0, dtype=np.int64), []
    distinct, inverse = np.unique(numerators, return_inverse=True)
    table = [Fraction(int(n), denominator) for n in distinct.tolist()]
    return inverse.reshape(-1).astype(np.int64), table


def _float_profiles(en: Enumerator, out: NDArray[np.int64], num: dict[float, Any]) -> _Profiles:
    """The same as :func:`_exact_profiles` for a float game, profile by profile in the order of
    the step-by-step arithmetic (innermost chance probability first, then the sum over outcomes)."""
    def prob(ps: tuple[float, ...]) -> Any:
        q: Any = Fraction(1)
        for p in reversed(ps):
            q = num[p] * q
        return q

    probs = [prob(ps) for ps in en.paths]
    node_of = _node_of_profile(en).tolist()
    order = np.argsort(out[:, 0], kind="stable")
    rows = out[order].tolist()
    n_prof = int(sum(en.sizes))
    rewards: list[float] = [0.0] * n_prof
    entries: list[tuple[int, int, int]] = []
    values: list[float] = []
    k = 0
    while k < len(rows):
        g = rows[k][0]
        base = en.returns[en.base[node_of[g]]]
        r: Any = 0.0
        nxt: dict[int, Any] = {}
        while k < len(rows) and rows[k][0] == g:
            _, t, pc, rc = rows[k]
            q = probs[pc]
            rew = sum((num[a] - num[b] for a, b in zip(en.returns[rc], base, strict=True)),
                      Fraction(0))
            r = r + q * rew
            if t >= 0:
                nxt[t] = nxt.get(t, 0.0) + q
            k += 1
        rewards[g] = float(r)
        for t in sorted(nxt):
            entries.append((g, t, len(values)))
            values.append(float(nxt[t]))
    init: dict[int, Any] = {}
    for node, pc in en.initial:
        init[node] = init.get(node, Fraction(0)) + probs[pc]
    initial = [float(init.get(s, 0.0)) for s in range(len(en.states))]
    flat = np.array(entries, dtype=np.int64).reshape(-1, 3).T
    return _Profiles(np.arange(n_prof, dtype=np.int64), rewards, flat, values, initial)


def _cell_profiles(en: Enumerator) -> NDArray[np.int64]:
    """``(S, J B)``: the global profile index each row of the imported game plays (a legal count
    ``k < m`` repeats the last legal action for the indices ``k .. m - 1``)."""
    m = en.counts
    S = len(en.states)
    offsets = np.zeros(S, dtype=np.int64)
    sizes = np.asarray(en.sizes, dtype=np.int64)
    offsets[1:] = np.cumsum(sizes)[:-1]
    out = np.empty((S, math.prod(m)), dtype=np.int64)
    shape_of = np.frombuffer(en.shape_of, dtype=np.int64) if S else np.zeros(0, dtype=np.int64)
    order = np.argsort(shape_of, kind="stable")
    starts = np.r_[np.flatnonzero(np.diff(shape_of[order])) + 1, S] if S else np.zeros(0, np.int64)
    for lo, hi in zip(np.r_[0, starts[:-1]].tolist(), starts.tolist(), strict=True):
        members = order[lo:hi]
        ks = [max(1, k) for k in en.shapes[int(shape_of[members[0]])][1]]
        grids = np.meshgrid(*(np.minimum(np.arange(mi), k - 1) for mi, k in zip(m, ks, strict=True)),
                            indexing="ij")
        pos = np.zeros(grids[0].shape, dtype=np.int64)
        for grid, k in zip(grids, ks, strict=True):
            pos = pos * k + grid
        out[members] = offsets[members][:, None] + pos.reshape(1, -1)
    return out


def _expand(en: Enumerator, prof: _Profiles, exact: bool) -> Layout:
    """Repeat each profile's reward and entries on the rows that play it."""
    cells = _cell_profiles(en)
    S = len(en.states)
    r_codes = prof.reward[cells].reshape((S, *en.counts))
    reward: Any = CodedValues(r_codes, prof.reward_table) if exact else np.asarray(
        prof.reward_table, dtype=np.float64)[r_codes]
    e_prof, e_next, e_code = prof.entries
    n_prof = int(sum(en.sizes))
    lengths = np.bincount(e_prof, minlength=n_prof).astype(np.int64)
    ptr = np.zeros(n_prof + 1, dtype=np.int64)
    np.cumsum(lengths, out=ptr[1:])
    g = cells.reshape(-1)
    per_row = lengths[g]
    rows = np.repeat(np.arange(g.size, dtype=np.int64), per_row)
    first = np.repeat(ptr[g], per_row)
    start_of_row = np.repeat(np.cumsum(per_row) - per_row, per_row)
    src = first + (np.arange(rows.size, dtype=np.int64) - start_of_row)
    v_codes = e_code[src]
    values: Any = CodedValues(v_codes, prof.value_table) if exact else np.asarray(
        prof.value_table, dtype=np.float64)[v_codes]
    return Layout(reward, rows, e_next[src], values, prof.initial, exact)
