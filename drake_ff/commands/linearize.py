"""drake-ff linearize: closed-loop eigenvalues, margins and disturbance rejection.

Linearizes the whole Drake diagram (FirstOrderTaylorApproximation) in the
rotors-only case and checks its eigenvalues against the designed outer poles
of every joint; linearizes the full arm along the paper run and flags any
eigenvalue in the right half-plane; computes per-joint gain, phase and delay
margins (continuous and sampled compensator), the robustness certificate
(drake_ff.sim.certificate: the margins over the arm's inertia range and
the motor-parameter box) and the Bode magnitude from a load torque to the
tracking error.
"""

from __future__ import annotations

import argparse

# The docstring above is the command's --help. The analyses are
# drake_ff.studies.analysis.linearize_study, the figures
# drake_ff.output.analysis_plots; this module parses, prints and writes.
import numpy as np


def register(sub) -> None:
    p = sub.add_parser(
        "linearize",
        help="closed-loop eigenvalues vs the design, margins, disturbance Bode",
        description=__doc__,
        epilog=(
            "examples:\n  drake-ff linearize --json\n"
            "  drake-ff linearize --out results/lin"
        ),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--config", default=None, help="YAML configuration (default: paper)")
    p.add_argument("--json", action="store_true", help="print the results as JSON")
    p.add_argument("--out", default=None, help="folder for linearize.json and plots")
    p.set_defaults(func=run)


def mismatch_note(joints) -> list[str]:
    """Why "max rel. mismatch" and "charpoly mismatch" differ, when they do.

    A pole of multiplicity m moves by about eps^(1/m) relative under a
    rounding perturbation eps, so single eigenvalues of a repeated pole are
    ill-conditioned; the characteristic polynomial's coefficients are not.
    """
    worst = 1
    for j in joints:
        poles = [complex(re, im) for re, im in j["designed_poles"]]
        for z in poles:
            worst = max(worst, sum(abs(w - z) <= 1e-9 * abs(z) for w in poles))
    if worst == 1:
        return [
            "  note: the designed poles are distinct, so each eigenvalue is well "
            "conditioned and both columns are checks of the loop"
        ]
    eps = np.finfo(float).eps
    return [
        f"  note: the design repeats a pole {worst} times; a pole of multiplicity m "
        f"moves by about eps^(1/m) under rounding (eps = {eps:.1e} gives "
        f"{eps ** (1 / worst):.0e} for m = {worst}),",
        "  so single eigenvalues match only to that (max rel. mismatch) while the "
        "characteristic polynomial's coefficients are well conditioned: the "
        "charpoly column is the check (docs/design.md, README 'Linearization')",
    ]


def table(data) -> str:
    """The text report: 3 significant digits, units in the column names."""
    from drake_ff.output.text import poles, sig
    from drake_ff.output.text import table as text_table

    lines = [
        f"rotors-only linearization (p = {data['p']}): {data['num_eigenvalues']} "
        f"eigenvalues, expected {data['expected_count']}",
        text_table(
            [
                "joint",
                "designed outer poles [1/s]",
                "max rel. mismatch",
                "charpoly mismatch",
            ],
            [
                [
                    j["name"],
                    poles(j["designed_poles"]),
                    sig(j["max_relative_mismatch"]),
                    sig(j["charpoly_mismatch"]),
                ]
                for j in data["joints"]
            ],
        ),
        *mismatch_note(data["joints"]),
        "",
        "full arm along the paper run:",
        text_table(
            ["t [s]", "max relative shift", "slowest Re [1/s]"],
            [
                [sig(r["t"]), sig(r["max_relative_shift"]), sig(r["max_real_part"])]
                for r in data["along_trajectory"]["rows"]
            ],
        ),
        *[
            f"  ! RIGHT HALF-PLANE EIGENVALUE at t = {sig(r['t'])} s: "
            f"Re = {sig(r['max_real_part'])} 1/s"
            for r in data["along_trajectory"]["rows"]
            if r["max_real_part"] >= 0
        ],
        "",
        "margins on the design's nominal model (G^2 Jm + the design's arm inertia; "
        "the loop broken at the motor's voltage input):",
    ]
    rows = []
    for m in data["margins_nominal_model"]:
        for c in m["cases"]:
            gm = c["upper_gain_margin_db"]
            dm = c["delay_margin_s"]
            rows.append(
                [
                    m["name"],
                    sig(c["sample_rate_hz"]) if c["sample_rate_hz"] else "cont.",
                    sig(c["phase_margin_deg"]),
                    sig(None if dm is None else 1e3 * dm),
                    "inf" if gm is None else sig(gm),
                ]
            )
    lines.append(
        text_table(
            ["joint", "rate [Hz]", "PM [deg]", "delay margin [ms]", "upper GM [dB]"],
            rows,
        )
    )
    cert = data.get("certificate")
    if cert is not None:
        from drake_ff.sim.certificate import summary_lines

        lines.append("")
        lines.extend(summary_lines(cert))
        lin = cert.get("linearization")
        if lin and lin.get("right_half_plane"):
            re_, im_ = lin["rightmost_eigenvalue"]
            lines.append(
                f"  ! UNSTABLE: the linearized loop has the eigenvalue "
                f"{re_:.4g}{im_:+.4g}j 1/s at t = {lin['rightmost_time']:.2f} s"
            )
    return "\n".join(lines)


def run(args) -> int:
    from drake_ff.config import load_config
    from drake_ff.files import (
        atomic_write_json,
        ensure_dir,
        run_metadata,
        to_json_text,
    )
    from drake_ff.output.analysis_plots import plot_bode, plot_eigenvalues
    from drake_ff.studies.analysis import linearize_study

    cfg = load_config(args.config)
    data, bode = linearize_study(cfg)
    if args.out:
        out = ensure_dir(args.out)
        atomic_write_json(
            out / "linearize.json", {**data, "metadata": run_metadata(cfg)}
        )
        atomic_write_json(out / "disturbance_bode.json", bode)
        plot_eigenvalues(
            data["along_trajectory"], out / "eigenvalues_along_trajectory.png"
        )
        plot_bode(bode, out / "disturbance_bode.png")
    if args.json:
        print(to_json_text(data), end="")
    else:
        print(table(data))
        if args.out:
            bode_json = out / "disturbance_bode.json"
            print(f"all figures: {out / 'linearize.json'}, {bode_json}")
    return 0
