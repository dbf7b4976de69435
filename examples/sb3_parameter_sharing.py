"""SuperSuit + Stable-Baselines3: one PPO policy shared by the drone and the rover.

SB3 learns a single-agent policy, so the team is turned into a vector of single-agent envs, one
slot per agent: SuperSuit's ``pad_observations_v0`` and ``pad_action_space_v0`` make every
agent's spaces identical (observation zero-padded to 86, action padded to 3: the rover ignores
the third component), ``agent_indicator_v0`` appends a one-hot agent *type* (drone / rover) so
the shared policy can tell them apart. Then the ParallelEnv becomes an SB3 VecEnv, either

* ``--vec supersuit``: SuperSuit's ``pettingzoo_env_to_vec_env_v1`` + ``concat_vec_envs_v1``, or
* ``--vec own`` (default): ``ParallelVecEnv`` below, which does the same and also
  fixes what SuperSuit 3.11's path gets wrong with SB3 2.x (see ``docs/marl_libraries.md``):
  ``VecEnv.seed`` works (SuperSuit: ``AttributeError: 'ConcatVecEnv' object has no attribute
  'seed'``, so ``PPO(..., seed=...)`` fails), time-limit truncation is flagged as
  ``TimeLimit.truncated`` so PPO bootstraps it (SuperSuit reports it as a plain ``done``), and
  the infos of the last step keep the episode's outcome (SuperSuit overwrites them with the
  reset's infos, so ``termination_reason`` is 0, "the episode goes on", at the end).

Limits, whichever path: padding puts different quantities at the same input positions (drone
index 3 is a velocity, rover index 3 a heading sine; the drone's last five inputs are padding
zeros), so the shared network must untangle them through the type indicator; the rover's third
action output is dropped, so its gradient carries nothing; one value function for both types, on
local observations only (no centralised critic); SuperSuit's indicator is ``max(obs high)``
(20 here), not 1.

    .venv/bin/python examples/sb3_parameter_sharing.py --steps 256
    .venv/bin/python examples/sb3_parameter_sharing.py --vec supersuit --steps 256
"""

from __future__ import annotations

import argparse
import math
import os
import time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import supersuit as ss
from marl_common import make_parallel_env
from pettingzoo import ParallelEnv
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import VecEnv, VecMonitor


def make_homogeneous_env(
    scenario: str = "dynamic", time_limit_s: float | None = 2.0, **kwargs: Any
) -> ParallelEnv:
    """The ParallelEnv with SuperSuit's padding: identical spaces for every agent."""
    env = make_parallel_env(scenario, time_limit_s, **kwargs)
    env = ss.pad_observations_v0(env)
    env = ss.pad_action_space_v0(env)
    return ss.agent_indicator_v0(env, type_only=True)


