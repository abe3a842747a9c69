"""The manual's measured tables: one script runs them, one fragment per table.

Run from the repository's root::

    .venv/bin/python docs/measure.py                 # every table
    .venv/bin/python docs/measure.py --only paper    # one job (or fragment)
    .venv/bin/python docs/measure.py --workers 2     # sweep and tune processes

Each job runs through drake_ff's public Python API (or its command line, for
``drake-ff tune``) and writes ``docs/measured/NAME.md`` as soon as its table
is computed: a stamp line (drake_ff's version, the git commit, pydrake's and
Python's versions, the machine, the date, the run time and the exact command
and configuration), then the table. The manual's pages include the fragments
(```` ```{include} measured/NAME.md ``` ````); no page types a measured figure.
``--only`` reruns single jobs (a fragment's name selects its job), so a
changed default regenerates only the tables it moves.
"""

from __future__ import annotations

import argparse
import datetime
import importlib.metadata
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "docs" / "measured"
sys.path.insert(0, str(ROOT))
os.environ.setdefault("MPLBACKEND", "Agg")

import numpy as np  # noqa: E402

#: Sample counts: small where a page only needs an illustration (each
#: fragment's stamp says its count).
SERVO_SEEDS = 20
NOMINAL_SEEDS = 5
SWEEP_SAMPLES = 300
SWEEP_SEED = 1


# --- the stamp ------------------------------------------------------------------


def cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def git_commit() -> str:
    try:
        sha = subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"],
            cwd=ROOT,
            capture_output=True,
            text=True,
            check=True,
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--", "drake_ff", "models", "examples"],
            cwd=ROOT,
            capture_output=True,
            text=True,
            check=True,
        ).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "git unknown"
    return f"git {sha}" + (", drake_ff/models/examples modified" if dirty else "")


def stamp(name: str, seconds: float, what: str) -> str:
    import drake_ff

    try:
        pydrake = importlib.metadata.version("drake")
    except importlib.metadata.PackageNotFoundError:
        pydrake = "unknown"
    machine = (
        f"{cpu_model()} ({os.cpu_count()} cores, {platform.system()} "
        f"{platform.release()}, {platform.machine()})"
    )
    return (
        f"*Measured with drake_ff {drake_ff.__version__} ({git_commit()}), "
        f"pydrake {pydrake}, Python {platform.python_version()} on {machine}, "
        f"{datetime.date.today().isoformat()}, in {seconds:.0f} s: "
        f"`python docs/measure.py --only {name}`; {what}.*"
    )


def write_fragment(name: str, seconds: float, what: str, body: str) -> Path:
    """Writes ``docs/measured/NAME.md`` atomically: the stamp, then ``body``."""
    OUT.mkdir(parents=True, exist_ok=True)
    text = stamp(name, seconds, what) + "\n\n" + body.rstrip() + "\n"
    fd, tmp = tempfile.mkstemp(dir=OUT, prefix=f".{name}.", suffix=".tmp")
    with os.fdopen(fd, "w") as f:
        f.write(text)
    os.replace(tmp, OUT / f"{name}.md")
    print(f"wrote docs/measured/{name}.md ({seconds:.0f} s)", flush=True)
    return OUT / f"{name}.md"


def table(head: list[str], rows: list[list]) -> str:
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


def g(x, digits: int = 2) -> str:
    """An error [rad] (two significant digits), "diverged" for None or inf."""
    if x is None or not np.isfinite(x):
        return "diverged"
    return f"{x:.{digits}g}" if abs(x) >= 0.1 else f"{x:.{digits - 1}e}"


def f1(x) -> str:
    return "-" if x is None else f"{x:.1f}"


def f2(x) -> str:
    return "-" if x is None else f"{x:.2f}"


class Clock:
    def __init__(self):
        self.start = time.perf_counter()

    def __call__(self) -> float:
        return time.perf_counter() - self.start


# --- the jobs -------------------------------------------------------------------


def _configs():
    from drake_ff.config import load_config, replace
    from drake_ff.studies.paper import PAPER_PRESET

    cfg = load_config()
    return {
        "robust": cfg,
        "0.1.0": replace(cfg, **{"controller.preset": PAPER_PRESET}),
    }


def job_paper(args):
    """The paper's two scenarios, per joint, the default and the 0.1.0 design."""
    from drake_ff.sim.closed_loop import design_for, nominal_motors, simulate
    from drake_ff.studies import paper

    clock = Clock()
    configs = _configs()
    runs = {}
    for label, cfg in configs.items():
        if hasattr(paper, "run_scenarios"):
            _, _, res = paper.run_scenarios(cfg)
        else:  # before the paper study's run_scenarios
            motors = nominal_motors(cfg)
            design = design_for(cfg, motors)
            res = {
                "no-load": simulate(paper.without_arm(cfg)),
                "paper": simulate(cfg, design=design),
            }
        runs[label] = {k: r.summary() for k, r in res.items()}
    r, o = runs["robust"], runs["0.1.0"]
    rows = []
    for j in range(len(r["paper"]["max_abs_tracking_error"])):
        rows.append(
            [
                j + 1,
                g(r["no-load"]["max_abs_tracking_error"][j]),
                g(r["paper"]["max_abs_tracking_error"][j]),
                g(r["paper"]["max_abs_tracking_error_after_start"][j]),
                f1(r["paper"]["max_abs_voltage"][j]),
                f2(r["paper"]["max_abs_current"][j]),
                g(o["paper"]["max_abs_tracking_error"][j]),
                f2(o["paper"]["max_abs_current"][j]),
            ]
        )
    head = [
        "joint",
        "max abs error, no load [rad]",
        "max abs error, with load [rad]",
        "after t >= 0.1 s [rad]",
        "max abs voltage [V]",
        "max abs current [A]",
        "0.1.0 design, with load [rad]",
        "0.1.0 design: max abs current [A]",
    ]
    write_fragment(
        "paper",
        clock(),
        "the no-load and paper scenarios of `drake-ff paper` (default "
        "configuration; the 0.1.0 columns: preset `paper-rotor-only`)",
        table(head, rows),
    )


