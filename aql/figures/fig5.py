"""Fig. 5: Q(s,a) against episode, Q-learning (solid) against the accelerated algorithm (dotted).

:func:`aql.analysis.q_values.pair_summaries` reduces the runs of one algorithm to what the
figure and the tables show; :func:`plot_q_values` takes what the notebook computed (no
experiment runs here): for each tracked pair, QN after each episode for one
seed and the median (with interquartile band) over seeds, and the pair's
optimal value, 100 x 0.9^k. A pair's QN has *converged* when it stays within a
tolerance of that optimal value to the end of the run. Panel (a) holds the
pairs near the goals, panel (b) the "arbitrarily chosen" ones; one column per
pair, since their values differ by orders of magnitude.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import pandas as pd
from matplotlib.offsetbox import AnchoredOffsetbox, HPacker, TextArea

from .fig4 import STYLES, VARIANT_STYLE


def _never_box(ax, never_updated: pd.DataFrame, pair: str, variants: list) -> None:
    """'never updated: 0 / 1000 / 0 of 1000 seeds' in the top strip, each count in its curve's colour."""
    rows = never_updated[never_updated["pair"] == pair].set_index("variant")
    parts = [TextArea("never updated:", textprops={"fontsize": 6.5, "color": "#333333"})]
    for k, v in enumerate(v for v in variants if v in rows.index):
        if k:
            parts.append(TextArea("/", textprops={"fontsize": 6.5, "color": "#333333"}))
        parts.append(TextArea(f"{int(rows.loc[v, 'never_updated'])}",
                              textprops={"fontsize": 6.5, "color": STYLES[v]["color"]}))
    seeds = int(rows["seeds"].iloc[0]) if len(rows) else 0
    parts.append(TextArea(f"of {seeds} seeds", textprops={"fontsize": 6.5, "color": "#333333"}))
    box = AnchoredOffsetbox(loc="upper left", child=HPacker(children=parts, pad=0, sep=3),
                            pad=0.25, borderpad=0.3, frameon=False)
    ax.add_artist(box)


def plot_q_values(
    medians: pd.DataFrame,
    example: pd.DataFrame,
    pairs: pd.DataFrame,
    example_seed: int = 0,
    n_seeds: int | None = None,
    never_updated: pd.DataFrame | None = None,
    world: str = "",
):
    """Small multiples of Q(s,a) per episode: rows (a) seed, (a) median, (b) seed, (b) median.

    ``pairs``: one row per pair with ``pair`` (label, e.g. 'Q(394,1)'),
    ``panel`` ('a' or 'b'), ``description`` (a short line for the title) and
    ``optimal`` (the optimal value, 100 x 0.9^k, which a converged QN reaches). ``medians``:
    rows of (variant, pair, episode, median, q1, q3); ``example``: rows of (variant, pair,
    episode, q).
    Variants: 'ql', 'aql' and optionally 'aql_qnof'. ``never_updated``: rows of
    (variant, pair, never_updated, seeds), written into the median plots. ``world``: the map, when
    it is not our reconstruction (a drawn world, named in the title).
    """
    panels = [p for p in ("a", "b") if (pairs["panel"] == p).any()]
    n_cols = int(pairs.groupby("panel").size().max())
    variants = [v for v in STYLES if v in set(medians["variant"])]
    fig, axes = plt.subplots(2 * len(panels), n_cols, figsize=(3.1 * n_cols + 0.6, 2.45 * 2 * len(panels) + 1.6),
                             sharex=True, layout="constrained", squeeze=False)
    width = lambda v: 1.0 if v in VARIANT_STYLE else 1.5
    panel_names = {"a": "(a) pairs near the goal states", "b": "(b) arbitrarily chosen pairs"}
    seeds_text = f"median of {n_seeds} seeds" if n_seeds else "median over seeds"

    for p_i, panel in enumerate(panels):
        these = pairs[pairs["panel"] == panel].reset_index(drop=True)
        for col in range(n_cols):
            ax_seed, ax_med = axes[2 * p_i, col], axes[2 * p_i + 1, col]
            if col >= len(these):
                ax_seed.set_visible(False)
                ax_med.set_visible(False)
                continue
            info = these.iloc[col]
            for ax in (ax_seed, ax_med):
                ax.axhline(info["optimal"], color="#555555", linewidth=0.8, linestyle="--", zorder=1)
                ax.axhline(0, color="#cccccc", linewidth=0.6, zorder=0)
                ax.grid(axis="x", color="#eeeeee", linewidth=0.6)
                ax.tick_params(labelsize=7)
            for v in variants:
                style = STYLES[v]
                run = example[(example["variant"] == v) & (example["pair"] == info["pair"])]
                ax_seed.plot(run["episode"], run["q"], color=style["color"], linestyle=style["linestyle"],
                             linewidth=width(v), zorder=3 if v == "aql" else 2)
                agg = medians[(medians["variant"] == v) & (medians["pair"] == info["pair"])]
                ax_med.fill_between(agg["episode"], agg["q1"], agg["q3"], color=style["color"],
                                    alpha=0.10 if v in VARIANT_STYLE else 0.18, linewidth=0)
                ax_med.plot(agg["episode"], agg["median"], color=style["color"],
                            linestyle=style["linestyle"], linewidth=width(v), zorder=3 if v == "aql" else 2)
            low = min(0.0, info["optimal"])
            high = max(0.0, info["optimal"])
            span = high - low
            for ax in (ax_seed, ax_med):
                ax.set_ylim(low - 0.12 * span, high + 0.30 * span)
            ax_seed.set_title(f"{info['pair']}: {info['description']}\noptimal value {info['optimal']:.4g} (dashed)",
                              fontsize=8)
            if never_updated is not None:
                _never_box(ax_med, never_updated, info["pair"], variants)
            if col == 0:
                ax_seed.set_ylabel(f"{panel_names[panel]}\nseed {example_seed}: QN", fontsize=8)
                ax_med.set_ylabel(f"{panel_names[panel]}\n{seeds_text}: QN", fontsize=8)
    for ax in axes[-1]:
        ax.set_xlabel("episode", fontsize=8)
    for ax in axes.ravel():
        ax.set_xlim(0, int(medians["episode"].max()) + 1)

    handles = [plt.Line2D([], [], color=STYLES[v]["color"], linestyle=STYLES[v]["linestyle"],
                          linewidth=width(v) + 0.3, label=STYLES[v]["label"]) for v in variants]
    handles += [plt.Line2D([], [], color="#555555", linestyle="--", linewidth=0.8,
                           label="optimal value, which a converged QN reaches: 100 x 0.9^k, k = fewest actions "
                                 "from the next state into a goal (-100 into a fail state)"),
                plt.Rectangle((0, 0), 1, 1, color="#888888", alpha=0.25, label="interquartile band over seeds")]
    fig.legend(handles=handles, loc="outside lower center", ncol=3, fontsize=7.5, frameon=False)
    fig.suptitle(
        "Fig. 5: convergence of Q(s,a) values between conventional Q-learning (solid line) and the "
        "proposed algorithm (dotted line)" + (f" in {world}" if world else "") + "\nQN after each episode (METHOD.md #17); states in the paper's "
        "numbering, actions 1 East, 2 West, 3 South, 4 North",
        fontsize=10,
    )
    return fig
