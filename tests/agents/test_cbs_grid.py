"""Rasterisation of scenarios into the CBS ground (2D) and air (3D) grids."""

from __future__ import annotations

import math

import numpy as np
import pytest

from agents.cbs.grid import GridParams, air_grid, altitude_levels, ground_grid
from hetswarm_marl.scenarios.spec import AgentSpec, Arena, ObstacleSpec, ScenarioSpec
from hetswarm_marl.sim.motion import Motion

ARENA = Arena(0.0, 4.0, -2.0, 2.0, 3.0)
PARAMS = GridParams(resolution=0.05, margin=0.08)


def _spec(*obstacles: ObstacleSpec) -> ScenarioSpec:
    ag = AgentSpec(start=(0.5, -1.5), goal=(3.5, 1.5))
    return ScenarioSpec("grid-test", (ag,), (ag,), tuple(obstacles), ARENA, flight_height_m=1.0)


def _occupied_at(grid, xy, z=None) -> bool:
    p = (*xy, z) if z is not None else xy
    return bool(grid.occupied[grid.world_to_cell(p)])


def test_cylinder_is_inflated_by_rover_radius_plus_margin():
    spec = _spec(ObstacleSpec("tall", (2.0, 0.0), radius=0.2))
    g = ground_grid(spec, PARAMS)
    infl = PARAMS.rover_radius + PARAMS.margin
    assert g.inflation == pytest.approx(infl)
    for ang in np.linspace(0, 2 * math.pi, 12, endpoint=False):
        u = np.array([math.cos(ang), math.sin(ang)])
        assert _occupied_at(g, (2.0, 0.0) + u * (0.2 + infl - 0.04)), "inside the inflated disc"
        assert not _occupied_at(g, (2.0, 0.0) + u * (0.2 + infl + 0.04)), "just outside it"
    # occupied area of the interior matches the inflated disc (boundary cells excluded)
    interior = g.occupied[10:-10, 10:-10].sum() * PARAMS.resolution**2
    assert interior == pytest.approx(math.pi * (0.2 + infl) ** 2, rel=0.05)


def test_low_obstacles_block_rovers_but_not_drones():
    spec = _spec(ObstacleSpec("low", (1.0, 0.0), radius=0.25), ObstacleSpec("tall", (3.0, 0.0)))
    g, a = ground_grid(spec, PARAMS), air_grid(spec, PARAMS)
    assert _occupied_at(g, (1.0, 0.0)) and _occupied_at(g, (3.0, 0.0))
    for z in a.z_levels:
        assert not _occupied_at(a, (1.0, 0.0), z), f"low obstacle in the air grid at z={z}"
        assert _occupied_at(a, (3.0, 0.0), z), f"tall obstacle missing from the air grid at z={z}"
    # the drone's inflation is its own radius + margin, much smaller than the rover's
    assert a.inflation == pytest.approx(PARAMS.drone_radius + PARAMS.margin)
    assert not _occupied_at(a, (3.0 + 0.2 + a.inflation + 0.04, 0.0), 1.0)
    assert _occupied_at(g, (3.0 + 0.2 + a.inflation + 0.04, 0.0))


def test_air_levels_contain_flight_height_and_clear_above_short_tall_obstacle():
    spec = _spec(ObstacleSpec("tall", (2.0, 0.0), height=1.6))
    a = air_grid(spec, PARAMS)
    assert 1.0 in a.z_levels
    assert min(a.z_levels) >= PARAMS.z_min
    assert max(a.z_levels) <= ARENA.z_max - a.inflation
    for z in a.z_levels:
        assert _occupied_at(a, (2.0, 0.0), z) == (z <= 1.6 + a.inflation), f"z={z}"
    assert altitude_levels(spec, PARAMS) == list(a.z_levels)


def test_box_obstacle_and_arena_boundary():
    spec = _spec(ObstacleSpec("tall", (2.0, 0.0), shape="box", half_extents=(0.5, 0.1)))
    g = ground_grid(spec, PARAMS)
    infl = g.inflation
    assert _occupied_at(g, (2.0 + 0.5 + infl - 0.04, 0.0))
    assert not _occupied_at(g, (2.0 + 0.5 + infl + 0.04, 0.0))
    assert _occupied_at(g, (2.0, 0.1 + infl - 0.04))
    assert not _occupied_at(g, (2.0, 0.1 + infl + 0.04))
    assert _occupied_at(g, (infl - 0.04, 1.0)), "cells within inflation of the arena edge"
    assert not _occupied_at(g, (infl + 0.04, 1.0))
    free_edges = ground_grid(spec, GridParams(resolution=0.05, inflate_boundary=False))
    assert not _occupied_at(free_edges, (0.01, 1.0))


