"""The bench's native floor: the closed loop from Drake's C++ blocks, one flat diagram.

``floor``: the same equations as the project's diagram assembled from
Drake's C++ blocks in one flat DiagramBuilder (MultibodyPlant, Sine or a
TrajectorySource, AffineSystem, LinearSystem, Multiplexer) with no wrapper
Diagrams and the same loggers (:func:`build_native_floor`): the fastest a
Drake diagram of this loop gets, for any arm.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import (
    AffineSystem,
    LinearSystem,
    LogVectorOutput,
    MatrixGain,
    Multiplexer,
    Sine,
)

from drake_ff.config import LoopSpec
from drake_ff.errors import ConfigError
from drake_ff.sim.closed_loop import design_for, nominal_motors
from drake_ff.studies.bench_reference import initial_state, plant_kind_of
from drake_ff.systems.compensator import compensator_matrices
from drake_ff.systems.dc_motors import motor_arrays


@dataclass
class NativeFloor:
    """The flat C++-block diagram and the handles its initial state needs."""

    diagram: object
    plant: object
    motors: object
    compensator: object
    # Signal name -> rows in the one log, and "sink" -> the VectorLogSink.
    loggers: dict
    design: object
    plant_motors: object
    # The bare plant the InverseDynamics block refers to; kept alive here
    # because the block does not own it.
    bare_plant: object = None
    # (q, v, current, w) of the start when it is not the eq. (32) one at
    # q = 0 (a spline move: the project's own held start, read from it).
    start: tuple | None = None


def build_native_floor(cfg: LoopSpec, *, logging: str = "all") -> NativeFloor:
    """The closed loop from Drake's C++ blocks in one flat DiagramBuilder.

    Args:
        cfg: the scenario and simulation settings.
        logging: "all" (the project's loggers: state, qdd, desired state,
            voltage, current, load torque), "state" (the state only) or "none";
            the last two only measure what logging costs.

    Any arm (its motors, plant and design from ``cfg``). For eq. (32) the
    trajectory is one Sine whose constant offset and third derivative are
    folded into the compensator's AffineSystem; any other trajectory (a
    spline: minimum jerk, waypoints, a CSV file) is the project's own
    PiecewisePolynomial in one TrajectorySource with its derivatives up to
    the jerk, the same numbers the project's diagram reads. The motors take
    ``[q; qdot; u]`` directly, so only the plant, the trajectory source, two
    Multiplexers, one AffineSystem and one LinearSystem are in the
    derivative's path. Logging-only blocks (the desired state, the current
    from the torque, the bare-arm inverse dynamics) are evaluated only when
    the per-step loggers publish.
    """
    from drake_ff.config import PaperCosine
    from drake_ff.robots import add_plant

    motors = nominal_motors(cfg)
    design = design_for(cfg, motors)
    n = len(motors)
    kind = plant_kind_of(cfg)
    builder = DiagramBuilder()
    plant, _ = add_plant(builder, motors, kind=kind)
    A, B, C, D = compensator_matrices(design)
    zero = np.zeros((n, n))
    own_start = None
    if isinstance(cfg.trajectory, PaperCosine):
        a = np.array(cfg.trajectory.amplitude, dtype=float)
        om = np.pi / np.array(cfg.trajectory.period, dtype=float)
        # s = [s0; s1; s2] = [-a cos; a w sin; a w^2 cos]; theta_d = a + s0.
        sine = builder.AddSystem(Sine(-a, om, np.full(n, np.pi / 2)))
        mux_c = builder.AddSystem(Multiplexer([2 * n, n, n, n, n]))
        for k in range(3):
            builder.Connect(sine.get_output_port(k), mux_c.get_input_port(2 + k))
        # [x; x_d; jerk] = T [x; s] + c0.
        T = np.zeros((7 * n, 6 * n))
        T[: 6 * n, : 6 * n] = np.eye(6 * n)
        T[6 * n :, 3 * n :] = np.hstack([zero, -np.diag(om**2), zero])
        c0 = np.concatenate([np.zeros(3 * n), a, np.zeros(3 * n)])
        # The desired state [theta_d; theta_d'; theta_d''] = [a + s0; s1; s2].
        desired = (
            np.hstack([np.zeros((3 * n, 3 * n)), np.eye(3 * n)]),
            np.concatenate([a, np.zeros(2 * n)]),
        )
    else:
        source = builder.AddSystem(_spline_source(cfg, n))
        mux_c = builder.AddSystem(Multiplexer([2 * n, n, 4 * n]))
        builder.Connect(source.get_output_port(), mux_c.get_input_port(2))
        # The source gives [theta_d; theta_d'; theta_d''; jerk]: y itself.
        T, c0 = np.eye(7 * n), np.zeros(7 * n)
        desired = (
            np.hstack([np.zeros((3 * n, 3 * n)), np.eye(3 * n), np.zeros((3 * n, n))]),
            np.zeros(3 * n),
        )
        own_start = _project_start(cfg)
    builder.Connect(plant.get_state_output_port(), mux_c.get_input_port(0))
    builder.Connect(
        plant.get_generalized_acceleration_output_port(), mux_c.get_input_port(1)
    )
    comp = builder.AddSystem(AffineSystem(A, B @ T, B @ c0, C, D @ T, D @ c0))

    R, L, Kb, Km, G = motor_arrays(motors)
    mux_m = builder.AddSystem(Multiplexer([2 * n, n]))
    builder.Connect(plant.get_state_output_port(), mux_m.get_input_port(0))
    builder.Connect(mux_c.get_output_port(), comp.get_input_port())
    builder.Connect(comp.get_output_port(), mux_m.get_input_port(1))
    Bm = np.hstack([zero, np.diag(-Kb * G / L), np.diag(1.0 / L)])
    mot = builder.AddSystem(
        LinearSystem(np.diag(-R / L), Bm, np.diag(G * Km), np.zeros((n, 3 * n)))
    )
    builder.Connect(mux_m.get_output_port(), mot.get_input_port())
    builder.Connect(mot.get_output_port(), plant.get_actuation_input_port())

    if logging not in ("all", "state", "none"):
        raise ConfigError(f"logging = {logging!r}; allowed: all, state, none")
    loggers, bare = {}, None
    signals = {}
    if logging != "none":
        signals["state"] = plant.get_state_output_port()
    if logging == "all":
        more, bare = _logging_only_blocks(
            builder, plant, mux_c, comp, mot, cfg, motors, desired
        )
        signals |= more
    if signals:
        # One sink through a Multiplexer, as drake_ff.sim.closed_loop logs.
        sizes = [port.size() for port in signals.values()]
        log_mux = builder.AddSystem(Multiplexer(sizes))
        start = 0
        for k, (name, port) in enumerate(signals.items()):
            builder.Connect(port, log_mux.get_input_port(k))
            loggers[name] = slice(start, start + sizes[k])
            start += sizes[k]
        loggers["sink"] = LogVectorOutput(
            log_mux.get_output_port(), builder, cfg.simulation.log_period
        )
    diagram = builder.Build()
    return NativeFloor(
        diagram=diagram,
        plant=plant,
        motors=mot,
        compensator=comp,
        loggers=loggers,
        design=design,
        plant_motors=motors,
        bare_plant=bare,
        start=own_start,
    )


def _spline_source(cfg: LoopSpec, n: int):
    """A TrajectorySource of the project's own polynomial of the move."""
    from pydrake.systems.primitives import TrajectorySource

    from drake_ff.sim.factories import make_trajectory

    polynomial = make_trajectory(cfg, n).polynomial
    return TrajectorySource(polynomial, output_derivative_order=3)


