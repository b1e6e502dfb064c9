"""rliac_eval: metrics, methods, exploration simulator and leaderboards for RL-IAC."""

from __future__ import annotations

from rliac_data import __version__

__all__ = ["__version__"]
