"""How fast is the protocol? Prints the figures the README quotes.

    .venv/bin/python benchmarks/speed.py            # about a minute on 2 cores
    .venv/bin/python benchmarks/speed.py --quick    # fewer seeds everywhere

1. Training steps per second on one core, each algorithm: the compiled loop
   running the whole protocol (training and greedy runs) seed after seed in
   one process, compile time excluded.
2. The full protocol for 1,000 seeds x 2 algorithms, wall clock of a fresh
   process (interpreter start, imports and numba's cache load included),
   using every core; and the same through the command line, CSV included.
3. The same protocol as a tutorial-style plain-Python loop (numpy per step,
   benchmarks/tutorial_baseline.py) on one core, extrapolated to 1,000 seeds
   x 2 algorithms: the baseline of the speed-up.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import aql  # noqa: E402
from aql.world.transitions import build_world  # noqa: E402
from tutorial_baseline import run_tutorial  # noqa: E402


def steps_per_second(algorithm: str, n_seeds: int, grid) -> tuple[float, int]:
    aql.run(algorithm, 10_000, grid=grid)  # compile or load from cache
    started = time.perf_counter()
    steps = sum(int(aql.run(algorithm, s, grid=grid).train_steps.sum()) for s in range(n_seeds))
    return steps / (time.perf_counter() - started), steps // n_seeds


def fresh_process_seconds(code: list[str]) -> float:
    started = time.perf_counter()
    subprocess.run(code, check=True, cwd=HERE.parent)
    return time.perf_counter() - started


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer seeds everywhere")
    args = parser.parse_args()
    n_single = 30 if args.quick else 200
    n_protocol = 200 if args.quick else 1000
    n_baseline = 1 if args.quick else 2
    grid = aql.load_map()
    cores = os.cpu_count()
    print(f"machine: {cores} cores; numpy {aql.runs.experiment.np.__version__}; "
          f"python {sys.version.split()[0]}")

    print(f"\n1. compiled loop, one core, {n_single} seeds each (whole protocol, compile excluded)")
    rates = {}
    for algorithm in aql.ALGORITHMS:
        rate, per_run = steps_per_second(algorithm, n_single, grid)
        rates[algorithm] = rate
        print(f"   {algorithm:>3}: {rate / 1e6:6.1f} million training steps/s "
              f"({per_run:,} training steps per run)")

    print(f"\n2. full protocol, {n_protocol} seeds x 2 algorithms, fresh process, {cores} workers")
    in_memory = fresh_process_seconds([
        sys.executable, "-c",
        f"import aql; aql.run_seeds(['ql', 'aql'], range({n_protocol}), workers={cores})",
    ])
    print(f"   results in memory:        {in_memory:6.2f} s wall")
    with tempfile.TemporaryDirectory() as folder:
        through_cli = fresh_process_seconds([
            sys.executable, "-m", "aql", "run", "--algorithm", "ql", "--algorithm", "aql",
            "--seeds", f"0-{n_protocol - 1}", "--out", f"{folder}/bench.csv", "--quiet",
        ])
    print(f"   python -m aql run ... CSV: {through_cli:6.2f} s wall")

    print(f"\n3. tutorial-style plain-Python loop (numpy per step), one core, "
          f"{n_baseline} seed(s) per algorithm")
    world = build_world(grid)
    baseline_total = 0.0
    for algorithm in aql.ALGORITHMS:
        started = time.perf_counter()
        steps = sum(run_tutorial(world, algorithm == "aql", s)[0] for s in range(n_baseline))
        seconds = time.perf_counter() - started
        rate = steps / seconds
        baseline_total += seconds / n_baseline * n_protocol
        print(f"   {algorithm:>3}: {rate / 1e3:6.1f} thousand training steps/s "
              f"({rates[algorithm] / rate:,.0f}x slower than the compiled loop)")
    print(f"   {n_protocol} seeds x 2 algorithms would take about {baseline_total / 60:,.0f} min "
          f"on one core, {baseline_total / cores / 60:,.0f} min on {cores}: "
          f"{baseline_total / cores / in_memory:,.0f}x the compiled protocol")


if __name__ == "__main__":
    main()
