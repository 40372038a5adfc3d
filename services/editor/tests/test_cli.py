"""`roomflow edit` as a user runs it: a real uvicorn process, the one printed line, the token."""

from __future__ import annotations

import os
import re
import subprocess
import sys
import urllib.error
import urllib.request
from pathlib import Path

import pytest

LINE = re.compile(r"^roomflow edit: http://127\.0\.0\.1:(\d+)/#token=([A-Za-z0-9_-]{20,})$")


CLI = [sys.executable, "-c", "import sys; from roomflow.core.cli import main; sys.exit(main())", "edit"]


def start(args: list[str]) -> subprocess.Popen:
    """`roomflow edit ARGS` run from a scratch folder, as a user would (BROWSER=false: nothing opens)."""
    return subprocess.Popen([*CLI, *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env={**os.environ, "BROWSER": "false"}, cwd=Path(args[0]).parent)


def get(url: str, token: str | None) -> int:
    request = urllib.request.Request(url, headers={"Authorization": f"Bearer {token}"} if token else {})
    try:
        with urllib.request.urlopen(request, timeout=10) as response:
            return response.status
    except urllib.error.HTTPError as error:
        return error.code


@pytest.mark.integration
def test_prints_one_line_and_serves_with_its_token(scene_dir: Path) -> None:
    process = start([str(scene_dir / "scene.json"), "--cloud", str(scene_dir / "cloud.npy"), "--port", "0",
                     "--no-browser"])
    try:
        line = process.stdout.readline().rstrip("\n")
        match = LINE.match(line)
        assert match, f"unexpected first line {line!r}; stderr: {process.stderr.read() if process.poll() else ''}"
        port, token = match.groups()
        base = f"http://127.0.0.1:{port}"
        assert get(f"{base}/api/scene", token) == 200
        assert get(f"{base}/api/scene", None) == 401
        assert get(f"{base}/", None) == 200
        assert (scene_dir / "scene.history" / "r000001.json").is_file()
    finally:
        process.terminate()
        process.wait(timeout=20)
    second = start([str(scene_dir / "scene.json"), "--no-browser"])
    try:
        other_token = LINE.match(second.stdout.readline().rstrip("\n")).group(2)
        assert other_token != token  # a new token per start
    finally:
        second.terminate()
        second.wait(timeout=20)


@pytest.mark.integration
def test_non_loopback_host_warns_and_still_needs_the_token(scene_dir: Path) -> None:
    process = start([str(scene_dir / "scene.json"), "--host", "0.0.0.0", "--no-browser"])
    try:
        line = process.stdout.readline().rstrip("\n")
        port, token = LINE.match(line).groups()
        assert get(f"http://127.0.0.1:{port}/api/scene", None) == 401
        assert get(f"http://127.0.0.1:{port}/api/scene", token) == 200
    finally:
        process.terminate()
        _, stderr = process.communicate(timeout=20)
    assert "warning: listening on 0.0.0.0, not loopback" in stderr


def test_bad_target_is_one_clear_line(tmp_path: Path) -> None:
    result = subprocess.run([*CLI, str(tmp_path / "missing.json"), "--no-browser"], capture_output=True, text=True,
                            timeout=60, cwd=tmp_path)
    assert result.returncode == 2
    assert result.stderr.startswith(f"roomflow edit: error: {tmp_path / 'missing.json'} does not exist")
    assert "Traceback" not in result.stderr
    (tmp_path / "broken.json").write_text('{"shell": {"size": [3, 3, -1]}}')
    result = subprocess.run([*CLI, str(tmp_path / "broken.json"), "--no-browser"], capture_output=True, text=True,
                            timeout=60, cwd=tmp_path)
    assert result.returncode == 2 and "shell.size" in result.stderr and "Traceback" not in result.stderr
