"""The codebook of the committed tables, data/README.md: ``python -m aql.report.codebook [--check]``.

Every column of the per-run tables (the sweep engine's, :mod:`aql.runs.records`, and the
identity and options of its runs, :class:`aql.config.Config`) and of the stochastic study's
derived tables (:mod:`aql.analysis.stochastic`), with what it means and its unit, rendered from
those definitions; the few written here say where in the code each comes from. A test checks
that the file is this rendering and that every column of every committed table is in it.
"""

from __future__ import annotations

import argparse
import re
import sys

from ..analysis.stochastic import POINT_COLUMNS
from ..config import Config
from ..paths import DATA_DIR
from ..runs.records import ROW_COLUMNS

CODEBOOK = DATA_DIR / "README.md"
NONE = "null"  # how a table says "none" or "never" (aql.runs.engine.nan_to_null)

# Who a run is (aql.runs.engine.Sweep.identity, aql.runs.spec.MapSource).
IDENTITY = {
    "map": ("the map's name (its file's stem, or a Gymnasium world's id)", "name"),
    "map_sha": ("first 12 hex digits of the sha256 of the map's text: what identifies the map", "hex"),
    "family": ("the generator's family for a generated map (aql.world.mapgen), 'gymnasium' for a "
               "Gymnasium world, empty otherwise", "name"),
    "optimum": ("the shortest fail-free path from S to a goal", "actions"),
    "reading": ("the name of the reading of METHOD.md the run follows (the spec's readings)", "name"),
    "algorithm": ("'ql' (Q-learning) or 'aql' (accelerated Q-learning)", "name"),
    "root_seed": ("the root seed of the sweep; run seed s draws from SeedSequence(root_seed, "
                  "spawn_key=(s,))", "integer"),
    "world": ("statistics.parquet only: the name of the statistics notebook's world "
              "(aql.analysis.statistics.worlds)", "name"),
}
# The units of the run columns of aql.runs.records.ROW_COLUMNS.
ROW_UNITS = {
    "seed": "integer", "convergence_stable": "episode", "convergence_first_goal": "episode",
    "convergence_success": "episode", "final_greedy_steps": "actions", "final_greedy_end": "name",
    "final_sum_q_normal": "reward", "final_sum_q_total": "reward", "final_success": "share (0-1)",
    "final_mean_steps": "actions", "train_steps": "steps", "fail_moves": "moves",
    "goal_episodes": "episodes", "fail_episodes": "episodes", "truncated_episodes": "episodes",
    "first_goal_episode": "episode", "last_fail_episode": "episode", "pairs_visited": "pairs",
    "states_visited": "states", "pairs_updated": "pairs", "fails_foreseen": "moves",
    "fails_feared": "moves",
}
# A tracked pair's columns (aql.runs.records.pair_columns), <s> and <a> in the paper's numbering.
PAIR_COLUMNS = {
    "updates_<s>_<a>": ("eq. (1) updates of Q(s, a) in the whole run", "updates"),
    "first_update_<s>_<a>": (f"episode of the first update of Q(s, a) ({NONE} if never)", "episode"),
}
OPTION_UNITS = {"episodes": "episodes", "max_steps": "steps", "greedy_cap": "actions",
                "greedy_rollouts": "greedy runs", "c": "integer", "first_k": "integer",
                "q_init": "reward", "tau_max": "temperature", "tau_min": "temperature"}

# The stochastic study's derived tables (aql.analysis.stochastic: curves, measures, examples).
STOCHASTIC = {
    "stochastic_curves.parquet": {
        "episode": ("the training episode, from 1", "episode"),
        "runs": ("runs (seeds) of the grid point", "runs"),
        "success_mean": ("mean over the seeds of the share of the episode's greedy runs reaching a "
                         "goal", "share (0-1)"),
        "success_sd": ("its standard deviation over the seeds (ddof 1)", "share (0-1)"),
        "steps_mean": ("mean over the seeds with a success that episode of their greedy runs' mean "
                       f"length ({NONE} if no seed succeeded)", "actions"),
        "steps_runs": ("how many seeds those are", "runs"),
    },
    "stochastic_measures.parquet": {
        "late_episodes": ("the late window: the last this many episodes", "episodes"),
        "mean_success": ("mean greedy success share over all episodes", "share (0-1)"),
        "late_success": ("mean greedy success share over the late window", "share (0-1)"),
        "late_mean_steps": ("mean length of the late window's greedy runs reaching a goal, each "
                            f"episode weighted by its successes ({NONE} if none did)", "actions"),
        "policy_variance": ("variance of the greedy policy's own success probability over the late "
                            "window, the noise of the greedy_rollouts draws taken out "
                            f"({NONE} with one rollout)", "share squared"),
        "q_<s>_<a>_movement": ("mean |QN_e - QN_(e-1)| of Q(s, a) over the late window", "reward"),
        "q_<s>_<a>_moved": ("share of the late window's episodes in which QN(s, a) changed",
                            "share (0-1)"),
        "q_<s>_<a>_step": ("mean |change| of QN(s, a) over the episodes in which it changed "
                           f"({NONE} if it never did)", "reward"),
        "q_<s>_<a>_mean": ("mean of QN(s, a) over the late window", "reward"),
        "q_<s>_<a>_sd": ("standard deviation of QN(s, a) over the late window (ddof 0)", "reward"),
    },
    "stochastic_examples.parquet": {
        "episode": ("the training episode, from 1", "episode"),
        "greedy_success": ("share of the episode's greedy runs reaching a goal", "share (0-1)"),
        "q_<s>_<a>": ("QN(s, a) after the episode", "reward"),
    },
}
PER_RUN = ("stochastic_measures.parquet", "stochastic_examples.parquet")  # those with a seed column
# Tables with the same columns as a table above, from another study (the favoured reading's).
SAME_AS = {"stochastic_favoured_curves.parquet": "stochastic_curves.parquet",
           "stochastic_favoured_measures.parquet": "stochastic_measures.parquet"}


