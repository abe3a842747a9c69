"""``drake-ff export``: the exported folder, its checks, and its proof.

:func:`export_folder` writes, for a sampled configuration:

- ``drake_ff_controller.h`` / ``.c``: the law in C99 (:mod:`.emit_c`);
- ``controller.json``: the same law as data, schema version
  :data:`~drake_ff.export.law.SCHEMA_VERSION`;
- ``test_vectors.csv``: every sample of the Drake run (inputs the Drake
  controller read, voltage it output);
- ``check_vectors.c``: the driver that replays them (:mod:`.driver`);
- ``README.md``: how to call it and what to set on the hardware;
- ``.drake_ff_export``: the list of files written, so that a later export
  may replace them (and only them).

Refusals (ConfigError/DesignError, one line from the CLI, exit 2): a
continuous-time configuration; a design whose sampled nominal loop is
unstable or that is not certified, unless ``allow_uncertified`` (then the
reason is written at the top of the header); an output folder that holds
files this command did not write.

When a C compiler is present the export compiles the code with the strict
flags and replays the vectors, and writes the measured difference into the
header, controller.json and the summary.
"""

from __future__ import annotations

import csv
import io
import json
import re
import subprocess
import tempfile
from pathlib import Path

import numpy as np

import drake_ff
from drake_ff.config import LoopSpec
from drake_ff.design import Design
from drake_ff.errors import ConfigError, DesignError
from drake_ff.export import build, target
from drake_ff.export.driver import DRIVER_C
from drake_ff.export.emit_c import HEADER, SOURCE, emit
from drake_ff.export.law import DiscreteLaw
from drake_ff.files import atomic_write_text, ensure_dir, to_json_text
from drake_ff.loader import to_dict

MANIFEST = ".drake_ff_export"
JSON_FILE = "controller.json"
VECTORS = "test_vectors.csv"
README = "README.md"
FILES = (
    HEADER,
    SOURCE,
    JSON_FILE,
    VECTORS,
    build.DRIVER,
    target.TARGET_HEADER,
    target.TARGET_SOURCE,
    target.MAIN_LOOP,
    README,
    MANIFEST,
)
#: Relative difference the open-loop proof allows (C law against the Drake
#: law, to rounding).
REL_TOL = 1e-12


# --- Refusals -----------------------------------------------------------------


