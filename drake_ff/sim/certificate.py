"""A robustness certificate per joint: does the design keep its margins on the arm?

The design places the poles of a joint on one nominal model (the rotor, or the
rotor plus the arm's mean inertia). The real joint sees the arm's inertia
``M_jj(q)`` (a range: the workspace, the trajectory, a payload) and motors
whose R, L, Km and Jm are known only to some tens of percent. The
certificate evaluates the joint's loop over all of that:

- **Cases.** A grid of the arm's inertia (``inertia_points`` values from the
  smallest, bare arm, to the largest, with ``payload_max`` at the flange; the
  design's own inertia added) times the nominal motor and every corner of the
  box (default Km +-30 %, R +-40 %, Jm +-30 %, L +-20 %; Kb moves with Km,
  one constant in SI units).
- **Loop.** Broken at the armature voltage: ``L = -u/v`` with the plant
  ``[theta, omega, i]`` (joint side, ``J = G^2 Jm + M_jj``) and the
  compensator's matrices (:func:`drake_ff.systems.compensator.compensator_matrices`),
  measured ``[theta, theta', theta'']``.
- **Figures per case.** Stability (the closed loop's eigenvalues); phase
  margin, the symmetric one ``180 - |angle L(j w_c)|`` at the worst gain
  crossover; gain margins up and down (the gain factors k > 1 and k < 1, in
  dB, at which the Nyquist curve crosses -1/k; infinite when there is none);
  delay margin (the smallest ``(angle L + 180 deg mod 360) / w_c``); the
  balanced disk margin ``alpha = 1 / max |(S - T) / 2|`` with its disk gain
  and phase margins (as python-control's ``disk_margins`` with skew 0);
  the closed loop's smallest damping ratio ``-Re(lambda) / |lambda|``.
- **Sampled.** The same cases at a sample rate (the configured one, else
  1 kHz) with the plant discretized by a zero-order hold and the sampled law
  of :func:`drake_ff.systems.discrete_law.discrete_law`, both the
  emulated (continuous gains, integrators discretized) and the discrete
  design (poles mapped ``z = exp(s h)``), with 0 and 1 sample of computation
  delay. Damping from ``log(z) / h``.

Frequency responses are evaluated from the transfer function's polynomials on
a log grid (crossings refined by Brent's method to 1e-12 relative), so a case
is cheap enough to certify a whole box of cases before every run. What it
shows for a robot's design is in that robot's design file (its reasons): for
the default robot, that the wrist needs its fast pole at the electrical pole
R/L and that at 1 kHz with a one-sample delay the discrete design keeps far
more phase margin than the emulated one.
"""

from __future__ import annotations

import functools
import itertools
import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
from scipy.optimize import brentq, minimize_scalar

from drake_ff.design import Design, JointDesign, zoh_discretize

if TYPE_CHECKING:
    from drake_ff.systems.discrete_law import SampledLaw

#: Default relative spreads of the parameter box [-].
DEFAULT_BOX = {"Km": 0.3, "R": 0.4, "Jm": 0.3, "L": 0.2}
#: Motor fields of each box parameter (Km moves Kb too).
BOX_FIELDS = {
    "Km": ("torque_constant", "back_emf_constant"),
    "R": ("resistance",),
    "Jm": ("rotor_inertia",),
    "L": ("inductance",),
}
#: Robustness targets of the continuous loop and of the sampled one.
TARGETS = {
    "phase_margin_deg": 45.0,
    "gain_margin_db": 6.0,
    "damping": 0.35,
    "delay_margin_s": 1e-3,
    "sampled_phase_margin_deg": 30.0,
    "sampled_gain_margin_db": 4.0,
}
#: Frequency grid points per decade of the margin search.
POINTS_PER_DECADE = 100


