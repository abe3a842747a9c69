"""The pre-run check: does the demanded motion stay within the robot's limits?

A continuous-time MultibodyPlant does not enforce joint limits, and the DC
motors in the diagram have no saturation, so a run whose trajectory leaves the
robot's envelope goes on without complaint. This module says so before the
run, from the configuration alone:

- desired joint angles outside the model's joint limits (URDF, arm scenarios
  only: the "no-load" scenario has no arm);
- desired joint speeds beyond the motor file's ``speed_limit / |G|``;
- the voltages and currents the motors would need to follow the desired
  trajectory exactly, estimated from the motor equations with the bare arm's
  inverse dynamics as the load, against ``voltage_limit`` and
  ``current_limit``.

After a run, :func:`check_results` compares the logged signals with the same
limits. Every finding is a :class:`LimitViolation`; :func:`report` logs each
as a warning, or raises one :class:`~drake_ff.errors.ConfigError` naming all of
them with ``strict=True``.

The check samples the trajectory (any kind: its system's ``values(t)``, at
``SAMPLES_PER_SECOND`` plus the times where its pieces meet or, for eq. (32),
where angle and speed peak), so it assumes no shape. The paper's default
trajectory (``a = 0.5`` rad on every joint) takes joint 3 to 1 rad, beyond
the default robot's +45 degree (0.785 rad) limit: the check reports it on
every default run.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass

import numpy as np

from drake_ff.config import LoopSpec
from drake_ff.errors import ConfigError
from drake_ff.robots.motors import MotorSet

log = logging.getLogger("drake_ff")

#: Samples per second of the desired trajectory for the check [1/s]. For
#: motions of order 1 s, 2000/s resolves every extremum to well below 1e-5
#: of its value; each trajectory adds its own special times (eq. 32's
#: extrema, a spline's breaks).
SAMPLES_PER_SECOND = 2000


@dataclass(frozen=True)
class LimitViolation:
    """One limit the demanded motion exceeds, on one joint.

    Attributes:
        joint: the joint's name (as in the model).
        quantity: ``"angle"`` [rad], ``"speed"`` [rad/s], ``"voltage"`` [V]
            or ``"current"`` [A].
        value: the worst demanded value, signed, in the quantity's unit.
        time: when it occurs [s].
        lower: the allowed lower bound (``-limit`` for symmetric limits).
        upper: the allowed upper bound.
        field: the configuration or motor-file field that sets the value.
        source: ``"trajectory"`` (exact), ``"estimate"`` (from the motor
            equations before the run) or ``"run"`` (logged signals).
    """

    joint: str
    quantity: str
    value: float
    time: float
    lower: float
    upper: float
    field: str
    source: str

    _UNITS = {"angle": "rad", "speed": "rad/s", "voltage": "V", "current": "A"}

    @property
    def unit(self) -> str:
        return self._UNITS[self.quantity]

    @property
    def ratio(self) -> float:
        """How far the value is beyond its limit: ``|value| / |bound|`` [-]."""
        bound = self.upper if self.value >= 0 else self.lower
        return abs(self.value) / abs(bound) if bound else math.inf

    def clause(self) -> str:
        """What was exceeded, without the joint's name."""
        u = self.unit
        what = {
            "trajectory": "the desired trajectory reaches",
            "estimate": "following the desired trajectory needs (estimate)",
            "run": "the run reached",
        }[self.source]
        kind = "joint" if self.quantity == "angle" else self.quantity
        deg = (
            f" ({math.degrees(self.value):.1f} deg)" if self.quantity == "angle" else ""
        )
        times = f", {self.ratio:.3g}x the limit" if self.ratio >= 2 else ""
        extra = ""
        if self.quantity == "angle":
            extra = (
                "; a continuous-time plant does not enforce joint limits, so the "
                "run goes past it"
            )
        return (
            f"{what} {self.quantity} {self.value:.4g} {u} at t = {self.time:.3f} s"
            f"{deg}, outside the {kind} limits [{self.lower:.4g}, {self.upper:.4g}] "
            f"{u} ({self.field}{times}){extra}"
        )

    def message(self) -> str:
        """One line naming the joint, the value, the limits and their source."""
        return f"{self.joint}: {self.clause()}"


