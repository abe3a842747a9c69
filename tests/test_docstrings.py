"""Docstrings say what and why, not what one run measured or what changed when.

Every module, class and function docstring of ``drake_ff`` (and every comment
of ``drake_ff/config/spec.py``, whose field comments ``drake-ff config
--print-defaults`` prints to users) is checked for content that goes stale at
the next change:

- history: commit hashes, issue and pull-request numbers, dates, "until
  <commit>", "previously", "no longer", "the previous default";
- measurement logs: measured timings ("36 ms per run", "5.5x real time",
  "best of 15", "under load"), results of particular runs ("worst 1.2e-3
  rad", "drew 3.9 A", "at seed 0", "over five seeds"), "measured (...)".

Specification values, targets, defaults and units ("the paper's bound 0.0014
rad", "1 kHz", "a 1 ms sample period", "seed 0 by default") are not caught:
they belong in a docstring. Measured figures go to the manual's measurement
pages or to ``drake-ff bench``'s output; history goes to the commit log.
"""

from __future__ import annotations

import ast
import io
import re
import tokenize
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "drake_ff"
SOURCES = sorted(PACKAGE.rglob("*.py"))

#: Files whose comments are checked too (besides every file's docstrings):
#: the specification's field comments are printed by ``config --print-defaults``.
COMMENTED = {"drake_ff/config/spec.py"}

#: Not checked yet: another change is rewriting these files' documentation.
#: Remove a file from this list once its docstrings pass; the list only shrinks.
NOT_YET: set[str] = set()

_TIME = r"(?:ms|µs|us|ns|s|sec|seconds?|min|minutes?|h|hours?)"
_NUM = r"\d+(?:\.\d+)?(?:e-?\d+)?"
_FEW = r"(?:\d+|two|three|four|five|six|seven|eight|nine|ten|twenty|fifty|hundred)"

