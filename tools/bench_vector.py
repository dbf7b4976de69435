"""Vector env benchmark: prints a Markdown table (run: python tools/bench_vector.py [--rounds R]).

Everything is measured in one run and the blocks are interleaved round by round (bare physics,
single env, vector env at each N), so a shared, noisy machine slows them alike; each figure is
the median over rounds and only ratios of the same run are compared:
- world-steps/s of ``vector_env`` for N = 1, 4, 16, 64 (random actions, default dynamic family)
  and the single env's steps/s, with the range of the speed-up over the rounds (each round's
  single and vector blocks run back to back: the spread is the machine's noise);
- world-steps/s of N = 16 and N = 64 worlds over 2 worker processes (``subproc_vector_env``),
  against the single env and the in-process env of the same N (on a machine with other work
  the workers share its cores: compare the load average printed at the end);
- cost per world-step against 5 bare ``stepSimulation`` calls of one world (the single env's,
  as ``tools/bench_env.py`` measures it), and the bare physics of the N worlds stepped in turn
  (many worlds no longer fit the CPU caches, which slows the physics itself);
- memory per world: RSS growth of building and stepping the N = 64 env, divided by 64;
- the batched experts' predict cost per row at B = 16 and 64 (and the scalar experts' per
  call);
- PPO training fps (SB3 timesteps per second, collection and updates) with 16 batched worlds
  against one env, on the same training config, and with the 16 worlds over 2 worker
  processes (``--no-ppo`` skips it). Each model's first ``learn`` call also builds and resets
  its worlds (16 worlds: about half a second, a large share of a short run), so it is reported
  apart; the steady state, what a long training run sees, is the median of ``--ppo-rounds``
  further calls of ``--ppo-steps`` each, interleaved model by model.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:  # ``train`` is a program package of the repository root
    sys.path.insert(0, str(ROOT))

from argtypes import positive_int, positive_seconds  # noqa: E402

import hetswarm_marl  # noqa: E402

SIZES = (1, 4, 16, 64)
SUBPROC = ((16, 2), (64, 2))
"""(worlds, worker processes) of the ``subproc_vector_env`` blocks."""
GOALS = {"speedup16": 2.0, "ratio": 1.5, "ppo": 2.0, "mb": 45.0, "expert_us": 5.0}


def _rss_mb() -> float:
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024
    return float("nan")


def _actions(env, rng: np.random.Generator, n: int | None) -> list[dict[str, np.ndarray]]:
    def one(a):
        space = env.single_action_space(a) if n else env.action_space(a)
        shape = (n, *space.shape) if n else space.shape
        return rng.uniform(-1, 1, shape).astype(np.float32)

    return [{a: one(a) for a in env.possible_agents} for _ in range(32)]


def _timed(fn: Callable[[], int]) -> float:
    """Seconds per unit of work of ``fn`` (which returns the units it did)."""
    t0 = time.perf_counter()
    units = fn()
    return (time.perf_counter() - t0) / units


class Blocks:
    """The interleaved measurements: one block of each per round."""

    def __init__(self, sizes: tuple[int, ...], seconds: float):
        rng = np.random.default_rng(0)
        self.single = hetswarm_marl.parallel_env()
        self.single.reset(seed=0)
        self.single_pool = _actions(self.single, rng, None)
        self.vecs = {n: hetswarm_marl.vector_env(num_envs=n) for n in sizes}
        self.pools = {}
        for n, v in self.vecs.items():
            v.reset(seed=100 * n)
            self.pools[n] = _actions(v, rng, n)
        self.subs = {n: hetswarm_marl.subproc_vector_env(n, k) for n, k in SUBPROC}
        self.sub_pools = {}
        for n, v in self.subs.items():
            v.reset(seed=100 * n)
            self.sub_pools[n] = _actions(v, rng, n)
        self.seconds = seconds

    def bare(self) -> int:
        """5 bare substeps of the single env's world (freshly reset), per unit."""
        from hetswarm_marl.sim.bullet import p

        self.single.reset(seed=0)
        c = self.single.world.client
        k = 200
        for _ in range(5 * k):
            p.stepSimulation(physicsClientId=c)
        return k

    def single_env(self) -> int:
        env, pool = self.single, self.single_pool
        env.reset(seed=1)
        k = max(20, int(self.seconds / 350e-6))
        for i in range(k):
            if not env.agents:
                env.reset()
            env.step(pool[i % len(pool)])
        return k

    def vector(self, n: int) -> int:
        v, pool = self.vecs[n], self.pools[n]
        k = max(3, int(self.seconds / (n * 200e-6)))
        for i in range(k):
            v.step(pool[i % len(pool)])
        return k * n

    def subproc(self, n: int) -> int:
        """The subprocess env's steps, per world-step (as ``vector``)."""
        v, pool = self.subs[n], self.sub_pools[n]
        k = max(3, int(self.seconds / (n * 200e-6)))
        for i in range(k):
            v.step(pool[i % len(pool)])
        return k * n

    def bare_worlds(self, n: int) -> int:
        """5 bare substeps of each of the N worlds in turn, per world (cache effects); the
        worlds' physics state is saved before and restored after, so the vector env goes on
        as if untouched."""
        from hetswarm_marl.sim.bullet import p

        clients = [e.world.client for e in self.vecs[n].envs]
        saved = [(c, p.saveState(physicsClientId=c)) for c in clients]
        k = max(1, int(self.seconds / (n * 150e-6)))
        t0 = time.perf_counter()
        for _ in range(k):
            for c in clients:
                for _ in range(5):
                    p.stepSimulation(physicsClientId=c)
        elapsed = time.perf_counter() - t0
        for c, state in saved:
            p.restoreState(stateId=state, physicsClientId=c)
            p.removeState(state, physicsClientId=c)
        return elapsed / (k * n)

    def pybullet_pass(self, n: int) -> float:
        """The vector env's PyBullet pass alone (``physics.advance``: motor targets, obstacle
        poses, 5 x rotor force + torque + ``stepSimulation``, states and contacts) on its N
        worlds with the current commands, per world: the floor of a world-step. State saved
        and restored as in ``bare_worlds``."""
        from hetswarm_marl.envs.vector import physics
        from hetswarm_marl.sim.bullet import p

        vec = self.vecs[n]
        st, clients = vec._stepper, [e.world.client for e in vec.envs]
        t = st.tables
        poses = st._move_obstacles(t.t)
        saved = [(c, p.saveState(physicsClientId=c)) for c in clients]
        args = (st.drones.thrust, st.drones.torque, st.rovers.wheels, st.cfg.rover.wheel_force)
        k = max(1, int(self.seconds / (n * 180e-6)))
        t0 = time.perf_counter()
        for _ in range(k):
            physics.advance(t, list(range(n)), *args, poses, st.substeps)
        elapsed = time.perf_counter() - t0
        for c, state in saved:
            p.restoreState(stateId=state, physicsClientId=c)
            p.removeState(state, physicsClientId=c)
        return elapsed / (k * n)

    def close(self) -> None:
        self.single.close()
        for v in self.subs.values():
            v.close()
        for v in self.vecs.values():
            v.close()


