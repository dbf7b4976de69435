"""``train`` is a program of the repository, not installed: put the repository on the path."""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))


def short_distill_config(tmp_path: Path, config: str, time_limit_s: float, episodes: int) -> Path:
    """A copy of the ``train.distill`` config ``config`` with short training episodes and
    ``episodes`` short validation episodes per stage."""
    import yaml

    raw = yaml.safe_load((ROOT / config).read_text())
    raw["env"]["time_limit_s"] = time_limit_s
    raw["eval"] |= {"episodes": episodes, "time_limit_s": 3.0}
    path = tmp_path / "distill.yaml"
    path.write_text(yaml.safe_dump(raw))
    return path


def failure_env_fixture():
    """A failure-suite env reset with seed 5, and its observations (closed afterwards)."""
    import hetswarm_marl

    env = hetswarm_marl.parallel_env(scenario="failure")
    obs, _ = env.reset(seed=5)
    yield env, obs
    env.close()
