"""drake-ff export: the C law equals the Drake compensator, open loop and in the loop.

Three independent evaluations of one sampled law are compared bit for bit:
the Drake diagram (DiscreteCompensator, issue 12's sampled law), the law's
plain-float reference (DiscreteLaw.step_once) and the compiled C code
(through ctypes and through the shipped check_vectors.c driver). Tests that
need a C compiler skip, with the reason, where there is none.
"""

from __future__ import annotations

import ctypes
import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from drake_ff.cli import main as cli_main
from drake_ff.config import load_config, replace
from drake_ff.design import design_all
from drake_ff.export import build
from drake_ff.export.bindings import discrete_compensator_law
from drake_ff.export.emit_c import HEADER, SOURCE, emit
from drake_ff.export.law import (
    SCHEMA_VERSION,
    Affine,
    Assign,
    Const,
    DiscreteLaw,
    Elementwise,
    Program,
    Vector,
    from_json,
)
from drake_ff.export.runs import controller_and_law
from drake_ff.export.writer import (
    MANIFEST,
    VECTORS,
    export_folder,
    load_law,
    sampled_loop_poles,
)
from drake_ff.studies.servo import REALISTIC, servo_spec
from drake_ff.systems.compensator import holding_state
from drake_ff.systems.discrete_compensator import DiscreteCompensator

ROOT = Path(__file__).resolve().parent.parent
EXPORT_YAML = ROOT / "examples" / "export.yaml"
REALISTIC_YAML = ROOT / "examples" / "realistic.yaml"
#: The 0.1.0 default design's outer poles, pinned: the refusal tests need a
#: design whose sampled loops are known to be unstable, whatever the default
#: design becomes.
POLES_010 = (
    "controller: !RobustFeedforward\n  outer_poles: ["
    + ", ".join(f"[{p}, {p}, {p}, {p}]" for p in (-300, -200, -200, -150, -150, -150))
    + "]\n"
)


def _short_yaml(tmp_path) -> Path:
    """examples/export.yaml for 0.3 s: for tests of the files, not the run."""
    path = tmp_path / "short.yaml"
    path.write_text(EXPORT_YAML.read_text() + "simulation:\n  duration: 0.3\n")
    return path


def _realistic_yaml(tmp_path, *, limit_scale=None, poles=False, kinematic=False):
    """examples/realistic.yaml, with half the voltage limit (so that joint 2,
    which needs about 41 V, saturates whatever the design) or pinned poles;
    ``kinematic``: with the kinematic observer at 1000 rad/s (the realistic
    servo's estimator before the motor-model one)."""
    text = REALISTIC_YAML.read_text()
    if kinematic:
        for old, new in (
            ("estimator: model", "estimator: kinematic"),
            ("observer_bandwidth: 600.0", "observer_bandwidth: 1000.0"),
        ):
            assert old in text
            text = text.replace(old, new)
    if limit_scale is not None:
        assert "limit_scale: 1.0" in text
        text = text.replace("limit_scale: 1.0", f"limit_scale: {limit_scale}")
    if poles:
        # The 0.1.0 design's own sampled laws: without the realistic servo's
        # per-joint sampled poles.
        text, count = re.subn(
            r"\n    outer_poles:\n(      \w+: \[[^\n]*\]\n)+", "\n", text
        )
        assert count == 1
        text += POLES_010
    path = tmp_path / "realistic.yaml"
    path.write_text(text)
    return path


needs_cc = pytest.mark.skipif(
    build.find_compiler() is None, reason="no C compiler (set CC or install cc)"
)


def _compensator_pair(design, limit, *, delay=0, method="emulated", h=1e-3):
    comp = DiscreteCompensator(
        design, h, delay=delay, method=method, voltage_limit=limit
    )
    return comp, discrete_compensator_law(comp.discrete_law(), design)


def _random_inputs(rng, n, count, scale):
    return [
        (rng.normal(size=3 * n) * scale, rng.normal(size=4 * n) * scale)
        for _ in range(count)
    ]


