"""The tuner: per joint, a certified design with the best tracking.

The certificate (:mod:`drake_ff.sim.certificate`) is per joint: each
joint's loop over the arm's inertia range times the motor box. So is the
search. For each joint:

1. **Candidates.** Outer poles ``[-f, -a, -c, -c]`` (p = 1) relative to the
   joint's motor: ``f`` at the electrical pole ``R/L``, a fraction of it, or
   ``a`` itself (a double pole); ``a`` on a grid (default 50-600 1/s, at most
   ``f``), ``c`` on a grid (default 10-150 1/s, at most ``a / 2.5``); p = 2
   repeats ``c`` three times, spread 0.9-1.1. The gains are computed on the
   rotor plus the arm's mean inertia along the trajectory
   (``controller.inertia: rotor+arm-mean``); the inner poles follow
   :func:`drake_ff.design.inner_poles_for`.
2. **Prediction** (the objective, cheap). The joint's linear loop at the
   design inertia driven by what the design model does not know: the bare
   arm's load torque along the configured trajectory
   (:func:`drake_ff.robots.arm.bare_arm_inverse_dynamics`) less the mean arm
   inertia times the desired acceleration; the worst ``|theta - theta_d|``
   of that response (ZOH at :data:`PREDICTION_STEP`) is the objective.
3. **Constraints.** :func:`~drake_ff.sim.certificate.certify_joint` over
   the arm's inertia range and the box (the continuous targets; the discrete
   sampled law at the configured rate and delay, the only sampled row the
   verdict reads). Candidates are certified in order of their prediction, in
   batches of a fixed size (:data:`BATCH`), until a batch holds a passing
   one: the best passing candidate of the family is then the first passing
   one in that order. The batches do not depend on the worker count, so
   neither does the result (ties broken by the candidate's index).
4. **Sampled servo** (``deviations.sampling.rate > 0``). The sampled law's
   own poles (``deviations.sampling.outer_poles``) as ``scale x`` the tuned
   continuous poles, per joint the fastest scale that is certified with the
   exact state and, with ``deviations.sensing.encoder``, with the observer in
   the loop (:func:`drake_ff.studies.servo.estimator_certificate`'s
   settings: PM >= 30 deg, GM >= 4 dB, box stable), for each observer
   bandwidth of a grid; the bandwidth whose worst joint predicts the least
   error is kept (ties: the grid's order).
5. **Confirmation.** One simulation of the chosen design: the worst error,
   the peak voltages and currents against the motor file's limits less the
   margin (default 5 %). A sampled joint over a limit moves to its next
   slower certified scale and the run is repeated (at most ``rounds``).

Infeasible joints (no candidate meets the targets) keep their least-bad
candidate (the smallest normalized shortfall) with the binding target and its
figure; the move's current and voltage demand with any poles (the arm's
inertia and friction alone, from the trajectory) is checked before the
search.
"""

from __future__ import annotations

import dataclasses
import math
import os
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from drake_ff.config.bounds import PAPER_BOUND
from drake_ff.design import zoh_discretize
from drake_ff.errors import ConfigError

#: Candidates certified per batch (fixed: the result must not depend on the
#: number of workers).
BATCH = 8
#: Sampled laws certified per batch (each costs two sampled certificates).
SAMPLED_BATCH = 2
#: Time step of the linear prediction [s].
PREDICTION_STEP = 5e-4
#: Trajectory samples of the prediction's load torque.
PREDICTION_POINTS = 801
#: The paper's tracking bound [rad] (reported beside the confirming run).
BOUND = PAPER_BOUND


def _cert():
    """The certificate's module (drake_ff.sim.certificate)."""
    try:
        from drake_ff.sim import certificate
    except ImportError:  # pragma: no cover - the layout before the move
        from drake_ff.studies import certificate
    return certificate


def _files():
    try:
        from drake_ff import files
    except ImportError:  # pragma: no cover
        from drake_ff.output import files
    return files


@dataclass
class TuneOptions:
    """What the tuner searches and against which targets.

    Attributes:
        second: grid of the second outer pole's magnitude [1/s] (> 0).
        slow: grid of the slow poles' magnitude [1/s] (> 0).
        fast_fractions: the fast pole as fractions of R/L (> 0, <= 1); the
            double pole ``f = a`` is always a candidate too.
        p: the disturbance-model order (1 or 2).
        sampled_scales: scales of the sampled law's poles (> 0, <= 1).
        observer_bandwidths: the observer's bandwidth grid [rad/s] (> 0).
        limit_margin: margin below the voltage and current limits (0-0.5).
        rounds: confirming simulations at most (>= 1).
        workers: processes certifying candidates (>= 1).
        targets: overrides of the certificate's targets (see
            :data:`drake_ff.sim.certificate.TARGETS`).
        search: "all", "continuous" or "sampled".
    """

    second: tuple = (50.0, 100.0, 150.0, 200.0, 300.0, 400.0, 600.0)
    slow: tuple = (
        10.0,
        15.0,
        20.0,
        25.0,
        30.0,
        40.0,
        50.0,
        60.0,
        80.0,
        100.0,
        130.0,
        150.0,
    )
    fast_fractions: tuple = (1.0, 0.5)
    p: int = 1
    sampled_scales: tuple = (1.0, 0.85, 0.7, 0.6, 0.5, 0.4, 0.3)
    observer_bandwidths: tuple = (600.0, 450.0, 800.0, 1000.0, 300.0)
    limit_margin: float = 0.05
    rounds: int = 3
    workers: int = 1
    targets: dict = field(default_factory=dict)
    search: str = "all"

    def validate(self) -> None:
        """One-line ConfigError naming the field, the value and what is allowed."""
        for name in ("second", "slow", "observer_bandwidths"):
            vals = getattr(self, name)
            if not vals:
                raise ConfigError(
                    f"tune.{name} = []; allowed: at least one value > 0 [1/s]"
                )
            for v in vals:
                if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                    raise ConfigError(
                        f"tune.{name} has {v!r}; allowed: finite numbers > 0 [1/s]"
                    )
        for name in ("fast_fractions", "sampled_scales"):
            vals = getattr(self, name)
            if not vals or any(not (0 < float(v) <= 1) for v in vals):
                raise ConfigError(
                    f"tune.{name} = {list(vals)!r}; allowed: at least one value "
                    "in (0, 1]"
                )
        if self.p not in (1, 2):
            raise ConfigError(f"tune.p = {self.p!r}; allowed: 1 or 2")
        if not (0.0 <= self.limit_margin < 0.5):
            raise ConfigError(
                f"tune.limit_margin = {self.limit_margin!r}; allowed: 0 <= margin "
                "< 0.5 (a fraction of the motor file's limits)"
            )
        if int(self.rounds) < 1:
            raise ConfigError(f"tune.rounds = {self.rounds!r}; allowed: >= 1")
        if int(self.workers) < 1:
            raise ConfigError(f"tune.workers = {self.workers!r}; allowed: >= 1")
        if self.search not in ("all", "continuous", "sampled"):
            raise ConfigError(
                f"tune.search = {self.search!r}; allowed: all, continuous, sampled"
            )
        ranges = {
            "phase_margin_deg": (0.0, 90.0, "deg"),
            "gain_margin_db": (0.0, 20.0, "dB"),
            "damping": (0.0, 1.0, ""),
            "delay_margin_s": (0.0, 0.1, "s"),
            "sampled_phase_margin_deg": (0.0, 90.0, "deg"),
            "sampled_gain_margin_db": (0.0, 20.0, "dB"),
        }
        for k, v in self.targets.items():
            if k not in ranges:
                raise ConfigError(f"tune target {k!r}; allowed: {', '.join(ranges)}")
            lo, hi, unit = ranges[k]
            if not (isinstance(v, (int, float)) and lo < v < hi):
                raise ConfigError(
                    f"tune target {k} = {v!r}; allowed: {lo:g} < value < {hi:g} "
                    f"{unit}".rstrip()
                )


