"""Monte Carlo sweeps of the closed loop, on the local cores or a Dask cluster.

Each sample ``k`` of a sweep with seed ``S`` draws its parameters from
``numpy.random.default_rng([S, k])`` (the distributions of the configuration's
``sweep:`` section, :mod:`drake_ff.config.sweep`), keeps the controller
designed for the nominal motors, and simulates the perturbed system. A
sample's parameters and results therefore depend only on ``(configuration, S,
k)``: the same sweep gives the same rows serially, on several local worker
processes or on a Dask cluster, in any order of completion.

Files in the output folder:

- ``samples.csv``: a plain CSV file, the column names on its first line and
  then one row per finished sample, so that ``pandas.read_csv`` and
  ``csv.DictReader`` read it with their default options. Rows are appended,
  flushed and fsynced as samples finish, so an interrupted sweep loses nothing
  but the samples in flight; a partly written last line is discarded on
  resume. When the sweep completes, the file is rewritten in index order
  (atomically). Timing columns, and only they, start with ``wall_``.
- ``sweep.json``: what the rows belong to: the layout's format number, the
  seed, ``config_sha256`` (it hashes the configuration, the motor file's
  contents, the seed and the format), the configuration, the columns and the
  package versions. Written before the first row. A re-run with the same
  configuration and seed computes only the missing indices; a different
  configuration or seed is refused (unless ``force``), and so is a
  ``samples.csv`` without its ``sweep.json``.
- ``summary.json``: statistics of every metric (mean, std, percentiles), the
  fraction of samples within the error bound, counts, timing and metadata,
  always of exactly the rows of ``samples.csv``: a re-run asking for fewer
  samples than the file holds computes nothing and describes all the rows
  (and says so).
- ``histograms.png``: histograms of the main metrics over the same rows (the
  title says how many diverged or failed samples it cannot show).

Each sample is an ordinary specification (:func:`sample_spec`: the
configuration with the sample's factors on its ``deviations``), built by the
same factories as every run. The per-joint columns are as many as the
model's joints (the motor file's count, :func:`columns`); a file's own
header says how many it holds (:func:`joints_of`).

Link masses and the payload reach the sample's plant by rewriting the URDF's
``<inertial>`` values before parsing (and a payload body welded at the
flange), not as MultibodyPlant parameters in the context. Why: the sample's
diagram is rebuilt anyway (the motor parameters the sweep also varies are
fixed in the matrices of C++ LinearSystems at construction), so setting the
masses with ``Body.SetMass`` in a reused plant's context would save only the
rewrite, a small part of a sample's cost; its dynamics agree with the
rewritten plant's to rounding, not bit for bit, so it would also change the
last digits of every row of an existing samples file. The manual's
performance page has the measured costs.

The one exception to "every file is written atomically" is ``samples.csv``
while a sweep runs: it is appended to row by row on purpose, and each row is
one ``write`` ended by its newline, which is how a partial row is recognised.
"""

from __future__ import annotations

import contextlib
import csv
import dataclasses
import hashlib
import io
import json
import logging
import math
import os
import sys
import time
from pathlib import Path

import numpy as np

from drake_ff.config import LoopSpec, config_from_data, config_to_data
from drake_ff.config.sweep import MOTOR_PARAMETERS, NORMAL_TRUNCATION, Distribution
from drake_ff.errors import ConfigError, DrakeFFError
from drake_ff.files import (
    atomic_savefig,
    atomic_write_json,
    atomic_write_text,
    ensure_dir,
)

log = logging.getLogger("drake_ff")

#: Version of the samples.csv and sweep.json layout (part of the hash), raised
#: whenever the columns or the metadata change, so that a folder written in
#: another layout is refused instead of resumed.
FORMAT = 4
#: Thread-count variables of the BLAS and OpenMP runtimes under numpy.
THREAD_VARIABLES = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")
SAMPLES_FILE, META_FILE, SUMMARY_FILE, HISTOGRAM_FILE = (
    "samples.csv",
    "sweep.json",
    "summary.json",
    "histograms.png",
)


# --------------------------------------------------------------------------
# The columns: per joint, as many as the model has (its motor file's count).


def _joint_cols(prefix: str, n: int, suffix: str = "") -> list[str]:
    return [f"{prefix}_j{j + 1}{suffix}" for j in range(n)]


