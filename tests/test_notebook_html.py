"""The committed notebooks as a reader sees them rendered to HTML (nbconvert's HTMLExporter).

A markdown line that starts with '#' is a heading, wherever it is: a line break
that puts '#' first inside a sentence (``(METHOD.md`` / ``#10) is run here``)
renders as a heading and cuts the sentence in two. This holds for markdown cells
and for Markdown a code cell displays (``display(Markdown(...))``, mime type
text/markdown). The headings of the rendered page must be exactly those the
notebook writes as headings: a line of '#'s and a space, first in its cell or
after a blank line or another heading.

Tables: pandas shows a text of 50 characters or more in a notebook cut to its
first 46 and '...' (``display.max_colwidth``, default 50); no committed table
may hide its text that way.
"""

from __future__ import annotations

import difflib
import functools
import re
from html.parser import HTMLParser
from pathlib import Path

import nbformat
import pytest
from nbconvert import HTMLExporter
from nbconvert.filters.markdown_mistune import markdown2html_mistune

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.ipynb"))

HASH_LINE = re.compile(r"^ {0,3}#")
ATX_HEADING = re.compile(r"^ {0,3}#{1,6}(?:[ \t]|$)")
FENCE = re.compile(r"^ {0,3}(`{3,}|~{3,})")


def short(text: str, width: int = 70) -> str:
    return repr(text if len(text) <= width else text[: width - 1] + "…")


@functools.lru_cache(maxsize=None)
def notebook(path: Path) -> nbformat.NotebookNode:
    nb = nbformat.read(path, as_version=4)
    if any("id" not in cell for cell in nb.cells):  # nbformat < 4.5: ids to place headings by cell
        nb.nbformat_minor = max(nb.nbformat_minor, 5)
        for index, cell in enumerate(nb.cells):
            cell.setdefault("id", f"cell-index-{index}")
    return nb


@functools.lru_cache(maxsize=None)
def rendered(path: Path) -> str:
    body, _ = HTMLExporter().from_notebook_node(notebook(path))
    return body


def displayed_mime(data: dict) -> str | None:
    """The mime type of an output that HTMLExporter shows (its display_data_priority)."""
    priority = HTMLExporter().config.NbConvertBase.display_data_priority
    return next((mime for mime in priority if mime in data), None)


def markdown_sources(nb):
    """``(cell index, where, markdown)`` of every markdown cell and displayed Markdown output, in page order."""
    for index, cell in enumerate(nb.cells):
        if cell.cell_type == "markdown":
            yield index, "markdown cell", cell.source
        elif cell.cell_type == "code":
            for number, output in enumerate(cell.get("outputs", [])):
                data = output.get("data", {})
                if displayed_mime(data) == "text/markdown":
                    yield index, f"output {number} (text/markdown)", data["text/markdown"]


def hash_lines(markdown: str):
    """``(line number, line, previous line, is a heading)`` of each line that starts with '#' outside code fences."""
    fence = None
    previous, previous_is_heading = "", False
    for number, line in enumerate(markdown.splitlines(), start=1):
        opening = FENCE.match(line)
        if fence:
            if line.strip().startswith(fence) and not line.strip().strip(fence[0]):
                fence = None
        elif opening:
            fence = opening.group(1)
        elif HASH_LINE.match(line):
            heading = bool(ATX_HEADING.match(line)) and (not previous.strip() or previous_is_heading)
            yield number, line, previous, heading
            previous_is_heading = heading
            previous = line
            continue
        previous, previous_is_heading = line, False


def stray_hash_lines(path: Path) -> list[str]:
    """One message per markdown line that starts with '#' but is not written as a heading."""
    found = []
    for index, where, markdown in markdown_sources(notebook(path)):
        for number, line, previous, heading in hash_lines(markdown):
            if heading:
                continue
            why = ("'#' without a space after it" if not ATX_HEADING.match(line)
                   else "a heading line right after a line of text")
            found.append(f"{path.name} cell {index} ({where}) line {number}: {short(line)} "
                         f"{'after ' + short(previous[-30:]) if previous.strip() else 'first in its paragraph'} ({why}): it renders as a heading and cuts the text; "
                         f"rewrap so that '#' is not first on its line")
    return found


