"""The paper's compensator as a sampled-data controller (what runs on a servo card).

One sample period ``h`` [s], ``n`` joints, ``p`` integrators per joint (the
disturbance-model order), computation delay ``d`` in samples (0 or 1). Every
signal is in SI units (rad, rad/s, rad/s^2, rad/s^3, V).

Signals at the sample instant ``t_k = k h``
-------------------------------------------
``y_k`` (7n): the sampled inputs, stacked by quantity as everywhere in
drake_ff::

    y_k = [theta (n); theta' (n); theta'' (n);           measured (or estimated)
           theta_d (n); theta_d' (n); theta_d'' (n);     desired
           theta_d''' (n)]                               desired jerk

State (what a C implementation keeps between samples):

- ``w`` (p n): the integrator states, joint-major: ``[w_1, .., w_n]`` for
  p = 1, ``[w_1, w_1', .., w_n, w_n']`` for p = 2 (as
  :func:`drake_ff.systems.compensator.compensator_matrices`).
- ``r`` (n): the last computed (saturated) voltage ``u_{k-1}``.
- ``a`` (n), only for d = 1: the voltage being applied, ``u_{k-2}`` before
  the update at ``t_k``.

Difference equations (the update at ``t_k``, every right-hand side evaluated
with the values *before* the update, in this order)::

    u_raw_k = C w_k + D y_k + F (r_k - f_{k-1}) + f_k     (n)
    u_k     = clip(u_raw_k, -V, +V)                       (per joint, V = limit)
    w_{k+1} = Ad w_k + Bd y_k + Ed (u_k - u_raw_k)        (back-calculation)
    a_{k+1} = r_k                                         (d = 1 only)
    r_{k+1} = u_k

Applied (held) armature voltage on ``[t_k, t_{k+1})``: ``u_k`` for d = 0
(``r_{k+1}``), ``u_{k-1}`` for d = 1 (``a_{k+1}``): the voltage computed from
the sample at k is applied at k + d and held for one period. ``F`` is zero for
the emulated design; the discrete design uses it (for d = 1) to feed back the
voltage that is still in the pipe, the delay's state.

The matrices, for both designs, are returned by :func:`discrete_law` (and the
system's :meth:`DiscreteCompensator.discrete_law`) as plain numpy arrays;
:func:`step_law` is the same equations written out in numpy, the reference an
exported C version must match.

``f_k = f(y_k)`` is the optional Coulomb-friction feedforward (zero without
it; ``f_{k-1}`` the previous sample's, 0 at the start). Per
joint ``f_j = g_j (T_up_j max(s_j, 0) + T_down_j min(s_j, 0))`` with the
ramp ``s_j = clip(v_j / v_s, -1, 1)`` through zero speed, ``v_j`` the
previewed desired velocity ``theta_d' + tau theta_d'' + tau^2/2 theta_d'''``
(tau below), ``T_up, T_down >= 0`` the joint-side Coulomb torques [N m] of
the design's motor file (for positive and negative joint speed), ``g = R /
(|G| Km)`` [V/(N m)] the voltage that drives the current carrying that torque
at standstill, and ``v_s`` [rad/s] the ramp's half width (law keys
``friction_up``, ``friction_down``, ``friction_gain``, ``friction_velocity``).

Feedforward preview
-------------------
The held voltage ``u_k`` acts on ``[t_{k+d}, t_{k+d+1})``, on average ``(d +
1/2) h`` after the sample it was computed from. The desired trajectory is
known ahead, so (``preview=True``, the default) the model-inverse feedforward
part of ``D`` is evaluated at ``t_k + tau``, ``tau = (d + 1/2) h``, by the
second-order Taylor map :func:`preview_matrix` folded into ``D``:
``D = D_fb + D_ff T(tau)`` (and, for the discrete design with d = 1, ``- F
D_ff T(tau - h)``, below). The feedback part keeps the sample at ``t_k``
(a feedback on a previewed reference would track ``theta_d(t + tau)``). Nothing
changes in the difference equations: ``D`` already contains it.

Two designs
-----------
``method="emulated"``: the continuous law of
:func:`~drake_ff.systems.compensator.compensator_matrices` (gains from the
continuous design) with its integrators discretized exactly for inputs held
over the sample (zero-order hold, ``scipy.signal.cont2discrete``): ``Ad =
exp(A h)``, ``Bd = int_0^h exp(A s) ds B``; ``C`` and ``D`` are unchanged.
Sampling and delay are not in the design: the loop keeps the continuous poles
only as ``h -> 0``.

``method="discrete"``: designed for the sampled plant. Per joint the motor
model of eq. (31) (state ``[theta, theta', theta'']``) discretized with ZOH,
``e_{k+1} = Phi e_k + Gam u~_{k-d}`` for the tracking error ``e = x - x_d``
and the feedback part ``u~`` of the voltage, augmented with the integrator
chain ``xi`` of the disturbance model beta(s) (eq. 14, discretized with ZOH,
driven by the angle error) and, for d = 1, the voltage in the pipe. One state
feedback ``u~_k = -Fe e_k - Fxi xi_k - Fu u~_{k-1}`` is placed (Ackermann, on a
balanced realization) so that the sampled closed loop has the poles
``z = exp(s h)`` of the p + 3 requested outer poles, and for d = 1 one more at
``exp(s_delay h)``. In the law above: ``w = xi``, ``C = -Fxi``, ``F = -Fu``,
``D`` carries ``-Fe`` and the model-inverse feedforward
``u_ff = (theta_d''' + a2 theta_d'' + a1 theta_d') / b``.

The pipe's feedback ``-Fu u~_{k-1}`` acts on the *feedback part* of the
voltage in the pipe, ``u~_{k-1} = r_k - ff_{k-1}``, where ``ff_{k-1}`` is
every feedforward term the previous sample put into ``r_k``: the model
inverse at ``t_{k-1} + tau`` and the friction feedforward ``f_{k-1}``. So
``u_k = ff_k + F (r_k - ff_{k-1}) - Fe e_k - Fxi xi_k`` with ``F = -Fu``:
``D`` holds ``u_ff`` at ``t_k + tau`` and ``-F u_ff`` at ``t_k + tau - h``
(both Taylor maps of ``y_k``), and the friction term is ``f_k - F
f_{k-1}``. With the plant on its desired trajectory the voltage is then
exactly the feedforward of its own interval, ``ff_k`` (tested). Leaving
``ff_{k-1}`` inside the pipe's feedback (the law before this was written
down scaled ``u_ff`` by ``1 + Fu`` and left ``f`` unscaled) feeds the
feedforward back through ``F``: ``f`` was delivered at ``f / (1 - F)`` in
steady state, twice the file's Coulomb voltage on joint 1 at the realistic
servo's poles (``F = 0.495``), which the integrator had to take back at the
start and at every velocity reversal (with an exact motor model, 4.8 A
against 3.6 A without the delay), and ``u_ff`` lagged by ``F h / (1 - F)``,
about one sample.

Anti-windup (both designs, every integrator state): ``Ed`` is the output
injection that puts the eigenvalues of ``Ad - Ed C`` (per joint, restricted to
that joint's integrators) all at ``exp(-h / T_t)``. While the voltage is
clipped, ``u_k - u_raw_k = -(C w_k + ...) + V`` feeds back on the integrator
chain's output, so every state of the chain (for p = 2 both ``w`` and
``w'``) settles with time constant ``T_t`` instead of winding up. The 0.1.0
variant corrected only the last state of the chain, which leaves the p = 2
chain a lightly damped double integrator while saturated.
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import (
    LinearSystem,
    MatrixGain,
    Multiplexer,
    Saturation,
    TrajectorySource,
    ZeroOrderHold,
)
from pydrake.trajectories import PiecewisePolynomial
from scipy.signal import cont2discrete

from drake_ff.design import Design, JointDesign, real_poly
from drake_ff.errors import DesignError
from drake_ff.systems.compensator import compensator_matrices

#: Designs of the sampled law.
METHODS = ("emulated", "discrete")
#: Default back-calculation time constant [s].
ANTI_WINDUP_TIME_CONSTANT = 0.005


def zoh(A, B, period: float):
    """Exact discretization of ``x' = A x + B u`` for ``u`` held over ``period``."""
    A = np.atleast_2d(np.asarray(A, dtype=float))
    B = np.asarray(B, dtype=float).reshape(A.shape[0], -1)
    C = np.zeros((1, A.shape[0]))
    D = np.zeros((1, B.shape[1]))
    Ad, Bd, *_ = cont2discrete((A, B, C, D), period, method="zoh")
    return Ad, Bd


