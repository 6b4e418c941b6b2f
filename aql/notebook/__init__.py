"""What every notebook does around its computation: check parameters, write data and figures.

A notebook's ``parameters`` cell declares each parameter as
``name: type = default  # what it is``; the next cell calls
:func:`check_parameters`, which checks every annotated name against its type
and range before anything runs. Outputs go to ``data/<artefact>.csv`` (with a
JSON sidecar) and ``figures/<artefact>.png`` / ``.pdf``, deterministically,
under the repository or under ``output_dir`` when a rerun sets it.
"""

from __future__ import annotations

import html
import math
import os
import re
from pathlib import Path
from typing import NamedTuple

import matplotlib
import pandas as pd

from ..paths import DATA_DIR, FIGURES_DIR
from ..provenance import write_sidecar

matplotlib.use("Agg")  # files first; a notebook displays the PNG it wrote

import matplotlib.pyplot as plt  # noqa: E402

_TYPES = {"int": int, "float": float, "str": str, "bool": bool, "list": list, "dict": dict}
PNG_METADATA = {"Software": None}
PDF_METADATA = {"Creator": None, "Producer": None, "CreationDate": None}


class ParameterError(ValueError):
    """A notebook parameter with a wrong type or out of range."""

    def _render_traceback_(self):  # IPython shows this one line instead of a traceback
        return [f"ParameterError: {self}"]


def check_parameters(namespace: dict, ranges: dict | None = None) -> dict:
    """Check the parameters cell's names: each value against its annotation, then its range.

    An int given for a float becomes that float (refused if too large for one); every integer
    must fit in 64 bits (|value| < 2**63: numpy and the compiled loop hold no larger one), every
    float must be finite. ``ranges`` maps a name to ``(low, high)``, inclusive, either end
    ``None`` for unbounded. A value shown in a message is cut to 60 characters. Returns
    ``{name: value}`` of every parameter.
    """
    def shown(value) -> str:  # repr, cut short (a huge integer has no repr beyond 4300 digits)
        try:
            text = repr(value)
        except ValueError:
            return f"an integer of {value.bit_length()} bits"
        return text if len(text) <= 60 else f"{text[:57]}..."

    annotations = namespace.get("__annotations__", {})
    if not annotations:
        raise ParameterError("no annotated parameters found (is the parameters cell run?)")
    values = {}
    for name, annotation in annotations.items():
        kind = annotation if isinstance(annotation, str) else getattr(annotation, "__name__", "")
        expected = _TYPES.get(kind)
        value = namespace.get(name)
        if expected is float and isinstance(value, int) and not isinstance(value, bool):
            try:
                value = float(value)
            except OverflowError:
                raise ParameterError(f"parameter {name} must be finite, got {shown(value)} "
                                     "(too large for a float)") from None
        elif expected is not None and (
            not isinstance(value, expected) or (expected is int and isinstance(value, bool))
        ):
            raise ParameterError(f"parameter {name} must be {kind}, got {shown(value)} "
                                 f"({type(value).__name__})")
        if isinstance(value, int) and not isinstance(value, bool) and abs(value) >= 2**63:
            raise ParameterError(f"parameter {name} must be a 64-bit integer (|value| < 2**63), "
                                 f"got {shown(value)}")
        if isinstance(value, float) and not math.isfinite(value):
            raise ParameterError(f"parameter {name} must be finite, got {value!r}")
        values[name] = value
    for name, (low, high) in (ranges or {}).items():
        if name not in values:
            raise ParameterError(f"range given for {name!r}, which is not a parameter")
        value = values[name]
        if (low is not None and value < low) or (high is not None and value > high):
            bounds = f"[{'-inf' if low is None else low}, {'inf' if high is None else high}]"
            raise ParameterError(f"parameter {name} must be in {bounds}, got {shown(value)}")
    namespace.update(values)
    return values


class Outputs(NamedTuple):
    data: Path
    figures: Path


def output_dirs(output_dir: str = "") -> Outputs:
    """``data/`` and ``figures/`` of the repository, or of ``output_dir`` if given."""
    if not output_dir:
        return Outputs(DATA_DIR, FIGURES_DIR)
    root = Path(output_dir).expanduser().resolve()
    return Outputs(root / "data", root / "figures")


SIGNIFICANT_DIGITS = 12


