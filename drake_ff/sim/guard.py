"""The divergence guard: stop a run that leaves a sane envelope.

An unstable design or configuration does not fail by itself in simulation:
the states grow exponentially, the error-controlled integrator takes ever
smaller steps, and the run either crawls on for a long time or ends in NaN.
:class:`DivergenceGuard` is a Drake simulator monitor (pass it to
``drake_ff.sim.closed_loop.simulate(cfg, loop=loop, monitors=[guard])``) that
ends the run, with ``EventStatus.ReachedTermination``, as soon as any of
these leaves its envelope (joint side, SI units):

- any state, voltage or current is not finite;
- ``|q|``: more than one full turn (2 pi rad) beyond the model's joint limits
  (for unlimited joints: more than ``ENVELOPE_FACTOR x 2 pi`` rad from 0);
- ``|qdot|``: more than ``ENVELOPE_FACTOR`` x the motor file's
  ``speed_limit / |G|``;
- ``|i|`` and ``|v|``: more than ``ENVELOPE_FACTOR`` x ``current_limit`` and
  ``voltage_limit``;
- optionally, the wall-clock time of the run: more than ``wall_time_limit``.

The envelope is deliberately wide (10x the limits): a run that merely
exceeds a limit is reported by :mod:`drake_ff.sim.limits`, not stopped; a run
that leaves the envelope is not a meaningful simulation of the motors any
more. The stop message names the joint, the time, the quantity and its value,
and the likely causes ranked by their evidence: first a desired trajectory
that needs more than ``EVIDENCE_RATIO`` x a motor's voltage, current or speed
limit (the pre-run estimate of :mod:`drake_ff.sim.limits`, with the number: an
amplitude typed in degrees or a resistance in milliohm ends here), then an
unstable design (its pole), a model mismatch, and last the arm's load on a
design too slow for it. :attr:`DivergenceGuard.stop` keeps the same facts as
data. ``simulate`` marks the result ``partial``.
"""

from __future__ import annotations

import math
import time

import numpy as np
from pydrake.systems.framework import EventStatus

from drake_ff import design as design_mod

#: A current step at the start that needs longer than this at the voltage
#: limit [s] is a demand the loop cannot meet at once (a sample's time) ...
START_STEP_TIME = 1e-3
#: ... and names the cause of a voltage breach within this many such times.
START_STEP_WINDOW = 5.0
#: Width of the envelope, as a multiple of the motor file's limits [-].
ENVELOPE_FACTOR = 10.0
#: Margin of the angle envelope beyond the model's joint limits [rad].
ANGLE_MARGIN = 2.0 * math.pi
#: A pre-run demand this many times a motor limit is named as the first
#: likely cause of a stop [-]: a loop that tries to follow such a trajectory
#: leaves the 10x envelope whatever the design.
EVIDENCE_RATIO = 3.0


