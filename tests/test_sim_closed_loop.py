"""Tests of drake_ff.sim.closed_loop: what must hold of the paper's closed loop.

The references here are computed independently of the Drake diagram: the
linear error dynamics from the design's outer poles (no-load scenario), a
scipy ``solve_ivp`` integration of the whole arm + motors + compensator with
the toolbox's dynamics, and the motor equations checked sample by sample.

Physics checks that would catch a wrongly wired diagram: over the paper
scenario the electrical energy delivered equals the resistive and viscous
losses plus the change of kinetic, potential and magnetic energy to 1e-4
relative; the load torque equals the one the motor equations imply; 10x
tighter accuracy moves results by less than their reported precision.
The held start: every controller with state starts at theta_d(0) (not 0)
in balance, for any trajectory kind, a Drake PiecewisePolynomial included.
"""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.systems.framework import InputPortSelection, OutputPortSelection
from pydrake.systems.primitives import FirstOrderTaylorApproximation
from pydrake.trajectories import PiecewisePolynomial
from scipy.integrate import simpson, solve_ivp
from scipy.interpolate import CubicHermiteSpline
from scipy.optimize import linear_sum_assignment

from drake_ff import design as D
from drake_ff.config import (
    SYSTEM_KINDS,
    FeedforwardOnly,
    LoopSpec,
    MinimumJerk,
    Piecewise,
    load_config,
    replace,
)
from drake_ff.sim.closed_loop import (
    build_closed_loop,
    design_for,
    make_simulator,
    simulate,
)

#: The examples' start angles (first CSV row, first waypoint, move start).
CSV_START = [0.1, -0.2, 0.1, 0.0, 0.2, 0.0]

N = 6
#: The paper's reported tracking-error bound [rad] (Figs. 4-6).
PAPER_BOUND = 0.0014


def motor_columns(motors, *names):
    return [np.array(motors.column(n), dtype=float) for n in names]


@pytest.fixture(scope="module")
def paper_run(default_run):
    """The default configuration: the paper scenario, 2 s, RK3 at 1e-2, held."""
    return LoopSpec(), default_run


# --- a. the paper scenario ------------------------------------------------------


def test_paper_scenario_bounds(paper_run, motors):
    cfg, res = paper_run
    assert not res.partial, f"run stopped early: {res.info.get('stop_message')}"
    assert res.t[-1] == pytest.approx(cfg.simulation.duration), f"ends at {res.t[-1]}"
    err = np.max(np.abs(res.tracking_error), axis=0)
    assert np.all(err <= PAPER_BOUND), f"max |theta - theta_d| per joint: {err}"
    v_lim, i_lim, s_lim, G = motor_columns(
        motors, "voltage_limit", "current_limit", "speed_limit", "gear_ratio"
    )
    v = np.max(np.abs(res.voltage), axis=0)
    i = np.max(np.abs(res.current), axis=0)
    s = np.max(np.abs(res.qd * G), axis=0)
    assert np.all(v <= v_lim), f"max |voltage| {v} V vs limits {v_lim}"
    assert np.all(i <= i_lim), f"max |current| {i} A vs limits {i_lim}"
    assert np.all(s <= s_lim), f"max |motor speed| {s} rad/s vs limits {s_lim}"
    # The trajectory was followed: theta reaches 2a = 1 rad at t = 1 s.
    k = np.searchsorted(res.t, 1.0)
    np.testing.assert_allclose(res.q[k], 1.0, atol=1e-3, err_msg="q at t = 1 s")


# --- b. no-load: the loop is linear ---------------------------------------------


def error_reference(design, amplitude, period, t) -> np.ndarray:
    """The tracking error of the no-load loop, from the design's outer poles alone.

    With the plant equal to the nominal model and the feedforward its exact
    inverse, ``E = integral of e`` obeys ``P(d/dt) E = 0`` with ``P`` the outer
    characteristic polynomial (p = 1). At t = 0 the motor is at rest while
    ``theta_d'' = a w^2``, so ``[E, e, e', e''](0) = [0, 0, 0, -a w^2]``.
    Integrated in the time unit ``1/w0`` (``w0`` the poles' geometric mean) so
    that every coefficient and state component is of order one.

    Returns:
        e(t) [rad], shape (len(t), n_joints).
    """
    out = np.zeros((t.size, len(design)))
    for j, d in enumerate(design):
        P = D.real_poly(d.outer_poles)
        n = P.size - 1
        w0 = abs(P[-1]) ** (1.0 / n)
        c = P[1:] / w0 ** np.arange(1, n + 1)  # monic P in s / w0
        Ac = np.zeros((n, n))
        Ac[:-1, 1:] = np.eye(n - 1)
        Ac[-1, :] = -c[::-1]
        w = np.pi / period[j]
        y0 = np.zeros(n)
        y0[-1] = -amplitude[j] * w**2 / w0 ** (n - 1)
        scale = max(abs(y0[-1]), 1e-300)
        sol = solve_ivp(
            lambda _, y, Ac=Ac: Ac @ y,
            (0.0, t[-1] * w0),
            y0,
            method="DOP853",
            rtol=1e-12,
            atol=1e-15 * scale,
            t_eval=t * w0,
        )
        assert sol.status == 0, sol.message
        out[:, j] = sol.y[1] * w0  # e = dE/dt = w0 dE/dtau
    return out


