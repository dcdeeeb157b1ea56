"""The comparison's figures from its records: per method and world the trials to the first and to
the steady success (median and interquartile range over the seeds), what the robot paid for them
(collisions, virtual collisions and time on the robot before each, and over the run), the late
success, the greedy path efficiency from home, environment steps and wall time; per method over
all worlds and seeds the medians of the trials and of what they cost, a run that never got there
counted at its budget (a bound where such runs reach the middle), beside the median of those that
got there, and the interquartile mean with a 95 % stratified bootstrap interval
(``trc.experiment.stats``) of the late success and of the greedy score (the greedy efficiency, 0
where the greedy run fails); and the ratios of trials and of costs to ours."""

from __future__ import annotations

import statistics
from collections.abc import Iterable, Sequence
from typing import Any

from hal import RobotSpec
from trc.envs.steady import first_steady
from trc.experiment.stats import bounded_median, interval, median, median_is_bound, quartiles, ratio_interval

#: the methods the ratios are taken against: the first of them a comparison has records of
#: (learning by biasing with the defaults, the map bias; else with the paper's fuzzy bias)
OURS = ("biasing-map", "biasing")
PERIOD_S = RobotSpec.control_period_s  # a trial's step on the robot [s]
#: what a ratio is taken of: the trials to the first and to the steady success, and what the robot
#: paid until then: its collisions (a bumper pressed), its virtual collisions (a sonar depth below
#: the stop distance: a trial ended before a bump) and its time on the robot [h]
RATIO_KEYS = (
    "first_success",
    "steady_at",
    "collisions_to_first",
    "collisions_to_steady",
    "virtual_to_first",
    "virtual_to_steady",
    "robot_h_to_first",
    "robot_h_to_steady",
)
#: what the robot pays (``costs``): its collisions, its virtual collisions, its time on it [h]
COSTS = ("collisions", "virtual", "robot_h")
#: the costs that count trials: a ratio counts none as one on both sides
COUNTED = COSTS[:2]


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


def costs(record: dict[str, Any]) -> dict[str, Any] | None:
    """What the robot paid in a run: its collisions (a bumper pressed), its virtual collisions
    and its time on the robot [h], over the trials up to and with the first success, up to and
    with the trial that made the first steady success, and over the whole run; where the run never
    got there, over the whole run (a lower bound, ``*_cut``). ``None`` for a record that keeps no
    trial's outcome."""
    letters, steps = record.get("episode_outcomes"), record.get("episode_steps")
    if letters is None or steps is None:
        return None
    first, steady = record["first_success"], trials_to_steady(record)

    def until(n: int | None) -> dict[str, float]:
        part = letters if n is None else letters[:n]
        seconds = sum(steps if n is None else steps[:n]) * PERIOD_S
        return {"collisions": part.count("c"), "virtual": part.count("v"), "robot_h": seconds / 3600}

    return {
        "to_first": until(first),
        "to_steady": until(steady),
        "run": until(None),
        "first_cut": first is None,
        "steady_cut": steady is None,
    }