@pytest.mark.parametrize(
    "p, delay, method, saturate",
    [
        (1, 0, "emulated", False),
        (1, 0, "emulated", True),
        (1, 1, "discrete", True),
        (2, 0, "discrete", True),
        (2, 1, "emulated", True),
        (2, 1, "discrete", False),
    ],
)
def test_reference_law_equals_drake_compensator_bit_for_bit(
    motors, p, delay, method, saturate
):
    design = design_all(motors, p=p)
    n = len(design)
    limit = np.full(n, 6.0) if saturate else None
    comp, law = _compensator_pair(design, limit, delay=delay, method=method)
    ctx = comp.CreateDefaultContext()
    rng = np.random.default_rng(10 + p + 2 * delay)
    q0, v_hold = rng.normal(size=n) * 0.1, rng.normal(size=n)
    # The closed loop's held start (systems.controller.hold_by_design): the
    # continuous holding state of v_hold less the rest voltage at q0, at rest
    # on theta_d = 0.
    from drake_ff.systems.controller import rest_voltage

    x = np.concatenate([q0, np.zeros(2 * n)])
    static = rest_voltage(design, x, np.zeros(3 * n))
    comp.set_state(ctx, holding_state(design, v_hold - static))
    state = law.initial_state(q0, v_hold)
    clipped = 0
    for measured, desired in _random_inputs(rng, n, 150, 0.01):
        comp.GetInputPort("measured_state").FixValue(ctx, measured)
        comp.GetInputPort("desired_state").FixValue(ctx, desired[: 3 * n])
        comp.GetInputPort("desired_jerk").FixValue(ctx, desired[3 * n :])
        ctx.SetDiscreteState(comp.EvalUniquePeriodicDiscreteUpdate(ctx))
        u_drake = comp.GetOutputPort("voltage").Eval(ctx)
        u_law = law.step_once(state, measured, desired)
        np.testing.assert_array_equal(
            u_law, u_drake, err_msg="reference law differs from the Drake system"
        )
        clipped += int(np.count_nonzero(np.abs(u_drake) == 6.0))
    if saturate:
        assert 20 < clipped < 150 * n, f"saturation path not exercised ({clipped})"


def _estimator_law(n=2, h=1e-3):
    """A generic law using every operation: observer, friction, delay, clip."""
    rng = np.random.default_rng(3)
    ne = 2 * n
    consts = [
        Const("ae", rng.normal(size=(ne, ne)) * 0.3, "observer A", "test"),
        Const("be", rng.normal(size=(ne, n + n)), "observer B on [y; u]", "test"),
        Const("ce", rng.normal(size=(3 * n, ne)), "estimate C", "test"),
        Const("ff", np.abs(rng.normal(size=n)) + 0.1, "friction level", "test"),
        Const("vs", np.full(n, 0.05), "smoothing velocity", "test"),
        Const("k", rng.normal(size=(n, 3 * n + 4 * n)), "gains", "test"),
        Const("lim", np.full(n, 1.5), "limit", "test"),
        Const("one", np.ones(n), "ones", "test"),
    ]
    states = [
        Vector("xe", ne, "observer state"),
        Vector("pipe", n, "delay register"),
    ]
    step = Program(
        inputs=[Vector("measured", n, "angle"), Vector("desired", 4 * n, "desired")],
        temporaries=[
            Vector("est", 3 * n, "estimate"),
            Vector("xen", ne, "next observer state"),
            Vector("fr", n, "friction feedforward"),
            Vector("raw", n, "raw"),
            Vector("tot", n, "raw + friction"),
            Vector("sat", n, "clipped"),
        ],
        outputs=[Vector("voltage", n, "applied")],
        ops=[
            Affine("est", [("ce", ["xe"])]),
            Elementwise("fr", "tanh", "measured", "vs"),
            Elementwise("fr", "mul", "ff", "fr"),
            Affine("raw", [("k", ["est", "desired"])]),
            Elementwise("tot", "add", "raw", "fr"),
            Elementwise("sat", "clip", "tot", "lim"),
            Affine("xen", [("ae", ["xe"]), ("be", ["measured", "sat"])]),
            Elementwise("voltage", "copy", "pipe"),
            Assign("xe", "xen"),
            Assign("pipe", "sat"),
        ],
    )
    init = Program(
        inputs=[Vector("q0", n, "q0"), Vector("v_hold", n, "v")],
        temporaries=[],
        outputs=[],
        ops=[Elementwise("pipe", "mul", "v_hold", "one")],
    )
    return DiscreteLaw(n, h, states, consts, init, step, description="generic")


