"""The editor API against its guards and contracts (Starlette TestClient; raw sockets for traversal)."""

from __future__ import annotations

import http.client
import json
import warnings
from pathlib import Path

import numpy as np
import pytest

from roomflow.core.contracts.scene import Scene
from roomflow.core.formats.cloud import open_cloud
from roomflow.core.occupancy import apply_occupancy
from roomflow.editor.app import EditorApp
from roomflow.editor.cloud_lod import CloudLevels
from roomflow.editor.document import SceneDocument
from roomflow.editor.simulate import Simulator
from roomflow.editor.source import CfdSettings

with warnings.catch_warnings():  # Starlette 1.x suggests httpx2 for its TestClient; httpx still works
    warnings.simplefilter("ignore")
    from starlette.testclient import TestClient

PORT = 8123
TOKEN = "test-token-123"


@pytest.fixture
def client(scene_dir: Path) -> TestClient:
    from roomflow.core.store.folder import FolderStore

    app = EditorApp(SceneDocument(scene_dir / "scene.json"), CloudLevels(scene_dir / "cloud.npy"),
                    Simulator(FolderStore(scene_dir / "store"), CfdSettings(), scene_dir / "work"), TOKEN,
                    body_limit=256 * 1024)
    app.guard.allow_port(PORT)
    return TestClient(app, base_url=f"http://127.0.0.1:{PORT}", headers={"Authorization": f"Bearer {TOKEN}"})


def test_every_api_path_needs_the_token(client: TestClient) -> None:
    for method, path in [("GET", "/api/scene"), ("PUT", "/api/scene"), ("GET", "/api/cloud"), ("GET", "/api/assets"),
                         ("POST", "/api/occupancy"), ("POST", "/api/simulate"), ("GET", "/api/jobs/x"),
                         ("GET", "/api/openapi.json"), ("GET", "/api/history"), ("GET", "/api/nothing")]:
        assert client.request(method, path, headers={"Authorization": ""}).status_code == 401, path
        assert client.request(method, path, headers={"Authorization": "Bearer wrong"}).status_code == 401, path
    assert client.get("/api/scene").status_code == 200
    assert client.get("/", headers={"Authorization": ""}).status_code == 200  # the page itself needs no token


def test_other_hosts_are_refused(client: TestClient) -> None:
    for host in ("evil.example:8123", "127.0.0.1:9999", "localhost", "127.0.0.1.nip.io:8123"):
        response = client.get("/api/scene", headers={"Host": host})
        assert response.status_code == 403, host
    assert client.get("/api/scene", headers={"Host": f"localhost:{PORT}"}).status_code == 200


def test_no_cors_headers(client: TestClient) -> None:
    response = client.get("/api/scene", headers={"Origin": "http://evil.example"})
    assert response.status_code == 200
    assert not [name for name in response.headers if name.lower().startswith("access-control-")]
    preflight = client.options("/api/scene", headers={"Origin": "http://evil.example",
                                                      "Access-Control-Request-Method": "PUT"})
    assert preflight.status_code >= 400
    assert not [name for name in preflight.headers if name.lower().startswith("access-control-")]


def test_bodies_over_the_limit_are_413(client: TestClient) -> None:
    big = b'{"revision": 1, "scene": "' + b"x" * (300 * 1024) + b'"}'
    assert client.put("/api/scene", content=big, headers={"Content-Type": "application/json"}).status_code == 413

    def chunks():  # no Content-Length: counted as it arrives
        for _ in range(40):
            yield b"x" * 10_000

    assert client.post("/api/occupancy", content=chunks()).status_code == 413


def test_invalid_scene_is_422_with_the_field_path(client: TestClient) -> None:
    body = client.get("/api/scene").json()
    body["scene"]["objects"][2]["size"] = [0.0, 0.5, 0.5]
    response = client.put("/api/scene", json=body)
    assert response.status_code == 422
    assert response.json()["errors"][0]["path"] == "objects[2].size"
    assert "objects[2].size" in response.json()["detail"]
    body["scene"]["objects"][2]["size"] = [0.5, 0.5, 0.5]
    body["scene"]["objects"][0]["pose"]["position"] = [1.0, "north", 0.0]
    assert client.put("/api/scene", json=body).json()["errors"][0]["path"].startswith("objects[0].pose.position[1]")
    assert client.put("/api/scene", content=b"{not json", headers={"Content-Type": "application/json"}).status_code == 400


def test_stale_revision_is_409_and_every_revision_is_kept(client: TestClient, scene_dir: Path) -> None:
    original = client.get("/api/scene").json()
    assert original["revision"] == 1
    edited = json.loads(json.dumps(original))
    edited["scene"]["objects"][0]["pose"]["position"][0] += 0.25
    first = client.put("/api/scene", json=edited)
    assert first.status_code == 200 and first.json()["revision"] == 2
    assert "save;dur=" in first.headers["server-timing"]
    second_tab = json.loads(json.dumps(original))
    second_tab["scene"]["name"] = "second tab"
    stale = client.put("/api/scene", json=second_tab)
    assert stale.status_code == 409
    assert stale.json()["current_revision"] == 2
    second_tab["revision"] = 2  # "overwrite" = save again from the current revision
    assert client.put("/api/scene", json=second_tab).json()["revision"] == 3

    on_disk = Scene.model_validate_json((scene_dir / "scene.json").read_bytes())
    assert on_disk.name == "second tab"
    history = sorted(p.name for p in (scene_dir / "scene.history").iterdir())
    assert history == ["r000001.json", "r000002.json", "r000003.json"]
    assert Scene.model_validate_json((scene_dir / "scene.history" / "r000001.json").read_bytes()) == \
        Scene.model_validate(original["scene"])
    assert [entry["revision"] for entry in client.get("/api/history").json()["revisions"]] == [1, 2, 3]
    assert client.get("/api/history/1").json()["scene"] == original["scene"]
    assert client.get("/api/history/9").status_code == 404
    assert not list(scene_dir.glob(".scene.json.*"))  # no temporary file left behind
    # a reopened document continues the revisions
    assert SceneDocument(scene_dir / "scene.json").revision == 3


