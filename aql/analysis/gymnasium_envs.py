"""Both algorithms on Gymnasium's fail-state worlds (notebooks/gymnasium_envs.ipynb): learning
curves over seeds, convergence per world, and the comparison the verdict reads.

Convergence follows METHOD.md: in a deterministic world (one greedy run per
episode) the rule ``stable`` of #12, in a stochastic one (``greedy_rollouts``
above 1) the success rule of #21; a run that never converges counts as later
than any (:func:`aql.analysis.summaries.convergence_or_never`).
"""

from __future__ import annotations

import re
import warnings

import numpy as np
import pandas as pd

from .statistics import paired, paired_test
from .summaries import summarize

# The environments' action numbers (gymnasium.envs.toy_text: frozen_lake, cliffwalking).
FROZEN_LAKE_ACTIONS = ("Left", "Down", "Right", "Up")
CLIFF_WALKING_ACTIONS = ("Up", "Right", "Down", "Left")
GROUP = ("map", "reading", "algorithm")


def stochastic(runs: pd.DataFrame) -> pd.Series:
    """Per run: True where the success rule of METHOD.md #21 applies (several greedy runs)."""
    return runs["greedy_rollouts"] > 1


def with_convergence(runs: pd.DataFrame) -> pd.DataFrame:
    """``runs`` with ``convergence`` (the rule of each run's world: #12 'stable' or #21's
    success rule; NaN if never), ``rule`` naming it, and ``final_length``: the last greedy
    run's length in a deterministic world, the mean length of the last episode's successful
    greedy runs in a stochastic one (NaN if the last episode reaches no goal)."""
    out = runs.copy()
    many = stochastic(out)
    out["convergence"] = np.where(many, out["convergence_success"], out["convergence_stable"])
    out["rule"] = np.where(many, "#21 success >= 0.9", "#12 stable")
    reached = out["final_greedy_end"] == "goal"
    out["final_length"] = np.where(many, out["final_mean_steps"],
                                   np.where(reached, out["final_greedy_steps"], np.nan))
    return out


def episode_matrix(runs: pd.DataFrame, column: str) -> np.ndarray:
    """The per-episode list column ``episode_<column>`` of ``runs`` as an array [run, episode]."""
    name = column if column.startswith("episode_") else f"episode_{column}"
    if name not in runs:
        raise KeyError(f"{name}: not recorded (the spec's record_episodes)")
    values = [np.asarray(v, dtype=float) for v in runs[name]]
    lengths = {len(v) for v in values}
    if len(lengths) != 1:
        raise ValueError(f"{name}: the runs have different numbers of episodes ({sorted(lengths)})")
    return np.vstack(values)


def learning_curves(runs: pd.DataFrame, column: str, by=GROUP) -> pd.DataFrame:
    """Per group of ``by`` and episode (1-based): the median, quartiles and mean over the group's
    runs (seeds) of ``episode_<column>``, and how many runs there are. NaN entries (a mean length
    where no run succeeded) are left out of that episode's statistics."""
    frames = []
    for key, group in runs.groupby(list(by), sort=False):
        key = key if isinstance(key, tuple) else (key,)
        values = episode_matrix(group, column)
        counted = np.isfinite(values).sum(axis=0)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # an episode with no finite value: NaN
            q1, median, q3 = np.nanpercentile(values, [25, 50, 75], axis=0)
            mean = np.nanmean(values, axis=0)
        frame = pd.DataFrame({"episode": np.arange(1, values.shape[1] + 1), "median": median,
                              "q1": q1, "q3": q3, "mean": mean, "runs": len(group),
                              "runs_counted": counted})
        for name, value in reversed(list(zip(by, key))):
            frame.insert(0, name, value)
        frames.append(frame)
    return pd.concat(frames, ignore_index=True)


# --- per world ----------------------------------------------------------------------------

