"""The paper's claim on a real servo: sampled-loop margins and related studies.

:func:`sampled_loop_gain` breaks the loop of one joint (on its rotor, plus an
optional arm inertia) at the motor's voltage input, with the plant
discretized by a zero-order hold and the sampled law of
:mod:`drake_ff.systems.discrete_compensator` (its delay included), so the
margins of the emulated and of the discrete design can be compared at a
given sample rate (:func:`sampled_margins`).
"""

from __future__ import annotations

import numpy as np

from drake_ff.design import Design
from drake_ff.systems.discrete_compensator import discrete_law, zoh


def joint_plant(motor, extra_inertia: float = 0.0):
    """(A, B, Cm) of one joint: state [theta, omega, i], measured [th, om, om']."""
    G = motor.gear_ratio
    J = G**2 * motor.rotor_inertia + extra_inertia
    Bj = G**2 * motor.viscous_friction
    L = motor.inductance
    A = np.array(
        [
            [0.0, 1.0, 0.0],
            [0.0, -Bj / J, G * motor.torque_constant / J],
            [0.0, -motor.back_emf_constant * G / L, -motor.resistance / L],
        ]
    )
    B = np.array([[0.0], [0.0], [1.0 / L]])
    Cm = np.vstack([np.eye(3)[:2], A[1]])
    return A, B, Cm


def sampled_loop_gain(law: dict, motor, *, extra_inertia: float = 0.0):
    """``L(z) = -u / v`` of a one-joint law (``law["n"] == 1``), control.ss.

    State ``[x_plant (3), w (p), r (1)]``: the injected voltage ``v`` drives
    the ZOH plant, the law computes ``u_k = C w + D_x x + F r`` and for d = 1
    the loop returns the voltage of the previous sample (``r``).
    """
    import control

    h, p, d = law["period"], law["p"], law["delay"]
    A, B, Cm = joint_plant(motor, extra_inertia)
    Phi, Gam = zoh(A, B, h)
    Dx = law["D"][:, :3] @ Cm
    Bx = law["Bd"][:, :3] @ Cm
    ns = 3 + p + 1
    M = np.zeros((ns, ns))
    M[:3, :3] = Phi
    M[3 : 3 + p, :3] = Bx
    M[3 : 3 + p, 3 : 3 + p] = law["Ad"]
    u_row = np.hstack([Dx, law["C"], law["F"]])
    M[ns - 1] = u_row
    Bl = np.zeros((ns, 1))
    Bl[:3] = Gam
    Cl = -(np.eye(ns)[ns - 1 : ns] if d else u_row)
    return control.ss(M, Bl, Cl, np.zeros((1, 1)), h)


def _margins_of(L) -> dict:
    import control

    gms, pms, _, _, wgcs, _ = control.stability_margins(L, returnall=True)
    gms, pms, wgcs = (np.atleast_1d(v).astype(float) for v in (gms, pms, wgcs))
    upper = [g for g in gms if g > 1]
    lower = [g for g in gms if 0 < g < 1]
    k = int(np.argmin(pms)) if pms.size else None
    pm = float(pms[k]) if k is not None else float("nan")
    wgc = float(wgcs[k]) if k is not None else float("nan")
    dm = np.deg2rad(pm) / wgc if np.isfinite(wgc) and wgc > 0 else float("nan")
    stable = bool(np.all(np.abs(np.linalg.eigvals(_closed(L))) < 1.0))

    def db(g):
        return float(20 * np.log10(g))

    return {
        "stable": stable,
        "upper_gain_margin_db": db(min(upper)) if upper else None,
        "lower_gain_margin_db": db(max(lower)) if lower else None,
        "phase_margin_deg": pm if np.isfinite(pm) else None,
        "delay_margin_s": float(dm) if np.isfinite(dm) else None,
        "crossover_rad_s": wgc if np.isfinite(wgc) else None,
    }


def _closed(L):
    """State matrix of the loop closed with unit negative feedback on L."""
    A, B, C = (np.asarray(m) for m in (L.A, L.B, L.C))
    return A - B @ C


def sampled_margins(
    design: Design,
    *,
    sample_rates=(1000.0, 500.0),
    delays=(0, 1),
    methods=("emulated", "discrete"),
    extra_inertia=None,
) -> list[dict]:
    """Margins of each joint's sampled loop, per rate, delay and design method.

    Returns:
        rows ``{"joint", "sample_rate_hz", "delay", "method", "stable",
        "phase_margin_deg", "upper_gain_margin_db", "lower_gain_margin_db",
        "delay_margin_s", "crossover_rad_s"}``.
    """
    rows = []
    for j, jd in enumerate(design):
        one = Design(joints=[jd])
        extra = 0.0 if extra_inertia is None else float(extra_inertia[j])
        for rate in sample_rates:
            for d in delays:
                for method in methods:
                    law = discrete_law(one, 1.0 / rate, delay=d, method=method)
                    m = _margins_of(
                        sampled_loop_gain(law, jd.motor, extra_inertia=extra)
                    )
                    rows.append(
                        {
                            "joint": jd.name,
                            "sample_rate_hz": rate,
                            "delay": d,
                            "method": method,
                            "extra_inertia": extra,
                        }
                        | m
                    )
    return rows
