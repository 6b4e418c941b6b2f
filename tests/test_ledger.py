"""The claims ledger (aql.analysis.ledger): one allowed verdict per claim, the evaluators on small
hand-made data, and a clear error for a missing data file."""

from __future__ import annotations

import math
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from aql.analysis import ledger
from aql.analysis.claims import CLAIMS
from aql.producers import NOTEBOOKS
from aql.analysis.ledger import (AGREES, DEPENDS, DIFFERS, UNTESTABLE, VERDICTS, MissingDataError,
                                 MissingFactError, Sources)
from aql.paths import DATA_DIR, SWEEPS_DIR
from aql.figures import ALGORITHM_STYLE

READINGS = {name: options for name, options in Sources().spec_readings("readings_reconstruction").items()}
ENSEMBLE = list(Sources().spec_readings("map_ensemble"))


def summary_row(reading, algorithm, converged, runs=200, median=float("nan"), final=float("nan"),
                at_optimum=0, same=False):
    return {"reading": reading, "algorithm": algorithm, "runs": runs, "converged": converged,
            "convergence_median": median, "convergence_q1": median, "convergence_q3": median,
            "converged_median": median, "reach_goal": converged, "final_median": final,
            "at_optimum": at_optimum, "goal_episodes_median": 0.0, "first_goal_median": float("nan"),
            "share_converged": converged / runs, "same_runs_as_default": same}


def stand_ins() -> dict[str, pd.DataFrame]:
    """Hand-made versions of the data files other notebooks are still to write, with their columns:
    the accelerated algorithm never converges under the defaults and converges first under #4."""
    rows = []
    for name, options in READINGS.items():
        alternative = options.get("q_normal_on_fail", False)
        rows.append(summary_row(name, "ql", 200, median=343.0, final=35.0, at_optimum=50,
                                same=name != "default readings"))
        rows.append(summary_row(name, "aql", 130 if alternative else 0, median=300.0 if alternative else float("nan"),
                                final=35.0 if alternative else float("nan"), at_optimum=40 if alternative else 0))
    levels = pd.DataFrame([
        {"factor": factor, "question": q, "level": str(level), "runs": 100, "share_converged": share,
         "convergence_median": float("nan"), "final_median": float("nan")}
        for factor, q, values in (("fail_ends_episode", 3, ((True, 0.1), (False, 0.0))),
                                  ("q_normal_on_fail", 4, ((False, 0.0), (True, 0.6))),
                                  ("greedy_values", 10, (("total", 0.2), ("normal", 0.4))))
        for level, share in values])
    cells = pd.DataFrame([{"map": "fig3_reconstruction", "fail_ends_episode": True, "q_normal_on_fail": qn,
                           "algorithm": "aql", "convergence_median": 300.0 if qn else float("nan"),
                           "converged": 10 if qn else 0, "runs": 20, "final_median": 35.0 if qn else float("nan"),
                           "ql_median": 343.0, "faster": "aql" if qn else "ql"} for qn in (False, True)])
    ensemble = pd.DataFrame([{"map": f"walls_{i:03d}", "family": "walls", "reading": r, "ql_median": 290.0,
                              "convergence_median": 200.0 + i, "faster": "aql", "final_median": 33.0,
                              "at_optimum": 30, "runs": 50} for r in ENSEMBLE for i in range(2)])
    by_reading = pd.DataFrame([{"reading": r, "aql": 1, "ql": 1, "tie": 0, "neither": 0, "cells": 2,
                                "share_aql_first": 0.5} for r in ENSEMBLE])
    maps = pd.DataFrame([{"map": "walls_000", "avoids_paper_pairs_within_35": True, "enterable_goals": 4},
                         {"map": "walls_001", "avoids_paper_pairs_within_35": False, "enterable_goals": 1}])
    predictive = pd.DataFrame([{"observations": "convergence and length", "reading": "all", "p_converges": 0.9,
                                "median": 100.0, "p_at_most_81": 0.5, "p_convergence_matches": 0.4,
                                "p_low": 0.3, "p_high": 0.5, "p_final_33": 0.3},
                               {"observations": "the text", "reading": "all", "p_converges": 0.5,
                                "median": 300.0, "p_at_most_81": 0.0, "p_convergence_matches": 0.0,
                                "p_low": 0.0, "p_high": 0.01, "p_final_33": 0.1}])
    statistics = pd.DataFrame([{"world": "the reconstruction, default readings", "map": "fig3_reconstruction",
                                "seeds": 100, "ql_converged": 1.0, "ql_median": 343.0, "ql_ci_low": 340.0,
                                "ql_ci_high": 346.0, "aql_converged": 0.0, "aql_median": float("nan"),
                                "aql_ci_low": float("nan"), "aql_ci_high": float("nan"), "aql_first": 0.0,
                                "ql_first": 1.0, "median_difference": -158.0, "wilcoxon_p": 1e-17,
                                "p_margin_independent": 0.0, "p_margin_same_seed": 0.0}])
    return {"readings": pd.DataFrame(rows), "readings_factorial_levels": levels,
            "readings_factorial_cells": cells, "map_ensemble": ensemble, "map_ensemble_by_reading": by_reading,
            "map_ensemble_maps": maps, "inference_predictive": predictive, "statistics": statistics,
            "cost": cost_table(60e-6)}


