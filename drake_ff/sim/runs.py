"""Running a specification and writing its results (the commands' library).

- :func:`refuse_unused_sections`: a command refuses a section it would not
  apply (so no section is accepted and ignored);
- :func:`guarded_run`: the pre-run limit check, then the run under the
  divergence guard (and a progress bar);
- :func:`write_run`: ``results.npz`` (the logged arrays,
  SI units; ``t`` is (N,), the others N x n for n joints) or
  ``results_partial.npz``, ``summary.json`` (per-joint figures and the run's
  metadata) (the PNG figures: drake_ff.output.plots.write_run_figures);
- :func:`load_design_file`: a design saved by ``drake-ff design --json``.
"""

from __future__ import annotations

import dataclasses
import json
import logging
from pathlib import Path

import numpy as np

from drake_ff import design as design_mod
from drake_ff.config import LoopSpec
from drake_ff.errors import ConfigError, DesignError
from drake_ff.files import atomic_write_json, atomic_write_npz, run_metadata
from drake_ff.robots.motors import MotorSet
from drake_ff.sim.closed_loop import (
    Results,
    build_closed_loop,
    nominal_motors,
    simulate,
)

log = logging.getLogger("drake_ff")

#: The file names of complete and of partial (guard-stopped) results.
RESULTS_FILE = "results.npz"
PARTIAL_FILE = "results_partial.npz"


def refuse_unused_sections(cfg: LoopSpec, command: str) -> None:
    """Refuses what ``command`` would not apply, naming the section.

    ``sweep:`` is used by ``drake-ff sweep`` alone; ``paper`` runs both plant
    kinds itself, so ``robot.plant`` must keep its default there; ``animate``
    needs the arm.

    Raises:
        ConfigError: naming the section, its value and what is allowed.
    """
    if command != "sweep" and not cfg.sweep.is_default():
        raise ConfigError(
            f"sweep: the section varies parameters, but only 'drake-ff sweep' "
            f"uses it and '{command}' would ignore it; allowed: no sweep "
            "section (or its defaults) here, or run drake-ff sweep"
        )
    if command == "paper" and cfg.robot.plant != "arm":
        raise ConfigError(
            f"robot.plant = {cfg.robot.plant!r}: 'paper' runs both plant kinds "
            "(rotors_only, then arm) itself; allowed: 'arm' (the default), or "
            "drake-ff simulate for one kind"
        )
    if command == "animate" and cfg.robot.plant != "arm":
        raise ConfigError(
            f"robot.plant = {cfg.robot.plant!r} has no arm to animate; allowed: 'arm'"
        )


def design_from_json(data, motors: MotorSet, *, source: str = "design file"):
    """Rebuilds a Design saved by ``drake-ff design --json``.

    The motor model each joint was designed for is the file's
    ``design_motor`` block (R, L, Km, Kb, Jm, Bm, G), or its ``motor`` block
    in a file without one (0.1.0); ``motor`` is the motor the design was made
    for as simulated. The other motor fields (limits, Coulomb friction) come
    from ``motors``. The gains are checked against the file's poles: a file
    whose gains do not give its own poles is refused.
    """
    if not isinstance(data, dict) or not isinstance(data.get("joints"), list):
        raise ConfigError(f"{source}: expected a mapping with a list 'joints'")
    if len(data["joints"]) != len(motors):
        raise ConfigError(
            f"{source}: {len(data['joints'])} joints; allowed: {len(motors)}"
        )
    names = {
        "R": "resistance",
        "L": "inductance",
        "Km": "torque_constant",
        "Kb": "back_emf_constant",
        "Jm": "rotor_inertia",
        "Bm": "viscous_friction",
        "G": "gear_ratio",
    }
    joints = []
    for j, (entry, m) in enumerate(zip(data["joints"], motors, strict=True)):
        where = f"{source}: joints[{j}]"
        try:
            if entry["name"] != m.name:
                raise ConfigError(
                    f"{where}.name = {entry['name']!r}; "
                    f"allowed: {m.name!r} (model order)"
                )
            motor = dataclasses.replace(
                m, **{f: float(entry["motor"][k]) for k, f in names.items()}
            )
            motor.validate(where=f"{where}.motor")
            block = "design_motor" if "design_motor" in entry else "motor"
            model_motor = dataclasses.replace(
                m, **{f: float(entry[block][k]) for k, f in names.items()}
            )
            model_motor.validate(where=f"{where}.{block}")
            p = int(entry["p"])
            d = design_mod.gains_from_table(
                model_motor, entry["K"], entry["mu"], p=p, b_coeffs=entry.get("b")
            )
            d.motor = motor
            if block == "design_motor" and design_mod.motor_to_json(
                model_motor
            ) != design_mod.motor_to_json(motor):
                d.design_motor = model_motor
            d.k0 = float(entry["k0"])
            d.outer_poles = np.linalg.eigvals(design_mod.outer_closed_loop(d))
            stored = [complex(re, im) for re, im in entry["outer_poles"]]
        except (KeyError, TypeError, ValueError) as e:
            if isinstance(e, ConfigError):
                raise
            raise ConfigError(f"{where}: missing or malformed field ({e})") from None
        mismatch = design_mod.scaled_mismatch(
            design_mod.charpoly(design_mod.outer_closed_loop(d)),
            design_mod.real_poly(stored),
        )
        if mismatch > 1e-6:
            raise DesignError(
                f"{where}: the gains give outer poles that miss the file's "
                f"outer_poles by {mismatch:.3g} (relative); allowed: <= 1e-6"
            )
        d.outer_poles = np.asarray(stored)
        d.outer_mismatch = mismatch
        joints.append(d)
    ps = {d.p for d in joints}
    if len(ps) != 1:
        raise ConfigError(
            f"{source}: joints have different p {sorted(ps)}; allowed: one p"
        )
    return design_mod.Design(joints=joints, source=source)


