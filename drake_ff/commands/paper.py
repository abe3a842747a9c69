"""drake-ff paper: reproduce the paper (the main job).

Runs the "no-load" and "paper" scenarios with the default design (or the
configuration's), writes Figs. 2-6 as PNG files, results.npz and summary.json
of each scenario, and report.md, which sets the measured figures beside the
paper's claims.
"""

from __future__ import annotations

import logging

from drake_ff.commands._common import add_config_option, add_parser, config_from_args

log = logging.getLogger("drake_ff")


def register(sub) -> None:
    p = add_parser(
        sub,
        "paper",
        "reproduce the paper's scenarios, figures and claims",
        __doc__,
        "drake-ff paper --out results/paper",
    )
    add_config_option(p)
    p.add_argument("--out", metavar="DIR", required=True, help="output folder")
    p.set_defaults(func=run)


def run(args) -> int:
    from drake_ff import paper
    from drake_ff.io import atomic_write_json, atomic_write_text, ensure_dir
    from drake_ff.runs import write_results

    cfg = config_from_args(args)
    out = ensure_dir(args.out)
    design, motors, results = paper.run_scenarios(cfg)
    for scenario, res in results.items():
        from drake_ff.config import replace

        write_results(out / scenario, res, replace(cfg, scenario=scenario), design)
    figures = paper.write_figures(out, results, motors)
    atomic_write_json(out / "claims.json", paper.claims(design, motors, results))
    atomic_write_text(out / "report.md", paper.report_markdown(design, motors, results, figures))
    worst = max(results["paper"].summary()["max_abs_tracking_error"])
    log.info(
        "paper scenario: max |theta - theta_d| = %.3e rad (paper: %.4f rad); "
        "figures and report.md in %s",
        worst,
        paper.PAPER_ERROR_BOUND,
        out,
    )
    return 0
