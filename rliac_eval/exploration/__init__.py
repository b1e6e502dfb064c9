"""Exploration benchmark of RL-IAC: navigation graph, meta-learner, strategies, simulator.

The regions themselves (layouts, the grid region builder, the reference
region files) are the core's, :mod:`rliac_data.regions`. Modules:
:mod:`.navigation` (the navigation graph and its action table),
:mod:`.metalearner` (error history, learning progress), :mod:`.strategies`
(RL-IAC and baselines, one registry), :mod:`.environment` (what the robot
explores), :mod:`.pixels` (cached features and labels), :mod:`.learners`,
:mod:`.simulator` (the semi-simulated loop), :mod:`.logs`, :mod:`.curves`,
:mod:`.render` and :mod:`.runner` (parallel, resumable experiments).
"""

from __future__ import annotations

from rliac_eval.exploration.environment import Environment
from rliac_eval.exploration.metalearner import MetaLearner, learning_progress
from rliac_eval.exploration.navigation import ActionTable, navigation_graph
from rliac_eval.exploration.simulator import CostModel, SimulationConfig, simulate
from rliac_eval.exploration.strategies import STRATEGIES, Strategy, make_strategy

__all__ = [
    "STRATEGIES",
    "ActionTable",
    "CostModel",
    "Environment",
    "MetaLearner",
    "SimulationConfig",
    "Strategy",
    "learning_progress",
    "make_strategy",
    "navigation_graph",
    "simulate",
]