def test_cloud_is_15_bytes_per_point_at_the_chosen_level(client: TestClient, scene_dir: Path) -> None:
    cloud = open_cloud(scene_dir / "cloud.npy")
    response = client.get("/api/cloud", params={"max_points": 25_000})
    count = int(response.headers["x-point-count"])
    assert int(response.headers["x-total-points"]) == len(cloud)
    assert count <= 25_000 and count == len(cloud[::int(response.headers["x-cloud-stride"])])
    assert len(response.content) == 15 * count
    positions = np.frombuffer(response.content, dtype="<f4", count=3 * count).reshape(-1, 3)
    colours = np.frombuffer(response.content, dtype=np.uint8, offset=12 * count).reshape(-1, 3)
    stride = int(response.headers["x-cloud-stride"])
    np.testing.assert_array_equal(positions[:, 1], cloud["y"][::stride])
    np.testing.assert_array_equal(colours[:, 2], cloud["b"][::stride])
    assert int(client.get("/api/cloud").headers["x-point-count"]) == len(cloud)  # under the 2 M default: all
    assert client.get("/api/cloud", params={"max_points": "-3"}).status_code == 400


def test_assets_are_the_core_templates(client: TestClient) -> None:
    from roomflow.core import assets

    templates = {t["id"]: t for t in client.get("/api/assets").json()["templates"]}
    assert set(templates) == set(assets.TEMPLATE_IDS)
    chair = templates["chair-four-leg"]
    mesh = assets.template_mesh("chair-four-leg")
    assert len(chair["positions"]) == 3 * len(mesh.vertices) and len(chair["indices"]) == 3 * len(mesh.faces)
    assert client.get("/api/assets/chair-sled").json()["category"] == "chair"
    assert client.get("/api/assets/sofa").status_code == 404


def test_occupancy_is_the_core_placement(client: TestClient) -> None:
    scene = Scene.model_validate(client.get("/api/scene").json()["scene"])
    response = client.post("/api/occupancy", json={"configuration": "furnished", "share": 0.5, "seed": 7})
    assert response.status_code == 200
    body = response.json()
    assert body["chairs"] == 8 and len(body["seated"]) == 4
    expected = apply_occupancy(scene, "furnished", 0.5, 7)
    assert Scene.model_validate(body["scene"]) == expected
    other = client.post("/api/occupancy", json={"configuration": "furnished", "share": 0.5, "seed": 8}).json()
    assert set(other["seated"]) != set(body["seated"])
    unknown = client.post("/api/occupancy", json={"configuration": "nope", "share": 0.5, "seed": 1})
    assert unknown.status_code == 400 and "nope" in unknown.json()["detail"]
    assert client.post("/api/occupancy", json={"configuration": "furnished", "share": 1.5}).status_code == 422


def test_openapi_is_generated_from_the_models(client: TestClient) -> None:
    document = client.get("/api/openapi.json").json()
    assert document["openapi"].startswith("3.")
    assert {"/api/scene", "/api/cloud", "/api/occupancy", "/api/simulate", "/api/jobs/{job_id}"} <= set(document["paths"])
    schemas = document["components"]["schemas"]
    assert {"SceneRevision", "Scene", "SceneObject", "Job", "OccupancyRequest"} <= set(schemas)
    assert "409" in document["paths"]["/api/scene"]["put"]["responses"]


def _raw_get(port: int, path: str) -> int:
    connection = http.client.HTTPConnection("127.0.0.1", port, timeout=10)
    connection.putrequest("GET", path, skip_host=True, skip_accept_encoding=True)
    connection.putheader("Host", f"127.0.0.1:{port}")
    connection.endheaders()
    status = connection.getresponse().status
    connection.close()
    return status


@pytest.mark.integration
def test_static_files_only_from_the_package(served) -> None:
    port = served.port
    assert _raw_get(port, "/") == 200 and _raw_get(port, "/editor.js") == 200
    for path in ["/../pyproject.toml", "/../app.py", "/..%2fapp.py", "/%2e%2e/app.py", "/%2e%2e%2fapp.py",
                 "/%252e%252e/app.py", "/static/../app.py", "//etc/passwd", "/..\\app.py", "/%2e%2e%5capp.py",
                 "/index.html%00", "/editor.js/../../app.py"]:
        assert _raw_get(port, path) == 404, path


def test_two_editor_processes_on_one_scene_see_each_others_saves(scene_dir: Path) -> None:
    from roomflow.editor.document import StaleRevision

    first, second = SceneDocument(scene_dir / "scene.json"), SceneDocument(scene_dir / "scene.json")
    revision, scene = first.current()
    assert first.save(scene.model_copy(update={"name": "first"}), revision) == 2
    with pytest.raises(StaleRevision) as stale:
        second.save(scene.model_copy(update={"name": "second"}), revision)
    assert stale.value.current == 2
    assert second.current()[1].name == "first"
    assert second.save(scene.model_copy(update={"name": "second"}), 2) == 3
    assert first.current()[0] == 3
