"""One learner agent of a PettingZoo ``ParallelEnv`` as a Gymnasium env; partners are policies.

``SingleAgentEnv(env, learner="drone_0", partners={"rover_0": policy})`` exposes the learner's
observation and action spaces. Every other live agent is driven by its partner policy, which sees
that agent's *raw* observation (the wrapper sits directly on the env, below any normalisation).
Partners are any objects with ``predict(obs) -> (action, state)`` and ``reset()`` (the
``agents.base.Policy`` protocol); this module does not import ``agents``.

The reward is the learner's own env reward (``reward="agent"``) or the sum over the team
(``reward="team"``, which also charges a teammate's collision). ``info`` is the learner's env info
plus ``is_success`` (team reached the goal) at the end of an episode and ``team_rewards``.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Mapping
from typing import Any, Protocol

import gymnasium as gym
import numpy as np

from hetswarm_marl.envs.actions import numeric_array
from hetswarm_marl.envs.infos import termination_reason_name

log = logging.getLogger(__name__)

REWARD_MODES = ("agent", "team")


class PartnerPolicy(Protocol):
    """What a partner must offer: a structural mirror of ``agents.base.Policy``, the project's
    one policy protocol (``hetswarm_marl`` never imports ``agents``, so it cannot name it;
    ``tests/agents/residual/test_layout.py`` checks that the two declare the same methods)."""

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]: ...

    def reset(self) -> None: ...


ScenarioSampler = Callable[[np.random.Generator], Any]
"""Draws the scenario of the next episode (passed to the env as ``options["scenario"]``)."""


class SingleAgentEnv(gym.Env):
    """The ``learner`` agent of a ParallelEnv; the other agents act through ``partners``."""

    metadata = {"render_modes": ["rgb_array"]}

    def __init__(
        self,
        env: Any,
        learner: str,
        partners: Mapping[str, PartnerPolicy],
        reward: str = "agent",
        scenario_sampler: ScenarioSampler | None = None,
    ):
        agents = list(env.possible_agents)
        if learner not in agents:
            raise ValueError(f"unknown learner {learner!r}; valid: {agents}")
        others = [a for a in agents if a != learner]
        check_partners(partners, others)
        if reward not in REWARD_MODES:
            raise ValueError(f"unknown reward mode {reward!r}; valid: {list(REWARD_MODES)}")
        self.env = env
        self.learner = learner
        self.partners = dict(partners)
        self.reward_mode = reward
        self.scenario_sampler = scenario_sampler
        self.observation_space = env.observation_space(learner)
        self.action_space = env.action_space(learner)
        self.render_mode = getattr(env, "render_mode", None)
        self._obs: dict[str, np.ndarray] = {}
        self._sampler_rng = np.random.default_rng()

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        if isinstance(seed, np.integer):  # as the env takes it (Gymnasium wants an int)
            seed = int(seed)
        if options is not None and not isinstance(options, Mapping):
            raise ValueError(
                f"reset() argument options: expected a dict or None, got {type(options).__name__}"
            )
        super().reset(seed=seed)
        if seed is not None:
            self._sampler_rng = np.random.default_rng([seed, 1])
        options = dict(options or {})
        if self.scenario_sampler is not None and "scenario" not in options:
            options["scenario"] = self.scenario_sampler(self._sampler_rng)
        obs, infos = self.env.reset(seed=seed, options=options or None)
        for p in self.partners.values():
            p.reset()
        self._obs = obs
        return obs[self.learner], dict(infos[self.learner])

    def step(self, action: np.ndarray):
        if not self._obs:
            raise RuntimeError("step() called before reset(); call reset()")
        act = numeric_array(action, f"action of {self.learner!r}").astype(np.float32)
        actions = {self.learner: act}
        for agent in self.env.agents:
            if agent != self.learner:
                actions[agent] = self.partners[agent].predict(self._obs[agent])[0]
        obs, rewards, terms, truncs, infos = self.env.step(actions)
        self._obs = obs
        terminated, truncated = bool(terms[self.learner]), bool(truncs[self.learner])
        info = dict(infos[self.learner])
        info["team_rewards"] = dict(rewards)
        if terminated or truncated:
            info["is_success"] = termination_reason_name(info["termination_reason"]) == "goal"
            self._obs = {}
        if self.reward_mode == "team":
            reward = float(sum(rewards.values()))
        else:
            reward = float(rewards[self.learner])
        return obs[self.learner], reward, terminated, truncated, info

    def render(self):
        return self.env.render()

    def close(self) -> None:
        self.env.close()


def check_partners(partners: Any, others: list[str]) -> None:
    """``partners``: a mapping of exactly the agents ``others`` to objects with callable
    ``predict`` and ``reset`` (``PartnerPolicy``); ``ValueError`` / ``TypeError`` naming the
    agent otherwise."""
    if not isinstance(partners, Mapping):
        raise TypeError(
            f"partners must be a mapping agent -> policy for {others}, got "
            f"{type(partners).__name__}"
        )
    missing = sorted(set(others) - set(partners))
    extra = sorted(set(partners) - set(others), key=repr)
    if missing or extra:
        raise ValueError(
            f"partners must drive exactly {others}: missing {missing}, unexpected {extra}"
        )
    for agent in others:
        policy = partners[agent]
        lacks = [m for m in ("predict", "reset") if not callable(getattr(policy, m, None))]
        if lacks:
            raise TypeError(
                f"partner of {agent!r} ({type(policy).__name__}) has no callable "
                f"{' or '.join(lacks)}; a partner needs predict(obs) and reset()"
            )
