"""The paper's compensator with voltage saturation, sampling and/or sensing.

The law is the one of :func:`drake_ff.systems.compensator.compensator_matrices`,
split into its integrators (state ``w``, no feedthrough) and its static part
``D y``, so that an anti-windup signal can be fed back into the integrators
without an algebraic loop, and so that a sampled version can discretize the
integrators exactly for held inputs (zero-order hold,
``scipy.signal.cont2discrete``) while Drake's ZeroOrderHold holds the voltage.
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import (
    LinearSystem,
    MatrixGain,
    Multiplexer,
    ZeroOrderHold,
)

from drake_ff.design import Design, zoh_discretize
from drake_ff.systems.compensator import compensator_matrices
from drake_ff.systems.controller import (
    add_voltage_clip,
    desired_motion_entries,
    hold_sample,
)
from drake_ff.systems.sensing import add_sensing


class CompensatorVariant(Diagram):
    """The paper's compensator with saturation, sampling and/or sensing.

    .. pydrake_system::

        name: CompensatorVariant
        input_ports:
        - measured_state
        - desired_state
        - desired_jerk
        output_ports:
        - voltage
        - unsaturated_voltage

    The law is the one of :func:`compensator_matrices`, split into its
    integrators (state ``w``, no feedthrough) and its static part ``D y``, so
    that the anti-windup signal ``u_sat - u_raw`` can be fed back into the
    integrators without an algebraic loop. Back-calculation on every state of
    each joint's integrator chain: ``E (u_sat - u_raw)`` with ``E`` placing
    all eigenvalues of ``A_j - E C_j`` (the chain closed through the voltage
    it outputs) at ``-1 / T_t``; for p = 1 that is ``(1/T_t + b1) / k0`` on
    ``w``, for p = 2 both ``w`` and ``w'`` are corrected (correcting only
    ``w'`` would leave the saturated chain a lightly damped double
    integrator, worse than no anti-windup).

    Args:
        design: the nominal design.
        feedback: False drops the mu loop (the feedforward-only variant).
        voltage_limit: per joint |v| limit [V], or None for no saturation.
        anti_windup_time_constant: ``T_t`` [s].
        sample_period: 0 for continuous, else the sample period [s].
        sensing: a ``drake_ff.config.Sensing`` that applies (or None).
        duration: how long noise samples are needed for [s].
    """

    def __init__(
        self,
        design: Design,
        *,
        feedback: bool = True,
        voltage_limit=None,
        anti_windup_time_constant: float = 0.005,
        sample_period: float = 0.0,
        sensing=None,
        duration: float = 2.0,
    ):
        super().__init__()
        n, p = len(design), design.p
        self.design, self.sample_period = design, sample_period
        A, B, C, D = compensator_matrices(design, feedback=feedback)
        saturate = voltage_limit is not None
        Baw = np.zeros((p * n, n))
        if saturate and feedback:
            from drake_ff.systems.discrete_law import continuous_injection

            for j in range(n):
                sl = slice(p * j, p * j + p)
                Baw[sl, j] = continuous_injection(
                    A[sl, sl], C[j, sl], -1.0 / anti_windup_time_constant
                )
        Bfull = np.hstack([B, Baw])
        b = DiagramBuilder()
        inputs = b.AddNamedSystem("inputs", Multiplexer([3 * n, 3 * n, n]))
        y = inputs.get_output_port()
        if sensing is not None:
            sense_in, sense_out = add_sensing(b, n, sensing, duration)
            b.ExportInput(sense_in, "measured_state")
            b.Connect(sense_out, inputs.get_input_port(0))
        else:
            b.ExportInput(inputs.get_input_port(0), "measured_state")
        b.ExportInput(inputs.get_input_port(1), "desired_state")
        b.ExportInput(inputs.get_input_port(2), "desired_jerk")
        int_in = b.AddNamedSystem("integrator_inputs", Multiplexer([7 * n, n]))
        b.Connect(y, int_in.get_input_port(0))
        if sample_period > 0:
            # Exact for inputs held over each period (zero-order hold).
            Ad, Bd = zoh_discretize(A, Bfull, sample_period)
            integ = LinearSystem(Ad, Bd, C, np.zeros((n, 8 * n)), sample_period)
        else:
            integ = LinearSystem(A, Bfull, C, np.zeros((n, 8 * n)))
        integ = b.AddNamedSystem("integrators", integ)
        b.Connect(int_in.get_output_port(), integ.get_input_port())
        static_in = b.AddNamedSystem("static_inputs", Multiplexer([n, 7 * n]))
        b.Connect(integ.get_output_port(), static_in.get_input_port(0))
        b.Connect(y, static_in.get_input_port(1))
        raw = b.AddNamedSystem("raw_voltage", MatrixGain(np.hstack([np.eye(n), D])))
        b.Connect(static_in.get_output_port(), raw.get_input_port())
        u = raw.get_output_port()
        self._hold = None
        if sample_period > 0:
            self._hold = b.AddNamedSystem(
                "voltage_hold", ZeroOrderHold(sample_period, n)
            )
            b.Connect(u, self._hold.get_input_port())
            u = self._hold.get_output_port()
        b.ExportOutput(u, "unsaturated_voltage")
        if saturate:
            clipped = add_voltage_clip(b, u, voltage_limit)
            aw_in = b.AddNamedSystem("windup_inputs", Multiplexer([n, n]))
            b.Connect(clipped, aw_in.get_input_port(0))
            b.Connect(u, aw_in.get_input_port(1))
            aw = b.AddNamedSystem(
                "windup", MatrixGain(np.hstack([np.eye(n), -np.eye(n)]))
            )
            b.Connect(aw_in.get_output_port(), aw.get_input_port())
            b.Connect(aw.get_output_port(), int_in.get_input_port(1))
            b.ExportOutput(clipped, "voltage")
        else:
            zero = b.AddNamedSystem("no_windup", MatrixGain(np.zeros((n, n))))
            b.Connect(u, zero.get_input_port())
            b.Connect(zero.get_output_port(), int_in.get_input_port(1))
            b.ExportOutput(u, "voltage")
        b.BuildInto(self)
        self.set_name("compensator_variant")
        self._integ = integ
        self._static_in = static_in
        self._D = D
        self.feedback = feedback
        self.num_states = p * n

    def set_state(self, diagram_context, w) -> None:
        """Sets the integrators ``w`` (and the held voltage ``k0 w_1``) directly."""
        w = np.asarray(w, dtype=float)
        ctx = self._integ.GetMyMutableContextFromRoot(diagram_context)
        if self.sample_period > 0:
            ctx.SetDiscreteState(w)
            held = np.array(
                [d.k0 * w[self.design.p * j] for j, d in enumerate(self.design)]
            )
            hold_sample(self._hold, diagram_context, held)
        else:
            ctx.SetContinuousState(w)

    def set_initial_state(self, root_context, voltage) -> None:
        """The held start: integrators (and the held voltage) give ``voltage``.

        The raw voltage is ``C w + D y``; per joint ``C`` reads the first
        state through ``k0``, so ``w = (voltage - D y_rest) / k0`` and
        ``w' = 0``, with ``y_rest`` the inputs facing theta_d(0) at rest.
        """
        voltage = np.asarray(voltage, dtype=float)
        n, p = len(self.design), self.design.p
        w = np.zeros(p * n)
        if self.feedback:
            ctx = self._static_in.GetMyContextFromRoot(root_context)
            y = np.array(self._static_in.get_input_port(1).Eval(ctx))
            y[desired_motion_entries(n)] = 0.0
            static = self._D @ y
            for j, d in enumerate(self.design):
                w[p * j] = (voltage[j] - static[j]) / d.k0
        ctx = self._integ.GetMyMutableContextFromRoot(root_context)
        if self.sample_period > 0:
            ctx.SetDiscreteState(w)
            hold_sample(self._hold, root_context, voltage)
        else:
            ctx.SetContinuousState(w)
