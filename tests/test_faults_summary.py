"""``aql summary`` refuses, in one line with exit code 2, what it cannot read: a Parquet file
whose footer is damaged (a column name that is no longer UTF-8), a sidecar whose fields do not
have the types ``aql run`` writes, and a table or sidecar that is not a regular file (a FIFO,
a device, a folder: refused before it is opened, as opening a FIFO blocks forever)."""

from __future__ import annotations

import json
import os
import re
import shutil
import signal
import struct
from contextlib import contextmanager
from pathlib import Path

import pytest

from cli_errors import one_line_error
from aql.cli import main

COLUMNS = (b"greedy_sum_q_normal", b"algorithm", b"greedy_steps")


@pytest.fixture(scope="module")
def tables(tmp_path_factory):
    """A small table of each format written by 'aql run', each with its sidecar (in a folder of
    its own: the two sidecars would have the same name)."""
    made = {}
    for suffix in ("csv", "parquet"):
        out = tmp_path_factory.mktemp(suffix) / f"runs.{suffix}"
        assert main(["run", "--algorithm", "ql", "--seeds", "0-1", "--episodes", "5",
                     "--workers", "1", "--out", str(out), "--quiet"]) == 0
        made[suffix] = out
    return made


def copy_table(table: Path, folder: Path, sidecar: bool = True) -> Path:
    """A copy of ``table`` (and of its sidecar) in ``folder``; the copy's path."""
    path = folder / table.name
    shutil.copyfile(table, path)
    if sidecar:
        shutil.copyfile(table.with_suffix(".json"), path.with_suffix(".json"))
    return path


@contextmanager
def deadline(seconds: int = 30):
    """Fail the test instead of hanging if the command blocks (opening a FIFO, say)."""
    def expired(signum, frame):
        raise AssertionError(f"the command still ran after {seconds} s (blocked opening a file?)")

    previous = signal.signal(signal.SIGALRM, expired)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)


def test_the_tables_are_summarized_undamaged(tables, capsys):
    for table in tables.values():
        assert main(["summary", str(table)]) == 0
    assert "convergence rule" in capsys.readouterr().out


# --- a Parquet footer with a column name that is not UTF-8 --------------------------------------

def footer_offsets(data: bytes, name: bytes) -> list[int]:
    """Where ``name`` occurs in the footer of the Parquet file ``data`` (the file's metadata:
    its last 8 bytes are the footer's length and b'PAR1'), first the schema's occurrence."""
    assert data[-4:] == b"PAR1"
    (length,) = struct.unpack("<I", data[-8:-4])
    start = len(data) - 8 - length
    found = [start + m.start() for m in re.finditer(re.escape(name), data[start:-8])]
    assert found, f"{name!r} not found in the footer"
    return found


def flipped(data: bytes, offset: int) -> bytes:
    """``data`` with the byte at ``offset`` set to 0xff (never a byte of valid UTF-8)."""
    damaged = bytearray(data)
    damaged[offset] = 0xFF
    return bytes(damaged)


@pytest.mark.parametrize("name", COLUMNS)
@pytest.mark.parametrize("where", ["first", "middle", "last"])
@pytest.mark.parametrize("sidecar", [True, False], ids=["sidecar", "no_sidecar"])
def test_a_column_name_flipped_in_the_schema_is_refused(tables, tmp_path, capsys, name, where,
                                                        sidecar):
    """The schema's copy of a column name with one byte not UTF-8: pyarrow raises
    UnicodeDecodeError, which is named in the one line."""
    path = copy_table(tables["parquet"], tmp_path, sidecar)
    data = path.read_bytes()
    offset = footer_offsets(data, name)[0] + {"first": 0, "middle": len(name) // 2,
                                              "last": len(name) - 1}[where]
    path.write_bytes(flipped(data, offset))
    line = one_line_error(capsys, main(["summary", str(path)]),
                          f"{path}: not a Parquet table written by 'aql run' (truncated or damaged")
    assert "UnicodeDecodeError" in line


@pytest.mark.parametrize("name", COLUMNS)
def test_a_column_name_flipped_anywhere_in_the_footer_gets_one_line(tables, tmp_path, capsys,
                                                                    name):
    """Every copy of the name in the footer (the schema's and the column chunks'), each byte of
    it flipped in turn: one line naming the table, whichever check catches it."""
    original = tables["parquet"].read_bytes()
    offsets = footer_offsets(original, name)
    for occurrence in offsets:
        for offset in range(occurrence, occurrence + len(name)):
            path = copy_table(tables["parquet"], tmp_path)
            path.write_bytes(flipped(original, offset))
            one_line_error(capsys, main(["summary", str(path)]), str(path))


