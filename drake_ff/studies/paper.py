"""The paper's results: both scenarios, Figs. 2-6, and the claims checked.

Also the paper's own gains (Tables 1-2, the default robot folder's
``paper_gains.yaml``) under the shipped motor parameters: which poles they
imply and whether they are stable.
"""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np

from drake_ff import design as design_mod
from drake_ff.config import Config
from drake_ff.config.bounds import PAPER_BOUND
from drake_ff.errors import ConfigError, DesignError
from drake_ff.loader import read_yaml
from drake_ff.robots import model_file
from drake_ff.sim.closed_loop import simulate
from drake_ff.sim.runs import limits_of, within_limits

log = logging.getLogger("drake_ff")

#: The scenarios the paper shows, in the order :func:`reproduce` runs them.
SCENARIOS = ("no-load", "paper")

#: The paper's reported bound on the tracking error with load torques [rad].

#: The 0.1.0 design (preset paper-rotor-only of the design file): all outer
#: poles of a joint at one point, gains on the rotor alone. :func:`reproduce`
#: runs it beside the robust default, so that the report shows what the
#: default changed.
PAPER_PRESET = "paper-rotor-only"


def compared_preset(cfg: Config) -> str | None:
    """The design preset :func:`reproduce` runs beside the configured design.

    The 0.1.0 preset beside any other preset, the robot's default beside the
    0.1.0 one; None when the controller is not the paper's compensator with a
    preset's poles and inertia rule (own ``outer_poles`` or ``inertia``: there
    is no preset to set it beside).
    """
    from drake_ff.config.spec import RobustFeedforward

    c = cfg.controller
    if type(c) is not RobustFeedforward:
        return None
    if c.outer_poles is not None or c.inertia is not None:
        return None
    presets = cfg.robot.resolve().presets
    if presets is None or PAPER_PRESET not in presets.by_name:
        return None
    if presets.get(c.preset).name != PAPER_PRESET:
        return PAPER_PRESET
    default = presets.get().name
    return None if default == PAPER_PRESET else default


def compared_key(preset: str, scenario: str) -> str:
    """The results key (and folder below the output) of a compared preset's run."""
    return f"{preset}/{scenario}"


def compared_in(results: dict) -> str | None:
    """The compared preset of ``results`` (keys ``"<preset>/paper"``), or None."""
    for key in results:
        preset, _, scenario = key.partition("/")
        if scenario == "paper":
            return preset
    return None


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


