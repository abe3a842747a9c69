"""drake-ff design: the verified gains of every joint and their certificate.

Per joint: the motor parameters, the inertia the gains are computed on (the
rotor's G^2 Jm, plus the arm's mean M_jj for the default preset) beside the
range of the arm's M_jj(q) (workspace grid and trajectory, with and without
payload), K, k0, mu (the p gains on y' and its derivatives first, then the
three on z), p, and the inner and outer poles, each verified by its
characteristic polynomial. Then the robustness certificate
(drake_ff.sim.certificate): per joint the worst margins over the arm's
inertia range and the motor-parameter box, continuous and sampled, and
Drake's linearization of the whole loop along the trajectory. --json
carries all of it: ``motor`` is the simulated motor, ``design_motor`` the
model the gains were computed on.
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
    p.add_argument(
        "--no-certificate",
        action="store_true",
        help="skip the robustness certificate (a few seconds)",
    )
    p.set_defaults(func=run)


def _poles(poles) -> str:
    parts = []
    for z in np.asarray(poles, complex):
        parts.append(
            f"{z.real:.4g}" if abs(z.imag) < 1e-12 else f"{z.real:.4g}{z.imag:+.4g}j"
        )
    return "[" + ", ".join(parts) + "]"


def run(args) -> int:
    from drake_ff.design import default_poles, resolve_preset
    from drake_ff.files import to_json_text
    from drake_ff.sim.certificate import certificate_for, summary_lines
    from drake_ff.sim.closed_loop import design_for

    cfg = config_from_args(args)
    design = design_for(cfg)
    cert = None if args.no_certificate else certificate_for(cfg, design)
    if args.json:
        data = design.to_json()
        if cert is not None:
            data["arm_inertia"] = cert.pop("arm_inertia")
            data["certificate"] = cert
        print(to_json_text(data), end="")
        return 0
    choice = design.info
    print(
        f"design: p = {design.p}; preset {choice.get('preset')!r}, poles from "
        f"{choice.get('poles')}, design inertia {choice.get('inertia')!r}; "
        f"mu order: {design.to_json()['mu_order']}"
    )
    arm = {j["name"]: j for j in (cert or {}).get("arm_inertia") or []}
    nominal = cfg.robot.load_motors()
    named = cfg.robot.named()
    same_model = named.model_path == cfg.robot.resolve().model_path
    own = named.load_motors() if same_model else nominal
    for j, d in enumerate(design):
        m = d.motor
        print(
            f"{d.name}: R={m.resistance:g} ohm L={m.inductance:g} H Km=Kb="
            f"{m.torque_constant:g} Jm={m.rotor_inertia:g} Bm={m.viscous_friction:g} "
            f"|G|={m.gear_ratio:g}"
        )
        line = (
            f"  inertia [kg m^2]: rotor G^2 Jm {m.reflected_inertia:.4g}, "
            f"design {d.design_inertia:.4g}"
        )
        if d.name in arm:
            a = arm[d.name]
            g, t = a["grid_min_mean_max"], a["trajectory_min_mean_max"]
            line += (
                f"; arm M_jj: workspace {g[0]:.4g}-{g[2]:.4g}, trajectory "
                f"{t[0]:.4g}-{t[2]:.4g} (mean {t[1]:.4g}), with "
                f"{a['payload_mass_kg']:g} kg up to {a['range_kg_m2'][1]:.4g}"
            )
        print(line)
        print(f"  K  = {np.array2string(d.K, precision=6)}   k0 = {d.k0:.6g}")
        print(f"  mu = {np.array2string(d.mu, precision=6)}")
        print(
            f"  inner poles {_poles(d.inner_poles)}  (mismatch {d.inner_mismatch:.1e})"
        )
        print(
            f"  outer poles {_poles(d.outer_poles)}  (mismatch {d.outer_mismatch:.1e})"
        )
        if getattr(cfg.controller, "outer_poles", None) is None:
            preset = resolve_preset(nominal, design.info.get("preset"))
            why = default_poles(m, design.p, joint=j, preset=preset)
            if preset is not None and nominal[j] != own[j]:
                # The design file's reasons were measured on the robot's own
                # motors; this motor differs, so only its certificate speaks.
                print(
                    f"  why: the poles of preset {preset.name!r}, chosen for the "
                    "robot's own motor file (its reasons do not hold for this "
                    "motor: see the certificate below)"
                )
            else:
                print(f"  why: {why.reason}")
        else:
            print("  why: the configuration's controller.outer_poles")
    if cert is not None:
        print("\n".join(summary_lines(cert)))
    return 0
