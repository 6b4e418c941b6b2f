"""The cost of the fail-value bookkeeping, from the timings ``make benchmark`` writes to data/cost.csv.

benchmarks/cost.py replays the same recorded trajectories through a training
step without the bookkeeping (Table I, contender :data:`PLAIN`) and with it
(Table II, :data:`BOOKKEEPING`; :data:`REPEATED_BLAME` the same with every blame
done :data:`BLAME_REPEATS` times, which leaves the same tables; :data:`NO_BLAME` with no blame, so QF
stays 0), times the greedy runs apart, and times one blame of a full
trace alone (:data:`BLAME_FULL`). Each row of the table holds the median CPU
seconds of one contender over all the seeds of one set of trajectories and the
counts to divide them by. The functions here turn those rows into the figures
the benchmark prints and the claims ledger quotes; they compute nothing else.
"""

from __future__ import annotations

from dataclasses import dataclass

import pandas as pd

PLAIN = "plain"  # Table I: Boltzmann over QN, eq. (1) on every move
BOOKKEEPING = "bookkeeping"  # Table II: QT = QN + QF, the trace ring, QF at each tau, the blames
NO_BLAME = "bookkeeping without blame"  # the same, no blame ever: QF stays 0 (the fixed work alone)
BLAME_REPEATS = 11  # blames per failure of REPEATED_BLAME
REPEATED_BLAME = f"bookkeeping, each blame {BLAME_REPEATS} times"  # the same tables, more blame work
GREEDY_REPEATS = 10  # greedy runs after each episode of the *_GREEDY contenders (the same run each time)
PLAIN_GREEDY = "plain with greedy runs"  # PLAIN and the greedy run after every episode
BOOKKEEPING_GREEDY = "bookkeeping with greedy runs"  # BOOKKEEPING and the greedy runs
BLAME_FULL = "blame of a full trace"  # blame_trace alone, a trace longer than 2c: 2c + 1 pairs
CONTENDERS = (PLAIN, BOOKKEEPING, NO_BLAME, REPEATED_BLAME, PLAIN_GREEDY, BOOKKEEPING_GREEDY, BLAME_FULL)

# data/cost.csv, one row per (map, trajectories, c, contender)
COLUMNS = ("map", "states", "trajectories", "c", "seeds", "contender", "repeats", "training_steps",
           "calls", "blames_per_failure", "greedy_per_episode", "failures", "blamed_pairs", "greedy_actions", "agreeing_steps", "cpu_seconds",
           "cpu_seconds_min", "wall_seconds")
KEYS = ["map", "trajectories", "c"]
OWN_STEP = {"ql": (PLAIN, PLAIN_GREEDY), "aql": (BOOKKEEPING, BOOKKEEPING_GREEDY)}

STEP_COLUMNS = ("map", "states", "trajectories", "c", "seeds", "steps_per_run", "plain_ns",
                "bookkeeping_ns", "ratio", "failures_per_step", "blame_ns", "pairs_per_blame",
                "outside_failures_ns", "ratio_outside_failures", "fixed_ns", "ratio_fixed")


def _row(part: pd.DataFrame, contender: str) -> pd.Series:
    rows = part[part["contender"] == contender]
    if len(rows) != 1:
        where = ", ".join(f"{k} {part[k].iloc[0]}" for k in KEYS)
        raise KeyError(f"data/cost.csv has {len(rows)} rows of contender {contender!r} for {where}")
    return rows.iloc[0]


def step_costs(table: pd.DataFrame) -> pd.DataFrame:
    """Per set of trajectories (map, trajectories, c), in ns per training step (median CPU seconds
    over all its steps): without the bookkeeping (``plain_ns``) and with it (``bookkeeping_ns``),
    their ``ratio``; ``blame_ns``, what one blame costs where it happens ((each blame repeated -
    bookkeeping) / (failures x the blames added to each)), and the pairs a blame writes on average; ``outside_failures_ns``, the
    step with the bookkeeping less its blames (``bookkeeping_ns - failures_per_step * blame_ns``,
    the claim's "except when the agent reaches fail states"), its ratio to ``plain_ns``;
    ``fixed_ns``, the step with the bookkeeping but no blame ever (QF stays 0), its ratio."""
    replays = table[table["training_steps"] > 0]
    rows = []
    for key, part in replays.groupby(KEYS, sort=False):
        plain, book, again, bare = (_row(part, name) for name in (PLAIN, BOOKKEEPING, REPEATED_BLAME,
                                                                   NO_BLAME))
        steps = float(plain["training_steps"])
        failures = float(book["failures"])
        plain_ns = plain["cpu_seconds"] / steps * 1e9
        book_ns = book["cpu_seconds"] / steps * 1e9
        added = failures * (again["blames_per_failure"] - book["blames_per_failure"])
        blame_ns = (again["cpu_seconds"] - book["cpu_seconds"]) / added * 1e9 if added else 0.0
        outside = book_ns - failures / steps * blame_ns
        fixed = bare["cpu_seconds"] / steps * 1e9
        rows.append(dict(zip(KEYS, key)) | {
            "states": int(plain["states"]), "seeds": int(plain["seeds"]),
            "steps_per_run": steps / plain["seeds"], "plain_ns": plain_ns, "bookkeeping_ns": book_ns,
            "ratio": book_ns / plain_ns, "failures_per_step": failures / steps, "blame_ns": blame_ns,
            "pairs_per_blame": book["blamed_pairs"] / failures if failures else float("nan"),
            "outside_failures_ns": outside, "ratio_outside_failures": outside / plain_ns,
            "fixed_ns": fixed, "ratio_fixed": fixed / plain_ns})
    return pd.DataFrame(rows, columns=list(STEP_COLUMNS))


