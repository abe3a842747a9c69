"""Bad input everywhere a user can give it: one clear line, non-zero exit, no files.

Each case is a distinct bad input (a configuration file, a motor file, a
design file, a command-line option or a Python API call). For the command
line, the test checks that the exit status is non-zero, that stderr is one
line starting with ``error:`` that names the field, the value and what is
allowed (the expected substrings of each case), that no traceback is
printed, and that no results file is written. ``N_BAD_INPUTS`` counts them
(the README's reliability section quotes it).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from cli_checks import assert_one_line_error, run_cli

from drake_ff import design as dm
from drake_ff.config import config_from_data, load_config, replace
from drake_ff.errors import ConfigError, DesignError, DrakeFFError
from drake_ff.robots import model_file

MOTOR_FILE = "motors.yaml"

SIX = "[{0}, {0}, {0}, {0}, {0}, {0}]"
GOOD_OUTER = "[-200, -200, -200, -200]"


def _outer(first: str) -> str:
    """design.outer_poles YAML with joint 1's list replaced by ``first``."""
    rows = [first] + [GOOD_OUTER] * 5
    return "design:\n  outer_poles:\n" + "".join(f"    - {r}\n" for r in rows)


# (id, YAML text of the configuration file, substrings the message must hold).
CONFIG_CASES = [
    ("malformed-yaml", "simulation: {duration: 2\n", ["malformed YAML", "line 2"]),
    ("not-a-mapping", "- 1\n- 2\n", ["Config", "[1, 2]", "expected a mapping"]),
    (
        "unknown-key",
        "simulaton:\n  duration: 1\n",
        ["'simulaton'", "did you mean 'simulation'", "allowed keys"],
    ),
    (
        "unknown-nested-key",
        "simulation:\n  durration: 1\n",
        ["simulation", "'durration'", "allowed keys: duration"],
    ),
    (
        "wrong-type-duration",
        "simulation:\n  duration: fast\n",
        ["simulation.duration", "'fast'", "expected a number"],
    ),
    (
        "zero-duration",
        "simulation:\n  duration: 0\n",
        ["simulation.duration", "0.0", "> 0"],
    ),
    (
        "negative-duration",
        "simulation:\n  duration: -1.5\n",
        ["simulation.duration", "-1.5", "> 0"],
    ),
    (
        "zero-accuracy",
        "simulation:\n  accuracy: 0\n",
        ["simulation.accuracy", "0.0", "> 0"],
    ),
    (
        "negative-accuracy",
        "simulation:\n  accuracy: -1.0e-3\n",
        ["simulation.accuracy", "-0.001", "> 0"],
    ),
    (
        "nan-duration",
        "simulation:\n  duration: .nan\n",
        ["simulation.duration", "nan", "finite"],
    ),
    (
        "inf-max-step",
        "simulation:\n  max_step: .inf\n",
        ["simulation.max_step", "inf", "finite"],
    ),
    (
        "huge-integer",
        "simulation:\n  duration: 1" + "0" * 400 + "\n",
        ["simulation.duration", "too large", "finite"],
    ),
    (
        "zero-max-step",
        "simulation:\n  max_step: 0\n",
        ["simulation.max_step", "0.0", "> 0"],
    ),
    (
        "negative-log-period",
        "simulation:\n  log_period: -0.01\n",
        ["simulation.log_period", "-0.01", ">= 0"],
    ),
    (
        "unknown-integrator",
        "simulation:\n  integrator: rk99\n",
        ["simulation.integrator", "'rk99'", "allowed", "runge_kutta3"],
    ),
    (
        "misspelt-integrator",
        "simulation:\n  integrator: runge_kuta3\n",
        ["'runge_kuta3'", "did you mean 'runge_kutta3'", "allowed"],
    ),
    (
        "unknown-scenario",
        "scenario: moon\n",
        ["scenario", "'moon'", "allowed: paper, no-load"],
    ),
    (
        "unknown-initial-condition",
        "simulation:\n  initial_condition: warm\n",
        ["simulation.initial_condition", "'warm'", "allowed: held, cold"],
    ),
    (
        "short-amplitude",
        "trajectory:\n  amplitude: [0.5, 0.5, 0.5, 0.5, 0.5]\n",
        ["trajectory.amplitude", "5 entries", "allowed: 6"],
    ),
    (
        "string-amplitude",
        "trajectory:\n  amplitude: [a, 0.5, 0.5, 0.5, 0.5, 0.5]\n",
        ["trajectory.amplitude[0]", "'a'", "expected a number"],
    ),
    (
        "zero-period",
        "trajectory:\n  period: " + SIX.format(0) + "\n",
        ["trajectory.period", "0.0", "> 0"],
    ),
    ("p-three", "design:\n  p: 3\n", ["design.p", "3", "allowed: 1 or 2"]),
    ("p-boolean", "design:\n  p: true\n", ["design.p", "True", "whole number"]),
    (
        "rhp-pole",
        _outer("[5, -200, -200, -200]"),
        ["outer_poles", "[5]", "left half-plane", "allowed: real part < 0"],
    ),
    (
        "unpaired-complex-pole",
        _outer("[[-100, 50], -200, -200, -200]"),
        ["outer_poles", "-100+50j", "conjugate pairs"],
    ),
    (
        "wrong-pole-count",
        _outer("[-200, -200, -200]"),
        ["outer_poles", "3 poles given", "allowed: exactly 4"],
    ),
    (
        "pole-not-a-number",
        _outer("[fast, -200, -200, -200]"),
        ["design.outer_poles[0][0]", "'fast'", "allowed: a number or [re, im]"],
    ),
    (
        "pole-lists-per-joint",
        "design:\n  outer_poles:\n" + "    - [-200, -200, -200, -200]\n" * 5,
        ["design.outer_poles", "5 entries", "allowed: 6"],
    ),
    (
        "rhp-inner-pole",
        "design:\n  inner_poles:\n" + "    - [-50, -60, 0.0]\n" * 6,
        ["inner_poles", "[0]", "allowed: real part < 0"],
    ),
    (
        "uncontrollable-design",
        "design:\n  inner_poles:\n" + "    - [-1.0e-9, -1.0e+4, -1.1e+4]\n" * 6,
        ["joint1", "not controllable", "b k0 = ", "no pole at 0"],
    ),
    (
        "b-wrong-length",
        "design:\n  b: [[0.0], [0.0]]\n",
        ["design.b", "2 entries", "allowed: 6"],
    ),
    (
        "b-not-numbers",
        "design:\n  b: " + SIX.format("[x]") + "\n",
        ["b_coeffs", "['x']", "allowed: 1 finite number"],
    ),
    (
        "missing-motor-file",
        "motor_file: /nonexistent/motors.yaml\n",
        ["motor_file", "/nonexistent/motors.yaml", "does not exist", "allowed"],
    ),
]

