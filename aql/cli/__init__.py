"""The command line: ``python -m aql COMMAND ...`` (``run``, ``summary``, ``sweep``, ``maps``, ``reproduce``).

Each command lives in its own module here, with ``add_parser(commands)`` and
``main(args)``. A bad argument gets one line on stderr and exit code 2, never
a traceback; Ctrl-C gets one line and exit code 130.
"""

from __future__ import annotations

import argparse
import importlib
import sys

COMMANDS = ("run", "summary", "sweep", "maps", "reproduce")


class UsageError(Exception):
    """A bad command-line argument or input file; its message is the one line shown."""


class Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit 2 (argparse would print the usage too)
        raise UsageError(message)


def load_compiled_loop() -> None:
    """Load the compiled loop from numba's cache (compiling it on a first run) before a command's
    runs start: without the scipy.linalg and cffi numba would import for nothing
    (:func:`aql.jit.without_unused_imports`; a command compiles nothing else), and before any
    worker forks, so that each inherits it."""
    from ..jit import without_unused_imports
    from ..runs.experiment import warm_up

    with without_unused_imports():
        warm_up()


def build_parser() -> Parser:
    parser = Parser(prog="aql", description=__doc__.splitlines()[0])
    commands = parser.add_subparsers(dest="command", required=True, parser_class=Parser)
    for name in COMMANDS:
        importlib.import_module(f"{__name__}.{name}").add_parser(commands)
    return parser


def main(argv: list[str] | None = None) -> int:
    known: tuple[type[Exception], ...] = (UsageError,)
    try:
        from ..config import ConfigError
        from ..world.grid import MapError

        known = (UsageError, ConfigError, MapError)
        argv = sys.argv[1:] if argv is None else list(argv)
        if argv[:1] == ["reproduce"]:  # parses its own arguments
            from ..notebook import reproduce

            return reproduce.main(argv[1:])
        args = build_parser().parse_args(argv)
        return importlib.import_module(f"{__name__}.{args.command}").main(args)
    except KeyboardInterrupt as stop:  # Ctrl-C, or SIGTERM during a sweep
        print(f"\naql: {stop}" if str(stop) else "\naql: interrupted", file=sys.stderr)
        return 143 if getattr(stop, "signal_name", "") == "SIGTERM" else 130
    except BrokenPipeError:  # stdout closed early (piped into head, say): not an error of ours
        try:
            sys.stdout = None  # nothing more to flush at exit
        finally:
            return 141
    except known as error:
        print(f"aql: error: {error}", file=sys.stderr)
        return 2
    except ValueError as error:  # a spec, store or map generation problem: one line too
        if type(error).__name__ in ("SpecError", "StoreError", "MapGenerationError"):
            print(f"aql: error: {error}", file=sys.stderr)
            return 2
        raise


if __name__ == "__main__":
    sys.exit(main())
