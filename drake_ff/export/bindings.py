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
from drake_ff.export.law import (
    Affine,
    Assign,
    Const,
    DiscreteLaw,
    Elementwise,
    Program,
    Vector,
)
from drake_ff.systems.discrete_law import SampledLaw

DESIGN_SRC = "drake_ff.design (pole placement of the configured design)"
MOTOR_SRC = "the motor file (the robot's shipped one unless configured)"


def _desired_vector(n: int) -> Vector:
    return Vector(
        "desired",
        4 * n,
        "[theta_d (n) rad; theta_d' (n) rad/s; theta_d'' (n) rad/s^2; "
        "theta_d''' (n) rad/s^3], stacked by quantity",
    )


def _friction_ops(law: SampledLaw, n: int) -> tuple[list, list, list]:
    """Consts, temporaries and ops of the Coulomb feedforward ``f(y)``.

    As the Drake system's C++ blocks evaluate it: ``x = (1/v_s) theta_d' +
    (tau/v_s) theta_d'' + (tau^2 / (2 v_s)) jerk`` (one MatrixGain row, a sum
    in variable order), the ramp ``s = clip(x, -1, 1)`` (a Saturation),
    ``f = (g T_up) max(s, 0) + (g T_down) min(s, 0)`` (a MatrixGain on the
    two clipped copies).
    """
    tau = law.preview_s
    vs = float(law.friction_velocity)
    ramp = np.zeros((n, 4 * n))
    for j in range(n):
        ramp[j, n + j] = 1.0 / vs
        ramp[j, 2 * n + j] = tau / vs
        ramp[j, 3 * n + j] = 0.5 * tau**2 / vs
    g = np.asarray(law.friction_gain, dtype=float)
    src = "the motor file's Coulomb friction (Tc+, Tc-) and R / (|G| Km)"
    consts = [
        Const(
            "friction_ramp",
            ramp,
            "previewed desired velocity over the ramp half width, v / v_s, "
            f"v = theta_d' + tau theta_d'' + tau^2/2 jerk, tau = {tau:g} s, "
            f"v_s = {vs:g} rad/s",
            "discrete_law preview and friction_velocity",
        ),
        Const(
            "friction_unit",
            np.ones(n),
            "ramp limits +-1 [-]",
            "module docstring",
        ),
        Const(
            "friction_up_v",
            g * np.asarray(law.friction_up, dtype=float),
            "R T_up / (|G| Km) [V]: voltage against Coulomb friction for "
            "positive joint speed",
            src,
        ),
        Const(
            "friction_down_v",
            g * np.asarray(law.friction_down, dtype=float),
            "R T_down / (|G| Km) [V]: the same for negative joint speed",
            src,
        ),
    ]
    temps = [
        Vector("fv", n, "v / v_s [-]"),
        Vector("fs", n, "clip(v / v_s, -1, 1) [-]"),
        Vector("fp", n, "max(s, 0)"),
        Vector("fm", n, "min(s, 0)"),
        Vector("fa", n, "up part [V]"),
        Vector("fb", n, "down part [V]"),
        Vector("fric", n, "friction feedforward f [V]"),
    ]
    ops = [
        Affine("fv", [("friction_ramp", ["desired"])]),
        Elementwise("fs", "clip", "fv", "friction_unit"),
        Elementwise("fp", "max0", "fs"),
        Elementwise("fm", "min0", "fs"),
        Elementwise("fa", "mul", "friction_up_v", "fp"),
        Elementwise("fb", "mul", "friction_down_v", "fm"),
        Elementwise("fric", "add", "fa", "fb"),
    ]
    return consts, temps, ops


