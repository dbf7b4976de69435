"""BatchedRoverPolicy: ``ExpertRoverPolicy`` behind the batched interface, one scalar expert
per row.

The rover expert is deeply stateful (the leader's recorded path, the impedance link and its
planned twin, obstacle links with hysteresis, evasion timers) and branches per step on that
state, so this class is *not* vectorised: ``predict`` loops over rows (``PerRowPolicy``), each
row its own ``ExpertRoverPolicy`` (so row ``i`` is exactly a scalar expert fed row ``i``'s
observations).
"""

from __future__ import annotations

from collections.abc import Sequence

from agents.batched.rows import PerRowPolicy
from agents.expert.expert import ExpertRoverPolicy


class BatchedRoverPolicy(PerRowPolicy):
    """``len(experts)`` rover experts, one per row (see the module docstring)."""

    def __init__(self, experts: Sequence[ExpertRoverPolicy]):
        super().__init__(experts, 2, experts[0].size if experts else 0)

    @property
    def experts(self) -> list[ExpertRoverPolicy]:
        return self.policies
