"""Claims weighed over the worlds: in how much of the inference's posterior a claim holds.

A claim of the paper's result ("the convergence of proposed algorithm is
faster than that of Q-learning") holds in some worlds (a map and a reading of
every open question) and not in others. One world where it holds does not
make it reproduced; what a reader needs is how much of the plausible worlds
it holds in. The inference (:mod:`aql.analysis.inference`) weighs the worlds
it ran: its stage one (Q-learning on 1,000 generated maps under #3 x #9) and
stage two (the accelerated algorithm under #4 x #10 on every (map, #3, #9)
cell that Q-learning's numbers allow under some observation set). Here each
claim becomes a *predicate* (:data:`PREDICATES`), evaluated per world from
that world's runs, and weighed three ways:

- ``prior``: the generator's families equally, the maps of a family uniformly,
  the readings uniformly. A predicate of Q-learning alone is weighed over every
  world of stage one. One that involves the accelerated algorithm can only be
  weighed over stage two's worlds, which are the worlds Q-learning's numbers
  allow under some observation set: its "prior" is the prior *restricted to
  them* (``prior_scope`` says which).
- ``given_ql``: the posterior given Q-learning's numbers (the default
  observation set, :data:`aql.analysis.inference.DEFAULT_SET`), the accelerated
  algorithm's readings uniformly: the question the repository asks.
- ``joint``: the posterior given both algorithms' numbers (empty where no world
  matches both).

A predicate is either of a *world* (``level="world"``: medians over the
world's seeds, a run that never converges later than any, e.g. "the
accelerated median convergence episode is earlier than Q-learning's") or of
*one run* (``level="run"``: the share of a world's runs for which it holds, as
the paper's numbers are one run's, e.g. "Q-learning's run converges within
the tolerance of 287"). Where a predicate is one of the observations the
posterior conditions on, its ``given_ql`` (or ``joint``) share is 1 or close
to it *by construction* (``conditioned_on`` names the weightings).

Every share carries a 90% Poisson-bootstrap interval over maps and runs
(:func:`aql.analysis.inference.resample_weights`, the inference's own
resampling): a world's medians are recomputed from the resampled runs. A
share is NaN where no world has weight.

Every number comes from :func:`holds` and :func:`holds_table`, worked out by
hand on small tables in tests/test_worlds.py.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import pandas as pd

from . import inference
from .inference import Evidence, InferenceError, Observations

WEIGHTINGS = ("prior", "given_ql", "joint")


@dataclass(frozen=True)
class Predicate:
    """A claim's test in one world: what it says, which algorithms' runs it reads, and whether it is
    of the world's medians or of one run."""

    name: str
    what: str
    algorithms: str  # "ql" (Q-learning's runs alone) or "both"
    level: str  # "world" or "run"
    observed: tuple[str, ...] = ()  # the weightings that condition on it (its share is then by construction)


PREDICATES = {p.name: p for p in (
    Predicate("aql_faster", "the accelerated algorithm's median convergence episode is earlier than "
              "Q-learning's (a run that never converges later than any)", "both", "world"),
    Predicate("aql_faster_by_paper_margin", "the accelerated median convergence episode is earlier than "
              "Q-learning's by at least the given share of the paper's margin (287 - 81 = 206 episodes)",
              "both", "world", ("joint",)),
    Predicate("ql_numerous_trials", "Q-learning's median convergence episode is at least the given number of "
              "episodes (a run that never converges later than any)", "ql", "world", ("given_ql", "joint")),
    Predicate("both_optimal", "at least the given share of each algorithm's runs end on a shortest path "
              "(final greedy length = the map's fewest actions)", "both", "world"),
    Predicate("ql_convergence_287", "one Q-learning run converges within the tolerance of episode 287",
              "ql", "run", ("given_ql", "joint")),
    Predicate("ql_final_35", "one Q-learning run ends with a greedy path of 35 actions", "ql", "run",
              ("given_ql", "joint")),
    Predicate("ql_always_fell_early", "one Q-learning run reaches no goal in its early stage (episodes 1..E)",
              "ql", "run", ("given_ql", "joint")),
    Predicate("ql_never_visited_early", "one Q-learning run updates none of the four pairs in its early stage",
              "ql", "run", ("given_ql", "joint")),
    Predicate("aql_convergence_81", "one accelerated run converges within the tolerance of episode 81",
              "both", "run", ("joint",)),
    Predicate("aql_final_33", "one accelerated run ends with a greedy path of 33 actions, the shortest",
              "both", "run", ("joint",)),
)}


