"""Test set-up: import the packages from the colcon install, else from src/.

``make test`` sources ``install/setup.sh`` first, so the tests exercise the
installed packages; a bare ``pytest tests`` in a checkout falls back to the
sources.
"""

import importlib.util
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
for package in sorted((ROOT / "src").iterdir()):
    if (package / "package.xml").is_file() and importlib.util.find_spec(package.name) is None:
        sys.path.insert(0, str(package))
