"""Gain design by the paper's procedure: numpy only, no Drake.

Per joint the DC motor with its load is the 3rd-order model of the paper's eq.
(31), state ``x = [theta, theta', theta'']`` (joint side, SI units)::

    A = [[0, 1, 0], [0, 0, 1], [0, -a1, -a2]],   B = [0, 0, b]^T
    a1 = (R Bm + Km Kb) / (Jm L),  a2 = R/L + Bm/Jm,  b = Km / (|G| Jm L)

(eq. 31 of the paper prints B as a 2-row matrix; it is ``[0, 0, b]^T``).

Inner loop (eq. 3): ``u = -K x + k0 v`` with characteristic polynomial
``s^3 + (a2 + b K3) s^2 + (a1 + b K2) s + b K1``; unit DC gain from ``v`` to
``theta`` needs ``k0 = K1``.

Outer loop (eqs. 12-23): with the disturbance model
``beta(s) = s^p - b1 s^(p-1) - ... - bp`` (eq. 14) and ``s = -mu Z``, the
closed-loop characteristic polynomial of ``Lambda - psi mu`` is::

    P(s) = beta(s) [D_in(s) + g mu_z(s)] + g mu_y(s),    g = b k0

where ``D_in`` is the inner polynomial, ``mu_z(s) = mu_z1 + mu_z2 s + mu_z3 s^2``
(the three gains on ``z``) and ``mu_y(s) = mu_y1 + mu_y2 s + ...`` (the ``p``
gains on ``y'`` and its derivatives). Dividing the requested ``P`` by ``beta``
therefore gives the gains exactly: the remainder is ``g mu_y`` and the quotient
is ``D_in + g mu_z``. No matrix inversion and no iterative pole placement is
involved, repeated poles are fine, and every design is verified afterwards by
the characteristic polynomials of the actual matrices.

Order of ``mu`` (here, in the JSON and on the command line): the ``p``
coefficients on ``y', y'', ...`` (the tracking error and its derivatives) first,
then the three on ``z``. For ``p = 1`` that is the paper's Table 2 order
``[mu_1, mu_2, mu_3, mu_4]``.

A consequence (docs/design.md, "A property of the design"): the total feedback on
the tracking error, ``K + k0 mu_z`` on the state and ``k0 mu_y`` on the
integrals, depends on the quotient and remainder of ``P`` alone, so the
nominal closed loop has exactly the outer poles, and the inner poles only
choose how the same controller is split into K and mu.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from drake_ff.errors import ConfigError, DesignError
from drake_ff.robots.motors import MotorParameters, MotorSet

#: Relative tolerance of the characteristic-polynomial verification.
VERIFY_RTOL = 1e-9


@dataclass(frozen=True)
class MotorModel:
    """The linear 3rd-order motor model of one joint (paper eq. 31)."""

    a1: float  # [1/s^2]
    a2: float  # [1/s]
    b: float  # [rad/(V s^3)]

    @classmethod
    def from_parameters(cls, m: MotorParameters) -> MotorModel:
        jm, bm, r, ll = m.rotor_inertia, m.viscous_friction, m.resistance, m.inductance
        km, kb, g = m.torque_constant, m.back_emf_constant, m.gear_ratio
        return cls(
            a1=(r * bm + km * kb) / (jm * ll),
            a2=r / ll + bm / jm,
            b=km / (g * jm * ll),
        )

    @property
    def A(self) -> np.ndarray:
        return np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [0.0, -self.a1, -self.a2]])

    @property
    def B(self) -> np.ndarray:
        return np.array([[0.0], [0.0], [self.b]])


def check_poles(poles, count: int, what: str) -> np.ndarray:
    """Validates a requested pole set and returns it as a complex array.

    Allowed: exactly ``count`` finite poles, each with a strictly negative real
    part, complex poles in conjugate pairs (repeated poles are fine).

    Raises:
        DesignError: naming the set, the offending value and what is allowed.
    """
    try:
        p = np.asarray(poles, dtype=complex).reshape(-1)
    except (TypeError, ValueError):
        raise DesignError(f"{what}: {poles!r} is not a list of numbers") from None
    if p.size != count:
        raise DesignError(
            f"{what}: {p.size} poles given ({_fmt(p)}); allowed: exactly {count}"
        )
    if not np.all(np.isfinite(p)):
        raise DesignError(f"{what}: poles {_fmt(p)} are not all finite")
    for z in p:
        if not z.real < 0.0:
            raise DesignError(
                f"{what}: pole {_fmt([z])} is not in the open left half-plane; "
                "allowed: real part < 0"
            )
    scale = max(1.0, float(np.max(np.abs(p))))
    remaining = list(p)
    while remaining:
        z = remaining.pop(0)
        if abs(z.imag) <= 1e-12 * scale:
            continue
        j = (
            int(np.argmin([abs(w - np.conj(z)) for w in remaining]))
            if remaining
            else -1
        )
        if j < 0 or abs(remaining[j] - np.conj(z)) > 1e-9 * scale:
            raise DesignError(
                f"{what}: complex pole {_fmt([z])} has no conjugate partner; "
                "allowed: complex poles in conjugate pairs"
            )
        remaining.pop(j)
    return p


def _fmt(poles) -> str:
    parts = []
    for z in np.asarray(poles, dtype=complex).reshape(-1):
        parts.append(f"{z.real:g}" if z.imag == 0 else f"{z.real:g}{z.imag:+g}j")
    return "[" + ", ".join(parts) + "]"


def real_poly(poles) -> np.ndarray:
    """Monic characteristic polynomial (highest power first) of a pole set."""
    return np.real(np.poly(np.asarray(poles, dtype=complex)))


def scaled_mismatch(coeffs, reference) -> float:
    """Relative mismatch of two monic polynomials of the same degree.

    The variable is scaled by ``w = |c_n|^(1/n)`` of the reference (the
    geometric mean of its root magnitudes) so that every coefficient is of
    order one, then the largest coefficient difference is divided by the
    largest reference coefficient. This is the "relative" of the 1e-9
    verification: unscaled coefficients span many decades (1 to 1e9).
    """
    c = np.asarray(coeffs, dtype=float)
    r = np.asarray(reference, dtype=float)
    n = r.size - 1
    w = abs(r[-1]) ** (1.0 / n) if r[-1] != 0 else 1.0
    powers = w ** -np.arange(n + 1)
    cs, rs = c * powers, r * powers
    return float(np.max(np.abs(cs - rs)) / np.max(np.abs(rs)))


def charpoly(M) -> np.ndarray:
    """Characteristic polynomial of a square matrix, computed after balancing.

    The state of the outer loop mixes an integral of radians with radians per
    second squared, so its matrices are badly scaled; a diagonal similarity
    (powers of the typical pole magnitude) makes the eigenvalue computation
    behind ``np.poly`` accurate without changing the polynomial.
    """
    M = np.asarray(M, dtype=float)
    n = M.shape[0]
    w = max(1.0, float(np.max(np.abs(np.linalg.eigvals(M)))))
    T = np.diag(w ** -np.arange(n, dtype=float))
    Tinv = np.diag(w ** np.arange(n, dtype=float))
    return np.real(np.poly(T @ M @ Tinv))


def augmented_pair(model: MotorModel, K, k0: float, b_coeffs) -> tuple:
    """The outer-loop pair (Lambda, psi) of eqs. (17)-(22).

    ``Z = [y', y'', ..., y'^(p-1), z]`` with ``z`` the 3-vector of eq. (12).
    """
    p = len(b_coeffs)
    Acl = model.A - model.B @ np.atleast_2d(np.asarray(K, dtype=float))
    n = p + 3
    Lam = np.zeros((n, n))
    for i in range(p - 1):
        Lam[i, i + 1] = 1.0
    # Row p-1: y'^(p) = sum_j b_j y'^(p-j) + c z   (eq. 16).
    for j, bj in enumerate(b_coeffs, start=1):
        Lam[p - 1, p - j] = bj
    Lam[p - 1, p] = 1.0
    Lam[p:, p:] = Acl
    psi = np.zeros((n, 1))
    psi[p:, :] = model.B * k0
    return Lam, psi


def is_controllable(Lam, psi, rtol: float = 1e-10) -> bool:
    """PBH test: rank [s I - Lambda, psi] = n at every eigenvalue of Lambda.

    The rank is judged on the scaled matrix (see :func:`charpoly`), relative to
    its largest singular value.
    """
    n = Lam.shape[0]
    w = max(1.0, float(np.max(np.abs(np.linalg.eigvals(Lam)))))
    T = np.diag(w ** -np.arange(n, dtype=float))
    Tinv = np.diag(w ** np.arange(n, dtype=float))
    Ls, ps = T @ Lam @ Tinv, T @ psi
    for lam in np.linalg.eigvals(Ls):
        M = np.hstack([lam * np.eye(n) - Ls, ps])
        sv = np.linalg.svd(M, compute_uv=False)
        if sv[-1] <= rtol * max(sv[0], 1.0):
            return False
    return True


@dataclass
class JointDesign:
    """The verified gains of one joint.

    ``K`` [V/rad, V s/rad, V s^2/rad], ``k0`` [-], ``mu`` in the order of the
    module docstring, ``b_coeffs`` the disturbance model ``[b1, ..., bp]``.
    """

    name: str
    motor: MotorParameters
    model: MotorModel
    K: np.ndarray
    k0: float
    mu: np.ndarray
    p: int
    b_coeffs: np.ndarray
    inner_poles: np.ndarray
    outer_poles: np.ndarray
    inner_mismatch: float = 0.0
    outer_mismatch: float = 0.0
    # The motor model the gains were computed on (``model`` is its eq. 31
    # form); None = ``motor``. It differs from ``motor`` (the simulated
    # motor's parameters) only in the rotor inertia when the design inertia
    # includes the arm: ``G^2 Jm' = G^2 Jm + M_arm``.
    design_motor: MotorParameters | None = None

    @property
    def model_motor(self) -> MotorParameters:
        """The motor the gains were designed for (``design_motor`` or ``motor``)."""
        return self.motor if self.design_motor is None else self.design_motor

    @property
    def design_inertia(self) -> float:
        """The joint-side inertia the design assumes, ``G^2 Jm'`` [kg m^2]."""
        m = self.model_motor
        return m.gear_ratio**2 * m.rotor_inertia

    @property
    def mu_y(self) -> np.ndarray:
        """The p gains on the tracking error and its derivatives."""
        return self.mu[: self.p]

    @property
    def mu_z(self) -> np.ndarray:
        """The three gains on z (error state for p = 1, b1 = 0)."""
        return self.mu[self.p :]

    @property
    def inner_coeffs(self) -> np.ndarray:
        """[alpha2, alpha1, alpha0] of s^3 + alpha2 s^2 + alpha1 s + alpha0."""
        m = self.model
        K1, K2, K3 = self.K
        return np.array([m.a2 + m.b * K3, m.a1 + m.b * K2, m.b * K1])

    @property
    def total_state_gain(self) -> np.ndarray:
        """K + k0 mu_z: the whole controller's gain on x - x_d [V per unit]."""
        return self.K + self.k0 * self.mu_z

    def matrices(self):
        """(Lambda, psi) of this design."""
        return augmented_pair(self.model, self.K, self.k0, self.b_coeffs)