def test_a_truncated_parquet_table_keeps_its_message(tables, tmp_path, capsys):
    path = copy_table(tables["parquet"], tmp_path)
    path.write_bytes(path.read_bytes()[:300])
    one_line_error(capsys, main(["summary", str(path)]), "not a Parquet table")


# --- a sidecar whose fields have the wrong type -------------------------------------------------

def set_parameter(name, value):
    def change(record):
        record["parameters"][name] = value
        return record
    return change


def set_option(name, value):
    def change(record):
        record["parameters"]["config"][name] = value
        return record
    return change


SIDECAR_FIELDS = [
    ("rows_text", set_parameter("rows", "abc"), "field 'rows' must be an integer, got 'abc'"),
    ("rows_bool", set_parameter("rows", True), "field 'rows' must be an integer, got True"),
    ("rows_float", set_parameter("rows", 10.0), "field 'rows' must be an integer, got 10.0"),
    ("rows_negative", set_parameter("rows", -1), "field 'rows' must be an integer >= 0, got -1"),
    ("rows_huge", set_parameter("rows", 10**30), "field 'rows' must be a 64-bit integer"),
    ("rows_null", set_parameter("rows", None), "field 'rows' must be an integer, got None"),
    ("algorithms_number", set_parameter("algorithms", 5),
     "field 'algorithms' must be a non-empty list of algorithm names (strings), got 5"),
    ("algorithms_string", set_parameter("algorithms", "ql"), "field 'algorithms' must be"),
    ("algorithms_of_numbers", set_parameter("algorithms", [5]), "field 'algorithms' must be"),
    ("algorithms_empty", set_parameter("algorithms", []), "field 'algorithms' must be"),
    ("seeds_number", set_parameter("seeds", 5), "field 'seeds' must be a string, got 5"),
    ("seed_ranges_number", set_parameter("seed_ranges", 5),
     "field 'seed_ranges' must be a string, got 5"),
    ("seed_ranges_text", set_parameter("seed_ranges", "x-y"),
     "field 'seed_ranges': 'x-y': expected a range A-B"),
    ("seed_list_mixed", set_parameter("seed_list", ["a", 1]),
     "field 'seed_list' must be a list of integers >= 0"),
    ("root_seed_text", set_parameter("root_seed", "2008"),
     "field 'root_seed' must be an integer, got '2008'"),
    ("root_seed_bool", set_parameter("root_seed", False), "field 'root_seed' must be an integer"),
    ("tracked_pairs_number", set_parameter("tracked_pairs", 5),
     "field 'tracked_pairs' must be null or a list of [state, action] integer pairs, got 5"),
    ("tracked_pairs_bad_pair", set_parameter("tracked_pairs", [[394, "a"]]),
     "field 'tracked_pairs' must be null or a list"),
    ("map_null", set_parameter("map", None), "field 'map' must be a string, got None"),
    ("map_text_number", set_parameter("map_text", 5), "field 'map_text' must be a string, got 5"),
    ("format_list", set_parameter("format", []), "field 'format' must be a string, got []"),
    ("table_sha256_number", set_parameter("table_sha256", 5),
     "field 'table_sha256' must be a string, got 5"),
    ("config_number", set_parameter("config", 5),
     "field 'config' must be an object (the options of the run), got 5"),
    ("config_list", set_parameter("config", [1000]), "field 'config' must be an object"),
    ("greedy_cap_text", set_option("greedy_cap", "x"),
     "field 'config.greedy_cap' must be an integer, got 'x'"),
    ("greedy_cap_bool", set_option("greedy_cap", True),
     "field 'config.greedy_cap' must be an integer, got True"),
    ("greedy_cap_zero", set_option("greedy_cap", 0),
     "field 'config.greedy_cap' must be an integer >= 1, got 0"),
    ("greedy_cap_huge", set_option("greedy_cap", 2**70),
     "field 'config.greedy_cap' must be a 64-bit integer"),
    ("episodes_float", set_option("episodes", 5.5),
     "field 'config.episodes' must be an integer, got 5.5"),
    ("alpha_text", set_option("alpha", "a"), "field 'config.alpha' must be a finite number, got 'a'"),
    ("a_bool_option_number", set_option("fail_ends_episode", 1),
     "field 'config.fail_ends_episode' must be true or false, got 1"),
    ("a_text_option_number", set_option("reblame", 1), "field 'config.reblame' must be a string"),
    ("parameters_list", lambda record: {**record, "parameters": []},
     "field 'parameters' must be an object, got array []"),
    ("parameters_text", lambda record: {**record, "parameters": "x"},
     "field 'parameters' must be an object, got string 'x'"),
    ("top_level_list", lambda record: [record],
     "not the JSON 'aql run' writes (the top level must be an object, got array"),
    ("top_level_number", lambda record: 5,
     "not the JSON 'aql run' writes (the top level must be an object, got number 5)"),
]


