"""Tests of drake_ff.commands: the commands run in-process (``main(argv)``).

- ``design``, ``simulate``, ``paper``, ``paper-gains`` and ``summary``:
  output fields, a saved design reproduces the default run, a tampered one is
  refused, leaf systems from the command line give the compiled runs;
- ``config``: ``--print-defaults > f.yaml`` then ``simulate --config f.yaml``
  reproduces the default run bit for bit, every printed field has a comment
  from the dataclass source, a misspelled key names the nearest valid one,
  ``--check`` lists the changes;
- each trajectory kind (waypoints, CSV, minimum jerk) runs with ``--config``:
  summary, plots, limit warnings, the held start at theta_d(0);
- ``diagram`` draws the loop (or writes the .dot without Graphviz).

Commands whose output is a study's (compare, linearize, bench, sweep,
animate, export) are tested beside that study, where they share its fixtures.
"""

import dataclasses
import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from drake_ff.cli import main
from drake_ff.commands.config import defaults_yaml, field_comments
from drake_ff.config import LoopSpec, load_config
from drake_ff.errors import ConfigError
from drake_ff.loader import parse_yaml
from drake_ff.robots import load_motors
from drake_ff.studies import paper_gains

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
#: Simulated time of the command runs [s].
SHORT = 0.5
#: The examples' start angles (first CSV row, first waypoint, move start).
CSV_START = [0.1, -0.2, 0.1, 0.0, 0.2, 0.0]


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


@pytest.fixture(scope="module")
def default_simulate(tmp_path_factory):
    """The folder of ``drake-ff simulate --out DIR`` with the defaults (read-only)."""
    out = tmp_path_factory.mktemp("default_simulate")
    assert main(["simulate", "--out", str(out)]) == 0
    return out


def test_saved_design_reproduces_default_run(tmp_path, capsys, default_simulate):
    code, out, _ = run_cli(["design", "--json"], capsys)
    (tmp_path / "d.json").write_text(out)
    shutil.copytree(default_simulate, tmp_path / "a")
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
    # The 0.1.0 design beside the default: tests/test_output_report.py.
    argv = ["paper", "--out", str(tmp_path), "--no-compare"]
    assert run_cli(argv, capsys)[0] == 0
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
    paper = json.loads((tmp_path / "paper" / "summary.json").read_text())
    # Figs. 2 and 4 come from one controller, as in the paper: the same gains.
    assert no_load["design"] == paper["design"]
    assert "one design for both columns" in report
    # The robust default is designed on the rotor plus the arm's mean inertia:
    # on the rotors alone that mismatch outlasts the start, and the report
    # says why (the paper's own rotor-only design: test_output_report.py).
    fig2 = claims[1]
    after = max(no_load["max_abs_tracking_error_after_start"])
    assert fig2["after_start"] == after and after > 1e-6
    assert fig2["holds"] is False and "arm's inertia" in fig2["why"]
    assert "3.29 kg m^2 against the rotor's 0.784" in fig2["why"]


def test_paper_gains_joint5_misprint_handled():
    motors = load_motors()
    corrected = paper_gains.paper_gains_analysis(motors)
    literal = paper_gains.paper_gains_analysis(motors, literal_joint5=True)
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
        argv = ["paper", "--config", str(cfg), "--no-realistic", "--no-compare"]
        argv += ["--systems", kind]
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


