"""Closed-loop analysis: Drake linearization against the design, margins, Bode."""

import numpy as np
import pytest

from drake_ff.config import load_config, replace
from drake_ff.sim import linearization
from drake_ff.sim.closed_loop import design_for
from drake_ff.studies import analysis

# Distinct poles: a repeated pole of multiplicity m is only computable to
# about eps^(1/m) (1e-4 for m = 4), which would hide a real mismatch.
DISTINCT = {
    1: [[-150.0, -200.0, -250.0, -300.0]] * 3 + [[-100.0, -130.0, -170.0, -220.0]] * 3,
    2: [[-150.0, -190.0, -230.0, -270.0, -310.0]] * 3
    + [[-100.0, -125.0, -150.0, -180.0, -210.0]] * 3,
}


@pytest.fixture(scope="module")
def cfg():
    return load_config()


@pytest.mark.parametrize("p", [1, 2])
def test_rotors_only_eigenvalues_are_the_outer_poles(cfg, p):
    c = replace(cfg, **{"design.p": p, "design.outer_poles": DISTINCT[p]})
    data = analysis.linearize_rotors_only(c)
    assert data["num_eigenvalues"] == (p + 3) * 6, (
        f"p = {p}: {data['num_eigenvalues']} eigenvalues, expected {(p + 3) * 6}"
    )
    for j in data["joints"]:
        assert j["block_size"] == p + 3, (
            f"{j['name']}: block of {j['block_size']} states"
        )
        assert j["extra_eigenvalues"] == [], (
            f"{j['name']}: extra {j['extra_eigenvalues']}"
        )
        assert j["max_relative_mismatch"] < 1e-6, (
            f"{j['name']}, p = {p}: eigenvalues miss the design by "
            f"{j['max_relative_mismatch']:.2e} relative"
        )


@pytest.mark.parametrize("p", [1, 2])
def test_default_repeated_poles_match_by_characteristic_polynomial(cfg, p):
    data = analysis.linearize_rotors_only(replace(cfg, **{"design.p": p}))
    for j in data["joints"]:
        assert j["charpoly_mismatch"] < 1e-9, (
            f"{j['name']}: charpoly off by {j['charpoly_mismatch']:.2e}"
        )
        # Multiplicity p + 3 limits the eigenvalues to ~eps^(1/(p+3)).
        assert j["max_relative_mismatch"] < 1e-2, j["max_relative_mismatch"]


def test_inner_poles_do_not_change_the_closed_loop(cfg):
    c = replace(cfg, scenario="no-load", **{"simulation.duration": 0.3})
    eq = analysis.inner_pole_equivalence(c, factor=0.6)
    assert eq["K_a"] != eq["K_b"], "the two designs must differ in K"
    assert eq["max_relative_total_gain_difference"] < 1e-12, eq
    # Same closed loop: the trajectories agree to the integrator's precision,
    # far below the tracking error itself (~3e-5 rad).
    assert eq["max_abs_angle_difference"] < 1e-10, eq["max_abs_angle_difference"]
    assert eq["max_abs_tracking_error"] > 1e-6, "the comparison needs a nonzero error"


def test_numpy_joint_loop_matches_the_design(cfg):
    # The per-joint models behind margins and Bode have the designed poles too.
    design = design_for(cfg)
    for d in design:
        sys = analysis.disturbance_system(d)
        err, _ = linearization.match_poles(np.linalg.eigvals(sys.A), d.outer_poles)
        assert err < 1e-2, f"{d.name}: closed loop of joint_loop misses by {err:.2e}"


