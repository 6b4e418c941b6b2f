"""A sweep spec: which maps, readings, algorithms and seeds to run, read from YAML and checked.

A spec (``data/sweeps/*.yaml`` holds the ones behind the notebooks)::

    name: readings_reconstruction      # a label (default: the file's name)
    description: ...                   # free text
    maps:                              # at least one; each entry one of
      - fig3_reconstruction            #   a map shipped in aql/maps (its name), or a
      - ../maps/variant.txt            #   map file, relative to the spec's folder
      - {glob: "generated/*.txt"}      #   every file a glob (relative, sorted) matches
      - {generate: {count: 50, root_seed: 7, families: [walls, mixed]}}  # aql.world.mapgen
      - {generate: {count: 50, root_seed: 7, only: [walls_003, mixed_041]}}  # just these of them
      - {gym: {id: FrozenLake-v1, kwargs: {map_name: 8x8}}}  # aql.world.external.world_from_spec
      - {map: fig3_reconstruction, options: {greedy_rollouts: 10}}  # any entry may fix options
                                       # for its own runs (they override readings and options)
    algorithms: [ql, aql]              # Table I, Table II
    seeds: 0-199                       # "A-B", a list, or {first: 0, count: 200}
    root_seed: 2008
    episodes: 500
    readings:                          # optional: named sets of options, run one after another
      - {name: default}
      - {name: "#3 fail does not end the episode", fail_ends_episode: false}
    options:                           # any aql.Config field; a list is swept: the Cartesian
      q_normal_on_fail: [false, true]  # product of every list, within each reading
    record_episodes: [greedy_steps]    # per-episode arrays to keep (aql.learners.record.EPISODE_ARRAYS)
    track: [[394, 1], [67, 1]]         # pairs whose updates are counted (default: Fig. 5's four)
    batch_seeds: 50                    # seeds per task (a task is the unit of work and of storage)

An unknown key, a key given twice, a value of the wrong type, an empty list
(an empty grid), a Config value out of range, or a sweep beyond the limits
below (:data:`MAX_SEEDS`, :data:`SEED_LIMIT`, :data:`MAX_GRID_POINTS`,
:data:`MAX_TASKS`, :data:`MAX_GENERATED_MAPS`; counted before any map is
generated or any point planned) is rejected before anything runs, with a
message naming the key. :func:`load_spec` reads a file, :func:`parse_spec` a dict.

A Gymnasium world's own rules override the readings for it: CliffWalking's
cliff sends the agent back to the start without ending the episode, so its
runs have ``fail_ends_episode`` false (METHOD.md #3's alternative) whatever
the reading says; the table's option columns show what its runs used.
"""

from __future__ import annotations

import glob as globbing
import hashlib
import itertools
import json
from dataclasses import dataclass, field, replace
from functools import cached_property, lru_cache
from pathlib import Path
from typing import Any

from ..config import ALGORITHMS, DEFAULT_ROOT_SEED, Config, ConfigError
from ..paths import MAPS_DIR, UnreadableFile, read_text_file


class SpecError(ValueError):
    """A sweep spec that cannot be run; the message names the file and the key."""


# Documented limits (README, "Limits"), checked before anything is planned or generated.
SEED_LIMIT = 2**63  # seeds and root seeds are below it: Parquet's int64 holds every one
MAX_SEEDS = 1_000_000  # seeds of one spec or --seeds
MAX_GRID_POINTS = 10_000  # worlds x readings x option combinations x algorithms
MAX_TASKS = 100_000  # grid points x batches of seeds (the manifest lists every one)
MAX_GENERATED_MAPS = 10_000  # maps per family of a generate: block (or aql maps generate)
MAX_EPISODES = 1_000_000  # training episodes per run
SPEC_FILE_LIMIT = 2**20  # bytes of a spec file (the largest committed spec is 16 kB)
MAX_SPEC_DEPTH = 32  # levels of nested lists and mappings in a spec (the committed ones use 6)

KEYS = {
    "name": "a label for the sweep",
    "description": "free text",
    "maps": "the worlds to run on (a list)",
    "algorithms": "ql and/or aql (a list)",
    "seeds": "'A-B', a list of seeds, or {first, count}",
    "root_seed": "the root of every seed's streams",
    "episodes": "training episodes per run",
    "readings": "named sets of Config options (a list of mappings with 'name')",
    "options": "Config options; a list value is swept",
    "record_episodes": "per-episode arrays to keep (a list)",
    "track": "pairs (paper numbering) whose updates to count, e.g. [[394, 1]]",
    "batch_seeds": "seeds per task",
}


