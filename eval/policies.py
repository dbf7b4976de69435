"""Policy SPEC strings -> ``agents.base.Policy`` objects, resolved lazily.

A SPEC is one of

- ``expert[:PROFILE][,NAME=VALUE...]``: ``agents.expert.make_expert_team`` with a named profile
  (``agents.expert.profiles.PROFILES``, default ``default``) and overrides by dotted parameter
  name, e.g. ``expert:paper,impedance.stiffness=1.0``;
- ``cbs[:PROFILE][,NAME=VALUE...]``: ``agents.cbs.make_cbs_team`` (planned per scenario), e.g.
  ``cbs:paper,grid.resolution=0.25``;
- ``expert+check``: the expert with ``agents.residual.threat_check``'s scripted fast-obstacle
  check on every drone (drones only; the rovers of its team run the expert);
- ``zero``, ``random``;
- a path to a training run or model, or an ensemble folder of models (``ensemble.yaml``:
  ``agents.ensemble``), loaded by ``agents.sb3.load_policy(path, env, agent)``.

Values are converted by the parameter's annotated type. Every SPEC has one canonical text
(``canonical_spec``): the default profile is left out, overrides are sorted by name and values
written in one form, so ``expert`` == ``expert:default`` and ``cbs,b=1,a=2`` == ``cbs,a=2,b=1``.
Run identities and records use it. Agents whose SPECs are equal share one team. Optional
packages are imported only when a SPEC needs them, and a missing one gives a ``PolicyError``
saying what is missing.
"""

from __future__ import annotations

import importlib
import logging
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np

from agents.base import Policy, RandomPolicy, ZeroPolicy

log = logging.getLogger(__name__)

CONFIGURABLE = ("expert", "cbs")
"""SPEC kinds that take ``[:PROFILE][,NAME=VALUE...]``."""
CHECKED = "expert+check"
"""The expert drone with the scripted fast-obstacle check (drone agents only)."""
NAMED_SPECS = ("expert", "cbs", CHECKED, "zero", "random")
DEFAULT_SPEC = "expert"
DEFAULT_PROFILE = "default"
_HOOKS = {  # kind -> (modules tried in turn, attribute)
    "expert": (("agents.expert",), "make_expert_team"),
    "cbs": (("agents.cbs", "agents.cbs.team"), "make_cbs_team"),
    "path": (("agents.sb3",), "load_policy"),
    CHECKED: (("agents.residual.threat_check",), "make_threat_check_team"),
}
_PROFILE_MODULES = {"expert": "agents.expert.profiles", "cbs": "agents.cbs.profiles"}
"""kind -> the module with its ``PROFILES``, ``parameter_names``, ``parse_override`` and
``resolve_profile``."""
_loaded: dict[tuple[str, str, int], Policy] = {}


class PolicyError(ValueError):
    """A bad or unavailable policy SPEC (the message lists the valid choices)."""


@dataclass(frozen=True)
class PolicySpec:
    """A parsed SPEC. ``kind``: expert, cbs, zero, random or path."""

    kind: str
    profile: str = DEFAULT_PROFILE
    """Named profile (expert and cbs)."""
    overrides: tuple[tuple[str, Any], ...] = ()
    """``(dotted name, typed value)`` pairs, sorted by name (expert and cbs)."""
    path: str = ""
    """The model path (kind ``path``)."""
    value_texts: tuple[str, ...] = ()
    """Canonical text of each override value, in ``overrides`` order."""

    @property
    def text(self) -> str:
        """The canonical SPEC text."""
        if self.kind == "path":
            return self.path
        head = self.kind if self.profile == DEFAULT_PROFILE else f"{self.kind}:{self.profile}"
        items = [f"{n}={t}" for (n, _), t in zip(self.overrides, self.value_texts, strict=True)]
        return ",".join([head, *items])

    @property
    def is_default(self) -> bool:
        """The kind's default profile without overrides."""
        return self.profile == DEFAULT_PROFILE and not self.overrides


def valid_specs_text() -> str:
    return (
        "expert[:PROFILE][,NAME=VALUE...], cbs[:PROFILE][,NAME=VALUE...], expert+check (drones), "
        "zero, random, "
        "or a path to a training run/model or an ensemble folder (ensemble.yaml) "
        "(--list-policies shows the profiles and NAMEs)"
    )


def policy_parameters_text() -> str:
    """The profiles and dotted parameter names of every configurable SPEC kind."""
    lines = [f"SPEC: {valid_specs_text()}", ""]
    for kind in CONFIGURABLE:
        try:
            module = _profiles(kind)
        except PolicyError as exc:
            lines += [f"{kind}: {exc}", ""]
            continue
        lines.append(
            f"{kind} profiles (without one: {DEFAULT_PROFILE}): {', '.join(module.PROFILES)}"
        )
        lines.append(f"{kind} parameters:")
        lines += [f"  {name}" for name in module.parameter_names()]
        lines.append("")
    lines.append("e.g. rover_0=expert:paper,impedance.stiffness=1.0 or drone_0=cbs,grid.margin=0.5")
    return "\n".join(lines)