def cost_table(aql_seconds: float) -> pd.DataFrame:
    """A tiny data/cost.csv: both algorithms' trajectories on the reconstruction at c = 3 (2 seeds,
    1,000 steps; 10 failures on the accelerated agent's, 1 on Q-learning's), the step without
    the bookkeeping 50 ns on both, with it ``aql_seconds`` / 1,000 steps on the accelerated
    agent's (55 ns on Q-learning's), a blame 200 ns where it happens (10 more per failure in
    'each blame 11 times'), 300 ns for a full trace alone; and at c = 1 the accelerated agent's
    trajectories with the bookkeeping at 55 ns and a full blame alone 100 ns."""
    from aql.analysis import step_cost as sc

    def row(trajectories, contender, cpu, failures, c=3, **more):
        work = {sc.PLAIN: 0, sc.NO_BLAME: 0, sc.REPEATED_BLAME: sc.BLAME_REPEATS}.get(contender, 1)
        return {"map": "fig3_reconstruction", "states": 400, "trajectories": trajectories, "c": c,
                "seeds": 2, "contender": contender, "repeats": 3, "training_steps": 1000, "calls": 0,
                "blames_per_failure": work, "greedy_per_episode": 0, "failures": failures,
                "blamed_pairs": 7 * failures, "greedy_actions": 0, "agreeing_steps": 1000,
                "cpu_seconds": cpu, "cpu_seconds_min": cpu, "wall_seconds": cpu} | more

    rows = []
    for trajectories, c, book, failures in (("aql", 3, aql_seconds, 10), ("ql", 3, 55e-6, 1),
                                            ("aql", 1, 55e-6, 10)):
        rows += [row(trajectories, sc.PLAIN, 50e-6, 0, c=c, blamed_pairs=0),
                 row(trajectories, sc.BOOKKEEPING, book, failures, c=c),
                 row(trajectories, sc.NO_BLAME, 50e-6, failures, c=c),
                 row(trajectories, sc.REPEATED_BLAME, book + failures * 10 * 200e-9, failures, c=c)]
    rows.append(row("aql", sc.BOOKKEEPING_GREEDY, aql_seconds + 100e-6, 10, greedy_actions=400,
                    greedy_per_episode=10))
    rows.append(row("ql", sc.PLAIN_GREEDY, 50e-6 + 200e-6, 0, greedy_actions=2000,
                    greedy_per_episode=10))
    for c, seconds in ((1, 1e-3), (3, 3e-3)):
        rows.append(row("", sc.BLAME_FULL, seconds, 10_000, c=c, map="", seeds=0, training_steps=0,
                        calls=10_000, blamed_pairs=10_000 * (2 * c + 1), agreeing_steps=0))
    return pd.DataFrame(rows, columns=list(sc.COLUMNS))


