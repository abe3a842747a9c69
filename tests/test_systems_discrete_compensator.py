"""Tests of the sampled compensator (drake_ff.systems.discrete_compensator).

The plant of the pole tests is written out here from the motor file's
parameters (state [theta, omega, i], joint side) and discretized with
scipy.linalg.expm, independently of the module's motor model and its
cont2discrete call.
"""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import Demultiplexer, TrajectorySource
from pydrake.trajectories import PiecewisePolynomial
from scipy.linalg import expm

from drake_ff.config import LoopSpec, replace
from drake_ff.design import Design, design_all, real_poly, scaled_mismatch
from drake_ff.errors import DesignError
from drake_ff.sim.closed_loop import (
    build_closed_loop,
    collect,
    design_for,
    make_simulator,
    simulate,
)
from drake_ff.systems.discrete_compensator import DiscreteCompensator
from drake_ff.systems.discrete_law import SampledLaw, discrete_law, step_law

N = 6
#: Wrist outer poles with a well-damped loop (the 0.1.0 default wrist loop
#: keeps 11.8 degrees of phase margin, so any sampling lag shows up 10x).
WRIST_POLES = [-3000.0, -100.0, -60.0, -60.0]


def _plant_zoh(motor, h):
    """(Phi, Gam, Cm) of one joint on its rotor: state [theta, omega, i]."""
    G = motor.gear_ratio
    J = G**2 * motor.rotor_inertia
    Bj = G**2 * motor.viscous_friction
    L = motor.inductance
    A = np.array(
        [
            [0.0, 1.0, 0.0],
            [0.0, -Bj / J, G * motor.torque_constant / J],
            [0.0, -motor.back_emf_constant * G / L, -motor.resistance / L],
        ]
    )
    B = np.array([[0.0], [0.0], [1.0 / L]])
    M = np.zeros((4, 4))
    M[:3, :3], M[:3, 3:] = A, B
    E = expm(M * h)
    Cm = np.vstack([np.eye(3)[:2], A[1]])  # measured [theta, omega, omega']
    return E[:3, :3], E[:3, 3:], Cm


def _sampled_closed_loop(law, motor, h):
    """The sampled loop of one joint on its rotor, zero desired trajectory."""
    Phi, Gam, Cm = _plant_zoh(motor, h)
    p, d = law.p, law.delay
    Dx = law.D[:, :3] @ Cm  # u_raw from the plant state
    Bx = law.Bd[:, :3] @ Cm
    C, F = law.C, law.F
    ns = 3 + p + d
    A = np.zeros((ns, ns))
    A[3 : 3 + p, :3] = Bx
    A[3 : 3 + p, 3 : 3 + p] = law.Ad
    if d:
        # xp+ = Phi xp + Gam r;  r+ = u_raw
        A[:3, :3] = Phi
        A[:3, ns - 1 :] = Gam
        A[ns - 1, :3] = Dx
        A[ns - 1, 3 : 3 + p] = C
        A[ns - 1, ns - 1] = F[0, 0]
    else:
        assert F[0, 0] == 0.0
        A[:3, :3] = Phi + Gam @ Dx
        A[:3, 3 : 3 + p] = Gam @ C
    return A


@pytest.mark.parametrize("p", [1, 2])
@pytest.mark.parametrize("delay", [0, 1])
@pytest.mark.parametrize("h", [1e-3, 2e-3])
def test_discrete_design_has_the_mapped_poles(motors, p, delay, h):
    """Characteristic polynomial of the sampled loop = prod(z - exp(s h))."""
    design = design_all(motors, p=p)
    for jd in design:
        law = discrete_law(Design(joints=[jd]), h, delay=delay, method="discrete")
        A = _sampled_closed_loop(law, jd.motor, h)
        s = list(jd.outer_poles) + ([min(jd.outer_poles.real)] if delay else [])
        want = real_poly(np.exp(np.asarray(s) * h))
        got = np.real(np.poly(A))
        assert scaled_mismatch(got, want) <= 1e-9, jd.name