def bench_steps(sizes: tuple[int, ...], rounds: int, seconds: float) -> dict[str, Any]:
    """Median seconds per (world-)step of each block over ``rounds`` interleaved rounds, and
    ``spread{N}``: the (lowest, highest) speed-up of N worlds over the single env in a round."""
    blocks = Blocks(sizes, seconds)
    samples: dict[str, list[float]] = {"bare": [], "single": []}
    samples |= {f"{kind}{n}": [] for n in sizes for kind in ("vec", "bare")}
    samples |= {f"sub{n}": [] for n, _ in SUBPROC}
    if 16 in sizes:
        samples["pass16"] = []
    try:
        for n in sizes:  # warm-up: first steps fill caches and body pools
            blocks.vector(n)
        for n, _ in SUBPROC:
            blocks.subproc(n)
        for _ in range(rounds):
            samples["bare"].append(_timed(blocks.bare))
            samples["single"].append(_timed(blocks.single_env))
            for n in sizes:
                samples[f"vec{n}"].append(_timed(lambda n=n: blocks.vector(n)))
                samples[f"bare{n}"].append(blocks.bare_worlds(n))
            for n, _ in SUBPROC:
                samples[f"sub{n}"].append(_timed(lambda n=n: blocks.subproc(n)))
            if 16 in sizes:
                samples["pass16"].append(blocks.pybullet_pass(16))
    finally:
        blocks.close()
    out = {k: statistics.median(v) for k, v in samples.items()}
    for n in sizes:  # the speed-up of each round (single / vector blocks measured together)
        ratios = [s / v for s, v in zip(samples["single"], samples[f"vec{n}"], strict=True)]
        out[f"spread{n}"] = (min(ratios), max(ratios))
    return out


def bench_memory(n: int = 64) -> float:
    """RSS growth per world of a vector env of ``n`` worlds (built, reset, stepped)."""
    before = _rss_mb()
    v = hetswarm_marl.vector_env(num_envs=n)
    v.reset(seed=0)
    zero = {a: np.zeros((n, *v.single_action_space(a).shape)) for a in v.possible_agents}
    for _ in range(3):
        v.step(zero)
    per_world = (_rss_mb() - before) / n
    v.close()
    return per_world


