"""Fig. 2: state-action traces of fail and success episodes n-3 .. n+1, the blamed pairs with their pF.

:func:`plot_traces` draws the window :mod:`aql.analysis.traces` chose and summarised;
:func:`traces_alt_text` says what it draws.
"""

from __future__ import annotations

from typing import Sequence

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.colors import LogNorm
from matplotlib.ticker import NullFormatter
from matplotlib.patches import FancyBboxPatch

from . import CELL_COLORS
ACTION_GLYPHS = {1: "\u2192", 2: "\u2190", 3: "\u2193", 4: "\u2191"}  # East, West, South, North
PF_CMAP = "YlOrRd"


def traces_alt_text(panels: Sequence[dict], shown: int = 12) -> str:
    """What :func:`plot_traces` draws, in words, from the same ``panels``."""
    parts = [f"Rows of state-action boxes, one row per episode n-3 .. n+1, the last {shown} pairs of each "
             "ending in the state it entered; the pairs blamed when an episode failed are coloured by the "
             "pF eq. (5) gave them, from pmin (light) to pmax (dark red) on the action into the fail state."]
    for panel in panels:
        episodes = panel["episodes"]
        rows = "; ".join(
            f"{e.label} (episode {e.episode}): {e.outcome}, m = {e.m}"
            + (f", {e.blamed} pairs blamed" if e.outcome == "fail" else "")
            for e in episodes.itertuples())
        title = "; ".join(" ".join(line.split()) for line in panel["title"].splitlines())
        parts.append(f"Panel {title}. {rows}.")
    return " ".join(parts)


def _box(ax, x, y, w, h, face, edge="#606060", lw=0.8):
    ax.add_patch(FancyBboxPatch((x - w / 2, y - h / 2), w, h, boxstyle="round,pad=0,rounding_size=0.08",
                                facecolor=face, edgecolor=edge, linewidth=lw))


