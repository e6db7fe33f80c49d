"""Tabular team learners with and without a shared signal ``z``, measured exactly.

See :mod:`teamgames.learning.qlearning` (independent Q-learning on ``Q_i(s, z, a_i)`` with the
paper's mutual-information term), :mod:`teamgames.learning.policy_gradient` (independent policy
gradient against a best-responding adversary, reaching the decentralized value without a signal),
:mod:`teamgames.learning.adversaries` (adversary and mistake models) and
:mod:`teamgames.learning.experiment` (the paper's NP / VA / GV / GM experiment).  On game trees:
:mod:`teamgames.learning.tree_learners` (Monte-Carlo learners on the members' information sets,
with no signal, a shared ``z`` per episode or a fresh ``z`` per decision) and
:mod:`teamgames.learning.tree_play` (sampled episodes and the tree adversaries).
"""

from __future__ import annotations

from .adversaries import (
    ADVERSARIES,
    BestResponseAdversary,
    LearningAdversary,
    MistakeModel,
    UniformAdversary,
    make_adversary,
)
from .policy_gradient import train_pg
from .qlearning import QConfig, greedy_signal_policy, train_q
from .result import LearningResult
from .run import LEARNERS, equilibrium_values, learn
from .signal import SharedSignal

__all__ = [
    "ADVERSARIES",
    "BestResponseAdversary",
    "LEARNERS",
    "LearningAdversary",
    "LearningResult",
    "MistakeModel",
    "SharedSignal",
    "UniformAdversary",
    "equilibrium_values",
    "greedy_signal_policy",
    "learn",
    "make_adversary",
    "train_pg",
    "QConfig",
    "train_q",
]
