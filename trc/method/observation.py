"""What a controller knows at one instant (``Observation``), and the array types of the method.

Every controller, bias and search of ``trc.method`` reads the robot only through an
``Observation``: the region depths, the dead-reckoning estimate and the goal as seen from it, and
the raw reading for those that build on it (the robot's own map, ``trc.method.map``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from hal import Pose, Reading

Array = npt.NDArray[np.float64]  # real numbers: depths [m], paths [m, rad], turn rates [rad/s], ...
Indices = npt.NDArray[np.int64]  # indices: of neurons, of grid cells


@dataclass(frozen=True, slots=True)
class Observation:
    """What a controller knows at one instant."""

    depths: Array  # (5,) region depths D_1..D_5 [m] (eq. 1)
    pose: Pose  # dead-reckoning estimate
    theta: float  # angle from the heading to the goal [rad], positive to the left
    goal_distance: float  # from the estimated position [m]
    bumped: bool  # a bumper is pressed
    reading: Reading | None = None  # what the robot sensed (the map's input), None where not kept
