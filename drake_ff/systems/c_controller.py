"""The exported C controller inside Drake: software in the loop.

:class:`CController` runs the compiled ``drake_ff_step`` (loaded with ctypes,
:class:`drake_ff.export.build.CController`) at a declared periodic discrete
update, so it drops into the closed loop where the Drake compensator was.
:class:`SampleProbe` records, at the same instants, what a Drake controller
is fed and what it outputs, which is how the test vectors are made.

Timing, as in Drake's discrete systems: at ``t_k = k h`` every periodic
update reads the values from before the update; the C step computes the
voltage from the inputs at ``t_k`` and it is output (held) on
``[t_k, t_{k+1})``. Any computation delay is inside the C law.
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem


class CController(LeafSystem):
    """A compiled drake_ff controller as a Drake system.

    .. pydrake_system::

        name: CController
        input_ports:
        - measured_state
        - desired_state
        - desired_jerk
        output_ports:
        - voltage

    - ``measured_state``: what the law measures (its ``measured`` input;
      ``[theta; theta'; theta'']`` (3n) [rad, rad/s, rad/s^2] for the laws
      drake_ff exports today).
    - ``desired_state`` [rad, rad/s, rad/s^2] (3n), ``desired_jerk``
      [rad/s^3] (n).
    - ``voltage`` [V] (n): held between samples.

    Discrete state: the C struct ``drake_ff_state`` as one flat vector,
    then the held voltage. Before the first sample (at t = 0, which
    replaces it before any integration step) the held voltage is the
    ``v_hold`` of :meth:`set_held_start`.

    Args:
        controller: a loaded :class:`drake_ff.export.build.CController`.
    """

    def __init__(self, controller):
        super().__init__()
        law = controller.law
        self._c = controller
        n, ns = law.n, controller.state_size
        self._n, self._ns = n, ns
        self.num_joints = n
        self.sample_period = law.sample_period
        self._measured = self.DeclareVectorInputPort(
            "measured_state", controller.n_measured
        )
        self._desired = self.DeclareVectorInputPort("desired_state", 3 * n)
        self._jerk = self.DeclareVectorInputPort("desired_jerk", n)
        self._xd = self.DeclareDiscreteState(ns + n)
        self.DeclarePeriodicDiscreteUpdateEvent(law.sample_period, 0.0, self._update)
        self.DeclareVectorOutputPort(
            "voltage",
            BasicVector(n),
            self._calc_voltage,
            prerequisites_of_calc={self.xd_ticket()},
        )
        self.set_name("c_controller")

    def _update(self, context, discrete_state):
        desired = np.concatenate(
            [self._desired.Eval(context), self._jerk.Eval(context)]
        )
        x = context.get_discrete_state(self._xd).get_value()
        state, voltage = self._c.step(
            x[: self._ns], self._measured.Eval(context), desired
        )
        discrete_state.get_mutable_vector(self._xd).SetFromVector(
            np.concatenate([state, voltage])
        )

    def _calc_voltage(self, context, output):
        x = context.get_discrete_state(self._xd).get_value()
        output.SetFromVector(x[self._ns :])

    def set_initial_state(self, root_context, voltage) -> None:
        """The held start (the contract of drake_ff.systems.controller):
        ``drake_ff_init`` at the measured angles and ``voltage``."""
        ctx = self.GetMyContextFromRoot(root_context)
        q0 = np.asarray(self._measured.Eval(ctx))[: self._n]
        self.set_held_start(root_context, q0, voltage)

    def set_held_start(self, diagram_context, q0, v_hold) -> None:
        """``drake_ff_init(q0, v_hold)`` into the root context (held start)."""
        state = self._c.init(q0, v_hold)
        ctx = self.GetMyMutableContextFromRoot(diagram_context)
        ctx.SetDiscreteState(
            self._xd, np.concatenate([state, np.asarray(v_hold, dtype=float)])
        )


class SampleProbe(LeafSystem):
    """Records a controller's inputs and output at its sample instants.

    At each ``t_k`` (a periodic update, so it sees the values before the
    controllers' updates at ``t_k``, exactly what they read) it appends
    ``(t_k, measured, desired, jerk, voltage)``. The voltage read at
    ``t_{k+1}`` is the one computed at ``t_k`` (held since), so
    :meth:`vectors` pairs the inputs of sample ``k`` with the voltage read at
    ``k + 1``.

    Args:
        n_measured: size of the controller's measured input.
        n: joints.
        period: the controller's sample period h [s].
    """

    def __init__(self, n_measured: int, n: int, period: float):
        super().__init__()
        self._ports = [
            self.DeclareVectorInputPort("measured_state", n_measured),
            self.DeclareVectorInputPort("desired_state", 3 * n),
            self.DeclareVectorInputPort("desired_jerk", n),
            self.DeclareVectorInputPort("voltage", n),
        ]
        self.DeclareDiscreteState(1)
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._record)
        self.rows = []
        self.set_name("sample_probe")

    def _record(self, context, discrete_state):
        values = [p.Eval(context).copy() for p in self._ports]
        self.rows.append((context.get_time(), *values))

    def vectors(self) -> dict:
        """``t`` (N), ``measured`` (N x nm), ``desired`` (N x 4n), ``voltage``."""
        rows = self.rows
        if len(rows) < 2:
            return {}
        t = np.array([r[0] for r in rows[:-1]])
        measured = np.array([r[1] for r in rows[:-1]])
        desired = np.array([np.concatenate([r[2], r[3]]) for r in rows[:-1]])
        voltage = np.array([r[4] for r in rows[1:]])
        return {"t": t, "measured": measured, "desired": desired, "voltage": voltage}