def world_summary(runs: pd.DataFrame, by=GROUP) -> pd.DataFrame:
    """Per group: :func:`aql.analysis.summaries.summarize` under each world's convergence rule
    (:func:`with_convergence`), with the final lengths of :func:`with_convergence`, the
    shortest possible (``optimum``), and the last episode's share of greedy runs reaching a goal."""
    runs = with_convergence(runs)
    table = summarize(runs.assign(convergence_stable=runs["convergence"]), by)
    extra = []
    for key, group in runs.groupby(list(by), sort=False, dropna=False):
        key = key if isinstance(key, tuple) else (key,)
        final = group["final_length"].dropna()
        extra.append({
            **dict(zip(by, key)),
            "rule": group["rule"].iloc[0],
            "episodes": int(group["episodes"].iloc[0]),
            "greedy_rollouts": int(group["greedy_rollouts"].iloc[0]),
            "share_converged": float(group["convergence"].notna().mean()),
            "final_runs": len(final),
            "final_length_median": float(final.median()) if len(final) else float("nan"),
            "final_length_q1": float(final.quantile(0.25)) if len(final) else float("nan"),
            "final_length_q3": float(final.quantile(0.75)) if len(final) else float("nan"),
            "optimum": int(group["optimum"].iloc[0]),
            "final_at_optimum": int((final == group["optimum"].iloc[0]).sum()),
            "final_success_mean": float(group["final_success"].mean()),
            "fail_moves_median": float(group["fail_moves"].median()),
            "train_steps_median": float(group["train_steps"].median()),
        })
    table = table.drop(columns=["final_median", "at_optimum"])
    return table.merge(pd.DataFrame(extra), on=list(by), how="left")


def comparison(runs: pd.DataFrame, by=("map", "reading")) -> pd.DataFrame:
    """Per group of ``by``: the accelerated algorithm against Q-learning on the same seeds.

    Medians of the convergence episode (a run that never converges counting
    as later than any; NaN if the median is "never"), the shares converging,
    which algorithm is faster ('aql', 'ql', 'tie', or 'neither' when neither
    median converges), and the paired comparison over seeds
    (:func:`aql.analysis.statistics.paired_test`: share of seeds on which each
    converges first, the median paired difference ql - aql, Wilcoxon's p).
    """
    runs = with_convergence(runs)
    summary = world_summary(runs, (*by, "algorithm"))
    rows = []
    for key, group in runs.groupby(list(by), sort=False):
        key = key if isinstance(key, tuple) else (key,)
        algorithms = set(group["algorithm"])
        if algorithms != {"ql", "aql"}:
            raise ValueError(f"{dict(zip(by, key))}: needs both algorithms, has {sorted(algorithms)}")
        s = summary
        for name, value in zip(by, key):
            s = s[s[name] == value]
        s = s.set_index("algorithm")
        test = paired_test(paired(group.assign(convergence_stable=group["convergence"])))
        ql, aql = s.loc["ql", "convergence_median"], s.loc["aql", "convergence_median"]
        rows.append({
            **dict(zip(by, key)),
            "rule": s.loc["ql", "rule"],
            "seeds": test["seeds"],
            "ql_converged": float(s.loc["ql", "share_converged"]),
            "aql_converged": float(s.loc["aql", "share_converged"]),
            "ql_median": ql,
            "aql_median": aql,
            "faster": faster_of(ql, aql),
            "aql_first": test["aql_first"],
            "ql_first": test["ql_first"],
            "ties": test["ties"],
            "median_difference": test["median_difference"],
            "wilcoxon_p": test["wilcoxon_p"],
            "ql_final_median": float(s.loc["ql", "final_length_median"]),
            "aql_final_median": float(s.loc["aql", "final_length_median"]),
            "optimum": int(s.loc["ql", "optimum"]),
            "ql_final_success": float(s.loc["ql", "final_success_mean"]),
            "aql_final_success": float(s.loc["aql", "final_success_mean"]),
        })
    return pd.DataFrame(rows)


def faster_of(ql: float, aql: float) -> str:
    """'aql' or 'ql' for the earlier of two median convergence episodes (NaN = never), 'tie' if
    equal, 'neither' if both are never (the rule of :func:`aql.analysis.summaries.faster`)."""
    if np.isnan(ql) and np.isnan(aql):
        return "neither"
    if np.isnan(ql) or (not np.isnan(aql) and aql < ql):
        return "aql"
    if np.isnan(aql) or ql < aql:
        return "ql"
    return "tie"


def carries_over(row, alpha: float = 0.05) -> str:
    """One comparison row (:func:`comparison`) in words: 'yes' when the accelerated algorithm's
    median converges earlier and the paired test says so at ``alpha``; 'no, slower' when
    Q-learning's does, with the same test; 'no, neither converges' or 'no clear difference'
    otherwise."""
    if row["faster"] == "neither":
        return "no, neither converges"
    significant = not np.isnan(row["wilcoxon_p"]) and row["wilcoxon_p"] < alpha
    if row["faster"] == "aql" and significant and row["aql_first"] > row["ql_first"]:
        return "yes"
    if row["faster"] == "ql" and significant and row["ql_first"] > row["aql_first"]:
        return "no, slower"
    if row["faster"] == "aql" and np.isnan(row["ql_median"]):
        return "yes"  # Q-learning's median never converges, the accelerated one's does
    if row["faster"] == "ql" and np.isnan(row["aql_median"]):
        return "no, slower"
    return "no clear difference"


