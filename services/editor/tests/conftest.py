"""Fixtures of the editor tests: a small fitted scene and cloud on disk, a served editor, real Chromium."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from roomflow.core.contracts.loading import dump_model
from roomflow.core.formats.cloud import save_cloud
from roomflow.editor.sample import sample_cloud, sample_scene

CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--use-angle=swiftshader", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync", "--no-first-run"]


@pytest.fixture
def scene_dir(tmp_path: Path) -> Path:
    """tmp/scene.json (2 x 2 tables, 8 chairs, one low-confidence, one fit warning) and tmp/cloud.npy (60k points)."""
    scene = sample_scene().model_copy(update={"warnings": ["person: no instances (no people in the capture?)"]})
    dump_model(scene, tmp_path / "scene.json")
    save_cloud(tmp_path / "cloud.npy", sample_cloud(scene, 60_000))
    return tmp_path


@pytest.fixture
def served(scene_dir: Path):
    """An editor server on a free loopback port, in this process; stopped after the test."""
    from roomflow.editor.server import EditorServer
    from roomflow.editor.source import resolve_source

    server = EditorServer(resolve_source(scene_dir / "scene.json", cloud=scene_dir / "cloud.npy")).start_in_thread()
    yield server
    server.stop()


@pytest.fixture(scope="session")
def chromium():
    """Debian's Chromium driven by Playwright (SwiftShader WebGL); skipped only where it is not installed."""
    if shutil.which(CHROMIUM) is None:
        pytest.skip("chromium is not installed (make system installs it)")
    from roomflow.editor.app import STATIC_DIR

    assert (STATIC_DIR / "editor.js").is_file(), "the editor page is not built: run `make web`"
    from playwright.sync_api import sync_playwright

    with sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        yield browser
        browser.close()


@pytest.fixture
def open_editor():
    """open_editor(browser, url): a new page on the editor, once it has drawn the scene and the cloud."""
    return _open_editor


def _open_editor(browser, url: str, width: int = 1280, height: int = 800):
    context = browser.new_context(bypass_csp=True, viewport={"width": width, "height": height})
    page = context.new_page()
    errors: list[str] = []
    page.on("pageerror", lambda error: errors.append(str(error)))
    page.goto(url)
    page.wait_for_function("window.__roomflowEditor && window.__roomflowEditor.ready", timeout=60_000)
    page.errors = errors  # type: ignore[attr-defined]
    return page
