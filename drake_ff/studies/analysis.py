"""Closed-loop analysis: Drake linearization, margins and disturbance rejection.

- :func:`linearize_rotors_only`: Drake's ``FirstOrderTaylorApproximation`` of
  the whole closed-loop diagram in the rotors-only, gravity-free scenario (the
  loop is linear there, so any state will do). Its eigenvalues are compared,
  joint by joint, with the designed outer poles.
- :func:`eigenvalues_along_trajectory`: the same on the full arm at several
  states of the nominal paper run: how far the arm moves the poles.
- :func:`inner_pole_equivalence`: two designs with the same outer and
  different inner poles give the same closed loop (docs/design.md, "A property of
  the design").
- :func:`margins`: per joint, the loop broken at the motor's voltage input,
  continuous and sampled, with python-control.
- :func:`disturbance_bode`: the linearized response from a load torque on a
  joint to its tracking error.
- :func:`linearize_study`: all of these for ``drake-ff linearize``, with the
  robustness certificate.

The per-joint models of :func:`joint_loop` are the rotors-only plant of
``drake_ff.robots.make_plant`` (``J = G^2 Jm`` plus an optional arm inertia, damping
``G^2 Bm``) with the DC motor and the compensator's matrices; tests check them
against the Drake linearization.

A note on numerics: the default design puts all p + 3 outer poles of a joint
at one point. A pole of multiplicity m moves by about ``eps^(1/m)`` relative
under a rounding perturbation ``eps`` (1e-16 gives 1e-4 for m = 4), so for
repeated poles the eigenvalue match is limited by conditioning, not by the
loop; the characteristic polynomial's coefficients (``charpoly_mismatch``)
are well conditioned and match to about 1e-12.
"""

from __future__ import annotations

import numpy as np

from drake_ff import design as design_mod
from drake_ff.config import LoopSpec, replace
from drake_ff.design import Design, JointDesign
from drake_ff.sim.closed_loop import build_closed_loop, design_for
from drake_ff.sim.linearization import (
    _pairs,
    eigenvalues_along_trajectory,
    linearization_A,
    match_poles,
)
from drake_ff.systems.compensator import compensator_matrices


def _joint_state_blocks(loop, A) -> list[np.ndarray]:
    """Per joint, the indices of the diagram states coupled to its angle.

    The rotors-only loop decouples by joint; the block of joint j is the set
    of states reachable from q_j in the graph of A's nonzero pattern.
    """
    from scipy.sparse.csgraph import connected_components

    _, labels = connected_components(np.abs(A) + np.abs(A.T) > 0, directed=False)
    ctx = loop.diagram.CreateDefaultContext()
    plant_ctx = loop.plant.GetMyMutableContextFromRoot(ctx)
    n = loop.plant.num_positions()
    blocks = []
    for j in range(n):
        x0 = ctx.get_continuous_state_vector().CopyToVector()
        e = np.zeros(n)
        e[j] = 1.0
        loop.plant.SetPositions(plant_ctx, e)
        x1 = ctx.get_continuous_state_vector().CopyToVector()
        loop.plant.SetPositions(plant_ctx, np.zeros(n))
        idx = int(np.argmax(np.abs(x1 - x0)))
        blocks.append(np.flatnonzero(labels == labels[idx]))
    return blocks


def linearize_rotors_only(cfg: LoopSpec, design: Design | None = None) -> dict:
    """Linearizes the rotors-only closed loop and checks it against the design.

    Args:
        cfg: the configuration (its scenario is replaced by "no-load").
        design: the design (default ``design_for(cfg)``).

    Returns:
        ``{"num_states", "num_eigenvalues", "expected_count", "joints": [...]}``,
        each joint with ``name``, ``designed_poles``, ``linearized_eigenvalues``
        (``[re, im]`` pairs, in the designed poles' order), the other
        eigenvalues of its block (``extra_eigenvalues``, empty when the
        design holds), ``max_relative_mismatch`` and ``charpoly_mismatch``.
    """
    cfg = replace(cfg, scenario="no-load")
    design = design_for(cfg) if design is None else design
    loop = build_closed_loop(cfg, design=design, with_load_torque=False)
    context = loop.diagram.CreateDefaultContext()
    loop.set_initial_conditions(context, "cold")
    A = linearization_A(loop, context)
    blocks = _joint_state_blocks(loop, A)
    joints = []
    for d, idx in zip(design, blocks, strict=True):
        Ab = A[np.ix_(idx, idx)]
        eig = np.linalg.eigvals(Ab)
        mismatch, matched = match_poles(eig, d.outer_poles)
        extra = [z for z in eig if not np.any(np.isclose(z, matched, rtol=0, atol=0))]
        joints.append(
            {
                "name": d.name,
                "designed_poles": _pairs(d.outer_poles),
                "linearized_eigenvalues": _pairs(matched),
                "extra_eigenvalues": _pairs(extra),
                "block_size": int(idx.size),
                "max_relative_mismatch": mismatch,
                "charpoly_mismatch": design_mod.scaled_mismatch(
                    design_mod.charpoly(Ab), design_mod.real_poly(d.outer_poles)
                ),
            }
        )
    return {
        "p": design.p,
        "num_states": int(A.shape[0]),
        "num_eigenvalues": int(A.shape[0]),
        "expected_count": int((design.p + 3) * len(design)),
        "joints": joints,
    }


