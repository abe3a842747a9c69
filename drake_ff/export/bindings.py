"""The discrete law of drake_ff's sampled compensator, in its Drake order.

:func:`discrete_compensator_law` reads the matrices of
:class:`drake_ff.systems.discrete_compensator.DiscreteCompensator` (its
``discrete_law()``, the module's documented difference equations) and writes
its sample-to-sample arithmetic as a :class:`~drake_ff.export.law.DiscreteLaw`,
operation by operation in the order the Drake blocks evaluate it, so that
the C code computes the same bits. Nothing is re-derived: every matrix is the
system's own.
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

DESIGN_SRC = "drake_ff.design (pole placement of the configured design)"
MOTOR_SRC = "the motor file (models/puma560_motors.yaml unless configured)"


def _desired_vector(n: int) -> Vector:
    return Vector(
        "desired",
        4 * n,
        "[theta_d (n) rad; theta_d' (n) rad/s; theta_d'' (n) rad/s^2; "
        "theta_d''' (n) rad/s^3], stacked by quantity",
    )


def discrete_compensator_law(law: dict, design: Design) -> DiscreteLaw:
    """The C law of :class:`drake_ff.systems.discrete_compensator.DiscreteCompensator`.

    ``law`` is its ``discrete_law()`` (the matrices of the module's
    difference equations). Per sample, in the Drake diagram's order::

        u_raw = [C, D, F] @ [w; y; r]        (one MatrixGain, row by row)
        u     = clip(u_raw, -V, V)           (Saturation; none if V is inf)
        aw    = u - u_raw                    (MatrixGain [I, -I])
        w'    = Ad w + [Bd, Ed] @ [y; aw]    (the integrators' LinearSystem)
        a'    = r                            (d = 1: the second ZeroOrderHold)
        r'    = u                            (the first ZeroOrderHold)

    and the applied voltage is ``u`` (d = 0) or the old ``r`` (d = 1). The
    held start is the system's ``set_state`` of the continuous holding
    state: ``v = k0 (voltage / k0)``, ``w_1 = ((1 - F_jj) v) / C_j1``,
    ``r = a = v``.

    Raises:
        ConfigError: a law with a feature the binding does not know (a
            non-zero friction feedforward), so nothing is exported that the
            C code would not reproduce.
    """
    n, p, h, delay = law["n"], law["p"], law["period"], law["delay"]
    for key in ("friction_up", "friction_down", "friction_gain"):
        if key in law and np.any(np.asarray(law[key]) != 0):
            raise ConfigError(
                f"discrete_law()[{key!r}] is non-zero: the friction feedforward "
                "is not bound to the C export yet; allowed: a law without it"
            )
    limit = np.asarray(law["limit"], dtype=float)
    saturate = bool(np.all(np.isfinite(limit)))
    src = (
        f"drake_ff.systems.discrete_compensator.discrete_law (method "
        f"{law['method']!r}, h = {h:g} s, delay {delay})"
    )
    k0 = np.array([d.k0 for d in design])
    gain = np.array([d.K[0] + d.k0 * d.mu_z[0] for d in design])
    one_minus_f = np.zeros(n)
    c_first = np.ones(n)
    scatter = np.zeros((p * n, n))
    for j in range(n):
        c = law["C"][j, p * j]
        if c != 0.0:
            one_minus_f[j] = 1.0 - law["F"][j, j]
            c_first[j] = c
            scatter[p * j, j] = 1.0
    states = [
        Vector("w", p * n, "integrator states, joint-major [w_1 (w_1'), ..]"),
        Vector("r", n, "last computed (clipped) voltage u_{k-1} [V]"),
    ]
    if delay:
        states.append(Vector("a", n, "voltage being applied, u_{k-2} [V]"))
    consts = [
        Const("sample_period", h, "sample period h [s]", "configuration"),
        Const("ad", law["Ad"], "integrators' state matrix Ad", src),
        Const(
            "bd_ed",
            np.hstack([law["Bd"], law["Ed"]]),
            "[Bd, Ed]: integrators' input matrix on [y (7n); u - u_raw (n)] "
            "(Ed: back-calculation anti-windup on every integrator state, "
            f"T_t = {law['anti_windup_time_constant']:g} s)",
            src,
        ),
        Const(
            "cdf",
            np.hstack([law["C"], law["D"], law["F"]]),
            "[C, D, F]: u_raw = C w + D y + F r [V] (D holds the state "
            "feedback and the previewed model-inverse feedforward, "
            f"tau = {law.get('preview_s', 0.0):g} s)",
            src,
        ),
        Const(
            "hold_gain",
            gain,
            "K1 + k0 mu_z1 per joint [V/rad]: the continuous law's gain on a "
            "constant angle error at rest (the held start)",
            DESIGN_SRC,
        ),
        Const(
            "k0", k0, "k0 per joint [-]: the inner loop's reference gain", DESIGN_SRC
        ),
        Const(
            "one_minus_f",
            one_minus_f,
            "1 - F_jj per joint (0 where C_j1 = 0)",
            src,
        ),
        Const("c_first", c_first, "C_j1: the gain of each joint's first state", src),
        Const(
            "init_scatter",
            scatter,
            "places each joint's first integrator state (the others start at 0)",
            "the state layout of discrete_law (joint-major)",
        ),
    ]
    if saturate:
        consts.append(
            Const("voltage_limit", limit, "|v| limit per joint [V]", MOTOR_SRC)
        )
    init = Program(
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
            Vector("v0", n, "continuous law's start voltage [V]"),
            Vector("wc", n, "continuous law's first state v0 / k0"),
            Vector("v", n, "start voltage k0 wc [V]"),
            Vector("fv", n, "(1 - F) v [V]"),
            Vector("w1", n, "first integrator state per joint"),
        ],
        outputs=[],
        ops=[
            Elementwise("g", "mul", "hold_gain", "q0"),
            Elementwise("v0", "add", "v_hold", "g"),
            Elementwise("wc", "div", "v0", "k0"),
            Elementwise("v", "mul", "k0", "wc"),
            Elementwise("fv", "mul", "one_minus_f", "v"),
            Elementwise("w1", "div", "fv", "c_first"),
            Affine("w", [("init_scatter", ["w1"])]),
            Elementwise("r", "copy", "v"),
        ]
        + ([Elementwise("a", "copy", "v")] if delay else []),
    )
    temps = [
        Vector("u_raw", n, "unclipped voltage [V]"),
        Vector("u", n, "clipped voltage of this sample [V]"),
        Vector("aw", n, "anti-windup signal u - u_raw [V]"),
        Vector("wn", p * n, "next integrator state"),
    ]
    ops = [Affine("u_raw", [("cdf", ["w", "measured", "desired", "r"])])]
    if saturate:
        ops.append(Elementwise("u", "clip", "u_raw", "voltage_limit"))
    else:
        ops.append(Elementwise("u", "copy", "u_raw"))
    ops += [
        Elementwise("aw", "sub", "u", "u_raw"),
        Affine("wn", [("ad", ["w"]), ("bd_ed", ["measured", "desired", "aw"])]),
        Elementwise("voltage", "copy", "r" if delay else "u"),
        Assign("w", "wn"),
    ]
    if delay:
        ops.append(Assign("a", "r"))
    ops.append(Assign("r", "u"))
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
        outputs=[
            Vector(
                "voltage",
                n,
                "armature voltages to apply until the next sample [V]"
                + (
                    " (computed at the previous sample: one-sample delay)"
                    if delay
                    else ""
                ),
            )
        ],
        ops=ops,
    )
    return DiscreteLaw(
        n=n,
        sample_period=h,
        states=states,
        consts=consts,
        init=init,
        step=step,
        description=(
            "The paper's robust feedforward compensator as a sampled-data law "
            f"(drake_ff.systems.discrete_compensator, {law['method']} design) at "
            f"h = {h:g} s with a computation delay of {delay} sample(s)"
            + (
                ", saturation and back-calculation anti-windup on every "
                "integrator state"
                if saturate
                else ""
            )
            + "."
        ),
        facts={
            "joint_names": [d.name for d in design],
            "p": p,
            "method": law["method"],
            "delay_samples": delay,
            "preview_s": law.get("preview_s", 0.0),
            "anti_windup_time_constant_s": law["anti_windup_time_constant"],
        },
    )
