"""``aql run``: the paper's protocol for many seeds, one tidy row per (algorithm, seed, episode)."""

from __future__ import annotations

import argparse
import shutil
import sys
import time
from pathlib import Path

from ..config import ALGORITHMS, DEFAULT_ROOT_SEED, Config
from ..paths import PAPER_MAP
from . import UsageError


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


def add_parser(commands) -> None:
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


def main(args) -> int:
    from ..provenance import write_sidecar
    from ..runs.experiment import run_seeds
    from ..world.grid import load_map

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


