"""How fast the closed loop runs, against what a user would otherwise write.

Three simulations of the same closed loop (the 2 s paper scenario, the
continuous compensator, the configuration's integrator, accuracy and logging):

- ``drake_ff``: the project's diagram, run by :func:`drake_ff.sim.closed_loop.simulate`
  exactly as a user runs it.
- ``scipy``: the closed-loop equations written out in numpy and integrated by
  ``scipy.integrate.solve_ivp`` (:mod:`drake_ff.studies.bench_reference`).
- ``floor``: the same equations assembled from Drake's C++ blocks in one flat
  DiagramBuilder (:mod:`drake_ff.studies.bench_floor`): the fastest a Drake
  diagram of this loop gets.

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

Per arm (``arms``: every shipped robot, N = 2, 6 and 7 joints, on its
default move, :func:`arm_figures`): the cost of one derivative evaluation of
the project's diagram and of the arm's own native floor, a run of each and
their ratio; and each arm's realistic servo's real-time factor beside the
default robot's (:func:`servo_figures`). This module is the timing harness;
the report's text is :mod:`drake_ff.output.bench_report`.
"""

from __future__ import annotations

import statistics
import time

import numpy as np

from drake_ff.config import LoopSpec, replace
from drake_ff.errors import ConfigError
from drake_ff.sim.closed_loop import (
    build_closed_loop,
    design_for,
    logged,
    make_simulator,
    simulate,
)
from drake_ff.studies.bench_floor import build_native_floor, run_native_floor
from drake_ff.studies.bench_reference import (
    REFERENCE_METHOD,
    REFERENCE_TOL,
    SCIPY_ATOL,
    SCIPY_METHOD,
    SCIPY_RTOL,
    run_scipy,
    scipy_closed_loop,
)

#: Simulated durations [s] of the scaling table.
SCALING_DURATIONS = (2.0, 4.0, 8.0)


#: Integrator accuracies of the scaling table.
SCALING_ACCURACIES = (1e-2, 1e-3, 1e-4, 1e-5)


#: Step caps [s] of the step-cap table: the default's and two coarser ones.
SCALING_MAX_STEPS = (0.004, 0.005, 0.01)


#: The performance targets (checked and reported, not enforced): the robust
#: default at 20x real time or faster, within 1.3x of the native floor's time
#: and 6x faster than the SciPy baseline, its angles within 1e-6 rad of the
#: accurate reference solution.
TARGETS = {
    "ratio_to_floor_max": 1.3,
    "speedup_vs_scipy_min": 6.0,
    "realtime_factor_min": 20.0,
    "max_deviation_rad_max": 1e-6,
}
#: Target: an arm with more joints than the default robot runs its
#: realistic servo at or above the default robot's real-time factor.
SERVO_RATIO_MIN = 1.0


def run_drake_ff(cfg: LoopSpec, loop=None) -> dict:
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


def drake_ff_derivative_evaluations(cfg: LoopSpec, loop) -> int:
    """Derivative evaluations of one run of the project's diagram (untimed)."""
    simulator = make_simulator(loop, cfg)
    simulator.Initialize()
    simulator.AdvanceTo(cfg.simulation.duration)
    return simulator.get_integrator().get_num_derivative_evaluations()


def run_python_compensator(cfg: LoopSpec, loop=None) -> dict:
    """The project's diagram with the pure-Python compensator (its leaf kind).

    Same ports and equations, evaluated in Python at every derivative: the
    cost a Python LeafSystem adds (reported as a ratio to the compiled run).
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
    cfg: LoopSpec, runs: int, compiled: dict, drake_ff_s: float, say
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


def paper_bench_config(cfg: LoopSpec | None = None) -> LoopSpec:
    """The benchmark's scenario: the paper run, continuous compensator, defaults.

    The native floor and the scipy baseline are hand-written for eq. (32)'s
    trajectory, the paper's compensator and the nominal plant, so the
    benchmark refuses a specification with another trajectory or
    controller, or with deviations, naming the section.

    Raises:
        ConfigError: naming the section the benchmark cannot apply.
    """
    from drake_ff.config import PaperCosine, RobustFeedforward

    cfg = LoopSpec() if cfg is None else cfg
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
    cfg: LoopSpec | None = None,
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
    arms: bool = True,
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
        realistic: also time the realistic servo scenario
            (:func:`drake_ff.studies.servo.realistic_timing`), reported beside
            the ideal figure.
        arms: also measure the derivative cost and the run against its own
            native floor of every shipped arm (:func:`arm_figures`), and
            their realistic servos beside the default robot's
            (:func:`servo_figures`).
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
    if arms:
        arm_runs = max(1, min(runs, 3))
        out["arms"] = arm_figures(runs=arm_runs, progress=say)
        say("realistic servo of every shipped arm, interleaved")
        out["servos"] = servo_figures(runs=arm_runs)
    out["settings"] = _settings(cfg, runs, scaling_runs if scaling else 0)
    out["targets"] = TARGETS
    out["meets_targets"] = _meets_targets(out)
    return out


class _Measured:
    """The three simulations of one benchmark, built, run and timed."""

    def __init__(self, cfg: LoopSpec, runs: int):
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


def _settings(cfg: LoopSpec, runs: int, scaling_runs: int) -> dict:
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


def c_step_figures(cfg: LoopSpec) -> dict:
    """Time per call and flops of the exported C step (drake_ff.export.timing).

    The law timed is the realistic servo that ``drake-ff export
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
    cfg: LoopSpec,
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


def _tracking_error_error(reference, cfg: LoopSpec, t, q) -> list[float]:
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