def parameter_columns(n: int) -> list[str]:
    """The parameter columns of an ``n``-joint model, in drawing order."""
    return (
        [c for name in MOTOR_PARAMETERS for c in _joint_cols(f"{name}_factor", n)]
        + [f"link_mass_factor_{k + 1}" for k in range(n)]
        + ["payload_mass_kg"]
        + _joint_cols("initial_offset", n, "_rad")
        + ["coulomb_friction_factor"]
    )


def metric_columns(n: int) -> list[str]:
    """The result columns of an ``n``-joint model (SI units in the names)."""
    return (
        ["max_error_rad", "max_error_after_start_rad", "rms_error_rad"]
        + _joint_cols("max_error_after_start", n, "_rad")
        + ["max_voltage_V", "max_current_A"]
        # The largest |signal| / motor-file limit over joints and quantities
        # (voltage, current, joint speed; > 1: a limit was exceeded, by that
        # factor).
        + ["limit_ratio", "limit_joint", "limit_quantity"]
        + ["steps", "status", "message"]
    )


#: Columns holding text (the others are numbers).
TEXT_COLUMNS = ("status", "message", "limit_joint", "limit_quantity")
#: Timing columns: the only ones that differ between identical runs.
WALL_COLUMNS = ["wall_sim_s", "wall_sample_s"]


def columns(n: int) -> list[str]:
    """Every column of samples.csv for an ``n``-joint model, in file order."""
    return ["index", *parameter_columns(n), *metric_columns(n), *WALL_COLUMNS]


def joints_of(names) -> int:
    """The joint count a row or a header line was written for (the number
    of its ``initial_offset_j*`` columns)."""
    return sum(
        1 for c in names if c.startswith("initial_offset_j") and c.endswith("_rad")
    )


#: Metrics summarised in summary.json and drawn in the histograms.
SUMMARY_METRICS = (
    "max_error_rad",
    "max_error_after_start_rad",
    "rms_error_rad",
    "max_voltage_V",
    "max_current_A",
    "steps",
)
PERCENTILES = (5, 25, 50, 75, 95, 99)  # not per joint


# --------------------------------------------------------------------------
# Sampling.


def _deviation(rng: np.random.Generator, dist: Distribution, size: int) -> np.ndarray:
    if dist.kind == "uniform":
        return dist.spread * rng.uniform(-1.0, 1.0, size)
    z = rng.standard_normal(size)
    # Truncation by redrawing keeps the shape normal inside +-3 sigma and the
    # stream deterministic (the redraws come from the same generator).
    bad = np.abs(z) > NORMAL_TRUNCATION
    while bad.any():
        z[bad] = rng.standard_normal(int(bad.sum()))
        bad = np.abs(z) > NORMAL_TRUNCATION
    return dist.spread * z


def _motor_spreads(cfg: LoopSpec, n: int) -> dict:
    """Per motor parameter the motor file's relative uncertainty per joint.

    Raises:
        ConfigError: a normal distribution whose 3 sigma of a file's
            uncertainty reaches a factor <= 0.
    """
    motors = cfg.robot.load_motors()
    out = {}
    for name in MOTOR_PARAMETERS:
        u = np.array([m.uncertainty.get(name, 0.0) for m in motors], dtype=float)
        dist = getattr(cfg.sweep, name)
        if dist.spread is None and u.size and dist.reach(float(u.max())) >= 1.0:
            raise ConfigError(
                f"sweep.{name}.spread = null ({dist.kind}) with the motor file's "
                f"uncertainty {u.max():g}: 3 sigma reaches a factor <= 0; "
                "allowed: a uniform distribution or a spread < 1/3"
            )
        out[name] = u if u.size == n else np.zeros(n)
    return out


