"""The paper's compensator against three baselines, one harness.

Runs the robust feedforward compensator, its feedforward branch alone (no mu
loop), computed torque with a PI current loop, and independent-joint PD
voltage control on one specification (every section applies to all of
them, :func:`drake_ff.studies.robustness.run_case`); times one control update
of each and counts its operations. :func:`robustness_matrix` runs the
standard robustness cases; :func:`compare_realistic` every controller on the
realistic sampled servo (:mod:`drake_ff.studies.servo`), and
:func:`servo_study` its effect budget, friction and seed studies.
:func:`run_compare` is ``drake-ff compare``: it puts these together, writes
every file and hands each part to the caller as it is done, so that the
command only prints.
"""

from __future__ import annotations

import logging

import numpy as np

from drake_ff.config import CONTROLLER_NAMES
from drake_ff.systems import baselines

log = logging.getLogger(__name__)

#: Studies of the realistic servo scenario (:func:`servo_study`).
SERVO_STUDIES = ("budget", "friction", "seeds")


def electrical_energy(res) -> list:
    """Per joint, the energy the amplifier delivers, integral of v i dt [J]."""
    power = res.voltage * res.current
    return np.trapezoid(power, res.t, axis=0).tolist()


def compare(cfg, *, repeats: int = 2000) -> tuple[dict, dict]:
    """Runs every controller on ``cfg``; returns the comparison data and runs.

    The configured controller runs as configured; the others with their
    defaults and the configured pole design
    (:func:`drake_ff.config.controller_of_name`). Every other section of
    ``cfg`` applies to all of them.
    """
    from drake_ff.config.bounds import PAPER_BOUND
    from drake_ff.sim.factories import control_law, design_for, nominal_motors
    from drake_ff.studies.robustness import run_case, with_controller

    motors = nominal_motors(cfg)
    design = design_for(cfg, motors)
    entries, runs, specs = [], {}, {}
    for name in CONTROLLER_NAMES.values():
        case = run_case(cfg, name, design=design, keep_results=True)
        spec = with_controller(cfg, name).controller
        specs[name] = spec
        controller = control_law(spec, design, motors, cfg)
        timing = baselines.time_update(controller, len(design), repeats=repeats)
        entry = _case_entry(name, case, runs, with_controller(cfg, name), motors)
        entry["operations_per_update"] = baselines.operation_counts(name, design)
        entry["update_time_s"] = timing
        entry["notes"] = entry.pop("notes")  # last, as compare.json always had it
        entries.append(entry)
    ct, pd = specs["computed_torque"], specs["pd_voltage"]
    gains = {
        "computed_torque": {
            "outer_natural_frequency_rad_s": ct.bandwidth,
            "outer_damping": 1.0,
            "current_loop_bandwidth_rad_s": ct.current_bandwidth,
        },
        "pd_voltage": dict(
            zip(
                ("kp_v_per_rad", "kd_v_s_per_rad"),
                (g.tolist() for g in baselines.pd_gains(design, damping=pd.damping)),
                strict=True,
            )
        ),
    }
    from drake_ff.robots import make_plant
    from drake_ff.sim.factories import plant_kind

    ct_plant = make_plant(motors, kind=plant_kind(cfg))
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
    import dataclasses

    from drake_ff.config.bounds import PAPER_BOUND
    from drake_ff.sim.factories import design_for
    from drake_ff.studies import servo

    design = design_for(cfg)
    spec = servo.servo_spec(cfg, servo.REALISTIC)
    motors = spec.robot.load_motors()
    entries, runs = [], {}
    for name in CONTROLLER_NAMES.values():
        case = servo.run_servo_case(
            cfg, servo.REALISTIC, name, design=design, keep_results=True
        )
        entries.append(_case_entry(name, case, runs, spec, motors))
    return {
        "bound_rad": PAPER_BOUND,
        "scenario": "realistic",
        "servo": dataclasses.asdict(servo.REALISTIC),
        "controllers": entries,
    }, runs


def _case_entry(name: str, case, runs: dict, cfg=None, motors=None) -> dict:
    """One controller's row of a comparison; its results go into ``runs``.

    With the specification that ran and the nominal motors, the row has the
    run's verdict (:mod:`drake_ff.sim.verdict`), also logged.
    """
    metrics = dict(case.summary)
    verdict = None
    if case.results is not None:
        metrics["electrical_energy_j"] = electrical_energy(case.results)
        runs[name] = case.results
        if cfg is not None and motors is not None:
            from drake_ff.sim.verdict import log_verdict, verdict_of

            verdict = verdict_of(case.results, cfg, motors)
            log_verdict(verdict, name)
    return {
        "name": name,
        "max_error_rad": case.max_error,
        "meets_paper_bound": case.meets_bound,
        "diverged": case.diverged,
        "metrics": metrics,
        **({"verdict": verdict} if verdict is not None else {}),
        "notes": case.notes,
    }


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
    from drake_ff.config import replace
    from drake_ff.sim.factories import design_for
    from drake_ff.studies.robustness import run_case, standard_cases

    design = design_for(cfg)
    out = {}
    for case, fields in standard_cases().items():
        c = replace(cfg, **fields)
        row = {}
        for name in CONTROLLER_NAMES.values():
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


