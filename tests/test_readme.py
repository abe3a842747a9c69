"""Every claim the README and the manual make about a command's output, checked.

The documentation is ``README.md`` and the manual's pages (``docs/*.md``): a
command line or table moved from one to the other keeps its check.

Each command line in the README's code blocks (``drake-ff ...``, ``make ...``)
has an entry in ``CLAIMS``: either a check in this file that runs the command
and looks at what it prints or writes, or the test elsewhere that does (for
the slow ones: paper, compare, bench, sweep), which must exist. A README line
without an entry fails here, so a new claim cannot go unchecked.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

from drake_ff.cli import build_parser, main

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
#: The manual's hand-written pages (the build writes the others).
MANUAL = sorted(
    p for p in (ROOT / "docs").glob("*.md") if p.name not in ("measurements.md",)
)
SHORT = "simulation:\n  duration: 0.3\n"


#: The manual's measured tables, written by docs/measure.py and included by
#: the pages (tests/test_measured.py checks their stamps).
MEASURED = sorted((ROOT / "docs" / "measured").glob("*.md"))


def docs_text() -> str:
    """The README and the manual's pages, one text."""
    return "\n\n".join(p.read_text() for p in (README, *MANUAL))


def tables_text() -> str:
    """The README, the manual's pages and the measured fragments they include."""
    return "\n\n".join(p.read_text() for p in (README, *MANUAL, *MEASURED))


def readme_command_lines() -> list[str]:
    """The command lines of the documentation's code blocks."""
    lines, inside = [], False
    for line in docs_text().splitlines():
        if line.startswith("```"):
            inside = not inside
            continue
        if inside and re.match(r"(drake-ff|make) ", line):
            lines.append(line.strip())
    return lines


def run(capsys, argv):
    status = main(argv)
    out = capsys.readouterr()
    assert status == 0, f"{argv}: status {status}; {out.err[-400:]}"
    return out.out, out.err


def short_config(tmp_path) -> Path:
    path = tmp_path / "short.yaml"
    path.write_text(SHORT)
    return path


# --- checks run here -----------------------------------------------------------


def check_design(tmp_path, capsys):
    """'verified K, k0, mu and poles per joint', 'with the reason for each'."""
    from drake_ff.design import DEFAULT_REASONS

    text, _ = run(capsys, ["design"])
    blocks = re.split(r"\n(?=joint\d: )", text)[1:]
    assert [b.split(":")[0] for b in blocks] == [f"joint{j}" for j in range(1, 7)]
    for block, (name, reason) in zip(blocks, DEFAULT_REASONS.items(), strict=True):
        for needle in ("K  = [", "k0 = ", "mu = [", "inner poles [", "outer poles ["):
            assert needle in block, f"{name}: no {needle!r} in {block}"
        mismatches = [float(m) for m in re.findall(r"mismatch ([\d.e+-]+)", block)]
        assert len(mismatches) == 2 and max(mismatches) < 1e-9, f"{name}: verified?"
        assert f"why: {reason}" in block, f"{name}: the default's reason is missing"
    data = json.loads(run(capsys, ["design", "--json"])[0])
    for joint in data["joints"]:
        assert {"K", "k0", "mu", "inner_poles", "outer_poles"} <= set(joint), joint


def check_simulate(tmp_path, capsys):
    """'one run: DIR/results.npz, DIR/summary.json'; '--plots: PNG figures beside'."""
    out = tmp_path / "run"
    run(
        capsys, ["simulate", "--config", str(short_config(tmp_path)), "--out", str(out)]
    )
    with np.load(out / "results.npz") as data:
        assert data["q"].shape[1] == 6 and data["t"][-1] == pytest.approx(0.3)
    summary = json.loads((out / "summary.json").read_text())
    assert len(summary["max_abs_tracking_error"]) == 6
    plots = tmp_path / "plots"
    run(
        capsys,
        ["simulate", "--config", str(short_config(tmp_path)), "--out", str(plots)]
        + ["--plots"],
    )
    pngs = sorted(p.name for p in plots.glob("*.png"))
    assert len(pngs) >= 4 and (plots / "results.npz").exists(), pngs


