"""Hostile scenario files and generator arguments: every bad value is a short ``ValueError``
naming the file and the field, raised fast and with bounded memory.

The numeric and string fields are enumerated from the scenario dataclasses themselves, so a new
field that the loader or ``validate_scenario`` does not check makes these tests fail.
"""

from __future__ import annotations

import copy
import dataclasses
import json
import math
import os
import re
import tracemalloc
import typing
from pathlib import Path
from typing import Any

import pytest
import yaml

import hetswarm_marl
from hetswarm_marl.scenarios import (
    AgentSpec,
    Arena,
    GeneratorConfig,
    ObstacleSpec,
    ScenarioSpec,
    get_suite,
    load_scenario,
    loader,
    scenario_from_dict,
    validate_scenario,
)
from hetswarm_marl.sim.motion import Motion

MAX_MESSAGE_CHARS = 600
"""No error message may carry an unbounded value."""

FULL: dict[str, Any] = {
    "name": "hostile-base",
    "family": "custom",
    "arena": {"x_min": 0.0, "x_max": 10.0, "y_min": -3.0, "y_max": 3.0, "z_max": 3.0},
    "flight_height_m": 1.0,
    "time_limit_s": 60.0,
    "goal_tolerance_m": 0.3,
    "speed_ratio": 0.5,
    "drones": [{"start": [0.5, 0.0], "goal": [9.5, 0.0], "start_yaw": 0.0}],
    "rovers": [{"start": [0.5, -0.6], "goal": [9.5, -0.6], "start_yaw": 0.0}],
    "obstacles": [
        {
            "kind": "tall",
            "shape": "cylinder",
            "position": [3.0, 2.0],
            "radius": 0.2,
            "half_extents": [0.2, 0.2],
            "height": 2.5,
            "motion": {
                "kind": "linear",
                "speed": 0.5,
                "phase_s": 1.0,
                "points": [[3.0, 1.5], [3.0, 2.5]],
                "radius": 0.0,
            },
        }
    ],
}
"""A valid scenario that sets every field of the format."""

Path_ = tuple[str | int, ...]


def _plain_type(tp: Any) -> tuple[Any, bool]:
    """(the annotation without ``None``, whether ``None`` is allowed)."""
    args = typing.get_args(tp)
    if type(None) in args:
        rest = [a for a in args if a is not type(None)]
        return rest[0], True
    return tp, False


def _leaves(cls: type, sample: dict, path: Path_, want: type) -> list[tuple[Path_, bool]]:
    """Paths (with optional-ness) of every ``want``-typed leaf of ``cls`` present in ``sample``;
    numbers inside tuples count as leaves of their own. A field of ``cls`` that ``sample`` (the
    template) lacks raises KeyError: add it to FULL."""
    hints = typing.get_type_hints(cls)
    out: list[tuple[Path_, bool]] = []
    for f in dataclasses.fields(cls):
        tp, optional = _plain_type(hints[f.name])
        here = (*path, f.name)
        value = sample[f.name]
        if tp is want or (want is float and tp is int):
            out.append((here, optional))
        elif dataclasses.is_dataclass(tp):
            out += _leaves(tp, value, here, want)
        elif typing.get_origin(tp) is tuple and dataclasses.is_dataclass(typing.get_args(tp)[0]):
            for i, item in enumerate(value):
                out += _leaves(typing.get_args(tp)[0], item, (*here, i), want)
        elif typing.get_origin(tp) is tuple and want is float:
            out += _tuple_leaves(typing.get_args(tp), value, here)
    return out


def _tuple_leaves(args: tuple, value: list, here: Path_) -> list[tuple[Path_, bool]]:
    inner = args[0]
    if typing.get_origin(inner) is tuple:  # e.g. motion points: tuple[tuple[float, float], ...]
        return [((*here, i, j), False) for i, p in enumerate(value) for j in range(len(p))]
    return [((*here, j), False) for j in range(len(value))]


NUMERIC_FIELDS = _leaves(ScenarioSpec, FULL, (), float)
STRING_FIELDS = [p for p, _ in _leaves(ScenarioSpec, FULL, (), str)]