NO_LOAD = {
    # (integrator, accuracy): allowed |e_sim - e_ref| / peak |e_ref|.
    "tight": (("runge_kutta5", 1e-8), 1e-4),
    "rk3_1e-3": (("runge_kutta3", 1e-3), 1e-2),
    "default": (
        (LoopSpec().simulation.integrator, LoopSpec().simulation.accuracy),
        1e-2,
    ),
}


@pytest.mark.parametrize("case", sorted(NO_LOAD))
def test_no_load_error_is_the_linear_response(case):
    (integrator, accuracy), tol = NO_LOAD[case]
    cfg = replace(
        LoopSpec(),
        scenario="no-load",
        **{"simulation.integrator": integrator, "simulation.accuracy": accuracy},
    )
    res = simulate(cfg)
    ref = error_reference(
        design_for(cfg), cfg.trajectory.amplitude, cfg.trajectory.period, res.t
    )
    peak = np.max(np.abs(ref), axis=0)
    # The initial mismatch gives peaks of 7e-6 to 3e-5 rad (outer poles at
    # 300 to 150 rad/s): a reference of the right size, not a trivially small one.
    assert np.all(peak > 1e-6), f"reference peaks {peak}"
    dev = np.max(np.abs(res.tracking_error - ref), axis=0) / peak
    assert np.all(dev <= tol), (
        f"{case}: |e_sim - e_ref| / peak per joint = {dev} (allowed {tol})"
    )


# --- c. integrator accuracy -----------------------------------------------------


def test_tighter_accuracy_changes_error_little(paper_run):
    cfg, res = paper_run
    tight = simulate(
        replace(cfg, **{"simulation.accuracy": cfg.simulation.accuracy / 10})
    )
    e1 = np.max(np.abs(res.tracking_error), axis=0)
    e2 = np.max(np.abs(tight.tracking_error), axis=0)
    change = np.abs(e1 - e2) / e2
    assert np.all(change < 0.01), f"relative change of max |e| per joint: {change}"


# --- d. independent integration -------------------------------------------------

IVP_DURATION = 0.5  # [s]; the toolbox's rne is C, but 2 s would take ~9 s.


def ivp_closed_loop(design, motors, toolbox, amplitude, period, duration):
    """The closed loop written out and integrated by scipy (not via Drake).

    State ``[q, qd, i, w]`` (6 each): arm ``(M(q) + G^2 Jm) qdd = G Km i -
    G^2 Bm qd - C(q, qd) qd - g(q)`` with M, C, g from the toolbox; motors
    ``L di/dt = u - R i - Kb G qd``; compensator (p = 1, b = 0)
    ``u = -K x + k0 (v_d + w - mu_z . e)``, ``w' = -mu_1 e_theta``. Held start:
    ``i = g(0) / (G Km)``, ``w = R i / k0``.
    """
    G, Jm, Bm, Km, Kb, R, L = motor_columns(
        motors,
        "gear_ratio",
        "rotor_inertia",
        "viscous_friction",
        "torque_constant",
        "back_emf_constant",
        "resistance",
        "inductance",
    )
    K = np.array([d.K for d in design])
    k0 = np.array([d.k0 for d in design])
    mu = np.array([d.mu for d in design])
    a1 = np.array([d.model.a1 for d in design])
    a2 = np.array([d.model.a2 for d in design])
    b = np.array([d.model.b for d in design])
    al2, al1, al0 = a2 + b * K[:, 2], a1 + b * K[:, 1], b * K[:, 0]
    a, w = np.asarray(amplitude, dtype=float), np.pi / np.asarray(period, dtype=float)
    rotor = np.diag(G**2 * Jm)

    def f(t, X):
        q, qd, i, ww = X[:6], X[6:12], X[12:18], X[18:]
        M = toolbox.inertia(q) + rotor
        h = toolbox.rne(q, qd, np.zeros(6))
        qdd = np.linalg.solve(M, G * Km * i - G**2 * Bm * qd - h)
        s, c = np.sin(w * t), np.cos(w * t)
        th, thd, thdd, jerk = a * (1 - c), a * w * s, a * w**2 * c, -a * w**3 * s
        e0, e1, e2 = q - th, qd - thd, qdd - thdd
        v_d = (jerk + al2 * thdd + al1 * thd + al0 * th) / (b * k0)
        u = -(K[:, 0] * q + K[:, 1] * qd + K[:, 2] * qdd) + k0 * (
            v_d + ww - mu[:, 1] * e0 - mu[:, 2] * e1 - mu[:, 3] * e2
        )
        return np.concatenate([qd, qdd, (u - R * i - Kb * G * qd) / L, -mu[:, 0] * e0])

    i0 = np.asarray(toolbox.gravload(np.zeros(6)), dtype=float) / (G * Km)
    X0 = np.concatenate([np.zeros(12), i0, R * i0 / k0])
    sol = solve_ivp(
        f,
        (0.0, duration),
        X0,
        method="DOP853",
        rtol=1e-10,
        atol=1e-12,
        dense_output=True,
    )
    assert sol.status == 0, sol.message
    return sol


