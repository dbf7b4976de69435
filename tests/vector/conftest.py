"""Fixtures of the vector env tests: a scenario with every geometry and motion kind, and a
rollout comparing each world of a vector env with its own single env."""

from __future__ import annotations

import numpy as np
import pytest

import hetswarm_marl
from hetswarm_marl.scenarios import AgentSpec, ObstacleSpec, ScenarioSpec
from hetswarm_marl.sim.motion import Motion


@pytest.fixture
def mixed_scenario() -> ScenarioSpec:
    """Boxes and cylinders, tall and low, static and linear / circular / waypoint motions
    (with a zero-length linear segment), close to the starts so contacts happen early."""

    def tall(x, y, **kw):
        return ObstacleSpec(kind="tall", position=(x, y), **kw)

    return ScenarioSpec(
        name="mixed",
        drones=(AgentSpec(start=(1.0, 0.5), goal=(9.0, 0.5)),),
        rovers=(AgentSpec(start=(1.0, -1.0), goal=(9.0, -1.0)),),
        obstacles=(
            tall(2.2, 0.5, shape="box", half_extents=(0.2, 0.5)),
            ObstacleSpec(kind="low", position=(2.0, -1.0), shape="box", half_extents=(0.3, 0.2)),
            ObstacleSpec(kind="low", position=(3.0, -2.0), radius=0.25),
            tall(4.0, 1.5, radius=0.3, motion=Motion("circular", 0.8, 0.3, ((4.0, 1.0),), 0.5)),
            tall(
                5.0,
                -1.5,
                radius=0.2,
                motion=Motion("waypoints", 0.9, 1.0, ((4.5, -2.0), (5.5, -2.0), (5.0, -0.5))),
            ),
            tall(6.0, 2.0, radius=0.2, motion=Motion("linear", 1.2, 0.0, ((6.0, 1.0), (6.0, 2.5)))),
            tall(7.0, 2.0, radius=0.2, motion=Motion("linear", 0.5, 0.0, ((7.0, 2.0), (7.0, 2.0)))),
            ObstacleSpec(
                kind="low",
                position=(7.5, -2.0),
                shape="box",
                half_extents=(0.2, 0.2),
                motion=Motion("linear", 0.6, 2.0, ((7.5, -2.5), (8.0, -1.0))),
            ),
        ),
        time_limit_s=20.0,
    )


def random_batch(vec, rng: np.random.Generator, forward: float = 0.0) -> dict[str, np.ndarray]:
    """Random actions (a little beyond the bounds, to exercise clipping) for every world;
    ``forward`` is added to each agent's first component (velocity mode: ahead, +x)."""
    n = vec.num_envs
    out = {}
    for a in vec.possible_agents:
        act = rng.uniform(-1.1, 1.1, (n, *vec.single_action_space(a).shape))
        act[:, 0] += forward
        out[a] = act.astype(np.float32)
    return out


def _bits(x) -> bytes:
    return np.asarray(x, np.float64).tobytes()


def _same_infos(batched: dict, world: int, single: dict, where: str) -> None:
    for key in hetswarm_marl.INFO_KEYS:
        assert _bits(batched[key][world]) == _bits(single[key]), f"{where}: info {key!r}"


def _same_step(vec_out, world: int, single_out, where: str) -> bool:
    """Assert world ``world`` of a vector step equals a single-env step; True if it ended."""
    obs, rew, term, trunc, infos = vec_out
    s_obs, s_rew, s_term, s_trunc, s_infos = single_out
    agents = list(obs)
    ended = bool(term[agents[0]][world] or trunc[agents[0]][world])
    for a in agents:
        last = infos[a]["final_obs"][world] if ended else obs[a][world]
        assert last.tobytes() == s_obs[a].tobytes(), f"{where}: observation of {a}"
        assert _bits(rew[a][world]) == _bits(s_rew[a]), f"{where}: reward of {a}"
        assert (bool(term[a][world]), bool(trunc[a][world])) == (s_term[a], s_trunc[a]), where
        _same_infos(infos[a]["final_info"] if ended else infos[a], world, s_infos[a], where)
    return ended


@pytest.fixture
def compare_rollout():
    """``run(kwargs, n_worlds, steps, seed, forward, idle)``: step a vector env and one single
    env per world (reset with ``seed + i``) under the same random actions and assert that
    every world is bit-identical to its env, across autoresets (the single env continues with
    ``reset()``). With ``idle`` > 0 each world sits out a step with that probability
    (``step(..., active=mask)``): its env is not stepped and its rows must repeat. Returns the
    number of episode ends seen."""

    def run(
        kwargs: dict,
        n_worlds: int,
        steps: int,
        seed: int = 3,
        forward: float = 0.0,
        idle: float = 0.0,
    ) -> int:
        vec = hetswarm_marl.vector_env(num_envs=n_worlds, **kwargs)
        singles = [hetswarm_marl.parallel_env(**kwargs) for _ in range(n_worlds)]
        try:
            obs, infos = vec.reset(seed=seed)
            for i, env in enumerate(singles):
                s_obs, s_infos = env.reset(seed=seed + i)
                for a in vec.possible_agents:
                    assert obs[a][i].tobytes() == s_obs[a].tobytes(), f"reset obs of {a}"
                    _same_infos(infos[a], i, s_infos[a], "reset")
            rng = np.random.default_rng(seed)
            ends = 0
            for t in range(steps):
                acts = random_batch(vec, rng, forward)
                active = rng.random(n_worlds) >= idle
                out = vec.step(acts, active=active if idle else None)
                for i, env in enumerate(singles):
                    if not active[i]:
                        _held(out, obs, i, f"step {t}, idle world {i}")
                        continue
                    single = env.step({a: acts[a][i] for a in env.agents})
                    if _same_step(out, i, single, f"step {t}, world {i}"):
                        ends += 1
                        s_obs, s_infos = env.reset()
                        for a in vec.possible_agents:
                            assert out[0][a][i].tobytes() == s_obs[a].tobytes(), "autoreset obs"
                            _same_infos(out[4][a], i, s_infos[a], f"autoreset, step {t}")
                obs = out[0]
            return ends
        finally:
            vec.close()
            for env in singles:
                env.close()

    return run


def _held(vec_out, last_obs, world: int, where: str) -> None:
    obs, rew, term, trunc, _ = vec_out
    for a in obs:
        assert obs[a][world].tobytes() == last_obs[a][world].tobytes(), where
        assert rew[a][world] == 0.0 and not term[a][world] and not trunc[a][world], where
