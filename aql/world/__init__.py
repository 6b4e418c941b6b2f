"""The world: the paper's grid (map files, numbering, paths) and the arrays the learners run on."""

from .grid import GridMap, MapError, load_map, parse_map
from .transitions import World, build_world

__all__ = ["GridMap", "MapError", "World", "build_world", "load_map", "parse_map"]
