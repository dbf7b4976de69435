"""HetSwarmVectorEnv: N worlds of ``hetswarm_v0`` in one process, stepped as one batch.

``hetswarm_marl.vector_env(num_envs=N, **parallel_env arguments)``. Each world is a
``HetSwarmParallelEnv`` with its own PyBullet DIRECT client; its reset is that env's own
``reset``. A step runs, batched over worlds x vehicles in numpy: action validation, the
quadrotor cascade and the rover PI controllers, obstacle motion, the snapshot geometry
(agents x obstacles of every world), outcomes, rewards, observations and infos. PyBullet
calls (motor targets, rotor forces, obstacle poses, ``stepSimulation``, states, contacts)
are issued in one loop over worlds (``physics``). Every world is bit-identical to a
``parallel_env`` with the same arguments reset with seed ``seed + i`` and given the same
actions (``tests/vector/test_exactness.py``).

API (dict of arrays, keyed by agent id, leading axis = world):
    ``reset(seed=None, options=None) -> (obs, infos)``: ``obs[agent]`` (N, obs_dim) float32;
    ``infos[agent][key]`` (N, ...) for every key of ``hetswarm_marl.INFO_KEYS`` (codes and
    flags int64, the rest float64). ``seed``: None (each world continues its own stream), an
    int s (world i gets s + i) or N entries (ints, or None: that world continues its
    stream). ``options``: as ``parallel_env.reset``, one for every world, or N of them.
    ``step(actions, active=None) -> (obs, rewards, terminations, truncations, infos)``:
    ``actions[agent]`` (N, act_dim) for every agent in ``possible_agents``; rewards float64
    (N,), terminations and truncations bool (N,) (shared by a world's team). ``active``: an
    optional (N,) bool mask; the other worlds sit the step out (their rows repeat).
    ``single_observation_space(agent)``, ``single_action_space(agent)`` (the scalar env's
    spaces), ``observation_space(agent)`` / ``action_space(agent)`` (batched, (N, dim)),
    ``obs_layout(agent)``, ``leader_of(rover)``, ``possible_agents``, ``num_envs``,
    ``reset_worlds(mask, seed=None, options=None)`` (reset some worlds only), ``envs`` (each
    world's ``HetSwarmParallelEnv``, to read its ``scenario``; do not step them),
    ``close()`` (idempotent; releases every world's client).

Autoreset: Gymnasium's ``AutoresetMode.SAME_STEP``. When a world's episode ends, the same
``step`` resets it (its own RNG stream continues, like ``parallel_env.reset()`` without a
seed; options from ``autoreset_options(world)`` if given) and returns the new episode's first
observation and reset infos in its rows. The ended episode's last observation and infos are
in ``infos[agent]["final_obs"]`` (N, obs_dim) and ``infos[agent]["final_info"]`` (a dict of
(N, ...) arrays), valid where ``infos[agent]["_final_obs"]`` / ``["_final_info"]`` (N,) are
True; these keys are present only on steps where some world ended.

Errors: bad arguments raise before any world changes (``ValueError`` / ``KeyError`` /
``TypeError`` naming them); ``reset_worlds`` and the autoreset check every world's options
(their type, the scenario's name or type, its arena) before restarting any, so a bad option
leaves every world as it was (``autoreset_options`` is called for every ended world of the
step, in world order, before any restarts). An error after worlds have changed (a reset that
fails part-way, an error inside ``step``) is re-raised with a note, and leaves the env needing
a ``reset()``: ``needs_reset`` is True and ``step`` / ``reset_worlds`` refuse until then.
"""

from __future__ import annotations

import contextlib
import logging
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import batch_space

from hetswarm_marl.config import EnvConfig
from hetswarm_marl.envs.infos import INFO_KEYS
from hetswarm_marl.envs.parallel_env import (
    HetSwarmParallelEnv,
    check_config_arg,
    resolve_source,
)
from hetswarm_marl.envs.vector import outcome as out_lib
from hetswarm_marl.envs.vector.batch import BatchStepper, validate_actions
from hetswarm_marl.scenarios.generator import GeneratorConfig
from hetswarm_marl.scenarios.spec import MAX_SEED, ScenarioSpec, check_seed, short_repr

log = logging.getLogger(__name__)

Obs = dict[str, np.ndarray]
Infos = dict[str, dict[str, Any]]


