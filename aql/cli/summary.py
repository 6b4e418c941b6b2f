"""``aql summary TABLE``: convergence and final lengths of a table written by ``aql run``.

The table (CSV or Parquet) is checked before anything is computed from it:
its columns and their types, no missing value where one is needed, no row
twice, every (algorithm, seed) with every episode 1..E, greedy lengths and
ends that agree, and, with the sidecar ``aql run`` wrote beside it, the
algorithms, seeds, episodes and row count it promised and the sha256 of the
table's bytes (so a sidecar of another run is refused even when every count
agrees). A table that fails a
check is refused with one line and exit code 2: a summary of a damaged table
would be a wrong number presented as a result. Without a sidecar the map
and the greedy cap are assumed (the paper's), and the summary says so.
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


def read_table(path: Path):
    """The table as a DataFrame; UsageError (one line) if it cannot be read as one."""
    import pandas as pd

    if not path.exists():
        raise UsageError(f"{path}: no such file")
    if path.is_dir():
        raise UsageError(f"{path}: is a folder, not a table")
    if path.stat().st_size == 0:
        raise UsageError(f"{path}: empty file")
    if path.suffix == ".parquet":
        import pyarrow as pa
        import pyarrow.parquet as pq

        try:
            return pq.read_table(path).to_pandas()
        except (OSError, pa.ArrowException) as error:
            raise UsageError(f"{path}: not a Parquet table (truncated or damaged: "
                             f"{error.__class__.__name__})") from None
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
    if sidecar.exists():
        try:
            parameters = json.loads(sidecar.read_text()).get("parameters", {})
            cap = int(parameters.get("config", {}).get("greedy_cap", cap))
            if "map_text" in parameters:
                grid = parse_map(parameters["map_text"], f"{sidecar} (map_text)")
        except (json.JSONDecodeError, AttributeError, TypeError, ValueError, MapError) as error:
            raise UsageError(f"{sidecar}: not the JSON 'aql run' writes ({error})") from None
        check_against_sidecar(table, n_episodes, path, parameters)
    else:
        print(f"aql summary: no sidecar {sidecar}: assuming the map is {PAPER_MAP.name} (for "
              f"the optimum) and greedy_cap {cap}", file=sys.stderr)
    grid = grid if grid is not None else load_map()
    check_greedy(table, cap, path)
    if sidecar.exists():
        check_bound(path, sidecar, parameters)
    optimum = shortest_path_length(grid)
    print(f"{path}: convergence rule '{args.convergence}' (METHOD.md #12)")
    print(format_headline(per_seed(table, cap, args.convergence), cap, optimum))
    return 0