def design_joint(
    motor: MotorParameters,
    *,
    outer_poles,
    inner_poles,
    p: int = 1,
    b_coeffs=None,
    design_inertia: float | None = None,
) -> JointDesign:
    """Designs and verifies one joint's K, k0 and mu.

    Args:
        motor: the joint's motor parameters (SI, ``|G|``).
        design_inertia: the joint-side inertia [kg m^2] (> 0) the gains are
            computed for, e.g. ``G^2 Jm`` plus the arm's mean ``M_jj``; None =
            the rotor's ``G^2 Jm`` (the paper). The design motor is ``motor``
            with ``Jm' = design_inertia / G^2``; ``motor`` stays the simulated one.
        outer_poles: the p + 3 poles of Lambda - psi mu [1/s].
        inner_poles: the 3 poles of A - B K [1/s].
        p: order of the disturbance model, 1 or 2.
        b_coeffs: [b1, ..., bp] of eq. (14); default zeros (a constant
            disturbance for p = 1, a ramp for p = 2).

    Raises:
        DesignError: bad pole sets, an uncontrollable pair, or a design whose
            characteristic polynomials miss the request by more than 1e-9.
    """
    name = motor.name
    if p not in (1, 2):
        raise DesignError(f"joint '{name}': p = {p!r}; allowed: 1 or 2")
    try:
        coeffs = np.zeros(p) if b_coeffs is None else np.asarray(b_coeffs, dtype=float)
    except (TypeError, ValueError):
        coeffs = None  # not numbers at all (e.g. strings from a YAML file)
    if coeffs is None or coeffs.shape != (p,) or not np.all(np.isfinite(coeffs)):
        shown = b_coeffs.tolist() if isinstance(b_coeffs, np.ndarray) else b_coeffs
        raise DesignError(
            f"joint '{name}': b_coeffs = {shown!r}; allowed: {p} finite "
            f"number(s), one per order of the disturbance model (p = {p})"
        )
    b_coeffs = coeffs
    inner = check_poles(inner_poles, 3, f"joint '{name}': inner_poles")
    outer = check_poles(outer_poles, p + 3, f"joint '{name}': outer_poles")
    design_motor = None
    if design_inertia is not None:
        J = float(design_inertia)
        if not (math.isfinite(J) and J > 0):
            raise DesignError(
                f"joint '{name}': design inertia = {design_inertia!r}; allowed: a "
                "finite number > 0 [kg m^2] (joint side)"
            )
        design_motor = dataclasses.replace(motor, rotor_inertia=J / motor.gear_ratio**2)
    model = MotorModel.from_parameters(motor if design_motor is None else design_motor)

    alpha = real_poly(inner)  # [1, alpha2, alpha1, alpha0]
    K = np.array(
        [
            alpha[3] / model.b,
            (alpha[2] - model.a1) / model.b,
            (alpha[1] - model.a2) / model.b,
        ]
    )
    k0 = float(K[0])
    g = model.b * k0

    Lam, psi = augmented_pair(model, K, k0, b_coeffs)
    if not is_controllable(Lam, psi):
        raise DesignError(
            f"joint '{name}': the pair (Lambda, psi) is not controllable "
            f"(b k0 = {g:g}); the inner loop must have no pole at 0 so that "
            "k0 = K1 is not 0"
        )

    P = real_poly(outer)
    beta = np.concatenate([[1.0], -b_coeffs])
    quotient, remainder = np.polydiv(P, beta)
    # remainder = g mu_y(s); quotient = D_in(s) + g mu_z(s), both highest power first.
    rem = np.zeros(p)
    rem[p - remainder.size :] = remainder if remainder.size <= p else remainder[-p:]
    mu_y = rem[::-1] / g
    mu_z = (quotient[::-1][:3] - alpha[::-1][:3]) / g
    mu = np.concatenate([mu_y, mu_z])

    result = JointDesign(
        name=name,
        motor=motor,
        model=model,
        K=K,
        k0=k0,
        mu=mu,
        p=p,
        b_coeffs=b_coeffs,
        inner_poles=inner,
        outer_poles=outer,
        design_motor=design_motor,
    )
    verify_joint(result)
    return result


