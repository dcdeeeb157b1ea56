"""The comparison's report: per method and world the trials to the first success (median and
interquartile range over the seeds that reached the goal), the late success, the greedy path
efficiency from home, environment steps and wall time; per method over all worlds and seeds the
interquartile mean with a 95 % stratified bootstrap interval (``trc.experiment.stats``) of the
late success and of the greedy score (the greedy efficiency, 0 where the greedy run fails); and
the figure of success against trials."""

from __future__ import annotations

import statistics
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from trc.envs.steady import first_steady
from trc.experiment.stats import (
    BOOTSTRAP_REPS,
    BOOTSTRAP_SEED,
    LATE_TRIALS,
    fmt,
    fmt_interval,
    interval,
    median,
    median_is_bound,
    quartiles,
    ratio_interval,
)

WINDOW = 10  # trials of the running success rate in the figure
OURS = "biasing"  # the method the ratios are taken against


def greedy_score(record: dict[str, Any]) -> float:
    """The greedy path efficiency, 0 where the greedy run did not reach the goal."""
    e = record["greedy_efficiency"]
    return float(e) if e is not None else 0.0


def steady_of(record: dict[str, Any]) -> int | None:
    """The trials to the run's first steady success (``trc.envs.steady.first_steady``), from its
    successes where the record predates the field."""
    if "steady_at" in record:
        return record["steady_at"]  # type: ignore[no-any-return]
    return first_steady(record["successes"])


