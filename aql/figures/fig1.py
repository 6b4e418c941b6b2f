"""Fig. 1: block diagram of accelerated Q-learning having fail states, drawn from code.

The paper's figure is lost; this one is drawn from the text (Sections III-A, III-B and
Table II). Each block names its equation and the aql function that computes it, so a
reader can go from the diagram to the code; :func:`check_functions` resolves every name,
so the notebook breaks if a function is renamed. Boxes and arrows are plain data
(:func:`diagram_boxes`, :func:`diagram_arrows`); :func:`plot_block_diagram` draws them
with matplotlib patches (no graphviz).
"""

from __future__ import annotations

import importlib
import inspect
import re

import matplotlib.pyplot as plt
import pandas as pd
from matplotlib.patches import FancyBboxPatch, Polygon, Rectangle

# key, title, formula (mathtext), equation, aql function(s) ("; "-separated), x, y, w, h, shape, fill
LEFT, MID, RIGHT = 3.0, 8.0, 12.8
ROWS = (10.55, 8.55, 6.85, 5.15, 3.45, 1.55)
_BOXES = [
    ("environment", "Environment: the 20 x 20 grid world",
     r"reward $r$: $+100$ goal, $-100$ fail, $0$ otherwise", "",
     "aql.world.transitions.World.next_state; aql.world.transitions.step", MID, ROWS[0], 5.6, 1.15, "box",
     "#e8f1fb"),
    ("fail_test", "s' a fail state?", "", "",
     "aql.world.transitions.World.kind", MID, ROWS[1], 3.0, 1.45, "diamond", "#fff4d6"),
    ("trace", "Trace of the episode (the memory)",
     r"last $2c+1$ pairs $(s_i, a_i)$, $m$ = its length", "",
     "aql.learners.protocol.protocol_loop", LEFT, ROWS[1], 4.4, 1.15, "box", "#fdecea"),
    ("trace_length", "Length l by eq. (4)",
     r"$l = 2c$ if $m > 2c$; $c+1$ if $m > c+1$; else $\min(c-1, m-1)$", "(4)",
     "aql.learners.equations.trace_length", LEFT, ROWS[2], 4.4, 1.15, "box", "#fdecea"),
    ("failure_probability", "pF from m - l to m by eq. (5)",
     r"$p_{F,i} = p_{min}\,\exp(\ln(p_{max}/p_{min})\,(i-(m-l))/l)$", "(5)",
     "aql.learners.equations.failure_probability", LEFT, ROWS[3], 4.4, 1.15, "box", "#fdecea"),
    ("q_fail", "Fail value QF by eq. (2)",
     r"$Q_F(s,a) = \tau\,\ln(1 - p_F(s,a))$", "(2)",
     "aql.learners.equations.q_fail", LEFT, ROWS[4], 4.4, 1.15, "box", "#fdecea"),
    ("q_normal", "Normal value QN by eq. (1)",
     r"$Q_N(s,a) \leftarrow Q_N + \alpha\,(r + \gamma\,\mathrm{max}_{a'}\,Q_N(s',a') - Q_N)$", "(1)",
     "aql.learners.equations.q_learning_target; aql.learners.equations.q_learning_update",
     RIGHT, ROWS[1], 5.3, 1.15, "box", "#e9f7ef"),
    ("q_total", "Total value, in eq. (3)", r"$Q_T = Q_N + Q_F$", "(3)",
     "aql.learners.protocol.total_values", MID, ROWS[4], 3.4, 1.15, "box", "#f2f2f2"),
    ("temperature", "Temperature by eq. (6)", r"$\tau = \max(\tau_{max} - k,\ \tau_{min})$", "(6)",
     "aql.learners.equations.temperature", LEFT, ROWS[5], 4.4, 1.15, "box", "#f2f2f2"),
    ("boltzmann", "Boltzmann action choice, eq. (3)",
     r"$p(s,a) = e^{Q_T(s,a)/\tau}\ /\ \Sigma_{a'}\, e^{Q_T(s,a')/\tau}$", "(3)",
     "aql.learners.equations.boltzmann; aql.learners.protocol.sample_action", MID, ROWS[5], 4.6, 1.15, "box",
     "#f2f2f2"),
]
BOX_COLUMNS = ["key", "title", "formula", "equation", "function", "x", "y", "w", "h", "shape",
               "fill"]