def _ackermann(A, B, poles_poly) -> np.ndarray:
    """Row gain F with ``charpoly(A - B F) = poles_poly`` (single input).

    Solved on a diagonally balanced realization (powers of the typical
    eigenvalue magnitude), as :func:`drake_ff.design.charpoly` does, so the
    badly scaled states (rad, rad s, V) do not cost the 1e-9 verification.
    """
    n = A.shape[0]
    ctrb = np.hstack([np.linalg.matrix_power(A, i) @ B for i in range(n)])
    # phi(A) = A^n + c1 A^(n-1) + ... + cn I
    phi = np.zeros_like(A)
    for c in poles_poly:
        phi = phi @ A + c * np.eye(n)
    e = np.zeros((1, n))
    e[0, -1] = 1.0
    # Column scaling of the controllability matrix keeps the solve accurate:
    # ctrb = M S with S = diag(scale), so e^T ctrb^-1 = (e^T M^-1) / scale[-1].
    scale = np.linalg.norm(ctrb, axis=0)
    x = np.linalg.solve((ctrb / scale).T, e.T).T / scale[-1]
    return x @ phi


def _injection(A, C, z: float) -> np.ndarray:
    """Column gain E with every eigenvalue of ``A - E C`` at ``z`` (dual Ackermann)."""
    p = A.shape[0]
    if not np.any(C):
        return np.zeros((p, 1))
    return _ackermann(A.T, C.reshape(p, 1), real_poly([z] * p)).T


def continuous_injection(A, C, s: float) -> np.ndarray:
    """Gain E (p) with every eigenvalue of ``A - E C`` at ``s`` [1/s].

    The continuous-time back-calculation of
    :class:`~drake_ff.systems.compensator_variant.CompensatorVariant`.
    """
    return _injection(np.atleast_2d(A), np.atleast_2d(C), s)[:, 0]


def _x(j, k, n):  # column of measured quantity k (0 angle, 1 velocity, 2 acc)
    return k * n + j


def _xd(j, k, n):  # column of desired quantity k
    return 3 * n + k * n + j


def _jerk(j, n):
    return 6 * n + j