def test_discrete_design_eigenvalues_distinct_poles(motors):
    """With distinct poles the eigenvalues themselves match to 1e-9 relative."""
    h = 1e-3
    outer = [[-150.0, -200.0, -260.0, -330.0]] * N
    design = design_all(motors, outer_poles=outer)
    for delay, extra in ((0, []), (1, [-420.0])):
        for jd in design:
            law = discrete_law(
                Design(joints=[jd]),
                h,
                delay=delay,
                method="discrete",
                delay_pole=extra[0] if extra else None,
            )
            eig = np.sort(np.linalg.eigvals(_sampled_closed_loop(law, jd.motor, h)))
            want = np.sort(np.exp(np.array(outer[0] + extra) * h))
            assert np.max(np.abs(eig - want) / np.abs(want)) <= 1e-9


def _drive(system, n, h, steps, rng):
    """Runs a compensator on smooth random inputs; returns (y_k, applied_k)."""
    times = np.linspace(0.0, (steps + 2) * h, 9)
    knots = (
        rng.standard_normal((7 * n, times.size))
        * np.repeat([1e-3, 1e-2, 1.0, 1e-3, 1e-2, 1.0, 10.0], n)[:, None]
    )
    traj = PiecewisePolynomial.CubicShapePreserving(times, knots, True)
    b = DiagramBuilder()
    src = b.AddSystem(TrajectorySource(traj))
    demux = b.AddSystem(Demultiplexer([3 * n, 3 * n, n]))
    comp = b.AddSystem(system)
    b.Connect(src.get_output_port(), demux.get_input_port())
    for k, name in enumerate(("measured_state", "desired_state", "desired_jerk")):
        b.Connect(demux.get_output_port(k), comp.GetInputPort(name))
    diagram = b.Build()
    sim = Simulator(diagram)
    ctx = sim.get_mutable_context()
    comp_ctx = comp.GetMyContextFromRoot(ctx)
    sim.Initialize()
    ys, applied = [], []
    for k in range(steps):
        sim.AdvanceTo((k + 0.5) * h)
        ys.append(traj.value(k * h).ravel())
        applied.append(comp.GetOutputPort("voltage").Eval(comp_ctx).copy())
    return np.array(ys), np.array(applied)


@pytest.mark.parametrize(
    "p, delay, method, friction",
    [
        (1, 0, "emulated", False),
        (2, 1, "emulated", False),
        (1, 1, "discrete", True),
        (2, 0, "discrete", False),
    ],
)
def test_drake_system_follows_the_difference_equations(
    motors, p, delay, method, friction
):
    """The C++-block system and step_law agree at every sample (saturating)."""
    h, steps = 1e-3, 60
    design = design_all(motors, p=p)
    n = len(design)
    fric = (np.linspace(5.0, 20.0, n), np.linspace(8.0, 3.0, n), 0.01)
    comp = DiscreteCompensator(
        design,
        h,
        delay=delay,
        method=method,
        voltage_limit=np.full(n, 3.0),
        friction=fric if friction else None,
    )
    law = comp.discrete_law()
    ys, applied = _drive(comp, n, h, steps, np.random.default_rng(7))
    w, r, a = np.zeros(p * n), np.zeros(n), np.zeros(n)
    clipped = 0
    for k in range(steps):
        w, r, a, v = step_law(law, w, r, a, ys[k], ys[k - 1] if k else None)
        scale = max(1.0, float(np.max(np.abs(v))))
        assert np.max(np.abs(applied[k] - v)) <= 1e-12 * scale, k
        clipped += int(np.any(np.abs(v) == 3.0))
    assert clipped > steps // 4  # the limit was active: the windup path ran


def test_bad_law_arguments_name_the_field(default_design):
    with pytest.raises(DesignError, match="period"):
        discrete_law(default_design, 0.0)
    with pytest.raises(DesignError, match="delay = 2"):
        discrete_law(default_design, 1e-3, delay=2)
    with pytest.raises(DesignError, match="method = 'tustin'"):
        discrete_law(default_design, 1e-3, method="tustin")
    with pytest.raises(DesignError, match="anti_windup_time_constant"):
        discrete_law(default_design, 1e-3, anti_windup_time_constant=0.0)


