"""Hypothesis strategies: games and policies valid by construction, and invalid input of every kind.

A :class:`GameSpec` holds a game's data in plain Python (nested lists of Fractions or floats), with
two independent ways out: :meth:`GameSpec.build` (``TeamGame.from_arrays``) and
:meth:`GameSpec.to_json` (a hand-built ``teamgames.game/1`` object), so the file reader can be
checked against the constructor without going through the writer.

``invalid_game_objects()`` draws a valid game object and breaks it in one way; it returns the broken
object, the name of the violation, the exception class expected and a fragment the message must
contain (the key and, where it applies, the index).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

import numpy as np
from hypothesis import settings
from hypothesis import strategies as st

from teamgames.errors import FormatError, GameValidationError, PolicyValidationError
from teamgames.game import TeamGame
from teamgames.policy import JointPolicy, ProductPolicy, SignalPolicy

__all__ = [
    "examples",
    "GameSpec",
    "game_specs",
    "games",
    "team_policies",
    "invalid_game_objects",
    "invalid_policy_objects",
    "GAME_VIOLATIONS",
    "POLICY_VIOLATIONS",
    "jnum",
]


def jnum(x: Any) -> Any:
    """A number as it is written in a file: int, ``"p/q"`` string, or float."""
    if isinstance(x, Fraction):
        return int(x) if x.denominator == 1 else f"{x.numerator}/{x.denominator}"
    return x


def _nest(flat: list[Any], shape: tuple[int, ...]) -> Any:
    if len(shape) == 1:
        return list(flat)
    step = math.prod(shape[1:])
    return [_nest(flat[i * step:(i + 1) * step], shape[1:]) for i in range(shape[0])]


def examples(full: int) -> int:
    """Examples for a test that draws ``full`` of them in the full run (the ``ci`` profile).

    Under another profile, in proportion to its ``max_examples`` (the edit-test loop's ``fast``
    profile: a third), and never fewer than ``min(full, max_examples)``.
    """
    default = settings.default.max_examples
    return max(min(full, default), full * default // settings.get_profile("ci").max_examples)


@dataclass
class GameSpec:
    """A game's data in plain Python; ``exact`` data are Fractions, otherwise floats."""

    states: list[str]
    team_actions: list[int]
    adversary_actions: int
    discount: Any
    initial: Any  # a state name or a list of probabilities
    reward: list[Any]  # flat, C order over (s, a_1..a_T, b)
    transition: dict[tuple[int, ...], Any]  # (s, a_1..a_T, b, s') -> p, nonzero entries
    exact: bool
    sparse: bool

    @property
    def shape(self) -> tuple[int, ...]:
        return (len(self.states), *self.team_actions, self.adversary_actions)

    def dense_transition(self) -> list[Any]:
        zero: Any = Fraction(0) if self.exact else 0.0
        full = (*self.shape, len(self.states))
        flat = [self.transition.get(idx, zero) for idx in itertools.product(*map(range, full))]
        return _nest(flat, full)

    def sparse_entries(self) -> list[list[Any]]:
        return [[*idx, p] for idx, p in sorted(self.transition.items())]

    def build(self) -> TeamGame:
        """The game through the constructor (dense nested lists or the sparse entries)."""
        transition: Any = ({"sparse": self.sparse_entries()} if self.sparse
                           else self.dense_transition())
        return TeamGame.from_arrays(reward=_nest(self.reward, self.shape), transition=transition,
                                    discount=self.discount, initial=self.initial, states=self.states,
                                    name="spec")

    def to_json(self) -> dict[str, Any]:
        """A ``teamgames.game/1`` object written by hand (numbers as ints, "p/q" or floats)."""
        def conv(x: Any) -> Any:
            if isinstance(x, list):
                return [conv(v) for v in x]
            return jnum(x)

        transition: Any = ({"sparse": conv(self.sparse_entries())} if self.sparse
                           else conv(self.dense_transition()))
        return {
            "format": "teamgames.game/1",
            "name": "spec",
            "discount": jnum(self.discount),
            "team_actions": list(self.team_actions),
            "adversary_actions": self.adversary_actions,
            "states": list(self.states),
            "initial": self.initial if isinstance(self.initial, str) else conv(self.initial),
            "reward": conv(_nest(self.reward, self.shape)),
            "transition": transition,
        }