def discrete_joint_gains(
    d: JointDesign, period: float, delay: int = 0, delay_pole=None
) -> dict:
    """The discrete design's state feedback for one joint.

    Args:
        d: the joint's (continuous) design: its outer poles and p are used.
        period: sample period h [s].
        delay: computation delay in samples (0 or 1).
        delay_pole: s-plane pole [1/s] of the delay state (d = 1); default the
            fastest requested outer pole.

    Returns:
        ``{"Fe" (3), "Fxi" (p), "Fu" (float), "Phi", "Gam", "Axi", "Bxi",
        "z_poles" (the designed z-plane poles), "closed_loop" (matrix)}``.
    """
    m, p = d.model, d.p
    Phi, Gam = zoh(m.A, m.B, period)
    Abeta = np.zeros((p, p))
    for i in range(p - 1):
        Abeta[i, i + 1] = 1.0
    for jj, bj in enumerate(d.b_coeffs, start=1):
        Abeta[p - 1, p - jj] += bj
    Bbeta = np.zeros((p, 1))
    Bbeta[p - 1, 0] = 1.0
    Axi, Bxi = zoh(Abeta, Bbeta, period)
    s_poles = list(np.asarray(d.outer_poles, dtype=complex))
    if delay:
        if delay_pole is None:
            delay_pole = min(s_poles, key=lambda s: s.real).real
        s_poles.append(complex(delay_pole))
    z_poles = np.exp(np.asarray(s_poles) * period)
    ns = 3 + p + delay
    A = np.zeros((ns, ns))
    B = np.zeros((ns, 1))
    A[:3, :3] = Phi
    A[3 : 3 + p, :3] = Bxi @ np.array([[1.0, 0.0, 0.0]])
    A[3 : 3 + p, 3 : 3 + p] = Axi
    if delay:
        A[:3, ns - 1 : ns] = Gam
        B[ns - 1, 0] = 1.0
    else:
        B[:3] = Gam
    F = _ackermann(A, B, real_poly(z_poles))
    Acl = A - B @ F
    return {
        "Fe": F[0, :3].copy(),
        "Fxi": F[0, 3 : 3 + p].copy(),
        "Fu": float(F[0, ns - 1]) if delay else 0.0,
        "Phi": Phi,
        "Gam": Gam,
        "Axi": Axi,
        "Bxi": Bxi,
        "z_poles": z_poles,
        "closed_loop": Acl,
    }


def with_sampled_poles(
    design: Design, outer_poles=None, where: str = "deviations.sampling.outer_poles"
) -> Design:
    """The design with its discrete law's poles replaced for the named joints.

    The discrete design (``method="discrete"``) places each joint's sampled
    loop from ``outer_poles`` (and p, the disturbance model and the motor
    model); the continuous gains ``K``, ``k0``, ``mu`` are not used by it.
    This returns a copy whose named joints carry other outer poles, so that a
    servo can run its sampled law at its own poles while the continuous
    design (the ideal runs, the emulated law, the held start) is unchanged.

    Args:
        design: the verified continuous design.
        outer_poles: ``{joint name: p + 3 poles [1/s]}`` (numbers or complex;
            conjugate pairs complete), or None / empty (the design itself).
        where: the configuration field named in errors.

    Raises:
        ConfigError: an unknown joint name or a pole count other than p + 3.
    """
    import dataclasses

    from drake_ff.errors import ConfigError

    if not outer_poles:
        return design
    names = [jd.name for jd in design]
    unknown = sorted(set(outer_poles) - set(names))
    if unknown:
        raise ConfigError(
            f"{where} names {', '.join(unknown)}; allowed: {', '.join(names)}"
        )
    joints = []
    for jd in design:
        poles = outer_poles.get(jd.name)
        if poles is not None:
            row = np.asarray(
                [complex(*z) if isinstance(z, list | tuple) else z for z in poles],
                dtype=complex,
            )
            if row.size != jd.p + 3:
                raise ConfigError(
                    f"{where}.{jd.name} has {row.size} poles; allowed: p + 3 = "
                    f"{jd.p + 3}"
                )
            jd = dataclasses.replace(jd, outer_poles=row)
        joints.append(jd)
    return dataclasses.replace(design, joints=joints)


