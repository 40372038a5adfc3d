"""The page's edit model (services/editor/web/src/model.js) under node's own test runner."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest

WEB = Path(__file__).resolve().parents[1] / "web"


def test_edit_model_in_node() -> None:
    node = shutil.which("node")
    if node is None:
        pytest.skip("node is not installed (make web installs it)")
    result = subprocess.run([node, "--test", "test/"], cwd=WEB, capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-2000:]
    assert "# fail 0" in result.stdout and "# pass 8" in result.stdout
