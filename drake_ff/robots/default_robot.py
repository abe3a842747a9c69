"""The default robot's (the PUMA560's) defaults: joint count, the paper's
trajectory, example moves: the class defaults of drake_ff.config.spec.

Plain data (no Drake import), so that the configuration's defaults can be
read from here without building anything.
"""

from __future__ import annotations

#: Joints of the arm (and motors of the motor file), base to wrist.
JOINT_NAMES = ("joint1", "joint2", "joint3", "joint4", "joint5", "joint6")
JOINT_COUNT = len(JOINT_NAMES)
#: Eq. (32) of the paper: a = 0.5 rad on every joint [rad] ...
PAPER_AMPLITUDE = (0.5,) * JOINT_COUNT
#: ... and T = 1 s [s].
PAPER_PERIOD = (1.0,) * JOINT_COUNT
#: Goal of the default minimum-jerk move [rad]: inside every joint's limits
#: (joint 3's upper limit is +45 deg = 0.785 rad).
MOVE_GOAL = (0.5, 0.5, 0.3, 0.5, 0.5, 0.5)
#: A variant of eq. (32) that stays inside the joint limits: joint 3 swings
#: to 2 a = 0.7 rad (40 deg) instead of 1 rad (57 deg).
INSIDE_LIMITS_AMPLITUDE = (0.5, 0.5, 0.35, 0.5, 0.5, 0.5)