class HetSwarmVectorEnv:
    """``num_envs`` HetSwarm worlds, batched (see the module docstring)."""

    metadata = {"name": "hetswarm_v0_vector", "autoreset_mode": AutoresetMode.SAME_STEP}
    autoreset_mode = AutoresetMode.SAME_STEP

    def __init__(
        self,
        num_envs: int,
        config: EnvConfig | None = None,
        autoreset_options: Callable[[int], dict | None] | None = None,
        **kwargs: Any,
    ):
        self.num_envs = checked_num_envs(num_envs)
        self.config = vector_config(config, kwargs)
        self.envs = tuple(HetSwarmParallelEnv(self.config) for _ in range(self.num_envs))
        first = self.envs[0]
        self.possible_agents = list(first.possible_agents)
        self.agents = list(self.possible_agents)
        self.drone_ids, self.rover_ids = list(first.drone_ids), list(first.rover_ids)
        self.autoreset_options = autoreset_options
        self._batched_obs = {
            a: batch_space(first.observation_space(a), self.num_envs) for a in self.agents
        }
        self._batched_act = {
            a: batch_space(first.action_space(a), self.num_envs) for a in self.agents
        }
        self._stepper = BatchStepper(first, self.num_envs)
        self._needs_reset = True
        self._closed = False

    # ------------------------------------------------------------------ spaces
    def single_observation_space(self, agent: str):
        return self.envs[0].observation_space(agent)

    def single_action_space(self, agent: str):
        return self.envs[0].action_space(agent)

    def observation_space(self, agent: str):
        """Batched observation space of ``agent``: (num_envs, obs_dim)."""
        return self._batched_obs[self.envs[0]._check_agent(agent)]

    def action_space(self, agent: str):
        """Batched action space of ``agent``: (num_envs, act_dim)."""
        return self._batched_act[self.envs[0]._check_agent(agent)]

    def obs_layout(self, agent: str):
        return self.envs[0].obs_layout(agent)

    def leader_of(self, rover: str) -> str:
        return self.envs[0].leader_of(rover)

    # ------------------------------------------------------------------ lifecycle
    def reset(
        self, seed: int | Sequence[int] | None = None, options: dict | None = None
    ) -> tuple[Obs, Infos]:
        """Reset every world (see the module docstring for ``seed`` and ``options``)."""
        self._check_open()
        seeds, opts = world_seeds(seed, self.num_envs), world_options(options, self.num_envs)
        self._needs_reset = True
        rows = [self._reset_world(w, seeds[w], opts[w]) for w in range(self.num_envs)]
        self._stepper.tables.rebuild_motion()
        obs = {a: np.stack([r[0][a] for r in rows]) for a in self.possible_agents}
        infos = {a: _stack_infos([r[1][a] for r in rows]) for a in self.possible_agents}
        self._needs_reset = False
        self._remember(obs, infos)
        return obs, infos

    def reset_worlds(
        self, mask: np.ndarray, seed: int | Sequence[int] | None = None, options: Any = None
    ) -> tuple[Obs, Infos]:
        """Reset only the worlds of the (N,) bool ``mask`` (``seed`` and ``options`` as in
        ``reset``, indexed by world); the others keep their episode. Returns every world's
        current observation and infos."""
        self._check_open()
        if self._needs_reset:
            raise RuntimeError(
                "reset_worlds() called before reset() or after a failed step() or "
                "reset_worlds(); call reset()"
            )
        idx = np.flatnonzero(world_mask(mask, self.num_envs, "reset_worlds() argument mask"))
        seeds, opts = world_seeds(seed, self.num_envs), world_options(options, self.num_envs)
        for w in idx.tolist():
            check_options(self.envs[w], opts[w], f"reset_worlds() argument options (world {w})")
        obs = {a: v.copy() for a, v in self._last_obs.items()}
        infos = {a: {k: v.copy() for k, v in d.items()} for a, d in self._last_infos.items()}
        try:
            self._reset_rows(idx.tolist(), seeds, opts, obs, infos)
        except BaseException as exc:
            self._broke(exc, "reset_worlds()")
            raise
        self._remember(obs, infos)
        return obs, infos

    def step(self, actions: Mapping[str, np.ndarray], active: np.ndarray | None = None):
        """One control step of every world (see the module docstring). ``active``: optional
        (N,) bool mask of the worlds to advance; the others hold still and their rows repeat
        their last observation and infos, with reward 0 and no termination or truncation
        (for action repeats that end at different steps in different worlds)."""
        self._check_open()
        if self._needs_reset:
            raise RuntimeError(
                "step() called before reset() or after a failed step() or reset_worlds(); "
                "call reset()"
            )
        acts = validate_actions(actions, self.possible_agents, self.envs[0], self.num_envs)
        mask = None if active is None else world_mask(active, self.num_envs)
        try:  # the worlds move from here on: a failure leaves them needing a reset
            if mask is None:
                obs, rew, reason, infos = self._stepper.step(acts)
            else:
                obs, rew, reason, infos = self._step_some(acts, mask)
            term = (reason != 0) & (reason != out_lib.TIME_LIMIT)
            trunc = reason == out_lib.TIME_LIMIT
            rewards = {a: rew[:, i].copy() for i, a in enumerate(self.possible_agents)}
            terms = {a: term.copy() for a in self.possible_agents}
            truncs = {a: trunc.copy() for a in self.possible_agents}
            ended = np.flatnonzero(term | trunc)
            if ended.size:
                self._autoreset(ended, obs, infos)
        except BaseException as exc:
            self._broke(exc, "step()")
            raise
        self._remember(obs, infos)
        return obs, rewards, terms, truncs, infos

    def _step_some(self, acts: dict[str, np.ndarray], mask: np.ndarray):
        """Step the worlds of ``mask``; the others' rows come from their last step."""
        idx = np.flatnonzero(mask)
        obs = {a: v.copy() for a, v in self._last_obs.items()}
        infos = {a: {k: v.copy() for k, v in d.items()} for a, d in self._last_infos.items()}
        rew = np.zeros((self.num_envs, len(self.possible_agents)))
        reason = np.zeros(self.num_envs, np.int64)
        if idx.size:
            o, r, rs, inf = self._stepper.step(acts, idx)
            rew[idx], reason[idx] = r, rs
            for a in self.possible_agents:
                obs[a][idx] = o[a]
                for k in INFO_KEYS:
                    infos[a][k][idx] = inf[a][k]
        return obs, rew, reason, infos

    def _remember(self, obs: Obs, infos: Infos) -> None:
        """The rows an idle world repeats (``step(..., active=...)``): the arrays just
        returned (not copied; ``_step_some`` copies them before writing)."""
        self._last_obs = dict(obs)
        self._last_infos = {a: {k: infos[a][k] for k in INFO_KEYS} for a in infos}

    def _autoreset(self, ended: np.ndarray, obs: Obs, infos: Infos) -> None:
        """SAME_STEP: keep the final rows, reset the ended worlds, write their first rows."""
        mask = np.zeros(self.num_envs, bool)
        mask[ended] = True
        for a in self.possible_agents:
            final_obs = np.zeros_like(obs[a])
            final_obs[ended] = obs[a][ended]
            final_info = {k: v.copy() for k, v in infos[a].items()}
            infos[a].update(
                final_obs=final_obs, _final_obs=mask, final_info=final_info, _final_info=mask
            )
        worlds = ended.tolist()
        opts: list[dict | None] = [None] * self.num_envs
        if self.autoreset_options is not None:
            for w in worlds:  # every ended world's options, checked, before any restarts
                opts[w] = self.autoreset_options(w)
                check_options(self.envs[w], opts[w], f"autoreset_options({w})")
        self._reset_rows(worlds, [None] * self.num_envs, opts, obs, infos)

    def _reset_rows(
        self, worlds: list[int], seeds: list, opts: list, obs: Obs, infos: Infos
    ) -> None:
        """Reset ``worlds`` (``seeds[w]``, ``opts[w]``), writing their first rows into
        ``obs`` and ``infos``, then rebuild the motion tables."""
        for w in worlds:
            first_obs, first_infos = self._reset_world(w, seeds[w], opts[w])
            for a in self.possible_agents:
                obs[a][w] = first_obs[a]
                for k in INFO_KEYS:
                    infos[a][k][w] = first_infos[a][k]
        self._stepper.tables.rebuild_motion()

    def _broke(self, exc: BaseException, what: str) -> None:
        """A ``what`` failed with some worlds changed: the env needs a full ``reset()``
        (``step`` and ``reset_worlds`` refuse until then), as ``subproc_vector_env``."""
        self._needs_reset = True
        if isinstance(exc, Exception):
            exc.add_note(f"{what} failed part-way: the vector env needs reset() before a step")

    def _reset_world(self, w: int, seed: int | None, options: dict | None):
        env = self.envs[w]
        obs, infos = env.reset(seed=seed, options=options)
        self._stepper.load(w, env)
        return obs, infos

    def _check_open(self) -> None:
        if self._closed:
            raise RuntimeError("the vector env is closed")

    def close(self) -> None:
        """Release every world's PyBullet client (idempotent)."""
        for env in getattr(self, "envs", ()):
            env.close()
        self._closed = True
        self._needs_reset = True

    @property
    def closed(self) -> bool:
        return self._closed

    @property
    def needs_reset(self) -> bool:
        """True before the first ``reset``, after ``close``, and after a ``reset``,
        ``reset_worlds`` or ``step`` (its autoreset included) that raised part-way."""
        return self._needs_reset

    def __getstate__(self) -> dict:
        # PyBullet clients cannot be pickled: a copy builds its own worlds
        return {"num_envs": self.num_envs, "config": self.config}

    def __setstate__(self, state: dict) -> None:
        self.__init__(state["num_envs"], state["config"])

    def __del__(self) -> None:
        with contextlib.suppress(Exception):
            self.close()


