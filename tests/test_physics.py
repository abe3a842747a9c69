"""Physics checks that would catch a wrongly wired diagram.

- Energy balance over the paper scenario: the electrical energy delivered,
  integral of sum v i dt, equals the resistive loss (R i^2), the viscous loss
  (G^2 Bm qdot^2), the change of the arm's and rotors' kinetic energy
  (0.5 qdot^T M(q) qdot with the actuated plant's mass matrix, which holds
  G^2 Jm), of the potential energy and of the inductors' magnetic energy
  (0.5 L i^2), to 1e-4 relative. A sign error in the back-emf, a gear ratio
  counted twice or a missing damping term breaks it by far more.
- The load torque of the bare arm's inverse dynamics (LoadTorque) equals the
  one the motor equations imply, G Km i - G^2 Jm qddot - G^2 Bm qdot.
- Convergence: 10x tighter integrator accuracy moves the results by less
  than the precision they are reported with.
- The design's randomized property test: for random stable pole sets (real,
  complex pairs, repeated) and p in {1, 2}, either the design's closed loops
  have exactly the requested characteristic polynomials (checked here
  independently, by determinants at test points) or a DesignError is raised.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.integrate import simpson
from scipy.interpolate import CubicHermiteSpline

from drake_ff import design as dm
from drake_ff.config import load_config, replace
from drake_ff.errors import DesignError
from drake_ff.sim.closed_loop import build_closed_loop, simulate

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


def test_tighter_accuracy_changes_results_below_their_reported_precision():
    """The summaries report the tracking error to 3 significant digits (%.3e).

    10x tighter accuracy must move each joint's max tracking error by less
    than 0.5 % (the reported 3-digit figure changes by at most a few units
    of its last digit), and the angle trajectory by less than 2e-6 rad, the
    integration tolerance of the angles (below 10 % of the smallest joint's
    max tracking error, about 3e-5 rad).
    """
    base = load_config()
    tight = replace(base, **{"simulation.accuracy": base.simulation.accuracy / 10})
    r1, r2 = simulate(base), simulate(tight)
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


# --- The design's randomized property test ----------------------------------


def _pole_set(draw, count: int) -> list[complex]:
    """``count`` stable poles: real, complex pairs and repeats, mixed."""
    poles: list[complex] = []
    mags = st.floats(min_value=5.0, max_value=2000.0)
    while len(poles) < count:
        kind = draw(st.sampled_from(["real", "pair", "repeat"]))
        if kind == "pair" and count - len(poles) >= 2:
            r = draw(mags)
            angle = draw(st.floats(min_value=0.05, max_value=1.4))
            z = complex(-r * np.cos(angle), r * np.sin(angle))
            poles += [z, z.conjugate()]
        elif kind == "repeat" and poles:
            poles.append(poles[-1] if poles[-1].imag == 0 else complex(-draw(mags)))
        else:
            poles.append(complex(-draw(mags)))
    return poles


@st.composite
def requests(draw):
    p = draw(st.sampled_from([1, 2]))
    return p, _pole_set(draw, p + 3), _pole_set(draw, 3), draw(st.integers(0, 5))


def _det_matches(M, poles, rtol: float) -> float:
    """Largest relative gap between det(sI - M) and prod(s - poles) on a circle."""
    w = float(np.exp(np.mean(np.log(np.abs(poles)))))
    n = M.shape[0]
    worst = 0.0
    for theta in np.linspace(0.3, 2.8, 5):
        s = 1.7 * w * np.exp(1j * theta)
        det = np.linalg.det(s * np.eye(n) - M)
        ref = np.prod(s - np.asarray(poles))
        worst = max(worst, abs(det - ref) / abs(ref))
    return worst


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(requests())
def test_random_stable_designs_have_the_requested_polynomials(motors, request):
    p, outer, inner, joint = request
    motor = motors[joint]
    try:
        d = dm.design_joint(motor, outer_poles=outer, inner_poles=inner, p=p)
    except DesignError as e:
        # Refusing is allowed (badly conditioned sets); a wrong design is not.
        assert "joint" in str(e), f"refusal does not name the joint: {e}"
        return
    inner_cl = d.model.A - d.model.B @ d.K.reshape(1, 3)
    gap_inner = _det_matches(inner_cl, inner, 1e-6)
    gap_outer = _det_matches(dm.outer_closed_loop(d), outer, 1e-6)
    assert gap_inner < 1e-6, f"inner polynomial off by {gap_inner:.2e}: {inner}"
    assert gap_outer < 1e-6, f"outer polynomial off by {gap_outer:.2e}: {outer}, p={p}"
    assert d.k0 == pytest.approx(d.K[0]), "k0 must equal K1 (unit DC gain)"
