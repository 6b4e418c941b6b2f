"""The claims ledger: every claim of the paper (:data:`aql.analysis.claims.CLAIMS`) with a verdict.

Two halves.

**What this notebook measures** (``notebooks/claims.ipynb``), for the claims no
other notebook gives a number: a small study through the engine
(:func:`study_specs`: both algorithms on the reconstruction and on the first
generated map of each family, under the default readings and METHOD.md #4's
alternative, with per-episode records; Q-learning and the accelerated
algorithm under constant temperatures; both algorithms on the reconstruction
with its fail cells removed), a few runs kept whole for their value tables
(:func:`table_run_facts`), and the facts of the setup that the code and the
map decide (:func:`setup_facts`). All of it goes to ``data/claims_measured.csv``
(fact, value, meaning), the per-episode curves to ``data/claims_episodes.csv``.

**The ledger** (:func:`build_ledger`, written to ``data/claims.csv``, columns
:data:`LEDGER_COLUMNS`): one evaluator per claim reads the data files the
notebooks wrote (``data/<name>.csv``, :class:`Sources`) and returns our numbers
(column ``ours``), one verdict of :data:`VERDICTS`, a note and the files read
(``source``). An evaluator computes nothing another notebook already computes; it
compares. Every threshold a verdict uses is in :data:`RULES` (the notebook
writes them to ``data/claims_rules.csv``), every number of the paper comes
from :data:`aql.analysis.convergence.PAPER` or from the claim's own words. A
data file that is missing stops the ledger with :class:`MissingDataError`,
which names the file and the notebook (or command) that writes it.

The verdicts:

- ``agrees``: what we measure is what the paper says, under the readings and
  on the maps we ran;
- ``differs``: it is not, under any of them;
- ``depends on an open reading``: it agrees under some of the readings or
  maps the text allows and not under others (the note says which);
- ``not testable here``: nothing in this repository measures it (a statement
  about the literature, another method, a real robot).
"""

from __future__ import annotations

import functools
import inspect
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, NamedTuple

import numpy as np
import pandas as pd

from ..producers import NOTEBOOKS, writer_of
from .claims import CLAIMS, Claim, claims_table

AGREES, DIFFERS, UNTESTABLE, DEPENDS = (
    "agrees", "differs", "not testable here", "depends on an open reading")
VERDICTS = (AGREES, DIFFERS, UNTESTABLE, DEPENDS)
# The shares of the inference's worlds in which a claim holds (aql.analysis.worlds), each with its
# 90% interval: under the prior, given Q-learning's numbers, given both algorithms' numbers.
WORLD_COLUMNS = tuple(f"p_holds_{w}{end}" for w in ("prior", "given_ql", "joint") for end in ("", "_low", "_high"))
LEDGER_COLUMNS = ("id", "section", "quote", "kind", "scope", "readings", "ours", "verdict",
                  "by_construction", "note", "predicate", *WORLD_COLUMNS, "notebook", "source")

# Every threshold a verdict uses: name -> (value, what it decides). The notebook writes them to
# data/claims_rules.csv, so a number a note quotes from here is in data/ too.
RULES = {
    "convergence_tolerance": (30.0, "episodes either side of the paper's convergence episode within which "
                              "our median counts as matching it (the inference's tolerance)"),
    "final_tolerance": (0, "actions either side of the paper's final path length (exact, as the inference)"),
    "reward_tolerance": (2.5, "either side of the paper's 'total received reward' (the inference's tolerance)"),
    "reward_precision": (0.05, "half a unit of the last digit the paper prints for its 'total received reward' "
                         "(975.7, 971.3): a reading reproduces it if one of our runs gives it to this precision"),
    "early_episodes": (20, "'the early stage of episode': the first this many episodes (the inference's)"),
    "one_run_share": (0.1, "share of a map's runs that must show a remark the paper makes of its one run for the "
                      "map to show it (a run like the paper's is no rare accident there)"),
    "always": (0.99, "share of Q-learning's early training episodes that must end in a fail state for "
               "'always fell into one of fail states'"),
    "exploitation": (0.5, "mean Boltzmann probability of the greedy action at tau = tau_min along the final "
                     "greedy path above which the choice is 'in the focus of exploitation' (the greedy action "
                     "more likely than all the others together)"),
    "only_max": (0.99, "Boltzmann probability of the greedy action at tau = tau_min for 'selects only the "
                 "action with the maximum Q value' at a state"),
    "only_max_share": (0.9, "share of the final path's states where it must hold"),
    "more_margin": (0.02, "relative margin by which one median of distinct pairs (states) visited must "
                    "exceed the other to count as 'more'"),
    "exploration_by": (200, "episode by which the distinct pairs and states taken are compared for 'more "
                       "exploratory' (tau reaches its floor at episode 199; by episode 500 every variant that "
                       "reaches a goal has taken nearly every reachable pair)"),
    "majority": (0.5, "share of the accelerated agent's fail moves already blamed (pF > 0) for 'QF predicts "
                 "the fail state'"),
    "almost_same": (1.2, "largest ratio of a training step's time with the fail-value bookkeeping (QF in "
                    "the choice, the trace, QF following tau), its blames set apart, to its time without, "
                    "on the same trajectories (data/cost.csv), that counts as 'almost the same'"),
    "numerous": (50, "episodes: a median convergence episode at least this late counts as 'numerous trials'"),
    "many_updates": (100, "eq. (1) updates (median over seeds) that count as 'visited many times'"),
    "q_star_tolerance": (0.01, "relative gap |QN - Q*| / |Q*| within which a pair's value counts as at the "
                         "world's fixed point Q* (Fig. 5's 1%)"),
    "theorem_share": (0.99, "share of the pairs updated at least many_updates times that must sit at Q* for "
                      "'converges as pairs are visited many times'"),
    "converged_most": (0.5, "share of seeds in which such a pair must have converged"),
    "settled": (0.9, "share of runs reaching a goal whose QN along the final path sits at its fixed point "
                "for 'the same values' under a temperature schedule"),
    "settled_gap": (1e-6, "largest |sum of QN along the final path - its fixed point| that counts as settled"),
    "material_share": (0.25, "difference in the share of runs converging that makes two readings' results "
                       "differ"),
    "significance": (0.05, "Wilcoxon p below which a paired difference counts as significant"),
    "l_constant": (0.95, "share of fail episodes with l = 2c on every map above which l does not depend "
                   "on the map"),
    "optimum_share": (0.5, "share of runs ending on the shortest path for 'converge to the optimal'"),
    "exact_gap": (1e-9, "largest numerical gap that counts as an identity (eq. (2), the blame)"),
    "paper_margin_share": (0.5, "share of the paper's margin (287 - 81 = 206 episodes) by which the accelerated "
                           "median convergence episode must precede Q-learning's for a claim of a margin "
                           "('significantly', 'convincingly') to hold in a world"),
    "posterior_agrees": (0.9, "share of the posterior given Q-learning's numbers (the inference's worlds) in "
                         "whose worlds a claim about the worlds must hold for 'agrees'"),
    "posterior_differs": (0.1, "share at or below which it 'differs'; between the two it 'depends', and "
                          "the ledger says how much"),
}


def rule(name: str):
    return RULES[name][0]


def rules_table() -> pd.DataFrame:
    return pd.DataFrame([{"rule": k, "value": repr(v) if isinstance(v, float) else str(v), "meaning": m}
                         for k, (v, m) in RULES.items()], columns=["rule", "value", "meaning"])


# --- the data files ----------------------------------------------------------------------------

def notebook_of(name: str) -> str:
    """The notebook (a name of :data:`aql.producers.NOTEBOOKS`) that writes ``data/<name>.csv``,
    or "" for a file no notebook writes (the benchmarks'; :func:`aql.producers.writer_of`)."""
    writer = writer_of(name)
    stem = writer.removeprefix("notebooks/").removesuffix(".ipynb")
    return stem if stem in NOTEBOOKS else ""


class MissingDataError(FileNotFoundError):
    """A data file the ledger reads is not there; the message names it and what writes it."""

    def __init__(self, path: Path, name: str):
        self.path, self.name = path, name
        writer = writer_of(name)
        how = (f"run `python -m aql reproduce {writer[len('notebooks/'):-len('.ipynb')]}`"
               if writer.startswith("notebooks/") else f"run {writer}")
        from ..paths import ROOT

        shown = path.relative_to(ROOT) if path.is_relative_to(ROOT) else path
        super().__init__(f"data file {shown} is missing: it is written by {writer}; {how} first")

    def _render_traceback_(self):  # one line in a notebook
        return [f"MissingDataError: {self}"]


class MissingFactError(KeyError):
    """A data file without the row (fact, reading, ...) the ledger needs."""

    def __str__(self):
        return str(self.args[0])

    def _render_traceback_(self):
        return [f"MissingFactError: {self}"]


def parse_value(text):
    """A fact's value as written by :meth:`aql.analysis.facts.Facts.table`: int, float, bool,
    None (empty) or the text itself."""
    if text is None or (isinstance(text, float) and math.isnan(text)):
        return None
    if not isinstance(text, str):
        return text
    if text == "":
        return None
    if text in ("True", "False"):
        return text == "True"
    try:
        return int(text)
    except ValueError:
        pass
    try:
        return float(text)
    except ValueError:
        return text


class FactTable:
    """The (fact, value, meaning) rows of one data file, by fact."""

    def __init__(self, name: str, table: pd.DataFrame):
        self.name = name
        self.values = {str(f): parse_value(v) for f, v in zip(table["fact"], table["value"])}
        meanings = table["meaning"] if "meaning" in table else [""] * len(table)
        self.meanings = {str(f): str(m) for f, m in zip(table["fact"], meanings)}

    def meaning(self, key: str) -> str:
        self[key]  # noqa: B018  (raises if absent)
        return self.meanings[key]

    def __getitem__(self, key: str):
        if key not in self.values:
            raise MissingFactError(f"data/{self.name}.csv has no fact {key!r}")
        return self.values[key]

    def get(self, key: str, default=None):
        return self.values.get(key, default)

    def __contains__(self, key: str) -> bool:
        return key in self.values

    def keys(self):
        return self.values.keys()


class Sources:
    """The data files, read once each; every file read is remembered for the ledger's source
    column (:meth:`track`)."""

    def __init__(self, data_dir: str | Path | None = None, own_dir: str | Path | None = None,
                 sweeps_dir: str | Path | None = None):
        from ..paths import DATA_DIR, SWEEPS_DIR

        self.data_dir = Path(data_dir) if data_dir else DATA_DIR
        self.own_dir = Path(own_dir) if own_dir else self.data_dir  # where data/claims_*.csv are
        self.sweeps_dir = Path(sweeps_dir) if sweeps_dir else SWEEPS_DIR
        self._tables: dict[str, pd.DataFrame] = {}
        self._used: list[str] = []

    def path(self, name: str) -> Path:
        own = name == "claims" or name.startswith("claims_")
        return (self.own_dir if own else self.data_dir) / f"{name}.csv"

    def exists(self, name: str) -> bool:
        return self.path(name).is_file()

    def table(self, name: str) -> pd.DataFrame:
        """``data/<name>.csv`` as a DataFrame; :class:`MissingDataError` if it is not there."""
        if name not in self._tables:
            path = self.path(name)
            if not path.is_file():
                raise MissingDataError(path, name)
            self._tables[name] = pd.read_csv(path, keep_default_na=False, na_values=["", "nan", "NaN"])
        if name not in self._used:
            self._used.append(name)
        return self._tables[name]

    def facts(self, name: str) -> FactTable:
        """A (fact, value, meaning) file, values read as written (:func:`parse_value`)."""
        if name not in self._tables:
            path = self.path(name)
            if not path.is_file():
                raise MissingDataError(path, name)
            self._tables[name] = pd.read_csv(path, dtype=str, keep_default_na=False)
        if name not in self._used:
            self._used.append(name)
        return FactTable(name, self._tables[name])

    def spec_readings(self, spec: str) -> dict[str, dict]:
        """The named readings of ``data/sweeps/<spec>.yaml``: name -> options."""
        import yaml

        path = self.sweeps_dir / f"{spec}.yaml"
        if not path.is_file():
            raise MissingDataError(path, spec)
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
        return {r["name"]: {k: v for k, v in r.items() if k != "name"} for r in data.get("readings", [])}

    def reading_named(self, spec: str, **options) -> str:
        """The name of the reading of ``spec`` whose options are exactly ``options``."""
        for name, given in self.spec_readings(spec).items():
            if given == options:
                return name
        raise MissingFactError(f"data/sweeps/{spec}.yaml has no reading with exactly {options}")

    def track(self):
        """Start recording which files are read; returns the list that fills."""
        self._used = []
        return self._used


# --- formatting ----------------------------------------------------------------------------------

def truthy(x) -> bool:
    """A boolean cell as read from a CSV ('True'/'False' text or a bool)."""
    return x.strip().lower() == "true" if isinstance(x, str) else bool(x)


def is_nan(x) -> bool:
    return x is None or (isinstance(x, (float, np.floating)) and math.isnan(x))


def num(x, digits: int = 3) -> str:
    """A number as a reader wants it: 1,000; 343; 0.0343; 975.0 (never more digits than it has)."""
    if is_nan(x):
        return "—"
    if isinstance(x, (bool, np.bool_)):
        return str(bool(x))
    if isinstance(x, (int, np.integer)) or (isinstance(x, float) and x.is_integer() and abs(x) < 1e15):
        return f"{int(x):,}"
    if abs(x) >= 100:
        return f"{x:,.1f}"
    return f"{x:.{digits}g}"


def episode(x) -> str:
    """A median convergence episode; NaN reads 'never'."""
    return "never" if is_nan(x) else f"{x:.0f}"


def share(k, n) -> str:
    return f"{num(k)} of {num(n)}"


def pct(x) -> str:
    return "—" if is_nan(x) else f"{100 * x:.0f}%"


def listing(items) -> str:
    items = list(items)
    if not items:
        return "none"
    return items[0] if len(items) == 1 else ", ".join(items[:-1]) + " and " + items[-1]


def combine(*verdicts: str) -> str:
    """The verdict of a claim that is the conjunction of parts: 'differs' if any part differs,
    'depends' if none differs and one depends, 'agrees' if all agree."""
    parts = [v for v in verdicts if v != UNTESTABLE]
    if not parts:
        return UNTESTABLE
    if DIFFERS in parts:
        return DIFFERS
    if DEPENDS in parts:
        return DEPENDS
    return AGREES


def over(worlds) -> str:
    """The verdict over (label, holds) pairs: all hold -> agrees, none -> differs, else depends."""
    values = [bool(h) for _, h in worlds]
    if not values:
        raise ValueError("no world to judge the claim in")
    if all(values):
        return AGREES
    if not any(values):
        return DIFFERS
    return DEPENDS


def _grouped(labels) -> str:
    """Labels, those that are (map, reading) pairs grouped by map: 'walls_000 (default, #4)'."""
    plain = [label for label in labels if not isinstance(label, tuple)]
    maps: dict[str, list[str]] = {}
    for label in labels:
        if isinstance(label, tuple):
            maps.setdefault(label[0], []).append(label[1])
    return listing(plain + [f"{m} ({', '.join(r)})" for m, r in maps.items()])


def notes(*parts: str) -> str:
    """A note of several clauses: the non-empty ones, joined by '; '."""
    return "; ".join(p for p in parts if p)


def split_note(worlds) -> str:
    holds = [label for label, h in worlds if h]
    fails = [label for label, h in worlds if not h]
    if holds and fails:
        return f"holds for {_grouped(holds)}; not for {_grouped(fails)}"
    return ""


# --- the paper's numbers from its own words ------------------------------------------------------

CLAIM_BY_ID = {c.id: c for c in CLAIMS}


def quoted_numbers(claim_id: str) -> list[float]:
    """The numbers in a claim's quote, in order ("1,000" is 1000; a hyphen before a digit is a sign)."""
    text = CLAIM_BY_ID[claim_id].quote
    return [float(m.replace(",", "")) for m in re.findall(r"-?\d[\d,]*(?:\.\d+)?", text)]


# --- an entry of the ledger ----------------------------------------------------------------------

class Entry(NamedTuple):
    numbers: str
    verdict: str
    note: str = ""
    by_construction: bool = False
    """True when the verdict holds by construction: the code or the map was made to satisfy the
    claim (a setup fact the code fixes, a map drawn to meet it), so the agreement is no evidence;
    the note says why."""


EVALUATORS: dict[str, Callable[["Sources"], Entry]] = {}


def construction(why: str):
    """Mark an evaluator's verdict as holding by construction (:attr:`Entry.by_construction`), with
    ``why`` added to its note: the code or the map was made to satisfy the claim, so agreement is
    no evidence about the paper. Apply it under :func:`evaluates`."""
    def mark(function):
        @functools.wraps(function)
        def marked(*args):
            e = function(*args)
            note = f"by construction: {why}" + (f"; {e.note}" if e.note else "")
            return e._replace(by_construction=True, note=note)
        return marked
    return mark


def evaluates(*ids: str):
    """Register an evaluator for the claims ``ids``."""
    def register(function):
        for claim_id in ids:
            if claim_id in EVALUATORS:
                raise ValueError(f"claim {claim_id!r} has two evaluators")
            if claim_id not in CLAIM_BY_ID:
                raise ValueError(f"no claim {claim_id!r}")
            EVALUATORS[claim_id] = function
        return function
    return register


def evaluate(claim: Claim, sources: Sources) -> dict:
    """One ledger row: the claim's fields, its numbers, verdict, note, and the files read."""
    used = sources.track()
    function = EVALUATORS.get(claim.id)
    if function is None:
        raise KeyError(f"claim {claim.id!r} has no evaluator")
    entry = _call(function, claim, sources)
    if entry.verdict not in VERDICTS:
        raise ValueError(f"claim {claim.id!r}: verdict {entry.verdict!r} is not one of {VERDICTS}")
    return {"ours": entry.numbers, "verdict": entry.verdict, "by_construction": bool(entry.by_construction),
            "note": entry.note, "source": " ".join(f"data/{n}.csv" for n in used)}


def entry(claim_id: str, sources: Sources) -> Entry:
    """The :class:`Entry` of one claim (its evaluator on ``sources``)."""
    return _call(EVALUATORS[claim_id], CLAIM_BY_ID[claim_id], sources)


def _call(function, claim, sources):
    parameters = inspect.signature(function).parameters
    return function(sources, claim) if len(parameters) > 1 else function(sources)


# Claims whose test is a predicate over the inference's worlds (aql.analysis.worlds.PREDICATES). The
# verdict of a claim about the worlds (a predicate of level "world") follows its share of the posterior
# given Q-learning's numbers (:func:`world_verdict`); a claim about one run (the paper's numbers) keeps
# its evaluator's verdict, and the shares say how likely one run in those worlds is to show it.
CLAIM_PREDICATES = {
    "aql-verified-grid-world": "aql_faster",
    "aql-faster-intro": "aql_faster",
    "aql-faster-iv-b": "aql_faster",
    "aql-faster-optimal-path-fig5": "aql_faster",
    "aql-faster-abstract": "aql_faster_by_paper_margin",
    "aql-convincingly-better-intro": "aql_faster_by_paper_margin",
    "aql-performance-enhanced": "aql_faster_by_paper_margin",
    "aql-significantly-faster-v": "aql_faster_by_paper_margin",
    "rl-numerous-trials": "ql_numerous_trials",
    "ql-needs-much-experience": "ql_numerous_trials",
    "qt-converges-in-500-episodes": "both_optimal",
    "ql-convergence-287": "ql_convergence_287",
    "ql-final-length-35": "ql_final_35",
    "ql-always-fell-early": "ql_always_fell_early",
    "ql-never-visited-pairs": "ql_never_visited_early",
    "aql-convergence-81": "aql_convergence_81",
    "aql-final-length-33": "aql_final_33",
    "optimal-path-33": "aql_final_33",
}
WORLD_PREDICATE_LEVELS = {"world", "run"}


def _share_text(row, weighting: str) -> str:
    p, low, high = (row[f"p_holds_{weighting}"], row[f"p_holds_{weighting}_low"], row[f"p_holds_{weighting}_high"])
    return "no world" if is_nan(p) else f"{pct(p)} [{pct(low)}–{pct(high)}]"


