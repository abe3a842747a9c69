"""The manual's measured figures come from docs/measure.py, never from a hand.

Every page (docs/*.md) includes its measured tables from docs/measured/NAME.md,
which docs/measure.py writes with a stamp line (version, commit, pydrake,
Python, machine, date, run time, command). Here: every included fragment
exists, is stamped and is written by a job of the script; no fragment is left
unused; and no hand-written page has a table row with a measured-looking
number or a commit hash in its text. (The numbers of the main fragments
against fresh runs: tests/test_readme.py.)
"""

from __future__ import annotations

import importlib.util
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
PAGES = sorted(DOCS.glob("*.md"))
INCLUDE = re.compile(r"^```\{include\}\s+measured/(\S+)\.md\s*$", re.M)
#: The stamp docs/measure.py writes as a fragment's first line.
STAMP = re.compile(
    r"^\*Measured with drake_ff \S+ \((git [0-9a-f]{4,}[^)]*|git unknown)\), "
    r"pydrake \S+, Python \d+\.\d+\.\d+ on .+ \(\d+ cores, [^)]+\), "
    r"\d{4}-\d\d-\d\d, in \d+ s: `python docs/measure\.py --only (\w+)`; .+\.\*$"
)
#: A number as a measurement prints it: a decimal fraction or a power of ten
#: ("2.3e-05", "41.2", "1e-3"), not an integer count or a name ("C99").
MEASURED_NUMBER = re.compile(r"(?<![\w.])[-+]?(\d+\.\d+|\d+(\.\d+)?e[-+]?\d+)(?![\w.])")
#: A commit hash (7-40 hex digits with at least one digit and one letter).
COMMIT = re.compile(r"\b(?=[0-9a-f]*[0-9])(?=[0-9a-f]*[a-f])[0-9a-f]{7,40}\b")


def measure_module():
    spec = importlib.util.spec_from_file_location("measure", DOCS / "measure.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def included() -> dict[str, list[str]]:
    """{fragment name: the pages that include it}."""
    out: dict[str, list[str]] = {}
    for page in PAGES:
        for name in INCLUDE.findall(page.read_text()):
            out.setdefault(name, []).append(page.name)
    return out


def test_the_pages_include_measured_tables():
    names = included()
    assert len(names) >= 10, names
    for page in ("results.md", "servo.md", "performance.md", "usage.md"):
        assert any(page in pages for pages in names.values()), page


@pytest.mark.parametrize("name", sorted(included()))
def test_an_included_fragment_exists_and_starts_with_its_stamp(name):
    path = DOCS / "measured" / f"{name}.md"
    assert path.is_file(), f"{path}: run `python docs/measure.py --only {name}`"
    lines = path.read_text().splitlines()
    m = STAMP.match(lines[0])
    assert m, f"{path}: first line is not the stamp: {lines[0]!r}"
    assert m.group(2) == name, f"{path}: stamped for --only {m.group(2)}"
    assert lines[1] == "" and any(line.startswith("|") for line in lines[2:]), path


def test_every_fragment_is_written_by_a_job_and_included_by_a_page():
    measure = measure_module()
    names = included()
    assert set(names) <= set(measure.FRAGMENTS), set(names) - set(measure.FRAGMENTS)
    on_disk = {p.stem for p in (DOCS / "measured").glob("*.md")}
    assert on_disk == set(measure.FRAGMENTS), on_disk ^ set(measure.FRAGMENTS)
    assert set(names) == on_disk, f"fragments no page includes: {on_disk - set(names)}"


def test_the_stamp_is_what_the_script_writes(tmp_path, monkeypatch):
    measure = measure_module()
    monkeypatch.setattr(measure, "OUT", tmp_path)
    path = measure.write_fragment("paper", 12.3, "a test", "| a |\n|---|\n| 1 |")
    text = path.read_text().splitlines()
    m = STAMP.match(text[0])
    assert m and m.group(2) == "paper", text[0]
    assert text[2:] == ["| a |", "|---|", "| 1 |"]
    assert not list(tmp_path.glob(".*.tmp")), "the write is atomic"


def test_measure_refuses_an_unknown_name():
    measure = measure_module()
    with pytest.raises(SystemExit) as e:
        measure.main(["--only", "no_such_table"])
    assert e.value.code == 2


def hand_written_table_rows(page: Path):
    inside = False
    for k, line in enumerate(page.read_text().splitlines(), 1):
        if line.startswith("```"):
            inside = not inside
            continue
        if not inside and line.startswith("|"):
            yield k, line


@pytest.mark.parametrize("page", PAGES, ids=[p.name for p in PAGES])
def test_no_hand_written_table_has_a_measured_number(page):
    bad = []
    for k, line in hand_written_table_rows(page):
        # Code spans name things (`-std=c99`, `schema_version 1`), not figures.
        cells = re.sub(r"`[^`]*`", "", line)
        if MEASURED_NUMBER.search(cells):
            bad.append(f"{page.name}:{k}: {line[:100]}")
    assert bad == [], (
        "measured-looking numbers in hand-written tables (write them with "
        f"docs/measure.py into docs/measured/ and include the fragment): {bad}"
    )


@pytest.mark.parametrize("page", PAGES, ids=[p.name for p in PAGES])
def test_no_page_tells_history(page):
    text = page.read_text()
    assert not COMMIT.findall(text), f"{page.name}: {COMMIT.findall(text)}"
    for phrase in ("previous default", "until 61ee803", "this session"):
        assert phrase not in text, f"{page.name}: {phrase!r}"


def test_the_number_check_sees_a_typed_table():
    assert MEASURED_NUMBER.search("| 1 | 2.3e-05 | 41.2 |")
    assert MEASURED_NUMBER.search("| joint1 | 1e-3 |")
    assert not MEASURED_NUMBER.search("| `drake_ff_controller.h` / `.c` | C99 |")
    assert not MEASURED_NUMBER.search("| 1 | joint 2 | 0.1.0 |")
