"""Generated maps (aql.world.mapgen), map features (aql.world.features), ``aql maps generate``."""

from __future__ import annotations

import csv
import os
import re
import subprocess
import sys
import time
from collections import deque
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from aql.cli import main as cli_main
from aql.world import features
from aql.world.grid import GridMap, distance_to_goal, load_map, parse_map, reachable_states
from aql.world.mapgen import (
    CHECK_NAMES,
    FAMILIES,
    FAMILY_NUMBER,
    PAPER_CONSTRAINTS,
    Constraints,
    MapGenerationError,
    check_map,
    generate,
    generate_map,
    map_text,
)

ROOT = Path(__file__).resolve().parents[1]
MOVES = ((0, 1), (0, -1), (-1, 0), (1, 0))  # East, West, South, North; rows from the bottom

family_names = st.sampled_from(sorted(FAMILIES))
seeds = st.integers(min_value=0, max_value=2**63)
indices = st.integers(min_value=0, max_value=10**6)


# --- helpers written here, independent of aql ---------------------------------------

def grid_lines(text: str) -> list[str]:
    """The cell rows of a map text, bottom row first (comment lines dropped)."""
    rows = [line for line in text.splitlines() if line and not line.startswith("#")]
    return rows[::-1]


def cell(rows: list[str], paper_number: int) -> str:
    """Kind of the paper's state n on rows given bottom row first."""
    row, col = divmod(paper_number - 1, len(rows[0]))
    return rows[row][col]


def on_grid(rows, r, c) -> bool:
    return 0 <= r < len(rows) and 0 <= c < len(rows[0])


def kinds_next_to(rows, r, c) -> list[str]:
    return [rows[r + dr][c + dc] for dr, dc in MOVES if on_grid(rows, r + dr, c + dc)]


def bfs_distances(rows, start, banned=frozenset()):
    """Fewest moves from ``start`` (row, col) to each cell, passing through '.' and 'S' only;
    ``banned`` holds ((row, col), move number 0..3) never taken."""
    distance = {start: 0}
    queue = deque([start])
    while queue:
        r, c = queue.popleft()
        if rows[r][c] in "FG":
            continue
        for k, (dr, dc) in enumerate(MOVES):
            nxt = (r + dr, c + dc)
            if on_grid(rows, *nxt) and nxt not in distance and ((r, c), k) not in banned:
                distance[nxt] = distance[(r, c)] + 1
                queue.append(nxt)
    return distance


def find(rows, kind):
    return [(r, c) for r in range(len(rows)) for c in range(len(rows[0])) if rows[r][c] == kind]


def shortest_to_goal(rows, banned=frozenset()):
    distance = bfs_distances(rows, find(rows, "S")[0], banned)
    found = [distance[g] for g in find(rows, "G") if g in distance]
    return min(found) if found else None


def assert_hard_constraints(rows, constraints):
    """Every hard constraint of the paper's text, checked on the rows alone."""
    assert len(rows) == constraints.height and {len(r) for r in rows} == {constraints.width}
    assert set("".join(rows)) <= set(".SGF")
    assert len(find(rows, "S")) == 1
    assert len(find(rows, "G")) == constraints.n_goals
    assert len(find(rows, "F")) >= constraints.min_fail_cells
    length = shortest_to_goal(rows)
    if constraints.path_length is None:
        assert length is not None
    else:
        assert length == constraints.path_length
    for state in constraints.free_states:
        assert cell(rows, state) == "."
    if constraints.goal_next_to is not None:
        assert cell(rows, constraints.goal_next_to) == "."
        r, c = divmod(constraints.goal_next_to - 1, constraints.width)
        assert "G" in kinds_next_to(rows, r, c)
    for r, c in find(rows, "G"):
        assert "." in kinds_next_to(rows, r, c) or "S" in kinds_next_to(rows, r, c)