def discrete_law(
    design: Design,
    period: float,
    *,
    delay: int = 0,
    method: str = "emulated",
    feedback: bool = True,
    voltage_limit=None,
    anti_windup_time_constant: float = ANTI_WINDUP_TIME_CONSTANT,
    anti_windup: bool = True,
    delay_pole=None,
    preview: bool = True,
    friction=None,
) -> dict:
    """The matrices of the sampled law (module docstring), plain numpy.

    Args:
        design: the verified continuous design (its gains for "emulated", its
            poles and motor models for "discrete").
        period: sample period h [s] (> 0).
        delay: computation delay in samples, 0 or 1.
        method: "emulated" or "discrete" (see the module docstring).
        feedback: False drops the mu loop (feedforward-only, emulated only).
        voltage_limit: per joint |u| limit [V], or None (no clipping: the
            returned ``limit`` is +inf).
        anti_windup_time_constant: back-calculation time constant T_t [s].
        anti_windup: False leaves ``Ed = 0`` (the integrators wind up).
        delay_pole: s-plane pole of the discrete design's delay state [1/s].
        preview: sample the feedforward at the middle of the interval it is
            applied on, ``t_k + (d + 1/2) h`` (module docstring); False
            samples it at ``t_k``.
        friction: None, or ``(T_up, T_down, v_s)``: per joint Coulomb torques
            at the joint [N m] (>= 0) and the smoothing velocity [rad/s] of the
            friction feedforward ``f`` (module docstring).

    Returns:
        ``{"period", "delay", "method", "n", "p", "Ad" (pn x pn), "Bd"
        (pn x 7n), "C" (n x pn), "D" (n x 7n), "F" (n x n), "Ed" (pn x n),
        "limit" (n), "input_layout", "state_layout"}``.

    Raises:
        DesignError: a bad period, delay or method.
    """
    if not (np.isfinite(period) and period > 0):
        raise DesignError(f"sample period = {period!r}; allowed: a number > 0 [s]")
    if delay not in (0, 1):
        raise DesignError(f"computation delay = {delay!r}; allowed: 0 or 1 samples")
    if method not in METHODS:
        raise DesignError(f"method = {method!r}; allowed: {', '.join(METHODS)}")
    if not anti_windup_time_constant > 0:
        raise DesignError(
            f"anti_windup_time_constant = {anti_windup_time_constant!r}; "
            "allowed: a number > 0 [s]"
        )
    if method == "discrete" and not feedback:
        raise DesignError(
            "method = 'discrete' with feedback = False; allowed: the discrete "
            "design always has its feedback (use 'emulated' for feedforward only)"
        )
    n, p = len(design), design.p
    F = np.zeros((n, n))
    # The model-inverse feedforward u_ff = (jerk + a2 th_d'' + a1 th_d') / b.
    Dff = np.zeros((n, 7 * n))
    if method == "emulated":
        A, B, C, D = compensator_matrices(design, feedback=feedback)
        Ad, Bd = zoh(A, B, period)
        for j, jd in enumerate(design):
            m = jd.model
            Dff[j, _jerk(j, n)] = 1.0 / m.b
            Dff[j, _xd(j, 2, n)] = m.a2 / m.b
            Dff[j, _xd(j, 1, n)] = m.a1 / m.b
        D = D - Dff  # put back below, previewed
    else:
        Ad = np.zeros((p * n, p * n))
        Bd = np.zeros((p * n, 7 * n))
        C = np.zeros((n, p * n))
        D = np.zeros((n, 7 * n))
        for j, jd in enumerate(design):
            g = discrete_joint_gains(jd, period, delay, delay_pole)
            s = slice(p * j, p * j + p)
            Ad[s, s] = g["Axi"]
            Bd[s, _x(j, 0, n)] = g["Bxi"][:, 0]
            Bd[s, _xd(j, 0, n)] = -g["Bxi"][:, 0]
            C[j, s] = -g["Fxi"]
            for k in range(3):
                D[j, _x(j, k, n)] -= g["Fe"][k]
                D[j, _xd(j, k, n)] += g["Fe"][k]
            m = jd.model
            Dff[j, _jerk(j, n)] = 1.0 / m.b
            Dff[j, _xd(j, 2, n)] = m.a2 / m.b
            Dff[j, _xd(j, 1, n)] = m.a1 / m.b
            F[j, j] = -g["Fu"]
    tau = (delay + 0.5) * period if preview else 0.0
    # ff_k at t_k + tau, and the pipe's ff_{k-1} (at t_k + tau - h) taken out
    # of F r_k (module docstring); F = 0 for the emulated law and for d = 0.
    D = D + Dff @ preview_matrix(n, tau) - F @ Dff @ preview_matrix(n, tau - period)
    Ed = np.zeros((p * n, n))
    z_aw = float(np.exp(-period / anti_windup_time_constant))
    for j in range(n if anti_windup else 0):
        s = slice(p * j, p * j + p)
        Ed[s, j] = _injection(Ad[s, s], C[j, s], z_aw)[:, 0]
    limit = (
        np.full(n, np.inf)
        if voltage_limit is None
        else np.broadcast_to(np.asarray(voltage_limit, dtype=float), (n,)).copy()
    )
    return {
        "period": float(period),
        "delay": int(delay),
        "method": method,
        "n": n,
        "p": p,
        "Ad": Ad,
        "Bd": Bd,
        "C": C,
        "D": D,
        "F": F,
        "Ed": Ed,
        "limit": limit,
        "preview_s": tau,
        **_friction_entries(design, friction),
        "anti_windup_time_constant": float(anti_windup_time_constant),
        "input_layout": "theta, theta', theta'', theta_d, theta_d', theta_d'', "
        "theta_d''' (n each)",
        "state_layout": "w (p n, joint-major), r (n, last computed voltage), "
        "a (n, applied voltage; d = 1 only)",
    }


def _friction_entries(design: Design, friction) -> dict:
    n = len(design)
    if friction is None:
        z = np.zeros(n)
        return {
            "friction_up": z,
            "friction_down": z.copy(),
            "friction_gain": z.copy(),
            "friction_velocity": 1.0,
        }
    up, down, vs = friction
    up = np.broadcast_to(np.asarray(up, dtype=float), (n,)).copy()
    down = np.broadcast_to(np.asarray(down, dtype=float), (n,)).copy()
    if not (np.all(up >= 0) and np.all(down >= 0) and vs > 0):
        raise DesignError(
            f"friction feedforward up = {up.tolist()}, down = {down.tolist()}, "
            f"velocity = {vs!r}; allowed: torques >= 0 [N m], velocity > 0 [rad/s]"
        )
    gain = np.array(
        [
            d.motor.resistance / (d.motor.gear_ratio * d.motor.torque_constant)
            for d in design
        ]
    )
    return {
        "friction_up": up,
        "friction_down": down,
        "friction_gain": gain,
        "friction_velocity": float(vs),
    }


def friction_voltage(law: dict, y) -> np.ndarray:
    """The friction feedforward f(y_k) [V] of the module docstring (numpy)."""
    n = law["n"]
    y = np.asarray(y, dtype=float)
    tau = law["preview_s"]
    v = y[4 * n : 5 * n] + tau * y[5 * n : 6 * n] + 0.5 * tau**2 * y[6 * n : 7 * n]
    s = np.clip(v / law["friction_velocity"], -1.0, 1.0)
    return law["friction_gain"] * (
        law["friction_up"] * np.maximum(s, 0.0)
        + law["friction_down"] * np.minimum(s, 0.0)
    )