def job_certificate(args):
    """The robustness certificate of both designs (`drake-ff design`)."""
    from drake_ff.output import paper_report
    from drake_ff.sim.certificate import certificate_for
    from drake_ff.sim.closed_loop import design_for, nominal_motors

    clock = Clock()
    certs = {}
    for label, cfg in _configs().items():
        motors = nominal_motors(cfg)
        key = "robust" if label == "robust" else "paper-rotor-only"
        certs[key] = certificate_for(
            cfg, design_for(cfg, motors), motors, linearize=False
        )
    t = paper_report.certificate_table(certs)

    def cell(x):
        return f"{x:.3g}" if isinstance(x, float) else str(x)

    rows = [[cell(x) for x in row] for row in t["rows"]]
    write_fragment(
        "certificate",
        clock(),
        "`drake-ff design` and `drake-ff design --config "
        "examples/paper_rotor_only.yaml` (the table `drake-ff paper` writes "
        "into its report)",
        table(t["columns"], rows),
    )


def job_compare(args):
    """Every controller on the paper scenario, both designs."""
    from drake_ff.studies.compare import compare

    clock = Clock()
    rows = []
    data = {label: compare(cfg)[0] for label, cfg in _configs().items()}
    names = [e["name"] for e in data["robust"]["controllers"]]
    for name in names:
        for label, d in data.items():
            e = next(e for e in d["controllers"] if e["name"] == name)
            m = e["metrics"]
            rows.append(
                [
                    name,
                    label,
                    g(e["max_error_rad"]),
                    g(max(m["max_abs_tracking_error_after_start"])),
                    f1(max(m["max_abs_voltage"])),
                    f2(max(m["max_abs_current"])),
                    f"{sum(m['electrical_energy_j']):.1f}",
                    e["operations_per_update"]["total"],
                    f"{1e6 * e['update_time_s']['seconds']:.2g} us",
                ]
            )
    head = [
        "controller",
        "design",
        "max error [rad]",
        "after t >= 0.1 s [rad]",
        "max abs v [V]",
        "max abs i [A]",
        "energy [J]",
        "operations per update",
        "update time",
    ]
    write_fragment(
        "compare_ideal",
        clock(),
        "`drake-ff compare --out DIR --presets robust,paper-rotor-only` (its "
        "comparison.json; update time: the minimum over 5 batches of 2000 "
        "`CalcOutput` calls, an order of magnitude only)",
        table(head, rows),
    )


def job_compare_realistic(args):
    """Every controller on the realistic servo."""
    from drake_ff.config import load_config
    from drake_ff.config.bounds import PAPER_BOUND
    from drake_ff.sim.closed_loop import nominal_motors
    from drake_ff.studies.compare import compare_realistic

    clock = Clock()
    cfg = load_config()
    vlim = np.array(nominal_motors(cfg).column("voltage_limit"))
    data, _ = compare_realistic(cfg)
    rows = []
    for e in data["controllers"]:
        m = e["metrics"]
        v = np.array(m.get("max_abs_voltage") or [np.nan])
        clipped = int(np.sum(v >= vlim * (1 - 1e-6))) if v.size == vlim.size else 0
        vtext = f1(float(np.max(v)))
        if clipped:
            vtext += f" (at the limit on {clipped} joint{'s' if clipped > 1 else ''})"
        rows.append(
            [
                e["name"],
                g(e["max_error_rad"]),
                vtext,
                f2(max(m.get("max_abs_current") or [np.nan])),
                "yes" if e["max_error_rad"] <= PAPER_BOUND else "no",
            ]
        )
    head = [
        "controller",
        "max abs error [rad]",
        "max abs voltage [V]",
        "max abs current [A]",
        f"within {PAPER_BOUND:g} rad",
    ]
    write_fragment(
        "compare_realistic",
        clock(),
        "`drake-ff compare --scenario realistic --out DIR` (noise seed 0, worst joint)",
        table(head, rows),
    )


