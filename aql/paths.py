"""Every path the project writes or reads, built from one root.

The root is ``$AQL_HOME`` when set. Otherwise, in the repository's checkout (the package next to
its ``pyproject.toml``, as ``pip install -e .`` leaves it) it is the checkout, from any working
directory; in an installed copy (``pip install aql-park2008``) it is the working directory, so
data, figures, executed notebooks, sweep stores and numba's cache never land in site-packages.
Notebooks and scripts therefore run from any working directory. Sweep stores (large, not
committed) go under ``build/sweeps/`` or ``$AQL_STORE``.
"""

import os
from pathlib import Path

PACKAGE_DIR = Path(__file__).resolve().parent
CHECKOUT = PACKAGE_DIR.parent if (PACKAGE_DIR.parent / "pyproject.toml").is_file() \
    and (PACKAGE_DIR.parent / "notebooks").is_dir() else None  # None: an installed copy
ROOT = Path(os.environ["AQL_HOME"]).expanduser().resolve() if os.environ.get("AQL_HOME") \
    else CHECKOUT or Path.cwd().resolve()
MAPS_DIR = PACKAGE_DIR / "maps"
PAPER_MAP = MAPS_DIR / "fig3_reconstruction.txt"
DATA_DIR = ROOT / "data"
SWEEPS_DIR = DATA_DIR / "sweeps"  # the studies' specs and their committed tables
FIGURES_DIR = ROOT / "figures"
NOTEBOOKS_DIR = ROOT / "notebooks"  # where executed notebooks go
# The notebooks as written: the checkout's own, or the copies an installed package carries.
NOTEBOOK_SOURCES = CHECKOUT / "notebooks" if CHECKOUT else PACKAGE_DIR / "_notebooks"
STORE_DIR = Path(os.environ.get("AQL_STORE") or ROOT / "build" / "sweeps")
# numba's compiled code: beside the package in a checkout (as before), under the root otherwise.
CACHE_DIR = Path(os.environ.get("NUMBA_CACHE_DIR")
                 or (PACKAGE_DIR / "__pycache__" if CHECKOUT else ROOT / "build" / "numba-cache"))


class UnreadableFile(ValueError):
    """A path that is not a regular file, or larger than what may be read of it."""


def read_text_file(path: Path, limit: int, what: str) -> str:
    """The UTF-8 text of ``path``, refused (:class:`UnreadableFile`, one line naming ``what``)
    before anything is read if it is not a regular file (a device such as /dev/zero or a FIFO
    would be read forever, or block), or if it holds more than ``limit`` bytes. FileNotFoundError,
    other OSErrors and UnicodeDecodeError go to the caller."""
    path = Path(path)
    if path.exists() and not path.is_file():
        kind = "a folder" if path.is_dir() else "not a regular file (a device, FIFO or socket)"
        raise UnreadableFile(f"{path}: is {kind}, not a {what}")
    with open(path, "rb") as handle:
        data = handle.read(limit + 1)
    if len(data) > limit:
        raise UnreadableFile(f"{path}: larger than {limit // 2**20} MiB, more than a {what} "
                             "can be")
    return data.decode("utf-8")
