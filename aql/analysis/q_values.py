"""Fig. 5's numbers: per tracked pair, its QN over the episodes and when it settles at its optimal value."""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..learners.record import pair_column
from .convergence import settle_episode
from .summaries import median_or_never


def pair_summaries(frame: pd.DataFrame, variant: str, example_q: np.ndarray, pairs: pd.DataFrame,
                   tolerance: float) -> tuple[pd.DataFrame, list[dict]]:
    """Per tracked pair, for one algorithm's runs (``frame``: rows of (seed, episode) with the
    ``q_S_A`` and ``updates_S_A`` columns of :func:`aql.run_seeds`): the median and quartiles
    of QN after each episode, with ``example_q[episode, j]`` of one seed beside them, and a
    summary over seeds.

    ``pairs``: rows with ``pair``, ``state``, ``action``, ``optimal`` and
    ``paper: Q-learning never visited``, in the order of the tracked columns of ``example_q``.
    Returns the per-episode table and one summary dict per pair: seeds that never updated
    it by eq. (1), the median episode of its first update, its final QN (median and
    quartiles), and the seeds whose QN has converged (stays within ``tolerance`` times
    the optimal value of it to the end, :func:`aql.analysis.convergence.settle_episode`)
    with the median episode from which it has, over those seeds and over every seed (a seed whose
    QN never converges counting as later than any; NaN, "never", when at least half never do).
    """
    frame = frame.sort_values(["seed", "episode"])
    n_seeds = frame["seed"].nunique()
    n_episodes = len(frame) // n_seeds
    episodes, summaries = [], []
    for j, info in enumerate(pairs.to_dict("records")):
        pair = (info["state"], info["action"])
        q = frame[pair_column("q", pair)].to_numpy().reshape(n_seeds, n_episodes)
        updates = frame[pair_column("updates", pair)].to_numpy().reshape(n_seeds, n_episodes)
        q1, q2, q3 = np.percentile(q, [25, 50, 75], axis=0)
        episodes.append(pd.DataFrame({
            "variant": variant, "pair": info["pair"], "episode": np.arange(1, n_episodes + 1),
            "median": q2, "q1": q1, "q3": q3, "example_seed_q": example_q[:, j],
            "seeds_updated": (updates > 0).sum(axis=0),
        }))
        converged_from = settle_episode(q, info["optimal"], tolerance)  # NaN if it ends outside
        converged = ~np.isnan(converged_from)
        ever = updates[:, -1] > 0
        first_update = np.where(ever, np.argmax(updates > 0, axis=1) + 1, np.nan).astype(float)
        final_q = q[:, -1]
        summaries.append({
            "variant": variant, "pair": info["pair"], "seeds": n_seeds,
            "never_updated": int((~ever).sum()),
            "paper_never_visited": bool(info["paper: Q-learning never visited"]) and variant == "ql",
            "first_update_median_episode": float(np.nanmedian(first_update)) if ever.any() else np.nan,
            "optimal": info["optimal"],
            "final_q_median": float(np.median(final_q)),
            "final_q_q1": float(np.percentile(final_q, 25)),
            "final_q_q3": float(np.percentile(final_q, 75)),
            "seeds_converged": int(converged.sum()),
            "converged_from_median_episode": float(np.nanmedian(converged_from)) if converged.any() else np.nan,
            # over every seed, one that never converges later than any: NaN ("never") past the last episode
            "converged_from_median_all_episode": median_or_never(
                np.where(converged, converged_from, np.inf), n_episodes),
            "final_updates_median": float(np.median(updates[:, -1])),
        })
    return pd.concat(episodes, ignore_index=True), summaries
