"""The verdict of each figure's notebook, built from its own numbers: one function per notebook.

A notebook ends with a verdict: what agrees with the paper, what does not,
said plainly. Each function here takes what its notebook computed and
returns a :class:`Verdict`: the markdown text and the table of every number
(and named value) the text quotes, which the notebook writes to
``data/<notebook>_verdict.csv``. The text is built from that table alone
(:class:`Facts`), so every number a verdict quotes can be found in data/.
No number of the paper's is typed in here: they come from
:data:`aql.analysis.convergence.PAPER` and from the notebooks' inputs.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from ..config import Config
from ..analysis.facts import Facts, Verdict, _cell
from .formatting import listing, plural

DEFAULTS = Config()  # METHOD.md's default readings


def _nan(x) -> bool:
    return x is None or (isinstance(x, float) and math.isnan(x))


def _f0(x) -> str:
    return "-" if _nan(x) else f"{x:.0f}"


# --- Fig. 3: the map ----------------------------------------------------------------

def fig3_map(checks: pd.DataFrame, avoidance: pd.DataFrame, enterable: list[int], goals: list[int],
             n_fail: int, reconstruction: bool, map_name: str, paper_ql_length: int) -> Verdict:
    """The map against the text's constraints (``checks``, :func:`aql.analysis.map_checks.map_checks`),
    what its choices decide (``avoidance``, :func:`aql.analysis.map_checks.paper_pair_avoidance`;
    ``enterable`` of ``goals``, :func:`aql.analysis.map_checks.enterable_goal_states`), and what
    cannot be checked. ``paper_ql_length``: the length of the paper's Q-learning path (35)."""
    f = Facts()
    records = checks.to_dict("records")
    f.add("constraints", len(records), "constraints the text sets on the map")
    f.add("constraints_held", sum(bool(r["holds"]) for r in records), "of them, met by this map")
    keys = []
    for r in records:
        key = r["constraint"].replace(" ", "_").replace("-", "_")
        keys.append(key)
        f.add(f"{key}_this_map", r["this map"], f"{r['constraint']}: this map")
        f.add(f"{key}_the_paper", r["the paper"], f"{r['constraint']}: what the text says")
        f.add(f"{key}_holds", bool(r["holds"]), f"{r['constraint']}: met")
    held = [(r["constraint"], k) for r, k in zip(records, keys) if r["holds"]]
    failed = [(r["constraint"], k) for r, k in zip(records, keys) if not r["holds"]]

    def describe(rows):
        return "; ".join(f"{c}: {f[k + '_this_map']} (the paper: {f[k + '_the_paper']})" for c, k in rows)

    lines = []
    if len(held):
        lines.append(f"**Agrees with the text** in {f['constraints_held']} of the {f['constraints']} "
                     f"constraints it sets on the map: {describe(held)}.")
    if len(failed):
        lines.append(f"**Disagrees** in {len(failed)} of {f['constraints']}: {describe(failed)}. Results "
                     "on this map are not comparable with the paper's where they depend on these.")

    shortest = f.add("shortest_path_length", int(avoidance["shortest_path_length"].iloc[0]),
                     "fewest actions of a fail-free path from S into a goal")
    never, forced, free = [], [], []
    for row in avoidance[avoidance["on_map"]].itertuples():
        length = f.add(f"avoiding_{row.pair}", None if pd.isna(row.avoiding_path_length)
                       else int(row.avoiding_path_length),
                       f"fewest actions of a fail-free path into a goal that never takes {row.pair} "
                       "(empty: no such path)")
        if length is None:
            never.append(row.pair)
        elif length > shortest:
            forced.append((row.pair, length))
        else:
            free.append(row.pair)
    n_enterable = f.add("enterable_goals", len(enterable), "goals an episode can enter")
    f.add("goals", len(goals), "goal states")
    f.add("enterable_goal_states", ", ".join(map(str, enterable)), "which")
    forced_pairs = never + [p for p, _ in forced]
    parts = []
    if never:
        parts.append(f"no fail-free path from S into a goal avoids {listing(never)}, so every training "
                     f"episode that reaches a goal takes {'it' if len(never) == 1 else 'them'}")
    if forced:
        paper_length = f.add("paper_ql_path_length", paper_ql_length,
                             "the paper: actions of Q-learning's final path")
    for pair, length in forced:
        parts.append(f"every path of {length - 1} actions or fewer takes {pair} (the shortest that avoids "
                     f"it has {length})"
                     + (f", so a final greedy path as short as the paper's Q-learning's {paper_length} "
                        "actions takes it" if paper_length < length else ""))
    if free:
        parts.append(f"{listing(free)} can be avoided at no cost (a {shortest}-action path avoids "
                     f"{'it' if len(free) == 1 else 'each'})")
    text = "**What our choices decide.** The text fixes none of the walls, their gaps or the goals' extent"
    if parts:
        text += ", and ours decide which of the paper's four pairs a path to a goal must take: " \
            + "; ".join(parts) + ". "
    else:
        text += "; none of the paper's pairs exists on this map. "
    text += (f"Only {n_enterable} of the {f['goals']} goals ({f['enterable_goal_states']}) can be "
             "entered. " if n_enterable < f["goals"] else f"All {f['goals']} goals can be entered. ")
    if forced_pairs:
        text += (f"So where Fig. 5 finds Q-learning updating {listing(forced_pairs)}, the opposite of the "
                 "paper's \"never visited\", the map decides it, whichever algorithm learns on it.")
    lines.append(text)
    f.add("fail_cells", n_fail, "fail cells on the map")
    if reconstruction:
        lines.append(f"**Cannot be checked** against the lost figure itself: where the {f['fail_cells']} "
                     "fail cells lie is our reading, and every result downstream depends on it.")
    else:
        lines.append(f"This is not our reconstruction of Fig. 3 but `{map_name}` (given as `map_file`); "
                     "the figure itself is lost, so no map can be checked against it.")
    return Verdict("\n\n".join(lines), f.table())


# --- Fig. 5: Q values -----------------------------------------------------------------

