"""SubprocVectorEnv: the N worlds of a vector env split over worker processes, one batch.

``hetswarm_marl.subproc_vector_env(num_envs=N, num_workers=K, **parallel_env arguments)``.
The N worlds are cut into K contiguous blocks (sizes differ by at most one, the first blocks
take the extra worlds); block k is a ``HetSwarmVectorEnv`` of its worlds living in worker
process k (``multiprocessing``, start method "forkserver" by default or "spawn"; never
"fork": a forked PyBullet client or torch state is not safe to use). The API is
``HetSwarmVectorEnv``'s, and so are the results, bit for bit: world i of ``reset(seed=s)`` is
seeded s + i (block k gets s + its first world's index), a step returns what the in-process
vector env of N worlds returns under the same actions, with the same SAME_STEP autoreset and
the same ``final_obs`` / ``_final_obs`` / ``final_info`` / ``_final_info`` keys, merged over
the blocks and present only on steps where some world ended (``tests/vector/test_subproc.py``).

    ``reset(seed=None | int | N seeds, options=one | N)``, ``step(actions, active=None)``,
    ``reset_worlds(mask, seed=None, options=None)``, ``single_observation_space(agent)``,
    ``single_action_space(agent)``, ``observation_space(agent)`` / ``action_space(agent)``
    (batched), ``obs_layout(agent)``, ``leader_of(rover)``, ``possible_agents``, ``agents``,
    ``drone_ids``, ``rover_ids``, ``num_envs``, ``config``, ``autoreset_mode``, ``metadata``,
    ``needs_reset``, ``closed``, ``close()`` (idempotent): as ``HetSwarmVectorEnv``.
    ``num_workers``, ``blocks`` (each worker's ``range`` of worlds), ``worker_pids``,
    ``exitcodes`` (after ``close()``; 0: the worker exited when asked), ``start_method``,
    ``scenarios()`` (each world's current ``ScenarioSpec``, fetched from the workers) and
    ``template``: a local ``HetSwarmParallelEnv(config)`` that is never reset or stepped (no
    PyBullet client), for what reads one world's config, spaces and layouts (batched
    experts, ``train.vector``). There is no ``envs``: the worlds live in the workers.

A step validates the actions in the parent (``validate_actions``: the in-process errors and
messages, with global world indices), sends every worker its rows in one message, then
gathers the replies (send to all first, receive from all after: the workers run in
parallel). Plain pipes carry pickled numpy arrays: a step's result of 8 worlds pickles and
unpickles in ~0.1 ms against ~2 ms of stepping, so shared memory would buy little.

``autoreset_options`` (a callable world -> options, settable at any time, as on
``HetSwarmVectorEnv``) is called in the PARENT process with the GLOBAL world index, in
ascending world order, once per ended world, before the world restarts: a worker whose worlds
ended asks the parent for their options and waits for them (one more message, only on such
steps). So it need not be picklable (``SingleAgentVecEnv`` sets one of its bound methods,
whose per-world generators stay in the parent), but what it returns is sent to a worker and
must pickle. In-process it is called for every ended world of the step before any restarts;
here, for each worker's ended worlds before they restart (the worker's own check of the options
then runs before it restarts any), which only matters to a callable that reads the worlds'
state.

Errors: bad arguments raise in the parent, before anything is sent, as in-process (and
``TypeError`` naming the argument when something cannot be pickled for a worker). An
exception raised inside a worker (e.g. an unknown scenario in ``options``) is re-raised in the
parent with its type and message, and a note naming the worker and holding its traceback
(``RuntimeError`` when the exception cannot be pickled); after one in ``reset``, ``step`` or
``reset_worlds`` the workers may disagree, so the env needs a ``reset()``. A worker that dies
makes the call that finds it (and every later one) raise ``RuntimeError`` naming it; the
parent holds only its own ends of the pipes, so a dead worker shows as end-of-file and never
hangs a call. ``close()`` asks the workers to exit, joins them with a bounded timeout, then
terminates (and kills) any left; garbage collection closes quietly. Workers ignore SIGINT
(Ctrl-C reaches the parent, which closes them). PyBullet's import banner is silenced in the
workers as in the parent (``hetswarm_marl.sim.bullet``).

Processes: "forkserver" and "spawn" start each worker fresh and import the main module in it,
so a script that builds this env must do so under ``if __name__ == "__main__":`` (``python -m
train``, pytest and ``tools/bench_vector.py`` do). With "forkserver" this module is preloaded
in the server, so workers start in ~0.05 s (the first env of a process waits ~0.5 s for the
server); "spawn" costs ~0.6 s per env. ``pickle`` of the env builds a new one with new
workers (as ``HetSwarmVectorEnv`` rebuilds its worlds).
"""

