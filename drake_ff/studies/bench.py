"""How fast the closed loop runs, against what a user would otherwise write.

Three simulations of the same closed loop (the 2 s paper scenario, the
continuous compensator, the configuration's integrator, accuracy and logging):

- ``drake_ff``: the project's diagram, run by :func:`drake_ff.sim.closed_loop.simulate`
  exactly as a user runs it.
- ``scipy``: the closed-loop equations written out in numpy and integrated by
  ``scipy.integrate.solve_ivp`` (RK45, rtol 1e-6, atol 1e-8), with the arm's
  dynamics from the actuated MultibodyPlant's own functions
  (``CalcMassMatrix``, ``CalcBiasTerm``, ``CalcGravityGeneralizedForces``):
  what a control engineer writes by hand (:func:`scipy_closed_loop`).
- ``floor``: the same equations assembled from Drake's C++ blocks in one flat
  DiagramBuilder (MultibodyPlant, Sine, AffineSystem, LinearSystem,
  Multiplexer) with no wrapper Diagrams and the same loggers
  (:func:`build_native_floor`): the fastest a Drake diagram of this loop gets.

Each figure is the median wall time of ``runs`` fresh simulations (a new
Simulator and context each time, nothing cached between runs) after one
warm-up run, the three interleaved so that a change of machine load hits them
alike; beside the wall times, the simulating thread's processor time of the
project's diagram and the floor (``cpu_s``, ``ratio_to_floor_cpu``), which a
busy shared machine moves far less. Diagram construction is timed apart.
All three trajectories are compared with a tight reference (DOP853 at
rtol = atol = 1e-10 of the numpy equations, read through its dense output
at each trajectory's own sample times, so no interpolation error of the
coarse runs enters): the largest
deviation of q shows that they are the same simulation.

Beside them (``python_variant``): ``leaf``, the same specification with
``simulation.systems: leaf`` (the card's three systems as pure-Python
LeafSystems, run by ``simulate`` like ``drake_ff``), and the project's
diagram with only the compensator in Python; each reports its ratio to
``drake_ff`` and its largest deviation of q from it.
"""

from __future__ import annotations

import statistics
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

from drake_ff.config import Config, replace
from drake_ff.errors import ConfigError
from drake_ff.sim.closed_loop import (
    build_closed_loop,
    design_for,
    logged,
    make_simulator,
    motors_for,
    simulate,
)
from drake_ff.systems.compensator import compensator_matrices, holding_state
from drake_ff.systems.dc_motors import motor_arrays

#: The scipy baseline's settings: what a user would pick by hand.
SCIPY_METHOD, SCIPY_RTOL, SCIPY_ATOL = "RK45", 1e-6, 1e-8
#: The tight reference's settings.
REFERENCE_METHOD, REFERENCE_TOL = "DOP853", 1e-10
#: Simulated durations [s] of the scaling table.
SCALING_DURATIONS = (2.0, 4.0, 8.0)
#: Integrator accuracies of the scaling table.
SCALING_ACCURACIES = (1e-2, 1e-3, 1e-4, 1e-5)
#: Step caps [s] of the step-cap table: the default's and two coarser ones.
SCALING_MAX_STEPS = (0.004, 0.005, 0.01)
#: The targets of the performance issues (checked and reported, not enforced):
#: issue 11 asks 20x real time on the robust default (0.1.0's issue: 15x).
TARGETS = {
    "ratio_to_floor_max": 1.3,
    "speedup_vs_scipy_min": 6.0,
    "realtime_factor_min": 20.0,
    "max_deviation_rad_max": 1e-6,
}


def _plant_kind(cfg: Config) -> str:
    from drake_ff.sim.factories import plant_kind

    return plant_kind(cfg)


def _held_state(plant, motors, design):
    """Initial currents [A] and compensator state of the "held" start at q = 0."""
    ctx = plant.CreateDefaultContext()
    G = np.array(motors.column("gear_ratio"))
    Km = np.array(motors.column("torque_constant"))
    R = np.array(motors.column("resistance"))
    current = -plant.CalcGravityGeneralizedForces(ctx) / (G * Km)
    return current, holding_state(design, R * current)


def _initial_state(cfg: Config, plant, motors, design, n: int):
    if cfg.simulation.initial_condition == "held":
        return _held_state(plant, motors, design)
    return np.zeros(n), np.zeros(design.p * n)


# --------------------------------------------------------------------------
# The hand-written baseline.


@dataclass
class ScipyClosedLoop:
    """The closed loop's right-hand side in numpy, for ``solve_ivp``.

    State ``[q (n), qdot (n), i (n), w (p n)]``; ``w`` is the compensator's
    state in the order of :func:`drake_ff.systems.compensator.compensator_matrices`.
    """

    rhs: object
    x0: np.ndarray
    n: int
    evaluations: list


