"""The closed loop of the paper as a Drake diagram, and its simulation.

::

    TrajectoryGenerator --desired_state, desired_jerk--> Compensator --voltage-->
    DCMotors --joint_torque--> MultibodyPlant (PUMA560 + rotor inertia, damping)
        ^                            ^                         |
        +-- [q; qdot; qddot] --------+------ qdot (back-emf) --+

The plant supplies the load torques physically: its actuators carry the
rotors' reflected inertia ``G^2 Jm`` and its joints the damping ``G^2 Bm``, so
the motors see exactly the arm's rigid-body torque as ``tau_l``. A separate
LoadTorque system (bare-arm inverse dynamics) reports ``tau_l`` for the logs.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator, SimulatorConfig
from pydrake.systems.framework import DiagramBuilder, EventStatus
from pydrake.systems.primitives import Demultiplexer, LogVectorOutput, Multiplexer

from drake_ff import design as design_mod
from drake_ff.config import Config, parse_poles
from drake_ff.errors import ConfigError, DesignError
from drake_ff.robots.motors import MotorSet, load_motors
from drake_ff.systems import (
    DCMotors,
    LoadTorque,
    RobustFeedforwardCompensator,
    TrajectoryGenerator,
)
from drake_ff.systems.compensator import holding_state

#: Where the tracking error counts as "after the start transient" [s].
AFTER_START = 0.1


def motors_for(cfg: Config) -> MotorSet:
    """The motor set a configuration names (the shipped file by default).

    Raises:
        ConfigError: the file is missing, unreadable or invalid; the message
            names the ``motor_file`` field when the file itself is the problem.
    """
    try:
        return load_motors(cfg.motor_file or None)
    except ConfigError as e:
        if cfg.motor_file and "motor file" not in str(e):
            raise ConfigError(
                f"motor_file = {cfg.motor_file!r}: {e}; allowed: the path of a "
                "readable motor YAML file (as models/puma560_motors.yaml), or '' "
                "for the shipped one"
            ) from None
        raise


def design_for(cfg: Config, motors: MotorSet | None = None) -> design_mod.Design:
    """The verified design a configuration asks for."""
    motors = motors_for(cfg) if motors is None else motors
    d = cfg.design
    return design_mod.design_all(
        motors,
        p=d.p,
        outer_poles=parse_poles(d.outer_poles, "design.outer_poles"),
        inner_poles=parse_poles(d.inner_poles, "design.inner_poles"),
        b_coeffs=d.b,
    )


@dataclass
class ClosedLoop:
    """The built diagram and handles to its parts."""

    diagram: object
    plant: object
    scene_graph: object
    motors: DCMotors
    compensator: object
    trajectory: TrajectoryGenerator
    design: design_mod.Design
    plant_motors: MotorSet
    config: Config
    # The one VectorLogSink and, per signal name, its rows in the log.
    logger: object = None
    log_layout: dict = field(default_factory=dict)
    load_torque: object = None

    def set_initial_conditions(
        self,
        context,
        initial_condition: str | None = None,
        initial_positions=None,
    ):
        """Sets the state for "held" (at rest, holding gravity) or "cold".

        Args:
            context: the root diagram context.
            initial_condition: "held" or "cold"; default the configuration's.
            initial_positions: joint angles q(0) [rad], one per joint; default
                zeros. The arm starts at rest there. With "held", the currents
                hold it against gravity at q(0) and the compensator's state is
                set so that, facing the error q(0) - theta_d(0) at rest with a
                constant desired position, it outputs exactly that holding
                voltage: the loop starts in balance and then removes the offset.
        """
        ic = initial_condition or self.config.simulation.initial_condition
        plant_ctx = self.plant.GetMyMutableContextFromRoot(context)
        n = self.plant.num_positions()
        q0 = np.zeros(n)
        if initial_positions is not None:
            q0 = np.asarray(initial_positions, dtype=float).reshape(-1)
            if q0.shape != (n,) or not np.all(np.isfinite(q0)):
                raise ConfigError(
                    f"initial_positions = {q0.tolist()}; allowed: {n} finite "
                    "joint angles [rad]"
                )
        state = np.concatenate([q0, np.zeros(n)])
        self.plant.SetPositionsAndVelocities(plant_ctx, state)
        current = np.zeros(n)
        if ic == "held":
            # Gravity torque that the motors must supply at rest: -tau_g.
            g = -self.plant.CalcGravityGeneralizedForces(plant_ctx)
            G = np.array(self.plant_motors.column("gear_ratio"))
            Km = np.array(self.plant_motors.column("torque_constant"))
            current = g / (G * Km)
        self.motors.set_current(context, current)
        R = np.array(self.plant_motors.column("resistance"))
        if hasattr(self.compensator, "set_held_start"):
            # A controller with its own held-start arithmetic (the exported C
            # law's drake_ff_init): it gets the start angles and R i.
            q_start = q0 if ic == "held" else np.zeros(n)
            self.compensator.set_held_start(context, q_start, R * current)
        elif hasattr(self.compensator, "set_state"):
            voltage = R * current
            if ic == "held" and np.any(q0 != 0.0):
                # At rest, u = -K1 q0 + k0 (w - mu_z1 q0) must equal R i.
                gain = np.array([d.K[0] + d.k0 * d.mu_z[0] for d in self.design])
                voltage = voltage + gain * q0
            self.compensator.set_state(context, holding_state(self.design, voltage))
        return context


def build_closed_loop(
    cfg: Config,
    *,
    design: design_mod.Design | None = None,
    plant_motors: MotorSet | None = None,
    controller=None,
    plant_kwargs: dict | None = None,
    with_load_torque: bool = True,
    extend=None,
) -> ClosedLoop:
    """Builds the closed-loop diagram of a configuration.

    Args:
        cfg: the run configuration (scenario, trajectory, simulation).
        design: the controller's gains; default ``design_for(cfg)``.
        plant_motors: the motors actually simulated (default: the design's
            nominal ones). Differing from the design is a model mismatch.
        controller: a system with the compensator's ports (measured_state,
            desired_state, desired_jerk -> voltage); default the paper's
            RobustFeedforwardCompensator.
        plant_kwargs: extra arguments of drake_ff.robots.puma560.plant.add_puma560
            (payload_mass, mass_scale) for robustness studies.
        with_load_torque: add the LoadTorque system and its logger.
        extend: optional ``f(builder, plant, scene_graph)`` called just before
            ``Build()``, to add visualizers or extra loggers.
    """
    from drake_ff.robots.puma560.plant import add_puma560, make_plant

    if design is None:
        design = design_for(cfg)
    if plant_motors is None:
        plant_motors = MotorSet(joints=[d.motor for d in design])
    if len(design) != len(plant_motors):
        raise DesignError(
            f"the design has {len(design)} joints but the plant {len(plant_motors)}"
        )
    plant_kwargs = dict(plant_kwargs or {})
    kind = "actuated" if cfg.scenario == "paper" else "rotors_only"
    n = len(plant_motors)
    builder = DiagramBuilder()
    plant, scene_graph = add_puma560(builder, plant_motors, kind=kind, **plant_kwargs)
    plant.set_name("plant")
    motors = builder.AddSystem(DCMotors(plant_motors))
    traj = builder.AddSystem(
        TrajectoryGenerator(cfg.trajectory.amplitude, cfg.trajectory.period)
    )
    if controller is None:
        controller = RobustFeedforwardCompensator(design)
    comp = builder.AddSystem(controller)
    split = builder.AddNamedSystem("split_state", Demultiplexer([n, n]))
    measured = builder.AddNamedSystem("measured_state", Multiplexer([2 * n, n]))

    builder.Connect(plant.get_state_output_port(), split.get_input_port())
    builder.Connect(split.get_output_port(1), motors.GetInputPort("joint_velocity"))
    builder.Connect(plant.get_state_output_port(), measured.get_input_port(0))
    builder.Connect(
        plant.get_generalized_acceleration_output_port(), measured.get_input_port(1)
    )
    builder.Connect(measured.get_output_port(), comp.GetInputPort("measured_state"))
    builder.Connect(
        traj.GetOutputPort("desired_state"), comp.GetInputPort("desired_state")
    )
    builder.Connect(
        traj.GetOutputPort("desired_jerk"), comp.GetInputPort("desired_jerk")
    )
    builder.Connect(comp.GetOutputPort("voltage"), motors.GetInputPort("voltage"))
    builder.Connect(
        motors.GetOutputPort("joint_torque"), plant.get_actuation_input_port()
    )

    signals = {
        "state": plant.get_state_output_port(),
        "qdd": plant.get_generalized_acceleration_output_port(),
        "desired_state": traj.GetOutputPort("desired_state"),
        "voltage": comp.GetOutputPort("voltage"),
        "current": motors.GetOutputPort("current"),
    }
    load = None
    if with_load_torque and kind == "actuated":
        bare = make_plant(plant_motors, kind="bare", **plant_kwargs)
        load = builder.AddSystem(LoadTorque(bare))
        builder.Connect(plant.get_state_output_port(), load.GetInputPort("state"))
        builder.Connect(
            plant.get_generalized_acceleration_output_port(),
            load.GetInputPort("acceleration"),
        )
        signals["load_torque"] = load.GetOutputPort("load_torque")
    # One sink for all logged signals, through a Multiplexer: a per-step
    # publish event costs about as much as a derivative evaluation, so six
    # separate loggers cost a third of the run; one costs a sixth of that.
    sizes = [port.size() for port in signals.values()]
    log_mux = builder.AddNamedSystem("log_signals", Multiplexer(sizes))
    layout, start = {}, 0
    for k, (name, port) in enumerate(signals.items()):
        builder.Connect(port, log_mux.get_input_port(k))
        layout[name] = slice(start, start + sizes[k])
        start += sizes[k]
    sink = LogVectorOutput(
        log_mux.get_output_port(), builder, cfg.simulation.log_period
    )
    sink.set_name("log")
    if extend is not None:
        extend(builder, plant, scene_graph)
    diagram = builder.Build()
    diagram.set_name("drake_ff_closed_loop")
    return ClosedLoop(
        diagram=diagram,
        plant=plant,
        scene_graph=scene_graph,
        motors=motors,
        compensator=comp,
        trajectory=traj,
        design=design,
        plant_motors=plant_motors,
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


def simulator_for(diagram, cfg: Config) -> Simulator:
    """A Simulator of any diagram with the configuration's integrator settings."""
    s = cfg.simulation
    simulator = Simulator(diagram)
    ApplySimulatorConfig(
        SimulatorConfig(
            integration_scheme=s.integrator,
            accuracy=s.accuracy,
            max_step_size=s.max_step,
            use_error_control=True,
            target_realtime_rate=0.0,
            publish_every_time_step=False,
        ),
        simulator,
    )
    return simulator


def make_simulator(loop: ClosedLoop, cfg: Config | None = None) -> Simulator:
    """A Simulator of the loop, its initial conditions set."""
    simulator = simulator_for(loop.diagram, cfg or loop.config)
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
    cfg: Config,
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
        "accuracy": cfg.simulation.accuracy,
        "initial_condition": cfg.simulation.initial_condition,
        "scenario": cfg.scenario,
    }
    return res
