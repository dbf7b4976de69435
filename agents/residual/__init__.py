"""Residual learners: a trained correction on top of a base policy (the expert).

Learner-side, failure-task features (their defaults quote the failure family's speeds); the
env library ``hetswarm_marl`` knows nothing of them.

- ``compose``: the composition rule and the deployed ``ResidualPolicy`` (``HeldPolicy``: a
  decision held for ``repeat`` calls, shared with ``agents.sb3.SB3Policy``);
- ``gate``: ``ThreatGate`` / ``GateParams``, open only while a fast obstacle is close;
- ``threat_view``: ``ThreatView``, the compact goal-frame input of a threat residual;
- ``threat_check``: ``ThreatCheckDrone``, a scripted correction of the expert drone against
  fast obstacles (``expert+check`` in eval): the baseline and teacher of a drone residual;
- ``wrappers``: the Gymnasium wrappers that train them (``ResidualActionWrapper``,
  ``GatedRepeat``), above ``hetswarm_marl.wrappers.SingleAgentEnv``;
- ``vec``: ``ResidualVecAdapter``, the residual composition for the batched single-agent
  env of a vector env (``hetswarm_marl.wrappers.vec_single_agent``).
"""

from agents.residual.compose import (
    HeldPolicy,
    ResidualPolicy,
    compose,
    residual_observation_space,
    single_observation,
)
from agents.residual.gate import GateParams, ThreatGate
from agents.residual.threat_check import ThreatCheckDrone, ThreatCheckParams
from agents.residual.threat_view import ThreatView
from agents.residual.vec import ResidualVecAdapter
from agents.residual.wrappers import GatedRepeat, ResidualActionWrapper

__all__ = [
    "GateParams",
    "GatedRepeat",
    "HeldPolicy",
    "ResidualActionWrapper",
    "ResidualPolicy",
    "ResidualVecAdapter",
    "ThreatCheckDrone",
    "ThreatCheckParams",
    "ThreatGate",
    "ThreatView",
    "compose",
    "residual_observation_space",
    "single_observation",
]
