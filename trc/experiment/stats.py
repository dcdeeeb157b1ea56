"""The arithmetic every table of trc uses: medians and shares that skip what is not there, the
interquartile mean with its bootstrap interval, one way to print a figure, and one definition of
a run's late trials.

**Late trials** are a run's last ``LATE_TRIALS`` (20), whatever its length: trials 31-50 of the
paper's 50, where it reports the robot reaching the goal consistently; the last 20 of a 1,000-episode
baseline. ``late_window`` names them by their numbers for the tables' headings.
"""

from __future__ import annotations

import contextlib
import math
import statistics
import warnings
from collections.abc import Iterator, Sequence
from typing import Any, TypeVar

import numpy as np
import numpy.typing as npt

LATE_TRIALS = 20  # a run's late trials: its last 20
BOOTSTRAP_REPS = 2000  # resamples of the confidence intervals
BOOTSTRAP_SEED = 0  # seed of the bootstrap's generator

T = TypeVar("T")


def late(items: Sequence[T], last: int = LATE_TRIALS) -> Sequence[T]:
    """The late part of a run's trials (rows, outcomes, successes): its last ``last``, all of a
    shorter run's."""
    return items[-last:]


def late_window(trials: int, last: int = LATE_TRIALS) -> tuple[int, int]:
    """The numbers (from 1) of the first and the last of a ``trials``-trial run's late trials."""
    return max(1, trials - last + 1), trials


def median(values: Sequence[float | None]) -> float | None:
    """The median of the values that are there (``None`` and NaN left out, whatever their place);
    ``None`` where none is."""
    vs = [v for v in values if v is not None and not (isinstance(v, float) and math.isnan(v))]
    return float(statistics.median(vs)) if vs else None


def bounded_median(values: Sequence[float], cut: Sequence[bool]) -> dict[str, Any]:
    """The median of ``values``, of which those ``cut`` are counted at their budget (a run that
    never got there: the true figure at least that), and whether it is only a lower bound
    (``median_is_bound``)."""
    return {
        "median": median(list(values)),
        "bound": median_is_bound(list(values), list(cut)),
        "cut": sum(cut),
        "runs": len(values),
    }


def fmt_bounded(est: dict[str, Any] | None, digits: int = 1) -> str:
    """``bounded_median``'s estimate for a table: ``>=`` where it is only a lower bound."""
    if est is None or est.get("median") is None or math.isinf(est["median"]):
        return "-"
    return f"{'>= ' if est['bound'] else ''}{fmt(est['median'], digits)}"


def share(flags: Sequence[bool]) -> float | None:
    """The share of true flags; ``None`` for none."""
    return sum(flags) / len(flags) if flags else None


def quartiles(values: Sequence[float | None]) -> tuple[float, float] | None:
    """The first and third quartiles of the values that are there; ``None`` where none is."""
    vs = [v for v in values if v is not None]
    if not vs:
        return None
    q1, q3 = np.quantile(vs, [0.25, 0.75])
    return float(q1), float(q3)


