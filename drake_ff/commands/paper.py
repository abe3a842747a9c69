"""drake-ff paper: reproduce the paper (the main job).

Runs the "no-load" and "paper" scenarios with one design, the default (or
the configuration's), then the paper run on a realistic servo (the
sampled compensator at 1 kHz with one sample of delay, a 1000-line encoder
and observer, angle noise, the motor file's voltage limit, the sourced
friction with its feedforward and a warm motor; --no-realistic skips it;
with --systems leaf the two scenarios run the card's LeafSystems and the
realistic one, whose sampled controller has no leaf kind, the compiled ones),
writes Figs. 2-6 as PNG files, results.npz and summary.json
of each scenario, report.md, which sets the measured figures beside the
paper's claims, animation.html (the paper run in Meshcat; --no-animation
skips it) and report.html: one self-contained page to open in a browser, with
the claims, the scenarios side by side, the figures, the design and its
stability margins, and a link to the animation.

Beside the robust default the same runs are made with the 0.1.0 design
(preset paper-rotor-only; the default beside it when that preset is
configured), written to DIR/paper-rotor-only/<scenario>, and the report sets
the two side by side: the claims, the scenarios, the error per joint, two
figures (designs_*.png) and the robustness certificate of each
(certificates.json). --no-compare skips them; a configuration with its own
controller.outer_poles or inertia has no preset to compare with.

Before the runs, each scenario's trajectory is checked against the joint,
speed, voltage and current limits (warnings, or an error with --strict): the
paper's trajectory takes joint 3 to 1 rad, beyond its +45 degree
limit, and this is reported. A run the divergence guard stops is written as
DIR/<scenario>/results_partial.npz with "partial": true in its summary.json;
no figures, claims or report are written then, and the command exits non-zero.
"""

from __future__ import annotations

import logging

from drake_ff.commands._common import (
    add_config_option,
    add_parser,
    add_systems_option,
    config_from_args,
)
from drake_ff.commands.simulate import add_strict_option
from drake_ff.config.bounds import PAPER_BOUND

log = logging.getLogger("drake_ff")


def register(sub) -> None:
    p = add_parser(
        sub,
        "paper",
        "reproduce the paper's scenarios, figures and claims",
        __doc__,
        "drake-ff paper --out results/paper",
    )
    add_report_options(p)


def add_report_options(p) -> None:
    """The options of ``paper`` and ``report`` (one study, two names)."""
    add_config_option(p)
    add_systems_option(p)
    p.add_argument("--out", metavar="DIR", required=True, help="output folder")
    add_strict_option(p)
    p.add_argument(
        "--no-realistic",
        action="store_true",
        help="skip the realistic servo scenario (1 kHz, delay, encoder, "
        "friction, warm motor) and its report column",
    )
    p.add_argument(
        "--no-animation",
        action="store_true",
        help="do not record DIR/animation.html (saves a run and 2-3 MB)",
    )
    p.add_argument(
        "--no-compare",
        action="store_true",
        help="do not run the 0.1.0 design (preset paper-rotor-only, where the "
        "robot's design file has it) beside the configured one",
    )
    p.set_defaults(func=run)


def run(args) -> int:
    from drake_ff.studies import paper

    done = paper.reproduce(
        config_from_args(args),
        args.out,
        strict=args.strict,
        realistic=not args.no_realistic,
        animation=not args.no_animation,
        compare=not args.no_compare,
    )
    log.info(
        "paper scenario: max |theta - theta_d| = %.3e rad (paper: %.4f rad); open %s",
        done["worst"],
        PAPER_BOUND,
        done["out"] / "report.html",
    )
    if args.strict and not all(v["ok"] for v in done["verdicts"].values()):
        from drake_ff.sim.verdict import MISSED_EXIT

        return MISSED_EXIT
    return 0