def scipy_closed_loop(cfg: Config) -> ScipyClosedLoop:
    """The closed loop written out per joint in numpy, as a user would.

    The arm's ``M(q)`` (with the rotors' ``G^2 Jm``), ``C(q, v) v`` and
    ``tau_g(q)`` come from the actuated plant; the joint damping ``G^2 Bm``,
    the motors, the trajectory (eq. 32) and the compensator's law are written
    out from the motor file and the design's gains.
    """
    from drake_ff.robots import make_plant

    motors = motors_for(cfg)
    design = design_for(cfg, motors)
    plant = make_plant(motors, kind=_plant_kind(cfg))
    ctx = plant.CreateDefaultContext()
    n, p = len(motors), design.p
    R, L, Kb, Km, G = motor_arrays(motors)
    damping = np.array([m.joint_damping for m in motors])
    a = np.array(cfg.trajectory.amplitude, dtype=float)
    om = np.pi / np.array(cfg.trajectory.period, dtype=float)
    K = np.array([d.K for d in design])  # (n, 3) on [theta, theta', theta'']
    k0 = np.array([d.k0 for d in design])
    mu_y = np.array([d.mu_y for d in design])  # (n, p)
    mu_z = np.array([d.mu_z for d in design])  # (n, 3)
    bb = np.array([d.b_coeffs for d in design])  # (n, p)
    al2, al1, al0 = np.array([d.inner_coeffs for d in design]).T
    b = np.array([d.model.b for d in design])
    calls = [0]

    def rhs(t, x):
        calls[0] += 1
        q, v, i = x[:n], x[n : 2 * n], x[2 * n : 3 * n]
        w = x[3 * n :].reshape(n, p)
        plant.SetPositionsAndVelocities(ctx, x[: 2 * n])
        M = plant.CalcMassMatrix(ctx)
        force = G * Km * i - plant.CalcBiasTerm(ctx) - damping * v
        qdd = np.linalg.solve(M, force + plant.CalcGravityGeneralizedForces(ctx))
        s, c = np.sin(om * t), np.cos(om * t)
        th, thd, thdd, thddd = a * (1 - c), a * om * s, a * om**2 * c, -a * om**3 * s
        e = np.stack([q - th, v - thd, qdd - thdd], axis=1)  # (n, 3)
        v_d = (thddd + al2 * thdd + al1 * thd + al0 * th) / (b * k0)
        v_prime = w[:, 0] - np.sum(mu_z * e, axis=1)
        u = -(K[:, 0] * q + K[:, 1] * v + K[:, 2] * qdd) + k0 * (v_d + v_prime)
        di = (u - R * i - Kb * G * v) / L
        # Companion form per joint: w = [w, w', ...]; the last derivative
        # closes it with the disturbance model and the error drive.
        last = -np.sum(mu_y * e[:, :p], axis=1)
        for k in range(1, p + 1):
            last = last + bb[:, k - 1] * w[:, p - k]
        dw = np.concatenate([w[:, 1:], last[:, None]], axis=1)
        return np.concatenate([v, qdd, di, dw.ravel()])

    current, w0 = _initial_state(cfg, plant, motors, design, n)
    x0 = np.concatenate([np.zeros(2 * n), current, w0])
    return ScipyClosedLoop(rhs=rhs, x0=x0, n=n, evaluations=calls)


def run_scipy(
    cfg: Config,
    *,
    method=SCIPY_METHOD,
    rtol=SCIPY_RTOL,
    atol=SCIPY_ATOL,
    dense_output=False,
    model: ScipyClosedLoop | None = None,
):
    """Integrates :func:`scipy_closed_loop` over ``cfg.simulation.duration``.

    Returns:
        ``(solution, wall_s, evaluations)``: scipy's OdeResult, the wall time
        [s] of ``solve_ivp`` alone and the number of right-hand-side calls.
    """
    from scipy.integrate import solve_ivp

    model = scipy_closed_loop(cfg) if model is None else model
    model.evaluations[0] = 0
    start = time.perf_counter()
    sol = solve_ivp(
        model.rhs,
        (0.0, cfg.simulation.duration),
        model.x0,
        method=method,
        rtol=rtol,
        atol=atol,
        dense_output=dense_output,
    )
    wall = time.perf_counter() - start
    if not sol.success:
        raise ConfigError(f"solve_ivp ({method}) failed: {sol.message}")
    return sol, wall, model.evaluations[0]


# --------------------------------------------------------------------------
# The native floor.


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


def build_native_floor(cfg: Config, *, logging: str = "all") -> NativeFloor:
    """The closed loop from Drake's C++ blocks in one flat DiagramBuilder.

    Args:
        cfg: the scenario and simulation settings.
        logging: "all" (the project's loggers: state, qdd, desired state,
            voltage, current, load torque), "state" (the state only) or "none";
            the last two only measure what logging costs.

    The trajectory's constant offset and third derivative are folded into the
    compensator's AffineSystem, and the motors take ``[q; qdot; u]`` directly,
    so only the plant, one Sine, two Multiplexers, one AffineSystem and one
    LinearSystem are in the derivative's path. Logging-only blocks (the
    desired state, the current from the torque, the bare-arm inverse
    dynamics) are evaluated only when the per-step loggers publish.
    """
    from drake_ff.robots import add_plant

    motors = motors_for(cfg)
    design = design_for(cfg, motors)
    n = len(motors)
    a = np.array(cfg.trajectory.amplitude, dtype=float)
    om = np.pi / np.array(cfg.trajectory.period, dtype=float)
    kind = _plant_kind(cfg)
    builder = DiagramBuilder()
    plant, _ = add_plant(builder, motors, kind=kind)

    # s = [s0; s1; s2] = [-a cos; a w sin; a w^2 cos]; theta_d = a + s0.
    sine = builder.AddSystem(Sine(-a, om, np.full(n, np.pi / 2)))
    mux_c = builder.AddSystem(Multiplexer([2 * n, n, n, n, n]))
    builder.Connect(plant.get_state_output_port(), mux_c.get_input_port(0))
    builder.Connect(
        plant.get_generalized_acceleration_output_port(), mux_c.get_input_port(1)
    )
    for k in range(3):
        builder.Connect(sine.get_output_port(k), mux_c.get_input_port(2 + k))
    A, B, C, D = compensator_matrices(design)
    zero = np.zeros((n, n))
    # [x; x_d; jerk] = T [x; s] + c0.
    T = np.zeros((7 * n, 6 * n))
    T[: 6 * n, : 6 * n] = np.eye(6 * n)
    T[6 * n :, 3 * n :] = np.hstack([zero, -np.diag(om**2), zero])
    c0 = np.concatenate([np.zeros(3 * n), a, np.zeros(3 * n)])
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
        more, bare = _logging_only_blocks(builder, plant, mux_c, comp, mot, cfg, motors)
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
    )


