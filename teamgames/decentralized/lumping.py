"""States whose stages are the same up to a relabelling of actions, lumped into one: the quotient game.

A *lumping* of a game is a partition of its states into classes, one representative ``r(C)`` per
class, and for every state ``t`` of a class an *isomorphism* of stages from its representative
``r``: a permutation ``tau`` of the members (of equal action counts) and permutations ``pi_i`` of
member ``i``'s actions and ``rho`` of the adversary's, such that for every joint action ``(a, b)``
at ``r``, writing ``phi(a)`` for the joint action at ``t`` in which member ``tau(i)`` plays
``pi_i(a_i)``,

* ``R(t, phi(a), rho(b)) = R(r, a, b)``, and
* ``P(C' | t, phi(a), rho(b)) = P(C' | r, a, b)`` for every class ``C'``.

The conditions are checked exactly (rationals on exact games, the floats themselves otherwise):
nothing about the game is assumed, the symmetry of pursuit's grid (its reflections and rotations,
and the exchange of the pursuers) is *found* from the data.

**Why the quotient has the same values.**  Let ``W`` be constant on classes.  The stage of ``t`` at
``W``, ``Q_W(t, phi(a), rho(b)) = R + gamma sum_s' P W(s')``, is the stage of ``r`` relabelled, so the
decentralized stage value (invariant under relabelling actions and exchanging members) is the same
at ``t`` and ``r``: the Bellman operator ``T`` of the decentralized value maps class-constant
functions to class-constant ones, and on them it is the Bellman operator of the *quotient game*
(one state per class, the representatives' stages, transitions summed over classes).  So the
fixed point of ``T``, ``E_dec``, is the quotient's, lifted.  A quotient policy lifted by the
isomorphisms (:meth:`Lumping.lift_policy`: at ``t``, member ``tau(i)`` plays ``pi_i`` of member
``i``'s strategy at ``r``) has, by the same argument for its own operator ``T_pi``, the quotient
policy's worst-case values, lifted; the solver evaluates the lifted policy on the full game all the
same, and that evaluation is its lower bound (:func:`.policy_iteration.solve_decentralized`).

**Finding it.**  Partition refinement (as for bisimulations, Kanellakis & Smolka 1990; for
lumpable Markov chains, Kemeny & Snell 1960): starting from one class, each row
``(s, a, b)`` gets a colour (its reward and its probabilities per class), states are split by the
multiset of their rows' colours until that is stable, then every state is matched to the first
state of its class by a backtracking search for the permutations (signatures of slices prune it);
a state without a match starts a new class, and the rounds repeat until no class splits.

References
----------
.. [KS60] J. G. Kemeny and J. L. Snell, *Finite Markov Chains*, Van Nostrand (1960).
.. [KS90] P. C. Kanellakis and S. A. Smolka, "CCS expressions, finite state processes, and three
   problems of equivalence", Information and Computation 86 (1990) 43-68.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, replace
from fractions import Fraction
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import NotCertifiedError
from ..game import TeamGame
from ..numerics import float_down
from ..policy import ProductPolicy
from ..results import SolveResult
from .lp import EPS

__all__ = ["Lumping", "find_lumping", "lift_result"]

#: Largest team and action counts searched (the permutations are enumerated); larger: no lumping.
_MAX_MEMBERS = 3
#: Backtracking steps per pair of states before the pair is declared not isomorphic (sound: a
#: missed isomorphism only leaves two classes where one would do).
_BUDGET = 2000
#: Largest number of transition entries handled (the colours are built from every entry).
_MAX_ENTRIES = 20_000_000

#: A stage isomorphism: member permutation ``tau`` and one permutation per axis (members, adversary).
Iso = tuple[tuple[int, ...], tuple[NDArray[np.int64], ...]]


@dataclass(frozen=True, eq=False)
class Lumping:
    """A verified lumping of a game's states (module docstring).

    Attributes
    ----------
    classes
        ``(S,)``: the class of every state (classes numbered by their first state).
    reps
        ``(K,)``: the representative (first) state of every class.
    isos
        Per state: ``tau`` (member ``i`` of the representative plays as member ``tau[i]``) and the
        permutations of every member's actions and of the adversary's (representative to state).
    """

    classes: NDArray[np.int64]
    reps: NDArray[np.int64]
    isos: tuple[Iso, ...]

    @property
    def n_classes(self) -> int:
        """Number of classes ``K``."""
        return int(self.reps.size)

    def quotient(self, game: TeamGame) -> TeamGame:
        """The quotient game: one state per class, the representative's stage, transitions summed
        over classes, the initial distribution pushed forward (exact data kept exact)."""
        K, S = self.n_classes, game.n_states
        J, B = game.n_joint, game.adversary_actions
        rows, cols, vals = _entries(game)
        rep_rows = (self.reps[:, None] * (J * B) + np.arange(J * B)[None, :]).reshape(-1)
        where = np.full(S * J * B, -1, dtype=np.int64)
        where[rep_rows] = np.arange(rep_rows.size)
        keep = where[rows] >= 0
        acc: dict[tuple[int, int], Any] = {}
        for r, c, v in zip(where[rows[keep]].tolist(), self.classes[cols[keep]].tolist(),
                           [vals[k] for k in np.flatnonzero(keep).tolist()], strict=True):
            acc[(r, c)] = acc[(r, c)] + v if (r, c) in acc else v
        t_rows = np.array([k[0] for k in acc], dtype=np.int64)
        t_cols = np.array([k[1] for k in acc], dtype=np.int64)
        ex = game.exact
        reward = (ex.reward if ex is not None else game.reward_matrix)[self.reps]
        init: list[Any] = [Fraction(0) if ex is not None else 0.0 for _ in range(K)]
        for s, p in enumerate(ex.initial if ex is not None else game.initial.tolist()):
            init[int(self.classes[s])] += p
        return TeamGame.from_arrays(
            reward=reward.reshape(K, *game.team_actions, B), transition=(t_rows, t_cols, list(acc.values())),
            discount=ex.discount if ex is not None else game.discount, initial=init,
            team_actions=game.team_actions, adversary_actions=B,
            states=[game.states[int(r)] for r in self.reps], name=f"{game.name} (lumped)")

    def lift_policy(self, policy: ProductPolicy) -> ProductPolicy:
        """The quotient policy on every state: at ``t``, member ``tau[i]`` plays member ``i``'s
        strategy of the representative, its actions relabelled by ``pi_i``."""
        S = self.classes.size
        out_f = [np.empty((S, m.shape[1])) for m in policy.marginals]
        ex = policy.exact_marginals
        out_e = None if ex is None else [np.empty((S, m.shape[1]), dtype=object) for m in ex]
        for s in range(S):
            k = int(self.classes[s])
            tau, perms = self.isos[s]
            for i, j in enumerate(tau):
                out_f[j][s, perms[i]] = policy.marginals[i][k]
                if out_e is not None and ex is not None:
                    out_e[j][s, perms[i]] = ex[i][k]
        for a in (*out_f, *(out_e or [])):
            a.flags.writeable = False
        return ProductPolicy(marginals=tuple(out_f), exact_marginals=None if out_e is None else tuple(out_e))


def _entries(game: TeamGame) -> tuple[NDArray[np.int64], NDArray[np.int64], Any]:
    """The transition's nonzero entries: rows, columns and values (Fractions on exact games)."""
    if game.exact is not None:
        ex = game.exact
        return (np.asarray(ex.transition_rows, dtype=np.int64), np.asarray(ex.transition_cols, dtype=np.int64),
                list(ex.transition_values))
    P = game.transition_matrix.tocoo()
    return np.asarray(P.row, dtype=np.int64), np.asarray(P.col, dtype=np.int64), np.asarray(P.data, dtype=np.float64)


