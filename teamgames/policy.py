"""Stationary team policies: joint (correlated), product (decentralized) and signal-conditioned.

Every policy maps a state to a distribution over *flat* joint team actions (the C-order index of
``(a_1, .., a_T)``, as in :mod:`teamgames.game`); :meth:`TeamPolicy.joint` returns that array of
shape ``(S, J)``.  The three kinds differ in what the team needs to play them:

* :class:`JointPolicy` -- a correlated distribution per state; needs a correlation device.
* :class:`ProductPolicy` -- ``pi(a | s) = prod_i pi_i(a_i | s)``; each member randomizes privately.
* :class:`SignalPolicy` -- each member plays a deterministic ``mu_i(s, z)`` of a shared signal ``z``
  with ``K`` levels of known probabilities, hidden from the adversary (Proposition 3 of the paper).

Policies hold float probabilities and, when built from rationals, exact ones too
(``joint(exact=True)`` returns Fractions).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any, Sequence, Union

import numpy as np
from numpy.typing import NDArray

from .errors import PolicyValidationError
from .game import FLOAT_SUM_TOL, TeamGame

__all__ = [
    "JointPolicy",
    "ProductPolicy",
    "SignalPolicy",
    "TeamPolicy",
    "AdversaryPolicy",
    "uniform_product_policy",
]


def _exact_or_none(values: Any) -> NDArray[np.object_] | None:
    if isinstance(values, np.ndarray) and values.dtype != object:
        return None
    arr = np.array(values, dtype=object)
    flat = arr.reshape(-1)
    if not all(isinstance(x, (Fraction, int)) and not isinstance(x, bool) for x in flat):
        return None
    out = np.empty(arr.shape, dtype=object)
    of = out.reshape(-1)
    for i, x in enumerate(flat):
        of[i] = Fraction(x)
    return out


def _as_distributions(values: Any, *, what: str, shape: tuple[int, ...] | None = None
                      ) -> tuple[NDArray[np.float64], NDArray[np.object_] | None]:
    """Validate rows of distributions (last axis sums to one, entries in [0, 1])."""
    exact = _exact_or_none(values)
    try:
        arr = np.array(values, dtype=np.float64) if exact is None else exact.astype(np.float64)
    except (TypeError, ValueError):
        raise PolicyValidationError(f"{what}: entries must be numbers") from None
    if shape is not None and arr.shape != shape:
        raise PolicyValidationError(f"{what}: expected shape {list(shape)}, got {list(arr.shape)}")
    if arr.ndim == 0 or arr.shape[-1] == 0:
        raise PolicyValidationError(f"{what}: empty distribution")
    bad = ~np.isfinite(arr)
    if bad.any():
        raise PolicyValidationError(f"{what}{np.argwhere(bad)[0].tolist()}: not a finite number")
    neg = (arr < 0) | (arr > 1)
    if neg.any():
        idx = np.argwhere(neg)[0].tolist()
        raise PolicyValidationError(f"{what}{idx}: probability {float(arr[tuple(idx)])!r} outside [0, 1]")
    if exact is not None:
        sums = np.asarray(exact.sum(axis=-1), dtype=object)  # 0-d for a single distribution
        for idx in np.ndindex(sums.shape):
            if sums[idx] != 1:
                raise PolicyValidationError(
                    f"{what}{list(idx)}: probabilities sum to {sums[idx]}, not 1")
    else:
        sums = arr.sum(axis=-1)
        off = np.abs(sums - 1) > FLOAT_SUM_TOL * max(1, arr.shape[-1])
        if off.any():
            idx = np.argwhere(off)[0].tolist()
            raise PolicyValidationError(
                f"{what}{idx}: probabilities sum to {float(sums[tuple(idx)])!r}, not 1")
    arr.flags.writeable = False
    if exact is not None:
        exact.flags.writeable = False
    return arr, exact


class _PolicyBase:
    kind: str = ""

    def joint(self, *, exact: bool = False) -> NDArray[Any]:  # pragma: no cover - abstract
        raise NotImplementedError

    @property
    def n_states(self) -> int:  # pragma: no cover - abstract
        raise NotImplementedError

    @property
    def is_exact(self) -> bool:  # pragma: no cover - abstract
        raise NotImplementedError

    def check_fits(self, game: TeamGame) -> None:
        """Raise :class:`PolicyValidationError` unless this policy has the game's dimensions."""
        j = self.joint()
        if j.shape != (game.n_states, game.n_joint):
            raise PolicyValidationError(
                f"{self.kind} policy: has shape {list(j.shape)} over (state, joint action), "
                f"the game needs [{game.n_states}, {game.n_joint}]")
        tact = getattr(self, "team_actions", None)
        if tact is not None and tuple(tact) != game.team_actions:
            raise PolicyValidationError(
                f"{self.kind} policy: team_actions {list(tact)} != game's {list(game.team_actions)}")


