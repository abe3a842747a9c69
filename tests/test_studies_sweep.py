"""Monte Carlo sweeps: sampling, determinism across executors, resume, refusal."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")

from drake_ff.cli import main  # noqa: E402
from drake_ff.config import config_to_data, load_config, replace  # noqa: E402
from drake_ff.errors import ConfigError  # noqa: E402
from drake_ff.studies import sweep as sw  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "sweep.yaml"
#: A short run keeps every test fast; the sweep machinery does not care.
SHORT = 0.4


def short_config(duration=SHORT, **changes):
    return replace(
        load_config(EXAMPLE),
        **{"simulation.duration": duration, "sweep.initial_offset.spread": 0.002},
        **changes,
    )


def short_yaml(tmp_path: Path, duration=SHORT) -> Path:
    text = EXAMPLE.read_text() + f"simulation:\n  duration: {duration}\n"
    path = tmp_path / "sweep_short.yaml"
    path.write_text(text)
    return path


def test_sampling_is_deterministic_and_within_the_distributions():
    cfg = replace(
        load_config(EXAMPLE),
        **{"sweep.initial_offset": {"kind": "normal", "spread": 0.01}},
    )
    a = sw.sample_parameters(cfg, 7, 3)
    b = sw.sample_parameters(cfg, 7, 3)
    c = sw.sample_parameters(cfg, 7, 4)
    assert a == b, "the same (seed, index) must give the same parameters"
    assert a != c, "different indices must give different parameters"
    assert list(a) == sw.parameter_columns(cfg.joint_count()), (
        "columns in the drawing order"
    )
    many = [sw.sample_parameters(cfg, 1, k) for k in range(300)]
    r = np.array([[p[f"resistance_factor_j{j}"] for j in range(1, 7)] for p in many])
    assert r.min() >= 0.9 and r.max() <= 1.1, f"R factors {r.min()}..{r.max()}"
    assert r.max() - r.min() > 0.19, "the uniform draws should fill +-10 %"
    km = np.array([p["torque_constant_factor_j1"] for p in many])
    assert np.all(np.abs(km - 1) <= 3 * 0.03 + 1e-15), "normal truncated at 3 sigma"
    assert 0.02 < np.std(km) < 0.04, f"Km factor sigma {np.std(km)}, asked 0.03"
    pay = np.array([p["payload_mass_kg"] for p in many])
    assert 0 <= pay.min() and pay.max() <= 2.5 and pay.max() > 2.0, "payload [0, 2.5]"
    off = np.array([p["initial_offset_j2_rad"] for p in many])
    assert np.max(np.abs(off)) <= 0.03 + 1e-15 and np.std(off) > 0.005
    nominal = sw.sample_parameters(load_config(), 7, 3)
    factors = [v for k, v in nominal.items() if "factor" in k]
    assert all(f == 1.0 for f in factors), "zero spread gives factor exactly 1"


@pytest.mark.parametrize(
    "key, value, needle",
    [
        ("sweep.resistance", {"kind": "uniform", "spread": 1.0}, "sweep.resistance"),
        ("sweep.inductance", {"kind": "normal", "spread": 0.4}, "3 sigma"),
        ("sweep.link_mass", {"kind": "gauss", "spread": 0.1}, "uniform, normal"),
        ("sweep.payload_mass", [2.0, 1.0], "0 <= min <= max"),
        ("simulation.error_bound", 0.0, "simulation.error_bound"),
    ],
)
def test_bad_sweep_sections_are_refused(tmp_path, key, value, needle):
    with pytest.raises(ConfigError, match="allowed") as e:
        cfg = replace(load_config(), **{key: value})
        sw.run_sweep(cfg, samples=1, seed=0, out=tmp_path, workers=1)
    assert needle in str(e.value), f"message {e.value} should name {needle!r}"


def test_initial_offset_starts_in_balance():
    """With an offset and theta_d = 0, the held start has qdd = 0 and v = R i.

    v = R i at rest is di/dt = 0: the loop starts in balance and only the
    compensator's integrators see the offset.
    """
    from drake_ff.sim.closed_loop import build_closed_loop

    cfg = replace(load_config(), **{"trajectory.amplitude": [0.0] * 6})
    loop = build_closed_loop(cfg, with_load_torque=False)
    ctx = loop.diagram.CreateDefaultContext()
    q0 = np.array([0.01, -0.02, 0.015, 0.01, -0.01, 0.005])
    loop.set_initial_conditions(ctx, initial_positions=q0)
    plant_ctx = loop.plant.GetMyContextFromRoot(ctx)
    assert np.allclose(loop.plant.GetPositions(plant_ctx), q0, atol=0), "q(0)"
    qdd = loop.plant.get_generalized_acceleration_output_port().Eval(plant_ctx)
    assert np.max(np.abs(qdd)) < 1e-9, f"arm must start at rest, qdd = {qdd}"
    motor_ctx = loop.motors.GetMyContextFromRoot(ctx)
    current = loop.motors.GetOutputPort("current").Eval(motor_ctx)
    R = np.array(loop.plant_motors.column("resistance"))
    comp_ctx = loop.compensator.GetMyContextFromRoot(ctx)
    v = loop.compensator.GetOutputPort("voltage").Eval(comp_ctx)
    assert np.allclose(v, R * current, rtol=1e-12, atol=1e-12), (
        f"voltage {v} must equal the holding voltage R i = {R * current}"
    )
    with pytest.raises(ConfigError, match="initial_positions"):
        loop.set_initial_conditions(ctx, initial_positions=[0.0, 1.0])


def rows_of(out: Path):
    rows, _ = sw.read_samples(out / sw.SAMPLES_FILE)
    return rows


def test_serial_two_workers_and_dask_give_identical_rows(tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    cfg = short_config()
    n = 4
    serial = sw.run_sweep(
        cfg, samples=n, seed=11, out=tmp_path / "serial", workers=1, plots=False
    )
    sw.run_sweep(cfg, samples=n, seed=11, out=tmp_path / "pool", workers=2, plots=False)
    with distributed.LocalCluster(
        processes=True,
        n_workers=2,
        threads_per_worker=1,
        host="127.0.0.1",
        dashboard_address=None,
    ) as cluster:
        sw.run_sweep(
            cfg,
            samples=n,
            seed=11,
            out=tmp_path / "dask",
            scheduler=cluster.scheduler_address,
            plots=False,
        )
    ref = sw.comparable(rows_of(tmp_path / "serial"))
    assert len(ref) == n and [r[0] for r in ref] == [str(k) for k in range(n)]
    statuses = {r["status"] for r in rows_of(tmp_path / "serial").values()}
    assert statuses == {"ok"}, f"all samples should run, got {statuses}"
    for name in ("pool", "dask"):
        got = sw.comparable(rows_of(tmp_path / name))
        assert got == ref, f"{name} rows differ from the serial rows"
    errors = [r["max_error_rad"] for r in rows_of(tmp_path / "serial").values()]
    assert len(set(errors)) == n, "perturbed samples must differ from each other"
    assert serial["status_counts"]["ok"] == n


def test_killed_sweep_resumes_to_the_uninterrupted_result(tmp_path):
    n = 30
    yaml_path = short_yaml(tmp_path)
    out = tmp_path / "killed"
    cmd = [
        sys.executable,
        "-m",
        "drake_ff",
        "sweep",
        "--samples",
        str(n),
        "--seed",
        "5",
        "--out",
        str(out),
        "--workers",
        "1",
        "--config",
        str(yaml_path),
        "--no-plots",
    ]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    path = out / sw.SAMPLES_FILE
    deadline = time.monotonic() + 60
    rows_at_kill = 0
    while time.monotonic() < deadline and proc.poll() is None:
        if path.exists():
            rows_at_kill = max(0, path.read_bytes().count(b"\n") - 1)
            if rows_at_kill >= 4:
                break
        time.sleep(0.005)
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=30)
    assert 4 <= rows_at_kill < n, (
        f"the kill should land midway ({rows_at_kill} of {n} rows); "
        f"stderr: {proc.stderr.read().decode()[-500:]}"
    )
    done_before = len(rows_of(out))
    assert done_before < n, f"{done_before} rows survived the kill, expected < {n}"
    cfg = load_config(yaml_path)
    resumed = sw.run_sweep(cfg, samples=n, seed=5, out=out, workers=1, plots=False)
    assert resumed["wall"]["computed_now"] == n - done_before, (
        "a resume must compute only the missing samples"
    )
    full = tmp_path / "full"
    sw.run_sweep(cfg, samples=n, seed=5, out=full, workers=1, plots=False)
    assert sw.comparable(rows_of(out)) == sw.comparable(rows_of(full)), (
        "resumed rows differ from an uninterrupted run's"
    )
    a = json.loads((out / sw.SUMMARY_FILE).read_text())
    b = json.loads((full / sw.SUMMARY_FILE).read_text())
    assert a["metrics"] == b["metrics"], "summaries must agree (timing aside)"


def test_partial_last_line_is_discarded_and_recomputed(tmp_path):
    cfg = short_config()
    out = tmp_path / "partial"
    sw.run_sweep(cfg, samples=3, seed=2, out=out, workers=1, plots=False)
    path = out / sw.SAMPLES_FILE
    complete = path.read_bytes()
    reference = sw.comparable(rows_of(out))
    lines = complete.split(b"\n")
    # Keep the column names and two rows, then half of the third row, no newline.
    cut = b"\n".join(lines[:3]) + b"\n" + lines[3][: len(lines[3]) // 2]
    path.write_bytes(cut)
    rows, valid = sw.read_samples(path)
    assert len(rows) == 2 and valid == len(b"\n".join(lines[:3]) + b"\n"), (
        f"the cut row must not count: {len(rows)} rows, {valid} valid bytes"
    )
    s = sw.run_sweep(cfg, samples=3, seed=2, out=out, workers=1, plots=False)
    assert s["wall"]["computed_now"] == 1, "only the cut sample is recomputed"
    assert sw.comparable(rows_of(out)) == reference
    assert path.read_bytes().count(b"\n") == 4, "column names and three rows"


def test_other_seed_or_config_is_refused_unless_forced(tmp_path, capsys):
    yaml_path = short_yaml(tmp_path, duration=0.2)
    out = tmp_path / "run"
    base = ["sweep", "--samples", "2", "--out", str(out), "--workers", "1"]
    base += ["--config", str(yaml_path), "--no-plots"]
    assert main([*base, "--seed", "1"]) == 0
    first = (out / sw.SAMPLES_FILE).read_text()
    capsys.readouterr()
    assert main([*base, "--seed", "2"]) == 2, "another seed must be refused"
    err = capsys.readouterr().err
    assert "another sweep" in err and "--force" in err, f"message: {err!r}"
    # Only the seed differs, and the message says so (not the configuration).
    assert "seed 1 (this run: 2)" in err and "configuration:" not in err, err
    assert (out / sw.SAMPLES_FILE).read_text() == first, "refusal must not touch it"
    other = tmp_path / "other.yaml"
    other.write_text(yaml_path.read_text().replace("spread: 0.10", "spread: 0.05", 1))
    changed = [a if a != str(yaml_path) else str(other) for a in base]
    assert main([*changed, "--seed", "1"]) == 2, "another config must be refused"
    err = capsys.readouterr().err
    assert "another configuration: sweep." in err and "0.1 (this run: 0.05)" in err, err
    assert main([*base, "--seed", "2", "--force"]) == 0
    meta = json.loads((out / sw.META_FILE).read_text())
    assert meta["seed"] == 2, f"forced run should start over: {meta['seed']}"
    summary = json.loads((out / sw.SUMMARY_FILE).read_text())
    assert summary["seed"] == 2 and summary["samples"] == 2
    assert set(summary["fraction_within_bound"]) >= {"after_start", "whole_run"}
    assert 0.0 <= summary["fraction_within_bound"]["after_start"] <= 1.0
    stats = summary["metrics"]["max_error_rad"]
    assert stats["min"] <= stats["p50"] <= stats["max"], f"percentiles {stats}"
    assert summary["worst_error_rad"] == stats["max"]
    assert set(summary["limit_excesses"]) == {"samples", "voltage", "current", "speed"}


def test_summary_plots_and_wall_columns(tmp_path):
    cfg = short_config(duration=0.2)
    s = sw.run_sweep(cfg, samples=3, seed=0, out=tmp_path, workers=1)
    assert s["plots"] == [sw.HISTOGRAM_FILE]
    png = (tmp_path / sw.HISTOGRAM_FILE).read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 5000, "histogram PNG"
    header = (tmp_path / sw.SAMPLES_FILE).read_text().splitlines()[0].split(",")
    timing = [c for c in header if c.startswith("wall_")]
    assert timing == header[-2:] == ["wall_sim_s", "wall_sample_s"], header[-3:]
    row = next(iter(rows_of(tmp_path).values()))
    assert 0 < row["wall_sim_s"] < row["wall_sample_s"], "timings in seconds"
    assert row["steps"] > 50, f"a 0.2 s run takes many steps, got {row['steps']}"
    assert os.path.getsize(tmp_path / sw.SUMMARY_FILE) > 500
    assert s["metrics"]["max_error_rad"]["max"] < 0.05, (
        "small perturbations must keep the tracking error small"
    )


def test_run_sample_reports_divergence_instead_of_raising():
    """An absurd payload makes the loop leave the envelope: recorded, not raised."""
    cfg = replace(
        load_config(),
        **{"simulation.duration": 0.5, "sweep.payload_mass": [400.0, 400.0]},
    )
    row = sw.run_sample(config_to_data(cfg), 0, 0)
    assert row["status"] == "diverged", f"status {row['status']}: {row['message']}"
    assert "envelope" in row["message"], f"message should say why: {row['message']}"
    assert row["payload_mass_kg"] == 400.0
    assert 0 < row["steps"] < 200, f"stopped early, not run to the end: {row}"


def test_samples_csv_is_plain_csv_for_pandas_and_dictreader(tmp_path):
    """samples.csv starts with its column names; the metadata is in sweep.json."""
    import csv

    pd = pytest.importorskip("pandas")
    cfg = short_config(duration=0.2)
    sw.run_sweep(cfg, samples=3, seed=4, out=tmp_path, workers=1, plots=False)
    rows = rows_of(tmp_path)
    frame = pd.read_csv(tmp_path / sw.SAMPLES_FILE)
    assert frame.shape == (3, len(sw.columns(cfg.joint_count()))), (
        f"pandas reads {frame.shape}"
    )
    assert list(frame.columns) == sw.columns(cfg.joint_count()), list(frame.columns)[:3]
    assert frame["index"].tolist() == [0, 1, 2]
    np.testing.assert_array_equal(
        frame["max_error_rad"].to_numpy(), [rows[k]["max_error_rad"] for k in range(3)]
    )
    with open(tmp_path / sw.SAMPLES_FILE, newline="") as f:
        reader = csv.DictReader(f)
        dict_rows = list(reader)
    assert reader.fieldnames == sw.columns(cfg.joint_count()), reader.fieldnames[:3]
    assert len(dict_rows) == 3
    assert [float(r["payload_mass_kg"]) for r in dict_rows] == [
        rows[k]["payload_mass_kg"] for k in range(3)
    ], "csv.DictReader must read back the exact floats"
    meta = json.loads((tmp_path / sw.META_FILE).read_text())
    assert meta["format"] == sw.FORMAT and meta["seed"] == 4, meta
    assert meta["config_sha256"] == sw.config_hash(cfg, 4)
    assert meta["columns"] == sw.columns(cfg.joint_count())
    assert "drake" in meta["package_versions"], sorted(meta["package_versions"])


def test_samples_without_their_sweep_json_are_refused(tmp_path):
    cfg = short_config(duration=0.2)
    sw.run_sweep(cfg, samples=1, seed=0, out=tmp_path, workers=1, plots=False)
    (tmp_path / sw.META_FILE).unlink()
    before = (tmp_path / sw.SAMPLES_FILE).read_bytes()
    with pytest.raises(ConfigError, match="sweep.json") as e:
        sw.run_sweep(cfg, samples=2, seed=0, out=tmp_path, workers=1, plots=False)
    assert "--force" in str(e.value), str(e.value)
    assert (tmp_path / sw.SAMPLES_FILE).read_bytes() == before, "left untouched"


def test_fewer_samples_keep_the_summary_of_every_row(tmp_path, caplog):
    """A re-run with --samples below the file's rows summarises all the rows."""
    cfg = short_config(duration=0.2)
    full = sw.run_sweep(cfg, samples=4, seed=3, out=tmp_path, workers=1)
    with caplog.at_level("WARNING", logger="drake_ff"):
        again = sw.run_sweep(cfg, samples=2, seed=3, out=tmp_path, workers=1)
    assert again["wall"]["computed_now"] == 0, "nothing is missing"
    written = json.loads((tmp_path / sw.SUMMARY_FILE).read_text())
    assert len(rows_of(tmp_path)) == 4
    for s in (again, written):
        assert s["samples"] == 4 and sum(s["status_counts"].values()) == 4, s
        assert s["metrics"] == full["metrics"], "the summary of all 4 rows"
        assert s["requested_samples"] == 2 and "all 4" in s["note"], s.get("note")
    text = caplog.text
    assert "already holds 4 samples" in text and "describe all 4" in text, text