def field_name(path: Path_) -> str:
    """``("obstacles", 0, "motion", "points", 1, 0)`` -> ``obstacles[0].motion.points[1][0]``."""
    out = ""
    for part in path:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else part)
    return out


def _with(path: Path_, value: Any) -> dict:
    data = copy.deepcopy(FULL)
    node: Any = data
    for part in path[:-1]:
        node = node[part]
    node[path[-1]] = value
    return data


def _write_yaml(tmp_path: Path, data: Any) -> Path:
    path = tmp_path / "hostile.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def _expect_error(path: Path, field: str | None) -> str:
    with pytest.raises(ValueError) as err:
        load_scenario(path)
    msg = str(err.value)
    assert str(path) in msg
    if field is not None:
        assert f"'{field}" in msg, msg
    assert len(msg) <= MAX_MESSAGE_CHARS, msg[:200]
    return msg


def test_template_loads_and_sets_every_field(tmp_path):
    spec = load_scenario(_write_yaml(tmp_path, FULL))
    assert spec.speed_ratio == 0.5 and spec.obstacles[0].moving
    assert len(NUMERIC_FIELDS) >= 30 and len(STRING_FIELDS) == 5


BAD_NUMBERS = {
    "nan": math.nan,
    "inf": math.inf,
    "-inf": -math.inf,
    "huge": 1e300,
    "-huge": -1e300,
    "string": "60",
    "bool": True,
    "null": None,
    "list": [1.0],
    "dict": {"value": 1.0},
}


@pytest.mark.parametrize("kind", sorted(BAD_NUMBERS))
@pytest.mark.parametrize(
    "path,optional", NUMERIC_FIELDS, ids=[field_name(p) for p, _ in NUMERIC_FIELDS]
)
def test_bad_number_in_any_numeric_field(tmp_path, path, optional, kind):
    if kind == "null" and optional:
        pytest.skip("null is a valid value of an optional field")
    _expect_error(_write_yaml(tmp_path, _with(path, BAD_NUMBERS[kind])), field_name(path))


BAD_STRINGS = {
    "int": 123,
    "bool": True,
    "null": None,
    "dict": {"a": 1},
    "list": ["tall"],
    "long": "x" * 100_000,
}


@pytest.mark.parametrize("kind", sorted(BAD_STRINGS))
@pytest.mark.parametrize("path", STRING_FIELDS, ids=[field_name(p) for p in STRING_FIELDS])
def test_bad_value_in_any_string_field(tmp_path, path, kind):
    _expect_error(_write_yaml(tmp_path, _with(path, BAD_STRINGS[kind])), field_name(path))


BAD_CONTAINERS = [
    (("arena",), [0, 10]),
    (("drones",), {"start": [0.5, 0.0]}),
    (("drones",), "drone"),
    (("drones",), []),
    (("rovers", 0), 5),
    (("rovers", 0, "start"), "0.5, 0"),
    (("rovers", 0, "start"), [0.5, 0.0, 1.0]),
    (("rovers", 0, "goal"), {"x": 9.5, "y": 0.0}),
    (("obstacles",), "tall"),
    (("obstacles",), {"kind": "tall"}),
    (("obstacles", 0), [3.0, 2.0]),
    (("obstacles", 0, "half_extents"), 0.2),
    (("obstacles", 0, "motion"), ["linear"]),
    (("obstacles", 0, "motion", "points"), {"a": [3.0, 1.5]}),
    (("obstacles", 0, "motion", "points"), "ab"),
    (("obstacles", 0, "motion", "points", 0), [3.0]),
]


@pytest.mark.parametrize(
    "path,value",
    BAD_CONTAINERS,
    ids=[field_name(p) + "-" + type(v).__name__ for p, v in BAD_CONTAINERS],
)
def test_wrong_container_names_the_field(tmp_path, path, value):
    _expect_error(_write_yaml(tmp_path, _with(path, value)), field_name(path))


