"""The nondeterministic world (METHOD.md #19-#21): learning curves, the acceleration, alpha.

Every function takes tables the notebook read or computed
(:mod:`aql.analysis.stochastic`) and returns a matplotlib figure; nothing is
run here. Q-learning is drawn solid and the accelerated algorithm dotted, as
in the paper. A world is a slip probability p and a slip model; p = 0 is the
paper's deterministic world, one world whatever the model.
"""

from __future__ import annotations

import textwrap

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from matplotlib.colors import TwoSlopeNorm
from matplotlib.lines import Line2D
from matplotlib.ticker import FixedFormatter, FixedLocator, NullLocator

from . import ALGORITHM_STYLE

REFERENCE_STYLE = {
    "best_success": {"label": "best any policy can do", "color": "#555555",
                     "linestyle": "--", "linewidth": 0.8},
    "q_star_success": {"label": "greedy policy over the optimal Q values", "color": "#2e8b57",
                       "linestyle": "-.", "linewidth": 0.9},
}
ALPHA_COLORS = {0.1: "#1b9e77", 0.5: "#d95f02", 0.9: "#7570b3"}


def world_label(slip: float, model: str, short: bool = False) -> str:
    """'p = 0 (deterministic)', 'uniform, p = 0.1' ('u 0.1' when short)."""
    if slip == 0.0:
        return "p = 0" if short else "p = 0 (deterministic)"
    return f"{model[0]} {slip:g}" if short else f"{model}, p = {slip:g}"


def _cell(table: pd.DataFrame, **match) -> pd.DataFrame:
    mask = np.ones(len(table), dtype=bool)
    for name, value in match.items():
        mask &= (table[name] == value).to_numpy()
    return table[mask]


CURVES_LEGEND_INCHES = 0.35  # the legend's row above the panels
CURVES_TITLE_INCHES = 0.3  # the title's, below the legend