# --- per-run values and per-world medians ---------------------------------------------------

def cell_medians(code: np.ndarray, values: np.ndarray, n_cells: int, weights=None) -> np.ndarray:
    """Per cell, the weighted median of ``values`` over its runs: the smallest value whose
    cumulative weight reaches half the cell's total (the lower median with equal weights, as
    :func:`aql.analysis.inference.weighted_median`); NaN where a cell has no weight."""
    code = np.asarray(code, dtype=int)
    values = np.asarray(values, dtype=float)
    w = np.ones(len(code)) if weights is None else np.asarray(weights, dtype=float)
    out = np.full(n_cells, np.nan)
    if len(code) == 0:
        return out
    order = np.lexsort((values, code))
    code_s, values_s, cum = code[order], values[order], np.cumsum(w[order])
    total = np.bincount(code_s, weights=w[order], minlength=n_cells)
    ends = np.cumsum(total)  # the cumulative weight at each cell's last run
    start = ends - total
    live = total > 0
    idx = np.searchsorted(cum, start[live] + 0.5 * total[live], side="left")
    idx = np.minimum(idx, len(cum) - 1)
    found = values_s[idx]
    # floating sums could land the index in a neighbouring cell: the cell's own runs only
    ok = code_s[idx] == np.flatnonzero(live)
    out[np.flatnonzero(live)[ok]] = found[ok]
    return out


@dataclass
class RunValues:
    """Per run (in the order :func:`aql.analysis.inference.evidence` codes them), what the
    predicates read: convergence episode (``episodes + 1`` = never), final length and the map's
    fewest actions, and the observations of one run."""

    ql_conv: np.ndarray
    aql_conv: np.ndarray
    ql_optimal: np.ndarray
    aql_optimal: np.ndarray
    ql_events: dict
    aql_events: dict


def run_values(ql_runs: pd.DataFrame, aql_runs: pd.DataFrame, obs: Observations) -> RunValues:
    """:class:`RunValues` of the inference's two stages under observation set ``obs``."""
    ql_runs = ql_runs[ql_runs["algorithm"] == "ql"].reset_index(drop=True)
    aql_runs = aql_runs[aql_runs["algorithm"] == "aql"].reset_index(drop=True)

    def optimal(runs):
        return ((runs["final_greedy_end"] == "goal").to_numpy()
                & (runs["final_greedy_steps"].to_numpy(dtype=float) == runs["optimum"].to_numpy(dtype=float)))

    # one run's observations, each read on its own (the default set's reading of each)
    plain = replace(obs, early_failures=True, never_visited="early")
    ql_match = inference.observation_matches(ql_runs, plain, "ql")
    aql_match = inference.observation_matches(aql_runs, plain, "aql")
    return RunValues(
        ql_conv=inference.convergence_episode(ql_runs, obs.convergence_rule),
        aql_conv=inference.convergence_episode(aql_runs, obs.convergence_rule),
        ql_optimal=optimal(ql_runs), aql_optimal=optimal(aql_runs),
        ql_events={"ql_convergence_287": ql_match["convergence"].to_numpy(),
                   "ql_final_35": ql_match["final"].to_numpy(),
                   "ql_always_fell_early": ql_match["early_failures"].to_numpy(),
                   "ql_never_visited_early": ql_match["never_visited"].to_numpy()},
        aql_events={"aql_convergence_81": aql_match["convergence"].to_numpy(),
                    "aql_final_33": (aql_match["final"].to_numpy() & optimal(aql_runs))})


