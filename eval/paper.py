"""``python -m eval paper``: the paper's experiments and ``paper_report.md`` (measured beside
the paper's figures, profile by profile).

Runs (each a resumable run in its own sub-directory of DIR), for every expert profile in
``EXPERT_SPECS`` (``expert:paper``, the paper's controller alone, and ``expert``, the default
profile with today's additions): ``paper-static`` (cases a-d), ``paper-dynamic`` (30 runs,
sparse to dense, one in three with a mover faster than the agents), ``failure`` (speed-ratio
ladder) and the builtin dynamic cases (``paper-dynamic-sparse``/``-dense``); both CBS profiles
(``CBS_SPECS``) on the static and dynamic cases; and the ablation: each addition of the default
profile (``agents.expert.profiles.ADDITIONS``) switched on alone over ``paper``, on
paper-static, paper-dynamic and failure. A SPEC this checkout cannot build is left out and the
report says why.

The paper does not publish its layouts; ``CASE_MAPPING`` says which scenario stands for which case.
"""

from __future__ import annotations

import argparse
import logging
import re
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from eval.app import RunOutcome, execute_run
from eval.config import CUSTOM_SUITE, RunConfig
from eval.fingerprint import DigestError
from eval.policies import PolicyError, canonical_spec, check_spec
from eval.runner import BackendError
from eval.stats import mean_ci, paired_diff_ci
from eval.store import RunMismatch
from eval.summary import causes_text, failure_causes
from hetswarm_marl.metrics import NEAR_LOW_M, NEAR_TALL_M

log = logging.getLogger(__name__)

EXPERT_SPECS = ("expert:paper", "expert")
"""The expert profiles reported: the paper's controller alone, and the default profile."""
CBS_SPECS = ("cbs:paper", "cbs")
"""The CBS profiles of Table III: the paper's setup, and the default (tighter) one."""
PAPER_EXPERT, DEFAULT_EXPERT = EXPERT_SPECS
SPEC_MEANING = {
    "expert:paper": "the paper's controller alone: eq. 1 APF drone, eq. 2 impedance link, eq. 3 "
    "links to low obstacles (disconnecting from the drone), PID/pursuit trackers",
    "expert": "default profile: `expert:paper` plus every addition of the ablation below",
    "cbs:paper": "CBS set up like the paper's: 0.25 m cells, obstacles inflated to 0.75 m from "
    "the robot's centre (less, step by step, where no route keeps it)",
    "cbs": "CBS, default profile: 0.1 m cells, obstacles inflated by the body radius + 0.08 m",
}
DYNAMIC_CASES = ("paper-dynamic-sparse", "paper-dynamic-dense")
SUITE_TAGS = {"paper-static": "static", "paper-dynamic": "dynamic", "failure": "failure"}
CASES_TAG = "cases"
PAPER = {
    "success": (27, 30),
    "deviation": {"a": 0.45, "b": 0.45, "c": 0.45, "d": 0.43},
    "leader": {  # case -> (static length m, static time s, dynamic length m, dynamic time s)
        "a": (8.18, 25.05, 8.02, 25.03),
        "b": (9.11, 25.42, 9.25, 25.87),
    },
    "cbs": {  # case -> rover, CBS 2D, drone, CBS 3D path (m); min distance rover, CBS, drone, CBS
        "1": (9.02, 10.39, 7.86, 7.5, 0.25, 0.73, 0.38, 0.75),
        "2": (12.36, 10.39, 8.18, 7.5, 0.25, 0.72, 0.37, 0.75),
    },
}
CASE_MAPPING = (
    "Table I cases a-d -> `paper-static-a`..`-d`; Table II static a/b -> `paper-static-c`/`-d` "
    '(its text: "environments shown in Fig. c and d"), dynamic a/b -> `paper-dynamic-sparse`/'
    "`-dense`; Table III case 1 (fewer obstacles) / case 2 (dense) -> `paper-static-a`/"
    "`paper-static-c` (same start and goal, as its equal CBS lengths suggest)."
)
TABLE2 = {
    "a": ("paper-static-c", "paper-dynamic-sparse"),
    "b": ("paper-static-d", "paper-dynamic-dense"),
}
TABLE3 = {"1": "paper-static-a", "2": "paper-static-c"}
SPEED_CASE = "paper-static-c"
"""The episode drawn in the speed-profile figure (Table II static case a)."""
FAILURE_EPISODES = 50


# ---------------------------------------------------------------------- the experiments
@dataclass(frozen=True)
class Experiment:
    """One run of the paper report: ``name`` is its sub-directory."""

    name: str
    policy: str
    suites: tuple[str, ...] = ()
    files: tuple[str, ...] = ()
    episodes: int | None = None
    figures: bool = True