def split_studies(names) -> tuple[list[str], list[str]]:
    """The break-point searches and the servo studies among ``names``.

    ``all`` stands for every break-point search
    (:data:`drake_ff.studies.robustness.STUDIES`); each name is kept once, in
    the order first given.

    Raises:
        ConfigError: a name that is neither, naming the allowed ones.
    """
    from drake_ff.errors import ConfigError
    from drake_ff.studies.robustness import STUDIES

    studies, servo_studies = [], []
    for s in names:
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
    return list(dict.fromkeys(studies)), list(dict.fromkeys(servo_studies))


def preset_configs(cfg, presets) -> dict:
    """``{preset: cfg with controller.preset}`` for ``compare --presets``.

    Raises:
        ConfigError: an unknown preset, a repeated one, or a configuration
            whose controller is not the paper's compensator with a preset's
            poles (its own ``controller.outer_poles`` or ``inertia``).
    """
    from drake_ff.config import replace
    from drake_ff.config.spec import RobustFeedforward
    from drake_ff.errors import ConfigError

    robot_presets = cfg.robot.resolve().presets
    if robot_presets is None:
        raise ConfigError(
            f"--presets {','.join(presets)}: robot '{cfg.robot.resolve().name}' "
            "has no design file; allowed: --presets only for a robot with one"
        )
    names = [robot_presets.get(p, where="--presets").name for p in presets]
    if len(set(names)) != len(names):
        raise ConfigError(
            f"--presets {','.join(presets)}: a preset named twice; allowed: "
            "distinct names of the robot's design file"
        )
    c = cfg.controller
    if type(c) is not RobustFeedforward:
        raise ConfigError(
            f"--presets with controller {type(c).__name__}; allowed: the "
            "RobustFeedforward controller, whose poles the presets give"
        )
    for key in ("outer_poles", "inertia"):
        if getattr(c, key) is not None:
            raise ConfigError(
                f"--presets with controller.{key} = {getattr(c, key)!r}; allowed: "
                f"controller.{key}: null, so that each preset's own applies"
            )
    return {p: replace(cfg, **{"controller.preset": p}) for p in names}


def run_compare(
    cfg,
    out_dir,
    *,
    scenario: str = "ideal",
    cases: bool = False,
    studies=(),
    repeats: int = 2000,
    strict: bool = False,
    on_part=None,
    presets=(),
) -> dict:
    """``drake-ff compare``: the comparison, its extra studies, every file.

    With ``presets`` (names of the robot's design presets, e.g. ``("robust",
    "paper-rotor-only")``) the whole run below is made once per preset, into
    ``out_dir/<preset>/`` (``on_part("preset", {"name"})`` before each), then
    the presets are set side by side in ``out_dir/presets.json``
    (:func:`presets_side_by_side`; ``on_part("presets", {"data", "file"})``).
    Returns then ``{"out", "presets": {name: the run's result}, "side_by_side"}``.

    In order: the specification's sections that compare cannot apply are
    refused and the study names checked (before anything runs); the
    certificate is checked (:func:`drake_ff.sim.certificate.pre_run_check`,
    refusing with ``strict``); the controllers run (``scenario`` ``"ideal"``:
    :func:`compare` with ``repeats`` timed updates each; ``"realistic"``:
    :func:`compare_realistic`), plus the robustness matrix with ``cases``,
    into ``out_dir/comparison.json`` and its figures; then each servo study
    (``out_dir/servo_NAME.json``, the budget also as ``budget.md``); then each
    break-point search (``study_NAME.png``), all in ``breakpoints.json``.

    Args:
        cfg: the specification.
        out_dir: the output folder (created).
        scenario: ``"ideal"`` or ``"realistic"``.
        cases: also run :func:`robustness_matrix`.
        studies: names for :func:`split_studies`.
        repeats: control updates timed per controller (ideal scenario).
        strict: refuse a design whose certificate misses its targets.
        on_part: called as ``on_part(kind, part)`` when each part is written:
            ``("comparison", {"data", "file"})``, ``("servo", {"name",
            "result", "table"})`` (``table``: the budget's Markdown, else
            None), ``("breakpoint", result)`` and ``("breakpoints", {"file"})``.

    Returns:
        ``{"out", "data", "servo": {name: result}, "breakpoints": [result]}``.
    """
    kwargs = {
        "scenario": scenario,
        "cases": cases,
        "studies": studies,
        "repeats": repeats,
        "strict": strict,
        "on_part": on_part,
    }
    if not presets:
        return _run_one(cfg, out_dir, **kwargs)
    from drake_ff.files import atomic_write_json, ensure_dir, run_metadata
    from drake_ff.sim.runs import refuse_unused_sections

    # Everything that can be refused is, before anything runs.
    refuse_unused_sections(cfg, "compare")
    split_studies(studies)
    configs = preset_configs(cfg, presets)
    out = ensure_dir(out_dir)
    runs = {}
    for name, c in configs.items():
        if on_part is not None:
            on_part("preset", {"name": name})
        runs[name] = _run_one(c, out / name, **kwargs)
    side = presets_side_by_side(runs)
    side["metadata"] = run_metadata(cfg)
    atomic_write_json(out / "presets.json", side)
    if on_part is not None:
        on_part("presets", {"data": side, "file": out / "presets.json"})
    return {"out": out, "presets": runs, "side_by_side": side}


