"""Which worlds could have produced the paper's numbers: approximate Bayesian computation.

The paper ran one run of each algorithm on one map under one reading of its
text. Treat what it reports as observations (:class:`Observations`); for
every cell of a sweep (a map and a reading) estimate, from its seeds, the
probability that a single run produces them within stated tolerances (a
rejection kernel: a run counts if every observed number is matched within
its tolerance, the others not); combine the two algorithms' probabilities
(their runs are independent); weigh by the prior (the generator's families
equally, maps uniformly within a family, readings uniformly): the posterior
over (map, reading). From it:

- where the posterior mass lies (:func:`marginal`): which readings, families,
  map features the paper's numbers point to;
- the posterior predictive of the accelerated algorithm's result given only
  Q-learning's observations (:func:`predictive`): where the paper's 81 / 33
  falls in what its own Q-learning numbers lead one to expect;
- the cells most consistent with everything the paper reports (:func:`ranked`).

Each observation is a documented parameter with its tolerance; the notebook
shows how the answer moves with them. METHOD.md ("Inference") records the
defaults and why.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
import pandas as pd

from ..config import PAPER_TRACKED_PAIRS
from .summaries import convergence_or_never


@dataclass(frozen=True)
class Observations:
    """What the paper reports (Section IV-B), and how close a run must come to match it."""

    ql_convergence: float = 287.0  # "reached the goal state after 287th episode"
    ql_final: int = 35  # "with 35 actions"
    ql_reward: float = 975.7  # "Total received reward for Q-learning was 975.7"
    aql_convergence: float = 81.0  # "after 81st episode"
    aql_final: int = 33  # "with 33 actions"
    aql_reward: float = 971.3  # "this value was 971.3 for the proposed algorithm"
    convergence_rule: str = "stable"  # METHOD.md #12: which episode is "reached the goal after"
    convergence_tolerance: float = 30.0  # episodes either side
    final_tolerance: int = 0  # actions either side: the paper's lengths are exact counts
    use_reward: bool = True  # the reward, read as the sum of QN along the final path (#13)
    reward_tolerance: float = 2.5  # the paper's 971.3 lies 2.2 above the 33-action ceiling 969.1
    never_visited_min: int = 4  # of the four pairs Q-learning "never visited", how many must be
    early_episodes: int = 20  # "always fell into one of fail states in the early stage": its
    # first training episode to reach a goal comes after this one

    def as_dict(self) -> dict:
        return asdict(self)


def _convergence(runs: pd.DataFrame, rule: str) -> np.ndarray:
    return convergence_or_never(runs, f"convergence_{rule}")


def observation_matches(runs: pd.DataFrame, obs: Observations, algorithm: str) -> pd.DataFrame:
    """Per run (rows of one algorithm), whether it matches each observation of that algorithm."""
    target = {"ql": (obs.ql_convergence, obs.ql_final, obs.ql_reward),
              "aql": (obs.aql_convergence, obs.aql_final, obs.aql_reward)}[algorithm]
    convergence, final, reward = target
    reached = (runs["final_greedy_end"] == "goal").to_numpy()
    converges = runs[f"convergence_{obs.convergence_rule}"].notna().to_numpy()
    columns = {
        "convergence": converges & (np.abs(_convergence(runs, obs.convergence_rule) - convergence)
                                    <= obs.convergence_tolerance),
        "final": reached & (np.abs(runs["final_greedy_steps"].to_numpy() - final)
                            <= obs.final_tolerance),
    }
    if obs.use_reward:
        columns["reward"] = reached & (np.abs(runs["final_sum_q_normal"].to_numpy() - reward)
                                       <= obs.reward_tolerance)
    if algorithm == "ql":
        untouched = sum((runs[f"updates_{s}_{a}"].to_numpy() == 0).astype(int)
                        for s, a in PAPER_TRACKED_PAIRS)
        columns["never_visited"] = untouched >= obs.never_visited_min
        first_goal = runs["first_goal_episode"].fillna(np.inf).to_numpy()
        columns["early_fails"] = first_goal > obs.early_episodes
    return pd.DataFrame(columns, index=runs.index)


def likelihoods(runs: pd.DataFrame, obs: Observations, cell) -> pd.DataFrame:
    """Per cell (the columns ``cell``, e.g. ["map", "reading"]): the share of each algorithm's
    runs matching all its observations (``l_ql``, ``l_aql``), their product ``l`` (the chance
    that one run of each reproduces everything), and the share matching each observation alone
    (``ql_convergence``, ... ``aql_reward``)."""
    cell = list(cell)
    parts = []
    for algorithm in ("ql", "aql"):
        part = runs[runs["algorithm"] == algorithm]
        matches = observation_matches(part, obs, algorithm)
        matches.columns = [f"{algorithm}_{c}" for c in matches.columns]
        matches[f"l_{algorithm}"] = matches.all(axis=1)
        matches[f"n_{algorithm}"] = 1
        grouped = pd.concat([part[cell], matches.astype(float)], axis=1).groupby(cell, sort=False)
        table = grouped.mean()
        table[f"n_{algorithm}"] = grouped.size()
        parts.append(table)
    out = parts[0].join(parts[1], how="outer").reset_index()
    order = runs[cell].drop_duplicates()
    out = order.merge(out, on=cell, how="left")
    out["l"] = out["l_ql"] * out["l_aql"]
    return out


def prior(cells: pd.DataFrame, family_column: str = "family", map_column: str = "map") -> np.ndarray:
    """The prior weight of each cell: families equally, maps uniformly within a family, the
    readings (the cells of one map) uniformly. Sums to 1."""
    families = cells.groupby(family_column)[map_column].transform("nunique")
    readings = cells.groupby(map_column)[map_column].transform("size")
    weight = 1.0 / (cells[family_column].nunique() * families * readings)
    return (weight / weight.sum()).to_numpy()


def posterior(cells: pd.DataFrame, likelihood: str = "l") -> pd.DataFrame:
    """``cells`` with ``prior`` and ``posterior`` columns (posterior all 0 if no cell matches)."""
    out = cells.copy()
    out["prior"] = prior(out)
    mass = out["prior"] * out[likelihood].fillna(0.0)
    total = mass.sum()
    out["posterior"] = mass / total if total > 0 else 0.0
    return out


def marginal(cells: pd.DataFrame, column: str, weight: str = "posterior") -> pd.DataFrame:
    """Posterior (and prior) mass by the values of ``column``."""
    table = cells.groupby(column)[[weight, "prior"]].sum().reset_index()
    return table.sort_values(weight, ascending=False, kind="stable").reset_index(drop=True)


def predictive(runs: pd.DataFrame, cells: pd.DataFrame, cell, obs: Observations,
               weight: str = "posterior") -> dict:
    """The accelerated algorithm's outcome, weighted by ``cells[weight]`` (e.g. a posterior from
    Q-learning's observations alone): the distribution of one run's convergence episode (never =
    later than any) and final length, and where the paper's numbers fall in it."""
    aql = runs[runs["algorithm"] == "aql"].merge(cells[list(cell) + [weight]], on=list(cell))
    counts = aql.groupby(list(cell))[weight].transform("size")
    w = (aql[weight] / counts).to_numpy()
    if w.sum() <= 0:
        return {"mass": 0.0}
    w = w / w.sum()
    episodes = int(aql["episodes"].iloc[0])
    conv = _convergence(aql, obs.convergence_rule)
    final = np.where(aql["final_greedy_end"] == "goal", aql["final_greedy_steps"], np.inf)

    def quantile(values, p):
        order = np.argsort(values, kind="stable")
        cumulative = np.cumsum(w[order])
        return float(values[order][np.searchsorted(cumulative, p)])

    matches = observation_matches(aql, obs, "aql")
    return {
        "mass": 1.0,
        "episodes": episodes,
        "p_converges": float(w[conv <= episodes].sum()),
        "convergence_q05": quantile(conv, 0.05), "convergence_median": quantile(conv, 0.5),
        "convergence_q95": quantile(conv, 0.95),
        "p_convergence_at_most_observed": float(w[conv <= obs.aql_convergence].sum()),
        "p_convergence_matches": float(w[matches["convergence"].to_numpy()].sum()),
        "p_reaches_goal": float(w[np.isfinite(final)].sum()),
        "final_median": quantile(final, 0.5),
        "p_final_matches": float(w[matches["final"].to_numpy()].sum()),
        "p_all_match": float(w[matches.all(axis=1).to_numpy()].sum()),
    }


