"""The servo card: encoder sensing feeding the sampled compensator.

One Diagram with the compensator's ports, so it drops into
:func:`drake_ff.sim.closed_loop.build_closed_loop` as a ``controller``: the
``measured_state`` input takes the plant's true ``[q; q'; q'']``, which the
optional :class:`~drake_ff.systems.encoder.EncoderSensing` turns into what the
card measures (quantized angle, estimated velocity and acceleration), and the
:class:`~drake_ff.systems.discrete_compensator.DiscreteCompensator` samples at
the same instants (both read the signals of ``t_k``, the observer's output
already includes the sample of ``t_k``).
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import PassThrough

from drake_ff.systems.controller import add_voltage_clip
from drake_ff.systems.discrete_compensator import DiscreteCompensator
from drake_ff.systems.discrete_law import SampledLaw


class SampledServo(Diagram):
    """Sensing (optional) and the sampled compensator, same ports as the paper's.

    .. pydrake_system::

        name: SampledServo
        input_ports:
        - measured_state
        - desired_state
        - desired_jerk
        output_ports:
        - voltage
        - sensed_state

    ``sensed_state`` is what the compensator reads, ``[q; q'; q'']`` as
    measured (3n), meaningful at the sample instants.

    The sensing's and the compensator's blocks are added flat into this
    Diagram (:func:`~drake_ff.systems.encoder.add_encoder_sensing`,
    :func:`~drake_ff.systems.discrete_compensator.add_discrete_compensator`),
    not as two nested Diagrams: each nesting level adds a cost to every
    continuous derivative evaluation of the loop, although the servo only
    computes at the samples (the manual's performance page has the measured
    cost). ``compensator`` and ``sensing`` are the handles of those
    blocks (:class:`~drake_ff.systems.discrete_compensator.DiscreteCompensatorBlocks`,
    :class:`~drake_ff.systems.encoder.EncoderSensingBlocks`), with the
    accessors of the Diagrams passed in (their ports by name, the named
    blocks, ``discrete_law()``, ``set_state``, ``observer_law``, ...).

    Args:
        compensator: a DiscreteCompensator (its law and design are used).
        sensing: an EncoderSensing at the same period (its parts are used),
            or None (the compensator then samples the true state).
        trajectory: optional, a fresh copy of the trajectory system this
            servo will be driven by (``desired_state``, ``desired_jerk``):
            with a friction feedforward, its values at the sample instants
            are then computed now from it
            (:func:`~drake_ff.systems.discrete_compensator.friction_schedule`,
            the same blocks, the same numbers) and held in one
            TrajectorySource instead of four blocks (one more for d = 1, the
            hold) that would cost every derivative evaluation. The servo
            must then run that trajectory.
        duration: the run's length [s], with ``trajectory``.
    """

    def __init__(
        self,
        compensator: DiscreteCompensator,
        sensing=None,
        *,
        trajectory=None,
        duration: float | None = None,
    ):
        from drake_ff.systems.discrete_compensator import (
            add_discrete_compensator,
            friction_schedule,
        )
        from drake_ff.systems.encoder import add_encoder_sensing

        super().__init__()
        if sensing is not None and (
            abs(sensing.period - compensator.sample_period) > 1e-15
        ):
            raise ValueError(
                f"sensing period {sensing.period} differs from the "
                f"compensator's {compensator.sample_period}"
            )
        law = compensator.discrete_law()
        values = None
        if trajectory is not None and law.has_friction:
            if duration is None:
                raise ValueError("a trajectory without its duration [s]")
            values = friction_schedule(law, trajectory, duration)
        b = DiagramBuilder()
        comp = add_discrete_compensator(
            b, compensator.design, law, friction_values=values
        )
        for name in ("desired_state", "desired_jerk"):
            comp.export_input(b, name)
        if sensing is not None:
            # d = 1: the observer reads held voltages, so its LinearSystem
            # may output the estimates itself (add_encoder_sensing).
            sensing = add_encoder_sensing(
                b, sensing.parts, direct=compensator.delay == 1
            )
            sensing.export_input(b, "true_state", "measured_state")
            sensed = sensing.GetOutputPort("measured_state")
            comp.connect_input(b, "measured_state", sensed)
            if sensing.HasInputPort("applied_voltage"):
                sensing.connect_input(
                    b, "applied_voltage", comp.GetOutputPort("next_voltage")
                )
            if sensing.HasInputPort("friction_voltage"):
                if not comp.HasOutputPort("next_friction"):
                    raise ValueError(
                        "the sensing takes a friction feedforward the "
                        "compensator does not have"
                    )
                sensing.connect_input(
                    b, "friction_voltage", comp.GetOutputPort("next_friction")
                )
        else:
            n = len(compensator.design)
            split = b.AddNamedSystem("true_state", PassThrough(3 * n))
            b.ExportInput(split.get_input_port(), "measured_state")
            comp.connect_input(b, "measured_state", split.get_output_port())
            sensed = split.get_output_port()
        b.ExportOutput(comp.GetOutputPort("voltage"), "voltage")
        b.ExportOutput(sensed, "sensed_state")
        b.BuildInto(self)
        self.set_name("sampled_servo")
        self.compensator, self.sensing = comp, sensing
        self.design = comp.design
        self.sample_period = comp.sample_period
        self.num_states = comp.num_states

    def discrete_law(self) -> SampledLaw:
        return self.compensator.discrete_law()

    def set_initial_state(self, root_context, voltage) -> None:
        """The held start (the contract of drake_ff.systems.controller)."""
        from drake_ff.systems.controller import hold_by_design

        hold_by_design(self, self.design, root_context, voltage)

    def set_state(self, diagram_context, w_continuous) -> None:
        """Holding start (see DiscreteCompensator.set_state); the observer at
        rest at the measured angle, with the held voltage applied."""
        self.compensator.set_state(diagram_context, w_continuous)
        if self.sensing is not None:
            n = self.sensing.num_joints
            ctx = self.GetMyContextFromRoot(diagram_context)
            q0 = np.asarray(self.GetInputPort("measured_state").Eval(ctx))[:n]
            v = self.GetOutputPort("voltage").Eval(ctx)
            self.sensing.set_state(diagram_context, q0, v)


class SampledController(Diagram):
    """Any continuous controller run as a sampled one (for the baselines).

    Same ports as ``inner`` (``measured_state``, ``desired_state``,
    ``desired_jerk``, optional ``current`` -> ``voltage``). Delay 0: the
    inner controller sees the signals continuously and its voltage is sampled
    at ``t_k`` and held (a ZeroOrderHold). Delay 1: every input is sampled and
    held too, so the inner controller computes from the sample of ``t_k`` and
    the output hold applies that voltage at ``t_{k+1}`` (Drake updates both
    holds at ``t_k`` from the values before the update). A continuous state
    inside (computed torque's current-loop integral) then integrates held
    inputs, which is the zero-order-hold discretization of that integral.
    Optional ``sensing`` (an EncoderSensing at the same period) in front of
    ``measured_state`` and a symmetric clip at ``voltage_limit`` [V].
    """

    def __init__(
        self, inner, period: float, *, delay: int = 0, sensing=None, voltage_limit=None
    ):
        from pydrake.systems.primitives import ZeroOrderHold

        super().__init__()
        if delay not in (0, 1):
            raise ValueError(f"delay = {delay!r}; allowed: 0 or 1 samples")
        b = DiagramBuilder()
        b.AddSystem(inner)
        names = [
            nm
            for nm in ("measured_state", "desired_state", "desired_jerk", "current")
            if inner.HasInputPort(nm)
        ]
        self._input_holds = []
        for nm in names:
            port = inner.GetInputPort(nm)
            if delay:
                hold = b.AddNamedSystem(
                    f"{nm}_sample", ZeroOrderHold(period, port.size())
                )
                self._input_holds.append(hold)
                b.Connect(hold.get_output_port(), port)
                port = hold.get_input_port()
            if nm == "measured_state" and sensing is not None:
                b.AddSystem(sensing)
                b.Connect(sensing.GetOutputPort("measured_state"), port)
                port = sensing.GetInputPort("true_state")
            b.ExportInput(port, nm)
        u = inner.GetOutputPort("voltage")
        hold = b.AddNamedSystem("voltage_hold", ZeroOrderHold(period, u.size()))
        b.Connect(u, hold.get_input_port())
        if sensing is not None and sensing.HasInputPort("applied_voltage"):
            # Read at t_k, the inner law's (clipped) output is what the hold
            # takes there: the voltage applied on [t_k, t_{k+1}), either delay.
            nxt = u
            if voltage_limit is not None:
                nxt = add_voltage_clip(b, u, voltage_limit, "next_saturation")
            b.Connect(nxt, sensing.GetInputPort("applied_voltage"))
        u = hold.get_output_port()
        self._voltage_hold, self._sensing = hold, sensing
        if voltage_limit is not None:
            u = add_voltage_clip(b, u, voltage_limit)
        b.ExportOutput(u, "voltage")
        b.BuildInto(self)
        self.set_name(f"sampled_{inner.get_name()}")
        self.inner, self.sample_period, self.delay = inner, float(period), delay

    def set_initial_state(self, root_context, voltage) -> None:
        """The held start (drake_ff.systems.controller): the input samples are
        taken now, the inner law's state set, and ``voltage`` held."""
        from drake_ff.systems.controller import hold_sample, set_initial_state

        if self._sensing is not None:
            ctx = self._sensing.GetMyContextFromRoot(root_context)
            q = self._sensing.GetInputPort("true_state").Eval(ctx)
            self._sensing.set_state(
                root_context, q[: self._sensing.num_joints], voltage
            )
        for hold in self._input_holds:
            hold_sample(hold, root_context)
        set_initial_state(self.inner, root_context, voltage)
        hold_sample(self._voltage_hold, root_context, voltage)
