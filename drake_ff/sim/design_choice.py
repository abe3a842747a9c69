"""From a configuration to its design: preset, design inertia and the arm check.

:func:`design_for_config` is what :func:`drake_ff.sim.closed_loop.design_for`
returns. It

1. takes the poles of ``controller.outer_poles`` or of the preset
   (the robot's design file, ``Robot.presets``; a robot without one: the
   rule relative to each motor's model, ``drake_ff.design.motor_rule_poles``);
2. computes the design inertia per joint from ``controller.inertia`` (or the
   preset's rule): the rotor's ``G^2 Jm``, plus the arm's mean ``M_jj`` along
   the configured trajectory for ``rotor+arm-mean`` (nothing on the
   rotors-only plant, which has no arm), or plus the given values;
3. refuses a design whose loop is unstable somewhere over the arm's inertia
   range (bare arm over the workspace and the trajectory, up to the
   configured payload; nominal motors), naming the joint, the inertia and
   the eigenvalue, unless ``controller.allow_unstable`` is true. That is the
   0.1.0 p = 2 design's fate: an eigenvalue at +2.3 1/s on the arm.
"""

from __future__ import annotations

import dataclasses
from functools import lru_cache

import numpy as np

from drake_ff import design as design_mod
from drake_ff.errors import DesignError

#: Samples of the trajectory for its mean and range of M_jj.
TRAJECTORY_SAMPLES = 201


def trajectory_samples(cfg, points: int = TRAJECTORY_SAMPLES) -> np.ndarray:
    """Desired joint angles [rad] along the configured trajectory, (points, n)."""
    from drake_ff.sim.factories import make_trajectory, nominal_motors

    t = np.linspace(0.0, cfg.simulation.duration, points)
    traj = make_trajectory(cfg, len(nominal_motors(cfg)))
    return np.asarray(traj.values(t)[0]).reshape(points, -1)


def has_arm(cfg) -> bool:
    """True when the configured plant is the arm (not the rotors alone)."""
    return cfg.scenario == "paper"


def _payload(cfg) -> float:
    return float(cfg.deviations.payload.mass)


def _mass_scale(cfg, n: int) -> tuple:
    return tuple(float(x) for x in cfg.deviations.mismatch.per_joint("mass_scale", n))


@lru_cache(maxsize=32)
def _arm_cached(motor_key, traj_key, payload: float, mass_scale: float):
    from drake_ff.robots import arm_inertia

    motors, traj = motor_key[1].motors, np.array(traj_key)
    scale = mass_scale[0] if len(set(mass_scale)) == 1 else list(mass_scale)
    return arm_inertia(
        motors, trajectory_q=traj, payload_mass=payload, mass_scale=scale
    )


def arm_report(cfg, motors, payload: float | None = None):
    """Per joint the arm-inertia figures (``drake_ff.robots.arm_inertia``), cached.

    Args:
        cfg: the configuration (its trajectory, duration, link mass scale).
        motors: the motor set.
        payload: the payload of the ``*_payload`` figures [kg]; default the
            configured one.
    """
    payload = _payload(cfg) if payload is None else float(payload)
    traj = trajectory_samples(cfg)
    key = (tuple(m.reflected_inertia for m in motors), _Frozen(motors))
    return _arm_cached(
        key,
        tuple(map(tuple, np.round(traj, 12))),
        payload,
        _mass_scale(cfg, len(motors)),
    )


class _Frozen:
    """A motor set as a cache key (by its parameters)."""

    def __init__(self, motors):
        self.motors = motors
        self._key = (
            tuple(
                tuple(
                    (f.name, getattr(m, f.name))
                    for f in dataclasses.fields(m)
                    if f.compare
                )
                for m in motors
            ),
            id(getattr(motors, "robot", None)),
        )

    def __hash__(self):
        return hash(self._key)

    def __eq__(self, other):
        return isinstance(other, _Frozen) and self._key == other._key

    def __iter__(self):
        return iter(self.motors)

    def __len__(self):
        return len(self.motors)

    def __getitem__(self, i):
        return self.motors[i]


def arm_ranges(cfg, motors, payload_max: float | None = None) -> list[tuple]:
    """Per joint ``(min, max)`` of the arm's inertia [kg m^2]; (0, 0) without arm.

    The minimum is the bare arm's (workspace grid and trajectory), the maximum
    with ``payload_max`` (default: the configured payload) at the flange.
    """
    if not has_arm(cfg):
        return [(0.0, 0.0)] * len(motors)
    rep = arm_report(cfg, motors, payload_max)
    return [(j.arm_min, j.arm_max) for j in rep]