def check_simulate_saved_design(tmp_path, capsys):
    """'run a saved design'."""
    saved = tmp_path / "design.json"
    saved.write_text(run(capsys, ["design", "--json"])[0])
    out = tmp_path / "saved"
    cfg = str(short_config(tmp_path))
    run(
        capsys, ["simulate", "--design", str(saved), "--config", cfg, "--out", str(out)]
    )
    summary = json.loads((out / "summary.json").read_text())
    used = summary["design"]["joints"][0]["K"]
    assert used == json.loads(saved.read_text())["joints"][0]["K"], "the saved gains"


def check_paper_gains(tmp_path, capsys):
    """'the paper's own Tables 1-2 under our motors'."""
    from drake_ff.studies.paper_gains import paper_tables

    text, _ = run(capsys, ["paper-gains"])
    for j in range(1, 7):
        assert re.search(rf"^joint{j}: inner \[.*\] (stable|UNSTABLE)", text, re.M), (
            text
        )
    data = json.loads(run(capsys, ["paper-gains", "--json"])[0])
    K = np.array([joint["K"] for joint in data["joints"]])
    np.testing.assert_array_equal(K, paper_tables()["K"], "Table 1's K")


def check_summary(tmp_path, capsys):
    """'the PUMA560 model and motor data'."""
    from drake_ff.robots import load_motors

    text, _ = run(capsys, ["summary"])
    assert "PUMA 560 (model file puma560.urdf)" in text
    for m in load_motors():
        row = re.search(rf"^\s+{m.name}\s+([\d.]+)", text, re.M)
        assert row and float(row.group(1)) == pytest.approx(m.gear_ratio, rel=1e-4)


def check_help(tmp_path, capsys):
    """'every command, with an example'."""
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    for name, p in sub.choices.items():
        epilog = p.epilog or ""
        assert "example" in epilog and "drake-ff" in epilog, f"{name}: {epilog!r}"
    assert main(["--help"]) == 0
    assert "example" in capsys.readouterr().out


def check_config(tmp_path, capsys):
    """'config --print-defaults > my.yaml && config --check my.yaml'."""
    text, _ = run(capsys, ["config", "--print-defaults"])
    mine = tmp_path / "my.yaml"
    mine.write_text(text)
    run(capsys, ["config", "--check", str(mine)])


