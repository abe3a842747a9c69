"""drake-ff export: the sampled compensator as dependency-free C99, with its proof.

Writes DIR/drake_ff_controller.h and .c (C99, only <math.h>, no allocation,
no modifiable globals: a state struct, drake_ff_init for the held start,
drake_ff_step for one sample of all joints), DIR/controller.json (the same
law as matrices and parameters, with a schema version), DIR/test_vectors.csv
(every sample of the Drake simulation of the configured scenario: the inputs
the Drake compensator read and the voltages it computed), DIR/check_vectors.c
(replays them) and DIR/README.md (how to call it, units, what to set on the
hardware).

The configuration must be sampled (deviations.sampling.rate > 0). The design
must give a stable sampled loop and be certified; --allow-uncertified
exports anyway and writes why into the header. DIR must be new, empty, or
written by an earlier export. With a C compiler (CC or cc), the code is
compiled with -std=c99 -Wall -Wextra -Werror -pedantic and replayed on the
vectors; the measured difference is printed and written into the header.
"""

from __future__ import annotations

import sys

from drake_ff.commands._common import (
    add_config_option,
    add_parser,
    add_scenario_option,
    config_from_args,
)


def register(sub) -> None:
    p = add_parser(
        sub,
        "export",
        "export the sampled compensator as C99 with test vectors and a proof",
        __doc__,
        "drake-ff export --scenario realistic --out results/controller "
        "--allow-uncertified",
    )
    add_config_option(p)
    add_scenario_option(p)
    p.add_argument("--out", metavar="DIR", required=True, help="output folder")
    p.add_argument(
        "--design", metavar="FILE", help="a design saved by 'drake-ff design --json'"
    )
    p.add_argument(
        "--allow-uncertified",
        action="store_true",
        help="export a design that is unstable or not certified (the reason is "
        "written at the top of the generated header)",
    )
    p.add_argument(
        "--no-check",
        action="store_true",
        help="do not compile and replay the test vectors",
    )
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(func=run)


def run(args) -> int:
    from drake_ff.files import to_json_text

    cfg = config_from_args(args)
    design = None
    if args.design:
        from drake_ff.sim.closed_loop import nominal_motors
        from drake_ff.sim.runs import load_design_file

        design = load_design_file(args.design, nominal_motors(cfg))
    from drake_ff.export.writer import export_folder

    summary = export_folder(
        cfg,
        args.out,
        design=design,
        allow_uncertified=args.allow_uncertified,
        check=not args.no_check,
    )
    if args.json:
        sys.stdout.write(to_json_text(summary))
        return 0
    f = summary["flops_per_step"]
    print(f"exported to {summary['out']}: {', '.join(summary['files'])}")
    print(
        f"sample period {summary['sample_period_s']:g} s, {summary['rows']} test "
        f"vectors, {f['total']} floating-point operations per step"
    )
    c = summary["open_loop_check"]
    if c is None:
        print("open-loop check: not run (no C compiler, or --no-check)")
    else:
        print(
            f"open-loop check ({c['compiler']}): {c['differing']} of "
            f"{c['rows']} samples' voltages differ, largest relative difference "
            f"{c['max_rel_diff']:.3g}"
        )
    if summary["allow_uncertified"]:
        print(
            "WARNING: exported with --allow-uncertified: "
            + "; ".join(summary["certification"]["reasons"]),
            file=sys.stderr,
        )
    return 0 if c is None or c["max_rel_diff"] <= 1e-12 else 1
