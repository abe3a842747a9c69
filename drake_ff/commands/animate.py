"""drake-ff animate: record a run in Meshcat and write a standalone HTML page.

``DIR/animation.html`` plays back offline in a browser: the arm's visual
geometry moving as simulated, and the desired (green) and actual (orange)
end-effector paths. ``DIR/animation.json`` holds the run's summary and its
metadata (configuration, package versions, git revision). Re-running into
the same folder replaces both files atomically.
"""

from __future__ import annotations

import argparse
import logging

from drake_ff.commands._common import add_config_option

log = logging.getLogger(__name__)

EPILOG = """examples:
  drake-ff animate --out results/anim          then open results/anim/animation.html
  drake-ff animate --config examples/paper.yaml --out results/anim
"""


def register(sub) -> None:
    p = sub.add_parser(
        "animate",
        help="record the run in Meshcat and write DIR/animation.html",
        description=__doc__,
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    add_config_option(p)
    p.add_argument(
        "--scenario",
        choices=("paper",),
        help="override the configuration's scenario (only 'paper' has an arm)",
    )
    p.add_argument("--out", required=True, metavar="DIR", help="output folder")
    p.set_defaults(func=run)


def run(args) -> int:
    from drake_ff import files as io
    from drake_ff.config import load_config, replace
    from drake_ff.sim.progress import ProgressBar
    from drake_ff.sim.runs import refuse_unused_sections
    from drake_ff.studies.animation import record_animation

    cfg = load_config(args.config)
    if args.scenario:
        cfg = replace(cfg, scenario=args.scenario)
    refuse_unused_sections(cfg, "animate")
    out = io.ensure_dir(args.out)
    with ProgressBar(cfg.simulation.duration, desc="animate") as bar:
        anim = record_animation(cfg, out, monitors=[bar])
    summary = anim.results.summary()
    io.atomic_write_json(
        out / "animation.json",
        {
            "summary": summary,
            "html": anim.html_path.name,
            "html_bytes": anim.html_bytes,
            "metadata": io.run_metadata(cfg, command="animate"),
        },
    )
    err = max(summary["max_abs_tracking_error"])
    print(
        f"wrote {anim.html_path} ({anim.html_bytes / 1e6:.1f} MB; "
        f"max |theta - theta_d| = {err:.3g} rad)"
    )
    return 0
