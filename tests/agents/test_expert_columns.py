"""The expert reads obstacle and teammate entries by name from the observation layout."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import hetswarm_marl
from agents.expert import make_expert_team
from agents.expert.columns import OBSTACLE_COLUMNS, TableColumns
from hetswarm_marl.envs.layout import ObsField, ObsLayout

TABLES = ("obstacles", "teammates")


def _reversed(layout: ObsLayout) -> ObsLayout:
    """``layout`` with the entries of every table field in reverse order."""
    fields = tuple(
        dataclasses.replace(f, columns=f.columns[::-1]) if f.name in TABLES else f
        for f in layout.fields
    )
    return ObsLayout(fields)


def _permute(obs: np.ndarray, old: ObsLayout, new: ObsLayout) -> np.ndarray:
    values = old.unpack(obs)
    values = {n: (v[..., ::-1] if n in TABLES else v) for n, v in values.items()}
    return new.pack(values)


class _Relaid:
    """An env seen through reversed table layouts (what ``make_expert_team`` reads)."""

    def __init__(self, env):
        self._env = env
        self.layouts = {a: _reversed(env.obs_layout(a)) for a in env.possible_agents}

    def __getattr__(self, name):
        return getattr(self._env, name)

    def obs_layout(self, agent):
        return self.layouts[agent]


@pytest.mark.parametrize("profile", ["paper", "default"])
def test_expert_acts_the_same_on_a_layout_with_reordered_entries(profile):
    env = hetswarm_marl.parallel_env(scenario="dynamic", n_drones=2, n_rovers=2)
    relaid = _Relaid(env)
    obs, _ = env.reset(seed=11)
    team = make_expert_team(env, profile)
    other = make_expert_team(relaid, profile)
    steps, changed = 0, False
    for _ in range(400):
        act = {a: team[a].predict(obs[a])[0] for a in env.agents}
        for a in env.agents:
            moved = _permute(obs[a], env.obs_layout(a), relaid.layouts[a])
            changed = changed or not np.array_equal(moved, obs[a])
            np.testing.assert_array_equal(other[a].predict(moved)[0], act[a], err_msg=a)
        obs, *_ = env.step(act)
        steps += 1
        if not env.agents:
            break
    env.close()
    assert steps >= 100 and changed


def test_a_layout_without_an_entry_the_expert_reads_is_refused():
    fields = (ObsField("obstacles", (4, 3), -1.0, 1.0, ("near_dx", "near_dy", "dist")),)
    with pytest.raises(ValueError, match=r"'obstacles' lacks entries \['vx'"):
        TableColumns.of(ObsLayout(fields), "obstacles", OBSTACLE_COLUMNS)


def test_a_layout_without_entry_names_is_refused():
    fields = (ObsField("obstacles", (4, 8), -1.0, 1.0),)
    with pytest.raises(ValueError, match="no entry names for 'obstacles'"):
        TableColumns.of(ObsLayout(fields), "obstacles", OBSTACLE_COLUMNS)


def test_entry_names_must_match_the_table_width():
    with pytest.raises(ValueError, match="'obstacles' has 8 entries per row but 3 names"):
        ObsLayout((ObsField("obstacles", (4, 8), -1.0, 1.0, ("a", "b", "c")),))
