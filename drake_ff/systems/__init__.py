"""The Drake systems of the closed loop, one per file.

Each fast system is a small Diagram of Drake's C++ blocks (LinearSystem,
AffineSystem, Sine, Multiplexer) that exports ports named for what flows, so
the simulation runs with no Python callback per step and converts to
AutoDiffXd for linearization. Where the equations are worth reading in plain
form, a pure-Python LeafSystem (``*Reference``, written with
``TemplateSystem`` so it converts too) implements the same ports; tests check
the two agree.
"""

from drake_ff.systems.compensator import (
    RobustFeedforwardCompensator,
    RobustFeedforwardCompensatorReference,
)
from drake_ff.systems.dc_motors import DCMotors, DCMotorsReference
from drake_ff.systems.load_torque import LoadTorque
from drake_ff.systems.trajectory import TrajectoryGenerator

__all__ = [
    "DCMotors",
    "DCMotorsReference",
    "LoadTorque",
    "RobustFeedforwardCompensator",
    "RobustFeedforwardCompensatorReference",
    "TrajectoryGenerator",
]
