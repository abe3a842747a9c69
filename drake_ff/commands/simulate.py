"""drake-ff simulate: one closed-loop run, written to DIR.

Writes DIR/results.npz (arrays t (N,), q, qd, qdd, q_desired, voltage,
current, load_torque (N x 6), SI units) and DIR/summary.json (per-joint
max/RMS tracking errors [rad], max voltage [V] and current [A], and the
run's integrator, accuracy, steps, wall time, initial condition, versions).
"""

from __future__ import annotations

import logging

from drake_ff.commands._common import (
    add_config_option,
    add_parser,
    add_scenario_option,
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
    p.add_argument("--out", metavar="DIR", required=True, help="output folder")
    p.add_argument("--design", metavar="FILE", help="a design saved by 'drake-ff design --json'")
    p.add_argument("--plots", action="store_true", help="also write PNG figures")
    p.set_defaults(func=run)


def run(args) -> int:
    from drake_ff.closed_loop import design_for, motors_for, simulate
    from drake_ff.io import ensure_dir
    from drake_ff.runs import load_design_file, write_results

    cfg = config_from_args(args)
    out = ensure_dir(args.out)
    motors = motors_for(cfg)
    design = load_design_file(args.design, motors) if args.design else design_for(cfg, motors)
    results = simulate(cfg, design=design, plant_motors=motors)
    summary = write_results(out, results, cfg, design)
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
    from drake_ff import plots
    from drake_ff.io import atomic_savefig

    figures = {
        "tracking_error.png": (plots.plot_all_joints_errors, {"joints": None}),
        "voltage.png": (plots.plot_voltages, {"limits": motors.column("voltage_limit")}),
        "trajectory.png": (plots.plot_trajectory, {}),
        "load_torque.png": (plots.plot_load_torques, {}),
    }
    for name, (fn, kwargs) in figures.items():
        fig, _ = plots.figure_grid(results, fn, **kwargs)
        atomic_savefig(fig, out / name, dpi=120)
        plots.close(fig)
