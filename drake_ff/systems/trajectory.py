"""The desired trajectories: eq. (32)'s cosine, and any spline.

Every trajectory system has the output ports ``desired_state`` [rad, rad/s,
rad/s^2] (``[theta_d; theta_d'; theta_d'']``, stacked by quantity) and
``desired_jerk`` [rad/s^3] (the third derivative, which the feedforward
needs), and a method ``values(t)`` giving the same four signals at any times
(for the limit checks and the held start), so the rest of the loop does not
care which kind it is. None has state: the outputs are functions of time.

- Eq. (32): ``theta_d(t) = a (1 - cos(w t))`` with ``w = pi / T``, for
  ``t >= 0``, and its analytic derivatives ``a w sin``, ``a w^2 cos`` and
  ``-a w^3 sin``. Two implementations with the same ports:
  :class:`TrajectoryGenerator`, built from Drake's C++ ``Sine`` (evaluated
  exactly at the simulation time, so the reference carries no integration
  error): one Sine for the angle, speed and acceleration followed by a
  static AffineSystem that adds the offset ``a``, and one for the jerk; and
  :data:`TrajectoryGeneratorLeaf`, the formulas written out in one
  pure-Python LeafSystem.
- :class:`SplineTrajectory`: any ``PiecewisePolynomial`` in a C++
  ``TrajectorySource`` with ``output_derivative_order=3`` (no Python per
  step), held at its last value after its end. :func:`quintic_spline` makes
  one through waypoints, :func:`minimum_jerk` a point-to-point move.
"""

from __future__ import annotations

import copy
import math

import numpy as np
from pydrake.polynomial import Polynomial
from pydrake.systems.framework import Diagram, DiagramBuilder, LeafSystem_
from pydrake.systems.primitives import (
    AffineSystem,
    Demultiplexer,
    Sine,
    TrajectorySource,
)
from pydrake.systems.scalar_conversion import TemplateSystem
from pydrake.trajectories import PiecewisePolynomial

from drake_ff.errors import ConfigError

#: Degree of the waypoint and CSV splines and of the minimum-jerk move.
QUINTIC = 5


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
        # One Sine of size 3n gives [-a cos; a w sin; a w^2 cos] (amplitude
        # times sin(w t + phase)); an AffineSystem adds the offset a to the
        # angles. The jerk -a w^3 sin = a w^3 sin(w t + pi) is a second Sine,
        # so each output is one block from the time: no Multiplexer or
        # Demultiplexer on the path of a derivative evaluation.
        zero, half = np.zeros(n), np.full(n, np.pi / 2)
        sine = b.AddNamedSystem(
            "sine",
            Sine(
                np.concatenate([a, a * w, a * w**2]),
                np.tile(w, 3),
                np.concatenate([-half, zero, half]),
            ),
        )
        offset = b.AddNamedSystem(
            "offset",
            AffineSystem(
                np.zeros((0, 0)),
                np.zeros((0, 3 * n)),
                np.zeros(0),
                np.zeros((3 * n, 0)),
                np.eye(3 * n),
                np.concatenate([a, np.zeros(2 * n)]),
            ),
        )
        jerk = b.AddNamedSystem("jerk", Sine(a * w**3, w, np.full(n, np.pi)))
        b.Connect(sine.get_output_port(0), offset.get_input_port())
        b.ExportOutput(offset.get_output_port(), "desired_state")
        b.ExportOutput(jerk.get_output_port(0), "desired_jerk")
        b.BuildInto(self)
        self.set_name("trajectory")
        self.num_joints = n

    def values(self, t):
        """(theta, theta', theta'', jerk) at times ``t`` [s], each (len(t), n)."""
        return trajectory_values(t, self.amplitude, self.period)

    def sample_times(self, duration: float) -> np.ndarray:
        """Times where the angle and speed peak [s]: odd multiples of T, T/2."""
        out = []
        for period in self.period:
            k = np.arange(0.0, math.floor(2 * duration / period) + 1) * period / 2
            out.append(k[k <= duration])
        return np.concatenate(out) if out else np.zeros(0)


def _with_hold(pp: PiecewisePolynomial, hold_until: float) -> PiecewisePolynomial:
    """``pp`` continued by its end value up to ``hold_until`` [s] (if later)."""
    end = pp.end_time()
    if hold_until <= end:
        return pp
    value = pp.value(end)
    rest = PiecewisePolynomial.ZeroOrderHold([end, hold_until], np.hstack([value] * 2))
    out = copy.copy(pp)
    out.ConcatenateInTime(rest)
    return out


