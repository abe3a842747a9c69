"""drake-ff config: print the default configuration, or check a file.

``--print-defaults`` writes the full default YAML with a comment on every
field, and every other kind of each tagged section (``trajectory: !Kind``,
``controller: !Kind``) commented out with its fields. The comments are read
from the source of the specification's dataclasses (the ``# ...`` lines
above each field in drake_ff/config/spec.py and sweep.py), so the file and
the code cannot drift apart. ``--check FILE`` loads and validates a file and
lists the values it changes from the defaults.
"""

from __future__ import annotations

import argparse
import ast
import dataclasses
import functools
import inspect
import sys
import textwrap

import yaml

EPILOG = """examples:
  drake-ff config --print-defaults > my.yaml     edit, then:
  drake-ff config --check my.yaml
  drake-ff simulate --config my.yaml --out results/mine
"""

HEADER = """\
# drake_ff configuration: the defaults (the paper's scenario, Figs. 3-6).
# Units are SI (rad, s, V, A, N m). A file of your own may hold any subset of
# these keys; the rest keep their defaults. Unknown keys are an error.
# Tagged sections pick a kind: `trajectory: !Waypoints {{...}}`, or the same
# as `trajectory: {{kind: Waypoints, ...}}`; an untagged mapping keeps the
# default kind. Relative file paths (robot.model_file, robot.motor_file, a
# CsvFile's path) are relative to the folder of the file that names them,
# not to the working directory. Files in the 0.1.0 layout (scenario:,
# design:, robustness:) still load.
# Written by `drake-ff config --print-defaults` (drake_ff {version}).
"""


def register(sub) -> None:
    p = sub.add_parser(
        "config",
        help="print the default configuration (commented YAML) or check a file",
        description=__doc__,
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    what = p.add_mutually_exclusive_group(required=True)
    what.add_argument(
        "--print-defaults",
        action="store_true",
        help="print the full default YAML, a comment on every field",
    )
    what.add_argument(
        "--check", metavar="FILE", help="validate FILE and list what it changes"
    )
    p.set_defaults(func=run)


@functools.cache
def field_comments(cls) -> dict[str, str]:
    """The comment on each field of a dataclass, read from its source.

    A field's comment is the block of ``#`` lines directly above it, or a
    trailing ``# ...`` on the field's own line.

    Returns:
        ``{field name: comment text}`` (lines joined by newlines, without
        the ``#``); fields without a comment are absent.
    """
    out = {}
    for base in reversed(cls.__mro__[1:]):
        if dataclasses.is_dataclass(base):
            out.update(field_comments(base))
    lines, _ = inspect.getsourcelines(cls)
    tree = ast.parse(textwrap.dedent("".join(lines)))
    (node,) = [n for n in tree.body if isinstance(n, ast.ClassDef)]
    src = textwrap.dedent("".join(lines)).splitlines()
    for stmt in node.body:
        if not (isinstance(stmt, ast.AnnAssign) and isinstance(stmt.target, ast.Name)):
            continue
        row = stmt.lineno - 1
        block = []
        k = row - 1
        while k >= 0 and src[k].strip().startswith("#"):
            block.insert(0, src[k].strip()[1:].strip())
            k -= 1
        trailing = src[row].split("#", 1)[1].strip() if "#" in src[row] else ""
        text = "\n".join(block) or trailing
        if text:
            out[stmt.target.id] = text
    return out


def _scalar(value) -> str:
    """A value in YAML flow style, on one line."""
    text = yaml.safe_dump(value, default_flow_style=True, width=10_000)
    return text.removesuffix("\n").removesuffix("\n...").strip()


def _comment(text: str, indent: str) -> list[str]:
    return [f"{indent}# {line}".rstrip() for line in text.splitlines()]


def _kind_doc(cls) -> str:
    return (inspect.getdoc(cls) or "").splitlines()[0]


def _emit(obj, indent: str = "") -> list[str]:
    """YAML lines for a dataclass instance, each field preceded by its comment.

    A tagged-union field is written with its kind's tag, followed by every
    other kind (commented out) with its fields and their comments.
    """
    from drake_ff.loader import to_dict, variant_choices

    comments = field_comments(type(obj))
    out = []
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name)
        nested = dataclasses.is_dataclass(value)
        kinds = variant_choices(type(obj), f.name)
        text = comments.get(f.name)
        if text is None and nested:
            # A section's meaning is its class docstring's first line.
            text = _kind_doc(type(value))
        if text is None:
            raise RuntimeError(
                f"{type(obj).__name__}.{f.name} has no comment in the source; "
                "every configuration field needs one (see drake_ff/config/)"
            )
        if out and (nested or indent == ""):
            out.append("")
        out += _comment(text, indent)
        tag = f" !{type(value).__name__}" if kinds else ""
        if kinds:
            out += _comment(f"{type(value).__name__}: {_kind_doc(type(value))}", indent)
        if nested and dataclasses.fields(value):
            out.append(f"{indent}{f.name}:{tag}")
            out += _emit(value, indent + "  ")
        elif nested:
            out.append(f"{indent}{f.name}:{tag} {{}}")
        else:
            out.append(f"{indent}{f.name}: {_scalar(to_dict(value))}")
        out += _alternatives(f.name, value, kinds, indent)
    return out


def _alternatives(name: str, value, kinds, indent: str) -> list[str]:
    """The other kinds of a tagged field, commented out, fields documented."""
    from drake_ff.config import Piecewise

    others = [k for k in kinds if k is not type(value)]
    if not others:
        return []
    out = [
        "",
        f"{indent}# Other kinds of {name} (replace the block above by one):",
    ]
    for cls in others:
        if cls is Piecewise:
            out += _comment(
                f"!Piecewise: {_kind_doc(cls)}; build it in Python: "
                f"dataclasses.replace(cfg, {name}=Piecewise(polynomial=pp)).",
                indent,
            )
            continue
        block = [f"{cls.__name__}: {_kind_doc(cls)}", f"{name}: !{cls.__name__}"]
        block += [line.removeprefix(indent) for line in _emit(cls(), indent + "  ")]
        out += _comment("\n".join(line for line in block if line.strip()), indent)
    return out


def defaults_yaml() -> str:
    """The full default configuration as commented YAML text."""
    import drake_ff
    from drake_ff.config import LoopSpec

    body = "\n".join(_emit(LoopSpec()))
    return HEADER.format(version=drake_ff.__version__) + "\n" + body + "\n"


def _differences(data, defaults, prefix: str = "") -> list[tuple[str, object, object]]:
    """(dotted key, default, value) for every leaf where ``data`` differs."""
    out = []
    for key, value in data.items():
        path = f"{prefix}{key}"
        base = defaults.get(key)
        if isinstance(value, dict) and isinstance(base, dict):
            out += _differences(value, base, f"{path}.")
        elif value != base:
            out.append((path, base, value))
    return out


def run(args) -> int:
    if args.print_defaults:
        sys.stdout.write(defaults_yaml())
        return 0
    from drake_ff.config import LoopSpec, config_to_data, load_config
    from drake_ff.config.legacy import layout_note
    from drake_ff.loader import read_yaml

    cfg = load_config(args.check)
    changes = _differences(config_to_data(cfg), config_to_data(LoopSpec()))
    print(f"{args.check}: valid")
    note = layout_note(read_yaml(args.check), "  it")
    if note:
        print(note)
    if not changes:
        print("  (same as the defaults)")
    for key, base, value in changes:
        print(f"  {key}: {_scalar(value)}  (default {_scalar(base)})")
    return 0
