"""drake-ff tune: a certified design with the best tracking, per joint, for any arm.

Searches per joint the outer poles ``[-f, -a, -c, -c]`` relative to the
joint's motor (f at R/L, a fraction of it, or a double pole at a; a and c on
grids), the gains on the rotor plus the arm's mean inertia, against the
robustness certificate over the arm's inertia range and the motor box (PM >=
45 deg, GM >= 6 dB up and down, damping >= 0.35, delay margin >= 1 ms; the
discrete law at the configured rate and delay), minimising the predicted worst
tracking error on the configured trajectory with the arm's load. For a sampled
servo (deviations.sampling.rate > 0) it then searches the sampled laws' poles
(deviations.sampling.outer_poles, scales of the tuned poles) and the observer's
bandwidth against the certificate with the observer in the loop (PM >= 30
deg, GM >= 4 dB, box stable). One simulation confirms the choice: the worst
error and the peak voltages and currents against the motor file's limits less
--limit-margin (a sampled joint over a limit takes its next slower law).

Writes DIR/design.json (the schema of 'drake-ff design --json'),
DIR/config.yaml (the input configuration with the tuned fields; its relative
paths made absolute) and DIR/tune.json (every candidate: poles, passed,
binding target and its figure, objective; the choice; the confirming run),
rewritten atomically after every batch so that an interrupted tune keeps its
best candidate so far. The search's batches are fixed, so the result does not
depend on --workers.

Exit status: 0 when every joint is certified and the confirming run is within
the limits; 3 when a joint has no candidate that meets the targets (or the run
exceeds a limit): the message names the binding constraint and its figure,
and the best candidate is still written; 2 for bad input.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

from drake_ff.commands._common import add_config_option, add_parser, config_from_args

#: Exit status of an infeasible tune (the best candidate is still written).
INFEASIBLE = 3


def _floats(text: str) -> tuple:
    from drake_ff.errors import ConfigError

    try:
        return tuple(float(x) for x in text.split(",") if x.strip())
    except ValueError:
        raise ConfigError(
            f"grid {text!r}; allowed: comma-separated numbers, e.g. 50,100,200"
        ) from None


def register(sub) -> None:
    p = add_parser(
        sub,
        "tune",
        "search a certified design with the best tracking (per joint)",
        __doc__,
        "drake-ff tune --config examples/iiwa14.yaml --out results/iiwa14_tuned",
    )
    add_config_option(p)
    p.add_argument("--out", metavar="DIR", required=True, help="output folder")
    p.add_argument(
        "--workers",
        type=int,
        default=None,
        metavar="K",
        help="processes certifying candidates (default: the number of cores; "
        "the result does not depend on it)",
    )
    p.add_argument(
        "--p",
        default="auto",
        choices=("1", "2", "auto"),
        help="disturbance-model order: 1, 2, or auto (default: both searched, "
        "the one that meets the targets with the smaller confirmed error kept)",
    )
    p.add_argument(
        "--search",
        choices=("all", "continuous", "sampled"),
        default="all",
        help="what to search (default all)",
    )
    p.add_argument(
        "--second",
        default=None,
        metavar="LIST",
        help="grid of the second pole [1/s], e.g. 50,100,200,300,600",
    )
    p.add_argument(
        "--slow",
        default=None,
        metavar="LIST",
        help="grid of the slow poles [1/s], e.g. 10,20,40,80,150",
    )
    p.add_argument(
        "--limit-margin",
        type=float,
        default=0.05,
        help="margin below the voltage and current limits (default 0.05)",
    )
    p.add_argument(
        "--phase-margin",
        type=float,
        default=None,
        metavar="DEG",
        help="phase-margin target [deg] (default the certificate's 45)",
    )
    p.add_argument(
        "--gain-margin",
        type=float,
        default=None,
        metavar="DB",
        help="gain-margin target up and down [dB] (default 6)",
    )
    p.add_argument(
        "--damping", type=float, default=None, help="damping target (default 0.35)"
    )
    p.add_argument(
        "--delay-margin",
        type=float,
        default=None,
        metavar="S",
        help="delay-margin target [s] (default 0.001)",
    )
    p.add_argument(
        "--rounds",
        type=int,
        default=3,
        help="confirming simulations at most (default 3)",
    )
    p.add_argument(
        "--save-preset",
        metavar="NAME",
        default=None,
        help="write the tuned design into the robot folder's design file as "
        "preset NAME, the robot's default from then on (only when every joint "
        "is certified; a robot of files only has no folder: give robot.folder)",
    )
    p.set_defaults(func=run)


def options_from_args(args):
    from drake_ff.studies.tune import TuneOptions

    opts = TuneOptions(
        p=1 if args.p == "auto" else int(args.p),
        workers=args.workers if args.workers is not None else os.cpu_count() or 1,
        search=args.search,
        limit_margin=args.limit_margin,
        rounds=args.rounds,
    )
    if args.second is not None:
        opts.second = _floats(args.second)
    if args.slow is not None:
        opts.slow = _floats(args.slow)
    for name, key in (
        ("phase_margin", "phase_margin_deg"),
        ("gain_margin", "gain_margin_db"),
        ("damping", "damping"),
        ("delay_margin", "delay_margin_s"),
    ):
        v = getattr(args, name)
        if v is not None:
            opts.targets[key] = v
    opts.validate()
    return opts


def _progress(total_hint: int):
    if not sys.stderr.isatty():
        return None, None
    from tqdm import tqdm

    bar = tqdm(total=total_hint, unit="cand", desc="tune", leave=False)
    return bar, bar.update


def run(args) -> int:
    from drake_ff.studies.tune import tune, write_outputs

    cfg = config_from_args(args)
    opts = options_from_args(args)
    out = Path(args.out)
    from drake_ff.studies.tune import _files

    atomic_write_json, ensure_dir = _files().atomic_write_json, _files().ensure_dir

    ensure_dir(out)
    bar, step = _progress(0)

    def update(table):
        atomic_write_json(out / "tune.json", table)
        if bar is not None:
            n = sum(len(j["candidates"]) for j in table["joints"])
            if n != bar.total:
                bar.total = n
                bar.refresh()

    try:
        table = tune(cfg, opts, on_update=update, progress=step)
        if args.p == "auto":
            import dataclasses

            from drake_ff.studies.tune import better_order

            other = tune(
                cfg, dataclasses.replace(opts, p=2), on_update=None, progress=step
            )
            table = better_order(table, other)
            update(table)
    except KeyboardInterrupt:
        print(
            f"tune interrupted: the best candidates so far are in {out / 'tune.json'}",
            file=sys.stderr,
        )
        return 130
    finally:
        if bar is not None:
            bar.close()
    write_outputs(cfg, table, out, config_path=args.config)
    for line in summary_lines(table):
        print(line)
    if args.save_preset:
        from drake_ff.studies.tune import save_preset

        if not table["ok"]:
            print(
                f"--save-preset {args.save_preset}: not saved, the tune misses "
                f"its targets ({table['problems'][0]})",
                file=sys.stderr,
            )
            return INFEASIBLE
        path = save_preset(cfg, table, args.save_preset)
        print(f"saved preset {args.save_preset!r} as the default of {path}")
    return 0 if table["ok"] else INFEASIBLE


def summary_lines(table: dict) -> list[str]:
    lines = []
    for j in table["joints"]:
        c = j["chosen"] or {}
        n_eval = sum(r.get("evaluated", False) for r in j["candidates"])
        n_ok = sum(bool(r.get("ok")) for r in j["candidates"])
        lines.append(
            f"{j['name']}: {'certified' if j['ok'] else 'NOT certified'}, poles "
            f"{[round(x, 4) for x in c.get('poles', [])]}, predicted error "
            f"{c.get('objective', float('nan')):.3g} rad ({n_ok} of the "
            f"{n_eval} candidates checked meet the targets, of "
            f"{len(j['candidates'])})"
        )
    s = table.get("sampled")
    if s and s.get("chosen") is not None:
        b = s["bandwidths"][s["chosen"]]
        lines.append(
            f"sampled laws: observer {b['observer_bandwidth']} rad/s; "
            + ", ".join(
                f"{jr['name']} x{jr['chosen']['scale']:g}"
                + ("" if jr["ok"] else " (NOT certified)")
                for jr in b["joints"]
            )
        )
    c = table.get("confirm") or {}
    if "worst_error" in c:
        lines.append(
            f"confirming run: worst error {c['worst_error']:.4g} rad "
            f"({'within' if c['within_bound'] else 'beyond'} 0.0014 rad); "
            + (
                "limits kept"
                if not c["over_limits"]
                else "; ".join(o["text"] for o in c["over_limits"])
            )
        )
    for p in table["problems"]:
        lines.append(f"! {p}")
    lines.append(
        f"tune: {'ok' if table['ok'] else 'infeasible (exit 3)'}; "
        f"{table.get('wall_time_s', 0):.1f} s"
    )
    return lines
