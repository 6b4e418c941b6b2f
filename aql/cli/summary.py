"""``aql summary TABLE``: convergence and final lengths of a table written by ``aql run``.

The table (CSV or Parquet) is checked before anything is computed from it:
its columns and their types, no missing value where one is needed, no row
twice, every (algorithm, seed) with every episode 1..E, greedy lengths and
ends that agree, and, with the sidecar ``aql run`` wrote beside it, the
algorithms, seeds, episodes and row count it promised and the sha256 of the
table's bytes (so a sidecar of another run is refused even when every count
agrees). A table that fails a
check is refused with one line and exit code 2: a summary of a damaged table
would be a wrong number presented as a result. So is a table or sidecar that
is not a regular file (a FIFO, a device: refused before it is opened), a
Parquet file that cannot be read, and a sidecar whose fields do not have the
types ``aql run`` writes. Without a sidecar the map and the greedy cap are
assumed (the paper's), and the summary says so.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from ..config import CONVERGENCE_RULES
from . import UsageError

REQUIRED = {
    "algorithm": "text", "seed": "integer", "episode": "integer", "greedy_steps": "integer",
    "greedy_end": "text", "outcome": "text", "greedy_sum_q_normal": "number",
    "greedy_sum_q_total": "number",
}
NOT_MISSING = ("algorithm", "seed", "episode", "greedy_steps", "greedy_end", "outcome")


def add_parser(commands) -> None:
    summary = commands.add_parser("summary", help="convergence and final lengths, beside the "
                                  "paper's, of a table written by 'aql run' (checked first)")
    summary.add_argument("table", type=Path, help="a .csv or .parquet table written by 'aql run'")
    summary.add_argument("--convergence", choices=CONVERGENCE_RULES, default="stable",
                         help="METHOD.md #12: 'stable' (default) or 'first_goal'")


def is_text(head: bytes) -> bool:
    """Whether the first bytes of a file read as UTF-8 text without NUL bytes (a multi-byte
    character cut at the end of ``head`` is allowed)."""
    if b"\0" in head:
        return False
    try:
        head.decode("utf-8")
    except UnicodeDecodeError as error:
        return error.start >= len(head) - 3 and error.reason == "unexpected end of data"
    return True


def check_regular_file(path: Path, what: str) -> None:
    """UsageError (one line) if the existing ``path`` is not a regular file (a folder, a FIFO,
    a device such as /dev/zero), checked before it is opened: opening a FIFO blocks forever."""
    import stat

    mode = path.stat().st_mode
    if stat.S_ISREG(mode):
        return
    if stat.S_ISDIR(mode):
        raise UsageError(f"{path}: is a folder, not {what} (not a regular file)")
    kind = ("a named pipe (FIFO)" if stat.S_ISFIFO(mode) else "a character device"
            if stat.S_ISCHR(mode) else "a block device" if stat.S_ISBLK(mode) else "a socket"
            if stat.S_ISSOCK(mode) else "a special file")
    raise UsageError(f"{path}: is {kind}, not a regular file, so not {what}")


def read_table(path: Path):
    """The table as a DataFrame; UsageError (one line) if it cannot be read as one."""
    import pandas as pd

    if not path.exists():
        raise UsageError(f"{path}: no such file")
    check_regular_file(path, "a table")
    if path.stat().st_size == 0:
        raise UsageError(f"{path}: empty file")
    if path.suffix == ".parquet":
        import pyarrow.parquet as pq

        try:  # a damaged footer can fail in many ways (a column name not UTF-8, say)
            return pq.read_table(path).to_pandas()
        except Exception as error:
            raise UsageError(f"{path}: not a Parquet table written by 'aql run' (truncated or "
                             f"damaged: {error.__class__.__name__})") from None
    with open(path, "rb") as handle:
        if not is_text(handle.read(1 << 16)):
            raise UsageError(f"{path}: binary content, not a CSV table (a CSV written by 'aql "
                             "run' is UTF-8 text)")
        handle.seek(-1, 2)
        if handle.read(1) != b"\n":
            raise UsageError(f"{path}: truncated (the last line has no line end): the table is "
                             "cut short")
    try:
        table = pd.read_csv(path, dtype=str, keep_default_na=False)
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as error:
        raise UsageError(f"{path}: not a CSV written by 'aql run' ({str(error).strip()})") from None
    if table.empty:
        raise UsageError(f"{path}: no rows (only a header)")
    return table


def check_table(table, path: Path):
    """Types, missing values, duplicates, completeness, greedy ends; the table with numbers."""
    import numpy as np
    import pandas as pd

    missing = sorted(set(REQUIRED) - set(table.columns))
    if missing:
        raise UsageError(f"{path}: not a table written by 'aql run' (missing column "
                         f"{', '.join(missing)})")
    table = table.copy()
    for name, kind in REQUIRED.items():
        column = table[name]
        if kind == "text":
            blank = column.isna() | (column.astype(str).str.strip() == "")
            if blank.any() and name in NOT_MISSING:
                row = int(np.flatnonzero(blank.to_numpy())[0])
                raise UsageError(f"{path}: row {row + 2}: no value in column {name}")
            continue
        numbers = pd.to_numeric(column.replace({"": np.nan, "nan": np.nan}), errors="coerce")
        bad = numbers.isna() & ~(column.isna() | column.isin(["", "nan"]))
        if bad.any():
            row = int(np.flatnonzero(bad.to_numpy())[0])
            raise UsageError(f"{path}: row {row + 2}: {column.iloc[row]!r} in column {name} is "
                             "not a number (two tables pasted together, or a damaged line?)")
        if name in NOT_MISSING and numbers.isna().any():
            row = int(np.flatnonzero(numbers.isna().to_numpy())[0])
            raise UsageError(f"{path}: row {row + 2}: no value in column {name}")
        if kind == "integer":
            if not np.all(numbers == np.round(numbers)):
                row = int(np.flatnonzero((numbers != np.round(numbers)).to_numpy())[0])
                raise UsageError(f"{path}: row {row + 2}: {column.iloc[row]!r} in column {name} "
                                 "is not a whole number")
            numbers = numbers.astype(np.int64)
        table[name] = numbers
    for name in table.columns:  # every other column: numbers where they parse
        if name not in REQUIRED and table[name].dtype == object:
            converted = pd.to_numeric(table[name].replace({"": np.nan}), errors="coerce")
            if converted.notna().sum() == (table[name] != "").sum():
                table[name] = converted
    duplicated = table.duplicated(["algorithm", "seed", "episode"])
    if duplicated.any():
        r = table[duplicated].iloc[0]
        raise UsageError(f"{path}: the row of {r['algorithm']} seed {r['seed']} episode "
                         f"{r['episode']} appears more than once")
    episodes = table.groupby(["algorithm", "seed"])["episode"]
    counts, first, last = episodes.count(), episodes.min(), episodes.max()
    n_episodes = int(last.max())
    incomplete = (counts != n_episodes) | (first != 1) | (last != n_episodes)
    if incomplete.any():
        algorithm, seed = incomplete[incomplete].index[0]
        raise UsageError(f"{path}: {algorithm} seed {seed} has {counts[(algorithm, seed)]} of "
                         f"the {n_episodes} episodes (a cut or mixed table)")
    return table, n_episodes


def sidecar_seeds(parameters: dict) -> list[int] | None:
    """The seeds an ``aql run`` sidecar lists: ``seed_ranges`` ("0-999", as
    :func:`aql.runs.spec.format_seeds` writes them), or an older sidecar's ``seed_list``."""
    if "seed_ranges" in parameters:
        from ..runs.spec import SpecError, parse_seeds

        try:
            return parse_seeds(parameters["seed_ranges"], "its sidecar's seed_ranges")
        except SpecError as error:
            raise UsageError(str(error)) from None
    return parameters.get("seed_list")


