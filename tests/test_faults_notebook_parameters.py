"""``aql reproduce NAME -p NAME VALUE``: a parameter is read with the type its notebook declares
and refused, in one line with exit code 2, before any kernel starts: an integer beyond 64 bits,
a value of the wrong type, a ``-p`` without its value. A ``str`` parameter takes the text exactly
as typed (``-p map_file ''`` is its empty default). No test here starts a kernel."""

from __future__ import annotations

import nbformat
import pytest

from aql.notebook import ParameterError, check_parameters
from aql.notebook import reproduce
from aql.paths import NOTEBOOKS_DIR

FIG3 = NOTEBOOKS_DIR / "fig3_map.ipynb"  # map_file: str = ""
FIG4 = NOTEBOOKS_DIR / "fig4_learning_curve.ipynb"  # n_seeds: int = 1000
FIG5 = NOTEBOOKS_DIR / "fig5_q_values.ipynb"  # tolerance: float = 0.01


@pytest.fixture(autouse=True)
def no_kernel(monkeypatch):
    """Any notebook execution fails the test: every case here must stop before a kernel."""
    def refuse(*args, **kwargs):
        raise AssertionError("a kernel was about to start")

    monkeypatch.setattr(reproduce, "run_all", refuse)
    monkeypatch.setattr(reproduce.papermill, "execute_notebook", refuse)


def one_error_line(capsys, code, expected: str) -> str:
    """Assert exit code 2 and exactly one line on stderr, ``reproduce: error: ...`` holding
    ``expected`` (no argparse usage, no traceback); return the line."""
    err = capsys.readouterr().err
    assert code == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("reproduce: error: "), err
    assert expected in lines[0], err
    return lines[0]


def run(argv, tmp_path) -> int:
    """``aql reproduce ARGV --output-dir tmp_path`` in-process; its exit code (also when it exits
    through SystemExit, as argparse does)."""
    try:
        return reproduce.main([*argv, "--output-dir", str(tmp_path)])
    except SystemExit as stop:
        return stop.code


# --- integers beyond 64 bits ---------------------------------------------------------------------

@pytest.mark.parametrize("text", ["1000000000000000000000000000", str(2**63), str(-2**63),
                                  str(10**100)])
def test_an_integer_beyond_64_bits_is_refused_before_any_kernel(tmp_path, capsys, text):
    code = run(["fig4_learning_curve", "-p", "n_seeds", text], tmp_path)
    line = one_error_line(capsys, code, "fig4_learning_curve: parameter n_seeds must be a 64-bit "
                                        "integer (|value| < 2**63), got ")
    assert len(line) < 200
    assert not (tmp_path / "notebooks").exists()


def test_an_expression_is_not_evaluated_but_refused_as_text(tmp_path, capsys):
    """``10**27`` is not YAML for a number: it stays the text, which is not an int."""
    code = run(["fig4_learning_curve", "-p", "n_seeds", "10**27"], tmp_path)
    one_error_line(capsys, code, "fig4_learning_curve: parameter n_seeds must be int, got "
                                 "'10**27' (str)")


def test_an_integer_of_more_digits_than_python_converts_gets_one_short_line(tmp_path, capsys):
    code = run(["fig4_learning_curve", "-p", "n_seeds", "1" * 5000], tmp_path)
    line = one_error_line(capsys, code, "parameter n_seeds must be int, got '111")
    assert len(line) < 200


def test_an_integer_too_large_for_a_float_parameter_is_refused(tmp_path, capsys):
    code = run(["fig5_q_values", "-p", "tolerance", "1" + "0" * 400], tmp_path)
    one_error_line(capsys, code, "fig5_q_values: parameter tolerance must be finite")


def test_the_largest_64_bit_integers_pass_the_type_check():
    reproduce.check_given(FIG4, {"n_seeds": 2**63 - 1})
    reproduce.check_given(FIG4, {"example_seed": -(2**63) + 1})


def test_check_parameters_refuses_an_integer_beyond_64_bits_inside_the_notebook_too():
    """The same check runs in the kernel (the cell after the parameters cell)."""
    namespace = {"__annotations__": {"n_seeds": int, "label": "str"}, "n_seeds": 10**27,
                 "label": "x"}
    with pytest.raises(ParameterError, match=r"parameter n_seeds must be a 64-bit integer "
                                             r"\(\|value\| < 2\*\*63\), got 10{27}$"):
        check_parameters(namespace)
    namespace["n_seeds"] = 2**63 - 1
    assert check_parameters(namespace)["n_seeds"] == 2**63 - 1


