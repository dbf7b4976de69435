"""Physics and embodiment: the Bullet world, vehicles and obstacles (no reward, no task)."""

# PyBullet prints a banner on stdout when first imported: import it silenced, before any module
# of this package (or the render module) imports it by name.
from hetswarm_marl.sim.bullet import p as _pybullet  # noqa: F401
