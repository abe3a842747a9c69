"""Tests of the encoder sensing and the observer (drake_ff.systems.encoder)."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.systems.primitives import LogVectorOutput

from drake_ff.config import LoopSpec, replace
from drake_ff.errors import ConfigError
from drake_ff.robots import MotorSet, load_motors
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
    return replace(LoopSpec(), **{"design.outer_poles": poles})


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


def test_model_observer_keeps_fast_modes_and_places_the_rest():
    """Wrist: its electrical mode (faster than w_o) stays, three poles at w_o."""
    from drake_ff.design import real_poly
    from drake_ff.systems.encoder import model_observer_matrices, model_observer_poles

    design = design_for(LoopSpec())
    for jd in (design[0], design[3]):
        o = model_observer_matrices(jd.model, H, 300.0)
        want = model_observer_poles(jd.model, H, 300.0)
        assert np.allclose(np.real(np.poly(o["A"])), real_poly(want), atol=1e-12)
        s_model = np.linalg.eigvals(jd.model.A)
        fast = [s for s in s_model if s.real < -300.0]
        assert sum(np.isclose(want, np.exp(s * H), rtol=1e-12).any() for s in fast)
        assert np.sum(np.isclose(want, np.exp(-0.3), rtol=1e-12)) == 4 - len(fast)
    # The wrist has one (its R/L near 3000 1/s); joint 1's 357 1/s mode too.
    assert len([s for s in np.linalg.eigvals(design[3].model.A) if s.real < -300]) == 1


def test_model_observer_loop_separates_on_the_design_model():
    """On the design's own model the observer's loop has exactly the designed
    z-poles and the observer's (separation): characteristic polynomials
    within 1e-9 (scaled); the kinematic observer's loop does not."""
    from drake_ff.design import Design, charpoly, real_poly, scaled_mismatch
    from drake_ff.sim.certificate import sampled_loop
    from drake_ff.systems.discrete_law import discrete_joint_gains, discrete_law
    from drake_ff.systems.encoder import model_observer_matrices, model_observer_poles

    design = design_for(LoopSpec())
    for jd in design:
        law = discrete_law(Design(joints=[jd]), H, delay=1, method="discrete")
        arm = jd.design_inertia - jd.motor.gear_ratio**2 * jd.motor.rotor_inertia
        obs = model_observer_matrices(jd.model, H, 300.0)
        A, B, C = sampled_loop(law, jd.motor, arm, obs)
        want = np.concatenate(
            [
                discrete_joint_gains(jd, H, 1)["z_poles"],
                model_observer_poles(jd.model, H, 300.0),
            ]
        )
        got = charpoly(A + B @ C)
        assert scaled_mismatch(got, real_poly(want)) <= 1e-9, jd.name
        kin = sampled_loop(law, jd.motor, arm, observer_matrices(H, 300.0))
        k_poly = charpoly(kin[0] + kin[1] @ kin[2])
        other = real_poly(np.concatenate([want[:-4], [np.exp(-0.3)] * 3]))
        assert scaled_mismatch(k_poly, other) > 1e-6, jd.name


def test_model_observer_cuts_the_realistic_current_ripple():
    """Realistic servo, seed 0: the motor-model observer (300 rad/s) against
    the kinematic one (1000 rad/s). Joints 2-6 within the motor file's
    current limits only with the model observer; joint 1 from 5.5 A down to
    4.3 A, within 10 % of its 4 A limit (not within it: README "Real
    servo"); the error stays within the paper's bound on every joint."""
    from drake_ff.config import LoopSpec
    from drake_ff.studies.servo import REALISTIC, run_servo_case

    cfg = LoopSpec()
    ilim = np.array(load_motors().column("current_limit"))
    # The controller's poles on every joint, the model observer at 300 rad/s:
    # the observers compared on the same law (the realistic servo's own
    # laws and observer, 600 rad/s, are tested in test_studies_servo).
    opts = REALISTIC.replace(sampled_outer_poles=(), observer_bandwidth=300.0)
    model = run_servo_case(cfg, opts)
    kin = run_servo_case(
        cfg, opts.replace(estimator="kinematic", observer_bandwidth=1000.0)
    )
    assert not (model.diverged or kin.diverged)
    i_model = np.array(model.summary["max_abs_current"])
    i_kin = np.array(kin.summary["max_abs_current"])
    print("peak currents model", i_model, "kinematic", i_kin)
    assert np.all(i_model[1:] <= ilim[1:]), i_model
    assert i_kin[0] > 1.3 * ilim[0] and i_model[0] <= 1.1 * ilim[0], (i_kin, i_model)
    assert np.all(i_model < i_kin), (i_model, i_kin)
    assert np.all(i_model[3:] <= 0.6 * i_kin[3:]), (i_model, i_kin)  # the wrist
    assert max(model.summary["max_abs_tracking_error"]) <= 0.0014


