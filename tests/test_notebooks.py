"""The notebook machinery: parameter checks, deterministic outputs, the papermill batch runner."""

from __future__ import annotations

import json
import subprocess
import sys
import time

import matplotlib.pyplot as plt
import nbformat
import numpy as np
import pandas as pd
import pytest

from aql.notebook import reproduce
from aql.notebook import ParameterError, check_parameters, output_dirs, savefig, write_data
from aql.paths import NOTEBOOKS_DIR, ROOT
from aql.provenance import code_fingerprint


def namespace(**values):
    """A kernel namespace as the parameters cell leaves it, then papermill's injected values."""
    annotations = {"n_seeds": "int", "p_min": "float", "label": "str", "flag": "bool"}
    defaults = {"n_seeds": 10, "p_min": 0.1, "label": "x", "flag": False}
    return {"__annotations__": annotations, **defaults, **values}


def test_check_parameters_accepts_defaults_and_int_for_float():
    ns = namespace(p_min=1)
    values = check_parameters(ns, ranges={"n_seeds": (1, None)})
    assert values == {"n_seeds": 10, "p_min": 1.0, "label": "x", "flag": False}
    assert isinstance(ns["p_min"], float)


@pytest.mark.parametrize(
    "values, message",
    [
        ({"n_seeds": "abc"}, r"parameter n_seeds must be int, got 'abc' \(str\)"),
        ({"n_seeds": True}, r"parameter n_seeds must be int"),
        ({"n_seeds": 2.5}, r"parameter n_seeds must be int"),
        ({"p_min": "0.1"}, r"parameter p_min must be float"),
        ({"p_min": float("nan")}, r"parameter p_min must be finite"),
        ({"flag": 1}, r"parameter flag must be bool"),
        ({"n_seeds": 0}, r"parameter n_seeds must be in \[1, inf\], got 0"),
        ({"p_min": 1.5}, r"parameter p_min must be in \[0, 1\], got 1.5"),
    ],
)
def test_check_parameters_names_the_bad_parameter(values, message):
    with pytest.raises(ParameterError, match=message):
        check_parameters(namespace(**values), ranges={"n_seeds": (1, None), "p_min": (0, 1)})


def test_check_parameters_rejects_a_range_for_an_unknown_name():
    with pytest.raises(ParameterError, match="'n_sedes', which is not a parameter"):
        check_parameters(namespace(), ranges={"n_sedes": (1, None)})


def test_parameter_error_renders_as_one_line_in_ipython():
    assert ParameterError("parameter x must be int")._render_traceback_() == [
        "ParameterError: parameter x must be int"
    ]


def figure():
    fig, ax = plt.subplots(figsize=(3, 2))
    ax.plot(np.arange(10), np.arange(10) ** 2, label="a curve")
    ax.set_title("determinism")
    ax.legend()
    return fig


def test_savefig_is_byte_identical(tmp_path):
    first = savefig(figure(), "check", str(tmp_path / "one"))
    second = savefig(figure(), "check", str(tmp_path / "two"))
    assert first.png.read_bytes() == second.png.read_bytes()
    assert first.pdf.read_bytes() == second.pdf.read_bytes()
    assert b"CreationDate" not in first.pdf.read_bytes()


@pytest.mark.parametrize("name", ["fig5_q_values", "stochastic_alpha", "fig3_map"])
def test_the_notebook_embeds_a_figure_smaller_at_its_size_with_its_alt_text(name, monkeypatch):
    """show_figure embeds the committed figure as a palette PNG: its pixel size, colours within a
    few levels of the file's, at most half its bytes, and the alt text; the file is untouched."""
    import base64
    import io

    import IPython.display
    from PIL import Image

    from aql.notebook import FigurePaths, show_figure

    png = ROOT / "figures" / f"{name}.png"
    before = png.read_bytes()
    shown = []
    monkeypatch.setattr(IPython.display, "display", shown.append)
    show_figure(FigurePaths(png, png.with_suffix(".pdf")), alt="what the figure shows")
    assert png.read_bytes() == before
    (image,) = shown
    bundle, metadata = image._repr_mimebundle_()  # what the notebook stores: base64 and its alt
    data = base64.b64decode(bundle["image/png"])
    assert metadata["image/png"]["alt"] == "what the figure shows"
    assert len(data) <= len(before) / 2, (len(data), len(before))
    original = np.asarray(Image.open(png).convert("RGB"), dtype=int)
    embedded = np.asarray(Image.open(io.BytesIO(data)).convert("RGB"), dtype=int)
    assert embedded.shape == original.shape
    difference = np.abs(embedded - original)
    assert difference.mean() < 1.0 and np.percentile(difference, 99.9) <= 48