def joint_lines(violations) -> list[str]:
    """One line per joint, its violations joined, in the order found.

    The compact form of each violation gives the value, the time, the limits
    and (from 2x) how many times the limit it is; :meth:`LimitViolation.message`
    has the full sentence with the field that sets the limit.
    """
    by_joint: dict[str, list[LimitViolation]] = {}
    for v in violations:
        by_joint.setdefault(v.joint, []).append(v)
    lines = []
    # In the joints' order (the model's), whatever was found first.
    order = sorted(by_joint, key=lambda name: (len(name), name))
    for joint, vs in ((name, by_joint[name]) for name in order):
        parts = []
        for v in vs:
            kind = "joint" if v.quantity == "angle" else v.quantity
            times = f", {v.ratio:.3g}x" if v.ratio >= 2 else ""
            parts.append(
                f"{v.quantity} {v.value:.4g} {v.unit}"
                f"{' (estimate)' if v.source == 'estimate' else ''} at "
                f"t = {v.time:.3f} s, outside the {kind} limits "
                f"[{v.lower:.4g}, {v.upper:.4g}] {v.unit}{times}"
            )
        who = (
            "the run went"
            if all(v.source == "run" for v in vs)
            else "the desired trajectory goes"
        )
        note = ""
        if any(v.quantity == "angle" for v in vs):
            note = (
                " (a continuous-time plant does not enforce joint limits, so the "
                "run goes on past them)"
            )
        lines.append(f"{joint}: {who} beyond its limits: {'; '.join(parts)}{note}")
    return lines


#: A run that reaches less than this fraction of a joint's move barely moves
#: it [-] (for eq. (32), ``(1 - cos x) / 2 < 0.01`` for ``x < 0.2``: a period
#: more than 15.7x the duration).
LEAST_STROKE_FRACTION = 0.01


def _slow_time_line(field: str, value: float, dur: float, reached: float) -> str:
    return (
        f"{field} = {value:g} s is {value / dur:.3g}x the run's duration {dur:g} s: "
        f"the run covers only {100 * reached:.2g} % of the move; times are in "
        f"seconds ({value:g} ms would be {value / 1000:g} s)"
    )


def input_warnings(cfg: LoopSpec) -> list[str]:
    """Inputs that are allowed but most likely a slip of units.

    A trajectory time far longer than the run (e.g. ``period: 1000`` typed in
    milliseconds for ``T = 1 s``) leaves the joints nearly at rest. Checked
    for the trajectory kinds with a time scale: eq. (32)'s periods (one line
    per distinct period, naming its joints), a minimum-jerk move's
    ``move_time`` and the waypoints' ``times``: each warns when the run
    covers less than ``LEAST_STROKE_FRACTION`` of the move.
    """
    from drake_ff.config.spec import MinimumJerk, PaperCosine, Waypoints

    tr = cfg.trajectory
    dur = cfg.simulation.duration
    out = []
    if isinstance(tr, PaperCosine):
        slow: dict[float, list[int]] = {}
        for j, (a, period) in enumerate(zip(tr.amplitude, tr.period, strict=True)):
            reached = 0.5 * (1.0 - math.cos(math.pi * min(dur, period) / period))
            if a != 0 and reached < LEAST_STROKE_FRACTION:
                slow.setdefault(float(period), []).append(j)
        for period, joints in slow.items():
            reached = 0.5 * (1.0 - math.cos(math.pi * dur / period))
            names = ", ".join(f"trajectory.period[{j}]" for j in joints)
            out.append(_slow_time_line(names, period, dur, reached))
    elif isinstance(tr, MinimumJerk):
        s = min(max(dur - tr.start_time, 0.0) / tr.move_time, 1.0)
        reached = 10 * s**3 - 15 * s**4 + 6 * s**5
        if tr.start != tr.goal and reached < LEAST_STROKE_FRACTION:
            out.append(
                _slow_time_line("trajectory.move_time", tr.move_time, dur, reached)
            )
    elif isinstance(tr, Waypoints) and len(tr.times) > 1:
        # The quintic through the waypoints starts at rest: like the minimum-
        # jerk move, it covers little of its first segment early on.
        first = float(tr.times[1])
        s = min(dur / first, 1.0)
        reached = 10 * s**3 - 15 * s**4 + 6 * s**5
        if reached < LEAST_STROKE_FRACTION:
            out.append(_slow_time_line("trajectory.times[1]", first, dur, reached))
    return out


