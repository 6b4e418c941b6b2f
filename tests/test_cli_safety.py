"""Nothing is deleted or overwritten that the command did not make, a failed command removes what
it made and only that, and a sidecar is bound to its table's bytes."""

from __future__ import annotations

import json
import shutil

import pytest
import yaml

from cli_errors import one_line_error
from aql.cli import main

TINY = "..FG\n.F..\nS...\n"
OTHER = "...G\n....\nSF..\n"




def run_args(out, map_file=None, *extra):
    args = ["run", "--algorithm", "ql", "--seeds", "0-1", "--episodes", "10", "--workers", "1",
            "--out", str(out), "--quiet", *extra]
    return args + (["--map", str(map_file)] if map_file else [])


def a_sweep_store(folder):
    """A finished sweep store (manifest, parts, runs.parquet) made by 'aql sweep'."""
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "tiny.txt").write_text(TINY)
    spec = folder / "spec.yaml"
    spec.write_text(yaml.safe_dump({"maps": ["tiny.txt"], "algorithms": ["ql"], "seeds": "0-1",
                                    "episodes": 5}))
    store = folder / "store"
    assert main(["sweep", str(spec), "--out", str(store), "--quiet", "--jobs", "1"]) == 0
    return spec, store


def tree(folder):
    return sorted((str(p.relative_to(folder)), p.read_bytes() if p.is_file() else b"")
                  for p in folder.rglob("*"))


# --- the working store of aql run ------------------------------------------------------------

def test_run_never_deletes_a_store_it_did_not_make(tmp_path, capsys):
    _, store = a_sweep_store(tmp_path / "sweep")
    out = tmp_path / "x.csv"
    copied = tmp_path / "x.csv.store"
    shutil.copytree(store, copied)
    before = tree(copied)
    one_line_error(capsys, main(run_args(out)), "was not made by 'aql run'")
    assert tree(copied) == before and not out.exists()


def test_run_removes_its_own_store_once_the_table_is_written(tmp_path):
    out = tmp_path / "x.csv"
    assert main(run_args(out)) == 0
    assert out.exists() and not (tmp_path / "x.csv.store").exists()


def test_an_output_inside_a_sweep_store_is_refused(tmp_path, capsys):
    spec, store = a_sweep_store(tmp_path / "sweep")
    before = tree(store)
    one_line_error(capsys, main(run_args(store / "runs.parquet")), "is inside the sweep store")
    one_line_error(capsys, main(run_args(store / "parts" / "x.csv")), "is inside the sweep store")
    one_line_error(capsys, main(["sweep", str(spec), "--out", str(tmp_path / "other"),
                                 "--table", str(store / "runs.parquet")]), "is inside the sweep store")
    assert tree(store) == before
    assert not (tmp_path / "other").exists()


def test_a_failed_run_removes_what_it_made_and_only_that(tmp_path, capsys):
    out = tmp_path / "x.csv"
    code = main(run_args(out, None, "--scheduler", "tcp://127.0.0.1:1"))
    one_line_error(capsys, code, "cannot reach a Dask scheduler")
    assert sorted(p.name for p in tmp_path.iterdir()) == []


def test_a_failed_sweep_removes_the_store_it_made(tmp_path, capsys, monkeypatch):
    import aql.runs.engine as engine
    from aql.runs.store import StoreError

    spec, _ = a_sweep_store(tmp_path / "in")

    def fail(*args, **kwargs):
        raise StoreError("a failure before any task finished")

    monkeypatch.setattr(engine, "run_local", fail)
    fresh = tmp_path / "new" / "deeper" / "store"
    one_line_error(capsys, main(["sweep", str(spec), "--out", str(fresh)]), "before any task")
    assert not (tmp_path / "new").exists()
    existing = tmp_path / "kept"
    existing.mkdir()
    (existing / "note.txt").write_text("mine")
    one_line_error(capsys, main(["sweep", str(spec), "--out", str(existing)]), "before any task")
    assert sorted(p.name for p in existing.iterdir()) == ["note.txt"]


# --- a sidecar binds its table ------------------------------------------------------------------

def test_summary_refuses_a_sidecar_of_another_run(tmp_path, capsys):
    """Same algorithm, seeds, episodes and rows, another map: only the bytes tell them apart."""
    (tmp_path / "a.txt").write_text(TINY)
    (tmp_path / "b.txt").write_text(OTHER)
    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    assert main(run_args(a, tmp_path / "a.txt")) == 0
    assert main(run_args(b, tmp_path / "b.txt")) == 0
    assert main(["summary", str(a)]) == 0
    capsys.readouterr()
    shutil.copyfile(a.with_suffix(".json"), b.with_suffix(".json"))
    one_line_error(capsys, main(["summary", str(b)]), "sha256 differs")
    sidecar = json.loads(a.with_suffix(".json").read_text())
    del sidecar["parameters"]["table_sha256"]
    a.with_suffix(".json").write_text(json.dumps(sidecar))
    one_line_error(capsys, main(["summary", str(a)]), "names no table_sha256")


def test_a_binary_file_is_not_called_truncated(tmp_path, capsys):
    path = tmp_path / "x.csv"
    path.write_bytes(bytes(range(256)) * 4)
    one_line_error(capsys, main(["summary", str(path)]), "binary content, not a CSV table")
