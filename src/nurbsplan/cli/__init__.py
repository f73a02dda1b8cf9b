"""The ``nurbsplan`` command line.

Each sub-command lives in its own module ``nurbsplan.cli.cmd_<name>`` that defines

- ``NAME``: the sub-command's name,
- ``HELP``: one line of help,
- ``add_arguments(parser)``: its options,
- ``run(args) -> int``: the command itself, returning the exit code.

:func:`main` discovers these modules, so adding a command never touches this file. Any
:class:`~nurbsplan.errors.NurbsplanError` (and a missing file or a failed write) becomes one line
on stderr and exit code 2; ``--debug`` shows the traceback instead.
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys
from collections.abc import Sequence
from types import ModuleType

from nurbsplan import __version__
from nurbsplan.errors import NurbsplanError

EXIT_OK = 0
EXIT_VIOLATION = 1
EXIT_ERROR = 2


def _command_modules() -> list[ModuleType]:
    package = importlib.import_module(__name__)
    names = sorted(
        info.name
        for info in pkgutil.iter_modules(package.__path__)
        if info.name.startswith("cmd_")
    )
    return [importlib.import_module(f"{__name__}.{name}") for name in names]


def build_parser() -> argparse.ArgumentParser:
    """Return the argument parser with every discovered sub-command."""
    parser = argparse.ArgumentParser(
        prog="nurbsplan",
        description="Plan and check jerk-limited robot trajectories along NURBS tool paths.",
    )
    parser.add_argument("--version", action="version", version=f"nurbsplan {__version__}")
    parser.add_argument(
        "--debug", action="store_true", help="show a full traceback on error"
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for module in _command_modules():
        command = sub.add_parser(module.NAME, help=module.HELP, description=module.HELP)
        command.add_argument(
            "--debug", action="store_true", default=argparse.SUPPRESS,
            help="show a full traceback on error",
        )
        module.add_arguments(command)
        command.set_defaults(_run=module.run)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line with ``argv`` (default ``sys.argv[1:]``); return the exit code."""
    parser = build_parser()
    try:
        args = parser.parse_args(list(argv) if argv is not None else None)
    except SystemExit as exc:  # argparse exits 2 on bad usage, 0 on --help
        return int(exc.code) if isinstance(exc.code, int) else EXIT_ERROR
    if getattr(args, "_run", None) is None:
        parser.print_help(sys.stderr)
        return EXIT_ERROR
    try:
        return _run_quietly(args)
    except BrokenPipeError:
        # The reader of our stdout went away (``nurbsplan ... | head``): not an error of ours.
        _silence_stdout()
        return EXIT_OK
    except (NurbsplanError, OSError) as exc:
        if getattr(args, "debug", False):
            raise
        print(f"nurbsplan {args.command}: error: {_one_line(exc)}", file=sys.stderr)
        return EXIT_ERROR
    except KeyboardInterrupt:
        print(f"nurbsplan {args.command}: interrupted", file=sys.stderr)
        return 130


def _run_quietly(args: argparse.Namespace) -> int:
    """Run the command without numpy's floating-point warnings on stderr.

    The library checks its results for NaN and inf and raises a clear error; the warnings that
    come before it ("invalid value encountered in divide", several lines each) would break the
    one-line error contract. ``--debug`` shows them.
    """
    if getattr(args, "debug", False):
        return int(args._run(args))
    import warnings

    import numpy as np

    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore", RuntimeWarning)
        return int(args._run(args))


def _silence_stdout() -> None:
    import os

    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):  # stdout is not a real file (tests capture it)
        pass


def _one_line(exc: BaseException) -> str:
    if isinstance(exc, OSError) and exc.filename is not None:
        text = f"{exc.filename}: {exc.strerror or exc}"
    else:
        text = str(exc) or type(exc).__name__
    return " ".join(text.split())


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