def rounded(value):
    """A float kept to :data:`SIGNIFICANT_DIGITS` significant digits (other values as they are).

    numpy's vectorised ``exp``, ``log`` and sums dispatch to different instructions on different
    CPUs (AVX2, AVX-512, none), which can change a result's last digit or two; 12 of a double's
    15-17 digits survive that, so a data file written from them is the same on any machine.
    """
    if isinstance(value, float) and math.isfinite(value):  # numpy's float64 is a float too
        return float(f"{value:.{SIGNIFICANT_DIGITS}g}")
    return value


def rounded_table(table: pd.DataFrame) -> pd.DataFrame:
    """``table`` with every float, in float columns and in mixed (object) columns, :func:`rounded`."""
    table = table.copy()
    for column in table.columns:
        values = table[column]
        if pd.api.types.is_float_dtype(values.dtype):
            table[column] = values.map(rounded, na_action="ignore").astype(values.dtype)
        elif values.dtype == object:
            table[column] = values.map(rounded)
    return table


def write_data(name: str, table: pd.DataFrame, parameters: dict, output_dir: str = "") -> Path:
    """Write ``data/<name>.csv`` and its JSON sidecar (parameters, versions, code commit).

    Floats are written at :data:`SIGNIFICANT_DIGITS` significant digits (:func:`rounded`), so the
    file does not change with the CPU that computed it; the run records (Parquet, ``aql run``)
    keep every bit.
    """
    folder = output_dirs(output_dir).data
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{name}.csv"
    rounded_table(table).to_csv(path, index=False, lineterminator="\n")
    write_sidecar(path, parameters)
    return path


class FigurePaths(NamedTuple):
    png: Path
    pdf: Path


def savefig(fig, name: str, output_dir: str = "", dpi: int = 150) -> FigurePaths:
    """Write ``figures/<name>.png`` and ``.pdf`` byte-for-byte reproducibly, then close ``fig``."""
    folder = output_dirs(output_dir).figures
    folder.mkdir(parents=True, exist_ok=True)
    paths = FigurePaths(folder / f"{name}.png", folder / f"{name}.pdf")
    fig.savefig(paths.png, dpi=dpi, metadata=PNG_METADATA)
    fig.savefig(paths.pdf, metadata=PDF_METADATA)
    plt.close(fig)
    return paths


def show_figure(paths: FigurePaths, alt: str):
    """Display a figure's PNG in the notebook with ``alt`` as its text alternative (what a reader
    who cannot see it should know: what is plotted, what it shows).

    The notebook embeds :func:`embedded_png` of the file, the same pixels in a palette of 256
    colours, about a third of the bytes; ``figures/`` keeps the file as written."""
    from IPython.display import Image, display

    display(Image(data=embedded_png(paths.png), format="png", alt=alt))


EMBED_COLOURS = 256


def embedded_png(path: Path) -> bytes:
    """The PNG at ``path`` as a notebook embeds it: the same size in pixels, quantised to a
    palette of :data:`EMBED_COLOURS` colours (median cut, no dithering, which would only add
    noise to flat plot colours), written by Pillow with ``optimize``: a figure's anti-aliased
    edges and colour maps lose nothing a reader sees, and the base64 in the notebook shrinks about
    threefold (a notebook's bytes were 86% PNG). Deterministic for a given Pillow."""
    import io

    from PIL import Image

    with Image.open(path) as image:
        image.load()
        if image.mode == "RGBA" and image.getextrema()[3][0] < 255:  # see-through: keep alpha
            palette = image.quantize(EMBED_COLOURS, method=Image.Quantize.FASTOCTREE,
                                     dither=Image.Dither.NONE)
        else:
            palette = image.convert("RGB").quantize(EMBED_COLOURS, method=Image.Quantize.MEDIANCUT,
                                                    dither=Image.Dither.NONE)
    out = io.BytesIO()
    palette.save(out, format="PNG", optimize=True)
    return out.getvalue()


PROGRESS_FILE_VARIABLE = "AQL_PROGRESS_FILE"


