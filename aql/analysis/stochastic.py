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

from ..paths import write_atomically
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
    path.parent.mkdir(parents=True, exist_ok=True)
    with write_atomically(path) as temporary:
        table.to_parquet(temporary, index=False, compression="zstd")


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