def fmt(value: Any, digits: int = 2) -> str:
    """A figure for a table: a number with ``digits`` decimals (0: an integer), ``-`` for none or
    NaN, anything else as it prints."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "-"
    if isinstance(value, bool):
        return str(value)
    if isinstance(value, int | float | np.integer | np.floating):
        as_float = digits or isinstance(value, float | np.floating)
        return f"{float(value):.{digits}f}" if as_float else str(value)
    return str(value)


def iqm(values: npt.ArrayLike) -> float:
    """The interquartile mean: the mean of the middle half, 25 % cut off each end; rliable's
    ``aggregate_iqm`` (``scipy.stats.trim_mean(x, 0.25, axis=None)``) to the last bit, the same
    partition and mean, without scipy's dispatch on each of a bootstrap's calls. NaN for none."""
    a = np.asarray(values, dtype=float).ravel()
    if a.size == 0:
        return math.nan
    low = int(0.25 * a.size)
    return float(np.mean(np.partition(a, (low, a.size - low - 1))[low : a.size - low]))


def bootstrap_iqm(
    groups: Sequence[Sequence[float]],
    reps: int = BOOTSTRAP_REPS,
    seed: int = BOOTSTRAP_SEED,
    size: float = 0.95,
) -> tuple[float, float, float]:
    """The IQM of all values and its percentile confidence interval under a stratified bootstrap:
    each resample draws, within every group (world), as many runs as it has, with replacement."""
    rng = np.random.default_rng(seed)
    arrays = [np.asarray(g, dtype=float) for g in groups if len(g)]
    if not arrays:
        return math.nan, math.nan, math.nan
    resampled = np.concatenate([a[rng.integers(0, len(a), size=(reps, len(a)))] for a in arrays], axis=1)
    resampled.sort(axis=1)
    n = resampled.shape[1]
    cut = int(0.25 * n)
    stats = resampled[:, cut : n - cut].mean(axis=1)
    alpha = (1 - size) / 2
    lo, hi = np.quantile(stats, [alpha, 1 - alpha])
    return iqm(np.concatenate(arrays)), float(lo), float(hi)


@contextlib.contextmanager
def _rliable_seeded(seed: int) -> Iterator[None]:
    """A block that calls rliable: numpy's global legacy generator seeded with ``seed`` and
    restored after it, and arch's note that rliable's ``random_state`` keyword is deprecated
    silenced. rliable's stratified bootstrap draws its resamples with ``np.random.choice``
    whatever ``random_state`` it is given (``StratifiedBootstrap.update_indices``), so without
    the seed its intervals would differ from one process to the next."""
    saved = np.random.get_state()  # noqa: NPY002 (rliable draws from this generator)
    np.random.seed(seed)  # noqa: NPY002
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", FutureWarning)
            yield
    finally:
        np.random.set_state(saved)  # noqa: NPY002


def median_ratio(pair: npt.NDArray[np.float64]) -> float:
    """``np.median(pair[:, 0]) / np.median(pair[:, 1])`` from one sort: each median the middle
    value or the mean of the middle two, as numpy takes it, to the last bit."""
    s = np.sort(pair, axis=0)
    n = len(s)
    mid = (s[(n - 1) // 2] + s[n // 2]) / 2
    return float(mid[0] / mid[1])


def rliable_iqm(
    groups: Sequence[Sequence[float]],
    reps: int = BOOTSTRAP_REPS,
    seed: int = BOOTSTRAP_SEED,
    size: float = 0.95,
) -> tuple[float, float, float] | None:
    """rliable's IQM (``iqm``) and stratified-bootstrap interval over a runs x worlds matrix, or
    ``None`` where rliable is not installed or the worlds have unequal numbers of runs. rliable
    takes a seeded ``numpy.random.RandomState`` (its API has no Generator) and draws from numpy's
    global generator besides, which is seeded for the call (``_rliable_seeded``)."""
    sizes = {len(g) for g in groups}
    if len(sizes) != 1 or 0 in sizes:
        return None
    try:
        from rliable import library as rly
    except Exception:  # not installed, or its dependencies do not import
        return None
    scores = np.array([list(g) for g in groups], dtype=float).T  # (runs, worlds)
    with _rliable_seeded(seed):
        point, interval = rly.get_interval_estimates(
            {"m": scores},
            lambda x: np.array([iqm(x)]),
            reps=reps,
            confidence_interval_size=size,
            random_state=np.random.RandomState(seed),
        )
    return float(point["m"][0]), float(interval["m"][0, 0]), float(interval["m"][1, 0])


def interval(groups: Sequence[Sequence[float]]) -> dict[str, Any]:
    """IQM with its 95 % interval: rliable's where it can, else the numpy bootstrap."""
    est = rliable_iqm(groups)
    how = "rliable"
    if est is None:
        est, how = bootstrap_iqm(groups), "numpy"
    point, lo, hi = est
    return {"iqm": point, "low": lo, "high": hi, "method": how}


def fmt_interval(est: dict[str, Any]) -> str:
    """``interval``'s estimate as ``IQM [low, high]``."""
    return f"{fmt(est['iqm'])} [{fmt(est['low'])}, {fmt(est['high'])}]"


def median_is_bound(values: Sequence[float], cut: Sequence[bool]) -> bool:
    """Whether the median of ``values`` is only a lower bound: some were cut (``cut``; counted
    at their budget, the true figure at least that) and one of them sorts at or below a middle
    element, so a larger true figure could move the median (with one budget for all, only a cut
    middle element can; with budgets that differ, a cut run below the middle can, too). Cut
    values sort after uncensored equal ones; where every run up to the middle is uncensored, the
    median is exact whatever the cut runs' true figures."""
    if len(values) != len(cut):
        raise ValueError(f"median_is_bound: {len(values)} values but {len(cut)} flags")
    if not values:
        return False
    order = sorted(range(len(values)), key=lambda i: (values[i], cut[i]))
    # a cut run at or below the (upper) middle may truly lie above it and move the median
    return any(cut[i] for i in order[: len(order) // 2 + 1])


def ratio_interval(
    theirs: Sequence[float],
    ours: Sequence[float],
    reps: int = BOOTSTRAP_REPS,
    seed: int = BOOTSTRAP_SEED,
    size: float = 0.95,
) -> dict[str, Any]:
    """median(theirs) / median(ours) with its percentile interval under a bootstrap that
    resamples each side's runs (seeds) within itself: rliable's ``get_interval_estimates`` on the
    two as the strata of one runs x 2 matrix where the sides have as many runs, else the same
    bootstrap in numpy with a seeded Generator. ``None`` figures where a side is empty."""
    a, b = np.asarray(theirs, dtype=float), np.asarray(ours, dtype=float)
    if a.size == 0 or b.size == 0:
        return {"ratio": None, "low": None, "high": None, "method": "none"}
    point = float(np.median(a) / np.median(b))
    if a.size == b.size:
        try:
            from rliable import library as rly

            with _rliable_seeded(seed):
                _, ci = rly.get_interval_estimates(
                    {"pair": np.column_stack([a, b])},
                    lambda x: np.array([median_ratio(x)]),
                    reps=reps,
                    confidence_interval_size=size,
                    random_state=np.random.RandomState(seed),
                )
            return {
                "ratio": point,
                "low": float(ci["pair"][0, 0]),
                "high": float(ci["pair"][1, 0]),
                "method": "rliable",
            }
        except ImportError:
            pass
    rng = np.random.default_rng(seed)
    ra = np.median(a[rng.integers(0, a.size, size=(reps, a.size))], axis=1)
    rb = np.median(b[rng.integers(0, b.size, size=(reps, b.size))], axis=1)
    alpha = (1 - size) / 2
    lo, hi = np.quantile(ra / rb, [alpha, 1 - alpha])
    return {"ratio": point, "low": float(lo), "high": float(hi), "method": "numpy"}
