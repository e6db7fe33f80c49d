"""Tests of teamgames.env: the PettingZoo API, seeding, the hidden signal, termination."""

from __future__ import annotations

import numpy as np
import pytest
from pettingzoo.test import parallel_api_test

import teamgames as tg
from teamgames.env import ADVERSARY, TeamGameEnv
from teamgames.errors import GameValidationError


@pytest.mark.parametrize("signal,observe", [(1, True), (3, True), (3, False)])
def test_parallel_api(signal: int, observe: bool) -> None:
    env = TeamGameEnv(tg.chain(2, 3, 3, "9/10"), signal=signal, observe_signal=observe, max_steps=30)
    parallel_api_test(env, num_cycles=300)


def test_parallel_api_random_game_with_endings() -> None:
    g = tg.random_game(4, [2, 3], 2, rng=0, end_probability=0.1)
    parallel_api_test(TeamGameEnv(g, signal=2), num_cycles=300)


def _rollout(env: TeamGameEnv, seed: int, steps: int) -> list[tuple]:
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng(123)
    out = []
    for _ in range(steps):
        if not env.agents:
            obs, _ = env.reset()
        acts = {a: int(rng.integers(env.action_space(a).n)) for a in env.agents}
        obs, rew, term, trunc, info = env.step(acts)
        out.append((tuple(np.asarray(obs[a]).tolist() for a in sorted(obs)),
                    tuple(rew[a] for a in sorted(rew))))
    return out


def test_seeded_resets_reproduce() -> None:
    g = tg.random_game(4, [2, 2], 3, rng=1, end_probability=0.05)
    a = _rollout(TeamGameEnv(g, signal=4), 11, 200)
    b = _rollout(TeamGameEnv(g, signal=4), 11, 200)
    assert a == b


def test_adversary_never_observes_the_signal() -> None:
    g = tg.chain(2, 3, 3, "9/10")
    env = TeamGameEnv(g, signal=5, max_steps=50)
    obs, infos = env.reset(seed=0)
    levels = set()
    rng = np.random.default_rng(0)
    for _ in range(400):
        if not env.agents:
            obs, infos = env.reset()
        # the adversary's observation is the state, the members' is (state, z)
        adv = obs[ADVERSARY]
        assert env.observation_space(ADVERSARY).contains(adv)
        assert np.ndim(adv) == 0 and int(adv) == env.state_index
        for i in range(g.n_members):
            m = obs[f"member_{i}"]
            assert int(m[0]) == env.state_index and int(m[1]) == env.signal_level
        levels.add(env.signal_level)
        assert "z" not in str(infos[ADVERSARY]) and set(infos[ADVERSARY]) == {"state"}
        acts = {a: int(rng.integers(env.action_space(a).n)) for a in env.agents}
        obs, _, _, _, infos = env.step(acts)
    assert levels == set(range(5))  # the signal varied while the adversary saw only the state


def test_termination_truncation_and_rewards() -> None:
    g = tg.chain(2, 3, 1, "1/2")  # one state: agreement pays 1 and ends the game
    env = TeamGameEnv(g, max_steps=3)
    env.reset(seed=0)
    _, rew, term, trunc, _ = env.step({"member_0": 1, "member_1": 1, ADVERSARY: 1})
    assert rew == {"member_0": 1.0, "member_1": 1.0, ADVERSARY: -1.0}
    assert all(term.values()) and not any(trunc.values()) and env.agents == []
    env.reset(seed=0)
    for _ in range(3):
        _, rew, term, trunc, _ = env.step({"member_0": 0, "member_1": 1, ADVERSARY: 0})
        assert rew["member_0"] == 0.0 and not any(term.values())
    assert all(trunc.values()) and env.agents == []
    with pytest.raises(GameValidationError):
        env.step({"member_0": 0, "member_1": 0, ADVERSARY: 0})
    env.reset(seed=0)
    with pytest.raises(GameValidationError):
        env.step({"member_0": 2, "member_1": 0, ADVERSARY: 0})
    with pytest.raises(GameValidationError):
        TeamGameEnv(g, max_steps=0)
