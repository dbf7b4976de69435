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

Hostile files are refused with a short ``ValueError`` naming the file (and the field where it
is known), in bounded time and memory: files above ``MAX_FILE_BYTES``, text that is not UTF-8,
nesting deeper than ``MAX_DEPTH``, YAML aliases that expand past ``MAX_NODES`` values (the
"billion laughs") or refer to themselves, duplicate keys, and integer literals longer than
``MAX_INT_DIGITS``. ``read_data_file`` applies these limits to any YAML/JSON file (the env
config files use it too).
"""

from __future__ import annotations

import dataclasses
import json
import os
import stat
from pathlib import Path
from typing import Any

import yaml
from yaml.composer import Composer
from yaml.constructor import SafeConstructor
from yaml.nodes import MappingNode, Node, ScalarNode, SequenceNode
from yaml.resolver import Resolver

from hetswarm_marl.scenarios.spec import (
    MAX_NAME_CHARS,
    AgentSpec,
    Arena,
    ObstacleSpec,
    OversizedInteger,
    ScenarioSpec,
    is_real,
    short_repr,
    validate_scenario,
)
from hetswarm_marl.sim.motion import Motion

MAX_FILE_BYTES = 1 << 20
"""Largest scenario or config file read (1 MiB; the builtin scenarios are ~6 KB)."""
MAX_DEPTH = 32
"""Deepest nesting of lists and mappings (a scenario needs 6)."""
MAX_NODES = 50_000
"""Most values in one document, counting every alias at its full expanded size."""
MAX_INT_DIGITS = 100
"""Longest integer literal taken as a number."""
MAX_ERROR_CHARS = 300
"""Longest parser message quoted in an error."""
MERGE_TAG = "tag:yaml.org,2002:merge"
"""Tag of the YAML ``<<`` merge key."""


def load_scenario(path: str | Path) -> ScenarioSpec:
    """Read a scenario from a ``.yaml``/``.yml``/``.json`` file and validate it."""
    path = Path(path)
    source = str(path)
    raw = read_data_file(path, what="scenario")
    spec = scenario_from_dict(raw, source=source, default_name=path.stem[:MAX_NAME_CHARS])
    validate_scenario(spec, source)
    return spec


def read_data_file(path: str | Path, what: str = "data") -> Any:
    """Parse a YAML (or, by suffix, JSON) file within the limits above; ``ValueError`` naming
    the file on any problem, ``FileNotFoundError`` if it does not exist."""
    path = Path(path)
    source = str(path)
    data = _read_regular_file(path, what)
    if len(data) > MAX_FILE_BYTES:
        raise ValueError(f"{source}: more than {MAX_FILE_BYTES} bytes")
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise ValueError(
            f"{source}: not UTF-8 text (byte 0x{data[exc.start]:02x} at offset {exc.start})"
        ) from exc
    if path.suffix == ".json":
        return _parse_json(text, source)
    return _parse_yaml(text, source, path.suffix.lstrip(".").upper() or "YAML")


def open_regular_file(path: Path, what: str) -> int:
    """A read-only descriptor of the regular file at ``path`` (the caller closes it). Opened
    without blocking and checked on the descriptor itself, so a directory, FIFO or device
    (also behind a symlink, or swapped in after a check) is a ``ValueError`` naming it, never
    a hang or an endless read; ``FileNotFoundError`` if nothing is there."""
    source = str(path)
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK)
    except FileNotFoundError:
        raise FileNotFoundError(f"{what} file not found: {source}") from None
    except IsADirectoryError:
        raise ValueError(f"{source}: a directory, not a {what} file") from None
    except OSError as exc:
        raise ValueError(f"{source}: cannot read the {what} file: {exc.strerror or exc}") from exc
    try:
        mode = os.fstat(fd).st_mode
    except OSError as exc:
        os.close(fd)
        raise ValueError(f"{source}: cannot read the {what} file: {exc.strerror or exc}") from exc
    if stat.S_ISREG(mode):
        return fd
    os.close(fd)
    if stat.S_ISDIR(mode):
        raise ValueError(f"{source}: a directory, not a {what} file")
    raise ValueError(f"{source}: not a regular file (a FIFO, socket or device)")


def _read_regular_file(path: Path, what: str) -> bytes:
    """At most ``MAX_FILE_BYTES + 1`` bytes of the regular file at ``path``
    (``open_regular_file``); ``ValueError`` if it is larger."""
    source = str(path)
    with os.fdopen(open_regular_file(path, what), "rb") as f:
        try:
            size = os.fstat(f.fileno()).st_size
            if size > MAX_FILE_BYTES:
                raise ValueError(
                    f"{source}: {size} bytes; a {what} file has at most {MAX_FILE_BYTES}"
                )
            return f.read(MAX_FILE_BYTES + 1)
        except OSError as exc:
            raise ValueError(
                f"{source}: cannot read the {what} file: {exc.strerror or exc}"
            ) from exc


class _DuplicateJsonKey(Exception):
    """A JSON object with a key written twice (``json`` keeps the last silently)."""


def _json_object(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in pairs:
        if key in out:
            raise _DuplicateJsonKey(key)
        out[key] = value
    return out


def _parse_json(text: str, source: str) -> Any:
    try:
        raw = json.loads(text, parse_int=_bounded_int, object_pairs_hook=_json_object)
    except _DuplicateJsonKey as exc:
        raise ValueError(f"{source}: duplicate key {short_repr(exc.args[0], 40)}") from None
    except json.JSONDecodeError as exc:
        raise ValueError(f"{source}: not valid JSON: {_clip(str(exc))}") from exc
    except RecursionError as exc:
        raise ValueError(f"{source}: nested deeper than {MAX_DEPTH} levels") from exc
    _check_json_tree(raw, source)
    return raw


def _parse_yaml(text: str, source: str, kind: str) -> Any:
    loader = LOADERS[0](text)
    try:
        return loader.get_single_data()
    except _LimitError as exc:
        raise ValueError(f"{source}: {exc}") from exc
    except yaml.YAMLError as exc:
        raise ValueError(f"{source}: not valid {kind}: {_clip(str(exc))}") from exc
    finally:
        loader.dispose()


def _clip(text: str) -> str:
    return text if len(text) <= MAX_ERROR_CHARS else text[: MAX_ERROR_CHARS - 3] + "..."


def _bounded_int(text: str) -> int | OversizedInteger:
    digits = len(text.lstrip("+-"))
    return OversizedInteger(digits) if digits > MAX_INT_DIGITS else int(text)


class _LimitError(yaml.YAMLError):
    """A document beyond the loader's limits (the message names the field)."""


