"""DAgger: the learner drives, the expert labels every state it visits, the clone is retrained.

Each round rolls out episodes in the learner's raw single-agent view (``SingleAgentEnv``, one
env step per call, partners inside the view). The learner decides every ``repeat`` env steps on
its stack of ``history`` decision frames ``history_stride`` decisions apart (``FrameHistory``,
as the deployed ``SB3Policy`` does) and its action is held in between; at each decision the
expert takes over instead, until the next decision, with probability ``beta`` (``beta *
beta_decay ** round``: mostly expert early, the learner alone later). The learner decides at
every decision, even one the expert takes over, so a recurrent learner's state runs over the
whole episode as it will when deployed; a round's pairs are then one sequence per episode. The
learner's own expert runs alongside on the raw observation at **every** env step, so its
internal state (link hysteresis, escape timers) follows the trajectory actually driven; its
action at each decision is the label. The labelled decisions are added to the data set and the
policy is retrained on all of it (``behaviour_clone``, continuing from its current weights,
with the observation statistics kept fixed).
"""

from __future__ import annotations

import dataclasses
import logging
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from agents.imitation.bc import BCConfig, action_mse, behaviour_clone, predict_actions
from agents.imitation.data import Demonstrations, sequence_starts
from agents.imitation.history import FrameHistory, check_history
from agents.imitation.trail import LeaderTrail
from agents.sb3 import is_recurrent
from hetswarm_marl.scenarios.spec import MAX_SEED

log = logging.getLogger(__name__)

MAX_EPISODE_STEPS = 100_000
"""Refuse an episode longer than this (the env's time limit ends one far sooner)."""