class DivergenceGuard:
    """A simulator monitor ``f(root_context) -> EventStatus`` for a ClosedLoop.

    Args:
        loop: the :class:`drake_ff.sim.closed_loop.ClosedLoop` being simulated.
        factor: envelope width as a multiple of the motor limits [-] (> 0).
        wall_time_limit: stop when the run has taken longer than this [s]
            of wall-clock time (None: no limit). Counted from the first call.
        violations: the pre-run :class:`drake_ff.sim.limits.LimitViolation`
            list of this run, if the caller has it; None: computed from the
            loop's configuration and motors at the first stop (never before).

    Attributes:
        stop: None while the run is inside the envelope; after a stop a dict
            with ``joint``, ``time`` [s], ``quantity``, ``value``, ``limit``
            (the envelope bound, same unit), ``cause`` and ``message``.
        envelope: the bounds per quantity (arrays per joint).
    """

    def __init__(
        self,
        loop,
        *,
        factor: float = ENVELOPE_FACTOR,
        wall_time_limit=None,
        violations=None,
    ):
        from drake_ff.errors import ConfigError

        if not (
            isinstance(factor, int | float) and math.isfinite(factor) and factor > 0
        ):
            raise ConfigError(
                f"guard factor = {factor!r}; allowed: a finite number > 0"
            )
        if wall_time_limit is not None and not wall_time_limit > 0:
            raise ConfigError(
                f"wall_time_limit = {wall_time_limit!r}; allowed: None or a "
                "number > 0 [s]"
            )
        self.loop = loop
        self.factor = float(factor)
        self.wall_time_limit = wall_time_limit
        self.stop = None
        self._start = None
        self._violations = violations
        m = loop.plant_motors
        lower = np.asarray(loop.plant.GetPositionLowerLimits(), dtype=float)
        upper = np.asarray(loop.plant.GetPositionUpperLimits(), dtype=float)
        unlimited = factor * ANGLE_MARGIN
        self.envelope = {
            "angle_lower": np.where(
                np.isfinite(lower), lower - ANGLE_MARGIN, -unlimited
            ),
            "angle_upper": np.where(
                np.isfinite(upper), upper + ANGLE_MARGIN, unlimited
            ),
            "speed": factor
            * np.array(m.column("speed_limit"))
            / np.array(m.column("gear_ratio")),
            "current": factor * np.array(m.column("current_limit")),
            "voltage": factor * np.array(m.column("voltage_limit")),
        }
        self._names = list(m.names)
        self._n = loop.plant.num_positions()

    def _signals(self, root):
        """(q, qdot, current, voltage) at the root context."""
        loop = self.loop
        x = loop.plant.GetMyContextFromRoot(root).get_continuous_state_vector()
        x = np.asarray(x.CopyToVector())
        n = self._n
        motors_ctx = loop.motors.GetMyContextFromRoot(root)
        current = loop.motors.GetOutputPort("current").Eval(motors_ctx)
        comp_ctx = loop.compensator.GetMyContextFromRoot(root)
        voltage = loop.compensator.GetOutputPort("voltage").Eval(comp_ctx)
        return x[:n], x[n : 2 * n], np.asarray(current), np.asarray(voltage)

    def check(self, root):
        """The first envelope breach at ``root`` as a dict, or None."""
        t = root.get_time()
        q, qd, i, v = self._signals(root)
        env = self.envelope
        checks = (
            ("angle", q, None, "rad"),
            ("speed", qd, env["speed"], "rad/s"),
            ("current", i, env["current"], "A"),
            ("voltage", v, env["voltage"], "V"),
        )
        for quantity, values, _, unit in checks:
            bad = ~np.isfinite(values)
            if bad.any():
                j = int(np.argmax(bad))
                return self._breach(j, t, quantity, values[j], "finite", unit)
        for quantity, values, bound, unit in checks:
            if quantity == "angle":
                excess = np.maximum(
                    values - env["angle_upper"], env["angle_lower"] - values
                )
                limit = np.where(values >= 0, env["angle_upper"], env["angle_lower"])
            else:
                excess = np.abs(values) - bound
                limit = bound
            if np.any(excess > 0):
                j = int(np.argmax(excess))
                return self._breach(j, t, quantity, values[j], float(limit[j]), unit)
        return None

    def _breach(self, j, t, quantity, value, limit, unit):
        cause = self.likely_cause(j, t, quantity)
        name = self._names[j]
        if limit == "finite":
            what = f"{quantity} became {value!r}"
        else:
            what = (
                f"|{quantity}| = {abs(value):.4g} {unit} left the envelope "
                f"{abs(limit):.4g} {unit} ({self.factor:g}x the motor file's limit"
                if quantity != "angle"
                else f"angle = {value:.4g} rad left the envelope {limit:.4g} rad "
                "(the model's joint limit + one turn"
            ) + ")"
        message = (
            f"divergence guard stopped the run at t = {t:.4f} s: {name}: {what}; "
            f"likely cause: {cause}"
        )
        return {
            "joint": name,
            "joint_index": j,
            "time": float(t),
            "quantity": quantity,
            "value": float(value),
            "limit": limit,
            "unit": unit,
            "cause": cause,
            "message": message,
        }

    def likely_cause(self, j: int, t: float = math.inf, quantity: str = "") -> str:
        """Why joint ``j`` most likely diverged, the best-evidenced cause first.

        A voltage breach at the start that the step of the trajectory's
        acceleration explains (:meth:`_start_step_evidence`) comes first; then
        a demand beyond ``EVIDENCE_RATIO`` x a limit (on any joint), with its
        number; the design's verdict follows as the less likely alternative,
        or stands alone.
        """
        design_cause = self._design_cause(j)
        step = self._start_step_evidence(j, t) if quantity == "voltage" else None
        if step is not None:
            return f"{step}; less likely: {design_cause}"
        demand = self._demand_evidence()
        if demand is None:
            return design_cause
        return f"{demand}; less likely: {design_cause}"

    def _start_step_evidence(self, j: int, t: float) -> str | None:
        """The feedforward's demand at the start, when it explains a breach at t.

        The held start is at rest, so a trajectory whose acceleration is not 0
        at t = 0 (eq. 32's a w^2) asks the current to step by ``J theta_d''(0)
        / (|G| Km)`` at once; through the inductance that takes ``L di / V``
        at the voltage limit ``V``. When that time is over
        :data:`START_STEP_TIME` and the breach comes within a few of it, the
        voltage demand of the step, not an instability, is the cause.
        """
        loop = self.loop
        d = loop.design[j]
        m = loop.plant_motors[j]
        acc = float(np.asarray(loop.trajectory.values([0.0])[2]).reshape(-1)[j])
        di = abs(d.design_inertia * acc) / (m.gear_ratio * m.torque_constant)
        needed = m.inductance * di / m.voltage_limit
        if needed < START_STEP_TIME or t > START_STEP_WINDOW * needed:
            return None
        return (
            f"the feedforward's voltage demand at the start, not an instability: "
            f"{d.name}'s desired acceleration steps from rest to {acc:.4g} rad/s^2 "
            f"at t = 0, so its current must step by {di:.3g} A, which through "
            f"L = {m.inductance:.4g} H takes {1e3 * needed:.3g} ms even at the "
            f"{m.voltage_limit:g} V limit; start the move at rest (a minimum-jerk "
            "move or waypoints), or check L (the motor file's inductance in H)"
        )

    def _demand_evidence(self) -> str | None:
        """The worst pre-run demand beyond EVIDENCE_RATIO x a limit, or None."""
        if self._violations is None:
            self._violations = _trajectory_violations(
                self.loop.config, self.loop.plant_motors
            )
        return demand_evidence(self._violations)

    def _design_cause(self, j: int) -> str:
        """The design's and the plant's verdict on joint ``j``."""
        loop = self.loop
        d = loop.design[j]
        try:
            outer = np.linalg.eigvals(design_mod.outer_closed_loop(d))
            inner = np.linalg.eigvals(d.model.A - d.model.B @ d.K.reshape(1, 3))
        except (ValueError, np.linalg.LinAlgError):
            return "the design's matrices cannot be evaluated"
        for what, poles in (("outer", outer), ("inner", inner)):
            if not design_mod.is_stable(poles):
                worst = poles[int(np.argmax(poles.real))]
                return (
                    f"the design's {what} loop of {d.name} is unstable (pole at "
                    f"{worst.real:.4g}{worst.imag:+.4g}j 1/s)"
                )
        nominal = d.motor
        actual = loop.plant_motors[j]
        if _differs(nominal, actual):
            return (
                f"model mismatch: the simulated motor of {d.name} differs from the "
                "one the design assumes, and the nominally stable loop does not "
                "tolerate it"
            )
        if loop.config.scenario == "paper":
            slowest = float(np.min(np.abs(np.real(d.outer_poles))))
            return (
                "the design is stable on the motor alone, but not with the arm's "
                f"inertia and gravity as the load (slowest outer pole of {d.name} "
                f"at -{slowest:.4g} 1/s; see its certificate: 'drake-ff design'); or "
                "the integrator accuracy is too loose"
            )
        return "the integrator accuracy is too loose for this design (try 10x tighter)"

    def __call__(self, root):
        if self._start is None:
            self._start = time.perf_counter()
        if self.stop is not None:
            return EventStatus.ReachedTermination(
                self.loop.diagram, self.stop["message"]
            )
        breach = self.check(root)
        if breach is None and self.wall_time_limit is not None:
            elapsed = time.perf_counter() - self._start
            if elapsed > self.wall_time_limit:
                breach = {
                    "joint": None,
                    "joint_index": None,
                    "time": float(root.get_time()),
                    "quantity": "wall_time",
                    "value": elapsed,
                    "limit": float(self.wall_time_limit),
                    "unit": "s",
                    "cause": "the integrator needs very small steps (a stiff or "
                    "nearly unstable loop)",
                    "message": f"divergence guard stopped the run at t = "
                    f"{root.get_time():.4f} s: the run took {elapsed:.1f} s of wall "
                    f"time, more than the limit {self.wall_time_limit:g} s",
                }
        if breach is None:
            return EventStatus.DidNothing()
        self.stop = breach
        return EventStatus.ReachedTermination(self.loop.diagram, breach["message"])