class _Limits:
    """Mixed into a YAML loader: refuses, with the field's path, nesting deeper than MAX_DEPTH,
    documents of more than MAX_NODES values with every alias expanded (or an alias inside
    itself), duplicate keys, and integer literals of more than MAX_INT_DIGITS digits."""

    _path: list[Any]
    _composed: int

    def compose_node(self, parent: Node | None, index: Any) -> Node:
        self._path.append(index.value if isinstance(index, ScalarNode) else index)
        self._composed += 1
        try:
            if len(self._path) > MAX_DEPTH + 1:
                where = _format_path(self._path[1:])
                raise _LimitError(f"field '{where}': nested deeper than {MAX_DEPTH} levels")
            if self._composed > MAX_NODES:
                where = _format_path(self._path[1:])
                raise _LimitError(f"field '{where}': the file has more than {MAX_NODES} values")
            return super().compose_node(parent, index)
        finally:
            self._path.pop()

    def compose_document(self) -> Node:
        node = super().compose_document()
        _check_expanded_size(node)
        return node

    def construct_yaml_int(self, node: ScalarNode) -> int | OversizedInteger:
        digits = len(node.value.lstrip("+-").replace("_", ""))
        if digits > MAX_INT_DIGITS:
            return OversizedInteger(digits)
        return super().construct_yaml_int(node)

    def compose_mapping_node(self, anchor: str | None) -> MappingNode:
        node = super().compose_mapping_node(anchor)
        self._check_duplicate_keys(node)
        return node

    def _check_duplicate_keys(self, node: MappingNode) -> None:
        """Refuse a key written twice in one mapping. Checked on the composed node, before any
        ``<<`` merge key is expanded: a merged key may be overridden by an explicit one, but
        no key (``<<`` included: PyYAML would drop values) is written twice."""
        seen: set[tuple[str, str]] = set()
        for key_node, _ in node.value:
            if not isinstance(key_node, ScalarNode):
                continue
            key = (key_node.tag, key_node.value)
            if key in seen:
                where = _format_path([*self._path[1:], key_node.value])
                mark = key_node.start_mark
                at = f" (line {mark.line + 1}, column {mark.column + 1})" if mark else ""
                hint = "; merge several mappings with '<<: [*a, *b]'" if key[0] == MERGE_TAG else ""
                raise _LimitError(
                    f"field '{where}': duplicate key {short_repr(key_node.value, 40)}{at}{hint}"
                )
            seen.add(key)


class _PurePythonLoader(_Limits, yaml.SafeLoader):
    """PyYAML's own (pure-Python, slower) parser, where PyYAML was built without libyaml."""

    def __init__(self, stream: str):
        yaml.SafeLoader.__init__(self, stream)
        self._path, self._composed = [], 0