def sample_parameters(
    cfg: LoopSpec, seed: int, index: int, n: int | None = None
) -> dict:
    """The parameters of sample ``index`` of a sweep with ``seed``.

    Every distribution is drawn for every sample, in the order of
    :func:`parameter_columns`, even with zero spread, so that changing one
    spread leaves the random numbers of the others unchanged. ``n`` is the
    model's joint count (default: the configuration's motor file's).

    Returns:
        A dict of column name to value: relative factors [-], the payload
        [kg] and the initial offsets [rad].
    """
    n = cfg.joint_count() if n is None else n
    sw = cfg.sweep
    rng = np.random.default_rng([int(seed), int(index)])
    out = {}
    spreads = _motor_spreads(cfg, n)
    for name in MOTOR_PARAMETERS:
        dist = getattr(sw, name)
        if dist.spread is None:
            # The motor file's uncertainty per joint: unit draws scaled per
            # joint (the same stream as a number spread, so a file without
            # uncertainties draws exactly factor 1).
            unit = _deviation(
                rng, Distribution(dist.kind, 1.0), n if sw.per_joint else 1
            )
            dev = (unit if sw.per_joint else np.repeat(unit, n)) * spreads[name]
            factors = 1.0 + dev
        else:
            dev = _deviation(rng, dist, n if sw.per_joint else 1)
            factors = 1.0 + (dev if sw.per_joint else np.repeat(dev, n))
        out.update(zip(_joint_cols(f"{name}_factor", n), factors.tolist(), strict=True))
    links = 1.0 + _deviation(rng, sw.link_mass, n)
    out.update({f"link_mass_factor_{k + 1}": float(v) for k, v in enumerate(links)})
    lo, hi = sw.payload_mass
    out["payload_mass_kg"] = float(rng.uniform(lo, hi))
    offsets = _deviation(rng, sw.initial_offset, n)
    out.update(
        zip(_joint_cols("initial_offset", n, "_rad"), offsets.tolist(), strict=True)
    )
    # Drawn last, so that the draws before it are those of format 3.
    out["coulomb_friction_factor"] = float(
        1.0 + _deviation(rng, sw.coulomb_friction, 1)[0]
    )
    return out


# --------------------------------------------------------------------------
# One sample.

_NOMINAL: dict = {}


def _nominal(cfg: LoopSpec, key: str):
    """The nominal motors and design, computed once per worker process."""
    if key not in _NOMINAL:
        from drake_ff.sim.closed_loop import design_for, nominal_motors

        motors = nominal_motors(cfg)
        _NOMINAL.clear()
        _NOMINAL[key] = (motors, design_for(cfg, motors))
    return _NOMINAL[key]


def sample_spec(cfg: LoopSpec, params: dict) -> LoopSpec:
    """The specification of one sample: ``cfg`` with the sample's deviations.

    The sample's factors multiply the configuration's own mismatch factors,
    its payload adds to ``deviations.payload.mass`` and its offsets to
    ``simulation.initial_offset``: the sample is an ordinary specification,
    built by the same factories as every other run.
    """
    n = joints_of(params)
    m = cfg.deviations.mismatch
    mismatch = {}
    for name in MOTOR_PARAMETERS:
        factors = np.array([params[c] for c in _joint_cols(f"{name}_factor", n)])
        mismatch[f"{name}_scale"] = (m.per_joint(f"{name}_scale", n) * factors).tolist()
    dev = cfg.deviations
    payload = dev.payload
    if cfg.robot.plant == "arm":
        links = np.array([params[f"link_mass_factor_{k + 1}"] for k in range(n)])
        mismatch["mass_scale"] = (m.per_joint("mass_scale", n) * links).tolist()
        payload = dataclasses.replace(
            payload, mass=payload.mass + params["payload_mass_kg"]
        )
    offsets = np.array([params[c] for c in _joint_cols("initial_offset", n, "_rad")])
    base = cfg.simulation.initial_offset
    if base is not None:
        offsets = offsets + np.asarray(base, dtype=float)
    friction = dev.friction
    factor = params.get("coulomb_friction_factor", 1.0)
    if factor != 1.0:
        friction = dataclasses.replace(
            friction, coulomb_scale=friction.coulomb_scale * factor
        )
    return dataclasses.replace(
        cfg,
        deviations=dataclasses.replace(
            dev,
            mismatch=dataclasses.replace(m, **mismatch),
            payload=payload,
            friction=friction,
        ),
        simulation=dataclasses.replace(cfg.simulation, initial_offset=offsets.tolist()),
    )


