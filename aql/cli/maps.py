"""``aql maps generate``: seeded maps drawn from what the paper's text fixes about Fig. 3."""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from ..config import DEFAULT_ROOT_SEED
from . import UsageError


def add_parser(commands) -> None:
    from ..world.mapgen import FAMILIES

    maps = commands.add_parser("maps", help="generate maps from the paper's constraints")
    actions = maps.add_subparsers(dest="maps_command", required=True, metavar="generate")
    generate = actions.add_parser(
        "generate", help="draw maps per family, write them and an index.csv of their features",
        description="Draw COUNT maps of each family from its prior, keeping the first draw "
                    "that meets every constraint the paper's text fixes (aql.world.mapgen); "
                    "write DIR/<family>_<index>.txt and DIR/index.csv.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="families:\n" + "\n".join(f"  {name:<10} {family.description}"
                                         for name, family in FAMILIES.items()),
    )
    generate.add_argument("--count", type=int, required=True,
                          help="maps per family (each family gets COUNT maps, indices 0..COUNT-1)")
    generate.add_argument("--root-seed", type=int, default=DEFAULT_ROOT_SEED,
                          help=f"the root of every map's stream (default {DEFAULT_ROOT_SEED})")
    generate.add_argument("--out", type=Path, required=True, metavar="DIR",
                          help="folder to write the maps and index.csv to (made if missing)")
    generate.add_argument("--family", action="append", default=None, choices=list(FAMILIES),
                          metavar="NAME",
                          help=f"a family to draw from ({', '.join(FAMILIES)}); repeat for "
                               "more (default: every family)")
    generate.add_argument("--size", default="20x20", metavar="HxW",
                          help="grid size (default 20x20, the paper's, with all its constraints; "
                               "another size keeps only one S, four goals, a fail cell and a "
                               "reachable goal)")


def parse_size(text: str) -> tuple[int, int]:
    """'20x20' -> (20, 20): two integers >= 1 joined by 'x'."""
    try:
        height, width = (int(part) for part in text.lower().split("x"))
    except ValueError:
        raise UsageError(f"--size {text!r}: expected HxW, e.g. 20x20") from None
    if height < 1 or width < 1:
        raise UsageError(f"--size {text}: height and width must be >= 1")
    return height, width


def constraints_for(height: int, width: int):
    """The paper's constraints for 20 x 20; for another size, only the size-free ones."""
    from ..world.mapgen import PAPER_CONSTRAINTS, Constraints

    if (height, width) == (PAPER_CONSTRAINTS.height, PAPER_CONSTRAINTS.width):
        return PAPER_CONSTRAINTS
    return Constraints(height=height, width=width, path_length=None, free_states=(),
                       goal_next_to=None)


def is_writable(folder: Path) -> bool:
    """Whether new files can be made in ``folder``."""
    return os.access(folder, os.W_OK | os.X_OK)


def check_out_dir(out: Path) -> None:
    """UsageError unless ``out`` is a writable folder or can be made as one."""
    if out.exists() and not out.is_dir():
        raise UsageError(f"--out {out}: is a file, not a folder")
    existing = out
    while not existing.exists():
        existing = existing.parent
    if not existing.is_dir():
        raise UsageError(f"--out {out}: {existing} is a file, not a folder")
    if not is_writable(existing):
        raise UsageError(f"--out {out}: folder {existing} is not writable")


def main(args) -> int:
    from ..world.mapgen import MapGenerationError, generate

    from ..runs.spec import MAX_GENERATED_MAPS, SEED_LIMIT

    if args.count < 1:
        raise UsageError(f"--count must be >= 1, got {args.count}")
    if args.count > MAX_GENERATED_MAPS:
        raise UsageError(f"--count {args.count}: at most {MAX_GENERATED_MAPS:,} maps per family")
    if args.root_seed < 0:
        raise UsageError(f"--root-seed must be >= 0, got {args.root_seed}")
    if args.root_seed >= SEED_LIMIT:
        raise UsageError(f"--root-seed {args.root_seed}: too large; a root seed must be below 2**63")
    constraints = constraints_for(*parse_size(args.size))
    check_out_dir(args.out)
    families = list(dict.fromkeys(args.family)) if args.family else None
    try:  # generate checks every family's constraints before its first draw
        maps = generate(args.count, args.root_seed, families, constraints, out_dir=args.out)
    except MapGenerationError as error:
        raise UsageError(str(error)) from None
    for name in dict.fromkeys(g.family for g in maps):
        drawn = [g for g in maps if g.family == name]
        draws = sum(g.draws for g in drawn)
        print(f"{name}: {len(drawn)} maps ({draws} draws) in {args.out}/{name}_*.txt",
              file=sys.stderr)
    return 0
