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


# Writing a file whole or not at all: its bytes go to a temporary name beside it (the same
# folder, so the rename is atomic), which is then renamed over it. The temporary is named
# '.NAME.tmp-PID' (:func:`temporary_name`): hidden, and with the pid of the process that
# writes it, so that a later run can tell a temporary a killed process left (kill -9, a power
# cut) from one a running process is still writing (:func:`process_alive`).

def temporary_name(path: Path) -> Path:
    """Where ``path`` is written before it is renamed into place: ``.NAME.tmp-PID`` beside it
    (:func:`aql.runs.store.remove_stale_temporaries` knows the pattern)."""
    path = Path(path)
    return path.with_name(f".{path.name}.tmp-{os.getpid()}")


class write_atomically:
    """Write ``path`` whole or not at all: ``with write_atomically(path) as temporary:`` gives
    the temporary path to write the new bytes to (:func:`temporary_name`, unless ``temporary``
    names another); when the block ends normally it is renamed over ``path`` (``os.replace``),
    so ``path`` is either as it was or whole. The temporary never outlives the block: it is
    removed when the block raises (an OSError such as a full disk, a KeyboardInterrupt,
    anything) or the rename fails, and the exception propagates unchanged. Whatever writes the
    temporary must have closed it by the end of the block.

    A writer whose file is written over many calls (not one block) keeps the object and ends it
    with :meth:`place` (the rename) or :meth:`discard` (the removal) instead."""

    def __init__(self, path: Path, temporary: Path | None = None):
        self.path = Path(path)
        self.temporary = temporary_name(self.path) if temporary is None else Path(temporary)

    def __enter__(self) -> Path:
        return self.temporary

    def __exit__(self, kind, error, traceback) -> bool:
        if kind is None:
            self.place()
        else:
            self.discard()
        return False  # an exception of the block propagates

    def place(self) -> None:
        """Rename the temporary over ``path``; the temporary is gone either way."""
        try:
            os.replace(self.temporary, self.path)
        finally:
            self.discard()

    def discard(self) -> None:
        """Remove the temporary (if it is there); ``path`` is left as it was."""
        self.temporary.unlink(missing_ok=True)


def process_alive(pid: int) -> bool:
    """Whether ``pid`` is a running process other than this one (a temporary named with this
    process's own pid is an earlier process's that had the same pid, or this one's own, which
    the caller knows about). No pid at all (0, negative, too large) is not one; another user's
    process is. Off POSIX every pid counts as running (``os.kill(pid, 0)`` would end the
    process on Windows), so a temporary is then never taken for a dead process's."""
    if os.name != "posix":
        return True
    if pid <= 0 or pid == os.getpid():
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's process
        return True
    except (OverflowError, OSError):  # not a pid at all
        return False
    return True
