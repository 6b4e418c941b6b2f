"""The sweep engine: spec checks naming the key, determinism, resume after any interruption,
damaged partitions, the lock, prompt stops without orphans, Dask equal to local processes."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import psutil
import pytest
import yaml

import aql.runs.engine as engine
from aql import Config
from aql.runs.spec import SpecError, format_seeds, load_spec, parse_seeds, parse_spec
from aql.runs.store import StoreError, locked, part_path

ROOT = Path(__file__).resolve().parents[1]

SMALL = {
    "name": "small",
    "maps": ["fig3_reconstruction"],
    "algorithms": ["ql", "aql"],
    "seeds": "0-5",
    "episodes": 40,
    "readings": [{"name": "default"}, {"name": "#3 alternative", "fail_ends_episode": False}],
    "options": {"q_normal_on_fail": [False, True]},
    "batch_seeds": 2,
}
# Slow enough to interrupt: ~40 tasks of Q-learning with the paper's 500 episodes.
SLOW = {"name": "slow", "maps": ["fig3_reconstruction"], "algorithms": ["ql"], "seeds": "0-79",
        "batch_seeds": 2}


def write_spec(folder: Path, data: dict, name="spec.yaml") -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / name
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def table_of(store: Path) -> pd.DataFrame:
    return engine.load_runs(store)


@pytest.fixture(scope="module")
def small_reference(tmp_path_factory):
    folder = tmp_path_factory.mktemp("reference")
    sweep = engine.run_sweep(parse_spec(SMALL), folder / "store", jobs=1)
    engine.write_runs(sweep)
    return table_of(folder / "store")


# --- the spec ---------------------------------------------------------------------------------

@pytest.mark.parametrize("change, message", [
    ({"option": {}}, r"unknown key 'option'"),
    ({"algorithms": ["sarsa"]}, r"algorithms: unknown algorithm 'sarsa'"),
    ({"algorithms": []}, r"algorithms: expected a non-empty list"),
    ({"seeds": "5-1"}, r"seeds: 5-1: a range A-B needs"),
    ({"seeds": [1, 1]}, r"seeds: a seed is repeated"),
    ({"seeds": []}, r"seeds: no seeds"),
    ({"root_seed": -3}, r"root_seed: expected an integer >= 0"),
    ({"batch_seeds": 0}, r"batch_seeds: expected an integer >= 1"),
    ({"options": {"q_normal_on_fail": []}}, r"options.q_normal_on_fail: an empty list makes the grid empty"),
    ({"options": {"p_min": [0.1, 1.5]}}, r"options.p_min: p_min must be in \(0, 1\), got 1.5"),
    ({"options": {"reblame": ["sometimes"]}}, r"options.reblame: reblame must be one of"),
    ({"options": {"alpha": ["high"]}}, r"options.alpha: alpha must be float"),
    ({"options": {"learning_rate": [0.5]}}, r"options.learning_rate: unknown option 'learning_rate'"),
    ({"options": {"p_min": 0.95}}, r"combination .* is invalid: p_min must be below p_max, got p_min=0.95 >= p_max=0.9"),
    ({"options": {"p_min": 0.9, "p_max": 0.1}}, r"p_min must be below p_max, got p_min=0.9 >= p_max=0.1"),
    ({"options": {"p_min": [0.5], "p_max": [0.4]}}, r"a combination of the readings and options is invalid: p_min must be below p_max"),
    ({"readings": [{"name": "a", "fail_ends_episode": [True, False]}]}, r"readings\[0\].fail_ends_episode: a reading sets one value"),
    ({"readings": [{"fail_ends_episode": False}]}, r"readings\[0\]: expected a mapping with a name"),
    ({"readings": [{"name": "x", "q_normal_on_fail": True}]}, r"readings\[0\].q_normal_on_fail: also set in options"),
    ({"maps": []}, r"maps: expected a non-empty list"),
    ({"maps": ["no_such_map"]}, r"maps\[0\]: no map file .* and no built-in map 'no_such_map'"),
    ({"maps": [{"glob": "nothing/*.txt"}]}, r"maps\[0\].glob: 'nothing/\*.txt' matches no file"),
    ({"maps": [{"generate": {"count": 0}}]}, r"maps\[0\].generate.count: expected an integer >= 1"),
    ({"maps": [{"generate": {"count": 3, "only": ["walls_003"]}}]},
     r"maps\[0\].generate.only: 'walls_003' is not one of the maps this block draws"),
    ({"maps": [{"generate": {"count": 3, "only": ["walls_001", "walls_001"]}}]},
     r"maps\[0\].generate.only: a map is named twice"),
    ({"maps": [{"generate": {"count": 3, "only": "walls_001"}}]},
     r"maps\[0\].generate.only: expected a non-empty list of map names"),
    ({"maps": ["fig3_reconstruction", "fig3_reconstruction"]}, r"two maps are named 'fig3_reconstruction' with the same options"),
    ({"record_episodes": ["q_values"]}, r"record_episodes: unknown array 'q_values'"),
    ({"episodes": 10, "options": {"episodes": [5]}}, r"episodes: given twice"),
])
def test_spec_rejects_with_the_key_named(tmp_path, change, message):
    data = dict(SMALL, **change)
    path = write_spec(tmp_path, data)
    with pytest.raises(SpecError, match=message) as info:
        load_spec(path)
    assert str(info.value).startswith(str(path)), info.value  # the file is named too


@pytest.mark.parametrize("seeds, text", [
    (list(range(1000)), "0-999"),
    ([0, 1, 2, 7, 9, 10], "0-2,7,9-10"),
    ([5], "5"),
    ([3, 1, 2], "3,1-2"),  # the order kept: a run is a range only where it ascends by one
    ([10, 11, 4, 5, 6, 100], "10-11,4-6,100"),
])
def test_seeds_are_written_as_ranges_and_read_back_the_same(seeds, text):
    assert format_seeds(seeds) == text
    assert parse_seeds(text) == seeds


@pytest.mark.parametrize("text, message", [
    ("0-4,3", "a seed is repeated"), ("4-2,7", "4-2: a range A-B needs"),
    ("0-1-2", "expected a range A-B or a comma list"), ("0-999999,5-9", "1,000,005 seeds"),
])
def test_seed_ranges_in_a_list_are_checked(text, message):
    with pytest.raises(SpecError, match=message):
        parse_seeds(text)


def test_spec_missing_key_and_bad_yaml(tmp_path):
    data = {k: v for k, v in SMALL.items() if k != "algorithms"}
    with pytest.raises(SpecError, match="missing key 'algorithms'"):
        load_spec(write_spec(tmp_path, data))
    bad = tmp_path / "bad.yaml"
    bad.write_text("maps: [fig3_reconstruction\nalgorithms: [ql]\n")
    with pytest.raises(SpecError, match=r"bad.yaml:\d+:\d+: not valid YAML"):
        load_spec(bad)
    with pytest.raises(SpecError, match="no such spec file"):
        load_spec(tmp_path / "absent.yaml")


def test_spec_grid_and_shared_tasks():
    spec = parse_spec(SMALL)
    points = spec.points()
    assert len(points) == 2 * 2 * 2  # readings x q_normal_on_fail x algorithms
    _, keys, tasks = engine.plan(spec)
    # q_normal_on_fail cannot change Q-learning's runs: its tasks are shared, 3 tasks per seed
    # batch instead of 4 per reading
    assert len(tasks) == 2 * 3 * 3  # readings x (ql, aql False, aql True) x 3 batches of 2 seeds
    ql = [k for p, k in zip(points, keys) if p.algorithm == "ql" and p.reading == "default"]
    assert ql[0] == ql[1]


def test_generate_only_keeps_the_named_maps_as_drawn():
    every = parse_spec(dict(SMALL, maps=[{"generate": {"count": 4, "root_seed": 5, "families": ["walls", "mixed"]}}]))
    some = parse_spec(dict(SMALL, maps=[{"generate": {"count": 4, "root_seed": 5, "families": ["walls", "mixed"],
                                                      "only": ["mixed_002", "walls_001"]}}]))
    assert [s.name for s in some.sources] == ["walls_001", "mixed_002"]  # in the order drawn
    texts = {s.name: s.text for s in every.sources}
    assert all(s.text == texts[s.name] for s in some.sources)


def test_a_map_may_be_listed_again_under_other_fixed_options():
    spec = parse_spec(dict(SMALL, maps=[{"map": "fig3_reconstruction", "options": {"fail_ends_episode": True}},
                                        {"map": "fig3_reconstruction", "options": {"fail_ends_episode": False}}]))
    configs = {p.config.fail_ends_episode for p in spec.points()}
    assert configs == {True, False}


def test_spec_files_shipped_are_valid():
    specs = sorted((ROOT / "data" / "sweeps").glob("*.yaml"))
    for path in specs:
        load_spec(path)


# --- determinism ---------------------------------------------------------------------------------

def test_table_is_the_same_whatever_the_jobs_and_batches(tmp_path, small_reference):
    for jobs, batch in ((2, 2), (2, 5), (1, 6)):
        store = tmp_path / f"j{jobs}b{batch}"
        sweep = engine.run_sweep(parse_spec(dict(SMALL, batch_seeds=batch)), store, jobs=jobs)
        engine.write_runs(sweep)
        pd.testing.assert_frame_equal(table_of(store), small_reference, check_exact=True)


def test_rows_are_the_single_runs(small_reference):
    from aql.runs.records import run_row

    row = small_reference[(small_reference["algorithm"] == "aql")
                          & (small_reference["reading"] == "default")
                          & small_reference["q_normal_on_fail"]].iloc[3]
    record = aql_run("aql", int(row["seed"]), Config(episodes=40, q_normal_on_fail=True))
    for name, value in run_row(record).items():
        assert row[name] == value or (pd.isna(row[name]) and pd.isna(value)), name


def aql_run(*args, **kwargs):
    import aql

    return aql.run(*args, **kwargs)


def test_rerun_reuses_every_task(tmp_path, monkeypatch):
    store = tmp_path / "store"
    engine.run_sweep(parse_spec(SMALL), store, jobs=1)
    monkeypatch.setattr(engine, "compute_task", lambda *a: pytest.fail("a task was recomputed"))
    engine.run_sweep(parse_spec(SMALL), store, jobs=1)


# --- damaged or foreign partitions ----------------------------------------------------------

def test_damaged_and_swapped_partitions_are_named_and_recomputed(tmp_path, small_reference, capfd):
    store = tmp_path / "store"
    sweep = engine.run_sweep(parse_spec(SMALL), store, jobs=1)
    keys = list(sweep.tasks)
    truncated, swapped, donor = (part_path(store / "parts", k) for k in keys[:3])
    truncated.write_bytes(truncated.read_bytes()[:200])  # cut short
    shutil.copyfile(donor, swapped)  # a valid partition of another task
    sweep = engine.run_sweep(parse_spec(SMALL), store, jobs=1)
    err = capfd.readouterr().err
    assert f"{truncated}: unreadable" in err and "recomputing" in err
    assert f"{swapped}: written for another task" in err
    engine.write_runs(sweep)
    pd.testing.assert_frame_equal(table_of(store), small_reference, check_exact=True)


def test_a_partition_damaged_after_the_check_is_recomputed_when_read(tmp_path, small_reference, capfd):
    store = tmp_path / "store"
    sweep = engine.run_sweep(parse_spec(SMALL), store, jobs=1)
    path = part_path(store / "parts", list(sweep.tasks)[4])
    path.write_bytes(b"PAR1 not really")
    engine.write_runs(sweep)
    assert f"{path}: unreadable" in capfd.readouterr().err
    pd.testing.assert_frame_equal(table_of(store), small_reference, check_exact=True)


def test_the_table_of_every_run_carries_no_partition_footer(tmp_path):
    """The first partition's task key, seeds and checksums would otherwise ride along in the
    combined table's schema, as if they described it."""
    import pyarrow.parquet as pq

    sweep = engine.run_sweep(parse_spec(SMALL), tmp_path / "store", jobs=1)
    path, rows = engine.write_runs(sweep)
    metadata = pq.read_schema(path).metadata or {}
    assert rows == len(table_of(tmp_path / "store")) > 0
    assert not any(key.startswith(b"aql_") for key in metadata), sorted(metadata)