def write(folder: Path, tables: dict[str, pd.DataFrame]) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    for name, table in tables.items():
        table.to_csv(folder / f"{name}.csv", index=False)
    return folder


@pytest.fixture(scope="module")
def measured(tmp_path_factory) -> Path:
    """data/claims_measured.csv from a tiny run of this notebook's study (3 seeds)."""
    import aql
    from aql.analysis.facts import Facts
    from aql.runs.engine import run_sweep
    from aql.world.transitions import build_world

    folder = tmp_path_factory.mktemp("measured")
    config = aql.Config()
    specs = ledger.study_specs(3, 2008, 2)
    specs["start"] = ledger.start_specs(2, 2008)
    tables = {name: run_sweep(spec, folder / "store" / name, jobs=1).table(episodes=True)
              for name, spec in specs.items()}
    f = Facts()
    ledger.study_facts(tables["main"], config.c, f)
    ledger.schedule_facts(tables["schedules"], tables["main"], f)
    ledger.identity_facts(tables["identity"], f)
    kept, worlds = {}, {}
    for source in ledger.study_sources():
        grid = source.grid()
        worlds[source.name] = build_world(grid)
        for variant, (algorithm, reading) in ledger.VARIANTS.items():
            options = {"q_normal_on_fail": True} if reading == ledger.QNOF else {}
            kept[(source.name, variant)] = [aql.run(algorithm, s, config.replace(**options), grid) for s in range(2)]
    ledger.table_run_facts(kept, worlds, config.tau_min, f)
    grid = aql.load_map()
    ledger.setup_facts(config, grid, build_world(grid), kept[(ledger.RECONSTRUCTION, "ql")][0], f)
    ledger.style_facts(ALGORITHM_STYLE, f)
    ledger.start_facts(tables["start"], tables["main"], f)
    ledger.theorem_facts(ledger.study_sources(), config, f, episodes=300, seeds=1)
    ledger.gamma_facts(build_world(grid), facts=f)
    ledger.on_policy_facts(build_world(grid), config.gamma, facts=f)
    ledger.c_facts(f, sizes=(8, 10), values=(1, 3), episodes=200, seeds=2)
    curves = ledger.episode_curves(tables["main"])
    write(folder / "data", {"claims_measured": f.table()})
    curves.to_csv(folder / "curves.csv", index=False)
    return folder


@pytest.fixture()
def full_data(tmp_path, measured) -> Path:
    """The repository's data files, this notebook's measured facts, and stand-ins for the files the
    other notebooks have not written yet."""
    folder = tmp_path / "data"
    folder.mkdir()
    for path in DATA_DIR.glob("*.csv"):
        if not path.name.startswith("claims"):
            (folder / path.name).symlink_to(path)
    shutil.copy(measured / "data" / "claims_measured.csv", folder)
    write(folder, {name: table for name, table in stand_ins().items() if not (folder / f"{name}.csv").exists()})
    return folder


# --- the inventory ---------------------------------------------------------------------------------

def test_every_claim_has_exactly_one_evaluator():
    ids = [c.id for c in CLAIMS]
    assert set(ledger.EVALUATORS) == set(ids)
    assert len(ids) == len(set(ids))
    with pytest.raises(ValueError, match="two evaluators"):
        ledger.evaluates(ids[0])(lambda src: None)


def test_every_claim_gets_exactly_one_allowed_verdict(full_data):
    table = ledger.build_ledger(Sources(full_data))
    assert list(table.columns) == list(ledger.LEDGER_COLUMNS)
    assert table["id"].tolist() == [c.id for c in CLAIMS]
    assert table["verdict"].isin(VERDICTS).all()
    assert table["notebook"].isin(list(NOTEBOOKS) + [""]).all()
    for claim, row in zip(CLAIMS, table.itertuples()):
        if not claim.testable:
            assert row.verdict == UNTESTABLE, claim.id
        if row.verdict != UNTESTABLE:
            assert row.ours and row.source, claim.id  # a verdict quotes numbers from a data file
        for name in row.source.split():
            assert name.startswith("data/") and name.endswith(".csv"), (claim.id, name)
    summary = ledger.summary(table)
    assert summary.set_index("scope").loc["all", "claims"] == len(CLAIMS)
    text = ledger.ledger_verdict(table)
    assert str(len(CLAIMS)) in text.text and not text.facts.empty


