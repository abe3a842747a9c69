"""The paper's results: both scenarios, Figs. 2-6, and the claims checked.

Also the paper's own gains (Tables 1-2, ``models/paper_gains.yaml``) under the
shipped motor parameters: which poles they imply and whether they are stable.
"""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np

from drake_ff import design as design_mod
from drake_ff.config import Config
from drake_ff.config.loader import read_yaml
from drake_ff.errors import ConfigError, DesignError
from drake_ff.robots import model_file
from drake_ff.sim.closed_loop import simulate
from drake_ff.sim.runs import limits_of, within_limits

log = logging.getLogger("drake_ff")

#: The scenarios the paper shows, in the order :func:`reproduce` runs them.
SCENARIOS = ("no-load", "paper")

#: The paper's reported bound on the tracking error with load torques [rad].
PAPER_ERROR_BOUND = 0.0014


def without_arm(cfg: Config) -> Config:
    """``cfg`` on the rotors alone (the no-load scenario, Fig. 2).

    The arm's deviations (link masses, payload) have nothing to act on there
    and are reset; they apply to the paper run.
    """
    import dataclasses

    from drake_ff.config import replace

    dev = cfg.deviations
    dev = dataclasses.replace(
        dev,
        mismatch=dataclasses.replace(dev.mismatch, mass_scale=1.0),
        payload=dataclasses.replace(dev.payload, mass=0.0),
    )
    return replace(dataclasses.replace(cfg, deviations=dev), scenario="no-load")


def run_scenarios(cfg: Config):
    """Runs both plant kinds ("no-load", "paper"), no guard.

    Each scenario runs its own design (drake_ff.sim.factories.design_for):
    the same poles, on the inertia of that scenario's plant (the rotors alone
    for "no-load", the paper's Fig. 2; rotor plus the arm's mean for "paper"
    with the default design inertia).

    Returns:
        ``(paper design, motors, {scenario: Results})``.
    """
    from drake_ff.sim.factories import design_for, nominal_motors

    motors = nominal_motors(cfg)
    results, design = {}, None
    for scenario in ("no-load", "paper"):
        c = without_arm(cfg) if scenario == "no-load" else cfg
        design = design_for(c, motors)
        results[scenario] = simulate(c, design=design)
    return design, motors, results


#: The figures of the paper command: file name, scenario, plotter, its
#: arguments. Figs. 2-6 carry the paper's numbers and show what the paper's
#: do (joints 1-3, Fig. 6 every joint); the last one is this project's own.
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
    # The same run on the real servo (issue 12), when the report has it.
    (
        "realistic_tracking_error.png",
        "realistic",
        "plot_all_joints_errors",
        {},
    ),
    (
        "realistic_voltages.png",
        "realistic",
        "plot_voltages",
        {"limits": True},
    ),
)

#: The scenario of the real servo (drake_ff.studies.servo.REALISTIC), a
#: column of the report beside the ideal one when the paper command runs it.
REALISTIC = "realistic"


def make_figures(results: dict, motors) -> dict:
    """The paper command's figures as matplotlib figures: {file name: figure}.

    The caller closes them (:func:`drake_ff.output.plots.close`).
    """
    import matplotlib

    matplotlib.use("Agg")
    from drake_ff.output import plots

    made = {}
    for name, scenario, plotter, kwargs in FIGURES:
        if scenario not in results:
            continue
        kwargs = dict(kwargs)
        if kwargs.pop("limits", False):
            kwargs["limits"] = motors.column("voltage_limit")
        fig, _ = plots.figure_grid(results[scenario], getattr(plots, plotter), **kwargs)
        made[name] = fig
    return made


def figure_caption(fig) -> str:
    """A figure's title: its suptitle, else its first axes' title."""
    if fig._suptitle is not None:
        return fig._suptitle.get_text()
    return fig.axes[0].get_title()


