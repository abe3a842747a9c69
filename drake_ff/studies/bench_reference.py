"""The bench's hand-written baseline: the closed loop in numpy under scipy.

``scipy``: the closed-loop equations written out in numpy and integrated by
``scipy.integrate.solve_ivp`` (RK45, rtol 1e-6, atol 1e-8), with the arm's
dynamics from the actuated MultibodyPlant's own functions
(``CalcMassMatrix``, ``CalcBiasTerm``, ``CalcGravityGeneralizedForces``):
what a control engineer writes by hand (:func:`scipy_closed_loop`). The
same equations at DOP853, rtol = atol = 1e-10, are the bench's tight
reference. Written for eq. (32)'s trajectory and the nominal plant
(:func:`drake_ff.studies.bench.paper_bench_config`).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from drake_ff.config import LoopSpec
from drake_ff.errors import ConfigError
from drake_ff.sim.closed_loop import design_for, nominal_motors
from drake_ff.systems.compensator import holding_state
from drake_ff.systems.dc_motors import motor_arrays

#: The scipy baseline's settings: what a user would pick by hand.
SCIPY_METHOD, SCIPY_RTOL, SCIPY_ATOL = "RK45", 1e-6, 1e-8


#: The tight reference's settings.
REFERENCE_METHOD, REFERENCE_TOL = "DOP853", 1e-10


def plant_kind_of(cfg: LoopSpec) -> str:
    from drake_ff.sim.factories import plant_kind

    return plant_kind(cfg)


def _held_state(plant, motors, design):
    """Initial currents [A] and compensator state of the "held" start at q = 0."""
    ctx = plant.CreateDefaultContext()
    G = np.array(motors.column("gear_ratio"))
    Km = np.array(motors.column("torque_constant"))
    R = np.array(motors.column("resistance"))
    current = -plant.CalcGravityGeneralizedForces(ctx) / (G * Km)
    return current, holding_state(design, R * current)


def initial_state(cfg: LoopSpec, plant, motors, design, n: int):
    """Initial currents [A] and compensator state of the configured start at q = 0."""
    if cfg.simulation.initial_condition == "held":
        return _held_state(plant, motors, design)
    return np.zeros(n), np.zeros(design.p * n)


@dataclass
class ScipyClosedLoop:
    """The closed loop's right-hand side in numpy, for ``solve_ivp``.

    State ``[q (n), qdot (n), i (n), w (p n)]``; ``w`` is the compensator's
    state in the order of :func:`drake_ff.systems.compensator.compensator_matrices`.
    """

    rhs: object
    x0: np.ndarray
    n: int
    evaluations: list


def scipy_closed_loop(cfg: LoopSpec) -> ScipyClosedLoop:
    """The closed loop written out per joint in numpy, as a user would.

    The arm's ``M(q)`` (with the rotors' ``G^2 Jm``), ``C(q, v) v`` and
    ``tau_g(q)`` come from the actuated plant; the joint damping ``G^2 Bm``,
    the motors, the trajectory (eq. 32) and the compensator's law are written
    out from the motor file and the design's gains.
    """
    from drake_ff.robots import make_plant

    motors = nominal_motors(cfg)
    design = design_for(cfg, motors)
    plant = make_plant(motors, kind=plant_kind_of(cfg))
    ctx = plant.CreateDefaultContext()
    n, p = len(motors), design.p
    R, L, Kb, Km, G = motor_arrays(motors)
    damping = np.array([m.joint_damping for m in motors])
    a = np.array(cfg.trajectory.amplitude, dtype=float)
    om = np.pi / np.array(cfg.trajectory.period, dtype=float)
    K = np.array([d.K for d in design])  # (n, 3) on [theta, theta', theta'']
    k0 = np.array([d.k0 for d in design])
    mu_y = np.array([d.mu_y for d in design])  # (n, p)
    mu_z = np.array([d.mu_z for d in design])  # (n, 3)
    bb = np.array([d.b_coeffs for d in design])  # (n, p)
    al2, al1, al0 = np.array([d.inner_coeffs for d in design]).T
    b = np.array([d.model.b for d in design])
    calls = [0]

    def rhs(t, x):
        calls[0] += 1
        q, v, i = x[:n], x[n : 2 * n], x[2 * n : 3 * n]
        w = x[3 * n :].reshape(n, p)
        plant.SetPositionsAndVelocities(ctx, x[: 2 * n])
        M = plant.CalcMassMatrix(ctx)
        force = G * Km * i - plant.CalcBiasTerm(ctx) - damping * v
        qdd = np.linalg.solve(M, force + plant.CalcGravityGeneralizedForces(ctx))
        s, c = np.sin(om * t), np.cos(om * t)
        th, thd, thdd, thddd = a * (1 - c), a * om * s, a * om**2 * c, -a * om**3 * s
        e = np.stack([q - th, v - thd, qdd - thdd], axis=1)  # (n, 3)
        v_d = (thddd + al2 * thdd + al1 * thd + al0 * th) / (b * k0)
        v_prime = w[:, 0] - np.sum(mu_z * e, axis=1)
        u = -(K[:, 0] * q + K[:, 1] * v + K[:, 2] * qdd) + k0 * (v_d + v_prime)
        di = (u - R * i - Kb * G * v) / L
        # Companion form per joint: w = [w, w', ...]; the last derivative
        # closes it with the disturbance model and the error drive.
        last = -np.sum(mu_y * e[:, :p], axis=1)
        for k in range(1, p + 1):
            last = last + bb[:, k - 1] * w[:, p - k]
        dw = np.concatenate([w[:, 1:], last[:, None]], axis=1)
        return np.concatenate([v, qdd, di, dw.ravel()])

    current, w0 = initial_state(cfg, plant, motors, design, n)
    x0 = np.concatenate([np.zeros(2 * n), current, w0])
    return ScipyClosedLoop(rhs=rhs, x0=x0, n=n, evaluations=calls)


def run_scipy(
    cfg: LoopSpec,
    *,
    method=SCIPY_METHOD,
    rtol=SCIPY_RTOL,
    atol=SCIPY_ATOL,
    dense_output=False,
    model: ScipyClosedLoop | None = None,
):
    """Integrates :func:`scipy_closed_loop` over ``cfg.simulation.duration``.

    Returns:
        ``(solution, wall_s, evaluations)``: scipy's OdeResult, the wall time
        [s] of ``solve_ivp`` alone and the number of right-hand-side calls.
    """
    from scipy.integrate import solve_ivp

    model = scipy_closed_loop(cfg) if model is None else model
    model.evaluations[0] = 0
    start = time.perf_counter()
    sol = solve_ivp(
        model.rhs,
        (0.0, cfg.simulation.duration),
        model.x0,
        method=method,
        rtol=rtol,
        atol=atol,
        dense_output=dense_output,
    )
    wall = time.perf_counter() - start
    if not sol.success:
        raise ConfigError(f"solve_ivp ({method}) failed: {sol.message}")
    return sol, wall, model.evaluations[0]