def plot_traces(panels: Sequence[dict], shown: int = 12, p_min: float = 0.1, p_max: float = 0.9):
    """The traces of episodes n-3 .. n+1, one row of state-action pairs per episode.

    ``panels``: one dict per recorded run with ``title`` (str), ``episodes``
    (from :func:`aql.analysis.traces.window_episodes`) and ``trace`` (the run's ``record.trace``).
    Each row shows the last ``shown`` pairs (state over action), right-aligned,
    and the state the episode ended in; pairs blamed by eq. (5) are filled by their pF.
    """
    norm = LogNorm(vmin=p_min, vmax=p_max)
    cmap = plt.get_cmap(PF_CMAP)
    n_rows = sum(len(p["episodes"]) for p in panels)
    fig_height = 1.5 + 0.72 * n_rows + 0.6 * len(panels)
    fig, axes = plt.subplots(len(panels), 1, figsize=(13.0, fig_height), squeeze=False,
                             layout="constrained")
    step_x = 1.0
    x0 = 4.75  # first pair column
    width, height = 0.86, 0.62
    for ax, panel in zip(axes[:, 0], panels):
        episodes, trace = panel["episodes"], panel["trace"]
        fail_count = 0
        for row, ep in enumerate(episodes.itertuples()):
            y = len(episodes) - 1 - row
            steps = trace[trace["episode"] == ep.episode].sort_values("step")
            tail = steps.tail(shown)
            hidden = ep.m - len(tail)
            is_fail = ep.outcome == "fail"
            # the label column
            ax.text(-0.1, y + 0.12, f"{ep.label}", ha="left", va="center", fontsize=10, weight="bold")
            ax.text(0.75, y + 0.12, f"(episode {ep.episode})", ha="left", va="center", fontsize=8)
            detail = f"{ep.outcome}, m = {ep.m}"
            if is_fail:
                detail += f", l = {ep.l}: {ep.blamed} pairs blamed"
            ax.text(-0.1, y - 0.2, detail, ha="left", va="center", fontsize=7.5, color="#404040")
            if hidden > 0:
                ax.text(x0 - 0.95, y, f"\u2026 {hidden}\nearlier pairs", ha="center", va="center",
                        fontsize=6.5, color="#505050", linespacing=1.1)
            pad = shown - len(tail)  # right-align: the action into the end state in the last column
            for j, pair in enumerate(tail.itertuples()):
                x = x0 + (pad + j) * step_x
                blamed = not np.isnan(pair.p_fail)
                face = cmap(norm(pair.p_fail)) if blamed else "#f2f2f2"
                _box(ax, x, y, width, height, face, edge="#404040" if blamed else "#a0a0a0")
                dark = blamed and norm(pair.p_fail) > 0.6
                color = "white" if dark else "black"
                ax.text(x, y + 0.13, f"{pair.state}", ha="center", va="center", fontsize=7.5, color=color)
                ax.text(x, y - 0.15, f"{ACTION_GLYPHS[pair.action]} {pair.action}", ha="center",
                        va="center", fontsize=7.5, color=color)
                if blamed:
                    ax.text(x, y - 0.43, f"{pair.p_fail:.2f}", ha="center", va="center", fontsize=6.5,
                            color="#8b0000")
                if j > 0:
                    ax.annotate("", (x - width / 2, y), (x - step_x + width / 2, y),
                                arrowprops=dict(arrowstyle="-", color="#909090", lw=0.6))
                if is_fail and pair.step == ep.m:
                    ax.text(x, y + height / 2 + 0.02, f"$a_{{f{fail_count + 1}}}$", ha="center",
                            va="bottom", fontsize=8, color="#8b0000")
            if is_fail:
                fail_count += 1
            # the state the episode ended in
            x_last = x0 + (shown - 1) * step_x
            x_end = x_last + step_x + 0.15
            kind = "F" if is_fail else ("G" if ep.outcome == "goal" else ".")
            ax.annotate("", (x_end - 0.4, y), (x_last + width / 2, y),
                        arrowprops=dict(arrowstyle="-|>", color="#303030", lw=0.9))
            _box(ax, x_end, y, 0.8, height, CELL_COLORS.get(kind, "#ffffff"), edge="#303030", lw=1.0)
            ax.text(x_end, y + 0.12, f"{ep.end_state}", ha="center", va="center", fontsize=7.5,
                    color="white" if kind == "F" else "black")
            ax.text(x_end, y - 0.16, {"F": "fail", "G": "goal"}.get(kind, ep.outcome),
                    ha="center", va="center", fontsize=7, weight="bold",
                    color="white" if kind == "F" else "black")
        ax.set_xlim(-0.2, x0 + shown * step_x + 1.0)
        ax.set_ylim(-0.65, len(episodes) - 0.35)
        ax.set_axis_off()
        ax.set_title(panel["title"], fontsize=10, loc="left")
    mappable = plt.cm.ScalarMappable(norm=norm, cmap=cmap)
    ramp = [0.1, 0.14, 0.21, 0.3, 0.43, 0.62, 0.9]
    bar = fig.colorbar(mappable, ax=axes[:, 0].tolist(), location="bottom", shrink=0.45, pad=0.01,
                       aspect=40, ticks=[t for t in ramp if p_min <= t <= p_max])
    bar.ax.xaxis.set_minor_formatter(NullFormatter())
    bar.ax.xaxis.set_minor_locator(plt.NullLocator())
    bar.ax.set_xticklabels([f"{t:.2f}" for t in ramp if p_min <= t <= p_max])
    bar.set_label("failure probability pF given by eq. (5)", fontsize=8)
    bar.ax.tick_params(labelsize=7)
    fig.suptitle("Fig. 2: state-action traces of fail and success episodes, accelerated Q-learning\n"
                 "each box: state (top) and action taken (1 East, 2 West, 3 South, 4 North); "
                 "coloured: a pair blamed when its episode failed, its pF below; "
                 "$a_{f}$: the action into the fail state",
                 fontsize=9.5)
    return fig
