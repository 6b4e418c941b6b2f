"""The one registry of producers (aql.producers): who writes each data file, what each reads, the
order make reproduce runs them in; held here to the repository's own files."""

from __future__ import annotations

import json
import re

import pytest

from aql.notebook import reproduce
from aql.paths import DATA_DIR, ROOT
from aql.producers import BY_NAME, NOTEBOOKS, PRODUCERS, Producer, order_errors, writer_of


def test_the_notebooks_are_the_repositorys():
    files = {p.stem for p in (ROOT / "notebooks").glob("*.ipynb") if not re.search(r"_world\d+$", p.stem)}
    assert set(NOTEBOOKS) == files
    assert reproduce.ORDER == NOTEBOOKS
    assert [p.stem for p in reproduce.notebooks()] == list(NOTEBOOKS)


def test_each_producer_runs_after_what_it_reads():
    assert order_errors() == []
    assert NOTEBOOKS[-1] == "claims" and set(BY_NAME["claims"].reads) == set(BY_NAME) - {"claims"}


def test_a_wrong_order_is_named():
    a, b = Producer("readings"), Producer("map_ensemble", reads=("readings",))
    assert order_errors((a, b)) == []
    assert order_errors((b, a)) == ["map_ensemble reads readings, which runs after it"]
    assert order_errors((Producer("x", reads=("nothing",)),)) == ["x reads nothing, which is no producer"]


@pytest.mark.parametrize("name,writer", [
    ("claims", "notebooks/claims.ipynb"),
    ("claims_verdict", "notebooks/claims.ipynb"),
    ("fig4_learning_curve_headline", "notebooks/fig4_learning_curve.ipynb"),
    ("map_ensemble_by_reading", "notebooks/map_ensemble.ipynb"),  # not readings' (no prefix)
    ("readings_factorial_cells", "notebooks/readings.ipynb"),
    ("cost", "benchmarks/cost.py (make benchmark)"),
    ("costs", "no notebook of this repository"),  # a prefix only up to an underscore
    ("inference", "notebooks/inference.ipynb"),
])
def test_the_writer_of_a_file_is_its_longest_producer_prefix(name, writer):
    assert writer_of(name) == writer


def test_every_committed_table_has_a_producer():
    orphans = [p.name for p in DATA_DIR.glob("*.csv") if writer_of(p.stem) == "no notebook of this repository"]
    assert orphans == []


def code_of_notebook(name: str) -> str:
    cells = json.loads((ROOT / "notebooks" / f"{name}.ipynb").read_text(encoding="utf-8"))["cells"]
    return "\n".join("".join(c["source"]) for c in cells if c["cell_type"] == "code")


@pytest.mark.parametrize("name", NOTEBOOKS)
def test_a_notebook_reads_only_what_the_registry_says(name):
    """Every data/<file> its code names is its own or a producer's it lists as read; the consistent
    cells the inference saves under aql/maps/consistent/ are the inference's."""
    named = set(re.findall(r"data/([a-z0-9_]+)\.(?:csv|parquet|json|md)", code_of_notebook(name)))
    producers = {p.name for p in PRODUCERS if p.writer in {writer_of(f) for f in named}}
    code = code_of_notebook(name)
    if "consistent_readings(" in code or 'MAPS_DIR / "consistent"' in code:  # the cells inference saves
        producers.add("inference")
    assert producers <= set(BY_NAME[name].reads) | {name}, (named, producers)