def job_servo(args):
    """The realistic servo: nominal per-joint figures and a seed spread."""
    from drake_ff.config import load_config
    from drake_ff.sim.closed_loop import design_for, nominal_motors
    from drake_ff.studies import servo
    from drake_ff.studies.robustness import run_case

    clock = Clock()
    cfg = load_config()
    design = design_for(cfg)
    motors = nominal_motors(cfg)
    names = [m.name for m in motors]
    vlim = motors.column("voltage_limit")
    ilim = motors.column("current_limit")
    ideal = run_case(cfg, design=design).summary
    seeds = servo.seed_study(cfg, seeds=range(SERVO_SEEDS), design=design)
    runs = [r for r in seeds["runs"] if not r["diverged"]]
    first = [r for r in runs if r["seed"] < NOMINAL_SEEDS]
    worst = {
        k: np.max([r[k] for r in first], axis=0)
        for k in ("max_error_per_joint_rad", "max_abs_voltage_v", "max_abs_current_a")
    }
    rows = [
        ["ideal: max abs error [rad]"]
        + [g(x, 3) for x in ideal["max_abs_tracking_error"]],
        [f"realistic, worst of {len(first)} seeds: max abs error [rad]"]
        + [g(x, 3) for x in worst["max_error_per_joint_rad"]],
        ["ideal: max abs voltage [V]"] + [f1(x) for x in ideal["max_abs_voltage"]],
        ["realistic: max abs voltage [V] (limit)"]
        + [
            f"{x:.1f} ({lim:g})"
            for x, lim in zip(worst["max_abs_voltage_v"], vlim, strict=True)
        ],
        ["ideal: max abs current [A]"] + [f2(x) for x in ideal["max_abs_current"]],
        ["realistic: max abs current [A] (limit)"]
        + [
            f"{x:.2f} ({lim:g})"
            for x, lim in zip(worst["max_abs_current_a"], ilim, strict=True)
        ],
    ]
    write_fragment(
        "servo_nominal",
        clock(),
        "`drake-ff compare --scenario realistic --study seeds --out DIR` "
        f"(default design, examples/realistic.yaml's servo, noise seeds 0-"
        f"{NOMINAL_SEEDS - 1}; ideal: the paper run)",
        table([""] + names, rows),
    )

    def spread(values, fmt):
        v = np.asarray(values, dtype=float)
        return f"{fmt(v.min())}-{fmt(v.max())} ({fmt(float(np.median(v)))})"

    err = np.array([r["max_error_per_joint_rad"] for r in runs])
    cur = np.array([r["max_abs_current_a"] for r in runs])
    over = (cur > np.array(ilim)).sum(axis=0)
    rows = [
        ["max abs error [rad]"]
        + [spread(err[:, j], lambda x: g(x, 3)) for j in range(len(names))],
        ["max abs current [A]"]
        + [spread(cur[:, j], lambda x: f"{x:.2f}") for j in range(len(names))],
        ["seeds over the current limit"] + [int(x) for x in over],
    ]
    write_fragment(
        "servo_seeds",
        clock(),
        f"the realistic servo (examples/realistic.yaml, default design) for "
        f"noise seeds 0-{SERVO_SEEDS - 1} ({seeds['diverged']} diverged): "
        "min-max (median) over the seeds",
        table([f"{len(runs)} seeds"] + names, rows),
    )


def job_servo_budget(args):
    """The realistic servo's effect budget."""
    from drake_ff.config import load_config
    from drake_ff.sim.closed_loop import nominal_motors
    from drake_ff.studies import servo
    from drake_ff.studies.compare import format_budget

    clock = Clock()
    cfg = load_config()
    names = [m.name for m in nominal_motors(cfg)]
    text = format_budget(servo.effect_budget(cfg), names)
    write_fragment(
        "servo_budget",
        clock(),
        "`drake-ff compare --scenario realistic --study budget --out DIR` "
        "(its DIR/budget.md; max abs tracking error per joint [rad], noise seed 0)",
        text,
    )


def job_servo_friction(args):
    """The plant's friction against the feedforward's."""
    from drake_ff.config import load_config
    from drake_ff.sim.closed_loop import nominal_motors
    from drake_ff.studies import servo

    clock = Clock()
    cfg = load_config()
    names = [m.name for m in nominal_motors(cfg)]
    rows = []
    for r in servo.friction_study(cfg):
        errs = r["max_error_per_joint_rad"]
        cells = [g(x, 3) for x in errs] if errs else ["diverged"] * len(names)
        cur = max(r["max_abs_current_a"]) if r["max_abs_current_a"] else None
        rows.append(
            [f"{r['friction_scale']:g}x", "on" if r["feedforward"] else "off"]
            + cells
            + [f2(cur)]
        )
    write_fragment(
        "servo_friction",
        clock(),
        "`drake-ff compare --scenario realistic --study friction --out DIR` "
        "(max abs tracking error per joint [rad], the largest current; noise "
        "seed 0; the feedforward always uses the motor file's friction)",
        table(
            ["plant friction", "feedforward"] + names + ["max abs current [A]"], rows
        ),
    )


