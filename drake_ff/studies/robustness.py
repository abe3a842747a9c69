"""Robustness studies: where the paper's compensator stops meeting 0.0014 rad.

The knobs are the fields of :class:`drake_ff.config.robustness.RobustnessConfig`
(the ``robustness:`` section of a configuration). :func:`build_kwargs` turns
them into the arguments of :func:`drake_ff.sim.closed_loop.build_closed_loop`:

- model mismatch: the controller keeps the nominal design, the simulated
  plant gets scaled motors (``plant_motors=``) and arm (``plant_kwargs=``
  ``mass_scale``, ``payload_mass``);
- Coulomb friction: :func:`coulomb_friction_system`, a C++
  SymbolicVectorSystem into the plant's ``applied_generalized_force`` input.
  Sign rule in joint coordinates: the motor turns at ``motor_direction * |G|
  * qdot``; Tc+ of the motor file applies when that speed is positive, Tc-
  when it is negative, so at the joint the friction torque is
  ``-|G| (T_up max(s, 0) + T_down min(s, 0))`` with ``s = tanh(qdot / v_s)``,
  ``T_up`` the magnitude that applies for ``qdot > 0`` and ``T_down`` for
  ``qdot < 0`` (for ``motor_direction = -1`` they swap). The tanh smoothing
  with ``v_s = coulomb_velocity`` keeps the dynamics continuous.
- voltage saturation with back-calculation anti-windup (:class:`CompensatorVariant`);
- a sampled-data compensator: the law's integrators discretized exactly for
  held inputs (zero-order hold), the voltage held by Drake's ZeroOrderHold;
- sensing: seeded Gaussian noise on the measured angles (and velocities),
  drawn at ``noise_rate`` and held; and theta'' estimated by a second-order
  Butterworth differentiator of the measured velocity,
  ``a_hat = w_f^2 s / (s^2 + sqrt(2) w_f s + w_f^2) qdot_meas``: the standard
  practice when only encoder/tachometer signals exist (it needs no model, so
  it does not hide the arm's load from the compensator, which an observer
  built on the motor model alone would).

Every block is a C++ Drake system (LinearSystem, MatrixGain, Saturation,
ZeroOrderHold, TrajectorySource, SymbolicVectorSystem), so the runs cost no
Python callback per step.

:func:`find_breakpoint` and :data:`STUDIES` search, per knob, the worst value
that still meets the paper's bound (:data:`PAPER_BOUND`).
"""

from __future__ import annotations

import dataclasses
import logging
from dataclasses import dataclass, field

import numpy as np
from pydrake.symbolic import Variable, tanh
from pydrake.symbolic import max as sym_max
from pydrake.symbolic import min as sym_min
from pydrake.systems.framework import Diagram, DiagramBuilder, EventStatus
from pydrake.systems.primitives import (
    LinearSystem,
    MatrixGain,
    Multiplexer,
    PassThrough,
    Saturation,
    SymbolicVectorSystem,
    TrajectorySource,
    ZeroOrderHold,
)
from pydrake.trajectories import PiecewisePolynomial

from drake_ff.config import Config, replace
from drake_ff.config.robustness import RobustnessConfig
from drake_ff.design import Design
from drake_ff.errors import ConfigError
from drake_ff.robots.motors import MotorSet
from drake_ff.sim.closed_loop import build_closed_loop, design_for, motors_for, simulate
from drake_ff.systems import baselines
from drake_ff.systems.compensator import compensator_matrices

log = logging.getLogger(__name__)

#: The paper's tracking-error claim [rad] (Figs. 4-6).
PAPER_BOUND = 0.0014
#: A run whose joint angles leave +-this [rad] is stopped as diverged.
DIVERGENCE_ANGLE = 10.0


# --- Plant-side deviations ------------------------------------------------------