# --- labels -------------------------------------------------------------------------------

def world_label(env_id: str, kwargs: dict) -> str:
    """A world's name for a reader, from its spec entry: 'FrozenLake 8x8', 'FrozenLake 8x8
    slippery', 'FrozenLake random 8x8 map (seed 0)', 'CliffWalking'."""
    kwargs = dict(kwargs)
    if env_id == "FrozenLake-v1":
        if "random_map_seed" in kwargs:
            size = kwargs.get("size", 8)
            text = f"FrozenLake random {size}x{size} map (seed {kwargs['random_map_seed']})"
        elif kwargs.get("desc") is not None:
            text = "FrozenLake, a given map"
        else:
            text = f"FrozenLake {kwargs.get('map_name', '4x4')}"
        return text + (" slippery" if kwargs.get("is_slippery") else "")
    if env_id == "CliffWalking-v1":
        return "CliffWalking" + (" slippery" if kwargs.get("is_slippery") else "")
    return env_id


# --- over episodes ------------------------------------------------------------------------

def converged_by_episode(runs: pd.DataFrame, by=GROUP) -> pd.DataFrame:
    """Per group and episode: the share of its runs converged by then (:func:`with_convergence`;
    a run that never converges is never counted)."""
    runs = with_convergence(runs)
    frames = []
    for key, group in runs.groupby(list(by), sort=False):
        key = key if isinstance(key, tuple) else (key,)
        episodes = int(group["episodes"].iloc[0])
        conv = group["convergence"].to_numpy(dtype=float)
        grid = np.arange(1, episodes + 1)
        share = (conv[None, :] <= grid[:, None]).mean(axis=1)  # NaN <= e is False
        frame = pd.DataFrame({"episode": grid, "share_converged": share, "runs": len(group)})
        for name, value in reversed(list(zip(by, key))):
            frame.insert(0, name, value)
        frames.append(frame)
    return pd.concat(frames, ignore_index=True)


def cumulative(runs: pd.DataFrame, column: str) -> pd.DataFrame:
    """``runs`` with ``episode_<column>_so_far``: the running sum of ``episode_<column>``."""
    out = runs.copy()
    out[f"episode_{column}_so_far"] = [np.cumsum(np.asarray(v, dtype=float))
                                       for v in out[f"episode_{column}"]]
    return out


def success_spread(runs: pd.DataFrame, window: int = 100, by=GROUP) -> pd.DataFrame:
    """Per group, over the last ``window`` episodes: the mean share of greedy runs reaching a
    goal; how much one seed's share moves from episode to episode (its standard deviation over
    the window, averaged over seeds); and how much it would move from the greedy runs' chance
    alone if the seed's success probability stayed at its mean over the window (the binomial
    sqrt(p (1 - p) / K), K greedy runs per episode, averaged over seeds). A spread well above
    the binomial one means the greedy policy itself changes from episode to episode."""
    rows = []
    for key, group in runs.groupby(list(by), sort=False):
        key = key if isinstance(key, tuple) else (key,)
        values = episode_matrix(group, "greedy_success")
        if not 1 <= window <= values.shape[1]:
            raise ValueError(f"window must be in 1..{values.shape[1]}, got {window}")
        late = values[:, -window:]
        p = late.mean(axis=1)
        k = int(group["greedy_rollouts"].iloc[0])
        rows.append({
            **dict(zip(by, key)),
            "greedy_rollouts": k,
            "window": window,
            "late_success_mean": float(p.mean()),
            "late_success_median": float(np.median(p)),
            "seed_spread": float(late.std(axis=1).mean()),
            "binomial_spread": float(np.sqrt(p * (1 - p) / k).mean()),
            "final_success_mean": float(values[:, -1].mean()),
        })
    return pd.DataFrame(rows)


def late_success(runs: pd.DataFrame, window: int = 100) -> pd.Series:
    """Per run: the mean share of greedy runs reaching a goal over its last ``window`` episodes."""
    values = episode_matrix(runs, "greedy_success")
    return pd.Series(values[:, -window:].mean(axis=1), index=runs.index, name="late_success")


# --- one run's values along its last greedy path -------------------------------------------

