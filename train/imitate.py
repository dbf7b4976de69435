"""``python -m train.imitate``: behaviour cloning, then DAgger rounds, into a model folder.

Example::

    python -m train.collect --learner rover_0 --suite paper-dynamic --episodes 50 \\
        --dataset-id hetswarm/rover-dynamic-v0
    python -m train.imitate --dataset hetswarm/rover-dynamic-v0 --rounds 3 --out runs/bc-rover
    python -m eval --suite paper-dynamic --policy rover_0=runs/bc-rover
    python -m train --mode replace --learner rover_0 --init-from runs/bc-rover ...  # fine-tune

The learner's policy is an SB3 ``MlpPolicy`` (PPO's by default) on a frame stack of
``--history`` decision observations taken ``--history-stride`` decisions apart, one decision
every ``--action-repeat`` env steps: frames ``--action-repeat * --history-stride`` env steps
apart, so a stack spans ``(history - 1) * history_stride`` decisions
(``agents.imitation.history``; both default to the dataset's suggestion, a stride of 1 for a
dataset that records none). It is cloned on every step of the demonstrations
(``agents.imitation.bc``), then each DAgger round rolls it out on fresh training layouts of the
dataset's suite with the expert relabelling every decision (``agents.imitation.dagger``) and
retrains on the aggregate. ``--algo recurrent_ppo`` (sb3-contrib's ``RecurrentPPO``) gives it
an LSTM (``--lstm-hidden``) before those layers, which carries state over the episode as the
stateful expert does; it is then cloned on the demonstrations as sequences of decisions,
through windows of ``--seq-len`` decisions (``agents.imitation.sequences``). ``--leader-trail``
(a rover learner) appends the leader's flown path, recorded every env step, to each frame
(``agents.imitation.trail``): the rover expert follows that path, which no stack holds.

``--out`` is a model folder (``config.yaml`` with ``env.history``, ``env.history_stride`` and
``env.leader_trail``,
``model.zip``, ``vecnormalize.npz``) that ``agents.sb3.load_policy`` and ``python -m eval
--policy`` load, holding the final policy; the stages are model folders too (``bc/``,
``dagger-1/``, ...), and ``imitation.json`` records the data sizes, losses, action errors and
rollout outcomes of each stage. ``--val-episodes N`` then evaluates every stage on ``N`` episodes
of the suite (eval run seed ``--val-seed``, the expert driving the other agents) and writes the
run's learning curve, ``eval.csv`` and ``learning_curve.png`` (``train.stages``, which also does
it for a finished run).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import logging
import math
import sys
from pathlib import Path
from typing import Any

import yaml

from agents.imitation.bc import (
    LOSSES,
    BCConfig,
    action_mse,
    behaviour_clone,
    make_model,
    observation_stats,
    write_stats,
)
from agents.imitation.dagger import DAggerConfig, dagger
from agents.imitation.data import (
    Demonstrations,
    dataset_info,
    load_demonstrations,
    open_dataset,
)
from agents.imitation.history import check_history, stacked_space
from agents.imitation.trail import LeaderTrail
from agents.sb3 import CONFIG_NAME, MODEL_NAME, RECURRENT, STATS_NAME, check_sb3_seed
from train.collect import DEFAULT_ROOT, make_view
from train.config import LEARNERS, SUITES, EnvSection, TrainConfig
from train.stages import SUMMARY_NAME, Validation, validate_stages

log = logging.getLogger("train.imitate")

ALGOS = ("ppo", "sac", "recurrent_ppo")
MAX_NET_WIDTH = 4096
MAX_NET_DEPTH = 16
MAX_LR = 1.0


@dataclasses.dataclass(frozen=True)
class Plan:
    """Everything ``imitate`` needs, resolved from the flags and the dataset."""

    dataset: str
    data_root: Path
    out: Path
    algo: str
    learner: str
    suite: str
    time_limit_s: float | None
    history: int
    history_stride: int
    """Decisions between the stacked frames."""
    action_repeat: int
    leader_trail: bool
    """Append the leader's path to each frame (``agents.imitation.trail``)."""
    net_arch: list[int]
    lstm_hidden: int
    """Hidden size of a ``recurrent_ppo`` learner's LSTM (unused otherwise)."""
    seed: int
    bc: BCConfig
    retrain: BCConfig
    """BC settings of each DAgger retraining (its own epochs)."""
    dagger: DAggerConfig
    validation: Validation | None = None
    """Evaluate every stage after the last (``train.stages``); None: do not."""


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m train.imitate",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--dataset", required=True, help="Minari id written by python -m train.collect")
    p.add_argument("--data-root", default=DEFAULT_ROOT, help="datasets folder of train.collect")
    p.add_argument("--out", required=True, help="model folder to write (must not exist)")
    p.add_argument("--learner", choices=LEARNERS, help="default: the dataset's")
    p.add_argument("--algo", choices=ALGOS, default="ppo")
    p.add_argument("--history", type=int, help="frames stacked (default: the dataset's)")
    p.add_argument(
        "--history-stride",
        type=int,
        help="decisions between stacked frames (default: the dataset's, else 1)",
    )
    p.add_argument("--action-repeat", type=int, default=EnvSection.action_repeat)
    p.add_argument(
        "--leader-trail",
        action="store_true",
        help="a rover learner also sees its leader's flown path (agents.imitation.trail)",
    )
    p.add_argument("--net-arch", default="64,64", help="hidden widths, e.g. 256,256")
    p.add_argument(
        "--lstm-hidden", type=int, default=128, help="recurrent_ppo: the LSTM's hidden size"
    )
    p.add_argument(
        "--seq-len",
        type=int,
        default=64,
        help="recurrent_ppo: decisions per training sequence (back-propagation through time)",
    )
    p.add_argument("--epochs", type=int, default=20, help="BC epochs on the demonstrations")
    p.add_argument("--batch-size", type=int, default=256)
    p.add_argument("--lr", type=float, default=1e-3)
    p.add_argument("--loss", choices=LOSSES, default="mse")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--rounds", type=int, default=3, help="DAgger rounds (0: BC only)")
    p.add_argument("--episodes-per-round", type=int, default=5)
    p.add_argument("--beta", type=float, default=0.5, help="expert share, first DAgger round")
    p.add_argument("--beta-decay", type=float, default=0.5)
    p.add_argument("--dagger-epochs", type=int, default=10, help="epochs of each retraining")
    p.add_argument("--dagger-seed", type=int, default=100_000, help="seed of the first rollout")
    p.add_argument("--suite", help="DAgger layouts (default: the dataset's suite)")
    p.add_argument("--time-limit", type=float, help="DAgger episode limit (default: dataset's)")
    p.add_argument(
        "--val-episodes",
        type=int,
        default=0,
        help="evaluate every stage on this many episodes of the suite, for the learning curve "
        "(0: none)",
    )
    p.add_argument("--val-seed", type=int, default=100, help="eval run seed of that evaluation")
    p.add_argument("--val-workers", type=int, default=1, help="eval workers of that evaluation")
    return p


