"""Shared pieces of the MARL-library examples (issue 7).

``make_parallel_env`` builds the hetswarm_v0 ParallelEnv with a short time limit for quick runs;
``NumericInfos`` turns the env's infos into fixed-shape numbers, which tensor-based libraries
(TorchRL, BenchMARL) need: they turn every info entry into a tensor and cannot take ``None``
or strings (``termination_reason``, ``collided_with``).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from pettingzoo.utils.wrappers import BaseParallelWrapper

import hetswarm_marl
from hetswarm_marl.scenarios import family_config

# Codes of infos[agent]["termination_reason"] (0: the episode goes on).
TERMINATION_REASONS = ("goal", "collision", "out_of_arena", "link_broken", "time_limit")
# Codes of infos[agent]["collided_with"] (0: nothing).
COLLISION_KINDS = ("tall", "low", "drone", "rover", "ground")


def make_parallel_env(
    scenario: str = "dynamic", time_limit_s: float | None = None, **kwargs: Any
) -> hetswarm_marl.envs.parallel_env.HetSwarmParallelEnv:
    """The ParallelEnv; ``time_limit_s`` shortens the episodes of a scenario family."""
    if time_limit_s is not None:
        scenario = family_config(scenario, time_limit_s=time_limit_s)
    return hetswarm_marl.parallel_env(scenario=scenario, **kwargs)


def _code(value: Any, names: tuple[str, ...]) -> float:
    if value is None:
        return 0.0
    try:
        return float(names.index(value) + 1)
    except ValueError:
        return float(len(names) + 1)


class NumericInfos(BaseParallelWrapper):
    """ParallelEnv wrapper whose infos hold only float32 arrays of fixed shape.

    ``termination_reason`` and ``collided_with`` become codes (see ``TERMINATION_REASONS`` and
    ``COLLISION_KINDS``), ``link_length`` (NaN for drones) becomes 0 for drones, booleans
    become 0/1. Observations, rewards and spaces pass through unchanged, and so do
    ``state()`` and ``state_space``.
    """

    @property
    def metadata(self) -> dict[str, Any]:  # ParallelEnv declares it, so __getattr__ misses it
        return self.env.metadata

    @property
    def possible_agents(self) -> list[str]:
        return self.env.possible_agents

    @property
    def agents(self) -> list[str]:
        return self.env.agents

    @property
    def observation_spaces(self):
        return self.env.observation_spaces

    @property
    def action_spaces(self):
        return self.env.action_spaces

    @property
    def state_space(self):
        return self.env.state_space

    def reset(self, seed: int | None = None, options: dict | None = None):
        obs, infos = self.env.reset(seed=seed, options=options)
        return obs, self._numeric(infos)

    def step(self, actions):
        obs, rew, term, trunc, infos = self.env.step(actions)
        return obs, rew, term, trunc, self._numeric(infos)

    @staticmethod
    def _numeric(infos: dict[str, dict[str, Any]]) -> dict[str, dict[str, np.ndarray]]:
        out = {}
        for agent, info in infos.items():
            link = float(info.get("link_length", 0.0))
            clearance = float(info.get("min_clearance", 0.0))
            out[agent] = {
                "termination_reason": np.float32(
                    _code(info.get("termination_reason"), TERMINATION_REASONS)
                ),
                "collided_with": np.float32(_code(info.get("collided_with"), COLLISION_KINDS)),
                "at_goal": np.float32(bool(info.get("at_goal", False))),
                "goal_distance": np.float32(info.get("goal_distance", 0.0)),
                "min_clearance": np.float32(clearance if np.isfinite(clearance) else 1e3),
                "link_length": np.float32(link if np.isfinite(link) else 0.0),
                "position": np.asarray(info["position"], np.float32),
                "velocity": np.asarray(info["velocity"], np.float32),
            }
        return out