def plot_curves(curves: pd.DataFrame, references: pd.DataFrame, reading: str, maps, worlds,
                quantity: str = "success", optimum: dict | None = None, min_runs: int = 5,
                title: str = "", q_star_column: str = "q_star_success"):
    """Per map (rows) and world (columns): the mean over seeds of the greedy success share
    (``quantity='success'``) or of the mean length of the greedy runs that reached a goal
    (``'steps'``, drawn where at least ``min_runs`` runs had one), per episode, for both
    algorithms under ``reading``. The success panels carry the world's references; the length
    panels the map's shortest fail-free path (``optimum``: map -> actions). ``q_star_column``:
    the references' column for the greedy policy over Q* (the reading's own fail rule)."""
    n_rows, n_cols = len(maps), len(worlds)
    # In inches: the panels (at least a label's worth of height, for one map alone), the legend
    # and title above them, the episode axis below.
    top = CURVES_LEGEND_INCHES + (CURVES_TITLE_INCHES if title else 0.0)
    panels = max(1.55 * n_rows, 2.3)
    height = panels + top + 0.75
    fig, axes = plt.subplots(n_rows, n_cols, figsize=(1.75 * n_cols + 1.2, height),
                             sharex=True, sharey=True, squeeze=False)
    column = "success_mean" if quantity == "success" else "steps_mean"
    groups = {key: rows.sort_values("episode") for key, rows in
              curves[curves["reading"] == reading].groupby(["map", "slip", "slip_model", "algorithm"])}
    empty = curves.iloc[:0]
    for i, map_name in enumerate(maps):
        for j, (slip, model) in enumerate(worlds):
            ax = axes[i, j]
            for algorithm, style in ALGORITHM_STYLE.items():
                rows = groups.get((map_name, slip, model, algorithm), empty)
                y = rows[column].to_numpy(dtype=float)
                if quantity == "steps":
                    y = np.where(rows["steps_runs"].to_numpy() >= min_runs, y, np.nan)
                ax.plot(rows["episode"], y, color=style["color"], linestyle=style["linestyle"],
                        linewidth=1.0)
            if quantity == "success":
                ref = _cell(references, map=map_name, slip=slip, slip_model=model)
                for name, style in REFERENCE_STYLE.items():
                    ref_column = q_star_column if name == "q_star_success" else name
                    if len(ref):
                        ax.axhline(float(ref[ref_column].iloc[0]), color=style["color"],
                                   linestyle=style["linestyle"], linewidth=style["linewidth"],
                                   zorder=0)
                ax.set_ylim(-0.03, 1.05)
            elif optimum is not None:
                ax.axhline(optimum[map_name], color="#555555", linestyle="--", linewidth=0.8,
                           zorder=0)
            if i == 0:
                ax.set_title(world_label(slip, model), fontsize=8)
            if j == 0:
                ax.set_ylabel(map_name, fontsize=8)
            ax.tick_params(labelsize=7)
            ax.set_xlim(0, float(curves["episode"].max()))
    if quantity == "steps":
        ticks = [30, 50, 100, 200, 500, 1000]
        for ax in axes.flat:
            ax.set_yscale("log")
            ax.yaxis.set_major_locator(FixedLocator(ticks))
            ax.yaxis.set_minor_locator(NullLocator())
            ax.yaxis.set_major_formatter(FixedFormatter([str(t) for t in ticks]))
        axes[0, 0].set_ylim(25, 1100)
    handles = [Line2D([], [], color=s["color"], linestyle=s["linestyle"], label=s["label"])
               for s in ALGORITHM_STYLE.values()]
    if quantity == "success":
        handles += [Line2D([], [], color=s["color"], linestyle=s["linestyle"],
                           linewidth=s["linewidth"], label=s["label"])
                    for s in REFERENCE_STYLE.values()]
        ylabel = "share of the greedy runs from S that reach a goal (mean over seeds)"
    else:
        handles.append(Line2D([], [], color="#555555", linestyle="--", linewidth=0.8,
                              label="the map's shortest fail-free path"))
        ylabel = ("mean length of the greedy runs that reach a goal (actions, log scale)\n"
                  f"mean over the seeds with one, drawn where at least {min_runs} seeds have one")
    fig.supxlabel("episode", fontsize=9)
    # wrapped to the panels' height (about 0.075 in per character at 9 pt)
    fig.supylabel("\n".join(textwrap.fill(line, int(panels / 0.075)) for line in ylabel.split("\n")),
                  fontsize=9)
    fig.legend(handles=handles, loc="upper center", ncol=len(handles), fontsize=8, frameon=False,
               bbox_to_anchor=(0.5, 1.0))
    if title:
        fig.suptitle(title, fontsize=10, y=1.0 - CURVES_LEGEND_INCHES / height, va="top")
    fig.tight_layout(rect=(0.01, 0.0, 1.0, 1.0 - top / height))
    return fig


