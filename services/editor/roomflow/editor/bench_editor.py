"""Editor benchmark: a 2 M-point cloud with 300 objects in headless Chromium, and the save path.

Figures (issue 14 targets): time from navigation to the first drawn frame (scene) and to the frame
with the cloud (target 3 s), bytes per point of the cloud transfer (target <= 16), and the server
time to save a 300-object scene (target <= 200 ms). Baselines measured in the same run: the same
page on a 12-object scene without a cloud, and serialising the scene once (model_dump_json).
Needs Debian's chromium and the built page (`make web`).
"""

from __future__ import annotations

import json
import statistics
import tempfile
import time
from pathlib import Path

CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--use-angle=swiftshader", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync", "--no-first-run"]


def _write_case(folder: Path, rows: int, columns: int, points: int) -> Path:
    from roomflow.core.contracts.loading import dump_model
    from roomflow.core.formats.cloud import save_cloud
    from roomflow.editor.sample import sample_cloud, sample_scene

    folder.mkdir(parents=True, exist_ok=True)
    scene = sample_scene(rows=rows, columns=columns)
    dump_model(scene, folder / "scene.json")
    if points:
        save_cloud(folder / "cloud.npy", sample_cloud(scene, points))
    return folder


def _serve(folder: Path):
    from roomflow.editor.server import EditorServer
    from roomflow.editor.source import resolve_source

    cloud = folder / "cloud.npy"
    return EditorServer(resolve_source(folder / "scene.json", cloud=cloud if cloud.exists() else None)).start_in_thread()


def _first_frames(browser, url: str) -> dict:
    context = browser.new_context(bypass_csp=True, viewport={"width": 1280, "height": 800})
    page = context.new_page()
    page.goto(url)
    page.wait_for_function("window.__roomflowEditor && window.__roomflowEditor.ready", timeout=120_000)
    page.wait_for_function("!window.__roomflowEditor.cloudPoints || window.__roomflowEditor.fullCloudFrameMs",
                           timeout=120_000)
    figures = page.evaluate("({scene: __roomflowEditor.firstFrameMs, cloud: __roomflowEditor.cloudFrameMs,"
                            " full: __roomflowEditor.fullCloudFrameMs, points: __roomflowEditor.cloudPoints})")
    context.close()
    return figures


BARE_PAGE = """<!doctype html><canvas id=c width=1030 height=758></canvas><script>
const gl = document.getElementById('c').getContext('webgl2'); gl.clearColor(0.8, 0.8, 0.8, 1); gl.clear(gl.COLOR_BUFFER_BIT);
gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, new Uint8Array(4)); window.bareFrameMs = performance.now();
</script>"""


def _bare_webgl_frame(browser) -> float:
    """Navigation to a cleared WebGL2 canvas, ms: what Chromium + SwiftShader cost before any editor code."""
    context = browser.new_context(viewport={"width": 1280, "height": 800})
    page = context.new_page()
    page.goto("data:text/html," + BARE_PAGE)
    page.wait_for_function("window.bareFrameMs !== undefined", timeout=60_000)
    value = page.evaluate("window.bareFrameMs")
    context.close()
    return value


def _save_times(server, repeats: int) -> list[float]:
    import httpx

    headers = {"Authorization": f"Bearer {server.token}"}
    base = f"http://127.0.0.1:{server.port}"
    times = []
    with httpx.Client(base_url=base, headers=headers, timeout=60) as client:
        body = client.get("/api/scene").json()
        for _ in range(repeats):
            body["scene"]["objects"][0]["pose"]["position"][0] += 0.001
            response = client.put("/api/scene", content=json.dumps(body), headers={"Content-Type": "application/json"})
            response.raise_for_status()
            body["revision"] = response.json()["revision"]
            times.append(float(response.headers["server-timing"].split("dur=")[1]))
    return times


def main(quick: bool = False) -> dict:
    from playwright.sync_api import sync_playwright

    from roomflow.core.contracts.scene import Scene

    rows, columns, points = (5, 6, 200_000) if quick else (10, 10, 2_000_000)
    with tempfile.TemporaryDirectory(prefix="bench-editor-") as scratch:
        started = time.perf_counter()
        big = _write_case(Path(scratch) / "big", rows, columns, points)
        small = _write_case(Path(scratch) / "small", 2, 2, 0)
        print(f"case: {rows * columns * 3} objects, {points:,} points (made in {time.perf_counter() - started:.1f} s)")
        servers = {name: _serve(folder) for name, folder in (("big", big), ("small", small))}
        try:
            body = servers["big"].app.cloud.level()[0]
            count = servers["big"].app.cloud.level()[1]
            with sync_playwright() as playwright:
                browser = playwright.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
                _first_frames(browser, servers["small"].url)  # warm the browser's caches and shaders once
                bare = _bare_webgl_frame(browser)
                baseline = _first_frames(browser, servers["small"].url)
                loaded = _first_frames(browser, servers["big"].url)
                browser.close()
            saves = _save_times(servers["big"], repeats=5 if quick else 15)
            scene = Scene.model_validate_json((big / "scene.json").read_bytes())
            serialise = min(_timed(lambda: scene.model_dump_json(indent=1)) for _ in range(5))
        finally:
            for server in servers.values():
                server.stop()
    objects = rows * columns * 3
    save_ms = statistics.median(saves)
    figures = {"objects": objects, "points": loaded["points"], "first_frame_ms": loaded["scene"],
               "cloud_frame_ms": loaded["cloud"], "full_cloud_frame_ms": loaded["full"],
               "baseline_first_frame_ms": baseline["scene"], "bare_webgl_frame_ms": bare,
               "bytes_per_point": len(body) / max(1, count), "save_ms_median": save_ms,
               "serialise_ms": 1000 * serialise}
    print(f"first frame (scene, {objects} objects): {loaded['scene']:.0f} ms after navigation (target 3000 ms); "
          f"with the coarse cloud: {loaded['cloud']:.0f} ms; with all {loaded['points']:,} points: {loaded['full']:.0f} ms; "
          f"baseline 12-object page {baseline['scene']:.0f} ms (ratio {loaded['scene'] / baseline['scene']:.2f}); "
          f"a bare WebGL2 clear {bare:.0f} ms")
    print(f"cloud transfer: {figures['bytes_per_point']:.1f} bytes/point ({len(body) / 1e6:.1f} MB; target <= 16)")
    print(f"save {objects} objects: median {save_ms:.1f} ms server time over {len(saves)} saves (target 200 ms); "
          f"serialising the scene alone {1000 * serialise:.1f} ms (ratio {save_ms / (1000 * serialise):.1f})")
    return figures


def _timed(function) -> float:
    started = time.perf_counter()
    function()
    return time.perf_counter() - started


if __name__ == "__main__":
    from roomflow.core.bench import bench_parser

    main(quick=bench_parser(__spec__.name, __doc__).parse_args().quick)
