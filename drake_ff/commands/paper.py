"""drake-ff paper: reproduce the paper (the main job).

Runs the "no-load" and "paper" scenarios with the default design (or the
configuration's), then the paper run on a realistic servo (issue 12: the
sampled compensator at 1 kHz with one sample of delay, a 1000-line encoder
and observer, angle noise, the motor file's voltage limit, the sourced
friction with its feedforward and a warm motor; --no-realistic skips it;
with --systems leaf the two scenarios run the card's LeafSystems and the
realistic one, whose sampled controller has no leaf kind, the compiled ones),
writes Figs. 2-6 as PNG files, results.npz and summary.json
of each scenario, report.md, which sets the measured figures beside the
paper's claims, animation.html (the paper run in Meshcat; --no-animation
skips it) and report.html: one self-contained page to open in a browser, with
the claims, the scenarios side by side, the figures, the design and its
stability margins, and a link to the animation.

Before the runs, each scenario's trajectory is checked against the joint,
speed, voltage and current limits (warnings, or an error with --strict): the
paper's trajectory takes joint 3 to 1 rad, beyond its +45 degree
limit, and this is reported. A run the divergence guard stops is written as
DIR/<scenario>/results_partial.npz with "partial": true in its summary.json;
no figures, claims or report are written then, and the command exits non-zero.
"""

from __future__ import annotations

import logging

from drake_ff.commands._common import (
    add_config_option,
    add_parser,
    add_systems_option,
    config_from_args,
)
from drake_ff.commands.simulate import add_strict_option

log = logging.getLogger("drake_ff")

#: The scenarios the paper shows, in the order they are run.
SCENARIOS = ("no-load", "paper")


def register(sub) -> None:
    p = add_parser(
        sub,
        "paper",
        "reproduce the paper's scenarios, figures and claims",
        __doc__,
        "drake-ff paper --out results/paper",
    )
    add_config_option(p)
    add_systems_option(p)
    p.add_argument("--out", metavar="DIR", required=True, help="output folder")
    add_strict_option(p)
    p.add_argument(
        "--no-realistic",
        action="store_true",
        help="skip the realistic servo scenario (1 kHz, delay, encoder, "
        "friction, warm motor) and its report column",
    )
    p.add_argument(
        "--no-animation",
        action="store_true",
        help="do not record DIR/animation.html (saves a run and 2-3 MB)",
    )
    p.set_defaults(func=run)


def run(args) -> int:
    from drake_ff.config import replace
    from drake_ff.errors import SimulationError
    from drake_ff.output.files import atomic_write_json, atomic_write_text, ensure_dir
    from drake_ff.sim.closed_loop import design_for, motors_for
    from drake_ff.sim.limits import check_before_run
    from drake_ff.sim.runs import guarded_run, refuse_unused_sections, write_run
    from drake_ff.studies import paper
    from drake_ff.studies.paper import without_arm

    cfg = config_from_args(args)
    refuse_unused_sections(cfg, "paper")
    motors = motors_for(cfg)
    configs = {s: without_arm(cfg) if s == "no-load" else cfg for s in SCENARIOS}
    # Each scenario runs its own design: the same poles on that plant's
    # inertia (the rotors alone without the arm); the report shows the arm's.
    designs = {s: design_for(c, motors) for s, c in configs.items()}
    design = designs["paper"]
    # Both scenarios are checked before either runs, so that --strict refuses
    # before anything is written.
    checks = {
        s: check_before_run(c, motors, strict=args.strict) for s, c in configs.items()
    }
    from drake_ff.studies.certificate import pre_run_check

    for s, c in configs.items():
        pre_run_check(c, designs[s], motors, strict=args.strict)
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
        out = ensure_dir(args.out) if out is None else out
        write_run(out / scenario, res, c, designs[scenario], guard, violations, motors)
        if res.partial:
            raise SimulationError(
                f"{scenario} scenario: {guard.stop['message']}; partial results in "
                f"{out / scenario}; no figures or report written"
            )
        results[scenario] = res
    if not args.no_realistic:
        from drake_ff.studies.servo import guarded_servo_run

        servo_cfg = cfg
        if cfg.simulation.systems == "leaf":
            # The realistic servo's sampled controller has no leaf kind, so
            # that run keeps the compiled systems (its summary.json says so).
            log.info(
                "realistic servo scenario: its sampled controller has no leaf "
                "kind; it runs with simulation.systems: compiled"
            )
            servo_cfg = replace(cfg, **{"simulation.systems": "compiled"})
        real, guard, real_cfg = guarded_servo_run(servo_cfg, design=design)
        write_run(out / paper.REALISTIC, real, real_cfg, design, guard, [], motors)
        if real.partial:
            log.warning(
                "warning: realistic servo scenario stopped: %s", guard.stop["message"]
            )
        else:
            results[paper.REALISTIC] = real
    figures = paper.write_figures(out, results, motors)
    atomic_write_json(out / "claims.json", paper.claims(design, motors, results))
    atomic_write_text(
        out / "report.md",
        paper.report_markdown(design, motors, results, figures, cfg=cfg),
    )
    animation = (
        "not recorded: --no-animation"
        if args.no_animation
        else _record_animation(configs["paper"], out)
    )
    atomic_write_text(
        out / "report.html",
        paper.report_html(
            design, motors, results, figures, animation=animation, cfg=configs["paper"]
        ),
    )
    worst = max(results["paper"].summary()["max_abs_tracking_error"])
    log.info(
        "paper scenario: max |theta - theta_d| = %.3e rad (paper: %.4f rad); open %s",
        worst,
        paper.PAPER_ERROR_BOUND,
        out / "report.html",
    )
    return 0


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
