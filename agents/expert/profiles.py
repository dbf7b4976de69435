"""Named configurations of the expert: the paper's controller and today's augmented one.

- ``paper``: eq. 1 APF for the drone (speed as the force gives it), eq. 2 impedance link of the
  rover's reference point to its desired point on the drone's path, eq. 3 links to low
  obstacles only (disconnecting from the drone while linked), pursuit tracker for the rover and
  the drone's velocity/altitude tracking. Nothing else.
- ``default``: ``paper`` with every entry of ``ADDITIONS`` switched on.

Every parameter is addressed by a dotted name ``group.field`` (``parameter_names()``), the group
being a field of ``ExpertConfig`` (``apf``, ``impedance``, ``links``, ``tracker``,
``formation``, ``avoid``, ``brake``) and the field one of that group's dataclass.
``resolve_profile(profile, overrides)`` gives the ``ExpertConfig``; override values are Python
values or command-line strings (converted by ``parse_override``). Tuples on a command line may
be written ``0.1;0.2`` or ``0.1/0.2`` (commas separate SPEC items).
"""

from __future__ import annotations

import dataclasses
import re
import typing
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from agents.expert.apf import APFParams
from agents.expert.avoidance import AvoidParams, BrakeParams
from agents.expert.follower import ObstacleLinkParams
from agents.expert.formation import FormationParams
from agents.expert.impedance import ImpedanceParams
from agents.expert.tracking import RoverTrackerParams


@dataclass(frozen=True)
class ExpertConfig:
    """All parameters of an expert team, one dataclass per group."""

    apf: APFParams = field(default_factory=APFParams)
    impedance: ImpedanceParams = field(default_factory=ImpedanceParams)
    links: ObstacleLinkParams = field(default_factory=ObstacleLinkParams)
    tracker: RoverTrackerParams = field(default_factory=RoverTrackerParams)
    formation: FormationParams = field(default_factory=FormationParams)
    avoid: AvoidParams = field(default_factory=AvoidParams)
    brake: BrakeParams = field(default_factory=BrakeParams)


GROUPS: dict[str, type] = dict(typing.get_type_hints(ExpertConfig))
"""Group name -> its parameter dataclass."""

PROFILES = ("paper", "default")

ADDITIONS: dict[str, dict[str, Any]] = {
    "escape": {"apf.escape": True},
    "tall_links": {"links.tall": True},
    "arena_boundary": {"links.boundary": True},
    "avoid": {"avoid.enabled": True, "tracker.reverse_from_movers": False},
    "brake": {"brake.enabled": True},
    "turn_guard": {"brake.turn_guard": True},
}
"""Each addition of ``default`` (not in the paper): the dotted overrides that switch it on over
``paper``. ``escape``: the drone's local-minimum escape; ``tall_links``: the rover links to
static tall obstacles too (the paper: to low ones, and to moving ones); ``arena_boundary``: the
rover's links keep it inside the arena; ``avoid``: the moving-obstacle command check (its
rollouts include reversing, so it replaces the tracker's reversing from movers);
``brake``: speed limit toward static obstacles ahead; ``turn_guard``: no turning with a corner
against one."""

_PAPER: dict[str, Any] = {
    "apf.escape": False,
    "links.tall": False,
    "links.boundary": False,
    "avoid.enabled": False,
    "brake.enabled": False,
    "brake.turn_guard": False,
    "tracker.reverse_from_movers": True,
}


def _profile_overrides(profile: str) -> dict[str, Any]:
    if profile not in PROFILES:
        raise ValueError(f"unknown expert profile {profile!r}; valid: {list(PROFILES)}")
    out = dict(_PAPER)
    if profile == "default":
        for extra in ADDITIONS.values():
            out.update(extra)
    return out


def parameter_names() -> list[str]:
    """Every valid dotted parameter name, e.g. ``impedance.stiffness``."""
    return [f"{g}.{f.name}" for g, cls in GROUPS.items() for f in dataclasses.fields(cls)]


def _field_type(name: str) -> Any:
    group, _, attr = name.partition(".")
    cls = GROUPS.get(group)
    hints = typing.get_type_hints(cls) if cls is not None else {}
    if attr not in hints:
        valid = ", ".join(parameter_names())
        raise ValueError(f"unknown expert parameter {name!r}; valid: {valid}")
    return hints[attr]


_TRUE = ("1", "true", "yes", "on")
_FALSE = ("0", "false", "no", "off")


def parse_override(name: str, text: str) -> Any:
    """The value of parameter ``name`` written as ``text`` (converted by the field's type:
    float, int, bool, str, tuple of floats); ValueError naming the field on bad text."""
    kind = _field_type(name)
    raw = text.strip()
    try:
        if kind is bool:
            low = raw.lower()
            if low not in _TRUE + _FALSE:
                raise ValueError(f"expected one of {_TRUE + _FALSE}")
            return low in _TRUE
        if kind is int:
            return int(raw)
        if kind is float:
            return float(raw)
        if kind is str:
            return raw
        if typing.get_origin(kind) is tuple:
            parts = [p for p in re.split(r"[,;/\s]+", raw.strip("()[] ")) if p]
            return tuple(float(p) for p in parts)
    except ValueError as exc:
        raise ValueError(f"expert parameter {name}: cannot read {text!r} ({exc})") from None
    raise ValueError(f"expert parameter {name}: unsupported type {kind}")


def _typed(name: str, value: Any) -> Any:
    """``value`` checked (and strings converted) for the type of parameter ``name``."""
    kind = _field_type(name)
    if isinstance(value, str) and kind is not str:
        return parse_override(name, value)
    if kind is bool:
        if not isinstance(value, bool):
            raise ValueError(f"expert parameter {name}: expected a bool, got {value!r}")
        return value
    if kind in (int, float):
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ValueError(f"expert parameter {name}: expected a number, got {value!r}")
        if kind is int and value != int(value):
            raise ValueError(f"expert parameter {name}: expected an integer, got {value!r}")
        return kind(value)
    if kind is str:
        if not isinstance(value, str):
            raise ValueError(f"expert parameter {name}: expected a string, got {value!r}")
        return value
    try:
        return tuple(float(v) for v in value)
    except (TypeError, ValueError):
        raise ValueError(f"expert parameter {name}: expected numbers, got {value!r}") from None


def resolve_profile(
    profile: str = "default", overrides: Mapping[str, Any] | None = None
) -> ExpertConfig:
    """The ``ExpertConfig`` of ``profile`` with dotted ``overrides`` applied on top."""
    merged = _profile_overrides(profile)
    for name, value in (overrides or {}).items():
        merged[name] = _typed(name, value)
    by_group: dict[str, dict[str, Any]] = {}
    for name, value in merged.items():
        _field_type(name)
        group, _, attr = name.partition(".")
        by_group.setdefault(group, {})[attr] = value
    parts = {}
    for group, cls in GROUPS.items():
        try:
            parts[group] = cls(**by_group.get(group, {}))
        except ValueError as exc:
            raise ValueError(f"expert profile {profile!r}: {exc}") from None
    return ExpertConfig(**parts)
