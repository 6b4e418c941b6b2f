"""The nondeterministic world (METHOD.md #19-#21): what a sweep's store says, condensed, and what
the world itself allows.

The paper leaves "verifying the proposed algorithm in nondeterministic
environment" as further work, and remarks that "high value of alpha might
cause an oscillatory behavior for finding the optimal Q values" there. A
sweep with slips (``data/sweeps/stochastic.yaml``) records, per episode, the
share of the K greedy runs from S that reach a goal (``greedy_success``),
their mean length (``greedy_mean_steps``) and QN of the tracked pairs
(``tracked_q``). From its store this module writes three small tables:

- :func:`curves`: per grid point and episode, the mean over seeds of the
  greedy success share and of the mean length (the learning curves);
- :func:`measures`: per run, numbers read from its episodes (mean success
  over all episodes, over the late ones, the late mean length, and the
  oscillation measures of :func:`late_q` and :func:`policy_variance`);
- :func:`examples`: per-episode QN of the tracked pairs of one seed.

It also computes, from a world's transition table, the references a learner
is compared with: the largest probability any policy has of reaching a goal
from S before a fail state (:func:`success_probability`), and the optimal Q
values of the paper's rewards with its gamma (:func:`optimal_q`), with the
success probability of the greedy policy over them.

Command line (the study's Makefile target)::

    python -m aql.analysis.stochastic curves STORE OUT.parquet
    python -m aql.analysis.stochastic measures STORE OUT.parquet [--late 100]
    python -m aql.analysis.stochastic examples STORE OUT.parquet [--seed 0] [--map NAME]

Each reads the store with :func:`aql.runs.engine.open_sweep` and the spec its
manifest recorded (``--spec FILE`` to give another).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np
import pandas as pd

from ..world.transitions import INTO_FAIL, INTO_GOAL
from .summaries import convergence_or_never, median_or_never

# The columns that say which grid point a row belongs to (a subset of the sweep's identity).
POINT_COLUMNS = ("map", "family", "reading", "algorithm", "slip", "slip_model", "alpha",
                 "fail_ends_episode", "q_normal_on_fail", "greedy_rollouts", "episodes")
# A world: map, slip and slip model (p = 0 is one world whatever the model).
WORLD_COLUMNS = ("map", "slip", "slip_model")
LATE_EPISODES = 100  # the late window: tau is at its floor from episode 200 of 500 on


# --- the world's own references ----------------------------------------------------------------

def outcome_probabilities(world) -> np.ndarray:
    """``[s, a, k]``: the probability of outcome ``k`` of action ``a`` in ``s`` (0 past the last)."""
    cum = np.asarray(world.cum_prob, dtype=float)
    probability = np.diff(cum, axis=2, prepend=0.0)
    k = np.arange(cum.shape[2])[None, None, :]
    return np.where(k < np.asarray(world.n_outcomes)[:, :, None], probability, 0.0)


def success_probability(world, policy=None, horizon: int = 1000,
                        tolerance: float = 1e-13) -> np.ndarray:
    """Per state: the probability of entering a goal before any fail state within ``horizon``
    moves, following ``policy`` (an action per state) or, if None, the best policy for it.

    This is what the share of greedy runs reaching a goal estimates when the greedy run follows
    that policy (a greedy run stops at a fail state, and at ``greedy_cap`` moves: METHOD.md #11).
    Backward induction over the moves left; it stops early once no value moves by
    ``tolerance`` (the values only rise with the moves left).
    """
    probability = outcome_probabilities(world)
    goal = world.kind == INTO_GOAL
    fail = world.kind == INTO_FAIL
    states = np.arange(world.valid.shape[0])
    value = np.zeros(len(states))
    for _ in range(int(horizon)):
        go_on = np.where(goal, 1.0, np.where(fail, 0.0, value[world.next_state]))
        q = (probability * go_on).sum(axis=2)
        if policy is None:
            new = np.where(world.valid, q, -1.0).max(axis=1)
        else:
            new = q[states, np.asarray(policy)]
        done = np.max(np.abs(new - value)) < tolerance
        value = new
        if done:
            break
    return value


def optimal_q(world, gamma: float = 0.9, fail_terminal: bool = True, tolerance: float = 1e-12,
              max_iterations: int = 100_000) -> np.ndarray:
    """Q* of the world's rewards (eq. (1)'s fixed point) by value iteration; invalid actions NaN.

    A move into a goal ends the episode; a move into a fail state ends it if ``fail_terminal``
    (METHOD.md #3's default), else the agent goes on from the fail cell it entered.
    """
    probability = outcome_probabilities(world)
    ends = (world.kind == INTO_GOAL) | ((world.kind == INTO_FAIL) & bool(fail_terminal))
    value = np.zeros(world.valid.shape[0])
    for _ in range(int(max_iterations)):
        q = (probability * (world.reward + gamma * np.where(ends, 0.0, value[world.next_state]))).sum(axis=2)
        new = np.where(world.valid, q, -np.inf).max(axis=1)
        done = np.max(np.abs(new - value)) < tolerance
        value = new
        if done:
            break
    return np.where(world.valid, q, np.nan)


def target_sd(world, q: np.ndarray, gamma: float = 0.9, fail_terminal: bool = True) -> np.ndarray:
    """``[s, a]``: the standard deviation, over the move's outcomes, of eq. (1)'s target
    r + gamma max_a' Q(s', a') at the values ``q`` (0 at a terminal next state), NaN for invalid
    actions. At Q* it is how far one update's target scatters around Q*(s, a): 0 in a
    deterministic world, and the source of the oscillation a large alpha passes on to QN."""
    probability = outcome_probabilities(world)
    ends = (world.kind == INTO_GOAL) | ((world.kind == INTO_FAIL) & bool(fail_terminal))
    value = np.nanmax(np.where(np.isnan(q), -np.inf, q), axis=1)
    target = world.reward + gamma * np.where(ends, 0.0, value[world.next_state])
    mean = (probability * target).sum(axis=2)
    variance = (probability * (target - mean[:, :, None]) ** 2).sum(axis=2)
    return np.where(world.valid, np.sqrt(np.maximum(variance, 0.0)), np.nan)


def greedy_policy(q: np.ndarray) -> np.ndarray:
    """Per state, the action of largest Q among the valid ones (NaN: invalid), ties to the lowest
    action number (METHOD.md #10's default)."""
    return np.argmax(np.where(np.isnan(q), -np.inf, q), axis=1)


def world_references(sources, worlds, gamma: float = 0.9, horizon: int = 1000,
                     pairs=()) -> pd.DataFrame:
    """Per map of ``sources`` (MapSource) and world ``(slip, slip_model)`` of ``worlds``: the best
    success probability from S of any policy, that of the greedy policy over Q* (with a fail
    state ending the episode, and without: METHOD.md #3), and Q* of each of ``pairs`` (paper
    numbering), with whether the pair's intended move enters a goal, the probability that the
    move ends in a fail state and the spread of its update target at Q* (:func:`target_sd`)."""
    from ..world.grid import action_index, state_index
    from ..world.transitions import build_world

    rows = []
    for source in sources:
        grid = source.grid()
        for slip, model in worlds:
            world = build_world(grid, float(slip), model)
            row = {"map": source.name, "slip": float(slip), "slip_model": model,
                   "best_success": float(success_probability(world, None, horizon)[world.start])}
            for terminal, label in ((True, "q_star_success"), (False, "q_star_success_fail_goes_on")):
                q = optimal_q(world, gamma, terminal)
                row[label] = float(success_probability(world, greedy_policy(q), horizon)[world.start])
                if terminal:
                    q_terminal = q
            spread = target_sd(world, q_terminal, gamma)
            probability = outcome_probabilities(world)
            for s, a in pairs:
                si, ai = state_index(s, grid.n_states), action_index(a)
                row[f"q_star_{s}_{a}"] = float(q_terminal[si, ai])
                row[f"into_goal_{s}_{a}"] = bool(world.kind[si, ai, 0] == INTO_GOAL)
                row[f"p_fail_{s}_{a}"] = float(probability[si, ai][world.kind[si, ai] == INTO_FAIL].sum())
                row[f"target_sd_{s}_{a}"] = float(spread[si, ai])
            rows.append(row)
    return pd.DataFrame(rows)


# --- per run: numbers read from its episodes ---------------------------------------------------

def late_success(success: np.ndarray, late: int = LATE_EPISODES) -> float:
    """The mean greedy success share over the last ``late`` episodes."""
    return float(np.mean(np.asarray(success, dtype=float)[-late:]))


def late_mean_steps(success: np.ndarray, mean_steps: np.ndarray, late: int = LATE_EPISODES) -> float:
    """The mean length of every greedy run of the last ``late`` episodes that reached a goal: each
    episode's mean length weighted by its share of successes; NaN if none did."""
    share = np.asarray(success, dtype=float)[-late:]
    steps = np.asarray(mean_steps, dtype=float)[-late:]
    if not (share > 0).any():
        return float("nan")
    weights = np.where(share > 0, share, 0.0)
    return float(np.sum(weights * np.where(share > 0, steps, 0.0)) / np.sum(weights))


def policy_variance(success: np.ndarray, rollouts: int, late: int = LATE_EPISODES) -> float:
    """How much the greedy policy's own success probability varies from one late episode to the
    next, with the noise of drawing only ``rollouts`` greedy runs per episode taken out.

    Episode e's share x_e of K successes estimates the policy's probability p_e, with
    Var(x_e | p_e) = p_e (1 - p_e) / K. Over the window, E[var(x)] is close to
    var(p) (1 - 1/K) + m (1 - m) / K with m the mean, so var(p) is estimated by
    (var(x) - m (1 - m) / K) / (1 - 1/K) (sample variance, ddof = 1). A fixed
    policy gives about 0 (it can come out below 0: average it over runs, do not
    clip it); a policy that flips between succeeding and failing gives up to 0.25.
    With K = 1 the share is all there is and the estimate is undefined (NaN).
    """
    x = np.asarray(success, dtype=float)[-late:]
    if rollouts < 2 or len(x) < 2:
        return float("nan")
    m = float(np.mean(x))
    return float((np.var(x, ddof=1) - m * (1.0 - m) / rollouts) / (1.0 - 1.0 / rollouts))


def late_q(q: np.ndarray, late: int = LATE_EPISODES) -> dict:
    """The oscillation of one pair's QN, from its value after each episode (``tracked_q``), over
    the last ``late`` episodes: ``movement`` the mean |QN_e - QN_(e-1)| over those episodes (0 for
    a value that has settled; the step into the window's first episode counts), ``moved`` the
    share of them in which QN changed, ``step`` the mean |change| over the episodes in which it
    changed (NaN if it never did: the size of a swing, whatever how often the pair is taken),
    ``mean`` and ``sd`` (ddof = 0) of QN over them."""
    q = np.asarray(q, dtype=float)
    window = q[-(late + 1):]
    steps = np.abs(np.diff(window))
    changed = steps > 0
    late_values = q[-late:]
    return {"movement": float(steps.mean()), "moved": float(changed.mean()),
            "step": float(steps[changed].mean()) if changed.any() else float("nan"),
            "mean": float(late_values.mean()), "sd": float(late_values.std())}


def run_measures(success: np.ndarray, mean_steps: np.ndarray, tracked: dict, rollouts: int,
                 late: int = LATE_EPISODES) -> dict:
    """Every per-run measure of :func:`measures` for one run (``tracked``: column name ->
    per-episode QN, e.g. ``{"q_394_1": array}``)."""
    row = {
        "mean_success": float(np.mean(np.asarray(success, dtype=float))),
        "late_success": late_success(success, late),
        "late_mean_steps": late_mean_steps(success, mean_steps, late),
        "policy_variance": policy_variance(success, rollouts, late),
    }
    for name, values in tracked.items():
        for key, value in late_q(values, late).items():
            row[f"{name}_{key}"] = value
    return row


# --- from a sweep's store ----------------------------------------------------------------------

def _matrix(column) -> np.ndarray:
    """A list column of equal-length arrays (pyarrow) as a 2-D float array [run, episode]."""
    values = column.combine_chunks()
    n = len(values)
    flat = values.flatten().to_numpy(zero_copy_only=False).astype(float)
    return flat.reshape(n, -1) if n else np.zeros((0, 0))


def _one_world(point) -> bool:
    """False for the grid points that repeat the world p = 0 under the second slip model."""
    return not (point.config.slip == 0.0 and point.config.slip_model != "uniform")


def _point_identity(sweep, point) -> dict:
    identity = sweep.identity(point)
    return {name: identity[name] for name in POINT_COLUMNS}


def curves(sweep) -> pd.DataFrame:
    """Per grid point and episode: the runs, the mean over seeds of the greedy success share
    (``success_mean``, with its standard deviation over seeds ``success_sd``), the mean over the
    seeds with a success that episode of their mean length (``steps_mean``) and how many those
    are (``steps_runs``). p = 0 is kept once (slip_model 'uniform')."""
    frames = []
    wanted = ["episode_greedy_success", "episode_greedy_mean_steps"]
    for point, table in sweep.point_tables(wanted):
        if not _one_world(point):
            continue
        success = _matrix(table.column("episode_greedy_success"))
        steps = _matrix(table.column("episode_greedy_mean_steps"))
        frames.append(curve_frame(_point_identity(sweep, point), success, steps))
    return pd.concat(frames, ignore_index=True)


def curve_frame(identity: dict, success: np.ndarray, steps: np.ndarray) -> pd.DataFrame:
    """The rows of :func:`curves` for one point from its [run, episode] arrays."""
    runs, n_episodes = success.shape
    has = ~np.isnan(steps)
    counts = has.sum(axis=0)
    with np.errstate(invalid="ignore"):
        steps_mean = np.where(counts > 0, np.where(has, steps, 0.0).sum(axis=0) / np.maximum(counts, 1),
                              np.nan)
    frame = pd.DataFrame({
        "episode": np.arange(1, n_episodes + 1, dtype=np.int32),
        "runs": np.full(n_episodes, runs, dtype=np.int32),
        "success_mean": success.mean(axis=0).astype(np.float32),
        "success_sd": (success.std(axis=0, ddof=1) if runs > 1
                       else np.zeros(n_episodes)).astype(np.float32),
        "steps_mean": steps_mean.astype(np.float32),
        "steps_runs": counts.astype(np.int32),
    })
    for i, (name, value) in enumerate(identity.items()):
        frame.insert(i, name, value)
    return frame


def measures(sweep, late: int = LATE_EPISODES) -> pd.DataFrame:
    """One row per run (identity columns, seed and the late window first): :func:`run_measures`
    of its episodes, for every tracked pair recorded. p = 0 is kept once (slip_model 'uniform')."""
    rows = []
    for point, table in sweep.point_tables():
        if not _one_world(point):
            continue
        identity = _point_identity(sweep, point)
        success = _matrix(table.column("episode_greedy_success"))
        steps = _matrix(table.column("episode_greedy_mean_steps"))
        tracked = {name.removeprefix("episode_"): _matrix(table.column(name))
                   for name in table.column_names if name.startswith("episode_q_")}
        seeds = table.column("seed").to_numpy()
        for i, seed in enumerate(seeds):
            row = {**identity, "seed": int(seed), "late_episodes": int(late)}
            row.update(run_measures(success[i], steps[i], {n: v[i] for n, v in tracked.items()},
                                    int(point.config.greedy_rollouts), late))
            rows.append(row)
    return pd.DataFrame(rows)


def examples(sweep, seed: int = 0, map_name: str | None = None) -> pd.DataFrame:
    """Per episode, for one seed of every grid point (of one map, if given): QN of every tracked
    pair and the greedy success share. p = 0 is kept once."""
    frames = []
    for point, table in sweep.point_tables():
        if not _one_world(point) or (map_name is not None and point.source.name != map_name):
            continue
        seeds = table.column("seed").to_numpy()
        hits = np.flatnonzero(seeds == seed)
        if not hits.size:
            continue
        i = int(hits[0])
        columns = {"episode": None}
        for name in table.column_names:
            if name == "episode_greedy_success" or name.startswith("episode_q_"):
                columns[name.removeprefix("episode_")] = np.asarray(
                    table.column(name)[i].as_py(), dtype=float)
        n = len(columns["greedy_success"])
        columns["episode"] = np.arange(1, n + 1, dtype=np.int32)
        frame = pd.DataFrame(columns)
        identity = {**_point_identity(sweep, point), "seed": int(seed)}
        for j, (name, value) in enumerate(identity.items()):
            frame.insert(j, name, value)
        frames.append(frame)
    if not frames:
        raise ValueError(f"no run of seed {seed}" + (f" on map {map_name!r}" if map_name else ""))
    return pd.concat(frames, ignore_index=True)


# --- summaries for the notebook ----------------------------------------------------------------

def convergence_table(runs: pd.DataFrame, by) -> pd.DataFrame:
    """Per group of ``by``, from the per-run table (METHOD.md #21): runs, the share converging
    (greedy success share at or above 0.9 from some episode to the end), the median convergence
    episode with a run that never converges counting as later than any (NaN: 'never'), the
    median over the runs that converge, the mean final success share, and the median final mean
    length over the runs whose last episode had a success."""
    rows = []
    for key, group in runs.groupby(list(by), sort=False, dropna=False):
        key = key if isinstance(key, tuple) else (key,)
        episodes = int(group["episodes"].iloc[0])
        converged = group["convergence_success"].dropna()
        reached = group["final_mean_steps"].dropna()
        rows.append({
            **dict(zip(by, key)),
            "runs": len(group),
            "share_converged": len(converged) / len(group),
            "convergence_median": median_or_never(convergence_or_never(group, "convergence_success"),
                                                  episodes),
            "converged_median": float(converged.median()) if len(converged) else float("nan"),
            "final_success": float(group["final_success"].mean()),
            "final_mean_steps_median": float(reached.median()) if len(reached) else float("nan"),
        })
    return pd.DataFrame(rows)


def paired_difference(ql: np.ndarray, aql: np.ndarray, resamples: int = 2000, seed: int = 0,
                      confidence: float = 0.95) -> tuple[float, float, float]:
    """The mean of ``aql - ql`` over paired runs (the same seeds, so the same random streams) and
    its bootstrap percentile interval: (mean, low, high), resampling the pairs with ``seed``."""
    d = np.asarray(aql, dtype=float) - np.asarray(ql, dtype=float)
    if len(d) == 0:
        return float("nan"), float("nan"), float("nan")
    mean = float(d.mean())
    if len(d) < 2 or np.all(d == d[0]):
        return mean, mean, mean
    rng = np.random.default_rng(seed)
    means = d[rng.integers(0, len(d), size=(resamples, len(d)))].mean(axis=1)
    tail = (1.0 - confidence) / 2.0
    low, high = np.quantile(means, [tail, 1.0 - tail])
    return mean, float(low), float(high)


def acceleration(measures_table: pd.DataFrame, by, column: str = "mean_success",
                 resamples: int = 2000, seed: int = 0, margin: float = 0.0) -> pd.DataFrame:
    """Per group of ``by`` (a cell: map, world, reading, ...): the accelerated algorithm against
    Q-learning on the same seeds. ``column`` per run (default: the mean greedy success share over
    all episodes, the area under the learning curve: higher means a working greedy policy
    earlier or more often); both means, the paired difference aql - ql with its bootstrap
    interval, the share of seeds on which aql is higher, and ``better``: 'aql' or 'ql' when the
    interval excludes 0 and the difference is at least ``margin`` in size, else 'neither'."""
    rows = []
    for key, group in measures_table.groupby(list(by), sort=False, dropna=False):
        key = key if isinstance(key, tuple) else (key,)
        wide = group.pivot_table(index="seed", columns="algorithm", values=column, aggfunc="first")
        if not {"ql", "aql"} <= set(wide.columns):
            continue
        wide = wide[["ql", "aql"]].dropna()
        mean, low, high = paired_difference(wide["ql"].to_numpy(), wide["aql"].to_numpy(),
                                            resamples, seed)
        better = ("aql" if low > 0 and mean >= margin else
                  "ql" if high < 0 and -mean >= margin else "neither")
        rows.append({**dict(zip(by, key)), "seeds": len(wide),
                     "ql": float(wide["ql"].mean()), "aql": float(wide["aql"].mean()),
                     "difference": mean, "low": low, "high": high,
                     "aql_higher": float((wide["aql"] > wide["ql"]).mean()), "better": better})
    return pd.DataFrame(rows)


def oscillation_table(measures_table: pd.DataFrame, references: pd.DataFrame, pair: str,
                      by=("map", "slip", "slip_model", "algorithm", "alpha")) -> pd.DataFrame:
    """Per group of ``by``: the late oscillation of QN of ``pair`` (e.g. 'q_394_1') beside its
    optimal value Q*: mean over runs of the movement, of the share of late episodes it moved,
    of its sd; the mean step over the runs in which it moved (``step``, with their number
    ``step_runs``); the mean of its late mean, the bias (that minus Q*), the root-mean-square
    distance from Q* (sqrt of bias squared plus sd squared, per run, then averaged), and the
    policy's variance (:func:`policy_variance`) and late success; beside them, from
    ``references``, the probability that the pair's move ends in a fail state (``p_fail``), the
    spread of its update target at Q* (``target_sd``) and the sd QN settles to under eq. (1) with
    that spread (``sd_expected``, :func:`smoothed_sd`)."""
    star = f"q_star_{pair.removeprefix('q_')}"
    spread = f"target_sd_{pair.removeprefix('q_')}"
    fail = f"p_fail_{pair.removeprefix('q_')}"
    table = measures_table.merge(references[["map", "slip", "slip_model", star, spread, fail]],
                                 on=["map", "slip", "slip_model"], how="left")
    rows = []
    for key, group in table.groupby(list(by), sort=False, dropna=False):
        key = key if isinstance(key, tuple) else (key,)
        bias = group[f"{pair}_mean"] - group[star]
        rms = np.sqrt(bias**2 + group[f"{pair}_sd"] ** 2)
        alpha = group["alpha"].iloc[0]
        sigma = float(group[spread].iloc[0])
        rows.append({**dict(zip(by, key)), "runs": len(group), "q_star": float(group[star].iloc[0]),
                     "p_fail": float(group[fail].iloc[0]),
                     "target_sd": sigma, "sd_expected": smoothed_sd(sigma, alpha),
                     "movement": float(group[f"{pair}_movement"].mean()),
                     "moved": float(group[f"{pair}_moved"].mean()),
                     "step": float(group[f"{pair}_step"].mean()) if group[f"{pair}_step"].notna().any()
                     else float("nan"),
                     "step_runs": int(group[f"{pair}_step"].notna().sum()),
                     "sd": float(group[f"{pair}_sd"].mean()),
                     "late_mean": float(group[f"{pair}_mean"].mean()),
                     "bias": float(bias.mean()), "rms_from_q_star": float(rms.mean()),
                     "policy_variance": float(group["policy_variance"].mean()),
                     "late_success": float(group["late_success"].mean())})
    return pd.DataFrame(rows)


def smoothed_sd(target_sd: float, alpha: float) -> float:
    """The standard deviation QN settles to when eq. (1) updates it again and again with
    independent targets of standard deviation ``target_sd``: Q <- (1 - alpha) Q + alpha T gives
    Var Q = alpha^2 Var T / (1 - (1 - alpha)^2) = alpha Var T / (2 - alpha)."""
    return float(target_sd * math.sqrt(alpha / (2.0 - alpha)))


def trend(values) -> str:
    """'rises', 'falls' or 'mixed' for a sequence (e.g. a measure at alpha 0.1, 0.5, 0.9)."""
    d = np.diff(np.asarray(values, dtype=float))
    if len(d) and np.all(d > 0):
        return "rises"
    if len(d) and np.all(d < 0):
        return "falls"
    return "mixed"


# --- the verdict --------------------------------------------------------------------------------

IN_USE = 0.05  # a pair "in use" late: changed in at least this share of the late episodes, at every alpha
NEVER_REACHES = 0.05  # a greedy policy over Q* that reaches a goal with less than this probability


def _world_text(slip: float, model: str) -> str:
    return "p = 0" if slip == 0.0 else f"{model} p = {slip:g}"


def _names(items) -> str:
    items = list(items)
    if not items:
        return "none"
    return items[0] if len(items) == 1 else ", ".join(items[:-1]) + " and " + items[-1]


def _plural(n: int, word: str) -> str:
    return f"{n} {word}" if n == 1 else f"{n} {word}s"


def _key(text: str) -> str:
    return "".join(c if c.isalnum() else "_" for c in text.lower()).strip("_").replace("__", "_")


def favoured_verdict(acceleration_table: pd.DataFrame, convergence: pd.DataFrame, maps, worlds,
                     reading: str, default: str, paper_map: str, margin: float = 0.0):
    """The verdict's part on the reading the inference favours (``reading``), from the study
    ``data/sweeps/stochastic_favoured.yaml``: where the accelerated algorithm under it is ahead of
    Q-learning on the same seeds (:func:`acceleration`'s ``better``), against the accelerated
    algorithm under ``default``; and the same in the paper's most probable world, ``paper_map``
    under ``reading``. Returns (paragraphs, :class:`aql.analysis.verdicts.Facts`)."""
    from .verdicts import Facts

    f = Facts()
    noisy = [w for w in worlds if w[0] > 0.0]
    n_cells = f.add("favoured|noisy_cells", len(maps) * len(noisy), "map-world cells with slips of that study")
    counts = {}
    for name in (reading, default):
        k = "favoured" if name == reading else "default"
        a = acceleration_table[acceleration_table["reading"] == name]
        det, rest = a[a["slip"] == 0.0], a[a["slip"] > 0.0]
        counts[k] = {
            "p0_aql": f.add(f"favoured|{k}|p0_aql_maps", _names(det[det["better"] == "aql"]["map"].tolist()),
                            f"{name}: maps where aql is ahead at p = 0"),
            "p0_aql_n": f.add(f"favoured|{k}|p0_aql_count", int((det["better"] == "aql").sum()),
                              f"{name}: how many"),
            "aql": f.add(f"favoured|{k}|noisy_aql", int((rest["better"] == "aql").sum()),
                         f"{name}: noisy cells where aql is ahead"),
            "ql": f.add(f"favoured|{k}|noisy_ql", int((rest["better"] == "ql").sum()),
                        f"{name}: noisy cells where ql is ahead"),
        }
    fav, dflt = counts["favoured"], counts["default"]
    lines = [f"**Under the reading the inference favours** ({reading}; data/sweeps/stochastic_favoured.yaml, "
             f"{len(maps)} maps): at p = 0 the accelerated algorithm is ahead on {fav['p0_aql_n']} of {len(maps)} "
             f"maps ({fav['p0_aql']}); with slips it is ahead in {fav['aql']} of the {n_cells} cells and "
             f"Q-learning in {fav['ql']}. Under the default readings, on the same maps and seeds: "
             f"{dflt['p0_aql_n']} of {len(maps)} at p = 0; with slips {dflt['aql']} and {dflt['ql']}."]
    here = acceleration_table[(acceleration_table["reading"] == reading) & (acceleration_table["map"] == paper_map)]
    conv = convergence[(convergence["reading"] == reading) & (convergence["map"] == paper_map)]
    if len(here):
        bits = []
        for p, model in worlds:
            row = here[(here["slip"] == p) & (here["slip_model"] == model)]
            if not len(row):
                continue
            row = row.iloc[0]
            key = f"favoured|paper_world|{_key(_world_text(p, model))}"
            d = f.add(f"{key}|difference", round(float(row["difference"]), 3),
                      f"{paper_map}, {reading}, {_world_text(p, model)}: aql - ql mean success share")
            low = f.add(f"{key}|low", round(float(row["low"]), 3), "its bootstrap interval, low")
            high = f.add(f"{key}|high", round(float(row["high"]), 3), "high")
            better = f.add(f"{key}|better", row["better"], "who is ahead ('neither': not surely, or by less than the margin)")
            medians = {}
            for alg in ("ql", "aql"):
                m = conv[(conv["slip"] == p) & (conv["slip_model"] == model) & (conv["algorithm"] == alg)]
                medians[alg] = f.add(f"{key}|{alg}_convergence_median",
                                     float(m["convergence_median"].iloc[0]) if len(m) else float("nan"),
                                     f"{alg}'s median convergence episode (#21; NaN: the median run never converges)")
            med = ", ".join(f"{'Q-learning' if alg == 'ql' else 'accelerated'} "
                            + ("never" if math.isnan(v) else f"{v:.0f}") for alg, v in medians.items())
            who = {"aql": "accelerated ahead", "ql": "Q-learning ahead", "neither": "neither surely ahead"}[better]
            bits.append(f"{_world_text(p, model)}: {d:+.3f} [{low:+.3f}, {high:+.3f}], {who}; median "
                        f"convergence {med}")
        rest = here[here["slip"] > 0.0]
        kept = f.add("favoured|paper_world|noisy_aql", int((rest["better"] == "aql").sum()),
                     f"{paper_map}, {reading}: noisy worlds where aql is ahead")
        lost = f.add("favoured|paper_world|noisy_ql", int((rest["better"] == "ql").sum()),
                     f"{paper_map}, {reading}: noisy worlds where ql is ahead")
        ahead0 = bool((here[here["slip"] == 0.0]["better"] == "aql").any())
        answer = f.add("favoured|paper_world|answer", (
            "there is no acceleration to survive" if not ahead0 else
            "it survives in every world with slips" if kept == len(rest) else
            "it survives in most worlds with slips" if 2 * kept > len(rest) else
            "it survives in fewer than half of the worlds with slips" if kept else "it does not survive"),
            "does the acceleration survive noise in the paper's most probable world")
        lines.append(f"**In the paper's most probable world** ({paper_map} under {reading}), {answer}: ahead in "
                     f"{kept} of its {len(rest)} worlds with slips, behind in {lost}. Paired difference in mean "
                     f"greedy success share (accelerated minus Q-learning, margin {margin:g}) and median "
                     "convergence episodes (METHOD.md #21): " + "; ".join(bits) + ".")
    return lines, f


def verdict(acceleration_table: pd.DataFrame, convergence: pd.DataFrame, references: pd.DataFrame,
            oscillation: pd.DataFrame, maps, worlds, main_readings, alpha_readings, default: str,
            rollouts: int, late: int, episodes: int, margin: float = 0.0,
            example: pd.DataFrame | None = None):
    """The notebook's verdict (:class:`aql.analysis.verdicts.Verdict`): does the acceleration
    survive noise, under which readings; what the worlds allow; and the paper's remark on alpha.
    ``example``: per algorithm, alpha and world, the late lowest, highest and last QN(394,1) of one
    seed (columns late_min, late_max, last, seed), quoted for Q-learning in the first world with
    slips it has. Every number the text quotes is in its facts table."""
    from ..runs.records import SUCCESS_THRESHOLD
    from .verdicts import Facts, Verdict

    f = Facts()
    noisy = [w for w in worlds if w[0] > 0.0]
    f.add("maps", len(maps), "maps of the study")
    f.add("noisy_worlds", len(noisy), "worlds with slips per map (slip models x slip probabilities)")
    f.add("noisy_cells", len(maps) * len(noisy), "map-world cells with slips")
    f.add("rollouts", rollouts, "greedy runs from S after each episode (K)")
    f.add("late", late, "episodes of the late window")
    f.add("episodes", episodes, "episodes per run")
    f.add("margin", margin, "smallest paired difference in mean success share that counts as ahead")
    threshold = f.add("threshold", SUCCESS_THRESHOLD, "success share of METHOD.md #21's convergence")
    lines = []

    # what the worlds allow
    ref = references[references["slip"] > 0.0]
    ceiling_below = f.add("ceiling_below_threshold", int((ref["best_success"] < threshold).sum()),
                          "noisy cells where no policy reaches a goal with probability >= the threshold")
    q_fails = ref[ref["q_star_success"] < NEVER_REACHES]
    f.add("q_star_never", len(q_fails), f"noisy cells where the greedy policy over Q* reaches a goal "
          f"with probability below {NEVER_REACHES}")
    f.add("q_star_never_limit", NEVER_REACHES, "the limit of q_star_never")
    rec = references[(references["map"] == maps[0]) & (references["slip"] > 0.0)]
    rec_fails = rec[rec["q_star_success"] < NEVER_REACHES]
    f.add("q_star_never_reconstruction", _names([_world_text(p, m) for p, m in
                                                 zip(rec_fails["slip"], rec_fails["slip_model"])]),
          f"worlds of {maps[0]} where the greedy policy over Q* reaches a goal with probability below the limit")
    f.add("best_success_reconstruction_min", round(float(rec["best_success"].min()), 3),
          f"lowest best success probability over the noisy worlds of {maps[0]}")
    lines.append(
        f"**What the worlds allow.** In {ceiling_below} of the {f['noisy_cells']} map-world cells with "
        f"slips no policy at all reaches a goal with a probability of {threshold:g} or more (on {maps[0]} the best "
        f"falls to {f['best_success_reconstruction_min']:.3f}), so METHOD.md #21's rule cannot call a "
        f"run converged there. In {f['q_star_never']} cells even the greedy policy over the optimal Q "
        f"values of the paper's rewards with gamma = 0.9 reaches a goal with probability below "
        f"{NEVER_REACHES:g} (on {maps[0]}: {f['q_star_never_reconstruction']}): a long way past fail "
        "cells that may slip into them is worth less there than never arriving, so a learner that "
        "found the optimal Q values would stop reaching the goal. A falling success curve in those "
        "cells is what the task asks for, not a failure of either algorithm.")

    # the acceleration, reading by reading
    summary = []
    for reading in list(main_readings) + list(alpha_readings):
        k = _key(reading)
        a = acceleration_table[acceleration_table["reading"] == reading]
        det = a[a["slip"] == 0.0]
        ahead_maps = det[det["better"] == "aql"]["map"].tolist()
        behind_maps = det[det["better"] == "ql"]["map"].tolist()
        f.add(f"{k}_p0_aql_maps", len(ahead_maps), f"{reading}: maps where aql is ahead at p = 0")
        f.add(f"{k}_p0_aql_map_names", _names(ahead_maps), f"{reading}: those maps")
        f.add(f"{k}_p0_ql_maps", len(behind_maps), f"{reading}: maps where ql is ahead at p = 0")
        f.add(f"{k}_p0_ql_map_names", _names(behind_maps), f"{reading}: those maps")
        rest = a[a["slip"] > 0.0]
        ahead = f.add(f"{k}_noisy_aql", int((rest["better"] == "aql").sum()),
                      f"{reading}: noisy cells where aql is ahead")
        behind = f.add(f"{k}_noisy_ql", int((rest["better"] == "ql").sum()),
                       f"{reading}: noisy cells where ql is ahead")
        neither = f.add(f"{k}_noisy_neither", int((rest["better"] == "neither").sum()),
                        f"{reading}: noisy cells where neither is surely ahead")
        kept = rest[rest["map"].isin(ahead_maps)]
        survive = f.add(f"{k}_survive", int((kept["better"] == "aql").sum()),
                        f"{reading}: noisy cells of the maps where aql is ahead at p = 0 where it stays ahead")
        survive_of = f.add(f"{k}_survive_of", len(kept), f"{reading}: noisy cells of those maps")
        r0 = det[det["map"] == maps[0]]
        d0 = f.add(f"{k}_reconstruction_p0_difference", round(float(r0["difference"].iloc[0]), 3),
                   f"{reading}: aql - ql mean success share over the episodes, {maps[0]}, p = 0")
        rec_rest = rest[rest["map"] == maps[0]]
        rec_ahead = f.add(f"{k}_reconstruction_noisy_aql", int((rec_rest["better"] == "aql").sum()),
                          f"{reading}: noisy worlds of {maps[0]} where aql is ahead")
        rec_behind = f.add(f"{k}_reconstruction_noisy_ql", int((rec_rest["better"] == "ql").sum()),
                           f"{reading}: noisy worlds of {maps[0]} where ql is ahead")
        c = convergence[(convergence["reading"] == reading) & (convergence["slip"] > 0.0)]
        share = {alg: f.add(f"{k}_noisy_share_converged_{alg}",
                            round(float(c[c["algorithm"] == alg]["share_converged"].mean()), 3),
                            f"{reading}: share of {alg}'s runs converging (#21), mean over noisy cells")
                 for alg in ("ql", "aql")}
        if not ahead_maps:
            answer = "there is no acceleration to survive"
        elif survive * 2 > survive_of:
            answer = "it survives in most worlds"
        elif survive > 0:
            answer = "it survives in fewer than half of the worlds"
        else:
            answer = "it does not survive"
        f.add(f"{k}_answer", answer, f"{reading}: the answer")
        by_slip = {p: int(((rest["slip"] == p) & (rest["better"] == "aql")).sum())
                   for p in sorted(rest["slip"].unique())}
        f.add(f"{k}_noisy_aql_by_slip", ", ".join(f"p = {p:g}: {n}" for p, n in by_slip.items()),
              f"{reading}: noisy cells where aql is ahead, by slip probability (both models, every map)")
        both = rest.dropna(subset=["ql_convergence_median", "aql_convergence_median"]) \
            if "ql_convergence_median" in rest else rest.iloc[:0]
        f.add(f"{k}_both_converge", len(both), f"{reading}: noisy cells where the median run of both "
              "algorithms converges (#21)")
        f.add(f"{k}_both_converge_aql_earlier",
              int((both["aql_convergence_median"] < both["ql_convergence_median"]).sum()) if len(both) else 0,
              f"{reading}: of those, cells where aql's median convergence episode is earlier")
        c_rec = c[c["map"] == maps[0]]
        best_late = {alg: f.add(f"{k}_reconstruction_noisy_late_max_{alg}",
                                round(float(c_rec[c_rec["algorithm"] == alg]["late_success"].max()), 3),
                                f"{reading}: largest late success share of {alg} over the noisy worlds of {maps[0]}")
                     for alg in ("ql", "aql")}
        summary.append((reading, answer))
        text = (f"**{reading}: {answer}.** At p = 0 the accelerated algorithm is ahead (mean greedy "
                f"success share over the {episodes} episodes, paired by seed: the bootstrap interval of "
                f"the difference excludes 0 and the difference is at least {margin:g}) on "
                f"{len(ahead_maps)} of {len(maps)} maps ({f[f'{k}_p0_aql_map_names']}), "
                f"Q-learning on {len(behind_maps)} ({f[f'{k}_p0_ql_map_names']}). With slips the "
                f"accelerated algorithm is ahead in {ahead} of the {f['noisy_cells']} cells, Q-learning "
                f"in {behind}, neither in {neither}")
        text += (f"; of the {survive_of} noisy cells of the maps where it led at p = 0 it still leads "
                 f"in {survive}." if ahead_maps else ".")
        if ahead:
            text += f" The cells where it leads, by slip probability: {f[f'{k}_noisy_aql_by_slip']}."
        text += (f" On {maps[0]} the difference at p = 0 is {d0:+.3f}; with slips the accelerated "
                 f"algorithm leads in {rec_ahead} of its {len(noisy)} worlds and trails in "
                 f"{rec_behind}; its late success share (the last {late} episodes) is at most "
                 f"{best_late['ql']:.3f} for Q-learning and {best_late['aql']:.3f} for the accelerated algorithm "
                 f"there. Runs converging by #21 (share at or above {threshold:g} to the end), "
                 f"mean over the noisy cells: Q-learning {share['ql']:.3f}, accelerated {share['aql']:.3f}")
        n_both = f[f"{k}_both_converge"]
        text += (f"; in the {_plural(n_both, 'noisy cell')} where the median run of both converges, the "
                 f"accelerated algorithm's median convergence episode is the earlier in "
                 f"{f[f'{k}_both_converge_aql_earlier']}." if n_both else
                 "; in no noisy cell does the median run of both converge.")
        lines.append(text)

    short = "; ".join(f"{reading}: {answer}" for reading, answer in summary[:len(main_readings)])
    rec_late = convergence[(convergence["map"] == maps[0]) & (convergence["slip"] > 0.0)
                           & convergence["reading"].isin(list(main_readings))]
    top = rec_late.loc[rec_late["late_success"].idxmax()]
    f.add("reconstruction_noisy_late_max", round(float(top["late_success"]), 3),
          f"largest late success share over the noisy worlds of {maps[0]}, the main readings and both algorithms")
    f.add("reconstruction_noisy_late_max_where",
          f"{'Q-learning' if top['algorithm'] == 'ql' else 'the accelerated algorithm'}, {top['reading']}, "
          f"{_world_text(top['slip'], top['slip_model'])}", "where it is reached")
    top_share = f["reconstruction_noisy_late_max"]
    lead = (f"On {maps[0]} no learner reaches the goal in even half of its late greedy runs once moves "
            f"slip" if top_share < 0.5 else f"On {maps[0]}, once moves slip")
    lines.insert(0, f"**Does the acceleration survive noise?** Judged by the paired mean greedy success "
                    f"share over the episodes, at the paper's alpha: {short}. {lead}: the largest late "
                    f"success share there, over these readings and both algorithms, is {top_share:.3f} "
                    f"({f['reconstruction_noisy_late_max_where']}). The paragraphs below give the counts.")

    # the learning rate
    alphas = sorted(oscillation["alpha"].unique())
    lo, hi = alphas[0], alphas[-1]
    f.add("alphas", ", ".join(f"{a:g}" for a in alphas), "learning rates compared")
    f.add("in_use_share", IN_USE, "share of late episodes in which QN(394,1) must change, at every "
          "alpha, for a cell to count for the Q values")
    f.add("policy_success_floor", NEVER_REACHES, "late success share a cell needs at every alpha "
          "to count for the policy")

    def by_cell(o):
        for _, group in o[o["slip"] > 0.0].groupby(["map", "slip", "slip_model"], sort=False):
            group = group.sort_values("alpha")
            if len(group) == len(alphas):
                yield group

    def count(cells, measure, direction="rises"):
        return sum(trend(list(g[measure])) == direction for g in cells)

    def span(values, digits=1):
        values = [float(v) for v in values]
        if not values:
            return "-"
        low, high = f"{min(values):.{digits}f}", f"{max(values):.{digits}f}"
        return low if low == high else f"{low}-{high}"

    o_ql = oscillation[oscillation["algorithm"] == "ql"]
    spread = o_ql[o_ql["slip"] > 0.0].drop_duplicates(["map", "slip", "slip_model"])
    scattered = spread[spread["p_fail"] > 0.0]
    f.add("scatter_cells", len(scattered), "noisy cells where the move (394,1) can slip into a fail state")
    f.add("scatter_cell_maps", _names(list(dict.fromkeys(scattered["map"]))), "their maps")
    f.add("target_sd_scattered", span(scattered["target_sd"]), "spread of the target in those cells")
    f.add("target_sd_others", span(spread[spread["p_fail"] == 0.0]["target_sd"]),
          "spread of the target in the other noisy cells")
    sigma = float(scattered["target_sd"].min()) if len(scattered) else float("nan")
    for alpha in (lo, hi):
        f.add(f"sd_expected_alpha_{alpha:g}", round(smoothed_sd(sigma, alpha), 1),
              f"sd QN settles to at alpha {alpha:g} with the smallest of those spreads")
    for algorithm in ("ql", "aql"):
        o = oscillation[oscillation["algorithm"] == algorithm]
        f.add(f"{algorithm}_p0_movement_max", float(o[o["slip"] == 0.0]["movement"].max()),
              f"{algorithm}: largest late movement of QN(394,1) at p = 0 over maps and alphas")
        q_cells = [g for g in by_cell(o) if (g["moved"] >= IN_USE).all()]
        f.add(f"{algorithm}_q_cells", len(q_cells), f"{algorithm}: noisy cells where QN(394,1) changes "
              "in at least the in-use share of the late episodes at every alpha")
        hot = [g for g in q_cells if float(g["p_fail"].iloc[0]) > 0.0]
        f.add(f"{algorithm}_q_cells_scattered", len(hot), f"{algorithm}: of those, cells where the "
              "move can slip into a fail state")
        f.add(f"{algorithm}_q_cells_scattered_names",
              _names([f"{g['map'].iloc[0]} {_world_text(g['slip'].iloc[0], g['slip_model'].iloc[0])}" for g in hot]),
              f"{algorithm}: those cells")
        for measure in ("step", "sd"):
            f.add(f"{algorithm}_{measure}_rises", count(q_cells, measure),
                  f"{algorithm}: in-use cells where the {measure} of QN(394,1) rises with alpha")
            f.add(f"{algorithm}_{measure}_rises_scattered", count(hot, measure),
                  f"{algorithm}: fail-exposed in-use cells where the {measure} rises with alpha")
            for alpha in (lo, hi):
                f.add(f"{algorithm}_{measure}_alpha_{alpha:g}_scattered",
                      span([g[g["alpha"] == alpha][measure].iloc[0] for g in hot]),
                      f"{algorithm}: range over the fail-exposed in-use cells of the {measure} at alpha {alpha:g}")
        p_cells = [g for g in by_cell(o) if (g["late_success"] >= NEVER_REACHES).all()]
        f.add(f"{algorithm}_policy_cells", len(p_cells), f"{algorithm}: noisy cells whose late "
              "success share is at least the floor at every alpha")
        f.add(f"{algorithm}_policy_variance_rises", count(p_cells, "policy_variance"),
              f"{algorithm}: of those, where the variance of the greedy policy's success rises with alpha")
        f.add(f"{algorithm}_policy_variance_falls", count(p_cells, "policy_variance", "falls"),
              f"{algorithm}: of those, where it falls with alpha")
        f.add(f"{algorithm}_policy_variance_higher_at_high_alpha",
              sum(float(g["policy_variance"].iloc[-1]) > float(g["policy_variance"].iloc[0]) for g in p_cells),
              f"{algorithm}: of those, where it is higher at alpha {hi:g} than at {lo:g}")
        f.add(f"{algorithm}_low_alpha_more_success",
              sum(float(g["late_success"].iloc[0]) > float(g["late_success"].iloc[-1]) for g in p_cells),
              f"{algorithm}: of those, where the late success share is higher at alpha {lo:g} than at {hi:g}")
        noisy_o = o[o["slip"] > 0.0]
        for alpha in (lo, hi):
            f.add(f"{algorithm}_late_success_alpha_{alpha:g}",
                  round(float(noisy_o[noisy_o["alpha"] == alpha]["late_success"].mean()), 3),
                  f"{algorithm}: mean late success share over every noisy cell at alpha {alpha:g}")
    example_text = ""
    if example is not None and len(example):
        e = example[(example["algorithm"] == "ql") & (example["slip"] > 0.0)]
        if len(e):
            order = [w for w in worlds if w[0] > 0.0]
            present = [w for w in order if ((e["slip"] == w[0]) & (e["slip_model"] == w[1])).any()]
            slip, model = present[0]
            e = e[(e["slip"] == slip) & (e["slip_model"] == model)].sort_values("alpha")
            f.add("example_world", f"seed {int(e['seed'].iloc[0])}, {maps[0]} {_world_text(slip, model)}",
                  "the example run")
            parts = []
            for r in e.itertuples():
                f.add(f"example_alpha_{r.alpha:g}_late", f"{r.late_min:.1f} to {r.late_max:.1f}",
                      f"example: lowest to highest QN(394,1) of Q-learning over the late episodes, alpha {r.alpha:g}")
                f.add(f"example_alpha_{r.alpha:g}_last", round(float(r.last), 1),
                      f"example: its last value, alpha {r.alpha:g}")
                parts.append(f"at alpha {r.alpha:g} from {f[f'example_alpha_{r.alpha:g}_late']}, ending at "
                             f"{f[f'example_alpha_{r.alpha:g}_last']:.1f}")
            example_text = (f" One run ({f['example_world']}): over the late episodes Q-learning's "
                            f"QN(394,1) goes {'; '.join(parts)}.")
    n_hot, n_p = f["ql_q_cells_scattered"], f["ql_policy_cells"]
    holds = n_hot > 0 and f["ql_step_rises_scattered"] == n_hot and f["ql_sd_rises_scattered"] == n_hot
    f.add("remark_holds_for_q", holds, "Q-learning's change size and sd of QN(394,1) rise with alpha in "
          "every fail-exposed in-use cell")
    if n_hot == 0:
        verdict_q = "the data cannot test it for the Q values"
    else:
        where = "in the one cell that can show it" if n_hot == 1 else f"in the {n_hot} cells that can show it"
        verdict_q = (f"it holds for the Q values {where}" if holds else
                     f"it holds only in part for the Q values {where}")
    policy_more = f["ql_policy_variance_higher_at_high_alpha"]
    verdict_p = ("and the greedy policy flickers more at a high alpha" if n_p and policy_more * 2 > n_p
                 else "but the greedy policy does not flicker more at a high alpha in most cells")
    lines.append(
        f"**The paper's remark on alpha: {verdict_q}, {verdict_p}.** Over the last {late} episodes, "
        f"alpha {f['alphas']}, the default readings otherwise. At p = 0 Q-learning's QN(394,1) settles "
        f"(its largest mean change from one episode to the next, over the maps and alphas, is "
        f"{f['ql_p0_movement_max']:.2g}). With slips, an update of Q(394,1) has a target that scatters "
        f"around Q*(394,1) where a slip from 394 can enter a fail state: on {f['scatter_cell_maps']} "
        f"(the spread of the target at Q* is {f['target_sd_scattered']} in its noisy worlds, against "
        f"{f['target_sd_others']} elsewhere). Eq. (1) then keeps QN swinging with a standard deviation of "
        f"spread x sqrt(alpha / (2 - alpha)), from {f[f'sd_expected_alpha_{lo:g}']:.1f} at alpha {lo:g} "
        f"to {f[f'sd_expected_alpha_{hi:g}']:.1f} at {hi:g} for the smallest of those spreads. Measured, "
        f"where Q-learning takes the pair in at least {IN_USE:g} of the late episodes at every alpha and "
        f"its move can slip into a fail state ({_plural(n_hot, 'cell')}: {f['ql_q_cells_scattered_names']}), the "
        f"size of a change of QN(394,1) rises with alpha in {f['ql_step_rises_scattered']} "
        f"({f[f'ql_step_alpha_{lo:g}_scattered']} at alpha {lo:g}, {f[f'ql_step_alpha_{hi:g}_scattered']} at "
        f"{hi:g}) and its late standard deviation in {f['ql_sd_rises_scattered']} "
        f"({f[f'ql_sd_alpha_{lo:g}_scattered']} against {f[f'ql_sd_alpha_{hi:g}_scattered']})."
        f"{example_text} In every other "
        f"noisy cell QN(394,1) changes in fewer than {IN_USE:g} of the late episodes at some alpha, or no "
        f"slip from 394 enters a fail state, so the data say little there. For the policy: in the "
        f"{n_p} noisy cells where Q-learning's late success share "
        f"is at least {NEVER_REACHES:g} at every alpha, the variance of the greedy policy's success "
        f"probability between late episodes (the noise of K = {rollouts} greedy runs taken out) is higher "
        f"at alpha {hi:g} than at {lo:g} in {policy_more} (it rises steadily with alpha in "
        f"{f['ql_policy_variance_rises']}, falls steadily in {f['ql_policy_variance_falls']}), and the "
        f"late success share is higher at alpha {lo:g} than at {hi:g} in {f['ql_low_alpha_more_success']}. "
        f"Over every noisy cell the mean late success share is {f[f'ql_late_success_alpha_{lo:g}']:.3f} "
        f"at alpha {lo:g} and {f[f'ql_late_success_alpha_{hi:g}']:.3f} at {hi:g}. The accelerated "
        f"algorithm (QN not updated on a fail move, METHOD.md #4's default, so a slip into the wall "
        f"never reaches its QN) takes the pair in at least {IN_USE:g} of the late episodes at every alpha "
        f"in {f['aql_q_cells']} noisy cells, "
        f"{f['aql_q_cells_scattered']} of them exposed to a slip into a fail state; its policy variance is higher at alpha "
        f"{hi:g} than at {lo:g} in {f['aql_policy_variance_higher_at_high_alpha']} of the "
        f"{f['aql_policy_cells']} noisy cells where its late success share is at least {NEVER_REACHES:g} at every alpha.")
    return Verdict("\n\n".join(lines), f.table())


# --- command line ------------------------------------------------------------------------------

def _open(store: Path, spec_path: Path | None):
    from ..runs.engine import open_sweep
    from ..runs.spec import load_spec, parse_spec

    if spec_path is not None:
        spec = load_spec(spec_path)
    else:
        manifest = json.loads((store / "manifest.json").read_text(encoding="utf-8"))
        spec = parse_spec(manifest["spec"], manifest.get("spec_file") or None)
    return open_sweep(store, spec)


def _write(table: pd.DataFrame, path: Path) -> None:
    import os

    path.parent.mkdir(parents=True, exist_ok=True)
    temporary = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    try:
        table.to_parquet(temporary, index=False, compression="zstd")
        os.replace(temporary, path)
    finally:
        temporary.unlink(missing_ok=True)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m aql.analysis.stochastic",
                                     description=__doc__.splitlines()[0])
    commands = parser.add_subparsers(dest="command", required=True)
    for name, text in (("curves", "per grid point and episode: mean greedy success and length"),
                       ("measures", "per run: success and oscillation measures of its episodes"),
                       ("examples", "per episode, for one seed: QN of the tracked pairs")):
        command = commands.add_parser(name, help=text)
        command.add_argument("store", type=Path, help="the sweep's store folder")
        command.add_argument("out", type=Path, help="the table to write (.parquet)")
        command.add_argument("--spec", type=Path, default=None,
                             help="the sweep spec (default: the one the store's manifest records)")
        if name == "measures":
            command.add_argument("--late", type=int, default=LATE_EPISODES,
                                 help=f"the late window, in episodes (default {LATE_EPISODES})")
        if name == "examples":
            command.add_argument("--seed", type=int, default=0, help="the seed (default 0)")
            command.add_argument("--map", default=None, help="only this map (default: every map)")
    args = parser.parse_args(argv)
    if args.out.suffix != ".parquet":
        parser.error(f"{args.out}: expected a .parquet file")
    if getattr(args, "late", 1) < 1:
        parser.error(f"--late must be >= 1, got {args.late}")
    try:
        sweep = _open(args.store, args.spec)
    except (OSError, ValueError) as error:
        print(f"stochastic: {error}", file=sys.stderr)
        return 1
    if args.command == "curves":
        table = curves(sweep)
    elif args.command == "measures":
        table = measures(sweep, args.late)
    else:
        table = examples(sweep, args.seed, args.map)
    _write(table, args.out)
    print(f"stochastic {args.command}: {len(table)} rows -> {args.out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