def _run(tmp_path, name, text) -> tuple[dict, dict]:
    f = tmp_path / f"{name}.yaml"
    if "simulation:" not in text:
        text += f"simulation: {{duration: {SHORT}}}\n"
    f.write_text(text)
    out = tmp_path / name
    assert main(["simulate", "--config", str(f), "--out", str(out), "--plots"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    with np.load(out / "results.npz") as r:
        arrays = {k: r[k] for k in r.files}
    for png in ("tracking_error.png", "voltage.png", "trajectory.png"):
        assert (out / png).stat().st_size > 10_000, f"{name}: {png} missing"
    return summary, arrays


@pytest.mark.parametrize(
    "name, text, q0",
    [
        (
            "csv",
            # The README's example, its relative path made absolute.
            (EXAMPLES / "csv_trajectory.yaml")
            .read_text()
            .replace("path: trajectory.csv", f"path: {EXAMPLES / 'trajectory.csv'}")
            .replace("duration: 2.0", f"duration: {SHORT}"),
            CSV_START,
        ),
        (
            "waypoints",
            "trajectory: !Waypoints\n  times: [0.0, 0.3, 0.6]\n  positions:\n"
            "    - [0.2, -0.3, 0.2, 0.1, 0.0, 0.3]\n"
            "    - [0.4, 0.0, 1.1, 0.3, -0.4, 0.5]\n"
            "    - [0.5, 0.1, 0.0, 0.3, 0.0, 0.5]\n",
            [0.2, -0.3, 0.2, 0.1, 0.0, 0.3],
        ),
        (
            "minimum_jerk",
            "trajectory: !MinimumJerk\n  start: [0.0, 0.2, -0.2, 0.0, 0.0, 0.0]\n"
            "  goal: [0.8, -0.3, 0.6, 1.0, -0.5, 1.2]\n  move_time: 0.4\n"
            "  start_time: 0.05\n",
            [0.0, 0.2, -0.2, 0.0, 0.0, 0.0],
        ),
    ],
)
def test_each_kind_runs_from_the_command_line_held_at_its_start(
    tmp_path, motors, name, text, q0
):
    summary, r = _run(tmp_path, name, text)
    np.testing.assert_allclose(r["q_desired"][0], q0, atol=1e-12)
    np.testing.assert_allclose(
        r["q"][0], q0, atol=1e-12, err_msg="not held at theta_d(0)"
    )
    assert np.max(np.abs(r["qdd"][0])) < 1e-8, f"{name}: qdd(0) = {r['qdd'][0]}"
    # The currents hold the arm against gravity at q(0) (not at q = 0).
    from drake_ff.robots import make_plant

    plant = make_plant(motors, kind="bare")
    ctx = plant.CreateDefaultContext()
    plant.SetPositions(ctx, q0)
    gravity = -plant.CalcGravityGeneralizedForces(ctx)
    G, Km = (np.array(motors.column(c)) for c in ("gear_ratio", "torque_constant"))
    np.testing.assert_allclose(r["current"][0], gravity / (G * Km), atol=1e-12)
    assert max(summary["max_abs_tracking_error"]) < 1.4e-3, summary
    assert summary["config"]["trajectory"]["kind"] != "PaperCosine"
    if name == "waypoints":
        # Joint 3 to 1.1 rad: past its limit, found on the spline.
        assert any("joint3" in w for w in summary["limit_warnings"]), summary[
            "limit_warnings"
        ]
    else:
        assert not any("angle" in w for w in summary["limit_warnings"])


def _have_simulate() -> bool:
    try:
        import drake_ff.commands.simulate  # noqa: F401
    except ImportError:
        return False
    return True


def _leaf_fields(obj, prefix=""):
    out = []
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name)
        if dataclasses.is_dataclass(value):
            out += _leaf_fields(value, f"{prefix}{f.name}.")
        else:
            out.append(f"{prefix}{f.name}")
    return out


def _flatten(data, prefix=""):
    out = {}
    for k, v in data.items():
        if isinstance(v, dict) and v:
            out |= _flatten(v, f"{prefix}{k}.")
        elif not isinstance(v, dict):
            out[f"{prefix}{k}"] = v
    return out


def test_print_defaults_round_trips_to_the_defaults(tmp_path, capsys):
    assert main(["config", "--print-defaults"]) == 0
    text = capsys.readouterr().out
    f = tmp_path / "f.yaml"
    f.write_text(text)
    assert load_config(f) == LoopSpec(), "the printed defaults load as other values"
    keys = sorted(_flatten(parse_yaml(text)))
    assert keys == sorted(_leaf_fields(LoopSpec())), f"printed keys: {keys}"


def test_every_printed_field_has_a_comment():
    lines = defaults_yaml().splitlines()
    keyed = [i for i, ln in enumerate(lines) if ln.strip() and ln.lstrip()[0] != "#"]
    uncommented = [lines[i] for i in keyed if not lines[i - 1].lstrip().startswith("#")]
    assert uncommented == [], f"keys without a comment above: {uncommented}"
    assert len(keyed) >= len(_leaf_fields(LoopSpec())), f"{len(keyed)} key lines"


def test_comments_come_from_the_dataclass_source():
    from drake_ff.config import SimulationConfig

    comments = field_comments(SimulationConfig)
    first, *rest = comments["duration"].splitlines()
    assert first.startswith("Simulated time [s] (> 0)."), comments["duration"]
    assert "TRAJECTORY_HOLD" in rest[-1], rest
    names = {f.name for f in dataclasses.fields(SimulationConfig)}
    assert set(comments) == names, f"fields without comment: {names - set(comments)}"
    text = defaults_yaml()
    assert f"# {rest[-1]}\n  duration: 2.0\n" in text, text[:2000]


def test_print_defaults_then_simulate_reproduces_the_default_run(
    tmp_path, capsys, default_run, default_simulate
):
    f = tmp_path / "f.yaml"
    assert main(["config", "--print-defaults"]) == 0
    f.write_text(capsys.readouterr().out)
    from drake_ff.sim.closed_loop import simulate

    a = simulate(load_config(f)).arrays()
    b = default_run.arrays()
    for name in b:
        assert np.array_equal(a[name], b[name]), f"{name} differs (library)"
    if not _have_simulate():
        pytest.skip("drake_ff/commands/simulate.py is missing: command not checked")
    assert main(["simulate", "--config", str(f), "--out", str(tmp_path / "d")]) == 0
    shutil.copytree(default_simulate, tmp_path / "ref")
    with (
        np.load(tmp_path / "d" / "results.npz") as got,
        np.load(tmp_path / "ref" / "results.npz") as ref,
    ):
        assert sorted(got.files) == sorted(ref.files), got.files
        for name in ref.files:
            assert np.array_equal(got[name], ref[name]), f"{name} differs (command)"
        np.testing.assert_array_equal(
            got["q"], a["q"], err_msg="command vs library run"
        )


@pytest.mark.parametrize(
    "text, bad, near",
    [
        ("senario: paper\n", "senario", "scenario"),
        ("simulation:\n  durration: 1.0\n", "durration", "duration"),
        (
            "trajectory:\n  amplitudes: [0.1, 0.1, 0.1, 0.1, 0.1, 0.1]\n",
            "amplitudes",
            "amplitude",
        ),
        ("desing:\n  p: 2\n", "desing", "design"),
    ],
)
def test_misspelled_key_names_it_and_the_nearest(tmp_path, capsys, text, bad, near):
    f = tmp_path / "bad.yaml"
    f.write_text(text)
    with pytest.raises(ConfigError) as err:
        load_config(f)
    msg = str(err.value)
    assert f"'{bad}'" in msg and f"did you mean '{near}'" in msg, msg
    assert main(["config", "--check", str(f)]) == 2, "a bad file must exit 2"
    stderr = capsys.readouterr().err
    assert stderr.count("\n") == 1 and bad in stderr and near in stderr, stderr


def test_misspelled_key_stops_simulate(tmp_path, capsys):
    if not _have_simulate():
        pytest.skip("drake_ff/commands/simulate.py is missing")
    f = tmp_path / "bad.yaml"
    f.write_text("simulation:\n  duraton: 0.1\n")
    assert main(["simulate", "--config", str(f), "--out", str(tmp_path / "d")]) == 2
    err = capsys.readouterr().err
    assert "duraton" in err and "'duration'" in err, err
    assert not (tmp_path / "d" / "results.npz").exists(), "a run started anyway"


def test_check_lists_the_changes(tmp_path, capsys):
    default = LoopSpec().simulation
    f = tmp_path / "mine.yaml"
    f.write_text(
        f"simulation:\n  duration: 0.75\n  accuracy: {default.accuracy / 10}\n"
    )
    assert main(["config", "--check", str(f)]) == 0
    out = capsys.readouterr().out
    expected = [
        f"simulation.duration: 0.75  (default {default.duration})",
        f"simulation.accuracy: {default.accuracy / 10}  (default {default.accuracy})",
    ]
    for line in expected:
        assert line in out, out
    assert out.count("(default") == 2, f"unchanged keys listed: {out}"


@pytest.mark.skipif(shutil.which("dot") is None, reason="Graphviz 'dot' not installed")
def test_diagram_svg_shows_the_loop(tmp_path):
    out = tmp_path / "sub" / "loop.svg"
    assert main(["diagram", "--out", str(out)]) == 0
    svg = out.read_text()
    assert svg.lstrip().startswith("<?xml") and "<svg" in svg, svg[:200]
    for block in ("RobustFeedforwardCompensator", "TrajectoryGenerator"):
        assert svg.count(block) == 1, f"{block} appears {svg.count(block)} times"
    # The motors' blocks join the loop flat (systems.dc_motors.add_dc_motors):
    # their circuits are the one LinearSystem named dc_motors.
    for block in ("name=dc_motors<", "name=dc_motors_inputs<", "LinearSystem"):
        assert svg.count(block) == 1, f"{block} appears {svg.count(block)} times"


def test_diagram_without_dot_writes_the_source(tmp_path, monkeypatch, caplog):
    monkeypatch.setattr(shutil, "which", lambda name: None)
    out = tmp_path / "loop.png"
    with caplog.at_level("WARNING"):
        assert main(["diagram", "--scenario", "no-load", "--out", str(out)]) == 0
    source = (tmp_path / "loop.dot").read_text()
    assert not out.exists(), "a PNG appeared without dot"
    assert source.startswith("digraph") and "dc_motors" in source, source[:200]
    assert "load_torque" not in source, "the no-load loop has no LoadTorque"
    assert "dot -Tpng" in caplog.text, caplog.text


def test_diagram_rejects_unknown_format(tmp_path, capsys):
    assert main(["diagram", "--out", str(tmp_path / "loop.jpeg")]) == 2
    err = capsys.readouterr().err
    assert "'.jpeg'" in err and ".svg" in err, err
