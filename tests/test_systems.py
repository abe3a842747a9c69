"""Tests of drake_ff.systems: ports, equations at fixed inputs, scalar conversion.

Expected values are written out here from the motor file and the paper's
equations, not taken from the modules under test. The card's three systems
come in two kinds (compiled: Diagrams of C++ blocks; leaf: pure-Python
LeafSystems); every test of their behaviour runs on both, and the two are
compared with each other on random states.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml
from pydrake.autodiffutils import (
    AutoDiffXd,
    ExtractGradient,
    ExtractValue,
    InitializeAutoDiff,
)
from pydrake.systems.framework import DiagramBuilder

from drake_ff.config import (
    CsvFile,
    MinimumJerk,
    Waypoints,
    load_config,
    replace,
)
from drake_ff.design import design_all
from drake_ff.errors import ConfigError
from drake_ff.robots import make_plant, model_file
from drake_ff.sim.factories import make_trajectory
from drake_ff.systems import (
    DCMotors,
    DCMotorsLeaf,
    LoadTorque,
    RobustFeedforwardCompensator,
    RobustFeedforwardCompensatorLeaf,
    TrajectoryGenerator,
    TrajectoryGeneratorLeaf,
)
from drake_ff.systems.compensator import holding_state

MOTOR_FILE = "motors.yaml"

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
#: The examples' start angles (first CSV row, first waypoint, move start).
CSV_START = [0.1, -0.2, 0.1, 0.0, 0.2, 0.0]

N = 6
SEED = 2026

#: The two kinds of each card system: (motors, trajectory, compensator).
KINDS = {
    "compiled": (DCMotors, TrajectoryGenerator, RobustFeedforwardCompensator),
    "leaf": (DCMotorsLeaf, TrajectoryGeneratorLeaf, RobustFeedforwardCompensatorLeaf),
}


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


MOTOR_PORTS = ({"voltage": N, "joint_velocity": N}, {"joint_torque": N, "current": N})
TRAJECTORY_PORTS = ({}, {"desired_state": 3 * N, "desired_jerk": N})
COMPENSATOR_PORTS = (
    {"measured_state": 3 * N, "desired_state": 3 * N, "desired_jerk": N},
    {"voltage": N},
)


def card_systems(kind, motors, designs):
    """The card's systems of one kind, with their expected ports and states."""
    Motors, Trajectory, Compensator = KINDS[kind]
    cases = {
        "motors": (Motors(motors), MOTOR_PORTS, N),
        "trajectory": (
            Trajectory(np.full(N, 0.5), np.ones(N)),
            TRAJECTORY_PORTS,
            0,
        ),
    }
    for name, d in designs.items():
        cases[f"compensator[{name}]"] = (Compensator(d), COMPENSATOR_PORTS, d.p * N)
    return cases


#: One port test per card system: the motors, the generator and the
#: compensator of every design case.
CARD_SYSTEMS = ("motors", "trajectory", *(f"compensator[{c}]" for c in DESIGN_CASES))


@pytest.mark.parametrize("name", CARD_SYSTEMS)
@pytest.mark.parametrize("kind", KINDS)
def test_card_system_ports(motors, designs, kind, name):
    system, expected, n_states = card_systems(kind, motors, designs)[name]
    assert ports(system) == expected, f"{kind} {name}: ports {ports(system)}"
    ctx = system.CreateDefaultContext()
    assert ctx.num_continuous_states() == n_states, (
        f"{kind} {name}: {ctx.num_continuous_states()} states, expected {n_states}"
    )
    assert ctx.num_discrete_state_groups() == 0, f"{kind} {name}: discrete"


def test_both_kinds_have_the_same_ports_and_names(motors, designs):
    compiled = card_systems("compiled", motors, designs)
    leaf = card_systems("leaf", motors, designs)
    for name, (system, _, _) in compiled.items():
        other = leaf[name][0]
        assert ports(other) == ports(system), f"{name}: leaf {ports(other)}"
        assert other.get_name() == system.get_name(), f"{name}: system names"
        # The leaf kinds declare prerequisites_of_calc, so Drake sees the same
        # direct feedthrough (none for the motors' state outputs).
        assert feedthrough(other) == feedthrough(system), (
            f"{name}: feedthrough leaf {feedthrough(other)} vs {feedthrough(system)}"
        )
    assert feedthrough(compiled["compensator[p1]"][0]) == {
        (u, "voltage") for u in ("measured_state", "desired_state", "desired_jerk")
    }, "the compensator's voltage depends directly on its three inputs"


