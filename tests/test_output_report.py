"""report.html: one self-contained page with the paper's results.

The page is written by ``drake-ff paper`` (here on a short run), then checked
as a file (no network, figures embedded, a column per scenario, the claims)
and in headless Chromium (no JavaScript error, every image decoded, a
screenshot).
"""

from __future__ import annotations

import base64
import contextlib
import html
import html.parser
import io
import json
import re

import pytest

from drake_ff.cli import main
from drake_ff.output import paper_report
from drake_ff.studies import paper

#: Simulated time [s]: enough for the figures to have content.
DURATION = 0.5
#: Lists every image of the page with its decoded width [px].
IMAGES_PROBE = """Array.from(document.images).map(
  i => ({alt: i.alt, complete: i.complete, width: i.naturalWidth}))"""


class Page(html.parser.HTMLParser):
    """The tags, attributes and table cells of a page."""

    def __init__(self, text: str):
        super().__init__()
        self.tags, self.tables, self._cell = [], [], None
        self.feed(text)

    def handle_starttag(self, tag, attrs):
        self.tags.append((tag, dict(attrs)))
        if tag == "table":
            self.tables.append([])
        elif tag == "tr":
            self.tables[-1].append([])
        elif tag in ("td", "th"):
            self._cell = []

    def handle_endtag(self, tag):
        if tag in ("td", "th") and self._cell is not None:
            self.tables[-1][-1].append("".join(self._cell).strip())
            self._cell = None

    def handle_data(self, data):
        if self._cell is not None:
            self._cell.append(data)


@pytest.fixture(scope="module")
def paper_out(tmp_path_factory):
    out = tmp_path_factory.mktemp("paper")
    cfg = out / "short.yaml"
    cfg.write_text(f"simulation:\n  duration: {DURATION}\n")
    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        assert main(["paper", "--config", str(cfg), "--out", str(out / "run")]) == 0
    (out / "run" / "stderr.txt").write_text(err.getvalue())
    return out / "run"


def test_report_is_self_contained(paper_out):
    text = (paper_out / "report.html").read_text()
    page = Page(text)
    for tag, attrs in page.tags:
        for key in ("src", "href"):
            value = attrs.get(key)
            if value is None:
                continue
            assert "://" not in value and not value.startswith("//"), (
                f"<{tag} {key}={value[:60]!r}> reaches out of the page"
            )
        assert tag not in ("script", "iframe", "link"), f"<{tag}> in the report"
    images = [a["src"] for t, a in page.tags if t == "img"]
    names = [n for n, *_ in paper_report.FIGURES] + list(paper_report.COMPARED_FIGURES)
    assert len(images) == len(names), f"{len(images)} images, {len(names)} figures"
    for src, name in zip(images, names, strict=True):
        assert src.startswith("data:image/png;base64,"), src[:40]
        png = base64.b64decode(src.split(",", 1)[1])
        assert png == (paper_out / name).read_bytes(), f"{name} is not the file's PNG"
    links = [a["href"] for t, a in page.tags if t == "a"]
    assert links == ["animation.html"], links
    assert (paper_out / "animation.html").stat().st_size > 1_000_000


def test_report_holds_the_claims_scenarios_design_and_margins(paper_out):
    page = Page((paper_out / "report.html").read_text())
    claims = json.loads((paper_out / "claims.json").read_text())
    claim_table, scenarios, joints, _, design, compared, margins = page.tables
    assert len(claim_table) == 1 + len(claims), "a row per claim"
    for row, claim in zip(claim_table[1:], claims, strict=True):
        assert row[0] == claim["claim"], row[0]
        other = claim.get("compared") or {}
        verdicts = [
            claim["holds"],
            (claim.get("realistic") or {}).get("holds"),
            other.get("holds"),
            (other.get("realistic") or {}).get("holds"),
        ]
        words = [
            "-" if v is None else "holds" if v else "does not hold" for v in verdicts
        ]
        assert row[-1] == " / ".join(words), row
    # One column per scenario the command ran (each has its folder, the
    # compared preset's below its name).
    ran = sorted(
        str(p.parent.relative_to(paper_out)) for p in paper_out.rglob("summary.json")
    )
    assert sorted(scenarios[0][1:]) == ran and "paper" in ran, (scenarios[0], ran)
    column = scenarios[0].index("paper")
    rows = {r[0]: r for r in scenarios[1:]}
    summary = json.loads((paper_out / "paper" / "summary.json").read_text())
    worst = max(summary["max_abs_tracking_error"])
    shown = float(rows["max |theta - theta_d| [rad], worst joint"][column])
    assert shown == pytest.approx(worst, rel=5e-3), (shown, worst)
    assert joints[0][column] == "paper: max |theta - theta_d| [rad]", joints[0]
    for j, row in enumerate(joints[1:]):
        expected = summary["max_abs_tracking_error"][j]
        assert float(row[column]) == pytest.approx(expected, rel=5e-3), row
    assert [r[0] for r in design[1:]] == [f"joint{j}" for j in range(1, 7)]
    # The default preset's poles of joint 1 (models/puma560/design.yaml).
    from drake_ff.robots import get_robot

    get_preset = get_robot().presets.get

    want = paper_report._poles_text(get_preset().poles(1)[0])
    assert design[1][2] == want, f"joint 1's default poles: {design[1][2]} != {want}"
    old = paper_report._poles_text(get_preset(paper.PAPER_PRESET).poles(1)[0])
    assert compared[1][2] == old, f"the 0.1.0 poles: {compared[1][2]} != {old}"
    assert len(margins) == 7 and all(re.fullmatch(r"[\d.]+", r[1]) for r in margins[1:])


