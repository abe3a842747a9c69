"""The design, simulate, paper and paper-gains commands, run in-process."""

import json

import numpy as np
import pytest

from drake_ff.cli import main
from drake_ff.robots.motors import load_motors
from drake_ff.studies import paper


def run_cli(args, capsys):
    code = main(args)
    out = capsys.readouterr()
    return code, out.out, out.err


def test_version_and_help(capsys):
    code, out, _ = run_cli(["--version"], capsys)
    assert code == 0 and "drake-ff 0.1.0" in out, f"version output {out!r}"
    for command in ("design", "simulate", "paper", "paper-gains", "summary"):
        code, out, _ = run_cli([command, "--help"], capsys)
        assert code == 0 and "example:" in out, f"{command} --help lacks an example"


def test_design_json_fields_and_poles(capsys):
    code, out, _ = run_cli(["design", "--json"], capsys)
    assert code == 0
    data = json.loads(out)
    assert [j["name"] for j in data["joints"]] == load_motors().names
    for j in data["joints"]:
        assert set(j["motor"]) == {"R", "L", "Km", "Kb", "Jm", "Bm", "G"}
        assert len(j["K"]) == 3 and len(j["mu"]) == j["p"] + 3
        assert j["k0"] == pytest.approx(j["K"][0], rel=1e-15), "k0 must equal K1"
        assert len(j["outer_poles"]) == j["p"] + 3 and len(j["inner_poles"]) == 3
        assert all(re < 0 for re, _ in j["outer_poles"] + j["inner_poles"])
        assert j["outer_mismatch"] <= 1e-9 and j["inner_mismatch"] <= 1e-9


def test_saved_design_reproduces_default_run(tmp_path, capsys):
    code, out, _ = run_cli(["design", "--json"], capsys)
    (tmp_path / "d.json").write_text(out)
    assert run_cli(["simulate", "--out", str(tmp_path / "a")], capsys)[0] == 0
    args = [
        "simulate",
        "--design",
        str(tmp_path / "d.json"),
        "--out",
        str(tmp_path / "b"),
    ]
    assert run_cli(args, capsys)[0] == 0
    a = np.load(tmp_path / "a" / "results.npz")
    b = np.load(tmp_path / "b" / "results.npz")
    assert a["q"].shape == b["q"].shape, "saved design gave a different run length"
    np.testing.assert_allclose(b["q"], a["q"], rtol=0, atol=1e-12)
    summary = json.loads((tmp_path / "a" / "summary.json").read_text())
    for key in (
        "max_abs_tracking_error",
        "max_abs_tracking_error_after_start",
        "rms_tracking_error",
        "max_abs_voltage",
        "max_abs_current",
    ):
        assert len(summary[key]) == 6, f"summary {key} should have 6 joints"
    for key in (
        "integrator",
        "accuracy",
        "steps",
        "wall_time_s",
        "initial_condition",
        "package_versions",
    ):
        assert key in summary, f"summary.json lacks {key}"
    for name in (
        "t",
        "q",
        "qd",
        "qdd",
        "q_desired",
        "voltage",
        "current",
        "load_torque",
    ):
        assert name in a.files, f"results.npz lacks {name}"
        if name != "t":
            assert a[name].shape == (a["t"].size, 6), (
                f"{name} has shape {a[name].shape}"
            )
    assert max(summary["max_abs_tracking_error"]) <= 0.0014


def test_tampered_design_file_is_refused(tmp_path, capsys):
    code, out, _ = run_cli(["design", "--json"], capsys)
    data = json.loads(out)
    data["joints"][1]["mu"][0] *= 1.5
    (tmp_path / "d.json").write_text(json.dumps(data))
    args = [
        "simulate",
        "--design",
        str(tmp_path / "d.json"),
        "--out",
        str(tmp_path / "o"),
    ]
    code, _, err = run_cli(args, capsys)
    assert code == 2 and "joints[1]" in err and "outer_poles" in err, err
    assert not (tmp_path / "o" / "results.npz").exists()


