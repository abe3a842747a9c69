"""Tests of drake_ff.studies.compare: baselines in the common harness.

The comparison file holds every controller; the paper's compensator meets the
paper's bound, the computed-torque and PD errors are explained by their
current loop and back-emf ramp; the ``compare`` command's output and figures
(commands/compare.py, output/compare_plots.py) are checked here too.
"""

import json
import re
from pathlib import Path

import numpy as np
import pytest

from drake_ff.cli import main
from drake_ff.config import load_config
from drake_ff.robots import make_plant
from drake_ff.sim.closed_loop import design_for, nominal_motors, simulate
from drake_ff.studies.robustness import PAPER_BOUND
from drake_ff.systems import baselines


@pytest.fixture(scope="module")
def cfg():
    return load_config()


@pytest.fixture(scope="module")
def comparison(tmp_path_factory, cfg):
    out = tmp_path_factory.mktemp("compare")
    assert main(["compare", "--out", str(out), "--repeats", "50"]) == 0
    data = json.loads((out / "comparison.json").read_text())
    return {e["name"]: e for e in data["controllers"]}, data, out


@pytest.fixture(scope="module")
def compare_output(tmp_path_factory):
    """stdout and the figures of a short ``drake-ff compare`` (0.3 s runs)."""
    import contextlib
    import io

    import drake_ff.files as files

    out = tmp_path_factory.mktemp("compare_short")
    cfg_file = out / "short.yaml"
    cfg_file.write_text("simulation:\n  duration: 0.3\n")
    figures = {}
    save = files.atomic_savefig

    def keep(fig, path, **kwargs):
        figures[Path(path).name] = fig
        return save(fig, path, **kwargs)

    text = io.StringIO()
    with pytest.MonkeyPatch.context() as mp, contextlib.redirect_stdout(text):
        mp.setattr(files, "atomic_savefig", keep)
        argv = ["compare", "--config", str(cfg_file), "--out", str(out / "run")]
        assert main([*argv, "--repeats", "50"]) == 0
    return text.getvalue(), figures, out / "run"


def long_numbers(text: str) -> list[str]:
    """Decimals printed with more than 3 significant digits (0.8343750000000001)."""
    out = []
    for m in re.finditer(r"(?<![\w/.-])(\d+\.\d+)(?:e[+-]?\d+)?", text):
        digits = m.group(1).replace(".", "").lstrip("0")
        if len(digits) > 3:
            out.append(m.group(0))
    return out


def test_compare_command_output(compare_output):
    """A table a person reads: units, 3 significant digits, the JSON named."""
    text, figures, out = compare_output
    lines = text.splitlines()
    header = lines[0]
    for unit in ("[rad]", "[V]", "[A]", "update time"):
        assert unit in header, header
    rows = lines[2 : 2 + len(baselines.CONTROLLERS)]
    assert [r.split()[0] for r in rows] == list(baselines.CONTROLLERS), rows
    assert long_numbers(text) == [], f"unrounded numbers in: {text}"
    assert long_numbers("last passing 0.8343750000000001") == ["0.8343750000000001"]
    assert "0.0 us" not in text and re.search(r"\d (us|ns|ms)\b", text), text
    assert f"all figures: {out / 'comparison.json'}" in text
    data = json.loads((out / "comparison.json").read_text())
    paper = data["controllers"][0]
    shown = float(rows[0].split()[1])
    assert shown == pytest.approx(paper["max_error_rad"], rel=5e-3), (shown, paper)
    errors = figures["comparison_errors.png"]
    for ax in errors.axes:
        labels = [t.get_text() for t in ax.get_legend().get_texts()]
        assert labels == [f"joint {j}" for j in range(1, 7)], labels


def test_cases_table_and_study_lines_round_with_units():
    from drake_ff.commands.compare import cases_table, study_line

    matrix = {
        "R +30 %": {
            "controllers": {
                "robust_feedforward": {
                    "max_error_rad": 0.000371234567,
                    "diverged": False,
                },
                "pd_voltage": {"max_error_rad": None, "diverged": True},
            }
        },
        "friction": {
            "controllers": {
                "robust_feedforward": {"max_error_rad": 0.0019, "diverged": False},
                "pd_voltage": {"max_error_rad": 0.0221, "diverged": False},
            }
        },
    }
    text = cases_table(matrix, 0.0014)
    lines = text.splitlines()
    assert lines[1].split() == ["case", "robust_feedforward", "pd_voltage"], lines[1]
    assert lines[3].split() == ["R", "+30", "%", "0.000371", "diverged"], lines[3]
    assert "0.0019 (fails)" in lines[4] and "0.0221 (fails)" in lines[4], lines[4]
    line = study_line(
        {
            "study": "resistance_down",
            "label": "motor R factor [-]",
            "last_passing": 0.8343750000000001,
            "first_failing": None,
        }
    )
    assert line == (
        "study resistance_down (motor R factor [-]): last passing 0.834 x, "
        "first failing none on the grid"
    ), line
    rate = study_line(
        {
            "study": "sample_rate",
            "label": "compensator sample rate [Hz]",
            "last_passing": 455.078125,
            "first_failing": 439.453125,
        }
    )
    assert rate.endswith("last passing 455 Hz, first failing 439 Hz"), rate