def run_sample(cfg_data: dict, seed: int, index: int) -> dict:
    """Simulates sample ``index`` of a sweep; returns its row (column -> value).

    A top-level function of plain arguments, so that worker processes and
    Dask workers can import and call it. A sample that diverges (leaves the
    envelope of :class:`drake_ff.sim.guard.DivergenceGuard`, checked after
    every integrator step, so a run stops within one step of leaving it) or
    whose simulation fails is recorded with its status and message, not
    raised. ``limit_*`` say which joint came closest to (or beyond) which of
    its motor's limits, and by what factor.
    """
    from drake_ff.sim.closed_loop import build_closed_loop, collect, make_simulator
    from drake_ff.sim.guard import DivergenceGuard

    start = time.perf_counter()
    cfg = config_from_data(cfg_data, source="sweep configuration")
    key = config_hash(cfg, seed)
    motors, design = _nominal(cfg, key)
    params = sample_parameters(cfg, seed, index, len(motors))
    row = {"index": int(index), **params}
    status, message, sim_s, res = "ok", "", math.nan, None
    simulated = motors
    try:
        sample = sample_spec(cfg, params)
        loop = build_closed_loop(sample, design=design, with_load_torque=False)
        simulated = loop.plant_motors
        simulator = make_simulator(loop, sample)
        guard = DivergenceGuard(loop)
        simulator.set_monitor(guard)
        t0 = time.perf_counter()
        simulator.Initialize()
        simulator.AdvanceTo(cfg.simulation.duration)
        if guard.stop is not None:
            status, message = "diverged", guard.stop["message"]
        sim_s = time.perf_counter() - t0
        res = collect(loop, simulator.get_context())
        res.steps = simulator.get_num_steps_taken()
    except (RuntimeError, ValueError, DrakeFFError) as e:
        status, message = "failed", f"{type(e).__name__}: {e}".splitlines()[0]
    row.update(_metrics(res, len(motors)))
    row.update(_limit_excess(res, simulated))
    row.update({"status": status, "message": message})
    row["wall_sim_s"] = sim_s
    row["wall_sample_s"] = time.perf_counter() - start
    return row


def _limit_excess(res, motors) -> dict:
    """The largest ratio of a logged signal to its motor-file limit."""
    none = {"limit_ratio": math.nan, "limit_joint": "", "limit_quantity": ""}
    if res is None or res.t.size == 0:
        return none
    G = np.array(motors.column("gear_ratio"))
    pairs = {
        "voltage": (res.voltage, np.array(motors.column("voltage_limit"))),
        "current": (res.current, np.array(motors.column("current_limit"))),
        "speed": (res.qd, np.array(motors.column("speed_limit")) / G),
    }
    best = (-1.0, "", "")
    for name, (x, lim) in pairs.items():
        ratio = np.max(np.abs(x), axis=0) / lim
        j = int(np.argmax(ratio))
        if np.isfinite(ratio[j]) and ratio[j] > best[0]:
            best = (float(ratio[j]), motors[j].name, name)
    if best[0] < 0:
        return none
    return {"limit_ratio": best[0], "limit_joint": best[1], "limit_quantity": best[2]}


def _metrics(res, n: int) -> dict:
    nan = math.nan
    if res is None or res.t.size == 0:
        out = {c: nan for c in metric_columns(n) if c not in ("status", "message")}
        out["steps"] = 0
        return out
    s = res.summary()
    late = s["max_abs_tracking_error_after_start"] or [nan] * n
    out = {
        "max_error_rad": max(s["max_abs_tracking_error"]),
        "max_error_after_start_rad": max(late),
        "rms_error_rad": max(s["rms_tracking_error"]),
        "max_voltage_V": max(s["max_abs_voltage"]),
        "max_current_A": max(s["max_abs_current"]),
        "steps": int(res.steps),
    }
    out.update(zip(_joint_cols("max_error_after_start", n, "_rad"), late, strict=True))
    return {k: (float(v) if k != "steps" else v) for k, v in out.items()}


# --------------------------------------------------------------------------
# The samples file.


def config_hash(cfg: LoopSpec, seed: int) -> str:
    """sha256 of the configuration, the motor and model files' bytes, the seed
    and FORMAT."""
    robot = cfg.robot.resolve()
    motor_path = robot.motor_path
    try:
        motor_bytes = motor_path.read_bytes() + robot.model_path.read_bytes()
    except OSError as e:
        raise ConfigError(f"motor file '{motor_path}' cannot be read: {e}") from None
    text = json.dumps(
        {
            "format": FORMAT,
            "seed": int(seed),
            "config": config_to_data(cfg),
            "motor_file_sha256": hashlib.sha256(motor_bytes).hexdigest(),
        },
        sort_keys=True,
    )
    return hashlib.sha256(text.encode()).hexdigest()


def sweep_identity(cfg: LoopSpec, seed: int) -> dict:
    """What a samples file belongs to: format, seed and configuration hash."""
    return {
        "format": FORMAT,
        "seed": int(seed),
        "config_sha256": config_hash(cfg, seed),
    }