def _numpy_estimator_law(law, q0, v_hold, inputs):
    """The same equations as matrices in numpy (an independent evaluation)."""
    c = {k.name: k.array() for k in law.consts}
    n = law.n
    xe, pipe, out = np.zeros(2 * n), np.array(v_hold, dtype=float), []
    for y, desired in inputs:
        est = c["ce"] @ xe
        fr = c["ff"] * np.tanh(y / c["vs"])
        sat = np.clip(c["k"] @ np.concatenate([est, desired]) + fr, -1.5, 1.5)
        out.append(pipe.copy())
        xe = c["ae"] @ xe + c["be"] @ np.concatenate([y, sat])
        pipe = sat
    return np.array(out)


def test_generic_law_matches_independent_numpy_evaluation():
    law = _estimator_law()
    rng = np.random.default_rng(4)
    inputs = [(rng.normal(size=2) * 0.1, rng.normal(size=8)) for _ in range(100)]
    state = law.initial_state(np.zeros(2), [0.3, -0.2])
    ours = np.array([law.step_once(state, y, d) for y, d in inputs])
    ref = _numpy_estimator_law(law, None, [0.3, -0.2], inputs)
    np.testing.assert_allclose(ours, ref, rtol=1e-12, atol=1e-14)
    assert np.count_nonzero(np.abs(ours) == 1.5) > 10, "clip never active"
    # The delay register: the first output is v_hold, then sample k's at k + 1.
    np.testing.assert_array_equal(ours[0], [0.3, -0.2])


@needs_cc
@pytest.mark.parametrize("which", ["p1_delay0", "p2_delay1", "generic"])
def test_c_code_equals_reference_bit_for_bit(tmp_path, motors, which):
    if which == "generic":
        law = _estimator_law()
        inputs = _random_inputs(np.random.default_rng(5), law.n, 300, 0.1)
        inputs = [(m[: law.n], d) for m, d in inputs]
    else:
        design = design_all(motors, p=int(which[1]))
        _, law = _compensator_pair(
            design, np.full(len(design), 6.0), delay=int(which[-1]), method="discrete"
        )
        inputs = _random_inputs(np.random.default_rng(6), law.n, 300, 0.02)
    for name, text in emit(law, "test").items():
        (tmp_path / name).write_text(text)
    c = build.build_library(tmp_path, law)
    q0, v_hold = np.linspace(-0.1, 0.1, law.n), np.linspace(1.0, -1.0, law.n)
    ref_state = law.initial_state(q0, v_hold)
    flat = c.init(q0, v_hold)
    np.testing.assert_array_equal(
        flat, np.concatenate([ref_state[v.name] for v in law.states]), "init differs"
    )
    for k, (measured, desired) in enumerate(inputs):
        u_ref = law.step_once(ref_state, measured, desired)
        flat, u_c = c.step(flat, measured, desired)
        np.testing.assert_array_equal(u_c, u_ref, err_msg=f"sample {k}")


@needs_cc
def test_flop_count_matches_the_generated_code(tmp_path, motors):
    design = design_all(motors, p=2)
    _, law = _compensator_pair(design, np.full(len(design), 6.0), delay=1)
    text = emit(law, "test")[SOURCE]
    body = text.split("void drake_ff_step", 1)[1]
    f = law.flops()
    # Counted from the C text, independently of the matrices.
    assert body.count(" * ") == f["multiplications"], "multiplications"
    assert body.count(" + ") + body.count(" - ") == f["additions"], "additions"
    assert body.count(" < -") + body.count(" > ") == f["comparisons"], "comparisons"
    assert f"#define DRAKE_FF_FLOPS_PER_STEP {f['total']}" in emit(law, "t")[HEADER]
    # Bounded: per joint at most the dense blocks of one joint's rows.
    n, p = len(design), design.p
    dense = n * (p * p + p * 8 + p + (1 + 7)) * 2 + 4 * n
    assert f["total"] <= dense, f"{f['total']} flops above the per-joint bound {dense}"