def feedthrough(system) -> set:
    """The (input, output) name pairs with direct feedthrough."""
    return {
        (system.get_input_port(i).get_name(), system.get_output_port(o).get_name())
        for i in range(system.num_input_ports())
        for o in range(system.num_output_ports())
        if system.HasDirectFeedthrough(i, o)
    }


def test_load_torque_ports(bare_plant):
    system = LoadTorque(bare_plant)
    expected = ({"state": 2 * N, "acceleration": N}, {"load_torque": N})
    assert ports(system) == expected, f"LoadTorque: ports {ports(system)}"
    assert system.CreateDefaultContext().num_continuous_states() == 0, "LoadTorque"


# --- DC motors ------------------------------------------------------------------

VOLTAGE = np.array([10.0, -5.0, 3.0, 2.0, -1.0, 0.5])  # [V]
QDOT = np.array([0.5, -1.0, 1.5, 2.0, -2.0, 3.0])  # [rad/s]
CURRENT = np.array([1.0, 2.0, -0.5, 0.1, 0.2, -0.3])  # [A]


@pytest.mark.parametrize("kind", KINDS)
def test_dc_motors_equations(motors, motor_file, kind):
    system = KINDS[kind][0](motors)
    ctx = system.CreateDefaultContext()
    system.GetInputPort("voltage").FixValue(ctx, VOLTAGE)
    system.GetInputPort("joint_velocity").FixValue(ctx, QDOT)
    system.set_current(ctx, CURRENT)
    np.testing.assert_array_equal(
        ctx.get_continuous_state_vector().CopyToVector(),
        CURRENT,
        err_msg=f"{kind}: set_current did not set the state",
    )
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


@pytest.mark.parametrize("kind", KINDS)
def test_trajectory_generator_eq32(kind):
    system = KINDS[kind][1](AMPLITUDE, PERIOD)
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
            err_msg=f"{kind}: desired_state at t = {t}",
        )
        np.testing.assert_allclose(
            system.GetOutputPort("desired_jerk").Eval(ctx),
            jerk,
            rtol=1e-12,
            atol=1e-12,
            err_msg=f"{kind}: desired_jerk at t = {t}",
        )
    # At T the joint is at 2a with zero speed: a check of the sign of cos.
    ctx.SetTime(1.5)
    np.testing.assert_allclose(
        system.GetOutputPort("desired_state").Eval(ctx)[3],
        2 * AMPLITUDE[3],
        rtol=1e-12,
        err_msg=f"{kind}: joint 4 at t = T",
    )


@pytest.mark.parametrize("kind", KINDS)
def test_trajectory_generator_refuses_bad_parameters(kind):
    Trajectory = KINDS[kind][1]
    with pytest.raises(ConfigError, match="trajectory.period has 5 entries"):
        Trajectory(AMPLITUDE, PERIOD[:5])
    with pytest.raises(ConfigError, match=r"trajectory.period = .*> 0"):
        Trajectory(AMPLITUDE, np.where(np.arange(N) == 2, -1.0, PERIOD))
    with pytest.raises(ConfigError, match="trajectory.amplitude"):
        Trajectory(np.full(N, np.nan), PERIOD)