def run_costs(records: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per run (method, world, seed) of the records that keep their trials: its trials to the
    first and to the steady success (``None``: never) and what the robot paid (``costs``)."""
    out = []
    for r in sorted(records, key=lambda r: (r["method"], r["world"], r["seed"])):
        c = costs(r)
        if c is not None:
            out.append(
                {
                    "method": r["method"],
                    "world": r["world"],
                    "seed": r["seed"],
                    "budget": r["budget"],
                    "first_success": r["first_success"],
                    "steady_at": trials_to_steady(r),
                    **c,
                }
            )
    return out


def censored_cost(records: Sequence[dict[str, Any]], key: str) -> tuple[list[float], list[bool]]:
    """``key`` (``collisions_to_first``, ``robot_h_to_steady``, ...) of each record that keeps its
    trials, a run that never got there counted over its whole run (a lower bound); and which were
    so counted."""
    what, _, until = key.partition("_to_")
    values, cut = [], []
    for r in records:
        c = costs(r)
        if c is None:
            continue
        values.append(float(c[f"to_{until}"][what]))
        cut.append(bool(c[f"{until}_cut"]))
    return values, cut


def censored_any(records: Sequence[dict[str, Any]], key: str) -> tuple[list[float], list[bool]]:
    """``censored`` for the trials, ``censored_cost`` for what they cost."""
    return censored(records, key) if key in ("first_success", "steady_at") else censored_cost(records, key)


def per_world(records: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """One method's figures in one world, over its seeds."""
    firsts = [None if r["first_success"] is None else float(r["first_success"]) for r in records]
    paid = [c for r in records if (c := costs(r)) is not None]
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
        **{key: bounded_median(*censored_cost(records, key)) for key in RATIO_KEYS[2:]},
        **{f"{what}_run": median([c["run"][what] for c in paid]) for what in COSTS},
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


def ours_of(names: Iterable[str]) -> str:
    """The method ratios are taken against: the first of ``OURS`` among the method ``names``."""
    have = set(names)
    return next((m for m in OURS if m in have), OURS[0])


def ratios(records: Sequence[dict[str, Any]], ours: str | None = None) -> dict[str, dict[str, Any]]:
    """Per other method and world (``ours``: default ``ours_of`` their methods): its trials to the
    first and to the steady success over ours, and what the robot paid until then (``RATIO_KEYS``;
    median over median, ``trc.experiment.stats.ratio_interval``), a run of either that never got
    there counted at its budget (its costs over its whole run). Collisions, virtual ones too, are
    counted as at least one on both sides, so that a side with none still gives a finite ratio
    (theirs over one of ours). Where a side's median is a lower bound
    (``trc.experiment.stats.median_is_bound``: a cut run is a middle one), the ratio is a lower
    bound (theirs) or an upper bound (ours) or, both, of unknown sense; else it is exact, however
    many runs were cut."""
    ours = ours if ours is not None else ours_of(r["method"] for r in records)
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
            for key in RATIO_KEYS:
                theirs, cut_theirs = censored_any(rs, key)
                ours_v, cut_ours = censored_any(base, key)
                if key.partition("_to_")[0] in COUNTED:  # none is counted as one, on both sides
                    theirs, ours_v = [max(v, 1.0) for v in theirs], [max(v, 1.0) for v in ours_v]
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


def not_made(records: Sequence[dict[str, Any]]) -> dict[str, dict[str, list[int]]]:
    """Per method, the worlds of the comparison (every world any record is of) and their seeds
    (every seed any record has) that it has no record of: the cells of its tables not made."""
    worlds = sorted({r["world"] for r in records})
    seeds = sorted({int(r["seed"]) for r in records})
    have = {(r["method"], r["world"], int(r["seed"])) for r in records}
    out: dict[str, dict[str, list[int]]] = {}
    for method in dict.fromkeys(r["method"] for r in records):
        for w in worlds:
            missing = [k for k in seeds if (method, w, k) not in have]
            if missing:
                out.setdefault(method, {})[w] = missing
    return out


def summarize(records: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """Per method: per world figures, and the aggregate over its worlds and seeds."""
    summary: dict[str, Any] = {}
    for method, worlds in by_method_world(records).items():
        runs = [r for rs in worlds.values() for r in rs]
        summary[method] = {
            "worlds": {w: per_world(rs) for w, rs in worlds.items()},
            "world_names": sorted(worlds),
            "runs": len(runs),
            "ever_reached": sum(r["first_success"] is not None for r in runs),
            # over every run, one that never got there at its budget; beside it the median of those
            # that got there, which a run that never did cannot lower
            "first_success_all": bounded_median(*censored(runs, "first_success")),
            "first_success": median([r["first_success"] for r in runs]),
            "steady_at_all": bounded_median(*censored(runs, "steady_at")),
            **{key: bounded_median(*censored_cost(runs, key)) for key in RATIO_KEYS[2:]},
            "success_last": interval([[r["success_last"] for r in rs] for rs in worlds.values()]),
            "greedy_score": interval([[greedy_score(r) for r in rs] for rs in worlds.values()]),
        }
    return summary
