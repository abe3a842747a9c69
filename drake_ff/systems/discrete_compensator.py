"""The paper's compensator as a sampled-data controller, built from Drake's blocks.

The law's maths (signals, state, difference equations, the two designs, the
friction feedforward, the preview, the anti-windup) is
:mod:`drake_ff.systems.discrete_law` (numpy, no Drake): :func:`discrete_law`
gives its :class:`~drake_ff.systems.discrete_law.SampledLaw`. This module
wires it from Drake's C++ blocks: :func:`add_discrete_compensator` flat into
a caller's builder (:class:`~drake_ff.systems.block_names.FlatBlocks`), and
:class:`DiscreteCompensator` as one Diagram; :func:`friction_schedule`
computes the friction feedforward ahead from a trajectory system.
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import (
    LinearSystem,
    MatrixGain,
    Multiplexer,
    Saturation,
    TrajectorySource,
    ZeroOrderHold,
)
from pydrake.trajectories import PiecewisePolynomial

from drake_ff.design import Design
from drake_ff.systems.block_names import FlatBlocks
from drake_ff.systems.discrete_law import (
    ANTI_WINDUP_TIME_CONSTANT,
    SampledLaw,
    _jerk,
    _xd,
    discrete_law,
    holding_state,
)


def _add_friction(blocks: FlatBlocks, b: DiagramBuilder, law: SampledLaw):
    """Adds f(y_k) (module docstring) from C++ blocks; returns its output port.

    ``[v/v_s; v/v_s]`` (a MatrixGain on the desired part of y, ``[theta_d;
    theta_d'; theta_d'']`` and the jerk through one Multiplexer, the preview
    folded in), clipped to ``[0, 1]`` and ``[-1, 0]`` (one Saturation:
    ``max(s, 0)`` and ``min(s, 0)`` of the ramp ``s``), weighted by
    ``g T_up`` and ``g T_down``.
    """
    n, tau, vs = law.n, law.preview_s, law.friction_velocity
    pick = np.zeros((2 * n, 4 * n))  # on [theta_d (n); theta_d' (n); ...]
    for j in range(n):
        for r in (j, n + j):
            pick[r, _xd(j, 1, n) - 3 * n] = 1.0 / vs
            pick[r, _xd(j, 2, n) - 3 * n] = tau / vs
            pick[r, _jerk(j, n) - 3 * n] = 0.5 * tau**2 / vs
    desired = blocks.add(b, "friction_inputs", Multiplexer([3 * n, n]))
    blocks.take("desired_state", desired.get_input_port(0))
    blocks.take("desired_jerk", desired.get_input_port(1))
    ramp_in = blocks.add(b, "friction_ramp_input", MatrixGain(pick))
    b.Connect(desired.get_output_port(), ramp_in.get_input_port())
    lower = np.concatenate([np.zeros(n), -np.ones(n)])
    upper = np.concatenate([np.ones(n), np.zeros(n)])
    ramp = blocks.add(b, "friction_ramp", Saturation(lower, upper))
    b.Connect(ramp_in.get_output_port(), ramp.get_input_port())
    g = law.friction_gain
    weights = np.hstack([np.diag(g * law.friction_up), np.diag(g * law.friction_down)])
    out = blocks.add(b, "friction_feedforward", MatrixGain(weights))
    b.Connect(ramp.get_output_port(), out.get_input_port())
    return out.get_output_port()


def friction_schedule(law: SampledLaw, trajectory, duration: float) -> np.ndarray:
    """The friction feedforward ``f(y_k)`` [V] at ``t_k = k h`` from a trajectory.

    ``f`` reads only the desired part of ``y_k``, which a servo run knows
    ahead: its trajectory system. The values are computed here, once, by the
    same blocks as in the law (:func:`_add_friction`, fed by ``trajectory``
    at ``t = k h``, the instants of Drake's periodic updates), so they are
    the law's own numbers bit for bit; a servo given them
    (:func:`add_discrete_compensator`'s ``friction_values``) holds them in one
    TrajectorySource instead of four blocks evaluated at every sample (each
    block costs every continuous derivative evaluation of the loop its
    cache invalidation).

    Args:
        law: :func:`discrete_law`'s, with its friction feedforward.
        trajectory: a fresh trajectory system with the ``desired_state``
            and ``desired_jerk`` outputs the servo will read (it is built
            into a diagram here).
        duration: how long the values are needed for [s] (three samples
            more are computed; past them the last value holds).

    Returns:
        ``n x K`` values, column ``k`` for ``t_k``.
    """
    n, h = law.n, law.period
    b = DiagramBuilder()
    traj = b.AddSystem(trajectory)
    blocks = FlatBlocks("friction")
    out = _add_friction(blocks, b, law)
    for name in ("desired_state", "desired_jerk"):
        blocks.connect_input(b, name, traj.GetOutputPort(name))
    b.ExportOutput(out, "friction")
    diagram = b.Build()
    ctx = diagram.CreateDefaultContext()
    port = diagram.get_output_port(0)
    count = int(np.ceil(duration / h)) + 3
    values = np.empty((n, count))
    for k in range(count):
        ctx.SetTime(k * h)
        values[:, k] = port.Eval(ctx)
    return values


def _add_friction_values(
    blocks: FlatBlocks, b: DiagramBuilder, law: SampledLaw, values, delay
):
    """The friction feedforward from :func:`friction_schedule`'s values.

    Returns ``(f, f_held)``: ``f`` reads ``f_k`` at ``t_k`` and ``f_held``
    (d = 1; else None) ``f_{k-1}`` (0 at the start, as the ZeroOrderHold it
    stands for): constant pieces centred on the sample instants.
    """
    n, h = law.n, law.period
    values = np.asarray(values, dtype=float)
    if values.ndim != 2 or values.shape[0] != n:
        raise ValueError(
            f"friction values of shape {values.shape}; allowed: {n} x K "
            "(friction_schedule)"
        )
    breaks = (np.arange(values.shape[1]) - 0.5) * h

    def source(name, v):
        pp = PiecewisePolynomial.ZeroOrderHold(breaks, v)
        return blocks.add(b, name, TrajectorySource(pp)).get_output_port()

    f = source("friction_feedforward", values)
    if not delay:
        return f, None
    shifted = np.hstack([np.zeros((n, 1)), values[:, :-1]])
    return f, source("friction_held", shifted)


class DiscreteCompensatorBlocks(FlatBlocks):
    """The blocks of a :class:`DiscreteCompensator` in a caller's builder.

    :func:`add_discrete_compensator` makes it. Inputs ``measured_state``,
    ``desired_state``, ``desired_jerk``; outputs ``voltage``,
    ``next_voltage`` (and ``next_friction``); blocks by the Diagram's names
    (``integrators``, ``computed_voltage``, ``applied_voltage``,
    ``friction_held``, ``raw_voltage``, ...). Holds the law
    (:meth:`discrete_law`) and sets the law's state in a root context.
    """

    def __init__(self, design: Design, law: SampledLaw):
        super().__init__("discrete_compensator")
        self._law = law
        self.design = design
        self.sample_period = float(law.period)
        self.delay = int(law.delay)
        self.num_states = law.p * law.n
        self._integ = self._hold = self._pipe = self._friction_hold = None

    def discrete_law(self) -> SampledLaw:
        """The law's matrices and parameters (a copy; see :func:`discrete_law`)."""
        return self._law.copy()

    def set_law_state(self, diagram_context, w, r, a=None) -> None:
        """Sets ``w``, ``r`` (and ``a`` for d = 1) in a root context."""
        ctx = self._integ.GetMyMutableContextFromRoot(diagram_context)
        ctx.SetDiscreteState(np.asarray(w, dtype=float))
        hctx = self._hold.GetMyMutableContextFromRoot(diagram_context)
        hctx.SetDiscreteState(np.asarray(r, dtype=float))
        if self._pipe is not None:
            pctx = self._pipe.GetMyMutableContextFromRoot(diagram_context)
            pctx.SetDiscreteState(np.asarray(r if a is None else a, dtype=float))

    def set_state(self, diagram_context, w_continuous) -> None:
        """Starts in balance from the continuous compensator's holding state.

        ``w_continuous`` is what
        :func:`drake_ff.systems.compensator.holding_state` gives (so the
        closed loop's "held" start works unchanged): the voltage it outputs at
        rest, ``k0 w_1`` per joint, is put in the pipe (``r``, ``a``) and the
        integrators are set so that the sampled law outputs the same voltage.
        """
        wc = np.asarray(w_continuous, dtype=float)
        n, p = self._law.n, self._law.p
        v = np.array([d.k0 * wc[p * j] for j, d in enumerate(self.design)])
        if n and not len(wc):
            v = np.zeros(n)
        self.set_law_state(diagram_context, holding_state(self._law, v), v, v)


def add_discrete_compensator(
    b: DiagramBuilder, design: Design, law: SampledLaw, *, friction_values=None
) -> DiscreteCompensatorBlocks:
    """Adds the compensator's blocks (:class:`DiscreteCompensator`) to ``b``.

    ``law`` is :func:`discrete_law`'s for ``design``. The sampled inputs
    ``y_k`` are not gathered by a Multiplexer of their own: each block that
    reads them (the integrators' and the law's input Multiplexers, the
    friction ramp's) takes ``measured_state``, ``desired_state`` and
    ``desired_jerk`` directly (the same numbers, one block fewer).

    ``friction_values`` (n x K, :func:`friction_schedule`'s, for the
    trajectory the servo runs): the friction feedforward and its hold are
    then TrajectorySources of those values (``friction_feedforward``,
    ``friction_held``), not the ramp's blocks and a ZeroOrderHold.
    """
    blocks = DiscreteCompensatorBlocks(design, law)
    n, p, period = law.n, law.p, law.period
    # [y; u; u_raw]: the back-calculation Ed (u - u_raw) as two columns
    # of the integrators' input matrix (no separate subtraction block).
    int_in = blocks.add(b, "integrator_inputs", Multiplexer([3 * n, 3 * n, n, n, n]))
    for k, name in enumerate(("measured_state", "desired_state", "desired_jerk")):
        blocks.take(name, int_in.get_input_port(k))
    integ = blocks.add(
        b,
        "integrators",
        LinearSystem(
            law.Ad,
            np.hstack([law.Bd, law.Ed, -law.Ed]),
            np.eye(p * n),
            np.zeros((p * n, 9 * n)),
            period,
        ),
    )
    b.Connect(int_in.get_output_port(), integ.get_input_port())
    hold = blocks.add(b, "computed_voltage", ZeroOrderHold(period, n))
    with_friction = law.has_friction
    sizes = [p * n, 3 * n, 3 * n, n, n] + ([n] if with_friction else [])
    if with_friction and law.delay:
        sizes.append(n)
    raw_in = blocks.add(b, "law_inputs", Multiplexer(sizes))
    b.Connect(integ.get_output_port(), raw_in.get_input_port(0))
    for k, name in enumerate(("measured_state", "desired_state", "desired_jerk")):
        blocks.take(name, raw_in.get_input_port(1 + k))
    b.Connect(hold.get_output_port(), raw_in.get_input_port(4))
    gains = [law.C, law.D, law.F]
    fric = None
    fric_held = None
    friction_hold = None
    if with_friction and friction_values is not None:
        fric, fric_held = _add_friction_values(
            blocks, b, law, friction_values, law.delay
        )
    elif with_friction:
        fric = _add_friction(blocks, b, law)
        if law.delay:
            friction_hold = blocks.add(b, "friction_held", ZeroOrderHold(period, n))
            b.Connect(fric, friction_hold.get_input_port())
            fric_held = friction_hold.get_output_port()
    if with_friction:
        b.Connect(fric, raw_in.get_input_port(5))
        gains.append(np.eye(n))
        if fric_held is not None:
            # f_{k-1}, the friction feedforward in the pipe: out of F r_k.
            b.Connect(fric_held, raw_in.get_input_port(6))
            gains.append(-law.F)
    raw = blocks.add(b, "raw_voltage", MatrixGain(np.hstack(gains)))
    b.Connect(raw_in.get_output_port(), raw.get_input_port())
    u = raw.get_output_port()
    if np.all(np.isfinite(law.limit)):
        lim = np.asarray(law.limit, dtype=float)
        clip = blocks.add(b, "saturation", Saturation(-lim, lim))
        b.Connect(u, clip.get_input_port())
        u = clip.get_output_port()
    b.Connect(u, int_in.get_input_port(3))
    b.Connect(raw.get_output_port(), int_in.get_input_port(4))
    b.Connect(u, hold.get_input_port())
    out = hold.get_output_port()
    pipe = None
    if law.delay:
        pipe = blocks.add(b, "applied_voltage", ZeroOrderHold(period, n))
        b.Connect(hold.get_output_port(), pipe.get_input_port())
        out = pipe.get_output_port()
    blocks.give("voltage", out)
    # Read at t_k (before the update): the voltage applied on [t_k,
    # t_{k+1}), u_k for d = 0, r_k = u_{k-1} for d = 1 (a model-based
    # observer's input).
    blocks.give("next_voltage", hold.get_output_port() if law.delay else u)
    if fric is not None:
        # The friction feedforward inside next_voltage (held one sample
        # for d = 1): a friction-free model must not see it.
        blocks.give("next_friction", fric_held if law.delay else fric)
    blocks._integ, blocks._hold = integ, hold
    blocks._pipe, blocks._friction_hold = pipe, friction_hold
    return blocks


class DiscreteCompensator(Diagram):
    """The sampled compensator at period h, built from Drake's C++ blocks.

    .. pydrake_system::

        name: DiscreteCompensator
        input_ports:
        - measured_state
        - desired_state
        - desired_jerk
        output_ports:
        - voltage
        - next_voltage
        - next_friction (with the friction feedforward)

    Ports as :class:`~drake_ff.systems.compensator.RobustFeedforwardCompensator`
    (``voltage`` [V] is the held, clipped voltage applied to the motors), and
    ``next_voltage`` [V]: read at a sample instant ``t_k`` (before Drake's
    update there), the voltage the motors will get on ``[t_k, t_{k+1})``
    (``u_k`` for d = 0, ``r_k = u_{k-1}`` for d = 1), what a motor-model
    observer integrates its prediction with; ``next_friction`` [V] the
    friction feedforward inside it (``f_k``, or ``f_{k-1}`` for d = 1).

    Blocks (:func:`add_discrete_compensator`; the sampled servo adds the
    same blocks flat into its own builder): a discrete LinearSystem (the
    integrators ``w``: input ``[y; u; u_raw]`` with the matrix ``[Bd, Ed,
    -Ed]``, output ``w``), a MatrixGain forming ``u_raw = C w + D y + F r``
    from ``[w; y; r]`` (with the friction feedforward ``+ f_k - F f_{k-1}``
    from ``[f_k; f_{k-1}]``), a Saturation, and one ZeroOrderHold (state ``r``) or
    two in series (``r`` then ``a``) for d = 1. Drake computes every
    discrete update at ``t_k`` from the values before the update, which is
    exactly the order of the module's difference equations; ``u_raw`` and
    ``u`` are evaluated only at the sample instants that use them.

    Args:
        design: the verified continuous design.
        period: sample period h [s].
        delay: computation delay in samples (0 or 1).
        method: "emulated" or "discrete".
        feedback: False drops the mu loop.
        voltage_limit: per joint limit [V] or None.
        anti_windup_time_constant: T_t [s].
        anti_windup: False: no back-calculation (for comparison).
        delay_pole: s-plane pole of the discrete design's delay state [1/s].
        preview: advance the feedforward to the middle of its hold interval.
        friction: ``(T_up, T_down, v_s)`` for the Coulomb feedforward, or None.
    """

    def __init__(
        self,
        design: Design,
        period: float,
        *,
        delay: int = 0,
        method: str = "emulated",
        feedback: bool = True,
        voltage_limit=None,
        anti_windup_time_constant: float = ANTI_WINDUP_TIME_CONSTANT,
        anti_windup: bool = True,
        delay_pole=None,
        preview: bool = True,
        friction=None,
    ):
        super().__init__()
        law = discrete_law(
            design,
            period,
            delay=delay,
            method=method,
            feedback=feedback,
            voltage_limit=voltage_limit,
            anti_windup_time_constant=anti_windup_time_constant,
            anti_windup=anti_windup,
            delay_pole=delay_pole,
            preview=preview,
            friction=friction,
        )
        self._law = law
        self.design, self.sample_period, self.delay = design, float(period), delay
        b = DiagramBuilder()
        blocks = add_discrete_compensator(b, design, law)
        blocks.export_all(b)
        b.BuildInto(self)
        self.set_name("discrete_compensator")
        self._blocks = blocks
        self._integ, self._hold = blocks._integ, blocks._hold
        self._pipe, self._friction_hold = blocks._pipe, blocks._friction_hold
        self.num_states = blocks.num_states

    def discrete_law(self) -> SampledLaw:
        """The law's matrices and parameters (a copy; see :func:`discrete_law`)."""
        return self._blocks.discrete_law()

    def set_law_state(self, diagram_context, w, r, a=None) -> None:
        """Sets ``w``, ``r`` (and ``a`` for d = 1) in a root context."""
        self._blocks.set_law_state(diagram_context, w, r, a)

    def set_initial_state(self, root_context, voltage) -> None:
        """The held start (the contract of drake_ff.systems.controller)."""
        from drake_ff.systems.controller import hold_by_design

        hold_by_design(self, self.design, root_context, voltage)

    def set_state(self, diagram_context, w_continuous) -> None:
        """Starts in balance from the continuous compensator's holding state
        (:meth:`DiscreteCompensatorBlocks.set_state`)."""
        self._blocks.set_state(diagram_context, w_continuous)