def discrete_compensator_law(
    law: SampledLaw, design: Design, sensing=None, desired_start=None
) -> DiscreteLaw:
    """The C law of the sampled servo: observer and compensator.

    ``law`` is the DiscreteCompensator's ``discrete_law()`` (the module's
    difference equations); ``sensing`` its
    :class:`~drake_ff.systems.encoder.EncoderSensing`, or None. Per sample,
    in the Drake diagram's order::

        e     = Co xo + Do q_meas             (observer output: q'_hat, q''_hat)
        f     = friction feedforward (y)       (when the law has it)
        u_raw = [C, D, F, I, -F] @ [w; y; r; f; fh]  (one MatrixGain, row by
                                              row; fh = f of the previous
                                              sample, d = 1 with friction)
        u     = clip(u_raw, -V, V)            (Saturation; none if V is inf)
        w'    = Ad w + [Bd, Ed, -Ed] @ [y; u; u_raw]   (the integrators)
        xo'   = Ao xo + Bo q_meas             (the observer's LinearSystem)
        a'    = r                             (d = 1: the second ZeroOrderHold)
        r'    = u                             (the first ZeroOrderHold)

    with ``y = [q_meas; e; desired]`` (with sensing) or ``[theta; theta';
    theta''; desired]`` (without), and the applied voltage ``u`` (d = 0) or
    the old ``r`` (d = 1). The encoder's count itself (``q_meas = res *
    count``) and the noise before it are the sensor, not the law: the C step
    takes the counted angle. The held start is the system's ``set_state`` of
    the continuous holding state: ``v = k0 (voltage / k0)``, ``w_1 = ((1 -
    F_jj) v) / C_j1``, ``r = a = v``; the observer starts at rest at ``q0``.
    """
    n, p, h, delay = law.n, law.p, law.period, law.delay
    limit = np.asarray(law.limit, dtype=float)
    saturate = bool(np.all(np.isfinite(limit)))
    friction = law.has_friction
    src = (
        f"drake_ff.systems.discrete_compensator.discrete_law (method "
        f"{law.method!r}, h = {h:g} s, delay {delay})"
    )
    k0 = np.array([d.k0 for d in design])
    one_minus_f = np.zeros(n)
    c_first = np.ones(n)
    scatter = np.zeros((p * n, n))
    for j in range(n):
        c = law.C[j, p * j]
        if c != 0.0:
            one_minus_f[j] = 1.0 - law.F[j, j]
            c_first[j] = c
            scatter[p * j, j] = 1.0
    states = [
        Vector("w", p * n, "integrator states, joint-major [w_1 (w_1'), ..]"),
        Vector("r", n, "last computed (clipped) voltage u_{k-1} [V]"),
    ]
    if delay:
        states.append(Vector("a", n, "voltage being applied, u_{k-2} [V]"))
    # f_{k-1} (state fh) leaves the pipe's feedback with the friction (d = 1).
    friction_pipe = friction and bool(delay)
    gains = (
        [law.C, law.D, law.F]
        + ([np.eye(n)] if friction else [])
        + ([-law.F] if friction_pipe else [])
    )
    consts = [
        Const("sample_period", h, "sample period h [s]", "configuration"),
        Const("ad", law.Ad, "integrators' state matrix Ad", src),
        Const(
            "bd_ed",
            np.hstack([law.Bd, law.Ed, -law.Ed]),
            "[Bd, Ed, -Ed]: integrators' input matrix on [y (7n); u (n); u_raw "
            "(n)] (Ed: back-calculation anti-windup on every integrator state, "
            f"T_t = {law.anti_windup_time_constant:g} s)",
            src,
        ),
        Const(
            "cdf",
            np.hstack(gains),
            "[C, D, F"
            + (", I" if friction else "")
            + (", -F" if friction_pipe else "")
            + "]: u_raw = C w + D y + F r"
            + (" + f" if friction else "")
            + (" - F fh" if friction_pipe else "")
            + " [V] (D holds the state feedback and the previewed "
            f"model-inverse feedforward, tau = {law.preview_s:g} s)",
            src,
        ),
        Const(
            "hold_k1",
            np.array([d.K[0] for d in design]),
            "K1 per joint [V/rad]",
            DESIGN_SRC,
        ),
        Const(
            "hold_al0",
            np.array([d.inner_coeffs[2] for d in design]),
            "alpha_0 of the inner polynomial per joint [1/s^3] (= b K1)",
            DESIGN_SRC,
        ),
        Const(
            "hold_b",
            np.array([d.model.b for d in design]),
            "b of the motor model per joint",
            DESIGN_SRC,
        ),
        Const(
            "hold_mz1",
            np.array([d.mu_z[0] for d in design]),
            "mu_z1 per joint [V/rad]",
            DESIGN_SRC,
        ),
        Const(
            "desired_start",
            np.zeros(n) if desired_start is None else np.asarray(desired_start),
            "theta_d(0) per joint [rad]: the configured trajectory's start, "
            "where the held start's angle error q0 - theta_d(0) is measured",
            "the configured trajectory",
        ),
        Const("k0", k0, "k0 per joint [-]: inner-loop reference gain", DESIGN_SRC),
        Const("one_minus_f", one_minus_f, "1 - F_jj per joint (0 where C_j1 = 0)", src),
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
    temps, ops, init_ops, facts = [], [], [], {}
    model_obs = sensing is not None and sensing.estimator == "model"
    if sensing is not None:
        obs = sensing.observer_law
        ns = sensing.states_per_joint
        osrc = (
            (
                "drake_ff.systems.encoder.model_observer_matrices (current-form "
                "Luenberger observer on the design's motor model with a load "
                f"state, bandwidth {sensing.bandwidth:g} rad/s)"
            )
            if model_obs
            else (
                "drake_ff.systems.encoder.observer_matrices (current-form "
                f"Luenberger observer, bandwidth {sensing.bandwidth:g} rad/s)"
            )
        )
        obs_init = np.zeros((ns * n, n))
        for j in range(n):
            obs_init[ns * j, j] = 1.0
        consts += [
            Const("obs_a", obs["A"], "observer state matrix (joint-major z_bar)", osrc),
            Const(
                "obs_b",
                obs["B"],
                "observer input matrix on q_meas"
                + (" and the observer's voltage" if model_obs else ""),
                osrc,
            ),
        ]
        if not model_obs:
            consts += [
                Const(
                    "obs_c",
                    obs["C"],
                    "observer output matrix: [q'_hat (n); q''_hat (n)]",
                    osrc,
                ),
                Const("obs_d", obs["D"][:, :n], "observer feedthrough of q_meas", osrc),
            ]
        consts += [
            Const(
                "obs_init",
                obs_init,
                "observer at rest at q0: z_bar = [q0, 0, 0"
                + (", -v_hold" if model_obs else "")
                + "] per joint",
                "the state layout of EncoderSensing",
            ),
            Const(
                "encoder_resolution",
                np.asarray(sensing.resolution, dtype=float),
                "joint angle per encoder count 2 pi / (counts |G|) [rad]",
                "the motor file's encoder_counts and gear_ratio",
            ),
        ]
        states.append(Vector("xo", ns * n, "observer prediction z_bar, joint-major"))
        temps += [
            Vector("est", 2 * n, "[q'_hat (n) rad/s; q''_hat (n) rad/s^2]"),
            Vector("xon", ns * n, "next observer state"),
        ]
        init_ops.append(Affine("xo", [("obs_init", ["q0"])]))
        if not model_obs:
            ops.append(Affine("est", [("obs_c", ["xo"]), ("obs_d", ["measured"])]))
        else:
            # One product on [z_bar; q_meas], as the Drake MatrixGain computes it.
            ops.append(Affine("est", [("obs_cd", ["xo", "measured"])]))
            load_init = np.zeros((ns * n, n))
            for j in range(n):
                load_init[ns * j + 3, j] = -1.0
            consts += [
                Const(
                    "obs_cd",
                    np.hstack([obs["C"], obs["D"][:, :n]]),
                    "[obs_c, obs_d]: the estimates from [z_bar; q_meas]",
                    osrc,
                ),
                Const(
                    "obs_load_init",
                    load_init,
                    "load state at the held start: v_d = -v per joint",
                    "drake_ff.systems.encoder.EncoderSensing.set_state",
                ),
            ]
            init_ops.append(
                Affine("xo", [("obs_init", ["q0"]), ("obs_load_init", ["v"])])
            )
            init_ops.pop(-2)
        y = ["measured", "est", "desired"]
        measured = Vector(
            "measured",
            n,
            "counted joint angle q_meas = resolution * count [rad] (see "
            "drake_ff_angle_from_counts)",
        )
        facts["encoder_resolution_rad"] = np.asarray(sensing.resolution).tolist()
        facts["observer_bandwidth_rad_s"] = sensing.bandwidth
    else:
        y = ["measured", "desired"]
        measured = Vector(
            "measured",
            3 * n,
            "[theta (n) rad; theta' (n) rad/s; theta'' (n) rad/s^2], "
            "stacked by quantity",
        )
    if friction:
        fc, ft, fo = _friction_ops(law, n)
        consts += fc
        temps += ft
        ops += fo
    temps += [
        Vector("u_raw", n, "unclipped voltage [V]"),
        Vector("u", n, "clipped voltage of this sample [V]"),
        Vector("wn", p * n, "next integrator state"),
    ]
    if friction_pipe:
        states.append(
            Vector("fh", n, "friction feedforward of the previous sample [V]")
        )
        init_ops.append(Elementwise("fh", "sub", "v", "v"))
    ops.append(
        Affine(
            "u_raw",
            [
                (
                    "cdf",
                    ["w", *y, "r"]
                    + (["fric"] if friction else [])
                    + (["fh"] if friction_pipe else []),
                )
            ],
        )
    )
    if saturate:
        ops.append(Elementwise("u", "clip", "u_raw", "voltage_limit"))
    else:
        ops.append(Elementwise("u", "copy", "u_raw"))
    ops += [
        Affine("wn", [("ad", ["w"]), ("bd_ed", [*y, "u", "u_raw"])]),
    ]
    if model_obs:
        # The observer's voltage: the one applied until the next sample (u for
        # d = 0, r for d = 1) and, as a second input, its friction feedforward
        # (held one sample for d = 1), as the DiscreteCompensator's
        # next_voltage and next_friction ports.
        obs_in = ["measured", "r" if delay else "u"]
        if obs["B"].shape[1] == 3 * n:
            obs_in.append("fh" if delay else "fric")
        ops.append(Affine("xon", [("obs_a", ["xo"]), ("obs_b", obs_in)]))
    elif sensing is not None:
        ops.append(Affine("xon", [("obs_a", ["xo"]), ("obs_b", ["measured"])]))
    ops += [
        Elementwise("voltage", "copy", "r" if delay else "u"),
        Assign("w", "wn"),
    ]
    if sensing is not None:
        ops.append(Assign("xo", "xon"))
    if friction_pipe:
        ops.append(Assign("fh", "fric"))
    if delay:
        ops.append(Assign("a", "r"))
    ops.append(Assign("r", "u"))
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
            Vector("t1", n, "K1 q0 [V]"),
            Vector("t2", n, "alpha_0 theta_d(0)"),
            Vector("t3", n, "alpha_0 theta_d(0) / b [V]"),
            Vector("s1", n, "t3 - t1 [V]"),
            Vector("e0", n, "angle error at the held start q0 - theta_d(0) [rad]"),
            Vector("t4", n, "mu_z1 e0 [V/k0]"),
            Vector("t5", n, "k0 mu_z1 e0 [V]"),
            Vector("st", n, "the law's voltage at rest with its integrators at 0 [V]"),
            Vector("v0", n, "v_hold - st: what the integrators must give [V]"),
            Vector("wc", n, "continuous law's first state v0 / k0"),
            Vector("v", n, "start voltage k0 wc [V]"),
            Vector("fv0", n, "(1 - F) v [V]"),
            Vector("w1", n, "first integrator state per joint"),
        ],
        outputs=[],
        ops=[
            # The rest voltage as drake_ff.systems.controller.rest_voltage
            # computes it, in its order (so the start state is the same bits):
            # -K1 q0 + alpha_0 theta_d / b - k0 mu_z1 (q0 - theta_d).
            Elementwise("t1", "mul", "hold_k1", "q0"),
            Elementwise("t2", "mul", "hold_al0", "desired_start"),
            Elementwise("t3", "div", "t2", "hold_b"),
            Elementwise("s1", "sub", "t3", "t1"),
            Elementwise("e0", "sub", "q0", "desired_start"),
            Elementwise("t4", "mul", "hold_mz1", "e0"),
            Elementwise("t5", "mul", "k0", "t4"),
            Elementwise("st", "sub", "s1", "t5"),
            Elementwise("v0", "sub", "v_hold", "st"),
            Elementwise("wc", "div", "v0", "k0"),
            Elementwise("v", "mul", "k0", "wc"),
            Elementwise("fv0", "mul", "one_minus_f", "v"),
            Elementwise("w1", "div", "fv0", "c_first"),
            Affine("w", [("init_scatter", ["w1"])]),
            Elementwise("r", "copy", "v"),
        ]
        + ([Elementwise("a", "copy", "v")] if delay else [])
        + init_ops,
    )
    step = Program(
        inputs=[measured, _desired_vector(n)],
        temporaries=temps,
        outputs=[
            Vector(
                "voltage",
                n,
                "armature voltages to apply until the next sample [V]"
                + (" (computed at the previous sample)" if delay else ""),
            )
        ],
        ops=ops,
    )
    parts = []
    if sensing is not None:
        parts.append("an observer of velocity and acceleration from the encoder")
    if friction:
        parts.append("Coulomb friction feedforward")
    if saturate:
        parts.append("saturation with back-calculation anti-windup")
    return DiscreteLaw(
        n=n,
        sample_period=h,
        states=states,
        consts=consts,
        init=init,
        step=step,
        description=(
            "The paper's robust feedforward compensator as a sampled-data law "
            f"(drake_ff.systems.discrete_compensator, {law.method} design) at "
            f"h = {h:g} s with a computation delay of {delay} sample(s)"
            + (": " + ", ".join(parts) if parts else "")
            + "."
        ),
        facts={
            "joint_names": [d.name for d in design],
            "p": p,
            "method": law.method,
            "delay_samples": delay,
            "preview_s": law.preview_s,
            "anti_windup_time_constant_s": law.anti_windup_time_constant,
            **facts,
        },
    )