def greedy_costs(table: pd.DataFrame) -> pd.DataFrame:
    """The greedy runs, timed apart, on each algorithm's own trajectories: (the step with the
    greedy runs - the step alone) / (the greedy runs done after each episode), per run and per
    greedy action, beside the training per run."""
    rows = []
    for key, part in table[table["training_steps"] > 0].groupby(KEYS, sort=False):
        alone, with_greedy = OWN_STEP[key[1]]
        if not (part["contender"] == with_greedy).any():
            continue
        base, greedy = _row(part, alone), _row(part, with_greedy)
        seconds = (greedy["cpu_seconds"] - base["cpu_seconds"]) / greedy["greedy_per_episode"]
        seeds = float(base["seeds"])
        rows.append(dict(zip(KEYS, key)) | {
            "training_ms_per_run": base["cpu_seconds"] / seeds * 1e3,
            "greedy_ms_per_run": seconds / seeds * 1e3,
            "greedy_actions_per_run": greedy["greedy_actions"] / seeds,
            "ns_per_greedy_action": seconds / greedy["greedy_actions"] * 1e9})
    return pd.DataFrame(rows, columns=KEYS + ["training_ms_per_run", "greedy_ms_per_run",
                                              "greedy_actions_per_run", "ns_per_greedy_action"])


def blame_costs(table: pd.DataFrame) -> pd.DataFrame:
    """One blame of a full trace timed alone, by c: pairs written, ns per blame, ns per pair."""
    part = table[table["contender"] == BLAME_FULL].sort_values("c")
    pairs = part["blamed_pairs"] / part["calls"]
    blame = part["cpu_seconds"] / part["calls"] * 1e9
    return pd.DataFrame({"c": part["c"].astype(int).to_numpy(), "pairs": pairs.to_numpy(),
                         "blame_ns": blame.to_numpy(), "ns_per_pair": (blame / pairs).to_numpy()})


@dataclass(frozen=True)
class CostSummary:
    """The figures of the cost claim on one map at one c (what the claims ledger quotes).

    ``steps`` and ``greedy`` are :func:`step_costs` and :func:`greedy_costs` on that map at that
    c, one row per trajectories ('ql', 'aql'); ``judged`` is the larger of their
    ``ratio_outside_failures``, the figure the verdict compares; ``blame_full_ns`` is one blame of
    a full trace at that c, timed alone; ``by_c`` the accelerated agent's own trajectories on the
    map at every c measured (c, ratio, ratio_outside_failures, blame_ns, pairs_per_blame,
    blame_full_ns); ``by_map`` its trajectories on the other maps at that c (map, states,
    plain_ns, bookkeeping_ns, ratio, ratio_outside_failures)."""

    steps: pd.DataFrame
    greedy: pd.DataFrame
    judged: float
    blame_full_ns: float
    by_c: pd.DataFrame
    by_map: pd.DataFrame


def cost_summary(table: pd.DataFrame, map_name: str, c: int) -> CostSummary:
    steps_all = step_costs(table)
    here = steps_all[(steps_all["map"] == map_name) & (steps_all["c"] == c)]
    if set(here["trajectories"]) != {"ql", "aql"}:
        raise KeyError(f"data/cost.csv lacks the replays of both algorithms' trajectories on "
                       f"{map_name} at c = {c}")
    here = here.set_index("trajectories").loc[["aql", "ql"]]
    greedy = greedy_costs(table)
    greedy = greedy[(greedy["map"] == map_name) & (greedy["c"] == c)].set_index("trajectories")
    blames = blame_costs(table).set_index("c")["blame_ns"]
    own = steps_all[(steps_all["trajectories"] == "aql")]
    by_c = own[own["map"] == map_name].sort_values("c")[
        ["c", "ratio", "ratio_outside_failures", "blame_ns", "pairs_per_blame"]].reset_index(drop=True)
    by_c["blame_full_ns"] = [float(blames.get(k, float("nan"))) for k in by_c["c"]]
    by_map = own[(own["map"] != map_name) & (own["c"] == c)].sort_values("states")[
        ["map", "states", "plain_ns", "bookkeeping_ns", "ratio", "ratio_outside_failures"]
    ].reset_index(drop=True)
    return CostSummary(here, greedy, float(here["ratio_outside_failures"].max()),
                       float(blames.get(c, float("nan"))), by_c, by_map)