def test_disturbance_rejection_integral_action(cfg):
    design = design_for(cfg)
    d2 = design_for(replace(cfg, **{"design.p": 2}))
    bode = analysis.disturbance_bode(
        {"p1": (design, True), "p2": (d2, True), "ff": (design, False)},
        omega=[0.1, 1.0, 1e3],
    )
    for j in range(6):
        p1 = bode["controllers"]["p1"][j]["magnitude"]
        p2 = bode["controllers"]["p2"][j]["magnitude"]
        ff = bode["controllers"]["ff"][j]["magnitude"]
        # Integral action: |e/tau| -> 0 like w (p = 1) or w^2 (p = 2) at low
        # frequency; the feedforward-only loop has a static error.
        assert p1[0] < 0.2 * p1[1], f"joint {j + 1}: p=1 slope {p1[:2]}"
        assert p2[0] < 0.02 * p2[1], f"joint {j + 1}: p=2 slope {p2[:2]}"
        assert ff[0] > 100 * p1[0], f"joint {j + 1}: ff {ff[0]:.2e} vs p1 {p1[0]:.2e}"


def test_margins_sampling_costs_phase(cfg):
    m = analysis.margins(design_for(cfg), sample_rates=(1000.0, 500.0))
    for joint in m:
        pm = [c["phase_margin_deg"] for c in joint["cases"]]
        assert pm[0] > pm[1] > pm[2], f"{joint['name']}: phase margins {pm}"
        assert pm[0] > 5.0, f"{joint['name']}: continuous phase margin {pm[0]}"
        dm = joint["cases"][0]["delay_margin_s"]
        assert 1e-4 < dm < 1e-1, f"{joint['name']}: delay margin {dm} s"


def test_full_arm_moves_the_poles_but_stays_stable(cfg):
    data = linearization.eigenvalues_along_trajectory(cfg, times=(0.0, 1.0))
    for row in data["rows"]:
        assert len(row["eigenvalues"]) == 24, len(row["eigenvalues"])
        # The arm's inertia (up to 4x the rotor's on joint 1) is not in the
        # design: the poles move, but every one stays in the left half-plane.
        assert row["max_real_part"] < 0, row["max_real_part"]
        assert row["max_relative_shift"] > 0.1, row["max_relative_shift"]


def test_linearize_command_output(tmp_path, capsys):
    """README: 'Drake linearization of the whole loop, margins, disturbance Bode'.

    The printed note explains the two mismatch columns, and the numbers bear
    it out: single eigenvalues of the 4-fold poles match to about eps^(1/4),
    the characteristic polynomials to rounding.
    """
    import re

    from drake_ff.cli import main

    out = tmp_path / "lin"
    assert main(["linearize", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    # The default preset's largest multiplicity (models/ design file).
    from drake_ff import robots

    rows = robots.get_robot().presets.get().poles(1)
    times = max(max(row.count(z) for z in row) for row in rows)
    assert f"repeats a pole {times} times" in text, text
    assert "charpoly column is the check" in text
    rows = re.findall(
        r"^(joint\d)\s+[-\d x,.]+?\s+([\d.]+e?[+-]?\d*)\s+([\d.]+e?[+-]?\d*)$",
        text,
        re.M,
    )[:6]
    assert [r[0] for r in rows] == [f"joint{j}" for j in range(1, 7)], text
    poles = robots.get_robot().presets.get().poles(1)
    for (name, single, charpoly), row in zip(rows, poles, strict=True):
        # A pole of multiplicity m matches to about eps^(1/m) (x the conditioning).
        m = max(row.count(z) for z in row)
        tol = np.finfo(float).eps ** (1.0 / m)
        assert 0.1 * tol < float(single) < 30 * tol, f"{name}: {single} (m = {m})"
        assert float(charpoly) < 1e-12, f"{name}: charpoly {charpoly}"
    margins = re.search(
        r"^joint5\s+cont\.\s+[\d.]+\s+[\d.]+\s+(?:[\d.]+|inf)$", text, re.M
    )
    assert margins, text
    for number in re.findall(r"(?<![\w.-])\d+\.\d+", text):
        digits = number.replace(".", "").lstrip("0")
        assert len(digits) <= 3, f"{number}: more than 3 significant digits"
    for name in (
        "linearize.json",
        "disturbance_bode.json",
        "eigenvalues_along_trajectory.png",
        "disturbance_bode.png",
    ):
        assert (out / name).stat().st_size > 1000, name
    assert f"all figures: {out / 'linearize.json'}" in text