@pytest.mark.parametrize(
    "path,value,field",
    [
        (("goal_tolerance_m",), 50.0, "goal_tolerance_m"),  # every agent starts "at" its goal
        (("drones", 0, "start_yaw"), 90.0, "drones[0].start_yaw"),  # degrees, not radians
        (("obstacles", 0, "motion", "speed"), 5e3, "obstacles[0].motion.speed"),
        (("time_limit_s",), 1e9, "time_limit_s"),
        (("arena", "x_max"), 1e7, "arena.x_max"),
    ],
)
def test_values_out_of_a_sensible_range(tmp_path, path, value, field):
    _expect_error(_write_yaml(tmp_path, _with(path, value)), field)


def test_unknown_and_non_string_keys_give_short_messages(tmp_path):
    _expect_error(_write_yaml(tmp_path, {**FULL, "k" * 100_000: 1}), "<root>")
    path = tmp_path / "keys.yaml"
    path.write_text(yaml.safe_dump(FULL) + "1: 2\n? [1, 2]\n: 3\n")
    _expect_error(path, None)
    path.write_text(yaml.safe_dump(FULL) + "7: 2\nnull: 3\n")
    _expect_error(path, "<root>")


# ---------------------------------------------------------------- file-level hostility
def _body_without(key: str) -> str:
    return yaml.safe_dump({k: v for k, v in FULL.items() if k != key}, sort_keys=False)


def test_file_that_is_not_utf8(tmp_path):
    path = tmp_path / "latin1.yaml"
    path.write_bytes(_body_without("name").encode() + "name: caf\xe9\n".encode("latin-1"))
    msg = _expect_error(path, None)
    assert "UTF-8" in msg


def test_json_file_that_is_not_utf8(tmp_path):
    path = tmp_path / "latin1.json"
    path.write_bytes(json.dumps({**FULL, "name": "caf\xe9"}, ensure_ascii=False).encode("latin-1"))
    assert "UTF-8" in _expect_error(path, None)


DEEP = {
    "flow": "name: " + "[" * 5000 + "]" * 5000 + "\n",
    "block-sequence": "name:\n" + "- " * 5000 + "x\n",
    "block-mapping": "name:\n" + "".join(" " * (k + 1) + f"k{k}:\n" for k in range(500)),
}


@pytest.mark.parametrize("style", sorted(DEEP))
def test_5000_deep_nesting(tmp_path, style):
    path = tmp_path / "deep.yaml"
    path.write_text(_body_without("name") + DEEP[style])
    _expect_error(path, None)


def test_5000_deep_nesting_json(tmp_path):
    path = tmp_path / "deep.json"
    body = json.dumps({k: v for k, v in FULL.items() if k != "name"})
    path.write_text(body[:-1] + ', "name": ' + "[" * 5000 + "]" * 5000 + "}")
    _expect_error(path, None)


@pytest.mark.parametrize("suffix", [".yaml", ".json"])
def test_5000_digit_integer(tmp_path, suffix):
    path = tmp_path / f"digits{suffix}"
    if suffix == ".json":
        body = json.dumps({k: v for k, v in FULL.items() if k != "time_limit_s"})
        path.write_text(body[:-1] + ', "time_limit_s": ' + "1" * 5000 + "}")
    else:
        path.write_text(_body_without("time_limit_s") + "time_limit_s: " + "1" * 5000 + "\n")
    _expect_error(path, "time_limit_s")


def _alias_bomb(levels: int = 9) -> str:
    """The "billion laughs": ``levels`` anchors, each a list of nine aliases of the one before
    (9**levels strings from ~700 bytes), written as one flow sequence so it fits in one field."""
    rows = ["&l0 [" + ", ".join(["lol"] * 9) + "]"]
    for k in range(1, levels):
        rows.append(f"&l{k} [" + ", ".join([f"*l{k - 1}"] * 9) + "]")
    return "[" + ", ".join(rows) + "]"


BOMB_FIELDS = {
    "name": "name",
    "family": "family",
    "drones": "drones",
    "obstacles": "obstacles",
}


