"""Execute every notebook headlessly through papermill: ``python -m aql reproduce``.

    python -m aql reproduce                      # every notebook, in place
    python -m aql reproduce fig4_learning_curve  # some of them
    python -m aql reproduce fig4_learning_curve -p n_seeds 200 --output-dir build/rerun

Each notebook runs in its own kernel; one that fails does not stop the
others, and the run exits non-zero naming each that failed (its executed
copy is kept in build/failed/). With default parameters the executed
notebook replaces the committed one, normalised so that the same code gives
the same file: papermill's timestamps, durations and paths are removed.
A ``-p`` value is read as YAML (3, 0.5, true), except for a parameter the
notebooks declare ``str``, which takes the text exactly as typed (``-p
map_file ''`` is the empty default). Parameters given with ``-p`` are checked
against the notebook's own list and the types its parameters cell declares
(``papermill.inspect_notebook``; an integer must fit in 64 bits), for every
selected notebook before any kernel starts (a bad one: one line and exit
code 2, as for a bad argument), since papermill only warns on unknown names;
such a rerun writes its notebooks, data and figures under
``--output-dir`` (or ``-p output_dir``) instead, leaving the repository's
alone. A relative path given for a ``*_file``, ``*_dir`` or ``*_table``
parameter, like ``--output-dir``, is read from the caller's working directory.
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import sys
import tempfile
import threading
import time
from contextlib import contextmanager
from pathlib import Path

import yaml

from ..extras import require

require("papermill", "nbformat", "ipykernel")  # the notebooks extra; the CLI names it if missing

import nbformat  # noqa: E402
import papermill  # noqa: E402

from . import PROGRESS_FILE_VARIABLE  # noqa: E402
from ..paths import NOTEBOOK_SOURCES, NOTEBOOKS_DIR, ROOT  # noqa: E402
from ..producers import NOTEBOOKS  # noqa: E402

FAILED_DIR = ROOT / "build" / "failed"
KEPT_PAPERMILL_KEYS = ("parameters", "default_parameters")


# The order in which the notebooks run: one that reads another's data files comes after it
# (aql.producers). A notebook missing from the list runs last, by name.
ORDER = NOTEBOOKS


def notebooks() -> list[Path]:
    """Every notebook, in :data:`ORDER` (an executed copy run in a drawn world, ``<name>_world<k>``,
    is an output, not a notebook)."""
    found = sorted(p for p in NOTEBOOK_SOURCES.glob("*.ipynb") if not re.search(r"_world\d+$", p.stem))
    rank = {name: i for i, name in enumerate(ORDER)}
    return sorted(found, key=lambda p: (rank.get(p.stem, len(ORDER)), p.stem))


def normalise(path: Path) -> None:
    """Drop what changes from one identical run to the next: times, durations, paths."""
    notebook = nbformat.read(path, as_version=4)
    meta = notebook.metadata.get("papermill", {})
    notebook.metadata["papermill"] = {k: meta[k] for k in KEPT_PAPERMILL_KEYS if k in meta}
    for cell in notebook.cells:
        cell.metadata.pop("papermill", None)
        cell.metadata.pop("execution", None)
    nbformat.write(notebook, path)


class Parser(argparse.ArgumentParser):
    """The command line of ``aql reproduce``; a bad argument (``-p NAME`` without a value, say)
    gets one line, ``reproduce: error: ...``, and exit code 2, without argparse's usage."""

    def error(self, message):
        print(f"reproduce: error: {message}", file=sys.stderr)
        sys.exit(2)


def parse_value(text: str, kind: str | None = None):
    """A ``-p`` value: for a parameter declared ``str`` (``kind``), the text exactly as typed
    (``''`` stays empty, ``5`` stays text); otherwise as papermill's command line reads it, a
    YAML scalar (3, 0.5, true, text), or the text if it is not YAML (or an integer of more
    digits than Python converts)."""
    if kind == "str":
        return text
    try:
        return yaml.safe_load(text)
    except (yaml.YAMLError, ValueError):
        return text


def declared_types(paths) -> dict[str, dict[str, str]]:
    """``{parameter: {notebook: type}}``: the type each notebook's parameters cell declares for
    each of its parameters (``inferred_type_name`` of ``papermill.inspect_notebook``)."""
    declared: dict[str, dict[str, str]] = {}
    for path in paths:
        for name, parameter in papermill.inspect_notebook(str(path)).items():
            declared.setdefault(name, {})[path.stem] = parameter["inferred_type_name"]
    return declared


