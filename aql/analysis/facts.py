"""What a verdict quotes: each number (or named value) under a key, with what it means.

A notebook's verdict is a :class:`Verdict`: its markdown text and the table of every value the
text quotes, which the notebook writes to ``data/<notebook>_verdict.csv``. The text is built
from a :class:`Facts` alone, so every number a verdict quotes can be found in data/.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import pandas as pd


class Verdict(NamedTuple):
    text: str
    facts: pd.DataFrame


def _plain(value):
    """A numpy scalar as the Python value it holds; other values as they are."""
    if isinstance(value, np.generic):
        return value.item()
    if value is pd.NA:
        return None
    return value


def _cell(value) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return repr(value)
    return str(value)


class Facts:
    """The values a verdict quotes, each under a key with what it means.

    ``facts.add(key, value, meaning)`` records a value and returns it; the verdict's text uses
    only values so recorded; :meth:`table` is what the notebook writes to data/.
    """

    def __init__(self):
        self._rows: list[dict] = []
        self._values: dict = {}

    def add(self, key: str, value, meaning: str):
        if key in self._values:
            raise KeyError(f"fact {key!r} recorded twice")
        value = _plain(value)
        self._values[key] = value
        self._rows.append({"fact": key, "value": value, "meaning": meaning})
        return value

    def __getitem__(self, key: str):
        return self._values[key]

    def __contains__(self, key: str) -> bool:
        return key in self._values

    def once(self, key: str, value, meaning: str):
        """:meth:`add`, or the value already recorded under ``key``."""
        return self._values[key] if key in self._values else self.add(key, value, meaning)

    def table(self) -> pd.DataFrame:
        return pd.DataFrame([{**row, "value": _cell(row["value"])} for row in self._rows],
                            columns=["fact", "value", "meaning"])
