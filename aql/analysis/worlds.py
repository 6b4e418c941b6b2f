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
the tolerance of 287"): the chance that one more run, in a world drawn from
the weighting, shows it. Where the weighting's likelihood comes from the same
runs as the predicate, the product of the two shares would favour the worlds
where one run shows both, so distinct pairs of runs estimate it
(:func:`pair_products`). Where a predicate is one of the observations the
posterior conditions on, its ``given_ql`` (or ``joint``) share is high *by
construction* (``conditioned_on`` names the weightings): it says how typical
the paper's run is of the worlds that allow it, not whether the claim holds.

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


def pair_products(code: np.ndarray, m: np.ndarray, f: np.ndarray, n_cells: int, weights=None) -> np.ndarray:
    """Per cell, the share of ordered pairs of draws from two *different* runs whose first has
    ``m`` and second has ``f``: ``(M F - S) / (W**2 - Q)``, with ``M``, ``F`` and ``W`` the
    weighted counts of runs with ``m``, with ``f`` and of all runs, ``S`` the sum of ``w**2`` over
    runs with both and ``Q`` over all (a run of weight w is w draws, as in a bootstrap resample).
    With every weight 1 it is the U-statistic ``(M F - S) / (n (n - 1))``, an unbiased estimate
    of P(m) P(f); the product of the two shares of the same runs would be biased towards the
    cells where one run shows both. With runs from fewer than two different runs: that product."""
    w = np.ones(len(code)) if weights is None else np.asarray(weights, dtype=float)
    m, f = np.asarray(m, dtype=float), np.asarray(f, dtype=float)
    W = np.bincount(code, weights=w, minlength=n_cells)
    M = np.bincount(code, weights=w * m, minlength=n_cells)
    F = np.bincount(code, weights=w * f, minlength=n_cells)
    S = np.bincount(code, weights=w * w * m * f, minlength=n_cells)
    pairs = W * W - np.bincount(code, weights=w * w, minlength=n_cells)
    plug_in = np.divide(M * F, W * W, out=np.zeros(n_cells), where=W > 0)
    return np.divide(M * F - S, pairs, out=plug_in, where=pairs > 0)


def weighted_share(value: np.ndarray, weight: np.ndarray) -> float:
    """``sum(w v) / sum(w)`` over the worlds where ``value`` is defined; NaN without weight."""
    ok = ~np.isnan(value) & (weight > 0)
    total = weight[ok].sum()
    return float((weight[ok] * value[ok]).sum() / total) if total > 0 else float("nan")


def _ratio(numerator: float, denominator: float) -> float:
    return float(numerator / denominator) if denominator > 0 else float("nan")


