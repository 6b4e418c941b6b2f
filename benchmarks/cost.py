"""What does the fail-value bookkeeping cost a training step? Section IV-B's cost claim, measured.

    .venv/bin/python benchmarks/cost.py            # about eight minutes on 2 busy cores
    .venv/bin/python benchmarks/cost.py --quick    # fewer seeds and repetitions (a smoke test)

The paper: "Since QF does not update in every step, the computational cost of
proposed algorithm is almost the same as the conventional approach except when
the agent reaches fail states." So the claim is about one training step with
and without the accelerated algorithm's extra work, a blame at a failure set
apart. Dividing a whole run's time by its training steps (data/benchmark.csv)
does not measure that: the two algorithms take different trajectories (about
225,000 and 51,000 training steps on the reconstruction), and the 500 greedy
runs weigh differently in each.

The design: the same trajectories through both steps.

1. Record trajectories. aql's own compiled loop (run_protocol, every step
   recorded) runs each seed of each algorithm; what is kept is the action of
   every training step and the steps of every episode. In the default world
   (deterministic, a fail state ends the episode) that is the whole trajectory.
2. Replay them through two compiled steps built from aql's own compiled pieces
   (aql.learners.protocol and aql.learners.equations, inlined as in the loop):
   - ``plain``: Table I. Boltzmann (3) over QN, an action drawn with the
     training generator, eq. (1) on every move.
   - ``bookkeeping``: Table II. The same, plus everything the fail value adds:
     QT = QN + QF entering (3), the ring of the last 2c + 1 pairs written every
     step, at a failure the blame (l by (4), pF by (5), QF by (2):
     aql.learners.protocol.blame_trace) instead of eq. (1), and QF re-scaled to
     the new tau after each episode while tau falls (eq. (2), METHOD.md #5).
   - ``bookkeeping, each blame 11 times``: the same tables at every step (a
     blame again of the same trace writes the same pF and QF), ten blames' work
     more at each failure: the difference to ``bookkeeping``, over ten times the
     failures, is what a blame costs where it happens, in the run's caches and
     branches (ten more, so that blames, 1% of the steps, stand out of the
     timing noise).
   - ``bookkeeping without blame``: no blame at all, so QF stays 0: the fixed
     work alone (QT = QN + QF, the ring, QF re-scaled), with QN's values only in
     (3). Beside ``bookkeeping`` it shows what QF's values themselves cost the
     choice: Boltzmann (3) skips exp() for an action whose value equals the
     largest (aql.learners.equations.boltzmann), so a state whose values are all
     equal is cheap, and a blamed pair makes its state's values differ.
   Both draw the action as the loop does (the same generator, the same random
   number per step) and then take the recorded one, so every contender walks
   the same states. On its own algorithm's trajectories a replay takes the very
   actions the run took and ends with its tables, bit for bit
   (tests/test_cost_benchmark.py): the step replayed is the loop's step. What
   the loop does besides the algorithm (visit counts, the facts it records per
   episode) is in neither.
3. Time apart: the greedy run after each episode (on the algorithm's own
   trajectories, where the replay's tables are the run's; done ten times after
   each episode, a deterministic run giving the same path each time, and the
   difference to the step alone divided by ten times the greedy actions), and
   one blame of a full trace (2c + 1 pairs) in a loop of calls.

Scaling: c in 1, 3, 10, 30 (the accelerated agent's own trajectories at that
c: its failures, traces and blames are those of that c) and the grid (speed.py's
open 50x50 and 100x100 maps).

Timing: CPU time of the thread (time.thread_time), each contender repeated,
the contenders interleaved (rotating which goes first), the median of the
repetitions kept (its minimum beside it). The machine's cores may be shared:
the load average at the start and end goes to the sidecar, data/cost.json.

Output: data/cost.csv, one row per (map, trajectories, c, contender) with the
median CPU seconds over all its seeds and the counts they divide by; the figures
(ns per step, ratios, ns per blame) are computed from it by aql.analysis.step_cost,
which the claims ledger reads too. Machine-dependent: regenerated only by
``make benchmark``, never by ``make reproduce``.
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np
from numba import njit

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))

import aql  # noqa: E402
from aql.config import Config  # noqa: E402
from aql.learners.equations import (  # noqa: E402
    boltzmann,
    q_learning_target,
    q_learning_update,
    temperature,
    trace_length,
)
from aql.learners.protocol import (  # noqa: E402
    GRID_ACTIONS,
    blame_trace,
    greedy_run,
    max_next_value,
    run_protocol,
    sample_action,
    total_values,
)
from aql.learners.record import generators  # noqa: E402
from aql.world.transitions import INTO_FAIL, INTO_GOAL, build_world  # noqa: E402

# the contenders, as written to data/cost.csv (aql.analysis.step_cost reads the same names)
from aql.analysis.step_cost import (  # noqa: E402
    BLAME_FULL,
    BOOKKEEPING,
    BLAME_REPEATS,
    BOOKKEEPING_GREEDY,
    GREEDY_REPEATS,
    NO_BLAME,
    REPEATED_BLAME,
    PLAIN,
    PLAIN_GREEDY,
    COLUMNS,
    blame_costs,
    greedy_costs,
    step_costs,
)

C_VALUES = (1, 3, 10, 30)
# (blames per failure, greedy runs per episode) of each contender
WORK = {PLAIN: (0, 0), PLAIN_GREEDY: (0, GREEDY_REPEATS), BOOKKEEPING: (1, 0),
        BOOKKEEPING_GREEDY: (1, GREEDY_REPEATS), NO_BLAME: (0, 0), REPEATED_BLAME: (BLAME_REPEATS, 0)}
OUT = ROOT / "data" / "cost.csv"


# --- the compiled steps -------------------------------------------------------------------------

@njit(cache=True, error_model="numpy")
def replay_plain(world, st, actions, episode_steps, rng, greedy, tie_rng, move_rng, grid_actions):
    """Table I's training step on a recorded trajectory (``actions``, ``episode_steps``).

    Returns (steps whose drawn action is the recorded one, greedy actions, QN).
    ``greedy``: the greedy run after each episode too, that many times (over QN: QF is a table
    of zeros, as in Q-learning's runs of aql's loop); the actions of the first are counted.
    """
    n_states, n_actions = world.valid.shape[0], len(grid_actions)
    q_normal = np.full((n_states, n_actions), st.q_init)
    values = np.empty(n_actions)
    probabilities = np.empty(n_actions)
    zeros = np.zeros((n_states, n_actions))
    stamp = np.full(n_states, -1, dtype=np.int64)
    path = np.empty(st.greedy_cap + 1, dtype=np.int64)
    j = 0
    agree = 0
    greedy_actions = 0
    for episode in range(1, episode_steps.shape[0] + 1):
        tau = temperature(episode - 1 + st.first_k, st.tau_max, st.tau_min)  # eq. (6)
        s = world.start
        for _ in range(episode_steps[episode - 1]):
            for b in grid_actions:
                values[b] = q_normal[s, b]
            boltzmann(values, world.valid, s, tau, probabilities)  # eq. (3) over QN
            chosen = sample_action(probabilities, world.valid, s, rng.random())
            a = actions[j]
            j += 1
            if chosen == a:
                agree += 1
            s_next = world.next_state[s, a, 0]
            kind = world.kind[s, a, 0]
            terminal = kind == INTO_GOAL or (kind == INTO_FAIL and st.fail_ends_episode)
            q_next = 0.0 if terminal else max_next_value(
                q_normal, world.valid, s_next, st.bootstrap_valid_only)
            q_normal[s, a] = q_learning_update(  # eq. (1)
                q_normal[s, a], q_learning_target(world.reward[s, a, 0], q_next, st.gamma), st.alpha)
            s = s_next
        for rollout in range(greedy):
            _, g_steps, _, _ = greedy_run(world, q_normal, zeros, st, tie_rng, move_rng, stamp,
                                          (episode - 1) * greedy + rollout + 1, values, path)
            if rollout == 0:
                greedy_actions += g_steps
    return agree, greedy_actions, q_normal


@njit(cache=True, error_model="numpy")
def replay_bookkeeping(world, st, actions, episode_steps, rng, blames, greedy, tie_rng, move_rng,
                       grid_actions):
    """Table II's training step on a recorded trajectory: :func:`replay_plain` plus the fail value.

    QT = QN + QF in (3), the ring of the last 2c + 1 pairs, QF re-scaled at each new tau (2),
    and at a failure the blame instead of eq. (1) (METHOD.md #4's default; eq. (1) too under its
    alternative), done ``blames`` times: 1 is Table II; 0 leaves QF at 0 for good; more repeats
    each blame, which leaves the same tables (a blame sets pF from i, m and l alone, under
    METHOD.md #6's 'replace' and 'max') and so adds only the blames' cost where they happen.
    ``greedy`` as in :func:`replay_plain`. Returns (agreeing steps, failures, pairs blamed once,
    greedy actions, QN, pF, QF).
    """
    n_states, n_actions = world.valid.shape[0], len(grid_actions)
    q_normal = np.full((n_states, n_actions), st.q_init)
    p_fail = np.zeros((n_states, n_actions))
    q_fail_table = np.zeros((n_states, n_actions))
    log_survival = np.zeros((n_states, n_actions))
    tau_blamed = np.ones((n_states, n_actions))
    ring = 2 * st.c + 1
    trace_states = np.zeros(ring, dtype=np.int64)
    trace_actions = np.zeros(ring, dtype=np.int64)
    q_total = np.empty(n_actions)
    probabilities = np.empty(n_actions)
    unrecorded = np.zeros(1)
    stamp = np.full(n_states, -1, dtype=np.int64)
    path = np.empty(st.greedy_cap + 1, dtype=np.int64)
    j = 0
    agree = 0
    failures = 0
    pairs = 0
    greedy_actions = 0
    tau = temperature(st.first_k, st.tau_max, st.tau_min)
    for episode in range(1, episode_steps.shape[0] + 1):
        tau_before = tau
        tau = temperature(episode - 1 + st.first_k, st.tau_max, st.tau_min)  # eq. (6)
        if tau != tau_before and not st.q_fail_frozen:  # eq. (2) at the new tau, as the loop
            np.multiply(log_survival.reshape(log_survival.size), tau,
                        q_fail_table.reshape(q_fail_table.size))
        s = world.start
        m = 0
        position = -1
        for _ in range(episode_steps[episode - 1]):
            total_values(q_normal, q_fail_table, s, q_total)  # QT = QN + QF
            boltzmann(q_total, world.valid, s, tau, probabilities)  # eq. (3) over QT
            chosen = sample_action(probabilities, world.valid, s, rng.random())
            a = actions[j]
            j += 1
            if chosen == a:
                agree += 1
            s_next = world.next_state[s, a, 0]
            kind = world.kind[s, a, 0]
            m += 1
            position = position + 1 if position + 1 < ring else 0  # the trace of the last pairs
            trace_states[position] = s
            trace_actions[position] = a
            fail = kind == INTO_FAIL
            if fail:
                failures += 1
                pairs += trace_length(m, st.c) + (0 if st.blame_l_pairs else 1)
                for _ in range(blames):  # l by (4), pF by (5), QF by (2)
                    blame_trace(p_fail, q_fail_table, log_survival, tau_blamed, trace_states,
                                trace_actions, m, tau, st, unrecorded, -1)
            if not fail or st.q_normal_on_fail:
                terminal = kind == INTO_GOAL or (fail and st.fail_ends_episode)
                q_next = 0.0 if terminal else max_next_value(
                    q_normal, world.valid, s_next, st.bootstrap_valid_only)
                q_normal[s, a] = q_learning_update(  # eq. (1)
                    q_normal[s, a], q_learning_target(world.reward[s, a, 0], q_next, st.gamma),
                    st.alpha)
            s = s_next
        for rollout in range(greedy):
            _, g_steps, _, _ = greedy_run(world, q_normal, q_fail_table, st, tie_rng, move_rng,
                                          stamp, (episode - 1) * greedy + rollout + 1, q_total, path)
            if rollout == 0:
                greedy_actions += g_steps
    return agree, failures, pairs, greedy_actions, q_normal, p_fail, q_fail_table


@njit(cache=True, error_model="numpy")
def many_blames(p_fail, q_fail_table, log_survival, tau_blamed, states, actions, m, st, calls):
    """``calls`` blames of a trace of ``m`` pairs (aql's blame_trace; tau varies so none is hoisted)."""
    unrecorded = np.zeros(1)
    for i in range(calls):
        blame_trace(p_fail, q_fail_table, log_survival, tau_blamed, states, actions, m,
                    1.0 + (i % 200), st, unrecorded, -1)
    return p_fail[0, 0]


# --- trajectories -------------------------------------------------------------------------------

def check_replayable(config: Config, world) -> None:
    """The replay follows a recorded trajectory from its actions alone: only in such a world."""
    if world.stochastic or not config.fail_ends_episode or config.p_fail_decay != 1.0 \
            or config.max_steps_is_failure or config.greedy_rollouts != 1 \
            or config.reblame == "noisy_or":
        raise ValueError("the replay needs a deterministic world where a fail state ends the "
                         "episode, pF never fading, no step limit counted as a failure, a re-blame "
                         "that a second blame leaves as it is and one greedy run per episode (the "
                         "default readings)")


def record_trajectory(algorithm: str, seed: int, config: Config, world):
    """(actions of every training step, training steps of every episode) of one run of aql's loop."""
    check_replayable(config, world)
    settings = config.settings(accelerated=algorithm == "aql")
    none = (np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64))
    go = np.zeros(1, dtype=np.int8)  # the loop's stop flag, never set here
    steps = run_protocol(world, settings, *generators(seed), *none, 0, -1, 0, go)[0]
    out = run_protocol(world, settings, *generators(seed), *none, 1, config.episodes,
                       int(steps.sum()), go)
    assert np.array_equal(out[0], steps) and not out[-1], "recording changed the run"
    return out[25].astype(np.int64), steps.astype(np.int64)  # rec_action, train_steps


class Replays:
    """The trajectories of some seeds of one algorithm, and the contenders that replay them."""

    def __init__(self, algorithm: str, grid, config: Config, seeds):
        self.algorithm, self.config, self.seeds = algorithm, config, list(seeds)
        self.world = build_world(grid)
        self.st = config.settings(accelerated=True)  # the flags the steps read; both use them
        self.trajectories = [record_trajectory(algorithm, s, config, self.world) for s in self.seeds]
        self.training_steps = int(sum(int(steps.sum()) for _, steps in self.trajectories))
        self.counts: dict[str, dict] = {}

    def run(self, contender: str) -> dict:
        """Replay every seed through ``contender`` once; its counts (the same every time)."""
        failures = pairs = greedy_actions = agree = 0
        for seed, (actions, steps) in zip(self.seeds, self.trajectories):
            rng, tie_rng, move_rng = generators(seed)
            blames, greedy = WORK[contender]
            if contender in (PLAIN, PLAIN_GREEDY):
                a, g, _ = replay_plain(self.world, self.st, actions, steps, rng, greedy, tie_rng,
                                       move_rng, GRID_ACTIONS)
            else:
                a, f, p, g, _, _, _ = replay_bookkeeping(
                    self.world, self.st, actions, steps, rng, blames, greedy, tie_rng, move_rng,
                    GRID_ACTIONS)
                failures, pairs = failures + f, pairs + p
            agree, greedy_actions = agree + a, greedy_actions + g
        return {"failures": failures, "blamed_pairs": pairs, "greedy_actions": greedy_actions,
                "agreeing_steps": agree}

    def contenders(self) -> tuple[str, ...]:
        own_greedy = PLAIN_GREEDY if self.algorithm == "ql" else BOOKKEEPING_GREEDY
        return (PLAIN, BOOKKEEPING, NO_BLAME, REPEATED_BLAME, own_greedy)


def interleaved(calls: dict, repeats: int) -> dict[str, tuple[list[float], list[float]]]:
    """name -> (CPU seconds, wall seconds) of each of ``repeats`` calls, the names interleaved."""
    names = list(calls)
    times = {name: ([], []) for name in names}
    for repeat in range(repeats):
        shift = repeat % len(names)
        for name in names[shift:] + names[:shift]:
            cpu, wall = time.thread_time(), time.perf_counter()
            calls[name]()
            times[name][0].append(time.thread_time() - cpu)
            times[name][1].append(time.perf_counter() - wall)
    return times


def measure_replays(label: str, n_states: int, replays: Replays, c: int, repeats: int) -> list[dict]:
    """The rows of data/cost.csv for one set of trajectories."""
    names = replays.contenders()
    counts = {name: replays.run(name) for name in names}  # compiles (or loads) and warms up
    times = interleaved({name: (lambda name=name: replays.run(name)) for name in names}, repeats)
    rows = []
    for name in names:
        cpu, wall = times[name]
        rows.append({"map": label, "states": n_states, "trajectories": replays.algorithm, "c": c,
                     "seeds": len(replays.seeds), "contender": name, "repeats": repeats,
                     "training_steps": replays.training_steps, "calls": 0,
                     "blames_per_failure": WORK[name][0], "greedy_per_episode": WORK[name][1],
                     **{k: counts[name][k] for k in ("failures", "blamed_pairs", "greedy_actions",
                                                     "agreeing_steps")},
                     "cpu_seconds": float(np.median(cpu)), "cpu_seconds_min": float(np.min(cpu)),
                     "wall_seconds": float(np.median(wall))})
    return rows


def measure_blame(c: int, repeats: int, calls: int) -> dict:
    """One blame of a full trace (m > 2c, so l = 2c and 2c + 1 pairs) at this c, timed alone."""
    st = Config(c=c).settings(True)
    ring = 2 * st.c + 1
    shape = (400, 4)
    args = (np.zeros(shape), np.zeros(shape), np.zeros(shape), np.ones(shape),
            np.arange(ring, dtype=np.int64), np.zeros(ring, dtype=np.int64), 2 * st.c + 10, st)
    many_blames(*args, 10)
    times = interleaved({"blame": lambda: many_blames(*args, calls)}, repeats)["blame"]
    pairs = trace_length.py_func(2 * st.c + 10, st.c) + 1
    return {"map": "", "states": shape[0], "trajectories": "", "c": c, "seeds": 0,
            "contender": BLAME_FULL, "repeats": repeats, "training_steps": 0, "calls": calls,
            "blames_per_failure": 1, "greedy_per_episode": 0,
            "failures": calls, "blamed_pairs": calls * pairs, "greedy_actions": 0,
            "agreeing_steps": 0, "cpu_seconds": float(np.median(times[0])),
            "cpu_seconds_min": float(np.min(times[0])), "wall_seconds": float(np.median(times[1]))}


# --- the report ----------------------------------------------------------------------------------

def report(table) -> None:
    steps = step_costs(table)
    print("\nns per training step on the same trajectories (median of the repetitions, CPU):")
    print(f"   {'map':>19} {'traj.':>5} {'c':>3} {'steps/run':>10} {'plain':>7} {'bookk.':>7} "
          f"{'ratio':>6} {'outside':>7} {'ratio':>6} {'fixed':>6} {'ratio':>6} {'blame ns':>8} "
          f"{'pairs':>5} {'fails/step':>10}")
    for r in steps.itertuples():
        print(f"   {r.map:>19} {r.trajectories:>5} {r.c:3d} {r.steps_per_run:10,.0f} "
              f"{r.plain_ns:7.1f} {r.bookkeeping_ns:7.1f} {r.ratio:6.2f} {r.outside_failures_ns:7.1f} "
              f"{r.ratio_outside_failures:6.2f} {r.fixed_ns:6.1f} {r.ratio_fixed:6.2f} "
              f"{r.blame_ns:8.0f} {r.pairs_per_blame:5.2f} {r.failures_per_step:10.4f}")
    print("   (outside: the bookkeeping step less its blames; fixed: no blame ever, QF stays 0)")
    greedy = greedy_costs(table)
    print("\nthe greedy runs, timed apart (on each algorithm's own trajectories: the run's greedy runs):")
    for r in greedy.itertuples():
        print(f"   {r.map:>16} {r.trajectories:>5} c={r.c}: {r.greedy_ms_per_run:6.2f} ms per run, "
              f"{r.greedy_actions_per_run:8,.0f} greedy actions per run, "
              f"{r.ns_per_greedy_action:5.1f} ns each; training {r.training_ms_per_run:6.2f} ms per run")
    print("\none blame of a full trace, timed alone (aql.learners.protocol.blame_trace):")
    for r in blame_costs(table).itertuples():
        print(f"   c = {r.c:2d}: {r.pairs:3.0f} pairs, {r.blame_ns:6.0f} ns ({r.ns_per_pair:4.1f} ns per pair)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer seeds and repetitions (no file)")
    parser.add_argument("--out", type=Path, default=OUT, help=f"the table (default {OUT.relative_to(ROOT)})")
    args = parser.parse_args()
    import pandas as pd

    from aql.provenance import write_sidecar
    from speed import scaled_map

    quick = args.quick
    repeats = 3 if quick else 11
    seeds = range(2 if quick else 8)
    load_start = os.getloadavg()
    print(f"{os.cpu_count()} cores, load average {', '.join(f'{x:.2f}' for x in load_start)} at the "
          f"start; {repeats} repetitions, median kept")
    rows = []
    grid = aql.load_map()
    config = Config()
    for algorithm in ("ql", "aql"):
        rows += measure_replays("fig3_reconstruction", grid.n_states,
                                Replays(algorithm, grid, config, seeds), config.c, repeats)
        print(f"   reconstruction, {algorithm} trajectories: done")
    for c in C_VALUES:
        if c != config.c:
            rows += measure_replays("fig3_reconstruction", grid.n_states,
                                    Replays("aql", grid, Config(c=c), seeds), c, repeats)
        rows.append(measure_blame(c, repeats, 20_000 if quick else 200_000))
        print(f"   c = {c}: done")
    sizes = () if quick else (50, 100)
    maps = {}
    for size in sizes:
        big, how = scaled_map(size)
        maps[f"{size}x{size}"] = how
        for algorithm in ("ql", "aql") if size <= 50 else ("aql",):
            rows += measure_replays(f"{size}x{size}", big.n_states,
                                    Replays(algorithm, big, config, range(2) if size <= 50 else range(1)),
                                    config.c, max(3, repeats // 3))
        print(f"   {size}x{size}: done")
    table = pd.DataFrame(rows, columns=list(COLUMNS))
    bad = table[(table["training_steps"] > 0) & (table["contender"].isin([PLAIN_GREEDY, BOOKKEEPING_GREEDY]))
                & (table["agreeing_steps"] != table["training_steps"])]
    if not bad.empty:
        raise RuntimeError(f"a replay left its own run's trajectory:\n{bad}")
    report(table)
    load_end = os.getloadavg()
    print(f"\nload average at the end: {', '.join(f'{x:.2f}' for x in load_end)}")
    if quick and args.out == OUT:
        print("(--quick: nothing written)")
        return
    table.to_csv(args.out, index=False, lineterminator="\n", float_format="%.6g")
    write_sidecar(args.out, {
        "command": "make benchmark (benchmarks/cost.py)", "repeats": repeats, "seeds": len(seeds),
        "c_values": list(C_VALUES), "scaled_maps": maps,
        "machine": f"{os.cpu_count()} cores, {platform.processor() or platform.machine()}",
        "load_average_start": [round(x, 2) for x in load_start],
        "load_average_end": [round(x, 2) for x in load_end],
        "timing": "CPU time of the thread (time.thread_time), contenders interleaved, median of the "
                  "repetitions; the cores are shared with other work, so single figures are noisy "
                  "(a load average near or above the core count means so): compare the contenders "
                  "of one row set, measured side by side, rather than figures across machines",
    })
    print(f"\nwritten: {args.out}")


if __name__ == "__main__":
    main()