# (id, field, value) changes of the shipped motor file, the message's substrings.
MOTOR_CASES = [
    (
        "zero-inductance",
        "inductance",
        0.0,
        ["inductance", "0.0", "allowed: a number > 0"],
    ),
    ("negative-resistance", "resistance", -1.6, ["resistance", "-1.6", "> 0"]),
    ("zero-inertia", "rotor_inertia", 0.0, ["rotor_inertia", "0.0", "> 0"]),
    (
        "negative-torque-constant",
        "torque_constant",
        -0.228,
        ["torque_constant", "-0.228", "> 0"],
    ),
    ("zero-gear-ratio", "gear_ratio", 0.0, ["gear_ratio", "0.0", "> 0"]),
    (
        "negative-gear-ratio",
        "gear_ratio",
        -62.6111,
        ["gear_ratio", "-62.6111", "magnitude |G|", "motor_direction"],
    ),
    (
        "kb-differs-from-km",
        "back_emf_constant",
        0.3,
        ["back_emf_constant = 0.3", "torque_constant = 0.228", "Kb = Km"],
    ),
    ("nan-resistance", "resistance", float("nan"), ["resistance", "nan", "finite"]),
    (
        "inf-voltage-limit",
        "voltage_limit",
        float("inf"),
        ["voltage_limit", "inf", "finite"],
    ),
    (
        "string-inductance",
        "inductance",
        "4 mH",
        ["inductance", "'4 mH'", "expected a number"],
    ),
    (
        "negative-viscous-friction",
        "viscous_friction",
        -1e-3,
        ["viscous_friction", "-0.001", ">= 0"],
    ),
    ("motor-direction-zero", "motor_direction", 0, ["motor_direction", "0", "1 or -1"]),
    (
        "unknown-motor-key",
        "resistence",
        1.6,
        ["'resistence'", "did you mean 'resistance'"],
    ),
]


def _motor_data():
    return yaml.safe_load(model_file(MOTOR_FILE).read_text())


def _assert_nothing_written(out: Path, what: str):
    written = [p.name for p in out.rglob("*")] if out.exists() else []
    for name in ("results.npz", "results_partial.npz", "summary.json"):
        assert name not in written, f"{what}: {name} written for bad input ({written})"


