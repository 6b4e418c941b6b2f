"""Where numba keeps compiled code: a cache folder keyed by the source of the compiled modules.

numba's own cache notices a change to a function's file, but not to the
functions it inlines from other files: after an edit to
``learners/equations.py``, the cached loop of ``learners/protocol.py`` would
still run the old equations. So the cache lives in a folder named by a hash
of every compiled module's source; any edit starts a fresh folder. Every
compiled module imports this one before its first ``@njit``, which is what
makes the setting take effect.

The folder is ``aql/__pycache__/aql-numba-HASH/`` in the installed package,
or under ``$NUMBA_CACHE_DIR`` if set. What numba caches there is compiled
code that every run loads and executes: whoever can write to the folder can
run code in every sweep, so only the account that installs and runs aql
should be able to write to it (never a shared folder such as ``/tmp``).
"""

from __future__ import annotations

import hashlib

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
