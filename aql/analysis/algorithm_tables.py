"""Tables I and II: the paper's pseudo code beside the aql lines that carry it out.

The code column is pulled from the source at run time (:func:`inspect.getsourcelines`
of the compiled functions' ``py_func``), located by markers: comments that
are already in :func:`aql.learners.protocol.protocol_loop` (the loop that
:func:`aql.learners.protocol.run_protocol` runs) and code substrings. A
marker that is missing, or no longer unique, raises :class:`MarkerError`
naming it, so a notebook breaks rather than shows a stale table.

Also here: the equations of METHOD.md beside their functions in
:mod:`aql.learners.equations`, the open questions of METHOD.md joined with
:meth:`aql.Config.describe`, and the loop's blame checked against the tables.
The notebook draws the eq. (5) ramps with :mod:`aql.figures.fail_values` and
renders the tables with :func:`aql.notebook.to_html`.
"""

from __future__ import annotations

import inspect
import re
import textwrap
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from ..config import Config
from ..learners import equations, protocol as learners
from ..paths import ROOT

METHOD_PATH = ROOT / "METHOD.md"


class MarkerError(LookupError):
    """A line the tables are anchored to is missing from (or ambiguous in) the source."""


# --- source lines ---------------------------------------------------------------

def _python_function(function):
    """The plain Python function behind a numba dispatcher (or the function itself)."""
    return getattr(function, "py_func", function)


def source_lines(function) -> tuple[list[str], int, str]:
    """(lines without newlines, first line number, file name relative to the repository)."""
    plain = _python_function(function)
    lines, start = inspect.getsourcelines(plain)
    path = Path(inspect.getsourcefile(plain)).resolve()
    name = path.relative_to(ROOT).as_posix() if path.is_relative_to(ROOT) else path.name
    return [line.rstrip("\n") for line in lines], start, name


def _find(lines: list[str], marker: str, function_name: str, after: int = 0, unique: bool = True) -> int:
    hits = [i for i, line in enumerate(lines) if i >= after and marker in line]
    if not hits:
        raise MarkerError(
            f"marker {marker!r} not found in {function_name}"
            + (f" after its line {after + 1}" if after else "")
            + ": the code changed, so the table of Tables I/II must be updated (aql/analysis/algorithm_tables.py)"
        )
    if unique and len(hits) > 1:
        raise MarkerError(
            f"marker {marker!r} occurs {len(hits)} times in {function_name}: "
            "make the marker in aql/analysis/algorithm_tables.py unique"
        )
    return hits[0]


@dataclass(frozen=True)
class Snippet:
    function: str  # e.g. "run_protocol"
    file: str  # e.g. "aql/learners/protocol.py"
    first: int  # line numbers in the file, inclusive
    last: int
    code: str  # dedented

    @property
    def where(self) -> str:
        lines = f"{self.first}" if self.first == self.last else f"{self.first}-{self.last}"
        return f"{self.file}:{lines} ({self.function})"


def snippet(function, start: str, end: str | None = None) -> Snippet:
    """The lines of ``function`` from the unique line containing ``start`` through the
    first line at or after it containing ``end`` (just the start line if ``end`` is None)."""
    lines, first_line, file = source_lines(function)
    name = _python_function(function).__name__
    i = _find(lines, start, name)
    j = i if end is None else _find(lines, end, name, after=i, unique=False)
    return Snippet(name, file, first_line + i, first_line + j, textwrap.dedent("\n".join(lines[i:j + 1])))


# --- Tables I and II ------------------------------------------------------------

