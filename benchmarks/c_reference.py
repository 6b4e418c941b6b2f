"""Build and run the plain C loop of the protocol (benchmarks/c_reference/protocol.c).

    .venv/bin/python benchmarks/c_reference.py --algorithm aql --seeds 0-49

The C loop is the stand-in for the speed limit of aql's compiled loop and an
independent implementation of it: each run is seeded with the exact PCG64
state of aql's training generator for that seed
(``aql.learners.record.generators(seed, root_seed)[0]``), so its records are
aql's, bit for bit (tests/test_c_reference.py). It implements METHOD.md's
default readings only; :func:`check_config` refuses any other.

It is compiled with ``cc -O2`` into build/c_reference/ (git ignores build/),
again whenever protocol.c is newer than the program.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from aql.config import DEFAULT_ROOT_SEED, Config
from aql.learners.record import generators
from aql.world.grid import GridMap, load_map

HERE = Path(__file__).resolve().parent
SOURCE = HERE / "c_reference" / "protocol.c"
BUILD = HERE.parent / "build" / "c_reference"
PROGRAM = BUILD / "protocol"
# -DPCG_EMULATED_128BIT: the PCG64 arithmetic on 64-bit halves, as a compiler without
# 128-bit integers would build it (a test checks it gives the same records)
EMULATED_PROGRAM = BUILD / "protocol-emulated-128bit"
COMPILE = ["-O2", "-std=c99", "-Wall", "-Wextra"]  # after the compiler; then -o, source, -lm

# The Config fields the C loop reads; every other field must keep its default.
C_FIELDS = ("episodes", "alpha", "gamma", "tau_max", "tau_min", "first_k", "c", "p_min",
            "p_max", "q_init", "max_steps", "greedy_cap")


class CompilerMissing(RuntimeError):
    """No C compiler on the PATH."""


@dataclass
class CRecord:
    """One run of the C loop: per-episode training and greedy steps, the final QN and pF."""

    seed: int
    train_steps: np.ndarray
    greedy_steps: np.ndarray
    q_normal: np.ndarray  # [state, action]
    p_fail: np.ndarray  # [state, action]


@dataclass
class CResult:
    records: list[CRecord]
    seconds: float  # wall time of the runs inside the C program (input and output excluded)
    cpu_seconds: float  # their CPU time
    run_seconds: np.ndarray  # wall time of each run inside the C program
    run_cpu_seconds: np.ndarray  # CPU time of each run
    wall: float  # wall time of the whole process, start and input/output included
    training_steps: int


def compiler() -> str:
    """The C compiler: $CC, else cc, else gcc; :class:`CompilerMissing` if there is none."""
    for name in (os.environ.get("CC"), "cc", "gcc"):
        if name and shutil.which(name):
            return name
    raise CompilerMissing("no C compiler found (tried $CC, cc, gcc): install gcc to build "
                          f"{SOURCE.relative_to(HERE.parent)}")


def build(force: bool = False, emulated_128bit: bool = False) -> Path:
    """Compile protocol.c with ``cc -O2`` unless the program is up to date; return its path."""
    program = EMULATED_PROGRAM if emulated_128bit else PROGRAM
    if not force and program.exists() and program.stat().st_mtime >= SOURCE.stat().st_mtime:
        return program
    BUILD.mkdir(parents=True, exist_ok=True)
    cc = compiler()
    flags = [*COMPILE, "-DPCG_EMULATED_128BIT"] if emulated_128bit else COMPILE
    with tempfile.NamedTemporaryFile(dir=BUILD, prefix="protocol.", delete=False) as handle:
        temporary = Path(handle.name)
    try:
        result = subprocess.run([cc, *flags, "-o", str(temporary), str(SOURCE), "-lm"],
                                capture_output=True, text=True)
        if result.returncode != 0:
            raise RuntimeError(f"{cc} failed on {SOURCE}:\n{result.stderr}")
        os.replace(temporary, program)  # atomic: another process may be building too
    finally:
        temporary.unlink(missing_ok=True)
    return program


def check_config(config: Config) -> None:
    """Raise ``ValueError`` naming each option the C loop does not implement (only defaults)."""
    defaults = Config()
    other = [name for name in Config.names()
             if name not in C_FIELDS and getattr(config, name) != getattr(defaults, name)]
    if other:
        raise ValueError("the C loop implements METHOD.md's default readings only; "
                         f"not: {', '.join(f'{n}={getattr(config, n)!r}' for n in other)}")


def training_state(seed: int, root_seed: int) -> tuple[int, int]:
    """(state, increment) of the PCG64 training generator of run ``seed``, as aql seeds it."""
    rng = generators(seed, root_seed)[0]
    state = rng.bit_generator.state
    if state["bit_generator"] != "PCG64" or state["has_uint32"]:
        raise ValueError(f"expected a fresh PCG64 generator, got {state}")
    return state["state"]["state"], state["state"]["inc"]


def input_text(algorithm: str, seeds, config: Config, grid: GridMap, root_seed: int) -> str:
    """The C program's input (format in protocol.c's header)."""
    lines = [f"accelerated {int(algorithm == 'aql')}"]
    for name in C_FIELDS:
        value = getattr(config, name)
        lines.append(f"{name} {value.hex() if isinstance(value, float) else value}")
    rows = grid.to_text().splitlines()
    lines.append(f"map {grid.height} {grid.width}")
    lines += rows
    lines.append(f"runs {len(seeds)}")
    for seed in seeds:
        state, increment = training_state(seed, root_seed)
        lines.append(f"{seed} {state:032x} {increment:032x}")
    return "\n".join(lines) + "\n"


def run_c(algorithm: str, seeds, config: Config | None = None, grid: GridMap | None = None,
          root_seed: int = DEFAULT_ROOT_SEED, program: Path | None = None) -> CResult:
    """Run the C loop for ``seeds`` (one process, one core); return the records and times.

    ``program``: a build of protocol.c (default: :func:`build`'s).
    """
    if algorithm not in ("ql", "aql"):
        raise ValueError(f"algorithm must be ql or aql, got {algorithm!r}")
    config = config if config is not None else Config()
    grid = grid if grid is not None else load_map()
    check_config(config)
    seeds = [int(s) for s in seeds]
    program = program if program is not None else build()
    text = input_text(algorithm, seeds, config, grid, root_seed)
    with tempfile.TemporaryDirectory(dir=BUILD) as folder:
        output = Path(folder) / "records.bin"
        started = time.perf_counter()
        result = subprocess.run([str(program), str(output)], input=text, capture_output=True,
                                text=True)
        wall = time.perf_counter() - started
        if result.returncode != 0:
            raise RuntimeError(f"{program} failed: {result.stderr.strip()}")
        data = output.read_bytes()
    lines = {line.split()[0]: line.split()[1:] for line in result.stdout.splitlines()}
    totals = dict(zip(lines["seconds"][1::2], lines["seconds"][2::2]))
    seconds, cpu_seconds = float(lines["seconds"][0]), float(totals["cpu_seconds"])
    steps = int(totals["training_steps"])
    run_seconds = np.array(lines["run_seconds"], dtype=float)
    run_cpu_seconds = np.array(lines["run_cpu_seconds"], dtype=float)
    episodes, n_pairs = config.episodes, grid.n_states * 4
    run_size = 16 * episodes + 16 * n_pairs
    if len(data) != run_size * len(seeds):
        raise RuntimeError(f"{program} wrote {len(data)} bytes, expected {run_size * len(seeds)}")
    records = []
    for j, seed in enumerate(seeds):
        at = j * run_size
        steps_pair = np.frombuffer(data, np.int64, 2 * episodes, at)
        tables = np.frombuffer(data, np.float64, 2 * n_pairs, at + 16 * episodes)
        records.append(CRecord(seed, steps_pair[:episodes].copy(), steps_pair[episodes:].copy(),
                               tables[:n_pairs].reshape(-1, 4).copy(),
                               tables[n_pairs:].reshape(-1, 4).copy()))
    return CResult(records, seconds, cpu_seconds, run_seconds, run_cpu_seconds, wall, steps)


def main() -> None:
    sys.path.insert(0, str(HERE.parent))
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--algorithm", choices=("ql", "aql"), default="ql")
    parser.add_argument("--seeds", default="0-49", help="A-B, inclusive")
    parser.add_argument("--episodes", type=int, default=500)
    args = parser.parse_args()
    first, last = (int(x) for x in args.seeds.split("-"))
    result = run_c(args.algorithm, range(first, last + 1), Config(episodes=args.episodes))
    n = len(result.records)
    print(f"{args.algorithm}: {n} runs in {result.cpu_seconds:.3f} s of CPU inside the C program "
          f"({n / result.cpu_seconds:.1f} runs/s on one core, "
          f"{result.training_steps / result.cpu_seconds / 1e6:.1f} million training steps/s); "
          f"wall {result.seconds:.3f} s inside, {result.wall:.3f} s for the whole process")


if __name__ == "__main__":
    main()