# --------------------------------------------------------------------------
# Candidates.


def candidates_for(motor, opts: TuneOptions) -> list[list[float]]:
    """The deterministic candidate list of one joint (outer poles [1/s])."""
    rl = motor.resistance / motor.inductance
    out, seen = [], set()
    for a in sorted(opts.second):
        fasts = [max(rl * k, a) for k in opts.fast_fractions] + [a]
        for f in fasts:
            if a > rl * 1.0000001 and f != a:
                continue
            for c in sorted(opts.slow):
                if c > a / 2.5:
                    continue
                if opts.p == 1:
                    poles = [-f, -a, -c, -c]
                else:
                    poles = [-f, -a, -0.9 * c, -c, -1.1 * c]
                key = tuple(round(x, 9) for x in poles)
                if key in seen:
                    continue
                seen.add(key)
                out.append([float(x) for x in poles])
    return out


# --------------------------------------------------------------------------
# The prediction.


def joint_disturbance(cfg, motors, design_inertia) -> tuple[np.ndarray, np.ndarray]:
    """``(t, d, theta_d', theta_d'', rest)``: per joint the torque the design model
    does not know [N m], each (points, n).

    ``d = tau_l - (J_design - G^2 Jm) theta_d'' - tau_l,rest`` along the
    trajectory, with ``tau_l`` the bare arm's inverse dynamics at the desired
    motion and ``tau_l,rest`` its value at rest at the start (the held start
    is in equilibrium with it); zero on the rotors-only plant.
    """
    from drake_ff.sim.factories import bare_plant, make_trajectory

    n = len(motors)
    t = np.linspace(0.0, cfg.simulation.duration, PREDICTION_POINTS)
    q, qd, qdd, _ = make_trajectory(cfg, n).values(t)
    q, qd, qdd = (np.asarray(x).reshape(t.size, n) for x in (q, qd, qdd))
    arm = np.array(
        [
            (0.0 if J is None else J - m.gear_ratio**2 * m.rotor_inertia)
            for m, J in zip(motors, design_inertia, strict=True)
        ]
    )
    plant = bare_plant(cfg, motors)
    tau = np.zeros((t.size, n))
    if plant is not None:
        from drake_ff.robots.arm import bare_arm_inverse_dynamics

        ctx = plant.CreateDefaultContext()
        for k in range(t.size):
            tau[k] = bare_arm_inverse_dynamics(plant, ctx, q[k], qd[k], qdd[k])
        # The held start: at rest at the first angles (gravity alone).
        rest = bare_arm_inverse_dynamics(plant, ctx, q[0], 0 * qd[0], 0 * qdd[0])
    else:
        rest = np.zeros(n)
    dist = tau - arm * qdd
    # The run starts held in equilibrium with the rest load (the
    # compensator's integrators preloaded): only the change drives the error.
    return t, dist - rest, qd, qdd, rest


def predicted_error(d, t, dist, accel0: float = 0.0) -> float:
    """Worst ``|theta - theta_d|`` [rad] of the joint's linear loop (nominal
    motor, design inertia) driven by the unknown torque ``dist(t)``.

    ``accel0`` is the desired acceleration at t = 0 [rad/s^2]: from the held
    start the current cannot jump to the feedforward's, so the loop starts
    with that current's deficit ``J_design accel0 / (G Km)``.
    """
    return predict(d, t, dist, accel0)[0]


def predict(d, t, dist, accel0: float = 0.0, current=None) -> tuple[float, float]:
    """``(worst |theta - theta_d| [rad], peak |i| [A])`` of
    :func:`predicted_error`'s loop; the current is ``current(t)`` (the
    planned one, :func:`servo_inputs`) plus the loop's deviation (nan without
    ``current``)."""
    continuous_loop = _cert().continuous_loop
    from drake_ff.design import Design
    from drake_ff.systems.compensator import compensator_matrices

    m = d.motor
    A, B, C = continuous_loop(
        d, m, d.design_inertia - m.gear_ratio**2 * m.rotor_inertia
    )
    J = d.design_inertia
    e1 = -1.0 / J
    _, Bc, _, Dc = compensator_matrices(Design(joints=[d]))
    ns = A.shape[0]
    Bd = np.zeros((ns, 1))
    Bd[1, 0] = e1
    Bd[3:, 0] = Bc[:, 2] * e1
    Bd += B * (Dc[0, 2] * e1)
    Acl = A + B @ C
    h = PREDICTION_STEP
    Phi, Gam = zoh_discretize(Acl, Bd, h, method="series")
    steps = int(round((t[-1] - t[0]) / h))
    ts = t[0] + h * np.arange(steps + 1)
    w = np.interp(ts, t, dist)
    ib = None if current is None else np.interp(ts, t, current)
    x = np.zeros(ns)
    x[2] = -J * float(accel0) / (m.gear_ratio * m.torque_constant)
    worst, ipeak = 0.0, 0.0 if ib is not None else math.nan
    g = Gam[:, 0]
    for k in range(steps):
        x = Phi @ x + g * w[k]
        v = abs(x[0])
        if v > worst:
            worst = v
        if ib is not None:
            ipeak = max(ipeak, abs(ib[k + 1] + x[2]))
        if not math.isfinite(v) or v > 1e3:
            return math.inf, math.inf
    return float(worst), float(ipeak)


def _law_part(law, name):
    return law[name] if isinstance(law, dict) else getattr(law, name)


#: Standard deviations of the current's noise added to a predicted peak.
NOISE_SIGMAS = 3.0


def predict_sampled(
    d, settings, t, dist, current, noise_counts: float = 0.0, lines: float = 0.0
) -> tuple[float, float]:
    """``(worst |theta - theta_d| [rad], peak |i| [A])`` of the sampled loop
    the certificate analyses (the discrete law at ``settings``' rate, delay
    and sampled poles, the observer of ``settings`` if any; nominal motor at
    the design inertia) driven by ``dist`` (held per sample), the current
    being ``current(t)`` plus the loop's deviation, plus :data:`NOISE_SIGMAS`
    times the current's rms from the encoder's noise of ``noise_counts``
    counts on ``lines`` lines (x4; :func:`drake_ff.studies.servo.current_noise_rms`).
    """
    cert = _cert()
    h = 1.0 / settings.sample_rate_hz
    dly = max(settings.delays)
    dj = settings.sampled_joint(d, "discrete")
    law = cert.sampled_law(dj, h, dly, "discrete")
    obs = settings.observer(d)
    m = d.motor
    arm = d.design_inertia - m.gear_ratio**2 * m.rotor_inertia
    A, B, C = cert.sampled_loop(law, m, arm, obs)
    Acl = A + B @ C
    ns = A.shape[0]
    p = int(_law_part(law, "p"))
    ir = 3 + p
    Ap, _, _ = cert.joint_plant(m, arm)
    e1 = -1.0 / d.design_inertia
    _, Gd = zoh_discretize(Ap, np.array([[0.0], [e1], [0.0]]), h, method="series")
    col = np.zeros(ns)
    col[:3] = Gd[:, 0]
    if obs is None:
        # the measured theta'' carries the load directly
        Edy = np.array([0.0, 0.0, e1])
        col[3:ir] += _law_part(law, "Bd")[:, :3] @ Edy
        u_d = float(_law_part(law, "D")[:, :3] @ Edy)
        col[ir] += u_d
        if dly == 0:
            col[:3] += B[:3, 0] * u_d
    steps = int(round((t[-1] - t[0]) / h))
    ts = t[0] + h * np.arange(steps + 1)
    w = np.interp(ts, t, dist)
    ib = np.interp(ts, t, current)
    x = np.zeros(ns)
    worst, ipeak = 0.0, 0.0
    for k in range(steps):
        x = Acl @ x + col * w[k]
        v = abs(x[0])
        worst = max(worst, v)
        ipeak = max(ipeak, abs(ib[k + 1] + x[2]))
        if not math.isfinite(v) or v > 1e3:
            return math.inf, math.inf
    if lines > 0 and noise_counts > 0:
        from drake_ff.studies.servo import current_noise_rms

        resolution = 2.0 * math.pi / (4.0 * lines * abs(m.gear_ratio))
        rms = current_noise_rms(law, m, resolution, extra_inertia=arm, observer=obs)
        ipeak += (
            NOISE_SIGMAS
            * rms
            * math.sqrt((noise_counts**2 + 1.0 / 12.0) / (1.0 + 1.0 / 12.0))
        )
    return float(worst), float(ipeak)