def test_write_data_writes_csv_and_sidecar(tmp_path):
    table = pd.DataFrame({"episode": [1, 2], "value": [0.5, 0.25]})
    path = write_data("check", table, {"n_seeds": 3}, str(tmp_path))
    assert path == output_dirs(str(tmp_path)).data / "check.csv"
    assert path.read_text() == "episode,value\n1,0.5\n2,0.25\n"
    sidecar = json.loads(path.with_suffix(".json").read_text())
    assert sidecar["parameters"] == {"n_seeds": 3}
    assert sidecar["data"] == "check.csv"
    assert {"numpy", "numba", "pandas", "matplotlib", "python"} <= set(sidecar["versions"])
    assert sidecar["code_fingerprint"] == code_fingerprint()


def test_output_dirs_default_to_the_repository():
    assert output_dirs("") == (ROOT / "data", ROOT / "figures")


def test_every_notebook_has_one_parameters_cell_with_documented_parameters():
    import papermill

    paths = reproduce.notebooks()
    assert paths, "no notebooks found"
    for path in paths:
        notebook = nbformat.read(path, as_version=4)
        tagged = [c for c in notebook.cells if "parameters" in c.metadata.get("tags", [])]
        assert len(tagged) == 1, f"{path.name}: {len(tagged)} parameters cells"
        declared = [l for l in tagged[0].source.splitlines() if l.strip() and not l.startswith("#")]
        inferred = papermill.inspect_notebook(str(path))
        assert len(inferred) == len(declared), f"{path.name}: papermill could not parse a line"
        for name, parameter in inferred.items():
            assert parameter["inferred_type_name"] != "None", f"{path.name}: {name} has no type"
            assert parameter["help"], f"{path.name}: {name} has no comment"
        assert "output_dir" in inferred, f"{path.name}: no output_dir parameter"
        assert notebook.cells[0].cell_type == "markdown", f"{path.name}: no opening markdown"


def test_committed_notebooks_are_normalised():
    for path in reproduce.notebooks():
        notebook = nbformat.read(path, as_version=4)
        assert set(notebook.metadata.get("papermill", {})) <= set(reproduce.KEPT_PAPERMILL_KEYS)
        for cell in notebook.cells:
            assert "papermill" not in cell.metadata and "execution" not in cell.metadata


def test_normalise_removes_times_durations_and_paths(tmp_path):
    notebook = nbformat.v4.new_notebook()
    notebook.cells = [nbformat.v4.new_code_cell("1")]
    notebook.cells[0].metadata["papermill"] = {"duration": 1.2, "start_time": "t"}
    notebook.cells[0].metadata["execution"] = {"iopub.execute_input": "t"}
    notebook.metadata["papermill"] = {
        "duration": 3.0, "start_time": "t", "end_time": "t", "input_path": "/a", "output_path": "/b",
        "parameters": {"n": 1}, "default_parameters": {"n": 2},
    }
    path = tmp_path / "x.ipynb"
    nbformat.write(notebook, path)
    reproduce.normalise(path)
    cleaned = nbformat.read(path, as_version=4)
    assert cleaned.metadata["papermill"] == {"parameters": {"n": 1}, "default_parameters": {"n": 2}}
    assert cleaned.cells[0].metadata == {}


def test_batch_runner_rejects_an_unknown_parameter_before_running():
    with pytest.raises(ValueError, match="unknown parameter n_sedes for fig3_map"):
        reproduce.check_names(NOTEBOOKS_DIR / "fig3_map.ipynb", {"n_sedes": 3})


