"""The desired trajectory of the paper's eq. (32), per joint.

``theta_d(t) = a (1 - cos(w t))`` with ``w = pi / T``, for ``t >= 0``, and its
analytic derivatives ``a w sin``, ``a w^2 cos`` and ``-a w^3 sin``. Two
implementations with the same ports: :class:`TrajectoryGenerator`, built from
Drake's C++ ``Sine`` (evaluated exactly at the simulation time, so the
reference carries no integration error) and a static AffineSystem that adds
the offset ``a`` and forms the third derivative ``-w^2 theta_d'``; and
:data:`TrajectoryGeneratorLeaf`, the formulas written out in one pure-Python
LeafSystem. Neither has state: both outputs are functions of the time alone.
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import Diagram, DiagramBuilder, LeafSystem_
from pydrake.systems.primitives import AffineSystem, Demultiplexer, Multiplexer, Sine
from pydrake.systems.scalar_conversion import TemplateSystem

from drake_ff.errors import ConfigError


def trajectory_values(t, amplitude, period):
    """theta_d and its first three derivatives at times ``t`` (analytic).

    Returns arrays of shape (len(t), n) each: (theta, theta', theta'', theta''').
    """
    t = np.asarray(t, dtype=float).reshape(-1, 1)
    a = np.asarray(amplitude, dtype=float).reshape(1, -1)
    w = np.pi / np.asarray(period, dtype=float).reshape(1, -1)
    s, c = np.sin(w * t), np.cos(w * t)
    return a * (1 - c), a * w * s, a * w**2 * c, -a * w**3 * s


def eq32_parameters(amplitude, period) -> tuple[np.ndarray, np.ndarray]:
    """The checked ``(a [rad], T [s])`` of eq. (32), one entry per joint each.

    Raises:
        ConfigError: the sizes differ, an amplitude is not finite or a period
            is not a finite number > 0.
    """
    a = np.asarray(amplitude, dtype=float).reshape(-1)
    T = np.asarray(period, dtype=float).reshape(-1)
    n = a.size
    if T.size != n:
        raise ConfigError(
            f"trajectory.period has {T.size} entries; allowed: {n}, one per joint"
        )
    if not np.all(np.isfinite(a)):
        raise ConfigError(f"trajectory.amplitude = {a.tolist()}; allowed: finite")
    if not np.all(np.isfinite(T)) or np.any(T <= 0):
        raise ConfigError(
            f"trajectory.period = {T.tolist()}; allowed: finite numbers > 0 [s]"
        )
    return a, T


class TrajectoryGenerator(Diagram):
    """Eq. (32) for every joint, with amplitude ``a`` and period ``T`` per joint.

    .. pydrake_system::

        name: TrajectoryGenerator
        output_ports:
        - desired_state
        - desired_jerk

    - ``desired_state`` [rad, rad/s, rad/s^2]: ``[theta_d; theta_d'; theta_d'']``,
      stacked by quantity (all joints' angles first).
    - ``desired_jerk`` [rad/s^3]: ``theta_d'''``, which the feedforward needs.

    Args:
        amplitude: ``a`` per joint [rad].
        period: ``T`` per joint [s] (> 0); the joint goes from 0 to ``2a`` in T.
    """

    def __init__(self, amplitude, period):
        super().__init__()
        a, T = eq32_parameters(amplitude, period)
        n = a.size
        w = np.pi / T
        self.amplitude, self.period = a, T
        b = DiagramBuilder()
        # -a sin(w t + pi/2) = -a cos(w t); its derivatives are the Sine's y1, y2.
        sine = b.AddNamedSystem("sine", Sine(-a, w, np.full(n, np.pi / 2)))
        mux = b.AddNamedSystem("mux", Multiplexer([n, n, n]))
        for k in range(3):
            b.Connect(sine.get_output_port(k), mux.get_input_port(k))
        eye, Z = np.eye(n), np.zeros((n, n))
        D = np.block([[eye, Z, Z], [Z, eye, Z], [Z, Z, eye], [Z, -np.diag(w**2), Z]])
        y0 = np.concatenate([a, np.zeros(3 * n)])
        shape = AffineSystem(
            np.zeros((0, 0)),
            np.zeros((0, 3 * n)),
            np.zeros(0),
            np.zeros((4 * n, 0)),
            D,
            y0,
        )
        affine = b.AddNamedSystem("offset_and_jerk", shape)
        demux = b.AddNamedSystem("demux", Demultiplexer([3 * n, n]))
        b.Connect(mux.get_output_port(), affine.get_input_port())
        b.Connect(affine.get_output_port(), demux.get_input_port())
        b.ExportOutput(demux.get_output_port(0), "desired_state")
        b.ExportOutput(demux.get_output_port(1), "desired_jerk")
        b.BuildInto(self)
        self.set_name("trajectory")
        self.num_joints = n


@TemplateSystem.define("TrajectoryGeneratorLeaf_")
def TrajectoryGeneratorLeaf_(T):
    class Impl(LeafSystem_[T]):
        """Eq. (32) for every joint as one pure-Python LeafSystem.

        The same ports, parameters and checks as :class:`TrajectoryGenerator`;
        the outputs are computed from the context's time ``t`` [s], with
        ``w = pi / T`` [rad/s]::

            theta_d    = a (1 - cos(w t))     theta_d'    = a w sin(w t)
            theta_d''  = a w^2 cos(w t)       theta_d'''  = -a w^3 sin(w t)

        Written with ``TemplateSystem``, so it scalar-converts (under
        AutoDiffXd the time carries its derivative). Both outputs declare the
        time as their only prerequisite.

        .. pydrake_system::

            name: TrajectoryGeneratorLeaf
            output_ports:
            - desired_state
            - desired_jerk

        - ``desired_state`` [rad, rad/s, rad/s^2]:
          ``[theta_d; theta_d'; theta_d'']``, stacked by quantity.
        - ``desired_jerk`` [rad/s^3]: ``theta_d'''``.

        Args:
            amplitude: ``a`` per joint [rad].
            period: ``T`` per joint [s] (> 0).

        Raises:
            ConfigError: as :class:`TrajectoryGenerator`.
        """

        def _construct(self, amplitude, period, converter=None):
            LeafSystem_[T].__init__(self, converter)
            a, period = eq32_parameters(amplitude, period)
            n = a.size
            self.amplitude, self.period, self.num_joints = a, period, n
            self._w = np.pi / period
            time_only = {self.time_ticket()}
            self._desired_state = self.DeclareVectorOutputPort(
                "desired_state",
                3 * n,
                self._calc_desired_state,
                prerequisites_of_calc=time_only,
            )
            self._desired_jerk = self.DeclareVectorOutputPort(
                "desired_jerk",
                n,
                self._calc_desired_jerk,
                prerequisites_of_calc=time_only,
            )
            self.set_name("trajectory")

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other.amplitude, other.period, converter=converter)

        def _calc_desired_state(self, context, output):
            a, w = self.amplitude, self._w
            wt = w * context.get_time()
            s, c = np.sin(wt), np.cos(wt)
            output.SetFromVector(np.concatenate([a * (1 - c), a * w * s, a * w**2 * c]))

        def _calc_desired_jerk(self, context, output):
            a, w = self.amplitude, self._w
            output.SetFromVector(-a * w**3 * np.sin(w * context.get_time()))

    return Impl


#: The float instantiation: ``TrajectoryGeneratorLeaf(amplitude, period)``.
TrajectoryGeneratorLeaf = TrajectoryGeneratorLeaf_[None]
