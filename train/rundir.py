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

RESUMABLE_CHANGES = ("steps", "progress_bar", "max_minutes", "num_workers", "out")
"""Settings a resumed run may change (``num_workers`` changes how the worlds are stepped, not
what they give; ``out``: a run folder moved or copied elsewhere resumes where it now is)."""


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
    """Decide fresh start or resume; never touches an existing run without ``resume``. A
    resumed run without a checkpoint starts from step 0 only if nothing but its
    ``config.yaml`` is there; one that holds anything a fresh start would overwrite
    (``model.zip``, ``best/``, ``eval.csv``, ``logs/``) is refused."""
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
    checkpoint = latest_checkpoint(out)
    if checkpoint is None:
        written = run_outputs(out)
        if written:
            hint = (
                f"delete {out / 'logs'} to start it again from step 0"
                if written == ["logs/"]  # stopped before its first checkpoint
                else "restore the checkpoints"
            )
            raise RunDirError(
                f"cannot resume {out}: no checkpoint to resume in {out / 'checkpoints'}; "
                f"starting again from step 0 would overwrite what the run already wrote "
                f"({', '.join(written)}). Nothing was changed: {hint}, or train a new run "
                "with another --out"
            )
    return RunPlan(out, cfg, checkpoint)


def run_outputs(out: Path) -> list[str]:
    """The entries of ``out`` besides its ``config.yaml`` that hold a file (what a run wrote:
    model, statistics, ``best/``, ``eval.csv``, logs); empty directories do not count."""
    found = []
    for entry in sorted(out.iterdir()):
        if entry.name == CONFIG_NAME:
            continue
        if not entry.is_dir() or any(not p.is_dir() for p in entry.rglob("*")):
            found.append(entry.name + ("/" if entry.is_dir() else ""))
    return found


def write_config(out: Path, cfg: TrainConfig, record: dict) -> None:
    """Write the resolved config with its record (expert digest, versions)."""
    out.mkdir(parents=True, exist_ok=True)
    data = cfg.to_dict() | {k: v for k, v in record.items() if k in RECORD_KEYS}
    (out / CONFIG_NAME).write_text(yaml.safe_dump(data, sort_keys=False))
