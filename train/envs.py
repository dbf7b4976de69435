"""Training and evaluation envs: the wrapper stack around one HetSwarm env, partner policies
(the expert, or trained policies named in ``cfg.partners``).

Order: parallel env -> SingleAgentEnv (partners: the expert) -> ResidualActionWrapper (residual
mode; base: the learner's expert) -> TrailObservation (``env.leader_trail``: a rover's
record of its leader's path, every env step) -> ActionRepeat, or GatedRepeat for a gated
residual ->
HistoryObservation (``env.history`` > 1: frames ``env.history_stride`` decisions apart) ->
Monitor -> DummyVecEnv -> VecNormalize. With ``num_envs`` > 1: ``train.vector`` (a
``vector_env`` of N worlds -> ``SingleAgentVecEnv`` with batched partners -> VecMonitor ->
VecNormalize).
"""

from __future__ import annotations

import dataclasses
import logging
from typing import Any

import gymnasium as gym
import numpy as np

import hetswarm_marl
from agents.imitation.history import HistoryObservation
from agents.imitation.trail import TrailObservation
from agents.residual import GatedRepeat, ResidualActionWrapper, ThreatGate, ThreatView
from hetswarm_marl.scenarios.generator import family_config, generate_scenario
from hetswarm_marl.scenarios.spec import ScenarioSpec
from hetswarm_marl.scenarios.suites import FAILURE_RATIOS, sample_paper_dynamic
from hetswarm_marl.wrappers import ActionRepeat, SingleAgentEnv
from train.config import TrainConfig

log = logging.getLogger(__name__)


class SuiteSampler:
    """Draws training layouts from a suite's distribution with the env's sampler RNG
    (picklable): ``failure``, a speed ratio of its ladder; ``paper-dynamic``, a density level
    and a fast mover as the suite spreads them (``sample_paper_dynamic``); otherwise the smoke
    family. The layouts are new ones, not the suite's."""

    VERSION = 2
    """Recorded in datasets (``layouts``): version 1 (until 2026-12-15, datasets without the
    field) drew ``paper-dynamic`` training layouts at the densest level with slow movers
    only, so such a dataset's episodes replay only with that sampler."""

    def __init__(self, suite: str, time_limit_s: float | None = None):
        self.suite = suite
        self.overrides = {} if time_limit_s is None else {"time_limit_s": time_limit_s}
        if suite == "failure":
            configs = [family_config("failure", speed_ratio=r) for r in FAILURE_RATIOS]
        elif suite == "paper-dynamic":
            configs = []  # drawn level by level: sample_paper_dynamic
        else:
            configs = [family_config("dynamic", n_tall=5, n_low=3, n_moving=2)]
        self.configs = [dataclasses.replace(c, **self.overrides) for c in configs]

    def __call__(self, rng: np.random.Generator) -> ScenarioSpec:
        if self.suite == "paper-dynamic":
            return sample_paper_dynamic(rng, "train-paper-dynamic", **self.overrides)
        cfg = self.configs[int(rng.integers(len(self.configs)))]
        return generate_scenario(cfg, rng, name=f"train-{cfg.family}-r{cfg.speed_ratio:g}")


def make_parallel_env(cfg: TrainConfig | None = None) -> Any:
    """The raw multi-agent env (default config, or ``cfg``'s training reward weights; layouts
    are passed at reset)."""
    if cfg is None or not cfg.env.reward_weights:
        return hetswarm_marl.parallel_env(scenario="failure")
    return hetswarm_marl.parallel_env(scenario="failure", reward=cfg.env.reward_config())


def make_team(cfg: TrainConfig, env: Any) -> dict[str, Any]:
    """One policy per agent: the expert, except ``cfg.partners`` (trained policies, loaded).
    The learner's entry is its expert (the base of a residual)."""
    from eval.policies import build_team
    from train.evaluate import validation_assignment

    assignment = validation_assignment(cfg, env.possible_agents)
    assignment[cfg.learner] = "expert"  # the base of a residual, the teacher of a clone
    return build_team(env, assignment, None, cfg.seed)


def make_single_env(cfg: TrainConfig, monitor: bool = True) -> gym.Env:
    """The learner's gymnasium env, fully wrapped (up to Monitor)."""
    env = make_parallel_env(cfg)
    team = make_team(cfg, env)
    partners = {a: p for a, p in team.items() if a != cfg.learner}
    sampler = SuiteSampler(cfg.suite, cfg.env.time_limit_s)
    view: gym.Env = SingleAgentEnv(env, cfg.learner, partners, cfg.env.reward, sampler)
    if cfg.mode == "residual":
        res = cfg.residual
        learner_view = None
        if res.features == "threat":
            learner_view = ThreatView(env.obs_layout(cfg.learner), min_speed=res.gate_min_speed)
        view = ResidualActionWrapper(
            view, team[cfg.learner], res.scale, res.include_base_action, learner_view
        )
    if cfg.env.leader_trail:  # below the action repeat: it records every env step
        view = TrailObservation(view, env.obs_layout(cfg.learner))
    if cfg.mode == "residual" and cfg.residual.gate:
        gate = ThreatGate(env.obs_layout(cfg.learner), cfg.residual.gate_params())
        view = GatedRepeat(view, gate, cfg.env.action_repeat)
    elif cfg.env.action_repeat > 1:
        view = ActionRepeat(view, cfg.env.action_repeat)
    if cfg.env.history > 1:
        view = HistoryObservation(view, cfg.env.history, cfg.env.history_stride)
    if monitor:
        from stable_baselines3.common.monitor import Monitor

        view = Monitor(view, info_keywords=("is_success",))
    return view


def make_vec_env(cfg: TrainConfig, stats_path: str | None = None) -> Any:
    """DummyVecEnv (``num_envs`` 1), or the batched vector env of ``train.vector``
    (``num_envs`` > 1), + VecNormalize (fresh, or with statistics loaded from
    ``stats_path``)."""
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    if cfg.num_envs > 1:
        from train.vector import make_batched_vec_env

        venv = make_batched_vec_env(cfg)
    else:
        venv = DummyVecEnv([lambda: make_single_env(cfg)])
    if stats_path is not None:
        return VecNormalize.load(stats_path, venv)
    n = cfg.normalize
    return VecNormalize(
        venv,
        norm_obs=n.obs,
        norm_reward=n.reward,
        clip_obs=n.clip_obs,
        gamma=cfg.hyperparameters().get("gamma", 0.99),
    )
