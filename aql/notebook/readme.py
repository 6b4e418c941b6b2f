"""The README's numbers, written from data/: ``python -m aql.notebook.readme [--check]``.

The README holds blocks between ``<!-- aql:NAME -->`` and ``<!-- /aql:NAME -->``;
each is rendered here from the data files the notebooks, the studies and the
benchmark write, so a number in the README changes when its file does.
``make reproduce`` rewrites them; ``--check`` exits 1 naming the blocks that
are out of date (a test runs it). Prose outside the blocks quotes no number.
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from pathlib import Path

import pandas as pd

from ..paths import DATA_DIR, ROOT, SWEEPS_DIR
from ..producers import NOTEBOOKS

README = ROOT / "README.md"
BLOCK = re.compile(r"(<!-- aql:(?P<name>[a-z_0-9]+) -->\n)(?P<body>.*?)(<!-- /aql:(?P=name) -->)", re.S)


class ReadmeError(ValueError):
    """A block the README names that cannot be rendered (a missing data file, say)."""


def _read(name: str) -> pd.DataFrame:
    path = DATA_DIR / name
    if not path.exists():
        raise ReadmeError(f"{path.relative_to(ROOT)}: missing (run the notebook or study that writes it)")
    return pd.read_csv(path) if path.suffix == ".csv" else pd.read_parquet(path)


def _verdict(notebook: str, paragraphs: int = 1) -> str:
    path = DATA_DIR / f"{notebook}_verdict.md"
    if not path.exists():
        raise ReadmeError(f"{path.relative_to(ROOT)}: missing (run notebooks/{notebook}.ipynb)")
    parts = path.read_text(encoding="utf-8").strip().split("\n\n")
    return "\n\n".join(parts[:paragraphs]) if paragraphs else "\n\n".join(parts)


def verdict_block(notebook: str, paragraphs: int = 0):
    return lambda: _verdict(notebook, paragraphs)


def headline() -> str:
    table = _read("fig4_learning_curve_headline.csv")
    names = {"ql": "Q-learning", "aql": "accelerated Q-learning, default readings",
             "aql_qnof": "accelerated, QN also updated on a fail move (METHOD.md #4 alternative)",
             "aql_qnof_greedy_normal": "accelerated, #4 and the greedy run over QN (#10)"}
    columns = list(table.columns)
    lines = ["| the reconstruction, 1,000 seeds | " + " | ".join(columns[1:]) + " |",
             "|---" * len(columns) + "|"]
    for row in table.itertuples(index=False):
        cells = ["" if pd.isna(v) else str(v) for v in row]
        lines.append(f"| {names.get(cells[0], cells[0])} | " + " | ".join(cells[1:]) + " |")
    return "\n".join(lines)


def claims_summary() -> str:
    ledger = _read("claims.csv")
    counts = ledger.groupby(["scope", "verdict"]).size().unstack(fill_value=0)
    verdicts = [v for v in ("agrees", "differs", "depends on an open reading", "not testable here")
                if v in counts.columns]
    lines = ["| claims of the paper | " + " | ".join(verdicts) + " | all |", "|---" * (len(verdicts) + 2) + "|"]
    for scope, row in counts.iterrows():
        lines.append(f"| {scope} | " + " | ".join(str(int(row[v])) for v in verdicts)
                     + f" | {int(row.sum())} |")
    total = counts.sum()
    lines.append("| **all** | " + " | ".join(f"**{int(total[v])}**" for v in verdicts)
                 + f" | **{int(total.sum())}** |")
    made = ledger[ledger["by_construction"].astype(str).str.lower() == "true"]
    if len(made):
        by_verdict = made["verdict"].value_counts()
        lines += ["", f"Of these, {len(made)} hold by construction (the code or the map was made to satisfy them, "
                      "so their verdict is no evidence about the paper: "
                      + ", ".join(f"{int(by_verdict[v])} {v}" for v in verdicts if v in by_verdict)
                      + "); the ledger's column `by_construction` marks them."]
    depends = ledger[ledger["verdict"] == "depends on an open reading"]
    buckets = depends_by_share(depends)
    if len(depends):
        weighed = sum(buckets.values())
        lines += ["", f"Of the {len(depends)} that depend on an open reading, {weighed} are weighed over the "
                      "inference's worlds (the table below); given Q-learning's numbers they hold in "
                      + ", ".join(f"{label} of the posterior: {n}" for label, n in buckets.items())
                      + f". The other {len(depends) - weighed} depend on a reading or a map the inference does "
                      "not weigh; their rows in the claims table below give what was measured under each reading or map."]
    return "\n".join(lines)


SHARE_BUCKETS = ((0.9, "90% or more"), (0.5, "50-90%"), (0.1, "10-50%"), (0.0, "below 10%"))


def depends_by_share(ledger: pd.DataFrame) -> dict[str, int]:
    """How many of ``ledger``'s rows hold in each band of :data:`SHARE_BUCKETS` of the posterior
    given Q-learning's numbers (``p_holds_given_ql``; a band takes its lower edge); rows without
    the share (not weighed over the worlds) are not counted."""
    shares = pd.to_numeric(ledger["p_holds_given_ql"], errors="coerce").dropna()
    counts = {}
    upper = float("inf")
    for lower, label in SHARE_BUCKETS:
        counts[label] = int(((shares >= lower) & (shares < upper)).sum())
        upper = lower
    return counts


def _share(row, weighting: str) -> str:
    p = row[f"p_holds_{weighting}"]
    if pd.isna(p):
        return "no world"
    return f"{100 * p:.0f}% [{100 * row[f'p_holds_{weighting}_low']:.0f}–{100 * row[f'p_holds_{weighting}_high']:.0f}]"


def claims_worlds() -> str:
    """The claims tested over the inference's worlds: in how much of each weighting they hold."""
    ledger = _read("claims.csv")
    weighed = ledger[ledger["predicate"].notna() & (ledger["predicate"] != "")]
    lines = ["| claim | verdict | given Q-learning's numbers | prior | given both algorithms' numbers |",
             "|---|---|---|---|---|"]
    for row in weighed.itertuples(index=False):
        row = row._asdict()
        lines.append(f"| `{row['id']}` | {row['verdict']} | {_share(row, 'given_ql')} | {_share(row, 'prior')} "
                     f"| {_share(row, 'joint')} |")
    rules = _read("claims_rules.csv").set_index("rule")["value"].astype(float)
    lines += ["", f"Shares in percent, [90% interval]. A claim about the worlds agrees from "
                  f"{100 * rules['posterior_agrees']:.0f}% of the posterior given Q-learning's numbers, differs at "
                  f"{100 * rules['posterior_differs']:.0f}% or below; a claim of a margin needs "
                  f"{100 * rules['paper_margin_share']:.0f}% of the paper's 206 episodes "
                  "(`data/claims_rules.csv`)."]
    return "\n".join(lines)


