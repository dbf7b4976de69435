"""Errors raised by the CBS planner."""

from __future__ import annotations


class PlanningError(ValueError):
    """No plan exists (start or goal blocked, goal unreachable, no conflict-free joint plan)."""


class PlanningBudgetError(PlanningError):
    """The search ran out of its expansion, node or time budget before finding a plan."""