def servo_inputs(cfg, motors, t, qd, qdd, design_inertia, rest):
    """``(extra, current)``, each (points, n): the torque a servo's motor and
    friction deviations take from the plan [N m], and the current the warm
    motor draws on the planned voltage [A].

    The feedforward plans ``i_ff = (J_design theta_d'' + G^2 Bm theta_d' +
    G Tc_ff + tau_rest) / (G Km)`` and its voltage ``L i_ff' + R i_ff + Kb G
    theta_d'``; the simulated motor (``deviations.mismatch``: R, L, Km
    scaled) answers with ``i_w`` (``L' i_w' = u - R' i_w - Kb' G theta_d'``,
    at rest at the start); ``extra = G Km i_ff - G Km' i_w`` plus the
    plant's Coulomb friction less its feedforward (``deviations.friction``).
    ``rest``: per joint the arm's load at rest at the start [N m].
    """
    n = len(motors)
    mis, fr = cfg.deviations.mismatch, cfg.deviations.friction
    rs = mis.per_joint("resistance_scale", n)
    ls = mis.per_joint("inductance_scale", n)
    ks = mis.per_joint("torque_constant_scale", n)
    extra = np.zeros((t.size, n))
    current = np.zeros((t.size, n))
    for j, m in enumerate(motors):
        G = abs(m.gear_ratio)
        v = qd[:, j]
        if fr.coulomb:
            sign = np.clip(v / fr.velocity, -1.0, 1.0)
            if fr.shape == "tanh":
                sign = np.tanh(v / fr.velocity)
            tc = (
                np.where(
                    v >= 0, m.coulomb_friction_positive, -m.coulomb_friction_negative
                )
                * sign
            )
        else:
            tc = np.zeros_like(v)
        tc_plant = tc * (fr.coulomb_scale if fr.coulomb else 0.0)
        tc_ff = tc if (fr.coulomb and fr.feedforward) else np.zeros_like(v)
        Jd = (
            design_inertia[j]
            if design_inertia[j] is not None
            else (G**2 * m.rotor_inertia)
        )
        tau = Jd * qdd[:, j] + G**2 * m.viscous_friction * v + G * tc_ff + rest[j]
        i_ff = tau / (G * m.torque_constant)
        u = (
            m.inductance * np.gradient(i_ff, t)
            + m.resistance * i_ff
            + m.back_emf_constant * G * v
        )
        R2, L2, K2 = (
            m.resistance * rs[j],
            m.inductance * ls[j],
            m.torque_constant * ks[j],
        )
        i_w = np.empty_like(i_ff)
        i_w[0] = u[0] / R2 if R2 > 0 else 0.0
        # exact per substep for held inputs (the electrical pole's scale)
        for k in range(t.size - 1):
            dt = t[k + 1] - t[k]
            sub = max(1, int(math.ceil(dt * R2 / L2 * 4)))
            x = i_w[k]
            for s_ in range(sub):
                uk = u[k] + (u[k + 1] - u[k]) * (s_ + 0.5) / sub
                vk = v[k] + (v[k + 1] - v[k]) * (s_ + 0.5) / sub
                a = math.exp(-R2 / L2 * dt / sub)
                x = a * x + (1 - a) * (uk - K2 * G * vk) / R2
            i_w[k + 1] = x
        extra[:, j] = (
            G * m.torque_constant * i_ff - G * K2 * i_w + G * (tc_plant - tc_ff)
        )
        current[:, j] = i_w
    return extra, current


# --------------------------------------------------------------------------
# Certifying one candidate (a picklable task for the worker pool).


def _shortfall(j: dict, s, *, continuous: bool = True) -> tuple[float, str, str]:
    """(normalized shortfall, binding target, its figure in words) of a joint
    certificate; 0 when every target is met (``continuous=False``: the
    sampled targets alone)."""
    t = s.targets
    worst = (0.0, "", "")
    if not continuous:
        return _sampled_shortfall(j, s, worst)

    cont = j["continuous"]
    if not cont["stable_everywhere"]:
        c = cont["unstable"][0]
        n_bad = len(cont["unstable"])
        worst = (
            10.0 + n_bad / cont["cases"],
            "stable",
            f"unstable in {n_bad} of {cont['cases']} cases, e.g. arm inertia "
            f"{c['arm_inertia']:.3g} kg m^2, {c['corner']}",
        )
        return worst
    w = cont["worst"]
    for fig, key, unit, scale in (
        ("phase_margin_deg", "phase_margin_deg", "deg", 1.0),
        ("gain_margin_up_db", "gain_margin_db", "dB", 1.0),
        ("gain_margin_down_db", "gain_margin_db", "dB", 1.0),
        ("damping", "damping", "", 1.0),
        ("delay_margin_s", "delay_margin_s", "ms", 1e3),
    ):
        x = w[fig]
        worst = _worse(
            worst,
            x["value"],
            t[key],
            fig,
            f"{fig.rsplit('_', 1)[0] if unit else fig} {scale * x['value']:.3g}"
            f"{(' ' + unit) if unit else ''} < {scale * t[key]:g}"
            f"{(' ' + unit) if unit else ''} at arm inertia "
            f"{x['arm_inertia']:.3g} kg m^2, {x['corner']}",
        )
    return _sampled_shortfall(j, s, worst)


def _worse(worst: tuple, x: float, target: float, name: str, text: str) -> tuple:
    """``worst`` or ``(shortfall, name, text)`` of one figure against its
    target, whichever falls further short (relative to the target; a
    non-finite figure: 0 when infinite margin, 10 when -inf or NaN)."""
    short = (target - x) / target if target else 0.0
    if not math.isfinite(x):
        short = 0.0 if x > 0 else 10.0
    return (short, name, text) if short > worst[0] else worst


