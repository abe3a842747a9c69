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
from drake_ff.sim.closed_loop import design_for, nominal_motors
from drake_ff.systems import baselines


@pytest.fixture(scope="module")
def cfg():
    return load_config()


def test_current_loop_holds_steady_state(cfg):
    motors = nominal_motors(cfg)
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


def test_sampled_computed_torque_current_loop_is_checked(caplog):
    """A computed-torque current loop beyond what a 1 kHz card with one sample
    of delay can run gets a warning naming the field, the value and the
    largest allowed (README "Real servo": the default 2000 rad/s runs into
    the voltage clip at 22-26 A; 300 rad/s tracks); the phase-margin estimate
    90 - w_c (d + 1/2) h is checked against its own formula."""
    import logging
    from pathlib import Path

    from drake_ff.config import ComputedTorque, load_config
    from drake_ff.sim.closed_loop import build_closed_loop
    from drake_ff.sim.factories import sampled_current_loop_problem

    msg = sampled_current_loop_problem(ComputedTorque(), 1000.0, 1)
    assert "current_bandwidth = 2000" in msg and "-82 deg" in msg
    assert "<= 698 rad/s" in msg  # 60 deg / 1.5 ms
    assert (
        sampled_current_loop_problem(ComputedTorque(current_bandwidth=698.0), 1e3, 1)
        is None
    )
    assert sampled_current_loop_problem(ComputedTorque(), 1e4, 0) is None
    root = Path(__file__).resolve().parents[1]
    cfg = load_config(root / "examples" / "realistic.yaml")
    import dataclasses

    with caplog.at_level(logging.WARNING, logger="drake_ff"):
        build_closed_loop(dataclasses.replace(cfg, controller=ComputedTorque()))
    assert any("current_bandwidth = 2000" in r.getMessage() for r in caplog.records)
    caplog.clear()
    with caplog.at_level(logging.WARNING, logger="drake_ff"):
        build_closed_loop(
            dataclasses.replace(cfg, controller=ComputedTorque(current_bandwidth=300.0))
        )
    assert not any("current_bandwidth" in r.getMessage() for r in caplog.records)
