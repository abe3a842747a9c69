"""The closed loop of a loop specification as a Drake diagram, and its run.

::

    trajectory --desired_state, desired_jerk--> controller --voltage-->
    DC motors --joint_torque--> MultibodyPlant (arm + rotor inertia, damping)
        ^                             ^                              |
        +-- [q; qdot; qddot] ---------+---- [q; qdot] (back-emf) ----+

Every part comes from its factory in :mod:`drake_ff.sim.factories`. The plant
supplies the load torques physically: its actuators carry the rotors'
reflected inertia ``G^2 Jm`` and its joints the damping ``G^2 Bm``, so the
motors see exactly the arm's rigid-body torque as ``tau_l``. A separate
block reports ``tau_l`` for the logs: the bare arm's inverse dynamics,
LoadTorque's block added without its wrapper Diagram
(:func:`~drake_ff.systems.load_torque.add_load_torque`).

What a run costs: the wall time is almost all derivative evaluations, and
one evaluation is mostly the MultibodyPlant's articulated-body forward
dynamics and Drake's cache invalidation (each evaluation sets the time and
the state, which marks stale every cache entry downstream of them, so every
block and every Diagram boundary on that path costs a little). Hence the
loop is kept flat: the motors' three blocks and the Coulomb ramp's
(realistic servo) are added flat to the loop's builder
(:func:`~drake_ff.systems.dc_motors.add_dc_motors`,
:func:`~drake_ff.systems.friction.add_coulomb_friction`), the motors taking
the plant's whole state, so no Demultiplexer splits off ``qdot`` (same
arithmetic, bit-identical runs); what remains above the benchmark's native
floor (one flat diagram of the same C++ blocks, the trajectory's offset and
jerk folded into the compensator's AffineSystem) is the card's trajectory
and compensator as named Diagrams and the blocks the controller contract's
ports and the trajectory's two outputs need (the ``[q; qdot; qddot]``
Multiplexer, the compensator's input Multiplexer, the motors' output
Demultiplexer for an exact current, the offset AffineSystem and the jerk's
Sine). The logging-only blocks (the load torque, the log Multiplexer) are
evaluated only when the logger publishes, once per step. ``drake-ff bench``
measures the run against the floor; the manual's performance page has the
profile.
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass, field

import numpy as np
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator, SimulatorConfig
from pydrake.systems.framework import DiagramBuilder, EventStatus
from pydrake.systems.primitives import Demultiplexer, LogVectorOutput, Multiplexer

from drake_ff import design as design_mod
from drake_ff.config import LoopSpec
from drake_ff.errors import ConfigError, DesignError
from drake_ff.robots.motors import MotorSet
from drake_ff.sim import factories
from drake_ff.sim.factories import design_for, nominal_motors
from drake_ff.systems.controller import set_initial_state
from drake_ff.systems.dc_motors import add_dc_motors
from drake_ff.systems.load_torque import add_load_torque

#: Where the tracking error counts as "after the start transient" [s].
AFTER_START = 0.1


__all__ = [
    "AFTER_START",
    "ClosedLoop",
    "Results",
    "build_closed_loop",
    "collect",
    "combine_monitors",
    "design_for",
    "logged",
    "make_simulator",
    "nominal_motors",
    "simulate",
    "simulator_for",
]


@dataclass
class ClosedLoop:
    """The built diagram and handles to its parts."""

    diagram: object
    plant: object
    scene_graph: object
    # The compiled motors' blocks (systems.dc_motors.DCMotorBlocks, added flat)
    # or a DCMotorsLeaf (simulation.systems: leaf); both have DCMotors' port
    # names, GetMyContextFromRoot and set_current.
    motors: object
    compensator: object
    trajectory: object
    design: design_mod.Design
    plant_motors: MotorSet
    config: LoopSpec
    # The one VectorLogSink and, per signal name, its rows in the log.
    logger: object = None
    log_layout: dict = field(default_factory=dict)
    # The load torque's InverseDynamics block (add_load_torque), or None.
    load_torque: object = None

    @property
    def controller(self):
        """The controller system (``compensator`` is its 0.1.0 name)."""
        return self.compensator

    def initial_positions(self, offset=None) -> np.ndarray:
        """q(0) [rad]: theta_d(0) plus the configuration's and ``offset``."""
        th0 = self.trajectory.values([0.0])[0][0]
        offs = self.config.simulation.initial_offset
        q0 = th0 + (np.asarray(offs, dtype=float) if offs is not None else 0.0)
        if offset is not None:
            q0 = q0 + np.asarray(offset, dtype=float).reshape(-1)
        return q0

    def set_initial_conditions(
        self,
        context,
        initial_condition: str | None = None,
        initial_positions=None,
    ):
        """Sets the state for "held" (at rest, holding gravity) or "cold".

        Args:
            context: the root diagram context (at t = 0).
            initial_condition: "held" or "cold"; default the configuration's.
            initial_positions: joint angles q(0) [rad], one per joint; default
                theta_d(0) plus ``simulation.initial_offset``. The arm starts
                at rest there. With "held", the currents hold it against
                gravity at q(0), and the controller's state is set (its
                ``set_initial_state``, the contract of
                :mod:`drake_ff.systems.controller`) so that its voltage at
                t = 0 is exactly that holding voltage: the loop starts in
                balance (and then removes any offset from theta_d(0)).
        """
        ic = initial_condition or self.config.simulation.initial_condition
        plant_ctx = self.plant.GetMyMutableContextFromRoot(context)
        n = self.plant.num_positions()
        if initial_positions is None:
            q0 = self.initial_positions()
        else:
            q0 = np.asarray(initial_positions, dtype=float).reshape(-1)
            if q0.shape != (n,) or not np.all(np.isfinite(q0)):
                raise ConfigError(
                    f"initial_positions = {q0.tolist()}; allowed: {n} finite "
                    "joint angles [rad]"
                )
        self.plant.SetPositionsAndVelocities(
            plant_ctx, np.concatenate([q0, np.zeros(n)])
        )
        current = np.zeros(n)
        if ic == "held":
            # Gravity torque that the motors must supply at rest: -tau_g.
            g = -self.plant.CalcGravityGeneralizedForces(plant_ctx)
            G = np.array(self.plant_motors.column("gear_ratio"))
            Km = np.array(self.plant_motors.column("torque_constant"))
            current = g / (G * Km)
        self.motors.set_current(context, current)
        if ic == "held":
            R = np.array(self.plant_motors.column("resistance"))
            set_initial_state(self.compensator, context, R * current)
        return context