def load_design_file(path, motors: MotorSet):
    try:
        data = json.loads(Path(path).read_text())
    except FileNotFoundError:
        raise ConfigError(f"design file '{path}' does not exist") from None
    except (OSError, json.JSONDecodeError) as e:
        raise ConfigError(f"design file '{path}' cannot be read as JSON: {e}") from None
    return design_from_json(data, motors, source=f"design file '{path}'")


def run_name(cfg: LoopSpec) -> str:
    """What ran, in a few words: the robot, the trajectory (kind, or the CSV
    file's name), the controller and the servo (for the console, summary.json,
    plots and reports)."""
    from drake_ff.config import CsvFile, controller_name

    robot = cfg.robot.resolve().name
    tr = cfg.trajectory
    what = f"CSV {Path(tr.path).name}" if isinstance(tr, CsvFile) else type(tr).__name__
    if cfg.robot.plant != "arm":
        what += ", rotors only"
    controller = controller_name(cfg.controller)
    preset = getattr(cfg.controller, "preset", None)
    if preset:
        controller += f" ({preset})"
    parts = [robot, what, controller]
    s = cfg.deviations.sampling
    if s.rate > 0:
        servo = f"{s.rate:g} Hz servo"
        if s.delay:
            servo += ", 1 sample of delay"
        if cfg.deviations.sensing.encoder:
            servo += ", encoder"
        parts.append(servo)
    return " / ".join(parts)


def summary_data(results: Results, cfg: LoopSpec, design, **extra) -> dict:
    """The content of summary.json.

    Its ``design`` is the design that ran (:func:`design_record`); when it
    came from a design file, ``config.design`` says so instead of repeating
    the configuration's unused section.
    """
    s = results.summary()
    s["run"] = run_name(cfg)
    s["joints"] = [d.name for d in design]
    s["integrator"] = cfg.simulation.integrator
    s["accuracy"] = cfg.simulation.accuracy
    s["initial_condition"] = cfg.simulation.initial_condition
    s["systems"] = cfg.simulation.systems
    s["scenario"] = cfg.scenario
    s["units"] = {
        "tracking_error": "rad",
        "voltage": "V",
        "current": "A",
        "joint_velocity": "rad/s",
        "wall_time_s": "s",
    }
    s |= run_metadata(cfg, design=design_record(design), **extra)
    if design.source != design_mod.Design.source:
        # The configuration's pole design did not run: say what did, so
        # that config.controller.p never contradicts the gains in "design".
        s["config"]["controller"] = {
            "kind": s["config"]["controller"].get("kind"),
            "not_used": f"the run used the design from {design.source}; see 'design'",
            "p": design.p,
        }
    return s


def design_record(design) -> dict:
    """The design that ran, for summary.json: its source, p, poles and gains."""
    data = design.to_json()
    return {
        "source": design.source,
        "p": design.p,
        "outer_poles": [j["outer_poles"] for j in data["joints"]],
        "inner_poles": [j["inner_poles"] for j in data["joints"]],
        **data,
    }


def limits_of(motors: MotorSet) -> dict:
    """Per-joint voltage, current and joint-speed limits (joint side)."""
    return {
        "voltage": np.array(motors.column("voltage_limit")),
        "current": np.array(motors.column("current_limit")),
        "joint_speed": np.array(motors.column("speed_limit"))
        / np.array(motors.column("gear_ratio")),
    }


