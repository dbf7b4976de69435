"""Load and save scenario files (YAML or JSON), with errors naming the file and the field.

File format (YAML shown; JSON is the same tree)::

    name: my-field
    arena: {x_min: 0, x_max: 10, y_min: -3, y_max: 3}
    flight_height_m: 1.0
    time_limit_s: 60
    drones: [{start: [0.5, 0.0], goal: [9.5, 0.0]}]
    rovers: [{start: [0.5, -0.6], goal: [9.5, -0.6]}]
    obstacles:
      - {kind: tall, position: [3, 0.2], radius: 0.2}
      - {kind: low, shape: box, position: [5, -0.5], half_extents: [0.2, 0.3]}
      - kind: tall
        position: [6, 0]
        motion: {kind: linear, speed: 0.6, points: [[6, -2], [6, 2]]}
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from typing import Any

import yaml

from hetswarm_marl.scenarios.spec import (
    AgentSpec,
    Arena,
    ObstacleSpec,
    ScenarioSpec,
    validate_scenario,
)
from hetswarm_marl.sim.motion import Motion


def load_scenario(path: str | Path) -> ScenarioSpec:
    """Read a scenario from a ``.yaml``/``.yml``/``.json`` file and validate it."""
    path = Path(path)
    source = str(path)
    if not path.is_file():
        raise FileNotFoundError(f"scenario file not found: {source}")
    text = path.read_text()
    try:
        raw = json.loads(text) if path.suffix == ".json" else yaml.safe_load(text)
    except (json.JSONDecodeError, yaml.YAMLError) as exc:
        raise ValueError(f"{source}: not valid {path.suffix.lstrip('.') or 'YAML'}: {exc}") from exc
    spec = scenario_from_dict(raw, source=source, default_name=path.stem)
    validate_scenario(spec, source)
    return spec


def save_scenario(spec: ScenarioSpec, path: str | Path) -> None:
    """Write ``spec`` as YAML or JSON (by suffix)."""
    path = Path(path)
    data = scenario_to_dict(spec)
    text = (
        json.dumps(data, indent=2)
        if path.suffix == ".json"
        else yaml.safe_dump(data, sort_keys=False)
    )
    path.write_text(text)


def scenario_to_dict(spec: ScenarioSpec) -> dict[str, Any]:
    return _plain(dataclasses.asdict(spec))


def scenario_from_dict(
    raw: Any, source: str = "<dict>", default_name: str = "scenario"
) -> ScenarioSpec:
    """Build a ``ScenarioSpec`` from a parsed mapping; unknown keys are a ``ValueError``."""
    m = _mapping(raw, source, "<root>")
    _known(m, ScenarioSpec, source, "<root>")
    arena = Arena(**_floats(_mapping(m.get("arena", {}), source, "arena"), Arena, source, "arena"))
    fields: dict[str, Any] = {
        k: v for k, v in m.items() if k not in ("arena", "drones", "rovers", "obstacles")
    }
    fields.setdefault("name", default_name)
    return ScenarioSpec(
        arena=arena,
        drones=_agents(m.get("drones"), source, "drones"),
        rovers=_agents(m.get("rovers"), source, "rovers"),
        obstacles=tuple(
            _obstacle(o, source, f"obstacles[{i}]") for i, o in enumerate(m.get("obstacles") or [])
        ),
        **fields,
    )


def _agents(raw: Any, source: str, where: str) -> tuple[AgentSpec, ...]:
    if not isinstance(raw, list) or not raw:
        raise ValueError(f"{source}: field '{where}': must be a non-empty list of {{start, goal}}")
    out = []
    for i, a in enumerate(raw):
        m = _mapping(a, source, f"{where}[{i}]")
        _known(m, AgentSpec, source, f"{where}[{i}]")
        for key in ("start", "goal"):
            if key not in m:
                raise ValueError(f"{source}: field '{where}[{i}].{key}': missing")
        out.append(
            AgentSpec(
                start=_xy(m["start"], source, f"{where}[{i}].start"),
                goal=_xy(m["goal"], source, f"{where}[{i}].goal"),
                start_yaw=float(m.get("start_yaw", 0.0)),
            )
        )
    return tuple(out)


def _obstacle(raw: Any, source: str, where: str) -> ObstacleSpec:
    m = _mapping(raw, source, where)
    _known(m, ObstacleSpec, source, where)
    for key in ("kind", "position"):
        if key not in m:
            raise ValueError(f"{source}: field '{where}.{key}': missing")
    motion = Motion()
    if "motion" in m:
        mm = _mapping(m["motion"], source, f"{where}.motion")
        _known(mm, Motion, source, f"{where}.motion")
        motion = Motion(
            kind=str(mm.get("kind", "static")),
            speed=_num(mm.get("speed", 0.0), source, f"{where}.motion.speed"),
            phase_s=_num(mm.get("phase_s", 0.0), source, f"{where}.motion.phase_s"),
            points=tuple(
                _xy(p, source, f"{where}.motion.points[{k}]")
                for k, p in enumerate(mm.get("points", []))
            ),
            radius=_num(mm.get("radius", 0.0), source, f"{where}.motion.radius"),
        )
    height = m.get("height")
    return ObstacleSpec(
        kind=str(m["kind"]),
        position=_xy(m["position"], source, f"{where}.position"),
        shape=str(m.get("shape", "cylinder")),
        radius=_num(m.get("radius", 0.2), source, f"{where}.radius"),
        half_extents=_xy(m.get("half_extents", (0.2, 0.2)), source, f"{where}.half_extents"),
        height=None if height is None else _num(height, source, f"{where}.height"),
        motion=motion,
    )


def _mapping(raw: Any, source: str, where: str) -> dict[str, Any]:
    if not isinstance(raw, dict):
        raise ValueError(f"{source}: field '{where}': expected a mapping, got {type(raw).__name__}")
    return raw


def _known(m: dict[str, Any], cls: type, source: str, where: str) -> None:
    allowed = {f.name for f in dataclasses.fields(cls)}
    unknown = sorted(set(m) - allowed)
    if unknown:
        raise ValueError(
            f"{source}: field '{where}': unknown key(s) {unknown}; allowed: {sorted(allowed)}"
        )


def _floats(m: dict[str, Any], cls: type, source: str, where: str) -> dict[str, float]:
    _known(m, cls, source, where)
    return {k: _num(v, source, f"{where}.{k}") for k, v in m.items()}


def _num(v: Any, source: str, where: str) -> float:
    if isinstance(v, bool) or not isinstance(v, int | float):
        raise ValueError(f"{source}: field '{where}': expected a number, got {v!r}")
    return float(v)


def _xy(v: Any, source: str, where: str) -> tuple[float, float]:
    if not isinstance(v, list | tuple) or len(v) != 2:
        raise ValueError(f"{source}: field '{where}': expected [x, y], got {v!r}")
    return (_num(v[0], source, where), _num(v[1], source, where))


def _plain(obj: Any) -> Any:
    if isinstance(obj, dict):
        return {k: _plain(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_plain(v) for v in obj]
    return obj