def test_independent_integration_agrees(motors, default_design, puma_toolbox):
    cfg = replace(
        LoopSpec(),
        **{
            "simulation.duration": IVP_DURATION,
            "simulation.integrator": "runge_kutta5",
            "simulation.accuracy": 1e-9,
        },
    )
    res = simulate(cfg, design=default_design)
    sol = ivp_closed_loop(
        default_design,
        motors,
        puma_toolbox,
        cfg.trajectory.amplitude,
        cfg.trajectory.period,
        IVP_DURATION,
    )
    X = sol.sol(res.t).T
    dq = np.max(np.abs(X[:, :6] - res.q), axis=0)
    assert np.all(dq <= 1e-6), f"max |q_drake - q_scipy| per joint: {dq} rad"
    di = np.max(np.abs(X[:, 12:18] - res.current), axis=0)
    assert np.all(di <= 1e-4), f"max |i_drake - i_scipy| per joint: {di} A"
    # The comparison is sharper than the effect it checks: the tracking error.
    assert np.max(dq) < 1e-2 * np.max(np.abs(res.tracking_error)), "resolution"


# --- e. the logs satisfy the motor equations ------------------------------------


def test_logs_satisfy_motor_equations(paper_run, motors, puma_toolbox):
    _, res = paper_run
    G, Jm, Bm, Km = motor_columns(
        motors, "gear_ratio", "rotor_inertia", "viscous_friction", "torque_constant"
    )
    torque = G * Km * res.current
    rhs = G**2 * Jm * res.qdd + G**2 * Bm * res.qd + res.load_torque
    scale = np.max(np.abs(torque), axis=0)
    dev = np.max(np.abs(torque - rhs), axis=0) / scale
    assert np.all(dev <= 1e-9), f"G Km i vs G^2 Jm qdd + G^2 Bm qd + tau_l: {dev}"
    rows = range(0, res.t.size, 10)
    tau = np.array(
        [puma_toolbox.rne(res.q[k], res.qd[k], res.qdd[k]) for k in rows], dtype=float
    )
    tau_scale = np.max(np.abs(tau))
    dev_l = np.max(np.abs(tau - res.load_torque[list(rows)])) / tau_scale
    assert dev_l <= 1e-9, f"logged tau_l vs toolbox rne: {dev_l:.3g} relative"
    assert tau_scale > 40.0, f"joint-2 load should peak near 49 N m: {tau_scale}"


# --- f. linearization: the designed outer poles -----------------------------------


def state_blocks(loop, p):
    """Per joint, the indices of (q, qd, i, w...) in the diagram's state vector."""
    offsets, k = {}, 0
    for system in loop.diagram.GetSystems():
        offsets[system.get_name()] = k
        k += system.CreateDefaultContext().num_continuous_states()
    nq = loop.plant.num_positions()
    blocks = []
    for j in range(N):
        joint = loop.plant.GetJointByName(f"joint{j + 1}")
        q0, v0 = joint.position_start(), joint.velocity_start()
        plant = offsets[loop.plant.get_name()]
        idx = [plant + q0, plant + nq + v0, offsets[loop.motors.get_name()] + j]
        comp = offsets[loop.compensator.get_name()]
        idx += [comp + p * j + r for r in range(p)]
        blocks.append(idx)
    return blocks, k


def linearize_no_load(cfg, design):
    loop = build_closed_loop(cfg, design=design)
    ctx = loop.diagram.CreateDefaultContext()
    loop.set_initial_conditions(ctx)
    lin = FirstOrderTaylorApproximation(
        loop.diagram,
        ctx,
        input_port_index=InputPortSelection.kNoInput,
        output_port_index=OutputPortSelection.kNoOutput,
    )
    return loop, np.asarray(lin.A())


