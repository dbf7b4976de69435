"""``python -m train.collect``: expert demonstrations of one agent as a Minari dataset.

Example::

    python -m train.collect --learner rover_0 --suite paper-dynamic --episodes 50 \\
        --dataset-id hetswarm/rover-dynamic-v0 --out runs/datasets

Every agent is driven by the expert; the dataset records the learner's single-agent view
(``SingleAgentEnv``: training layouts of ``--suite``, drawn as ``python -m train`` draws them,
team reward): per episode the learner's raw observations at every env step (48 Hz), its
expert's actions, rewards, numeric infos and the reset seed (format:
``agents.imitation.data``). Frames are stored unstacked: ``--history`` and ``--history-stride``
are recorded as the suggested frame stack (``train.imitate``'s defaults), applied by the loader
(``load_demonstrations``) with frames the learner's action repeat times the history stride env
steps apart. Episode ``i`` is reset with seed ``--seed + i``; resetting the same view
(``make_view``) with that seed and stepping the recorded actions replays it.

Datasets land under ``--out`` (Minari's ``MINARI_DATASETS_PATH``; default ``runs/datasets``),
never in ``~/.minari``. An existing dataset id is refused (nothing is overwritten), and so is an
id outside Minari's grammar, before any episode runs. The dataset is written into a hidden
staging folder of ``--out`` (``.collect-*``) and moved to its id's folder when complete: a run
that fails or is stopped leaves no partial dataset under the id. A staging folder holds this
tool's lock file (``.collect.lock``, ``flock``-ed while the run lives); one whose lock nobody
holds was left by a killed run and is removed by the next collection into the same ``--out``
(a ``.collect-*`` folder without the lock file is only named in a warning, never removed).
"""

from __future__ import annotations

import argparse
import contextlib
import fcntl
import logging
import os
import shutil
import stat
import sys
import tempfile
import warnings
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

from agents.imitation.data import check_dataset_id, dataset_dir, datasets_root
from agents.imitation.dataset_files import DATA_FORMAT, INFO_KEY, MAX_EPISODES
from agents.imitation.history import check_history
from agents.sb3 import expert_digest
from hetswarm_marl.wrappers import SingleAgentEnv
from train.config import LEARNERS, SUITES, EnvSection, TrainConfig
from train.envs import SuiteSampler, make_parallel_env, make_team

log = logging.getLogger("train.collect")

DEFAULT_ROOT = "runs/datasets"
CHUNK_EPISODES = 10
"""Episodes held in memory before they are written."""
MAX_EPISODE_STEPS = 100_000
STEP_INFO_SKIP = ("is_success", "team_rewards")
"""View infos not stored per step (present at the end only, or a nested mapping)."""
STAGING_PREFIX = ".collect-"
STAGING_LOCK = ".collect.lock"
"""The lock file in a staging folder: held (``flock``) by the collection writing there."""
MAX_RECORDED_SEED = 2**63 - 1
"""The largest episode seed a dataset records: the seed goes into the HDF5 file as a 64-bit
integer (h5py refuses a Python int past 2**64 after the episode has run); signed, to be safe."""
NAMESPACE_FILE = "namespace_metadata.json"


def make_view(
    learner: str, suite: str, time_limit_s: float | None = None
) -> tuple[SingleAgentEnv, Any]:
    """The learner's raw single-agent view (partners: the expert; training layouts of
    ``suite``; team reward; no action repeat) and the learner's own expert."""
    cfg = TrainConfig(
        mode="replace", learner=learner, suite=suite, env=EnvSection(time_limit_s=time_limit_s)
    )
    env = make_parallel_env(cfg)
    team = make_team(cfg, env)
    partners = {a: p for a, p in team.items() if a != learner}
    sampler = SuiteSampler(suite, time_limit_s)
    view = SingleAgentEnv(env, learner, partners, cfg.env.reward, sampler)
    return view, team[learner]


def _step_info(info: dict, keys: tuple[str, ...]) -> dict[str, Any]:
    return {k: np.asarray(info[k]) for k in keys}


def expert_episode(view: SingleAgentEnv, expert: Any, seed: int) -> tuple[Any, dict[str, Any]]:
    """One expert episode as a Minari ``EpisodeBuffer``, and its outcome."""
    from minari.data_collector import EpisodeBuffer

    obs, info = view.reset(seed=seed)
    expert.reset()
    keys = tuple(k for k in info if k not in STEP_INFO_SKIP)
    observations, actions, rewards, terms, truncs = [obs], [], [], [], []
    infos = [_step_info(info, keys)]
    for _ in range(MAX_EPISODE_STEPS):
        action = np.asarray(expert.predict(obs)[0], dtype=np.float32)
        obs, reward, terminated, truncated, info = view.step(action)
        observations.append(obs)
        actions.append(action)
        rewards.append(float(reward))
        terms.append(bool(terminated))
        truncs.append(bool(truncated))
        infos.append(_step_info(info, keys))
        if terminated or truncated:
            break
    else:
        raise RuntimeError(f"episode with seed {seed} ran past {MAX_EPISODE_STEPS} steps")
    buffer = EpisodeBuffer(
        seed=seed,
        observations=np.stack(observations).astype(np.float32),
        actions=np.stack(actions),
        rewards=rewards,
        terminations=terms,
        truncations=truncs,
        infos={k: np.stack([i[k] for i in infos]) for k in keys},
    )
    outcome = {
        "success": bool(info.get("is_success", False)),
        "termination_reason": int(info["termination_reason"]),
        "steps": len(actions),
    }
    return buffer, outcome


