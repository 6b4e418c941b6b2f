"""Every committed sidecar names clean code: a ``code_commit`` ending in ``+dirty`` fails here unless
the sidecar says, in ``code_commit_check``, what was checked; and ``aql sweep --table`` says so on
a dirty tree instead of writing it silently."""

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

ROOT = Path(__file__).resolve().parents[1]
SIDECARS = sorted(p for p in (ROOT / "data").rglob("*.json")
                  if "code_commit" in json.loads(p.read_text()))
IS_GIT = subprocess.run(["git", "rev-parse", "--git-dir"], cwd=ROOT, capture_output=True).returncode == 0


def result_fingerprint_at(commit: str) -> str | None:
    """aql.runs.spec.code_fingerprint() as that commit's tree computes it (its own RESULT_MODULES),
    or None if the commit is not in this clone."""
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


@pytest.mark.parametrize("path", SIDECARS, ids=lambda p: str(p.relative_to(ROOT / "data")))
def test_no_sidecar_records_dirty_code_unexplained(path):
    sidecar = json.loads(path.read_text())
    if sidecar["code_commit"].endswith("+dirty"):
        assert "code_commit_check" in sidecar, (
            f"{path.relative_to(ROOT)} was written from code with uncommitted changes "
            f"({sidecar['code_commit']}): commit the code and write it again")


@pytest.mark.skipif(not IS_GIT, reason="needs the git history")
@pytest.mark.parametrize("path", [p for p in SIDECARS if "code_commit_check" in json.loads(p.read_text())],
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
    at_commit = result_fingerprint_at(commit)
    if at_commit is None:
        pytest.skip(f"{commit} is not in this clone")
    assert at_commit == fingerprint


def test_sweep_table_on_a_dirty_tree_says_so(tmp_path, monkeypatch, capsys):
    (tmp_path / "tiny.txt").write_text("..FG\n.F..\nS...\n")
    spec = tmp_path / "spec.yaml"
    spec.write_text(yaml.safe_dump({"name": "tiny", "maps": ["tiny.txt"], "algorithms": ["ql"],
                                    "seeds": "0", "episodes": 3}))
    table = tmp_path / "tiny.parquet"
    monkeypatch.setattr(aql.provenance, "code_commit", lambda: "0123abc+dirty")
    assert main(["sweep", str(spec), "--out", str(tmp_path / "store"), "--jobs", "1", "--quiet",
                 "--table", str(table)]) == 0
    assert json.loads(table.with_suffix(".json").read_text())["code_commit"] == "0123abc+dirty"
    err = capsys.readouterr().err
    assert "uncommitted changes" in err and "0123abc+dirty" in err and "--as-stored" in err

    monkeypatch.setattr(aql.provenance, "code_commit", lambda: "0123abc")
    assert main(["sweep", str(spec), "--out", str(tmp_path / "store"), "--as-stored", "--quiet",
                 "--table", str(table)]) == 0
    assert capsys.readouterr().err == ""
