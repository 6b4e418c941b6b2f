"""Over the maps the text allows: per map, which algorithm converges first, and which features
of a map go with the accelerated algorithm winning."""

from __future__ import annotations

import numpy as np
import pandas as pd

from .readings import against_q_learning, cells

# Map features (aql.world.features) compared between the maps each algorithm wins.
FEATURES = ("fail_cells", "wall_count", "walls_across_route", "fail_next_to_route", "route_cells",
            "shortest_path_count", "detour", "enterable_goals", "reachable_fail_cells")


def map_features_table(sources) -> pd.DataFrame:
    """One row per map of a sweep's sources: its name, family and :func:`map_features`."""
    from ..world.features import map_features

    rows = []
    for source in sources:
        features = map_features(source.grid())
        rows.append({"map": source.name, "family": source.family, **features})
    return pd.DataFrame(rows)


def per_map(runs: pd.DataFrame) -> pd.DataFrame:
    """Per map and reading: both algorithms' medians (never = later than any), who is faster,
    and the accelerated algorithm's summary columns."""
    table = against_q_learning(cells(runs, ["reading"]), ["reading"], ["reading"])
    families = runs.drop_duplicates("map").set_index("map")["family"]
    table["family"] = table["map"].map(families)
    return table


def auc(values: np.ndarray, positive: np.ndarray) -> float:
    """P(value of a random positive > value of a random negative), ties counting one half: the
    area under the ROC curve of ``values`` as a predictor of ``positive`` (0.5: no relation)."""
    from scipy.stats import mannwhitneyu

    pos, neg = values[positive], values[~positive]
    if len(pos) == 0 or len(neg) == 0:
        return float("nan")
    return float(mannwhitneyu(pos, neg).statistic / (len(pos) * len(neg)))


def feature_association(winners: pd.DataFrame, features: pd.DataFrame) -> pd.DataFrame:
    """For each feature: its median on the maps where the accelerated algorithm converges first
    and on the others, and the AUC of the feature as a predictor of that."""
    table = winners.merge(features.drop(columns=["family"]), on="map")
    first = (table["faster"] == "aql").to_numpy()
    rows = []
    for name in FEATURES:
        values = table[name].astype(float).to_numpy()
        rows.append({"feature": name,
                     "median_where_aql_first": float(np.median(values[first])) if first.any() else np.nan,
                     "median_elsewhere": float(np.median(values[~first])) if (~first).any() else np.nan,
                     "auc": auc(values, first)})
    out = pd.DataFrame(rows)
    out["strength"] = (out["auc"] - 0.5).abs()
    return out.sort_values("strength", ascending=False).reset_index(drop=True)


def _fmt(x) -> str:
    return "never" if pd.isna(x) else f"{x:.0f}"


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
    from .verdicts import Facts, Verdict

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
        f"maps (median over those maps {f.add('ql_median_over_maps', _fmt(ql_conv.median()), 'median over maps of Q-learning median')}; "
        f"the paper's {paper['ql']['convergence_episode']}), the accelerated algorithm's on "
        f"{f.add('aql_maps_converging', len(aql_conv), 'maps where the accelerated median converges')} "
        f"(median {f.add('aql_median_over_maps', _fmt(aql_conv.median() if len(aql_conv) else float('nan')), 'median over maps of the accelerated median')}; "
        f"the paper's {paper['aql']['convergence_episode']}). On the reconstruction: Q-learning "
        f"{f.add('reconstruction_ql', _fmt(reconstruction['ql']), 'Q-learning median on the reconstruction')}, "
        f"accelerated {f.add('reconstruction_aql', _fmt(reconstruction['aql']), 'accelerated median on the reconstruction')}.")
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
