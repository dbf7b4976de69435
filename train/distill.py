"""``python -m train.distill``: a threat residual learned from a teacher that corrects the
expert: the drone's from ``expert+check``, the rover's from ``oracle-rover``.

Example::

    python -m train.distill --config train/configs/distill_drone_check.yaml --out runs/dd
    python -m eval --suite failure --policy drone_0=runs/dd
    python -m train.distill --config train/configs/distill_rover_oracle.yaml --out runs/dr

The drone's teacher is ``expert+check`` (``agents.residual.threat_check``): the expert drone
with a scripted constant-velocity check against fast obstacles. The rover's is privileged
(``train.oracle_rover``): the expert rover whose moving-obstacle check reads every moving
obstacle's true future from the scenario, which no deployed policy can; its student sees only
the observation. The learner is the SAC actor of the
residual that ``--config`` describes (a ``python -m train`` config: ``mode: residual``,
``algo: sac``, ``residual.features: threat``, ``residual.gate: true``, ``env.action_repeat:
1``, ``normalize.obs: false``). Stage ``bc`` rolls out ``--episodes`` training layouts of the
config's suite with the teacher correcting at every gated step and fits the actor to its
corrections; each DAgger round then rolls out ``--episodes-per-round`` fresh layouts with the
learner correcting (the teacher instead with probability ``beta * beta_decay ** (round - 1)``),
the teacher labelling every gated step, and refits on everything (``agents.residual.distill``).

Every stage is a model folder (``stages/<stage>/``) that ``python -m eval --policy`` loads, and
is validated on the config's ``eval`` episodes (``eval.csv``, ``learning_curve.png``, the x axis
the labelled decisions trained on). ``--out`` holds the last stage, ``best/`` the stage with the
best validation success, and ``distill.json`` the rollouts, losses and validations of each stage.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import logging
import shutil
import time
from pathlib import Path
from typing import Any

import numpy as np

from agents.residual.distill import FitConfig, actor_function, fit, rollout
from agents.residual.gate import ThreatGate
from agents.residual.threat_check import ThreatCheckDrone
from agents.residual.threat_view import ThreatView
from agents.sb3 import (
    CONFIG_NAME,
    MODEL_NAME,
    STATS_NAME,
    SpacesOnlyEnv,
    policy_class,
    policy_from_config,
)
from train.callbacks import save_model
from train.config import TrainConfig, load_yaml, merge
from train.curve import EVAL_NAME, write_run_curve
from train.envs import SuiteSampler, make_parallel_env, make_team
from train.evaluate import summarize, validate, validation_tasks
from train.oracle_rover import OracleRoverTeacher
from train.rundir import write_config
from train.runner import record
from train.stages import write_rows

log = logging.getLogger(__name__)

SUMMARY_NAME = "distill.json"


@dataclasses.dataclass(frozen=True)
class Schedule:
    """Rollouts per stage and the teacher's share."""

    episodes: int = 40
    rounds: int = 4
    episodes_per_round: int = 30
    beta: float = 0.5
    beta_decay: float = 0.5
    seed: int = 300_000
    """Episode ``i`` of stage ``r`` resets with seed ``seed + 1000 * r + i``."""

    def __post_init__(self) -> None:
        for name in ("episodes", "episodes_per_round", "rounds", "seed"):
            value, flag = getattr(self, name), schedule_flag(name)
            low = 1 if name == "episodes" else 0
            if isinstance(value, bool) or not isinstance(value, int) or value < low:
                raise ValueError(f"{flag} must be an integer >= {low}, got {value!r:.40}")
            if value > 1_000_000_000 or (name != "seed" and value > 999):
                raise ValueError(f"{flag} {value} is too large")
        for name in ("beta", "beta_decay"):
            value = getattr(self, name)
            if not 0.0 <= value <= 1.0:
                raise ValueError(f"{schedule_flag(name)} must be in [0, 1], got {value}")


def schedule_flag(field: str) -> str:
    """The command-line flag of the ``Schedule`` field ``field`` (``seed``: ``--dagger-seed``,
    as ``--seed`` would read as the config's training seed)."""
    return "--dagger-seed" if field == "seed" else f"--{field.replace('_', '-')}"


TEACHERS = {"drone_0": "expert+check", "rover_0": "oracle-rover"}
"""Each learner's teacher: the scripted drone check; the privileged rover
(``train.oracle_rover``)."""


def make_teacher(learner: str, env: Any, team: dict[str, Any], layout: Any) -> Any:
    """The learner's teacher for the episode ``env`` was just reset to (``team``: reset)."""
    if learner == "rover_0":
        return OracleRoverTeacher(env, learner)
    vmax = float(env.config.drone.max_speed_xy)
    return ThreatCheckDrone(team[learner], layout, vmax)