def write_figures(out: Path, results: dict, motors) -> dict:
    """Figs. 2-6 and the all-joints figure as PNG files.

    Returns:
        {file name: {"caption": the figure's title, "png": the PNG bytes}},
        in the order of ``FIGURES`` (report.html embeds the same bytes).
    """
    from drake_ff.output import plots
    from drake_ff.output.files import atomic_write_bytes
    from drake_ff.output.report import png_of

    made = {}
    for name, fig in make_figures(results, motors).items():
        png = png_of(fig, dpi=120)
        atomic_write_bytes(out / name, png)
        made[name] = {"caption": figure_caption(fig), "png": png}
        plots.close(fig)
    return made


def report_html(
    design,
    motors,
    results: dict,
    figures: dict,
    *,
    animation=None,
    margins=None,
    cfg=None,
) -> str:
    """report.html: the claims, the scenarios, the figures, the design, margins.

    Args:
        figures: as :func:`write_figures` returns.
        animation, margins, cfg: as for :func:`report_sections`.
    """
    from drake_ff.output.files import git_revision, package_versions
    from drake_ff.output.report import render

    versions = package_versions()
    meta = ", ".join(
        f"{k} {versions[k]}" for k in ("drake_ff", "drake") if versions.get(k)
    )
    revision = git_revision()
    if revision:
        meta += f"; git {revision[:12]}"
    sections = report_sections(
        design,
        motors,
        results,
        {f["caption"]: f["png"] for f in figures.values()},
        animation=animation,
        margins=margins,
        cfg=cfg,
    )
    return render("drake_ff: the paper's results reproduced", sections, meta=meta)