def test_batch_runner_refuses_a_bad_parameter_before_any_kernel(tmp_path):
    """A wrong type or an unknown name is refused before any kernel starts: one line, exit code 2,
    no copy in build/failed/."""
    failed = [reproduce.FAILED_DIR / f"{name}.ipynb" for name in ("fig3_map", "fig4_learning_curve")]
    before = [path.stat().st_mtime_ns if path.exists() else None for path in failed]
    # (a str parameter takes the text as typed: -p map_file 5 is the file name "5")
    for name, extra, message in (
            ("fig4_learning_curve", ["-p", "n_seeds", "abc"],
             "fig4_learning_curve: parameter n_seeds must be int, got 'abc' (str)"),
            ("fig3_map", ["-p", "n_sedes", "3"], "unknown parameter n_sedes for fig3_map")):
        started = time.perf_counter()
        result = subprocess.run(
            [sys.executable, "-m", "aql", "reproduce", name, *extra, "--output-dir", str(tmp_path)],
            capture_output=True, text=True, cwd=tmp_path, timeout=300,
        )
        assert result.returncode == 2, result.stderr
        lines = result.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith(f"reproduce: error: {message}"), result.stderr
        assert time.perf_counter() - started < 60
    assert not (tmp_path / "notebooks").exists()
    assert [path.stat().st_mtime_ns if path.exists() else None for path in failed] == before
    for path in reproduce.notebooks():  # no -p: nothing to refuse
        reproduce.check_given(path, {})
    reproduce.check_given(NOTEBOOKS_DIR / "fig4_learning_curve.ipynb", {"n_seeds": 20})


def test_batch_runner_reruns_a_notebook_elsewhere(tmp_path):
    """With parameters, a rerun writes its notebook, data and figure under --output-dir."""
    small = tmp_path / "small.txt"
    small.write_text("S.G\n.F.\n")
    result = subprocess.run(
        [sys.executable, "-m", "aql", "reproduce", "fig3_map", "-p", "map_file", str(small),
         "--output-dir", str(tmp_path / "out")],
        capture_output=True, text=True, cwd=tmp_path, timeout=300,
    )
    assert result.returncode == 0, result.stderr
    assert (tmp_path / "out" / "notebooks" / "fig3_map.ipynb").exists()
    cells = pd.read_csv(tmp_path / "out" / "data" / "fig3_map.csv")
    assert len(cells) == 6 and sorted(cells["kind"]) == [".", ".", ".", "F", "G", "S"]
    assert (tmp_path / "out" / "figures" / "fig3_map.png").exists()


def test_committed_outputs_name_no_machine_path():
    """CI regenerates in another folder: an absolute path in an output would never match."""
    root = str(ROOT)
    files = list(NOTEBOOKS_DIR.glob("*.ipynb")) + [p for p in (ROOT / "data").rglob("*") if p.is_file()]
    assert files
    offending = [f.name for f in files if root in f.read_text(encoding="utf-8", errors="replace")]
    assert not offending, f"outputs naming {root}: {offending}"


def test_markdown_refuses_a_line_that_would_become_a_heading():
    from aql.notebook import MarkdownError, markdown

    with pytest.raises(MarkdownError, match="line 2 of the markdown starts with '#'"):
        markdown("see the alternative (METHOD.md\n#4 alternative), then")
    with pytest.raises(MarkdownError, match="pass headings=True"):
        markdown("## Verdict\n\ntext")
    assert markdown("## Verdict\n\ntext", headings=True).data == "## Verdict\n\ntext"
    assert markdown("```\n# a comment in code\n```").data.startswith("```")


def test_notebook_order_puts_readers_after_what_they_read():
    names = [p.stem for p in reproduce.notebooks()]
    assert set(reproduce.ORDER) >= set(names), set(names) - set(reproduce.ORDER)
    if "claims" in names:
        assert names[-1] == "claims"