def count_shortest_walks(rows):
    """Walks of exactly the shortest length from S into a goal through '.'/'S' cells, counted
    step by step (each is a shortest path)."""
    length = shortest_to_goal(rows)
    if length is None:
        return 0
    ways = {find(rows, "S")[0]: 1}
    for _ in range(length):
        after = {}
        for (r, c), n in ways.items():
            if rows[r][c] in "FG":
                continue
            for dr, dc in MOVES:
                if on_grid(rows, r + dr, c + dc):
                    after[(r + dr, c + dc)] = after.get((r + dr, c + dc), 0) + n
        ways = after
    return sum(n for (r, c), n in ways.items() if rows[r][c] == "G")


def grid_of(text: str) -> GridMap:
    return parse_map(text, "<test>")


# --- hard constraints on every family ------------------------------------------------

@settings(max_examples=40, deadline=None)
@given(family=family_names, index=indices, root_seed=seeds)
def test_every_paper_map_meets_the_hard_constraints(family, index, root_seed):
    generated = generate_map(family, index, root_seed)
    text = map_text(generated)
    rows = grid_lines(text)
    assert_hard_constraints(rows, PAPER_CONSTRAINTS)
    assert generated.checks == {name: True for name in CHECK_NAMES}
    assert check_map(generated.grid) == generated.checks
    assert generated.draws >= 1
    start = find(rows, "S")[0]
    assert generated.parameters["start_state"] == start[0] * 20 + start[1] + 1
    if FAMILIES[family].start == "state1":
        assert start == (0, 0)
    goals = sorted(r * 20 + c + 1 for r, c in find(rows, "G"))
    assert generated.parameters["goal_states"] == " ".join(map(str, goals))
    assert generated.parameters["fail_cells"] == len(find(rows, "F"))


@settings(max_examples=25, deadline=None)
@given(family=family_names, root_seed=seeds,
       height=st.integers(6, 30), width=st.integers(6, 30))
def test_other_sizes_meet_their_constraints(family, root_seed, height, width):
    constraints = Constraints(height=height, width=width, path_length=None, free_states=(),
                              goal_next_to=None)
    generated = generate_map(family, 0, root_seed, constraints)
    assert_hard_constraints(grid_lines(map_text(generated)), constraints)


@pytest.mark.parametrize("size", [50, 100])
def test_large_maps_are_valid_and_quick(size):
    constraints = Constraints(height=size, width=size, path_length=None, free_states=(),
                              goal_next_to=None)
    started = time.perf_counter()
    for family in FAMILIES:
        generated = generate_map(family, 0, 11, constraints)
        rows = grid_lines(map_text(generated))
        assert_hard_constraints(rows, constraints)
        assert generated.features["shortest_path_length"] == shortest_to_goal(rows)
    assert time.perf_counter() - started < 10.0


def test_paper_constraints_are_fast_on_average():
    started = time.perf_counter()
    maps = generate(5, 2008)
    assert len(maps) == 5 * len(FAMILIES)
    assert (time.perf_counter() - started) / len(maps) < 0.5


# --- seeds --------------------------------------------------------------------------

def test_same_root_seed_gives_byte_identical_files(tmp_path):
    generate(2, 99, out_dir=tmp_path / "a")
    generate(2, 99, out_dir=tmp_path / "b")
    names = sorted(p.name for p in (tmp_path / "a").iterdir())
    assert names == sorted(p.name for p in (tmp_path / "b").iterdir())
    assert names == sorted([f"{f}_{i:03d}.txt" for f in FAMILIES for i in range(2)] + ["index.csv"])
    for name in names:
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes()
    assert b"\r" not in (tmp_path / "a" / "index.csv").read_bytes()
    assert not [p for p in (tmp_path / "a").iterdir() if p.name.endswith(".tmp")]


def test_a_map_does_not_depend_on_the_other_maps():
    alone = generate_map("walls", 3, 123)
    among = [g for g in generate(4, 123, families=["mixed", "walls"]) if g.family == "walls"][3]
    assert map_text(alone) == map_text(among)
    reversed_order = [g for g in generate(4, 123, families=["walls", "scattered"])
                      if g.family == "walls"][3]
    assert map_text(alone) == map_text(reversed_order)