def make_figures(results: dict, motors, label: str = "configured design") -> dict:
    """The paper command's figures as matplotlib figures: {file name: figure}.

    With a compared preset's runs in ``results`` (:func:`compared_in`) also
    :data:`COMPARED_FIGURES`, the configured design named ``label``. The
    caller closes them (:func:`drake_ff.output.plots.close`).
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
    other = compared_in(results)
    if other is not None:
        runs = {
            label: results[key]
            for label, key in (
                ("configured, ideal", "paper"),
                ("configured, realistic servo", REALISTIC),
                (f"{other}, ideal", compared_key(other, "paper")),
                (f"{other}, realistic servo", compared_key(other, REALISTIC)),
            )
            if key in results
        }
        runs = {k.replace("configured", label): v for k, v in runs.items()}
        ideal = {k: v for k, v in runs.items() if k.endswith("ideal")}
        made[COMPARED_FIGURES[0]] = plots.plot_designs_errors(ideal)
        made[COMPARED_FIGURES[1]] = plots.plot_designs_claims(
            runs,
            bound=PAPER_BOUND,
            voltage_limits=motors.column("voltage_limit"),
            current_limits=motors.column("current_limit"),
        )
    return made


#: The figures setting a compared preset beside the configured design (the
#: paper run of each), after :data:`FIGURES` when :func:`compared_in` finds one.
COMPARED_FIGURES = ("designs_tracking_error_with_load.png", "designs_claims.png")


def figure_caption(fig) -> str:
    """A figure's title: its suptitle, else its first axes' title."""
    if fig._suptitle is not None:
        return fig._suptitle.get_text()
    return fig.axes[0].get_title()


def write_figures(
    out: Path, results: dict, motors, label: str = "configured design"
) -> dict:
    """Figs. 2-6 and the all-joints figure as PNG files.

    Returns:
        {file name: {"caption": the figure's title, "png": the PNG bytes}},
        in the order of ``FIGURES`` (report.html embeds the same bytes).
    """
    from drake_ff.files import atomic_write_bytes
    from drake_ff.output import plots
    from drake_ff.output.report import png_of

    made = {}
    for name, fig in make_figures(results, motors, label).items():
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
    certificates=None,
    compared=None,
) -> str:
    """report.html: the claims, the scenarios, the figures, the design, margins.

    Args:
        figures: as :func:`write_figures` returns.
        animation, margins, cfg, certificates, compared: as for
            :func:`report_sections`.
    """
    from drake_ff.files import git_revision, package_versions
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
        certificates=certificates,
        compared=compared,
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
            "paper": PAPER_BOUND,
            "measured": worst,
            "per_joint": sp["max_abs_tracking_error"],
            "holds": bool(worst <= PAPER_BOUND),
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
    measured on it (no-load is not run on the servo: None there). With a
    compared preset's runs (:func:`compared_in`) every claim carries
    ``"compared": {"preset", "measured", "per_joint", "holds", "realistic"}``
    measured the same way with that preset's design.
    """
    rows = _claims_of(results["paper"], results["no-load"], motors)
    if REALISTIC in results:
        for row, real in zip(
            rows, _claims_of(results[REALISTIC], None, motors), strict=True
        ):
            row["realistic"] = {k: real.get(k) for k in _MEASURED}
    other = compared_in(results)
    if other is not None:
        ideal = _claims_of(
            results[compared_key(other, "paper")],
            results.get(compared_key(other, "no-load")),
            motors,
        )
        real_key = compared_key(other, REALISTIC)
        real = (
            _claims_of(results[real_key], None, motors) if real_key in results else None
        )
        for k, (row, c) in enumerate(zip(rows, ideal, strict=True)):
            row["compared"] = {"preset": other} | {m: c.get(m) for m in _MEASURED}
            if real is not None:
                row["compared"]["realistic"] = {m: real[k].get(m) for m in _MEASURED}
    return rows


#: What a claim records per design and scenario.
_MEASURED = ("measured", "per_joint", "holds")


def report_markdown(
    design, motors, results, figure_names, cfg=None, certificates=None
) -> str:
    """A short report: the measured figures beside the paper's claims.

    With ``certificates`` ({design label: certificate}) also the robustness
    certificate's worst cases, the designs in adjacent rows
    (:func:`certificate_table`).
    """
    paper, no_load = results["paper"], results["no-load"]
    sp, sn = paper.summary(), no_load.summary()
    other = compared_in(results)
    extra_heads, extra_cols = [], []
    if other is not None:
        so = results[compared_key(other, "paper")].summary()
        extra_heads = [
            f"{other}: max abs error, with load [rad]",
            f"{other}: max abs voltage [V]",
            f"{other}: max abs current [A]",
        ]
        extra_cols = [
            lambda j: f"{so['max_abs_tracking_error'][j]:.3e}",
            lambda j: f"{so['max_abs_voltage'][j]:.2f}",
            lambda j: f"{so['max_abs_current'][j]:.3f}",
        ]
    lines = [
        "# drake_ff: the paper's results reproduced",
        "",
        f"Scenario: {trajectory_text(cfg)}, from theta_d(0) for "
        f"{paper.t[-1]:.2f} s; initial condition "
        f"'{paper.info.get('initial_condition')}'; integrator "
        f"{paper.info.get('integrator')} at accuracy {paper.info.get('accuracy')}.",
        f"{motor_text(cfg)} Gains: the configured design "
        f"({design_label(design)}, p = {design.p}; outer poles [1/s]: "
        + "; ".join(f"{d.name} {_poles_text(d.outer_poles)}" for d in design)
        + ")."
        + (
            f" Beside it, the same runs with preset {other} ({preset_text(other)})."
            if other
            else ""
        ),
        "",
        "| joint | max abs error, no load [rad] | max abs error, with load [rad] | "
        "after t >= 0.1 s [rad] | RMS [rad] | max abs voltage [V] | "
        "max abs current [A] |" + "".join(f" {h} |" for h in extra_heads),
        "|---|---|---|---|---|---|---|" + "---|" * len(extra_heads),
    ]
    for j, d in enumerate(design):
        lines.append(
            f"| {d.name} | {sn['max_abs_tracking_error'][j]:.3e} | "
            f"{sp['max_abs_tracking_error'][j]:.3e} | "
            f"{sp['max_abs_tracking_error_after_start'][j]:.3e} | "
            f"{sp['rms_tracking_error'][j]:.3e} | {sp['max_abs_voltage'][j]:.2f} | "
            f"{sp['max_abs_current'][j]:.3f} |"
            + "".join(f" {col(j)} |" for col in extra_cols)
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
        for label, get, own in _measured_columns([c])[1:]:
            m = get(c)
            if not own and m.get("measured") is not None:
                v = "holds" if m["holds"] else "DOES NOT HOLD"
                line += f"; {label}: {shown(m['measured'])} — {v}"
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
    ]
    if certificates:
        lines += ["## Robustness certificate", ""]
        lines += [certificate_sections(certificates)[1]["text"], ""]
        lines += [markdown_table(certificate_table(certificates)), ""]
    lines += ["## Figures", ""]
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


def _measured_columns(claims_list) -> list[tuple[str, object, bool]]:
    """(label, claim -> its measurement, the configured design's?) per column."""

    def realistic(c):
        return c.get("realistic") or {}

    def compared(c):
        return c.get("compared") or {}

    def compared_realistic(c):
        return compared(c).get("realistic") or {}

    cols = [("ideal", lambda c: c, True)]
    if any("realistic" in c for c in claims_list):
        cols.append(("realistic servo", realistic, True))
    other = next((compared(c)["preset"] for c in claims_list if compared(c)), None)
    if other is not None:
        cols.append((f"{other}, ideal", compared, False))
        if any(compared_realistic(c) for c in claims_list):
            cols.append((f"{other}, realistic servo", compared_realistic, False))
    return cols


def _claim_rows(claims_list) -> tuple[list, list]:
    """Rows of the claims table: a column per design and scenario measured.

    The row's colour (its verdict) is the configured design's (ideal and
    realistic); a compared preset's verdicts are in the text only.
    """
    cols = _measured_columns(claims_list)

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
        for _, get, _ in cols[1:]:
            row.append(worst(get(c).get("measured"))[0])
            holds.append(get(c).get("holds"))
        row += [c.get("limit") and max(c["limit"]), what]
        row.append(" / ".join(verdict(h) for h in holds))
        rows.append(row)
        own = [h for col, h in zip(cols, holds, strict=True) if col[2]]
        known = [h for h in own if h is not None]
        verdicts.append(bool(all(known)) if known else None)
    return rows, verdicts


def claim_columns(claims_list) -> list[str]:
    """Column names of :func:`_claim_rows`' table."""
    cols = _measured_columns(claims_list)
    if len(cols) == 1:
        return ["claim", "paper", "measured", "limit", "", "verdict"]
    labels = [label for label, *_ in cols]
    if labels[:2] == ["ideal", "realistic servo"] and len(labels) == 2:
        verdict = "verdict (ideal / realistic)"
    else:
        verdict = "verdict (" + " / ".join(labels) + ")"
    return [
        "claim",
        "paper",
        *(f"measured ({label})" for label in labels),
        "limit",
        "",
        verdict,
    ]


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
    certificates=None,
    compared=None,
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
        certificates: {design label: robustness certificate}
            (:func:`drake_ff.sim.certificate.certificate_for`), shown
            side by side; None: no certificate section.
        compared: what :func:`reproduce` ran beside the configured design
            (``{"preset", "design"}`` or ``{"preset", "refused"}``), or None.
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
        f"{PAPER_BOUND / worst:.3g}x below the paper's {PAPER_BOUND} rad"
        if checked[0]["holds"]
        else f"above the paper's {PAPER_BOUND} rad"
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
            "below hold on the ideal loop."
            + real_text
            + _compared_text(checked, compared)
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
    ]
    if certificates:
        sections += certificate_sections(certificates)
    sections.append({"heading": "Animation"})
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
    ]
    if compared and "design" in compared:
        sections += [
            {
                "text": f"The design run beside it: preset {compared['preset']} "
                f"({preset_text(compared['preset'])})."
            },
            {"table": design_table(compared["design"])},
        ]
    elif compared:
        sections.append(
            {
                "text": f"Preset {compared['preset']} was not run beside it: "
                f"{compared['refused']}"
            }
        )
    sections += [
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


def preset_text(preset: str) -> str:
    """What a preset is, in a few words (the 0.1.0 one named as such)."""
    if preset == PAPER_PRESET:
        return (
            "the 0.1.0 design: all outer poles of a joint at one point, gains on "
            "the rotor alone"
        )
    from drake_ff.robots import get_robot

    return (
        "the robot's default design"
        if get_robot().presets.get().name == preset
        else "a preset of the robot's design file"
    )


def _compared_text(checked: list[dict], compared) -> str:
    """The headline's sentence on the compared preset's runs."""
    if not compared:
        return ""
    preset = compared["preset"]
    if "design" not in compared:
        return f" Preset {preset} was not run beside it (refused by the arm check)."
    first = checked[0].get("compared") or {}
    if first.get("measured") is None:
        return f" Preset {preset}'s paper run was stopped by the guard."
    held = sum(1 for c in checked if (c.get("compared") or {}).get("holds"))
    text = (
        f" With preset {preset} ({preset_text(preset)}) the worst error is "
        f"{first['measured']:.2g} rad and {held} of the {len(checked)} claims hold"
    )
    real = first.get("realistic")
    if real and real.get("measured") is not None:
        text += (
            f"; on the realistic servo its worst error is {real['measured']:.2g} rad"
        )
    return text + "."


#: Columns of the certificate table: (label, figure, scale, unit).
CERTIFICATE_FIGURES = (
    ("PM", "phase_margin_deg", 1.0, "deg"),
    ("GM up", "gain_margin_up_db", 1.0, "dB"),
    ("GM down", "gain_margin_down_db", 1.0, "dB"),
    ("delay margin", "delay_margin_s", 1e3, "ms"),
    ("disk margin", "disk_margin", 1.0, ""),
    ("damping", "damping", 1.0, ""),
)


def _sampled_row(j: dict, method: str, delay: int) -> dict | None:
    """A joint's sampled row of ``method`` with ``delay`` samples, or None."""
    for row in j.get("sampled", []):
        if row["method"] == method and row["delay_samples"] == delay:
            return row
    return None


def certificate_table(certificates: dict) -> dict:
    """Worst case per joint of each certificate, the designs in adjacent rows.

    Per joint one row per design (``certificates``' order): whether the
    continuous loop is stable on the whole box, the worst phase, gain (up,
    down), delay and disk margins and damping over the inertia range and the
    box; at the certificate's sample rate the emulated design's phase margin
    with zero-order hold and no delay, and the discrete design with the
    largest delay: stable on the box, and its worst phase margin (both at the
    nominal motor, over the inertia range).
    """
    certs = list(certificates.values())
    delays = certs[0]["settings"]["delays_samples"]
    rate = certs[0]["settings"]["sample_rate_hz"]
    columns = ["joint", "design", "stable on the box"]
    columns += [
        f"{name} [{unit}]" if unit else name for name, _, _, unit in CERTIFICATE_FIGURES
    ]
    columns += [
        f"{rate:g} Hz ZOH: PM [deg]",
        f"{rate:g} Hz + {max(delays)} delay, discrete design: stable on the box, "
        "PM [deg]",
    ]
    rows = []
    for k, j0 in enumerate(certs[0]["joints"]):
        for label, cert in certificates.items():
            j = cert["joints"][k]
            row = [j0["name"], label]
            row.append("yes" if j["continuous"]["stable_everywhere"] else "no")
            row += [
                scale * j["continuous"]["worst"][fig]["value"]
                for _, fig, scale, _ in CERTIFICATE_FIGURES
            ]
            zoh = _sampled_row(j, "emulated", 0)
            row.append(
                "-"
                if zoh is None
                else zoh["nominal"]["worst"]["phase_margin_deg"]["value"]
            )
            srow = _sampled_row(j, "discrete", max(delays))
            if srow is None:
                row.append("-")
            else:
                pm = srow["nominal"]["worst"]["phase_margin_deg"]["value"]
                box = "yes" if srow["box"]["stable_everywhere"] else "no"
                row.append(f"{box}, {pm:.3g}")
            rows.append(row)
    return {"columns": columns, "rows": rows}


def markdown_table(table: dict, digits: int = 3) -> str:
    """A table of :mod:`drake_ff.output.report`'s kind as Markdown."""
    from drake_ff.output.report import number

    def cell(v):
        return v if isinstance(v, str) else number(v, digits)

    lines = ["| " + " | ".join(table["columns"]) + " |"]
    lines.append("|" + "---|" * len(table["columns"]))
    lines += ["| " + " | ".join(cell(v) for v in row) + " |" for row in table["rows"]]
    return "\n".join(lines)


def certificate_sections(certificates: dict) -> list[dict]:
    """The certificate's heading, what it covers, the table and Drake's line."""
    s = next(iter(certificates.values()))["settings"]
    box = ", ".join(f"{k} +-{100 * v:.0f} %" for k, v in s["box_relative"].items())
    text = (
        "Robustness certificate (drake_ff.sim.certificate, as 'drake-ff design' "
        "prints it): per joint the worst case over the arm's inertia range (0 to "
        f"{s['payload_max_kg']:g} kg of payload) times the nominal motor and every "
        f"corner of {box}; the loop broken at the motor's voltage input. Targets: "
        f"PM >= {s['targets']['phase_margin_deg']:g} deg, GM >= "
        f"{s['targets']['gain_margin_db']:g} dB, damping >= "
        f"{s['targets']['damping']:g}, delay margin >= "
        f"{1e3 * s['targets']['delay_margin_s']:g} ms."
    )
    lin = []
    for label, cert in certificates.items():
        li = cert.get("linearization") or {}
        if "worst_damping" in li:
            re, im = li["rightmost_eigenvalue"]
            lin.append(
                f"{label}: worst damping {li['worst_damping']:.2g}, rightmost "
                f"eigenvalue {re:.4g}{im:+.4g}j 1/s"
            )
    if lin:
        text += (
            " Drake's linearization of the whole loop along the trajectory: "
            + "; ".join(lin)
            + "."
        )
    verdicts = "; ".join(
        f"{label} " + ("meets every target" if c["ok"] else "misses its targets")
        for label, c in certificates.items()
    )
    return [
        {"heading": "Robustness certificate"},
        {"text": f"{text} Verdict: {verdicts}."},
        {"table": certificate_table(certificates)},
    ]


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
        source="the paper's Tables 1-2 (the default robot folder's paper_gains.yaml)",
    )
    return simulate(cfg, design=design)