def _add_friction(blocks: FlatBlocks, b: DiagramBuilder, law: dict):
    """Adds f(y_k) (module docstring) from C++ blocks; returns its output port.

    ``[v/v_s; v/v_s]`` (a MatrixGain on the desired part of y, ``[theta_d;
    theta_d'; theta_d'']`` and the jerk through one Multiplexer, the preview
    folded in), clipped to ``[0, 1]`` and ``[-1, 0]`` (one Saturation:
    ``max(s, 0)`` and ``min(s, 0)`` of the ramp ``s``), weighted by
    ``g T_up`` and ``g T_down``.
    """
    n, tau, vs = law["n"], law["preview_s"], law["friction_velocity"]
    pick = np.zeros((2 * n, 4 * n))  # on [theta_d (n); theta_d' (n); ...]
    for j in range(n):
        for r in (j, n + j):
            pick[r, _xd(j, 1, n) - 3 * n] = 1.0 / vs
            pick[r, _xd(j, 2, n) - 3 * n] = tau / vs
            pick[r, _jerk(j, n) - 3 * n] = 0.5 * tau**2 / vs
    desired = blocks.add(b, "friction_inputs", Multiplexer([3 * n, n]))
    blocks.take("desired_state", desired.get_input_port(0))
    blocks.take("desired_jerk", desired.get_input_port(1))
    ramp_in = blocks.add(b, "friction_ramp_input", MatrixGain(pick))
    b.Connect(desired.get_output_port(), ramp_in.get_input_port())
    lower = np.concatenate([np.zeros(n), -np.ones(n)])
    upper = np.concatenate([np.ones(n), np.zeros(n)])
    ramp = blocks.add(b, "friction_ramp", Saturation(lower, upper))
    b.Connect(ramp_in.get_output_port(), ramp.get_input_port())
    g = law["friction_gain"]
    weights = np.hstack(
        [np.diag(g * law["friction_up"]), np.diag(g * law["friction_down"])]
    )
    out = blocks.add(b, "friction_feedforward", MatrixGain(weights))
    b.Connect(ramp.get_output_port(), out.get_input_port())
    return out.get_output_port()


def friction_schedule(law: dict, trajectory, duration: float) -> np.ndarray:
    """The friction feedforward ``f(y_k)`` [V] at ``t_k = k h`` from a trajectory.

    ``f`` reads only the desired part of ``y_k``, which a servo run knows
    ahead: its trajectory system. The values are computed here, once, by the
    same blocks as in the law (:func:`_add_friction`, fed by ``trajectory``
    at ``t = k h``, the instants of Drake's periodic updates), so they are
    the law's own numbers bit for bit; a servo given them
    (:func:`add_discrete_compensator`'s ``friction_values``) holds them in one
    TrajectorySource instead of four blocks evaluated at every sample (each
    block costs every continuous derivative evaluation of the loop its
    cache invalidation, ~5 ms of the realistic run per block).

    Args:
        law: :func:`discrete_law`'s, with its friction feedforward.
        trajectory: a fresh trajectory system with the ``desired_state``
            and ``desired_jerk`` outputs the servo will read (it is built
            into a diagram here).
        duration: how long the values are needed for [s] (three samples
            more are computed; past them the last value holds).

    Returns:
        ``n x K`` values, column ``k`` for ``t_k``.
    """
    n, h = law["n"], law["period"]
    b = DiagramBuilder()
    traj = b.AddSystem(trajectory)
    blocks = FlatBlocks("friction")
    out = _add_friction(blocks, b, law)
    for name in ("desired_state", "desired_jerk"):
        blocks.connect_input(b, name, traj.GetOutputPort(name))
    b.ExportOutput(out, "friction")
    diagram = b.Build()
    ctx = diagram.CreateDefaultContext()
    port = diagram.get_output_port(0)
    count = int(np.ceil(duration / h)) + 3
    values = np.empty((n, count))
    for k in range(count):
        ctx.SetTime(k * h)
        values[:, k] = port.Eval(ctx)
    return values


def _add_friction_values(blocks: FlatBlocks, b: DiagramBuilder, law, values, delay):
    """The friction feedforward from :func:`friction_schedule`'s values.

    Returns ``(f, f_held)``: ``f`` reads ``f_k`` at ``t_k`` and ``f_held``
    (d = 1; else None) ``f_{k-1}`` (0 at the start, as the ZeroOrderHold it
    stands for): constant pieces centred on the sample instants.
    """
    n, h = law["n"], law["period"]
    values = np.asarray(values, dtype=float)
    if values.ndim != 2 or values.shape[0] != n:
        raise ValueError(
            f"friction values of shape {values.shape}; allowed: {n} x K "
            "(friction_schedule)"
        )
    breaks = (np.arange(values.shape[1]) - 0.5) * h

    def source(name, v):
        pp = PiecewisePolynomial.ZeroOrderHold(breaks, v)
        return blocks.add(b, name, TrajectorySource(pp)).get_output_port()

    f = source("friction_feedforward", values)
    if not delay:
        return f, None
    shifted = np.hstack([np.zeros((n, 1)), values[:, :-1]])
    return f, source("friction_held", shifted)


def preview_matrix(n: int, tau: float) -> np.ndarray:
    """Maps y_k to the same inputs with the desired part advanced by ``tau`` [s].

    Second-order Taylor steps of the desired trajectory with the jerk held:
    th_d' + tau th_d'' + tau^2/2 jerk and th_d'' + tau jerk; the measured
    part and th_d are unchanged (the feedforward does not use th_d).
    """
    T = np.eye(7 * n)
    for j in range(n):
        T[_xd(j, 1, n), _xd(j, 2, n)] = tau
        T[_xd(j, 1, n), _jerk(j, n)] = 0.5 * tau**2
        T[_xd(j, 2, n), _jerk(j, n)] = tau
    return T


