"""The committed data files do not depend on the CPU that computed them.

numpy dispatches its vectorised ``exp``, ``log`` and sums to the best instructions the CPU has
(X86_V3 = AVX2 and FMA3, X86_V4 and the AVX-512 groups), and numba compiles for the host CPU;
either can change a float's last digit. The notebooks whose data is most float-heavy are run again
here with every dispatched group switched off and numba compiling for a generic x86-64, and their
data files must equal the committed ones byte for byte.
"""

from __future__ import annotations

import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd

from aql.notebook import SIGNIFICANT_DIGITS, rounded, rounded_table, write_data

ROOT = Path(__file__).resolve().parents[1]
FLOAT_HEAVY = ("table1_2_algorithms", "fig6_optimal_path")


def dispatched_groups() -> list[str]:
    """numpy's dispatch targets of this build (what NPY_DISABLE_CPU_FEATURES can switch off)."""
    from numpy._core._multiarray_umath import __cpu_dispatch__

    return list(__cpu_dispatch__)


def test_a_last_digit_difference_does_not_reach_the_file(tmp_path):
    x = 0.09362844401338877
    neighbour = np.nextafter(x, 1.0)
    assert neighbour != x
    assert rounded(x) == rounded(neighbour) == 0.0936284440134
    table = pd.DataFrame({"w": [x], "mixed": [neighbour], "n": [3]})
    other = pd.DataFrame({"w": [neighbour], "mixed": [x], "n": [3]})
    a = write_data("a", table, {}, str(tmp_path)).read_bytes()
    b = write_data("b", other, {}, str(tmp_path)).read_bytes()
    assert a == b == b"w,mixed,n\n0.0936284440134,0.0936284440134,3\n"


def test_rounding_keeps_types_and_what_is_not_a_finite_float():
    table = pd.DataFrame({"f": [720.0, math.nan, math.inf, 1 / 3], "o": ["text", 2, None, 2 / 3]})
    out = rounded_table(table)
    assert out["f"].dtype == np.float64 and out["o"].dtype == object
    assert out.to_csv(index=False).splitlines() == [
        "f,o", "720.0,text", ",2", "inf,", f"{1 / 3:.{SIGNIFICANT_DIGITS}g},{2 / 3:.{SIGNIFICANT_DIGITS}g}"]
    assert table["f"].iloc[3] == 1 / 3  # the caller's table is left whole


def test_float_heavy_notebooks_regenerate_byte_for_byte_without_simd(tmp_path):
    groups = dispatched_groups()
    assert groups, "numpy reports no dispatched CPU features to switch off"
    env = dict(os.environ)
    env.pop("NUMBA_DISABLE_JIT", None)
    env.update(NPY_DISABLE_CPU_FEATURES=" ".join(groups), NUMBA_CPU_NAME="generic",
               NUMBA_CACHE_DIR=str(tmp_path / "numba-generic"))
    check = subprocess.run(
        [sys.executable, "-c", "from numpy._core._multiarray_umath import __cpu_features__ as f; "
         f"print(sorted(g for g in {groups!r} if f.get(g)))"],
        env=env, capture_output=True, text=True, check=True)
    assert check.stdout.strip() == "[]", f"still on: {check.stdout}"
    result = subprocess.run(
        [sys.executable, "-m", "aql", "reproduce", *FLOAT_HEAVY, "--output-dir", str(tmp_path / "out")],
        cwd=ROOT, env=env, capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stderr[-2000:]
    written = sorted((tmp_path / "out" / "data").glob("*.csv"))
    assert {p.name.split("_")[0] for p in written} >= {"table1", "fig6"}
    differ = [p.name for p in written if p.read_bytes() != (ROOT / "data" / p.name).read_bytes()]
    assert not differ, f"differ from the committed files without {', '.join(groups)}: {differ}"
    assert (tmp_path / "out" / "data" / "table1_2_algorithms_weights.csv").exists()
    assert (tmp_path / "out" / "data" / "fig6_optimal_path.csv").exists()
