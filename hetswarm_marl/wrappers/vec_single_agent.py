"""SingleAgentVecEnv: one learner agent over the N worlds of a vector env, as an SB3 ``VecEnv``.

The batched twin of ``DummyVecEnv([env -> SingleAgentEnv -> (adapter) -> ActionRepeat])`` on
``hetswarm_marl.vector_env``: the same observations, rewards (float32, as ``DummyVecEnv``
stores them), dones and episode boundaries, world by world. Partners act through batched
policies (``predict(obs (n, d), rows=...)``, e.g. ``agents.batched``), each called once per
env step on the rows that step, on their agent's raw observations. The learner's decision is
held for ``action_repeat`` env steps, its rewards summed; a world whose episode ends within a
decision sits out the rest of it (``vector_env.step(..., active=mask)``), so its next episode
starts with the next decision, as with ``ActionRepeat``. Ended worlds restart in the same
step (SB3's convention): the returned row is the new episode's first observation,
``infos[i]["terminal_observation"]`` the last one.

``adapter`` (optional; ``agents.residual.ResidualVecAdapter`` for residual learners) stands
between the learner and the env: ``observe(raw, rows)`` makes the learner's observation of
raw rows (called once per env step, like ``ResidualActionWrapper._observe``), ``act(action,
rows)`` the executed action of a held learner action, ``reset(rows)`` starts rows' episodes.

Scenarios: ``scenario_sampler(rng)`` draws each world's next layout from that world's own
generator, seeded ``[seed + i, 1]`` when SB3 seeds the env (as ``SingleAgentEnv``).

``infos[i]``: the learner's env infos of the decision's last step (``INFO_KEYS``, plain
numbers), ``env_steps``, and at an episode's end ``is_success``, ``terminal_observation`` and
``TimeLimit.truncated``. Needs stable-baselines3 (the ``train`` extra).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any, Protocol

import numpy as np
from stable_baselines3.common.vec_env.base_vec_env import VecEnv

from hetswarm_marl.envs.infos import INFO_KEYS, termination_reason_code
from hetswarm_marl.wrappers.repeat import checked_repeat
from hetswarm_marl.wrappers.single_agent import REWARD_MODES, check_partners

GOAL = termination_reason_code("goal")


class BatchedPartner(Protocol):
    """A policy for many rows at once (``agents.batched``)."""

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
        rows: np.ndarray | None = None,
    ) -> tuple[np.ndarray, Any]: ...

    def reset(self, rows: np.ndarray | None = None) -> None: ...


class LearnerAdapter(Protocol):
    """What stands between the learner and the env (see the module docstring)."""

    observation_space: Any
    action_space: Any

    def observe(self, raw: np.ndarray, rows: np.ndarray) -> np.ndarray: ...

    def act(self, action: np.ndarray, rows: np.ndarray) -> np.ndarray: ...

    def reset(self, rows: np.ndarray) -> None: ...


class SingleAgentVecEnv(VecEnv):
    """The ``learner`` agent of every world of ``venv`` (see the module docstring)."""

    def __init__(
        self,
        venv: Any,
        learner: str,
        partners: Mapping[str, BatchedPartner],
        reward: str = "agent",
        scenario_sampler: Callable[[np.random.Generator], Any] | None = None,
        action_repeat: int = 1,
        adapter: LearnerAdapter | None = None,
    ):
        others = [a for a in venv.possible_agents if a != learner]
        if learner not in venv.possible_agents:
            raise ValueError(f"unknown learner {learner!r}; valid: {venv.possible_agents}")
        check_partners(partners, others)
        if reward not in REWARD_MODES:
            raise ValueError(f"unknown reward mode {reward!r}; valid: {list(REWARD_MODES)}")
        self.venv, self.learner, self.partners = venv, learner, dict(partners)
        self.reward_mode, self.repeat, self.adapter = reward, checked_repeat(action_repeat), adapter
        self.scenario_sampler = scenario_sampler
        self.render_mode = None
        n = venv.num_envs
        self._rngs = [np.random.default_rng() for _ in range(n)]
        venv.autoreset_options = self._next_options
        obs_space = adapter.observation_space if adapter else venv.single_observation_space(learner)
        act_space = adapter.action_space if adapter else venv.single_action_space(learner)
        super().__init__(n, obs_space, act_space)
        self._raw: dict[str, np.ndarray] = {}
        self._actions: np.ndarray | None = None

    # ------------------------------------------------------------------ reset
    def _next_options(self, world: int) -> dict | None:
        """Options of world ``world``'s next episode: a layout from its own generator."""
        if self.scenario_sampler is None:
            return None
        return {"scenario": self.scenario_sampler(self._rngs[world])}

    def reset(self) -> np.ndarray:
        seeds = self._seeds
        if any(s is not None for s in seeds) and any(s is None for s in seeds):
            raise ValueError("seed every world or none (VecEnv.seed)")
        for i, s in enumerate(seeds):
            if s is not None:
                self._rngs[i] = np.random.default_rng([s, 1])
        options = []
        for i in range(self.num_envs):
            opts = dict(self._options[i] or {})
            if self.scenario_sampler is not None and "scenario" not in opts:
                opts["scenario"] = self.scenario_sampler(self._rngs[i])
            options.append(opts or None)
        seed = None if seeds[0] is None else [int(s) for s in seeds]
        raw, infos = self.venv.reset(seed=seed, options=options)
        self._reset_seeds()
        self._reset_options()
        rows = np.arange(self.num_envs)
        for p in self.partners.values():
            p.reset()
        if self.adapter is not None:
            self.adapter.reset(rows)
        self._raw = raw
        self.reset_infos = [_row_info(infos[self.learner], i) for i in rows]
        return self._observe(raw[self.learner], rows)

    def _observe(self, raw: np.ndarray, rows: np.ndarray) -> np.ndarray:
        if self.adapter is None:
            return raw[rows]
        return self.adapter.observe(raw[rows], rows)

    # ------------------------------------------------------------------ step
    def step_async(self, actions: np.ndarray) -> None:
        """``actions``: the learner's action of every world, shape ``(num_envs,
        *action_space.shape)``, numbers (bool, int or float); nothing is broadcast. NaN or
        inf is refused, as the env refuses it (``ValueError`` naming the worlds)."""
        arr = np.asarray(actions)
        want = (self.num_envs, *self.action_space.shape)
        if arr.dtype.kind not in "biuf":
            raise TypeError(
                f"step_async() argument actions must be a numeric array of shape {want}, "
                f"got dtype {arr.dtype}"
            )
        if arr.shape != want:
            raise ValueError(
                f"step_async() argument actions must have shape {want} (num_envs x the "
                f"learner's action size), got shape {arr.shape}"
            )
        arr = arr.astype(np.float32)  # as SingleAgentEnv converts its action
        bad = ~np.isfinite(arr).reshape(self.num_envs, -1).all(axis=1)
        if bad.any():
            raise ValueError(
                f"step_async() argument actions (learner {self.learner!r}) contains NaN or inf "
                f"(as float32) in world(s) {np.flatnonzero(bad).tolist()}"
            )
        self._actions = arr

    def step_wait(self):
        if self._actions is None or not self._raw:
            raise RuntimeError("step_wait() without step_async() after a reset()")
        held, self._actions = self._actions, None
        n = self.num_envs
        live = np.ones(n, bool)
        total = np.zeros(n)
        steps = np.zeros(n, np.int64)
        obs = np.empty((n, *self.observation_space.shape), np.float32)
        infos: list[dict] = [{} for _ in range(n)]
        for k in range(self.repeat):
            rows = np.flatnonzero(live)
            out = self.venv.step(self._joint_action(held, rows), None if live.all() else live)
            raw, rew, term, trunc, vinfo = out
            self._raw = raw
            total[rows] += self._reward(rew)[rows]
            steps[rows] += 1
            done = term[self.learner] | trunc[self.learner]
            ended = rows[done[rows]]
            going = rows[~done[rows]]
            obs[going] = self._observe(raw[self.learner], going)
            if ended.size:
                self._finish(ended, raw, term, trunc, vinfo, obs, infos)
            last = going if k == self.repeat - 1 else going[:0]
            for i in last.tolist():
                infos[i] = _row_info(vinfo[self.learner], i)
            live[ended] = False  # done: it sits out the rest of the decision
            if not live.any():
                break
        for i in range(n):
            infos[i]["env_steps"] = int(steps[i])
        return obs, total.astype(np.float32), ~live, infos

    def _joint_action(self, held: np.ndarray, rows: np.ndarray) -> dict[str, np.ndarray]:
        """Every agent's (N, dim) actions of this env step (zeros for idle rows)."""
        acts = {}
        for agent in self.venv.possible_agents:
            full = np.zeros((self.num_envs, *self.venv.single_action_space(agent).shape))
            if agent == self.learner:
                part = held[rows] if self.adapter is None else self.adapter.act(held[rows], rows)
            else:
                part = self.partners[agent].predict(self._raw[agent][rows], rows=rows)[0]
            full[rows] = np.asarray(part, np.float32)
            acts[agent] = full
        return acts

    def _reward(self, rew: dict[str, np.ndarray]) -> np.ndarray:
        if self.reward_mode == "agent":
            return rew[self.learner]
        total = 0.0
        for agent in self.venv.possible_agents:
            total = total + rew[agent]
        return total

    def _finish(self, ended, raw, term, trunc, vinfo, obs, infos) -> None:
        """Ended worlds: terminal observation and final infos, then the next episode's start
        (partners and adapter reset, first observation)."""
        me = vinfo[self.learner]
        terminal = self._observe(me["final_obs"], ended)
        for row, i in enumerate(ended.tolist()):
            info = _row_info(me["final_info"], i)
            info["is_success"] = bool(me["final_info"]["termination_reason"][i] == GOAL)
            info["terminal_observation"] = terminal[row]
            info["TimeLimit.truncated"] = bool(trunc[self.learner][i] and not term[self.learner][i])
            infos[i] = info
        for p in self.partners.values():
            p.reset(ended)
        if self.adapter is not None:
            self.adapter.reset(ended)
        obs[ended] = self._observe(raw[self.learner], ended)

    # ------------------------------------------------------------------ VecEnv plumbing
    def close(self) -> None:
        self.venv.close()

    def get_attr(self, attr_name: str, indices: Any = None) -> list[Any]:
        return [getattr(self, attr_name)] * len(self._indices(indices))

    def set_attr(self, attr_name: str, value: Any, indices: Any = None) -> None:
        setattr(self, attr_name, value)

    def env_method(self, method_name: str, *args: Any, indices: Any = None, **kwargs: Any):
        return [getattr(self, method_name)(*args, **kwargs) for _ in self._indices(indices)]

    def env_is_wrapped(self, wrapper_class: type, indices: Any = None) -> list[bool]:
        return [False] * len(self._indices(indices))

    def _indices(self, indices: Any) -> Sequence[int]:
        if indices is None:
            return range(self.num_envs)
        return [indices] if isinstance(indices, int) else list(indices)


def _row_info(batched: dict[str, np.ndarray], i: int) -> dict[str, Any]:
    """World ``i``'s info as the single env gives it (numbers and (3,) arrays)."""
    return {
        k: (batched[k][i].copy() if batched[k].ndim > 1 else batched[k][i].item())
        for k in INFO_KEYS
    }