#: (what it is, pattern); a pattern ignores case where it says ``re.I``.
PATTERNS: list[tuple[str, re.Pattern[str]]] = [
    # -- history ------------------------------------------------------------
    (
        "commit hash",
        # 7 to 40 lower-case hex digits with both a letter and a digit (not an
        # exponent like 1e10000), the way git abbreviates a commit.
        re.compile(
            r"(?<![\w.-])(?=[0-9a-f]*[a-f])(?=[0-9a-f]*\d)(?![0-9]+e[0-9]+\b)"
            r"[0-9a-f]{7,40}(?![\w-])"
        ),
    ),
    ("issue number", re.compile(r"(?<![\w&#])#\d+\b")),
    (
        "issue number",
        re.compile(r"\b(?:issues?|pr|pull request|ticket|bug|gh-)\s*#?\d+\b", re.I),
    ),
    (
        "date",
        re.compile(r"\b(?:19|20)\d\d-(?:0[1-9]|1[0-2])-(?:0[1-9]|[12]\d|3[01])\b"),
    ),
    ("history", re.compile(r"\buntil\s+(?:commit\s+)?(?:v?\d+\.\d|[0-9a-f]{7})", re.I)),
    ("history", re.compile(r"\b(?:previously|formerly|no longer|used to be)\b", re.I)),
    (
        "history",
        re.compile(
            r"\b(?:the|its|their)\s+(?:previous|old|former|earlier)\s+(?:\w+\s+)?"
            r"(?:default|version|code|implementation|behaviou?r|value|law|design)s?\b",
            re.I,
        ),
    ),
    (
        "history",
        re.compile(r"\bbefore\s+(?:the|its|this)\s+(?:fix|change|correction)\b", re.I),
    ),
    (
        "history",
        # What a release did: "0.1.0 checked only |q|", "0.1.0's issue".
        re.compile(
            r"\bv?\d+\.\d+\.\d+(?:'s)?\s+(?:checked|had|used|did|was|were|"
            r"corrected|reported|issue|gave)\b",
            re.I,
        ),
    ),
    # -- measurement logs ---------------------------------------------------
    (
        "measurement",
        re.compile(
            r"\bMeasured\s+(?:\(|on\b|with\b|at\b|again\b|here\b|under\b)"
            r"|\(measured\s+(?:on|with|at|in|under|again)\b"
            r"|\b(?:we|I)\s+measured\b|\bmeasured\s*:",
        ),
    ),
    (
        "measurement",
        re.compile(
            r"\bmeasured\s+(?:on\s+(?:a|an|this|my|\d|the\s+(?:paper|realistic|default))"
            r"|with\s+the\s+\w+\s+law|under|here|today|again)\b",
            re.I,
        ),
    ),
    (
        "real-time factor",
        # "5.5x real time" is a measurement, "20x real time or faster" a target.
        re.compile(
            rf"(?<!least )(?<!target )(?<!>= )(?<!asks ){_NUM}(?:\s*-\s*{_NUM})?"
            r"\s*(?:x|×|times)\s+real[- ]?time\b(?!\s+or\s+(?:faster|more|better))"
            rf"|\b(?:about|roughly|~)\s*{_NUM}\s*(?:x|×|times)\s+(?:faster|slower)\b"
            r"|\breal[- ]time\s+factor\s+(?:of|is|was)\s+\d",
            re.I,
        ),
    ),
    (
        "timing of a run",
        re.compile(
            rf"\b{_NUM}\s*{_TIME}\s+(?:per|a|each)\s+"
            r"(?:run|sample|call|simulation|case|seed|sweep|job|test|build)\b",
            re.I,
        ),
    ),
    (
        "timing of a run",
        re.compile(
            rf"\b(?:takes?|took|costs?|cost|ran|runs|lasts?|lasted)\s+"
            rf"(?:about\s+|roughly\s+|some\s+|~\s*|only\s+)?{_NUM}(?:\s*-\s*{_NUM})?"
            rf"\s*{_TIME}\b",
            re.I,
        ),
    ),
    (
        "timing of a run",
        # A share of a measured time: "2.2 us of a 25 us evaluation", "~5 ms of
        # the realistic run"; a before/after: "174 -> 166 ms".
        re.compile(
            rf"\b{_NUM}\s*{_TIME}\s+of\s+(?:a|the|its)\s+(?:{_NUM}\s*{_TIME}\s+)?"
            r"(?:[\w-]+\s+){0,2}(?:run|evaluation|sample|step|simulation)\b"
            rf"|\b{_NUM}\s*(?:->|→)\s*{_NUM}\s*{_TIME}\b",
            re.I,
        ),
    ),
    (
        "timing of a run",
        re.compile(
            rf"\bbest\s+of\s+{_FEW}\b|\bunder\s+(?:a\s+)?load\s+(?:of\s+)?\d"
            r"|\bload\s+\d+(?:\.\d+)?(?:\s*-\s*\d+(?:\.\d+)?)?\s+on\s+\d+\s+cores?\b"
            r"|\bquiet\s+machine\b|\bwall[- ]clock\s+(?:time\s+)?(?:of\s+)?\d",
            re.I,
        ),
    ),
    (
        "result of a run",
        re.compile(
            rf"\b(?:at|for|with|on)\s+seeds?\s+\d+\b(?!\s+by\s+default)"
            rf"|\b(?:over|across|of)\s+{_FEW}\s+(?:noise\s+)?seeds\b"
            r"|\bseeds\s+\d+\s*-\s*\d+\b",
            re.I,
        ),
    ),
    (
        "result of a run",
        re.compile(
            rf"\b(?:drew|draws|peaked|peaks?\s+(?:of|at))\s+(?:about\s+)?{_NUM}\s*"
            r"(?:A|V|rad|N\s*m)\b|\bworst\s+(?:case\s+)?(?:of\s+)?\d",
            re.I,
        ),
    ),
    (
        "result of a run",
        # Noise in amperes or volts rms, a range of currents ("5.3-5.8 A"): a
        # limit is one value ("4 A"), a spread over runs is a measurement.
        re.compile(rf"\b{_NUM}\s*(?:A|V)\s+rms\b|(?<![-\w.]){_NUM}\s*-\s*{_NUM}\s*A\b"),
    ),
]


def _docstrings(tree: ast.Module):
    """(line, text) of the module's, every class's and every function's docstring."""
    for node in ast.walk(tree):
        if isinstance(
            node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)
        ):
            body = node.body
            if (
                body
                and isinstance(body[0], ast.Expr)
                and isinstance(body[0].value, ast.Constant)
                and isinstance(body[0].value.value, str)
            ):
                yield body[0].lineno, body[0].value.value


def _comments(source: str):
    """(line, text) of every comment of a source file."""
    for tok in tokenize.generate_tokens(io.StringIO(source).readline):
        if tok.type == tokenize.COMMENT:
            yield tok.start[0], tok.string


