"""drake-ff config: print the default configuration, or check a file.

``--print-defaults`` writes the full default YAML with a comment on every
field. The comments are read from the source of the configuration
dataclasses (the ``# ...`` lines above each field in drake_ff/config/__init__.py,
robustness.py and sweep.py beside it), so the file and the code cannot
drift apart. ``--check FILE`` loads and validates a file and lists the
values it changes from the defaults.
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
    lines, _ = inspect.getsourcelines(cls)
    tree = ast.parse(textwrap.dedent("".join(lines)))
    (node,) = [n for n in tree.body if isinstance(n, ast.ClassDef)]
    src = textwrap.dedent("".join(lines)).splitlines()
    out = {}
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


def _emit(obj, indent: str = "") -> list[str]:
    """YAML lines for a dataclass instance, each field preceded by its comment."""
    from drake_ff.config.loader import to_dict

    comments = field_comments(type(obj))
    out = []
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name)
        nested = dataclasses.is_dataclass(value)
        text = comments.get(f.name)
        if text is None and nested:
            # A section's meaning is its class docstring's first line.
            text = (inspect.getdoc(type(value)) or "").splitlines()[0]
        if text is None:
            raise RuntimeError(
                f"{type(obj).__name__}.{f.name} has no comment in the source; "
                "every configuration field needs one (see drake_ff/config/)"
            )
        if out and (nested or indent == ""):
            out.append("")
        out += _comment(text, indent)
        if nested and dataclasses.fields(value):
            out.append(f"{indent}{f.name}:")
            out += _emit(value, indent + "  ")
        elif nested:
            out.append(f"{indent}{f.name}: {{}}")
        else:
            out.append(f"{indent}{f.name}: {_scalar(to_dict(value))}")
    return out


def defaults_yaml() -> str:
    """The full default configuration as commented YAML text."""
    import drake_ff
    from drake_ff.config import Config

    body = "\n".join(_emit(Config()))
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
    from drake_ff.config import Config, config_to_data, load_config

    cfg = load_config(args.check)
    changes = _differences(config_to_data(cfg), config_to_data(Config()))
    print(f"{args.check}: valid")
    if not changes:
        print("  (same as the defaults)")
    for key, base, value in changes:
        print(f"  {key}: {_scalar(value)}  (default {_scalar(base)})")
    return 0
