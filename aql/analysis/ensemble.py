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
