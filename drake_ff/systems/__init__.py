"""The Drake systems of the closed loop, one per file.

Each of the card's three systems comes in two kinds with the same ports and
the same state helpers (``set_current``, ``set_state``):

- the compiled kind (:class:`DCMotors`, :class:`TrajectoryGenerator`,
  :class:`RobustFeedforwardCompensator`), a small Diagram of Drake's C++
  blocks (LinearSystem, AffineSystem, Sine, Multiplexer), so a simulation runs
  with no Python callback per step;
- the leaf kind (:data:`DCMotorsLeaf`, :data:`TrajectoryGeneratorLeaf`,
  :data:`RobustFeedforwardCompensatorLeaf`), one pure-Python LeafSystem each,
  the equations written out, built with ``TemplateSystem``.

Both kinds convert to AutoDiffXd, so Drake's linearization works on either;
the tests check that the two give the same outputs and derivatives.
"""

from drake_ff.systems.compensator import (
    RobustFeedforwardCompensator,
    RobustFeedforwardCompensatorLeaf,
)
from drake_ff.systems.dc_motors import DCMotors, DCMotorsLeaf
from drake_ff.systems.load_torque import LoadTorque
from drake_ff.systems.trajectory import TrajectoryGenerator, TrajectoryGeneratorLeaf

__all__ = [
    "DCMotors",
    "DCMotorsLeaf",
    "LoadTorque",
    "RobustFeedforwardCompensator",
    "RobustFeedforwardCompensatorLeaf",
    "TrajectoryGenerator",
    "TrajectoryGeneratorLeaf",
]