def job_servo_margins(args):
    """Sampled-loop margins at the design inertia, and with the observer."""
    from drake_ff.config import load_config, replace
    from drake_ff.sim.closed_loop import design_for
    from drake_ff.studies import servo

    clock = Clock()
    cfg = load_config()
    design = design_for(cfg)
    rows = {}
    for r in servo.sampled_margins(design, delays=(1,)):
        key = (r["sample_rate_hz"], r["method"])
        cell = (
            f"{r['phase_margin_deg']:.0f} / {r['upper_gain_margin_db']:.1f}"
            if r["stable"]
            else "unstable"
        )
        rows.setdefault(r["joint"], {})[key] = cell
    keys = [(1000.0, "emulated"), (1000.0, "discrete"), (500.0, "emulated")]
    keys += [(500.0, "discrete")]
    write_fragment(
        "servo_margins",
        clock(),
        "`drake_ff.studies.servo.sampled_margins` of the default design, one "
        "sample of delay, at the design inertia (phase margin [deg] / upper "
        "gain margin [dB])",
        table(
            ["joint"] + [f"{rate:g} Hz {method}" for rate, method in keys],
            [[j] + [c.get(k, "-") for k in keys] for j, c in rows.items()],
        ),
    )

    clock = Clock()
    spec = servo.servo_spec(cfg, servo.REALISTIC)
    bandwidth = float(spec.deviations.sensing.observer_bandwidth)
    rows = []
    for bw in sorted({300.0, 450.0, bandwidth, 1000.0}):
        c = replace(spec, **{"deviations.sensing.observer_bandwidth": bw})
        cert = servo.estimator_certificate(c, design)
        cells = []
        for j in cert["joints"]:
            row = next(
                (
                    r
                    for r in j.get("sampled", [])
                    if r["method"] == "discrete" and r["delay_samples"] == 1
                ),
                None,
            )
            if row is None:
                cells.append("-")
                continue
            w = row["nominal"]["worst"]
            cells.append(
                ("stable" if row["box"]["stable_everywhere"] else "UNSTABLE")
                + f", {w['phase_margin_deg']['value']:.1f} deg / "
                f"{w['gain_margin_up_db']['value']:.1f} dB"
            )
        label = f"{bw:g} rad/s" + (" (the scenario's)" if bw == bandwidth else "")
        rows.append([label] + cells)
    names = [j["name"] for j in cert["joints"]]
    write_fragment(
        "servo_observer",
        clock(),
        "`drake_ff.studies.servo.estimator_certificate` on examples/"
        "realistic.yaml's servo (its sampled laws, the model observer at each "
        "bandwidth; box stable, worst nominal phase margin / upper gain margin "
        "over the inertia range, 1 kHz, one sample of delay)",
        table(["observer bandwidth"] + names, rows),
    )


def job_robustness(args):
    """The robustness matrix: the paper's controller, both designs."""
    from drake_ff.config import replace
    from drake_ff.sim.factories import design_for
    from drake_ff.studies.robustness import run_case, standard_cases

    clock = Clock()
    configs = _configs()
    designs = {k: design_for(c) for k, c in configs.items()}
    from drake_ff.config.bounds import PAPER_BOUND

    def cell(r):
        if r.diverged:
            return "diverged"
        return g(r.max_error) + (" (fails)" if r.max_error > PAPER_BOUND else "")

    rows = []
    for case, fields in standard_cases().items():
        row = [case]
        for k in ("robust", "0.1.0"):
            c = replace(configs[k], **fields)
            row.append(cell(run_case(c, "robust_feedforward", design=designs[k])))
        c = replace(configs["robust"], **fields)
        row.append(cell(run_case(c, "computed_torque", design=designs["robust"])))
        rows.append(row)
    write_fragment(
        "robustness",
        clock(),
        "`drake-ff compare --out DIR --presets robust,paper-rotor-only --cases` "
        "(DIR/presets.json: max tracking error [rad] of each standard case, "
        "`drake_ff.studies.robustness.standard_cases`)",
        table(
            [
                "case",
                "robust feedforward: robust",
                "robust feedforward: 0.1.0",
                "computed torque",
            ],
            rows,
        ),
    )


def _how_it_fails(b: dict) -> str:
    if b["last_passing"] is None:
        return "fails at the mildest value"
    if b["holds_over_grid"]:
        return "does not fail on the grid"
    bad = [p for p in b["points"] if not np.isfinite(p[1])]
    first = b["first_failing"]
    if bad:
        at = min(bad, key=lambda p: abs(p[0] - first))[0]
        if abs(at - first) <= 1e-9 * max(1.0, abs(first)):
            return f"suddenly: unstable at {at:.3g}"
        return f"gradually, unstable from {at:.3g}"
    return "gradually"


def job_breakpoints(args):
    """Where the method holds and where it breaks, both designs."""
    from drake_ff.studies.robustness import STUDIES, find_breakpoint

    clock = Clock()
    configs = _configs()
    rows = []
    for name, study in STUDIES.items():
        row = [f"{name} ({study.label})"]
        for label in ("robust", "0.1.0"):
            b = find_breakpoint(configs[label], study)
            last = b["last_passing"]
            text = "-" if last is None else f"{last:.3g}"
            if b["holds_over_grid"]:
                text += " (the grid's end)"
            row += [text, _how_it_fails(b)]
        rows.append(row)
        print(f"  breakpoint {name} done ({clock():.0f} s)", flush=True)
    write_fragment(
        "breakpoints",
        clock(),
        "`drake-ff compare --out DIR --presets robust,paper-rotor-only --study "
        "all` (the worst value of each knob that still meets 0.0014 rad over "
        "the whole run; `drake_ff.studies.robustness.STUDIES`' grids, 6 "
        "bisections)",
        table(
            [
                "knob",
                "robust: holds up to",
                "how it fails",
                "0.1.0: holds up to",
                "how it fails",
            ],
            rows,
        ),
    )


