"""drake-ff: design, simulate and analyse the paper's robust feedforward compensator.

Each sub-command lives in its own module under ``drake_ff/commands/`` and is
found there at start-up: a module defines ``register(subparsers)``, which adds
its parser and sets ``func`` to a function ``run(args) -> int``.

Errors the user can cause (bad files, options, unstable designs) are printed
as one line on stderr with exit status 2; no traceback.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import pkgutil
import sys

import drake_ff
from drake_ff.errors import DrakeFFError

EXAMPLES = """examples:
  drake-ff paper --out results/paper      reproduce the paper's figures
  drake-ff design --json                  the verified gains of every joint
  drake-ff simulate --out results/run     one run: results.npz + summary.json
  drake-ff <command> --help               help and an example for a command
"""


class ArgumentError(DrakeFFError):
    """A bad command-line option."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        raise ArgumentError(f"{self.prog}: {message}")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="drake-ff",
        description=__doc__.splitlines()[0],
        epilog=EXAMPLES,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument(
        "--version", action="version", version=f"drake-ff {drake_ff.__version__}"
    )
    verbosity = parser.add_mutually_exclusive_group()
    verbosity.add_argument(
        "-q", "--quiet", action="store_true", help="only errors (no warnings)"
    )
    verbosity.add_argument("-v", "--verbose", action="store_true", help="debug logging")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    import drake_ff.commands as commands

    for info in sorted(pkgutil.iter_modules(commands.__path__), key=lambda m: m.name):
        module = importlib.import_module(f"drake_ff.commands.{info.name}")
        if hasattr(module, "register"):
            module.register(sub)
    return parser


class _StderrHandler(logging.StreamHandler):
    """Writes each record to the current ``sys.stderr`` (also once it is replaced)."""

    def __init__(self):
        super().__init__(sys.stderr)

    def emit(self, record):
        # Assigned, not setStream(): that would flush the old stream, which a
        # test's capture may have closed already.
        self.stream = sys.stderr
        super().emit(record)


def configure_logging(level: int) -> None:
    """Shows records of ``level`` and above on stderr, as bare messages.

    ``-q`` is ERROR: only errors, neither drake_ff's warnings nor Drake's own
    messages (e.g. "Meshcat listening ..."), which arrive through the Python
    logger "drake" that pydrake sets to INFO. The level is set on the handler
    and on both loggers on every call, so that several ``main()`` calls in one
    process (the tests) each get the verbosity they ask for.
    """
    root = logging.getLogger()
    handler = next((h for h in root.handlers if isinstance(h, _StderrHandler)), None)
    if handler is None:
        handler = _StderrHandler()
        handler.setFormatter(logging.Formatter("%(message)s"))
        root.addHandler(handler)
    handler.setLevel(level)
    logging.getLogger("drake_ff").setLevel(level)
    logging.getLogger("drake").setLevel(max(level, logging.INFO))


def main(argv=None) -> int:
    """Entry point of the ``drake-ff`` console script; returns the exit status."""
    try:
        parser = build_parser()
        args = parser.parse_args(argv)
    except ArgumentError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except SystemExit as e:  # --help and --version
        return int(e.code or 0)
    level = (
        logging.ERROR if args.quiet else logging.DEBUG if args.verbose else logging.INFO
    )
    configure_logging(level)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        return int(args.func(args) or 0)
    except DrakeFFError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except BrokenPipeError:
        # The reader of our output went away (e.g. `| head`): not an error of ours.
        sys.stderr.close()
        return 0
    except KeyboardInterrupt:
        print("error: interrupted", file=sys.stderr)
        return 130