def _net_arch(text: str) -> list[int]:
    try:
        widths = [int(w) for w in text.split(",")]
    except ValueError:
        widths = []
    if not widths or any(w < 1 for w in widths):
        raise ValueError(f"--net-arch must be comma-separated positive widths, got {text!r:.40}")
    if len(widths) > MAX_NET_DEPTH or max(widths) > MAX_NET_WIDTH:
        raise ValueError(
            f"--net-arch must be at most {MAX_NET_DEPTH} layers of at most {MAX_NET_WIDTH} "
            f"units, got {text!r:.40}"
        )
    return widths


def _lr(value: float) -> float:
    if not (isinstance(value, float | int) and math.isfinite(value) and 0 < value <= MAX_LR):
        raise ValueError(f"--lr must be a finite number in (0, {MAX_LR:g}], got {value!r:.40}")
    return float(value)


def _dataset_field(value: str, valid: tuple[str, ...], field: str, dataset: str) -> str:
    """A value recorded by the dataset (its ``hetswarm`` metadata), checked against ``valid``."""
    if value not in valid:
        raise ValueError(
            f"dataset {dataset!r}: hetswarm.{field} is {value!r:.40}; valid: {list(valid)}"
        )
    return value


def resolve_plan(args: argparse.Namespace) -> Plan:
    """Flags and the dataset's record, checked; ValueError naming the flag otherwise."""
    out = Path(args.out)
    if out.exists() and (not out.is_dir() or any(out.iterdir())):
        raise ValueError(f"--out {out} already exists; choose a new folder (nothing overwritten)")
    info = dataset_info(open_dataset(args.dataset, args.data_root))
    _dataset_field(info["learner"], LEARNERS, "learner", args.dataset)
    learner = args.learner or info["learner"]
    if learner != info["learner"]:
        raise ValueError(
            f"--learner {learner} but dataset {args.dataset!r} records {info['learner']}"
        )
    history = check_history(info["history"] if args.history is None else args.history, "--history")
    stride = info.get("history_stride", 1) if args.history_stride is None else args.history_stride
    stride = check_history(stride, "--history-stride")
    repeat = check_history(args.action_repeat, "--action-repeat")
    if args.leader_trail and not learner.startswith("rover"):
        raise ValueError(f"--leader-trail is for a rover learner, not {learner}")
    suite = args.suite or _dataset_field(info["suite"], SUITES, "suite", args.dataset)
    net_arch = _net_arch(args.net_arch)
    check_sb3_seed(args.seed, "--seed")  # the cloned SB3 model's seed too
    bc = BCConfig(
        args.epochs, args.batch_size, _lr(args.lr), args.loss, seed=args.seed, seq_len=args.seq_len
    )
    time_limit = info.get("time_limit_s") if args.time_limit is None else args.time_limit
    return Plan(
        dataset=args.dataset,
        data_root=Path(args.data_root),
        out=out,
        algo=args.algo,
        learner=learner,
        suite=suite,
        time_limit_s=time_limit,
        history=history,
        history_stride=stride,
        action_repeat=repeat,
        leader_trail=args.leader_trail,
        net_arch=net_arch,
        lstm_hidden=check_history(args.lstm_hidden, "--lstm-hidden"),
        seed=args.seed,
        bc=bc,
        retrain=dataclasses.replace(bc, epochs=args.dagger_epochs),
        dagger=DAggerConfig(
            args.rounds, args.episodes_per_round, args.beta, args.beta_decay, args.dagger_seed
        ),
        validation=_validation(args, time_limit),
    )


