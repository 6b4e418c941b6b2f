"""The one check of a command that fails as the README promises: one line on stderr, exit 2
(``aql: error: ...``), naming the problem. Imported by the command-line tests (pytest puts this
folder on the path)."""

from __future__ import annotations

import re

PROGRESS = re.compile(r"^[a-z+]+: \d+/\d+ runs")  # a progress line is not an error line


def one_line_error(capsys, code, expected, status=2):
    """Assert that the command exited ``status`` with exactly one line on stderr besides progress
    (``aql: error:`` for exit 2, ``aql:`` for a signal) holding ``expected``; return the line."""
    err = capsys.readouterr().err
    assert code == status, err
    lines = [l for l in err.strip().splitlines() if not PROGRESS.match(l)]
    assert len(lines) == 1 and lines[0].startswith("aql: error:" if status == 2 else "aql:"), err
    assert expected in lines[0], err
    return lines[0]
