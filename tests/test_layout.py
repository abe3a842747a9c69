"""The package's layout: the layers show, and nothing outside robots/ names the robot.

- the subpackages import one way only, in :data:`LAYERS` (function-local
  imports included: no cycle is dodged by a late import);
- no source file outside ``drake_ff/robots/`` names the PUMA560 or hard-codes
  its joint count (the count comes from the model, the defaults from
  ``drake_ff.robots``): no joint1..joint6 literal, fixed 2 x 3 grid,
  ``range(6)`` or 6-tuple of per-joint numbers; the paper's bound is defined
  once (``drake_ff.config.bounds``);
- no module or package is named like a standard-library module;
- every Drake Diagram or LeafSystem class lives in ``drake_ff/systems/`` (or
  in ``export/``, whose C-law systems wrap the compiled code);
- the README's layout section names every subpackage;
- the public API is importable from ``drake_ff``.
"""

from __future__ import annotations

import ast
import itertools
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
    re.compile(r"\bjoint[1-9]\b"),
    re.compile(r"subplots\(\s*2\s*,\s*3\b"),
    re.compile(
        r"[\[(]\s*-?[\d.]+(?:e-?\d+)?(?:\s*,\s*-?[\d.]+(?:e-?\d+)?){5}\s*,?\s*[\])]"
    ),
]

#: The layers, lowest first: a module may import its own layer and the ones
#: below, never one above.
LAYERS = (
    ("errors", "loader", "files"),
    ("robots",),
    ("config",),
    ("design",),
    ("systems",),
    ("sim",),
    ("output",),
    ("export",),
    ("studies",),
    ("commands", "cli", "__main__", "__init__"),
)


def _outside_robots():
    return [p for p in SOURCES if "robots" not in p.relative_to(PACKAGE).parts]


def test_sources_are_found():
    assert len(SOURCES) > 50 and len(_outside_robots()) > 40


#: Marks a line whose 6-tuple is not one value per joint (a percentile list,
#: a quintic's coefficients, ...).
NOT_PER_JOINT = "# not per joint"


def test_nothing_outside_robots_names_the_robot_or_its_joint_count():
    found = []
    for path in _outside_robots():
        for k, line in enumerate(path.read_text().splitlines(), start=1):
            if NOT_PER_JOINT in line:
                continue
            for pattern in ROBOT_NAMES:
                if pattern.search(line):
                    found.append(f"{path.relative_to(ROOT)}:{k}: {line.strip()}")
    assert found == [], "robot names outside drake_ff/robots/:\n" + "\n".join(found)


def test_the_check_would_see_a_robot_name():
    for line in (
        "see robots/puma560/plant.py",
        "for j in range(6):",
        "poles = {'joint3': [-80.0]}",
        "fig, axes = plt.subplots(2, 3, figsize=(12, 6))",
        "GOAL = (0.5, 0.5, 0.3, 0.5, 0.5, 0.5)",
    ):
        assert any(p.search(line) for p in ROBOT_NAMES), line
    assert not any(p.search("Multiplexer([3 * n, 3 * n, n])") for p in ROBOT_NAMES)


def _layer(name: str) -> int:
    for k, group in enumerate(LAYERS):
        if name in group:
            return k
    raise AssertionError(f"drake_ff.{name} is in no layer of LAYERS")


def _imports(path: Path):
    """(line, drake_ff subpackage) of every import in a file, local ones too."""
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module:
            parts = node.module.split(".")
            if parts[0] != "drake_ff":
                continue
            names = [a.name for a in node.names] if len(parts) == 1 else [parts[1]]
            for name in names:
                yield node.lineno, name
        elif isinstance(node, ast.Import):
            for a in node.names:
                parts = a.name.split(".")
                if parts[0] == "drake_ff" and len(parts) > 1:
                    yield node.lineno, parts[1]


def _upward_imports() -> list[str]:
    found = []
    for path in SOURCES:
        parts = path.relative_to(PACKAGE).parts
        src = parts[0] if len(parts) > 1 else path.stem
        for line, dst in _imports(path):
            if dst == src or dst == "__version__":
                continue
            if _layer(dst) > _layer(src):
                found.append(f"{path.relative_to(ROOT)}:{line}: {src} -> {dst}")
    return found


def test_imports_run_one_way_through_the_layers():
    found = _upward_imports()
    assert found == [], "imports against the layers' order:\n" + "\n".join(found)


def test_every_subpackage_is_in_a_layer():
    names = {p.relative_to(PACKAGE).parts[0].removesuffix(".py") for p in SOURCES} - {
        "models"
    }
    placed = set(itertools.chain(*LAYERS))
    assert names <= placed, f"not in LAYERS: {sorted(names - placed)}"


def test_the_paper_bound_is_defined_once():
    pattern = re.compile(r"=\s*(0\.0014|1\.4e-3)\b")
    found = [
        f"{p.relative_to(ROOT)}:{k}"
        for p in SOURCES
        for k, line in enumerate(p.read_text().splitlines(), start=1)
        if pattern.search(line)
    ]
    assert [f.split(":")[0] for f in found] == ["drake_ff/config/bounds.py"], found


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