def test_relative_paths_resolve_against_the_callers_folder(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert reproduce.caller_path("map_file", "maps/x.txt") == str(tmp_path / "maps" / "x.txt")
    assert reproduce.caller_path("map_file", "/abs/x.txt") == "/abs/x.txt"
    assert reproduce.caller_path("n_seeds", 5) == 5
    assert reproduce.caller_path("label", "a/b") == "a/b"


def test_output_dir_as_a_parameter_is_honoured(tmp_path):
    """-p output_dir X writes there, like --output-dir X (it used to be ignored)."""
    small = tmp_path / "small.txt"
    small.write_text("S.G\n.F.\n")
    result = subprocess.run(
        [sys.executable, "-m", "aql", "reproduce", "fig3_map", "-p", "map_file", "small.txt",
         "-p", "output_dir", "out"], capture_output=True, text=True, cwd=tmp_path, timeout=300)
    assert result.returncode == 0, result.stderr
    assert (tmp_path / "out" / "notebooks" / "fig3_map.ipynb").exists()
    assert (tmp_path / "out" / "data" / "fig3_map.csv").exists()


def test_the_readme_numbers_are_those_of_the_data_files():
    """Every block of the README rendered from data/ is up to date (python -m aql.notebook.readme)."""
    from aql.notebook import readme

    text = readme.README.read_text(encoding="utf-8")
    blocks = readme.BLOCK.findall(text)
    assert blocks, "the README has no rendered blocks"
    _, changed = readme.update(text)
    assert not changed, f"out of date: {changed} (run python -m aql.notebook.readme)"


# --- notebooks that open clean ----------------------------------------------------------------

def _prose_share(source: str) -> float:
    """The share of a code cell's source taken by a ``markdown("...")`` call on literal text."""
    import ast

    try:
        tree = ast.parse(source)
    except SyntaxError:
        return 0.0
    share = 0.0
    for node in ast.walk(tree):
        if isinstance(node, ast.Call) and getattr(node.func, "id", None) == "markdown" and node.args \
                and isinstance(node.args[0], (ast.Constant, ast.JoinedStr, ast.BinOp)):
            share = max(share, len(ast.get_source_segment(source, node) or "") / max(len(source), 1))
    return share


def test_every_notebook_has_the_same_kernelspec():
    # JupyterLab rewrites a bare "Python 3" on save, so opening such a notebook dirtied git
    for path in reproduce.notebooks():
        spec = nbformat.read(path, as_version=4).metadata.kernelspec
        assert dict(spec) == {"display_name": "Python 3 (ipykernel)", "language": "python",
                              "name": "python3"}, path.name


def test_the_verdict_is_linked_right_after_what_to_look_for():
    for path in reproduce.notebooks():
        paragraphs = nbformat.read(path, as_version=4).cells[0].source.split("\n\n")
        link = f"[data/{path.stem}_verdict.md](../data/{path.stem}_verdict.md)"
        at = [i for i, p in enumerate(paragraphs) if link in p]
        assert at, f"{path.name}: no link to its verdict in the opening cell"
        looks = [i for i, p in enumerate(paragraphs) if p.startswith("**What to look for.**")]
        assert not looks or at[0] == looks[0] + 1, f"{path.name}: the link is not right after 'What to look for'"
        assert (ROOT / "data" / f"{path.stem}_verdict.md").exists()
        notebook = nbformat.read(path, as_version=4)
        assert any(c.cell_type == "markdown" and c.source.startswith("## Verdict") for c in notebook.cells)


def test_prose_shown_as_output_is_not_shown_as_source_too():
    hidden = 0
    for path in reproduce.notebooks():
        for cell in nbformat.read(path, as_version=4).cells:
            if cell.cell_type == "code" and _prose_share(cell.source) > 0.5:
                assert cell.metadata.get("jupyter", {}).get("source_hidden"), \
                    f"{path.name}: a markdown(...) cell shows its prose twice: {cell.source[:60]!r}"
                assert "hide-input" in cell.metadata.get("tags", [])
                hidden += 1
    assert hidden  # the stochastic notebook has such cells


WHOLE_AS_FLOAT = __import__("re").compile(r".{0,40}\b\d+\.000000\b")


def test_every_image_has_alt_text_and_no_count_prints_as_a_float():
    for path in reproduce.notebooks():
        for cell in nbformat.read(path, as_version=4).cells:
            for output in cell.get("outputs", []):
                data = output.get("data", {})
                if "image/png" in data:
                    assert output.get("metadata", {}).get("image/png", {}).get("alt"), path.name
                for kind in ("text/plain", "text/html"):
                    found = WHOLE_AS_FLOAT.search("".join(data.get(kind, "")))
                    assert not found, f"{path.name}: a whole number printed as a float: {found[0]!r}"


def test_table_numbers_show_counts_as_integers():
    from aql.notebook import table_number

    assert table_number(720.0) == "720" and table_number(0.144917123) == "0.144917"
    assert table_number(float("nan")) == "nan" and table_number(-3.0) == "-3"


def test_figure_world_zero_is_the_reconstruction_and_k_the_saved_cell():
    """A figure notebook's ``world``: 0 the reconstruction under the defaults; k the inference's cell of
    rank k, its readings split into those both algorithms share (#3, #9) and the accelerated one's."""
    import aql
    from aql.analysis.inference import consistent_readings
    from aql.notebook import figure_world
    from aql.paths import MAPS_DIR

    zero = figure_world(0)
    assert (zero.map_file, zero.suffix, zero.shared, zero.accelerated) == (
        "aql/maps/fig3_reconstruction.txt", "", {}, {})
    one = figure_world(1)
    # the header of aql/maps/consistent/consistent_1_scattered_180.txt, split by hand
    assert (one.map_file, one.map_name, one.suffix) == (
        "aql/maps/consistent/consistent_1_scattered_180.txt", "scattered_180", "_world1")
    assert one.shared == {"fail_ends_episode": True, "max_steps": 10000, "max_steps_is_failure": False}
    assert one.accelerated == {"blamed_pairs": "l+1", "greedy_values": "normal", "p_fail_decay": 1.0,
                               "q_fail_tau": "current", "q_normal_on_fail": True, "reblame": "replace"}
    assert (one.grid.cells == aql.load_map(MAPS_DIR / "consistent" / "consistent_1_scattered_180.txt").cells).all()
    # of its accelerated reading, #4 and #10 differ from METHOD.md's defaults (QN not updated on a fail
    # move, greedy run over QT); the other four are the defaults
    assert one.changes == {"greedy_values": "normal", "q_normal_on_fail": True} and zero.changes == {}
    assert (zero.title, one.title) == ("", "the inference's world 1 (map scattered_180)")
    saved = len(consistent_readings(MAPS_DIR / "consistent"))
    with pytest.raises(ParameterError, match=rf"world must be in \[0, {saved}\].*got {saved + 1}"):
        figure_world(saved + 1)
    with pytest.raises(ParameterError, match="world must be an int >= 0, got -1"):
        figure_world(-1)


def test_a_figure_notebook_runs_in_a_drawn_world_beside_the_reconstruction(tmp_path):
    """fig5 with -p world 1: the world's map and reading, outputs named _world1 (the reconstruction's
    names untouched), the move into a fail state found on that map, the verdict naming the world."""
    result = subprocess.run(
        [sys.executable, "-m", "aql", "reproduce", "fig5_q_values", "-p", "world", "1", "-p", "n_seeds", "6",
         "-p", "include_q_normal_on_fail", "False", "--output-dir", str(tmp_path)],
        capture_output=True, text=True, cwd=tmp_path, timeout=600)
    assert result.returncode == 0, result.stderr
    data = tmp_path / "data"
    assert [p.name for p in (tmp_path / "notebooks").iterdir()] == ["fig5_q_values_world1.ipynb"]
    assert not (data / "fig5_q_values.csv").exists() and (tmp_path / "figures" / "fig5_q_values_world1.png").exists()
    pairs = pd.read_csv(data / "fig5_q_values_world1_pairs.csv").set_index("pair")
    # on consistent_1 the start's east neighbour is a fail cell (its bottom row reads "SF...")
    assert pairs.loc["Q(1,1)", "next state is"] == "fail state"
    sidecar = json.loads((data / "fig5_q_values_world1_pairs.json").read_text())
    assert sidecar["parameters"]["map"] == "aql/maps/consistent/consistent_1_scattered_180.txt"
    # its reading of the accelerated algorithm's training (#4 alternative) is run although not asked for
    assert set(pd.read_csv(data / "fig5_q_values_world1_never_updated.csv")["variant"]) == {"ql", "aql", "aql_qnof"}
    verdict = (data / "fig5_q_values_world1_verdict.md").read_text()
    assert verdict.startswith("**In the inference's consistent world 1, map `scattered_180`")
    assert "runs as the row `aql_qnof` (its training" in verdict and "Q(1,1), shows what each algorithm" in verdict
    assert "at most 10,000 training steps per episode" in verdict  # its #9 step limit, not the default's


def test_fig6_refuses_readings_that_contradict_the_world(tmp_path):
    result = subprocess.run(
        [sys.executable, "-m", "aql", "reproduce", "fig6_optimal_path", "-p", "world", "1", "-p", "greedy_values",
         "normal", "-p", "n_seeds", "0", "--output-dir", str(tmp_path)],
        capture_output=True, text=True, cwd=tmp_path, timeout=600)
    assert result.returncode != 0
    assert "world 1 brings its own readings of #4 and #10" in result.stderr