def plant_deviation(cfg: Config, nominal: MotorSet) -> tuple[MotorSet, dict]:
    """The simulated motors and ``add_puma560`` arguments of a configuration."""
    r = cfg.robustness
    scales = {
        "resistance": r.resistance_scale,
        "inductance": r.inductance_scale,
        "torque_constant": r.torque_constant_scale,
        # Kb = Km in SI units: the loader refuses motors where they differ.
        "back_emf_constant": r.torque_constant_scale,
        "rotor_inertia": r.rotor_inertia_scale,
    }
    scales = {k: v for k, v in scales.items() if v != 1.0}
    motors = nominal.replace(**scales) if scales else nominal
    kwargs = {}
    if r.mass_scale != 1.0 or r.payload_mass != 0.0:
        if cfg.scenario != "paper":
            raise ConfigError(
                f"robustness.mass_scale = {r.mass_scale!r}, payload_mass = "
                f"{r.payload_mass!r} with scenario = {cfg.scenario!r}, which has no "
                "arm; allowed: mass_scale 1 and payload_mass 0, or scenario 'paper'"
            )
        kwargs = {"mass_scale": r.mass_scale, "payload_mass": r.payload_mass}
    return motors, kwargs


def coulomb_torques(motors: MotorSet) -> tuple[np.ndarray, np.ndarray]:
    """Joint-side Coulomb magnitudes ``(T_up, T_down)`` [N m], both >= 0.

    ``T_up`` opposes positive joint velocity, ``T_down`` negative (see the
    module docstring for the sign rule).
    """
    up, down = [], []
    for m in motors:
        pos, neg = m.coulomb_friction_positive, -m.coulomb_friction_negative
        if m.motor_direction < 0:
            pos, neg = neg, pos
        up.append(m.gear_ratio * pos)
        down.append(m.gear_ratio * neg)
    return np.array(up), np.array(down)


def coulomb_friction_system(motors: MotorSet, smoothing_velocity: float):
    """A SymbolicVectorSystem: plant state ``[q; qdot]`` -> friction torque [N m]."""
    n = len(motors)
    x = [Variable(f"x{i}") for i in range(2 * n)]
    up, down = coulomb_torques(motors)
    out = []
    for j in range(n):
        s = tanh(x[n + j] / smoothing_velocity)
        out.append(-(up[j] * sym_max(s, 0.0) + down[j] * sym_min(s, 0.0)))
    # Drake 1.51's stateless SymbolicVectorSystem fails in
    # DoCalcTimeDerivatives, so it carries one constant dummy state.
    dummy = Variable("unused")
    system = SymbolicVectorSystem(
        state=[dummy], dynamics=[0.0 * dummy], input=x, output=out
    )
    system.set_name("coulomb_friction")
    return system


# --- Sensing --------------------------------------------------------------------


def _needs_sensing(r: RobustnessConfig) -> bool:
    return (
        r.angle_noise_std > 0
        or r.velocity_noise_std > 0
        or r.acceleration_source != "measured"
    )


def differentiator_matrices(n: int, bandwidth: float):
    """(A, B, C) of n second-order Butterworth differentiators.

    Per joint, state ``[z1, z2]`` with ``z1 -> qdot`` and ``z2 = d z1/dt``;
    ``z2 / qdot = w^2 s / (s^2 + sqrt(2) w s + w^2)``.
    """
    w = bandwidth
    A = np.zeros((2 * n, 2 * n))
    B = np.zeros((2 * n, n))
    C = np.zeros((n, 2 * n))
    for j in range(n):
        A[2 * j, 2 * j + 1] = 1.0
        A[2 * j + 1, 2 * j] = -(w**2)
        A[2 * j + 1, 2 * j + 1] = -np.sqrt(2.0) * w
        B[2 * j + 1, j] = w**2
        C[j, 2 * j + 1] = 1.0
    return A, B, C