def outer_closed_loop(d: JointDesign) -> np.ndarray:
    """Lambda - psi mu."""
    Lam, psi = d.matrices()
    return Lam - psi @ d.mu.reshape(1, -1)


def verify_joint(d: JointDesign, rtol: float = VERIFY_RTOL) -> None:
    """Checks both loops' characteristic polynomials; sets the mismatches.

    Raises:
        DesignError: when either polynomial misses its request by more than
            ``rtol`` (see :func:`scaled_mismatch`).
    """
    inner_cl = d.model.A - d.model.B @ d.K.reshape(1, 3)
    d.inner_mismatch = scaled_mismatch(charpoly(inner_cl), real_poly(d.inner_poles))
    d.outer_mismatch = scaled_mismatch(
        charpoly(outer_closed_loop(d)), real_poly(d.outer_poles)
    )
    for what, err in (("inner", d.inner_mismatch), ("outer", d.outer_mismatch)):
        if not err <= rtol:
            raise DesignError(
                f"joint '{d.name}': the {what} closed-loop characteristic polynomial "
                f"misses the requested poles by {err:.3g} (relative); allowed: "
                f"<= {rtol:g}. The pole set may be too badly conditioned."
            )


def gains_from_table(
    motor: MotorParameters, K, mu, *, p: int = 1, b_coeffs=None
) -> JointDesign:
    """A JointDesign from given gains (e.g. the paper's Tables 1-2), k0 = K1.

    The poles are the ones the gains imply under ``motor``; they are not
    checked for stability here (see :func:`is_stable`).
    """
    model = MotorModel.from_parameters(motor)
    K = np.asarray(K, dtype=float).reshape(3)
    mu = np.asarray(mu, dtype=float).reshape(p + 3)
    b_coeffs = np.zeros(p) if b_coeffs is None else np.asarray(b_coeffs, dtype=float)
    k0 = float(K[0])
    d = JointDesign(
        name=motor.name,
        motor=motor,
        model=model,
        K=K,
        k0=k0,
        mu=mu,
        p=p,
        b_coeffs=b_coeffs,
        inner_poles=np.linalg.eigvals(model.A - model.B @ K.reshape(1, 3)),
        outer_poles=np.array([]),
    )
    d.outer_poles = np.linalg.eigvals(outer_closed_loop(d))
    return d