# source, source side, target, target side, route, lane, label, label x, label y, label ha
LANE = 15.7
_ARROWS = [
    ("environment", "bottom", "fail_test", "top", "v", None, "s, a, r, s'", MID + 0.15, 9.55, "left"),
    ("environment", "left", "trace", "top", "hv", None, "(s, a) at every step", 4.2, 10.75, "center"),
    ("fail_test", "left", "trace", "right", "h", None, "yes", 5.85, 8.7, "center"),
    ("fail_test", "right", "q_normal", "left", "h", None, "no", 9.82, 8.7, "center"),
    ("trace", "bottom", "trace_length", "top", "v", None, "m", LEFT + 0.12, 7.86, "left"),
    ("trace_length", "bottom", "failure_probability", "top", "v", None, "l", LEFT + 0.12, 6.0, "left"),
    ("failure_probability", "bottom", "q_fail", "top", "v", None, "pF", LEFT + 0.12, 4.3, "left"),
    ("temperature", "top", "q_fail", "bottom", "v", None, "τ", LEFT + 0.12, 2.5, "left"),
    ("q_fail", "right", "q_total", "left", "h", None, "QF(s, a)", 5.75, 3.6, "center"),
    ("q_normal", "bottom", "q_total", "right", "vh", None, "QN(s, a)", RIGHT + 0.12, 5.9, "left"),
    ("q_total", "bottom", "boltzmann", "top", "v", None, "QT(s, .)", MID + 0.12, 2.5, "left"),
    ("temperature", "right", "boltzmann", "left", "h", None, "τ", 5.45, 1.7, "center"),
    ("boltzmann", "right", "environment", "right", "hvh", LANE, "action a", 12.6, 1.7, "center"),
]
ARROW_COLUMNS = ["source", "source_side", "target", "target_side", "route", "lane", "label",
                 "label_x", "label_y", "label_ha"]

# What the diamond reads: the kind of the transition taken, as the loop tests it.
FAIL_TEST = "kind[s, a, k] == INTO_FAIL"

# The box drawn around the fail branch, and the function that carries it out.
GROUPS = [("aql.learners.protocol.blame_trace", "fail branch of Table II",
           ("trace_length", "failure_probability", "q_fail"))]


def diagram_boxes() -> pd.DataFrame:
    return pd.DataFrame(_BOXES, columns=BOX_COLUMNS)


def diagram_arrows() -> pd.DataFrame:
    return pd.DataFrame(_ARROWS, columns=ARROW_COLUMNS)


def resolve(dotted: str):
    """The object a dotted name like ``aql.learners.equations.q_fail`` names; AttributeError if gone."""
    parts = dotted.split(".")
    for split in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:split]))
        except ModuleNotFoundError:
            continue
        for name in parts[split:]:
            if not hasattr(obj, name):
                raise AttributeError(f"{dotted}: {'.'.join(parts[:split])} has no attribute "
                                     f"{name!r} (renamed? update aql/figures/fig1.py)")
            obj = getattr(obj, name)
        return obj
    raise ModuleNotFoundError(f"{dotted}: no such module")


def check_functions(boxes: pd.DataFrame, groups=GROUPS) -> pd.DataFrame:
    """One row per function named in the diagram: where it is defined, its docstring's first line."""
    names = [(key, name) for key, functions in zip(boxes["key"], boxes["function"])
             for name in functions.split("; ")]
    names += [("(group)", name) for name, _, _ in groups]
    rows = []
    for key, name in names:
        obj = resolve(name)
        plain = getattr(obj, "py_func", obj)
        if inspect.isfunction(plain):
            file = inspect.getsourcefile(plain)
            lines, first = inspect.getsourcelines(plain)
            line = first + next(i for i, text in enumerate(lines) if text.lstrip().startswith("def "))
            where = f"aql/{file.rsplit('/aql/', 1)[-1]}:{line}"
            doc = (inspect.getdoc(plain) or "").splitlines()[0] if inspect.getdoc(plain) else ""
        else:  # a field of a NamedTuple, e.g. World.kind
            where = f"field of {name.rsplit('.', 1)[0]}"
            doc = ""
        rows.append({"box": key, "function": name, "defined_at": where, "doc": doc})
    return pd.DataFrame(rows)