def world_verdict(row, evaluator_verdict: str) -> tuple[str, str]:
    """The verdict of a claim tested over the inference's worlds, and the sentence it adds to the note.

    ``row``: the claim's row of ``data/inference_claims.csv``. A claim about the worlds agrees when it
    holds in at least ``posterior_agrees`` of the posterior given Q-learning's numbers, differs at or
    below ``posterior_differs``, and depends between them. A claim about one run keeps
    ``evaluator_verdict``. Where the posterior conditions on the predicate, the sentence says so."""
    given = row["p_holds_given_ql"]
    on = row.get("conditioned_on")
    conditioned = [] if not isinstance(on, str) else [w for w in on.split(", ") if w]
    text = (f"over the inference's worlds ({row['what']}): "
            f"{_share_text(row, 'given_ql')} of the posterior given Q-learning's numbers, "
            f"{_share_text(row, 'prior')} of the prior"
            + ("" if row["algorithms"] == "ql" else " (over the worlds stage two ran)")
            + f", {_share_text(row, 'joint')} given both algorithms' numbers")
    if conditioned:
        names = {"given_ql": "Q-learning's numbers", "joint": "both algorithms' numbers"}
        text += ("; the posterior given " + " and given ".join(names[w] for w in conditioned)
                 + " conditions on it, so its share there is high by construction")
    if row["level"] != "world":
        return evaluator_verdict, text + " (one run's chance: the paper's numbers are one run's)"
    if is_nan(given):
        return evaluator_verdict, text
    if given >= rule("posterior_agrees"):
        verdict = AGREES
    elif given <= rule("posterior_differs"):
        verdict = DIFFERS
    else:
        verdict = DEPENDS
    return verdict, text + (f"; the verdict follows that share (agrees from {pct(rule('posterior_agrees'))}, "
                            f"differs at {pct(rule('posterior_differs'))} or below)")


def _with_worlds(row: dict, claim_id: str, sources: Sources) -> dict:
    """``row`` with the claim's shares of the inference's worlds, joined by predicate name."""
    name = CLAIM_PREDICATES.get(claim_id)
    blank = {"predicate": "", **{c: float("nan") for c in WORLD_COLUMNS}}
    if name is None:
        return {**row, **blank}
    table = sources.table("inference_claims")
    if "inference_claims" not in row["source"]:
        row = {**row, "source": (row["source"] + " data/inference_claims.csv").strip()}
    hits = table[table["predicate"] == name]
    if len(hits) != 1:
        raise MissingFactError(f"data/inference_claims.csv has {len(hits)} rows of predicate {name!r}")
    world = hits.iloc[0]
    verdict, sentence = world_verdict(world, row["verdict"])
    note = "; ".join(x for x in (sentence, str(row["note"] or "")) if x)
    return {**row, "verdict": verdict, "note": note, "predicate": name,
            **{c: float(world[c]) for c in WORLD_COLUMNS}}


def build_ledger(sources: Sources | None = None, on_missing: str = "raise") -> pd.DataFrame:
    """The ledger: one row per claim of :data:`CLAIMS`, in order (:data:`LEDGER_COLUMNS`).

    ``on_missing="raise"`` (the notebook's): a missing data file stops it with
    :class:`MissingDataError`. ``"mark"``: the claims whose files are missing get
    no verdict (empty) and the missing file in ``note``, to see what is ready.
    """
    if on_missing not in ("raise", "mark"):
        raise ValueError(f"on_missing must be 'raise' or 'mark', got {on_missing!r}")
    sources = sources or Sources()
    base = claims_table().set_index("id")
    rows = []
    for claim in CLAIMS:
        try:
            row = _with_worlds(evaluate(claim, sources), claim.id, sources)
        except MissingDataError as error:
            if on_missing == "raise":
                raise
            row = {"ours": "", "verdict": "", "by_construction": False, "note": f"missing: {error.path.name}",
                   "source": "",
                   "predicate": CLAIM_PREDICATES.get(claim.id, ""), **{c: float("nan") for c in WORLD_COLUMNS}}
        b = base.loc[claim.id]
        rows.append({"id": claim.id, "section": b["section"], "quote": b["quote"], "kind": b["kind"],
                     "scope": b["scope"], "readings": b["readings"], **row, "notebook": b["notebook"]})
    return pd.DataFrame(rows, columns=list(LEDGER_COLUMNS))


def summary(ledger: pd.DataFrame) -> pd.DataFrame:
    """Counts of claims by scope and verdict (rows: the scopes and 'all'; columns: the verdicts)."""
    from .claims import SCOPES

    table = pd.crosstab(ledger["scope"], ledger["verdict"]).reindex(index=list(SCOPES),
                                                                    columns=list(VERDICTS), fill_value=0)
    table.loc["all"] = table.sum()
    table["claims"] = table.sum(axis=1)
    table.columns.name = None
    return table.rename_axis("scope").reset_index()


# --- the study of this notebook ------------------------------------------------------------------

RECONSTRUCTION = "fig3_reconstruction"
FAMILIES = ("scattered", "walls", "mixed", "anywhere")
DEFAULT = "default readings"
QNOF = "#4 QN also updated on a fail move"
# A variant of the study: (algorithm, reading)
VARIANTS = {"ql": ("ql", DEFAULT), "aql": ("aql", DEFAULT), "aql_qnof": ("aql", QNOF)}
SHORT = {"ql": "Q-learning", "aql": "default", "aql_qnof": "#4"}  # a variant in a cell's label
VARIANT_LABELS = {"ql": "Q-learning", "aql": "accelerated, default readings",
                  "aql_qnof": "accelerated, QN also updated on a fail move (#4)"}
EPISODE_RECORDS = ("tau", "new_pairs", "new_states", "fails_foreseen", "fails_feared", "outcome",
                   "train_fails", "train_steps")
NO_FAIL_MAP = "fig3_reconstruction_without_fail_cells"
R9 = "#9 1,000 training steps count as a failure"
SCHEDULES = {"constant tau 1": {"tau_max": 1.0, "tau_min": 1.0},
             "constant tau 200": {"tau_max": 200.0, "tau_min": 200.0}}
SCHEDULE_DEFAULT = "tau = 200 - k, floor 1 (eq. (6))"
GOAL_CODE, FAIL_CODE = 0, 1  # aql.learners.protocol.GOAL, FAIL


def study_sources():
    """The maps of the study: the reconstruction and the first generated map of each family
    (:func:`aql.world.mapgen.generate`, root seed 2008, the map ensemble's first maps)."""
    from ..runs.spec import MapSource, map_source
    from ..world import mapgen
    from ..world.grid import load_map

    sources = [map_source(load_map())]
    for g in mapgen.generate(1, 2008, list(FAMILIES)):
        sources.append(MapSource(f"{g.family}_{g.index:03d}", g.grid.to_text(), g.family, "generated"))
    return sources


def no_fail_source():
    """The reconstruction with every fail cell made free."""
    from ..runs.spec import MapSource
    from ..world.grid import load_map, parse_map

    text = load_map().to_text().replace("F", ".")
    parse_map(text, f"<{NO_FAIL_MAP}>")  # checked
    return MapSource(NO_FAIL_MAP, text, "", "")


def study_specs(n_seeds: int, root_seed: int, identity_seeds: int) -> dict:
    """The three parts of the study, as specs for :func:`aql.runs.engine.run_sweep`."""
    from ..runs.spec import make_spec

    sources = study_sources()
    main = make_spec(sources, ["ql", "aql"], range(n_seeds), root_seed=root_seed,
                     readings=[(DEFAULT, {}), (QNOF, {"q_normal_on_fail": True})],
                     record_episodes=EPISODE_RECORDS, batch_seeds=50, name="claims")
    schedules = make_spec(sources[:1], ["ql", "aql"], range(n_seeds), root_seed=root_seed,
                          readings=[(n, o) for n, o in SCHEDULES.items()]
                          + [(f"{n}, #4", {**o, "q_normal_on_fail": True}) for n, o in SCHEDULES.items()],
                          batch_seeds=50, name="claims_schedules")
    identity = make_spec([no_fail_source()], ["ql", "aql"], range(identity_seeds), root_seed=root_seed,
                         readings=[(DEFAULT, {}), (R9, {"max_steps": 1000, "max_steps_is_failure": True})],
                         record_episodes=("greedy_steps", "train_steps", "outcome"), batch_seeds=50,
                         name="claims_identity")
    return {"main": main, "schedules": schedules, "identity": identity}


def variant_rows(table: pd.DataFrame, map_name: str, variant: str) -> pd.DataFrame:
    algorithm, reading = VARIANTS[variant]
    rows = table[(table["map"] == map_name) & (table["algorithm"] == algorithm) & (table["reading"] == reading)]
    return rows.sort_values("seed")


def _matrix(column) -> np.ndarray:
    return np.vstack([np.asarray(v) for v in column])


def _median_or_never(values, episodes: int) -> float:
    from .summaries import median_or_never

    return median_or_never(np.asarray(values, dtype=float), episodes)


def study_facts(table: pd.DataFrame, c: int, facts=None):
    """The measured numbers of the main study (one row per run with per-episode arrays): per map and
    variant (:data:`VARIANTS`), exploration, failures, their foresight, the blame's writes. Adds to
    ``facts`` (:class:`aql.analysis.facts.Facts`) and returns it."""
    from ..learners.equations import trace_length
    from .facts import Facts

    f = facts if facts is not None else Facts()
    early = rule("early_episodes")
    maps = list(dict.fromkeys(table["map"]))
    f.add("study_maps", ", ".join(maps), "maps of the study (the reconstruction, then one generated map "
          "of each family)")
    first = table.iloc[0]
    episodes = f.add("study_episodes", int(first["episodes"]), "training episodes per run")
    f.add("study_seeds", int(table["seed"].nunique()), "seeds per map and variant")
    f.add("c", c, "the constant c of eq. (4) in the study")
    for map_name in maps:
        family = table.loc[table["map"] == map_name, "family"].iloc[0]
        f.add(f"{map_name}|family", family or "the reconstruction", f"{map_name}: its generator family")
        for variant in VARIANTS:
            rows = variant_rows(table, map_name, variant)
            key = f"{map_name}|{variant}"
            what = f"{map_name}, {VARIANT_LABELS[variant]}"
            f.add(f"{key}|runs", len(rows), f"{what}: runs")
            for column in ("pairs_visited", "states_visited", "pairs_updated", "train_steps"):
                f.add(f"{key}|{column}_median", float(rows[column].median()),
                      f"{what}: {column.replace('_', ' ')} over the run, median over seeds")
            new_pairs = np.cumsum(_matrix(rows["episode_new_pairs"]), axis=1)
            new_states = np.cumsum(_matrix(rows["episode_new_states"]), axis=1)
            for k in (100, 200):
                f.add(f"{key}|pairs_visited_by_{k}_median", float(np.median(new_pairs[:, k - 1])),
                      f"{what}: distinct pairs taken by episode {k}, median")
                f.add(f"{key}|states_visited_by_{k}_median", float(np.median(new_states[:, k - 1])),
                      f"{what}: distinct states left by episode {k}, median")
            fail_moves = int(rows["fail_moves"].sum())
            f.add(f"{key}|fail_moves", fail_moves, f"{what}: moves into a fail state, all runs")
            foreseen = f.add(f"{key}|fails_foreseen", int(rows["fails_foreseen"].sum()),
                             f"{what}: of them, already blamed (pF > 0) when taken")
            feared = f.add(f"{key}|fails_feared", int(rows["fails_feared"].sum()),
                           f"{what}: of them, with QN already < 0 when taken")
            f.add(f"{key}|foreseen_share", foreseen / fail_moves if fail_moves else float("nan"),
                  f"{what}: share of fail moves already blamed")
            f.add(f"{key}|feared_share", feared / fail_moves if fail_moves else float("nan"),
                  f"{what}: share of fail moves with QN already < 0")
            outcome = _matrix(rows["episode_outcome"])
            fail = outcome == FAIL_CODE
            f.add(f"{key}|fail_share_early", float(fail[:, :early].mean()),
                  f"{what}: share of training episodes 1-{early} ending in a fail state")
            f.add(f"{key}|fail_share_1_200", float(fail[:, :200].mean()),
                  f"{what}: share of training episodes 1-200 ending in a fail state")
            f.add(f"{key}|fail_share_201_end", float(fail[:, 200:].mean()),
                  f"{what}: share of training episodes 201-{episodes} ending in a fail state")
            first_goal = rows["first_goal_episode"].fillna(episodes + 1).to_numpy(dtype=float)
            f.add(f"{key}|first_goal_median", _median_or_never(first_goal, episodes),
                  f"{what}: first training episode reaching a goal, median (a run with none counts as "
                  "later than any; empty: never)")
            f.add(f"{key}|first_goal_min", float(first_goal.min()) if first_goal.min() <= episodes
                  else float("nan"), f"{what}: the earliest first goal over seeds (empty: none)")
            f.add(f"{key}|no_goal_early", int((first_goal > early).sum()),
                  f"{what}: seeds with no goal in training episodes 1-{early}")
            last_fail = rows["last_fail_episode"].dropna()
            f.add(f"{key}|last_fail_median", float(last_fail.median()) if len(last_fail) else float("nan"),
                  f"{what}: last training episode ending in a fail state, median over the seeds with one")
            after = fail[:, :-1]
            goal_next = outcome[:, 1:] == GOAL_CODE
            f.add(f"{key}|goal_after_fail", float(goal_next[after].mean()) if after.any() else float("nan"),
                  f"{what}: share of training episodes after a failed one that reach a goal")
            steps = _matrix(rows["episode_train_steps"])
            f.add(f"{key}|train_steps_total", int(steps.sum()), f"{what}: training steps, all runs")
            if VARIANTS[variant][0] == "aql":
                m = steps[fail]  # fail ends the episode: every pair of a fail episode led into it
                lengths = {int(v): int(trace_length(int(v), c)) for v in np.unique(m)}
                l_values = np.array([lengths[int(v)] for v in m]) if len(m) else np.array([], dtype=int)
                f.add(f"{key}|blame_writes", int((l_values + 1).sum()),
                      f"{what}: QF entries written by blames (l + 1 per failure, METHOD.md #8), all runs")
                f.add(f"{key}|blame_writes_per_step", float((l_values + 1).sum() / steps.sum()),
                      f"{what}: QF entries written by blames per training step")
                f.add(f"{key}|blame_steps_share", float(fail.sum() / steps.sum()),
                      f"{what}: share of training steps that take the fail branch (a blame)")
                f.add(f"{key}|l_2c_share", float((l_values == 2 * c).mean()) if len(l_values) else float("nan"),
                      f"{what}: share of fail episodes with l = 2c")
                f.add(f"{key}|m_median", float(np.median(m)) if len(m) else float("nan"),
                      f"{what}: m (pairs in a fail episode), median over fail episodes")
            reward_facts(f, rows, key, what, VARIANTS[variant][0])
            if variant == "ql":
                never_visited_facts(f, rows, key, what, early)
                never_all = np.ones(len(rows), dtype=bool)
                for column in [c_ for c_ in rows.columns if c_.startswith("updates_")]:
                    _, s, a = column.split("_")
                    never = rows[column].to_numpy() == 0
                    never_all &= never
                    f.add(f"{key}|never_updated_{s}_{a}", int(never.sum()),
                          f"{what}: seeds that never update Q({s},{a})")
                f.add(f"{key}|never_updated_all", int(never_all.sum()),
                      f"{what}: seeds that never update any of the paper's four pairs")
    return f


# The readings of the paper's undefined "total received reward" a reader would try (#13 and the
# others): name -> what it is. The path readings are taken at the paper's final length.
REWARD_READINGS = {
    "qn_path": "the sum of QN along the final greedy path (#13's reading)",
    "qt_path": "the sum of QT = QN + QF along the final greedy path",
    "return_from_start": "the discounted return of the final greedy run from S, 100 gamma^(n-1)",
    "last_episode": "the reward received in the last training episode",
    "training_total": "the reward received over all training episodes",
    "training_discounted": "the discounted return of every training episode, summed",
}


def reward_readings(rows: pd.DataFrame) -> dict[str, np.ndarray]:
    """Per run (rows of the main study, with episode records): each :data:`REWARD_READINGS`; the
    path readings are NaN for a run whose final greedy run reaches no goal."""
    goal = (rows["final_greedy_end"] == "goal").to_numpy()
    n = rows["final_greedy_steps"].to_numpy(dtype=float)
    gamma = rows["gamma"].to_numpy(dtype=float)
    outcome = _matrix(rows["episode_outcome"])
    steps = _matrix(rows["episode_train_steps"]).astype(float)
    # the reward of an episode: +100 into a goal, -100 into a fail state (it ends the episode, #3's
    # default), 0 if truncated; received at its last step
    reward = np.where(outcome == GOAL_CODE, 100.0, np.where(outcome == FAIL_CODE, -100.0, 0.0))
    return {
        "qn_path": np.where(goal, rows["final_sum_q_normal"].to_numpy(dtype=float), np.nan),
        "qt_path": np.where(goal, rows["final_sum_q_total"].to_numpy(dtype=float), np.nan),
        "return_from_start": np.where(goal, 100.0 * gamma ** (n - 1), np.nan),
        "last_episode": reward[:, -1],
        "training_total": reward.sum(axis=1),
        "training_discounted": _exact_row_sums(reward * _powers(gamma[:, None], steps - 1)),
    }


def _powers(base: np.ndarray, exponent: np.ndarray) -> np.ndarray:
    """``base ** exponent`` element by element through the C library's pow: numpy's own may take
    a vector path for some elements and not others, by where the array sits in memory, and the
    two can differ in the last bit."""
    return np.vectorize(math.pow, otypes=[float])(base, exponent)


def _exact_row_sums(values: np.ndarray) -> np.ndarray:
    """Each row's sum, correctly rounded (math.fsum): the same bits whatever the memory layout,
    where numpy's vectorised sum groups the terms by the array's alignment."""
    return np.array([math.fsum(row) for row in values], dtype=float)


def reward_facts(f, rows: pd.DataFrame, key: str, what: str, algorithm: str):
    """For each reading of the "total received reward" (:data:`REWARD_READINGS`): the value of the
    runs nearest the paper's number for ``algorithm``, its distance, and the range over runs (the
    path readings over the runs whose final path has the paper's length)."""
    from .convergence import PAPER

    target, length = PAPER[algorithm]["total_reward"], PAPER[algorithm]["final_greedy_steps"]
    at_length = (rows["final_greedy_end"] == "goal").to_numpy() & (rows["final_greedy_steps"] == length).to_numpy()
    f.add(f"{key}|reward|runs_at_length", int(at_length.sum()),
          f"{what}: runs whose final greedy path has the paper's {length} actions")
    for name, values in reward_readings(rows).items():
        path = name in ("qn_path", "qt_path", "return_from_start")
        v = values[at_length] if path else values
        v = v[~np.isnan(v)]
        label = f"{what}: {REWARD_READINGS[name]}" + (f" (runs at {length} actions)" if path else "")
        nearest = float(v[np.argmin(np.abs(v - target))]) if len(v) else float("nan")
        f.add(f"{key}|reward|{name}|nearest", nearest, f"{label}: the run's value nearest the paper's {target:g}")
        f.add(f"{key}|reward|{name}|min", float(v.min()) if len(v) else float("nan"), f"{label}: smallest")
        f.add(f"{key}|reward|{name}|max", float(v.max()) if len(v) else float("nan"), f"{label}: largest")
    return f


def never_visited_facts(f, rows: pd.DataFrame, key: str, what: str, early: int):
    """Q-learning's runs in which none of the paper's four pairs is updated by eq. (1) in the first
    ``early`` episodes (the inference's 'early' reading; the literal one, never in the whole run, is
    ``never_updated_all``)."""
    columns = [c_ for c_ in rows.columns if c_.startswith("first_update_")]
    first = rows[columns].to_numpy(dtype=float)
    none_early = np.all(np.isnan(first) | (first > early), axis=1)
    f.add(f"{key}|never_updated_early_all", int(none_early.sum()),
          f"{what}: runs that update none of the paper's four pairs in episodes 1-{early}")
    return f