@pytest.mark.parametrize("case", CONFIG_CASES, ids=[c[0] for c in CONFIG_CASES])
def test_bad_config_file(case, tmp_path, capsys):
    name, text, expected = case
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    out = tmp_path / "out"
    status, lines = run_cli(
        capsys, ["simulate", "--config", str(path), "--out", str(out)]
    )
    assert_one_line_error(status, lines, expected, name)
    _assert_nothing_written(out, name)


@pytest.mark.parametrize("case", MOTOR_CASES, ids=[c[0] for c in MOTOR_CASES])
def test_bad_motor_file(case, tmp_path, capsys):
    name, key, value, expected = case
    data = _motor_data()
    data["joints"][0][key] = value
    motor_path = tmp_path / "motors.yaml"
    motor_path.write_text(yaml.safe_dump(data))
    cfg = tmp_path / "cfg.yaml"
    cfg.write_text(f"motor_file: {motor_path}\n")
    out = tmp_path / "out"
    status, lines = run_cli(
        capsys, ["simulate", "--config", str(cfg), "--out", str(out)]
    )
    assert_one_line_error(status, lines, ["joint1", *expected], name)
    _assert_nothing_written(out, name)


def _motor_file_variant(tmp_path, kind) -> Path:
    path = tmp_path / "motors.yaml"
    if kind == "five-joints":
        data = _motor_data()
        data["joints"] = data["joints"][:5]
        path.write_text(yaml.safe_dump(data))
    elif kind == "malformed":
        path.write_text("joints:\n  - name: joint1\n    resistance: [1.6\n")
    elif kind == "folder":
        path.mkdir()
    elif kind == "not-utf8":
        path.write_bytes(b"joints: \xff\xfe\x00\x81\n")
    return path


def test_motors_are_matched_to_the_model_by_name(tmp_path):
    """A motor file in another order loads in the model's joint order."""
    from drake_ff.robots import get_robot

    data = _motor_data()
    data["joints"][0], data["joints"][1] = data["joints"][1], data["joints"][0]
    path = tmp_path / "motors.yaml"
    path.write_text(yaml.safe_dump(data))
    motors = get_robot("puma560").load_motors(path)
    assert motors.names == [f"joint{k}" for k in range(1, 7)], motors.names
    assert motors[0].gear_ratio == 62.6111, "joint1's own motor, moved to first"


MOTOR_FILE_CASES = [
    ("five-joints", ["do not match", "missing joint6", "allowed: one motor per"]),
    ("malformed", ["motor_file", "malformed YAML", "line"]),
    ("folder", ["motor_file", "is a folder", "allowed"]),
    ("not-utf8", ["motor_file", "cannot be read", "allowed"]),
]


@pytest.mark.parametrize("case", MOTOR_FILE_CASES, ids=[c[0] for c in MOTOR_FILE_CASES])
def test_bad_motor_file_as_a_whole(case, tmp_path, capsys):
    kind, expected = case
    motor_path = _motor_file_variant(tmp_path, kind)
    cfg = tmp_path / "cfg.yaml"
    cfg.write_text(f"motor_file: {motor_path}\n")
    out = tmp_path / "out"
    status, lines = run_cli(
        capsys, ["simulate", "--config", str(cfg), "--out", str(out)]
    )
    assert_one_line_error(status, lines, expected, kind)
    _assert_nothing_written(out, kind)


def _design_file(tmp_path, kind) -> Path:
    path = tmp_path / "design.json"
    if kind == "missing":
        return tmp_path / "no_such_design.json"
    if kind == "malformed-json":
        path.write_text('{"joints": [')
        return path
    data = dm.design_all(load_config_motors()).to_json()
    if kind == "five-joints":
        data["joints"] = data["joints"][:5]
    elif kind == "gains-miss-poles":
        data["joints"][0]["K"][0] *= 2.0
    elif kind == "missing-field":
        del data["joints"][2]["mu"]
    path.write_text(json.dumps(data))
    return path


def load_config_motors():
    from drake_ff.robots import load_motors

    return load_motors()


DESIGN_FILE_CASES = [
    ("missing", ["design file", "no_such_design.json", "does not exist"]),
    ("malformed-json", ["design file", "cannot be read as JSON"]),
    ("five-joints", ["design file", "5 joints", "allowed: 6"]),
    (
        "gains-miss-poles",
        ["joints[0]", "miss the file's outer_poles", "allowed: <= 1e-6"],
    ),
    ("missing-field", ["joints[2]", "missing or malformed field", "'mu'"]),
]