def trajectory_system(cfg: LoopSpec, n: int):
    """The configuration's trajectory system (its factory), for sampling."""
    from drake_ff.sim.factories import make_trajectory

    return make_trajectory(cfg, n)


def _times(cfg: LoopSpec, traj) -> np.ndarray:
    """Sample times of the check [s], with the trajectory's special times."""
    dur = cfg.simulation.duration
    n = max(2, int(math.ceil(dur * SAMPLES_PER_SECOND)) + 1)
    extra = traj.sample_times(dur)
    return np.unique(np.concatenate([np.linspace(0.0, dur, n), extra]))


def _worst(values: np.ndarray, t: np.ndarray, lower, upper):
    """Per joint: (index of the worst excursion, or -1 when within)."""
    excess = np.maximum(values - upper, lower - values)
    idx = np.argmax(excess, axis=0)
    out = []
    for j in range(values.shape[1]):
        out.append(int(idx[j]) if excess[idx[j], j] > 0 else -1)
    return out


def joint_limits(cfg: LoopSpec, motors: MotorSet) -> tuple[np.ndarray, np.ndarray]:
    """The model's joint position limits (lower, upper) [rad] of the scenario.

    ``robot.plant: rotors_only`` has no arm, so its joints are unlimited.
    """
    from drake_ff.robots import joint_positions_limits
    from drake_ff.sim.factories import bare_plant

    plant = bare_plant(cfg, motors)
    if plant is None:
        inf = np.full(len(motors), np.inf)
        return -inf, inf
    return joint_positions_limits(plant)


def demanded_motor_signals(cfg: LoopSpec, motors: MotorSet, t=None):
    """Voltages and currents that follow the desired trajectory exactly.

    From the motor equations (joint side, ``|G|`` convention)::

        G Km i = tau_l + G^2 Jm qdd + G^2 Bm qd
        v      = R i + L di/dt + Kb G qd

    with ``tau_l`` the bare simulated arm's inverse dynamics (with the
    configuration's payload and masses) along the desired trajectory (zero
    for ``robot.plant: rotors_only``). ``di/dt`` uses the desired
    jerk and a central difference of the load torque. This is the feedforward
    a perfect controller would apply; the real voltages differ by the
    feedback's correction of the start transient.

    Args:
        cfg: the configuration (robot, trajectory, duration, deviations).
        motors: the simulated motors.
        t: sample times [s]; default those of :func:`check_trajectory`.

    Returns:
        ``(t, voltage, current)``: times (N,) [s], voltages [V] and currents
        [A], each (N, n).
    """
    from drake_ff.robots import bare_arm_inverse_dynamics
    from drake_ff.sim.factories import bare_plant

    traj = trajectory_system(cfg, len(motors))
    t = _times(cfg, traj) if t is None else np.asarray(t, dtype=float)
    th, thd, thdd, thddd = traj.values(t)
    col = motors.column
    R, L = np.array(col("resistance")), np.array(col("inductance"))
    Km, Kb = np.array(col("torque_constant")), np.array(col("back_emf_constant"))
    G = np.array(col("gear_ratio"))
    Jr = np.array([m.reflected_inertia for m in motors])
    Br = np.array([m.joint_damping for m in motors])
    tau = np.zeros_like(th)
    plant = bare_plant(cfg, motors)
    if plant is not None:
        ctx = plant.CreateDefaultContext()
        for k in range(t.size):
            tau[k] = bare_arm_inverse_dynamics(plant, ctx, th[k], thd[k], thdd[k])
    current = (tau + Jr * thdd + Br * thd) / (G * Km)
    dtau = np.gradient(tau, t, axis=0) if t.size > 1 else np.zeros_like(tau)
    didt = (dtau + Jr * thddd + Br * thdd) / (G * Km)
    voltage = R * current + L * didt + Kb * G * thd
    return t, voltage, current


