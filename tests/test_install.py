"""aql as an installed library: the wheel in a fresh virtual environment, used from another folder.

The wheel is built from a copy of the package's files and installed with the ``notebooks`` extra,
pinned by requirements.lock (so pip takes the wheels it already has). Then ``aql run`` and
``aql reproduce fig3_map`` run in an empty folder and write there, not into site-packages; an
extra that is not installed (``dask``) is named in one line.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SOURCES = ("pyproject.toml", "README.md", "LICENSE", "aql", "notebooks")


def run(command, cwd, env=None, timeout=600):
    result = subprocess.run([str(c) for c in command], cwd=cwd, env=env, capture_output=True,
                            text=True, timeout=timeout)
    return result


def test_the_wheel_installs_and_runs_from_another_folder(tmp_path):
    source = tmp_path / "source"
    source.mkdir()
    for name in SOURCES:
        if (ROOT / name).is_dir():
            shutil.copytree(ROOT / name, source / name, symlinks=True,
                            ignore=shutil.ignore_patterns("__pycache__", "*.egg-info"))
        else:
            shutil.copy(ROOT / name, source / name)
    built = run([sys.executable, "-m", "pip", "wheel", "--quiet", "--no-deps", "-w", tmp_path / "dist",
                 source], cwd=tmp_path)
    assert built.returncode == 0, built.stderr[-2000:]
    wheel, = (tmp_path / "dist").glob("aql_park2008-*.whl")

    venv = tmp_path / "venv"
    assert run([sys.executable, "-m", "venv", venv], cwd=tmp_path).returncode == 0
    python, aql = venv / "bin" / "python", venv / "bin" / "aql"
    installed = run([python, "-m", "pip", "install", "--quiet", "--disable-pip-version-check",
                     "-c", ROOT / "requirements.lock", f"{wheel}[notebooks]"], cwd=tmp_path)
    assert installed.returncode == 0, installed.stderr[-2000:]

    env = {k: v for k, v in os.environ.items()
           if not k.startswith(("AQL_", "NUMBA_", "VIRTUAL_ENV", "PYTHONPATH"))}
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    done = run([aql, "run", "--algorithm", "ql", "--seeds", "0-1", "--out", "runs.csv"], elsewhere, env)
    assert done.returncode == 0, done.stderr[-2000:]
    assert (elsewhere / "runs.csv").read_text().startswith("algorithm,")

    done = run([aql, "reproduce", "fig3_map"], elsewhere, env)
    assert done.returncode == 0, done.stderr[-2000:]
    for name in ("fig3_map.csv", "fig3_map_pairs.csv", "fig3_map_verdict.md"):
        assert (elsewhere / "data" / name).read_bytes() == (ROOT / "data" / name).read_bytes(), name
    assert (elsewhere / "figures" / "fig3_map.png").exists()
    assert (elsewhere / "notebooks" / "fig3_map.ipynb").exists()

    site = run([python, "-c", "import aql, pathlib; print(pathlib.Path(aql.__file__).parent)"],
               elsewhere, env).stdout.strip()
    assert "site-packages" in site
    assert not list(Path(site).glob("__pycache__/aql-numba-*")), "numba's cache went into site-packages"
    assert not (Path(site) / "data").exists() and not (Path(site).parent / "data").exists()

    home = tmp_path / "home"
    where = run([python, "-c", "from aql.paths import DATA_DIR, STORE_DIR; print(DATA_DIR, STORE_DIR)"],
                elsewhere, {**env, "AQL_HOME": str(home)})
    assert where.stdout.split() == [str(home / "data"), str(home / "build" / "sweeps")]

    spec = elsewhere / "tiny.yaml"
    spec.write_text("name: tiny\nmaps: [fig3_reconstruction]\nalgorithms: [ql]\nseeds: 0-1\nepisodes: 5\n")
    refused = run([aql, "sweep", spec, "--out", "store", "--scheduler", "local"], elsewhere, env)
    assert refused.returncode == 2
    assert refused.stderr.strip() == ("aql: error: this needs the 'dask' extra (no module named "
                                      "'distributed'): pip install 'aql-park2008[dask]'")
