"""Convert model folders to the pickle-free format, and record the shipped models' reference.

    python tools/convert_models.py                      # every folder under models/
    python tools/convert_models.py runs/my-old-run      # a run made before .npz statistics
    python tools/convert_models.py --reference tests/data/shipped_models.npz

Conversion writes, beside every ``vecnormalize.pkl`` / ``ckpt_vecnormalize_<n>_steps.pkl`` of
a folder (top level, ``best/``, ``checkpoints/``), the ``.npz`` that ``agents.sb3.load_policy``
reads. It UNPICKLES those files: run it only on folders you made or trust (the project's own
``models/``). ``model.zip`` is left as it is: ``load_policy`` reads only its ``policy.pth``.

``--reference`` rolls the expert team through a failure-suite episode, keeps learner
observations where the threat gate is closed and where it is open, and stores, for every
shipped model, what SB3's own loader (``PPO/SAC.load`` + ``VecNormalize.load`` of the original
pickle) makes of them: the network's action and the deployed action (expert + scaled, rotated
correction; the expert's action is recorded with them). ``tests/train/test_shipped_models.py``
compares the pickle-free loader with it.
"""

from __future__ import annotations

import argparse
import logging
import sys
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from agents.model_stats import read_stats, save_stats  # noqa: E402
from agents.sb3 import (  # noqa: E402
    CONFIG_NAME,
    MODEL_NAME,
    PICKLE_STATS_NAME,
    STATS_NAME,
    SpacesOnlyEnv,
    algo_class,
    config_history,
    learner_spaces,
    load_pickled_stats,
    read_config,
    threat_view,
)

log = logging.getLogger("convert_models")

MODELS = ROOT / "models"
CLOSED_STRIDE, CLOSED_SAMPLES = 10, 4
"""Every ``CLOSED_STRIDE``-th step where no model's gate is open (the widest of their gates is
closed) enters the reference, up to ``CLOSED_SAMPLES`` of them."""
OPEN_SAMPLES = 8
OPEN_STRIDE = 5
"""Every ``OPEN_STRIDE``-th gate-open step is kept, up to ``OPEN_SAMPLES`` of them."""
REFERENCE_SUITE_SEED = 2026
MAX_EPISODES = 10


def pickled_stats(folder: Path) -> list[Path]:
    """Every pickled VecNormalize of a run or model folder."""
    found = [folder / PICKLE_STATS_NAME, folder / "best" / PICKLE_STATS_NAME]
    found += sorted((folder / "checkpoints").glob("ckpt_vecnormalize_*_steps.pkl"))
    return [p for p in found if p.is_file()]


def convert(folder: Path) -> list[Path]:
    """Write the ``.npz`` beside each pickled statistics file of ``folder``; the paths."""
    if not (folder / CONFIG_NAME).is_file():
        raise ValueError(f"{folder}: no {CONFIG_NAME}; not a run or model folder")
    written = []
    for pkl in pickled_stats(folder):
        npz = pkl.with_suffix(".npz")
        save_stats(load_pickled_stats(pkl), npz)
        written.append(npz)
        log.info("wrote %s", npz)
    return written


def sb3_reference_net(folder: Path, cfg: dict, env: Any, agent: str):
    """``obs -> action`` with SB3's own loader on the original (pickled) files."""
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    obs_space, act_space = learner_spaces(env, agent, cfg)
    model = algo_class(cfg["algo"]).load(str(folder / MODEL_NAME), device="cpu")
    venv = DummyVecEnv([lambda: SpacesOnlyEnv(obs_space, act_space)])
    if (folder / PICKLE_STATS_NAME).is_file():
        stats = VecNormalize.load(str(folder / PICKLE_STATS_NAME), venv)
    elif not (folder / STATS_NAME).is_file():  # trained without normalisation (train.distill)
        stats = VecNormalize(venv, norm_obs=False, norm_reward=False)
    else:  # written pickle-free from the start (train.imitate): SB3's normaliser, our numbers
        saved = read_stats(folder / STATS_NAME)
        stats = VecNormalize(
            venv, norm_reward=False, clip_obs=saved.clip_obs, epsilon=saved.epsilon
        )
        stats.obs_rms.mean, stats.obs_rms.var = saved.mean.copy(), saved.var.copy()
    stats.training = False

    def act(obs: np.ndarray) -> np.ndarray:
        action, _ = model.predict(stats.normalize_obs(obs), deterministic=True)
        return np.clip(np.asarray(action, np.float32), -1.0, 1.0)

    return act