def _row_table(reward: NDArray[np.float64], rows: NDArray[np.int64], cols: NDArray[np.int64],
               vals: NDArray[np.float64], labels: NDArray[np.int64], n_rows: int
               ) -> tuple[NDArray[np.float64], NDArray[np.int64], NDArray[np.int64]]:
    """Per flat row: its reward, then its entries ``(class, probability)`` sorted, padded with -1.

    Returns the table, the entries' sort order and their slots (column of the probability).
    """
    lab = labels[cols]
    order = np.lexsort((vals, lab, rows))
    r = rows[order]
    counts = np.bincount(r, minlength=n_rows)
    width = int(counts.max()) if counts.size else 0
    start = np.concatenate([[0], np.cumsum(counts)[:-1]])
    slot = 2 + 2 * (np.arange(r.size) - start[r])
    table = np.full((n_rows, 1 + 2 * width), -1.0)
    table[:, 0] = reward
    table[r, slot - 1] = lab[order]
    table[r, slot] = vals[order]
    return table, order, slot


def _inverse(key: NDArray[Any], axis: int | None = None) -> NDArray[np.int64]:
    """Dense integer ids of ``key``'s values (equal values, equal ids, in increasing order of the
    values, as :func:`numpy.unique` numbers them); of its rows with ``axis=0``.

    Integers spanning a range of at most a few times their number are ranked by marking the
    values present and counting (linear time, no sort); anything else goes to :func:`numpy.unique`.
    """
    if axis is None and key.dtype.kind in "iu" and key.size:
        flat = key.reshape(-1).astype(np.int64)
        lo, hi = int(flat.min()), int(flat.max())
        if hi - lo <= 4 * flat.size + 1024:
            present = np.zeros(hi - lo + 1, dtype=bool)
            present[flat - lo] = True
            return (np.cumsum(present) - 1)[flat - lo]
    return np.unique(key, axis=axis, return_inverse=True)[1].reshape(-1).astype(np.int64)


