"""drake-ff linearize: closed-loop eigenvalues, margins and disturbance rejection.

Linearizes the whole Drake diagram (FirstOrderTaylorApproximation) in the
rotors-only case and checks its eigenvalues against the designed outer poles
of every joint; linearizes the full arm along the paper run and flags any
eigenvalue in the right half-plane; computes per-joint gain, phase and delay
margins (continuous and sampled compensator), the robustness certificate
(drake_ff.studies.certificate: the margins over the arm's inertia range and
the motor-parameter box) and the Bode magnitude from a load torque to the
tracking error.
"""

from __future__ import annotations

import argparse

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


def analyse(cfg) -> tuple[dict, dict]:
    """All the analyses of the command; returns (JSON data, Bode data)."""
    from drake_ff.config import replace
    from drake_ff.sim.closed_loop import design_for, motors_for
    from drake_ff.studies import analysis

    design = design_for(cfg)
    # The rotors-only check uses that plant's own design (the same poles on
    # G^2 Jm): the default design of the arm assumes the arm's inertia.
    data = analysis.linearize_rotors_only(cfg)
    other_p = 2 if design.p == 1 else 1
    cfg_other = replace(
        cfg,
        **{
            "controller.p": other_p,
            "controller.outer_poles": None,
            "controller.inner_poles": None,
            "controller.b": None,
            "controller.allow_unstable": True,
        },
    )
    design_other = design_for(cfg_other)
    data["other_p"] = analysis.linearize_rotors_only(cfg_other)
    data["along_trajectory"] = analysis.eigenvalues_along_trajectory(cfg, design)
    from drake_ff.studies.certificate import certificate_for

    data["certificate"] = certificate_for(
        cfg, design, along_trajectory=data["along_trajectory"]
    )
    rate = cfg.deviations.sampling.rate
    rates = tuple(
        sorted({1000.0, 500.0} | ({rate} if rate > 0 else set()), reverse=True)
    )
    data["margins_rotors_only"] = analysis.margins(
        design, sample_rates=rates, extra_inertia=[0.0] * len(design)
    )
    data["margins_nominal_model"] = analysis.margins(design, sample_rates=rates)
    data["margins_with_arm_inertia_at_rest"] = analysis.margins(
        design,
        sample_rates=rates,
        extra_inertia=analysis.arm_inertia_at_rest(motors_for(cfg)),
    )
    d1 = design if design.p == 1 else design_other
    d2 = design_other if design.p == 1 else design
    bode = analysis.disturbance_bode(
        {"p = 1": (d1, True), "p = 2": (d2, True), "feedforward only": (d1, False)}
    )
    return data, bode


def _plot_trajectory(data, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from drake_ff.output.files import atomic_savefig

    fig, ax = plt.subplots(figsize=(7, 5))
    rows = data["rows"]
    cmap = plt.get_cmap("viridis")
    for k, row in enumerate(rows):
        z = np.array(row["eigenvalues"])
        ax.scatter(
            z[:, 0],
            z[:, 1],
            s=12,
            color=cmap(k / max(len(rows) - 1, 1)),
            label=f"t = {row['t']:.2f} s",
        )
    d = np.array(data["designed_poles"])
    ax.scatter(d[:, 0], d[:, 1], marker="x", s=80, color="red", label="designed")
    ax.set_xlabel("Re [1/s]")
    ax.set_ylabel("Im [rad/s]")
    ax.set_title("Full-arm closed-loop eigenvalues along the paper run")
    ax.legend(fontsize=7, ncol=2)
    ax.grid(True)
    atomic_savefig(fig, path, dpi=120)
    plt.close(fig)


def _plot_bode(bode, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from drake_ff.output.files import atomic_savefig

    w = np.array(bode["omega_rad_s"])
    fig, axes = plt.subplots(2, 3, figsize=(12, 6), sharex=True)
    for label, rows in bode["controllers"].items():
        for ax, row in zip(axes.flat, rows, strict=True):
            ax.loglog(w, row["magnitude"], label=label)
            ax.set_title(row["name"])
    for ax in axes.flat:
        ax.grid(True, which="both")
    for ax in axes[1]:
        ax.set_xlabel("frequency [rad/s]")
    for ax in axes[:, 0]:
        ax.set_ylabel("|error / load torque| [rad/(N m)]")
    axes[0, 0].legend(fontsize=8)
    fig.tight_layout()
    atomic_savefig(fig, path, dpi=120)
    plt.close(fig)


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
        from drake_ff.studies.certificate import summary_lines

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
    from drake_ff.output.files import (
        atomic_write_json,
        ensure_dir,
        run_metadata,
        to_json_text,
    )

    cfg = load_config(args.config)
    data, bode = analyse(cfg)
    if args.out:
        out = ensure_dir(args.out)
        atomic_write_json(
            out / "linearize.json", {**data, "metadata": run_metadata(cfg)}
        )
        atomic_write_json(out / "disturbance_bode.json", bode)
        _plot_trajectory(
            data["along_trajectory"], out / "eigenvalues_along_trajectory.png"
        )
        _plot_bode(bode, out / "disturbance_bode.png")
    if args.json:
        print(to_json_text(data), end="")
    else:
        print(table(data))
        if args.out:
            bode_json = out / "disturbance_bode.json"
            print(f"all figures: {out / 'linearize.json'}, {bode_json}")
    return 0
