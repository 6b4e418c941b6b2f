"""aql: a reproduction of Park, Kim & Park (2008), Accelerated Q-learning for fail state and action spaces.

The names below load on first use, so ``import aql`` is quick (it imports
neither numpy nor numba nor Gymnasium) and a command started with ``python -m
aql`` can turn Ctrl-C during its imports into one line. Importing aql
registers ``aql/FailGrid-v0`` with Gymnasium by its entry-point string, now if
Gymnasium is imported, else when it is (:mod:`aql.world.registration`).
"""

from __future__ import annotations

import importlib

from .world.registration import register_when_gymnasium_loads

_EXPORTS = {
    "Config": "aql.config", "ConfigError": "aql.config",
    "ALGORITHMS": "aql.config", "PAPER_TRACKED_PAIRS": "aql.config",
    "RunRecord": "aql.learners.record", "generators": "aql.learners.record",
    "run": "aql.api", "run_seeds": "aql.api",
    "GridMap": "aql.world.grid", "MapError": "aql.world.grid", "load_map": "aql.world.grid",
    "parse_map": "aql.world.grid",
    "World": "aql.world.transitions", "build_world": "aql.world.transitions",
}
__all__ = sorted(_EXPORTS)


def __getattr__(name: str):
    if name in _EXPORTS:
        return getattr(importlib.import_module(_EXPORTS[name]), name)
    raise AttributeError(f"module 'aql' has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(_EXPORTS))


register_when_gymnasium_loads()