def ranked(cells: pd.DataFrame, top: int = 10) -> pd.DataFrame:
    """The cells most consistent with everything reported: by the joint likelihood ``l``, then by a
    softer score, the geometric mean over every observation of its smoothed share
    ((matching runs + 1/2) / (runs + 1): no observation met by no run sets the score to 0, and a
    cell meeting more observations more often scores higher)."""
    out = cells.copy()
    shares = [c for c in out.columns if c.startswith(("ql_", "aql_")) and c != "ql_source"]
    smoothed = []
    for column in shares:
        n = out["n_ql"] if column.startswith("ql_") else out["n_aql"]
        smoothed.append(np.log((out[column].fillna(0.0) * n + 0.5) / (n + 1)))
    out["soft_score"] = np.exp(np.mean(smoothed, axis=0))
    return out.sort_values(["l", "soft_score"], ascending=False, kind="stable").head(top)


def all_marginals(cells: pd.DataFrame, columns) -> pd.DataFrame:
    """:func:`marginal` for each of ``columns``, as one long table (column, value, masses)."""
    parts = []
    for column in columns:
        table = marginal(cells, column).rename(columns={column: "value"})
        table.insert(0, "column", column)
        table["value"] = table["value"].astype(str)
        parts.append(table)
    return pd.concat(parts, ignore_index=True)


