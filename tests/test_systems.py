"""Tests of drake_ff.systems: ports, equations at fixed inputs, scalar conversion.

Expected values are written out here from the motor file and the paper's
equations, not taken from the modules under test.
"""

from __future__ import annotations

import numpy as np
import pytest
import yaml
from pydrake.autodiffutils import (
    AutoDiffXd,
    ExtractGradient,
    ExtractValue,
    InitializeAutoDiff,
)

from drake_ff.design import design_all
from drake_ff.robots.puma560.paths import MOTOR_FILE, model_file
from drake_ff.robots.puma560.plant import make_plant
from drake_ff.systems import (
    DCMotors,
    DCMotorsReference,
    LoadTorque,
    RobustFeedforwardCompensator,
    RobustFeedforwardCompensatorReference,
    TrajectoryGenerator,
)

N = 6
SEED = 2026


@pytest.fixture(scope="module")
def motor_file():
    """The motor file's joints as plain dicts, read without drake_ff.robots.motors."""
    with open(model_file(MOTOR_FILE)) as f:
        return yaml.safe_load(f)["joints"]


def column(motor_file, key) -> np.ndarray:
    return np.array([float(j[key]) for j in motor_file])


@pytest.fixture(scope="module")
def bare_plant():
    return make_plant(kind="bare")


# The controller designs the compensator tests run on: (p, b per joint).
DESIGN_CASES = {
    "p1": (1, None),
    "p1_b": (1, [[-20.0]] * N),
    "p2": (2, None),
    "p2_b": (2, [[-30.0, -200.0]] * N),
}


@pytest.fixture(scope="module")
def designs(motors):
    return {
        name: design_all(motors, p=p, b_coeffs=b)
        for name, (p, b) in DESIGN_CASES.items()
    }


def ports(system):
    ins = {
        system.get_input_port(i).get_name(): system.get_input_port(i).size()
        for i in range(system.num_input_ports())
    }
    outs = {
        system.get_output_port(i).get_name(): system.get_output_port(i).size()
        for i in range(system.num_output_ports())
    }
    return ins, outs


# --- ports ----------------------------------------------------------------------


def test_ports(motors, designs, bare_plant):
    motor_ports = (
        {"voltage": N, "joint_velocity": N},
        {"joint_torque": N, "current": N},
    )
    comp_ports = (
        {"measured_state": 3 * N, "desired_state": 3 * N, "desired_jerk": N},
        {"voltage": N},
    )
    cases = {
        "DCMotors": (DCMotors(motors), motor_ports, N),
        "DCMotorsReference": (DCMotorsReference(motors), motor_ports, N),
        "TrajectoryGenerator": (
            TrajectoryGenerator(np.full(N, 0.5), np.ones(N)),
            ({}, {"desired_state": 3 * N, "desired_jerk": N}),
            0,
        ),
        "LoadTorque": (
            LoadTorque(bare_plant),
            ({"state": 2 * N, "acceleration": N}, {"load_torque": N}),
            0,
        ),
    }
    for name, d in designs.items():
        cases[f"Compensator[{name}]"] = (
            RobustFeedforwardCompensator(d),
            comp_ports,
            d.p * N,
        )
        cases[f"CompensatorReference[{name}]"] = (
            RobustFeedforwardCompensatorReference(d),
            comp_ports,
            d.p * N,
        )
    for name, (system, expected, n_states) in cases.items():
        assert ports(system) == expected, f"{name}: ports {ports(system)}"
        ctx = system.CreateDefaultContext()
        assert ctx.num_continuous_states() == n_states, (
            f"{name}: {ctx.num_continuous_states()} states, expected {n_states}"
        )


# --- DC motors ------------------------------------------------------------------

VOLTAGE = np.array([10.0, -5.0, 3.0, 2.0, -1.0, 0.5])  # [V]
QDOT = np.array([0.5, -1.0, 1.5, 2.0, -2.0, 3.0])  # [rad/s]
CURRENT = np.array([1.0, 2.0, -0.5, 0.1, 0.2, -0.3])  # [A]


