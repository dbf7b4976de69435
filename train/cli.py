"""``python -m train``: train a replace or residual SB3 learner for one agent.

Example::

    python -m train --config train/configs/residual_drone.yaml --steps 300000 --out runs/rd
    python -m train --algo sac --mode replace --learner rover_0 --steps 20000 --out runs/x
    python -m train --out runs/rd --resume --steps 400000     # continue a run
    python -m train --mode replace --learner rover_0 --num-envs 16 --out runs/v16
    python -m train --mode replace --learner rover_0 --num-envs 16 --num-workers 2 --out runs/w2

Values come from the defaults, then ``--config``, then flags. An existing run directory is
never overwritten: pass ``--resume`` (same settings; ``--steps`` may grow) or a new ``--out``.
"""

from __future__ import annotations

import argparse
import logging
import sys
from pathlib import Path

from agents.sb3 import ALGOS, CONFIG_NAME, MODES
from train.config import LEARNERS, SUITES, TrainConfig, load_yaml, merge
from train.rundir import RunDirError

log = logging.getLogger("train")

FLAGS = ("algo", "mode", "learner", "suite", "steps", "seed", "out", "num_envs", "num_workers")


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m train",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--config", help="YAML file of TrainConfig values")
    p.add_argument("--algo", choices=ALGOS)
    p.add_argument("--mode", choices=MODES)
    p.add_argument("--learner", choices=LEARNERS)
    p.add_argument("--suite", choices=SUITES)
    p.add_argument("--steps", type=int, help="learner decisions (SB3 timesteps)")
    p.add_argument("--seed", type=int)
    p.add_argument("--out", help="run directory (e.g. runs/residual-drone)")
    p.add_argument(
        "--num-envs",
        type=int,
        help="worlds stepped together in one batched vector env (default 1: one env)",
    )
    p.add_argument(
        "--num-workers",
        type=int,
        help="processes the --num-envs worlds are split over (default 1: all in this one)",
    )
    p.add_argument("--resume", action="store_true", help="continue the run in --out")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--max-minutes", type=float, help="wall-clock budget of this invocation")
    p.add_argument(
        "--init-from", help="start a replace run from this cloned model folder (train.imitate)"
    )
    return p


def resolve_config(args: argparse.Namespace) -> TrainConfig:
    """Defaults <- stored run config (when resuming) <- --config file <- flags."""
    raw: dict = {}
    if args.resume:
        raw = load_yaml(stored_run_config(args.out))
    if args.config:
        raw = merge(raw, load_yaml(args.config))
    flags = {k: getattr(args, k) for k in FLAGS if getattr(args, k) is not None}
    if args.no_progress:
        flags["progress_bar"] = False
    if args.max_minutes is not None:
        flags["max_minutes"] = args.max_minutes
    if args.init_from is not None:
        flags["init_from"] = args.init_from
    return TrainConfig.from_dict(merge(raw, flags), where=args.config or "flags")


def stored_run_config(out: str | None) -> Path:
    """The config of the run that ``--resume`` continues; refuses a missing run."""
    if not out:
        raise RunDirError("--resume needs --out: the run directory to continue")
    stored = Path(out) / CONFIG_NAME
    if not stored.is_file():
        what = "does not exist" if not Path(out).exists() else f"has no {CONFIG_NAME}"
        raise RunDirError(
            f"cannot resume {out}: it {what}, so there is no run to continue (drop --resume "
            "to start a new run there)"
        )
    return stored


def check_out_dir(out: Path) -> None:
    """Refuse an ``--out`` that cannot be a run directory, before training builds anything."""
    if out.exists() and not out.is_dir():
        raise RunDirError(f"--out {out} is a file, not a run directory")
    try:  # an empty directory is a fresh run's, so making it early loses nothing
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise RunDirError(f"--out {out}: cannot create the run directory ({exc.strerror})") from exc


def _remove_if_empty(made: Path | None) -> None:
    """Remove the run directory this command made if a refused start left it empty."""
    if made is not None and made.is_dir() and not any(made.iterdir()):
        made.rmdir()


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s: %(message)s")
    from train.runner import train

    made: Path | None = None
    try:
        cfg = resolve_config(args)
        made = None if Path(cfg.out).exists() else Path(cfg.out)
        check_out_dir(Path(cfg.out))
        out = train(cfg, resume=args.resume)
    except (RunDirError, ValueError, OSError) as exc:
        _remove_if_empty(made)
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(f"run directory: {out}")
    return 0