def parse_seeds(value, where: str = "seeds") -> list[int]:
    """'A-B' (inclusive), 'a,b,c' (each part a seed or a range: 'a,b-c'), a list of ints, or
    {first, count}: non-negative, below :data:`SEED_LIMIT`, no repeats, at most
    :data:`MAX_SEEDS` (counted before any list is made)."""
    if isinstance(value, dict):
        unknown = sorted(set(value) - {"first", "count"})
        if unknown:
            raise SpecError(f"{where}: unknown key {unknown[0]!r} (known: first, count)")
        first, count = value.get("first", 0), value.get("count")
        if not _is_int(first) or not _is_int(count) or first < 0 or count < 1:
            raise SpecError(f"{where}: first must be an integer >= 0 and count >= 1, got {value}")
        return _seed_range(first, first + count - 1, where)
    if isinstance(value, list):
        seeds = value
    elif isinstance(value, str):
        text = value.strip()
        try:  # each comma-separated part an integer or a range A-B (format_seeds' output)
            parts = [tuple(int(end) for end in part.split("-")) for part in text.split(",")]
        except ValueError:
            raise SpecError(f"{where}: {text!r}: expected a range A-B or a comma list of "
                            "integers and ranges") from None
        for part in parts:
            if len(part) > 2:
                raise SpecError(f"{where}: {text!r}: expected a range A-B or a comma list of "
                                "integers and ranges")
            if len(part) == 2 and (part[0] < 0 or part[1] < part[0]):
                raise SpecError(f"{where}: {part[0]}-{part[1]}: a range A-B needs 0 <= A <= B")
        if len(parts) == 1 and len(parts[0]) == 2:
            return _seed_range(*parts[0], where)
        count = sum(part[-1] - part[0] + 1 for part in parts)  # counted before any list is made
        if count > MAX_SEEDS:
            raise SpecError(f"{where}: {count:,} seeds; at most {MAX_SEEDS:,} per sweep")
        seeds = [seed for part in parts for seed in range(part[0], part[-1] + 1)]
    elif _is_int(value):
        seeds = [value]
    else:
        raise SpecError(f"{where}: expected 'A-B', a list or {{first, count}}, got {value!r}")
    if not seeds:
        raise SpecError(f"{where}: no seeds (an empty list)")
    if len(seeds) > MAX_SEEDS:
        raise SpecError(f"{where}: {len(seeds)} seeds; at most {MAX_SEEDS:,} per sweep")
    if not all(_is_int(s) and s >= 0 for s in seeds):
        raise SpecError(f"{where}: seeds must be non-negative integers, got {seeds!r}")
    if max(seeds) >= SEED_LIMIT:
        raise SpecError(f"{where}: seed {max(seeds)} is too large; seeds must be below 2**63")
    if len(set(seeds)) != len(seeds):
        raise SpecError(f"{where}: a seed is repeated")
    return [int(s) for s in seeds]


def format_seeds(seeds) -> str:
    """The seeds as :func:`parse_seeds` reads them back, in their order: each run of consecutive
    ascending seeds as a range, ``[0, ..., 999]`` -> ``"0-999"``, ``[0, 1, 2, 7, 9, 10]`` ->
    ``"0-2,7,9-10"``."""
    parts = []
    seeds = [int(seed) for seed in seeds]
    i = 0
    while i < len(seeds):
        j = i
        while j + 1 < len(seeds) and seeds[j + 1] == seeds[j] + 1:
            j += 1
        parts.append(str(seeds[i]) if j == i else f"{seeds[i]}-{seeds[j]}")
        i = j + 1
    return ",".join(parts)


def _seed_range(first: int, last: int, where: str) -> list[int]:
    """Seeds first..last, refused before the list is made if too many or too large."""
    if last - first + 1 > MAX_SEEDS:
        raise SpecError(f"{where}: {last - first + 1:,} seeds ({first}-{last}); at most "
                        f"{MAX_SEEDS:,} per sweep")
    if last >= SEED_LIMIT:
        raise SpecError(f"{where}: seed {last} is too large; seeds must be below 2**63")
    return list(range(first, last + 1))


def check_root_seed(value, where: str = "root_seed") -> int:
    """A root seed: an integer in [0, 2**63), or SpecError naming ``where``."""
    if not _is_int(value) or value < 0:
        raise SpecError(f"{where}: expected an integer >= 0, got {value!r}")
    if value >= SEED_LIMIT:
        raise SpecError(f"{where}: {value} is too large; a root seed must be below 2**63")
    return int(value)


def _is_int(value) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


# --- the worlds -------------------------------------------------------------------------