def _add_sensing(b: DiagramBuilder, n: int, r: RobustnessConfig, duration: float):
    """Adds noise and the acceleration source; returns (input, output) ports.

    The input takes the true ``[q; qdot; qddot]`` (3n), the output is what the
    controller sees.
    """
    period = 1.0 / r.noise_rate
    count = int(np.ceil(duration / period)) + 3
    rng = np.random.default_rng(r.noise_seed)
    std = np.concatenate(
        [np.full(n, r.angle_noise_std), np.full(n, r.velocity_noise_std)]
    )
    samples = rng.standard_normal((2 * n, count)) * std[:, None]
    # Breaks half a period before each sample time, so that the ZeroOrderHold
    # below samples each value unambiguously, away from a break.
    breaks = (np.arange(count) - 0.5) * period
    source = b.AddNamedSystem(
        "noise_samples",
        TrajectorySource(PiecewisePolynomial.ZeroOrderHold(breaks, samples)),
    )
    hold = b.AddNamedSystem("noise", ZeroOrderHold(period, 2 * n))
    b.Connect(source.get_output_port(), hold.get_input_port())
    split = b.AddNamedSystem("true_state", PassThrough(3 * n))
    mux = b.AddNamedSystem("sensor_inputs", Multiplexer([3 * n, 2 * n]))
    b.Connect(split.get_output_port(), mux.get_input_port(0))
    b.Connect(hold.get_output_port(), mux.get_input_port(1))
    eye, zero = np.eye(n), np.zeros((n, n))
    # [q + n_q; qdot + n_qd] from [q; qdot; qddot; n_q; n_qd].
    measured = np.block([[eye, zero, zero, eye, zero], [zero, eye, zero, zero, eye]])
    if r.acceleration_source == "filtered_derivative":
        A, B, C = differentiator_matrices(n, r.estimator_bandwidth)
        est = b.AddNamedSystem(
            "acceleration_estimator",
            LinearSystem(A, B @ measured[n:], C, np.zeros((n, 5 * n))),
        )
        b.Connect(mux.get_output_port(), est.get_input_port())
        out_mux = b.AddNamedSystem("sensed", Multiplexer([5 * n, n]))
        b.Connect(mux.get_output_port(), out_mux.get_input_port(0))
        b.Connect(est.get_output_port(), out_mux.get_input_port(1))
        gain = np.hstack(
            [
                np.vstack([measured, np.zeros((n, 5 * n))]),
                np.vstack([np.zeros((2 * n, n)), eye]),
            ]
        )
        combine = b.AddNamedSystem("measured_state_out", MatrixGain(gain))
        b.Connect(out_mux.get_output_port(), combine.get_input_port())
    else:
        gain = np.vstack([measured, np.hstack([zero, zero, eye, zero, zero])])
        combine = b.AddNamedSystem("measured_state_out", MatrixGain(gain))
        b.Connect(mux.get_output_port(), combine.get_input_port())
    return split.get_input_port(), combine.get_output_port()


# --- The compensator's variants -------------------------------------------------


def _zoh_discretize(A, B, period):
    """Exact discretization of ``x' = A x + B u`` for ``u`` held over ``period``."""
    from scipy.linalg import expm

    ns, nu = A.shape[0], B.shape[1]
    M = np.zeros((ns + nu, ns + nu))
    M[:ns, :ns], M[:ns, ns:] = A, B
    E = expm(M * period)
    return E[:ns, :ns], E[:ns, ns:]