@pytest.mark.parametrize(
    "case", DESIGN_FILE_CASES, ids=[c[0] for c in DESIGN_FILE_CASES]
)
def test_bad_design_file(case, tmp_path, capsys):
    kind, expected = case
    path = _design_file(tmp_path, kind)
    out = tmp_path / "out"
    status, lines = run_cli(
        capsys, ["simulate", "--design", str(path), "--out", str(out)]
    )
    assert_one_line_error(status, lines, expected, kind)
    _assert_nothing_written(out, kind)


def _option_cases(tmp_path):
    a_file = tmp_path / "a_file"
    a_file.write_text("not a folder")
    return [
        (
            "unknown-command",
            ["frobnicate"],
            ["invalid choice: 'frobnicate'", "choose from"],
        ),
        (
            "unknown-option",
            ["simulate", "--out", str(tmp_path / "o"), "--frobnicate"],
            ["unrecognized arguments", "--frobnicate"],
        ),
        ("missing-out", ["simulate"], ["simulate", "required", "--out"]),
        (
            "bad-scenario-option",
            ["simulate", "--scenario", "moon", "--out", str(tmp_path / "o")],
            ["--scenario", "'moon'", "choose from"],
        ),
        (
            "missing-config",
            [
                "simulate",
                "--config",
                str(tmp_path / "nope.yaml"),
                "--out",
                str(tmp_path / "o"),
            ],
            ["nope.yaml", "does not exist"],
        ),
        (
            "out-is-a-file",
            ["simulate", "--out", str(a_file)],
            ["output path", str(a_file), "not a folder", "allowed: a new or existing"],
        ),
        (
            "summary-missing-motor-file",
            ["summary", "--motor-file", str(tmp_path / "nope.yaml")],
            ["nope.yaml", "does not exist"],
        ),
        (
            "design-bad-config",
            ["design", "--config", str(tmp_path / "nope.yaml")],
            ["nope.yaml"],
        ),
        ("paper-missing-out", ["paper"], ["paper", "required", "--out"]),
    ]


OPTION_IDS = [
    "unknown-command",
    "unknown-option",
    "missing-out",
    "bad-scenario-option",
    "missing-config",
    "out-is-a-file",
    "summary-missing-motor-file",
    "design-bad-config",
    "paper-missing-out",
]


@pytest.mark.parametrize("which", OPTION_IDS)
def test_bad_command_line_option(which, tmp_path, capsys):
    cases = {c[0]: c for c in _option_cases(tmp_path)}
    name, argv, expected = cases[which]
    status, lines = run_cli(capsys, argv)
    assert_one_line_error(status, lines, expected, name)
    _assert_nothing_written(tmp_path / "o", name)


def _api_cases():
    from drake_ff.robots import load_motors, make_plant
    from drake_ff.sim.guard import DivergenceGuard
    from drake_ff.sim.limits import LimitViolation, report

    motors = load_motors()
    m = motors[0]
    cfg = load_config()
    violation = LimitViolation(
        "joint3", "angle", 1.0, 1.0, -3.9, 0.785, "limits", "trajectory"
    )
    return {
        "design-p-three": (
            lambda: dm.design_joint(m, outer_poles=[-1] * 4, inner_poles=[-1] * 3, p=3),
            DesignError,
            ["joint1", "p = 3", "allowed: 1 or 2"],
        ),
        "check-poles-rhp": (
            lambda: dm.check_poles([-1, -2, 3], 3, "inner_poles"),
            DesignError,
            ["inner_poles", "[3]", "allowed: real part < 0"],
        ),
        "check-poles-nan": (
            lambda: dm.check_poles([-1, -2, float("nan")], 3, "inner_poles"),
            DesignError,
            ["inner_poles", "nan", "not all finite"],
        ),
        "design-all-joint-count": (
            lambda: dm.design_all(motors, outer_poles=[[-200] * 4] * 3),
            DesignError,
            ["outer_poles", "3 joint entries", "allowed: exactly 6"],
        ),
        "design-b-length": (
            lambda: dm.design_joint(
                m, outer_poles=[-200] * 4, inner_poles=[-50] * 3, b_coeffs=[0, 0]
            ),
            DesignError,
            ["b_coeffs", "[0, 0]", "allowed: 1 finite number"],
        ),
        "plant-kind": (
            lambda: make_plant(motors, kind="humanoid"),
            ConfigError,
            ["kind", "'humanoid'", "allowed: actuated, rotors_only, bare"],
        ),
        "negative-payload": (
            lambda: make_plant(motors, payload_mass=-1.0),
            ConfigError,
            ["payload_mass", "-1.0", ">= 0"],
        ),
        "replace-negative-duration": (
            lambda: replace(cfg, **{"simulation.duration": -1.0}),
            ConfigError,
            ["simulation.duration", "-1.0", "> 0"],
        ),
        "replace-unknown-section": (
            lambda: replace(cfg, **{"simulaton.duration": 1.0}),
            ConfigError,
            ["simulaton", "did you mean 'simulation'", "allowed"],
        ),
        "section-not-a-mapping": (
            lambda: config_from_data({"simulation": 5}),
            ConfigError,
            ["simulation", "5", "expected a mapping"],
        ),
        "guard-factor": (
            lambda: DivergenceGuard(None, factor=0.0),
            ConfigError,
            ["factor", "0.0", "allowed: a finite number > 0"],
        ),
        "strict-limits": (
            lambda: report([violation], strict=True),
            ConfigError,
            [
                "strict",
                "joint3",
                "angle 1 rad",
                "outside the joint limits [-3.9, 0.785] rad",
            ],
        ),
    }