def _validation(args: argparse.Namespace, time_limit: float | None) -> Validation | None:
    """The stage evaluation of ``--val-*`` (under the DAgger rollouts' time limit)."""
    if isinstance(args.val_episodes, int) and args.val_episodes == 0:
        return None
    try:
        return Validation(args.val_episodes, args.val_seed, args.val_workers, None, time_limit)
    except ValueError as exc:
        raise ValueError(f"--val-episodes, --val-seed, --val-workers: {exc}") from None


def model_config(plan: Plan, folder: Path) -> dict[str, Any]:
    """The folder's ``config.yaml``: a resolved ``replace`` training config (what
    ``load_policy`` and ``--init-from`` read) with the frame stack as ``env.history`` and
    ``env.history_stride``."""
    from train.runner import record

    cfg = TrainConfig(
        algo=plan.algo,
        mode="replace",
        learner=plan.learner,
        suite=plan.suite,
        seed=plan.seed,
        out=str(folder),
        hyper={"policy_kwargs": network_kwargs(plan)},
        env=EnvSection(action_repeat=plan.action_repeat, leader_trail=plan.leader_trail),
    )
    data = cfg.to_dict() | record()
    data["env"]["history"] = plan.history
    data["env"]["history_stride"] = plan.history_stride
    return data


def network_kwargs(plan: Plan) -> dict[str, Any]:
    """The learner's ``policy_kwargs`` that shape its network."""
    kwargs: dict[str, Any] = {"net_arch": list(plan.net_arch)}
    if plan.algo == RECURRENT:
        kwargs["lstm_hidden_size"] = plan.lstm_hidden
    return kwargs


def save_stage(model: Any, stats: Any, count: float, plan: Plan, folder: Path) -> None:
    """One model folder: ``model.zip`` (SB3 zip), ``vecnormalize.npz``, ``config.yaml``."""
    folder.mkdir(parents=True, exist_ok=True)
    model.save(folder / MODEL_NAME)
    write_stats(stats, count, folder / STATS_NAME)
    config = model_config(plan, folder)
    (folder / CONFIG_NAME).write_text(yaml.safe_dump(config, sort_keys=False))