# --- the lock ------------------------------------------------------------------------------------

def test_a_second_writer_is_refused(tmp_path):
    store = tmp_path / "store"
    with locked(store):
        with pytest.raises(StoreError, match="another sweep is writing here"):
            engine.run_sweep(parse_spec(SMALL), store, jobs=1)
        spec = write_spec(tmp_path, SMALL)
        result = subprocess.run([sys.executable, "-m", "aql", "sweep", str(spec), "--out", str(store)],
                                capture_output=True, text=True, timeout=120)
        assert result.returncode == 2
        assert "another sweep is writing here" in result.stderr
        assert len(result.stderr.strip().splitlines()) == 1, result.stderr
    assert not (store / "runs.parquet").exists()


# --- interruptions ---------------------------------------------------------------------------------

def start_sweep(spec_path: Path, store: Path, jobs=2) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "aql", "sweep", str(spec_path), "--out", str(store), "--jobs",
         str(jobs), "--quiet"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def wait_for_partitions(store: Path, process, at_least=2, timeout=120) -> int:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        found = len(list((store / "parts").glob("*/*.parquet")))
        if found >= at_least:
            return found
        if process.poll() is not None:
            pytest.fail(f"the sweep ended before it could be interrupted: {process.stderr.read()}")
        time.sleep(0.05)
    pytest.fail("no partition appeared")


