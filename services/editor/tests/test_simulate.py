"""Simulate from the page on real OpenFOAM (coarsest settings): a configuration the run computed comes back
from the run's stage cache at once; another one runs mesh -> solve -> metrics and shows its row and curve."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from roomflow.core.contracts.loading import dump_model
from roomflow.core.contracts.scene import MonitorPoint, Pose, RoomShell, Scene, SceneObject, VentPatch
from roomflow.core.runner import PipelineSpec, run_pipeline
from roomflow.core.store.folder import FolderStore
from roomflow.editor.simulate import NOT_CACHED, configuration_steps
from roomflow.editor.source import resolve_source

pytestmark = [pytest.mark.slow, pytest.mark.integration]

MESH = {"preset": "coarse", "base_cell_m": 0.2}
SOLVE = {"iterations": 30, "end_time_constants": 1.0, "steps_per_time_constant": 10}


def servers_wait(condition, timeout_s: float) -> None:
    import time

    deadline = time.monotonic() + timeout_s
    while not condition():
        assert time.monotonic() < deadline, "timed out"
        time.sleep(0.2)


def tiny_scene() -> Scene:
    """A 2.0 x 1.6 x 1.5 m room, one supply and one exhaust, one chair: ~2k cells at a 0.2 m base cell."""
    return Scene(
        name="tiny", shell=RoomShell(size=(2.0, 1.6, 1.5)),
        patches=[VentPatch(id="supply-1", kind="supply", centre=(0.5, 0.8), size=(0.3, 0.3)),
                 VentPatch(id="exhaust-1", kind="exhaust", centre=(1.75, 0.25), size=(0.3, 0.3))],
        objects=[SceneObject(id="chair-001", category="chair", template_id="chair-four-leg",
                             pose=Pose(position=(0.9, 0.6, 0.0)), size=(0.45, 0.45, 0.85), fitness=0.8)],
        monitors=[MonitorPoint(id="m1", position=(0.5, 0.4, 1.1))]).with_default_configurations()


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory) -> Path:
    """A run folder as `roomflow run` leaves it: scene.json, store/, manifest.json with the 'chairs' CFD done
    by the workflow's own step builder (the steps `roomflow run` and `roomflow whatif` run)."""
    from roomflow.core.runs.plan import cfd_steps

    tmp_path = tmp_path_factory.mktemp("run")
    scene_path = dump_model(tiny_scene(), tmp_path / "fit-scene.json")
    store = FolderStore(tmp_path / "store")
    scene_ref = store.put_file(scene_path)
    run_pipeline(PipelineSpec(steps=cfd_steps("@scene", ["chairs"], MESH, SOLVE)), store, given={"scene": scene_ref},
                 manifest_path=tmp_path / "manifest.json")
    store.materialize(scene_ref, tmp_path / "scene.json")
    return tmp_path


def test_editor_steps_are_the_runs(run_dir: Path) -> None:
    source = resolve_source(run_dir)
    assert source.cfd.mesh == MESH and source.cfd.solve == SOLVE
    assert source.store_url == str(run_dir / "store")
    manifest = json.loads((run_dir / "manifest.json").read_text())
    ran = {record["step"]: (record["stage"], record["job"]["params"]) for record in manifest["steps"]}
    mine = {step.id: (step.stage, step.params) for step in configuration_steps("chairs", source.cfd)}
    assert mine == ran


def test_simulate_in_the_page(run_dir: Path, chromium, open_editor) -> None:
    from roomflow.editor.server import EditorServer

    server = EditorServer(resolve_source(run_dir)).start_in_thread()
    try:
        page = open_editor(chromium, server.url)
        row = page.locator('#results tr[data-configuration="chairs"]')
        row.wait_for(timeout=20_000)  # solved by the run: shown on opening, from the cache
        assert page.locator("#results tbody tr").count() == 1

        def empty_jobs():
            return [job for job in server.simulator.jobs() if job.configuration == "empty"]

        servers_wait(lambda: empty_jobs() and all(job.state in ("done", "failed") for job in empty_jobs()), 30)
        # empty was never solved: its opening job answered "not cached" and meshed nothing
        assert [(job.state, NOT_CACHED in job.error) for job in empty_jobs()] == [("failed", True)]
        page.locator('button[data-simulate="chairs"]').click()  # computed by the run: from the cache
        page.wait_for_function("document.getElementById('status').textContent.includes('chairs simulated')",
                               timeout=20_000)
        assert "from the cache" in page.locator("#status").inner_text()
        cells = row.locator("td").all_inner_texts()
        assert cells[0] == "chairs" and float(cells[1]) > 0 and float(cells[4]) > 1  # t50 s, ACH

        page.locator('button[data-simulate="empty"]').click()  # not computed yet: mesh -> solve -> metrics
        page.wait_for_function("document.querySelector('button[data-simulate=\"empty\"]').textContent.includes('%')",
                               timeout=20_000)  # progress while it runs
        page.locator('#results tr[data-configuration="empty"]').wait_for(timeout=240_000)
        assert page.locator("#results tbody tr").count() == 2
        assert "from the cache" not in page.locator("#status").inner_text()
        drawn = page.evaluate("""() => { const c = document.getElementById('decay');
            const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data; const seen = new Set();
            for (let i = 0; i < d.length; i += 4) seen.add(`${d[i]},${d[i + 1]},${d[i + 2]}`); return [...seen]; }""")
        # both decay curves, in the first two palette colours (legend swatches: the curves of a one-chair room
        # nearly coincide, and the later one covers the first)
        assert {"47,111,219", "229,72,77"} <= set(drawn)
        assert page.errors == []
    finally:
        server.stop()