def overview(cells: pd.DataFrame, reconstruction: pd.DataFrame, stage_one: pd.DataFrame) -> pd.DataFrame:
    """The inference in a few numbers (quantity, value)."""
    rows = [
        ("stage one: (map, Q-learning reading) cells", len(stage_one)),
        ("stage one: cells where some Q-learning run matches every Q-learning observation",
         int((stage_one["l_ql"] > 0).sum())),
        ("stage one: maps with such a cell", int(stage_one.loc[stage_one["l_ql"] > 0, "map"].nunique())),
        ("stage two: maps crossed with every reading", int(cells["map"].nunique())),
        ("stage two: (map, reading) cells", len(cells)),
        ("stage two: cells where some Q-learning run matches everything of Q-learning", int((cells["l_ql"] > 0).sum())),
        ("stage two: cells where some accelerated run matches everything of the accelerated algorithm",
         int((cells["l_aql"] > 0).sum())),
        ("stage two: cells where both do (the posterior's support)", int((cells["l"] > 0).sum())),
        ("largest joint likelihood of a cell", float(cells["l"].max())),
        ("largest Q-learning likelihood of a cell", float(cells["l_ql"].max())),
        ("largest accelerated likelihood of a cell", float(cells["l_aql"].max())),
        ("the reconstruction: largest Q-learning likelihood over its readings", float(reconstruction["l_ql"].max())),
        ("the reconstruction: largest accelerated likelihood", float(reconstruction["l_aql"].max())),
        ("the reconstruction: largest joint likelihood", float(reconstruction["l"].max())),
    ]
    for name in [c for c in cells.columns if c.startswith(("ql_", "aql_")) and c != "ql_source"]:
        rows.append((f"stage two: share of runs matching {name} (mean over cells)", float(cells[name].mean())))
        rows.append((f"the reconstruction: share matching {name} (best reading)", float(reconstruction[name].max())))
    return pd.DataFrame(rows, columns=["quantity", "value"])