# --- the shares ------------------------------------------------------------------------------

@dataclass(frozen=True)
class Thresholds:
    """The numbers a predicate compares with (the ledger's RULES): the share of the paper's margin,
    the episodes that count as numerous trials, the share of runs on a shortest path."""

    margin_share: float = 0.5
    numerous: float = 50.0
    optimum_share: float = 0.5
    paper_margin: float = Observations().ql_convergence - Observations().aql_convergence  # 287 - 81

    @classmethod
    def of_ledger(cls) -> "Thresholds":
        """The thresholds the claims ledger's RULES set (``paper_margin_share``, ``numerous``,
        ``optimum_share``)."""
        from .ledger import rule

        return cls(margin_share=float(rule("paper_margin_share")), numerous=float(rule("numerous")),
                   optimum_share=float(rule("optimum_share")))


def world_predicates(ev: Evidence, values: RunValues, thresholds: Thresholds,
                     ql_weight=None, aql_weight=None) -> tuple[dict, dict]:
    """Per predicate, its value in each world: ``(per Q-learning cell, per stage-two cell)``, the
    first for predicates of Q-learning alone, the second for those of both algorithms. A world
    predicate is 0 or 1 (NaN where a world has no run weight); a run predicate is the (weighted)
    share of the world's runs for which it holds."""
    n_ql, n_aql = len(ev.ql_cells), len(ev.aql_cells)
    ql_med = cell_medians(ev.ql_code, values.ql_conv, n_ql, ql_weight)
    aql_med = cell_medians(ev.aql_code, values.aql_conv, n_aql, aql_weight)
    ql_cell = ev.aql_cells["ql_cell"].to_numpy()
    q = ql_med[ql_cell]

    def indicator(condition, *defined):
        ok = np.logical_and.reduce([~np.isnan(x) for x in defined])
        return np.where(ok, condition.astype(float), np.nan)

    with np.errstate(invalid="ignore"):
        ql_optimal_share = inference.cell_means(ev.ql_code, values.ql_optimal.astype(float), n_ql, ql_weight)
        aql_optimal_share = inference.cell_means(ev.aql_code, values.aql_optimal.astype(float), n_aql, aql_weight)
        per_ql = {"ql_numerous_trials": indicator(ql_med >= thresholds.numerous, ql_med)}
        per_aql = {
            "aql_faster": indicator(aql_med < q, aql_med, q),
            "aql_faster_by_paper_margin": indicator(q - aql_med >= thresholds.margin_share * thresholds.paper_margin,
                                                    aql_med, q),
            "both_optimal": indicator((ql_optimal_share[ql_cell] >= thresholds.optimum_share)
                                      & (aql_optimal_share >= thresholds.optimum_share), aql_med, q),
        }
    for name, v in values.ql_events.items():
        per_ql[name] = inference.cell_means(ev.ql_code, v.astype(float), n_ql, ql_weight)
    for name, v in values.aql_events.items():
        per_aql[name] = inference.cell_means(ev.aql_code, v.astype(float), n_aql, aql_weight)
    return per_ql, per_aql


def world_weights(ev: Evidence, est: inference.Estimates, kernel: str = "rejection") -> dict:
    """The weights of each weighting, per Q-learning cell (``ql``) and per stage-two cell
    (``aql``), each summing to 1 over the worlds it covers (all 0 if none has weight)."""
    ql_cell = ev.aql_cells["ql_cell"].to_numpy()
    per_cell = np.bincount(ql_cell, minlength=len(ev.ql_cells))[ql_cell]
    post = inference.posterior_given_ql(ev, est, kernel)
    joint = inference.joint_posterior(ev, est, kernel)

    def normalised(w):
        total = w.sum()
        return w / total if total > 0 else np.zeros_like(w)

    return {
        "prior": {"ql": normalised(est.prior_ql.copy()),
                  "aql": normalised(np.divide(est.prior_ql[ql_cell], per_cell))},
        "given_ql": {"ql": post, "aql": normalised(np.divide(post[ql_cell], per_cell))},
        "joint": {"ql": np.bincount(ql_cell, weights=joint, minlength=len(ev.ql_cells)), "aql": joint},
    }