# The pseudo code of Tables I and II as printed in the paper (its primes, lost in the
# PDF's text, restored: s', a'). Each row: Table I line, Table II line, where aql does it
# as (function, start marker, end marker), and a note. A row with both table lines empty
# is something aql does that the pseudo code leaves out; the note says which reading.
R = learners.protocol_loop  # the loop of both algorithms (run_protocol calls it)
B = learners.blame_trace
ALGORITHM_ROWS = [
    ("Initialize all Q(s, a) values", "Initialize all QN(s, a) values",
     [(R, "q_normal = np.full(", None)], "QN = q_init = 0 (METHOD.md #15)"),
    ("", "Initialize all QF(s, a) values",
     [(R, "p_fail = np.zeros(", "q_fail_table = np.zeros(")],
     "pF = 0 everywhere, so QF = 0 by (2); Table I never changes them"),
    ("Repeat (for each episode)", "Repeat (for each episode)",
     [(R, "for episode in range(", "# eq. (6)")], "tau by (6) at the start of each episode (k = 1 first, #14)"),
    ("", "",
     [(R, "if st.p_fail_decay < 1.0", "# eq. (2) at the new tau")],
     "not in the pseudo code: QF follows the new tau so that (2) holds at every step (#5); "
     "pF never fades by default (#7)"),
    ("Choose a starting state, s", "Choose a starting state, s",
     [(R, "# choose a starting state, s", None)], "the single start S"),
    ("Repeat (for each step)", "Repeat (for each step)",
     [(R, "# repeat (for each step)", None)], ""),
    ("Choose an action, a, at s using policy derived from Q",
     "Choose an action, a, at s using policy given in (3)",
     [(R, "# choose an action, a, at s using the policy given in (3)", "sample_action(")],
     "QT = QN + QF, Boltzmann (3) over the valid actions; in Table I QF = 0, "
     "so this is Boltzmann over Q with the same tau schedule (#18)"),
    ("Take the action, a, and observe a reward, r, and a next state, s'",
     "Take the action, a, and observe a reward, r, and a next state, s'",
     [(R, "# take the action, a,", "r = world.reward[s, a, k]")],
     "outcome k of the world's transition table (aql.world.transitions): next state and reward "
     "(+100 goal, -100 fail, 0 otherwise); in the paper's deterministic world k = 0 and "
     "aql.world.transitions.step is not called"),
    ("", "",
     [(R, "m += 1", None), (R, "position = position + 1", "trace_actions[position] = a")],
     "not in the pseudo code: the memory Table II needs, the last 2c + 1 pairs of the "
     "episode; m counts them"),
    ("", "If (Fail State)",
     [(R, "fail = world.kind[s, a, k] == INTO_FAIL", None), (R, "if st.accelerated and fail:", None)],
     "the kind of the transition taken (aql.world.transitions.INTO_FAIL); with accelerated off "
     "this branch is never taken: the same loop is Table I"),
    ("", "Calculate length, l, using (4) to be discounted in QF",
     [(R, "# l by (4), pF from m - l to m by (5), QF by (2)", "record_offset)"),
      (B, "l = trace_length(m, st.c)", None)],
     "eq. (4): aql.learners.equations.trace_length"),
    ("", "Assign failure probability, pF, from m - l to m using (5)",
     [(B, "first = m - l", "p_fail[s, a] = p_new")],
     "eq. (5): aql.learners.equations.failure_probability; l + 1 pairs m-l..m (#8); "
     "a pair blamed again takes the new pF (#6)"),
    ("", "Update QF using (2)",
     [(B, "q_fail_table[s, a] = q_fail(p_new, tau)", None)],
     "eq. (2): aql.learners.equations.q_fail, at the current tau (#5)"),
    ("", "Else",
     [(R, "if not (st.accelerated and fail)", None)],
     "QN is not updated on the move into a fail state unless q_normal_on_fail (#4)"),
    ("Q(s, a) <- Q(s, a) + alpha(r + gamma max_a' Q(s', a') - Q(s, a))",
     "QN(s, a) <- QN(s, a) + alpha(r + gamma max_a' QN(s', a') - QN(s, a))",
     [(R, "# eq. (1)", "st.alpha)")],
     "eq. (1): aql.learners.equations.q_learning_target / q_learning_update; max over the actions "
     "valid in s' (#16)"),
    ("s <- s'", "s <- s'", [(R, "# s <- s'", None)], ""),
    ("Until s is a goal state", "Until s is a goal state",
     [(R, "# until s is a goal state", "break")], ""),
    ("", "",
     [(R, "if st.fail_ends_episode:", "break")],
     "not in the pseudo code: a fail state ends the episode too (#3)"),
    ("", "",
     [(R, "if steps >= st.max_steps:", "break")],
     "not in the pseudo code: a safety limit of max_steps steps truncates an episode "
     "(with max_steps_is_failure, it is a failure, blamed by (4)-(5)) (#9)"),
    ("", "",
     [(R, "g_end, g_steps, g_normal, g_total = greedy_run(", "path)")],
     "not in the pseudo code: the greedy run after each episode (Section IV-B, #10, #11)"),
    ("Until a desired number of episodes terminated", "Until a desired number of episodes terminated",
     [(R, "n_episodes = st.episodes", None)], "500 episodes (Config.episodes)"),
]