def plot_acceleration(table: pd.DataFrame, readings, maps, worlds, labels: dict | None = None):
    """One panel per reading: per map (rows) and world (columns) the paired difference, accelerated
    minus Q-learning, of the mean greedy success share over all episodes; a cell where one
    algorithm is ahead (``better`` not 'neither') is framed and its number bold."""
    n = len(readings)
    fig, axes = plt.subplots(n, 1, figsize=(1.05 * len(worlds) + 2.6, 0.42 * len(maps) * n + 1.6 * n),
                             squeeze=False)
    limit = max(0.05, float(np.nanmax(np.abs(table["difference"].to_numpy()))))
    norm = TwoSlopeNorm(vmin=-limit, vcenter=0.0, vmax=limit)
    image = None
    for k, reading in enumerate(readings):
        ax = axes[k, 0]
        grid = np.full((len(maps), len(worlds)), np.nan)
        sure = np.zeros_like(grid, dtype=bool)
        for i, map_name in enumerate(maps):
            for j, (slip, model) in enumerate(worlds):
                row = _cell(table, reading=reading, map=map_name, slip=slip, slip_model=model)
                if len(row):
                    grid[i, j] = row["difference"].iloc[0]
                    sure[i, j] = row["better"].iloc[0] != "neither"
        image = ax.imshow(grid, cmap="RdBu_r", norm=norm, aspect="auto")
        for i in range(len(maps)):
            for j in range(len(worlds)):
                if np.isnan(grid[i, j]):
                    continue
                value = grid[i, j]
                if value == 0.0:
                    text = "0"
                elif abs(value) < 0.0005:
                    text = f"{value:+.0e}"
                elif abs(value) < 0.005:
                    text = f"{value:+.3f}"
                else:
                    text = f"{value:+.2f}"
                ax.text(j, i, text, ha="center", va="center", fontsize=7,
                        fontweight="bold" if sure[i, j] else "normal")
                if sure[i, j]:
                    ax.add_patch(plt.Rectangle((j - 0.5, i - 0.5), 1, 1, fill=False,
                                               edgecolor="black", linewidth=1.0))
        ax.set_xticks(range(len(worlds)))
        ax.set_xticklabels([world_label(s, m, short=True) for s, m in worlds], fontsize=7)
        ax.set_yticks(range(len(maps)))
        ax.set_yticklabels(maps, fontsize=7)
        ax.set_title((labels or {}).get(reading, reading), fontsize=9)
    axes[-1, 0].set_xlabel("world: slip model (u uniform, p perpendicular) and slip probability",
                           fontsize=8)
    fig.tight_layout(rect=(0.0, 0.0, 0.88, 1.0))
    bar = fig.add_axes([0.9, 0.15, 0.02, 0.7])
    fig.colorbar(image, cax=bar)
    bar.set_ylabel("accelerated minus Q-learning: mean greedy success share over all "
                   "episodes (paired by seed)", fontsize=7)
    bar.tick_params(labelsize=7)
    return fig


OSCILLATION_ROWS = {
    "step": "mean size of a change\nof QN(394,1), late episodes\nin which it changed",
    "sd": "late standard deviation\nof QN(394,1)",
    "policy_variance": "late variance of the greedy\npolicy's success probability",
    "late_success": "late greedy success share",
}


def plot_oscillation(table: pd.DataFrame, maps, worlds, late: int, rows=tuple(OSCILLATION_ROWS)):
    """Per measure (rows) and map (columns), against the world: each alpha (colour) for both
    algorithms (solid: Q-learning, dotted: accelerated), over the last ``late`` episodes."""
    fig, axes = plt.subplots(len(rows), len(maps), figsize=(3.0 * len(maps) + 0.8, 2.1 * len(rows) + 1.0),
                             sharex=True, squeeze=False)
    x = np.arange(len(worlds))
    alphas = sorted(table["alpha"].unique())
    for c, map_name in enumerate(maps):
        for r, measure in enumerate(rows):
            ax = axes[r, c]
            for alpha in alphas:
                for algorithm, style in ALGORITHM_STYLE.items():
                    y = []
                    for slip, model in worlds:
                        row = _cell(table, map=map_name, slip=slip, slip_model=model,
                                    algorithm=algorithm, alpha=alpha)
                        y.append(float(row[measure].iloc[0]) if len(row) else np.nan)
                    ax.plot(x, y, color=ALPHA_COLORS.get(alpha, "black"), linestyle=style["linestyle"],
                            marker="o", markersize=2.5, linewidth=1.0)
                if measure == "sd" and "sd_expected" in table:
                    expected = []
                    for slip, model in worlds:
                        row = _cell(table, map=map_name, slip=slip, slip_model=model, alpha=alpha)
                        expected.append(float(row["sd_expected"].iloc[0]) if len(row) else np.nan)
                    ax.plot(x, expected, color=ALPHA_COLORS.get(alpha, "black"), linestyle="none",
                            marker="x", markersize=4)
            if r == 0:
                ax.set_title(map_name, fontsize=9)
            if c == 0:
                ax.set_ylabel(OSCILLATION_ROWS[measure], fontsize=8)
            ax.tick_params(labelsize=7)
            ax.axvline(0.5, color="#bbbbbb", linewidth=0.6, zorder=0)
            ax.axvline((len(worlds) - 1) / 2 + 0.5, color="#bbbbbb", linewidth=0.6, zorder=0)
        axes[-1, c].set_xticks(x)
        axes[-1, c].set_xticklabels([world_label(s, m, short=True) for s, m in worlds], fontsize=7,
                                    rotation=90)
    handles = [Line2D([], [], color=ALPHA_COLORS.get(a, "black"), label=f"alpha = {a:g}") for a in alphas]
    handles += [Line2D([], [], color="black", linestyle=s["linestyle"], label=s["label"])
                for s in ALGORITHM_STYLE.values()]
    if "sd" in rows and "sd_expected" in table:
        handles.append(Line2D([], [], color="black", linestyle="none", marker="x",
                              label="sd eq. (1) settles to: target spread at Q* x sqrt(alpha / (2 - alpha))"))
    fig.legend(handles=handles, loc="upper center", ncol=len(handles), fontsize=8, frameon=False)
    fig.supxlabel(f"world (u uniform, p perpendicular slip, probability p); measures over the last "
                  f"{late} episodes, means over seeds", fontsize=9)
    fig.tight_layout(rect=(0.0, 0.0, 1.0, 0.95))
    return fig