def _sidecar(cfg: LoopSpec, identity: dict) -> dict:
    from drake_ff.files import package_versions

    return {
        **identity,
        "samples_file": SAMPLES_FILE,
        "columns": columns(cfg.joint_count()),
        "package_versions": package_versions(),
        "config": config_to_data(cfg),
    }


def _cell(value) -> str:
    if isinstance(value, bool):
        return str(value)
    if isinstance(value, float):
        # repr round-trips a float exactly, so a resumed sweep reads back the
        # very numbers an uninterrupted one holds.
        return repr(value)
    return str(value)


def format_row(row: dict) -> str:
    """One CSV line (with its newline) of a row dict, in :func:`columns` order."""
    buf = io.StringIO()
    cells = [_cell(row[c]) for c in columns(joints_of(row))]
    csv.writer(buf, lineterminator="\n").writerow(cells)
    return buf.getvalue()


def _parse(fields: list[str], names: list[str]) -> dict:
    row = {}
    for c, v in zip(names, fields, strict=True):
        if c in ("index", "steps"):
            row[c] = int(v)
        elif c in TEXT_COLUMNS:
            row[c] = v
        else:
            row[c] = float(v)
    return row


def read_samples(path, n: int | None = None) -> tuple[dict, int]:
    """The complete rows of a samples file and the length of its valid prefix.

    Args:
        path: the samples.csv.
        n: the joint count its columns must be for (default: the count its
            first line names).

    Returns:
        ``(rows, valid_bytes)``: rows by index (the first occurrence wins), and
        the byte length up to the end of the last complete, parseable row.

    Raises:
        ConfigError: the file's first line is not this version's column names.
    """
    data = Path(path).read_bytes()
    lines = data.split(b"\n")
    header = lines[0].decode(errors="replace")
    names = columns(joints_of(header.split(",")) if n is None else n)
    if len(lines) < 2 or header != ",".join(names):
        raise ConfigError(
            f"'{path}' does not have this version's columns (its first line is "
            f"{lines[0][:60].decode(errors='replace')!r}...); allowed: a samples "
            "file written by this drake-ff version (or --force to start over)"
        )
    rows, valid = {}, len(lines[0]) + 1
    # The element after the last newline is a partly written row (or empty).
    for raw in lines[1:-1]:
        try:
            (fields,) = list(csv.reader([raw.decode()]))
            row = _parse(fields, names)
        except (ValueError, UnicodeDecodeError):
            break
        rows.setdefault(row["index"], row)
        valid += len(raw) + 1
    return rows, valid


def _check_identity(out: Path, identity: dict) -> None:
    """Refuses a folder whose sweep.json names another format, seed or config."""
    path = out / META_FILE
    samples = out / SAMPLES_FILE
    with open(samples, "rb") as f:
        first = f.readline()
    if first.startswith(b"# drake-ff sweep samples"):
        raise ConfigError(
            f"'{samples}' is in drake-ff 0.1.0's layout (its metadata in a first "
            f"comment line; now in {META_FILE}); allowed: --force to start over, "
            "or another --out"
        )
    if not path.exists():
        raise ConfigError(
            f"'{out / SAMPLES_FILE}' has no {META_FILE} beside it, so it cannot "
            "be told apart from another sweep's samples; allowed: --force to start "
            "over, or another --out"
        )
    try:
        found = json.loads(path.read_text(encoding="utf-8"))
        found = {k: found[k] for k in identity if not k.startswith("_")}
    except (OSError, ValueError, KeyError, TypeError) as e:
        raise ConfigError(
            f"'{path}' cannot be read ({e}); allowed: a {META_FILE} written by "
            "drake-ff sweep, --force to start over, or another --out"
        ) from None
    if found != {k: v for k, v in identity.items() if not k.startswith("_")}:
        raise ConfigError(
            f"'{out}' belongs to another sweep: its {META_FILE} has "
            f"{_what_differs(path, found, identity)}; allowed: the same "
            "configuration and seed to resume, --force to start over, or another "
            "--out"
        )


def _leaf_items(data, prefix=""):
    if isinstance(data, dict):
        for k, v in data.items():
            yield from _leaf_items(v, f"{prefix}.{k}" if prefix else k)
    else:
        yield prefix, data