def job_sweep(args):
    """Monte Carlo sweeps of the shipped sweep configurations."""
    from drake_ff.config import load_config, replace
    from drake_ff.studies.paper import PAPER_PRESET
    from drake_ff.studies.sweep import read_samples, run_sweep

    clock = Clock()
    cases = [
        ("examples/sweep.yaml", "robust", None),
        ("examples/sweep_wide.yaml", "robust", None),
        ("examples/sweep_wide.yaml", "0.1.0", PAPER_PRESET),
        ("examples/sweep_realistic.yaml", "robust", None),
    ]
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for k, (path, label, preset) in enumerate(cases):
            cfg = load_config(ROOT / path)
            if preset:
                cfg = replace(cfg, **{"controller.preset": preset})
            start = time.perf_counter()
            s = run_sweep(
                cfg,
                samples=SWEEP_SAMPLES,
                seed=SWEEP_SEED,
                out=Path(tmp) / str(k),
                workers=args.workers,
                plots=False,
            )
            wall = time.perf_counter() - start
            frac = s["fraction_within_bound"]
            ex = s["limit_excesses"]
            rows_by_index, _ = read_samples(Path(tmp) / str(k) / "samples.csv")
            ratios = [
                r["limit_ratio"]
                for r in rows_by_index.values()
                if isinstance(r.get("limit_ratio"), float)
                and np.isfinite(r["limit_ratio"])
            ]
            rows.append(
                [
                    f"`{path}`",
                    label,
                    s["samples"],
                    s["status_counts"]["diverged"] + s["status_counts"]["failed"],
                    f"{100 * frac['whole_run']:.0f} %",
                    f"{100 * frac['after_start']:.0f} %",
                    g(s["worst_error_rad"]),
                    ex["samples"],
                    f2(max(ratios)) if ratios else "-",
                    f"{wall:.0f} s",
                ]
            )
            print(f"  sweep {path} {label} done ({wall:.0f} s)", flush=True)
    write_fragment(
        "sweep",
        clock(),
        f"`drake-ff sweep --config FILE --samples {SWEEP_SAMPLES} --seed "
        f"{SWEEP_SEED} --workers {args.workers} --out DIR` (summary.json; the "
        "0.1.0 row with `controller.preset: paper-rotor-only`; limit ratio: "
        "the largest peak / motor-file limit of any sample)",
        table(
            [
                "configuration",
                "design",
                "samples",
                "diverged",
                "within 0.0014 rad, whole run",
                "after t >= 0.1 s",
                "worst error [rad]",
                "samples over a motor limit",
                "largest limit ratio",
                "wall time",
            ],
            rows,
        ),
    )


def job_bench(args):
    """`drake-ff bench`: the paper run, every arm, the step cap."""
    from drake_ff.studies.bench import run_bench

    clock = Clock()
    b = (
        run_bench(runs=3)
        if args.bench_json is None
        else json.loads(Path(args.bench_json).read_text())
    )
    what = "`drake-ff bench --json --runs 3` (median of 3 interleaved runs)"
    rt = 2.0 / b["drake_ff_s"]
    rows = [
        ["`drake_ff_s` (the project's diagram)", f"{1e3 * b['drake_ff_s']:.0f} ms"],
        ["real-time factor", f"{rt:.1f}x"],
        ["`native_floor_s` (one flat diagram)", f"{1e3 * b['native_floor_s']:.0f} ms"],
        ["`ratio_to_floor`", f"{b['ratio_to_floor']:.2f}"],
        ["`scipy_baseline_s` (solve_ivp RK45)", f"{b['scipy_baseline_s']:.2f} s"],
        ["`speedup_vs_scipy`", f"{b['speedup_vs_scipy']:.1f}"],
        ["`max_deviation_rad`", f"{b['max_deviation_rad']:.1e}"],
    ]
    if "realistic_s" in b:
        rows.append(
            [
                "realistic servo (`realistic_s`)",
                f"{1e3 * b['realistic_s']:.0f} ms "
                f"({b['realistic_realtime_factor']:.1f}x real time)",
            ]
        )
    c = b.get("c_step") or {}
    if "ns_per_call" in c:
        flops = (c.get("flops_per_step") or {}).get("total", "-")
        rows.append(
            [
                "exported C step, realistic servo",
                f"{c['ns_per_call']:.0f} ns per call ({flops} operations)",
            ]
        )
    targets = b.get("meets_targets", {})
    rows.append(
        ["targets met", ", ".join(f"{k}: {v}" for k, v in targets.items()) or "-"]
    )
    write_fragment("bench", clock(), what, table(["figure", "measured"], rows))

    servos = (b.get("servos") or {}).get("robots") or {}
    rows = []
    for name, a in (b.get("arms") or {}).items():
        sv = servos.get(name) or {}
        rows.append(
            [
                a["joints"],
                name,
                _pair(
                    a, "drake_ff_derivative_us", "native_floor_derivative_us", "{:.1f}"
                ),
                _pair(a, "drake_ff_s", "native_floor_s", "{:.0f}", 1e3),
                f2(a.get("ratio_to_floor")),
                f"{a['realtime_factor']:.1f}x" if "realtime_factor" in a else "-",
                f"{sv['realtime_factor']:.1f}x" if "realtime_factor" in sv else "-",
            ]
        )
    write_fragment(
        "bench_arms",
        clock(),
        what + ", per shipped arm on its default move; the servos on their "
        "example configurations' settings",
        table(
            [
                "N",
                "arm",
                "derivative, drake_ff / floor [us]",
                "run / floor [ms]",
                "ratio to floor",
                "x real time",
                "realistic servo, x real time",
            ],
            rows,
        ),
    )
    sc = (b.get("scaling") or {}).get("max_step") or []
    rows = [
        [
            f"{1e3 * r['max_step_s']:g} ms",
            r.get("steps", "-"),
            f"{1e3 * r['drake_ff_s']:.0f} ms",
            f"{r['realtime_factor']:.1f}x",
            f"{100 * max(r['tracking_error_error']):.2f} %"
            if r.get("tracking_error_error")
            else "-",
        ]
        for r in sc
        if isinstance(r, dict)
    ]
    write_fragment(
        "bench_step_cap",
        clock(),
        what + "; the step-cap table (radau3 at the default accuracy; tracking "
        "error's error: worst joint's |q - q_ref| over its peak tracking error, "
        "against a DOP853 1e-10 reference)",
        table(
            ["max step", "steps", "drake_ff", "x real time", "tracking error's error"],
            rows,
        ),
    )