def _connect_loop(builder, plant, motors, traj, ctrl, n: int) -> None:
    """Wires plant, motors, trajectory and controller (and its current input).

    The compiled motors (:func:`~drake_ff.systems.dc_motors.add_dc_motors`)
    take the plant's whole state; the leaf kind takes ``qdot`` through a
    Demultiplexer.
    """
    if motors.HasInputPort("joint_state"):
        builder.Connect(
            plant.get_state_output_port(), motors.GetInputPort("joint_state")
        )
    else:
        split = builder.AddNamedSystem("split_state", Demultiplexer([n, n]))
        builder.Connect(plant.get_state_output_port(), split.get_input_port())
        builder.Connect(split.get_output_port(1), motors.GetInputPort("joint_velocity"))
    measured = builder.AddNamedSystem("measured_state", Multiplexer([2 * n, n]))
    builder.Connect(plant.get_state_output_port(), measured.get_input_port(0))
    builder.Connect(
        plant.get_generalized_acceleration_output_port(), measured.get_input_port(1)
    )
    builder.Connect(measured.get_output_port(), ctrl.GetInputPort("measured_state"))
    for name in ("desired_state", "desired_jerk"):
        builder.Connect(traj.GetOutputPort(name), ctrl.GetInputPort(name))
    if ctrl.HasInputPort("current"):
        builder.Connect(motors.GetOutputPort("current"), ctrl.GetInputPort("current"))
    builder.Connect(ctrl.GetOutputPort("voltage"), motors.GetInputPort("voltage"))
    builder.Connect(
        motors.GetOutputPort("joint_torque"), plant.get_actuation_input_port()
    )