def terminal_progress(label: str):
    """A ``progress(done, total)`` callback for :func:`aql.run_seeds`, one line per tenth.

    The lines go to the file named by ``$AQL_PROGRESS_FILE``, which
    ``python -m aql reproduce`` sets and echoes to its terminal, so progress
    is visible during a batch and never stored in a notebook's outputs (the
    kernel's stdout and stderr both are). Without the variable it does nothing.
    """
    path = os.environ.get(PROGRESS_FILE_VARIABLE)
    reported = [-1]

    def progress(done: int, total: int) -> None:
        tenth = done * 10 // total
        if path and tenth > reported[0]:
            reported[0] = tenth
            with open(path, "a", encoding="utf-8") as log:
                log.write(f"    {label}: {done}/{total} runs\n")

    return progress


# --- text for a reader ---------------------------------------------------------------

_HASH_FIRST = re.compile(r"^ {0,3}#")
_ATX_HEADING = re.compile(r"^ {0,3}#{1,6}(?:[ \t]|$)")
_FENCE = re.compile(r"^ {0,3}(`{3,}|~{3,})")


class MarkdownError(ValueError):
    """Markdown for a notebook with a line that would render as an unintended heading."""

    def _render_traceback_(self):  # IPython shows this one line instead of a traceback
        return [f"MarkdownError: {self}"]


def markdown(text: str, *, headings: bool = False):
    """``IPython.display.Markdown(text)``, refusing any line that starts with '#'.

    A line break that puts '#' first on a line ("(METHOD.md" / "#4 alternative)")
    turns that line into a heading and cuts the sentence, so such text raises
    :class:`MarkdownError` naming the line. With ``headings=True`` a line meant as
    a heading passes: '#'s, a space, the title, first in the text, after a blank
    line or after another heading. Lines inside ``` or ~~~ fences are code.
    """
    from IPython.display import Markdown

    fence = None
    previous, previous_is_heading = "", False
    for number, line in enumerate(text.splitlines(), start=1):
        opening = _FENCE.match(line)
        if fence:
            if line.strip().startswith(fence) and not line.strip().strip(fence[0]):
                fence = None
        elif opening:
            fence = opening.group(1)
        elif _HASH_FIRST.match(line):
            is_heading = bool(_ATX_HEADING.match(line)) and (not previous.strip() or previous_is_heading)
            if not (headings and is_heading):
                hint = "rewrap it so that '#' is not first on the line"
                if is_heading:
                    hint += ", or pass headings=True if it is meant as a heading"
                raise MarkdownError(f"line {number} of the markdown starts with '#' and would "
                                    f"render as a heading: {line[:60]!r}; {hint}")
            previous, previous_is_heading = line, True
            continue
        previous, previous_is_heading = line, False
    return Markdown(text)


def write_verdict(name: str, verdict, parameters: dict, output_dir: str = ""):
    """Write a notebook's verdict: ``data/<name>_verdict.csv`` (every number it quotes, from
    :class:`aql.analysis.facts.Verdict`'s facts) and ``data/<name>_verdict.md`` (its text, which
    the README quotes); return the text for display (:func:`markdown`)."""
    shown = markdown(verdict.text)
    write_data(f"{name}_verdict", verdict.facts, parameters, output_dir)
    path = output_dirs(output_dir).data / f"{name}_verdict.md"
    path.write_text(verdict.text.rstrip() + "\n", encoding="utf-8")
    return shown


class World(NamedTuple):
    """Where a figure notebook runs: a map and the readings that go with it.

    ``rank`` 0 is the reconstruction of Fig. 3 under METHOD.md's defaults; rank k >= 1 is the
    inference's consistent cell of rank k (``aql/maps/consistent/consistent_<k>_*.txt``).
    ``shared`` holds the cell's readings of the options both algorithms run under (#3, #9:
    ``fail_ends_episode``, ``max_steps``, ``max_steps_is_failure``); ``accelerated`` its reading
    of the accelerated algorithm's own options (#4 to #10), which a notebook runs as one of its
    rows. ``suffix`` is appended to every output name, so that a run in a drawn world never
    overwrites the reconstruction's files."""
    rank: int
    grid: object
    map_name: str
    map_file: str
    shared: dict
    accelerated: dict
    suffix: str
    label: str

    @property
    def changes(self) -> dict:
        """Its reading of the accelerated algorithm's own options, where it differs from METHOD.md's
        defaults (e.g. ``{"q_normal_on_fail": True, "greedy_values": "normal"}``): the row that runs it."""
        from ..config import Config

        defaults = Config()
        return {k: v for k, v in self.accelerated.items() if getattr(defaults, k) != v}

    @property
    def title(self) -> str:
        """How a figure's title names it: empty in the reconstruction."""
        return f"the inference's world {self.rank} (map {self.map_name})" if self.rank else ""