@dataclass
class Settings:
    """What the certificate covers.

    Attributes:
        payload_max: the largest payload [kg] of the inertia range (>= 0).
        box: relative spreads per parameter (``Km``, ``R``, ``Jm``, ``L``).
        inertia_points: values of the arm inertia grid (>= 2; min and max
            included, plus the design's own inertia).
        sample_rate_hz: rate of the sampled analysis [Hz] (> 0).
        delays: computation delays [samples] of the sampled analysis.
        methods: sampled-law designs ("emulated", "discrete").
        targets: see :data:`TARGETS`.
        estimator: what the sampled law measures: "exact" (the plant's
            theta, theta', theta''), or the encoder's observer, "kinematic"
            or "model" (on the design's motor model), at
            ``observer_bandwidth`` [rad/s].
        sampled_poles: ``{joint name: p + 3 poles [1/s]}``, the poles the
            discrete design places for those joints instead of the
            controller's (``deviations.sampling.outer_poles``: the sampled
            law a servo runs); the emulated law keeps the continuous gains.
    """

    payload_max: float = 2.5
    box: dict = field(default_factory=lambda: dict(DEFAULT_BOX))
    inertia_points: int = 7
    sample_rate_hz: float = 1000.0
    delays: tuple = (0, 1)
    methods: tuple = ("emulated", "discrete")
    targets: dict = field(default_factory=lambda: dict(TARGETS))
    estimator: str = "exact"
    observer_bandwidth: float = 1000.0
    sampled_poles: dict = field(default_factory=dict)
    # Per joint name its own box (from the motor file's uncertainties, the
    # default box's spread where the file gives none); a joint not named
    # here has ``box``.
    joint_boxes: dict = field(default_factory=dict)

    def box_of(self, joint: str | None = None) -> dict:
        """The relative spreads of ``joint``'s box."""
        return self.joint_boxes.get(joint, self.box)

    def corners(self, joint: str | None = None) -> list[dict]:
        """The nominal point (``{}``) and every corner of ``joint``'s box."""
        box = self.box_of(joint)
        names = [k for k, v in box.items() if v]
        out = [{}]
        for signs in itertools.product((-1.0, 1.0), repeat=len(names)):
            pairs = zip(names, signs, strict=True)
            out.append({k: 1.0 + s * box[k] for k, s in pairs})
        return out

    def to_json(self) -> dict:
        return {
            "payload_max_kg": self.payload_max,
            "box_relative": dict(self.box),
            "inertia_points": self.inertia_points,
            "sample_rate_hz": self.sample_rate_hz,
            "delays_samples": list(self.delays),
            "methods": list(self.methods),
            "targets": dict(self.targets),
            "estimator": self.estimator,
            "observer_bandwidth_rad_s": self.observer_bandwidth,
            **(
                {
                    "joint_boxes_relative": {
                        k: dict(v) for k, v in self.joint_boxes.items()
                    }
                }
                if self.joint_boxes
                else {}
            ),
            "sampled_outer_poles": {
                k: [[float(np.real(z)), float(np.imag(z))] for z in v]
                for k, v in self.sampled_poles.items()
            },
        }

    def sampled_joint(self, d: JointDesign, method: str) -> JointDesign:
        """The joint whose sampled law ``method`` is certified."""
        if method != "discrete" or d.name not in self.sampled_poles:
            return d
        from drake_ff.systems.discrete_law import with_sampled_poles

        poles = {d.name: self.sampled_poles[d.name]}
        return with_sampled_poles(Design(joints=[d]), poles).joints[0]

    def observer(self, d: JointDesign):
        """One joint's observer matrices for the sampled loop, or None."""
        from drake_ff.systems import encoder

        h = 1.0 / self.sample_rate_hz
        if self.estimator == "kinematic":
            return encoder.observer_matrices(h, self.observer_bandwidth)
        if self.estimator == "model":
            return encoder.model_observer_matrices(d.model, h, self.observer_bandwidth)
        return None


def vary_motor(motor, corner: dict):
    """The motor with each box parameter of ``corner`` scaled (``{"Km": 1.3}``)."""
    import dataclasses

    changes = {}
    for key, factor in corner.items():
        for f in BOX_FIELDS[key]:
            changes[f] = getattr(motor, f) * factor
    return dataclasses.replace(motor, **changes)


def joint_plant(motor, arm_inertia: float = 0.0):
    """(A, B, Cm) of one joint: state [theta, omega, i], measured [th, th', th'']."""
    G = motor.gear_ratio
    J = G**2 * motor.rotor_inertia + arm_inertia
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
    Cm = np.vstack([np.eye(3)[:2], A[1]])
    return A, B, Cm


def continuous_loop(d: JointDesign, motor, arm_inertia: float = 0.0):
    """``(A, B, C)`` of ``L = -u/v`` (continuous): the loop closes as ``A + B C``.

    ``u = C x`` is the compensator's voltage for the plant's and its own
    state, ``v`` the plant's input.
    """
    from drake_ff.systems.compensator import compensator_matrices

    Ap, Bv, Cm = joint_plant(motor, arm_inertia)
    Ac, Bc, Cc, Dc = compensator_matrices(Design(joints=[d]))
    Bc, Dc = Bc[:, :3], Dc[:, :3]
    nc = Ac.shape[0]
    A = np.block([[Ap, np.zeros((3, nc))], [Bc @ Cm, Ac]])
    B = np.vstack([Bv, np.zeros((nc, 1))])
    C = np.hstack([Dc @ Cm, Cc])
    return A, B, C


def sampled_law(d: JointDesign, period: float, delay: int, method: str) -> SampledLaw:
    """The one-joint sampled law (drake_ff.systems.discrete_law)."""
    from drake_ff.systems.discrete_law import discrete_law

    return discrete_law(Design(joints=[d]), period, delay=delay, method=method)


