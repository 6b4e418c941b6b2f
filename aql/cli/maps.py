"""``aql maps generate``: maps drawn from what the paper's text fixes (to come)."""

from __future__ import annotations


def add_parser(commands) -> None:
    commands.add_parser("maps", help="generate maps from the paper's constraints (to come)")


def main(args) -> int:
    from . import UsageError

    raise UsageError("aql maps: not yet available")
