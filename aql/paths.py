"""Every path the project writes or reads, built from the package's own location.

Notebooks and scripts therefore run from any working directory.
"""

from pathlib import Path

PACKAGE_DIR = Path(__file__).resolve().parent
ROOT = PACKAGE_DIR.parent
MAPS_DIR = PACKAGE_DIR / "maps"
PAPER_MAP = MAPS_DIR / "fig3_reconstruction.txt"
DATA_DIR = ROOT / "data"
FIGURES_DIR = ROOT / "figures"
NOTEBOOKS_DIR = ROOT / "notebooks"