def sampled_loop(law: SampledLaw, motor, arm_inertia: float = 0.0, observer=None):
    """``(A, B, C)`` of the sampled ``L(z) = -u/v``; closes as ``A + B C``.

    State ``[x_plant (3), w (p), r (1)]``: ``v`` drives the ZOH plant, the law
    computes ``u_k = C w + D_x y + F r`` (``y = Cm x``), ``r_{k+1} = u_k``, and
    the loop's output is ``u_k`` (no delay) or ``r_k`` (one sample).

    With ``observer`` (one joint's matrices of
    :func:`drake_ff.systems.encoder.observer_matrices` or
    :func:`~drake_ff.systems.encoder.model_observer_matrices`) the law sees
    ``y = [q; C z + D q]`` instead (the angle exact: quantization is not
    linear) and the state gains the observer's prediction ``z``, updated from
    ``q`` and, for the model observer, from the voltage applied until the
    next sample (``u_k`` or ``r_k``: the controller's own signal, so the
    observer's model error against the varied plant is in the loop).
    """
    h, p, dly = law.period, law.p, law.delay
    Ap, Bv, Cm = joint_plant(motor, arm_inertia)
    Phi, Gam = zoh_discretize(Ap, Bv, h, method="series")
    no = 0 if observer is None else observer["A"].shape[0]
    ns = 3 + p + 1 + no
    ir = 3 + p
    # y = Ey X: the law's measured inputs [q, q', q''] from the loop state.
    Ey = np.zeros((3, ns))
    if observer is None:
        Ey[:, :3] = Cm
    else:
        Ey[0, 0] = 1.0
        Ey[1:, ir + 1 :] = observer["C"]
        Ey[1:, 0] += observer["D"][:, 0]
    A = np.zeros((ns, ns))
    A[:3, :3] = Phi
    A[3:ir] = law.Bd[:, :3] @ Ey
    A[3:ir, 3:ir] += law.Ad
    u_row = law.D[:, :3] @ Ey
    u_row[:, 3:ir] += law.C
    u_row[:, ir : ir + 1] += law.F
    A[ir] = u_row
    applied = np.eye(ns)[ir : ir + 1] if dly else u_row
    if observer is not None:
        A[ir + 1 :, ir + 1 :] = observer["A"]
        A[ir + 1 :, 0] += observer["B"][:, 0]
        if observer["B"].shape[1] > 1:
            A[ir + 1 :] += observer["B"][:, 1:2] @ applied
    B = np.zeros((ns, 1))
    B[:3] = Gam
    return A, B, applied


class LoopResponse:
    """``L = -C (s I - A)^-1 B`` from its polynomials; continuous or sampled.

    With the loop closing as ``A + B C``: ``1 + L = det(sI - A - BC) /
    det(sI - A)``, so the two characteristic polynomials (computed after
    balancing, :func:`drake_ff.design.charpoly`) give L and the closed loop's
    eigenvalues at once.
    """

    def __init__(self, A, B, C, period: float = 0.0):
        self.A, self.B, self.C, self.period = A, B, C, period
        self._Acl = A + B @ C
        self._eig = np.linalg.eigvals(self._Acl)

    # The polynomials only when L is evaluated: the box's sampled corners
    # need the eigenvalues alone, and two balanced characteristic
    # polynomials cost more than the eigenvalues.
    @functools.cached_property
    def den(self) -> np.ndarray:
        from drake_ff.design import charpoly

        return charpoly(self.A)

    @functools.cached_property
    def cl(self) -> np.ndarray:
        from drake_ff.design import charpoly

        return charpoly(self._Acl)

    @functools.cached_property
    def num(self) -> np.ndarray:
        return self.cl - self.den

    def __call__(self, w):
        w = np.asarray(w, dtype=float)
        s = np.exp(1j * w * self.period) if self.period else 1j * w
        return np.polyval(self.num, s) / np.polyval(self.den, s)

    def closed_loop_eigenvalues(self) -> np.ndarray:
        return self._eig


def eigen_figures(loop: LoopResponse) -> dict:
    """Stability, smallest damping and the rightmost (largest ``|z|``) eigenvalue."""
    ev = loop.closed_loop_eigenvalues()
    h = loop.period
    if h:
        stable = bool(np.all(np.abs(ev) < 1.0))
        with np.errstate(divide="ignore", invalid="ignore"):
            s = np.log(ev.astype(complex)) / h
        zeta = np.where(
            np.abs(ev) < 1e-300, 1.0, -s.real / np.maximum(np.abs(s), 1e-300)
        )
        rightmost = ev[int(np.argmax(np.abs(ev)))]
    else:
        stable = bool(np.all(ev.real < 0.0))
        zeta = -ev.real / np.maximum(np.abs(ev), 1e-300)
        rightmost = ev[int(np.argmax(ev.real))]
    return {
        "stable": stable,
        "damping": float(np.min(zeta)),
        "rightmost": [float(np.real(rightmost)), float(np.imag(rightmost))],
    }


def _summarize_stability(cases: list[dict]) -> dict:
    unstable = [c for c in cases if not c["stable"]]
    worst = min(cases, key=lambda r: r["damping"])
    return {
        "cases": len(cases),
        "stable_everywhere": not unstable,
        "unstable": [
            {k: c[k] for k in ("arm_inertia", "corner", "rightmost", "damping")}
            for c in unstable
        ],
        "worst_damping": {
            "value": worst["damping"],
            "arm_inertia": worst["arm_inertia"],
            "corner": worst["corner"],
        },
    }


def _db(k: float) -> float:
    return float(20.0 * math.log10(k))


