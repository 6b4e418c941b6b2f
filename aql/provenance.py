"""What produced a data file: its parameters, the package versions and a fingerprint of the code,
written beside it as JSON.

The fingerprint is of what the code does, not of how it is written down: a module counts by its
syntax tree without docstrings (comments never reach the tree), so an edit of prose alone leaves
every sidecar and every stored run as it was, while any change to what a line computes moves it.
(The tables that quote the code's own lines, Tables I and II's and Fig. 1's, do change when an
edit moves those lines: what they show is where the code is.)
"""

from __future__ import annotations

import ast
import hashlib
import json
import platform
from functools import lru_cache
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

from .extras import DISTRIBUTION  # aql's name on PyPI, "aql" being taken
from .paths import PACKAGE_DIR, write_atomically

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


def code_of(text: str) -> str:
    """A module's code without its prose: its syntax tree written out by :func:`_written`, which
    drops every statement that is a bare string (a docstring, wherever it stands), and knows
    nothing of line numbers or comments, which the tree does not hold."""
    return _written(ast.parse(text))


def _written(node) -> str:
    """A syntax tree as text, the same on every Python that parses it alike: each node's type
    and its fields by name, leaving out the empty and None ones (which Python 3.12 and 3.13 add
    or drop from ``ast.dump``'s text), and statements that do nothing (a bare string, ``pass``)."""
    if isinstance(node, ast.AST):
        fields = []
        for name in node._fields:
            value = getattr(node, name, None)
            if isinstance(value, list):
                value = [v for v in value if not (_is_docstring(v) or isinstance(v, ast.Pass))]
            if value is None or value == []:
                continue
            fields.append(f"{name}={_written(value)}")
        return f"{type(node).__name__}({', '.join(fields)})"
    if isinstance(node, list):
        return "[" + ", ".join(_written(v) for v in node) + "]"
    return repr(node)


def _is_docstring(statement) -> bool:
    """A statement that is a string alone: it computes nothing (a docstring or an attribute's)."""
    return (isinstance(statement, ast.Expr) and isinstance(statement.value, ast.Constant)
            and isinstance(statement.value.value, str))


def source_fingerprint(names) -> str:
    """The sha256 of the named modules of the package (paths relative to it,
    ``learners/protocol.py``): each one's path and :func:`code_of` its text."""
    digest = hashlib.sha256()
    for name in names:
        data = code_of((PACKAGE_DIR / name).read_text(encoding="utf-8")).encode()
        for part in (name.encode(), data):
            digest.update(len(part).to_bytes(8, "little") + part)
    return digest.hexdigest()


def package_files() -> list[str]:
    """Every module of the package, sorted. Its maps are inputs, not code (a run's key holds its
    map's text; the inference notebook rewrites ``maps/consistent/``), and its notebooks are
    their own files."""
    names = (p.relative_to(PACKAGE_DIR) for p in PACKAGE_DIR.rglob("*.py"))
    return sorted(n.as_posix() for n in names if not {"__pycache__", "_notebooks"} & set(n.parts))


@lru_cache(maxsize=1)
def code_fingerprint() -> str:
    """:func:`source_fingerprint` of :func:`package_files`, as this process first read them: the
    code a data file was computed by."""
    return source_fingerprint(package_files())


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
    """Write ``<data_path minus suffix>.json`` with the parameters, versions and code fingerprint;
    never over a file that is not this data file's sidecar (:func:`check_sidecar_free`)."""
    data_path = Path(data_path)
    sidecar = check_sidecar_free(data_path)
    record = {
        "data": data_path.name,
        "parameters": parameters,
        "versions": package_versions(),
        "code_fingerprint": code_fingerprint(),
    }
    with write_atomically(sidecar) as temporary:  # whole or absent, no temporary left behind
        temporary.write_text(json.dumps(record, indent=2, sort_keys=True, default=str) + "\n")
    return sidecar