def is_stable(poles) -> bool:
    """True when every pole has a strictly negative real part."""
    return bool(np.all(np.real(poles) < 0.0))


# --- The default design -------------------------------------------------------


@dataclass
class PoleChoice:
    """A joint's requested poles [1/s] and the reason for them."""

    outer: list
    inner: list
    reason: str = ""


#: The name of the design rule a robot without a design file gets.
MOTOR_RULE = "motor-rule"
#: The bandwidth [1/s] the motor rule keeps its second pole within: a loop
#: crossing over near it keeps about 1 ms of delay margin (the certificate's
#: target) with the phase the slow poles leave.
RULE_BANDWIDTH = 300.0
#: The motor rule's slow poles sit at this fraction of its second pole.
RULE_SLOW_FRACTION = 0.2


def motor_rule_poles(motor: MotorParameters, p: int = 1) -> list:
    """Outer poles [1/s] relative to the motor's own model (no design file).

    The fast pole at the motor's electrical pole ``-R/L`` (the controller does
    not have to move it), the second at ``-min(R/L, RULE_BANDWIDTH)``, and
    ``p + 1`` slow poles at ``RULE_SLOW_FRACTION`` of the second's magnitude
    (spread by 0.9-1.1 for p = 2 so that none is repeated three times). On a
    motor with R/L = 400 1/s that gives ``[-400, -300, -60, -60]``, the
    shape of the default robot's hand-tuned robust preset.
    """
    fast = motor.resistance / motor.inductance
    second = min(fast, RULE_BANDWIDTH)
    slow = RULE_SLOW_FRACTION * second
    tail = [-slow, -slow] if p == 1 else [-0.9 * slow, -slow, -1.1 * slow]
    return [-fast, -second, *tail]