def diagram_alt_text(boxes: pd.DataFrame, arrows: pd.DataFrame, groups=GROUPS) -> str:
    """What :func:`plot_block_diagram` draws, in words: every block and every arrow."""
    titles = dict(zip(boxes["key"], boxes["title"]))
    blocks = "; ".join(
        f"{title}" + (f" {eq}" if eq and eq not in title else "")
        + (f", a diamond testing {FAIL_TEST}" if shape == "diamond" else "")
        + f" ({functions.replace('; ', ', ')})"
        for title, eq, functions, shape in zip(boxes["title"], boxes["equation"], boxes["function"],
                                               boxes["shape"]))
    links = "; ".join(f"{titles[s]} to {titles[t]}" + (f" ({label})" if label else "")
                      for s, t, label in zip(arrows["source"], arrows["target"], arrows["label"]))
    group = "; ".join(f"a dashed box around {', '.join(titles[k] for k in members)} marks the {what} "
                      f"({name})" for name, what, members in groups)
    return (f"Block diagram of {len(boxes)} blocks, each with its equation where it has one and the aql "
            f"name that computes it: "
            f"{blocks}. Arrows: {links}. {group[0].upper() + group[1:]}." if group else
            f"Block diagram of {len(boxes)} blocks: {blocks}. Arrows: {links}.")


# --- drawing --------------------------------------------------------------------

def _anchor(box, side: str) -> tuple[float, float]:
    x, y, w, h = box["x"], box["y"], box["w"], box["h"]
    return {"top": (x, y + h / 2), "bottom": (x, y - h / 2),
            "left": (x - w / 2, y), "right": (x + w / 2, y)}[side]


def _route(start, end, route: str, lane):
    (x0, y0), (x1, y1) = start, end
    if route in ("h", "v"):
        return [start, end]
    if route == "hv":
        return [start, (x1, y0), end]
    if route == "vh":
        return [start, (x0, y1), end]
    if route == "hvh":
        return [start, (lane, y0), (lane, y1), end]
    raise ValueError(f"unknown route {route!r}")


def plot_block_diagram(boxes: pd.DataFrame, arrows: pd.DataFrame, groups=GROUPS,
                       footnote: str = ""):
    """The block diagram: boxes (title, formula, equation, function), arrows with labels."""
    fig, ax = plt.subplots(figsize=(13.0, 9.6), layout="constrained")
    ax.set_xlim(0.0, 16.3)
    ax.set_ylim(0.45, 11.45)
    ax.set_aspect("equal")
    ax.axis("off")
    by_key = {row["key"]: row for _, row in boxes.iterrows()}
    line_color = "#333333"

    for name, what, members in groups:
        inside = [by_key[k] for k in members]
        x0 = min(b["x"] - b["w"] / 2 for b in inside) - 0.3
        x1 = max(b["x"] + b["w"] / 2 for b in inside) + 0.3
        y0 = min(b["y"] - b["h"] / 2 for b in inside) - 0.15
        y1 = max(b["y"] + b["h"] / 2 for b in inside) + 0.15
        ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, fill=False, linestyle="--",
                               linewidth=1.0, edgecolor="#c0392b", zorder=1))
        ax.text(x0 - 0.12, (y0 + y1) / 2, f"{name}\n({what})", rotation=90, ha="right",
                va="center", fontsize=8, color="#c0392b", family="monospace")

    for key, box in by_key.items():
        x, y, w, h = box["x"], box["y"], box["w"], box["h"]
        if box["shape"] == "diamond":
            ax.add_patch(Polygon([(x, y + h / 2), (x + w / 2, y), (x, y - h / 2), (x - w / 2, y)],
                                 closed=True, facecolor=box["fill"], edgecolor=line_color,
                                 linewidth=1.2, zorder=2))
            ax.text(x, y + 0.16, box["title"], ha="center", va="center", fontsize=10,
                    weight="bold", zorder=3)
            ax.text(x, y - 0.2, FAIL_TEST, ha="center", va="center", fontsize=7,
                    family="monospace", color="#1f4e99", zorder=3)
            continue
        ax.add_patch(FancyBboxPatch((x - w / 2, y - h / 2), w, h,
                                    boxstyle="round,pad=0,rounding_size=0.12",
                                    facecolor=box["fill"], edgecolor=line_color, linewidth=1.2,
                                    zorder=2))
        ax.text(x, y + h / 2 - 0.22, box["title"], ha="center", va="center", fontsize=9.5,
                weight="bold", zorder=3)
        if box["formula"]:
            ax.text(x, y + 0.0, box["formula"], ha="center", va="center", fontsize=8.5, zorder=3)
        functions = box["function"].split("; ")
        label = functions[0] if len(functions) == 1 else (
            functions[0] + ", ." + functions[1].rsplit(".", 1)[-1])
        ax.text(x, y - h / 2 + 0.2, label, ha="center", va="center", fontsize=7.5,
                family="monospace", color="#1f4e99", zorder=3)

    for _, arrow in arrows.iterrows():
        start = _anchor(by_key[arrow["source"]], arrow["source_side"])
        end = _anchor(by_key[arrow["target"]], arrow["target_side"])
        points = _route(start, end, arrow["route"], arrow["lane"])
        for (xa, ya), (xb, yb) in zip(points[:-2], points[1:-1]):
            ax.plot([xa, xb], [ya, yb], color=line_color, linewidth=1.3, solid_capstyle="butt",
                    zorder=1.5)
        ax.annotate("", xy=points[-1], xytext=points[-2], zorder=1.5,
                    arrowprops=dict(arrowstyle="-|>", color=line_color, linewidth=1.3,
                                    shrinkA=0, shrinkB=0, mutation_scale=14))
        if arrow["label"]:
            ax.text(arrow["label_x"], arrow["label_y"], arrow["label"], ha=arrow["label_ha"],
                    va="bottom" if arrow["route"] in ("h", "hvh") else "center", fontsize=8.5,
                    style="italic", color="#444444", zorder=3,
                    bbox=dict(boxstyle="square,pad=0.1", facecolor="white", edgecolor="none"))

    ax.set_title("Fig. 1 (redrawn from the text): block diagram of accelerated Q-learning "
                 "having fail states", fontsize=12, weight="bold")
    if footnote:
        fig.text(0.5, 0.005, footnote, ha="center", va="bottom", fontsize=8.5, color="#333333",
                 wrap=True)
    return fig