def episode_curves(table: pd.DataFrame) -> pd.DataFrame:
    """Per map group (the reconstruction; the generated maps pooled), variant and episode: the
    share of runs whose training episode fails, the share of its fail moves foreseen (the
    accelerated agent's: pF > 0; Q-learning's: QN < 0), and the median distinct pairs taken so far."""
    rows = []
    groups = {"the reconstruction": [RECONSTRUCTION],
              "the generated maps": [m for m in dict.fromkeys(table["map"]) if m != RECONSTRUCTION]}
    for group, maps in groups.items():
        for variant in VARIANTS:
            parts = [variant_rows(table, m, variant) for m in maps]
            part = pd.concat(parts)
            outcome = _matrix(part["episode_outcome"])
            fails = _matrix(part["episode_train_fails"]).astype(float)
            seen = _matrix(part["episode_fails_foreseen" if VARIANTS[variant][0] == "aql"
                                else "episode_fails_feared"]).astype(float)
            pairs = np.cumsum(_matrix(part["episode_new_pairs"]), axis=1)
            total = fails.sum(axis=0)
            with np.errstate(invalid="ignore", divide="ignore"):
                seen_share = np.where(total > 0, seen.sum(axis=0) / total, np.nan)
            n = outcome.shape[1]
            rows.append(pd.DataFrame({
                "maps": group, "variant": variant, "episode": np.arange(1, n + 1),
                "runs": len(part), "fail_share": (outcome == FAIL_CODE).mean(axis=0),
                "foreseen_share": seen_share, "fail_moves": total.astype(int),
                "pairs_visited_median": np.median(pairs, axis=0),
            }))
    return pd.concat(rows, ignore_index=True)


def table_run_facts(runs: dict, worlds: dict, tau: float, facts=None):
    """From runs kept whole (``runs``: (map, variant) -> [RunRecord]; ``worlds``: map -> World):
    the Boltzmann probability of the greedy action at ``tau`` along each final greedy path, and the
    distinct pairs taken that do not enter a fail state."""
    from ..learners.equations import boltzmann
    from ..learners.protocol import GREEDY_GOAL
    from ..world.transitions import INTO_FAIL
    from .facts import Facts

    f = facts if facts is not None else Facts()
    only = rule("only_max")
    for (map_name, variant), records in runs.items():
        world = worlds[map_name]
        key = f"{map_name}|{variant}"
        what = f"{map_name}, {VARIANT_LABELS[variant]}"
        f.add(f"{key}|table_runs", len(records), f"{what}: runs kept whole (seeds 0..)")
        means, starts, shares, meaningful, blamed = [], [], [], [], []
        probabilities = np.empty(world.valid.shape[1])
        for record in records:
            not_fail = world.kind[:, :, 0] != INTO_FAIL
            meaningful.append(int(((record.visits > 0) & not_fail & world.valid).sum()))
            blamed.append(int((record.p_fail > 0).sum()))
            if int(record.greedy_end[-1]) != GREEDY_GOAL:
                continue
            q_total = record.q_normal + record.q_fail
            path = []
            for s in record.final_path[:-1]:
                values = np.ascontiguousarray(q_total[s], dtype=np.float64)
                boltzmann(values, world.valid, int(s), tau, probabilities)
                best = values[world.valid[s]].max()
                path.append(float(probabilities[(values == best) & world.valid[s]].sum()))
            means.append(float(np.mean(path)))
            starts.append(path[0])
            shares.append(float(np.mean(np.array(path) >= only)))
        f.add(f"{key}|paths", len(means), f"{what}: of them, final greedy runs reaching a goal")
        f.add(f"{key}|p_greedy_mean_median", float(np.median(means)) if means else float("nan"),
              f"{what}: mean Boltzmann probability of the greedy action at tau = {tau:g} along the final path, "
              "median over those runs")
        f.add(f"{key}|p_greedy_start_median", float(np.median(starts)) if starts else float("nan"),
              f"{what}: the same at S, median")
        f.add(f"{key}|p_greedy_only_share_median", float(np.median(shares)) if shares else float("nan"),
              f"{what}: share of the path's states where it is at least {only:g}, median")
        f.add(f"{key}|meaningful_pairs_median", float(np.median(meaningful)),
              f"{what}: distinct pairs taken in training that do not enter a fail state, median")
        f.add(f"{key}|blamed_pairs_median", float(np.median(blamed)),
              f"{what}: pairs with pF > 0 after the last episode, median")
    return f


def schedule_facts(schedules: pd.DataFrame, main: pd.DataFrame, facts=None):
    """Both algorithms on the reconstruction under constant temperatures (``schedules``) beside eq.
    (6)'s schedule (the main study's reconstruction runs): convergence and whether the values along
    the final path sit at their fixed point 100 (1 - 0.9^n) / 0.1."""
    from .convergence import converged_path_q_sum
    from .summaries import summarize
    from .facts import Facts

    f = facts if facts is not None else Facts()
    gap = rule("settled_gap")
    base = main[main["map"] == RECONSTRUCTION].copy()
    base["schedule"] = SCHEDULE_DEFAULT
    other = schedules.copy()
    other["schedule"] = other["reading"].str.replace(", #4", "", regex=False)
    table = pd.concat([base, other], ignore_index=True)
    table["variant"] = np.where(table["algorithm"] == "ql", "ql",
                                np.where(table["q_normal_on_fail"], "aql_qnof", "aql"))
    table = table.drop_duplicates(["schedule", "variant", "seed"])
    f.add("schedules", ", ".join([SCHEDULE_DEFAULT, *SCHEDULES]), "temperature schedules compared")
    for (schedule, variant), rows in table.groupby(["schedule", "variant"], sort=False):
        s = summarize(rows, ["schedule", "variant"]).iloc[0]
        key = f"schedule|{schedule}|{variant}"
        what = f"{schedule}, {VARIANT_LABELS[variant]}"
        f.add(f"{key}|runs", int(s["runs"]), f"{what}: runs")
        f.add(f"{key}|converged", int(s["converged"]), f"{what}: runs that converge (#12 'stable')")
        f.add(f"{key}|convergence_median", float(s["convergence_median"]),
              f"{what}: median convergence episode, a run that never converges counting as later than any "
              "(empty: never)")
        f.add(f"{key}|reach_goal", int(s["reach_goal"]), f"{what}: runs whose last greedy run reaches a goal")
        f.add(f"{key}|final_median", float(s["final_median"]), f"{what}: their median final length")
        reached = rows[rows["final_greedy_end"] == "goal"]
        fixed = np.array([converged_path_q_sum(int(n), float(g)) for n, g in
                          zip(reached["final_greedy_steps"], reached["gamma"])])
        settled = np.abs(reached["final_sum_q_normal"].to_numpy() - fixed) <= gap
        f.add(f"{key}|settled", int(settled.sum()),
              f"{what}: of those, runs whose QN along the final path sits at its fixed point")
    return f


# --- beyond the main study: the theorem, the start of the schedule, gamma, c ---------------------

THEOREM = {"episodes": 5000, "tau": 20.0, "seeds": 3}  # long Q-learning runs that visit every pair often
START_TAUS = (1.0, 10.0, 50.0)  # tau_max of eq. (6) for a start lower than the paper's 200 (floor 1)
START_SEEDS = 40  # seeds per map and variant of those runs (the main study's first seeds for 200)
GAMMAS = (0.1, 0.5, 0.9, 0.99)  # discount rates for gamma-horizon (Q* by value iteration)
C_SIZES = (10, 20, 30)  # map sizes for c-larger-for-large-state-space
C_VALUES = (1, 3, 6, 10)
C_RUN = {"episodes": 1000, "seeds": 10}


def _within(q, q_star, tolerance):
    return np.abs(q - q_star) <= tolerance * np.abs(q_star) + 1e-9


def theorem_facts(sources, config, facts=None, episodes=THEOREM["episodes"], tau=THEOREM["tau"],
                  seeds=THEOREM["seeds"], root_seed=2008):
    """The textbook convergence result, as meant: long Q-learning runs (``episodes`` at a constant
    ``tau``, so that every reachable pair is taken many times) on each map of ``sources``, QN against
    Q* of the world (value iteration, :func:`aql.analysis.stochastic.optimal_q`), by how often eq. (1)
    updated the pair."""
    import aql

    from ..world.transitions import build_world
    from .stochastic import optimal_q
    from .facts import Facts

    f = facts if facts is not None else Facts()
    tolerance = rule("q_star_tolerance")
    f.add("theorem|episodes", episodes, "long Q-learning runs for the convergence theorem: episodes")
    f.add("theorem|tau", tau, "their constant temperature")
    f.add("theorem|seeds", seeds, "their seeds per map")
    levels = (1, 10, rule("many_updates"))
    for source in sources:
        grid = source.grid()
        world = build_world(grid)
        q_star = optimal_q(world, config.gamma)
        counts = {n: [0, 0] for n in levels}
        worst = 0.0
        for seed in range(seeds):
            record = aql.run("ql", seed, config.replace(episodes=episodes, tau_max=tau, tau_min=tau), grid,
                             root_seed=root_seed)
            ok = _within(record.q_normal, q_star, tolerance)
            for n in levels:
                chosen = world.valid & (record.updates >= n)
                counts[n][0] += int(chosen.sum())
                counts[n][1] += int((ok & chosen).sum())
            many = world.valid & (record.updates >= levels[-1])
            if many.any():
                worst = max(worst, float(np.max(np.abs(record.q_normal - q_star)[many])))
        key, what = f"theorem|{source.name}", f"{source.name}, long Q-learning runs"
        f.add(f"{key}|valid_pairs", int(world.valid.sum()) * seeds, f"{what}: valid pairs over the runs")
        for n in levels:
            f.add(f"{key}|pairs_{n:g}", counts[n][0], f"{what}: pairs updated at least {n:g} times, over the runs")
            f.add(f"{key}|at_q_star_{n:g}", counts[n][1], f"{what}: of them, QN within {tolerance:g} of |Q*|")
        f.add(f"{key}|worst_gap_many", worst, f"{what}: largest |QN - Q*| over the pairs updated at least "
              f"{levels[-1]:g} times")
    return f


def start_specs(n_seeds: int, root_seed: int):
    """Both algorithms on every map of the study with eq. (6) started lower than the paper's tau_max
    = 200 (:data:`START_TAUS`, the same fall of 1 per episode to the floor 1), under the default
    readings and #4."""
    from ..runs.spec import make_spec

    readings = []
    for t in START_TAUS:
        readings.append((f"tau_max {t:g}", {"tau_max": t, "tau_min": 1.0}))
        readings.append((f"tau_max {t:g}, #4", {"tau_max": t, "tau_min": 1.0, "q_normal_on_fail": True}))
    return make_spec(study_sources(), ["ql", "aql"], range(n_seeds), root_seed=root_seed, readings=readings,
                     batch_seeds=50, name="claims_start")


def start_facts(start: pd.DataFrame, main: pd.DataFrame, facts=None):
    """Per map, variant and tau_max (the paper's 200 from the main study's first seeds, the others from
    :func:`start_specs`): runs, converged, median convergence (a run that never converges later than
    any) and runs ending on the shortest path."""
    from .summaries import summarize
    from .facts import Facts

    f = facts if facts is not None else Facts()
    seeds = int(start["seed"].nunique())
    base = main[main["seed"] < seeds].copy()
    table = pd.concat([base, start], ignore_index=True)
    table["variant"] = np.where(table["algorithm"] == "ql", "ql",
                                np.where(table["q_normal_on_fail"], "aql_qnof", "aql"))
    table = table.drop_duplicates(["map", "tau_max", "variant", "seed"])
    f.add("start|taus", ", ".join(f"{t:g}" for t in sorted(set(table["tau_max"]))),
          "tau_max of eq. (6) compared (tau falls by 1 per episode to 1)")
    f.add("start|seeds", seeds, "seeds per map, variant and tau_max")
    for (map_name, variant, tau_max), rows in table.groupby(["map", "variant", "tau_max"], sort=False):
        s = summarize(rows, ["map"]).iloc[0]
        key, what = f"start|{map_name}|{variant}|{tau_max:g}", f"{map_name}, {VARIANT_LABELS[variant]}, tau_max {tau_max:g}"
        f.add(f"{key}|converged", int(s["converged"]), f"{what}: runs that converge")
        f.add(f"{key}|convergence_median", float(s["convergence_median"]),
              f"{what}: median convergence episode, a run that never converges later than any (empty: never)")
        f.add(f"{key}|at_optimum", int(s["at_optimum"]), f"{what}: runs ending on the shortest path")
    return f


def gamma_facts(world, gammas=GAMMAS, facts=None):
    """Q* of the reconstruction for each discount rate (value iteration to no change): the value of S,
    whose goal lies a whole path ahead, beside the +100 of a goal one move ahead."""
    from .stochastic import optimal_q
    from .facts import Facts

    f = facts if facts is not None else Facts()
    start = int(world.start)
    for gamma in gammas:
        q = optimal_q(world, gamma, tolerance=0.0)
        f.add(f"gamma|{gamma:g}|value_at_start", float(np.nanmax(q[start])),
              f"gamma {gamma:g}: max Q* at S (a move into a goal is worth 100)")
    return f


def on_policy_facts(world, gamma=0.9, taus=(1.0, 20.0), facts=None):
    """What an on-policy learner (SARSA) would converge to instead of Q*: Q^pi of the fixed Boltzmann
    policy over Q* at each tau (policy evaluation), at S, against Q*(S)."""
    from ..world.transitions import INTO_FAIL, INTO_GOAL
    from .stochastic import optimal_q
    from .facts import Facts

    f = facts if facts is not None else Facts()
    q_star = optimal_q(world, gamma)
    start = int(world.start)
    ends = (world.kind[:, :, 0] == INTO_GOAL) | (world.kind[:, :, 0] == INTO_FAIL)
    reward, nxt = world.reward[:, :, 0], world.next_state[:, :, 0]
    f.add("onpolicy|q_star_start", float(np.nanmax(q_star[start])), "max Q* at S (gamma 0.9)")
    for tau in taus:
        z = np.where(world.valid, q_star / tau, -np.inf)
        z = z - z.max(axis=1, keepdims=True)
        pi = np.where(world.valid, np.exp(z), 0.0)
        pi /= np.where(pi.sum(axis=1, keepdims=True) > 0, pi.sum(axis=1, keepdims=True), 1.0)
        q = np.zeros_like(reward, dtype=float)
        for _ in range(100_000):
            v = (pi * q).sum(axis=1)
            new = np.where(world.valid, reward + gamma * np.where(ends, 0.0, v[nxt]), 0.0)
            done = np.max(np.abs(new - q)) < 1e-12
            q = new
            if done:
                break
        f.add(f"onpolicy|tau_{tau:g}|q_pi_start", float(np.max(np.where(world.valid[start], q[start], -np.inf))),
              f"max Q^pi at S for the Boltzmann policy over Q* at tau {tau:g} (SARSA's fixed point)")
    return f


def c_facts(facts=None, sizes=C_SIZES, values=C_VALUES, episodes=C_RUN["episodes"], seeds=C_RUN["seeds"],
            root_seed=2008):
    """The accelerated algorithm (#4's reading, under which it converges on these maps) on the first
    'scattered' map of each size (:func:`aql.world.mapgen.generate_map`, only a reachable goal
    asked), for each c: the median convergence episode over ``seeds`` runs of ``episodes``."""
    import aql

    from ..runs.records import run_row
    from ..world import mapgen
    from .summaries import median_or_never
    from .facts import Facts

    f = facts if facts is not None else Facts()
    f.add("c_study|episodes", episodes, "c and map size: episodes per run")
    f.add("c_study|seeds", seeds, "c and map size: seeds per cell")
    f.add("c_study|sizes", ", ".join(str(n) for n in sizes), "c and map size: map sizes (n x n)")
    f.add("c_study|values", ", ".join(str(c) for c in values), "c and map size: values of c")
    for size in sizes:
        constraints = mapgen.Constraints(height=size, width=size, path_length=None, free_states=(),
                                         goal_next_to=None)
        grid = mapgen.generate_map("scattered", 0, 2008, constraints).grid
        for c in values:
            config = aql.Config(c=c, episodes=episodes, q_normal_on_fail=True)
            conv = [run_row(aql.run("aql", s, config, grid, root_seed=root_seed))["convergence_stable"]
                    for s in range(seeds)]
            conv = np.array([episodes + 1 if is_nan(x) else x for x in conv], dtype=float)
            f.add(f"c_study|{size}|{c}|median", median_or_never(conv, episodes),
                  f"{size} x {size}, c = {c}: median convergence episode (never later than any; empty: never)")
            f.add(f"c_study|{size}|{c}|converged", int((conv <= episodes).sum()), f"{size} x {size}, c = {c}: runs "
                  "that converge")
    return f


def identity_facts(table: pd.DataFrame, facts=None):
    """Both algorithms on the map without fail cells, seed by seed: are the records identical?"""
    from .facts import Facts

    f = facts if facts is not None else Facts()
    columns = ["train_steps", "final_greedy_steps", "convergence_stable", "pairs_visited", "pairs_updated",
               "goal_episodes", "fail_episodes", "truncated_episodes", "episode_greedy_steps",
               "episode_train_steps", "episode_outcome"]
    f.add("nofail|map", NO_FAIL_MAP, "the map of the identity test: the reconstruction without its fail cells")
    for label, reading in (("default", DEFAULT), ("r9", R9)):
        ql = table[(table["reading"] == reading) & (table["algorithm"] == "ql")].sort_values("seed")
        aql = table[(table["reading"] == reading) & (table["algorithm"] == "aql")].sort_values("seed")
        same = np.ones(len(ql), dtype=bool)
        for column in columns:
            a, b = ql[column].tolist(), aql[column].tolist()
            same &= np.array([np.array_equal(np.asarray(x), np.asarray(y), equal_nan=True)
                              for x, y in zip(a, b)])
        what = "default readings" if label == "default" else R9
        f.add(f"nofail|{label}|seeds", len(ql), f"no fail cells, {what}: seeds")
        f.add(f"nofail|{label}|identical", int(same.sum()),
              f"no fail cells, {what}: seeds whose records are identical for both algorithms")
        f.add(f"nofail|{label}|fail_episodes", int(aql["fail_episodes"].sum()),
              f"no fail cells, {what}: the accelerated runs' training episodes ending as a failure")
    return f


def setup_facts(config, grid, world, record, facts=None):
    """What the code and the map decide about the setup: the parameters (``config``, aql.Config's
    defaults), the world's masks, transitions and rewards, the temperature of every episode of a run
    (``record``), what eq. (1) reads (the figures' line styles: :func:`style_facts`)."""
    from ..learners import equations
    from ..world.grid import ACTION_NAMES, EAST, NORTH, SOUTH, WEST
    from ..world.transitions import INTO_FAIL, INTO_GOAL
    from .facts import Facts

    f = facts if facts is not None else Facts()
    for name in ("c", "p_min", "p_max", "alpha", "gamma", "tau_max", "tau_min", "episodes", "greedy_cap",
                 "first_k", "q_init"):
        f.add(f"config|{name}", getattr(config, name), f"aql.Config default {name}")
    valid = world.valid.sum(axis=1)
    f.add("world|states", int(world.valid.shape[0]), "states of the reconstruction")
    f.add("world|height", grid.height, "its rows")
    f.add("world|width", grid.width, "its columns")
    for k in (1, 2, 3, 4):
        f.add(f"world|cells_with_{k}_actions", int((valid == k).sum()), f"cells with {k} valid actions")
    rows, cols = np.divmod(np.arange(world.valid.shape[0]), grid.width)
    edge = (rows == 0) | (rows == grid.height - 1) | (cols == 0) | (cols == grid.width - 1)
    corner = ((rows == 0) | (rows == grid.height - 1)) & ((cols == 0) | (cols == grid.width - 1))
    f.add("world|interior_cells", int((~edge).sum()), "cells off the grid's edge")
    f.add("world|interior_min_actions", int(valid[~edge].min()), "fewest valid actions of an interior cell")
    f.add("world|edge_cells", int((edge & ~corner).sum()), "edge cells that are not corners")
    f.add("world|edge_actions", ", ".join(str(v) for v in sorted(set(valid[edge & ~corner]))),
          "valid actions at those cells")
    f.add("world|corner_cells", int(corner.sum()), "corner cells")
    f.add("world|corner_actions", ", ".join(str(v) for v in sorted(set(valid[corner]))),
          "valid actions at the corners")
    f.add("world|max_outcomes", int(world.n_outcomes.max()), "largest number of outcomes of an action")
    f.add("world|stochastic", bool(world.stochastic), "does any action have more than one outcome")
    f.add("world|actions", ", ".join(f"{i + 1} {ACTION_NAMES[a]}" for i, a in
                                     enumerate((EAST, WEST, SOUTH, NORTH))),
          "the paper's action numbers and the moves the code gives them")
    move = world.valid[:, :]
    kinds = world.kind[:, :, 0]
    reward = world.reward[:, :, 0]
    f.add("world|goal_reward", ", ".join(num(v) for v in sorted(set(reward[move & (kinds == INTO_GOAL)]))),
          "reward of a move into a goal")
    f.add("world|fail_reward", ", ".join(num(v) for v in sorted(set(reward[move & (kinds == INTO_FAIL)]))),
          "reward of a move into a fail state")
    f.add("world|other_reward", ", ".join(num(v) for v in sorted(set(reward[move & (kinds != INTO_FAIL)
                                                                             & (kinds != INTO_GOAL)]))),
          "reward of every other move")
    taus = np.asarray(record.tau)
    f.add("tau|episode_1", float(taus[0]), "tau of the first episode (METHOD.md #14: k = 1)")
    floor = int(np.flatnonzero(taus == config.tau_min)[0]) + 1
    f.add("tau|first_at_min", floor, "first episode at tau_min")
    f.add("tau|at_min_after", bool((taus[floor - 1:] == config.tau_min).all()),
          "tau stays at tau_min from then on")
    f.add("tau|episode_200", float(taus[199]), "tau of episode 200")
    plain = lambda fn: getattr(fn, "py_func", fn)  # noqa: E731  (the Python function numba compiled)
    target = list(inspect.signature(plain(equations.q_learning_target)).parameters)
    update = list(inspect.signature(plain(equations.q_learning_update)).parameters)
    f.add("eq1|arguments", ", ".join(target + update),
          "what eq. (1) reads: q_learning_target's and q_learning_update's arguments")
    l = 2 * config.c
    f.add("blame_l|smallest_p", float(equations.failure_probability(1 + 1, l + 1, l, config.p_min, config.p_max)),
          "smallest pF eq. (5) assigns at l = 2c when it runs over l pairs (METHOD.md #8 alternative)")
    return f