class SplineTrajectory(Diagram):
    """A PiecewisePolynomial as the desired trajectory, derivatives up to jerk.

    .. pydrake_system::

        name: SplineTrajectory
        output_ports:
        - desired_state
        - desired_jerk

    Ports as :class:`TrajectoryGenerator`'s. The polynomial's value is the
    desired angles (n x 1) [rad]; its first three derivatives are Drake's
    exact polynomial derivatives. After its end time the angles are held
    (a constant segment is appended up to ``hold_until``).

    Args:
        polynomial: a ``PiecewisePolynomial`` with n rows and 1 column.
        hold_until: the latest time the run may need [s] (its duration).
    """

    def __init__(self, polynomial: PiecewisePolynomial, hold_until: float = 0.0):
        super().__init__()
        if polynomial.cols() != 1:
            raise ConfigError(
                f"trajectory polynomial is {polynomial.rows()} x {polynomial.cols()}"
                "; allowed: n x 1 (a column of joint angles)"
            )
        n = polynomial.rows()
        # A margin: the integrator may evaluate just past the duration.
        self.polynomial = _with_hold(polynomial, hold_until + 1.0)
        b = DiagramBuilder()
        source = b.AddNamedSystem(
            "spline", TrajectorySource(self.polynomial, output_derivative_order=3)
        )
        demux = b.AddNamedSystem("demux", Demultiplexer([3 * n, n]))
        b.Connect(source.get_output_port(), demux.get_input_port())
        b.ExportOutput(demux.get_output_port(0), "desired_state")
        b.ExportOutput(demux.get_output_port(1), "desired_jerk")
        b.BuildInto(self)
        self.set_name("trajectory")
        self.num_joints = n

    def values(self, t):
        """(theta, theta', theta'', jerk) at times ``t`` [s], each (len(t), n)."""
        t = np.asarray(t, dtype=float).reshape(-1)
        p = self.polynomial
        derivs = [p] + [p.derivative(k) for k in (1, 2, 3)]
        return tuple(
            np.array([d.value(tk).reshape(-1) for tk in t]).reshape(t.size, -1)
            for d in derivs
        )

    def sample_times(self, duration: float) -> np.ndarray:
        """The polynomial's breaks up to ``duration`` [s] (where pieces meet)."""
        br = np.asarray(self.polynomial.get_segment_times())
        return br[br <= duration]


def quintic_spline(times, positions) -> PiecewisePolynomial:
    """The C4 quintic spline through waypoints, at rest at both ends.

    The degree-5 interpolating B-spline (``scipy.interpolate.
    make_interp_spline``, knots at the waypoints) with zero velocity and
    acceleration at the first and the last waypoint, converted piece by piece
    (Taylor coefficients at each break) into a Drake PiecewisePolynomial.
    Why quintic: the compensator feeds the desired jerk forward into the
    voltage; a C2 cubic spline's jerk jumps at every waypoint (a step in the
    voltage), the quintic's is continuous (C4). With two waypoints it is
    exactly the minimum-jerk move.

    Args:
        times: strictly increasing times (m,) [s].
        positions: joint angles (m, n) [rad].
    """
    from scipy.interpolate import make_interp_spline

    t = np.asarray(times, dtype=float)
    q = np.asarray(positions, dtype=float)
    n = q.shape[1]
    rest = [(1, np.zeros(n)), (2, np.zeros(n))]
    spline = make_interp_spline(t, q, k=QUINTIC, bc_type=(rest, rest))
    # Taylor coefficients of each piece at its start, ascending powers.
    coeffs = np.stack(
        [spline(t[:-1], nu=k) / math.factorial(k) for k in range(QUINTIC + 1)]
    )
    pieces = [
        np.array([[Polynomial(coeffs[:, i, j])] for j in range(n)])
        for i in range(t.size - 1)
    ]
    return PiecewisePolynomial(pieces, t.tolist())


def minimum_jerk(start, goal, move_time: float, start_time: float = 0.0):
    """The minimum-jerk move (Flash & Hogan 1985) as a PiecewisePolynomial.

    ``q0 + (q1 - q0) (10 s^3 - 15 s^4 + 6 s^5)``, ``s = (t - t0) / T``: the
    quintic with zero velocity and acceleration at both ends; a constant
    piece at ``start`` before ``start_time`` when it is > 0.
    """
    q0 = np.asarray(start, dtype=float)
    q1 = np.asarray(goal, dtype=float)
    T = float(move_time)
    coefficients = [0.0, 0.0, 0.0, 10.0, -15.0, 6.0]  # not per joint
    shape = np.array(coefficients) / T ** np.arange(QUINTIC + 1)
    d = q1 - q0
    rows = [
        [Polynomial(np.concatenate([[q0[j]], np.zeros(5)]) + d[j] * shape)]
        for j in range(q0.size)
    ]
    pp = PiecewisePolynomial([np.array(rows)], [start_time, start_time + T])
    if start_time > 0:
        wait = PiecewisePolynomial.ZeroOrderHold(
            [0.0, start_time], np.column_stack([q0, q0])
        )
        wait.ConcatenateInTime(pp)
        pp = wait
    return pp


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

        def values(self, t):
            """(theta, theta', theta'', jerk) at times ``t`` [s], (len(t), n) each."""
            return trajectory_values(t, self.amplitude, self.period)

        def sample_times(self, duration: float) -> np.ndarray:
            """As :meth:`TrajectoryGenerator.sample_times`."""
            return TrajectoryGenerator.sample_times(self, duration)

    return Impl


#: The float instantiation: ``TrajectoryGeneratorLeaf(amplitude, period)``.
TrajectoryGeneratorLeaf = TrajectoryGeneratorLeaf_[None]
