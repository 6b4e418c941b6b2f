"""Fig. 4: greedy actions-to-goal per episode, Q-learning (solid) against the accelerated algorithm (dotted).

:func:`plot_learning_curve` takes the per-episode aggregates the notebook
computed (no experiment runs here): (a) one seed, as the paper shows,
(b) the median and interquartile band over many seeds, (c) the share of
seeds whose greedy run reaches a goal. The y axis of (a) and (b) is
logarithmic so that the cap (1000 = failed or looped) and the plateau near
33-35 actions are both readable. The paper's claims are drawn as stars at
(episode, actions) with a vertical marker.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from matplotlib.ticker import FixedLocator, NullLocator

from . import ALGORITHM_STYLE

# A reading other than METHOD.md's default, drawn beside the two algorithms (not one of the paper's curves).
VARIANT_STYLE = {
    "aql_qnof": {
        "label": "accelerated, QN also updated on a fail move (METHOD.md #4 alt.)",
        "color": "#7d3c98", "linestyle": "-.",
    },
    "aql_qnof_greedy_qn": {
        "label": "accelerated, QN also updated on a fail move, greedy run over QN (METHOD.md #4, #10 alt.)",
        "color": "#d35400", "linestyle": "--",
    },
}
VARIANT_STYLE["aql_qnof_greedy_normal"] = VARIANT_STYLE["aql_qnof_greedy_qn"]  # the Fig. 4 notebook's name
STYLES = {**ALGORITHM_STYLE, **VARIANT_STYLE}


def _style(variant: str) -> dict:
    return STYLES[variant]


def _log_axis(ax, cap: int, optimum: int | None) -> None:
    ax.set_yscale("log")
    ax.set_ylim(25, cap * 1.45)
    ticks = [30, 40, 50, 70, 100, 200, 500, cap]
    ax.yaxis.set_major_locator(FixedLocator(ticks))
    ax.yaxis.set_minor_locator(NullLocator())
    ax.set_yticklabels([str(t) if t != cap else f"{cap}\n(failed)" for t in ticks], fontsize=8)
    ax.axhline(cap, color="#999999", linewidth=0.6, linestyle="--", zorder=0)
    if optimum is not None:
        ax.axhline(optimum, color="#999999", linewidth=0.6, linestyle="--", zorder=0)
        ax.annotate(f"shortest safe path: {optimum}", (1.0, optimum), xycoords=("axes fraction", "data"),
                    xytext=(-4, -9), textcoords="offset points", ha="right", fontsize=7,
                    color="#666666")
    ax.set_ylabel("greedy actions to goal (log scale)")


def _paper_marks(ax, paper: dict, on_curve: bool = True) -> None:
    """Vertical marker at the paper's convergence episode; a star at (episode, actions)."""
    for algorithm, claim in paper.items():
        style = ALGORITHM_STYLE[algorithm]
        episode, steps = claim["convergence_episode"], claim["final_greedy_steps"]
        ax.axvline(episode, color=style["color"], linewidth=0.9, linestyle=(0, (2, 2)),
                   alpha=0.6, zorder=1)
        if on_curve:
            ax.plot(episode, steps, marker="*", markersize=12, color=style["color"],
                    markeredgecolor="black", markeredgewidth=0.6, linestyle="none", zorder=5)
            ax.annotate(f"paper: episode {episode}, {steps} actions", (episode, steps), xytext=(7, -12),
                        textcoords="offset points", fontsize=7, color=style["color"])