class Headings(HTMLParser):
    """``(cell id, level, text)`` of every h1..h6 of a page, without nbconvert's anchor link."""

    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.headings: list[tuple[str, int, str]] = []
        self.cell = ""
        self.level = 0
        self.text: list[str] = []
        self.anchor_depth = 0

    def handle_starttag(self, tag, attrs):
        attributes = dict(attrs)
        if tag == "div" and (attributes.get("id") or "").startswith("cell-id="):
            self.cell = attributes["id"][len("cell-id="):]
        elif re.fullmatch(r"h[1-6]", tag):
            self.level, self.text = int(tag[1]), []
        elif tag == "a" and self.level and "anchor-link" in (attributes.get("class") or "").split():
            self.anchor_depth += 1

    def handle_endtag(self, tag):
        if tag == "a" and self.anchor_depth:
            self.anchor_depth -= 1
        elif re.fullmatch(r"h[1-6]", tag) and self.level:
            self.headings.append((self.cell, self.level, " ".join("".join(self.text).split())))
            self.level = 0

    def handle_data(self, data):
        if self.level and not self.anchor_depth:
            self.text.append(data)


def headings_of(html: str) -> list[tuple[str, int, str]]:
    parser = Headings()
    parser.feed(html)
    parser.close()
    return parser.headings


def written_headings(path: Path) -> list[tuple[str, int, str]]:
    """The headings the notebook writes, each rendered alone by nbconvert's own markdown filter."""
    nb = notebook(path)
    written = []
    for index, _, markdown in markdown_sources(nb):
        for _, line, _, heading in hash_lines(markdown):
            if heading:
                (_, level, text), = headings_of(markdown2html_mistune(line.strip()))
                written.append((nb.cells[index].id, level, text))
    return written


class TableCells(HTMLParser):
    """The text of every td and th of an HTML fragment."""

    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.cells: list[str] = []
        self.depth = 0

    def handle_starttag(self, tag, attrs):
        if tag in ("td", "th"):
            self.depth += 1
            self.cells.append("")

    def handle_endtag(self, tag):
        if tag in ("td", "th") and self.depth:
            self.depth -= 1

    def handle_data(self, data):
        if self.depth:
            self.cells[-1] += data


def test_there_are_notebooks():
    assert NOTEBOOKS, f"no notebook in {ROOT / 'notebooks'}"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_no_markdown_line_starts_with_hash_inside_the_text(path):
    stray = stray_hash_lines(path)
    if stray:
        pytest.fail("; ".join(stray))


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_rendered_headings_are_the_written_ones(path):
    nb = notebook(path)
    index_of = {cell.id: index for index, cell in enumerate(nb.cells)}
    written, shown = written_headings(path), headings_of(rendered(path))
    if shown == written:
        return
    problems = []
    matcher = difflib.SequenceMatcher(a=written, b=shown, autojunk=False)
    for tag, a0, a1, b0, b1 in matcher.get_opcodes():
        for cell, level, text in shown[b0:b1] if tag in ("insert", "replace") else []:
            problems.append(f"cell {index_of.get(cell, cell)} renders h{level} {short(text)}, "
                            f"which the notebook does not write as a heading")
        for cell, level, text in written[a0:a1] if tag in ("delete", "replace") else []:
            problems.append(f"cell {index_of.get(cell, cell)} writes h{level} {short(text)}, "
                            f"which the page does not show as one")
    pytest.fail(f"{path.name}: " + "; ".join(problems))


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_no_table_cell_is_cut_by_pandas(path):
    cut = []
    for index, cell in enumerate(notebook(path).cells):
        for number, output in enumerate(cell.get("outputs", [])):
            html = output.get("data", {}).get("text/html")
            if not html:
                continue
            parser = TableCells()
            parser.feed(html)
            parser.close()
            texts = [text.strip() for text in parser.cells]
            cut_here = [text for text in texts if text.endswith("...") and text != "..."]
            if cut_here:
                shown = ", ".join(short(text) for text in cut_here[:3])
                more = f" and {len(cut_here) - 3} more" if len(cut_here) > 3 else ""
                cut.append(f"cell {index} output {number}: {len(cut_here)} table cells end in '...': {shown}{more}")
    if cut:
        pytest.fail(f"{path.name}: text cut by pandas' display.max_colwidth (default 50): " + "; ".join(cut))
