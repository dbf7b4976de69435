"""Training configuration: frozen dataclasses, YAML files, CLI overrides, the resolved record.

A run is described by one ``TrainConfig``. It is built from the defaults, then a YAML file
(``--config``), then command-line flags, and written back, resolved, to ``<run>/config.yaml``.
``steps`` counts learner decisions (SB3 timesteps); each is ``env.action_repeat`` env steps.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from agents.ensemble import is_ensemble
from agents.residual.compose import check_scale
from agents.residual.gate import GateParams, check_distance, check_speed
from agents.sb3 import ALGOS, MAX_REPEAT, MODES, ON_POLICY, check_sb3_seed
from hetswarm_marl.config import RewardConfig, read_data_file
from hetswarm_marl.envs.vector.env import MAX_NUM_ENVS
from train.hyper import check_hyper

LEARNERS = ("drone_0", "rover_0")
FEATURES = ("full", "threat")
SUITES = ("failure", "paper-dynamic", "smoke")

PPO_HYPER: dict[str, Any] = {
    "learning_rate": 3e-4,
    "n_steps": 2048,
    "batch_size": 256,
    "n_epochs": 5,
    "gamma": 0.99,
    "gae_lambda": 0.95,
    "clip_range": 0.2,
    "ent_coef": 0.0,
    "policy_kwargs": {"net_arch": [64, 64], "log_std_init": -1.0},
}
"""PPO's defaults (recurrent_ppo's too, with an LSTM)."""

DEFAULT_HYPER: dict[str, dict[str, Any]] = {
    "ppo": PPO_HYPER,
    "recurrent_ppo": {
        **PPO_HYPER,
        "policy_kwargs": {"net_arch": [64, 64], "lstm_hidden_size": 64, "log_std_init": -1.0},
    },
    "sac": {
        "learning_rate": 3e-4,
        "buffer_size": 100_000,
        "learning_starts": 1000,
        "batch_size": 256,
        "gamma": 0.99,
        "train_freq": 1,
        "gradient_steps": 1,
        "policy_kwargs": {"net_arch": [64, 64]},
    },
    "td3": {
        "learning_rate": 1e-3,
        "buffer_size": 100_000,
        "learning_starts": 1000,
        "batch_size": 256,
        "gamma": 0.99,
        "train_freq": 1,
        "gradient_steps": 1,
        "policy_kwargs": {"net_arch": [64, 64]},
    },
}


def _one_of(value: Any, valid: tuple, name: str) -> None:
    if not isinstance(value, str) or value not in valid:
        raise ValueError(f"unknown {name} {_short(value)}; valid: {list(valid)}")


def _short(value: Any) -> str:
    """``repr`` cut to a bounded length, for error messages."""
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _is_int(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def _is_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _positive_int(value: Any, name: str) -> None:
    if not _is_int(value) or value < 1:
        raise ValueError(f"{name} must be an integer >= 1, got {_short(value)}")


def _boolean(value: Any, name: str) -> None:
    if not isinstance(value, bool):
        raise ValueError(f"{name} must be true or false, got {_short(value)}")


def _finite(value: Any, name: str, low: float = -math.inf, strict: bool = False) -> None:
    ok = _is_number(value) and math.isfinite(value) and (value > low if strict else value >= low)
    if not ok:
        bound = f"{'>' if strict else '>='} {low}" if low > -math.inf else "finite"
        raise ValueError(f"{name} must be a number {bound}, got {_short(value)}")


@dataclass(frozen=True)
class EnvSection:
    """How the training env is built."""

    action_repeat: int = 4
    """Env steps (1/48 s each) per learner decision."""
    reward: str = "team"
    """``agent``: the learner's own env reward; ``team``: the sum over all agents."""
    time_limit_s: float | None = None
    """Episode time limit override (s) for training; None keeps the scenario's (60 s)."""
    reward_weights: dict[str, float] = field(default_factory=dict)
    """Overrides of the env's ``RewardConfig`` for training, e.g. ``{link: 0.0, time: 0.0}``
    (the env defaults weigh the rover's link and the time so heavily over a 30 s episode
    that a success can score below an early collision)."""
    history: int = 1
    """Observations the learner sees per decision (frame stack, ``agents.imitation.history``;
    replace mode only): the expert it imitates is stateful (link hysteresis, escape timers)."""
    history_stride: int = 1
    """Decisions between the stacked frames (1: the last ``history`` decisions), so the stack
    spans ``(history - 1) * history_stride`` decisions; no effect with ``history`` 1."""
    leader_trail: bool = False
    """Append the leader's flown path to a rover learner's observation, recorded every env
    step (``agents.imitation.trail``; replace mode only): the rover expert follows that path."""

    def reward_config(self) -> RewardConfig:
        return dataclasses.replace(RewardConfig(), **self.reward_weights)

    def __post_init__(self) -> None:
        _positive_int(self.action_repeat, "env.action_repeat")
        if self.action_repeat > MAX_REPEAT:
            raise ValueError(
                f"env.action_repeat must be <= {MAX_REPEAT}, got {_short(self.action_repeat)}"
            )
        _one_of(self.reward, ("agent", "team"), "env.reward")
        valid = tuple(f.name for f in dataclasses.fields(RewardConfig))
        if not isinstance(self.reward_weights, dict):
            raise ValueError(
                f"env.reward_weights must be a mapping, got {_short(self.reward_weights)}"
            )
        for k, v in self.reward_weights.items():
            _one_of(k, valid, "env.reward_weights key")
            _finite(v, f"env.reward_weights.{k}")
        if self.time_limit_s is not None:
            _finite(self.time_limit_s, "env.time_limit_s", 0.0, strict=True)
        _positive_int(self.history, "env.history")
        _positive_int(self.history_stride, "env.history_stride")
        if not isinstance(self.leader_trail, bool):
            raise ValueError(
                f"env.leader_trail must be true or false, got {_short(self.leader_trail)}"
            )