def figure_alt(prediction: dict, marginals: pd.DataFrame) -> str:
    """The text alternative of the inference figure."""
    if prediction.get("mass", 0) == 0:
        return "No cell has any weight: the predictive distribution is empty."
    return (f"(a) The accelerated algorithm's convergence episode predicted from Q-learning's "
            f"observations alone: converges in {prediction['p_converges']:.0%} of the weight, median "
            f"{prediction['convergence_median']:.0f}, 90% between {prediction['convergence_q05']:.0f} "
            f"and {prediction['convergence_q95']:.0f} (episodes beyond the last mean never); "
            f"P(at or before the paper's 81) = {prediction['p_convergence_at_most_observed']:.1%}. "
            f"(b) Its final length: P(the paper's 33 within tolerance) = {prediction['p_final_matches']:.0%}. "
            f"(c) Prior and posterior mass of each reading's levels.")


def save_consistent(best: pd.DataFrame, runs: pd.DataFrame, folder, factors, obs: Observations) -> pd.DataFrame:
    """Write each of the ``best`` cells as a map file in ``folder`` (old ones removed): the map,
    and in its header the reading (every factor's level), its likelihoods and the observations'
    tolerances. The map text comes from the spec that ran it (the factorial over the ensemble)."""
    import json
    from pathlib import Path

    from ..paths import SWEEPS_DIR
    from ..runs.spec import load_spec

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    for old in folder.glob("*.txt"):
        old.unlink()
    sources = {s.name: s for s in load_spec(SWEEPS_DIR / "factorial_ensemble.yaml").sources}
    rows = []
    for rank, row in enumerate(best.itertuples(index=False), start=1):
        row = row._asdict()
        options = {f: _plain(row[f]) for f in factors if f != "reading"}
        # the reading label carries METHOD.md #9 in the factorial specs
        match = runs[(runs["map"] == row["map"]) & (runs["reading"] == row["reading"])].iloc[0]
        options.update(max_steps=int(match["max_steps"]), max_steps_is_failure=bool(match["max_steps_is_failure"]))
        name = f"consistent_{rank}_{row['map']}"
        header = [
            f"# Rank {rank} of the (map, reading) cells most consistent with the paper's numbers",
            "# (notebooks/inference.ipynb; aql.analysis.inference). Not a reconstruction of the",
            "# paper's map: a map the text allows, under the reading below, whose runs come",
            "# closest to what the paper reports.",
            f"# map: {row['map']} (family {row['family']})",
            f"# reading: {json.dumps(options, sort_keys=True)}",
            f"# joint likelihood: {row['l']:.4g} (Q-learning {row['l_ql']:.4g}, accelerated {row['l_aql']:.4g}); "
            f"soft score {row['soft_score']:.4g}",
            f"# observations: {json.dumps(obs.as_dict(), sort_keys=True)}",
            f"# family: {row['family']}",
        ]
        (folder / f"{name}.txt").write_text("\n".join(header) + "\n" + sources[row["map"]].text)
        rows.append({"rank": rank, "file": f"aql/maps/consistent/{name}.txt", "map": row["map"],
                     "family": row["family"], "reading": json.dumps(options, sort_keys=True),
                     "l": row["l"], "l_ql": row["l_ql"], "l_aql": row["l_aql"],
                     "soft_score": row["soft_score"]})
    return pd.DataFrame(rows)


def _plain(value):
    return value.item() if hasattr(value, "item") else value


def consistent_readings(folder) -> list[tuple[str, str, dict]]:
    """The saved consistent cells: (map file, map name, reading options) in rank order."""
    import json
    from pathlib import Path

    found = []
    for path in sorted(Path(folder).glob("consistent_*.txt"), key=lambda p: int(p.stem.split("_")[1])):
        for line in path.read_text().splitlines():
            if line.startswith("# reading: "):
                found.append((str(path), path.stem, json.loads(line.removeprefix("# reading: "))))
                break
    return found


