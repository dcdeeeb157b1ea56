"""trc: the "Learning by Biasing" architecture (Hailu and Sommer) on a TRC mobile robot.

``trc`` holds the method: dead reckoning, the fuzzy bias component, the trainer, the growing
RBF actor-critic learner and the agent loop. It talks to the robot only through ``hal``'s
interface, so the same code runs on the PyBullet simulation and on a robot reached over CAN.
"""

__version__ = "0.1.0"