def style_facts(styles: dict, facts=None):
    """The line style of each algorithm in Figs. 4 and 5 (``styles``: algorithm -> its
    ``linestyle``, :data:`aql.figures.ALGORITHM_STYLE`), as the paper names them."""
    from .facts import Facts

    f = facts if facts is not None else Facts()
    for algorithm, style in styles.items():
        f.add(f"style|{algorithm}", {"-": "solid", ":": "dotted"}.get(style["linestyle"], style["linestyle"]),
              f"the line of {algorithm} in Figs. 4 and 5 (aql.figures.ALGORITHM_STYLE)")
    return f


def measured_alt(f) -> str:
    """The figure's text alternative, from the measured facts."""
    r = RECONSTRUCTION
    return (
        "Three panels per row (top: the reconstruction; bottom: the four generated maps pooled), against the "
        "episode, Q-learning solid, the accelerated algorithm dotted (default readings) and dash-dotted (QN also "
        "updated on a fail move). (a) The share of runs whose training episode ends in a fail state: on the "
        f"reconstruction {pct(f[f'{r}|ql|fail_share_201_end'])} of Q-learning's episodes after 200 fail, "
        f"{pct(f[f'{r}|aql|fail_share_201_end'])} of the accelerated algorithm's under the default readings and "
        f"{pct(f[f'{r}|aql_qnof|fail_share_201_end'])} with QN updated on fail moves. (b) The share of fail moves "
        f"whose pair was already blamed (accelerated; {pct(f[f'{r}|aql|foreseen_share'])} over the run under the "
        f"default readings) or already valued below 0 (Q-learning; {pct(f[f'{r}|ql|feared_share'])}). (c) The "
        f"median number of distinct state-action pairs taken so far: {num(f[f'{r}|ql|pairs_visited_median'])} "
        f"for Q-learning after 500 episodes, {num(f[f'{r}|aql|pairs_visited_median'])} and "
        f"{num(f[f'{r}|aql_qnof|pairs_visited_median'])} for the accelerated algorithm.")


# =================================================================================================
# The evaluators, in the order of the claims.
# =================================================================================================

def _not_testable(why: str):
    def evaluator(src: Sources, claim: Claim) -> Entry:
        return Entry("", UNTESTABLE, why or claim.measure)
    return evaluator


for _id in ("rl-td-watkins", "rl-applications", "ql-used-model-free-easy", "human-feedback-ql",
            "aql-novel-intro", "two-mode-separates-episodes", "two-mode-lineage", "two-mode-psychology", "epsilon-greedy-decay",
            "aql-novel-conclusion", "ql-many-iterations-real"):
    evaluates(_id)(_not_testable(""))
evaluates("sa-q-learning")(_not_testable(
    "no implementation of SA-Q-learning here to run on the same map"))
evaluates("two-mode-huge-memory")(_not_testable(
    "no implementation of two-mode Q-learning [9] here to compare memory and time with"))
evaluates("qf-temporary-other-schemes")(_not_testable(
    "no eligibility-trace or function-approximation variant carrying QF here"))


# --- the readings of the reconstruction (data/readings.csv) ---------------------------------------

def _readings(src: Sources) -> pd.DataFrame:
    return src.table("readings")


def _row(table: pd.DataFrame, reading: str, algorithm: str, file: str = "readings"):
    part = table[(table["reading"] == reading) & (table["algorithm"] == algorithm)]
    if part.empty:
        raise MissingFactError(f"data/{file}.csv has no row for reading {reading!r}, algorithm {algorithm!r}")
    return part.iloc[0]


def _faster(aql_median, ql_median) -> bool:
    """The accelerated median converges before Q-learning's (NaN: never, later than any)."""
    return not is_nan(aql_median) and (is_nan(ql_median) or aql_median < ql_median)


def _material(a, b) -> bool:
    """Two summaries (rows of data/readings.csv) whose results differ: the share converging by
    :data:`RULES` material_share, or one median converging and the other never, or medians more
    than the convergence tolerance apart."""
    if abs(a["share_converged"] - b["share_converged"]) >= rule("material_share"):
        return True
    if is_nan(a["convergence_median"]) != is_nan(b["convergence_median"]):
        return True
    if not is_nan(a["convergence_median"]) and not is_nan(b["convergence_median"]):
        return abs(a["convergence_median"] - b["convergence_median"]) > rule("convergence_tolerance")
    return False


def _summary_text(r) -> str:
    return (f"{share(r['converged'], r['runs'])} runs converge, median {episode(r['convergence_median'])}"
            + (f" [IQR {episode(r['convergence_q1'])}–{episode(r['convergence_q3'])}]"
               if not is_nan(r["convergence_median"]) else ""))


def _level_text(src: Sources, factor: str) -> str:
    levels = src.table("readings_factorial_levels")
    part = levels[levels["factor"] == factor]
    if part.empty:
        raise MissingFactError(f"data/readings_factorial_levels.csv has no factor {factor!r}")
    return ("over the factorial of #3-#10 on the reconstruction, the accelerated algorithm's runs converge in "
            + "; ".join(f"{pct(r.share_converged)} with {factor} = {r.level}" for r in part.itertuples()))


def _reading_split(src: Sources, options: dict, algorithms, factor: str | None, literal: str) -> Entry:
    """A claim whose words state one reading of an open question (``literal``: 'default' or
    'alternative'): both readings' results on the reconstruction; 'depends' if they differ."""
    table = _readings(src)
    default = src.reading_named("readings_reconstruction")
    alternative = src.reading_named("readings_reconstruction", **options)
    parts, changed = [], []
    for algorithm in algorithms:
        a, b = _row(table, default, algorithm), _row(table, alternative, algorithm)
        name = "Q-learning" if algorithm == "ql" else "accelerated"
        parts.append(f"{name}: {default}: {_summary_text(a)}; {alternative}: {_summary_text(b)}")
        if _material(a, b):
            changed.append(name)
    numbers = "; ".join(parts) + "."
    if factor:
        text = _level_text(src, factor)
        numbers += " " + text[0].upper() + text[1:] + "."
    said = ("the default reading" if literal == "default" else "the alternative")
    if changed:
        return Entry(numbers, DEPENDS,
                     f"the text's words are {said} of this question; the two readings give different results "
                     f"for {listing(changed)}")
    return Entry(numbers, AGREES, f"the text's words are {said} of this question; the result is the same "
                 "under both readings")


def _no_fail_judgement(src: Sources):
    """One judgement for the claims that read the runs on the map without fail cells
    (aql-extends-ql, aql-same-without-fails, aql-only-fail-envs): the worlds of #9 and whether the
    records are identical seed by seed in each, the numbers, the verdict and the note they share."""
    f = src.facts("claims_measured")
    same, n = f["nofail|default|identical"], f["nofail|default|seeds"]
    same9, n9 = f["nofail|r9|identical"], f["nofail|r9|seeds"]
    numbers = (f"on the reconstruction without its fail cells, both algorithms' records are identical in "
               f"{share(same, n)} seeds under the default readings; under #9's alternative ({R9}) in "
               f"{share(same9, n9)} ({num(f['nofail|r9|fail_episodes'])} accelerated episodes end as failures "
               "and are blamed)")
    worlds = [("#9's default", same == n), ("#9's alternative", same9 == n9)]
    verdict = over(worlds)
    note = ("without fail states the accelerated algorithm adds nothing of its own only while no other failure "
            "is counted; " + (split_note(worlds) or ("under both readings of #9" if verdict == AGREES
                                                     else "under neither reading of #9")))
    return numbers, verdict, note


@evaluates("aql-extends-ql", "aql-same-without-fails", "aql-only-fail-envs")
def _without_fails(src: Sources) -> Entry:
    return Entry(*_no_fail_judgement(src))


@evaluates("qn-conventional-abstract")
def _qn_conventional(src: Sources) -> Entry:
    table = _readings(src)
    default = src.reading_named("readings_reconstruction")
    r4 = src.reading_named("readings_reconstruction", q_normal_on_fail=True)
    r10 = src.reading_named("readings_reconstruction", greedy_values="normal")
    both = src.reading_named("readings_reconstruction", q_normal_on_fail=True, greedy_values="normal")
    rows = {n: _row(table, n, "aql") for n in (default, r4, r10, both)}
    numbers = "accelerated, on the reconstruction: " + "; ".join(
        f"{n}: {_summary_text(r)}" for n, r in rows.items()) + "."
    changed = [n for n, r in rows.items() if n != default and _material(rows[default], r)]
    return Entry(numbers, DEPENDS if changed else AGREES,
                 "QN is conventional Q-learning only if it also learns from the move into a fail state (#4); "
                 + (f"the result changes materially under {_grouped(changed)}" if changed
                    else "the result is the same under each"))


@evaluates("qn-updated-by-eq1", "table2-qn-else-branch")
def _qn_on_fail(src: Sources, claim: Claim) -> Entry:
    literal = "alternative" if claim.id == "qn-updated-by-eq1" else "default"
    return _reading_split(src, {"q_normal_on_fail": True}, ["aql"], "q_normal_on_fail", literal)


@evaluates("episode-until-goal", "episode-ends-at-goal-reset")
def _episode_end(src: Sources) -> Entry:
    return _reading_split(src, {"fail_ends_episode": False}, ["ql", "aql"], "fail_ends_episode", "alternative")


@evaluates("failure-step-threshold")
def _threshold(src: Sources) -> Entry:
    return _reading_split(src, {"max_steps": 1000, "max_steps_is_failure": True}, ["ql", "aql"], None,
                          "alternative")


@evaluates("greedy-run-after-each-episode")
def _greedy_run(src: Sources) -> Entry:
    return _reading_split(src, {"greedy_values": "normal"}, ["aql"], "greedy_values", "default")


# --- faster convergence -----------------------------------------------------------------------------

def _fig4_default_text(src: Sources) -> str:
    head = src.table("fig4_learning_curve_headline")
    f = src.facts("fig4_learning_curve_verdict")
    ql, aql = _row_by(head, "reading", "ql"), _row_by(head, "reading", "aql")
    return (f"reconstruction, default readings ({num(f['seeds'])} seeds, Fig. 4): Q-learning median "
            f"{ql['convergence episode, median [IQR]']} ({ql['seeds converged']} converge); accelerated "
            f"{'never' if aql['convergence episode, median [IQR]'] == '—' else aql['convergence episode, median [IQR]']}"
            f" ({aql['seeds converged']} converge)")


def _row_by(table: pd.DataFrame, column: str, value):
    part = table[table[column] == value]
    if part.empty:
        raise MissingFactError(f"no row with {column} = {value!r}")
    return part.iloc[0]


def _faster_worlds(src: Sources):
    """(label, accelerated first) over: each reading on the reconstruction, the factorial's
    combinations, and each reading over the generated maps (by the majority of maps)."""
    table = _readings(src)
    worlds, faster_readings = [], []
    for reading in dict.fromkeys(table["reading"]):
        a, q = _row(table, reading, "aql"), _row(table, reading, "ql")
        first = _faster(a["convergence_median"], q["convergence_median"])
        worlds.append((("the reconstruction", reading), first))
        if first:
            faster_readings.append(f"{reading}: {episode(a['convergence_median'])} against "
                                   f"{episode(q['convergence_median'])}")
    cells = src.table("readings_factorial_cells")
    counts = cells["faster"].value_counts()
    worlds.append((("the reconstruction", "some combination of #3-#10"), counts.get("aql", 0) > 0))
    by_reading = src.table("map_ensemble_by_reading")
    ensemble = []
    for r in by_reading.itertuples():
        worlds.append((("most generated maps", r.reading), r.share_aql_first > 0.5))
        ensemble.append(f"{r.reading} {pct(r.share_aql_first)}")
    n_readings = table["reading"].nunique()
    text = (f"one reading at a time on the reconstruction (medians, a run that never converges later than any): "
            f"accelerated first under {len(faster_readings)} of {n_readings} readings"
            + (f" ({'; '.join(faster_readings)})" if faster_readings else "")
            + f"; the factorial of #3-#10 on the reconstruction: accelerated first in {num(counts.get('aql', 0))} "
            f"of {num(len(cells))} combinations, Q-learning in {num(counts.get('ql', 0))}, neither converging in "
            f"{num(counts.get('neither', 0))}; on the generated maps, the share where the accelerated algorithm "
            f"converges first: {'; '.join(ensemble)}")
    return worlds, text


def _faster_verdict(src: Sources) -> Entry:
    worlds, text = _faster_worlds(src)
    numbers = _fig4_default_text(src) + "; " + text + "."
    default = dict(worlds)[("the reconstruction", src.reading_named("readings_reconstruction"))]
    verdict = over(worlds)
    note = ("under the default readings on the reconstruction the accelerated algorithm does "
            + ("" if default else "not ") + "converge first")
    held = [label for label, h in worlds if h]
    if verdict == DEPENDS:
        note += f"; it does under {len(held)} of the {len(worlds)} readings and map sets tried"
    return Entry(numbers, verdict, note)


@evaluates("aql-verified-grid-world", "aql-faster-intro", "aql-faster-iv-b", "aql-faster-optimal-path-fig5")
def _faster_claim(src: Sources) -> Entry:
    return _faster_verdict(src)


def _statistics_worlds(src: Sources):
    table = src.table("statistics")
    worlds, parts = [], []
    for r in table.itertuples():
        first = _faster(r.aql_median, r.ql_median)
        significant = first and not is_nan(r.wilcoxon_p) and r.wilcoxon_p < rule("significance") \
            and r.median_difference > 0
        worlds.append((r.world, significant))
        parts.append(f"{r.world} ({num(r.seeds)} seeds): Q-learning median {episode(r.ql_median)} "
                     f"[95% CI {episode(r.ql_ci_low)}–{episode(r.ql_ci_high)}], accelerated {episode(r.aql_median)} "
                     f"[{episode(r.aql_ci_low)}–{episode(r.aql_ci_high)}], accelerated first on {pct(r.aql_first)} "
                     f"of seeds, Wilcoxon p {num(r.wilcoxon_p, 2)}; one run of each shows the paper's margin "
                     f"with probability {num(r.p_margin_independent, 2)}")
    return worlds, "; ".join(parts)


@evaluates("aql-faster-abstract", "aql-convincingly-better-intro", "aql-performance-enhanced",
           "aql-significantly-faster-v")
def _significantly_faster(src: Sources) -> Entry:
    worlds, text = _statistics_worlds(src)
    return Entry(text + ".", over(worlds),
                 "significantly faster: the accelerated median first and the paired Wilcoxon p below "
                 f"{rule('significance'):g}; " + (split_note(worlds) or
                                                  ("in every world" if all(h for _, h in worlds) else "in no world")))


# --- more exploratory -------------------------------------------------------------------------------

def _study_maps(f: FactTable) -> list[str]:
    return [m.strip() for m in str(f["study_maps"]).split(",")]


def _more(a, b) -> bool:
    return a > b * (1 + rule("more_margin"))


def _exploration(src: Sources, column: str = "pairs_visited_median", states: str | None = "states_visited_median"):
    f = src.facts("claims_measured")
    worlds, parts = [], []
    for map_name in _study_maps(f):
        ql = f[f"{map_name}|ql|{column}"]
        for variant in ("aql", "aql_qnof"):
            a = f[f"{map_name}|{variant}|{column}"]
            more = _more(a, ql)
            if states:
                more = more and _more(f[f"{map_name}|{variant}|{states}"], f[f"{map_name}|ql|{states}"])
            worlds.append(((map_name, SHORT[variant]), more))
        parts.append(f"{map_name}: Q-learning {num(ql)}, accelerated {num(f[f'{map_name}|aql|{column}'])} "
                     f"(default), {num(f[f'{map_name}|aql_qnof|{column}'])} (#4)"
                     + (f"; states {num(f[f'{map_name}|ql|{states}'])} / {num(f[f'{map_name}|aql|{states}'])} / "
                        f"{num(f[f'{map_name}|aql_qnof|{states}'])}" if states else ""))
    return worlds, parts, f


def _more_exploratory_entry(src: Sources) -> Entry:
    by = rule("exploration_by")
    worlds, parts, f = _exploration(src, f"pairs_visited_by_{by}_median", f"states_visited_by_{by}_median")
    totals = "; ".join(f"{m}: {num(f[f'{m}|ql|pairs_visited_median'])} / {num(f[f'{m}|aql|pairs_visited_median'])} / "
                       f"{num(f[f'{m}|aql_qnof|pairs_visited_median'])}" for m in _study_maps(f))
    numbers = (f"distinct state-action pairs taken by episode {by} (median over {num(f['study_seeds'])} seeds): "
               + "; ".join(parts) + f". By episode 500 (Q-learning / accelerated / #4): {totals}.")
    note = (f"'more': by episode {by}, the accelerated median of both pairs and states above Q-learning's by more "
            f"than {pct(rule('more_margin'))}; " + (split_note(worlds) or
                                                    ("more on every map and reading" if all(h for _, h in worlds)
                                                     else "more on no map under either reading")))
    return Entry(numbers, over(worlds), note)


@evaluates("more-exploratory-intro", "more-exploratory-iv-b", "more-exploratory-fig5")
def _more_exploratory(src: Sources) -> Entry:
    return _more_exploratory_entry(src)


@evaluates("more-exploratory-meaningful")
def _meaningful(src: Sources) -> Entry:
    f = src.facts("claims_measured")
    worlds, parts = [], []
    for m in _study_maps(f):
        steps = {v: (f[f"{m}|{v}|train_steps_total"] - f[f"{m}|{v}|fail_moves"]) / f[f"{m}|{v}|runs"]
                 for v in VARIANTS}
        for v in ("aql", "aql_qnof"):
            worlds.append(((m, SHORT[v]), _more(steps[v], steps["ql"])))
        parts.append(f"{m}: Q-learning {num(round(steps['ql']))}, accelerated {num(round(steps['aql']))} (default), "
                     f"{num(round(steps['aql_qnof']))} (#4); distinct such pairs {num(f[f'{m}|ql|meaningful_pairs_median'])} "
                     f"/ {num(f[f'{m}|aql|meaningful_pairs_median'])} / {num(f[f'{m}|aql_qnof|meaningful_pairs_median'])}")
    numbers = ("training steps per run that do not enter a fail state (the experience of the meaningful space; mean "
               f"over {num(f['study_seeds'])} seeds), and the distinct pairs they take (median over "
               f"{num(f[f'{RECONSTRUCTION}|ql|table_runs'])} seeds): " + "; ".join(parts) + ".")
    return Entry(numbers, over(worlds), "'more experience': more such steps than Q-learning by more than "
                 f"{pct(rule('more_margin'))}; " + (split_note(worlds) or
                                                    ("on every map and reading" if all(h for _, h in worlds)
                                                     else "on no map under either reading")))


@evaluates("more-exploratory-organization", "more-exploratory-iii-b")
def _faster_and_more(src: Sources) -> Entry:
    faster = _faster_verdict(src)
    more = _more_exploratory_entry(src)
    verdict = combine(faster.verdict, more.verdict)
    return Entry(f"faster: {faster.numbers} More exploratory: {more.numbers}", verdict,
                 f"faster convergence: {faster.verdict}; more exploratory: {more.verdict}")