def test_paper_command_report_and_figures(tmp_path, capsys):
    assert run_cli(["paper", "--out", str(tmp_path)], capsys)[0] == 0
    for fig in (
        "fig2_tracking_error_no_load.png",
        "fig3_load_torques.png",
        "fig4_tracking_error_with_load.png",
        "fig5_voltages.png",
        "fig6_output_trajectory.png",
    ):
        assert (tmp_path / fig).stat().st_size > 10_000, f"{fig} missing or empty"
    claims = json.loads((tmp_path / "claims.json").read_text())
    bound = claims[0]
    assert bound["paper"] == 0.0014 and bound["holds"] is True
    assert bound["measured"] <= 0.0014, f"paper bound fails: {bound['measured']}"
    report = (tmp_path / "report.md").read_text()
    assert "0.0014" in report and "joint 3" in report
    no_load = json.loads((tmp_path / "no-load" / "summary.json").read_text())
    # Without load the error is the start transient only: it decays below 1e-6 rad.
    assert max(no_load["max_abs_tracking_error_after_start"]) < 1e-6


def test_paper_gains_joint5_misprint_handled():
    motors = load_motors()
    corrected = paper.paper_gains_analysis(motors)
    literal = paper.paper_gains_analysis(motors, literal_joint5=True)
    assert corrected["joint5_mu4_used"] == 0.0105
    assert literal["joint5_mu4_used"] == 10.5
    assert corrected["all_stable"], (
        "paper gains should be stable with the shipped motors"
    )
    j5 = literal["joints"][4]
    assert not j5["outer_stable"], "the literal 10.5 should destabilise joint 5"
    worst = max(re for re, _ in j5["outer_poles"])
    assert worst > 0, (
        f"literal joint-5 outer poles should reach the RHP, max re {worst}"
    )


def test_paper_gains_command_simulates_or_refuses(capsys):
    code, out, _ = run_cli(["paper-gains", "--json"], capsys)
    data = json.loads(out)
    assert code == 0 and data["refused"] is None
    errs = data["simulation"]["max_abs_tracking_error"]
    assert len(errs) == 6 and max(errs) <= 0.0014, f"paper gains errors {errs}"
    code, out, _ = run_cli(["paper-gains", "--literal", "--json"], capsys)
    data = json.loads(out)
    assert code == 1 and "joint5" in data["refused"], data["refused"]
    assert data["simulation"] is None


def test_summary_records_the_design_that_ran(tmp_path, capsys):
    """simulate --design FILE (p = 2): summary.json says p = 2, not the config's 1."""
    cfg = tmp_path / "p2.yaml"
    cfg.write_text("design:\n  p: 2\n")
    short = tmp_path / "short.yaml"
    short.write_text("simulation:\n  duration: 0.2\n")
    assert main(["design", "--config", str(cfg), "--json"]) == 0
    saved = tmp_path / "p2.json"
    saved.write_text(capsys.readouterr().out)
    out = tmp_path / "run"
    argv = ["simulate", "--design", str(saved), "--config", str(short)]
    assert main([*argv, "--out", str(out)]) == 0
    s = json.loads((out / "summary.json").read_text())
    assert s["design"]["p"] == 2 and str(saved) in s["design"]["source"], s["design"]
    assert s["config"]["controller"]["p"] == 2, s["config"]["controller"]
    assert "not_used" in s["config"]["controller"], s["config"]["controller"]
    assert [len(p) for p in s["design"]["outer_poles"]] == [5] * 6, "p + 3 poles"
    file_K = [j["K"] for j in json.loads(saved.read_text())["joints"]]
    assert [j["K"] for j in s["design"]["joints"]] == file_K, "the file's gains ran"
    plain = tmp_path / "plain"
    assert main(["simulate", "--config", str(short), "--out", str(plain)]) == 0
    s = json.loads((plain / "summary.json").read_text())
    assert s["design"]["p"] == s["config"]["controller"]["p"] == 1
    assert s["design"]["source"] == "the configuration's design section"


