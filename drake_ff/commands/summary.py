"""drake-ff summary: build the plants and print the model and the motors."""

from __future__ import annotations

import argparse


def register(sub) -> None:
    p = sub.add_parser(
        "summary",
        help="build the robot's plants and print a summary of model and motors",
        description=__doc__,
        epilog="example:\n  drake-ff summary --motor-file my_motors.yaml",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--motor-file", default=None, help="motor YAML (default: shipped)")
    p.set_defaults(func=run)


def run(args) -> int:
    from drake_ff.robots import make_plant, summary_text
    from drake_ff.robots.motors import load_motors

    motors = load_motors(args.motor_file)
    for kind in ("actuated", "rotors_only", "bare"):
        make_plant(motors, kind=kind)
    print(summary_text(motors))
    return 0