def _well_damped() -> LoopSpec:
    poles = [[-300.0] * 4, [-200.0] * 4, [-200.0] * 4] + [WRIST_POLES] * 3
    return replace(LoopSpec(), **{"design.outer_poles": poles})


def test_converges_to_the_continuous_compensator():
    """h = 1e-4 s, no delay, default design: within 1e-6 rad of continuous.

    (3.2e-7 rad measured; the 0.1.0 design's wrist, 11.8 degrees of phase
    margin, magnified the sampling lag to 4.3e-6.)
    """
    # The continuous reference at RK3 with 2 ms steps (q within 1e-7 rad of a
    # tight run; the default radau3 at 4 ms steps is within 1.2e-6 here).
    cfg = replace(
        LoopSpec(),
        **{"simulation.integrator": "runge_kutta3", "simulation.max_step": 0.002},
    )
    design = design_for(cfg)
    cont = simulate(cfg, design=design)
    disc = simulate(cfg, design=design, controller=DiscreteCompensator(design, 1e-4))
    assert not disc.partial
    for j in range(N):
        q = np.interp(cont.t, disc.t, disc.q[:, j])
        assert np.max(np.abs(q - cont.q[:, j])) <= 1e-6, j


def _run_windup(design, limit, anti_windup):
    """Max |error| [rad], max |C w| and max |D y + F r| [V] of a saturated run."""
    cfg = replace(LoopSpec(), **{"design.p": design.p})
    comp = DiscreteCompensator(
        design, 1e-3, voltage_limit=limit, anti_windup=anti_windup
    )
    C = comp.discrete_law().C
    loop = build_closed_loop(cfg, design=design, controller=comp)
    sim = make_simulator(loop)
    raw = comp.GetSubsystemByName("raw_voltage")
    integ = comp.GetSubsystemByName("integrators")
    peaks = np.zeros(2)

    def monitor(context):
        w = integ.GetMyContextFromRoot(context).get_discrete_state_vector()
        cw = C @ w.CopyToVector()
        u_raw = raw.get_output_port().Eval(raw.GetMyContextFromRoot(context))
        peaks[:] = np.maximum(peaks, [np.max(np.abs(cw)), np.max(np.abs(u_raw - cw))])

    sim.set_monitor(monitor)
    sim.Initialize()
    sim.AdvanceTo(cfg.simulation.duration)
    res = collect(loop, sim.get_context())
    return float(np.max(np.abs(res.tracking_error))), peaks[0], peaks[1]


def test_p2_anti_windup_bounds_every_integrator(motors):
    """36 V limit, p = 2: back-calculation on both states bounds the integrators.

    While clipped, back-calculation steers the computed voltage
    ``C w + D y`` to the limit V, so the integrators' part ``C w`` cannot
    exceed ``V + max |D y|`` (the static feedback it cancels). Without it they
    wind up (by orders of magnitude) and the arm ends far off its trajectory.
    The 0.1.0 variant (correction in the last state only) gave 0.58 rad, on
    the 0.1.0 p = 2 design used here.
    """
    design = design_all(motors, p=2, preset="paper-rotor-only")
    limit = np.full(N, 36.0)
    err_aw, cw_aw, dy_aw = _run_windup(design, limit, True)
    err_free, cw_free, _ = _run_windup(design, limit, False)
    assert cw_aw <= 1.05 * (36.0 + dy_aw)
    assert cw_free >= 1e3 * cw_aw
    assert err_aw <= 0.1
    assert err_free >= 10 * err_aw