def test_simulate_leaf_systems_from_the_command_line(tmp_path):
    """``python -m drake_ff simulate --systems leaf`` gives the compiled run.

    The paper scenario (arm, held start, p = 1), 0.2 s at RK5 1e-10 with a
    common 1 ms log grid: every logged signal agrees, q to 1e-9 rad.
    """
    import subprocess
    import sys

    cfg = tmp_path / "tight.yaml"
    cfg.write_text(
        "simulation:\n  duration: 0.2\n  integrator: runge_kutta5\n"
        "  accuracy: 1.0e-10\n  log_period: 1.0e-3\n  max_step: 0.002\n"
    )
    runs = {}
    for kind in ("compiled", "leaf"):
        out = tmp_path / kind
        argv = ["-q", "simulate", "--config", str(cfg), "--out", str(out)]
        done = subprocess.run(
            [sys.executable, "-m", "drake_ff", *argv, "--systems", kind],
            capture_output=True,
            text=True,
            timeout=300,
        )
        assert done.returncode == 0, f"{kind}: exit {done.returncode}: {done.stderr}"
        summary = json.loads((out / "summary.json").read_text())
        assert summary["systems"] == kind, f"summary.json says {summary['systems']}"
        runs[kind] = np.load(out / "results.npz")
    compiled, leaf = runs["compiled"], runs["leaf"]
    assert compiled["t"].shape == leaf["t"].shape == (201,), compiled["t"].shape
    dq = np.max(np.abs(compiled["q"] - leaf["q"]))
    assert dq <= 1e-9, f"leaf q differs from compiled by {dq:.3g} rad"
    for name in ("qd", "voltage", "current", "load_torque"):
        scale = np.max(np.abs(compiled[name]))
        d = np.max(np.abs(compiled[name] - leaf[name]))
        assert d <= 1e-9 * scale, f"{name}: leaf differs by {d:.3g} of {scale:.3g}"


def test_leaf_systems_refuse_a_part_without_a_leaf_kind(tmp_path, capsys):
    cfg = tmp_path / "waypoints.yaml"
    cfg.write_text("trajectory: !MinimumJerk {goal: [0.1, 0.2, 0.3, 0.1, 0.1, 0.1]}\n")
    argv = ["simulate", "--config", str(cfg), "--out", str(tmp_path / "o")]
    code, _, err = run_cli([*argv, "--systems", "leaf"], capsys)
    lines = [line for line in err.splitlines() if line.strip()]
    assert code == 2 and len(lines) == 1, f"exit {code}, stderr {lines}"
    for part in ("simulation.systems = 'leaf'", "!MinimumJerk", "!PaperCosine"):
        assert part in lines[0], f"{part!r} missing from {lines[0]!r}"
    assert not (tmp_path / "o").exists(), "bad input must write nothing"
    code, _, err = run_cli(["simulate", "--systems", "leef", *argv[3:]], capsys)
    assert code == 2 and "--systems" in err and "'leef'" in err, err


@pytest.mark.slow
def test_paper_command_leaf_systems_give_the_compiled_runs(tmp_path, capsys):
    """``paper --systems leaf``: both 2 s scenarios as with the compiled systems.

    RK5 at 1e-10 on a common 1 ms log grid, the realistic run skipped (it has
    its own sampled controller): q agrees to 1e-9 rad in each scenario.
    """
    cfg = tmp_path / "tight.yaml"
    cfg.write_text(
        "simulation:\n  integrator: runge_kutta5\n  accuracy: 1.0e-10\n"
        "  log_period: 1.0e-3\n"
    )
    for kind in ("compiled", "leaf"):
        argv = ["paper", "--config", str(cfg), "--no-realistic", "--systems", kind]
        code, _, err = run_cli([*argv, "--out", str(tmp_path / kind)], capsys)
        assert code == 0, f"{kind}: exit {code}: {err[-400:]}"
    for scenario in ("paper", "no-load"):
        a = np.load(tmp_path / "compiled" / scenario / "results.npz")
        b = np.load(tmp_path / "leaf" / scenario / "results.npz")
        assert a["t"].shape == b["t"].shape == (2001,), f"{scenario}: {a['t'].shape}"
        dq = np.max(np.abs(a["q"] - b["q"]))
        assert dq <= 1e-9, f"{scenario}: leaf q differs from compiled by {dq:.3g} rad"
        summary = json.loads(
            (tmp_path / "leaf" / scenario / "summary.json").read_text()
        )
        assert summary["systems"] == "leaf", f"{scenario}: {summary['systems']}"