def _annotate_example(ax, run: pd.DataFrame, color: str, text: str, cap: int, side: str, lift: int = 22) -> None:
    """Mark where the example run's greedy length settles, with a short text beside it (on ``side``,
    unless that runs off the axes: then on the other), ``lift`` points above it."""
    steps = run["greedy_steps"].to_numpy()
    episodes = run["episode"].to_numpy()
    if steps[-1] >= cap:
        ax.annotate(text, (episodes[-1], cap), xytext=(-4, 7), textcoords="offset points",
                    ha="right", va="bottom", fontsize=7.5, color=color)
        return
    differs = np.flatnonzero(steps != steps[-1])
    at = int(differs[-1] + 1) if differs.size else 0
    x, y = episodes[at], steps[at]
    ax.plot(x, y, marker="o", markersize=5, markerfacecolor="white", markeredgecolor=color,
            markeredgewidth=1.3, zorder=6)
    if side == "left" and x < 0.3 * episodes[-1]:
        side = "right"
    elif side == "right" and x > 0.7 * episodes[-1]:
        side = "left"
    dx = 10 if side == "right" else -10
    ax.annotate(text, (x, y), xytext=(dx, lift), textcoords="offset points", fontsize=7.5,
                color=color, ha="left" if side == "right" else "right", va="bottom",
                arrowprops={"arrowstyle": "-", "color": color, "linewidth": 0.7})


def learning_curve_alt_text(curves: pd.DataFrame, example_notes: dict, paper: dict, cap: int = 1000,
                            example_seed: int = 0, n_seeds: int | None = None) -> str:
    """What :func:`plot_learning_curve` draws, in words, from the same data."""
    variants = [v for v in STYLES if v in set(curves["variant"])]
    last = curves[curves["episode"] == curves["episode"].max()].set_index("variant")
    styles = {"-": "solid", ":": "dotted", "-.": "dash-dotted"}

    def name(v):
        return f"{STYLES[v]['label']} ({styles.get(STYLES[v]['linestyle'], 'dashed')})"

    def length(x):
        return f"{cap} (no goal)" if x >= cap else f"{x:.0f}"

    episode = int(curves["episode"].max())
    return (
        f"Three panels against the episode, 1 to {episode}, greedy actions to a goal on a log scale, "
        f"{cap} standing for a greedy run that fails or loops. "
        f"(a) One run, seed {example_seed}: " + "; ".join(
            f"{name(v)}, {example_notes[v].removeprefix('ours: ')}" for v in variants if v in example_notes)
        + f". (b) The median and interquartile band over {n_seeds} seeds; at episode {episode} the median is "
        + ", ".join(f"{length(last.loc[v, 'median'])} for {STYLES[v]['label']}" for v in variants)
        + f". (c) The share of seeds whose greedy run reaches a goal; at episode {episode} "
        + ", ".join(f"{100 * last.loc[v, 'reach_fraction']:.0f}% for {STYLES[v]['label']}" for v in variants)
        + ". Stars and dashed verticals mark the paper's claims: " + "; ".join(
            f"{ALGORITHM_STYLE[a]['label']} after episode {c['convergence_episode']} with "
            f"{c['final_greedy_steps']} actions" for a, c in paper.items()) + ".")