def plot_examples(examples: pd.DataFrame, references: pd.DataFrame, pair: str, worlds, alphas,
                  map_name: str, seed: int):
    """QN of ``pair`` (e.g. 'q_394_1') after each episode in one seed, per alpha (rows) and world
    (columns), both algorithms, with its optimal value Q* (grey)."""
    star = f"q_star_{pair.removeprefix('q_')}"
    fig, axes = plt.subplots(len(alphas), len(worlds), figsize=(2.6 * len(worlds) + 0.8, 1.9 * len(alphas) + 1.0),
                             sharex=True, sharey=True, squeeze=False)
    for r, alpha in enumerate(alphas):
        for c, (slip, model) in enumerate(worlds):
            ax = axes[r, c]
            for algorithm, style in ALGORITHM_STYLE.items():
                rows = _cell(examples, map=map_name, slip=slip, slip_model=model, alpha=alpha,
                             algorithm=algorithm, reading=_reading_of(examples, alpha)).sort_values("episode")
                ax.plot(rows["episode"], rows[pair], color=style["color"], linestyle=style["linestyle"],
                        linewidth=0.9)
            ref = _cell(references, map=map_name, slip=slip, slip_model=model)
            if len(ref):
                ax.axhline(float(ref[star].iloc[0]), color="#555555", linestyle="--", linewidth=0.8,
                           zorder=0)
            if r == 0:
                ax.set_title(world_label(slip, model), fontsize=9)
            if c == 0:
                ax.set_ylabel(f"alpha = {alpha:g}", fontsize=9)
            ax.tick_params(labelsize=7)
    s, a = pair.removeprefix("q_").split("_")
    handles = [Line2D([], [], color=st["color"], linestyle=st["linestyle"], label=st["label"])
               for st in ALGORITHM_STYLE.values()]
    handles.append(Line2D([], [], color="#555555", linestyle="--", linewidth=0.8,
                          label=f"optimal value Q*({s},{a}) of the world"))
    fig.legend(handles=handles, loc="upper center", ncol=len(handles), fontsize=8, frameon=False)
    fig.supxlabel("episode", fontsize=9)
    fig.supylabel(f"QN({s},{a}) after each episode, {map_name}, seed {seed}", fontsize=9)
    fig.tight_layout(rect=(0.01, 0.0, 1.0, 0.94))
    return fig


def _reading_of(examples: pd.DataFrame, alpha: float) -> str:
    """The reading whose runs have learning rate ``alpha`` and otherwise the default readings."""
    rows = examples[(examples["alpha"] == alpha) & examples["fail_ends_episode"]
                    & ~examples["q_normal_on_fail"].astype(bool)]
    return str(rows["reading"].iloc[0])