def step_law(law: dict, w, r, a, y, y_prev=None):
    """One update of the difference equations in numpy (the export reference).

    Args:
        law: from :func:`discrete_law`.
        w, r, a: the state before the update (``a`` is ignored for d = 0).
        y: the sampled inputs y_k (7n).
        y_prev: y_{k-1} (None at the start), whose friction feedforward
            ``f_{k-1}`` is in the pipe (used only with friction and d = 1).

    Returns:
        ``(w_next, r_next, a_next, applied)`` with ``applied`` the voltage held
        on ``[t_k, t_{k+1})``.
    """
    u_raw = law["C"] @ w + law["D"] @ y + law["F"] @ r
    if np.any(law["friction_gain"]):
        u_raw = u_raw + friction_voltage(law, y)
        if y_prev is not None:
            u_raw = u_raw - law["F"] @ friction_voltage(law, y_prev)
    u = np.clip(u_raw, -law["limit"], law["limit"])
    w_next = law["Ad"] @ w + law["Bd"] @ y + law["Ed"] @ (u - u_raw)
    if law["delay"]:
        return w_next, u, r.copy(), r.copy()
    return w_next, u, a, u


def holding_state(law: dict, voltage) -> np.ndarray:
    """Integrator state ``w`` whose law outputs ``voltage`` [V] at rest.

    At rest on a zero desired state (y = 0) with the pipe holding the same
    voltage (``r = voltage``), ``u = C w + F r``; per joint the integrator's
    equilibrium is its first state (``w' = 0`` for p = 2), so ``w_1 = (1 - F)
    voltage / C_1``.
    """
    v = np.asarray(voltage, dtype=float)
    n, p = law["n"], law["p"]
    w = np.zeros(p * n)
    for j in range(n):
        c = law["C"][j, p * j]
        if c != 0.0:
            w[p * j] = (1.0 - law["F"][j, j]) * v[j] / c
    return w


class FlatBlocks:
    """Blocks added to a caller's DiagramBuilder, standing for one Diagram.

    A Diagram nested in another costs every continuous derivative evaluation
    of the loop its own context level (about 0.6 us on the realistic servo,
    ~7 ms of its run): the sampled servo therefore adds its sensing and its
    compensator flat into one builder, and this handle keeps what callers
    used of the Diagram they replace, by the same names:
    ``HasInputPort``/``HasOutputPort``, ``GetOutputPort(name)``,
    ``GetSubsystemByName(name)`` (the named blocks) and ``get_name()``.
    An input may feed several blocks; :meth:`connect_input` and
    :meth:`export_input` wire all of them.
    """

    def __init__(self, name: str):
        self._name = name
        self._inputs: dict = {}
        self._outputs: dict = {}
        self._systems: dict = {}

    def get_name(self) -> str:
        return self._name

    def add(self, builder: DiagramBuilder, name: str, system):
        """``builder.AddNamedSystem`` that also records the block by name."""
        self._systems[name] = builder.AddNamedSystem(name, system)
        return self._systems[name]

    def take(self, name: str, port) -> None:
        """Declares that input ``name`` feeds the block input ``port``."""
        self._inputs.setdefault(name, []).append(port)

    def give(self, name: str, port) -> None:
        """Declares the block output ``port`` as output ``name``."""
        self._outputs[name] = port

    def HasInputPort(self, name: str) -> bool:
        return name in self._inputs

    def HasOutputPort(self, name: str) -> bool:
        return name in self._outputs

    def input_names(self) -> list:
        return list(self._inputs)

    def output_names(self) -> list:
        return list(self._outputs)

    def GetOutputPort(self, name: str):
        if name not in self._outputs:
            raise KeyError(
                f"{self._name} has no output '{name}'; allowed: {list(self._outputs)}"
            )
        return self._outputs[name]

    def GetSubsystemByName(self, name: str):
        if name not in self._systems:
            raise KeyError(
                f"{self._name} has no block '{name}'; allowed: {list(self._systems)}"
            )
        return self._systems[name]

    def connect_input(self, builder: DiagramBuilder, name: str, source) -> None:
        """Connects the output port ``source`` to every block input ``name`` feeds."""
        for port in self._inputs[name]:
            builder.Connect(source, port)

    def export_input(self, builder: DiagramBuilder, name: str, as_name=None) -> None:
        """Exports input ``name`` of the builder's Diagram (fanned out)."""
        first, *rest = self._inputs[name]
        index = builder.ExportInput(first, as_name or name)
        for port in rest:
            builder.ConnectInput(index, port)

    def export_all(self, builder: DiagramBuilder) -> None:
        """Exports every input and output under its own name."""
        for name in self._inputs:
            self.export_input(builder, name)
        for name, port in self._outputs.items():
            builder.ExportOutput(port, name)