@dataclass(frozen=True, eq=False)
class JointPolicy(_PolicyBase):
    """A correlated team policy: a distribution over joint team actions in every state.

    Parameters
    ----------
    probs
        Array ``(S, J)``; rows are distributions over flat joint team actions.
    team_actions
        The members' action counts (``prod == J``).
    """

    probs: NDArray[np.float64]
    team_actions: tuple[int, ...]
    exact_probs: NDArray[np.object_] | None = field(default=None, repr=False)
    kind = "joint"

    @classmethod
    def from_array(cls, probs: Any, team_actions: Sequence[int]) -> "JointPolicy":
        """Validate and build; Fraction entries are kept exactly."""
        t = tuple(int(m) for m in team_actions)
        arr, ex = _as_distributions(probs, what="joint policy")
        if arr.ndim != 2 or arr.shape[1] != math.prod(t):
            raise PolicyValidationError(
                f"joint policy: expected shape [S, {math.prod(t)}], got {list(arr.shape)}")
        return cls(probs=arr, team_actions=t, exact_probs=ex)

    @property
    def n_states(self) -> int:
        return int(self.probs.shape[0])

    @property
    def is_exact(self) -> bool:
        return self.exact_probs is not None

    def joint(self, *, exact: bool = False) -> NDArray[Any]:
        if exact:
            if self.exact_probs is None:
                raise PolicyValidationError("joint policy: has no exact probabilities")
            return self.exact_probs
        return self.probs


@dataclass(frozen=True, eq=False)
class ProductPolicy(_PolicyBase):
    """A decentralized team policy ``pi(a | s) = prod_i pi_i(a_i | s)``.

    Parameters
    ----------
    marginals
        One array per member, shape ``(S, m_i)``: member ``i``'s own mixed action per state.
    """

    marginals: tuple[NDArray[np.float64], ...]
    exact_marginals: tuple[NDArray[np.object_], ...] | None = field(default=None, repr=False)
    kind = "product"

    @classmethod
    def from_arrays(cls, marginals: Sequence[Any]) -> "ProductPolicy":
        """Validate and build; Fraction entries are kept exactly."""
        if len(marginals) == 0:
            raise PolicyValidationError("product policy: needs at least one member")
        fl, ex = [], []
        for i, m in enumerate(marginals):
            a, e = _as_distributions(m, what=f"product policy member {i}")
            if a.ndim != 2:
                raise PolicyValidationError(
                    f"product policy member {i}: expected shape [S, m_{i}], got {list(a.shape)}")
            fl.append(a)
            ex.append(e)
        n_s = {a.shape[0] for a in fl}
        if len(n_s) != 1:
            raise PolicyValidationError("product policy: members disagree on the number of states")
        exact: tuple[NDArray[np.object_], ...] | None = None
        if all(e is not None for e in ex):
            exact = tuple(e for e in ex if e is not None)
        return cls(marginals=tuple(fl), exact_marginals=exact)

    @property
    def team_actions(self) -> tuple[int, ...]:
        return tuple(int(m.shape[1]) for m in self.marginals)

    @property
    def n_states(self) -> int:
        return int(self.marginals[0].shape[0])

    @property
    def is_exact(self) -> bool:
        return self.exact_marginals is not None

    def joint(self, *, exact: bool = False) -> NDArray[Any]:
        if exact:
            if self.exact_marginals is None:
                raise PolicyValidationError("product policy: has no exact probabilities")
            out = self.exact_marginals[0]
            for m in self.exact_marginals[1:]:
                out = (out[:, :, None] * m[:, None, :]).reshape(out.shape[0], -1)
            return out
        out_f = self.marginals[0]
        for mf in self.marginals[1:]:
            out_f = (out_f[:, :, None] * mf[:, None, :]).reshape(out_f.shape[0], -1)
        return out_f


