"""The loop specification (drake_ff.config): tagged unions, 0.1.0 files, paths.

- ``!Tag``, ``kind:`` and an untagged mapping (the default's kind) read the
  same; an unknown kind names the nearest one;
- a 0.1.0 file (``scenario:``, ``design:``, ``robustness:``) loads to the
  same specification as its rewrite, and its errors name the old key;
- relative paths resolve against the configuration file, not the working
  folder;
- the bug of 0.1.0: ``robustness: {resistance_scale: 1.3}`` given to
  ``simulate`` was recorded and ignored; now it changes the run.
"""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest

from drake_ff.cli import main
from drake_ff.config import (
    ComputedTorque,
    LoopSpec,
    PaperCosine,
    RobustFeedforward,
    config_from_data,
    config_to_data,
    load_config,
    replace,
)
from drake_ff.errors import ConfigError
from drake_ff.loader import parse_yaml
from drake_ff.robots import default_motor_file

#: Simulated time of the command runs here [s]: past the start transient.
SHORT = 0.2


def load_text(text: str, **kw) -> LoopSpec:
    return config_from_data(parse_yaml(text), **kw)


def test_tag_kind_and_untagged_mapping_read_the_same():
    a = load_text("controller: !ComputedTorque {bandwidth: 50.0}\n")
    b = load_text("controller: {kind: ComputedTorque, bandwidth: 50.0}\n")
    c = load_text("controller: {kind: computed_torque, bandwidth: 50.0}\n")
    assert a == b == c, (a.controller, b.controller, c.controller)
    assert a.controller == ComputedTorque(bandwidth=50.0), a.controller
    # Untagged: the default's kind (the paper compensator) with p changed.
    d = load_text("controller: {p: 2}\n")
    assert d.controller == RobustFeedforward(p=2), d.controller
    t = load_text("trajectory: {period: [2.0, 2.0, 2.0, 2.0, 2.0, 2.0]}\n")
    assert isinstance(t.trajectory, PaperCosine) and t.trajectory.period == [2.0] * 6


def test_round_trip_through_data_keeps_every_kind():
    cfg = load_text(
        "trajectory: !MinimumJerk {goal: [0.1, 0.2, 0.3, 0.1, 0.1, 0.1]}\n"
        "controller: !PD {damping: 0.9}\n"
    )
    data = config_to_data(cfg)
    assert data["trajectory"]["kind"] == "MinimumJerk", data["trajectory"]
    assert config_from_data(json.loads(json.dumps(data))) == cfg


@pytest.mark.parametrize(
    "text, needles",
    [
        (
            "controller: !ComputedTorq {}\n",
            ["unknown kind 'ComputedTorq'", "ComputedTorque"],
        ),
        ("trajectory: !Waypoint {}\n", ["'Waypoint'", "did you mean 'Waypoints'"]),
        ("controller: !PD {dampin: 0.5}\n", ["'dampin'", "did you mean 'damping'"]),
        ("deviations: {mismatch: {resistance: 1.3}}\n", ["resistance_scale"]),
        ("robot: {plant: arms}\n", ["robot.plant", "'arm'"]),
        (
            "robustness: {resistance_scal: 1.3}\n",
            ["resistance_scal", "resistance_scale"],
        ),
    ],
)
def test_bad_kinds_and_keys_name_the_nearest(text, needles):
    with pytest.raises(ConfigError) as e:
        load_text(text)
    for needle in needles:
        assert needle in str(e.value), f"{needle!r} not in: {e.value}"


OLD = """\
scenario: paper
design:
  p: 2
robustness:
  resistance_scale: 1.3
  payload_mass: 2.5
  coulomb_friction: true
  sample_rate: 1000.0
"""
NEW = """\
robot: {plant: arm}
controller: !RobustFeedforward {p: 2}
deviations:
  mismatch: {resistance_scale: 1.3}
  payload: {mass: 2.5}
  friction: {coulomb: true}
  sampling: {rate: 1000.0}
"""


