"""Aggregate episode records into summary rows (``summary.json``) and ``summary.md``.

Rows: one per (suite, policies) with ``group == "all"``, plus one per scenario when a suite has
a few repeated scenarios (e.g. the paper's static cases) and one per speed ratio when a suite
has several (the failure ladder). Means carry 95 % t intervals, the success rate a Wilson one;
``failure_causes`` counts the failed episodes by cause (``hetswarm_marl.metrics.FAILURE_CAUSES``;
records from before the cause was recorded are classified from their fields).

Two runs of the same episodes under different policies pair up (``paired_rows``: same suite,
index, scenario and seed): the success difference and each episode metric's difference with a
paired 95 % interval (``python -m eval compare DIR_A DIR_B``, ``python -m train.compare``).
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable, Iterable
from typing import Any

from eval.stats import mean_ci, paired_diff_ci, wilson
from hetswarm_marl.metrics import FAILURE_CAUSES, record_failure_cause

AGENT_METRICS = (
    "path_length_m",
    "min_clearance_m",
    "min_clearance_body_m",
    "mean_speed_mps",
    "max_speed_mps",
    "speed_near_obstacles_mps",
    "speed_away_mps",
    "arrival_time_s",
    "deviation_planned_m",
    "deviation_planned_max_m",
    "deviation_planned_near_low_m",
    "deviation_planned_near_low_max_m",
    "deviation_from_leader_route_m",
    "deviation_from_leader_route_max_m",
    "deviation_from_leader_route_near_low_m",
    "deviation_from_leader_route_near_low_max_m",
    "disconnected_share",
    "link_length_mean_m",
    "link_length_max_m",
)
LEGACY_AGENT_METRICS = (
    "deviation_m",
    "deviation_max_m",
    "deviation_near_low_m",
    "deviation_near_low_max_m",
    "planned_deviation_m",
    "planned_deviation_max_m",
)
"""Names used by records written before the metrics were renamed (``deviation_m`` is today's
``deviation_from_leader_route_m``, with a 1 m near-low region); summarised under their names."""
EPISODE_METRICS = ("completion_time_s", "leader_arrival_time_s", "duration_s")
_ALL_AGENT_METRICS = AGENT_METRICS + LEGACY_AGENT_METRICS
MAX_SCENARIO_GROUPS = 10


def metric_names(records: Iterable[dict]) -> list[str]:
    """The numeric metrics present in the records, episode-level first, then per agent."""
    keys: dict[str, None] = {}
    for r in records:
        for k in r:
            if k in EPISODE_METRICS or k.rpartition(".")[2] in _ALL_AGENT_METRICS:
                keys[k] = None
    agents = sorted({k.partition(".")[0] for k in keys if "." in k})
    ordered = [k for k in EPISODE_METRICS if k in keys]
    for a in agents:
        ordered += [f"{a}.{m}" for m in _ALL_AGENT_METRICS if f"{a}.{m}" in keys]
    return ordered


def failure_causes(records: Iterable[dict]) -> dict[str, int]:
    """{cause: count} over the failed episodes, in ``FAILURE_CAUSES`` order."""
    counts = Counter(record_failure_cause(r) for r in records if not r.get("success"))
    order = {c: i for i, c in enumerate(FAILURE_CAUSES)}
    return {str(c): counts[c] for c in sorted(counts, key=lambda c: order.get(c, len(order)))}


def summarize(records: list[dict], extra: dict[str, Any] | None = None) -> dict[str, Any]:
    """One summary row for a list of episode records."""
    n = len(records)
    k = sum(bool(r.get("success")) for r in records)
    row: dict[str, Any] = dict(extra or {})
    row |= {
        "episodes": n,
        "successes": k,
        "success_rate": k / n if n else None,
        "success_rate.ci95": list(wilson(k, n)),
        "termination_reasons": dict(Counter(str(r.get("termination_reason")) for r in records)),
        "failure_causes": failure_causes(records),
        "collisions": dict(
            Counter(
                f"{r['collision_agent']}:{r['collision_kind']}"
                for r in records
                if r.get("collision_agent")
            )
        ),
    }
    for name in metric_names(records):
        mean, lo, hi, m = mean_ci([r.get(name) for r in records])
        row[name] = mean
        row[f"{name}.ci95"] = None if lo is None else [lo, hi]
        row[f"{name}.n"] = m
    return row


def _groups(records: list[dict]) -> list[tuple[str, Callable[[dict], bool], dict]]:
    out: list[tuple[str, Callable[[dict], bool], dict]] = [("all", lambda r: True, {})]
    names = list(dict.fromkeys(r["scenario"] for r in records))
    if 1 < len(names) <= MAX_SCENARIO_GROUPS:
        for s in names:
            out.append((f"scenario={s}", lambda r, s=s: r["scenario"] == s, {"scenario": s}))
    ratios = sorted({r["speed_ratio"] for r in records if r.get("speed_ratio") is not None})
    if len(ratios) > 1:
        for v in ratios:
            out.append(
                (f"speed_ratio={v:g}", lambda r, v=v: r.get("speed_ratio") == v, {"speed_ratio": v})
            )
    return out


def summary_rows(records: list[dict]) -> list[dict[str, Any]]:
    """Rows for every (suite, policies) and their groups, in a fixed order."""
    rows = []
    keys = list(dict.fromkeys((r["suite"], r["policies"]) for r in records))
    for suite, policies in keys:
        sub = [r for r in records if r["suite"] == suite and r["policies"] == policies]
        for group, keep, extra in _groups(sub):
            base = {"suite": suite, "policies": policies, "group": group} | extra
            rows.append(summarize([r for r in sub if keep(r)], base))
    return rows


# ---------------------------------------------------------------------- markdown
def fmt(value: Any, ci: list | None = None, digits: int = 2) -> str:
    if value is None:
        return "-"
    text = f"{value:.{digits}f}"
    if ci:
        text += f" [{ci[0]:.{digits}f}, {ci[1]:.{digits}f}]"
    return text


def rate_text(row: dict) -> str:
    lo, hi = row["success_rate.ci95"]
    rate = row["success_rate"]
    if rate is None:
        return "-"
    return (
        f"{100 * rate:.0f}% ({row['successes']}/{row['episodes']}) [{100 * lo:.0f}, {100 * hi:.0f}]"
    )


def causes_text(row: dict) -> str:
    """``"fast_obstacle 2, time_out 1"``, or ``"-"`` without failures."""
    causes = row.get("failure_causes") or {}
    return ", ".join(f"{c} {n}" for c, n in causes.items()) or "-"


def overview_table(rows: list[dict]) -> list[str]:
    lines = [
        "| suite | group | policies | episodes | success [95% CI] | failures by cause "
        "| completion time (s) |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['suite']} | {r['group']} | {r['policies']} | {r['episodes']} | {rate_text(r)} "
            f"| {causes_text(r)} "
            f"| {fmt(r.get('completion_time_s'), r.get('completion_time_s.ci95'))} |"
        )
    return lines


def metrics_table(rows: list[dict]) -> list[str]:
    """Metrics (rows) by group (columns) for one (suite, policies)."""
    names = metric_names(rows)
    head = "| metric | " + " | ".join(r["group"] for r in rows) + " |"
    lines = [head, "|---" * (len(rows) + 1) + "|"]
    lines.append("| success | " + " | ".join(rate_text(r) for r in rows) + " |")
    lines.append("| failures by cause | " + " | ".join(causes_text(r) for r in rows) + " |")
    for name in names:
        cells = [fmt(r.get(name), r.get(f"{name}.ci95")) for r in rows]
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return lines


def markdown(rows: list[dict], title: str = "Evaluation summary") -> str:
    lines = [
        f"# {title}",
        "",
        "Mean [95% CI]: Wilson for rates, Student t for means "
        "(over the episodes where a metric is defined; completion time over successes). "
        'Metric definitions: docs/architecture.md, "Metrics"; failure causes: '
        + ", ".join(FAILURE_CAUSES)
        + ".",
        "",
    ]
    lines += overview_table(rows) + [""]
    for suite, policies in dict.fromkeys((r["suite"], r["policies"]) for r in rows):
        sub = [r for r in rows if r["suite"] == suite and r["policies"] == policies]
        lines += [f"## {suite} -- {policies}", ""] + metrics_table(sub) + [""]
    return "\n".join(lines)


# ---------------------------------------------------------------------- paired runs
EPISODE_KEY_FIELDS = ("suite", "index", "scenario", "seed")
"""What makes two records the same episode under two policies (the key without policies)."""


def episode_key(record: dict) -> tuple:
    return tuple(record[f] for f in EPISODE_KEY_FIELDS)


def pair_records(a: list[dict], b: list[dict]) -> list[tuple[dict, dict]]:
    """``(a, b)`` records of the same episodes, in ``a``'s order."""
    by_key = {episode_key(r): r for r in b}
    return [(r, by_key[k]) for r in a if (k := episode_key(r)) in by_key]