def zero_amplitude_no_load(p):
    return replace(
        LoopSpec(),
        scenario="no-load",
        **{"trajectory.amplitude": [0.0] * N, "design.p": p},
    )


@pytest.mark.parametrize("systems", SYSTEM_KINDS)
@pytest.mark.parametrize("p", (1, 2))
def test_linearization_has_the_outer_poles(motors, p, systems):
    """Distinct outer poles: A's eigenvalues are exactly them, 4 or 5 per joint.

    With ``systems = "leaf"`` Drake converts the pure-Python LeafSystems to
    AutoDiffXd (TemplateSystem) and linearizes them the same way.
    """
    cfg = replace(zero_amplitude_no_load(p), **{"simulation.systems": systems})
    rng = np.random.default_rng([42, p])
    outer = []
    for _ in range(N):
        base = rng.uniform(120.0, 300.0)
        pair = complex(-0.8 * base, 0.4 * base)
        outer.append(
            [pair, pair.conjugate()] + [-base * (1.2 + 0.3 * k) for k in range(p + 1)]
        )
    design = D.design_all(motors, p=p, outer_poles=outer)
    loop, A = linearize_no_load(cfg, design)
    kinds = {type(s).__name__.split("_")[0] for s in (loop.motors, loop.compensator)}
    leaf = {"DCMotorsLeaf", "RobustFeedforwardCompensatorLeaf"}
    assert (kinds == leaf) == (systems == "leaf"), f"{systems}: built {kinds}"
    assert A.shape == ((3 + p) * N, (3 + p) * N), f"A is {A.shape}"
    eigs = np.linalg.eigvals(A)
    wanted = np.concatenate([d.outer_poles for d in design])
    cost = np.abs(eigs[:, None] - wanted[None, :])
    rows, cols = linear_sum_assignment(cost)
    err = np.max(cost[rows, cols] / np.abs(wanted[cols]))
    assert err <= 1e-6, f"p={p}: eigenvalues off the outer poles by {err:.3g}"


@pytest.mark.parametrize("p", (1, 2))
def test_linearization_default_design_charpoly(motors, p):
    """Default (repeated) poles: each joint's block has the outer polynomial.

    A repeated pole's eigenvalues scatter by ~eps^(1/m); the characteristic
    polynomial of each joint's decoupled block is the well-conditioned check.
    """
    cfg = zero_amplitude_no_load(p)
    design = D.design_all(motors, p=p)
    loop, A = linearize_no_load(cfg, design)
    blocks, n = state_blocks(loop, p)
    assert n == A.shape[0] == (3 + p) * N, f"{n} states, A {A.shape}"
    for j, idx in enumerate(blocks):
        others = [k for k in range(n) if k not in idx]
        coupling = np.max(np.abs(A[np.ix_(idx, others)]))
        assert coupling == 0.0, f"joint {j + 1} coupled to others: {coupling}"
        err = D.scaled_mismatch(
            D.charpoly(A[np.ix_(idx, idx)]), D.real_poly(design[j].outer_poles)
        )
        assert err <= 1e-6, f"p={p}, joint {j + 1}: charpoly mismatch {err:.3g}"


# --- compiled and leaf systems ----------------------------------------------------

#: A tight accuracy and a common log grid, so that the two kinds' runs are
#: compared at the same times and differ by rounding, not by integration error.
TIGHT = {
    "simulation.integrator": "runge_kutta5",
    "simulation.accuracy": 1e-10,
    "simulation.log_period": 1e-3,
}


def both_kinds(cfg):
    """The run of ``cfg`` with the compiled and with the leaf systems."""
    return [simulate(replace(cfg, **{"simulation.systems": k})) for k in SYSTEM_KINDS]


def assert_same_run(compiled, leaf, what, bound=1e-9):
    assert compiled.t.shape == leaf.t.shape, f"{what}: {compiled.t.shape} samples"
    assert np.max(np.abs(compiled.t - leaf.t)) == 0.0, f"{what}: sample times"
    dq = np.max(np.abs(compiled.q - leaf.q))
    assert dq <= bound, f"{what}: leaf q differs from compiled by {dq:.3g} rad"
    dv = np.max(np.abs(compiled.voltage - leaf.voltage))
    assert dv <= 1e3 * bound, f"{what}: voltages differ by {dv:.3g} V"


