"""A steady success: at least ``STEADY_SHARE`` of ``STEADY_WINDOW`` episodes (trials) in a row at
the goal. One rule for every learner: the run that stops at its first steady success (the
learner's, an RL baseline's, the bias alone's) and the comparison's trials to it.

``first_steady`` finds the first such window in a run's successes; ``is_steady`` says whether the
run's last window is one, the check after each episode of a run that stops there.
"""

from __future__ import annotations

from collections.abc import Sequence

STEADY_WINDOW = 20  # episodes (trials) a steady success is judged over [1]
STEADY_SHARE = 0.9  # the share of them that reached the goal [1]


def first_steady(
    successes: Sequence[int] | Sequence[bool], window: int = STEADY_WINDOW, share: float = STEADY_SHARE
) -> int | None:
    """The first episode count n at which at least ``share`` of episodes n - window + 1 ... n
    reached the goal (the first steady success), or ``None`` where none did."""
    run = 0
    for n, s in enumerate(successes, start=1):
        run += int(bool(s))
        if n > window:
            run -= int(bool(successes[n - window - 1]))
        if n >= window and run >= share * window:
            return n
    return None


def is_steady(
    successes: Sequence[int] | Sequence[bool], window: int = STEADY_WINDOW, share: float = STEADY_SHARE
) -> bool:
    """Whether the last ``window`` episodes make a steady success (``first_steady``'s rule)."""
    return first_steady(list(successes[-window:]), window, share) is not None