def check_trajectory(
    cfg: LoopSpec, motors: MotorSet, *, estimate: bool = True
) -> list[LimitViolation]:
    """The limits the configured trajectory exceeds, before any run.

    Args:
        cfg: the configuration.
        motors: the simulated motors (their limits and parameters).
        estimate: also estimate voltages and currents
            (:func:`demanded_motor_signals`).

    Returns:
        One :class:`LimitViolation` per joint and quantity, the worst sample.
    """
    traj = trajectory_system(cfg, len(motors))
    t = _times(cfg, traj)
    th, thd, _, _ = traj.values(t)
    names = motors.names
    out = []
    lower, upper = joint_limits(cfg, motors)
    for j, k in enumerate(_worst(th, t, lower, upper)):
        if k >= 0:
            out.append(
                LimitViolation(
                    names[j],
                    "angle",
                    float(th[k, j]),
                    float(t[k]),
                    float(lower[j]),
                    float(upper[j]),
                    f"the model's joint limits (trajectory {_source(cfg, j)})",
                    "trajectory",
                )
            )
    speed = np.array(motors.column("speed_limit")) / np.array(
        motors.column("gear_ratio")
    )
    for j, k in enumerate(_worst(thd, t, -speed, speed)):
        if k >= 0:
            out.append(
                LimitViolation(
                    names[j],
                    "speed",
                    float(thd[k, j]),
                    float(t[k]),
                    float(-speed[j]),
                    float(speed[j]),
                    f"speed_limit / |G| of the motor file ({names[j]})",
                    "trajectory",
                )
            )
    if estimate:
        from drake_ff.sim.factories import plant_motors

        te, v, i = demanded_motor_signals(cfg, plant_motors(cfg, motors), t)
        out += _signal_violations(te, v, i, motors, "estimate")
    return out


def _source(cfg: LoopSpec, j: int) -> str:
    """Which trajectory field sets joint ``j``'s angle, for the message."""
    from drake_ff.config import PaperCosine

    tr = cfg.trajectory
    if isinstance(tr, PaperCosine):
        a = tr.amplitude[j]
        return f"!PaperCosine amplitude[{j}] = {a:g} rad gives up to {2 * a:g} rad"
    return f"!{type(tr).__name__}"


def trajectory_values_for(cfg: LoopSpec, t, n: int | None = None):
    """theta_d and its derivatives of ``cfg``'s trajectory at times ``t``."""
    n = cfg.joint_count() if n is None else n
    return trajectory_system(cfg, n).values(t)


def _signal_violations(t, voltage, current, motors, source):
    names = motors.names
    out = []
    for quantity, values, name in (
        ("voltage", voltage, "voltage_limit"),
        ("current", current, "current_limit"),
    ):
        lim = np.array(motors.column(name))
        for j, k in enumerate(_worst(values, t, -lim, lim)):
            if k >= 0:
                out.append(
                    LimitViolation(
                        names[j],
                        quantity,
                        float(values[k, j]),
                        float(t[k]),
                        float(-lim[j]),
                        float(lim[j]),
                        f"{name} of the motor file ({names[j]})",
                        source,
                    )
                )
    return out


def check_results(results, motors: MotorSet) -> list[LimitViolation]:
    """The limits a finished run's logged signals exceeded.

    Args:
        results: a :class:`drake_ff.sim.closed_loop.Results`.
        motors: the simulated motors.
    """
    t = np.asarray(results.t)
    out = _signal_violations(t, results.voltage, results.current, motors, "run")
    speed = np.array(motors.column("speed_limit")) / np.array(
        motors.column("gear_ratio")
    )
    for j, k in enumerate(_worst(np.asarray(results.qd), t, -speed, speed)):
        if k >= 0:
            out.append(
                LimitViolation(
                    motors.names[j],
                    "speed",
                    float(results.qd[k, j]),
                    float(t[k]),
                    float(-speed[j]),
                    float(speed[j]),
                    f"speed_limit / |G| of the motor file ({motors.names[j]})",
                    "run",
                )
            )
    return out


