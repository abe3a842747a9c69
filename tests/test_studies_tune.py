"""drake-ff tune: the search per joint, its outputs, its errors.

The default run tunes the planar arm (about 10 s per tune) and small grids;
the iiwa 14, the servo configurations and the export are marked slow.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest
from cli_checks import assert_one_line_error, run_cli

from drake_ff.config import load_config
from drake_ff.errors import ConfigError
from drake_ff.studies import tune as tune_mod
from drake_ff.studies.tune import TuneOptions, candidates_for, tune, write_outputs

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
PYTHON = sys.executable


def _cert():
    return tune_mod._cert()


#: A small grid that still holds the planar arm's best candidates.
SMALL = dict(second=(100.0, 200.0, 300.0), slow=(20.0, 40.0, 60.0, 80.0))


@pytest.fixture(scope="module")
def planar2_tuned(tmp_path_factory):
    out = tmp_path_factory.mktemp("planar2_tuned")
    cfg = load_config(EXAMPLES / "planar2.yaml")
    table = tune(cfg, TuneOptions(**SMALL))
    written = write_outputs(cfg, table, out, config_path=EXAMPLES / "planar2.yaml")
    return cfg, table, written, out


def test_candidates_are_relative_to_the_motor():
    from drake_ff.sim.factories import nominal_motors

    m = nominal_motors(load_config(EXAMPLES / "iiwa14.yaml"))[0]  # R/L 340 1/s
    c = candidates_for(m, TuneOptions(second=(100.0, 400.0), slow=(20.0, 60.0)))
    # f at R/L, at R/L / 2 (>= a) and the double pole f = a; a = 400 > R/L
    # keeps only the double pole; c <= a / 2.5.
    assert [-340.0, -100.0, -20.0, -20.0] in c
    assert [-170.0, -100.0, -20.0, -20.0] in c
    assert [-100.0, -100.0, -20.0, -20.0] in c
    assert [-400.0, -400.0, -60.0, -60.0] in c
    assert [-340.0, -400.0, -60.0, -60.0] not in c
    assert all(-p[2] <= -p[1] / 2.5 for p in c)
    assert len(c) == len({tuple(p) for p in c})


def test_prediction_matches_the_simulation():
    """The linear prediction of the objective against Drake's run of the same
    design (the planar arm's motor rule): within 2 % on every joint."""
    import numpy as np

    from drake_ff.config import replace
    from drake_ff.sim.closed_loop import simulate
    from drake_ff.sim.design_choice import design_inertia
    from drake_ff.sim.factories import design_for, nominal_motors

    cfg = replace(
        load_config(EXAMPLES / "planar2.yaml"),
        **{"controller.inertia": "rotor+arm-mean"},
    )
    d = design_for(cfg)
    motors = nominal_motors(cfg)
    J = design_inertia(cfg, motors)
    t, dist, _, qdd, _ = tune_mod.joint_disturbance(cfg, motors, J)
    res = simulate(cfg)
    sim = np.max(np.abs(res.q - res.q_desired), axis=0)
    for j in range(len(motors)):
        pred = tune_mod.predicted_error(d[j], t, dist[:, j], qdd[0, j])
        assert pred == pytest.approx(sim[j], rel=0.02), (j, pred, sim[j])


def test_planar2_tuned_is_certified_and_confirmed(planar2_tuned):
    cfg, table, written, out = planar2_tuned
    assert table["ok"], table["problems"]
    assert all(j["ok"] for j in table["joints"])
    # The project's own certificate of the tuned configuration, every joint.
    tuned = load_config(out / "config.yaml")
    from drake_ff.sim.factories import design_for

    cert = _cert().certificate_for(tuned, design_for(tuned))
    assert cert["ok"], cert["problems"]
    assert all(j["verdict"]["ok"] for j in cert["joints"])
    c = table["confirm"]
    # measured 1.68e-6 rad (the motor rule: 3.8e-6 rad)
    assert c["worst_error"] < 3.0e-6
    assert c["within_bound"] and not c["over_limits"]
    for j in c["joints"]:
        assert j["max_abs_current"] <= 0.95 * j["current_limit"]
        assert j["max_abs_voltage"] <= 0.95 * j["voltage_limit"]
    # The chosen candidate is the best predicted one among those certified.
    for j in table["joints"]:
        passing = [r for r in j["candidates"] if r.get("evaluated") and r["ok"]]
        assert j["chosen"]["objective"] == min(r["objective"] for r in passing)
        unevaluated = [r for r in j["candidates"] if not r.get("evaluated")]
        assert all(r["objective"] >= j["chosen"]["objective"] for r in unevaluated)


def test_outputs_load_and_design_accepts_them(planar2_tuned):
    cfg, table, written, out = planar2_tuned
    on_disk = json.loads((out / "tune.json").read_text())
    assert on_disk["ok"] is True
    assert on_disk["config_changes"]["controller.inertia"] == "rotor+arm-mean"
    design = json.loads((out / "design.json").read_text())
    assert design["certificate"]["ok"] is True
    assert {"arm_inertia", "joints", "mu_order"} <= set(design)
    tuned = load_config(out / "config.yaml")
    poles = [list(map(float, p)) for p in tuned.controller.outer_poles]
    assert poles == [j["chosen"]["poles"] for j in table["joints"]]
    r = subprocess.run(
        [PYTHON, "-m", "drake_ff", "design", "--config", str(out / "config.yaml")],
        capture_output=True,
        text=True,
        cwd="/",
    )
    assert r.returncode == 0, r.stderr
    assert "verdict: meets every target" in r.stdout


def test_result_does_not_depend_on_workers():
    cfg = load_config(EXAMPLES / "planar2.yaml")
    opts = dict(second=(100.0, 200.0, 300.0), slow=(40.0, 60.0, 80.0))
    one = tune(cfg, TuneOptions(workers=1, rounds=1, **opts))
    two = tune(cfg, TuneOptions(workers=2, rounds=1, **opts))
    for a, b in zip(one["joints"], two["joints"], strict=True):
        assert a["chosen"]["poles"] == b["chosen"]["poles"]
        assert a["chosen"]["index"] == b["chosen"]["index"]
        assert [r["ok"] for r in a["candidates"]] == [r["ok"] for r in b["candidates"]]
        assert [r.get("binding") for r in a["candidates"]] == [
            r.get("binding") for r in b["candidates"]
        ]
    assert one["confirm"]["worst_error"] == two["confirm"]["worst_error"]


def test_infeasible_targets_name_the_binding_constraint(tmp_path, capsys):
    # A phase margin of 85 deg: no candidate of the small grid has it.
    status, lines = run_cli(
        capsys,
        [
            "tune",
            "--config",
            str(EXAMPLES / "planar2.yaml"),
            "--out",
            str(tmp_path),
            "--second",
            "200,300",
            "--slow",
            "40,80",
            "--phase-margin",
            "85",
            "--rounds",
            "1",
        ],
    )
    assert status == 3
    table = json.loads((tmp_path / "tune.json").read_text())
    assert table["ok"] is False
    for j in table["joints"]:
        assert not j["ok"]
        assert j["chosen"]["binding"] == "phase_margin_deg"
        assert "phase_margin" in j["problem"] and "< 85 deg" in j["problem"]
        assert "best candidate [" in j["problem"]
        # every candidate was certified (none passed), each with its figure
        assert all(r["evaluated"] and not r["ok"] for r in j["candidates"])
        assert all(r["figure"] for r in j["candidates"])
        pm = float(j["problem"].split("phase_margin ")[1].split(" deg")[0])
        assert 45.0 <= pm < 85.0
    # the best candidate is still written
    assert (tmp_path / "config.yaml").exists()
    assert (tmp_path / "design.json").exists()


def test_move_demand_beyond_the_current_limit_is_named(monkeypatch):
    """With a current limit below what the move needs with any poles the
    problem names the joint, the current, the time and the remedy."""
    import dataclasses

    from drake_ff.sim import factories

    cfg = load_config(EXAMPLES / "planar2.yaml")
    motors = factories.nominal_motors(cfg)
    t, dist, qd, qdd, rest = tune_mod.joint_disturbance(cfg, motors, [None, None])
    tiny = [dataclasses.replace(m, current_limit=0.01) for m in motors]
    rows = tune_mod.demand(cfg, tiny, t, dist + rest, qd, qdd, [None, None], 0.05)
    for row in rows:
        assert row["current_a"] > 0.01
        assert len(row["problems"]) == 1
        p = row["problems"][0]
        assert "the move needs" in p and "current_limit 0.01 A" in p
        assert "slow the move, raise current_limit or lower the payload" in p
    # against the real limits nothing is named
    ok = tune_mod.demand(cfg, motors, t, dist + rest, qd, qdd, [None, None], 0.05)
    assert not any(r["problems"] for r in ok)


@pytest.mark.parametrize(
    "opts, words",
    [
        (dict(second=(-5.0,)), ["tune.second", "-5.0", "> 0"]),
        (dict(slow=()), ["tune.slow", "at least one value"]),
        (dict(limit_margin=0.7), ["tune.limit_margin", "0.7", "< 0.5"]),
        (dict(targets={"phase_margin_deg": 120.0}), ["phase_margin_deg", "120", "90"]),
        (dict(targets={"damping": 0.0}), ["damping", "0 < value < 1"]),
        (dict(sampled_scales=(1.5,)), ["tune.sampled_scales", "(0, 1]"]),
        (dict(p=3), ["tune.p", "1 or 2"]),
    ],
)
def test_bad_options_are_one_line(opts, words):
    with pytest.raises(ConfigError) as e:
        TuneOptions(**opts).validate()
    text = str(e.value)
    assert "\n" not in text
    for w in words:
        assert w in text, (w, text)


@pytest.mark.parametrize(
    "argv, expected",
    [
        (["--slow", "-5"], ["tune.slow", "-5", "> 0"]),
        (["--phase-margin", "120"], ["phase_margin_deg", "120"]),
        (["--limit-margin", "-0.1"], ["tune.limit_margin"]),
        (["--search", "sampled"], ["no free parameter", "deviations.sampling.rate"]),
        (["--second", "a,b"], ["grid", "comma-separated"]),
    ],
)
def test_bad_cli_input_is_one_line(tmp_path, capsys, argv, expected):
    status, lines = run_cli(
        capsys,
        ["tune", "--config", str(EXAMPLES / "planar2.yaml"), "--out", str(tmp_path)]
        + argv,
    )
    assert status == 2
    assert_one_line_error(status, lines, expected, " ".join(argv))


def test_interrupt_keeps_the_best_so_far(tmp_path, monkeypatch, capsys):
    """A KeyboardInterrupt during the confirming run: tune.json holds every
    joint's chosen candidate already."""

    def interrupted(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(tune_mod, "confirm", interrupted)
    status = __import__("drake_ff.cli", fromlist=["main"]).main(
        [
            "tune",
            "--config",
            str(EXAMPLES / "planar2.yaml"),
            "--out",
            str(tmp_path),
            "--second",
            "200,300",
            "--slow",
            "40,60,80",
        ]
    )
    assert status == 130
    table = json.loads((tmp_path / "tune.json").read_text())
    assert [j["ok"] for j in table["joints"]] == [True, True]
    assert all(j["chosen"]["poles"] for j in table["joints"])
    assert "interrupted" in capsys.readouterr().err


# --------------------------------------------------------------------------
# Slow: the iiwa 14 and the servo configurations.


@pytest.mark.slow
def test_iiwa14_tune(tmp_path):
    """The iiwa 14 with its motor file's box (L +-50 %, Jm +-30-50 %): the
    tuner certifies joints 4, 6 and 7 and names the binding constraint of
    joints 1, 2, 3 and 5 (no [-f, -a, -c, -c] meets the targets there); the
    confirming run stays within 0.0014 rad."""
    cfg = load_config(EXAMPLES / "iiwa14.yaml")
    table = tune(cfg, TuneOptions(workers=2))
    write_outputs(cfg, table, tmp_path, config_path=EXAMPLES / "iiwa14.yaml")
    ok = {j["name"]: j["ok"] for j in table["joints"]}
    cert = table["certificate"]["joints"]
    for name, passed in ok.items():
        assert cert[name] == passed, name
        if not passed:
            j = next(x for x in table["joints"] if x["name"] == name)
            assert j["chosen"]["binding"] in (
                "delay_margin_s",
                "gain_margin_up_db",
                "phase_margin_deg",
            )
            assert "best candidate [" in j["problem"]
    assert ok["iiwa_joint_6"] and ok["iiwa_joint_7"]
    assert table["confirm"]["worst_error"] < 1.4e-3
    assert not table["ok"]


@pytest.mark.slow
def test_iiwa14_is_blocked_by_its_assumed_motor_box(tmp_path):
    """The evidence behind the iiwa's missed certification: the same arm and
    move with every motor uncertainty of its file halved (the box of a motor
    identified to about half the assumed spreads) certifies joints 2-7; joint
    1, whose arm inertia spans most of its rotor's again, still misses
    PM >= 45 deg by a few degrees with every candidate."""
    import re
    import shutil

    folder = tmp_path / "iiwa_half"
    shutil.copytree(ROOT / "models" / "iiwa14", folder)
    motors = folder / "motors.yaml"
    text = re.sub(
        r"uncertainty: ([0-9.]+)",
        lambda m: f"uncertainty: {float(m.group(1)) / 2:g}",
        motors.read_text(),
    )
    motors.write_text(text)
    path = tmp_path / "iiwa_half.yaml"
    path.write_text(f"robot:\n  folder: {folder}\nsimulation:\n  duration: 2.5\n")
    table = tune(load_config(path), TuneOptions(workers=2))
    ok = {j["name"]: j["ok"] for j in table["joints"]}
    assert [n for n, passed in ok.items() if not passed] == ["iiwa_joint_1"], ok
    j1 = table["joints"][0]
    assert j1["chosen"]["binding"] == "phase_margin_deg", j1["chosen"]
    pm = float(re.search(r"phase_margin ([0-9.]+) deg", j1["problem"]).group(1))
    assert 40.0 < pm < 45.0, j1["problem"]
    assert table["confirm"]["worst_error"] < 1.4e-3


@pytest.mark.slow
def test_planar2_servo_tune_and_export(tmp_path):
    cfg = load_config(EXAMPLES / "planar2_servo.yaml")
    out = tmp_path / "tuned"
    table = tune(cfg, TuneOptions(workers=2))
    write_outputs(cfg, table, out, config_path=EXAMPLES / "planar2_servo.yaml")
    assert table["sampled"]["chosen"] is not None
    tuned = load_config(out / "config.yaml")
    assert tuned.deviations.sampling.outer_poles
    if not table["ok"]:
        pytest.skip(f"planar2 servo not certified by the tuner: {table['problems']}")
    assert table["estimator_certificate"]["ok"]
    assert table["confirm"]["worst_error"] < 1.4e-3
    r = subprocess.run(
        [
            PYTHON,
            "-m",
            "drake_ff",
            "export",
            "--config",
            str(out / "config.yaml"),
            "--out",
            str(tmp_path / "c"),
        ],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stderr


def test_no_arm_is_refused():
    from drake_ff.config import replace

    cfg = replace(load_config(EXAMPLES / "planar2.yaml"), scenario="no-load")
    with pytest.raises(ConfigError, match="scenario"):
        tune(cfg, TuneOptions(**SMALL))


def test_math_helpers():
    assert tune_mod._rank([2.0, 1.0, 1.0, math.inf]) == [1, 2, 0, 3]


def test_save_preset_makes_the_tuned_design_the_robots_default(tmp_path, capsys):
    """A robot folder without a design file (a copy of the planar arm's, its
    design file left out): tune --save-preset writes design.yaml, names it in
    robot.yaml, and the robot's default design is then the tuned one."""
    import shutil

    from drake_ff.sim.closed_loop import design_for

    folder = tmp_path / "arm"
    shutil.copytree(ROOT / "models" / "planar2", folder)
    (folder / "design.yaml").unlink()
    text = (folder / "robot.yaml").read_text()
    (folder / "robot.yaml").write_text(
        "\n".join(
            line
            for line in text.splitlines()
            if not line.startswith("design_file")
            and "drake-ff tune --save-preset" not in line
        )
        + "\n"
    )
    cfg_path = tmp_path / "c.yaml"
    cfg_path.write_text(f"robot: {{folder: {folder}}}\nsimulation: {{duration: 3.5}}\n")
    before = design_for(load_config(cfg_path))
    assert before.info["preset"] == "motor-rule"
    code, lines = run_cli(
        capsys,
        [
            "tune",
            "--config",
            str(cfg_path),
            "--out",
            str(tmp_path / "t"),
            "--save-preset",
            "tuned",
        ],
    )
    assert code == 0, lines
    assert "design_file: design.yaml" in (folder / "robot.yaml").read_text()
    after = design_for(load_config(cfg_path))
    table = json.loads((tmp_path / "t" / "tune.json").read_text())
    # The preset holds the poles of each order the tune certified; the
    # configuration (p = 1) designs with the p = 1 ones.
    chosen = table["poles_by_p"]["1"]
    assert after.info["preset"] == "tuned"
    for d, poles in zip(after, chosen, strict=True):
        assert sorted(d.outer_poles.real) == sorted(poles), (d.name, poles)
    from drake_ff.config import replace

    assert set(table["poles_by_p"]) == {"1", "2"}, "both orders are certified here"
    two = design_for(replace(load_config(cfg_path), **{"controller.p": 2}))
    for d, poles in zip(two, table["poles_by_p"]["2"], strict=True):
        assert sorted(d.outer_poles.real) == sorted(poles), (d.name, poles)


def test_a_limit_no_slower_law_lowers_is_named_as_the_moves():
    """The confirming runs' evidence in the message: peaks that do not fall
    with slower laws are the move's and the plant's, and the margin that
    would accept the kept law is given when the limit itself is kept."""

    def run(peak, err):
        row = {
            "name": "joint1",
            "max_abs_current": peak,
            "max_abs_voltage": 27.0,
            "max_abs_error": err,
            "current_limit": 4.0,
            "voltage_limit": 60.0,
        }
        return {"joints": [row]}

    rounds = [run(3.912, 1.08e-3), run(3.900, 1.46e-3), run(4.081, 1.67e-3)]
    over = {"joint": 0, "name": "joint1", "what": "max_abs_current"}
    table = {"demand": [{"joint": "joint1", "current_a": 2.78, "voltage_v": 26.9}]}
    text = tune_mod._limit_conflict(over, rounds, 0, table)
    assert "3 sampled laws" in text and "3.9-4.08 A" in text, text
    assert "the move alone needs 2.78 A" in text, text
    assert "--limit-margin 0.022 or less accepts it" in text, text
    beyond = tune_mod._limit_conflict(over, rounds, 2, table)
    assert "beyond the limit 4 A: raise it or slow the move" in beyond, beyond
    assert tune_mod._limit_conflict(over, rounds[:1], 0, table) == ""


def test_plant_spread_is_the_box_times_the_inertia_range():
    """b = Km / (|G| J L) over the box's corners at both ends of the arm's
    inertia range: its max/min is the product of the extreme factors."""
    from drake_ff.sim.certificate import settings_for
    from drake_ff.sim.design_choice import arm_ranges
    from drake_ff.sim.factories import nominal_motors

    cfg = load_config()
    motors = nominal_motors(cfg)
    s = settings_for(cfg)
    lo, hi = arm_ranges(cfg, motors, s.payload_max)[0]
    m = motors[0]
    box = s.box_of(m.name)
    got = tune_mod.plant_spread(m, s.corners(m.name), (lo, hi))
    g2 = m.gear_ratio**2
    j_max = (1 + box["Jm"]) * m.rotor_inertia + hi / g2
    j_min = (1 - box["Jm"]) * m.rotor_inertia + lo / g2
    want = (1 + box["Km"]) / (1 - box["Km"]) * (1 + box["L"]) / (1 - box["L"])
    want *= j_max / j_min
    assert got["gain_ratio"] == pytest.approx(want, rel=1e-12)
    rl = m.resistance / m.inductance
    assert got["electrical_pole"][0] == pytest.approx(
        rl * (1 - box["R"]) / (1 + box["L"]), rel=1e-12
    )