@pytest.mark.parametrize(
    "controller", ("p2", "feedforward_only"), ids=("p2", "feedforward_only")
)
def test_leaf_systems_give_the_compiled_run(controller):
    """The paper scenario (arm, held start) both ways, 0.1 s at RK5 1e-10.

    (The p = 1 default runs both ways from the command line in
    test_commands.py; the whole 2 s in the slow test below.)
    """
    change = {"controller.p": 2} if controller == "p2" else {}
    cfg = replace(LoopSpec(), **TIGHT, **change, **{"simulation.duration": 0.1})
    if controller == "feedforward_only":
        cfg = replace(cfg, controller=FeedforwardOnly())
    compiled, leaf = both_kinds(cfg)
    assert leaf.info["systems"] == "leaf", leaf.info
    assert_same_run(compiled, leaf, controller)
    # The held start (both ways): at rest at q(0) = theta_d(0) = 0 with the
    # currents holding gravity, so qddot(0) = 0, the voltage is the holding
    # one R i(0) plus what eq. (32)'s theta_d''(0) = a w^2 adds through the
    # feedforward (al2 / b) and, with the mu loop, through -k0 mu_z3 e_th''.
    design = design_for(cfg)
    a = np.asarray(cfg.trajectory.amplitude)
    w = np.pi / np.asarray(cfg.trajectory.period)
    al2 = np.array([d.inner_coeffs[0] for d in design])
    b = np.array([d.model.b for d in design])
    expected = al2 / b * a * w**2
    if controller == "p2":
        R = np.array([d.motor.resistance for d in design])
        mu_z3 = np.array([d.mu_z[2] for d in design])
        k0 = np.array([d.k0 for d in design])
        expected = expected + R * compiled.current[0] + k0 * mu_z3 * a * w**2
    for kind, run in zip(SYSTEM_KINDS, (compiled, leaf), strict=True):
        assert np.max(np.abs(run.q[0] - run.q_desired[0])) == 0.0, f"{kind}: q(0)"
        np.testing.assert_allclose(
            run.voltage[0],
            expected,
            rtol=1e-9,
            err_msg=f"{controller}, {kind}: voltage at t = 0 (held start)",
        )


@pytest.mark.slow
def test_leaf_systems_give_the_compiled_paper_run():
    """The whole paper run (2 s, held start) both ways at RK5 1e-10."""
    compiled, leaf = both_kinds(replace(LoopSpec(), **TIGHT))
    assert compiled.t[-1] == pytest.approx(2.0), f"ends at {compiled.t[-1]}"
    assert_same_run(compiled, leaf, "paper, 2 s")


# --- g. cold start --------------------------------------------------------------


def test_cold_start_has_larger_joint2_error(paper_run):
    cfg, held = paper_run
    cold = simulate(replace(cfg, **{"simulation.initial_condition": "cold"}))
    e_held = np.max(np.abs(held.tracking_error[:, 1]))
    e_cold = np.max(np.abs(cold.tracking_error[:, 1]))
    assert e_cold > 2.0 * e_held, (
        f"joint-2 max error: cold {e_cold:.3g} vs held {e_held:.3g} rad"
    )
    # Cold: no current at t = 0, so nothing holds the 37 N m gravity load on
    # joint 2 until the loop builds the current up; held starts with it.
    assert cold.current[0, 1] == 0.0, f"cold initial current {cold.current[0, 1]}"
    assert held.current[0, 1] > 0.5, f"held initial current {held.current[0, 1]} A"


#: Max |theta - theta_d| per joint [rad] of drake_ff 0.1.0 (commit 16b2a8d,
#: before the loop specification), default integrator settings, the 0.1.0
#: default poles written out (outer poles of joint 1 at -300, joints 2-3 at
#: -200, joints 4-6 at -150 1/s, p = 1), measured with that version.
POLES_010 = [[-w] * 4 for w in (300.0, 200.0, 200.0, 150.0, 150.0, 150.0)]
ERRORS_010 = {
    "paper": [
        8.531701382724909e-05,
        7.186596319537324e-05,
        7.314936040488167e-05,
        3.585204047848711e-05,
        3.901176748168951e-05,
        2.8791631965154513e-05,
    ],
    "no-load": [
        7.028196992814193e-06,
        1.6032531284405045e-05,
        1.6032531284405045e-05,
        2.8602236892229596e-05,
        2.860223689222954e-05,
        2.8602236892229623e-05,
    ],
}
STEPS_010 = {"paper": 1743, "no-load": 1826}


@pytest.mark.parametrize("scenario", ["paper", "no-load"])
def test_the_paper_scenarios_are_unchanged_since_0_1(scenario):
    """The redesign changed no number: 1e-12 rad of 0.1.0's, same steps."""
    cfg = replace(
        load_config(),
        scenario=scenario,
        **{
            "controller.p": 1,
            "controller.outer_poles": POLES_010,
            "simulation.integrator": "runge_kutta3",
            "simulation.accuracy": 5e-3,
            "simulation.max_step": 0.002,
        },
    )
    res = simulate(cfg)
    got = np.array(res.summary()["max_abs_tracking_error"])
    diff = np.max(np.abs(got - ERRORS_010[scenario]))
    assert diff <= 1e-12, f"{scenario}: max error moved by {diff:.3g} rad"
    assert res.steps == STEPS_010[scenario], res.steps