def _differs(a, b, rtol: float = 1e-12) -> bool:
    names = (
        "rotor_inertia",
        "viscous_friction",
        "gear_ratio",
        "torque_constant",
        "back_emf_constant",
        "resistance",
        "inductance",
    )
    return any(
        not math.isclose(getattr(a, k), getattr(b, k), rel_tol=rtol) for k in names
    )


def _trajectory_violations(config, motors) -> list:
    from drake_ff.errors import DrakeFFError
    from drake_ff.sim.limits import check_trajectory

    try:
        return check_trajectory(config, motors)
    except (DrakeFFError, ValueError, RuntimeError):
        return []


def demand_evidence(violations=None, *, config=None, motors=None) -> str | None:
    """The worst pre-run demand beyond EVIDENCE_RATIO x a limit, in words, or None.

    Args:
        violations: the pre-run :class:`drake_ff.sim.limits.LimitViolation`
            list, or None to compute it from ``config`` and ``motors``.
    """
    if violations is None:
        violations = _trajectory_violations(config, motors)
    # Angles are left out: the plant does not enforce joint limits, so a
    # trajectory beyond them alone does not make the loop diverge.
    strong = [
        v for v in violations if v.quantity != "angle" and v.ratio > EVIDENCE_RATIO
    ]
    if not strong:
        return None
    v = max(strong, key=lambda v: v.ratio)
    bound = v.upper if v.value >= 0 else v.lower
    others = len(strong) - 1
    return (
        f"the desired trajectory demands far more than the motors allow: "
        f"{v.joint} needs {v.quantity} {abs(v.value):.4g} {v.unit}, "
        f"{v.ratio:.3g}x its limit {abs(bound):.4g} {v.unit}"
        + (f" (and {others} more demands beyond {EVIDENCE_RATIO:g}x)" if others else "")
        + " (see the warnings before the run; check the units: trajectory "
        "amplitudes in rad, periods in s, the motor file in SI units)"
    )
