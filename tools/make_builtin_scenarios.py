"""Regenerate the builtin scenario files: python tools/make_builtin_scenarios.py [--check]"""

import argparse
import sys
import tempfile
from pathlib import Path

import numpy as np

from hetswarm_marl.scenarios.generator import family_config, generate_scenario
from hetswarm_marl.scenarios.loader import save_scenario
from hetswarm_marl.scenarios.spec import validate_scenario

OUT = Path(__file__).resolve().parents[1] / "hetswarm_marl" / "scenarios" / "builtin"
CASES = {
    # name: (family, overrides, seed) -- modelled on the paper's cases a-d (Fig. 3) and dynamic runs
    "paper-static-a": ("static", {"n_tall": 6, "n_low": 4, "route_y": (0.0, 0.0)}, 1),
    "paper-static-b": ("static", {"n_tall": 6, "n_low": 4, "route_y": (0.0, 0.0)}, 2),
    "paper-static-c": ("static", {"n_tall": 12, "n_low": 8, "route_y": (0.0, 0.0)}, 3),
    "paper-static-d": ("static", {"n_tall": 12, "n_low": 8, "route_y": (-1.2, 1.2)}, 4),
    "paper-dynamic-sparse": (
        "dynamic",
        {"n_tall": 6, "n_low": 4, "n_moving": 2, "route_y": (0.0, 0.0)},
        5,
    ),
    "paper-dynamic-dense": (
        "dynamic",
        {"n_tall": 12, "n_low": 8, "n_moving": 2, "route_y": (0.0, 0.0)},
        6,
    ),
    "failure-crossing": ("failure", {"speed_ratio": 2.0, "route_y": (0.0, 0.0)}, 7),
}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--check",
        action="store_true",
        help="write nothing; exit 1 if a shipped file differs from what the generator draws",
    )
    args = parser.parse_args()
    stale = []
    for name, (family, overrides, seed) in CASES.items():
        spec = generate_scenario(
            family_config(family, **overrides), np.random.default_rng(seed), name=name
        )
        validate_scenario(spec, name)
        path = OUT / f"{name}.yaml"
        if args.check:
            with tempfile.TemporaryDirectory() as tmp:
                drawn = Path(tmp) / path.name
                save_scenario(spec, drawn)
                if drawn.read_bytes() != path.read_bytes():
                    stale.append(name)
            continue
        save_scenario(spec, path)
        n_moving = sum(o.moving for o in spec.obstacles)
        print(name, len(spec.obstacles), "obstacles,", n_moving, "moving")
    if stale:
        print("differ from the generator:", ", ".join(stale))
    return 1 if stale else 0


if __name__ == "__main__":
    sys.exit(main())
