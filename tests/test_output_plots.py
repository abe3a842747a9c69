"""The figures, checked from the data they plot (matplotlib's Line2D objects).

Two curves of one axes whose data coincide must be drawn so that both can be
seen: a different dash pattern or marker, and the one on top broken (not a
solid line) or thinner than the one beneath. Every joint must appear in at
least one figure, and the titles say what is shown.
"""

from __future__ import annotations

import itertools
import re

import numpy as np
import pytest

from drake_ff.config import load_config, replace
from drake_ff.output import paper_report, plots
from drake_ff.robots import load_motors
from drake_ff.studies import paper

#: Long enough for the start transient and some of the trajectory.
DURATION = 0.5
#: Two curves coincide at a sample when they are closer than this fraction of
#: the axes' y range (well under a line's width at the saved size).
COINCIDE = 0.005
#: ... at this fraction of their samples or more.
COINCIDE_SHARE = 0.1


@pytest.fixture(scope="module")
def scenario_results():
    cfg = replace(load_config(), **{"simulation.duration": DURATION})
    _, motors, results = paper.run_scenarios(cfg)
    return motors, results


@pytest.fixture(scope="module")
def paper_figures(scenario_results):
    motors, results = scenario_results
    figs = paper_report.make_figures(results, motors)
    yield figs
    for fig in figs.values():
        plots.close(fig)


@pytest.fixture(scope="module")
def simulate_figures(scenario_results):
    motors, results = scenario_results
    figs = {
        f"{scenario}/{name}": fig
        for scenario, res in results.items()
        for name, fig in plots.run_figures(res, motors).items()
    }
    yield figs
    for fig in figs.values():
        plots.close(fig)


def curves(ax):
    """The data curves of an axes (not the 2-point limit lines), in drawing order."""
    lines = [line for line in ax.get_lines() if len(line.get_xdata()) > 2]
    return sorted(lines, key=lambda line: line.get_zorder())


def hidden_curves(fig) -> list[str]:
    """Pairs of coinciding curves drawn so that one can hide the other."""
    found = []
    for ax in fig.axes:
        lines = curves(ax)
        lo, hi = ax.get_ylim()
        tol = COINCIDE * (hi - lo)
        for below, above in itertools.combinations(lines, 2):
            xa, ya = (np.asarray(d, dtype=float) for d in below.get_data())
            xb, yb = (np.asarray(d, dtype=float) for d in above.get_data())
            if xa.shape != xb.shape or not np.array_equal(xa, xb):
                continue
            if np.mean(np.abs(ya - yb) <= tol) < COINCIDE_SHARE:
                continue
            style_a = (below.get_linestyle(), below.get_marker())
            style_b = (above.get_linestyle(), above.get_marker())
            see_through = (
                above.get_linestyle() != "-"
                or above.get_linewidth() < below.get_linewidth()
            )
            if style_a == style_b or not see_through:
                found.append(
                    f"{ax.get_title() or fig.texts}: {below.get_label()!r} "
                    f"{style_a} under {above.get_label()!r} {style_b}"
                )
    return found


def joints_shown(fig) -> set[int]:
    """Joint numbers a figure shows: curve labels and subplot titles."""
    out = set()
    for ax in fig.axes:
        names = [ax.get_title()] + [line.get_label() for line in curves(ax)]
        for text in names:
            m = re.fullmatch(r"(?:joint|motor) (\d)", text)
            if m:
                out.add(int(m.group(1)))
    return out


def title_of(fig) -> str:
    if fig._suptitle is not None:
        return fig._suptitle.get_text()
    return fig.axes[0].get_title()


def test_no_curve_hides_another(paper_figures, simulate_figures):
    problems = []
    for name, fig in {**paper_figures, **simulate_figures}.items():
        problems += [f"{name}: {p}" for p in hidden_curves(fig)]
    assert problems == [], "\n".join(problems)


def test_the_check_sees_a_hidden_curve(scenario_results):
    """Two solid curves of identical data: the checker must flag them."""
    import matplotlib.pyplot as plt

    _, results = scenario_results
    fig, ax = plt.subplots()
    res = results["no-load"]
    ax.plot(res.t, res.tracking_error[:, 1], label="joint 2")
    ax.plot(res.t, res.tracking_error[:, 1].copy(), label="joint 3")
    assert hidden_curves(fig), "two curves of one joint's data must be flagged"
    plots.close(fig)


def test_every_joint_is_shown_somewhere(paper_figures, simulate_figures):
    for figs in (paper_figures, simulate_figures):
        shown = set().union(*(joints_shown(f) for f in figs.values()))
        assert shown == set(range(1, 7)), f"joints shown {sorted(shown)}"
    trajectory = paper_figures["fig6_output_trajectory.png"]
    assert joints_shown(trajectory) == set(range(1, 7)), "Fig. 6 shows all six"


def test_titles_are_numbered_after_the_paper_and_say_what_they_show(
    paper_figures, simulate_figures
):
    for name, fig in paper_figures.items():
        title = title_of(fig)
        m = re.match(r"fig(\d)_", name)
        if m:
            assert title.startswith(f"Fig. {m.group(1)}: "), (name, title)
        else:
            assert "Fig." not in title, (name, title)
    fig2 = title_of(paper_figures["fig2_tracking_error_no_load.png"])
    assert "no load" in fig2 and "with the load" not in fig2, fig2
    fig4 = title_of(paper_figures["fig4_tracking_error_with_load.png"])
    assert "with the load torques" in fig4 and "joints 1-3" in fig4, fig4
    for name, fig in simulate_figures.items():
        title = title_of(fig)
        assert "Fig." not in title, (name, title)
        if name.startswith("no-load/") and "load_torque" not in name:
            assert "no load torques" in title, (name, title)
        if name.startswith("paper/") and "load_torque" not in name:
            assert "with the load torques" in title, (name, title)


def test_desired_angle_is_drawn_on_top(paper_figures):
    fig = paper_figures["fig6_output_trajectory.png"]
    for ax in fig.axes:
        if not ax.get_visible():
            continue
        labels = [line.get_label() for line in curves(ax)]
        assert labels == ["theta (actual)", "theta_d (desired)"], labels


def test_voltage_limit_lines_are_the_motor_file_limits(paper_figures):
    limit = load_motors().column("voltage_limit")[0]
    ax = paper_figures["fig5_voltages.png"].axes[0]
    levels = sorted(
        line.get_ydata()[0] for line in ax.get_lines() if len(line.get_xdata()) == 2
    )
    assert levels == [-limit, limit], levels


def test_every_run_figure_names_what_ran(scenario_results, simulate_figures):
    """The title's second line is the run's name (robot / trajectory /
    controller), the one summary.json and the console give."""
    _, results = scenario_results
    for name, fig in simulate_figures.items():
        scenario = name.split("/")[0]
        run = results[scenario].info["run"]
        assert run.startswith("puma560 / PaperCosine"), run
        assert title_of(fig).endswith("\n" + run), (name, title_of(fig))
    assert ", rotors only" in results["no-load"].info["run"]
    assert ", rotors only" not in results["paper"].info["run"]
