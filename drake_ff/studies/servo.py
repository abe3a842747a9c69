"""The paper's claim on a real servo: sampled-loop margins and related studies.

:func:`sampled_loop_gain` breaks the loop of one joint (on its rotor, plus an
optional arm inertia) at the motor's voltage input, with the plant
discretized by a zero-order hold and the sampled law of
:mod:`drake_ff.systems.discrete_compensator` (its delay included), so the
margins of the emulated and of the discrete design can be compared at a
given sample rate (:func:`sampled_margins`).

Joint 1's current
-----------------
On the realistic servo (:data:`REALISTIC`) joint 1 is the joint closest to
its current limit (4 A, the motor file's, assumed). The feedforward,
computed with the file's R and Km, gives the warm motor (R +30 %, Km -5 %)
about 27 % less torque than the trajectory needs (0.95 / 1.3), and most of
joint 1's steady current after the start is friction. The model observer
runs on the file's motor too and predicts the commanded acceleration, so
the feedback sees the shortfall only slowly (through the counted angle and
the load state), and how fast it then catches up sets the current's peak:
joint 1's sampled law (the design file's ``sampled_outer_poles``, [-200,
-200, -25, -25], as ``deviations.sampling.outer_poles``) lets it fall
behind, within the paper's 0.0014 rad, and catches up with a current below
the limit; the counts' noise adds a little on top. Faster laws catch up with
more current and exceed the limit; the slow pole pair sets most of the
transient, the fast pair less. The observer at 600 rad/s is what makes every
joint box-stable with it in the certificate's loop
(:func:`estimator_certificate`; a slower observer leaves joint 1's box
unstable); with the scenario's law the observer's bandwidth moves the
current less. What the slow law costs is joint 1's error and its
sensitivity to friction the feedforward does not know (README "Real
servo"). No current limit acts in the model: the demand is what it is, not
clamped. The manual's servo page (docs/servo.md) has the measured currents
and errors over seeds, pole sets and observer bandwidths.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from drake_ff.design import Design, zoh_discretize
from drake_ff.sim.certificate import joint_plant
from drake_ff.systems.discrete_law import SampledLaw, discrete_law


def sampled_loop_gain(law: SampledLaw, motor, *, extra_inertia: float = 0.0):
    """``L(z) = -u / v`` of a one-joint law (``law.n == 1``), control.ss.

    State ``[x_plant (3), w (p), r (1)]``: the injected voltage ``v`` drives
    the ZOH plant, the law computes ``u_k = C w + D_x x + F r`` and for d = 1
    the loop returns the voltage of the previous sample (``r``).
    """
    import control

    h, p, d = law.period, law.p, law.delay
    A, B, Cm = joint_plant(motor, extra_inertia)
    Phi, Gam = zoh_discretize(A, B, h)
    Dx = law.D[:, :3] @ Cm
    Bx = law.Bd[:, :3] @ Cm
    ns = 3 + p + 1
    M = np.zeros((ns, ns))
    M[:3, :3] = Phi
    M[3 : 3 + p, :3] = Bx
    M[3 : 3 + p, 3 : 3 + p] = law.Ad
    u_row = np.hstack([Dx, law.C, law.F])
    M[ns - 1] = u_row
    Bl = np.zeros((ns, 1))
    Bl[:3] = Gam
    Cl = -(np.eye(ns)[ns - 1 : ns] if d else u_row)
    return control.ss(M, Bl, Cl, np.zeros((1, 1)), h)


def current_noise_rms(
    law: SampledLaw,
    motor,
    resolution: float,
    *,
    extra_inertia: float = 0.0,
    observer=None,
) -> float:
    """The current's rms [A] from one count of white angle noise, linear loop.

    One joint's sampled loop (:func:`drake_ff.sim.certificate.sampled_loop`,
    the law at ``law``, an observer or the exact state) closed, driven by
    white noise of std ``resolution * sqrt(1 + 1/12)`` [rad] (one count of
    noise plus the count's own quantization, taken as white) on the angle
    the law and the observer read; the steady-state rms of the motor
    current (the plant's third state) from the discrete Lyapunov equation.
    Infinite for an unstable loop.
    """
    from drake_ff.sim.certificate import joint_plant, sampled_loop

    A, B, C = sampled_loop(law, motor, extra_inertia, observer)
    Acl = A + B @ C
    if np.max(np.abs(np.linalg.eigvals(Acl))) >= 1.0:
        return float("inf")
    # Column 0 of the closed loop is what the angle does: through the plant's
    # own dynamics (Phi's first column) and through the measurement read by
    # the law and the observer; the noise enters by the second part only.
    Phi, _ = zoh_discretize(
        *joint_plant(motor, extra_inertia)[:2], law.period, method="series"
    )
    b = Acl[:, 0].copy()
    b[:3] -= Phi[:, 0]
    sigma = float(resolution) * np.sqrt(1.0 + 1.0 / 12.0)
    P = discrete_gramian(Acl, np.outer(b, b) * sigma**2)
    return float(np.sqrt(P[2, 2]))


def discrete_gramian(A, Q, *, rtol: float = 1e-13, max_doublings: int = 60):
    """``P = sum_k A^k Q (A^k)^T``, the solution of ``P = A P A^T + Q``.

    By doubling (Smith's method: ``P <- P + A P A^T``, ``A <- A^2``), which
    needs no linear solve: the loop's states differ in scale by many orders
    of magnitude (angles against integrator states), where the Kronecker
    form of the direct solver is singular to working precision. ``A`` must
    be stable (spectral radius < 1).
    """
    P = np.array(Q, dtype=float)
    Ak = np.array(A, dtype=float)
    for _ in range(max_doublings):
        step = Ak @ P @ Ak.T
        P = P + step
        Ak = Ak @ Ak
        if np.max(np.abs(step)) <= rtol * np.max(np.abs(P)):
            break
    return P


def _margins_of(L) -> dict:
    from drake_ff.studies.analysis import classical_margins

    stable = bool(np.all(np.abs(np.linalg.eigvals(_closed(L))) < 1.0))
    return {"stable": stable, **classical_margins(L)}


def _closed(L):
    """State matrix of the loop closed with unit negative feedback on L."""
    A, B, C = (np.asarray(m) for m in (L.A, L.B, L.C))
    return A - B @ C


def sampled_margins(
    design: Design,
    *,
    sample_rates=(1000.0, 500.0),
    delays=(0, 1),
    methods=("emulated", "discrete"),
    extra_inertia=None,
) -> list[dict]:
    """Margins of each joint's sampled loop, per rate, delay and design method.

    ``extra_inertia`` (per joint, [kg m^2], added to the rotor's ``G^2 Jm``)
    defaults to what the design assumes (its design inertia minus the rotor's,
    0 for a rotor-only design), the plant the gains were computed for.

    Returns:
        rows ``{"joint", "sample_rate_hz", "delay", "method", "stable",
        "phase_margin_deg", "upper_gain_margin_db", "lower_gain_margin_db",
        "delay_margin_s", "crossover_rad_s"}``.
    """
    rows = []
    for j, jd in enumerate(design):
        one = Design(joints=[jd])
        if extra_inertia is None:
            rotor = jd.motor.gear_ratio**2 * jd.motor.rotor_inertia
            extra = max(0.0, float(getattr(jd, "design_inertia", rotor)) - rotor)
        else:
            extra = float(extra_inertia[j])
        for rate in sample_rates:
            for d in delays:
                for method in methods:
                    law = discrete_law(one, 1.0 / rate, delay=d, method=method)
                    m = _margins_of(
                        sampled_loop_gain(law, jd.motor, extra_inertia=extra)
                    )
                    rows.append(
                        {
                            "joint": jd.name,
                            "sample_rate_hz": rate,
                            "delay": d,
                            "method": method,
                            "extra_inertia": extra,
                        }
                        | m
                    )
    return rows


# --- The realistic servo scenario ------------------------------------------------


@dataclass(frozen=True)
class ServoOptions:
    """What the servo card and the real plant add to the ideal loop.

    Every field in SI units; :data:`REALISTIC` is the realistic servo.
    """

    # Compensator (and encoder/observer) sample rate [Hz] (> 0).
    sample_rate: float = 1000.0
    # Computation delay [samples]: 0 or 1.
    delay: int = 1
    # "discrete" (designed for the sampled, delayed plant) or "emulated".
    method: str = "discrete"
    # The discrete law's own outer poles for named joints, ``((name, (p + 3
    # poles [1/s])), ...)`` (deviations.sampling.outer_poles); () = the
    # controller's poles on every joint; None = the robot's design file's
    # sampled laws (its ``sampled_outer_poles``; the controller's without).
    sampled_outer_poles: tuple | None = ()
    # Encoder counting and the observer on (False: the exact state sampled).
    encoder: bool = True
    # Encoder lines per motor revolution (x4 quadrature); 0 = the motor file's
    # encoder_counts.
    encoder_lines: float = 0.0
    # Estimator of theta', theta'' from the counts: "model" (the motor model
    # driven by the applied voltage, with a load state) or "kinematic"
    # (drake_ff.systems.encoder), and its bandwidth w_o [rad/s] (> 0).
    estimator: str = "model"
    observer_bandwidth: float = 300.0
    # Angle noise std in encoder counts, per joint (>= 0), seeded.
    angle_noise_counts: float = 1.0
    noise_seed: int = 0
    # Clip at the motor file's voltage limit, back-calculation anti-windup.
    voltage_saturation: bool = True
    anti_windup_time_constant: float = 0.005
    # Coulomb friction in the plant (motor file's Tc+, Tc-), scaled with Bm.
    friction: bool = True
    friction_scale: float = 1.0
    # Half width of the friction ramp through zero speed [rad/s], plant and
    # feedforward alike.
    friction_velocity: float = 0.01
    # The compensator's Coulomb feedforward from the motor file's values.
    friction_feedforward: bool = True
    # Warm motor: the simulated R and Km = Kb scaled (the design keeps the file's).
    resistance_scale: float = 1.3
    torque_constant_scale: float = 0.95

    def validate(self, where: str = "servo") -> None:
        from drake_ff.errors import ConfigError

        for name in (
            "sample_rate",
            "observer_bandwidth",
            "anti_windup_time_constant",
            "friction_velocity",
            "resistance_scale",
            "torque_constant_scale",
        ):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and np.isfinite(v) and v > 0):
                raise ConfigError(f"{where}.{name} = {v!r}; allowed: a number > 0")
        for name in ("encoder_lines", "angle_noise_counts", "friction_scale"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and np.isfinite(v) and v >= 0):
                raise ConfigError(f"{where}.{name} = {v!r}; allowed: a number >= 0")
        if self.delay not in (0, 1):
            raise ConfigError(f"{where}.delay = {self.delay!r}; allowed: 0 or 1")
        if self.estimator not in ("model", "kinematic"):
            raise ConfigError(
                f"{where}.estimator = {self.estimator!r}; allowed: model, kinematic"
            )
        if self.method not in ("discrete", "emulated"):
            raise ConfigError(
                f"{where}.method = {self.method!r}; allowed: discrete, emulated"
            )

    def replace(self, **changes) -> ServoOptions:
        out = dataclasses.replace(self, **changes)
        out.validate()
        return out


#: The realistic servo scenario: 1 kHz, one sample of delay, 1000-line
#: encoder (x4), one count of noise, saturation at the motor file's limit, the
#: sourced friction with its feedforward, a warm motor (R +30 %, Km -5 %);
#: the robot's sampled laws (its design file's ``sampled_outer_poles``), the
#: motor-model observer at 600 rad/s.
REALISTIC = ServoOptions(
    encoder_lines=1000.0, observer_bandwidth=600.0, sampled_outer_poles=None
)


def sampled_poles_of(cfg, opts: ServoOptions) -> dict | None:
    """The sampled laws' poles ``{joint: [poles]}`` a servo sets, or None."""
    poles = opts.sampled_outer_poles
    if poles is None:
        presets = cfg.robot.resolve().presets
        return dict(presets.sampled_outer_poles) if presets else None
    return {name: [float(z) for z in row] for name, row in poles} or None


def servo_spec(cfg, opts: ServoOptions):
    """``cfg`` with the servo's deviations and integrator settings set.

    Every option maps onto a field of the loop specification
    (``deviations.sampling``, ``.sensing``, ``.friction``, ``.saturation``,
    ``.mismatch``), so the same run is ``drake-ff simulate --config
    examples/realistic.yaml`` for :data:`REALISTIC`. Simulation: RK3 at fixed
    steps of half a sample (``simulation.error_control: false``), logs once per
    sample. Why: error control shrinks every step after a voltage step, so
    fixed steps keep the run close to an error-controlled one at a fraction
    of its steps; an implicit method (radau3, implicit Euler) at a full
    sample costs more in Newton iterations and Jacobians than the halved
    step count saves (and implicit Euler is only first order); RK3 at a full
    1 ms step is unstable (the warm wrist's electrical pole, -R/L, times 1 ms
    lies outside RK3's stability region); RK2 at h/2 under-resolves the
    wrist's current. The manual's performance page has the measured
    comparison of the integrators (errors, peak currents, times).
    """
    from drake_ff.config import replace

    opts.validate()
    h = 1.0 / opts.sample_rate
    return replace(
        cfg,
        **{
            "deviations.sampling.rate": opts.sample_rate,
            "deviations.sampling.delay": opts.delay,
            "deviations.sampling.method": opts.method,
            "deviations.sampling.outer_poles": sampled_poles_of(cfg, opts),
            "deviations.sensing.encoder": opts.encoder,
            "deviations.sensing.encoder_lines": opts.encoder_lines,
            "deviations.sensing.encoder_noise_counts": opts.angle_noise_counts
            if opts.encoder
            else 0.0,
            "deviations.sensing.observer_bandwidth": opts.observer_bandwidth,
            "deviations.sensing.estimator": opts.estimator,
            "deviations.sensing.noise_seed": opts.noise_seed,
            "deviations.saturation.enabled": opts.voltage_saturation,
            "deviations.saturation.anti_windup_time_constant": (
                opts.anti_windup_time_constant
            ),
            "deviations.friction.coulomb": opts.friction,
            "deviations.friction.shape": "ramp",
            "deviations.friction.velocity": opts.friction_velocity,
            "deviations.friction.coulomb_scale": opts.friction_scale,
            "deviations.friction.feedforward": opts.friction_feedforward,
            "deviations.mismatch.viscous_friction_scale": opts.friction_scale,
            "deviations.mismatch.resistance_scale": opts.resistance_scale,
            "deviations.mismatch.torque_constant_scale": opts.torque_constant_scale,
            "simulation.integrator": "runge_kutta3",
            "simulation.error_control": False,
            "simulation.max_step": 0.5 * h,
            "simulation.log_period": h,
        },
    )


def servo_simulation(cfg, opts: ServoOptions):
    """The specification of a servo run (kept name): :func:`servo_spec`."""
    return servo_spec(cfg, opts)


def build_servo_kwargs(
    cfg, opts: ServoOptions, controller: str = "robust_feedforward", *, design=None
) -> dict:
    """``build_closed_loop`` arguments of one controller on the real servo.

    Built by the factories from :func:`servo_spec` (the paper's compensator
    as the sampled law, the baselines sampled at the same rate and delay
    behind the same encoder and clip); ``build_closed_loop(servo_spec(cfg,
    opts), **kwargs)`` runs it (``cfg`` may already be that spec).
    """
    from drake_ff.config import controller_of_name
    from drake_ff.sim import factories

    spec_cfg = servo_spec(cfg, opts)
    nominal = factories.nominal_motors(spec_cfg)
    design = factories.design_for(spec_cfg, nominal) if design is None else design
    from drake_ff.robots.motors import MotorSet

    nominal = MotorSet(joints=[d.motor for d in design], robot=cfg.robot.resolve())
    spec = controller_of_name(controller, spec_cfg.controller)
    ctrl = factories.make_controller(spec_cfg, design, nominal, spec=spec)
    return {
        "design": design,
        "controller": ctrl,
        "extend": None,
        "sample_period": 1.0 / opts.sample_rate,
        "num_joints": len(nominal),
    }


def run_servo_case(
    cfg,
    opts: ServoOptions,
    controller: str = "robust_feedforward",
    *,
    design=None,
    keep_results: bool = False,
):
    """One run on the real servo; a CaseResult (diverged when the guard stops it).

    The run uses :func:`servo_simulation` settings and the divergence guard
    (angle, speed, current and voltage envelopes).
    """
    from drake_ff.sim.closed_loop import build_closed_loop, simulate
    from drake_ff.sim.guard import DivergenceGuard
    from drake_ff.studies.robustness import CaseResult

    run_cfg = servo_simulation(cfg, opts)
    kwargs = build_servo_kwargs(run_cfg, opts, controller, design=design)
    kwargs.pop("sample_period"), kwargs.pop("num_joints")
    loop = build_closed_loop(run_cfg, **kwargs)
    guard = DivergenceGuard(loop)
    try:
        res = simulate(run_cfg, loop=loop, monitors=(guard,))
    except RuntimeError as e:
        return CaseResult(
            summary={}, max_error=float("inf"), diverged=True, notes=[str(e)]
        )
    s = res.summary()
    err = float(np.max(s["max_abs_tracking_error"]))
    diverged = bool(res.partial) or not np.isfinite(err)
    notes = [guard.stop["message"]] if guard.stop else []
    return CaseResult(
        summary=s,
        max_error=float("inf") if diverged else err,
        diverged=diverged,
        notes=notes,
        results=res if keep_results else None,
    )


# --- Studies on the realistic scenario -------------------------------------------

#: The effects of the realistic scenario, in the order the budget reports them:
#: ``(name, label, changes that switch it off, changes that switch it on
#: alone on the ideal servo)``. Sampling itself is not switched: the encoder,
#: the observer and the delay only exist sampled; the budget reports it as the
#: ideal servo (1 kHz, exact samples) against the continuous ideal run.
EFFECTS = (
    ("delay", "one sample of computation delay", {"delay": 0}, {"delay": 1}),
    (
        "encoder",
        "1000-line encoder + observer (off: exact samples)",
        {"encoder": False},
        {"encoder": True},
    ),
    (
        "noise",
        "angle noise, 1 count std (needs the encoder)",
        {"angle_noise_counts": 0.0},
        {"encoder": True, "angle_noise_counts": 1.0},
    ),
    (
        "friction",
        "Coulomb friction (motor file)",
        {"friction": False},
        {"friction": True},
    ),
    (
        "friction_ff",
        "friction feedforward (a compensation)",
        {"friction_feedforward": False},
        {"friction_feedforward": True},
    ),
    (
        "saturation",
        "voltage limit (motor file)",
        {"voltage_saturation": False},
        {"voltage_saturation": True},
    ),
    (
        "warm_motor",
        "warm motor: R +30 %, Km -5 %",
        {"resistance_scale": 1.0, "torque_constant_scale": 1.0},
        {"resistance_scale": 1.3, "torque_constant_scale": 0.95},
    ),
)


def ideal_servo(opts: ServoOptions = None) -> ServoOptions:
    """Every effect of :data:`EFFECTS` off: sampled, exact samples, no delay."""
    opts = REALISTIC if opts is None else opts
    changes = {}
    for _, _, off, _ in EFFECTS:
        changes.update(off)
    return opts.replace(**changes)


def _row(case) -> dict:
    s = case.summary
    return {
        "max_error_rad": case.max_error,
        "max_error_per_joint_rad": s.get("max_abs_tracking_error"),
        "max_abs_voltage_v": s.get("max_abs_voltage"),
        "max_abs_current_a": s.get("max_abs_current"),
        "diverged": case.diverged,
        "notes": case.notes,
    }


def effect_budget(cfg, opts: ServoOptions = None, *, design=None) -> dict:
    """The realistic scenario with each effect off in turn, and each alone.

    Returns:
        ``{"realistic": row, "ideal_servo": row, "ideal_continuous": row (the
        continuous compensator, exact signals), "effects": [{"name",
        "label", "without": row, "alone": row}]}`` with rows of max errors
        per joint [rad], peak voltages [V] and currents [A].
    """
    from drake_ff.sim.closed_loop import design_for

    opts = REALISTIC if opts is None else opts
    design = design_for(cfg) if design is None else design
    ideal = ideal_servo(opts)
    from drake_ff.studies.robustness import run_case

    out = {
        "realistic": _row(run_servo_case(cfg, opts, design=design)),
        "ideal_servo": _row(run_servo_case(cfg, ideal, design=design)),
        "ideal_continuous": _row(run_case(cfg, design=design)),
        "effects": [],
    }
    for name, label, off, on in EFFECTS:
        out["effects"].append(
            {
                "name": name,
                "label": label,
                "without": _row(
                    run_servo_case(cfg, opts.replace(**off), design=design)
                ),
                "alone": _row(run_servo_case(cfg, ideal.replace(**on), design=design)),
            }
        )
    return out


def friction_study(
    cfg, opts: ServoOptions = None, *, scales=(0.5, 1.0, 1.5), design=None
) -> list[dict]:
    """The plant's friction at ``scales`` x the file's, feedforward on and off.

    The feedforward always uses the file's values (1x): a compensation that
    helps only when its model is exact would show here.
    """
    from drake_ff.sim.closed_loop import design_for

    opts = REALISTIC if opts is None else opts
    design = design_for(cfg) if design is None else design
    rows = []
    for scale in scales:
        for ff in (True, False):
            o = opts.replace(friction_scale=scale, friction_feedforward=ff)
            rows.append(
                {"friction_scale": scale, "feedforward": ff}
                | _row(run_servo_case(cfg, o, design=design))
            )
    return rows


def seed_study(cfg, opts: ServoOptions = None, *, seeds=range(5), design=None):
    """The realistic scenario for several noise seeds; the worst figures."""
    from drake_ff.sim.closed_loop import design_for, nominal_motors

    opts = REALISTIC if opts is None else opts
    design = design_for(cfg) if design is None else design
    motors = nominal_motors(cfg)
    vlim = np.array(motors.column("voltage_limit"))
    ilim = np.array(motors.column("current_limit"))
    rows = []
    for seed in seeds:
        r = _row(run_servo_case(cfg, opts.replace(noise_seed=int(seed)), design=design))
        rows.append({"seed": int(seed)} | r)
    done = [r for r in rows if not r["diverged"]]
    worst_err = (
        np.max([r["max_error_per_joint_rad"] for r in done], axis=0) if done else None
    )
    worst_v = np.max([r["max_abs_voltage_v"] for r in done], axis=0) if done else None
    worst_i = np.max([r["max_abs_current_a"] for r in done], axis=0) if done else None
    return {
        "runs": rows,
        "diverged": len(rows) - len(done),
        "worst_error_per_joint_rad": None if worst_err is None else worst_err.tolist(),
        "worst_error_rad": None if worst_err is None else float(worst_err.max()),
        "worst_voltage_v": None if worst_v is None else worst_v.tolist(),
        "worst_current_a": None if worst_i is None else worst_i.tolist(),
        "voltage_limit_v": vlim.tolist(),
        "current_limit_a": ilim.tolist(),
        "voltages_within_limits": bool(
            worst_v is not None and np.all(worst_v <= vlim * (1 + 1e-9))
        ),
        "currents_within_limits": bool(worst_i is not None and np.all(worst_i <= ilim)),
    }


#: Speed target of the realistic scenario: simulated time / wall time.
REALISTIC_REALTIME_MIN = 5.0


def realistic_timing(cfg, opts: ServoOptions = None, *, runs: int = 3, design=None):
    """Median wall time of the realistic scenario (one warm-up run first).

    Same measure as the bench's drake_ff figure: a built loop, then
    ``simulate`` (new Simulator, initial condition, integration, logs).
    """
    import time

    from drake_ff.sim.closed_loop import build_closed_loop, simulate

    opts = REALISTIC if opts is None else opts
    run_cfg = servo_simulation(cfg, opts)
    kwargs = build_servo_kwargs(run_cfg, opts, design=design)
    kwargs.pop("sample_period"), kwargs.pop("num_joints")
    loop = build_closed_loop(run_cfg, **kwargs)
    res = simulate(run_cfg, loop=loop)
    walls = []
    for _ in range(runs):
        start = time.perf_counter()
        res = simulate(run_cfg, loop=loop)
        walls.append(time.perf_counter() - start)
    wall = float(np.median(walls))
    duration = run_cfg.simulation.duration
    return {
        "realistic_s": wall,
        "realistic_realtime_factor": duration / wall,
        "realistic_steps": int(res.steps),
        "realistic_max_error_rad": float(np.max(np.abs(res.tracking_error))),
        "realistic_settings": {
            "sample_rate_hz": opts.sample_rate,
            "delay_samples": opts.delay,
            "integrator": run_cfg.simulation.integrator,
            "max_step_s": run_cfg.simulation.max_step,
            "error_control": run_cfg.simulation.error_control,
        },
    }


def guarded_servo_run(cfg, opts: ServoOptions = None, *, design=None):
    """The realistic run for the paper command: ``(results, guard, run_cfg)``.

    The paper's controller on the real servo (:func:`build_servo_kwargs`), with
    :func:`servo_simulation` settings and the divergence guard; a guard stop
    gives partial results (``results.partial``), it does not raise.
    """
    from drake_ff.sim.closed_loop import build_closed_loop, simulate
    from drake_ff.sim.guard import DivergenceGuard
    from drake_ff.sim.progress import ProgressBar

    opts = REALISTIC if opts is None else opts
    run_cfg = servo_simulation(cfg, opts)
    kwargs = build_servo_kwargs(run_cfg, opts, design=design)
    kwargs.pop("sample_period"), kwargs.pop("num_joints")
    loop = build_closed_loop(run_cfg, **kwargs)
    guard = DivergenceGuard(loop)
    with ProgressBar(run_cfg.simulation.duration, desc="realistic") as bar:
        res = simulate(run_cfg, loop=loop, monitors=[guard, bar])
    res.info["scenario"] = "realistic"
    res.info["servo"] = dataclasses.asdict(opts)
    return res, guard, run_cfg


def estimator_certificate(cfg, design=None, *, inertia_points=None) -> dict:
    """The robustness certificate with the configured encoder's observer in
    the sampled loop (:func:`drake_ff.sim.certificate.certify` with
    ``Settings.estimator`` set from ``deviations.sensing``).

    The default certificate assumes the sampled law reads the exact state;
    this one closes the loop through the observer (the angle exact,
    quantization and noise left out), with the observer's model the
    design's while the plant varies over the box. The sampled law is the
    servo's: ``deviations.sampling.outer_poles`` applied by the settings
    (:func:`~drake_ff.sim.certificate.settings_for`).
    On the realistic servo (examples/realistic.yaml, default design), its
    own sampled laws (the design file's) with the model observer at 600
    rad/s are what makes every joint box-stable: a slower observer, or a
    faster joint 1 law, leaves joint 1's box unstable, and with the
    controller's poles neither observer keeps any joint's box stable.
    Observers designed for the loop recover the margin of the controller's
    poles only with the noise: a Kalman filter with a large fictitious input
    noise (loop-transfer recovery,
    :func:`drake_ff.systems.encoder.kalman_observer_matrices`) makes joint
    1's box stable, at the price of much more current noise per count
    (README "Real servo"). The manual's servo page (docs/servo.md) has the
    measured margins of each joint, observer and law.
    """
    from drake_ff.sim.certificate import certify, settings_for
    from drake_ff.sim.closed_loop import design_for, nominal_motors
    from drake_ff.sim.design_choice import arm_ranges

    design = design_for(cfg) if design is None else design
    s = settings_for(cfg, inertia_points=inertia_points)
    sens = cfg.deviations.sensing
    if sens.encoder:
        s.estimator = sens.estimator
        s.observer_bandwidth = float(sens.observer_bandwidth)
    motors = nominal_motors(cfg)
    return certify(design, arm_ranges(cfg, motors, s.payload_max), s)
