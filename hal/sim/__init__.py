"""The PyBullet backend: the TRC robot simulated in a world file's arena.

``SimRobot`` is the robot interface over a PyBullet world (``hal.sim.robot``); what moves it is
the mode of its ``SimConfig``: PyBullet's physics, the wheels as velocity motors
(``hal.sim.dynamic``, the default), or the pose advanced from the commanded wheel speeds
(``hal.sim.kinematic``). The arena and the robot are built by ``hal.sim.scene``.
"""

from hal.sim.robot import MOTIONS, SimRobot
from hal.sim.scene import RAY_START_OFFSET_M, sonar_rays, wheel_rates
from hal.simconfig import PhysicsMode, SimConfig

__all__ = [
    "MOTIONS",
    "RAY_START_OFFSET_M",
    "PhysicsMode",
    "SimConfig",
    "SimRobot",
    "sonar_rays",
    "wheel_rates",
]
