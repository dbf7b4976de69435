"""Env benchmark: prints a Markdown table (run: python tools/bench_env.py [--steps N]).

Measured in one run, on one machine, so the ratios compare like with like:
- env steps/s with random actions in the default dynamic scenario family;
- the time spent inside PyBullet's stepSimulation during those same steps (instrumented) and
  a bare loop of the same number of stepSimulation calls on the same world;
- reset latency for a fixed scenario (re-posing pooled bodies) and for a generated family
  (a new layout drawn per reset);
- resident memory per env (10 envs built and reset in this process);
- the expert's predict cost per agent, when the expert is installed.
"""

from __future__ import annotations

import argparse
import resource
import statistics
import time

import numpy as np
from argtypes import positive_int

import hetswarm_marl

GOALS = {
    "steps_per_s": 3000.0,
    "ratio": 1.3,
    "reset_ms": 2.0,
    "mb_per_env": 45.0,
    "expert_us": 30.0,
}


def bench_steps(n_steps: int, seed: int = 0) -> dict[str, float]:
    env = hetswarm_marl.parallel_env()
    env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    pool = [
        {
            a: rng.uniform(-1, 1, env.action_space(a).shape).astype(np.float32)
            for a in env.possible_agents
        }
        for _ in range(256)
    ]
    world = env.world
    physics = [0.0]
    raw_step = world.step

    def timed_step() -> None:
        t0 = time.perf_counter()
        raw_step()
        physics[0] += time.perf_counter() - t0

    world.step = timed_step
    stepping = 0.0
    for k in range(n_steps):
        if not env.agents:
            env.reset()
        t0 = time.perf_counter()
        env.step(pool[k % 256])
        stepping += time.perf_counter() - t0
    world.step = raw_step
    substeps = n_steps * env.config.sim.substeps
    env.reset(seed=seed)
    t0 = time.perf_counter()
    for _ in range(substeps):
        raw_step()
    bare = time.perf_counter() - t0
    env.close()
    return {
        "steps_per_s": n_steps / stepping,
        "us_per_step": 1e6 * stepping / n_steps,
        "physics_us_per_step": 1e6 * physics[0] / n_steps,
        "bare_us_per_step": 1e6 * bare / n_steps,
    }


def bench_reset(scenario, n: int = 50) -> float:
    env = hetswarm_marl.parallel_env(scenario=scenario)
    for s in range(10):  # fill the body pool
        env.reset(seed=s)
    times = []
    for s in range(n):
        t0 = time.perf_counter()
        env.reset(seed=100 + s)
        times.append(time.perf_counter() - t0)
    env.close()
    return 1e3 * statistics.median(times)


def bench_memory(n: int = 10) -> float:
    before = _rss_mb()
    envs = [hetswarm_marl.parallel_env() for _ in range(n)]
    for i, e in enumerate(envs):
        e.reset(seed=i)
        e.step({a: e.action_space(a).sample() for a in e.agents})
    per_env = (_rss_mb() - before) / n
    for e in envs:
        e.close()
    return per_env


def bench_expert(n: int = 2000) -> dict[str, float] | None:
    try:
        from agents.expert import make_expert_team
    except ImportError:
        return None
    env = hetswarm_marl.parallel_env(scenario="paper-dynamic-dense")
    obs, _ = env.reset(seed=0)
    team = make_expert_team(env)
    out = {}
    for agent, policy in team.items():
        o = obs[agent]
        t0 = time.perf_counter()
        for _ in range(n):
            policy.predict(o)
        out[agent] = 1e6 * (time.perf_counter() - t0) / n
    env.close()
    return out


def _rss_mb() -> float:
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=positive_int, default=5000)
    args = parser.parse_args()
    steps = bench_steps(args.steps)
    ratio_inside = steps["us_per_step"] / steps["physics_us_per_step"]
    ratio_bare = steps["us_per_step"] / steps["bare_us_per_step"]
    reset_fixed = bench_reset("paper-dynamic-dense")
    reset_gen = bench_reset("dynamic")
    mem = bench_memory()
    expert = bench_expert()
    rows = [
        (
            "env steps/s (random actions, dynamic family, 5 substeps)",
            f"{steps['steps_per_s']:.0f}",
            f">= {GOALS['steps_per_s']:.0f}",
        ),
        ("env step (us)", f"{steps['us_per_step']:.0f}", ""),
        (
            "stepSimulation inside those env steps (us/step)",
            f"{steps['physics_us_per_step']:.0f}",
            "",
        ),
        ("bare stepSimulation x5, same world (us)", f"{steps['bare_us_per_step']:.0f}", ""),
        ("env step / physics inside it", f"{ratio_inside:.2f}x", f"<= {GOALS['ratio']}x"),
        ("env step / bare loop", f"{ratio_bare:.2f}x", f"<= {GOALS['ratio']}x"),
        ("reset, fixed scenario (ms, median)", f"{reset_fixed:.2f}", f"< {GOALS['reset_ms']}"),
        (
            "reset, generated layout per reset (ms, median)",
            f"{reset_gen:.2f}",
            f"< {GOALS['reset_ms']}",
        ),
        ("memory per env (MB RSS)", f"{mem:.1f}", f"<= {GOALS['mb_per_env']:.0f}"),
    ]
    for agent, us in (expert or {}).items():
        rows.append((f"expert predict, {agent} (us)", f"{us:.1f}", f"<= {GOALS['expert_us']:.0f}"))
    print("| measure | value | goal |\n|---|---|---|")
    for name, value, goal in rows:
        print(f"| {name} | {value} | {goal} |")


if __name__ == "__main__":
    main()
