"""drake-ff summary: build the plants and print the model and the motors."""

from __future__ import annotations

import argparse


def register(sub) -> None:
    p = sub.add_parser(
        "summary",
        help="build the robot's plants and print a summary of model and motors",
        description=__doc__,
        epilog="example:\n  drake-ff summary --config examples/iiwa14.yaml\n"
        "  drake-ff summary --motor-file my_motors.yaml",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument(
        "--config", default=None, help="configuration whose robot to show (YAML)"
    )
    p.add_argument(
        "--motor-file", default=None, help="motor YAML (default: the robot's own)"
    )
    p.set_defaults(func=run)


def run(args) -> int:
    from drake_ff.config import load_config
    from drake_ff.robots import KINDS, shipped_robots

    robot = load_config(args.config).robot.resolve()
    motors = robot.load_motors(args.motor_file)
    for kind in KINDS:
        robot.make_plant(motors, kind=kind)
    print(robot.summary_text(motors))
    print(f"\nshipped robots (robot.name): {', '.join(shipped_robots())}")
    return 0