class CompensatorVariant(Diagram):
    """The paper's compensator with saturation, sampling and/or sensing.

    .. pydrake_system::

        name: CompensatorVariant
        input_ports:
        - measured_state
        - desired_state
        - desired_jerk
        output_ports:
        - voltage
        - unsaturated_voltage

    The law is the one of :func:`compensator_matrices`, split into its
    integrators (state ``w``, no feedthrough) and its static part ``D y``, so
    that the anti-windup signal ``u_sat - u_raw`` can be fed back into the
    integrators without an algebraic loop. Back-calculation: the last state of
    each joint's integrator chain gets ``(u_sat - u_raw) / (k0 T_t)``, which
    pulls ``k0 w`` back to the limit with time constant ``T_t``.

    Args:
        design: the nominal design.
        feedback: False drops the mu loop (the feedforward-only variant).
        voltage_limit: per joint |v| limit [V], or None for no saturation.
        anti_windup_time_constant: ``T_t`` [s].
        sample_period: 0 for continuous, else the sample period [s].
        sensing: a RobustnessConfig whose sensing fields apply (or None).
        duration: how long noise samples are needed for [s].
    """

    def __init__(
        self,
        design: Design,
        *,
        feedback: bool = True,
        voltage_limit=None,
        anti_windup_time_constant: float = 0.005,
        sample_period: float = 0.0,
        sensing: RobustnessConfig | None = None,
        duration: float = 2.0,
    ):
        super().__init__()
        n, p = len(design), design.p
        self.design, self.sample_period = design, sample_period
        A, B, C, D = compensator_matrices(design, feedback=feedback)
        saturate = voltage_limit is not None
        Baw = np.zeros((p * n, n))
        if saturate and feedback:
            for j, d in enumerate(design):
                Baw[p * j + p - 1, j] = 1.0 / (d.k0 * anti_windup_time_constant)
        Bfull = np.hstack([B, Baw])
        b = DiagramBuilder()
        inputs = b.AddNamedSystem("inputs", Multiplexer([3 * n, 3 * n, n]))
        y = inputs.get_output_port()
        if sensing is not None:
            sense_in, sense_out = _add_sensing(b, n, sensing, duration)
            b.ExportInput(sense_in, "measured_state")
            b.Connect(sense_out, inputs.get_input_port(0))
        else:
            b.ExportInput(inputs.get_input_port(0), "measured_state")
        b.ExportInput(inputs.get_input_port(1), "desired_state")
        b.ExportInput(inputs.get_input_port(2), "desired_jerk")
        int_in = b.AddNamedSystem("integrator_inputs", Multiplexer([7 * n, n]))
        b.Connect(y, int_in.get_input_port(0))
        if sample_period > 0:
            Ad, Bd = _zoh_discretize(A, Bfull, sample_period)
            integ = LinearSystem(Ad, Bd, C, np.zeros((n, 8 * n)), sample_period)
        else:
            integ = LinearSystem(A, Bfull, C, np.zeros((n, 8 * n)))
        integ = b.AddNamedSystem("integrators", integ)
        b.Connect(int_in.get_output_port(), integ.get_input_port())
        static_in = b.AddNamedSystem("static_inputs", Multiplexer([n, 7 * n]))
        b.Connect(integ.get_output_port(), static_in.get_input_port(0))
        b.Connect(y, static_in.get_input_port(1))
        raw = b.AddNamedSystem("raw_voltage", MatrixGain(np.hstack([np.eye(n), D])))
        b.Connect(static_in.get_output_port(), raw.get_input_port())
        u = raw.get_output_port()
        self._hold = None
        if sample_period > 0:
            self._hold = b.AddNamedSystem(
                "voltage_hold", ZeroOrderHold(sample_period, n)
            )
            b.Connect(u, self._hold.get_input_port())
            u = self._hold.get_output_port()
        b.ExportOutput(u, "unsaturated_voltage")
        if saturate:
            lim = np.asarray(voltage_limit, dtype=float)
            sat = b.AddNamedSystem("saturation", Saturation(-lim, lim))
            b.Connect(u, sat.get_input_port())
            aw_in = b.AddNamedSystem("windup_inputs", Multiplexer([n, n]))
            b.Connect(sat.get_output_port(), aw_in.get_input_port(0))
            b.Connect(u, aw_in.get_input_port(1))
            aw = b.AddNamedSystem(
                "windup", MatrixGain(np.hstack([np.eye(n), -np.eye(n)]))
            )
            b.Connect(aw_in.get_output_port(), aw.get_input_port())
            b.Connect(aw.get_output_port(), int_in.get_input_port(1))
            b.ExportOutput(sat.get_output_port(), "voltage")
        else:
            zero = b.AddNamedSystem("no_windup", MatrixGain(np.zeros((n, n))))
            b.Connect(u, zero.get_input_port())
            b.Connect(zero.get_output_port(), int_in.get_input_port(1))
            b.ExportOutput(u, "voltage")
        b.BuildInto(self)
        self.set_name("compensator_variant")
        self._integ = integ
        self.num_states = p * n

    def set_state(self, diagram_context, w) -> None:
        """Sets the integrators (and the held voltage) in a root context."""
        w = np.asarray(w, dtype=float)
        ctx = self._integ.GetMyMutableContextFromRoot(diagram_context)
        if self.sample_period > 0:
            ctx.SetDiscreteState(w)
            held = np.array(
                [d.k0 * w[self.design.p * j] for j, d in enumerate(self.design)]
            )
            hctx = self._hold.GetMyMutableContextFromRoot(diagram_context)
            hctx.SetDiscreteState(held)
        else:
            ctx.SetContinuousState(w)