def _pair(a, k1, k2, fmt, scale=1.0):
    if k1 in a and k2 in a:
        return fmt.format(scale * a[k1]) + " / " + fmt.format(scale * a[k2])
    return "-"


def job_integrators(args):
    """Drake's integration schemes on the paper run, against a reference."""
    from drake_ff.config import load_config, replace
    from drake_ff.sim.closed_loop import design_for, simulate

    clock = Clock()
    cfg = load_config()
    design = design_for(cfg)
    ref = simulate(
        replace(
            cfg,
            **{
                "simulation.integrator": "runge_kutta5",
                "simulation.accuracy": 1e-10,
                "simulation.max_step": 1e-3,
            },
        ),
        design=design,
    )
    ref_err = np.abs(ref.q - ref.q_desired).max(axis=0)
    schemes = [
        ("radau3", 5e-3, 4e-3, "the default for a continuous loop"),
        ("radau3", 5e-4, 4e-3, "10x tighter"),
        ("runge_kutta3", 5e-3, 4e-3, "the default for a loop with events"),
        ("implicit_euler", 5e-3, 4e-3, ""),
        ("radau1", 5e-3, 4e-3, ""),
        ("velocity_implicit_euler", 5e-3, 4e-3, ""),
        ("bogacki_shampine3", 5e-3, 4e-3, ""),
    ]
    rows = []
    for scheme, acc, step, note in schemes:
        c = replace(
            cfg,
            **{
                "simulation.integrator": scheme,
                "simulation.accuracy": acc,
                "simulation.max_step": step,
            },
        )
        start = time.perf_counter()
        res = simulate(c, design=design)
        wall = time.perf_counter() - start
        err = np.abs(res.q - res.q_desired).max(axis=0)
        rel = float(np.max(np.abs(err - ref_err) / ref_err))
        rows.append(
            [
                f"`{scheme}`" + (f" ({note})" if note else ""),
                f"{acc:g}",
                f"{1e3 * step:g} ms",
                int(res.steps),
                f"{100 * rel:.2f} %",
                f"{1e3 * wall:.0f} ms",
            ]
        )
    write_fragment(
        "integrators",
        clock(),
        "the paper run (default design) with `simulation.integrator`, "
        "`accuracy` and `max_step` set; max-error deviation: the largest "
        "relative difference of a joint's max tracking error from a "
        "`runge_kutta5` run at accuracy 1e-10; wall time of one run, "
        "loaded machine",
        table(
            [
                "integrator",
                "accuracy",
                "max step",
                "steps",
                "max-error deviation",
                "wall time",
            ],
            rows,
        ),
    )


def job_tune(args):
    """`drake-ff tune` on the shipped example configurations."""
    clock = Clock()
    cases = [
        ("PUMA, paper run", None),
        ("PUMA, realistic servo", "examples/realistic.yaml"),
        ("planar arm", "examples/planar2.yaml"),
        ("planar arm, 1 kHz servo", "examples/planar2_servo.yaml"),
        ("iiwa 14", "examples/iiwa14.yaml"),
    ]
    exe = Path(sys.executable).with_name("drake-ff")
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for k, (label, path) in enumerate(cases):
            out = Path(tmp) / str(k)
            cmd = [str(exe), "-q", "tune", "--out", str(out)]
            cmd += ["--workers", str(args.workers)]
            if path:
                cmd += ["--config", str(ROOT / path)]
            start = time.perf_counter()
            proc = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT)
            wall = time.perf_counter() - start
            try:
                d = json.loads((out / "tune.json").read_text())
            except (OSError, ValueError):
                rows.append([label, f"`{path or 'default'}`", "-", "failed", "-", "-"])
                print(proc.stderr[-2000:], file=sys.stderr)
                continue
            joints = d.get("joints") or []
            certified = sum(1 for j in joints if j.get("ok"))
            p = d.get("config_changes", {}).get("controller.p", "-")
            conf = d.get("confirm") or {}
            problems = d.get("problems") or []
            rows.append(
                [
                    label,
                    f"`{path or 'default'}`",
                    f"{wall:.0f} s",
                    f"{certified} of {len(joints)} joints",
                    p,
                    g(conf.get("worst_error")),
                    f"{proc.returncode}"
                    + (f": {problems[0].split(' (over ')[0]}" if problems else ""),
                ]
            )
            print(f"  tune {label} done ({wall:.0f} s)", flush=True)
    write_fragment(
        "tune",
        clock(),
        f"`drake-ff tune --config FILE --out DIR --workers {args.workers}` "
        "(tune.json; worst error: the confirming run's)",
        table(
            [
                "configuration",
                "file",
                "time",
                "certified",
                "p",
                "worst error [rad]",
                "exit status: first problem",
            ],
            rows,
        ),
    )