# --- Q-learning and the schedules (#18) -------------------------------------------------------------

def _schedules(src: Sources, variants=("ql",)):
    f = src.facts("claims_measured")
    names = [s.strip() for s in re.split(r", (?=constant|tau =)", str(f["schedules"]))]
    return f, names


@evaluates("ql-not-affected-by-policy", "ql-learned-irrespective-of-policy", "ql-insensitive-to-exploration",
           "ql-convergence-not-affected-by-exploration")
def _ql_values_policy(src: Sources) -> Entry:
    f, names = _schedules(src)
    worlds, parts = [], []
    for name in names:
        key = f"schedule|{name}|ql"
        reach, settled = f[f"{key}|reach_goal"], f[f"{key}|settled"]
        parts.append(f"{name}: {share(reach, f[f'{key}|runs'])} final greedy runs reach a goal, {share(settled, reach)} "
                     f"of them with QN along the path at its fixed point; convergence median "
                     f"{episode(f[f'{key}|convergence_median'])}")
        if reach:
            worlds.append((name, settled / reach >= rule("settled")))
    numbers = "Q-learning on the reconstruction: " + "; ".join(parts) + "."
    no_path = [n for n in names if f[f"schedule|{n}|ql|reach_goal"] == 0]
    note = ("the values: QN along each final path at 100 gamma^k; the speed is what the schedule changes"
            + (f"; under {listing(no_path)} no final greedy run reaches a goal, so no values to compare"
               if no_path else ""))
    return Entry(numbers, over(worlds), note + ("; " + split_note(worlds) if split_note(worlds) else ""))


def _schedule_convergence(f, name, variant):
    return f[f"schedule|{name}|{variant}|convergence_median"]


@evaluates("exploration-tradeoff-needed")
def _tradeoff(src: Sources) -> Entry:
    f, names = _schedules(src)
    base = _schedule_convergence(f, SCHEDULE_DEFAULT, "ql")
    high = _schedule_convergence(f, "constant tau 200", "ql")
    parts = [f"{n}: {share(f[f'schedule|{n}|ql|converged'], f[f'schedule|{n}|ql|runs'])} converge, median "
             f"{episode(_schedule_convergence(f, n, 'ql'))}" for n in names]
    holds = _faster(base, high)
    low = _schedule_convergence(f, "constant tau 1", "ql")
    return Entry("Q-learning on the reconstruction: " + "; ".join(parts) + ".", AGREES if holds else DIFFERS,
                 "excessive exploration (constant tau 200) " + ("converges later than eq. (6)'s decreasing tau"
                                                                if holds else "does not converge later")
                 + ("; but exploiting from the start (constant tau 1) converges earlier still, so the decreasing "
                    "schedule is not what helps (tau-high-then-low)" if _faster(low, base) else ""))


@evaluates("tau-high-then-low")
def _high_then_low(src: Sources) -> Entry:
    """Start high then decrease (eq. (6) from tau_max = 200) against starting low (the same fall from a
    lower tau_max, or tau = 1 throughout), on every map of the study, each variant: 'performance'
    read as the paper's, the convergence episode."""
    f = src.facts("claims_measured")
    taus = [float(t) for t in str(f["start|taus"]).split(",")]
    high, lows = max(taus), [t for t in taus if t < max(taus)]
    worlds, parts = [], []
    for m in _study_maps(f):
        cells = []
        for v in VARIANTS:
            med = {t: f[f"start|{m}|{v}|{t:g}|convergence_median"] for t in taus}
            if all(is_nan(x) for x in med.values()):
                cells.append(f"{SHORT[v]} never under any")
                continue
            worlds.append(((m, SHORT[v]), all(_faster(med[high], med[t]) for t in lows)))
            cells.append(f"{SHORT[v]} " + " / ".join(episode(med[t]) for t in taus))
        parts.append(f"{m}: " + ", ".join(cells))
    numbers = (f"median convergence episode ({num(f['start|seeds'])} seeds; a run that never converges later than any), "
               f"tau_max = {' / '.join(f'{t:g}' for t in taus)} with tau falling by 1 per episode to 1 (Q-learning, "
               "accelerated default, #4): " + "; ".join(parts) + ".")
    held = [label for label, h in worlds if h]
    note = (f"'start at high value': tau_max = {high:g} converges before every lower start; it does in "
            f"{len(held)} of {len(worlds)} (map, algorithm) cells where some start converges"
            + (f" ({_grouped(held)})" if held and len(held) < len(worlds) else ""))
    return Entry(numbers, over(worlds), note)


# --- the algorithm, by construction (Tables I and II) ------------------------------------------------

def _tables_carried_out(src: Sources):
    t = src.table("table1_2_algorithms")
    lines = t[t["table_II"].notna() & (t["table_II"].astype(str) != "")]
    found = lines["aql_where"].notna() & (lines["aql_where"].astype(str) != "")
    return int(found.sum()), len(lines)


@evaluates("aql-separate-fail-value")
@construction("the code was written from Table II")
def _separate(src: Sources) -> Entry:
    found, n = _tables_carried_out(src)
    f = src.facts("table1_2_algorithms_verdict")
    numbers = (f"{share(found, n)} lines of Table II found in the code, among them “{f['table_II_only']}”; "
               f"a Q-learning run gives no pair a pF (largest {num(f['ql_max_p_fail'])})")
    return Entry(numbers, AGREES if found == n and f["ql_max_p_fail"] == 0 else DIFFERS,
                 "pF and QF are tables of their own beside QN")


@evaluates("action-uses-success-and-fail")
@construction("the code was written from eqs. (2)-(3)")
def _uses_both(src: Sources) -> Entry:
    found, n = _tables_carried_out(src)
    f = src.facts("table1_2_algorithms_verdict")
    gap = f["eq2_ratio_gap"]
    numbers = (f"{share(found, n)} lines of Table II in the code; eq. (3) weighs QT = QN + QF, exp(QF/tau) = 1 - pF "
               f"to {num(gap, 2)}")
    return Entry(numbers, AGREES if found == n and gap < rule("exact_gap") else DIFFERS,
                 "under #4's default QN holds only what led to goals, QF only what led to fail states")


@evaluates("aql-modifies-exploration-iii", "boltzmann-controls-qf", "aql-modifies-exploration-v")
@construction("the code was written from eqs. (2)-(3)")
def _modifies(src: Sources, claim: Claim) -> Entry:
    f = src.facts("table1_2_algorithms_verdict")
    gap, keep = f["eq2_ratio_gap"], f["one_minus_pmax"]
    numbers = (f"exp(QF/tau) = 1 - pF to {num(gap, 2)} at every tau: a move blamed with pmax keeps "
               f"{num(keep, 2)} of its weight in (3); Q-learning's learned {num(f['ql_q_after_fail'])} weighs "
               f"{num(f['ql_weight_tau_max'], 2)} at tau {num(f['tau_max'])} and {num(f['ql_weight_tau_min'], 2)} "
               f"at tau {num(f['tau_min'])}")
    note = ("under #5's alternative (QF frozen at the failure's tau) the weight is (1 - pF)^(tau_blamed/tau)"
            if claim.id != "aql-modifies-exploration-v" else
            "QF steers the Boltzmann choice; whether it also steers the greedy run is #10 (default: yes)")
    return Entry(numbers, AGREES if gap < rule("exact_gap") and keep < 1 else DIFFERS, note)


@evaluates("negative-reward-lowers-choice")
@construction("the Boltzmann rule was coded as printed")
def _negative_reward(src: Sources) -> Entry:
    f = src.facts("table1_2_algorithms_verdict")
    hi, lo = f["ql_weight_tau_max"], f["ql_weight_tau_min"]
    numbers = (f"Q-learning's QN of a fail move after one -100: {num(f['ql_q_after_fail'])}; its Boltzmann weight "
               f"relative to a move valued 0: {num(hi, 2)} at tau {num(f['tau_max'])}, {num(lo, 2)} at tau "
               f"{num(f['tau_min'])}")
    return Entry(numbers, AGREES if hi < 1 and lo < 1 else DIFFERS)


@evaluates("ql-fail-q-decreases")
@construction("eq. (1) was coded as printed")
def _fail_q_decreases(src: Sources) -> Entry:
    f = src.facts("table1_2_algorithms_verdict")
    g = src.facts("fig5_q_values_verdict")
    q, init = f["ql_q_after_fail"], g["q_init"]
    numbers = (f"Q-learning: QN of a fail move goes from {num(init)} to {num(q)} after one update; the accelerated "
               f"algorithm (#4's default) never updates the fail move Q(190,4) in "
               f"{share(g['aql_never_updated_Q(190,4)'], g['seeds'])} seeds")
    return Entry(numbers, AGREES if q < init else DIFFERS,
                 "a statement about Q-learning; the accelerated algorithm's QN learns it only under #4's alternative")


@evaluates("ql-model-free")
@construction("eq. (1) was coded from the paper's formula, which reads no model")
def _model_free(src: Sources) -> Entry:
    f = src.facts("claims_measured")
    arguments = str(f["eq1|arguments"])
    model = [a for a in ("world", "next_state", "transition", "cum_prob", "kind") if a in arguments]
    return Entry(f"eq. (1) reads {arguments}", AGREES if not model else DIFFERS,
                 "it reads the reward and the next state's values, never the transition table")


@evaluates("aql-small-memory-user-set", "aql-small-trace-v")
def _small_memory(src: Sources) -> Entry:
    f = src.facts("table1_2_algorithms_verdict")
    c, pairs = f["c"], f["memory_pairs"]
    g = src.facts("claims_measured")
    numbers = (f"the trace kept to blame a failure: {num(pairs)} pairs = 2c + 1 at c = {num(c)} (2c = {num(2 * c)} "
               f"under #8's alternative), beside the {num(g['world|states'])} x 4 value tables")
    return Entry(numbers, AGREES if pairs in (2 * c, 2 * c + 1) else DIFFERS, "set by the user through c")


@evaluates("memory-2c", "additional-costs-qf-and-2c")
def _memory_2c(src: Sources, claim: Claim) -> Entry:
    f = src.facts("table1_2_algorithms_verdict")
    c, pairs = f["c"], f["memory_pairs"]
    numbers = (f"pairs the loop keeps: {num(pairs)} under #8's default (eq. (5) over the l + 1 pairs m - l .. m, "
               f"l up to 2c = {num(2 * c)}); 2c = {num(2 * c)} under its alternative (l pairs)")
    worlds = [("#8's alternative (l pairs)", True), ("#8's default (l + 1 pairs)", pairs == 2 * c)]
    note = split_note(worlds)
    if claim.id == "additional-costs-qf-and-2c":
        note += "; the code keeps pF beside QF (and ln(1 - pF), the tau of each blame) to follow tau in eq. (2)"
    return Entry(numbers, over(worlds), note)


@evaluates("trace-length-max-2c")
@construction("eq. (4) was coded as printed")
def _max_2c(src: Sources) -> Entry:
    f = src.facts("table1_2_algorithms_verdict")
    c, l = f["c"], f["max_l"]
    return Entry(f"largest l of eq. (4) at c = {num(c)}: {num(l)} (l takes {f['l_values']}); in real fail episodes "
                 f"{f['checked_l']}", AGREES if l == 2 * c else DIFFERS)


def _eq5(src: Sources):
    t = src.table("table1_2_algorithms_eq5")
    f = src.facts("table1_2_algorithms_verdict")
    return t, f


@evaluates("pmin-pmax-bounds")
def _pmin_pmax(src: Sources) -> Entry:
    t, f = _eq5(src)
    g = src.facts("claims_measured")
    lo, hi = float(t["p_fail"].min()), float(t["p_fail"].max())
    smallest_l = g["blame_l|smallest_p"]
    numbers = (f"pF of eq. (5) over l + 1 pairs (#8's default) runs from {num(lo)} to {num(hi)} (pmin = "
               f"{num(f['p_min'])}, pmax = {num(f['p_max'])}); over l pairs (#8's alternative) the smallest pF at "
               f"l = 2c is {num(smallest_l)}, "
               + ("which is pmin" if abs(smallest_l - f["p_min"]) < rule("exact_gap") else "so pmin is never assigned"))
    worlds = [("#8's default", abs(lo - f["p_min"]) < rule("exact_gap") and abs(hi - f["p_max"]) < rule("exact_gap")),
              ("#8's alternative", abs(smallest_l - f["p_min"]) < rule("exact_gap"))]
    return Entry(numbers, over(worlds), split_note(worlds))


def _blame_check(src: Sources):
    check = src.table("table1_2_algorithms_check")
    fails = check[check["outcome"] == "fail"]
    ok = bool(len(fails) and fails["steps_match"].all() and (fails["max_p_gap"] < rule("exact_gap")).all())
    return ok, len(fails)  # no fail episode checked is no pass


@evaluates("blame-from-m-minus-l-to-m")
def _blame_range(src: Sources) -> Entry:
    ok, n = _blame_check(src)
    f = src.facts("fig2_traces_verdict")
    numbers = (f"in {num(n)} fail episodes of real runs (Tables I-II notebook) every pair m - l .. m was blamed as "
               f"eqs. (4)-(5) say and no other: {ok}; Fig. 2's traces: l = {f['l_values']}, ramps {f['ramps']}")
    worlds = [("#8's default (m - l .. m)", ok), ("#8's alternative (m - l + 1 .. m)", False)]
    return Entry(numbers, over(worlds), notes(split_note(worlds), "the text's '2c of memory' (memory-2c) fits the "
                 "alternative, this sentence the default: they cannot both hold"))


@evaluates("pmax-on-move-into-fail")
@construction("eq. (5) was coded as printed")
def _pmax_last(src: Sources) -> Entry:
    t, f = _eq5(src)
    last = t[t["offset"] == 0]
    ok = bool((np.abs(last["p_fail"] - f["p_max"]) < rule("exact_gap")).all())
    checked, n = _blame_check(src)
    values = ", ".join(num(v) for v in sorted(set(last["p_fail"])))
    numbers = (f"pF of the move into the fail state (i = m) for every l: {values}"
               f" (pmax = {num(f['p_max'])}); checked in {num(n)} fail episodes of real runs: {checked}")
    return Entry(numbers, AGREES if ok and checked else DIFFERS)


@evaluates("pmax-below-one")
@construction("aql.Config's p_max was set to the paper's 0.9")
def _pmax_below(src: Sources) -> Entry:
    f = src.facts("table1_2_algorithms_verdict")
    p = f["p_max"]
    return Entry(f"pmax = {num(p)}: QF = tau ln(1 - pmax) = {num(math.log(1 - p), 3)} tau; a move blamed with pmax "
                 f"keeps {num(f['one_minus_pmax'], 2)} of its weight", AGREES if p < 1 else DIFFERS,
                 "the paper's own pmax, 0.9, leaves a tenth of the weight: 'close to 1' only loosely")


@evaluates("qf-always-negative")
@construction("eqs. (2) and (5) were coded as printed")
def _qf_negative(src: Sources) -> Entry:
    t, f = _eq5(src)
    lo, hi = float(t["p_fail"].min()), float(t["p_fail"].max())
    return Entry(f"pF assigned by eq. (5): {num(lo)} to {num(hi)}, so QF = tau ln(1 - pF) < 0 on every blamed pair; "
                 f"QF = 0 on a pair never blamed (pF starts at 0, #15)", AGREES if 0 < lo and hi < 1 else DIFFERS,
                 "negative wherever pF > 0, as the sentence's premise says; zero elsewhere")


@evaluates("fail-value-past-and-future")
def _past_future(src: Sources) -> Entry:
    ok, n = _blame_check(src)
    f = src.facts("claims_measured")
    r = RECONSTRUCTION
    numbers = (f"the past: in {num(n)} fail episodes the blamed pairs were exactly the last l + 1 moves: {ok}; the "
               f"future: {pct(f[f'{r}|aql|foreseen_share'])} of the accelerated agent's later fail moves on the "
               f"reconstruction (default readings) had been blamed before they were taken, "
               f"{pct(f[f'{r}|aql_qnof|foreseen_share'])} under #4's alternative")
    return Entry(numbers, AGREES if ok and f[f"{r}|aql|fails_foreseen"] > 0 else DIFFERS,
                 "QF records the past and is there when a future choice is made; whether it changes the choice "
                 "enough is qf-predicts-fail-few-steps and aql-avoids-fail-as-learning-progresses")


# --- failures: foreseen, avoided ----------------------------------------------------------------------

@evaluates("qf-predicts-fail-few-steps")
def _predicts(src: Sources) -> Entry:
    f = src.facts("claims_measured")
    worlds, parts = [], []
    for map_name in _study_maps(f):
        for variant in ("aql", "aql_qnof"):
            s = f[f"{map_name}|{variant}|foreseen_share"]
            worlds.append(((map_name, SHORT[variant]), not is_nan(s) and s > rule("majority")))
        parts.append(f"{map_name}: foreseen {pct(f[f'{map_name}|aql|foreseen_share'])} (default), "
                     f"{pct(f[f'{map_name}|aql_qnof|foreseen_share'])} (#4); Q-learning's fail moves with QN < 0 "
                     f"{pct(f[f'{map_name}|ql|feared_share'])}; episodes after 200 failing: Q-learning "
                     f"{pct(f[f'{map_name}|ql|fail_share_201_end'])}, accelerated "
                     f"{pct(f[f'{map_name}|aql|fail_share_201_end'])} / {pct(f[f'{map_name}|aql_qnof|fail_share_201_end'])}")
    numbers = ("share of the accelerated agent's fail moves whose pair was already blamed (pF > 0) when taken, all "
               "runs: " + "; ".join(parts) + ".")
    note = (f"'predicts': more than {pct(rule('majority'))} of its fail moves already blamed; "
            + (split_note(worlds) or ("so on every map and reading" if all(h for _, h in worlds) else "on none"))
            + "; a foreseen fail move was still taken, which is how far the prediction falls short of avoidance")
    return Entry(numbers, over(worlds), note)


def _failure_worlds(f: FactTable, quantity: str, better):
    worlds, parts = [], []
    for map_name in _study_maps(f):
        ql = f[f"{map_name}|ql|{quantity}"]
        for variant in ("aql", "aql_qnof"):
            worlds.append(((map_name, SHORT[variant]), better(f[f"{map_name}|{variant}|{quantity}"], ql)))
        parts.append(f"{map_name}: Q-learning {pct(ql)}, accelerated {pct(f[f'{map_name}|aql|{quantity}'])} (default), "
                     f"{pct(f[f'{map_name}|aql_qnof|{quantity}'])} (#4)")
    return worlds, parts


@evaluates("aql-avoids-fail-as-learning-progresses")
def _avoids(src: Sources) -> Entry:
    f = src.facts("claims_measured")
    worlds, parts = _failure_worlds(f, "fail_share_201_end", lambda a, q: a < q)
    numbers = "share of training episodes after episode 200 that end in a fail state: " + "; ".join(parts) + "."
    return Entry(numbers, over(worlds), "'a greater chance of avoiding a fail state': fewer late failures than "
                 "Q-learning; " + (split_note(worlds) or ("on every map and reading" if all(h for _, h in worlds)
                                                          else "on no map under either reading")))


@evaluates("main-principle-next-episode")
def _next_episode(src: Sources) -> Entry:
    f = src.facts("claims_measured")
    worlds, parts = _failure_worlds(f, "goal_after_fail", lambda a, q: a > q)
    numbers = "share of training episodes after a failed one that reach a goal: " + "; ".join(parts) + "."
    return Entry(numbers, over(worlds), split_note(worlds) or
                 ("higher than Q-learning's on every map and reading" if all(h for _, h in worlds)
                  else "not higher than Q-learning's on any map"))


@evaluates("ql-always-fell-early")
def _fell_early(src: Sources) -> Entry:
    f = src.facts("claims_measured")
    early = rule("early_episodes")
    worlds, parts = [], []
    for map_name in _study_maps(f):
        s = f[f"{map_name}|ql|fail_share_early"]
        worlds.append((map_name, s >= rule("always")))
        seeds = share(f[f"{map_name}|ql|no_goal_early"], f[f"{map_name}|ql|runs"])
        parts.append(f"{map_name}: {pct(s)} of episodes 1-{early} fail, {seeds} "
                     f"seeds reach no goal before episode {early + 1}, first goal median "
                     f"{episode(f[f'{map_name}|ql|first_goal_median'])}")
    numbers = "Q-learning: " + "; ".join(parts) + "."
    return Entry(numbers, over(worlds), f"'always': at least {pct(rule('always'))} of the first {early} episodes "
                 "end in a fail state" + ("; " + split_note(worlds) if split_note(worlds) else ""))