def test_law_json_round_trip_is_exact(motors):
    design = design_all(motors)
    _, law = _compensator_pair(design, np.full(len(design), 6.0), delay=1)
    data = json.loads(json.dumps(law.to_json()))
    assert data["schema_version"] == SCHEMA_VERSION
    back = from_json(data)
    rng = np.random.default_rng(7)
    s1, s2 = (
        law.initial_state(np.zeros(6), np.ones(6)),
        back.initial_state(np.zeros(6), np.ones(6)),
    )
    for measured, desired in _random_inputs(rng, 6, 50, 0.02):
        np.testing.assert_array_equal(
            law.step_once(s1, measured, desired), back.step_once(s2, measured, desired)
        )


def test_sampled_loop_poles_converge_to_the_designed_poles(motors):
    """As h -> 0 the emulated sampled loop's poles tend to exp(s h) of the design.

    The default design's poles are repeated (four at one value per joint),
    which the O(h) emulation error splits by O(h^(1/4)); their sum (the log
    of the determinant) is insensitive to the splitting and converges at
    first order in h.
    """
    design = design_all(motors)
    want = np.concatenate([d.outer_poles for d in design]).sum()
    errors = []
    for h in (1e-4, 1e-5):
        _, law = _compensator_pair(design, None, h=h)
        z = sampled_loop_poles(law, design)
        z = z[np.abs(z) > 1e-6]  # the voltage register adds zeros
        assert z.size == 4 * len(design), f"{z.size} non-zero poles at h = {h}"
        assert np.max(np.abs(z)) < 1.0, f"unstable at h = {h}"
        s = np.log(z.astype(complex)).sum() / h
        errors.append(abs(s - want) / abs(want))
    assert errors[1] < 1e-2, f"sum of poles off by {errors[1]:.3g} at h = 1e-5"
    assert 5 < errors[0] / errors[1] < 20, f"not first order in h: {errors}"


# --- The exported folder --------------------------------------------------------


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("export")
    out = tmp / "controller"
    # The realistic servo: everything the export binds (delay, encoder and
    # observer, friction feedforward, saturation with anti-windup).
    cfg = load_config(_realistic_yaml(tmp, limit_scale=0.5))
    summary = export_folder(cfg, out, allow_uncertified=True, check=False)
    return out, summary


def test_exported_folder_files_and_header(exported):
    out, summary = exported
    names = {p.name for p in out.iterdir()}
    assert {HEADER, SOURCE, "controller.json", VECTORS, "README.md"} <= names
    h = (out / HEADER).read_text()
    c = (out / SOURCE).read_text()
    for word in ("JOINT ORDER", "SIGN CONVENTION", "EXACTNESS", "COST"):
        assert word in h, f"header lacks {word}"
    # The header says whether the override was needed (the design decides).
    overridden = "EXPORTED WITH --allow-uncertified" in h
    assert overridden == summary["allow_uncertified"], "override and header disagree"
    assert ("robustness certificate: passed" in h) == (
        summary["certification"]["certified"]
    )
    includes = set(re.findall(r"#include [<\"](.+?)[>\"]", h + c))
    assert includes <= {"math.h", HEADER}, f"includes beyond <math.h>: {includes}"
    assert not re.search(r"\b(malloc|calloc|realloc|free)\b", c), "allocation"
    # Every file-scope object is const: the only non-function definitions.
    for m in re.finditer(r"^(?!void|\s|/|#|\{|\}|$)(.+)$", c, flags=re.M):
        assert m.group(1).startswith("const double "), f"non-const global: {m.group(1)}"
    data = json.loads((out / "controller.json").read_text())
    assert data["schema_version"] == SCHEMA_VERSION
    assert data["sample_period_s"] == 1e-3
    assert data["flops_per_step"]["total"] == summary["flops_per_step"]["total"]