def inner_pole_equivalence(cfg: LoopSpec, factor: float = 0.6) -> dict:
    """Two designs, same outer poles, inner poles scaled by ``factor``.

    Simulates both on ``cfg`` (tight integrator, common 1 ms log) and
    compares trajectories and the total gains ``K + k0 mu_z`` and ``k0 mu_y``.
    """
    base = design_for(cfg)
    outer = [list(d.outer_poles) for d in base]
    inner = [list(np.asarray(d.inner_poles) * factor) for d in base]
    other = design_mod.design_all(
        _motors(base),
        p=base.p,
        outer_poles=outer,
        inner_poles=inner,
        b_coeffs=[list(d.b_coeffs) for d in base],
    )
    from drake_ff.sim.closed_loop import simulate

    tight = replace(
        cfg,
        **{
            "simulation.integrator": "runge_kutta5",
            "simulation.accuracy": 1e-10,
            "simulation.log_period": 1e-3,
        },
    )
    ra = simulate(tight, design=base, with_load_torque=False)
    rb = simulate(tight, design=other, with_load_torque=False)
    gain_diff = 0.0
    for a, b in zip(base, other, strict=True):
        ta = np.concatenate([a.total_state_gain, a.k0 * a.mu_y])
        tb = np.concatenate([b.total_state_gain, b.k0 * b.mu_y])
        gain_diff = max(gain_diff, float(np.max(np.abs(ta - tb) / np.abs(ta))))
    return {
        "factor": factor,
        "scenario": cfg.scenario,
        "inner_poles_a": [_pairs(d.inner_poles) for d in base],
        "inner_poles_b": [_pairs(d.inner_poles) for d in other],
        "K_a": [d.K.tolist() for d in base],
        "K_b": [d.K.tolist() for d in other],
        "max_abs_angle_difference": float(np.max(np.abs(ra.q - rb.q))),
        "max_abs_voltage_difference": float(np.max(np.abs(ra.voltage - rb.voltage))),
        "max_abs_tracking_error": float(np.max(np.abs(ra.tracking_error))),
        "max_relative_total_gain_difference": gain_diff,
    }


def _motors(design: Design):
    from drake_ff.robots.motors import MotorSet

    return MotorSet(joints=[d.motor for d in design])


# --- Per-joint linear models (python-control) -----------------------------------


def joint_loop(
    d: JointDesign, *, feedback: bool = True, extra_inertia: float | None = None
):
    """Matrices of one joint's plant and compensator (rotors-only physics).

    Plant state ``[theta, omega, i]``; inputs voltage ``v`` and load torque
    ``tau`` [N m] (opposing the motor, like the arm's); measured
    ``[theta, omega, omega']``. Compensator from :func:`compensator_matrices`
    with zero desired trajectory.

    Args:
        d: the joint's design.
        feedback: False for the feedforward-only controller.
        extra_inertia: arm inertia [kg m^2] added to ``G^2 Jm`` (e.g.
            ``M_jj(q)`` of the arm); None = the design's own (its design
            inertia minus ``G^2 Jm``: 0 for a design on the rotor alone), so
            that the loop has exactly the designed poles.

    Returns:
        dict of numpy arrays ``Ap, Bv, Bt, Cm, Dmt, Ac, Bc, Cc, Dc``.
    """
    m = d.motor
    G = m.gear_ratio
    if extra_inertia is None:
        extra_inertia = d.design_inertia - G**2 * m.rotor_inertia
    J = G**2 * m.rotor_inertia + extra_inertia
    Bj = G**2 * m.viscous_friction
    Ap = np.array(
        [
            [0.0, 1.0, 0.0],
            [0.0, -Bj / J, G * m.torque_constant / J],
            [
                0.0,
                -m.back_emf_constant * G / m.inductance,
                -m.resistance / m.inductance,
            ],
        ]
    )
    Bv = np.array([[0.0], [0.0], [1.0 / m.inductance]])
    Bt = np.array([[0.0], [-1.0 / J], [0.0]])
    Cm = np.vstack([np.eye(3)[:2], Ap[1]])
    Dmt = np.array([[0.0], [0.0], [-1.0 / J]])
    A, B, C, D = compensator_matrices(Design(joints=[d]), feedback=feedback)
    return {
        "Ap": Ap,
        "Bv": Bv,
        "Bt": Bt,
        "Cm": Cm,
        "Dmt": Dmt,
        "Ac": A,
        "Bc": B[:, :3],
        "Cc": C,
        "Dc": D[:, :3],
    }