API_IDS = [
    "design-p-three",
    "check-poles-rhp",
    "check-poles-nan",
    "design-all-joint-count",
    "design-b-length",
    "plant-kind",
    "negative-payload",
    "replace-negative-duration",
    "replace-unknown-section",
    "section-not-a-mapping",
    "guard-factor",
    "strict-limits",
]


@pytest.mark.parametrize("which", API_IDS)
def test_bad_python_api_call(which):
    call, error, expected = _api_cases()[which]
    with pytest.raises(error) as info:
        call()
    message = str(info.value)
    assert "\n" not in message, f"{which}: message is not one line: {message!r}"
    for s in expected:
        assert s in message, f"{which}: {s!r} missing from {message!r}"


def test_strict_refuses_the_paper_trajectory(tmp_path, capsys):
    """The default trajectory takes joint 3 to 1 rad > 0.785: --strict refuses."""
    out = tmp_path / "out"
    status, lines = run_cli(capsys, ["simulate", "--strict", "--out", str(out)])
    assert_one_line_error(
        status, lines, ["--strict", "joint3", "angle 1 rad", "0.7854"], "strict"
    )
    _assert_nothing_written(out, "strict")


SUBPROCESS_CASES = [
    ("malformed-yaml", "config", "simulation: [1\n", ["malformed YAML"]),
    (
        "zero-duration",
        "config",
        "simulation:\n  duration: 0\n",
        ["simulation.duration"],
    ),
    ("unknown-scenario", "config", "scenario: moon\n", ["'moon'", "allowed"]),
    ("unknown-option", "argv", None, ["unrecognized arguments"]),
]


@pytest.mark.parametrize("case", SUBPROCESS_CASES, ids=[c[0] for c in SUBPROCESS_CASES])
def test_bad_input_in_a_real_process(case, tmp_path):
    """The console entry point: exit 2, one line, no traceback, no files."""
    name, kind, text, expected = case
    out = tmp_path / "out"
    argv = [sys.executable, "-m", "drake_ff", "simulate", "--out", str(out)]
    if kind == "config":
        path = tmp_path / "bad.yaml"
        path.write_text(text)
        argv += ["--config", str(path)]
    else:
        argv += ["--no-such-option"]
    env = dict(os.environ, PYTHONWARNINGS="ignore")
    proc = subprocess.run(argv, capture_output=True, text=True, timeout=120, env=env)
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert proc.returncode == 2, (
        f"{name}: exit {proc.returncode}, stderr {proc.stderr!r}"
    )
    assert_one_line_error(proc.returncode, lines, expected, name)
    _assert_nothing_written(out, name)


#: Distinct bad inputs tried by this module (quoted in the README).
N_BAD_INPUTS = (
    len(CONFIG_CASES)
    + len(MOTOR_CASES)
    + len(MOTOR_FILE_CASES)
    + len(DESIGN_FILE_CASES)
    + len(OPTION_IDS)
    + len(API_IDS)
    + 1  # --strict on the paper trajectory
)


def test_bad_input_count():
    assert N_BAD_INPUTS >= 30, f"only {N_BAD_INPUTS} distinct bad inputs"
    ids = [c[0] for c in CONFIG_CASES] + [c[0] for c in MOTOR_CASES]
    assert len(set(ids)) == len(ids), "case ids must be distinct"


def test_every_project_error_is_a_drakefferror():
    """The CLI's one-line handling relies on this hierarchy."""
    for cls in (ConfigError, DesignError):
        assert issubclass(cls, DrakeFFError), f"{cls.__name__} is no DrakeFFError"


# --- Unstable designs: the divergence guard ---------------------------------


# --- Trajectories beyond the robot's limits ------------------------------------
