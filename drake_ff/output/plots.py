"""Figures of a run, after the paper's Figs. 2-6.

Every function takes ``ax=None`` (a new figure when None), draws, and returns
the axes; none calls ``plt.show()``.

Every joint has its own colour, line style and marker (``JOINT_STYLES``), so
that curves which coincide stay visible: on the paper's trajectory every
joint follows the same theta_d, joints 2 and 3 have the same design and hence
the same no-load error, and so do the three wrist joints. Joint 1 is the only
solid line and each later joint is drawn thinner, broken and with markers at
its own offset, so a curve on top never hides the one beneath. The desired
angle of Fig. 6 is drawn on top of the actual one, in black, dashed.
"""

from __future__ import annotations

import matplotlib.pyplot as plt

#: Joints the paper's Figs. 2-5 show (indices; an arm with fewer shows all).
DEFAULT_JOINTS = (0, 1, 2)


def _shown(results, joints) -> list:
    """The joints to draw: ``joints``, or the paper's first three (all of a
    shorter arm)."""
    if joints is not None:
        return list(joints)
    return [j for j in DEFAULT_JOINTS if j < results.q.shape[1]]


#: Line style of each joint: colour, dash pattern, marker, width [pt].
JOINT_STYLES = (
    {"color": "C0", "ls": "-", "marker": None, "lw": 2.4},
    {"color": "C1", "ls": "--", "marker": "o", "lw": 2.0},
    {"color": "C2", "ls": ":", "marker": "^", "lw": 1.8},
    {"color": "C3", "ls": "-.", "marker": "s", "lw": 1.6},
    {
        "color": "C4",
        "ls": (0, (6, 2, 1, 2, 1, 2)),  # not per joint
        "marker": "D",
        "lw": 1.4,
    },
    {"color": "C5", "ls": (0, (1, 2)), "marker": "v", "lw": 1.4},
)
#: Markers per curve (fraction of the axes' diagonal between two markers).
MARKER_STEP = 0.12
#: Style of the desired values, drawn on top of the actual ones.
DESIRED_STYLE = {"color": "k", "ls": (0, (4, 3)), "lw": 1.1, "marker": None}


def joint_style(j: int) -> dict:
    """Keyword arguments of ``Axes.plot`` for joint index ``j``."""
    s = JOINT_STYLES[j % len(JOINT_STYLES)]
    kwargs = {"color": s["color"], "ls": s["ls"], "lw": s["lw"]}
    if s["marker"]:
        # Each joint's markers start at another point, so coinciding curves
        # show their markers side by side instead of stacked.
        kwargs |= {
            "marker": s["marker"],
            "markersize": 4.5,
            "markevery": (0.02 * j, MARKER_STEP),
        }
    return kwargs


def scenario_phrase(results) -> str:
    """How the title names the run's load: "with the load torques" or not."""
    scenario = results.info.get("scenario")
    if scenario == "paper":
        return "with the load torques"
    if scenario == "no-load":
        return "no load torques (motors alone)"
    if scenario == "realistic":
        return "realistic servo, with the load torques"
    return f"scenario {scenario}" if scenario else ""


def joints_phrase(joints) -> str:
    joints = list(joints)
    if joints == list(range(len(joints))) and len(joints) > 3:
        return "all joints"
    if joints == list(range(joints[0], joints[-1] + 1)) and len(joints) > 2:
        return f"joints {joints[0] + 1}-{joints[-1] + 1}"
    return "joints " + ", ".join(str(j + 1) for j in joints)


def _axes(ax):
    if ax is None:
        _, ax = plt.subplots(figsize=(7, 4))
    return ax


def _title(results, what: str, joints, number: int | None, load=True) -> str:
    """ "Fig. N: what, which joints, which load" (no "Fig." without a number)."""
    parts = [what, joints_phrase(joints), scenario_phrase(results) if load else ""]
    text = ", ".join(p for p in parts if p)
    title = f"Fig. {number}: {text}" if number else text[0].upper() + text[1:]
    # The second line names what ran (drake_ff.sim.runs.run_name).
    run = getattr(results, "info", {}).get("run")
    return f"{title}\n{run}" if run else title


def _lines(ax, t, data, joints, label, scale=1.0):
    for j in joints:
        ax.plot(t, data[:, j] * scale, label=f"{label} {j + 1}", **joint_style(j))
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    ax.set_xlabel("time t [s]")
    return ax


def plot_tracking_errors(results, joints=None, ax=None, title=None, number=None):
    """theta - theta_d per joint [rad] (the paper's Figs. 2 and 4).

    Args:
        results: a :class:`drake_ff.sim.closed_loop.Results`.
        joints: joint indices (default 1-3, as the paper).
        ax: where to draw (default a new figure).
        title: the title (default: what is shown, which joints, which load).
        number: the paper's figure number for the default title.
    """
    joints = _shown(results, joints)
    ax = _lines(_axes(ax), results.t, results.tracking_error, joints, "joint")
    ax.set_ylabel("tracking error theta - theta_d [rad]")
    ax.set_title(title or _title(results, "tracking errors", joints, number))
    return ax


