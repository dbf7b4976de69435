"""Aggregate episode records into summary rows (``summary.json``) and ``summary.md``.

Rows: one per (suite, policies) with ``group == "all"``, plus one per scenario when a suite has
a few repeated scenarios (e.g. the paper's static cases) and one per speed ratio when a suite
has several (the failure ladder). Means carry 95 % t intervals, the success rate a Wilson one.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable, Iterable
from typing import Any

from eval.stats import mean_ci, wilson

AGENT_METRICS = (
    "path_length_m",
    "min_clearance_m",
    "mean_speed_mps",
    "max_speed_mps",
    "arrival_time_s",
    "deviation_m",
    "deviation_max_m",
    "deviation_near_low_m",
    "deviation_near_low_max_m",
    "link_length_mean_m",
    "link_length_max_m",
    "planned_deviation_m",
    "planned_deviation_max_m",
)
EPISODE_METRICS = ("completion_time_s", "duration_s")
MAX_SCENARIO_GROUPS = 10


def metric_names(records: Iterable[dict]) -> list[str]:
    """The numeric metrics present in the records, episode-level first, then per agent."""
    keys: dict[str, None] = {}
    for r in records:
        for k in r:
            if k in EPISODE_METRICS or k.rpartition(".")[2] in AGENT_METRICS:
                keys[k] = None
    agents = sorted({k.partition(".")[0] for k in keys if "." in k})
    ordered = [k for k in EPISODE_METRICS if k in keys]
    for a in agents:
        ordered += [f"{a}.{m}" for m in AGENT_METRICS if f"{a}.{m}" in keys]
    return ordered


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


def overview_table(rows: list[dict]) -> list[str]:
    lines = [
        "| suite | group | policies | episodes | success [95% CI] | completion time (s) |",
        "|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['suite']} | {r['group']} | {r['policies']} | {r['episodes']} | {rate_text(r)} "
            f"| {fmt(r.get('completion_time_s'), r.get('completion_time_s.ci95'))} |"
        )
    return lines


def metrics_table(rows: list[dict]) -> list[str]:
    """Metrics (rows) by group (columns) for one (suite, policies)."""
    names = metric_names(rows)
    head = "| metric | " + " | ".join(r["group"] for r in rows) + " |"
    lines = [head, "|---" * (len(rows) + 1) + "|"]
    lines.append("| success | " + " | ".join(rate_text(r) for r in rows) + " |")
    for name in names:
        cells = [fmt(r.get(name), r.get(f"{name}.ci95")) for r in rows]
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return lines


def markdown(rows: list[dict], title: str = "Evaluation summary") -> str:
    lines = [
        f"# {title}",
        "",
        "Mean [95% CI]: Wilson for rates, Student t for means "
        "(over the episodes where a metric is defined; completion time over successes).",
        "",
    ]
    lines += overview_table(rows) + [""]
    for suite, policies in dict.fromkeys((r["suite"], r["policies"]) for r in rows):
        sub = [r for r in rows if r["suite"] == suite and r["policies"] == policies]
        lines += [f"## {suite} -- {policies}", ""] + metrics_table(sub) + [""]
    return "\n".join(lines)