def weighted_share(value: np.ndarray, weight: np.ndarray) -> float:
    """``sum(w v) / sum(w)`` over the worlds where ``value`` is defined; NaN without weight."""
    ok = ~np.isnan(value) & (weight > 0)
    total = weight[ok].sum()
    return float((weight[ok] * value[ok]).sum() / total) if total > 0 else float("nan")


def holds(ev: Evidence, values: RunValues, thresholds: Thresholds, est: inference.Estimates | None = None,
          ql_weight=None, aql_weight=None, kernel: str = "rejection") -> dict:
    """``{(predicate, weighting): share}``: the share of each weighting's mass on worlds where the
    predicate holds (a run predicate: the chance that one run in a world drawn from it does)."""
    est = est or inference.estimates(ev)
    per_ql, per_aql = world_predicates(ev, values, thresholds, ql_weight, aql_weight)
    weights = world_weights(ev, est, kernel)
    out = {}
    for name, p in PREDICATES.items():
        value, side = (per_ql[name], "ql") if p.algorithms == "ql" else (per_aql[name], "aql")
        for weighting in WEIGHTINGS:
            out[(name, weighting)] = weighted_share(value, weights[weighting][side])
    return out


def holds_table(ev: Evidence, values: RunValues, thresholds: Thresholds, replicates: int = 200,
                seed: int = 2008, kernel: str = "rejection") -> pd.DataFrame:
    """One row per predicate: its share under each weighting with a 90% bootstrap interval
    (``p_holds_<weighting>``, ``_low``, ``_high``), which weightings condition on it, which worlds
    its prior covers, and how many worlds (and maps) each weighting puts mass on."""
    if not len(ev.aql_cells):
        raise InferenceError("the inference's stage two has no cell: nothing to weigh a claim of both algorithms over")
    keys = [(n, w) for n in PREDICATES for w in WEIGHTINGS]
    point = holds(ev, values, thresholds, kernel=kernel)
    samples = []
    for map_weight, ql_weight, aql_weight in inference.resample_weights(ev, replicates, seed):
        est = inference.estimates(ev, map_weight, ql_weight, aql_weight)
        h = holds(ev, values, thresholds, est, ql_weight, aql_weight, kernel)
        samples.append([h[k] for k in keys])
    low, high = inference.interval(np.asarray(samples, dtype=float))
    base = inference.estimates(ev)
    weights = world_weights(ev, base, kernel)
    rows = []
    for name, p in PREDICATES.items():
        side = "ql" if p.algorithms == "ql" else "aql"
        cells = ev.ql_cells if side == "ql" else ev.aql_cells
        row = {"predicate": name, "what": p.what, "algorithms": p.algorithms, "level": p.level,
               "prior_scope": ("every world of stage one" if side == "ql"
                               else "stage two's worlds (those Q-learning's numbers allow under some observation set)"),
               "conditioned_on": ", ".join(p.observed)}
        for weighting in WEIGHTINGS:
            j = keys.index((name, weighting))
            live = weights[weighting][side] > 0
            row[f"p_holds_{weighting}"] = point[(name, weighting)]
            row[f"p_holds_{weighting}_low"] = low[j]
            row[f"p_holds_{weighting}_high"] = high[j]
            row[f"worlds_{weighting}"] = int(live.sum())
            row[f"maps_{weighting}"] = int(cells.loc[live, "map"].nunique())
        rows.append(row)
    return pd.DataFrame(rows)
