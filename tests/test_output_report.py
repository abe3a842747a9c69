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
    names = [n for n, *_ in paper.FIGURES]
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
    claim_table, scenarios, joints, design, margins = page.tables
    assert len(claim_table) == 1 + len(claims), "a row per claim"
    for row, claim in zip(claim_table[1:], claims, strict=True):
        assert row[0] == claim["claim"], row[0]
        verdicts = [claim["holds"], (claim.get("realistic") or {}).get("holds")]
        words = [
            "-" if v is None else "holds" if v else "does not hold" for v in verdicts
        ]
        assert row[-1] == " / ".join(words), row
    # One column per scenario the command ran (each has its folder).
    ran = sorted(p.name for p in paper_out.iterdir() if p.is_dir())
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
    # The default preset's poles of joint 1 (models/puma560_design.yaml).
    from drake_ff.robots.puma560.design_defaults import get_preset

    want = paper._poles_text(get_preset().poles(1)[0])
    assert design[1][2] == want, f"joint 1's default poles: {design[1][2]} != {want}"
    assert len(margins) == 7 and all(re.fullmatch(r"[\d.]+", r[1]) for r in margins[1:])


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
    assert len(images) == len(paper.FIGURES), images
    bad = [i["alt"] for i in images if i["width"] <= 0]
    assert bad == [], f"images not decoded: {bad}"
    assert report.png[:8] == b"\x89PNG\r\n\x1a\n" and len(report.png) > 20_000, (
        f"screenshot of {len(report.png)} bytes ({tmp_path}/report.png)"
    )


def test_paper_writes_what_the_readme_says(paper_out):
    """README: 'both scenarios, Figs. 2-6, report.html, report.md, animation.html'."""
    for scenario in ("no-load", "paper"):
        for name in ("results.npz", "summary.json"):
            assert (paper_out / scenario / name).exists(), f"{scenario}/{name}"
    figs = sorted(p.name for p in paper_out.glob("fig*.png"))
    assert [f[:4] for f in figs] == ["fig2", "fig3", "fig4", "fig5", "fig6"], figs
    for name in ("report.html", "report.md", "animation.html", "claims.json"):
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
