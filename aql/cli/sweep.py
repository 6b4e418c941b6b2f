"""``aql sweep SPEC.yaml``: many runs over maps, readings and seeds (to come)."""

from __future__ import annotations


def add_parser(commands) -> None:
    commands.add_parser("sweep", help="run a sweep spec (to come)")


def main(args) -> int:
    from . import UsageError

    raise UsageError("aql sweep: not yet available")