@needs_cc
def test_exported_c_compiles_without_warnings(exported, tmp_path):
    out, _ = exported
    cc = build.find_compiler()
    for src in (SOURCE, build.DRIVER):
        proc = subprocess.run(
            [
                cc,
                *build.STRICT_FLAGS,
                "-c",
                str(out / src),
                "-o",
                str(tmp_path / "x.o"),
            ],
            capture_output=True,
            text=True,
        )
        assert proc.returncode == 0 and proc.stderr == "", f"{src}: {proc.stderr}"
    nm = shutil.which("nm")
    if nm:
        build.compile_c([out / SOURCE], tmp_path / "lib.so", shared=True)
        syms = subprocess.run(
            [nm, str(tmp_path / "lib.so")], capture_output=True, text=True
        ).stdout
        data = [
            line.split()[-1]
            for line in syms.splitlines()
            if re.match(r"^\S+ [BDbdCcGgSs] ", line) and "DRAKE_FF" in line
        ]
        assert not data, f"writable data symbols: {data}"


@needs_cc
def test_open_loop_driver_reproduces_drake_voltages_exactly(exported, tmp_path):
    out, summary = exported
    exe = build.build_driver(out, tmp_path)
    with open(out / VECTORS, "rb") as f:
        proc = subprocess.run([str(exe)], stdin=f, capture_output=True, timeout=60)
    assert proc.returncode == 0, proc.stderr.decode()
    computed = np.loadtxt(proc.stdout.decode().splitlines(), delimiter=",")
    table = np.loadtxt(out / VECTORS, delimiter=",", skiprows=1)
    expected = table[:, -6:]
    assert computed.shape == expected.shape == (summary["rows"], 6)
    rel = np.abs(computed - expected) / np.maximum(np.abs(expected), 1e-300)
    assert rel.max() <= 1e-12, f"max relative difference {rel.max():.3g}"
    assert np.count_nonzero(computed != expected) == 0, "voltages not bit-equal"
    # The init proof: drake_ff_init(q0, v_hold) against the Drake start state.
    m = re.search(
        r"init: (\d+) state entries, differing (\d+), max abs diff \S+, "
        r"max rel diff (\S+)",
        proc.stderr.decode(),
    )
    law = load_law(out)
    ns = sum(v.size for v in law.states)
    assert m and int(m[1]) == ns, proc.stderr.decode()
    assert float(m[3]) <= 1e-12, f"init differs by {m[3]} (relative)"
    state0 = table[0, 14 : 14 + ns]
    assert np.any(state0 != 0), "the held start has a non-zero state"
    limit = law.const("voltage_limit").array()
    clipped = np.count_nonzero(np.abs(expected) == limit)
    assert clipped > 100, f"scenario never saturates ({clipped})"
    # The law reads the counted angle: every one a whole number of counts,
    # and drake_ff_angle_from_counts gives it back bit for bit.
    res = law.const("encoder_resolution").array()
    angles = table[:, 14 + ns : 14 + ns + 6]
    counts = np.round(angles / res)
    np.testing.assert_allclose(angles / res, counts, rtol=0, atol=1e-6)
    lib = ctypes.CDLL(str(build.build_library(out, law, build_dir=tmp_path).path))
    c_counts = (ctypes.c_long * 6)()
    c_angle = (ctypes.c_double * 6)()
    for row, k in zip(angles[::97], counts[::97], strict=True):
        c_counts[:] = [int(x) for x in k]
        lib.drake_ff_angle_from_counts(c_counts, c_angle)
        np.testing.assert_array_equal(np.array(c_angle[:]), row)


@needs_cc
@pytest.mark.parametrize("realistic", [False, True], ids=["plain", "realistic"])
def test_software_in_the_loop_example_agrees_with_drake(
    tmp_path, realistic, monkeypatch, capsys
):
    """examples/sil.py (its main, in this process): the compiled C law in the
    loop gives the all-Drake run's trajectory."""
    import importlib.util

    config = _realistic_yaml(tmp_path, limit_scale=0.5) if realistic else EXPORT_YAML
    spec = importlib.util.spec_from_file_location("sil", ROOT / "examples" / "sil.py")
    sil = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(sil)
    argv = ["sil.py", "--config", str(config), "--out", str(tmp_path / "c")]
    monkeypatch.setattr(sys, "argv", argv)
    code = sil.main()
    out = capsys.readouterr().out
    assert code == 0, out
    diff = float(re.search(r"max \|q_C - q_Drake\| over the run = (\S+)", out)[1])
    assert diff <= 1e-9, f"SIL trajectory differs by {diff} rad"
    clipped = int(re.search(r"\((\d+) with a clipped voltage\)", out)[1])
    assert clipped > 0, "the SIL run never saturates"
    samples = int(re.search(r"samples: (\d+)", out)[1])
    assert samples == 1999, f"{samples} samples: not the whole 2 s run"