@pytest.mark.parametrize("key", sorted(BOMB_FIELDS))
def test_yaml_alias_bomb_is_rejected_fast_with_bounded_memory(tmp_path, key):
    bomb = _alias_bomb()
    assert len(bomb) < 800
    path = tmp_path / "bomb.yaml"
    path.write_text(_body_without(key) + f"{key}: {bomb}\n")
    tracemalloc.start()
    try:
        _expect_error(path, BOMB_FIELDS[key])
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 20e6


@pytest.mark.parametrize("where", ["position", "start"])
def test_yaml_alias_bomb_in_a_coordinate(tmp_path, where):
    bomb = _alias_bomb()
    if where == "position":
        data = _with(("obstacles", 0, "position"), "BOMB")
        field = "obstacles[0].position"
    else:
        data = _with(("drones", 0, "start"), "BOMB")
        field = "drones[0].start"
    path = tmp_path / "bomb.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False).replace("BOMB", bomb))
    tracemalloc.start()
    try:
        _expect_error(path, field)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 20e6


def test_recursive_yaml_alias(tmp_path):
    path = tmp_path / "loop.yaml"
    path.write_text(_body_without("name") + "name: &a [*a]\n")
    _expect_error(path, "name")


def test_small_aliases_still_work(tmp_path):
    path = tmp_path / "anchors.yaml"
    text = yaml.safe_dump({k: v for k, v in FULL.items() if k != "rovers"}, sort_keys=False)
    text = text.replace("start_yaw: 0.0", "start_yaw: &yaw 0.0", 1)
    path.write_text(text + "rovers:\n- {start: [0.5, -0.6], goal: [9.5, -0.6], start_yaw: *yaw}\n")
    assert load_scenario(path).rovers[0].start_yaw == 0.0


def test_merge_keys_still_work_and_duplicate_keys_are_refused(tmp_path):
    path = tmp_path / "merge.yaml"
    body = _body_without("obstacles")
    path.write_text(
        body + "base: &base {kind: tall, radius: 0.2}\n"
        "obstacles:\n- {<<: *base, position: [3.0, 2.0], radius: 0.25}\n"
    )
    _expect_error(path, "<root>")  # "base" is not a scenario field
    path.write_text(
        body + "obstacles:\n- &base {kind: tall, position: [3.0, 2.0]}\n"
        "- {<<: *base, position: [6.0, 2.0], radius: 0.25}\n"
    )
    spec = load_scenario(path)
    assert spec.obstacles[1].position == (6.0, 2.0) and spec.obstacles[1].radius == 0.25
    path.write_text(yaml.safe_dump(FULL, sort_keys=False) + "time_limit_s: 5\n")
    assert "duplicate key 'time_limit_s'" in _expect_error(path, None)


DUPLICATES_BESIDE_MERGES = {
    # text appended to FULL without its arena: (field named, duplicated key)
    "inline-merge": ("arena: {<<: {x_min: 0}, x_max: 10, x_max: 4}\n", "arena.x_max"),
    "alias-merge": ("a: &a {x_min: 0}\narena: {<<: *a, x_max: 10, x_max: 4}\n", "arena.x_max"),
    "in-a-merged-mapping": ("arena: {<<: {x_max: 10, x_max: 4}}\n", "arena.<<.x_max"),
    "two-merge-keys": ("arena: {<<: {x_min: 0}, <<: {x_max: 4}}\n", "arena.<<"),
}


@pytest.mark.parametrize("case", sorted(DUPLICATES_BESIDE_MERGES))
@pytest.mark.parametrize("loader_class", loader.LOADERS, ids=lambda c: c.__name__)
def test_duplicate_keys_beside_a_merge_key_are_refused(tmp_path, monkeypatch, loader_class, case):
    """A ``<<`` key once switched the duplicate check off: x_max silently became 4."""
    monkeypatch.setattr(loader, "LOADERS", (loader_class,))
    text, field = DUPLICATES_BESIDE_MERGES[case]
    path = tmp_path / "dup.yaml"
    path.write_text(_body_without("arena") + text)
    assert "duplicate key" in _expect_error(path, field)