def _logging_only_blocks(builder, plant, mux_c, comp, mot, cfg, motors):
    """The floor's logged signals other than the state, and the blocks they read.

    Returns:
        ``(ports, bare_plant)``: output ports by signal name, and the bare
        plant, which the load torque's InverseDynamics block does not own, so
        the caller keeps it alive.
    """
    from pydrake.systems.controllers import InverseDynamics

    from drake_ff.robots import make_plant

    n = len(motors)
    a = np.array(cfg.trajectory.amplitude, dtype=float)
    G = np.array(motors.column("gear_ratio"))
    Km = np.array(motors.column("torque_constant"))
    desired = builder.AddSystem(
        AffineSystem(
            np.zeros((0, 0)),
            np.zeros((0, 6 * n)),
            np.zeros(0),
            np.zeros((3 * n, 0)),
            np.hstack([np.zeros((3 * n, 3 * n)), np.eye(3 * n)]),
            np.concatenate([a, np.zeros(2 * n)]),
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
    if _plant_kind(cfg) == "actuated":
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


def _drake_simulator(diagram, cfg: Config):
    """A Simulator with the settings that sim.closed_loop.make_simulator uses."""
    from drake_ff.sim.closed_loop import simulator_for

    return simulator_for(diagram, cfg)


def run_native_floor(cfg: Config, floor: NativeFloor | None = None) -> dict:
    """One fresh simulation of the floor; returns t, q, wall time and counts."""
    floor = build_native_floor(cfg) if floor is None else floor
    simulator = _drake_simulator(floor.diagram, cfg)
    root = simulator.get_mutable_context()
    n = floor.plant.num_positions()
    current, w0 = _initial_state(cfg, floor.plant, floor.plant_motors, floor.design, n)
    floor.plant.SetPositionsAndVelocities(
        floor.plant.GetMyMutableContextFromRoot(root), np.zeros(2 * n)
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


# --------------------------------------------------------------------------
# The project's diagram, and its pure-Python compensator variant.


def run_drake_ff(cfg: Config, loop=None) -> dict:
    """One fresh run of the project's diagram through closed_loop.simulate.

    The wall time covers everything ``simulate`` does for a built loop: a new
    Simulator and context, the initial condition, the integration and reading
    the loggers into a Results.
    """
    loop = build_closed_loop(cfg) if loop is None else loop
    start, cpu = time.perf_counter(), time.thread_time()
    res = simulate(cfg, loop=loop)
    wall, cpu = time.perf_counter() - start, time.thread_time() - cpu
    return {
        "t": res.t,
        "q": res.q,
        "wall_s": wall,
        "cpu_s": cpu,
        "steps": res.steps,
        "results": res,
    }


def drake_ff_derivative_evaluations(cfg: Config, loop) -> int:
    """Derivative evaluations of one run of the project's diagram (untimed)."""
    simulator = make_simulator(loop, cfg)
    simulator.Initialize()
    simulator.AdvanceTo(cfg.simulation.duration)
    return simulator.get_integrator().get_num_derivative_evaluations()


def run_python_compensator(cfg: Config, loop=None) -> dict:
    """The project's diagram with the pure-Python compensator (its leaf kind).

    Same ports and equations, evaluated in Python at every derivative: the
    cost a Python LeafSystem adds (the issue asks for its ratio).
    """
    from drake_ff.systems import RobustFeedforwardCompensatorLeaf

    if loop is None:
        design = design_for(cfg)
        loop = build_closed_loop(
            cfg, design=design, controller=RobustFeedforwardCompensatorLeaf(design)
        )
    # The leaf compensator has the compiled one's set_state helper, so
    # make_simulator gives it the same held start.
    simulator = make_simulator(loop, cfg)
    n = loop.plant.num_positions()
    start = time.perf_counter()
    simulator.Initialize()
    simulator.AdvanceTo(cfg.simulation.duration)
    wall = time.perf_counter() - start
    log = loop.logger.FindLog(simulator.get_context())
    return {
        "t": log.sample_times().copy(),
        "q": logged(loop, simulator.get_context(), "state")[:, :n],
        "wall_s": wall,
        "steps": simulator.get_num_steps_taken(),
    }


def leaf_path_figures(
    cfg: Config, runs: int, compiled: dict, drake_ff_s: float, say
) -> dict:
    """``leaf_s``: the run with ``simulation.systems: leaf``, and its ratio.

    The leaf loop is built once and run like the compiled one (a warm-up,
    then the median of ``runs`` runs through ``simulate``). ``compiled`` is
    the last ``drake_ff`` run (:func:`run_drake_ff`) and ``drake_ff_s`` its
    median wall time [s]. A specification with a part that has no leaf kind
    gives ``{"leaf_skipped": reason}``.
    """
    try:
        leaf_cfg = replace(cfg, **{"simulation.systems": "leaf"})
    except ConfigError as e:
        return {"leaf_skipped": str(e)}
    say("leaf path (simulation.systems: leaf)")
    loop = build_closed_loop(leaf_cfg)
    run_drake_ff(leaf_cfg, loop)
    walls, res = [], None
    for _ in range(runs):
        res = run_drake_ff(leaf_cfg, loop)
        walls.append(res["wall_s"])
    leaf_s = _median(walls)
    same = res["q"].shape == compiled["q"].shape
    return {
        "leaf_s": leaf_s,
        "leaf_ratio": leaf_s / drake_ff_s,
        "leaf_steps": res["steps"],
        "leaf_deviation_rad": (
            float(np.max(np.abs(res["q"] - compiled["q"]))) if same else np.inf
        ),
    }


# --------------------------------------------------------------------------
# Profiling helpers.


def derivative_cost_us(diagram, evaluations: int = 2000, seed: int = 0) -> float:
    """Mean wall time [us] of one full derivative evaluation of a diagram.

    The continuous state is changed before every call, so that no cached
    value of the plant's dynamics is reused.
    """
    context = diagram.CreateDefaultContext()
    derivatives = diagram.AllocateTimeDerivatives()
    x = context.get_continuous_state_vector().CopyToVector()
    rng = np.random.default_rng(seed)
    states = x + 1e-3 * rng.standard_normal((evaluations, x.size))
    start = time.perf_counter()
    for k in range(evaluations):
        context.SetContinuousState(states[k])
        diagram.CalcTimeDerivatives(context, derivatives)
    return (time.perf_counter() - start) / evaluations * 1e6


def _dev(reference, t, q) -> float:
    """Largest |q - q_ref| [rad] at a run's own sample times."""
    n = q.shape[1]
    q_ref = reference.sol(np.asarray(t))[:n].T
    return float(np.max(np.abs(q - q_ref)))


def _median(xs) -> float:
    return float(statistics.median(xs))


def paper_bench_config(cfg: Config | None = None) -> Config:
    """The benchmark's scenario: the paper run, continuous compensator, defaults.

    The native floor and the scipy baseline are hand-written for eq. (32)'s
    trajectory, the paper's compensator and the nominal plant, so the
    benchmark refuses a specification with another trajectory or
    controller, or with deviations, naming the section.

    Raises:
        ConfigError: naming the section the benchmark cannot apply.
    """
    from drake_ff.config import PaperCosine, RobustFeedforward

    cfg = Config() if cfg is None else cfg
    cfg.validate()
    if not isinstance(cfg.trajectory, PaperCosine):
        raise ConfigError(
            f"trajectory = !{type(cfg.trajectory).__name__}: the benchmark's "
            "floor and scipy baseline are written for eq. (32); allowed: "
            "!PaperCosine"
        )
    if type(cfg.controller) is not RobustFeedforward:
        raise ConfigError(
            f"controller = !{type(cfg.controller).__name__}: the benchmark "
            "times the paper's compensator; allowed: !RobustFeedforward"
        )
    if not cfg.deviations.is_nominal():
        raise ConfigError(
            "deviations: the benchmark's floor and scipy baseline simulate the "
            "nominal plant; allowed: no deviations section (or its defaults)"
        )
    if cfg.simulation.initial_offset is not None:
        raise ConfigError(
            "simulation.initial_offset: the benchmark starts on the trajectory; "
            "allowed: null"
        )
    return cfg


def run_bench(
    cfg: Config | None = None,
    *,
    runs: int = 5,
    scaling: bool = True,
    scaling_runs: int = 3,
    durations=SCALING_DURATIONS,
    accuracies=SCALING_ACCURACIES,
    max_steps=SCALING_MAX_STEPS,
    python_variant: bool = True,
    c_step: bool = True,
    realistic: bool = True,
    progress=None,
) -> dict:
    """Measures the three simulations and returns the figures (JSON-ready).

    Args:
        cfg: the scenario (default: the paper's, at the project's defaults).
        runs: timed runs per figure (median), after one warm-up run; >= 1.
        scaling: also measure wall time against duration and accuracy.
        scaling_runs: timed runs per row of the scaling tables (median).
        durations: simulated durations [s] of the scaling table.
        accuracies: integrator accuracies of the scaling table.
        max_steps: step caps [s] of the step-cap table (what a coarser cap
            buys in time and costs in the tracking error's accuracy).
        python_variant: also time the pure-Python compensator variant.
        c_step: also time one call of the exported C controller
            (:func:`c_step_figures`; skipped without a C compiler).
        realistic: also time issue 12's realistic servo scenario
            (:func:`drake_ff.studies.servo.realistic_timing`), reported beside
            the ideal figure.
        progress: optional ``f(message)`` called before each stage.

    Raises:
        ConfigError: ``runs`` < 1.
    """
    if isinstance(runs, bool) or not isinstance(runs, int) or runs < 1:
        raise ConfigError(f"runs = {runs!r}; allowed: a whole number >= 1")
    cfg = paper_bench_config(cfg)
    say = progress or (lambda message: None)
    m = _Measured(cfg, runs)
    m.build(say)
    m.time_the_three(say)
    out = m.figures()
    say("profile")
    out["profile"] = m.profile()
    if python_variant:
        say("pure-Python compensator variant")
        out |= m.python_variant()
        out |= leaf_path_figures(cfg, runs, m.last["drake_ff"], m.drake_ff_s, say)
    if c_step:
        say("exported C controller step")
        out["c_step"] = c_step_figures(cfg)
    if scaling:
        out["scaling"] = scaling_tables(
            cfg,
            runs=scaling_runs,
            durations=durations,
            accuracies=accuracies,
            max_steps=max_steps,
            reference=m.reference,
            progress=say,
        )
    if realistic:
        from drake_ff.studies.servo import REALISTIC_REALTIME_MIN, realistic_timing

        say("realistic servo scenario")
        out |= realistic_timing(cfg, runs=max(1, min(runs, 3)))
        out["realistic_realtime_min"] = REALISTIC_REALTIME_MIN
    out["settings"] = _settings(cfg, runs, scaling_runs if scaling else 0)
    out["targets"] = TARGETS
    out["meets_targets"] = _meets_targets(out)
    return out


class _Measured:
    """The three simulations of one benchmark, built, run and timed."""

    def __init__(self, cfg: Config, runs: int):
        self.cfg, self.runs = cfg, runs

    def build(self, say) -> None:
        """Builds the three (timing the two diagrams) and the tight reference."""
        cfg = self.cfg
        say("building")
        t0 = time.perf_counter()
        self.loop = build_closed_loop(cfg)
        self.build_s = time.perf_counter() - t0
        t0 = time.perf_counter()
        self.floor = build_native_floor(cfg)
        self.floor_build_s = time.perf_counter() - t0
        self.model = scipy_closed_loop(cfg)
        say(f"reference ({REFERENCE_METHOD}, tol {REFERENCE_TOL:g})")
        self.reference, self.reference_s, _ = run_scipy(
            cfg,
            method=REFERENCE_METHOD,
            rtol=REFERENCE_TOL,
            atol=REFERENCE_TOL,
            dense_output=True,
            model=self.model,
        )

    def time_the_three(self, say) -> None:
        """One warm-up run, then ``runs`` interleaved timed runs of each."""
        cfg = self.cfg
        say("warm-up")
        self.last = {
            "drake_ff": run_drake_ff(cfg, self.loop),
            "floor": run_native_floor(cfg, self.floor),
        }
        self.sp_sol, _, self.sp_evals = run_scipy(cfg, model=self.model)
        self.walls = {"drake_ff": [], "floor": [], "scipy": []}
        self.cpus = {"drake_ff": [], "floor": []}
        for k in range(self.runs):
            say(f"timed run {k + 1}/{self.runs}")
            self.last["drake_ff"] = run_drake_ff(cfg, self.loop)
            self.walls["drake_ff"].append(self.last["drake_ff"]["wall_s"])
            self.cpus["drake_ff"].append(self.last["drake_ff"]["cpu_s"])
            self.last["floor"] = run_native_floor(cfg, self.floor)
            self.walls["floor"].append(self.last["floor"]["wall_s"])
            self.cpus["floor"].append(self.last["floor"]["cpu_s"])
            self.sp_sol, wall, self.sp_evals = run_scipy(cfg, model=self.model)
            self.walls["scipy"].append(wall)
        self.drake_ff_s = _median(self.walls["drake_ff"])
        self.floor_s = _median(self.walls["floor"])
        self.scipy_s = _median(self.walls["scipy"])

    def figures(self) -> dict:
        """Median times, their ratios, deviations from the reference, counts."""
        last, ref = self.last, self.reference
        n = self.loop.plant.num_positions()
        deviations = {
            "drake_ff": _dev(ref, last["drake_ff"]["t"], last["drake_ff"]["q"]),
            "native_floor": _dev(ref, last["floor"]["t"], last["floor"]["q"]),
            "scipy_baseline": _dev(ref, self.sp_sol.t, self.sp_sol.y[:n].T),
        }
        return {
            "drake_ff_s": self.drake_ff_s,
            "scipy_baseline_s": self.scipy_s,
            "native_floor_s": self.floor_s,
            "speedup_vs_scipy": self.scipy_s / self.drake_ff_s,
            "ratio_to_floor": self.drake_ff_s / self.floor_s,
            "realtime_factor": self.cfg.simulation.duration / self.drake_ff_s,
            "max_deviation_rad": max(deviations.values()),
            "deviation_rad": deviations,
            "runs_s": self.walls,
            # Processor time of the simulating thread (time.thread_time): what
            # a run takes with a core to itself, so the ratio survives the
            # load of a shared machine; the targets are on the wall times.
            "cpu_s": {k: _median(v) for k, v in self.cpus.items()},
            "ratio_to_floor_cpu": _median(self.cpus["drake_ff"])
            / _median(self.cpus["floor"]),
            "counts": {
                "drake_ff_steps": last["drake_ff"]["steps"],
                "drake_ff_derivative_evaluations": drake_ff_derivative_evaluations(
                    self.cfg, self.loop
                ),
                "native_floor_steps": last["floor"]["steps"],
                "native_floor_derivative_evaluations": last["floor"][
                    "derivative_evaluations"
                ],
                "scipy_steps": int(self.sp_sol.t.size - 1),
                "scipy_rhs_evaluations": int(self.sp_evals),
                "reference_steps": int(ref.t.size - 1),
            },
            "build_s": {"drake_ff": self.build_s, "native_floor": self.floor_build_s},
            "reference_s": self.reference_s,
        }

    def profile(self) -> dict:
        """What logging and one derivative evaluation cost, per step."""
        cfg, runs = self.cfg, self.runs
        logging_s = {}
        for level in ("none", "state"):
            lean = build_native_floor(cfg, logging=level)
            run_native_floor(cfg, lean)
            logging_s[level] = _median(
                [run_native_floor(cfg, lean)["wall_s"] for _ in range(runs)]
            )
        steps_d = self.last["drake_ff"]["steps"]
        steps_f = self.last["floor"]["steps"]
        return {
            "native_floor_no_logging_s": logging_s["none"],
            "native_floor_state_logging_only_s": logging_s["state"],
            "per_step_us": {
                "drake_ff": self.drake_ff_s / steps_d * 1e6,
                "native_floor": self.floor_s / steps_f * 1e6,
                "native_floor_no_logging": logging_s["none"] / steps_f * 1e6,
            },
            "drake_ff_derivative_us": derivative_cost_us(self.loop.diagram),
            "native_floor_derivative_us": derivative_cost_us(self.floor.diagram),
            "scipy_rhs_us": self.scipy_s / max(self.sp_evals, 1) * 1e6,
            "note": (
                "drake wall time per step = derivative evaluations per step times "
                "the derivative cost, plus the per-step logging and integrator work"
            ),
        }

    def python_variant(self) -> dict:
        """The same loop with the pure-Python compensator: time and agreement."""
        from drake_ff.systems import RobustFeedforwardCompensatorLeaf

        cfg = self.cfg
        design = design_for(cfg)
        # Build() probes the Python system's outputs with NaN inputs (its
        # feedthrough analysis), which numpy reports as invalid arithmetic.
        with np.errstate(invalid="ignore"):
            ploop = build_closed_loop(
                cfg,
                design=design,
                controller=RobustFeedforwardCompensatorLeaf(design),
            )
        run_python_compensator(cfg, ploop)
        pw, pres = [], None
        for _ in range(self.runs):
            pres = run_python_compensator(cfg, ploop)
            pw.append(pres["wall_s"])
        q = self.last["drake_ff"]["q"]
        return {
            "python_compensator_s": _median(pw),
            "python_compensator_ratio": _median(pw) / self.drake_ff_s,
            "python_compensator_deviation_rad": float(
                np.max(np.abs(pres["q"] - q)) if pres["q"].shape == q.shape else np.inf
            ),
        }


def _settings(cfg: Config, runs: int, scaling_runs: int) -> dict:
    """The settings the figures were measured at."""
    s = cfg.simulation
    return {
        "scenario": cfg.scenario,
        "compensator": (
            f"continuous (RobustFeedforwardCompensator, p = {cfg.controller.p})"
        ),
        "duration_s": s.duration,
        "integrator": s.integrator,
        "accuracy": s.accuracy,
        "max_step_s": s.max_step,
        "log_period_s": s.log_period,
        "initial_condition": s.initial_condition,
        "runs": runs,
        "scaling_runs": scaling_runs,
        "statistic": "median after one warm-up run, the three interleaved",
        "scipy": {"method": SCIPY_METHOD, "rtol": SCIPY_RTOL, "atol": SCIPY_ATOL},
        "reference": {
            "method": REFERENCE_METHOD,
            "rtol": REFERENCE_TOL,
            "atol": REFERENCE_TOL,
        },
        "progress_bars_and_monitors": "off",
    }


def _meets_targets(out: dict) -> dict:
    return {
        "ratio_to_floor": out["ratio_to_floor"] <= TARGETS["ratio_to_floor_max"],
        "speedup_vs_scipy": out["speedup_vs_scipy"] >= TARGETS["speedup_vs_scipy_min"],
        "realtime_factor": out["realtime_factor"] >= TARGETS["realtime_factor_min"],
        "max_deviation_rad": out["max_deviation_rad"]
        <= TARGETS["max_deviation_rad_max"],
    }


def c_step_figures(cfg: Config) -> dict:
    """Time per call and flops of the exported C step (drake_ff.export.timing).

    The law timed is the realistic servo of issue 12 that ``drake-ff export
    --scenario realistic`` writes for the configuration (1 kHz, one sample of
    delay, the encoder observer, the friction feedforward, saturation).
    """
    from drake_ff.export.runs import controller_and_law
    from drake_ff.export.timing import time_step
    from drake_ff.studies.servo import REALISTIC, servo_spec

    law = controller_and_law(servo_spec(cfg, REALISTIC)).law
    out = time_step(law)
    out["law"] = law.description
    return out


def scaling_tables(
    cfg: Config,
    *,
    runs: int = 5,
    durations=SCALING_DURATIONS,
    accuracies=SCALING_ACCURACIES,
    max_steps=SCALING_MAX_STEPS,
    reference=None,
    progress=None,
) -> dict:
    """Wall time of the project's diagram and the floor against duration,
    accuracy and step cap.

    Returns:
        ``{"duration": [...], "accuracy": [...], "max_step": [...]}``, one
        row per setting with the median wall times [s], the steps and (for
        the accuracy and step-cap rows, when a ``reference`` covering the
        configured duration is given) the largest deviation of q [rad] from
        it. A step-cap row also has the real-time factor and
        ``tracking_error_error``: per joint, the largest deviation of q from
        the reference over the reference's peak tracking error
        ``max |q_ref - theta_d|`` (the accuracy of the figure the paper is
        about; the tracking errors are about 1e-5 of the angles, so the cap,
        not the error control, sets it).
    """
    say = progress or (lambda message: None)

    def measure(c):
        loop, floor = build_closed_loop(c), build_native_floor(c)
        run_drake_ff(c, loop)
        run_native_floor(c, floor)
        dw, fw = [], []
        for _ in range(runs):
            d = run_drake_ff(c, loop)
            dw.append(d["wall_s"])
            f = run_native_floor(c, floor)
            fw.append(f["wall_s"])
        return d, f, _median(dw), _median(fw)

    table = {"duration": [], "accuracy": []}
    for T in durations:
        say(f"scaling: duration {T} s")
        c = replace(cfg, **{"simulation.duration": float(T)})
        d, f, dws, fws = measure(c)
        table["duration"].append(
            {
                "duration_s": float(T),
                "drake_ff_s": dws,
                "native_floor_s": fws,
                "steps": d["steps"],
                "drake_ff_per_simulated_s": dws / T,
            }
        )
    for acc in accuracies:
        say(f"scaling: accuracy {acc:g}")
        c = replace(cfg, **{"simulation.accuracy": float(acc)})
        d, f, dws, fws = measure(c)
        row = {
            "accuracy": float(acc),
            "drake_ff_s": dws,
            "native_floor_s": fws,
            "ratio_to_floor": dws / fws,
            "steps": d["steps"],
        }
        if reference is not None:
            row["max_deviation_rad"] = _dev(reference, d["t"], d["q"])
        table["accuracy"].append(row)
    table["max_step"] = []
    for h in max_steps:
        say(f"scaling: max step {h * 1e3:g} ms")
        c = replace(cfg, **{"simulation.max_step": float(h)})
        d, f, dws, fws = measure(c)
        row = {
            "max_step_s": float(h),
            "drake_ff_s": dws,
            "native_floor_s": fws,
            "realtime_factor": c.simulation.duration / dws,
            "steps": d["steps"],
        }
        if reference is not None:
            row["max_deviation_rad"] = _dev(reference, d["t"], d["q"])
            row["tracking_error_error"] = _tracking_error_error(
                reference, cfg, d["t"], d["q"]
            )
        table["max_step"].append(row)
    return table


def _tracking_error_error(reference, cfg: Config, t, q) -> list[float]:
    """Per joint ``max |q - q_ref| / max |q_ref - theta_d|`` at a run's times.

    The reference's peak tracking error is read on a 0.1 ms grid of its dense
    output; theta_d is eq. (32) (the benchmark runs only that trajectory).
    """
    from drake_ff.systems.trajectory import trajectory_values

    n = q.shape[1]
    grid = np.arange(0.0, cfg.simulation.duration + 1e-12, 1e-4)
    th = trajectory_values(grid, cfg.trajectory.amplitude, cfg.trajectory.period)[0]
    peak = np.max(np.abs(reference.sol(grid)[:n].T - th), axis=0)
    dq = np.max(np.abs(q - reference.sol(np.asarray(t))[:n].T), axis=0)
    return (dq / peak).tolist()


def _realistic_mark(out: dict) -> str:
    fast = out["realistic_realtime_factor"] >= out["realistic_realtime_min"]
    return "ok" if fast else "MISSED"


def format_report(out: dict) -> str:
    """A short human-readable table of :func:`run_bench`'s figures."""
    ok = out["meets_targets"]

    def mark(key):
        return "ok" if ok[key] else "MISSED"

    cpu = out.get("cpu_s")
    lines = [
        f"paper scenario, {out['settings']['duration_s']:g} s simulated, "
        f"{out['settings']['integrator']} at accuracy {out['settings']['accuracy']:g}, "
        f"median of {out['settings']['runs']} runs",
        f"  drake_ff        {out['drake_ff_s'] * 1e3:8.1f} ms  "
        f"({out['counts']['drake_ff_steps']} steps, "
        f"{out['realtime_factor']:.1f}x real time: {mark('realtime_factor')})",
        *(
            [
                f"  realistic servo {out['realistic_s'] * 1e3:8.1f} ms  "
                f"({out['realistic_steps']} steps, "
                f"{out['realistic_realtime_factor']:.1f}x real time, target "
                f">= {out['realistic_realtime_min']:g}x: "
                f"{_realistic_mark(out)})"
            ]
            if "realistic_s" in out
            else []
        ),
        f"  native floor    {out['native_floor_s'] * 1e3:8.1f} ms  "
        f"ratio_to_floor {out['ratio_to_floor']:.3f} ({mark('ratio_to_floor')})",
        f"  scipy RK45      {out['scipy_baseline_s'] * 1e3:8.1f} ms  "
        f"speedup_vs_scipy {out['speedup_vs_scipy']:.1f} ({mark('speedup_vs_scipy')})",
        f"  max deviation from the tight reference {out['max_deviation_rad']:.2e} rad "
        f"({mark('max_deviation_rad')})",
        *(
            [
                f"  processor time: drake_ff {cpu['drake_ff'] * 1e3:.1f} ms, floor "
                f"{cpu['floor'] * 1e3:.1f} ms, ratio {out['ratio_to_floor_cpu']:.3f}"
                " (the simulating thread's; steadier than wall time under load)"
            ]
            if cpu
            else []
        ),
    ]
    if not ok["realtime_factor"]:
        lines.append(_realtime_note(out))
    if "realistic_s" in out and _realistic_mark(out) != "ok":
        lines.append(_realistic_note(out))
    if "leaf_s" in out:
        lines.append(
            f"  leaf systems    {out['leaf_s'] * 1e3:8.1f} ms  "
            f"{out['leaf_ratio']:.2f}x drake_ff ({out['leaf_steps']} steps, "
            f"q within {out['leaf_deviation_rad']:.1e} rad of drake_ff)"
        )
    if "python_compensator_s" in out:
        lines.append(
            f"  pure-Python compensator variant {out['python_compensator_s'] * 1e3:.1f}"
            f" ms, {out['python_compensator_ratio']:.2f}x drake_ff"
        )
    c = out.get("c_step")
    if c is not None:
        if "skipped" in c:
            lines.append(f"  exported C step: skipped ({c['skipped']})")
        else:
            lines.append(
                f"  exported C step {c['ns_per_call']:.0f} ns per call "
                f"({c['flops_per_step']['total']} flops, {c['calls']} calls, "
                "median of 5)"
            )
    prof = out["profile"]
    lines.append(
        f"  derivative: drake_ff {prof['drake_ff_derivative_us']:.1f} us, floor "
        f"{prof['native_floor_derivative_us']:.1f} us, scipy rhs "
        f"{prof['scipy_rhs_us']:.1f} us"
    )
    per = prof["per_step_us"]
    bare_s = prof["native_floor_no_logging_s"] * 1e3
    state_s = prof["native_floor_state_logging_only_s"] * 1e3
    lines.append(
        f"  floor without loggers {bare_s:.1f} ms, with the state logger only "
        f"{state_s:.1f} ms; per step: drake_ff {per['drake_ff']:.1f} us, floor "
        f"{per['native_floor']:.1f} us"
    )
    if "scaling" in out:
        lines.append("  duration [s]  drake_ff [ms]  floor [ms]  steps")
        for r in out["scaling"]["duration"]:
            lines.append(
                f"  {r['duration_s']:12g}  {r['drake_ff_s'] * 1e3:13.1f}  "
                f"{r['native_floor_s'] * 1e3:10.1f}  {r['steps']:5d}"
            )
        lines.append("  accuracy  drake_ff [ms]  floor [ms]  steps  max dev [rad]")
        for r in out["scaling"]["accuracy"]:
            dev = r.get("max_deviation_rad")
            lines.append(
                f"  {r['accuracy']:8g}  {r['drake_ff_s'] * 1e3:13.1f}  "
                f"{r['native_floor_s'] * 1e3:10.1f}  {r['steps']:5d}  "
                + (f"{dev:.2e}" if dev is not None else "-")
            )
        caps = out["scaling"].get("max_step", [])
        if caps:
            lines.append(
                "  max step [ms]  drake_ff [ms]  x real time  steps  "
                "|q - q_ref| / peak error, worst joint"
            )
        for r in caps:
            tee = r.get("tracking_error_error")
            lines.append(
                f"  {r['max_step_s'] * 1e3:13g}  {r['drake_ff_s'] * 1e3:13.1f}  "
                f"{r['realtime_factor']:11.1f}  {r['steps']:5d}  "
                + (f"{max(tee) * 100:.2f} %" if tee is not None else "-")
            )
    return "\n".join(lines)


def _realistic_note(out: dict) -> str:
    """Why the realistic servo misses its target: the time it needs, its steps."""
    duration = out["settings"]["duration_s"]
    need = duration / out["realistic_realtime_min"]
    rs = out.get("realistic_settings", {})
    return (
        f"  {out['realistic_realtime_min']:g}x real time needs <= {need * 1e3:.0f} ms; "
        f"the servo takes {out['realistic_steps']} fixed {rs.get('integrator', '?')} "
        f"steps of {rs.get('max_step_s', float('nan')) * 1e3:g} ms "
        "(the warm wrist's electrical pole bounds the explicit step; every "
        "block of the sampled side costs time at each evaluation: README "
        "'Performance and sweeps')"
    )


def _realtime_note(out: dict) -> str:
    """Why the real-time target is missed: the time it needs against the floor's."""
    duration = out["settings"]["duration_s"]
    need = duration / TARGETS["realtime_factor_min"]
    floor = out["native_floor_s"]
    return (
        f"  {TARGETS['realtime_factor_min']:g}x real time needs <= "
        f"{need * 1e3:.0f} ms; the native floor itself takes {floor * 1e3:.0f} ms "
        f"({duration / floor:.1f}x) at max step "
        f"{out['settings']['max_step_s'] * 1e3:g} ms (the step cap sets the "
        "tracking error's accuracy; see the max-step table of the full run)"
    )
