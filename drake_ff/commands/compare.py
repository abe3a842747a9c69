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

``--scenario realistic`` runs every controller on the realistic sampled
servo instead (1 kHz, one sample of delay, encoder and observer, angle noise, the
motor file's voltage limit, sourced friction, warm motor; the baselines
sampled at the same rate and delay behind the same encoder). ``--study
budget`` is the effect budget of that scenario (each effect off in turn and
alone, max error per joint), ``--study friction`` the plant's friction at
0.5x, 1x, 1.5x with the feedforward on and off, ``--study seeds`` the
realistic scenario for five noise seeds.

``--presets robust,paper-rotor-only`` runs all of it once per design preset
(here the robust default and the 0.1.0 design) into ``DIR/<preset>/`` and
then prints and writes (``DIR/presets.json``) the presets side by side: each
controller's max error and current, each robustness case and each break
point of the paper's controller.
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
            "  drake-ff compare --out results/compare --presets "
            "robust,paper-rotor-only\n"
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
        "sampled servo (1 kHz, encoder and observer, limits, friction)",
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
        "--presets",
        default=None,
        metavar="A,B",
        help="run everything once per design preset (e.g. robust,paper-rotor-only: "
        "the robust default and the 0.1.0 design) into DIR/<preset>/, then set "
        "them side by side (DIR/presets.json)",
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
        elif kind == "preset":
            # Each preset's run prints as a run alone would, under its name.
            if presets_seen:
                print()
            presets_seen.append(part["name"])
            shown_study.clear()
            print(f"preset {part['name']}:")
        elif kind == "presets":
            print()
            print(presets_tables(part["data"]))
            print(f"side by side: {part['file']}")

    shown_study: list = []
    presets_seen: list = []
    run_compare(
        load_config(args.config),
        args.out,
        scenario=args.scenario,
        cases=args.cases,
        studies=args.study,
        repeats=args.repeats,
        strict=args.strict,
        on_part=show,
        presets=presets_arg(args.presets),
    )
    return 0


def presets_arg(text) -> tuple:
    """``--presets A,B`` as a tuple of names (empty: the configured design)."""
    from drake_ff.errors import ConfigError

    if text is None:
        return ()
    names = tuple(n.strip() for n in text.split(","))
    if len(names) < 2 or not all(names):
        raise ConfigError(
            f"--presets {text!r}; allowed: two or more preset names separated by "
            "commas, e.g. robust,paper-rotor-only"
        )
    return names


def presets_tables(side: dict) -> str:
    """The presets side by side: controllers, cases and break points."""
    from drake_ff.output.text import sig, table

    names = side["presets"]

    def error(e):
        if e is None:
            return "-"
        if e["diverged"]:
            return "diverged"
        return sig(e["max_error_rad"])

    rows = []
    for controller, per in side["controllers"].items():
        row = [controller]
        row += [error(per.get(n)) for n in names]
        row += [sig((per.get(n) or {}).get("max_abs_current")) for n in names]
        rows.append(row)
    parts = [
        "presets side by side: max tracking error [rad] and max |i| [A]\n"
        + table(
            ["controller"]
            + [f"error: {n}" for n in names]
            + [f"max |i|: {n}" for n in names],
            rows,
        )
    ]
    bound = side["bound_rad"]
    if side.get("cases"):
        rows = []
        for case, per in side["cases"].items():
            cells = []
            for n in names:
                v = per.get(n)
                cells.append(
                    "diverged"
                    if v is None
                    else sig(v) + ("" if v <= bound else " (fails)")
                )
            rows.append([case, *cells])
        parts.append(
            f"robustness cases, {side['controller_of_cases']}: max tracking error "
            f"[rad]; fails = above {sig(bound)} rad\n" + table(["case", *names], rows)
        )
    if side.get("breakpoints"):
        rows = []
        for study, per in side["breakpoints"].items():
            unit = study_unit(per["label"])
            cells = []
            for n in names:
                b = per.get(n) or {}
                last, first = b.get("last_passing"), b.get("first_failing")
                cells.append(
                    f"{sig(last, unit=unit)} / "
                    + ("none on the grid" if first is None else sig(first, unit=unit))
                )
            rows.append([study, *cells])
        parts.append(
            "break points: last passing / first failing value\n"
            + table(["study", *names], rows)
        )
    return "\n\n".join(parts)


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
    from drake_ff.output.text import sig

    unit = study_unit(result["label"])
    last, first = result["last_passing"], result["first_failing"]
    last = (
        "none (even the mildest value fails)" if last is None else sig(last, unit=unit)
    )
    first = "none on the grid" if first is None else sig(first, unit=unit)
    return (
        f"study {result['study']} ({result['label']}): last passing {last}, "
        f"first failing {first}"
    )


def study_unit(label: str) -> str:
    """The unit of a study's label ("... [rad]"), "x" for a factor ("[-]")."""
    import re

    unit = re.search(r"\[([^\]]+)\]\s*$", label)
    unit = unit.group(1) if unit else ""
    return "x" if unit == "-" else unit