def fig5_q_values(never: pd.DataFrame, pairs: pd.DataFrame, frames: dict, paper_pairs: list[str],
                  goal_entries: list[str], beside_fail: list[int], beside_unreachable: list[int],
                  fail_under_goals: bool, fail_pair: str, one_fail_update: float, tau_min: float,
                  q_init: float, tolerance: float, shortest: int, paper: dict,
                  map_label: str = "our reconstruction") -> Verdict:
    """Which pairs are never updated, what the values converge to and which algorithm gets there
    first. ``never``: the summaries of :func:`aql.analysis.q_values.pair_summaries` (variants 'ql',
    'aql' and optionally 'aql_qnof'); ``pairs``: the pair table of the notebook (``pair``,
    ``optimal``, ``avoiding_path_length``; ``shortest`` the shortest path's length); ``frames``:
    each variant's per-episode runs;
    ``paper_pairs``: the pairs the paper says Q-learning never visited; ``goal_entries`` the
    moves into a goal from a reachable state, ``beside_fail`` / ``beside_unreachable`` the other
    cells next to a goal; ``fail_pair`` a move into a fail state; ``one_fail_update`` its QN after
    one update of eq. (1), ``None`` if no reachable cell has one; ``paper``:
    :data:`aql.analysis.convergence.PAPER`; ``map_label``: the map, as the text names it."""
    f = Facts()
    rows = never.set_index(["variant", "pair"])
    n_seeds = f.add("seeds", int(never["seeds"].iloc[0]), "seeds per algorithm")
    tol = f.add("tolerance_percent", 100 * tolerance, "a converged QN stays within this % of the optimal value")

    def row(variant, pair):
        return rows.loc[(variant, pair)]

    def last(variant, column):
        frame = frames[variant]
        return frame.loc[frame["episode"] == frame["episode"].max()].set_index("seed")[column]

    counts = {p: f.add(f"ql_never_updated_{p}", int(row("ql", p)["never_updated"]),
                       f"Q-learning seeds that never update {p}") for p in paper_pairs}
    always = [p for p in paper_pairs if counts[p] == 0]
    others = [f"{p} in {counts[p]}/{n_seeds}" for p in paper_pairs if counts[p] > 0]
    if all(c == n_seeds for c in counts.values()):
        head = "as the paper says"
    elif len(always) > len(paper_pairs) / 2:
        head = "mostly the opposite of the paper"
    elif always:
        head = "partly the opposite of the paper"
    else:
        head = "partly as the paper says"
    aql_never = {p: f.add(f"aql_never_updated_{p}", int(row("aql", p)["never_updated"]),
                          f"accelerated seeds (default readings) that never update {p}") for p in paper_pairs}
    text = (f"**Which pairs are never updated: {head}.** The paper says Q-learning never visited "
            f"{listing(paper_pairs)}. Over {n_seeds} seeds, Q-learning updates {listing(always)} in every "
            f"seed ({len(always)} of the paper's {len(paper_pairs)} pairs)"
            + (f"; it never updates {listing(others)}" if others else "") + ". The accelerated algorithm "
            "(default readings) never updates them in this many seeds: "
            + ", ".join(f"{p} {aql_never[p]}" for p in paper_pairs) + ".")

    # what the map decides (the Fig. 3 notebook computes the same)
    reached = (frames["ql"]["outcome"] == "goal").groupby(frames["ql"]["seed"]).any()
    ql_reach = f.add("ql_seeds_training_goal", int(reached.sum()),
                     "Q-learning seeds with a training episode that reaches a goal")
    avoiding = pairs.set_index("pair")["avoiding_path_length"]
    map_never = [p for p in paper_pairs if pd.isna(avoiding[p])]
    map_forced = [(p, int(avoiding[p])) for p in paper_pairs
                  if not pd.isna(avoiding[p]) and avoiding[p] > shortest]
    f.add("moves_into_a_goal", ", ".join(goal_entries), "moves into a goal from a state an episode can reach")
    map_text = []
    for p in map_never:
        n_goal = f.add(f"ql_seeds_goal_and_updated_{p}",
                       int((last("ql", _updates_column(p)).loc[reached[reached].index] > 0).sum()),
                       f"of the Q-learning seeds whose training reaches a goal, those that update {p}")
        only = len(goal_entries) == 1 and goal_entries[0] == p
        map_text.append(
            f"no fail-free path into a goal avoids {p}"
            + (f" (it is the only move into a goal from a cell an episode can reach: the other cells next to "
               f"a goal are fail cells, {listing(beside_fail)}"
               + (", the wall just south of the goals" if fail_under_goals else "")
               + f", or cells no episode can reach, {listing(beside_unreachable)})" if only else "")
            + f", so every training episode that reaches a goal updates it: Q-learning's training reaches a "
            f"goal in {ql_reach}/{n_seeds} seeds, and {n_goal} of those update {p}")
    for p, length in map_forced:
        length = f.add(f"avoiding_{p}", length, f"fewest actions of a fail-free path into a goal that avoids {p}")
        short = f.add(f"ql_final_path_at_most_{length - 1}",
                      int(((frames["ql"].loc[frames["ql"]["episode"] == frames["ql"]["episode"].max(),
                                             "greedy_steps"]) <= length - 1).sum()),
                      f"Q-learning seeds whose final greedy path has at most {length - 1} actions")
        map_text.append(f"every path of {length - 1} actions or fewer takes {p} (the shortest that avoids it "
                        f"has {length}), and {short} of Q-learning's {n_seeds} final greedy paths are that short")
    if map_text:
        text += (f"\n\n**{'Two' if len(map_text) > 1 else 'One'} of these findings "
                 f"{'are' if len(map_text) > 1 else 'is'} the map's, not the learners'** (the Fig. 3 notebook): on "
                 f"{map_label} ") + "; ".join(map_text) + ". The paper's remark cannot hold of "
        paper_length = f.add("paper_ql_path_length", paper["ql"]["final_greedy_steps"],
                             "the paper: actions of Q-learning's final path")
        text += ("these pairs" if len(map_text) > 1 else "this pair") + (
            f" on this map for a Q-learning run that reaches the goal on a {paper_length}-action path, as the "
            "paper's does; whether it held on the paper's lost map, the text cannot tell.")
    aql_reach = f.add("aql_seeds_training_goal",
                      int((frames["aql"]["outcome"] == "goal").groupby(frames["aql"]["seed"]).any().sum()),
                      "accelerated seeds (default readings) with a training episode that reaches a goal")
    goal_pair = goal_entries[0] if len(goal_entries) == 1 else None
    if goal_pair is not None:
        f.add("aql_never_updated_goal_pair", int(row("aql", goal_pair)["never_updated"]),
              f"accelerated seeds (default readings) that never update {goal_pair}")
        text += (f" The accelerated algorithm never updates {goal_pair} in "
                 f"{f['aql_never_updated_goal_pair']} of {n_seeds} seeds; its training reaches a goal in "
                 f"{aql_reach}/{n_seeds} seeds under the default readings.")

    # what the values converge to
    if goal_pair is not None:
        g_ql, g_aql = row("ql", goal_pair), row("aql", goal_pair)
        v = {k: f.once(f"{k}_{goal_pair}", val, m) for k, val, m in (
            ("ql_final_median", g_ql["final_q_median"], "Q-learning's final QN, median over seeds"),
            ("optimal", g_ql["optimal"], "its optimal value"),
            ("ql_converged", int(g_ql["seeds_converged"]), "Q-learning seeds whose QN has converged"),
            ("ql_converged_from", g_ql["converged_from_median_episode"],
             "median episode from which it has converged"),
            ("aql_final_median", g_aql["final_q_median"], "accelerated final QN, median over seeds"),
            ("aql_converged", int(g_aql["seeds_converged"]), "accelerated seeds whose QN has converged"))}
        text += (f"\n\n**What the values converge to.** Q-learning's {goal_pair} ends at median "
                 f"{v['ql_final_median']:.3g} (optimal {v['optimal']:.3g}; {v['ql_converged']}/{n_seeds} seeds "
                 f"converged, from median episode {_f0(v['ql_converged_from'])}); the accelerated algorithm's "
                 f"ends at {v['aql_final_median']:.3g} ({v['aql_converged']} seeds converged).")
    else:
        text += "\n\n**What the values converge to.**"
    if fail_pair is None:
        text += " No cell an episode can reach has a move into a fail state on this map."
    else:
        text += _fail_move(f, row, fail_pair, one_fail_update, tau_min, q_init, n_seeds)
    return _fig5_speed(f, text, pairs, paper_pairs, row, frames, paper)


def _fail_move(f, row, fail_pair, one_fail_update, tau_min, q_init, n_seeds) -> str:
    """Fig. 5's verdict on the move into a fail state: what each algorithm's QN learns there."""
    fq, fa = row("ql", fail_pair), row("aql", fail_pair)
    w = {k: f.add(f"{k}_{fail_pair}", val, m) for k, val, m in (
        ("ql_final_median", fq["final_q_median"], "Q-learning's final QN of the fail move, median"),
        ("optimal", fq["optimal"], "its optimal value (the fail reward)"),
        ("one_update", one_fail_update, "QN of a fail move after one update of eq. (1) from q_init"),
        ("ql_updates_median", fq["final_updates_median"], "Q-learning's eq. (1) updates of it per seed, median"),
        ("ql_converged", int(fq["seeds_converged"]), "Q-learning seeds whose QN of it has converged"),
        ("weight", math.exp(one_fail_update / tau_min), "exp(one_update / tau_min)"),
        ("aql_final_median", fa["final_q_median"], "accelerated final QN of the fail move, median"),
        ("aql_never_updated", int(fa["never_updated"]), "accelerated seeds that never update it"))}
    f.add("tau_min", tau_min, "the last temperature of eq. (6)")
    f.add("q_init", q_init, "initial QN")
    return (f" The move into a fail state, {fail_pair}, shows what each algorithm's QN learns from a failure: "
             f"Q-learning's QN there ends at median {w['ql_final_median']:.3g} (optimal {w['optimal']:.3g}; one "
             f"update of eq. (1) from {q_init:g} gives {w['one_update']:.0f}, and Q-learning updates the pair a "
             f"median {w['ql_updates_median']:.0f} time(s) per seed, so {w['ql_converged']} seeds converge); a "
             f"value of {w['one_update']:.0f} weighs exp({w['one_update']:.0f}/τ) = {w['weight']:.1g} against a "
             f"move of value 0 at τ = {tau_min:g}. The accelerated algorithm, not updating QN on a fail move "
             f"(METHOD.md #4), keeps QN at {w['aql_final_median']:.3g} there (never updated in "
             f"{w['aql_never_updated']}/{n_seeds} seeds) and leaves the fail value to QF alone.")