def loop_gain(
    d: JointDesign, *, sample_period: float = 0.0, extra_inertia: float | None = None
):
    """The loop broken at the motor's voltage input: ``L = -u/v`` (control.ss).

    For ``sample_period > 0`` the plant is discretized with a zero-order hold
    and the compensator's integrators exactly as in
    :class:`drake_ff.systems.compensator_variant.CompensatorVariant`.
    """
    import control

    from drake_ff.design import zoh_discretize as _zoh_discretize

    M = joint_loop(d, extra_inertia=extra_inertia)
    Ap, Bv, Cm = M["Ap"], M["Bv"], M["Cm"]
    Ac, Bc, Cc, Dc = M["Ac"], M["Bc"], M["Cc"], M["Dc"]
    if sample_period > 0:
        Ap, Bv = _zoh_discretize(Ap, Bv, sample_period)
        Ac, Bc = _zoh_discretize(Ac, Bc, sample_period)
    ns, nc = Ap.shape[0], Ac.shape[0]
    A = np.block([[Ap, np.zeros((ns, nc))], [Bc @ Cm, Ac]])
    B = np.vstack([Bv, np.zeros((nc, 1))])
    C = -np.hstack([Dc @ Cm, Cc])
    return control.ss(
        A, B, C, np.zeros((1, 1)), sample_period if sample_period > 0 else 0
    )


def margins(
    design: Design, *, sample_rates=(1000.0, 500.0), extra_inertia=None
) -> list:
    """Gain, phase and delay margins per joint, continuous and sampled.

    Args:
        design: the design.
        sample_rates: sampled compensators to analyse [Hz].
        extra_inertia: per joint arm inertia [kg m^2] to add to ``G^2 Jm``
            (None: each design's own, i.e. its nominal model; zeros: the rotors
            alone).

    Returns:
        Per joint ``{"name", "cases": [{"sample_rate_hz",
        "upper_gain_margin_db", "lower_gain_margin_db", "phase_margin_deg",
        "delay_margin_s", "crossover_rad_s"}]}``; None where the loop has no
        such crossing (e.g. no upper gain margin: stable for any gain increase).
        The delay margin is the phase margin over its crossover frequency.
    """

    out = []
    for j, d in enumerate(design):
        extra = (
            d.design_inertia - d.motor.reflected_inertia
            if extra_inertia is None
            else float(extra_inertia[j])
        )
        cases = []
        for rate in (0.0, *sample_rates):
            L = loop_gain(
                d, sample_period=1.0 / rate if rate else 0.0, extra_inertia=extra
            )
            cases.append({"sample_rate_hz": rate or None, **classical_margins(L)})
        out.append({"name": d.name, "extra_inertia": extra, "cases": cases})
    return out


def classical_margins(L) -> dict:
    """Gain, phase and delay margins of a loop gain ``L`` (control.ss or tf).

    A loop with integral action is conditionally stable, so both gain margins
    are reported: the upper one (gain increase) and the lower one (gain
    decrease) [dB]; the phase margin [deg] is the smallest over the gain
    crossovers, and the delay margin [s] is taken at that crossover.
    """
    import control

    gms, pms, _, _, wgcs, _ = control.stability_margins(L, returnall=True)
    gms, pms, wgcs = (np.atleast_1d(v).astype(float) for v in (gms, pms, wgcs))
    upper = [g for g in gms if g > 1]
    lower = [g for g in gms if 0 < g < 1]
    k = int(np.argmin(pms)) if pms.size else None
    pm = float(pms[k]) if k is not None else float("nan")
    wgc = float(wgcs[k]) if k is not None else float("nan")
    dm = np.deg2rad(pm) / wgc if np.isfinite(wgc) and wgc > 0 else float("nan")
    return {
        "upper_gain_margin_db": _db(min(upper)) if upper else None,
        "lower_gain_margin_db": _db(max(lower)) if lower else None,
        "phase_margin_deg": pm if np.isfinite(pm) else None,
        "delay_margin_s": float(dm) if np.isfinite(dm) else None,
        "crossover_rad_s": wgc if np.isfinite(wgc) else None,
    }