def reproduce(
    cfg: Config,
    out_dir,
    *,
    strict: bool = False,
    realistic: bool = True,
    animation: bool = True,
    compare: bool = True,
) -> dict:
    """``drake-ff paper``: both scenarios, the realistic servo, every file.

    Each scenario runs its own design (the same poles on that plant's
    inertia: the rotors alone without the arm); the report shows the arm's.
    Both scenarios' limits and certificates are checked before either runs,
    so that ``strict`` refuses before anything is written. Each scenario runs
    under the divergence guard and is written to ``out_dir/<scenario>``; then
    the realistic servo run (``realistic``; with ``simulation.systems: leaf``
    it keeps the compiled systems, its sampled controller having no leaf
    kind), the figures, claims.json, certificates.json (the robustness
    certificate of each design), report.md, animation.html (``animation``)
    and report.html.

    With ``compare`` the same runs are repeated with the preset of
    :func:`compared_preset` (the 0.1.0 design beside the robust default),
    written to ``out_dir/<preset>/<scenario>``, and the report sets the two
    designs side by side: the claims, the scenarios, the errors per joint,
    the figures and the robustness certificates. A compared run the guard
    stops is reported, not raised; a compared design the arm check refuses
    (e.g. the 0.1.0 poles at p = 2) is named in the report instead.

    Returns:
        ``{"out": the folder, "results": {scenario: Results} (compared runs
        under ``"<preset>/<scenario>"``), "worst": the paper run's max
        |theta - theta_d| over the joints [rad], "compared": the compared
        preset and its design or why it was refused (None without one),
        "certificates": {design label: certificate}}``.

    Raises:
        SimulationError: a scenario the guard stopped (its partial results
            are written; no figures or report).
        ConfigError, DesignError: with ``strict``, a limit or the certificate.
    """
    from drake_ff.config import replace
    from drake_ff.errors import SimulationError
    from drake_ff.files import atomic_write_json, atomic_write_text, ensure_dir
    from drake_ff.sim.certificate import pre_run_check
    from drake_ff.sim.closed_loop import design_for, motors_for
    from drake_ff.sim.limits import check_before_run
    from drake_ff.sim.runs import guarded_run, refuse_unused_sections, write_run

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
    other = compared_preset(cfg) if compare else None
    compared = None
    if other is not None:
        compared = _run_compared(
            other, configs, checks, motors, out, results, realistic=realistic
        )
    certificates = _certificates(configs["paper"], design, compared, motors)
    atomic_write_json(out / "certificates.json", certificates)
    figures = write_figures(out, results, motors, design_label(design))
    atomic_write_json(out / "claims.json", claims(design, motors, results))
    atomic_write_text(
        out / "report.md",
        report_markdown(
            design, motors, results, figures, cfg=cfg, certificates=certificates
        ),
    )
    page = (
        _record_animation(configs["paper"], out)
        if animation
        else "not recorded: --no-animation"
    )
    atomic_write_text(
        out / "report.html",
        report_html(
            design,
            motors,
            results,
            figures,
            animation=page,
            cfg=configs["paper"],
            certificates=certificates,
            compared=compared,
        ),
    )
    worst = max(results["paper"].summary()["max_abs_tracking_error"])
    return {
        "out": out,
        "results": results,
        "worst": worst,
        "compared": compared,
        "certificates": certificates,
    }