from __future__ import annotations

import contextlib
import logging
import multiprocessing as mp
import pickle
import signal
import traceback
from collections.abc import Callable, Mapping, Sequence
from multiprocessing.connection import Connection
from multiprocessing.reduction import ForkingPickler
from typing import Any

import numpy as np
from gymnasium.vector.utils import batch_space

from hetswarm_marl.config import EnvConfig
from hetswarm_marl.envs.infos import INFO_KEYS
from hetswarm_marl.envs.parallel_env import HetSwarmParallelEnv
from hetswarm_marl.envs.vector.batch import validate_actions
from hetswarm_marl.envs.vector.env import (
    HetSwarmVectorEnv,
    checked_num_envs,
    vector_config,
    world_mask,
    world_options,
    world_seeds,
)

log = logging.getLogger(__name__)

Obs = dict[str, np.ndarray]
Infos = dict[str, dict[str, Any]]

START_METHODS = ("forkserver", "spawn")
JOIN_TIMEOUT_S = 5.0
"""How long ``close()`` waits for each worker to exit before terminating it."""


class WorkerDied(RuntimeError):
    """A worker process ended (killed, crashed) while the env still needed it."""


class _Abort(Exception):
    """The parent could not give a worker its autoreset options (the step is abandoned)."""


# ---------------------------------------------------------------------- worker side
class _BlockVectorEnv(HetSwarmVectorEnv):
    """A worker's block of worlds; asks the parent for the options of ended worlds (all of
    a step's at once, before ``HetSwarmVectorEnv._autoreset`` restarts them and asks
    ``autoreset_options`` world by world: here a lookup in the parent's answers)."""

    def __init__(self, num_envs: int, config: EnvConfig, conn: Connection, offset: int):
        super().__init__(num_envs, config)
        self._conn, self._offset = conn, offset
        self.ask_parent = False

    def _autoreset(self, ended: np.ndarray, obs: Obs, infos: Infos) -> None:
        if not self.ask_parent:
            self.autoreset_options = None
            return super()._autoreset(ended, obs, infos)
        self._conn.send(("options", (ended + self._offset).tolist()))
        kind, options = self._conn.recv()
        if kind != "options":
            raise _Abort("the parent abandoned this step")
        table = dict(zip(ended.tolist(), options, strict=True))
        self.autoreset_options = table.__getitem__
        try:
            super()._autoreset(ended, obs, infos)
        finally:
            self.autoreset_options = None


def _pack_exception(exc: BaseException) -> tuple[str, str, bytes | None, str]:
    """(type name, message, the pickled exception if it round-trips, formatted traceback)."""
    blob: bytes | None
    try:
        blob = pickle.dumps(exc)
        pickle.loads(blob)
    except Exception:
        blob = None
    tb = "".join(traceback.format_exception(exc))
    return type(exc).__qualname__, str(exc), blob, tb