def _fig5_speed(f, text, pairs, paper_pairs, row, frames, paper) -> Verdict:
    """Fig. 5's verdict on which algorithm's values converge in fewer episodes."""
    def compare(variant):
        """Per pair, the median over every seed of the episode from which its QN has converged (a seed
        that never converges later than any; NaN, never, when at least half never do)."""
        faster, slower, margins, left_out = [], [], [], []
        word = lambda e: "never" if _nan(e) else f"{e:.0f}"
        for p in pairs["pair"]:
            q_, v_ = row("ql", p), row(variant, p)
            e_q = f.once(f"ql_converged_from_all_{p}", q_["converged_from_median_all_episode"],
                         f"Q-learning: median over every seed of the episode from which {p} has converged "
                         "(a seed that never converges later than any; nan: never)")
            e_v = f.once(f"{variant}_converged_from_all_{p}", v_["converged_from_median_all_episode"],
                         f"{variant}: median over every seed of the episode from which {p} has converged "
                         "(a seed that never converges later than any; nan: never)")
            n_q = f.once(f"ql_converged_{p}", int(q_["seeds_converged"]),
                         f"Q-learning seeds whose {p} has converged")
            n_v = f.once(f"{variant}_converged_{p}", int(v_["seeds_converged"]),
                         f"{variant}: seeds whose {p} has converged")
            if _nan(e_q) and _nan(e_v):
                left_out.append(p)
                continue
            earlier = _nan(e_q) or (not _nan(e_v) and e_v < e_q)
            if earlier and not _nan(e_q):
                margins.append(e_q - e_v)
            (faster if earlier else slower).append(f"{p} ({word(e_v)} vs {word(e_q)}; {n_v} vs {n_q} seeds)")
        return faster, slower, margins, left_out

    def borne_out(faster, slower, margins):
        return bool(faster) and len(faster) > len(slower)

    faster_d, slower_d, margins_d, left_d = compare("aql")
    text += (f"\n\n**Which converges in fewer episodes.** Against Q-learning, the median over every seed of the "
             f"episode from which a pair has converged (a seed whose value never converges counting as later than "
             f"any; never, when at least half never do) is, for the accelerated algorithm with the "
             f"default readings, earlier for {len(faster_d)} pair(s): {', '.join(faster_d) or 'none'}; not "
             f"earlier for {len(slower_d)}: {', '.join(slower_d) or 'none'}; and {len(left_d)} pair(s) are left "
             f"out because neither algorithm converges on them in more than half the seeds: "
             f"{', '.join(left_d) or 'none'} (accelerated vs Q-learning: median episode; seeds converged).")
    gap = f.add("paper_fig4_gap", paper["ql"]["convergence_episode"] - paper["aql"]["convergence_episode"],
                "the paper's Fig. 4: Q-learning's convergence episode minus the accelerated algorithm's")
    f.add("paper_ql_convergence", paper["ql"]["convergence_episode"], "the paper: Q-learning's episode")
    f.add("paper_aql_convergence", paper["aql"]["convergence_episode"], "the paper: the accelerated episode")
    claim = "The paper's \"converged to an expected reward value in a fewer episodes\""
    if "aql_qnof" in frames:
        faster, slower, margins, left = compare("aql_qnof")
        var_never = {p: f.add(f"aql_qnof_never_updated_{p}", int(row("aql_qnof", p)["never_updated"]),
                              f"accelerated seeds, QN also updated on a fail move, that never update {p}")
                     for p in paper_pairs}
        text += ("\n\n**With QN also updated on a fail move (METHOD.md #4 alternative)** the accelerated "
                 "algorithm never updates the paper's pairs in this many seeds: "
                 + ", ".join(f"{p} {var_never[p]}" for p in paper_pairs) + ". The median over every seed of the "
                 f"episode from which a pair has converged is earlier than Q-learning's for {len(faster)} pair(s): "
                 f"{', '.join(faster) or 'none'}; not earlier for {len(slower)}: {', '.join(slower) or 'none'}; "
                 f"left out: {', '.join(left) or 'none'}. ")
        if borne_out(faster, slower, margins):
            where = ("here only under this alternative reading, not under the default readings"
                     if not borne_out(faster_d, slower_d, margins_d) else "here under both readings")
            text += f"{claim} therefore holds {where}" + _lead(f, "aql_qnof", margins, gap, paper) + "."
        else:
            text += (f"{claim} is not borne out for most of the pairs under this alternative reading"
                     + (" nor under the default readings." if not borne_out(faster_d, slower_d, margins_d)
                        else ", though it is under the default readings."))
    elif borne_out(faster_d, slower_d, margins_d):
        text += f"\n\n{claim} holds here under the default readings" + _lead(f, "aql", margins_d, gap, paper) + "."
    else:
        text += f"\n\n{claim} is not borne out for most of the pairs under the default readings."
    return Verdict(text, f.table())


def _lead(f, variant: str, margins: list, gap: float, paper: dict) -> str:
    """', by 12 to 40 episodes where it is earlier', the leads where both medians are episodes."""
    if not margins:
        return ", on pairs where Q-learning's median is never"
    low = f.add(f"{variant}_margin_min", min(margins), "smallest lead in episodes, where earlier and both converge")
    high = f.add(f"{variant}_margin_max", max(margins), "largest lead in episodes, where earlier and both converge")
    size = (f", far less than the paper's {paper['ql']['convergence_episode']} against "
            f"{paper['aql']['convergence_episode']} in Fig. 4 ({gap} episodes) would suggest" if high < gap else "")
    return f", by {low:.0f} to {high:.0f} episodes where it is earlier and both medians are episodes{size}"


def _updates_column(pair: str) -> str:
    """'updates_394_1' of 'Q(394,1)'."""
    state, action = pair.removeprefix("Q(").removesuffix(")").split(",")
    return f"updates_{state}_{action}"


def _world_row_text(f, row: str, head, seeds: pd.DataFrame, n_seeds: int, paper: dict) -> str:
    """Fig. 4's verdict on the row that runs a drawn world's own reading of the accelerated algorithm."""
    converged = f.add("world_row_converged", int(head["converged"]), f"{row}: seeds that converge")
    median = f.add("world_row_convergence_median", head["convergence_median"],
                   f"{row}: convergence episode, median over every seed (never = later than any; nan: never)")
    final = f.add("world_row_final_median", head["final_median"], f"{row}: final greedy length, median")
    by_paper = f.add("world_row_converged_by_paper_episode",
                     int((seeds["convergence_episode"] <= paper["convergence_episode"]).sum()),
                     f"{row}: seeds converged by the paper's accelerated episode")
    at_length = f.add("world_row_final_at_paper_length",
                      int((seeds["final_greedy_steps"] == paper["final_greedy_steps"]).sum()),
                      f"{row}: seeds whose final greedy path has the paper's accelerated length")
    return (f"**This world's own reading of the accelerated algorithm (`{row}`)**: {converged}/{n_seeds} seeds "
            f"converge; over every seed (a seed that never converges counting as later than any) the median "
            f"convergence episode is {_f0(median)} (the paper: {paper['convergence_episode']}) and the final greedy "
            f"path has median {_f0(final)} actions (the paper: {paper['final_greedy_steps']}); {by_paper} seeds "
            f"converge by episode {paper['convergence_episode']} and {at_length} end at "
            f"{paper['final_greedy_steps']} actions.")


def describe_reading(row) -> str:
    """A reading in words: the options that differ from METHOD.md's defaults."""
    words = {"fail_ends_episode": ("#3", {False: "a fail state does not end the episode"}),
             "max_steps_is_failure": ("#9", {True: "1,000 training steps count as a failure"}),
             "q_normal_on_fail": ("#4", {True: "QN also updated on a fail move"}),
             "greedy_values": ("#10", {"normal": "greedy run over QN"}),
             "q_fail_tau": ("#5", {"frozen": "QF frozen at the failure's tau"}),
             "reblame": ("#6", {"max": "a pair blamed again keeps the larger pF", "noisy_or": "pF combined as a noisy or"}),
             "p_fail_decay": ("#7", {0.99: "pF fades by 1% per episode"}),
             "blamed_pairs": ("#8", {"l": "eq. (5) over l pairs"})}
    changed = []
    for column, (number, levels) in words.items():
        default = getattr(DEFAULTS, column)
        value = row.get(column, default)
        if value != default:
            changed.append(f"{number} {levels.get(value, f'{column} = {value}')}")
    return "; ".join(changed) if changed else "METHOD.md's defaults"


def describe_end(path: pd.DataFrame, end: str) -> str:
    """How a greedy run of :func:`aql.analysis.greedy_paths.path_table` ended, in words."""
    if end == "goal":
        return f"reaches goal {path['next_state'].iloc[-1]} in {len(path)} actions"
    if end == "fail":
        return f"enters fail state {path['next_state'].iloc[-1]} after {len(path)} actions"
    if end == "loop":
        return f"loops: after {len(path)} actions it is back in state {path['next_state'].iloc[-1]}"
    return f"stopped at the cap, {len(path)} actions"


def in_world(verdict: Verdict, world, world_row: str) -> Verdict:
    """A figure notebook's verdict in a drawn world (:func:`aql.notebook.figure_world`, rank >= 1):
    a first paragraph names the world and where its own reading of the accelerated algorithm runs
    (``world_row``, e.g. "the row `aql_qnof`"); in the reconstruction (rank 0) the verdict as it is."""
    if world.rank == 0:
        return verdict
    shared = describe_reading(world.shared)
    limit = world.shared.get("max_steps")
    text = (f"**In {world.label}, not on our reconstruction.** Both algorithms run on the map `{world.map_name}` "
            f"(`{world.map_file}`) under this world's readings of #3 and #9 ({shared}"
            + (f"; at most {limit:,} training steps per episode" if limit else "") + "). \"Default readings\" below "
            "means METHOD.md's defaults for the accelerated algorithm's own options (#4 to #10) on this map; this "
            f"world's own reading of them ({describe_reading(world.accelerated)}) runs as {world_row}.\n\n")
    facts = pd.concat([pd.DataFrame([
        {"fact": "world", "value": _cell(world.rank), "meaning": "the inference's consistent cell run (0: the reconstruction)"},
        {"fact": "world_map", "value": world.map_name, "meaning": "its map"},
        {"fact": "world_row", "value": world_row, "meaning": "the row that runs its reading of the accelerated algorithm"},
    ]), verdict.facts], ignore_index=True)
    return Verdict(text + verdict.text, facts)