def bench_experts(batch: int = 16, steps: int = 300) -> dict[str, tuple[float, float]]:
    """Per agent: (batched us per row at ``batch``, scalar us per call), replaying ``steps``
    recorded steps of real expert episodes (dense dynamic layouts) through fresh experts, so
    their state (links, the leader's path, evasion) evolves as in a rollout; a frozen
    observation repeated would time only the cheap, unchanging case."""
    from agents.batched import make_batched_expert_team
    from agents.expert import make_expert_team

    v = hetswarm_marl.vector_env(num_envs=batch, scenario="paper-dynamic-dense")
    obs, _ = v.reset(seed=0)
    driver = make_batched_expert_team(v.envs[0], batch)
    start = np.ones(batch, bool)
    record = []
    for _ in range(steps):
        record.append(({a: o.copy() for a, o in obs.items()}, start))
        acts = {a: driver[a].predict(obs[a], episode_start=start)[0] for a in obs}
        obs, _, term, trunc, _ = v.step(acts)
        start = np.logical_or(term["rover_0"], trunc["rover_0"])
    team = make_batched_expert_team(v.envs[0], batch)
    scalar = make_expert_team(v.envs[0])
    out = {}
    for a in v.possible_agents:
        t0 = time.perf_counter()
        for frame, starts in record:
            team[a].predict(frame[a], episode_start=starts)
        t_batched = (time.perf_counter() - t0) / steps
        t0 = time.perf_counter()
        for frame, starts in record:
            if starts[0]:
                scalar[a].reset()
            scalar[a].predict(frame[a][0])
        t_scalar = (time.perf_counter() - t0) / steps
        out[a] = (1e6 * t_batched / batch, 1e6 * t_scalar)
    v.close()
    return out


PPO_RUNS = (("one", 1, 1), ("many", 16, 1), ("workers", 16, 2))
"""(name, worlds, worker processes) of the PPO comparison."""