def within_limits(results: Results, motors: MotorSet) -> dict:
    """Which limits the run kept, per joint (booleans)."""
    lim = limits_of(motors)
    return {
        "voltage": (np.max(np.abs(results.voltage), 0) <= lim["voltage"]).tolist(),
        "current": (np.max(np.abs(results.current), 0) <= lim["current"]).tolist(),
        "joint_speed": (np.max(np.abs(results.qd), 0) <= lim["joint_speed"]).tolist(),
    }


def guarded_run(
    cfg,
    design,
    motors,
    *,
    strict: bool = False,
    violations=None,
    meshcat=False,
    check_certificate: bool = True,
):
    """Checks the limits, then simulates with the divergence guard.

    Args:
        cfg: the specification (every section applies).
        design: the controller's gains.
        motors: the nominal motors (their limits for the pre-run check).
        strict: a trajectory beyond a limit is an error, not a warning.
        violations: the limit check's result when the caller has already
            made it (then it is not repeated).
        meshcat: serve a live Meshcat view (localhost) and run at real time.
        check_certificate: check the design's robustness certificate first
            (drake_ff.sim.certificate.pre_run_check: a warning, an error
            with ``strict``); False when the caller has checked it.

    Returns:
        ``(results, guard, violations)``: the Results (``partial`` after a
        guard stop), the guard (its ``stop`` says why) and the pre-run
        limit violations.

    Raises:
        ConfigError: with ``strict`` and a trajectory beyond a limit.
    """
    from drake_ff.sim.guard import DivergenceGuard
    from drake_ff.sim.limits import check_before_run
    from drake_ff.sim.progress import ProgressBar

    if violations is None:
        violations = check_before_run(cfg, motors, strict=strict)
    if check_certificate:
        from drake_ff.sim.certificate import pre_run_check

        pre_run_check(cfg, design, motors, strict=strict)

    extend, viewer = None, None
    if meshcat:
        from drake_ff.sim.meshcat import live_meshcat_extend

        viewer, extend = live_meshcat_extend()
        logging.getLogger("drake_ff").warning("Meshcat live view: %s", viewer.web_url())
    loop = build_closed_loop(cfg, design=design, extend=extend)
    guard = DivergenceGuard(loop)
    with ProgressBar(cfg.simulation.duration, desc=run_name(cfg)) as bar:
        results = simulate(
            cfg, loop=loop, monitors=[guard, bar], realtime_rate=1.0 if meshcat else 0.0
        )
    results.info["run"] = run_name(cfg)
    if viewer is not None:
        from drake_ff.sim.meshcat import draw_paths

        draw_paths(viewer, loop, results)
    if results.partial and guard.stop is None:
        # Something else ended the run early; keep its reason.
        guard.stop = {"message": results.info.get("stop_message", "stopped early")}
    return results, guard, violations


def write_run(out, results, cfg, design, guard, violations, motors) -> dict:
    """Writes a complete or a partial run into ``out``; returns summary.json's data.

    A complete run: results.npz and summary.json. A guard-stopped run:
    results_partial.npz and summary.json with ``"partial": true`` and the
    stop's facts under ``"stopped"``. The other kind's stale file from an
    earlier run into the same folder is removed, so that the folder never
    holds a results file that disagrees with its summary.json.
    """
    from drake_ff.sim.limits import check_results
    from drake_ff.sim.verdict import log_verdict, verdict_of

    out = Path(out)
    results.info.setdefault("run", run_name(cfg))
    verdict = verdict_of(results, cfg, motors)
    log_verdict(verdict, run_name(cfg))
    extra = {
        "verdict": verdict,
        "limit_warnings": [v.message() for v in violations],
        "limits_exceeded_in_run": [v.message() for v in check_results(results, motors)],
    }
    if results.partial:
        name, stale = PARTIAL_FILE, RESULTS_FILE
        extra["stopped"] = {k: v for k, v in guard.stop.items() if k != "joint_index"}
    else:
        name, stale = RESULTS_FILE, PARTIAL_FILE
    # The stale file goes first: an interruption between the two steps leaves
    # neither file, never a mismatched pair.
    (out / stale).unlink(missing_ok=True)
    atomic_write_npz(out / name, results.arrays())
    summary = summary_data(results, cfg, design, results_file=name, **extra)
    atomic_write_json(out / "summary.json", summary)
    return summary


__all__ = [
    "PARTIAL_FILE",
    "RESULTS_FILE",
    "design_from_json",
    "guarded_run",
    "limits_of",
    "load_design_file",
    "nominal_motors",
    "refuse_unused_sections",
    "summary_data",
    "within_limits",
    "write_run",
]
