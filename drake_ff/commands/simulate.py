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

from drake_ff.commands._common import (
    add_config_option,
    add_parser,
    add_scenario_option,
    add_systems_option,
    config_from_args,
)

log = logging.getLogger("drake_ff")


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
    add_systems_option(p)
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
        "current limits, or a design whose robustness certificate misses its "
        "targets, instead of warning; and exit 4 after a run that misses its "
        "verdict (simulation.error_bound, or a limit exceeded)",
    )


def run(args) -> int:
    from drake_ff.errors import SimulationError
    from drake_ff.files import ensure_dir
    from drake_ff.sim.closed_loop import design_for, nominal_motors
    from drake_ff.sim.runs import (
        PARTIAL_FILE,
        guarded_run,
        load_design_file,
        refuse_unused_sections,
        write_run,
    )

    cfg = config_from_args(args)
    refuse_unused_sections(cfg, "simulate")
    motors = nominal_motors(cfg)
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
            f"{guard.stop['message']}; partial results in {out / PARTIAL_FILE}"
        )
    if args.plots:
        from drake_ff.output.plots import write_run_figures

        write_run_figures(out, results, motors)
    errs = summary["max_abs_tracking_error"]
    log.info(
        "%s: max |theta - theta_d| = %s rad; %d steps in %.3f s -> %s",
        summary["run"],
        ", ".join(f"{e:.2e}" for e in errs),
        summary["steps"],
        summary["wall_time_s"],
        out,
    )
    if args.strict and not summary["verdict"]["ok"]:
        from drake_ff.sim.verdict import MISSED_EXIT

        return MISSED_EXIT
    return 0
