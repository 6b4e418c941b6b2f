"""Shared maps and helpers for the aql test suite.

Helpers are offered as fixtures (the tests folder is not a package). The
helper that turns a run record into named arrays is kept as source text too,
so that subprocesses (NUMBA_DISABLE_JIT, a fresh interpreter) run the very
same code.
"""

from __future__ import annotations

import os
import subprocess
import sys
from collections import deque
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

# 3 rows x 4 columns, top row first: S bottom-left (state 0), G top-right (state 11),
# fail cells at (row 1, col 1) = state 5 and (row 2, col 2) = state 10.
TINY_MAP = """\
# a tiny test map
..FG
.F..
S...
"""

# 5 x 5, no fail cell at all.
OPEN_MAP = """\
....G
.....
.....
.....
S....
"""

RECORD_ARRAYS_SOURCE = '''
import dataclasses
import numpy as np

def record_arrays(record, prefix=""):
    """Every array of a RunRecord (and every column of its trace) by name."""
    arrays = {}
    for f in dataclasses.fields(record):
        value = getattr(record, f.name)
        if isinstance(value, np.ndarray):
            arrays[prefix + f.name] = value
    arrays[prefix + "trace_overflow"] = np.array(record.trace_overflow)
    if record.trace is not None:
        for column in record.trace.columns:
            arrays[prefix + "trace_" + column] = record.trace[column].to_numpy()
    return arrays

def arrays_digest(arrays):
    import hashlib
    h = hashlib.sha256()
    for name in sorted(arrays):
        a = np.ascontiguousarray(arrays[name])
        h.update(name.encode()); h.update(str(a.dtype).encode()); h.update(str(a.shape).encode())
        h.update(a.tobytes())
    return h.hexdigest()
'''

_namespace: dict = {}
exec(RECORD_ARRAYS_SOURCE, _namespace)
record_arrays_impl = _namespace["record_arrays"]
arrays_digest_impl = _namespace["arrays_digest"]


def bfs_shortest(cells_top_first: list[str]) -> int | None:
    """Fewest moves from S to any G avoiding F, on rows given top row first (written for the tests)."""
    height, width = len(cells_top_first), len(cells_top_first[0])
    start = next((r, c) for r in range(height) for c in range(width) if cells_top_first[r][c] == "S")
    seen = {start: 0}
    todo = deque([start])
    while todo:
        r, c = todo.popleft()
        if cells_top_first[r][c] == "G":
            return seen[(r, c)]
        for dr, dc in ((0, 1), (0, -1), (1, 0), (-1, 0)):
            nr, nc = r + dr, c + dc
            if 0 <= nr < height and 0 <= nc < width and (nr, nc) not in seen \
                    and cells_top_first[nr][nc] != "F":
                seen[(nr, nc)] = seen[(r, c)] + 1
                todo.append((nr, nc))
    return None


def grid_rows(text: str) -> list[str]:
    return [line for line in text.splitlines() if line.strip() and not line.startswith("#")]


@pytest.fixture(scope="session")
def tiny_text():
    return TINY_MAP


@pytest.fixture(scope="session")
def open_text():
    return OPEN_MAP


@pytest.fixture(scope="session")
def tiny_grid():
    import aql
    return aql.parse_map(TINY_MAP, "<tiny>")


@pytest.fixture(scope="session")
def open_grid():
    import aql
    return aql.parse_map(OPEN_MAP, "<open>")


@pytest.fixture(scope="session")
def record_arrays():
    return record_arrays_impl


@pytest.fixture(scope="session")
def arrays_digest():
    return arrays_digest_impl


@pytest.fixture(scope="session")
def record_arrays_source():
    return RECORD_ARRAYS_SOURCE


@pytest.fixture(scope="session")
def shortest():
    """Independent BFS on map text (comments allowed)."""
    return lambda text: bfs_shortest(grid_rows(text))


@pytest.fixture(scope="session")
def run_python():
    """Run ``python -c code`` in a fresh interpreter from the project root; return the result."""

    def run(code: str, extra_env: dict | None = None, timeout: float = 120):
        env = dict(os.environ)
        env.pop("NUMBA_DISABLE_JIT", None)
        env.update(extra_env or {})
        result = subprocess.run(
            [sys.executable, "-c", code], cwd=ROOT, env=env, capture_output=True, text=True,
            timeout=timeout,
        )
        assert result.returncode == 0, result.stderr
        return result

    return run
