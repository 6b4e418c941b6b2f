"""The claims ledger's inventory (aql.analysis.claims): well-formed, complete, tied to METHOD.md.

The paper's text is not in the repository, so the quotes cannot be checked
against it here unless ``AQL_PAPER_TEXT`` names a copy of the extracted text.
"""

from __future__ import annotations

import dataclasses
import os
import re
from pathlib import Path

import pandas as pd
import pytest

from aql.analysis import claims as ledger
from aql.analysis.claims import CLAIMS, Claim, claims_table
from aql.paths import ROOT

# the notebooks of the repository, as its files say (not the registry, which the test holds to them)
ALLOWED_NOTEBOOKS = {p.stem for p in (ROOT / "notebooks").glob("*.ipynb") if not re.search(r"_world\d+$", p.stem)}
SLUG = re.compile(r"^[a-z0-9]+(?:-[a-z0-9]+)*$")
SECTION = re.compile(r"^(Abstract|I|II|III|III-A|III-B|IV|IV-A|IV-B|V|Table I|Table II"
                     r"|Fig\. [1-6] caption)$")
FIELDS = ("id", "section", "quote", "kind", "scope", "readings", "measure", "notebook", "testable")


def method_questions() -> set[int]:
    """Numbers of METHOD.md's open-questions table: its rows that start with ``| <number> |``."""
    text = (ROOT / "METHOD.md").read_text(encoding="utf-8")
    return {int(m.group(1)) for m in re.finditer(r"^\|\s*(\d+)\s*\|", text, flags=re.MULTILINE)}


def test_claim_is_a_frozen_dataclass_with_the_ledger_fields():
    assert tuple(f.name for f in dataclasses.fields(Claim)) == FIELDS
    with pytest.raises(dataclasses.FrozenInstanceError):
        CLAIMS[0].id = "changed"


def test_ids_unique_and_slug_like():
    ids = [c.id for c in CLAIMS]
    assert len(ids) == len(set(ids))
    bad = [i for i in ids if not SLUG.match(i) or len(i) > 60]
    assert not bad


def test_every_field_filled_and_of_the_right_kind():
    assert isinstance(CLAIMS, tuple) and len(CLAIMS) >= 80
    for c in CLAIMS:
        assert isinstance(c, Claim)
        for name in ("id", "section", "quote", "measure"):
            value = getattr(c, name)
            assert isinstance(value, str) and value.strip() == value and value, (c.id, name)
        assert SECTION.match(c.section), (c.id, c.section)
        assert c.kind in ledger.KINDS, c.id
        assert c.scope in ledger.SCOPES, c.id
        assert isinstance(c.readings, tuple), c.id
        assert all(type(n) is int for n in c.readings), c.id
        assert list(c.readings) == sorted(set(c.readings)), c.id
        assert isinstance(c.notebook, str), c.id
        assert type(c.testable) is bool, c.id
        assert "  " not in c.quote and "\n" not in c.quote, c.id


def test_quotes_carry_no_broken_ligature_or_known_pdf_damage():
    for c in CLAIMS:
        assert not set(c.quote) & set(ledger.LIGATURES), c.id
        for broken, _ in ledger.PDF_FIXES:
            assert broken not in c.quote, (c.id, broken)


def test_notebooks_are_allowed_names():
    assert set(ledger.NOTEBOOKS) == ALLOWED_NOTEBOOKS
    for c in CLAIMS:
        assert c.notebook == "" or c.notebook in ALLOWED_NOTEBOOKS, (c.id, c.notebook)


def test_readings_are_numbers_of_method_md_table():
    questions = method_questions()
    assert set(range(1, 19)) <= questions  # the table as the ledger was written against
    for c in CLAIMS:
        assert set(c.readings) <= questions, (c.id, sorted(set(c.readings) - questions))
    for group in (ledger.QL_RUN, ledger.AQL_RUN, ledger.GREEDY_RUN):
        assert set(group) <= questions


def test_every_result_is_testable_and_depends_on_the_map():
    results = [c for c in CLAIMS if c.scope == "result"]
    assert len(results) >= 15
    for c in results:
        assert c.testable, c.id
        assert 1 in c.readings, c.id  # the map (METHOD.md #1)
        assert c.notebook, c.id


def test_untestable_claims_have_no_notebook():
    untestable = [c for c in CLAIMS if not c.testable]
    assert untestable
    for c in untestable:
        assert c.notebook == "", c.id
        assert c.scope in ("background", "property"), c.id


@pytest.mark.parametrize("number", ["287", "35", "81", "33", "975.7", "971.3"])
def test_section_iv_b_numbers_appear_in_quantitative_quotes(number):
    pattern = re.compile(rf"(?<![\d.]){re.escape(number)}(?![\d]|\.\d)")
    assert any(pattern.search(c.quote) for c in CLAIMS
               if c.kind == "quantitative" and c.section == "IV-B"), number


def test_every_scope_and_kind_occurs():
    assert {c.scope for c in CLAIMS} == set(ledger.SCOPES)
    assert {c.kind for c in CLAIMS} == set(ledger.KINDS)


def test_recurring_themes_name_claims_in_reading_order():
    order = {c.id: i for i, c in enumerate(CLAIMS)}
    for theme, ids in ledger.RECURRING.items():
        assert len(ids) >= 2, theme
        assert all(i in order for i in ids), theme
        assert [order[i] for i in ids] == sorted(order[i] for i in ids), theme


def test_claims_table_one_row_per_claim():
    table = claims_table()
    assert isinstance(table, pd.DataFrame)
    assert list(table.columns) == list(FIELDS)
    assert len(table) == len(CLAIMS)
    assert table["id"].tolist() == [c.id for c in CLAIMS]
    for row, c in zip(table.itertuples(index=False), CLAIMS):
        assert row.readings == " ".join(f"#{n}" for n in c.readings)
        assert row.quote == c.quote and row.testable == c.testable
    one = next(c for c in CLAIMS if c.readings == (1, 2))
    assert table.set_index("id").loc[one.id, "readings"] == "#1 #2"


def test_normalize_paper_text_applies_the_documented_fixes():
    raw = ("It extends Qlearning, a\nwell-known scheme. signi\ufb01cantly\n\n ﬂight; in the -greedy "
           "method, the  value is")
    assert ledger.normalize_paper_text(raw) == (
        "It extends Q-learning, a well-known scheme. significantly flight; in the \u03b5-greedy "
        "method, the \u03b5 value is")


def test_missing_quotes_finds_joined_pieces_and_reports_absent_ones():
    joined = next(c for c in CLAIMS if ledger.QUOTE_JOINER in c.quote)
    first, second = joined.quote.split(ledger.QUOTE_JOINER)
    text = f"{first} some other column text. {second}"
    missing = ledger.missing_quotes(text)
    assert joined.id not in missing
    assert len(missing) == len(CLAIMS) - 1


@pytest.mark.skipif(not os.environ.get("AQL_PAPER_TEXT"),
                    reason="AQL_PAPER_TEXT does not name a copy of the paper's extracted text")
def test_every_quote_is_in_the_paper():
    text = Path(os.environ["AQL_PAPER_TEXT"]).read_text(encoding="utf-8")
    assert ledger.missing_quotes(text) == []
