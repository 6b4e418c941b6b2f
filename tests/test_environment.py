"""The environment and the repository's metadata: the lock, the venv, Binder, CITATION.cff.

environment.txt pins the direct dependencies, requirements.lock every package
(transitive ones included); the Makefile installs the first constrained by the
second, and Binder (binder/requirements.txt) includes both.
"""

from __future__ import annotations

import datetime
import importlib.metadata
import re
import sys
import tomllib
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
ENVIRONMENT = ROOT / "environment.txt"
LOCK = ROOT / "requirements.lock"
BINDER = ROOT / "binder"
CITATION = ROOT / "CITATION.cff"
PAPER_DOI = "10.1109/ICSMC.2008.4811370"

PIN = re.compile(r"^([A-Za-z0-9][A-Za-z0-9._-]*)==([A-Za-z0-9][A-Za-z0-9.+!_-]*)$")


def canonical(name: str) -> str:
    """A distribution name as PEP 503 compares it (PyYAML, pyyaml and py_yaml are one)."""
    return re.sub(r"[-_.]+", "-", name).lower()


def pins(path: Path, allowed: tuple[str, ...] = ()) -> list[tuple[int, str, str]]:
    """``(line number, name, version)`` of every ``name==version`` line; any other line fails.

    Comments and blank lines are skipped in environment.txt (``allowed`` names
    its other accepted lines); the lock has no blank line.
    """
    found, bad = [], []
    for number, line in enumerate(path.read_text().splitlines(), start=1):
        text = line.strip()
        if text.startswith("#") or text in allowed or (not text and path != LOCK):
            continue
        match = PIN.match(text)
        if match:
            found.append((number, match.group(1), match.group(2)))
        else:
            bad.append(f"{path.name} line {number}: {line!r}")
    if bad:
        pytest.fail(f"lines that are not `name==version` or a comment: {'; '.join(bad)}")
    return found


def lock_versions() -> dict[str, str]:
    return {canonical(name): version for _, name, version in pins(LOCK)}


def pyproject() -> dict:
    return tomllib.loads((ROOT / "pyproject.toml").read_text())


# --- requirements.lock against environment.txt and the venv -------------------------


def test_lock_lines_are_pins_or_comments_and_it_opens_with_how_to_regenerate():
    assert pins(LOCK), "requirements.lock pins no package"
    header = LOCK.read_text().splitlines()[0]
    assert header.startswith("#"), f"requirements.lock should open with its header comment, not {header!r}"
    assert "pip freeze --exclude-editable" in LOCK.read_text(), (
        "requirements.lock's header should give the command that regenerates it"
    )


def test_lock_has_no_package_twice():
    seen: dict[str, int] = {}
    twice = []
    for number, name, _ in pins(LOCK):
        key = canonical(name)
        if key in seen:
            twice.append(f"{name} (lines {seen[key]} and {number})")
        seen.setdefault(key, number)
    assert not twice, f"requirements.lock pins a package twice: {', '.join(twice)}"


def test_every_pin_of_environment_txt_is_in_the_lock_with_the_same_version():
    lock = lock_versions()
    disagree = []
    for number, name, version in pins(ENVIRONMENT, allowed=("-e .",)):
        locked = lock.get(canonical(name))
        if locked != version:
            where = "missing from the lock" if locked is None else f"the lock pins {locked}"
            disagree.append(f"{name}=={version} (environment.txt line {number}): {where}")
    assert not disagree, (
        "requirements.lock disagrees with environment.txt, regenerate it (see its header): "
        + "; ".join(disagree)
    )


def test_the_lock_leaves_out_aql_itself():
    assert "aql" not in lock_versions(), "requirements.lock pins aql, which environment.txt installs from the checkout"


def test_installed_versions_are_the_locked_ones():
    wrong = []
    for name, version in lock_versions().items():
        try:
            installed = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            wrong.append(f"{name}: not installed (lock {version})")
            continue
        if installed != version:
            wrong.append(f"{name}: installed {installed}, lock {version}")
    assert not wrong, (
        f"the environment of {sys.prefix} differs from requirements.lock (make rebuilds it when "
        f"the lock changes): {'; '.join(wrong)}"
    )


