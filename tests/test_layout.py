"""The package's layout: the layers show, and nothing outside robots/ names the robot.

- no source file outside ``drake_ff/robots/`` names the PUMA560 or hard-codes
  its joint count (the count comes from the motor set, the defaults from
  ``drake_ff.robots``);
- no module or package is named like a standard-library module;
- every Drake Diagram or LeafSystem class lives in ``drake_ff/systems/`` (or
  in ``export/``, whose C-law systems wrap the compiled code);
- the README's layout section names every subpackage;
- the public API is importable from ``drake_ff``.
"""

from __future__ import annotations

import ast
import re
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "drake_ff"
SOURCES = sorted(PACKAGE.rglob("*.py"))

#: What would name the robot or its joint count outside robots/.
ROBOT_NAMES = [
    re.compile(r"puma\s?560", re.IGNORECASE),
    re.compile(r"\bN_JOINTS\b"),
    re.compile(r"\bN\s*=\s*6\b"),
    re.compile(r"\barange\(6\)|\brange\(6\)"),
    re.compile(r"\bsix joints\b|\ball six\b", re.IGNORECASE),
    re.compile(r"\[0\.5\]\s*\*\s*6|\[1\.0\]\s*\*\s*6"),
]


def _outside_robots():
    return [p for p in SOURCES if "robots" not in p.relative_to(PACKAGE).parts]


def test_sources_are_found():
    assert len(SOURCES) > 50 and len(_outside_robots()) > 40


def test_nothing_outside_robots_names_the_robot_or_its_joint_count():
    found = []
    for path in _outside_robots():
        for k, line in enumerate(path.read_text().splitlines(), start=1):
            for pattern in ROBOT_NAMES:
                if pattern.search(line):
                    found.append(f"{path.relative_to(ROOT)}:{k}: {line.strip()}")
    assert found == [], "robot names outside drake_ff/robots/:\n" + "\n".join(found)


def test_the_check_would_see_a_robot_name():
    assert any(p.search("see robots/puma560/plant.py") for p in ROBOT_NAMES)
    assert any(p.search("for j in range(6):") for p in ROBOT_NAMES)


def test_no_module_is_named_like_the_standard_library():
    names = {p.stem for p in SOURCES} | {
        p.name for p in PACKAGE.rglob("*") if p.is_dir() and p.name != "__pycache__"
    }
    clash = sorted(names & set(sys.stdlib_module_names))
    assert clash == [], f"modules shadowing the standard library: {clash}"


def _system_classes(path: Path) -> list[str]:
    tree = ast.parse(path.read_text())
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ClassDef):
            bases = {ast.unparse(b) for b in node.bases}
            if bases & {"Diagram", "LeafSystem"} or any(
                b.startswith("LeafSystem_") for b in bases
            ):
                out.append(node.name)
    return out


def test_every_drake_system_lives_in_systems():
    stray = {}
    for path in SOURCES:
        parts = path.relative_to(PACKAGE).parts
        if parts[0] in ("systems", "export"):
            continue
        classes = _system_classes(path)
        if classes:
            stray[str(path.relative_to(ROOT))] = classes
    assert stray == {}, f"Drake systems outside drake_ff/systems/: {stray}"


def test_readme_layout_names_every_subpackage():
    text = (ROOT / "README.md").read_text()
    layout = text[text.index("## Layout") :].split("\n## ", 1)[0]
    subpackages = sorted(
        p.parent.relative_to(PACKAGE).as_posix()
        for p in PACKAGE.rglob("__init__.py")
        if p.parent != PACKAGE
    )
    missing = [s for s in subpackages if f"`{s}/`" not in layout]
    assert missing == [], f"README's layout does not name: {missing}"


@pytest.mark.parametrize(
    "name",
    ["load_config", "replace", "simulate", "Waypoints", "LoopSpec", "design_for"],
)
def test_public_api_is_importable_from_the_package(name):
    import drake_ff

    assert getattr(drake_ff, name) is not None
    assert name in drake_ff.__all__