def _what_differs(path: Path, found: dict, identity: dict) -> str:
    """The format, the seed, or the configuration's fields that differ (the
    configuration's hash also covers the seed and the robot's files)."""
    if found["format"] != identity["format"]:
        return f"format {found['format']!r} (this run: {identity['format']!r})"
    if found["seed"] != identity["seed"]:
        return f"seed {found['seed']!r} (this run: {identity['seed']!r})"
    try:
        stored = dict(_leaf_items(json.loads(path.read_text())["config"]))
    except (OSError, ValueError, KeyError, TypeError):
        stored = None
    mine = dict(_leaf_items(identity.get("_config", {})))
    if stored is not None and mine:
        fields = [
            f"{k} {stored.get(k)!r} (this run: {mine.get(k)!r})"
            for k in sorted(set(stored) | set(mine))
            if stored.get(k) != mine.get(k)
        ]
        if fields:
            return (
                "another configuration: "
                + ", ".join(fields[:5])
                + (f" (+{len(fields) - 5} more)" if len(fields) > 5 else "")
            )
    return (
        "the same configuration but other motor or model file contents "
        f"(config_sha256 {found['config_sha256'][:12]}..., this run "
        f"{identity['config_sha256'][:12]}...)"
    )


def _open_samples(out: Path, cfg: LoopSpec, identity: dict, force: bool) -> dict:
    """Prepares samples.csv for appending; returns the rows already done."""
    path = out / SAMPLES_FILE
    if force or not path.exists():
        # The sidecar first: a samples file never exists without the record of
        # what its rows belong to.
        atomic_write_json(out / META_FILE, _sidecar(cfg, identity))
        atomic_write_text(path, ",".join(columns(cfg.joint_count())) + "\n")
        return {}
    _check_identity(out, identity | {"_config": config_to_data(cfg)})
    rows, valid = read_samples(path, cfg.joint_count())
    if valid < path.stat().st_size:
        # Drop a row cut short by an interruption; it is computed again.
        os.truncate(path, valid)
    return rows


# --------------------------------------------------------------------------
# Running a sweep.


def _local_results(cfg_data, seed, indices, workers: int):
    """Yields rows as local worker processes finish them (any order)."""
    if workers <= 1:
        for k in indices:
            yield run_sample(cfg_data, seed, k)
        return
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, as_completed

    # spawn: a fresh interpreter per worker; forking a process that holds
    # Drake's threads and caches is not safe.
    pool = ProcessPoolExecutor(
        max_workers=workers, mp_context=multiprocessing.get_context("spawn")
    )
    try:
        # The workers are spawned during the submissions, and inherit this
        # environment.
        with _single_threaded_libraries():
            futures = [pool.submit(run_sample, cfg_data, seed, k) for k in indices]
        for fut in as_completed(futures):
            yield fut.result()
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


@contextlib.contextmanager
def _single_threaded_libraries():
    """Sets the BLAS/OpenMP thread counts to 1 (unless the user set them).

    Each sample is a small serial computation and the parallelism is one
    process per core, so a BLAS thread pool per worker could only compete
    with the other workers for the same cores. Dask's nanny sets the same
    variables for its workers.
    """
    saved = {k: os.environ.get(k) for k in THREAD_VARIABLES}
    for k in THREAD_VARIABLES:
        os.environ.setdefault(k, "1")
    try:
        yield
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def _dask_results(cfg_data, seed, indices, address: str):
    """Yields rows as the Dask cluster at ``address`` finishes them."""
    try:
        from dask.distributed import Client, as_completed
    except ImportError:
        raise ConfigError(
            "--scheduler needs dask.distributed; allowed: install it "
            "(pip install 'dask[distributed]') or run without --scheduler"
        ) from None
    try:
        client = Client(address, timeout=10)
    except (OSError, TimeoutError) as e:
        raise ConfigError(
            f"scheduler = {address!r} cannot be reached ({e}); allowed: the address "
            "of a running dask scheduler, e.g. tcp://127.0.0.1:8786"
        ) from None
    try:
        futures = client.map(
            run_sample,
            [cfg_data] * len(indices),
            [seed] * len(indices),
            list(indices),
            pure=False,
        )
        for fut in as_completed(futures):
            yield fut.result()
    finally:
        client.close()


