"""Trained Stable-Baselines3 models as ``Policy`` objects, normalisation included.

``load_policy(path, env, agent)`` accepts a run directory written by ``python -m train``, a
shipped model directory under ``models/`` (``config.yaml``, ``model.zip``, ``vecnormalize.pkl``)
or one model ``.zip`` inside such a directory (a checkpoint). The recorded config says the
algorithm, the learner agent, the mode (``replace`` or ``residual``: the expert is then composed
internally, on raw observations) and the action repeat. Mismatches with ``env``/``agent`` and
unreadable files are ``ValueError`` at load time.

Which model a directory means: ``best/`` (best on the validation seeds during training) if
present, else the top-level ``model.zip`` (end of training), else the latest checkpoint.
"""

from __future__ import annotations

import hashlib
import logging
import pickle
import re
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from agents.residual import HeldPolicy, ResidualPolicy
from hetswarm_marl.wrappers.gate import GateParams, ThreatGate
from hetswarm_marl.wrappers.residual import residual_observation_space
from hetswarm_marl.wrappers.threat_view import ThreatView

log = logging.getLogger(__name__)

ALGOS = ("ppo", "sac", "td3")
MODES = ("replace", "residual")
CONFIG_NAME = "config.yaml"
MODEL_NAME = "model.zip"
STATS_NAME = "vecnormalize.pkl"
CKPT_RE = re.compile(r"ckpt_(\d+)_steps\.zip$")


def algo_class(name: str) -> type:
    """The SB3 class of ``name`` (ppo, sac, td3)."""
    from stable_baselines3 import PPO, SAC, TD3

    classes = {"ppo": PPO, "sac": SAC, "td3": TD3}
    if name not in classes:
        raise ValueError(f"unknown algorithm {name!r}; valid: {list(ALGOS)}")
    return classes[name]


def expert_digest() -> str:
    """sha256 (12 hex) of the expert's source files, recorded so a residual knows its base."""
    import agents.expert as expert_pkg

    h = hashlib.sha256()
    for f in sorted(Path(expert_pkg.__file__).parent.glob("*.py")):
        h.update(f.name.encode())
        h.update(f.read_bytes())
    return h.hexdigest()[:12]


class SB3Policy(HeldPolicy):
    """An SB3 model behind the ``Policy`` protocol; ``stats`` is a VecNormalize (or None)."""

    def __init__(self, model: Any, stats: Any = None, repeat: int = 1):
        super().__init__(repeat)
        self.model = model
        self.stats = stats

    def normalize(self, obs: np.ndarray) -> np.ndarray:
        if self.stats is None or not getattr(self.stats, "norm_obs", False):
            return obs
        return self.stats.normalize_obs(obs).astype(np.float32)

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        obs = self._begin(observation, episode_start)
        if self._due():
            act, _ = self.model.predict(self.normalize(obs), deterministic=deterministic)
            self._held = np.clip(np.asarray(act, dtype=np.float32), -1.0, 1.0)
        self._tick()
        return self._held.copy(), state

    def reset(self) -> None:
        self._forget()


def read_config(path: Path) -> dict[str, Any]:
    """The run config (YAML mapping) at ``path``; ValueError if absent or unreadable."""
    if not path.is_file():
        raise ValueError(f"no {CONFIG_NAME} at {path.parent}: not a training run or model dir")
    try:
        cfg = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise ValueError(f"{path}: not valid YAML: {exc}") from exc
    if not isinstance(cfg, dict):
        raise ValueError(f"{path}: expected a mapping")
    return cfg


def latest_checkpoint(run_dir: Path) -> Path | None:
    """The checkpoint with the most steps in ``run_dir/checkpoints``, or None."""
    found = [
        (int(m.group(1)), p)
        for p in (run_dir / "checkpoints").glob("ckpt_*_steps.zip")
        if (m := CKPT_RE.search(p.name))
    ]
    return max(found)[1] if found else None


def stats_for(model_path: Path) -> Path | None:
    """The VecNormalize statistics saved with ``model_path`` (checkpoint or model dir)."""
    m = CKPT_RE.search(model_path.name)
    if m:
        cand = model_path.with_name(f"ckpt_vecnormalize_{m.group(1)}_steps.pkl")
    else:
        cand = model_path.with_name(STATS_NAME)
    return cand if cand.is_file() else None


def resolve(path: str | Path) -> tuple[Path, Path]:
    """(model zip, config file) that ``path`` means (see the module docstring)."""
    path = Path(path)
    if path.is_file():
        for d in (path.parent, path.parent.parent):
            if (d / CONFIG_NAME).is_file():
                return path, d / CONFIG_NAME
        raise ValueError(f"{path}: no {CONFIG_NAME} beside it or in its parent directory")
    if not path.is_dir():
        raise ValueError(f"policy path {path} does not exist")
    for cand in (path / "best" / MODEL_NAME, path / MODEL_NAME, latest_checkpoint(path)):
        if cand is not None and cand.is_file():
            return cand, path / CONFIG_NAME
    raise ValueError(f"{path}: no model.zip, best/model.zip or checkpoint in this directory")


