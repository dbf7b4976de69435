"""Run directories: create a new run, resume an existing one, or refuse clearly.

Layout of ``<out>/``: ``config.yaml`` (resolved), ``checkpoints/ckpt_<n>_steps.zip`` (+
``ckpt_vecnormalize_<n>_steps.npz`` and ``.pkl``, SAC/TD3 also the replay buffer), ``best/``
(best on the validation seeds), ``model.zip`` + ``vecnormalize.npz`` + ``vecnormalize.pkl`` (end
of training), ``eval.csv`` (learning curve) and
``learning_curve.png``, ``logs/`` (TensorBoard and CSV). The ``.npz``
statistics are what ``agents.sb3.load_policy`` reads (no pickle); the pickled ``.pkl`` serve
``--resume`` (SB3's ``VecNormalize.load``) and SB3's own tools.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import yaml

from agents.sb3 import CONFIG_NAME, latest_checkpoint
from train.config import RECORD_KEYS, TrainConfig, config_differences

RESUMABLE_CHANGES = ("steps", "progress_bar", "max_minutes", "num_workers")
"""Settings a resumed run may change (``num_workers`` changes how the worlds are stepped, not
what they give)."""


class RunDirError(ValueError):
    """The run directory cannot be used as asked (exists, or does not match)."""


@dataclass(frozen=True)
class RunPlan:
    """What to do with the run directory."""

    out: Path
    config: TrainConfig
    checkpoint: Path | None
    """Checkpoint to resume from (None: start fresh)."""


def plan_run(cfg: TrainConfig, resume: bool) -> RunPlan:
    """Decide fresh start or resume; never touches an existing run without ``resume``."""
    out = Path(cfg.out)
    cfg_file = out / CONFIG_NAME
    if out.exists() and not out.is_dir():
        raise RunDirError(f"run directory {out} is a file, not a directory")
    if not out.exists() or not any(out.iterdir()):
        if resume:
            raise RunDirError(f"cannot resume {out}: there is no run there (no {CONFIG_NAME})")
        return RunPlan(out, cfg, None)
    if not resume:
        raise RunDirError(
            f"run directory {out} already exists and is not empty; pass --resume to continue "
            "it, or choose another --out (nothing was overwritten)"
        )
    if not cfg_file.is_file():
        raise RunDirError(f"cannot resume {out}: it has no {CONFIG_NAME}")
    stored = yaml.safe_load(cfg_file.read_text())
    if isinstance(stored, dict):
        stored.setdefault("num_envs", 1)  # runs recorded before the key existed had one env
    diff = config_differences(stored, cfg.to_dict(), ignore=RESUMABLE_CHANGES)
    if diff:
        raise RunDirError(
            f"cannot resume {out}: the config differs from the stored one in "
            f"{diff}; resume with the same settings (only --steps may change)"
        )
    return RunPlan(out, cfg, latest_checkpoint(out))


def write_config(out: Path, cfg: TrainConfig, record: dict) -> None:
    """Write the resolved config with its record (expert digest, versions)."""
    out.mkdir(parents=True, exist_ok=True)
    data = cfg.to_dict() | {k: v for k, v in record.items() if k in RECORD_KEYS}
    (out / CONFIG_NAME).write_text(yaml.safe_dump(data, sort_keys=False))