def verdict(summary: pd.DataFrame, marginals: pd.DataFrame, prediction: dict, saved: pd.DataFrame,
            stage_one: pd.DataFrame, obs: Observations, paper: dict, moves: pd.DataFrame | None = None):
    """The inference notebook's verdict, from its numbers (a Verdict: text and facts)."""
    from .verdicts import Facts, Verdict

    f = Facts()
    value = dict(zip(summary["quantity"], summary["value"]))

    def quantity(key, name, fmt="{:.0f}"):
        return f.add(key, fmt.format(value[name]), name)

    lines = [
        f"**Stage one.** Of {quantity('stage_one_cells', 'stage one: (map, Q-learning reading) cells')} "
        f"(map, Q-learning reading) cells, "
        f"{quantity('stage_one_matching', 'stage one: cells where some Q-learning run matches every Q-learning observation')} "
        f"have a Q-learning run matching all of the paper's Q-learning observations, on "
        f"{quantity('stage_one_maps', 'stage one: maps with such a cell')} maps; on the reconstruction, its "
        f"largest Q-learning likelihood over its readings is "
        f"{quantity('reconstruction_l_ql', 'the reconstruction: largest Q-learning likelihood over its readings', '{:.2f}')}."]
    hardest = [c for c in summary["quantity"] if c.startswith("stage two: share of runs matching ql_")]
    shares = {c.removeprefix("stage two: share of runs matching ql_").removesuffix(" (mean over cells)"): value[c]
              for c in hardest}
    if shares:
        name = min(shares, key=shares.get)
        lines.append(f"The hardest of Q-learning's observations is '{f.add('hardest_ql', name, 'the Q-learning observation matched least often')}': "
                     f"{f.add('hardest_ql_share', f'{shares[name]:.1%}', 'share of Q-learning runs matching it, mean over the cells')} "
                     "of Q-learning's runs match it.")
    support = value["stage two: cells where both do (the posterior's support)"]
    lines.append(
        f"**Everything at once.** Of {quantity('stage_two_cells', 'stage two: (map, reading) cells')} cells "
        f"crossing {quantity('stage_two_maps', 'stage two: maps crossed with every reading')} maps with every "
        f"reading of the accelerated algorithm, "
        f"{quantity('stage_two_aql', 'stage two: cells where some accelerated run matches everything of the accelerated algorithm')} "
        f"have an accelerated run matching its observations (81 within {obs.convergence_tolerance:g} episodes, "
        f"33 actions{', reward 971.3' if obs.use_reward else ''}), and "
        f"{quantity('support', 'stage two: cells where both do (the posterior' + chr(39) + 's support)')} have both "
        f"algorithms matching (largest joint likelihood "
        f"{quantity('largest_l', 'largest joint likelihood of a cell', '{:.3g}')}).")
    if support > 0:
        post = marginals[marginals["given_all"] > 0].sort_values("given_all", ascending=False)
        leading = []
        for column in [c for c in dict.fromkeys(post["column"]) if c != "map"]:
            top = post[post["column"] == column].iloc[0]
            leading.append(f"{column} = {top['value']} ({f.add(f'posterior_{column}', f'{top.given_all:.0%}', f'posterior mass of {column} = {top.value}')}, "
                           f"prior {f.add(f'prior_{column}', f'{top.prior:.0%}', f'prior mass of {column} = {top.value}')})")
        lines.append("Where the posterior mass lies: " + "; ".join(leading) + ".")
    else:
        lines.append("No world in the prior reproduces every number the paper reports within these "
                     "tolerances: the posterior is empty, and the ranking below is by the softer score.")
    for who, name in (("ql", "Q-learning's numbers alone"), ("aql", "the accelerated algorithm's numbers alone")):
        items = []
        for column in dict.fromkeys(marginals["column"]):
            part = marginals[marginals["column"] == column]
            if part[f"given_{who}"].sum() <= 0:
                continue
            top = part.sort_values(f"given_{who}", ascending=False).iloc[0]
            if top[f"given_{who}"] - top["prior"] >= 0.10:  # only what the numbers move
                share = f.add(f"given_{who}_{column}", f"{top[f'given_{who}']:.0%}",
                              f"mass on {column} = {top['value']} given {name}")
                prior = f.add(f"prior_{who}_{column}", f"{top['prior']:.0%}", f"its prior mass")
                items.append(f"{column} = {top['value']} ({share}, prior {prior})")
        if items:
            lines.append(f"Weighed by {name}, the mass moves to: " + "; ".join(items) + ".")
    if prediction.get("mass", 0) > 0:
        p = {k: f.add(f"predictive_{k}", v, f"predictive (from Q-learning's observations alone): {k}")
             for k, v in prediction.items() if k not in ("mass", "episodes")}
        lines.append(
            f"**Q-learning's numbers alone predict** for the accelerated algorithm: it converges in "
            f"{p['p_converges']:.0%} of the predictive weight, median episode {p['convergence_median']:.0f} "
            f"(90% between {p['convergence_q05']:.0f} and {p['convergence_q95']:.0f}; beyond 500 means never); "
            f"the paper's 81 or earlier has probability {p['p_convergence_at_most_observed']:.1%}, 81 within "
            f"{obs.convergence_tolerance:g} episodes {p['p_convergence_matches']:.1%}, its 33 actions "
            f"{p['p_final_matches']:.0%}, everything it reports at once {p['p_all_match']:.1%}.")
    else:
        lines.append("**Q-learning's numbers alone** are matched by no cell of stage two, so they "
                     "predict nothing for the accelerated algorithm there.")
    if moves is not None and len(moves):
        items = []
        for k in range(len(moves)):
            row = dict(zip(moves.columns, moves.iloc[k]))
            both = f.add(f"moves_{k}_both", int(row["stage two: cells matching both"]),
                         f"cells matching both algorithms' observations: {row['observations']}")
            ql = f.add(f"moves_{k}_ql", int(row["stage two: cells matching Q-learning"]),
                       f"stage-two cells matching Q-learning's: {row['observations']}")
            by81 = row["predicted: P(it converges by 81)"]
            by81 = f.add(f"moves_{k}_by81", "-" if pd.isna(by81) else f"{by81:.1%}",
                         f"predicted P(the accelerated run converges by episode 81): {row['observations']}")
            items.append(f"{row['observations']}: {ql} cells match Q-learning's numbers, {both} match "
                         f"both, P(accelerated converges by 81 | Q-learning's) = {by81}")
        lines.append("**How it moves with the observations:** " + "; ".join(items) + ".")
    if len(saved):
        b = saved.iloc[0]
        lines.append(f"The most consistent cell: {f.add('best_map', b['map'], 'the most consistent cell: its map')} "
                     f"(family {f.add('best_family', b['family'], 'its family')}) under "
                     f"{f.add('best_reading', b['reading'], 'its reading')} (joint likelihood "
                     f"{f.add('best_l', f'{b.l:.3g}', 'its joint likelihood')}; soft score "
                     f"{f.add('best_soft', f'{b.soft_score:.3g}', 'its soft score')}), saved as {b['file']}.")
    return Verdict("\n\n".join(lines), f.table())