def paired_row(pairs: list[tuple[dict, dict]], extra: dict[str, Any] | None = None) -> dict:
    """Success of A and B over the same episodes and the paired difference A - B with its 95 %
    t interval (``eval.stats.paired_diff_ci``; held to the possible [-1, 1] for the success
    rate, which a t interval on few episodes can overshoot); the same for each episode-level
    metric, over
    the pairs where both define it (``<metric>.diff``, ``.diff.ci95``, ``.diff.n``)."""
    a_ok = [bool(x.get("success")) for x, _ in pairs]
    b_ok = [bool(y.get("success")) for _, y in pairs]
    mean, lo, hi, _ = paired_diff_ci([float(v) for v in a_ok], [float(v) for v in b_ok])
    row: dict[str, Any] = dict(extra or {})
    row |= {
        "pairs": len(pairs),
        "a_successes": sum(a_ok),
        "b_successes": sum(b_ok),
        "success_diff": mean,
        "success_diff.ci95": None if lo is None else [max(lo, -1.0), min(hi, 1.0)],
        "a_only": sum(x and not y for x, y in zip(a_ok, b_ok, strict=True)),
        "b_only": sum(y and not x for x, y in zip(a_ok, b_ok, strict=True)),
    }
    present = {k for x, y in pairs for k in (*x, *y)}
    for name in (m for m in EPISODE_METRICS if m in present):
        values = ([x.get(name) for x, _ in pairs], [y.get(name) for _, y in pairs])
        mean, lo, hi, n = paired_diff_ci(*values)
        row[f"{name}.diff"] = mean
        row[f"{name}.diff.ci95"] = None if lo is None else [lo, hi]
        row[f"{name}.diff.n"] = n
    return row