def parse_spec(text: str) -> PolicySpec:
    """Parse and check a SPEC (``PolicyError`` naming the SPEC and listing the valid choices;
    for expert and cbs the whole configuration is resolved once, so bad values fail here)."""
    text = text.strip()
    head, *items = (part.strip() for part in text.split(","))
    kind, colon, profile = (s.strip() for s in head.partition(":"))
    if kind in CONFIGURABLE:
        return _parse_configurable(text, kind, profile if colon else DEFAULT_PROFILE, items)
    if kind in NAMED_SPECS:
        if text != kind:
            raise PolicyError(f"policy {kind!r} takes no profile or parameters, got {text!r}")
        return PolicySpec(kind)
    if not text or not Path(text).exists():
        raise PolicyError(f"unknown policy spec {text!r}; valid: {valid_specs_text()}")
    return PolicySpec("path", path=text)


def canonical_spec(text: str) -> str:
    """The canonical text of a SPEC (see the module docstring)."""
    return parse_spec(text).text


def is_path_spec(text: str) -> bool:
    """A SPEC that names a model path (not expert, cbs, zero or random in any form)."""
    head = text.strip().split(",", 1)[0].partition(":")[0].strip()
    return head not in NAMED_SPECS


def check_spec(spec: str) -> None:
    """Raise ``PolicyError`` unless ``spec`` names a policy that can be built here."""
    parsed = parse_spec(spec)
    if parsed.kind in _HOOKS:
        _hook(parsed.kind)


def check_agent(agent: str, spec: str) -> None:
    """Raise ``PolicyError`` if ``spec`` cannot drive ``agent`` (``expert+check``: drones only)."""
    if spec == CHECKED and not agent.startswith("drone"):
        raise PolicyError(f"policy {CHECKED!r} is for drone agents, not {agent!r}")


def parse_assignments(items: Sequence[str], agents: Sequence[str]) -> dict[str, str]:
    """``["drone_0=expert", ...]`` -> ``{agent: canonical SPEC}`` for every agent (default:
    expert)."""
    out = dict.fromkeys(agents, DEFAULT_SPEC)
    for item in items:
        agent, sep, spec = item.partition("=")
        agent, spec = agent.strip(), spec.strip()
        if not sep or not agent or not spec:
            raise PolicyError(f"--policy expects AGENT=SPEC, got {item!r}; agents: {list(agents)}")
        if agent not in out:
            raise PolicyError(f"unknown agent {agent!r}; valid: {list(agents)}")
        try:
            out[agent] = canonical_spec(spec)
            check_agent(agent, out[agent])
        except PolicyError as exc:
            raise PolicyError(f"--policy {agent}: {exc}") from exc
    for spec in set(out.values()):
        check_spec(spec)
    return out


def preflight(assignment: Mapping[str, str], make_env: Callable[[], Any]) -> None:
    """Load every model-path policy once on an env from ``make_env`` so that a bad model fails
    before the run starts (``PolicyError``); named policies need no check."""
    paths = [(a, s) for a, s in assignment.items() if is_path_spec(s)]
    if not paths:
        return
    env = make_env()
    try:
        for agent, spec in paths:
            try:
                _hook("path")(spec, env, agent)
            except (ValueError, OSError) as exc:
                raise PolicyError(f"policy {spec!r} for {agent}: {exc}") from exc
    finally:
        env.close()


def policies_key(assignment: Mapping[str, str]) -> str:
    """Canonical text of an assignment, e.g. ``"drone_0=expert,rover_0=zero"``."""
    return ",".join(f"{a}={canonical_spec(s)}" for a, s in assignment.items())


def no_plan_errors() -> tuple[type[BaseException], ...]:
    """Exceptions that mean "this policy has no plan for the scenario" (an episode failure)."""
    try:
        from agents.cbs.errors import PlanningError
    except ImportError:
        return ()
    return (PlanningError,)


def build_team(
    env: Any, assignment: Mapping[str, str], scenario: Any, seed: int
) -> dict[str, Policy]:
    """One policy per agent for the coming episode (call after ``env.reset``). Agents with the
    same (canonical) expert or cbs SPEC share one team; different SPECs get their own."""
    teams: dict[str, dict[str, Policy]] = {}
    out: dict[str, Policy] = {}
    for i, (agent, text) in enumerate(assignment.items()):
        spec = parse_spec(text)
        dim = int(env.action_space(agent).shape[0])
        if spec.kind == "zero":
            out[agent] = ZeroPolicy(dim)
        elif spec.kind == "random":
            out[agent] = RandomPolicy(dim, seed=_agent_seed(seed, i))
        elif spec.kind in CONFIGURABLE or spec.kind == CHECKED:
            check_agent(agent, spec.text)
            if spec.text not in teams:
                teams[spec.text] = _make_team(spec, env, scenario)
            out[agent] = teams[spec.text][agent]
        else:
            out[agent] = _load(spec.path, env, agent)
    return out