@dataclass(frozen=True)
class Plan:
    """What the report runs: the SPECs available here, the ablation's SPECs (addition name ->
    SPEC), the episode counts, and why anything was left out (``notes``)."""

    experts: tuple[str, ...]
    cbs: tuple[str, ...]
    additions: Mapping[str, str]
    dynamic_episodes: int = 30
    failure_episodes: int = FAILURE_EPISODES
    ablation_dynamic: int = 30
    ablation_failure: int = FAILURE_EPISODES
    notes: tuple[str, ...] = ()

    @property
    def ablation_shares_main_runs(self) -> bool:
        """The ablation uses the main runs' episode counts, so ``expert:paper``'s and
        ``expert``'s main runs are its baseline and its everything-on row."""
        return (self.ablation_dynamic, self.ablation_failure) == (
            self.dynamic_episodes,
            self.failure_episodes,
        )


def slug(spec: str) -> str:
    """A file-name-safe form of a SPEC (``expert:paper`` -> ``expert-paper``)."""
    return re.sub(r"[^A-Za-z0-9._-]+", "-", spec).strip("-")


def run_name(spec: str, tag: str) -> str:
    return f"{slug(spec)}-{tag}"


def ablation_name(label: str, tag: str) -> str:
    return f"ablation-{slug(label)}-{tag}"


def spec_value(value: Any) -> str:
    """A Python override value as SPEC text (``True`` -> ``true``, tuples ``a;b``)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, tuple | list):
        return ";".join(spec_value(v) for v in value)
    return str(value)


def addition_spec(overrides: Mapping[str, Any], base: str = PAPER_EXPERT) -> str:
    """``expert:paper,name=value,...``: ``base`` with the dotted ``overrides``."""
    return ",".join([base, *(f"{k}={spec_value(v)}" for k, v in overrides.items())])


def _main_experiments(spec: str, plan: Plan) -> list[Experiment]:
    return [
        Experiment(run_name(spec, "static"), spec, ("paper-static",)),
        Experiment(
            run_name(spec, "dynamic"), spec, ("paper-dynamic",), episodes=plan.dynamic_episodes
        ),
        Experiment(run_name(spec, "failure"), spec, ("failure",), episodes=plan.failure_episodes),
        Experiment(run_name(spec, CASES_TAG), spec, files=DYNAMIC_CASES),
    ]


def _ablation_experiments(label: str, spec: str, plan: Plan) -> list[Experiment]:
    counts = {"static": None, "dynamic": plan.ablation_dynamic, "failure": plan.ablation_failure}
    return [
        Experiment(ablation_name(label, tag), spec, (suite,), episodes=counts[tag], figures=False)
        for suite, tag in SUITE_TAGS.items()
    ]


def experiments(plan: Plan) -> list[Experiment]:
    """Every run of the report, in order: main runs, CBS, the ablation."""
    out: list[Experiment] = []
    for spec in plan.experts:
        out += _main_experiments(spec, plan)
    for spec in plan.cbs:
        out += [
            Experiment(run_name(spec, "static"), spec, ("paper-static",)),
            Experiment(run_name(spec, CASES_TAG), spec, files=DYNAMIC_CASES),
        ]
    if plan.additions and PAPER_EXPERT in plan.experts:
        if not plan.ablation_shares_main_runs:
            out += _ablation_experiments("paper", PAPER_EXPERT, plan)
            if DEFAULT_EXPERT in plan.experts:
                out += _ablation_experiments("default", DEFAULT_EXPERT, plan)
        for label, spec in plan.additions.items():
            out += _ablation_experiments(label, spec, plan)
    return out


def experiment_config(exp: Experiment, base: RunConfig) -> RunConfig:
    agents = [f"drone_{i}" for i in range(base.n_drones)] + [
        f"rover_{i}" for i in range(base.n_rovers)
    ]
    return replace(
        base,
        suites=exp.suites,
        scenario_files=exp.files,
        episodes=exp.episodes,
        policies=tuple((a, exp.policy) for a in agents),
        out=base.out / exp.name,
        figures=base.figures and exp.figures,
    )


def available(specs: Iterable[str], check: Callable[[str], None]) -> tuple[list[str], list[str]]:
    """(the SPECs that can be built here, a note for each one that cannot)."""
    ok, notes = [], []
    for spec in specs:
        try:
            check(spec)
        except PolicyError as exc:
            notes.append(f"`{spec}` not run: {exc}")
        else:
            ok.append(spec)
    return ok, notes


def ablation_additions() -> tuple[dict[str, dict[str, Any]], str | None]:
    """``agents.expert.profiles.ADDITIONS``, or ({}, why it is not available)."""
    try:
        from agents.expert.profiles import ADDITIONS
    except ImportError as exc:
        return {}, f"ablation not run: agents.expert.profiles.ADDITIONS unavailable ({exc})"
    return dict(ADDITIONS), None


# ---------------------------------------------------------------------- lookups
def _row(outcome: RunOutcome | None, group: str = "all") -> dict | None:
    if outcome is None:
        return None
    return next((r for r in outcome.rows if r["group"] == group), None)


def _episode(outcome: RunOutcome | None, scenario: str) -> dict | None:
    if outcome is None:
        return None
    return next((r for r in outcome.records if r["scenario"] == scenario), None)


def _num(v: Any, digits: int = 2) -> str:
    return "-" if v is None else f"{v:.{digits}f}"


def _val(rec: dict | None, key: str, digits: int = 2) -> str:
    """A record's (or summary row's) value; an episode that failed shows its reason."""
    if rec is None:
        return "n/a"
    text = _num(rec.get(key), digits)
    reason = rec.get("termination_reason")
    return text if reason == "goal" or "termination_reason" not in rec else f"{text} ({reason})"


def _mean(row: dict | None, key: str, digits: int = 2) -> str:
    """A summary row's mean with its 95 % interval."""
    if row is None:
        return "n/a"
    ci = row.get(f"{key}.ci95")
    text = _num(row.get(key), digits)
    return text if not ci else f"{text} [{ci[0]:.{digits}f}, {ci[1]:.{digits}f}]"