class _Colouring:
    """Row colours from state labels: equal colours for rows with the same reward and the same
    sorted ``(label of next state, probability)`` entries (the floats; proven equal exactly in
    :func:`_verify`).  Rewards and probabilities get integer ids once; each round pairs ids."""

    def __init__(self, reward: NDArray[np.float64], rows: NDArray[np.int64], cols: NDArray[np.int64],
                 vals: NDArray[np.float64], n_rows: int) -> None:
        order = np.argsort(rows, kind="stable")
        self.rows, self.cols = rows[order], cols[order]
        self.vid = _inverse(vals[order])
        self.rid = _inverse(reward)
        counts = np.bincount(self.rows, minlength=n_rows)
        self.width = int(counts.max()) if counts.size else 0
        self.start = np.concatenate([[0], np.cumsum(counts)[:-1]])
        self.n_rows = n_rows

    def colours(self, labels: NDArray[np.int64]) -> NDArray[np.int64]:
        """The colour of every flat row under ``labels``."""
        entry = _inverse(labels[self.cols] * (int(self.vid.max(initial=0)) + 1) + self.vid)
        order = np.lexsort((entry, self.rows)) if self.width > 1 else np.arange(entry.size)
        r, e = self.rows[order], entry[order]
        pad = np.full((self.n_rows, max(self.width, 1)), -1, dtype=np.int64)
        pad[r, np.arange(r.size) - self.start[r]] = e
        colour = self.rid
        for j in range(self.width):
            colour = _inverse(colour * (int(e.max(initial=0)) + 2) + pad[:, j] + 1)
        return colour


def _relabel(keys: list[bytes]) -> NDArray[np.int64]:
    """Integer labels for keys, numbered by first appearance."""
    seen: dict[bytes, int] = {}
    return np.array([seen.setdefault(k, len(seen)) for k in keys], dtype=np.int64)


