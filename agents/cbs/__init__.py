"""Conflict-Based Search (CBS) baseline: grid planning with the map, plus path-tracking policies.

    from agents.cbs import make_cbs_team
    team = make_cbs_team(env, scenario)        # {agent_id: CBSPolicy}
    team = make_cbs_team(env, scenario, "paper", {"grid.resolution": 0.2})
    action, _ = team["rover_0"].predict(obs["rover_0"])

Modules: ``grid`` (rasterisation), ``graph`` / ``astar`` / ``conflicts`` / ``planner`` (CBS),
``smoothing`` / ``route`` / ``control`` / ``tracker`` (path following), ``layer`` / ``team``
(joint planning per layer, the factory), ``params`` / ``profiles`` (settings, the named
profiles ``default`` and ``paper``, overrides by dotted name), ``bench`` (planning-time table).
"""

from agents.cbs.control import TrackerParams
from agents.cbs.errors import PlanningBudgetError, PlanningError
from agents.cbs.grid import GridParams, OccupancyGrid, air_grid, ground_grid
from agents.cbs.params import TeamParams
from agents.cbs.planner import AgentTask, CBSParams, Plan, plan_cbs
from agents.cbs.profiles import PROFILES, parameter_names, parse_override, resolve_profile
from agents.cbs.team import make_cbs_team
from agents.cbs.tracker import CBSPolicy

__all__ = [
    "AgentTask",
    "CBSParams",
    "CBSPolicy",
    "GridParams",
    "PROFILES",
    "OccupancyGrid",
    "Plan",
    "PlanningBudgetError",
    "PlanningError",
    "TeamParams",
    "TrackerParams",
    "air_grid",
    "ground_grid",
    "make_cbs_team",
    "parameter_names",
    "parse_override",
    "plan_cbs",
    "resolve_profile",
]