def test_an_explicit_key_still_overrides_a_merged_one(tmp_path):
    path = tmp_path / "override.yaml"
    path.write_text(_body_without("arena") + "arena: {<<: {x_min: 0, x_max: 12}, x_max: 10}\n")
    assert load_scenario(path).arena.x_max == 10.0


def test_duplicate_json_keys_are_refused(tmp_path):
    path = tmp_path / "dup.json"
    body = json.dumps(FULL)
    path.write_text(body[:-1] + ', "time_limit_s": 5}')
    assert "duplicate key 'time_limit_s'" in _expect_error(path, None)


HOSTILE_YAML = {
    "bomb": "name: " + _alias_bomb() + "\n",
    "deep-block": "name:\n" + "".join(" " * (k + 1) + f"k{k}:\n" for k in range(100)),
    "digits": "time_limit_s: " + "9" * 5000 + "\n",
    "loop": "name: &a [*a]\n",
    "wide": "name: [" + ", ".join(["1"] * 60_000) + "]\n",
}


@pytest.mark.parametrize("case", sorted(HOSTILE_YAML))
@pytest.mark.parametrize("loader_class", loader.LOADERS, ids=lambda c: c.__name__)
def test_every_yaml_loader_has_the_limits(tmp_path, monkeypatch, loader_class, case):
    """The libyaml-backed loader and the pure-Python fallback refuse the same documents."""
    monkeypatch.setattr(loader, "LOADERS", (loader_class,))
    path = tmp_path / "hostile.yaml"
    path.write_text(
        _body_without("name" if case != "digits" else "time_limit_s") + HOSTILE_YAML[case]
    )
    field = "time_limit_s" if case == "digits" else "name"
    _expect_error(path, field)


def test_the_pure_python_loader_is_among_the_loaders():
    assert loader.LOADERS[-1].__name__ == "_PurePythonLoader"


def test_oversized_file(tmp_path):
    path = tmp_path / "huge.yaml"
    path.write_text("# padding\n" * 400_000 + yaml.safe_dump(FULL))
    assert "bytes" in _expect_error(path, None)


@pytest.mark.parametrize(
    "text",
    [
        "",
        "- just\n- a list\n",
        "a scalar\n",
        "name: !!python/object/apply:os.system ['true']\n",
        "name: a\n---\nname: b\n",
        "name: !!binary aGVsbG8=\n",
    ],
    ids=["empty", "list", "scalar", "python-tag", "two-documents", "binary"],
)
def test_odd_documents(tmp_path, text):
    path = tmp_path / "odd.yaml"
    path.write_text(text)
    _expect_error(path, None)


def _not_a_file(tmp_path: Path, kind: str) -> Path:
    path = tmp_path / f"{kind}.yaml"
    if kind == "directory":
        path.mkdir()
    elif kind == "fifo":
        os.mkfifo(path)  # opened for reading without a writer, it blocks for ever
    elif kind == "fifo-behind-symlink":
        os.mkfifo(tmp_path / "pipe")
        path.symlink_to(tmp_path / "pipe")
    else:
        path.symlink_to("/dev/zero")  # endless
    return path


@pytest.mark.parametrize("kind", ["directory", "fifo", "fifo-behind-symlink", "dev-zero"])
def test_a_path_that_is_not_a_regular_file_is_named_at_once(tmp_path, kind):
    """Checked on the opened descriptor (no hang on a FIFO, no endless read of a device)."""
    path = _not_a_file(tmp_path, kind)
    msg = _expect_error(path, None)
    assert ("a directory" if kind == "directory" else "not a regular file") in msg
    with pytest.raises(ValueError, match="not a regular file|a directory"):
        hetswarm_marl.parallel_env(scenario=str(path))


def test_json_nan_is_named(tmp_path):
    path = tmp_path / "nan.json"
    path.write_text(json.dumps({**FULL, "time_limit_s": math.nan}))
    _expect_error(path, "time_limit_s")