def _project_start(cfg: LoopSpec) -> tuple:
    """``(q, v, current, w)`` of the project's own start (its held start at
    theta_d(0)), read from a context that ``make_simulator`` set up."""
    from drake_ff.sim.closed_loop import build_closed_loop, make_simulator

    loop = build_closed_loop(cfg)
    root = make_simulator(loop, cfg).get_context()
    plant_ctx = loop.plant.GetMyContextFromRoot(root)

    def state(system):
        ctx = system.GetMyContextFromRoot(root)
        return ctx.get_continuous_state_vector().CopyToVector()

    motors_ctx = loop.motors.GetMyContextFromRoot(root)
    return (
        loop.plant.GetPositions(plant_ctx).copy(),
        loop.plant.GetVelocities(plant_ctx).copy(),
        np.array(loop.motors.GetOutputPort("current").Eval(motors_ctx)),
        state(loop.compensator),
    )


def _logging_only_blocks(builder, plant, mux_c, comp, mot, cfg, motors, desired):
    """The floor's logged signals other than the state, and the blocks they read.

    ``desired``: ``(D, c)`` of the desired state ``D u + c`` from the
    compensator's input Multiplexer's output ``u``.

    Returns:
        ``(ports, bare_plant)``: output ports by signal name, and the bare
        plant, which the load torque's InverseDynamics block does not own, so
        the caller keeps it alive.
    """
    from pydrake.systems.controllers import InverseDynamics

    from drake_ff.robots import make_plant

    G = np.array(motors.column("gear_ratio"))
    Km = np.array(motors.column("torque_constant"))
    D, c = desired
    desired = builder.AddSystem(
        AffineSystem(
            np.zeros((0, 0)),
            np.zeros((0, D.shape[1])),
            np.zeros(0),
            np.zeros((D.shape[0], 0)),
            D,
            c,
        )
    )
    builder.Connect(mux_c.get_output_port(), desired.get_input_port())
    current = builder.AddSystem(MatrixGain(np.diag(1.0 / (G * Km))))
    builder.Connect(mot.get_output_port(), current.get_input_port())
    ports = {
        "qdd": plant.get_generalized_acceleration_output_port(),
        "desired_state": desired.get_output_port(),
        "voltage": comp.get_output_port(),
        "current": current.get_output_port(),
    }
    bare = None
    if plant_kind_of(cfg) == "actuated":
        bare = make_plant(motors, kind="bare")
        inv = builder.AddSystem(
            InverseDynamics(
                bare,
                InverseDynamics.InverseDynamicsMode.kInverseDynamics,
            )
        )
        builder.Connect(
            plant.get_state_output_port(), inv.get_input_port_estimated_state()
        )
        builder.Connect(
            plant.get_generalized_acceleration_output_port(),
            inv.get_input_port_desired_acceleration(),
        )
        ports["load_torque"] = inv.get_output_port_generalized_force()
    return ports, bare


