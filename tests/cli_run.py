"""Running the CLI in-process for the tests: its exit code and output, and the refusal contract.

A refused input or argument exits 2 with exactly one printable line on stderr, no traceback and
nothing on stdout (CONTRIBUTING.md).
"""

from __future__ import annotations

from typing import Any

from teamgames import cli


def run_main(capsys: Any, *argv: str) -> tuple[int, str, str]:
    """``teamgames ARGV`` in this process: exit code, stdout, stderr."""
    try:
        code = cli.main(list(argv))
    except SystemExit as exc:  # argparse errors and --help
        code = int(exc.code or 0)
    out, err = capsys.readouterr()
    return code, out, err


def assert_refused(capsys: Any, *argv: str, fragment: str = "") -> str:
    """Exit 2, exactly one printable stderr line holding ``fragment``, nothing on stdout."""
    return _refusal(argv, *run_main(capsys, *argv), fragment)


def assert_parse_refused(capsys: Any, parser: Any, *argv: str, fragment: str = "") -> str:
    """:func:`assert_refused` for the parsing step alone, on a parser built once by the caller.

    ``cli.main`` builds this parser (``cli.build_parser()``) and parses before it runs anything, so
    an argument the parser refuses is refused the same way by ``main``; a test that parses many
    argument lists saves rebuilding the parser for each.
    """
    try:
        parser.parse_args(list(argv))
        code = 0
    except SystemExit as exc:
        code = int(exc.code or 0)
    out, err = capsys.readouterr()
    return _refusal(argv, code, out, err, fragment)


def _refusal(argv: Any, code: int, out: str, err: str, fragment: str) -> str:
    assert code == 2, (argv, code, out, err)
    assert err.endswith("\n") and err.count("\n") == 1, err
    assert err[:-1].isprintable() and "Traceback" not in err, err
    assert fragment in err, err
    assert out == "", out
    return err