# --- Fig. 6: the final greedy path --------------------------------------------------------

def fig6_optimal_path(runs: list[dict], context: pd.DataFrame, shortest: int, seed: int, paper: dict,
                      names: dict) -> Verdict:
    """Per run (dicts with ``name``, ``algorithm``, ``q_normal_on_fail``, ``path`` and ``end`` of
    :func:`aql.analysis.greedy_paths.path_table`, ``facts`` of :func:`aql.analysis.greedy_paths.failure_facts`,
    ``config``): how long its final greedy path is, whether its values have settled (agree with
    goal_reward * gamma**k along the path) and converged (agree with the optimal values), or why
    it has no path; then the ``context`` over seeds. ``names``: the algorithms' names
    (:data:`aql.ALGORITHMS`); ``paper``: :data:`aql.analysis.convergence.PAPER`."""
    from ..world.grid import ACTION_NAMES

    f = Facts()
    f.add("seed", seed, "the run drawn")
    f.add("shortest", shortest, "fewest actions of a fail-free path from S into a goal")
    lines = []
    for i, r in enumerate(runs):
        key = f"{r['algorithm']}{'_qnof' if r['q_normal_on_fail'] else ''}"
        name, path, config = r["name"], r["path"], r["config"]
        gamma = f.once("gamma", config.gamma, "discount rate of eq. (1)")
        if r["end"] == "goal":
            n_act = f.add(f"{key}_actions", len(path), f"{name}: actions of the final greedy path")
            goal = f.add(f"{key}_goal", int(path["next_state"].iloc[-1]), f"{name}: the goal it reaches")
            paper_n = f.once(f"paper_{r['algorithm']}_actions", paper[r["algorithm"]]["final_greedy_steps"],
                             f"the paper: actions of {names[r['algorithm']]}'s final path")
            q_start = f.add(f"{key}_q_start", float(path["q_normal"].iloc[0]), f"{name}: QN of the first action")
            q_goal = f.add(f"{key}_q_goal", float(path["q_normal"].iloc[-1]),
                           f"{name}: QN of the action into the goal")
            settled_gap = f.add(f"{key}_settled_gap", float((path["q_normal"] - path["settled_q"]).abs().max()),
                                f"{name}: largest |QN - goal_reward * gamma^k| along the path")
            gaps = (path["q_normal"] - path["optimal_q"]).abs()
            optimal_gap = f.add(f"{key}_optimal_gap", float(gaps.max()),
                                f"{name}: largest |QN - optimal value| along the path")
            worst = path.loc[gaps.idxmax()]
            total = f.add(f"{key}_sum_q", float(path["q_normal"].sum()), f"{name}: sum of QN along the path")
            settled_sum = f.add(f"{key}_settled_sum", float(path["settled_q"].sum()),
                                f"{name}: sum of goal_reward * gamma^k along the path")
            reward = f.once(f"paper_{r['algorithm']}_reward", paper[r["algorithm"]]["total_reward"],
                            f"the paper: 'total received reward' of {names[r['algorithm']]}")
            text = (f"**{name}:** the greedy path reaches goal {goal} in {n_act} actions; "
                    + ("the shortest possible" if n_act == shortest else
                       f"{n_act - shortest} more than the shortest possible, {shortest}")
                    + f" (the paper's {names[r['algorithm']]}: {paper_n} actions). Its Q values run from "
                    f"{q_start:.2f} at S to {q_goal:.2f} on the action into the goal, within {settled_gap:.2g} of "
                    f"100·{gamma:g}^k, k the actions left on this path")
            text += (", so they have settled" if settled_gap < 0.01 else
                     f", so they have not all settled (largest gap at step "
                     f"{int(path.loc[(path['q_normal'] - path['settled_q']).abs().idxmax(), 'step'])})")
            if optimal_gap < 0.01:
                text += f"; and they have converged: each is its optimal value to {optimal_gap:.2g}."
            else:
                step = f.add(f"{key}_optimal_gap_step", int(worst["step"]), f"{name}: the step of that gap")
                w_q = f.add(f"{key}_optimal_gap_q", float(worst["q_normal"]), f"{name}: QN at that step")
                w_opt = f.add(f"{key}_optimal_gap_optimal", float(worst["optimal_q"]),
                              f"{name}: the optimal value at that step")
                text += (f"; they have not all converged: at step {step} QN is {w_q:.2f} against the optimal "
                         f"{w_opt:.2f}" + (", since from there a shorter way to the goal exists than the rest "
                                           "of this path" if settled_gap < 0.01 and w_q < w_opt else "") + ".")
            text += (f" Their sum is {total:.1f} against the settled Σ 100·{gamma:g}^k = {settled_sum:.1f} "
                     f"(METHOD.md #13's reading of the paper's 'total received reward', {reward} for its "
                     f"{names[r['algorithm']]}).")
        else:
            facts = r["facts"]
            moves = " ".join(ACTION_NAMES[a - 1] for a in path["action"].head(12))
            ending = f.add(f"{key}_end", describe_end(path, r["end"]), f"{name}: how its greedy run ends")
            goals = f.add(f"{key}_training_goals", facts["training_goals"],
                          f"{name}: training episodes that reach a goal")
            episodes = f.once("episodes", facts["episodes"], "training episodes")
            zero = f.add(f"{key}_q_normal_zero", facts["q_normal_zero"], f"{name}: pairs with QN = 0")
            pairs = f.once("pairs", facts["pairs"], "state-action pairs")
            tied = f.add(f"{key}_tied_steps", int((path["ties"] > 1).sum()),
                         f"{name}: steps whose action tied with another valid action")
            text = (f"**{name}: disagrees, no path to the goal.** Its greedy run {ending} (moves: {moves}"
                    f"{' ...' if len(path) > 12 else ''}). {goals} of {episodes} training episodes reached a "
                    f"goal, and QN is 0 in {zero} of {pairs} pairs.")
            if facts["q_normal_all_zero"]:
                blamed = f.add(f"{key}_blamed", facts["blamed"], f"{name}: pairs blamed (pF > 0)")
                text += (" With QN 0 everywhere, "
                         + (f"QT is QF alone, ≤ 0 on the {blamed} blamed pairs and 0 elsewhere, so the greedy "
                            "rule can only avoid blamed moves" if config.greedy_values == "total" else
                            "the QN the greedy rule follows (greedy_values='normal') ties on every action")
                         + ": no learned value points to the goal")
                if goals == 0 and not r["q_normal_on_fail"]:
                    text += (" (under METHOD.md #4 QN is updated only on moves that do not enter a fail state, "
                             "and with no goal reached in training no such update carried a reward)")
                text += "."
            text += (f" At {tied} of its {len(path)} steps the action taken tied with another valid action"
                     + (" and the rule took the lowest action number (1 East, 2 West, 3 South, 4 North)."
                        if config.greedy_ties == "lowest" else " and the rule drew one at random."))
        lines.append(text)
    if len(context):
        parts = []
        for c in context.to_dict("records"):
            key = c["key"]
            n = f.once("context_seeds", int(c["seeds"]), "seeds of the context runs")
            reach = f.add(f"context_{key}_reach", int(c["final greedy run reaches a goal"]),
                          f"{c['run']}: final greedy runs that reach a goal")
            part = f"{c['run']}: {reach} of {n} final greedy runs reach a goal"
            if reach:
                median = f.add(f"context_{key}_median_length", float(c["median length (those)"]),
                               f"{c['run']}: median length of those paths")
                at = f.add(f"context_{key}_at_shortest", int(c[f"at the shortest, {shortest}"]),
                           f"{c['run']}: those at the shortest length")
                part += f" (median {median:.0f} actions, {at} at the shortest {shortest})"
            parts.append(part)
        lines.append(f"**Context over seeds 0 … {f['context_seeds'] - 1}:** " + "; ".join(parts)
                     + ". The paper reports one run.")
    return Verdict("\n\n".join(lines), f.table())


# --- Fig. 2: the traces -------------------------------------------------------------------