# ---------------------------------------------------------------- specs built in Python
def _spec_with(path: Path_, value: Any) -> ScenarioSpec:
    """``FULL`` as a ScenarioSpec with one leaf replaced (bypassing the loader)."""
    spec = scenario_from_dict(copy.deepcopy(FULL))
    return _replace_at(spec, path, value)


def _replace_at(obj: Any, path: Path_, value: Any) -> Any:
    head, rest = path[0], path[1:]
    if isinstance(head, int):
        items = list(obj)
        items[head] = value if not rest else _replace_at(items[head], rest, value)
        return tuple(items)
    new = value if not rest else _replace_at(getattr(obj, head), rest, value)
    return dataclasses.replace(obj, **{head: new})


PY_BAD = {
    "nan": math.nan,
    "inf": math.inf,
    "huge": 1e300,
    "string": "1",
    "bool": True,
    "int": 10**400,
}


@pytest.mark.parametrize("kind", sorted(PY_BAD))
@pytest.mark.parametrize(
    "path,optional", NUMERIC_FIELDS, ids=[field_name(p) for p, _ in NUMERIC_FIELDS]
)
def test_validate_scenario_checks_specs_built_in_python(path, optional, kind):
    spec = _spec_with(path, PY_BAD[kind])
    with pytest.raises(ValueError) as err:
        validate_scenario(spec, "my-spec")
    msg = str(err.value)
    assert "my-spec" in msg and f"'{field_name(path)}" in msg, msg
    assert len(msg) <= MAX_MESSAGE_CHARS


def test_python_spec_with_wrong_types_for_containers():
    base = scenario_from_dict(copy.deepcopy(FULL))
    cases = [
        (dataclasses.replace(base, name={"a": 1}), "name"),
        (dataclasses.replace(base, drones=[AgentSpec((0.5, 0.0), (9.5, 0.0))]), "drones"),
        (dataclasses.replace(base, obstacles=(Motion(),)), "obstacles[0]"),
        (dataclasses.replace(base, arena=(0, 10, -3, 3)), "arena"),
        (dataclasses.replace(base, rovers=(AgentSpec("ab", (9.5, 0.0)),)), "rovers[0].start"),
        (
            dataclasses.replace(base, obstacles=(ObstacleSpec("tall", (3.0, 2.0), motion=None),)),
            "obstacles[0].motion",
        ),
    ]
    for spec, field in cases:
        with pytest.raises(ValueError, match=re.escape(f"'{field}")) as err:
            validate_scenario(spec, "my-spec")
        assert "my-spec" in str(err.value)


# ---------------------------------------------------------------- generator and suites
GEN_NUMERIC = [
    (f.name, _plain_type(typing.get_type_hints(GeneratorConfig)[f.name]))
    for f in dataclasses.fields(GeneratorConfig)
    if _plain_type(typing.get_type_hints(GeneratorConfig)[f.name])[0] in (int, float)
]
GEN_BAD = {
    "nan": math.nan,
    "inf": math.inf,
    "-inf": -math.inf,
    "huge": 1e300,
    "-huge": -1e300,
    "string": "1",
    "bool": True,
    "null": None,
}


@pytest.mark.parametrize("kind", sorted(GEN_BAD))
@pytest.mark.parametrize("name,tp", GEN_NUMERIC, ids=[n for n, _ in GEN_NUMERIC])
def test_generator_config_rejects_bad_numbers(name, tp, kind):
    if kind == "null" and tp[1]:
        pytest.skip("null is valid for an optional field")
    with pytest.raises(ValueError, match=f"GeneratorConfig.*'{name}'"):
        GeneratorConfig(**{name: GEN_BAD[kind]})


@pytest.mark.parametrize("kind", ["nan", "huge", "string", "bool"])
@pytest.mark.parametrize("name", [f.name for f in dataclasses.fields(Arena)])
def test_generator_config_checks_its_arena(name, kind):
    with pytest.raises(ValueError, match=rf"GeneratorConfig.*'arena\.{name}'"):
        GeneratorConfig(arena=Arena(**{name: GEN_BAD[kind]}))


