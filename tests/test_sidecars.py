"""Every committed sidecar names the code that wrote it, by a fingerprint of what the code does:
a docstring or a comment does not move it, a changed line does. Sidecars written before the
fingerprint (the studies' tables, which ``make reproduce`` does not rewrite) name a commit
instead, and name clean code or say what was checked."""

from __future__ import annotations

import hashlib
import json
import re
import subprocess
from pathlib import Path

import pytest
import yaml

import aql.provenance
from aql.cli import main
from aql.provenance import code_of, source_fingerprint

ROOT = Path(__file__).resolve().parents[1]
SIDECARS = sorted(p for p in (ROOT / "data").rglob("*.json")
                  if {"code_commit", "code_fingerprint"} & set(json.loads(p.read_text())))
LEGACY = [p for p in SIDECARS if "code_commit" in json.loads(p.read_text())]
IS_GIT = subprocess.run(["git", "rev-parse", "--git-dir"], cwd=ROOT, capture_output=True).returncode == 0


def raw_result_fingerprint_at(commit: str) -> str | None:
    """The result code's fingerprint as that commit's tree computed it (the raw bytes of its own
    RESULT_MODULES, before the fingerprint read syntax trees), or None if the commit is not in
    this clone."""
    def show(path: str) -> bytes:
        return subprocess.run(["git", "show", f"{commit}:{path}"], cwd=ROOT, capture_output=True,
                              check=True).stdout

    try:
        spec = show("aql/runs/spec.py").decode()
    except subprocess.CalledProcessError:
        return None
    modules = re.findall(r'"([^"]+)"', re.search(r"RESULT_MODULES = \((.*?)\)\n", spec, re.S)[1])
    digest = hashlib.sha256()
    for name in modules:
        digest.update(show(f"aql/{name}.py"))
    return digest.hexdigest()


def test_the_sidecars_are_found():
    assert len(SIDECARS) > 20
    assert ROOT / "data" / "sweeps" / "inference_stage_two.json" in SIDECARS
    assert len(SIDECARS) - len(LEGACY) > 20  # make reproduce's, with the fingerprint


@pytest.mark.parametrize("path", [p for p in SIDECARS if p not in LEGACY],
                         ids=lambda p: str(p.relative_to(ROOT / "data")))
def test_a_sidecar_names_its_code_by_fingerprint(path):
    assert re.fullmatch(r"[0-9a-f]{64}", json.loads(path.read_text())["code_fingerprint"])


@pytest.mark.parametrize("path", LEGACY, ids=lambda p: str(p.relative_to(ROOT / "data")))
def test_no_legacy_sidecar_records_dirty_code_unexplained(path):
    sidecar = json.loads(path.read_text())
    if sidecar["code_commit"].endswith("+dirty"):
        assert "code_commit_check" in sidecar, (
            f"{path.relative_to(ROOT)} was written from code with uncommitted changes "
            f"({sidecar['code_commit']}): commit the code and write it again")


@pytest.mark.skipif(not IS_GIT, reason="needs the git history")
@pytest.mark.parametrize("path", [p for p in LEGACY if "code_commit_check" in json.loads(p.read_text())],
                         ids=lambda p: p.name)
def test_a_checked_sidecar_says_what_its_fingerprint_matches(path):
    """A sidecar that was dirty says which commit's result code its fingerprint is; recomputed here."""
    sidecar = json.loads(path.read_text())
    fingerprint = sidecar["parameters"]["result_code_fingerprint"]
    check = sidecar["code_commit_check"]
    if check.startswith("first recorded as"):  # cleaned: the fingerprint is code_commit's
        commit = sidecar["code_commit"]
        assert not commit.endswith("+dirty") and check.startswith(f"first recorded as {commit}+dirty")
    else:  # still dirty: the results are computed_by_commit's, the writer unverified
        assert check.startswith("not verified:") and sidecar["code_commit"].endswith("+dirty")
        commit = sidecar["parameters"]["computed_by_commit"]
    at_commit = raw_result_fingerprint_at(commit)
    if at_commit is None:
        pytest.skip(f"{commit} is not in this clone")
    assert at_commit == fingerprint


# --- the fingerprint ----------------------------------------------------------------------------

MODULE = '''"""A module."""

X = 1  # one


def f(a):
    """Twice a."""
    return 2 * a


class C:
    """A class."""

    def g(self):
        """Only a docstring."""
'''


