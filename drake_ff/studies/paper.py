"""The paper's results run: both scenarios, the realistic servo, every file.

:func:`reproduce` (``drake-ff paper`` and ``drake-ff report``) runs the
no-load and the paper scenario (and a compared preset's runs beside them),
judges the claims (:mod:`drake_ff.studies.claims`) and writes the report
(:mod:`drake_ff.output.paper_report`). The paper's own gains are
:mod:`drake_ff.studies.paper_gains`.
"""

from __future__ import annotations

import logging

from drake_ff.config import LoopSpec
from drake_ff.output.paper_report import (
    PAPER_PRESET,
    REALISTIC,
    compared_key,
    design_label,
    report_html,
    report_markdown,
    write_figures,
)
from drake_ff.sim.closed_loop import simulate
from drake_ff.studies.claims import claims

log = logging.getLogger("drake_ff")


#: The scenarios the paper shows, in the order :func:`reproduce` runs them.
SCENARIOS = ("no-load", "paper")


def compared_preset(cfg: LoopSpec) -> str | None:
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


def without_arm(cfg: LoopSpec) -> LoopSpec:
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


def run_scenarios(cfg: LoopSpec):
    """Runs both plant kinds ("no-load", "paper"), no guard.

    One controller runs both, as in the paper (Figs. 2 and 4 come from the
    gains of its Table 2): the design of the "paper" scenario
    (:func:`scenario_design`), run on the rotors alone for "no-load".

    Returns:
        ``(the design, motors, {scenario: Results})``.
    """
    from drake_ff.sim.factories import nominal_motors

    motors = nominal_motors(cfg)
    design = scenario_design(cfg, motors)
    from drake_ff.sim.runs import run_name

    results = {}
    for s in SCENARIOS:
        c = without_arm(cfg) if s == "no-load" else cfg
        results[s] = simulate(c, design=design)
        results[s].info["run"] = run_name(c)
    return design, motors, results


def scenario_design(cfg: LoopSpec, motors):
    """The one design both scenarios run: ``cfg``'s, on the arm's plant.

    Its design inertia follows the controller's rule on the plant WITH the
    arm (for the robust default the rotor plus the arm's mean inertia); the
    no-load run (Fig. 2) uses the same gains on the rotors alone, so that
    the no-load and with-load columns are one controller's, as in the paper.
    A design made for the rotor alone ("paper-rotor-only") is the paper's own
    choice and shows Fig. 2's pure start transient; a design for a heavier
    model also carries that model's mismatch in the no-load run.
    """
    from drake_ff.sim.closed_loop import design_for

    return design_for(cfg, motors)


def unstable_without_arm(cfg: LoopSpec, design, motors) -> list[str]:
    """The joints whose loop is unstable on the rotor alone, in words.

    The nominal motor with no arm inertia, the continuous loop, or the
    sampled one at ``deviations.sampling`` (rate, delay, method, the sampled
    poles) when configured. A design made for a heavier model has a higher
    loop gain there (the ratio of the inertias), which a sampled loop may
    not tolerate.
    """
    import numpy as np

    from drake_ff.sim.certificate import (
        continuous_loop,
        sampled_law,
        sampled_loop,
        settings_for,
    )

    smp = cfg.deviations.sampling
    settings = settings_for(cfg) if smp.rate > 0 else None
    out = []
    for d, m in zip(design, motors, strict=True):
        if smp.rate > 0:
            law = sampled_law(
                settings.sampled_joint(d, smp.method),
                1.0 / smp.rate,
                smp.delay,
                smp.method,
            )
            A, B, C = sampled_loop(law, m, 0.0)
            worst = float(np.abs(np.linalg.eigvals(A + B @ C)).max())
            bad, figure = worst >= 1.0, f"|z| = {worst:.4g} at {smp.rate:g} Hz"
        else:
            A, B, C = continuous_loop(d, m, 0.0)
            worst = float(np.linalg.eigvals(A + B @ C).real.max())
            bad, figure = worst >= 0.0, f"Re s = {worst:.4g} 1/s"
        if bad:
            out.append(
                f"{d.name}'s loop (designed for {d.design_inertia:.3g} kg m^2, "
                f"rotor alone {float(m.reflected_inertia):.3g} kg m^2) is unstable: "
                f"{figure}"
            )
    return out