def load_model(algo: str, model_path: Path) -> Any:
    """Load an SB3 model on CPU; a corrupt file is a ValueError naming it."""
    cls = algo_class(algo)
    try:
        return cls.load(str(model_path), device="cpu")
    except Exception as exc:  # zipfile, pickle, torch and KeyError alike
        raise ValueError(f"cannot load {algo} model from {model_path}: {exc}") from exc


def load_stats(stats_path: Path | None) -> Any:
    """Unpickle VecNormalize statistics (without a venv), or None."""
    if stats_path is None:
        return None
    try:
        with stats_path.open("rb") as f:
            stats = pickle.load(f)
    except Exception as exc:
        raise ValueError(f"cannot read normalisation statistics {stats_path}: {exc}") from exc
    stats.training = False
    return stats


def check_spaces(model: Any, stats: Any, env: Any, agent: str, cfg: dict, where: Path) -> None:
    """Raise ValueError if the model cannot act for ``agent`` in ``env``."""
    res = cfg.get("residual", {}) or {}
    include = cfg["mode"] == "residual" and bool(res.get("include_base_action", False))
    view = threat_view(env.obs_layout(agent), res) if cfg["mode"] == "residual" else None
    want_obs = (
        view.observation_space
        if view is not None
        else residual_observation_space(
            env.observation_space(agent), env.action_space(agent), include
        )
    )
    want_act = env.action_space(agent).shape
    got_obs, got_act = model.observation_space.shape, model.action_space.shape
    if got_obs != want_obs.shape or got_act != want_act:
        raise ValueError(
            f"{where}: model spaces (obs {got_obs}, action {got_act}) do not match {agent!r} in "
            f"this env (obs {want_obs.shape}, action {want_act})"
        )
    mean = getattr(getattr(stats, "obs_rms", None), "mean", None)
    if mean is not None and np.shape(mean) != want_obs.shape:
        raise ValueError(
            f"{where}: normalisation statistics have shape {np.shape(mean)}, "
            f"expected {want_obs.shape}"
        )


def check_config(cfg: dict, agent: str, where: Path) -> None:
    for key, valid in (("algo", ALGOS), ("mode", MODES)):
        if cfg.get(key) not in valid:
            raise ValueError(f"{where}: {key} {cfg.get(key)!r} is not one of {list(valid)}")
    if cfg.get("learner") != agent:
        raise ValueError(
            f"{where}: the model was trained for {cfg.get('learner')!r}, not {agent!r}"
        )


def load_policy(path: str | Path, env: Any, agent: str) -> Any:
    """A ``Policy`` for ``agent`` in ``env`` from a run/model directory or a model zip."""
    model_path, cfg_path = resolve(path)
    cfg = read_config(cfg_path)
    check_config(cfg, agent, cfg_path)
    model = load_model(cfg["algo"], model_path)
    stats = load_stats(stats_for(model_path))
    check_spaces(model, stats, env, agent, cfg, model_path)
    repeat = int((cfg.get("env") or {}).get("action_repeat", 1))
    log.info("loaded %s %s policy for %s from %s", cfg["algo"], cfg["mode"], agent, model_path)
    if cfg["mode"] == "replace":
        return SB3Policy(model, stats, repeat)
    return residual_from(model, stats, env, agent, cfg)


def residual_from(model: Any, stats: Any, env: Any, agent: str, cfg: dict) -> ResidualPolicy:
    """Compose the expert of ``agent`` with a trained residual as recorded in ``cfg``."""
    from agents.expert import make_expert_team

    recorded = cfg.get("expert_digest")
    if recorded and recorded != expert_digest():
        log.warning(
            "the expert's source changed since this residual was trained (digest %s, now %s)",
            recorded,
            expert_digest(),
        )
    base = make_expert_team(env)[agent]
    repeat = int((cfg.get("env") or {}).get("action_repeat", 1))
    return compose_residual(
        base, SB3Policy(model, stats), env.obs_layout(agent), cfg.get("residual") or {}, repeat
    )


def compose_residual(
    base: Any, residual: Any, layout: Any, res: dict, repeat: int
) -> ResidualPolicy:
    """``base`` + ``residual`` as a run's ``residual`` section (a dict) records it: scale,
    expert action in the observation, threat gate and threat view."""
    gate = None
    if res.get("gate"):
        params = GateParams(
            float(res.get("gate_min_speed", GateParams.min_speed)),
            float(res.get("gate_max_distance", GateParams.max_distance)),
        )
        gate = ThreatGate(layout, params)
    return ResidualPolicy(
        base,
        residual,
        float(res.get("scale", 0.5)),
        bool(res.get("include_base_action", False)),
        repeat,
        gate,
        threat_view(layout, res),
    )


def threat_view(layout: Any, res: dict) -> ThreatView | None:
    """The residual's ``ThreatView`` when it was trained with ``features: threat``."""
    if res.get("features", "full") != "threat":
        return None
    speed = float(res.get("gate_min_speed", GateParams.min_speed))
    return ThreatView(layout, min_speed=speed)