def parse_parameters(pairs, paths) -> dict:
    """The ``-p NAME VALUE`` pairs as ``{name: value}`` (:func:`parse_value`), each with the type
    the notebooks at ``paths`` declare for it; ValueError if they declare it ``str`` in one and
    another type in another (the same text cannot be both). A name no notebook declares is read
    as YAML (:func:`check_names` refuses it later)."""
    declared = declared_types(paths)
    parameters = {}
    for name, text in pairs:
        kinds = declared.get(name, {})
        if "str" in kinds.values() and len(set(kinds.values())) > 1:
            raise ValueError(f"-p {name}: declared as "
                             + ", ".join(f"{kind} in {notebook}" for notebook, kind in kinds.items())
                             + "; give these notebooks one at a time")
        parameters[name] = parse_value(text, "str" if "str" in kinds.values() else None)
    return parameters


PATH_SUFFIXES = ("_file", "_dir", "_table")


def caller_path(name: str, value):
    """A relative path given for a parameter named ``*_file``, ``*_dir`` or ``*_table``, made
    absolute against the caller's working directory (the kernels run in the repository root, so
    a relative path would otherwise be read from there); other values as they are."""
    if isinstance(value, str) and value and name.endswith(PATH_SUFFIXES) and not Path(value).is_absolute():
        return str(Path.cwd() / value)
    return value


def check_names(path: Path, parameters: dict) -> None:
    known = papermill.inspect_notebook(str(path))
    unknown = sorted(set(parameters) - set(known))
    if unknown:
        raise ValueError(
            f"unknown parameter {', '.join(unknown)} for {path.stem} "
            f"(it has: {', '.join(known) or 'none'})"
        )


def check_given(path: Path, parameters: dict) -> None:
    """Before any kernel starts: every name given is a parameter of the notebook, and every value
    has the type its parameters cell declares (ValueError naming the notebook otherwise)."""
    from . import ParameterError, check_parameters

    if not parameters:
        return
    check_names(path, parameters)
    known = papermill.inspect_notebook(str(path))
    namespace = {"__annotations__": {name: known[name]["inferred_type_name"] for name in parameters},
                 **parameters}
    try:
        check_parameters(namespace)
    except ParameterError as error:
        raise ValueError(f"{path.stem}: {error}") from None


def execute(path: Path, parameters: dict, out_dir: Path | None) -> Path:
    """Run one notebook; return where the executed copy went (build/failed/ if it failed)."""
    check_names(path, parameters)
    with tempfile.TemporaryDirectory() as folder:
        executed = Path(folder) / path.name
        try:
            papermill.execute_notebook(
                str(path), str(executed), parameters=parameters, kernel_name="python3",
                progress_bar=False, log_output=False, cwd=str(ROOT),
            )
        except Exception:
            if executed.exists():
                FAILED_DIR.mkdir(parents=True, exist_ok=True)
                shutil.copyfile(executed, FAILED_DIR / path.name)
            raise
        normalise(executed)
        world = parameters.get("world")  # a figure notebook run in a drawn world keeps the reconstruction's copy
        target = (out_dir or NOTEBOOKS_DIR) / (f"{path.stem}_world{world}{path.suffix}" if world else path.name)
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(executed, target)
        return target


@contextmanager
def echo_progress():
    """Set $AQL_PROGRESS_FILE for the kernels and copy what they write there to stderr."""
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "progress.log"
        path.touch()
        os.environ[PROGRESS_FILE_VARIABLE] = str(path)
        stop = threading.Event()

        def follow():
            with open(path, encoding="utf-8") as log:
                while True:
                    line = log.readline()
                    if line:
                        sys.stderr.write(line)
                        sys.stderr.flush()
                    elif stop.is_set():
                        return
                    else:
                        time.sleep(0.2)

        reader = threading.Thread(target=follow, daemon=True)
        reader.start()
        try:
            yield
        finally:
            stop.set()
            reader.join(timeout=2)
            os.environ.pop(PROGRESS_FILE_VARIABLE, None)


