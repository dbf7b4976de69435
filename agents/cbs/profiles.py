"""Named CBS settings (profiles) and overrides by dotted parameter name.

    resolve_profile("paper", {"grid.resolution": 0.2})   # -> TeamParams
    parse_override("grid.margin", "0.5")                  # -> 0.5 (typed by the field)

A dotted name is a path through ``TeamParams``: ``grid.*`` (``GridParams``), ``cbs.*``
(``CBSParams``, except ``separation_m``, which is set per layer by ``rover_separation_m`` /
``drone_separation_m``), ``tracker.*`` (``TrackerParams``) and ``TeamParams``' own fields.

Profiles:

- ``default``: 0.1 m cells, obstacles inflated by the body radius + 0.08 m, 8-connected ground
  moves: tight routes that the trackers still follow without contact.
- ``paper``: the paper's CBS baseline (Table III). 0.25 m cells, 8-connected (its 2D length
  10.39 m = 26 straight + 11 diagonal moves of a 0.25 m grid, its 3D 7.5 m = 30 cells), and
  every obstacle inflated to 0.75 m from the robot's centre (its clearances: 0.72-0.73 m in 2D,
  0.75 m in 3D): margin 0.528 m over the rover's 0.222 m radius, 0.69 m over the drone's
  0.06 m; the arena's edges keep the default 0.08 m margin (they are not obstacles in the
  paper's measure). Where no route keeps that clearance (on ``paper-static`` b-d the ground
  field has no 0.75 m passage, and a start or goal may lie inside the inflation), the margin
  shrinks by 0.05 m at a time, with a logged warning, down to the default 0.08 m; the first
  margin that plans is kept for the episode (``LayerPlanner.margin``). Rovers of a joint plan
  keep 0.5 m (two cells) apart: 0.55 m would refuse rovers whose starts snap to cells 0.5 m
  apart.
"""

from __future__ import annotations

import difflib
import math
import types
from collections.abc import Mapping
from dataclasses import fields, is_dataclass, replace
from typing import Any, Union, get_args, get_origin, get_type_hints

from agents.cbs.grid import DRONE_RADIUS_M, ROVER_RADIUS_M, GridParams
from agents.cbs.params import TeamParams

PAPER_CLEARANCE_M = 0.75
"""The paper's CBS clearance (Table III: 0.73 / 0.72 m in 2D, 0.75 m in 3D), kept here as the
distance from the robot's centre to an obstacle's surface."""
PROFILES = ("default", "paper")
HIDDEN = frozenset({"cbs.separation_m"})
"""Fields that are not parameters (set per layer from other fields)."""
_TRUE = ("true", "1", "yes", "on")
_FALSE = ("false", "0", "no", "off")
_NONE = ("none", "null")

_PROFILE_PARAMS = {
    "default": TeamParams(),
    "paper": TeamParams(
        grid=GridParams(
            resolution=0.25,
            margin=PAPER_CLEARANCE_M - ROVER_RADIUS_M,
            air_margin=PAPER_CLEARANCE_M - DRONE_RADIUS_M,
            boundary_margin=GridParams().margin,
        ),
        rover_separation_m=0.5,
        fallback_step_m=0.05,
        fallback_min_margin_m=GridParams().margin,
    ),
}


def parameter_names() -> list[str]:
    """Every valid dotted parameter name, sorted."""
    return sorted(_leaf_types(TeamParams))


def parse_override(name: str, text: str) -> Any:
    """``text`` converted to the type of parameter ``name`` (``ValueError`` naming the parameter
    for an unknown name or a value of the wrong kind)."""
    hint = _hint(name)
    return _from_text(name, hint, text)


def resolve_profile(
    profile: str = "default", overrides: Mapping[str, Any] | None = None
) -> TeamParams:
    """``TeamParams`` of ``profile`` with ``overrides`` applied (values typed, or text that
    ``parse_override`` converts). ``ValueError`` names the profile or parameter at fault."""
    if profile not in PROFILES:
        raise ValueError(f"unknown CBS profile {profile!r}; valid: {', '.join(PROFILES)}")
    values = {name: _typed(name, value) for name, value in (overrides or {}).items()}
    try:
        return _apply(_PROFILE_PARAMS[profile], values)
    except ValueError as exc:
        given = ", ".join(f"{k}={v!r}" for k, v in sorted(values.items()))
        raise ValueError(f"CBS profile {profile!r} with {given}: {exc}") from exc


def _leaf_types(cls: type, prefix: str = "") -> dict[str, Any]:
    """Dotted name -> annotated type of every non-dataclass field under ``cls``."""
    hints = get_type_hints(cls)
    out: dict[str, Any] = {}
    for f in fields(cls):
        name, hint = prefix + f.name, hints[f.name]
        if isinstance(hint, type) and is_dataclass(hint):
            out |= _leaf_types(hint, name + ".")
        elif name not in HIDDEN:
            out[name] = hint
    return out


def _hint(name: str) -> Any:
    leaves = _leaf_types(TeamParams)
    if name not in leaves:
        close = difflib.get_close_matches(name, list(leaves), n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise ValueError(
            f"unknown CBS parameter {name!r}{hint}; valid: {', '.join(sorted(leaves))}"
        )
    return leaves[name]


def _optional(hint: Any) -> tuple[Any, bool]:
    """``(inner type, allows None)`` of ``X`` or ``X | None``."""
    if get_origin(hint) in (Union, types.UnionType):
        args = [a for a in get_args(hint) if a is not type(None)]
        return args[0], len(args) < len(get_args(hint))
    return hint, False


def _from_text(name: str, hint: Any, text: str) -> Any:
    inner, nullable = _optional(hint)
    word = text.strip().lower()
    if nullable and word in _NONE:
        return None
    if inner is bool:
        if word in _TRUE + _FALSE:
            return word in _TRUE
        raise ValueError(f"CBS parameter {name}: expected true or false, got {text!r}")
    try:
        value = inner(text.strip())
    except ValueError:
        kind = "an integer" if inner is int else "a number"
        extra = " or none" if nullable else ""
        raise ValueError(f"CBS parameter {name}: expected {kind}{extra}, got {text!r}") from None
    if inner is float and not math.isfinite(value):
        raise ValueError(f"CBS parameter {name}: expected a finite number, got {text!r}")
    return value


def _typed(name: str, value: Any) -> Any:
    """An override value checked against (or converted to) the parameter's type."""
    hint = _hint(name)
    if isinstance(value, str):
        return _from_text(name, hint, value)
    inner, nullable = _optional(hint)
    if value is None and nullable:
        return value
    ok = (
        isinstance(value, bool)
        if inner is bool
        else isinstance(value, int | float) and not isinstance(value, bool)
    )
    if inner is int:
        ok = ok and float(value).is_integer()
    if not ok or (inner is float and not math.isfinite(value)):
        raise ValueError(f"CBS parameter {name}: expected {inner.__name__}, got {value!r}")
    return inner(value)


def _apply(params: Any, values: Mapping[str, Any]) -> Any:
    """``params`` (a dataclass) with dotted ``values`` replaced, level by level."""
    own: dict[str, Any] = {}
    nested: dict[str, dict[str, Any]] = {}
    for name, value in values.items():
        head, _, rest = name.partition(".")
        if rest:
            nested.setdefault(head, {})[rest] = value
        else:
            own[head] = value
    for head, sub in nested.items():
        own[head] = _apply(getattr(params, head), sub)
    return replace(params, **own) if own else params