def _add_logger(builder, signals: dict, log_period: float):
    """One sink for all logged signals, through a Multiplexer.

    A per-step publish event costs about as much as a derivative evaluation,
    so six separate loggers cost a third of the run; one costs a sixth of
    that. Returns ``(sink, layout)``: the sink and each signal's rows.
    """
    sizes = [port.size() for port in signals.values()]
    log_mux = builder.AddNamedSystem("log_signals", Multiplexer(sizes))
    layout, start = {}, 0
    for k, (name, port) in enumerate(signals.items()):
        builder.Connect(port, log_mux.get_input_port(k))
        layout[name] = slice(start, start + sizes[k])
        start += sizes[k]
    sink = LogVectorOutput(log_mux.get_output_port(), builder, log_period)
    sink.set_name("log")
    return sink, layout


def build_closed_loop(
    cfg: LoopSpec,
    *,
    design: design_mod.Design | None = None,
    controller=None,
    with_load_torque: bool = True,
    extend=None,
) -> ClosedLoop:
    """Builds the closed-loop diagram of a specification, part by part.

    Args:
        cfg: the loop specification; every section applies.
        design: the controller's gains; default ``design_for(cfg)`` (a
            design saved by ``drake-ff design --json`` goes here).
        controller: a controller system to use, as it is, instead of the one
            :func:`drake_ff.sim.factories.make_controller` builds from
            ``cfg.controller`` and the controller-side deviations (Python
            API: e.g. a LeafSystem twin, or ``make_controller(cfg, design,
            motors, law=...)`` to give one the configuration's saturation,
            sampling and sensing). It keeps the contract of
            :mod:`drake_ff.systems.controller` (ports, ``set_initial_state``).
        with_load_torque: add the load torque's block and log its output.
        extend: optional ``f(builder, plant, scene_graph)`` called just before
            ``Build()``, to add visualizers or extra loggers.
    """
    nominal = nominal_motors(cfg)
    if design is None:
        design = design_for(cfg, nominal)
    if len(design) != len(nominal):
        raise DesignError(
            f"the design has {len(design)} joints but the motor file {len(nominal)}"
        )
    # The design's motors are the nominal ones (a saved design carries its own).
    nominal = MotorSet(joints=[d.motor for d in design], robot=cfg.robot.resolve())
    simulated = factories.plant_motors(cfg, nominal)
    n = len(simulated)
    builder = DiagramBuilder()
    plant, scene_graph = factories.add_plant(builder, cfg, simulated)
    if factories.leaf_systems(cfg):
        motors = builder.AddSystem(factories.make_motors(cfg, simulated))
    else:
        motors = add_dc_motors(builder, simulated)
    traj = builder.AddSystem(factories.make_trajectory(cfg, n))
    if controller is None:
        controller = factories.make_controller(cfg, design, nominal)
    ctrl = builder.AddSystem(controller)
    _connect_loop(builder, plant, motors, traj, ctrl, n)
    signals = {
        "state": plant.get_state_output_port(),
        "qdd": plant.get_generalized_acceleration_output_port(),
        "desired_state": traj.GetOutputPort("desired_state"),
        "voltage": ctrl.GetOutputPort("voltage"),
        "current": motors.GetOutputPort("current"),
    }
    load = None
    bare = factories.bare_plant(cfg, simulated) if with_load_torque else None
    if bare is not None:
        load = add_load_torque(
            builder,
            bare,
            plant.get_state_output_port(),
            plant.get_generalized_acceleration_output_port(),
        )
        signals["load_torque"] = load.get_output_port_generalized_force()
    sink, layout = _add_logger(builder, signals, cfg.simulation.log_period)
    if extend is not None:
        extend(builder, plant, scene_graph)
    diagram = builder.Build()
    diagram.set_name("drake_ff_closed_loop")
    return ClosedLoop(
        diagram=diagram,
        plant=plant,
        scene_graph=scene_graph,
        motors=motors,
        compensator=ctrl,
        trajectory=traj,
        design=design,
        plant_motors=simulated,
        config=cfg,
        logger=sink,
        log_layout=layout,
        load_torque=load,
    )