def test_moving_obstacle_is_rasterised_where_it_is_at_time_t():
    motion = Motion("linear", speed=0.5, points=((1.0, 0.0), (3.0, 0.0)))
    spec = _spec(ObstacleSpec("tall", (1.0, 0.0), motion=motion))
    at0, at2 = ground_grid(spec, PARAMS, t=0.0), ground_grid(spec, PARAMS, t=2.0)
    assert _occupied_at(at0, (1.0, 0.0)) and not _occupied_at(at0, (2.0, 0.0))
    assert _occupied_at(at2, (2.0, 0.0)) and not _occupied_at(at2, (1.0, 0.0))


def test_world_cell_round_trip_and_paper_grid_size():
    spec = _spec()
    g, a = ground_grid(spec, PARAMS), air_grid(spec, PARAMS)
    assert g.shape == (80, 80) and a.shape[:2] == (80, 80)
    for p in [(0.01, -1.99), (1.234, 0.567), (3.99, 1.99)]:
        c = g.world_to_cell(p)
        assert np.allclose(g.cell_to_world(c), p, atol=PARAMS.resolution / 2 + 1e-9)
    c3 = a.world_to_cell((1.2, 0.3, 1.05))
    assert a.cell_to_world(c3)[2] == pytest.approx(1.0)
    with pytest.raises(ValueError, match="x, y, z"):
        a.world_to_cell((1.2, 0.3))
    paper = ScenarioSpec("p", spec.drones, spec.rovers, arena=Arena())
    assert ground_grid(paper).shape == (100, 60), "10 m x 6 m at the default 0.1 m"


def test_air_and_boundary_margins_are_set_apart_from_the_obstacle_margin():
    spec = _spec(ObstacleSpec("tall", (2.0, 0.0), radius=0.2))
    p = GridParams(resolution=0.05, margin=0.5, air_margin=0.2, boundary_margin=0.0)
    g, a = ground_grid(spec, p), air_grid(spec, p)
    assert g.inflation == pytest.approx(p.rover_radius + 0.5)
    assert a.inflation == pytest.approx(p.drone_radius + 0.2)
    assert _occupied_at(g, (2.0 + 0.2 + 0.66, 0.0)) and not _occupied_at(
        a, (2.0 + 0.2 + 0.3, 0.0), 1.0
    )
    # the edges keep only the robot radius (boundary_margin 0), not the 0.5 m obstacle margin
    assert not _occupied_at(g, (p.rover_radius + 0.04, 1.0))
    assert _occupied_at(g, (p.rover_radius - 0.04, 1.0))
    with pytest.raises(ValueError, match="air_margin"):
        GridParams(air_margin=-0.1)


@pytest.mark.parametrize(
    ("field", "value"),
    [("resolution", 1e-6), ("resolution", 0.0), ("resolution", math.inf), ("z_step", 1e-9)],
)
def test_a_grid_finer_than_the_vehicles_need_is_refused_by_name(field, value):
    with pytest.raises(ValueError, match=f"GridParams.{field} must be a finite"):
        GridParams(**{field: value})


def test_a_grid_too_large_to_search_is_refused_before_it_is_allocated():
    wide = Arena(0.0, 400.0, -200.0, 200.0, 3.0)
    ag = AgentSpec(start=(0.5, -1.5), goal=(3.5, 1.5))
    spec = ScenarioSpec("wide", (ag,), (ag,), (), wide, flight_height_m=1.0)
    with pytest.raises(ValueError, match="GridParams.resolution 0.1 m gives 4000 x 4000"):
        ground_grid(spec, GridParams(resolution=0.1))
    with pytest.raises(ValueError, match="more than 1,000,000"):
        air_grid(spec, GridParams(resolution=0.5))  # 800 x 800 per level, several levels
    assert ground_grid(spec, GridParams(resolution=0.5)).occupied.shape == (800, 800)