@pytest.mark.parametrize("reference", (False, True), ids=("fast", "reference"))
def test_dc_motors_equations(motors, motor_file, reference):
    system = DCMotorsReference(motors) if reference else DCMotors(motors)
    ctx = system.CreateDefaultContext()
    system.GetInputPort("voltage").FixValue(ctx, VOLTAGE)
    system.GetInputPort("joint_velocity").FixValue(ctx, QDOT)
    if reference:
        ctx.SetContinuousState(CURRENT)
    else:
        system.set_current(ctx, CURRENT)
    R, L = column(motor_file, "resistance"), column(motor_file, "inductance")
    Kb, Km = (
        column(motor_file, "back_emf_constant"),
        column(motor_file, "torque_constant"),
    )
    G = column(motor_file, "gear_ratio")
    # L di/dt = v - R i - Kb G qdot, torque G Km i (|G| convention).
    didt = (VOLTAGE - R * CURRENT - Kb * G * QDOT) / L
    got = system.EvalTimeDerivatives(ctx).CopyToVector()
    np.testing.assert_allclose(got, didt, rtol=1e-13, err_msg="di/dt")
    # Joint 1 by hand: (10 - 1.6 * 1 - 0.228 * 62.6111 * 0.5) / 4e-3 [A/s].
    assert abs(got[0] - (10 - 1.6 - 0.228 * 62.6111 * 0.5) / 4e-3) < 1e-9, got[0]
    torque = system.GetOutputPort("joint_torque").Eval(ctx)
    np.testing.assert_allclose(torque, G * Km * CURRENT, rtol=1e-14, err_msg="torque")
    np.testing.assert_allclose(
        system.GetOutputPort("current").Eval(ctx), CURRENT, rtol=0, err_msg="current"
    )
    # No direct feedthrough: the torque depends on the current (state) only.
    for inp in ("voltage", "joint_velocity"):
        for out in ("joint_torque", "current"):
            i = system.GetInputPort(inp).get_index()
            o = system.GetOutputPort(out).get_index()
            assert not system.HasDirectFeedthrough(i, o), f"{inp} -> {out} feedthrough"


# --- trajectory -----------------------------------------------------------------

AMPLITUDE = np.array([0.5, -0.3, 1.0, 0.2, 0.0, 0.7])  # [rad]
PERIOD = np.array([1.0, 2.0, 0.5, 1.5, 1.0, 3.0])  # [s]
TIMES = (0.0, 0.1, 0.37, 0.5, 1.0, 1.73, 2.5)  # [s]


def eq32(t):
    """Eq. (32) and its derivatives, written out: (theta, th', th'', th''')."""
    a, w = AMPLITUDE, np.pi / PERIOD
    return (
        a * (1 - np.cos(w * t)),
        a * w * np.sin(w * t),
        a * w**2 * np.cos(w * t),
        -a * w**3 * np.sin(w * t),
    )


def test_trajectory_generator_eq32():
    system = TrajectoryGenerator(AMPLITUDE, PERIOD)
    ctx = system.CreateDefaultContext()
    for t in TIMES:
        ctx.SetTime(t)
        th, thd, thdd, jerk = eq32(t)
        state = system.GetOutputPort("desired_state").Eval(ctx)
        np.testing.assert_allclose(
            state,
            np.concatenate([th, thd, thdd]),
            rtol=1e-12,
            atol=1e-12,
            err_msg=f"desired_state at t = {t}",
        )
        np.testing.assert_allclose(
            system.GetOutputPort("desired_jerk").Eval(ctx),
            jerk,
            rtol=1e-12,
            atol=1e-12,
            err_msg=f"desired_jerk at t = {t}",
        )
    # At T the joint is at 2a with zero speed: a check of the sign of cos.
    ctx.SetTime(1.5)
    np.testing.assert_allclose(
        system.GetOutputPort("desired_state").Eval(ctx)[3],
        2 * AMPLITUDE[3],
        rtol=1e-12,
        err_msg="joint 4 at t = T",
    )


