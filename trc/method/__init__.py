"""The paper's method: what runs on the robot.

Sonar regions (eq. 1), the fuzzy bias component (section 2), the trainer (section 3.1), dead
reckoning (an EKF over encoders and gyro), the growing RBF actor-critic learner (sections
3.2-3.3) and the trial loop that joins them over ``hal``'s robot interface. Nothing here sees
the simulator's truth or the world file beyond the goal and the arena's extent.
"""