class DiscreteCompensatorBlocks(FlatBlocks):
    """The blocks of a :class:`DiscreteCompensator` in a caller's builder.

    :func:`add_discrete_compensator` makes it. Inputs ``measured_state``,
    ``desired_state``, ``desired_jerk``; outputs ``voltage``,
    ``next_voltage`` (and ``next_friction``); blocks by the Diagram's names
    (``integrators``, ``computed_voltage``, ``applied_voltage``,
    ``friction_held``, ``raw_voltage``, ...). Holds the law
    (:meth:`discrete_law`) and sets the law's state in a root context.
    """

    def __init__(self, design: Design, law: dict):
        super().__init__("discrete_compensator")
        self._law = law
        self.design = design
        self.sample_period = float(law["period"])
        self.delay = int(law["delay"])
        self.num_states = law["p"] * law["n"]
        self._integ = self._hold = self._pipe = self._friction_hold = None

    def discrete_law(self) -> dict:
        """The law's matrices and parameters (see :func:`discrete_law`)."""
        return {
            k: (v.copy() if isinstance(v, np.ndarray) else v)
            for k, v in self._law.items()
        }

    def set_law_state(self, diagram_context, w, r, a=None) -> None:
        """Sets ``w``, ``r`` (and ``a`` for d = 1) in a root context."""
        ctx = self._integ.GetMyMutableContextFromRoot(diagram_context)
        ctx.SetDiscreteState(np.asarray(w, dtype=float))
        hctx = self._hold.GetMyMutableContextFromRoot(diagram_context)
        hctx.SetDiscreteState(np.asarray(r, dtype=float))
        if self._pipe is not None:
            pctx = self._pipe.GetMyMutableContextFromRoot(diagram_context)
            pctx.SetDiscreteState(np.asarray(r if a is None else a, dtype=float))

    def set_state(self, diagram_context, w_continuous) -> None:
        """Starts in balance from the continuous compensator's holding state.

        ``w_continuous`` is what
        :func:`drake_ff.systems.compensator.holding_state` gives (so the
        closed loop's "held" start works unchanged): the voltage it outputs at
        rest, ``k0 w_1`` per joint, is put in the pipe (``r``, ``a``) and the
        integrators are set so that the sampled law outputs the same voltage.
        """
        wc = np.asarray(w_continuous, dtype=float)
        n, p = self._law["n"], self._law["p"]
        v = np.array([d.k0 * wc[p * j] for j, d in enumerate(self.design)])
        if n and not len(wc):
            v = np.zeros(n)
        self.set_law_state(diagram_context, holding_state(self._law, v), v, v)


def add_discrete_compensator(
    b: DiagramBuilder, design: Design, law: dict, *, friction_values=None
) -> DiscreteCompensatorBlocks:
    """Adds the compensator's blocks (:class:`DiscreteCompensator`) to ``b``.

    ``law`` is :func:`discrete_law`'s for ``design``. The sampled inputs
    ``y_k`` are not gathered by a Multiplexer of their own: each block that
    reads them (the integrators' and the law's input Multiplexers, the
    friction ramp's) takes ``measured_state``, ``desired_state`` and
    ``desired_jerk`` directly (the same numbers, one block fewer).

    ``friction_values`` (n x K, :func:`friction_schedule`'s, for the
    trajectory the servo runs): the friction feedforward and its hold are
    then TrajectorySources of those values (``friction_feedforward``,
    ``friction_held``), not the ramp's blocks and a ZeroOrderHold.
    """
    blocks = DiscreteCompensatorBlocks(design, law)
    n, p, period = law["n"], law["p"], law["period"]
    # [y; u; u_raw]: the back-calculation Ed (u - u_raw) as two columns
    # of the integrators' input matrix (no separate subtraction block).
    int_in = blocks.add(b, "integrator_inputs", Multiplexer([3 * n, 3 * n, n, n, n]))
    for k, name in enumerate(("measured_state", "desired_state", "desired_jerk")):
        blocks.take(name, int_in.get_input_port(k))
    integ = blocks.add(
        b,
        "integrators",
        LinearSystem(
            law["Ad"],
            np.hstack([law["Bd"], law["Ed"], -law["Ed"]]),
            np.eye(p * n),
            np.zeros((p * n, 9 * n)),
            period,
        ),
    )
    b.Connect(int_in.get_output_port(), integ.get_input_port())
    hold = blocks.add(b, "computed_voltage", ZeroOrderHold(period, n))
    with_friction = bool(np.any(law["friction_gain"]))
    sizes = [p * n, 3 * n, 3 * n, n, n] + ([n] if with_friction else [])
    if with_friction and law["delay"]:
        sizes.append(n)
    raw_in = blocks.add(b, "law_inputs", Multiplexer(sizes))
    b.Connect(integ.get_output_port(), raw_in.get_input_port(0))
    for k, name in enumerate(("measured_state", "desired_state", "desired_jerk")):
        blocks.take(name, raw_in.get_input_port(1 + k))
    b.Connect(hold.get_output_port(), raw_in.get_input_port(4))
    gains = [law["C"], law["D"], law["F"]]
    fric = None
    fric_held = None
    friction_hold = None
    if with_friction and friction_values is not None:
        fric, fric_held = _add_friction_values(
            blocks, b, law, friction_values, law["delay"]
        )
    elif with_friction:
        fric = _add_friction(blocks, b, law)
        if law["delay"]:
            friction_hold = blocks.add(b, "friction_held", ZeroOrderHold(period, n))
            b.Connect(fric, friction_hold.get_input_port())
            fric_held = friction_hold.get_output_port()
    if with_friction:
        b.Connect(fric, raw_in.get_input_port(5))
        gains.append(np.eye(n))
        if fric_held is not None:
            # f_{k-1}, the friction feedforward in the pipe: out of F r_k.
            b.Connect(fric_held, raw_in.get_input_port(6))
            gains.append(-law["F"])
    raw = blocks.add(b, "raw_voltage", MatrixGain(np.hstack(gains)))
    b.Connect(raw_in.get_output_port(), raw.get_input_port())
    u = raw.get_output_port()
    if np.all(np.isfinite(law["limit"])):
        lim = np.asarray(law["limit"], dtype=float)
        clip = blocks.add(b, "saturation", Saturation(-lim, lim))
        b.Connect(u, clip.get_input_port())
        u = clip.get_output_port()
    b.Connect(u, int_in.get_input_port(3))
    b.Connect(raw.get_output_port(), int_in.get_input_port(4))
    b.Connect(u, hold.get_input_port())
    out = hold.get_output_port()
    pipe = None
    if law["delay"]:
        pipe = blocks.add(b, "applied_voltage", ZeroOrderHold(period, n))
        b.Connect(hold.get_output_port(), pipe.get_input_port())
        out = pipe.get_output_port()
    blocks.give("voltage", out)
    # Read at t_k (before the update): the voltage applied on [t_k,
    # t_{k+1}), u_k for d = 0, r_k = u_{k-1} for d = 1 (a model-based
    # observer's input).
    blocks.give("next_voltage", hold.get_output_port() if law["delay"] else u)
    if fric is not None:
        # The friction feedforward inside next_voltage (held one sample
        # for d = 1): a friction-free model must not see it.
        blocks.give("next_friction", fric_held if law["delay"] else fric)
    blocks._integ, blocks._hold = integ, hold
    blocks._pipe, blocks._friction_hold = pipe, friction_hold
    return blocks