def test_the_makefile_builds_the_venv_with_the_lock():
    makefile = (ROOT / "Makefile").read_text()
    rule = re.search(r"^\$\(STAMP\):(.*)\n((?:\t.*\n)+)", makefile, re.M)
    assert rule, "the Makefile has no `$(STAMP):` rule"
    prerequisites, recipe = rule.group(1).split(), rule.group(2)
    for needed in ("environment.txt", "requirements.lock"):
        assert needed in prerequisites, f"the Makefile's $(STAMP) rule should depend on {needed}"
    assert re.search(r"-r environment\.txt -c requirements\.lock\b", recipe), (
        "the Makefile's $(STAMP) rule should install with `pip install -r environment.txt -c requirements.lock`"
    )


# --- Binder ---------------------------------------------------------------------------


@pytest.mark.filterwarnings("ignore::DeprecationWarning")  # pip's own use of pkg_resources
def test_binder_requirements_include_the_pinned_environment(monkeypatch):
    """pip's own requirement-file parser, the code `pip install -r` runs, resolves every include.

    repo2docker runs `pip install -r binder/requirements.txt` from the repository root;
    pip reads -r/-c paths relative to the including file and an editable path relative
    to the working directory.
    """
    from pip._internal.network.session import PipSession
    from pip._internal.req.constructors import install_req_from_parsed_requirement
    from pip._internal.req.req_file import parse_requirements

    binder_file = BINDER / "requirements.txt"
    for number, line in enumerate(binder_file.read_text().splitlines(), start=1):
        include = re.match(r"^(?:-r|-c|--requirement|--constraint)[ =]\s*(\S+)", line.strip())
        if include:
            target = (binder_file.parent / include.group(1)).resolve()
            assert target.is_file(), f"binder/requirements.txt line {number} names {target}, which does not exist"

    monkeypatch.chdir(ROOT)
    requirements, constraints, editables = {}, {}, []
    for parsed in parse_requirements("binder/requirements.txt", session=PipSession()):
        if parsed.is_editable:
            editables.append(Path(install_req_from_parsed_requirement(parsed).link.file_path))
            continue
        match = PIN.match(parsed.requirement)
        assert match, f"{parsed.comes_from}: {parsed.requirement!r} is not `name==version`"
        (constraints if parsed.constraint else requirements)[canonical(match.group(1))] = match.group(2)

    expected = {canonical(name): version for _, name, version in pins(ENVIRONMENT, allowed=("-e .",))}
    assert requirements == expected, "binder/requirements.txt does not install environment.txt's pins"
    assert constraints == lock_versions(), "binder/requirements.txt is not constrained by requirements.lock"
    assert editables == [ROOT], f"the editable install of binder/requirements.txt resolves to {editables}, not {ROOT}"


def test_binder_runtime_is_the_python_of_the_lock():
    runtime = (BINDER / "runtime.txt").read_text().strip()
    match = re.fullmatch(r"python-(\d+)\.(\d+)", runtime)
    assert match, f"binder/runtime.txt should read python-X.Y, not {runtime!r}"
    version = (int(match.group(1)), int(match.group(2)))
    assert version == sys.version_info[:2], (
        f"binder/runtime.txt asks for Python {version[0]}.{version[1]}; the lock is made and tested on "
        f"{sys.version_info[0]}.{sys.version_info[1]}"
    )
    assert "CPython %d.%d" % version in LOCK.read_text(), "requirements.lock's header names another Python"


# --- CITATION.cff and LICENSE -----------------------------------------------------------


