"""What a process loads before it computes: ``import aql`` loads nothing heavy, the Gymnasium id is
registered however aql and Gymnasium are imported, and ``aql run`` loads no pandas."""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap

import pytest

HEAVY = ("numpy", "numba", "gymnasium", "pandas", "pyarrow", "scipy")


def python(code: str, cwd=None, args=()) -> subprocess.CompletedProcess:
    """Run ``code`` in a fresh interpreter; fail the test with its stderr if it fails."""
    result = subprocess.run([sys.executable, "-c", textwrap.dedent(code), *args], cwd=cwd,
                            capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    return result


def loaded_after(code: str) -> set[str]:
    """The heavy top-level packages in ``sys.modules`` after ``code`` ran in a fresh process."""
    result = python(code + "\nimport json, sys\n"
                    "print(json.dumps(sorted({m.split('.')[0] for m in sys.modules})))")
    return set(json.loads(result.stdout.splitlines()[-1])) & set(HEAVY)


def test_import_aql_loads_nothing_heavy():
    assert loaded_after("import aql") == set()


def test_registering_loads_no_numba_until_an_env_is_made():
    assert loaded_after("import aql, gymnasium\nassert 'aql/FailGrid-v0' in gymnasium.registry") \
        == {"numpy", "gymnasium"}
    assert "numba" in loaded_after("import aql, gymnasium\ngymnasium.make('aql/FailGrid-v0')")


ORDERS = {
    "aql first": "import aql\nimport gymnasium",  # registered when gymnasium loads
    "gymnasium first": "import gymnasium\nimport aql",  # registered at once
    # a check that Gymnasium is installed loads nothing, and must not use up the registration
    "a find_spec check first": "import importlib.util, aql\n"
                               "assert importlib.util.find_spec('gymnasium')\nimport gymnasium",
}
CASES = [(order, env_id) for order in ORDERS for env_id in ("aql/FailGrid-v0", "aql:aql/FailGrid-v0")]
# and a program that never imports aql: the id's module part does (Gymnasium 1.x reads no plugin
# entry points, so the plain id needs an import of aql somewhere)
ORDERS["aql never imported"] = "import gymnasium"
CASES.append(("aql never imported", "aql:aql/FailGrid-v0"))


@pytest.mark.parametrize("order, env_id", CASES)
def test_the_id_works_whichever_is_imported_first(order, env_id):
    code = ORDERS[order]
    result = python(code + f"""
        env = gymnasium.make({env_id!r})
        observation, info = env.reset(seed=0)
        spec = gymnasium.spec("aql/FailGrid-v0")
        print(observation, spec.entry_point, spec.max_episode_steps)
    """.replace("\n        ", "\n"))
    assert result.stdout.split() == ["0", "aql.world.gym_env:FailGridEnv", "100000"]
    assert "Overriding" not in result.stderr


@pytest.mark.parametrize("package_imports", ["import aql", "import gymnasium\nimport aql"])
def test_the_id_works_under_python_m_of_a_package_that_imports_aql(tmp_path, package_imports):
    """issue 14: ``python -m mypkg.train`` with ``import aql`` in ``mypkg/__init__.py`` raised
    NamespaceNotFound (registration was skipped whenever sys.argv[0] was "-m")."""
    package = tmp_path / "mypkg"
    package.mkdir()
    (package / "__init__.py").write_text(package_imports + "\n")
    (package / "train.py").write_text(textwrap.dedent("""
        import gymnasium

        for env_id in ("aql/FailGrid-v0", "aql:aql/FailGrid-v0"):
            env = gymnasium.make(env_id)
            print(env.reset(seed=0)[0], env.step(0)[0])
    """))
    result = subprocess.run([sys.executable, "-m", "mypkg.train"], cwd=tmp_path,
                            capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    assert result.stdout.split() == ["0", "1", "0", "1"]


def test_gymnasium_keeps_its_own_loader_after_registering():
    result = python("""
        import aql, gymnasium, sys
        from aql.world.registration import _GymnasiumWatcher
        print(type(gymnasium.__spec__.loader).__name__, type(gymnasium.__loader__).__name__)
        print(any(isinstance(f, _GymnasiumWatcher) for f in sys.meta_path))
    """)
    assert result.stdout.split() == ["SourceFileLoader", "SourceFileLoader", "False"]


def test_a_failed_registration_is_one_warning_not_a_failed_import():
    result = python("""
        import warnings
        import aql
        from aql.world import registration
        registration.register = lambda: 1 / 0
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            import gymnasium
        print(len(caught), "aql/FailGrid-v0" in gymnasium.registry)
        print(caught[0].message)
    """)
    lines = result.stdout.splitlines()
    assert lines[0] == "1 False"
    assert lines[1].startswith("aql: could not register aql/FailGrid-v0 with Gymnasium (")