class DiscreteCompensator(Diagram):
    """The sampled compensator at period h, built from Drake's C++ blocks.

    .. pydrake_system::

        name: DiscreteCompensator
        input_ports:
        - measured_state
        - desired_state
        - desired_jerk
        output_ports:
        - voltage
        - next_voltage
        - next_friction (with the friction feedforward)

    Ports as :class:`~drake_ff.systems.compensator.RobustFeedforwardCompensator`
    (``voltage`` [V] is the held, clipped voltage applied to the motors), and
    ``next_voltage`` [V]: read at a sample instant ``t_k`` (before Drake's
    update there), the voltage the motors will get on ``[t_k, t_{k+1})``
    (``u_k`` for d = 0, ``r_k = u_{k-1}`` for d = 1), what a motor-model
    observer integrates its prediction with; ``next_friction`` [V] the
    friction feedforward inside it (``f_k``, or ``f_{k-1}`` for d = 1).

    Blocks (:func:`add_discrete_compensator`; the sampled servo adds the
    same blocks flat into its own builder): a discrete LinearSystem (the
    integrators ``w``: input ``[y; u; u_raw]`` with the matrix ``[Bd, Ed,
    -Ed]``, output ``w``), a MatrixGain forming ``u_raw = C w + D y + F r``
    from ``[w; y; r]`` (with the friction feedforward ``+ f_k - F f_{k-1}``
    from ``[f_k; f_{k-1}]``), a Saturation, and one ZeroOrderHold (state ``r``) or
    two in series (``r`` then ``a``) for d = 1. Drake computes every
    discrete update at ``t_k`` from the values before the update, which is
    exactly the order of the module's difference equations; ``u_raw`` and
    ``u`` are evaluated only at the sample instants that use them.

    Args:
        design: the verified continuous design.
        period: sample period h [s].
        delay: computation delay in samples (0 or 1).
        method: "emulated" or "discrete".
        feedback: False drops the mu loop.
        voltage_limit: per joint limit [V] or None.
        anti_windup_time_constant: T_t [s].
        anti_windup: False: no back-calculation (for comparison).
        delay_pole: s-plane pole of the discrete design's delay state [1/s].
        preview: advance the feedforward to the middle of its hold interval.
        friction: ``(T_up, T_down, v_s)`` for the Coulomb feedforward, or None.
    """

    def __init__(
        self,
        design: Design,
        period: float,
        *,
        delay: int = 0,
        method: str = "emulated",
        feedback: bool = True,
        voltage_limit=None,
        anti_windup_time_constant: float = ANTI_WINDUP_TIME_CONSTANT,
        anti_windup: bool = True,
        delay_pole=None,
        preview: bool = True,
        friction=None,
    ):
        super().__init__()
        law = discrete_law(
            design,
            period,
            delay=delay,
            method=method,
            feedback=feedback,
            voltage_limit=voltage_limit,
            anti_windup_time_constant=anti_windup_time_constant,
            anti_windup=anti_windup,
            delay_pole=delay_pole,
            preview=preview,
            friction=friction,
        )
        self._law = law
        self.design, self.sample_period, self.delay = design, float(period), delay
        b = DiagramBuilder()
        blocks = add_discrete_compensator(b, design, law)
        blocks.export_all(b)
        b.BuildInto(self)
        self.set_name("discrete_compensator")
        self._blocks = blocks
        self._integ, self._hold = blocks._integ, blocks._hold
        self._pipe, self._friction_hold = blocks._pipe, blocks._friction_hold
        self.num_states = blocks.num_states

    def discrete_law(self) -> dict:
        """The law's matrices and parameters (see :func:`discrete_law`)."""
        return self._blocks.discrete_law()

    def set_law_state(self, diagram_context, w, r, a=None) -> None:
        """Sets ``w``, ``r`` (and ``a`` for d = 1) in a root context."""
        self._blocks.set_law_state(diagram_context, w, r, a)

    def set_initial_state(self, root_context, voltage) -> None:
        """The held start (the contract of drake_ff.systems.controller)."""
        from drake_ff.systems.controller import hold_by_design

        hold_by_design(self, self.design, root_context, voltage)

    def set_state(self, diagram_context, w_continuous) -> None:
        """Starts in balance from the continuous compensator's holding state
        (:meth:`DiscreteCompensatorBlocks.set_state`)."""
        self._blocks.set_state(diagram_context, w_continuous)