def test_untestable_claims_need_no_data(tmp_path):
    src = Sources(tmp_path)
    for claim in CLAIMS:
        if not claim.testable:
            assert ledger.evaluate(claim, src)["verdict"] == UNTESTABLE
    assert list(tmp_path.iterdir()) == []


def test_rules_table_is_rules():
    table = ledger.rules_table()
    assert table["rule"].tolist() == list(ledger.RULES)
    for name, value in zip(table["rule"], table["value"]):
        assert ledger.parse_value(value) == ledger.rule(name)


# --- a missing data file ----------------------------------------------------------------------------

def test_a_missing_data_file_is_a_clear_error_naming_it(tmp_path):
    src = Sources(tmp_path)
    with pytest.raises(MissingDataError, match=r"readings\.csv is missing: it is written by notebooks/readings"
                                               r"\.ipynb; run `python -m aql reproduce readings` first"):
        src.table("readings")
    with pytest.raises(MissingDataError, match=r"cost\.csv is missing: it is written by benchmarks/cost\.py "
                                               r"\(make benchmark\); run benchmarks/cost\.py \(make benchmark\) first"):
        ledger.entry("aql-cost-almost-same", src)
    with pytest.raises(MissingDataError, match="claims_measured.csv is missing: it is written by notebooks/claims"):
        ledger.build_ledger(src)


def test_missing_files_can_be_marked_instead(tmp_path):
    table = ledger.build_ledger(Sources(tmp_path), on_missing="mark")
    marked = table[table["verdict"] == ""]
    assert len(marked) and marked["note"].str.startswith("missing: ").all()
    assert (table.loc[table["verdict"] != "", "verdict"] == UNTESTABLE).all()


def test_a_missing_row_or_fact_names_the_file(tmp_path):
    write(tmp_path, {"fig3_map_verdict": pd.DataFrame({"fact": ["size_holds"], "value": ["True"],
                                                       "meaning": ["m"]})})
    with pytest.raises(MissingFactError, match=r"data/fig3_map_verdict\.csv has no fact 'fail_states_holds'"):
        ledger.entry("fig3-caption-20x20", Sources(tmp_path))


def test_writers_of_the_files_read():
    assert ledger.writer_of("readings_factorial_cells") == "notebooks/readings.ipynb"
    assert ledger.writer_of("map_ensemble_by_reading") == "notebooks/map_ensemble.ipynb"
    assert ledger.writer_of("fig4_learning_curve_verdict") == "notebooks/fig4_learning_curve.ipynb"
    assert ledger.notebook_of("benchmark") == ""
    assert ledger.writer_of("cost") == "benchmarks/cost.py (make benchmark)" and ledger.notebook_of("cost") == ""
    assert ledger.notebook_of("claims_measured") == "claims"


def test_claims_data_are_read_from_the_notebooks_own_folder(tmp_path):
    src = Sources(tmp_path / "a", own_dir=tmp_path / "b")
    assert src.path("claims_measured").parent == tmp_path / "b"
    assert src.path("readings").parent == tmp_path / "a"


# --- the evaluators on hand-made data -------------------------------------------------------------

def facts(**values) -> pd.DataFrame:
    return pd.DataFrame({"fact": list(values), "value": [str(v) for v in values.values()],
                         "meaning": ["hand-made"] * len(values)})


def test_parse_value_and_numbers():
    assert [ledger.parse_value(v) for v in ("3", "0.5", "True", "", "nan", "a b")][:4] == [3, 0.5, True, None]
    assert math.isnan(ledger.parse_value("nan")) and ledger.parse_value("a b") == "a b"
    assert ledger.num(1000) == "1,000" and ledger.num(343.0) == "343" and ledger.num(0.0343) == "0.0343"
    assert ledger.episode(float("nan")) == "never" and ledger.pct(0.495) == "50%"
    assert ledger.quoted_numbers("params-c-pmin-pmax") == [3.0, 0.1, 0.9]
    assert ledger.quoted_numbers("greedy-cap-1000") == [1000.0]


