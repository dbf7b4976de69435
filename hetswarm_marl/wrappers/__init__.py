"""Generic single-agent views of the multi-agent env (for SB3 and other Gymnasium learners).

``SingleAgentEnv``: one learner agent, the others driven by partner policies (objects with the
``agents.base.Policy`` shape; they always see raw observations). ``ActionRepeat``: hold each
action for ``k`` env steps. Learner-side features built on these (residual composition, the
threat gate and view) live with the learners in ``agents.residual``.

``hetswarm_marl.wrappers.vec_single_agent.SingleAgentVecEnv``: the learner over the N worlds of
a ``vector_env`` as a Stable-Baselines3 ``VecEnv`` (partners predicting in batch); imported
from its module only, as it needs stable-baselines3.
"""

from hetswarm_marl.wrappers.repeat import ActionRepeat
from hetswarm_marl.wrappers.single_agent import REWARD_MODES, PartnerPolicy, SingleAgentEnv

__all__ = ["REWARD_MODES", "ActionRepeat", "PartnerPolicy", "SingleAgentEnv"]