def run_sweep(
    cfg: LoopSpec,
    *,
    samples: int,
    seed: int,
    out,
    workers: int | None = None,
    scheduler: str | None = None,
    force: bool = False,
    progress: bool | None = None,
    plots: bool = True,
) -> dict:
    """Runs (or completes) a sweep: samples.csv, sweep.json, summary.json.

    Args:
        cfg: the configuration (its ``sweep:`` section gives the distributions).
        samples: number of samples N (indices 0..N-1), >= 1. Rows of a
            larger earlier run in ``out`` are kept and summarised with them.
        seed: the sweep's seed (>= 0).
        out: the output folder.
        workers: local worker processes (default: the machine's cores); 1
            runs in this process. Ignored with ``scheduler``.
        scheduler: address of a Dask scheduler; the samples then run there.
        force: start over even when ``out`` holds another sweep's samples.
        progress: draw a tqdm bar on stderr; default only when stderr is a
            terminal.
        plots: write the histograms.

    Returns:
        The summary (also written to ``out/summary.json``).

    Raises:
        ConfigError: bad arguments, a bad ``sweep:`` section, or ``out``
            holding another configuration's or seed's samples (without force).
    """
    for name, value, low in (("samples", samples, 1), ("seed", seed, 0)):
        if isinstance(value, bool) or not isinstance(value, int) or value < low:
            raise ConfigError(f"{name} = {value!r}; allowed: a whole number >= {low}")
    if workers is None:
        workers = os.cpu_count() or 1
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ConfigError(f"workers = {workers!r}; allowed: a whole number >= 1")
    cfg.validate()
    from drake_ff.config import Piecewise

    if isinstance(cfg.trajectory, Piecewise):
        raise ConfigError(
            "trajectory = !Piecewise: a Drake polynomial given through the Python "
            "API cannot be sent to sweep workers; allowed: a trajectory from the "
            "configuration (e.g. !CsvFile of its samples)"
        )
    n = cfg.joint_count()
    out = ensure_dir(out)
    identity = sweep_identity(cfg, seed)
    rows = _open_samples(out, cfg, identity, force)
    missing = [k for k in range(samples) if k not in rows]
    beyond = sorted(k for k in rows if k >= samples)
    if beyond:
        # The summary and the figures describe the file's rows, never a subset
        # of them: a summary of 5 beside a file of 20 reads as the file's.
        log.warning(
            "%s already holds %d samples, %d more than --samples %d asks for; "
            "they are kept, and summary.json and %s describe all %d rows",
            out / SAMPLES_FILE,
            len(rows),
            len(beyond),
            samples,
            HISTOGRAM_FILE,
            len(rows) + len(missing),
        )
    cfg_data = config_to_data(cfg)
    if progress is None:
        progress = sys.stderr.isatty()
    from tqdm import tqdm

    bar = tqdm(
        total=samples,
        initial=samples - len(missing),
        desc="sweep",
        unit="sample",
        file=sys.stderr,
        disable=not progress,
    )
    start = time.perf_counter()
    if scheduler:
        results = _dask_results(cfg_data, seed, missing, scheduler)
    else:
        results = _local_results(
            cfg_data, seed, missing, min(workers, max(len(missing), 1))
        )
    try:
        with open(out / SAMPLES_FILE, "a", encoding="utf-8", newline="") as f:
            for row in results:
                f.write(format_row(row))
                f.flush()
                os.fsync(f.fileno())
                rows[row["index"]] = row
                bar.update(1)
    finally:
        bar.close()
    wall = time.perf_counter() - start
    ordered = [rows[k] for k in sorted(rows)]
    atomic_write_text(
        out / SAMPLES_FILE,
        ",".join(columns(n)) + "\n" + "".join(format_row(r) for r in ordered),
    )
    summary = summarize(
        ordered,
        cfg,
        seed=seed,
        extra={
            "computed_now": len(missing),
            "wall_total_s": wall,
            "workers": None if scheduler else workers,
            "scheduler": scheduler,
        },
    )
    summary["requested_samples"] = samples
    if beyond:
        summary["note"] = (
            f"--samples {samples} asked for fewer samples than {SAMPLES_FILE} "
            f"holds; this summary describes all {len(ordered)} of its rows"
        )
    if plots:
        summary["plots"] = [HISTOGRAM_FILE] if _histograms(ordered, out) else []
    atomic_write_json(out / SUMMARY_FILE, summary)
    return summary


def _stats(values: np.ndarray) -> dict:
    if values.size == 0:
        return {"count": 0}
    out = {
        "count": int(values.size),
        "mean": float(np.mean(values)),
        "std": float(np.std(values)),
        "min": float(np.min(values)),
        "max": float(np.max(values)),
    }
    for p in PERCENTILES:
        out[f"p{p}"] = float(np.percentile(values, p))
    return out