def _sampled_shortfall(j: dict, s, worst) -> tuple[float, str, str]:
    """:func:`_shortfall`'s sampled part, after ``worst`` (the continuous)."""
    t = s.targets
    for row in j.get("sampled", []):
        if row["method"] != "discrete" or row["delay_samples"] != max(s.delays):
            continue
        if not row["box"]["stable_everywhere"]:
            c = row["box"]["unstable"][0]
            n_bad = len(row["box"]["unstable"])
            return (
                5.0 + n_bad / row["box"]["cases"],
                "sampled_stable",
                f"sampled loop ({row['sample_rate_hz']:g} Hz, "
                f"{row['delay_samples']} sample delay, {s.estimator} state) "
                f"unstable in {n_bad} of {row['box']['cases']} cases, e.g. arm "
                f"inertia {c['arm_inertia']:.3g} kg m^2, {c['corner']}",
            )
        nw = row["nominal"]["worst"]
        for fig, key in (
            ("phase_margin_deg", "sampled_phase_margin_deg"),
            ("gain_margin_up_db", "sampled_gain_margin_db"),
            ("gain_margin_down_db", "sampled_gain_margin_db"),
        ):
            x = nw[fig]
            worst = _worse(
                worst,
                x["value"],
                t[key],
                "sampled_" + fig,
                f"sampled {fig} {x['value']:.3g} < {t[key]:g} ({s.estimator} "
                f"state) at arm inertia {x['arm_inertia']:.3g} kg m^2, nominal motor",
            )
    return worst


def certify_candidate(task: dict) -> dict:
    """Certifies one joint candidate; ``task`` as built by :func:`_tasks`."""
    from drake_ff.design import design_joint, inner_poles_for
    from drake_ff.errors import DesignError

    certify_joint = _cert().certify_joint

    motor, outer = task["motor"], task["outer"]
    try:
        d = design_joint(
            motor,
            outer_poles=tuple(outer),
            inner_poles=tuple(inner_poles_for(outer)),
            p=len(outer) - 3,
            design_inertia=task["design_inertia"],
        )
    except DesignError as e:
        return {
            "ok": False,
            "shortfall": 100.0,
            "binding": "design",
            "figure": str(e).splitlines()[0],
        }
    result = {"ok": True, "shortfall": 0.0, "binding": None, "figure": None}
    for s in task["settings"]:
        sampled = s.sample_rate_hz > 0 and task["sampled"]
        j = certify_joint(d, task["arm_range"], s, sampled=sampled)
        if task.get("part") == "sampled":
            # the sampled law's targets only (the continuous design is
            # certified, or reported, by its own search)
            meets = j["verdict"]["meets"]
            ok = meets.get("sampled_stable", True) and meets.get(
                "sampled_margins", True
            )
            short, name, text = _shortfall(j, s, continuous=False)
        else:
            ok = j["verdict"]["ok"]
            short, name, text = _shortfall(j, s) if not ok else (0.0, "", "")
        if not ok:
            return {
                "ok": False,
                "shortfall": max(short, 1e-9),
                "binding": name,
                "figure": text,
            }
    return result


# --------------------------------------------------------------------------
# The pool.


class _Pool:
    """Maps :func:`certify_candidate` over tasks, in order, in ``workers``
    processes (spawned, single-threaded BLAS, as the sweep's)."""

    def __init__(self, workers: int):
        self.workers = int(workers)
        self._pool = None

    def map(self, tasks: list) -> list:
        if self.workers <= 1 or len(tasks) <= 1:
            return [certify_candidate(t) for t in tasks]
        if self._pool is None:
            import multiprocessing
            from concurrent.futures import ProcessPoolExecutor

            from drake_ff.studies.sweep import _single_threaded_libraries

            with _single_threaded_libraries():
                self._pool = ProcessPoolExecutor(
                    max_workers=self.workers,
                    mp_context=multiprocessing.get_context("spawn"),
                )
                # Spawn the workers now, inside the single-threaded environment.
                list(self._pool.map(_noop, range(self.workers)))
        return list(self._pool.map(certify_candidate, tasks))

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None


def _noop(x):
    return x


# --------------------------------------------------------------------------
# The search.


def _search_settings(
    cfg, opts: TuneOptions, *, sampled_poles=None, estimator=None, bandwidth=None
):
    """The certificate's settings for the search (the discrete law at the
    configured delay: the one sampled row the verdict reads)."""
    settings_for = _cert().settings_for

    s = settings_for(cfg)
    s.targets.update(opts.targets)
    s.methods = ("discrete",)
    s.delays = (max(s.delays),)
    s.sampled_poles = dict(sampled_poles or {})
    if estimator is not None:
        s.estimator = estimator
        s.observer_bandwidth = float(bandwidth)
    return s


def _rank(objectives: list[float]) -> list[int]:
    return sorted(range(len(objectives)), key=lambda i: (objectives[i], i))


def _search_joint(rows, tasks, order, pool, on_batch, batch: int = BATCH):
    """Certifies ``tasks`` in ``order`` by batches until one passes.

    Fills ``rows[i]`` with the outcome; returns the passing index or None.
    """
    for b in range(0, len(order), batch):
        idx = order[b : b + batch]
        outs = pool.map([tasks[i] for i in idx])
        for i, o in zip(idx, outs, strict=True):
            rows[i].update(o, evaluated=True)
        on_batch(len(idx))
        passing = [i for i in idx if rows[i]["ok"]]
        if passing:
            return passing[0]  # idx is in objective order
    return None


def demand(cfg, motors, t, tau_l, qd, qdd, design_inertia, margin: float) -> list:
    """Per joint the current and voltage the move needs with any poles (the
    arm's inertia and friction alone) against the limits less ``margin``
    (``tau_l``: the bare arm's load torque along the trajectory [N m])."""
    out = []
    coulomb = bool(cfg.deviations.friction.coulomb)
    for j, m in enumerate(motors):
        G = abs(m.gear_ratio)
        tau = tau_l[:, j] + G**2 * m.rotor_inertia * qdd[:, j]
        tau = tau + G**2 * m.viscous_friction * qd[:, j]
        if coulomb:
            tc = np.where(
                qd[:, j] >= 0, m.coulomb_friction_positive, m.coulomb_friction_negative
            )
            tau = tau + G * tc * (np.abs(qd[:, j]) > 1e-9)
        i = tau / (G * m.torque_constant)
        v = (
            m.resistance * i
            + m.inductance * np.gradient(i, t)
            + m.back_emf_constant * G * qd[:, j]
        )
        ki, kv = int(np.argmax(np.abs(i))), int(np.argmax(np.abs(v)))
        row = {
            "joint": m.name,
            "current_a": float(abs(i[ki])),
            "current_t": float(t[ki]),
            "voltage_v": float(abs(v[kv])),
            "voltage_t": float(t[kv]),
            "current_limit_a": m.current_limit,
            "voltage_limit_v": m.voltage_limit,
            "problems": [],
        }
        for key, lim, unit, tk in (
            ("current_a", m.current_limit, "A", t[ki]),
            ("voltage_v", m.voltage_limit, "V", t[kv]),
        ):
            if lim and row[key] > (1 - margin) * lim:
                what = "current_limit" if unit == "A" else "voltage_limit"
                row["problems"].append(
                    f"{m.name}: the move needs {row[key]:.3g} {unit} at t = "
                    f"{tk:.3g} s with any poles (the arm's inertia and friction "
                    f"alone) against {what} {lim:g} {unit} less {100 * margin:g} %: "
                    f"slow the move, raise {what} or lower the payload"
                )
        out.append(row)
    return out


#: An infeasible joint keeps, among the candidates within this normalized
#: shortfall of the least-bad one, the best predicted (a far slower design
#: that misses its target by a hair less is no better a compromise).
FALLBACK_SLACK = 0.05