#: README line (its start) -> a check here, or "tests/FILE.py::TEST" elsewhere.
CLAIMS = {
    "make paper": [
        "tests/test_setup.py::test_make_paper_installs_only_the_runtime_dependencies",
        "tests/test_output_report.py::test_paper_writes_what_the_readme_says",
    ],
    "make test": [
        "tests/test_setup.py::test_make_test_adds_the_test_extra_and_runs_pytest"
    ],
    "drake-ff paper --out": [
        "tests/test_output_report.py::test_paper_writes_what_the_readme_says",
        "tests/test_output_report.py::test_report_opens_in_chromium",
    ],
    "drake-ff design [--json]": [check_design],
    "drake-ff report --config FILE --out DIR": [
        "tests/test_robots_any_arm.py::test_shipped_arms_run_design_simulate_servo_and_export",
    ],
    "drake-ff summary --config examples/iiwa14.yaml": [
        "tests/test_robots_any_arm.py::test_shipped_robots_load_from_their_folders",
    ],
    "drake-ff design --config examples/planar2.yaml": [
        "tests/test_robots_any_arm.py::test_shipped_arms_run_design_simulate_servo_and_export",
    ],
    "drake-ff simulate --config examples/realistic.yaml": [
        "tests/test_studies_servo.py::test_realistic_servo_keeps_every_current_within_its_limit",
    ],
    "drake-ff export --config examples/planar2_servo.yaml": [
        "tests/test_robots_any_arm.py::test_shipped_arms_run_design_simulate_servo_and_export",
        "tests/test_export_target.py::test_the_main_loop_example_compiles_strictly_and_runs",
    ],
    "drake-ff tune --config examples/planar2.yaml": [
        "tests/test_studies_tune.py::test_planar2_tuned_is_certified_and_confirmed",
        "tests/test_studies_tune.py::test_outputs_load_and_design_accepts_them",
        "tests/test_studies_tune.py::test_save_preset_makes_the_tuned_design_the_robots_default",
    ],
    "drake-ff simulate --out DIR [--plots]": [check_simulate],
    "drake-ff simulate --design design.json": [check_simulate_saved_design],
    "drake-ff simulate --systems leaf": [
        "tests/test_commands.py::test_simulate_leaf_systems_from_the_command_line",
        "tests/test_sim_closed_loop.py::test_leaf_systems_give_the_compiled_paper_run",
    ],
    "drake-ff paper --systems leaf": [
        "tests/test_commands.py::test_paper_command_leaf_systems_give_the_compiled_runs"
    ],
    "drake-ff paper-gains": [check_paper_gains],
    "drake-ff summary": [check_summary],
    "drake-ff --help": [check_help],
    "drake-ff animate --out": [
        "tests/test_studies_animation.py::test_animate_command_writes_page_and_metadata",
        "tests/test_studies_animation.py::test_page_renders_the_robot_in_chromium",
    ],
    "drake-ff simulate --out DIR --plots": [check_simulate],
    "drake-ff diagram --out": [
        "tests/test_commands.py::test_diagram_svg_shows_the_loop"
    ],
    "drake-ff config --print-defaults": [check_config],
    "drake-ff simulate --config examples/csv_trajectory.yaml": [
        "tests/test_commands.py::test_each_kind_runs_from_the_command_line_held_at_its_start"
    ],
    "drake-ff simulate --config my.yaml": [
        "tests/test_commands.py::test_print_defaults_then_simulate_reproduces_the_default_run"
    ],
    "drake-ff linearize": [
        "tests/test_studies_analysis.py::test_linearize_command_output"
    ],
    "drake-ff compare --out": [
        "tests/test_studies_compare.py::test_compare_command_output"
    ],
    "drake-ff compare --out DIR --presets": [
        "tests/test_studies_compare.py::"
        "test_presets_run_each_design_and_set_them_side_by_side"
    ],
    "drake-ff bench": ["tests/test_studies_bench.py::test_bench_json_command"],
    "drake-ff sweep --samples": [
        "tests/test_studies_sweep.py::test_other_seed_or_config_is_refused_unless_forced",
        "tests/test_studies_sweep.py::test_samples_csv_is_plain_csv_for_pandas_and_dictreader",
    ],
    "drake-ff export --config": [
        "tests/test_export.py::test_exported_folder_files_and_header",
        "tests/test_export.py::test_open_loop_driver_reproduces_drake_voltages_exactly",
    ],
    "drake-ff export --scenario realistic": [
        "tests/test_export.py::test_software_in_the_loop_example_agrees_with_drake",
        "tests/test_export.py::test_export_refuses_the_realistic_servo_of_the_010_design",
    ],
    "drake-ff sweep ... --scheduler": [
        "tests/test_studies_sweep.py::test_serial_two_workers_and_dask_give_identical_rows"
    ],
}


#: Sentences of the README's prose about what commands print or write (as they
#: read with the line breaks taken out) -> the checks of each.
PROSE = {
    "Bad input is one line on stderr and exit status 2": [
        "tests/test_bad_inputs.py::test_bad_command_line_option",
    ],
    "`--strict` makes a miss exit 4": [
        "tests/test_sim_verdict.py::test_a_realistic_run_with_more_friction_says_it_missed",
    ],
    "Errors from bad input are one line on stderr and exit status 2": [
        "tests/test_bad_inputs.py::test_bad_command_line_option",
        "tests/test_bad_inputs.py::test_bad_input_in_a_real_process",
    ],
    "`drake-ff design` prints them with the reason for each": [check_design],
    "Then open `results/paper/report.html`: one self-contained page": [
        "tests/test_output_report.py::test_report_is_self_contained",
        "tests/test_output_report.py::test_report_opens_in_chromium",
    ],
    "The test suite opens the exported animation in headless Chromium": [
        "tests/test_studies_animation.py::test_page_renders_the_robot_in_chromium",
    ],
    "the message names the joint, the time and the likely causes, the best "
    "evidenced first": [
        "tests/test_messages.py::test_amplitudes_in_degrees_name_the_trajectory_first",
        "tests/test_messages.py::test_resistance_in_milliohm_names_the_voltage_demand",
    ],
    "`-q` leaves only errors": [
        "tests/test_messages.py::test_limit_warning_says_outside_and_quiet_hides_it"
    ],
    "a plain CSV file, column names first": [
        "tests/test_studies_sweep.py::test_samples_csv_is_plain_csv_for_pandas_and_dictreader"
    ],
    "summarise every row of `samples.csv`": [
        "tests/test_studies_sweep.py::test_fewer_samples_keep_the_summary_of_every_row"
    ],
}