@pytest.mark.parametrize("suffix", ["csv", "parquet"])
@pytest.mark.parametrize("change, expected", [case[1:] for case in SIDECAR_FIELDS],
                         ids=[case[0] for case in SIDECAR_FIELDS])
def test_a_sidecar_field_of_the_wrong_type_is_refused(tables, tmp_path, capsys, suffix, change,
                                                      expected):
    path = copy_table(tables[suffix], tmp_path)
    sidecar = path.with_suffix(".json")
    sidecar.write_text(json.dumps(change(json.loads(sidecar.read_text()))))
    one_line_error(capsys, main(["summary", str(path)]), f"{sidecar}: {expected}")


def test_the_sidecar_checks_keep_a_good_sidecar_and_the_older_messages(tables, tmp_path, capsys):
    """An option the sidecar does not hold is no error; a missing table_sha256 and JSON that does
    not parse keep their messages."""
    path = copy_table(tables["csv"], tmp_path)
    sidecar = path.with_suffix(".json")
    record = json.loads(sidecar.read_text())
    del record["parameters"]["config"]["slip"]
    sidecar.write_text(json.dumps(record))
    assert main(["summary", str(path)]) == 0
    capsys.readouterr()
    del record["parameters"]["table_sha256"]
    sidecar.write_text(json.dumps(record))
    one_line_error(capsys, main(["summary", str(path)]), "names no table_sha256")
    sidecar.write_text("{not json")
    one_line_error(capsys, main(["summary", str(path)]), f"{sidecar}: not the JSON 'aql run' writes")


def test_a_sidecar_that_is_not_utf8_is_refused(tables, tmp_path, capsys):
    path = copy_table(tables["csv"], tmp_path)
    sidecar = path.with_suffix(".json")
    sidecar.write_bytes(b'{"parameters": {"map": "\xff"}}')
    one_line_error(capsys, main(["summary", str(path)]), f"{sidecar}: not the JSON 'aql run' writes")


@pytest.mark.parametrize("text, expected", [
    ('{"parameters": {"rows": 1' + "0" * 5000 + '}}', "Exceeds the limit (4300 digits)"),
    ("[" * 100_000 + "]" * 100_000, "nested too deep"),
], ids=["an_integer_of_5000_digits", "nested_too_deep"])
def test_a_sidecar_python_cannot_parse_is_refused(tables, tmp_path, capsys, text, expected):
    path = copy_table(tables["csv"], tmp_path)
    path.with_suffix(".json").write_text(text)
    line = one_line_error(capsys, main(["summary", str(path)]),
                          f"{path.with_suffix('.json')}: not the JSON 'aql run' writes")
    assert expected in line and len(line) < 300


# --- a table or sidecar that is not a regular file ----------------------------------------------

@pytest.mark.parametrize("suffix", ["csv", "parquet"])
def test_a_fifo_table_is_refused_before_it_is_opened(tmp_path, capsys, suffix):
    path = tmp_path / f"runs.{suffix}"
    os.mkfifo(path)
    with deadline():
        code = main(["summary", str(path)])
    one_line_error(capsys, code, f"{path}: is a named pipe (FIFO), not a regular file")


@pytest.mark.skipif(not os.path.exists("/dev/zero"), reason="no /dev/zero")
def test_a_device_is_refused(capsys):
    with deadline():
        code = main(["summary", "/dev/zero"])
    one_line_error(capsys, code, "/dev/zero: is a character device, not a regular file")


@pytest.mark.parametrize("suffix", ["csv", "parquet"])
def test_a_folder_is_refused(tmp_path, capsys, suffix):
    path = tmp_path / f"runs.{suffix}"
    path.mkdir()
    line = one_line_error(capsys, main(["summary", str(path)]), f"{path}: is a folder, not a table")
    assert "not a regular file" in line


@pytest.mark.parametrize("suffix", ["csv", "parquet"])
def test_a_fifo_sidecar_is_refused_before_it_is_opened(tables, tmp_path, capsys, suffix):
    path = copy_table(tables[suffix], tmp_path, sidecar=False)
    os.mkfifo(path.with_suffix(".json"))
    with deadline():
        code = main(["summary", str(path)])
    one_line_error(capsys, code, f"{path.with_suffix('.json')}: is a named pipe (FIFO), not a "
                   "regular file")


def test_a_folder_sidecar_is_refused(tables, tmp_path, capsys):
    path = copy_table(tables["csv"], tmp_path, sidecar=False)
    path.with_suffix(".json").mkdir()
    one_line_error(capsys, main(["summary", str(path)]), f"{path.with_suffix('.json')}: is a folder")
