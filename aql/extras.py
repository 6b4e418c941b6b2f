"""The optional parts of aql and the extra that installs each (pyproject.toml).

``pip install aql-park2008`` gives the command line; ``aql reproduce`` needs the ``notebooks``
extra, Gymnasium worlds the ``gym`` extra, ``aql sweep --scheduler`` the ``dask`` extra. A missing
one is named in one line: :func:`missing_extra` turns the ``ModuleNotFoundError`` into it.
"""

from __future__ import annotations

DISTRIBUTION = "aql-park2008"
EXTRAS = {
    "papermill": "notebooks", "nbformat": "notebooks", "ipykernel": "notebooks",
    "IPython": "notebooks", "jupyter_client": "notebooks",
    "gymnasium": "gym",
    "dask": "dask", "distributed": "dask",
}


def missing_extra(error: ModuleNotFoundError) -> str | None:
    """One line naming the extra that provides the module ``error`` misses; None if none does."""
    top = (error.name or "").partition(".")[0]
    extra = EXTRAS.get(top)
    if extra is None:
        return None
    return (f"this needs the '{extra}' extra (no module named {top!r}): "
            f"pip install '{DISTRIBUTION}[{extra}]'")


def require(*modules: str) -> None:
    """Raise ``ModuleNotFoundError`` for the first of ``modules`` that is not installed."""
    from importlib.util import find_spec

    for name in modules:
        if find_spec(name) is None:
            raise ModuleNotFoundError(f"No module named {name!r}", name=name)