def per_world(records: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """One method's figures in one world, over its seeds."""
    firsts = [None if r["first_success"] is None else float(r["first_success"]) for r in records]
    steadies = [steady_of(r) for r in records]
    return {
        "seeds": len(records),
        "budget": records[0]["budget"],
        "reward": records[0].get("reward", "paper"),
        "first_success": median(firsts),
        "first_success_iqr": quartiles(firsts),
        "never": sum(f is None for f in firsts),
        "steady_at": median([None if v is None else float(v) for v in steadies]),
        "never_steady": sum(v is None for v in steadies),
        "success_last": statistics.mean(r["success_last"] for r in records),
        "greedy_reached": sum(r["greedy_outcome"] == "goal" for r in records),
        "greedy_efficiency": median([r["greedy_efficiency"] for r in records]),
        "steps": median([r["steps"] for r in records]),
        "wall_s": median([r["wall_s"] for r in records]),
    }


def _grouped(records: Sequence[dict[str, Any]]) -> dict[str, dict[str, list[dict[str, Any]]]]:
    """method -> world -> records (by seed)."""
    out: dict[str, dict[str, list[dict[str, Any]]]] = {}
    for r in records:
        out.setdefault(r["method"], {}).setdefault(r["world"], []).append(r)
    for worlds in out.values():
        for rs in worlds.values():
            rs.sort(key=lambda r: r["seed"])
    return out


def censored(records: Sequence[dict[str, Any]], key: str) -> tuple[list[float], list[bool]]:
    """The trials to the first (``key`` "first_success") or steady ("steady_at") success of
    each record, a run that never got there counted at its budget (a lower bound); and which
    were so counted."""
    values, cut = [], []
    for r in records:
        v = r["first_success"] if key == "first_success" else steady_of(r)
        cut.append(v is None)
        values.append(float(r["budget"]) if v is None else float(v))
    return values, cut


def ratios(records: Sequence[dict[str, Any]], ours: str = OURS) -> dict[str, dict[str, Any]]:
    """Per other method and world: its trials to the first and to the steady success over ours
    (median over median, ``trc.experiment.stats.ratio_interval``), a run of either that never got
    there counted at its budget. Where a side's median is a lower bound
    (``trc.experiment.stats.median_is_bound``: a cut run is a middle one), the ratio is a lower
    bound (theirs) or an upper bound (ours) or, both, of unknown sense; else it is exact, however
    many runs were cut."""
    grouped = _grouped(records)
    mine = grouped.get(ours, {})
    out: dict[str, dict[str, Any]] = {}
    for method, worlds in grouped.items():
        if method == ours:
            continue
        for world, rs in worlds.items():
            base = mine.get(world)
            if not base:
                continue
            entry: dict[str, Any] = {}
            for key in ("first_success", "steady_at"):
                theirs, cut_theirs = censored(rs, key)
                ours_v, cut_ours = censored(base, key)
                est = ratio_interval(theirs, ours_v)
                entry[key] = {
                    **est,
                    "theirs_cut": sum(cut_theirs),
                    "ours_cut": sum(cut_ours),
                    "theirs_bound": median_is_bound(theirs, cut_theirs),
                    "ours_bound": median_is_bound(ours_v, cut_ours),
                    "seeds": len(rs),
                }
            out.setdefault(method, {})[world] = entry
    return out


def fmt_ratio(est: dict[str, Any]) -> str:
    """A ratio with its interval: ``>=`` where their median is a lower bound (cut runs at their
    budget in its middle), ``<=`` where ours is, ``?`` where both are (the ratio's sense is then
    unknown); the interval's resamples count cut runs at their budget either way."""
    if est["ratio"] is None:
        return "-"
    theirs, ours = est["theirs_bound"], est["ours_bound"]
    sign = "?" if theirs and ours else ">= " if theirs else "<= " if ours else ""
    return f"{sign}{est['ratio']:.1f} [{est['low']:.1f}, {est['high']:.1f}]"


def summarize(records: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """Per method: per world figures, and the aggregate over its worlds and seeds."""
    summary: dict[str, Any] = {}
    for method, worlds in _grouped(records).items():
        runs = [r for rs in worlds.values() for r in rs]
        summary[method] = {
            "worlds": {w: per_world(rs) for w, rs in worlds.items()},
            "runs": len(runs),
            "ever_reached": sum(r["first_success"] is not None for r in runs),
            "first_success": median([r["first_success"] for r in runs]),
            "success_last": interval([[r["success_last"] for r in rs] for rs in worlds.values()]),
            "greedy_score": interval([[greedy_score(r) for r in rs] for rs in worlds.values()]),
        }
    return summary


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


def success_curve(successes: Sequence[int], window: int = WINDOW) -> npt.NDArray[np.float64]:
    """The running success rate over the last ``window`` trials (fewer at the start), per trial."""
    s = np.cumsum(np.asarray(successes, dtype=float))
    n = np.arange(1, len(s) + 1)
    lo = np.maximum(n - window, 0)
    before = np.concatenate([[0.0], s])[lo]
    return (s - before) / (n - lo)


PALETTE = (
    *(f"C{k}" for k in range(10)),
    "black",
    "darkgoldenrod",
    "teal",
    "indigo",
    "crimson",
    "darkolivegreen",
)  # a colour per method: matplotlib's ten, then six apart from them


def held_curves(runs: Sequence[dict[str, Any]], until_steady: bool) -> npt.NDArray[np.float64]:
    """The runs' running success rates (``success_curve``) as a (runs, trials) array. Runs of one
    budget have one length; a run that stopped at its steady success (``until_steady``) is held
    at its last rate up to the longest run, since it stopped because it was steady; else the
    runs are cut to the shortest."""
    curves = [success_curve(r["successes"]) for r in runs]
    if not until_steady:
        n = min(len(c) for c in curves)
        return np.array([c[:n] for c in curves])
    n = max(len(c) for c in curves)
    return np.array([np.concatenate([c, np.full(n - len(c), c[-1])]) for c in curves])


def figure(records: Sequence[dict[str, Any]], order: Sequence[str], out: Path, title: str) -> Path:
    """Success rate against trials, one panel per world and in it per method: the mean over its
    seeds and a 95 % bootstrap band of that mean (``held_curves``). Per world, so that methods
    run on different sets of worlds (a budget factor on some only) are never drawn as one
    average; one x scale for all panels, logarithmic beyond 100 trials."""
    from trc.experiment.figures import save_figure
    from trc.worlds.drawing import plt

    grouped = _grouped(records)
    names = list(dict.fromkeys([m for m in order if m in grouped] + list(grouped)))
    worlds = list(dict.fromkeys(w for m in names for w in grouped[m]))
    rng = np.random.default_rng(BOOTSTRAP_SEED)
    styles = ("-", "--", "-.", ":")
    cols = min(3, max(1, len(worlds)))
    rows = -(-max(1, len(worlds)) // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols + 2.2, 3.3 * rows), squeeze=False, sharey=True)
    drawn: dict[str, Any] = {}
    shown: dict[str, list[int]] = {}  # per method: the runs drawn, and in how many worlds
    longest = 1
    for ax, world in zip(axes.flat, worlds, strict=False):
        for k, m in enumerate(names):
            runs = [r for r in grouped[m].get(world, []) if r["successes"]]
            if not runs:
                continue
            curves = held_curves(runs, any(r.get("until_steady") for r in runs))
            mean = curves.mean(axis=0)
            picks = rng.integers(0, len(curves), size=(500, len(curves)))
            lo, hi = np.quantile(curves[picks].mean(axis=1), [0.025, 0.975], axis=0)
            x = np.arange(1, curves.shape[1] + 1)
            color = PALETTE[k % len(PALETTE)]
            style = styles[(k + k // len(PALETTE)) % len(styles)]
            (line,) = ax.plot(x, mean, color=color, ls=style, lw=1.4)
            ax.fill_between(x, lo, hi, color=color, alpha=0.15, lw=0)
            drawn.setdefault(m, line)
            count = shown.setdefault(m, [0, 0])
            count[0] += len(runs)
            count[1] += 1
            longest = max(longest, curves.shape[1])
        ax.set_title(world, fontsize=9)
        ax.set_xlabel("trial (episode from home)", fontsize=8)
        ax.grid(alpha=0.3)
    for ax in axes.flat[: len(worlds)]:
        if longest > 100:
            ax.set_xscale("log")
        ax.set_xlim(1, max(longest, 2))  # one trial: a span to draw it in
        ax.set_ylim(-0.02, 1.02)
    for ax in axes.flat[len(worlds) :]:
        ax.set_visible(False)
    for ax in axes[:, 0]:
        ax.set_ylabel(f"success rate (last {WINDOW} trials)", fontsize=8)
    fig.legend(
        list(drawn.values()),
        [f"{m} ({shown[m][0]} runs, {shown[m][1]} world{'s' if shown[m][1] > 1 else ''})" for m in drawn],
        fontsize=7,
        loc="upper left",
        bbox_to_anchor=(1.0, 0.95),
    )
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    return save_figure(fig, out)