@pytest.mark.parametrize(
    "kwargs,field",
    [
        ({"family": 3}, "family"),
        ({"family": {"a": 1}}, "family"),
        ({"n_tall": 10**9}, "n_tall"),
        ({"n_low": 1.5}, "n_low"),
        ({"arena": (0, 10)}, "arena"),
        ({"route_y": (0.0, math.nan)}, "route_y"),
        ({"route_y": (0.0, 50.0)}, "route_y"),
        ({"route_y": "0,1"}, "route_y"),
        ({"family": "failure", "speed_ratio": 0.0}, "speed_ratio"),
        ({"flight_height_m": 5.0}, "flight_height_m"),
    ],
)
def test_generator_config_other_bad_values(kwargs, field):
    with pytest.raises(ValueError, match=f"GeneratorConfig.*'{field}"):
        GeneratorConfig(**kwargs)


@pytest.mark.parametrize(
    "kwargs,field",
    [
        ({"episodes": 1.5}, "episodes"),
        ({"episodes": True}, "episodes"),
        ({"episodes": "2"}, "episodes"),
        ({"episodes": 10**12}, "episodes"),
        ({"seed": -1}, "seed"),
        ({"seed": "0"}, "seed"),
        ({"seed": 1.5}, "seed"),
        ({"name": 123}, "suite"),
        ({"name": ["smoke"]}, "suite"),
    ],
)
def test_get_suite_rejects_bad_arguments(kwargs, field):
    args = {"name": "smoke", "episodes": 1, **kwargs}
    with pytest.raises(ValueError, match=field):
        get_suite(**args)


# ------------------------------------------------------------ sizes of specs built in Python
def _small_spec(**kwargs: Any) -> ScenarioSpec:
    fields = {
        "name": "py",
        "drones": (AgentSpec((1.0, 0.0), (9.0, 0.0)),),
        "rovers": (AgentSpec((1.0, -1.0), (9.0, -1.0)),),
    }
    return ScenarioSpec(**{**fields, **kwargs})


def _count_checks(monkeypatch) -> list[int]:
    """Count the value checks ``validate_scenario`` makes (one per field or item)."""
    from hetswarm_marl.scenarios import spec as spec_module

    calls = [0]
    original = spec_module.check_value

    def counting(*args, **kwargs):
        calls[0] += 1
        return original(*args, **kwargs)

    monkeypatch.setattr(spec_module, "check_value", counting)
    return calls


@pytest.mark.parametrize(
    "make,field",
    [
        (lambda: _small_spec(obstacles=(ObstacleSpec("tall", (5.0, 2.0)),) * 5000), "obstacles"),
        (lambda: _small_spec(drones=(AgentSpec((1.0, 0.0), (9.0, 0.0)),) * 5000), "drones"),
        (
            lambda: _small_spec(
                obstacles=(
                    ObstacleSpec(
                        "tall",
                        (5.0, 2.0),
                        motion=Motion("waypoints", 0.1, points=((5.0, 2.0), (6.0, 2.0)) * 2500),
                    ),
                )
                * 2
            ),
            "obstacles[0].motion.points",
        ),
    ],
    ids=["obstacles", "drones", "motion-points"],
)
def test_oversized_python_tuples_are_counted_before_their_items(monkeypatch, make, field):
    spec = make()
    calls = _count_checks(monkeypatch)
    for run in (
        lambda: validate_scenario(spec, "my-spec"),
        lambda: hetswarm_marl.parallel_env(scenario=spec),
    ):
        with pytest.raises(
            ValueError, match=rf"[.']{re.escape(field)}': \d+ items; at most"
        ) as err:
            run()
        assert len(str(err.value)) <= MAX_MESSAGE_CHARS
    assert calls[0] < 1000  # before: a check per item (100,000 obstacles: ~11 s)


