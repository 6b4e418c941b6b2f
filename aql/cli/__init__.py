"""The command line: ``python -m aql COMMAND ...`` (``run``, ``summary``, ``sweep``, ``maps``, ``reproduce``).

Each command lives in its own module here, with ``add_parser(commands)`` and
``main(args)``. A bad argument gets one line on stderr and exit code 2, never
a traceback; Ctrl-C gets one line and exit code 130.
"""

from __future__ import annotations

import argparse
import errno
import importlib
import signal
import sys

from ..learners.stopping import raise_if_signalled, record_signal, signal_handled

COMMANDS = ("run", "summary", "sweep", "maps", "reproduce")


class UsageError(Exception):
    """A bad command-line argument or input file; its message is the one line shown."""


class Terminated(KeyboardInterrupt):
    """SIGTERM outside a sweep's own handling (writing the final table, say): cleaned up like
    Ctrl-C, with one line and exit code 143."""

    signal_name = "SIGTERM"

    def __str__(self):
        return ("terminated (SIGTERM); nothing half-written is left, and the finished tasks are "
                "kept: rerun the same command to finish")


def _terminate(signum, frame):
    raise record_signal(Terminated())


def _interrupt(signum, frame):
    """Ctrl-C, as Python's own handler, recorded so that it is not lost where it is swallowed
    (:mod:`aql.learners.stopping`)."""
    raise record_signal(KeyboardInterrupt())


def os_error_line(error: OSError) -> str:
    """One line for an OSError: a full disk named as such, else the file and the reason."""
    where = f"{error.filename}: " if error.filename else ""
    if error.errno == errno.ENOSPC:
        return (f"{where}no space left on the device; nothing half-written is left, and the "
                "finished tasks are kept: free some space and rerun")
    return f"{where}{error.strerror or error}"


class Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit 2 (argparse would print the usage too)
        raise UsageError(message)


DESCRIPTION = ("aql: Q-learning and the accelerated Q-learning of Park, Kim & Park (2008) on grid "
               "worlds with fail states. Commands: run, summary, sweep, maps, reproduce; "
               "'aql COMMAND --help' for each.")
EXAMPLES = """examples:
  aql run --algorithm ql --algorithm aql --seeds 0-999 --out runs.csv
  aql summary runs.csv
  aql sweep data/sweeps/readings_reconstruction.yaml --out build/sweeps/readings
  aql maps generate --count 50 --root-seed 7 --out maps/
  aql reproduce fig3_map
"""


def version() -> str:
    """aql's version, as installed (pip) or as the checkout's pyproject.toml says."""
    from importlib.metadata import PackageNotFoundError
    from importlib.metadata import version as installed

    from ..extras import DISTRIBUTION

    try:
        return installed(DISTRIBUTION)
    except PackageNotFoundError:
        return "unknown (not installed)"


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
    parser = Parser(prog="aql", description=DESCRIPTION, epilog=EXAMPLES,
                    formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--version", action="version", version=f"aql {version()}")
    commands = parser.add_subparsers(dest="command", required=True, parser_class=Parser)
    for name in COMMANDS:
        importlib.import_module(f"{__name__}.{name}").add_parser(commands)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run one command; SIGTERM becomes :class:`Terminated` meanwhile (then the handler before).
    ``argv`` None is the process's own command line: once it has run, a signal no longer stops
    anything (:func:`_finished`), and one that came is named on stderr."""
    import threading

    if threading.current_thread() is not threading.main_thread():
        return _main(argv)
    previous = signal.signal(signal.SIGTERM, _terminate)
    previous_int = signal.getsignal(signal.SIGINT)
    if previous_int is signal.default_int_handler:  # not where Ctrl-C is ignored (a background job)
        signal.signal(signal.SIGINT, _interrupt)
    try:
        return _main(argv, finishing=argv is None)
    except KeyboardInterrupt as stop:  # a signal while an error or an interruption was being reported
        signal_handled()
        return 143 if getattr(stop, "signal_name", "") == "SIGTERM" else 130
    finally:
        if argv is None:  # the process exits next, with the command's own code
            for name in LATE:
                print(f"aql: {name} came after the command had finished; its output is complete",
                      file=sys.stderr)
            # ignored, not handled: the interpreter's exit resets a handler to the signal's own
            # action (the process would end at -2), an ignored signal it leaves ignored
            signal.signal(signal.SIGTERM, signal.SIG_IGN)
            signal.signal(signal.SIGINT, signal.SIG_IGN)
        else:
            signal.signal(signal.SIGTERM, previous)
            signal.signal(signal.SIGINT, previous_int)


LATE: list[str] = []  # the signals that came once the process's command had finished


def _late(signum, frame):
    LATE.append(signal.Signals(signum).name)


def _finished(code: int, finishing: bool) -> int:
    """``code``, once a signal that comes no longer stops anything if ``finishing`` (the process's
    own command, done: a signal now could only turn a finished command's exit code into the
    signal's), and any signal recorded meanwhile raised again."""
    if finishing:
        signal.signal(signal.SIGTERM, _late)
        if signal.getsignal(signal.SIGINT) is _interrupt:
            signal.signal(signal.SIGINT, _late)
    raise_if_signalled()  # a signal whose exception was swallowed is still reported
    return code


def _main(argv: list[str] | None, finishing: bool = False) -> int:
    known: tuple[type[Exception], ...] = (UsageError,)
    try:
        from ..config import ConfigError
        from ..world.grid import MapError

        known = (UsageError, ConfigError, MapError)
        argv = sys.argv[1:] if argv is None else list(argv)
        if argv[:1] in (["--version"], ["-V"]):  # before the commands' imports
            print(f"aql {version()}")
            return 0
        if argv[:1] == ["reproduce"]:  # parses its own arguments
            from ..notebook import reproduce

            return _finished(reproduce.main(argv[1:]), finishing)
        args = build_parser().parse_args(argv)
        return _finished(importlib.import_module(f"{__name__}.{args.command}").main(args),
                         finishing)
    except KeyboardInterrupt as stop:  # Ctrl-C, or SIGTERM during a sweep
        signal_handled()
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
    except ModuleNotFoundError as error:  # an optional part not installed: name its extra
        from ..extras import missing_extra

        if missing_extra(error) is None:
            raise
        print(f"aql: error: {missing_extra(error)}", file=sys.stderr)
        return 2
    except OSError as error:  # a full disk, a folder that cannot hold files (/proc), ...
        print(f"aql: error: {os_error_line(error)}", file=sys.stderr)
        return 2
    except ValueError as error:  # a spec, store or map generation problem: one line too
        if type(error).__name__ in ("SpecError", "StoreError", "MapGenerationError",
                                    "SidecarConflict"):
            print(f"aql: error: {error}", file=sys.stderr)
            return 2
        raise


if __name__ == "__main__":
    sys.exit(main())
