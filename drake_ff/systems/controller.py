"""The one contract every controller system of the loop keeps.

Ports (sizes for n joints, SI units):

- input ``measured_state`` [rad, rad/s, rad/s^2]: ``[q; qdot; qddot]`` (3n),
  stacked by quantity;
- input ``desired_state``: ``[theta_d; theta_d'; theta_d'']`` (3n);
- input ``desired_jerk`` [rad/s^3]: the third derivative of theta_d (n);
- optional input ``current`` [A]: the measured armature currents (n);
  ``build_closed_loop`` wires it from the motors when it exists;
- output ``voltage`` [V]: the armature voltages (n).

Initial state: ``set_initial_state(root_context, voltage)`` sets the
controller's own state (integrators, held samples) so that, facing the
plant as it is in ``root_context`` (at rest at q(0)) and a desired motion at
rest at theta_d(0) (its velocity, acceleration and jerk zero), its
``voltage`` output equals ``voltage``: the "held" start, where the loop
begins in balance. Whatever the trajectory asks at t = 0 beyond that (eq. 32
starts with theta_d'' = a w^2) then acts through the feedforward, as it
would from any state of balance. The plant, the motors' currents and the
time must be set before it is called; a controller without state has
nothing to set. :func:`hold_linear_law` does this for a law that is one
LinearSystem ``y = C x + D u`` on ``u = [x; x_d; jerk]``: it solves
``C x = voltage - D u_rest`` (least squares; the unique solution when every
joint's output reads one state, as in the paper's compensator), with
``u_rest`` the input whose desired-motion entries are zeroed.
"""

from __future__ import annotations

import numpy as np


def add_voltage_clip(builder, port, limit, name: str = "saturation"):
    """Adds a symmetric clip ``[-limit, limit]`` [V] after ``port``.

    Returns the clipped output port. Every controller wrapper that saturates
    its voltage (sensed, sampled, anti-windup variant) clips through this.
    """
    from pydrake.systems.primitives import Saturation

    lim = np.asarray(limit, dtype=float)
    clip = builder.AddNamedSystem(name, Saturation(-lim, lim))
    builder.Connect(port, clip.get_input_port())
    return clip.get_output_port()


#: The input ports every controller has, in the order of the law's input.
CONTROLLER_INPUTS = ("measured_state", "desired_state", "desired_jerk")


def desired_motion_entries(n: int) -> np.ndarray:
    """Indices of the desired velocity, acceleration and jerk in ``[x; x_d; jerk]``."""
    return np.arange(4 * n, 7 * n)


def hold_linear_law(law, root_context, voltage, *, rest=None, u=None) -> np.ndarray:
    """Sets a LinearSystem's state so that its output is ``voltage``.

    Args:
        law: a (continuous or discrete) ``LinearSystem`` inside the diagram of
            ``root_context``.
        root_context: the root diagram context, plant and time already set.
        voltage: the wanted output [V] (n).
        rest: input entries to zero first (the desired motion's, see
            :func:`desired_motion_entries`); None uses the input as it is.
        u: the input to use instead of evaluating the law's input port.

    Returns:
        The state set.
    """
    ctx = law.GetMyMutableContextFromRoot(root_context)
    u = np.array(law.get_input_port().Eval(ctx) if u is None else u, dtype=float)
    if rest is not None:
        u[rest] = 0.0
    C, D = np.asarray(law.C()), np.asarray(law.D())
    target = np.asarray(voltage, dtype=float) - D @ u
    x = np.linalg.lstsq(C, target, rcond=None)[0] if C.size else np.zeros(0)
    if law.num_continuous_states():
        ctx.SetContinuousState(x)
    elif law.num_discrete_state_groups():
        ctx.SetDiscreteState(x)
    return x


def hold_sample(hold, root_context, value=None) -> None:
    """Sets a ZeroOrderHold's held value: ``value``, or its input's now."""
    ctx = hold.GetMyMutableContextFromRoot(root_context)
    if value is None:
        value = hold.get_input_port().Eval(ctx)
    ctx.SetDiscreteState(np.asarray(value, dtype=float))


def set_initial_state(controller, root_context, voltage) -> None:
    """Calls the controller's ``set_initial_state`` (the contract above).

    Raises:
        TypeError: the controller does not keep the contract (a programming
            error, not a user's).
    """
    fn = getattr(controller, "set_initial_state", None)
    if fn is None:
        raise TypeError(
            f"controller {controller.get_name()!r} has no set_initial_state("
            "root_context, voltage); every controller system needs one "
            "(drake_ff.systems.controller)"
        )
    fn(root_context, voltage)


def rest_voltage(design, x, xd) -> np.ndarray:
    """The paper law's voltage with its integrators at zero, facing rest [V].

    Per joint ``-K x + al0 theta_d / b - k0 mu_z (x - [theta_d, 0, 0])``:
    the output of eqs. (3), (26), (28) at ``w = 0`` when the desired motion
    is at rest at theta_d (its derivatives and jerk zero).

    Args:
        design: the verified design.
        x: the measured ``[q; qdot; qddot]`` (3n), stacked by quantity.
        xd: the desired ``[theta_d; ...]`` (3n); only theta_d is used.
    """
    n = len(design)
    x = np.asarray(x, dtype=float).reshape(3, n)
    th = np.asarray(xd, dtype=float)[:n]
    out = np.zeros(n)
    for j, d in enumerate(design):
        rest = np.array([th[j], 0.0, 0.0])
        out[j] = (
            -d.K.dot(x[:, j])
            + d.inner_coeffs[2] * th[j] / d.model.b
            - d.k0 * d.mu_z.dot(x[:, j] - rest)
        )
    return out


def hold_by_design(controller, design, root_context, voltage) -> None:
    """The held start of a paper-law controller with a ``set_state(ctx, w)``.

    ``set_state`` takes the continuous compensator's integrator states (the
    0.1.0 helper of the sampled and discrete kinds); they are chosen so that
    ``k0 w_1 + rest_voltage = voltage`` per joint (``w' = 0``).
    """
    ctx = controller.GetMyContextFromRoot(root_context)
    x = controller.GetInputPort("measured_state").Eval(ctx)
    xd = controller.GetInputPort("desired_state").Eval(ctx)
    static = rest_voltage(design, x, xd)
    p = design.p
    w = np.zeros(p * len(design))
    for j, d in enumerate(design):
        w[p * j] = (np.asarray(voltage, dtype=float)[j] - static[j]) / d.k0
    controller.set_state(root_context, w)
