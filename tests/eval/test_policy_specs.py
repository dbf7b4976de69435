"""The policy SPEC grammar ``expert|cbs[:PROFILE][,NAME=VALUE...]``: parsing, errors,
canonical text, one team per SPEC, and end to end through ``python -m eval``."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

import hetswarm_marl
from agents.cbs.bench import clearance
from eval import policies
from eval.cli import main
from eval.policies import (
    PolicyError,
    build_team,
    canonical_spec,
    is_path_spec,
    parse_assignments,
    parse_spec,
)
from eval.store import EPISODES
from hetswarm_marl.scenarios.builtin import load_builtin

AGENTS = ["drone_0", "rover_0"]


def test_cbs_spec_with_profile_and_typed_overrides():
    spec = parse_spec("cbs:paper,grid.resolution=0.2,cbs.connectivity_2d=4")
    assert (spec.kind, spec.profile) == ("cbs", "paper")
    assert dict(spec.overrides) == {"grid.resolution": 0.2, "cbs.connectivity_2d": 4}
    assert type(dict(spec.overrides)["cbs.connectivity_2d"]) is int
    assert spec.text == "cbs:paper,cbs.connectivity_2d=4,grid.resolution=0.2"


def test_expert_spec_with_profile_and_override():
    spec = parse_spec("expert:paper,impedance.stiffness=1")
    assert (spec.kind, spec.profile) == ("expert", "paper")
    assert dict(spec.overrides) == {"impedance.stiffness": 1.0}
    assert spec.text == "expert:paper,impedance.stiffness=1.0"


@pytest.mark.parametrize(
    ("a", "b"),
    [
        ("expert", "expert:default"),
        ("cbs", " cbs:default "),
        (
            "cbs,grid.margin=0.5,grid.resolution=0.2",
            "cbs:default,grid.resolution=.20,grid.margin=0.5",
        ),
        ("cbs,grid.inflate_boundary=false", "cbs, grid.inflate_boundary = OFF"),
        ("expert:paper,impedance.stiffness=1.0", "expert:paper,impedance.stiffness=1"),
    ],
)
def test_equal_specs_have_one_canonical_text(a, b):
    assert canonical_spec(a) == canonical_spec(b)
    assert canonical_spec(canonical_spec(a)) == canonical_spec(a), "canonical text reparses"


def test_different_parameters_have_different_texts():
    texts = {canonical_spec(s) for s in ("cbs", "cbs:paper", "cbs,grid.margin=0.2", "expert")}
    assert len(texts) == 4


def test_assignments_are_canonical():
    out = parse_assignments(
        ["drone_0=expert:default", "rover_0=cbs:paper,grid.resolution=0.25"], AGENTS
    )
    assert out == {"drone_0": "expert", "rover_0": "cbs:paper,grid.resolution=0.25"}


@pytest.mark.parametrize(
    ("text", "words"),
    [
        ("cbs:fast", ["unknown cbs profile 'fast'", "default, paper"]),
        ("expert:fast", ["unknown expert profile 'fast'", "paper", "default"]),
        (
            "cbs,grid.res=0.1",
            ["unknown cbs parameter 'grid.res'", "grid.resolution", "grid.margin"],
        ),
        ("expert,impedance.stiff=1", ["unknown expert parameter", "impedance.stiffness"]),
        ("cbs,grid.resolution=fine", ["grid.resolution", "a number", "'fine'"]),
        ("cbs,cbs.max_nodes=1.5", ["cbs.max_nodes", "integer"]),
        ("cbs,grid.resolution=-1", ["GridParams.resolution must be a finite cell size >= 0.02 m"]),
        ("cbs,grid.margin", ["NAME=VALUE", "'grid.margin'"]),
        ("expert:default,apf.k_att=inf", ["'apf.k_att' must be a finite number", "'inf'"]),
        ("expert,apf.k_att=nan", ["'apf.k_att' must be a finite number", "'nan'"]),
        ("expert,apf.kz=" + "9" * 400, ["'apf.kz' must be a finite number"]),
        ("cbs,grid.margin=0.1,grid.margin=0.2", ["'grid.margin' given twice"]),
        ("cbs:", ["empty profile"]),
        ("zero:paper", ["'zero' takes no profile or parameters"]),
        ("bogus", ["unknown policy spec 'bogus'", "expert[:PROFILE]", "cbs[:PROFILE]"]),
    ],
)
def test_bad_specs_say_what_is_wrong(text, words):
    with pytest.raises(PolicyError) as exc:
        parse_spec(text)
    assert isinstance(exc.value, ValueError)
    for word in words:
        assert word in str(exc.value), (word, str(exc.value))


def test_is_path_spec():
    assert not any(map(is_path_spec, ["expert", "expert:paper", "cbs,grid.margin=1", "zero"]))
    assert is_path_spec("runs/train/x") and is_path_spec("models/a.zip")


def test_agents_with_different_specs_get_their_own_teams(monkeypatch):
    calls = []

    def fake_factory(env, profile="default", overrides=None):
        calls.append((profile, dict(overrides or {})))
        return {a: (profile, len(calls), a) for a in AGENTS}

    real = policies._hook
    monkeypatch.setattr(policies, "_hook", lambda k: fake_factory if k == "expert" else real(k))
    space = type("Space", (), {"shape": (2,)})()
    env = type("Env", (), {"action_space": lambda self, agent: space})()
    team = build_team(env, {"drone_0": "expert:paper", "rover_0": "expert"}, None, 0)
    assert team == {"drone_0": ("paper", 1, "drone_0"), "rover_0": ("default", 2, "rover_0")}
    calls.clear()
    shared = build_team(env, {"drone_0": "expert:paper", "rover_0": "expert:paper"}, None, 0)
    assert len(calls) == 1 and shared["drone_0"][1] == shared["rover_0"][1], "one shared team"
    calls.clear()
    tuned = {"drone_0": "expert:paper", "rover_0": "expert:paper,impedance.stiffness=2"}
    build_team(env, tuned, None, 0)
    assert calls == [("paper", {}), ("paper", {"impedance.stiffness": 2.0})]


def test_cbs_specs_configure_each_agents_plan():
    spec = load_builtin("paper-static-a")
    env = hetswarm_marl.parallel_env(scenario=spec)
    try:
        env.reset(seed=0)
        team = build_team(env, {"drone_0": "cbs:paper", "rover_0": "cbs"}, spec, 0)
        wide = build_team(env, {"drone_0": "cbs", "rover_0": "cbs,grid.margin=0.3"}, spec, 0)
    finally:
        env.close()
    drone = clearance(spec, team["drone_0"].route.line.points, "air")
    rover = clearance(spec, team["rover_0"].route.line.points, "ground")
    assert drone > 0.74 and rover < 0.4, "the drone's plan is cbs:paper's, the rover's cbs's"
    assert clearance(spec, wide["rover_0"].route.line.points, "ground") > 0.5
    assert team["drone_0"].layer is not team["rover_0"].layer


def _records(out: Path) -> list[dict]:
    return [json.loads(line) for line in (out / EPISODES).read_text().splitlines()]


def test_mixed_expert_specs_end_to_end_and_resume(tmp_path, short_scenarios, capsys):
    out = tmp_path / "mixed"
    argv = ["--scenario", short_scenarios[0], "--workers", "1", "--no-figures", "--no-progress"]
    argv += ["--out", str(out)]
    mixed = ["--policy", "drone_0=expert:paper", "--policy", "rover_0=expert,impedance.stiffness=1"]
    assert main(argv + mixed) == 0
    (rec,) = _records(out)
    assert rec["policies"] == "drone_0=expert:paper,rover_0=expert,impedance.stiffness=1.0"
    assert rec["drone_0.path_length_m"] > 0.3
    capsys.readouterr()
    same = [
        "--policy",
        "drone_0=expert:paper",
        "--policy",
        "rover_0=expert:default,impedance.stiffness=1.0",
    ]
    assert main(argv + same) == 0
    assert "(0 run now" in capsys.readouterr().out, "the same SPECs written differently resume"
    other = ["--policy", "drone_0=expert:paper", "--policy", "rover_0=expert,impedance.stiffness=2"]
    with pytest.raises(SystemExit) as exc:
        main(argv + other)
    assert exc.value.code == 2
    assert "different arguments" in capsys.readouterr().err
    assert len(_records(out)) == 1


def test_bad_spec_on_the_command_line_lists_the_names(tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        main(
            ["--policy", "drone_0=cbs,grid.res=0.2", "--out", str(tmp_path / "x"), "--no-progress"]
        )
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert "drone_0" in err and "grid.res" in err and "grid.resolution" in err


def test_list_policies_shows_profiles_and_names(capsys):
    assert main(["--list-policies"]) == 0
    text = capsys.readouterr().out
    for word in ("cbs profiles", "paper", "grid.resolution", "expert parameters", "impedance."):
        assert word in text, word


def test_expert_check_drives_drones_only():
    assert parse_spec("expert+check").kind == "expert+check"
    assert not is_path_spec("expert+check")
    assert parse_assignments(["drone_0=expert+check"], AGENTS) == {
        "drone_0": "expert+check",
        "rover_0": "expert",
    }
    with pytest.raises(PolicyError, match="'expert\\+check' takes no profile"):
        parse_spec("expert+check:paper")
    with pytest.raises(PolicyError, match="rover_0.*drone agents"):
        parse_assignments(["rover_0=expert+check"], AGENTS)


def test_expert_check_end_to_end(tmp_path, short_scenarios):
    out = tmp_path / "checked"
    argv = ["--scenario", short_scenarios[0], "--workers", "1", "--no-figures", "--no-progress"]
    assert main(argv + ["--out", str(out), "--policy", "drone_0=expert+check"]) == 0
    (rec,) = _records(out)
    assert rec["policies"] == "drone_0=expert+check,rover_0=expert"
    assert rec["drone_0.path_length_m"] > 0.3
