"""Who writes what in ``data/``: every producer, what it reads of the others, and the order they run in.

A producer writes ``data/<name>.csv`` and ``data/<name>_*.csv`` (each with its sidecar), and a
notebook also its figures and ``data/<name>_verdict.md``. ``make reproduce`` runs the notebooks
in :data:`NOTEBOOKS`' order (:mod:`aql.notebook.reproduce`), which puts each after every producer
it reads; the claims ledger names the writer of each file it reads (:func:`writer_of`); the
README writer takes a verdict block from each notebook. The benchmarks are run by ``make
benchmark`` alone (they time this machine), and their tables are inputs of the ledger.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Producer:
    name: str  # the prefix of what it writes: data/<name>.csv, data/<name>_*.csv
    reads: tuple[str, ...] = ()  # the producers whose data files it reads
    script: str = ""  # a benchmark's script and command; empty for a notebook

    @property
    def notebook(self) -> bool:
        return not self.script

    @property
    def writer(self) -> str:
        """The file that writes it, as a reader would look for it."""
        return f"notebooks/{self.name}.ipynb" if self.notebook else self.script


FIGURES = ("table1_2_algorithms", "fig1_block_diagram", "fig2_traces", "fig3_map", "fig4_learning_curve",
           "fig5_q_values", "fig6_optimal_path")
BENCHMARKS = (Producer("benchmark", script="benchmarks/speed.py (make benchmark)"),
              Producer("cost", script="benchmarks/cost.py (make benchmark)"))
_STUDIES = (
    Producer("readings"),
    Producer("map_ensemble", reads=("readings",)),  # the reconstruction's summary by reading
    Producer("inference"),
    Producer("paper_world", reads=("inference",)),  # the consistent cells it saves (aql/maps/consistent)
    Producer("statistics", reads=("readings", "inference")),  # the factorial's cells, the saved cells
    Producer("stochastic", reads=("inference",)),  # the consistent cells (its favoured reading)
    Producer("gymnasium_envs"),
)
_BEFORE_CLAIMS = tuple(Producer(name) for name in FIGURES) + _STUDIES
PRODUCERS = _BEFORE_CLAIMS + (
    Producer("claims", reads=tuple(p.name for p in _BEFORE_CLAIMS + BENCHMARKS)),  # every one
) + BENCHMARKS
BY_NAME = {p.name: p for p in PRODUCERS}
NOTEBOOKS = tuple(p.name for p in PRODUCERS if p.notebook)  # in the order make reproduce runs them


def writer_of(name: str) -> str:
    """The notebook or command that writes ``data/<name>.csv``: the producer whose name is the
    longest prefix of ``name`` (``fig4_learning_curve_verdict`` is fig4_learning_curve's)."""
    best = max((p for p in BY_NAME if name == p or name.startswith(p + "_")), key=len, default=None)
    return BY_NAME[best].writer if best else "no notebook of this repository"


def order_errors(producers=PRODUCERS) -> list[str]:
    """Each producer that reads one not run before it, or one that does not exist (none: the
    order is right)."""
    errors, seen = [], set()
    for producer in producers:
        for read in producer.reads:
            if read not in BY_NAME:
                errors.append(f"{producer.name} reads {read}, which is no producer")
            elif BY_NAME[read].notebook and read not in seen:
                errors.append(f"{producer.name} reads {read}, which runs after it")
        seen.add(producer.name)
    return errors