def _excess_counts(ok: list[dict]) -> dict:
    """How many samples exceeded a motor-file limit, per quantity (the one
    closest to or beyond its limit of each sample: ``limit_ratio > 1``)."""
    out = {"samples": 0, "voltage": 0, "current": 0, "speed": 0}
    for r in ok:
        ratio = r.get("limit_ratio")
        if isinstance(ratio, float) and ratio > 1.0:
            out["samples"] += 1
            out[r["limit_quantity"]] = out.get(r["limit_quantity"], 0) + 1
    return out


def summarize(rows: list[dict], cfg: LoopSpec, *, seed: int, extra=None) -> dict:
    """Statistics of a sweep's rows (the summary.json content)."""
    from drake_ff.files import run_metadata

    ok = [r for r in rows if r["status"] == "ok"]
    bound = cfg.simulation.error_bound
    metrics = {
        m: _stats(np.array([r[m] for r in ok], dtype=float)) for m in SUMMARY_METRICS
    }

    def fraction(key):
        if not rows:
            return None
        return sum(1 for r in ok if r[key] <= bound) / len(rows)

    walls = np.array([r["wall_sample_s"] for r in rows], dtype=float)
    return {
        "samples": len(rows),
        "seed": int(seed),
        "config_sha256": config_hash(cfg, seed),
        "status_counts": {
            s: sum(1 for r in rows if r["status"] == s)
            for s in ("ok", "diverged", "failed")
        },
        "error_bound_rad": bound,
        "worst_error_rad": max(
            (r["max_error_rad"] for r in ok if math.isfinite(r["max_error_rad"])),
            default=None,
        ),
        "limit_excesses": _excess_counts(ok),
        "verdict": {
            "ok": bool(
                rows
                and len(ok) == len(rows)
                and all(r["max_error_rad"] <= bound for r in ok)
                and _excess_counts(ok)["samples"] == 0
            ),
            "bound_rad": bound,
            "note": "ok when every sample ran, met the bound over the whole run "
            "and exceeded no motor limit",
        },
        "fraction_within_bound": {
            "after_start": fraction("max_error_after_start_rad"),
            "whole_run": fraction("max_error_rad"),
            "note": "fraction of all samples (diverged and failed ones count as "
            "outside) whose largest tracking error over all joints is <= the bound",
        },
        "metrics": metrics,
        "wall": {
            **{k: v for k, v in (extra or {}).items()},
            "per_sample_s": _stats(walls[np.isfinite(walls)]),
        },
        "metadata": run_metadata(cfg),
    }


def histogram_title(rows: list[dict]) -> str:
    """The histograms' title: how many samples they show and how many not."""
    ok = sum(1 for r in rows if r["status"] == "ok")
    left = [
        f"{n} {s}"
        for s in ("diverged", "failed")
        if (n := sum(1 for r in rows if r["status"] == s))
    ]
    title = f"{len(rows)} samples"
    if left:
        title += f": {ok} shown, {' and '.join(left)} not shown (no finite metrics)"
    return title


def _histograms(rows: list[dict], out: Path) -> bool:
    ok = [r for r in rows if r["status"] == "ok"]
    if not ok:
        return False
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = (
        ("max_error_rad", "max |tracking error| [rad]"),
        ("max_error_after_start_rad", "max |tracking error|, t >= 0.1 s [rad]"),
        ("max_voltage_V", "max |voltage| [V]"),
        ("max_current_A", "max |current| [A]"),
    )
    fig, axes = plt.subplots(2, 2, figsize=(9, 6.5))
    for ax, (key, label) in zip(axes.ravel(), names, strict=True):
        ax.hist([r[key] for r in ok], bins=min(40, max(5, len(ok) // 5)))
        ax.set_xlabel(label)
        ax.set_ylabel("samples")
    fig.suptitle(histogram_title(rows))
    fig.tight_layout()
    atomic_savefig(fig, out / HISTOGRAM_FILE, dpi=100)
    plt.close(fig)
    return True


def comparable(rows) -> list[tuple]:
    """Rows as exact strings without their wall_ columns, sorted by index.

    For determinism checks: the cells are the file's own text (floats by
    repr), so NaN of a failed sample compares equal to itself.
    """
    items = list(rows.values() if isinstance(rows, dict) else rows)
    if not items:
        return []
    keep = [c for c in columns(joints_of(items[0])) if not c.startswith("wall_")]
    return [
        tuple(_cell(r[c]) for c in keep)
        for r in sorted(items, key=lambda r: r["index"])
    ]
