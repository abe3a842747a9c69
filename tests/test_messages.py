"""What the command line says when the input is wrong, and how quietly.

The divergence guard must name the best-evidenced cause first (a trajectory
typed in degrees, a resistance in milliohm: the pre-run check knows the
demand), the limit warnings come one line per joint, a period typed in
milliseconds warns, and ``-q`` leaves only errors.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
import yaml

from drake_ff.cli import main
from drake_ff.config import load_config
from drake_ff.robots import load_motors, model_file
from drake_ff.sim.limits import demanded_motor_signals

MOTOR_FILE = "motors.yaml"

#: Short runs: every case below is decided in the first milliseconds.
DURATION = 0.3


def write_config(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "cfg.yaml"
    path.write_text(text + f"simulation:\n  duration: {DURATION}\n")
    return path


def run_cli(capsys, argv):
    status = main(argv)
    captured = capsys.readouterr()
    return status, [line for line in captured.err.splitlines() if line.strip()]


def guard_line(lines):
    errors = [line for line in lines if line.startswith("error:")]
    assert len(errors) == 1, f"one error line expected: {lines}"
    return errors[0]


def test_amplitudes_in_degrees_name_the_trajectory_first(tmp_path, capsys):
    cfg = write_config(tmp_path, "trajectory:\n  amplitude: [30, 30, 30, 30, 30, 30]\n")
    status, lines = run_cli(
        capsys, ["simulate", "--config", str(cfg), "--out", str(tmp_path / "o")]
    )
    assert status == 2, lines
    warnings = [line for line in lines if line.startswith("warning:")]
    assert len(warnings) == 6, f"one warning line per joint, got {len(warnings)}"
    assert [w.split(":")[1].strip() for w in warnings] == [
        f"joint{j}" for j in range(1, 7)
    ], "warnings in the joints' order"
    error = guard_line(lines)
    cause = error.split("likely cause: ", 1)[1]
    assert cause.startswith("the desired trajectory demands"), cause
    assert cause.index("x its limit") < cause.index("less likely"), cause
    # The number named is the largest demand of the pre-run estimate.
    motors = load_motors()
    _, v, i = demanded_motor_signals(load_config(cfg), motors)
    ratios = np.concatenate(
        [
            np.max(np.abs(v), axis=0) / motors.column("voltage_limit"),
            np.max(np.abs(i), axis=0) / motors.column("current_limit"),
        ]
    )
    named = float(re.search(r"([\d.]+)x its limit", cause).group(1))
    assert named == pytest.approx(ratios.max(), rel=5e-3), (named, ratios.max())


def test_resistance_in_milliohm_names_the_voltage_demand(tmp_path, capsys):
    data = yaml.safe_load(model_file(MOTOR_FILE).read_text())
    for m in data["joints"][:2]:
        m["resistance"] = 1000 * m["resistance"]
    motor_file = tmp_path / "motors_mohm.yaml"
    motor_file.write_text(yaml.safe_dump(data))
    cfg = write_config(tmp_path, f"motor_file: {motor_file}\n")
    status, lines = run_cli(
        capsys, ["simulate", "--config", str(cfg), "--out", str(tmp_path / "o")]
    )
    assert status == 2, lines
    cause = guard_line(lines).split("likely cause: ", 1)[1]
    match = re.match(
        r"the desired trajectory demands .*?: (joint\d) needs voltage ([\d.]+) V, "
        r"([\d.]+)x its limit 60 V",
        cause,
    )
    assert match, f"the voltage demand must come first: {cause}"
    motors = load_motors(motor_file)
    _, v, _ = demanded_motor_signals(load_config(cfg), motors)
    j = int(match.group(1)[-1]) - 1
    assert float(match.group(2)) == pytest.approx(np.max(np.abs(v[:, j])), rel=1e-3)
    assert float(match.group(3)) > 30, "1000x R needs tens of times 60 V"


def test_period_typed_in_milliseconds_warns(tmp_path, capsys):
    cfg = write_config(
        tmp_path, "trajectory:\n  period: [1000, 1000, 1000, 1000, 1000, 1000]\n"
    )
    status, lines = run_cli(
        capsys, ["simulate", "--config", str(cfg), "--out", str(tmp_path / "o")]
    )
    assert status == 0, lines
    slow = [line for line in lines if "trajectory.period" in line]
    assert len(slow) == 1, f"one line for the six equal periods: {lines}"
    assert "3.33e+03x the run's duration" in slow[0], slow[0]
    assert "would be 1 s" in slow[0], slow[0]


def test_default_run_has_no_unit_warning():
    from drake_ff.sim.limits import input_warnings

    assert input_warnings(load_config()) == []


def test_limit_warning_says_outside_and_quiet_hides_it(tmp_path, capsys):
    out = tmp_path / "o"
    # The default 2 s run: joint 3 reaches 1 rad at t = 1 s.
    status, lines = run_cli(capsys, ["simulate", "--out", str(out)])
    assert status == 0
    joint3 = [line for line in lines if line.startswith("warning: joint3")]
    assert len(joint3) == 1, lines
    assert "outside the joint limits [-3.927, 0.7854] rad" in joint3[0], joint3[0]
    assert "allowed" not in joint3[0], joint3[0]
    status, lines = run_cli(capsys, ["-q", "simulate", "--out", str(out)])
    assert status == 0 and lines == [], f"-q must print only errors: {lines}"
    bad = write_config(tmp_path, "trajectory:\n  amplitude: [30, 30, 30, 30, 30, 30]\n")
    status, lines = run_cli(
        capsys, ["-q", "simulate", "--config", str(bad), "--out", str(out)]
    )
    assert status == 2 and len(lines) == 1, f"-q keeps the error alone: {lines}"
    assert lines[0].startswith("error: divergence guard"), lines[0]


@pytest.mark.parametrize(
    "text, field",
    [
        ("trajectory: !MinimumJerk\n  move_time: 1000\n", "trajectory.move_time"),
        (
            "trajectory: !Waypoints\n  times: [0, 1000]\n"
            "  positions: [[0, 0, 0, 0, 0, 0], [0.3, 0.3, 0.3, 0.3, 0.3, 0.3]]\n",
            "trajectory.times[1]",
        ),
    ],
    ids=["minimum-jerk", "waypoints"],
)
def test_other_trajectory_times_in_milliseconds_warn(tmp_path, text, field):
    from drake_ff.sim.limits import input_warnings

    (line,) = input_warnings(load_config(write_config(tmp_path, text)))
    assert line.startswith(f"{field} = 1000 s is 3.33e+03x"), line
    sane = text.replace("1000", "1")
    assert input_warnings(load_config(write_config(tmp_path, sane))) == []


def test_waypoints_run_without_a_unit_warning(tmp_path, capsys):
    cfg = write_config(
        tmp_path,
        "trajectory: !Waypoints\n  times: [0, 1]\n"
        "  positions: [[0, 0, 0, 0, 0, 0], [0.3, 0.3, 0.3, 0.3, 0.3, 0.3]]\n",
    )
    status, lines = run_cli(
        capsys, ["simulate", "--config", str(cfg), "--out", str(tmp_path / "o")]
    )
    assert status == 0, lines
    assert not any("warning" in line for line in lines), lines


def test_designs_why_line_agrees_with_its_certificate_for_a_users_motor(
    tmp_path, capsys
):
    """The design file's reasons ("PM >= 52 deg") were measured on the robot's
    own motors: for a user's motor (joint 2: R x2, Km -30 %) the why line
    defers to the certificate, which measures this motor."""
    data = yaml.safe_load(model_file(MOTOR_FILE).read_text())
    j2 = data["joints"][1]
    j2["resistance"] *= 2.0
    j2["torque_constant"] *= 0.7
    j2["back_emf_constant"] = j2["torque_constant"]
    (tmp_path / "m.yaml").write_text(yaml.safe_dump(data))
    (tmp_path / "c.yaml").write_text("robot: {motor_file: m.yaml}\n")
    assert main(["design", "--config", str(tmp_path / "c.yaml")]) == 0
    out = capsys.readouterr().out
    block = out[out.index("\njoint2:") : out.index("\njoint3:")]
    why = next(line for line in block.splitlines() if "why:" in line)
    assert "PM >=" not in why and "see the certificate" in why, why
    pm = re.search(r"  joint2: .*?PM ([\d.]+) deg", out)
    assert pm and float(pm[1]) < 45.0, "the certificate measures the change"
    # Joint 1 keeps the robot's own motor: its reason stands.
    first = out[out.index("\njoint1:") : out.index("\njoint2:")]
    assert "PM >= 47 deg" in first, first
