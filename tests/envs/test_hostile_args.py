"""Hostile env arguments: every bad value is a ``ValueError`` naming the argument or field.

The numeric fields are enumerated from the config dataclasses, so a new field that the generic
check does not cover makes these tests fail.
"""

from __future__ import annotations

import dataclasses
import math
import typing
from typing import Any

import numpy as np
import pytest

import hetswarm_marl
from hetswarm_marl.config import (
    EnvConfig,
    ObservationConfig,
    QuadrotorParams,
    RewardConfig,
    RoverParams,
    SimConfig,
)

PARTS = {
    "sim": SimConfig,
    "obs": ObservationConfig,
    "reward": RewardConfig,
    "drone": QuadrotorParams,
    "rover": RoverParams,
}
MAX_MESSAGE_CHARS = 600


def _plain_type(tp: Any) -> tuple[Any, bool]:
    args = typing.get_args(tp)
    if type(None) in args:
        return [a for a in args if a is not type(None)][0], True
    return tp, False


def _numeric_fields(cls: type) -> list[tuple[str, Any, bool]]:
    """(name, type, optional) of every int, float or tuple-of-numbers field of ``cls``."""
    out = []
    hints = typing.get_type_hints(cls)
    for f in dataclasses.fields(cls):
        tp, optional = _plain_type(hints[f.name])
        is_tuple = typing.get_origin(tp) is tuple and all(
            a in (int, float) for a in typing.get_args(tp) if a is not Ellipsis
        )
        if tp in (int, float) or is_tuple:
            out.append((f.name, tp, optional))
    return out


PART_FIELDS = [
    (part, name, tp, optional)
    for part, cls in PARTS.items()
    for name, tp, optional in _numeric_fields(cls)
]
TOP_FIELDS = _numeric_fields(EnvConfig)

BAD = {
    "nan": math.nan,
    "inf": math.inf,
    "-inf": -math.inf,
    "huge": 1e300,
    "-huge": -1e300,
    "string": "1.0",
    "bool": True,
    "null": None,
    "list": [1.0],
    "dict": {"v": 1},
}


def _alias_bomb(levels: int = 9) -> str:
    """~700 bytes of YAML that expand to 9**levels strings."""
    rows = ["&l0 [" + ", ".join(["lol"] * 9) + "]"]
    for k in range(1, levels):
        rows.append(f"&l{k} [" + ", ".join([f"*l{k - 1}"] * 9) + "]")
    return "[" + ", ".join(rows) + "]"


def _expect(call, field: str) -> None:
    with pytest.raises(ValueError) as err:
        call()
    msg = str(err.value)
    assert field in msg, msg
    assert len(msg) <= MAX_MESSAGE_CHARS, msg[:200]


def test_the_field_lists_are_complete():
    assert {p for p, *_ in PART_FIELDS} == set(PARTS)
    assert {"n_drones", "n_rovers", "max_cycles", "link_break_m"} <= {n for n, *_ in TOP_FIELDS}


@pytest.mark.parametrize("kind", sorted(BAD))
@pytest.mark.parametrize(
    "part,name,tp,optional", PART_FIELDS, ids=[f"{p}.{n}" for p, n, *_ in PART_FIELDS]
)
def test_bad_number_in_any_part_field(part, name, tp, optional, kind):
    if kind == "null" and optional:
        pytest.skip("null is valid for an optional field")
    value = BAD[kind]
    if kind == "list" and typing.get_origin(tp) is tuple:
        value = [1.0] * 7  # a list of the wrong length
    _expect(lambda: EnvConfig.from_kwargs(**{part: {name: value}}), f"{part}.{name}")


@pytest.mark.parametrize("kind", ["nan", "inf", "huge", "string", "bool", "null"])
@pytest.mark.parametrize(
    "part,name,tp",
    [(p, n, t) for p, n, t, _ in PART_FIELDS if typing.get_origin(t) is tuple],
    ids=[f"{p}.{n}" for p, n, t, _ in PART_FIELDS if typing.get_origin(t) is tuple],
)
def test_bad_element_in_a_tuple_field(part, name, tp, kind):
    default = getattr(PARTS[part](), name)
    value = [BAD[kind], *default[1:]]
    _expect(lambda: EnvConfig.from_kwargs(**{part: {name: value}}), f"{part}.{name}")


@pytest.mark.parametrize("kind", sorted(BAD))
@pytest.mark.parametrize("name,tp,optional", TOP_FIELDS, ids=[n for n, *_ in TOP_FIELDS])
def test_bad_number_in_any_env_argument(name, tp, optional, kind):
    if kind == "null" and optional:
        pytest.skip("null is valid for an optional field")
    _expect(lambda: hetswarm_marl.parallel_env(**{name: BAD[kind]}), name)


