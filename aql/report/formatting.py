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


def plural(n: int, word: str, plural_form: str | None = None) -> str:
    """"1 map", "3 maps": ``n`` and the word, in the plural (``word`` + "s" unless given) but for 1."""
    return f"{n} {word if n == 1 else (plural_form or word + 's')}"


def listing(items) -> str:
    """"a", "a and b", "a, b and c"; "none" for no item."""
    items = [str(i) for i in items]
    if not items:
        return "none"
    return items[0] if len(items) == 1 else ", ".join(items[:-1]) + " and " + items[-1]
