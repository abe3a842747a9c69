"""drake-ff compare: the paper's compensator against three baselines, one harness.

Runs the robust feedforward compensator, its feedforward branch alone (no mu
loop), computed torque with a PI current loop, and independent-joint PD
voltage control on the configuration (drake_ff.studies.compare): the
configured controller as configured, the others with their defaults and the
configured pole design; every other section applies to all of them.
Writes ``DIR/comparison.json`` and plots. ``--cases`` adds the standard
robustness matrix (each mismatch alone and all together, friction, saturation,
sampling, noise, estimated acceleration); ``--study`` runs break-point
searches: the worst value of a knob that still meets the paper's 0.0014 rad.

``--scenario realistic`` runs every controller on the real servo of issue 12
instead (1 kHz, one sample of delay, encoder and observer, angle noise, the
motor file's voltage limit, sourced friction, warm motor; the baselines
sampled at the same rate and delay behind the same encoder). ``--study
budget`` is the effect budget of that scenario (each effect off in turn and
alone, max error per joint), ``--study friction`` the plant's friction at
0.5x, 1x, 1.5x with the feedforward on and off, ``--study seeds`` the
realistic scenario for five noise seeds.
"""

from __future__ import annotations

import argparse

# The docstring above is the command's --help. The run itself is
# drake_ff.studies.compare.run_compare; this module parses and prints.


def register(sub) -> None:
    from drake_ff.studies.compare import SERVO_STUDIES
    from drake_ff.studies.robustness import STUDIES

    p = sub.add_parser(
        "compare",
        help="compare the compensator with computed torque, PD and feedforward only",
        description=__doc__,
        epilog=(
            "examples:\n  drake-ff compare --out results/compare\n"
            "  drake-ff compare --out results/compare --cases --study all\n"
            f"studies: {', '.join(STUDIES)}, {', '.join(SERVO_STUDIES)}"
        ),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--config", default=None, help="YAML configuration (default: paper)")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--cases", action="store_true", help="run the robustness matrix")
    p.add_argument(
        "--scenario",
        choices=("ideal", "realistic"),
        default="ideal",
        help="ideal: the configuration as given (default); realistic: the real "
        "servo of issue 12",
    )
    p.add_argument(
        "--strict",
        action="store_true",
        help="refuse (exit 2) a design whose robustness certificate misses its "
        "targets instead of warning",
    )
    p.add_argument(
        "--study",
        action="append",
        default=[],
        metavar="NAME",
        help="a break-point search (repeatable; 'all' for every one)",
    )
    p.add_argument(
        "--repeats",
        type=int,
        default=2000,
        help="control updates timed per controller (default 2000)",
    )
    p.set_defaults(func=run)


def run(args) -> int:
    from drake_ff.config import load_config
    from drake_ff.studies.compare import run_compare

    def show(kind, part):
        if kind == "comparison":
            data = part["data"]
            print(controller_table(data))
            if "robustness_cases" in data:
                print()
                print(cases_table(data["robustness_cases"], data["bound_rad"]))
            print(f"all figures: {part['file']}")
        elif kind == "servo":
            show_servo_study(part)
        elif kind == "breakpoint":
            if not shown_study:
                print()
                shown_study.append(True)
            print(study_line(part))
        elif kind == "breakpoints":
            print(f"all points: {part['file']}")

    shown_study: list = []
    run_compare(
        load_config(args.config),
        args.out,
        scenario=args.scenario,
        cases=args.cases,
        studies=args.study,
        repeats=args.repeats,
        strict=args.strict,
        on_part=show,
    )
    return 0


def show_servo_study(part: dict) -> None:
    """Prints a servo study: the budget's table, or one line per result."""
    result = part["result"]
    if part["name"] == "budget":
        print(part["table"], end="")
    elif part["name"] == "seeds":
        print(
            f"seeds: worst error {result['worst_error_rad']:.3g} rad, "
            f"diverged {result['diverged']}, voltages within limits "
            f"{result['voltages_within_limits']}, currents within limits "
            f"{result['currents_within_limits']}"
        )
    else:
        for r in result["rows"]:
            print(
                f"friction x{r['friction_scale']:g} feedforward "
                f"{'on ' if r['feedforward'] else 'off'}: max error "
                f"{r['max_error_rad']:.3g} rad"
            )


def update_time_text(timing: dict) -> str:
    """One controller update's time: net of fixing its inputs, else the total."""
    from drake_ff.output.text import seconds

    net, total = timing["seconds"], timing["with_input_fixing_s"]
    if net > 0:
        return seconds(net)
    # Fixing the inputs took as long as the whole update: the net time is
    # below what this timing resolves.
    return f"< {seconds(total)}"


def controller_table(data: dict) -> str:
    """The controllers side by side (units in the column names)."""
    from drake_ff.output.text import sig, table

    rows = []
    for e in data["controllers"]:
        m = e["metrics"]
        rows.append(
            [
                e["name"],
                "diverged" if e["diverged"] else sig(e["max_error_rad"]),
                sig(max(m["max_abs_voltage"])) if m.get("max_abs_voltage") else "-",
                sig(max(m["max_abs_current"])) if m.get("max_abs_current") else "-",
                "yes" if e["meets_paper_bound"] else "no",
                str(e["operations_per_update"]["total"])
                if "operations_per_update" in e
                else "-",
                update_time_text(e["update_time_s"]) if "update_time_s" in e else "-",
            ]
        )
    return table(
        [
            "controller",
            "max error [rad]",
            "max |v| [V]",
            "max |i| [A]",
            f"<= {sig(data['bound_rad'])} rad",
            "ops/update",
            "update time",
        ],
        rows,
    )


def cases_table(matrix: dict, bound: float) -> str:
    """The robustness matrix: max tracking error [rad], case by controller."""
    from drake_ff.output.text import sig, table

    controllers = list(next(iter(matrix.values()))["controllers"])
    rows = []
    for case, entry in matrix.items():
        row = [case]
        for name in controllers:
            c = entry["controllers"][name]
            if c["diverged"]:
                row.append("diverged")
            elif c["max_error_rad"] is None:
                row.append("-")
            else:
                mark = "" if c["max_error_rad"] <= bound else " (fails)"
                row.append(sig(c["max_error_rad"]) + mark)
        rows.append(row)
    return (
        f"robustness cases: max tracking error [rad]; fails = above {sig(bound)} rad\n"
        + table(["case", *controllers], rows)
    )


def study_line(result: dict) -> str:
    """One line per study: last passing and first failing value, 3 digits, unit."""
    import re

    from drake_ff.output.text import sig

    unit = re.search(r"\[([^\]]+)\]\s*$", result["label"])
    unit = unit.group(1) if unit else ""
    unit = "x" if unit == "-" else unit
    last, first = result["last_passing"], result["first_failing"]
    last = (
        "none (even the mildest value fails)" if last is None else sig(last, unit=unit)
    )
    first = "none on the grid" if first is None else sig(first, unit=unit)
    return (
        f"study {result['study']} ({result['label']}): last passing {last}, "
        f"first failing {first}"
    )
