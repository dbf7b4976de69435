"""A reset_worlds() or autoreset that fails never leaves the in-process vector env steppable
with wrong results: a bad option is refused before any world changes (every world goes on
exactly as it was), and a failure part-way leaves the env needing a reset() (step refuses)."""

from __future__ import annotations

import numpy as np
import pytest

import hetswarm_marl
from hetswarm_marl.scenarios import AgentSpec, ScenarioSpec

N = 2
KW = {"scenario": "dynamic"}  # moving obstacles: stale motion tables show in the observations

# passes the cheap option check (a ScenarioSpec), fails the reset's own validation
OUTSIDE = ScenarioSpec(
    name="goal-outside",
    drones=(AgentSpec(start=(1.0, 0.5), goal=(99.0, 0.5)),),
    rovers=(AgentSpec(start=(1.0, -1.0), goal=(9.0, -1.0)),),
    obstacles=(),
)


def _zeros(v) -> dict[str, np.ndarray]:
    return {a: np.zeros((N, *v.single_action_space(a).shape)) for a in v.possible_agents}


def _single_zeros(env) -> dict[str, np.ndarray]:
    return {a: np.zeros(env.action_space(a).shape) for a in env.agents}


def _assert_world_is(vec_obs, world: int, single_obs, where: str) -> None:
    for a in single_obs:
        assert vec_obs[a][world].tobytes() == single_obs[a].tobytes(), f"{where}: {a}"


def _assert_needs_reset_then_recovers(vec, kwargs: dict) -> None:
    """``step`` and ``reset_worlds`` refuse; ``reset()`` makes every world its single env."""
    assert vec.needs_reset
    with pytest.raises(RuntimeError, match=r"call reset\(\)"):
        vec.step(_zeros(vec))
    with pytest.raises(RuntimeError, match=r"call reset\(\)"):
        vec.reset_worlds(np.ones(N, bool))
    vec.reset(seed=5)
    for _ in range(2):
        obs = vec.step(_zeros(vec))[0]
    for i in range(N):
        single = hetswarm_marl.parallel_env(**kwargs)
        single.reset(seed=5 + i)
        for _ in range(2):
            s_obs = single.step(_single_zeros(single))[0]
        _assert_world_is(obs, i, s_obs, f"world {i} after the recovering reset")
        single.close()


def test_bad_option_in_reset_worlds_leaves_every_world_as_it_was():
    vec = hetswarm_marl.vector_env(num_envs=N, **KW)
    singles = [hetswarm_marl.parallel_env(**KW) for _ in range(N)]
    vec.reset(seed=0)
    for i, env in enumerate(singles):
        env.reset(seed=i)
    bad = [None, {"scenario": "bogus"}]
    with pytest.raises(ValueError, match=r"reset_worlds\(\) argument options \(world 1\).*bogus"):
        vec.reset_worlds(np.array([True, True]), options=bad)
    with pytest.raises(ValueError, match=r"options \(world 0\): expected a dict"):
        vec.reset_worlds(np.array([True, False]), options=["not a dict", None])
    assert not vec.needs_reset
    for t in range(30):  # no world was reset: each goes on with its episode, bit for bit
        obs = vec.step(_zeros(vec))[0]
        for i, env in enumerate(singles):
            s_obs = env.step(_single_zeros(env))[0]
            _assert_world_is(obs, i, s_obs, f"step {t}, world {i}")
    vec.close()
    for env in singles:
        env.close()


def test_reset_worlds_failing_part_way_needs_a_reset():
    vec = hetswarm_marl.vector_env(num_envs=N, **KW)
    vec.reset(seed=0)
    vec.step(_zeros(vec))
    with pytest.raises(ValueError, match="outside the arena") as err:
        vec.reset_worlds(np.array([True, True]), options=[None, {"scenario": OUTSIDE}])
    assert "needs reset()" in "".join(err.value.__notes__)
    _assert_needs_reset_then_recovers(vec, KW)
    vec.close()


@pytest.mark.parametrize("bad", [{"scenario": "bogus"}, {"scenario": OUTSIDE}, "raise"])
def test_failing_autoreset_options_need_a_reset(bad):
    def options(world: int):
        if world == 1:
            if bad == "raise":
                raise LookupError("no layout for world 1")
            return bad
        return None

    vec = hetswarm_marl.vector_env(num_envs=N, max_cycles=3, autoreset_options=options, **KW)
    vec.reset(seed=0)
    vec.step(_zeros(vec))
    vec.step(_zeros(vec))
    with pytest.raises((ValueError, LookupError)):  # both worlds end at this step
        vec.step(_zeros(vec))
    _assert_needs_reset_then_recovers(vec, {**KW, "max_cycles": 3})
    vec.close()