# --- h. physics checks -----------------------------------------------------------


#: Relative tolerance of the energy balance (the issue's requirement).
ENERGY_RTOL = 1e-4


@pytest.fixture(scope="module")
def fine_run():
    """The paper scenario with RK5 at 1e-8 and samples every 1e-4 s (~3 s)."""
    cfg = replace(
        load_config(),
        **{
            "simulation.integrator": "runge_kutta5",
            "simulation.accuracy": 1e-8,
            "simulation.log_period": 1e-4,
        },
    )
    loop = build_closed_loop(cfg)
    return loop, simulate(cfg, loop=loop)


#: Times [s] at which the balance is checked: maximum speed (0.5 s), the far
#: end of the motion at rest (1 s), maximum speed back (1.5 s) and the end.
BALANCE_TIMES = (0.5, 1.0, 1.5, 2.0)


def _energy_terms(loop, res, t_end: float, rotor_factor: float = 1.0) -> dict:
    """Each term of the balance [J] over [0, t_end], by Simpson's rule.

    Args:
        rotor_factor: multiplies the reflected rotor inertia in the kinetic
            energy (1 = the physics; 2 = the wiring mistake of counting it
            twice, which the balance must catch).
    """
    m = loop.plant_motors
    R = np.array(m.column("resistance"))
    L = np.array(m.column("inductance"))
    damping = np.array([x.joint_damping for x in m])
    reflected = np.array([x.reflected_inertia for x in m])
    k_end = int(np.argmin(np.abs(res.t - t_end)))
    assert abs(res.t[k_end] - t_end) < 1e-9, f"no sample at t = {t_end}"
    sl = slice(0, k_end + 1)
    t, v, i, qd = res.t[sl], res.voltage[sl], res.current[sl], res.qd[sl]
    dt = np.diff(t)
    assert np.allclose(dt, dt[0], rtol=1e-6, atol=1e-12), "samples are not uniform"
    plant = loop.plant
    ctx = plant.CreateDefaultContext()

    def mechanical(k):
        plant.SetPositions(ctx, res.q[k])
        plant.SetVelocities(ctx, res.qd[k])
        M = plant.CalcMassMatrix(ctx) + (rotor_factor - 1.0) * np.diag(reflected)
        return 0.5 * res.qd[k] @ M @ res.qd[k], plant.CalcPotentialEnergy(ctx)

    ke0, pe0 = mechanical(0)
    ke1, pe1 = mechanical(k_end)
    return {
        "electrical_in": simpson(np.sum(v * i, axis=1), x=t),
        "resistive": simpson(np.sum(R * i**2, axis=1), x=t),
        "viscous": simpson(np.sum(damping * qd**2, axis=1), x=t),
        "kinetic": ke1 - ke0,
        "potential": pe1 - pe0,
        "magnetic": np.sum(0.5 * L * (i[-1] ** 2 - i[0] ** 2)),
    }


def _imbalance(e: dict) -> float:
    out = e["resistive"] + e["viscous"] + e["kinetic"] + e["potential"] + e["magnetic"]
    return abs(e["electrical_in"] - out) / abs(e["electrical_in"])


@pytest.mark.parametrize("t_end", BALANCE_TIMES)
def test_energy_balance_over_the_paper_scenario(fine_run, t_end):
    loop, res = fine_run
    assert not res.partial, "the fine run stopped early"
    assert res.t[-1] == pytest.approx(2.0), f"run ended at {res.t[-1]} s"
    e = _energy_terms(loop, res, t_end)
    rel = _imbalance(e)
    assert rel < ENERGY_RTOL, (
        f"energy balance over [0, {t_end}] s misses by {rel:.2e} relative "
        f"(allowed {ENERGY_RTOL:g}): {e}"
    )
    # The losses always matter; the stored energies matter mid-motion (at 2 s
    # the arm is back at rest at q = 0, where they return to zero).
    big = ("resistive", "viscous") + (("kinetic",) if t_end in (0.5, 1.5) else ())
    big += ("potential",) if t_end == 1.0 else ()
    for name in big:
        assert abs(e[name]) > 10 * ENERGY_RTOL * abs(e["electrical_in"]), (
            f"term {name} = {e[name]:.3e} J too small to test the balance: {e}"
        )


def test_energy_balance_catches_a_doubled_rotor_inertia(fine_run):
    """The check has teeth: counting G^2 Jm twice breaks it at full speed."""
    loop, res = fine_run
    rel = _imbalance(_energy_terms(loop, res, 0.5, rotor_factor=2.0))
    assert rel > 100 * ENERGY_RTOL, f"a doubled rotor inertia passes ({rel:.2e})"