def test_report_sets_the_010_design_beside_the_default(paper_out):
    """Both presets side by side: each column is its own run's figure."""
    from drake_ff.config import load_config, replace
    from drake_ff.sim.closed_loop import simulate
    from drake_ff.studies.robustness import PAPER_BOUND

    other = paper.PAPER_PRESET
    page = Page((paper_out / "report.html").read_text())
    claim_table, scenarios, joints, certificate = page.tables[:4]
    head = claim_table[0]
    ideal = head.index(f"measured ({other}, ideal)")
    real = head.index(f"measured ({other}, realistic servo)")
    for kind, column in (("paper", ideal), ("realistic", real)):
        s = json.loads((paper_out / other / kind / "summary.json").read_text())
        assert s["design"]["choice"]["preset"] == other, s["design"]["choice"]
        for row, key in zip(
            claim_table[1:],
            ("max_abs_tracking_error", None, "max_abs_voltage", "max_abs_current"),
            strict=True,
        ):
            if key is None:  # the no-load claim: not run on the servo
                continue
            assert float(row[column]) == pytest.approx(max(s[key]), rel=5e-3), row
        err = max(s["max_abs_tracking_error"])
        verdict = claim_table[1][-1].split(" / ")[2 if kind == "paper" else 3]
        assert verdict == ("holds" if err <= PAPER_BOUND else "does not hold")
    # The compared column is the 0.1.0 design's run, computed here again.
    cfg = replace(
        load_config(),
        **{"simulation.duration": DURATION, "controller.preset": other},
    )
    direct = simulate(cfg).summary()["max_abs_tracking_error"]
    column = joints[0].index(f"{other}/paper: max |theta - theta_d| [rad]")
    for j, row in enumerate(joints[1:]):
        assert float(row[column]) == pytest.approx(direct[j], rel=5e-3), row
    # The certificates side by side: the table is certificates.json's worst
    # cases; the robust default is stable on the whole box with PM >= 45 deg
    # (this 0.5 s run's design inertia is the mean over 0.5 s, not 2 s: its
    # joint 1 delay margin is 0.96 ms), the 0.1.0 design is not.
    certs = json.loads((paper_out / "certificates.json").read_text())
    assert list(certs) == ["robust", other], list(certs)
    assert not certs[other]["ok"]
    cols = certificate[0]
    pm = cols.index("PM [deg]")
    rows = {(r[0], r[1]): r for r in certificate[1:]}
    assert len(rows) == 2 * 6, rows
    for label, c in certs.items():
        for j in c["joints"]:
            row = rows[(j["name"], label)]
            worst = j["continuous"]["worst"]["phase_margin_deg"]["value"]
            assert float(row[pm]) == pytest.approx(worst, rel=5e-3), row
            stable = "yes" if j["continuous"]["stable_everywhere"] else "no"
            assert row[cols.index("stable on the box")] == stable, row
            if label == "robust":
                assert worst >= 45.0 and stable == "yes", row
    assert rows[("joint1", other)][cols.index("stable on the box")] == "no"


def test_report_opens_in_chromium(paper_out, browser, tmp_path):
    report = browser.open(
        paper_out / "report.html",
        tmp_path,
        probe=IMAGES_PROBE,
        ready=lambda images: bool(images) and all(i["complete"] for i in images),
        window=(1100, 900),
    )
    (tmp_path / "report.png").write_bytes(report.png)
    assert report.errors == [], f"JavaScript errors: {report.errors}"
    images = report.value
    assert len(images) == len(paper_report.FIGURES) + len(
        paper_report.COMPARED_FIGURES
    ), images
    bad = [i["alt"] for i in images if i["width"] <= 0]
    assert bad == [], f"images not decoded: {bad}"
    assert report.png[:8] == b"\x89PNG\r\n\x1a\n" and len(report.png) > 20_000, (
        f"screenshot of {len(report.png)} bytes ({tmp_path}/report.png)"
    )


