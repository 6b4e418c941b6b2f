"""How a number is written in a sentence: one formatter for each way, shared by every text."""

from __future__ import annotations

import pandas as pd


def never_or_integer(x) -> str:
    """An episode as a whole number, or "never" where there is none (NaN, None)."""
    return "never" if pd.isna(x) else f"{x:.0f}"


def median_iqr(row, quantity: str) -> str:
    """"median [q1–q3]" of a :func:`aql.analysis.convergence.headline` row's ``quantity``:
    'convergence' (a quantile past the last episode is "never") or 'final' ("—" if no run
    reached a goal)."""
    m, q1, q3 = row[f"{quantity}_median"], row[f"{quantity}_q1"], row[f"{quantity}_q3"]
    if quantity == "convergence":
        return f"{never_or_integer(m)} [{never_or_integer(q1)}–{never_or_integer(q3)}]"
    return "—" if pd.isna(m) else f"{m:.0f} [{q1:.0f}–{q3:.0f}]"
