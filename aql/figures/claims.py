"""The claims ledger's figure: the measured claims over the episodes (:mod:`aql.analysis.ledger`)."""

from __future__ import annotations

import pandas as pd

from ..analysis.ledger import VARIANT_LABELS, VARIANTS
from . import ALGORITHM_STYLE


def plot_measured(curves: pd.DataFrame, block: int = 10):
    """(a) share of runs whose training episode fails, (b) share of fail moves foreseen, (c) median
    distinct pairs taken so far; rows: the reconstruction, the generated maps pooled."""
    import matplotlib.pyplot as plt

    styles = {"ql": {**ALGORITHM_STYLE["ql"]}, "aql": {**ALGORITHM_STYLE["aql"]},
              "aql_qnof": {"color": "#7d3c98", "linestyle": "-."}}
    groups = list(dict.fromkeys(curves["maps"]))
    fig, axes = plt.subplots(len(groups), 3, figsize=(13, 3.5 * len(groups)), squeeze=False)
    for r, group in enumerate(groups):
        for variant in VARIANTS:
            part = curves[(curves["maps"] == group) & (curves["variant"] == variant)].sort_values("episode")
            style = styles[variant]
            label = VARIANT_LABELS[variant]
            blocks = (part["episode"].to_numpy() - 1) // block
            fail = part.groupby(blocks)["fail_share"].mean()
            seen = part.groupby(blocks)[["fail_moves"]].sum()
            seen["foreseen"] = (part["foreseen_share"].fillna(0) * part["fail_moves"]).groupby(blocks).sum()
            seen_share = (seen["foreseen"] / seen["fail_moves"]).where(seen["fail_moves"] > 0)
            x = fail.index.to_numpy() * block + block / 2
            axes[r, 0].plot(x, fail.to_numpy(), color=style["color"], linestyle=style["linestyle"], label=label)
            axes[r, 1].plot(x, seen_share.to_numpy(), color=style["color"], linestyle=style["linestyle"],
                            label=label)
            axes[r, 2].plot(part["episode"], part["pairs_visited_median"], color=style["color"],
                            linestyle=style["linestyle"], label=label)
        axes[r, 0].set_ylabel(f"{group}\nshare of runs")
        axes[r, 1].set_ylabel("share of fail moves")
        axes[r, 2].set_ylabel("distinct pairs (median over runs)")
        for ax in axes[r]:
            ax.set_xlabel("episode")
            ax.set_xlim(0, curves["episode"].max())
            ax.grid(alpha=0.3)
        axes[r, 0].set_ylim(-0.02, 1.02)
        axes[r, 1].set_ylim(-0.02, 1.02)
    axes[0, 0].set_title(f"(a) training episodes ending in a fail state\n(blocks of {block} episodes)", fontsize=10)
    axes[0, 1].set_title("(b) fail moves already foreseen: pF > 0\n(accelerated), QN < 0 (Q-learning)", fontsize=10)
    axes[0, 2].set_title("(c) distinct state-action pairs\ntaken so far", fontsize=10)
    handles, labels = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=len(labels), frameon=False)
    fig.tight_layout(rect=(0, 0.05, 1, 1))
    return fig
