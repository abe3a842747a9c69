"""Discrete laws of drake_ff's sampled controllers, in their Drake order.

Each function here reads a Drake controller's own matrices and writes its
sample-to-sample arithmetic as a :class:`~drake_ff.export.law.DiscreteLaw`,
operation by operation in the order the Drake blocks evaluate it, so that
the C code computes the same bits.

:func:`sampled_variant_law` is the sampled compensator of the robustness
studies (:class:`drake_ff.studies.robustness.CompensatorVariant` with a
sample period): ZOH-discretized integrators, a ZeroOrderHold on the raw
voltage, a Saturation after it and back-calculation anti-windup. In that
diagram all discrete states update together at ``t_k`` from the values
before the update, so at sample ``k``::

    aw_k     = sat(h_k) - h_k              (h_k: the raw voltage held from k-1)
    w_{k+1}  = Ad w_k + Bd [y_k; aw_k]
    h_{k+1}  = [I, D] [C w_k; y_k]         (the raw voltage of sample k)
    u_k      = sat(h_{k+1})                applied on [t_k, t_{k+1})

with ``y = [theta, theta', theta'' (measured); theta_d, theta_d', theta_d'';
theta_d''']``. The anti-windup correction therefore acts one sample late, as
in the Drake diagram it is proven equal to.
"""

from __future__ import annotations

import numpy as np

from drake_ff.design import Design
from drake_ff.errors import ConfigError
from drake_ff.export.law import (
    Affine,
    Assign,
    Const,
    DiscreteLaw,
    Elementwise,
    Program,
    Vector,
)
from drake_ff.systems.compensator import compensator_matrices

DESIGN_SRC = "drake_ff.design (pole placement of the configured design)"
MOTOR_SRC = "the motor file (models/puma560_motors.yaml unless configured)"


def _desired_vector(n: int) -> Vector:
    return Vector(
        "desired",
        4 * n,
        "[theta_d (n) rad; theta_d' (n) rad/s; theta_d'' (n) rad/s^2; "
        "theta_d''' (n) rad/s^3], stacked by quantity",
    )


def _init_program(design: Design, law_states: list) -> tuple[Program, list]:
    """The held start of drake_ff's closed loop (set_initial_conditions).

    ``voltage = v_hold + (K1 + k0 mu_z1) q0`` is what the law must output at
    rest at ``q0`` with the desired trajectory at rest at zero; the first
    integrator state of each joint is ``voltage / k0`` (holding_state), the
    others zero, and the held raw voltage ``k0 w``.
    """
    n, p = len(design), design.p
    gain = np.array([d.K[0] + d.k0 * d.mu_z[0] for d in design])
    k0 = np.array([d.k0 for d in design])
    scatter = np.zeros((p * n, n))
    for j in range(n):
        scatter[p * j, j] = 1.0
    consts = [
        Const(
            "hold_gain",
            gain,
            "K1 + k0 mu_z1 per joint [V/rad]: the law's static gain on a "
            "constant angle error at rest",
            DESIGN_SRC,
        ),
        Const(
            "k0", k0, "k0 per joint [-]: the inner loop's reference gain", DESIGN_SRC
        ),
        Const(
            "init_scatter",
            scatter,
            "places w_j = voltage_j / k0_j into the first integrator state of "
            "each joint (the others start at 0)",
            "the state layout of drake_ff.systems.compensator",
        ),
    ]
    program = Program(
        inputs=[
            Vector("q0", n, "joint angles at the held start [rad]"),
            Vector(
                "v_hold",
                n,
                "voltage that holds the arm at rest at q0 [V] (R * current "
                "against gravity)",
            ),
        ],
        temporaries=[
            Vector("g", n, "hold_gain * q0 [V]"),
            Vector("v0", n, "voltage the law outputs at the start [V]"),
            Vector("w0", n, "first integrator state per joint [V]"),
        ],
        outputs=[],
        ops=[
            Elementwise("g", "mul", "hold_gain", "q0"),
            Elementwise("v0", "add", "v_hold", "g"),
            Elementwise("w0", "div", "v0", "k0"),
            Affine("w", [("init_scatter", ["w0"])]),
            Elementwise("held", "mul", "k0", "w0"),
        ],
    )
    return program, consts