@dataclass(frozen=True)
class ResidualSection:
    """Residual mode: executed action = clip(expert + scale * delta, -1, 1)."""

    scale: float = 0.5
    include_base_action: bool = True
    """Append the expert's action to the learner's observation."""
    features: str = "full"
    """What the learner observes: ``full`` (the agent's observation, plus the expert's action
    with ``include_base_action``) or ``threat`` (``agents.residual.threat_view``: a
    compact goal-frame view of the fast obstacles; a drone's correction is then in that frame
    too)."""
    zero_init: bool = False
    """Start from a zero correction (the actor's output layer zeroed): the untrained policy
    is the expert. Off by default only so the shipped models' recorded runs reproduce."""
    gate: bool = False
    """Decide only while a fast obstacle is close (``agents.residual.gate``); the
    expert's action is executed unchanged otherwise."""
    gate_min_speed: float = 0.35
    """Gate: obstacle speed (m/s) that counts as a threat."""
    gate_max_distance: float = 2.0
    """Gate: surface distance (m) within which a threat opens it."""

    def __post_init__(self) -> None:
        check_scale(self.scale, "residual.scale")  # the loader's and wrappers' rules
        _one_of(self.features, FEATURES, "residual.features")
        for name in ("include_base_action", "zero_init", "gate"):
            _boolean(getattr(self, name), f"residual.{name}")
        check_speed(self.gate_min_speed, "residual.gate_min_speed")
        check_distance(self.gate_max_distance, "residual.gate_max_distance")

    def gate_params(self) -> GateParams:
        return GateParams(self.gate_min_speed, self.gate_max_distance)


@dataclass(frozen=True)
class NormalizeSection:
    """VecNormalize settings."""

    obs: bool = True
    reward: bool = True
    clip_obs: float = 10.0

    def __post_init__(self) -> None:
        _boolean(self.obs, "normalize.obs")
        _boolean(self.reward, "normalize.reward")
        _finite(self.clip_obs, "normalize.clip_obs", 0.0, strict=True)


@dataclass(frozen=True)
class EvalSection:
    """Evaluation during training, on suite seeds never used for training layouts."""

    every: int = 50_000
    """Learner decisions between evaluations (0: never)."""
    episodes: int = 25
    seed: int = 1000
    """Suite seed of the validation episodes (training layouts come from the env's own RNG)."""
    time_limit_s: float | None = None
    """Override of the validation episodes' time limit (s), for quick tests."""

    def __post_init__(self) -> None:
        if not _is_int(self.every) or self.every < 0:
            raise ValueError(f"eval.every must be an integer >= 0, got {_short(self.every)}")
        _positive_int(self.episodes, "eval.episodes")
        if not _is_int(self.seed) or self.seed < 0:
            raise ValueError(f"eval.seed must be an integer >= 0, got {_short(self.seed)}")
        if self.time_limit_s is not None:
            _finite(self.time_limit_s, "eval.time_limit_s", 0.0, strict=True)


