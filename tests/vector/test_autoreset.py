"""SAME_STEP autoreset: an ended world restarts in the same step; the ended episode's last
observation and infos come in ``final_obs`` / ``final_info``."""

from __future__ import annotations

import numpy as np

import hetswarm_marl


def _crash(vec) -> dict[str, np.ndarray]:
    """Low-level actions that stop world 0's rotors (it falls: ground collision), hover
    elsewhere."""
    acts = {a: np.zeros((vec.num_envs, *vec.single_action_space(a).shape)) for a in vec.agents}
    acts["drone_0"][0] = -1.0
    return acts


def test_final_observation_and_reset_rows():
    vec = hetswarm_marl.vector_env(num_envs=2, action_mode="low_level")
    single = hetswarm_marl.parallel_env(action_mode="low_level")
    obs, _ = vec.reset(seed=21)
    single.reset(seed=21)
    for step in range(200):
        acts = _crash(vec)
        obs, rew, term, trunc, infos = vec.step(acts)
        s_obs, s_rew, s_term, _, s_infos = single.step({a: acts[a][0] for a in single.agents})
        if term["drone_0"][0]:
            ended_at = step
            break
        assert "final_obs" not in infos["drone_0"]
    else:
        raise AssertionError("world 0 never ended")
    assert ended_at > 5 and not term["drone_0"][1]
    for a in vec.possible_agents:
        info = infos[a]
        assert info["_final_obs"].tolist() == info["_final_info"].tolist() == [True, False]
        assert np.array_equal(info["final_obs"][0], s_obs[a])
        assert info["final_info"]["termination_reason"][0] == 2  # collision
        assert rew[a][0] == s_rew[a] and term[a][0] and s_term[a]
        # the row now holds the next episode's start, as a reset() without seed gives it
        assert info["termination_reason"][0] == 0 and info["t"][0] == 0.0
    assert hetswarm_marl.collision_kind_name(infos["drone_0"]["final_info"]["collided_with"][0])
    r_obs, r_infos = single.reset()
    for a in vec.possible_agents:
        assert np.array_equal(obs[a][0], r_obs[a])
        assert infos[a]["position"][0].tolist() == r_infos[a]["position"].tolist()
    # world 1 went on untouched
    assert infos["drone_0"]["t"][1] > 0.0
    vec.close()
    single.close()


def test_autoreset_options_choose_the_next_layout():
    seen = []

    def options(world: int) -> dict:
        seen.append(world)
        return {"scenario": "paper-static-a"}

    vec = hetswarm_marl.vector_env(
        num_envs=2, action_mode="low_level", max_cycles=3, autoreset_options=options
    )
    vec.reset(seed=0)
    for _ in range(3):
        vec.step(_crash(vec))
    assert sorted(seen) == [0, 1]
    assert all(e.scenario.name == "paper-static-a" for e in vec.envs)
    vec.close()