class ParallelVecEnv(VecEnv):
    """SB3 VecEnv over copies of a ParallelEnv whose agents share spaces: a slot per agent.

    Slots ``k * n_agents .. (k + 1) * n_agents - 1`` are the agents of env copy ``k``, in
    ``possible_agents`` order. A copy is reset (auto-reset, SB3 style) when its episode ends
    (the team terminates or truncates together); the last observation is in
    ``infos[i]["terminal_observation"]`` and ``infos[i]["TimeLimit.truncated"]`` is set on a
    truncation. Each copy is seeded with the seed of its first slot.
    """

    def __init__(self, env_fns: Sequence[Callable[[], ParallelEnv]]):
        self.envs = [fn() for fn in env_fns]
        first = self.envs[0]
        self.agents = list(first.possible_agents)
        obs_space = first.observation_space(self.agents[0])
        act_space = first.action_space(self.agents[0])
        for a in self.agents:
            if first.observation_space(a) != obs_space or first.action_space(a) != act_space:
                raise ValueError(f"agent {a!r}: spaces differ; pad them first (SuperSuit)")
        self.n_agents = len(self.agents)
        self._actions: np.ndarray | None = None
        super().__init__(len(self.envs) * self.n_agents, obs_space, act_space)

    # -------------------------------------------------------------- VecEnv API
    def reset(self) -> np.ndarray:
        obs = []
        for k, env in enumerate(self.envs):
            slot = k * self.n_agents
            o, infos = env.reset(seed=self._seeds[slot], options=self._options[slot] or None)
            obs.extend(o[a] for a in self.agents)
            for j, a in enumerate(self.agents):
                self.reset_infos[slot + j] = dict(infos.get(a, {}))
        self._reset_seeds()
        self._reset_options()
        return np.stack(obs)

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions)

    def step_wait(self):
        n = self.n_agents
        obs_out, rew_out, done_out, info_out = [], [], [], []
        for k, env in enumerate(self.envs):
            acts = {a: self._actions[k * n + j] for j, a in enumerate(self.agents)}
            obs, rew, term, trunc, infos = env.step(acts)
            done = all(term[a] or trunc[a] for a in self.agents)
            step_infos = []
            for a in self.agents:
                info = dict(infos.get(a, {}))
                if done:
                    info["terminal_observation"] = obs[a]
                    info["TimeLimit.truncated"] = bool(trunc[a] and not term[a])
                step_infos.append(info)
                rew_out.append(rew[a])
                done_out.append(done)
            if done:
                obs, reset_infos = env.reset()
                for j, a in enumerate(self.agents):
                    self.reset_infos[k * n + j] = dict(reset_infos.get(a, {}))
            obs_out.extend(obs[a] for a in self.agents)
            info_out.extend(step_infos)
        return (np.stack(obs_out), np.asarray(rew_out, np.float32), np.asarray(done_out), info_out)

    def close(self) -> None:
        for env in self.envs:
            env.close()

    def _env_of(self, indices) -> list[ParallelEnv]:
        return [self.envs[i // self.n_agents] for i in self._get_indices(indices)]

    def get_attr(self, attr_name: str, indices=None) -> list[Any]:
        return [getattr(env, attr_name) for env in self._env_of(indices)]

    def set_attr(self, attr_name: str, value: Any, indices=None) -> None:
        for env in self._env_of(indices):
            setattr(env, attr_name, value)

    def env_method(self, method_name: str, *args, indices=None, **kwargs) -> list[Any]:
        return [getattr(env, method_name)(*args, **kwargs) for env in self._env_of(indices)]

    def env_is_wrapped(self, wrapper_class, indices=None) -> list[bool]:
        return [False for _ in self._get_indices(indices)]


def make_vec_env(kind: str, n_envs: int, scenario: str, time_limit_s: float | None) -> VecEnv:
    """``n_envs`` copies of the padded env, one VecEnv slot per agent, with episode stats."""
    if kind == "own":
        venv = ParallelVecEnv([lambda: make_homogeneous_env(scenario, time_limit_s)] * n_envs)
    elif kind == "supersuit":
        venv = ss.pettingzoo_env_to_vec_env_v1(make_homogeneous_env(scenario, time_limit_s))
        venv = ss.concat_vec_envs_v1(venv, n_envs, num_cpus=0, base_class="stable_baselines3")
    else:
        raise ValueError(f"--vec: {kind!r} is neither 'own' nor 'supersuit'")
    return VecMonitor(venv)


def run(args) -> dict[str, float]:
    t0 = time.perf_counter()
    venv = make_vec_env(args.vec, args.n_envs, args.scenario, args.time_limit)
    print(
        f"vec env: {args.vec}, {venv.num_envs} slots, observation {venv.observation_space.shape}"
        f", action {venv.action_space.shape}"
    )
    seed = None if args.vec == "supersuit" else args.seed  # SuperSuit's VecEnv cannot be seeded
    model = PPO(
        "MlpPolicy",
        venv,
        n_steps=args.n_steps,
        batch_size=args.batch_size,
        n_epochs=args.epochs,
        learning_rate=args.lr,
        policy_kwargs={"net_arch": [args.hidden, args.hidden]},
        seed=seed,
        device="cpu",
        verbose=0,
    )
    model.learn(total_timesteps=args.steps)
    obs = venv.reset()
    actions, _ = model.predict(obs, deterministic=True)
    stats = {
        "timesteps": float(model.num_timesteps),
        "seconds": time.perf_counter() - t0,
        "action_dim": float(actions.shape[-1]),
    }
    if args.save:
        model.save(args.save)
        print(f"saved: {args.save}")
    venv.close()
    print(f"done: {stats}")
    return stats


def parse_args(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument(
        "--steps",
        "--budget",
        type=int,
        default=256,
        dest="steps",
        help="total agent-steps (VecEnv steps x slots)",
    )
    p.add_argument("--vec", choices=["own", "supersuit"], default="own")
    p.add_argument("--n-envs", type=int, default=2, help="env copies (x2 agents = slots)")
    p.add_argument("--n-steps", type=int, default=32, help="PPO rollout length per slot")
    p.add_argument("--batch-size", type=int, default=64)
    p.add_argument("--epochs", type=int, default=2)
    p.add_argument("--lr", type=float, default=3e-4)
    p.add_argument("--hidden", type=int, default=64)
    p.add_argument("--scenario", default="dynamic", help="scenario family")
    p.add_argument("--time-limit", type=float, default=2.0, help="episode time limit (s)")
    p.add_argument("--save", default=None, help="save the policy here (.zip)")
    p.add_argument("--seed", type=int, default=0)
    args = p.parse_args(argv)
    check_args(p, args)
    return args


def check_args(p: argparse.ArgumentParser, args) -> None:
    """``p.error`` naming the flag for a value training cannot use, and for a ``--save`` that
    would replace a file (checked before any training)."""
    for flag, value, low, high in (
        ("--steps", args.steps, 1, 10**9),
        ("--n-envs", args.n_envs, 1, 64),
        ("--n-steps", args.n_steps, 1, 10**6),
        ("--batch-size", args.batch_size, 1, 10**6),
        ("--epochs", args.epochs, 1, 1000),
        ("--hidden", args.hidden, 1, 4096),
    ):
        if not low <= value <= high:
            p.error(f"{flag} must be an integer in [{low}, {high}], got {value}")
    if not (math.isfinite(args.lr) and 0 < args.lr <= 1):
        p.error(f"--lr must be a finite number in (0, 1], got {args.lr}")
    if args.time_limit is not None and not (math.isfinite(args.time_limit) and args.time_limit > 0):
        p.error(f"--time-limit must be a finite number > 0, got {args.time_limit}")
    if args.save:
        target = args.save if args.save.endswith(".zip") else f"{args.save}.zip"
        if os.path.exists(target):
            p.error(f"--save {args.save}: {target} exists (nothing was overwritten)")


def main(argv=None) -> dict[str, float]:
    return run(parse_args(argv))


if __name__ == "__main__":
    main()
