"""Tests of drake_ff.systems.baselines: the current loop and the PD gains.

The computed-torque baseline's current loop holds v = R i + Kb G qdot at
steady state, and the PD baseline's gains place the designed pole pair (the
damping ratio checked from the joint model's polynomial, computed here).
The comparison of all baselines is tested in test_studies_compare.py.
"""

from __future__ import annotations

import numpy as np
import pytest

from drake_ff.config import load_config
from drake_ff.sim.closed_loop import design_for, motors_for
from drake_ff.systems import baselines


@pytest.fixture(scope="module")
def cfg():
    return load_config()


def test_current_loop_holds_steady_state(cfg):
    motors = motors_for(cfg)
    A, B, C, D = baselines.current_loop_matrices(motors)
    R = np.array(motors.column("resistance"))
    Km = np.array(motors.column("torque_constant"))
    G = np.array(motors.column("gear_ratio"))
    tau, qd = np.linspace(1, 6, 6), np.linspace(-1, 1, 6)
    i = tau / (G * Km)
    v = D @ np.concatenate([tau, i, qd])
    expected = R * i + Km * G * qd
    np.testing.assert_allclose(v, expected, rtol=1e-12, err_msg="v = R i + Kb G qdot")
    np.testing.assert_allclose(B @ np.concatenate([tau, i, qd]), 0, atol=1e-12)


def test_pd_gains_place_the_pole_pair(cfg):
    design = design_for(cfg)
    kp, kd = baselines.pd_gains(design)
    for j, d in enumerate(design):
        m = d.model
        poles = np.roots([1, m.a2, m.a1 + m.b * kd[j], m.b * kp[j]])
        pair = poles[np.abs(poles.imag) > 0]
        zeta = -pair[0].real / abs(pair[0])
        assert abs(zeta - baselines.PD_DAMPING) < 1e-6, f"{d.name}: zeta {zeta}"
        assert kd[j] >= 0, f"{d.name}: kd {kd[j]}"
