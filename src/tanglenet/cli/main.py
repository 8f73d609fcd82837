"""Entry point of the `tanglenet` console script, and the one error boundary of the CLI.

Whatever a user types ends in a result or in one line on stderr: bad input (a ``ValueError``
and its kin, a missing or unreadable file, a JSON/TOML error, a wrong type in a config file, an
unreachable Dask scheduler) prints ``tanglenet: error: ...`` naming the value or file and exits
with status 2; anything else is an internal error: one line, status 1, and a hint to rerun with
``--debug`` (anywhere on the command line) for the traceback.
"""

from __future__ import annotations

import sys

from .app import app

# Each command module registers its commands on `app` when imported.
from . import core_cmds  # noqa: F401,E402
from . import ensemble_cmds  # noqa: F401,E402
from . import experiment_cmd  # noqa: F401,E402
from . import analyze_cmd  # noqa: F401,E402
from . import dem_cmd  # noqa: F401,E402
from . import reproduce_cmd  # noqa: F401,E402

#: Exceptions that mean "the input (or the machine) refused", not a bug: exit status 2.
USER_ERRORS = (ValueError, KeyError, OSError, MemoryError)


def _oserror_line(exc: OSError) -> str:
    """'Permission denied: /path' (the file named), or the message of a connection error."""
    if exc.filename is not None:
        text = f"{exc.strerror or exc}: {exc.filename}"
        if exc.filename2 is not None:
            text += f" -> {exc.filename2}"
        return text
    return str(exc) or type(exc).__name__


def error_line(exc: BaseException) -> str:
    """The one line printed for a user error."""
    if isinstance(exc, KeyError) and exc.args:
        return str(exc.args[0])
    if isinstance(exc, OSError):
        return _oserror_line(exc)
    if isinstance(exc, MemoryError) and not str(exc):
        return "out of memory: the request needs more memory than this machine has; ask for less"
    text = str(exc).strip() or type(exc).__name__
    return " ".join(text.split("\n")) if "\n" in text else text


def main(argv: list[str] | None = None) -> int:
    args = list(sys.argv[1:] if argv is None else argv)
    debug = "--debug" in args
    args = [a for a in args if a != "--debug"]
    try:
        app(args=args, standalone_mode=True)
    except SystemExit as exc:
        return int(exc.code or 0) if not isinstance(exc.code, str) else 1
    except USER_ERRORS as exc:
        if debug:
            raise
        sys.stderr.write(f"tanglenet: error: {error_line(exc)}\n")
        return 2
    except Exception as exc:  # an internal bug: one line, the traceback with --debug
        if debug:
            raise
        sys.stderr.write(f"tanglenet: internal error: {type(exc).__name__}: {error_line(exc)} "
                         "(rerun with --debug for the traceback, and please report it)\n")
        return 1
    return 0


def run() -> None:
    """Console-script wrapper: exit with main()'s status."""
    sys.exit(main())


if __name__ == "__main__":  # pragma: no cover
    run()