@dataclass
class Results:
    """Logged signals of one run (SI units; arrays N x n_joints) and its figures."""

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    q_desired: np.ndarray
    qd_desired: np.ndarray
    qdd_desired: np.ndarray
    voltage: np.ndarray
    current: np.ndarray
    load_torque: np.ndarray
    steps: int = 0
    wall_time_s: float = 0.0
    partial: bool = False
    info: dict = field(default_factory=dict)

    @property
    def tracking_error(self) -> np.ndarray:
        """theta - theta_d [rad], N x n."""
        return self.q - self.q_desired

    def summary(self) -> dict:
        """Per-joint figures (rad, V, A) and run facts."""
        e = self.tracking_error
        late = self.t >= AFTER_START
        return {
            "max_abs_tracking_error": np.max(np.abs(e), axis=0).tolist(),
            "max_abs_tracking_error_after_start": (
                np.max(np.abs(e[late]), axis=0).tolist() if late.any() else None
            ),
            "rms_tracking_error": np.sqrt(np.mean(e**2, axis=0)).tolist(),
            "max_abs_voltage": np.max(np.abs(self.voltage), axis=0).tolist(),
            "max_abs_current": np.max(np.abs(self.current), axis=0).tolist(),
            "max_abs_joint_velocity": np.max(np.abs(self.qd), axis=0).tolist(),
            "steps": int(self.steps),
            "wall_time_s": float(self.wall_time_s),
            "partial": bool(self.partial),
        }

    def arrays(self) -> dict:
        """The arrays written to results.npz."""
        return {
            "t": self.t,
            "q": self.q,
            "qd": self.qd,
            "qdd": self.qdd,
            "q_desired": self.q_desired,
            "qd_desired": self.qd_desired,
            "qdd_desired": self.qdd_desired,
            "voltage": self.voltage,
            "current": self.current,
            "load_torque": self.load_torque,
        }


#: What ``simulation.integrator: auto`` uses: (continuous loop, loop with events).
AUTO_SCHEMES = ("radau3", "runge_kutta3")
#: The largest step of the explicit scheme ``auto`` picks for a loop with events [s].
AUTO_EVENT_MAX_STEP = 0.002


def integration_settings(diagram, cfg: LoopSpec) -> tuple[str, float]:
    """``(scheme, max step [s])`` a configuration asks for on ``diagram``.

    ``auto`` (the default) is ``radau3`` for a continuous diagram: the default
    design's wrist pole at -3000 1/s makes explicit schemes stability-limited
    (RK3 takes several times radau3's steps on the paper run; the manual's
    performance page). A diagram with discrete
    state (a sampled compensator, held noise samples) has events at least
    every sample, each restarting an implicit step and its Jacobian, so there
    ``auto`` is ``runge_kutta3`` with steps of at most 2 ms.
    """
    s = cfg.simulation
    if s.integrator != "auto":
        return s.integrator, s.max_step
    # The system's own counts: no context to allocate (a context of the
    # closed loop is not free to build, and this runs before every run).
    if diagram.num_discrete_state_groups() > 0 or diagram.num_abstract_states() > 0:
        return AUTO_SCHEMES[1], min(s.max_step, AUTO_EVENT_MAX_STEP)
    return AUTO_SCHEMES[0], s.max_step