# --- compensator ----------------------------------------------------------------


def random_compensator_inputs(rng, p):
    x = rng.normal(size=3 * N) * np.repeat([0.5, 2.0, 20.0], N)
    xd = x + rng.normal(size=3 * N) * np.repeat([1e-3, 1e-2, 1e-1], N)
    jerk = rng.normal(size=N) * 30.0
    w = rng.normal(size=p * N) * 0.1
    return x, xd, jerk, w


def hand_law(design, x, xd, jerk, w):
    """The per-joint law of Fig. 1 / eqs. (3), (26), (28) and the mu loop.

    u = -K x + k0 (v_d + w - mu_z . e), e = x - x_d,
    v_d = (th_d''' + al2 th_d'' + al1 th_d' + al0 th_d) / (b k0),
    p = 1: w' = b1 w - mu_y1 e_th;
    p = 2: state (w, w'), w'' = b1 w' + b2 w - mu_y1 e_th - mu_y2 e_th'.
    """
    p = design.p
    u, dw = np.zeros(N), np.zeros(p * N)
    for j, d in enumerate(design):
        a1, a2, b = d.model.a1, d.model.a2, d.model.b
        K1, K2, K3 = d.K
        al2, al1, al0 = a2 + b * K3, a1 + b * K2, b * K1
        xj = x[[j, N + j, 2 * N + j]]
        xdj = xd[[j, N + j, 2 * N + j]]
        e = xj - xdj
        v_d = (jerk[j] + al2 * xdj[2] + al1 * xdj[1] + al0 * xdj[0]) / (b * d.k0)
        mu = d.mu
        if p == 1:
            ww = w[j]
            u[j] = -(K1 * xj[0] + K2 * xj[1] + K3 * xj[2]) + d.k0 * (
                v_d + ww - (mu[1] * e[0] + mu[2] * e[1] + mu[3] * e[2])
            )
            dw[j] = d.b_coeffs[0] * ww - mu[0] * e[0]
        else:
            ww, wd = w[2 * j], w[2 * j + 1]
            u[j] = -(K1 * xj[0] + K2 * xj[1] + K3 * xj[2]) + d.k0 * (
                v_d + ww - (mu[2] * e[0] + mu[3] * e[1] + mu[4] * e[2])
            )
            dw[2 * j] = wd
            dw[2 * j + 1] = (
                d.b_coeffs[0] * wd + d.b_coeffs[1] * ww - mu[0] * e[0] - mu[1] * e[1]
            )
    return u, dw


def eval_compensator(system, x, xd, jerk, w):
    ctx = system.CreateDefaultContext()
    system.GetInputPort("measured_state").FixValue(ctx, x)
    system.GetInputPort("desired_state").FixValue(ctx, xd)
    system.GetInputPort("desired_jerk").FixValue(ctx, jerk)
    ctx.SetContinuousState(w)
    return (
        system.GetOutputPort("voltage").Eval(ctx).copy(),
        system.EvalTimeDerivatives(ctx).CopyToVector(),
    )


