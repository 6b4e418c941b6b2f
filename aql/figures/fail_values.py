"""The figure of the Tables I and II notebook: the ramps of eq. (5), eq. (2), and what (2) does to the
weight of a failed move in (3)."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from . import ALGORITHM_STYLE


def fail_values_alt_text(ramps: pd.DataFrame, weights: pd.DataFrame, c: int, p_min: float, p_max: float,
                         tau_cross: float | None = None, q_after_fail: float = -90.0) -> str:
    """What :func:`plot_fail_values` draws, in words, from the same data."""
    levels = sorted(int(v) for v in ramps["l"].unique())
    taus = weights["tau"]
    text = (f"Three panels. (a) Eq. (5): pF against the position i - m in the blamed trace, one curve per l of "
            f"eq. (4) with c = {c} (l = {', '.join(map(str, levels))}), each rising geometrically from pmin = "
            f"{p_min:g} at i = m - l to pmax = {p_max:g} at i = m. (b) Eq. (2): -QF = -tau ln(1 - pF) against pF "
            "on a log scale, one curve per tau, proportional to tau. (c) The weight of a move known to fail in "
            f"the Boltzmann choice (3), relative to an untried move, against tau from {taus.max():g} down to "
            f"{taus.min():g} (log scales): flat at 1 - pF for the accelerated agent ({1 - p_max:.2g} for pmax, "
            f"{1 - p_min:.2g} for pmin), falling as exp({q_after_fail:g}/tau) for Q-learning")
    if tau_cross is not None:
        text += f", which drops below 1 - pmax at tau = {tau_cross:.1f}"
    return text + "."


def plot_fail_values(ramps: pd.DataFrame, q_fail_curves: pd.DataFrame, weights: pd.DataFrame,
                     c: int, p_min: float, p_max: float, tau_cross: float | None = None,
                     q_after_fail: float = -90.0):
    """Three panels. ``ramps``: l, offset (i - m), p_fail. ``q_fail_curves``: tau, p_fail, q_fail.
    ``weights``: tau, algorithm ('ql'/'aql'), label, weight (of a known fail move in (3),
    relative to an untried move). ``tau_cross``: where Q-learning's curve crosses 1 - pmax;
    ``q_after_fail``: Q-learning's value of a move after one failure, for the title."""
    fig, axes = plt.subplots(1, 3, figsize=(15, 5.0), layout="constrained")
    ax = axes[0]
    levels = sorted(ramps["l"].unique())
    colors = plt.cm.viridis(np.linspace(0.0, 0.85, len(levels)))
    for l, color in zip(levels, colors):
        part = ramps[ramps["l"] == l].sort_values("offset")
        if len(part) == 1:  # l = 0: the single pair i = m, at pmax
            ax.plot(part["offset"], part["p_fail"], marker="o", markersize=14, markerfacecolor="none",
                    markeredgewidth=1.8, linestyle="none", color=color, label=f"l = {l} (only i = m)")
        else:
            ax.plot(part["offset"], part["p_fail"], marker="o", color=color, label=f"l = {l}")
    left = ramps["offset"].min()
    for value, name, dy in ((p_min, "pmin", -0.045), (p_max, "pmax", 0.02)):
        ax.axhline(value, color="#999999", linewidth=0.7, linestyle="--", zorder=0)
        ax.text(left, value + dy, f"{name} = {value:g}", fontsize=8, color="#555555")
    ax.set_xlabel("position in the trace, i - m (0: the move into the fail state)")
    ax.set_ylabel("failure probability pF_i")
    ax.set_ylim(0, 1)
    ax.set_xlim(left - 0.4, 0.4)
    ax.set_xticks(np.arange(left, 1))
    ax.set_title(f"(a) eq. (5): pF from i = m - l to m, each l of eq. (4), c = {c}", fontsize=10)
    ax.legend(title="l by eq. (4)", fontsize=8, title_fontsize=8, loc="upper left",
              bbox_to_anchor=(0.0, 0.88))

    ax = axes[1]
    taus = sorted(q_fail_curves["tau"].unique())
    tau_colors = plt.cm.plasma(np.linspace(0.0, 0.8, len(taus)))
    for tau, color in zip(taus, tau_colors):
        part = q_fail_curves[q_fail_curves["tau"] == tau].sort_values("p_fail")
        ax.plot(part["p_fail"], -part["q_fail"], color=color, label=f"tau = {tau:g}")
    ax.set_yscale("log")
    ax.set_xlim(0, p_max)
    ax.set_xlabel("failure probability pF")
    ax.set_ylabel("-QF = -tau ln(1 - pF)  (log scale)")
    ax.set_title("(b) eq. (2): the fail value QF, proportional to tau", fontsize=10)
    ax.legend(fontsize=8, loc="lower right")

    ax = axes[2]
    for (algorithm, label), part in weights.groupby(["algorithm", "label"], sort=True):
        style = ALGORITHM_STYLE[algorithm]
        faint = algorithm == "aql" and "pmin" in label
        ax.plot(part["tau"], part["weight"], color=style["color"], linestyle=style["linestyle"],
                linewidth=1.4 if faint else 2.2, alpha=0.55 if faint else 1.0,
                label=f"{style['label']}: {label}")
    if tau_cross is not None:
        ax.axvline(tau_cross, color="#777777", linewidth=0.8, linestyle="--", zorder=0)
        ax.annotate(f"tau = {tau_cross:.1f}", (tau_cross, 1e-3), xytext=(5, 0),
                    textcoords="offset points", fontsize=8, color="#555555")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_ylim(1e-6, 3)
    ax.set_xlabel("temperature tau of eq. (6), log scale (falls over the episodes)")
    ax.set_ylabel("weight of the move in eq. (3), relative to an untried move")
    ax.set_title("(c) a move known to fail, in the Boltzmann choice (3)", fontsize=10)
    ax.legend(fontsize=8, loc="lower right")
    fig.suptitle(
        "Eqs. (5) and (2) worked out. By (2), exp(QF/tau) = 1 - pF at every tau: a blamed move keeps "
        f"at least 1 - pmax of its weight, while Q-learning's learned {q_after_fail:g} weighs "
        f"exp({q_after_fail:g}/tau)",
        fontsize=10,
    )
    return fig
