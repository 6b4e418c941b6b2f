"""Every path the project writes or reads, built from the package's own location.

Notebooks and scripts therefore run from any working directory. Sweep stores
(large, not committed) go under ``build/sweeps/`` or ``$AQL_STORE``.
"""

import os
from pathlib import Path

PACKAGE_DIR = Path(__file__).resolve().parent
ROOT = PACKAGE_DIR.parent
MAPS_DIR = PACKAGE_DIR / "maps"
PAPER_MAP = MAPS_DIR / "fig3_reconstruction.txt"
DATA_DIR = ROOT / "data"
SWEEPS_DIR = DATA_DIR / "sweeps"  # the studies' specs and their committed tables
FIGURES_DIR = ROOT / "figures"
NOTEBOOKS_DIR = ROOT / "notebooks"
STORE_DIR = Path(os.environ.get("AQL_STORE") or ROOT / "build" / "sweeps")