def test_citation_cff_cites_the_repository_and_the_paper():
    citation = yaml.safe_load(CITATION.read_text())
    missing = [key for key in ("cff-version", "message", "title", "authors", "type", "license", "version",
                               "date-released", "references") if key not in citation]
    assert not missing, f"CITATION.cff lacks {', '.join(missing)}"
    assert citation["cff-version"] == "1.2.0"
    assert citation["type"] == "software"
    assert citation["license"] == "MIT"
    assert citation["version"] == pyproject()["project"]["version"], (
        f"CITATION.cff's version {citation['version']!r} is not pyproject.toml's "
        f"{pyproject()['project']['version']!r}"
    )
    datetime.date.fromisoformat(str(citation["date-released"]))
    assert citation["authors"] and all(author.get("name") or author.get("family-names")
                                       for author in citation["authors"])

    papers = [ref for ref in citation["references"] if ref.get("doi") == PAPER_DOI]
    assert len(papers) == 1, f"CITATION.cff should list the paper, doi {PAPER_DOI}, once under references"
    paper = papers[0]
    assert paper["type"] == "conference-paper"
    assert paper["title"] == "Accelerated Q-learning for fail state and action spaces"
    assert [(a["given-names"], a["family-names"]) for a in paper["authors"]] == [
        ("In-Won", "Park"), ("Jong-Hwan", "Kim"), ("Kui-Hong", "Park")]
    assert (paper["start"], paper["end"], paper["year"]) == (763, 767, 2008)
    assert paper["conference"]["name"] == "2008 IEEE International Conference on Systems, Man and Cybernetics"
    assert f"doi:{PAPER_DOI}" in (ROOT / "README.md").read_text(), "README.md cites another DOI than CITATION.cff"


def test_citation_cff_names_the_authors_and_repository_as_pyproject_and_license_do():
    """One set of authors and at most one repository address, the same in CITATION.cff,
    pyproject.toml and LICENSE, and no placeholder where the address is unknown."""
    citation = yaml.safe_load(CITATION.read_text())
    project = pyproject()["project"]
    names = [author.get("name") or f"{author['given-names']} {author['family-names']}"
             for author in citation["authors"]]
    assert names == [author["name"] for author in project["authors"]], (
        "CITATION.cff and pyproject.toml name different authors")
    holder = re.search(r"Copyright \(c\) \d{4} (.+)", (ROOT / "LICENSE").read_text())[1]
    assert holder.lower() == " and ".join(names).lower(), "LICENSE names another copyright holder"
    repository = citation.get("repository-code")
    assert repository == project.get("urls", {}).get("Repository"), (
        "CITATION.cff's repository-code and pyproject.toml's project.urls.Repository differ")
    if repository is not None:
        assert re.fullmatch(r"https://github\.com/[\w.-]+/[\w.-]+", repository), repository
        assert "GITHUB_REPOSITORY" not in repository and "example" not in repository


def test_license_is_the_mit_license_citation_cff_names():
    text = (ROOT / "LICENSE").read_text()
    assert text.startswith("MIT License\n"), "LICENSE is not the MIT License that CITATION.cff names"
    assert "Copyright (c) 2026 the aql authors" in text


def test_citation_cff_prefers_the_paper_and_exports_to_bibtex_that_compiles():
    citation = yaml.safe_load(CITATION.read_text())
    preferred = citation["preferred-citation"]
    paper = next(ref for ref in citation["references"] if ref.get("doi") == PAPER_DOI)
    assert preferred == paper, "CITATION.cff's preferred-citation is not the paper it lists"

    def strings(value):
        if isinstance(value, str):
            yield value
        elif isinstance(value, dict):
            for item in value.values():
                yield from strings(item)
        elif isinstance(value, list):
            for item in value:
                yield from strings(item)

    bare = [text for text in strings(citation) if re.search(r"(?<!\\)&", text)]
    assert not bare, f"a bare & breaks LaTeX in a BibTeX export: {bare}"


def test_no_dead_binder_link_and_a_post_build_that_warms_numba():
    readme = (ROOT / "README.md").read_text()
    assert "GITHUB_REPOSITORY" not in readme and "mybinder.org/v2/gh/" not in readme
    assert "lab/tree/notebooks" in readme  # how to launch it, without the repository's address
    post_build = BINDER / "postBuild"
    assert post_build.stat().st_mode & 0o111, "binder/postBuild must be executable"
    commands = [line for line in post_build.read_text().splitlines() if line.startswith("python")]
    assert commands == ['python -c "from aql.runs.experiment import warm_up; warm_up()"']
    from aql.runs.experiment import warm_up  # the name postBuild calls exists

    assert callable(warm_up)
