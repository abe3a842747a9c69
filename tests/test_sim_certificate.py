"""The robustness certificate (drake_ff.sim.certificate) and the robust default.

The certificate's margins are checked against an independent computation:
the loop transfer function written here from the motor equations and the
compensator's law, L(s) = C(s) P(s), evaluated by python-control. Its
stability verdicts are checked against simulations. The default design's
margins are the issue's targets.
"""

from __future__ import annotations

import math

import control
import numpy as np
import pytest

from drake_ff import design as dm
from drake_ff.config import load_config, replace
from drake_ff.errors import DesignError
from drake_ff.sim import certificate as cert
from drake_ff.sim.closed_loop import design_for, nominal_motors, simulate
from drake_ff.sim.design_choice import arm_ranges
from drake_ff.sim.guard import DivergenceGuard

# --- The independent loop: L(s) = C(s) P(s) from the equations -------------------


def independent_loop(d, motor, arm_inertia: float):
    """L(s) = C(s) P(s) (control.tf), loop broken at the armature voltage.

    Plant (joint side): (J s + Bj) w = G Km i, (L s + R) i = v - G Kb w,
    P = theta / v = G Km / (s [(J s + Bj)(L s + R) + G^2 Km Kb]).
    Compensator (b = 0): u = -(K + k0 mu_z) [1, s, s^2] theta - k0 w with
    w = mu_1 theta / s (p = 1) or (mu_1 + mu_2 s) theta / s^2 (p = 2), so
    C(s) = -u / theta = Kt0 + Kt1 s + Kt2 s^2 + k0 (mu_1 + mu_2 s) / s^p.
    """
    G, Km, Kb = motor.gear_ratio, motor.torque_constant, motor.back_emf_constant
    J = G**2 * motor.rotor_inertia + arm_inertia
    Bj = G**2 * motor.viscous_friction
    s = control.tf("s")
    P = (
        G
        * Km
        / (
            s
            * (
                (J * s + Bj) * (motor.inductance * s + motor.resistance)
                + G**2 * Km * Kb
            )
        )
    )
    Kt = d.total_state_gain
    C = Kt[0] + Kt[1] * s + Kt[2] * s**2
    if d.p == 1:
        C = C + d.k0 * d.mu_y[0] / s
    else:
        C = C + d.k0 * (d.mu_y[0] + d.mu_y[1] * s) / s**2
    return control.minreal(C * P, verbose=False)


def reference_margins(L) -> dict:
    gms, pms, _, _, wgcs, _ = control.stability_margins(L, returnall=True)
    gms, pms, wgcs = (np.atleast_1d(v).astype(float) for v in (gms, pms, wgcs))
    k = int(np.argmin(pms))
    up = [g for g in gms if g > 1]
    down = [g for g in gms if 0 < g < 1]
    return {
        "phase_margin_deg": float(pms[k]),
        "crossover_rad_s": float(wgcs[k]),
        "delay_margin_s": float(np.min(np.deg2rad(pms) / wgcs)),
        "gain_margin_up_db": 20 * math.log10(min(up)) if up else math.inf,
        "gain_margin_down_db": -20 * math.log10(max(down)) if down else math.inf,
    }


def _designs(motors):
    """The default p = 1 and p = 2 designs on the arm and a third one."""
    cfg = load_config()
    return {
        "default p=1": design_for(cfg, motors),
        "default p=2": design_for(replace(cfg, **{"controller.p": 2}), motors),
        "0.1.0 preset, rotors": dm.design_all(motors, preset="paper-rotor-only"),
    }


CASES = [
    # (design, joint, arm inertia [kg m^2] or None = the design's own, corner)
    ("default p=1", 0, None, {}),
    ("default p=1", 0, 6.0, {"Km": 0.7, "R": 1.4, "Jm": 1.3, "L": 1.2}),
    ("default p=1", 3, 0.0019, {"Km": 1.3, "R": 0.6, "Jm": 0.7, "L": 0.8}),
    ("default p=2", 1, 4.5, {"Km": 1.3, "R": 0.6, "Jm": 0.7, "L": 1.2}),
    ("default p=2", 4, None, {}),
    ("0.1.0 preset, rotors", 1, 0.0, {}),
    ("0.1.0 preset, rotors", 2, 0.3, {"R": 1.4}),
]


@pytest.fixture(scope="module")
def designs(motors):
    return _designs(motors)


