"""drake-ff simulate: one closed-loop run, written to DIR.

Writes DIR/results.npz (arrays t (N,), q, qd, qdd, q_desired, voltage,
current, load_torque (N x 6), SI units) and DIR/summary.json (per-joint
max/RMS tracking errors [rad], max voltage [V] and current [A], and the
run's integrator, accuracy, steps, wall time, initial condition, versions).

Before the run, the desired trajectory is checked against the model's joint
limits and the motor file's speed, voltage and current limits (drake_ff.sim.limits):
each excess is a warning, or an error with --strict. During the run, a
divergence guard (drake_ff.sim.guard) stops it when a state, voltage or current
leaves a sane envelope (10x the motor limits, or not finite); the logs up to
the stop are then written as DIR/results_partial.npz with "partial": true in
summary.json (never as results.npz), and the command exits non-zero.
"""

from __future__ import annotations

import logging
from pathlib import Path

from drake_ff.commands._common import (
    add_config_option,
    add_parser,
    add_scenario_option,
    config_from_args,
)

log = logging.getLogger("drake_ff")

#: The file names of complete and of partial (guard-stopped) results.
RESULTS_FILE = "results.npz"
PARTIAL_FILE = "results_partial.npz"


def register(sub) -> None:
    p = add_parser(
        sub,
        "simulate",
        "simulate the closed loop and write results.npz and summary.json",
        __doc__,
        "drake-ff simulate --scenario no-load --out results/no_load --plots",
    )
    add_config_option(p)
    add_scenario_option(p)
    p.add_argument("--out", metavar="DIR", required=True, help="output folder")
    p.add_argument(
        "--design", metavar="FILE", help="a design saved by 'drake-ff design --json'"
    )
    p.add_argument("--plots", action="store_true", help="also write PNG figures")
    p.add_argument(
        "--meshcat",
        action="store_true",
        help="serve a live Meshcat view on localhost during the run (prints the "
        "URL; the run is slowed to real time so it can be watched)",
    )
    add_strict_option(p)
    p.set_defaults(func=run)


def add_strict_option(p) -> None:
    p.add_argument(
        "--strict",
        action="store_true",
        help="refuse (exit 2) a trajectory beyond the joint, speed, voltage or "
        "current limits instead of warning",
    )


def guarded_run(
    cfg, design, motors, *, strict: bool = False, violations=None, meshcat=False
):
    """Checks the limits, then simulates with the divergence guard.

    Args:
        cfg, design, motors: what to run.
        strict: a trajectory beyond a limit is an error, not a warning.
        violations: the limit check's result when the caller has already
            made it (then it is not repeated).
        meshcat: serve a live Meshcat view (localhost) and run at real time.

    Returns:
        ``(results, guard, violations)``: the Results (``partial`` after a
        guard stop), the guard (its ``stop`` says why) and the pre-run
        limit violations.

    Raises:
        ConfigError: with ``strict`` and a trajectory beyond a limit.
    """
    from drake_ff.sim.closed_loop import build_closed_loop, simulate
    from drake_ff.sim.guard import DivergenceGuard
    from drake_ff.sim.limits import check_before_run

    if violations is None:
        violations = check_before_run(cfg, motors, strict=strict)
    from drake_ff.sim.progress import ProgressBar

    extend, viewer = None, None
    if meshcat:
        from drake_ff.output.animation import live_meshcat_extend

        viewer, extend = live_meshcat_extend()
        logging.getLogger("drake_ff").warning("Meshcat live view: %s", viewer.web_url())
    loop = build_closed_loop(cfg, design=design, plant_motors=motors, extend=extend)
    guard = DivergenceGuard(loop)
    with ProgressBar(cfg.simulation.duration, desc=cfg.scenario) as bar:
        results = simulate(
            cfg, loop=loop, monitors=[guard, bar], realtime_rate=1.0 if meshcat else 0.0
        )
    if viewer is not None:
        from drake_ff.output.animation import draw_paths

        draw_paths(viewer, loop, results)
    if results.partial and guard.stop is None:
        # Something else ended the run early; keep its reason.
        guard.stop = {"message": results.info.get("stop_message", "stopped early")}
    return results, guard, violations


def write_run(out, results, cfg, design, guard, violations, motors) -> dict:
    """Writes a complete or a partial run into ``out``; returns summary.json's data.

    A complete run: results.npz and summary.json. A guard-stopped run:
    results_partial.npz and summary.json with ``"partial": true`` and the
    stop's facts under ``"stopped"``. The other kind's stale file from an
    earlier run into the same folder is removed, so that the folder never
    holds a results file that disagrees with its summary.json.
    """
    from drake_ff.output.files import atomic_write_json, atomic_write_npz
    from drake_ff.sim.limits import check_results
    from drake_ff.sim.runs import summary_data

    out = Path(out)
    extra = {
        "limit_warnings": [v.message() for v in violations],
        "limits_exceeded_in_run": [v.message() for v in check_results(results, motors)],
    }
    if results.partial:
        name, stale = PARTIAL_FILE, RESULTS_FILE
        extra["stopped"] = {k: v for k, v in guard.stop.items() if k != "joint_index"}
    else:
        name, stale = RESULTS_FILE, PARTIAL_FILE
    # The stale file goes first: an interruption between the two steps leaves
    # neither file, never a mismatched pair.
    (out / stale).unlink(missing_ok=True)
    atomic_write_npz(out / name, results.arrays())
    summary = summary_data(results, cfg, design, results_file=name, **extra)
    atomic_write_json(out / "summary.json", summary)
    return summary


def run(args) -> int:
    from drake_ff.errors import SimulationError
    from drake_ff.output.files import ensure_dir
    from drake_ff.sim.closed_loop import design_for, motors_for
    from drake_ff.sim.runs import load_design_file

    cfg = config_from_args(args)
    motors = motors_for(cfg)
    design = (
        load_design_file(args.design, motors)
        if args.design
        else design_for(cfg, motors)
    )
    # Everything the user gave is checked before the output folder is made, so
    # bad input leaves nothing behind.
    results, guard, violations = guarded_run(
        cfg, design, motors, strict=args.strict, meshcat=args.meshcat
    )
    out = ensure_dir(args.out)
    summary = write_run(out, results, cfg, design, guard, violations, motors)
    if results.partial:
        raise SimulationError(
            f"{guard.stop['message']}; partial results in {out / PARTIAL_FILE}",
            partial_results=results,
        )
    if args.plots:
        write_plots(out, results, motors)
    errs = summary["max_abs_tracking_error"]
    log.info(
        "%s scenario: max |theta - theta_d| = %s rad; %d steps in %.3f s -> %s",
        cfg.scenario,
        ", ".join(f"{e:.2e}" for e in errs),
        summary["steps"],
        summary["wall_time_s"],
        out,
    )
    return 0


def write_plots(out, results, motors) -> None:
    import matplotlib

    matplotlib.use("Agg")
    from drake_ff.output import plots
    from drake_ff.output.files import atomic_savefig

    for name, fig in plots.run_figures(results, motors).items():
        atomic_savefig(fig, out / name, dpi=120)
        plots.close(fig)