def q_learning_likelihoods(runs: pd.DataFrame, obs: Observations,
                           cell=("map", "reading", "fail_ends_episode", "max_steps_is_failure")) -> pd.DataFrame:
    """Stage one: per cell, the share of Q-learning's runs matching all its observations (and each
    alone). Q-learning's observations do not depend on the readings that cannot change it, so this
    ranks maps before the accelerated algorithm's readings are crossed (:func:`candidates`), and
    gives the Q-learning likelihood of every cell that shares the map and the Q-learning readings
    (:func:`with_stage_one`)."""
    cell = list(cell)
    ql = runs[runs["algorithm"] == "ql"]
    matches = observation_matches(ql, obs, "ql")
    matches.columns = [f"ql_{c}" for c in matches.columns]
    matches["l_ql"] = matches.all(axis=1)
    grouped = pd.concat([ql[cell + ["family"]], matches.astype(float)], axis=1).groupby(cell, sort=False)
    table = grouped.mean(numeric_only=True)
    table["n_ql"] = grouped.size()
    table["family"] = grouped["family"].first()
    table = table.reset_index()
    rows = table[cell + ["family", "n_ql", "l_ql"] + [c for c in table.columns if c.startswith("ql_")]]
    # readings that cannot change Q-learning share its runs: one cell per map and Q-learning readings
    keys = [k for k in QL_KEYS if k in cell]
    return rows.drop_duplicates(keys).reset_index(drop=True)