def plot_learning_curve(
    curves: pd.DataFrame,
    example: pd.DataFrame,
    paper: dict,
    cap: int = 1000,
    optimum: int | None = None,
    example_seed: int = 0,
    n_seeds: int | None = None,
    example_notes: dict | None = None,
    world: str = "",
):
    """The learning graph of Fig. 4 and the spread over seeds.

    ``curves``: one row per (variant, episode) with ``median``, ``q1``, ``q3``
    (greedy actions over seeds) and ``reach_fraction`` (share of seeds whose
    greedy run reached a goal). ``example``: one row per (variant, episode)
    with ``greedy_steps`` of the example seed. Variants are 'ql', 'aql'
    (the paper's two curves) and optionally 'aql_qnof'. ``paper`` is
    :data:`aql.analysis.convergence.PAPER`. ``example_notes`` maps a variant to a short
    text written beside its curve in (a), e.g. our convergence episode. ``world``: the map, when
    it is not our reconstruction (a drawn world, named in the title).
    """
    variants = [v for v in STYLES if v in set(curves["variant"])]
    fig, axes = plt.subplots(
        3, 1, figsize=(9, 11.5), sharex=True, layout="constrained",
        gridspec_kw={"height_ratios": [1, 1, 0.55]},
    )
    ax_a, ax_b, ax_c = axes
    notes = example_notes or {}
    width = lambda v: 1.1 if v in VARIANT_STYLE else 1.7

    for i, v in enumerate(variants):
        run = example[example["variant"] == v].sort_values("episode")
        style = _style(v)
        ax_a.plot(run["episode"], run["greedy_steps"], color=style["color"],
                  linestyle=style["linestyle"], linewidth=width(v), label=style["label"],
                  zorder=3 if v == "aql" else 2)
        if v in notes:
            _annotate_example(ax_a, run, style["color"], notes[v], cap,
                              "left" if v in VARIANT_STYLE else "right", lift=22 + 14 * max(0, i - 2))
    _log_axis(ax_a, cap, optimum)
    _paper_marks(ax_a, paper)
    ax_a.set_title(f"(a) one run (seed {example_seed}), as the paper shows", fontsize=10, loc="left")

    for v in variants:
        agg = curves[curves["variant"] == v].sort_values("episode")
        style = _style(v)
        ax_b.fill_between(agg["episode"], agg["q1"], agg["q3"], color=style["color"],
                          alpha=0.10 if v in VARIANT_STYLE else 0.22, linewidth=0)
        ax_b.plot(agg["episode"], agg["median"], color=style["color"], linestyle=style["linestyle"],
                  linewidth=width(v), zorder=3 if v == "aql" else 2)
    _log_axis(ax_b, cap, optimum)
    _paper_marks(ax_b, paper)
    seeds_text = f" over {n_seeds} seeds" if n_seeds else " over seeds"
    ax_b.set_title(f"(b) median (line) and interquartile band (shaded){seeds_text}",
                   fontsize=10, loc="left")

    for v in variants:
        agg = curves[curves["variant"] == v].sort_values("episode")
        style = _style(v)
        ax_c.plot(agg["episode"], 100 * agg["reach_fraction"], color=style["color"],
                  linestyle=style["linestyle"], linewidth=width(v))
    _paper_marks(ax_c, paper, on_curve=False)
    ax_c.set_ylim(-4, 104)
    ax_c.set_yticks([0, 25, 50, 75, 100])
    ax_c.set_ylabel("seeds reaching a goal (%)")
    ax_c.set_xlabel("episode")
    ax_c.set_title("(c) share of seeds whose greedy run reaches a goal", fontsize=10, loc="left")
    ax_c.set_xlim(0, int(curves["episode"].max()) + 1)

    for ax in axes:
        ax.grid(axis="x", color="#e5e5e5", linewidth=0.6)
    ax_c.grid(axis="y", color="#e5e5e5", linewidth=0.6)

    handles, _ = ax_a.get_legend_handles_labels()
    handles += [
        plt.Line2D([], [], marker="*", markersize=11, color=ALGORITHM_STYLE[a]["color"],
                   markeredgecolor="black", markeredgewidth=0.6, linestyle=(0, (2, 2)), linewidth=0.9,
                   label=f"paper, {ALGORITHM_STYLE[a]['label']}: after episode "
                         f"{c['convergence_episode']} with {c['final_greedy_steps']} actions")
        for a, c in paper.items()
    ]
    fig.legend(handles=handles, loc="outside lower center", ncol=2 if len(variants) <= 3 else 1, fontsize=7.5,
               frameon=False)
    fig.suptitle(
        "Fig. 4: learning graph between conventional Q-learning and the proposed algorithm"
        + (f"\nin {world}" if world else "") + "\n"
        f"greedy run after each episode; a run that enters a fail state or loops counts as {cap}\n"
        "(METHOD.md #11); stars and dashed verticals: the paper's claims",
        fontsize=10,
    )
    return fig
