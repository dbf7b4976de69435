"""Formation of a follower rover: where its desired point sits relative to its leader."""

from __future__ import annotations

from dataclasses import dataclass

FORMATION_FRAMES = ("path", "world")


@dataclass(frozen=True)
class FormationParams:
    """Where a rover's desired point sits relative to its leader, and when it heads for its
    own goal."""

    frame: str = "path"
    """``"path"``: the desired point lies on the leader's flown path, ``trail`` metres of path
    behind the leader (the paper: the rover follows the drone's path, so it passes tall
    obstacles where the drone did), and the eq. 2 link acts along the path; ``"world"``: the
    leader's position plus the world-frame ``offset`` (the paper group's code; the rover then
    runs beside the drone's path), the link acting in the plane."""
    trail: float = 0.3
    """Path frame: distance (m) along the leader's path from the leader back to the first
    follower's desired point; the k-th follower's is ``k * spacing`` farther back."""
    spacing: float = 0.6
    """Path frame: extra distance (m) along the path between successive followers."""
    offset: tuple[float, float] = (0.0, -0.5)
    """World frame: offset (m) of a leader's first follower from the leader (paper group:
    0.5 m). The k-th follower uses ``(k // 2 + 1) * offset``, mirrored for odd k."""
    from_start: bool = False
    """World frame: use the rover's initial position relative to its leader as its offset."""
    goal_capture_radius: float = 0.9
    """Within this distance (m) of its own goal the rover drives to the goal itself. In the
    path frame it must exceed ``trail`` plus the distance between the rover's and the leader's
    goals (0.5 m in the builtin and generated scenarios), else the rover never arrives."""
    mate_radius: float = 0.25
    """Other rovers count as obstacles of this radius (m) in the moving-obstacle check."""
    mate_range: float = 1.0
    """... when their centre is closer than this (m); farther ones react in time themselves."""

    def __post_init__(self) -> None:
        if self.frame not in FORMATION_FRAMES:
            raise ValueError(f"FormationParams.frame: {self.frame!r} not in {FORMATION_FRAMES}")
        if len(self.offset) != 2:
            raise ValueError("FormationParams.offset must have two values")
        for name in ("trail", "spacing", "goal_capture_radius"):
            if getattr(self, name) < 0:
                raise ValueError(f"FormationParams.{name} must be >= 0")

    def offset_for(self, k: int) -> tuple[float, float]:
        """World-frame offset (m) of the ``k``-th follower (0-based) of one leader."""
        scale = (k // 2 + 1) * (1.0 if k % 2 == 0 else -1.0)
        return self.offset[0] * scale, self.offset[1] * scale

    def trail_for(self, k: int) -> float:
        """Path frame: distance (m) along the path behind the leader of the ``k``-th
        follower's desired point."""
        return self.trail + k * self.spacing