@dataclass(frozen=True, eq=False)
class SignalPolicy(_PolicyBase):
    """Deterministic members' policies ``mu_i(s, z)`` of a shared signal ``z`` with ``K`` levels.

    Parameters
    ----------
    level_probs
        Shape ``(K,)``: the probability of each signal level (the same in every state).
    actions
        Integer array ``(S, K, T)``: the action each member plays in state ``s`` at level ``k``.
    team_actions
        The members' action counts.

    The induced joint distribution is ``pi(a | s) = sum_k level_probs[k] [actions[s, k] == a]``; an
    adversary that does not observe ``z`` faces exactly this distribution.
    """

    level_probs: NDArray[np.float64]
    actions: NDArray[np.int64]
    team_actions: tuple[int, ...]
    exact_level_probs: NDArray[np.object_] | None = field(default=None, repr=False)
    kind = "signal"

    @classmethod
    def from_arrays(cls, level_probs: Any, actions: Any, team_actions: Sequence[int]) -> "SignalPolicy":
        """Validate and build."""
        t = tuple(int(m) for m in team_actions)
        w, ex = _as_distributions(level_probs, what="signal level probabilities")
        if w.ndim != 1:
            raise PolicyValidationError("signal level probabilities: expected a 1-D array")
        try:
            act = np.array(actions)
        except ValueError:
            raise PolicyValidationError("signal policy actions: ragged array") from None
        if act.ndim != 3 or act.shape[1] != w.shape[0] or act.shape[2] != len(t):
            raise PolicyValidationError(
                f"signal policy actions: expected shape [S, {w.shape[0]}, {len(t)}], "
                f"got {list(act.shape)}")
        if act.size and not np.issubdtype(act.dtype, np.integer):
            raise PolicyValidationError("signal policy actions: must be integers")
        act = act.astype(np.int64)
        for i, m in enumerate(t):
            bad = (act[:, :, i] < 0) | (act[:, :, i] >= m)
            if bad.any():
                s, k = np.argwhere(bad)[0].tolist()
                raise PolicyValidationError(
                    f"signal policy actions[{s}][{k}][{i}]: action {act[s, k, i]} not in [0, {m})")
        act.flags.writeable = False
        return cls(level_probs=w, actions=act, team_actions=t, exact_level_probs=ex)

    @property
    def n_levels(self) -> int:
        return int(self.level_probs.shape[0])

    @property
    def n_states(self) -> int:
        return int(self.actions.shape[0])

    @property
    def is_exact(self) -> bool:
        return self.exact_level_probs is not None

    def joint(self, *, exact: bool = False) -> NDArray[Any]:
        n_s = self.n_states
        n_j = math.prod(self.team_actions)
        flat = np.ravel_multi_index(tuple(self.actions[:, :, i] for i in range(len(self.team_actions))),
                                    self.team_actions) if n_s else np.zeros((0, self.n_levels), int)
        if exact:
            if self.exact_level_probs is None:
                raise PolicyValidationError("signal policy: has no exact level probabilities")
            out = np.empty((n_s, n_j), dtype=object)
            out[...] = Fraction(0)
            for s in range(n_s):
                for k in range(self.n_levels):
                    out[s, flat[s, k]] += self.exact_level_probs[k]
            return out
        out_f = np.zeros((n_s, n_j))
        rows = np.repeat(np.arange(n_s), self.n_levels)
        np.add.at(out_f, (rows, flat.reshape(-1)), np.tile(self.level_probs, n_s))
        return out_f


TeamPolicy = Union[JointPolicy, ProductPolicy, SignalPolicy]


@dataclass(frozen=True, eq=False)
class AdversaryPolicy:
    """A stationary mixed adversary policy: ``probs[s, b]``, shape ``(S, B)``."""

    probs: NDArray[np.float64]
    exact_probs: NDArray[np.object_] | None = field(default=None, repr=False)

    @classmethod
    def from_array(cls, probs: Any) -> "AdversaryPolicy":
        arr, ex = _as_distributions(probs, what="adversary policy")
        if arr.ndim != 2:
            raise PolicyValidationError(
                f"adversary policy: expected shape [S, B], got {list(arr.shape)}")
        return cls(probs=arr, exact_probs=ex)

    @classmethod
    def pure(cls, actions: Sequence[int], n_actions: int) -> "AdversaryPolicy":
        """The deterministic policy playing ``actions[s]`` in state ``s`` (exact)."""
        out = np.empty((len(actions), n_actions), dtype=object)
        out[...] = Fraction(0)
        for s, b in enumerate(actions):
            out[s, int(b)] = Fraction(1)
        return cls.from_array(out)

    def check_fits(self, game: TeamGame) -> None:
        if self.probs.shape != (game.n_states, game.adversary_actions):
            raise PolicyValidationError(
                f"adversary policy: shape {list(self.probs.shape)} != "
                f"[{game.n_states}, {game.adversary_actions}]")


def uniform_product_policy(game: TeamGame) -> ProductPolicy:
    """Every member plays uniformly at random in every state (exact)."""
    return ProductPolicy.from_arrays(
        [[[Fraction(1, m)] * m for _ in range(game.n_states)] for m in game.team_actions])