def _worker(conn: Connection, num_envs: int, config: EnvConfig, offset: int) -> None:
    """Worker process: build the block, then serve commands until "close" or end-of-file."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's to handle
    try:
        vec = _BlockVectorEnv(num_envs, config, conn, offset)
    except Exception as exc:
        with contextlib.suppress(OSError):
            conn.send(("error", _pack_exception(exc)))
        return
    handlers: dict[str, Callable[[Any], Any]] = {
        "reset": lambda arg: vec.reset(seed=arg[0], options=arg[1]),
        "reset_worlds": lambda arg: vec.reset_worlds(arg[0], seed=arg[1], options=arg[2]),
        "step": lambda arg: _block_step(vec, *arg),
        "scenarios": lambda arg: [e.scenario for e in vec.envs],
    }
    try:
        conn.send(("ok", None))
        while True:
            cmd, arg = conn.recv()
            if cmd == "close":
                break
            try:
                reply = ForkingPickler.dumps(("ok", handlers[cmd](arg)))
            except Exception as exc:  # the command's, or its result does not pickle
                reply = ForkingPickler.dumps(("error", _pack_exception(exc)))
            conn.send_bytes(reply)
    except (EOFError, OSError):  # the parent is gone
        pass
    finally:
        vec.close()
        conn.close()


def _block_step(vec: _BlockVectorEnv, actions: dict, active: np.ndarray | None, ask: bool):
    vec.ask_parent = ask
    try:
        return vec.step(actions, active=active)
    finally:
        vec.ask_parent = False


# ---------------------------------------------------------------------- parent side
def _preload_in_forkserver(ctx: Any) -> None:
    """Have the forkserver import this module (numpy, PyBullet's module, no client) before it
    forks workers: a worker then starts in ~0.05 s instead of ~0.6 s. Keeps the modules
    already asked for; no effect on a forkserver that is already running."""
    from multiprocessing import forkserver

    current = list(getattr(forkserver._forkserver, "_preload_modules", None) or ["__main__"])
    if __name__ not in current:
        with contextlib.suppress(Exception):
            ctx.set_forkserver_preload([*current, __name__])


class SubprocVectorEnv:
    """``num_envs`` HetSwarm worlds over ``num_workers`` processes (see the module)."""

    metadata = dict(HetSwarmVectorEnv.metadata)
    autoreset_mode = HetSwarmVectorEnv.autoreset_mode

    def __init__(
        self,
        num_envs: int,
        num_workers: int = 2,
        config: EnvConfig | None = None,
        autoreset_options: Callable[[int], dict | None] | None = None,
        start_method: str = "forkserver",
        **kwargs: Any,
    ):
        self._closed = True  # until the workers are up (close() and __del__ rely on it)
        self._conns: list[Connection] = []
        self._procs: list[Any] = []
        self.exitcodes: list[int | None] = []  # once close() joined them (0: exited when asked)
        num_envs = checked_num_envs(num_envs)
        if isinstance(num_workers, bool) or not isinstance(num_workers, int | np.integer):
            raise ValueError(f"num_workers must be an integer >= 1, got {num_workers!r}")
        if not 1 <= num_workers <= num_envs:
            raise ValueError(
                f"num_workers must be an integer in [1, num_envs={num_envs}], got {num_workers}"
            )
        if start_method not in START_METHODS:
            raise ValueError(f"start_method must be one of {START_METHODS}, got {start_method!r}")
        self.config = vector_config(config, kwargs)
        self.num_envs, self.num_workers = num_envs, int(num_workers)
        self.start_method = start_method
        self.template = HetSwarmParallelEnv(self.config)  # never reset: no PyBullet client
        t = self.template
        self.possible_agents = list(t.possible_agents)
        self.agents = list(self.possible_agents)
        self.drone_ids, self.rover_ids = list(t.drone_ids), list(t.rover_ids)
        self.autoreset_options = autoreset_options
        self._batched_obs = {
            a: batch_space(t.observation_space(a), self.num_envs) for a in self.agents
        }
        self._batched_act = {a: batch_space(t.action_space(a), self.num_envs) for a in self.agents}
        q, r = divmod(self.num_envs, self.num_workers)
        sizes = [q + (k < r) for k in range(self.num_workers)]
        starts = np.cumsum([0, *sizes]).tolist()
        self.blocks = [range(starts[k], starts[k + 1]) for k in range(self.num_workers)]
        self._broken: RuntimeError | None = None  # raised by every call once set
        self._needs_reset = True
        self._start_workers()

    def _start_workers(self) -> None:
        ctx = mp.get_context(self.start_method)
        if self.start_method == "forkserver":
            _preload_in_forkserver(ctx)
        self._closed = False
        try:
            for block in self.blocks:
                parent, child = ctx.Pipe(duplex=True)
                proc = ctx.Process(
                    target=_worker,
                    args=(child, len(block), self.config, block.start),
                    name=f"hetswarm-vector-worker-{len(self._procs)}",
                    daemon=True,
                )
                self._conns.append(parent)
                self._procs.append(proc)
                proc.start()
                child.close()  # only the worker holds its end: its death is end-of-file here
            self._gather(range(self.num_workers))
        except WorkerDied as exc:
            self.close()
            exc.add_note(
                "(it died while starting: its error is on stderr above; a script must build "
                'the env under `if __name__ == "__main__":`, see the module docstring)'
            )
            raise
        except BaseException:
            self.close()
            raise
        log.debug(
            "vector env: %d worlds over %d %s workers (pids %s)",
            self.num_envs,
            self.num_workers,
            self.start_method,
            self.worker_pids,
        )

    # ------------------------------------------------------------------ spaces
    def single_observation_space(self, agent: str):
        return self.template.observation_space(agent)

    def single_action_space(self, agent: str):
        return self.template.action_space(agent)

    def observation_space(self, agent: str):
        """Batched observation space of ``agent``: (num_envs, obs_dim)."""
        return self._batched_obs[self.template._check_agent(agent)]

    def action_space(self, agent: str):
        """Batched action space of ``agent``: (num_envs, act_dim)."""
        return self._batched_act[self.template._check_agent(agent)]

    def obs_layout(self, agent: str):
        return self.template.obs_layout(agent)

    def leader_of(self, rover: str) -> str:
        return self.template.leader_of(rover)

    @property
    def envs(self) -> Any:
        raise AttributeError(
            "SubprocVectorEnv has no 'envs': its worlds live in worker processes (use "
            "'template' for one world's config, spaces and layouts, 'scenarios()' for the "
            "worlds' layouts)"
        )

    # ------------------------------------------------------------------ lifecycle
    def reset(
        self, seed: int | Sequence[int] | None = None, options: Any = None
    ) -> tuple[Obs, Infos]:
        """Reset every world (``seed`` and ``options`` as ``HetSwarmVectorEnv.reset``)."""
        self._check_usable()
        seeds, opts = world_seeds(seed, self.num_envs), world_options(options, self.num_envs)
        msgs = [("reset", (seeds[b.start : b.stop], opts[b.start : b.stop])) for b in self.blocks]
        blobs = self._pickle(msgs, "reset() argument options")
        self._needs_reset = True
        replies = self._exchange(blobs, "reset")
        obs, infos = _merge_obs_infos(replies)
        self._needs_reset = False
        return obs, infos

    def reset_worlds(
        self, mask: np.ndarray, seed: int | Sequence[int] | None = None, options: Any = None
    ) -> tuple[Obs, Infos]:
        """Reset only the worlds of the (N,) bool ``mask`` (as
        ``HetSwarmVectorEnv.reset_worlds``); returns every world's current observation and
        infos."""
        self._check_usable()
        if self._needs_reset:
            raise RuntimeError("reset_worlds() called before reset(); call reset()")
        mask = world_mask(mask, self.num_envs, "reset_worlds() argument mask")
        seeds, opts = world_seeds(seed, self.num_envs), world_options(options, self.num_envs)
        msgs = [
            (
                "reset_worlds",
                (mask[b.start : b.stop], seeds[b.start : b.stop], opts[b.start : b.stop]),
            )
            for b in self.blocks
        ]
        blobs = self._pickle(msgs, "reset_worlds() argument options")
        replies = self._exchange(blobs, "reset_worlds")
        return _merge_obs_infos(replies)

    def step(self, actions: Mapping[str, np.ndarray], active: np.ndarray | None = None):
        """One control step of every world (as ``HetSwarmVectorEnv.step``, ``active``
        included); returns (obs, rewards, terminations, truncations, infos)."""
        self._check_usable()
        if self._needs_reset:
            raise RuntimeError("step() called before reset(); call reset()")
        acts = validate_actions(actions, self.possible_agents, self.template, self.num_envs)
        if active is not None:
            active = world_mask(active, self.num_envs)
        ask = self.autoreset_options is not None
        msgs = []
        for b in self.blocks:
            part = {a: v[b.start : b.stop] for a, v in acts.items()}
            msgs.append(("step", (part, None if active is None else active[b.start : b.stop], ask)))
        replies = self._exchange(self._pickle(msgs, "step() arguments"), "step")
        return _merge_step(replies)

    def scenarios(self) -> list[Any]:
        """Each world's current ``ScenarioSpec`` (None before its first reset)."""
        self._check_usable()
        blobs = self._pickle([("scenarios", None)] * self.num_workers, "scenarios()")
        replies = self._exchange(blobs, "scenarios")
        return [s for reply in replies for s in reply]

    # ------------------------------------------------------------------ messages
    def _pickle(self, msgs: list[tuple], what: str) -> list[bytes]:
        """Every message pickled before any is sent: an unpicklable argument is refused in
        the parent and no worker starts a command the others do not."""
        try:
            return [bytes(ForkingPickler.dumps(m)) for m in msgs]
        except Exception as exc:
            raise TypeError(f"{what}: cannot be sent to the worker processes ({exc})") from exc

    def _exchange(self, blobs: list[bytes], what: str) -> list[Any]:
        """Send every worker its message, then gather every reply (serving the workers' calls
        for autoreset options in world order); re-raises the first worker's error after all
        replies are in. An error in a command that changes worlds leaves the env needing a
        reset (the workers may disagree). Anything that stops the exchange before every reply
        is in (a dead worker, Ctrl-C) leaves the pipes out of step: the env is then broken."""
        try:
            replies, failure = self._converse(blobs)
        except WorkerDied:
            raise
        except BaseException as exc:
            self._broken = RuntimeError(
                f"a {what} was interrupted ({type(exc).__name__}) before every worker replied; "
                "close this env and build a new one"
            )
            self._needs_reset = True
            raise
        try:
            if failure is not None:
                raise failure
            return self._results(replies)
        except Exception:
            if what != "scenarios":
                self._needs_reset = True
            raise

    def _converse(self, blobs: list[bytes]) -> tuple[list[Any], Exception | None]:
        for k, blob in enumerate(blobs):
            self._send(k, blob)
        replies = [self._recv(k) for k in range(self.num_workers)]
        asking = [k for k, r in enumerate(replies) if r[0] == "options"]
        failure: Exception | None = None
        for k in asking:
            if failure is None:
                try:
                    options = [self.autoreset_options(w) for w in replies[k][1]]
                    self._send(k, self._pickle([("options", options)], "autoreset_options")[0])
                    continue
                except WorkerDied:
                    raise
                except Exception as exc:  # the callable's (or its options'): after the replies
                    failure = exc
            self._send(k, ForkingPickler.dumps(("abort", None)))
        for k in asking:
            replies[k] = self._recv(k)
        return replies, failure

    def _gather(self, workers: Sequence[int]) -> list[Any]:
        return self._results([self._recv(k) for k in workers])

    def _results(self, replies: list[tuple[str, Any]]) -> list[Any]:
        for k, (kind, payload) in enumerate(replies):
            if kind == "error":
                raise self._remote_error(k, payload)
        return [payload for _, payload in replies]

    def _remote_error(self, k: int, payload: tuple) -> BaseException:
        name, message, blob, tb = payload
        exc: BaseException | None = None
        if blob is not None:
            with contextlib.suppress(Exception):
                exc = pickle.loads(blob)
        if not isinstance(exc, Exception):
            exc = RuntimeError(f"{name}: {message}")
        b = self.blocks[k]
        exc.add_note(
            f"(raised in vector env worker {k}, worlds {b.start}..{b.stop - 1}; its traceback:"
            f"\n{tb.rstrip()})"
        )
        return exc

    def _send(self, k: int, blob: bytes) -> None:
        try:
            self._conns[k].send_bytes(blob)
        except (OSError, ValueError) as exc:
            raise self._died(k) from exc

    def _recv(self, k: int) -> Any:
        try:
            return self._conns[k].recv()
        except (EOFError, OSError) as exc:
            raise self._died(k) from exc

    def _died(self, k: int) -> WorkerDied:
        proc = self._procs[k]
        proc.join(timeout=1.0)
        code = proc.exitcode
        how = "died" if code is not None else "closed its pipe"
        b = self.blocks[k]
        message = (
            f"vector env worker {k} (pid {proc.pid}, worlds {b.start}..{b.stop - 1}) {how} "
            f"(exit code {code}); close this env and build a new one"
        )
        self._broken = WorkerDied(message)
        self._needs_reset = True
        log.error("%s", message)
        return WorkerDied(message)

    def _check_usable(self) -> None:
        if self._closed:
            raise RuntimeError("the vector env is closed")
        if self._broken is not None:
            raise type(self._broken)(*self._broken.args)

    # ------------------------------------------------------------------ closing
    def close(self) -> None:
        """Ask every worker to exit, join each (bounded), terminate any left (idempotent)."""
        if self._closed and not self._procs:
            return
        self._closed = True
        self._needs_reset = True
        self.exitcodes: list[int | None] = []
        bye = ForkingPickler.dumps(("close", None))
        for conn in self._conns:
            with contextlib.suppress(Exception):
                conn.send_bytes(bye)
        for conn in self._conns:
            with contextlib.suppress(Exception):
                conn.close()
        for k, proc in enumerate(self._procs):
            with contextlib.suppress(Exception):
                if proc.pid is None:  # never started
                    continue
                proc.join(timeout=JOIN_TIMEOUT_S)
                if proc.is_alive():
                    log.warning("vector env worker %d did not exit; terminating it", k)
                    proc.terminate()
                    proc.join(timeout=JOIN_TIMEOUT_S)
                if proc.is_alive():
                    proc.kill()
                    proc.join(timeout=JOIN_TIMEOUT_S)
                self.exitcodes.append(proc.exitcode)
                proc.close()
        self._conns, self._procs = [], []

    @property
    def closed(self) -> bool:
        return self._closed

    @property
    def needs_reset(self) -> bool:
        """True before the first ``reset`` (and after ``close`` or a failed call)."""
        return self._needs_reset

    @property
    def worker_pids(self) -> list[int | None]:
        return [proc.pid for proc in self._procs]

    def __getstate__(self) -> dict:
        # processes and pipes cannot be pickled: a copy starts its own workers
        return {
            "num_envs": self.num_envs,
            "num_workers": self.num_workers,
            "config": self.config,
            "start_method": self.start_method,
        }

    def __setstate__(self, state: dict) -> None:
        self.__init__(
            state["num_envs"],
            state["num_workers"],
            state["config"],
            start_method=state["start_method"],
        )

    def __del__(self) -> None:
        with contextlib.suppress(Exception):
            self.close()

    def __repr__(self) -> str:
        return (
            f"SubprocVectorEnv(num_envs={self.num_envs}, num_workers={self.num_workers}, "
            f"closed={self._closed})"
        )


def _merge_obs_infos(replies: list[tuple[Obs, Infos]]) -> tuple[Obs, Infos]:
    if len(replies) == 1:
        return replies[0]
    agents = list(replies[0][0])
    obs = {a: np.concatenate([r[0][a] for r in replies]) for a in agents}
    infos = {
        a: {k: np.concatenate([r[1][a][k] for r in replies]) for k in replies[0][1][a]}
        for a in agents
    }
    return obs, infos


def _merge_step(replies: list[tuple]):
    """The blocks' step results as one N-world result. When some world ended, a block
    without an end gets the rows the in-process env gives it: final_obs zeros, final_info a
    copy of its infos, False in the masks (one mask array shared by every agent and both
    ``_final_*`` keys, as in-process)."""
    if len(replies) == 1:
        return replies[0]
    agents = list(replies[0][0])
    obs = {a: np.concatenate([r[0][a] for r in replies]) for a in agents}
    rew, term, trunc = (
        {a: np.concatenate([r[j][a] for r in replies]) for a in agents} for j in (1, 2, 3)
    )
    ended = any("final_obs" in r[4][agents[0]] for r in replies)
    infos: Infos = {}
    mask = None
    if ended:
        mask = np.concatenate([_final_mask(r) for r in replies])
    for a in agents:
        blocks = [r[4][a] for r in replies]
        merged = {k: np.concatenate([b[k] for b in blocks]) for k in INFO_KEYS}
        if ended:
            finals = [_finals(b, r[0][a]) for b, r in zip(blocks, replies, strict=True)]
            merged["final_obs"] = np.concatenate([f[0] for f in finals])
            merged["_final_obs"] = mask
            merged["final_info"] = {
                k: np.concatenate([f[1][k] for f in finals]) for k in finals[0][1]
            }
            merged["_final_info"] = mask
        infos[a] = merged
    return obs, rew, term, trunc, infos


def _final_mask(reply: tuple) -> np.ndarray:
    info = next(iter(reply[4].values()))
    if "_final_obs" in info:
        return info["_final_obs"]
    return np.zeros(len(info["t"]), bool)


def _finals(info: dict, obs: np.ndarray) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    if "final_obs" in info:
        return info["final_obs"], info["final_info"]
    return np.zeros_like(obs), {k: v.copy() for k, v in info.items()}


def subproc_vector_env(num_envs: int, num_workers: int = 2, **kwargs: Any) -> SubprocVectorEnv:
    """``num_envs`` worlds of ``parallel_env(**kwargs)`` over ``num_workers`` worker processes
    (see ``SubprocVectorEnv``; ``autoreset_options`` and ``start_method`` pass through)."""
    return SubprocVectorEnv(num_envs, num_workers, **kwargs)


__all__ = ["SubprocVectorEnv", "WorkerDied", "subproc_vector_env"]