def children_of(pid: int) -> list[psutil.Process]:
    try:
        return psutil.Process(pid).children(recursive=True)
    except psutil.NoSuchProcess:
        return []


def gone(processes, timeout=5.0) -> bool:
    _, alive = psutil.wait_procs(processes, timeout=timeout)
    return not alive


@pytest.fixture(scope="module")
def slow_reference(tmp_path_factory):
    folder = tmp_path_factory.mktemp("slow")
    sweep = engine.run_sweep(parse_spec(SLOW), folder / "store", jobs=2)
    engine.write_runs(sweep)
    return table_of(folder / "store")


@pytest.mark.parametrize("signum, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_signal_to_the_main_process_stops_it_promptly_and_keeps_the_work(
        tmp_path, slow_reference, signum, code):
    spec = write_spec(tmp_path, SLOW)
    store = tmp_path / "store"
    process = start_sweep(spec, store)
    wait_for_partitions(store, process)
    workers = children_of(process.pid)
    assert workers, "no worker processes"
    sent = time.monotonic()
    process.send_signal(signum)  # to the main process alone, not its group
    out, err = process.communicate(timeout=30)
    assert time.monotonic() - sent < 5, "it did not stop promptly"
    assert process.returncode == code, err
    assert "tasks are done and kept in" in err and "rerun the same command" in err
    assert gone(workers), "workers outlived the main process"
    kept = len(list((store / "parts").glob("*/*.parquet")))
    assert 0 < kept < 40
    again = start_sweep(spec, store)
    assert again.wait(timeout=300) == 0, again.stderr.read()
    pd.testing.assert_frame_equal(table_of(store), slow_reference, check_exact=True)