@dataclass(frozen=True)
class MapSource:
    """A grid map: its text is what identifies it (the name is a label)."""

    name: str
    text: str
    family: str = ""  # the generator's family, for generated maps
    path: str = ""  # where it was read from, if a file
    fixed: tuple = ()  # (option, value) pairs the spec fixes for this map's runs

    @property
    def sha(self) -> str:
        return hashlib.sha256(self.text.encode()).hexdigest()[:12]

    def key_data(self) -> dict:
        return {"kind": "map", "text": self.text}

    @cached_property
    def n_states(self) -> int:
        return self.grid().n_states

    @cached_property
    def optimum(self) -> int:
        """The shortest fail-free path from S to a goal (actions)."""
        from ..world.grid import shortest_path_length

        return int(shortest_path_length(self.grid()))

    def grid(self):
        """The parsed map (parsed once per text: parsing checks that a goal can be reached, a
        breadth-first search that ``aql run`` would otherwise pay four times)."""
        return _parsed_map(self.text, self.path or self.name)

    def runner(self, algorithm, config, root_seed, tracked_pairs):
        """``run(seed) -> RunRecord`` for many seeds of one config: the world is built once."""
        from ..world.transitions import build_world
        from .experiment import run_in_world, warn_if_cap_below_path

        grid = self.grid()
        warn_if_cap_below_path(grid, config)
        world = build_world(grid, config.slip, config.slip_model)
        return lambda seed: run_in_world(algorithm, seed, config, world, grid.source, root_seed,
                                         tracked_pairs)


@lru_cache(maxsize=256)
def _parsed_map(text: str, source: str):
    from ..world.grid import parse_map

    return parse_map(text, source)


@dataclass(frozen=True)
class GymSource:
    """A Gymnasium environment with a transition table (FrozenLake, CliffWalking)."""

    name: str
    env_id: str
    kwargs: tuple = ()  # sorted (key, value) pairs
    family: str = "gymnasium"
    path: str = ""
    fixed: tuple = ()  # (option, value) pairs the spec fixes for this world's runs

    @property
    def sha(self) -> str:
        return hashlib.sha256(json.dumps(self.key_data(), sort_keys=True).encode()).hexdigest()[:12]

    def key_data(self) -> dict:
        return {"kind": "gym", "id": self.env_id, "kwargs": [list(kv) for kv in self.kwargs]}

    @cached_property
    def n_states(self) -> int:
        return int(self.world().valid.shape[0])

    @cached_property
    def optimum(self) -> int:
        """The fewest actions from the start into a goal along transitions that can happen and
        are no failures (-1 if none): what a greedy run can at best achieve."""
        from ..world.transitions import shortest_world_path

        return shortest_world_path(self.world())

    def external(self):
        from ..world.external import world_from_spec

        return world_from_spec(self.env_id, dict(self.kwargs))

    def world(self):
        return self.external().world

    @cached_property
    def conventions(self) -> dict:
        """The options the environment's own rules fix (CliffWalking: its cliff does not end the
        episode, METHOD.md #3's alternative): they override a spec's readings for this world."""
        return dict(self.external().config_changes)

    def check(self, config: Config) -> None:
        """Refuse a config that asks for a slip (the table has its own transitions) or that
        contradicts the environment's conventions."""
        if config.slip != 0.0:
            raise ConfigError(f"{self.name}: slip applies to grid maps; a Gymnasium world has "
                              "its own transitions")
        for name, value in self.conventions.items():
            if getattr(config, name) != value:
                raise ConfigError(f"{self.name} needs {name}={value}")

    def runner(self, algorithm, config, root_seed, tracked_pairs):
        """``run(seed) -> RunRecord`` for many seeds of one config: the world is built once."""
        from .experiment import run_in_world

        self.check(config)
        world = self.world()
        return lambda seed: run_in_world(algorithm, seed, config, world, self.name, root_seed,
                                         tracked_pairs)


def _header_family(text: str) -> str:
    """The ``# family: NAME`` line of a generated map's header, if any."""
    for line in text.splitlines():
        stripped = line.strip()
        if not stripped.startswith("#"):
            break
        key, _, value = stripped.lstrip("#").partition(":")
        if key.strip() == "family":
            return value.strip()
    return ""


def _read_map(path: Path, where: str) -> MapSource:
    from ..world.grid import MapError, load_map

    try:
        grid = load_map(path)
    except MapError as error:
        raise SpecError(f"{where}: {error}") from None
    text = path.read_text(encoding="utf-8")
    return MapSource(path.stem, grid.to_text(), _header_family(text), str(path))


def resolve_maps(entries, base: Path, where: str = "maps") -> list:
    """The spec's ``maps`` list as world sources, in order; names must be unique, except that
    one map may be listed again with other fixed ``options`` (its rows then differ in them)."""
    if not isinstance(entries, list) or not entries:
        raise SpecError(f"{where}: expected a non-empty list of maps")
    sources = []
    for i, entry in enumerate(entries):
        here = f"{where}[{i}]"
        fixed = ()
        if isinstance(entry, dict) and "options" in entry:
            options = entry["options"]
            if not isinstance(options, dict):
                raise SpecError(f"{here}.options: expected a mapping of Config options")
            for name, value in options.items():
                if isinstance(value, list):
                    raise SpecError(f"{here}.options.{name}: a map fixes one value; sweep lists "
                                    "in the spec's options")
                _option_values(name, value, f"{here}.options")
            fixed = tuple(sorted(options.items()))
            entry = {k: v for k, v in entry.items() if k != "options"}
        found = _entry_sources(entry, base, here)
        sources += [replace(source, fixed=fixed) for source in found]
    # a map may appear twice only under different fixed options, so that its rows differ
    names = [(s.name, s.fixed) for s in sources]
    repeated = sorted({n for n, f in names if names.count((n, f)) > 1})
    if repeated:
        raise SpecError(f"{where}: two maps are named {repeated[0]!r} with the same options; "
                        "names must be unique")
    return sources