def test_seed_stream_is_the_documented_one():
    generated = generate_map("scattered", 2, 5)
    key = (FAMILY_NUMBER["scattered"], 2)
    rng = np.random.default_rng(np.random.SeedSequence(5, spawn_key=key))
    from aql.world.mapgen import propose

    for _ in range(generated.draws - 1):
        propose(rng, FAMILIES["scattered"], PAPER_CONSTRAINTS)
    last = propose(rng, FAMILIES["scattered"], PAPER_CONSTRAINTS)
    assert (last.cells == generated.grid.cells).all()


def test_different_maps_differ():
    texts = {generate_map("mixed", i, 1).grid.to_text() for i in range(5)}
    assert len(texts) == 5
    assert generate_map("mixed", 0, 1).grid.to_text() != generate_map("mixed", 0, 2).grid.to_text()
    assert len(set(FAMILY_NUMBER.values())) == len(FAMILY_NUMBER) == len(FAMILIES)


# --- impossible and failing constraints ---------------------------------------------

def test_plainly_impossible_constraints_fail_at_once():
    started = time.perf_counter()
    with pytest.raises(MapGenerationError) as caught:
        generate_map("walls", 0, 1, Constraints(height=5, width=5))
    assert time.perf_counter() - started < 1.0
    message = str(caught.value)
    assert "\n" not in message
    assert message.startswith("impossible constraints for a 5x5 map of family 'walls': ")
    assert "a shortest path of 33 actions needs at least 38 cells" in message
    assert "the grid has 25" in message
    assert "states 394, 191, 67 are outside 1..25" in message


@pytest.mark.parametrize("changes, words", [
    ({"free_states": (401,)}, "state 401 is outside 1..400"),
    ({"goal_next_to": 0}, "state 0 is outside 1..400"),
    ({"n_goals": 0}, "n_goals must be an integer >= 1"),
    ({"path_length": 0}, "path_length must be an integer >= 1 or None"),
    ({"max_draws": 0}, "max_draws must be an integer >= 1"),
    ({"height": 0}, "height and width must be integers >= 1"),
    ({"free_states": (1,)}, "S on state 1, but state 1 must be a free cell"),
    ({"height": 1000, "width": 1000}, "more than this generator handles"),
])
def test_impossible_constraint_messages(changes, words):
    fields = {"height": 20, "width": 20, **changes}
    with pytest.raises(MapGenerationError, match=re.escape(words)):
        generate_map("scattered", 0, 1, Constraints(**fields))


def test_rejection_gives_up_with_the_most_failed_constraint():
    constraints = Constraints(height=6, width=6, path_length=30, free_states=(),
                              goal_next_to=None, max_draws=200)
    started = time.perf_counter()
    with pytest.raises(MapGenerationError) as caught:
        generate_map("walls", 0, 1, constraints)
    assert time.perf_counter() - started < 5.0
    assert re.fullmatch(r"no 6x6 map of family 'walls' met the constraints in 200 draws: "
                        r"shortest path 30 was never met \(closest: \d+\)", str(caught.value))


@pytest.mark.parametrize("call, words", [
    (lambda: generate_map("nope", 0, 1), "unknown map family 'nope'; known: scattered, walls"),
    (lambda: generate_map("walls", -1, 1), "map index must be an integer >= 0"),
    (lambda: generate_map("walls", 0, -1), "root seed must be an integer >= 0"),
    (lambda: generate(0, 1), "count must be an integer >= 1"),
    (lambda: generate(1, 1, families=["walls", "nope"]), "unknown map family 'nope'"),
])
def test_bad_arguments(call, words):
    with pytest.raises(MapGenerationError, match=re.escape(words)):
        call()


# --- map text -----------------------------------------------------------------------

@settings(max_examples=12, deadline=None)
@given(family=family_names, index=st.integers(0, 50))
def test_map_text_round_trip(family, index):
    generated = generate_map(family, index, 42)
    text = map_text(generated)
    parsed = parse_map(text)
    assert (parsed.cells == generated.grid.cells).all()
    header = [line for line in text.splitlines() if line.startswith("#")]
    assert len(text.splitlines()) == len(header) + 20
    body = "\n".join(header)
    for name in [*generated.parameters, *CHECK_NAMES, *generated.features]:
        assert f"#   {name}" in body
    assert f"# family: {family} " in body and "# root seed: 42" in body
    assert f"# draws: {generated.draws} " in body