@evaluates("exploitation-after-200")
def _exploitation(src: Sources) -> Entry:
    f = src.facts("claims_measured")
    r = RECONSTRUCTION
    cells = _boltzmann_at_floor(f, list(VARIANTS))
    worlds = [(label, mean >= rule("exploitation")) for label, mean, _, paths, _ in cells if paths > 0]
    parts = []
    for map_name in _study_maps(f):
        parts.append(f"{map_name}: " + ", ".join(
            f"{VARIANT_LABELS[v]} {num(mean, 2)} ({share(paths, runs)} paths)"
            for (m, short), mean, _, paths, runs in cells for v in VARIANTS if m == map_name and SHORT[v] == short))
    numbers = (f"tau reaches {num(f['config|tau_min'])} at episode {num(f['tau|first_at_min'])} and stays there; "
               f"share of training episodes failing, 1-200 against 201-500, reconstruction: Q-learning "
               f"{pct(f[f'{r}|ql|fail_share_1_200'])} / {pct(f[f'{r}|ql|fail_share_201_end'])} (last failure median "
               f"{episode(f[f'{r}|ql|last_fail_median'])}), accelerated {pct(f[f'{r}|aql|fail_share_1_200'])} / "
               f"{pct(f[f'{r}|aql|fail_share_201_end'])}, #4 {pct(f[f'{r}|aql_qnof|fail_share_1_200'])} / "
               f"{pct(f[f'{r}|aql_qnof|fail_share_201_end'])}. Mean Boltzmann probability of the greedy action at "
               f"tau = {num(f['config|tau_min'])} along the final greedy path (median over runs): " + "; ".join(parts) + ".")
    no_path = [label for label, _, _, paths, _ in cells if paths == 0]
    note = (f"'exploitation': that probability at least {num(rule('exploitation'))} (the greedy action more likely than "
            "all others together; the stricter 'only the action with the maximum Q value' is ql-greedy-at-convergence, "
            "on the same data); "
            + (split_note(worlds) or ("so in every (map, algorithm) cell with a final path"
                                      if all(h for _, h in worlds) else
                                      "below it in every (map, algorithm) cell with a final path")))
    if no_path:
        note += (f"; no final path to judge for {_grouped(no_path)}: there the accelerated agent exploits a QN "
                 "that never learned the way to a goal")
    return Entry(numbers, over(worlds), note)


def _boltzmann_at_floor(f: FactTable, variants):
    """One reading of the final greedy paths for exploitation-after-200 and ql-greedy-at-convergence:
    per (map, variant) with a final path, the Boltzmann probability of the greedy action at tau =
    tau_min along it: (label, mean over the path, share of the path's states where it is at least
    only_max, paths, runs kept), medians over the runs."""
    cells = []
    for map_name in _study_maps(f):
        for variant in variants:
            key = f"{map_name}|{variant}"
            cells.append(((map_name, SHORT[variant]), f[f"{key}|p_greedy_mean_median"],
                          f[f"{key}|p_greedy_only_share_median"], f[f"{key}|paths"], f[f"{key}|table_runs"]))
    return cells


@evaluates("ql-greedy-at-convergence")
def _only_max(src: Sources) -> Entry:
    f = src.facts("claims_measured")
    cells = [c for c in _boltzmann_at_floor(f, ["ql"]) if c[3] > 0]
    boltzmann = [(label, not is_nan(only) and only >= rule("only_max_share")) for label, _, only, _, _ in cells]
    parts = [f"{label[0]}: {pct(only)} of the path's states (mean probability {num(mean, 2)})"
             for label, mean, only, _, _ in cells]
    numbers = (f"Q-learning after 500 episodes, tau = {num(f['config|tau_min'])}: share of the final greedy path's states "
               f"where the Boltzmann choice takes the greedy action with probability at least {num(rule('only_max'))} "
               "(median over runs): " + "; ".join(parts) + ". The greedy run after each episode (randomness removed, "
               "Section IV-B) takes the action of largest Q at every state by definition.")
    worlds = [("'selects' as the greedy run", True),
              ("'selects' as the Boltzmann choice at tau_min", all(h for _, h in boltzmann))]
    held = [label[0] for label, h in boltzmann if h]
    shares = [only for _, _, only, _, _ in cells]
    note = (f"the same data as exploitation-after-200, where the greedy action is more likely than all others together "
            f"(mean probability at least {num(rule('exploitation'))}); 'only' it (probability at least "
            f"{num(rule('only_max'))} at {pct(rule('only_max_share'))} of the path's states) holds on "
            f"{len(held)} of {len(cells)} maps (shares {pct(min(shares))} to {pct(max(shares))}); "
            + split_note(worlds))
    return Entry(numbers, over(worlds), note)


# --- the cost ----------------------------------------------------------------------------------------

def ns(x) -> str:
    """A time in ns: one decimal under 100 (a step), none above (a blame)."""
    return "—" if is_nan(x) else (f"{x:.1f}" if abs(x) < 100 else f"{x:,.0f}")


@evaluates("aql-cost-almost-same")
def _cost(src: Sources) -> Entry:
    from .step_cost import cost_summary

    table = src.table("cost")  # first: a missing file names `make benchmark`
    c = src.facts("claims_measured")["c"]
    try:
        s = cost_summary(table, RECONSTRUCTION, c)
    except KeyError as error:
        raise MissingFactError(str(error.args[0])) from None
    a, q = s.steps.loc["aql"], s.steps.loc["ql"]
    who = {"aql": "the accelerated agent's", "ql": "Q-learning's"}
    numbers = (f"a training step replayed on the same trajectories (make benchmark, median CPU time): on "
               f"{who['aql']} trajectories {ns(a['plain_ns'])} ns without the fail-value bookkeeping, "
               f"{ns(a['bookkeeping_ns'])} ns with it (ratio {num(a['ratio'])}; {num(a['ratio_outside_failures'])} "
               f"less its blames, {pct(a['failures_per_step'])} of the steps); on {who['ql']} "
               f"{ns(q['plain_ns'])} and {ns(q['bookkeeping_ns'])} ns ({num(q['ratio'])}; "
               f"{num(q['ratio_outside_failures'])}). The bookkeeping with QF never written (no blame) "
               f"costs {num(a['ratio_fixed'])}x: the extra time comes once QF holds values, in the choice (3) "
               "over QT = QN + QF. "
               f"A blame: {ns(a['blame_ns'])} ns where it happens ({num(a['pairs_per_blame'])} pairs on "
               f"average), {ns(s.blame_full_ns)} ns for a full trace of 2c + 1 = {num(2 * c + 1)} pairs timed "
               f"alone. c = {', '.join(num(x) for x in s.by_c['c'])}: ratio less blames "
               f"{', '.join(num(x) for x in s.by_c['ratio_outside_failures'])}; a full blame "
               f"{', '.join(ns(x) for x in s.by_c['blame_full_ns'])} ns")
    if len(s.by_map):
        numbers += "; on " + ", ".join(f"{m} {num(r)}" for m, r in zip(s.by_map["map"],
                                                                   s.by_map["ratio_outside_failures"]))
        numbers += " (the accelerated agent's trajectories, less blames)"
    if len(s.greedy) == 2:
        g = s.greedy
        numbers += (f". The greedy runs, timed apart: {num(g.loc['aql', 'greedy_ms_per_run'], 2)} ms a run "
                    f"beside {num(g.loc['aql', 'training_ms_per_run'], 2)} ms of training (accelerated), "
                    f"{num(g.loc['ql', 'greedy_ms_per_run'], 2)} beside "
                    f"{num(g.loc['ql', 'training_ms_per_run'], 3)} ms (Q-learning)")
    verdict = AGREES if s.judged <= rule("almost_same") else DIFFERS
    return Entry(numbers, verdict,
                 f"'almost the same': the step with the bookkeeping, its blames set apart (the claim's "
                 f"'except when the agent reaches fail states'), at most {num(rule('almost_same'))} times the "
                 f"step without, on both algorithms' trajectories on the reconstruction at c = {num(c)} (the "
                 f"larger: {num(s.judged)}); timings of one machine from `make benchmark` (benchmarks/cost.py), "
                 "not regenerated by make reproduce")


@evaluates("qf-not-updated-every-step")
def _not_every_step(src: Sources) -> Entry:
    f = src.facts("claims_measured")
    worlds, parts = [], []
    for map_name in _study_maps(f):
        for variant in ("aql", "aql_qnof"):
            s = f[f"{map_name}|{variant}|blame_steps_share"]
            worlds.append(((map_name, SHORT[variant]), s < 1))
        parts.append(f"{map_name}: {pct(f[f'{map_name}|aql|blame_steps_share'])} (default), "
                     f"{pct(f[f'{map_name}|aql_qnof|blame_steps_share'])} (#4)")
    numbers = ("share of the accelerated agent's training steps at which a blame writes QF: " + "; ".join(parts)
               + f". Under #5's default QF also follows tau: once per episode while tau falls (episodes 1-"
               f"{num(f['tau|first_at_min'])}), for every blamed pair (median {num(f[f'{RECONSTRUCTION}|aql|blamed_pairs_median'])} "
               "at the end on the reconstruction), not at every step.")
    return Entry(numbers, over(worlds))


# --- Q values (Fig. 5) ----------------------------------------------------------------------------

@evaluates("ql-converges-with-visits-intro", "ql-converges-with-visits-ii")
def _visits(src: Sources) -> Entry:
    """The textbook result, tested as meant: long runs in which every reachable pair is taken many
    times, QN against the world's fixed point Q*; the paper's 500 episodes beside it."""
    f = src.facts("claims_measured")
    t = src.table("fig5_q_values_never_updated")
    many, share_needed = rule("many_updates"), rule("theorem_share")
    worlds, parts = [], []
    for m in _study_maps(f):
        k = f"theorem|{m}"
        n1, n_many, ok = f[f"{k}|pairs_1"], f[f"{k}|pairs_{many:g}"], f[f"{k}|at_q_star_{many:g}"]
        worlds.append((m, n_many > 0 and ok / n_many >= share_needed))
        parts.append(f"{m}: {share(ok, n_many)} pairs updated at least {num(many)} times at Q* (of "
                     f"{share(f[f'{k}|at_q_star_1'], n1)} updated at all), largest gap {num(f[f'{k}|worst_gap_many'], 2)}")
    ql = t[t["variant"] == "ql"]
    short = [r.pair for r in ql.itertuples() if r.final_updates_median >= many and 2 * r.seeds_converged <= r.seeds]
    numbers = (f"Q-learning, {num(f['theorem|seeds'])} runs of {num(f['theorem|episodes'])} episodes at constant tau "
               f"{num(f['theorem|tau'])} per map, QN within {pct(rule('q_star_tolerance'))} of Q* (value iteration): "
               + "; ".join(parts) + f". In the paper's 500 episodes (Fig. 5, {num(ql['seeds'].iloc[0])} seeds), "
               + (f"{listing(short)} take at least {num(many)} updates (median) and settle in at most half the seeds"
                  if short else f"every tracked pair with at least {num(many)} updates settles in most seeds"))
    note = (f"'visited many times': at least {num(many)} eq. (1) updates; the pair at Q* in at least "
            f"{pct(share_needed)} of cases on a map; " + (split_note(worlds) or ("on every map" if all(h for _, h in worlds)
                                                                                   else "on no map")))
    if short:
        note += ("; within the paper's 500 episodes those pairs do not settle though taken often: the theorem asks "
                 "every pair to be visited many times, which long runs give")
    return Entry(numbers, over(worlds), note)


NEVER = math.inf  # a median convergence episode beyond the last episode: later than any


def _all_seed_median(seeds: int, converged: int, converged_median) -> tuple[float, float]:
    """Bounds on the median settle episode over *every* seed, a seed that never settles counting as
    later than any (:mod:`aql.analysis.summaries`), from the count that settle and their median:
    exact when all settle (the converged median) or at most half do (never); otherwise at least the
    converged median and at most never."""
    if converged == seeds and not is_nan(converged_median):
        return float(converged_median), float(converged_median)
    if 2 * converged <= seeds or is_nan(converged_median):
        return NEVER, NEVER
    return float(converged_median), NEVER


def _pair_comparison(src: Sources):
    """Per tracked pair, Q-learning's and each accelerated variant's all-seed median settle episode
    (bounds, :func:`_all_seed_median`) from data/fig5_q_values_never_updated.csv; per variant
    (earlier, compared, undecided): the pairs where it settles earlier, the pairs where at least one
    of the two settles in most seeds, and those whose bounds overlap."""
    t = src.table("fig5_q_values_never_updated")
    if "converged_from_median_all_episode" in t:  # the median over every seed, as the notebook computed it
        exact = lambda r: NEVER if is_nan(r.converged_from_median_all_episode) else float(r.converged_from_median_all_episode)
        bounds = {(r.variant, r.pair): (exact(r), exact(r)) for r in t.itertuples()}
    else:
        bounds = {(r.variant, r.pair): _all_seed_median(r.seeds, r.seeds_converged, r.converged_from_median_episode)
                  for r in t.itertuples()}
    pairs = list(dict.fromkeys(t.loc[t["variant"] == "ql", "pair"]))
    counts = {}
    for variant in ("aql", "aql_qnof"):
        earlier = compared = undecided = 0
        for p in pairs:
            q, a = bounds[("ql", p)], bounds[(variant, p)]
            if q[0] == NEVER and a[0] == NEVER:
                continue  # neither settles in most seeds
            compared += 1
            if a[1] < q[0]:
                earlier += 1
            elif not a[0] >= q[1]:
                undecided += 1
        counts[variant] = (earlier, compared, undecided)
    return bounds, pairs, counts


def _bound_text(b) -> str:
    lo, hi = b
    return "never" if lo == NEVER else (f"{lo:.0f}" if lo == hi else f"{lo:.0f} or later")


@evaluates("aql-q-convergence-improved", "aql-q-converges-fewer-episodes")
def _q_earlier(src: Sources) -> Entry:
    bounds, pairs, counts = _pair_comparison(src)
    g = src.facts("fig5_q_values_verdict")
    neither = [p for p in pairs if bounds[("ql", p)][0] == NEVER and bounds[("aql", p)][0] == NEVER
               and bounds[("aql_qnof", p)][0] == NEVER]
    numbers = (f"median episode from which each tracked pair's QN stays within {num(g['tolerance_percent'])}% of its "
               f"optimal value, over all {num(g['seeds'])} seeds, a seed that never settles counting as later than "
               "any (Q-learning / accelerated, default readings / #4): "
               + "; ".join(f"{p} {_bound_text(bounds[('ql', p)])} / {_bound_text(bounds[('aql', p)])} / "
                           f"{_bound_text(bounds[('aql_qnof', p)])}" for p in pairs)
               + f". Earlier for the accelerated algorithm on {share(*counts['aql'][:2])} of the pairs that settle in "
               f"most seeds under either algorithm (default readings), {share(*counts['aql_qnof'][:2])} with QN updated "
               "on fail moves (#4)")
    worlds = [(VARIANTS[v][1], e * 2 > n) for v, (e, n, _) in counts.items()]
    note = ("'fewer episodes': earlier on most tracked pairs that settle in most seeds; "
            + (split_note(worlds) or ("under both readings" if all(h for _, h in worlds) else "under neither reading")))
    if neither:
        note += f"; {listing(neither)} settle in at most half the seeds under every variant, so they are not compared"
    undecided = {VARIANTS[v][1]: u for v, (_, _, u) in counts.items() if u}
    if undecided:
        note += "; undecided from the medians alone: " + ", ".join(f"{k} {v}" for k, v in undecided.items())
    return Entry(numbers, over(worlds), note)


@evaluates("fig5-caption-convergence")
def _caption5(src: Sources) -> Entry:
    f = src.facts("fig5_q_values_verdict")
    n = f["seeds"]
    near = ["Q(394,1)", "Q(393,1)", "Q(392,1)"]
    parts, worlds = [], []
    for label, prefix in (("Q-learning", "ql"), ("accelerated, default readings", "aql"), ("accelerated, #4", "aql_qnof")):
        counts = [f[f"{prefix}_converged_{p}"] for p in near]
        parts.append(f"{label}: " + ", ".join(f"{p} {share(k, n)}" for p, k in zip(near, counts)))
        if prefix != "ql":
            worlds.append((label, all(k * 2 > n for k in counts)))
    ql_ok = all(f[f"ql_converged_{p}"] * 2 > n for p in near)
    numbers = "seeds whose QN of the pairs next to the goal converges by episode 500: " + "; ".join(parts) + "."
    verdict = over([(label, h and ql_ok) for label, h in worlds])
    return Entry(numbers, verdict, notes(split_note(worlds), "" if ql_ok else
                                         "Q-learning's own values there converge in at most half the seeds"))


@evaluates("qt-converges-in-500-episodes")
def _qt_500(src: Sources) -> Entry:
    table = _readings(src)
    worlds, parts = [], []
    for reading in dict.fromkeys(table["reading"]):
        rows = [_row(table, reading, a) for a in ("ql", "aql")]
        holds = all(r["at_optimum"] / r["runs"] >= rule("optimum_share") for r in rows)
        worlds.append((reading, holds))
    d = src.reading_named("readings_reconstruction")
    for reading in (d, src.reading_named("readings_reconstruction", q_normal_on_fail=True)):
        for a in ("ql", "aql"):
            r = _row(table, reading, a)
            parts.append(f"{reading}, {'Q-learning' if a == 'ql' else 'accelerated'}: {share(r['at_optimum'], r['runs'])}")
    best = max(((reading, min(_row(table, reading, a)["at_optimum"] / _row(table, reading, a)["runs"]
                              for a in ("ql", "aql"))) for reading in dict.fromkeys(table["reading"])),
               key=lambda x: x[1])
    numbers = ("runs whose final greedy path after 500 episodes is the map's shortest (QT converged to the optimal "
               "along it), on the reconstruction: " + "; ".join(parts)
               + f"; the best reading for both: {best[0]} (the lower of the two shares {pct(best[1])}).")
    return Entry(numbers, over(worlds), f"'converged to the optimal': at least {pct(rule('optimum_share'))} of both "
                 "algorithms' runs on the shortest path; " + (split_note(worlds) or
                                                              ("under every reading" if all(h for _, h in worlds)
                                                               else "under no reading")))


@evaluates("ql-never-visited-pairs")
def _never_visited(src: Sources) -> Entry:
    """A remark about the paper's one run, so judged run by run: on each map, the share of Q-learning's
    runs that show it, under the inference's 'early' reading (none of the four pairs updated in the
    first E episodes: the next sentence places the remark in the early stage, and Fig. 5 plots these
    values converging) and under the literal one (never in the whole run)."""
    f = src.facts("claims_measured")
    maps = src.table("map_ensemble_maps")
    early, floor = rule("early_episodes"), rule("one_run_share")
    worlds, parts = [], []
    for map_name in _study_maps(f):
        runs = f[f"{map_name}|ql|runs"]
        e, lit = f[f"{map_name}|ql|never_updated_early_all"], f[f"{map_name}|ql|never_updated_all"]
        worlds.append(((map_name, "early"), e / runs >= floor))
        worlds.append(((map_name, "literal"), lit / runs >= floor))
        parts.append(f"{map_name} {share(e, runs)} early, {share(lit, runs)} literal")
    avoid = maps["avoids_paper_pairs_within_35"].astype(str).str.lower().eq("true")
    numbers = (f"Q-learning runs that update none of Q(394,1), Q(394,2), Q(191,4), Q(67,1) by eq. (1), in episodes "
               f"1-{early} ('early', the inference's reading) and in all {num(f['study_episodes'])} ('literal'): "
               + "; ".join(parts) + f". {share(int(avoid.sum()), len(maps))} generated maps have a fail-free path of "
               "at most 35 actions that avoids all four (a final path of 35 actions that never updates them needs one)")
    early_ok = [m for (m, r), h in worlds if r == "early" and h]
    literal_ok = [m for (m, r), h in worlds if r == "literal" and h]
    n = len(_study_maps(f))
    note = (f"a remark about one run: a map shows it if at least {pct(floor)} of its runs do; under the early reading "
            f"on {len(early_ok)} of {n} maps, under the literal reading on {len(literal_ok)} of {n}")
    return Entry(numbers, over(worlds), note)


# --- the paper's single-run numbers ---------------------------------------------------------------

def _paper(algorithm: str, what: str):
    from .convergence import PAPER

    return PAPER[algorithm][what]