# --- the call graph the diagram stands for ----------------------------------------

def _aql_callees(function) -> list[tuple[str, object]]:
    """The aql functions ``function``'s body calls, in order of first call (read from its source)."""
    plain = getattr(function, "py_func", function)
    module = inspect.getmodule(plain)
    lines = inspect.getsourcelines(plain)[0]
    body = "".join(line for line in lines[1:] if not line.lstrip().startswith("#"))
    found = {}
    for name in re.findall(r"(?<![\w.])([A-Za-z_]\w*)\(", body):
        obj = getattr(module, name, None)
        target = getattr(obj, "py_func", obj)
        if name not in found and inspect.isfunction(target) and target is not plain \
                and (target.__module__ or "").startswith("aql."):
            found[name] = obj
    return list(found.items())


def call_graph(root) -> pd.DataFrame:
    """Caller -> callee edges of aql functions reachable from ``root``, depth first, each once."""
    edges, seen = [], set()

    def visit(function):
        plain = getattr(function, "py_func", function)
        seen.add(plain)
        for name, callee in _aql_callees(function):
            target = getattr(callee, "py_func", callee)
            edges.append({"caller": f"{plain.__module__}.{plain.__name__}",
                          "callee": f"{target.__module__}.{target.__name__}"})
            if target not in seen:
                visit(callee)

    visit(root)
    return pd.DataFrame(edges)


def format_call_graph(edges: pd.DataFrame, root: str, marks: dict | None = None) -> str:
    """The call graph as an indented tree from ``root``; ``marks`` appends text to a name."""
    marks = marks or {}
    children = {}
    for caller, callee in zip(edges["caller"], edges["callee"]):
        children.setdefault(caller, []).append(callee)
    out, shown = [root + marks.get(root, "")], set()

    def walk(name, prefix):
        kids = children.get(name, [])
        for i, kid in enumerate(kids):
            last = i == len(kids) - 1
            again = kid in shown and kid in children
            out.append(prefix + ("└── " if last else "├── ") + kid + marks.get(kid, "")
                       + ("  (see above)" if again else ""))
            if not again:
                shown.add(kid)
                walk(kid, prefix + ("    " if last else "│   "))

    walk(root, "")
    return "\n".join(out)