def inertia_rule(cfg) -> tuple[str, object]:
    """``(preset name, rule)``: the rule is a name or a list of arm inertias.

    ``controller.inertia: null`` means the preset's rule for the preset's poles,
    and ``rotor`` (the paper's procedure, as in 0.1.0) for poles given in
    ``controller.outer_poles``: poles chosen for one nominal model are not silently
    moved to another.
    """
    from drake_ff.sim.factories import nominal_motors, pole_design_of

    d = pole_design_of(cfg)
    preset = design_mod.resolve_preset(nominal_motors(cfg), d.preset)
    name = design_mod.MOTOR_RULE if preset is None else preset.name
    if d.inertia is not None:
        return name, d.inertia
    if d.outer_poles is not None:
        return name, "rotor"
    # The motor rule is relative to the motor on the arm's mean inertia.
    return name, "rotor+arm-mean" if preset is None else preset.inertia


def design_inertia(cfg, motors) -> list | None:
    """Per joint the design inertia [kg m^2], or None for the rotors alone."""
    _, rule = inertia_rule(cfg)
    if rule == "rotor":
        return None
    if rule == "rotor+arm-mean":
        if not has_arm(cfg):
            return None
        rep = arm_report(cfg, motors, 0.0)
        return [j.rotor + j.arm_mean for j in rep]
    return [m.reflected_inertia + float(x) for m, x in zip(motors, rule, strict=True)]


def unstable_on_arm(design, ranges, points: int = 9) -> list[dict]:
    """The joints whose loop (nominal motors) is unstable over their arm range.

    Returns:
        per unstable joint ``{"joint", "arm_inertia", "eigenvalue"}`` at the
        inertia with the rightmost eigenvalue.
    """
    from drake_ff.sim.certificate import continuous_loop, inertia_grid

    out = []
    for d, (lo, hi) in zip(design, ranges, strict=True):
        worst = None
        for a in inertia_grid(lo, hi, points):
            A, B, C = continuous_loop(d, d.motor, a)
            ev = np.linalg.eigvals(A + B @ C)
            z = ev[int(np.argmax(ev.real))]
            if z.real >= 0 and (worst is None or z.real > worst[1].real):
                worst = (float(a), complex(z))
        if worst is not None:
            out.append(
                {"joint": d.name, "arm_inertia": worst[0], "eigenvalue": worst[1]}
            )
    return out


def design_for_config(cfg, motors) -> design_mod.Design:
    """The verified design of ``cfg`` (module docstring).

    Raises:
        DesignError: bad poles, or a design unstable on the arm without
            ``controller.allow_unstable``.
    """
    from drake_ff.config import parse_poles
    from drake_ff.sim.factories import pole_design_of

    d = pole_design_of(cfg)
    preset, rule = inertia_rule(cfg)
    design = design_mod.design_all(
        motors,
        p=d.p,
        outer_poles=parse_poles(d.outer_poles, "controller.outer_poles"),
        inner_poles=parse_poles(d.inner_poles, "controller.inner_poles"),
        b_coeffs=d.b,
        design_inertia=design_inertia(cfg, motors),
        preset=preset,
    )
    design.info = {
        "preset": preset,
        "poles": "controller.outer_poles" if d.outer_poles is not None else preset,
        "inertia": rule if isinstance(rule, str) else "per-joint values",
    }
    if not d.allow_unstable:
        bad = unstable_on_arm(design, arm_ranges(cfg, motors))
        if bad:
            from drake_ff.sim.guard import demand_evidence

            b = bad[0]
            z = b["eigenvalue"]
            demand = demand_evidence(config=cfg, motors=motors)
            raise DesignError(
                f"design refused: {b['joint']} is unstable on the arm (eigenvalue "
                f"{z.real:.4g}{z.imag:+.4g}j 1/s with arm inertia "
                f"{b['arm_inertia']:.4g} kg m^2, nominal motors)"
                + (f" and {len(bad) - 1} more joint(s)" if len(bad) > 1 else "")
                + "; allowed: a design stable over the arm's inertia range (e.g. "
                "the default preset), or controller.allow_unstable: true to run it "
                "anyway" + (f"; likely cause: {demand}" if demand else "")
            )
    return design