def _rate(row: dict | None) -> str:
    if row is None:
        return "n/a"
    lo, hi = row["success_rate.ci95"]
    rate = f"{100 * row['success_rate']:.0f}% ({row['successes']}/{row['episodes']})"
    return f"{rate} [{100 * lo:.0f}, {100 * hi:.0f}]"


def _pair_key(r: dict) -> tuple:
    return (r["suite"], r["index"], r["scenario"], r["seed"])


def paired_success_diff(a: RunOutcome | None, b: RunOutcome | None) -> str:
    """Success of ``a`` minus that of ``b`` on the same episodes (points, paired 95 % t)."""
    if a is None or b is None:
        return "n/a"
    base = {_pair_key(r): float(bool(r["success"])) for r in b.records}
    pairs = [(float(bool(r["success"])), base.get(_pair_key(r))) for r in a.records]
    mean, lo, hi, n = paired_diff_ci([x for x, _ in pairs], [y for _, y in pairs])
    if mean is None:
        return "n/a"
    if lo is None:
        return f"{100 * mean:+.0f}"
    lo, hi = max(lo, -1.0), min(hi, 1.0)  # a difference of rates lies in [-1, 1]
    return f"{100 * mean:+.0f} [{100 * lo:+.0f}, {100 * hi:+.0f}]"


# ---------------------------------------------------------------------- sections
def header(plan: Plan, seed: int, runs: Mapping[str, RunOutcome]) -> list[str]:
    specs = [*plan.experts, *plan.cbs]
    lines = [
        "# Paper report: HetSwarm, measured beside the paper",
        "",
        f"Seed {seed}. Episodes: paper-static 4 cases, paper-dynamic {plan.dynamic_episodes}, "
        f"failure {plan.failure_episodes}; ablation: paper-dynamic {plan.ablation_dynamic}, "
        f"failure {plan.ablation_failure}. Each run's records, summary and figures are in its "
        f"sub-directory ({len(runs)} runs: {', '.join(f'`{n}/`' for n in runs)}). Rates: "
        "Wilson 95% intervals; means: Student t 95% intervals; a value followed by a reason in "
        "brackets comes from an episode that did not reach the goal.",
        "",
        "Case mapping (the paper does not publish its layouts): " + CASE_MAPPING,
        "",
        "## Policies",
        "",
        "| SPEC | what it is |",
        "|---|---|",
        *(f"| `{s}` | {SPEC_MEANING.get(s, s)} |" for s in specs),
        "",
    ]
    if plan.notes:
        lines += ["Not run:", "", *(f"- {n}" for n in plan.notes), ""]
    return lines


def definitions_section() -> list[str]:
    return [
        "## Definitions",
        "",
        "- **Deviation from the planned path** (`rover_0.deviation_planned_m`, Table I): distance "
        "between the rover's actual position and its planned position at each step; the planned "
        "position is the impedance-link reference point the expert reports (`planned_x`, "
        "`planned_y`): where the rover would be without ground-obstacle deflection. "
        f"*Near low obstacles* (`..._near_low_m`): the steps within {NEAR_LOW_M:g} m of a low "
        "obstacle's surface (the deflection radius r_imp 0.65 m + 0.1 m).",
        "- **Deviation from the leader's route** (`rover_0.deviation_from_leader_route_m`): "
        "distance from the rover to the drone's route; it includes the formation offset.",
        "- **Disconnected** (`rover_0.disconnected_share`): share of the steps the rover is "
        "linked to a ground obstacle and disconnected from the drone (`link_state` 1).",
        "- **Minimum clearance**, centre-to-surface (`min_clearance_m`): smallest distance from "
        "the agent's centre to the surface of an obstacle it must avoid (drone: tall ones; "
        "rover: all); body-to-surface (`min_clearance_body_m`): from its collision footprint "
        "(rover: chassis rectangle and wheels at its heading; drone: its collision disc).",
        "- **Completion time** (Table II): the leader drone's arrival time "
        "(`leader_arrival_time_s`, first step within the goal tolerance); the team's "
        "(`completion_time_s`, every agent at its goal) beside it.",
        "- **Failure causes**: `fast_obstacle` (hit an obstacle faster than the agents' cruise "
        "speed, 0.4 m/s), `moving_obstacle`, `static_obstacle`, `agent`, `ground`, "
        "`out_of_arena`, `time_out`, `link_broken`, `no_plan`.",
        "",
    ]