def dataset_record(args: argparse.Namespace, view: SingleAgentEnv) -> dict[str, Any]:
    """The ``hetswarm`` metadata of the dataset (see ``agents.imitation.data``)."""
    env = view.env
    layout = env.obs_layout(args.learner)
    return {
        "format": DATA_FORMAT,
        "learner": args.learner,
        "suite": args.suite,
        "seed": args.seed,
        "episodes": args.episodes,
        "history": args.history,
        "history_stride": args.history_stride,
        "time_limit_s": args.time_limit,
        "layouts": SuiteSampler.VERSION,
        "reward": view.reward_mode,
        "ctrl_hz": int(env.config.sim.ctrl_hz),
        "steps_per_record": 1,
        "expert": "agents.expert default profile",
        "expert_digest": expert_digest(),
        "obs_fields": {n: [s.start, s.stop] for n, s in layout.slices.items()},
    }


def _write(dataset: Any, buffers: list, args: argparse.Namespace, view: SingleAgentEnv) -> Any:
    """Create the dataset from the first chunk, or append a chunk."""
    import minari

    if dataset is not None:
        dataset.update_dataset_from_buffer(buffers)
        return dataset
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=r".*(env_spec|eval_env).*", category=UserWarning)
        dataset = minari.create_dataset_from_buffers(
            dataset_id=args.dataset_id,
            buffer=buffers,
            observation_space=view.observation_space,
            action_space=view.action_space,
            algorithm_name=f"hetswarm expert ({expert_digest()})",
            author="HetSwarm-MARL",
            author_email="n/a",
            code_permalink="train/collect.py",
            description=f"Expert rollouts of {args.learner} on {args.suite} layouts "
            "(raw 48 Hz frames; see agents/imitation/data.py)",
        )
    dataset.storage.update_metadata({INFO_KEY: dataset_record(args, view)})
    return dataset


@contextlib.contextmanager
def staged(out: Path, dataset_id: str) -> Iterator[Path]:
    """A fresh hidden staging root in ``out`` for Minari to write ``dataset_id`` into; when
    the block succeeds the dataset's folder is moved to ``out / dataset_id`` (``publish``).
    The staging root is removed either way, and so is ``out`` if this call created it and it
    is left empty: after a failure nothing is left under the id."""
    created = not out.exists()
    out.mkdir(parents=True, exist_ok=True)
    remove_stale_stages(out)
    stage = Path(tempfile.mkdtemp(prefix=STAGING_PREFIX, dir=out))
    lock = None
    published = False
    try:
        lock = _lock_stage(stage)
        yield stage
        publish(stage, out, dataset_id)
        published = True
    finally:
        shutil.rmtree(stage, ignore_errors=True)
        if lock is not None:
            os.close(lock)
        if created and not published:
            with contextlib.suppress(OSError):
                out.rmdir()


def _lock_stage(stage: Path) -> int:
    """Hold ``stage``'s lock file for this process's lifetime (the kernel drops the ``flock``
    however the process ends); the open descriptor. The file is locked under a temporary name
    and then renamed, so a ``STAGING_LOCK`` that exists is never free while its run lives."""
    tmp = stage / f"{STAGING_LOCK}.tmp"
    fd = os.open(tmp, os.O_RDWR | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW, 0o600)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        os.write(fd, f"{os.getpid()}\n".encode())
        os.rename(tmp, stage / STAGING_LOCK)
    except BaseException:
        os.close(fd)
        raise
    return fd


def remove_stale_stages(out: Path) -> list[Path]:
    """Remove the staging folders in ``out`` that killed collections left (their lock file is
    held by no process); the folders removed. A ``.collect-*`` folder without the lock file
    (another tool's, or one made before the lock existed) is named in a warning and kept."""
    removed: list[Path] = []
    for entry in sorted(out.iterdir()):
        if not entry.name.startswith(STAGING_PREFIX) or entry.is_symlink() or not entry.is_dir():
            continue
        if _remove_if_abandoned(entry):
            log.info("removed %s, the staging folder of a collection that was stopped", entry)
            removed.append(entry)
        elif not (entry / STAGING_LOCK).exists():
            log.warning(
                "%s looks like a staging folder of an interrupted collection but has no %s; "
                "it was left alone (remove it if no collection is running)",
                entry,
                STAGING_LOCK,
            )
    return removed


