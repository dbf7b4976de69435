"""The paper's expert controller (HetSwarm): APF leader drone, impedance-linked follower rover.

- ``apf``: artificial potential field planner (eq. 1).
- ``impedance``: leader-follower mass-spring-damper link (eq. 2).
- ``follower``: temporary links from a rover to obstacles (eq. 3).
- ``formation``: where a rover's desired point sits relative to its leader.
- ``path``: the leader's flown path as the rover records it.
- ``tracking``: the rover's point tracker (speed and yaw rate).
- ``avoidance``: the rover's moving-obstacle check, brake and turn guard (not in the paper).
- ``profiles``: the ``paper`` and ``default`` configurations, dotted parameter names.
- ``expert``: the ``Policy`` objects and ``make_expert_team``.
"""

from agents.expert.apf import APFParams
from agents.expert.avoidance import AvoidParams, BrakeParams
from agents.expert.expert import (
    ExpertDronePolicy,
    ExpertRoverPolicy,
    FormationParams,
    make_expert_team,
)
from agents.expert.follower import ObstacleLinkParams
from agents.expert.impedance import ImpedanceParams
from agents.expert.profiles import (
    ADDITIONS,
    PROFILES,
    ExpertConfig,
    parameter_names,
    parse_override,
    resolve_profile,
)
from agents.expert.tracking import RoverTrackerParams

__all__ = [
    "ADDITIONS",
    "PROFILES",
    "APFParams",
    "AvoidParams",
    "BrakeParams",
    "ExpertConfig",
    "ExpertDronePolicy",
    "ExpertRoverPolicy",
    "FormationParams",
    "ImpedanceParams",
    "ObstacleLinkParams",
    "RoverTrackerParams",
    "make_expert_team",
    "parameter_names",
    "parse_override",
    "resolve_profile",
]