def loop_figures(loop: LoopResponse) -> dict:
    """The margins and damping of one loop (module docstring for definitions).

    Returns:
        ``{"stable", "phase_margin_deg", "crossover_rad_s",
        "gain_margin_up_db", "gain_margin_down_db", "delay_margin_s",
        "disk_margin", "disk_gain_margin_db", "disk_phase_margin_deg",
        "damping", "rightmost"}``; infinite where there is no crossing.
    """
    h = loop.period
    eig = eigen_figures(loop)
    w_hi = math.pi / h * (1.0 - 1e-9) if h else 1e6
    w_lo = 1e-2
    n = int(POINTS_PER_DECADE * math.log10(w_hi / w_lo))
    w = np.logspace(math.log10(w_lo), math.log10(w_hi), n)
    Lw = loop(w)

    def refine(f, a, b):
        return brentq(f, a, b, xtol=1e-14, rtol=1e-13, maxiter=200)

    mag = np.abs(Lw) - 1.0
    pms, wcs, lags = [], [], []
    for i in np.flatnonzero(np.sign(mag[:-1]) != np.sign(mag[1:])):
        wc = refine(lambda x: abs(loop(x)) - 1.0, w[i], w[i + 1])
        ang = math.degrees(np.angle(loop(wc)))  # (-180, 180]
        pms.append(180.0 - abs(ang))
        wcs.append(wc)
        lags.append(math.radians((ang + 180.0) % 360.0) / wc)
    ks = []
    im = Lw.imag
    for i in np.flatnonzero(np.sign(im[:-1]) != np.sign(im[1:])):
        if Lw.real[i] >= 0 and Lw.real[i + 1] >= 0:
            continue
        wp = refine(lambda x: loop(x).imag, w[i], w[i + 1])
        v = loop(wp)
        if v.real < 0:
            ks.append(-1.0 / v.real)
    if h:
        v = loop(math.pi / h)
        if v.real < 0 and abs(v.imag) <= 1e-9 * abs(v):
            ks.append(-1.0 / v.real)
    ks = np.asarray(ks)
    up, down = ks[ks > 1.0], ks[ks < 1.0]
    k = int(np.argmin(pms)) if pms else None
    # Balanced disk margin: alpha = 1 / max |(1 - L) / (2 (1 + L))|.
    g = np.abs((1.0 - Lw) / (2.0 * (1.0 + Lw)))
    i = int(np.argmax(g))
    lo, hi = w[max(i - 1, 0)], w[min(i + 1, w.size - 1)]
    if hi > lo:
        res = minimize_scalar(
            lambda x: -abs((1.0 - loop(x)) / (2.0 * (1.0 + loop(x)))),
            bounds=(lo, hi),
            method="bounded",
            options={"xatol": 1e-12 * hi},
        )
        gmax = max(float(g[i]), -float(res.fun))
    else:
        gmax = float(g[i])
    alpha = 1.0 / gmax if gmax > 0 else math.inf
    if alpha < 2.0:
        dgm = _db((1.0 + alpha / 2.0) / (1.0 - alpha / 2.0))
        dpm = math.degrees(2.0 * math.atan(alpha / 2.0))
    else:
        dgm, dpm = math.inf, 90.0
    return {
        "stable": eig["stable"],
        "phase_margin_deg": float(pms[k]) if k is not None else math.inf,
        "crossover_rad_s": float(wcs[k]) if k is not None else None,
        "gain_margin_up_db": _db(up.min()) if up.size else math.inf,
        "gain_margin_down_db": -_db(down.max()) if down.size else math.inf,
        "delay_margin_s": float(min(lags)) if lags else math.inf,
        "disk_margin": float(alpha),
        "disk_gain_margin_db": float(dgm),
        "disk_phase_margin_deg": float(dpm),
        "damping": eig["damping"],
        "rightmost": eig["rightmost"],
    }


#: Figures where smaller is worse (all of them), and their JSON names.
FIGURES = (
    "phase_margin_deg",
    "gain_margin_up_db",
    "gain_margin_down_db",
    "delay_margin_s",
    "disk_margin",
    "disk_gain_margin_db",
    "disk_phase_margin_deg",
    "damping",
)


def _corner_text(corner: dict) -> str:
    if not corner:
        return "nominal"
    return ", ".join(f"{k} {100 * (v - 1):+.0f} %" for k, v in corner.items())


def _worst(cases: list[dict]) -> dict:
    out = {}
    for f in FIGURES:
        c = min(cases, key=lambda r: r[f])
        out[f] = {"value": c[f], "arm_inertia": c["arm_inertia"], "corner": c["corner"]}
    return out


def _summarize(cases: list[dict], damping_min: float | None) -> dict:
    unstable = [c for c in cases if not c["stable"]]
    under = (
        [c for c in cases if c["stable"] and c["damping"] < damping_min]
        if damping_min is not None
        else []
    )

    def brief(c):
        return {
            "arm_inertia": c["arm_inertia"],
            "corner": c["corner"],
            "rightmost": c["rightmost"],
            "damping": c["damping"],
        }

    return {
        "cases": len(cases),
        "stable_everywhere": not unstable,
        "unstable": [brief(c) for c in unstable],
        "under_damped": [brief(c) for c in under],
        "worst": _worst(cases),
    }


def inertia_grid(lo: float, hi: float, points: int, extra=()) -> np.ndarray:
    """``points`` values from ``lo`` to ``hi`` (both included) plus ``extra``."""
    grid = np.linspace(lo, hi, max(int(points), 2)) if hi > lo else np.array([lo])
    return np.unique(np.concatenate([grid, np.asarray(extra, dtype=float)]))