def success_section(runs: Mapping[str, RunOutcome], plan: Plan) -> list[str]:
    k, n = PAPER["success"]
    lines = [
        "## Success rate",
        "",
        f"Paper: {100 * k / n:.0f}% ({k}/{n}) over its dynamic runs; its failures: an obstacle "
        "faster than the agents blocking the path.",
        "",
        "| policy | suite | success [95% CI] | failures by cause |",
        "|---|---|---|---|",
    ]
    for spec in plan.experts:
        for suite, tag in SUITE_TAGS.items():
            row = _row(runs.get(run_name(spec, tag)))
            cause = causes_text(row) if row else "n/a"
            lines.append(f"| `{spec}` | {suite} | {_rate(row)} | {cause} |")
    ladder = [
        f"| `{spec}` | {r['speed_ratio']:g} | {_rate(r)} | {causes_text(r)} |"
        for spec in plan.experts
        for r in (runs[run_name(spec, "failure")].rows if run_name(spec, "failure") in runs else [])
        if "speed_ratio" in r
    ]
    if ladder:
        lines += ["", "Failure ladder (crossing obstacle 1x-3x the agents' cruise speed):", ""]
        lines += ["| policy | speed ratio | success | failures by cause |", "|---|---|---|---|"]
        lines += ladder
    return lines + [""]


def deviation_section(runs: Mapping[str, RunOutcome], plan: Plan) -> list[str]:
    lines = [
        "## Table I: rover deviation from the planned path (m)",
        "",
        "| case | policy | paper | planned path, near low obstacles | planned path, whole "
        "route | leader's route (incl. formation offset) | disconnected |",
        "|---|---|---|---|---|---|---|",
    ]
    for case, paper in PAPER["deviation"].items():
        for spec in plan.experts:
            rec = _episode(runs.get(run_name(spec, "static")), f"paper-static-{case}")
            lines.append(
                f"| {case} | `{spec}` | {paper:.2f} | "
                f"{_val(rec, 'rover_0.deviation_planned_near_low_m')} | "
                f"{_val(rec, 'rover_0.deviation_planned_m')} | "
                f"{_val(rec, 'rover_0.deviation_from_leader_route_m')} | "
                f"{_val(rec, 'rover_0.disconnected_share')} |"
            )
    return lines + [""]


