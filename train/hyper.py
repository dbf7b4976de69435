"""Check SB3 constructor arguments (``TrainConfig.hyper``) before anything is created.

A bad value (``learning_rate: "fast"``) would otherwise surface as a traceback deep inside SB3,
after the run directory was made. Keys must be arguments of the algorithm's constructor; a value
must have the type of that argument's default (numbers finite, booleans not taken for numbers).
"""

from __future__ import annotations

import inspect
import math
from typing import Any

from agents.sb3 import algo_class

NOT_SETTABLE = frozenset(
    {"self", "policy", "env", "seed", "device", "verbose", "_init_setup_model", "tensorboard_log"}
    | {"action_noise", "replay_buffer_class", "rollout_buffer_class"}
)
"""Constructor arguments that the run sets itself, or that take Python objects (not YAML)."""


def _short(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _is_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _check_value(name: str, value: Any, default: Any) -> None:
    where = f"hyper.{name}"
    if isinstance(default, bool):
        if not isinstance(value, bool):
            raise ValueError(f"{where} must be true or false, got {_short(value)}")
    elif isinstance(default, int):
        if name == "train_freq" and isinstance(value, list | tuple):  # (n, "step"|"episode")
            return
        if not isinstance(value, int) or isinstance(value, bool):
            raise ValueError(f"{where} must be an integer, got {_short(value)}")
    elif isinstance(default, float):
        if not _is_number(value) or not math.isfinite(value):
            raise ValueError(f"{where} must be a finite number, got {_short(value)}")
    elif isinstance(default, str):  # e.g. SAC's ent_coef "auto" or a number
        ok = isinstance(value, str) or (_is_number(value) and math.isfinite(value))
        if not ok:
            raise ValueError(f"{where} must be a string or a finite number, got {_short(value)}")
    elif _is_number(value) and not math.isfinite(value):
        raise ValueError(f"{where} must be finite, got {_short(value)}")


def _check_net_arch(value: Any) -> None:
    layers = value.values() if isinstance(value, dict) else [value]
    for layer in layers:
        ok = isinstance(layer, list) and all(
            isinstance(n, int) and not isinstance(n, bool) and 1 <= n <= 65536 for n in layer
        )
        if not ok:
            raise ValueError(
                "hyper.policy_kwargs.net_arch must be a list of layer widths (integers in "
                f"[1, 65536]) or a dict of such lists, got {_short(value)}"
            )


def _check_policy_kwargs(value: Any) -> None:
    if not isinstance(value, dict):
        raise ValueError(f"hyper.policy_kwargs must be a mapping, got {_short(value)}")
    if "net_arch" in value:
        _check_net_arch(value["net_arch"])
    for key in ("log_std_init",):
        if key in value and not (_is_number(value[key]) and math.isfinite(value[key])):
            raise ValueError(f"hyper.policy_kwargs.{key} must be a finite number")


def check_hyper(algo: str, hyper: dict[str, Any]) -> None:
    """Raise ``ValueError`` naming the key if ``hyper`` does not fit ``algo``'s constructor."""
    if not isinstance(hyper, dict):
        raise ValueError(f"hyper must be a mapping of SB3 arguments, got {_short(hyper)}")
    params = inspect.signature(algo_class(algo).__init__).parameters
    valid = sorted(set(params) - NOT_SETTABLE)
    for name, value in hyper.items():
        if name not in valid:
            raise ValueError(f"hyper: {_short(name)} is not an argument of {algo}; valid: {valid}")
        if name == "policy_kwargs":
            _check_policy_kwargs(value)
            continue
        default = params[name].default
        _check_value(name, value, None if default is inspect.Parameter.empty else default)
        if _is_number(value) and value < 0 and _is_number(default) and default >= 0:
            raise ValueError(f"hyper.{name} must not be negative, got {_short(value)}")
