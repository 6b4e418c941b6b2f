"""The one writer of files whole or absent (:mod:`aql.paths`): a file written through
``write_atomically`` is either as it was or whole, whatever ends the block (an error, a Ctrl-C),
and its temporary, '.NAME.tmp-PID' beside it, never outlives the block. Every writer of the
package goes through it; a temporary a killed process left is told from a running one's by
``process_alive``."""

from __future__ import annotations

import errno
import os
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

import aql.paths
from aql.paths import process_alive, temporary_name, write_atomically


def names(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir())


def test_the_temporary_is_hidden_beside_the_file_with_this_process_pid(tmp_path):
    path = tmp_path / "table.parquet"
    assert temporary_name(path) == tmp_path / f".table.parquet.tmp-{os.getpid()}"
    assert temporary_name(str(path)) == temporary_name(path)
    with write_atomically(path) as temporary:
        assert temporary == temporary_name(path)
        temporary.write_bytes(b"PAR1")
    assert names(tmp_path) == ["table.parquet"]


def test_after_the_block_the_file_is_whole_and_no_temporary_is_left(tmp_path):
    path = tmp_path / "out.txt"
    path.write_text("the old text\n")
    with write_atomically(path) as temporary:
        temporary.write_bytes(b"the new text\n" * 1000)
        assert path.read_text() == "the old text\n"  # nothing is in place before the block ends
    assert path.read_bytes() == b"the new text\n" * 1000
    assert names(tmp_path) == ["out.txt"]


@pytest.mark.parametrize("error", [OSError(errno.ENOSPC, "No space left on device"),
                                   KeyboardInterrupt(), ValueError("any other failure")],
                         ids=["full disk", "Ctrl-C", "other"])
@pytest.mark.parametrize("existing", [True, False], ids=["existing file", "new file"])
def test_an_exception_in_the_block_leaves_the_old_file_and_no_temporary(error, existing, tmp_path):
    path = tmp_path / "out.json"
    if existing:
        path.write_text('{"old": 1}\n')
    with pytest.raises(type(error)) as raised:
        with write_atomically(path) as temporary:
            temporary.write_text('{"half')  # half written, then the failure
            raise error
    assert raised.value is error  # propagated unchanged
    assert names(tmp_path) == (["out.json"] if existing else [])
    if existing:
        assert path.read_text() == '{"old": 1}\n'


def test_a_failed_rename_leaves_no_temporary(tmp_path):
    path = tmp_path / "a folder"
    path.mkdir()
    (path / "inside").write_text("kept")
    with pytest.raises(OSError):
        with write_atomically(path) as temporary:
            temporary.write_text("a file cannot replace a folder that holds files")
    assert names(tmp_path) == ["a folder"]
    assert names(path) == ["inside"]


def test_another_temporary_name_and_the_place_discard_pair(tmp_path):
    path = tmp_path / "part.parquet"
    chosen = tmp_path / "part.parquet.tmp-1-2"
    with write_atomically(path, chosen) as temporary:
        assert temporary == chosen
        temporary.write_text("whole")
    assert names(tmp_path) == ["part.parquet"]
    streamed = write_atomically(tmp_path / "streamed.csv")  # written over many calls
    streamed.temporary.write_text("a,b\n")
    streamed.discard()
    assert names(tmp_path) == ["part.parquet"]
    streamed = write_atomically(tmp_path / "streamed.csv")
    streamed.temporary.write_text("a,b\n1,2\n")
    streamed.place()
    assert (tmp_path / "streamed.csv").read_text() == "a,b\n1,2\n"
    assert names(tmp_path) == ["part.parquet", "streamed.csv"]


def test_process_alive():
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    assert process_alive(os.getppid())
    assert not process_alive(dead.pid)
    assert not process_alive(os.getpid())  # a temporary of this pid is an earlier process's
    for no_pid in (0, -1, 10**30):
        assert not process_alive(no_pid)


def test_store_and_mapgen_share_the_writer():
    import aql.runs.store as store
    import aql.world.mapgen as mapgen

    assert store.temporary_name is temporary_name
    assert store.process_alive is mapgen.process_alive is process_alive
    assert not hasattr(mapgen, "_process_alive") and not hasattr(store, "_is_running")


def test_a_stale_temporary_whose_name_holds_no_pid_at_all_is_removed(tmp_path):
    from aql.runs.store import remove_stale_temporaries

    (tmp_path / f".r.csv.tmp-{10**30}").write_text("half")  # was an OverflowError
    (tmp_path / f".r.csv.tmp-{os.getpid()}").write_text("this process's own: left alone")
    assert remove_stale_temporaries(tmp_path / "r.csv") == 1
    assert names(tmp_path) == [f".r.csv.tmp-{os.getpid()}"]


def test_paths_imports_nothing_of_the_package():
    import ast

    tree = ast.parse(Path(aql.paths.__file__).read_text(encoding="utf-8"))
    relative = [node for node in ast.walk(tree)
                if isinstance(node, ast.ImportFrom) and (node.level or
                                                         (node.module or "").startswith("aql"))]
    assert relative == []


@pytest.mark.parametrize("fails", [False, True], ids=["written", "a full disk"])
def test_write_study_is_whole_or_absent(fails, tmp_path, monkeypatch):
    """``write_study`` wrote '.NAME.tmp' (no pid) and left it behind on a failure; now the
    shared writer's '.NAME.tmp-PID', removed on any failure."""
    from aql.analysis import statistics

    runs = pd.DataFrame({"algorithm": ["ql", "aql"], "seed": [0, 1], "world": ["w", "w"]})
    monkeypatch.setattr(statistics, "run_worlds", lambda *args: runs)
    path = tmp_path / "study.parquet"
    path.write_bytes(b"an earlier table")
    real = pd.DataFrame.to_parquet

    def full_disk(self, target, *args, **kwargs):
        assert Path(target).name == f".study.parquet.tmp-{os.getpid()}"
        Path(target).write_bytes(b"PAR1 half")
        raise OSError(errno.ENOSPC, "No space left on device", str(target))

    if fails:
        monkeypatch.setattr(pd.DataFrame, "to_parquet", full_disk)
        with pytest.raises(OSError):
            statistics.write_study(path, [], 10, 7, tmp_path / "store")
        assert path.read_bytes() == b"an earlier table"
        assert names(tmp_path) == ["study.parquet"]
    else:
        statistics.write_study(path, [], 10, 7, tmp_path / "store")
        reference = tmp_path / "reference.parquet"
        real(runs, reference, index=False, compression="zstd")
        assert path.read_bytes() == reference.read_bytes()
        assert names(tmp_path) == ["reference.parquet", "study.json", "study.parquet"]