def plant_spread(motor, corners, arm_range) -> dict:
    """How much one joint's motor model varies over the certificate's cases.

    The input gain ``b = Km / (|G| J L)`` of eq. (31), with ``J`` the rotor
    plus the arm's inertia reflected to the motor, and the electrical pole
    ``R / L``, over every corner of the box at both ends of the arm's
    inertia range. A fixed-gain design must keep its margins over the whole
    spread of ``b``: its loop's crossover moves with it.
    """
    import dataclasses

    from drake_ff.design import MotorModel
    from drake_ff.sim.certificate import vary_motor

    gains, poles = [], []
    for c in corners:
        v = vary_motor(motor, c)
        for arm in arm_range:
            jm = v.rotor_inertia + float(arm) / v.gear_ratio**2
            gains.append(
                MotorModel.from_parameters(dataclasses.replace(v, rotor_inertia=jm)).b
            )
            poles.append(v.resistance / v.inductance)
    return {
        "gain_ratio": max(gains) / min(gains),
        "electrical_pole": (min(poles), max(poles)),
    }


def _spread_text(motor, corners, arm_range) -> str:
    """The infeasible joint's plant spread, and what narrows it."""
    sp = plant_spread(motor, corners, arm_range)
    lo, hi = sp["electrical_pole"]
    return (
        f"; over that range the motor's gain Km / (|G| J L) varies "
        f"{sp['gain_ratio']:.3g}x and R/L spans {lo:.3g}-{hi:.3g} 1/s, more than "
        "one fixed-gain design keeps its margins over: narrow the motor file's "
        "uncertainties with identified values, or lower the payload"
    )


def _least_bad(rows: list[dict]) -> dict:
    """The candidate an infeasible joint keeps (:data:`FALLBACK_SLACK`)."""
    done = [r for r in rows if r["evaluated"]]
    least = min(r["shortfall"] for r in done)
    near = [r for r in done if r["shortfall"] <= least + FALLBACK_SLACK]
    return min(near, key=lambda r: (r["objective"], r["shortfall"], r["index"]))


def _poles_text(poles) -> str:
    return "[" + ", ".join(f"{x:.4g}" for x in poles) + "]"


def tune(
    cfg, opts: TuneOptions | None = None, *, on_update=None, progress=None
) -> dict:
    """Searches the design of ``cfg`` (module docstring).

    Args:
        cfg: the configuration.
        opts: the search's options (validated here).
        on_update: called with the table so far after every batch (the
            command writes ``tune.json`` with it).
        progress: called with the number of candidates just certified.

    Returns:
        the table: ``{"joints": [...], "sampled": {...} | None, "confirm":
        {...}, "ok", "problems", "config_changes": {...}, "wall_time_s"}``.
    """
    from drake_ff.config import replace
    from drake_ff.sim.design_choice import arm_ranges, design_inertia
    from drake_ff.sim.factories import nominal_motors

    opts = TuneOptions() if opts is None else opts
    opts.validate()
    start = time.perf_counter()
    sampled_cfg = float(cfg.deviations.sampling.rate) > 0
    if opts.search == "sampled" and not sampled_cfg:
        raise ConfigError(
            "tune --search sampled: no free parameter (deviations.sampling.rate = "
            "0, a continuous compensator); allowed: a sampled configuration "
            "(rate > 0) or --search all|continuous"
        )
    if cfg.scenario != "paper":
        raise ConfigError(
            f"scenario = {cfg.scenario!r}: the tuner needs the arm (its inertia "
            "range and load); allowed: scenario paper"
        )
    report = lambda *_: None  # noqa: E731
    on_update = on_update or report
    progress = progress or report
    base = replace(cfg, **{"controller.inertia": "rotor+arm-mean"})
    motors = nominal_motors(base)
    J = design_inertia(base, motors)
    s_cont = _search_settings(cfg, opts)
    ranges = arm_ranges(base, motors, s_cont.payload_max)
    t, dist, qd, qdd, rest = joint_disturbance(base, motors, J)
    table = {
        "options": dataclasses.asdict(opts),
        "targets": dict(s_cont.targets),
        "batch": BATCH,
        "demand": demand(base, motors, t, dist + rest, qd, qdd, J, opts.limit_margin),
        "joints": [],
        "sampled": None,
        "confirm": None,
        "problems": [],
    }
    table["problems"] += [p for r in table["demand"] for p in r["problems"]]
    pool = _Pool(opts.workers)
    try:
        # -- the continuous design, joint by joint.
        from drake_ff.design import design_joint, inner_poles_for

        current = design_current = None
        if opts.search == "sampled":
            from drake_ff.sim.factories import design_for

            current = design_for(cfg)
            design_current = [list(np.real(d.outer_poles)) for d in current]
        chosen_poles = []
        for j, m in enumerate(motors):
            jrow = {
                "name": m.name,
                "arm_inertia_range": list(ranges[j]),
                "design_inertia": J[j],
                "R_over_L": m.resistance / m.inductance,
                "candidates": [],
                "chosen": None,
                "ok": False,
            }
            table["joints"].append(jrow)
            if opts.search == "sampled":
                jrow["chosen"] = {"poles": design_current[j], "note": "kept"}
                jrow["ok"] = True
                chosen_poles.append(design_current[j])
                continue
            cands = candidates_for(m, opts)
            if not cands:
                raise ConfigError(
                    f"tune: no candidate poles for {m.name} (R/L "
                    f"{m.resistance / m.inductance:.4g} 1/s) from tune.second and "
                    "tune.slow; allowed: grids with slow < second / 2.5"
                )
            rows = []
            for i, poles in enumerate(cands):
                d = design_joint(
                    m,
                    outer_poles=tuple(poles),
                    inner_poles=tuple(inner_poles_for(poles)),
                    p=opts.p,
                    design_inertia=J[j],
                )
                rows.append(
                    {
                        "index": i,
                        "poles": poles,
                        "objective": predicted_error(d, t, dist[:, j], qdd[0, j]),
                        "evaluated": False,
                        "ok": False,
                    }
                )
            jrow["candidates"] = rows
            tasks = [
                {
                    "motor": m,
                    "outer": r["poles"],
                    "design_inertia": J[j],
                    "arm_range": tuple(ranges[j]),
                    "settings": [s_cont],
                    "sampled": True,
                }
                for r in rows
            ]
            order = _rank([r["objective"] for r in rows])

            def batch_done(k):
                progress(k)
                on_update(table)

            win = _search_joint(rows, tasks, order, pool, batch_done)
            if win is None:
                best = _least_bad(rows)
                jrow["chosen"] = dict(best)
                msg = (
                    f"{m.name}: no candidate meets the targets; best candidate "
                    f"{_poles_text(best['poles'])}: {best['figure']} (over arm "
                    f"inertia {ranges[j][0]:.3g}-{ranges[j][1]:.3g} kg m^2 x the "
                    "motor box)" + _spread_text(m, s_cont.corners(m.name), ranges[j])
                )
                jrow["problem"] = msg
                table["problems"].append(msg)
            else:
                jrow["chosen"] = dict(rows[win])
                jrow["ok"] = True
            chosen_poles.append(jrow["chosen"]["poles"])
            on_update(table)
        changes = {
            "controller.outer_poles": [list(p) for p in chosen_poles],
            "controller.inertia": "rotor+arm-mean",
            "controller.p": opts.p,
        }
        if opts.search == "sampled":
            changes = {}
        # -- the sampled law and the observer.
        if sampled_cfg and opts.search != "continuous":
            sampled = _tune_sampled(
                cfg,
                opts,
                motors,
                J,
                ranges,
                t,
                dist,
                {"qd": qd, "qdd": qdd, "rest": rest},
                chosen_poles,
                pool,
                table,
                progress,
                on_update,
            )
            changes |= sampled["changes"]
        table["config_changes"] = changes
        on_update(table)
        tuned = replace(cfg, **changes) if changes else cfg
        confirm_and_adjust(tuned, cfg, opts, table, on_update)
    finally:
        pool.close()
    table["ok"] = not table["problems"]
    table["wall_time_s"] = time.perf_counter() - start
    on_update(table)
    return table