# --- features: hand-made maps --------------------------------------------------------

def test_features_of_a_map_with_one_fail_cell():
    # S at (0,0), G at (2,2), F at (1,1): two shortest paths (East East North North, and
    # North North East East), every cell but F on one of them.
    f = features.map_features(grid_of("..G\n.F.\nS..\n"))
    assert f["shortest_path_length"] == 4
    assert f["shortest_path_count"] == 2
    assert f["route_cells"] == 8
    assert f["fail_next_to_route"] == 1
    assert f["fail_cells"] == 1
    assert (f["wall_count"], f["wall_cells"], f["walls_across_route"]) == (0, 0, 0)
    assert (f["enterable_goals"], f["detour"], f["start_state"], f["goal_states"]) == (1, 0, 1, "9")
    assert f["pairs_updatable"] == "none"  # states 394, 191, 67 are not on a 3 x 3 map
    assert f["avoiding_path_length"] == 4 and f["avoids_paper_pairs_within_35"] is True


def test_features_of_a_map_with_a_wall():
    # Row 2 is a wall but for its east end: go to column 4 (anyhow through rows 0-1, 5 ways),
    # up to the top row, then 4 West into G: 4 + 3 + 4 = 11 actions.
    grid = grid_of("G....\nFFFF.\n.....\nS....\n")
    f = features.map_features(grid)
    assert f["shortest_path_length"] == 11
    assert f["detour"] == 8  # the Manhattan distance is 3
    assert f["shortest_path_count"] == 5
    assert f["route_cells"] == 16  # rows 0-1 (10), (2,4), the top row (5)
    assert f["fail_next_to_route"] == 4
    assert (f["wall_count"], f["wall_cells"], f["walls_across_route"]) == (1, 4, 1)
    assert features.route_rectangle(grid) == (0, 3, 0, 0)


def test_features_of_a_map_with_an_unenterable_goal():
    # Goal (2,0) lies between a goal and a fail cell: it cannot be entered.
    f = features.map_features(grid_of("GG..\nF...\nS...\n"))
    assert f["enterable_goals"] == 1
    assert f["shortest_path_length"] == 3 and f["shortest_path_count"] == 1
    assert f["reachable_fail_cells"] == 1 and f["reachable_cells"] == 9


def test_detour_is_measured_to_the_goal_reached():
    # G at (2,0) is 2 from S as the crow flies but 4 round the fail cell; G at (0,3) is 3.
    grid = grid_of("G...\nF...\nS..G\n")
    f = features.map_features(grid)
    assert f["shortest_path_length"] == 3 and f["detour"] == 0
    assert features.nearest_goals(grid) == [3]  # the 0-based state of (row 0, column 3)
    assert f["walls_across_route"] == 0
    # East 2, North 2, West 2 round the two fail cells: 6 actions where the Manhattan distance is 2
    assert features.shortest_path_length(grid_of("G...\nFF..\nS...\n")) == 6
    assert features.detour(grid_of("G...\nFF..\nS...\n")) == 4


def test_features_of_an_open_map(open_grid):
    f = features.map_features(open_grid)  # 5 x 5, S bottom-left, G top-right, no fail cell
    assert f["shortest_path_count"] == 70  # 8 moves, 4 of them North: C(8, 4)
    assert f["route_cells"] == 25
    assert f["fail_cells"] == 0 and f["fail_next_to_route"] == 0


def test_walls_are_components_of_at_least_four_cells():
    grid = grid_of("FFFF.FFFF\nFF.FF...G\nS........\n")
    # the top row's left four join FF below them (columns 1-2) and, through column 4, FF at
    # columns 4-5 of the middle row: 8 cells; the top row's right four stand alone
    assert [len(c) for c in features.fail_components(grid)] == [8, 4]
    assert features.wall_count(grid) == 2 and features.wall_cells(grid) == 12
    assert features.wall_count(grid_of("FFF.G\nS....\n")) == 0