def test_histograms_say_how_many_samples_they_cannot_show(tmp_path, monkeypatch):
    cfg = short_config(duration=0.2)
    sw.run_sweep(cfg, samples=2, seed=0, out=tmp_path, workers=1, plots=False)
    rows = [rows_of(tmp_path)[k] for k in range(2)]
    diverged = dict(rows[0], index=2, status="diverged", max_error_rad=float("nan"))
    titles = []
    monkeypatch.setattr(
        sw,
        "atomic_savefig",
        lambda fig, *a, **k: titles.append(fig._suptitle.get_text()),
    )
    assert sw._histograms([*rows, diverged], tmp_path)
    assert titles == ["3 samples: 2 shown, 1 diverged not shown (no finite metrics)"]
    assert sw.histogram_title(rows) == "2 samples"


def test_a_010_samples_file_is_named_as_such(tmp_path):
    cfg = short_config(duration=0.2)
    (tmp_path / sw.SAMPLES_FILE).write_text(
        "# drake-ff sweep samples; format=1; seed=0; config_sha256=ab\n"
        + ",".join(sw.columns(cfg.joint_count()))
        + "\n"
    )
    with pytest.raises(ConfigError, match="0.1.0's layout") as e:
        sw.run_sweep(cfg, samples=1, seed=0, out=tmp_path, workers=1, plots=False)
    assert "--force" in str(e.value) and "sweep.json" in str(e.value), str(e.value)


