"""The paper's results: both scenarios, Figs. 2-6, and the claims checked.

Also the paper's own gains (Tables 1-2, ``models/paper_gains.yaml``) under the
shipped motor parameters: which poles they imply and whether they are stable.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from drake_ff import design as design_mod
from drake_ff.config import Config, replace
from drake_ff.config.loader import read_yaml
from drake_ff.errors import ConfigError, DesignError
from drake_ff.robots.puma560.paths import model_file
from drake_ff.sim.closed_loop import design_for, motors_for, simulate
from drake_ff.sim.runs import limits_of, within_limits

#: The paper's reported bound on the tracking error with load torques [rad].
PAPER_ERROR_BOUND = 0.0014


def run_scenarios(cfg: Config):
    """Runs "no-load" and "paper" with one design; returns (design, {name: Results})."""
    motors = motors_for(cfg)
    design = design_for(cfg, motors)
    results = {}
    for scenario in ("no-load", "paper"):
        c = replace(cfg, scenario=scenario)
        results[scenario] = simulate(c, design=design, plant_motors=motors)
    return design, motors, results


#: The figures of the paper command: file name, scenario, plotter, its
#: arguments. Figs. 2-6 carry the paper's numbers and show what the paper's
#: do (joints 1-3, Fig. 6 all six); the last one is this project's own.
FIGURES = (
    (
        "fig2_tracking_error_no_load.png",
        "no-load",
        "plot_tracking_errors",
        {"number": 2},
    ),
    ("fig3_load_torques.png", "paper", "plot_load_torques", {"number": 3}),
    (
        "fig4_tracking_error_with_load.png",
        "paper",
        "plot_tracking_errors",
        {"number": 4},
    ),
    ("fig5_voltages.png", "paper", "plot_voltages", {"number": 5, "limits": True}),
    ("fig6_output_trajectory.png", "paper", "plot_trajectory", {"number": 6}),
    ("all_joints_tracking_error_with_load.png", "paper", "plot_all_joints_errors", {}),
)


def make_figures(results: dict, motors) -> dict:
    """The paper command's figures as matplotlib figures: {file name: figure}.

    The caller closes them (:func:`drake_ff.output.plots.close`).
    """
    import matplotlib

    matplotlib.use("Agg")
    from drake_ff.output import plots

    made = {}
    for name, scenario, plotter, kwargs in FIGURES:
        kwargs = dict(kwargs)
        if kwargs.pop("limits", False):
            kwargs["limits"] = motors.column("voltage_limit")
        fig, _ = plots.figure_grid(results[scenario], getattr(plots, plotter), **kwargs)
        made[name] = fig
    return made


def write_figures(out: Path, results: dict, motors) -> dict:
    """Figs. 2-6 and the all-joints figure as PNG files; returns {name: name}."""
    from drake_ff.output import plots
    from drake_ff.output.files import atomic_savefig

    made = {}
    for name, fig in make_figures(results, motors).items():
        atomic_savefig(fig, out / name, dpi=120)
        plots.close(fig)
        made[name] = name
    return made


def claims(design, motors, results) -> list[dict]:
    """The paper's claims beside the measured figures."""
    paper, no_load = results["paper"], results["no-load"]
    sp, sn = paper.summary(), no_load.summary()
    lim = limits_of(motors)
    ok = within_limits(paper, motors)
    worst = max(sp["max_abs_tracking_error"])
    return [
        {
            "claim": "with load torques the tracking error stays within about "
            "0.0014 rad (Fig. 4)",
            "paper": PAPER_ERROR_BOUND,
            "measured": worst,
            "per_joint": sp["max_abs_tracking_error"],
            "holds": bool(worst <= PAPER_ERROR_BOUND),
        },
        {
            "claim": "without disturbance the error is the start transient only "
            "(Fig. 2)",
            "paper": None,
            "measured": max(sn["max_abs_tracking_error"]),
            "after_start": max(sn["max_abs_tracking_error_after_start"]),
            "holds": bool(max(sn["max_abs_tracking_error_after_start"]) < 1e-6),
        },
        {
            "claim": "the motor voltages are bounded (Fig. 5)",
            "paper": None,
            "measured": sp["max_abs_voltage"],
            "limit": lim["voltage"].tolist(),
            "holds": bool(all(ok["voltage"])),
        },
        {
            "claim": "currents within the motors' limits (not claimed by the paper)",
            "measured": sp["max_abs_current"],
            "limit": lim["current"].tolist(),
            "holds": bool(all(ok["current"])),
        },
    ]


