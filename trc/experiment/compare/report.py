"""The comparison's tables in Markdown: the aggregate per method, the figures per world and method,
and the ratios of trials to ours (``trc.experiment.compare.summary``)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from trc.experiment.compare.summary import OURS
from trc.experiment.stats import BOOTSTRAP_REPS, LATE_TRIALS, fmt, fmt_interval


def fmt_ratio(est: dict[str, Any]) -> str:
    """A ratio with its interval: ``>=`` where their median is a lower bound (cut runs at their
    budget in its middle), ``<=`` where ours is, ``?`` where both are (the ratio's sense is then
    unknown); the interval's resamples count cut runs at their budget either way."""
    if est["ratio"] is None:
        return "-"
    theirs, ours = est["theirs_bound"], est["ours_bound"]
    sign = "?" if theirs and ours else ">= " if theirs else "<= " if ours else ""
    return f"{sign}{est['ratio']:.1f} [{est['low']:.1f}, {est['high']:.1f}]"


def markdown(
    summary: dict[str, Any],
    order: Sequence[str],
    title: str,
    notes: Sequence[str] = (),
    found_ratios: dict[str, dict[str, Any]] | None = None,
) -> str:
    """The comparison's tables: the aggregate per method, then per world and method, then the
    ratios to ours (``ratios``)."""
    names = [m for m in order if m in summary] + [m for m in summary if m not in order]
    lines = [f"# {title}", ""]
    lines += [f"- {n}" for n in notes]
    if notes:
        lines.append("")
    lines += [
        f"Aggregates over all worlds and seeds: interquartile mean with a 95 % stratified bootstrap "
        f"interval ({BOOTSTRAP_REPS} resamples). Greedy score: the greedy path efficiency from home, "
        "0 where the greedy run fails.",
        "",
        "| method | runs | ever reached the goal | first success (median) "
        f"| success, last {LATE_TRIALS} trials (IQM [95 % CI]) | greedy score (IQM [95 % CI]) |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    for m in names:
        s = summary[m]
        lines.append(
            f"| {m} | {s['runs']} | {s['ever_reached']}/{s['runs']} | {fmt(s['first_success'])} "
            f"| {fmt_interval(s['success_last'])} | {fmt_interval(s['greedy_score'])} |"
        )
    lines += [
        "",
        "Per world (over its seeds; first success: the median and interquartile range of the seeds "
        "that reached the goal, and how many never did; efficiency: shortest / driven path length):",
        "",
        "| world | method | reward | trials | first success [IQR] (never) | steady success (never) "
        f"| success, last {LATE_TRIALS} (mean) | greedy reached "
        "| greedy efficiency (median) | env steps (median) | wall [s] (median) |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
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
                f"| {fmt(f['success_last'])} "
                f"| {f['greedy_reached']}/{f['seeds']} | {fmt(f['greedy_efficiency'])} "
                f"| {fmt(f['steps'], 0)} | {fmt(f['wall_s'], 0)} |"
            )
    return "\n".join(lines + ratios_section(found_ratios or {}, names)) + "\n"


def ratios_section(found: dict[str, dict[str, Any]], names: Sequence[str]) -> list[str]:
    """The ratios of trials to the first and to the steady success, theirs / ours, per world."""
    if not found:
        return []
    lines = [
        "",
        f"Trials to the first success and to the steady success (90 % of {LATE_TRIALS} trials), "
        f"theirs / {OURS}'s: the ratio of the medians over the seeds with a 95 % bootstrap interval "
        "(seeds resampled within each method); a run that never got there counted at its budget. "
        "A median that such runs could move is a bound: `>=` marks a lower bound (their median "
        f"run never got there), `<=` an upper bound ({OURS}'s median run never did) and `?` both; "
        "a ratio without a sign is exact, however many runs beyond the median were cut.",
        "",
        "| method | world | first success, theirs / ours | steady success, theirs / ours |",
        "| --- | --- | --- | --- |",
    ]
    for m in [n for n in names if n in found] + [n for n in found if n not in names]:
        for w, e in found[m].items():
            lines.append(f"| {m} | {w} | {fmt_ratio(e['first_success'])} | {fmt_ratio(e['steady_at'])} |")
    return lines
