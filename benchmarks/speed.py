"""How fast is the protocol? Every figure against a plain C loop of the same protocol.

    .venv/bin/python benchmarks/speed.py              # about four minutes on 2 quiet cores
    .venv/bin/python benchmarks/speed.py --quick      # fewer seeds and repetitions
    .venv/bin/python benchmarks/speed.py --tutorial   # also the slow tutorial-style baseline
    .venv/bin/python benchmarks/speed.py --sweep-runs 20000   # f at the Dask target's size (+4 min)

The yardstick is benchmarks/c_reference/protocol.c: the protocol of Tables I
and II in plain C99 (cc -O2, one core), drawing the same random numbers, so
that its runs are aql's runs, record for record (tests/test_c_reference.py).
Each of issue 15's targets is printed beside its figure.

s. Start-up: a trivial ``python -m aql run`` (1 seed, 1 episode) in a fresh
   process, and the same steps one by one (import aql, the run path's
   imports, numba's cache load and first compiled call, the run, building
   the columns, writing the table).
a. Runs per second per core, aql against the C loop, both algorithms, the
   same seeds: aql.run (all of it) and the compiled call alone.
b. ``python -m aql run --algorithm ql`` of 200 and 2,000 seeds in a fresh
   process, against the C loop's same runs on one core, interleaved.
c. How the cost of a run grows with the episodes and with the grid.
d. Memory per run: the arrays a run allocates, and peak RSS.
e. (--tutorial) the tutorial-style plain-Python loop, the baseline of the speed-up.
f. Sweep throughput: the same runs through the sweep engine on 1 and 2 local
   workers and on a two-worker Dask LocalCluster (200 runs; the Dask target
   is at 20,000: ``--sweep-runs 20000`` or ``AQL_BENCH_SWEEP_RUNS=20000``).
g. ``aql run``'s peak memory as the seed count grows (results stream to disk).
h. Small sweeps in the main process against two workers: where the engine's
   threshold (aql.runs.engine.IN_PROCESS_BELOW) stands against the crossover.

The load average at the start and at the end is printed and recorded: a
figure measured while others use the cores is slower than the machine.

The key figures also go to data/benchmark.csv (what, algorithm, value, unit,
figure), which the README's speed table and the claims ledger read; they are
measurements of this machine on the day, regenerated only by this script.

Timing. The machine's cores are shared, so every figure is a minimum over
repetitions, and comparisons interleave their contenders in one process
(rotating which goes first). Per-core figures are CPU time of the thread
(``time.thread_time``; the C program reports its own CPU time per run),
which time spent waiting for a core does not inflate; wall clock is printed
beside it. Process figures (b, d) are wall clock of fresh processes.
"""

from __future__ import annotations

import argparse
import cProfile
import os
import platform
import pstats
import re
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))

import aql  # noqa: E402
import numba  # noqa: E402
from aql.config import PAPER_TRACKED_PAIRS, Config  # noqa: E402
from aql.learners.protocol import run_protocol  # noqa: E402
from aql.learners.record import generators  # noqa: E402
from aql.world.grid import action_index, parse_map, state_index  # noqa: E402
from aql.world.transitions import build_world  # noqa: E402
import c_reference  # noqa: E402

ALGORITHMS = ("ql", "aql")
TARGET_PER_CORE = 1.10  # aql within 10% of the C loop, per core
# issue 15's targets, each beside the figure of the day it was filed (a quiet 2-core machine)
TARGET_TRIVIAL = 1.3  # s: `aql run --seeds 0 --episodes 1`, a fresh process (2.3 s then)
TARGET_CLI = {200: 1.2, 2000: 0.55}  # aql run's wall / the C loop's on one core (2.45x, 0.64x then)
BEFORE_CLI = {200: 2.45, 2000: 0.64}
TARGET_DASK = 0.9  # a 2-worker LocalCluster's throughput / 2 local workers' at 20,000 runs
DASK_TARGET_RUNS = 20_000


# --- timing -------------------------------------------------------------------------------------

def timed(call):
    """(CPU seconds of this thread, wall seconds) of ``call()``."""
    cpu, wall = time.thread_time(), time.perf_counter()
    call()
    return time.thread_time() - cpu, time.perf_counter() - wall


def fresh_process(command: list[str], env: dict | None = None) -> tuple[float, str, str]:
    """Wall seconds of a fresh process from the project root, its stdout and stderr."""
    started = time.perf_counter()
    result = subprocess.run(command, cwd=ROOT, capture_output=True, text=True,
                            env={**os.environ, **(env or {})})
    seconds = time.perf_counter() - started
    if result.returncode != 0:
        raise RuntimeError(f"{' '.join(command)} failed:\n{result.stderr[-2000:]}")
    return seconds, result.stdout, result.stderr


def min_fresh(command: list[str], repeats: int) -> float:
    return min(fresh_process(command)[0] for _ in range(repeats))


