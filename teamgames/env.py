"""A PettingZoo ``ParallelEnv`` for any :class:`~teamgames.game.TeamGame`.

Agents ``member_0 .. member_{T-1}`` (the team) and ``adversary`` act simultaneously each step.  Every
team member receives the game's reward ``r(s, a, b)``, the adversary ``-r``.  Rows of the transition
that sum to less than one end the episode with the missing probability (``terminations``);
``max_steps`` truncates it (``truncations``).

Observations: the adversary observes the state index (``Discrete(S)``).  With
``signal=K > 1`` and ``observe_signal=True`` every team member observes ``(state, z)``
(``MultiDiscrete([S, K])``), where ``z`` is drawn each step, uniformly on ``K`` levels, from a
generator the team shares (the paper's Section 4.2); the adversary's observation and info never
contain it.  Otherwise members observe the state only.

Resets are seeded (``reset(seed=...)`` seeds the environment's and the signal's generators), so a
seed fixes an episode given the agents' actions.

Examples
--------
>>> import teamgames as tg
>>> env = TeamGameEnv(tg.prop1(2, 3, "1/2"), signal=4, max_steps=10)
>>> obs, infos = env.reset(seed=0)
>>> sorted(obs), env.observation_space("adversary")
(['adversary', 'member_0', 'member_1'], Discrete(2))
>>> obs["member_0"].tolist()[0], int(obs["adversary"])
(0, 0)
"""

from __future__ import annotations

import functools
from typing import Any

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

from .errors import GameValidationError
from .game import TeamGame
from .learning._batch import BatchSimulator
from .learning.signal import SharedSignal

__all__ = ["TeamGameEnv", "ADVERSARY"]

#: The adversary's agent name.
ADVERSARY = "adversary"


class TeamGameEnv(ParallelEnv):  # type: ignore[misc]
    """PettingZoo parallel environment of a team game.

    Parameters
    ----------
    game
        The game.
    signal
        ``K``, the levels of the shared signal (1: none).
    observe_signal
        Whether team members observe ``z`` (when ``K > 1``).
    max_steps
        Truncate episodes after this many steps (None: never).
    """

    metadata = {"name": "teamgames_v0", "render_modes": []}

    def __init__(self, game: TeamGame, *, signal: int = 1, observe_signal: bool = True,
                 max_steps: int | None = 100) -> None:
        if not isinstance(game, TeamGame):
            raise GameValidationError(f"game: expected a TeamGame, got {type(game).__name__}")
        if max_steps is not None and int(max_steps) < 1:
            raise GameValidationError(f"max_steps: expected an integer >= 1 or None, got {max_steps!r}")
        self.game = game
        self.levels = int(signal)
        SharedSignal(self.levels)  # validates
        self.observe_signal = bool(observe_signal) and self.levels > 1
        self.max_steps = None if max_steps is None else int(max_steps)
        T = game.n_members
        self.possible_agents = [f"member_{i}" for i in range(T)] + [ADVERSARY]
        self.agents: list[str] = []
        self._sim = BatchSimulator(game)
        self._rng = np.random.default_rng()
        self._signal = SharedSignal(self.levels, rng=np.random.default_rng())
        self.state_index = 0
        self.signal_level = 0
        self.steps = 0
        self.render_mode = None

    # ------------------------------------------------------------------ spaces
    @functools.cache  # noqa: B019 - spaces must be the same object every call
    def observation_space(self, agent: str) -> spaces.Space:  # type: ignore[override]
        S = self.game.n_states
        if agent != ADVERSARY and self.observe_signal:
            return spaces.MultiDiscrete([S, self.levels])
        return spaces.Discrete(S)

    @functools.cache  # noqa: B019
    def action_space(self, agent: str) -> spaces.Space:  # type: ignore[override]
        if agent == ADVERSARY:
            return spaces.Discrete(self.game.adversary_actions)
        i = self.possible_agents.index(agent)
        return spaces.Discrete(self.game.team_actions[i])

    # ------------------------------------------------------------------ dynamics
    def _observe(self, agent: str) -> Any:
        if agent != ADVERSARY and self.observe_signal:
            return np.array([self.state_index, self.signal_level], dtype=np.int64)
        return np.int64(self.state_index)

    def _observations(self) -> dict[str, Any]:
        return {a: self._observe(a) for a in self.agents}

    def _infos(self) -> dict[str, dict[str, Any]]:
        return {a: {"state": self.game.states[self.state_index]} for a in self.agents}

    def reset(self, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[dict[str, Any], dict[str, dict[str, Any]]]:
        if seed is not None:
            ss = np.random.SeedSequence(int(seed))
            env_ss, sig_ss = ss.spawn(2)
            self._rng = np.random.default_rng(env_ss)
            self._signal = SharedSignal(self.levels, rng=np.random.default_rng(sig_ss))
        self.agents = list(self.possible_agents)
        self.steps = 0
        self.state_index = int(self._sim.initial_states(1, self._rng)[0])
        self.signal_level = int(self._signal.draw(1)[0])
        return self._observations(), self._infos()

    def step(self, actions: dict[str, Any]) -> tuple[dict[str, Any], dict[str, float], dict[str, bool],
                                                      dict[str, bool], dict[str, dict[str, Any]]]:
        if not self.agents:
            raise GameValidationError("step: the episode is over; call reset()")
        T = self.game.n_members
        missing = [a for a in self.agents if a not in actions]
        if missing:
            raise GameValidationError(f"actions: missing an action for {missing[0]!r}")
        team = []
        for i in range(T):
            a = int(actions[f"member_{i}"])
            if not 0 <= a < self.game.team_actions[i]:
                raise GameValidationError(f"actions['member_{i}']: {a} is not in [0, {self.game.team_actions[i]})")
            team.append(a)
        b = int(actions[ADVERSARY])
        if not 0 <= b < self.game.adversary_actions:
            raise GameValidationError(f"actions['adversary']: {b} is not in [0, {self.game.adversary_actions})")
        j = int(np.ravel_multi_index(tuple(team), self.game.team_actions))
        r, nxt, ended = self._sim.step(np.array([self.state_index]), np.array([j]), np.array([b]),
                                       self._rng)
        reward = float(r[0])
        self.steps += 1
        done = bool(ended[0])
        trunc = (not done) and self.max_steps is not None and self.steps >= self.max_steps
        if not done:
            self.state_index = int(nxt[0])
        self.signal_level = int(self._signal.draw(1)[0])
        obs = self._observations()
        rewards = {a: (-reward if a == ADVERSARY else reward) for a in self.agents}
        terms = {a: done for a in self.agents}
        truncs = {a: trunc for a in self.agents}
        infos = self._infos()
        if done or trunc:
            self.agents = []
        return obs, rewards, terms, truncs, infos

    def render(self) -> None:
        return None

    def close(self) -> None:
        return None

    def state(self) -> np.ndarray:
        """The global state index (the signal is not part of the game's state)."""
        return np.array([self.state_index], dtype=np.int64)