def _db(g: float) -> float:
    return float(20 * np.log10(g))


def disturbance_system(d: JointDesign, *, feedback: bool = True):
    """Closed loop from a load torque [N m] to the tracking error [rad] (control.ss)."""
    import control

    M = joint_loop(d, feedback=feedback)
    Ap, Bv, Bt, Cm, Dmt = M["Ap"], M["Bv"], M["Bt"], M["Cm"], M["Dmt"]
    Ac, Bc, Cc, Dc = M["Ac"], M["Bc"], M["Cc"], M["Dc"]
    nc = Ac.shape[0]
    A = np.block([[Ap + Bv @ Dc @ Cm, Bv @ Cc], [Bc @ Cm, Ac]])
    B = np.vstack([Bt + Bv @ Dc @ Dmt, Bc @ Dmt])
    C = np.hstack([[[1.0, 0.0, 0.0]], np.zeros((1, nc))])
    return control.ss(A, B, C, np.zeros((1, 1)))


def disturbance_bode(designs: dict, omega=None) -> dict:
    """|tracking error / load torque| [rad/(N m)] per controller and joint.

    Args:
        designs: ``{label: (Design, feedback)}``.
        omega: frequencies [rad/s]; default 0.1 to 1e5, log spaced.
    """
    omega = np.logspace(-1, 5, 300) if omega is None else np.asarray(omega)
    out = {"omega_rad_s": omega.tolist(), "controllers": {}}
    for label, (design, feedback) in designs.items():
        rows = []
        for d in design:
            sys = disturbance_system(d, feedback=feedback)
            resp = sys(1j * omega)
            rows.append({"name": d.name, "magnitude": np.abs(np.ravel(resp)).tolist()})
        out["controllers"][label] = rows
    return out


def arm_inertia_at_rest(motors) -> np.ndarray:
    """Diagonal of the bare arm's mass matrix at q = 0 [kg m^2]."""
    from drake_ff.robots import make_plant

    plant = make_plant(motors, kind="bare")
    ctx = plant.CreateDefaultContext()
    return np.diag(plant.CalcMassMatrix(ctx)).copy()


def linearize_study(cfg: LoopSpec) -> tuple[dict, dict]:
    """``drake-ff linearize``: every analysis of this module on ``cfg``.

    The rotors-only linearization of the configured design and of the other
    p (its default poles; a p = 2 check beside the default p = 1), the full
    arm along the trajectory, the robustness certificate (reusing that
    linearization), the margins of the nominal model, of the rotors alone and
    with the arm's inertia at rest (continuous, 1 kHz, 500 Hz and the
    configured rate), and the disturbance Bode magnitude of p = 1, p = 2 and
    the feedforward alone.

    Returns:
        (the JSON data: ``p``, ``joints``, ``other_p``, ``along_trajectory``,
        ``certificate``, ``margins_*``; the Bode data of
        :func:`disturbance_bode`).
    """
    from drake_ff.sim.closed_loop import nominal_motors

    design = design_for(cfg)
    # The rotors-only check uses that plant's own design (the same poles on
    # G^2 Jm): the default design of the arm assumes the arm's inertia.
    data = linearize_rotors_only(cfg)
    other_p = 2 if design.p == 1 else 1
    cfg_other = replace(
        cfg,
        **{
            "controller.p": other_p,
            "controller.outer_poles": None,
            "controller.inner_poles": None,
            "controller.b": None,
            "controller.allow_unstable": True,
        },
    )
    design_other = design_for(cfg_other)
    data["other_p"] = linearize_rotors_only(cfg_other)
    data["along_trajectory"] = eigenvalues_along_trajectory(cfg, design)
    from drake_ff.sim.certificate import certificate_for

    data["certificate"] = certificate_for(
        cfg, design, along_trajectory=data["along_trajectory"]
    )
    rate = cfg.deviations.sampling.rate
    rates = tuple(
        sorted({1000.0, 500.0} | ({rate} if rate > 0 else set()), reverse=True)
    )
    data["margins_rotors_only"] = margins(
        design, sample_rates=rates, extra_inertia=[0.0] * len(design)
    )
    data["margins_nominal_model"] = margins(design, sample_rates=rates)
    data["margins_with_arm_inertia_at_rest"] = margins(
        design,
        sample_rates=rates,
        extra_inertia=arm_inertia_at_rest(nominal_motors(cfg)),
    )
    d1 = design if design.p == 1 else design_other
    d2 = design_other if design.p == 1 else design
    bode = disturbance_bode(
        {"p = 1": (d1, True), "p = 2": (d2, True), "feedforward only": (d1, False)}
    )
    return data, bode