def resolve_preset(motors: MotorSet, preset=None):
    """The Preset that gives a motor set's default poles, or None for the rule.

    Args:
        motors: the motor set (its robot's design file has the presets).
        preset: a Preset, a preset name, :data:`MOTOR_RULE`, or None (the
            robot's default preset; the motor rule without a design file).

    Raises:
        DesignError: a named preset the robot has not.
    """
    from drake_ff.robots import robot_of

    if preset is not None and not isinstance(preset, str):
        return preset
    if preset == MOTOR_RULE:
        return None
    presets = robot_of(motors).presets
    if presets is None:
        if preset is not None:
            raise DesignError(
                f"controller.preset = {preset!r}, but robot "
                f"'{robot_of(motors).name}' has no design file; allowed: null "
                f"or {MOTOR_RULE!r} (the rule relative to each motor's model)"
            )
        return None
    try:
        return presets.get(preset)
    except ConfigError as e:
        raise DesignError(str(e)) from None


def default_poles(
    motor: MotorParameters, p: int = 1, *, joint: int, preset=None
) -> PoleChoice:
    """The default pole choice of one joint.

    Args:
        motor: the joint's motor.
        p: the disturbance-model order.
        joint: the joint's index in the preset's lists.
        preset: a Preset of the robot's design file (its file says how its
            poles were chosen), or None: :func:`motor_rule_poles`.
    """
    if preset is None:
        outer = motor_rule_poles(motor, p)
        return PoleChoice(
            outer=outer,
            inner=inner_poles_for(outer),
            reason=(
                f"{MOTOR_RULE}: fast pole at the electrical pole R/L = "
                f"{motor.resistance / motor.inductance:.4g} 1/s, second within "
                f"{RULE_BANDWIDTH:g} 1/s, slow poles at {RULE_SLOW_FRACTION:g}x "
                "the second"
            ),
        )
    rows = preset.poles(p)
    if not 0 <= joint < len(rows):
        raise DesignError(
            f"joint '{motor.name}': preset {preset.name!r} has poles for "
            f"{len(rows)} joints; give outer_poles"
        )
    outer = list(rows[joint])
    return PoleChoice(
        outer=outer, inner=inner_poles_for(outer), reason=preset.reason(joint)
    )


