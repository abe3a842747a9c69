"""drake-ff design: the verified gains of every joint.

Per joint: the motor parameters the design uses, K, k0, mu (the p gains on
y' and its derivatives first, then the three on z), p, and the inner and
outer poles, each verified by its characteristic polynomial, and why the
poles are where they are (the default's reason per joint, or the
configuration's design.outer_poles).
"""

from __future__ import annotations

import numpy as np

from drake_ff.commands._common import add_config_option, add_parser, config_from_args


def register(sub) -> None:
    p = add_parser(
        sub,
        "design",
        "pole-placement design of K, k0 and mu for every joint",
        __doc__,
        "drake-ff design --json > design.json",
    )
    add_config_option(p)
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")
    p.set_defaults(func=run)


def _poles(poles) -> str:
    parts = []
    for z in np.asarray(poles, complex):
        parts.append(
            f"{z.real:.4g}" if abs(z.imag) < 1e-12 else f"{z.real:.4g}{z.imag:+.4g}j"
        )
    return "[" + ", ".join(parts) + "]"


def run(args) -> int:
    from drake_ff.design import default_poles
    from drake_ff.output.files import to_json_text
    from drake_ff.sim.closed_loop import design_for

    cfg = config_from_args(args)
    design = design_for(cfg)
    if args.json:
        print(to_json_text(design.to_json()), end="")
        return 0
    print(f"design: p = {design.p}; mu order: {design.to_json()['mu_order']}")
    for d in design:
        m = d.motor
        print(
            f"{d.name}: R={m.resistance:g} ohm L={m.inductance:g} H Km=Kb="
            f"{m.torque_constant:g} Jm={m.rotor_inertia:g} Bm={m.viscous_friction:g} "
            f"|G|={m.gear_ratio:g}"
        )
        print(f"  K  = {np.array2string(d.K, precision=6)}   k0 = {d.k0:.6g}")
        print(f"  mu = {np.array2string(d.mu, precision=6)}")
        print(
            f"  inner poles {_poles(d.inner_poles)}  (mismatch {d.inner_mismatch:.1e})"
        )
        print(
            f"  outer poles {_poles(d.outer_poles)}  (mismatch {d.outer_mismatch:.1e})"
        )
        if getattr(cfg.controller, "outer_poles", None) is None:
            print(f"  why: {default_poles(m, design.p).reason}")
        else:
            print("  why: the configuration's controller.outer_poles")
    return 0
