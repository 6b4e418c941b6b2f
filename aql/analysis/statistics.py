"""How sure the numbers are: bootstrap intervals of medians, paired comparisons, and the chance
that a single run, all the paper had, shows what it reports.

Convergence episodes here count a run that never converges as later than any
(:func:`aql.analysis.summaries.convergence_or_never`), so medians and
differences are defined for every run.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np
import pandas as pd

from .. import paper
from ..paths import write_atomically
from .summaries import convergence_or_never

PAPER_MARGIN = paper.MARGIN  # episodes by which the paper's accelerated run converged first


def median_interval(values, confidence: float = 0.95, resamples: int = 2000, seed: int = 0):
    """The median and its bootstrap confidence interval (percentile method, scipy; BCa fails on a
    median with ties) as (median, low, high)."""
    from scipy.stats import bootstrap

    values = np.asarray(values, dtype=float)
    if len(values) < 2 or np.all(values == values[0]):
        return float(np.median(values)), float(np.median(values)), float(np.median(values))
    result = bootstrap((values,), np.median, confidence_level=confidence, n_resamples=resamples,
                       method="percentile", random_state=np.random.default_rng(seed))
    low, high = result.confidence_interval
    return float(np.median(values)), float(low), float(high)


def paired(runs: pd.DataFrame, column: str = "convergence_stable") -> pd.DataFrame:
    """Q-learning and the accelerated algorithm on the same seeds (the same random streams):
    one row per seed with both convergence episodes and their difference (ql - aql)."""
    wide = {}
    for algorithm in ("ql", "aql"):
        part = runs[runs["algorithm"] == algorithm].sort_values("seed")
        wide[algorithm] = pd.Series(convergence_or_never(part, column), index=part["seed"].to_numpy())
    table = pd.DataFrame(wide).dropna()
    table["difference"] = table["ql"] - table["aql"]
    return table.rename_axis("seed").reset_index()


def paired_test(table: pd.DataFrame) -> dict:
    """Wilcoxon's signed-rank test of the paired differences, and the share of seeds on which
    each algorithm converges first."""
    from scipy.stats import wilcoxon

    d = table["difference"].to_numpy()
    nonzero = d[d != 0]
    p_value = float(wilcoxon(nonzero).pvalue) if len(nonzero) >= 10 else float("nan")
    return {"seeds": len(d), "aql_first": float((d > 0).mean()), "ql_first": float((d < 0).mean()),
            "ties": float((d == 0).mean()), "median_difference": float(np.median(d)),
            "wilcoxon_p": p_value}


def margin_probability(runs: pd.DataFrame, margin: float = PAPER_MARGIN,
                       column: str = "convergence_stable") -> dict:
    """The chance that one run of each algorithm shows the accelerated one converging at least
    ``margin`` episodes first (the paper's 287 - 81 = 206): over every pair of an independent
    Q-learning run and accelerated run (as the paper's two runs were), and over runs on the
    same seed. A run that never converges counts as later than any; a pair in which the
    accelerated run never converges never shows the margin."""
    ql = convergence_or_never(runs[runs["algorithm"] == "ql"], column)
    aql = convergence_or_never(runs[runs["algorithm"] == "aql"], column)
    episodes = int(runs["episodes"].iloc[0])
    aql_converged = aql[aql <= episodes]
    # P(ql - aql >= margin) over independent pairs, counting through the sorted Q-learning values
    ql_sorted = np.sort(ql)
    ahead = len(ql) - np.searchsorted(ql_sorted, aql_converged + margin, side="left")
    independent = float(ahead.sum() / (len(ql) * len(aql))) if len(ql) and len(aql) else np.nan
    same_seed = paired(runs, column)
    converged_pair = same_seed["aql"] <= episodes
    return {
        "margin": margin,
        "independent_pairs": independent,
        "same_seed": float(((same_seed["difference"] >= margin) & converged_pair).mean()),
    }


OPTION_COLUMNS = ("fail_ends_episode", "q_normal_on_fail", "q_fail_tau", "reblame", "p_fail_decay",
                  "blamed_pairs", "greedy_values", "max_steps", "max_steps_is_failure")


def worlds(factorial_cells, consistent, n_consistent: int) -> list[dict]:
    """The worlds of the statistics notebook: the reconstruction under the default readings and
    under the combination of readings whose accelerated median converges first in the factorial
    on it (``factorial_cells``: the readings notebook's table), and the first ``n_consistent`` cells
    the inference saved (``consistent``: :func:`aql.analysis.inference.consistent_readings`)."""
    from ..paths import PAPER_MAP

    found = [{"name": "the reconstruction, default readings", "map": str(PAPER_MAP), "options": {},
              "key": "reconstruction-default"}]
    cells = pd.read_csv(factorial_cells)
    aql = cells[(cells["algorithm"] == "aql") & cells["convergence_median"].notna()]
    if len(aql):
        best = aql.sort_values(["convergence_median", "converged"], ascending=[True, False],
                               kind="stable").iloc[0]
        options = {c: _plain(best[c]) for c in OPTION_COLUMNS}
        defaults = {"fail_ends_episode": True, "q_normal_on_fail": False, "q_fail_tau": "current",
                    "reblame": "replace", "p_fail_decay": 1.0, "blamed_pairs": "l+1",
                    "greedy_values": "total", "max_steps": 100_000, "max_steps_is_failure": False}
        changed = {k: v for k, v in options.items() if v != defaults[k]}
        found.append({"name": "the reconstruction, the accelerated algorithm's fastest readings",
                      "map": str(PAPER_MAP), "options": changed, "key": "reconstruction-fastest"})
    for rank, (path, name, options) in enumerate(consistent[:n_consistent], start=1):
        found.append({"name": f"consistent #{rank} ({name.split('_', 2)[2]})", "map": path,
                      "options": options, "key": name})
    return found


class StudyMismatch(ValueError):
    """A committed study table run for other worlds, seeds or root seed than those asked for."""


def world_identity(world: dict) -> dict:
    """A world as its study's sidecar records it: name, map relative to the repository, options."""
    from ..paths import ROOT

    path = Path(world["map"]).resolve()
    try:
        map_name = str(path.relative_to(ROOT))
    except ValueError:
        map_name = str(path)
    return {"name": world["name"], "map": map_name, "options": world["options"]}


def run_worlds(worlds: list[dict], n_seeds: int, root_seed: int, store_root: Path,
               progress=None) -> pd.DataFrame:
    """Both algorithms on each world, seeds 0 .. n_seeds - 1, through the sweep engine (one
    resumable store per world under ``store_root``): one row per run, with a column ``world``.
    ``progress(label)`` gives each world's progress callback."""
    from ..runs.engine import run_sweep
    from ..runs.spec import make_spec
    from ..world.grid import load_map

    tables = []
    for world in worlds:
        spec = make_spec([load_map(world["map"])], ["ql", "aql"], range(n_seeds),
                         root_seed=root_seed, readings=[(world["name"], world["options"])],
                         batch_seeds=100)
        sweep = run_sweep(spec, Path(store_root) / f"statistics-{world['key']}-{root_seed}-{n_seeds}",
                          jobs=2, progress=progress(f"statistics, {world['name']}") if progress else None)
        tables.append(sweep.table().assign(world=world["name"]))
    return pd.concat(tables, ignore_index=True)


def write_study(path: Path, worlds: list[dict], n_seeds: int, root_seed: int,
                store_root: Path, progress=None) -> pd.DataFrame:
    """:func:`run_worlds`, written to ``path`` (Parquet) with a sidecar naming the worlds."""
    from ..provenance import write_sidecar

    runs = run_worlds(worlds, n_seeds, root_seed, store_root, progress)
    path = Path(path)
    with write_atomically(path) as temporary:  # whole or absent, no temporary left behind
        runs.to_parquet(temporary, index=False, compression="zstd")
    from ..runs.spec import result_code_fingerprint

    write_sidecar(path, {"spec": "statistics", "runs": len(runs), "n_seeds": n_seeds,
                         "result_code_fingerprint": result_code_fingerprint(),
                         "root_seed": root_seed, "worlds": [world_identity(w) for w in worlds],
                         "make": "make study-statistics"})
    return runs


def read_study(path: Path, worlds: list[dict], n_seeds: int, root_seed: int) -> pd.DataFrame:
    """The committed study table at ``path``, after checking that its sidecar records exactly
    these worlds, seeds and root seed and that it holds every run of them (StudyMismatch if not:
    rerun ``make study-statistics``, or compute here with an empty ``runs_table``)."""
    path = Path(path)
    sidecar = path.with_suffix(".json")
    if not path.exists() or not sidecar.exists():
        raise StudyMismatch(f"{path}: no such study table with its sidecar; run make study-statistics "
                            "or set runs_table to '' to run the worlds here")
    recorded = json.loads(sidecar.read_text())["parameters"]
    asked = {"n_seeds": n_seeds, "root_seed": root_seed,
             "worlds": [world_identity(w) for w in worlds]}
    for key, value in asked.items():
        if json.loads(json.dumps(value)) != recorded.get(key):
            raise StudyMismatch(
                f"{path} was run for {key} = {recorded.get(key)!r}, not {value!r}; rerun make "
                "study-statistics (the worlds follow the readings notebook and the inference), or "
                "set runs_table to '' to run them here")
    runs = pd.read_parquet(path)
    counts = runs.groupby(["world", "algorithm"]).size()
    for world in worlds:
        for algorithm in ("ql", "aql"):
            if counts.get((world["name"], algorithm), 0) != n_seeds:
                raise StudyMismatch(f"{path}: {world['name']}, {algorithm}: "
                                    f"{counts.get((world['name'], algorithm), 0)} runs, not {n_seeds}")
    return runs


def _plain(value):
    if isinstance(value, (np.bool_, bool)):
        return bool(value)
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, (np.floating,)):
        return float(value)
    return value


def world_table(runs: pd.DataFrame, resamples: int = 2000) -> pd.DataFrame:
    """Per world: each algorithm's median convergence episode (never = later than any) with its
    95% bootstrap interval, the share converging, the paired comparison on the same seeds, and the
    chance that one run of each shows the paper's margin."""
    rows = []
    for world, group in runs.groupby("world", sort=False):
        episodes = int(group["episodes"].iloc[0])
        row = {"world": world, "map": group["map"].iloc[0], "seeds": group["seed"].nunique()}
        for algorithm in ("ql", "aql"):
            part = group[group["algorithm"] == algorithm]
            conv = convergence_or_never(part)
            median, low, high = median_interval(conv, resamples=resamples)
            row[f"{algorithm}_converged"] = float((conv <= episodes).mean())
            row[f"{algorithm}_median"] = median if median <= episodes else np.nan
            row[f"{algorithm}_ci_low"] = low if low <= episodes else np.nan
            row[f"{algorithm}_ci_high"] = high if high <= episodes else np.nan
            reached = part[part["final_greedy_end"] == "goal"]["final_greedy_steps"]
            row[f"{algorithm}_final_median"] = float(reached.median()) if len(reached) else np.nan
        test = paired_test(paired(group))
        row.update({"aql_first": test["aql_first"], "ql_first": test["ql_first"],
                    "same_episode": test["ties"], "median_difference": test["median_difference"],
                    "wilcoxon_p": test["wilcoxon_p"]})
        margin = margin_probability(group)
        row.update({"p_margin_independent": margin["independent_pairs"],
                    "p_margin_same_seed": margin["same_seed"]})
        rows.append(row)
    return pd.DataFrame(rows)


def main(argv=None) -> int:
    """``python -m aql.analysis.statistics study``: the statistics notebook's worlds, run and
    written to the committed table the notebook reads (``make study-statistics``)."""
    from ..paths import MAPS_DIR, ROOT, STORE_DIR, SWEEPS_DIR
    from .inference import consistent_readings

    parser = argparse.ArgumentParser(prog="python -m aql.analysis.statistics",
                                     description="the statistics notebook's study")
    commands = parser.add_subparsers(dest="command", required=True)
    study = commands.add_parser("study", help="run the worlds and write their per-run table")
    study.add_argument("--table", type=Path, default=SWEEPS_DIR / "statistics.parquet")
    study.add_argument("--store", type=Path, default=STORE_DIR, help="where the runs are kept")
    study.add_argument("--n-seeds", type=int, default=1000)
    study.add_argument("--root-seed", type=int, default=2008)
    study.add_argument("--consistent", type=int, default=1,
                       help="how many of the inference's most consistent cells")
    study.add_argument("--factorial-cells", type=Path,
                       default=ROOT / "data" / "readings_factorial_cells.csv")
    args = parser.parse_args(argv)
    if args.n_seeds < 10 or args.root_seed < 0 or not 0 <= args.consistent <= 10:
        parser.error("--n-seeds must be >= 10, --root-seed >= 0, --consistent in 0..10")
    if args.table.suffix != ".parquet":
        parser.error(f"--table {args.table}: expected a .parquet file")
    chosen = worlds(args.factorial_cells, consistent_readings(MAPS_DIR / "consistent"),
                    args.consistent)

    def progress(label):
        def report(done, total):
            print(f"{label}: {done}/{total} runs", file=sys.stderr)
        return report

    runs = write_study(args.table, chosen, args.n_seeds, args.root_seed, args.store, progress)
    print(f"statistics study: {len(runs)} runs on {len(chosen)} worlds -> {args.table}",
          file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