def _claims_of(paper, no_load, motors) -> list[dict]:
    """The paper's claims measured on one scenario (``no_load`` may be None)."""
    sp = paper.summary()
    lim = limits_of(motors)
    ok = within_limits(paper, motors)
    worst = max(sp["max_abs_tracking_error"])
    rows = [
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
            "measured": None,
            "holds": None,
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
    if no_load is not None:
        sn = no_load.summary()
        rows[1] |= {
            "measured": max(sn["max_abs_tracking_error"]),
            "after_start": max(sn["max_abs_tracking_error_after_start"]),
            "holds": bool(max(sn["max_abs_tracking_error_after_start"]) < 1e-6),
        }
    return rows


def claims(design, motors, results) -> list[dict]:
    """The paper's claims beside the measured figures.

    With a ``"realistic"`` entry in ``results`` (the real servo of issue 12)
    every claim also carries ``"realistic": {"measured", "holds", ...}``
    measured on it (no-load is not run on the servo: None there).
    """
    rows = _claims_of(results["paper"], results["no-load"], motors)
    if REALISTIC in results:
        for row, real in zip(
            rows, _claims_of(results[REALISTIC], None, motors), strict=True
        ):
            row["realistic"] = {
                k: real.get(k) for k in ("measured", "per_joint", "holds")
            }
    return rows


def report_markdown(design, motors, results, figure_names, cfg=None) -> str:
    """A short report: the measured figures beside the paper's claims."""
    paper, no_load = results["paper"], results["no-load"]
    sp, sn = paper.summary(), no_load.summary()
    lines = [
        "# drake_ff: the paper's results reproduced",
        "",
        f"Scenario: {trajectory_text(cfg)}, from theta_d(0) for "
        f"{paper.t[-1]:.2f} s; initial condition "
        f"'{paper.info.get('initial_condition')}'; integrator "
        f"{paper.info.get('integrator')} at accuracy {paper.info.get('accuracy')}.",
        f"{motor_text(cfg)} Gains: the configured design "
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

    def shown(measured):
        if isinstance(measured, list):
            return ", ".join(f"{v:.3g}" for v in measured)
        if isinstance(measured, float):
            return f"{measured:.3e}"
        return str(measured)

    for c in claims(design, motors, results):
        verdict = "holds" if c["holds"] else "DOES NOT HOLD"
        line = f"- {c['claim']}: measured {shown(c['measured'])} — {verdict}"
        real = c.get("realistic")
        if real is not None and real["measured"] is not None:
            rv = "holds" if real["holds"] else "DOES NOT HOLD"
            line += f"; realistic servo: {shown(real['measured'])} — {rv}"
        lines.append(line + ".")
    lines += [
        "",
        "The paper's own gains (Tables 1-2) cannot be checked against these figures "
        "directly: they were tuned for motor parameters the paper does not give. "
        "`drake-ff paper-gains` shows what they imply under the shipped parameters.",
        "",
        "Note: a continuous-time MultibodyPlant does not enforce joint limits, "
        "so a run goes on past them, as in the paper (whose trajectory takes "
        "joint 3 to 1 rad, past its +45 degree limit); the limit checks' "
        "findings are in each scenario's summary.json (limit_warnings).",
        "",
        "## Figures",
        "",
    ]
    lines += [f"- ![{n}]({n})" for n in figure_names]
    return "\n".join(lines) + "\n"


#: Rows of the scenario table: (label, summary key, unit).
SCENARIO_ROWS = (
    ("max |theta - theta_d|", "max_abs_tracking_error", "rad"),
    ("max |theta - theta_d|, t >= 0.1 s", "max_abs_tracking_error_after_start", "rad"),
    ("RMS tracking error", "rms_tracking_error", "rad"),
    ("max |v|", "max_abs_voltage", "V"),
    ("max |i|", "max_abs_current", "A"),
)


def _claim_rows(claims_list) -> tuple[list, list]:
    """Rows of the claims table; a realistic-servo column when claims have it."""
    real = any("realistic" in c for c in claims_list)

    def worst(measured):
        if isinstance(measured, list):
            return max(measured), "max over the joints"
        return measured, ""

    def verdict(holds):
        return "-" if holds is None else ("holds" if holds else "does not hold")

    rows, verdicts = [], []
    for c in claims_list:
        measured, what = worst(c["measured"])
        row = [c["claim"], c.get("paper"), measured]
        holds = [c["holds"]]
        if real:
            r = c.get("realistic") or {}
            row.append(worst(r.get("measured"))[0])
            holds.append(r.get("holds"))
        row += [c.get("limit") and max(c["limit"]), what]
        row.append(" / ".join(verdict(h) for h in holds))
        rows.append(row)
        known = [h for h in holds if h is not None]
        verdicts.append(bool(all(known)) if known else None)
    return rows, verdicts


def claim_columns(claims_list) -> list[str]:
    """Column names of :func:`_claim_rows`' table."""
    if any("realistic" in c for c in claims_list):
        return [
            "claim",
            "paper",
            "measured (ideal)",
            "measured (realistic servo)",
            "limit",
            "",
            "verdict (ideal / realistic)",
        ]
    return ["claim", "paper", "measured", "limit", "", "verdict"]


def scenario_table(results: dict) -> dict:
    """The worst joint of each figure, one column per scenario (``results``' order)."""
    summaries = {name: res.summary() for name, res in results.items()}
    rows = []
    for label, key, unit in SCENARIO_ROWS:
        values = [summaries[n][key] for n in results]
        rows.append(
            [f"{label} [{unit}], worst joint", *(max(v) if v else None for v in values)]
        )
    rows.append(["integrator steps", *(summaries[n]["steps"] for n in results)])
    rows.append(["wall time [s]", *(summaries[n]["wall_time_s"] for n in results)])
    return {"columns": ["", *results], "rows": rows}


def joint_error_table(results: dict, joint_names) -> dict:
    """Max |theta - theta_d| [rad] per joint, one column per scenario."""
    errors = {n: res.summary()["max_abs_tracking_error"] for n, res in results.items()}
    return {
        "columns": ["joint", *(f"{n}: max |theta - theta_d| [rad]" for n in results)],
        "rows": [
            [joint, *(errors[n][j] for n in results)]
            for j, joint in enumerate(joint_names)
        ],
    }


def design_table(design) -> dict:
    """Poles and gains of every joint."""
    rows = []
    for d in design:
        rows.append(
            [
                d.name,
                d.p,
                _poles_text(d.outer_poles),
                _poles_text(d.inner_poles),
                [float(v) for v in np.ravel(d.K)],
                float(d.k0),
                [float(v) for v in np.ravel(d.mu)],
            ]
        )
    return {
        "columns": [
            "joint",
            "p",
            "outer poles [1/s]",
            "inner poles [1/s]",
            "K",
            "k0",
            "mu",
        ],
        "rows": rows,
    }


def _poles_text(poles) -> str:
    """Poles as "4 x -300" for repeated ones, else listed."""
    poles = np.asarray(poles, complex)
    parts = []
    for z in sorted(set(np.round(poles, 6).tolist()), key=lambda z: (z.real, z.imag)):
        count = int(np.sum(np.isclose(poles, z, rtol=1e-6, atol=0)))
        text = f"{z.real:.4g}" if abs(z.imag) < 1e-9 else f"{z.real:.4g}{z.imag:+.4g}j"
        parts.append(f"{count} x {text}" if count > 1 else text)
    return ", ".join(parts)


def margins_table(margins_rotors, margins_arm) -> dict:
    """Continuous-loop margins per joint, rotors only and with the arm at rest."""
    rows = []
    for a, b in zip(margins_rotors, margins_arm, strict=True):
        ca, cb = a["cases"][0], b["cases"][0]
        rows.append(
            [
                a["name"],
                ca["phase_margin_deg"],
                ca["upper_gain_margin_db"],
                ca["lower_gain_margin_db"],
                ca["delay_margin_s"] and 1e3 * ca["delay_margin_s"],
                cb["phase_margin_deg"],
                cb["upper_gain_margin_db"],
                cb["lower_gain_margin_db"],
            ]
        )
    return {
        "columns": [
            "joint",
            "PM [deg]",
            "upper GM [dB]",
            "lower GM [dB]",
            "delay margin [ms]",
            "PM with arm [deg]",
            "upper GM with arm [dB]",
            "lower GM with arm [dB]",
        ],
        "rows": rows,
    }


def _values_text(values, unit: str) -> str:
    values = [float(v) for v in values]
    if len(set(values)) == 1:
        return f"{values[0]:g} {unit} on every joint"
    return "[" + ", ".join(f"{v:g}" for v in values) + f"] {unit}"


def trajectory_text(cfg) -> str:
    """What the joints follow, in words (the configuration's trajectory)."""
    from drake_ff.config.spec import PaperCosine

    tr = getattr(cfg, "trajectory", None)
    if isinstance(tr, PaperCosine):
        return (
            "The joints follow eq. (32), theta_d = a (1 - cos(pi t / T)), with a = "
            f"{_values_text(tr.amplitude, 'rad')} and T = "
            f"{_values_text(tr.period, 's')}"
        )
    if tr is None:
        return "The joints follow the configured trajectory"
    return f"The joints follow a {type(tr).__name__} trajectory (the configuration's)"


def motor_text(cfg) -> str:
    """Which motor file, and what in the shipped one is assumed."""
    path = getattr(getattr(cfg, "robot", None), "motor_file", "") if cfg else ""
    if path:
        return f"Motor parameters: {path}."
    from drake_ff.robots import default_motor_file

    return (
        f"Motor parameters: models/{default_motor_file().name} (R, L, the wrist "
        "Km and all limits are assumed)."
    )


def report_sections(
    design,
    motors,
    results: dict,
    figures: dict,
    *,
    animation=None,
    margins=None,
    cfg=None,
) -> list[dict]:
    """The sections of report.html (see :mod:`drake_ff.output.report`).

    Args:
        design, motors, results: as for :func:`claims`; ``results`` may hold
            any scenarios (each becomes a column of the scenario table).
        figures: {caption: PNG bytes}, in the order shown.
        animation: file name of the animation page beside the report, or a
            one-line reason why there is none.
        margins: ``(rotors only, with the arm at rest)`` from
            :func:`drake_ff.studies.analysis.margins`, or None to compute them.
        cfg: the configuration that ran (for the trajectory and motor file
            named in the text); None: described generically.
    """
    if margins is None:
        from drake_ff.studies import analysis

        margins = (
            analysis.margins(design, sample_rates=()),
            analysis.margins(
                design,
                sample_rates=(),
                extra_inertia=analysis.arm_inertia_at_rest(motors),
            ),
        )
    checked = claims(design, motors, results)
    claim_rows, verdicts = _claim_rows(checked)
    paper = results["paper"]
    worst = checked[0]["measured"]
    verdict = (
        f"{PAPER_ERROR_BOUND / worst:.3g}x below the paper's {PAPER_ERROR_BOUND} rad"
        if checked[0]["holds"]
        else f"above the paper's {PAPER_ERROR_BOUND} rad"
    )
    held = sum(1 for c in checked if c["holds"])
    real = checked[0].get("realistic")
    real_text = ""
    if real is not None:
        known = [c["realistic"]["holds"] for c in checked if c.get("realistic")]
        known = [h for h in known if h is not None]
        real_text = (
            f" On the realistic servo (1 kHz, one sample of delay, encoder, "
            f"friction, warm motor) it is {real['measured']:.2g} rad, "
            + ("within" if real["holds"] else "above")
            + f" the bound; {sum(known)} of the {len(known)} claims it can be "
            "checked against hold there."
        )
    sections = [
        {
            "text": f"With the load torques the worst tracking error is "
            f"{worst:.2g} rad, {verdict}; {held} of the {len(checked)} claims "
            "below hold on the ideal loop." + real_text
        },
        {
            "text": f"{trajectory_text(cfg)}, for {paper.t[-1]:.2f} s from rest "
            f"(initial condition '{paper.info.get('initial_condition')}'; "
            f"integrator {paper.info.get('integrator')} at accuracy "
            f"{paper.info.get('accuracy')}). {motor_text(cfg)} The figures below "
            "are this project's, not the paper's."
        },
        {"heading": "The paper's claims"},
        {
            "table": {
                "columns": claim_columns(checked),
                "rows": claim_rows,
                "verdicts": verdicts,
            }
        },
        {"heading": "Scenarios side by side"},
        {"table": scenario_table(results)},
        {"table": joint_error_table(results, motors.names)},
        {"heading": "Animation"},
    ]
    if animation and animation.endswith(".html"):
        sections.append(
            {
                "link": {
                    "href": animation,
                    "text": "Open the animation: the arm following the "
                    "trajectory in Meshcat (plays offline)",
                }
            }
        )
    else:
        why = animation or "not recorded"
        sections.append(
            {
                "text": f"No animation beside this report ({why}); "
                "'drake-ff animate --out DIR' writes one."
            }
        )
    sections.append({"heading": "Figures"})
    for caption, png in figures.items():
        sections.append({"figure": {"png": png, "caption": caption}})
    sections += [
        {"heading": "The design"},
        {
            "text": "Every design is verified by the characteristic polynomials of "
            "A - B K and Lambda - psi mu. The nominal closed loop has exactly the "
            "outer poles as eigenvalues; the inner poles only split the same "
            "controller into K and mu."
        },
        {"table": design_table(design)},
        {"heading": "Stability margins"},
        {
            "text": "The loop broken at each motor's voltage input, continuous "
            "compensator: on the rotor alone, and with the arm's inertia at q = 0 "
            "added to the joint. '-' where the loop has no such crossing (no "
            "upper gain margin: stable for any gain increase)."
        },
        {"table": margins_table(*margins)},
    ]
    return sections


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
    design = design_mod.Design(
        joints=[j["design"] for j in analysis["joints"]],
        source="the paper's Tables 1-2 (models/paper_gains.yaml)",
    )
    return simulate(cfg, design=design)


def reproduce(
    cfg: Config,
    out_dir,
    *,
    strict: bool = False,
    realistic: bool = True,
    animation: bool = True,
) -> dict:
    """``drake-ff paper``: both scenarios, the realistic servo, every file.

    Each scenario runs its own design (the same poles on that plant's
    inertia: the rotors alone without the arm); the report shows the arm's.
    Both scenarios' limits and certificates are checked before either runs,
    so that ``strict`` refuses before anything is written. Each scenario runs
    under the divergence guard and is written to ``out_dir/<scenario>``; then
    the realistic servo run (``realistic``; with ``simulation.systems: leaf``
    it keeps the compiled systems, its sampled controller having no leaf
    kind), the figures, claims.json, report.md, animation.html
    (``animation``) and report.html.

    Returns:
        ``{"out": the folder, "results": {scenario: Results}, "worst": the
        paper run's max |theta - theta_d| over the joints [rad]}``.

    Raises:
        SimulationError: a scenario the guard stopped (its partial results
            are written; no figures or report).
        ConfigError, DesignError: with ``strict``, a limit or the certificate.
    """
    from drake_ff.config import replace
    from drake_ff.errors import SimulationError
    from drake_ff.output.files import atomic_write_json, atomic_write_text, ensure_dir
    from drake_ff.sim.closed_loop import design_for, motors_for
    from drake_ff.sim.limits import check_before_run
    from drake_ff.sim.runs import guarded_run, refuse_unused_sections, write_run
    from drake_ff.studies.certificate import pre_run_check

    refuse_unused_sections(cfg, "paper")
    motors = motors_for(cfg)
    configs = {s: without_arm(cfg) if s == "no-load" else cfg for s in SCENARIOS}
    designs = {s: design_for(c, motors) for s, c in configs.items()}
    design = designs["paper"]
    checks = {s: check_before_run(c, motors, strict=strict) for s, c in configs.items()}
    for s, c in configs.items():
        pre_run_check(c, designs[s], motors, strict=strict)
    results = {}
    out = None
    for scenario, c in configs.items():
        res, guard, violations = guarded_run(
            c,
            designs[scenario],
            motors,
            violations=checks[scenario],
            check_certificate=False,
        )
        out = ensure_dir(out_dir) if out is None else out
        write_run(out / scenario, res, c, designs[scenario], guard, violations, motors)
        if res.partial:
            raise SimulationError(
                f"{scenario} scenario: {guard.stop['message']}; partial results in "
                f"{out / scenario}; no figures or report written"
            )
        results[scenario] = res
    if realistic:
        from drake_ff.studies.servo import guarded_servo_run

        servo_cfg = cfg
        if cfg.simulation.systems == "leaf":
            log.info(
                "realistic servo scenario: its sampled controller has no leaf "
                "kind; it runs with simulation.systems: compiled"
            )
            servo_cfg = replace(cfg, **{"simulation.systems": "compiled"})
        real, guard, real_cfg = guarded_servo_run(servo_cfg, design=design)
        write_run(out / REALISTIC, real, real_cfg, design, guard, [], motors)
        if real.partial:
            log.warning(
                "warning: realistic servo scenario stopped: %s", guard.stop["message"]
            )
        else:
            results[REALISTIC] = real
    figures = write_figures(out, results, motors)
    atomic_write_json(out / "claims.json", claims(design, motors, results))
    atomic_write_text(
        out / "report.md",
        report_markdown(design, motors, results, figures, cfg=cfg),
    )
    page = (
        _record_animation(configs["paper"], out)
        if animation
        else "not recorded: --no-animation"
    )
    atomic_write_text(
        out / "report.html",
        report_html(
            design, motors, results, figures, animation=page, cfg=configs["paper"]
        ),
    )
    worst = max(results["paper"].summary()["max_abs_tracking_error"])
    return {"out": out, "results": results, "worst": worst}


def _record_animation(cfg, out) -> str:
    """Writes out/animation.html; returns its name, or why there is none."""
    from drake_ff.output.animation import HTML_NAME, record_animation

    # The Meshcat server only records here: its "listening for connections"
    # line would invite the user to a page that closes with the command.
    drake_log = logging.getLogger("drake")
    level = drake_log.level
    drake_log.setLevel(max(level, logging.WARNING))
    try:
        record_animation(cfg, out)
    except (RuntimeError, OSError) as e:
        # A machine without a free local port still gets its report.
        reason = f"recording failed: {type(e).__name__}: {e}".splitlines()[0]
        log.warning("warning: animation %s", reason)
        return reason
    finally:
        drake_log.setLevel(level)
    return HTML_NAME