@dataclass(frozen=True)
class DAggerConfig:
    """Rounds of learner rollouts, expert relabelling and retraining."""

    rounds: int = 3
    episodes_per_round: int = 5
    beta: float = 0.5
    """Probability that the expert acts at a decision in the first round."""
    beta_decay: float = 0.5
    """``beta`` of round ``r`` is ``beta * beta_decay ** r``."""
    seed: int = 100_000
    """Episode ``i`` of round ``r`` resets the view with seed ``seed + r * episodes + i`` (keep
    clear of the demonstrations' and the validation seeds); also seeds the beta draws."""

    def __post_init__(self) -> None:
        for name in ("rounds", "episodes_per_round"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 0:
                raise ValueError(f"dagger.{name} must be an integer >= 0, got {value!r:.40}")
        for name in ("beta", "beta_decay"):
            value = getattr(self, name)
            if (
                not isinstance(value, int | float)
                or not math.isfinite(value)
                or not (0.0 <= value <= 1.0)
            ):
                raise ValueError(f"dagger.{name} must be a number in [0, 1], got {value!r:.40}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ValueError(f"dagger.seed must be an integer >= 0, got {self.seed!r:.40}")
        rollouts = self.rounds * self.episodes_per_round
        if self.seed + rollouts - 1 > MAX_SEED:  # refused here, not at a reset after BC ran
            raise ValueError(
                f"dagger.seed + rounds * episodes_per_round - 1 must be < 2**128 (each "
                f"rollout's reset seed), got seed {self.seed!r:.40} with {rollouts} rollouts"
            )


@dataclass(frozen=True)
class Rollout:
    """One relabelled episode."""

    pairs: Demonstrations
    success: bool
    expert_decisions: int
    env_steps: int


def relabelled_rollout(
    env: Any,
    expert: Any,
    act: Callable[[np.ndarray], np.ndarray],
    history: int,
    repeat: int,
    beta: float,
    rng: np.random.Generator,
    seed: int,
    history_stride: int = 1,
    trail: LeaderTrail | None = None,
) -> Rollout:
    """One episode driven by ``act`` (stacked raw observation -> action) mixed with ``expert``
    (see the module docstring); every decision's stacked observation labelled by the expert.
    ``trail``: the leader's path, appended to every env step's observation before stacking."""
    history, repeat = check_history(history), check_history(repeat, "action_repeat")
    stack = FrameHistory(history, history_stride)
    obs, _ = env.reset(seed=seed)
    expert.reset()
    if trail is not None:
        trail.reset()
    if hasattr(act, "reset"):
        act.reset()
    observations, labels = [], []
    held: np.ndarray | None = None
    by_expert, n_expert, info = False, 0, {}
    for t in range(MAX_EPISODE_STEPS):
        label = np.asarray(expert.predict(obs)[0], dtype=np.float32)
        frame = obs if trail is None else trail.push(obs)
        if t % repeat == 0:
            stacked = stack.push(frame)
            observations.append(stacked)
            labels.append(label)
            by_expert = bool(rng.random() < beta)
            n_expert += by_expert
            held = np.asarray(act(stacked), dtype=np.float32)  # (its state moves on too)
        obs, _, terminated, truncated, info = env.step(label if by_expert else held)
        if terminated or truncated:
            break
    else:
        raise RuntimeError(f"episode with seed {seed} ran past {MAX_EPISODE_STEPS} env steps")
    pairs = Demonstrations(np.stack(observations), np.stack(labels), sequence_starts(len(labels)))
    return Rollout(pairs, bool(info.get("is_success", False)), n_expert, t + 1)


class PolicyActor:
    """``stacked raw observation -> action`` of an SB3 policy with its ``ObsStats``; a
    recurrent policy's LSTM state is carried from call to call until ``reset``."""

    def __init__(self, policy: Any, stats: Any):
        self.policy, self.stats = policy, stats
        self.recurrent = is_recurrent(policy)
        self.state: Any = None

    def reset(self) -> None:
        self.state = None

    def __call__(self, stacked: np.ndarray) -> np.ndarray:
        obs = self.stats.normalize_obs(stacked[None])
        if not self.recurrent:
            return predict_actions(self.policy, obs)[0]
        act, self.state = self.policy.predict(obs, state=self.state, deterministic=True)
        return np.clip(np.asarray(act, np.float32)[0], -1.0, 1.0)


def dagger(
    policy: Any,
    stats: Any,
    data: Demonstrations,
    env: Any,
    expert: Any,
    cfg: DAggerConfig,
    bc: BCConfig,
    history: int,
    repeat: int,
    on_round: Callable[[int, dict[str, Any]], None] | None = None,
    history_stride: int = 1,
    trail: LeaderTrail | None = None,
) -> tuple[Demonstrations, list[dict[str, Any]]]:
    """``cfg.rounds`` DAgger rounds on ``policy`` (trained in place), starting from ``data``
    (normally the demonstrations it was cloned on, stacked with the same ``history``,
    ``history_stride``, ``repeat`` and ``trail``); the aggregated data and one record per round.
    ``on_round(r, record)`` runs after each retraining (e.g. to save the stage)."""
    records = []
    rng = np.random.default_rng([cfg.seed, 7])
    for r in range(cfg.rounds):
        beta = cfg.beta * cfg.beta_decay**r
        act = PolicyActor(policy, stats)
        rollouts = []
        for i in range(cfg.episodes_per_round):
            seed = cfg.seed + r * cfg.episodes_per_round + i
            rollouts.append(
                relabelled_rollout(
                    env, expert, act, history, repeat, beta, rng, seed, history_stride, trail
                )
            )
        new = [ro.pairs for ro in rollouts]
        data = Demonstrations.joined([data, *new])
        visited = sum(len(p) for p in new)
        before = _mse_on(policy, stats, new)
        losses = behaviour_clone(
            policy,
            stats.normalize_obs(data.observations),
            data.actions,
            dataclasses.replace(bc, seed=bc.seed + r + 1),
            data.starts,
        )
        record = {
            "round": r + 1,
            "beta": beta,
            "episodes": len(rollouts),
            "successes": sum(ro.success for ro in rollouts),
            "expert_decisions": sum(ro.expert_decisions for ro in rollouts),
            "relabelled": visited,
            "aggregated": len(data),
            "mse_visited_before": before,
            "mse_visited_after": _mse_on(policy, stats, new),
            "final_loss": losses[-1],
        }
        log.info("dagger round %d: %s", r + 1, record)
        records.append(record)
        if on_round is not None:
            on_round(r + 1, record)
    return data, records


def _mse_on(policy: Any, stats: Any, parts: list[Demonstrations]) -> float:
    """The policy's action MSE on the relabelled pairs of a round (nan if there are none)."""
    if not parts or not sum(len(p) for p in parts):
        return float("nan")
    data = Demonstrations.joined(parts)
    return action_mse(policy, stats.normalize_obs(data.observations), data.actions, data.starts)
