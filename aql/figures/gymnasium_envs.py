"""Figures of the Gymnasium notebook: the worlds, the learning curves, when runs converge.

Each function takes what the notebook computed (no experiment runs here).
Curves are keyed by (algorithm, reading); Q-learning is drawn solid and the
accelerated algorithm dotted, as the paper draws them, the accelerated
algorithm under METHOD.md #4's alternative dash-dotted, as in Fig. 4's notebook,
and under #4's with #10's (the greedy run over QN) dashed.
"""

from __future__ import annotations

import textwrap

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from matplotlib.colors import ListedColormap
from matplotlib.ticker import FixedLocator, NullLocator

from . import ALGORITHM_STYLE
from ..analysis.gymnasium_envs import short_reading
from .fig4 import VARIANT_STYLE

DEFAULT_READING = "default readings"
CELL_LETTERS = ("F", "S", "G", "H", "C")  # a free cell, the start, the goal, a hole, the cliff
CELL_COLORS = {"F": "#ffffff", "S": "#8fd18f", "G": "#f4d03f", "H": "#4a4a4a", "C": "#4a4a4a"}


def curve_style(algorithm: str, reading: str) -> dict:
    """Label, colour and line style of a curve: the paper's two, the #4 alternative, or #4's with
    #10's."""
    if algorithm == "aql" and reading != DEFAULT_READING:
        variant = "aql_qnof_greedy_qn" if "#10" in reading else "aql_qnof"
        return {**VARIANT_STYLE[variant], "label": f"accelerated Q-learning, {reading}"}
    return ALGORITHM_STYLE[algorithm]


def curves_drawn(table: pd.DataFrame) -> list[tuple[str, str]]:
    """The (algorithm, reading) curves to draw: Q-learning once (its runs are the same under every
    reading), the accelerated algorithm under each reading."""
    pairs = list(dict.fromkeys(zip(table["algorithm"], table["reading"])))
    return [p for p in pairs if p[0] == "ql" and p[1] == DEFAULT_READING] + \
        [p for p in pairs if p[0] == "aql"]


def _zorder(algorithm: str, reading: str) -> float:
    """The paper's two curves above the #4 alternative, so that a dotted curve lying on the
    dash-dotted one stays visible."""
    return 2.0 if algorithm == "aql" and reading != DEFAULT_READING else 3.0


# --- the worlds -------------------------------------------------------------------------

def world_cells(external, fail_letter: str = "H") -> np.ndarray:
    """The letters of a world read from FrozenLake or CliffWalking, rows from the top: S the start,
    G the goal, ``fail_letter`` a fail cell (H a hole, C the cliff), F any other cell."""
    base = external.env.unwrapped
    shape = base.desc.shape if hasattr(base, "desc") else tuple(base.shape)
    world = external.world
    cells = np.full(world.valid.shape[0], "F", dtype="<U1")
    cells[world.is_fail] = fail_letter
    cells[world.is_goal] = "G"
    cells[world.start] = "S"
    return cells.reshape(shape)


def plot_worlds(worlds: list[tuple[str, np.ndarray, int]]) -> plt.Figure:
    """Each world's cells (:func:`world_cells`) with its state numbers as the environment counts
    them: row by row from the top-left, the first state of each row on the left. ``worlds``:
    (title, cells, shortest path) per panel."""
    n = len(worlds)
    widths = [cells.shape[1] for _, cells, _ in worlds]
    fig, axes = plt.subplots(1, n, figsize=(2.3 * n + 2.2, 3.6),
                             gridspec_kw={"width_ratios": [max(w, 8) for w in widths]})
    axes = np.atleast_1d(axes)
    cmap = ListedColormap([CELL_COLORS[c] for c in CELL_LETTERS])
    for ax, (title, cells, shortest) in zip(axes, worlds):
        nrow, ncol = cells.shape
        codes = np.vectorize(CELL_LETTERS.index)(cells)
        ax.imshow(codes, cmap=cmap, vmin=0, vmax=len(CELL_LETTERS) - 1, interpolation="nearest")
        for (r, c), letter in np.ndenumerate(cells):
            if letter != "F":
                ax.text(c, r, letter, ha="center", va="center", fontsize=7,
                        color="white" if letter in ("H", "C") else "black")
        ax.set_xticks(np.arange(-0.5, ncol), minor=True)
        ax.set_yticks(np.arange(-0.5, nrow), minor=True)
        ax.grid(which="minor", color="#b0b0b0", linewidth=0.5)
        ax.tick_params(which="minor", length=0)
        ax.set_xticks(np.arange(ncol))
        ax.set_xticklabels([str(c) for c in range(ncol)], fontsize=6)
        ax.xaxis.tick_top()
        ax.set_yticks(np.arange(nrow))
        ax.set_yticklabels([str(r * ncol) for r in range(nrow)], fontsize=6)
        ax.set_title("\n".join(textwrap.wrap(title, 30)) + f"\nshortest path {shortest} actions",
                     fontsize=8, pad=14)
    axes[0].set_ylabel("state of the row's first cell", fontsize=7)
    fig.text(0.5, 0.02, "column (state = the row's first state + column); S start, G goal, "
             "H hole (FrozenLake), C cliff (CliffWalking), white: a free (frozen) cell",
             ha="center", fontsize=7.5)
    fig.tight_layout(rect=(0, 0.05, 1, 1))
    return fig