def certify_joint(
    d: JointDesign,
    arm_range: tuple,
    settings: Settings | None = None,
    *,
    sampled: bool = True,
) -> dict:
    """The certificate of one joint over ``arm_range = (lo, hi)`` [kg m^2].

    The plant's rotor is ``d.motor`` (the simulated motor); the design's own
    arm inertia (``design_inertia - G^2 Jm``) is added to the grid.
    """
    s = Settings() if settings is None else settings
    m = d.motor
    rotor = m.gear_ratio**2 * m.rotor_inertia
    own = d.design_inertia - rotor
    extra = [own] if arm_range[0] <= own <= arm_range[1] else []
    arms = inertia_grid(arm_range[0], arm_range[1], s.inertia_points, extra)
    corners = s.corners(d.name)
    cont = []
    for a in arms:
        for c in corners:
            plant = vary_motor(m, c)
            r = loop_figures(LoopResponse(*continuous_loop(d, plant, a)))
            cont.append(r | {"arm_inertia": float(a), "corner": _corner_text(c)})
    out = {
        "name": d.name,
        "box_relative": dict(s.box_of(d.name)),
        "rotor_reflected_inertia": rotor,
        "design_inertia": d.design_inertia,
        "arm_inertia_range": [float(arms.min()), float(arms.max())],
        "arm_inertia_grid": arms.tolist(),
        "continuous": _summarize(cont, s.targets["damping"]),
        "continuous_nominal": _summarize(
            [c for c in cont if c["corner"] == "nominal"], s.targets["damping"]
        ),
    }
    if sampled:
        h = 1.0 / s.sample_rate_hz
        obs = s.observer(d)
        rows = []
        for method in s.methods:
            for dly in s.delays:
                law = sampled_law(s.sampled_joint(d, method), h, dly, method)
                # Margins at the nominal motor (every inertia); on the box's
                # corners stability and damping only (what the targets ask).
                nominal, box = [], []
                for a in arms:
                    for c in corners:
                        loop = LoopResponse(
                            *sampled_loop(law, vary_motor(m, c), a, obs), h
                        )
                        tag = {"arm_inertia": float(a), "corner": _corner_text(c)}
                        if c:
                            box.append(eigen_figures(loop) | tag)
                        else:
                            nominal.append(loop_figures(loop) | tag)
                rows.append(
                    {
                        "method": method,
                        "delay_samples": dly,
                        "sample_rate_hz": s.sample_rate_hz,
                        "box": _summarize_stability(nominal + box),
                        "nominal": _summarize(nominal, None),
                    }
                )
        out["sampled"] = rows
    out["verdict"] = joint_verdict(out, s)
    return out


def joint_verdict(j: dict, s: Settings) -> dict:
    """Which targets one joint's certificate meets, and the problems in words."""
    t = s.targets
    w = j["continuous"]["worst"]
    problems = []
    name = j["name"]
    for c in j["continuous"]["unstable"][:3]:
        re, im = c["rightmost"]
        problems.append(
            f"{name}: unstable with arm inertia {c['arm_inertia']:.3g} kg m^2, "
            f"{c['corner']} (eigenvalue {re:.3g}{im:+.3g}j 1/s)"
        )
    n_unstable = len(j["continuous"]["unstable"])
    if n_unstable > 3:
        problems.append(f"{name}: {n_unstable - 3} more unstable cases")
    for c in j["continuous"]["under_damped"][:2]:
        problems.append(
            f"{name}: damping {c['damping']:.3f} < {t['damping']:g} with arm inertia "
            f"{c['arm_inertia']:.3g} kg m^2, {c['corner']}"
        )
    checks = {
        "stable": j["continuous"]["stable_everywhere"],
        "phase_margin": w["phase_margin_deg"]["value"] >= t["phase_margin_deg"],
        "gain_margin_up": w["gain_margin_up_db"]["value"] >= t["gain_margin_db"],
        "gain_margin_down": w["gain_margin_down_db"]["value"] >= t["gain_margin_db"],
        "damping": w["damping"]["value"] >= t["damping"],
        "delay_margin": w["delay_margin_s"]["value"] >= t["delay_margin_s"],
    }
    for key, fig, unit, target in (
        ("phase_margin", "phase_margin_deg", "deg", t["phase_margin_deg"]),
        ("gain_margin_up", "gain_margin_up_db", "dB", t["gain_margin_db"]),
        ("gain_margin_down", "gain_margin_down_db", "dB", t["gain_margin_db"]),
        ("delay_margin", "delay_margin_s", "s", t["delay_margin_s"]),
    ):
        if checks["stable"] and not checks[key]:
            x = w[fig]
            problems.append(
                f"{name}: {fig} {x['value']:.3g} {unit} < {target:g} with arm inertia "
                f"{x['arm_inertia']:.3g} kg m^2, {x['corner']}"
            )
    for row in j.get("sampled", []):
        if row["method"] == "discrete" and row["delay_samples"] == max(s.delays):
            nw = row["nominal"]["worst"]
            checks["sampled_stable"] = row["box"]["stable_everywhere"]
            checks["sampled_margins"] = (
                row["nominal"]["stable_everywhere"]
                and nw["phase_margin_deg"]["value"] >= t["sampled_phase_margin_deg"]
                and nw["gain_margin_up_db"]["value"] >= t["sampled_gain_margin_db"]
                and nw["gain_margin_down_db"]["value"] >= t["sampled_gain_margin_db"]
            )
            if not checks["sampled_stable"]:
                c = row["box"]["unstable"][0]
                problems.append(
                    f"{name}: sampled loop ({row['sample_rate_hz']:g} Hz, "
                    f"{row['delay_samples']} sample delay, discrete design) unstable "
                    f"with arm inertia {c['arm_inertia']:.3g} kg m^2, {c['corner']}"
                )
    return {"meets": checks, "ok": all(checks.values()), "problems": problems}