def _groups(sig: NDArray[Any]) -> dict[bytes, list[int]]:
    out: dict[bytes, list[int]] = {}
    for a in range(sig.shape[0]):
        out.setdefault(np.ascontiguousarray(sig[a]).tobytes(), []).append(a)
    return out


def _signature(Z: NDArray[np.int64], k: int) -> NDArray[np.int64]:
    """Per index of axis ``k``: the axes before ``k`` in order, the axes after ``k`` as a multiset."""
    axes = (k, *range(k), *range(k + 1, Z.ndim))
    return np.sort(Z.transpose(axes).reshape(Z.shape[k], math.prod(Z.shape[:k]), -1), axis=2)


class _Pattern:
    """A representative's colour tensor ``X`` with, per axis, its slices grouped by signature (and
    whether a group's slices are equal, so that one bijection onto the group stands for all)."""

    def __init__(self, X: NDArray[np.int64]) -> None:
        self.X = X
        self.axes: list[tuple[dict[bytes, list[int]], dict[bytes, bool]]] = []
        for k in range(X.ndim):
            g = _groups(_signature(X, k))
            same = {key: all(np.array_equal(np.take(X, xs[0], axis=k), np.take(X, a, axis=k)) for a in xs[1:])
                    for key, xs in g.items()}
            self.axes.append((g, same))

    def search(self, Y: NDArray[np.int64]) -> tuple[NDArray[np.int64], ...] | None:
        """Per-axis permutations ``p`` with ``Y[p_0[a_0], .., p_T[a_T]] = X[a]``, or None (backtracking)."""
        self.steps = 0
        return self._axis(0, Y, [])

    def _axis(self, k: int, Yp: NDArray[np.int64], fixed: list[NDArray[np.int64]]
              ) -> tuple[NDArray[np.int64], ...] | None:
        self.steps += 1
        if self.steps > _BUDGET:
            return None
        if k == self.X.ndim:
            return tuple(fixed) if np.array_equal(Yp, self.X) else None
        gx, same = self.axes[k]
        gy = _groups(_signature(Yp, k))
        if gx.keys() != gy.keys() or any(len(gx[key]) != len(gy[key]) for key in gx):
            return None
        keys = list(gx)
        options = [[tuple(gy[key])] if same[key] else list(itertools.permutations(gy[key])) for key in keys]
        for choice in itertools.product(*options):
            p = np.empty(self.X.shape[k], dtype=np.int64)
            for key, images in zip(keys, choice, strict=True):
                p[gx[key]] = images
            found = self._axis(k + 1, np.take(Yp, p, axis=k), [*fixed, p])
            if found is not None:
                return found
            if self.steps > _BUDGET:
                return None
        return None


def _isomorphism(X: _Pattern, Y: NDArray[np.int64], dims: tuple[int, ...]) -> Iso | None:
    """A stage isomorphism from the representative's colours ``X`` to a state's ``Y``, or None."""
    T = len(dims)
    for tau in itertools.permutations(range(T)):
        if any(dims[tau[i]] != dims[i] for i in range(T)):
            continue
        perms = X.search(np.transpose(Y, [*tau, T]))  # axis i of the transpose is member tau[i]'s
        if perms is not None:
            return tuple(tau), perms
    return None


def _check(X: NDArray[np.int64], Y: NDArray[np.int64], iso: Iso) -> bool:
    """Whether ``iso`` maps ``X`` onto ``Y`` (colours)."""
    tau, perms = iso
    Yt = np.transpose(Y, [*tau, len(tau)])
    return bool(np.array_equal(Yt[np.ix_(*perms)], X))


