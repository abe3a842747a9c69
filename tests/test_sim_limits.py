"""Tests of drake_ff.sim.limits: joint, speed, voltage and current checks.

The checks sample the desired trajectory (any kind, not only eq. (32)) and
estimate the demanded motor signals before the run; the estimate is compared
with the simulated voltages, and ``simulate`` records the warnings in
summary.json.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from drake_ff import cli
from drake_ff.config import (
    Waypoints,
    load_config,
    replace,
)
from drake_ff.sim.limits import check_trajectory


def test_limits_are_found_by_sampling_any_trajectory():
    # Joint 3 to 1.2 rad at t = 1 s: past its +0.785 rad limit, on a spline.
    q = [[0.0] * 6, [0.0, 0.0, 1.2, 0.0, 0.0, 0.0], [0.0] * 6]
    cfg = replace(
        load_config(),
        trajectory=Waypoints([0.0, 1.0, 2.0], q),
    )
    from drake_ff.sim.factories import nominal_motors

    found = check_trajectory(cfg, nominal_motors(cfg), estimate=False)
    angle = [v for v in found if v.quantity == "angle"]
    assert [v.joint for v in angle] == ["joint3"], [v.message() for v in found]
    assert angle[0].value == pytest.approx(1.2, abs=1e-9), angle[0].value
    assert angle[0].time == pytest.approx(1.0, abs=1e-3), angle[0].time


def test_paper_trajectory_reports_joint3_beyond_its_limit():
    from drake_ff.robots import load_motors
    from drake_ff.sim.limits import check_trajectory

    found = check_trajectory(load_config(), load_motors())
    angles = [v for v in found if v.quantity == "angle"]
    assert [v.joint for v in angles] == ["joint3"], f"angle findings {found}"
    v = angles[0]
    assert v.value == pytest.approx(1.0) and v.time == pytest.approx(1.0), v
    assert v.upper == pytest.approx(np.pi / 4), f"joint 3 limit {v.upper}"
    assert len(found) == 1, f"the paper trajectory breaks only joint 3's limit: {found}"


def test_no_load_scenario_has_no_joint_limits():
    from drake_ff.robots import load_motors
    from drake_ff.sim.limits import check_trajectory

    found = check_trajectory(replace(load_config(), scenario="no-load"), load_motors())
    assert found == [], f"no-load has no arm, yet: {found}"


def test_fast_trajectory_reports_speed_and_voltage():
    from drake_ff.robots import load_motors
    from drake_ff.sim.limits import check_trajectory

    cfg = replace(load_config(), **{"trajectory.period": [0.1] * 6})
    found = check_trajectory(cfg, load_motors())
    kinds = {(v.joint, v.quantity) for v in found}
    assert ("joint1", "speed") in kinds, (
        f"15.7 rad/s > 4.79 rad/s not reported: {found}"
    )
    assert ("joint2", "voltage") in kinds, f"voltage not reported: {found}"
    speed = next(v for v in found if v.joint == "joint1" and v.quantity == "speed")
    assert abs(speed.value) == pytest.approx(0.5 * np.pi / 0.1, rel=1e-6), speed


def test_voltage_estimate_matches_the_run(default_run):
    """The pre-run estimate of the voltages is within 1 % of the simulated ones."""
    from drake_ff.robots import load_motors
    from drake_ff.sim.limits import demanded_motor_signals

    cfg = load_config()
    _, v, _ = demanded_motor_signals(cfg, load_motors())
    est = np.max(np.abs(v), axis=0)
    run = np.array(default_run.summary()["max_abs_voltage"])
    assert np.allclose(est, run, rtol=1e-2), f"estimate {est} V vs run {run} V"


def test_simulate_warns_about_joint3_and_records_it(tmp_path, caplog):
    out = tmp_path / "out"
    with caplog.at_level("WARNING", logger="drake_ff"):
        status = cli.main(["simulate", "--out", str(out)])
    assert status == 0, f"default run failed: {caplog.text}"
    warnings = [r.getMessage() for r in caplog.records if r.levelname == "WARNING"]
    # Before the run the demanded angle; after it, the verdict: the run went
    # past joint 3's limit too.
    assert len(warnings) == 2 and "joint3" in warnings[0], f"warnings: {warnings}"
    assert "does not enforce joint limits" in warnings[0], warnings[0]
    assert (
        warnings[1].startswith("verdict: ")
        and "joint3 exceeded its joint range" in warnings[1]
    )
    summary = json.loads((out / "summary.json").read_text())
    assert summary["partial"] is False, "a complete run is marked partial"
    assert len(summary["limit_warnings"]) == 1, summary["limit_warnings"]