def default_reasons(motors: MotorSet | None = None, preset=None) -> dict:
    """``{joint name: reason}`` of the default poles of a motor set's robot.

    Args:
        motors: the motor set (default: the default robot's).
        preset: as for :func:`resolve_preset`.
    """
    from drake_ff.robots import load_motors

    motors = load_motors() if motors is None else motors
    chosen = resolve_preset(motors, preset)
    return {
        m.name: default_poles(m, joint=j, preset=chosen).reason
        for j, m in enumerate(motors)
    }


def __getattr__(name):
    # DEFAULT_REASONS: why each joint's default poles are where they are (the
    # default robot's default preset, read from its design file on first use).
    if name == "DEFAULT_REASONS":
        return default_reasons()
    raise AttributeError(f"module 'drake_ff.design' has no attribute {name!r}")


def inner_poles_for(outer) -> list:
    """Inner poles that split the controller into K and mu well conditioned.

    Three real poles at half the magnitude of the slowest outer pole (the
    paper's rule: outer poles to the left of the inner ones), spread by a
    factor 0.8-1.25 so that none is repeated. (For outer poles all at one
    point, as in the 0.1.0 design, that is half the common magnitude.)
    """
    w = float(np.min(np.abs(np.asarray(outer, dtype=complex))))
    return [-0.5 * w * k for k in (0.8, 1.0, 1.25)]


@dataclass
class Design:
    """The verified design of all joints.

    ``source`` says where the gains came from ("the configuration's design
    section", or a design file's path), so that a run's summary records the
    design that ran, not the configuration's section it did not use.
    """

    joints: list[JointDesign] = field(default_factory=list)
    source: str = "the configuration's design section"
    # How the design was chosen (preset, poles' source, inertia rule), if known.
    info: dict = field(default_factory=dict)

    @property
    def p(self) -> int:
        return self.joints[0].p

    def __iter__(self):
        return iter(self.joints)

    def __len__(self) -> int:
        return len(self.joints)

    def __getitem__(self, i) -> JointDesign:
        return self.joints[i]

    def to_json(self) -> dict:
        """The design as JSON-ready data (see the module docstring for mu)."""
        return {
            "mu_order": "coefficients on y' and its derivatives (p of them), "
            "then the three on z",
            **({"choice": dict(self.info)} if self.info else {}),
            "joints": [joint_to_json(d) for d in self.joints],
        }


def _pairs(poles) -> list:
    return [[float(np.real(z)), float(np.imag(z))] for z in np.asarray(poles, complex)]


def motor_to_json(m: MotorParameters) -> dict:
    """The model parameters of a motor, as in the design JSON (SI units)."""
    return {
        "R": m.resistance,
        "L": m.inductance,
        "Km": m.torque_constant,
        "Kb": m.back_emf_constant,
        "Jm": m.rotor_inertia,
        "Bm": m.viscous_friction,
        "G": m.gear_ratio,
    }


def joint_to_json(d: JointDesign) -> dict:
    """One joint as JSON: ``motor`` is the simulated motor, ``design_motor``
    the model the gains were computed on (same keys; they differ in ``Jm``
    when the design inertia includes the arm)."""
    return {
        "name": d.name,
        "motor": motor_to_json(d.motor),
        "design_motor": motor_to_json(d.model_motor),
        "design_inertia_kg_m2": d.design_inertia,
        "rotor_reflected_inertia_kg_m2": d.motor.gear_ratio**2 * d.motor.rotor_inertia,
        "model": dataclasses.asdict(d.model),
        "K": d.K.tolist(),
        "k0": d.k0,
        "mu": d.mu.tolist(),
        "p": d.p,
        "b": d.b_coeffs.tolist(),
        "inner_poles": _pairs(d.inner_poles),
        "outer_poles": _pairs(d.outer_poles),
        "inner_mismatch": d.inner_mismatch,
        "outer_mismatch": d.outer_mismatch,
    }