def holds(ev: Evidence, values: RunValues, thresholds: Thresholds, est: inference.Estimates | None = None,
          ql_weight=None, aql_weight=None) -> dict:
    """``{(predicate, weighting): share}`` (the rejection kernel).

    - A predicate of the world (0 or 1 per world) is weighed by each weighting's mass: the prior
      (families equally, maps uniformly; over stage two's worlds for one of both algorithms), prior
      x Q-learning's likelihood, prior x both likelihoods.
    - A predicate of one run is the chance that one *more* run, in a world drawn from the
      weighting, shows it. Under the prior that is the mass-weighted share of runs. Where the
      weighting's likelihood is computed from the same runs as the predicate (Q-learning's runs
      given Q-learning's numbers, the accelerated runs given both), the product of likelihood and
      share, and the mass it is divided by, are :func:`pair_products` over different runs.
    """
    est = est or inference.estimates(ev)
    per_ql, per_aql = world_predicates(ev, values, thresholds, ql_weight, aql_weight)
    n_ql, n_aql = len(ev.ql_cells), len(ev.aql_cells)
    ql_cell = ev.aql_cells["ql_cell"].to_numpy()
    per_cell = np.bincount(ql_cell, minlength=n_ql)[ql_cell]
    prior_ql = est.prior_ql
    prior_aql = prior_ql[ql_cell] / per_cell  # a Q-learning world's mass, split over its accelerated readings
    l_ql, l_aql = est.l_ql, est.aql["l_aql"]
    mass = {  # per weighting, per side: the mass of each world
        "prior": {"ql": prior_ql, "aql": prior_aql},
        "given_ql": {"ql": prior_ql * l_ql, "aql": prior_aql * l_ql[ql_cell]},
        "joint": {"ql": np.bincount(ql_cell, weights=prior_aql * l_ql[ql_cell] * l_aql, minlength=n_ql),
                  "aql": prior_aql * l_ql[ql_cell] * l_aql},
    }
    out = {}
    for name, p in PREDICATES.items():
        side = "ql" if p.algorithms == "ql" else "aql"
        value = per_ql[name] if side == "ql" else per_aql[name]
        for weighting in WEIGHTINGS:
            out[(name, weighting)] = weighted_share(value, mass[weighting][side])
        if p.level != "run":
            continue
        # where the likelihood and the predicate read the same runs: pairs of different runs for
        # both the numerator (likelihood, then predicate) and the mass (likelihood, then any run)
        if side == "ql":  # given Q-learning's numbers, and given both: Q-learning's runs
            code, match, weight = ev.ql_code, ev.ql_match, ql_weight
            pairs = pair_products(code, match, values.ql_events[name], n_ql, weight)
            total = pair_products(code, match, np.ones(len(code)), n_ql, weight)
            out[(name, "given_ql")] = _ratio((prior_ql * pairs).sum(), (prior_ql * total).sum())
            a = prior_aql * l_aql
            out[(name, "joint")] = _ratio((a * pairs[ql_cell]).sum(), (a * total[ql_cell]).sum())
        else:  # given both: the accelerated runs
            code, match, weight = ev.aql_code, ev.aql_events["l_aql"], aql_weight
            pairs = pair_products(code, match, values.aql_events[name], n_aql, weight)
            total = pair_products(code, match, np.ones(len(code)), n_aql, weight)
            b = prior_aql * l_ql[ql_cell]
            out[(name, "joint")] = _ratio((b * pairs).sum(), (b * total).sum())
    return out


def world_weights(ev: Evidence, est: inference.Estimates) -> dict:
    """Each weighting's mass per Q-learning cell (``ql``) and per stage-two cell (``aql``), for
    counting the worlds it covers."""
    ql_cell = ev.aql_cells["ql_cell"].to_numpy()
    per_cell = np.bincount(ql_cell, minlength=len(ev.ql_cells))[ql_cell]
    prior_aql = est.prior_ql[ql_cell] / per_cell
    joint = prior_aql * est.l_ql[ql_cell] * est.aql["l_aql"]
    return {"prior": {"ql": est.prior_ql, "aql": prior_aql},
            "given_ql": {"ql": est.prior_ql * est.l_ql, "aql": prior_aql * est.l_ql[ql_cell]},
            "joint": {"ql": np.bincount(ql_cell, weights=joint, minlength=len(ev.ql_cells)), "aql": joint}}


def holds_table(ev: Evidence, values: RunValues, thresholds: Thresholds, replicates: int = 200,
                seed: int = 2008) -> pd.DataFrame:
    """One row per predicate: its share under each weighting with a 90% bootstrap interval
    (``p_holds_<weighting>``, ``_low``, ``_high``), which weightings condition on it, which worlds
    its prior covers, and how many worlds (and maps) each weighting puts mass on."""
    if not len(ev.aql_cells):
        raise InferenceError("the inference's stage two has no cell: nothing to weigh a claim of both algorithms over")
    keys = [(n, w) for n in PREDICATES for w in WEIGHTINGS]
    point = holds(ev, values, thresholds)
    samples = []
    for map_weight, ql_weight, aql_weight in inference.resample_weights(ev, replicates, seed):
        est = inference.estimates(ev, map_weight, ql_weight, aql_weight)
        h = holds(ev, values, thresholds, est, ql_weight, aql_weight)
        samples.append([h[k] for k in keys])
    low, high = inference.interval(np.asarray(samples, dtype=float))
    base = inference.estimates(ev)
    weights = world_weights(ev, base)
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