INT64_LIMIT = 2**63  # an integer of a sidecar is below it in size (a table's numbers are int64)


def shown(value) -> str:
    """``repr(value)``, cut to 60 characters (a line names a bad value, not a whole list)."""
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def kind_of(value) -> str:
    """The JSON name of a parsed value's type: object, array, string, number, boolean, null."""
    if value is None:
        return "null"
    return {dict: "object", list: "array", str: "string", bool: "boolean"}.get(type(value), "number")


def is_integer(value) -> bool:
    """Whether ``value`` is a JSON integer (a boolean is not one) of 64 bits (|value| < 2**63)."""
    return isinstance(value, int) and not isinstance(value, bool) and abs(value) < INT64_LIMIT


def read_sidecar(sidecar: Path) -> dict | None:
    """The ``parameters`` of the sidecar ``aql run`` wrote beside a table, every field's type
    checked (:func:`check_sidecar_fields`); None if there is no sidecar. UsageError (one line,
    naming the sidecar and the field) if it is not a regular file, not JSON, or a field has the
    wrong type."""
    if not sidecar.exists():
        return None
    check_regular_file(sidecar, "the sidecar 'aql run' writes")
    try:
        record = json.loads(sidecar.read_bytes().decode("utf-8"))
    except (ValueError, RecursionError) as error:  # not JSON, not UTF-8, an int of 5000 digits
        reason = "nested too deep" if isinstance(error, RecursionError) else error
        raise UsageError(f"{sidecar}: not the JSON 'aql run' writes ({reason})") from None
    if not isinstance(record, dict):
        raise UsageError(f"{sidecar}: not the JSON 'aql run' writes (the top level must be an "
                         f"object, got {kind_of(record)} {shown(record)})")
    parameters = record.get("parameters", {})
    if not isinstance(parameters, dict):
        raise UsageError(f"{sidecar}: field 'parameters' must be an object, got "
                         f"{kind_of(parameters)} {shown(parameters)}")
    check_sidecar_fields(parameters, sidecar)
    return parameters