def tracked_arrays(n_states: int):
    """The paper's Fig. 5 pairs that exist in a world of ``n_states``, as aql.run tracks them."""
    pairs = [(s, a) for s, a in PAPER_TRACKED_PAIRS if s <= n_states]
    return (np.array([state_index(s, n_states) for s, _ in pairs], dtype=np.int64),
            np.array([action_index(a) for _, a in pairs], dtype=np.int64))


class Contest:
    """Per-run minima (CPU and wall) of aql.run, the compiled call and the C loop, interleaved."""

    def __init__(self, algorithm: str, grid, config: Config, seeds, with_run: bool = True):
        self.algorithm, self.grid, self.config, self.seeds = algorithm, grid, config, list(seeds)
        self.world = build_world(grid, config.slip, config.slip_model)
        self.settings = config.settings(accelerated=algorithm == "aql")
        self.tracked = tracked_arrays(grid.n_states)
        names = ("run", "call", "c") if with_run else ("call", "c")
        self.cpu = {name: np.full(len(self.seeds), np.inf) for name in names}
        self.wall = {name: np.full(len(self.seeds), np.inf) for name in names}
        self.steps = None
        self.call(self.seeds[0])  # compile, or load from numba's cache

    def call(self, seed):
        return run_protocol(self.world, self.settings, *generators(seed), *self.tracked,
                            0, -1, 0)

    def measure(self, repeats: int) -> "Contest":
        names = list(self.cpu)
        for repeat in range(repeats):
            shift = repeat % len(names)
            for name in names[shift:] + names[:shift]:
                if name == "c":
                    result = c_reference.run_c(self.algorithm, self.seeds, self.config, self.grid)
                    self.cpu["c"] = np.minimum(self.cpu["c"], result.run_cpu_seconds)
                    self.wall["c"] = np.minimum(self.wall["c"], result.run_seconds)
                    self.steps = result.training_steps / len(self.seeds)
                    continue
                for j, seed in enumerate(self.seeds):
                    if name == "run":
                        cpu, wall = timed(lambda: aql.run(self.algorithm, seed, self.config,
                                                          self.grid))
                    else:
                        rngs = generators(seed)
                        cpu, wall = timed(lambda: run_protocol(
                            self.world, self.settings, *rngs, *self.tracked, 0, -1, 0))
                    self.cpu[name][j] = min(self.cpu[name][j], cpu)
                    self.wall[name][j] = min(self.wall[name][j], wall)
        return self

    def per_run(self, name: str, clock: str = "cpu") -> float:
        """Mean over the seeds of the per-run minimum, seconds."""
        return float(np.mean((self.cpu if clock == "cpu" else self.wall)[name]))


# --- the sections ---------------------------------------------------------------------------------

def machine() -> None:
    model = next((line.split(":", 1)[1].strip() for line in
                  Path("/proc/cpuinfo").read_text().splitlines() if line.startswith("model name")),
                 platform.processor() or "?") if Path("/proc/cpuinfo").exists() else "?"
    usable = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    cc = c_reference.compiler()
    cc_version = subprocess.run([cc, "--version"], capture_output=True, text=True).stdout
    load = os.getloadavg() if hasattr(os, "getloadavg") else (np.nan,) * 3
    START_LOAD[:] = load
    print(f"machine: {os.cpu_count()} cores ({usable} usable), {model}; load average "
          f"{', '.join(f'{x:.2f}' for x in load)} at the start (others share these cores)")
    print(f"         python {sys.version.split()[0]}, numpy {np.__version__}, "
          f"numba {numba.__version__}, {cc_version.splitlines()[0]} (C loop: "
          f"{cc} {' '.join(c_reference.COMPILE)})")


FIGURES: list[dict] = []  # what goes to data/benchmark.csv
START_LOAD: list[float] = []  # os.getloadavg() when the benchmark started


def record(what: str, algorithm: str, value: float, unit: str, figure: str) -> None:
    FIGURES.append({"what": what, "algorithm": algorithm, "value": value, "unit": unit,
                    "figure": figure})


