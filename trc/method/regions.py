"""Sonar regions: the depth of each of the five regions (the paper's eq. 1)."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from hal import REGIONS, RobotSpec


def region_masks(spec: RobotSpec) -> npt.NDArray[np.bool_]:
    """(5, n_sonars) mask: row j marks the sonars of region ``REGIONS[j]``."""
    idx = spec.region_index
    return np.arange(len(REGIONS))[:, None] == idx[None, :]


def region_depths(ranges: npt.NDArray[np.float64], masks: npt.NDArray[np.bool_]) -> npt.NDArray[np.float64]:
    """Depths D_j = min_i S_ij over each region's sonars (eq. 1).

    Args:
        ranges: (n_sonars,) sonar ranges S [m].
        masks: (5, n_sonars) from ``region_masks``.
    Returns:
        (5,) depths [m], right corner to left corner.
    """
    return np.where(masks, ranges[None, :], np.inf).min(axis=1)  # type: ignore[no-any-return]


def region_dict(depths: npt.NDArray[np.float64]) -> dict[str, float]:
    """``{"right_corner": D_1, ..., "left_corner": D_5}``."""
    return {r.value: float(d) for r, d in zip(REGIONS, depths, strict=True)}