class SensedController(Diagram):
    """Any controller behind the sensing stage (noise, acceleration estimate).

    Same ports as the wrapped controller; a ``current`` input is forwarded.
    An optional symmetric voltage saturation (a plain clip: the baselines
    have no integrator state of the paper's kind to protect).
    """

    def __init__(
        self, inner, n: int, *, sensing=None, voltage_limit=None, duration=2.0
    ):
        super().__init__()
        b = DiagramBuilder()
        b.AddSystem(inner)
        if sensing is not None:
            sense_in, sense_out = _add_sensing(b, n, sensing, duration)
            b.ExportInput(sense_in, "measured_state")
            b.Connect(sense_out, inner.GetInputPort("measured_state"))
        else:
            b.ExportInput(inner.GetInputPort("measured_state"), "measured_state")
        for name in ("desired_state", "desired_jerk", "current"):
            if inner.HasInputPort(name):
                b.ExportInput(inner.GetInputPort(name), name)
        u = inner.GetOutputPort("voltage")
        if voltage_limit is not None:
            lim = np.asarray(voltage_limit, dtype=float)
            sat = b.AddNamedSystem("saturation", Saturation(-lim, lim))
            b.Connect(u, sat.get_input_port())
            u = sat.get_output_port()
        b.ExportOutput(u, "voltage")
        b.BuildInto(self)
        self.set_name(f"sensed_{inner.get_name()}")
        self.inner = inner


def _chain(*hooks):
    hooks = [h for h in hooks if h is not None]
    if not hooks:
        return None

    def extend(builder, plant, scene_graph):
        for h in hooks:
            h(builder, plant, scene_graph)

    return extend


def build_kwargs(
    cfg: Config,
    controller: str = "robust_feedforward",
    *,
    design: Design | None = None,
) -> dict:
    """The ``build_closed_loop`` arguments of a configuration's robustness knobs.

    Args:
        cfg: the configuration (its ``robustness`` section).
        controller: one of :data:`drake_ff.systems.baselines.CONTROLLERS`.
        design: the nominal design (default ``design_for(cfg)``).

    Returns:
        A dict with ``design``, ``plant_motors``, ``plant_kwargs``,
        ``controller`` and ``extend``, plus ``notes`` (pop it before passing
        the rest on) saying which knobs did not apply to this controller.
    """
    r = cfg.robustness
    r.validate()
    nominal = motors_for(cfg)
    design = design_for(cfg, nominal) if design is None else design
    plant_motors, plant_kwargs = plant_deviation(cfg, nominal)
    n = len(nominal)
    limit = None
    if r.voltage_saturation:
        limit = np.array(nominal.column("voltage_limit")) * r.voltage_limit_scale
    sensing = r if _needs_sensing(r) else None
    notes = []
    duration = cfg.simulation.duration
    if controller in ("robust_feedforward", "feedforward_only"):
        feedback = controller == "robust_feedforward"
        if limit is None and r.sample_rate == 0 and sensing is None:
            ctrl = baselines.make_controller(controller, design)
        else:
            ctrl = CompensatorVariant(
                design,
                feedback=feedback,
                voltage_limit=limit,
                anti_windup_time_constant=r.anti_windup_time_constant,
                sample_period=1.0 / r.sample_rate if r.sample_rate > 0 else 0.0,
                sensing=sensing,
                duration=duration,
            )
            ctrl.set_name(controller)
    else:
        model_plant = None
        if controller == "computed_torque":
            from drake_ff.robots.puma560.plant import make_plant

            kind = "actuated" if cfg.scenario == "paper" else "rotors_only"
            model_plant = make_plant(nominal, kind=kind)
        inner = baselines.make_controller(controller, design, model_plant=model_plant)
        if r.sample_rate > 0:
            notes.append("sample_rate applies to the paper's compensator only")
        if limit is None and sensing is None:
            ctrl = inner
        else:
            ctrl = SensedController(
                inner, n, sensing=sensing, voltage_limit=limit, duration=duration
            )
            ctrl.set_name(controller)
    hooks = []
    if r.coulomb_friction:
        friction_motors = plant_motors

        def add_friction(builder, plant, scene_graph):
            f = builder.AddSystem(
                coulomb_friction_system(friction_motors, r.coulomb_velocity)
            )
            builder.Connect(plant.get_state_output_port(), f.get_input_port())
            builder.Connect(
                f.get_output_port(), plant.get_applied_generalized_force_input_port()
            )

        hooks.append(add_friction)
    if baselines.needs_current(ctrl):
        hooks.append(baselines.connect_current(ctrl))
    return {
        "design": design,
        "plant_motors": plant_motors,
        "plant_kwargs": plant_kwargs,
        "controller": ctrl,
        "extend": _chain(*hooks),
        "notes": notes,
    }