def test_trajectory_leaf_matches_compiled():
    compiled = TrajectoryGenerator(AMPLITUDE, PERIOD)
    leaf = TrajectoryGeneratorLeaf(AMPLITUDE, PERIOD)
    contexts = [compiled.CreateDefaultContext(), leaf.CreateDefaultContext()]
    for t in np.random.default_rng(SEED).uniform(0.0, 4.0, 20):
        values = []
        for system, ctx in zip((compiled, leaf), contexts, strict=True):
            ctx.SetTime(t)
            values.append([system.get_output_port(k).Eval(ctx).copy() for k in (0, 1)])
        for k, port in enumerate(("desired_state", "desired_jerk")):
            assert close(values[1][k], values[0][k]) <= 1e-12, (
                f"{port} at t = {t}: leaf {values[1][k]} vs compiled {values[0][k]}"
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
    system.set_state(ctx, w)
    return (
        system.GetOutputPort("voltage").Eval(ctx).copy(),
        system.EvalTimeDerivatives(ctx).CopyToVector(),
    )


def close(a, b) -> float:
    """Largest difference relative to the larger vector's largest entry."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("case", DESIGN_CASES)
def test_compensator_matches_hand_law(designs, case, kind):
    d = designs[case]
    rng = np.random.default_rng([SEED, list(DESIGN_CASES).index(case)])
    system = KINDS[kind][2](d)
    for k in range(5):
        x, xd, jerk, w = random_compensator_inputs(rng, d.p)
        u_hand, dw_hand = hand_law(d, x, xd, jerk, w)
        u, dw = eval_compensator(system, x, xd, jerk, w)
        assert close(u, u_hand) <= 1e-12, f"{kind} {case} #{k}: u {u} vs {u_hand}"
        assert close(dw, dw_hand) <= 1e-12, f"{kind} {case} #{k}: w' {dw}"


@pytest.mark.parametrize("case", DESIGN_CASES)
def test_compensator_leaf_matches_compiled(designs, case):
    d = designs[case]
    rng = np.random.default_rng([SEED, 7, list(DESIGN_CASES).index(case)])
    compiled = RobustFeedforwardCompensator(d)
    leaf = RobustFeedforwardCompensatorLeaf(d)
    for k in range(10):
        x, xd, jerk, w = random_compensator_inputs(rng, d.p)
        u_c, dw_c = eval_compensator(compiled, x, xd, jerk, w)
        u_l, dw_l = eval_compensator(leaf, x, xd, jerk, w)
        assert close(u_l, u_c) <= 1e-12, f"{case} #{k}: leaf u {u_l} vs {u_c}"
        assert close(dw_l, dw_c) <= 1e-12, f"{case} #{k}: leaf w' {dw_l} vs {dw_c}"


@pytest.mark.parametrize("kind", KINDS)
def test_compensator_feedforward_only(designs, kind):
    """feedback=False: v' = 0, so u = -K x + k0 v_d (the Fig. 1 feedforward)."""
    d = designs["p1"]
    x, xd, jerk, _ = random_compensator_inputs(np.random.default_rng(SEED), 1)
    system = KINDS[kind][2](d, feedback=False)
    u, dw = eval_compensator(system, x, xd, jerk, np.full(N, 7.0))
    u_expected = np.zeros(N)
    for j, dj in enumerate(d):
        a1, a2, b = dj.model.a1, dj.model.a2, dj.model.b
        K1, K2, K3 = dj.K
        xdj, xj = xd[[j, N + j, 2 * N + j]], x[[j, N + j, 2 * N + j]]
        v_d = (
            jerk[j] + (a2 + b * K3) * xdj[2] + (a1 + b * K2) * xdj[1] + b * K1 * xdj[0]
        ) / (b * dj.k0)
        u_expected[j] = -(K1 * xj[0] + K2 * xj[1] + K3 * xj[2]) + dj.k0 * v_d
    assert close(u, u_expected) <= 1e-12, f"{kind}: feedforward-only u {u}"
    assert np.all(dw == 0.0), f"{kind}: the unused state moves: {dw}"


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("case", ("p1", "p2_b"))
def test_holding_state_outputs_the_holding_voltage(designs, case, kind):
    """At rest on theta_d = 0 the output is k0 w: holding_state inverts that."""
    d = designs[case]
    voltage = np.array([0.0, 12.5, -3.0, 0.4, 0.0, -0.1])  # [V]
    w = holding_state(d, voltage)
    u, dw = eval_compensator(
        KINDS[kind][2](d), np.zeros(3 * N), np.zeros(3 * N), np.zeros(N), w
    )
    assert close(u, voltage) <= 1e-14, f"{kind} {case}: u {u} vs {voltage}"
    # With b = 0 the states integrate the error (zero here), so the start is
    # an equilibrium; with b2 != 0 (p = 2) the last state moves as b2 w.
    k0 = np.array([j.k0 for j in d])
    expected = np.zeros(d.p * N)
    if d.p == 2:
        expected[1::2] = np.array([j.b_coeffs[1] for j in d]) * voltage / k0
    np.testing.assert_allclose(dw, expected, rtol=1e-13, err_msg=f"{kind} {case}")


@pytest.mark.parametrize("kind", KINDS)
def test_state_helpers_set_the_state_inside_a_diagram(motors, designs, kind):
    """set_current and set_state find their own context in a root context."""
    Motors, _, Compensator = KINDS[kind]
    d = designs["p2"]
    b = DiagramBuilder()
    m = b.AddSystem(Motors(motors))
    c = b.AddSystem(Compensator(d))
    b.Connect(c.GetOutputPort("voltage"), m.GetInputPort("voltage"))
    for port in ("measured_state", "desired_state", "desired_jerk"):
        b.ExportInput(c.GetInputPort(port), port)
    b.ExportInput(m.GetInputPort("joint_velocity"), "joint_velocity")
    diagram = b.Build()
    root = diagram.CreateDefaultContext()
    w = np.arange(2 * N) / 10.0
    m.set_current(root, CURRENT)
    c.set_state(root, w)
    np.testing.assert_array_equal(
        m.GetOutputPort("current").Eval(m.GetMyContextFromRoot(root)),
        CURRENT,
        err_msg=f"{kind}: current after set_current",
    )
    x = root.get_continuous_state_vector().CopyToVector()
    assert sorted(x.tolist()) == sorted(np.concatenate([CURRENT, w]).tolist()), (
        f"{kind}: root state {x}"
    )


def test_dc_motors_leaf_matches_compiled(motors):
    rng = np.random.default_rng(SEED)
    compiled, leaf = DCMotors(motors), DCMotorsLeaf(motors)
    for k in range(10):
        v, qd, i = rng.normal(size=N) * 20, rng.normal(size=N) * 2, rng.normal(size=N)
        vals = []
        for system in (compiled, leaf):
            ctx = system.CreateDefaultContext()
            system.GetInputPort("voltage").FixValue(ctx, v)
            system.GetInputPort("joint_velocity").FixValue(ctx, qd)
            system.set_current(ctx, i)
            vals.append(
                (
                    system.EvalTimeDerivatives(ctx).CopyToVector(),
                    system.GetOutputPort("joint_torque").Eval(ctx).copy(),
                )
            )
        assert close(vals[1][0], vals[0][0]) <= 1e-12, f"#{k}: di/dt leaf vs compiled"
        assert close(vals[1][1], vals[0][1]) <= 1e-12, f"#{k}: torque leaf vs compiled"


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
        "DCMotorsLeaf": (DCMotorsLeaf(motors), motor_in, CURRENT),
        "TrajectoryGenerator": (TrajectoryGenerator(AMPLITUDE, PERIOD), {}, None),
        "TrajectoryGeneratorLeaf": (
            TrajectoryGeneratorLeaf(AMPLITUDE, PERIOD),
            {},
            None,
        ),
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
        cases[f"CompensatorLeaf[{name}]"] = (
            RobustFeedforwardCompensatorLeaf(designs[name]),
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


@pytest.mark.parametrize("kind", KINDS)
def test_autodiff_gradient_of_motors(motors, motor_file, kind):
    """The AutoDiff motors carry the right partial: d(di/dt)/dv = 1/L."""
    system = KINDS[kind][0](motors).ToAutoDiffXd()
    ctx = system.CreateDefaultContext()
    system.GetInputPort("voltage").FixValue(ctx, InitializeAutoDiff(VOLTAGE).ravel())
    system.GetInputPort("joint_velocity").FixValue(ctx, ad(QDOT))
    ctx.SetContinuousState(ad(CURRENT))
    grad = ExtractGradient(system.EvalTimeDerivatives(ctx).CopyToVector())
    np.testing.assert_allclose(
        grad,
        np.diag(1.0 / column(motor_file, "inductance")),
        rtol=1e-14,
        err_msg=f"{kind}: d(di/dt)/dv",
    )


@pytest.mark.parametrize("kind", KINDS)
def test_autodiff_time_derivative_of_trajectory(kind):
    """Under AutoDiffXd with dt/dt = 1, d(desired_state)/dt is the next
    derivative of eq. (32): theta_d', theta_d'' and the jerk."""
    system = KINDS[kind][1](AMPLITUDE, PERIOD).ToAutoDiffXd()
    ctx = system.CreateDefaultContext()
    t = 0.37
    ctx.SetTime(AutoDiffXd(t, np.ones(1)))
    grad = ExtractGradient(system.GetOutputPort("desired_state").Eval(ctx)).ravel()
    _, thd, thdd, jerk = eq32(t)
    np.testing.assert_allclose(
        grad,
        np.concatenate([thd, thdd, jerk]),
        rtol=1e-12,
        atol=1e-12,
        err_msg=f"{kind}: d(desired_state)/dt",
    )


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("case", ("p1", "p2_b"))
def test_autodiff_gradient_of_compensator(designs, kind, case):
    """du_j/dx_j = -(K + k0 mu_z) (eqs. 3, 26) and du_j/dx_dj = k0 mu_z +
    alpha / b (eq. 28), both diagonal in the joints."""
    d = designs[case]
    system = KINDS[kind][2](d).ToAutoDiffXd()
    ctx = system.CreateDefaultContext()
    x, xd, jerk, w = random_compensator_inputs(np.random.default_rng(SEED), d.p)
    seeded = InitializeAutoDiff(np.concatenate([x, xd])).ravel()
    system.GetInputPort("measured_state").FixValue(ctx, seeded[: 3 * N])
    system.GetInputPort("desired_state").FixValue(ctx, seeded[3 * N :])
    system.GetInputPort("desired_jerk").FixValue(ctx, ad(jerk))
    ctx.SetContinuousState(ad(w))
    grad = ExtractGradient(system.GetOutputPort("voltage").Eval(ctx))
    expected = np.zeros((N, 6 * N))
    for j, dj in enumerate(d):
        a1, a2, b = dj.model.a1, dj.model.a2, dj.model.b
        K1, K2, K3 = dj.K
        alpha = (b * K1, a1 + b * K2, a2 + b * K3)
        for k, Kk in enumerate((K1, K2, K3)):
            expected[j, k * N + j] = -(Kk + dj.k0 * dj.mu_z[k])
            expected[j, 3 * N + k * N + j] = dj.k0 * dj.mu_z[k] + alpha[k] / b
    scale = np.max(np.abs(expected))
    np.testing.assert_allclose(
        grad, expected, rtol=1e-12, atol=1e-14 * scale, err_msg=f"{kind} {case}: du/dx"
    )


def _traj(cfg):
    return make_trajectory(cfg, 6)


def test_waypoint_spline_interpolates_and_its_jerk_is_continuous():
    times = [0.0, 0.7, 1.4, 2.0]
    q = np.array(
        [
            [0.0, -0.3, 0.2, 0.0, 0.0, 0.0],
            [0.4, 0.0, 0.5, 0.3, -0.4, 0.5],
            [0.8, 0.2, 0.3, 0.6, 0.2, 1.0],
            [0.5, 0.1, 0.0, 0.3, 0.0, 0.5],
        ]
    )
    cfg = replace(load_config(), trajectory=Waypoints(times, q.tolist()))
    traj = _traj(cfg)
    th, thd, thdd, _ = traj.values(times)
    np.testing.assert_allclose(th, q, atol=1e-12, err_msg="misses a waypoint")
    for k in (0, -1):
        assert np.max(np.abs(thd[k])) < 1e-12 and np.max(np.abs(thdd[k])) < 1e-9
    eps = 1e-7
    for tk in times[1:-1]:
        before = traj.values([tk - eps])[3]
        after = traj.values([tk + eps])[3]
        scale = np.max(np.abs(traj.values(np.linspace(0, 2, 201))[3]))
        jump = np.max(np.abs(after - before))
        # Continuous: the jump over 2e-7 s is the jerk's slope times 2e-7.
        assert jump < 1e-4 * scale, f"jerk jumps by {jump:.3g} at t = {tk}"
    # Held after the end: the last waypoint, at rest.
    late = traj.values([2.5])
    np.testing.assert_allclose(late[0][0], q[-1], atol=1e-12)
    assert np.max(np.abs(late[3])) == 0.0


def test_minimum_jerk_equals_its_closed_form():
    start = np.array([0.0, 0.2, -0.2, 0.0, 0.0, 0.0])
    goal = np.array([0.8, -0.3, 0.6, 1.0, -0.5, 1.2])
    T, t0 = 1.2, 0.3
    cfg = replace(load_config(), trajectory=MinimumJerk(list(start), list(goal), T, t0))
    t = np.array([0.0, 0.2, 0.45, 0.9, 1.3, 1.5, 1.9])
    th, thd, _, thddd = _traj(cfg).values(t)
    s = np.clip((t - t0) / T, 0, 1)[:, None]
    shape = 10 * s**3 - 15 * s**4 + 6 * s**5
    dshape = (30 * s**2 - 60 * s**3 + 30 * s**4) / T
    inside = ((t > t0) & (t < t0 + T))[:, None]
    jerk = np.where(inside, (60 - 360 * s + 360 * s**2) / T**3, 0.0)
    np.testing.assert_allclose(th, start + (goal - start) * shape, atol=1e-12)
    np.testing.assert_allclose(thd, (goal - start) * dshape, atol=1e-11)
    np.testing.assert_allclose(thddd, (goal - start) * jerk, atol=1e-8)


def test_csv_spline_passes_through_every_sample():
    cfg = replace(load_config(), trajectory=CsvFile(str(EXAMPLES / "trajectory.csv")))
    data = np.loadtxt(
        EXAMPLES / "trajectory.csv", delimiter=",", comments="#", skiprows=5
    )
    th = _traj(cfg).values(data[:, 0])[0]
    err = np.max(np.abs(th - data[:, 1:]))
    assert err < 1e-12, f"the spline misses a sample by {err:.3g} rad"
    assert data[0, 1:].tolist() == CSV_START