def check_sidecar_fields(parameters: dict, sidecar: Path) -> None:
    """Every field ``aql run`` writes (see :func:`aql.cli.run.main`) that the sidecar holds has
    its type: algorithms a non-empty list of strings; seeds, seed_ranges (seeds as
    :func:`aql.runs.spec.parse_seeds` reads them), map, map_text, format and table_sha256
    strings; root_seed and rows integers >= 0; tracked_pairs null or a list of [state, action]
    integer pairs; config an object whose known options have the types of
    :class:`aql.config.Config` (episodes and greedy_cap >= 1); an older sidecar's seed_list a
    list of integers. Integers are 64-bit and booleans are not integers. A field absent is left
    to the checks that use it. UsageError naming the sidecar and the field otherwise."""
    import dataclasses
    import math

    from ..config import Config

    def refuse(field: str, expected: str, value) -> None:
        raise UsageError(f"{sidecar}: field {field!r} must be {expected}, got {shown(value)}")

    def integer(field: str, value, minimum: int | None = 0) -> None:
        if not isinstance(value, int) or isinstance(value, bool):
            refuse(field, "an integer", value)
        if abs(value) >= INT64_LIMIT:
            refuse(field, "a 64-bit integer (below 2**63 in size)", value)
        if minimum is not None and value < minimum:
            refuse(field, f"an integer >= {minimum}", value)

    for field in ("seeds", "seed_ranges", "map", "map_text", "format", "table_sha256"):
        if field in parameters and not isinstance(parameters[field], str):
            refuse(field, "a string", parameters[field])
    if "seed_ranges" in parameters:  # and reads as seeds ("0-999", as format_seeds writes them)
        from ..runs.spec import SpecError, parse_seeds

        try:
            parse_seeds(parameters["seed_ranges"], f"{sidecar}: field 'seed_ranges'")
        except SpecError as error:
            raise UsageError(str(error)) from None
    if "algorithms" in parameters:
        algorithms = parameters["algorithms"]
        if (not isinstance(algorithms, list) or not algorithms
                or not all(isinstance(name, str) for name in algorithms)):
            refuse("algorithms", "a non-empty list of algorithm names (strings)", algorithms)
    for field in ("root_seed", "rows"):
        if field in parameters:
            integer(field, parameters[field])
    if "seed_list" in parameters:
        seeds = parameters["seed_list"]
        if not isinstance(seeds, list) or not all(is_integer(seed) and seed >= 0 for seed in seeds):
            refuse("seed_list", "a list of integers >= 0", seeds)
    pairs = parameters.get("tracked_pairs")
    if pairs is not None and not (isinstance(pairs, list) and all(
            isinstance(pair, list) and len(pair) == 2 and all(is_integer(n) for n in pair)
            for pair in pairs)):
        refuse("tracked_pairs", "null or a list of [state, action] integer pairs", pairs)
    if "config" not in parameters:
        return
    config = parameters["config"]
    if not isinstance(config, dict):
        refuse("config", "an object (the options of the run)", config)
    for option in dataclasses.fields(Config):
        if option.name not in config:
            continue  # an option newer than the sidecar
        value, field = config[option.name], f"config.{option.name}"
        if option.type == "int":
            integer(field, value, 1 if option.name in ("episodes", "greedy_cap") else None)
        elif option.type == "float":
            if not (is_integer(value) or isinstance(value, float) and math.isfinite(value)):
                refuse(field, "a finite number", value)
        elif option.type == "bool":
            if not isinstance(value, bool):
                refuse(field, "true or false", value)
        elif not isinstance(value, str):
            refuse(field, "a string", value)