def fig2_traces(runs: dict, blame: pd.DataFrame, n_checked: int, context: pd.DataFrame,
                wall_rows: list[int], shown_pairs: int, n_given: int, pattern: tuple) -> Verdict:
    """The blame of the windows drawn against eqs. (4)-(5), then per reading (``runs``: flag ->
    dict with ``seed``, ``why`` (how that seed was chosen), ``outcomes``, ``episodes``, ``n``,
    ``mismatches``, ``best_n``, ``best_mismatches``, ``walls`` of
    :func:`aql.analysis.traces.wall_summary` and ``config``) whether a window like the paper's
    exists, and the ``context`` over seeds. ``wall_rows`` are 0-based (named 1-based);
    ``n_given`` is the parameter n (0: chosen by the rule); ``pattern`` the paper's window."""
    from ..world.grid import row_label

    f = Facts()
    paper_window = f.add("paper_pattern", ", ".join(pattern), "the paper's window n-3 .. n+1")

    def differ(k):
        return f"{k} of 5 episodes {'differs' if k == 1 else 'differ'} from the paper's {paper_window}"

    if n_checked:
        f.add("fail_episodes_checked", n_checked, "fail episodes of the windows checked against eqs. (4)-(5)")
        ls = f.add("l_values", ", ".join(str(v) for v in sorted(set(blame["l"].astype(int)))),
                   "l of eq. (4) in those episodes")
        m_lo = f.add("m_min", int(blame["m"].min()), "smallest m (pairs in a fail episode) drawn")
        m_hi = f.add("m_max", int(blame["m"].max()), "largest m drawn")
        ramps = f.add("ramps", "; ".join(sorted(set(
            blame.groupby(["q_normal_on_fail", "episode"])["p_fail_recorded"].apply(
                lambda p: " ".join(f"{x:.2f}" for x in p))))), "the pF ramps recorded")
        lines = [f"**Agrees with the text: the blame mechanism.** In all {n_checked} fail episodes drawn, the "
                 f"pairs blamed are exactly i = m − l … m with l from eq. (4) (here l = {ls}, for m from {m_lo} "
                 f"to {m_hi}), with pF by eq. (5) ({ramps}) and pmax on the action into the fail state, as the "
                 "text describes for af1, af2, af3. Goal episodes blame nothing."]
    else:
        lines = ["**No fail episode in the windows drawn**, so the blame of eqs. (4)–(5) is not shown here."]
    how = "given as a parameter" if n_given else "chosen by the rule above"
    for flag, r in runs.items():
        key = "qnof" if flag else "default"
        name = "alternative" if flag else "default"
        outcomes, eps, cfg = r["outcomes"], r["episodes"], r["config"]
        seed = f.add(f"{key}_seed", r["seed"], f"{name} reading: the seed drawn")
        f.add(f"{key}_seed_why", r["why"], f"{name} reading: how that seed was chosen")
        goals = f.add(f"{key}_goal_episodes", int((outcomes == "goal").sum()),
                      f"{name} reading: training episodes that reach a goal")
        episodes = f.once("episodes", len(outcomes), "training episodes")
        n = f.add(f"{key}_n", r["n"], f"{name} reading: n of the window drawn")
        window = f.add(f"{key}_window", ", ".join(eps["outcome"]), f"{name} reading: the window's outcomes")
        miss = f.add(f"{key}_mismatches", r["mismatches"], f"{name} reading: episodes of it off the paper's")
        if goals == 0:
            text = (f"**Disagrees under the {name} reading (q_normal_on_fail={flag}): no success episode.** "
                    f"Seed {seed} ({r['why']}): 0 of {episodes} training episodes reach a goal, so no window with "
                    f"goal episodes exists; the window drawn (n = {n}, {how}) is {window}: {differ(miss)}.")
            w = r["walls"]
            if cfg.q_fail_tau == "current":
                keep = f.once("one_minus_pmax", 1 - cfg.p_max, "1 - pmax: the least weight a blamed move keeps")
                text += (f" Under METHOD.md #5 (QF by eq. (2) at the current τ) the fail value enters (3) as "
                         f"exp(QF/τ) = 1 − pF, so it only scales a known fail move's probability, by at least "
                         f"1 − pmax = {keep:.2g}, whatever τ.")
            v = {k: f.add(f"{key}_{k}", w[k], f"{name} reading, seed {seed}: {m}") for k, m in (
                ("episodes", "training episodes counted"), ("fail_moves", "moves into a fail cell"),
                ("into_wall", "of them into a wall cell"), ("into_single", "of them into a single fail cell"))}
            per_wall = {row: f.add(f"{key}_into_wall_{row_label(row).replace(' ', '_')}", w["into_wall_row"][row],
                                   f"{name} reading: moves into the wall in {row_label(row)}") for row in wall_rows}
            above = {row: f.add(f"{key}_above_wall_{row_label(row).replace(' ', '_')}", w["episodes_above"][row],
                                f"{name} reading: episodes that visit a row above the wall in {row_label(row)}")
                     for row in wall_rows}
            highest = f.add(f"{key}_highest_row", w["highest_row"] + 1,
                            f"{name} reading: the highest row (1..20 from the bottom) an episode visits")
            text += (f" Measured over the run's {v['episodes']} training episodes: of its {v['fail_moves']} moves "
                     f"into a fail cell, {v['into_wall']} entered a cell of the {len(wall_rows)} walls ("
                     + ", ".join(f"{per_wall[row]} the wall in {row_label(row)}" for row in wall_rows)
                     + f") and {v['into_single']} a single fail cell; "
                     + ", ".join(f"{plural(above[row], 'episode')} got above the wall in {row_label(row)}"
                                 for row in wall_rows)
                     + f"; the highest row any episode visited is {highest}")
            if wall_rows and above[wall_rows[-1]] == 0:
                text += (", so no episode got across all the walls to the goal row. Why, as a hypothesis not "
                         "tested here: with the fail value only scaling probabilities, the agent's walk stays "
                         "close to a random one, which rarely finds a wall's gap.")
            else:
                text += "."
        else:
            first_goal = f.add(f"{key}_first_goal_episode", int(np.flatnonzero(outcomes == "goal")[0] + 1),
                               f"{name} reading: the first training episode that reaches a goal")
            text = (f"**Under the {name} reading (q_normal_on_fail={flag}) goal episodes occur"
                    + (", and the paper's window exists" if r["best_mismatches"] == 0 else "")
                    + f":** seed {seed} ({r['why']}) reaches a goal in {goals} of {episodes} training episodes, "
                    f"the first at episode {first_goal}. The window drawn (n = {n}, {how}) is {window}: "
                    + ("the paper's pattern." if miss == 0 else differ(miss) + "."))
            if r["best_mismatches"] > 0:
                best = f.add(f"{key}_best_mismatches", r["best_mismatches"],
                             f"{name} reading: fewest episodes off the paper's pattern in any window")
                last_fail = f.add(f"{key}_last_fail_episode",
                                  int(np.flatnonzero(outcomes == "fail")[-1] + 1) if (outcomes == "fail").any() else 0,
                                  f"{name} reading: the last training episode that fails")
                mixed = f.add(f"{key}_goals_between",
                              int((outcomes[first_goal - 1:last_fail] == "goal").sum())
                              if last_fail > first_goal else 0,
                              f"{name} reading: goal episodes from the first goal to the last fail")
                span = f.add(f"{key}_episodes_between", max(last_fail - first_goal + 1, 0),
                             f"{name} reading: episodes from the first goal to the last fail")
                text += (f" No window of this run has the paper's pattern exactly (the closest has "
                         f"{plural(best, 'episode')} off): fails and goals mix only between the first goal "
                         f"episode ({first_goal}) and the last fail episode ({last_fail}), where {mixed} of "
                         f"{span} episodes reach a goal.")
        fails = eps[eps["outcome"] == "fail"]
        if len(fails):
            ms = f.add(f"{key}_window_fail_m", ", ".join(str(m) for m in fails["m"]),
                       f"{name} reading: m of the window's fail episodes")
            text += (f" Its {len(fails)} fail episodes (the paper's window has 3: af1, af2, af3) have m = {ms} pairs"
                     + (f"; only the last {shown_pairs} of each are drawn." if fails["m"].max() > shown_pairs
                        else "."))
        lines.append(text)
    if len(context):
        parts = []
        for c in context.to_dict("records"):
            key = "qnof" if c["q_normal_on_fail"] else "default"
            n_seeds = f.once("context_seeds", int(c["seeds"]), "seeds searched")
            with_goal = f.add(f"context_{key}_with_goal", int(c["runs with a goal episode"]),
                              f"{c['reading']}: runs with a goal episode in training")
            with_pattern = f.add(f"context_{key}_with_pattern", int(c["runs with the paper's window"]),
                                 f"{c['reading']}: runs with a window of the paper's pattern")
            first = f.add(f"context_{key}_first_seed", c["first such seed"], f"{c['reading']}: the first such seed")
            parts.append(f"{'alternative' if c['q_normal_on_fail'] else 'default'} reading: {with_goal} of "
                         f"{n_seeds} runs have a goal episode in training, {with_pattern} a window with the "
                         "paper's pattern" + (f" (the first: seed {first})" if with_pattern else ""))
        lines.append(f"**Context over seeds 0 … {f['context_seeds'] - 1}:** " + "; ".join(parts) + ".")
    lines.append("The paper's figure may be a schematic rather than a recorded run; ours are recorded runs, "
                 "one seed per reading, as the paper's experiment is a single run.")
    return Verdict("\n\n".join(lines), f.table())


# --- Fig. 4: the learning curve -----------------------------------------------------------