def main(argv: list[str] | None = None) -> int:
    """``aql reproduce [NAME ...] [-p NAME VALUE ...] [--output-dir DIR]``: execute the chosen
    notebooks (all by default) in turn. Returns 0 if every one ran, 1 if any failed, 2 for a
    bad notebook name or parameter, refused with one line before any kernel starts (a bad
    argument exits 2 with one line, :class:`Parser`)."""
    names = [p.stem for p in notebooks()]
    epilog = ("notebooks, in the order they run (a later one may read an earlier one's data):\n"
              + "\n".join(f"  {name}" for name in names)
              + "\n\nexamples:\n  aql reproduce                       # every notebook, in place"
              "\n  aql reproduce fig3_map fig4_learning_curve"
              "\n  aql reproduce fig4_learning_curve -p n_seeds 200 --output-dir build/rerun\n")
    parser = Parser(
        prog="aql reproduce", epilog=epilog, formatter_class=argparse.RawDescriptionHelpFormatter,
        description="Execute notebooks headlessly through papermill, each in its own kernel. With "
                    "default parameters an executed notebook replaces the committed one; with -p "
                    "a rerun writes its notebooks, data and figures under --output-dir.")
    parser.add_argument("names", nargs="*", help="notebooks to run (default: all), e.g. fig4_learning_curve")
    parser.add_argument("-p", "--parameter", nargs=2, action="append", default=[],
                        metavar=("NAME", "VALUE"), help="a parameter for every selected notebook")
    parser.add_argument("--output-dir", type=Path, default=None,
                        help="with -p: where notebooks, data/ and figures/ go (default build/rerun)")
    args = parser.parse_args(argv)

    available = {p.stem: p for p in notebooks()}
    chosen = [n.removesuffix(".ipynb") for n in args.names] or list(available)
    missing = [n for n in chosen if n not in available]
    if missing:
        print(f"reproduce: no notebook {', '.join(missing)} (have: {', '.join(available)})",
              file=sys.stderr)
        return 2
    try:
        parameters = parse_parameters(args.parameter, [available[name] for name in chosen])
    except ValueError as error:
        print(f"reproduce: error: {error}", file=sys.stderr)
        return 2
    if "output_dir" in parameters:  # -p output_dir X is --output-dir X
        if parameters["output_dir"] in ("", None):
            print("reproduce: error: -p output_dir: give a folder (empty means the repository's "
                  "own, which a rerun with -p never writes)", file=sys.stderr)
            return 2
        if args.output_dir is not None and Path(str(parameters["output_dir"])) != args.output_dir:
            print("reproduce: -p output_dir and --output-dir disagree; give one", file=sys.stderr)
            return 2
        args.output_dir = Path(str(parameters.pop("output_dir")))
    parameters = {name: caller_path(name, value) for name, value in parameters.items()}
    out_dir = None
    if parameters or args.output_dir:
        out_dir = (args.output_dir or ROOT / "build" / "rerun").resolve()
        parameters["output_dir"] = str(out_dir)

    given = {name: value for name, value in parameters.items() if name != "output_dir"}
    try:
        for name in chosen:
            check_given(available[name], given)
    except ValueError as error:
        print(f"reproduce: error: {error}", file=sys.stderr)
        return 2
    with echo_progress():
        failed = run_all(chosen, available, parameters, out_dir)
    return 1 if failed else 0


def run_all(chosen, available, parameters, out_dir) -> list[str]:
    """Execute each chosen notebook in turn; return the names of those that failed."""
    failed = []
    started = time.perf_counter()
    for i, name in enumerate(chosen, start=1):
        print(f"[{i}/{len(chosen)}] {name} ...", file=sys.stderr, flush=True)
        t0 = time.perf_counter()
        try:
            target = execute(available[name], parameters, out_dir and out_dir / "notebooks")
        except Exception as error:  # noqa: BLE001 - report and go on with the others
            failed.append(name)
            message = str(error).strip().splitlines()
            print(f"[{i}/{len(chosen)}] {name} FAILED: {message[-1] if message else error!r}",
                  file=sys.stderr, flush=True)
            continue
        print(f"[{i}/{len(chosen)}] {name} done in {time.perf_counter() - t0:.0f} s -> "
              f"{target.relative_to(ROOT) if target.is_relative_to(ROOT) else target}",
              file=sys.stderr, flush=True)
    total = time.perf_counter() - started
    if failed:
        print(f"reproduce: {len(failed)} of {len(chosen)} notebooks failed: {', '.join(failed)} "
              f"({total:.0f} s)", file=sys.stderr)
    else:
        print(f"reproduce: {len(chosen)} notebooks executed in {total:.0f} s", file=sys.stderr)
    return failed


if __name__ == "__main__":
    sys.exit(main())