# --- Running cases --------------------------------------------------------------


@dataclass
class CaseResult:
    """One run's figures; ``diverged`` runs carry the error at the stop."""

    summary: dict
    max_error: float
    diverged: bool
    notes: list = field(default_factory=list)
    results: object = None

    @property
    def meets_bound(self) -> bool:
        return (not self.diverged) and self.max_error <= PAPER_BOUND


def divergence_monitor(loop):
    """A monitor that stops a run whose joint angles leave +-DIVERGENCE_ANGLE."""

    def monitor(context):
        ctx = loop.plant.GetMyContextFromRoot(context)
        q = loop.plant.GetPositions(ctx)
        if not np.all(np.abs(q) < DIVERGENCE_ANGLE):
            return EventStatus.ReachedTermination(loop.diagram, "diverged")
        return None

    return monitor


def run_case(
    cfg: Config,
    controller: str = "robust_feedforward",
    *,
    design: Design | None = None,
    keep_results: bool = False,
) -> CaseResult:
    """Simulates one configuration with one controller; never raises on divergence."""
    from drake_ff.sim.guard import DivergenceGuard

    kwargs = build_kwargs(cfg, controller, design=design)
    notes = kwargs.pop("notes")
    loop = build_closed_loop(cfg, **kwargs)
    # The guard stops a run whose voltage, current or speed leaves its
    # envelope (10x the motor file's limits), not only its angle: 0.1.0
    # reported an unstable sampled run at 20.7 kV as not diverged.
    guard = DivergenceGuard(loop)
    try:
        res = simulate(cfg, loop=loop, monitors=(guard, divergence_monitor(loop)))
    except RuntimeError as e:
        # The integrator gives up on a run that blows up between monitor calls.
        log.debug("run failed: %s", e)
        return CaseResult(
            summary={}, max_error=float("inf"), diverged=True, notes=notes
        )
    s = res.summary()
    err = float(np.max(s["max_abs_tracking_error"]))
    diverged = bool(res.partial) or not np.isfinite(err)
    if guard.stop is not None:
        notes = [*notes, guard.stop["message"]]
    return CaseResult(
        summary=s,
        max_error=float("inf") if diverged else err,
        diverged=diverged,
        notes=notes,
        results=res if keep_results else None,
    )


# --- Break-point searches -------------------------------------------------------


@dataclass(frozen=True)
class Study:
    """A one-parameter search: ``grid`` runs from nominal to ever worse."""

    name: str
    field: str
    grid: tuple
    label: str
    fixed: tuple = ()
    log_scale: bool = False


#: The searches ``drake-ff compare --study`` runs. Each grid starts at the
#: nominal (or mildest) value and gets worse; the search assumes the error
#: grows monotonically along it and bisects between the last passing and the
#: first failing grid point.
STUDIES = {
    s.name: s
    for s in (
        Study(
            "sample_rate",
            "sample_rate",
            (20000.0, 10000.0, 5000.0, 2000.0, 1000.0, 500.0, 300.0, 200.0, 100.0),
            "compensator sample rate [Hz]",
            log_scale=True,
        ),
        Study(
            "payload",
            "payload_mass",
            (0.0, 2.5, 5.0, 10.0, 20.0, 40.0, 80.0),
            "payload at the wrist [kg]",
        ),
        Study(
            "mass_up",
            "mass_scale",
            (1.0, 1.5, 2.0, 3.0, 5.0, 8.0, 12.0),
            "link mass factor [-]",
        ),
        Study("mass_down", "mass_scale", (1.0, 0.5, 0.25, 0.1), "link mass factor [-]"),
        *(
            Study(f"{short}_{way}", f"{short_field}_scale", grid, f"{label} factor [-]")
            for short, short_field, label in (
                ("resistance", "resistance", "motor R"),
                ("inductance", "inductance", "motor L"),
                ("torque_constant", "torque_constant", "motor Km = Kb"),
                ("rotor_inertia", "rotor_inertia", "motor Jm"),
            )
            for way, grid in (
                ("up", (1.0, 1.25, 1.5, 2.0, 3.0, 5.0, 10.0)),
                ("down", (1.0, 0.8, 0.6, 0.4, 0.2, 0.1)),
            )
        ),
        Study(
            "voltage_limit",
            "voltage_limit_scale",
            (1.0, 0.8, 0.7, 0.6, 0.5, 0.4, 0.3, 0.2),
            "voltage limit / motor file's [-]",
            fixed=(("voltage_saturation", True),),
        ),
        Study(
            "angle_noise",
            "angle_noise_std",
            (0.0, 1e-6, 3e-6, 1e-5, 3e-5, 1e-4, 3e-4, 1e-3),
            "angle noise std [rad]",
        ),
        Study(
            "estimator_bandwidth",
            "estimator_bandwidth",
            (20000.0, 10000.0, 5000.0, 2000.0, 1000.0, 500.0, 200.0, 100.0),
            "differentiator bandwidth [rad/s]",
            fixed=(("acceleration_source", "filtered_derivative"),),
            log_scale=True,
        ),
    )
}


