"""The paper's report rendered: report.md, report.html's sections, the figures.

Plain data in, text and figures out: the runs' results (anything with
``summary()``, ``t`` and ``info``, as :class:`drake_ff.sim.runs` writes), the
claims as :func:`drake_ff.studies.claims.claims` judged them, the design,
the motors, the margins and the certificates. What runs the scenarios is
:mod:`drake_ff.studies.paper`; this module imports neither ``sim`` nor
``studies``.

Also the naming of the compared preset's runs in a results dict
(:func:`compared_key`, :func:`compared_in`), which the report, the claims
and the runner share.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from drake_ff.config.bounds import PAPER_BOUND

#: The 0.1.0 design (preset paper-rotor-only of the design file): all outer
#: poles of a joint at one point, gains on the rotor alone.
#: :func:`drake_ff.studies.paper.reproduce` runs it beside the robust
#: default, so that the report shows what the default changed.
PAPER_PRESET = "paper-rotor-only"


#: The scenario of the real servo (drake_ff.studies.servo.REALISTIC), a
#: column of the report beside the ideal one when the paper command runs it.
REALISTIC = "realistic"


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


#: The figures setting a compared preset beside the configured design (the
#: paper run of each), after :data:`FIGURES` when :func:`compared_in` finds one.
COMPARED_FIGURES = ("designs_tracking_error_with_load.png", "designs_claims.png")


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
    claims: list[dict],
    margins,
    animation=None,
    cfg=None,
    certificates=None,
    compared=None,
) -> str:
    """report.html: the claims, the scenarios, the figures, the design, margins.

    Args:
        figures: as :func:`write_figures` returns.
        claims, margins, animation, cfg, certificates, compared: as for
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
        claims=claims,
        animation=animation,
        margins=margins,
        cfg=cfg,
        certificates=certificates,
        compared=compared,
    )
    return render("drake_ff: the paper's results reproduced", sections, meta=meta)


def report_markdown(
    design,
    motors,
    results,
    figure_names,
    *,
    claims: list[dict],
    cfg=None,
    certificates=None,
) -> str:
    """A short report: the measured figures beside the paper's claims.

    ``claims`` is :func:`drake_ff.studies.claims.claims` of the same
    ``design``, ``motors`` and ``results``. With ``certificates`` ({design
    label: certificate}) also the robustness certificate's worst cases, the
    designs in adjacent rows (:func:`certificate_table`).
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
        "Runs: "
        + "; ".join(
            f"{key}: {res.info['run']}"
            for key, res in results.items()
            if res.info.get("run")
        )
        + ".",
        f"{motor_text(cfg)} Gains: one design for both columns, no load and "
        f"with load, as in the paper: the configured design "
        f"({design_label(design)}, {inertia_text(design)}, p = {design.p}; "
        "outer poles [1/s]: "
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
        if measured is None:
            return "nothing (the run stopped)"
        if isinstance(measured, list):
            return ", ".join(f"{v:.3g}" for v in measured)
        if isinstance(measured, float):
            return f"{measured:.3e}"
        return str(measured)

    for c in claims:
        verdict = "holds" if c["holds"] else "DOES NOT HOLD"
        line = f"- {c['claim']}: measured {shown(c['measured'])} — {verdict}"
        if c.get("why"):
            line += f" ({c['why']})"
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


def inertia_text(design) -> str:
    """What inertia the design's models were made for, in words."""
    rule = design.info.get("inertia")
    where = {
        "rotor": "designed on the rotor alone",
        "rotor+arm-mean": "designed on the rotor plus the arm's mean inertia",
    }.get(rule, f"designed on the inertia rule {rule!r}" if rule else "")
    if where:
        where += f" ({design[0].name}: {design[0].design_inertia:.3g} kg m^2)"
    return where or "design inertia not recorded"


def motor_text(cfg) -> str:
    """Which motor file, and what in the shipped one is assumed."""
    path = getattr(getattr(cfg, "robot", None), "motor_file", "") if cfg else ""
    if path:
        return f"Motor parameters: {path}."
    from drake_ff.robots import models_dir

    robot = cfg.robot.resolve() if cfg is not None else None
    if robot is None:
        from drake_ff.robots import get_robot

        robot = get_robot()
    shown = Path(robot.motor_path)
    try:
        shown = shown.relative_to(models_dir().parent)
    except ValueError:
        pass
    fields = robot.load_motors().assumed_fields().values()
    assumed = sorted({f for fs in fields for f in fs})
    return f"Motor parameters: {shown}" + (
        f" (assumed: {', '.join(assumed)})." if assumed else "."
    )


def report_sections(
    design,
    motors,
    results: dict,
    figures: dict,
    *,
    claims: list[dict],
    margins,
    animation=None,
    cfg=None,
    certificates=None,
    compared=None,
) -> list[dict]:
    """The sections of report.html (see :mod:`drake_ff.output.report`).

    Args:
        design, motors, results: as for
            :func:`drake_ff.studies.claims.claims`; ``results`` may hold
            any scenarios (each becomes a column of the scenario table).
        figures: {caption: PNG bytes}, in the order shown.
        claims: :func:`drake_ff.studies.claims.claims` of them.
        margins: ``(rotors only, with the arm at rest)`` from
            :func:`drake_ff.studies.analysis.margins`.
        animation: file name of the animation page beside the report, or a
            one-line reason why there is none.
        cfg: the configuration that ran (for the trajectory and motor file
            named in the text); None: described generically.
        certificates: {design label: robustness certificate}
            (:func:`drake_ff.sim.certificate.certificate_for`), shown
            side by side; None: no certificate section.
        compared: what :func:`drake_ff.studies.paper.reproduce` ran beside
            the configured design (``{"preset", "design"}`` or ``{"preset",
            "refused"}``), or None.
    """
    checked = claims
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
            f"{paper.info.get('accuracy')}). {motor_text(cfg)} One design runs "
            f"both scenarios, no load and with load, as in the paper: "
            f"{design_label(design)}, {inertia_text(design)}."
            + (
                f" Without the arm, {checked[1]['why']}."
                if checked[1].get("why")
                else ""
            )
            + " The figures below are this project's, not the paper's."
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


def design_label(design) -> str:
    """A design's name in the report: its preset, or where its poles came from."""
    info = getattr(design, "info", None) or {}
    poles = info.get("poles")
    if poles and poles == info.get("preset"):
        return str(poles)
    return "configured design"