def _tune_sampled(
    cfg, opts, motors, J, ranges, t, dist, traj, poles, pool, table, progress, on_update
) -> dict:
    """The sampled laws' poles (scales of ``poles``) and the observer.

    Per joint the scales are tried fastest first among those whose predicted
    peak current (the warm motor and friction of the configuration included,
    :func:`servo_inputs`) keeps the limit less the margin, then by predicted
    current; the first certified one is kept.
    """
    from drake_ff.design import design_joint, inner_poles_for

    sens = cfg.deviations.sensing
    observer = bool(sens.encoder) and sens.estimator in ("model", "kinematic")
    bandwidths = list(opts.observer_bandwidths) if observer else [None]
    out = {
        "observer": observer,
        "estimator": sens.estimator if observer else "exact",
        "bandwidths": [],
        "chosen": None,
    }
    table["sampled"] = out
    # the prediction of every scale, per joint (the continuous loop at the
    # sampled poles: the discrete design places z = exp(s h)).
    extra, current = servo_inputs(
        cfg, motors, t, traj["qd"], traj["qdd"], J, traj["rest"]
    )
    scales = list(opts.sampled_scales)
    limits = [(1 - opts.limit_margin) * (m.current_limit or math.inf) for m in motors]
    conts = [
        design_joint(
            m,
            outer_poles=tuple(poles[j]),
            inner_poles=tuple(inner_poles_for(poles[j])),
            p=len(poles[j]) - 3,
            design_inertia=J[j],
        )
        for j, m in enumerate(motors)
    ]

    def predictions(bw):
        """Per joint and scale the sampled loop's (error, peak current)."""
        objective, peaks = [], []
        for j, m in enumerate(motors):
            row, prow = [], []
            for sc in scales:
                sp = {m.name: [sc * x for x in poles[j]]}
                s = _search_settings(
                    cfg,
                    opts,
                    sampled_poles=sp,
                    estimator=sens.estimator if observer else None,
                    bandwidth=bw,
                )
                e, ip = predict_sampled(
                    conts[j],
                    s,
                    t,
                    dist[:, j] + extra[:, j],
                    current[:, j],
                    noise_counts=float(sens.encoder_noise_counts)
                    if sens.encoder
                    else 0,
                    lines=float(sens.encoder_lines) if sens.encoder else 0,
                )
                row.append(e)
                prow.append(ip)
            objective.append(row)
            peaks.append(prow)
        return objective, peaks

    def order_of(j, peaks):
        def key(k):
            over = peaks[j][k] > limits[j]
            return (over, peaks[j][k] if over else -scales[k], k)

        return sorted(range(len(scales)), key=key)

    for bw in bandwidths:
        objective, peaks = predictions(bw)
        brow = {"observer_bandwidth": bw, "joints": [], "ok": True}
        out["bandwidths"].append(brow)
        for j, m in enumerate(motors):
            jr = {"name": m.name, "scales": [], "chosen": None, "ok": False}
            brow["joints"].append(jr)
            rows = [
                {
                    "index": k,
                    "scale": scales[k],
                    "poles": [scales[k] * x for x in poles[j]],
                    "objective": objective[j][k],
                    "predicted_current": peaks[j][k],
                    "current_limit_less_margin": limits[j],
                    "evaluated": False,
                    "ok": False,
                }
                for k in range(len(scales))
            ]
            jr["scales"] = rows
            tasks = []
            for r in rows:
                sp = {m.name: r["poles"]}
                settings = [_search_settings(cfg, opts, sampled_poles=sp)]
                if observer:
                    settings.append(
                        _search_settings(
                            cfg,
                            opts,
                            sampled_poles=sp,
                            estimator=sens.estimator,
                            bandwidth=bw,
                        )
                    )
                tasks.append(
                    {
                        "motor": m,
                        "outer": poles[j],
                        "design_inertia": J[j],
                        "arm_range": tuple(ranges[j]),
                        "settings": settings,
                        "sampled": True,
                        "part": "sampled",
                    }
                )

            def batch_done(k):
                progress(k)
                on_update(table)

            win = _search_joint(
                rows, tasks, order_of(j, peaks), pool, batch_done, batch=SAMPLED_BATCH
            )
            if win is None:
                best = min(
                    (r for r in rows if r["evaluated"]),
                    key=lambda r: (r["shortfall"], -r["scale"], r["index"]),
                )
                jr["chosen"] = dict(best)
                jr["problem"] = (
                    f"{m.name}: no sampled law (scales {scales}) meets the sampled "
                    f"targets with the observer at {bw} rad/s; best "
                    f"{_poles_text(best['poles'])}: {best['figure']}"
                )
                brow["ok"] = False
            else:
                jr["chosen"] = dict(rows[win])
                jr["ok"] = True
        brow["failing_joints"] = sum(not jr["ok"] for jr in brow["joints"])
        brow["worst_objective"] = max(
            jr["chosen"]["objective"] for jr in brow["joints"]
        )
        brow["over_current"] = sum(
            jr["chosen"]["predicted_current"]
            > jr["chosen"]["current_limit_less_margin"]
            for jr in brow["joints"]
        )
        on_update(table)
    k = min(
        range(len(bandwidths)),
        key=lambda i: (
            out["bandwidths"][i]["failing_joints"],
            out["bandwidths"][i]["over_current"],
            out["bandwidths"][i]["worst_objective"],
            i,
        ),
    )
    best = out["bandwidths"][k]
    out["chosen"] = k
    for jr in best["joints"]:
        if not jr["ok"]:
            table["problems"].append(jr["problem"])
    changes = {
        "deviations.sampling.outer_poles": {
            jr["name"]: list(jr["chosen"]["poles"]) for jr in best["joints"]
        }
    }
    if observer:
        changes["deviations.sensing.observer_bandwidth"] = float(
            best["observer_bandwidth"]
        )
    out["changes"] = changes
    return out


def confirm(cfg, margin: float) -> dict:
    """One simulation of ``cfg``: worst error, peaks against the limits."""
    from drake_ff.sim.closed_loop import simulate
    from drake_ff.sim.factories import nominal_motors

    res = simulate(cfg)
    s = res.summary()
    motors = nominal_motors(cfg)
    joints, over = [], []
    for j, m in enumerate(motors):
        row = {
            "name": m.name,
            "max_abs_error": s["max_abs_tracking_error"][j],
            "max_abs_voltage": s["max_abs_voltage"][j],
            "max_abs_current": s["max_abs_current"][j],
            "voltage_limit": m.voltage_limit,
            "current_limit": m.current_limit,
        }
        for key, lim, unit in (
            ("max_abs_current", m.current_limit, "A"),
            ("max_abs_voltage", m.voltage_limit, "V"),
        ):
            if lim and row[key] > (1 - margin) * lim * (1 + 1e-9):
                over.append(
                    {
                        "joint": j,
                        "name": m.name,
                        "what": key,
                        "text": f"{m.name}: {key.replace('max_abs_', 'peak ')} "
                        f"{row[key]:.3g} {unit} > {1 - margin:g} x "
                        f"limit {lim:g} {unit}",
                    }
                )
        joints.append(row)
    worst = max(r["max_abs_error"] for r in joints)
    return {
        "joints": joints,
        "worst_error": worst,
        "within_bound": worst <= BOUND,
        "over_limits": over,
        "partial": s["partial"],
        "steps": s["steps"],
        "wall_time_s": s["wall_time_s"],
    }


