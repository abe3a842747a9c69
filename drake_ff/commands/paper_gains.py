"""drake-ff paper-gains: the paper's own Tables 1-2 under the shipped motors.

Per joint: the inner and outer poles the printed gains imply (k0 = K1), and
whether each loop is stable; if every joint is stable, the paper scenario
simulated with those gains. Table 2's joint-5 mu4 = 10.5 is read as a misprint
for 0.0105 (see the default robot folder's paper_gains.yaml); --literal uses
10.5 as printed.
"""

from __future__ import annotations

import numpy as np

from drake_ff.commands._common import add_config_option, add_parser, config_from_args
from drake_ff.config.bounds import PAPER_BOUND


def register(sub) -> None:
    p = add_parser(
        sub,
        "paper-gains",
        "poles and stability of the paper's own gains (Tables 1-2)",
        __doc__,
        "drake-ff paper-gains --json",
    )
    add_config_option(p)
    p.add_argument("--json", action="store_true", help="print JSON")
    p.add_argument(
        "--literal", action="store_true", help="use joint 5's mu4 = 10.5 as printed"
    )
    p.add_argument("--no-simulate", action="store_true", help="only the pole analysis")
    p.set_defaults(func=run)


def _fmt(poles) -> str:
    return ", ".join(
        f"{re:.4g}" if abs(im) < 1e-9 else f"{re:.4g}{im:+.4g}j" for re, im in poles
    )


def run(args) -> int:
    from drake_ff.errors import DesignError
    from drake_ff.files import to_json_text
    from drake_ff.sim.closed_loop import nominal_motors
    from drake_ff.studies import paper_gains

    cfg = config_from_args(args)
    analysis = paper_gains.paper_gains_analysis(
        nominal_motors(cfg), literal_joint5=args.literal
    )
    sim, refusal = None, None
    if not args.no_simulate:
        try:
            res = paper_gains.simulate_paper_gains(cfg, analysis)
            s = res.summary()
            sim = {
                "max_abs_tracking_error": s["max_abs_tracking_error"],
                "max_abs_voltage": s["max_abs_voltage"],
                "max_abs_current": s["max_abs_current"],
                "meets_paper_bound": bool(
                    max(s["max_abs_tracking_error"]) <= PAPER_BOUND
                ),
            }
        except DesignError as e:
            refusal = str(e)
    if args.json:
        data = {k: v for k, v in analysis.items() if k != "joints"}
        data["joints"] = [
            {k: v for k, v in j.items() if k != "design"} for j in analysis["joints"]
        ]
        data["simulation"] = sim
        data["refused"] = refusal
        print(to_json_text(data), end="")
    else:
        print(analysis["joint5_mu4_note"])
        for j in analysis["joints"]:
            print(
                f"{j['name']}: inner [{_fmt(j['inner_poles'])}] "
                f"{'stable' if j['inner_stable'] else 'UNSTABLE'}; outer "
                f"[{_fmt(j['outer_poles'])}] "
                f"{'stable' if j['outer_stable'] else 'UNSTABLE'}"
            )
        if sim:
            errs = np.array(sim["max_abs_tracking_error"])
            print(
                "simulated with these gains: max |theta - theta_d| = "
                + ", ".join(f"{e:.3e}" for e in errs)
                + f" rad (paper: {PAPER_BOUND})"
            )
        if refusal:
            print(f"not simulated: {refusal}")
    return 1 if refusal else 0
