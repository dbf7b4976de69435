"""The name tables of the integer info codes and the helpers that decode them."""

from __future__ import annotations

import numpy as np
import pytest

import hetswarm_marl
from hetswarm_marl import (
    COLLISION_KINDS,
    TERMINATION_REASONS,
    collision_kind_code,
    collision_kind_name,
    termination_reason_code,
    termination_reason_name,
)


def test_tables_start_with_none_and_round_trip():
    assert TERMINATION_REASONS[0] is None and COLLISION_KINDS[0] is None
    assert set(TERMINATION_REASONS[1:]) == {
        "goal",
        "collision",
        "out_of_arena",
        "link_broken",
        "time_limit",
    }
    assert set(COLLISION_KINDS[1:]) == {"tall", "low", "drone", "rover", "ground"}
    for code, name in enumerate(TERMINATION_REASONS):
        assert termination_reason_name(code) == name
        assert termination_reason_code(name) == code
    for code, name in enumerate(COLLISION_KINDS):
        assert collision_kind_name(code) == name
        assert collision_kind_code(name) == code


def test_codes_from_numpy_and_tensor_libraries_decode():
    # TorchRL hands infos back as float32 tensors, SB3 / numpy as numpy scalars
    assert termination_reason_name(np.int64(1)) == "goal"
    assert termination_reason_name(np.float32(5.0)) == "time_limit"
    assert collision_kind_name(np.array(2)) == "low"
    assert collision_kind_name(3.0) == "drone"


@pytest.mark.parametrize("code", [-1, 6, 2.5, float("nan"), float("inf"), True, "goal", None])
def test_unknown_termination_codes_raise_naming_the_code(code):
    with pytest.raises(ValueError, match="unknown termination_reason code") as err:
        termination_reason_name(code)
    assert "0: None, 1: goal" in str(err.value)


def test_unknown_collision_code_and_names_raise():
    with pytest.raises(ValueError, match=r"unknown collided_with code 9; codes are 0\.\.5"):
        collision_kind_name(9)
    with pytest.raises(ValueError, match="unknown collided_with name 'wall'"):
        collision_kind_code("wall")
    with pytest.raises(ValueError, match="unknown termination_reason name 'crash'"):
        termination_reason_code("crash")


def test_a_huge_code_gives_a_short_message():
    with pytest.raises(ValueError) as err:
        termination_reason_name(10**5000)
    assert len(str(err.value)) < 300 and "bits" in str(err.value)


def test_info_keys_are_exported():
    assert "termination_reason" in hetswarm_marl.INFO_KEYS
    assert "link_valid" in hetswarm_marl.INFO_KEYS and "clearance_valid" in hetswarm_marl.INFO_KEYS