def certify(
    design: Design,
    arm_ranges,
    settings: Settings | None = None,
    *,
    sampled: bool = True,
) -> dict:
    """The certificate of every joint (``arm_ranges``: per joint (lo, hi))."""
    s = Settings() if settings is None else settings
    joints = [
        certify_joint(d, tuple(r), s, sampled=sampled)
        for d, r in zip(design, arm_ranges, strict=True)
    ]
    problems = [p for j in joints for p in j["verdict"]["problems"]]
    return {
        "settings": s.to_json(),
        "joints": joints,
        "ok": all(j["verdict"]["ok"] for j in joints),
        "problems": problems,
    }


def summary_lines(cert: dict) -> list[str]:
    """A few readable lines: the worst case per joint, one line per failing joint
    (the count of its unstable cases, or its first problem), Drake's
    linearization along the trajectory when computed, and the verdict."""
    s = cert["settings"]

    def box_text(box: dict) -> str:
        return ", ".join(f"{k} +-{100 * v:.0f} %" for k, v in box.items())

    per_joint = s.get("joint_boxes_relative") or {}
    box = (
        "each joint's box of the motor file's uncertainties"
        if per_joint
        else box_text(s["box_relative"])
    )
    t = s["targets"]
    lines = [
        f"certificate: worst case per joint over the arm's inertia "
        f"(0-{s['payload_max_kg']:g} kg payload) x {box}",
        f"  targets: PM >= {t['phase_margin_deg']:g} deg, GM >= "
        f"{t['gain_margin_db']:g} dB up and down, damping >= {t['damping']:g}, "
        f"delay >= {1e3 * t['delay_margin_s']:g} ms; sampled: the discrete design "
        f"at {s['sample_rate_hz']:g} Hz with {_samples(max(s['delays_samples']))} "
        "of delay, stability on the box and PM at the nominal motor",
    ]
    for j in cert["joints"]:
        w = j["continuous"]["worst"]
        text = (
            f"  {j['name']}: "
            + (f"[{box_text(per_joint[j['name']])}] " if j["name"] in per_joint else "")
            + ("stable" if j["continuous"]["stable_everywhere"] else "UNSTABLE")
            + f", PM {w['phase_margin_deg']['value']:.1f} deg, GM up "
            f"{_fmt_db(w['gain_margin_up_db']['value'])} / down "
            f"{_fmt_db(w['gain_margin_down_db']['value'])}, delay "
            f"{1e3 * w['delay_margin_s']['value']:.2f} ms, disk "
            f"{w['disk_margin']['value']:.2f}, damping {w['damping']['value']:.2f}"
        )
        for row in j.get("sampled", []):
            if row["method"] == "discrete" and row["delay_samples"] == max(
                s["delays_samples"]
            ):
                nw = row["nominal"]["worst"]
                text += (
                    "; sampled: "
                    + ("stable" if row["box"]["stable_everywhere"] else "UNSTABLE")
                    + f", PM {nw['phase_margin_deg']['value']:.1f} deg"
                )
        lines.append(text + ("" if j["verdict"]["ok"] else "  <- below target"))
    # One line per joint that misses a target (its unstable cases counted,
    # else its first problem), so that a failing design stays a few lines.
    shown = set()
    for j in cert["joints"]:
        problems = j["verdict"]["problems"]
        shown.update(problems)
        if not problems:
            continue
        unstable = j["continuous"]["unstable"]
        others = [p for p in problems if " unstable with " not in p or "sampled" in p]
        others = [p for p in others if not p.endswith("more unstable cases")]
        if unstable:
            c = unstable[0]
            re, im = c["rightmost"]
            first = (
                f"{j['name']}: unstable in {len(unstable)} of "
                f"{j['continuous']['cases']} cases, e.g. arm inertia "
                f"{c['arm_inertia']:.3g} kg m^2, {c['corner']} (eigenvalue "
                f"{re:.3g}{im:+.3g}j 1/s)"
            )
        else:
            first, others = others[0], others[1:]
        extra = f" (+{len(others)} more findings)" if others else ""
        lines.append(f"  ! {first}{extra}")
    lines += [f"  ! {p}" for p in cert["problems"] if p not in shown]
    lin = cert.get("linearization")
    if lin and "skipped" in lin:
        lines.append(
            f"  Drake linearization along the trajectory: skipped ({lin['skipped']})"
        )
    elif lin:
        z, r = lin["worst_damping_eigenvalue"], lin["rightmost_eigenvalue"]
        lines.append(
            f"  Drake linearization along the trajectory: worst damping "
            f"{lin['worst_damping']:.3f} ({z[0]:.3g}{z[1]:+.3g}j 1/s at t = "
            f"{lin['worst_time']:.2f} s), rightmost eigenvalue "
            f"{r[0]:.3g}{r[1]:+.3g}j 1/s"
            + ("  <- RIGHT HALF-PLANE" if lin["right_half_plane"] else "")
        )
    if cert["ok"]:
        lines.append("  verdict: meets every target")
    else:
        bad = [j["name"] for j in cert["joints"] if not j["verdict"]["ok"]]
        lines.append(
            "  verdict: misses its targets"
            + (f" on {', '.join(bad)}" if bad else "")
            + " ('--json' lists every case)"
        )
    return lines


