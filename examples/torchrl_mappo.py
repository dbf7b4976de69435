"""TorchRL: hetswarm_v0 as a batched TorchRL env, heterogeneous groups, multi-agent PPO.

TorchRL groups agents by name, so the drones form a group ``drone`` (observation 81, action 3
with one drone) and the rovers a group ``rover`` (observation 86, action 2); each group has its
own policy (shared by the group's agents) and its own critic: by default a centralised critic
on the env's global ``state`` (MAPPO), with ``--ippo`` one on each agent's observation. The
script checks the specs (``check_env_specs``), collects ``--frames`` frames in batches of
``--frames-per-batch`` and runs PPO epochs on each batch (GAE per group, group rewards).

Two ways in, with the same groups, keys and specs:
- default: ``--num-envs N`` (4) batched worlds, ``hetswarm_marl.vector_env`` behind our
  ``HetSwarmTorchRLEnv`` (an ``EnvBase`` with ``batch_size=[N]``); an ended world restarts on
  its own and the collector sees its last step under ``"next"``;
- ``--pettingzoo``: one world, the raw ParallelEnv straight into TorchRL's own
  ``PettingZooWrapper`` (``return_state=True``).
The env's infos are numbers with fixed keys, so they become ``(group, "info", key)`` entries
(``termination_reason`` and ``collided_with`` are codes:
``hetswarm_marl.termination_reason_name`` decodes them). ``--frames-per-batch`` counts frames
over all worlds (a multiple of ``--num-envs``).

    .venv/bin/python examples/torchrl_mappo.py --frames 256 --frames-per-batch 128
    .venv/bin/python examples/torchrl_mappo.py --frames 2_000_000 --frames-per-batch 6400 \
        --num-envs 16 --time-limit 60  # a real run
"""

from __future__ import annotations

import argparse
import inspect
import math
import time

import torch
from tensordict.nn import TensorDictModule, TensorDictSequential
from tensordict.nn.distributions import NormalParamExtractor
from torch import nn
from torchrl.data.replay_buffers import ReplayBuffer
from torchrl.data.replay_buffers.samplers import SamplerWithoutReplacement
from torchrl.data.replay_buffers.storages import LazyTensorStorage
from torchrl.envs.libs.pettingzoo import PettingZooWrapper
from torchrl.envs.utils import check_env_specs
from torchrl.modules import MultiAgentMLP, ProbabilisticActor, TanhNormal
from torchrl.objectives import ClipPPOLoss, ValueEstimators

try:  # torchrl >= 0.12
    from torchrl.collectors import Collector
except ImportError:  # pragma: no cover - older torchrl
    from torchrl.collectors import SyncDataCollector as Collector

from marl_common import make_parallel_env, make_vector_env

from hetswarm_marl.envs.vector.torchrl_env import HetSwarmTorchRLEnv


def make_env(scenario: str = "dynamic", time_limit_s: float | None = 2.0, seed: int = 0, **kw):
    """One world through ``PettingZooWrapper``: a group per agent type, the state as ``state``."""
    base = make_parallel_env(scenario, time_limit_s, **kw)
    # parallel env: the wrapper resets the whole team when any agent is done (done_on_any)
    return PettingZooWrapper(env=base, return_state=True, seed=seed)


def make_batched_env(
    num_envs: int,
    scenario: str = "dynamic",
    time_limit_s: float | None = 2.0,
    seed: int = 0,
    **kw,
) -> HetSwarmTorchRLEnv:
    """``num_envs`` batched worlds as one TorchRL env (``batch_size=[num_envs]``), with the
    same groups and keys as ``make_env``; world i starts from seed ``seed + i``."""
    env = HetSwarmTorchRLEnv(make_vector_env(num_envs, scenario, time_limit_s, **kw))
    env.set_seed(seed)
    return env


class StateCritic(nn.Module):
    """V(state), the same value for each of a group's ``n_agents`` agents."""

    def __init__(self, state_dim: int, n_agents: int, hidden: int):
        super().__init__()
        self.n_agents = n_agents
        self.mlp = nn.Sequential(
            nn.Linear(state_dim, hidden),
            nn.Tanh(),
            nn.Linear(hidden, hidden),
            nn.Tanh(),
            nn.Linear(hidden, 1),
        )

    def forward(self, state: torch.Tensor) -> torch.Tensor:
        v = self.mlp(state).unsqueeze(-2)
        return v.expand(*v.shape[:-2], self.n_agents, 1)


