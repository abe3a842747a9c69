"""Tests of the real-servo studies (drake_ff.studies.servo)."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from drake_ff.design import design_all
from drake_ff.studies.servo import sampled_margins


def test_discrete_design_keeps_margin_where_emulation_loses_it(motors):
    """Joint 1 at 1 kHz with one sample of delay (0.1.0 poles, rotors only).

    Emulating the continuous design keeps about 6 degrees of phase margin
    and 0.8 dB of gain margin; the design made for the sampled, delayed plant
    keeps about 48 degrees and 10.6 dB. At 500 Hz the emulated loop is
    unstable and the discrete design is not.
    """

    rows = {
        (r["sample_rate_hz"], r["method"]): r
        for r in sampled_margins(
            _first(design_all(motors, outer_poles=POLES_010)), delays=(1,)
        )
    }
    emu, disc = rows[(1000.0, "emulated")], rows[(1000.0, "discrete")]
    assert emu["stable"] and emu["phase_margin_deg"] < 10.0
    assert emu["upper_gain_margin_db"] < 2.0
    assert disc["stable"] and disc["phase_margin_deg"] > 40.0
    assert disc["upper_gain_margin_db"] > 8.0
    assert not rows[(500.0, "emulated")]["stable"]
    assert rows[(500.0, "discrete")]["stable"]


def _first(design):
    from drake_ff.design import Design

    return Design(joints=[design[0]])


def test_sampled_baseline_applies_the_previous_sample(default_design):
    """PD at 1 kHz, delay 1: the voltage on [t_k, t_k+1) is PD(y(t_{k-1}))."""
    from drake_ff.systems.baselines import PDVoltageController, pd_gains
    from drake_ff.systems.sampled_servo import SampledController

    sys.path.insert(0, str(Path(__file__).parent))
    from test_systems_discrete_compensator import _drive

    kp, kd = pd_gains(default_design)
    h, n = 1e-3, len(default_design)
    for delay in (0, 1):
        ctrl = SampledController(PDVoltageController(kp, kd), h, delay=delay)
        ys, applied = _drive(ctrl, n, h, 30, np.random.default_rng(3))
        e = ys[:, 3 * n : 4 * n] - ys[:, :n]
        ed = ys[:, 4 * n : 5 * n] - ys[:, n : 2 * n]
        pd = kp * e + kd * ed
        want = pd if delay == 0 else np.vstack([np.zeros((1, n)), pd[:-1]])
        assert np.allclose(applied, want, rtol=1e-12, atol=1e-12)


#: The 0.1.0 default outer poles, spelled out so the divergence tests keep an
#: unstable case whatever the default design becomes.
POLES_010 = [[-300.0] * 4, [-200.0] * 4, [-200.0] * 4] + [[-150.0] * 4] * 3


def test_run_case_flags_a_run_that_leaves_the_current_envelope():
    """0.1.0 poles sampled at 300 Hz: flagged by the guard, not only by |q|."""
    from drake_ff.config import LoopSpec, replace
    from drake_ff.studies.robustness import run_case

    cfg = replace(
        LoopSpec(),
        **{"design.outer_poles": POLES_010, "robustness.sample_rate": 300.0},
    )
    r = run_case(cfg)
    assert r.diverged and not r.meets_bound
    assert any("left the envelope" in note for note in r.notes), r.notes


def test_servo_run_flags_voltage_divergence():
    """Emulated 0.1.0 poles at 300 Hz, one sample of delay, no clip: stopped."""
    from drake_ff.config import LoopSpec, replace
    from drake_ff.studies.servo import REALISTIC, run_servo_case

    cfg = replace(LoopSpec(), **{"design.outer_poles": POLES_010})
    opts = REALISTIC.replace(
        sample_rate=300.0,
        method="emulated",
        sampled_outer_poles=(),
        voltage_saturation=False,
        encoder=False,
        friction=False,
    )
    r = run_servo_case(cfg, opts)
    assert r.diverged
    assert any("left the envelope" in note for note in r.notes), r.notes


def test_compare_realistic_budget_command(tmp_path):
    """compare --scenario realistic --study budget: every controller, the table.

    With the ideal servo's peak voltage below the limit, the "only voltage
    limit" row must equal the ideal servo's (the clip never acts).
    """
    import json

    from drake_ff.cli import main

    cfg = tmp_path / "short.yaml"
    cfg.write_text("simulation:\n  duration: 0.1\n")
    out = tmp_path / "cmp"
    code = main(
        [
            "-q",
            "compare",
            "--config",
            str(cfg),
            "--out",
            str(out),
            "--scenario",
            "realistic",
            "--study",
            "budget",
        ]
    )
    assert code == 0
    data = json.loads((out / "comparison.json").read_text())
    assert data["scenario"] == "realistic"
    assert [e["name"] for e in data["controllers"]] == [
        "robust_feedforward",
        "feedforward_only",
        "computed_torque",
        "pd_voltage",
    ]
    budget = json.loads((out / "servo_budget.json").read_text())
    table = (out / "budget.md").read_text()
    assert table.count("\n") == 2 + 1 + 2 * len(budget["effects"]) + 2
    ideal = budget["ideal_servo"]
    alone = {e["name"]: e["alone"] for e in budget["effects"]}
    if max(ideal["max_abs_voltage_v"]) < 60.0:
        assert (
            alone["saturation"]["max_error_per_joint_rad"]
            == (ideal["max_error_per_joint_rad"])
        )


def test_realistic_yaml_is_the_realistic_options():
    """examples/realistic.yaml, --scenario realistic and REALISTIC: one spec."""
    import argparse

    from drake_ff.commands._common import config_from_args
    from drake_ff.config import LoopSpec, load_config
    from drake_ff.studies.servo import REALISTIC, servo_spec

    root = Path(__file__).resolve().parent.parent
    from_file = load_config(root / "examples" / "realistic.yaml")
    assert from_file == servo_spec(LoopSpec(), REALISTIC)
    args = argparse.Namespace(config=None, scenario="realistic")
    assert config_from_args(args) == from_file


def test_servo_sections_refuse_what_they_cannot_apply():
    from drake_ff.config import LoopSpec, replace
    from drake_ff.errors import ConfigError

    for changes, match in (
        ({"deviations.sensing.encoder": True}, "sampling.rate = 0"),
        ({"deviations.friction.feedforward": True}, "sampling.rate"),
        ({"deviations.sampling.delay": 1}, "delay = 1 with rate = 0"),
        ({"deviations.sampling.rate": 1e3, "deviations.sampling.delay": 2}, "delay"),
        (
            {"deviations.sampling.rate": 1e3, "deviations.sampling.method": "z"},
            "method",
        ),
        ({"deviations.friction.shape": "smooth"}, "shape"),
        (
            {
                "deviations.sampling.rate": 1e3,
                "deviations.sampling.outer_poles": {"joint1": [-300.0] * 4},
            },
            r"outer_poles set with method = 'emulated'",
        ),
        (
            {
                "deviations.sampling.rate": 1e3,
                "deviations.sampling.method": "discrete",
                "deviations.sampling.outer_poles": {"joint1": [-300, -300, 5, -60]},
            },
            r"outer_poles\.joint1 = \[-300, -300, 5, -60\]; allowed: .*negative",
        ),
    ):
        with pytest.raises(ConfigError, match=match):
            replace(LoopSpec(), **changes)


def test_sampled_poles_name_a_joint_and_count_p_plus_3():
    from drake_ff.config import LoopSpec
    from drake_ff.errors import ConfigError
    from drake_ff.sim.closed_loop import design_for
    from drake_ff.systems.discrete_law import with_sampled_poles

    design = design_for(LoopSpec())
    names = [jd.name for jd in design]
    with pytest.raises(ConfigError, match=r"names wrist; allowed: " + names[0]):
        with_sampled_poles(design, {"wrist": [-1.0] * 4})
    with pytest.raises(ConfigError, match=r"has 3 poles; allowed: p \+ 3 = 4"):
        with_sampled_poles(design, {names[0]: [-1.0] * 3})
    moved = with_sampled_poles(design, {names[0]: [-280, -280, [-60, 5], [-60, -5]]})
    assert np.allclose(moved[0].outer_poles, [-280, -280, -60 + 5j, -60 - 5j])
    assert moved[0].K is design[0].K and moved[1] is design[1]
    assert with_sampled_poles(design, None) is design


def test_continuous_variant_p2_anti_windup_on_every_state():
    """The continuous compensator at a 36 V limit, p = 2: 0.1.0 gave 0.58 rad.

    Back-calculation now corrects both states of each chain (eigenvalues of
    the saturated chain at -1/T_t); joint 2 still saturates (it needs about
    39 V of back-emf at the trajectory's peak speed), so the error is the
    lag while clipped, and it stays below 0.1 rad.
    """
    from drake_ff.config import LoopSpec, replace
    from drake_ff.studies.robustness import run_case

    cfg = replace(
        LoopSpec(),
        **{
            "controller.p": 2,
            "deviations.saturation.enabled": True,
            "deviations.saturation.limit_scale": 0.6,
        },
    )
    r = run_case(cfg)
    assert not r.diverged
    assert r.max_error <= 0.1
    assert max(r.summary["max_abs_voltage"]) <= 36.0 + 1e-9


def test_realistic_scenario_meets_the_paper_bound_with_the_default_design():
    """Issue 12's realistic servo, default design, seed 0 (5 seeds: README).

    1 kHz, one sample of delay, 1000-line encoder + observer, 1 count of
    noise, 60 V clip, sourced friction + feedforward, R +30 %, Km -5 %: max
    |theta - theta_d| <= 0.0014 rad on every joint over the whole run, the
    voltages within the motor file's limits, and the ideal run of the same
    design within 1e-4 rad.
    """
    from drake_ff.config import LoopSpec
    from drake_ff.robots import load_motors
    from drake_ff.sim.closed_loop import simulate
    from drake_ff.studies.servo import REALISTIC, run_servo_case

    cfg = LoopSpec()
    r = run_servo_case(cfg, REALISTIC)
    assert not r.diverged, r.notes
    assert max(r.summary["max_abs_tracking_error"]) <= 0.0014
    vlim = np.array(load_motors().column("voltage_limit"))
    assert np.all(np.array(r.summary["max_abs_voltage"]) <= vlim + 1e-9)
    ideal = simulate(cfg).summary()
    assert max(ideal["max_abs_tracking_error"]) <= 1e-4


def test_estimator_certificate_puts_the_observer_in_the_sampled_loop():
    """README "Real servo": with the realistic servo's observer in the sampled
    loop the certificate's box is not stable everywhere, and joint 1's
    nominal phase margin (1 kHz, one sample, discrete design) drops from
    42.0 deg on the exact state to 15.6 deg with the model observer at
    300 rad/s and 3.1 deg with the kinematic one at 1000 rad/s."""
    from drake_ff.config import load_config, replace
    from drake_ff.sim.certificate import certificate_for
    from drake_ff.sim.closed_loop import design_for
    from drake_ff.studies.servo import estimator_certificate

    root = Path(__file__).resolve().parents[1]
    cfg = load_config(root / "examples" / "realistic.yaml")

    def joint1(cert):
        row = next(
            r
            for r in cert["joints"][0]["sampled"]
            if r["method"] == "discrete" and r["delay_samples"] == 1
        )
        pm = row["nominal"]["worst"]["phase_margin_deg"]["value"]
        return row["box"]["stable_everywhere"], pm

    # The certificate checked before a realistic run certifies the law that
    # runs: joint 1's discrete law at the servo's own poles [-200, -200,
    # -25, -25].
    own = certificate_for(cfg, design_for(cfg), linearize=False)
    assert own["ok"] and joint1(own)[0]
    assert joint1(own)[1] == pytest.approx(46.7, abs=0.05)
    # The controller's poles on every joint (joint 1's sampled law at -400),
    # the model observer at 300 rad/s: the figures above.
    cfg = replace(
        cfg,
        **{
            "deviations.sampling.outer_poles": None,
            "deviations.sensing.observer_bandwidth": 300.0,
        },
    )
    exact = certificate_for(cfg, design_for(cfg), linearize=False)
    model = estimator_certificate(cfg)
    kin = estimator_certificate(
        replace(
            cfg,
            **{
                "deviations.sensing.estimator": "kinematic",
                "deviations.sensing.observer_bandwidth": 1000.0,
            },
        )
    )
    assert exact["settings"]["estimator"] == "exact"
    assert model["settings"]["estimator"] == "model"
    assert joint1(exact)[0] and joint1(exact)[1] == pytest.approx(42.0, abs=0.05)
    assert not joint1(model)[0] and joint1(model)[1] == pytest.approx(15.6, abs=0.05)
    assert not joint1(kin)[0] and joint1(kin)[1] == pytest.approx(3.1, abs=0.05)


def test_realistic_servo_keeps_every_current_within_its_limit():
    """README "Real servo" (the sampled law's feedforward corrected: the
    pipe's feedback on the feedback part only, discrete_compensator): with
    the servo's own sampled laws (joint 1 at [-200, -200, -25, -25]) and the
    model observer at 600 rad/s, five noise seeds keep every error within
    the paper's 0.0014 rad (1.24e-3 worst, joint 1), every voltage within
    60 V and every current within the motor file's limits (joint 1 3.84-3.93
    A of its assumed 4 A; over seeds 0-49 3.81-3.96 A). With the
    controller's poles on every joint the same servo tracks 4x better
    (3.1e-4 rad, seed 0) but joint 1 draws 4.58 A: the warm motor's
    feedforward shortfall caught up fast (module docstring of
    studies.servo)."""
    from drake_ff.config import LoopSpec
    from drake_ff.robots import load_motors
    from drake_ff.studies.servo import REALISTIC, run_servo_case, seed_study

    cfg = LoopSpec()
    ilim = np.array(load_motors().column("current_limit"))
    study = seed_study(cfg, REALISTIC)
    assert study["diverged"] == 0
    assert study["currents_within_limits"], study["worst_current_a"]
    assert study["voltages_within_limits"], study["worst_voltage_v"]
    worst_i = np.array(study["worst_current_a"])
    assert worst_i[0] <= 0.99 * ilim[0], worst_i
    assert study["worst_error_rad"] <= 1.3e-3, study["worst_error_per_joint_rad"]
    old = run_servo_case(cfg, REALISTIC.replace(sampled_outer_poles=()))
    assert old.summary["max_abs_current"][0] > 1.1 * ilim[0]
    assert old.max_error <= 3.5e-4


def _observer_loop_by_python_control(law, obs, motor, arm):
    """-K(z) P(z) at the plant input, built with python-control alone: the
    ZOH plant from control.c2d, the controller (law, observer, one sample of
    delay) as its own state space from the angle to the applied voltage."""
    import control

    from drake_ff.sim.certificate import joint_plant

    A, B, _ = joint_plant(motor, arm)
    plant = control.c2d(control.ss(A, B, [[1.0, 0.0, 0.0]], [[0.0]]), 1e-3, "zoh")
    # Controller state [w (p), r (1), z (4)], input q, output r (applied).
    p = law.p
    Dq, Dv, Da = law.D[0, 0], law.D[0, 1], law.D[0, 2]
    Bq, Bv, Ba = law.Bd[:, 0], law.Bd[:, 1], law.Bd[:, 2]
    oc, od = obs["C"], obs["D"][:, 0]
    n = p + 1 + 4
    Ak, Bk = np.zeros((n, n)), np.zeros((n, 1))
    # y = [q; oc z + od q]: the law's three inputs as rows on [state; q]
    Y = np.zeros((3, n + 1))
    Y[0, n] = 1.0
    Y[1:, p + 1 : n] = oc
    Y[1:, n] = od
    u = np.zeros(n + 1)
    u[:p] = law.C[0]
    u[p] = law.F[0, 0]
    u += np.array([Dq, Dv, Da]) @ Y
    w = np.hstack([law.Ad, np.zeros((p, n + 1 - p))])
    w += np.column_stack([Bq, Bv, Ba]) @ Y
    z = np.zeros((4, n + 1))
    z[:, p + 1 : n] = obs["A"]
    z[:, n] = obs["B"][:, 0]
    z[:, p] += obs["B"][:, 1]  # the observer integrates the applied r
    M = np.vstack([w, u, z])
    Ak, Bk = M[:, :n], M[:, n : n + 1]
    Ck = np.zeros((1, n))
    Ck[0, p] = 1.0
    ctrl = control.ss(Ak, Bk, Ck, [[0.0]], 1e-3)
    return -control.series(plant, ctrl)


def test_realistic_certificate_with_the_observer_in_the_loop():
    """README "Real servo": the realistic servo's sampled laws with its model
    observer (600 rad/s) in the loop: every joint box-stable, nominal PM >=
    30 deg and gain margins >= 4 dB (joint 1 43.1 deg / 8.3 dB up, joint 3
    the lowest phase margin, 42.0 deg). With joint 1's law at [-280, -280,
    -60, -60] and the observer at 300 rad/s (the scenario before) joint 1
    was box unstable at 16.1 deg / 2.9 dB. One joint's nominal figures at
    its design inertia agree with python-control's margins of the loop
    built without the certificate's code."""
    import control

    from drake_ff.config import load_config
    from drake_ff.design import Design
    from drake_ff.sim.certificate import LoopResponse, loop_figures, sampled_loop
    from drake_ff.sim.closed_loop import design_for
    from drake_ff.studies.servo import estimator_certificate
    from drake_ff.systems.discrete_law import discrete_law, with_sampled_poles
    from drake_ff.systems.encoder import model_observer_matrices

    root = Path(__file__).resolve().parents[1]
    cfg = load_config(root / "examples" / "realistic.yaml")
    cert = estimator_certificate(cfg)
    rows = {}
    for j in cert["joints"]:
        (row,) = [
            r
            for r in j["sampled"]
            if r["method"] == "discrete" and r["delay_samples"] == 1
        ]
        w = row["nominal"]["worst"]
        rows[j["name"]] = (
            row["box"]["stable_everywhere"],
            w["phase_margin_deg"]["value"],
            w["gain_margin_up_db"]["value"],
            w["gain_margin_down_db"]["value"],
        )
    names = list(rows)
    for name in names:
        stable, pm, up, down = rows[name]
        assert stable and pm >= 30.0 and up >= 4.0 and down >= 4.0, (name, rows)
    assert rows[names[0]][1] == pytest.approx(43.1, abs=0.05)
    assert rows[names[0]][2] == pytest.approx(8.3, abs=0.05)
    assert min(r[1] for r in rows.values()) == pytest.approx(42.0, abs=0.1)
    # One joint by python-control, at its design inertia.
    design = with_sampled_poles(design_for(cfg), cfg.deviations.sampling.outer_poles)
    jd = design[1]
    arm = jd.design_inertia - jd.motor.gear_ratio**2 * jd.motor.rotor_inertia
    law = discrete_law(Design(joints=[jd]), 1e-3, delay=1, method="discrete")
    bw = cfg.deviations.sensing.observer_bandwidth
    assert bw == 600.0
    obs = model_observer_matrices(jd.model, 1e-3, bw)
    mine = loop_figures(LoopResponse(*sampled_loop(law, jd.motor, arm, obs), 1e-3))
    gm, pm, *_ = control.stability_margins(
        _observer_loop_by_python_control(law, obs, jd.motor, arm), returnall=True
    )
    assert min(pm) == pytest.approx(mine["phase_margin_deg"], abs=0.05)
    up = 20 * np.log10(min(g for g in gm if g > 1.0))
    assert up == pytest.approx(mine["gain_margin_up_db"], abs=0.05)


