"""The benchmark: its three simulations are one simulation, and its report is sound."""

from __future__ import annotations

import json

import numpy as np
import pytest

from drake_ff.cli import main
from drake_ff.config import LoopSpec, load_config, replace
from drake_ff.errors import ConfigError
from drake_ff.output.bench_report import arm_lines, format_report
from drake_ff.studies import bench, bench_floor, bench_reference


@pytest.fixture(scope="module")
def short_cfg():
    return replace(load_config(), **{"simulation.duration": 0.5})


def test_scipy_rhs_equals_the_native_floor_derivatives(short_cfg):
    """At random states and times the numpy equations equal the C++ diagram's."""
    model = bench_reference.scipy_closed_loop(short_cfg)
    floor = bench_floor.build_native_floor(short_cfg)
    n = model.n
    ctx = floor.diagram.CreateDefaultContext()
    rng = np.random.default_rng(4)
    for _ in range(5):
        t = rng.uniform(0.0, 2.0)
        x = np.concatenate(
            [
                rng.uniform(-1, 1, n),
                rng.uniform(-2, 2, n),
                rng.uniform(-3, 3, n),
                rng.uniform(-0.5, 0.5, n),
            ]
        )
        ctx.SetTime(t)
        floor.plant.SetPositionsAndVelocities(
            floor.plant.GetMyMutableContextFromRoot(ctx), x[: 2 * n]
        )
        floor.motors.GetMyMutableContextFromRoot(ctx).SetContinuousState(
            x[2 * n : 3 * n]
        )
        floor.compensator.GetMyMutableContextFromRoot(ctx).SetContinuousState(
            x[3 * n :]
        )
        # Each block's derivatives, its inputs evaluated through the diagram.
        drake = np.concatenate(
            [
                system.EvalTimeDerivatives(
                    system.GetMyContextFromRoot(ctx)
                ).CopyToVector()
                for system in (floor.plant, floor.motors, floor.compensator)
            ]
        )
        numpy = model.rhs(t, x)
        scale = np.maximum(np.abs(drake), 1.0)
        err = np.max(np.abs(numpy - drake) / scale)
        assert err < 1e-9, f"scipy rhs differs from the Drake floor by {err:.2e}"


def test_run_bench_reports_one_simulation_and_sound_ratios(short_cfg):
    out = bench.run_bench(
        short_cfg,
        runs=1,
        scaling=True,
        scaling_runs=1,
        durations=(0.25, 0.5),
        accuracies=(1e-2, 1e-3),
        max_steps=(0.004, 0.01),
        arms=False,
    )
    for key in (
        "drake_ff_s",
        "scipy_baseline_s",
        "native_floor_s",
        "speedup_vs_scipy",
        "ratio_to_floor",
        "max_deviation_rad",
        "settings",
        "scaling",
    ):
        assert key in out, f"bench output lacks {key}"
    assert out["max_deviation_rad"] <= 1e-6, (
        f"the three runs must be the same simulation: {out['deviation_rad']}"
    )
    assert out["speedup_vs_scipy"] == pytest.approx(
        out["scipy_baseline_s"] / out["drake_ff_s"], rel=1e-12
    )
    assert out["ratio_to_floor"] == pytest.approx(
        out["drake_ff_s"] / out["native_floor_s"], rel=1e-12
    )
    cpu = out["cpu_s"]
    assert out["ratio_to_floor_cpu"] == pytest.approx(
        cpu["drake_ff"] / cpu["floor"], rel=1e-12
    )
    # A thread's processor time cannot exceed the wall time it ran in (one
    # run each, so the medians are those runs; 1 ms for the clocks' grain).
    assert cpu["drake_ff"] <= out["drake_ff_s"] + 1e-3
    assert cpu["floor"] <= out["native_floor_s"] + 1e-3
    c = out["counts"]
    assert c["drake_ff_steps"] == c["native_floor_steps"], (
        "the same equations under the same integrator take the same steps"
    )
    assert (
        c["drake_ff_derivative_evaluations"] == c["native_floor_derivative_evaluations"]
    )
    assert c["scipy_rhs_evaluations"] > c["scipy_steps"] > 10
    assert out["python_compensator_deviation_rad"] < 1e-8, (
        "the pure-Python compensator must give the same trajectory"
    )
    # The leaf path (simulation.systems: leaf) is the same simulation.
    assert out["leaf_deviation_rad"] < 1e-8, (
        f"the leaf systems' run departs by {out['leaf_deviation_rad']:.2e} rad"
    )
    assert out["leaf_ratio"] == pytest.approx(
        out["leaf_s"] / out["drake_ff_s"], rel=1e-12
    )
    assert abs(out["leaf_steps"] - c["drake_ff_steps"]) <= 2, (
        f"leaf {out['leaf_steps']} steps vs compiled {c['drake_ff_steps']}"
    )
    s = out["settings"]
    default = LoopSpec().simulation
    assert (s["integrator"], s["accuracy"], s["log_period_s"]) == (
        default.integrator,
        default.accuracy,
        default.log_period,
    ), "the bench runs at the project's defaults"
    dur = out["scaling"]["duration"]
    assert [r["duration_s"] for r in dur] == [0.25, 0.5]
    assert dur[1]["steps"] > 1.5 * dur[0]["steps"], "twice the time, ~twice the steps"
    acc = out["scaling"]["accuracy"]
    assert acc[1]["steps"] > acc[0]["steps"], "a tighter accuracy takes more steps"
    assert acc[1]["max_deviation_rad"] < acc[0]["max_deviation_rad"], (
        "a tighter accuracy is closer to the reference"
    )
    cap, coarse = out["scaling"]["max_step"]
    assert coarse["steps"] < 0.6 * cap["steps"], "a 2.5x cap takes far fewer steps"
    # The cap sets the tracking error's accuracy: 0.7 % of the wrist's peak
    # error at 4 ms and about 10 % at 10 ms (2 s run); both figures are
    # measured against the DOP853 reference, independently of the cap.
    assert max(cap["tracking_error_error"]) < 0.02, cap["tracking_error_error"]
    assert max(coarse["tracking_error_error"]) > 3 * max(cap["tracking_error_error"]), (
        cap["tracking_error_error"],
        coarse["tracking_error_error"],
    )
    assert cap["realtime_factor"] == pytest.approx(0.5 / cap["drake_ff_s"], rel=1e-12)
    text = format_report(out)
    assert "ratio_to_floor" in text and "speedup_vs_scipy" in text
    assert "max step [ms]" in text, "the report shows the step-cap table"
    assert "leaf systems" in text, "the report shows the leaf path's time"


