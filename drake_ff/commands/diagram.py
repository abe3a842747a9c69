"""drake-ff diagram: draw the closed-loop system diagram (SVG or PNG).

The picture is Drake's own Graphviz description of the built diagram
(``Diagram.GetGraphvizString``), laid out by Graphviz's ``dot`` (Debian:
``apt-get install graphviz``). Without ``dot`` the ``.dot`` source is written
next to the requested file, with the command that renders it.
"""

from __future__ import annotations

import argparse
import logging
import shutil
import subprocess
from pathlib import Path

from drake_ff.commands._common import (
    add_config_option,
    add_scenario_option,
    config_from_args,
)
from drake_ff.errors import ConfigError

log = logging.getLogger(__name__)

FORMATS = (".svg", ".png", ".dot")
#: How deep into sub-diagrams the picture goes by default: 1 shows each
#: drake_ff system (compensator, motors, ...) as one block with its ports.
DEFAULT_DEPTH = 1
#: Seconds ``dot`` may take (the full-depth plant graph takes well under 5).
DOT_TIMEOUT_S = 60

EPILOG = """examples:
  drake-ff diagram --out docs/diagram.svg
  drake-ff diagram --config examples/no_load.yaml --depth 2 --out no_load.png
"""


def register(sub) -> None:
    p = sub.add_parser(
        "diagram",
        help="draw the closed-loop diagram with Graphviz (.svg, .png or .dot)",
        description=__doc__,
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    add_config_option(p)
    add_scenario_option(p)
    p.add_argument(
        "--out",
        required=True,
        metavar="FILE",
        help="output file; its suffix (.svg, .png, .dot) picks the format",
    )
    p.add_argument(
        "--depth",
        type=int,
        default=DEFAULT_DEPTH,
        help=f"levels of sub-diagrams to expand (default {DEFAULT_DEPTH})",
    )
    p.set_defaults(func=run)


def graphviz_source(cfg, depth: int = DEFAULT_DEPTH) -> str:
    """Drake's Graphviz (dot language) text of the configuration's closed loop.

    Args:
        cfg: the configuration (the scenario decides the plant).
        depth: levels of nested diagrams to expand (>= 0).
    """
    from drake_ff.sim.closed_loop import build_closed_loop

    loop = build_closed_loop(cfg)
    return loop.diagram.GetGraphvizString(max_depth=depth)


def render(dot_text: str, fmt: str, dot: str | None = None) -> bytes:
    """Lays out dot text with Graphviz; returns the file's bytes.

    Args:
        dot_text: the graph in the dot language.
        fmt: a Graphviz output format ("svg", "png").
        dot: the ``dot`` executable (default: found on PATH).

    Raises:
        FileNotFoundError: no ``dot``.
        ConfigError: ``dot`` failed.
    """
    dot = dot or shutil.which("dot")
    if dot is None:
        raise FileNotFoundError("dot")
    proc = subprocess.run(
        [dot, f"-T{fmt}"],
        input=dot_text.encode(),
        capture_output=True,
        timeout=DOT_TIMEOUT_S,
    )
    if proc.returncode != 0:
        raise ConfigError(
            f"graphviz 'dot -T{fmt}' failed: {proc.stderr.decode().strip()[:300]}"
        )
    return proc.stdout


def run(args) -> int:
    from drake_ff import files as io

    out = Path(args.out)
    if out.suffix.lower() not in FORMATS:
        raise ConfigError(
            f"--out {args.out!r} has suffix {out.suffix!r}; allowed: "
            f"{', '.join(FORMATS)}"
        )
    if args.depth < 0:
        raise ConfigError(f"--depth = {args.depth}; allowed: a whole number >= 0")
    cfg = config_from_args(args)
    text = graphviz_source(cfg, args.depth)
    if out.suffix.lower() == ".dot":
        io.atomic_write_text(out, text)
        log.info("wrote %s", out)
        return 0
    try:
        data = render(text, out.suffix.lower().lstrip("."))
    except FileNotFoundError:
        source = out.with_suffix(".dot")
        io.atomic_write_text(source, text)
        log.warning(
            "Graphviz's 'dot' is not installed (Debian: apt-get install graphviz); "
            "wrote %s instead. Render it with: dot -T%s %s -o %s",
            source,
            out.suffix.lstrip("."),
            source,
            out,
        )
        return 0
    io.atomic_write_bytes(out, data)
    log.info("wrote %s", out)
    return 0