if yaml.__with_libyaml__:
    from yaml.cyaml import CParser

    class _LibyamlLoader(_Limits, Composer, CParser, SafeConstructor, Resolver):
        """libyaml's parser (fast) feeding PyYAML's composer, so the limits above apply."""

        def __init__(self, stream: str):
            CParser.__init__(self, stream)
            Composer.__init__(self)
            SafeConstructor.__init__(self)
            Resolver.__init__(self)
            self._path, self._composed = [], 0

    LOADERS: tuple[type, ...] = (_LibyamlLoader, _PurePythonLoader)
else:
    LOADERS = (_PurePythonLoader,)
"""The bounded YAML loaders available, fastest first (the first one is used)."""

for _cls in LOADERS:
    _cls.add_constructor("tag:yaml.org,2002:int", _cls.construct_yaml_int)


def _children(node: Node) -> list[tuple[Any, Node]]:
    """(path step, child) pairs of a composed node; a mapping's keys are children too."""
    if isinstance(node, SequenceNode):
        return list(enumerate(node.value))
    if isinstance(node, MappingNode):
        out: list[tuple[Any, Node]] = []
        for key, value in node.value:
            step = key.value if isinstance(key, ScalarNode) else "?"
            out += [(None, key), (step, value)]
        return out
    return []


def _check_expanded_size(root: Node) -> None:
    """Count the document's values with every alias expanded, without expanding anything:
    each node's expanded size and height are computed once (iteratively, so no recursion
    limit), and any node above MAX_NODES values or MAX_DEPTH levels is refused by its path."""
    size: dict[int, int] = {}
    height: dict[int, int] = {}
    open_nodes: set[int] = set()
    stack: list[tuple[Node, tuple, bool]] = [(root, (), False)]
    while stack:
        node, path, done = stack.pop()
        key = id(node)
        kids = _children(node)
        if done:
            open_nodes.discard(key)
            size[key] = 1 + sum(size[id(k)] for _, k in kids)
            height[key] = 1 + max((height[id(k)] for _, k in kids), default=0)
            if size[key] > MAX_NODES:
                raise _LimitError(
                    f"field '{_format_path(path)}': more than {MAX_NODES} values once its YAML "
                    "aliases are expanded"
                )
            if len(path) + height[key] > MAX_DEPTH + 1:
                raise _LimitError(
                    f"field '{_format_path(path)}': nested deeper than {MAX_DEPTH} levels once "
                    "its YAML aliases are expanded"
                )
            continue
        if key in size:
            continue
        open_nodes.add(key)
        stack.append((node, path, True))
        for step, kid in kids:
            kid_path = path if step is None else (*path, step)
            if id(kid) in open_nodes:
                raise _LimitError(f"field '{_format_path(kid_path)}': a YAML alias inside itself")
            if id(kid) in size:
                if len(kid_path) + height[id(kid)] > MAX_DEPTH + 1:
                    raise _LimitError(
                        f"field '{_format_path(kid_path)}': nested deeper than {MAX_DEPTH} "
                        "levels once its YAML aliases are expanded"
                    )
                continue
            stack.append((kid, kid_path, False))


def _check_json_tree(raw: Any, source: str) -> None:
    """At most MAX_NODES values and MAX_DEPTH levels (iteratively)."""
    count = 0
    stack: list[tuple[Any, tuple]] = [(raw, ())]
    while stack:
        value, path = stack.pop()
        count += 1
        if count > MAX_NODES:
            raise ValueError(f"{source}: more than {MAX_NODES} values")
        if len(path) > MAX_DEPTH:
            where = _format_path(path[:8])
            raise ValueError(f"{source}: field '{where}...': nested deeper than {MAX_DEPTH} levels")
        if isinstance(value, dict):
            stack += [(v, (*path, k)) for k, v in value.items()]
        elif isinstance(value, list):
            stack += [(v, (*path, i)) for i, v in enumerate(value)]


def _format_path(path: tuple | list) -> str:
    """``("obstacles", 0, "motion")`` -> ``obstacles[0].motion``; ``()`` -> ``<root>``."""
    out = ""
    for step in path[:12]:
        if isinstance(step, int):
            out += f"[{step}]"
        else:
            name = step if isinstance(step, str) and len(step) <= 40 else "?"
            out += f".{name}" if out else name
    if len(path) > 12:
        out += "..."
    return out or "<root>"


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
    """Build a ``ScenarioSpec`` from a parsed mapping; unknown keys, and values of the wrong
    type, are a ``ValueError`` naming the field (``validate_scenario`` checks the ranges)."""
    m = _mapping(raw, source, "<root>")
    _known(m, ScenarioSpec, source, "<root>")
    arena = Arena(**_floats(_mapping(m.get("arena", {}), source, "arena"), Arena, source, "arena"))
    fields: dict[str, Any] = {"name": default_name}
    for key in ("name", "family"):
        if key in m:
            fields[key] = _text(m[key], source, key)
    for key in ("flight_height_m", "time_limit_s", "goal_tolerance_m"):
        if key in m:
            fields[key] = _num(m[key], source, key)
    if m.get("speed_ratio") is not None:
        fields["speed_ratio"] = _num(m["speed_ratio"], source, "speed_ratio")
    return ScenarioSpec(
        arena=arena,
        drones=_agents(m.get("drones"), source, "drones"),
        rovers=_agents(m.get("rovers"), source, "rovers"),
        obstacles=tuple(
            _obstacle(o, source, f"obstacles[{i}]")
            for i, o in enumerate(_list(m.get("obstacles"), source, "obstacles"))
        ),
        **fields,
    )


