"""The inference notebook's verdict and the paper world's, in words, from their tables
(:mod:`aql.analysis.inference` computes them)."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd

from ..analysis.facts import Facts, Verdict
from ..analysis.inference import DEFAULT_LEVELS
from .verdicts import describe_reading


def _pct(value, digits: int = 0) -> str:
    """A share as a percentage; below 1% with two significant digits, so a small share is not
    printed as 0."""
    if value is None or not np.isfinite(value):
        return "–"
    if 0 < abs(value) < 0.01:
        return f"{100 * value:.2g}%"
    return f"{value:.{digits}%}"


def _interval_text(p, low, high, digits: int = 1) -> str:
    """'12.3% (90% 10.1–14.0%)', or '0 (below 0.4% at 95%)' where the estimate is 0."""
    if p == 0:
        return f"0 (below {_pct(high, digits)} at 95%)"
    return f"{_pct(p, digits)} (90% {_pct(low, digits)}–{_pct(high, digits)})"


def verdict(support: pd.DataFrame, predictive: pd.DataFrame, marginals: pd.DataFrame, saved: pd.DataFrame,
            design_check: pd.DataFrame, factors: list, headline: str, sets: dict,
            claims: pd.DataFrame | None = None):
    """The inference notebook's verdict, from its tables (a Verdict: text and facts). ``claims``:
    :func:`aql.analysis.worlds.holds_table` under ``headline``, for the paper's claims of speed."""
    f = Facts()
    loose = "convergence and length"
    s = support.set_index("observations")
    lines = []
    # the support, set by set
    items = []
    for name in support["observations"]:
        row = s.loc[name]
        key = name.replace(" ", "_").replace(",", "").replace("#", "").replace("'", "")
        items.append(
            f"*{name}*: {f.add(f'{key}_ql_cells', int(row['ql_cells_matching']), f'{name}: Q-learning cells matching')} of "
            f"{f.once('ql_cells', int(row['ql_cells']), 'stage one: (map, Q-learning reading) cells')} Q-learning cells "
            f"(on {f.add(f'{key}_ql_maps', int(row['ql_maps_matching']), f'{name}: maps with such a cell')} maps) match "
            f"Q-learning's numbers, {f.add(f'{key}_aql_cells', int(row['aql_cells_matching']), f'{name}: stage-two cells matching the accelerated algorithm')} "
            f"stage-two cells (on {f.add(f'{key}_aql_maps', int(row['aql_maps_matching']), f'{name}: their maps')} maps) the "
            f"accelerated algorithm's, and {f.add(f'{key}_joint_cells', int(row['joint_cells']), f'{name}: cells matching both')} "
            f"cells on {f.add(f'{key}_joint_maps', int(row['joint_maps']), f'{name}: maps with a cell matching both')} maps both")
    first = s.iloc[0]
    lines.append(
        f"**The support** (rejection kernel; stage one {f.add('maps', int(first['maps']), 'maps of the prior')} maps x 4 "
        f"Q-learning readings, {f.add('ql_runs', int(first['ql_runs']), 'Q-learning runs')} runs; stage two "
        f"{f.add('stage_two_cells', int(first['stage_two_cells']), 'stage-two cells (map and full reading)')} cells on "
        f"{f.add('stage_two_maps', int(first['stage_two_maps']), 'stage-two maps')} maps, "
        f"{f.add('aql_runs', int(first['aql_runs']), 'accelerated runs')} accelerated runs). " + "; ".join(items) + ".")

    # the predictive under the loose set, all readings and the best readings
    def pred(name, reading="all"):
        part = predictive[(predictive["observations"] == name) & (predictive["reading"] == reading)]
        return part

    for name in dict.fromkeys([loose, headline]):
        key = name.replace(" ", "_").replace(",", "").replace("#", "").replace("'", "")
        overall = pred(name).iloc[0]
        one = pred(name, "one reading")
        # the likeliest reading among those carrying at least 1% of the mass given Q-learning's numbers
        one = one[one["mass"] >= 0.01].sort_values("p_convergence_matches", ascending=False, kind="stable")
        default = one
        for column, level in DEFAULT_LEVELS.items():
            if column in default and column not in ("fail_ends_episode", "max_steps_is_failure"):
                default = default[default[column] == level]
        text = (f"**What Q-learning's numbers predict** (*{name}*, rejection kernel): one accelerated run converges within "
                f"{sets[name].convergence_tolerance:g} episodes of 81 with probability "
                f"{f.add(f'{key}_p_match', _interval_text(overall['p_convergence_matches'], overall['p_low'], overall['p_high']), f'{name}: P(one accelerated run converges within tolerance of 81 | Q-learning), all readings')} "
                f"over all readings uniformly, by episode 81 "
                f"{f.add(f'{key}_p_by81', _interval_text(overall['p_at_most_81'], overall['p_at_most_81_low'], overall['p_at_most_81_high']), f'{name}: P(converges by 81 | Q-learning)')}, "
                f"on 33 actions {f.add(f'{key}_p_33', _interval_text(overall['p_final_33'], overall['p_final_33_low'], overall['p_final_33_high'], 0), f'{name}: P(final length 33 | Q-learning)')}; "
                f"its median convergence episode {f.add(f'{key}_median', 'never' if overall['median'] > 500 else int(overall['median']), f'{name}: predictive median (501 = never)')}")
        if len(one) and one["p_convergence_matches"].iloc[0] > 0:
            best = one.iloc[0]
            text += (f". The likeliest reading (of those holding 1% of that mass or more): {f.add(f'{key}_best_reading', describe_reading(best), f'{name}: the reading with the largest P(convergence matches)')} "
                     f"({f.add(f'{key}_best_p', _interval_text(best['p_convergence_matches'], best['p_low'], best['p_high']), f'{name}: its probability')}, "
                     f"{f.add(f'{key}_best_maps', int(best['n_maps']), f'{name}: maps behind it')} maps)")
        if len(default):
            d = default.sort_values(["fail_ends_episode", "max_steps_is_failure"], ascending=[False, True]).iloc[0]
            where = describe_reading(d)
            where = "" if where == "METHOD.md's defaults" else f" for #4 to #10 (with {where})"
            text += (f"; under METHOD.md's defaults{where} "
                     f"{f.add(f'{key}_default_p', _interval_text(d['p_convergence_matches'], d['p_low'], d['p_high']), f'{name}: P(convergence matches) under the defaults')}")
        lines.append(text + ".")

    # the joint posterior: where the mass moves, by column
    for name in dict.fromkeys([loose, headline]):
        key = name.replace(" ", "_").replace(",", "").replace("#", "").replace("'", "")
        part = marginals[(marginals["observations"] == name) & (marginals["kernel"] == "rejection")]
        if not part["joint"].sum() > 0:
            lines.append(f"**Given both algorithms' numbers** (*{name}*, rejection kernel): no cell matches both; the "
                         "ranking below uses the smooth kernel.")
            continue
        moved = []
        for column in dict.fromkeys(part["column"]):
            rows = part[part["column"] == column].sort_values("joint", ascending=False, kind="stable")
            top = rows.iloc[0]
            if top["joint"] - top["prior"] >= 0.10:
                moved.append(f"{column} = {top['value']} "
                             f"({f.add(f'{key}_joint_{column}', f'{top.joint:.0%} (90% {top.joint_low:.0%}–{top.joint_high:.0%})', f'{name}: joint mass of {column} = {top.value}')}, "
                             f"prior {top['prior']:.0%}, given Q-learning's alone "
                             f"{f.add(f'{key}_given_ql_{column}', f'{top.given_ql:.0%}', f'{name}: its mass given Q-learning alone')})")
        lines.append(f"**Given both algorithms' numbers** (*{name}*, rejection kernel), the mass moves to: "
                     + ("; ".join(moved) if moved else "no level gains 10 points over its prior") + ".")

    # where the two algorithms' numbers agree and where they pull apart (the loose set)
    part = marginals[(marginals["observations"] == loose) & (marginals["kernel"] == "rejection")]
    if part["joint"].sum() > 0:
        agree, apart = [], []
        for column in dict.fromkeys(part["column"]):
            rows = part[part["column"] == column]
            if len(rows) < 2:
                continue
            top_ql = rows.sort_values("given_ql", ascending=False, kind="stable").iloc[0]
            top_joint = rows.sort_values("joint", ascending=False, kind="stable").iloc[0]
            moved_ql = top_ql["given_ql"] - top_ql["prior"] >= 0.10
            moved_joint = top_joint["joint"] - top_joint["prior"] >= 0.10
            if moved_ql and top_ql["value"] == top_joint["value"]:
                agree.append(f"{column} = {top_ql['value']}")
            elif moved_joint:
                was = (f"{top_ql['value']} leads given Q-learning's alone ({top_ql['given_ql']:.0%})" if moved_ql
                       else f"Q-learning's alone leave it near its prior ({rows['given_ql'].max():.0%} at most)")
                apart.append(f"{column} = {top_joint['value']} with both ({top_joint['joint']:.0%}; {was})")
        lines.append(f"**Where the two algorithms' numbers agree and where they pull apart** (*{loose}*, rejection "
                     f"kernel): Q-learning's numbers alone already point to "
                     f"{f.add('agree', '; '.join(agree) or 'nothing', 'columns where both weightings lead with the same value')}; "
                     f"the accelerated algorithm's add "
                     f"{f.add('apart', '; '.join(apart) or 'nothing', 'columns the accelerated algorithm moves')}.")

    # the design check
    check = design_check[(design_check["observations"] == loose)
                         & design_check["quantity"].str.startswith("P(converges within")]
    if len(check) == 2:
        a, b = check.iloc[0], check.iloc[1]
        lines.append(
            f"**The design check** (*{loose}*, the screen's maps): P(converges within tolerance of 81 | Q-learning's) is "
            f"{f.add('check_full', _interval_text(a['value'], a['low'], a['high']), 'the screen, full factorial')} over the "
            f"{int(a['readings'])} accelerated readings of the full factorial and "
            f"{f.add('check_reduced', _interval_text(b['value'], b['low'], b['high']), 'the screen, stage two factors')} over "
            f"stage two's {int(b['readings'])} ({f.add('factors', ', '.join(factors), 'the factors stage two crosses')} "
            f"crossed, the others at their defaults).")
        joint = design_check[(design_check["observations"] == loose)
                             & design_check["quantity"].str.startswith("joint mass of")]
        if len(joint):
            pivot = joint.pivot_table(index="quantity", columns="design", values="value", sort=False)
            if pivot.shape[1] == 2 and pivot.notna().all().all():
                worst = (pivot.iloc[:, 0] - pivot.iloc[:, 1]).abs()
                lines[-1] = lines[-1][:-1] + (
                    f"; the joint mass of a level moves by at most "
                    f"{f.add('check_joint_shift', f'{100 * worst.max():.0f} percentage points', 'largest change of a joint mass between the two designs, the screen maps')} "
                    f"({worst.idxmax().removeprefix('joint mass of ')}).")
    if claims is not None and len(claims):
        c = claims.set_index("predicate")

        def share(name, weighting):
            r = c.loc[name]
            return f.add(f"claims|{name}|{weighting}", _interval_text(
                r[f"p_holds_{weighting}"], r[f"p_holds_{weighting}_low"], r[f"p_holds_{weighting}_high"], 0),
                f"{r['what']}: its share, {weighting}")
        lines.append(
            f"**The paper's claim of speed, weighed over these worlds** (*{headline}*, "
            "data/inference_claims.csv): given Q-learning's numbers, the accelerated algorithm's median "
            f"convergence episode is earlier than Q-learning's in {share('aql_faster', 'given_ql')} of the "
            f"worlds (prior {share('aql_faster', 'prior')}), and earlier by at least half the paper's margin "
            f"of 206 episodes in {share('aql_faster_by_paper_margin', 'given_ql')} (prior "
            f"{share('aql_faster_by_paper_margin', 'prior')}); given both algorithms' numbers "
            f"{share('aql_faster', 'joint')} and {share('aql_faster_by_paper_margin', 'joint')}, as those "
            "numbers themselves say. The claims ledger's verdicts follow these shares.")
    if len(saved):
        b = saved.iloc[0]
        lines.append(f"**The most consistent cell** (*{headline}*; joint rejection likelihood, then the smooth kernel): "
                     f"{f.add('best_map', b['map'], 'its map')} (family {f.add('best_family', b['family'], 'its family')}) "
                     f"under {f.add('best_reading', describe_reading(json.loads(b['reading'])), 'its reading')} (rejection "
                     f"{f.add('best_l', f'{b.l:.3g}', 'its joint rejection likelihood')}, smooth "
                     f"{f.add('best_smooth', f'{b.smooth:.3g}', 'its smooth likelihood')}), saved as {b['file']}.")
    return Verdict("\n\n".join(lines), f.table())