def _one_run_worlds(src: Sources, algorithm: str, column: str, target: float, tolerance: float):
    """(label, our median within tolerance of the paper's) on the reconstruction under each reading
    that changes this algorithm's runs, and on the generated maps (share of maps)."""
    table = _readings(src)
    worlds = []
    for reading in dict.fromkeys(table["reading"]):
        r = _row(table, reading, algorithm)
        if reading != src.reading_named("readings_reconstruction") and truthy(r["same_runs_as_default"]):
            continue
        value = r[column]
        worlds.append((("the reconstruction", reading), not is_nan(value) and abs(value - target) <= tolerance))
    return worlds


def _maps_within(src: Sources, column: str, target: float, tolerance: float):
    table = src.table("map_ensemble")
    ok = table[column].notna() & ((table[column] - target).abs() <= tolerance)
    by = ok.groupby(table["reading"], sort=False).agg(["sum", "size"])
    return by


@evaluates("ql-convergence-287")
def _ql_287(src: Sources) -> Entry:
    target, tol = _paper("ql", "convergence_episode"), rule("convergence_tolerance")
    f = src.facts("fig4_learning_curve_verdict")
    worlds = _one_run_worlds(src, "ql", "convergence_median", target, tol)
    by = _maps_within(src, "ql_median", target, tol)
    for reading, row in by.iterrows():
        worlds.append((("some generated maps", reading), row["sum"] > 0))
    numbers = (f"{_fig4_default_text(src)}; seeds converged by episode {num(target)}: "
               f"{share(f['ql_converged_by_paper_episode'], f['seeds'])}, earliest {episode(f['ql_convergence_min'])}; "
               f"generated maps whose Q-learning median lies within {num(tol)} episodes of {num(target)}: "
               + "; ".join(f"{r} {share(row['sum'], row['size'])}" for r, row in by.iterrows()))
    return Entry(numbers, over(worlds), notes(f"our median within {num(tol)} episodes of the paper's single run",
                                              split_note(worlds)))


@evaluates("ql-final-length-35")
def _ql_35(src: Sources) -> Entry:
    target = _paper("ql", "final_greedy_steps")
    f = src.facts("fig4_learning_curve_verdict")
    head = _row_by(src.table("fig4_learning_curve_headline"), "reading", "ql")
    default = src.reading_named("readings_reconstruction")
    worlds = [(("the reconstruction", f"{default}, {num(f['seeds'])} seeds"), f["ql_final_median"] == target)]
    worlds += [w for w in _one_run_worlds(src, "ql", "final_median", target, rule("final_tolerance"))
               if w[0][1] != default]
    numbers = (f"Q-learning's final greedy length on the reconstruction: median {head['final greedy length, median [IQR]']} "
               f"over {num(f['seeds'])} seeds, {num(f['reward_ql_seeds'])} seeds exactly {num(target)}; under the other "
               "readings that change Q-learning's runs: " + "; ".join(
                   f"{r.reading} {num(r.final_median)}" for r in _readings(src).itertuples()
                   if r.algorithm == "ql" and not truthy(r.same_runs_as_default)))
    return Entry(numbers, over(worlds), split_note(worlds))


def _aql_cells(src: Sources, column: str, target: float, tolerance: float):
    """Where the accelerated algorithm's median lies within ``tolerance`` of ``target``: readings on the
    reconstruction, the factorial's combinations, the generated maps."""
    worlds = _one_run_worlds(src, "aql", column, target, tolerance)
    cells = src.table("readings_factorial_cells")
    if column not in cells:
        raise MissingFactError(f"data/readings_factorial_cells.csv has no column {column!r}")
    aql = cells[cells["algorithm"] == "aql"] if "algorithm" in cells else cells
    within = int((aql[column].notna() & ((aql[column] - target).abs() <= tolerance)).sum())
    worlds.append((("the reconstruction", "a combination of #3-#10"), within > 0))
    by = _maps_within(src, column, target, tolerance)
    for reading, row in by.iterrows():
        worlds.append((("some generated maps", reading), row["sum"] > 0))
    return worlds, within, len(aql), by


@evaluates("aql-convergence-81")
def _aql_81(src: Sources) -> Entry:
    target, tol = _paper("aql", "convergence_episode"), rule("convergence_tolerance")
    f = src.facts("fig4_learning_curve_verdict")
    from .inference import DEFAULT_SET

    predictive = src.table("inference_predictive")
    chosen = predictive[(predictive["observations"] == DEFAULT_SET) & (predictive["reading"] == "all")] \
        if {"observations", "reading"} <= set(predictive.columns) else predictive.iloc[:0]
    if chosen.empty:
        raise MissingFactError(f"data/inference_predictive.csv has no row for the set {DEFAULT_SET!r}, all readings")
    p = chosen.iloc[0]
    worlds, within, n, by = _aql_cells(src, "convergence_median", target, tol)
    default = (f"never converges under the default readings ({share(f['aql_reach'], f['seeds'])} final greedy runs "
               "reach a goal)" if f["aql_reach"] == 0 else f"under the default readings median "
               f"{episode(f['aql_convergence_median'])} ({share(f['aql_reach'], f['seeds'])} final greedy runs reach a goal)")
    numbers = (f"accelerated on the reconstruction ({num(f['seeds'])} seeds, Fig. 4): {default}; with QN updated on fail "
               f"moves (#4) median {episode(f['qnof_convergence_median'])} over every seed (a seed that never converges "
               f"later than any), {episode(f['qnof_converged_median'])} over the {num(f['qnof_converged'])} seeds that "
               f"converge, "
               f"{share(f['qnof_converged_by_paper_episode'], f['seeds'])} seeds converged by episode {num(target)}; "
               f"factorial combinations whose median lies within {num(tol)} of {num(target)}: {share(within, n)}; "
               "generated maps: " + "; ".join(f"{r} {share(row['sum'], row['size'])}" for r, row in by.iterrows())
               + f"; the inference's posterior predictive probability (observation set '{DEFAULT_SET}', every "
               f"reading alike) that one run converges within {num(tol)} episodes of it, given Q-learning's numbers: "
               f"{num(p['p_convergence_matches'], 3)} (90% {num(p['p_low'], 3)}-{num(p['p_high'], 3)})")
    return Entry(numbers, over(worlds), notes(f"our median within {num(tol)} episodes of the paper's",
                                              split_note(worlds) or ("under no reading, combination or map tried"
                                                                     if not any(h for _, h in worlds) else "everywhere")))


def _aql_33(src: Sources) -> Entry:
    target = _paper("aql", "final_greedy_steps")
    f = src.facts("fig4_learning_curve_verdict")
    g = src.facts("fig6_optimal_path_verdict")
    worlds, within, n, by = _aql_cells(src, "final_median", target, rule("final_tolerance"))
    default = (f"no seed reaches a goal ({share(f['aql_reach'], f['seeds'])})" if f["aql_reach"] == 0 else
               f"{share(f['aql_reach'], f['seeds'])} seeds reach a goal")
    fig6_default = ("none under the default" if "aql_actions" not in g else
                    f"{num(g['aql_actions'])} under the default")
    numbers = (f"accelerated final greedy length on the reconstruction: default readings, {default}; #4 median {num(f['qnof_final_median'])}, "
               f"{num(f['reward_aql_qnof_seeds'])} of {num(f['seeds'])} seeds at {num(target)}; the map's shortest "
               f"fail-free path: {num(g['shortest'])}; Fig. 6's seed {num(g['seed'])}: {num(g['aql_qnof_actions'])} actions "
               f"(#4), {fig6_default}; factorial combinations with median {num(target)}: {share(within, n)}; "
               "generated maps: " + "; ".join(f"{r} {share(row['sum'], row['size'])}" for r, row in by.iterrows()))
    return Entry(numbers, over(worlds), notes("our median equal to the paper's", split_note(worlds)))


@evaluates("aql-final-length-33", "optimal-path-33")
def _aql_33_claim(src: Sources) -> Entry:
    return _aql_33(src)


@evaluates("ql-total-reward-975-7", "aql-total-reward-971-3")
def _reward(src: Sources, claim: Claim) -> Entry:
    algorithm = "ql" if claim.id.startswith("ql") else "aql"
    key = "ql" if algorithm == "ql" else "aql_qnof"
    f = src.facts("fig4_learning_curve_verdict")
    g = src.facts("claims_measured")
    paper, length = f[f"reward_{key}_paper"], f[f"reward_{key}_length"]
    ceiling, best = f[f"reward_{key}_formula"], f[f"reward_{key}_qn_max"]
    precision = rule("reward_precision")
    variants = ["ql"] if algorithm == "ql" else ["aql", "aql_qnof"]
    cells = [(m, v) for m in _study_maps(g) for v in variants]
    worlds, parts, closest_by = [], [], {}
    for name, what in REWARD_READINGS.items():
        nearest = [g[f"{m}|{v}|reward|{name}|nearest"] for m, v in cells]
        nearest = [x for x in nearest if not is_nan(x)]
        closest = min(nearest, key=lambda x: abs(x - paper)) if nearest else float("nan")
        lo = min((g[f"{m}|{v}|reward|{name}|min"] for m, v in cells
                  if not is_nan(g[f"{m}|{v}|reward|{name}|min"])), default=float("nan"))
        hi = max((g[f"{m}|{v}|reward|{name}|max"] for m, v in cells
                  if not is_nan(g[f"{m}|{v}|reward|{name}|max"])), default=float("nan"))
        worlds.append((name, not is_nan(closest) and abs(closest - paper) <= precision))
        closest_by[name] = closest
        parts.append(f"{what}: {num(lo)} to {num(hi)}" + ("" if is_nan(closest) else
                                                            f", nearest {num(closest, 5)}"))
    at_length = sum(g[f"{m}|{v}|reward|runs_at_length"] for m, v in cells)
    numbers = (f"the paper's {num(paper)}, read six ways over the study's runs ({num(g['study_seeds'])} seeds on each "
               f"of {listing(_study_maps(g))}; "
               + ("Q-learning" if algorithm == "ql" else "the accelerated algorithm, default readings and #4")
               + f"; the path readings over the {num(at_length)} runs whose final path has the paper's "
               f"{num(length)} actions): " + "; ".join(parts)
               + f". On the reconstruction over {num(f['seeds'])} seeds (Fig. 4), #13's sum of QN at {num(length)} "
               f"actions is at most {num(ceiling, 5)} = 100 (1 - 0.9^n) / 0.1 (largest {num(best, 5)}); the paper's "
               f"number fits n = {num(f[f'reward_{key}_n_fit'], 4)} actions")
    if algorithm == "aql":
        numbers += f"; under the default readings no accelerated run reaches a goal there ({share(f['aql_reach'], f['seeds'])})"
    fits = [n for n, h in worlds if h]
    note = (f"a reading reproduces the number if a run gives it to within {num(precision)} (the paper prints one "
            "decimal); the text does not define the quantity; ")
    if fits:
        note += f"it does under {listing(REWARD_READINGS[n] for n in fits)}"
    else:
        name, value = min(closest_by.items(), key=lambda kv: abs(kv[1] - paper) if not is_nan(kv[1]) else math.inf)
        note += (f"no reading does: the nearest is {REWARD_READINGS[name]}, {num(value, 5)}, "
                 f"{num(abs(value - paper), 2)} from it (within the inference's {num(rule('reward_tolerance'))}"
                 if abs(value - paper) <= rule("reward_tolerance") else
                 f"no reading does: the nearest is {REWARD_READINGS[name]}, {num(value, 5)}, "
                 f"{num(abs(value - paper), 2)} from it (outside the inference's {num(rule('reward_tolerance'))}")
        note += f"); along a {num(length)}-action path QN sums to at most {num(ceiling, 5)}, and QT = QN + QF no more"
    return Entry(numbers, over(worlds), note)


# --- the setup ----------------------------------------------------------------------------------------

def _config_claim(src: Sources, claim_id: str, names: list[str]) -> Entry:
    f = src.facts("claims_measured")
    paper = quoted_numbers(claim_id)
    ours = [f[f"config|{n}"] for n in names]
    pairs = list(zip(names, paper, ours))
    ok = all(abs(p - o) < rule("exact_gap") for _, p, o in pairs)
    return Entry("aql.Config defaults: " + ", ".join(f"{n} = {num(o)}" for n, _, o in pairs)
                 + "; the paper: " + ", ".join(num(p) for _, p, _ in pairs), AGREES if ok else DIFFERS)


@evaluates("params-c-pmin-pmax")
@construction("aql.Config's defaults were set to the paper's values")
def _params(src: Sources) -> Entry:
    return _config_claim(src, "params-c-pmin-pmax", ["c", "p_min", "p_max"])


@evaluates("alpha-gamma-0-9")
@construction("aql.Config's defaults were set to the paper's values")
def _alpha_gamma(src: Sources) -> Entry:
    f = src.facts("claims_measured")
    paper = quoted_numbers("alpha-gamma-0-9")[-1]
    ok = f["config|alpha"] == paper and f["config|gamma"] == paper
    return Entry(f"aql.Config defaults alpha = {num(f['config|alpha'])}, gamma = {num(f['config|gamma'])}; the paper: "
                 f"{num(paper)}", AGREES if ok else DIFFERS)


@evaluates("tau-max-200")
@construction("aql.Config's defaults were set to the paper's values")
def _tau_max(src: Sources) -> Entry:
    f = src.facts("claims_measured")
    paper = quoted_numbers("tau-max-200")[1]
    return Entry(f"aql.Config tau_max = {num(f['config|tau_max'])} (the paper: {num(paper)}); tau of episode 1 = "
                 f"{num(f['tau|episode_1'])} (k = {num(f['config|first_k'])} first, #14)",
                 AGREES if f["config|tau_max"] == paper else DIFFERS,
                 "k = 0 in the first episode (#14's alternative) starts at 200")


@evaluates("tau-min-1")
@construction("aql.Config's defaults were set to the paper's values")
def _tau_min(src: Sources) -> Entry:
    f = src.facts("claims_measured")
    paper = quoted_numbers("tau-min-1")[-1]
    ok = f["config|tau_min"] == paper and f["tau|at_min_after"]
    return Entry(f"aql.Config tau_min = {num(f['config|tau_min'])} (the paper: {num(paper)}); tau reaches it at episode "
                 f"{num(f['tau|first_at_min'])} and stays: {f['tau|at_min_after']}", AGREES if ok else DIFFERS)


@evaluates("greedy-cap-1000")
@construction("aql.Config's default was set to the paper's value")
def _cap(src: Sources) -> Entry:
    f = src.facts("claims_measured")
    paper = quoted_numbers("greedy-cap-1000")[-1]
    return Entry(f"aql.Config greedy_cap = {num(f['config|greedy_cap'])} (the paper: {num(paper)})",
                 AGREES if f["config|greedy_cap"] == paper else DIFFERS,
                 "a greedy run that enters a fail state or loops is recorded at the cap too (#11)")


@evaluates("four-actions")
@construction("the grid world was coded with the paper's four moves")
def _four_actions(src: Sources) -> Entry:
    f = src.facts("claims_measured")
    n4, interior = f["world|cells_with_4_actions"], f["world|interior_cells"]
    ok = n4 == interior and f["world|interior_min_actions"] == 4 and \
        f["world|actions"] == "1 East, 2 West, 3 South, 4 North"
    return Entry(f"{num(n4)} of {num(f['world|states'])} cells have 4 valid actions (every one of the {num(interior)} "
                 f"interior cells); actions {f['world|actions']}", AGREES if ok else DIFFERS)


@evaluates("edge-states-2-or-3-actions")
@construction("the grid world was coded so that no move leaves the grid")
def _edges(src: Sources) -> Entry:
    f = src.facts("claims_measured")
    ok = str(f["world|corner_actions"]) == "2" and str(f["world|edge_actions"]) == "3"
    return Entry(f"valid actions: {f['world|corner_actions']} at the {num(f['world|corner_cells'])} corners, "
                 f"{f['world|edge_actions']} at the other {num(f['world|edge_cells'])} edge cells",
                 AGREES if ok else DIFFERS)


@evaluates("deterministic-world")
@construction("the paper's world is the code's slip = 0")
def _deterministic(src: Sources) -> Entry:
    f = src.facts("claims_measured")
    ok = f["world|max_outcomes"] == 1 and not f["world|stochastic"]
    return Entry(f"largest number of outcomes of an action: {num(f['world|max_outcomes'])} (slip = 0)",
                 AGREES if ok else DIFFERS)


@evaluates("four-goals-reward-100")
@construction("the map was drawn with four goals and the rewards coded as the paper's")
def _goals(src: Sources) -> Entry:
    f = src.facts("claims_measured")
    m = src.facts("fig3_map_verdict")
    paper = quoted_numbers("four-goals-reward-100")[-1]
    ok = m["goal_states_holds"] and str(f["world|goal_reward"]) == num(paper)
    return Entry(f"goal states: {m['goal_states_this_map']}; reward of a move into one: {f['world|goal_reward']}; "
                 f"goals an episode can enter: {num(m['enterable_goals'])}", AGREES if ok else DIFFERS,
                 "only one of the four goals can be entered on the reconstruction (the Fig. 3 notebook)")


@evaluates("fail-reward-minus-100")
@construction("the rewards were coded as the paper's")
def _fail_reward(src: Sources) -> Entry:
    f = src.facts("claims_measured")
    paper = quoted_numbers("fail-reward-minus-100")[-1]
    ok = str(f["world|fail_reward"]) == num(paper) and str(f["world|other_reward"]) == "0"
    return Entry(f"reward of a move into a fail state: {f['world|fail_reward']}; of every other move (not into a goal): "
                 f"{f['world|other_reward']}", AGREES if ok else DIFFERS,
                 "whether the accelerated agent's QN ever learns the -100 is #4 (default: no)")


def _map_fact(src: Sources, *names):
    m = src.facts("fig3_map_verdict")
    return m, all(m[n] for n in names)


@evaluates("map-s-f-g")
@construction("the reconstruction was drawn with S, F and G cells (#1)")
def _sfg(src: Sources) -> Entry:
    m, ok = _map_fact(src, "start_states_holds", "goal_states_holds", "fail_states_holds")
    return Entry(f"start states {m['start_states_this_map']}, goal states {m['goal_states_this_map']}, fail states "
                 f"{m['fail_states_this_map']}", AGREES if ok else DIFFERS,
                 "our reconstruction of the lost Fig. 3 (#1)")


@evaluates("fig3-caption-20x20")
@construction("the reconstruction was drawn 20 x 20 with fail cells (#1)")
def _caption3(src: Sources) -> Entry:
    m, ok = _map_fact(src, "size_holds", "fail_states_holds")
    return Entry(f"size {m['size_this_map']}, {num(m['fail_cells'])} fail cells", AGREES if ok else DIFFERS,
                 "the text gives no number of fail cells")


@evaluates("setup-20x20-boltzmann-baseline")
@construction("the map was drawn 20 x 20 and Q-learning coded with Boltzmann exploration")
def _setup_baseline(src: Sources) -> Entry:
    m, ok = _map_fact(src, "size_holds")
    t = src.facts("table1_2_algorithms_verdict")
    ql_ok = t["ql_max_p_fail"] == 0
    return Entry(f"map {m['size_this_map']}; Q-learning is the same loop with no pair blamed (largest pF "
                 f"{num(t['ql_max_p_fail'])}), so it chooses by Boltzmann over QN with eq. (6)'s tau (#18)",
                 AGREES if ok and ql_ok else DIFFERS)


@evaluates("fig5-panels-near-goals-arbitrary")
@construction("the reconstruction was drawn to put 394 next to a goal and keep 191 and 67 ordinary cells (#1)")
def _panels5(src: Sources) -> Entry:
    m, ok = _map_fact(src, "state_394_holds", "state_191_holds", "state_67_holds")
    return Entry(f"state 394: {m['state_394_this_map']}; 191: {m['state_191_this_map']}; 67: {m['state_67_this_map']}",
                 AGREES if ok else DIFFERS, "so it says nothing of the lost Fig. 3")


@evaluates("map-index-labels")
def _labels(src: Sources) -> Entry:
    m, _ = _map_fact(src, "state_394_holds")
    return Entry(f"with our numbering (#2: 1 at the bottom-left, row by row upward), state 394 on the reconstruction: "
                 f"{m['state_394_this_map']}",
                 UNTESTABLE, "the figure with its labels is lost; our map was drawn to fit the numbering, so nothing "
                 "here can test it")


@evaluates("fig4-axes-and-lines", "fig5-line-styles")
@construction("our figures were drawn with the paper's line styles")
def _styles(src: Sources) -> Entry:
    f = src.facts("claims_measured")
    ok = f["style|ql"] == "solid" and f["style|aql"] == "dotted"
    return Entry(f"Q-learning {f['style|ql']}, accelerated {f['style|aql']}; x-axis: the episode",
                 AGREES if ok else DIFFERS)


