"""Every run's verdict: its tracking-error bound met or missed per joint, and
every limit the run exceeded.

The bound is ``simulation.error_bound`` (default the paper's, the one place
it is defined: :data:`drake_ff.config.bounds.PAPER_BOUND`). The limits are the
motor file's (voltage, current, joint speed = motor speed / ``|G|``) and the
model's joint range; with ``deviations.saturation`` on, the amplifier clips
the voltage at its limit, which the verdict reports as the voltage clipped
(with how long and from when) rather than as a limit exceeded. A run that
meets its bound and exceeds no limit is ``ok``; the commands print the
verdict on stderr (a warning per miss) and write it into ``summary.json``;
with ``--strict`` a miss is the exit status :data:`MISSED_EXIT` (input
errors are 2).
"""

from __future__ import annotations

import logging

import numpy as np

#: Exit status of a run that missed its verdict under ``--strict``.
MISSED_EXIT = 4
#: A voltage within this fraction of its limit counts as clipped [-].
CLIP_TOLERANCE = 1e-9


def _first(mask: np.ndarray, t: np.ndarray) -> float:
    return float(t[int(np.argmax(mask))])


def verdict_of(results, cfg, motors) -> dict:
    """The verdict of a finished (or partial) run, as JSON-ready data.

    Args:
        results: a :class:`drake_ff.sim.closed_loop.Results`.
        cfg: the specification that ran (its bound, saturation, robot).
        motors: the simulated motors (their limits).

    Returns:
        A dict: ``ok``, ``bound_rad``, ``bound_met``, ``partial``; ``joints``
        (per joint ``joint``, ``max_error_rad``, ``within``);
        ``limits_exceeded`` (per excess ``joint``, ``quantity``, ``value``,
        ``limit``, ``unit``, ``time_s``); ``voltage_clipped`` (per joint
        ``joint``, ``limit_v``, ``first_s``, ``fraction_of_run``).
    """
    bound = float(cfg.simulation.error_bound)
    t = np.asarray(results.t)
    err = np.max(np.abs(np.asarray(results.tracking_error)), axis=0)
    names = list(motors.names)
    joints = [
        {"joint": n, "max_error_rad": float(e), "within": bool(e <= bound)}
        for n, e in zip(names, err, strict=True)
    ]
    v_lim = np.array(motors.column("voltage_limit"))
    i_lim = np.array(motors.column("current_limit"))
    w_lim = np.array(motors.column("speed_limit")) / np.array(
        motors.column("gear_ratio")
    )
    lower, upper = cfg.robot.resolve().position_limits()
    if cfg.robot.plant != "arm":
        lower, upper = np.full(len(names), -np.inf), np.full(len(names), np.inf)
    saturation = cfg.deviations.saturation
    clip = v_lim * saturation.limit_scale if saturation.enabled else None
    exceeded, clipped = [], []
    signals = (
        ("voltage", np.asarray(results.voltage), -v_lim, v_lim, "V"),
        ("current", np.asarray(results.current), -i_lim, i_lim, "A"),
        ("speed", np.asarray(results.qd), -w_lim, w_lim, "rad/s"),
        ("joint range", np.asarray(results.q), lower, upper, "rad"),
    )
    for quantity, x, lo, hi, unit in signals:
        for j, name in enumerate(names):
            col = x[:, j]
            if quantity == "voltage" and clip is not None:
                at = np.abs(col) >= clip[j] * (1.0 - CLIP_TOLERANCE)
                if at.any():
                    clipped.append(
                        {
                            "joint": name,
                            "limit_v": float(clip[j]),
                            "first_s": _first(at, t),
                            "fraction_of_run": float(np.mean(at)),
                        }
                    )
                if clip[j] <= hi[j]:
                    continue
            over = (col > hi[j]) | (col < lo[j])
            if not over.any():
                continue
            k = int(np.argmax(np.maximum(col - hi[j], lo[j] - col)))
            exceeded.append(
                {
                    "joint": name,
                    "quantity": quantity,
                    "value": float(col[k]),
                    "limit": float(hi[j] if col[k] > 0 else lo[j]),
                    "unit": unit,
                    "time_s": float(t[k]),
                }
            )
    met = all(j["within"] for j in joints) and not results.partial
    return {
        "ok": bool(met and not exceeded),
        "bound_rad": bound,
        "bound_met": bool(met),
        "partial": bool(results.partial),
        "joints": joints,
        "limits_exceeded": exceeded,
        "voltage_clipped": clipped,
    }


def verdict_lines(verdict: dict, label: str = "run") -> list[tuple[int, str]]:
    """``(logging level, line)`` of a verdict: a warning per miss, or one
    info line when the run met everything."""
    out = []
    bound = verdict["bound_rad"]
    if verdict.get("partial"):
        out.append(
            (logging.WARNING, f"{label}: stopped early: no verdict on the bound")
        )
    for j in verdict["joints"]:
        if not j["within"]:
            out.append(
                (
                    logging.WARNING,
                    f"{label}: {j['joint']} missed the bound {bound:g} rad: max "
                    f"|theta - theta_d| = {j['max_error_rad']:.3g} rad "
                    f"({j['max_error_rad'] / bound:.2g}x)",
                )
            )
    for e in verdict["limits_exceeded"]:
        out.append(
            (
                logging.WARNING,
                f"{label}: {e['joint']} exceeded its {e['quantity']} limit: "
                f"{e['value']:.4g} {e['unit']} against {e['limit']:.4g} "
                f"{e['unit']} at t = {e['time_s']:.3f} s",
            )
        )
    for c in verdict["voltage_clipped"]:
        out.append(
            (
                logging.WARNING,
                f"{label}: {c['joint']}'s voltage clipped at {c['limit_v']:g} V "
                f"from t = {c['first_s']:.3f} s, {100 * c['fraction_of_run']:.1f} % "
                "of the run",
            )
        )
    if not out:
        worst = max(j["max_error_rad"] for j in verdict["joints"])
        out.append(
            (
                logging.INFO,
                f"{label}: met the bound {bound:g} rad on every joint (worst "
                f"{worst:.3g} rad), no limit exceeded",
            )
        )
    return out


def log_verdict(verdict: dict, label: str = "run", logger=None) -> None:
    """Logs :func:`verdict_lines` on the ``drake_ff`` logger (stderr)."""
    logger = logger or logging.getLogger("drake_ff")
    for level, line in verdict_lines(verdict, label):
        logger.log(level, "verdict: %s", line)
