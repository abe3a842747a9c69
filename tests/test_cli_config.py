"""The configuration on the command line: defaults, checks, examples, diagram.

- ``drake-ff config --print-defaults > f.yaml`` then ``drake-ff simulate
  --config f.yaml`` reproduces the default run bit for bit;
- a misspelled key is an error naming it and the nearest valid key;
- every example YAML loads, and the scenario examples run (shortened);
- ``drake-ff diagram`` draws the loop (or writes the .dot without Graphviz);
- the progress bar redraws at a bounded rate and only on a terminal.
"""

from __future__ import annotations

import dataclasses
import io as stdio
import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from drake_ff.cli import main
from drake_ff.commands.config import defaults_yaml, field_comments
from drake_ff.config import Config, load_config
from drake_ff.config.loader import dump_yaml, parse_yaml
from drake_ff.errors import ConfigError
from drake_ff.sim.progress import ProgressBar

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
#: The examples of the simulate command's scenarios, run shortened here.
SCENARIO_EXAMPLES = {"paper.yaml": "paper", "no_load.yaml": "no-load"}
#: Simulated time [s] of the shortened example runs.
SHORT = 0.3
#: The paper's tracking-error bound [rad] (it reports about 0.0014 rad).
PAPER_BOUND = 1.4e-3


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


# --- print-defaults -------------------------------------------------------


def test_print_defaults_round_trips_to_the_defaults(tmp_path, capsys):
    assert main(["config", "--print-defaults"]) == 0
    text = capsys.readouterr().out
    f = tmp_path / "f.yaml"
    f.write_text(text)
    assert load_config(f) == Config(), "the printed defaults load as other values"
    keys = sorted(_flatten(parse_yaml(text)))
    assert keys == sorted(_leaf_fields(Config())), f"printed keys: {keys}"


def test_every_printed_field_has_a_comment():
    lines = defaults_yaml().splitlines()
    keyed = [i for i, ln in enumerate(lines) if ln.strip() and ln.lstrip()[0] != "#"]
    uncommented = [lines[i] for i in keyed if not lines[i - 1].lstrip().startswith("#")]
    assert uncommented == [], f"keys without a comment above: {uncommented}"
    assert len(keyed) >= len(_leaf_fields(Config())), f"{len(keyed)} key lines"


def test_comments_come_from_the_dataclass_source():
    from drake_ff.config import SimulationConfig

    comments = field_comments(SimulationConfig)
    assert comments["duration"] == "Simulated time [s] (> 0).", comments["duration"]
    names = {f.name for f in dataclasses.fields(SimulationConfig)}
    assert set(comments) == names, f"fields without comment: {names - set(comments)}"
    assert f"# {comments['duration']}\n  duration: 2.0\n" in defaults_yaml()


def test_print_defaults_then_simulate_reproduces_the_default_run(tmp_path, capsys):
    f = tmp_path / "f.yaml"
    assert main(["config", "--print-defaults"]) == 0
    f.write_text(capsys.readouterr().out)
    from drake_ff.sim.closed_loop import simulate

    a = simulate(load_config(f)).arrays()
    b = simulate(load_config()).arrays()
    for name in b:
        assert np.array_equal(a[name], b[name]), f"{name} differs (library)"
    if not _have_simulate():
        pytest.skip("drake_ff/commands/simulate.py is missing: command not checked")
    assert main(["simulate", "--config", str(f), "--out", str(tmp_path / "d")]) == 0
    assert main(["simulate", "--out", str(tmp_path / "ref")]) == 0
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


# --- misspelled and bad keys ----------------------------------------------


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
    default = Config().simulation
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


# --- examples ---------------------------------------------------------------


@pytest.mark.parametrize("name", sorted(p.name for p in EXAMPLES.glob("*.yaml")))
def test_example_file_is_valid(name):
    cfg = load_config(EXAMPLES / name)
    assert cfg.simulation.duration > 0, f"{name}: duration {cfg.simulation.duration}"


def test_paper_example_is_the_default_run():
    assert load_config(EXAMPLES / "paper.yaml") == Config(), "paper.yaml drifted"


@pytest.mark.parametrize("name, scenario", sorted(SCENARIO_EXAMPLES.items()))
def test_scenario_example_runs(tmp_path, name, scenario):
    data = parse_yaml((EXAMPLES / name).read_text())
    data.setdefault("simulation", {})["duration"] = SHORT
    f = tmp_path / name
    f.write_text(dump_yaml(data))
    cfg = load_config(f)
    assert cfg.scenario == scenario, f"{name} has scenario {cfg.scenario}"
    if _have_simulate():
        out = tmp_path / "out"
        assert main(["simulate", "--config", str(f), "--out", str(out)]) == 0
        summary = json.loads((out / "summary.json").read_text())
        err = max(summary["max_abs_tracking_error"])
    else:
        from drake_ff.sim.closed_loop import simulate

        err = max(simulate(cfg).summary()["max_abs_tracking_error"])
    assert 0 < err < PAPER_BOUND, f"{name}: max tracking error {err} rad"


# --- diagram ---------------------------------------------------------------


@pytest.mark.skipif(shutil.which("dot") is None, reason="Graphviz 'dot' not installed")
def test_diagram_svg_shows_the_loop(tmp_path):
    out = tmp_path / "sub" / "loop.svg"
    assert main(["diagram", "--out", str(out)]) == 0
    svg = out.read_text()
    assert svg.lstrip().startswith("<?xml") and "<svg" in svg, svg[:200]
    for block in ("RobustFeedforwardCompensator", "DCMotors", "TrajectoryGenerator"):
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


# --- progress bar -----------------------------------------------------------


class _Context:
    def __init__(self, t):
        self.t = t

    def get_time(self):
        return self.t


def test_progress_bar_is_silent_off_a_terminal():
    stream = stdio.StringIO()
    bar = ProgressBar(2.0, stream=stream, min_interval=0.0)
    for t in np.linspace(0, 2, 50):
        assert bar(_Context(t)) is None, "the monitor must not stop the run"
    bar.close()
    assert (bar.enabled, bar.updates, stream.getvalue()) == (False, 0, ""), (
        f"drew on a non-terminal: {stream.getvalue()!r}"
    )


def test_progress_bar_redraw_rate_is_bounded():
    stream = stdio.StringIO()
    with ProgressBar(2.0, stream=stream, enabled=True, min_interval=60.0) as bar:
        for t in np.linspace(0, 2, 1000):
            bar(_Context(t))
        assert bar.updates == 1, f"{bar.updates} redraws in well under 60 s"
    with ProgressBar(2.0, stream=stream, enabled=True, min_interval=0.0) as bar:
        for t in (0.5, 1.0, 2.5):
            bar(_Context(t))
        assert bar.updates == 3, f"{bar.updates} redraws for 3 calls"
        assert bar._bar.n == 2.0, f"bar at {bar._bar.n}, beyond the run's end"
    assert "2.000/2.000 s" in stream.getvalue(), stream.getvalue()[-200:]