@pytest.mark.parametrize("friction", [False, True])
def test_on_its_trajectory_the_delayed_law_applies_the_feedforward(motors, friction):
    """Zero error, one sample of delay: u_k is the inverse at mid-interval + f.

    The reference is the motor's own voltage equation on the rotor (written
    out here from the motor file: V = L i' + R i + Kb G theta', i = (J
    theta'' + Bj theta') / (G Km)) at ``t_k + 1.5 h``, the middle of the
    interval ``u_k`` is applied on, plus the Coulomb voltage R T_up / (|G|
    Km) for positive speed. The pipe's feedback (F = 0.2-0.55 at these
    poles) must act only on the feedback part of the voltage: a law that
    feeds the feedforward back through F delivers the Coulomb voltage at
    1 / (1 - F) of its value and lags u_ff by about one sample (0.04 V here).
    """
    h, n = 1e-3, N
    design = design_all(motors)
    T_up, T_down = np.linspace(0.2, 0.5, n), np.linspace(0.3, 0.1, n)
    law = discrete_law(
        design,
        h,
        delay=1,
        method="discrete",
        friction=(T_up, T_down, 0.01) if friction else None,
    )
    assert np.all(np.abs(np.diag(law.F)) > 0.15)  # the pipe feeds back

    c, a, om = 0.5, 0.02, 4 * np.pi  # theta_d = c t + a sin(om t): speed > 0

    def derivs(t):
        s, co = np.sin(om * t), np.cos(om * t)
        return np.array(
            [c * t + a * s, c + a * om * co, -a * om**2 * s, -a * om**3 * co]
        )

    def inverse(t, m):
        th, v, acc, jerk = derivs(t)
        G = m.gear_ratio
        J, Bj = G**2 * m.rotor_inertia, G**2 * m.viscous_friction
        i, di = (
            (J * acc + Bj * v) / (G * m.torque_constant),
            (J * jerk + Bj * acc) / (G * m.torque_constant),
        )
        return m.inductance * di + m.resistance * i + m.back_emf_constant * G * v

    def y_at(k):
        d = derivs(k * h)
        x = np.repeat(d[:3], n)  # measured = desired
        return np.concatenate([x, x, np.full(n, d[3])])

    w, r, a_ = np.zeros(n), np.zeros(n), np.zeros(n)
    worst = 0.0
    for k in range(300):
        w, r, a_, _ = step_law(law, w, r, a_, y_at(k), y_at(k - 1) if k else None)
        if k >= 100:  # the start's transient (F^k) is gone
            want = np.array([inverse(k * h + 1.5 * h, jd.motor) for jd in design])
            if friction:
                want = want + np.array(
                    [
                        jd.motor.resistance
                        * T_up[j]
                        / (jd.motor.gear_ratio * jd.motor.torque_constant)
                        for j, jd in enumerate(design)
                    ]
                )
            worst = max(worst, float(np.max(np.abs(r - want))))
    assert np.all(w == 0.0)  # no error, nothing integrated
    # The preview's Taylor remainder (jerk held over 1.5 h) is ~2e-4 V here.
    assert worst <= 1e-3


def test_law_is_a_typed_object_and_copies_its_arrays(default_design):
    """discrete_law returns a SampledLaw; the system hands out a copy."""
    comp = DiscreteCompensator(default_design, 1e-3, delay=1, method="discrete")
    law = comp.discrete_law()
    assert isinstance(law, SampledLaw)
    n, p = len(default_design), default_design.p
    assert (law.n, law.p, law.delay, law.method) == (n, p, 1, "discrete")
    assert law.Ad.shape == (p * n, p * n) and law.D.shape == (n, 7 * n)
    assert not law.has_friction
    law.Ad[0, 0] = np.nan  # the copy only
    assert np.isfinite(comp.discrete_law().Ad[0, 0])


def test_one_zero_order_hold_both_methods_agree():
    """design.zoh_discretize: scipy's expm and the Taylor series agree."""
    from drake_ff.design import zoh_discretize

    A = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [-2e5, -3e4, -900.0]])
    B = np.array([0.0, 0.0, 5e3])
    Ad, Bd = zoh_discretize(A, B, 1e-3)
    As, Bs = zoh_discretize(A, B, 1e-3, method="series")
    np.testing.assert_allclose(As, Ad, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(Bs, Bd, rtol=1e-12, atol=1e-14)
    with pytest.raises(DesignError, match="allowed: expm, series"):
        zoh_discretize(A, B, 1e-3, method="tustin")