@pytest.mark.bench
def test_wall_clock_ratios(short_cfg):
    """Wall-clock ratios: only with ``-m bench`` (a shared machine's load moves
    them; the default run checks counts and deviations only)."""
    out = bench.run_bench(short_cfg, runs=3, scaling=False, arms=False)
    # A generous bound that still catches a Python callback per step (~3x).
    assert out["ratio_to_floor"] < 2.0, f"ratio_to_floor {out['ratio_to_floor']:.2f}"
    assert out["python_compensator_ratio"] > 1.0, "Python per step costs time"
    assert out["leaf_ratio"] > 1.0, "three Python systems per step cost time"


def test_bench_json_command(tmp_path, capsys):
    cfg = tmp_path / "short.yaml"
    cfg.write_text("simulation:\n  duration: 0.3\n")
    code = main(
        ["bench", "--json", "--runs", "1", "--no-scaling", "--no-arms"]
        + ["--config", str(cfg)]
    )
    out = capsys.readouterr().out
    assert code == 0, "bench must succeed"
    data = json.loads(out)
    assert data["settings"]["duration_s"] == 0.3 and data["settings"]["runs"] == 1
    assert data["max_deviation_rad"] <= 1e-6, data["deviation_rad"]
    assert data["drake_ff_s"] > 0 and data["native_floor_s"] > 0
    assert set(data["meets_targets"]) == {
        "ratio_to_floor",
        "speedup_vs_scipy",
        "realtime_factor",
        "max_deviation_rad",
    }


@pytest.mark.parametrize("runs", [0, -1, 2.5, True])
def test_bad_runs_are_refused(runs):
    with pytest.raises(ConfigError, match="runs = .*allowed: a whole number >= 1"):
        bench.run_bench(runs=runs)


def test_arm_figures_give_each_arms_derivative_cost():
    """N = 2, 6, 7: the derivative cost of each arm's diagram and its floor."""
    out = bench.arm_figures(runs=0, evaluations=2)
    assert {name: r["joints"] for name, r in out.items()} == {
        "planar2": 2,
        "puma560": 6,
        "iiwa14": 7,
    }
    for name, r in out.items():
        assert r["drake_ff_derivative_us"] > 0, name
        assert r["native_floor_derivative_us"] > 0, name
        assert r["derivative_ratio"] == pytest.approx(
            r["drake_ff_derivative_us"] / r["native_floor_derivative_us"], rel=1e-12
        )
    text = "\n".join(arm_lines({"arms": out}))
    assert "iiwa14" in text and "planar2" in text, text


def test_a_spline_moves_native_floor_is_the_same_simulation():
    """The floor of a minimum-jerk move (planar arm) starts as the project's
    run and follows it: the same steps, q within 1e-12 rad."""
    from drake_ff.config import defaults_for

    cfg = replace(defaults_for({"name": "planar2"}), **{"simulation.duration": 0.3})
    d = bench.run_drake_ff(cfg)
    f = bench_floor.run_native_floor(cfg)
    assert d["steps"] == f["steps"]
    assert d["q"].shape == f["q"].shape
    assert np.max(np.abs(d["q"] - f["q"])) < 1e-12
