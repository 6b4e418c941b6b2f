"""Fig. 6: the final greedy path from S with the Q value of each action taken, over the learned values.

:func:`plot_optimal_path` draws one panel per run from the tables of
:mod:`aql.analysis.greedy_paths` (the path, the values the greedy rule follows);
:func:`greedy_rule` names the rule for a subtitle.
"""

from __future__ import annotations

from typing import Sequence

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.colors import SymLogNorm

from ..world.grid import ACTION_MOVES, FAIL, GOAL, GridMap
from . import ALGORITHM_STYLE, draw_grid


def greedy_rule(config) -> str:
    """The greedy rule of ``config`` in words, for a subtitle."""
    values = "QT = QN + QF" if config.greedy_values == "total" else "QN"
    ties = "ties to the lowest action number" if config.greedy_ties == "lowest" else "random ties"
    return f"argmax of {values}, {ties}"


def _fmt(q: float) -> str:
    return f"{q:.0f}" if abs(q) >= 9.95 else f"{q:.1f}"


def plot_optimal_path(grid: GridMap, panels: Sequence[dict], draw_steps: int = 60,
                      rule: str = "argmax of QT = QN + QF, ties to the lowest action number", world: str = ""):
    """One map per run: faint max-QT heat map and greedy arrows, the greedy path with QN per action.

    ``panels``: dicts with ``title``, ``algorithm`` ('ql' or 'aql', for the
    line style), ``values`` (from :func:`aql.analysis.greedy_paths.value_map`), ``path`` and ``end``
    (from :func:`aql.analysis.greedy_paths.path_table`) and ``note`` (a line under the map). A path
    that does not reach a goal is drawn for its first ``draw_steps`` actions.
    ``rule`` names the greedy rule in the subtitle (:func:`greedy_rule`); ``world`` the map, when it
    is not our reconstruction (a drawn world, named in the title).
    """
    n = len(panels)
    fig, axes = plt.subplots(1, n, figsize=(5.6 * n + 0.6, 7.8), squeeze=False, layout="constrained")
    norm = SymLogNorm(linthresh=1.0, vmin=-100.0, vmax=100.0, base=10)
    cmap = plt.get_cmap("RdBu")
    image = None
    for ax, panel in zip(axes[0], panels):
        draw_grid(ax, grid, letters=True, index_labels=True)
        values = panel["values"]
        kinds = values["kind"].to_numpy().reshape(grid.height, grid.width)
        heat = np.ma.masked_where((kinds == FAIL) | (kinds == GOAL),
                                  values["max_q_total"].to_numpy().reshape(grid.height, grid.width))
        image = ax.imshow(heat, origin="lower", cmap=cmap, norm=norm, alpha=0.45,
                          interpolation="nearest")
        # faint greedy arrows; a dot where every valid action ties (no preference learned)
        for v in values.itertuples():
            if v.kind in (FAIL, GOAL):
                continue
            row, col = grid.cell_of(v.state - 1)
            if v.all_tie:
                ax.plot(col, row, marker=".", markersize=2, color="#707070")
                continue
            d_row, d_col = ACTION_MOVES[v.greedy_action - 1]
            ax.annotate("", (col + 0.32 * d_col, row + 0.32 * d_row),
                        (col - 0.32 * d_col, row - 0.32 * d_row),
                        arrowprops=dict(arrowstyle="-|>", color="#606060", lw=0.5, alpha=0.55,
                                        mutation_scale=5, shrinkA=0, shrinkB=0))
        path, end = panel["path"], panel["end"]
        drawn = path if end == "goal" else path.head(draw_steps)
        style = ALGORITHM_STYLE[panel["algorithm"]]
        if len(drawn):
            cells = np.array([grid.cell_of(s - 1) for s in list(drawn["state"]) + [drawn["next_state"].iloc[-1]]])
            ax.plot(cells[:, 1], cells[:, 0], color=style["color"], linestyle=style["linestyle"],
                    linewidth=2.0, alpha=0.9, solid_capstyle="round", dash_capstyle="round")
            for p in drawn.itertuples():
                row, col = grid.cell_of(p.state - 1)
                ax.text(col, row, _fmt(p.q_normal), ha="center", va="center", fontsize=5.2,
                        color="black", bbox=dict(boxstyle="round,pad=0.12", facecolor="white",
                                                 edgecolor=style["color"], linewidth=0.5, alpha=0.85))
            last_row, last_col = cells[-1]
            if end == "fail":
                ax.plot(last_col, last_row, marker="X", markersize=10, color="#e67e22",
                        markeredgecolor="black", markeredgewidth=0.6)
            elif end == "loop":
                ax.plot(last_col, last_row, marker="o", markersize=11, markerfacecolor="none",
                        markeredgecolor="#e67e22", markeredgewidth=1.6)
        ax.set_title(panel["title"], fontsize=9.5)
        ax.set_xlabel(panel.get("note", ""), fontsize=8)
    ticks = [-100, -10, -1, 0, 1, 10, 100]
    bar = fig.colorbar(image, ax=axes[0].tolist(), location="bottom", shrink=0.4, aspect=40, pad=0.02,
                       ticks=ticks)
    bar.ax.xaxis.set_minor_locator(plt.NullLocator())
    bar.ax.set_xticklabels([str(t) for t in ticks])
    bar.set_label("faint background: max over valid actions of QT(s, a) = QN + QF after the last "
                  "episode (symmetric log scale); grey arrows: the greedy action (dot: all actions tie)",
                  fontsize=8)
    bar.ax.tick_params(labelsize=7)
    fig.get_layout_engine().set(rect=(0, 0, 1, 0.94))
    fig.text(0.5, 0.985, "Fig. 6: the final greedy path from S, each cell labelled with QN(s, a) of the "
             "action taken there" + (f", in {world}" if world else ""), ha="center", va="top", fontsize=11)
    fig.text(0.5, 0.955, f"line: the greedy path ({rule}); "
             "\u2716 the fail state a failed run enters, \u25cb the state where it starts to loop",
             ha="center", va="top", fontsize=8.5, color="#404040")
    return fig