def test_features_of_the_reconstruction():
    """On aql/maps/fig3_reconstruction.txt: one enterable goal, shortest path 33, and no path
    into a goal that avoids the paper's pairs: goals 396-398 have only goal and fail neighbours
    (row 19 from the bottom is fail under them, 399-400 are cut off), and 395 is entered only
    from 394 (375 under it is fail), so every way in takes Q(394,1)."""
    grid = load_map()
    f = features.map_features(grid)
    assert f["enterable_goals"] == 1
    assert f["shortest_path_length"] == 33
    assert f["avoiding_path_length"] is None
    assert f["avoids_paper_pairs_within_35"] is False
    assert f["pairs_updatable"] == "394:1 394:2 191:4 67:1"
    assert f["start_state"] == 1 and f["goal_states"] == "395 396 397 398"
    assert f["detour"] == 0
    rows = grid_lines(grid.to_text())
    banned = frozenset({((19, 13), 0), ((19, 13), 1), ((9, 10), 3), ((3, 6), 0)})
    assert shortest_to_goal(rows, banned) is None
    assert f["shortest_path_count"] == count_shortest_walks(rows)
    # with the fail cell under 395 (state 375) removed, a way in from the south avoids them
    opened = grid.cells.copy()
    opened[18, 14] = "."
    opened_grid = GridMap(opened, "<opened>")
    opened_rows = grid_lines(opened_grid.to_text())
    assert features.avoiding_path_length(opened_grid) == shortest_to_goal(opened_rows, banned)
    assert features.avoiding_path_length(opened_grid) is not None


# --- features: properties ------------------------------------------------------------

small_maps = st.integers(2, 5).flatmap(lambda h: st.integers(2, 5).flatmap(
    lambda w: st.lists(st.sampled_from("..F"), min_size=h * w, max_size=h * w).map(
        lambda cells: (h, w, cells))))


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(small_maps, st.data())
def test_features_agree_with_independent_counts(shape, data):
    height, width, kinds = shape
    n = height * width
    start = data.draw(st.integers(0, n - 1))
    goals = data.draw(st.sets(st.integers(0, n - 1).filter(lambda g: g != start),
                              min_size=1, max_size=3))
    kinds = list(kinds)
    kinds[start] = "S"
    for goal in goals:
        kinds[goal] = "G"
    rows = ["".join(kinds[r * width:(r + 1) * width]) for r in range(height)]  # bottom first
    grid = GridMap(np.array([list(r) for r in rows], dtype="<U1"), "<random>")
    length = shortest_to_goal(rows)
    assert features.shortest_path_length(grid) == length
    assert features.shortest_path_count(grid) == count_shortest_walks(rows)
    assert (features.distance_into_goal(grid) == distance_to_goal(grid)).all()
    assert (features.reachable(grid) == reachable_states(grid)).all()
    if length is not None:
        detour = features.detour(grid)
        assert detour >= 0 and detour % 2 == 0
        assert features.route_cells(grid) >= length + 1


# --- the command line ----------------------------------------------------------------

def test_cli_writes_maps_and_index(tmp_path, capsys):
    out = tmp_path / "maps"
    code = cli_main(["maps", "generate", "--count", "2", "--root-seed", "8", "--out", str(out),
                     "--family", "walls", "--family", "anywhere"])
    assert code == 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2
    assert err[0].startswith("walls: 2 maps") and err[1].startswith("anywhere: 2 maps")
    names = sorted(p.name for p in out.iterdir())
    assert names == ["anywhere_000.txt", "anywhere_001.txt", "index.csv",
                     "walls_000.txt", "walls_001.txt"]
    with open(out / "index.csv", newline="", encoding="utf-8") as handle:
        rows = list(csv.DictReader(handle))
    assert [(r["file"], r["family"], r["index"]) for r in rows] == [
        ("walls_000.txt", "walls", "0"), ("walls_001.txt", "walls", "1"),
        ("anywhere_000.txt", "anywhere", "0"), ("anywhere_001.txt", "anywhere", "1")]
    for row in rows:
        rows_of_map = grid_lines((out / row["file"]).read_text(encoding="utf-8"))
        assert_hard_constraints(rows_of_map, PAPER_CONSTRAINTS)
        assert row["root_seed"] == "8" and row["shortest_path_length"] == "33"
        start = find(rows_of_map, "S")[0]
        assert row["start_state"] == str(start[0] * 20 + start[1] + 1)
    written = (out / "walls_001.txt").read_text(encoding="utf-8")
    assert written == map_text(generate_map("walls", 1, 8))


