"""What every command-line tool of the workspace shares: one-line errors and exit 2 for
bad input, and output folders checked before any work starts.

A mistake on the command line gets one line on stderr naming the option, the file or
the key and the problem (``prog: error: ...``), and exit status 2, never a traceback or
a page of usage; ``--help`` shows the usage.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

from sail_core.safe_yaml import brief

BAD_INPUT = 2
"""Exit status of a command given bad input (argparse's own)."""


class CliError(ValueError):
    """Bad input to a command; the message names what was wrong."""


class ArgumentParser(argparse.ArgumentParser):
    """argparse, with its errors on one line: ``prog: error: MESSAGE (--help: usage)``."""

    def error(self, message):
        fail(self.prog, f"{message} (--help: usage)")


def fail(prog: str, message: str, status: int = BAD_INPUT):
    """Print ``prog: error: message`` as one line on stderr and exit with ``status``."""
    print(f"{prog}: error: {' '.join(str(message).split())}", file=sys.stderr)
    sys.exit(status)


def output_dir(path: "str | Path", what: str = "--output") -> Path:
    """``path`` as a folder that exists and can be written, created if need be.

    Raises :class:`CliError` naming ``what`` if it is a file, cannot be created, or is
    read-only (tried by writing, as permissions alone do not say so for root or for a
    read-only mount).
    """
    path = Path(path)
    try:
        if path.exists() and not path.is_dir():
            raise CliError(f"{what} {path}: not a folder (a file of that name exists)")
        path.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=path):
            pass
    except CliError:
        raise
    except OSError as exc:
        raise CliError(f"{what} {path}: cannot write there: "
                       f"{exc.strerror or exc}") from None
    except ValueError as exc:            # a NUL character in the path
        raise CliError(f"{what} {brief(str(path))}: not a usable path: {exc}") from None
    return path



def exit_status(main, argv) -> int:
    """``main(argv)``'s exit status, whether returned or raised as SystemExit (for
    callers that run a command in-process, as the tests do)."""
    try:
        return main(argv)
    except SystemExit as exc:
        return exc.code if isinstance(exc.code, int) else 1