def section_a(grid, seeds, repeats: int) -> None:
    print(f"\na. runs per second per core: aql against the C loop, reconstruction map, "
          f"Config() (500 episodes), seeds {seeds[0]}-{seeds[-1]}")
    print(f"   CPU time of each run, minimum over {repeats} interleaved repetitions, then the mean "
          "over the seeds; ratio = aql's time / C's (target <= "
          f"{TARGET_PER_CORE:.2f}); wall-clock ratio in brackets")
    print(f"   {'':4} {'C loop':>10} {'compiled call':>24} {'aql.run':>24}  {'steps/run':>9}")
    contests = {}
    for algorithm in ALGORITHMS:
        contest = Contest(algorithm, grid, Config(), seeds).measure(repeats)
        contests[algorithm] = contest
        c_time = contest.per_run("c")
        cells = []
        for name in ("call", "run"):
            ratio = contest.per_run(name) / c_time
            wall_ratio = contest.per_run(name, "wall") / contest.per_run("c", "wall")
            mark = "ok" if ratio <= TARGET_PER_CORE else "over"
            cells.append(f"{1 / contest.per_run(name):6.1f}/s {ratio:5.2f}x {mark:4} "
                         f"[{wall_ratio:4.2f}]")
        print(f"   {algorithm:4} {1 / c_time:8.1f}/s {cells[0]:>24} {cells[1]:>24}  "
              f"{contest.steps:9,.0f}")
        name = {"ql": "Q-learning", "aql": "accelerated Q-learning"}[algorithm]
        call = contest.per_run("call")
        record("runs per second per core, compiled loop", algorithm, 1 / call, "runs/s",
               f"{name}: {1 / call:.0f} runs/s per core ({call / c_time:.2f}x the C loop's time; "
               f"{contest.steps:,.0f} training steps per run)")
        record("time per training step", algorithm, call / contest.steps * 1e9, "ns",
               f"{name}: {call / contest.steps * 1e9:.0f} ns per training step, greedy runs included")

    print("\n   aql.run's Python around the compiled call, per run (CPU, minima as above):")
    world_seconds = min(timed(lambda: build_world(grid))[0] for _ in range(200))
    generator_seconds = min(timed(lambda: generators(0))[0] for _ in range(200))
    tiny = parse_map("SG\n", "<1x2>")
    tiny_world, tiny_settings = build_world(tiny), Config(episodes=1).settings(True)
    tiny_tracked = (np.array([0], dtype=np.int64), np.array([0], dtype=np.int64))
    run_protocol(tiny_world, tiny_settings, *generators(0), *tiny_tracked, 0, -1, 0)
    fixed = np.inf
    for seed in range(300):
        rngs = generators(seed)
        fixed = min(fixed, timed(lambda: run_protocol(tiny_world, tiny_settings, *rngs,
                                                      *tiny_tracked, 0, -1, 0))[0])
    for algorithm, contest in contests.items():
        overhead = contest.per_run("run") - contest.per_run("call")
        print(f"   {algorithm:4} aql.run - compiled call = {overhead * 1e6:6.0f} us "
              f"({overhead / contest.per_run('run'):.0%} of aql.run)")
    print(f"        of which build_world(map): {world_seconds * 1e6:.0f} us; generators(seed), "
          f"three numpy Generators: {generator_seconds * 1e6:.0f} us; the rest is aql.run's own "
          "checks and the RunRecord")
    print(f"        and inside the compiled call, a fixed cost of {fixed * 1e6:.0f} us per call "
          "(a 1-episode run on a 1x2 map: unboxing the world, the settings and three fresh "
          "Generators, allocating and boxing the records)")
    profile = cProfile.Profile()
    one_episode = Config(episodes=1)
    aql.run("ql", 0, one_episode, grid)
    profile.enable()
    for seed in range(100):
        aql.run("ql", seed, one_episode, grid)
    profile.disable()
    stats = pstats.Stats(profile).stats
    total = sum(entry[2] for entry in stats.values())
    top = sorted(stats.items(), key=lambda item: -item[1][2])[:5]
    print("        cProfile of 100 one-episode aql.run calls, the functions with the most own "
          "time (cProfile inflates small calls):")
    for (file, line, name), entry in top:
        where = Path(file).name if file != "~" else "builtin"
        print(f"          {entry[2] / total:5.1%}  {name} ({where}:{line})")


# A fresh process doing what `aql run --algorithm ql --seeds 0 --episodes 1` does, step by step, with
# the wall seconds of each (issue 15's profile of the day it was filed beside each step).
STARTUP_STEPS = """
import os, sys, tempfile, time
from pathlib import Path
laps, mark = [], time.perf_counter()
def lap(name):
    global mark
    now = time.perf_counter()
    laps.append((name, now - mark))
    mark = now
import aql
lap("import aql")
from aql.cli import load_compiled_loop, run as command
from aql.config import Config
from aql.provenance import write_sidecar
from aql.runs import engine
from aql.learners.record import EPISODE_ARRAYS
from aql.runs.spec import make_spec
from aql.world.grid import load_map
lap("import the run path (numpy, numba, pyarrow, the compiled modules)")
load_compiled_loop()
lap("numba's cache load and a first compiled call")
spec = make_spec([load_map()], ["ql"], [0], Config(episodes=1), record_episodes=tuple(EPISODE_ARRAYS))
points, keys, tasks = engine.plan(spec)
(key, task), = tasks.items()
run = task.source.runner(task.algorithm, task.config, task.root_seed, task.tracked_pairs)
records = [run(seed) for seed in task.seeds]
lap("the run itself (1 episode)")
table = engine.records_table(records, task.record_episodes)
lap("building the result columns")
with tempfile.TemporaryDirectory() as folder:
    engine.write_partition(Path(folder) / "parts", key, task.seeds, table)
    sweep = engine.Sweep(Path(folder), spec, points, keys, tasks)
    out = Path(folder) / "one.csv"
    command.write_table(sweep, out)
    write_sidecar(out, {"seeds": "0"})
    lap("writing the table (partition, tidy rows, CSV, sidecar)")
print("pandas" in sys.modules, "scipy.linalg" in sys.modules, "gymnasium" in sys.modules)
for name, seconds in laps:
    print(f"{seconds:.6f} {name}")
"""
BEFORE_STEPS = {"import aql": "0.77 s (gymnasium, numba)", "numba's cache load": "~1.0 s",
                "building the result columns": "0.55 s (pandas, pyarrow)"}