def test_study_plot_marks_divergence_above_every_finite_point(tmp_path, monkeypatch):
    import drake_ff.files as files
    from drake_ff.output.compare_plots import plot_study as _plot_study

    seen = []
    monkeypatch.setattr(files, "atomic_savefig", lambda fig, *a, **k: seen.append(fig))
    result = {
        "study": "payload",
        "label": "payload at the wrist [kg]",
        "bound_rad": PAPER_BOUND,
        "last_passing": 10.0,
        "first_failing": 20.0,
        "points": [[0.0, 1e-4], [20.0, 10.0], [40.0, float("nan")]],
    }
    _plot_study(result, tmp_path / "study.png")
    (ax,) = seen[0].axes
    marks = [line for line in ax.get_lines() if line.get_label().startswith("diverged")]
    assert len(marks) == 1, [line.get_label() for line in ax.get_lines()]
    assert min(marks[0].get_ydata()) > 10.0, "diverged drawn below a finite 10 rad"
    assert "last passing 10, first failing 20" in ax.get_title(), ax.get_title()


def test_comparison_has_every_controller(comparison):
    entries, data, out = comparison
    assert list(entries) == list(baselines.CONTROLLERS), list(entries)
    for name, e in entries.items():
        assert not e["diverged"], f"{name} diverged"
        assert len(e["metrics"]["max_abs_tracking_error"]) == 6, name
        energy = e["metrics"]["electrical_energy_j"]
        assert all(v > 0 for v in energy[:3]), f"{name}: energy {energy}"
    assert (out / "comparison_metrics.png").stat().st_size > 1000


def test_paper_compensator_meets_the_paper_bound(comparison):
    e = comparison[0]["robust_feedforward"]
    # The paper's claim (Figs. 4-6): within 0.0014 rad on every joint.
    assert e["max_error_rad"] < PAPER_BOUND, e["max_error_rad"]


def test_computed_torque_is_limited_by_its_current_loop(comparison, cfg):
    e = comparison[0]["computed_torque"]
    # Perfect model: the only error source is the current loop's lag
    # (1 / w_c = 0.5 ms) on the torque demand; it stays far below the bound.
    assert e["max_error_rad"] < 0.05 * PAPER_BOUND, e["max_error_rad"]
    design = design_for(cfg)
    slow = baselines.ComputedTorqueController(
        make_plant(nominal_motors(cfg), kind="actuated"),
        nominal_motors(cfg),
        current_bandwidth=200.0,
    )
    r = simulate(cfg, design=design, controller=slow)
    err = float(np.max(np.abs(r.tracking_error)))
    assert err > 5 * e["max_error_rad"], (
        f"a 10x slower current loop should track worse: {err:.2e} vs "
        f"{e['max_error_rad']:.2e}"
    )


def test_outer_loop_is_what_meets_the_bound(comparison):
    entries = comparison[0]
    ff, rf = entries["feedforward_only"], entries["robust_feedforward"]
    # Without the mu loop nothing rejects the arm's load (gravity on joint 2).
    assert ff["max_error_rad"] > PAPER_BOUND, ff["max_error_rad"]
    assert ff["max_error_rad"] > 10 * rf["max_error_rad"], (
        ff["max_error_rad"],
        rf["max_error_rad"],
    )


def test_pd_error_is_the_back_emf_ramp_error(comparison, cfg):
    e = comparison[0]["pd_voltage"]
    design = design_for(cfg)
    kp, _ = baselines.pd_gains(design)
    # Type-1 loop on a ramp: e = a1 / (b kp) * qdot; peak qdot = a pi / T.
    for j in range(3):
        d = design[j]
        predicted = d.model.a1 / (d.model.b * kp[j]) * 0.5 * np.pi
        got = e["metrics"]["max_abs_tracking_error"][j]
        assert 0.7 * predicted < got < 1.3 * predicted, (j, got, predicted)