def _excess(c: dict) -> float:
    """The largest peak / (limit less the margin) of a confirming run, - 1."""
    out = 0.0
    for j in c["joints"]:
        for key, lim in (
            ("max_abs_current", j["current_limit"]),
            ("max_abs_voltage", j["voltage_limit"]),
        ):
            if lim:
                out = max(out, j[key] / lim)
    return out


def confirm_and_adjust(tuned, cfg, opts, table, on_update) -> None:
    """Confirms by simulation; a sampled joint over a limit takes its next
    slower certified scale (at most ``opts.rounds`` runs).

    The run kept: the first that keeps the bound and the limits; else the
    one within the bound with the smallest excess over a limit; else the
    one with the smallest error. Its changes are the tuned configuration's.
    """
    from drake_ff.config import replace

    rounds = []
    table["confirm"] = {"rounds": rounds}
    changes = dict(table["config_changes"])
    samp = table.get("sampled")
    for r in range(int(opts.rounds)):
        c = confirm(tuned, opts.limit_margin)
        c["config_changes"] = {
            k: v for k, v in changes.items() if k.startswith("deviations.")
        }
        rounds.append(c)
        on_update(table)
        if not c["over_limits"] or samp is None or r == int(opts.rounds) - 1:
            break
        best = samp["bandwidths"][samp["chosen"]]
        moved = False
        for o in c["over_limits"]:
            jr = best["joints"][o["joint"]]
            cur = jr["chosen"]["scale"]
            slower = [x for x in jr["scales"] if x["scale"] < cur]
            for x in slower:
                if not x["evaluated"]:
                    x.update(
                        certify_candidate(_scale_task(cfg, opts, x, jr, table, o)),
                        evaluated=True,
                    )
                if x["ok"]:
                    jr["chosen"] = dict(x, note=f"slower for {o['what']}")
                    moved = True
                    break
        if not moved:
            break
        changes["deviations.sampling.outer_poles"] = {
            jr["name"]: list(jr["chosen"]["poles"]) for jr in best["joints"]
        }
        tuned = replace(cfg, **changes)

    def rank(i):
        c = rounds[i]
        feasible = c["within_bound"] and not c["over_limits"] and not c["partial"]
        return (not feasible, not c["within_bound"], _excess(c), c["worst_error"], i)

    k = min(range(len(rounds)), key=rank)
    final = rounds[k]
    changes.update(final["config_changes"])
    table["config_changes"] = changes
    if samp is not None and "deviations.sampling.outer_poles" in changes:
        best = samp["bandwidths"][samp["chosen"]]
        sp = changes["deviations.sampling.outer_poles"]
        for jr in best["joints"]:
            row = next(x for x in jr["scales"] if x["poles"] == sp[jr["name"]])
            jr["chosen"] = dict(row, note=jr["chosen"].get("note", ""))
    table["confirm"].update({key: final[key] for key in final}, kept_round=k)
    table["problems"] += [
        o["text"] + _limit_conflict(o, rounds, k, table) for o in final["over_limits"]
    ]
    if not final["within_bound"]:
        table["problems"].append(
            f"the confirming run's worst error {final['worst_error']:.3g} rad is "
            f"beyond the paper's {BOUND:g} rad"
        )
    if final["partial"]:
        table["problems"].append("the confirming simulation stopped early")


def _limit_conflict(over: dict, rounds: list, kept: int, table: dict) -> str:
    """Why a peak over a limit stayed, from the confirming runs' evidence.

    Where several sampled laws were run and none brought the joint's peak
    under the limit less the margin, the peak is set by the move and the
    plant, not by the law's speed: the text gives the peaks the laws
    reached, what the move needs without the loop, and what would resolve
    the conflict (it is the margin only when the limit itself is kept).
    """
    j, what = over["joint"], over["what"]
    peaks = [c["joints"][j][what] for c in rounds]
    if len(rounds) < 2:
        return ""
    row = rounds[0]["joints"][j]
    lim = row["current_limit" if what == "max_abs_current" else "voltage_limit"]
    unit = "A" if what == "max_abs_current" else "V"
    errors = [c["joints"][j]["max_abs_error"] for c in rounds]
    text = (
        f"; {len(rounds)} sampled laws, each slower than the last, reached "
        f"{min(peaks):.3g}-{max(peaks):.3g} {unit} (worst errors "
        f"{min(errors):.3g}-{max(errors):.3g} rad): the peak is the move's and "
        "the plant's, not the law's"
    )
    need = next(
        (d for d in table.get("demand", []) if d["joint"] == over["name"]), None
    )
    key = "current_a" if unit == "A" else "voltage_v"
    if need is not None:
        text += (
            f" (the move alone needs {need[key]:.3g} {unit} on the nominal plant; "
            "the configured deviations add the rest)"
        )
    peak = peaks[kept]
    if peak <= lim:
        text += (
            f"; the kept law's {peak:.3g} {unit} is within the limit {lim:g} "
            f"{unit} itself: --limit-margin {np.floor(1e3 * (1 - peak / lim)) / 1e3:g}"
            " or less accepts it"
        )
    else:
        text += f"; beyond the limit {lim:g} {unit}: raise it or slow the move"
    return text


def _scale_task(cfg, opts, row, jr, table, over) -> dict:
    from drake_ff.config import replace
    from drake_ff.sim.design_choice import arm_ranges, design_inertia
    from drake_ff.sim.factories import nominal_motors

    base = replace(cfg, **{"controller.inertia": "rotor+arm-mean"})
    motors = nominal_motors(base)
    j = over["joint"]
    J = design_inertia(base, motors)
    s = _search_settings(cfg, opts)
    ranges = arm_ranges(base, motors, s.payload_max)
    poles = table["joints"][j]["chosen"]["poles"]
    sp = {motors[j].name: row["poles"]}
    samp = table["sampled"]
    settings = [_search_settings(cfg, opts, sampled_poles=sp)]
    if samp["observer"]:
        bw = samp["bandwidths"][samp["chosen"]]["observer_bandwidth"]
        settings.append(
            _search_settings(
                cfg, opts, sampled_poles=sp, estimator=samp["estimator"], bandwidth=bw
            )
        )
    return {
        "motor": motors[j],
        "outer": poles,
        "design_inertia": J[j],
        "arm_range": tuple(ranges[j]),
        "settings": settings,
        "sampled": True,
        "part": "sampled",
    }


# --------------------------------------------------------------------------
# Output.


