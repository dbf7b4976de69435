"""Behaviour cloning on Stable-Baselines3's own policy classes.

``behaviour_clone(policy, observations, actions, BCConfig())`` fits an SB3 policy (PPO's
``ActorCriticPolicy``, SAC's or TD3's actor) to expert (observation, action) pairs with
minibatch Adam: ``loss="mse"`` on the policy's deterministic action (PPO: the Gaussian's mean,
SAC: ``tanh`` of it; the log-std is left as initialised, so an RL fine-tune still explores), or
``loss="nll"``, the negative log-likelihood of the expert's actions under the policy's action
distribution (PPO, SAC; the log-std is learned too). A recurrent policy (sb3-contrib's
``RecurrentPPO``) is cloned on sequences (``agents.imitation.sequences``). Observations are
normalised first, as ``VecNormalize`` would (``observation_stats``,
``ObsStats.normalize_obs``), so the clone and its statistics form a model folder that
``agents.sb3.load_policy`` loads and that ``python -m train --init-from`` fine-tunes.

``make_model`` builds the SB3 model whose policy is cloned, on a spaces-only env, so the model
saves as an ordinary SB3 zip.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import gymnasium as gym
import numpy as np
import torch

from agents.model_stats import ObsStats, save_stats
from agents.sb3 import algo_class, is_recurrent, policy_alias

log = logging.getLogger(__name__)

LOSSES = ("mse", "nll")
CLIP_OBS = 10.0
EPSILON = 1e-8
VAR_FLOOR = 1e-4
"""Lowest variance of a normalised feature: a feature constant in the demonstrations is then
not magnified without bound when it moves in a state the expert never visited."""


@dataclass(frozen=True)
class BCConfig:
    """Minibatch training of a policy on (observation, action) pairs."""

    epochs: int = 20
    batch_size: int = 256
    learning_rate: float = 1e-3
    loss: str = "mse"
    """``mse`` (deterministic action) or ``nll`` (log-likelihood; see the module docstring)."""
    max_grad_norm: float = 1.0
    seed: int = 0
    """Minibatch order."""
    torch_threads: int = 1
    seq_len: int = 64
    """Recurrent policies: decisions per training sequence (back-propagation through time
    spans this many; the LSTM state at a sequence's start comes from the whole episode)."""

    def __post_init__(self) -> None:
        for name in ("epochs", "batch_size", "torch_threads", "seq_len"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ValueError(f"bc.{name} must be an integer >= 1, got {value!r:.40}")
        for name in ("learning_rate", "max_grad_norm"):
            value = getattr(self, name)
            if not isinstance(value, int | float) or not math.isfinite(value) or value <= 0:
                raise ValueError(f"bc.{name} must be a finite number > 0, got {value!r:.40}")
        if self.loss not in LOSSES:
            raise ValueError(f"unknown bc.loss {self.loss!r:.40}; valid: {list(LOSSES)}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ValueError(f"bc.seed must be an integer >= 0, got {self.seed!r:.40}")


class SpacesEnv(gym.Env):
    """An env that only has spaces: what an SB3 model needs to be built and saved."""

    def __init__(self, observation_space: gym.Space, action_space: gym.Space):
        self.observation_space = observation_space
        self.action_space = action_space

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        return self.observation_space.sample(), {}

    def step(self, action):
        raise NotImplementedError("SpacesEnv only describes spaces; it cannot be stepped")


def make_model(
    algo: str, observation_space: gym.Space, action_space: gym.Space, hyper: dict, seed: int
) -> Any:
    """A fresh SB3 ``algo`` model (``MlpPolicy`` or ``MlpLstmPolicy``, CPU) on these spaces;
    ``hyper``: its constructor arguments (off-policy replay buffers are shrunk: nothing is
    stored)."""
    kwargs = dict(hyper)
    if algo in ("sac", "td3"):
        kwargs["buffer_size"] = 1
    env = SpacesEnv(observation_space, action_space)
    cls = algo_class(algo)
    return cls(policy_alias(algo), env, seed=seed, device="cpu", verbose=0, **kwargs)


def observation_stats(observations: np.ndarray) -> tuple[ObsStats, float]:
    """``VecNormalize``-style statistics of ``(N, n)`` observations, and their count."""
    obs = np.asarray(observations, dtype=np.float64)
    if obs.ndim != 2 or len(obs) == 0:
        raise ValueError(f"expected a non-empty (N, n) array of observations, got {obs.shape}")
    var = np.maximum(obs.var(axis=0), VAR_FLOOR)
    return ObsStats(obs.mean(axis=0), var, CLIP_OBS, EPSILON, True), float(len(obs))


def write_stats(stats: ObsStats, count: float, path: Path, gamma: float = 0.99) -> None:
    """``stats`` as the ``vecnormalize.npz`` that ``load_policy`` and ``--init-from`` read
    (return statistics fresh: a fine-tune starts its reward normalisation from scratch)."""
    fresh = SimpleNamespace(mean=np.zeros(()), var=np.ones(()), count=1e-4)
    vecnormalize = SimpleNamespace(
        obs_rms=SimpleNamespace(mean=stats.mean, var=stats.var, count=count),
        ret_rms=fresh,
        norm_obs=stats.norm_obs,
        norm_reward=True,
        clip_obs=stats.clip_obs,
        clip_reward=CLIP_OBS,
        epsilon=stats.epsilon,
        gamma=gamma,
    )
    save_stats(vecnormalize, path)


def _policy_action(policy: Any, obs: torch.Tensor) -> torch.Tensor:
    """The policy's deterministic action, differentiable (PPO: the mean, unclipped)."""
    return policy._predict(obs, deterministic=True)  # SB3's common hook of all three policies


def _log_likelihood(policy: Any, obs: torch.Tensor, actions: torch.Tensor) -> torch.Tensor:
    from stable_baselines3.common.policies import ActorCriticPolicy

    if isinstance(policy, ActorCriticPolicy):
        return policy.get_distribution(obs).log_prob(actions)
    actor = getattr(policy, "actor", None)
    if actor is None or not hasattr(actor, "get_action_dist_params"):
        raise ValueError(f"loss 'nll' needs a stochastic policy (PPO, SAC), not {type(policy)}")
    mean, log_std, kwargs = actor.get_action_dist_params(obs)
    dist = actor.action_dist.proba_distribution(mean, log_std, **kwargs)
    return dist.log_prob(actions)


def bc_loss(policy: Any, obs: torch.Tensor, actions: torch.Tensor, loss: str) -> torch.Tensor:
    """One minibatch's loss (see ``BCConfig.loss``)."""
    if loss == "mse":
        return ((_policy_action(policy, obs) - actions) ** 2).mean()
    return -_log_likelihood(policy, obs, actions).mean()


def _check_pairs(observations: np.ndarray, actions: np.ndarray, policy: Any) -> None:
    obs_dim = policy.observation_space.shape[0]
    act_dim = policy.action_space.shape[0]
    if observations.ndim != 2 or observations.shape[1] != obs_dim:
        raise ValueError(f"observations {observations.shape} do not fit the policy's ({obs_dim},)")
    if actions.shape != (len(observations), act_dim):
        raise ValueError(f"actions {actions.shape} do not fit ({len(observations)}, {act_dim})")
    if not (np.all(np.isfinite(observations)) and np.all(np.isfinite(actions))):
        raise ValueError("observations and actions must be finite")


def behaviour_clone(
    policy: Any,
    observations: np.ndarray,
    actions: np.ndarray,
    cfg: BCConfig,
    starts: np.ndarray | None = None,
) -> list[float]:
    """Fit ``policy`` to (normalised observation, expert action) pairs; the mean loss of
    each epoch. Deterministic for a given ``cfg.seed`` and initial policy. A recurrent
    policy needs the pairs as sequences: ``starts`` marks each one's first pair."""
    obs = np.asarray(observations, dtype=np.float32)
    act = np.asarray(actions, dtype=np.float32)
    _check_pairs(obs, act, policy)
    torch.set_num_threads(cfg.torch_threads)
    if is_recurrent(policy):
        from agents.imitation.sequences import clone_sequences

        return clone_sequences(policy, obs, act, _needs_starts(starts, len(obs)), cfg)
    rng = np.random.default_rng(cfg.seed)
    obs_t, act_t = torch.as_tensor(obs), torch.as_tensor(act)
    params = [p for p in policy.parameters() if p.requires_grad]
    optimizer = torch.optim.Adam(params, lr=cfg.learning_rate)
    policy.set_training_mode(True)
    losses: list[float] = []
    for epoch in range(cfg.epochs):
        order = torch.as_tensor(rng.permutation(len(obs)))
        total = 0.0
        for start in range(0, len(obs), cfg.batch_size):
            idx = order[start : start + cfg.batch_size]
            loss = bc_loss(policy, obs_t[idx], act_t[idx], cfg.loss)
            optimizer.zero_grad()
            loss.backward()
            torch.nn.utils.clip_grad_norm_(params, cfg.max_grad_norm)
            optimizer.step()
            total += float(loss.detach()) * len(idx)
        losses.append(total / len(obs))
        log.debug("bc epoch %d: %s loss %.5f", epoch, cfg.loss, losses[-1])
    policy.set_training_mode(False)
    return losses


def _needs_starts(starts: np.ndarray | None, n: int) -> np.ndarray:
    if starts is None:
        raise ValueError(
            "a recurrent policy is cloned on sequences: the pairs need their episode starts "
            "(load_demonstrations(..., sequences=True))"
        )
    return np.asarray(starts, bool).reshape(n)


def predict_actions(
    policy: Any, observations: np.ndarray, starts: np.ndarray | None = None
) -> np.ndarray:
    """Deterministic actions of ``policy`` on normalised observations, clipped to [-1, 1]
    (a recurrent policy: on the sequences ``starts`` marks, its state carried along each)."""
    obs = np.asarray(observations, np.float32)
    if is_recurrent(policy):
        from agents.imitation.sequences import sequence_actions

        out = sequence_actions(policy, obs, _needs_starts(starts, len(obs)))
        return np.clip(out, -1.0, 1.0)
    with torch.no_grad():
        out = _policy_action(policy, torch.as_tensor(obs))
    return np.clip(out.numpy(), -1.0, 1.0)


def action_mse(
    policy: Any, observations: np.ndarray, actions: np.ndarray, starts: np.ndarray | None = None
) -> float:
    """Mean squared difference between the policy's deterministic actions and ``actions``."""
    return float(np.mean((predict_actions(policy, observations, starts) - actions) ** 2))
