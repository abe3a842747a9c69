"""Tests of drake_ff.systems.friction: Coulomb friction's sign rule.

The torque opposes the joint velocity with Tc+ or Tc- chosen by the motor's
turning direction (motor_direction), scaled by the gear ratio and ramped over
the velocity band; checked against the motor file's values written out here.
"""

from __future__ import annotations

import numpy as np
import pytest

from drake_ff.config import load_config
from drake_ff.sim.closed_loop import nominal_motors
from drake_ff.systems.friction import coulomb_friction_system, coulomb_torques


@pytest.fixture(scope="module")
def cfg():
    return load_config()


def test_coulomb_sign_rule(cfg):
    motors = nominal_motors(cfg)
    up, down = coulomb_torques(motors)
    m1, m2 = motors[0], motors[1]
    # Joint 1 turns its motor backwards (motor_direction -1): Tc- opposes qdot > 0.
    assert up[0] == pytest.approx(m1.gear_ratio * 0.435), up[0]
    assert down[0] == pytest.approx(m1.gear_ratio * 0.395), down[0]
    assert up[1] == pytest.approx(m2.gear_ratio * 0.126), up[1]
    sys = coulomb_friction_system(motors, 0.01)
    ctx = sys.CreateDefaultContext()
    sys.get_input_port().FixValue(ctx, np.concatenate([np.zeros(6), np.full(6, 1.0)]))
    tau = sys.get_output_port().Eval(ctx)
    np.testing.assert_allclose(tau, -up, rtol=1e-6, err_msg="friction opposes qdot > 0")
    sys.get_input_port().FixValue(ctx, np.concatenate([np.zeros(6), np.full(6, -1.0)]))
    np.testing.assert_allclose(sys.get_output_port().Eval(ctx), down, rtol=1e-6)


def test_coulomb_friction_blocks_follow_the_sign_rule(motors):
    """Torque = -|G| Tc (Tc+ or Tc- by the motor's turning direction), ramped."""
    from drake_ff.systems.friction import CoulombFriction

    vs = 0.01
    f = CoulombFriction(motors, vs)
    ctx = f.CreateDefaultContext()
    n = len(motors)
    for qd in (0.5, -0.5, 0.003, -0.002, 0.0):
        f.get_input_port().FixValue(ctx, np.concatenate([np.zeros(n), np.full(n, qd)]))
        tau = f.get_output_port().Eval(ctx)
        for j, m in enumerate(motors):
            motor_speed = m.motor_direction * qd
            tc = (
                m.coulomb_friction_positive
                if motor_speed > 0
                else -m.coulomb_friction_negative
            )
            want = -np.sign(qd) * m.gear_ratio * tc * min(abs(qd) / vs, 1.0)
            assert tau[j] == pytest.approx(want, rel=1e-12, abs=1e-15)