QL_KEYS = ("map", "fail_ends_episode", "max_steps_is_failure")  # what Q-learning's runs depend on here


def weighted_marginals(cells: pd.DataFrame, columns) -> pd.DataFrame:
    """Per value of each of ``columns``: the prior mass, and the mass given Q-learning's observations
    alone (weights prior x l_ql), the accelerated algorithm's alone (prior x l_aql) and all of them
    (prior x l); a weighting whose likelihood is 0 everywhere gives 0."""
    parts = []
    for name, likelihood in (("ql", "l_ql"), ("aql", "l_aql"), ("all", "l")):
        weighted = posterior(cells, likelihood)
        table = all_marginals(weighted, columns).rename(columns={"posterior": f"given_{name}"})
        parts.append(table if not parts else table[[f"given_{name}"]])
    return pd.concat(parts, axis=1)


def with_stage_one(cells: pd.DataFrame, stage_one: pd.DataFrame) -> pd.DataFrame:
    """``cells`` (stage two: every reading, few seeds) with the Q-learning likelihood and shares of
    stage one (more seeds) where stage one has the cell's map and Q-learning readings, and the
    joint likelihood ``l`` again; ``ql_source`` says which study each came from."""
    ql_columns = [c for c in stage_one.columns if c.startswith("ql_")] + ["l_ql", "n_ql"]
    one = stage_one.drop_duplicates(list(QL_KEYS))[list(QL_KEYS) + ql_columns]
    out = cells.merge(one, on=list(QL_KEYS), how="left", suffixes=("", "_stage_one"))
    found = out["l_ql_stage_one"].notna()
    for column in ql_columns:
        out[column] = out[f"{column}_stage_one"].where(found, out[column])
    out = out.drop(columns=[f"{c}_stage_one" for c in ql_columns])
    out["ql_source"] = found.map({True: "stage one", False: "stage two"})
    out["l"] = out["l_ql"] * out["l_aql"]
    return out


def sensitivity(stage_one_runs: pd.DataFrame, stage_two_runs: pd.DataFrame, cell, variants: dict) -> pd.DataFrame:
    """How the answer moves with the observations: for each named :class:`Observations`, the cells
    matching Q-learning's, the accelerated algorithm's and both, and what Q-learning's observations
    alone predict for the accelerated algorithm."""
    rows = []
    for name, obs in variants.items():
        stage_one = q_learning_likelihoods(stage_one_runs, obs)
        cells = with_stage_one(likelihoods(stage_two_runs, obs, cell), stage_one)
        cells = cells[cells["map"] != "fig3_reconstruction"]
        prediction = predictive(stage_two_runs, posterior(cells, likelihood="l_ql"), cell, obs)
        rows.append({
            "observations": name,
            "stage one: (map, Q-learning reading) cells matching Q-learning": int((stage_one["l_ql"] > 0).sum()),
            "stage one: maps": int(stage_one.loc[stage_one["l_ql"] > 0, "map"].nunique()),
            "stage two: cells matching Q-learning": int((cells["l_ql"] > 0).sum()),
            "stage two: cells matching the accelerated algorithm": int((cells["l_aql"] > 0).sum()),
            "stage two: cells matching both": int((cells["l"] > 0).sum()),
            "predicted: P(accelerated converges)": prediction.get("p_converges", np.nan),
            "predicted: P(its convergence matches 81)": prediction.get("p_convergence_matches", np.nan),
            "predicted: P(it converges by 81)": prediction.get("p_convergence_at_most_observed", np.nan),
            "predicted: P(its final length matches 33)": prediction.get("p_final_matches", np.nan),
            "predicted: P(all of its numbers match)": prediction.get("p_all_match", np.nan),
        })
    return pd.DataFrame(rows)