def flat_readme() -> str:
    return re.sub(r"\s+", " ", docs_text().replace("\n  ", " "))


def test_prose_claims_are_in_the_readme_and_checked():
    text = flat_readme()
    for sentence in PROSE:
        assert sentence in text, f"the README no longer says {sentence!r}: update PROSE"


def claim_for(line: str) -> str | None:
    """The CLAIMS key of a README line (the longest prefix), or None."""
    matches = [k for k in CLAIMS if line.startswith(k)]
    return max(matches, key=len) if matches else None


def test_every_readme_command_line_has_a_check():
    lines = readme_command_lines()
    assert len(lines) > 10, f"found only {len(lines)} README command lines"
    missing = [line for line in lines if claim_for(line) is None]
    assert missing == [], (
        f"README lines without a check: {missing}; add each to CLAIMS in "
        "tests/test_readme.py with the test that checks what the line claims"
    )


def test_referenced_tests_exist():
    for key, checks in {**CLAIMS, **PROSE}.items():
        for check in checks:
            if callable(check):
                continue
            path, name = check.split("::")
            source = (ROOT / path).read_text()
            assert re.search(rf"^def {name}\(", source, re.M), f"{key}: no {check}"


LOCAL = sorted(
    {
        c
        for checks in (*CLAIMS.values(), *PROSE.values())
        for c in checks
        if callable(c)
    },
    key=lambda c: c.__name__,
)


@pytest.mark.parametrize("check", LOCAL, ids=[c.__name__ for c in LOCAL])
def test_readme_claim(check, tmp_path, capsys):
    check(tmp_path, capsys)


# --- the README's measured tables are the code's figures ----------------------


def readme_table(header_start: str) -> tuple[list[str], list[list[str]]]:
    """The documentation's Markdown table whose header starts with
    ``header_start`` (the README's, a page's or a measured fragment's)."""
    lines = tables_text().splitlines()
    start = next(k for k, line in enumerate(lines) if line.startswith(header_start))
    rows = []
    for line in lines[start + 2 :]:
        if not line.startswith("|"):
            break
        rows.append([c.strip() for c in line.strip().strip("|").split("|")])
    head = [c.strip() for c in lines[start].strip().strip("|").split("|")]
    return head, rows


def shown(cell: str) -> float:
    """A table cell's number ("2.3e-05", "inf", "1.5e-05 (fails)")."""
    return float(cell.split()[0])


@pytest.fixture(scope="module")
def both_designs():
    """The paper runs and certificates of the robust default and the 0.1.0 design."""
    from drake_ff.config import load_config, replace
    from drake_ff.sim.certificate import certificate_for
    from drake_ff.sim.closed_loop import design_for, nominal_motors, simulate
    from drake_ff.studies import paper

    cfg = load_config()
    motors = nominal_motors(cfg)
    out = {}
    for preset in ("robust", paper.PAPER_PRESET):
        c = replace(cfg, **{"controller.preset": preset})
        design = design_for(c, motors)
        out[preset] = {
            "paper": simulate(c, design=design).summary(),
            "certificate": certificate_for(c, design, motors, linearize=False),
        }
        if preset == "robust":
            # The same gains on the rotors alone (Fig. 2, as in the paper).
            out[preset]["no-load"] = simulate(
                paper.without_arm(c), design=design
            ).summary()
    return out


