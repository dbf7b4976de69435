"""Where the residual features live: with the learners, never in the env library."""

from __future__ import annotations

import ast
import importlib.util
import inspect
import subprocess
import sys
from pathlib import Path

import pytest

import agents.residual
from agents.base import Policy
from agents.residual import ResidualPolicy
from hetswarm_marl.wrappers import PartnerPolicy

ROOT = Path(__file__).resolve().parents[3]
MOVED = ("residual", "gate", "threat_view")


@pytest.mark.parametrize("name", MOVED)
def test_the_env_library_has_no_residual_modules(name):
    assert importlib.util.find_spec(f"hetswarm_marl.wrappers.{name}") is None


def test_the_env_library_exports_only_generic_views():
    import hetswarm_marl.wrappers as generic

    assert sorted(generic.__all__) == [
        "ActionRepeat",
        "PartnerPolicy",
        "REWARD_MODES",
        "SingleAgentEnv",
    ]
    for name in ("ResidualActionWrapper", "GatedRepeat", "ThreatGate", "ThreatView", "compose"):
        assert not hasattr(generic, name), name
        assert hasattr(agents.residual, name), name


def _imported_modules(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(), filename=str(path))
    names: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names |= {alias.name for alias in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module:
            names.add(node.module)
    return names


def test_no_module_of_the_env_library_imports_agents():
    offenders = [
        str(path.relative_to(ROOT))
        for path in sorted((ROOT / "hetswarm_marl").rglob("*.py"))
        if any(m == "agents" or m.startswith("agents.") for m in _imported_modules(path))
    ]
    assert offenders == []


def test_importing_the_env_library_and_its_views_loads_no_agents_module():
    code = (
        "import sys, hetswarm_marl, hetswarm_marl.wrappers; "
        "print(sorted(m for m in sys.modules if m == 'agents' or m.startswith('agents.')))"
    )
    done = subprocess.run(
        [sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "[]"


def _shape(protocol: type, method: str) -> list[tuple[str, object]]:
    params = inspect.signature(getattr(protocol, method)).parameters.values()
    return [(p.name, p.default) for p in params]


@pytest.mark.parametrize("method", ["predict", "reset"])
def test_the_partner_protocol_mirrors_the_one_policy_protocol(method):
    assert _shape(PartnerPolicy, method) == _shape(Policy, method)


def test_a_residual_policy_is_a_policy():
    from agents.base import ZeroPolicy

    assert isinstance(ResidualPolicy(ZeroPolicy(3), ZeroPolicy(3), 0.5), Policy)