def _options() -> dict[str, tuple[str, str]]:
    options = {}
    for name, kind, default, help_text, question in Config.describe():
        where = f" (METHOD.md #{question})" if question else ""
        options[name] = (f"{help_text}{where}; default {default!r}", OPTION_UNITS.get(name, _unit(kind)))
    return options


def _unit(kind) -> str:
    kind = kind if isinstance(kind, str) else getattr(kind, "__name__", str(kind))
    return {"bool": "true/false", "str": "name", "int": "integer", "float": "number"}.get(kind, kind)


def run_columns() -> dict[str, tuple[str, str]]:
    """Every column a per-run table of the sweep engine can hold: name -> (meaning, unit)."""
    rows = dict(IDENTITY)
    rows.update(_options())
    for name, meaning in ROW_COLUMNS.items():
        rows[name] = (meaning.replace("NaN", NONE), ROW_UNITS[name])
    rows.update(PAIR_COLUMNS)
    return rows


def documented(table: str) -> dict[str, tuple[str, str]]:
    """The columns the codebook documents for the committed table named ``table``."""
    table = SAME_AS.get(table, table)
    if table in STOCHASTIC:
        columns = run_columns()
        seed = {"seed": columns["seed"]} if table in PER_RUN else {}
        return {**{n: columns[n] for n in POINT_COLUMNS}, **seed, **STOCHASTIC[table]}
    return run_columns()


def matches(column: str, documented_names) -> bool:
    """``column`` is one of ``documented_names``, a name with ``<s>`` and ``<a>`` standing for numbers."""
    for name in documented_names:
        pattern = re.escape(name).replace(re.escape("<s>"), r"\d+").replace(re.escape("<a>"), r"\d+")
        if re.fullmatch(pattern, column):
            return True
    return False


def _table(rows: dict[str, tuple[str, str]]) -> list[str]:
    lines = ["| column | what it is | unit |", "|---|---|---|"]
    for name, (meaning, unit) in rows.items():
        lines.append(f"| `{name}` | {meaning.replace('|', chr(92) + '|')} | {unit} |")
    return lines


def render() -> str:
    lines = [
        "# data/: the codebook of the tables",
        "",
        "Written by `python -m aql.report.codebook` from the code's own definitions",
        "(`aql/runs/records.py`, `aql/config.py`, `aql/runs/engine.py`, `aql/analysis/stochastic.py`);",
        "a test checks that every column of every committed table is here.",
        "",
        f"A number that does not exist (a run that never converges, a pair never updated) is a {NONE},",
        "not a float NaN, so that pandas, DuckDB, polars and Arrow agree on medians and means. States",
        "are numbered from 1 at the bottom-left, row by row upward; actions 1 East, 2 West, 3 South,",
        "4 North (README, Worlds). An episode is counted from 1; 'reward' is the unit of the rewards",
        "(+100 at a goal, -100 at a fail state) and of the Q values built from them.",
        "",
        "The notebooks' CSV files (`data/<notebook>*.csv`) each have a JSON sidecar with the",
        "parameters, versions and code commit that wrote them; their columns are explained in the",
        "notebook that writes them.",
        "",
        "## Per-run tables: one row per run",
        "",
        "`data/sweeps/factorial_ensemble.parquet`, `factorial_reconstruction.parquet`,",
        "`map_ensemble.parquet`, `statistics.parquet`, `stochastic.parquet`, `stochastic_favoured.parquet`",
        "and the inference's `inference_stage_one.parquet`, `inference_stage_two.parquet`,",
        "`inference_screen.parquet`, written by the sweep",
        "engine (`aql sweep SPEC --table FILE`, or `python -m aql.analysis.statistics study`). First",
        "who the run is, then every option of its `Config`, then what it did. `<s>` and `<a>` stand",
        "for a tracked pair's state and action (the study's `tracked_pairs`; by default the paper's",
        "Fig. 5 pairs).",
        "",
        *_table(run_columns()),
    ]
    for table, own in STOCHASTIC.items():
        also = [other for other, same in SAME_AS.items() if same == table]
        lines += ["", f"## `data/sweeps/{table}`"
                  + "".join(f" and `{other}`" for other in also), "",
                  *(["`" + "`, `".join(also) + "`: the same columns, from the study under the reading "
                     "the inference favours (`data/sweeps/stochastic_favoured.yaml`).", ""] if also else []),
                  "Written by `python -m aql.analysis.stochastic` (`make study-stochastic`) from the "
                  "stochastic study's store: the grid point's columns "
                  f"({', '.join(f'`{c}`' for c in POINT_COLUMNS)}, as above)"
                  + (", the run's `seed`," if table in PER_RUN else "")
                  + " then:", "", *_table(own)]
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m aql.report.codebook", description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="exit 1 if data/README.md is out of date")
    args = parser.parse_args(argv)
    text = render()
    if args.check:
        if not CODEBOOK.exists() or CODEBOOK.read_text(encoding="utf-8") != text:
            print(f"{CODEBOOK}: out of date; run python -m aql.report.codebook", file=sys.stderr)
            return 1
        return 0
    CODEBOOK.write_text(text, encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
