"""``aql reproduce [NAMES] [-p NAME VALUE] [--output-dir DIR]``: every notebook through papermill.

Its arguments are parsed by :mod:`aql.notebook.reproduce`, which does the work;
this module only lists the command in ``aql --help``.
"""

from __future__ import annotations


def add_parser(commands) -> None:
    commands.add_parser(
        "reproduce", add_help=False,
        help="execute the notebooks headlessly, regenerating data/, figures/, notebooks/ "
             "('aql reproduce --help' for its options)")


def main(args) -> int:  # never reached: aql.cli.main hands the arguments over first
    from ..notebook import reproduce

    return reproduce.main([])