def offences(rel: str, source: str) -> list[str]:
    """``file:line: what: excerpt`` of every stale item of one source file."""
    texts = list(_docstrings(ast.parse(source)))
    if rel in COMMENTED:
        texts += list(_comments(source))
    found = []
    for line, text in texts:
        for what, pattern in PATTERNS:
            for m in pattern.finditer(text):
                at = line + text.count("\n", 0, m.start())
                excerpt = " ".join(text[max(0, m.start() - 40) : m.end() + 40].split())
                found.append(f"{rel}:{at}: {what}: ...{excerpt}...")
    return found


def test_sources_are_found():
    assert len(SOURCES) > 50


def test_the_excluded_files_exist():
    missing = sorted(f for f in NOT_YET | COMMENTED if not (ROOT / f).is_file())
    assert missing == [], f"listed but not in the package: {missing}"


def test_docstrings_hold_no_history_or_measurement_log():
    found = []
    for path in SOURCES:
        rel = path.relative_to(ROOT).as_posix()
        if rel not in NOT_YET:
            found += offences(rel, path.read_text())
    assert found == [], (
        "history or measured figures in docstrings (they belong in the manual's "
        "measurement pages, bench's output or the commit log):\n" + "\n".join(found)
    )


@pytest.mark.parametrize(
    "text",
    [
        "Fixed-step RK3, until 61ee803 the default.",
        "See #21 for the discussion.",
        "as issue 20 asked",
        "Rewritten on 2026-12-24.",
        "Previously the law was continuous.",
        "the previous default of 300 rad/s",
        "Measured (examples/sweep.yaml, 2 cores): 0.72 ms.",
        "a 2 s run takes 36 ms per run on this machine",
        "36 ms per run",
        "5.5x real time",
        "at a real-time factor of 4",
        "the whole sample costs about 760 ms",
        "best of 15, under load 4-5",
        "worst 1.24e-3 rad at seed 0",
        "5.3-5.8 A peaks over five seeds",
        "joint 1 drew 3.96 A",
        "measured with the sampled law before its correction",
        "(measured on the paper run: 2.2 us of a 25 us evaluation)",
        "~5 ms of the realistic run per block",
        "paper run 174 -> 166 ms wall",
        "the URDF rewrite costs 0.72 ms",
        "scipy's routine costs 1-8 ms per 4 x 4 call",
        "0.1.0 checked only |q| < 10 rad",
        "one count of noise passes 1.7 V rms",
        "3.81-3.96 A over seeds 0-49",
        "With the previous realistic default's joint 1 law",
        "RK3 at h/2 takes 363-375 ms wall (5.3-5.5x real time)",
        "Measured on the realistic servo (examples/realistic.yaml)",
    ],
)
def test_the_check_catches_a_log(text):
    assert offences("x.py", f'"""{text}"""\n'), text


@pytest.mark.parametrize(
    "text",
    [
        "The paper's bound is 0.0014 rad on every joint.",
        "A 1 ms sample period (1 kHz), target PM >= 45 deg.",
        "The observer's bandwidth defaults to 600 rad/s.",
        "the measured state [q; q'] at the sample instants",
        "``seed`` (default 0): sample k draws from default_rng([seed, k])",
        "with seed 0 by default",
        "1e10000 is not a hash, nor is deadbeef or 2 x 3",
        "the SHA-256 of the file (``config_sha256``)",
        "a 2 s trajectory, simulated at 1 ms per step of the sampled law",
        "the worst-case error of the sweep's samples",
        "as measured (3n), meaningful at the sample instants",
        "theta'' measured (or estimated) by the law",
        "Measured wall time of one ``CalcOutput`` of a controller [s].",
        "20 times faster than ``w_n`` (the usual cascade separation is 5-10x)",
        "the robust default at 20x real time or faster",
        "the current limit (4 A, the motor file's), the 36 V supply",
        "the friction feedforward of the previous sample [V]",
        "``--study seeds`` runs the realistic scenario for five noise seeds",
    ],
)
def test_the_check_spares_a_specification(text):
    assert offences("x.py", f'"""{text}"""\n') == [], text


def test_spec_comments_are_checked():
    source = "X = 1  # 36 ms per run\n"
    assert offences("drake_ff/config/spec.py", source)
    assert offences("drake_ff/other.py", source) == []
