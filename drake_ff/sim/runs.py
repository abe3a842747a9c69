"""Running a configuration and writing its results (used by the commands).

``results.npz`` holds the logged arrays (SI units; ``t`` is (N,), the others
N x 6); ``summary.json`` the per-joint figures and the run's metadata.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np

from drake_ff import design as design_mod
from drake_ff.config import Config
from drake_ff.errors import ConfigError, DesignError
from drake_ff.output.files import atomic_write_json, atomic_write_npz, run_metadata
from drake_ff.robots.motors import MotorSet
from drake_ff.sim.closed_loop import Results, motors_for


def design_from_json(data, motors: MotorSet, *, source: str = "design file"):
    """Rebuilds a Design saved by ``drake-ff design --json``.

    The motor model each joint was designed for is the file's ``motor`` block
    (R, L, Km, Kb, Jm, Bm, G); the other motor fields (limits, Coulomb
    friction) come from ``motors``. The gains are checked against the file's
    poles: a file whose gains do not give its own poles is refused.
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
            p = int(entry["p"])
            d = design_mod.gains_from_table(
                motor, entry["K"], entry["mu"], p=p, b_coeffs=entry.get("b")
            )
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


def summary_data(results: Results, cfg: Config, design, **extra) -> dict:
    """The content of summary.json.

    Its ``design`` is the design that ran (:func:`design_record`); when it
    came from a design file, ``config.design`` says so instead of repeating
    the configuration's unused section.
    """
    s = results.summary()
    s["joints"] = [d.name for d in design]
    s["integrator"] = cfg.simulation.integrator
    s["accuracy"] = cfg.simulation.accuracy
    s["initial_condition"] = cfg.simulation.initial_condition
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
        # The configuration's design section did not run: say what did, so
        # that config.design.p never contradicts the gains in "design".
        s["config"]["design"] = {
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


def write_results(out, results: Results, cfg: Config, design, **extra) -> dict:
    """Writes results.npz and summary.json into ``out`` (atomically)."""
    out = Path(out)
    atomic_write_npz(out / "results.npz", results.arrays())
    summary = summary_data(results, cfg, design, **extra)
    atomic_write_json(out / "summary.json", summary)
    return summary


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


__all__ = [
    "design_from_json",
    "load_design_file",
    "limits_of",
    "motors_for",
    "summary_data",
    "within_limits",
    "write_results",
]