def fig4_learning_curve(per_seed: pd.DataFrame, heads: dict, reward: pd.DataFrame, mechanism: dict,
                        paper: dict, optimum: int, gamma: float, goal_reward: float,
                        reconstruction: bool = True, world_row: str | None = None) -> Verdict:
    """Q-learning and the accelerated algorithm against the paper's single run, the #4 alternative,
    and the "total received reward". ``per_seed``: :func:`aql.analysis.convergence.per_seed` rows
    of every reading (column ``reading``: 'ql', 'aql', 'aql_qnof', optionally
    'aql_qnof_greedy_normal'; ``convergence_episode`` by rule 'stable' and
    ``convergence_episode_first_goal``; ``last_fail_episode``); ``heads``: reading ->
    (:func:`aql.analysis.convergence.headline` row by 'stable', by 'first_goal'); ``reward``:
    one row per reading 'ql', 'aql', 'aql_qnof' (the notebook's reward table); ``mechanism``:
    ``blamed_weight``, ``ql_fail_weight``, ``k_detour``, ``tau_min``; ``reconstruction``: whether
    the map is our reconstruction of Fig. 3 (else a drawn world's, :func:`in_world`); ``world_row``:
    in a drawn world, the reading that runs its own reading of the accelerated algorithm."""
    f = Facts()
    s = {name: per_seed[per_seed["reading"] == name] for name in per_seed["reading"].unique()}
    s_ql, s_aql, s_var = s["ql"], s["aql"], s.get("aql_qnof", per_seed.iloc[:0])
    h_ql, h_aql = heads["ql"][0], heads["aql"][0]
    n_seeds = f.add("seeds", len(s_ql), "seeds per reading")
    ql_paper, aql_paper = paper["ql"], paper["aql"]
    p_ql_ep = f.add("paper_ql_convergence", ql_paper["convergence_episode"], "the paper: Q-learning's episode")
    p_ql_n = f.add("paper_ql_actions", ql_paper["final_greedy_steps"], "the paper: Q-learning's final length")
    p_aql_ep = f.add("paper_aql_convergence", aql_paper["convergence_episode"], "the paper: accelerated episode")
    p_aql_n = f.add("paper_aql_actions", aql_paper["final_greedy_steps"], "the paper: accelerated final length")
    ql_final = f.add("ql_final_median", h_ql["final_median"], "Q-learning: final greedy length, median")
    ql_conv = f.add("ql_convergence_median", h_ql["convergence_median"],
                    "Q-learning: convergence episode (rule stable), median")
    ql_first = f.add("ql_first_goal_median", heads["ql"][1]["convergence_median"],
                     "Q-learning: first episode whose greedy run reaches a goal, median")
    ql_by_paper = f.add("ql_converged_by_paper_episode", int((s_ql["convergence_episode"] <= p_ql_ep).sum()),
                        "Q-learning seeds converged by the paper's episode")
    ql_earliest = f.add("ql_convergence_min", float(s_ql["convergence_episode"].min()),
                        "Q-learning: earliest convergence episode")
    ql_last_fail = f.add("ql_last_fail_median", float(s_ql["last_fail_episode"].median()),
                         "Q-learning: last training episode that fails, median over seeds")
    f.add("ql_last_fail_q1", float(s_ql["last_fail_episode"].quantile(0.25)), "its first quartile")
    f.add("ql_last_fail_q3", float(s_ql["last_fail_episode"].quantile(0.75)), "its third quartile")
    head_ql = (f"the final length {'agrees' if ql_final == p_ql_n else 'differs'}, the convergence episode is "
               f"{'later' if ql_conv > p_ql_ep else 'not later'}")
    text = (f"**Q-learning: {head_ql}.** Over {n_seeds} seeds the final greedy path has median {_f0(ql_final)} "
            f"actions (the paper: {p_ql_n}); the greedy length reaches its final value for good (rule `stable`) "
            f"at median episode {_f0(ql_conv)} (`first_goal`: {_f0(ql_first)}) against the paper's {p_ql_ep}; "
            f"{ql_by_paper} of our {n_seeds} seeds converge by episode {p_ql_ep} (earliest: {_f0(ql_earliest)}). ")
    text += ("The paper's run would be an early draw of ours." if ql_by_paper > 0 else
             "The paper's run is earlier than every one of ours, more than seed-to-seed spread explains. A "
             f"possible cause (a hypothesis, not tested here) is the {'reconstructed ' if reconstruction else ''}map (METHOD.md #1: where the "
             "fail cells lie sets how long the random walk takes to find the goal), or a reading of the protocol "
             "we do not share (#14, #18).")
    text += (f" Its last training episode that ends in a fail state is at median episode {_f0(ql_last_fail)} "
             f"[IQR {_f0(f['ql_last_fail_q1'])}–{_f0(f['ql_last_fail_q3'])}].")
    parts = [text]

    aql_reach = f.add("aql_reach", int(s_aql["reaches_goal"].sum()),
                      "accelerated (default readings): seeds whose final greedy run reaches a goal")
    aql_train0 = f.add("aql_no_training_goal", int((s_aql["training_goals"] == 0).sum()),
                       "accelerated (default readings): seeds with no training episode reaching a goal")
    blamed = f.add("blamed_weight", mechanism["blamed_weight"], "weight a move blamed with pmax keeps in (3)")
    ql_weight = f.add("ql_fail_weight", mechanism["ql_fail_weight"],
                      "weight of Q-learning's fail move after one update, at tau_min")
    tau_min = f.add("tau_min", mechanism["tau_min"], "the last temperature of eq. (6)")
    head_aql = "does not reproduce" if aql_reach == 0 else f"reaches a goal in {aql_reach}/{n_seeds} seeds"
    text = (f"**Accelerated Q-learning, default readings: {head_aql}.** {aql_reach}/{n_seeds} seeds end with a "
            f"greedy run that reaches a goal (the paper: {p_aql_n} actions after episode {p_aql_ep}), and in "
            f"{aql_train0}/{n_seeds} seeds not one training episode reaches a goal. Under METHOD.md #4 (QN not "
            f"updated on a fail move) and #5 (QF at the current τ), a fail value only scales a move's probability "
            f"by 1 − pF ≥ {blamed:.1f}, while Q-learning's learned fail values weigh {ql_weight:.1g} at "
            f"τ = {tau_min:g}. ")
    if aql_reach == 0:
        text += ("On this map the paper's claim that the proposed algorithm converges faster is therefore not "
                 "reproduced under our default readings." + (
                     " Our hypothesis for why: the accelerated agent's walk keeps ending in the fail walls and never "
                     "crosses them to the goal (the Fig. 2 notebook counts where the failed training episodes of one "
                     "run end)." if reconstruction else ""))
    else:
        aql_conv = f.add("aql_convergence_median", h_aql["convergence_median"],
                         "accelerated: convergence episode, median")
        text += f"Its median convergence episode is {_f0(aql_conv)} against Q-learning's {_f0(ql_conv)}."
    parts.append(text)

    if len(s_var):
        h_var = heads["aql_qnof"][0]
        var_reach = f.add("qnof_reach", int(s_var["reaches_goal"].sum()),
                          "#4 alternative: seeds whose final greedy run reaches a goal")
        var_converged = f.add("qnof_converged", int(s_var["convergence_episode"].notna().sum()),
                              "#4 alternative: seeds that converge")
        var_conv = f.add("qnof_convergence_median", h_var["convergence_median"],
                         "#4 alternative: convergence episode, median over every seed (never = later than any)")
        var_conv_converged = f.add("qnof_converged_median", h_var["converged_median"],
                                   "#4 alternative: convergence episode, median over the seeds that converge")
        var_final = f.add("qnof_final_median", h_var["final_median"], "#4 alternative: final length, median")
        var_by_paper = f.add("qnof_converged_by_paper_episode",
                             int((s_var["convergence_episode"] <= p_aql_ep).sum()),
                             "#4 alternative: seeds converged by the paper's accelerated episode")
        var_none = f.add("qnof_no_path", n_seeds - var_reach, "#4 alternative: seeds with no final greedy path")
        faster = (var_conv < ql_conv) if not _nan(var_conv) else False
        text = (f"**With QN also updated on a fail move (METHOD.md #4 alternative)** {var_reach}/{n_seeds} seeds "
                f"reach a goal and {var_converged} converge; over every seed (a seed that never converges counting "
                f"as later than any) the median convergence episode is {_f0(var_conv) if not _nan(var_conv) else 'never'}, "
                f"{'earlier than' if faster else 'not earlier than'} Q-learning's median {_f0(ql_conv)} (over the "
                f"{var_converged} that converge alone: {_f0(var_conv_converged)}, with a median final length of "
                f"{_f0(var_final)} actions), and "
                f"{var_by_paper} seeds converge by the paper's episode {p_aql_ep}, and {var_none} end "
                "with no greedy path at all" + (", where every Q-learning seed has one." if s_ql["reaches_goal"].all()
                                                 else "."))
        gn = s.get("aql_qnof_greedy_normal")
        if gn is not None and len(gn):
            n_gn = f.add("greedy_normal_seeds", len(gn), "seeds run with the greedy run over QN (#10 alternative)")
            gn_qt = f.add("greedy_normal_seeds_qt_reach",
                          int(s_var[s_var["seed"].isin(gn["seed"])]["reaches_goal"].sum()),
                          "of those seeds, final greedy runs over QT that reach a goal")
            gn_reach = f.add("greedy_normal_seeds_qn_reach", int(gn["reaches_goal"].sum()),
                             "of those seeds, final greedy runs over QN that reach a goal")
            k_detour = f.add("k_detour", mechanism["k_detour"],
                             "distance to goal beyond which QF at tau_min outweighs a 2-action detour")
            text += (f" On the first {n_gn} seeds, whose training is identical, the greedy run over QT reaches a goal "
                     f"in {gn_qt} and the greedy run over QN in {gn_reach}")
            text += (f": the learned QN holds a path more often than QT does; what the QT run adds is QF, which at "
                     f"τ = {tau_min:g} outweighs a 2-action detour more than {k_detour} actions from the goal, a likely "
                     "cause of its misses (a hypothesis, not checked state by state)." if gn_reach > gn_qt else ".")
        parts.append(text)
    if world_row is not None and world_row not in ("ql", "aql", "aql_qnof"):
        parts.append(_world_row_text(f, world_row, heads[world_row][0], s[world_row], n_seeds, aql_paper))

    r = reward.set_index("reading")
    v = {}
    for name in [n for n in ("ql", "aql_qnof") if n in r.index]:
        row = r.loc[name]
        v[name] = {k: f.add(f"reward_{name}_{k}", row[c], f"{name}: {m}") for k, c, m in (
            ("paper", "paper reward", "the paper's 'total received reward'"),
            ("length", "paper length", "the paper's final length"),
            ("formula", "settled sum at paper length", "sum of 100 gamma^k along a settled path of that length"),
            ("n_fit", "n fitting the paper", "n with 1000 (1 - gamma^n) = the paper's number"),
            ("seeds", "seeds at paper length", "seeds whose final path has the paper's length"),
            ("qn_median", "sum QN, median (those)", "sum of QN along the final path, median over those seeds"),
            ("qn_max", "sum QN, max (those)", "its largest value"),
            ("qt_median", "sum QT, median (those)", "sum of QT along the final path, median over those seeds"))}
    if "aql_qnof" in v:
        a, b = v["ql"], v["aql_qnof"]
        above_formula = all(x["paper"] > x["formula"] for x in (a, b))
        above_seeds = all(x["paper"] > x["qn_max"] for x in (a, b))  # False if NaN
        same_order = (a["formula"] > b["formula"]) == (a["paper"] > b["paper"])
        gap_ql = f.add("reward_gap_ql", abs(a["paper"] - a["formula"]), "|paper - formula|, Q-learning")
        gap_var = f.add("reward_gap_qnof", abs(b["paper"] - b["formula"]), "|paper - formula|, accelerated")
        f.add("goal_reward", goal_reward, "the goal reward")
        f.add("gamma", gamma, "discount rate of eq. (1)")

        def f1(x):
            return "-" if _nan(x) else f"{x:.1f}"

        text = (f"**\"Total received reward\".** Q-learning: {int(a['seeds'])} seeds end at the paper's "
                f"{int(a['length'])} actions, with a median sum of QN along the final path of {f1(a['qn_median'])} "
                f"(settled-path sum: {a['formula']:.1f}; paper: {a['paper']}). Accelerated (#4 alt."
                + (", of the readings whose greedy run follows QT the one that reaches a goal" if aql_reach == 0
                   and len(s_var) and f["qnof_reach"] > 0 else "")
                + f"): {int(b['seeds'])} seeds end at {int(b['length'])} actions, sum of QN {f1(b['qn_median'])}, of "
                f"QT {f1(b['qt_median'])} (settled-path sum: {b['formula']:.1f}; paper: {b['paper']}). The hypothesis "
                "of METHOD.md #13 gets the size of the paper's numbers"
                + (" and their order (the shorter path, the smaller sum)" if same_order else " but not their order")
                + f" to within {gap_ql:.1f} and {gap_var:.1f}")
        if above_formula:
            text += (", but not their exact values: both lie above the settled-path sum of the stated length (they "
                     f"fit n = {a['n_fit']:.2f} and {b['n_fit']:.2f} actions)"
                     + (f" and above every sum our seeds give at those lengths (max {f1(a['qn_max'])} and "
                        f"{f1(b['qn_max'])})" if above_seeds else "") + ". ")
        else:
            text += ". "
        if int(b["length"]) == optimum and b["paper"] > b["formula"]:
            text += (f"Since {int(b['length'])} actions is a shortest path on this map, {b['formula']:.1f} is a "
                     f"strict ceiling there: {b['paper']} cannot be a sum of QN (nor of QT, which is lower) along it "
                     f"with γ = {gamma:g} and a goal reward of {goal_reward:g}.")
        parts.append(text)
    return Verdict("\n\n".join(parts), f.table())


