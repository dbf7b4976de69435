"""HetSwarmTorchRLEnv: a ``vector_env`` as a TorchRL ``EnvBase`` with ``batch_size=[N]``.

Groups as TorchRL's ``PettingZooWrapper`` makes them for the single env: ``drone`` and
``rover``, each with ``(group, "observation")`` (N, n_group, obs_dim), ``(group, "action")``
(N, n_group, act_dim) in ``[-1, 1]``, ``(group, "reward")``, ``(group, "done" /
"terminated" / "truncated")`` (N, n_group, 1) and ``(group, "info", key)`` for every
``hetswarm_marl.INFO_KEYS`` entry (float32); plus the team's ``done`` / ``terminated`` /
``truncated`` (N, 1), and the global ``state`` (N, state_dim): every agent's observation
concatenated in ``possible_agents`` order, as ``parallel_env.state()`` and
``PettingZooWrapper(return_state=True)`` give it (for centralised critics, MAPPO).
Termination is shared by a world's team.

Resets: the vector env restarts an ended world in the same step (``SAME_STEP``); this env
returns that step's *final* observation and infos under ``"next"`` (TorchRL's convention),
and the collector's partial reset (``"_reset"`` mask) then hands out the new episode's first
observation without resetting again. A masked world that had not just ended is reset for
real (``reset_worlds``). Needs ``torch`` and ``torchrl`` (the ``marl`` extra)::

    env = HetSwarmTorchRLEnv(hetswarm_marl.vector_env(num_envs=8))
    td = env.rollout(100, break_when_any_done=False)  # ["next", "rover", "reward"]: (8, 100, 1, 1)
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.data import Bounded, Categorical, Composite, Unbounded
from torchrl.envs import EnvBase

from hetswarm_marl.envs.infos import INFO_KEYS
from hetswarm_marl.envs.vector.env import HetSwarmVectorEnv

_VECTOR_INFOS = ("position", "velocity")


class HetSwarmTorchRLEnv(EnvBase):
    """The worlds of ``vec`` as one batched TorchRL env (see the module docstring)."""

    def __init__(self, vec: HetSwarmVectorEnv, device: Any = "cpu"):
        check_vector_env(vec)
        super().__init__(device=device, batch_size=torch.Size([vec.num_envs]))
        self.vec = vec
        self.group_map = {"drone": list(vec.drone_ids), "rover": list(vec.rover_ids)}
        self._seed: int | None = None
        self._fresh = np.zeros(vec.num_envs, bool)
        """Worlds whose first observation of a new episode is waiting (ended last step)."""
        self._make_specs()

    # ------------------------------------------------------------------ specs
    def _make_specs(self) -> None:
        n, dev = self.vec.num_envs, self.device
        obs, act, rew, done = {}, {}, {}, {}
        for group, agents in self.group_map.items():
            m = len(agents)
            space = self.vec.single_observation_space(agents[0])
            low = torch.as_tensor(space.low).expand(n, m, -1)
            high = torch.as_tensor(space.high).expand(n, m, -1)
            info = {
                k: Unbounded(shape=(n, m, 3) if k in _VECTOR_INFOS else (n, m), device=dev)
                for k in INFO_KEYS
            }
            obs[group] = Composite(
                observation=Bounded(low, high, shape=low.shape, dtype=torch.float32, device=dev),
                info=Composite(info, shape=(n, m)),
                shape=(n, m),
            )
            dim = self.vec.single_action_space(agents[0]).shape[0]
            act[group] = Composite(
                action=Bounded(-1.0, 1.0, shape=(n, m, dim), dtype=torch.float32, device=dev),
                shape=(n, m),
            )
            rew[group] = Composite(reward=Unbounded(shape=(n, m, 1), device=dev), shape=(n, m))
            done[group] = Composite(_flags((n, m, 1), dev), shape=(n, m))
        spaces = [self.vec.single_observation_space(a) for a in self.vec.possible_agents]
        s_low = torch.as_tensor(np.concatenate([sp.low for sp in spaces])).expand(n, -1)
        s_high = torch.as_tensor(np.concatenate([sp.high for sp in spaces])).expand(n, -1)
        obs["state"] = Bounded(s_low, s_high, shape=s_low.shape, dtype=torch.float32, device=dev)
        self.observation_spec = Composite(obs, shape=(n,))
        self.full_action_spec = Composite(act, shape=(n,))
        self.full_reward_spec = Composite(rew, shape=(n,))
        self.full_done_spec = Composite({**done, **_flags((n, 1), dev)}, shape=(n,))

    # ------------------------------------------------------------------ env
    def _set_seed(self, seed: int | None) -> None:
        self._seed = seed

    def _reset(self, tensordict: TensorDictBase | None = None, **kwargs: Any) -> TensorDictBase:
        mask = None if tensordict is None else tensordict.get("_reset", None)
        if mask is None or self.vec.needs_reset:
            obs, infos = self.vec.reset(seed=self._seed)
            self._seed = None
        else:
            want = mask.reshape(self.vec.num_envs).cpu().numpy().astype(bool)
            obs, infos = self.vec.reset_worlds(want & ~self._fresh)
        self._fresh[:] = False
        out = self._observation(obs, infos)
        zero = np.zeros(self.vec.num_envs, bool)
        out.update(self._flags_td(zero, zero))
        return out

    def _step(self, tensordict: TensorDictBase) -> TensorDictBase:
        actions = {}
        for group, agents in self.group_map.items():
            act = tensordict.get((group, "action"), None)
            if act is None:
                raise KeyError(
                    f"the tensordict has no ({group!r}, 'action') entry: every group "
                    f"{list(self.group_map)} needs its (N, n_{group}, act_dim) actions"
                )
            act = act.detach().cpu().numpy()
            for k, agent in enumerate(agents):
                actions[agent] = act[:, k]
        obs, rew, term, trunc, infos = self.vec.step(actions)
        first = self.vec.possible_agents[0]
        ended = term[first] | trunc[first]
        self._fresh = ended.copy()
        if ended.any():  # "next" holds the ended episode's last observation and infos
            obs = {a: np.where(ended[:, None], infos[a]["final_obs"], obs[a]) for a in obs}
            infos = {a: _final(infos[a], ended) for a in infos}
        out = self._observation(obs, infos)
        out.update(self._flags_td(term[first], trunc[first]))
        for group, agents in self.group_map.items():
            r = np.stack([rew[a] for a in agents], axis=1)[..., None]
            out.set((group, "reward"), torch.as_tensor(r, dtype=torch.float32, device=self.device))
        return out

    # ------------------------------------------------------------------ tensordicts
    def _observation(self, obs: dict, infos: dict) -> TensorDictBase:
        n, dev = self.vec.num_envs, self.device
        out = TensorDict({}, batch_size=(n,), device=dev)
        for group, agents in self.group_map.items():
            shape = (n, len(agents))
            info = {
                k: torch.as_tensor(np.stack([infos[a][k] for a in agents], 1).astype(np.float32))
                for k in INFO_KEYS
            }
            o = torch.as_tensor(np.stack([obs[a] for a in agents], axis=1))
            out[group] = TensorDict(
                {"observation": o, "info": TensorDict(info, batch_size=shape)},
                batch_size=shape,
                device=dev,
            )
        state = np.concatenate([obs[a] for a in self.vec.possible_agents], axis=1)
        out["state"] = torch.as_tensor(state, dtype=torch.float32, device=dev)
        return out

    def _flags_td(self, term: np.ndarray, trunc: np.ndarray) -> TensorDictBase:
        n, dev = self.vec.num_envs, self.device
        flags = {
            "terminated": torch.as_tensor(term, device=dev).reshape(n, 1),
            "truncated": torch.as_tensor(trunc, device=dev).reshape(n, 1),
        }
        flags["done"] = flags["terminated"] | flags["truncated"]
        out = TensorDict(dict(flags), batch_size=(n,), device=dev)
        for group, agents in self.group_map.items():
            m = len(agents)
            per_agent = {k: v[:, None, :].expand(n, m, 1).clone() for k, v in flags.items()}
            out[group] = TensorDict(per_agent, batch_size=(n, m), device=dev)
        return out

    def close(self, *, raise_if_closed: bool = True) -> None:
        self.vec.close()
        super().close(raise_if_closed=raise_if_closed)


_VECTOR_API = ("num_envs", "possible_agents", "reset", "reset_worlds", "step", "needs_reset")


def check_vector_env(vec: Any) -> None:
    """``TypeError`` unless ``vec`` offers the vector env API this env drives (a
    ``hetswarm_marl.vector_env`` or ``subproc_vector_env``)."""
    lacks = [name for name in _VECTOR_API if not hasattr(vec, name)]
    if lacks:
        raise TypeError(
            f"HetSwarmTorchRLEnv argument vec must be a hetswarm_marl.vector_env(...) or "
            f"subproc_vector_env(...), got {type(vec).__name__} (no {', '.join(lacks)})"
        )


def _flags(shape: tuple[int, ...], device: Any) -> dict[str, Categorical]:
    return {
        k: Categorical(2, shape=shape, dtype=torch.bool, device=device)
        for k in ("done", "terminated", "truncated")
    }


def _final(info: dict[str, Any], ended: np.ndarray) -> dict[str, np.ndarray]:
    """The step's infos with the ended worlds' rows from ``final_info``."""
    final = info["final_info"]
    out = {}
    for k in INFO_KEYS:
        mask = ended.reshape(-1, *([1] * (info[k].ndim - 1)))
        out[k] = np.where(mask, final[k], info[k])
    return out