def test_a_0_1_file_loads_as_its_rewrite():
    assert load_text(OLD) == load_text(NEW)
    old = replace(
        load_config(),
        scenario="no-load",
        **{"design.p": 2, "robustness.sample_rate": 500.0},
    )
    assert old.robot.plant == "rotors_only" and old.controller.p == 2
    assert old.deviations.sampling.rate == 500.0


def test_a_0_1_file_error_names_the_old_key():
    with pytest.raises(ConfigError) as e:
        load_text("design:\n  p: 3\n")
    assert "design.p (now controller.p) = 3" in str(e.value), e.value
    with pytest.raises(ConfigError, match="both given"):
        load_text("design: {p: 2}\ncontroller: {p: 1}\n")


def test_relative_paths_resolve_against_the_config_file(tmp_path, monkeypatch):
    folder = tmp_path / "project"
    folder.mkdir()
    shutil.copy(default_motor_file(), folder / "my_motors.yaml")
    (folder / "run.yaml").write_text("robot: {motor_file: my_motors.yaml}\n")
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    cfg = load_config("../project/run.yaml")
    assert cfg.robot.motor_file == str(folder.resolve() / "my_motors.yaml")
    with pytest.raises(ConfigError, match="robot.motor_file"):
        load_text("robot: {motor_file: my_motors.yaml}\n")


def test_print_defaults_says_how_paths_resolve(capsys):
    assert main(["config", "--print-defaults"]) == 0
    text = capsys.readouterr().out
    assert "relative to the folder of the file that names them" in text
    for kind in ("!Waypoints", "!CsvFile", "!MinimumJerk", "!ComputedTorque", "!PD"):
        assert f"# controller: {kind}" in text or f"# trajectory: {kind}" in text, kind


def _simulate(tmp_path, name: str, text: str) -> list:
    f = tmp_path / f"{name}.yaml"
    f.write_text(f"simulation: {{duration: {SHORT}}}\n" + text)
    out = tmp_path / name
    assert main(["simulate", "--config", str(f), "--out", str(out)]) == 0
    return json.loads((out / "summary.json").read_text())["max_abs_tracking_error"]


def test_the_0_1_bug_resistance_mismatch_now_reaches_simulate(tmp_path):
    nominal = _simulate(tmp_path, "nominal", "")
    new = _simulate(
        tmp_path, "new", "deviations: {mismatch: {resistance_scale: 1.3}}\n"
    )
    old = _simulate(tmp_path, "old", "robustness: {resistance_scale: 1.3}\n")
    assert old == new, "the 0.1.0 spelling and the new one must run the same"
    change = np.max(np.abs(np.array(new) - np.array(nominal)))
    # A 30 % larger R is a real mismatch for the compensator: the error moves
    # by far more than the integrator's noise (1e-7 rad).
    assert change > 1e-6, f"resistance_scale 1.3 moved the error by {change:.2e} rad"