def test_columns_follow_the_models_joint_count(tmp_path):
    """The samples file's per-joint columns come from the model, not a constant:
    a 2-joint model's rows have j1, j2 columns only, and read back exactly."""
    cfg = short_config()
    n = cfg.joint_count()
    assert sw.sample_parameters(cfg, 7, 3) == sw.sample_parameters(cfg, 7, 3, n)
    two = sw.sample_parameters(cfg, 7, 3, 2)
    assert list(two) == sw.parameter_columns(2), list(two)
    names = sw.columns(2)
    assert sw.joints_of(names) == 2 and sw.joints_of(sw.columns(n)) == n
    assert [c for c in names if "_j3" in c] == [], names
    per_joint = len(sw.columns(3)) - len(sw.columns(2))
    assert len(sw.columns(n)) == len(names) + (n - 2) * per_joint
    row = {c: 0.25 for c in names}
    row.update(index=4, steps=17, status="ok", message="")
    row.update(limit_joint="joint2", limit_quantity="speed")
    path = tmp_path / sw.SAMPLES_FILE
    path.write_text(",".join(names) + "\n" + sw.format_row(row))
    rows, valid = sw.read_samples(path)
    assert rows == {4: row} and valid == path.stat().st_size, rows
    with pytest.raises(ConfigError, match="columns"):
        sw.read_samples(path, n)


def test_console_summary_gives_both_fractions_and_the_limit_excesses(tmp_path, caplog):
    import logging

    yaml_path = short_yaml(tmp_path, duration=0.2)
    out = tmp_path / "run"
    argv = ["sweep", "--samples", "3", "--out", str(out), "--workers", "1"]
    with caplog.at_level(logging.INFO, logger="drake_ff"):
        assert main([*argv, "--config", str(yaml_path), "--no-plots"]) == 0
    line = next(r.getMessage() for r in caplog.records if "samples (" in r.getMessage())
    summary = json.loads((out / sw.SUMMARY_FILE).read_text())
    within = summary["fraction_within_bound"]
    assert f"worst error {summary['worst_error_rad']:.3g} rad" in line, line
    assert f"{100 * within['whole_run']:.1f} % over the whole run" in line, line
    assert f"{100 * within['after_start']:.1f} % after the start" in line, line
    n = summary["limit_excesses"]["samples"]
    assert f"; {n} above a motor limit (voltage" in line, line
