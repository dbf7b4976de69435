"""Policy SPEC strings -> ``agents.base.Policy`` objects, resolved lazily.

A SPEC is ``expert`` (``agents.expert.make_expert_team``), ``cbs`` (``agents.cbs.make_cbs_team``,
planned per scenario), ``zero``, ``random`` or a path to a training run or model
(``agents.sb3.load_policy(path, env, agent)``). Optional packages are imported only when a SPEC
needs them, and a missing one gives a ``PolicyError`` saying what is missing.
"""

from __future__ import annotations

import importlib
import logging
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from agents.base import Policy, RandomPolicy, ZeroPolicy

log = logging.getLogger(__name__)

NAMED_SPECS = ("expert", "cbs", "zero", "random")
DEFAULT_SPEC = "expert"
_HOOKS = {  # kind -> (modules tried in turn, attribute)
    "expert": (("agents.expert",), "make_expert_team"),
    "cbs": (("agents.cbs", "agents.cbs.team"), "make_cbs_team"),
    "path": (("agents.sb3",), "load_policy"),
}
_loaded: dict[tuple[str, str, int], Policy] = {}


class PolicyError(ValueError):
    """A bad or unavailable policy SPEC (the message lists the valid choices)."""


def valid_specs_text() -> str:
    return ", ".join(NAMED_SPECS) + ", or a path to a training run/model"


def check_spec(spec: str) -> None:
    """Raise ``PolicyError`` unless ``spec`` names a policy that can be built here."""
    if spec not in NAMED_SPECS and not Path(spec).exists():
        raise PolicyError(f"unknown policy spec {spec!r}; valid: {valid_specs_text()}")
    kind = spec if spec in NAMED_SPECS else "path"
    if kind in _HOOKS:
        _hook(kind)


def parse_assignments(items: Sequence[str], agents: Sequence[str]) -> dict[str, str]:
    """``["drone_0=expert", ...]`` -> ``{agent: spec}`` for every agent (default: expert)."""
    out = dict.fromkeys(agents, DEFAULT_SPEC)
    for item in items:
        agent, sep, spec = item.partition("=")
        agent, spec = agent.strip(), spec.strip()
        if not sep or not agent or not spec:
            raise PolicyError(f"--policy expects AGENT=SPEC, got {item!r}; agents: {list(agents)}")
        if agent not in out:
            raise PolicyError(f"unknown agent {agent!r}; valid: {list(agents)}")
        out[agent] = spec
    for spec in set(out.values()):
        check_spec(spec)
    return out


def preflight(assignment: Mapping[str, str], make_env: Callable[[], Any]) -> None:
    """Load every model-path policy once on an env from ``make_env`` so that a bad model fails
    before the run starts (``PolicyError``); named policies need no check."""
    paths = [(a, s) for a, s in assignment.items() if s not in NAMED_SPECS]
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
    return ",".join(f"{a}={s}" for a, s in assignment.items())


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
    """One policy per agent for the coming episode (call after ``env.reset``)."""
    teams: dict[str, dict[str, Policy]] = {}
    out: dict[str, Policy] = {}
    for i, (agent, spec) in enumerate(assignment.items()):
        dim = int(env.action_space(agent).shape[0])
        if spec == "zero":
            out[agent] = ZeroPolicy(dim)
        elif spec == "random":
            out[agent] = RandomPolicy(dim, seed=_agent_seed(seed, i))
        elif spec == "expert":
            team = teams.get(spec) or teams.setdefault(spec, _hook("expert")(env))
            out[agent] = team[agent]
        elif spec == "cbs":
            team = teams.get(spec) or teams.setdefault(spec, _hook("cbs")(env, scenario))
            out[agent] = team[agent]
        else:
            out[agent] = _load(spec, env, agent)
    return out


def _agent_seed(seed: int, index: int) -> int:
    return int(np.random.SeedSequence([seed, index]).generate_state(1)[0])


def _load(path: str, env: Any, agent: str) -> Policy:
    key = (path, agent, id(env))
    if key not in _loaded:
        log.info("loading %s for %s", path, agent)
        _loaded[key] = _hook("path")(path, env, agent)
    return _loaded[key]
