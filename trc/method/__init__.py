"""The paper's method, what runs on the robot: the bias component, the trainer, dead reckoning, the
learning component (``learner/``) and the trial loop; the robot's own map (``map/``) builds on it.

Sonar regions (eq. 1), the fuzzy bias component (section 2), the trainer (section 3.1), dead
reckoning (an EKF over encoders and gyro), the growing RBF actor-critic learner (sections
3.2-3.3) and the trial loop that joins them over ``hal``'s robot interface. Nothing here sees
the simulator's truth or the world file beyond the goal and the arena's extent. The paper's
modules know the map only through the ``Bias`` protocol and ``BiasConfig.map``
(``trc.method.bias``).
"""
