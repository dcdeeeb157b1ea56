"""The comparison's figures from its records: per method and world the trials to the first and to
the steady success (median and interquartile range over the seeds), the late success, the greedy
path efficiency from home, environment steps and wall time; per method over all worlds and seeds
the interquartile mean with a 95 % stratified bootstrap interval (``trc.experiment.stats``) of the
late success and of the greedy score (the greedy efficiency, 0 where the greedy run fails); and
the ratios of trials to ours."""

from __future__ import annotations

import statistics
from collections.abc import Sequence
from typing import Any

from trc.envs.steady import first_steady
from trc.experiment.stats import interval, median, median_is_bound, quartiles, ratio_interval

OURS = "biasing"  # the method the ratios are taken against


def greedy_score(record: dict[str, Any]) -> float:
    """The greedy path efficiency, 0 where the greedy run did not reach the goal."""
    e = record["greedy_efficiency"]
    return float(e) if e is not None else 0.0


def trials_to_steady(record: dict[str, Any]) -> int | None:
    """The trials to the run's first steady success (``trc.envs.steady.first_steady``): as the
    record has it, or from its successes where the record predates the field."""
    if "steady_at" in record:
        return record["steady_at"]  # type: ignore[no-any-return]
    return first_steady(record["successes"])


def per_world(records: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """One method's figures in one world, over its seeds."""
    firsts = [None if r["first_success"] is None else float(r["first_success"]) for r in records]
    steadies = [trials_to_steady(r) for r in records]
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


def by_method_world(records: Sequence[dict[str, Any]]) -> dict[str, dict[str, list[dict[str, Any]]]]:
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
        v = r["first_success"] if key == "first_success" else trials_to_steady(r)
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
    grouped = by_method_world(records)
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


def summarize(records: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """Per method: per world figures, and the aggregate over its worlds and seeds."""
    summary: dict[str, Any] = {}
    for method, worlds in by_method_world(records).items():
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