# --- learning curves ---------------------------------------------------------------------

def _log_length_axis(ax, cap: int, optimum: int) -> None:
    ax.set_yscale("log")
    ax.set_ylim(optimum * 0.8, cap * 1.5)
    ticks = sorted({optimum, 20, 50, 100, 200, 500, cap})
    ax.yaxis.set_major_locator(FixedLocator(ticks))
    ax.yaxis.set_minor_locator(NullLocator())
    ax.set_yticklabels([f"{cap} (no goal)" if t == cap else str(t) for t in ticks], fontsize=7)
    ax.axhline(cap, color="#999999", linewidth=0.6, linestyle="--", zorder=0)
    ax.axhline(optimum, color="#999999", linewidth=0.6, linestyle="--", zorder=0)


def _tau_floor(ax, episode: int) -> None:
    ax.axvline(episode, color="#bbbbbb", linewidth=0.8, zorder=0)
    ax.annotate(f"tau = 1 from\nepisode {episode}", (episode, 1.0), xycoords=("data", "axes fraction"),
                xytext=(3, -3), textcoords="offset points", va="top", fontsize=6.5, color="#777777")


LEGEND_COLUMNS = 2  # the readings' labels are long: two to a row stay inside the figure
LEGEND_ROW_INCHES = 0.2