# --- Fig. 1: the block diagram ------------------------------------------------------------

def fig1_block_diagram(n_boxes: int, equations_drawn: list[int], n_functions: int, not_reached: list[str],
                       not_drawn: list[str], fail_test: str, demo: pd.DataFrame, demo_gap: float,
                       config) -> Verdict:
    """The diagram against the text and the code, and what it implies on numbers. ``demo``: the
    notebook's table of (3) for one state (columns algorithm 'aql'/'ql', tau, action, q_normal,
    probability); ``demo_gap`` the largest |p - (1 - pF) / sum(1 - pF)| of the accelerated rows;
    ``fail_test`` the test the loop reads for the diamond."""
    f = Facts()
    boxes = f.add("boxes", n_boxes, "blocks of the diagram")
    drawn = f.add("equations_drawn", ", ".join(map(str, equations_drawn)), "equations drawn, each in its block")
    functions = f.add("functions", n_functions, "aql names the diagram gives, every one resolved")
    missing = f.add("not_reached", len(not_reached), "of them not reached from the loop")
    omitted = f.add("equations_not_drawn", ", ".join(not_drawn) or "none",
                    "equation functions the loop calls that the diagram leaves out")
    taus = sorted(demo["tau"].unique(), reverse=True)
    hi, lo = taus[0], taus[-1]
    first = demo[demo["action"] == 1].set_index(["algorithm", "tau"])["probability"]
    aql_lo = f.add("aql_p_fail_move_tau_low", first["aql", lo],
                   "accelerated: probability of the blamed move, lowest tau")
    aql_hi = f.add("aql_p_fail_move_tau_high", first["aql", hi], "accelerated: the same, highest tau")
    ql_lo = f.add("ql_p_fail_move_tau_low", first["ql", lo], "Q-learning: probability of the fail move, lowest tau")
    ql_hi = f.add("ql_p_fail_move_tau_high", first["ql", hi], "Q-learning: the same, highest tau")
    unblamed = f.add("aql_p_unblamed_tau_low", float(demo[(demo["algorithm"] == "aql") & (demo["tau"] == lo)
                                                        & (demo["action"] == 2)]["probability"].iloc[0]),
                     "accelerated: probability of an unblamed move, lowest tau")
    q_after = f.add("ql_q_after_fail",
                    float(demo[(demo["algorithm"] == "ql") & (demo["action"] == 1)]["q_normal"].iloc[0]),
                    "Q-learning's QN of the fail move after one update of eq. (1)")
    gap = f.add("demo_gap", demo_gap, "largest |p(s,a) - (1 - pF)/sum(1 - pF)|, accelerated")
    f.add("taus", ", ".join(f"{t:g}" for t in taus), "temperatures of the demonstration")
    f.add("tau_high", hi, "the highest")
    f.add("tau_low", lo, "the lowest")
    p_max = f.add("p_max", config.p_max, "pmax of eq. (5)")
    text = (f"**Drawn from the text, not compared with the figure.** The paper's Fig. 1 is lost, so this diagram "
            f"cannot be checked against it; it follows the text and Table II: {boxes} blocks, equations {drawn} "
            "each in its block, the fail branch (l by (4), pF by (5), QF by (2)) against the normal branch (QN by "
            "(1)), both feeding QT = QN + QF into the Boltzmann choice (3) at τ by (6). **Agrees with the code:** "
            f"all {functions} names resolve, and every one is called from `aql.learners.protocol.run_protocol` "
            f"or, for the world's arrays, read by its loop (neither: {missing}); the fail test is the loop's own "
            f"`{fail_test}`; the loop calls no equation the diagram leaves out ({omitted}). **What the diagram implies, on numbers:** with QN equal, (3) weighs "
            f"actions by 1 − pF at every τ (largest deviation {gap:.0e} at τ = {f['taus']}): a move blamed with "
            f"pmax = {p_max:g} is still chosen with probability {aql_lo:.3f} at τ = {lo:g} (an unblamed one: "
            f"{unblamed:.3f}), where Q-learning, after the same failure (QN = {q_after:g}), chooses it with "
            f"probability {ql_lo:.1e}. Early, at τ = {hi:g}, the fail value shuns the move "
            + ("more" if aql_hi < ql_hi else "less") + f" than Q-learning does ({aql_hi:.3f} against {ql_hi:.3f}); "
            f"late, at τ = {lo:g}, " + ("less" if aql_lo > ql_lo else "more")
            + f" ({aql_lo:.3f} against {ql_lo:.1e}). Under readings #4 (no QN update on a fail move) and #5 (QF at "
            "the current τ) this scaling is all the fail branch does to the choice. Whether it is what keeps the "
            "accelerated agent from the goal on our map is a hypothesis this notebook does not test (Fig. 4 and "
            "Fig. 2 show what happens there).")
    return Verdict(text, f.table())


