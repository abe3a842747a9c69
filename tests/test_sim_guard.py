"""Tests of drake_ff.sim.guard: the divergence guard stops unstable runs.

An unstable design (joint 1's integral gain negated) stops ``simulate`` and
``paper`` early with one line, partial results and no complete-looking file;
the default run is never stopped, and a non-finite state is caught and named.
"""

from __future__ import annotations

import json

import numpy as np
from cli_checks import assert_one_line_error, run_cli

from drake_ff import design as dm
from drake_ff.config import load_config


def _unstable_design():
    """The default design with joint 1's integral gain negated (pole ~ +57 1/s)."""
    from drake_ff.robots import load_motors

    d = dm.design_all(load_motors())
    j = d[0]
    mu = j.mu.copy()
    mu[0] = -mu[0]
    d.joints[0] = dm.gains_from_table(j.motor, j.K, mu, p=1)
    assert max(d.joints[0].outer_poles.real) > 10, "the test design must be unstable"
    return d


def test_unstable_design_file_stops_with_partial_results(tmp_path, capsys):
    path = tmp_path / "unstable.json"
    path.write_text(json.dumps(_unstable_design().to_json()))
    out = tmp_path / "out"
    out.mkdir()
    # A complete result of an earlier run must not survive beside the partial one.
    (out / "results.npz").write_bytes(b"stale")
    status, lines = run_cli(
        capsys, ["simulate", "--design", str(path), "--out", str(out)]
    )
    assert_one_line_error(
        status,
        lines,
        ["divergence guard", "joint1", "t = ", "likely cause", "unstable", "partial"],
        "unstable design",
    )
    assert not (out / "results.npz").exists(), "results.npz exists after a guard stop"
    summary = json.loads((out / "summary.json").read_text())
    assert summary["partial"] is True, "summary.json does not say partial"
    assert summary["stopped"]["joint"] == "joint1", f"stop: {summary['stopped']}"
    assert summary["results_file"] == "results_partial.npz", "wrong results_file"
    with np.load(out / "results_partial.npz") as data:
        t, current = data["t"], data["current"]
    assert 0.0 < t[-1] < 0.5, f"guard stopped at t = {t[-1]} s, expected early"
    assert np.all(np.isfinite(current)), "partial results hold non-finite currents"
    assert np.max(np.abs(current[:, 0])) >= 40.0, "stopped before leaving 10x 4 A"


def test_paper_command_stops_on_an_unstable_design(tmp_path, capsys, monkeypatch):
    import drake_ff.sim.closed_loop as cl

    design = _unstable_design()
    monkeypatch.setattr(cl, "design_for", lambda cfg, motors=None: design)
    out = tmp_path / "paper"
    status, lines = run_cli(capsys, ["paper", "--out", str(out)])
    # The no-load run (the one design on the rotors alone) stopping is a
    # finding the report would show: a warning naming its cause. The paper
    # scenario's stop ends the command with one error line.
    warned = [x for x in lines if x.startswith("warning: no-load scenario stopped")]
    assert len(warned) == 1 and "joint1" in warned[0], lines
    assert_one_line_error(status, lines, ["paper scenario", "joint1"], "paper")
    written = sorted(p.name for p in out.rglob("*"))
    assert "results_partial.npz" in written, f"no partial results: {written}"
    for name in ("results.npz", "report.md", "claims.json"):
        assert name not in written, f"{name} written after a guard stop: {written}"
    assert not any(n.endswith(".png") for n in written), f"figures written: {written}"


def test_guard_does_not_stop_the_default_run():
    from drake_ff.sim.closed_loop import build_closed_loop, simulate
    from drake_ff.sim.guard import DivergenceGuard

    cfg = load_config()
    loop = build_closed_loop(cfg)
    guard = DivergenceGuard(loop)
    res = simulate(cfg, loop=loop, monitors=[guard])
    assert guard.stop is None, f"false alarm: {guard.stop}"
    assert not res.partial and res.t[-1] == 2.0, f"run ended at {res.t[-1]} s"
    assert guard.envelope["voltage"][0] == 600.0, "envelope is not 10x 60 V"


def test_guard_catches_non_finite_state():
    from drake_ff.sim.closed_loop import build_closed_loop, make_simulator
    from drake_ff.sim.guard import DivergenceGuard

    cfg = load_config()
    loop = build_closed_loop(cfg)
    sim = make_simulator(loop)
    ctx = sim.get_mutable_context()
    guard = DivergenceGuard(loop)
    assert guard.check(ctx) is None, "the held initial state is not sane"
    plant_ctx = loop.plant.GetMyMutableContextFromRoot(ctx)
    x = np.zeros(12)
    x[6 + 4] = np.nan  # joint 5's velocity; Drake's setters refuse NaN
    plant_ctx.get_mutable_continuous_state_vector().SetFromVector(x)
    breach = guard.check(ctx)
    assert breach is not None and breach["joint"] == "joint5", f"breach {breach}"
    assert breach["quantity"] == "speed" and "nan" in breach["message"], breach


def test_a_start_step_through_a_large_inductance_is_named_not_an_instability(
    tmp_path, capsys
):
    """L = 4 H on joint 3: eq. (32)'s acceleration steps from rest at t = 0,
    the current must step by J a w^2 / (|G| Km) through 4 H: the guard stops
    at the start on the voltage and names that demand first (it used to
    blame the design's stability on the arm)."""
    import yaml

    from drake_ff.robots import model_file

    data = yaml.safe_load(model_file("motors.yaml").read_text())
    data["joints"][2]["inductance"] = 4.0
    (tmp_path / "m.yaml").write_text(yaml.safe_dump(data))
    (tmp_path / "c.yaml").write_text("robot: {motor_file: m.yaml}\n")
    status, lines = run_cli(
        capsys,
        [
            "simulate",
            "--config",
            str(tmp_path / "c.yaml"),
            "--out",
            str(tmp_path / "o"),
        ],
    )
    assert status != 0
    text = lines[-1]
    cause = text[text.index("likely cause: ") :]
    assert cause.startswith(
        "likely cause: the feedforward's voltage demand at the start"
    ), cause
    assert "joint3" in cause and "L = 4 H" in cause and "less likely:" in cause
    # The millisecond figure is L di / V of the design's own numbers.
    ms = float(cause.split(" takes ")[1].split(" ms")[0])
    assert 10.0 < ms < 50.0, ms