def build_group_modules(env, group: str, centralised_critic: bool, hidden: int = 64):
    """Policy (TanhNormal over the group's action box) and critic for one agent group."""
    n_agents = len(env.group_map[group])
    obs_dim = env.observation_spec[group, "observation"].shape[-1]
    act_spec = env.full_action_spec[group, "action"]
    act_dim = act_spec.shape[-1]
    # one agent group's bounds (n_agents, act_dim): a batched env's spec adds a world axis
    low = act_spec.space.low.reshape(-1, n_agents, act_dim)[0]
    high = act_spec.space.high.reshape(-1, n_agents, act_dim)[0]
    policy_net = nn.Sequential(
        MultiAgentMLP(
            n_agent_inputs=obs_dim,
            n_agent_outputs=2 * act_dim,
            n_agents=n_agents,
            centralized=False,
            share_params=True,
            depth=2,
            num_cells=hidden,
            activation_class=nn.Tanh,
        ),
        NormalParamExtractor(),
    )
    policy_module = TensorDictModule(
        policy_net, in_keys=[(group, "observation")], out_keys=[(group, "loc"), (group, "scale")]
    )
    policy = ProbabilisticActor(
        module=policy_module,
        spec=act_spec,
        in_keys=[(group, "loc"), (group, "scale")],
        out_keys=[(group, "action")],
        distribution_class=TanhNormal,
        distribution_kwargs={"low": low, "high": high},
        return_log_prob=True,
        log_prob_key=(group, "action_log_prob"),
    )
    if centralised_critic:  # MAPPO: every agent's value from the global state
        critic = TensorDictModule(
            StateCritic(env.observation_spec["state"].shape[-1], n_agents, hidden),
            in_keys=["state"],
            out_keys=[(group, "state_value")],
        )
    else:  # IPPO: each agent's value from its own observation
        critic_net = MultiAgentMLP(
            n_agent_inputs=obs_dim,
            n_agent_outputs=1,
            n_agents=n_agents,
            centralized=False,
            share_params=True,
            depth=2,
            num_cells=hidden,
            activation_class=nn.Tanh,
        )
        critic = TensorDictModule(
            critic_net, in_keys=[(group, "observation")], out_keys=[(group, "state_value")]
        )
    return policy, critic


