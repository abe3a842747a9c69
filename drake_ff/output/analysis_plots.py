"""The figures of drake-ff linearize: eigenvalues along the run, disturbance Bode."""

from __future__ import annotations

import numpy as np


def plot_eigenvalues(data, path):
    """The full arm's closed-loop eigenvalues along the run, and the designed
    poles, in the complex plane [1/s] (``data``: the ``along_trajectory`` part
    of :func:`drake_ff.studies.analysis.linearize_study`)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from drake_ff.files import atomic_savefig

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


def plot_bode(bode, path):
    """|tracking error / load torque| [rad/(N m)] per joint over frequency
    [rad/s], one curve per controller (``bode``: of
    :func:`drake_ff.studies.analysis.disturbance_bode`)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from drake_ff.files import atomic_savefig

    w = np.array(bode["omega_rad_s"])
    n = len(next(iter(bode["controllers"].values())))
    cols = min(3, n)
    nrows = -(-n // cols)
    fig, axes = plt.subplots(
        nrows, cols, figsize=(4 * cols, 3 * nrows), sharex=True, squeeze=False
    )
    for extra in axes.flat[n:]:
        extra.set_visible(False)
    for label, rows in bode["controllers"].items():
        for ax, row in zip(axes.flat[:n], rows, strict=True):
            ax.loglog(w, row["magnitude"], label=label)
            ax.set_title(row["name"])
    for ax in axes.flat[:n]:
        ax.grid(True, which="both")
    for ax in axes[-1]:
        ax.set_xlabel("frequency [rad/s]")
    for ax in axes[:, 0]:
        ax.set_ylabel("|error / load torque| [rad/(N m)]")
    axes[0, 0].legend(fontsize=8)
    fig.tight_layout()
    atomic_savefig(fig, path, dpi=120)
    plt.close(fig)
