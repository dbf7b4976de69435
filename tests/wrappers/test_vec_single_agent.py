"""SingleAgentVecEnv.step_async: the learner's actions must be (num_envs, *action shape)
numbers; anything else is refused with an error naming the shapes (never broadcast), and the
env stays usable."""

from __future__ import annotations

import re

import numpy as np
import pytest

import hetswarm_marl
from hetswarm_marl.wrappers.vec_single_agent import SingleAgentVecEnv

N = 2


class _Still:
    """A batched partner that sends zeros."""

    def __init__(self, dim: int):
        self.dim = dim

    def predict(self, observation, state=None, episode_start=None, deterministic=True, rows=None):
        return np.zeros((len(observation), self.dim), np.float32), None

    def reset(self, rows=None) -> None:
        pass


@pytest.fixture(scope="module")
def vec():
    venv = hetswarm_marl.vector_env(num_envs=N, scenario="static")
    v = SingleAgentVecEnv(venv, "rover_0", {"drone_0": _Still(3)})
    v.seed(0)
    v.reset()
    yield v
    v.close()


def _step(v, actions):
    v.step_async(actions)
    return v.step_wait()


@pytest.mark.parametrize(
    "actions",
    [
        np.array([[0.5], [0.2]]),  # (N, 1): one value would go to both rover channels
        np.array([0.5, 0.2]),  # (N,): every world would get this row
        np.array([0.5, -0.5, 0.2, 0.1]),  # the right number of values, flat
        np.zeros((N, 3)),
        np.zeros((N + 1, 2)),
        np.zeros((1, 2)),
        0.3,
    ],
    ids=["N-1", "N", "flat", "N-3", "N+1-2", "1-2", "scalar"],
)
def test_wrongly_shaped_actions_are_refused_not_broadcast(vec, actions):
    given = np.shape(actions)
    with pytest.raises(ValueError, match=rf"shape \({N}, 2\).*got shape {re.escape(str(given))}"):
        vec.step_async(actions)
    # nothing was queued: the env still steps with well-shaped actions
    with pytest.raises(RuntimeError, match="step_async"):
        vec.step_wait()
    obs, rew, done, infos = _step(vec, np.full((N, 2), 0.1, np.float32))
    assert obs.shape == (N, *vec.observation_space.shape)
    assert [i["env_steps"] for i in infos] == [1] * N


@pytest.mark.parametrize("actions", [np.array([["a", "b"], ["c", "d"]]), [[0.1, None], [0, 0]]])
def test_non_numeric_actions_are_refused(vec, actions):
    with pytest.raises(TypeError, match="numeric"):
        vec.step_async(actions)


def test_nan_actions_are_refused_naming_the_world(vec):
    bad = np.zeros((N, 2), np.float32)
    bad[1, 0] = np.nan
    with pytest.raises(ValueError, match=r"'rover_0'.*NaN or inf.*world\(s\) \[1\]"):
        vec.step_async(bad)
    assert _step(vec, np.zeros((N, 2)))[0].shape[0] == N


def test_lists_and_ints_of_the_right_shape_are_actions(vec):
    a = _step(vec, [[1, 0], [0, 1]])
    b = _step(vec, np.array([[1.0, 0.0], [0.0, 1.0]], np.float32))
    assert a[0].shape == b[0].shape == (N, *vec.observation_space.shape)


def test_partners_and_action_repeat_are_checked():
    venv = hetswarm_marl.vector_env(num_envs=N, scenario="static")
    with pytest.raises(TypeError, match="partners must be a mapping.*got list"):
        SingleAgentVecEnv(venv, "rover_0", ["drone_0"])  # its names sort like the agents
    with pytest.raises(TypeError, match=r"partner of 'drone_0' \(str\) has no callable"):
        SingleAgentVecEnv(venv, "rover_0", {"drone_0": "expert"})
    with pytest.raises(ValueError, match="action repeat must be an integer >= 1, got nan"):
        SingleAgentVecEnv(venv, "rover_0", {"drone_0": _Still(3)}, action_repeat=float("nan"))
    venv.close()