def test_load_torque_equals_the_motor_equations(fine_run):
    loop, res = fine_run
    m = loop.plant_motors
    G = np.array(m.column("gear_ratio"))
    Km = np.array(m.column("torque_constant"))
    reflected = np.array([x.reflected_inertia for x in m])
    damping = np.array([x.joint_damping for x in m])
    implied = G * Km * res.current - reflected * res.qdd - damping * res.qd
    scale = np.max(np.abs(res.load_torque), axis=0)
    err = np.max(np.abs(res.load_torque - implied), axis=0)
    assert np.all(scale[:3] > 1.0), f"load torques too small to test: {scale}"
    assert np.all(err <= 1e-8 * np.maximum(scale, 1.0)), (
        f"bare-arm inverse dynamics and G Km i - G^2 Jm qdd - G^2 Bm qd differ by "
        f"{err} N m (scale {scale})"
    )


def test_tighter_accuracy_changes_results_below_their_reported_precision(
    default_run,
):
    """The summaries report the tracking error to 3 significant digits (%.3e).

    10x tighter accuracy must move each joint's max tracking error by less
    than 0.5 % (the reported 3-digit figure changes by at most a few units
    of its last digit), and the angle trajectory by less than 2e-6 rad, the
    integration tolerance of the angles (below 10 % of the smallest joint's
    max tracking error, about 3e-5 rad).
    """
    base = load_config()
    tight = replace(base, **{"simulation.accuracy": base.simulation.accuracy / 10})
    r1, r2 = default_run, simulate(tight)
    e1 = np.array(r1.summary()["max_abs_tracking_error"])
    e2 = np.array(r2.summary()["max_abs_tracking_error"])
    rel = np.abs(e1 - e2) / e2
    assert np.all(rel < 5e-3), f"max tracking error moves by {rel} relative"
    # r1's steps are up to 4 ms long: interpolating it linearly would err by
    # about h^2 q'' / 8 = 1e-5 rad by itself, so it is interpolated with its
    # own velocities (cubic Hermite, error about h^4 q'''' / 384).
    _, i1 = np.unique(r1.t, return_index=True)
    q1 = np.column_stack(
        [
            CubicHermiteSpline(r1.t[i1], r1.q[i1, j], r1.qd[i1, j])(r2.t)
            for j in range(6)
        ]
    )
    dq = np.max(np.abs(q1 - r2.q), axis=0)
    assert np.all(dq < 2e-6), f"trajectory moves by {dq} rad (errors {e2} rad)"
    assert np.all(dq < 0.1 * e2), f"trajectory moves by {dq} rad vs errors {e2}"


# --- i. the held start at theta_d(0), any trajectory ------------------------------


@pytest.mark.parametrize(
    "controller",
    [
        "!RobustFeedforward {}",
        "!RobustFeedforward {p: 2}",
        "!FeedforwardOnly {}",
        "!ComputedTorque {}",
    ],
)
def test_every_controller_with_state_starts_held_at_theta_d0(motors, controller):
    """v(0) = R i(0) facing a desired motion at rest at theta_d(0) != 0.

    The move starts at t = 0.2 s, so at t = 0 the desired velocity,
    acceleration and jerk are 0 and no feedforward adds to the holding
    voltage.
    """
    from drake_ff.config import config_from_data
    from drake_ff.loader import parse_yaml

    cfg = config_from_data(
        parse_yaml(
            f"trajectory: !MinimumJerk {{start: {CSV_START}, start_time: 0.2}}\n"
            f"controller: {controller}\n"
        )
    )
    loop = build_closed_loop(cfg)
    sim = make_simulator(loop, cfg)
    ctx = sim.get_context()
    v = loop.controller.GetOutputPort("voltage").Eval(
        loop.controller.GetMyContextFromRoot(ctx)
    )
    i = loop.motors.GetOutputPort("current").Eval(loop.motors.GetMyContextFromRoot(ctx))
    q = loop.plant.GetPositions(loop.plant.GetMyContextFromRoot(ctx))
    np.testing.assert_allclose(q, CSV_START, atol=1e-15)
    R = np.array(motors.column("resistance"))
    if controller == "!FeedforwardOnly {}":
        # No integrator: it cannot hold gravity; its voltage is the law's.
        assert np.max(np.abs(v - R * i)) > 1e-3
    else:
        np.testing.assert_allclose(v, R * i, atol=1e-9, err_msg=controller)


