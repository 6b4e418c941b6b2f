"""Where numba keeps compiled code: a cache folder keyed by the source of the compiled modules.

numba's own cache notices a change to a function's file, but not to the
functions it inlines from other files: after an edit to
``learners/equations.py``, the cached loop of ``learners/protocol.py`` would
still run the old equations. So the cache lives in a folder named by a hash
of every compiled module's source; any edit starts a fresh folder. Every
compiled module imports this one before its first ``@njit``, which is what
makes the setting take effect.

The folder is ``aql-numba-HASH/`` under :data:`aql.paths.CACHE_DIR` (``$NUMBA_CACHE_DIR`` if
set; see :mod:`aql.paths` for the default). What numba caches there is compiled
code that every run loads and executes: whoever can write to the folder can
run code in every sweep, so only the account that installs and runs aql
should be able to write to it (never a shared folder such as ``/tmp``).
:func:`without_unused_imports` is how aql's commands load that cache quickly:
without the modules numba imports on its first load for features aql's loop
does not use.
"""

from __future__ import annotations

import hashlib
import sys
from contextlib import contextmanager

import numba

from .paths import CACHE_DIR, PACKAGE_DIR
COMPILED_MODULES = ("config", "learners/equations", "world/transitions", "learners/protocol")


def source_fingerprint(modules=COMPILED_MODULES) -> str:
    """A hash of the named modules' source files."""
    digest = hashlib.sha256()
    for name in modules:
        digest.update((PACKAGE_DIR / f"{name}.py").read_bytes())
    return digest.hexdigest()


numba.config.CACHE_DIR = str(CACHE_DIR / f"aql-numba-{source_fingerprint()[:16]}")


# What numba imports on its first compile or cache load only to offer features aql's compiled code
# does not use: scipy.linalg (0.3 s) for np.dot and np.linalg, cffi (its C parser, 0.03 s) for
# calling cffi functions.
UNUSED_BY_AQL = ("scipy.linalg", "cffi")


class _RefuseUnused:
    """A finder that makes importing :data:`UNUSED_BY_AQL` fail (:func:`without_unused_imports`)."""

    def find_spec(self, name, path=None, target=None):
        if any(name == refused or name.startswith(refused + ".") for refused in UNUSED_BY_AQL):
            raise ModuleNotFoundError(f"{name}: not imported while aql loads its compiled code",
                                      name=name)
        return None


@contextmanager
def without_unused_imports():
    """Load numba's lowering registries without the imports of :data:`UNUSED_BY_AQL`.

    Inside this context those imports fail at once, so numba records for the
    rest of the process that it has no BLAS and no cffi: a later ``@njit``
    function of ``np.dot`` or of a cffi function would not compile there
    (scipy and cffi themselves import normally once the context ends). So only
    aql's commands use it, in a process that compiles nothing of anyone
    else's; a process where numba's registries or those modules already loaded
    is left as it is.
    """
    if "numba.np.arraymath" in sys.modules or any(name in sys.modules for name in UNUSED_BY_AQL):
        yield
        return
    refuse = _RefuseUnused()
    sys.meta_path.insert(0, refuse)
    try:
        yield
    finally:
        sys.meta_path.remove(refuse)