@dataclass(frozen=True)
class TrainConfig:
    """One training run (see the module docstring)."""

    algo: str = "ppo"
    mode: str = "residual"
    learner: str = "drone_0"
    suite: str = "failure"
    steps: int = 100_000
    seed: int = 0
    out: str = "runs/default"
    checkpoint_every: int = 50_000
    """Learner decisions between checkpoints."""
    torch_threads: int = 1
    progress_bar: bool = True
    max_minutes: float | None = None
    """Wall-clock budget (min) of one invocation: learning stops early and the run ends as
    usual (final model, statistics, evaluation); ``--resume`` continues toward ``steps``."""
    hyper: dict[str, Any] = field(default_factory=dict)
    """SB3 constructor arguments, merged over ``DEFAULT_HYPER[algo]``."""
    partners: dict[str, str] = field(default_factory=dict)
    """Trained policies (run or model paths) driving other agents, e.g. ``{drone_0:
    models/gated-residual-drone}``, or ``expert+check`` for a drone (``eval.policies``); agents
    not listed run the expert."""
    init_from: str | None = None
    """A replace model folder (e.g. a clone from ``python -m train.imitate``) whose policy
    weights and observation statistics start a fresh run (``agents.imitation.warm_start``)."""
    critic_warmup: int = 0
    """PPO: learner decisions during which only the value function learns (the actor's
    weights and action std are frozen), so the first policy updates of a run started from
    ``init_from`` use a value function fitted to the clone instead of a random one."""
    num_envs: int = 1
    """Worlds stepped together: 1 is one env behind SB3's ``DummyVecEnv``; N > 1 is a
    ``hetswarm_marl.vector_env`` of N worlds with the partners (and a residual's base)
    predicting in batch (``train.vector``; replace mode, or residual mode without gate or
    threat features, and ``env.history`` 1). SB3 then collects N transitions per step, so
    PPO's ``n_steps`` counts per world."""
    num_workers: int = 1
    """Worker processes the ``num_envs`` worlds are split over: 1 steps them all in this
    process; K > 1 runs K contiguous blocks of worlds in K processes
    (``hetswarm_marl.subproc_vector_env``; the same results bit for bit, stepped in
    parallel). At most ``num_envs``."""
    env: EnvSection = field(default_factory=EnvSection)
    residual: ResidualSection = field(default_factory=ResidualSection)
    normalize: NormalizeSection = field(default_factory=NormalizeSection)
    eval: EvalSection = field(default_factory=EvalSection)

    def __post_init__(self) -> None:
        _one_of(self.algo, ALGOS, "algorithm")
        _one_of(self.mode, MODES, "mode")
        _one_of(self.learner, LEARNERS, "learner agent")
        _one_of(self.suite, SUITES, "suite")
        for name in ("steps", "checkpoint_every", "torch_threads", "num_envs", "num_workers"):
            _positive_int(getattr(self, name), name)
        self._check_critic_warmup()
        if self.num_envs > MAX_NUM_ENVS:
            raise ValueError(
                f"num_envs must be <= {MAX_NUM_ENVS} (about 35 MB of memory per world), got "
                f"{_short(self.num_envs)}"
            )
        if self.num_workers > self.num_envs:
            raise ValueError(
                f"num_workers must be <= num_envs ({self.num_envs}): each worker process steps "
                f"a block of the worlds, got {_short(self.num_workers)}"
            )
        check_sb3_seed(self.seed, "seed")
        if self.max_minutes is not None and not (
            _is_number(self.max_minutes) and 0 < self.max_minutes < math.inf
        ):
            raise ValueError(
                f"max_minutes must be a positive number or null, got {_short(self.max_minutes)}"
            )
        if not isinstance(self.out, str) or not self.out:
            raise ValueError(f"out must be a directory path, got {_short(self.out)}")
        if not isinstance(self.partners, dict):
            raise ValueError(
                f"partners must be a mapping agent -> path (or expert+check), "
                f"got {_short(self.partners)}"
            )
        check_hyper(self.algo, self.hyper)
        self._check_num_envs()
        if self.mode == "residual" and self.env.history > 1:
            raise ValueError("env.history > 1 is for replace mode (a residual sees the expert)")
        if self.env.leader_trail and (
            self.mode != "replace" or not self.learner.startswith("rover")
        ):
            raise ValueError("env.leader_trail is for a replace-mode rover learner")
        for agent, path in (self.partners or {}).items():
            _one_of(agent, tuple(a for a in LEARNERS if a != self.learner), "partners agent")
            _check_partner(agent, path)
        if self.init_from is not None and (
            not isinstance(self.init_from, str) or not Path(self.init_from).exists()
        ):
            raise ValueError(f"init_from: no model folder at {_short(self.init_from)}")
        if self.init_from is not None and is_ensemble(self.init_from):
            raise ValueError(
                f"init_from: {_short(self.init_from)} is an ensemble folder (ensemble.yaml); "
                "start from one of its member folders"
            )

    def _check_critic_warmup(self) -> None:
        if not _is_int(self.critic_warmup) or self.critic_warmup < 0:
            raise ValueError(
                f"critic_warmup must be an integer >= 0, got {_short(self.critic_warmup)}"
            )
        if self.critic_warmup and self.algo not in ON_POLICY:
            raise ValueError(f"critic_warmup is for ppo (its value network), not {self.algo}")

    def _check_num_envs(self) -> None:
        if self.num_envs == 1:
            return
        unsupported = {
            "residual.gate": self.mode == "residual" and self.residual.gate,
            "residual.features: threat": self.mode == "residual"
            and self.residual.features == "threat",
            "env.history > 1": self.env.history > 1,
            "env.leader_trail": self.env.leader_trail,
        }
        bad = [name for name, on in unsupported.items() if on]
        if bad:
            raise ValueError(
                f"num_envs > 1 (the batched vector env) does not support {', '.join(bad)}; "
                "use num_envs: 1"
            )

    def hyperparameters(self) -> dict[str, Any]:
        """SB3 constructor arguments: the algorithm's defaults updated by ``hyper``."""
        out = dict(DEFAULT_HYPER[self.algo])
        for k, v in self.hyper.items():
            if k == "policy_kwargs" and isinstance(v, dict):
                v = {**out.get("policy_kwargs", {}), **v}
            out[k] = v
        return out

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, raw: dict[str, Any], where: str = "config") -> TrainConfig:
        sections = {
            "env": EnvSection,
            "residual": ResidualSection,
            "normalize": NormalizeSection,
            "eval": EvalSection,
        }
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(raw) - known - RECORD_KEYS)
        if unknown:
            raise ValueError(f"{where}: unknown key(s) {unknown}; valid: {sorted(known)}")
        built: dict[str, Any] = {}
        for k, v in raw.items():
            if k in RECORD_KEYS:
                continue
            if k in sections:
                v = _section(sections[k], {} if v is None else v, f"{where}: {k}")
            built[k] = v
        try:
            return cls(**built)
        except ValueError as exc:
            raise ValueError(f"{where}: {exc}") from exc