def test_over_and_combine():
    assert ledger.over([("a", True), ("b", True)]) == AGREES
    assert ledger.over([("a", False), ("b", False)]) == DIFFERS
    assert ledger.over([("a", True), ("b", False)]) == DEPENDS
    assert ledger.combine(AGREES, DEPENDS) == DEPENDS and ledger.combine(DEPENDS, DIFFERS) == DIFFERS
    assert ledger.combine(AGREES, AGREES) == AGREES and ledger.combine(UNTESTABLE) == UNTESTABLE
    note = ledger.split_note([(("m1", "default"), True), (("m1", "#4"), False), (("m2", "#4"), True)])
    assert note == "holds for m1 (default) and m2 (#4); not for m1 (#4)"


def readings_table(aql_default, aql_alternative, alternative="#4 QN also updated on a fail move"):
    return pd.DataFrame([summary_row("default readings", "ql", 200, median=343.0, final=35.0),
                         summary_row("default readings", "aql", *aql_default),
                         summary_row(alternative, "ql", 200, median=343.0, final=35.0, same=True),
                         summary_row(alternative, "aql", *aql_alternative)])


def with_levels(folder, readings):
    return write(folder, {"readings": readings, "readings_factorial_levels": stand_ins()["readings_factorial_levels"]})


def test_a_claim_stating_one_reading_depends_on_it_only_if_the_results_differ(tmp_path):
    claim = next(c for c in CLAIMS if c.id == "table2-qn-else-branch")
    differ = with_levels(tmp_path / "a", readings_table((0,), (130, 200, 300.0)))
    assert ledger.evaluate(claim, Sources(differ))["verdict"] == DEPENDS
    same = with_levels(tmp_path / "b", readings_table((120, 200, 310.0), (125, 200, 305.0)))
    entry = ledger.evaluate(claim, Sources(same))
    assert entry["verdict"] == AGREES and "the same under both" in entry["note"]
    assert entry["source"] == "data/readings.csv data/readings_factorial_levels.csv"


@pytest.mark.parametrize("aql_seconds, verdict, ratio, outside, judged", [
    (60e-6, AGREES, "1.2", "1.16", "1.16"),  # 60 ns; less 0.01 blames per step x 200 ns: 58 ns = 1.16 x 50
    (90e-6, DIFFERS, "1.8", "1.76", "1.76"),  # 90 ns; 88 ns = 1.76 x 50
    (50e-6, AGREES, "1", "0.96", "1.1"),  # Q-learning's trajectories decide: 55 - 0.2 = 54.8 ns, 1.096 x 50
])
def test_cost_on_the_same_trajectories(tmp_path, aql_seconds, verdict, ratio, outside, judged):
    measured = facts(c=3)
    folder = write(tmp_path, {"cost": cost_table(aql_seconds), "claims_measured": measured})
    entry = ledger.entry("aql-cost-almost-same", Sources(folder))
    assert entry.verdict == verdict
    aql_ns = f"{aql_seconds * 1e6:.1f}"
    assert (f"on the accelerated agent's trajectories 50.0 ns without the fail-value bookkeeping, {aql_ns} ns "
            f"with it (ratio {ratio}; {outside} less its blames, 1% of the steps); on Q-learning's 50.0 and "
            f"55.0 ns (1.1; 1.1)") in entry.numbers
    assert "costs 1x" in entry.numbers  # no blame: 50 ns, as without the bookkeeping
    assert "A blame: 200 ns where it happens (7 pairs on average), 300 ns for a full trace of 2c + 1 = 7 pairs" \
        in entry.numbers
    # c = 1: 55 - 0.01 x 200 = 53 ns, 1.06 x 50
    assert f"c = 1, 3: ratio less blames 1.06, {outside}; a full blame 100, 300 ns" in entry.numbers
    assert "greedy runs, timed apart: 0.005 ms a run" in entry.numbers
    assert f"(the larger: {judged})" in entry.note and "make benchmark" in entry.note