def sampled_variant_law(
    design: Design,
    sample_period: float,
    *,
    voltage_limit=None,
    anti_windup_time_constant: float = 0.005,
    motor_source: str = MOTOR_SRC,
) -> DiscreteLaw:
    """The law of ``CompensatorVariant(design, sample_period=h, ...)``.

    Args:
        design: the design the variant is built from.
        sample_period: h [s] (> 0).
        voltage_limit: per-joint |v| limit [V], or None (no saturation).
        anti_windup_time_constant: T_t [s] of the back-calculation.
        motor_source: where the voltage limit comes from (for the comments).
    """
    from drake_ff.studies.robustness import _zoh_discretize

    if not sample_period > 0:
        raise ConfigError(
            f"sample_period = {sample_period!r}; allowed: > 0 [s] (a "
            "continuous-time compensator has no discrete law to export)"
        )
    n, p = len(design), design.p
    A, B, C, D = compensator_matrices(design)
    saturate = voltage_limit is not None
    Baw = np.zeros((p * n, n))
    if saturate:
        for j, d in enumerate(design):
            Baw[p * j + p - 1, j] = 1.0 / (d.k0 * anti_windup_time_constant)
    Ad, Bd = _zoh_discretize(A, np.hstack([B, Baw]), sample_period)
    raw = np.hstack([np.eye(n), D])
    states = [
        Vector("w", p * n, "integrator states [w_1 (w_1'), ..., w_n (w_n')]"),
        Vector("held", n, "raw (unsaturated) voltage of the previous sample [V]"),
    ]
    init, init_consts = _init_program(design, states)
    consts = [
        Const("sample_period", sample_period, "sample period h [s]", "configuration"),
        Const(
            "ad",
            Ad,
            "integrators' discrete state matrix, expm(A h)",
            "compensator_matrices(design), zero-order hold at h",
        ),
        Const(
            "bd",
            Bd if saturate else Bd[:, : 7 * n],
            "integrators' discrete input matrix on [measured (3n); desired (4n)"
            + ("; anti-windup (n)]" if saturate else "]")
            + ", zero-order hold at h",
            "compensator_matrices(design) and the anti-windup gains "
            "1/(k0 T_t) on each joint's last integrator",
        ),
        Const("c", C, "output matrix of the integrators [V per state]", DESIGN_SRC),
        Const(
            "raw",
            raw,
            "[I, D]: raw voltage = C w + D [measured; desired] [V]",
            "compensator_matrices(design): the feedforward and static feedback",
        ),
    ] + init_consts
    temps = [
        Vector("wn", p * n, "next integrator state"),
        Vector("cw", n, "C w [V]"),
        Vector("raw_v", n, "unsaturated voltage of this sample [V]"),
    ]
    ops = []
    bd_inputs = ["measured", "desired"]
    if saturate:
        lim = np.asarray(voltage_limit, dtype=float).reshape(-1)
        if lim.shape != (n,) or not np.all(lim > 0):
            raise ConfigError(
                f"voltage_limit = {lim.tolist()}; allowed: {n} numbers > 0 [V]"
            )
        consts.append(
            Const("voltage_limit", lim, "|v| limit per joint [V]", motor_source)
        )
        temps = [
            Vector("sat_prev", n, "saturated held voltage [V]"),
            Vector("aw", n, "anti-windup signal sat(h) - h [V]"),
        ] + temps
        ops += [
            Elementwise("sat_prev", "clip", "held", "voltage_limit"),
            Elementwise("aw", "sub", "sat_prev", "held"),
        ]
        bd_inputs.append("aw")
    ops += [
        Affine("wn", [("ad", ["w"]), ("bd", bd_inputs)]),
        Affine("cw", [("c", ["w"])]),
        Affine("raw_v", [("raw", ["cw", "measured", "desired"])]),
    ]
    if saturate:
        ops.append(Elementwise("voltage", "clip", "raw_v", "voltage_limit"))
    else:
        ops.append(Elementwise("voltage", "copy", "raw_v"))
    ops += [Assign("w", "wn"), Assign("held", "raw_v")]
    step = Program(
        inputs=[
            Vector(
                "measured",
                3 * n,
                "[theta (n) rad; theta' (n) rad/s; theta'' (n) rad/s^2], "
                "stacked by quantity",
            ),
            _desired_vector(n),
        ],
        temporaries=temps,
        outputs=[Vector("voltage", n, "armature voltages to apply until k+1 [V]")],
        ops=ops,
    )
    return DiscreteLaw(
        n=n,
        sample_period=sample_period,
        states=states,
        consts=consts,
        init=init,
        step=step,
        description=(
            "The paper's robust feedforward compensator sampled at h with "
            "zero-order hold (drake_ff.studies.robustness.CompensatorVariant)"
            + (", saturation and back-calculation anti-windup" if saturate else "")
            + "; measured theta, theta', theta'' are inputs (no estimator)."
        ),
        facts={
            "joint_names": [d.name for d in design],
            "p": p,
            "anti_windup_time_constant_s": anti_windup_time_constant
            if saturate
            else None,
        },
    )