def algorithm_table() -> pd.DataFrame:
    """Tables I and II side by side, each line with the aql code that carries it out."""
    rows = []
    for number, (table_1, table_2, anchors, note) in enumerate(ALGORITHM_ROWS, start=1):
        pieces = [snippet(function, start, end) for function, start, end in anchors]
        rows.append({
            "row": number,
            "table_I": table_1,
            "table_II": table_2,
            "aql_where": "; ".join(p.where for p in pieces),
            "aql_code": "\n".join(p.code for p in pieces),
            "note": note,
        })
    return pd.DataFrame(rows)


# --- the equations ---------------------------------------------------------------

EQUATION_FUNCTIONS = {
    1: ("q_learning_target", "q_learning_update"),
    2: ("q_fail",),
    3: ("boltzmann",),
    4: ("trace_length",),
    5: ("failure_probability",),
    6: ("temperature",),
}
LOOP_FUNCTIONS = ("run_protocol", "protocol_loop", "blame_trace", "greedy_run", "refresh_q_fail",
                  "total_values")


def method_equations(path: Path = METHOD_PATH) -> dict[int, str]:
    """``{n: text}`` of the bullets ``- (n) ...`` under METHOD.md's "## Equations"."""
    text = path.read_text()
    match = re.search(r"^## Equations\n(.*?)(?=^## )", text, flags=re.S | re.M)
    if match is None:
        raise MarkerError(f"no '## Equations' section in {path}")
    found = {}
    for item in re.split(r"^- ", match.group(1), flags=re.M)[1:]:
        head = re.match(r"\((\d+)\)\s*(.*)", item, flags=re.S)
        if head:
            found[int(head.group(1))] = " ".join(head.group(2).split())
    missing = sorted(set(EQUATION_FUNCTIONS) - set(found))
    if missing:
        raise MarkerError(f"METHOD.md's Equations section lacks equation(s) {missing}")
    return found


def return_lines(function) -> str:
    """The ``return`` statements of a function, what it computes."""
    lines, _, _ = source_lines(function)
    body = [line.strip() for line in lines if line.strip().startswith("return ")]
    if not body:
        raise MarkerError(f"{_python_function(function).__name__} has no return statement")
    return "\n".join(body)


def callers(name: str) -> list[str]:
    """The loop functions of aql.learners.protocol whose source calls ``name(``."""
    pattern = re.compile(rf"(?<![\w.]){re.escape(name)}\(")
    found = []
    for loop in LOOP_FUNCTIONS:
        lines, _, _ = source_lines(getattr(learners, loop))
        if loop != name and any(pattern.search(line) for line in lines[1:]):
            found.append(loop)
    return found


def equation_table() -> pd.DataFrame:
    """Each equation of METHOD.md beside its function(s) in aql.learners.equations and who calls them."""
    text = method_equations()
    rows = []
    for number, names in EQUATION_FUNCTIONS.items():
        for name in names:
            function = getattr(equations, name, None)
            if function is None:
                raise MarkerError(f"aql.learners.equations.{name} (eq. ({number})) does not exist")
            lines, start, file = source_lines(function)
            rows.append({
                "equation": number,
                "method_md": text[number],
                "function": f"aql.learners.equations.{name}",
                "where": f"{file}:{start + next(i for i, t in enumerate(lines) if t.lstrip().startswith('def '))}",
                "returns": return_lines(function),
                "called_by": ", ".join(callers(name)) or "(none)",
            })
    return pd.DataFrame(rows)


# --- open questions ----------------------------------------------------------------

