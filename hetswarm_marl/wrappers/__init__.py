"""Single-agent views of the multi-agent env for SB3, and residual action composition.

Wrapper order for training: env -> ``SingleAgentEnv`` -> ``ResidualActionWrapper`` (residual
mode) -> ``ActionRepeat`` (optional; ``GatedRepeat`` for a threat-gated residual) -> Monitor
-> VecNormalize. Partner and base policies are objects with the ``agents.base.Policy`` shape;
they always see raw observations.
"""

from hetswarm_marl.wrappers.gate import GatedRepeat, GateParams, ThreatGate
from hetswarm_marl.wrappers.repeat import ActionRepeat
from hetswarm_marl.wrappers.residual import (
    ResidualActionWrapper,
    compose,
    residual_observation_space,
)
from hetswarm_marl.wrappers.single_agent import REWARD_MODES, SingleAgentEnv
from hetswarm_marl.wrappers.threat_view import ThreatView

__all__ = [
    "REWARD_MODES",
    "ActionRepeat",
    "GateParams",
    "GatedRepeat",
    "ResidualActionWrapper",
    "SingleAgentEnv",
    "ThreatGate",
    "ThreatView",
    "compose",
    "residual_observation_space",
]