def test_killing_the_main_process_leaves_no_worker_and_a_rerun_finishes(tmp_path, slow_reference):
    spec = write_spec(tmp_path, SLOW)
    store = tmp_path / "store"
    process = start_sweep(spec, store)
    wait_for_partitions(store, process)
    workers = children_of(process.pid)
    assert workers
    process.kill()  # SIGKILL, as the OOM killer does
    process.wait(timeout=10)
    assert gone(workers), "orphaned workers still running"
    again = start_sweep(spec, store)
    assert again.wait(timeout=300) == 0, again.stderr.read()
    pd.testing.assert_frame_equal(table_of(store), slow_reference, check_exact=True)


def test_a_lost_local_worker_is_replaced(tmp_path, slow_reference):
    spec = write_spec(tmp_path, SLOW)
    store = tmp_path / "store"
    process = start_sweep(spec, store)
    wait_for_partitions(store, process)
    victim = children_of(process.pid)[0]
    victim.kill()
    out, err = process.communicate(timeout=300)
    assert process.returncode == 0, err
    assert "a worker process died" in err
    pd.testing.assert_frame_equal(table_of(store), slow_reference, check_exact=True)


# --- Dask ------------------------------------------------------------------------------------------

def test_a_local_dask_cluster_gives_the_same_table(tmp_path, small_reference):
    store = tmp_path / "store"
    sweep = engine.run_sweep(parse_spec(SMALL), store, jobs=2, scheduler="local")
    engine.write_runs(sweep)
    pd.testing.assert_frame_equal(table_of(store), small_reference, check_exact=True)


def test_a_dask_worker_lost_mid_sweep_is_retried(tmp_path, slow_reference):
    """Kill one of the cluster's two workers once tasks are done: Dask reschedules its tasks."""
    import threading

    from distributed import Client, LocalCluster

    store = tmp_path / "store"
    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                           dashboard_address=None, silence_logs=50)
    try:
        address = cluster.scheduler_address
        with Client(cluster) as client:
            client.run(lambda: __import__("aql.runs.engine"))  # warm both workers
            pids = list(client.run(os.getpid).values())
        errors = []

        def sweep():
            try:
                engine.write_runs(engine.run_sweep(parse_spec(SLOW), store, scheduler=address))
            except Exception as error:  # noqa: BLE001
                errors.append(error)

        thread = threading.Thread(target=sweep)
        thread.start()
        deadline = time.monotonic() + 120
        while len(list((store / "parts").glob("*/*.parquet"))) < 3 and time.monotonic() < deadline:
            time.sleep(0.05)
        os.kill(pids[0], signal.SIGKILL)
        thread.join(timeout=300)
        assert not errors, errors
    finally:
        cluster.close()
    pd.testing.assert_frame_equal(table_of(store), slow_reference, check_exact=True)