def close(a, b) -> float:
    """Largest difference relative to the larger vector's largest entry."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))


@pytest.mark.parametrize("case", DESIGN_CASES)
def test_compensator_matches_hand_law(designs, case):
    d = designs[case]
    rng = np.random.default_rng([SEED, list(DESIGN_CASES).index(case)])
    fast = RobustFeedforwardCompensator(d)
    ref = RobustFeedforwardCompensatorReference(d)
    for k in range(5):
        x, xd, jerk, w = random_compensator_inputs(rng, d.p)
        u_hand, dw_hand = hand_law(d, x, xd, jerk, w)
        u_fast, dw_fast = eval_compensator(fast, x, xd, jerk, w)
        u_ref, dw_ref = eval_compensator(ref, x, xd, jerk, w)
        assert close(u_fast, u_hand) <= 1e-12, f"{case} #{k}: u {u_fast} vs {u_hand}"
        assert close(dw_fast, dw_hand) <= 1e-12, f"{case} #{k}: w' {dw_fast}"
        assert close(u_fast, u_ref) <= 1e-12, f"{case} #{k}: fast vs reference u"
        assert close(dw_fast, dw_ref) <= 1e-12, f"{case} #{k}: fast vs reference w'"


def test_compensator_feedforward_only(designs):
    """feedback=False: v' = 0, so u = -K x + k0 v_d (the Fig. 1 feedforward)."""
    d = designs["p1"]
    x, xd, jerk, _ = random_compensator_inputs(np.random.default_rng(SEED), 1)
    system = RobustFeedforwardCompensator(d, feedback=False)
    ctx = system.CreateDefaultContext()
    inputs = {"measured_state": x, "desired_state": xd, "desired_jerk": jerk}
    for name, value in inputs.items():
        system.GetInputPort(name).FixValue(ctx, value)
    ctx.SetContinuousState(np.full(ctx.num_continuous_states(), 7.0))
    u_expected = np.zeros(N)
    for j, dj in enumerate(d):
        a1, a2, b = dj.model.a1, dj.model.a2, dj.model.b
        K1, K2, K3 = dj.K
        xdj, xj = xd[[j, N + j, 2 * N + j]], x[[j, N + j, 2 * N + j]]
        v_d = (
            jerk[j] + (a2 + b * K3) * xdj[2] + (a1 + b * K2) * xdj[1] + b * K1 * xdj[0]
        ) / (b * dj.k0)
        u_expected[j] = -(K1 * xj[0] + K2 * xj[1] + K3 * xj[2]) + dj.k0 * v_d
    u = system.GetOutputPort("voltage").Eval(ctx)
    assert close(u, u_expected) <= 1e-12, f"feedforward-only u {u} vs {u_expected}"


def test_dc_motors_reference_matches_fast(motors):
    rng = np.random.default_rng(SEED)
    fast, ref = DCMotors(motors), DCMotorsReference(motors)
    for k in range(5):
        v, qd, i = rng.normal(size=N) * 20, rng.normal(size=N) * 2, rng.normal(size=N)
        vals = []
        for system in (fast, ref):
            ctx = system.CreateDefaultContext()
            system.GetInputPort("voltage").FixValue(ctx, v)
            system.GetInputPort("joint_velocity").FixValue(ctx, qd)
            ctx.SetContinuousState(i)
            vals.append(
                (
                    system.EvalTimeDerivatives(ctx).CopyToVector(),
                    system.GetOutputPort("joint_torque").Eval(ctx).copy(),
                )
            )
        assert close(vals[0][0], vals[1][0]) <= 1e-12, f"#{k}: di/dt fast vs ref"
        assert close(vals[0][1], vals[1][1]) <= 1e-12, f"#{k}: torque fast vs ref"


# --- load torque ----------------------------------------------------------------


def test_load_torque_matches_toolbox(bare_plant, puma_toolbox):
    system = LoadTorque(bare_plant)
    ctx = system.CreateDefaultContext()
    rng = np.random.default_rng(SEED)
    lo = np.asarray(bare_plant.GetPositionLowerLimits())
    hi = np.asarray(bare_plant.GetPositionUpperLimits())
    worst = 0.0
    for _ in range(30):
        q, qd, qdd = rng.uniform(lo, hi), rng.uniform(-3, 3, N), rng.uniform(-10, 10, N)
        system.GetInputPort("state").FixValue(ctx, np.concatenate([q, qd]))
        system.GetInputPort("acceleration").FixValue(ctx, qdd)
        tau = system.GetOutputPort("load_torque").Eval(ctx)
        ref = np.asarray(puma_toolbox.rne(q, qd, qdd), dtype=float)
        worst = max(worst, close(tau, ref))
    assert worst <= 1e-9, f"LoadTorque vs toolbox rne: {worst:.3g} relative"
    # Holding torque at q = 0 (about 37.5 N m on joint 2) as a sanity anchor.
    system.GetInputPort("state").FixValue(ctx, np.zeros(2 * N))
    system.GetInputPort("acceleration").FixValue(ctx, np.zeros(N))
    tau0 = system.GetOutputPort("load_torque").Eval(ctx)
    assert 37.0 < tau0[1] < 38.0, f"joint-2 gravity load at q = 0: {tau0[1]} N m"


