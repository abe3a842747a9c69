"""Any trajectory: waypoints, a CSV file, a minimum-jerk move, a Drake polynomial.

- the splines interpolate: through every waypoint and CSV sample, at rest at
  the ends, jerk continuous across the waypoints (quintic, C4); the
  minimum-jerk move equals its closed form (Flash & Hogan 1985);
- each kind runs from the command line with ``--config``: summary, plots,
  limit warnings from sampling the trajectory, and the held start at
  theta_d(0) (not 0): q(0) = theta_d(0), qdd(0) = 0 and v(0) = R i(0) for
  every controller with state;
- a bad CSV file is refused with one line naming the problem.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
from pydrake.trajectories import PiecewisePolynomial

from drake_ff.cli import main
from drake_ff.config import (
    CsvFile,
    MinimumJerk,
    Piecewise,
    Waypoints,
    load_config,
    replace,
)
from drake_ff.sim.closed_loop import build_closed_loop, make_simulator, simulate
from drake_ff.sim.factories import make_trajectory
from drake_ff.sim.limits import check_trajectory

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
#: Simulated time of the command runs [s].
SHORT = 0.5
#: The examples' start angles (first CSV row, first waypoint, move start).
CSV_START = [0.1, -0.2, 0.1, 0.0, 0.2, 0.0]


def _traj(cfg):
    return make_trajectory(cfg, 6)


def test_waypoint_spline_interpolates_and_its_jerk_is_continuous():
    times = [0.0, 0.7, 1.4, 2.0]
    q = np.array(
        [
            [0.0, -0.3, 0.2, 0.0, 0.0, 0.0],
            [0.4, 0.0, 0.5, 0.3, -0.4, 0.5],
            [0.8, 0.2, 0.3, 0.6, 0.2, 1.0],
            [0.5, 0.1, 0.0, 0.3, 0.0, 0.5],
        ]
    )
    cfg = replace(load_config(), trajectory=Waypoints(times, q.tolist()))
    traj = _traj(cfg)
    th, thd, thdd, _ = traj.values(times)
    np.testing.assert_allclose(th, q, atol=1e-12, err_msg="misses a waypoint")
    for k in (0, -1):
        assert np.max(np.abs(thd[k])) < 1e-12 and np.max(np.abs(thdd[k])) < 1e-9
    eps = 1e-7
    for tk in times[1:-1]:
        before = traj.values([tk - eps])[3]
        after = traj.values([tk + eps])[3]
        scale = np.max(np.abs(traj.values(np.linspace(0, 2, 201))[3]))
        jump = np.max(np.abs(after - before))
        # Continuous: the jump over 2e-7 s is the jerk's slope times 2e-7.
        assert jump < 1e-4 * scale, f"jerk jumps by {jump:.3g} at t = {tk}"
    # Held after the end: the last waypoint, at rest.
    late = traj.values([2.5])
    np.testing.assert_allclose(late[0][0], q[-1], atol=1e-12)
    assert np.max(np.abs(late[3])) == 0.0


def test_minimum_jerk_equals_its_closed_form():
    start = np.array([0.0, 0.2, -0.2, 0.0, 0.0, 0.0])
    goal = np.array([0.8, -0.3, 0.6, 1.0, -0.5, 1.2])
    T, t0 = 1.2, 0.3
    cfg = replace(load_config(), trajectory=MinimumJerk(list(start), list(goal), T, t0))
    t = np.array([0.0, 0.2, 0.45, 0.9, 1.3, 1.5, 1.9])
    th, thd, _, thddd = _traj(cfg).values(t)
    s = np.clip((t - t0) / T, 0, 1)[:, None]
    shape = 10 * s**3 - 15 * s**4 + 6 * s**5
    dshape = (30 * s**2 - 60 * s**3 + 30 * s**4) / T
    inside = ((t > t0) & (t < t0 + T))[:, None]
    jerk = np.where(inside, (60 - 360 * s + 360 * s**2) / T**3, 0.0)
    np.testing.assert_allclose(th, start + (goal - start) * shape, atol=1e-12)
    np.testing.assert_allclose(thd, (goal - start) * dshape, atol=1e-11)
    np.testing.assert_allclose(thddd, (goal - start) * jerk, atol=1e-8)


def test_csv_spline_passes_through_every_sample():
    cfg = replace(load_config(), trajectory=CsvFile(str(EXAMPLES / "trajectory.csv")))
    data = np.loadtxt(
        EXAMPLES / "trajectory.csv", delimiter=",", comments="#", skiprows=5
    )
    th = _traj(cfg).values(data[:, 0])[0]
    err = np.max(np.abs(th - data[:, 1:]))
    assert err < 1e-12, f"the spline misses a sample by {err:.3g} rad"
    assert data[0, 1:].tolist() == CSV_START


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


@pytest.mark.parametrize(
    "controller",
    [
        "!RobustFeedforward {}",
        "!RobustFeedforward {p: 2}",
        "!FeedforwardOnly {}",
        "!ComputedTorque {}",
    ],
)
def test_every_controller_with_state_starts_held_at_theta_d0(motors, controller):
    """v(0) = R i(0) facing a desired motion at rest at theta_d(0) != 0.

    The move starts at t = 0.2 s, so at t = 0 the desired velocity,
    acceleration and jerk are 0 and no feedforward adds to the holding
    voltage.
    """
    from drake_ff.config import config_from_data
    from drake_ff.config.loader import parse_yaml

    cfg = config_from_data(
        parse_yaml(
            f"trajectory: !MinimumJerk {{start: {CSV_START}, start_time: 0.2}}\n"
            f"controller: {controller}\n"
        )
    )
    loop = build_closed_loop(cfg)
    sim = make_simulator(loop, cfg)
    ctx = sim.get_context()
    v = loop.controller.GetOutputPort("voltage").Eval(
        loop.controller.GetMyContextFromRoot(ctx)
    )
    i = loop.motors.GetOutputPort("current").Eval(loop.motors.GetMyContextFromRoot(ctx))
    q = loop.plant.GetPositions(loop.plant.GetMyContextFromRoot(ctx))
    np.testing.assert_allclose(q, CSV_START, atol=1e-15)
    R = np.array(motors.column("resistance"))
    if controller == "!FeedforwardOnly {}":
        # No integrator: it cannot hold gravity; its voltage is the law's.
        assert np.max(np.abs(v - R * i)) > 1e-3
    else:
        np.testing.assert_allclose(v, R * i, atol=1e-9, err_msg=controller)


def test_a_drake_polynomial_through_the_python_api(motors):
    t = [0.0, 0.5, 1.0]
    q = np.array([[0.1] * 6, [0.3] * 6, [0.2] * 6]).T
    pp = PiecewisePolynomial.CubicWithContinuousSecondDerivatives(
        t, q, np.zeros(6), np.zeros(6)
    )
    cfg = replace(
        load_config(), trajectory=Piecewise(pp), **{"simulation.duration": 0.6}
    )
    res = simulate(cfg)
    np.testing.assert_allclose(res.q[0], 0.1, atol=1e-12)
    np.testing.assert_allclose(res.q_desired[-1], pp.value(0.6).ravel(), atol=1e-12)
    assert np.max(np.abs(res.tracking_error)) < 1.4e-3


GOOD = "t,q1,q2,q3,q4,q5,q6\n0,0,0,0,0,0,0\n0.5,0.1,0.1,0.1,0.1,0.1,0.1\n"


@pytest.mark.parametrize(
    "case, text, needles",
    [
        ("missing", None, ["does not exist"]),
        ("empty", "", ["0 sample rows", "at least 2"]),
        ("one-row", "0,0,0,0,0,0,0\n", ["1 sample rows", "at least 2"]),
        (
            "not-increasing",
            "0,0,0,0,0,0,0\n0.5,0,0,0,0,0,0\n0.4,0,0,0,0,0,0\n",
            ["not strictly increasing", "0.5 then 0.4"],
        ),
        ("columns", "0,0,0,0,0,0,0\n0.5,0,0,0,0,0\n", ["line 2", "6 columns", "7"]),
        ("nan", "0,0,0,0,0,0,0\n0.5,0,nan,0,0,0,0\n", ["line 2", "'nan'", "finite"]),
        ("text", "0,0,0,0,0,0,0\n0.5,0,zero,0,0,0,0\n", ["line 2", "'zero'", "number"]),
        ("late-start", "0.1,0,0,0,0,0,0\n0.5,0,0,0,0,0,0\n", ["= 0.1", "allowed: 0"]),
        ("folder", "dir", ["is a folder"]),
    ],
)
def test_bad_csv_file_is_refused_with_one_line(tmp_path, capsys, case, text, needles):
    path = tmp_path / "traj.csv"
    if text == "dir":
        path.mkdir()
    elif text is not None:
        path.write_text(text)
    cfg = tmp_path / "cfg.yaml"
    cfg.write_text("trajectory: !CsvFile {path: traj.csv}\n")
    assert main(["simulate", "--config", str(cfg), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, f"{case}: not one line: {err}"
    assert "traj.csv" in err, err
    for needle in needles:
        assert needle in err, f"{case}: {needle!r} not in {err!r}"
    assert not (tmp_path / "o").exists(), "a refused run must write nothing"


def test_good_csv_loads(tmp_path):
    (tmp_path / "traj.csv").write_text(GOOD)
    (tmp_path / "c.yaml").write_text("trajectory: !CsvFile {path: traj.csv}\n")
    cfg = load_config(tmp_path / "c.yaml")
    assert _traj(cfg).values([0.5])[0][0][0] == pytest.approx(0.1, abs=1e-12)
    shutil.rmtree(tmp_path)


def test_the_leaf_compensator_gets_the_same_held_start(motors):
    """The Python API's controller= keeps the contract: v(0) = R i(0) too."""
    from drake_ff.sim.factories import design_for
    from drake_ff.systems import RobustFeedforwardCompensatorLeaf

    cfg = replace(
        load_config(),
        trajectory=MinimumJerk(start=CSV_START, start_time=0.2),
        **{"simulation.duration": 0.3},
    )
    design = design_for(cfg)
    with np.errstate(invalid="ignore"):
        leaf = simulate(cfg, controller=RobustFeedforwardCompensatorLeaf(design))
    fast = simulate(cfg)
    R = np.array(motors.column("resistance"))
    np.testing.assert_allclose(leaf.voltage[0], R * leaf.current[0], atol=1e-9)
    np.testing.assert_allclose(leaf.q[0], CSV_START, atol=1e-15)
    diff = np.max(np.abs(np.interp(fast.t, leaf.t, leaf.q[:, 1]) - fast.q[:, 1]))
    assert diff < 1e-7, f"leaf and compiled differ by {diff:.3g} rad on joint 2"