# --- Bad input ------------------------------------------------------------------


def _cli(argv, capsys):
    code = cli_main(argv)
    err = capsys.readouterr().err.strip()
    return code, err


def test_export_refuses_continuous_time(tmp_path, capsys):
    code, err = _cli(["export", "--out", str(tmp_path / "c")], capsys)
    assert code == 2 and len(err.splitlines()) == 1, err
    assert "deviations.sampling.rate = 0.0" in err and "allowed" in err


def test_export_refuses_uncertified_without_flag(tmp_path, capsys):
    """The 0.1.0 design, stable at 1 kHz without delay, has no certificate."""
    cfg = tmp_path / "old.yaml"
    cfg.write_text(EXPORT_YAML.read_text() + POLES_010)
    code, err = _cli(
        ["export", "--config", str(cfg), "--out", str(tmp_path / "c")], capsys
    )
    assert code == 2 and len(err.splitlines()) == 1, err
    assert "certificate" in err and "--allow-uncertified" in err
    assert not (tmp_path / "c").exists(), "a refused export wrote files"


def test_export_refuses_unstable_design(tmp_path, capsys):
    cfg = tmp_path / "slow.yaml"
    # 50 Hz is far below the design's 150-300 rad/s poles: the sampled loop is
    # unstable.
    cfg.write_text("deviations:\n  sampling:\n    rate: 50.0\n" + POLES_010)
    code, err = _cli(
        ["export", "--config", str(cfg), "--out", str(tmp_path / "c")], capsys
    )
    assert code == 2 and len(err.splitlines()) == 1, err
    m = re.search(r"largest \|z\| = (\S+) >= 1", err)
    assert m and float(m[1]) > 1.0, err
    assert re.search(r"joint\d \|z\| = ", err), "the unstable joints are not named"


def test_per_joint_loops_make_up_the_whole_spectrum(tmp_path):
    """The joints' blocks of the realistic servo's loop hold all of its poles
    (kinematic observer: with the model observer the 0.1.0 poles' clusters
    make the whole matrix's eigenvalues too ill-conditioned for 1e-9)."""
    from drake_ff.export.writer import joint_spectral_radii, sampled_loop_matrix

    cfg = load_config(_realistic_yaml(tmp_path, poles=True, kinematic=True))
    servo = controller_and_law(cfg)
    A = sampled_loop_matrix(servo.law, servo.design)
    radii = joint_spectral_radii(servo.law, servo.design)
    assert radii.shape == (6,) and np.all(radii > 0)
    whole = np.max(np.abs(np.linalg.eigvals(A)))
    assert np.max(radii) == pytest.approx(whole, rel=1e-9)
    # The same design with the exact state instead of the observer: each
    # joint's loop is no less stable (the observer's lag costs margin).
    exact = controller_and_law(replace(cfg, **{"deviations.sensing.encoder": False}))
    assert np.all(joint_spectral_radii(exact.law, exact.design) <= radii + 1e-12)


def test_export_refuses_foreign_folder_and_reexports_its_own(
    tmp_path, capsys, exported
):
    out, _ = exported
    foreign = tmp_path / "mine"
    foreign.mkdir()
    (foreign / "notes.txt").write_text("keep me")
    short = _short_yaml(tmp_path)
    argv = ["export", "--config", str(short), "--allow-uncertified", "--no-check"]
    code, err = _cli([*argv, "--out", str(foreign)], capsys)
    assert code == 2 and len(err.splitlines()) == 1, err
    assert "notes.txt" in err and (foreign / "notes.txt").read_text() == "keep me"
    # A folder a previous export wrote is accepted (its manifest lists the files).
    assert (out / MANIFEST).is_file()
    again = tmp_path / "again"
    assert _cli([*argv, "--out", str(again)], capsys)[0] == 0
    assert _cli([*argv, "--out", str(again)], capsys)[0] == 0, "re-export refused"


