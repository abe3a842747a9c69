"""The bench's figures as a short human-readable table (``drake-ff bench``)."""

from __future__ import annotations


def _realistic_mark(out: dict) -> str:
    fast = out["realistic_realtime_factor"] >= out["realistic_realtime_min"]
    return "ok" if fast else "MISSED"


def format_report(out: dict) -> str:
    """A short human-readable table of the bench's figures.

    ``out`` is :func:`drake_ff.studies.bench.run_bench`'s (plain JSON-ready
    data).
    """
    ok = out["meets_targets"]

    def mark(key):
        return "ok" if ok[key] else "MISSED"

    cpu = out.get("cpu_s")
    lines = [
        f"paper scenario, {out['settings']['duration_s']:g} s simulated, "
        f"{out['settings']['integrator']} at accuracy {out['settings']['accuracy']:g}, "
        f"median of {out['settings']['runs']} runs",
        f"  drake_ff        {out['drake_ff_s'] * 1e3:8.1f} ms  "
        f"({out['counts']['drake_ff_steps']} steps, "
        f"{out['realtime_factor']:.1f}x real time: {mark('realtime_factor')})",
        *(
            [
                f"  realistic servo {out['realistic_s'] * 1e3:8.1f} ms  "
                f"({out['realistic_steps']} steps, "
                f"{out['realistic_realtime_factor']:.1f}x real time, target "
                f">= {out['realistic_realtime_min']:g}x: "
                f"{_realistic_mark(out)})"
            ]
            if "realistic_s" in out
            else []
        ),
        f"  native floor    {out['native_floor_s'] * 1e3:8.1f} ms  "
        f"ratio_to_floor {out['ratio_to_floor']:.3f} ({mark('ratio_to_floor')})",
        f"  scipy RK45      {out['scipy_baseline_s'] * 1e3:8.1f} ms  "
        f"speedup_vs_scipy {out['speedup_vs_scipy']:.1f} ({mark('speedup_vs_scipy')})",
        f"  max deviation from the tight reference {out['max_deviation_rad']:.2e} rad "
        f"({mark('max_deviation_rad')})",
        *(
            [
                f"  processor time: drake_ff {cpu['drake_ff'] * 1e3:.1f} ms, floor "
                f"{cpu['floor'] * 1e3:.1f} ms, ratio {out['ratio_to_floor_cpu']:.3f}"
                " (the simulating thread's; steadier than wall time under load)"
            ]
            if cpu
            else []
        ),
    ]
    if not ok["realtime_factor"]:
        lines.append(_realtime_note(out))
    if "realistic_s" in out and _realistic_mark(out) != "ok":
        lines.append(_realistic_note(out))
    if "leaf_s" in out:
        lines.append(
            f"  leaf systems    {out['leaf_s'] * 1e3:8.1f} ms  "
            f"{out['leaf_ratio']:.2f}x drake_ff ({out['leaf_steps']} steps, "
            f"q within {out['leaf_deviation_rad']:.1e} rad of drake_ff)"
        )
    if "python_compensator_s" in out:
        lines.append(
            f"  pure-Python compensator variant {out['python_compensator_s'] * 1e3:.1f}"
            f" ms, {out['python_compensator_ratio']:.2f}x drake_ff"
        )
    c = out.get("c_step")
    if c is not None:
        if "skipped" in c:
            lines.append(f"  exported C step: skipped ({c['skipped']})")
        else:
            lines.append(
                f"  exported C step {c['ns_per_call']:.0f} ns per call "
                f"({c['flops_per_step']['total']} flops, {c['calls']} calls, "
                "median of 5)"
            )
    prof = out["profile"]
    lines.append(
        f"  derivative: drake_ff {prof['drake_ff_derivative_us']:.1f} us, floor "
        f"{prof['native_floor_derivative_us']:.1f} us, scipy rhs "
        f"{prof['scipy_rhs_us']:.1f} us"
    )
    per = prof["per_step_us"]
    bare_s = prof["native_floor_no_logging_s"] * 1e3
    state_s = prof["native_floor_state_logging_only_s"] * 1e3
    lines.append(
        f"  floor without loggers {bare_s:.1f} ms, with the state logger only "
        f"{state_s:.1f} ms; per step: drake_ff {per['drake_ff']:.1f} us, floor "
        f"{per['native_floor']:.1f} us"
    )
    lines += arm_lines(out)
    if "scaling" in out:
        lines.append("  duration [s]  drake_ff [ms]  floor [ms]  steps")
        for r in out["scaling"]["duration"]:
            lines.append(
                f"  {r['duration_s']:12g}  {r['drake_ff_s'] * 1e3:13.1f}  "
                f"{r['native_floor_s'] * 1e3:10.1f}  {r['steps']:5d}"
            )
        lines.append("  accuracy  drake_ff [ms]  floor [ms]  steps  max dev [rad]")
        for r in out["scaling"]["accuracy"]:
            dev = r.get("max_deviation_rad")
            lines.append(
                f"  {r['accuracy']:8g}  {r['drake_ff_s'] * 1e3:13.1f}  "
                f"{r['native_floor_s'] * 1e3:10.1f}  {r['steps']:5d}  "
                + (f"{dev:.2e}" if dev is not None else "-")
            )
        caps = out["scaling"].get("max_step", [])
        if caps:
            lines.append(
                "  max step [ms]  drake_ff [ms]  x real time  steps  "
                "|q - q_ref| / peak error, worst joint"
            )
        for r in caps:
            tee = r.get("tracking_error_error")
            lines.append(
                f"  {r['max_step_s'] * 1e3:13g}  {r['drake_ff_s'] * 1e3:13.1f}  "
                f"{r['realtime_factor']:11.1f}  {r['steps']:5d}  "
                + (f"{max(tee) * 100:.2f} %" if tee is not None else "-")
            )
    return "\n".join(lines)