def _fractions(max_denominator: int = 12) -> st.SearchStrategy[Fraction]:
    return st.builds(Fraction, st.integers(-20, 20), st.integers(1, max_denominator))


def _distribution(draw: Any, n: int, *, exact: bool, sub: bool) -> list[Any]:
    """``n`` probabilities summing to 1, or (``sub``) to at most 1 (an extra "end" weight)."""
    k = n + (1 if sub else 0)
    if exact:
        w = draw(st.lists(st.integers(0, 4), min_size=k, max_size=k))
        if sum(w) == 0:
            w[-1 if sub else 0] = 1
        total = sum(w)
        return [Fraction(x, total) for x in w[:n]]
    w = draw(st.lists(st.floats(0, 1, allow_nan=False), min_size=k, max_size=k))
    if sum(w) == 0:
        w[-1 if sub else 0] = 1.0
    total = math.fsum(w)
    out = [x / total for x in w[:n]]
    # keep float rows safely sub-stochastic
    s = math.fsum(out)
    return [x / s for x in out] if s > 1 else out


@st.composite
def game_specs(draw: Any, *, exact: bool | None = None, sparse: bool | None = None,
               max_states: int = 3, max_members: int = 4, max_actions: int = 3,
               max_adversary: int | None = None, max_joint: int = 12) -> GameSpec:
    """Valid games: 1..max_states states, 1..max_members members with 1..max_actions actions each
    (heterogeneous), exact (Fractions) or float data, dense or sparse transitions."""
    ex = draw(st.booleans()) if exact is None else exact
    sp_form = draw(st.booleans()) if sparse is None else sparse
    n_states = draw(st.integers(1, max_states))
    n_members = draw(st.integers(1, max_members))
    team: list[int] = []
    for _ in range(n_members):
        cap = max(1, min(max_actions, max_joint // max(1, math.prod(team))))
        team.append(draw(st.integers(1, cap)))
    b = draw(st.integers(1, max_actions if max_adversary is None else max_adversary))
    states = [f"s{i}" for i in range(n_states)]
    shape = (n_states, *team, b)
    n_cells = math.prod(shape)
    if ex:
        gamma: Any = draw(st.builds(Fraction, st.integers(0, 19), st.just(20)))
        reward: list[Any] = draw(st.lists(_fractions(), min_size=n_cells, max_size=n_cells))
    else:
        gamma = draw(st.floats(0, 0.99, allow_nan=False))
        reward = draw(st.lists(st.floats(-10, 10, allow_nan=False, allow_subnormal=False),
                               min_size=n_cells, max_size=n_cells))
    transition: dict[tuple[int, ...], Any] = {}
    for cell in itertools.product(*map(range, shape)):
        row = _distribution(draw, n_states, exact=ex, sub=True)
        for s2, p in enumerate(row):
            if p != 0:
                transition[(*cell, s2)] = p
    if draw(st.booleans()):
        initial: Any = states[draw(st.integers(0, n_states - 1))]
    else:
        initial = _distribution(draw, n_states, exact=ex, sub=False)
        if not ex and abs(math.fsum(initial) - 1) > 1e-12:
            initial = states[0]
    return GameSpec(states=states, team_actions=team, adversary_actions=b, discount=gamma,
                    initial=initial, reward=reward, transition=transition, exact=ex, sparse=sp_form)


def games(**kwargs: Any) -> st.SearchStrategy[TeamGame]:
    """Valid games (see :func:`game_specs`), built."""
    return game_specs(**kwargs).map(GameSpec.build)


@st.composite
def team_policies(draw: Any, game: TeamGame, *, kind: str | None = None,
                  exact: bool | None = None) -> JointPolicy | ProductPolicy | SignalPolicy:
    """A valid team policy of ``game``'s dimensions: joint, product or signal, exact or float."""
    kd = draw(st.sampled_from(["joint", "product", "signal"])) if kind is None else kind
    ex = draw(st.booleans()) if exact is None else exact
    S, t = game.n_states, game.team_actions
    if kd == "joint":
        probs = [_distribution(draw, game.n_joint, exact=ex, sub=False) for _ in range(S)]
        return JointPolicy.from_array(np.array(probs, dtype=object if ex else float), t)
    if kd == "product":
        margs = [np.array([_distribution(draw, m, exact=ex, sub=False) for _ in range(S)],
                          dtype=object if ex else float) for m in t]
        return ProductPolicy.from_arrays(margs)
    k = draw(st.integers(1, 3))
    w = _distribution(draw, k, exact=ex, sub=False)
    acts = [[[draw(st.integers(0, m - 1)) for m in t] for _ in range(k)] for _ in range(S)]
    return SignalPolicy.from_arrays(np.array(w, dtype=object if ex else float), acts, t)


# ---------------------------------------------------------------------------- invalid input
#: violation -> (exception class, a function of the spec giving the message fragment)
GAME_VIOLATIONS = (
    "format_tag", "format_missing", "unknown_key", "missing_key", "negative_prob",
    "prob_above_one", "row_sum_above_one", "discount_one", "discount_negative", "discount_nan",
    "reward_nan", "reward_bool", "reward_bad_string", "reward_short", "reward_not_list",
    "transition_short", "initial_sum", "initial_unknown", "initial_length", "duplicate_state",
    "team_actions_zero", "adversary_bool", "sparse_width", "sparse_index", "sparse_duplicate",
    "sparse_negative", "sparse_float_index", "sparse_unknown_key", "huge_exponent", "name_number",
)


def _applicable(spec: GameSpec, kind: str) -> bool:
    if kind.startswith("sparse_"):
        return spec.sparse and (kind == "sparse_unknown_key" or bool(spec.transition))
    if kind in ("negative_prob", "prob_above_one", "transition_short"):
        return not spec.sparse
    if kind in ("row_sum_above_one", "duplicate_state"):
        return not (kind == "row_sum_above_one" and spec.sparse) and len(spec.states) >= 2
    return kind != "not_object"



def _first_dense_cell(spec: GameSpec) -> tuple[int, ...]:
    return (0,) * (len(spec.team_actions) + 2)


def _dense_at(obj: Any, idx: tuple[int, ...]) -> Any:
    x = obj
    for i in idx[:-1]:
        x = x[i]
    return x


def _break(spec: GameSpec, obj: dict[str, Any], kind: str) -> tuple[type[Exception], str] | None:
    """Break ``obj`` in place; return (exception, message fragment), or None if not applicable."""
    cell = _first_dense_cell(spec)
    idx_text = ", ".join("0" for _ in cell)
    if kind == "format_tag":
        obj["format"] = "teamgames.game/2"
        return FormatError, "format"
    if kind == "format_missing":
        del obj["format"]
        return FormatError, "format"
    if kind == "unknown_key":
        obj["rewards"] = obj["reward"]
        return FormatError, "rewards"
    if kind == "missing_key":
        del obj["adversary_actions"]
        return FormatError, "adversary_actions"
    if kind in ("negative_prob", "prob_above_one", "row_sum_above_one", "transition_short"):
        if spec.sparse:
            return None
        row = _dense_at(obj["transition"], (*cell, 0))
        if kind == "negative_prob":
            row[0] = "-1/2"
            return GameValidationError, f"transition[{idx_text}, 0]"
        if kind == "prob_above_one":
            row[0] = 1.5
            return GameValidationError, f"transition[{idx_text}, 0]"
        if kind == "row_sum_above_one":
            if len(row) < 2:
                return None
            row[0], row[1] = 1, "1/2"
            return GameValidationError, f"transition[{idx_text}]"
        row.pop()
        return FormatError, f"transition[{idx_text}]"
    if kind == "discount_one":  # 1 is refused for a game that can loop: give state 0 a self-loop
        obj["discount"] = 1
        if spec.sparse:
            width = len(spec.team_actions) + 2
            rest = [e for e in obj["transition"]["sparse"] if list(e[:width]) != [0] * width]
            obj["transition"]["sparse"] = [[0] * (width + 1) + [1], *rest]
        else:
            row = _dense_at(obj["transition"], (*cell, 0))
            row[:] = [1] + [0] * (len(row) - 1)
        return GameValidationError, "discount"
    if kind == "discount_negative":
        obj["discount"] = "-1/10"
        return GameValidationError, "discount"
    if kind == "discount_nan":
        obj["discount"] = float("nan")
        return FormatError, "discount"
    if kind in ("reward_nan", "reward_bool", "reward_bad_string", "huge_exponent"):
        row = _dense_at(obj["reward"], cell)
        row[0] = {"reward_nan": float("inf"), "reward_bool": True, "reward_bad_string": "1/x",
                  "huge_exponent": "1e999999999"}[kind]
        return FormatError, f"reward[{idx_text}]"
    if kind == "reward_short":
        _dense_at(obj["reward"], cell).pop()
        return FormatError, f"reward[{', '.join('0' for _ in cell[:-1])}]"
    if kind == "reward_not_list":
        obj["reward"] = 0
        return FormatError, "reward"
    if kind == "initial_sum":
        obj["initial"] = ["1/2"] + [0] * (len(spec.states) - 1)
        return GameValidationError, "initial"
    if kind == "initial_unknown":
        obj["initial"] = "nowhere"
        return GameValidationError, "initial"
    if kind == "initial_length":
        obj["initial"] = [1] + [0] * len(spec.states)
        return FormatError, "initial"
    if kind == "duplicate_state":
        if len(spec.states) < 2:
            return None
        obj["states"][1] = obj["states"][0]
        return FormatError, "states[1]"
    if kind == "team_actions_zero":
        obj["team_actions"][0] = 0
        return FormatError, "team_actions[0]"
    if kind == "adversary_bool":
        obj["adversary_actions"] = True
        return FormatError, "adversary_actions"
    if kind == "name_number":
        obj["name"] = 3
        return FormatError, "name"
    if kind.startswith("sparse_"):
        if not spec.sparse:
            return None
        entries = obj["transition"]["sparse"]
        if kind == "sparse_unknown_key":
            obj["transition"]["dense"] = []
            return FormatError, "transition.dense"
        if not entries:
            return None
        if kind == "sparse_width":
            entries[0].pop(0)
            return FormatError, "transition.sparse[0]"
        if kind == "sparse_index":
            entries[0][0] = len(spec.states)
            return FormatError, "transition.sparse[0][0]"
        if kind == "sparse_float_index":
            entries[0][1] = 0.0
            return FormatError, "transition.sparse[0][1]"
        if kind == "sparse_negative":
            entries[0][-1] = "-1/3"
            return GameValidationError, f"transition.sparse[0][{len(entries[0]) - 1}]"
        entries.append(list(entries[0]))
        return FormatError, f"transition.sparse[{len(entries) - 1}]"
    raise AssertionError(kind)


@st.composite
def invalid_game_objects(draw: Any) -> tuple[Any, str, type[Exception], str]:
    """A ``teamgames.game/1`` object broken in exactly one way (see :data:`GAME_VIOLATIONS`)."""
    spec = draw(game_specs(max_states=2, max_members=3, max_actions=2))
    kind = draw(st.sampled_from([k for k in GAME_VIOLATIONS if _applicable(spec, k)]))
    obj = spec.to_json()
    result = _break(spec, obj, kind)
    assert result is not None
    exc, fragment = result
    return obj, kind, exc, fragment


POLICY_VIOLATIONS = (
    "format_tag", "kind", "unknown_key", "missing_key", "team_actions", "unknown_state",
    "missing_state", "sum", "negative", "shape", "bool", "signal_action_range",
    "signal_action_float", "signal_levels_sum", "run_missing_policy",
)


@st.composite
def invalid_policy_objects(draw: Any) -> tuple[Any, TeamGame, str, type[Exception], str]:
    """A ``teamgames.policy/1`` object (valid for a drawn game) broken in exactly one way.

    Returns ``(object, game, violation, exception class, message fragment)``.
    """
    game = draw(games(max_states=2, max_members=2, max_actions=3))
    kind_name = draw(st.sampled_from(["joint", "product", "signal"]))
    s0 = game.states[0]
    t = list(game.team_actions)
    if kind_name == "joint":
        probs = {nm: _nest([Fraction(1, game.n_joint)] * game.n_joint, tuple(t)) for nm in game.states}
        obj: dict[str, Any] = {"format": "teamgames.policy/1", "kind": "joint", "team_actions": t,
                               "probabilities": {k: _jsonify(v) for k, v in probs.items()}}
    elif kind_name == "product":
        obj = {"format": "teamgames.policy/1", "kind": "product", "team_actions": t,
               "probabilities": {nm: [[jnum(Fraction(1, m))] * m for m in t] for nm in game.states}}
    else:
        obj = {"format": "teamgames.policy/1", "kind": "signal", "team_actions": t,
               "level_probabilities": ["1/2", "1/2"],
               "actions": {nm: [[0] * len(t), [m - 1 for m in t]] for nm in game.states}}
    options = [v for v in POLICY_VIOLATIONS
               if not (v.startswith("signal_") and kind_name != "signal")
               and not (v in ("sum", "negative", "shape", "bool") and kind_name == "signal")]
    violation = draw(st.sampled_from(options))
    key = "actions" if kind_name == "signal" else "probabilities"
    if violation == "format_tag":
        obj["format"] = "teamgames.game/1"
        return obj, game, violation, FormatError, "format"
    if violation == "kind":
        obj["kind"] = "mixed"
        return obj, game, violation, FormatError, "kind"
    if violation == "unknown_key":
        obj["probs"] = 1
        return obj, game, violation, FormatError, "probs"
    if violation == "missing_key":
        del obj["team_actions"]
        return obj, game, violation, FormatError, "team_actions"
    if violation == "team_actions":
        obj["team_actions"] = t + [2]
        return obj, game, violation, PolicyValidationError, "team_actions"
    if violation == "unknown_state":
        obj[key]["elsewhere"] = obj[key][s0]
        return obj, game, violation, PolicyValidationError, "'elsewhere'"
    if violation == "missing_state":
        del obj[key][s0]
        return obj, game, violation, PolicyValidationError, repr(s0)
    if violation == "run_missing_policy":
        return ({"format": "teamgames.run/1", "result": obj}, game, violation, FormatError, "policy")
    if violation == "signal_action_range":
        obj["actions"][s0][1][0] = t[0]
        return obj, game, violation, PolicyValidationError, f"actions[{s0!r}][1][0]"
    if violation == "signal_action_float":
        obj["actions"][s0][0][0] = 0.0
        return obj, game, violation, FormatError, f"actions[{s0!r}][0][0]"
    if violation == "signal_levels_sum":
        obj["level_probabilities"] = ["1/2", "1/3"]
        return obj, game, violation, PolicyValidationError, "level_probabilities"
    # probability violations on the first state's first distribution
    if kind_name == "joint":
        cell: Any = obj["probabilities"][s0]
        path = []
        while isinstance(cell[0], list):
            cell = cell[0]
            path.append(0)
        where = f"probabilities[{s0!r}]"
    else:
        cell = obj["probabilities"][s0][0]
        where = f"probabilities[{s0!r}][0]"
    if violation == "sum":
        cell[0] = "7"
        return obj, game, violation, PolicyValidationError, where
    if violation == "negative":
        cell[0] = -0.5
        return obj, game, violation, PolicyValidationError, where
    if violation == "bool":
        cell[0] = False
        return obj, game, violation, FormatError, where
    cell.append(0)  # shape
    return obj, game, violation, FormatError, where


def _jsonify(x: Any) -> Any:
    if isinstance(x, list):
        return [_jsonify(v) for v in x]
    return jnum(x)


# =============================================================================================
# Section: solvers (correlated solver, worst-case evaluation) -- maintained with
# teamgames/correlated.py and teamgames/evaluate/; tests/test_correlated.py, test_evaluate.py
# =============================================================================================

import teamgames as _tg  # noqa: E402

__all__ += ["solver_games", "rational_games", "joint_policies", "adversary_policies",
            "chain_parameters", "FLOAT_DISCOUNTS"]

#: Discounts used for float solver games: moderate, so that reference iterations in tests are quick.
FLOAT_DISCOUNTS = (0.0, 0.3, 0.5, 0.8, 0.9)


@st.composite
def solver_games(draw: Any, *, max_states: int = 4, max_members: int = 3, max_actions: int = 3,
                 max_adversary: int = 3, allow_ending: bool = True) -> TeamGame:
    """A small seeded random float game (dense transitions), valid by construction.

    Sizes, discount, the probability that a step ends the game, the reward range and the seed are
    drawn; the game itself is :func:`teamgames.random_game` with that seed.
    """
    n_states = draw(st.integers(1, max_states))
    members = draw(st.integers(1, max_members))
    team = [draw(st.integers(1, max_actions)) for _ in range(members)]
    adv = draw(st.integers(1, max_adversary))
    gamma = draw(st.sampled_from(FLOAT_DISCOUNTS))
    end = draw(st.sampled_from((0.0, 0.0, 0.1, 0.5))) if allow_ending else 0.0
    seed = draw(st.integers(0, 2**31 - 1))
    low = draw(st.sampled_from((0.0, -1.0)))
    return _tg.random_game(n_states, team, adv, gamma=gamma, end_probability=end, reward_low=low,
                           reward_high=1.0, rng=seed)


@st.composite
def rational_games(draw: Any, *, max_states: int = 3, max_members: int = 2, max_actions: int = 2,
                   max_adversary: int = 2) -> TeamGame:
    """A small game with exact rational data: integer rewards, rational sub-stochastic rows.

    Every transition row is a vector of small integer weights divided by their sum, one weight
    standing for "the game ends", so rows are exact and sum to at most one.
    """
    n_states = draw(st.integers(1, max_states))
    members = draw(st.integers(1, max_members))
    team = tuple(draw(st.integers(1, max_actions)) for _ in range(members))
    adv = draw(st.integers(1, max_adversary))
    gamma = Fraction(draw(st.integers(0, 9)), 10)
    shape = (n_states, *team, adv)
    n_rows = int(np.prod(shape))
    rewards = draw(st.lists(st.integers(-3, 3), min_size=n_rows, max_size=n_rows))
    reward = np.array([Fraction(r) for r in rewards], dtype=object).reshape(shape)
    trans = np.empty((n_rows, n_states), dtype=object)
    for row in range(n_rows):
        w = draw(st.lists(st.integers(0, 3), min_size=n_states + 1, max_size=n_states + 1))
        total = sum(w)
        if total == 0:
            w[-1], total = 1, 1
        for s2 in range(n_states):
            trans[row, s2] = Fraction(w[s2], total)
    return TeamGame.from_arrays(reward=reward, transition=trans.reshape(*shape, n_states),
                                discount=gamma, initial=0)


def _weights_rows(draw: Any, n_rows: int, width: int, exact: bool) -> np.ndarray:
    rows = []
    for _ in range(n_rows):
        w = draw(st.lists(st.integers(0, 4), min_size=width, max_size=width))
        if sum(w) == 0:
            w[0] = 1
        total = sum(w)
        rows.append([Fraction(v, total) for v in w] if exact else [v / total for v in w])
    if exact:
        return np.array(rows, dtype=object)
    arr = np.array(rows, dtype=float)
    return arr / arr.sum(axis=1, keepdims=True)


@st.composite
def joint_policies(draw: Any, game: TeamGame, *, exact: bool = False) -> JointPolicy:
    """A joint team policy for ``game`` (random weights; exact Fractions when ``exact``)."""
    return JointPolicy.from_array(_weights_rows(draw, game.n_states, game.n_joint, exact),
                                  game.team_actions)


@st.composite
def adversary_policies(draw: Any, game: TeamGame, *, exact: bool = False) -> Any:
    """A stationary mixed adversary policy for ``game``."""
    from teamgames.policy import AdversaryPolicy

    return AdversaryPolicy.from_array(_weights_rows(draw, game.n_states, game.adversary_actions, exact))


#: Parameters of the paper's chain family for exact closed-form checks: (m, n, k, gamma).
chain_parameters = st.tuples(st.integers(1, 3), st.integers(2, 3), st.integers(1, 4),
                             st.fractions(min_value=0, max_value=Fraction(19, 20), max_denominator=20))

# ============================================================================ end: solvers section
