"""Scenarios compose: ``--scenario NAME`` is the base a configuration file
overrides field by field. Every leaf field of the specification, set in a user
file, survives every scenario (or the combination is refused naming the key);
a scenario never resets what the file sets."""

from __future__ import annotations

import pytest
import yaml

from drake_ff.cli import main
from drake_ff.commands._common import scenario_base
from drake_ff.config import LoopSpec, config_to_data, load_config
from drake_ff.errors import ConfigError

SCENARIOS = (None, "paper", "no-load", "realistic")

#: A valid value other than the default for each leaf (dotted path), where
#: the rule of :func:`_other` does not give one.
VALUES = {
    "robot.name": "puma560",
    "robot.plant": "rotors_only",
    "trajectory.amplitude": [0.4] * 6,
    "trajectory.period": [1.2] * 6,
    "controller.p": 2,
    "controller.outer_poles": [[-400, -400, -60, -60]] * 6,
    "controller.inner_poles": [[-20, -25, -30]] * 6,
    "controller.b": [[0.0]] * 6,
    "controller.preset": "paper-rotor-only",
    "controller.inertia": "rotor",
    "deviations.mismatch.mass_scale": 1.1,
    "deviations.friction.shape": "ramp",
    "deviations.sampling.rate": 500.0,
    "deviations.sampling.delay": 1,
    "deviations.sampling.method": "discrete",
    "deviations.sampling.outer_poles": {"joint1": [-200.0, -200.0, -25.0, -25.0]},
    "deviations.sensing.acceleration_source": "filtered_derivative",
    "deviations.sensing.estimator": "model",
    "simulation.integrator": "runge_kutta3",
    "simulation.initial_condition": "cold",
    "simulation.initial_offset": [0.01] * 6,
    "simulation.systems": "leaf",
    "sweep.resistance.spread": 0.1,
    "sweep.payload_mass": [0.0, 1.0],
}
#: Leaves not set from a file: the robot's files (another test) and the
#: trajectory's kind (a tagged choice, not a field).
SKIP = {
    "robot.folder",
    "robot.model_file",
    "robot.motor_file",
    "trajectory.kind",
    "controller.kind",
}


def _leaves(data, path=""):
    if isinstance(data, dict) and data and not (path.endswith("outer_poles")):
        for key, value in data.items():
            yield from _leaves(value, f"{path}.{key}" if path else key)
    else:
        yield path, data


def _other(path: str, default):
    if path in VALUES:
        return VALUES[path]
    if path.startswith("sweep.") and path.endswith(".kind"):
        return "normal"
    if isinstance(default, bool):
        return not default
    if isinstance(default, int):
        return default + 3
    if isinstance(default, float):
        return round(default * 1.1 + 0.01, 6)
    if default is None and path.startswith("sweep."):
        return 0.05
    raise AssertionError(f"no test value for {path} = {default!r}")


def _nested(path: str, value) -> dict:
    out = value
    for key in reversed(path.split(".")):
        out = {key: out}
    return out


def _get(cfg, path: str):
    data = config_to_data(cfg)
    for key in path.split("."):
        data = data[key]
    return data


LEAVES = [
    (p, v)
    for p, v in _leaves(config_to_data(LoopSpec()))
    if p not in SKIP and not p.startswith("kind")
]


def test_the_leaves_are_the_specification():
    assert len(LEAVES) > 60, len(LEAVES)


@pytest.mark.parametrize("scenario", SCENARIOS, ids=lambda s: str(s))
def test_every_leaf_set_in_a_file_survives_every_scenario(scenario, tmp_path):
    refused, kept = [], 0
    for path, default in LEAVES:
        value = _other(path, default)
        f = tmp_path / "user.yaml"
        f.write_text(yaml.safe_dump(_nested(path, value)))
        try:
            cfg = load_config(f, scenario=scenario_base(scenario))
        except ConfigError as e:
            # A value that cannot run with this scenario's base is refused,
            # naming the field; never silently reset.
            leaf = path.split(".")[-1]
            assert leaf in str(e), f"{path} = {value!r}: {e}"
            refused.append(path)
            continue
        got = _get(cfg, path)
        assert got == value, f"{path}: file {value!r}, {scenario} gave {got!r}"
        kept += 1
    # Most fields combine with every scenario; what is refused is named.
    assert kept >= 0.8 * len(LEAVES), (kept, refused)


def test_the_realistic_base_keeps_a_files_friction_and_seed(tmp_path, capsys):
    import json

    f = tmp_path / "f15.yaml"
    f.write_text(
        "deviations:\n  friction: {coulomb_scale: 1.5}\n  sensing: {noise_seed: 7}\n"
        "simulation: {duration: 0.2}\n"
    )
    cfg = load_config(f, scenario=scenario_base("realistic"))
    assert cfg.deviations.friction.coulomb_scale == 1.5
    assert cfg.deviations.sensing.noise_seed == 7
    assert cfg.deviations.sampling.rate == 1000.0, "the base's servo stays"
    out = tmp_path / "run"
    argv = ["simulate", "--scenario", "realistic", "--config", str(f)]
    assert main([*argv, "--out", str(out)]) == 0
    capsys.readouterr()
    summary = json.loads((out / "summary.json").read_text())
    ran = summary["config"]["deviations"]
    assert ran["friction"]["coulomb_scale"] == 1.5, ran["friction"]
    assert ran["sensing"]["noise_seed"] == 7 and ran["sampling"]["rate"] == 1000.0
