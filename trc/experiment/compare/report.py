"""The comparison's tables in Markdown: the aggregate per method, the figures per world and method,
the ratios of trials and of their costs to ours, and what each run paid
(``trc.experiment.compare.summary``)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from trc.experiment.compare.summary import COSTS, RATIO_KEYS, ours_of
from trc.experiment.stats import BOOTSTRAP_REPS, LATE_TRIALS, fmt, fmt_bounded, fmt_interval


def fmt_ratio(est: dict[str, Any]) -> str:
    """A ratio with its interval: ``>=`` where their median is a lower bound (cut runs at their
    budget in its middle), ``<=`` where ours is, ``?`` where both are (the ratio's sense is then
    unknown); the interval's resamples count cut runs at their budget either way."""
    if est["ratio"] is None:
        return "-"
    theirs, ours = est["theirs_bound"], est["ours_bound"]
    sign = "?" if theirs and ours else ">= " if theirs else "<= " if ours else ""
    return f"{sign}{est['ratio']:.1f} [{est['low']:.1f}, {est['high']:.1f}]"


def costs_cell(figures: dict[str, Any]) -> str:
    """The collisions, the virtual collisions and the robot hours before the first / the steady
    success (``RATIO_KEYS``' costs), as three cells."""
    pairs = zip(RATIO_KEYS[2::2], RATIO_KEYS[3::2], strict=True)
    return " | ".join(
        f"{fmt_bounded(figures[a], d)} / {fmt_bounded(figures[b], d)}"
        for (a, b), d in zip(pairs, (1, 1, 3), strict=True)
    )


