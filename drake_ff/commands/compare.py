"""drake-ff compare: the paper's compensator against three baselines, one harness.

Runs the robust feedforward compensator, its feedforward branch alone (no mu
loop), computed torque with a PI current loop, and independent-joint PD
voltage control on the configuration's scenario (its ``robustness:`` section
applies to all of them; the sample rate to the paper's compensator only).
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
import dataclasses
import logging

import numpy as np

log = logging.getLogger(__name__)

#: Studies of the realistic servo scenario (drake_ff.studies.servo).
SERVO_STUDIES = ("budget", "friction", "seeds")


def register(sub) -> None:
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


def electrical_energy(res) -> list:
    """Per joint, the energy the amplifier delivers, integral of v i dt [J]."""
    power = res.voltage * res.current
    return np.trapezoid(power, res.t, axis=0).tolist()


def compare(cfg, *, repeats: int = 2000) -> dict:
    """Runs every controller on ``cfg``; returns the comparison data."""
    from drake_ff.robots.puma560.plant import make_plant
    from drake_ff.sim.closed_loop import design_for, motors_for
    from drake_ff.studies.robustness import PAPER_BOUND, run_case
    from drake_ff.systems import baselines

    design = design_for(cfg)
    kind = "actuated" if cfg.scenario == "paper" else "rotors_only"
    ct_plant = make_plant(motors_for(cfg), kind=kind)
    entries, runs = [], {}
    for name in baselines.CONTROLLERS:
        case = run_case(cfg, name, design=design, keep_results=True)
        controller = baselines.make_controller(name, design, model_plant=ct_plant)
        timing = baselines.time_update(controller, len(design), repeats=repeats)
        s = dict(case.summary)
        if case.results is not None:
            s["electrical_energy_j"] = electrical_energy(case.results)
            runs[name] = case.results
        entries.append(
            {
                "name": name,
                "max_error_rad": case.max_error,
                "meets_paper_bound": case.meets_bound,
                "diverged": case.diverged,
                "metrics": s,
                "operations_per_update": baselines.operation_counts(name, design),
                "update_time_s": timing,
                "notes": case.notes,
            }
        )
    gains = {
        "computed_torque": {
            "outer_natural_frequency_rad_s": baselines.CT_BANDWIDTH,
            "outer_damping": 1.0,
            "current_loop_bandwidth_rad_s": baselines.CURRENT_LOOP_BANDWIDTH,
        },
        "pd_voltage": dict(
            zip(
                ("kp_v_per_rad", "kd_v_s_per_rad"),
                (g.tolist() for g in baselines.pd_gains(design)),
                strict=True,
            )
        ),
    }
    return {
        "bound_rad": PAPER_BOUND,
        "scenario": cfg.scenario,
        "controllers": entries,
        "baseline_gains": gains,
        "inverse_dynamics_time_s": baselines.time_inverse_dynamics(
            ct_plant, repeats=repeats
        ),
    }, runs


def compare_realistic(cfg) -> dict:
    """Every controller on the realistic servo; the comparison data."""
    from drake_ff.sim.closed_loop import design_for
    from drake_ff.studies import servo
    from drake_ff.studies.robustness import PAPER_BOUND
    from drake_ff.systems import baselines

    design = design_for(cfg)
    entries, runs = [], {}
    for name in baselines.CONTROLLERS:
        case = servo.run_servo_case(
            cfg, servo.REALISTIC, name, design=design, keep_results=True
        )
        s = dict(case.summary)
        if case.results is not None:
            s["electrical_energy_j"] = electrical_energy(case.results)
            runs[name] = case.results
        entries.append(
            {
                "name": name,
                "max_error_rad": case.max_error,
                "meets_paper_bound": case.meets_bound,
                "diverged": case.diverged,
                "metrics": s,
                "notes": case.notes,
            }
        )
    return {
        "bound_rad": PAPER_BOUND,
        "scenario": "realistic",
        "servo": dataclasses.asdict(servo.REALISTIC),
        "controllers": entries,
    }, runs


def servo_study(cfg, name: str) -> dict:
    """One of :data:`SERVO_STUDIES` on the realistic scenario."""
    from drake_ff.studies import servo

    if name == "budget":
        return servo.effect_budget(cfg)
    if name == "friction":
        return {"rows": servo.friction_study(cfg)}
    return servo.seed_study(cfg)


def format_budget(budget: dict, joint_names) -> str:
    """The effect budget as a Markdown table (max error per joint [rad])."""

    def cells(row):
        if row["diverged"] or row["max_error_per_joint_rad"] is None:
            return ["diverged"] * len(joint_names)
        return [f"{e:.2e}" for e in row["max_error_per_joint_rad"]]

    head = "| case | " + " | ".join(joint_names) + " |"
    lines = [head, "|" + "---|" * (len(joint_names) + 1)]
    lines.append(
        "| realistic (all on) | " + " | ".join(cells(budget["realistic"])) + " |"
    )
    for e in budget["effects"]:
        lines.append(
            f"| without {e['label']} | " + " | ".join(cells(e["without"])) + " |"
        )
    lines.append(
        "| ideal servo (1 kHz, exact samples, nothing else) | "
        + " | ".join(cells(budget["ideal_servo"]))
        + " |"
    )
    lines.append(
        "| ideal continuous (the paper's run) | "
        + " | ".join(cells(budget["ideal_continuous"]))
        + " |"
    )
    for e in budget["effects"]:
        lines.append(f"| only {e['label']} | " + " | ".join(cells(e["alone"])) + " |")
    return "\n".join(lines) + "\n"


def robustness_matrix(cfg) -> dict:
    """Max tracking error [rad] of every controller in every standard case."""
    from drake_ff.sim.closed_loop import design_for
    from drake_ff.studies.robustness import run_case, standard_cases, with_robustness
    from drake_ff.systems import baselines

    design = design_for(cfg)
    out = {}
    for case, fields in standard_cases().items():
        c = with_robustness(cfg, **fields)
        row = {}
        for name in baselines.CONTROLLERS:
            r = run_case(c, name, design=design)
            row[name] = {
                "max_error_rad": r.max_error,
                "max_abs_voltage_v": (
                    max(r.summary["max_abs_voltage"]) if r.summary else None
                ),
                "diverged": r.diverged,
                "notes": r.notes,
            }
        out[case] = {"fields": fields, "controllers": row}
        log.info("case %s done", case)
    return out


def _plots(data, runs, out):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from drake_ff.output.files import atomic_savefig

    names = [e["name"] for e in data["controllers"]]
    metrics = [
        ("max_abs_tracking_error", "max |error| [rad]", True),
        ("rms_tracking_error", "RMS error [rad]", True),
        ("max_abs_voltage", "max |v| [V]", False),
        ("max_abs_current", "max |i| [A]", False),
        ("electrical_energy_j", "energy [J]", False),
    ]
    fig, axes = plt.subplots(1, len(metrics), figsize=(4 * len(metrics), 4))
    width = 0.8 / len(names)
    for ax, (key, label, logy) in zip(axes, metrics, strict=True):
        for k, e in enumerate(data["controllers"]):
            v = e["metrics"].get(key)
            if v is None:
                continue
            ax.bar(np.arange(len(v)) + k * width, v, width, label=e["name"])
        if logy:
            ax.set_yscale("log")
            ax.axhline(data["bound_rad"], color="k", ls="--", lw=1)
        ax.set_title(label)
        ax.set_xlabel("joint")
        ax.set_xticks(np.arange(6) + 0.4, [str(j + 1) for j in range(6)])
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    atomic_savefig(fig, out / "comparison_metrics.png", dpi=110)
    plt.close(fig)
    fig, axes = plt.subplots(len(runs), 1, figsize=(8, 2.4 * len(runs)), sharex=True)
    from drake_ff.output.plots import joint_style

    for ax, (name, res) in zip(np.atleast_1d(axes), runs.items(), strict=True):
        for j in range(res.tracking_error.shape[1]):
            ax.plot(
                res.t,
                res.tracking_error[:, j],
                label=f"joint {j + 1}",
                **joint_style(j),
            )
        ax.set_ylabel("error [rad]")
        ax.set_title(f"{name}: tracking errors theta - theta_d, all six joints")
        ax.grid(True)
        ax.legend(fontsize=7, ncol=3, loc="best")
    np.atleast_1d(axes)[-1].set_xlabel("t [s]")
    fig.tight_layout()
    atomic_savefig(fig, out / "comparison_errors.png", dpi=110)
    plt.close(fig)


def _plot_study(result, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from drake_ff.output.files import atomic_savefig
    from drake_ff.output.text import sig
    from drake_ff.studies.robustness import STUDIES

    pts = np.array(result["points"], dtype=float)
    fig, ax = plt.subplots(figsize=(6, 4))
    finite = np.isfinite(pts[:, 1])
    ax.plot(pts[finite, 0], pts[finite, 1], "o-", label="max |error| of the run")
    bound = result["bound_rad"]
    ax.axhline(bound, color="k", ls="--", label=f"paper's bound {sig(bound)} rad")
    if (~finite).any():
        # Diverged runs have no error to plot; they are marked above every
        # finite point, so no marker sits below a run that did finish.
        top = max([10 * bound, *(3 * pts[finite, 1])])
        ax.plot(
            pts[~finite, 0],
            np.full((~finite).sum(), top),
            "rx",
            markersize=9,
            label="diverged (no finite error)",
        )
    ax.legend(fontsize=8)
    ax.set_yscale("log")
    if STUDIES[result["study"]].log_scale:
        ax.set_xscale("log")
    ax.set_xlabel(result["label"])
    ax.set_ylabel("max |tracking error| [rad]")
    ax.set_title(
        f"{result['study']}: last passing {sig(result['last_passing'])}, "
        f"first failing {sig(result['first_failing'])}"
    )
    ax.grid(True, which="both")
    atomic_savefig(fig, path, dpi=110)
    plt.close(fig)


def run(args) -> int:
    from drake_ff.config import load_config
    from drake_ff.errors import ConfigError
    from drake_ff.output.files import (
        atomic_write_json,
        atomic_write_text,
        ensure_dir,
        run_metadata,
    )
    from drake_ff.studies.robustness import STUDIES, find_breakpoint

    cfg = load_config(args.config)
    cfg.robustness.validate()
    studies, servo_studies = [], []
    for s in args.study:
        if s == "all":
            studies.extend(STUDIES)
        elif s in STUDIES:
            studies.append(s)
        elif s in SERVO_STUDIES:
            servo_studies.append(s)
        else:
            raise ConfigError(
                f"--study {s!r}; allowed: all, {', '.join(STUDIES)}, "
                f"{', '.join(SERVO_STUDIES)}"
            )
    out = ensure_dir(args.out)
    if args.scenario == "realistic":
        data, runs = compare_realistic(cfg)
    else:
        data, runs = compare(cfg, repeats=args.repeats)
    if args.cases:
        data["robustness_cases"] = robustness_matrix(cfg)
    data["metadata"] = run_metadata(cfg)
    atomic_write_json(out / "comparison.json", data)
    _plots(data, runs, out)
    print(controller_table(data))
    if args.cases:
        print()
        print(cases_table(data["robustness_cases"], data["bound_rad"]))
    print(f"all figures: {out / 'comparison.json'}")
    for name in dict.fromkeys(servo_studies):
        from drake_ff.sim.closed_loop import motors_for

        result = servo_study(cfg, name)
        result["metadata"] = run_metadata(cfg)
        atomic_write_json(out / f"servo_{name}.json", result)
        if name == "budget":
            table = format_budget(result, motors_for(cfg).names)
            atomic_write_text(out / "budget.md", table)
            print(table, end="")
        elif name == "seeds":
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
    if studies:
        results = []
        print()
        for name in dict.fromkeys(studies):
            r = find_breakpoint(cfg, name)
            results.append(r)
            _plot_study(r, out / f"study_{name}.png")
            print(study_line(r))
        atomic_write_json(
            out / "breakpoints.json",
            {"studies": results, "metadata": run_metadata(cfg)},
        )
        print(f"all points: {out / 'breakpoints.json'}")
    return 0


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