def _finish(fig: plt.Figure, axes, n: int) -> plt.Figure:
    """Blank the panels past the n-th; one legend along the bottom, from the first panel, with
    the room its rows take kept free of the panels."""
    for ax in list(axes.flat)[n:]:
        ax.axis("off")
    handles, labels = axes.flat[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=LEGEND_COLUMNS, fontsize=8, frameon=False)
    rows = -(-len(labels) // LEGEND_COLUMNS)
    legend_height = (rows * LEGEND_ROW_INCHES + 0.1) / fig.get_figheight()
    fig.tight_layout(rect=(0, legend_height, 1, 1))
    return fig


def plot_learning_curves(lengths: pd.DataFrame, success: pd.DataFrame, panels: list[dict],
                         cap: int, tau_floor_episode: int) -> plt.Figure:
    """One panel per world: the greedy run's length per episode (median over seeds, the band
    between the quartiles; log scale, ``cap`` = no goal), or, for a world whose ``panel['success']``
    is set, the share of the episode's greedy runs that reach the goal (the mean over seeds, the
    success rate, with the band between the seeds' quartiles). ``panels``: dicts with ``map``,
    ``title``, ``optimum``, ``success``."""
    n = len(panels)
    cols = 3
    rows = int(np.ceil(n / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(13, 3.6 * rows + 0.9), squeeze=False)
    for ax, panel in zip(axes.flat, panels):
        table = success if panel["success"] else lengths
        part = table[table["map"] == panel["map"]]
        for algorithm, reading in curves_drawn(part):
            c = part[(part["algorithm"] == algorithm) & (part["reading"] == reading)]
            style, z = curve_style(algorithm, reading), _zorder(algorithm, reading)
            ax.fill_between(c["episode"], c["q1"], c["q3"], color=style["color"], alpha=0.13,
                            linewidth=0, zorder=z - 1)
            ax.plot(c["episode"], c["mean" if panel["success"] else "median"], color=style["color"],
                    linestyle=style["linestyle"], linewidth=1.6, label=style["label"], zorder=z)
        if panel["success"]:
            ax.set_ylim(-0.02, 1.02)
            ax.set_ylabel("share of the greedy runs reaching the goal\n(mean over seeds)", fontsize=8)
        else:
            _log_length_axis(ax, cap, panel["optimum"])
            ax.set_ylabel("greedy actions to goal (log scale)", fontsize=8)
        _tau_floor(ax, tau_floor_episode)
        ax.set_xlim(0, part["episode"].max() + 1)
        ax.set_xlabel("episode", fontsize=8)
        ax.set_title(panel["title"], fontsize=9, loc="left")
        ax.tick_params(labelsize=7)
    return _finish(fig, axes, n)


def plot_convergence(converged: pd.DataFrame, panels: list[dict]) -> plt.Figure:
    """One panel per world: the share of runs (seeds) converged by each episode (METHOD.md #12's
    rule 'stable', or #21's success rule in the slippery world; ``panel['rule']``)."""
    n = len(panels)
    cols = 3
    rows = int(np.ceil(n / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(13, 3.2 * rows + 0.9), squeeze=False, sharey=True)
    for ax, panel in zip(axes.flat, panels):
        part = converged[converged["map"] == panel["map"]]
        for algorithm, reading in curves_drawn(part):
            c = part[(part["algorithm"] == algorithm) & (part["reading"] == reading)]
            style = curve_style(algorithm, reading)
            ax.step(c["episode"], c["share_converged"], where="post", color=style["color"],
                    linestyle=style["linestyle"], linewidth=1.6, label=style["label"],
                    zorder=_zorder(algorithm, reading))
        ax.axhline(0.5, color="#bbbbbb", linewidth=0.7, zorder=0)
        ax.set_ylim(-0.02, 1.02)
        ax.set_xlim(0, part["episode"].max() + 1)
        ax.set_xlabel("episode", fontsize=8)
        ax.set_title(f"{panel['title']}\nrule: {panel['rule']}", fontsize=9, loc="left")
        ax.tick_params(labelsize=7)
    for row in axes:
        row[0].set_ylabel("share of runs converged by then", fontsize=8)
    return _finish(fig, axes, n)


def plot_training_failures(fails: pd.DataFrame, panels: list[dict]) -> plt.Figure:
    """One panel per world: moves into a fail state so far, per episode (median over seeds and the
    band between the quartiles; log scale, 0 drawn at the axis' foot)."""
    n = len(panels)
    cols = 3
    rows = int(np.ceil(n / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(13, 3.2 * rows + 0.9), squeeze=False)
    for ax, panel in zip(axes.flat, panels):
        part = fails[fails["map"] == panel["map"]]
        for algorithm, reading in curves_drawn(part):
            c = part[(part["algorithm"] == algorithm) & (part["reading"] == reading)]
            style = curve_style(algorithm, reading)
            z = _zorder(algorithm, reading)
            ax.fill_between(c["episode"], c["q1"].clip(lower=0.8), c["q3"].clip(lower=0.8),
                            color=style["color"], alpha=0.13, linewidth=0, zorder=z - 1)
            ax.plot(c["episode"], c["median"].clip(lower=0.8), color=style["color"],
                    linestyle=style["linestyle"], linewidth=1.6, label=style["label"], zorder=z)
        ax.set_yscale("log")
        ax.set_ylim(0.8, None)
        ax.set_xlim(0, part["episode"].max() + 1)
        ax.set_xlabel("episode", fontsize=8)
        ax.set_ylabel("fail moves so far (log scale)", fontsize=8)
        ax.set_title(panel["title"], fontsize=9, loc="left")
        ax.tick_params(labelsize=7)
    return _finish(fig, axes, n)


# --- text alternatives ---------------------------------------------------------------------

def _first_episode(curve: pd.DataFrame, column: str, test) -> str:
    hits = curve[test(curve[column])]
    return "never" if hits.empty else f"episode {int(hits['episode'].iloc[0])}"


def _short_label(algorithm: str, reading: str) -> str:
    return ("Q-learning" if algorithm == "ql" else
            "accelerated" if reading == DEFAULT_READING else f"accelerated ({short_reading(reading)})")


def learning_curves_alt(lengths: pd.DataFrame, success: pd.DataFrame, panels: list[dict]) -> str:
    """What :func:`plot_learning_curves` shows, in words, from its data: per world, the first
    episode at which each curve's median reaches the shortest path, or, where the success rate is
    drawn, the first episode at which it reaches one half and its value in the last episode."""
    parts = []
    for panel in panels:
        table = success if panel["success"] else lengths
        part = table[table["map"] == panel["map"]]
        bits = []
        for algorithm, reading in curves_drawn(part):
            c = part[(part["algorithm"] == algorithm) & (part["reading"] == reading)]
            if panel["success"]:
                when = _first_episode(c, "mean", lambda x: x >= 0.5)
                final = c["mean"].iloc[-1]
                bits.append(f"{_short_label(algorithm, reading)} {when} (last episode: {final:.2f})")
            else:
                bits.append(f"{_short_label(algorithm, reading)} "
                            f"{_first_episode(c, 'median', lambda x: x <= panel['optimum'])}")
        what = ("success rate (mean share of greedy runs reaching the goal) first at or above 0.5"
                if panel["success"]
                else f"median greedy length first at the shortest path, {panel['optimum']} actions")
        parts.append(f"{panel['title']}, {what}: " + ", ".join(bits))
    return ("Learning curves, one panel per world: the greedy length's median over seeds, or the "
            "success rate, with the band between the quartiles; Q-learning solid, the accelerated algorithm dotted, under METHOD.md #4's "
            "alternative dash-dotted, under #4's with #10's dashed. " + "; ".join(parts) + ".")


def convergence_alt(converged: pd.DataFrame, panels: list[dict]) -> str:
    """What :func:`plot_convergence` shows: per world, each curve's share converged at the end and
    the episode by which half the runs have converged."""
    parts = []
    for panel in panels:
        part = converged[converged["map"] == panel["map"]]
        bits = []
        for algorithm, reading in curves_drawn(part):
            c = part[(part["algorithm"] == algorithm) & (part["reading"] == reading)]
            half = _first_episode(c, "share_converged", lambda x: x >= 0.5)
            bits.append(f"{_short_label(algorithm, reading)} {c['share_converged'].iloc[-1]:.0%} "
                        + ("(fewer than half ever)" if half == "never" else f"(half by {half})"))
        parts.append(f"{panel['title']}: " + ", ".join(bits))
    return ("Share of runs converged by each episode, one panel per world; Q-learning solid, the "
            "accelerated algorithm dotted, under METHOD.md #4's alternative dash-dotted, under #4's with "
            "#10's dashed. Converged at "
            "the end: " + "; ".join(parts) + ".")


def failures_alt(fails: pd.DataFrame, panels: list[dict]) -> str:
    """What :func:`plot_training_failures` shows: per world, each curve's median of fail moves by
    the last episode."""
    parts = []
    for panel in panels:
        part = fails[fails["map"] == panel["map"]]
        bits = [f"{_short_label(a, r)} "
                f"{part[(part['algorithm'] == a) & (part['reading'] == r)]['median'].iloc[-1]:.0f}"
                for a, r in curves_drawn(part)]
        parts.append(f"{panel['title']}: " + ", ".join(bits))
    return ("Moves into a fail state so far, per episode, median over seeds (log scale); Q-learning "
            "solid, the accelerated algorithm dotted, under METHOD.md #4's alternative dash-dotted, "
            "under #4's with #10's dashed. "
            "By the last episode: " + "; ".join(parts) + ".")


def worlds_alt(worlds: list[tuple[str, np.ndarray, int]]) -> str:
    """What :func:`plot_worlds` draws, in words, from the cells."""
    parts = []
    for title, cells, shortest in worlds:
        title = " ".join(title.split())
        nrow, ncol = cells.shape
        flat = cells.ravel()
        start, goal = int(np.flatnonzero(flat == "S")[0]), int(np.flatnonzero(flat == "G")[0])
        parts.append(f"{title}: {nrow} x {ncol}, start at state {start}, goal at {goal}, "
                     f"{int(np.isin(flat, ('H', 'C')).sum())} fail cells, shortest path {shortest} actions")
    return ("The worlds, states numbered row by row from the top-left. " + "; ".join(parts) + ".")