def test_sweep_section_is_refused_outside_sweep(tmp_path, capsys):
    f = tmp_path / "s.yaml"
    f.write_text("sweep: {payload_mass: [0.0, 1.0]}\n")
    assert main(["simulate", "--config", str(f), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "sweep:" in err and "drake-ff sweep" in err and len(err.splitlines()) == 1


@pytest.mark.parametrize(
    "text, needles",
    [
        (
            "simulation: {systems: leef}\n",
            ["simulation.systems = 'leef'", "did you mean 'leaf'", "compiled, leaf"],
        ),
        (
            "simulation: {systems: leaf}\ncontroller: !PD {}\n",
            ["simulation.systems = 'leaf'", "!PD", "!RobustFeedforward"],
        ),
        (
            "simulation: {systems: leaf}\ntrajectory: !Waypoints {times: [0.0, 1.0]}\n",
            ["simulation.systems = 'leaf'", "!Waypoints", "!PaperCosine"],
        ),
        (
            "simulation: {systems: leaf}\ndeviations: {saturation: {enabled: true}}\n",
            ["simulation.systems = 'leaf'", "deviations.saturation"],
        ),
        (
            "simulation: {systems: leaf}\ndeviations: {sampling: {rate: 1000.0}}\n",
            ["simulation.systems = 'leaf'", "deviations.sampling"],
        ),
    ],
)
def test_leaf_systems_refuse_what_they_cannot_run(text, needles):
    with pytest.raises(ConfigError) as e:
        load_text(text)
    for needle in needles:
        assert needle in str(e.value), f"{needle!r} not in: {e.value}"


def test_systems_field_is_documented_and_round_trips(capsys):
    assert main(["config", "--print-defaults"]) == 0
    text = capsys.readouterr().out
    assert "systems: compiled" in text, "print-defaults lacks simulation.systems"
    cfg = load_text("simulation: {systems: leaf}\ncontroller: !FeedforwardOnly {}\n")
    assert cfg.simulation.systems == "leaf", cfg.simulation
    assert config_from_data(config_to_data(cfg)) == cfg


def test_model_file_is_the_arm_that_runs(tmp_path):
    """robot.model_file: a copy of the shipped URDF runs bit for bit the same
    (given the same trajectory, poles and frames: a model of your own has no
    descriptor, so no default move or design file); a copy with link 2 twice
    as heavy does not; a broken file is refused."""
    from drake_ff.robots import get_robot, model_file
    from drake_ff.sim.closed_loop import simulate

    text = model_file("puma560.urdf").read_text()
    (tmp_path / "arm.urdf").write_text(text)
    poles = [[z.real for z in row] for row in get_robot().presets.get().poles(1)]
    rest = (
        f"simulation: {{duration: {SHORT}}}\ntrajectory: !PaperCosine {{}}\n"
        f"controller: {{outer_poles: {poles}, inertia: rotor+arm-mean}}\n"
    )
    (tmp_path / "same.yaml").write_text(f"robot: {{model_file: arm.urdf}}\n{rest}")
    (tmp_path / "ref.yaml").write_text(rest)
    ref = simulate(load_config(tmp_path / "ref.yaml"))
    nominal = simulate(replace(load_config(), **{"simulation.duration": SHORT}))
    assert np.array_equal(nominal.q, ref.q), "explicit robust poles = the preset"
    same = simulate(load_config(tmp_path / "same.yaml"))
    assert np.array_equal(same.q, ref.q), "the same model must give the same run"
    import re

    heavy = re.sub(
        r'(<link name="link2">.*?<mass value=")([0-9.eE+-]+)',
        lambda m: m[1] + repr(2 * float(m[2])),
        text,
        count=1,
        flags=re.S,
    )
    assert heavy != text
    (tmp_path / "heavy.urdf").write_text(heavy)
    (tmp_path / "heavy.yaml").write_text(f"robot: {{model_file: heavy.urdf}}\n{rest}")
    moved = simulate(load_config(tmp_path / "heavy.yaml"))
    diff = np.max(np.abs(moved.q[-1] - ref.q[-1]))
    assert diff > 1e-9, "a heavier link 2 must show"
    (tmp_path / "bad.urdf").write_text("<robot name='x'><link></robot>")
    (tmp_path / "bad.yaml").write_text("robot: {model_file: bad.urdf}\n")
    with pytest.raises(ConfigError, match="model file"):
        simulate(load_config(tmp_path / "bad.yaml"))


def test_check_says_a_file_uses_the_0_1_layout(tmp_path, capsys):
    f = tmp_path / "old.yaml"
    f.write_text(OLD)
    assert main(["config", "--check", str(f)]) == 0
    out = capsys.readouterr().out
    assert "0.1.0 layout" in out and "robustness: -> deviations:" in out, out
    assert "deviations.mismatch.resistance_scale: 1.3" in out, out
    g = tmp_path / "new.yaml"
    g.write_text(NEW)
    assert main(["config", "--check", str(g)]) == 0
    assert "0.1.0 layout" not in capsys.readouterr().out
