"""drake-ff report: the paper's kind of report for the configured run, any arm.

The same study as ``drake-ff paper`` (drake_ff.studies.paper.reproduce) on
the configuration's robot, trajectory and controller: the no-load and
with-load runs, the realistic servo (--no-realistic skips it), the figures,
the design and its certificate, the animation, report.md and report.html in
DIR. Where the robot's design file has the 0.1.0 preset (the default
robot's), that design runs beside the configured one (--no-compare skips it).
"""

from __future__ import annotations

from drake_ff.commands._common import add_parser
from drake_ff.commands.paper import add_report_options, run


def register(sub) -> None:
    p = add_parser(
        sub,
        "report",
        "the paper's kind of report (runs, figures, claims) for any configured arm",
        __doc__,
        "drake-ff report --config examples/iiwa14.yaml --out results/iiwa14",
    )
    add_report_options(p)
    p.set_defaults(func=run)
