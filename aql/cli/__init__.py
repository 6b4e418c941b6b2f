"""The command line: ``python -m aql run ...`` and ``python -m aql summary ...``.

A bad argument gets one line on stderr and exit code 2, never a traceback.
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
import time
from pathlib import Path

import pandas as pd

from ..analysis.convergence import CONVERGENCE_RULES, format_headline, per_seed
from ..config import Config, ConfigError
from ..runs.experiment import ALGORITHMS, DEFAULT_ROOT_SEED, run_seeds
from ..world.grid import MapError, load_map, parse_map, shortest_path_length
from ..paths import PAPER_MAP
from ..provenance import write_sidecar


class UsageError(Exception):
    """A bad command-line argument."""


class Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit 2 (argparse would print the usage too)
        raise UsageError(message)


def parse_seeds(text: str) -> list[int]:
    """'A-B' (inclusive) or a comma list 'a,b,c' of non-negative integers."""
    text = text.strip()
    try:
        if "-" in text and "," not in text:
            first, last = (int(part) for part in text.split("-"))
            if first < 0 or last < first:
                raise UsageError(f"--seeds {text}: a range A-B needs 0 <= A <= B")
            return list(range(first, last + 1))
        seeds = [int(part) for part in text.split(",")]
    except ValueError:
        raise UsageError(f"--seeds {text!r}: expected a range A-B or a comma list of integers") from None
    if any(s < 0 for s in seeds):
        raise UsageError(f"--seeds {text}: seeds must be non-negative")
    if len(set(seeds)) != len(seeds):
        raise UsageError(f"--seeds {text}: a seed is repeated")
    return seeds


def parse_pair(text: str) -> tuple[int, int]:
    """'394:1' -> (394, 1), paper numbering."""
    try:
        state, action = (int(part) for part in text.split(":"))
    except ValueError:
        raise UsageError(f"--track {text!r}: expected STATE:ACTION, e.g. 394:1") from None
    return state, action


def options_epilog() -> str:
    lines = ["options for --option NAME=VALUE (default; the METHOD.md question it answers):"]
    for name, kind, default, help_text, question in Config.describe():
        where = f"METHOD.md #{question}" if question else "paper value"
        lines.append(f"  {name + '=' + str(default):<28} {where:<14} {help_text}")
    return "\n".join(lines)


def build_parser() -> Parser:
    parser = Parser(prog="aql", description=__doc__.splitlines()[0])
    commands = parser.add_subparsers(dest="command", required=True, parser_class=Parser)

    run = commands.add_parser(
        "run", help="run the paper's protocol for many seeds, write a tidy CSV",
        formatter_class=argparse.RawDescriptionHelpFormatter, epilog=options_epilog(),
    )
    run.add_argument("--algorithm", action="append", choices=sorted(ALGORITHMS), required=True,
                     help="ql (Table I) or aql (Table II); repeat for both")
    run.add_argument("--seeds", required=True, type=str, help="a range A-B or a list a,b,c")
    run.add_argument("--root-seed", type=int, default=DEFAULT_ROOT_SEED,
                     help=f"the root of every seed's stream (default {DEFAULT_ROOT_SEED})")
    run.add_argument("--map", type=Path, default=None,
                     help=f"map file (default: {PAPER_MAP.name}, METHOD.md #1)")
    run.add_argument("--episodes", type=int, default=None, help="episodes per run (default 500)")
    run.add_argument("--option", action="append", default=[], metavar="NAME=VALUE",
                     help="set a parameter of aql.Config (listed below)")
    run.add_argument("--track", action="append", default=None, metavar="STATE:ACTION",
                     help="a pair whose QN to record per episode, paper numbering, e.g. 394:1; "
                          "repeat for more (default: the Fig. 5 pairs 394:1 394:2 191:4 67:1 "
                          "that exist on the map)")
    run.add_argument("--workers", type=int, default=None, help="processes (default: every core)")
    run.add_argument("--out", type=Path, required=True, help="the CSV to write")
    run.add_argument("--quiet", action="store_true", help="no progress on stderr")

    summary = commands.add_parser("summary", help="convergence and final lengths, beside the paper's")
    summary.add_argument("csv", type=Path, help="a CSV written by 'aql run'")
    summary.add_argument("--convergence", choices=CONVERGENCE_RULES, default="stable",
                         help="METHOD.md #12: 'stable' (default) or 'first_goal'")
    return parser


def config_from(args) -> Config:
    changes = {}
    for item in args.option:
        if "=" not in item:
            raise UsageError(f"--option {item!r}: expected NAME=VALUE")
        name, value = item.split("=", 1)
        changes[name.strip()] = Config.parse_value(name.strip(), value)
    if args.episodes is not None:
        changes["episodes"] = args.episodes
    return Config().replace(**changes)


def command_run(args) -> int:
    seeds = parse_seeds(args.seeds)
    config = config_from(args)
    grid = load_map(args.map)
    if args.workers is not None and args.workers < 1:
        raise UsageError(f"--workers must be >= 1, got {args.workers}")
    if args.out.suffix != ".csv":
        raise UsageError(f"--out {args.out}: expected a .csv file")
    if not args.out.parent.exists():
        raise UsageError(f"--out {args.out}: folder {args.out.parent} does not exist")
    tracked = None if args.track is None else [parse_pair(text) for text in args.track]
    checkpoint = args.out.with_name(args.out.name + ".checkpoint")
    started = time.perf_counter()
    algorithms = list(dict.fromkeys(args.algorithm))

    reported = [-1]

    def progress(done, total):
        if args.quiet:
            return
        label = f"{'+'.join(algorithms)}: {done}/{total} runs"
        if sys.stderr.isatty():
            print(f"\r{label}", end="\n" if done == total else "", file=sys.stderr, flush=True)
        elif done * 10 // total > reported[0]:  # a line per tenth in logs
            reported[0] = done * 10 // total
            print(label, file=sys.stderr, flush=True)

    table = run_seeds(algorithms, seeds, config, grid, args.root_seed, tracked,
                      workers=args.workers, checkpoint_dir=checkpoint, progress=progress)
    table.to_csv(args.out, index=False)
    write_sidecar(args.out, {
        "algorithms": algorithms,
        "seeds": args.seeds,
        "root_seed": args.root_seed,
        "tracked_pairs": tracked,
        "map": str(args.map or PAPER_MAP.name),
        "map_text": grid.to_text(),
        "config": {name: getattr(config, name) for name in Config.names()},
    })
    shutil.rmtree(checkpoint, ignore_errors=True)
    if not args.quiet:
        print(f"wrote {args.out} ({len(table)} rows) in {time.perf_counter() - started:.1f} s",
              file=sys.stderr)
    return 0


def command_summary(args) -> int:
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


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
        return {"run": command_run, "summary": command_summary}[args.command](args)
    except (UsageError, ConfigError, MapError) as error:
        print(f"aql: error: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("\naql: interrupted; finished seeds are kept in the checkpoint folder, "
              "rerun the same command to resume", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