def report_markdown(design, motors, results, figure_names) -> str:
    """A short report: the measured figures beside the paper's claims."""
    paper, no_load = results["paper"], results["no-load"]
    sp, sn = paper.summary(), no_load.summary()
    lines = [
        "# drake_ff: the paper's results reproduced",
        "",
        "Scenario: all six joints follow eq. (32), a = 0.5 rad, T = 1 s, from "
        f"q = 0 for {paper.t[-1]:.2f} s; initial condition "
        f"'{paper.info.get('initial_condition')}'; integrator "
        f"{paper.info.get('integrator')} at accuracy {paper.info.get('accuracy')}.",
        "Motor parameters: models/puma560_motors.yaml (R, L, the wrist Km and all "
        "limits are assumed; see that file). Gains: the default design "
        f"(p = {design.p}; outer poles per joint "
        + ", ".join(f"{abs(d.outer_poles[0].real):g}" for d in design)
        + " rad/s).",
        "",
        "| joint | max abs error, no load [rad] | max abs error, with load [rad] | "
        "after t >= 0.1 s [rad] | RMS [rad] | max abs voltage [V] | "
        "max abs current [A] |",
        "|---|---|---|---|---|---|---|",
    ]
    for j, d in enumerate(design):
        lines.append(
            f"| {d.name} | {sn['max_abs_tracking_error'][j]:.3e} | "
            f"{sp['max_abs_tracking_error'][j]:.3e} | "
            f"{sp['max_abs_tracking_error_after_start'][j]:.3e} | "
            f"{sp['rms_tracking_error'][j]:.3e} | {sp['max_abs_voltage'][j]:.2f} | "
            f"{sp['max_abs_current'][j]:.3f} |"
        )
    lines += ["", "## The paper's claims", ""]
    for c in claims(design, motors, results):
        verdict = "holds" if c["holds"] else "DOES NOT HOLD"
        measured = c["measured"]
        if isinstance(measured, list):
            measured = ", ".join(f"{v:.3g}" for v in measured)
        elif isinstance(measured, float):
            measured = f"{measured:.3e}"
        lines.append(f"- {c['claim']}: measured {measured} — {verdict}.")
    lines += [
        "",
        "The paper's own gains (Tables 1-2) cannot be checked against these figures "
        "directly: they were tuned for motor parameters the paper does not give. "
        "`drake-ff paper-gains` shows what they imply under the shipped parameters.",
        "",
        "Note: the trajectory takes joint 3 to 1 rad, beyond the PUMA560's +45 "
        "degree limit (0.785 rad); a continuous-time MultibodyPlant does not "
        "enforce joint limits, so the run goes on past it, as in the paper.",
        "",
        "## Figures",
        "",
    ]
    lines += [f"- ![{n}]({n})" for n in figure_names]
    return "\n".join(lines) + "\n"


def paper_tables(literal_joint5: bool = False) -> dict:
    """K and mu of Tables 1-2; joint 5's mu4 corrected unless ``literal_joint5``."""
    data = read_yaml(model_file("paper_gains.yaml"))
    K = np.array(data["K"], dtype=float)
    mu = np.array(data["mu"], dtype=float)
    if mu[4, 3] != data["joint5_mu4_printed"]:
        raise ConfigError(
            f"paper_gains.yaml: mu[4][3] = {mu[4, 3]!r} but joint5_mu4_printed = "
            f"{data['joint5_mu4_printed']!r}; allowed: the printed table value"
        )
    if not literal_joint5:
        mu[4, 3] = data["joint5_mu4_corrected"]
    return {"K": K, "mu": mu, "joint5_mu4": float(mu[4, 3])}


def paper_gains_analysis(motors, *, literal_joint5: bool = False) -> dict:
    """Poles the paper's gains imply under ``motors``, and their stability."""
    tables = paper_tables(literal_joint5)
    joints = []
    for j, m in enumerate(motors):
        d = design_mod.gains_from_table(m, tables["K"][j], tables["mu"][j], p=1)
        joints.append(
            {
                "name": m.name,
                "K": tables["K"][j].tolist(),
                "k0": d.k0,
                "mu": tables["mu"][j].tolist(),
                "inner_poles": [[z.real, z.imag] for z in d.inner_poles],
                "outer_poles": [[z.real, z.imag] for z in d.outer_poles],
                "inner_stable": design_mod.is_stable(d.inner_poles),
                "outer_stable": design_mod.is_stable(d.outer_poles),
                "design": d,
            }
        )
    return {
        "joint5_mu4_used": tables["joint5_mu4"],
        "joint5_mu4_note": "Table 2 prints 10.5 for joint 5's mu4; read as a "
        "misprint for 0.0105" + (" (here: the literal 10.5)" if literal_joint5 else ""),
        "joints": joints,
        "all_stable": all(j["outer_stable"] for j in joints),
    }


def simulate_paper_gains(cfg: Config, analysis: dict):
    """Simulates the paper scenario with the paper's gains (stable ones only)."""
    if not analysis["all_stable"]:
        bad = [j["name"] for j in analysis["joints"] if not j["outer_stable"]]
        raise DesignError(
            "the paper's gains give an unstable outer loop on "
            f"{', '.join(bad)} under the shipped motor parameters; refusing to "
            "simulate them"
        )
    design = design_mod.Design(joints=[j["design"] for j in analysis["joints"]])
    return simulate(cfg, design=design, plant_motors=motors_for(cfg))