def _entry_sources(entry, base: Path, here: str) -> list:
    """The sources of one entry of ``maps`` (without its ``options``)."""
    if isinstance(entry, dict) and len(entry) == 1 and "map" in entry:
        entry = entry["map"]
        if not isinstance(entry, str):
            raise SpecError(f"{here}.map: expected a map name or path, got {entry!r}")
    if isinstance(entry, str):
        path = base / entry
        builtin = MAPS_DIR / f"{entry}.txt"
        if path.is_file():
            return [_read_map(path, here)]
        if "/" not in entry and builtin.is_file():
            return [_read_map(builtin, here)]
        raise SpecError(f"{here}: no map file {path} and no built-in map {entry!r} "
                        f"(built-in: {', '.join(p.stem for p in sorted(MAPS_DIR.glob('*.txt')))})")
    if isinstance(entry, dict) and len(entry) == 1 and "glob" in entry:
        pattern = entry["glob"]
        if not isinstance(pattern, str):
            raise SpecError(f"{here}.glob: expected a pattern (text), got {pattern!r}")
        matches = sorted(globbing.glob(str(base / pattern)))
        if not matches:
            raise SpecError(f"{here}.glob: {pattern!r} matches no file under {base}")
        return [_read_map(Path(m), here) for m in matches]
    if isinstance(entry, dict) and len(entry) == 1 and "generate" in entry:
        return _generated(entry["generate"], f"{here}.generate")
    if isinstance(entry, dict) and len(entry) == 1 and "gym" in entry:
        return [_gym(entry["gym"], f"{here}.gym")]
    raise SpecError(f"{here}: expected a map name or path, or one of {{map: ...}}, {{glob: ...}}, "
                    f"{{generate: ...}}, {{gym: ...}} (each may carry options); got {entry!r}")


def _generated(block, where: str) -> list[MapSource]:
    if not isinstance(block, dict):
        raise SpecError(f"{where}: expected a mapping with count, root_seed and families")
    unknown = sorted(set(block) - {"count", "root_seed", "families", "only"})
    if unknown:
        raise SpecError(f"{where}: unknown key {unknown[0]!r} (known: count, root_seed, families, only)")
    count, root_seed = block.get("count"), block.get("root_seed", 0)
    if not _is_int(count) or count < 1:
        raise SpecError(f"{where}.count: expected an integer >= 1, got {count!r}")
    if count > MAX_GENERATED_MAPS:
        raise SpecError(f"{where}.count: {count} maps per family; at most {MAX_GENERATED_MAPS:,}")
    check_root_seed(root_seed, f"{where}.root_seed")
    from ..world import mapgen

    families = block.get("families", list(mapgen.FAMILIES))
    if not isinstance(families, list) or not families:
        raise SpecError(f"{where}.families: expected a non-empty list of family names")
    for name in families:
        if name not in mapgen.FAMILIES:
            raise SpecError(f"{where}.families: unknown family {name!r} "
                            f"(known: {', '.join(mapgen.FAMILIES)})")
    only = block.get("only")
    if only is None:
        drawn = mapgen.generate(count, root_seed, families)
    else:
        drawn = [mapgen.generate_map(family, index, root_seed)
                 for family, index in _only_maps(only, count, families, f"{where}.only")]
    return [MapSource(f"{g.family}_{g.index:03d}", g.grid.to_text(), g.family, "generated")
            for g in drawn]


def _only_maps(only, count: int, families: list, where: str) -> list[tuple[str, int]]:
    """``only``: the names (``family_index``, e.g. walls_012) of the generated maps to keep, in
    the order :func:`aql.world.mapgen.generate` would draw them; each must be one it draws."""
    if not isinstance(only, list) or not only or not all(isinstance(n, str) for n in only):
        raise SpecError(f"{where}: expected a non-empty list of map names such as walls_012")
    order = {f"{family}_{index:03d}": (family, index)
             for family in families for index in range(count)}
    unknown = [name for name in only if name not in order]
    if unknown:
        raise SpecError(f"{where}: {unknown[0]!r} is not one of the maps this block draws "
                        f"({families[0]}_000 to {families[-1]}_{count - 1:03d})")
    if len(set(only)) != len(only):
        raise SpecError(f"{where}: a map is named twice")
    wanted = set(only)
    return [pair for name, pair in order.items() if name in wanted]


