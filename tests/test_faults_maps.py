"""``aql maps generate`` is all or nothing: a full disk at any write, a Ctrl-C or SIGTERM at any
moment, any other failure leaves no temporary, no new file, no folder it made, and every file
that was there before as it was; one line says so. Temporaries a kill -9 left are removed by the
next run; a run that succeeds writes the same bytes as before."""

from __future__ import annotations

import errno
import hashlib
import os
import pathlib
import signal
import subprocess
import sys
from pathlib import Path

import pytest

import aql.paths
import aql.world.mapgen as mapgen
from aql.cli import Terminated, main
from cli_errors import one_line_error

ROOT = Path(__file__).resolve().parents[1]
MAPGEN_FILE = mapgen.__file__

_drawn: dict = {}


@pytest.fixture(autouse=True)
def drawn_once(monkeypatch):
    """Each map is drawn once per session: the tests run the command many times."""
    real = mapgen.generate_map

    def cached(*args):
        if args not in _drawn:
            _drawn[args] = real(*args)
        return _drawn[args]

    monkeypatch.setattr(mapgen, "generate_map", cached)


def tree(folder: Path) -> dict:
    """Every path under ``folder``: its bytes, or None for a folder."""
    return {str(p.relative_to(folder)): None if p.is_dir() else p.read_bytes()
            for p in sorted(folder.rglob("*"))}


def temporaries(folder: Path) -> list[str]:
    return [p.name for p in folder.rglob("*") if ".tmp" in p.name]


def argv(out: Path, count: int = 2, *families: str) -> list[str]:
    families = families or ("scattered",)
    return ["maps", "generate", "--count", str(count), "--root-seed", "7", "--out", str(out),
            *(a for f in families for a in ("--family", f))]


def existing_folder(tmp_path: Path) -> Path:
    """A folder holding a user's file and an earlier scattered_001.txt and index.csv."""
    out = tmp_path / "maps"
    out.mkdir()
    (out / "notes.txt").write_text("the user's own notes\n")
    (out / "scattered_001.txt").write_text("an earlier map\n")
    (out / "index.csv").write_text("an earlier index\n")
    return out


# The calls Faults wraps, as they are before any test wraps them.
REAL = {"write_text": pathlib.Path.write_text, "mkdir": pathlib.Path.mkdir,
        "unlink": pathlib.Path.unlink, "rmdir": pathlib.Path.rmdir, "replace": os.replace,
        "link": os.link, "scandir": os.scandir}


def restore(folder: Path, before: dict) -> None:
    """Put ``folder`` back as ``tree(folder)`` was ``before`` (after a run that succeeded)."""
    for path in sorted(folder.rglob("*"), reverse=True):
        if str(path.relative_to(folder)) not in before:
            path.rmdir() if path.is_dir() else path.unlink()
    for name, data in before.items():
        if data is not None:
            (folder / name).write_bytes(data)
    assert tree(folder) == before