def test_voltages_within_the_motor_file_limit(comparison, cfg):
    limit = min(nominal_motors(cfg).column("voltage_limit"))
    for name, e in comparison[0].items():
        v = max(e["metrics"]["max_abs_voltage"])
        assert v < limit, f"{name}: {v:.1f} V over the {limit} V limit"


def test_operation_counts_back_the_low_burden_claim(comparison):
    entries = comparison[0]
    rf = entries["robust_feedforward"]["operations_per_update"]
    ct = entries["computed_torque"]["operations_per_update"]
    # 20 operations per joint for the paper's law (p = 1) vs ~1700 for RNEA.
    assert rf["per_joint"] == 20.0, rf
    assert ct["total"] > 10 * rf["total"], (ct, rf)
    assert entries["computed_torque"]["update_time_s"]["seconds"] > 0, ct


# --- compare --presets: the designs side by side ---------------------------------


def test_presets_run_each_design_and_set_them_side_by_side(
    tmp_path, capsys, monkeypatch
):
    """Each column is that preset's own run, checked against a direct run."""
    from drake_ff.config import replace
    from drake_ff.sim.closed_loop import simulate
    from drake_ff.studies import robustness

    # Three of the standard cases: the side-by-side table is the same code
    # for every case, and each case runs all four controllers per preset.
    cases = robustness.standard_cases()
    keep = ("nominal", "mismatch_resistance", "mismatch_rotor_inertia")
    monkeypatch.setattr(
        robustness, "standard_cases", lambda: {k: cases[k] for k in keep}
    )

    cfg_file = tmp_path / "short.yaml"
    cfg_file.write_text("simulation:\n  duration: 0.2\n")
    out = tmp_path / "run"
    presets = ["robust", "paper-rotor-only"]
    argv = ["compare", "--config", str(cfg_file), "--out", str(out), "--cases"]
    assert main([*argv, "--repeats", "20", "--presets", ",".join(presets)]) == 0
    text = capsys.readouterr().out
    side = json.loads((out / "presets.json").read_text())
    assert side["presets"] == presets
    assert list(side["controllers"]) == list(baselines.CONTROLLERS)
    lines = text.splitlines()
    table = lines.index(
        "presets side by side: max tracking error [rad] and max |i| [A]"
    )
    row = lines[table + 3].split()  # header, rule, then robust_feedforward
    assert row[0] == "robust_feedforward", row
    for k, name in enumerate(presets):
        assert f"preset {name}:" in lines, lines[:3]
        data = json.loads((out / name / "comparison.json").read_text())
        own = {e["name"]: e for e in data["controllers"]}
        for controller, per in side["controllers"].items():
            assert per[name]["max_error_rad"] == own[controller]["max_error_rad"]
        # The paper's controller with that preset's design, run here directly.
        c = replace(load_config(cfg_file), **{"controller.preset": name})
        direct = max(simulate(c).summary()["max_abs_tracking_error"])
        got = side["controllers"]["robust_feedforward"][name]["max_error_rad"]
        assert got == pytest.approx(direct, rel=1e-9), (name, got, direct)
        assert float(row[1 + k]) == pytest.approx(direct, rel=5e-3), row
        for case, per in side["cases"].items():
            entry = data["robustness_cases"][case]["controllers"]["robust_feedforward"]
            assert per[name] == (None if entry["diverged"] else entry["max_error_rad"])
    assert list(side["cases"]) == list(keep)
    # The robust default is the better design on every mismatch case here.
    for case, per in side["cases"].items():
        if case.startswith("mismatch_"):
            assert per["robust"] < per["paper-rotor-only"], (case, per)


@pytest.mark.parametrize(
    "presets, config, needle",
    [
        ("robust", "", "--presets 'robust'; allowed: two or more preset names"),
        ("robust,nope", "", "--presets = 'nope'; allowed: robust, paper-rotor-only"),
        ("robust,robust", "", "a preset named twice"),
        (
            "robust,paper-rotor-only",
            "controller: !RobustFeedforward\n  outer_poles: "
            + str([[-100] * 4] * 6)
            + "\n",
            "--presets with controller.outer_poles",
        ),
        (
            "robust,paper-rotor-only",
            "controller: !PD {}\n",
            "--presets with controller PD",
        ),
    ],
)
def test_presets_refused_with_one_line(tmp_path, capsys, presets, config, needle):
    argv = ["compare", "--out", str(tmp_path / "out"), "--presets", presets]
    if config:
        (tmp_path / "c.yaml").write_text(config)
        argv += ["--config", str(tmp_path / "c.yaml")]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and needle in err[0], err
    assert not (tmp_path / "out").exists(), "refused before anything is written"