@pytest.mark.parametrize(
    "kwargs,field",
    [
        ({"n_drones": True}, "n_drones"),
        ({"n_drones": 2.0}, "n_drones"),
        ({"max_cycles": 1.5}, "max_cycles"),
        ({"max_cycles": 10**30}, "max_cycles"),
        ({"reward": {"progress": "fast"}}, "reward.progress"),
        ({"reward": {"goal": math.nan}}, "reward.goal"),
        ({"reward": {"link_slack_m": -1.0}}, "reward.link_slack_m"),
        ({"sim": {"sim_hz": 10**9, "ctrl_hz": 10**9}}, "sim.sim_hz"),
        ({"sim": {"cone_friction": "yes"}}, "sim.cone_friction"),
        ({"sim": {"obstacle_update": ["control"]}}, "sim.obstacle_update"),
        ({"sim": 5}, "sim"),
        ({"obs": {"max_obstacle_speed": 0.0}}, "obs.max_obstacle_speed"),
        ({"obs": {"k_obstacles": 10**6}}, "obs.k_obstacles"),
        ({"reward": {1: 2.0}}, "reward"),
        ({"action_mode": 3}, "action_mode"),
        ({"action_mode": {"a": 1}}, "action_mode"),
        ({"render_mode": 1}, "render_mode"),
        ({"scenario": 123}, "scenario"),
        ({"scenario": None}, "scenario"),
        ({"scenario": ["static"]}, "scenario"),
        ({"scenario": "x" * 100_000}, "scenario"),
        ({"scenario": "bad\0name.yaml"}, "scenario"),
    ],
)
def test_other_bad_env_arguments(kwargs, field):
    _expect(lambda: hetswarm_marl.parallel_env(**kwargs), field)


def test_numpy_numbers_are_fine():
    cfg = EnvConfig.from_kwargs(n_drones=np.int64(2), reward={"goal": np.float32(5.0)})
    assert cfg.n_drones == 2 and cfg.reward.goal == 5.0


# ---------------------------------------------------------------- EnvConfig.from_file
@pytest.mark.parametrize(
    "text,field",
    [
        ("n_drones: true\n", "n_drones"),
        ("max_cycles: 1.5\n", "max_cycles"),
        ("reward: {progress: .nan}\n", "reward.progress"),
        ("reward: {time: '-0.1'}\n", "reward.time"),
        ("n_rovers: " + "1" * 5000 + "\n", "n_rovers"),
        ("scenario: " + "[" * 5000 + "]" * 5000 + "\n", None),
        ("reward: {progress: " + _alias_bomb() + "}\n", "reward.progress"),
        ("- a list\n", None),
    ],
    ids=["bool", "float-int", "nan", "string", "digits", "deep", "bomb", "list"],
)
def test_env_config_files(tmp_path, text, field):
    path = tmp_path / "env.yaml"
    path.write_text(text)
    with pytest.raises(ValueError) as err:
        EnvConfig.from_file(path)
    msg = str(err.value)
    assert str(path) in msg and (field is None or field in msg), msg
    assert len(msg) <= MAX_MESSAGE_CHARS + len(str(path))


def test_env_config_file_not_utf8(tmp_path):
    path = tmp_path / "env.yaml"
    path.write_bytes("scenario: caf\xe9\n".encode("latin-1"))
    with pytest.raises(ValueError, match="UTF-8"):
        EnvConfig.from_file(path)


# ---------------------------------------------------------------- reset arguments


ZERO = {"drone_0": np.zeros(3), "rover_0": np.zeros(2)}


@pytest.mark.parametrize(
    "kwargs,field",
    [
        ({"seed": -1}, "seed"),
        ({"seed": 1.5}, "seed"),
        ({"seed": "0"}, "seed"),
        ({"seed": True}, "seed"),
        ({"seed": 2**200}, "seed"),
        ({"seed": [1, 2]}, "seed"),
        ({"options": {"scenario": 123}}, "options['scenario']"),
        ({"options": {"scenario": ["static"]}}, "options['scenario']"),
        ({"options": {"scenario": "no-such-scenario"}}, "options['scenario']"),
        ({"options": "static"}, "options"),
    ],
)
def test_bad_reset_arguments_leave_the_env_unsteppable(env, kwargs, field):
    env.step(ZERO)
    _expect(lambda: env.reset(**kwargs), field)
    with pytest.raises(RuntimeError, match="reset"):
        env.step(ZERO)
    env.reset(seed=0)  # a good reset recovers
    env.step(ZERO)


@pytest.mark.parametrize("options", [{"scenarios": "static"}, {3: "static"}])
def test_unknown_reset_options_are_named_in_a_warning(env, options):
    """A warning, not an error: PettingZoo's own API tests reset with ``{"options": 1}``."""
    key = str(next(iter(options)))
    with pytest.warns(UserWarning, match=f"options.*{key}.*ignored"):
        env.reset(seed=0, options=options)
    env.step(ZERO)


def test_a_failing_scenario_in_options_leaves_the_env_unsteppable(env, open_field):
    bad = dataclasses.replace(open_field, time_limit_s=math.inf)
    _expect(lambda: env.reset(seed=0, options={"scenario": bad}), "time_limit_s")
    with pytest.raises(RuntimeError, match="reset"):
        env.step(ZERO)


def test_numpy_seed_is_fine(env):
    env.reset(seed=np.int64(3))
    env.reset(seed=0, options={"scenario": None})  # None means the env's own scenario
    env.step(ZERO)
