"""Distilling a teacher's corrections of the expert into a learned threat residual (DAgger).

A teacher (``Teacher``) corrects the expert's action: for the drone the scripted check
``agents.residual.threat_check.ThreatCheckDrone`` against fast obstacles; for the rover, a
privileged expert whose moving-obstacle check knows the obstacles' futures
(``train.oracle_rover``; a stateful teacher, advanced on every env step).

A threat residual (``ThreatView`` input, ``ThreatGate``, ``clip(expert + scale * delta)``,
deciding every env step) can express such a correction: the view holds the expert's command
and the fast obstacles' surface vectors, distances, velocities and radii in the goal frame,
which is all the drone's teacher reads (the rover's reads more than any observation holds, so
its student learns what of it the observation predicts). ``teacher_delta`` is the label: the
teacher's correction as the residual's ``delta`` in that frame (a rover's in its body frame,
as the rover's residual acts).

``rollout`` plays one episode with the learner's residual composed on the expert exactly as the
deployed ``ResidualPolicy`` composes it (gate closed: no correction; open: the residual's
``delta`` this step), except that at each gated step the teacher's ``delta`` is used instead
with probability ``beta``; every gated step is labelled by the teacher. ``fit`` regresses an SB3
SAC actor's deterministic action (``tanh`` of its mean) on the labels.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from agents.base import Policy
from agents.residual.compose import compose
from agents.residual.gate import ThreatGate
from agents.residual.threat_view import ThreatView
from hetswarm_marl.envs.infos import termination_reason_name

MAX_EPISODE_STEPS = 100_000
"""Refuse an episode longer than this (the env's time limit ends one far sooner)."""


class Teacher(Protocol):
    """Labels the gated steps: ``corrected(obs, base)`` is the teacher's action for ``obs``
    (``base`` itself, the very object, where it keeps the expert's). A stateful teacher also
    has ``advance(obs)``, which ``rollout`` calls on every env step before any label."""

    def corrected(self, obs: np.ndarray, base: np.ndarray) -> np.ndarray: ...


@dataclass(frozen=True)
class Labelled:
    """One rollout: the gated learner observations, the teacher's labels, the outcome."""

    views: np.ndarray
    labels: np.ndarray
    success: bool
    teacher_steps: int
    env_steps: int


def teacher_delta(
    teacher: Teacher, view: ThreatView, obs: np.ndarray, base: np.ndarray, scale: float
) -> np.ndarray:
    """The teacher's correction of ``base`` (the expert's action for ``obs``) as a residual
    ``delta`` in the goal frame of ``view`` (``clip(base + scale * delta)`` gives the teacher's
    action when it lies within the residual's reach; components clipped to [-1, 1])."""
    fixed = teacher.corrected(obs, base)
    delta = np.zeros(len(base), np.float32)
    if fixed is base:
        return delta
    if view.rover:  # (speed, yaw rate) in the body frame, as the residual's delta
        d = (np.asarray(fixed, np.float64) - np.asarray(base, np.float64)) / scale
        return np.clip(d, -1.0, 1.0).astype(np.float32)
    d = (np.asarray(fixed[:2], np.float64) - np.asarray(base[:2], np.float64)) / scale
    e, left = view.frame(np.asarray(obs, np.float64))
    delta[0] = d[0] * e[0] + d[1] * e[1]
    delta[1] = d[0] * left[0] + d[1] * left[1]
    return np.clip(delta, -1.0, 1.0)


def rollout(
    env: Any,
    obs: Mapping[str, np.ndarray],
    learner: str,
    team: Mapping[str, Policy],
    teacher: Teacher,
    gate: ThreatGate,
    view: ThreatView,
    scale: float,
    residual: Callable[[np.ndarray], np.ndarray] | None,
    beta: float,
    rng: np.random.Generator,
) -> Labelled:
    """One episode from ``env``'s reset that gave ``obs`` (``team``: every agent's policy, the
    learner's entry its expert, all reset; ``residual``: view -> delta, None for the teacher
    alone)."""
    base_policy = team[learner]
    advance = getattr(teacher, "advance", None)
    views, labels = [], []
    teacher_steps = steps = 0
    infos: dict = {}
    while env.agents:
        if steps >= MAX_EPISODE_STEPS:
            raise RuntimeError(f"episode longer than {MAX_EPISODE_STEPS} steps")
        actions = {a: team[a].predict(obs[a])[0] for a in env.agents if a != learner}
        o = np.asarray(obs[learner], np.float32)
        base = np.asarray(base_policy.predict(o)[0], np.float32)
        if advance is not None:
            advance(o)
        delta = np.zeros_like(base)
        if gate(o):
            v = view.observe(o, base)
            label = teacher_delta(teacher, view, o, base, scale)
            views.append(v)
            labels.append(label)
            if residual is None or rng.random() < beta:
                delta, teacher_steps = label, teacher_steps + 1
            else:
                delta = np.asarray(residual(v), np.float32)
            delta = view.to_world(delta, o)
        actions[learner] = compose(base, delta, scale)
        obs, _, _, _, infos = env.step(actions)
        steps += 1
    reason = (infos.get(learner) or {}).get("termination_reason")
    act_dim = int(env.action_space(learner).shape[0])
    return Labelled(
        np.asarray(views, np.float32).reshape(-1, view.size),
        np.asarray(labels, np.float32).reshape(-1, act_dim),
        _is_goal(reason),
        teacher_steps,
        steps,
    )


def _is_goal(reason: Any) -> bool:
    return termination_reason_name(reason) == "goal"


@dataclass(frozen=True)
class FitConfig:
    """Regression of the actor on the labels."""

    epochs: int = 30
    batch_size: int = 256
    learning_rate: float = 1e-3
    correction_weight: float = 5.0
    """Weight of a pair whose label corrects the expert (most gated steps keep its command)."""

    def __post_init__(self) -> None:
        for name, top in (("epochs", 10_000), ("batch_size", 1 << 20)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= top:
                raise ValueError(
                    f"distill.{name} must be an integer in [1, {top}], got {value!r:.40}"
                )
        # float32 training: beyond these bounds the steps or weights overflow (NaN losses)
        bounds = {
            "learning_rate": ("(0, 1]", lambda v: 0 < v <= 1),
            "correction_weight": ("[1e-06, 1e+06]", lambda v: 1e-6 <= v <= 1e6),
        }
        for name, (span, within) in bounds.items():
            value = getattr(self, name)
            number = isinstance(value, int | float) and not isinstance(value, bool)
            if not (number and math.isfinite(value) and within(value)):
                raise ValueError(
                    f"distill.{name} must be a finite number in {span}, got {value!r:.40}"
                )


def fit(policy: Any, views: np.ndarray, labels: np.ndarray, cfg: FitConfig, seed: int) -> float:
    """Train ``policy``'s actor (an SB3 SAC policy) so that its deterministic action matches
    ``labels`` (squared error summed over the action, pairs that correct weighted by
    ``cfg.correction_weight``); returns the final mean squared error over the data."""
    import torch

    gen = torch.Generator().manual_seed(seed)
    x = torch.as_tensor(views, dtype=torch.float32)
    y = torch.as_tensor(labels, dtype=torch.float32)
    w = 1.0 + (cfg.correction_weight - 1.0) * torch.any(y != 0, dim=1).float()
    actor = policy.actor
    opt = torch.optim.Adam(actor.parameters(), lr=cfg.learning_rate)
    actor.train()
    for _ in range(cfg.epochs):
        order = torch.randperm(len(x), generator=gen)
        for i in range(0, len(x), cfg.batch_size):
            idx = order[i : i + cfg.batch_size]
            err = torch.sum((actor(x[idx], deterministic=True) - y[idx]) ** 2, dim=1)
            loss = torch.sum(w[idx] * err) / torch.sum(w[idx])
            opt.zero_grad()
            loss.backward()
            opt.step()
    actor.eval()
    with torch.no_grad():
        return float(torch.mean((actor(x, deterministic=True) - y) ** 2)) if len(x) else 0.0


def actor_function(policy: Any) -> Callable[[np.ndarray], np.ndarray]:
    """view -> the actor's deterministic delta (float32), for ``rollout``."""
    import torch

    def act(view: np.ndarray) -> np.ndarray:
        with torch.no_grad():
            t = torch.as_tensor(view[None], dtype=torch.float32)
            return policy.actor(t, deterministic=True).numpy()[0]

    return act