def _remove_if_abandoned(stage: Path) -> bool:
    """Remove ``stage`` if its lock file is a regular file that no process holds."""
    try:
        fd = os.open(stage / STAGING_LOCK, os.O_RDONLY | os.O_NOFOLLOW | os.O_NONBLOCK)
    except OSError:
        return False
    try:
        if not stat.S_ISREG(os.fstat(fd).st_mode):
            return False
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:  # a live collection holds it
            return False
        shutil.rmtree(stage, ignore_errors=True)
        return not stage.exists()
    finally:
        os.close(fd)


def publish(stage: Path, out: Path, dataset_id: str) -> None:
    """Move the dataset written under ``stage`` to ``out`` (one rename, same file system) and
    give each of its namespaces Minari's namespace file if ``out`` has none yet."""
    target = dataset_dir(out, dataset_id)
    if target.exists():
        raise ValueError(
            f"dataset {dataset_id!r} appeared under {out} during the collection; this run's "
            "dataset was discarded (nothing was overwritten)"
        )
    target.parent.mkdir(parents=True, exist_ok=True)
    os.rename(stage / dataset_id, target)
    parts = dataset_id.split("/")[:-1]
    for depth in range(1, len(parts) + 1):
        namespace = Path(*parts[:depth])
        source, dest = stage / namespace / NAMESPACE_FILE, out / namespace / NAMESPACE_FILE
        if source.is_file() and not dest.exists():
            try:
                shutil.copyfile(source, dest)
            except OSError as exc:  # the dataset is in place; Minari lists it without one
                log.warning("could not write %s: %s", dest, exc)


def _roll_out(args: argparse.Namespace, view: SingleAgentEnv, expert: Any) -> list[dict]:
    """Roll out and write the episodes under Minari's current root; their outcomes."""
    dataset, buffers, outcomes = None, [], []
    for i in range(args.episodes):
        buffer, outcome = expert_episode(view, expert, args.seed + i)
        buffers.append(buffer)
        outcomes.append(outcome)
        log.info("episode %d/%d: %s", i + 1, args.episodes, outcome)
        if len(buffers) == CHUNK_EPISODES or i == args.episodes - 1:
            dataset = _write(dataset, buffers, args, view)
            buffers = []
    dataset.storage.update_episode_metadata(outcomes, range(len(outcomes)))
    return outcomes


def collect(args: argparse.Namespace) -> list[dict[str, Any]]:
    """Roll out and write ``args.episodes`` expert episodes as the dataset ``args.dataset_id``
    under ``args.out`` (staged, ``staged``); their outcomes."""
    view, expert = make_view(args.learner, args.suite, args.time_limit)
    try:
        with staged(Path(args.out), args.dataset_id) as stage, datasets_root(stage):
            return _roll_out(args, view, expert)
    finally:
        view.close()


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m train.collect",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--learner", choices=LEARNERS, required=True)
    p.add_argument("--suite", choices=SUITES, default="paper-dynamic")
    p.add_argument("--episodes", type=int, default=20)
    p.add_argument("--seed", type=int, default=0, help="seed of the first episode")
    p.add_argument("--dataset-id", required=True, help="Minari id, namespace/name-v<N>")
    p.add_argument("--out", default=DEFAULT_ROOT, help="datasets folder (MINARI_DATASETS_PATH)")
    p.add_argument("--history", type=int, default=4, help="suggested frame stack (recorded)")
    p.add_argument(
        "--history-stride",
        type=int,
        default=1,
        help="suggested decisions between stacked frames (recorded)",
    )
    p.add_argument("--time-limit", type=float, help="episode time limit override (s)")
    return p


def check_args(args: argparse.Namespace) -> None:
    """Clear errors for bad values, before any episode is run."""
    check_dataset_id(args.dataset_id)
    check_history(args.history, "--history")
    check_history(args.history_stride, "--history-stride")
    if not 1 <= args.episodes <= MAX_EPISODES:
        raise ValueError(
            f"--episodes must be an integer in [1, {MAX_EPISODES}], got {args.episodes}"
        )
    if not 0 <= args.seed <= MAX_RECORDED_SEED - (args.episodes - 1):
        raise ValueError(
            f"--seed must be >= 0 and --seed + --episodes - 1 < 2**63 (a dataset records each "
            f"episode's seed as a 64-bit integer); got --seed {args.seed} with --episodes "
            f"{args.episodes}"
        )
    if args.time_limit is not None and not (0 < args.time_limit < float("inf")):
        raise ValueError(
            f"--time-limit must be a positive number of seconds, got {args.time_limit}"
        )
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise ValueError(f"--out {out} is a file, not a datasets folder")
    if dataset_dir(out, args.dataset_id).exists():
        raise ValueError(
            f"dataset {args.dataset_id!r} already exists under {out}; choose another id or "
            "version (nothing was overwritten)"
        )


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s: %(message)s")
    try:
        check_args(args)
        outcomes = collect(args)
    except (ValueError, OSError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    wins = sum(o["success"] for o in outcomes)
    steps = sum(o["steps"] for o in outcomes)
    print(
        f"dataset {args.dataset_id} in {Path(args.out) / args.dataset_id}: "
        f"{len(outcomes)} episodes, {steps} steps, expert success {wins}/{len(outcomes)}"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