def _agents(raw: Any, source: str, where: str) -> tuple[AgentSpec, ...]:
    if not isinstance(raw, list) or not raw:
        raise ValueError(
            f"{source}: field '{where}': must be a non-empty list of {{start, goal}}, "
            f"got {short_repr(raw)}"
        )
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
                start_yaw=_num(m.get("start_yaw", 0.0), source, f"{where}[{i}].start_yaw"),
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
        motion = _motion(m["motion"], source, f"{where}.motion")
    height = m.get("height")
    return ObstacleSpec(
        kind=_text(m["kind"], source, f"{where}.kind"),
        position=_xy(m["position"], source, f"{where}.position"),
        shape=_text(m.get("shape", "cylinder"), source, f"{where}.shape"),
        radius=_num(m.get("radius", 0.2), source, f"{where}.radius"),
        half_extents=_xy(m.get("half_extents", (0.2, 0.2)), source, f"{where}.half_extents"),
        height=None if height is None else _num(height, source, f"{where}.height"),
        motion=motion,
    )


def _motion(raw: Any, source: str, where: str) -> Motion:
    mm = _mapping(raw, source, where)
    _known(mm, Motion, source, where)
    points = _list(mm.get("points"), source, f"{where}.points")
    return Motion(
        kind=_text(mm.get("kind", "static"), source, f"{where}.kind"),
        speed=_num(mm.get("speed", 0.0), source, f"{where}.speed"),
        phase_s=_num(mm.get("phase_s", 0.0), source, f"{where}.phase_s"),
        points=tuple(_xy(p, source, f"{where}.points[{k}]") for k, p in enumerate(points)),
        radius=_num(mm.get("radius", 0.0), source, f"{where}.radius"),
    )


def _mapping(raw: Any, source: str, where: str) -> dict[str, Any]:
    if not isinstance(raw, dict):
        raise ValueError(f"{source}: field '{where}': expected a mapping, got {short_repr(raw)}")
    return raw


def _list(raw: Any, source: str, where: str) -> list:
    """An optional list (absent or null: empty)."""
    if raw is None:
        return []
    if not isinstance(raw, list):
        raise ValueError(f"{source}: field '{where}': expected a list, got {short_repr(raw)}")
    return raw


def _known(m: dict[Any, Any], cls: type, source: str, where: str) -> None:
    allowed = {f.name for f in dataclasses.fields(cls)}
    unknown = [k for k in m if k not in allowed]
    if unknown:
        shown = ", ".join(short_repr(k, 40) for k in unknown[:5])
        more = f" and {len(unknown) - 5} more" if len(unknown) > 5 else ""
        raise ValueError(
            f"{source}: field '{where}': unknown key(s) {shown}{more}; allowed: {sorted(allowed)}"
        )


def _floats(m: dict[str, Any], cls: type, source: str, where: str) -> dict[str, float]:
    _known(m, cls, source, where)
    return {k: _num(v, source, f"{where}.{k}") for k, v in m.items()}


def _num(v: Any, source: str, where: str) -> float:
    if not is_real(v):
        raise ValueError(f"{source}: field '{where}': expected a number, got {short_repr(v)}")
    try:
        return float(v)
    except OverflowError:
        raise ValueError(f"{source}: field '{where}': {short_repr(v)} is absurdly large") from None


def _text(v: Any, source: str, where: str) -> str:
    if not isinstance(v, str):
        raise ValueError(f"{source}: field '{where}': expected a string, got {short_repr(v)}")
    return v


def _xy(v: Any, source: str, where: str) -> tuple[float, float]:
    if not isinstance(v, list | tuple) or len(v) != 2:
        raise ValueError(f"{source}: field '{where}': expected [x, y], got {short_repr(v)}")
    return (_num(v[0], source, f"{where}[0]"), _num(v[1], source, f"{where}[1]"))


def _plain(obj: Any) -> Any:
    if isinstance(obj, dict):
        return {k: _plain(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_plain(v) for v in obj]
    return obj