# --- Tables I and II ----------------------------------------------------------------------

def table1_2_algorithms(algorithm: pd.DataFrame, ql_max_p_fail: float, ql_ok: bool, eq4: pd.DataFrame,
                        eq5: pd.DataFrame, eq5_gap: float, check: pd.DataFrame, seed: int,
                        check_episodes: int, ratio_gap: float, q_after_fail: float, tau_cross: float,
                        episode_cross: int, config) -> Verdict:
    """The code against Tables I and II (``algorithm``, :func:`aql.analysis.algorithm_tables.algorithm_table`),
    eqs. (4) and (5) worked out (``eq4``, ``eq5``) and checked in runs (``check``,
    :func:`aql.analysis.algorithm_tables.check_blame` of the notebook's runs), and what eq. (2) does to (3)."""
    f = Facts()
    c, p_min, p_max = config.c, config.p_min, config.p_max
    lines_1 = f.add("table_I_lines", int((algorithm["table_I"] != "").sum()), "lines of Table I")
    lines_2 = f.add("table_II_lines", int((algorithm["table_II"] != "").sum()), "lines of Table II")
    only_2 = algorithm[(algorithm["table_I"] == "") & (algorithm["table_II"] != "")]
    only_aql = algorithm[(algorithm["table_I"] == "") & (algorithm["table_II"] == "")]
    unwritten = [note.removeprefix("not in the pseudo code: ") for note in only_aql["note"]]
    f.add("table_II_only_lines", len(only_2), "lines of Table II alone")
    f.add("table_II_only", "; ".join(only_2["table_II"]), "which")
    n_extra = f.add("loop_only", len(only_aql), "things the loop does that neither table writes down")
    readings_named = f.add("loop_only_readings", sum("#" in note for note in unwritten),
                           "of them, following a reading of METHOD.md")
    files = sorted({w.split(":")[0] for w in algorithm["aql_where"] for w in w.split("; ")})
    where = f.add("files", ", ".join(files), "the files the code column is read from")
    p_ql = f.add("ql_max_p_fail", ql_max_p_fail, "largest pF of a Q-learning run")
    text = (f"**Tables I and II are carried out line by line.** Every one of the {lines_1} lines of Table I and "
            f"{lines_2} of Table II was found in {', '.join(f'`{x}`' for x in where.split(', '))} (anchors read from "
            f"the source just now); the {len(only_2)} Table II-only lines ("
            + "; ".join(f"“{line}”" for line in only_2["table_II"])
            + ") are what the flag `accelerated` switches off"
            + (f", and a Q-learning run then gives no pair a pF (largest pF {p_ql:g}): QT = QN, Table I."
               if ql_ok else f"; **but** the Q-learning run gave a pair a pF (largest {p_ql:g}): not Table I.")
            + f" The table also shows {n_extra} things the loop does that neither table writes down (its "
            f"bookkeeping of counts and records aside; {readings_named} of them follow a reading of METHOD.md, "
            "the #n, not the paper's text):\n\n"
            + "\n".join(f"- {note[0].upper() + note[1:]}." for note in unwritten) + "\n\n")
    f.add("c", c, "the constant c of eq. (4)")
    max_m = f.add("max_m", int(eq4["m"].max()), "eq. (4) tabulated for m = 1 .. this")
    eq4_c = eq4[eq4["c"] == c]
    l_values = f.add("l_values", ", ".join(str(v) for v in sorted(eq4_c["l"].unique())),
                     f"l of eq. (4) for c = {c}")
    max_l = f.add("max_l", int(eq4_c["l"].max()), f"largest l for c = {c}")
    first_ok = bool((eq4["first_blamed"] >= 1).all())
    memory = f.add("memory_pairs", 2 * c + 1, "pairs the loop keeps: l + 1 at most, l = 2c")
    text += (f"**Eq. (4), c = {c}:** l takes the values {l_values} for m = 1…{max_m}; its largest value is "
             + (f"{max_l} = 2c, as the paper says (\"the maximum number of l is 2c\")" if max_l == 2 * c
                else f"{max_l}, below 2c = {2 * c} only because m stops at {max_m} here")
             + (", and m − l ≥ 1 in every row, so the blame never reaches before the episode's first pair. "
                if first_ok else ", but m − l < 1 in some row: the blame would reach before the episode's first "
                "pair. ")
             + f"**Where we differ from the text:** with our reading #8, (5) is applied to the l + 1 pairs "
             f"m − l … m (up to {memory}), so the loop keeps {memory} pairs, not the \"2c of memory\" the paper "
             "states; the paper's count fits the alternative `blamed_pairs='l'`, which never reaches pmin.\n\n")
    ramps = eq5[eq5["l"] > 0].groupby("l")["p_fail"].agg(["first", "last"])
    ends_ok = bool(np.allclose(ramps["first"], p_min) and np.allclose(ramps["last"], p_max))
    f.add("p_min", p_min, "pmin of eq. (5)")
    f.add("p_max", p_max, "pmax of eq. (5)")
    gap5 = f.add("eq5_gap", eq5_gap, "largest |aql - numpy| of eq. (5)")
    fails = check[check["outcome"] == "fail"]
    loop_ok = bool(check["steps_match"].all() and (check["max_p_gap"] < 1e-12).all())
    f.add("seed", seed, "the run checked")
    f.add("check_episodes", check_episodes, "its first episodes recorded")
    n_fails = f.add("checked_fail_episodes", len(fails), "fail episodes checked")
    n_checked = f.add("checked_episodes", len(check), "episodes checked")
    l_checked = f.add("checked_l", ", ".join(str(v) for v in sorted(fails["l"].unique())), "l in them")
    text += ("**Eq. (5):** "
             + (f"every ramp runs from pmin = {p_min:g} at i = m − l to pmax = {p_max:g} at i = m" if ends_ok
                else f"**not** every ramp runs from pmin = {p_min:g} to pmax = {p_max:g}")
             + f", agreeing with numpy to {gap5:.0e}. In runs of the loop (seed {seed}, first {check_episodes} "
             "episodes, the paper's map and a 4 × 4 test map), "
             + (f"all {n_fails} fail episodes, with l in {l_checked}, blamed exactly pairs m − l … m with those "
                "values, and no other episode blamed anything.\n\n" if loop_ok else
                f"**not** every one of the {n_checked} episodes blamed as eqs. (4)–(5) say (see the check "
                "table).\n\n"))
    gap2 = f.add("eq2_ratio_gap", ratio_gap, "largest |exp(QF/tau) - (1 - pF)|")
    q_fail_move = f.add("ql_q_after_fail", q_after_fail, "Q-learning's QN of a fail move after one update")
    w_hi = f.add("ql_weight_tau_max", math.exp(q_after_fail / config.tau_max), "its weight exp(QN/tau) at tau_max")
    w_lo = f.add("ql_weight_tau_min", math.exp(q_after_fail / config.tau_min), "its weight at tau_min")
    tau_max = f.add("tau_max", config.tau_max, "tau_max of eq. (6)")
    tau_min = f.add("tau_min", config.tau_min, "tau_min of eq. (6)")
    keep = f.add("one_minus_pmax", 1 - p_max, "weight a move blamed with pmax keeps")
    text += (f"**Eq. (2):** exp(QF/τ) = 1 − pF at every τ (to {gap2:.0e}), so in (3) a move blamed with pmax "
             f"keeps {keep:.2g} of its weight whatever τ; Q-learning's {q_fail_move:g} after one failure weighs "
             f"{w_hi:.2f} at τ = {tau_max:g} but {w_lo:.0e} at τ = {tau_min:g}")
    if tau_min < tau_cross <= tau_max:
        cross = f.add("tau_cross", tau_cross, "tau below which Q-learning's fail move weighs less than 1 - pmax")
        ep = f.add("episode_cross", episode_cross, "the first episode at such a tau")
        text += (f", less than the accelerated agent's {keep:.2g} below τ = {cross:.1f} (episode {ep} on). The "
                 "paper claims the fail value makes the agent avoid fail states sooner; with readings #4 and #5, "
                 "late in training, it makes a known fail move *more* likely than Q-learning's learned value "
                 "does. Whether that is what keeps the accelerated agent from the goal on our map is a hypothesis "
                 "this notebook does not test (Fig. 4 shows what happens on the map)")
    else:
        text += (f"; over the schedule's τ = {tau_min:g} … {tau_max:g} it never weighs less than the accelerated "
                 f"agent's {keep:.2g}")
    text += "; the pseudo code alone cannot say which reading the authors ran."
    return Verdict(text, f.table())