def better_order(first: dict, second: dict) -> dict:
    """Of two tunes of the same problem at p = 1 and p = 2, the one to keep.

    The one that meets its targets; of two that do (or two that do not), the
    one whose confirming run has the smaller worst error (p = 1 on a tie, the
    simpler law). The kept table records both in ``p_search``.
    """

    def key(t):
        worst = (t.get("confirm") or {}).get("worst_error", math.inf)
        return (not t["ok"], worst)

    tables = {int(first["config_changes"].get("controller.p", 1)): first}
    tables[int(second["config_changes"].get("controller.p", 2))] = second
    kept = dict(min(tables.values(), key=key))
    kept["wall_time_s"] = sum(t.get("wall_time_s", 0.0) for t in tables.values())
    kept["poles_by_p"] = {
        str(p): t["config_changes"]["controller.outer_poles"]
        for p, t in sorted(tables.items())
        if t["ok"] and "controller.outer_poles" in t["config_changes"]
    }
    kept["p_search"] = {
        str(p): {
            "ok": t["ok"],
            "worst_error_rad": (t.get("confirm") or {}).get("worst_error"),
            "problems": t["problems"][:3],
        }
        for p, t in sorted(tables.items())
    }
    return kept


def tuned_config(cfg, table: dict):
    """``cfg`` with the tuned fields of ``table`` filled in."""
    from drake_ff.config import replace

    changes = table.get("config_changes") or {}
    return replace(cfg, **changes) if changes else cfg


def _absolute_paths(data, base: Path | None):
    """Relative file paths of a configuration's data made absolute."""
    keys = {"model_file", "motor_file", "folder", "path", "design_file", "file"}
    if isinstance(data, dict):
        out = {}
        for k, v in data.items():
            if (
                k in keys
                and isinstance(v, str)
                and v
                and not os.path.isabs(v)
                and base is not None
                and "://" not in v
            ):
                out[k] = str((base / v).resolve())
            else:
                out[k] = _absolute_paths(v, base)
        return out
    if isinstance(data, list):
        return [_absolute_paths(v, base) for v in data]
    return data


def save_preset(cfg, table: dict, name: str) -> Path:
    """Writes the tuned design into the robot folder's design file.

    The preset ``name`` (its outer poles per joint, the design-inertia rule
    ``rotor+arm-mean``, a reason per joint with its certified figures) becomes
    the design file's default; the tuned sampled laws, if any, its
    ``sampled_outer_poles``. A folder without a design file gets
    ``design.yaml`` and the descriptor's ``design_file`` names it (a line
    appended to robot.yaml, nothing else changed).

    Returns:
        The design file's path.

    Raises:
        ConfigError: a robot without a folder, or a name that is not a word.
    """
    import re

    from drake_ff.config import parse_poles
    from drake_ff.loader import dump_yaml, read_yaml
    from drake_ff.robots.robot import DESCRIPTOR_FILE

    if not re.fullmatch(r"[A-Za-z][\w+-]*", name):
        raise ConfigError(
            f"--save-preset = {name!r}; allowed: a name of letters, digits, "
            "'_', '-' or '+', starting with a letter"
        )
    robot = cfg.robot.resolve()
    if robot.folder is None:
        raise ConfigError(
            f"--save-preset {name}: robot '{robot.name}' is a model file and a "
            "motor file without a folder; allowed: a robot folder (robot.name "
            "or robot.folder) to save its design file in"
        )
    folder = Path(robot.folder)
    path = Path(robot.descriptor.design_file or folder / "design.yaml")
    data = read_yaml(path) if path.is_file() else {}
    if not isinstance(data, dict):
        data = {}
    changes = table.get("config_changes") or {}
    by_p = table.get("poles_by_p") or {
        str(changes.get("controller.p", cfg.controller.p)): changes[
            "controller.outer_poles"
        ]
    }
    reasons = [
        f"drake-ff tune: {jr['chosen']['binding'] or 'every target met'}; "
        f"predicted error {jr['chosen']['objective']:.3g} rad"
        for jr in table["joints"]
    ]
    data.setdefault("presets", {})[name] = {
        "inertia": "rotor+arm-mean",
        "reasons": reasons,
        "outer_poles": {
            int(p): [
                [float(z.real) if z.imag == 0 else [z.real, z.imag] for z in r]
                for r in parse_poles(rows, "controller.outer_poles")
            ]
            for p, rows in by_p.items()
        },
    }
    data["default_preset"] = name
    sampled = changes.get("deviations.sampling.outer_poles")
    if sampled:
        data["sampled_outer_poles"] = {
            k: [float(x) for x in v] for k, v in sampled.items()
        }
    header = (
        f"# Default designs of {robot.title}, written by drake-ff tune "
        "(--save-preset); a preset per name, the default one first used.\n"
    )
    _files().atomic_write_text(path, header + dump_yaml(data))
    if not robot.descriptor.design_file:
        descriptor = folder / DESCRIPTOR_FILE
        text = descriptor.read_text()
        _files().atomic_write_text(
            descriptor,
            text.rstrip("\n")
            + "\n# Default designs (drake-ff tune --save-preset).\n"
            + f"design_file: {path.name}\n",
        )
    from drake_ff.robots import robot as robot_module
    from drake_ff.robots.presets import load_presets

    robot_module._CACHE.clear()
    load_presets.cache_clear()
    return path


def write_outputs(cfg, table: dict, out, *, config_path=None) -> dict:
    """Writes ``out/config.yaml``, ``out/design.json`` and ``out/tune.json``.

    Returns:
        ``{"config", "design", "certificate"}``: the tuned configuration, its
        design (None if refused) and its certificate's verdict.
    """
    from drake_ff.config import config_to_data
    from drake_ff.errors import DesignError
    from drake_ff.loader import dump_yaml
    from drake_ff.sim.factories import design_for

    files = _files()
    out = Path(out)
    tuned = tuned_config(cfg, table)
    base = Path(config_path).resolve().parent if config_path else Path.cwd()
    data = _absolute_paths(config_to_data(tuned), base)
    files.atomic_write_text(
        out / "config.yaml",
        "# drake-ff tune: the input configuration with the tuned fields filled in\n"
        + dump_yaml(data),
    )
    result = {"config": tuned, "design": None, "certificate": None}
    try:
        design = design_for(tuned)
    except DesignError as e:
        table["problems"].append(f"the tuned design is refused: {e}")
        table["ok"] = False
        files.atomic_write_json(out / "tune.json", table)
        return result
    try:
        cert = _cert().certificate_for(tuned, design)
    except ConfigError as e:
        # The certificate's linearization of a sampled configuration as its
        # continuous counterpart can be refused by the configuration's own
        # checks; the certificate proper is kept.
        cert = _cert().certificate_for(tuned, design, linearize=False)
        cert["linearization"] = {
            "skipped": str(e).splitlines()[0],
            "right_half_plane": False,
        }
    jd = design.to_json()
    jd["arm_inertia"] = cert.pop("arm_inertia")
    jd["certificate"] = cert
    files.atomic_write_json(out / "design.json", jd)
    table["certificate"] = {
        "ok": bool(cert["ok"]),
        "joints": {j["name"]: bool(j["verdict"]["ok"]) for j in cert["joints"]},
        "problems": list(cert["problems"]),
    }
    if table.get("sampled") and table["sampled"].get("observer"):
        from drake_ff.studies.servo import estimator_certificate

        ec = estimator_certificate(tuned, design)
        table["estimator_certificate"] = {
            "ok": bool(ec["ok"]),
            "joints": {j["name"]: bool(j["verdict"]["ok"]) for j in ec["joints"]},
            "problems": list(ec["problems"]),
        }
        if not ec["ok"]:
            table["problems"] += [
                p for p in ec["problems"] if p not in table["problems"]
            ]
    if not cert["ok"]:
        table["problems"] += [p for p in cert["problems"] if p not in table["problems"]]
    table["ok"] = not table["problems"]
    files.atomic_write_json(out / "tune.json", table)
    result |= {"design": design, "certificate": table["certificate"]}
    return result
