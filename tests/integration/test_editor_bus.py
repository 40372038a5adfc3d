"""`roomflow edit --bus`: Simulate's mesh -> solve -> metrics run on real workers over NATS with an S3 store."""

from __future__ import annotations

from pathlib import Path

import pytest

import servers
from roomflow.core.contracts.loading import dump_model
from roomflow.core.contracts.scene import MonitorPoint, Pose, RoomShell, Scene, SceneObject, VentPatch

pytestmark = [pytest.mark.integration, pytest.mark.slow]


def tiny_scene() -> Scene:
    return Scene(
        name="tiny", shell=RoomShell(size=(2.0, 1.6, 1.5)),
        patches=[VentPatch(id="supply-1", kind="supply", centre=(0.5, 0.8), size=(0.3, 0.3)),
                 VentPatch(id="exhaust-1", kind="exhaust", centre=(1.75, 0.25), size=(0.3, 0.3))],
        objects=[SceneObject(id="chair-001", category="chair", template_id="chair-four-leg",
                             pose=Pose(position=(0.9, 0.6, 0.0)), size=(0.45, 0.45, 0.85))],
        monitors=[MonitorPoint(id="m1", position=(0.5, 0.4, 1.1))]).with_default_configurations()


def test_simulate_over_the_bus(tmp_path: Path, nats_server, s3_store_url, monkeypatch) -> None:
    import httpx

    from roomflow.editor.server import EditorServer
    from roomflow.editor.source import CfdSettings, resolve_source

    monkeypatch.setenv("WM_PROJECT_DIR", "/usr/share/openfoam")
    dump_model(tiny_scene(), tmp_path / "scene.json")
    source = resolve_source(tmp_path / "scene.json", store=s3_store_url)
    source.cfd = CfdSettings(mesh={"preset": "coarse", "base_cell_m": 0.2},
                             solve={"iterations": 20, "end_time_constants": 0.5, "steps_per_time_constant": 10})
    workers = [servers.start_worker(stage, nats_server.extra["url"], s3_store_url, tmp_path, ack_wait_s=30,
                                    heartbeat_s=2) for stage in ("mesh", "solve", "metrics")]
    server = EditorServer(source, bus_url=nats_server.extra["url"]).start_in_thread()
    try:
        with httpx.Client(base_url=f"http://127.0.0.1:{server.port}", timeout=30,
                          headers={"Authorization": f"Bearer {server.token}"}) as client:
            job = client.post("/api/simulate", json={"configuration": "chairs"}).json()
            servers.wait_until(lambda: client.get(f"/api/jobs/{job['id']}").json()["state"] in ("done", "failed"),
                               600, "the simulate job", interval_s=0.5)  # ~55 s alone; generous under load
            done = client.get(f"/api/jobs/{job['id']}").json()
            assert done["state"] == "done", done["error"]
            assert not done["cached"] and done["row"]["cells"] > 500 and done["row"]["air_changes_per_hour"] > 1
            assert done["curve"]["c_star"][0] == pytest.approx(1.0) and done["curve"]["c_star"][-1] < 1.0
            again = client.post("/api/simulate", json={"configuration": "chairs"}).json()
            assert again["state"] == "done" and again["cached"]  # the workers' cache, through the shared store
    finally:
        server.stop()
        for worker in workers:
            worker.stop()
    assert any("mesh" in worker.log() and "ok" in worker.log().lower() for worker in workers)
    assert not (tmp_path / ".roomflow-store").exists()  # every artifact went to S3