def _drake_simulator(diagram, cfg: LoopSpec):
    """A Simulator with the settings that sim.closed_loop.make_simulator uses."""
    from drake_ff.sim.closed_loop import simulator_for

    return simulator_for(diagram, cfg)


def run_native_floor(cfg: LoopSpec, floor: NativeFloor | None = None) -> dict:
    """One fresh simulation of the floor; returns t, q, wall time and counts."""
    floor = build_native_floor(cfg) if floor is None else floor
    simulator = _drake_simulator(floor.diagram, cfg)
    root = simulator.get_mutable_context()
    n = floor.plant.num_positions()
    if floor.start is None:
        x0 = np.zeros(2 * n)
        current, w0 = initial_state(
            cfg, floor.plant, floor.plant_motors, floor.design, n
        )
    else:
        q0, v0, current, w0 = floor.start
        x0 = np.concatenate([q0, v0])
    floor.plant.SetPositionsAndVelocities(
        floor.plant.GetMyMutableContextFromRoot(root), x0
    )
    floor.motors.GetMyMutableContextFromRoot(root).SetContinuousState(current)
    floor.compensator.GetMyMutableContextFromRoot(root).SetContinuousState(w0)
    start, cpu = time.perf_counter(), time.thread_time()
    simulator.Initialize()
    simulator.AdvanceTo(cfg.simulation.duration)
    context = simulator.get_context()
    out = {"arrays": {}}
    if "sink" in floor.loggers:
        log = floor.loggers["sink"].FindLog(context)
        out["arrays"] = {
            k: log.data()[rows].T.copy()
            for k, rows in floor.loggers.items()
            if k != "sink"
        }
        out["t"] = log.sample_times().copy()
        out["q"] = out["arrays"]["state"][:, :n].copy()
    else:
        plant_ctx = floor.plant.GetMyContextFromRoot(context)
        out["t"] = np.array([context.get_time()])
        out["q"] = floor.plant.GetPositions(plant_ctx).reshape(1, n).copy()
    out["wall_s"] = time.perf_counter() - start
    out["cpu_s"] = time.thread_time() - cpu
    out["steps"] = simulator.get_num_steps_taken()
    out["derivative_evaluations"] = (
        simulator.get_integrator().get_num_derivative_evaluations()
    )
    return out
