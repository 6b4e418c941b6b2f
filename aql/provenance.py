"""What produced a data file: parameters, package versions, git commit; written beside it as JSON."""

from __future__ import annotations

import json
import os
import platform
import subprocess
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

from .extras import DISTRIBUTION  # aql's name on PyPI, "aql" being taken
from .paths import CHECKOUT

PACKAGES = ("aql", "numpy", "numba", "pandas", "matplotlib", "papermill")


def package_versions() -> dict[str, str]:
    found = {}
    for name in PACKAGES:
        try:
            found[name] = version(DISTRIBUTION if name == "aql" else name)
        except PackageNotFoundError:
            found[name] = "not installed"
    found["python"] = platform.python_version()
    return found


CODE_PATHS = ("aql", "environment.txt", "pyproject.toml")


def code_commit() -> str:
    """The last commit that changed the code computing the numbers (aql/, the pins).

    Not HEAD: a commit that only adds regenerated outputs does not change
    it, so regenerating on a clean checkout writes the same sidecar.
    '+dirty' if that code has uncommitted changes; 'unknown' outside git or for an installed
    copy (whose working directory may be another project's repository).
    """
    if CHECKOUT is None:
        return "unknown"
    try:
        commit = subprocess.run(
            ["git", "log", "-1", "--format=%H", "--", *CODE_PATHS], cwd=CHECKOUT,
            capture_output=True, text=True, check=True,
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no", "--", *CODE_PATHS],
            cwd=CHECKOUT, capture_output=True, text=True, check=True,
        ).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
    return (commit or "unknown") + ("+dirty" if dirty else "")


class SidecarConflict(ValueError):
    """``X.json`` exists and is not the sidecar of the data file about to be written as ``X.*``."""


def sidecar_path(data_path: str | Path) -> Path:
    """Where the sidecar of ``data_path`` goes: its name minus the suffix, plus ``.json``."""
    return Path(data_path).with_suffix(".json")


def check_sidecar_free(data_path: str | Path) -> Path:
    """The sidecar path of ``data_path``, or :class:`SidecarConflict` (one line) if a file is
    there that is not the sidecar of ``data_path``: another table's (``X.csv``'s, when
    ``X.parquet`` is written) or no sidecar at all (a user's ``X.json``). Writing the data
    would replace it."""
    data_path = Path(data_path)
    sidecar = sidecar_path(data_path)
    if not sidecar.exists() and not sidecar.is_symlink():
        return sidecar
    try:
        record = json.loads(sidecar.read_text(encoding="utf-8")) if sidecar.is_file() else None
    except (OSError, ValueError):
        record = None
    describes = record.get("data") if isinstance(record, dict) else None
    if describes == data_path.name:
        return sidecar
    what = (f"the sidecar of {describes}" if isinstance(describes, str)
            else "not a sidecar of aql's")
    raise SidecarConflict(f"{data_path}: its sidecar would be {sidecar}, which exists and is "
                          f"{what}; it is left alone: move it or write the data elsewhere")


def write_sidecar(data_path: str | Path, parameters: dict) -> Path:
    """Write ``<data_path minus suffix>.json`` with the parameters, versions and commit; never
    over a file that is not this data file's sidecar (:func:`check_sidecar_free`)."""
    data_path = Path(data_path)
    sidecar = check_sidecar_free(data_path)
    record = {
        "data": data_path.name,
        "parameters": parameters,
        "versions": package_versions(),
        "code_commit": code_commit(),
    }
    temporary = sidecar.with_name(f".{sidecar.name}.tmp-{os.getpid()}")  # store.temporary_name's
    try:  # whole or absent, and no temporary file left behind (a full disk, say)
        temporary.write_text(json.dumps(record, indent=2, sort_keys=True, default=str) + "\n")
        os.replace(temporary, sidecar)
    finally:
        temporary.unlink(missing_ok=True)
    return sidecar