def job_servo_integrators(args):
    """The realistic servo's integration: fixed steps of each scheme against
    an error-controlled reference (the reason for RK3 at half a sample)."""
    from drake_ff.config import load_config, replace
    from drake_ff.sim.closed_loop import design_for, simulate

    clock = Clock()
    cfg = load_config(ROOT / "examples/realistic.yaml")
    design = design_for(cfg)
    h = 1.0 / cfg.deviations.sampling.rate

    def run(scheme, control, step, accuracy=None):
        fields = {
            "simulation.integrator": scheme,
            "simulation.error_control": control,
            "simulation.max_step": step,
        }
        if accuracy is not None:
            fields["simulation.accuracy"] = accuracy
        c = replace(cfg, **fields)
        start = time.perf_counter()
        res = simulate(c, design=design)
        return res, time.perf_counter() - start

    ref, _ = run("runge_kutta3", True, 0.1 * h, 1e-7)
    ref_err = np.abs(ref.q - ref.q_desired).max(axis=0)
    ref_cur = np.abs(ref.current).max(axis=0)
    cases = [
        ("runge_kutta3", 0.5, "the scenario's"),
        ("runge_kutta3", 1.0, ""),
        ("runge_kutta2", 0.5, ""),
        ("radau3", 1.0, ""),
        ("implicit_euler", 1.0, ""),
    ]
    rows = []
    for scheme, frac, note in cases:
        res, wall = run(scheme, False, frac * h)
        err = np.abs(res.q - res.q_desired).max(axis=0)
        cur = np.abs(res.current).max(axis=0)
        rows.append(
            [
                f"`{scheme}`" + (f" ({note})" if note else ""),
                f"{frac:g} x the sample period",
                int(res.steps),
                g(float(np.max(np.abs(err - ref_err)))),
                g(float(np.max(np.abs(cur - ref_cur)))),
                f"{1e3 * wall:.0f} ms",
            ]
        )
    write_fragment(
        "servo_integrators",
        clock(),
        "`examples/realistic.yaml` with `simulation.integrator` and `max_step` "
        "set, `error_control: false`; deviations from a `runge_kutta3` run "
        "with error control at accuracy 1e-7 and steps of at most a tenth of "
        "a sample: the largest difference of a joint's max tracking error "
        "[rad] and of its peak current [A]; wall time of one run. A fixed "
        "explicit step the warm motors' electrical modes cannot take is "
        "divided until it can (the run says so): the steps column shows it",
        table(
            [
                "integrator",
                "fixed step",
                "steps",
                "max-error deviation [rad]",
                "peak-current deviation [A]",
                "wall time",
            ],
            rows,
        ),
    )


#: Samples of the realistic servo's robustness sweep (its target asks >= 100).
TUNED_SWEEP_SAMPLES = 100


def job_sweep_tuned(args):
    """The realistic servo's sweep, hand-tuned laws against the tuner's.

    `drake-ff tune` on examples/realistic.yaml; its tuned fields applied to
    examples/sweep_realistic.yaml (spreads +-10 % on R, L, Km, Jm and
    friction, payload 0-2 kg); both sweeps with the same samples and seed.
    The nominal run's peaks are the confirming run's (tune) and the
    configuration's own run (hand-tuned).
    """
    from drake_ff.config import load_config, replace
    from drake_ff.sim.closed_loop import simulate
    from drake_ff.studies.sweep import read_samples, run_sweep

    clock = Clock()
    exe = Path(sys.executable).with_name("drake-ff")
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "tune"
        cmd = [str(exe), "-q", "tune", "--out", str(out), "--workers"]
        cmd += [str(args.workers), "--config", str(ROOT / "examples/realistic.yaml")]
        subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT)
        changes = json.loads((out / "tune.json").read_text())["config_changes"]
        base = load_config(ROOT / "examples/sweep_realistic.yaml")
        cases = [("hand-tuned (the scenario's)", base)]
        cases.append(("tuned (drake-ff tune)", replace(base, **changes)))
        # Joint 1 faster than the tuner allows (0.7 x the controller's poles):
        # what keeping every sample within the bound costs in current.
        fast = dict(changes)
        laws = dict(fast["deviations.sampling.outer_poles"])
        first = base.robot.load_motors().names[0]
        laws[first] = [0.7 * x for x in fast["controller.outer_poles"][0]]
        fast["deviations.sampling.outer_poles"] = laws
        cases.append(
            (f"tuned, {first} at 0.7 x the controller's poles", replace(base, **fast))
        )
        for k, (label, cfg) in enumerate(cases):
            nominal = simulate(cfg).summary()
            limits = np.array(cfg.robot.load_motors().column("current_limit"))
            peak = np.array(nominal["max_abs_current"]) / limits
            s = run_sweep(
                cfg,
                samples=TUNED_SWEEP_SAMPLES,
                seed=SWEEP_SEED,
                out=Path(tmp) / str(k),
                workers=args.workers,
                plots=False,
            )
            frac = s["fraction_within_bound"]
            by_index, _ = read_samples(Path(tmp) / str(k) / "samples.csv")
            within_limits = sum(
                1
                for r in by_index.values()
                if isinstance(r.get("limit_ratio"), float) and r["limit_ratio"] <= 1.0
            )
            rows.append(
                [
                    label,
                    g(max(nominal["max_abs_tracking_error"])),
                    f2(float(peak.max())),
                    s["samples"],
                    f"{100 * frac['whole_run']:.0f} %",
                    f"{100 * frac['after_start']:.0f} %",
                    f"{100 * within_limits / s['samples']:.0f} %",
                    g(s["worst_error_rad"]),
                ]
            )
            print(f"  sweep_tuned {label} done", flush=True)
    write_fragment(
        "sweep_tuned",
        clock(),
        "`drake-ff tune --config examples/realistic.yaml`, its tuned fields on "
        f"`examples/sweep_realistic.yaml`; `drake-ff sweep --samples "
        f"{TUNED_SWEEP_SAMPLES} --seed {SWEEP_SEED}` of both (target: >= 95 % "
        "within 0.0014 rad over the whole run, nominal currents within limits)",
        table(
            [
                "sampled laws",
                "nominal worst error [rad]",
                "nominal peak current / limit",
                "samples",
                "within 0.0014 rad, whole run",
                "after t >= 0.1 s",
                "within every motor limit",
                "worst error [rad]",
            ],
            rows,
        ),
    )