def _samples(n: int) -> str:
    return f"{n} sample" + ("" if n == 1 else "s")


def _fmt_db(x: float) -> str:
    return "inf" if math.isinf(x) else f"{x:.1f} dB"


# --------------------------------------------------------------------------
# From a configuration.


def motor_boxes(motors) -> dict:
    """Per joint the box of the motor file's uncertainties (``{}`` when the
    file gives none): ``Km`` from ``torque_constant``, ``R``, ``Jm``, ``L``
    from theirs, :data:`DEFAULT_BOX`'s spread where a joint has none."""
    if not any(m.uncertainty for m in motors):
        return {}
    return {
        m.name: {
            k: float(m.uncertainty.get(fields[0], DEFAULT_BOX[k]))
            for k, fields in BOX_FIELDS.items()
        }
        for m in motors
    }


def settings_for(cfg, *, inertia_points: int | None = None) -> Settings:
    """The certificate's settings for a configuration.

    The sampled analysis runs at the configured compensator rate
    (``deviations.sampling.rate``), or at 1 kHz for a continuous one, with 0
    and 1 sample of delay (the configured one is among them), on the exact
    state (``estimator="exact"``: the encoder's observer is not in this
    certificate; :func:`drake_ff.studies.servo.estimator_certificate` puts
    it in), with the discrete law at ``deviations.sampling.outer_poles``
    where the configuration gives a joint its own sampled poles (the law
    that runs is the one certified); the payload range is 0 to the larger
    of 2.5 kg and the configured payload; each joint's motor box is the
    motor file's uncertainties where it gives them (:func:`motor_boxes`).
    """
    rate = float(cfg.deviations.sampling.rate)
    payload = float(cfg.deviations.payload.mass)
    s = Settings(payload_max=max(2.5, payload), sample_rate_hz=rate or 1000.0)
    s.sampled_poles = dict(cfg.deviations.sampling.outer_poles or {})
    s.joint_boxes = motor_boxes(cfg.robot.load_motors())
    if inertia_points is not None:
        s.inertia_points = inertia_points
    return s


def linearization_summary(cfg, design, data: dict | None = None) -> dict:
    """Drake's linearization of the whole loop along the trajectory, summarized.

    Args:
        cfg, design: what to linearize.
        data: the result of
            :func:`drake_ff.sim.linearization.eigenvalues_along_trajectory`,
            when the caller has it (then it is not recomputed).

    Returns:
        ``{"times", "worst_damping", "worst_damping_eigenvalue", "worst_time",
        "rightmost_eigenvalue", "rightmost_time", "right_half_plane"}``.
    """
    if data is None:
        from drake_ff.sim.linearization import eigenvalues_along_trajectory

        data = eigenvalues_along_trajectory(cfg, design)
    worst = (math.inf, None, None)
    right = (-math.inf, None, None)
    for row in data["rows"]:
        z = np.array([complex(a, b) for a, b in row["eigenvalues"]])
        zeta = -z.real / np.maximum(np.abs(z), 1e-300)
        k = int(np.argmin(zeta))
        if zeta[k] < worst[0]:
            worst = (float(zeta[k]), z[k], row["t"])
        k = int(np.argmax(z.real))
        if z[k].real > right[0]:
            right = (float(z[k].real), z[k], row["t"])
    return {
        "times": [row["t"] for row in data["rows"]],
        "worst_damping": worst[0],
        "worst_damping_eigenvalue": [worst[1].real, worst[1].imag],
        "worst_time": worst[2],
        "rightmost_eigenvalue": [right[1].real, right[1].imag],
        "rightmost_time": right[2],
        "right_half_plane": bool(right[0] >= 0.0),
    }


#: Certificates already computed in this process, by the pickled arguments
#: (see :func:`certificate_for`); at most :data:`MEMO_SIZE` are kept.
_MEMO: dict[bytes, dict] = {}
MEMO_SIZE = 16


def _files_of(spec) -> list:
    """(path, size, mtime) of every file a specification names, so that a
    file rewritten under the same name is a new memo key."""
    import dataclasses
    import os

    found = []
    if dataclasses.is_dataclass(spec) and not isinstance(spec, type):
        for f in dataclasses.fields(spec):
            value = getattr(spec, f.name)
            if f.metadata.get("path") and value:
                try:
                    st = os.stat(value)
                    found.append((str(value), st.st_size, st.st_mtime_ns))
                except OSError:
                    found.append((str(value), None, None))
            else:
                found.extend(_files_of(value))
    return found


def _memo_key(*args) -> bytes | None:
    import pickle

    try:
        return pickle.dumps((args, _files_of(args[0])))
    except Exception:  # noqa: BLE001 - an argument pickle cannot hold: no memo
        return None


