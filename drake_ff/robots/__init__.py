"""Robots: each one a folder of data (model, motor file, descriptor).

The rest of the package names no robot. A configuration selects one
(``robot.name``, or a user's ``robot.model_file`` and ``robot.motor_file``);
:class:`~drake_ff.robots.robot.Robot` gives its joints, plants, frames and
design defaults. A motor set remembers the robot it was loaded for, so the
plant functions below build that robot's plant:

- :func:`make_plant`, :func:`add_plant`: the plant of the motor set's robot;
- :func:`arm_inertia`: the range of the arm's ``M_jj(q)`` per joint;
- :func:`bare_arm_inverse_dynamics`: the load torques of any arm plant.

The shipped robots are the folders of ``models/`` with a ``robot.yaml``
(:func:`shipped_robots`); the default is the PUMA560 of the paper.
"""

from __future__ import annotations

from drake_ff.robots.arm import (
    bare_arm_dynamics,
    bare_arm_inverse_dynamics,
    joint_positions_limits,
)
from drake_ff.robots.inertia import arm_inertia
from drake_ff.robots.motors import MotorParameters, MotorSet
from drake_ff.robots.presets import INERTIA_RULES
from drake_ff.robots.robot import (
    DEFAULT_ROBOT,
    KINDS,
    Robot,
    get_robot,
    models_dir,
    robot_from_files,
    robot_from_folder,
    shipped_robots,
)

__all__ = [
    "DEFAULT_ROBOT",
    "INERTIA_RULES",
    "KINDS",
    "MotorParameters",
    "MotorSet",
    "Robot",
    "add_plant",
    "arm_inertia",
    "bare_arm_dynamics",
    "bare_arm_inverse_dynamics",
    "default_motor_file",
    "get_robot",
    "joint_positions_limits",
    "load_motors",
    "make_plant",
    "model_file",
    "models_dir",
    "robot_from_files",
    "robot_from_folder",
    "robot_of",
    "shipped_robots",
]


def robot_of(motors: MotorSet | None) -> Robot:
    """The robot a motor set was loaded for (the default robot otherwise)."""
    robot = getattr(motors, "robot", None)
    return robot if robot is not None else get_robot()


def load_motors(path=None, *, robot: Robot | None = None) -> MotorSet:
    """A robot's motor file (default: the default robot's own), matched to its model."""
    return (robot or get_robot()).load_motors(path)


def make_plant(motors: MotorSet | None = None, *, kind: str = "actuated", **kwargs):
    """:meth:`Robot.make_plant` of the motor set's robot."""
    return robot_of(motors).make_plant(motors, kind=kind, **kwargs)


def add_plant(builder, motors: MotorSet | None = None, **kwargs):
    """:meth:`Robot.add_plant` of the motor set's robot."""
    return robot_of(motors).add_plant(builder, motors, **kwargs)


def model_file(name: str, robot: str | None = None):
    """A data file in a shipped robot's folder (default: the default robot's)."""
    return models_dir() / (robot or DEFAULT_ROBOT) / name


def default_motor_file():
    """The default robot's shipped motor file."""
    return get_robot().motor_path