def job_plant_spread(args):
    """Per shipped arm and joint, how much the motor model varies over the
    certificate's cases (drake_ff.studies.tune.plant_spread)."""
    from drake_ff.config import defaults_for
    from drake_ff.robots import shipped_robots
    from drake_ff.sim.certificate import settings_for
    from drake_ff.sim.design_choice import arm_ranges
    from drake_ff.sim.factories import nominal_motors
    from drake_ff.studies.tune import plant_spread

    clock = Clock()
    rows = []
    for name in shipped_robots():
        cfg = defaults_for({"name": name})
        cfg.validate()
        motors = nominal_motors(cfg)
        s = settings_for(cfg)
        ranges = arm_ranges(cfg, motors, s.payload_max)
        for m, r in zip(motors, ranges, strict=True):
            sp = plant_spread(m, s.corners(m.name), r)
            box = s.box_of(m.name)
            lo, hi = sp["electrical_pole"]
            rows.append(
                [
                    name,
                    m.name,
                    ", ".join(f"{k} {100 * v:.0f} %" for k, v in box.items() if v),
                    f"{r[0]:.3g}-{r[1]:.3g}",
                    f"{m.gear_ratio**2 * m.rotor_inertia:.3g}",
                    f"{sp['gain_ratio']:.3g}",
                    f"{lo:.3g}-{hi:.3g}",
                ]
            )
    write_fragment(
        "plant_spread",
        clock(),
        "`drake_ff.studies.tune.plant_spread` of each shipped arm's default "
        "move (the certificate's box and the arm's inertia range, payload "
        "included)",
        table(
            [
                "arm",
                "joint",
                "motor box (+-)",
                "arm inertia [kg m^2]",
                "rotor G^2 Jm [kg m^2]",
                "spread of Km / (G J L) [x]",
                "R/L [1/s]",
            ],
            rows,
        ),
    )


#: job -> (function, the fragments it writes)
JOBS = {
    "paper": (job_paper, ["paper"]),
    "certificate": (job_certificate, ["certificate"]),
    "compare": (job_compare, ["compare_ideal"]),
    "compare_realistic": (job_compare_realistic, ["compare_realistic"]),
    "servo": (job_servo, ["servo_nominal", "servo_seeds"]),
    "servo_budget": (job_servo_budget, ["servo_budget"]),
    "servo_friction": (job_servo_friction, ["servo_friction"]),
    "servo_margins": (job_servo_margins, ["servo_margins", "servo_observer"]),
    "robustness": (job_robustness, ["robustness"]),
    "breakpoints": (job_breakpoints, ["breakpoints"]),
    "integrators": (job_integrators, ["integrators"]),
    "servo_integrators": (job_servo_integrators, ["servo_integrators"]),
    "bench": (job_bench, ["bench", "bench_arms", "bench_step_cap"]),
    "sweep": (job_sweep, ["sweep"]),
    "sweep_tuned": (job_sweep_tuned, ["sweep_tuned"]),
    "tune": (job_tune, ["tune"]),
    "plant_spread": (job_plant_spread, ["plant_spread"]),
}
FRAGMENTS = {frag: job for job, (_, frags) in JOBS.items() for frag in frags}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--only",
        nargs="+",
        metavar="NAME",
        help=f"jobs or fragments to run (jobs: {', '.join(JOBS)})",
    )
    parser.add_argument(
        "--workers",
        type=int,
        default=1,
        help="processes for the sweeps and the tunes (default 1)",
    )
    parser.add_argument(
        "--bench-json",
        metavar="FILE",
        help="the bench job's figures from this `drake-ff bench --json` file "
        "instead of a new run",
    )
    args = parser.parse_args(argv)
    names = args.only or list(JOBS)
    jobs = []
    for name in names:
        job = name if name in JOBS else FRAGMENTS.get(name)
        if job is None:
            parser.error(f"unknown job or fragment {name!r}; allowed: {list(JOBS)}")
        if job not in jobs:
            jobs.append(job)
    import logging

    logging.getLogger("drake_ff").setLevel(logging.ERROR)
    total = Clock()
    for job in jobs:
        print(f"{job} ...", flush=True)
        JOBS[job][0](args)
    print(f"done in {total():.0f} s", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
