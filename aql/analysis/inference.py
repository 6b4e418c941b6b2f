"""Which worlds could have produced the paper's numbers: approximate Bayesian computation.

The paper ran one run of each algorithm on one map under one reading of its
text. Treat what it reports (Section IV-B) as observations, each a named
reading of a sentence with its alternatives (:class:`Observations`,
:data:`OBSERVATION_SETS`, METHOD.md "Inference"). A *world* is a map the text
allows (the generator's prior, :mod:`aql.world.mapgen`) and a reading of every
open question that can change a run.

- **Likelihood** of a cell (a map and a reading) for one algorithm: the share
  of its runs that match every observation of that algorithm within its
  tolerance (the *rejection* kernel, :func:`observation_matches`), or the mean
  of a Gaussian kernel in distance / tolerance (the *smooth* kernel,
  :func:`smooth_kernel`), which is never exactly 0 and so ranks cells even
  where no run matches.
- **Prior** (:func:`prior_of_maps`): the generator's families equally, the maps
  of a family uniformly, the readings uniformly.
- **Posterior given Q-learning's numbers** over (map, Q-learning reading):
  prior x Q-learning likelihood. Q-learning's runs depend only on the map and
  the readings #3 and #9 (:data:`QL_KEYS`); the accelerated algorithm's readings
  are then uniform.
- **Predictive** (:func:`predictive_by_reading`, :func:`predictive`): one
  accelerated run's outcome under that posterior, per reading of the
  accelerated algorithm and over all of them: does the paper's 81 / 33 fall
  where Q-learning's numbers lead one to expect?
- **Joint posterior** (:func:`joint_marginals`): prior x both likelihoods,
  by reading, by family and by map features.
- **Intervals** (:func:`bootstrap`): a Poisson bootstrap over maps and over
  runs within cells; where an estimate is 0, an upper bound from the
  effective number of runs (:func:`zero_upper_bound`).

Every number the notebook prints comes from one of these functions, each
checked by hand on small tables in tests/test_inference.py.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path

import numpy as np
import pandas as pd

from .. import paper
from ..config import PAPER_TRACKED_PAIRS, Config


class InferenceError(ValueError):
    """An observation set, table or design the inference cannot use; the message names it."""


# --- the observations ------------------------------------------------------------------------

NEVER_VISITED = ("unused", "early", "literal")
REWARD = ("unused", "sum_q_normal")
RULES = ("stable", "first_goal")


@dataclass(frozen=True)
class Observations:
    """What the paper reports (Section IV-B), each read one way, and how close a run must come.

    ``never_visited``: "Conventional Q-learning never visited several states such as Q(394,1),
    Q(394,2), Q(191,4), Q(67,1), etc, and updated the corresponding state-action value. In other
    words, Q-learning always fell into one of fail states in the early stage":
    ``"unused"``; ``"early"``, none of the four pairs updated in the first ``early_stage``
    episodes (the next sentence's "early stage", and Fig. 5 plots these values converging);
    ``"literal"``, never updated in all 500 episodes.
    ``early_failures``: "always fell into one of fail states in the early stage": no training
    episode among the first ``early_stage`` reaches a goal.
    ``reward``: "Total received reward for Q-learning was 975.7": ``"unused"`` while its
    definition is a guess (METHOD.md #13), or ``"sum_q_normal"``, #13's guess (the sum of QN
    along the final greedy path) within ``reward_tolerance``.
    """

    convergence_rule: str = "stable"  # METHOD.md #12: which episode "reached the goal after" means
    convergence_tolerance: float = 30.0  # episodes either side of 287 and 81
    final_tolerance: int = 0  # actions either side of 35 and 33: the paper's lengths are counts
    early_failures: bool = False
    never_visited: str = "unused"
    never_visited_min: int = 4  # of the four pairs, how many must be untouched
    early_stage: int = 20  # E: the "early stage" is training episodes 1..E
    reward: str = "unused"
    reward_tolerance: float = 2.5  # the paper's 971.3 lies 2.2 above the 33-action ceiling 969.1
    ql_convergence: float = float(paper.QL_CONVERGENCE_EPISODE)
    ql_final: int = paper.QL_FINAL_STEPS
    ql_reward: float = paper.QL_TOTAL_REWARD
    aql_convergence: float = float(paper.AQL_CONVERGENCE_EPISODE)
    aql_final: int = paper.AQL_FINAL_STEPS
    aql_reward: float = paper.AQL_TOTAL_REWARD

    def __post_init__(self):
        if self.convergence_rule not in RULES:
            raise InferenceError(f"convergence_rule must be one of {', '.join(RULES)}, "
                                 f"got {self.convergence_rule!r}")
        if self.never_visited not in NEVER_VISITED:
            raise InferenceError(f"never_visited must be one of {', '.join(NEVER_VISITED)}, "
                                 f"got {self.never_visited!r}")
        if self.reward not in REWARD:
            raise InferenceError(f"reward must be one of {', '.join(REWARD)}, got {self.reward!r}")
        for name in ("convergence_tolerance", "final_tolerance", "reward_tolerance", "early_stage"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not value >= 0:
                raise InferenceError(f"{name} must be a number >= 0, got {value!r}")
        if not (isinstance(self.never_visited_min, int) and 0 <= self.never_visited_min <= 4):
            raise InferenceError(f"never_visited_min must be an integer in 0..4, got {self.never_visited_min!r}")

    def as_dict(self) -> dict:
        return asdict(self)

    def describe(self) -> str:
        """The set in words: what it asks of each algorithm."""
        parts = [f"convergence ({self.convergence_rule}) within {self.convergence_tolerance:g} episodes "
                 f"of {self.ql_convergence:g} / {self.aql_convergence:g}",
                 f"final length {self.ql_final} / {self.aql_final}"
                 + (f" within {self.final_tolerance}" if self.final_tolerance else " exactly")]
        if self.early_failures:
            parts.append(f"Q-learning reaches no goal in its first {self.early_stage} episodes")
        if self.never_visited == "early":
            parts.append(f"Q-learning updates {self.never_visited_min} of the four pairs in none of "
                         f"its first {self.early_stage} episodes")
        elif self.never_visited == "literal":
            parts.append(f"Q-learning never updates {self.never_visited_min} of the four pairs")
        if self.reward == "sum_q_normal":
            parts.append(f"sum of QN along the final path within {self.reward_tolerance:g} of "
                         f"{self.ql_reward:g} / {self.aql_reward:g} (#13)")
        return "; ".join(parts)


CONVERGENCE_AND_LENGTH = Observations()
THE_TEXT = Observations(early_failures=True, never_visited="early")

#: The observation sets the notebook reports, by name. The default is "the text": what the text
#: supports without a guess. The loosest (the union of their supports) decides stage two's maps.
OBSERVATION_SETS = {
    "convergence and length": CONVERGENCE_AND_LENGTH,
    "the text": THE_TEXT,
    "the text, never visited read literally": replace(THE_TEXT, never_visited="literal"),
    "the text, with #13's reward": replace(THE_TEXT, reward="sum_q_normal"),
    "convergence and length, within 15 episodes": replace(CONVERGENCE_AND_LENGTH, convergence_tolerance=15.0),
    "convergence and length, #12 first goal": replace(CONVERGENCE_AND_LENGTH, convergence_rule="first_goal"),
}
DEFAULT_SET = "the text"

QL_KEYS = ("map", "fail_ends_episode", "max_steps_is_failure")  # all a Q-learning run depends on here
AQL_FACTORS = ("q_normal_on_fail", "greedy_values", "q_fail_tau", "reblame", "p_fail_decay", "blamed_pairs")
READING_COLUMNS = ("fail_ends_episode", "max_steps_is_failure") + AQL_FACTORS
DEFAULT_LEVELS = {name: getattr(Config(), name) for name in READING_COLUMNS}  # METHOD.md's defaults


def _target(obs: Observations, algorithm: str) -> tuple[float, int, float]:
    if algorithm == "ql":
        return obs.ql_convergence, obs.ql_final, obs.ql_reward
    if algorithm == "aql":
        return obs.aql_convergence, obs.aql_final, obs.aql_reward
    raise InferenceError(f"algorithm must be 'ql' or 'aql', got {algorithm!r}")


def convergence_episode(runs: pd.DataFrame, rule: str) -> np.ndarray:
    """Each run's convergence episode by ``rule``; ``episodes + 1`` (later than any) if never."""
    column = f"convergence_{rule}"
    return runs[column].astype(float).fillna(runs["episodes"].astype(float) + 1).to_numpy(dtype=float)


def observation_matches(runs: pd.DataFrame, obs: Observations, algorithm: str) -> pd.DataFrame:
    """Per run (rows of one algorithm), whether it matches each observation used by ``obs``:
    ``convergence``, ``final`` and, where used, ``reward``; for Q-learning ``early_failures`` and
    ``never_visited`` where used. A run that never converges matches no convergence episode."""
    convergence, final, reward = _target(obs, algorithm)
    reached = (runs["final_greedy_end"] == "goal").to_numpy()
    conv = convergence_episode(runs, obs.convergence_rule)
    converged = conv <= runs["episodes"].to_numpy(dtype=float)
    columns = {
        "convergence": converged & (np.abs(conv - convergence) <= obs.convergence_tolerance),
        "final": reached & (np.abs(runs["final_greedy_steps"].to_numpy(dtype=float) - final)
                            <= obs.final_tolerance),
    }
    if obs.reward == "sum_q_normal":
        columns["reward"] = reached & (np.abs(runs["final_sum_q_normal"].to_numpy(dtype=float) - reward)
                                       <= obs.reward_tolerance)
    if algorithm == "ql":
        if obs.early_failures:
            first_goal = runs["first_goal_episode"].astype(float).fillna(np.inf).to_numpy()
            columns["early_failures"] = first_goal > obs.early_stage
        if obs.never_visited != "unused":
            untouched = np.zeros(len(runs), dtype=int)
            for s, a in PAPER_TRACKED_PAIRS:
                if obs.never_visited == "literal":
                    untouched += (runs[f"updates_{s}_{a}"].to_numpy() == 0)
                else:
                    first = runs[f"first_update_{s}_{a}"].astype(float).fillna(np.inf).to_numpy()
                    untouched += first > obs.early_stage
            columns["never_visited"] = untouched >= obs.never_visited_min
    return pd.DataFrame(columns, index=runs.index)


def smooth_kernel(runs: pd.DataFrame, obs: Observations, algorithm: str) -> np.ndarray:
    """Per run, ``exp(-d**2 / 2)`` with ``d`` the distance to the paper's numbers in units of
    their tolerances: ``(episode - target) / tolerance`` (never = ``episodes + 1``), ``(length -
    target) / max(tolerance, 1)`` (a final run reaching no goal counts as the greedy cap) and,
    where used, ``(reward - target) / tolerance``. Observations that are yes-or-no (early
    failures, never visited) multiply the kernel by 0 or 1, as in the rejection kernel."""
    convergence, final, reward = _target(obs, algorithm)
    conv = convergence_episode(runs, obs.convergence_rule)
    length = np.where(runs["final_greedy_end"] == "goal", runs["final_greedy_steps"].to_numpy(dtype=float),
                      runs["greedy_cap"].to_numpy(dtype=float) if "greedy_cap" in runs else 1000.0)
    d2 = ((conv - convergence) / max(obs.convergence_tolerance, 1.0)) ** 2
    d2 = d2 + ((length - final) / max(obs.final_tolerance, 1)) ** 2
    if obs.reward == "sum_q_normal":
        r = runs["final_sum_q_normal"].astype(float).fillna(0.0).to_numpy()
        d2 = d2 + ((r - reward) / max(obs.reward_tolerance, 1e-9)) ** 2
    kernel = np.exp(-d2 / 2)
    matches = observation_matches(runs, obs, algorithm)
    for column in ("early_failures", "never_visited"):
        if column in matches:
            kernel = kernel * matches[column].to_numpy()
    return kernel


# --- the evidence: runs coded by cell, once ---------------------------------------------------

@dataclass
class Evidence:
    """Both stages' runs, coded by cell, with each run's matches under one observation set.

    ``ql_cells``: one row per (map, #3, #9) of stage one, with ``family`` and ``map_index``.
    ``aql_cells``: one row per (map, reading) of stage two, with ``ql_cell`` (its Q-learning
    cell) and ``reading_index`` (its reading among ``readings``). The prior's readings are the
    Q-learning readings of stage one crossed with the accelerated readings of stage two.
    """

    obs: Observations
    maps: pd.DataFrame  # map, family: every map of the prior
    ql_cells: pd.DataFrame
    aql_cells: pd.DataFrame
    readings: pd.DataFrame  # one row per reading (READING_COLUMNS present in stage two)
    ql_code: np.ndarray  # per Q-learning run, its cell
    ql_match: np.ndarray  # per Q-learning run, all its observations matched
    ql_kernel: np.ndarray
    aql_code: np.ndarray
    aql_events: dict  # name -> per accelerated run, bool or float
    aql_conv: np.ndarray  # per accelerated run, its convergence episode (never = episodes + 1)
    episodes: int
    n_ql_readings: int
    factors: tuple = field(default=())  # the accelerated factors stage two crosses

    @property
    def n_maps(self) -> int:
        return len(self.maps)


AQL_EVENTS = ("l_aql", "kernel_aql", "convergence_matches", "at_most_observed", "final_matches",
              "converges")


def _codes(table: pd.DataFrame, keys: list) -> tuple[np.ndarray, pd.DataFrame]:
    """Integer codes of the rows of ``table`` by ``keys`` (first-seen order) and the unique keys."""
    unique = table[keys].drop_duplicates().reset_index(drop=True)
    unique["_code"] = np.arange(len(unique))
    coded = table[keys].merge(unique, on=keys, how="left", validate="many_to_one")
    return coded["_code"].to_numpy(), unique.drop(columns="_code")


def evidence(ql_runs: pd.DataFrame, aql_runs: pd.DataFrame, obs: Observations,
             maps: pd.DataFrame | None = None) -> Evidence:
    """Code both stages' runs by cell under ``obs``. ``maps`` (map, family) is the prior's map
    list; by default every map of stage one. Every stage-two cell must have its Q-learning cell
    in stage one, and every reading of stage two must be run on every (map, #3, #9) it covers."""
    ql_runs = ql_runs[ql_runs["algorithm"] == "ql"].reset_index(drop=True)
    aql_runs = aql_runs[aql_runs["algorithm"] == "aql"].reset_index(drop=True)
    if maps is None:
        maps = ql_runs[["map", "family"]].drop_duplicates().reset_index(drop=True)
    maps = maps.reset_index(drop=True)
    if maps["map"].duplicated().any():
        raise InferenceError("the prior's map list names a map twice")
    ql_code, ql_cells = _codes(ql_runs, list(QL_KEYS))
    ql_cells = ql_cells.merge(maps.assign(map_index=np.arange(len(maps))), on="map", how="left",
                              validate="many_to_one")
    if ql_cells["map_index"].isna().any():
        raise InferenceError(f"stage one has a map outside the prior: {ql_cells.loc[ql_cells['map_index'].isna(), 'map'].iloc[0]}")
    missing = set(maps["map"]) - set(ql_cells["map"])
    if missing:
        raise InferenceError(f"the prior's map {sorted(missing)[0]} has no Q-learning run")
    per_map = ql_cells.groupby("map").size()
    if per_map.nunique() != 1:
        raise InferenceError("stage one must run every map under the same Q-learning readings")
    factors = tuple(f for f in AQL_FACTORS if f in aql_runs.columns and aql_runs[f].nunique() > 1) \
        if len(aql_runs) else ()
    columns = [c for c in READING_COLUMNS if c in aql_runs.columns]
    aql_code, aql_cells = _codes(aql_runs, ["map"] + columns) if len(aql_runs) else (
        np.zeros(0, dtype=int), pd.DataFrame(columns=["map"] + columns))
    aql_cells = aql_cells.merge(ql_cells[list(QL_KEYS)].assign(ql_cell=np.arange(len(ql_cells))),
                                on=list(QL_KEYS), how="left", validate="many_to_one")
    if aql_cells["ql_cell"].isna().any():
        bad = aql_cells[aql_cells["ql_cell"].isna()].iloc[0]
        raise InferenceError(f"stage two's cell on {bad['map']} has no Q-learning cell in stage one")
    aql_cells["ql_cell"] = aql_cells["ql_cell"].astype(int)
    readings = aql_cells[columns].drop_duplicates().reset_index(drop=True)
    readings_aql = [c for c in columns if c not in QL_KEYS]
    aql_cells["reading_index"] = aql_cells[columns].merge(
        readings.assign(_r=np.arange(len(readings))), on=columns, how="left")["_r"].to_numpy()
    # within each Q-learning cell stage two covers, the same accelerated readings
    covered = aql_cells.groupby("ql_cell").size()
    n_aql = readings[readings_aql].drop_duplicates().shape[0] if readings_aql else 1
    if len(covered) and (covered != n_aql).any():
        bad = ql_cells.iloc[int(covered[covered != n_aql].index[0])]
        raise InferenceError(f"stage two runs {int(covered[covered != n_aql].iloc[0])} of its {n_aql} "
                             f"accelerated readings on {bad['map']} (#3 {bad['fail_ends_episode']}, "
                             f"#9 {bad['max_steps_is_failure']})")
    matches = observation_matches(aql_runs, obs, "aql") if len(aql_runs) else pd.DataFrame()
    conv = convergence_episode(aql_runs, obs.convergence_rule) if len(aql_runs) else np.zeros(0)
    episodes = int(ql_runs["episodes"].iloc[0])
    events = {
        "l_aql": matches.all(axis=1).to_numpy() if len(aql_runs) else np.zeros(0, bool),
        "kernel_aql": smooth_kernel(aql_runs, obs, "aql") if len(aql_runs) else np.zeros(0),
        "convergence_matches": matches["convergence"].to_numpy() if len(aql_runs) else np.zeros(0, bool),
        "at_most_observed": conv <= obs.aql_convergence,
        "final_matches": matches["final"].to_numpy() if len(aql_runs) else np.zeros(0, bool),
        "converges": conv <= episodes,
    }
    return Evidence(
        obs=obs, maps=maps, ql_cells=ql_cells, aql_cells=aql_cells, readings=readings,
        ql_code=ql_code, ql_match=observation_matches(ql_runs, obs, "ql").all(axis=1).to_numpy(),
        ql_kernel=smooth_kernel(ql_runs, obs, "ql"), aql_code=aql_code,
        aql_events={k: np.asarray(v, dtype=float) for k, v in events.items()}, aql_conv=conv,
        episodes=episodes, n_ql_readings=int(per_map.iloc[0]), factors=factors)


# --- estimates, for given map and run weights ------------------------------------------------

def cell_means(code: np.ndarray, values: np.ndarray, n_cells: int, weights=None) -> np.ndarray:
    """Per cell, the (weighted) mean of ``values`` over its runs; 0 where a cell has no weight."""
    w = np.ones(len(code)) if weights is None else np.asarray(weights, dtype=float)
    total = np.bincount(code, weights=w, minlength=n_cells)
    hits = np.bincount(code, weights=w * values, minlength=n_cells)
    return np.divide(hits, total, out=np.zeros(n_cells), where=total > 0)


def prior_of_maps(maps: pd.DataFrame, map_weight=None) -> np.ndarray:
    """Each map's prior mass: families equally, the maps of a family in proportion to
    ``map_weight`` (uniformly by default; a bootstrap passes resampling counts). Sums to 1."""
    w = np.ones(len(maps)) if map_weight is None else np.asarray(map_weight, dtype=float)
    family_total = pd.Series(w).groupby(maps["family"].to_numpy()).transform("sum").to_numpy()
    # families with no map drawn (only in a bootstrap resample) drop out; the rest share the mass
    n_families = pd.Series(family_total > 0).groupby(maps["family"].to_numpy()).any().sum()
    return np.divide(w, family_total * max(n_families, 1), out=np.zeros(len(maps)), where=family_total > 0)


@dataclass
class Estimates:
    """Per cell, the likelihoods and the posterior weights, for one set of map and run weights."""

    l_ql: np.ndarray  # per Q-learning cell (rejection)
    kernel_ql: np.ndarray  # per Q-learning cell (smooth)
    prior_ql: np.ndarray  # per Q-learning cell: prior mass of (map, #3, #9)
    aql: dict  # event -> per stage-two cell, the share of its runs


def estimates(ev: Evidence, map_weight=None, ql_weight=None, aql_weight=None) -> Estimates:
    """:class:`Estimates` from ``ev`` with optional weights per map, Q-learning run, accelerated run."""
    n_ql, n_aql = len(ev.ql_cells), len(ev.aql_cells)
    prior_map = prior_of_maps(ev.maps, map_weight)
    return Estimates(
        l_ql=cell_means(ev.ql_code, ev.ql_match.astype(float), n_ql, ql_weight),
        kernel_ql=cell_means(ev.ql_code, ev.ql_kernel, n_ql, ql_weight),
        prior_ql=prior_map[ev.ql_cells["map_index"].to_numpy()] / ev.n_ql_readings,
        aql={k: cell_means(ev.aql_code, v, n_aql, aql_weight) for k, v in ev.aql_events.items()})


def posterior_given_ql(ev: Evidence, est: Estimates, kernel: str = "rejection") -> np.ndarray:
    """Per Q-learning cell, the posterior mass given Q-learning's numbers (prior x likelihood,
    normalised; all 0 if no cell has any likelihood)."""
    mass = est.prior_ql * (est.l_ql if kernel == "rejection" else est.kernel_ql)
    total = mass.sum()
    return mass / total if total > 0 else np.zeros_like(mass)


def uncovered_mass(ev: Evidence, est: Estimates, kernel: str = "rejection") -> float:
    """The mass given Q-learning's numbers on cells stage two did not run (must be 0 for the
    predictive to be whole)."""
    post = posterior_given_ql(ev, est, kernel)
    covered = np.zeros(len(post), dtype=bool)
    covered[ev.aql_cells["ql_cell"].to_numpy()] = True
    return float(post[~covered].sum())


def predictive(ev: Evidence, est: Estimates, kernel: str = "rejection") -> dict:
    """One accelerated run's outcome under the posterior given Q-learning's numbers, its
    readings uniform: per event of :data:`AQL_EVENTS`, its probability."""
    post = posterior_given_ql(ev, est, kernel)
    ql_cell = ev.aql_cells["ql_cell"].to_numpy()
    per_cell = np.bincount(ql_cell, minlength=len(post))
    weight = np.divide(post[ql_cell], per_cell[ql_cell], out=np.zeros(len(ql_cell)), where=per_cell[ql_cell] > 0)
    covered = weight.sum()
    out = {f"p_{k}": float((weight * v).sum() / covered) if covered > 0 else float("nan")
           for k, v in est.aql.items() if k not in ("l_aql", "kernel_aql")}
    out["mass"] = float(covered)  # 1 when stage two covers every cell with mass (rejection kernel)
    return out


def predictive_by_reading(ev: Evidence, est: Estimates, kernel: str = "rejection") -> pd.DataFrame:
    """Per reading of stage two (#3, #9 and the accelerated readings): the maps weighed by prior x
    Q-learning likelihood under that reading's #3 and #9, and one accelerated run's chance of each
    event there. ``mass`` is the reading's share of the posterior given Q-learning's numbers (its
    Q-learning readings' mass, split evenly over the accelerated readings)."""
    like = est.l_ql if kernel == "rejection" else est.kernel_ql
    ql_cell = ev.aql_cells["ql_cell"].to_numpy()
    u = est.prior_ql[ql_cell] * like[ql_cell]
    r = ev.aql_cells["reading_index"].to_numpy()
    n = len(ev.readings)
    total = np.bincount(r, weights=u, minlength=n)
    out = ev.readings.copy()
    for k, v in est.aql.items():
        if k in ("l_aql", "kernel_aql"):
            continue
        out[f"p_{k}"] = np.divide(np.bincount(r, weights=u * v, minlength=n), total,
                                  out=np.full(n, np.nan), where=total > 0)
    post_total = (est.prior_ql * like).sum()
    # a reading's share of the posterior given Q-learning's numbers: the mass of its #3 and #9
    # (cells stage two did not run included), split evenly over the accelerated readings
    group, n_aql = _reading_groups(ev)
    ql_mass = np.bincount(group["ql"], weights=est.prior_ql * like, minlength=group["n"])
    out["mass"] = ql_mass[group["reading"]] / post_total / n_aql if post_total > 0 else 0.0
    out["n_maps"] = np.bincount(r, weights=(u > 0).astype(float), minlength=n).astype(int)
    return out


def _reading_groups(ev: Evidence) -> tuple[dict, int]:
    """Codes of the (#3, #9) pair of each Q-learning cell and of each reading, and how many
    accelerated readings each pair has (computed once per :class:`Evidence`)."""
    cached = getattr(ev, "_groups", None)
    if cached is None:
        keys = ["fail_ends_episode", "max_steps_is_failure"]
        pairs = pd.concat([ev.ql_cells[keys], ev.readings[keys]]).drop_duplicates().reset_index(drop=True)
        pairs["_g"] = np.arange(len(pairs))
        ql = ev.ql_cells[keys].merge(pairs, on=keys, how="left")["_g"].to_numpy()
        reading = ev.readings[keys].merge(pairs, on=keys, how="left")["_g"].to_numpy()
        n_aql = max(len(ev.readings[[c for c in ev.readings if c not in QL_KEYS]].drop_duplicates()), 1)
        cached = ({"ql": ql, "reading": reading, "n": len(pairs)}, n_aql)
        ev._groups = cached
    return cached


def joint_posterior(ev: Evidence, est: Estimates, kernel: str = "rejection") -> np.ndarray:
    """Per stage-two cell, the posterior mass given both algorithms' numbers (prior x both
    likelihoods, normalised; all 0 if no cell has both)."""
    ql_cell = ev.aql_cells["ql_cell"].to_numpy()
    per_cell = np.bincount(ql_cell, minlength=len(ev.ql_cells))[ql_cell]
    if kernel == "rejection":
        mass = est.prior_ql[ql_cell] / per_cell * est.l_ql[ql_cell] * est.aql["l_aql"]
    else:
        mass = est.prior_ql[ql_cell] / per_cell * est.kernel_ql[ql_cell] * est.aql["kernel_aql"]
    total = mass.sum()
    return mass / total if total > 0 else np.zeros_like(mass)


def mass_by(values, weight: np.ndarray) -> pd.Series:
    """Total ``weight`` by each value of ``values`` (a column of cells), values in sorted order."""
    return pd.Series(np.asarray(weight, dtype=float)).groupby(np.asarray(values)).sum().sort_index()


# --- intervals ---------------------------------------------------------------------------------

def zero_upper_bound(n_effective: float, confidence: float = 0.95) -> float:
    """The one-sided upper bound on a probability estimated as 0 from ``n_effective`` independent
    runs: ``1 - (1 - confidence) ** (1 / n)`` (about 3 / n at 95%); 1 with no run."""
    if not n_effective > 0:
        return 1.0
    return float(1.0 - (1.0 - confidence) ** (1.0 / n_effective))


def effective_runs(ev: Evidence, est: Estimates, kernel: str = "rejection", reading: int | None = None) -> float:
    """Kish's effective number of accelerated runs behind the predictive (of one reading, or of
    all): ``(sum w)**2 / sum w**2`` over runs, each run weighing its cell's posterior share."""
    like = est.l_ql if kernel == "rejection" else est.kernel_ql
    ql_cell = ev.aql_cells["ql_cell"].to_numpy()
    u = est.prior_ql[ql_cell] * like[ql_cell]
    if reading is not None:
        u = np.where(ev.aql_cells["reading_index"].to_numpy() == reading, u, 0.0)
    runs_per_cell = np.bincount(ev.aql_code, minlength=len(u))
    w = np.divide(u, runs_per_cell, out=np.zeros(len(u)), where=runs_per_cell > 0)[ev.aql_code]
    s2 = (w ** 2).sum()
    return float(w.sum() ** 2 / s2) if s2 > 0 else 0.0


def bootstrap(ev: Evidence, statistic, replicates: int = 200, seed: int = 2008) -> np.ndarray:
    """``statistic(ev, est)`` (a 1-d array) over ``replicates`` Poisson-bootstrap resamples of the
    maps and of the runs within each cell (each map and each run weighted by an independent
    Poisson(1) count), from ``numpy.random.default_rng(seed)``: an array replicates x values."""
    return np.vstack([np.asarray(statistic(ev, estimates(ev, *weights)), dtype=float)
                      for weights in resample_weights(ev, replicates, seed)])


def resample_weights(ev: Evidence, replicates: int, seed: int):
    """The resamples of :func:`bootstrap`, one after the other: ``(map_weight, ql_weight,
    aql_weight)``, independent Poisson(1) counts per map, per Q-learning run and per accelerated
    run, from ``numpy.random.default_rng(seed)``."""
    if not (isinstance(replicates, int) and replicates >= 1):
        raise InferenceError(f"replicates must be an integer >= 1, got {replicates!r}")
    rng = np.random.default_rng(seed)
    for _ in range(replicates):
        map_weight = rng.poisson(1.0, ev.n_maps)
        ql_weight = rng.poisson(1.0, len(ev.ql_code))
        aql_weight = rng.poisson(1.0, len(ev.aql_code))
        yield map_weight, ql_weight, aql_weight


def interval(samples: np.ndarray, level: float = 0.90) -> tuple[np.ndarray, np.ndarray]:
    """The central ``level`` percentile interval of bootstrap ``samples`` (replicates x values),
    NaN where a value is NaN in every replicate."""
    import warnings

    low, high = (1 - level) / 2 * 100, (1 + level) / 2 * 100
    with np.errstate(all="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # a value NaN in every replicate stays NaN
        return np.nanpercentile(samples, low, axis=0), np.nanpercentile(samples, high, axis=0)


def weighted_median(values: np.ndarray, weights: np.ndarray) -> float:
    """The smallest value whose cumulative weight reaches half the total (NaN if no weight)."""
    weights = np.asarray(weights, dtype=float)
    if not weights.sum() > 0:
        return float("nan")
    order = np.argsort(values, kind="stable")
    cumulative = np.cumsum(weights[order])
    return float(np.asarray(values)[order][np.searchsorted(cumulative, 0.5 * cumulative[-1])])


def predictive_median(ev: Evidence, est: Estimates, reading: int | None = None, kernel: str = "rejection") -> float:
    """The median of one accelerated run's convergence episode under the posterior given
    Q-learning's numbers (``episodes + 1`` = never), of one reading or of all uniformly."""
    post = posterior_given_ql(ev, est, kernel)
    ql_cell = ev.aql_cells["ql_cell"].to_numpy()
    per_cell = np.bincount(ql_cell, minlength=len(post))[ql_cell]
    u = post[ql_cell] / per_cell
    if reading is not None:
        u = np.where(ev.aql_cells["reading_index"].to_numpy() == reading, u, 0.0)
    runs_per_cell = np.bincount(ev.aql_code, minlength=len(u))
    w = np.divide(u, runs_per_cell, out=np.zeros(len(u)), where=runs_per_cell > 0)[ev.aql_code]
    return weighted_median(ev.aql_conv, w)


# --- the tables the notebook writes -----------------------------------------------------------

def support(ev: Evidence, est: Estimates | None = None) -> dict:
    """How many cells and maps match each algorithm's numbers, and both (rejection kernel)."""
    est = est or estimates(ev)
    ql_ok = est.l_ql > 0
    aql_ok = est.aql["l_aql"] > 0
    ql_cell = ev.aql_cells["ql_cell"].to_numpy()
    both = aql_ok & ql_ok[ql_cell]
    return {
        "maps": ev.n_maps,
        "ql_cells": len(ev.ql_cells),
        "ql_cells_matching": int(ql_ok.sum()),
        "ql_maps_matching": int(ev.ql_cells.loc[ql_ok, "map"].nunique()),
        "stage_two_maps": int(ev.aql_cells["map"].nunique()),
        "stage_two_cells": len(ev.aql_cells),
        "aql_cells_matching": int(aql_ok.sum()),
        "aql_maps_matching": int(ev.aql_cells.loc[aql_ok, "map"].nunique()),
        "joint_cells": int(both.sum()),
        "joint_maps": int(ev.aql_cells.loc[both, "map"].nunique()),
        "ql_runs": len(ev.ql_code),
        "aql_runs": len(ev.aql_code),
        "uncovered_mass": uncovered_mass(ev, est),
    }


PREDICTIVE_EVENTS = {"p_convergence_matches": "convergence_matches", "p_at_most_81": "at_most_observed",
                     "p_final_33": "final_matches", "p_converges": "converges"}


def predictive_table(ev: Evidence, name: str, replicates: int = 200, seed: int = 2008,
                     kernel: str = "rejection") -> pd.DataFrame:
    """One row per reading of stage two, and one for all readings uniformly (``reading`` "all"),
    under observation set ``name``: :data:`PREDICTIVE_EVENTS` with 90% bootstrap intervals
    (the smooth kernel's posterior is never 0, so its predictive is over stage two's cells alone,
    ``outside_stage_two`` giving the mass left out)
    (``*_low``, ``*_high``; where the estimate is 0, ``*_high`` is :func:`zero_upper_bound`),
    the median convergence episode (episodes + 1 = never), the maps and runs behind it."""
    base = estimates(ev)
    missing = uncovered_mass(ev, base, kernel)
    if missing > 0 and kernel == "rejection":
        raise InferenceError(f"observation set {name!r}: stage two did not run the cells holding {missing:.1%} "
                             "of the mass given Q-learning's numbers (looser observations than its design "
                             "covers: rerun python -m aql.analysis.inference stage-two with them)")
    n = len(ev.readings)
    events = list(PREDICTIVE_EVENTS)

    def stat(ev_, est):
        table = predictive_by_reading(ev_, est, kernel)
        overall = predictive(ev_, est, kernel)
        rows = np.vstack([table["p_" + PREDICTIVE_EVENTS[e]].to_numpy() for e in events])  # events x readings
        extra = np.array([overall["p_" + PREDICTIVE_EVENTS[e]] for e in events])
        return np.concatenate([rows.ravel(), extra])

    point = stat(ev, base)
    low, high = interval(bootstrap(ev, stat, replicates, seed))
    shape = (len(events), n)
    table = predictive_by_reading(ev, base, kernel)
    out = ev.readings.copy()
    for j, e in enumerate(events):
        out[e] = point[: len(events) * n].reshape(shape)[j]
        out[f"{e}_low"] = low[: len(events) * n].reshape(shape)[j]
        out[f"{e}_high"] = high[: len(events) * n].reshape(shape)[j]
    out["mass"] = table["mass"]
    out["median"] = [predictive_median(ev, base, r, kernel) for r in range(n)]
    out["n_maps"] = table["n_maps"]
    runs_per_cell = np.bincount(ev.aql_code, minlength=len(ev.aql_cells))
    like = base.l_ql if kernel == "rejection" else base.kernel_ql
    live = like[ev.aql_cells["ql_cell"].to_numpy()] > 0
    out["n_runs"] = np.bincount(ev.aql_cells["reading_index"].to_numpy(), weights=runs_per_cell * live,
                                minlength=n).astype(int)
    out["n_effective"] = [effective_runs(ev, base, kernel, r) for r in range(n)]
    overall = {"reading": "all"}
    for j, e in enumerate(events):
        overall[e] = point[len(events) * n + j]
        overall[f"{e}_low"] = low[len(events) * n + j]
        overall[f"{e}_high"] = high[len(events) * n + j]
    overall.update(mass=1.0 if predictive(ev, base, kernel)["mass"] > 0 else 0.0,
                   median=predictive_median(ev, base, None, kernel),
                   n_maps=int(ev.aql_cells.loc[live, "map"].nunique()), n_runs=int((runs_per_cell * live).sum()),
                   n_effective=effective_runs(ev, base, kernel))
    out.insert(0, "reading", "one reading")
    out = pd.concat([out, pd.DataFrame([overall])], ignore_index=True)
    for e in events:  # an estimate of 0 gets an upper bound from the runs behind it
        zero = out[e] == 0
        out.loc[zero, f"{e}_high"] = [zero_upper_bound(n_eff) for n_eff in out.loc[zero, "n_effective"]]
    out["outside_stage_two"] = missing
    out.insert(0, "kernel", kernel)
    out.insert(0, "observations", name)
    return out


def map_features_of(maps: pd.DataFrame, texts: dict) -> pd.DataFrame:
    """``maps`` with the features the joint posterior is read by: fail cells (binned) and walls
    across the route (:mod:`aql.world.features`), from each map's text."""
    from ..world.features import fail_cells, walls_across_route
    from ..world.grid import parse_map

    rows = []
    for name in maps["map"]:
        grid = parse_map(texts[name])
        rows.append({"map": name, "fail_cells": fail_cells(grid), "walls_across_route": walls_across_route(grid)})
    out = maps.merge(pd.DataFrame(rows), on="map", how="left")
    out["fail_cells_bin"] = pd.cut(out["fail_cells"], [0, 15, 30, 45, 10_000], right=True,
                                   labels=["1-15", "16-30", "31-45", "46+"]).astype(str)
    return out


FEATURE_COLUMNS = ("family", "fail_cells_bin", "walls_across_route")


@dataclass
class Labels:
    """Per column the marginals are read by: each Q-learning cell's and each stage-two cell's
    value as a code into ``names`` (sorted), and the prior mass of each value."""

    columns: list
    names: dict  # column -> sorted value names
    ql: dict  # column -> codes per Q-learning cell (None for an accelerated reading)
    aql: dict  # column -> codes per stage-two cell
    uniform: dict  # accelerated reading column -> share of its readings with each value


def labels_of(ev: Evidence, features: pd.DataFrame) -> Labels:
    """The :class:`Labels` of ``ev``: every reading column, the family and the map features of
    ``features`` (:func:`map_features_of`)."""
    per_map = ev.maps[["map"]].merge(features[["map", *FEATURE_COLUMNS]], on="map", how="left", validate="one_to_one")
    ql_index = ev.ql_cells["map_index"].to_numpy()
    aql_index = ql_index[ev.aql_cells["ql_cell"].to_numpy()]
    columns = list(ev.readings.columns) + list(FEATURE_COLUMNS)
    names, ql, aql, uniform = {}, {}, {}, {}
    aql_only = [c for c in ev.readings.columns if c not in QL_KEYS]
    aql_readings = ev.readings[aql_only].drop_duplicates() if aql_only else pd.DataFrame()
    for column in columns:
        if column in FEATURE_COLUMNS:
            values = per_map[column].astype(str).to_numpy()
            ql_values, aql_values = values[ql_index], values[aql_index]
        else:
            ql_values = ev.ql_cells[column].astype(str).to_numpy() if column in QL_KEYS else None
            aql_values = ev.aql_cells[column].astype(str).to_numpy()
        pool = np.concatenate([aql_values] + ([ql_values] if ql_values is not None else []))
        names[column] = sorted(set(pool.tolist()))
        index = {name: i for i, name in enumerate(names[column])}
        aql[column] = np.array([index[v] for v in aql_values], dtype=int)
        ql[column] = None if ql_values is None else np.array([index[v] for v in ql_values], dtype=int)
        if ql_values is None:
            levels = aql_readings[column].astype(str).to_numpy()
            uniform[column] = np.bincount([index[v] for v in levels], minlength=len(names[column])) / len(levels)
    return Labels(columns, names, ql, aql, uniform)


def marginals(ev: Evidence, est: Estimates, labels: Labels, kernel: str = "rejection") -> np.ndarray:
    """Mass by (weighting, column, value) in the order of :func:`marginal_index`: ``prior``,
    ``given_ql`` (the posterior given Q-learning's numbers) and ``joint`` (given both
    algorithms'). Each mass is a sum over the cells carrying that value: values are joined by
    key, never by position. A posterior with no mass anywhere is NaN (undefined), not 0."""
    given_ql = posterior_given_ql(ev, est, kernel)
    joint = joint_posterior(ev, est, kernel)
    prior_ql = est.prior_ql / est.prior_ql.sum() if est.prior_ql.sum() > 0 else est.prior_ql
    if not given_ql.sum() > 0:
        given_ql = np.full_like(given_ql, np.nan)
    if not joint.sum() > 0:
        joint = np.full_like(joint, np.nan)
    out = []
    for column in labels.columns:
        n = len(labels.names[column])
        if labels.ql[column] is not None:
            prior = np.bincount(labels.ql[column], weights=prior_ql, minlength=n)
            given = np.bincount(labels.ql[column], weights=given_ql, minlength=n)
        else:  # an accelerated reading: uniform in the prior and given Q-learning's numbers
            prior = labels.uniform[column]
            given = prior * (1.0 if np.nansum(given_ql) > 0 else np.nan)
        out += [prior, given, np.bincount(labels.aql[column], weights=joint, minlength=n)]
    return np.concatenate(out)


def marginal_index(labels: Labels) -> pd.MultiIndex:
    """The (weighting, column, value) of each number :func:`marginals` returns."""
    rows = []
    for column in labels.columns:
        for weighting in ("prior", "given_ql", "joint"):
            rows += [(weighting, column, value) for value in labels.names[column]]
    return pd.MultiIndex.from_tuples(rows, names=["weighting", "column", "value"])


def marginals_table(ev: Evidence, features: pd.DataFrame, name: str, replicates: int = 200,
                    seed: int = 2008, kernel: str = "rejection") -> pd.DataFrame:
    """:func:`marginals` as a table (observations, kernel, column, value, prior, given_ql,
    joint), each posterior mass with its 90% bootstrap interval (``*_low``, ``*_high``) and the
    share of resamples in which it is defined (``*_defined``: the posterior is not empty there)."""
    labels = labels_of(ev, features)
    index = marginal_index(labels)
    point = marginals(ev, estimates(ev), labels, kernel)
    samples = bootstrap(ev, lambda e, s: marginals(e, s, labels, kernel), replicates, seed)
    low, high = interval(samples)
    defined = np.isfinite(samples).mean(axis=0)
    long = pd.DataFrame({"mass": point, "low": low, "high": high, "defined": defined}, index=index)
    table = long.unstack("weighting")
    out = pd.DataFrame(index=table.index)
    out["prior"] = table[("mass", "prior")]
    for weighting in ("given_ql", "joint"):
        out[weighting] = table[("mass", weighting)]
        out[f"{weighting}_low"] = table[("low", weighting)]
        out[f"{weighting}_high"] = table[("high", weighting)]
        out[f"{weighting}_defined"] = table[("defined", weighting)]
    out = out.reset_index()
    order = {c: i for i, c in enumerate(labels.columns)}
    out["_order"] = out["column"].map(order)
    out = out.sort_values(["_order", "value"], kind="stable").drop(columns="_order").reset_index(drop=True)
    out.insert(0, "kernel", kernel)
    out.insert(0, "observations", name)
    return out


def ranked(ev: Evidence, features: pd.DataFrame, top: int = 10) -> pd.DataFrame:
    """The stage-two cells most consistent with both algorithms' numbers: by the joint
    rejection likelihood ``l`` (``l_ql`` x ``l_aql``), then by the smooth one."""
    est = estimates(ev)
    ql_cell = ev.aql_cells["ql_cell"].to_numpy()
    out = ev.aql_cells.drop(columns=["ql_cell", "reading_index"]).copy()
    out = out.merge(features[["map", "family"]], on="map", how="left")
    out["l_ql"] = est.l_ql[ql_cell]
    out["l_aql"] = est.aql["l_aql"]
    out["l"] = out["l_ql"] * out["l_aql"]
    out["smooth_ql"] = est.kernel_ql[ql_cell]
    out["smooth_aql"] = est.aql["kernel_aql"]
    out["smooth"] = out["smooth_ql"] * out["smooth_aql"]
    out["p_convergence_matches"] = est.aql["convergence_matches"]
    out["n_aql"] = np.bincount(ev.aql_code, minlength=len(out))
    out["n_ql"] = np.bincount(ev.ql_code, minlength=len(ev.ql_cells))[ql_cell]
    return out.sort_values(["l", "smooth"], ascending=False, kind="stable").head(top).reset_index(drop=True)


def support_table(sets: dict, ql_runs: pd.DataFrame, aql_runs: pd.DataFrame) -> pd.DataFrame:
    """:func:`support` for each named observation set, one row each."""
    rows = []
    for name, obs in sets.items():
        ev = evidence(ql_runs, aql_runs, obs)
        rows.append({"observations": name, "reads": obs.describe(), **support(ev)})
    return pd.DataFrame(rows)


# --- stage two: which maps and readings -------------------------------------------------------

def stage_two_cells(ql_runs: pd.DataFrame, sets: dict | None = None) -> pd.DataFrame:
    """The (map, #3, #9) cells of stage one with a Q-learning likelihood above 0 under some
    observation set of ``sets`` (default :data:`OBSERVATION_SETS`): the cells stage two must run
    so that every set's predictive and joint posterior are whole."""
    sets = OBSERVATION_SETS if sets is None else sets
    ql_runs = ql_runs[ql_runs["algorithm"] == "ql"]
    keep = np.zeros(len(ql_runs), dtype=bool)
    for obs in sets.values():
        keep |= observation_matches(ql_runs, obs, "ql").all(axis=1).to_numpy()
    cells = ql_runs.loc[keep, list(QL_KEYS) + ["family", "max_steps"]].drop_duplicates(list(QL_KEYS))
    return cells.sort_values(list(QL_KEYS), kind="stable").reset_index(drop=True)


def screen_maps(cells: pd.DataFrame, count: int, seed: int) -> list[str]:
    """``count`` maps drawn uniformly (``numpy.random.default_rng(seed)``) among those of
    ``cells``, in sorted order: the subset on which stage two runs the full factorial."""
    names = sorted(cells["map"].unique())
    if count >= len(names):
        return names
    rng = np.random.default_rng(seed)
    return sorted(rng.choice(names, size=count, replace=False).tolist())


def stage_two_spec(name: str, description: str, cells: pd.DataFrame, generate: dict, options: dict,
                   seeds: str, root_seed: int, batch_seeds: int) -> dict:
    """A sweep spec (as a dict) running the accelerated algorithm on each (map, #3, #9) of
    ``cells``: one spec entry per group of maps sharing #3 and #9, under those readings, crossed
    with ``options``. ``generate`` is stage one's map block (count, root_seed, families)."""
    entries = []
    for (fe, ms), group in cells.groupby(["fail_ends_episode", "max_steps_is_failure"], sort=True):
        max_steps = int(group["max_steps"].iloc[0])
        entries.append({"generate": {**generate, "only": sorted(group["map"].unique().tolist())},
                        "options": {"fail_ends_episode": bool(fe), "max_steps_is_failure": bool(ms),
                                    "max_steps": max_steps}})
    return {"name": name, "description": description, "maps": entries, "algorithms": ["aql"],
            "seeds": seeds, "root_seed": root_seed, "options": options, "batch_seeds": batch_seeds}


def save_consistent(best: pd.DataFrame, texts: dict, folder, obs_name: str, obs: Observations) -> pd.DataFrame:
    """Write each of the ``best`` cells (:func:`ranked`) as a map file in ``folder`` (old ones
    removed): the map, and in its header its reading (every option), its likelihoods and the
    observation set."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    for old in folder.glob("*.txt"):
        old.unlink()
    rows = []
    for rank, row in enumerate(best.to_dict("records"), start=1):
        options = {c: _plain(row[c]) for c in READING_COLUMNS if c in row}
        options["max_steps"] = 1000 if options.get("max_steps_is_failure") else 10_000
        name = f"consistent_{rank}_{row['map']}"
        header = [
            f"# Rank {rank} of the (map, reading) cells most consistent with both algorithms' numbers",
            "# (notebooks/inference.ipynb; aql.analysis.inference.ranked). Not a reconstruction of",
            "# the paper's map: a map the text allows, under the reading below, whose runs come",
            "# closest to what the paper reports.",
            f"# map: {row['map']} (family {row['family']})",
            f"# reading: {json.dumps(options, sort_keys=True)}",
            f"# rejection likelihood: {row['l']:.4g} (Q-learning {row['l_ql']:.4g}, accelerated {row['l_aql']:.4g}); "
            f"smooth {row['smooth']:.4g}",
            f"# observations: {obs_name}: {obs.describe()}",
            f"# family: {row['family']}",
        ]
        (folder / f"{name}.txt").write_text("\n".join(header) + "\n" + texts[row["map"]])
        rows.append({"rank": rank, "file": f"aql/maps/consistent/{name}.txt", "map": row["map"],
                     "family": row["family"], "reading": json.dumps(options, sort_keys=True),
                     "l": row["l"], "l_ql": row["l_ql"], "l_aql": row["l_aql"], "smooth": row["smooth"],
                     "n_ql": row["n_ql"], "n_aql": row["n_aql"]})
    return pd.DataFrame(rows)


def _plain(value):
    return value.item() if hasattr(value, "item") else value


def consistent_readings(folder) -> list[tuple[str, str, dict]]:
    """The saved consistent cells: (map file, map name, reading options) in rank order."""
    found = []
    for path in sorted(Path(folder).glob("consistent_*.txt"), key=lambda p: int(p.stem.split("_")[1])):
        for line in path.read_text().splitlines():
            if line.startswith("# reading: "):
                found.append((str(path), path.stem, json.loads(line.removeprefix("# reading: "))))
                break
    return found


# --- the study's design, written as sweep specs ------------------------------------------------

STAGE_ONE_BLOCK = {"count": 250, "root_seed": 2008, "families": ["scattered", "walls", "mixed", "anywhere"]}
FULL_FACTORIAL = {"q_normal_on_fail": [False, True], "greedy_values": ["total", "normal"],
                  "q_fail_tau": ["current", "frozen"], "reblame": ["replace", "max", "noisy_or"],
                  "p_fail_decay": [1.0, 0.99], "blamed_pairs": ["l+1", "l"]}


def screen_effects(ev: Evidence) -> pd.DataFrame:
    """Per accelerated factor of a full-factorial stage two: how far its levels move the
    predictive (the range over levels, averaged over the other factors, of the probability that
    one run converges within tolerance of 81, and that it converges by 81), largest first."""
    est = estimates(ev)
    table = predictive_by_reading(ev, est)
    rows = []
    for factor in ev.factors:
        by = table.groupby(factor)[["p_convergence_matches", "p_at_most_observed", "p_converges"]].mean()
        rows.append({"factor": factor, "levels": len(by),
                     "range_convergence_matches": float(by["p_convergence_matches"].max() - by["p_convergence_matches"].min()),
                     "range_at_most_81": float(by["p_at_most_observed"].max() - by["p_at_most_observed"].min()),
                     "range_converges": float(by["p_converges"].max() - by["p_converges"].min())})
    out = pd.DataFrame(rows)
    out["effect"] = out[["range_convergence_matches", "range_at_most_81", "range_converges"]].max(axis=1)
    return out.sort_values("effect", ascending=False, kind="stable").reset_index(drop=True)


#: The observations the map ensemble's candidate maps were chosen by (the factorial over the
#: ensemble, data/sweeps/factorial_ensemble.yaml, which the readings notebook reads): the literal
#: never-visited reading with 3 of the 4 pairs, early failures and #13's reward.
ENSEMBLE_CANDIDATES = replace(THE_TEXT, never_visited="literal", never_visited_min=3, reward="sum_q_normal")


def candidates(runs: pd.DataFrame, obs: Observations, top: int = 24) -> pd.DataFrame:
    """The maps of a study's per-run ``runs`` where some Q-learning reading (the ``reading``
    column, with #3 and #9) matches every Q-learning observation of ``obs`` in at least one run,
    by their best share (``l_ql``), best first, at most ``top`` (ties at the cut kept)."""
    ql = runs[runs["algorithm"] == "ql"]
    keys = ["map", "family", "reading", "fail_ends_episode", "max_steps_is_failure"]
    shares = ql[keys].assign(l_ql=observation_matches(ql, obs, "ql").all(axis=1).to_numpy(dtype=float))
    best = shares.groupby(keys, sort=False)["l_ql"].mean().reset_index()
    best = best.groupby(["map", "family"], sort=False)["l_ql"].max().reset_index()
    best = best[best["l_ql"] > 0].sort_values("l_ql", ascending=False, kind="stable")
    if len(best) > top:
        best = best[best["l_ql"] >= best["l_ql"].iloc[top - 1]]
    return best.reset_index(drop=True)


def write_candidates(table: Path, spec_path: Path, out: Path, top: int = 24,
                     obs: Observations = ENSEMBLE_CANDIDATES) -> pd.DataFrame:
    """Write :func:`candidates` of a study's per-run ``table`` as map files in ``out`` (their text
    from the spec that generated them), with their shares in the header and in candidates.csv."""
    from ..runs.spec import load_spec

    chosen = candidates(pd.read_parquet(table), obs, top)
    sources = {s.name: s for s in load_spec(spec_path).sources}
    out.mkdir(parents=True, exist_ok=True)
    for old in out.glob("*.txt"):
        old.unlink()
    for row in chosen.itertuples():
        header = [f"# A map of the generator's family '{row.family}' ({row.map}), kept because some",
                  "# reading of Q-learning matches every Q-learning observation of the paper in",
                  f"# {row.l_ql:.0%} of its runs (aql.analysis.inference.candidates, with these",
                  f"# observations: {obs.describe()}).",
                  f"# family: {row.family}"]
        (out / f"{row.map}.txt").write_text("\n".join(header) + "\n" + sources[row.map].text)
    chosen.to_csv(out / "candidates.csv", index=False, lineterminator="\n")
    return chosen


def _write_spec(spec: dict, path: Path) -> None:
    import yaml

    class Plain(yaml.SafeDumper):  # every block written out, no YAML anchors
        def ignore_aliases(self, data):
            return True

    path.write_text(yaml.dump(spec, Dumper=Plain, sort_keys=False, width=100))


def main(argv=None) -> int:
    """``python -m aql.analysis.inference screen|stage-two|effects ...``: stage two's specs, and
    the screen's effects."""
    import argparse

    parser = argparse.ArgumentParser(prog="python -m aql.analysis.inference",
                                     description="write the inference study's stage-two sweep specs")
    commands = parser.add_subparsers(dest="command", required=True)
    screen = commands.add_parser("screen", help="the full factorial on a random subset of stage two's maps")
    screen.add_argument("stage_one", type=Path, help="stage one's per-run table")
    screen.add_argument("out", type=Path, help="the spec to write")
    screen.add_argument("--maps", type=int, default=8, help="how many maps (default 8)")
    screen.add_argument("--seed", type=int, default=2008, help="the draw of those maps")
    screen.add_argument("--seeds", default="0-4", help="seeds per cell (default 0-4)")
    two = commands.add_parser("stage-two", help="the named factors, on every (map, #3, #9) cell stage one passes")
    two.add_argument("stage_one", type=Path)
    two.add_argument("out", type=Path, help="the spec to write")
    two.add_argument("--factors", default="q_normal_on_fail,greedy_values",
                     help=f"the accelerated factors to cross, comma-separated (of {', '.join(AQL_FACTORS)})")
    two.add_argument("--seeds", default="0-15")
    effects = commands.add_parser("effects", help="how far each factor of the screen moves the predictive")
    effects.add_argument("stage_one", type=Path)
    effects.add_argument("screen", type=Path, help="the screen's per-run table")
    effects.add_argument("out", type=Path, help="the CSV to write")
    cand = commands.add_parser("candidates", help="the map ensemble's candidate maps (the factorial over the ensemble)")
    cand.add_argument("table", type=Path, help="a study's per-run table, e.g. data/sweeps/map_ensemble.parquet")
    cand.add_argument("spec", type=Path, help="the spec that generated its maps")
    cand.add_argument("out", type=Path, help="the folder to write the map files to")
    cand.add_argument("--top", type=int, default=24)
    args = parser.parse_args(argv)
    if args.command == "candidates":
        chosen = write_candidates(args.table, args.spec, args.out, args.top)
        print(f"{len(chosen)} candidate maps -> {args.out}")
        return 0
    ql = pd.read_parquet(args.stage_one)
    if args.command == "effects":
        screen_runs = pd.read_parquet(args.screen)
        maps = ql[ql["map"].isin(screen_runs["map"].unique())][["map", "family"]].drop_duplicates()
        ev = evidence(ql[ql["map"].isin(maps["map"])], screen_runs, CONVERGENCE_AND_LENGTH, maps)
        screen_effects(ev).to_csv(args.out, index=False, lineterminator="\n")
        print(f"effects of {len(ev.factors)} factors -> {args.out}")
        return 0
    cells = stage_two_cells(ql)
    if not len(cells):
        print("no (map, reading) cell of stage one matches Q-learning's numbers under any set: no stage two")
        return 2
    if args.command == "screen":
        chosen = screen_maps(cells, args.maps, args.seed)
        spec = stage_two_spec(
            "inference_screen",
            f"The inference's screen (aql.analysis.inference screen): the full factorial of the accelerated "
            f"algorithm's readings that stage one cannot settle (METHOD.md #4 to #8 and #10: "
            f"{int(np.prod([len(v) for v in FULL_FACTORIAL.values()]))} combinations) on {len(chosen)} of stage "
            f"two's {cells['map'].nunique()} maps, drawn uniformly with seed {args.seed}, each under the "
            f"Q-learning readings (#3, #9) its Q-learning runs allow. It measures how far each factor moves the "
            f"predictive (data/sweeps/inference_screen_effects.csv), and the notebook checks on these maps what "
            f"leaving the factors stage two does not cross at their defaults changes. Written by make study-inference.",
            cells[cells["map"].isin(chosen)], STAGE_ONE_BLOCK, FULL_FACTORIAL, args.seeds, 2008, 5)
        _write_spec(spec, args.out)
        print(f"screen: {len(chosen)} maps, {len(cells[cells['map'].isin(chosen)])} (map, #3, #9) cells -> {args.out}")
        return 0
    factors = [f.strip() for f in args.factors.split(",") if f.strip()]
    unknown = [f for f in factors if f not in AQL_FACTORS]
    if unknown or not factors:
        parser.error(f"--factors: {unknown[0] if unknown else 'none given'} is not one of {', '.join(AQL_FACTORS)}")
    options = {f: FULL_FACTORIAL[f] for f in AQL_FACTORS if f in factors}
    spec = stage_two_spec(
        "inference_stage_two",
        f"Stage two of the inference (aql.analysis.inference stage-two): the accelerated algorithm on every "
        f"(map, #3, #9) cell of stage one whose Q-learning likelihood is above 0 under some observation set "
        f"of aql.analysis.inference.OBSERVATION_SETS ({len(cells)} cells on {cells['map'].nunique()} maps), "
        f"crossed with {', '.join(factors)} (METHOD.md #4 and #10: the readings under which the accelerated "
        f"algorithm is first on the reconstruction, and the largest effects of the earlier factorial); the other "
        f"factors at METHOD.md's defaults, whose effect the screen (data/sweeps/inference_screen.yaml) measures. "
        f"Written by make study-inference.",
        cells, STAGE_ONE_BLOCK, options, args.seeds, 2008, 16)
    _write_spec(spec, args.out)
    print(f"stage two: {len(cells)} cells on {cells['map'].nunique()} maps x "
          f"{int(np.prod([len(v) for v in options.values()]))} readings ({', '.join(factors)}) -> {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