def test_kalman_observer_recovers_the_loop_only_with_the_noise():
    """README "Real servo": on joint 1 (the controller's poles, 1 kHz, one
    sample of delay) a Kalman observer with 1e6 V^2 of fictitious input
    noise (loop-transfer recovery) makes the certificate's box stable, with
    nominal PM 39.0 deg / upper GM 7.6 dB, but one count of angle noise gives
    2.5 A rms of current against 0.25 A with the default observer (300 rad/s,
    box unstable) and 0.057 A on the exact state."""
    from drake_ff.config import load_config
    from drake_ff.design import Design
    from drake_ff.errors import ConfigError
    from drake_ff.sim import certificate as cert
    from drake_ff.sim.closed_loop import design_for, nominal_motors
    from drake_ff.sim.design_choice import arm_ranges
    from drake_ff.studies.servo import current_noise_rms
    from drake_ff.systems.discrete_law import discrete_law
    from drake_ff.systems.encoder import (
        encoder_resolutions,
        kalman_observer_matrices,
        model_observer_matrices,
    )

    cfg = load_config()
    jd = design_for(cfg)[0]
    m = jd.motor
    res = encoder_resolutions(nominal_motors(cfg), 4000.0)[0]
    law = discrete_law(Design(joints=[jd]), 1e-3, delay=1, method="discrete")
    ltr = kalman_observer_matrices(
        jd.model,
        1e-3,
        input_noise=1e6,
        load_noise=1.0,
        measurement_noise=res**2 * (1 + 1 / 12),
    )
    luen = model_observer_matrices(jd.model, 1e-3, 300.0)
    s = cert.Settings()
    lo, hi = arm_ranges(cfg, nominal_motors(cfg), s.payload_max)[0]
    own = jd.design_inertia - m.gear_ratio**2 * m.rotor_inertia
    arms = cert.inertia_grid(lo, hi, s.inertia_points, [own])

    def box(obs):
        rho, nominal = 0.0, []
        for a in arms:
            for c in s.corners():
                loop = cert.LoopResponse(
                    *cert.sampled_loop(law, cert.vary_motor(m, c), a, obs), 1e-3
                )
                rho = max(rho, np.max(np.abs(loop.closed_loop_eigenvalues())))
                if not c:
                    nominal.append(cert.loop_figures(loop))
        pm = min(f["phase_margin_deg"] for f in nominal)
        return rho, pm, min(f["gain_margin_up_db"] for f in nominal)

    rho, pm, up = box(ltr)
    assert rho < 1.0 and pm == pytest.approx(39.0, abs=0.05)
    assert up == pytest.approx(7.6, abs=0.05)
    assert box(luen)[0] > 1.05
    noise = [
        current_noise_rms(law, m, res, extra_inertia=own, observer=o)
        for o in (None, luen, ltr)
    ]
    assert noise == pytest.approx([0.057, 0.253, 2.55], abs=0.005)
    with pytest.raises(ConfigError, match="measurement_noise = 0.0"):
        kalman_observer_matrices(
            jd.model, 1e-3, input_noise=1.0, load_noise=1.0, measurement_noise=0.0
        )


def test_discrete_gramian_solves_the_lyapunov_equation_without_a_solve():
    """P = A P A^T + Q to rounding, on a random stable A and on a loop whose
    states differ by twelve orders of magnitude in scale (where the direct
    solver's Kronecker system is singular to working precision)."""
    import warnings

    from drake_ff.studies.servo import discrete_gramian

    rng = np.random.default_rng(3)
    for scale in (1.0, 1e6):
        A = rng.normal(size=(7, 7))
        A *= 0.99 / np.max(np.abs(np.linalg.eigvals(A)))
        T = np.diag(np.logspace(0, np.log10(scale), 7))
        A = T @ A @ np.linalg.inv(T)
        b = T @ rng.normal(size=7)
        Q = np.outer(b, b)
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            P = discrete_gramian(A, Q)
        residual = P - A @ P @ A.T - Q
        assert np.abs(residual).max() <= 1e-10 * np.abs(P).max(), scale
        assert np.all(np.linalg.eigvalsh((P + P.T) / 2) >= -1e-9 * np.abs(P).max())