def test_cost_needs_both_trajectories(tmp_path):
    table = cost_table(60e-6)
    folder = write(tmp_path, {"cost": table[table["trajectories"] != "ql"], "claims_measured": facts(c=3)})
    with pytest.raises(MissingFactError, match="both algorithms' trajectories on fig3_reconstruction at c = 3"):
        ledger.entry("aql-cost-almost-same", Sources(folder))


def cell_facts(maps, **per_variant):
    values = {"study_maps": ", ".join(maps), "study_seeds": 2}
    for m in maps:
        for variant, quantities in per_variant.items():
            for quantity, value in quantities.items():
                values[f"{m}|{variant}|{quantity}"] = value
    return facts(**values)


def test_qf_predicts_by_the_share_of_fail_moves_already_blamed(tmp_path):
    share = {"foreseen_share": 0.9, "fail_share_201_end": 0.5}
    table = cell_facts(["m1", "m2"], ql={"feared_share": 0.5, "fail_share_201_end": 0.1}, aql=share,
                       aql_qnof={**share, "foreseen_share": 0.3})
    entry = ledger.entry("qf-predicts-fail-few-steps", Sources(write(tmp_path, {"claims_measured": table})))
    assert entry.verdict == DEPENDS
    assert "holds for m1 (default) and m2 (default); not for m1 (#4) and m2 (#4)" in entry.note


def test_more_exploratory_needs_more_pairs_and_states(tmp_path):
    q = {"pairs_visited_by_200_median": 1000, "states_visited_by_200_median": 300, "pairs_visited_median": 1300}
    more = {"pairs_visited_by_200_median": 1100, "states_visited_by_200_median": 320, "pairs_visited_median": 1300}
    same = {"pairs_visited_by_200_median": 1010, "states_visited_by_200_median": 300, "pairs_visited_median": 1300}
    a = write(tmp_path / "a", {"claims_measured": cell_facts(["fig3_reconstruction"], ql=q, aql=more, aql_qnof=more)})
    b = write(tmp_path / "b", {"claims_measured": cell_facts(["fig3_reconstruction"], ql=q, aql=same, aql_qnof=same)})
    assert ledger.entry("more-exploratory-iv-b", Sources(a)).verdict == AGREES
    assert ledger.entry("more-exploratory-iv-b", Sources(b)).verdict == DIFFERS


def test_ql_always_fell_early(tmp_path):
    q = {"fail_share_early": 1.0, "no_goal_early": 2, "runs": 2, "first_goal_median": 250.0}
    early = {"fail_share_early": 0.9, "no_goal_early": 1, "runs": 2, "first_goal_median": 15.0}
    a = write(tmp_path / "a", {"claims_measured": cell_facts(["m1"], ql=q)})
    assert ledger.entry("ql-always-fell-early", Sources(a)).verdict == AGREES
    values = {"study_maps": "m1, m2", **{f"m1|ql|{k}": v for k, v in q.items()},
              **{f"m2|ql|{k}": v for k, v in early.items()}}
    b = write(tmp_path / "b", {"claims_measured": facts(**values)})
    entry = ledger.entry("ql-always-fell-early", Sources(b))
    assert entry.verdict == DEPENDS and "not for m2" in entry.note


def test_the_paper_s_single_run_against_our_medians(tmp_path):
    """Q-learning's 287: differs on the reconstruction (median 343); depends when some generated
    maps' medians lie within the tolerance."""
    readings = pd.DataFrame([summary_row("default readings", "ql", 200, median=343.0)])

    def verdict(map_median):
        folder = tmp_path / str(map_median)
        folder.mkdir()
        for name in ("fig4_learning_curve_verdict", "fig4_learning_curve_headline"):
            (folder / f"{name}.csv").symlink_to(DATA_DIR / f"{name}.csv")
        ensemble = stand_ins()["map_ensemble"].assign(ql_median=map_median)
        write(folder, {"readings": readings, "map_ensemble": ensemble})
        return ledger.entry("ql-convergence-287", Sources(folder))

    near, far = verdict(290.0), verdict(400.0)
    assert near.verdict == DEPENDS and "some generated maps" in near.note
    assert far.verdict == DIFFERS and "343 [" in far.numbers


