"""The stochastic notebook's verdict, and the favoured reading's paragraph, from its tables
(:mod:`aql.analysis.stochastic` computes them)."""

from __future__ import annotations

import math

import pandas as pd

from ..analysis.facts import Facts, Verdict
from ..analysis.stochastic import IN_USE, NEVER_REACHES, smoothed_sd, trend
from .formatting import listing, plural


def _world_text(slip: float, model: str) -> str:
    return "p = 0" if slip == 0.0 else f"{model} p = {slip:g}"


def _key(text: str) -> str:
    return "".join(c if c.isalnum() else "_" for c in text.lower()).strip("_").replace("__", "_")


def favoured_verdict(acceleration_table: pd.DataFrame, convergence: pd.DataFrame, maps, worlds,
                     reading: str, default: str, paper_map: str, margin: float = 0.0):
    """The verdict's part on the reading the inference favours (``reading``), from the study
    ``data/sweeps/stochastic_favoured.yaml``: where the accelerated algorithm under it is ahead of
    Q-learning on the same seeds (:func:`aql.analysis.stochastic.acceleration`'s ``better``), against the accelerated
    algorithm under ``default``; and the same in the paper's most probable world, ``paper_map``
    under ``reading``. Returns (paragraphs, :class:`aql.analysis.facts.Facts`)."""
    f = Facts()
    noisy = [w for w in worlds if w[0] > 0.0]
    n_cells = f.add("favoured|noisy_cells", len(maps) * len(noisy), "map-world cells with slips of that study")
    counts = {}
    for name in (reading, default):
        k = "favoured" if name == reading else "default"
        a = acceleration_table[acceleration_table["reading"] == name]
        det, rest = a[a["slip"] == 0.0], a[a["slip"] > 0.0]
        counts[k] = {
            "p0_aql": f.add(f"favoured|{k}|p0_aql_maps", listing(det[det["better"] == "aql"]["map"].tolist()),
                            f"{name}: maps where aql is ahead at p = 0"),
            "p0_aql_n": f.add(f"favoured|{k}|p0_aql_count", int((det["better"] == "aql").sum()),
                              f"{name}: how many"),
            "aql": f.add(f"favoured|{k}|noisy_aql", int((rest["better"] == "aql").sum()),
                         f"{name}: noisy cells where aql is ahead"),
            "ql": f.add(f"favoured|{k}|noisy_ql", int((rest["better"] == "ql").sum()),
                        f"{name}: noisy cells where ql is ahead"),
        }
    fav, dflt = counts["favoured"], counts["default"]
    lines = [f"**Under the reading the inference favours** ({reading}; data/sweeps/stochastic_favoured.yaml, "
             f"{len(maps)} maps): at p = 0 the accelerated algorithm is ahead on {fav['p0_aql_n']} of {len(maps)} "
             f"maps ({fav['p0_aql']}); with slips it is ahead in {fav['aql']} of the {n_cells} cells and "
             f"Q-learning in {fav['ql']}. Under the default readings, on the same maps and seeds: "
             f"{dflt['p0_aql_n']} of {len(maps)} at p = 0; with slips {dflt['aql']} and {dflt['ql']}."]
    here = acceleration_table[(acceleration_table["reading"] == reading) & (acceleration_table["map"] == paper_map)]
    conv = convergence[(convergence["reading"] == reading) & (convergence["map"] == paper_map)]
    if len(here):
        bits = []
        for p, model in worlds:
            row = here[(here["slip"] == p) & (here["slip_model"] == model)]
            if not len(row):
                continue
            row = row.iloc[0]
            key = f"favoured|paper_world|{_key(_world_text(p, model))}"
            d = f.add(f"{key}|difference", round(float(row["difference"]), 3),
                      f"{paper_map}, {reading}, {_world_text(p, model)}: aql - ql mean success share")
            low = f.add(f"{key}|low", round(float(row["low"]), 3), "its bootstrap interval, low")
            high = f.add(f"{key}|high", round(float(row["high"]), 3), "high")
            better = f.add(f"{key}|better", row["better"], "who is ahead ('neither': not surely, or by less than the margin)")
            medians = {}
            for alg in ("ql", "aql"):
                m = conv[(conv["slip"] == p) & (conv["slip_model"] == model) & (conv["algorithm"] == alg)]
                medians[alg] = f.add(f"{key}|{alg}_convergence_median",
                                     float(m["convergence_median"].iloc[0]) if len(m) else float("nan"),
                                     f"{alg}'s median convergence episode (#21; NaN: the median run never converges)")
            med = ", ".join(f"{'Q-learning' if alg == 'ql' else 'accelerated'} "
                            + ("never" if math.isnan(v) else f"{v:.0f}") for alg, v in medians.items())
            who = {"aql": "accelerated ahead", "ql": "Q-learning ahead", "neither": "neither surely ahead"}[better]
            bits.append(f"{_world_text(p, model)}: {d:+.3f} [{low:+.3f}, {high:+.3f}], {who}; median "
                        f"convergence {med}")
        rest = here[here["slip"] > 0.0]
        kept = f.add("favoured|paper_world|noisy_aql", int((rest["better"] == "aql").sum()),
                     f"{paper_map}, {reading}: noisy worlds where aql is ahead")
        lost = f.add("favoured|paper_world|noisy_ql", int((rest["better"] == "ql").sum()),
                     f"{paper_map}, {reading}: noisy worlds where ql is ahead")
        ahead0 = bool((here[here["slip"] == 0.0]["better"] == "aql").any())
        answer = f.add("favoured|paper_world|answer", (
            "there is no acceleration to survive" if not ahead0 else
            "it survives in every world with slips" if kept == len(rest) else
            "it survives in most worlds with slips" if 2 * kept > len(rest) else
            "it survives in fewer than half of the worlds with slips" if kept else "it does not survive"),
            "does the acceleration survive noise in the paper's most probable world")
        lines.append(f"**In the paper's most probable world** ({paper_map} under {reading}), {answer}: ahead in "
                     f"{kept} of its {len(rest)} worlds with slips, behind in {lost}. Paired difference in mean "
                     f"greedy success share (accelerated minus Q-learning, margin {margin:g}) and median "
                     "convergence episodes (METHOD.md #21): " + "; ".join(bits) + ".")
    return lines, f