def test_a_drake_polynomial_through_the_python_api(motors):
    t = [0.0, 0.5, 1.0]
    q = np.array([[0.1] * 6, [0.3] * 6, [0.2] * 6]).T
    pp = PiecewisePolynomial.CubicWithContinuousSecondDerivatives(
        t, q, np.zeros(6), np.zeros(6)
    )
    cfg = replace(
        load_config(), trajectory=Piecewise(pp), **{"simulation.duration": 0.6}
    )
    res = simulate(cfg)
    np.testing.assert_allclose(res.q[0], 0.1, atol=1e-12)
    np.testing.assert_allclose(res.q_desired[-1], pp.value(0.6).ravel(), atol=1e-12)
    assert np.max(np.abs(res.tracking_error)) < 1.4e-3


def test_the_leaf_compensator_gets_the_same_held_start(motors):
    """The Python API's controller= keeps the contract: v(0) = R i(0) too."""
    from drake_ff.sim.factories import design_for
    from drake_ff.systems import RobustFeedforwardCompensatorLeaf

    cfg = replace(
        load_config(),
        trajectory=MinimumJerk(start=CSV_START, start_time=0.2),
        **{"simulation.duration": 0.3},
    )
    design = design_for(cfg)
    with np.errstate(invalid="ignore"):
        leaf = simulate(cfg, controller=RobustFeedforwardCompensatorLeaf(design))
    fast = simulate(cfg)
    R = np.array(motors.column("resistance"))
    np.testing.assert_allclose(leaf.voltage[0], R * leaf.current[0], atol=1e-9)
    np.testing.assert_allclose(leaf.q[0], CSV_START, atol=1e-15)
    diff = np.max(np.abs(np.interp(fast.t, leaf.t, leaf.q[:, 1]) - fast.q[:, 1]))
    assert diff < 1e-7, f"leaf and compiled differ by {diff:.3g} rad on joint 2"


def test_fixed_explicit_steps_outside_the_electrical_mode_are_named(caplog):
    """RK3 at fixed 0.5 ms steps on the realistic servo: fine on the warm
    motor (wrist mode about -3880 1/s, h |lambda| = 1.94), but at the box
    corner R +40 %, L -20 % the wrist's mode (about -5230 1/s) is beyond
    RK3's real-axis bound 2.5127 (|1 + z + z^2/2 + z^3/6| = 1 there): the
    warning names the joint, the mode and the largest step, and the run at
    0.5 ms takes 0.25 ms steps instead and tracks (it used to blow up and be
    blamed on the loop)."""
    import logging
    from pathlib import Path

    from drake_ff.config import load_config, replace
    from drake_ff.sim.closed_loop import (
        EXPLICIT_REAL_BOUND,
        explicit_step_problem,
        fastest_electrical_modes,
    )

    b = EXPLICIT_REAL_BOUND["runge_kutta3"]
    assert abs(1 - b + b**2 / 2 - b**3 / 6) == pytest.approx(1.0, abs=1e-12)
    root = Path(__file__).resolve().parents[1]
    cfg = load_config(root / "examples" / "realistic.yaml")
    warm = build_closed_loop(cfg)
    lam = fastest_electrical_modes(warm.plant_motors)
    # The warm wrist: R/L = 1.3 x 3000 1/s, the back-emf coupling adding little.
    assert lam[3:] == pytest.approx(3900.0, rel=0.01)
    assert explicit_step_problem("runge_kutta3", 5e-4, False, warm.plant_motors) is None
    corner = replace(
        cfg,
        **{
            "deviations.mismatch.resistance_scale": 1.4,
            "deviations.mismatch.inductance_scale": 0.8,
            "simulation.duration": 0.3,
        },
    )
    loop = build_closed_loop(corner)
    text = explicit_step_problem("runge_kutta3", 5e-4, False, loop.plant_motors)
    lam = fastest_electrical_modes(loop.plant_motors)
    assert text is not None and "joint" in text and f"{lam.max():.4g}" in text
    assert f"{b / lam.max():.3g}" in text
    assert explicit_step_problem("runge_kutta3", 5e-4, True, loop.plant_motors) is None
    assert explicit_step_problem("radau3", 5e-4, False, loop.plant_motors) is None
    # The run does not blow up: it divides the step until RK3 can follow the
    # mode (0.5 ms / 2 = 0.25 ms here) and says so; it then tracks as the
    # same run configured at 0.25 ms does, bit for bit.
    with caplog.at_level(logging.WARNING, logger="drake_ff"):
        run = simulate(corner, loop=loop)
    messages = [r.getMessage() for r in caplog.records]
    assert any(
        "stability region" in m and "takes steps of 0.00025 s instead" in m
        for m in messages
    ), messages
    assert np.abs(run.tracking_error).max() < 1.4e-3
    ok = simulate(replace(corner, **{"simulation.max_step": 2.5e-4}))
    assert np.array_equal(ok.q, run.q), "the divided step is the 0.25 ms run"