class Faults:
    """Raise ``error`` at the ``at``-th file system call of ``kinds`` on a path under ``root``
    (a write first writes half its text, as a full disk does); then pass every call through.
    ``again`` raises a second ``error`` at that many calls after the first (a second Ctrl-C
    during the cleaning up)."""

    KINDS = ("write", "replace", "link", "mkdir", "unlink", "rmdir", "scandir")

    def __init__(self, monkeypatch, root: Path, error, at: int, kinds=KINDS, again=None):
        self.root, self.error, self.at, self.kinds, self.again = str(root), error, at, kinds, again
        self.calls = 0
        self.fired: list[str] = []
        real_write, real_mkdir, real_unlink, real_rmdir = (
            REAL[name] for name in ("write_text", "mkdir", "unlink", "rmdir"))
        real_replace, real_link, real_scandir = REAL["replace"], REAL["link"], REAL["scandir"]

        def write_text(path, text, *args, **kwargs):
            if self.due("write", path):
                real_write(path, text[: len(text) // 2], *args, **kwargs)
                raise self.raised(path)
            return real_write(path, text, *args, **kwargs)

        def wrap(kind, real):
            def call(path, *args, **kwargs):
                if self.due(kind, path):
                    raise self.raised(path)
                return real(path, *args, **kwargs)
            return call

        monkeypatch.setattr(pathlib.Path, "write_text", write_text)
        monkeypatch.setattr(pathlib.Path, "mkdir", wrap("mkdir", real_mkdir))
        monkeypatch.setattr(pathlib.Path, "unlink", wrap("unlink", real_unlink))
        monkeypatch.setattr(pathlib.Path, "rmdir", wrap("rmdir", real_rmdir))
        monkeypatch.setattr(os, "replace", wrap("replace", real_replace))
        monkeypatch.setattr(os, "link", wrap("link", real_link))
        monkeypatch.setattr(os, "scandir", wrap("scandir", real_scandir))

    def due(self, kind, path) -> bool:
        if kind not in self.kinds or not str(path).startswith(self.root):
            return False
        self.calls += 1
        if self.calls == self.at or (self.fired and self.again is not None
                                     and self.calls == self.at + self.again):
            self.fired.append(f"{kind} {Path(path).name}")
            return True
        return False

    def raised(self, path):
        if isinstance(self.error, int):
            return OSError(self.error, os.strerror(self.error), str(path))
        return self.error()


def every_call(monkeypatch, run, root, error, kinds=Faults.KINDS, again=None):
    """Run ``run(faults)`` with the fault at the 1st, 2nd, ... call until a run meets none;
    return how many faults were placed."""
    at = 1
    while True:
        faults = Faults(monkeypatch, root, error, at, kinds, again)
        if not run(faults):
            return at - 1
        at += 1
        assert at < 200


# --- a full disk ---------------------------------------------------------------------------

@pytest.mark.parametrize("at", [1, 2, 4], ids=["first map", "middle map", "index.csv"])
def test_a_full_disk_at_a_write_in_a_new_folder(at, tmp_path, capsys, monkeypatch):
    out = tmp_path / "new" / "maps"
    faults = Faults(monkeypatch, tmp_path, errno.ENOSPC, at, kinds=("write",))
    line = one_line_error(capsys, main(argv(out, 3)), "no space left on the device")
    assert faults.fired == [["write .scattered_000.txt.tmp-", "write .scattered_001.txt.tmp-",
                             None, "write .index.csv.tmp-"][at - 1] + str(os.getpid())]
    name = ["scattered_000.txt", "scattered_001.txt", None, "index.csv"][at - 1]
    assert line == (f"aql: error: {out / name}: no space left on the device; nothing of this "
                    f"run is left: the folder {tmp_path / 'new'} it made is removed again; "
                    "free some space and rerun")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("at", [1, 2, 4], ids=["first map", "middle map", "index.csv"])
def test_a_full_disk_at_a_write_in_an_existing_folder(at, tmp_path, capsys, monkeypatch):
    out = existing_folder(tmp_path)
    before = tree(tmp_path)
    Faults(monkeypatch, tmp_path, errno.ENOSPC, at, kinds=("write",))
    line = one_line_error(capsys, main(argv(out, 3)), "no space left on the device")
    assert line.endswith(f": no space left on the device; nothing of this run is left in {out}; "
                         "free some space and rerun")
    assert tree(tmp_path) == before  # the user's file, and the overwritten ones as they were


@pytest.mark.parametrize("existing", [False, True], ids=["new folder", "existing folder"])
def test_a_full_disk_at_any_file_system_call(existing, tmp_path, capsys, monkeypatch):
    out = existing_folder(tmp_path) if existing else tmp_path / "new" / "maps"
    before = tree(tmp_path)

    def run(faults):
        code = main(argv(out, 2))
        if not faults.fired:
            assert code == 0
            return False
        line = one_line_error(capsys, code, "no space left on the device; nothing of this run is "
                                            "left")
        assert tree(tmp_path) == before, (faults.fired, line)
        return True

    placed = every_call(monkeypatch, run, tmp_path, errno.ENOSPC,
                        kinds=("write", "replace", "link", "mkdir"))
    assert placed == 8  # 2 mkdir (new) or 2 links (existing), then 3 writes and 3 renames
    assert temporaries(tmp_path) == []


def test_the_library_call_is_rolled_back_too(tmp_path, monkeypatch):
    out = existing_folder(tmp_path)
    before = tree(tmp_path)
    Faults(monkeypatch, tmp_path, errno.ENOSPC, 3, kinds=("write",))
    with pytest.raises(OSError) as raised:
        mapgen.generate(2, 7, families=["scattered"], out_dir=out)
    assert raised.value.errno == errno.ENOSPC
    assert raised.value.rolled_back == mapgen.RolledBack(out, ())
    assert tree(tmp_path) == before


# --- Ctrl-C and SIGTERM --------------------------------------------------------------------

@pytest.mark.parametrize("stop, status, words", [
    (KeyboardInterrupt, 130, "interrupted"), (Terminated, 143, "terminated (SIGTERM)")])
@pytest.mark.parametrize("existing", [False, True], ids=["new folder", "existing folder"])
def test_an_interrupt_at_any_file_system_call(existing, stop, status, words, tmp_path, capsys,
                                              monkeypatch):
    out = existing_folder(tmp_path) if existing else tmp_path / "new" / "maps"
    before = tree(tmp_path)
    left = ([f"nothing of this run is left in {out}"] if existing else
            [f"nothing of this run is left: the folder {tmp_path / 'new'} it made is removed again",
             f"nothing of this run is left ({out} was not made)"])  # stopped before a mkdir
    outcomes = set()

    def run(faults):
        code = main(argv(out, 2))
        if not faults.fired:
            assert code == 0
            return False
        line = one_line_error(capsys, code, words, status=status)
        if line in [f"aql: {words}; {what}" for what in left]:
            assert tree(tmp_path) == before, faults.fired
            outcomes.add("rolled back")
        else:  # after the last rename: the run is done, the kept old files are being removed
            assert line == f"aql: {words}", faults.fired
            assert faults.fired[0].startswith("unlink .") and faults.fired[0].endswith(".old")
            assert (out / "notes.txt").read_bytes() == before["maps/notes.txt"]
            assert (out / "scattered_001.txt").read_text().startswith("# A 20x20 grid world")
            outcomes.add("done")
            restore(tmp_path, before)
        assert temporaries(tmp_path) == []
        return True

    placed = every_call(monkeypatch, run, tmp_path, stop)
    assert placed > 10
    assert outcomes == ({"rolled back", "done"} if existing else {"rolled back"})


# The functions of aql.world.mapgen that write (not those that make the maps' texts).
WRITING = {"generate", "write_maps", "<setcomp>", "missing_folders", "_remove_stale_temporaries",
           "<listcomp>", "_kept_name", "_keep", "_write_atomically", "_drop_kept", "_undo",
           "_undo_once"}
# And those of aql.paths they write with (the one writer of files whole or absent).
PATHS_FILE = aql.paths.__file__
PATHS_WRITING = {"temporary_name", "process_alive", "__init__", "__enter__", "__exit__", "place",
                 "discard"}


@pytest.mark.parametrize("existing", [False, True], ids=["new folder", "existing folder"])
def test_an_interrupt_at_any_line_of_the_writing(existing, tmp_path, capsys):
    """Ctrl-C between any two lines of aql.world.mapgen while the maps are written: rolled back
    (everything as before), or, once the last file is in place, done (every map written)."""
    assert main(argv(tmp_path / "done", 2)) == 0
    done = tree(tmp_path / "done")
    capsys.readouterr()
    out = existing_folder(tmp_path) if existing else tmp_path / "new" / "maps"
    before = tree(tmp_path)
    outcomes = []
    at = 1
    while True:
        lines = [0]

        def local(frame, event, arg):
            if event == "line":
                lines[0] += 1
                if lines[0] == at:
                    raise KeyboardInterrupt
            return local

        def tracer(frame, event, arg):
            code = frame.f_code
            return local if (code.co_filename == MAPGEN_FILE and code.co_name in WRITING) or (
                code.co_filename == PATHS_FILE and code.co_name in PATHS_WRITING) else None

        sys.settrace(tracer)
        try:
            code = main(argv(out, 2))
        finally:
            sys.settrace(None)
        if lines[0] < at:  # ran to the end without meeting the interrupt
            assert code == 0
            break
        line = one_line_error(capsys, code, "interrupted", status=130)
        assert temporaries(tmp_path) == [], at
        now = tree(tmp_path)
        if "nothing of this run is left" in line:
            assert now == before, at
            outcomes.append("rolled back")
        elif now == before:  # between the drawing and the writing: no claim made
            assert line == "aql: interrupted", at
            outcomes.append("not begun")
        else:
            assert line == "aql: interrupted", at
            prefix = f"{out.relative_to(tmp_path)}/"
            assert {k[len(prefix):]: v for k, v in now.items() if k.startswith(prefix)
                    and k != "maps/notes.txt"} == done, at
            for k in ("maps/notes.txt",) if existing else ():
                assert now[k] == before[k]
            outcomes.append("done")
            restore(tmp_path, before)  # back to the folder as it was for the next interrupt
        at += 1
    assert at > 40 and outcomes[-1] == "done"
    assert outcomes.count("not begun") <= 10  # the lines between generate's checks and the
    assert outcomes.count("rolled back") > 100  # writing; the writing proper is rolled back


def test_a_second_interrupt_while_cleaning_up_is_no_harm(tmp_path, capsys, monkeypatch):
    out = existing_folder(tmp_path)
    before = tree(tmp_path)
    for again in (1, 2, 3):  # the cleaning up's first, second, third call
        for at in (5, 6, 7):  # the index: a link, its write, its rename
            faults = Faults(monkeypatch, tmp_path, KeyboardInterrupt, at, again=again)
            line = one_line_error(capsys, main(argv(out, 2)), "interrupted", status=130)
            assert len(faults.fired) == 2, faults.fired
            assert line == f"aql: interrupted; nothing of this run is left in {out}"
            assert tree(tmp_path) == before, (at, again, faults.fired)


@pytest.mark.parametrize("signum, status, words", [
    (signal.SIGTERM, 143, "terminated (SIGTERM)"), (signal.SIGINT, 130, "interrupted")])
def test_a_real_signal_while_a_map_is_written(signum, status, words, tmp_path):
    """The command in its own process, held in the write of its second map: the signal's
    handler stops it there."""
    out = tmp_path / "maps"
    (tmp_path / "hold.py").write_text(
        "import pathlib, sys, time\n"
        "real = pathlib.Path.write_text\n"
        "calls = []\n"
        "def held(path, text, *args, **kwargs):\n"
        "    calls.append(path)\n"
        "    if len(calls) == 2:\n"
        "        real(path, text[:100], *args, **kwargs)\n"
        "        print('held', flush=True)\n"
        "        time.sleep(60)\n"
        "    return real(path, text, *args, **kwargs)\n"
        "pathlib.Path.write_text = held\n"
        "from aql.cli import main\n"
        "sys.exit(main(sys.argv[1:]))\n")
    process = subprocess.Popen([sys.executable, str(tmp_path / "hold.py"), *argv(out, 2)],
                               cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert process.stdout.readline() == "held\n"
        assert sorted(p.name for p in out.iterdir()) == [
            f".scattered_001.txt.tmp-{process.pid}", "scattered_000.txt"]
        process.send_signal(signum)
        _, err = process.communicate(timeout=60)
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()
    assert process.returncode == status, err
    assert err.strip() == f"aql: {words}; nothing of this run is left: the folder {out} it made " \
                          "is removed again"
    assert list(tmp_path.iterdir()) == [tmp_path / "hold.py"]


# --- what cannot be undone, other failures -------------------------------------------------

def test_undoing_that_fails_says_what_is_left(tmp_path, capsys, monkeypatch):
    out = tmp_path / "maps"
    Faults(monkeypatch, tmp_path, errno.ENOSPC, 3, kinds=("write",))
    real_unlink = pathlib.Path.unlink

    def unlink(path, *args, **kwargs):
        if path.name == "scattered_000.txt":
            raise PermissionError(errno.EACCES, "Permission denied", str(path))
        return real_unlink(path, *args, **kwargs)

    monkeypatch.setattr(pathlib.Path, "unlink", unlink)
    line = one_line_error(capsys, main(argv(out, 2)), "no space left on the device")
    assert line == (f"aql: error: {out / 'index.csv'}: no space left on the device; could not "
                    f"clean up after this run in {out}: {out / 'scattered_000.txt'}: Permission "
                    f"denied; {out}: Directory not empty")
    assert sorted(p.name for p in tmp_path.rglob("*")) == ["maps", "scattered_000.txt"]


def test_a_kept_old_file_that_cannot_be_removed_after_the_writing(tmp_path, capsys,
                                                                  monkeypatch):
    out = existing_folder(tmp_path)
    real_unlink = pathlib.Path.unlink

    def unlink(path, *args, **kwargs):
        if path.name.endswith(".old") and path.exists():
            raise PermissionError(errno.EACCES, "Permission denied", str(path))
        return real_unlink(path, *args, **kwargs)

    monkeypatch.setattr(pathlib.Path, "unlink", unlink)
    line = one_line_error(capsys, main(argv(out, 2)), "every map is written")
    kept = [f"{out}/.{name}.tmp-{os.getpid()}.old" for name in ("scattered_001.txt", "index.csv")]
    assert line == (f"aql: error: every map is written to {out}, but could not clean up after "
                    f"this run in {out}: {kept[0]}: Permission denied; {kept[1]}: Permission "
                    "denied")
    assert (out / "scattered_001.txt").read_text().startswith("# A 20x20 grid world")


def test_another_error_names_the_file_asked_for(tmp_path, capsys, monkeypatch):
    out = existing_folder(tmp_path)
    before = tree(tmp_path)
    Faults(monkeypatch, tmp_path, errno.EIO, 2, kinds=("write",))
    line = one_line_error(capsys, main(argv(out, 2)), "Input/output error")
    assert line == (f"aql: error: {out / 'scattered_001.txt'}: Input/output error; nothing of "
                    f"this run is left in {out}")
    assert tree(tmp_path) == before


def test_an_exception_of_any_kind_is_rolled_back(tmp_path, monkeypatch):
    out = existing_folder(tmp_path)
    before = tree(tmp_path)

    class Bug(Exception):
        pass

    Faults(monkeypatch, tmp_path, Bug, 4)
    with pytest.raises(Bug) as raised:
        main(argv(out, 2))
    assert raised.value.rolled_back == mapgen.RolledBack(out, ())
    assert tree(tmp_path) == before


def test_a_folder_that_is_in_the_way_of_a_map(tmp_path, capsys):
    out = tmp_path / "maps"
    (out / "scattered_001.txt").mkdir(parents=True)
    before = tree(tmp_path)
    line = one_line_error(capsys, main(argv(out, 2)), "scattered_001.txt")
    assert line.endswith(f"; nothing of this run is left in {out}")
    assert tree(tmp_path) == before


# --- temporaries a kill -9 left ------------------------------------------------------------

def test_stale_temporaries_are_removed_by_the_next_run(tmp_path, capsys):
    out = tmp_path / "maps"
    out.mkdir()
    stale = [".walls_000.txt.tmp-99999999", ".walls_000.txt.tmp", ".index.csv.tmp-99999998",
             ".walls_000.txt.tmp-99999999.old", f".index.csv.tmp-{os.getpid()}"]
    kept = [f".walls_000.txt.tmp-{os.getppid()}",  # a run that is still writing
            ".notes.txt.tmp-99999999", ".walls_001.txt.tmp-99999999",  # not this run's outputs
            ".walls_000.txt.tmpfile", "notes.txt"]
    for name in stale + kept:
        (out / name).write_text("half")
    assert main(argv(out, 1, "walls")) == 0
    assert sorted(p.name for p in out.iterdir()) == sorted(kept + ["walls_000.txt", "index.csv"])
    assert all((out / name).read_text() == "half" for name in kept)


# --- a run that succeeds -------------------------------------------------------------------

# The files `generate(2, 5, families=["scattered", "walls"], out_dir=...)` wrote before writing
# was made all or nothing.
PINNED = {
    "index.csv": "4d98c73dab0e3237be98a0b9cc082fee1a15ac02bd41aea3886ead8fdfc423a7",
    "scattered_000.txt": "a7ac4b670f529cf24924c5a0ce6255a3ba800fd82805d7375ff2d1e3d19083a0",
    "scattered_001.txt": "14cc5f8d4ed6d095abe8ad6215a2e88ed2be082b191837ab47992e07b496d28c",
    "walls_000.txt": "20563869e0806186b183b568f7ecc7f3eb684966757e2b021413e970cc814db2",
    "walls_001.txt": "8b7429919b3ab1be6aef2a2628b63e1fac5a2af924e20132a15eb233bed2aab3",
}


def test_a_run_that_succeeds_writes_the_same_bytes_as_before(tmp_path):
    for out in (tmp_path / "new", existing_folder(tmp_path)):
        mapgen.generate(2, 5, families=["scattered", "walls"], out_dir=out)
        written = {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in out.iterdir()
                   if p.name != "notes.txt"}
        assert written == PINNED
    assert (tmp_path / "maps" / "notes.txt").read_text() == "the user's own notes\n"
    assert temporaries(tmp_path) == []