def _gym(block, where: str) -> GymSource:
    if not isinstance(block, dict) or "id" not in block:
        raise SpecError(f"{where}: expected a mapping with id (and kwargs, name)")
    unknown = sorted(set(block) - {"id", "kwargs", "name"})
    if unknown:
        raise SpecError(f"{where}: unknown key {unknown[0]!r} (known: id, kwargs, name)")
    kwargs = block.get("kwargs", {})
    if not isinstance(kwargs, dict):
        raise SpecError(f"{where}.kwargs: expected a mapping, got {kwargs!r}")
    frozen = tuple(sorted((k, tuple(v) if isinstance(v, list) else v) for k, v in kwargs.items()))
    source = GymSource(str(block.get("name", block["id"])), str(block["id"]), frozen)
    try:
        source.world()
    except Exception as error:  # noqa: BLE001 - any reason the env cannot be built
        raise SpecError(f"{where}: cannot build {block['id']}: {error}") from None
    return source


# --- the grid of runs ---------------------------------------------------------------------

@dataclass(frozen=True)
class Point:
    """One cell of the grid: a world, a reading (options), an algorithm."""

    source: Any  # MapSource or GymSource
    reading: str
    options: tuple  # sorted (name, value) pairs set by the spec
    config: Config
    algorithm: str


@dataclass(frozen=True)
class Task:
    """The unit of work and of storage: one world, config, algorithm and a batch of seeds."""

    source: Any
    config: Config  # canonical for the algorithm (options that cannot change it at default)
    algorithm: str
    seeds: tuple[int, ...]
    root_seed: int
    tracked_pairs: tuple[tuple[int, int], ...] | None
    record_episodes: tuple[str, ...]

    def key(self) -> str:
        blob = json.dumps({
            "world": self.source.key_data(), "config": _config_fields(self.config),
            "algorithm": self.algorithm, "seeds": list(self.seeds), "root_seed": self.root_seed,
            "tracked": None if self.tracked_pairs is None else [list(p) for p in self.tracked_pairs],
            "episodes": list(self.record_episodes), "code": result_code_fingerprint(),
        }, sort_keys=True)
        return hashlib.sha256(blob.encode()).hexdigest()[:24]


def _config_fields(config: Config) -> dict:
    """``dataclasses.asdict(config)`` (every field is a scalar), without its deep copies."""
    return {name: getattr(config, name) for name in _CONFIG_NAMES}


_CONFIG_NAMES = tuple(Config.names())


# The modules whose code decides what a task computes and what its partition holds (the world a
# Gymnasium id builds, the runner, the row, the Arrow columns): a change to what any computes (not
# to its docstrings or comments, aql.provenance.code_of) starts new partitions.
RESULT_MODULES = ("paper", "config", "learners/equations", "learners/protocol", "learners/record",
                  "learners/convergence", "world/grid", "world/transitions", "world/external",
                  "runs/experiment", "runs/records", "runs/arrow", "runs/spec", "runs/engine")


@lru_cache(maxsize=1)
def result_code_fingerprint() -> str:
    """The fingerprint of :data:`RESULT_MODULES` (:func:`aql.provenance.source_fingerprint`) as
    this process first read them, then kept: the code it runs, even if the files are edited
    while a sweep goes on. A worker forked from the client inherits the client's; a Dask worker
    computes its own, and refuses tasks if it differs."""
    from ..provenance import source_fingerprint

    return source_fingerprint([f"{name}.py" for name in RESULT_MODULES])


@dataclass(frozen=True)
class Spec:
    name: str
    description: str
    sources: tuple
    algorithms: tuple[str, ...]
    seeds: tuple[int, ...]
    root_seed: int
    readings: tuple[tuple[str, tuple], ...]  # (name, sorted (option, value) pairs)
    options: tuple[tuple[str, tuple], ...]  # (option, values swept)
    record_episodes: tuple[str, ...]
    tracked_pairs: tuple[tuple[int, int], ...] | None
    batch_seeds: int
    path: str = ""
    text: dict = field(default_factory=dict, compare=False)  # the spec as read

    def points(self) -> list[Point]:
        """Every (world, reading x option combination, algorithm), in a fixed order."""
        names = [name for name, _ in self.options]
        combos = list(itertools.product(*[values for _, values in self.options])) or [()]
        points = []
        for source in self.sources:
            for reading, fixed in self.readings:
                for combo in combos:
                    options = tuple(sorted(dict(fixed, **dict(zip(names, combo))).items()))
                    config = Config().replace(**{**dict(options), **dict(source.fixed),
                                                 **getattr(source, "conventions", {})})
                    for algorithm in self.algorithms:
                        points.append(Point(source, reading, options, config, algorithm))
        return points

    def tasks_of(self, point: Point) -> list[Task]:
        """The tasks of one point: its seeds in batches of ``batch_seeds``."""
        seeds = self.seeds
        config = point.config.canonical(point.algorithm)
        return [Task(point.source, config, point.algorithm,
                     tuple(seeds[i:i + self.batch_seeds]), self.root_seed, self.tracked_pairs,
                     self.record_episodes)
                for i in range(0, len(seeds), self.batch_seeds)]

    def replace(self, **changes) -> "Spec":
        """The same spec with some fields changed (e.g. ``seeds=range(20)``), checked again."""
        if "seeds" in changes:
            changes["seeds"] = tuple(parse_seeds(list(changes["seeds"])))
        return replace(self, **changes)


