"""Checks shared by the tests of command-line errors (one line, no traceback).

Imported by the test files (pytest puts tests/ on sys.path; not a test file).
"""

from drake_ff import cli


def run_cli(capsys, argv):
    """cli.main in-process; returns (status, stderr lines)."""
    status = cli.main(argv)
    err = capsys.readouterr().err
    return status, [line for line in err.splitlines() if line.strip()]


def assert_one_line_error(status, lines, expected, what):
    assert status != 0, f"{what}: exit status {status}, expected non-zero"
    assert not any("Traceback" in line for line in lines), f"{what}: traceback {lines}"
    errors = [line for line in lines if line.startswith("error:")]
    assert len(errors) == 1, f"{what}: expected one 'error:' line, got {lines}"
    for s in expected:
        assert s in errors[0], f"{what}: {s!r} missing from the message {errors[0]!r}"