MAX_NUM_ENVS = 1024
"""Most worlds of one vector env: each world costs about 35 MB once reset, so 1024 already
take some 36 GB; a larger count is refused before any world is built."""


def checked_num_envs(num_envs: Any) -> int:
    """``num_envs`` as an int, refused unless an integer in [1, ``MAX_NUM_ENVS``]."""
    wanted = f"an integer in [1, {MAX_NUM_ENVS}] (about 35 MB of memory per world)"
    if isinstance(num_envs, bool) or not isinstance(num_envs, int | np.integer):
        raise ValueError(f"num_envs must be {wanted}, got {num_envs!r}")
    if not 1 <= num_envs <= MAX_NUM_ENVS:
        raise ValueError(f"num_envs must be {wanted}, got {num_envs}")
    return int(num_envs)


def vector_config(config: EnvConfig | None, kwargs: dict[str, Any]) -> EnvConfig:
    """The worlds' config: ``config`` or ``parallel_env`` keyword arguments (not both); no
    ``render_mode``."""
    check_config_arg(config, kwargs)
    cfg = config if config is not None else EnvConfig.from_kwargs(**kwargs)
    if cfg.render_mode is not None:
        raise ValueError(f"render_mode must be None for vector_env, got {cfg.render_mode!r}")
    return cfg