def _ppo_model(num_envs: int, tmp: str, num_workers: int) -> Any:
    """An SB3 PPO on the training stack (replace rover_0, 1024 timesteps per rollout)."""
    from stable_baselines3.common.logger import configure

    from train.config import TrainConfig
    from train.envs import make_vec_env
    from train.rundir import RunPlan
    from train.runner import build_model

    rollout = 1024
    cfg = TrainConfig.from_dict(
        {
            "mode": "replace",
            "learner": "rover_0",
            "num_envs": num_envs,
            "num_workers": num_workers,
            "out": tmp,
            "hyper": {"n_steps": rollout // num_envs, "batch_size": 256, "n_epochs": 5},
        }
    )
    model = build_model(RunPlan(cfg.out, cfg, None), make_vec_env(cfg))
    model.set_logger(configure(os.path.join(tmp, "logs"), []))  # no SB3-* folders in /tmp
    return model


def _ppo_fps(model: Any, timesteps: int) -> float:
    """Timesteps per wall second of one ``learn`` call (collection and updates; the first
    call also builds and resets the worlds, later ones continue the same episodes)."""
    before = model.num_timesteps
    t0 = time.perf_counter()
    model.learn(timesteps, reset_num_timesteps=before == 0)
    return (model.num_timesteps - before) / (time.perf_counter() - t0)


def bench_ppo(timesteps: int, rounds: int, tmp: str) -> dict[str, tuple[float, float]]:
    """SB3 PPO fps of each ``PPO_RUNS`` entry: (the first ``learn`` call of ``timesteps``,
    start-up included; the median of ``rounds`` more calls, interleaved round by round)."""
    import torch

    torch.set_num_threads(1)
    models = {name: _ppo_model(n, os.path.join(tmp, name), k) for name, n, k in PPO_RUNS}
    try:
        first = {name: _ppo_fps(m, timesteps) for name, m in models.items()}
        later: dict[str, list[float]] = {name: [] for name in models}
        for _ in range(rounds):
            for name, m in models.items():
                later[name].append(_ppo_fps(m, timesteps))
    finally:
        for m in models.values():
            m.get_env().close()
    return {name: (first[name], statistics.median(later[name])) for name in models}


def rows(steps, mem, experts, ppo) -> list[tuple[str, str, str]]:
    bare = steps["bare"]
    single = 1.0 / steps["single"]
    out = [
        ("bare stepSimulation x5, one world (us)", f"{1e6 * bare:.0f}", ""),
        ("single env: steps/s", f"{single:.0f}", ""),
        ("single env: cost per step / bare", f"{steps['single'] / bare:.2f}x", ""),
    ]
    for n in SIZES:
        if f"vec{n}" not in steps:
            continue
        per = steps[f"vec{n}"]
        speed = (1.0 / per) / single
        goal_s = f">= {GOALS['speedup16']}x" if n == 16 else ""
        goal_r = f"<= {GOALS['ratio']}x" if n == 16 else ""
        low, high = steps[f"spread{n}"]
        value = f"{1.0 / per:.0f} ({speed:.2f}x single; rounds {low:.2f}-{high:.2f}x)"
        out.append((f"vector N={n}: world-steps/s", value, goal_s))
        out.append((f"vector N={n}: cost per world-step / bare", f"{per / bare:.2f}x", goal_r))
        cycled = steps[f"bare{n}"]
        out.append(
            (
                f"vector N={n}: bare x5 over its N worlds in turn (us per world)",
                f"{1e6 * cycled:.0f} ({cycled / bare:.2f}x one world)",
                "",
            )
        )
        if n == 16 and "pass16" in steps:
            floor = steps["pass16"]
            name = f"vector N={n}: its PyBullet calls alone (us per world; the floor)"
            out.append((name, f"{1e6 * floor:.0f} ({floor / bare:.2f}x bare)", ""))
    for n, k in SUBPROC:
        per = steps.get(f"sub{n}")
        if per is None:
            continue
        vs = f", {steps[f'vec{n}'] / per:.2f}x in-process N={n}" if f"vec{n}" in steps else ""
        out.append(
            (
                f"vector N={n} over {k} worker processes: world-steps/s",
                f"{1.0 / per:.0f} ({(1.0 / per) / single:.2f}x single{vs})",
                "",
            )
        )
    out.append(("memory per world (MB RSS, N=64)", f"{mem:.1f}", f"<= {GOALS['mb']:.0f}"))
    for batch, per_agent in experts.items():
        for agent, (batched, scalar) in per_agent.items():
            goal = f"<= {GOALS['expert_us']:.0f}" if batch == 16 else ""
            label = _expert_mode(agent, batch)
            name = f"batched expert {agent} ({label}), B={batch} (us per row)"
            out.append((name, f"{batched:.1f}", goal))
            if batch == 16:
                out.append((f"scalar expert {agent} (us per call)", f"{scalar:.1f}", ""))
    if ppo:
        labels = ("first run, start-up included", "steady state: median of later runs")
        for which in (1, 0):
            one, many, workers = (ppo[name][which] for name, _, _ in PPO_RUNS)
            goal = f">= {GOALS['ppo']}x" if which == 1 else ""
            label = labels[which]
            out.append((f"PPO fps, single env (num_envs 1), {label}", f"{one:.0f}", ""))
            value = f"{many:.0f} ({many / one:.2f}x)"
            out.append((f"PPO fps, 16 batched worlds, {label}", value, goal))
            value = f"{workers:.0f} ({workers / one:.2f}x)"
            out.append((f"PPO fps, 16 batched worlds over 2 workers, {label}", value, ""))
    return out


def _expert_mode(agent: str, batch: int) -> str:
    from agents.batched.rover import VECTOR_MIN_ROWS

    if agent.startswith("drone") or batch >= VECTOR_MIN_ROWS:
        return "vectorised"
    return "per-row loop"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--rounds", type=positive_int, default=7, help="interleaved rounds (median)"
    )
    parser.add_argument("--seconds", type=positive_seconds, default=0.25, help="seconds per block")
    parser.add_argument("--no-ppo", action="store_true", help="skip the PPO fps comparison")
    parser.add_argument(
        "--ppo-steps", type=positive_int, default=2048, help="PPO timesteps per run"
    )
    parser.add_argument(
        "--ppo-rounds", type=positive_int, default=3, help="PPO runs after the first"
    )
    args = parser.parse_args()
    mem = bench_memory()  # first, in a fresh process
    steps = bench_steps(SIZES, args.rounds, args.seconds)
    experts = {batch: bench_experts(batch) for batch in (16, 64)}
    ppo = None
    if not args.no_ppo:
        import tempfile

        with tempfile.TemporaryDirectory(prefix="bench-vector-") as tmp:
            ppo = bench_ppo(args.ppo_steps, args.ppo_rounds, tmp)
    print(f"load average at the end: {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores\n")
    print("| measure | value | goal |\n|---|---|---|")
    for name, value, goal in rows(steps, mem, experts, ppo):
        print(f"| {name} | {value} | {goal} |")


if __name__ == "__main__":
    main()