def run(args) -> dict[str, float]:
    torch.manual_seed(args.seed)
    t0 = time.perf_counter()
    if args.pettingzoo:
        env = make_env(args.scenario, args.time_limit, seed=args.seed)
    else:
        if args.num_envs < 1 or args.frames_per_batch % args.num_envs:
            raise SystemExit(
                f"--frames-per-batch ({args.frames_per_batch}) must be a multiple of "
                f"--num-envs ({args.num_envs} >= 1)"
            )
        env = make_batched_env(args.num_envs, args.scenario, args.time_limit, seed=args.seed)
    check_env_specs(env)
    groups = list(env.group_map)
    print(f"groups: {env.group_map}")
    for g in groups:
        print(
            f"  {g}: observation {tuple(env.observation_spec[g, 'observation'].shape)}, "
            f"action {tuple(env.full_action_spec[g, 'action'].shape)}"
        )
    policies, critics, losses, optims = {}, {}, {}, {}
    for g in groups:
        policies[g], critics[g] = build_group_modules(env, g, centralised_critic=not args.ippo)
        loss = ClipPPOLoss(
            actor_network=policies[g],
            critic_network=critics[g],
            clip_epsilon=0.2,
            entropy_coeff=1e-3,
            normalize_advantage=False,
        )
        loss.set_keys(
            reward=(g, "reward"),
            action=(g, "action"),
            sample_log_prob=(g, "action_log_prob"),
            value=(g, "state_value"),
            done=(g, "done"),
            terminated=(g, "terminated"),
        )
        loss.make_value_estimator(ValueEstimators.GAE, gamma=0.99, lmbda=0.95)
        losses[g] = loss
        optims[g] = torch.optim.Adam(loss.parameters(), lr=args.lr)
    team_policy = TensorDictSequential(*policies.values())
    extra = {}
    if "auto_register_policy_transforms" in inspect.signature(Collector.__init__).parameters:
        extra["auto_register_policy_transforms"] = False  # the policy is stateless
    collector = Collector(
        env,
        team_policy,
        frames_per_batch=args.frames_per_batch,
        total_frames=args.frames,
        device="cpu",
        **extra,
    )
    stats: dict[str, float] = {}
    frames = updates = 0
    for batch in collector:
        frames += batch.numel()
        for g in groups:
            with torch.no_grad():
                losses[g].value_estimator(
                    batch,
                    params=losses[g].critic_network_params,
                    target_params=losses[g].target_critic_network_params,
                )
            buffer = ReplayBuffer(
                storage=LazyTensorStorage(batch.numel()),
                sampler=SamplerWithoutReplacement(),
                batch_size=args.minibatch,
            )
            buffer.extend(batch.reshape(-1))
            for _ in range(args.epochs):
                for _ in range(max(1, batch.numel() // args.minibatch)):
                    sample = buffer.sample()
                    out = losses[g](sample)
                    total = out["loss_objective"] + out["loss_critic"] + out["loss_entropy"]
                    optims[g].zero_grad()
                    total.backward()
                    nn.utils.clip_grad_norm_(losses[g].parameters(), 1.0)
                    optims[g].step()
                    updates += 1
            stats[f"{g}_reward_mean"] = float(batch["next", g, "reward"].mean())
            stats[f"{g}_loss"] = float(total.detach())
        collector.update_policy_weights_()
        print(f"frames {frames}: " + ", ".join(f"{k} {v:.4f}" for k, v in stats.items()))
    collector.shutdown()
    env.close()
    stats.update(frames=frames, updates=updates, seconds=time.perf_counter() - t0)
    print(f"done: {frames} frames, {updates} updates in {stats['seconds']:.1f} s")
    return stats


def _int_in(lo: int, hi: int):
    """An argparse type: an integer in [lo, hi]."""

    def check(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
        if not lo <= value <= hi:
            raise argparse.ArgumentTypeError(f"must be in [{lo}, {hi}], got {value}")
        return value

    return check


def _learning_rate(text: str) -> float:
    """An argparse type: a finite float in (0, 1]."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not (math.isfinite(value) and 0.0 < value <= 1.0):
        raise argparse.ArgumentTypeError(f"must be finite in (0, 1], got {text}")
    return value


def parse_args(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument(
        "--frames",
        "--budget",
        type=_int_in(1, 10**12),
        default=256,
        dest="frames",
        help="total environment frames (team steps)",
    )
    p.add_argument("--frames-per-batch", type=_int_in(1, 10**7), default=128)
    p.add_argument("--minibatch", type=_int_in(1, 10**7), default=64)
    p.add_argument("--epochs", type=_int_in(1, 10**4), default=2)
    p.add_argument("--lr", type=_learning_rate, default=3e-4)
    p.add_argument("--scenario", default="dynamic", help="scenario family")
    p.add_argument("--time-limit", type=float, default=2.0, help="episode time limit (s)")
    p.add_argument("--ippo", action="store_true", help="decentralised critics (IPPO)")
    p.add_argument(
        "--num-envs", type=_int_in(1, 4096), default=4, help="batched worlds (vector env)"
    )
    p.add_argument(
        "--pettingzoo", action="store_true", help="one world through TorchRL's PettingZooWrapper"
    )
    p.add_argument("--seed", type=int, default=0)
    args = p.parse_args(argv)
    if not args.pettingzoo and args.frames_per_batch % args.num_envs:
        p.error(
            f"--frames-per-batch ({args.frames_per_batch}) must be a multiple of "
            f"--num-envs ({args.num_envs})"
        )
    return args


def main(argv=None) -> dict[str, float]:
    return run(parse_args(argv))


if __name__ == "__main__":
    main()