def design_all(
    motors: MotorSet,
    *,
    p: int = 1,
    outer_poles: Sequence | None = None,
    inner_poles: Sequence | None = None,
    b_coeffs=None,
    design_inertia: Sequence | None = None,
    preset=None,
) -> Design:
    """Designs every joint.

    Args:
        motors: the nominal (simulated) motor set.
        p: disturbance-model order (1 or 2), all joints.
        outer_poles: per joint a list of p + 3 poles, or None for the preset's.
        inner_poles: per joint a list of 3 poles, or None for
            :func:`inner_poles_for` of the outer poles.
        b_coeffs: per joint [b1..bp], or None (zeros).
        design_inertia: per joint the joint-side inertia [kg m^2] the gains
            are computed for (None, or None for a joint: the rotor's G^2 Jm).
            The preset's rule ("rotor+arm-mean") needs the arm, so it is
            applied by :func:`drake_ff.sim.closed_loop.design_for`, not here.
        preset: the design preset whose poles are the default: a Preset, its
            name, :data:`MOTOR_RULE`, or None (the robot's default preset,
            :func:`resolve_preset`).
    """
    n = len(motors)
    chosen = resolve_preset(motors, preset) if outer_poles is None else None
    for label, given in (
        ("outer_poles", outer_poles),
        ("inner_poles", inner_poles),
        ("design_inertia", design_inertia),
    ):
        if given is not None and len(given) != n:
            raise DesignError(
                f"{label}: {len(given)} joint entries; allowed: exactly {n}, one "
                "list of poles per joint"
            )
    joints = []
    for j, m in enumerate(motors):
        outer = (
            default_poles(m, p, joint=j, preset=chosen).outer
            if outer_poles is None
            else outer_poles[j]
        )
        if inner_poles is not None:
            inner = inner_poles[j]
        else:
            inner = inner_poles_for(
                check_poles(outer, p + 3, f"joint '{m.name}': outer_poles")
            )
        bj = None if b_coeffs is None else b_coeffs[j]
        joints.append(
            design_joint(
                m,
                outer_poles=outer,
                inner_poles=inner,
                p=p,
                b_coeffs=bj,
                design_inertia=None if design_inertia is None else design_inertia[j],
            )
        )
    return Design(joints=joints)


#: The methods of :func:`zoh_discretize`.
ZOH_METHODS = ("expm", "series")


def zoh_discretize(A, B, period: float, *, method: str = "expm"):
    """``(Ad, Bd)`` of ``x' = A x + B u`` for ``u`` held over ``period`` [s].

    Exact for piecewise-constant inputs (zero-order hold): the exponential of
    the augmented matrix ``[[A, B], [0, 0]] period``, whose top blocks are
    ``Ad = exp(A h)`` and ``Bd = int_0^h exp(A s) ds B``.

    Args:
        A, B: the continuous system (``B`` is reshaped to ``A``'s rows, so a
            single input may be given as a vector).
        period: the hold period h [s].
        method: "expm": ``scipy.signal.cont2discrete`` (scipy's Pade
            ``expm``; the sampled law and the analysis use it); "series":
            scaling and squaring of the Taylor series (order 16; about 1e-16
            relative for these small matrices), for the certificate's many
            small calls: scipy's routine has a per-call overhead that
            dominates for a 4 x 4 matrix, which this one avoids.

    Raises:
        DesignError: an unknown method.
    """
    A = np.atleast_2d(np.asarray(A, dtype=float))
    B = np.asarray(B, dtype=float).reshape(A.shape[0], -1)
    if method == "expm":
        from scipy.signal import cont2discrete

        Ad, Bd, *_ = cont2discrete(
            (A, B, np.eye(A.shape[0]), 0.0), period, method="zoh"
        )
        return Ad, Bd
    if method != "series":
        raise DesignError(
            f"zero-order hold method = {method!r}; allowed: {', '.join(ZOH_METHODS)}"
        )
    ns, nu = A.shape[0], B.shape[1]
    M = np.zeros((ns + nu, ns + nu))
    M[:ns, :ns], M[:ns, ns:] = A * period, B * period
    norm = float(np.max(np.sum(np.abs(M), axis=0)))
    squarings = max(0, int(math.ceil(math.log2(norm))) + 1) if norm > 0 else 0
    X = M / 2.0**squarings
    E = np.eye(ns + nu)
    for k in range(16, 0, -1):
        E = np.eye(ns + nu) + (X @ E) / k
    for _ in range(squarings):
        E = E @ E
    return E[:ns, :ns], E[:ns, ns:]