def test_reward_above_every_path_of_its_length_differs(tmp_path):
    f = facts(reward_ql_paper=975.7, reward_ql_length=35.0, reward_ql_formula=974.97, reward_ql_qn_max=974.97,
              reward_ql_qn_median=974.97, reward_ql_seeds=289.0, reward_ql_n_fit=35.28, seeds=1000)
    values = {"study_maps": "m1", "study_seeds": 2, "m1|ql|reward|runs_at_length": 2}
    for name in ledger.REWARD_READINGS:
        for what, value in (("nearest", 974.97), ("min", 970.0), ("max", 974.97)):
            values[f"m1|ql|reward|{name}|{what}"] = value
    folder = write(tmp_path, {"fig4_learning_curve_verdict": f, "claims_measured": facts(**values)})
    entry = ledger.entry("ql-total-reward-975-7", Sources(folder))
    assert entry.verdict == DIFFERS and "0.73 from it" in entry.note


def test_setup_numbers_come_from_the_quote_and_the_config(tmp_path):
    f = facts(**{"config|c": 3, "config|p_min": 0.1, "config|p_max": 0.8})
    entry = ledger.entry("params-c-pmin-pmax", Sources(write(tmp_path, {"claims_measured": f})))
    assert entry.verdict == DIFFERS and "p_max = 0.8" in entry.numbers and "the paper: 3, 0.1, 0.9" in entry.numbers


def test_study_facts_of_the_tiny_run(measured):
    table = ledger.FactTable("claims_measured", pd.read_csv(measured / "data" / "claims_measured.csv", dtype=str,
                                                            keep_default_na=False))
    assert table["world|cells_with_4_actions"] == 324 and table["world|corner_actions"] == 2
    assert table["nofail|default|identical"] == table["nofail|default|seeds"] == 2
    assert table["fig3_reconstruction|ql|fails_foreseen"] == 0  # Q-learning never blames a pair
    assert table["fig3_reconstruction|aql|fails_feared"] == 0  # #4's default: QN never sees the -100
    assert 0 <= table["fig3_reconstruction|aql|foreseen_share"] <= 1
    curves = pd.read_csv(measured / "curves.csv")
    assert set(curves["variant"]) == set(ledger.VARIANTS) and curves["episode"].max() == 500
    assert np.all(np.diff(curves[(curves["maps"] == "the reconstruction") & (curves["variant"] == "ql")]
                          ["pairs_visited_median"]) >= 0)


def test_the_spec_files_name_the_readings_the_ledger_uses():
    src = Sources()
    assert src.reading_named("readings_reconstruction") == "default readings"
    for options in ({"q_normal_on_fail": True}, {"fail_ends_episode": False}, {"greedy_values": "normal"},
                    {"max_steps": 1000, "max_steps_is_failure": True},
                    {"q_normal_on_fail": True, "greedy_values": "normal"}):
        src.reading_named("readings_reconstruction", **options)
    assert (SWEEPS_DIR / "map_ensemble.yaml").is_file()


def test_depends_by_share_counts_each_band_by_hand():
    """Five weighed rows and one without a share: 0.95 -> 90% or more; 0.9 (the edge) too; 0.52 ->
    50-90%; 0.16 and 0.1 (the edge) -> 10-50%; 0.02 -> below 10%; NaN is not counted."""
    from aql.notebook.readme import depends_by_share

    rows = pd.DataFrame({"p_holds_given_ql": [0.16, 0.95, np.nan, 0.52, 0.9, 0.02, 0.1]})
    assert depends_by_share(rows) == {"90% or more": 2, "50-90%": 1, "10-50%": 2, "below 10%": 1}
    assert depends_by_share(rows.iloc[:0]) == {"90% or more": 0, "50-90%": 0, "10-50%": 0,
                                               "below 10%": 0}
