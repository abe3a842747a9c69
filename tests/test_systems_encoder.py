"""Tests of the encoder sensing and the observer (drake_ff.systems.encoder)."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.systems.primitives import LogVectorOutput

from drake_ff.config import Config, replace
from drake_ff.errors import ConfigError
from drake_ff.robots.motors import MotorSet, load_motors
from drake_ff.sim.closed_loop import build_closed_loop, design_for, make_simulator
from drake_ff.systems.discrete_compensator import DiscreteCompensator
from drake_ff.systems.encoder import (
    EncoderSensing,
    encoder_resolutions,
    observer_matrices,
    observer_noise_gains,
)
from drake_ff.systems.sampled_servo import SampledServo

H = 1e-3
WRIST_POLES = [-3000.0, -100.0, -60.0, -60.0]


def test_resolution_is_two_pi_over_counts_times_gear(motors):
    res = encoder_resolutions(motors)
    G = np.array([m.gear_ratio for m in motors])
    assert np.allclose(res, 2 * np.pi / (4000.0 * G), rtol=1e-15)
    assert np.allclose(encoder_resolutions(motors, 1000), 4 * res, rtol=1e-15)
    with pytest.raises(ConfigError, match="encoder counts = 0"):
        encoder_resolutions(motors, 0)


def test_observer_poles_at_the_bandwidth():
    """The prediction error has its triple pole at exp(-w_o h)."""
    for w in (500.0, 1000.0, 3000.0):
        assert np.allclose(
            np.real(np.poly(observer_matrices(H, w)["A"])),
            np.poly([np.exp(-w * H)] * 3),
            atol=1e-12,
        )


def _sensed_run(cfg, noise_std, seed=3):
    """Run with the encoder; logs at the sample instants: (true x, sensed x)."""
    design = design_for(cfg)
    res = encoder_resolutions(MotorSet(joints=[jd.motor for jd in design]))
    comp = DiscreteCompensator(design, H, delay=0)
    sensing = EncoderSensing(
        res, H, noise_std=noise_std, seed=seed, duration=cfg.simulation.duration
    )
    ctrl = SampledServo(comp, sensing)
    sinks = {}

    def extend(builder, plant, scene_graph):
        sinks["sensed"] = LogVectorOutput(
            ctrl.GetOutputPort("sensed_state"), builder, H
        )
        sinks["true"] = LogVectorOutput(plant.get_state_output_port(), builder, H)
        sinks["acc"] = LogVectorOutput(
            plant.get_generalized_acceleration_output_port(), builder
        )

    loop = build_closed_loop(cfg, design=design, controller=ctrl, extend=extend)
    sim = make_simulator(loop)
    sim.Initialize()
    sim.AdvanceTo(cfg.simulation.duration)
    ctx = sim.get_context()
    logs = {k: s.FindLog(ctx) for k, s in sinks.items()}
    return res, logs


@pytest.fixture(scope="module")
def well_damped():
    poles = [[-300.0] * 4, [-200.0] * 4, [-200.0] * 4] + [WRIST_POLES] * 3
    return replace(Config(), **{"design.outer_poles": poles})


def test_every_measured_angle_is_a_whole_number_of_counts(well_damped):
    """With noise on (2 counts std), q_meas / res is an integer at every sample."""
    cfg = replace(well_damped, **{"simulation.duration": 0.5})
    res0 = encoder_resolutions(load_motors())
    res, logs = _sensed_run(cfg, noise_std=2 * res0)
    q = logs["sensed"].data()[:6].T
    counts = q / res
    assert np.max(np.abs(counts - np.round(counts))) <= 1e-6
    # The counts move (the arm turns by thousands of counts) and noise shows.
    assert np.all(np.max(np.abs(counts), axis=0) > 1000)
    true_counts = logs["true"].data()[:6].T / res
    assert np.max(np.abs(counts - true_counts)) > 2.0


def test_velocity_error_is_bounded_by_resolution_and_sample_period(well_damped):
    """Paper trajectory, no noise: |q'_hat - q'| <= res/2 N_m + J N_j.

    ``N_m`` [1/s] and ``N_j`` [s^2] are the observer's l1 gains (a function of
    h and the bandwidth), res/2 the largest count error, J the plant's
    largest jerk in the run (from the logged acceleration).
    """
    res, logs = _sensed_run(well_damped, noise_std=0.0)
    sensed = logs["sensed"].data().T
    true = logs["true"].data().T
    v_err = np.abs(sensed[:, 6:12] - true[:, 6:12])
    acc = logs["acc"]
    t, a = acc.sample_times(), acc.data().T
    keep = np.diff(t) > 1e-9
    jerk = np.max(np.abs(np.diff(a, axis=0)[keep] / np.diff(t)[keep][:, None]), axis=0)
    g = observer_noise_gains(H, 1000.0)
    bound = res / 2 * g["meas_to_velocity"] + jerk * g["jerk_to_velocity"]
    worst = np.max(v_err, axis=0)
    print("velocity error", worst, "bound", bound)
    assert np.all(worst <= bound), (worst, bound)
    # The bound is not vacuous: within a factor 10 of what happens.
    assert np.all(worst >= bound / 10), (worst, bound)