def verdict(acceleration_table: pd.DataFrame, convergence: pd.DataFrame, references: pd.DataFrame,
            oscillation: pd.DataFrame, maps, worlds, main_readings, alpha_readings, default: str,
            rollouts: int, late: int, episodes: int, margin: float = 0.0,
            example: pd.DataFrame | None = None):
    """The notebook's verdict (:class:`aql.analysis.facts.Verdict`): does the acceleration
    survive noise, under which readings; what the worlds allow; and the paper's remark on alpha.
    ``example``: per algorithm, alpha and world, the late lowest, highest and last QN(394,1) of one
    seed (columns late_min, late_max, last, seed), quoted for Q-learning in the first world with
    slips it has. Every number the text quotes is in its facts table."""
    from ..runs.records import SUCCESS_THRESHOLD
    f = Facts()
    noisy = [w for w in worlds if w[0] > 0.0]
    f.add("maps", len(maps), "maps of the study")
    f.add("noisy_worlds", len(noisy), "worlds with slips per map (slip models x slip probabilities)")
    f.add("noisy_cells", len(maps) * len(noisy), "map-world cells with slips")
    f.add("rollouts", rollouts, "greedy runs from S after each episode (K)")
    f.add("late", late, "episodes of the late window")
    f.add("episodes", episodes, "episodes per run")
    f.add("margin", margin, "smallest paired difference in mean success share that counts as ahead")
    threshold = f.add("threshold", SUCCESS_THRESHOLD, "success share of METHOD.md #21's convergence")
    lines = []

    # what the worlds allow
    ref = references[references["slip"] > 0.0]
    ceiling_below = f.add("ceiling_below_threshold", int((ref["best_success"] < threshold).sum()),
                          "noisy cells where no policy reaches a goal with probability >= the threshold")
    q_fails = ref[ref["q_star_success"] < NEVER_REACHES]
    f.add("q_star_never", len(q_fails), f"noisy cells where the greedy policy over Q* reaches a goal "
          f"with probability below {NEVER_REACHES}")
    f.add("q_star_never_limit", NEVER_REACHES, "the limit of q_star_never")
    rec = references[(references["map"] == maps[0]) & (references["slip"] > 0.0)]
    rec_fails = rec[rec["q_star_success"] < NEVER_REACHES]
    f.add("q_star_never_reconstruction", listing([_world_text(p, m) for p, m in
                                                 zip(rec_fails["slip"], rec_fails["slip_model"])]),
          f"worlds of {maps[0]} where the greedy policy over Q* reaches a goal with probability below the limit")
    f.add("best_success_reconstruction_min", round(float(rec["best_success"].min()), 3),
          f"lowest best success probability over the noisy worlds of {maps[0]}")
    lines.append(
        f"**What the worlds allow.** In {ceiling_below} of the {f['noisy_cells']} map-world cells with "
        f"slips no policy at all reaches a goal with a probability of {threshold:g} or more (on {maps[0]} the best "
        f"falls to {f['best_success_reconstruction_min']:.3f}), so METHOD.md #21's rule cannot call a "
        f"run converged there. In {f['q_star_never']} cells even the greedy policy over the optimal Q "
        f"values of the paper's rewards with gamma = 0.9 reaches a goal with probability below "
        f"{NEVER_REACHES:g} (on {maps[0]}: {f['q_star_never_reconstruction']}): a long way past fail "
        "cells that may slip into them is worth less there than never arriving, so a learner that "
        "found the optimal Q values would stop reaching the goal. A falling success curve in those "
        "cells is what the task asks for, not a failure of either algorithm.")

    # the acceleration, reading by reading
    summary = []
    for reading in list(main_readings) + list(alpha_readings):
        k = _key(reading)
        a = acceleration_table[acceleration_table["reading"] == reading]
        det = a[a["slip"] == 0.0]
        ahead_maps = det[det["better"] == "aql"]["map"].tolist()
        behind_maps = det[det["better"] == "ql"]["map"].tolist()
        f.add(f"{k}_p0_aql_maps", len(ahead_maps), f"{reading}: maps where aql is ahead at p = 0")
        f.add(f"{k}_p0_aql_map_names", listing(ahead_maps), f"{reading}: those maps")
        f.add(f"{k}_p0_ql_maps", len(behind_maps), f"{reading}: maps where ql is ahead at p = 0")
        f.add(f"{k}_p0_ql_map_names", listing(behind_maps), f"{reading}: those maps")
        rest = a[a["slip"] > 0.0]
        ahead = f.add(f"{k}_noisy_aql", int((rest["better"] == "aql").sum()),
                      f"{reading}: noisy cells where aql is ahead")
        behind = f.add(f"{k}_noisy_ql", int((rest["better"] == "ql").sum()),
                       f"{reading}: noisy cells where ql is ahead")
        neither = f.add(f"{k}_noisy_neither", int((rest["better"] == "neither").sum()),
                        f"{reading}: noisy cells where neither is surely ahead")
        kept = rest[rest["map"].isin(ahead_maps)]
        survive = f.add(f"{k}_survive", int((kept["better"] == "aql").sum()),
                        f"{reading}: noisy cells of the maps where aql is ahead at p = 0 where it stays ahead")
        survive_of = f.add(f"{k}_survive_of", len(kept), f"{reading}: noisy cells of those maps")
        r0 = det[det["map"] == maps[0]]
        d0 = f.add(f"{k}_reconstruction_p0_difference", round(float(r0["difference"].iloc[0]), 3),
                   f"{reading}: aql - ql mean success share over the episodes, {maps[0]}, p = 0")
        rec_rest = rest[rest["map"] == maps[0]]
        rec_ahead = f.add(f"{k}_reconstruction_noisy_aql", int((rec_rest["better"] == "aql").sum()),
                          f"{reading}: noisy worlds of {maps[0]} where aql is ahead")
        rec_behind = f.add(f"{k}_reconstruction_noisy_ql", int((rec_rest["better"] == "ql").sum()),
                           f"{reading}: noisy worlds of {maps[0]} where ql is ahead")
        c = convergence[(convergence["reading"] == reading) & (convergence["slip"] > 0.0)]
        share = {alg: f.add(f"{k}_noisy_share_converged_{alg}",
                            round(float(c[c["algorithm"] == alg]["share_converged"].mean()), 3),
                            f"{reading}: share of {alg}'s runs converging (#21), mean over noisy cells")
                 for alg in ("ql", "aql")}
        if not ahead_maps:
            answer = "there is no acceleration to survive"
        elif survive * 2 > survive_of:
            answer = "it survives in most worlds"
        elif survive > 0:
            answer = "it survives in fewer than half of the worlds"
        else:
            answer = "it does not survive"
        f.add(f"{k}_answer", answer, f"{reading}: the answer")
        by_slip = {p: int(((rest["slip"] == p) & (rest["better"] == "aql")).sum())
                   for p in sorted(rest["slip"].unique())}
        f.add(f"{k}_noisy_aql_by_slip", ", ".join(f"p = {p:g}: {n}" for p, n in by_slip.items()),
              f"{reading}: noisy cells where aql is ahead, by slip probability (both models, every map)")
        both = rest.dropna(subset=["ql_convergence_median", "aql_convergence_median"]) \
            if "ql_convergence_median" in rest else rest.iloc[:0]
        f.add(f"{k}_both_converge", len(both), f"{reading}: noisy cells where the median run of both "
              "algorithms converges (#21)")
        f.add(f"{k}_both_converge_aql_earlier",
              int((both["aql_convergence_median"] < both["ql_convergence_median"]).sum()) if len(both) else 0,
              f"{reading}: of those, cells where aql's median convergence episode is earlier")
        c_rec = c[c["map"] == maps[0]]
        best_late = {alg: f.add(f"{k}_reconstruction_noisy_late_max_{alg}",
                                round(float(c_rec[c_rec["algorithm"] == alg]["late_success"].max()), 3),
                                f"{reading}: largest late success share of {alg} over the noisy worlds of {maps[0]}")
                     for alg in ("ql", "aql")}
        summary.append((reading, answer))
        text = (f"**{reading}: {answer}.** At p = 0 the accelerated algorithm is ahead (mean greedy "
                f"success share over the {episodes} episodes, paired by seed: the bootstrap interval of "
                f"the difference excludes 0 and the difference is at least {margin:g}) on "
                f"{len(ahead_maps)} of {len(maps)} maps ({f[f'{k}_p0_aql_map_names']}), "
                f"Q-learning on {len(behind_maps)} ({f[f'{k}_p0_ql_map_names']}). With slips the "
                f"accelerated algorithm is ahead in {ahead} of the {f['noisy_cells']} cells, Q-learning "
                f"in {behind}, neither in {neither}")
        text += (f"; of the {survive_of} noisy cells of the maps where it led at p = 0 it still leads "
                 f"in {survive}." if ahead_maps else ".")
        if ahead:
            text += f" The cells where it leads, by slip probability: {f[f'{k}_noisy_aql_by_slip']}."
        text += (f" On {maps[0]} the difference at p = 0 is {d0:+.3f}; with slips the accelerated "
                 f"algorithm leads in {rec_ahead} of its {len(noisy)} worlds and trails in "
                 f"{rec_behind}; its late success share (the last {late} episodes) is at most "
                 f"{best_late['ql']:.3f} for Q-learning and {best_late['aql']:.3f} for the accelerated algorithm "
                 f"there. Runs converging by #21 (share at or above {threshold:g} to the end), "
                 f"mean over the noisy cells: Q-learning {share['ql']:.3f}, accelerated {share['aql']:.3f}")
        n_both = f[f"{k}_both_converge"]
        text += (f"; in the {plural(n_both, 'noisy cell')} where the median run of both converges, the "
                 f"accelerated algorithm's median convergence episode is the earlier in "
                 f"{f[f'{k}_both_converge_aql_earlier']}." if n_both else
                 "; in no noisy cell does the median run of both converge.")
        lines.append(text)

    short = "; ".join(f"{reading}: {answer}" for reading, answer in summary[:len(main_readings)])
    rec_late = convergence[(convergence["map"] == maps[0]) & (convergence["slip"] > 0.0)
                           & convergence["reading"].isin(list(main_readings))]
    top = rec_late.loc[rec_late["late_success"].idxmax()]
    f.add("reconstruction_noisy_late_max", round(float(top["late_success"]), 3),
          f"largest late success share over the noisy worlds of {maps[0]}, the main readings and both algorithms")
    f.add("reconstruction_noisy_late_max_where",
          f"{'Q-learning' if top['algorithm'] == 'ql' else 'the accelerated algorithm'}, {top['reading']}, "
          f"{_world_text(top['slip'], top['slip_model'])}", "where it is reached")
    top_share = f["reconstruction_noisy_late_max"]
    lead = (f"On {maps[0]} no learner reaches the goal in even half of its late greedy runs once moves "
            f"slip" if top_share < 0.5 else f"On {maps[0]}, once moves slip")
    lines.insert(0, f"**Does the acceleration survive noise?** Judged by the paired mean greedy success "
                    f"share over the episodes, at the paper's alpha: {short}. {lead}: the largest late "
                    f"success share there, over these readings and both algorithms, is {top_share:.3f} "
                    f"({f['reconstruction_noisy_late_max_where']}). The paragraphs below give the counts.")

    # the learning rate
    alphas = sorted(oscillation["alpha"].unique())
    lo, hi = alphas[0], alphas[-1]
    f.add("alphas", ", ".join(f"{a:g}" for a in alphas), "learning rates compared")
    f.add("in_use_share", IN_USE, "share of late episodes in which QN(394,1) must change, at every "
          "alpha, for a cell to count for the Q values")
    f.add("policy_success_floor", NEVER_REACHES, "late success share a cell needs at every alpha "
          "to count for the policy")

    def by_cell(o):
        for _, group in o[o["slip"] > 0.0].groupby(["map", "slip", "slip_model"], sort=False):
            group = group.sort_values("alpha")
            if len(group) == len(alphas):
                yield group

    def count(cells, measure, direction="rises"):
        return sum(trend(list(g[measure])) == direction for g in cells)

    def span(values, digits=1):
        values = [float(v) for v in values]
        if not values:
            return "-"
        low, high = f"{min(values):.{digits}f}", f"{max(values):.{digits}f}"
        return low if low == high else f"{low}-{high}"

    o_ql = oscillation[oscillation["algorithm"] == "ql"]
    spread = o_ql[o_ql["slip"] > 0.0].drop_duplicates(["map", "slip", "slip_model"])
    scattered = spread[spread["p_fail"] > 0.0]
    f.add("scatter_cells", len(scattered), "noisy cells where the move (394,1) can slip into a fail state")
    f.add("scatter_cell_maps", listing(list(dict.fromkeys(scattered["map"]))), "their maps")
    f.add("target_sd_scattered", span(scattered["target_sd"]), "spread of the target in those cells")
    f.add("target_sd_others", span(spread[spread["p_fail"] == 0.0]["target_sd"]),
          "spread of the target in the other noisy cells")
    sigma = float(scattered["target_sd"].min()) if len(scattered) else float("nan")
    for alpha in (lo, hi):
        f.add(f"sd_expected_alpha_{alpha:g}", round(smoothed_sd(sigma, alpha), 1),
              f"sd QN settles to at alpha {alpha:g} with the smallest of those spreads")
    for algorithm in ("ql", "aql"):
        o = oscillation[oscillation["algorithm"] == algorithm]
        f.add(f"{algorithm}_p0_movement_max", float(o[o["slip"] == 0.0]["movement"].max()),
              f"{algorithm}: largest late movement of QN(394,1) at p = 0 over maps and alphas")
        q_cells = [g for g in by_cell(o) if (g["moved"] >= IN_USE).all()]
        f.add(f"{algorithm}_q_cells", len(q_cells), f"{algorithm}: noisy cells where QN(394,1) changes "
              "in at least the in-use share of the late episodes at every alpha")
        hot = [g for g in q_cells if float(g["p_fail"].iloc[0]) > 0.0]
        f.add(f"{algorithm}_q_cells_scattered", len(hot), f"{algorithm}: of those, cells where the "
              "move can slip into a fail state")
        f.add(f"{algorithm}_q_cells_scattered_names",
              listing([f"{g['map'].iloc[0]} {_world_text(g['slip'].iloc[0], g['slip_model'].iloc[0])}" for g in hot]),
              f"{algorithm}: those cells")
        for measure in ("step", "sd"):
            f.add(f"{algorithm}_{measure}_rises", count(q_cells, measure),
                  f"{algorithm}: in-use cells where the {measure} of QN(394,1) rises with alpha")
            f.add(f"{algorithm}_{measure}_rises_scattered", count(hot, measure),
                  f"{algorithm}: fail-exposed in-use cells where the {measure} rises with alpha")
            for alpha in (lo, hi):
                f.add(f"{algorithm}_{measure}_alpha_{alpha:g}_scattered",
                      span([g[g["alpha"] == alpha][measure].iloc[0] for g in hot]),
                      f"{algorithm}: range over the fail-exposed in-use cells of the {measure} at alpha {alpha:g}")
        p_cells = [g for g in by_cell(o) if (g["late_success"] >= NEVER_REACHES).all()]
        f.add(f"{algorithm}_policy_cells", len(p_cells), f"{algorithm}: noisy cells whose late "
              "success share is at least the floor at every alpha")
        f.add(f"{algorithm}_policy_variance_rises", count(p_cells, "policy_variance"),
              f"{algorithm}: of those, where the variance of the greedy policy's success rises with alpha")
        f.add(f"{algorithm}_policy_variance_falls", count(p_cells, "policy_variance", "falls"),
              f"{algorithm}: of those, where it falls with alpha")
        f.add(f"{algorithm}_policy_variance_higher_at_high_alpha",
              sum(float(g["policy_variance"].iloc[-1]) > float(g["policy_variance"].iloc[0]) for g in p_cells),
              f"{algorithm}: of those, where it is higher at alpha {hi:g} than at {lo:g}")
        f.add(f"{algorithm}_low_alpha_more_success",
              sum(float(g["late_success"].iloc[0]) > float(g["late_success"].iloc[-1]) for g in p_cells),
              f"{algorithm}: of those, where the late success share is higher at alpha {lo:g} than at {hi:g}")
        noisy_o = o[o["slip"] > 0.0]
        for alpha in (lo, hi):
            f.add(f"{algorithm}_late_success_alpha_{alpha:g}",
                  round(float(noisy_o[noisy_o["alpha"] == alpha]["late_success"].mean()), 3),
                  f"{algorithm}: mean late success share over every noisy cell at alpha {alpha:g}")
    example_text = ""
    if example is not None and len(example):
        e = example[(example["algorithm"] == "ql") & (example["slip"] > 0.0)]
        if len(e):
            order = [w for w in worlds if w[0] > 0.0]
            present = [w for w in order if ((e["slip"] == w[0]) & (e["slip_model"] == w[1])).any()]
            slip, model = present[0]
            e = e[(e["slip"] == slip) & (e["slip_model"] == model)].sort_values("alpha")
            f.add("example_world", f"seed {int(e['seed'].iloc[0])}, {maps[0]} {_world_text(slip, model)}",
                  "the example run")
            parts = []
            for r in e.itertuples():
                f.add(f"example_alpha_{r.alpha:g}_late", f"{r.late_min:.1f} to {r.late_max:.1f}",
                      f"example: lowest to highest QN(394,1) of Q-learning over the late episodes, alpha {r.alpha:g}")
                f.add(f"example_alpha_{r.alpha:g}_last", round(float(r.last), 1),
                      f"example: its last value, alpha {r.alpha:g}")
                parts.append(f"at alpha {r.alpha:g} from {f[f'example_alpha_{r.alpha:g}_late']}, ending at "
                             f"{f[f'example_alpha_{r.alpha:g}_last']:.1f}")
            example_text = (f" One run ({f['example_world']}): over the late episodes Q-learning's "
                            f"QN(394,1) goes {'; '.join(parts)}.")
    n_hot, n_p = f["ql_q_cells_scattered"], f["ql_policy_cells"]
    holds = n_hot > 0 and f["ql_step_rises_scattered"] == n_hot and f["ql_sd_rises_scattered"] == n_hot
    f.add("remark_holds_for_q", holds, "Q-learning's change size and sd of QN(394,1) rise with alpha in "
          "every fail-exposed in-use cell")
    if n_hot == 0:
        verdict_q = "the data cannot test it for the Q values"
    else:
        where = "in the one cell that can show it" if n_hot == 1 else f"in the {n_hot} cells that can show it"
        verdict_q = (f"it holds for the Q values {where}" if holds else
                     f"it holds only in part for the Q values {where}")
    policy_more = f["ql_policy_variance_higher_at_high_alpha"]
    verdict_p = ("and the greedy policy flickers more at a high alpha" if n_p and policy_more * 2 > n_p
                 else "but the greedy policy does not flicker more at a high alpha in most cells")
    lines.append(
        f"**The paper's remark on alpha: {verdict_q}, {verdict_p}.** Over the last {late} episodes, "
        f"alpha {f['alphas']}, the default readings otherwise. At p = 0 Q-learning's QN(394,1) settles "
        f"(its largest mean change from one episode to the next, over the maps and alphas, is "
        f"{f['ql_p0_movement_max']:.2g}). With slips, an update of Q(394,1) has a target that scatters "
        f"around Q*(394,1) where a slip from 394 can enter a fail state: on {f['scatter_cell_maps']} "
        f"(the spread of the target at Q* is {f['target_sd_scattered']} in its noisy worlds, against "
        f"{f['target_sd_others']} elsewhere). Eq. (1) then keeps QN swinging with a standard deviation of "
        f"spread x sqrt(alpha / (2 - alpha)), from {f[f'sd_expected_alpha_{lo:g}']:.1f} at alpha {lo:g} "
        f"to {f[f'sd_expected_alpha_{hi:g}']:.1f} at {hi:g} for the smallest of those spreads. Measured, "
        f"where Q-learning takes the pair in at least {IN_USE:g} of the late episodes at every alpha and "
        f"its move can slip into a fail state ({plural(n_hot, 'cell')}: {f['ql_q_cells_scattered_names']}), the "
        f"size of a change of QN(394,1) rises with alpha in {f['ql_step_rises_scattered']} "
        f"({f[f'ql_step_alpha_{lo:g}_scattered']} at alpha {lo:g}, {f[f'ql_step_alpha_{hi:g}_scattered']} at "
        f"{hi:g}) and its late standard deviation in {f['ql_sd_rises_scattered']} "
        f"({f[f'ql_sd_alpha_{lo:g}_scattered']} against {f[f'ql_sd_alpha_{hi:g}_scattered']})."
        f"{example_text} In every other "
        f"noisy cell QN(394,1) changes in fewer than {IN_USE:g} of the late episodes at some alpha, or no "
        f"slip from 394 enters a fail state, so the data say little there. For the policy: in the "
        f"{n_p} noisy cells where Q-learning's late success share "
        f"is at least {NEVER_REACHES:g} at every alpha, the variance of the greedy policy's success "
        f"probability between late episodes (the noise of K = {rollouts} greedy runs taken out) is higher "
        f"at alpha {hi:g} than at {lo:g} in {policy_more} (it rises steadily with alpha in "
        f"{f['ql_policy_variance_rises']}, falls steadily in {f['ql_policy_variance_falls']}), and the "
        f"late success share is higher at alpha {lo:g} than at {hi:g} in {f['ql_low_alpha_more_success']}. "
        f"Over every noisy cell the mean late success share is {f[f'ql_late_success_alpha_{lo:g}']:.3f} "
        f"at alpha {lo:g} and {f[f'ql_late_success_alpha_{hi:g}']:.3f} at {hi:g}. The accelerated "
        f"algorithm (QN not updated on a fail move, METHOD.md #4's default, so a slip into the wall "
        f"never reaches its QN) takes the pair in at least {IN_USE:g} of the late episodes at every alpha "
        f"in {f['aql_q_cells']} noisy cells, "
        f"{f['aql_q_cells_scattered']} of them exposed to a slip into a fail state; its policy variance is higher at alpha "
        f"{hi:g} than at {lo:g} in {f['aql_policy_variance_higher_at_high_alpha']} of the "
        f"{f['aql_policy_cells']} noisy cells where its late success share is at least {NEVER_REACHES:g} at every alpha.")
    return Verdict("\n\n".join(lines), f.table())