@needs_cc
def test_bench_times_the_exported_step_and_counts_its_flops():
    from drake_ff.studies.bench import c_step_figures

    cfg = load_config(EXPORT_YAML)
    out = c_step_figures(cfg)
    law = controller_and_law(servo_spec(cfg, REALISTIC)).law
    assert out["flops_per_step"] == law.flops(), "bench flops differ from the law's"
    assert 0 < out["ns_per_call"] < 1e6, f"implausible time {out['ns_per_call']} ns"
    assert len(out["runs_ns"]) == 5


@needs_cc
def test_c_controller_system_ports_start_and_one_update(tmp_path, motors):
    """The SIL LeafSystem: ports, the held start, one periodic update = the law."""
    from drake_ff.systems.c_controller import CController

    design = design_all(motors)
    n = len(design)
    _, law = _compensator_pair(design, np.full(n, 6.0), delay=1)
    for name, text in emit(law, "test").items():
        (tmp_path / name).write_text(text)
    system = CController(build.build_library(tmp_path, law))
    sizes = {
        system.get_input_port(i).get_name(): system.get_input_port(i).size()
        for i in range(system.num_input_ports())
    }
    assert sizes == {"measured_state": 3 * n, "desired_state": 3 * n, "desired_jerk": n}
    assert system.GetOutputPort("voltage").size() == n
    ctx = system.CreateDefaultContext()
    v_hold = np.linspace(-1.0, 2.0, n)
    system.set_held_start(ctx, np.zeros(n), v_hold)
    np.testing.assert_array_equal(system.GetOutputPort("voltage").Eval(ctx), v_hold)
    rng = np.random.default_rng(8)
    ref = law.initial_state(np.zeros(n), v_hold)
    for measured, desired in _random_inputs(rng, n, 5, 0.01):
        system.GetInputPort("measured_state").FixValue(ctx, measured)
        system.GetInputPort("desired_state").FixValue(ctx, desired[: 3 * n])
        system.GetInputPort("desired_jerk").FixValue(ctx, desired[3 * n :])
        ctx.SetDiscreteState(system.EvalUniquePeriodicDiscreteUpdate(ctx))
        np.testing.assert_array_equal(
            system.GetOutputPort("voltage").Eval(ctx),
            law.step_once(ref, measured, desired),
        )
    attr = system.GetUniquePeriodicDiscreteUpdateAttribute()
    assert attr.period_sec() == law.sample_period and attr.offset_sec() == 0.0


def _bad_law(**change):
    law = _estimator_law()
    data = law.to_json()
    for path, value in change.items():
        target = data
        keys = path.split(".")
        for k in keys[:-1]:
            target = target[int(k)] if k.isdigit() else target[k]
        target[keys[-1]] = value
    return data


@pytest.mark.parametrize(
    "change, words",
    [
        ({"sample_period_s": 0.0}, "sample_period = 0.0"),
        ({"sample_period_s": float("nan")}, "sample_period = nan"),
        ({"schema_version": 99}, "schema_version = 99"),
        ({"constants.0.value": [[1.0, 2.0]]}, "ae has shape (1, 2)"),
        ({"constants.3.value": [float("inf"), 1.0]}, "ff has non-finite"),
        ({"step.ops.0.terms": [{"matrix": "ae", "vectors": ["nope"]}]}, "'nope'"),
        ({"step.ops.1.op": "sqrt"}, "op 'sqrt'"),
    ],
)
def test_bad_laws_are_refused_with_the_field(change, words):
    from drake_ff.errors import ConfigError

    with pytest.raises(ConfigError) as e:
        from_json(_bad_law(**change))
    assert words in str(e.value), str(e.value)