def _option_values(name, value, where):
    values = value if isinstance(value, list) else [value]
    if not values:
        raise SpecError(f"{where}.{name}: an empty list makes the grid empty")
    if name not in Config.names():
        raise SpecError(f"{where}.{name}: unknown option {name!r}; known: {', '.join(Config.names())}")
    checked = []
    for v in values:
        try:
            Config().replace(**{name: v})
        except ConfigError as error:
            if not _is_relation(name, str(error)):
                raise SpecError(f"{where}.{name}: {error}") from None
            # against another option (p_min below p_max): the check of every combination, with
            # the values the spec gives both, names them
        checked.append(v)
    if len(set(map(repr, checked))) != len(checked):
        raise SpecError(f"{where}.{name}: a value is repeated")
    return tuple(checked)


def _is_relation(name: str, message: str) -> bool:
    """Whether a ConfigError about ``name`` is about its relation to another option (it names
    one), which a value checked alone against the defaults cannot judge."""
    import re

    return any(re.search(rf"\b{other}\b", message) for other in Config.names() if other != name)


def parse_spec(data, path: str | Path | None = None) -> Spec:
    """Check a spec (a dict as read from YAML) and resolve its maps; :class:`SpecError` if bad."""
    label = str(path) if path else "<spec>"
    base = Path(path).parent if path else Path.cwd()
    try:
        return _parse(data, label, base, path)
    except SpecError as error:
        raise SpecError(f"{label}: {error}") from None


def _parse(data, label, base, path) -> Spec:
    if not isinstance(data, dict):
        raise SpecError("expected a mapping of keys (name, maps, algorithms, seeds, ...)")
    unknown = sorted(set(data) - set(KEYS))
    if unknown:
        raise SpecError(f"unknown key {unknown[0]!r} (known: {', '.join(KEYS)})")
    for key in ("maps", "algorithms", "seeds"):
        if key not in data:
            raise SpecError(f"missing key {key!r} ({KEYS[key]})")
    name = data.get("name", Path(path).stem if path else "sweep")
    if not isinstance(name, str) or not name or "/" in name:
        raise SpecError(f"name: expected a non-empty label without '/', got {name!r}")
    description = data.get("description", "")
    if not isinstance(description, str):
        raise SpecError(f"description: expected text, got {description!r}")

    algorithms = data["algorithms"]
    if isinstance(algorithms, str):
        algorithms = [algorithms]
    if not isinstance(algorithms, list) or not algorithms:
        raise SpecError("algorithms: expected a non-empty list of ql and/or aql")
    for a in algorithms:
        if a not in ALGORITHMS:
            raise SpecError(f"algorithms: unknown algorithm {a!r} (known: {', '.join(ALGORITHMS)})")
    if len(set(algorithms)) != len(algorithms):
        raise SpecError("algorithms: an algorithm is repeated")

    seeds = parse_seeds(data["seeds"])
    root_seed = check_root_seed(data.get("root_seed", DEFAULT_ROOT_SEED))
    batch = data.get("batch_seeds", 50)
    if not _is_int(batch) or batch < 1:
        raise SpecError(f"batch_seeds: expected an integer >= 1, got {batch!r}")

    options = data.get("options", {}) or {}
    if not isinstance(options, dict):
        raise SpecError(f"options: expected a mapping of Config options, got {options!r}")
    if "episodes" in data:
        if "episodes" in options:
            raise SpecError("episodes: given twice (as a key and in options)")
        options = dict(options, episodes=data["episodes"])
    swept = tuple((n, _option_values(n, v, "options")) for n, v in options.items())

    readings_data = data.get("readings", [{"name": "default"}])
    if not isinstance(readings_data, list) or not readings_data:
        raise SpecError("readings: expected a non-empty list of mappings, each with a name")
    readings = []
    for i, reading in enumerate(readings_data):
        where = f"readings[{i}]"
        if not isinstance(reading, dict) or not isinstance(reading.get("name"), str):
            raise SpecError(f"{where}: expected a mapping with a name (text), got {reading!r}")
        fixed = {k: v for k, v in reading.items() if k != "name"}
        for n, v in fixed.items():
            if isinstance(v, list):
                raise SpecError(f"{where}.{n}: a reading sets one value; sweep lists in options")
            _option_values(n, v, where)
            if n in options:
                raise SpecError(f"{where}.{n}: also set in options; set it in one place")
        readings.append((reading["name"], tuple(sorted(fixed.items()))))
    names = [r for r, _ in readings]
    if len(set(names)) != len(names):
        raise SpecError("readings: two readings have the same name")

    record = data.get("record_episodes", [])
    from ..learners.record import EPISODE_ARRAYS

    if not isinstance(record, list):
        raise SpecError(f"record_episodes: expected a list, got {record!r}")
    for r in record:
        if r not in EPISODE_ARRAYS:
            raise SpecError(f"record_episodes: unknown array {r!r} (known: {', '.join(EPISODE_ARRAYS)})")

    tracked = data.get("track")
    if tracked is not None:
        if not isinstance(tracked, list) or not all(
                isinstance(p, list) and len(p) == 2 and all(_is_int(x) for x in p) for p in tracked):
            raise SpecError(f"track: expected a list of [state, action] pairs, got {tracked!r}")
        tracked = tuple((int(s), int(a)) for s, a in tracked)

    maps = data["maps"]
    worlds = sum(_entry_count(entry) for entry in maps) if isinstance(maps, list) else 1
    check_grid_size(worlds, readings, swept, algorithms, len(seeds), batch)  # before generating
    sources = tuple(resolve_maps(maps, base))
    check_grid_size(len(sources), readings, swept, algorithms, len(seeds), batch)
    spec = Spec(str(name), description, sources, tuple(algorithms), tuple(seeds), int(root_seed),
                tuple(readings), swept, tuple(record), tracked, int(batch), str(path or ""), data)
    try:
        points = spec.points()  # every combination must make a valid Config (p_min < p_max, ...)
    except ConfigError as error:
        raise SpecError(f"options: a combination of the readings and options is invalid: {error}") from None
    for point in points:
        if isinstance(point.source, GymSource):
            try:
                point.source.check(point.config)
            except ConfigError as error:
                raise SpecError(f"maps: {error} (reading {point.reading!r})") from None
    return spec