# --- AutoDiffXd conversion --------------------------------------------------------


def ad(x):
    return np.array([AutoDiffXd(float(v)) for v in np.ravel(x)])


def evaluate(system, inputs, state, t=0.0, autodiff=False):
    """All outputs (and derivatives) with fixed inputs, as float arrays."""
    ctx = system.CreateDefaultContext()
    ctx.SetTime(AutoDiffXd(t) if autodiff else t)
    for name, value in inputs.items():
        system.GetInputPort(name).FixValue(ctx, ad(value) if autodiff else value)
    if state is not None:
        ctx.SetContinuousState(ad(state) if autodiff else state)
    out = [
        system.get_output_port(i).Eval(ctx) for i in range(system.num_output_ports())
    ]
    if ctx.num_continuous_states():
        out.append(system.EvalTimeDerivatives(ctx).CopyToVector())
    if autodiff:
        out = [ExtractValue(np.asarray(o)).ravel() for o in out]
    return [np.asarray(o, dtype=float).ravel() for o in out]


def test_every_system_converts_to_autodiff(motors, designs, bare_plant):
    rng = np.random.default_rng(SEED)
    x, xd, jerk, w1 = random_compensator_inputs(rng, 1)
    _, _, _, w2 = random_compensator_inputs(rng, 2)
    comp_in = {"measured_state": x, "desired_state": xd, "desired_jerk": jerk}
    motor_in = {"voltage": VOLTAGE, "joint_velocity": QDOT}
    q = rng.uniform(-1, 1, N)
    cases = {
        "DCMotors": (DCMotors(motors), motor_in, CURRENT),
        "DCMotorsReference": (DCMotorsReference(motors), motor_in, CURRENT),
        "TrajectoryGenerator": (TrajectoryGenerator(AMPLITUDE, PERIOD), {}, None),
        "LoadTorque": (
            LoadTorque(bare_plant),
            {"state": np.concatenate([q, QDOT]), "acceleration": 3 * QDOT},
            None,
        ),
    }
    for name in ("p1", "p2_b"):
        w = w1 if designs[name].p == 1 else w2
        cases[f"Compensator[{name}]"] = (
            RobustFeedforwardCompensator(designs[name]),
            comp_in,
            w,
        )
        cases[f"CompensatorReference[{name}]"] = (
            RobustFeedforwardCompensatorReference(designs[name]),
            comp_in,
            w,
        )
    for name, (system, inputs, state) in cases.items():
        converted = system.ToAutoDiffXd()
        assert ports(converted) == ports(system), f"{name}: ports changed"
        plain = evaluate(system, inputs, state, t=0.37)
        auto = evaluate(converted, inputs, state, t=0.37, autodiff=True)
        assert len(plain) == len(auto), name
        for k, (a, b) in enumerate(zip(auto, plain, strict=True)):
            assert close(a, b) <= 1e-12, f"{name}: value {k} differs under AutoDiffXd"


def test_autodiff_gradient_of_motors(motors, motor_file):
    """The AutoDiff motors carry the right partial: d(di/dt)/dv = 1/L."""
    system = DCMotors(motors).ToAutoDiffXd()
    ctx = system.CreateDefaultContext()
    system.GetInputPort("voltage").FixValue(ctx, InitializeAutoDiff(VOLTAGE).ravel())
    system.GetInputPort("joint_velocity").FixValue(ctx, ad(QDOT))
    ctx.SetContinuousState(ad(CURRENT))
    grad = ExtractGradient(system.EvalTimeDerivatives(ctx).CopyToVector())
    np.testing.assert_allclose(
        grad,
        np.diag(1.0 / column(motor_file, "inductance")),
        rtol=1e-14,
        err_msg="d(di/dt)/dv",
    )
