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


#: Named scenarios beyond the plant kinds: the realistic sampled servo
#: (examples/realistic.yaml's deviations and simulation settings applied on
#: top of the configuration).
REALISTIC_SCENARIO = "realistic"


def add_scenario_option(p) -> None:
    p.add_argument(
        "--scenario",
        choices=(*SCENARIOS, REALISTIC_SCENARIO),
        default=None,
        help="the base the configuration overrides field by field: 'no-load' "
        "or 'paper' (robot.plant), 'realistic' (the run on a realistic servo, "
        "examples/realistic.yaml)",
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


def scenario_base(scenario: str | None):
    """The function that makes ``--scenario NAME``'s base of a robot's
    default specification (None without a scenario); the configuration file
    then overrides it field by field."""
    if scenario is None:
        return None
    if scenario == REALISTIC_SCENARIO:
        return realistic
    return lambda cfg: replace(cfg, scenario=scenario)


def config_from_args(args):
    """The configuration of ``--config`` on the base of ``--scenario``; then
    ``--systems``, an option given on the command line, over both."""
    cfg = load_config(
        args.config, scenario=scenario_base(getattr(args, "scenario", None))
    )
    systems = getattr(args, "systems", None)
    if systems is not None and systems != cfg.simulation.systems:
        cfg = replace(cfg, **{"simulation.systems": systems})
    return cfg
