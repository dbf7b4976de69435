"""Expert profiles: the paper's controller, the default one, dotted parameter names, overrides
as Python values or command-line strings, and clear errors."""

from __future__ import annotations

import dataclasses

import pytest

import hetswarm_marl
from agents.expert import make_expert_team
from agents.expert.profiles import (
    ADDITIONS,
    GROUPS,
    PROFILES,
    ExpertConfig,
    parameter_names,
    parse_override,
    resolve_profile,
)


def test_the_two_profiles_exist_and_default_is_paper_with_every_addition():
    assert PROFILES == ("paper", "default")
    everything = {k: v for extra in ADDITIONS.values() for k, v in extra.items()}
    assert resolve_profile("default") == resolve_profile("paper", everything)
    assert resolve_profile("paper") != resolve_profile("default")


def test_paper_profile_has_no_addition_switched_on():
    paper = resolve_profile("paper")
    assert not paper.apf.escape
    assert not (paper.avoid.enabled or paper.brake.enabled or paper.brake.turn_guard)
    assert not (paper.links.tall or paper.links.boundary)
    assert paper.impedance.mode == "paper" and paper.formation.frame == "path"


@pytest.mark.parametrize("name", sorted(ADDITIONS))
def test_each_addition_switches_on_alone_over_paper(name):
    paper = resolve_profile("paper")
    one = resolve_profile("paper", ADDITIONS[name])
    changed = [
        f"{g}.{f.name}"
        for g in GROUPS
        for f in dataclasses.fields(GROUPS[g])
        if getattr(getattr(one, g), f.name) != getattr(getattr(paper, g), f.name)
    ]
    assert sorted(changed) == sorted(ADDITIONS[name]), changed


def test_parameter_names_cover_every_group_field():
    names = parameter_names()
    for expected in (
        "impedance.stiffness",
        "impedance.mode",
        "apf.k_att",
        "links.r_imp",
        "tracker.cruise_speed",
        "formation.offset",
        "avoid.enabled",
        "brake.enabled",
    ):
        assert expected in names
    assert len(names) == sum(len(dataclasses.fields(c)) for c in GROUPS.values())
    assert set(GROUPS) == {f.name for f in dataclasses.fields(ExpertConfig)}


def test_overrides_apply_on_top_of_the_profile():
    conf = resolve_profile("paper", {"impedance.stiffness": 4, "avoid.enabled": True})
    assert conf.impedance.stiffness == 4.0 and isinstance(conf.impedance.stiffness, float)
    assert conf.avoid.enabled and not conf.brake.enabled


def test_string_overrides_are_converted_by_the_field_type():
    assert parse_override("impedance.stiffness", " 2.5 ") == 2.5
    assert parse_override("avoid.samples", "8") == 8
    assert parse_override("brake.enabled", "off") is False
    assert parse_override("apf.escape", "True") is True
    assert parse_override("impedance.mode", "reference") == "reference"
    assert parse_override("formation.offset", "0;-0.7") == (0.0, -0.7)
    assert parse_override("formation.offset", "(0.1, 0.2)") == (0.1, 0.2)
    assert parse_override("avoid.speeds", "0.6/0.3/0") == (0.6, 0.3, 0.0)
    conf = resolve_profile("default", {"impedance.damping": "3", "links.tall": "no"})
    assert conf.impedance.damping == 3.0 and not conf.links.tall


@pytest.mark.parametrize(
    ("name", "text"),
    [("impedance.stiffness", "stiff"), ("avoid.samples", "2.5"), ("brake.enabled", "maybe")],
)
def test_bad_text_names_the_field(name, text):
    with pytest.raises(ValueError, match=name.replace(".", r"\.")):
        parse_override(name, text)


def test_unknown_names_and_profiles_list_the_valid_ones():
    with pytest.raises(ValueError, match="impedance.stiffness"):
        resolve_profile("paper", {"impedance.stifness": 1.0})
    with pytest.raises(ValueError, match="valid"):
        parse_override("nogroup.x", "1")
    with pytest.raises(ValueError, match="paper"):
        resolve_profile("papr")


@pytest.mark.parametrize(
    ("overrides", "field"),
    [
        ({"impedance.mass": -1.0}, "mass"),
        ({"impedance.mode": "spring"}, "mode"),
        ({"formation.frame": "polar"}, "frame"),
        ({"apf.escape": 1}, "apf.escape"),
        ({"impedance.stiffness": True}, "impedance.stiffness"),
    ],
)
def test_bad_values_name_the_field(overrides, field):
    with pytest.raises(ValueError, match=field):
        resolve_profile("default", overrides)


def test_team_uses_the_profile_and_overrides():
    env = hetswarm_marl.parallel_env(scenario="paper-static-a")
    try:
        paper = make_expert_team(env, "paper", {"impedance.stiffness": 4.0})
        assert paper["rover_0"].impedance.stiffness == 4.0
        assert not paper["rover_0"].links_params.tall and not paper["drone_0"].params.escape
        default = make_expert_team(env)
        assert default["rover_0"].links_params.tall and default["drone_0"].params.escape
        faithful = make_expert_team(env, paper_faithful=True)
        assert faithful["rover_0"].avoid == paper["rover_0"].avoid
        with pytest.raises(ValueError, match="paper_faithful"):
            make_expert_team(env, "other", paper_faithful=True)
        with pytest.raises(ValueError, match="valid"):
            make_expert_team(env, "fast")
    finally:
        env.close()