def test_readme_results_table_is_both_presets_paper_runs(both_designs):
    """'Results' (docs/measured/paper.md): `drake-ff paper`'s report.md
    figures, both designs."""
    head, rows = readme_table("| joint | max abs error, no load [rad]")
    robust, old = both_designs["robust"], both_designs["paper-rotor-only"]
    columns = {
        "max abs error, no load [rad]": robust["no-load"]["max_abs_tracking_error"],
        "max abs error, with load [rad]": robust["paper"]["max_abs_tracking_error"],
        "after t >= 0.1 s [rad]": robust["paper"]["max_abs_tracking_error_after_start"],
        "max abs voltage [V]": robust["paper"]["max_abs_voltage"],
        "max abs current [A]": robust["paper"]["max_abs_current"],
        "0.1.0 design, with load [rad]": old["paper"]["max_abs_tracking_error"],
        "0.1.0 design: max abs current [A]": old["paper"]["max_abs_current"],
    }
    assert set(columns) <= set(head), head
    assert [r[0] for r in rows] == [str(j) for j in range(1, 7)], rows
    for name, values in columns.items():
        k = head.index(name)
        for row, value in zip(rows, values, strict=True):
            # Two significant digits (voltages and currents three).
            assert shown(row[k]) == pytest.approx(value, rel=0.05), (name, row)


def test_readme_certificate_table_is_the_certificates(both_designs):
    """'The robust default and its certificate' (docs/measured/certificate.md):
    certificate_table of both."""
    from drake_ff.output import paper_report

    table = paper_report.certificate_table(
        {p: d["certificate"] for p, d in both_designs.items()}
    )
    head, rows = readme_table("| joint | design | stable on the box |")
    assert head == table["columns"], head
    assert len(rows) == len(table["rows"]) == 12, rows
    for got, want in zip(rows, table["rows"], strict=True):
        assert got[:3] == want[:3], (got, want)
        for cell, value in zip(got[3:-1], want[3:-1], strict=True):
            assert shown(cell) == pytest.approx(value, rel=5e-3), (got, want)
        assert got[-1] == want[-1], (got, want)
    # What the README says of them.
    robust = [r for r in table["rows"] if r[1] == "robust"]
    assert all(r[2] == "yes" and r[3] >= 45 and r[8] >= 0.35 for r in robust)


def test_readme_comparison_rows_of_the_paper_controller(both_designs):
    """'Comparison on the paper scenario' (docs/measured/compare_ideal.md): its
    robust feedforward rows."""
    head, rows = readme_table("| controller | design | max error [rad]")
    k = head.index("max error [rad]")
    got = {r[1]: shown(r[k]) for r in rows if r[0] == "robust_feedforward"}
    for label, preset in (("robust", "robust"), ("0.1.0", "paper-rotor-only")):
        want = max(both_designs[preset]["paper"]["max_abs_tracking_error"])
        assert got[label] == pytest.approx(want, rel=0.05), (label, got, want)


def test_readme_shows_the_report_first():
    """The first picture after the set-up commands is report.html's screenshot."""
    text = README.read_text()
    setup = text.index("make paper")
    first_image = re.search(r"!\[[^\]]*\]\(([^)]+)\)", text[setup:])
    assert first_image and first_image.group(1) == "docs/report.png", first_image
    png = (ROOT / "docs" / "report.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 50_000


@pytest.mark.slow
def test_readme_robustness_and_break_point_tables_are_the_code_s():
    """'Robustness' and 'Where it holds' (docs/measured/robustness.md,
    breakpoints.md): the paper's controller, both designs."""
    from drake_ff.config import load_config, replace
    from drake_ff.sim.factories import design_for
    from drake_ff.studies.robustness import find_breakpoint, run_case, standard_cases

    _, cases = readme_table("| case | robust feedforward: robust |")
    _, points = readme_table("| knob | robust: holds up to |")
    points = {r[0].split()[0]: r for r in points}
    for k, preset in enumerate(("robust", "paper-rotor-only")):
        cfg = replace(load_config(), **{"controller.preset": preset})
        design = design_for(cfg)
        fields = standard_cases()
        for row in cases:
            r = run_case(
                replace(cfg, **fields[row[0]]), "robust_feedforward", design=design
            )
            assert not r.diverged, (preset, row)
            assert shown(row[1 + k]) == pytest.approx(r.max_error, rel=0.05), (
                preset,
                row,
            )
        for study in ("torque_constant_up", "payload"):
            b = find_breakpoint(cfg, study)
            assert shown(points[study][1 + 2 * k]) == pytest.approx(
                b["last_passing"], rel=5e-3
            ), (preset, study, b["last_passing"])