def section_startup(repeats: int) -> None:
    """A trivial ``aql run`` in a fresh process, and where its start goes."""
    python = sys.executable
    print(f"\ns. start-up: python -m aql run --algorithm ql --seeds 0 --episodes 1, a fresh process, "
          f"wall, minimum of {repeats}")
    with tempfile.TemporaryDirectory() as folder:
        command = [python, "-m", "aql", "run", "--algorithm", "ql", "--seeds", "0", "--episodes",
                   "1", "--quiet", "--out", f"{folder}/one.csv"]
        trivial = min_fresh(command, repeats)
    verdict = "ok" if trivial <= TARGET_TRIVIAL else "over"
    print(f"   {trivial:6.2f} s  (target <= {TARGET_TRIVIAL} s: {verdict}; 2.3 s when issue 15 was filed)")
    record("aql run, 1 seed and 1 episode, fresh process", "ql", trivial, "s",
           f"`python -m aql run --algorithm ql --seeds 0 --episodes 1`: {trivial:.2f} s wall "
           f"(start-up included; target <= {TARGET_TRIVIAL} s)")
    best: dict[str, float] = {}
    flags = ""
    for _ in range(repeats):
        lines = fresh_process([python, "-c", STARTUP_STEPS])[1].splitlines()
        flags = lines[0]
        for line in lines[1:]:
            seconds, name = line.split(" ", 1)
            best[name] = min(best.get(name, np.inf), float(seconds))
    interpreter = min_fresh([python, "-c", "pass"], repeats)
    print(f"   the same steps in a fresh process, each the minimum of {repeats} (issue 15's "
          "profile when it was filed in brackets):")
    print(f"     {interpreter:6.2f} s  the interpreter (python -c pass, a process of its own)")
    for name, seconds in best.items():
        before = next((text for start, text in BEFORE_STEPS.items() if name.startswith(start)), "")
        print(f"     {seconds:6.2f} s  {name}" + (f"  [{before}]" if before else ""))
    pandas, linalg, gym = (flag == "True" for flag in flags.split())
    print(f"   loaded by then: pandas {'yes' if pandas else 'no'}, scipy.linalg "
          f"{'yes' if linalg else 'no'}, gymnasium {'yes' if gym else 'no'} (target: none)")
    with tempfile.TemporaryDirectory() as folder:
        _, _, stderr = fresh_process([python, "-X", "importtime", "-m", "aql", "run",
                                      "--algorithm", "ql", "--seeds", "0-0", "--episodes", "1",
                                      "--workers", "1", "--quiet", "--out", f"{folder}/one.csv"])
    own: dict[str, int] = {}
    for line in stderr.splitlines():
        match = re.match(r"import time:\s+(\d+) \|\s+(\d+) \|\s+(\S+)", line)
        if match:
            package = match.group(3).split(".")[0]
            own[package] = own.get(package, 0) + int(match.group(1))
    top = sorted(own.items(), key=lambda item: -item[1])[:10]
    print(f"   python -X importtime of the command: {sum(own.values()) / 1e6:.2f} s of imports; by "
          "package (the modules' own time):")
    print("     " + ", ".join(f"{name} {us / 1e6:.2f} s" for name, us in top))


def section_b(grid, repeats: int, seed_counts=(200, 2000)) -> None:
    """``aql run`` of many Q-learning seeds in a fresh process against the C loop's same runs on
    one core, interleaved (aql, C, aql, C, ...) so that both meet the same load."""
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    print(f"\nb. python -m aql run --algorithm ql --seeds 0-N --out <tmp>.csv: a fresh process "
          f"(start, imports, numba's cache load, {cores} cores as the command chooses, the CSV) "
          "against the C loop's same runs in one process on one core (its start and input "
          f"included), wall, minimum of {repeats}, the two interleaved")

    def command_seconds(n_seeds: int, *extra: str) -> float:
        """Wall of the command, into a new folder (no checkpoint to reuse)."""
        with tempfile.TemporaryDirectory() as folder:
            return fresh_process([
                sys.executable, "-m", "aql", "run", "--algorithm", "ql",
                "--seeds", f"0-{n_seeds - 1}", "--out", f"{folder}/bench.csv", "--quiet",
                *extra])[0]

    for n_seeds in seed_counts:
        cli, c_wall, one_worker = np.inf, np.inf, np.inf
        for _ in range(repeats):
            cli = min(cli, command_seconds(n_seeds))
            c_wall = min(c_wall, c_reference.run_c("ql", range(n_seeds), Config(), grid).wall)
            if n_seeds <= 200:
                one_worker = min(one_worker, command_seconds(n_seeds, "--workers", "1"))
        ratio = cli / c_wall
        target = TARGET_CLI.get(n_seeds)
        verdict = "" if target is None else (
            f"; target <= {target}: {'ok' if ratio <= target else 'over'}, "
            f"{BEFORE_CLI[n_seeds]} when issue 15 was filed")
        print(f"   {n_seeds:5,} seeds: the command {cli:6.2f} s, the C loop {c_wall:6.2f} s: "
              f"ratio {ratio:.2f}{verdict}")
        if np.isfinite(one_worker):
            print(f"{'':17}the command with --workers 1: {one_worker:6.2f} s "
                  f"({one_worker / c_wall:.2f})")
        record(f"aql run, {n_seeds} Q-learning seeds, fresh process", "ql", cli, "s",
               f"`python -m aql run --algorithm ql --seeds 0-{n_seeds - 1}`: {cli:.2f} s wall "
               f"(start included, both cores) against {c_wall:.2f} s for the C loop on one core "
               f"({ratio:.2f}x" + (f"; target <= {target}x)" if target else ")"))