def check_out_dir(out: Path) -> Path:
    """The output folder, refused when it holds files export did not write."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ConfigError(f"--out {out}: exists and is not a folder; allowed: a folder")
    if out.is_dir():
        ours = set()
        manifest = out / MANIFEST
        if manifest.is_file():
            ours = set(manifest.read_text().split()) | {MANIFEST}
        others = sorted(p.name for p in out.iterdir() if p.name not in ours)
        if others:
            shown = ", ".join(others[:3]) + (" ..." if len(others) > 3 else "")
            raise ConfigError(
                f"--out {out}: holds {len(others)} file(s) drake-ff export did not "
                f"write ({shown}); allowed: a new or empty folder, or one a "
                "previous export wrote"
            )
    return ensure_dir(out)


def linear_step_map(law: DiscreteLaw):
    """``(S, M, P, Q)`` of one step while nothing saturates, desired = 0.

    ``s' = S s + M m`` and ``u = P s + Q m`` for the flat state ``s`` and the
    measured input ``m``, found by stepping the reference law from each unit
    direction (scaled by 1e-9 so that no limit is reached; the law is linear
    there, so the division back is exact up to rounding).
    """
    ns = sum(v.size for v in law.states)
    nm = law.step.inputs[0].size
    eps = 1e-9

    def run(s_flat, m):
        state, k = {}, 0
        for v in law.states:
            state[v.name] = list(s_flat[k : k + v.size])
            k += v.size
        u = law.step_once(state, m, np.zeros(law.step.inputs[1].size))
        return np.concatenate([state[v.name] for v in law.states]), u

    S, P = np.zeros((ns, ns)), np.zeros((law.n, ns))
    M, Q = np.zeros((ns, nm)), np.zeros((law.n, nm))
    for i in range(ns):
        e = np.zeros(ns)
        e[i] = eps
        s, u = run(e, np.zeros(nm))
        S[:, i], P[:, i] = s / eps, u / eps
    for i in range(nm):
        e = np.zeros(nm)
        e[i] = eps
        s, u = run(np.zeros(ns), e)
        M[:, i], Q[:, i] = s / eps, u / eps
    return S, M, P, Q


def sampled_loop_matrix(law: DiscreteLaw, design: Design) -> np.ndarray:
    """The law closed around the design's motor models at h: ``[x; s]_{k+1}``.

    Each joint's plant is its 3rd-order model (paper eq. 31, rotors only)
    discretized with zero-order hold, state stacked by quantity as the
    measured input ``[theta; theta'; theta'']`` (a law measuring only angles
    sees the first n entries); ``s`` is the law's flat state.
    """
    from scipy.linalg import expm

    n, h = law.n, law.sample_period
    Phi, Gam = np.zeros((3 * n, 3 * n)), np.zeros((3 * n, n))
    for j, d in enumerate(design):
        A, B = d.model.A, d.model.B
        E = np.zeros((4, 4))
        E[:3, :3], E[:3, 3:] = A, B
        Ed = expm(E * h)
        idx = [k * n + j for k in range(3)]
        Phi[np.ix_(idx, idx)] = Ed[:3, :3]
        Gam[idx, j] = Ed[:3, 3]
    S, M, P, Q = linear_step_map(law)
    nm = M.shape[1]
    Hm = np.eye(3 * n)[:nm]
    top = np.hstack([Phi + Gam @ Q @ Hm, Gam @ P])
    bottom = np.hstack([M @ Hm, S])
    return np.vstack([top, bottom])


def sampled_loop_poles(law: DiscreteLaw, design: Design) -> np.ndarray:
    """Eigenvalues of :func:`sampled_loop_matrix`."""
    return np.linalg.eigvals(sampled_loop_matrix(law, design))


def joint_spectral_radii(law: DiscreteLaw, design: Design) -> np.ndarray:
    """Largest |z| of each joint's sampled loop (the loops do not couple).

    The closed-loop matrix splits into independent blocks (its sparsity
    graph's connected components); a block belongs to the joint whose plant
    states it holds. Blocks without a plant state (registers no joint feeds
    back) count for every joint they touch through none, so they are left out.
    """
    from scipy.sparse.csgraph import connected_components

    A = sampled_loop_matrix(law, design)
    n = law.n
    count, labels = connected_components(np.abs(A) + np.abs(A.T) > 0, directed=False)
    radii = np.zeros(n)
    for c in range(count):
        idx = np.flatnonzero(labels == c)
        joints = {i % n for i in idx if i < 3 * n}
        if not joints:
            continue
        r = float(np.max(np.abs(np.linalg.eigvals(A[np.ix_(idx, idx)]))))
        for j in joints:
            radii[j] = max(radii[j], r)
    return radii


def certify(cfg: LoopSpec, design: Design, law: DiscreteLaw) -> dict:
    """Whether the design may be exported without an override.

    Two checks: the sampled nominal loop (:func:`sampled_loop_poles`) must
    be stable, and the robustness certificate of
    ``drake_ff.sim.certificate`` must pass; while that module is not part
    of drake_ff, a design counts as uncertified.

    Returns:
        ``{"stable", "spectral_radius", "certified", "reasons"}``.
    """
    poles = sampled_loop_poles(law, design)
    radius = float(np.max(np.abs(poles)))
    per_joint = joint_spectral_radii(law, design)
    reasons = []
    stable = radius < 1.0
    if not stable:
        bad = ", ".join(
            f"{d.name} |z| = {r:.4g}"
            for d, r in zip(design, per_joint, strict=True)
            if r >= 1.0
        )
        reasons.append(
            f"the sampled loop on the design's motor models is unstable "
            f"(largest |z| = {radius:.6g} >= 1 at h = {law.sample_period:g} s; "
            f"{bad})"
        )
    certificate = None
    try:
        from drake_ff.sim.certificate import certificate_for
    except ImportError:
        certified = False
        reasons.append(
            "no robustness certificate: drake_ff.sim.certificate is not "
            "part of this drake_ff"
        )
    else:
        c = certificate_for(cfg, design, linearize=False)
        certified = bool(c["ok"])
        certificate = {"ok": certified, "problems": list(c.get("problems", []))}
        if not certified:
            shown = certificate["problems"][:3]
            more = len(certificate["problems"]) - len(shown)
            reasons.append(
                "the robustness certificate fails: "
                + "; ".join(shown)
                + (f" (+{more} more)" if more > 0 else "")
            )
    return {
        "stable": stable,
        "spectral_radius": radius,
        "joint_spectral_radius": per_joint.tolist(),
        "certified": certified and stable,
        "certificate": certificate,
        "reasons": reasons,
    }


# --- Texts --------------------------------------------------------------------


def _columns(law: DiscreteLaw) -> list[str]:
    n = law.n
    names = ["k", "t"]
    names += [f"q0_{j + 1}" for j in range(n)] + [f"v_hold_{j + 1}" for j in range(n)]
    ns = sum(v.size for v in law.states)
    names += [f"state0_{i + 1}" for i in range(ns)]
    nm = law.step.inputs[0].size
    qty = ["theta", "theta_dot", "theta_ddot"][: nm // n]
    names += [f"{q}_{j + 1}" for q in qty for j in range(n)]
    dq = ["theta_d", "theta_d_dot", "theta_d_ddot", "theta_d_dddot"]
    names += [f"{q}_{j + 1}" for q in dq for j in range(n)]
    names += [f"voltage_{j + 1}" for j in range(n)]
    return names


def vectors_csv(law: DiscreteLaw, run) -> str:
    """The test vectors as CSV text (every number with 17 significant digits)."""
    v = run.vectors
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(_columns(law))
    start = [repr(float(x)) for x in np.concatenate([run.q0, run.v_hold, run.state0])]
    for k in range(len(v["t"])):
        row = [str(k), repr(float(v["t"][k]))] + start
        for name in ("measured", "desired", "voltage"):
            row += [repr(float(x)) for x in v[name][k]]
        w.writerow(row)
    return buf.getvalue()


def preamble(
    law: DiscreteLaw, design: Design, cert: dict, check: dict | None, overridden: bool
) -> str:
    """The header's opening comment."""
    names = ", ".join(f"[{j}] {d.name}" for j, d in enumerate(design))
    flops = law.flops()
    lines = [
        f"{HEADER}: generated by drake-ff export (drake_ff "
        f"{drake_ff.__version__}). Do not edit; re-export instead.",
        "",
        law.description,
        f"Sample period h = {law.sample_period:g} s; call drake_ff_step once "
        "per sample.",
        "",
        f"JOINT ORDER (every array of n = {law.n}): {names}; the order of the "
        "motor file and of all of drake_ff.",
        "SIGN CONVENTION: angles, velocities, accelerations and voltages are "
        "all in each joint's positive direction (drake_ff's: the motor file's "
        "gear_ratio is |G|; its motor_direction, the sign of the sourced G, "
        "says which way the motor shaft turns for a positive joint angle). "
        "An encoder on the motor shaft gives theta = motor_direction * counts "
        "* 2 pi / (counts_per_rev * |G|) [rad]; a positive voltage drives the "
        "joint in its positive direction.",
        "UNITS: rad, rad/s, rad/s^2, rad/s^3, V, s.",
        "",
        "COST: drake_ff_step does "
        f"{flops['multiplications']} multiplications, {flops['additions']} "
        f"additions, {flops['divisions']} divisions, {flops['comparisons']} "
        f"comparisons, {flops['tanh_calls']} tanh calls = {flops['total']} "
        "floating-point operations (DRAKE_FF_FLOPS_PER_STEP), counted from the "
        "non-zero entries of its matrices; no loops, no branches but the "
        "limits, no allocation.",
        "",
        "EXACTNESS: every operation is the one the Drake diagram evaluates, in "
        "its order: each matrix-vector product row by row with its non-zero "
        "products summed left to right (the order of Eigen's matrix-vector "
        "product in Drake's LinearSystem and MatrixGain), separate products "
        "added afterwards as in Drake's AffineSystem, limits in Drake's "
        "Saturation order; constants are written with 17 significant digits "
        "(they read back to the same doubles). IEEE double arithmetic in the "
        "same order gives the same bits, provided the compiler does not "
        "contract a * b + c into a fused multiply-add: compile with "
        "-ffp-contract=off (GCC's default under -std=c99) and never with "
        "-ffast-math.",
    ]
    if check is None:
        lines.append(
            "Measured at export: not measured (no C compiler was found); run "
            "check_vectors.c (see README.md)."
        )
    else:
        lines.append(
            f"Measured at export (this file, {check['compiler']}, on "
            f"{check['rows']} samples of test_vectors.csv, from the state the "
            f"Drake servo started from): {check['differing']} voltages differ "
            "from the Drake simulation's; largest relative difference "
            f"{check['max_rel_diff']:.3g}. drake_ff_init gives that start state "
            f"with {check['init_differing']} of {check['init_state_entries']} "
            f"entries differing (largest relative difference "
            f"{check['init_max_rel_diff']:.3g})."
        )
    lines += [
        "",
        "CERTIFICATION: sampled nominal loop "
        + ("stable" if cert["stable"] else "UNSTABLE")
        + f" (largest |z| = {cert['spectral_radius']:.6f}); robustness "
        "certificate: " + ("passed" if cert["certified"] else "none") + ".",
    ]
    if overridden:
        lines.append(
            "WARNING: EXPORTED WITH --allow-uncertified. "
            + " ".join(r[0].upper() + r[1:] + "." for r in cert["reasons"])
            + " Do not run this on hardware before the design is certified."
        )
    return "\n".join(lines)


def readme(law: DiscreteLaw, design: Design, limits, check, overridden) -> str:
    n = law.n
    nm = law.step.inputs[0].size
    flops = law.flops()["total"]
    lim = ", ".join(f"{x:g}" for x in limits) if limits is not None else "none"
    measured = (
        "theta (n), theta' (n), theta'' (n) [rad, rad/s, rad/s^2], stacked by "
        "quantity (all joints' angles first)"
        if nm == 3 * n
        else "the counted joint angles (n) [rad]: `drake_ff_angle_from_counts(counts, "
        "measured)` from the encoder counts in each joint's positive direction; "
        "the law estimates the velocity and acceleration itself"
    )
    proof = (
        "not run at export (no C compiler)"
        if check is None
        else f"{check['differing']} of {check['rows'] * n} voltages differ, "
        f"largest relative difference {check['max_rel_diff']:.3g}; drake_ff_init "
        f"differs from the Drake start state in {check['init_differing']} of "
        f"{check['init_state_entries']} entries (largest relative difference "
        f"{check['init_max_rel_diff']:.3g})"
    )
    warning = (
        "\n**Exported with `--allow-uncertified`: read the warning at the top "
        "of drake_ff_controller.h before using it.**\n"
        if overridden
        else ""
    )
    return f"""# drake_ff controller (exported)
{warning}
{law.description}

Sample period h = {law.sample_period:g} s, {n} joints in the motor file's order
({", ".join(d.name for d in design)}). C99, only `<math.h>`, no allocation, no
modifiable globals; {flops} floating-point operations per step.

## Call it

```c
#include "drake_ff_controller.h"
drake_ff_state s;                        /* the whole controller memory */
drake_ff_init(&s, q0, v_hold);            /* once, arm at rest at q0 [rad] */
/* every h seconds, at the sample instant: */
drake_ff_step(&s, measured, desired, voltage);
```

- `measured[{nm}]`: {measured}.
- `desired[{4 * n}]`: theta_d, theta_d', theta_d'', theta_d''' (n each)
  [rad, rad/s, rad/s^2, rad/s^3].
- `voltage[{n}]`: armature voltages [V] to apply from this sample to the next.
- `v_hold`: the voltage that holds the arm at rest at `q0` (R times the
  current against gravity); zeros for a start without load.

Build: `cc -std=c99 -O2 -ffp-contract=off -c drake_ff_controller.c`.

## What you must set on your hardware

- **Encoder scaling**: the law takes joint angles in rad. From motor-shaft
  counts: `theta = motor_direction * counts * 2 pi / (counts_per_rev * |G|)`
  (motor_direction and |G| from the motor file), zeroed at the arm's
  reference pose.
- **Amplifier gain**: the output is the armature voltage [V]; divide by your
  amplifier's gain [V/V] (or per DAC count) and check its sign per joint.
- **Limits**: the law clips at {lim} V (from the motor file). Your amplifier,
  current limits, joint limits and an emergency stop are your safety, not
  this code.
- **Encoder counters wrap**: a hardware counter of b bits wraps modulo 2^b.
  `drake_ff_encoder_update` (`drake_ff_target.h`) takes the raw counter
  values every sample and keeps the unwrapped count: the difference modulo
  2^b taken as signed, right for any motion of less than half the counter's
  range per sample.
- **v_hold, measured on the arm**: hold the arm still at `q0` with any slow
  position loop (a PI on the angle is enough), read each joint's steady
  armature current `i_j`; then
  `v_hold_j = R_j i_j` (R from the motor file, or measured at stall: the
  voltage over the current with the rotor blocked). The model's value is
  `R_j g_j(q0) / (|G_j| Km_j)` with the gravity torque `g(q0)`; both should
  agree within the friction's share. Zeros (a start without load) are safe
  but the first samples then pull the arm down until the integrator catches
  up.

## On the target

- `drake_ff_target.h` / `.c`: `drake_ff_desired(k, desired)` gives the
  configured trajectory at sample k from a table (the same doubles the
  Drake servo read; beyond the table the last angles held at rest), and the
  encoder unwrapping above.
- `main_loop_example.c`: a fixed-rate loop on `CLOCK_MONOTONIC` absolute
  deadlines: read the encoders, step the law, write the voltages, kick the
  watchdog; a step that ends after its deadline is an overrun (counted,
  three in a row stop the amplifiers). Replace its four stubs with your
  hardware's calls; it compiles with the strict flags below and runs as is.

## Proof

`test_vectors.csv` holds every sample of the Drake simulation this law was
exported from (columns: k, t, q0_*, v_hold_* (the init arguments) and
state0_* (the state the Drake servo started from), all three the same on
every row, then the measured and desired inputs and the voltage Drake
computed). `check_vectors` compares `drake_ff_init(q0, v_hold)` with
`state0`, then steps from `state0`.
Replay it:

```sh
cc -std=c99 -O2 -ffp-contract=off check_vectors.c drake_ff_controller.c \\
   -lm -o check_vectors
./check_vectors < test_vectors.csv > computed.csv
```

At export: {proof}. `controller.json` is the same law as data (matrices,
limits, the order of operations) for other languages.
"""


# --- The export -----------------------------------------------------------------


def run_check(folder: Path, law: DiscreteLaw) -> dict:
    """Compiles the folder's C with the driver and replays the vectors."""
    with tempfile.TemporaryDirectory(prefix="drake_ff_check_") as tmp:
        exe = build.build_driver(folder, Path(tmp))
        with open(folder / VECTORS, "rb") as f:
            proc = subprocess.run([str(exe)], stdin=f, capture_output=True, timeout=120)
        main_loop = target.run_main_loop(folder, Path(tmp))
    if proc.returncode == 2:
        raise build.CompilerError(f"check_vectors: {proc.stderr.decode().strip()}")
    computed = np.loadtxt(io.StringIO(proc.stdout.decode()), delimiter=",", ndmin=2)
    expected = np.loadtxt(folder / VECTORS, delimiter=",", skiprows=1, ndmin=2)[
        :, -law.n :
    ]
    diff = np.abs(computed - expected)
    scale = np.abs(expected)
    with np.errstate(divide="ignore", invalid="ignore"):
        rel = np.where(diff == 0, 0.0, diff / scale)
    m = re.search(
        r"init: (\d+) state entries, differing (\d+), max abs diff (\S+), "
        r"max rel diff (\S+)",
        proc.stderr.decode(),
    )
    if m is None:
        raise build.CompilerError(f"check_vectors: {proc.stderr.decode().strip()}")
    return {
        "init_state_entries": int(m[1]),
        "init_differing": int(m[2]),
        "init_max_rel_diff": float(m[4]),
        "compiler": build.find_compiler(),
        "flags": build.STRICT_FLAGS + build.EXACT_FLAGS,
        "rows": int(expected.shape[0]),
        "differing": int(np.count_nonzero(computed != expected)),
        "max_abs_diff": float(diff.max()) if diff.size else 0.0,
        "max_rel_diff": float(rel.max()) if rel.size else 0.0,
        "driver_status": proc.returncode,
        "main_loop_example": main_loop,
    }


def export_folder(
    cfg: LoopSpec,
    out,
    *,
    design: Design | None = None,
    allow_uncertified: bool = False,
    check: bool = True,
    keep_run: bool = False,
) -> dict:
    """Writes the exported folder (module docstring); returns its summary.

    Args:
        cfg: a configuration with a sample rate (``deviations.sampling.rate``;
            examples/realistic.yaml or ``--scenario realistic``: the realistic
            servo).
        out: the output folder (new, empty, or written by a previous export).
        design: the design to export (default ``design_for(cfg)``).
        allow_uncertified: export a design that is unstable or uncertified;
            the reasons are written at the top of the header.
        check: compile and replay the vectors when a compiler is present.
        keep_run: also return the recorded Drake run (key ``run``, a
            :class:`~drake_ff.export.runs.Run`; not JSON).

    Raises:
        ConfigError: continuous time, a foreign output folder, bad options.
        DesignError: an unstable or uncertified design without the override.
    """
    from drake_ff.export.runs import controller_and_law, record_run

    out = Path(out)
    built = controller_and_law(cfg, design)
    law, design = built.law, built.design
    cert = certify(built.cfg, design, law)
    if not (cert["stable"] and cert["certified"]) and not allow_uncertified:
        raise DesignError(
            "export refused: " + "; ".join(cert["reasons"]) + "; allowed: a "
            "stable, certified design, or --allow-uncertified (written into the "
            "header)"
        )
    check_out_dir(out)
    run = record_run(built)
    limits = None
    try:
        limits = law.const("voltage_limit").array()
    except KeyError:
        pass
    overridden = not (cert["stable"] and cert["certified"])

    def write_all(check_result):
        texts = emit(law, preamble(law, design, cert, check_result, overridden))
        texts[build.DRIVER] = DRIVER_C
        texts |= target.target_files(law, run)
        data = law.to_json()
        data |= {
            "generator": f"drake-ff export (drake_ff {drake_ff.__version__})",
            "certification": cert,
            "allow_uncertified": overridden,
            "design": design.to_json(),
            "config": to_dict(built.cfg),
            "test_vectors": {
                "file": VECTORS,
                "rows": len(run.vectors["t"]),
                "q0": run.q0,
                "v_hold": run.v_hold,
                "open_loop_check": check_result,
            },
        }
        texts[JSON_FILE] = to_json_text(data)
        texts[README] = readme(law, design, limits, check_result, overridden)
        for name, text in texts.items():
            atomic_write_text(out / name, text)

    atomic_write_text(out / MANIFEST, "\n".join(FILES) + "\n")
    atomic_write_text(out / VECTORS, vectors_csv(law, run))
    write_all(None)
    result = None
    if check and build.find_compiler() is not None:
        result = run_check(out, law)
        write_all(result)
    return {
        "out": str(out),
        "files": list(FILES[:-1]),
        "sample_period_s": law.sample_period,
        "flops_per_step": law.flops(),
        "certification": cert,
        "allow_uncertified": overridden,
        "open_loop_check": result,
        "rows": len(run.vectors["t"]),
        **({"run": run} if keep_run else {}),
    }


def load_law(folder) -> DiscreteLaw:
    """The law of an exported folder (from its controller.json)."""
    from drake_ff.export.law import from_json

    return from_json(json.loads((Path(folder) / JSON_FILE).read_text()))