def claims_table() -> str:
    ledger = _read("claims.csv")
    lines = ["<details><summary>Every claim, with its verdict (data/claims.csv)</summary>", "",
             "| # | section | the paper says | our numbers | verdict | shown in |", "|---|---|---|---|---|---|"]
    for i, row in enumerate(ledger.itertuples(index=False), start=1):
        quote = str(row.quote).replace("|", "\\|").replace("\n", " ")
        ours = "" if pd.isna(row.ours) else str(row.ours).replace("|", "\\|").replace("\n", " ")
        shown = "" if pd.isna(row.notebook) or not row.notebook else f"[{row.notebook}](notebooks/{row.notebook}.ipynb)"
        lines.append(f"| {i} | {row.section} | “{quote}” | {ours} | {row.verdict} | {shown} |")
    lines += ["", "</details>"]
    return "\n".join(lines)


def studies() -> str:
    rows = ["| study (its spec, or the command that derives it) | runs | committed table | make target |", "|---|---|---|---|"]
    for sidecar in sorted(SWEEPS_DIR.glob("*.json")):
        meta = json.loads(sidecar.read_text())
        table = sidecar.with_suffix(".parquet")
        if not table.exists():
            continue
        size = table.stat().st_size / 2**20
        name = meta["parameters"]["spec"]
        spec_file = meta["parameters"].get("spec_file")
        label = (f"[{name}](data/sweeps/{spec_file})" if spec_file
                 else f"{name} (worlds read from the data: `python -m aql.analysis.{name} study`)")
        rows.append(f"| {label} | "
                    f"{meta['parameters']['runs']:,} | data/sweeps/{table.name} ({size:.1f} MB) | "
                    f"`make {study_target(table.name)}` |")
    return "\n".join(rows)


def study_target(table_name: str) -> str:
    """The Makefile's target whose recipe writes ``data/sweeps/<table_name>`` (a study's table),
    read from the Makefile itself, so that the README names a target that exists."""
    target = None
    for line in (ROOT / "Makefile").read_text(encoding="utf-8").splitlines():
        match = re.match(r"([a-z][a-z0-9-]*):", line)
        if match:
            target = match[1]
        elif line.startswith("\t") and target and f"data/sweeps/{table_name}" in line.split():
            return target
    raise ReadmeError(f"no Makefile target writes data/sweeps/{table_name}")


def speed() -> str:
    table = _read("benchmark.csv")
    lines = ["| what | figure |", "|---|---|"]
    for row in table.itertuples(index=False):
        lines.append(f"| {row.what} | {row.figure} |")
    return "\n".join(lines)


BLOCKS = {
    "headline": headline,
    "claims_summary": claims_summary,
    "claims_worlds": claims_worlds,
    "claims_table": claims_table,
    "studies": studies,
    "speed": speed,
}
for _name in NOTEBOOKS:
    BLOCKS[f"verdict_{_name}"] = verdict_block(_name, 0)


def update(text: str) -> tuple[str, list[str]]:
    """The README text with every block rendered; and the names of the blocks that changed."""
    changed = []

    def render(match):
        name = match.group("name")
        if name not in BLOCKS:
            raise ReadmeError(f"README.md: unknown block {name!r} (known: {', '.join(BLOCKS)})")
        body = BLOCKS[name]().rstrip() + "\n"
        if body != match.group("body"):
            changed.append(name)
        return match.group(1) + body + match.group(4)

    return BLOCK.sub(render, text), changed


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m aql.notebook.readme", description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="exit 1 if a block is out of date")
    args = parser.parse_args(argv)
    try:
        text, changed = update(README.read_text(encoding="utf-8"))
    except ReadmeError as error:
        print(f"readme: {error}", file=sys.stderr)
        return 2
    if args.check:
        if changed:
            print(f"readme: out of date: {', '.join(changed)} (run python -m aql.notebook.readme)",
                  file=sys.stderr)
            return 1
        return 0
    README.write_text(text, encoding="utf-8")
    print(f"readme: {len(changed)} block(s) rewritten" + (f": {', '.join(changed)}" if changed else ""),
          file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
