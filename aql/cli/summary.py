"""``aql summary``: convergence and final lengths of a table written by ``aql run``, beside the paper's."""

from __future__ import annotations

import json
from pathlib import Path

from ..config import CONVERGENCE_RULES
from . import UsageError


def add_parser(commands) -> None:
    summary = commands.add_parser("summary", help="convergence and final lengths, beside the paper's")
    summary.add_argument("csv", type=Path, help="a CSV written by 'aql run'")
    summary.add_argument("--convergence", choices=CONVERGENCE_RULES, default="stable",
                         help="METHOD.md #12: 'stable' (default) or 'first_goal'")


def main(args) -> int:
    import pandas as pd

    from ..analysis.convergence import format_headline, per_seed
    from ..config import Config
    from ..world.grid import load_map, parse_map, shortest_path_length

    if not args.csv.exists():
        raise UsageError(f"{args.csv}: no such file")
    try:
        table = pd.read_csv(args.csv)
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as error:
        raise UsageError(f"{args.csv}: not a CSV written by 'aql run' ({error})") from None
    missing = {"algorithm", "seed", "episode", "greedy_steps", "greedy_sum_q_normal",
               "greedy_sum_q_total", "outcome"} - set(table.columns)
    if missing:
        raise UsageError(f"{args.csv}: not a CSV written by 'aql run' (missing {', '.join(sorted(missing))})")
    cap, grid = Config().greedy_cap, load_map()
    sidecar = args.csv.with_suffix(".json")
    if sidecar.exists():  # what 'aql run' wrote beside the CSV: its cap and its map
        try:
            parameters = json.loads(sidecar.read_text()).get("parameters", {})
            cap = int(parameters.get("config", {}).get("greedy_cap", cap))
            if "map_text" in parameters:
                grid = parse_map(parameters["map_text"], f"{sidecar} (map_text)")
        except (json.JSONDecodeError, AttributeError, TypeError, ValueError) as error:
            raise UsageError(f"{sidecar}: not the JSON 'aql run' writes ({error})") from None
    optimum = shortest_path_length(grid)
    print(f"{args.csv}: convergence rule '{args.convergence}' (METHOD.md #12)")
    print(format_headline(per_seed(table, cap, args.convergence), cap, optimum))
    return 0


