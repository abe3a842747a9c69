"""Options and steps the sub-commands share."""

from __future__ import annotations

import argparse

from drake_ff.config import SCENARIOS, SYSTEM_KINDS, load_config, replace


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


#: Named scenarios beyond the plant kinds: the realistic servo of issue 12
#: (examples/realistic.yaml's deviations and simulation settings applied on
#: top of the configuration).
REALISTIC_SCENARIO = "realistic"


def add_scenario_option(p) -> None:
    p.add_argument(
        "--scenario",
        choices=(*SCENARIOS, REALISTIC_SCENARIO),
        default=None,
        help="override the configuration's scenario; 'realistic': the paper run "
        "on a realistic servo (examples/realistic.yaml)",
    )


def realistic(cfg):
    """``cfg`` with the realistic servo switched on (drake_ff.studies.servo)."""
    from drake_ff.studies.servo import REALISTIC, servo_spec

    return servo_spec(cfg, REALISTIC)


def add_systems_option(p) -> None:
    p.add_argument(
        "--systems",
        choices=SYSTEM_KINDS,
        default=None,
        help="override simulation.systems: the card's motors, trajectory "
        "generator and compensator as compiled C++ blocks or as pure-Python "
        "LeafSystems",
    )


def config_from_args(args):
    cfg = load_config(args.config)
    systems = getattr(args, "systems", None)
    if systems is not None and systems != cfg.simulation.systems:
        cfg = replace(cfg, **{"simulation.systems": systems})
    scenario = getattr(args, "scenario", None)
    if scenario == REALISTIC_SCENARIO:
        return realistic(cfg)
    if scenario is not None and scenario != cfg.scenario:
        cfg = replace(cfg, scenario=scenario)
    return cfg