def markdown(
    summary: dict[str, Any],
    order: Sequence[str],
    title: str,
    notes: Sequence[str] = (),
    found_ratios: dict[str, dict[str, Any]] | None = None,
    missing: dict[str, dict[str, list[int]]] | None = None,
    ours: str | None = None,
    runs: Sequence[dict[str, Any]] = (),
) -> str:
    """The comparison's tables: the aggregate per method, what was not made (``not_made``), then
    per world and method, then the ratios to ours (``ratios``), then what each run paid
    (``runs``: ``run_costs``)."""
    names = [m for m in order if m in summary] + [m for m in summary if m not in order]
    lines = [f"# {title}", ""]
    lines += [f"- {n}" for n in notes]
    if notes:
        lines.append("")
    lines += [
        "Aggregates over each method's worlds and seeds (which worlds: the second column; a method "
        "run on fewer worlds is not comparable row by row with one run on more). Trials and what they "
        "cost: medians over every run, one that never got there counted at its budget (its costs over "
        "its whole run), `>=` where such runs reach the middle and the median is only a lower bound; "
        "beside it the median of the runs that got there, which a run that never did cannot lower. "
        "Collisions: trials that ended with a bumper pressed; virtual collisions: trials ended by a "
        "sonar depth below the stop distance; robot hours: the trials' simulated time on the robot. "
        "Late success and greedy score: interquartile mean with a 95 % stratified "
        f"bootstrap interval ({BOOTSTRAP_REPS} resamples); greedy score: the greedy path efficiency "
        "from home, 0 where the greedy run fails.",
        "",
        "| method | worlds | runs | ever reached the goal | first success (median, all runs) "
        "| first success (median of those that got there) | steady success (median, all runs) "
        "| collisions before the first / the steady success (median) | virtual collisions before the "
        "first / the steady success (median) | robot hours to the first / the steady success (median) "
        f"| success, last {LATE_TRIALS} trials (IQM [95 % CI]) | greedy score (IQM [95 % CI]) |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for m in names:
        s = summary[m]
        covered = s.get("world_names", sorted(s["worlds"]))
        lines.append(
            f"| {m} | {len(covered)} ({', '.join(covered)}) | {s['runs']} | {s['ever_reached']}/{s['runs']} "
            f"| {fmt_bounded(s['first_success_all'])} | {fmt(s['first_success'], 1)} "
            f"| {fmt_bounded(s['steady_at_all'])} | {costs_cell(s)} "
            f"| {fmt_interval(s['success_last'])} | {fmt_interval(s['greedy_score'])} |"
        )
    if missing:
        lines += [
            "",
            "Not made (no record: these worlds and seeds are in no row above or below):",
            "",
            *(
                f"- {m}: "
                + "; ".join(
                    f"{w} (seed{'s' if len(ks) > 1 else ''} {', '.join(str(k) for k in ks)})"
                    for w, ks in ws.items()
                )
                for m, ws in missing.items()
            ),
        ]
    lines += [
        "",
        "Per world (over its seeds; first success: the median and interquartile range of the seeds "
        "that reached the goal, and how many never did; collisions and robot hours before the first and "
        "the steady success: medians over the seeds, a run that never got there counted over its whole "
        "run (`>=`: a lower bound); virtual collisions: trials ended by a sonar depth below the stop "
        "distance; efficiency: shortest / driven path length):",
        "",
        "| world | method | reward | trials | first success [IQR] (never) | steady success (never) "
        "| collisions before the first / the steady success | virtual collisions before the first / the "
        "steady success | robot hours to the first / the steady success "
        "| collisions over the run | virtual collisions over the run "
        f"| success, last {LATE_TRIALS} (mean) | greedy reached "
        "| greedy efficiency (median) | env steps (median) | wall [s] (median) |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    worlds = list(dict.fromkeys(w for m in names for w in summary[m]["worlds"]))
    for w in worlds:
        for m in names:
            f = summary[m]["worlds"].get(w)
            if f is None:
                continue
            iqr = f["first_success_iqr"]
            first = "-" if iqr is None else f"{fmt(f['first_success'], 1)} [{iqr[0]:.1f}, {iqr[1]:.1f}]"
            lines.append(
                f"| {w} | {m} | {f['reward']} | {f['budget']} | {first} ({f['never']}/{f['seeds']}) "
                f"| {fmt(f['steady_at'], 1)} ({f['never_steady']}/{f['seeds']}) "
                f"| {costs_cell(f)} "
                f"| {fmt(f['collisions_run'], 0)} | {fmt(f['virtual_run'], 0)} "
                f"| {fmt(f['success_last'])} "
                f"| {f['greedy_reached']}/{f['seeds']} | {fmt(f['greedy_efficiency'])} "
                f"| {fmt(f['steps'], 0)} | {fmt(f['wall_s'], 0)} |"
            )
    against = ours if ours is not None else ours_of(summary)
    sections = ratios_section(found_ratios or {}, names, against) + runs_section(runs, names)
    return "\n".join(lines + sections) + "\n"


def runs_section(runs: Sequence[dict[str, Any]], names: Sequence[str]) -> list[str]:
    """What each run paid (``run_costs``): its trials to the first and the steady success, and its
    collisions, virtual collisions and hours on the robot before each and over the run."""
    if not runs:
        return []
    lines = [
        "",
        "Per run: the trials to the first and to the steady success (`never`: not within its "
        "budget, and its costs then over its whole run); its collisions and virtual collisions "
        "before the first success / before the steady success / over the run, and its hours on the "
        "robot to each (with the successful trial):",
        "",
        "| method | world | seed | first success | steady success | collisions | virtual collisions "
        "| robot hours |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    rank = {n: k for k, n in enumerate(names)}

    def order(r: dict[str, Any]) -> tuple[int, str, str, int]:
        return rank.get(r["method"], len(rank)), r["method"], r["world"], r["seed"]

    for r in sorted(runs, key=order):
        cells = [
            " / ".join(fmt(r[part][what], digits) for part in ("to_first", "to_steady", "run"))
            for what, digits in zip(COSTS, (0, 0, 3), strict=True)
        ]
        trials = ["never" if r[k] is None else str(r[k]) for k in ("first_success", "steady_at")]
        row = [r["method"], r["world"], str(r["seed"]), *trials, *cells]
        lines.append("| " + " | ".join(row) + " |")
    return lines


def ratios_section(found: dict[str, dict[str, Any]], names: Sequence[str], ours: str) -> list[str]:
    """The ratios theirs / ours per world: of the trials to the first and to the steady success,
    and of what the robot paid until then (collisions, virtual collisions, hours on the robot)."""
    if not found:
        return []
    lines = [
        "",
        f"Theirs / {ours}'s, per world: the trials to the first success and to the steady success "
        f"(90 % of {LATE_TRIALS} trials), and what the robot paid until then, its collisions (at "
        "least one counted on either side), its virtual collisions (likewise) and its hours on the "
        "robot; the ratio of the medians over the seeds with a 95 % bootstrap interval (seeds "
        "resampled within each method); a run that never got there counted at its budget (its "
        "costs over its whole run). A median that such runs could move is a bound: `>=` marks a "
        "lower bound (their median run never got there), "
        f"`<=` an upper bound ({ours}'s median run never did) and `?` both; a ratio without a sign "
        "is exact, however many runs beyond the median were cut.",
        "",
        "| method | world | trials to the first success | trials to the steady success "
        "| collisions before the first success | collisions before the steady success "
        "| virtual collisions before the first success | virtual collisions before the steady success "
        "| robot hours to the first success | robot hours to the steady success |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for m in [n for n in names if n in found] + [n for n in found if n not in names]:
        for w, e in found[m].items():
            cells = " | ".join(fmt_ratio(e[key]) for key in RATIO_KEYS)
            lines.append(f"| {m} | {w} | {cells} |")
    return lines