def test_realistic_joint_1_law_against_python_control():
    """Joint 1's sampled law on the realistic servo (exact state, 1 kHz, one
    sample of delay): the certificate's nominal margins over the inertia grid
    (PM 46.7 deg, upper gain margin 18.2 dB: the issue's 30 deg / 4 dB hold)
    equal python-control's stability_margins of the loop built separately
    (studies.servo.sampled_loop_gain) at every grid inertia; box stable."""
    import control

    from drake_ff.config import load_config
    from drake_ff.design import Design
    from drake_ff.sim.certificate import Settings, certify_joint
    from drake_ff.sim.closed_loop import design_for, nominal_motors
    from drake_ff.sim.design_choice import arm_ranges
    from drake_ff.studies.servo import sampled_loop_gain
    from drake_ff.systems.discrete_law import discrete_law, with_sampled_poles

    root = Path(__file__).resolve().parents[1]
    cfg = load_config(root / "examples" / "realistic.yaml")
    design = with_sampled_poles(design_for(cfg), cfg.deviations.sampling.outer_poles)
    jd = design[0]
    assert np.allclose(jd.outer_poles, [-200, -200, -25, -25])
    s = Settings(methods=("discrete",), delays=(1,))
    rng = arm_ranges(cfg, nominal_motors(cfg), s.payload_max)[0]
    cert = certify_joint(jd, rng, s)
    row = cert["sampled"][0]
    assert row["box"]["stable_everywhere"]
    worst = row["nominal"]["worst"]
    pm = worst["phase_margin_deg"]["value"]
    gm = worst["gain_margin_up_db"]["value"]
    assert pm == pytest.approx(46.7, abs=0.05) and gm == pytest.approx(18.2, abs=0.05)
    law = discrete_law(Design(joints=[jd]), 1e-3, delay=1, method="discrete")
    pms, gms = [], []
    for a in cert["arm_inertia_grid"]:
        gm_c, pm_c, *_ = control.stability_margins(
            sampled_loop_gain(law, jd.motor, extra_inertia=a), returnall=True
        )
        pms.append(min(pm_c))
        gms.append(20 * np.log10(min(g for g in gm_c if g > 1.0)))
    assert min(pms) == pytest.approx(pm, abs=0.05)
    assert min(gms) == pytest.approx(gm, abs=0.05)