def simulator_for(diagram, cfg: LoopSpec, motors: MotorSet | None = None) -> Simulator:
    """A Simulator of any diagram with the configuration's integrator settings.

    With the simulated ``motors``, fixed explicit steps outside their
    electrical modes' stability region (:func:`explicit_step_problem`) are
    divided (:func:`stable_explicit_step`) until they can integrate them, and
    the ``drake_ff`` logger says so: the integration's blow-up is never run
    and reported as the loop's.
    """
    s = cfg.simulation
    scheme, max_step = integration_settings(diagram, cfg)
    if motors is not None:
        problem = explicit_step_problem(scheme, max_step, s.error_control, motors)
        if problem:
            step = stable_explicit_step(scheme, max_step, motors)
            logging.getLogger("drake_ff").warning(
                "%s; this run takes steps of %.4g s instead (max_step / %d)",
                problem,
                step,
                round(max_step / step),
            )
            max_step = step
    simulator = Simulator(diagram)
    ApplySimulatorConfig(
        SimulatorConfig(
            integration_scheme=scheme,
            accuracy=s.accuracy,
            max_step_size=max_step,
            use_error_control=s.error_control,
            target_realtime_rate=0.0,
            publish_every_time_step=False,
        ),
        simulator,
    )
    return simulator


#: Where the stability region of a fixed-step explicit scheme ends on the
#: negative real axis (h |lambda| beyond it grows): the stability polynomials
#: 1 + z (Euler), 1 + z + z^2/2 (any 2-stage second-order Runge-Kutta) and
#: 1 + z + z^2/2 + z^3/6 (any 3-stage third-order one, RK3 and
#: Bogacki-Shampine's propagated solution).
EXPLICIT_REAL_BOUND = {
    "explicit_euler": 2.0,
    "runge_kutta2": 2.0,
    "runge_kutta3": 2.5127453266183286,
    "bogacki_shampine3": 2.5127453266183286,
}


def fastest_electrical_modes(motors: MotorSet) -> np.ndarray:
    """Per joint the fastest eigenvalue magnitude of the motor alone [1/s].

    The roots of ``s^2 + a2 s + a1`` of the motor's eq. (31) model on its
    rotor (:class:`~drake_ff.design.MotorModel`, no arm): about R/L; the
    arm's inertia only slows the mechanical mode, so this bounds the
    plant's stiffest mode.
    """
    return np.array(
        [
            float(np.max(np.abs(np.linalg.eigvals(m.A).real)))
            for m in map(design_mod.MotorModel.from_parameters, motors)
        ]
    )


def explicit_step_problem(scheme: str, step: float, error_control: bool, motors):
    """Why fixed explicit steps of ``step`` [s] cannot follow the plant, or None.

    With error control off, an explicit scheme takes the step it is given; a
    step beyond the stability region of the plant's own electrical mode
    makes the integration, not the loop, diverge (the realistic servo's box
    corner R +40 %, L -20 %: the wrist's mode at about -5250 1/s against
    RK3's 2.51 / 0.5 ms = 5025). The closed loop's own modes are not
    checked here (a continuous controller adds faster ones).
    """
    bound = EXPLICIT_REAL_BOUND.get(scheme)
    if error_control or bound is None or not step > 0:
        return None
    lam = fastest_electrical_modes(motors)
    j = int(np.argmax(lam))
    if lam[j] * step <= bound:
        return None
    return (
        f"simulation.max_step = {step:g} s with {scheme} at fixed steps "
        f"(simulation.error_control: false) is outside the scheme's stability "
        f"region for {motors[j].name}'s electrical mode -{lam[j]:.4g} 1/s "
        f"(h |lambda| = {lam[j] * step:.3g} > {bound:.3g}): the integration "
        f"diverges, not the loop; allowed: max_step <= {bound / lam[j]:.3g} s, "
        "error control, or an implicit scheme"
    )


#: Fraction of the stability bound a divided step keeps to (a margin for the
#: closed loop's modes beside the motor's own).
STEP_MARGIN = 0.9


def stable_explicit_step(scheme: str, step: float, motors) -> float:
    """``step / k`` for the smallest integer k that brings every motor's
    electrical mode within :data:`STEP_MARGIN` of the scheme's stability
    bound (a divisor keeps the steps aligned with the samples)."""
    bound = EXPLICIT_REAL_BOUND[scheme] * STEP_MARGIN
    lam = float(np.max(fastest_electrical_modes(motors)))
    k = max(1, math.ceil(step * lam / bound))
    return step / k