def expert_samples(agent: str, closed_reach: float) -> dict[str, np.ndarray]:
    """Raw observations, the expert's actions and gate flags along expert-team episodes; the
    gate-closed samples have no fast obstacle within ``closed_reach`` (m)."""
    import hetswarm_marl
    from agents.expert import make_expert_team
    from agents.residual.gate import GateParams, ThreatGate
    from hetswarm_marl.scenarios.suites import get_suite

    env = hetswarm_marl.parallel_env(scenario="failure")
    gate = ThreatGate(env.obs_layout(agent))
    wide = ThreatGate(env.obs_layout(agent), GateParams(max_distance=closed_reach))
    rows: list[tuple[np.ndarray, np.ndarray, bool]] = []
    n_open = n_closed = 0
    for i, spec in enumerate(get_suite("failure", MAX_EPISODES, seed=REFERENCE_SUITE_SEED)):
        team = make_expert_team(env)
        obs, _ = env.reset(seed=i, options={"scenario": spec})
        step, seen_open = 0, 0
        while env.agents and (n_open < OPEN_SAMPLES or n_closed < CLOSED_SAMPLES):
            actions = {a: team[a].predict(obs[a])[0] for a in env.agents}
            is_open = gate(obs[agent])
            seen_open += int(is_open)
            closed_pick = (
                step % CLOSED_STRIDE == 0 and n_closed < CLOSED_SAMPLES and not wide(obs[agent])
            )
            open_pick = is_open and (seen_open - 1) % OPEN_STRIDE == 0 and n_open < OPEN_SAMPLES
            if closed_pick or open_pick:
                rows.append((obs[agent].copy(), np.asarray(actions[agent]).copy(), is_open))
                n_open += int(open_pick)
                n_closed += int(closed_pick)
            obs, *_ = env.step(actions)
            step += 1
        if n_open >= OPEN_SAMPLES and n_closed >= CLOSED_SAMPLES:
            break
    env.close()
    raw, base, flags = (np.stack(c) for c in zip(*rows, strict=True))
    return {"raw_obs": raw, "base_action": base, "gate_open": flags.astype(bool)}


def learner_obs(cfg: dict, layout: Any, raw: np.ndarray, base: np.ndarray) -> np.ndarray:
    """What the model's network sees for a raw observation and the expert's action."""
    res = cfg.get("residual") or {}
    if cfg["mode"] == "replace":  # a frame stack right after a reset: k copies
        return np.tile(raw, config_history(cfg))
    view = threat_view(layout, res)
    if view is not None:
        return view.observe(raw, base)
    return np.concatenate([raw, base]) if res.get("include_base_action") else raw


def deployed_action(cfg, layout, raw, base, net_action, gate_open) -> np.ndarray:
    """The action the deployed model takes: replace, or expert + correction (gated)."""
    from agents.residual.compose import compose

    if cfg["mode"] == "replace":
        return net_action
    res = cfg.get("residual") or {}
    if res.get("gate") and not gate_open:
        return compose(base, np.zeros_like(base), float(res["scale"]))
    view = threat_view(layout, res)
    delta = net_action if view is None else view.to_world(net_action, raw)
    return compose(base, delta, float(res.get("scale", 0.5)))


def model_reference(folder: Path, samples: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """SB3's own view of ``samples`` (raw observations, expert actions) for one model."""
    import hetswarm_marl
    from agents.residual.gate import GateParams, ThreatGate

    cfg = read_config(folder / CONFIG_NAME)
    env = hetswarm_marl.parallel_env(scenario="failure")
    layout = env.obs_layout(cfg["learner"])
    res = cfg.get("residual") or {}
    params = GateParams(
        float(res.get("gate_min_speed", GateParams.min_speed)),
        float(res.get("gate_max_distance", GateParams.max_distance)),
    )
    gate = ThreatGate(layout, params)
    net = sb3_reference_net(folder, cfg, env, cfg["learner"])
    env.close()
    rows = []
    for raw, base in zip(samples["raw_obs"], samples["base_action"], strict=True):
        seen = learner_obs(cfg, layout, raw, base)
        action = net(seen)
        is_open = gate(raw)
        rows.append(
            (is_open, seen, action, deployed_action(cfg, layout, raw, base, action, is_open))
        )
    out = dict(samples)
    for i, key in enumerate(("gate_open", "learner_obs", "net_action", "action")):
        out[key] = np.stack([r[i] for r in rows])
    log.info(
        "%s: %d observations, %d with the gate open",
        model_key(folder),
        len(rows),
        out["gate_open"].sum(),
    )
    return out


def model_key(folder: Path) -> str:
    """A model's name in the reference: its path under ``models/``, ``/`` written ``.``."""
    folder = folder.resolve()
    try:
        return ".".join(folder.relative_to(MODELS.resolve()).parts)
    except ValueError:
        return folder.name


def model_folders() -> list[Path]:
    """Every model folder under ``models/`` (a folder holding a ``config.yaml``, nested too)."""
    return sorted(c.parent for c in MODELS.rglob(CONFIG_NAME))


def reference(folders: list[Path]) -> dict[str, np.ndarray]:
    """Arrays ``<model>__<field>`` for every folder (see the module docstring)."""
    from agents.residual.gate import GateParams

    out: dict[str, np.ndarray] = {}
    samples: dict[str, dict[str, np.ndarray]] = {}
    configs = [read_config(folder / CONFIG_NAME) for folder in folders]
    reach = max(
        [
            GateParams.max_distance,
            *(float((c.get("residual") or {}).get("gate_max_distance", 0.0)) for c in configs),
        ]
    )
    for folder, cfg in zip(folders, configs, strict=True):
        agent = cfg["learner"]
        if agent not in samples:
            samples[agent] = expert_samples(agent, reach)
        ref = model_reference(folder, samples[agent])
        out |= {f"{model_key(folder)}__{k}": v for k, v in ref.items()}
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("folders", nargs="*", type=Path, help="run or model folders (default: models/*)")
    p.add_argument("--reference", type=Path, help="write the shipped models' reference .npz here")
    args = p.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(name)s: %(message)s")
    folders = args.folders or model_folders()
    try:
        if args.reference is not None:
            args.reference.parent.mkdir(parents=True, exist_ok=True)
            np.savez(args.reference, **reference(folders))
            log.info("wrote %s", args.reference)
        else:
            for folder in folders:
                convert(folder)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