def report(violations, *, strict: bool = False, logger=None) -> list[str]:
    """Logs the violations as warnings (one line per joint), or raises.

    Args:
        violations: from :func:`check_trajectory` or :func:`check_results`.
        strict: raise instead of warning.
        logger: where the warnings go (default the ``drake_ff`` logger).

    Returns:
        The one-line messages, one per violation.

    Raises:
        ConfigError: with ``strict`` and at least one violation; the message
            names the first violation and the count of the others.
    """
    messages = [v.message() for v in violations]
    if strict and messages:
        more = f" (and {len(messages) - 1} more)" if len(messages) > 1 else ""
        raise ConfigError(f"--strict: {messages[0]}{more}")
    logger = logger or log
    # One line per joint: a trajectory typed in the wrong unit exceeds every
    # limit of every joint, and 24 lines hide the one that matters.
    for line in joint_lines(violations):
        logger.warning("warning: %s", line)
    return messages


#: A trajectory whose fastest joint stays this many times below its speed
#: limit, or goes this many times above it, is implausible for the robot.
IMPLAUSIBLE_SPEED_RATIO = 100.0


def speed_warnings(cfg: LoopSpec, motors: MotorSet) -> list[str]:
    """Desired speeds far from the robot's: a slip of units, most likely.

    Each joint's peak desired speed over the run against its limit (the
    motor's speed limit over ``|G|``, or the model's joint velocity limit if
    lower): all moving joints :data:`IMPLAUSIBLE_SPEED_RATIO` times below
    (times in milliseconds read as seconds, e.g. a CSV whose last time is
    2000 for 2 s) or one of them that many times above (seconds read as
    milliseconds, or degrees as radians) gets one line naming the joint.
    """
    n = len(motors)
    traj = trajectory_system(cfg, n)
    t = _times(cfg, traj)
    values = traj.values(t)
    q, qd = np.asarray(values[0]), np.asarray(values[1])
    limit = np.array(motors.column("speed_limit")) / np.array(
        motors.column("gear_ratio")
    )
    model = np.array([j.velocity_limit for j in cfg.robot.resolve().joints])
    limit = np.where(np.isfinite(model) & (model > 0), np.minimum(limit, model), limit)
    peak = np.max(np.abs(qd), axis=0)
    moving = np.ptp(q, axis=0) > 0
    if not np.any(moving):
        return []
    ratio = peak / limit
    names = motors.names
    out = []
    j = int(np.argmax(np.where(moving, ratio, -np.inf)))
    if ratio[j] * IMPLAUSIBLE_SPEED_RATIO < 1.0:
        out.append(
            f"trajectory: the fastest joint, {names[j]}, peaks at {peak[j]:.3g} "
            f"rad/s, {1 / ratio[j]:.3g}x below its speed limit {limit[j]:.3g} "
            f"rad/s over the run's {cfg.simulation.duration:g} s: times that look "
            "like milliseconds (a time of 2000 for 2 s)? times are in seconds"
        )
    if ratio[j] > IMPLAUSIBLE_SPEED_RATIO:
        out.append(
            f"trajectory: {names[j]} peaks at {peak[j]:.3g} rad/s, {ratio[j]:.3g}x "
            f"its speed limit {limit[j]:.3g} rad/s: angles in degrees, or times "
            "in seconds meant as minutes? angles are in rad, times in s"
        )
    return out


def check_before_run(
    cfg: LoopSpec, motors: MotorSet, *, strict: bool = False, estimate: bool = True
) -> list[LimitViolation]:
    """:func:`check_trajectory` then :func:`report`; returns the violations.

    Also warns of :func:`input_warnings` and :func:`speed_warnings` (never
    an error: such inputs are allowed, only unlikely).
    """
    for line in input_warnings(cfg) + speed_warnings(cfg, motors):
        log.warning("warning: %s", line)
    found = check_trajectory(cfg, motors, estimate=estimate)
    report(found, strict=strict)
    return found