def _realistic_note(out: dict) -> str:
    """Why the realistic servo misses its target: the time it needs, its steps."""
    duration = out["settings"]["duration_s"]
    need = duration / out["realistic_realtime_min"]
    rs = out.get("realistic_settings", {})
    return (
        f"  {out['realistic_realtime_min']:g}x real time needs <= {need * 1e3:.0f} ms; "
        f"the servo takes {out['realistic_steps']} fixed {rs.get('integrator', '?')} "
        f"steps of {rs.get('max_step_s', float('nan')) * 1e3:g} ms "
        "(the warm wrist's electrical pole bounds the explicit step; every "
        "block of the sampled side costs time at each evaluation: README "
        "'Performance and sweeps')"
    )


def _realtime_note(out: dict) -> str:
    """Why the real-time target is missed: the time it needs against the floor's."""
    duration = out["settings"]["duration_s"]
    target = out["targets"]["realtime_factor_min"]
    need = duration / target
    floor = out["native_floor_s"]
    return (
        f"  {target:g}x real time needs <= "
        f"{need * 1e3:.0f} ms; the native floor itself takes {floor * 1e3:.0f} ms "
        f"({duration / floor:.1f}x) at max step "
        f"{out['settings']['max_step_s'] * 1e3:g} ms (the step cap sets the "
        "tracking error's accuracy; see the max-step table of the full run)"
    )


def arm_lines(out: dict) -> list[str]:
    """The per-arm rows (``out["arms"]``) and the servos (``out["servos"]``)."""
    lines = []
    arms = out.get("arms") or {}
    target = out.get("targets", {}).get("ratio_to_floor_max")
    if arms:
        lines.append(
            "  arm        N  derivative: drake_ff [us]  floor [us]  ratio"
            "   run [ms]  floor [ms]  ratio_to_floor"
        )
    for name, r in arms.items():
        run = (
            f"  {r['drake_ff_s'] * 1e3:9.1f}  {r['native_floor_s'] * 1e3:10.1f}  "
            f"{r['ratio_to_floor']:.3f}"
            + (
                f" ({'ok' if r['ratio_to_floor'] <= target else 'MISSED'})"
                if target is not None
                else ""
            )
            if "drake_ff_s" in r
            else ""
        )
        lines.append(
            f"  {name:9s} {r['joints']:2d}  {r['drake_ff_derivative_us']:25.1f}  "
            f"{r['native_floor_derivative_us']:10.1f}  {r['derivative_ratio']:5.2f}"
            + run
        )
    servos = out.get("servos") or {}
    rows = servos.get("robots") or {}
    default = servos.get("default")
    if rows:
        lines.append("  realistic servo  N  x real time  wall [ms]  simulated [s]")
    for name, r in rows.items():
        more = default in rows and r["joints"] > rows[default]["joints"]
        verdict = ""
        if name != default and default in rows:
            verdict = f"  {r['over_default']:.3f}x {default}'s"
            if more:
                ok = r["over_default"] >= servos.get("ratio_min", 1.0)
                verdict += " (target >= 1: " + ("ok" if ok else "MISSED") + ")"
        lines.append(
            f"  {name:15s} {r['joints']:2d}  {r['realtime_factor']:11.2f}  "
            f"{r['wall_s'] * 1e3:9.1f}  {r['duration_s']:13g}" + verdict
        )
    return lines