def _make_team(spec: PolicySpec, env: Any, scenario: Any) -> dict[str, Policy]:
    factory = _hook(spec.kind)
    args = (env,) if spec.kind in ("expert", CHECKED) else (env, scenario)
    if spec.is_default:
        return factory(*args)
    return factory(*args, profile=spec.profile, overrides=dict(spec.overrides))


def _parse_configurable(text: str, kind: str, profile: str, items: list[str]) -> PolicySpec:
    if not profile:
        raise PolicyError(f"policy {text!r}: empty profile after ':'")
    if profile == DEFAULT_PROFILE and not items and kind == "expert":
        return PolicySpec(kind)  # today's expert, with or without the profiles module
    module = _profiles(kind)
    if profile not in module.PROFILES:
        raise PolicyError(
            f"policy {text!r}: unknown {kind} profile {profile!r}; "
            f"valid: {', '.join(module.PROFILES)}"
        )
    values = _overrides(text, kind, module, items)
    try:
        module.resolve_profile(profile, values)
    except ValueError as exc:
        raise PolicyError(f"policy {text!r}: {exc}") from exc
    names = sorted(values)
    return PolicySpec(
        kind,
        profile,
        tuple((n, values[n]) for n in names),
        value_texts=tuple(_value_text(module, n, values[n]) for n in names),
    )


def _overrides(text: str, kind: str, module: ModuleType, items: list[str]) -> dict[str, Any]:
    valid = module.parameter_names()
    values: dict[str, Any] = {}
    for item in items:
        name, sep, value = (s.strip() for s in item.partition("="))
        if not sep or not name or not value:
            raise PolicyError(f"policy {text!r}: expected NAME=VALUE after ',', got {item!r}")
        if name not in valid:
            raise PolicyError(
                f"policy {text!r}: unknown {kind} parameter {name!r}; valid: {', '.join(valid)}"
            )
        if name in values:
            raise PolicyError(f"policy {text!r}: parameter {name!r} given twice")
        try:
            values[name] = module.parse_override(name, value)
        except ValueError as exc:
            raise PolicyError(f"policy {text!r}: {exc}") from exc
        if not _finite(values[name]):
            raise PolicyError(
                f"policy {text!r}: parameter {name!r} must be a finite number, got {value!r:.40}"
            )
    return values


def _finite(value: Any) -> bool:
    """False for a float (or a tuple holding one) that is NaN or infinite."""
    if isinstance(value, tuple):
        return all(_finite(v) for v in value)
    return not isinstance(value, float) or math.isfinite(value)


def _value_text(module: ModuleType, name: str, value: Any) -> str:
    """One written form of a typed value, which ``parse_override`` reads back to it."""
    if isinstance(value, bool):
        text = "true" if value else "false"
    elif value is None:
        text = "none"
    elif isinstance(value, tuple):
        text = ";".join(repr(v) for v in value)
    else:
        text = repr(value) if isinstance(value, float) else str(value)
    if module.parse_override(name, text) != value:
        raise PolicyError(f"{name}={value!r} has no canonical text that reads back to it")
    return text


def _profiles(kind: str) -> ModuleType:
    name = _PROFILE_MODULES[kind]
    try:
        return importlib.import_module(name)
    except ImportError as exc:
        raise PolicyError(
            f"{kind} profiles and parameters need {name}, which is not available here ({exc})"
        ) from exc


def _hook(kind: str) -> Callable[..., Any]:
    modules, attr = _HOOKS[kind]
    errors = []
    for module in modules:
        try:
            return getattr(importlib.import_module(module), attr)
        except (ImportError, AttributeError) as exc:
            errors.append(f"{module}: {exc}")
    name = "a model path" if kind == "path" else repr(kind)
    raise PolicyError(
        f"policy {name} needs {modules[0]}.{attr}, which is not available here "
        f"({'; '.join(errors)})"
    )


def _agent_seed(seed: int, index: int) -> int:
    return int(np.random.SeedSequence([seed, index]).generate_state(1)[0])


def _load(path: str, env: Any, agent: str) -> Policy:
    key = (path, agent, id(env))
    if key not in _loaded:
        log.info("loading %s for %s", path, agent)
        _loaded[key] = _hook("path")(path, env, agent)
    return _loaded[key]