def scaled_map(size: int):
    """An open size x size map: S bottom-left, four goals at the far corner, some fail cells."""
    try:
        from aql.world import mapgen
    except ImportError:
        mapgen = None
    if mapgen is not None and hasattr(mapgen, "generate_map") and hasattr(mapgen, "Constraints"):
        constraints = mapgen.Constraints(height=size, width=size, path_length=None,
                                         free_states=(), goal_next_to=None)
        # the first draw of family 'scattered' whose goals lie together in the far corner (a
        # 'block'), else near it ('scattered'), else along the far edge ('strip')
        preference = ("block", "scattered", "strip")
        draws = [mapgen.generate_map("scattered", index, 2008, constraints) for index in range(12)]
        chosen = min(draws, key=lambda g: (preference.index(g.parameters.get("goal_layout"))
                                           if g.parameters.get("goal_layout") in preference
                                           else len(preference), g.index))
        how = (f"aql.world.mapgen 'scattered' map {chosen.index} (goals: "
               f"{chosen.parameters.get('goal_layout')} {chosen.parameters.get('goal_states')})")
        return chosen.grid, how
    rng = np.random.default_rng(np.random.SeedSequence(2008, spawn_key=(size,)))
    cells = np.full((size, size), ".")
    cells[0, 0] = "S"
    cells[-2:, -2:] = "G"  # the far corner, rows counted from the bottom
    free = np.argwhere(cells == ".")
    for row, col in free[rng.choice(len(free), size=max(1, size * size // 40), replace=False)]:
        if row + col > 2 and (row < size - 3 or col < size - 3):  # keep S and the goals open
            cells[row, col] = "F"
    text = "\n".join("".join(row) for row in cells[::-1]) + "\n"
    return parse_map(text, f"<{size}x{size}>"), "a seeded maker in speed.py (no aql.world.mapgen)"


def section_c(grid, episode_counts, sizes, seeds, repeats: int) -> None:
    print(f"\nc. the cost of one run as it grows: the compiled call and the C loop, CPU ms per run "
          f"(minimum over {repeats} repetitions, mean over seeds {seeds[0]}-{seeds[-1]}), "
          "ns per training step")
    print(f"   {'':28} {'ql: C':>9} {'aql':>9} {'ratio':>6} {'ns/step':>8}   "
          f"{'aql: C':>9} {'aql':>9} {'ratio':>6} {'ns/step':>8}")

    def row(label, grid, config, seeds):
        cells = []
        for algorithm in ALGORITHMS:
            contest = Contest(algorithm, grid, config, seeds, with_run=False).measure(repeats)
            c_time, call_time = contest.per_run("c"), contest.per_run("call")
            per_step = call_time / contest.steps * 1e9
            cells.append(f"{c_time * 1e3:9.2f} {call_time * 1e3:9.2f} {call_time / c_time:6.2f} "
                         f"{per_step:8.1f}")
            name = {"ql": "Q-learning", "aql": "accelerated Q-learning"}[algorithm]
            record(f"cost of one run, {label}", algorithm, call_time * 1e3, "ms",
                   f"{name}: {call_time * 1e3:.1f} ms per run ({contest.steps:,.0f} training "
                   f"steps, {per_step:.0f} ns each; {call_time / c_time:.2f}x the C loop's time)")
        print(f"   {label:28} {cells[0]}   {cells[1]}")

    for episodes in episode_counts:
        row(f"reconstruction, {episodes} episodes", grid, Config(episodes=episodes), seeds)
    for size in sizes:
        big, how = scaled_map(size)
        print(f"   {size}x{size}: {how}, {len(big.states_of_kind('F'))} fail cells")
        row(f"{size}x{size}, 500 episodes", big, Config(), seeds[:2] if size > 20 else seeds)


def run_arrays_bytes(record, config: Config, n_states: int, n_actions: int) -> tuple[int, int]:
    """(bytes of the arrays a run returns, bytes of its working arrays not returned)."""
    returned = sum(getattr(record, name).nbytes for name in vars(record)
                   if isinstance(getattr(record, name), np.ndarray))
    # read from aql/learners/protocol.py: ln(1 - pF) and the tau of each blame per pair, the
    # greedy run's stamps and paths, the first-visit marks, QT and the probabilities of a state,
    # the ring of the last 2c + 1 pairs
    working = (2 * n_states * n_actions * 8 + n_states * 8 + 2 * (config.greedy_cap + 1) * 8
               + n_states + 2 * n_actions * 8 + 2 * (2 * config.c + 1) * 8)
    return returned, working


def section_d(grid, n_seeds: int) -> None:
    config = Config()
    one = aql.run("ql", 0, config, grid)
    n_states, n_actions = one.q_normal.shape
    returned, working = run_arrays_bytes(one, config, n_states, n_actions)
    print(f"\nd. memory per run (reconstruction, Config(): {config.episodes} episodes, "
          f"{n_states} states x {n_actions} actions)")
    print(f"   arrays a run allocates, from their sizes: {returned / 1024:.0f} KiB returned in its "
          f"RunRecord (tables, per-episode records, path) + {working / 1024:.0f} KiB of working "
          "arrays freed at its end")
    from aql.runs import experiment
    if hasattr(experiment, "run_bytes"):
        estimate = experiment.run_bytes(config, n_states)
        print(f"   (aql.runs.experiment.run_bytes, the estimate aql checks memory with: "
              f"{estimate / 1024:.0f} KiB)")
    record("memory per run", "ql", (returned + working) / 1024, "KiB",
           f"{returned / 1024:.0f} KiB returned in a run's record (tables, per-episode records, "
           f"path) and {working / 1024:.0f} KiB of working arrays, reconstruction, "
           f"{config.episodes} episodes")
    code = textwrap.dedent(f"""
        import os, resource
        import aql
        from aql.runs.experiment import warm_up

        def rss():  # (resident now, peak), KiB
            resident = int(open("/proc/self/statm").read().split()[1]) * os.sysconf("SC_PAGE_SIZE")
            return resident // 1024, resource.getrusage(resource.RUSAGE_SELF).ru_maxrss

        grid = aql.load_map()
        warm_up()
        aql.run("ql", 0, grid=grid)
        points = [rss()]
        for seed in range({n_seeds}):
            aql.run("ql", seed, grid=grid)
        points.append(rss())
        kept = [aql.run("ql", seed, grid=grid) for seed in range({n_seeds})]
        points.append(rss())
        print(*(value for point in points for value in point))
    """)
    values = [int(x) for x in fresh_process([sys.executable, "-c", code])[1].split()]
    (base, base_peak), (dropped, dropped_peak), (held, held_peak) = zip(values[::2], values[1::2])
    print(f"   RSS of a process running ql seeds one after another (/proc/self/statm now; "
          "resource.getrusage peak), MiB:")
    print(f"     after imports, numba's cache load and one run:   {base / 1024:6.1f} now, "
          f"{base_peak / 1024:6.1f} peak")
    print(f"     after {n_seeds} more runs, each record dropped:     {dropped / 1024:6.1f} now, "
          f"{dropped_peak / 1024:6.1f} peak ({(dropped - base) / n_seeds:+.1f} KiB per run)")
    print(f"     after {n_seeds} more runs, every RunRecord kept:    {held / 1024:6.1f} now, "
          f"{held_peak / 1024:6.1f} peak ({(held - dropped) / n_seeds:+.1f} KiB per record kept)")
    program = c_reference.build()
    text = c_reference.input_text("ql", range(n_seeds), config, grid, 2008)
    code = textwrap.dedent(f"""
        import resource, subprocess, sys, tempfile
        with tempfile.TemporaryDirectory() as folder:
            subprocess.run([{str(program)!r}, folder + "/out.bin"], input=sys.stdin.read(),
                           text=True, check=True, capture_output=True)
        print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)
    """)
    result = subprocess.run([sys.executable, "-c", code], input=text, capture_output=True,
                            text=True, check=True)
    print(f"     the C loop, the same {n_seeds} runs, all their records kept: "
          f"{int(result.stdout) / 1024:.1f} MiB peak")


def section_e(grid, per_core_rates: dict, n_baseline: int) -> None:
    from tutorial_baseline import run_tutorial

    print(f"\ne. tutorial-style plain-Python loop (numpy per step, "
          f"benchmarks/tutorial_baseline.py), one core, {n_baseline} seed(s) per algorithm, wall")
    world = build_world(grid)
    for algorithm in ALGORITHMS:
        started = time.perf_counter()
        steps = sum(run_tutorial(world, algorithm == "aql", s)[0] for s in range(n_baseline))
        seconds = time.perf_counter() - started
        rate = steps / seconds
        print(f"   {algorithm:>3}: {rate / 1e3:6.1f} thousand training steps/s; the compiled loop "
              f"runs {per_core_rates[algorithm] / rate:,.0f}x as many")


def blame_cost(repeats: int = 5, calls: int = 200_000) -> None:
    """The cost of one blame (Table II's fail branch: l by (4), pF of l + 1 pairs by (5), QF by (2)),
    timed in a compiled loop calling aql's own blame_trace, beside a training step's."""
    from numba import njit

    from aql.learners.protocol import blame_trace

    @njit
    def many_blames(p_fail, q_fail_table, log_survival, tau_blamed, states, actions, m, st, rec, n):
        for i in range(n):
            blame_trace(p_fail, q_fail_table, log_survival, tau_blamed, states, actions, m,
                        1.0 + (i % 200), st, rec, -1)
        return p_fail[0, 0]

    st = Config().settings(True)
    shape = (400, 4)
    ring = 2 * st.c + 1
    args = (np.zeros(shape), np.zeros(shape), np.zeros(shape), np.ones(shape),
            np.arange(ring, dtype=np.int64), np.zeros(ring, dtype=np.int64), 50, st, np.zeros(1))
    many_blames(*args, 10)
    best = min(timed(lambda: many_blames(*args, calls))[0] for _ in range(repeats))
    per = best / calls
    print(f"\n   one blame (eq. (4), (5) for the l + 1 = {2 * st.c + 1} pairs of a long trace, (2)): "
          f"{per * 1e9:.0f} ns, timed over {calls:,} calls of aql.learners.protocol.blame_trace")
    record("time per blame", "aql", per * 1e9, "ns",
           f"one blame (l by (4), pF of {2 * st.c + 1} pairs by (5), QF by (2)): {per * 1e9:.0f} ns")


def section_f(repeats: int, n_seeds: int = 200) -> None:
    """Sweep throughput: the engine on 1 and 2 local workers and on a 2-worker LocalCluster."""
    from aql.runs.engine import run_sweep
    from aql.runs.spec import make_spec

    spec = make_spec([aql.load_map()], ["ql"], range(n_seeds), batch_seeds=25)
    rates = {}
    contenders = (("1 local worker", 1, None), ("2 local workers", 2, None),
                  ("Dask LocalCluster, 2 workers", 2, "local"))
    if n_seeds > 2000:  # the single worker and repetitions add nothing to the comparison but minutes
        contenders, repeats = contenders[1:], 1
    print(f"\nf. sweep throughput: {n_seeds:,} Q-learning seeds on the reconstruction through the "
          f"sweep engine (a fresh store each time; wall, minimum of {repeats}; tasks of 25 seeds)")
    for label, jobs, scheduler in contenders:
        best = np.inf
        for _ in range(repeats):
            with tempfile.TemporaryDirectory() as folder:
                started = time.perf_counter()
                run_sweep(spec, folder, jobs=jobs, scheduler=scheduler)
                best = min(best, time.perf_counter() - started)
        rates[label] = n_seeds / best
        print(f"   {label:30} {best:7.2f} s  {n_seeds / best:7.1f} runs/s")
        record(f"sweep throughput, {label}", "ql", n_seeds / best, "runs/s",
               f"sweep engine, {label}: {n_seeds / best:.0f} Q-learning runs/s ({n_seeds:,} runs in "
               f"{best:.1f} s)")
    ratio = rates["Dask LocalCluster, 2 workers"] / rates["2 local workers"]
    if n_seeds >= DASK_TARGET_RUNS:
        note = f"target >= {TARGET_DASK} at {DASK_TARGET_RUNS:,} runs: " + (
            "ok" if ratio >= TARGET_DASK else "under")
    else:
        note = (f"the target, >= {TARGET_DASK}, is at {DASK_TARGET_RUNS:,} runs, where the cluster's "
                f"start weighs less: --sweep-runs {DASK_TARGET_RUNS} (about 4 minutes more)")
    print(f"   Dask / 2 local workers: {ratio:.2f} ({note})")
    record(f"sweep throughput, Dask LocalCluster against 2 local workers, {n_seeds} runs", "ql", ratio,
           "ratio", f"a 2-worker Dask LocalCluster: {ratio:.2f}x the throughput of 2 local workers "
           f"at {n_seeds:,} runs" + (f" (target >= {TARGET_DASK})" if n_seeds >= DASK_TARGET_RUNS else ""))


def section_g(counts=(200, 1000, 5000)) -> None:
    """Peak resident memory of ``aql run`` as the seeds grow: results stream to disk."""
    print("\ng. peak memory of python -m aql run --algorithm aql (maximum resident set of the "
          "command and its workers, from getrusage)")
    for n in counts:
        with tempfile.TemporaryDirectory() as folder:
            code = ("import resource, subprocess, sys; subprocess.run([sys.executable, '-m', 'aql', "
                    f"'run', '--algorithm', 'aql', '--seeds', '0-{n - 1}', '--out', '{folder}/x.csv', "
                    "'--quiet'], check=True); "
                    "print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)")
            out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                                 check=True).stdout
            peak = int(out.strip().splitlines()[-1]) / 1024
        print(f"   {n:6d} seeds: {peak:7.1f} MiB at the peak (the largest process)")
        record(f"aql run peak memory, {n} seeds", "aql", peak, "MiB",
               f"`aql run` with {n:,} accelerated seeds: {peak:.0f} MiB at the peak")


def section_h(grid, repeats: int, seed_counts=(2, 4, 8, 16, 32)) -> None:
    """Where a sweep stops staying in the main process: both ways, around the engine's threshold."""
    from aql.runs import engine
    from aql.runs.spec import make_spec

    threshold = engine.IN_PROCESS_BELOW
    print(f"\nh. small sweeps: in the main process against 2 local workers (the engine runs in "
          f"process below {threshold:,} episode-states); Q-learning, 500 episodes on the "
          f"{grid.n_states}-state reconstruction, one seed per task, wall, minimum of {repeats}, "
          "interleaved")
    crossover = None
    for n_seeds in seed_counts:
        spec = make_spec([grid], ["ql"], range(n_seeds), batch_seeds=1)
        work = engine.work_of(engine.plan(spec)[2].items())
        best = {"in process": np.inf, "2 workers": np.inf}
        for _ in range(repeats):
            for label in best:
                saved = engine.IN_PROCESS_BELOW
                engine.IN_PROCESS_BELOW = 0  # the threshold off: jobs alone decides
                try:
                    with tempfile.TemporaryDirectory() as folder:
                        started = time.perf_counter()
                        engine.run_sweep(spec, folder, jobs=1 if label == "in process" else 2)
                        best[label] = min(best[label], time.perf_counter() - started)
                finally:
                    engine.IN_PROCESS_BELOW = saved
        chosen = "in process" if work < threshold else "2 workers"
        if crossover is None and best["2 workers"] < best["in process"]:
            crossover = work
        print(f"   {n_seeds:3} seeds ({work / 1e6:5.1f} M episode-states): in process "
              f"{best['in process'] * 1e3:6.0f} ms, 2 workers {best['2 workers'] * 1e3:6.0f} ms; "
              f"the engine chooses {chosen}")
    found = (f"2 workers first win at {crossover / 1e6:.1f} M episode-states" if crossover
             else "2 workers won at none of these sizes (a loaded machine?)")
    print(f"   {found}; the engine's threshold: {threshold / 1e6:.1f} M")
    record("small sweeps, where 2 workers start to win", "ql", crossover or np.nan,
           "episode-states", f"{found} (aql.runs.engine.IN_PROCESS_BELOW: {threshold / 1e6:.1f} M)")


def write_figures() -> None:
    import pandas as pd

    path = ROOT / "data" / "benchmark.csv"
    pd.DataFrame(FIGURES).to_csv(path, index=False, lineterminator="\n")
    print(f"\nthe key figures: {path.relative_to(ROOT)}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer seeds and repetitions")
    parser.add_argument("--tutorial", action="store_true",
                        help="also time the tutorial-style baseline (slow)")
    parser.add_argument("--sweep-runs", type=int,
                        default=int(os.environ.get("AQL_BENCH_SWEEP_RUNS", 200)),
                        help="runs of section f's sweeps (default 200, or $AQL_BENCH_SWEEP_RUNS); "
                             f"the Dask target is at {DASK_TARGET_RUNS:,}, about 4 minutes more")
    args = parser.parse_args()
    quick = args.quick
    grid = aql.load_map()
    c_reference.build()
    machine()
    section_startup(2 if quick else 5)
    section_a(grid, list(range(4 if quick else 8)), 4 if quick else 10)
    blame_cost()
    section_b(grid, 1 if quick else 2, (200,) if quick else (200, 2000))
    section_c(grid, (100, 500, 2000) if quick else (100, 250, 500, 1000, 2000),
              (20, 50, 100), list(range(2 if quick else 4)), 2 if quick else 6)
    section_d(grid, 50 if quick else 200)
    section_f(1 if quick else 3, args.sweep_runs)
    section_g((200, 1000) if quick else (200, 1000, 5000))
    section_h(grid, 1 if quick else 3)
    if args.tutorial:
        rates = {}
        for algorithm in ALGORITHMS:
            contest = Contest(algorithm, grid, Config(), range(4), with_run=False).measure(3)
            rates[algorithm] = contest.steps / contest.per_run("call")
        section_e(grid, rates, 1 if quick else 2)
    load = os.getloadavg() if hasattr(os, "getloadavg") else (np.nan,) * 3
    print(f"\nload average at the end: {', '.join(f'{x:.2f}' for x in load)}")
    record("load average, end of the benchmark", "", load[0], "processes",
           f"load average {START_LOAD[0]:.2f} at the start, {load[0]:.2f} at the end (1-minute; "
           "others running on the cores inflate every wall-clock figure)")
    write_figures()


if __name__ == "__main__":
    main()