def certificate_for(
    cfg,
    design,
    motors=None,
    *,
    linearize: bool = True,
    inertia_points=None,
    sampled: bool = True,
    along_trajectory: dict | None = None,
) -> dict:
    """The certificate of ``design`` on ``cfg``: arm inertia, SISO cases, Drake.

    The certificate is a pure function of its arguments and, with the
    default grid, takes much longer than :func:`pre_run_check`'s; within one
    process, a second call with equal arguments (by their pickled bytes, and
    the same files under the configuration's paths) returns a copy of the
    first result instead of recomputing it (the test suite certifies the
    same few configurations many times).

    Args:
        cfg: the configuration (trajectory, plant, sample rate, payload).
        design: the design.
        motors: the simulated motors (default the configuration's).
        linearize: also linearize the whole loop along the trajectory.
        inertia_points: points of the inertia grid (default :class:`Settings`).
        sampled: also the sampled analysis.
        along_trajectory: the linearization along the trajectory, if already
            computed (see :func:`linearization_summary`).
    """
    import copy

    from drake_ff.sim.closed_loop import nominal_motors

    # The default motors spelled out, so that a caller passing them and one
    # leaving them out share a memo entry.
    motors = nominal_motors(cfg) if motors is None else motors
    key = _memo_key(
        cfg, design, motors, linearize, inertia_points, sampled, along_trajectory
    )
    if key is not None and key in _MEMO:
        return copy.deepcopy(_MEMO[key])
    cert = _certificate(
        cfg,
        design,
        motors,
        linearize=linearize,
        inertia_points=inertia_points,
        sampled=sampled,
        along_trajectory=along_trajectory,
    )
    if key is not None:
        if len(_MEMO) >= MEMO_SIZE:
            _MEMO.pop(next(iter(_MEMO)))
        _MEMO[key] = copy.deepcopy(cert)
    return cert


def _certificate(
    cfg, design, motors, *, linearize, inertia_points, sampled, along_trajectory
) -> dict:
    """:func:`certificate_for`, computed."""
    from drake_ff.sim.closed_loop import nominal_motors
    from drake_ff.sim.design_choice import arm_ranges, arm_report, has_arm

    motors = nominal_motors(cfg) if motors is None else motors
    s = settings_for(cfg, inertia_points=inertia_points)
    cert = certify(design, arm_ranges(cfg, motors, s.payload_max), s, sampled=sampled)
    cert["arm_inertia"] = (
        [j.to_json() for j in arm_report(cfg, motors, s.payload_max)]
        if has_arm(cfg)
        else None
    )
    if linearize and has_arm(cfg):
        # Drake linearizes continuous diagrams: a sampled loop is linearized
        # as its continuous counterpart (the sampled one is certified above).
        lin_cfg, along = cfg, along_trajectory
        if cfg.deviations.sampling.rate > 0:
            from drake_ff.config import replace

            # The continuous counterpart: no sample rate, so no delay either
            # (nor the sampled-only friction feedforward and encoder).
            lin_cfg = replace(
                cfg,
                **{
                    "deviations.sampling.rate": 0.0,
                    "deviations.sampling.delay": 0,
                    "deviations.sampling.outer_poles": None,
                    "deviations.sampling.method": "emulated",
                    "deviations.friction.feedforward": False,
                    "deviations.sensing.encoder": False,
                },
            )
            along = None
        try:
            lin = linearization_summary(lin_cfg, design, along)
        except (RuntimeError, SystemExit, ValueError) as e:
            lin = {"skipped": str(e).splitlines()[0], "right_half_plane": False}
        if lin_cfg is not cfg:
            lin["note"] = "the continuous loop (the configured one is sampled)"
        if "skipped" in lin:
            cert["linearization"] = lin
            return cert
        cert["linearization"] = lin
        if lin["right_half_plane"]:
            re, im = lin["rightmost_eigenvalue"]
            cert["ok"] = False
            cert["problems"].append(
                f"the linearized loop along the trajectory has a right-half-plane "
                f"eigenvalue {re:.3g}{im:+.3g}j 1/s at t = "
                f"{lin['rightmost_time']:.2f} s"
            )
    return cert


def pre_run_check(cfg, design, motors=None, *, strict: bool = False) -> dict:
    """The quick certificate checked before a run: a warning, an error if strict.

    Continuous cases on a 3-point inertia grid (min, design, max) times the
    box; the sampled cases only when the compensator is sampled: small
    enough to run before every simulation.

    Raises:
        DesignError: with ``strict`` and a certificate that fails.
    """
    import logging

    from drake_ff.errors import DesignError

    sampled = bool(cfg.deviations.sampling.rate)
    cert = certificate_for(
        cfg, design, motors, linearize=False, inertia_points=3, sampled=sampled
    )
    if not cert["ok"]:
        text = (
            "robustness certificate: the design misses its targets: "
            + "; ".join(cert["problems"][:4])
            + (
                f" (+{len(cert['problems']) - 4} more)"
                if len(cert["problems"]) > 4
                else ""
            )
        )
        if strict:
            raise DesignError(
                text + "; allowed with --strict: a design that meets "
                "them (see 'drake-ff design')"
            )
        logging.getLogger("drake_ff").warning("%s", text)
    return cert
