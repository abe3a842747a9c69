"""Options and steps the sub-commands share."""

from __future__ import annotations

import argparse

from drake_ff.config import SCENARIOS, load_config, replace


def add_parser(sub, name: str, help: str, doc: str, example: str):
    return sub.add_parser(
        name,
        help=help,
        description=doc,
        epilog=f"example:\n  {example}",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )


def add_config_option(p) -> None:
    p.add_argument(
        "--config",
        metavar="FILE",
        default=None,
        help="YAML configuration (default: the paper scenario; see "
        "'drake-ff config --print-defaults')",
    )


def add_scenario_option(p) -> None:
    p.add_argument(
        "--scenario",
        choices=SCENARIOS,
        default=None,
        help="override the configuration's scenario",
    )


def config_from_args(args):
    cfg = load_config(args.config)
    scenario = getattr(args, "scenario", None)
    if scenario is not None and scenario != cfg.scenario:
        cfg = replace(cfg, scenario=scenario)
    return cfg