@evaluates("trace-length-depends-on-environment")
def _l_environment(src: Sources) -> Entry:
    f = src.facts("claims_measured")
    shares, medians = [], []
    for map_name in _study_maps(f):
        shares.append(f[f"{map_name}|aql|l_2c_share"])
        medians.append(f"{map_name} {num(f[f'{map_name}|aql|m_median'])}")
    constant = min(shares) >= rule("l_constant")
    numbers = (f"accelerated, default readings: share of fail episodes with l = 2c = {num(2 * f['c'])}: "
               + ", ".join(f"{m} {pct(s)}" for m, s in zip(_study_maps(f), shares))
               + f"; median m (pairs of a fail episode): {', '.join(medians)}")
    return Entry(numbers, DIFFERS if constant else AGREES,
                 "m varies with the map, but with c = 3 eq. (4) gives l = 2c whenever m > 6, so l hardly does"
                 if constant else "l varies between the maps")


@evaluates("fig2-trace-pattern")
def _pattern(src: Sources) -> Entry:
    f = src.facts("fig2_traces_verdict")
    n = f["context_seeds"]
    d, a = f["context_default_with_pattern"], f["context_qnof_with_pattern"]
    worlds = [("the default readings", d > 0), ("#4's alternative", a > 0)]
    return Entry(f"seeds with five consecutive training episodes fail, goal, fail, fail, goal: {share(d, n)} under the "
                 f"default readings ({share(f['context_default_with_goal'], n)} reach a goal in training at all), "
                 f"{share(a, n)} with QN updated on fail moves", over(worlds), split_note(worlds))


@evaluates("pmax-almost-surely-fails")
@construction("eq. (5) was coded as printed and the paper's world is deterministic")
def _pmax_fails(src: Sources) -> Entry:
    t, f = _eq5(src)
    last = t[t["offset"] == 0]
    earlier = t[t["offset"] < 0]
    ok = bool((np.abs(last["p_fail"] - f["p_max"]) < rule("exact_gap")).all()
              and (earlier["p_fail"] < f["p_max"]).all())
    g = src.facts("claims_measured")
    numbers = (f"only the move into the fail state (i = m) is given pmax = {num(f['p_max'])}, every earlier pair less "
               f"(largest {num(float(earlier['p_fail'].max()))}); "
               + ("in the deterministic world (1 outcome per action) that move enters the fail state every time"
                  if g["world|max_outcomes"] == 1 else f"in this world ({num(g['world|max_outcomes'])} outcomes per "
                  "action) that move need not enter the fail state"))
    return Entry(numbers, AGREES if ok and g["world|max_outcomes"] == 1 else DIFFERS,
                 "with re-blame 'max' or 'noisy_or' (#6) an earlier pair could reach pmax too; in a slipping world the "
                 "move blamed with pmax need not fail")


@evaluates("rl-numerous-trials", "ql-needs-much-experience")
def _numerous(src: Sources) -> Entry:
    f = src.facts("fig4_learning_curve_verdict")
    g = src.facts("claims_measured")
    median = f["ql_convergence_median"]
    return Entry(f"Q-learning converges at median episode {episode(median)} (earliest {episode(f['ql_convergence_min'])}) "
                 f"over {num(f['seeds'])} seeds, after {num(g[f'{RECONSTRUCTION}|ql|train_steps_median'])} training steps "
                 "per run in all (median)", AGREES if median >= rule("numerous") else DIFFERS,
                 f"'numerous': at least {num(rule('numerous'))} episodes")


@evaluates("high-alpha-oscillates-nondeterministic")
def _alpha(src: Sources) -> Entry:
    f = src.facts("stochastic_verdict")
    hot, in_use, cells = f["ql_q_cells_scattered"], f["ql_q_cells"], f["noisy_cells"]
    sd_hot, step_hot = f["ql_sd_rises_scattered"], f["ql_step_rises_scattered"]
    sd_rest, step_rest = f["ql_sd_rises"] - sd_hot, f["ql_step_rises"] - step_hot
    p_cells, p_more = f["ql_policy_cells"], f["ql_policy_variance_higher_at_high_alpha"]
    alphas = [a.strip() for a in str(f["alphas"]).split(",")]
    numbers = (f"the nondeterministic study (alpha {f['alphas']}, the last {num(f['late'])} episodes, {num(cells)} "
               f"slipping map-world cells): Q-learning's QN(394,1) is in use at every alpha in {num(in_use)} cells, "
               f"{num(hot)} of them where a slip from 394 can enter a fail state (the target of eq. (1) scatters); "
               f"there its late standard deviation rises with alpha in {share(sd_hot, hot)} and the size of a change "
               f"in {share(step_hot, hot)}; in the other {num(in_use - hot)} in-use cells in {share(sd_rest, in_use - hot)} "
               f"and {share(step_rest, in_use - hot)}. The variance of the greedy policy's success is higher at alpha "
               f"0.9 than at 0.1 in {share(p_more, p_cells)} cells where the policy succeeds "
               f"(rises steadily with alpha in {num(f['ql_policy_variance_rises'])})")
    q_holds = hot > 0 and sd_hot == hot and step_hot == hot
    policy_holds = p_cells > 0 and p_more * 2 > p_cells
    verdict = AGREES if q_holds and policy_holds else (DIFFERS if hot and p_cells else UNTESTABLE)
    note = (f"'might cause an oscillatory behavior': the Q values swing more at a high alpha where the target "
            f"scatters in {share(sd_hot, hot)} cells, the policy flickers more in {share(p_more, p_cells)}; the "
            f"evidence for the Q values is {num(hot)} cell{'' if hot == 1 else 's'} of {num(cells)}")
    return Entry(numbers, verdict, note)


@evaluates("future-nondeterministic")
def _future(src: Sources) -> Entry:
    f = src.facts("stochastic_verdict")
    answers = [(f.meaning(k).removesuffix(": the answer"), f[k]) for k in f.keys() if k.endswith("_answer")]
    numbers = (f"our nondeterministic study ({num(f['maps'])} maps, {num(f['noisy_worlds'])} slipping worlds each), "
               "does the acceleration survive slips: " + "; ".join(f"{k}: {v}" for k, v in answers))
    return Entry(numbers, UNTESTABLE, "a statement of what the paper left undone; the study answers the question it "
                 "leaves, not the sentence")


@evaluates("gamma-horizon")
@construction("Q* of a goal-only deterministic world is 100 gamma^(k-1) for a goal k moves ahead, so its weight "
              "follows gamma by the definition of the discounted return")
def _gamma(src: Sources) -> Entry:
    f = src.facts("claims_measured")
    gammas = sorted(float(k.split("|")[1]) for k in f.keys() if k.startswith("gamma|") and k.endswith("|value_at_start"))
    values = [f[f"gamma|{g:g}|value_at_start"] for g in gammas]
    rising = all(b > a for a, b in zip(values, values[1:]))
    numbers = ("the value at S of the reconstruction's goal, a shortest path ahead (Q* by value iteration), beside "
               "the 100 of a goal one move ahead: " + "; ".join(f"gamma {g:g}: {num(v, 3)}" for g, v in zip(gammas, values)))
    near_zero, near_one = values[0] < 1e-6, values[-1] > 50
    return Entry(numbers, AGREES if rising and near_zero and near_one else DIFFERS,
                 f"the far goal's value rises with gamma; at gamma {gammas[0]:g} it is below a millionth, at "
                 f"{gammas[-1]:g} above half an immediate goal's")


@evaluates("c-larger-for-large-state-space")
def _c_size(src: Sources) -> Entry:
    f = src.facts("claims_measured")
    sizes = [int(x) for x in str(f["c_study|sizes"]).split(",")]
    values = [int(x) for x in str(f["c_study|values"]).split(",")]
    best, parts = {}, []
    for n in sizes:
        med = {c: f[f"c_study|{n}|{c}|median"] for c in values}
        finite = {c: m for c, m in med.items() if not is_nan(m)}
        if finite:
            best[n] = min(finite, key=lambda c: (finite[c], c))
        parts.append(f"{n} x {n}: " + ", ".join(f"c = {c} {episode(med[c])} ({num(f[f'c_study|{n}|{c}|converged'])} "
                                                 "converge)" for c in values))
    numbers = (f"accelerated (QN also updated on fail moves, #4), the first 'scattered' map of each size, "
               f"{num(f['c_study|seeds'])} seeds of {num(f['c_study|episodes'])} episodes, median convergence episode "
               "(never later than any): " + "; ".join(parts)
               + ". Best c by size: " + ", ".join(f"{n} x {n}: {c}" for n, c in best.items()))
    if len(best) < 2:
        return Entry(numbers, UNTESTABLE, "fewer than two sizes where some c converges")
    ordered = [best[n] for n in sizes if n in best]
    grows = ordered[-1] > ordered[0] and all(b >= a for a, b in zip(ordered, ordered[1:]))
    return Entry(numbers, AGREES if grows else DIFFERS,
                 "'adjusted to high' for a large state space: the best c grows with the map's size; "
                 + ("it does" if grows else "it does not") + "; one map per size, under #4 only")


@evaluates("ql-off-policy")
def _off_policy(src: Sources) -> Entry:
    """Off-policy: Q-learning's values are those of the greedy policy whatever the behaviour; an
    on-policy learner's fixed point (SARSA's Q^pi) is the behaviour policy's own."""
    f = src.facts("claims_measured")
    _, names = _schedules(src)
    settled = []
    for name in names:
        key = f"schedule|{name}|ql"
        if f[f"{key}|reach_goal"]:
            settled.append((name, f[f"{key}|settled"] / f[f"{key}|reach_goal"] >= rule("settled")))
    maps = _study_maps(f)
    many = rule("many_updates")
    theorem = all(f[f"theorem|{m}|at_q_star_{many:g}"] >= rule("theorem_share") * f[f"theorem|{m}|pairs_{many:g}"]
                  for m in maps)
    star = f["onpolicy|q_star_start"]
    taus = sorted(float(k.split("|")[1].removeprefix("tau_")) for k in f.keys()
                  if k.startswith("onpolicy|tau_"))
    q_pi = {t: f[f"onpolicy|tau_{t:g}|q_pi_start"] for t in taus}
    differs = all(abs(star - v) > rule("exact_gap") for v in q_pi.values())
    numbers = (f"Q-learning's QN along its final path sits at the fixed point of the greedy policy under "
               f"{share(sum(h for _, h in settled), len(settled))} behaviour schedules with a final path "
               f"({listing([n for n, _ in settled])}), and at Q* after long runs at tau {num(f['theorem|tau'])} on "
               f"{'every' if theorem else 'not every'} map; an on-policy learner (SARSA) behaving by Boltzmann over "
               f"Q* converges to that policy's Q^pi instead: at S "
               + ", ".join(f"{num(v, 3)} at tau {t:g}" for t, v in q_pi.items()) + f", against Q*(S) = {num(star, 3)}")
    ok = all(h for _, h in settled) and theorem and differs
    return Entry(numbers, AGREES if ok else DIFFERS,
                 "no SARSA learner runs here: its fixed point is computed by policy evaluation; the "
                 "off-policy half is Q-learning's own runs")


@evaluates("fail-state-is-failure")
@construction("the code was written from Table II, whose fail branch is this definition")
def _fail_is_failure(src: Sources) -> Entry:
    ok, n = _blame_check(src)
    return Entry(f"in {num(n)} fail episodes of real runs (Tables I-II notebook) the move into the fail state was "
                 f"blamed by eqs. (4)-(5), as a failure experience: {ok}", AGREES if ok and n else DIFFERS,
                 "a too-long episode counts as one only under #9's alternative (failure-step-threshold)")


@evaluates("fig1-caption")
@construction("our Fig. 1 was drawn to the caption")
def _caption1(src: Sources) -> Entry:
    f = src.facts("fig1_block_diagram_verdict")
    ok = f["not_reached"] == 0 and f["equations_not_drawn"] == "none"
    return Entry(f"our block diagram: {num(f['boxes'])} blocks drawing eqs. {f['equations_drawn']}; {num(f['functions'])} "
                 f"names of the code in it, {num(f['not_reached'])} not reached from the loop; equations the loop calls "
                 f"and the diagram leaves out: {f['equations_not_drawn']}", AGREES if ok else DIFFERS,
                 "the paper's figure is lost")


@evaluates("fig2-caption")
@construction("our Fig. 2 was drawn to the caption")
def _caption2(src: Sources) -> Entry:
    f = src.facts("fig2_traces_verdict")
    n = f["fail_episodes_checked"]
    return Entry(f"our Fig. 2 draws windows of real training episodes; {num(n)} fail episodes of them checked against "
                 f"eqs. (4)-(5) (l = {f['l_values']}); the paper's pattern {f['paper_pattern']} occurs in "
                 f"{share(f['context_qnof_with_pattern'], f['context_seeds'])} seeds under #4, "
                 f"{share(f['context_default_with_pattern'], f['context_seeds'])} under the default readings",
                 AGREES if n > 0 else DIFFERS, "the paper's figure is lost; the pattern is fig2-trace-pattern")


@evaluates("fig4-caption")
@construction("our Fig. 4 was drawn to the caption")
def _caption4(src: Sources) -> Entry:
    head = src.table("fig4_learning_curve_headline")
    f = src.facts("fig4_learning_curve_verdict")
    ql, aql = _row_by(head, "reading", "ql"), _row_by(head, "reading", "aql")
    return Entry(f"our Fig. 4: the greedy length after each episode over {num(f['seeds'])} seeds, Q-learning "
                 f"({ql['seeds converged']} converge) against the accelerated algorithm ({aql['seeds converged']} "
                 "under the default readings)", AGREES, "the comparison it shows is aql-faster-iv-b")


@evaluates("grid-world-purpose")
@construction("the rewards were coded as the paper's: +100 into a goal, -100 into a fail state, 0 otherwise")
def _purpose(src: Sources) -> Entry:
    f = src.facts("claims_measured")
    g = src.facts("fig6_optimal_path_verdict")
    table = _readings(src)
    default = src.reading_named("readings_reconstruction")
    gamma = f["config|gamma"]
    value = f[f"gamma|{gamma:g}|value_at_start"]
    n = g["shortest"]
    ok = abs(value - 100 * gamma ** (n - 1)) < rule("exact_gap") * 100
    rows = {a: _row(table, default, a) for a in ("ql", "aql")}
    return Entry(f"Q*(S) = {num(value, 4)} = 100 x {num(gamma)}^({num(n)} - 1) for the reconstruction's shortest "
                 f"fail-free path of {num(n)} actions: the largest return is the shortest path's; runs ending on it "
                 f"(default readings): Q-learning {share(rows['ql']['at_optimum'], rows['ql']['runs'])}, accelerated "
                 f"{share(rows['aql']['at_optimum'], rows['aql']['runs'])}", AGREES if ok else DIFFERS,
                 "a statement of the task; how often each algorithm achieves it is aql-final-length-33 and "
                 "qt-converges-in-500-episodes")


@evaluates("rl-maximize-long-term")
def _long_term(src: Sources) -> Entry:
    f = src.facts("claims_measured")
    many = rule("many_updates")
    worlds, parts = [], []
    for m in _study_maps(f):
        k = f"theorem|{m}"
        ok, n = f[f"{k}|at_q_star_{many:g}"], f[f"{k}|pairs_{many:g}"]
        worlds.append((m, n > 0 and ok >= rule("theorem_share") * n))
        parts.append(f"{m} {share(ok, n)}")
    return Entry(f"pairs updated at least {num(many)} times whose QN sits at Q* after {num(f['theorem|episodes'])} "
                 f"episodes of Q-learning (so the greedy action there is the one of largest discounted return): "
                 + ", ".join(parts), over(worlds), split_note(worlds) or
                 "Q-learning discovers the optimal action wherever it has learned long enough")


# --- the notebook's verdict ---------------------------------------------------------------------------

def central_claims():
    """The paper's central claims, as themes: (label, claim ids in reading order)."""
    from .claims import RECURRING

    return (
        ("Faster convergence than Q-learning",
         ("aql-faster-iv-b", *[i for i in RECURRING["faster convergence"] if i != "aql-faster-iv-b"])),
        ("Q-learning's convergence episode and final path", ("ql-convergence-287", "ql-final-length-35")),
        ("The accelerated algorithm's convergence episode and final path",
         ("aql-convergence-81", "aql-final-length-33", "optimal-path-33")),
        ("The total received rewards", ("ql-total-reward-975-7", "aql-total-reward-971-3")),
        ("A more exploratory state and action space", RECURRING["more exploratory state and action space"]),
        ("QF predicts the fail state a few steps before", ("qf-predicts-fail-few-steps",)),
        ("Fewer failures as learning progresses", ("main-principle-next-episode",
                                                   "aql-avoids-fail-as-learning-progresses")),
        ("Q values converge in fewer episodes", ("aql-q-convergence-improved", "aql-q-converges-fewer-episodes")),
        ("Q-learning never visited the pairs of Fig. 5", ("ql-never-visited-pairs",)),
        ("Small memory: a trace of 2c", RECURRING["small memory (2c)"]),
        ("A computational cost almost that of Q-learning", ("qf-not-updated-every-step", "aql-cost-almost-same")),
    )


def theme_verdict(verdicts) -> str:
    """One word for a theme: its claims' common verdict, or 'mixed'."""
    values = list(dict.fromkeys(verdicts))
    return values[0] if len(values) == 1 else "mixed"


def ledger_verdict(ledger: pd.DataFrame):
    """The notebook's verdict in words (:class:`aql.analysis.facts.Verdict`), from the ledger alone."""
    from .facts import Facts, Verdict

    f = Facts()
    n = f.add("claims", len(ledger), "claims of the paper in the ledger")
    counts = ledger["verdict"].value_counts()
    for v in VERDICTS:
        f.add(f"verdict_{v.replace(' ', '_')}", int(counts.get(v, 0)), f"claims whose verdict is '{v}'")
    results = ledger[ledger["scope"] == "result"]
    r_counts = results["verdict"].value_counts()
    f.add("results", len(results), "claims about the paper's own experiment (scope 'result')")
    for v in VERDICTS:
        f.add(f"results_{v.replace(' ', '_')}", int(r_counts.get(v, 0)), f"of them, verdict '{v}'")
    lines = [
        f"**{n} claims.** " + "; ".join(f"{v}: {f['verdict_' + v.replace(' ', '_')]}" for v in VERDICTS)
        + f". Of the {f['results']} claims about the paper's own experiment: " + "; ".join(
            f"{v} {f['results_' + v.replace(' ', '_')]}" for v in VERDICTS if f["results_" + v.replace(" ", "_")])
        + "."]
    by = ledger.set_index("id")
    groups: dict[str, list[str]] = {}
    for label, ids in central_claims():
        verdicts = [by.loc[i, "verdict"] for i in ids]
        word = f.add(f"theme|{label}", theme_verdict(verdicts), f"{label}: the verdict of its claims")
        f.add(f"theme|{label}|claims", len(ids), f"{label}: claims")
        lead = by.loc[ids[0]]
        note = str(lead["note"]) if isinstance(lead["note"], str) and lead["note"] else ""
        spread = ", ".join(f"{v} {k}" for v, k in pd.Series(verdicts).value_counts().items())
        lines.append(f"**{label}** ({_plural_claims(len(ids))}: {spread}). `{ids[0]}`: {_first_clause(lead['ours'])}"
                     + (f"; {note}." if note else "."))
        groups.setdefault(word, []).append(label if label.startswith("Q") else label[0].lower() + label[1:])
    order = [AGREES, DEPENDS, DIFFERS, "mixed", UNTESTABLE]
    words = {AGREES: "hold", DEPENDS: "depend on an open reading or on the map",
             DIFFERS: "differ from ours", "mixed": "are mixed (some of their claims hold, others not)",
             UNTESTABLE: "cannot be tested here"}
    lines.append("**In short.** Of the paper's central claims, these " + "; these ".join(
        f"{words[w]}: {listing(groups[w])}" for w in order if w in groups) + ".")
    return Verdict("\n\n".join(lines), f.table())


def _first_clause(text: str) -> str:
    """A ledger number's first clause (up to the first '; ' outside brackets), for a summary."""
    depth = 0
    for i, ch in enumerate(text):
        depth += ch in "(["
        depth -= ch in ")]"
        if depth == 0 and text.startswith("; ", i):
            return text[:i]
    return text.rstrip(".")


def _plural_claims(k: int) -> str:
    return f"{k} claim" + ("" if k == 1 else "s")