def make_simulator(loop: ClosedLoop, cfg: LoopSpec | None = None) -> Simulator:
    """A Simulator of the loop, its initial conditions set (the step check of
    :func:`simulator_for` on the loop's simulated motors)."""
    simulator = simulator_for(loop.diagram, cfg or loop.config, loop.plant_motors)
    loop.set_initial_conditions(simulator.get_mutable_context())
    return simulator


def logged(loop: ClosedLoop, context, name: str) -> np.ndarray:
    """One logged signal, N x size (rows of the combined log)."""
    return loop.logger.FindLog(context).data()[loop.log_layout[name]].T.copy()


def collect(loop: ClosedLoop, context) -> Results:
    """Reads the log into a Results."""
    n = loop.plant.num_positions()
    log = loop.logger.FindLog(context)
    t = log.sample_times().copy()

    def get(name):
        return log.data()[loop.log_layout[name]].T.copy()

    x, xd = get("state"), get("desired_state")
    load = (
        get("load_torque")
        if "load_torque" in loop.log_layout
        else np.zeros((t.size, n))
    )
    return Results(
        t=t,
        q=x[:, :n],
        qd=x[:, n:],
        qdd=get("qdd"),
        q_desired=xd[:, :n],
        qd_desired=xd[:, n : 2 * n],
        qdd_desired=xd[:, 2 * n :],
        voltage=get("voltage"),
        current=get("current"),
        load_torque=load,
    )


def combine_monitors(monitors):
    """One Drake monitor from several ``f(context) -> EventStatus | None``.

    The first monitor that does not return "did nothing" decides (a guard
    that reaches a termination wins over a progress bar listed after it).
    """
    monitors = [m for m in monitors if m is not None]
    if not monitors:
        return None

    def monitor(context):
        for m in monitors:
            status = m(context)
            if (
                status is not None
                and status.severity() != EventStatus.Severity.kDidNothing
            ):
                return status
        return EventStatus.DidNothing()

    return monitor


def simulate(
    cfg: LoopSpec,
    *,
    loop: ClosedLoop | None = None,
    monitors=(),
    realtime_rate: float = 0.0,
    **build,
) -> Results:
    """Builds (unless given) and runs the closed loop; returns the logs.

    Args:
        cfg: the configuration.
        loop: a ClosedLoop already built for ``cfg`` (built here when None).
        monitors: Drake simulator monitors ``f(context) -> EventStatus | None``
            (progress bars, divergence guards), combined by
            :func:`combine_monitors`. A monitor that returns
            ``EventStatus.ReachedTermination`` ends the run early; the result
            is then marked ``partial``.
        realtime_rate: 0 runs as fast as possible; 1.0 paces the run at real
            time (for a live view).
        **build: passed to :func:`build_closed_loop`.
    """
    loop = build_closed_loop(cfg, **build) if loop is None else loop
    simulator = make_simulator(loop, cfg)
    simulator.set_target_realtime_rate(realtime_rate)
    monitor = combine_monitors(monitors)
    if monitor is not None:
        simulator.set_monitor(monitor)
    simulator.Initialize()
    start = time.perf_counter()
    status = simulator.AdvanceTo(cfg.simulation.duration)
    wall = time.perf_counter() - start
    res = collect(loop, simulator.get_context())
    res.partial = status.reason() != status.ReturnReason.kReachedBoundaryTime
    res.info["stop_message"] = status.FormatMessage() if res.partial else ""
    res.steps = simulator.get_num_steps_taken()
    res.wall_time_s = wall
    res.info |= {
        "integrator": cfg.simulation.integrator,
        "integration_scheme": integration_settings(loop.diagram, cfg)[0],
        "accuracy": cfg.simulation.accuracy,
        "initial_condition": cfg.simulation.initial_condition,
        "systems": cfg.simulation.systems,
        "scenario": cfg.scenario,
        "sample_rate": cfg.deviations.sampling.rate,
        "trajectory": type(cfg.trajectory).__name__,
        "controller": loop.compensator.get_name(),
    }
    return res
