"""Coulomb friction of the joints as C++ blocks (no symbolic evaluation per step).

Per joint, at the joint (``T_up``, ``T_down`` >= 0 the joint-side magnitudes
for positive and negative joint speed, from the motor file's Tc+ and Tc-
through :func:`coulomb_torques`)::

    tau_f = -(T_up max(s, 0) + T_down min(s, 0)),   s = clip(qdot / v_s, -1, 1)

a linear ramp of half width ``v_s`` [rad/s] through zero speed (the sign
function made continuous, which the integrator needs). Sign rule: the motor
turns at ``motor_direction |G| qdot``; Tc+ applies when that speed is
positive, so for ``motor_direction = -1`` the two values swap. The viscous
part ``G^2 Bm`` is the plant's joint damping.
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import MatrixGain, Saturation

from drake_ff.robots.motors import MotorSet


def coulomb_torques(motors: MotorSet) -> tuple[np.ndarray, np.ndarray]:
    """Joint-side Coulomb magnitudes ``(T_up, T_down)`` [N m], both >= 0."""
    up, down = [], []
    for m in motors:
        pos, neg = m.coulomb_friction_positive, -m.coulomb_friction_negative
        if m.motor_direction < 0:
            pos, neg = neg, pos
        up.append(m.gear_ratio * pos)
        down.append(m.gear_ratio * neg)
    return np.array(up), np.array(down)


class CoulombFriction(Diagram):
    """Plant state ``[q; qdot]`` (2n) in, joint friction torque [N m] (n) out.

    .. pydrake_system::

        name: CoulombFriction
        input_ports:
        - state
        output_ports:
        - friction_torque

    Args:
        motors: the simulated motors (their Coulomb values and directions).
        ramp_velocity: ``v_s`` [rad/s] (> 0).
    """

    def __init__(self, motors: MotorSet, ramp_velocity: float):
        super().__init__()
        b = DiagramBuilder()
        state, torque = _add_ramp_blocks(b, motors, ramp_velocity, prefix="")
        b.ExportInput(state, "state")
        b.ExportOutput(torque, "friction_torque")
        b.BuildInto(self)
        self.set_name("coulomb_friction")
        self.up, self.down = coulomb_torques(motors)
        self.ramp_velocity = ramp_velocity


def _add_ramp_blocks(builder, motors: MotorSet, ramp_velocity: float, prefix: str):
    """The ramp's three C++ blocks; returns ``(state input, torque output)``.

    ``[qdot / v_s; qdot / v_s]`` (MatrixGain), clipped to ``[0, 1]`` and
    ``[-1, 0]`` (Saturation), weighted by ``-T_up`` and ``-T_down`` and
    summed (MatrixGain).
    """
    if not ramp_velocity > 0:
        raise ValueError(f"ramp_velocity = {ramp_velocity!r}; allowed: > 0 [rad/s]")
    n = len(motors)
    up, down = coulomb_torques(motors)
    pick = np.zeros((2 * n, 2 * n))
    for j in range(n):
        pick[j, n + j] = pick[n + j, n + j] = 1.0 / ramp_velocity
    scaled = builder.AddNamedSystem(f"{prefix}speed_ratio", MatrixGain(pick))
    lower = np.concatenate([np.zeros(n), -np.ones(n)])
    upper = np.concatenate([np.ones(n), np.zeros(n)])
    ramp = builder.AddNamedSystem(f"{prefix}ramp", Saturation(lower, upper))
    torque = builder.AddNamedSystem(
        f"{prefix}torque", MatrixGain(-np.hstack([np.diag(up), np.diag(down)]))
    )
    builder.Connect(scaled.get_output_port(), ramp.get_input_port())
    builder.Connect(ramp.get_output_port(), torque.get_input_port())
    return scaled.get_input_port(), torque.get_output_port()


def add_coulomb_friction(builder, motors: MotorSet, ramp_velocity: float):
    """Adds :class:`CoulombFriction`'s blocks flat to ``builder`` (the loop's).

    No wrapper Diagram, so a derivative evaluation of the loop crosses no
    extra Diagram boundary (each boundary costs every evaluation its cache
    invalidation). Returns ``(state input, friction torque output)``
    ports, to connect to the plant's state and applied generalized force.
    """
    return _add_ramp_blocks(builder, motors, ramp_velocity, prefix="coulomb_friction_")


def coulomb_friction_system(motors: MotorSet, smoothing_velocity: float):
    """The tanh-smoothed Coulomb friction (``deviations.friction``) as a C++
    SymbolicVectorSystem: plant state ``[q; qdot]`` -> friction torque [N m].

    ``tau_f = -(T_up max(s, 0) + T_down min(s, 0))`` with
    ``s = tanh(qdot / v_s)``, ``v_s = smoothing_velocity`` [rad/s]; the same
    sign rule as :class:`CoulombFriction` (whose ramp is the servo study's).
    """
    from pydrake.symbolic import Variable, tanh
    from pydrake.symbolic import max as sym_max
    from pydrake.symbolic import min as sym_min
    from pydrake.systems.primitives import SymbolicVectorSystem

    n = len(motors)
    x = [Variable(f"x{i}") for i in range(2 * n)]
    up, down = coulomb_torques(motors)
    out = []
    for j in range(n):
        s = tanh(x[n + j] / smoothing_velocity)
        out.append(-(up[j] * sym_max(s, 0.0) + down[j] * sym_min(s, 0.0)))
    # Drake 1.51's stateless SymbolicVectorSystem fails in
    # DoCalcTimeDerivatives, so it carries one constant dummy state.
    dummy = Variable("unused")
    system = SymbolicVectorSystem(
        state=[dummy], dynamics=[0.0 * dummy], input=x, output=out
    )
    system.set_name("coulomb_friction")
    return system