@pytest.mark.parametrize("case", CASES, ids=lambda c: f"{c[0]}-j{c[1] + 1}")
def test_margins_agree_with_an_independent_loop(designs, case):
    label, j, arm, corner = case
    d = designs[label][j]
    if arm is None:
        arm = d.design_inertia - d.motor.reflected_inertia
    plant = cert.vary_motor(d.motor, corner)
    got = cert.loop_figures(cert.LoopResponse(*cert.continuous_loop(d, plant, arm)))
    ref = reference_margins(independent_loop(d, plant, arm))
    assert got["stable"], f"{label} joint {j + 1}: the cases chosen are stable"
    for key in (
        "phase_margin_deg",
        "crossover_rad_s",
        "delay_margin_s",
        "gain_margin_up_db",
        "gain_margin_down_db",
    ):
        a, b = got[key], ref[key]
        if math.isinf(b):
            assert math.isinf(a), f"{key}: {a} vs inf"
        else:
            assert a == pytest.approx(b, rel=1e-6), f"{label} j{j + 1} {key}"
    # Disk margin: python-control's disk_margins on a fine grid at the peak.
    L = independent_loop(d, plant, arm)
    w0 = _disk_peak(L)
    omega = np.linspace(0.999 * w0, 1.001 * w0, 2001)
    dm_ref, dgm_ref, dpm_ref = control.disk_margins(L, omega)
    assert got["disk_margin"] == pytest.approx(float(dm_ref), rel=1e-6)
    assert got["disk_phase_margin_deg"] == pytest.approx(float(dpm_ref), rel=1e-6)


def _disk_peak(L) -> float:
    w = np.logspace(-2, 6, 20001)
    v = np.asarray(L(1j * w)).ravel()
    return float(w[np.argmax(np.abs((1 - v) / (2 * (1 + v))))])


def test_sampled_margins_agree_with_an_independent_loop(designs):
    """1 kHz, one sample of delay, the discrete design of joint 1 (nominal arm).

    Independent loop: the plant [theta, omega, i] discretized by
    python-control's c2d (zero-order hold), the law's difference equations
    as a discrete transfer function, the delay as 1/z.
    """
    d = designs["default p=1"][0]
    h = 1e-3
    law = cert.sampled_law(d, h, 1, "discrete")
    arm = d.design_inertia - d.motor.reflected_inertia
    A, B, Cm = cert.joint_plant(d.motor, arm)
    Pz = control.c2d(control.ss(A, B, Cm, np.zeros((3, 1))), h, "zoh")
    # u_k = C w_k + Dx y_k + F r_k, w_{k+1} = Ad w_k + Bx y_k, r_{k+1} = u_k.
    Dx, Bx = law.D[:, :3], law.Bd[:, :3]
    W = control.ss(law.Ad, Bx, law.C, Dx, h)  # y -> u without F
    F = float(law.F[0, 0])
    # u = W y + F u / z, applied one sample later: v = u / z, so
    # L = -(W P) / z / (1 - F / z) = -(W P) / (z - F).
    pipe = control.ss(control.tf([1.0], [1.0, -F], h))
    L = -(pipe * (W * Pz))
    ref = reference_margins(L)
    got = cert.loop_figures(cert.LoopResponse(*cert.sampled_loop(law, d.motor, arm), h))
    assert got["stable"]
    for key in ("phase_margin_deg", "crossover_rad_s", "gain_margin_up_db"):
        assert got[key] == pytest.approx(ref[key], rel=1e-6), key