def check_config(cfg: TrainConfig) -> None:
    """Refuse a config the teacher cannot label (ValueError naming the field)."""
    res = cfg.residual
    wanted = [
        ("mode", cfg.mode, "residual"),
        ("algo", cfg.algo, "sac"),
        ("residual.features", res.features, "threat"),
        ("residual.gate", res.gate, True),
        ("env.action_repeat", cfg.env.action_repeat, 1),
        ("normalize.obs", cfg.normalize.obs, False),
        ("num_envs", cfg.num_envs, 1),
    ]
    for name, got, want in wanted:
        if got != want:
            raise ValueError(f"train.distill needs {name}: {want} (the config says {got!r})")
    if cfg.learner not in TEACHERS:
        raise ValueError(
            f"train.distill has a teacher for {', '.join(TEACHERS)}, not learner {cfg.learner!r}"
        )


def save_folder(policy: Any, folder: Path, cfg: TrainConfig) -> None:
    """``folder``: ``config.yaml`` and ``model.zip`` (an SB3 SAC zip holding ``policy``; no
    statistics file: observations are not normalised)."""
    from stable_baselines3 import SAC
    from stable_baselines3.common.vec_env import DummyVecEnv

    spaces = (policy.observation_space, policy.action_space)
    venv = DummyVecEnv([lambda: SpacesOnlyEnv(*spaces)])
    kwargs = cfg.hyperparameters().get("policy_kwargs", {})
    model = SAC("MlpPolicy", venv, policy_kwargs=kwargs, buffer_size=1, device="cpu", seed=cfg.seed)
    model.policy.load_state_dict(policy.state_dict())
    folder.mkdir(parents=True, exist_ok=True)
    save_model(model, folder / MODEL_NAME, None, folder / STATS_NAME)
    write_config(folder, cfg, record())


class Distiller:
    """The rollouts, fits, saves and validations of one run (see the module docstring)."""

    def __init__(self, cfg: TrainConfig, schedule: Schedule, fit_cfg: FitConfig, validate: bool):
        import torch

        torch.set_num_threads(cfg.torch_threads)
        torch.manual_seed(cfg.seed)
        self.cfg, self.schedule, self.fit_cfg, self.do_validate = cfg, schedule, fit_cfg, validate
        self.out = Path(cfg.out)
        self.env = make_parallel_env(cfg)
        agent, res = cfg.learner, cfg.residual
        self.layout = self.env.obs_layout(agent)
        self.view = ThreatView(self.layout, min_speed=res.gate_min_speed)
        self.gate = ThreatGate(self.layout, res.gate_params())
        self.sampler = SuiteSampler(cfg.suite, cfg.env.time_limit_s)
        kwargs = cfg.hyperparameters().get("policy_kwargs", {})
        self.policy = policy_class("sac")(
            self.view.observation_space,
            self.env.action_space(agent),
            lambda _progress: fit_cfg.learning_rate,
            **kwargs,
        )
        self.views = np.zeros((0, self.view.size), np.float32)
        self.labels = np.zeros((0, self.env.action_space(agent).shape[0]), np.float32)
        self.rng = np.random.default_rng(schedule.seed)
        self.stages: list[dict[str, Any]] = []
        self.curve: list[dict[str, Any]] = []
        """The ``eval.csv`` rows (``train.stages.STAGE_COLUMNS``, as an imitation run's)."""
        self.best: tuple[float, str] | None = None
        """(validation success rate, stage) of the best stage so far."""
        self.t0 = time.time()

    def run(self) -> Path:
        s = self.schedule
        for r in range(s.rounds + 1):
            name = "bc" if r == 0 else f"dagger-{r}"
            beta = 1.0 if r == 0 else s.beta * s.beta_decay ** (r - 1)
            self.stage(r, name, s.episodes if r == 0 else s.episodes_per_round, beta)
        self._finish()
        return self.out

    def stage(self, r: int, name: str, episodes: int, beta: float) -> None:
        act = None if r == 0 else actor_function(self.policy)
        outcomes = [
            self._episode(self.schedule.seed + 1000 * r + i, act, beta) for i in range(episodes)
        ]
        self.views = np.concatenate([self.views, *(o.views for o in outcomes)])
        self.labels = np.concatenate([self.labels, *(o.labels for o in outcomes)])
        mse = fit(self.policy, self.views, self.labels, self.fit_cfg, self.cfg.seed + r)
        folder = self.out / "stages" / name
        save_folder(self.policy, folder, self.cfg)
        row: dict[str, Any] = {
            "stage": name,
            "beta": beta,
            "rollouts": episodes,
            "rollout_successes": sum(o.success for o in outcomes),
            "new_pairs": int(sum(len(o.labels) for o in outcomes)),
            "pairs": len(self.labels),
            "corrected_share": float(np.mean(np.any(self.labels != 0, axis=1)))
            if len(self.labels)
            else 0.0,
            "mse": mse,
            "wall_s": round(time.time() - self.t0, 1),
        }
        if self.do_validate:
            row |= self._validate(folder, row)
        self.stages.append(row)
        log.info("%s: %s", name, row)
        self._write_summary()

    def _episode(self, seed: int, act: Any, beta: float):
        scenario = self.sampler(np.random.default_rng([seed, 1]))
        obs, _ = self.env.reset(seed=seed, options={"scenario": scenario})
        team = make_team(self.cfg, self.env)
        for policy in team.values():
            policy.reset()
        agent = self.cfg.learner
        teacher = make_teacher(agent, self.env, team, self.layout)
        scale = self.cfg.residual.scale
        return rollout(
            self.env, obs, agent, team, teacher, self.gate, self.view, scale, act, beta, self.rng
        )

    def _validate(self, folder: Path, row: dict[str, Any]) -> dict[str, Any]:
        tasks = validation_tasks(self.cfg, self.env.possible_agents)
        agent = self.cfg.learner
        policy = policy_from_config(self.policy, None, self.env, agent, self.cfg.to_dict())
        summary = summarize(validate(self.env, tasks, {agent: policy}))
        self.curve.append(
            {
                "stage": row["stage"],
                "timesteps": row["pairs"],
                **{k: summary[k] for k in ("success_rate", "ci_low", "ci_high", "n", "successes")},
                "rollout_successes": row["rollout_successes"],
                "rollout_episodes": row["rollouts"],
                "beta": row["beta"],
            }
        )
        write_rows(self.out / EVAL_NAME, self.curve)
        write_run_curve(self.out)
        if self.best is None or summary["success_rate"] > self.best[0]:
            self.best = (summary["success_rate"], row["stage"])
            _copy_folder(folder, self.out / "best")
        return {f"val_{k}": v for k, v in summary.items()}

    def _write_summary(self) -> None:
        data = {
            "teacher": TEACHERS[self.cfg.learner],
            "schedule": dataclasses.asdict(self.schedule),
            "fit": dataclasses.asdict(self.fit_cfg),
            "stages": self.stages,
            "best_stage": None if self.best is None else self.best[1],
        }
        (self.out / SUMMARY_NAME).write_text(json.dumps(data, indent=1))

    def _finish(self) -> None:
        last = self.out / "stages" / self.stages[-1]["stage"]
        for name in (CONFIG_NAME, MODEL_NAME):
            shutil.copyfile(last / name, self.out / name)
        self.env.close()


