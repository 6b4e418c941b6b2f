"""aql: a reproduction of Park, Kim & Park (2008), Accelerated Q-learning for fail state and action spaces."""

from . import jit  # noqa: F401  (first: sets numba's cache folder before anything compiles)
from .config import Config, ConfigError
from .runs.experiment import ALGORITHMS, PAPER_TRACKED_PAIRS, RunRecord, generators, run, run_seeds
from .world.grid import GridMap, MapError, load_map, parse_map
from .world.transitions import World, build_world

__all__ = [
    "ALGORITHMS", "PAPER_TRACKED_PAIRS", "Config", "ConfigError", "GridMap", "MapError",
    "RunRecord", "World", "build_world", "generators", "load_map", "parse_map", "run", "run_seeds",
]
