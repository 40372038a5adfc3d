"""Install the toy stage plugin (tests/plugins/toystage, its own distribution) for a test.

``pip install --target`` into a folder that the test puts on PYTHONPATH: the plugin's entry
points (a stage and a CLI command) are then found like those of any installed distribution.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

TOY_SOURCE = Path(__file__).resolve().parents[3] / "tests" / "plugins" / "toystage"


def install_toy_plugin(root: Path) -> Path:
    """pip-install the toy plugin under ``root``; returns the folder to put on PYTHONPATH."""
    source, target = root / "toystage-src", root / "site"
    shutil.copytree(TOY_SOURCE, source, ignore=shutil.ignore_patterns("build", "*.egg-info"))  # build litter stays out of the tree
    subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--disable-pip-version-check",
                    "--target", str(target), str(source)], check=True, capture_output=True, timeout=300)
    return target
