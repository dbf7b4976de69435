"""Policies for HetSwarm agents: the paper's expert, a CBS baseline, SB3 models, residuals.

Every policy satisfies ``agents.base.Policy`` (the shape of SB3's ``predict``).
"""

from agents import registration  # noqa: F401  (Gymnasium ids of the single-agent views)
from agents.base import Policy

__all__ = ["Policy"]