def _with(cfg: Config, study: Study, value) -> Config:
    changes = {f"robustness.{k}": v for k, v in study.fixed}
    changes[f"robustness.{study.field}"] = value
    return replace(cfg, **changes)


def find_breakpoint(
    cfg: Config,
    study: Study | str,
    *,
    controller: str = "robust_feedforward",
    bound: float = PAPER_BOUND,
    bisections: int = 6,
) -> dict:
    """The worst value of one knob that still meets ``bound``.

    Runs the grid from the mildest value until a run fails the bound (or
    diverges), then bisects (geometrically for log-scale studies) between the
    last passing and the first failing value.

    Returns:
        ``{"study", "field", "label", "last_passing", "first_failing",
        "holds_over_grid", "points": [[value, max_error], ...]}``;
        ``last_passing`` is None when even the mildest value fails.
    """
    study = STUDIES[study] if isinstance(study, str) else study
    design = design_for(cfg)
    points = []

    def err(value):
        r = run_case(_with(cfg, study, value), controller, design=design)
        points.append([float(value), r.max_error])
        return r.max_error

    passing, failing = None, None
    for value in study.grid:
        if err(value) <= bound:
            passing = value
        else:
            failing = value
            break
    if passing is not None and failing is not None:
        lo, hi = passing, failing
        for _ in range(bisections):
            if study.log_scale and lo > 0 and hi > 0:
                mid = float(np.sqrt(lo * hi))
            else:
                mid = 0.5 * (lo + hi)
            if err(mid) <= bound:
                lo = mid
            else:
                hi = mid
        passing, failing = lo, hi
    points.sort(key=lambda p: p[0])
    return {
        "study": study.name,
        "field": study.field,
        "label": study.label,
        "controller": controller,
        "bound_rad": bound,
        "last_passing": passing,
        "first_failing": failing,
        "holds_over_grid": failing is None,
        "points": points,
    }


def standard_cases() -> dict:
    """Named robustness cases (RobustnessConfig fields) for the compare matrix.

    The mismatch percentages are stated here: R +30 %, L +30 %, Km = Kb -10 %,
    Jm +20 %, link masses +20 %, a 2.5 kg payload; "all_mismatch" combines them.
    """
    mismatch = {
        "resistance_scale": 1.3,
        "inductance_scale": 1.3,
        "torque_constant_scale": 0.9,
        "rotor_inertia_scale": 1.2,
        "mass_scale": 1.2,
        "payload_mass": 2.5,
    }
    cases = {"nominal": {}}
    cases.update(
        {f"mismatch_{k.removesuffix('_scale')}": {k: v} for k, v in mismatch.items()}
    )
    cases["all_mismatch"] = dict(mismatch)
    cases["coulomb_friction"] = {"coulomb_friction": True}
    cases["saturation_50pct"] = {"voltage_saturation": True, "voltage_limit_scale": 0.5}
    cases["sampled_1khz"] = {"sample_rate": 1000.0}
    cases["sampled_500hz"] = {"sample_rate": 500.0}
    cases["angle_noise_1e-5"] = {"angle_noise_std": 1e-5}
    cases["estimated_acceleration"] = {"acceleration_source": "filtered_derivative"}
    return cases


def with_robustness(cfg: Config, **fields) -> Config:
    """A copy of ``cfg`` whose robustness section has ``fields`` changed."""
    r = dataclasses.replace(cfg.robustness, **fields)
    r.validate()
    return replace(cfg, **{f"robustness.{k}": getattr(r, k) for k in fields})