def test_obstacle_clearance_is_screened_in_one_pass(monkeypatch):
    """Obstacles far from every start and goal need no per-point exact clearance test (it
    cost obstacles x agents x motion points segment tests: minutes for a spec in limits)."""
    from hetswarm_marl.scenarios import spec as spec_module

    loop = tuple((5.0 + 0.5 * (k % 2), 1.0 + 0.005 * k) for k in range(200))
    obstacles = tuple(
        ObstacleSpec("tall", (5.0, 1.0), radius=0.01, motion=Motion("waypoints", 0.1, points=loop))
        for _ in range(50)
    )
    exact = [0]
    original = spec_module.swept_clearance

    def counting(*args):
        exact[0] += 1
        return original(*args)

    monkeypatch.setattr(spec_module, "swept_clearance", counting)
    validate_scenario(_small_spec(obstacles=obstacles), "my-spec")
    assert exact[0] == 0


@pytest.mark.parametrize("kind", ["static", "waypoints"])
@pytest.mark.parametrize("offset,ok", [(0.0, False), (-1e-9, False), (1e-9, True)])
def test_obstacle_clearance_boundary_is_decided_exactly(kind, offset, ok):
    # a cylinder of radius 0.2 whose surface is 0.3 m (+ offset) from drone_0's start
    x = 1.0 + 0.5 + offset
    motion = Motion()
    if kind == "waypoints":
        motion = Motion("waypoints", 0.1, points=((x, 0.0), (x, 2.0), (x + 1.0, 2.0)))
    spec = _small_spec(obstacles=(ObstacleSpec("tall", (x, 0.0), radius=0.2, motion=motion),))
    if ok:
        validate_scenario(spec, "my-spec")
    else:
        with pytest.raises(ValueError, match=r"'obstacles\[0\]': overlaps drones\[0\]\.start"):
            validate_scenario(spec, "my-spec")


@pytest.mark.parametrize("height", [0.25, 0.6, 2.3, 2.45])
def test_generator_flight_height_fits_the_obstacle_heights(height):
    """Generated obstacles have the default heights (low 0.3 m, tall 2.5 m): a flight height
    that validate_scenario refuses for them is refused by the config (before: accepted, and the
    env ran scenarios with low obstacles above the drone or tall ones below it)."""
    with pytest.raises(ValueError, match=r"GeneratorConfig field 'flight_height_m'"):
        GeneratorConfig(flight_height_m=height)
    with pytest.raises(ValueError, match=r"'flight_height_m'"):
        hetswarm_marl.parallel_env(scenario=GeneratorConfig(flight_height_m=height))


@pytest.mark.parametrize("family", ["static", "dynamic", "failure"])
@pytest.mark.parametrize("height", [0.61, 2.29])
def test_generator_flight_heights_inside_the_range_give_valid_scenarios(family, height):
    import numpy as np

    from hetswarm_marl.scenarios import family_config, generate_scenario

    cfg = family_config(family, flight_height_m=height)
    for seed in range(3):
        validate_scenario(generate_scenario(cfg, np.random.default_rng(seed)), "generated")


def test_motion_points_are_counted_over_all_obstacles_before_any_is_checked(monkeypatch):
    """Each motion within its 256 points, 1,000 of them took seconds to validate."""
    from hetswarm_marl.scenarios.spec import MAX_TOTAL_MOTION_POINTS

    loop = tuple((5.0 + 0.5 * (k % 2), 1.0 + 0.005 * k) for k in range(200))
    many = MAX_TOTAL_MOTION_POINTS // len(loop) + 1
    motion = Motion("waypoints", 0.1, points=loop)
    obstacles = tuple(
        ObstacleSpec("tall", (5.0, 1.0), radius=0.01, motion=motion) for _ in range(many)
    )
    spec = _small_spec(obstacles=obstacles)
    calls = _count_checks(monkeypatch)
    for run in (
        lambda: validate_scenario(spec, "my-spec"),
        lambda: hetswarm_marl.parallel_env(scenario=spec),
    ):
        with pytest.raises(ValueError, match=rf"[.']obstacles': {many * 200} motion points in all"):
            run()
    assert calls[0] < 1000
    validate_scenario(_small_spec(obstacles=obstacles[: many - 1]), "my-spec")  # within: fine