def test_check_parameters_shows_a_huge_value_short():
    namespace = {"__annotations__": {"n_seeds": "int"}, "n_seeds": 10**5000}
    with pytest.raises(ParameterError) as error:
        check_parameters(namespace)
    assert "an integer of 16610 bits" in str(error.value) and len(str(error.value)) < 200
    namespace = {"__annotations__": {"n_seeds": "int"}, "n_seeds": "9" * 5000}
    with pytest.raises(ParameterError, match=r"got '9{56}\.\.\. \(str\)$"):
        check_parameters(namespace)


# --- a str parameter takes the text as typed -----------------------------------------------------

def test_a_str_parameter_takes_the_text_exactly_as_typed():
    for text in ("", "5", "true", "null", "~", "2008-01-01", " a b ", "[1, 2]"):
        assert reproduce.parse_value(text, "str") == text
    assert reproduce.parse_parameters([("map_file", "")], [FIG3]) == {"map_file": ""}
    assert reproduce.parse_parameters([("map_file", "5")], [FIG3]) == {"map_file": "5"}


def test_other_types_keep_the_yaml_reading():
    assert reproduce.parse_value("5") == 5 and reproduce.parse_value("5", "int") == 5
    assert reproduce.parse_value("0.5", "float") == 0.5
    assert reproduce.parse_value("true", "bool") is True
    assert reproduce.parse_value("") is None
    assert reproduce.parse_value("a: [") == "a: ["  # not YAML: the text
    assert reproduce.parse_value("1" * 5000) == "1" * 5000  # more digits than int() takes
    assert reproduce.parse_parameters([("n_seeds", "20")], [FIG4]) == {"n_seeds": 20}


def test_the_empty_default_of_map_file_passes_the_checks_before_the_kernel():
    """fig3_map declares ``map_file: str = ""``; ``-p map_file ''`` used to be read as None."""
    parameters = reproduce.parse_parameters([("map_file", "")], [FIG3])
    reproduce.check_given(FIG3, parameters)


def make_notebook(path, parameters_source: str):
    """A notebook at ``path`` with one parameters cell (tagged as papermill finds it)."""
    notebook = nbformat.v4.new_notebook()
    cell = nbformat.v4.new_code_cell(parameters_source)
    cell.metadata["tags"] = ["parameters"]
    notebook.cells.append(cell)
    notebook.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3",
                                       "language": "python"}
    nbformat.write(notebook, path)
    return path


def test_a_name_declared_str_in_one_notebook_and_int_in_another_is_refused(tmp_path):
    a = make_notebook(tmp_path / "a.ipynb", 'label: str = ""  # a label\n')
    b = make_notebook(tmp_path / "b.ipynb", "label: int = 0  # a number\n")
    with pytest.raises(ValueError, match="-p label: declared as str in a, int in b; give these "
                                         "notebooks one at a time"):
        reproduce.parse_parameters([("label", "5")], [a, b])
    assert reproduce.parse_parameters([("label", "5")], [a, a]) == {"label": "5"}
    assert reproduce.parse_parameters([("label", "5")], [b]) == {"label": 5}


def test_an_empty_output_dir_is_refused(tmp_path, capsys):
    try:
        code = reproduce.main(["fig3_map", "-p", "output_dir", ""])
    except SystemExit as stop:
        code = stop.code
    one_error_line(capsys, code, "-p output_dir: give a folder")


# --- a bad argument: one line, no usage ----------------------------------------------------------

@pytest.mark.parametrize("argv, expected", [
    (["fig3_map", "-p", "n_seeds"], "argument -p/--parameter: expected 2 arguments"),
    (["fig3_map", "-p"], "argument -p/--parameter: expected 2 arguments"),
    (["fig3_map", "--bogus"], "unrecognized arguments: --bogus"),
])
def test_a_bad_argument_gets_one_line_without_the_usage(capsys, argv, expected):
    with pytest.raises(SystemExit) as stop:
        reproduce.main(argv)
    line = one_error_line(capsys, stop.value.code, expected)
    assert "usage" not in line


def test_help_still_prints_the_usage(capsys):
    with pytest.raises(SystemExit) as stop:
        reproduce.main(["--help"])
    assert stop.value.code == 0
    out = capsys.readouterr().out
    assert out.startswith("usage: aql reproduce") and "-p NAME VALUE" in out
    assert "fig4_learning_curve" in out  # the epilog lists the notebooks


def test_aql_reproduce_through_the_main_command_line(capsys):
    """``aql reproduce ...`` (aql.cli) hands over to this parser: the same one line, exit 2."""
    from aql.cli import main

    with pytest.raises(SystemExit) as stop:
        main(["reproduce", "fig3_map", "-p", "n_seeds"])
    one_error_line(capsys, stop.value.code, "argument -p/--parameter: expected 2 arguments")
    code = main(["reproduce", "fig4_learning_curve", "-p", "n_seeds",
                 "1000000000000000000000000000"])
    one_error_line(capsys, code, "parameter n_seeds must be a 64-bit integer")