def presets_side_by_side(runs: dict) -> dict:
    """The presets' runs side by side: per controller, case and study.

    Args:
        runs: {preset: :func:`run_compare`'s result for that preset}.

    Returns:
        ``{"presets": [names], "controllers": {controller: {preset: {
        "max_error_rad", "max_abs_voltage", "max_abs_current", "diverged",
        "meets_paper_bound"}}}, "cases": {case: {preset: max error of the
        paper's controller or None when diverged}} (with ``cases``),
        "breakpoints": {study: {preset: {"last_passing", "first_failing"}}},
        "bound_rad"}``.
    """
    names = list(runs)
    first = runs[names[0]]["data"]
    out = {"presets": names, "bound_rad": first["bound_rad"], "controllers": {}}
    for name, r in runs.items():
        for e in r["data"]["controllers"]:
            m = e["metrics"]
            out["controllers"].setdefault(e["name"], {})[name] = {
                "max_error_rad": e["max_error_rad"],
                "max_abs_voltage": max(m["max_abs_voltage"])
                if m.get("max_abs_voltage")
                else None,
                "max_abs_current": max(m["max_abs_current"])
                if m.get("max_abs_current")
                else None,
                "diverged": e["diverged"],
                "meets_paper_bound": e["meets_paper_bound"],
            }
    if "robustness_cases" in first:
        from drake_ff.config.spec import RobustFeedforward

        paper = CONTROLLER_NAMES[RobustFeedforward]
        out["controller_of_cases"] = paper
        out["cases"] = {}
        for name, r in runs.items():
            for case, entry in r["data"]["robustness_cases"].items():
                c = entry["controllers"][paper]
                out["cases"].setdefault(case, {})[name] = (
                    None if c["diverged"] else c["max_error_rad"]
                )
    out["breakpoints"] = {}
    for name, r in runs.items():
        for b in r["breakpoints"]:
            out["breakpoints"].setdefault(b["study"], {"label": b["label"]})[name] = {
                "last_passing": b["last_passing"],
                "first_failing": b["first_failing"],
            }
    return out


def _run_one(
    cfg,
    out_dir,
    *,
    scenario: str,
    cases: bool,
    studies,
    repeats: int,
    strict: bool,
    on_part,
) -> dict:
    """One design's compare run (:func:`run_compare` without ``presets``)."""
    from drake_ff.files import (
        atomic_write_json,
        atomic_write_text,
        ensure_dir,
        run_metadata,
    )
    from drake_ff.output.compare_plots import plot_comparison, plot_study
    from drake_ff.sim.certificate import pre_run_check
    from drake_ff.sim.closed_loop import design_for, nominal_motors
    from drake_ff.sim.runs import refuse_unused_sections
    from drake_ff.studies.robustness import find_breakpoint

    def report(kind, part):
        if on_part is not None:
            on_part(kind, part)

    refuse_unused_sections(cfg, "compare")
    breakpoint_studies, servo_studies = split_studies(studies)
    motors = nominal_motors(cfg)
    pre_run_check(cfg, design_for(cfg, motors), motors, strict=strict)
    out = ensure_dir(out_dir)
    if scenario == "realistic":
        data, runs = compare_realistic(cfg)
    else:
        data, runs = compare(cfg, repeats=repeats)
    if cases:
        data["robustness_cases"] = robustness_matrix(cfg)
    data["metadata"] = run_metadata(cfg)
    atomic_write_json(out / "comparison.json", data)
    plot_comparison(data, runs, out)
    report("comparison", {"data": data, "file": out / "comparison.json"})
    done = {"out": out, "data": data, "servo": {}, "breakpoints": []}
    for name in servo_studies:
        result = servo_study(cfg, name)
        result["metadata"] = run_metadata(cfg)
        atomic_write_json(out / f"servo_{name}.json", result)
        table = None
        if name == "budget":
            table = format_budget(result, motors.names)
            atomic_write_text(out / "budget.md", table)
        done["servo"][name] = result
        report("servo", {"name": name, "result": result, "table": table})
    if breakpoint_studies:
        for name in breakpoint_studies:
            r = find_breakpoint(cfg, name)
            done["breakpoints"].append(r)
            plot_study(r, out / f"study_{name}.png")
            report("breakpoint", r)
        atomic_write_json(
            out / "breakpoints.json",
            {"studies": done["breakpoints"], "metadata": run_metadata(cfg)},
        )
        report("breakpoints", {"file": out / "breakpoints.json"})
    return done