def check_against_sidecar(table, n_episodes: int, path: Path, parameters: dict) -> None:
    """The table holds what ``aql run`` said it wrote: algorithms, seeds, episodes, rows."""
    config = parameters.get("config", {})
    expected_algorithms = sorted(parameters.get("algorithms", []))
    if expected_algorithms and sorted(set(table["algorithm"])) != expected_algorithms:
        raise UsageError(f"{path}: holds algorithms {', '.join(sorted(set(table['algorithm'])))}; "
                         f"its sidecar says {', '.join(expected_algorithms)}")
    seeds = sidecar_seeds(parameters)
    if seeds is not None:
        for algorithm, group in table.groupby("algorithm"):
            found = sorted(set(group["seed"]))
            if found != sorted(seeds):
                lost = sorted(set(seeds) - set(found))
                what = f"seed {lost[0]} is missing" if lost else "it holds seeds its sidecar does not"
                raise UsageError(f"{path}: {algorithm}: {what} ({len(found)} of {len(seeds)} seeds)")
    if "episodes" in config and int(config["episodes"]) != n_episodes:
        raise UsageError(f"{path}: has {n_episodes} episodes per run; its sidecar says "
                         f"{config['episodes']}")
    if "rows" in parameters and int(parameters["rows"]) != len(table):
        raise UsageError(f"{path}: has {len(table)} rows; its sidecar says {parameters['rows']}")


def check_greedy(table, cap: int, path: Path) -> None:
    """Greedy lengths in 1..cap, and the cap exactly when the run reached no goal."""
    goal = table["greedy_end"] == "goal"
    steps = table["greedy_steps"]
    bad = (steps < 1) | (steps > cap) | (~goal & (steps != cap))
    unknown = ~table["greedy_end"].isin(["goal", "fail", "loop", "cap"])
    if unknown.any():
        row = table[unknown].iloc[0]
        raise UsageError(f"{path}: greedy_end {row['greedy_end']!r} is not goal, fail, loop or cap")
    if bad.any():
        row = table[bad].iloc[0]
        raise UsageError(f"{path}: {row['algorithm']} seed {row['seed']} episode {row['episode']}: "
                         f"greedy length {row['greedy_steps']} with end '{row['greedy_end']}' and "
                         f"cap {cap} cannot be (a damaged value?)")


def check_bound(path: Path, sidecar: Path, parameters: dict) -> None:
    """The table's bytes are the ones its sidecar was written for (their sha256): a sidecar of
    another run, or a table changed since, is refused even when every count agrees."""
    from ..runs.store import file_sha256

    expected = parameters.get("table_sha256")
    if not isinstance(expected, str):
        raise UsageError(f"{sidecar}: names no table_sha256, so nothing binds it to {path} "
                         "(written by an older aql run?); run 'aql run' again")
    if file_sha256(path) != expected:
        raise UsageError(f"{path}: its bytes are not those its sidecar {sidecar} was written for "
                         "(sha256 differs): another run's sidecar, or a table changed since")


def main(args) -> int:
    from ..analysis.convergence import format_headline, per_seed
    from ..config import Config
    from ..paths import PAPER_MAP
    from ..world.grid import MapError, load_map, parse_map, shortest_path_length

    path = args.table
    table = read_table(path)
    table, n_episodes = check_table(table, path)
    cap, grid = Config().greedy_cap, None
    sidecar = path.with_suffix(".json")
    parameters = read_sidecar(sidecar)
    if parameters is not None:
        cap = parameters.get("config", {}).get("greedy_cap", cap)
        if "map_text" in parameters:
            try:
                grid = parse_map(parameters["map_text"], f"{sidecar} (map_text)")
            except MapError as error:
                raise UsageError(f"{sidecar}: not the JSON 'aql run' writes ({error})") from None
        check_against_sidecar(table, n_episodes, path, parameters)
    else:
        print(f"aql summary: no sidecar {sidecar}: assuming the map is {PAPER_MAP.name} (for "
              f"the optimum) and greedy_cap {cap}", file=sys.stderr)
    grid = grid if grid is not None else load_map()
    check_greedy(table, cap, path)
    if parameters is not None:
        check_bound(path, sidecar, parameters)
    optimum = shortest_path_length(grid)
    print(f"{path}: convergence rule '{args.convergence}' (METHOD.md #12)")
    print(format_headline(per_seed(table, cap, args.convergence), cap, optimum))
    return 0