def candidates(stage_one: pd.DataFrame, top: int) -> pd.DataFrame:
    """The maps to cross with every reading of the accelerated algorithm: those where some
    Q-learning reading matches all of Q-learning's observations in at least one run, best first,
    at most ``top`` of them (ties at the cut kept)."""
    best = stage_one.groupby(["map", "family"], sort=False)["l_ql"].max().reset_index()
    best = best[best["l_ql"] > 0].sort_values("l_ql", ascending=False, kind="stable")
    if len(best) > top:
        cut = best["l_ql"].iloc[top - 1]
        best = best[best["l_ql"] >= cut]
    return best.reset_index(drop=True)


def write_candidates(table: str, spec_path: str, out: str, top: int = 24,
                     obs: Observations | None = None) -> pd.DataFrame:
    """Write the candidate maps of :func:`candidates` (from a study's per-run ``table`` and the
    spec that generated its maps) as map files in ``out``, with their stage-one scores in their
    header and in ``out/candidates.csv``."""
    import json
    from pathlib import Path

    from ..runs.spec import load_spec

    obs = obs or Observations()
    runs = pd.read_parquet(table)
    chosen = candidates(q_learning_likelihoods(runs, obs), top)
    sources = {s.name: s for s in load_spec(spec_path).sources}
    folder = Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    for old in folder.glob("*.txt"):
        old.unlink()
    for row in chosen.itertuples():
        header = [f"# A map of the generator's family '{row.family}' ({row.map}), kept because some",
                  "# reading of Q-learning matches every Q-learning observation of the paper in",
                  f"# {row.l_ql:.0%} of its runs (aql.analysis.inference: stage one, with these",
                  f"# observations and tolerances: {json.dumps(obs.as_dict(), sort_keys=True)}).",
                  f"# family: {row.family}"]
        (folder / f"{row.map}.txt").write_text("\n".join(header) + "\n" + sources[row.map].text)
    chosen.to_csv(folder / "candidates.csv", index=False, lineterminator="\n")
    return chosen


def main(argv=None) -> int:
    """``python -m aql.analysis.inference candidates TABLE SPEC OUT [--top N]``."""
    import argparse

    parser = argparse.ArgumentParser(prog="python -m aql.analysis.inference")
    commands = parser.add_subparsers(dest="command", required=True)
    command = commands.add_parser("candidates", help="write the maps for the factorial over the ensemble")
    command.add_argument("table", help="a study's per-run table, e.g. data/sweeps/map_ensemble.parquet")
    command.add_argument("spec", help="the spec that generated its maps")
    command.add_argument("out", help="the folder to write the map files to")
    command.add_argument("--top", type=int, default=24)
    command.add_argument("--never-visited-min", type=int, default=4,
                         help="of the four pairs Q-learning 'never visited', how many must have no "
                              "update (Observations.never_visited_min; default 4, the paper's words)")
    args = parser.parse_args(argv)
    obs = Observations(never_visited_min=args.never_visited_min)
    chosen = write_candidates(args.table, args.spec, args.out, args.top, obs)
    print(f"{len(chosen)} candidate maps -> {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