def test_prose_does_not_count():
    prose = (MODULE.replace('"""A module."""', '"""Another module, longer,\n\nover lines."""')
             .replace("# one", "# the first").replace('"""Twice a."""', "# twice a")
             .replace("\n\n\ndef f", "\n\n\n\ndef f")
             .replace("X = 1  # one", 'X = 1\n"""What X is (an attribute\'s docstring)."""')
             .replace('        """Only a docstring."""', "        pass"))
    assert prose != MODULE and code_of(prose) == code_of(MODULE)


def test_the_written_tree_leaves_out_what_python_versions_differ_on():
    """Python 3.12 adds ``type_params=[]`` to ``ast.dump``, 3.13 drops empty fields: neither
    reaches the text."""
    text = code_of(MODULE)
    assert "type_params" not in text and "=[]" not in text and "=None" not in text
    assert text.startswith("Module(body=[Assign(targets=[Name(id='X', ctx=Store())], value=Constant(value=1))")


def test_the_package_files_do_not_depend_on_where_the_checkout_is(tmp_path, monkeypatch):
    import shutil

    copy = tmp_path / "_notebooks" / "maps" / "aql"  # folders named as the ones left out
    shutil.copytree(aql.provenance.PACKAGE_DIR, copy, ignore=shutil.ignore_patterns("__pycache__", "_notebooks"))
    (copy / "maps" / "notes.swp").write_text("an editor's file")
    here = aql.provenance.package_files()
    monkeypatch.setattr(aql.provenance, "PACKAGE_DIR", copy)
    assert aql.provenance.package_files() == here
    assert all(name.endswith(".py") for name in here) and "learners/protocol.py" in here


@pytest.mark.parametrize("change", [("X = 1", "X = 2"), ("2 * a", "a * 2"), ("def g(self)", "def h(self)"),
                                    ('"""Only a docstring."""', "return 1")])
def test_code_counts(change):
    assert code_of(MODULE.replace(*change)) != code_of(MODULE)


def test_a_docstring_edit_in_the_package_moves_no_fingerprint(tmp_path, monkeypatch):
    """The package's files copied, one docstring and one comment of the result code edited: the
    package's and the result code's fingerprints are the same; a changed constant moves both."""
    import shutil

    from aql.runs.spec import RESULT_MODULES

    copy = tmp_path / "aql"
    shutil.copytree(aql.provenance.PACKAGE_DIR, copy, ignore=shutil.ignore_patterns("__pycache__", "_notebooks"))
    monkeypatch.setattr(aql.provenance, "PACKAGE_DIR", copy)
    names = [f"{m}.py" for m in RESULT_MODULES]
    before = (source_fingerprint(aql.provenance.package_files()), source_fingerprint(names))
    protocol = copy / "learners" / "protocol.py"
    text = protocol.read_text()
    edited = text.replace('"""', '"""Edited. ', 1).replace("# ", "# edited: ", 1)
    assert edited != text
    protocol.write_text(edited)
    assert (source_fingerprint(aql.provenance.package_files()), source_fingerprint(names)) == before
    equations = copy / "learners" / "equations.py"
    code = equations.read_text()
    assert "return " in code
    equations.write_text(code.replace("return ", "return 0 + ", 1))
    after = (source_fingerprint(aql.provenance.package_files()), source_fingerprint(names))
    assert after[0] != before[0] and after[1] != before[1]


def test_a_sweep_table_names_the_code_that_computed_it(tmp_path):
    (tmp_path / "tiny.txt").write_text("..FG\n.F..\nS...\n")
    spec = tmp_path / "spec.yaml"
    spec.write_text(yaml.safe_dump({"name": "tiny", "maps": ["tiny.txt"], "algorithms": ["ql"],
                                    "seeds": "0", "episodes": 3}))
    table = tmp_path / "tiny.parquet"
    assert main(["sweep", str(spec), "--out", str(tmp_path / "store"), "--jobs", "1", "--quiet",
                 "--table", str(table)]) == 0
    sidecar = json.loads(table.with_suffix(".json").read_text())
    from aql.runs.spec import result_code_fingerprint

    assert sidecar["code_fingerprint"] == aql.provenance.code_fingerprint()
    assert sidecar["parameters"]["result_code_fingerprint"] == result_code_fingerprint()
