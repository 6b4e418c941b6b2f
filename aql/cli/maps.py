"""``aql maps generate``: seeded maps drawn from what the paper's text fixes about Fig. 3."""

from __future__ import annotations

import argparse
import errno
import os
import sys
from pathlib import Path

from ..config import DEFAULT_ROOT_SEED
from . import Terminated, UsageError


class WriteFailed(OSError):
    """Writing the maps failed; the message is the one line shown: what failed and what of the
    run is left (aql.cli prints an OSError without errno as its message)."""

    def __init__(self, line: str):
        super().__init__(None, line)


class MapsTerminated(Terminated):
    """SIGTERM while ``maps generate`` ran: one line saying what of the run is left (exit 143)."""

    def __init__(self, line: str):
        super().__init__(line)
        self.line = line

    def __str__(self):
        return self.line


def add_parser(commands) -> None:
    from ..world.mapgen import FAMILIES

    maps = commands.add_parser("maps", help="generate maps from the paper's constraints")
    actions = maps.add_subparsers(dest="maps_command", required=True, metavar="generate")
    generate = actions.add_parser(
        "generate", help="draw maps per family, write them and an index.csv of their features",
        description="Draw COUNT maps of each family from its prior, keeping the first draw "
                    "that meets every constraint the paper's text fixes (aql.world.mapgen); "
                    "write DIR/<family>_<index>.txt and DIR/index.csv. All or nothing: if "
                    "the command fails (a full disk, Ctrl-C, ...) it leaves nothing behind, "
                    "every file it overwrote as it was and no folder it made.",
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


def what_failed(error: BaseException) -> str:
    """What stopped the command, in a few words."""
    if isinstance(error, Terminated):
        return "terminated (SIGTERM)"
    if isinstance(error, KeyboardInterrupt):
        return "interrupted"
    if isinstance(error, OSError):
        where = f"{error.filename}: " if error.filename else ""
        if error.errno == errno.ENOSPC:
            return f"{where}no space left on the device"
        return f"{where}{error.strerror or error}"
    return f"{type(error).__name__}: {error}"


def what_is_left(rolled_back) -> str:
    """What a failed write left (aql.world.mapgen.RolledBack): nothing."""
    if rolled_back.removed_folders:
        return (f"nothing of this run is left: the folder {rolled_back.removed_folders[0]} "
                "it made is removed again")
    if rolled_back.out_dir.is_dir():
        return f"nothing of this run is left in {rolled_back.out_dir}"
    return f"nothing of this run is left ({rolled_back.out_dir} was not made)"


def stopped(error: KeyboardInterrupt | OSError) -> BaseException:
    """The exception that ends the command, its one line saying what failed and, as far as it is
    known, what of the run is left: Ctrl-C exit 130, SIGTERM 143, else exit 2.

    A write the failure rolled back (the exception's ``rolled_back``) has left nothing: no
    temporary, no new file, every overwritten file as it was, no folder it made. An interrupt
    that came after the last file was in place (every map is written then) or before the
    writing began says no more than that; a failed clean-up names what is left.
    """
    from ..world.mapgen import CleanupFailed

    cause = error.__cause__ if isinstance(error, CleanupFailed) else error
    if cause is None:  # every map written, but a kept old file could not be removed
        return WriteFailed(f"every map is written to {error.out_dir}, but {error}")
    line = what_failed(cause)
    if isinstance(error, CleanupFailed):
        line = f"{line}; {error}"
    elif getattr(error, "rolled_back", None) is not None:
        line = f"{line}; {what_is_left(error.rolled_back)}"
        if isinstance(error, OSError) and error.errno == errno.ENOSPC:
            line += "; free some space and rerun"
    if isinstance(cause, Terminated):
        return MapsTerminated(line)
    if isinstance(cause, KeyboardInterrupt):
        return KeyboardInterrupt(line)
    return WriteFailed(line)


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
    except (KeyboardInterrupt, OSError) as error:
        raise stopped(error) from None
    for name in dict.fromkeys(g.family for g in maps):
        drawn = [g for g in maps if g.family == name]
        draws = sum(g.draws for g in drawn)
        print(f"{name}: {len(drawn)} maps ({draws} draws) in {args.out}/{name}_*.txt",
              file=sys.stderr)
    return 0