def _arms(robots) -> list[str]:
    """``robots``, or every shipped robot, by their joint counts."""
    from drake_ff.robots import get_robot, shipped_robots

    names = shipped_robots() if robots is None else list(robots)
    return sorted(names, key=lambda name: (len(get_robot(name).joints), name))


def _default_spec(name: str) -> LoopSpec:
    """A robot's default specification, on its default move's own length."""
    from drake_ff.config import defaults_for

    cfg = defaults_for({"name": name})
    cfg.validate()  # sets the duration: the move's own length
    return cfg


def arm_figures(
    robots=None, *, runs: int = 3, evaluations: int = 2000, progress=None
) -> dict:
    """Per arm on its default move: the derivative cost and the run against
    its own native floor.

    ``robots``: robot names (default every shipped robot, N = 2, 6 and 7
    joints today), in the order of their joint counts. Each arm's default
    specification (:func:`drake_ff.config.defaults_for`)
    is built as the project's diagram and as its native floor
    (:func:`~drake_ff.studies.bench_floor.build_native_floor`, the same
    trajectory, motors and design). ``derivative_cost_us`` of each (mean of
    ``evaluations`` full derivative evaluations), then, with ``runs`` >= 1,
    one warm-up and ``runs`` interleaved timed runs of each (median).

    Returns:
        ``{robot: {"joints", "trajectory", "duration_s",
        "drake_ff_derivative_us", "native_floor_derivative_us",
        "derivative_ratio"}}``, with runs also ``"drake_ff_s",
        "native_floor_s", "ratio_to_floor", "realtime_factor", "steps",
        "native_floor_steps", "deviation_from_floor_rad"`` (the largest
        |q| difference of the two runs: the same simulation).
    """
    say = progress or (lambda message: None)
    out = {}
    for name in _arms(robots):
        say(f"arm {name}: derivative cost, its run and its native floor")
        cfg = _default_spec(name)
        loop = build_closed_loop(cfg)
        floor = build_native_floor(cfg)
        d_us = derivative_cost_us(loop.diagram, evaluations)
        f_us = derivative_cost_us(floor.diagram, evaluations)
        row = {
            "joints": loop.plant.num_positions(),
            "trajectory": type(cfg.trajectory).__name__,
            "duration_s": cfg.simulation.duration,
            "drake_ff_derivative_us": d_us,
            "native_floor_derivative_us": f_us,
            "derivative_ratio": d_us / f_us,
        }
        if runs >= 1:
            run_drake_ff(cfg, loop)
            run_native_floor(cfg, floor)
            dw, fw = [], []
            for _ in range(runs):
                d = run_drake_ff(cfg, loop)
                dw.append(d["wall_s"])
                f = run_native_floor(cfg, floor)
                fw.append(f["wall_s"])
            same = d["q"].shape == f["q"].shape
            row |= {
                "drake_ff_s": _median(dw),
                "native_floor_s": _median(fw),
                "ratio_to_floor": _median(dw) / _median(fw),
                "realtime_factor": cfg.simulation.duration / _median(dw),
                "steps": d["steps"],
                "native_floor_steps": f["steps"],
                "deviation_from_floor_rad": (
                    float(np.max(np.abs(d["q"] - f["q"]))) if same else np.inf
                ),
            }
        out[name] = row
    return out


def servo_figures(robots=None, *, runs: int = 3) -> dict:
    """The realistic servo's real-time factor per arm, interleaved.

    Each arm's default specification (its default move's own length) under
    the realistic servo (:data:`drake_ff.studies.servo.REALISTIC`: for the
    shipped arms the runs of examples/realistic.yaml and
    examples/iiwa14_servo.yaml), built once, one warm-up run each, then
    ``runs`` rounds of one timed ``simulate`` of each (median), so that a
    change of machine load hits them alike: the measure of
    :func:`drake_ff.studies.servo.realistic_timing`.

    Args:
        robots: robot names (default every shipped robot); the default
            robot is always measured, as the reference.

    Returns:
        ``{"default": the default robot's name, "robots": {robot: {"joints",
        "duration_s", "wall_s", "realtime_factor", "steps",
        "over_default"}}}``: ``over_default`` is the ratio of the arm's
        real-time factor to the default robot's (the target is >=
        :data:`SERVO_RATIO_MIN` for an arm with more joints).
    """
    from drake_ff.robots import get_robot
    from drake_ff.studies.servo import REALISTIC, build_servo_kwargs, servo_simulation

    default = get_robot().name
    names = _arms(robots)
    if default not in names:
        names = _arms([*names, default])
    built = {}
    for name in names:
        run_cfg = servo_simulation(_default_spec(name), REALISTIC)
        kwargs = build_servo_kwargs(run_cfg, REALISTIC)
        kwargs.pop("sample_period"), kwargs.pop("num_joints")
        loop = build_closed_loop(run_cfg, **kwargs)
        simulate(run_cfg, loop=loop)
        built[name] = (run_cfg, loop)
    walls = {name: [] for name in built}
    steps = {}
    for _ in range(runs):
        for name, (run_cfg, loop) in built.items():
            start = time.perf_counter()
            res = simulate(run_cfg, loop=loop)
            walls[name].append(time.perf_counter() - start)
            steps[name] = int(res.steps)
    rows = {}
    for name, (run_cfg, loop) in built.items():
        wall = _median(walls[name])
        rows[name] = {
            "joints": loop.plant.num_positions(),
            "duration_s": run_cfg.simulation.duration,
            "wall_s": wall,
            "realtime_factor": run_cfg.simulation.duration / wall,
            "steps": steps[name],
        }
    for row in rows.values():
        row["over_default"] = row["realtime_factor"] / rows[default]["realtime_factor"]
    return {"default": default, "ratio_min": SERVO_RATIO_MIN, "robots": rows}
