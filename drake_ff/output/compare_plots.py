"""The figures of drake-ff compare: metrics per controller, errors, studies."""

from __future__ import annotations

import numpy as np


def plot_comparison(data, runs, out):
    """comparison_metrics.png and comparison_errors.png in ``out``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from drake_ff.files import atomic_savefig

    names = [e["name"] for e in data["controllers"]]
    metrics = [
        ("max_abs_tracking_error", "max |error| [rad]", True),
        ("rms_tracking_error", "RMS error [rad]", True),
        ("max_abs_voltage", "max |v| [V]", False),
        ("max_abs_current", "max |i| [A]", False),
        ("electrical_energy_j", "energy [J]", False),
    ]
    fig, axes = plt.subplots(1, len(metrics), figsize=(4 * len(metrics), 4))
    width = 0.8 / len(names)
    for ax, (key, label, logy) in zip(axes, metrics, strict=True):
        for k, e in enumerate(data["controllers"]):
            v = e["metrics"].get(key)
            if v is None:
                continue
            ax.bar(np.arange(len(v)) + k * width, v, width, label=e["name"])
        if logy:
            ax.set_yscale("log")
            ax.axhline(data["bound_rad"], color="k", ls="--", lw=1)
        ax.set_title(label)
        ax.set_xlabel("joint")
        n = len(data["controllers"][0]["metrics"]["max_abs_tracking_error"])
        ax.set_xticks(np.arange(n) + 0.4, [str(j + 1) for j in range(n)])
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    atomic_savefig(fig, out / "comparison_metrics.png", dpi=110)
    plt.close(fig)
    fig, axes = plt.subplots(len(runs), 1, figsize=(8, 2.4 * len(runs)), sharex=True)
    from drake_ff.output.plots import joint_style

    for ax, (name, res) in zip(np.atleast_1d(axes), runs.items(), strict=True):
        for j in range(res.tracking_error.shape[1]):
            ax.plot(
                res.t,
                res.tracking_error[:, j],
                label=f"joint {j + 1}",
                **joint_style(j),
            )
        ax.set_ylabel("error [rad]")
        ax.set_title(f"{name}: tracking errors theta - theta_d, every joint")
        ax.grid(True)
        ax.legend(fontsize=7, ncol=3, loc="best")
    np.atleast_1d(axes)[-1].set_xlabel("t [s]")
    fig.tight_layout()
    atomic_savefig(fig, out / "comparison_errors.png", dpi=110)
    plt.close(fig)


def plot_study(result, path):
    """One break-point search: max error against the knob's value."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from drake_ff.files import atomic_savefig
    from drake_ff.output.text import sig

    pts = np.array(result["points"], dtype=float)
    fig, ax = plt.subplots(figsize=(6, 4))
    finite = np.isfinite(pts[:, 1])
    ax.plot(pts[finite, 0], pts[finite, 1], "o-", label="max |error| of the run")
    bound = result["bound_rad"]
    ax.axhline(bound, color="k", ls="--", label=f"paper's bound {sig(bound)} rad")
    if (~finite).any():
        # Diverged runs have no error to plot; they are marked above every
        # finite point, so no marker sits below a run that did finish.
        top = max([10 * bound, *(3 * pts[finite, 1])])
        ax.plot(
            pts[~finite, 0],
            np.full((~finite).sum(), top),
            "rx",
            markersize=9,
            label="diverged (no finite error)",
        )
    ax.legend(fontsize=8)
    ax.set_yscale("log")
    if result.get("log_scale"):
        ax.set_xscale("log")
    ax.set_xlabel(result["label"])
    ax.set_ylabel("max |tracking error| [rad]")
    ax.set_title(
        f"{result['study']}: last passing {sig(result['last_passing'])}, "
        f"first failing {sig(result['first_failing'])}"
    )
    ax.grid(True, which="both")
    atomic_savefig(fig, path, dpi=110)
    plt.close(fig)