RECORD_KEYS = frozenset({"expert_digest", "versions"})
"""Keys of a resolved config that record facts of the run rather than choose anything."""


def _check_partner(agent: str, spec: Any) -> None:
    """A partner is a run or model path, or ``expert+check`` for a drone."""
    from eval.policies import CHECKED, PolicyError, check_agent

    if spec == CHECKED:
        try:
            check_agent(agent, spec)
        except PolicyError as exc:
            raise ValueError(f"partners.{agent}: {exc}") from exc
        return
    if not isinstance(spec, str) or not Path(spec).exists():
        raise ValueError(f"partners.{agent}: no run or model at {spec!r} (nor {CHECKED!r})")


def _section(cls: type, values: dict[str, Any], where: str) -> Any:
    if not isinstance(values, dict):
        raise ValueError(f"{where}: expected a mapping, got {_short(values)}")
    known = {f.name for f in dataclasses.fields(cls)}
    unknown = sorted(set(values) - known)
    if unknown:
        raise ValueError(f"{where}: unknown key(s) {unknown}; valid: {sorted(known)}")
    return cls(**values)


def load_yaml(path: str | Path) -> dict[str, Any]:
    path = Path(path)
    try:  # size, nesting and alias limits as for scenario files; plain data only
        raw = read_data_file(path, "training config") or {}
    except FileNotFoundError:
        raise ValueError(f"config file {path} does not exist") from None
    except ValueError as exc:
        raise ValueError(f"config file {path}: not a readable YAML file ({exc})") from exc
    if not isinstance(raw, dict):
        raise ValueError(f"{path}: expected a mapping")
    return raw


def merge(base: dict[str, Any], over: dict[str, Any]) -> dict[str, Any]:
    """Recursive dict update (section dicts are merged key by key)."""
    out = dict(base)
    for k, v in over.items():
        if isinstance(v, dict) and isinstance(out.get(k), dict) and k != "hyper":
            out[k] = merge(out[k], v)
        else:
            out[k] = v
    return out


def config_differences(a: dict[str, Any], b: dict[str, Any], ignore=("steps",)) -> list[str]:
    """Dotted keys whose values differ between two resolved configs."""
    keys = (set(a) | set(b)) - set(ignore) - RECORD_KEYS
    out = []
    for k in sorted(keys):
        va, vb = a.get(k), b.get(k)
        if isinstance(va, dict) and isinstance(vb, dict) and k != "hyper":
            out += [f"{k}.{d}" for d in config_differences(va, vb, ())]
        elif va != vb:
            out.append(k)
    return out