def check_grid_size(worlds: int, readings, swept, algorithms, n_seeds: int, batch: int) -> None:
    """Refuse, before any map is generated or any point planned, a grid larger than
    :data:`MAX_GRID_POINTS` or with more than :data:`MAX_TASKS` tasks (counted, not made)."""
    combos = 1
    for _, values in swept:
        combos *= len(values)
    points = worlds * len(readings) * combos * len(algorithms)
    if points > MAX_GRID_POINTS:
        raise SpecError(f"the grid has {points:,} points ({worlds} worlds x {len(readings)} readings "
                        f"x {combos:,} option combinations x {len(algorithms)} algorithms); at "
                        f"most {MAX_GRID_POINTS:,}: split the sweep")
    tasks = points * -(-n_seeds // batch)
    if tasks > MAX_TASKS:
        raise SpecError(f"{points:,} grid points x {-(-n_seeds // batch):,} batches of "
                        f"{batch} seeds make {tasks:,} tasks; at most {MAX_TASKS:,}: raise "
                        "batch_seeds or split the sweep")


def _entry_count(entry) -> int:
    """How many worlds an entry of ``maps`` makes, without making them (a glob counts its files
    later; a generate block its count times its families, or the maps it keeps with ``only``)."""
    if isinstance(entry, dict) and isinstance(entry.get("generate"), dict):
        block = entry["generate"]
        if isinstance(block.get("only"), list) and block["only"]:
            return len(block["only"])
        count = block.get("count", 1)
        families = block.get("families")
        n_families = len(families) if isinstance(families, list) else 4
        return (count if _is_int(count) and count > 0 else 1) * max(n_families, 1)
    return 1


def unique_key_loader():
    """yaml's safe loader, refusing a mapping that gives a key twice (yaml would keep the last);
    made on first use, so that importing this module does not import yaml."""
    import yaml

    class UniqueKeyLoader(yaml.SafeLoader):
        def construct_mapping(self, node, deep=False):
            seen = {}
            for key_node, _ in node.value:
                key = self.construct_object(key_node, deep=True)
                try:
                    repeated = key in seen
                except TypeError:  # an unhashable key: yaml's own error says so
                    break
                if not repeated:
                    seen[key] = key_node.start_mark.line + 1
                else:
                    first = seen[key]
                    raise yaml.constructor.ConstructorError(
                        None, None, f"key {key!r} is given twice (first on line {first}); give it once",
                        key_node.start_mark)
            return super().construct_mapping(node, deep)

    return UniqueKeyLoader


def load_spec(path: str | Path) -> Spec:
    """Read and check a spec file (YAML; a key given twice in a mapping is refused)."""
    import yaml  # here, not at the top: aql run makes its spec without one

    path = Path(path)
    try:
        text = read_text_file(path, SPEC_FILE_LIMIT, "sweep spec (YAML)")
        data = yaml.load(text, Loader=unique_key_loader())
    except UnreadableFile as error:
        raise SpecError(str(error)) from None
    except RecursionError:
        raise SpecError(f"{path}: nested more deeply than a spec can be (at most "
                        f"{MAX_SPEC_DEPTH} levels)") from None
    except FileNotFoundError:
        raise SpecError(f"{path}: no such spec file") from None
    except (OSError, UnicodeDecodeError) as error:
        raise SpecError(f"{path}: cannot read ({error.__class__.__name__})") from None
    except yaml.YAMLError as error:
        mark = getattr(error, "problem_mark", None)
        where = f":{mark.line + 1}:{mark.column + 1}" if mark else ""
        raise SpecError(f"{path}{where}: not valid YAML ({getattr(error, 'problem', error)})") from None
    if nesting_depth(data) > MAX_SPEC_DEPTH:
        raise SpecError(f"{path}: nested more deeply than a spec can be (at most "
                        f"{MAX_SPEC_DEPTH} levels)")
    return parse_spec(data, path)


def nesting_depth(data) -> int:
    """How deeply lists and mappings nest in ``data`` (a scalar: 0), counted without recursion."""
    deepest, stack = 0, [(data, 1)]
    while stack:
        item, depth = stack.pop()
        children = item.values() if isinstance(item, dict) else item if isinstance(item, list) else None
        if children is None:
            continue
        deepest = max(deepest, depth)
        if depth > MAX_SPEC_DEPTH:  # deep enough to refuse: stop counting
            break
        stack.extend((child, depth + 1) for child in children)
    return deepest


def map_source(grid) -> MapSource:
    """A :class:`MapSource` of a parsed map (aql.world.grid.GridMap)."""
    name = Path(grid.source).stem if grid.source and not grid.source.startswith("<") else "map"
    return MapSource(name, grid.to_text(), _header_family_of(grid.source), grid.source)


def _header_family_of(path: str) -> str:
    try:
        return _header_family(Path(path).read_text(encoding="utf-8")) if path else ""
    except (OSError, UnicodeDecodeError, ValueError):
        return ""


def make_spec(sources, algorithms, seeds, config: Config | None = None,
              root_seed: int = DEFAULT_ROOT_SEED, record_episodes=(), tracked_pairs=None,
              batch_seeds: int = 50, name: str = "runs", readings=None) -> Spec:
    """A spec from Python objects: maps (GridMap or MapSource), one config (or named
    ``readings``: [(name, {option: value})]), algorithms, seeds. Checked as a file's would be."""
    from ..learners.record import EPISODE_ARRAYS

    config = config if config is not None else Config()
    defaults = Config()
    changed = {n: getattr(config, n) for n in Config.names() if getattr(config, n) != getattr(defaults, n)}
    if readings is None:
        readings = [("config", changed)]
    elif changed:
        raise SpecError("give either a config or readings, not both")
    algorithms = [algorithms] if isinstance(algorithms, str) else list(algorithms)
    for a in algorithms:
        if a not in ALGORITHMS:
            raise ConfigError(f"algorithm must be one of {', '.join(ALGORITHMS)}, got {a!r}")
    if len(set(algorithms)) != len(algorithms) or not algorithms:
        raise ConfigError("algorithms: give each of ql, aql at most once, at least one")
    for r in record_episodes:
        if r not in EPISODE_ARRAYS:
            raise SpecError(f"record_episodes: unknown array {r!r} (known: {', '.join(EPISODE_ARRAYS)})")
    if not _is_int(batch_seeds) or batch_seeds < 1:
        raise ConfigError(f"batch_seeds must be a positive integer, got {batch_seeds!r}")
    if not _is_int(root_seed) or not 0 <= root_seed < SEED_LIMIT:
        raise ConfigError(f"root seed must be an integer in [0, 2**63), got {root_seed!r}")
    sources = tuple(s if isinstance(s, (MapSource, GymSource)) else map_source(s) for s in sources)
    tracked = None if tracked_pairs is None else tuple((int(s), int(a)) for s, a in tracked_pairs)
    try:
        seeds = tuple(parse_seeds([int(s) for s in seeds]))
    except SpecError as error:
        raise ConfigError(str(error)) from None
    checked = []
    for label, options in readings:
        Config().replace(**options)  # every value checked
        checked.append((label, tuple(sorted(options.items()))))
    return Spec(name, "", sources, tuple(algorithms), seeds, int(root_seed), tuple(checked), (),
                tuple(record_episodes), tracked, int(batch_seeds))