def design_label(design) -> str:
    """A design's name in the report: its preset, or where its poles came from."""
    info = getattr(design, "info", None) or {}
    poles = info.get("poles")
    if poles and poles == info.get("preset"):
        return str(poles)
    return "configured design"


def _run_compared(preset, configs, checks, motors, out, results, *, realistic):
    """The scenarios again with ``preset``'s design; adds them to ``results``.

    Returns:
        ``{"preset", "design"}`` (the paper scenario's design), or
        ``{"preset", "refused"}`` when the design is refused.
    """
    from drake_ff.config import replace
    from drake_ff.errors import DesignError
    from drake_ff.sim.closed_loop import design_for
    from drake_ff.sim.runs import guarded_run, write_run

    cfgs = {s: replace(c, **{"controller.preset": preset}) for s, c in configs.items()}
    try:
        designs = {s: design_for(c, motors) for s, c in cfgs.items()}
    except DesignError as e:
        log.info("preset %s is not run beside the configured design: %s", preset, e)
        return {"preset": preset, "refused": str(e)}
    for scenario, c in cfgs.items():
        # The same trajectory and motors: the limit check's findings apply.
        res, guard, violations = guarded_run(
            c,
            designs[scenario],
            motors,
            violations=checks[scenario],
            check_certificate=False,
        )
        key = compared_key(preset, scenario)
        write_run(out / key, res, c, designs[scenario], guard, violations, motors)
        if res.partial:
            log.warning(
                "warning: %s scenario with preset %s stopped: %s",
                scenario,
                preset,
                guard.stop["message"],
            )
            continue
        results[key] = res
    if realistic:
        from drake_ff.studies.servo import guarded_servo_run

        servo_cfg = cfgs["paper"]
        if servo_cfg.simulation.systems == "leaf":
            servo_cfg = replace(servo_cfg, **{"simulation.systems": "compiled"})
        real, guard, real_cfg = guarded_servo_run(servo_cfg, design=designs["paper"])
        key = compared_key(preset, REALISTIC)
        write_run(out / key, real, real_cfg, designs["paper"], guard, [], motors)
        if real.partial:
            log.warning(
                "warning: realistic servo scenario with preset %s stopped: %s",
                preset,
                guard.stop["message"],
            )
        else:
            results[key] = real
    return {"preset": preset, "design": designs["paper"], "config": cfgs["paper"]}


def _certificates(cfg, design, compared, motors) -> dict:
    """{design label: robustness certificate} of the configured and compared one."""
    from drake_ff.sim.certificate import certificate_for

    out = {design_label(design): certificate_for(cfg, design, motors)}
    if compared and "design" in compared:
        out[compared["preset"]] = certificate_for(
            compared["config"], compared["design"], motors
        )
    return out


def _record_animation(cfg, out) -> str:
    """Writes out/animation.html; returns its name, or why there is none."""
    from drake_ff.studies.animation import HTML_NAME, record_animation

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