def test_stability_verdicts_agree_with_simulation():
    """The 0.1.0 wrist on its rotor: an unstable corner diverges, a stable one not.

    The 0.1.0 wrist design keeps 11.8 deg of phase margin: Km +30 %, R -40 %,
    Jm -30 %, L -20 % moves a pole to about +3200 1/s; Km +30 %, R +40 %,
    Jm +30 %, L +20 % is stable on every joint.
    """
    from drake_ff.studies.paper import without_arm

    cfg = replace(
        without_arm(load_config()),
        **{"controller.preset": "paper-rotor-only", "simulation.duration": 0.3},
    )
    motors = nominal_motors(cfg)
    design = design_for(cfg, motors)
    scales = {
        "Km": "torque_constant_scale",
        "R": "resistance_scale",
        "Jm": "rotor_inertia_scale",
        "L": "inductance_scale",
    }
    verdicts = []
    for corner in (
        {"Km": 1.3, "R": 0.6, "Jm": 0.7, "L": 0.8},
        {"Km": 1.3, "R": 1.4, "Jm": 1.3, "L": 1.2},
    ):
        predicted = all(
            cert.loop_figures(
                cert.LoopResponse(
                    *cert.continuous_loop(d, cert.vary_motor(d.motor, corner), 0.0)
                )
            )["stable"]
            for d in design
        )
        c = replace(
            cfg, **{f"deviations.mismatch.{scales[k]}": v for k, v in corner.items()}
        )
        from drake_ff.sim.closed_loop import build_closed_loop

        loop = build_closed_loop(c, design=design)
        guard = DivergenceGuard(loop)
        res = simulate(c, loop=loop, monitors=[guard])
        diverged = res.partial
        verdicts.append((predicted, diverged))
        assert predicted != diverged, f"{corner}: certificate {predicted}, run {res}"
        if not diverged:
            assert max(res.summary()["max_abs_tracking_error"]) < 1e-3
    assert [v[0] for v in verdicts] == [False, True], verdicts


# --- The default design meets the targets ----------------------------------------


@pytest.fixture(scope="module")
def certificates():
    cfg = load_config()
    out = {}
    for p in (1, 2):
        c = replace(cfg, **{"controller.p": p})
        out[p] = cert.certificate_for(c, design_for(c), linearize=True)
    return out


@pytest.mark.parametrize("p", [1, 2])
def test_default_design_meets_the_continuous_targets(certificates, p):
    c = certificates[p]
    s = c["settings"]
    assert s["payload_max_kg"] == 2.5 and s["box_relative"] == cert.DEFAULT_BOX
    for j in c["joints"]:
        w = j["continuous"]["worst"]
        assert j["continuous"]["stable_everywhere"], j["name"]
        assert j["continuous"]["cases"] >= 7 * 17, j["continuous"]["cases"]
        assert w["phase_margin_deg"]["value"] >= 45.0, (j["name"], w)
        assert w["gain_margin_up_db"]["value"] >= 6.0, j["name"]
        assert w["gain_margin_down_db"]["value"] >= 6.0, j["name"]
        assert w["damping"]["value"] >= 0.35, j["name"]
        assert w["delay_margin_s"]["value"] >= 1e-3, j["name"]
    assert c["ok"], c["problems"]


@pytest.mark.parametrize("p", [1, 2])
def test_default_design_meets_the_sampled_targets(certificates, p):
    for j in certificates[p]["joints"]:
        rows = {(r["method"], r["delay_samples"]): r for r in j["sampled"]}
        # 1 kHz ZOH, no delay, the emulated continuous design: PM >= 45 deg.
        emu0 = rows[("emulated", 0)]["nominal"]
        assert emu0["stable_everywhere"]
        assert emu0["worst"]["phase_margin_deg"]["value"] >= 45.0, j["name"]
        # One sample of delay: the emulated design stays stable over the inertia.
        assert rows[("emulated", 1)]["nominal"]["stable_everywhere"], j["name"]
        # The discrete design: stable on the whole box, PM 30 / GM 4 nominal.
        disc = rows[("discrete", 1)]
        assert disc["box"]["stable_everywhere"], (j["name"], disc["box"]["unstable"])
        w = disc["nominal"]["worst"]
        assert w["phase_margin_deg"]["value"] >= 30.0, j["name"]
        assert w["gain_margin_up_db"]["value"] >= 4.0, j["name"]
        assert w["gain_margin_down_db"]["value"] >= 4.0, j["name"]


@pytest.mark.parametrize("p", [1, 2])
def test_linearized_loop_along_the_trajectory_is_stable(certificates, p):
    lin = certificates[p]["linearization"]
    assert not lin["right_half_plane"], lin
    assert lin["rightmost_eigenvalue"][0] < -10.0, lin
    assert lin["worst_damping"] >= 0.35, lin


def test_010_design_fails_its_certificate_and_names_the_case(motors):
    """The 0.1.0 design: joint 1 unstable on the arm at some corner, named."""
    cfg = replace(load_config(), **{"controller.preset": "paper-rotor-only"})
    c = cert.certificate_for(
        cfg, design_for(cfg, motors), motors, linearize=False, sampled=False
    )
    assert not c["ok"]
    j1 = c["joints"][0]["continuous"]
    assert not j1["stable_everywhere"] and j1["unstable"], j1
    assert any(
        p.startswith("joint1: unstable with arm inertia") and "%" in p
        for p in c["problems"]
    ), c["problems"]


