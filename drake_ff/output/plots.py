"""Figures of a run, after the paper's Figs. 2-6.

Every function takes ``ax=None`` (a new figure when None), draws, and returns
the axes; none calls ``plt.show()``.
"""

from __future__ import annotations

import matplotlib.pyplot as plt

DEFAULT_JOINTS = (0, 1, 2)


def _axes(ax):
    if ax is None:
        _, ax = plt.subplots(figsize=(7, 4))
    return ax


def _lines(ax, t, data, joints, label, scale=1.0):
    for j in joints:
        ax.plot(t, data[:, j] * scale, label=f"{label} {j + 1}")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    ax.set_xlabel("time t [s]")
    return ax


def plot_tracking_errors(results, joints=DEFAULT_JOINTS, ax=None, title=None):
    """theta - theta_d per joint [rad] (the paper's Figs. 2 and 4)."""
    ax = _lines(_axes(ax), results.t, results.tracking_error, joints, "joint")
    ax.set_ylabel("tracking error theta - theta_d [rad]")
    ax.set_title(title or "Tracking errors")
    return ax


def plot_load_torques(results, joints=DEFAULT_JOINTS, ax=None):
    """Bare-arm load torque tau_l per joint [N m] (the paper's Fig. 3)."""
    ax = _lines(_axes(ax), results.t, results.load_torque, joints, "joint")
    ax.set_ylabel("load torque tau_l [N m]")
    ax.set_title("Load torques applied on the joints")
    return ax


def plot_voltages(results, joints=DEFAULT_JOINTS, ax=None, limits=None):
    """Armature voltages [V] (the paper's Fig. 5), with the limits if given."""
    ax = _lines(_axes(ax), results.t, results.voltage, joints, "motor")
    if limits is not None:
        vmax = max(limits[j] for j in joints)
        ax.axhline(vmax, color="k", ls=":", lw=1)
        ax.axhline(-vmax, color="k", ls=":", lw=1)
    ax.set_ylabel("armature voltage v [V]")
    ax.set_title("Motor voltages")
    return ax


def plot_trajectory(results, joints=DEFAULT_JOINTS, ax=None):
    """Joint angles and their desired values [rad] (the paper's Fig. 6)."""
    ax = _axes(ax)
    for j in joints:
        (line,) = ax.plot(results.t, results.q[:, j], label=f"joint {j + 1}")
        ax.plot(results.t, results.q_desired[:, j], ls="--", color=line.get_color())
    ax.plot([], [], "k--", label="desired")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    ax.set_xlabel("time t [s]")
    ax.set_ylabel("joint angle theta [rad]")
    ax.set_title("Output trajectory with the load torques")
    return ax


def plot_all_joints_errors(results, joints=None, ax=None):
    """Tracking errors of all joints (or ``joints``) on one axis [rad]."""
    joints = range(results.q.shape[1]) if joints is None else joints
    return plot_tracking_errors(results, joints=joints, ax=ax, title="Tracking errors")


def figure_grid(results, plotter, joints=DEFAULT_JOINTS, **kwargs):
    """A figure with one plot, returned with its axes (for saving)."""
    fig, ax = plt.subplots(figsize=(7, 4))
    plotter(results, joints=joints, ax=ax, **kwargs)
    fig.tight_layout()
    return fig, ax


def close(fig) -> None:
    plt.close(fig)