def intended_distance_to_goal(world) -> np.ndarray:
    """Per state: the fewest actions into a goal along each move's first outcome (the intended
    move), never through a failure (-1 where no goal can be reached); the exact distance in a
    deterministic world. :func:`aql.world.grid.breadth_first` backwards from the states one
    action from a goal (at 1)."""
    from ..world.grid import breadth_first
    from ..world.transitions import INTO_FAIL, INTO_GOAL

    n_states = world.valid.shape[0]
    kind, next_state = world.kind[:, :, 0], world.next_state[:, :, 0]
    into_goal = np.flatnonzero((world.valid & (kind == INTO_GOAL)).any(axis=1)).tolist()
    states, actions = np.nonzero(world.valid & (kind != INTO_FAIL))
    moves_into = [[] for _ in range(n_states)]  # [s]: the states with a move into s
    for s, s_next in zip(states.tolist(), next_state[states, actions].tolist()):
        moves_into[s_next].append(s)
    search = breadth_first(n_states, into_goal, moves_into.__getitem__)
    distance = np.array(search.distance, dtype=np.int64)
    return np.where(distance >= 0, distance + 1, -1)


def greedy_values(q_normal: np.ndarray, q_fail: np.ndarray, world, path, action_names,
                  greedy_values: str = "total") -> pd.DataFrame:
    """For each distinct state of a greedy ``path`` (in order) and each valid action: QN, QF and
    QT = QN + QF, where the action leads (its first outcome), whether it is a failure, stays put
    (leads back to its state without failing) or is on a shortest path
    (:func:`intended_distance_to_goal` one less after it, or into the goal), and which action the
    greedy run takes there: argmax QT (``greedy_values`` 'total') or QN ('normal'), ties to the
    lowest number (METHOD.md #10)."""
    if greedy_values not in ("total", "normal"):
        raise ValueError(f"greedy_values must be 'total' or 'normal', got {greedy_values!r}")
    from ..world.transitions import INTO_FAIL, INTO_GOAL

    distance = intended_distance_to_goal(world)
    rows = []
    for s in dict.fromkeys(int(s) for s in path):
        valid = np.flatnonzero(world.valid[s])
        q_total = q_normal[s] + q_fail[s]
        by = q_total if greedy_values == "total" else q_normal[s]
        chosen = int(valid[np.argmax(by[valid])])
        for a in valid:
            s_next = int(world.next_state[s, a, 0])
            kind = world.kind[s, a, 0]
            shortest = bool(kind == INTO_GOAL) or (
                kind != INTO_FAIL and distance[s] > 0 and distance[s_next] == distance[s] - 1)
            rows.append({"state": s, "action": int(a), "action_name": action_names[a],
                         "next_state": s_next, "fails": bool(kind == INTO_FAIL),
                         "stays_put": s_next == s and kind != INTO_FAIL, "on_shortest_path": shortest,
                         "q_normal": float(q_normal[s, a]),
                         "q_fail": float(q_fail[s, a]), "q_total": float(q_total[a]),
                         "greedy": int(a) == chosen})
    return pd.DataFrame(rows)


# --- the verdict -----------------------------------------------------------------------------

def _episode(x) -> str:
    return "no median (fewer than half converge)" if np.isnan(x) else f"episode {x:.0f}"


def _share(x) -> str:
    return f"{100 * x:.0f}%"


def _p(x) -> str:
    return "no test (under 10 seeds differ)" if np.isnan(x) else f"p = {x:.1g}"


def _length(x) -> str:
    return "-" if np.isnan(x) else f"{x:.0f}"


def short_reading(reading: str) -> str:
    """A reading's METHOD.md questions, for a label: "METHOD.md #4 and #10 alternatives ..." -> "#4, #10 alt."."""
    numbers = re.findall(r"#\d+", reading)
    return (", ".join(numbers) + " alt.") if numbers else reading


def _listing(items) -> str:
    items = list(items)
    if not items:
        return "none"
    return items[0] if len(items) == 1 else ", ".join(items[:-1]) + " and " + items[-1]