def test_export_takes_a_saved_design(tmp_path, capsys):
    """--design FILE: the exported gains are the file's (a p = 2 design here)."""
    cfg = tmp_path / "p2.yaml"
    cfg.write_text("controller: !RobustFeedforward\n  p: 2\n")
    assert cli_main(["design", "--json", "--config", str(cfg)]) == 0
    saved = tmp_path / "design.json"
    saved.write_text(capsys.readouterr().out)
    out = tmp_path / "c"
    argv = ["export", "--design", str(saved), "--config", str(_short_yaml(tmp_path))]
    code = cli_main([*argv, "--out", str(out), "--allow-uncertified", "--no-check"])
    assert code == 0, capsys.readouterr().err
    data = json.loads((out / "controller.json").read_text())
    stored = json.loads(saved.read_text())
    assert data["design"]["joints"][0]["mu"] == stored["joints"][0]["mu"]
    # p = 2: two integrator states per joint in the exported law.
    assert {s["name"]: s["size"] for s in data["states"]}["w"] == 12


def test_export_refuses_the_realistic_servo_of_the_010_design(tmp_path, capsys):
    """The realistic servo of the 0.1.0 default design with the kinematic
    observer: its sampled loop, observer and delay included, is unstable on
    the rotor models; the refusal names the joints (joint 1 and the wrist).
    (With the motor-model observer the nominal loop is stable: separation.)"""
    cfg = _realistic_yaml(tmp_path, poles=True, kinematic=True)
    code, err = _cli(
        ["export", "--config", str(cfg), "--out", str(tmp_path / "c")], capsys
    )
    assert code == 2 and len(err.splitlines()) == 1, err
    named = set(re.findall(r"(joint\d) \|z\| = (\S+?)[;,)]", err))
    assert {j for j, _ in named} >= {"joint4", "joint5", "joint6"}, err
    assert all(float(z) >= 1.0 for _, z in named), err


def test_export_refuses_a_file_as_output_folder(tmp_path, capsys):
    target = tmp_path / "file.txt"
    target.write_text("not a folder")
    argv = ["export", "--config", str(EXPORT_YAML), "--allow-uncertified"]
    code, err = _cli([*argv, "--out", str(target)], capsys)
    assert code == 2 and len(err.splitlines()) == 1, err
    assert "file.txt" in err and "not a folder" in err
    assert target.read_text() == "not a folder"


def test_override_is_written_into_the_header(tmp_path, capsys):
    """An unstable design exported with --allow-uncertified says so at the top."""
    cfg = tmp_path / "bad.yaml"
    cfg.write_text(
        "deviations:\n  sampling:\n    rate: 1000.0\n    delay: 1\n"
        "    method: emulated\nsimulation:\n  duration: 0.2\n" + POLES_010
    )
    out = tmp_path / "c"
    argv = ["export", "--config", str(cfg), "--out", str(out), "--no-check"]
    code, err = _cli([*argv, "--allow-uncertified"], capsys)
    assert code == 0, err
    h = (out / HEADER).read_text()
    assert "EXPORTED WITH --allow-uncertified" in h
    top = re.sub(r"\n \* ?", " ", h.split("#ifndef")[0])  # the comment, unwrapped
    assert "UNSTABLE" in top, top
    # The emulated 0.1.0 design with one sample of delay: the wrist joints.
    unstable = dict(re.findall(r"(joint\d) \|z\| = (\d\.\d+)", top))
    assert set(unstable) == {"joint4", "joint5", "joint6"}, top
    assert all(1.0 < float(z) < 1.01 for z in unstable.values()), top
    assert "--allow-uncertified" in (out / "README.md").read_text().split("\n\n")[1]


def test_a_certified_design_exports_without_the_flag(tmp_path, capsys):
    """With drake_ff.sim.certificate, a stable certified design needs no flag."""
    certificate = pytest.importorskip("drake_ff.sim.certificate")
    from drake_ff.export.writer import certify

    path = _realistic_yaml(tmp_path, limit_scale=0.5)
    cfg = load_config(path)
    servo = controller_and_law(cfg)
    cert = certify(cfg, servo.design, servo.law)
    expected = certificate.certificate_for(cfg, servo.design, linearize=False)["ok"]
    assert cert["certified"] == (expected and cert["stable"])
    if not cert["certified"]:
        pytest.skip(f"the default design is not certified: {cert['reasons']}")
    out = tmp_path / "c"
    argv = ["export", "--config", str(path), "--out", str(out), "--no-check"]
    code, err = _cli(argv, capsys)
    assert code == 0, err
    assert "robustness certificate: passed" in (out / HEADER).read_text()