def test_an_unreachable_scheduler_is_one_line(tmp_path):
    spec = write_spec(tmp_path, SMALL)
    result = subprocess.run([sys.executable, "-m", "aql", "sweep", str(spec), "--out",
                             str(tmp_path / "store"), "--scheduler", "tcp://127.0.0.1:1"],
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 2, result.stderr
    assert "cannot reach a Dask scheduler" in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1, result.stderr


# --- the command line ------------------------------------------------------------------------------

def test_sweep_command_writes_the_table(tmp_path, small_reference):
    spec = write_spec(tmp_path, SMALL)
    store = tmp_path / "store"
    result = subprocess.run([sys.executable, "-m", "aql", "sweep", str(spec), "--out", str(store),
                             "--jobs", "2"], capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr
    assert f"-> {store / 'runs.parquet'}" in result.stderr
    pd.testing.assert_frame_equal(table_of(store), small_reference, check_exact=True)
    manifest = json.loads((store / "manifest.json").read_text())
    assert len(manifest["points"]) == 8 and manifest["name"] == "small"


def test_a_map_can_fix_options_of_its_own(tmp_path):
    data = dict(SMALL, maps=[{"map": "fig3_reconstruction", "options": {"greedy_rollouts": 3}},
                             {"map": "fig3_reconstruction", "options": {"greedy_rollouts": 3}}])
    with pytest.raises(SpecError, match="two maps are named 'fig3_reconstruction' with the same options"):
        parse_spec(data)
    twice = parse_spec(dict(SMALL, maps=["fig3_reconstruction",
                                         {"map": "fig3_reconstruction", "options": {"greedy_rollouts": 3}}]))
    assert {p.config.greedy_rollouts for p in twice.points()} == {1, 3}  # its rows differ in the option
    path = tmp_path / "other.txt"
    path.write_text("S...G\n.F...\n")
    spec = parse_spec(dict(SMALL, maps=["fig3_reconstruction",
                                        {"map": str(path), "options": {"greedy_rollouts": 3}}]))
    rollouts = {(p.source.name, p.config.greedy_rollouts) for p in spec.points()}
    assert rollouts == {("fig3_reconstruction", 1), ("other", 3)}
    with pytest.raises(SpecError, match=r"maps\[0\].options.greedy_rollouts: a map fixes one value"):
        parse_spec(dict(SMALL, maps=[{"map": "fig3_reconstruction", "options": {"greedy_rollouts": [1, 2]}}]))
    with pytest.raises(SpecError, match=r"maps\[0\].options.alpha: alpha must be in"):
        parse_spec(dict(SMALL, maps=[{"map": "fig3_reconstruction", "options": {"alpha": 5.0}}]))


def test_an_environments_own_rules_override_the_readings():
    spec = parse_spec(dict(SMALL, maps=[{"gym": {"id": "CliffWalking-v1"}}], readings=[{"name": "default"}],
                           options={}))
    assert {p.config.fail_ends_episode for p in spec.points()} == {False}


def test_a_key_given_twice_is_refused_naming_it_and_its_lines(tmp_path):
    path = tmp_path / "spec.yaml"
    path.write_text("maps: [fig3_reconstruction]\nalgorithms: [ql]\nseeds: 0-1\nseeds: 0-3\n")
    with pytest.raises(SpecError, match=r"spec.yaml:4:1: not valid YAML \(key 'seeds' is given "
                                        r"twice \(first on line 3\)"):
        load_spec(path)
    path.write_text("maps: [fig3_reconstruction]\nalgorithms: [ql]\nseeds: 0-1\n"
                    "options: {alpha: 0.5, alpha: 0.9}\n")
    with pytest.raises(SpecError, match=r"spec.yaml:4:\d+: .*key 'alpha' is given twice"):
        load_spec(path)
    path.write_text("maps: [fig3_reconstruction]\nalgorithms: [ql]\nseeds: 0-1\n")
    assert load_spec(path).seeds == (0, 1)


def test_a_generate_block_with_only_counts_the_maps_it_keeps():
    # 9,000 maps per family would make 36,000 worlds, over the grid's limit; only one is kept
    spec = parse_spec(dict(SMALL, maps=[{"generate": {"count": 9000, "root_seed": 5, "only": ["walls_001"]}}]))
    assert [s.name for s in spec.sources] == ["walls_001"]
