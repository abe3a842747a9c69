"""drake-ff sweep: a Monte Carlo sweep of the closed loop.

Draws N samples of the perturbed system (motor parameters, link masses,
payload, initial offsets; distributions in the configuration's sweep:
section, see examples/sweep.yaml), simulates each with the controller
designed for the nominal motors, and writes DIR/samples.csv (a plain CSV
file, column names first, one row per sample, written as each finishes;
pandas.read_csv reads it as it is), DIR/sweep.json (the seed, the
configuration and its hash, the package versions), DIR/summary.json
(statistics, fraction within the error bound) and DIR/histograms.png.

Samples run on the local cores (--workers, default all) or, with
--scheduler, on a Dask cluster. Re-running with the same DIR, configuration
and seed completes only the missing samples; another configuration or seed
is refused unless --force. The summary and the histograms always describe
every row of samples.csv, also after a re-run with a smaller --samples. The
same seed gives the same rows whatever the workers or the scheduler.
"""

from __future__ import annotations

import logging

from drake_ff.commands._common import add_config_option, add_parser, config_from_args

log = logging.getLogger("drake_ff")


def register(sub) -> None:
    p = add_parser(
        sub,
        "sweep",
        "Monte Carlo sweep: samples.csv, sweep.json, summary.json, histograms",
        __doc__,
        "drake-ff sweep --samples 1000 --seed 1 --out results/sweep "
        "--config examples/sweep.yaml",
    )
    add_config_option(p)
    p.add_argument("--samples", type=int, required=True, metavar="N", help="samples")
    p.add_argument("--seed", type=int, default=0, metavar="S", help="seed (default 0)")
    p.add_argument("--out", metavar="DIR", required=True, help="output folder")
    p.add_argument(
        "--workers",
        type=int,
        default=None,
        metavar="K",
        help="local worker processes (default: the number of cores; 1 = serial)",
    )
    p.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        default=None,
        help="run on the Dask cluster of this scheduler (e.g. tcp://10.0.0.5:8786)",
    )
    p.add_argument(
        "--force",
        action="store_true",
        help="start over when DIR holds another configuration's or seed's samples",
    )
    p.add_argument("--no-plots", action="store_true", help="skip the histograms")
    p.add_argument(
        "--strict",
        action="store_true",
        help="refuse (exit 2) a design whose robustness certificate misses its "
        "targets instead of warning, and exit 4 when the sweep misses its "
        "verdict (a sample outside simulation.error_bound over the whole run, "
        "or above a motor limit)",
    )
    p.set_defaults(func=run)


def run(args) -> int:
    from drake_ff.studies.sweep import run_sweep

    cfg = config_from_args(args)
    from drake_ff.sim.certificate import pre_run_check
    from drake_ff.sim.closed_loop import design_for, nominal_motors

    motors = nominal_motors(cfg)
    pre_run_check(cfg, design_for(cfg, motors), motors, strict=args.strict)
    s = run_sweep(
        cfg,
        samples=args.samples,
        seed=args.seed,
        out=args.out,
        workers=args.workers,
        scheduler=args.scheduler,
        force=args.force,
        plots=not args.no_plots,
    )
    within = s["fraction_within_bound"]
    counts = s["status_counts"]
    excess = s["limit_excesses"]
    worst = s["worst_error_rad"]
    log.info(
        "%d samples (%d computed now in %.1f s): %d ok, %d diverged, %d failed; "
        "worst error %s rad; within %.4g rad: %.1f %% over the whole run, "
        "%.1f %% after the start; %d above a motor limit (voltage %d, current "
        "%d, speed %d) -> %s",
        s["samples"],
        s["wall"]["computed_now"],
        s["wall"]["wall_total_s"],
        counts["ok"],
        counts["diverged"],
        counts["failed"],
        "n/a" if worst is None else f"{worst:.3g}",
        s["error_bound_rad"],
        100.0 * (within["whole_run"] or 0.0),
        100.0 * (within["after_start"] or 0.0),
        excess["samples"],
        excess["voltage"],
        excess["current"],
        excess["speed"],
        args.out,
    )
    if not s["verdict"]["ok"]:
        log.warning(
            "verdict: the sweep missed: %d of %d samples outside %.4g rad over the "
            "whole run, %d above a motor limit",
            s["samples"] - round((within["whole_run"] or 0.0) * s["samples"]),
            s["samples"],
            s["error_bound_rad"],
            excess["samples"],
        )
        if args.strict:
            from drake_ff.sim.verdict import MISSED_EXIT

            return MISSED_EXIT
    return 0