def _copy_folder(src: Path, dst: Path) -> None:
    dst.mkdir(parents=True, exist_ok=True)
    for f in src.iterdir():
        if f.is_file():
            shutil.copyfile(f, dst / f.name)


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m train.distill",
        description="Learn a threat residual from a teacher (BC, then DAgger): the drone's "
        "from expert+check, the rover's from the privileged oracle-rover.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog=__doc__,
    )
    p.add_argument("--config", required=True, help="a python -m train config (see below)")
    p.add_argument("--out", required=True, help="new run directory")
    p.add_argument("--episodes", type=int, default=40, help="teacher rollouts of stage bc")
    p.add_argument("--rounds", type=int, default=4, help="DAgger rounds")
    p.add_argument("--episodes-per-round", type=int, default=30)
    p.add_argument("--beta", type=float, default=0.5, help="teacher share, first DAgger round")
    p.add_argument("--beta-decay", type=float, default=0.5)
    p.add_argument("--dagger-seed", type=int, default=300_000, help="rollout seeds start here")
    p.add_argument("--epochs", type=int, default=30)
    p.add_argument("--batch-size", type=int, default=256)
    p.add_argument("--lr", type=float, default=1e-3)
    p.add_argument(
        "--correction-weight", type=float, default=5.0, help="weight of pairs the teacher corrects"
    )
    p.add_argument("--no-val", action="store_true", help="skip the stage validations")
    return p


def main(argv: list[str] | None = None) -> int:
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    p = parser()
    args = p.parse_args(argv)
    out = Path(args.out)
    if out.exists() and (not out.is_dir() or any(out.iterdir())):
        p.error(f"--out {out} exists and is not empty (nothing was overwritten)")
    try:
        cfg = TrainConfig.from_dict(
            merge(load_yaml(args.config), {"out": str(out)}), where=args.config
        )
        check_config(cfg)
        schedule = Schedule(
            args.episodes,
            args.rounds,
            args.episodes_per_round,
            args.beta,
            args.beta_decay,
            args.dagger_seed,
        )
        fit_cfg = FitConfig(args.epochs, args.batch_size, args.lr, args.correction_weight)
    except (OSError, ValueError) as exc:
        p.error(str(exc))
    run = Distiller(cfg, schedule, fit_cfg, validate=not args.no_val).run()
    print(f"distilled: {run} (stages in {run / 'stages'}; {run / SUMMARY_NAME})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
