"""drake-ff bench: how fast the closed loop runs, against a scipy loop and the floor.

Times, in one run (median of --runs fresh simulations each after a warm-up,
interleaved), the 2 s paper scenario with the continuous compensator at the
configuration's integrator, accuracy and per-step logging, progress bars and
monitors off:

  drake_ff_s        the project's diagram, run by closed_loop.simulate
  scipy_baseline_s  the same equations in numpy under solve_ivp (RK45,
                    rtol 1e-6, atol 1e-8), arm dynamics from the plant
  native_floor_s    the same equations from Drake's C++ blocks, one flat diagram

and reports speedup_vs_scipy, ratio_to_floor, the real-time factor,
max_deviation_rad (of all three from a DOP853 1e-10 reference), the pure-Python
compensator variant's ratio, a derivative-cost profile, how the wall time
grows with the simulated duration (2, 4, 8 s), the integrator accuracy and
the step cap (4, 5, 10 ms: the time, the real-time factor and what a coarser
cap costs in the tracking error's accuracy), and the processor time of one
call of the exported C controller's step (drake-ff export's full sampled
servo; median of 5 loops of 200000 calls).

Per shipped arm (N = 2, 6 and 7 joints, each on its default move): the cost
of one derivative evaluation of the project's diagram and of the arm's own
native floor, and a run of each with their ratio; and each arm's realistic
servo's real-time factor beside the default robot's (as the example
configurations of the servo run them), measured interleaved in the same run.
--no-arms skips them.

Each phase logs one line on stderr as it starts (with the seconds elapsed),
also into a file or a pipe, so a run of about a minute is never silent; -q
hides them.
"""

from __future__ import annotations

import logging
import sys
import time

from drake_ff.commands._common import add_config_option, add_parser, config_from_args


def register(sub) -> None:
    p = add_parser(
        sub,
        "bench",
        "benchmark the closed loop against a scipy loop and Drake's native floor",
        __doc__,
        "drake-ff bench --json > bench.json",
    )
    add_config_option(p)
    p.add_argument("--json", action="store_true", help="print the figures as JSON")
    p.add_argument(
        "--runs",
        type=int,
        default=5,
        metavar="N",
        help="timed runs per figure, median taken (default 5)",
    )
    p.add_argument(
        "--no-scaling",
        action="store_true",
        help="skip the duration, accuracy and step-cap scaling tables",
    )
    p.add_argument(
        "--no-arms",
        action="store_true",
        help="skip the per-arm figures (N = 2, 6, 7) and their servos",
    )
    p.set_defaults(func=run)


def run(args) -> int:
    from drake_ff.files import package_versions, to_json_text
    from drake_ff.output.bench_report import format_report
    from drake_ff.studies.bench import run_bench

    cfg = config_from_args(args)
    log = logging.getLogger("drake_ff")
    start = time.monotonic()

    def say(message):
        log.info("bench [%5.1f s]: %s", time.monotonic() - start, message)

    out = run_bench(
        cfg,
        runs=args.runs,
        scaling=not args.no_scaling,
        arms=not args.no_arms,
        progress=say,
    )
    if args.json:
        out["package_versions"] = package_versions()
        sys.stdout.write(to_json_text(out))
    else:
        print(format_report(out))
    return 0