def verdict(comp: pd.DataFrame, summary: pd.DataFrame, spread: pd.DataFrame, example: dict,
            paper: dict, floor_episode: int, default_reading: str = "default readings"):
    """The notebook's verdict from its own tables (:class:`aql.analysis.facts.Verdict`: the
    text and every number it quotes).

    ``comp``: :func:`comparison` with ``label`` (the world's name), ``carries_over``
    (:func:`carries_over`) and optionally ``env`` (the environment's id, for a summary per
    environment); ``summary``: :func:`world_summary` with ``label``, Q-learning's rows
    under ``default_reading`` (its runs are the same under every reading); ``spread``:
    :func:`success_spread` of the stochastic worlds; ``example``: per reading, one CliffWalking
    run of the accelerated algorithm along its last greedy path (``values`` from
    :func:`greedy_values`, ``end``, ``path``, ``seed``, and ``start_value``, the start's value on
    the shortest path); ``paper``: :data:`aql.analysis.convergence.PAPER`; ``floor_episode``: the
    first episode with tau = tau_min.
    """
    from .facts import Facts, Verdict

    f = Facts()
    readings = list(dict.fromkeys(comp["reading"]))
    if default_reading not in readings:
        raise ValueError(f"no rows of the reading {default_reading!r}")
    keys = {r: ("default" if r == default_reading else f"alt{i}") for i, r in enumerate(readings)}
    worlds = list(dict.fromkeys(comp["map"]))
    labels = dict(zip(comp["map"], comp["label"]))
    n = f.add("worlds", len(worlds), "worlds compared")
    f.add("seeds", int(comp["seeds"].min()), "seeds per world, reading and algorithm (the fewest)")
    episodes = f.add("episodes", int(summary["episodes"].max()), "training episodes per run")
    lines = []

    def row_of(world, algorithm, reading):
        here = summary[(summary["map"] == world) & (summary["algorithm"] == algorithm)]
        return here[here["reading"] == (default_reading if algorithm == "ql" else reading)].iloc[0]

    # Does it carry over: per reading, per world.
    def world_item(row, key):
        m = f"{row['map']}|{key}"
        ql = f.add(f"{m}|ql_median", row["ql_median"], f"{row['label']}, {row['reading']}: Q-learning's "
                   "median convergence episode (never = later than any; NaN: no median)")
        aql = f.add(f"{m}|aql_median", row["aql_median"], "the accelerated algorithm's")
        qc = f.add(f"{m}|ql_converged", row["ql_converged"], "share of Q-learning's runs that converge")
        ac = f.add(f"{m}|aql_converged", row["aql_converged"], "share of the accelerated runs that converge")
        af = f.add(f"{m}|aql_first", row["aql_first"], "share of seeds on which the accelerated run converges first")
        qf = f.add(f"{m}|ql_first", row["ql_first"], "share of seeds on which Q-learning's converges first")
        p = f.add(f"{m}|wilcoxon_p", row["wilcoxon_p"], "Wilcoxon signed-rank p of the paired differences")
        word = f.add(f"{m}|carries_over", row["carries_over"], "does the acceleration carry over")
        return (f"- {row['label']}: **{word}**. Q-learning {_episode(ql)}, {_share(qc)} of its runs "
                f"converging; accelerated {_episode(aql)}, {_share(ac)} converging. The accelerated run "
                f"converges first on {_share(af)} of the seeds, Q-learning's on {_share(qf)} ({_p(p)}).")

    if "env" in comp:
        summary_bits = []
        for env in dict.fromkeys(comp["env"]):
            e = comp[comp["env"] == env]
            n_env = f.add(f"{env}|worlds", int(e["map"].nunique()), f"{env}: worlds")
            bits = []
            for reading in readings:
                r = e[e["reading"] == reading]
                carried = r[r["carries_over"] == "yes"]
                k = f.add(f"{env}|{keys[reading]}|worlds_carried", len(carried),
                          f"{env}, {reading}: worlds where the acceleration carries over")
                name = "the default readings" if reading == default_reading else reading
                text = f"under {name} to {k} of {n_env}"
                if k:
                    gaps = [(row["label"], f.add(f"{row['map']}|{keys[reading]}|median_gap",
                                                 row["ql_median"] - row["aql_median"],
                                                 f"{row['label']}, {reading}: Q-learning's median convergence "
                                                 "episode minus the accelerated algorithm's"))
                            for _, row in carried.iterrows()]
                    text += " (" + "; ".join(f"{label}, median {gap:.0f} episodes earlier"
                                             for label, gap in gaps) + ")"
                bits.append(text)
            summary_bits.append(f"{env.split('-')[0]}: the acceleration carries over " + "; ".join(bits))
        lines.append("**In short.** " + ". ".join(summary_bits) + ". In detail:")

    for reading in readings:
        key = keys[reading]
        part = comp[comp["reading"] == reading]
        yes = f.add(f"{key}|worlds_carried", int((part["carries_over"] == "yes").sum()),
                    f"{reading}: worlds where the acceleration carries over")
        slower = f.add(f"{key}|worlds_slower", int((part["carries_over"] == "no, slower").sum()),
                       f"{reading}: worlds where the accelerated algorithm is slower")
        name = "METHOD.md's default readings" if reading == default_reading else reading
        head = (f"**Under {name} the acceleration does not carry over**" if yes == 0 else
                f"**Under {name} the acceleration carries over to {yes} of the {n} worlds**")
        lines.append(f"{head}: the accelerated algorithm converges first (its median earlier and the "
                     f"paired test over the same seeds at p < 0.05) in {yes} of {n}, and later in "
                     f"{slower}. Median convergence episodes, a run that never converges counting as "
                     "later than any:\n\n" + "\n".join(world_item(row, key) for _, row in part.iterrows()))

    # The paper's margin against ours; the temperature schedule.
    margin = f.add("paper_margin", paper["ql"]["convergence_episode"] - paper["aql"]["convergence_episode"],
                   "the paper's single run: episodes by which the accelerated algorithm converged first")
    best = comp.loc[comp["median_difference"].idxmax()]
    best_diff = f.add("largest_median_difference", best["median_difference"],
                      "the largest median paired difference ql - aql over worlds and readings")
    f.add("largest_median_difference_world", best["label"], "its world")
    f.add("largest_median_difference_reading", best["reading"], "its reading")
    deterministic = summary[(summary["greedy_rollouts"] == 1) & (summary["map"].str.startswith("frozen_lake"))
                            & summary["convergence_median"].notna()]
    low = f.add("lake_median_low", deterministic["convergence_median"].min(),
                "the earliest median convergence episode on the deterministic lakes (both algorithms, "
                "both readings, where there is a median)")
    high = f.add("lake_median_high", deterministic["convergence_median"].max(), "the latest")
    floor = f.add("tau_floor_episode", floor_episode, "the first episode with tau = tau_min")
    text = (f"**Nowhere near the paper's margin.** Its single run puts the accelerated algorithm "
            f"{margin} episodes ahead (episode {paper['aql']['convergence_episode']} against "
            f"{paper['ql']['convergence_episode']}). ")
    text += (f"Here the largest median paired difference in its favour is {best_diff:.1f} episodes "
             f"({best['label']}, {best['reading']}). " if best_diff > 0 else
             f"Here no world and reading has a median paired difference in its favour (the largest "
             f"is {best_diff:.1f}). ")
    text += (f"On the deterministic lakes every median convergence episode lies between {low:.0f} and "
             f"{high:.0f}, close to episode {floor}, from which tau = 1 (tau_max = 200 against rewards "
             "of 100): this suggests that the temperature schedule, more than either algorithm, sets "
             "when the greedy path settles (a reading of these numbers; tau_max is not varied here).")
    lines.append(text)

    # Final lengths against the shortest possible.
    parts = []
    for world in worlds:
        s = summary[summary["map"] == world]
        optimum = f.add(f"{world}|optimum", int(s["optimum"].iloc[0]),
                        f"{labels[world]}: fewest actions from the start into the goal")
        stochastic_world = bool((s["greedy_rollouts"] > 1).any())
        bits = []
        for algorithm, reading in [("ql", default_reading)] + [("aql", r) for r in readings]:
            row = row_of(world, algorithm, reading)
            key = f"{world}|{keys[reading]}|{algorithm}"
            med = f.add(f"{key}|final_length_median", row["final_length_median"],
                        f"{labels[world]}, {reading}, {algorithm}: median final length "
                        + ("(mean length of the last episode's successful greedy runs)" if stochastic_world
                           else "over the runs whose last greedy run reaches the goal"))
            at = f.add(f"{key}|final_at_optimum", int(row["final_at_optimum"]), "of them, at the optimum")
            runs_ = f.add(f"{key}|final_runs", int(row["final_runs"]), "runs with a final length")
            name = "Q-learning" if algorithm == "ql" else (
                "accelerated" if reading == default_reading else f"accelerated ({short_reading(reading)})")
            if runs_ == 0:
                bits.append(f"{name}: no run reaches the goal")
            elif stochastic_world:
                bits.append(f"{name} {_length(med)}")
            else:
                bits.append(f"{name} {_length(med)} ({at} of {runs_} at it)")
        parts.append(f"{labels[world]}, shortest {optimum}: " + ", ".join(bits))
    lines.append("**Final lengths against the shortest possible** (median over the runs whose last "
                 "greedy run reaches the goal; in the slippery lake, the mean length of the last "
                 "episode's successful greedy runs, against the fewest actions if no move slips): "
                 + "; ".join(parts) + ".")

    # The slippery lake.
    for world in dict.fromkeys(spread["map"]):
        sp = spread[spread["map"] == world].set_index(["algorithm", "reading"])
        for (algorithm, reading), row in sp.iterrows():
            if algorithm == "ql" and reading != default_reading:
                continue
            key = f"{world}|{keys[reading]}|{algorithm}"
            f.add(f"{key}|late_success_mean", row["late_success_mean"],
                  f"{labels[world]}, {reading}, {algorithm}: mean share of greedy runs reaching the goal "
                  f"over the last {row['window']} episodes")
            f.add(f"{key}|seed_spread", row["seed_spread"], "one seed's share: its standard deviation over them")
            f.add(f"{key}|binomial_spread", row["binomial_spread"], "what the greedy runs' chance alone gives")
        ql = sp.loc[("ql", default_reading)]
        window = f.add(f"{world}|window", int(ql["window"]), "episodes at the end averaged")
        k = f.add(f"{world}|greedy_rollouts", int(ql["greedy_rollouts"]), "greedy runs per episode")
        q = row_of(world, "ql", default_reading)
        conv_med = f.add(f"{world}|ql|converged_median", q["converged_median"],
                         "median convergence episode of Q-learning's runs that meet METHOD.md #21's rule")
        conv_share = f.add(f"{world}|ql|share_converged", q["share_converged"], "the share of its runs that do")
        others = ", ".join(
            f"{sp.loc[('aql', r), 'late_success_mean']:.2f} with the accelerated algorithm under "
            + ("the default readings" if r == default_reading else r)
            for r in readings if ("aql", r) in sp.index)
        lines.append(
            f"**{labels[world]}.** Over the last {window} episodes the greedy runs reach the goal "
            f"{ql['late_success_mean']:.2f} of the time with Q-learning, {others} (means over seeds). "
            f"One seed's share moves by {ql['seed_spread']:.2f} from episode to episode (Q-learning; "
            f"standard deviation), against {ql['binomial_spread']:.2f} from the chance of its {k} greedy "
            "runs alone: the greedy policy itself keeps changing, as the paper warned (\"high value of α "
            "might cause an oscillatory behavior for finding the optimal Q values in nondeterministic "
            "environment\"; α = 0.9 here). METHOD.md #21's rule (the share stays at or above 0.9 to the "
            f"end) is met by {_share(conv_share)} of Q-learning's runs, at median episode {conv_med:.0f} "
            f"of {episodes}: in this world it measures where a run happens to stand at the end, not when "
            "it learned.")

    # Failures while learning, and the first goal.
    fewer, fails, first = {}, {r: [] for r in readings}, {r: [] for r in readings}
    for reading in readings:
        count = 0
        for world in worlds:
            q, a = row_of(world, "ql", reading), row_of(world, "aql", reading)
            ql_f = f.once(f"{world}|ql|fail_moves_median", q["fail_moves_median"],
                          f"{labels[world]}: Q-learning's median number of moves into a fail state over "
                          f"the {episodes} episodes")
            aql_f = f.add(f"{world}|{keys[reading]}|aql|fail_moves_median", a["fail_moves_median"],
                          f"{labels[world]}, {reading}: the accelerated algorithm's")
            ql_g = f.once(f"{world}|ql|first_goal_median", q["first_goal_median"],
                          f"{labels[world]}: Q-learning's median first training episode reaching the goal")
            aql_g = f.add(f"{world}|{keys[reading]}|aql|first_goal_median", a["first_goal_median"],
                          f"{labels[world]}, {reading}: the accelerated algorithm's")
            count += int(aql_f < ql_f)
            fails[reading].append(f"{labels[world]} {aql_f:.0f} against {ql_f:.0f}")
            first[reading].append(f"{labels[world]} {_length(aql_g)} against {_length(ql_g)}")
        fewer[reading] = f.add(f"{keys[reading]}|worlds_fewer_fails", count,
                               f"{reading}: worlds where the accelerated algorithm's median fail moves are "
                               "below Q-learning's")
    alt = [r for r in readings if r != default_reading]
    if alt:
        c = comp[comp["reading"] == alt[0]].set_index("map")
        without = f.add(f"{keys[alt[0]]}|fewer_fails_not_faster", sum(
            int(row_of(w, "aql", alt[0])["fail_moves_median"] < row_of(w, "ql", alt[0])["fail_moves_median"]
                and c.loc[w, "carries_over"] != "yes") for w in worlds),
            f"{alt[0]}: worlds where the accelerated algorithm falls less but does not converge first")
        d = summary[(summary["reading"] == default_reading) & (summary["algorithm"] == "aql")]
        worst = d.loc[d["fail_moves_median"].idxmax()]
        lines.append(
            f"**Failures while learning.** Under {alt[0]} the accelerated algorithm's median number of "
            f"moves into a fail state over the {episodes} episodes is below Q-learning's in "
            f"{fewer[alt[0]]} of {n} worlds (" + "; ".join(fails[alt[0]]) + "), and the median first training "
            "episode to reach the goal is, accelerated against Q-learning: " + "; ".join(first[alt[0]]) + ". "
            + "".join(f"Under {r}: fewer in {fewer[r]} of {n} (" + "; ".join(fails[r]) + "). " for r in alt[1:])
            + "Under "
            f"the default readings its median fail moves are below Q-learning's in {fewer[default_reading]} "
            f"of {n}, and on {worst['label']} its median is "
            f"{f[worst['map'] + '|default|aql|fail_moves_median']:.0f}."
            + (f" In {without} of the worlds where it falls less under {alt[0]}, it does not converge "
               "sooner." if without else ""))

    # CliffWalking, one run's values.
    for reading, ex in example.items():
        values, key = ex["values"], f"cliff_example|{keys[reading]}"
        seed = f.once("cliff_example|seed", ex["seed"], "the CliffWalking run shown")
        end = f.add(f"{key}|end", ex["end"], f"{reading}: how its last greedy run ends")
        path = f.add(f"{key}|path", " ".join(str(s) for s in ex["path"]), "the states it visits")
        last = values[values["state"] == ex["path"][-1]]
        chosen = last[last["greedy"]].iloc[0]
        top = last.loc[last["q_normal"].idxmax()]
        f.add(f"{key}|state", int(chosen["state"]), "the state where it stops")
        f.add(f"{key}|chosen", chosen["action_name"], "the move the greedy run takes there")
        f.add(f"{key}|chosen_q_normal", chosen["q_normal"], "its QN")
        f.add(f"{key}|chosen_q_fail", chosen["q_fail"], "its QF")
        f.add(f"{key}|chosen_q_total", chosen["q_total"], "its QT")
        f.add(f"{key}|top_qn_action", top["action_name"], "the move with the largest QN there")
        f.add(f"{key}|top_q_normal", top["q_normal"], "its QN")
        f.add(f"{key}|top_q_fail", top["q_fail"], "its QF")
        f.add(f"{key}|top_q_total", top["q_total"], "its QT")
        f.add(f"{key}|top_on_shortest_path", bool(top["on_shortest_path"]),
              "is that move on a shortest path to the goal")
        start_value = f.once("cliff_example|start_value", ex["start_value"],
                             "the start's value along the shortest path (13 steps of -1, discounted)")
        what = ("a move into the cliff" if top["fails"] else "a move that stays put" if top["stays_put"]
                else f"the move to {int(top['next_state'])}"
                + (", on a shortest path" if top["on_shortest_path"] else ""))
        chosen_what = ("stays put" if chosen["stays_put"] else "steps into the cliff" if chosen["fails"]
                       else f"moves to {int(chosen['next_state'])}")
        sentence = (f"Seed {seed}, {reading}: the last greedy run ({path}) ends in a {end} at state "
                    f"{int(chosen['state'])}. There the move with the largest QN is {top['action_name']} "
                    f"({what}): QN {top['q_normal']:.2f}, QF {top['q_fail']:.2f}, QT {top['q_total']:.2f}; "
                    f"the greedy run takes {chosen['action_name']} (QN {chosen['q_normal']:.2f}, QF "
                    f"{chosen['q_fail']:.2f}, QT {chosen['q_total']:.2f}), which {chosen_what}.")
        if top["fails"] and top["q_normal"] == 0.0:
            sentence += (" Table II updates QN only on moves that do not fail, so the cliff move keeps its "
                         "initial 0, while every move that does not fail is below 0 once taken, each "
                         f"step costing 1 (the start is worth {start_value:.2f} along the shortest path); "
                         "eq. (1)'s max over the next moves then carries that 0 into the values around it.")
        elif not top["fails"] and top["q_fail"] < chosen["q_fail"]:
            qf_gap = f.add(f"{key}|qf_gap", chosen["q_fail"] - top["q_fail"],
                           "how much lower the top-QN move's QF is than the taken move's")
            qn_gap = f.add(f"{key}|qn_gap", top["q_normal"] - chosen["q_normal"],
                           "how much higher its QN is")
            sentence += (f" The blame on {top['action_name']} puts its QF {qf_gap:.2f} below "
                         f"{chosen['action_name']}'s, more than the {qn_gap:.2f} by which its QN is "
                         "higher: where a step costs 1, the fail value tau ln(1 - pF) of a move beside "
                         "the cliff can outweigh what a step is worth, even at tau = 1.")
        lines.append(("**Why CliffWalking defeats it.** " if reading == default_reading else "") + sentence)
    return Verdict("\n\n".join(lines), f.table())