def leader_section(runs: Mapping[str, RunOutcome], plan: Plan) -> list[str]:
    lines = [
        "## Table II: leader drone route length (m) and completion time (s)",
        "",
        "Each cell: paper / measured. Time: the leader drone's arrival; the team's beside it.",
        "",
        "| case | policy | static length | static time | team time | dynamic length | "
        "dynamic time | team time |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for case, (sl, st, dl, dt) in PAPER["leader"].items():
        s_name, d_name = TABLE2[case]
        for spec in plan.experts:
            s = _episode(runs.get(run_name(spec, "static")), s_name)
            d = _episode(runs.get(run_name(spec, CASES_TAG)), d_name)
            lines.append(
                f"| {case} ({s_name}, {d_name}) | `{spec}` | "
                f"{sl} / {_val(s, 'drone_0.path_length_m')} | "
                f"{st} / {_val(s, 'leader_arrival_time_s')} | {_val(s, 'completion_time_s')} | "
                f"{dl} / {_val(d, 'drone_0.path_length_m')} | "
                f"{dt} / {_val(d, 'leader_arrival_time_s')} | {_val(d, 'completion_time_s')} |"
            )
    return lines + [""]


def _clearance_cells(rec: dict | None, agent: str) -> str:
    centre = _val(rec, f"{agent}.min_clearance_m")
    body = _num(rec.get(f"{agent}.min_clearance_body_m")) if rec else "n/a"
    return f"{centre} / {body}"


def cbs_section(runs: Mapping[str, RunOutcome], plan: Plan) -> list[str]:
    lines = [
        "## Table III: APF expert vs CBS (path length and minimum obstacle distance, m)",
        "",
        "Lengths: paper / measured. Minimum distance: paper, then measured centre-to-surface / "
        "body-to-surface. The paper's APF values sit beside the expert rows, its CBS values "
        "(2D for the rover, 3D for the drone) beside the CBS rows.",
        "",
        "| case | policy | rover length | drone length | rover min dist: paper; measured | "
        "drone min dist: paper; measured |",
        "|---|---|---|---|---|---|",
    ]
    for case, p in PAPER["cbs"].items():
        name = TABLE3[case]
        for spec in [*plan.experts, *plan.cbs]:
            cbs = spec.startswith("cbs")
            rec = _episode(runs.get(run_name(spec, "static")), name)
            rl, dl, rd, dd = (p[1], p[3], p[5], p[7]) if cbs else (p[0], p[2], p[4], p[6])
            lines.append(
                f"| {case} ({name}) | `{spec}` | {rl} / {_val(rec, 'rover_0.path_length_m')} | "
                f"{dl} / {_val(rec, 'drone_0.path_length_m')} | "
                f"{rd}; {_clearance_cells(rec, 'rover_0')} | "
                f"{dd}; {_clearance_cells(rec, 'drone_0')} |"
            )
    return lines + [""]


def clearance_section(runs: Mapping[str, RunOutcome], plan: Plan) -> list[str]:
    lines = [
        "## Minimum clearance over the main runs (m)",
        "",
        "Mean of the per-episode minima [95% CI]; paper: rover 0.25, drone 0.38 (APF), CBS "
        "0.72-0.75.",
        "",
        "| run | policy | rover centre | rover body | drone centre | drone body |",
        "|---|---|---|---|---|---|",
    ]
    keys = ("rover_0.min_clearance_m", "rover_0.min_clearance_body_m")
    keys += ("drone_0.min_clearance_m", "drone_0.min_clearance_body_m")
    for exp in experiments(plan):
        if exp.name.startswith("ablation-") or exp.name not in runs:
            continue
        row = _row(runs[exp.name])
        cells = " | ".join(_mean(row, k) for k in keys)
        lines.append(f"| `{exp.name}` | `{exp.policy}` | {cells} |")
    return lines + [""]


def _speed_comparison(records: list[dict], agent: str) -> str:
    near = [r.get(f"{agent}.speed_near_obstacles_mps") for r in records]
    away = [r.get(f"{agent}.speed_away_mps") for r in records]
    m_near, m_away = mean_ci(near)[0], mean_ci(away)[0]
    diff, lo, hi, n = paired_diff_ci(near, away)
    if diff is None:
        return f"{_num(m_near)} | {_num(m_away)} | n/a"
    ci = "" if lo is None else f" [{lo:+.3f}, {hi:+.3f}]"
    return f"{_num(m_near)} | {_num(m_away)} | {diff:+.3f}{ci} ({n} episodes)"


def speed_section(
    runs: Mapping[str, RunOutcome], plan: Plan, figures: Mapping[str, Path]
) -> list[str]:
    lines = [
        "## Speed near obstacles (the paper's velocity figure)",
        "",
        'Paper: "agents move faster with greater velocity near the region of obstacles". '
        f"Measured: mean cruising speed (farther than 1 m from start and goal) within "
        f"{NEAR_TALL_M:g} m of a tall obstacle's surface for the drone (the APF influence "
        f"distance) and within {NEAR_LOW_M:g} m of any obstacle for the rover, against "
        "elsewhere; paired difference near - away over the episodes with both [95% CI], on "
        "paper-static and paper-dynamic.",
        "",
        "| policy | agent | near (m/s) | away (m/s) | near - away (m/s) |",
        "|---|---|---|---|---|",
    ]
    for spec in plan.experts:
        records = []
        for tag in ("static", "dynamic"):
            out = runs.get(run_name(spec, tag))
            records += out.records if out else []
        for agent in ("drone_0", "rover_0"):
            lines.append(f"| `{spec}` | {agent} | {_speed_comparison(records, agent)} |")
    lines.append("")
    for spec, path in figures.items():
        lines += [f"Speed profile, `{spec}` on {SPEED_CASE}:", "", f"![{spec}]({path})", ""]
    return lines


def _ablation_runs(runs: Mapping[str, RunOutcome], label: str, plan: Plan) -> dict[str, Any]:
    shared = {"paper": PAPER_EXPERT, "default": DEFAULT_EXPERT}
    if label in shared and plan.ablation_shares_main_runs:
        return {tag: runs.get(run_name(shared[label], tag)) for tag in SUITE_TAGS.values()}
    return {tag: runs.get(ablation_name(label, tag)) for tag in SUITE_TAGS.values()}


ABLATION_CLEARANCES = (
    "rover_0.min_clearance_m",
    "rover_0.min_clearance_body_m",
    "drone_0.min_clearance_m",
)


def _ablation_row(label: str, spec: str, own: dict, base: dict) -> str:
    cells = []
    for tag in SUITE_TAGS.values():
        if own[tag] is None or label == "paper":
            cells.append(_rate(_row(own[tag])))
        else:
            cells.append(f"{_rate(_row(own[tag]))}; {paired_success_diff(own[tag], base[tag])}")
    records = [r for out in own.values() if out for r in out.records]
    causes = ", ".join(f"{c} {n}" for c, n in failure_causes(records).items()) or "-"
    clear = []
    for key in ABLATION_CLEARANCES:
        mean, lo, hi, _ = mean_ci([r.get(key) for r in records])
        clear.append(_num(mean) + ("" if lo is None else f" [{lo:.2f}, {hi:.2f}]"))
    return f"| {label} | `{spec}` | " + " | ".join([*cells, causes, *clear]) + " |"


def ablation_section(runs: Mapping[str, RunOutcome], plan: Plan) -> list[str]:
    lines = ["## Ablation: each addition of `default` alone over `paper`", ""]
    if not plan.additions or PAPER_EXPERT not in plan.experts:
        return lines + ['Not run (see "Not run" above).', ""]
    lines += [
        "Success [95% CI]; after the semicolon the paired difference from `paper` on the same "
        "episodes (points [95% CI]). Failures by cause and clearances (mean of the per-episode "
        "minima [95% CI], m) over the episodes of all three suites.",
        "",
        "| addition | SPEC | paper-static | paper-dynamic | failure | failures by cause | "
        "rover clearance, centre | rover clearance, body | drone clearance, centre |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    base = _ablation_runs(runs, "paper", plan)
    rows = [("paper", PAPER_EXPERT), *plan.additions.items()]
    if DEFAULT_EXPERT in plan.experts:
        rows.append(("default", DEFAULT_EXPERT))
    for label, spec in rows:
        lines.append(_ablation_row(label, spec, _ablation_runs(runs, label, plan), base))
    return lines + [""]


def _first(runs: Mapping[str, RunOutcome], spec: str, tag: str, key: str, scenario: str):
    rec = _episode(runs.get(run_name(spec, tag)), scenario)
    return None if rec is None else rec.get(key)


def _static_mean(runs: Mapping[str, RunOutcome], spec: str, key: str) -> float | None:
    """Mean of ``key`` over the static cases a-d of ``spec``."""
    cases = [f"paper-static-{c}" for c in PAPER["deviation"]]
    return mean_ci([_first(runs, spec, "static", key, c) for c in cases])[0]


def _per_profile(plan: Plan, value: Callable[[str], str | None]) -> str:
    """``"`expert:paper` X, `expert` Y"`` over the profiles with a value."""
    parts = [f"`{spec}` {v}" for spec in plan.experts if (v := value(spec)) is not None]
    return "; ".join(parts) or "n/a"


def _leader_speed(runs: Mapping[str, RunOutcome], spec: str) -> str | None:
    t = _first(runs, spec, "static", "leader_arrival_time_s", TABLE2["a"][0])
    length = _first(runs, spec, "static", "drone_0.path_length_m", TABLE2["a"][0])
    return None if not t or not length else f"{length:.2f} m in {t:.2f} s ({length / t:.2f} m/s)"


def _speed_gap(runs: Mapping[str, RunOutcome], spec: str) -> str | None:
    records = [r for tag in ("static", "dynamic") for r in _records(runs, run_name(spec, tag))]
    near = [r.get("drone_0.speed_near_obstacles_mps") for r in records]
    away = [r.get("drone_0.speed_away_mps") for r in records]
    diff, lo, hi, _ = paired_diff_ci(near, away)
    if diff is None:
        return None
    return f"{diff:+.3f} m/s" + ("" if lo is None else f" [{lo:+.3f}, {hi:+.3f}]")


def _records(runs: Mapping[str, RunOutcome], name: str) -> list[dict]:
    out = runs.get(name)
    return out.records if out else []


def _static_clearance(runs: Mapping[str, RunOutcome], spec: str, agent: str) -> str | None:
    """Mean centre-to-surface minimum of ``agent`` over ``spec``'s static cases."""
    records = _records(runs, run_name(spec, "static"))
    return _opt(mean_ci([r.get(f"{agent}.min_clearance_m") for r in records])[0])


def differences_section(runs: Mapping[str, RunOutcome], plan: Plan) -> list[str]:
    """What still differs from the paper, and why (measured numbers where they exist)."""
    dev = _per_profile(
        plan, lambda s: _opt(_static_mean(runs, s, "rover_0.deviation_planned_near_low_m"))
    )
    success = _per_profile(plan, lambda s: _dynamic_success(runs, s))
    everyone = [*plan.experts, *plan.cbs]
    drone_clear = "; ".join(
        f"`{s}` {v}" for s in everyone if (v := _static_clearance(runs, s, "drone_0")) is not None
    )
    return [
        "## What still differs from the paper, and why",
        "",
        "- **Layouts**: the paper publishes no obstacle layouts, starts or goals; the cases are "
        "this project's fields modelled on its figures (case mapping above), so per-case values "
        "compare in kind and scale, not point for point.",
        f"- **Table I**: deviation from the planned path near low obstacles, mean over cases a-d: "
        f"{dev} (paper 0.43-0.45 m). The paper does not say how its planned positions are "
        "sampled; here the plan is the impedance-link reference point at the same step, so the "
        "rover's tracking lag counts as deviation too. The leader-route distance of earlier "
        "reports is mostly the 0.5 m formation offset and is no longer Table I.",
        f"- **Success on paper-dynamic**: {success} (paper 90%, 27/30, all failures from "
        "obstacles faster than the agents). The suite is generated (sparse to dense, one run in "
        "three with a mover 1.5x the agents' cruise speed), not the paper's own 30 runs.",
        f"- **Table II**: the leader on static case a covers "
        f"{_per_profile(plan, lambda s: _leader_speed(runs, s))} (paper 8.18 m in 25.05 s, "
        "0.33 m/s); the speed follows from the APF gains and the drone's velocity tracking, "
        "which the paper does not give.",
        f"- **Velocity figure**: drone speed near tall obstacles minus elsewhere (paired, static "
        f"and dynamic runs): {_per_profile(plan, lambda s: _speed_gap(runs, s))}; the paper "
        "reports the agents faster near obstacles. A positive difference reproduces the claim, "
        "a negative one does not.",
        f"- **Table III**: drone centre-to-surface clearance on paper-static: "
        f"{drone_clear or 'n/a'} (paper: APF 0.37-0.38 m, CBS 0.75 m). The paper's CBS grid, "
        "margins and cost are not published; `cbs:paper` reconstructs them from its equal "
        "10.39 / 7.5 m lengths and 0.72-0.75 m clearances.",
        "- **Physics**: a Crazyflie-class quadrotor and a 0.36 x 0.26 m differential-drive rover "
        "in PyBullet at 240 Hz physics / 48 Hz control; the paper's rover and controller gains "
        "are not published, so contacts depend on this footprint (see the body-to-surface "
        "clearances).",
        "",
    ]


def _dynamic_success(runs: Mapping[str, RunOutcome], spec: str) -> str | None:
    row = _row(runs.get(run_name(spec, "dynamic")))
    return None if row is None else f"{_rate(row)} (failures: {causes_text(row)})"


def _opt(v: float | None) -> str | None:
    return None if v is None else f"{v:.2f} m"


def runs_section(timings: Mapping[str, tuple[int, float]]) -> list[str]:
    if not timings:
        return []
    total = sum(t for _, t in timings.values())
    lines = ["## Runs", "", f"Wall-clock time of this invocation: {total:.0f} s.", ""]
    lines += ["| run | episodes run now | seconds |", "|---|---|---|"]
    lines += [f"| `{n}` | {k} | {t:.1f} |" for n, (k, t) in timings.items()]
    return lines + [""]


def report_markdown(
    runs: Mapping[str, RunOutcome],
    plan: Plan,
    seed: int,
    figures: Mapping[str, Path] | None = None,
    timings: Mapping[str, tuple[int, float]] | None = None,
) -> str:
    """The whole report from the runs (missing runs show as ``n/a``)."""
    body = header(plan, seed, runs) + definitions_section()
    body += success_section(runs, plan) + deviation_section(runs, plan)
    body += leader_section(runs, plan) + cbs_section(runs, plan)
    body += clearance_section(runs, plan)
    body += speed_section(runs, plan, figures or {}) + ablation_section(runs, plan)
    body += differences_section(runs, plan) + runs_section(timings or {})
    return "\n".join(body)


# ---------------------------------------------------------------------- figures
def write_speed_figures(out: Path, runs: Mapping[str, RunOutcome], plan: Plan) -> dict[str, Path]:
    """The speed profile of ``SPEED_CASE`` for every expert profile; {SPEC: path relative to
    ``out``} of the figures written (a figure that fails is logged and left out)."""
    from eval.episode import load_trajectory
    from eval.figures import speed_figure
    from eval.plots import save_figure

    written: dict[str, Path] = {}
    for spec in plan.experts:
        outcome = runs.get(run_name(spec, "static"))
        rec = _episode(outcome, SPEED_CASE)
        if outcome is None or rec is None or not rec.get("trajectory"):
            continue
        rel = Path("figures") / f"speed_{slug(spec)}_{SPEED_CASE}.png"

        def draw(path=outcome.out / rec["trajectory"], spec=spec):
            traj, _ = load_trajectory(path)
            return speed_figure(traj, title=f"{spec} on {SPEED_CASE}")

        if save_figure(rel.name, draw, out / rel) is not None:
            written[spec] = rel
    return written


# ---------------------------------------------------------------------- command
def build_parser() -> argparse.ArgumentParser:
    from eval.cli import add_common

    p = argparse.ArgumentParser(
        prog="python -m eval paper",
        description="Run the paper's experiments and write paper_report.md.",
        epilog="A quick report (about 140 episodes, 2-3 min on one worker): --dynamic-episodes 3 "
        "--failure-episodes 5 (the ablation then uses the same counts). The full report runs "
        "about 860 episodes (about 14 min on one worker).",
    )
    p.add_argument("--out", type=Path, help="output directory (default runs/eval/paper_s<seed>)")
    p.add_argument("--dynamic-episodes", type=int, default=30, help="paper-dynamic episodes (30)")
    p.add_argument(
        "--failure-episodes",
        type=int,
        default=FAILURE_EPISODES,
        help=f"failure-suite episodes ({FAILURE_EPISODES})",
    )
    p.add_argument(
        "--ablation-episodes",
        type=int,
        help="paper-dynamic and failure episodes of each ablation run (default: the main "
        "runs' counts, whose runs then serve as the ablation's baseline)",
    )
    p.add_argument("--no-ablation", action="store_true", help="skip the ablation")
    p.add_argument("--no-cbs", action="store_true", help="skip the CBS baseline")
    add_common(p)
    return p


def check_paper_args(args: argparse.Namespace, parser: argparse.ArgumentParser) -> None:
    """Reject bad values before anything is created."""
    from eval.cli import MAX_EPISODES, check_common

    check_common(args, parser)
    for flag, value in (
        ("--dynamic-episodes", args.dynamic_episodes),
        ("--failure-episodes", args.failure_episodes),
        ("--ablation-episodes", args.ablation_episodes),
    ):
        if value is not None and not 1 <= value <= MAX_EPISODES:
            parser.error(f"argument {flag}: must lie in [1, {MAX_EPISODES}], got {value}")


def _canonical(spec: str) -> str:
    try:
        return canonical_spec(spec)
    except PolicyError:
        return spec  # left out by the availability check, which says why


def make_plan(args: argparse.Namespace, check: Callable[[str], None] = check_spec) -> Plan:
    """The report's runs for these arguments, leaving out (with a note) what cannot run."""
    experts, notes = available(EXPERT_SPECS, check)
    cbs: list[str] = []
    if args.no_cbs:
        notes.append("CBS: disabled by --no-cbs")
    else:
        cbs, more = available(CBS_SPECS, check)
        notes += more
    additions: dict[str, str] = {}
    if args.no_ablation:
        notes.append("ablation: disabled by --no-ablation")
    elif PAPER_EXPERT not in experts:
        notes.append(f"ablation: needs `{PAPER_EXPERT}`")
    else:
        found, why = ablation_additions()
        notes += [why] if why else []
        specs = {name: _canonical(addition_spec(overrides)) for name, overrides in found.items()}
        additions, more = available(specs.values(), check)
        notes += more
        additions = {n: s for n, s in specs.items() if s in additions}
    ablation = args.ablation_episodes
    return Plan(
        experts=tuple(experts),
        cbs=tuple(cbs),
        additions=additions,
        dynamic_episodes=args.dynamic_episodes,
        failure_episodes=args.failure_episodes,
        ablation_dynamic=ablation or args.dynamic_episodes,
        ablation_failure=ablation or args.failure_episodes,
        notes=tuple(notes),
    )


def paper_command(argv: Sequence[str]) -> int:
    from eval.cli import check_out, setup_logging

    parser = build_parser()
    args = parser.parse_args(argv)
    setup_logging(args.verbose)
    check_paper_args(args, parser)
    out = args.out or Path(f"runs/eval/paper_s{args.seed}")
    check_out(out, parser)
    plan = make_plan(args)
    base = RunConfig(
        seed=args.seed,
        out=out,
        workers=args.workers,
        backend=args.backend,
        address=args.address,
        progress=not args.no_progress,
        figures=not args.no_figures,
    )
    runs: dict[str, RunOutcome] = {}
    timings: dict[str, tuple[int, float]] = {}
    try:
        for exp in experiments(plan):
            print(f"== {exp.name}: {exp.policy}", flush=True)
            t0 = time.perf_counter()
            runs[exp.name] = execute_run(experiment_config(exp, base))
            timings[exp.name] = (runs[exp.name].ran, time.perf_counter() - t0)
    except (RunMismatch, BackendError, PolicyError, DigestError) as exc:
        parser.error(str(exc))
    figures = write_speed_figures(out, runs, plan) if base.figures else {}
    path = out / "paper_report.md"
    path.write_text(report_markdown(runs, plan, args.seed, figures, timings) + "\n")
    print(path.read_text())
    print(f"report: {path}")
    return 0


__all__ = ["CUSTOM_SUITE", "Plan", "experiments", "make_plan", "paper_command", "report_markdown"]