def plot_load_torques(results, joints=None, ax=None, number=None):
    """Bare-arm load torque tau_l per joint [N m] (the paper's Fig. 3)."""
    joints = _shown(results, joints)
    ax = _lines(_axes(ax), results.t, results.load_torque, joints, "joint")
    ax.set_ylabel("load torque tau_l [N m]")
    what = "load torques tau_l of the arm on the joints"
    ax.set_title(_title(results, what, joints, number, load=False))
    return ax


def plot_voltages(results, joints=None, ax=None, limits=None, number=None):
    """Armature voltages [V] (the paper's Fig. 5), with the limits if given."""
    joints = _shown(results, joints)
    ax = _lines(_axes(ax), results.t, results.voltage, joints, "motor")
    what = "armature voltages v"
    if limits is not None:
        vmax = max(limits[j] for j in joints)
        ax.axhline(vmax, color="k", ls=":", lw=1, label=f"limit +-{vmax:g} V")
        ax.axhline(-vmax, color="k", ls=":", lw=1)
        ax.legend(loc="best", fontsize=8)
    ax.set_ylabel("armature voltage v [V]")
    ax.set_title(_title(results, what, joints, number))
    return ax


def plot_trajectory(results, joints=None, axes=None, number=None):
    """Joint angles and their desired values [rad] (the paper's Fig. 6).

    Small multiples, one axes per joint: on the paper's trajectory every joint
    follows the same theta_d, so one axes would stack six identical curves.
    In each, the actual angle is the joint's solid colour and the desired one
    black and dashed on top of it (they differ by about 1e-4 rad).

    Args:
        results: a :class:`drake_ff.sim.closed_loop.Results`.
        joints: joint indices (default all).
        axes: one Axes per joint (default a new 2 x 3 figure).
        number: the paper's figure number for the title.

    Returns:
        The axes, one per joint.
    """
    joints = list(range(results.q.shape[1])) if joints is None else list(joints)
    if axes is None:
        cols = min(3, len(joints))
        rows = -(-len(joints) // cols)
        fig, grid = plt.subplots(
            rows, cols, figsize=(3.6 * cols, 2.7 * rows), sharex=True, squeeze=False
        )
        axes = list(grid.ravel())
        for extra in axes[len(joints) :]:
            extra.set_visible(False)
    for ax, j in zip(axes, joints, strict=False):
        style = joint_style(j) | {"ls": "-", "lw": 2.6, "marker": None}
        ax.plot(results.t, results.q[:, j], label="theta (actual)", **style)
        ax.plot(
            results.t,
            results.q_desired[:, j],
            label="theta_d (desired)",
            **DESIRED_STYLE,
        )
        ax.set_title(f"joint {j + 1}", fontsize=9)
        ax.grid(True, alpha=0.3)
        ax.set_ylabel("theta [rad]", fontsize=8)
    for ax in axes[-min(3, len(joints)) :]:
        ax.set_xlabel("time t [s]")
    axes[0].legend(loc="best", fontsize=7)
    what = "joint angles theta (solid) and desired theta_d (dashed)"
    axes[0].figure.suptitle(_title(results, what, joints, number), fontsize=10)
    return axes


def plot_all_joints_errors(results, joints=None, ax=None):
    """Tracking errors of all joints (or ``joints``) on one axis [rad]."""
    joints = range(results.q.shape[1]) if joints is None else joints
    return plot_tracking_errors(results, joints=joints, ax=ax)


def figure_grid(results, plotter, joints=None, **kwargs):
    """A figure of one plotter, returned with its axes (for saving).

    ``joints=None`` leaves the plotter's own default (joints 1-3 for Figs.
    2-5, all joints for the trajectory and :func:`plot_all_joints_errors`).
    """
    if joints is not None:
        kwargs["joints"] = joints
    if plotter is plot_trajectory:
        axes = plotter(results, **kwargs)
        fig = axes[0].figure
        fig.tight_layout()
        return fig, axes
    fig, ax = plt.subplots(figsize=(7, 4))
    plotter(results, ax=ax, **kwargs)
    fig.tight_layout()
    return fig, ax


def run_figures(results, motors) -> dict:
    """The figures of ``drake-ff simulate --plots``: {file name: figure}.

    Every joint in each (the paper's Figs. 2-6 are ``drake-ff paper``'s),
    titles naming the run's scenario. The caller closes them.
    """
    everything = list(range(results.q.shape[1]))
    makers = {
        "tracking_error.png": (plot_tracking_errors, {}),
        "voltage.png": (plot_voltages, {"limits": motors.column("voltage_limit")}),
        "trajectory.png": (plot_trajectory, {}),
        "load_torque.png": (plot_load_torques, {}),
    }
    return {
        name: figure_grid(results, fn, joints=everything, **kwargs)[0]
        for name, (fn, kwargs) in makers.items()
    }


def close(fig) -> None:
    plt.close(fig)


#: Style of each design in the figures that set designs side by side: the
#: configured one solid, the compared one dashed (ideal and realistic runs).
DESIGN_STYLES = (
    {"color": "C0", "ls": "-", "lw": 1.8, "hatch": ""},
    {"color": "C0", "ls": "-", "lw": 1.8, "hatch": "//"},
    {"color": "C3", "ls": "--", "lw": 1.5, "hatch": ""},
    {"color": "C3", "ls": "--", "lw": 1.5, "hatch": "//"},
)


def plot_designs_errors(runs: dict):
    """|theta - theta_d| per joint [rad], one axes per joint, one curve per run.

    Args:
        runs: {label: Results}, e.g. the paper run of the robust default and
            of the 0.1.0 design; log scale, so that errors 4x apart both show.

    Returns:
        The figure (a grid of axes, one per joint).
    """
    import numpy as np

    first = next(iter(runs.values()))
    n = first.q.shape[1]
    cols = min(3, n)
    rows = -(-n // cols)
    fig, grid = plt.subplots(
        rows, cols, figsize=(3.6 * cols, 2.6 * rows), sharex=True, squeeze=False
    )
    axes = list(grid.ravel())
    for extra in axes[n:]:
        extra.set_visible(False)
    for j, ax in enumerate(axes[:n]):
        for k, (label, res) in enumerate(runs.items()):
            style = DESIGN_STYLES[2 * k % len(DESIGN_STYLES)]
            err = np.maximum(np.abs(res.tracking_error[:, j]), 1e-12)
            ax.semilogy(
                res.t, err, color=style["color"], ls=style["ls"], lw=1.3, label=label
            )
        # Four decades below the largest error: the held start's exact zero
        # at t = 0 would otherwise stretch the axis down to the floor.
        top = max(float(np.max(np.abs(r.tracking_error[:, j]))) for r in runs.values())
        if top > 0:
            ax.set_ylim(top * 1e-4, top * 2)
        ax.set_title(f"joint {j + 1}", fontsize=9)
        ax.grid(True, which="both", alpha=0.3)
        ax.set_ylabel("|theta - theta_d| [rad]", fontsize=8)
    for ax in axes[max(0, n - cols) : n]:
        ax.set_xlabel("time t [s]")
    axes[0].legend(loc="best", fontsize=7)
    fig.suptitle(
        "tracking error per joint with the load torques: " + " vs ".join(runs),
        fontsize=10,
    )
    fig.tight_layout()
    return fig


def plot_designs_claims(runs: dict, *, bound, voltage_limits, current_limits):
    """The paper's claims per joint, one bar per run: error, |v|, |i|.

    Args:
        runs: {label: Results} (ideal and realistic runs of each design).
        bound: the paper's error bound [rad], drawn as a line.
        voltage_limits, current_limits: per joint [V], [A], drawn as marks.

    Returns:
        The figure: max |theta - theta_d| [rad] (log scale), max |v| [V] and
        max |i| [A] per joint.
    """
    import numpy as np

    summaries = {label: res.summary() for label, res in runs.items()}
    n = len(voltage_limits)
    x = np.arange(n)
    width = 0.8 / len(runs)
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.8))
    panels = (
        ("max_abs_tracking_error", "max |theta - theta_d| [rad]", None),
        ("max_abs_voltage", "max |v| [V]", voltage_limits),
        ("max_abs_current", "max |i| [A]", current_limits),
    )
    for ax, (key, ylabel, limits) in zip(axes, panels, strict=True):
        for k, (label, s) in enumerate(summaries.items()):
            style = DESIGN_STYLES[k % len(DESIGN_STYLES)]
            ax.bar(
                x + (k - (len(runs) - 1) / 2) * width,
                s[key],
                width,
                label=label,
                color=style["color"] if not style["hatch"] else "white",
                edgecolor=style["color"],
                hatch=style["hatch"],
            )
        if limits is None:
            ax.axhline(bound, color="k", ls=":", lw=1.2, label=f"paper: {bound:g} rad")
            ax.set_yscale("log")
        else:
            mark = ax.scatter(
                x,
                limits,
                marker="_",
                s=400,
                color="k",
                zorder=3,
                label="motor file's limit",
            )
            ax.legend(handles=[mark], loc="best", fontsize=7)
        ax.set_xticks(x, [str(j + 1) for j in range(n)])
        ax.set_xlabel("joint")
        ax.set_ylabel(ylabel)
        ax.grid(True, axis="y", which="both", alpha=0.3)
    axes[0].legend(loc="best", fontsize=7)
    fig.suptitle("the paper's claims per joint, the designs side by side", fontsize=10)
    fig.tight_layout()
    return fig


def write_run_figures(out, results, motors) -> None:
    """Writes a run's figures (:func:`run_figures`) as PNG files in ``out``."""
    import matplotlib

    matplotlib.use("Agg")
    from drake_ff.files import atomic_savefig

    for name, fig in run_figures(results, motors).items():
        atomic_savefig(fig, out / name, dpi=120)
        close(fig)