def figure_world(rank: int) -> World:
    """The world of a figure notebook's ``world`` parameter (:class:`World`)."""
    from .. import load_map
    from ..analysis.inference import AQL_FACTORS, consistent_readings
    from ..report.verdicts import describe_reading
    from ..paths import MAPS_DIR, PACKAGE_DIR, PAPER_MAP

    if isinstance(rank, bool) or not isinstance(rank, int) or rank < 0:
        raise ParameterError(f"parameter world must be an int >= 0, got {rank!r}")
    if rank == 0:
        return World(0, load_map(), PAPER_MAP.stem, str(PAPER_MAP.relative_to(PACKAGE_DIR.parent)), {}, {}, "",
                     "our reconstruction of Fig. 3, METHOD.md's defaults")
    saved = consistent_readings(MAPS_DIR / "consistent")
    if rank > len(saved):
        raise ParameterError(f"parameter world must be in [0, {len(saved)}]: the inference saved {len(saved)} "
                             f"consistent cells (aql/maps/consistent/), got {rank}")
    path, name, options = saved[rank - 1]
    shared = {k: v for k, v in options.items() if k not in AQL_FACTORS}
    accelerated = {k: v for k, v in options.items() if k in AQL_FACTORS}
    map_name = name.split("_", 2)[2]
    return World(rank, load_map(path), map_name, str(Path(path).resolve().relative_to(PACKAGE_DIR.parent)), shared, accelerated,
                 f"_world{rank}", f"the inference's consistent world {rank}, map `{map_name}` "
                 f"({describe_reading(options)})")


def table_number(value: float) -> str:
    """A float as a notebook's tables show it: a whole number as an integer (a count of 720 is
    ``720``, not pandas' ``720.000000`` beside a share in the same column), else 6 significant
    digits."""
    if math.isfinite(value) and value == int(value) and abs(value) < 1e15:
        return str(int(value))
    return f"{value:.6g}"


def show_whole_tables() -> None:
    """Tables in a notebook's outputs show every cell whole (pandas cuts text at 50 characters by
    default, and the cut is saved with the notebook), and counts as integers (:func:`table_number`)."""
    import pandas as pd

    pd.set_option("display.max_colwidth", None)
    pd.set_option("display.max_columns", None)
    pd.set_option("display.width", 200)
    pd.set_option("display.float_format", table_number)


def to_html(frame: pd.DataFrame, code_columns=(), headers: dict | None = None,
            group: tuple = ()) -> str:
    """A plain HTML table; ``code_columns`` as preformatted code, newlines kept.

    Consecutive rows equal in every column of ``group`` share those cells (rowspan).
    """
    headers = headers or {}
    columns = list(frame.columns)
    style_cell = "text-align:left; vertical-align:top; padding:3px 6px; border:1px solid #ccc"
    out = ['<table style="border-collapse:collapse; font-size:12px">', "<thead><tr>"]
    out += [f'<th style="{style_cell}">{html.escape(headers.get(c, c))}</th>' for c in columns]
    out.append("</tr></thead><tbody>")
    values = frame.astype(str).to_numpy()
    keys = [tuple(row[columns.index(c)] for c in group) for row in values]
    spans = [1] * len(values)
    i = 0
    while group and i < len(values):
        j = i + 1
        while j < len(values) and keys[j] == keys[i]:
            spans[j] = 0
            j += 1
        spans[i] = j - i
        i = j
    for r, row in enumerate(values):
        out.append("<tr>")
        for column, value in zip(columns, row):
            if column in group and spans[r] == 0:
                continue
            rowspan = f' rowspan="{spans[r]}"' if column in group and spans[r] > 1 else ""
            if column in code_columns and value:
                body = f'<pre style="margin:0; font-size:11px">{html.escape(value)}</pre>'
            else:
                body = re.sub(r"`([^`]+)`", r"<code>\1</code>", html.escape(value)).replace("\n", "<br>")
            out.append(f'<td style="{style_cell}"{rowspan}>{body}</td>')
        out.append("</tr>")
    out.append("</tbody></table>")
    return "\n".join(out)