def method_questions(path: Path = METHOD_PATH) -> pd.DataFrame:
    """METHOD.md's "Open questions" table: number, question, default, alternatives, option."""
    lines = path.read_text().splitlines()
    try:
        start = next(i for i, line in enumerate(lines) if line.startswith("## Open questions"))
    except StopIteration:
        raise MarkerError(f"no '## Open questions' heading in {path}") from None
    table = []
    for line in lines[start + 1:]:
        if line.startswith("|"):
            table.append([cell.strip() for cell in line.strip().strip("|").split("|")])
        elif table:
            break
    header, rows = table[0], table[2:]  # table[1] is the |---| line
    expected = ["#", "question", "default", "alternatives", "option"]
    if header != expected:
        raise MarkerError(f"METHOD.md's open-questions header is {header}, expected {expected}")
    frame = pd.DataFrame(rows, columns=["question", "text", "reading", "alternatives", "option"])
    frame["question"] = frame["question"].astype(int)
    return frame


def open_questions() -> pd.DataFrame:
    """One row per METHOD.md question and Config field answering it (none: a row without one)."""
    questions = method_questions()
    fields = pd.DataFrame(Config.describe(), columns=["name", "type", "default", "help", "question"])
    answered = fields.dropna(subset=["question"]).astype({"question": int})
    unknown = sorted(set(answered["question"]) - set(questions["question"]))
    if unknown:
        raise MarkerError(f"Config names METHOD.md question(s) {unknown}, which METHOD.md lacks")
    merged = questions.merge(answered, on="question", how="left", sort=False)
    merged["default"] = [repr(v) if isinstance(v, str) else ("" if pd.isna(n) else str(v))
                         for v, n in zip(merged["default"], merged["name"])]
    merged = merged.fillna({"name": "", "type": "", "help": ""})
    named = [sorted(set(re.findall(r"`([A-Za-z_]\w*)`", option)) & set(Config.names()))
             for option in merged["option"]]
    merged["method_md_names"] = [", ".join(n) for n in named]
    return merged[["question", "text", "reading", "alternatives", "option", "name", "type",
                   "default", "help", "method_md_names"]]


def paper_parameters() -> pd.DataFrame:
    """The Config fields that answer no open question: the paper's own values (Section IV)."""
    fields = pd.DataFrame(Config.describe(), columns=["name", "type", "default", "help", "question"])
    return fields[fields["question"].isna()][["name", "type", "default", "help"]].reset_index(drop=True)


# --- the loop checked against the tables --------------------------------------------

def check_blame(record, outcomes=learners.OUTCOMES) -> pd.DataFrame:
    """Each fail episode of ``record``'s trace window against eqs. (4) and (5).

    The pairs given a pF must be exactly positions m - l .. m of the episode, with
    ``failure_probability(i, m, l)``, l = ``trace_length(m, c)`` (the default readings:
    l + 1 pairs, #8; a fail state ends the episode, #3; a repeated pair takes the new pF, #6).
    An episode that ends otherwise must blame nothing.
    """
    config = record.config
    if (config.blamed_pairs, config.fail_ends_episode, config.reblame) != ("l+1", True, "replace"):
        raise ValueError("check_blame checks the default readings #3, #6, #8 only")
    if record.trace is None or record.trace_overflow:
        raise ValueError("the record needs a complete trace window (aql.run(..., trace_window=...))")
    rows = []
    for episode, steps in record.trace.groupby("episode", sort=True):
        outcome = outcomes[record.outcome[episode - 1]]
        blamed = steps.dropna(subset=["p_fail"])
        m = len(steps)
        if outcome != "fail":
            rows.append({"episode": int(episode), "outcome": outcome, "m": m, "l": -1,
                         "first_blamed": -1, "pairs_blamed": len(blamed),
                         "steps_match": blamed.empty, "max_p_gap": 0.0})
            continue
        l = equations.trace_length(m, config.c)
        expected_steps = np.arange(m - l, m + 1)
        expected_p = np.array([equations.failure_probability(int(i), m, l, config.p_min, config.p_max)
                               for i in expected_steps])
        same = np.array_equal(blamed["step"].to_numpy(), expected_steps)
        gap = float(np.abs(blamed["p_fail"].to_numpy() - expected_p).max()) if same else float("inf")
        rows.append({"episode": int(episode), "outcome": outcome, "m": m, "l": int(l),
                     "first_blamed": int(m - l), "pairs_blamed": len(blamed),
                     "steps_match": same, "max_p_gap": gap})
    return pd.DataFrame(rows)