def test_paper_writes_what_the_readme_says(paper_out):
    """README: 'both scenarios, Figs. 2-6, the 0.1.0 design beside the default,
    report.html, report.md, animation.html', 'certificates.json'."""
    for scenario in ("no-load", "paper", "paper-rotor-only/no-load"):
        for name in ("results.npz", "summary.json"):
            assert (paper_out / scenario / name).exists(), f"{scenario}/{name}"
    figs = sorted(p.name for p in paper_out.glob("fig*.png"))
    assert [f[:4] for f in figs] == ["fig2", "fig3", "fig4", "fig5", "fig6"], figs
    names = ("report.html", "report.md", "animation.html", "claims.json")
    for name in (*names, "certificates.json", *paper_report.COMPARED_FIGURES):
        assert (paper_out / name).stat().st_size > 500, name


def test_headline_counts_the_claims_that_hold(paper_out):
    text = html.unescape((paper_out / "report.html").read_text())
    claims = json.loads((paper_out / "claims.json").read_text())
    held = sum(c["holds"] for c in claims)
    assert f"{held} of the {len(claims)} claims below hold on the ideal loop" in text
    real = [c["realistic"]["holds"] for c in claims if c.get("realistic")]
    real = [h for h in real if h is not None]
    if real:
        assert f"{sum(real)} of the {len(real)} claims it can be checked" in text


def test_paper_says_where_the_report_is_and_nothing_about_meshcat(paper_out):
    err = (paper_out / "stderr.txt").read_text()
    assert "Meshcat listening" not in err, "the recording server is not for the user"
    last = err.strip().splitlines()[-1]
    assert last.endswith(f"open {paper_out / 'report.html'}"), last


def test_compared_preset_is_the_other_named_design():
    from drake_ff.config import load_config, replace

    cfg = load_config()
    assert paper.compared_preset(cfg) == paper.PAPER_PRESET
    old = replace(cfg, **{"controller.preset": paper.PAPER_PRESET})
    assert paper.compared_preset(old) == "robust"
    own = replace(cfg, **{"controller.outer_poles": [[-100] * 4] * 6})
    assert paper.compared_preset(own) is None, "own poles: no preset to set beside"
    pd = replace(cfg, controller={"kind": "PD"})
    assert paper.compared_preset(pd) is None


def test_a_refused_compared_design_is_named_not_run(tmp_path):
    """p = 2: the 0.1.0 poles are unstable on the arm; the report says so."""
    from drake_ff.config import load_config, replace
    from drake_ff.sim.closed_loop import nominal_motors

    cfg = replace(load_config(), **{"controller.p": 2})
    configs = {
        s: paper.without_arm(cfg) if s == "no-load" else cfg for s in paper.SCENARIOS
    }
    results = {}
    got = paper._run_compared(
        paper.PAPER_PRESET,
        configs,
        {s: [] for s in configs},
        nominal_motors(cfg),
        tmp_path,
        results,
        realistic=True,
    )
    assert results == {} and not any(tmp_path.iterdir()), "nothing run or written"
    assert got["preset"] == paper.PAPER_PRESET
    assert "joint1 is unstable on the arm (eigenvalue" in got["refused"], got
    checked = [{"claim": "x", "measured": 1e-5, "holds": True}]
    text = paper_report._compared_text(checked, got)
    assert "not run beside it (refused by the arm check)" in text, text


def test_both_scenarios_run_one_design_per_preset(paper_out):
    """Figs. 2 and 4 from the same gains (as in the paper), for each preset;
    the paper's own choice, the design on the rotor alone, shows Fig. 2's
    pure start transient, and the report says which design ran."""
    other = paper.PAPER_PRESET
    for prefix in ("", f"{other}/"):
        designs = [
            json.loads((paper_out / f"{prefix}{s}" / "summary.json").read_text())[
                "design"
            ]
            for s in paper.SCENARIOS
        ]
        assert designs[0] == designs[1], prefix
    rotor = json.loads((paper_out / other / "no-load" / "summary.json").read_text())
    assert max(rotor["max_abs_tracking_error_after_start"]) < 1e-6
    claims = json.loads((paper_out / "claims.json").read_text())
    assert claims[1]["compared"]["holds"] is True
    report = (paper_out / "report.md").read_text()
    assert "one design for both columns, no load and with load" in report
    assert "designed on the rotor plus the arm's mean inertia" in report


def test_the_fig2_reason_names_what_the_robot_offers():
    """The reason's remedy is the robot's own rotor-only preset where it has
    one (the PUMA's paper-rotor-only), else the inertia rule to set."""
    from pathlib import Path

    from drake_ff.config import load_config, replace
    from drake_ff.sim.closed_loop import design_for, nominal_motors
    from drake_ff.studies.claims import no_load_mismatch

    root = Path(__file__).resolve().parents[1]
    for cfg, remedy in (
        (load_config(), "preset paper-rotor-only"),
        (load_config(root / "examples" / "iiwa14.yaml"), "controller.inertia: rotor"),
    ):
        motors = nominal_motors(cfg)
        why = no_load_mismatch(design_for(cfg, motors), motors)
        assert remedy in why and "against the rotor's" in why, why
    rotor = replace(load_config(), **{"controller.preset": paper.PAPER_PRESET})
    motors = nominal_motors(rotor)
    assert no_load_mismatch(design_for(rotor, motors), motors) is None