def paper_world_verdict(summary: pd.DataFrame, name: str, options: dict, observations: str, n_seeds: int):
    """The paper's-world notebook's verdict: how often each algorithm matches the paper in the
    inference's first cell, and its example runs beside the paper's words."""
    f = Facts()
    rows = summary.set_index("algorithm")
    ql, aq = rows.loc["ql"], rows.loc["aql"]

    def episode(value):
        return "never" if not np.isfinite(value) or value > 500 else f"{value:.0f}"

    text = (
        f"**In {f.add('map', name, 'the consistent cell drawn')}** (family {name.split('_')[2]}), under the reading "
        f"“{f.add('reading', describe_reading(options), 'its reading')}”, "
        f"{f.add('ql_matching', int(ql['seeds matching']), 'Q-learning runs matching every Q-learning number')} of "
        f"{f.add('seeds', n_seeds, 'seeds per algorithm')} Q-learning runs and "
        f"{f.add('aql_matching', int(aq['seeds matching']), 'accelerated runs matching every accelerated number')} of "
        f"{n_seeds} accelerated runs match every number of their algorithm in '{observations}'. The paper: “The "
        "conventional Q-learning reached the goal state after 287th episode with 35 actions, whereas the proposed "
        "algorithm accomplished with 33 actions after 81st episode.” Here the example runs (seeds "
        f"{f.add('ql_seed', int(ql['example seed']), 'Q-learning example seed')} and "
        f"{f.add('aql_seed', int(aq['example seed']), 'accelerated example seed')}) reach theirs after episodes "
        f"{f.add('ql_episode', episode(ql['its convergence episode']), 'Q-learning example: convergence episode')} and "
        f"{f.add('aql_episode', episode(aq['its convergence episode']), 'accelerated example: convergence episode')}, with "
        f"{f.add('ql_final', int(ql['its final length']), 'Q-learning example: final length')} and "
        f"{f.add('aql_final', int(aq['its final length']), 'accelerated example: final length')} actions; the medians "
        "over seeds (a run that never converges later than any) are "
        f"{f.add('ql_median', episode(ql['median convergence (never = later than any)']), 'Q-learning median convergence')} and "
        f"{f.add('aql_median', episode(aq['median convergence (never = later than any)']), 'accelerated median convergence')}.")
    return Verdict(text, f.table())