def clone(plan: Plan, demos: Demonstrations, obs_space: Any, act_space: Any) -> tuple:
    """(model, statistics, count, record) of behaviour cloning on ``demos``."""
    hyper = TrainConfig(algo=plan.algo).hyperparameters()
    hyper["policy_kwargs"] = {**hyper.get("policy_kwargs", {}), **network_kwargs(plan)}
    model = make_model(plan.algo, obs_space, act_space, hyper, plan.seed)
    stats, count = observation_stats(demos.observations)
    normalised = stats.normalize_obs(demos.observations)
    before = action_mse(model.policy, normalised, demos.actions, demos.starts)
    losses = behaviour_clone(model.policy, normalised, demos.actions, plan.bc, demos.starts)
    record = {
        "stage": "bc",
        "samples": len(demos),
        "mse_untrained": before,
        "mse_after": action_mse(model.policy, normalised, demos.actions, demos.starts),
        "losses": losses,
    }
    log.info("bc on %d pairs: action mse %.4f -> %.4f", len(demos), before, record["mse_after"])
    return model, stats, count, record


def imitate(plan: Plan) -> list[dict[str, Any]]:
    """BC then DAgger as planned; writes ``plan.out`` and returns the stage records."""
    view, expert = make_view(plan.learner, plan.suite, plan.time_limit_s)
    try:
        layout = view.env.obs_layout(plan.learner)
        trail = LeaderTrail(layout) if plan.leader_trail else None
        demos, _ = load_demonstrations(
            plan.dataset,
            plan.data_root,
            plan.history,
            plan.action_repeat,
            plan.history_stride,
            sequences=plan.algo == RECURRENT,
            trail_layout=layout if plan.leader_trail else None,
            spaces=(view.observation_space, view.action_space),
        )
        frame_space = (
            view.observation_space if trail is None else trail.space(view.observation_space)
        )
        obs_space = stacked_space(frame_space, plan.history)
        model, stats, count, record = clone(plan, demos, obs_space, view.action_space)
        save_stage(model, stats, count, plan, plan.out / "bc")
        records = [record]
        write_summary(plan, records)

        def saved(r: int, rec: dict[str, Any]) -> None:
            save_stage(model, stats, count, plan, plan.out / f"dagger-{r}")
            records.append({"stage": f"dagger-{r}", **rec})
            write_summary(plan, records)

        dagger(
            model.policy,
            stats,
            demos,
            view,
            expert,
            plan.dagger,
            plan.retrain,
            plan.history,
            plan.action_repeat,
            on_round=saved,
            history_stride=plan.history_stride,
            trail=trail,
        )
    finally:
        view.close()
    save_stage(model, stats, count, plan, plan.out)
    if plan.validation is not None:
        validate_stages(plan.out, plan.validation)
    return records


def write_summary(plan: Plan, records: list[dict[str, Any]]) -> None:
    """``imitation.json`` with the stages saved so far, replaced atomically after each stage:
    a run stopped in round ``r`` keeps ``bc`` .. ``dagger-(r-1)``, which ``train.stages`` can
    evaluate."""
    summary = {"dataset": plan.dataset, "plan": _jsonable(plan), "stages": records}
    path = plan.out / SUMMARY_NAME
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(json.dumps(summary, indent=2))
    tmp.replace(path)


def _jsonable(plan: Plan) -> dict[str, Any]:
    out = dataclasses.asdict(plan)  # the validation too (None when not asked for)
    return {k: str(v) if isinstance(v, Path) else v for k, v in out.items()}


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s: %(message)s")
    import torch

    torch.set_num_threads(1)
    try:
        plan = resolve_plan(args)
        records = imitate(plan)
    except (ValueError, OSError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except MemoryError as exc:
        print(
            f"error: out of memory ({type(exc).__name__}: {str(exc):.200}); try a shorter "
            "--history, a smaller --net-arch or --batch-size, or fewer demonstrations",
            file=sys.stderr,
        )
        return 2
    last = records[-1]
    print(f"model folder: {plan.out} ({len(records)} stages; last: {last['stage']})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