def paired_rows(a: list[dict], b: list[dict]) -> list[dict[str, Any]]:
    """Paired rows (``paired_row``) of the episodes two runs share: per suite, ``group ==
    "all"`` and the groups of ``summary_rows`` (scenario, speed ratio)."""
    pairs = pair_records(a, b)
    rows = []
    for suite in dict.fromkeys(x["suite"] for x, _ in pairs):
        sub = [p for p in pairs if p[0]["suite"] == suite]
        for group, keep, extra in _groups([x for x, _ in sub]):
            base = {"suite": suite, "group": group} | extra
            rows.append(paired_row([p for p in sub if keep(p[0])], base))
    return rows


def signed(value: float | None, ci: list | None = None, digits: int = 2, unit: float = 1.0) -> str:
    """A difference with its sign and interval, ``"+0.30 [+0.18, +0.42]"`` (``unit`` 100:
    rates in percentage points)."""
    if value is None:
        return "-"
    text = f"{unit * value:+.{digits}f}"
    return text + (f" [{unit * ci[0]:+.{digits}f}, {unit * ci[1]:+.{digits}f}]" if ci else "")


def paired_markdown(rows: list[dict], label_a: str, label_b: str) -> str:
    """The paired comparison of two runs as Markdown."""
    lines = [
        "# Paired comparison",
        "",
        f"A: {label_a}",
        f"B: {label_b}",
        "",
        "A - B over the episodes both ran (same suite, index, scenario and seed): mean "
        "difference [95% t interval of the paired differences]; success in percentage points.",
        "",
        "| suite | group | pairs | A success | B success | A - B success (points) [95% CI] "
        "| only A succeeded | only B succeeded |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        n = r["pairs"]
        diff = signed(r["success_diff"], r["success_diff.ci95"], 1, 100.0)
        lines.append(
            f"| {r['suite']} | {r['group']} | {n} | {r['a_successes']}/{n} "
            f"| {r['b_successes']}/{n} | {diff} "
            f"| {r['a_only']} | {r['b_only']} |"
        )
    metric_rows = [
        (r, m) for r in rows if r["group"] == "all" for m in EPISODE_METRICS if f"{m}.diff" in r
    ]
    if metric_rows:
        lines += ["", "| suite | metric | pairs defined | A - B [95% CI] |", "|---|---|---|---|"]
        for r, m in metric_rows:
            diff = signed(r[f"{m}.diff"], r[f"{m}.diff.ci95"])
            lines.append(f"| {r['suite']} | {m} | {r[f'{m}.diff.n']} | {diff} |")
    return "\n".join(lines)