def find_lumping(game: TeamGame) -> Lumping | None:
    """A verified lumping with fewer classes than states, or None (module docstring).

    None when no two states lump, when the team or the transition is beyond the search's limits,
    or when a lumping found from the float colours fails the exact check (two rationals with the
    same float).
    """
    S, J, B, dims = game.n_states, game.n_joint, game.adversary_actions, game.team_actions
    if len(dims) > _MAX_MEMBERS or S < 2:
        return None
    # States whose stages lump have the same multiset of rewards: start from those classes (the
    # refinement from one class splits them apart in its first round anyway), and stop at once
    # where every state is alone, as on games with continuous random rewards.
    labels = _inverse(np.sort(game.reward_matrix.reshape(S, -1), axis=1), axis=0)
    if labels.max(initial=0) + 1 == S:
        return None
    rows, cols, vals = _entries(game)
    if rows.size > _MAX_ENTRIES:
        return None
    fvals = np.array([float(v) for v in vals]) if game.exact is not None else np.asarray(vals, dtype=np.float64)
    n_rows = S * J * B
    colouring = _Colouring(game.reward_matrix.reshape(-1), rows, cols, fvals, n_rows)
    isos: list[Iso | None] = [None] * S
    while True:
        labels, colours = _stable_colours(colouring, labels, S)
        C = colours.reshape(S, *dims, B)
        new, isos = _match(C, labels, isos, dims)
        if new.max() == labels.max():
            break
        labels = new
    reps = np.array([int(np.flatnonzero(labels == k)[0]) for k in range(int(labels.max()) + 1)], dtype=np.int64)
    if reps.size == S:
        return None
    lumping = Lumping(classes=labels, reps=reps, isos=tuple(i for i in isos if i is not None))
    return lumping if _verify(game, lumping, rows, cols, vals) else None


def _stable_colours(colouring: _Colouring, labels: NDArray[np.int64], S: int
                    ) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """Split classes by the multiset of their rows' colours until stable; the labels and colours."""
    while True:
        colours = colouring.colours(labels)
        sig = np.sort(colours.reshape(S, -1), axis=1)
        new = _relabel([labels[s].tobytes() + sig[s].tobytes() for s in range(S)])
        if new.max() == labels.max():
            return labels, colours
        labels = new


def _match(C: NDArray[np.int64], labels: NDArray[np.int64], isos: list[Iso | None], dims: tuple[int, ...]
           ) -> tuple[NDArray[np.int64], list[Iso | None]]:
    """Match every state to the first state of its class (or of a sub-class it starts)."""
    S = labels.size
    reps: dict[int, list[int]] = {}  # class -> the sub-classes' first states
    patterns: dict[int, _Pattern] = {}
    sub: dict[int, int] = {}  # first state of a sub-class -> its new label
    new = np.empty(S, dtype=np.int64)
    out: list[Iso | None] = [None] * S
    ident = (tuple(range(len(dims))), tuple(np.arange(n, dtype=np.int64) for n in C.shape[1:]))
    for t in range(S):
        firsts = reps.setdefault(int(labels[t]), [])
        prev = isos[t]  # last round's isomorphism: usually still one
        for r in firsts:
            if r == firsts[0] and prev is not None and _check(C[r], C[t], prev):
                out[t] = prev
                break
            if np.array_equal(C[r], C[t]):
                iso: Iso | None = ident
            else:
                if r not in patterns:
                    patterns[r] = _Pattern(C[r])
                iso = _isomorphism(patterns[r], C[t], dims)
            if iso is not None:
                out[t] = iso
                break
        if out[t] is None:
            firsts.append(t)
            sub[t] = len(sub)
            out[t] = ident
            new[t] = sub[t]
        else:
            new[t] = sub[r]
    return new, out


