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
system's
:meth:`~drake_ff.systems.discrete_compensator.DiscreteCompensator.discrete_law`)
as a :class:`SampledLaw` of plain numpy arrays; :func:`step_law` is the same
equations written out in numpy, the reference an exported C version must
match. This module is the maths only (numpy, no Drake);
:mod:`drake_ff.systems.discrete_compensator` builds the law from Drake's
blocks.

``f_k = f(y_k)`` is the optional Coulomb-friction feedforward (zero without
it; ``f_{k-1}`` the previous sample's, 0 at the start). Per
joint ``f_j = g_j (T_up_j max(s_j, 0) + T_down_j min(s_j, 0))`` with the
ramp ``s_j = clip(v_j / v_s, -1, 1)`` through zero speed, ``v_j`` the
previewed desired velocity ``theta_d' + tau theta_d'' + tau^2/2 theta_d'''``
(tau below), ``T_up, T_down >= 0`` the joint-side Coulomb torques [N m] of
the design's motor file (for positive and negative joint speed), ``g = R /
(|G| Km)`` [V/(N m)] the voltage that drives the current carrying that torque
at standstill, and ``v_s`` [rad/s] the ramp's half width (the law's fields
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
exactly the feedforward of its own interval, ``ff_k`` (tested). Why
``ff_{k-1}`` must not stay inside the pipe's feedback: it would feed the
feedforward back through ``F``, so that ``f`` is delivered at ``f / (1 -
F)`` in steady state (about twice the file's Coulomb voltage on joint 1 at
the realistic servo's poles, ``F = 0.495``), which the integrator has to
take back at the start and at every velocity reversal (extra current), and
``u_ff`` would lag by ``F h / (1 - F)``, about one sample.

Anti-windup (both designs, every integrator state): ``Ed`` is the output
injection that puts the eigenvalues of ``Ad - Ed C`` (per joint, restricted to
that joint's integrators) all at ``exp(-h / T_t)``. While the voltage is
clipped, ``u_k - u_raw_k = -(C w_k + ...) + V`` feeds back on the integrator
chain's output, so every state of the chain (for p = 2 both ``w`` and
``w'``) settles with time constant ``T_t`` instead of winding up. Correcting
only the last state of the chain would leave the p = 2 chain a lightly
damped double integrator while saturated.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from drake_ff.design import Design, JointDesign, real_poly, zoh_discretize
from drake_ff.errors import DesignError
from drake_ff.systems.compensator import compensator_matrices

#: Designs of the sampled law.
METHODS = ("emulated", "discrete")
#: Default back-calculation time constant [s].
ANTI_WINDUP_TIME_CONSTANT = 0.005
#: The law's inputs y_k, in words.
INPUT_LAYOUT = (
    "theta, theta', theta'', theta_d, theta_d', theta_d'', theta_d''' (n each)"
)
#: The law's state, in words.
STATE_LAYOUT = (
    "w (p n, joint-major), r (n, last computed voltage), "
    "a (n, applied voltage; d = 1 only)"
)


@dataclass(frozen=True)
class SampledLaw:
    """The sampled law's matrices and parameters (the module docstring).

    Every matrix is a plain numpy array; ``n`` joints, ``p`` integrators per
    joint, inputs ``y_k`` (7n, :data:`INPUT_LAYOUT`).
    """

    #: Sample period h [s].
    period: float
    #: Computation delay d [samples], 0 or 1.
    delay: int
    #: "emulated" or "discrete" (:data:`METHODS`).
    method: str
    n: int
    p: int
    #: The integrators' state matrix (pn x pn).
    Ad: np.ndarray
    #: The integrators' input matrix on y_k (pn x 7n).
    Bd: np.ndarray
    #: Voltage from the integrators (n x pn).
    C: np.ndarray
    #: Voltage from y_k: the state feedback and the previewed feedforward (n x 7n).
    D: np.ndarray
    #: Voltage from the pipe r_k (n x n; zero for the emulated law).
    F: np.ndarray
    #: The back-calculation anti-windup's injection (pn x n).
    Ed: np.ndarray
    #: Per joint |u| limit [V] (+inf: no clipping).
    limit: np.ndarray
    #: The feedforward's preview tau [s].
    preview_s: float
    #: Joint-side Coulomb torques [N m] of the friction feedforward (>= 0).
    friction_up: np.ndarray
    friction_down: np.ndarray
    #: ``g = R / (G Km)`` per joint [V/(N m)] (zero without the feedforward).
    friction_gain: np.ndarray
    #: The friction ramp's half width v_s [rad/s].
    friction_velocity: float
    #: The back-calculation time constant T_t [s].
    anti_windup_time_constant: float
    input_layout: str = INPUT_LAYOUT
    state_layout: str = STATE_LAYOUT

    @property
    def has_friction(self) -> bool:
        """Whether the law carries the friction feedforward f(y_k)."""
        return bool(np.any(self.friction_gain))

    def copy(self) -> SampledLaw:
        """The same law with every array copied."""
        return dataclasses.replace(
            self,
            **{
                f.name: getattr(self, f.name).copy()
                for f in dataclasses.fields(self)
                if isinstance(getattr(self, f.name), np.ndarray)
            },
        )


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
    Phi, Gam = zoh_discretize(m.A, m.B, period)
    Abeta = np.zeros((p, p))
    for i in range(p - 1):
        Abeta[i, i + 1] = 1.0
    for jj, bj in enumerate(d.b_coeffs, start=1):
        Abeta[p - 1, p - jj] += bj
    Bbeta = np.zeros((p, 1))
    Bbeta[p - 1, 0] = 1.0
    Axi, Bxi = zoh_discretize(Abeta, Bbeta, period)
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
) -> SampledLaw:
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
        the :class:`SampledLaw`.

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
        Ad, Bd = zoh_discretize(A, B, period)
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
    return SampledLaw(
        period=float(period),
        delay=int(delay),
        method=method,
        n=n,
        p=p,
        Ad=Ad,
        Bd=Bd,
        C=C,
        D=D,
        F=F,
        Ed=Ed,
        limit=limit,
        preview_s=tau,
        **_friction_entries(design, friction),
        anti_windup_time_constant=float(anti_windup_time_constant),
    )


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


def friction_voltage(law: SampledLaw, y) -> np.ndarray:
    """The friction feedforward f(y_k) [V] of the module docstring (numpy)."""
    n = law.n
    y = np.asarray(y, dtype=float)
    tau = law.preview_s
    v = y[4 * n : 5 * n] + tau * y[5 * n : 6 * n] + 0.5 * tau**2 * y[6 * n : 7 * n]
    s = np.clip(v / law.friction_velocity, -1.0, 1.0)
    return law.friction_gain * (
        law.friction_up * np.maximum(s, 0.0) + law.friction_down * np.minimum(s, 0.0)
    )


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


def step_law(law: SampledLaw, w, r, a, y, y_prev=None):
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
    u_raw = law.C @ w + law.D @ y + law.F @ r
    if law.has_friction:
        u_raw = u_raw + friction_voltage(law, y)
        if y_prev is not None:
            u_raw = u_raw - law.F @ friction_voltage(law, y_prev)
    u = np.clip(u_raw, -law.limit, law.limit)
    w_next = law.Ad @ w + law.Bd @ y + law.Ed @ (u - u_raw)
    if law.delay:
        return w_next, u, r.copy(), r.copy()
    return w_next, u, a, u


def holding_state(law: SampledLaw, voltage) -> np.ndarray:
    """Integrator state ``w`` whose law outputs ``voltage`` [V] at rest.

    At rest on a zero desired state (y = 0) with the pipe holding the same
    voltage (``r = voltage``), ``u = C w + F r``; per joint the integrator's
    equilibrium is its first state (``w' = 0`` for p = 2), so ``w_1 = (1 - F)
    voltage / C_1``.
    """
    v = np.asarray(voltage, dtype=float)
    n, p = law.n, law.p
    w = np.zeros(p * n)
    for j in range(n):
        c = law.C[j, p * j]
        if c != 0.0:
            w[p * j] = (1.0 - law.F[j, j]) * v[j] / c
    return w