def test_summary_lines_stay_a_few_lines_and_count_the_unstable_cases(
    certificates, motors
):
    """design/linearize text: a line per joint, one per failing joint, a verdict."""
    good = cert.summary_lines(certificates[1])
    assert good[-1] == "  verdict: meets every target", good[-1]
    assert not any(line.startswith("  !") for line in good), good
    assert len(good) == 2 + 6 + 2, good  # header, targets; joints; Drake, verdict
    cfg = replace(load_config(), **{"controller.preset": "paper-rotor-only"})
    c = cert.certificate_for(
        cfg, design_for(cfg, motors), motors, linearize=False, sampled=False
    )
    lines = cert.summary_lines(c)
    bad = [j for j in c["joints"] if not j["verdict"]["ok"]]
    problems = [line for line in lines if line.startswith("  ! ")]
    assert len(problems) == len(bad), problems  # one line per failing joint
    assert len(lines) == 2 + 6 + len(bad) + 1, lines
    for j, line in zip(bad, problems, strict=True):
        assert line.startswith(f"  ! {j['name']}: "), line
        n = len(j["continuous"]["unstable"])
        if n:
            cases = j["continuous"]["cases"]
            assert f"unstable in {n} of {cases} cases" in line, line
    assert lines[-1].startswith("  verdict: misses its targets on joint1"), lines[-1]


def test_p2_with_010_poles_is_refused_unless_overridden(motors):
    cfg = replace(
        load_config(), **{"controller.preset": "paper-rotor-only", "controller.p": 2}
    )
    with pytest.raises(
        DesignError,
        match=r"joint1 is unstable on the arm "
        r"\(eigenvalue [0-9.]+[+-][0-9.]+j 1/s",
    ):
        design_for(cfg, motors)
    ok = replace(cfg, **{"controller.allow_unstable": True})
    d = design_for(ok, motors)
    # The refusal's eigenvalue is the SISO loop's on the arm's inertia range.
    lo, hi = arm_ranges(ok, motors)[0]
    worst = -np.inf
    for a in np.linspace(lo, hi, 9):
        A, B, C = cert.continuous_loop(d[0], d[0].motor, a)
        worst = max(worst, float(np.max(np.linalg.eigvals(A + B @ C).real)))
    assert worst > 0, worst


def test_default_paper_scenario_error_and_limits(motors, default_run):
    res = default_run
    err = np.max(np.abs(res.tracking_error), axis=0)
    assert np.all(err <= 3e-5), err
    assert np.all(np.max(np.abs(res.voltage), axis=0) <= motors.column("voltage_limit"))
    assert np.all(np.max(np.abs(res.current), axis=0) <= motors.column("current_limit"))


def test_design_inertia_is_rotor_plus_arm_mean(motors):
    """The default design's inertia = G^2 Jm + the mean M_jj along the trajectory."""
    from drake_ff.robots import make_plant
    from drake_ff.systems.trajectory import trajectory_values

    cfg = load_config()
    design = design_for(cfg, motors)
    plant = make_plant(motors, kind="bare")
    ctx = plant.CreateDefaultContext()
    t = np.linspace(0.0, cfg.simulation.duration, 201)
    q = trajectory_values(t, cfg.trajectory.amplitude, cfg.trajectory.period)[0]
    mean = np.zeros(6)
    for qk in q:
        plant.SetPositions(ctx, qk)
        mean += np.diag(plant.CalcMassMatrix(ctx)) / len(q)
    for j, d in enumerate(design):
        want = motors[j].reflected_inertia + mean[j]
        assert d.design_inertia == pytest.approx(want, rel=1e-12), d.name
        assert d.motor == motors[j], "motor stays the simulated one"
    # The rotors-only plant has no arm: the same poles on G^2 Jm.
    from drake_ff.studies.paper import without_arm

    nl = design_for(without_arm(cfg), motors)
    for j, d in enumerate(nl):
        assert d.design_inertia == pytest.approx(motors[j].reflected_inertia)
        np.testing.assert_allclose(d.outer_poles, design[j].outer_poles)
