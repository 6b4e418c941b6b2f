"""The map-ensemble notebook's text: its verdict and its figure's text alternative, from its tables
(:mod:`aql.analysis.ensemble` computes them)."""

from __future__ import annotations

import pandas as pd

from ..analysis.facts import Facts, Verdict
from .formatting import never_or_integer


def figure_alt(per_map: pd.DataFrame, by_family: pd.DataFrame, reading: str) -> str:
    part = per_map[per_map["reading"] == reading]
    counts = part["faster"].value_counts()
    shares = "; ".join(f"{r.family}, {r.reading}: {r.share_aql_first:.0%}" for r in by_family.itertuples())
    return (f"(a) Cumulative distributions over {len(part)} maps of each algorithm's median "
            f"convergence episode under '{reading}'; (b) each map's two medians against each other: "
            f"the accelerated algorithm first on {counts.get('aql', 0)} maps, Q-learning on "
            f"{counts.get('ql', 0)}, neither converging on {counts.get('neither', 0)}; (c) share of "
            f"maps where the accelerated algorithm converges first: {shares}.")


def verdict(per_map, by_reading, by_family, associations, features, reading, reconstruction, paper):
    """The map-ensemble notebook's verdict, from its numbers (a Verdict: text and facts)."""
    f = Facts()
    n_maps = f.add("maps", per_map["map"].nunique(), "generated maps")
    parts = []
    for k, (name, row) in enumerate(by_reading.set_index("reading").iterrows()):
        a = f.add(f"aql_first_{k}", int(row.aql), f"maps where the accelerated algorithm converges first: {name}")
        c = f.add(f"cells_{k}", int(row.cells), f"maps: {name}")
        sh = f.add(f"share_{k}", f"{row.share_aql_first:.0%}", f"their share: {name}")
        q = f.add(f"ql_first_{k}", int(row.ql), f"maps where Q-learning converges first: {name}")
        nn = f.add(f"neither_{k}", int(row["neither"]), f"maps where neither converges: {name}")
        parts.append(f"{name}: {a} of {c} ({sh}; Q-learning first on {q}, neither converging on {nn})")
    lines = [f"**On {n_maps} maps drawn from the text**, the accelerated algorithm converges before "
             "Q-learning (medians over 50 seeds, a run that never converges counting as later than any) "
             "on: " + "; ".join(parts) + "."]
    focus = per_map[per_map["reading"] == reading]
    ql_conv, aql_conv = focus["ql_median"].dropna(), focus["convergence_median"].dropna()
    lines.append(
        f"Under '{reading}', Q-learning's median converges on {f.add('ql_maps_converging', len(ql_conv), 'maps where Q-learning median converges')} "
        f"maps (median over those maps {f.add('ql_median_over_maps', never_or_integer(ql_conv.median()), 'median over maps of Q-learning median')}; "
        f"the paper's {paper['ql']['convergence_episode']}), the accelerated algorithm's on "
        f"{f.add('aql_maps_converging', len(aql_conv), 'maps where the accelerated median converges')} "
        f"(median {f.add('aql_median_over_maps', never_or_integer(aql_conv.median() if len(aql_conv) else float('nan')), 'median over maps of the accelerated median')}; "
        f"the paper's {paper['aql']['convergence_episode']}). On the reconstruction: Q-learning "
        f"{f.add('reconstruction_ql', never_or_integer(reconstruction['ql']), 'Q-learning median on the reconstruction')}, "
        f"accelerated {f.add('reconstruction_aql', never_or_integer(reconstruction['aql']), 'accelerated median on the reconstruction')}.")
    close = focus[((focus["convergence_median"] - paper["aql"]["convergence_episode"]).abs() <= 30)
                  & ((focus["ql_median"] - paper["ql"]["convergence_episode"]).abs() <= 30)]
    lines.append(f"Maps whose two medians both lie within 30 episodes of the paper's "
                 f"({paper['ql']['convergence_episode']}, {paper['aql']['convergence_episode']}): "
                 f"{f.add('paper_like_maps', len(close), 'maps with both medians within 30 episodes of the paper')}.")
    fam = by_family[by_family["reading"] == reading].set_index("family")["share_aql_first"]
    lines.append(f"By family, the share of maps won by the accelerated algorithm under '{reading}': "
                 + "; ".join(f"{name} {f.add(f'family_{name}', f'{v:.0%}', f'share of {name} maps won by the accelerated algorithm')}"
                             for name, v in fam.items()) + ".")
    top = associations[associations["reading"] == reading].head(3)
    lines.append("The features that go most with its winning (AUC: the chance that a map it wins has "
                 "the larger value; 0.5 = no relation, near 0 = smaller where it wins): " + "; ".join(
        f"{t.feature} {f.add(f'auc_{t.feature}', round(t.auc, 2), f'AUC of {t.feature}')} (median "
        f"{f.add(f'where_{t.feature}', t.median_where_aql_first, f'median {t.feature} on maps it wins')} on the maps it wins, "
        f"{f.add(f'else_{t.feature}', t.median_elsewhere, f'median {t.feature} elsewhere')} elsewhere)"
        for t in top.itertuples()) + ".")
    avoid = f.add("avoiding_share", f"{features['avoids_paper_pairs_within_35'].mean():.0%}",
                  "generated maps with a fail-free path of at most 35 actions avoiding the four pairs")
    lines.append(f"{avoid} of the generated maps have a fail-free path of at most 35 actions that avoids "
                 "the four pairs the paper says Q-learning never visited; the reconstruction has none.")
    return Verdict("\n\n".join(lines), f.table())