def no_load_stop_text(cfg: LoopSpec, design, motors, guard) -> str:
    """Why the no-load run stopped: the loop's instability when it is one."""
    t = guard.stop.get("time") if isinstance(guard.stop, dict) else None
    at = f" at t = {t:.4g} s" if isinstance(t, float) else ""
    unstable = unstable_without_arm(cfg, design, motors)
    if unstable:
        return (
            f"diverged{at}: the one design on the rotors alone is unstable "
            f"({'; '.join(unstable)})"
        )
    return guard.stop["message"]


def reproduce(
    cfg: LoopSpec,
    out_dir,
    *,
    strict: bool = False,
    realistic: bool = True,
    animation: bool = True,
    compare: bool = True,
) -> dict:
    """``drake-ff paper``: both scenarios, the realistic servo, every file.

    Both scenarios run one design, the paper scenario's
    (:func:`scenario_design`), as the paper's Figs. 2 and 4 do. Both
    scenarios' limits and the certificate are checked before either runs, so
    that ``strict`` refuses before anything is written. Each scenario runs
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
    from drake_ff.sim.closed_loop import nominal_motors
    from drake_ff.sim.limits import check_before_run
    from drake_ff.sim.runs import guarded_run, refuse_unused_sections, write_run

    refuse_unused_sections(cfg, "paper")
    motors = nominal_motors(cfg)
    configs = {s: without_arm(cfg) if s == "no-load" else cfg for s in SCENARIOS}
    design = scenario_design(cfg, motors)
    designs = dict.fromkeys(configs, design)
    checks = {s: check_before_run(c, motors, strict=strict) for s, c in configs.items()}
    # The certificate is the design's over the arm's inertia range: the
    # no-load run is a reproduction of Fig. 2 on a plant the design was not
    # made for (the report's margins table gives its margins there).
    pre_run_check(cfg, design, motors, strict=strict)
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
        if res.partial and scenario == "no-load":
            # The one design on a plant it was not made for: a stop is a
            # finding of the reproduction (reported), not a failed command.
            res.info["stopped"] = no_load_stop_text(c, design, motors, guard)
            log.warning(
                "warning: no-load scenario stopped: %s; the report shows it",
                res.info["stopped"],
            )
        elif res.partial:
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
    checked = claims(design, motors, results)
    atomic_write_json(out / "claims.json", checked)
    atomic_write_text(
        out / "report.md",
        report_markdown(
            design,
            motors,
            results,
            figures,
            claims=checked,
            cfg=cfg,
            certificates=certificates,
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
            claims=checked,
            margins=margins(design, motors),
            animation=page,
            cfg=configs["paper"],
            certificates=certificates,
            compared=compared,
        ),
    )
    worst = max(results["paper"].summary()["max_abs_tracking_error"])
    from drake_ff.sim.verdict import verdict_of

    verdicts = {
        name: verdict_of(res, configs.get(name, cfg), motors)
        for name, res in results.items()
        if name in configs
    }
    return {
        "out": out,
        "results": results,
        "worst": worst,
        "verdicts": verdicts,
        "compared": compared,
        "certificates": certificates,
    }


def _run_compared(preset, configs, checks, motors, out, results, *, realistic):
    """The scenarios again with ``preset``'s design; adds them to ``results``.

    Returns:
        ``{"preset", "design"}`` (the paper scenario's design), or
        ``{"preset", "refused"}`` when the design is refused.
    """
    from drake_ff.config import replace
    from drake_ff.errors import DesignError
    from drake_ff.sim.runs import guarded_run, write_run

    cfgs = {s: replace(c, **{"controller.preset": preset}) for s, c in configs.items()}
    try:
        designs = dict.fromkeys(cfgs, scenario_design(cfgs["paper"], motors))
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


def margins(design, motors) -> tuple:
    """The report's continuous-loop margins: rotors only, and with the arm at rest."""
    from drake_ff.studies import analysis

    return (
        analysis.margins(design, sample_rates=()),
        analysis.margins(
            design,
            sample_rates=(),
            extra_inertia=analysis.arm_inertia_at_rest(motors),
        ),
    )
