"""The paper's claims judged on the runs' results (pure functions).

:func:`claims` measures every claim of the paper (the tracking error bound of
Fig. 4, the start transient of Fig. 2, the bounded voltages of Fig. 5, and
the currents within the motors' limits) on the ideal runs, the realistic
servo and a compared preset's runs, from their summaries and the motors'
limits. The report (:mod:`drake_ff.output.paper_report`) renders them.
"""

from __future__ import annotations

from drake_ff.config.bounds import PAPER_BOUND
from drake_ff.output.paper_report import REALISTIC, compared_in, compared_key
from drake_ff.sim.runs import limits_of, within_limits

#: What a claim records per design and scenario.
_MEASURED = ("measured", "per_joint", "holds")


def _claims_of(paper, no_load, motors) -> list[dict]:
    """The paper's claims measured on one scenario (``no_load`` may be None)."""
    sp = paper.summary()
    lim = limits_of(motors)
    ok = within_limits(paper, motors)
    worst = max(sp["max_abs_tracking_error"])
    rows = [
        {
            "claim": "with load torques the tracking error stays within about "
            "0.0014 rad (Fig. 4)",
            "paper": PAPER_BOUND,
            "measured": worst,
            "per_joint": sp["max_abs_tracking_error"],
            "holds": bool(worst <= PAPER_BOUND),
        },
        {
            "claim": "without disturbance the error is the start transient only "
            "(Fig. 2)",
            "paper": None,
            "measured": None,
            "holds": None,
        },
        {
            "claim": "the motor voltages are bounded (Fig. 5)",
            "paper": None,
            "measured": sp["max_abs_voltage"],
            "limit": lim["voltage"].tolist(),
            "holds": bool(all(ok["voltage"])),
        },
        {
            "claim": "currents within the motors' limits (not claimed by the paper)",
            "measured": sp["max_abs_current"],
            "limit": lim["current"].tolist(),
            "holds": bool(all(ok["current"])),
        },
    ]
    if no_load is not None and no_load.partial:
        rows[1] |= {
            "holds": False,
            "why": "the no-load run "
            + no_load.info.get("stopped", "stopped early (divergence guard)"),
        }
    elif no_load is not None:
        sn = no_load.summary()
        rows[1] |= {
            "measured": max(sn["max_abs_tracking_error"]),
            "after_start": max(sn["max_abs_tracking_error_after_start"]),
            "holds": bool(max(sn["max_abs_tracking_error_after_start"]) < 1e-6),
        }
    return rows


def no_load_mismatch(design, motors) -> str | None:
    """Why the no-load run is more than the start transient, or None.

    Both scenarios run one design (as in the paper). A design whose model
    carries more than the rotor's inertia (the robust default: the rotor
    plus the arm's mean) meets, on the rotors alone, a plant lighter than
    its model: the feedforward over-drives it and the outer loop rejects the
    difference as it rejects a load, so the error outlasts the start.
    """
    ratios = [
        (d.name, d.design_inertia, float(m.reflected_inertia))
        for d, m in zip(design, motors, strict=True)
        if d.design_inertia > float(m.reflected_inertia) * (1 + 1e-9)
    ]
    if not ratios:
        return None
    name, j, rotor = max(ratios, key=lambda r: r[1] / r[2])
    presets = getattr(motors.robot, "presets", None) if motors.robot else None
    names = presets.by_name if presets is not None else {}
    rotor_only = [n for n, p in names.items() if p.inertia == "rotor"]
    how = f"preset {rotor_only[0]}" if rotor_only else "controller.inertia: rotor"
    return (
        f"the design's model carries the arm's inertia ({name}: {j:.3g} kg m^2 "
        f"against the rotor's {rotor:.3g}); on the rotors alone the loop rejects "
        f"that mismatch like a load. The paper designs on the rotor alone ({how}), "
        "where the claim is tested as printed"
    )


def claims(design, motors, results) -> list[dict]:
    """The paper's claims beside the measured figures.

    With a ``"realistic"`` entry in ``results`` (the realistic sampled servo)
    every claim also carries ``"realistic": {"measured", "holds", ...}``
    measured on it (no-load is not run on the servo: None there). With a
    compared preset's runs (:func:`~drake_ff.output.paper_report.compared_in`)
    every claim carries ``"compared": {"preset", "measured", "per_joint",
    "holds", "realistic"}`` measured the same way with that preset's design.
    """
    rows = _claims_of(results["paper"], results["no-load"], motors)
    why = no_load_mismatch(design, motors)
    if why and rows[1]["holds"] is False and "why" not in rows[1]:
        if results["no-load"].info.get("sample_rate", 0.0) > 0:
            why += "; the sampled law adds its own error"
        rows[1]["why"] = why
    if REALISTIC in results:
        for row, real in zip(
            rows, _claims_of(results[REALISTIC], None, motors), strict=True
        ):
            row["realistic"] = {k: real.get(k) for k in _MEASURED}
    other = compared_in(results)
    if other is not None:
        ideal = _claims_of(
            results[compared_key(other, "paper")],
            results.get(compared_key(other, "no-load")),
            motors,
        )
        real_key = compared_key(other, REALISTIC)
        real = (
            _claims_of(results[real_key], None, motors) if real_key in results else None
        )
        for k, (row, c) in enumerate(zip(rows, ideal, strict=True)):
            row["compared"] = {"preset": other} | {m: c.get(m) for m in _MEASURED}
            if real is not None:
                row["compared"]["realistic"] = {m: real[k].get(m) for m in _MEASURED}
    return rows