def world_mask(mask: Any, n: int, what: str = "step() argument active") -> np.ndarray:
    """``mask`` checked as a bool array of shape (n,)."""
    arr = np.asarray(mask)
    if arr.shape != (n,) or arr.dtype != bool:
        raise ValueError(
            f"{what} must be a bool array of shape ({n},), got {arr.dtype} {arr.shape}"
        )
    return arr


def world_seeds(seed: Any, n: int) -> list[int | None]:
    """Each world's seed of ``reset(seed=...)``: None, an int s (world i gets s + i) or n
    entries (ints or None)."""
    if seed is None:
        return [None] * n
    if isinstance(seed, np.ndarray) and seed.ndim == 1:  # e.g. np.arange(n): n seeds
        seed = seed.tolist()
    if isinstance(seed, Sequence) and not isinstance(seed, str | bytes):
        if len(seed) != n:
            raise ValueError(f"reset() argument seed: {len(seed)} seeds for {n} worlds")
        for s in seed:
            if s is not None:
                check_seed(s, "reset() argument seed: ")
        return [None if s is None else int(s) for s in seed]
    check_seed(seed, "reset() argument ")
    if int(seed) + n - 1 > MAX_SEED:
        raise ValueError(
            f"reset() argument 'seed': world i is reset with seed + i, and {short_repr(seed)} + "
            f"{n - 1} is not a seed (integers in [0, 2**128)); pass a smaller seed or one per world"
        )
    return [int(seed) + i for i in range(n)]


def world_options(options: Any, n: int) -> list[dict | None]:
    """Each world's ``reset`` options: one for every world, or n of them."""
    if isinstance(options, Sequence) and not isinstance(options, str | bytes):
        if len(options) != n:
            raise ValueError(f"reset() argument options: {len(options)} entries for {n} worlds")
        return list(options)
    return [options] * n


def check_options(env: HetSwarmParallelEnv, options: Any, where: str) -> None:
    """The cheap part of ``env.reset``'s check of ``options``, before any world is touched:
    None or a dict; its scenario None, a ``ScenarioSpec``, a ``GeneratorConfig``, or a name
    or file that resolves; an arena that fits the observation spaces. A ``ScenarioSpec``'s
    own validation (about as costly as the reset) is left to the reset, whose failure leaves
    the env needing a reset."""
    if options is None:
        return
    if not isinstance(options, dict):
        raise ValueError(f"{where}: expected a dict or None, got {short_repr(options)}")
    scenario = options.get("scenario")
    if scenario is None:
        return
    if isinstance(scenario, ScenarioSpec | GeneratorConfig):
        src = scenario
    else:
        src = resolve_source(scenario, f"{where}['scenario']")
    env.check_fits(src, f"{where}['scenario']")


def _stack_infos(rows: list[dict[str, Any]]) -> dict[str, np.ndarray]:
    """One agent's scalar infos of every world as (N, ...) arrays."""
    out = {}
    for k in INFO_KEYS:
        values = [r[k] for r in rows]
        dtype = np.int64 if isinstance(values[0], int | np.integer) else np.float64
        out[k] = np.array(values, dtype=dtype)
    return out


def vector_env(num_envs: int, **kwargs: Any) -> HetSwarmVectorEnv:
    """``num_envs`` batched worlds of ``parallel_env(**kwargs)`` (see ``HetSwarmVectorEnv``)."""
    return HetSwarmVectorEnv(num_envs, **kwargs)


__all__ = ["HetSwarmVectorEnv", "vector_env"]