def _verify(game: TeamGame, lumping: Lumping, rows: NDArray[np.int64], cols: NDArray[np.int64],
            vals: list[Any]) -> bool:
    """The lumping's conditions checked exactly on the game's own data: every row at a state equals
    the representative's row it is mapped from (reward and sorted (class, probability) entries, as
    exact rationals on exact games), which implies equal probabilities per class."""
    S, J, B, dims = game.n_states, game.n_joint, game.adversary_actions, game.team_actions
    n_rows = S * J * B
    fvals = np.array([float(v) for v in vals]) if game.exact is not None else np.asarray(vals, dtype=np.float64)
    table, order, slot = _row_table(game.reward_matrix.reshape(-1), rows, cols, fvals, lumping.classes, n_rows)
    grid = np.indices((*dims, B)).reshape(len(dims) + 1, -1)
    src = np.empty(n_rows, dtype=np.int64)  # the representative's row each row is mapped from
    for t in range(S):
        tau, perms = lumping.isos[t]
        at_t = np.empty_like(grid)
        for i, j in enumerate(tau):
            at_t[j] = perms[i][grid[i]]
        at_t[-1] = perms[-1][grid[-1]]
        flat_t = t * J * B + np.ravel_multi_index(tuple(at_t), (*dims, B))
        src[flat_t] = int(lumping.reps[lumping.classes[t]]) * J * B + np.arange(J * B)
    if not np.array_equal(table[src], table):
        return False
    if game.exact is None:
        return True  # the float data compared as they are
    exact = np.full(table.shape, None, dtype=object)
    exact[:, 0] = game.exact.reward.reshape(-1)
    exact[rows[order], slot] = np.array(vals, dtype=object)[order]
    return bool(np.all(exact[src] == exact))


def lift_result(game: TeamGame, lumping: Lumping, res: SolveResult, *, seconds: float,
                lumping_seconds: float) -> SolveResult:
    """The quotient's certified solve ``res`` as a solve of ``game`` (module docstring).

    The upper bounds are the quotient's, per class (``E_dec`` is the quotient's, lifted).  The lifted
    policy is evaluated on ``game`` itself (:func:`teamgames.evaluate.worst_case_value`; exact
    rationals when the quotient's policy was evaluated so): in rationals its values must equal the
    quotient policy's, lifted, or :class:`~teamgames.errors.NotCertifiedError` is raised; each
    state's lower bound is the larger of the two certified ones.
    """
    from ..evaluate import worst_case_value

    classes = lumping.classes
    assert isinstance(res.team_policy, ProductPolicy)  # the decentralized solver's policy
    policy = lumping.lift_policy(res.team_policy)
    exact = res.lower_exact_values is not None
    wc = worst_case_value(game, policy, exact_arithmetic=exact)
    lifted_lower = np.asarray(res.values_lower, dtype=np.float64)[classes]
    if exact:
        assert wc.exact_values is not None and res.lower_exact_values is not None
        if any(wc.exact_values[s] != res.lower_exact_values[int(classes[s])] for s in range(game.n_states)):
            raise NotCertifiedError("lumping: the lifted policy's exact value differs from the quotient's")
        full = np.array([float_down(v) for v in wc.exact_values])
    else:
        scale = float(np.abs(wc.values).max()) if wc.values.size else 0.0
        full = wc.values - (wc.error_bound + 64 * EPS * max(1.0, scale) * game.n_states)
    values_lower = np.maximum(full, lifted_lower)
    lo = float(game.initial @ values_lower)
    lo -= 4 * EPS * max(1.0, abs(lo)) * game.n_states
    lo = max(lo, res.lower) if wc.exact is None else max(float_down(wc.exact), res.lower)
    info = dict(res.info)
    info["lumping"] = {"states": game.n_states, "classes": lumping.n_classes, "seconds": lumping_seconds}
    exact_values = (None if res.exact_values is None else
                    tuple(res.exact_values[int(k)] for k in classes))
    return replace(res, value=lo, lower=lo, upper=max(res.upper, lo), values=values_lower,
                   values_lower=values_lower, values_upper=np.asarray(res.values_upper)[classes],
                   team_policy=policy, seconds=seconds, exact_values=exact_values,
                   lower_exact=wc.exact if exact else None,
                   lower_exact_values=tuple(wc.exact_values) if exact and wc.exact_values else None,
                   info=info)