def test_cli_other_size(tmp_path, capsys):
    assert cli_main(["maps", "generate", "--count", "1", "--out", str(tmp_path),
                     "--family", "mixed", "--size", "12x30"]) == 0
    rows = grid_lines((tmp_path / "mixed_000.txt").read_text(encoding="utf-8"))
    assert len(rows) == 12 and len(rows[0]) == 30
    assert shortest_to_goal(rows) is not None


def _one_error_line(capsys, argv) -> str:
    assert cli_main(argv) == 2
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("aql: error: "), captured.err
    assert "Traceback" not in captured.err
    return lines[0]


@pytest.mark.parametrize("extra, words", [
    (["--count", "0"], "--count must be >= 1"),
    (["--count", "1", "--family", "nope"], "invalid choice: 'nope'"),
    (["--count", "1", "--size", "20by20"], "--size '20by20': expected HxW"),
    (["--count", "1", "--size", "0x5"], "--size 0x5: height and width must be >= 1"),
    (["--count", "1", "--size", "2x2"], "impossible constraints for a 2x2 map of family"),
    (["--count", "1", "--root-seed", "-3"], "--root-seed must be >= 0"),
])
def test_cli_bad_arguments_exit_2_with_one_line(tmp_path, capsys, extra, words):
    out = tmp_path / "never"
    line = _one_error_line(capsys, ["maps", "generate", "--out", str(out), *extra])
    assert words in line
    assert not out.exists()  # nothing written before the check


def test_cli_out_is_a_file(tmp_path, capsys):
    afile = tmp_path / "a.txt"
    afile.write_text("x")
    assert "is a file, not a folder" in _one_error_line(
        capsys, ["maps", "generate", "--count", "1", "--out", str(afile)])
    assert "is a file, not a folder" in _one_error_line(
        capsys, ["maps", "generate", "--count", "1", "--out", str(afile / "sub")])


@pytest.mark.skipif(hasattr(os, "geteuid") and os.geteuid() == 0, reason="root can write anywhere")
def test_cli_unwritable_out(tmp_path, capsys):
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o500)
    try:
        line = _one_error_line(capsys, ["maps", "generate", "--count", "1",
                                        "--out", str(locked / "maps")])
        assert "is not writable" in line
    finally:
        locked.chmod(0o700)


def test_cli_unwritable_out_is_reported_before_any_work(tmp_path, capsys, monkeypatch):
    import aql.cli.maps as maps_command

    asked = []
    monkeypatch.setattr(maps_command, "is_writable", lambda folder: asked.append(folder) or False)
    line = _one_error_line(capsys, ["maps", "generate", "--count", "1",
                                    "--out", str(tmp_path / "new" / "maps")])
    out = tmp_path / "new" / "maps"
    assert line == f"aql: error: --out {out}: folder {tmp_path} is not writable"
    assert asked == [tmp_path]
    assert not (tmp_path / "new").exists()


def test_cli_subprocess_matches_in_process(tmp_path):
    result = subprocess.run(
        [sys.executable, "-m", "aql", "maps", "generate", "--count", "1", "--root-seed", "31",
         "--family", "scattered", "--out", str(tmp_path / "sub")],
        cwd=ROOT, capture_output=True, text=True, timeout=120,
        env={**os.environ, "PYTHONHASHSEED": "123"},
    )
    assert result.returncode == 0, result.stderr
    assert result.stderr.strip().startswith("scattered: 1 maps")
    generate(1, 31, families=["scattered"], out_dir=tmp_path / "here")
    for name in ("scattered_000.txt", "index.csv"):
        assert (tmp_path / "sub" / name).read_bytes() == (tmp_path / "here" / name).read_bytes()
    bad = subprocess.run(
        [sys.executable, "-m", "aql", "maps", "generate", "--count", "0", "--out", str(tmp_path)],
        cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert bad.returncode == 2 and bad.stderr.strip() == "aql: error: --count must be >= 1, got 0"
