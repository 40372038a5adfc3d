"""The editor's ASGI app (Starlette): the JSON API, the binary cloud, the packaged page, and its guards.

Guards (outermost first, :class:`Guard`): a ``Host`` header other than 127.0.0.1 / localhost / [::1]
at the served port (or the explicit ``--host``) is refused with 403 (DNS rebinding); every ``/api``
request needs ``Authorization: Bearer <token>`` (401 otherwise, compared in constant time); a body
over ``body_limit`` bytes is refused with 413 before the app reads it. No CORS headers are ever sent.
Static files come only from the packaged ``static/`` folder, by exact name from a list made at
start (anything else, traversal encoded or not, is 404).
"""

from __future__ import annotations

import hmac
import json
import mimetypes
import time
from pathlib import Path

from pydantic import ValidationError
from starlette.applications import Starlette
from starlette.requests import Request
from starlette.responses import JSONResponse, Response
from starlette.routing import Route

from roomflow.core.errors import RoomflowError
from roomflow.core.occupancy import apply_occupancy
from roomflow.editor import api
from roomflow.editor.cloud_lod import DEFAULT_MAX_POINTS, CloudLevels
from roomflow.editor.document import SceneDocument, StaleRevision, utc_now
from roomflow.editor.meshes import all_assets_json, asset_mesh
from roomflow.editor.openapi import openapi_document
from roomflow.editor.simulate import Simulator

STATIC_DIR = Path(__file__).resolve().parent / "static"
DEFAULT_BODY_LIMIT = 16 * 1024 * 1024
SECURITY_HEADERS = [
    (b"content-security-policy", b"default-src 'self'; img-src 'self' data: blob:; style-src 'self' 'unsafe-inline'; "
                                 b"connect-src 'self'; frame-ancestors 'none'; base-uri 'none'; form-action 'none'"),
    (b"x-content-type-options", b"nosniff"),
    (b"referrer-policy", b"no-referrer"),
    (b"cache-control", b"no-store"),
]


def _problem(status: int, detail: str) -> JSONResponse:
    return JSONResponse(api.Problem(detail=detail).model_dump(), status_code=status)


class Guard:
    """ASGI middleware: Host allow-list, token on /api, body size limit, security headers."""

    def __init__(self, app, token: str, body_limit: int = DEFAULT_BODY_LIMIT) -> None:
        self.app, self.token, self.body_limit = app, token, body_limit
        self.allowed_hosts: set[str] = set()

    def allow_port(self, port: int, host: str | None = None) -> None:
        """Accept the loopback names (and an explicit non-wildcard --host) at ``port``."""
        names = {"127.0.0.1", "localhost", "[::1]"}
        if host and host not in ("0.0.0.0", "::", ""):
            names.add(f"[{host}]" if ":" in host else host)
        self.allowed_hosts = {f"{name}:{port}" for name in names}

    async def __call__(self, scope, receive, send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        headers = {key.lower(): value for key, value in scope["headers"]}
        host = headers.get(b"host", b"").decode("latin-1").lower()
        if host not in self.allowed_hosts:
            await _problem(403, f"Host {host!r} is not served here (only 127.0.0.1/localhost at this port)")(
                scope, receive, send)
            return
        if scope["path"].startswith("/api/"):
            given = headers.get(b"authorization", b"").decode("latin-1")
            expected = f"Bearer {self.token}"
            if not hmac.compare_digest(given.encode(), expected.encode()):
                await _problem(401, "missing or wrong token: open the URL `roomflow edit` printed")(
                    scope, receive, send)
                return
        length = headers.get(b"content-length")
        if length is not None and length.isdigit() and int(length) > self.body_limit:
            await _problem(413, f"body of {int(length)} bytes is over the {self.body_limit}-byte limit")(
                scope, receive, send)
            return
        if scope["method"] in ("POST", "PUT", "PATCH"):
            body, more = bytearray(), True
            while more:
                message = await receive()
                if message["type"] == "http.disconnect":
                    return
                body += message.get("body", b"")
                more = message.get("more_body", False)
                if len(body) > self.body_limit:
                    await _problem(413, f"body is over the {self.body_limit}-byte limit")(scope, receive, send)
                    return
            replayed = False

            async def receive_body():
                nonlocal replayed
                if not replayed:
                    replayed = True
                    return {"type": "http.request", "body": bytes(body), "more_body": False}
                return await receive()

            receive = receive_body

        async def send_with_headers(message) -> None:
            if message["type"] == "http.response.start":
                names = {key.lower() for key, _ in message.get("headers", [])}
                message = {**message, "headers": [*message.get("headers", []),
                                                   *(h for h in SECURITY_HEADERS if h[0] not in names)]}
            await send(message)

        await self.app(scope, receive, send_with_headers)


def field_path(location: tuple) -> str:
    """A pydantic error location as a path: ('objects', 2, 'size') -> 'objects[2].size'."""
    text = ""
    for part in location:
        text += f"[{part}]" if isinstance(part, int) else ("." if text else "") + str(part)
    return text or "(document)"


def _invalid(error: ValidationError, prefix: str = "scene") -> JSONResponse:
    problems = []
    for item in error.errors():
        location = tuple(item["loc"])
        if location[:1] == (prefix,):
            location = location[1:]
        problems.append(api.FieldProblem(path=field_path(location), message=item["msg"]))
    first = problems[0] if problems else api.FieldProblem(path="(document)", message="invalid")
    body = api.Invalid(detail=f"{first.path}: {first.message}", errors=problems)
    return JSONResponse(body.model_dump(), status_code=422)


async def _json_body(request: Request):
    try:
        return json.loads(await request.body())
    except (json.JSONDecodeError, UnicodeDecodeError) as error:
        raise _BadRequest(f"the body is not JSON: {error}") from None


class _BadRequest(Exception):
    pass


class EditorApp:
    """State of one editor server: the document, the cloud levels, the simulator and the static files."""

    def __init__(self, document: SceneDocument, cloud: CloudLevels, simulator: Simulator, token: str,
                 static_dir: Path = STATIC_DIR, body_limit: int = DEFAULT_BODY_LIMIT) -> None:
        self.document, self.cloud, self.simulator = document, cloud, simulator
        self.static_files = {p.relative_to(static_dir).as_posix(): p for p in static_dir.rglob("*") if p.is_file()} \
            if static_dir.is_dir() else {}
        routes = [
            Route("/api/scene", self.get_scene, methods=["GET"]),
            Route("/api/scene", self.put_scene, methods=["PUT"]),
            Route("/api/history", self.get_history, methods=["GET"]),
            Route("/api/history/{revision:int}", self.get_revision, methods=["GET"]),
            Route("/api/cloud", self.get_cloud, methods=["GET"]),
            Route("/api/assets", self.get_assets, methods=["GET"]),
            Route("/api/assets/{template_id}", self.get_asset, methods=["GET"]),
            Route("/api/occupancy", self.post_occupancy, methods=["POST"]),
            Route("/api/simulate", self.post_simulate, methods=["POST"]),
            Route("/api/jobs/{job_id}", self.get_job, methods=["GET"]),
            Route("/api/openapi.json", self.get_openapi, methods=["GET"]),
            Route("/api/{rest:path}", self.api_not_found),
            Route("/", self.get_static, methods=["GET"]),
            Route("/{name:path}", self.get_static, methods=["GET"]),
        ]
        self.starlette = Starlette(routes=routes, exception_handlers={
            _BadRequest: lambda request, error: _problem(400, str(error)),
            RoomflowError: lambda request, error: _problem(400, error.message),
        })
        self.guard = Guard(self.starlette, token, body_limit)

    async def __call__(self, scope, receive, send) -> None:
        await self.guard(scope, receive, send)

    # -- scene ---------------------------------------------------------------------------
    async def get_scene(self, request: Request) -> Response:
        revision, scene = self.document.current()
        return Response(api.SceneRevision(revision=revision, scene=scene).model_dump_json(),
                        media_type="application/json")

    async def put_scene(self, request: Request) -> Response:
        started = time.perf_counter()
        data = await _json_body(request)
        try:
            body = api.SceneRevision.model_validate(data)
        except ValidationError as error:
            return _invalid(error)
        try:
            revision = self.document.save(body.scene, body.revision)
        except StaleRevision as stale:
            return JSONResponse(api.Stale(detail=f"another tab saved: the scene is at revision {stale.current}, "
                                                 f"this edit started from {body.revision}",
                                          current_revision=stale.current).model_dump(), status_code=409)
        elapsed_ms = 1000 * (time.perf_counter() - started)
        return JSONResponse(api.Saved(revision=revision, saved_at=utc_now()).model_dump(),
                            headers={"server-timing": f"save;dur={elapsed_ms:.1f}"})

    async def get_history(self, request: Request) -> Response:
        return JSONResponse(api.History(revisions=self.document.history()).model_dump())

    async def get_revision(self, request: Request) -> Response:
        revision = request.path_params["revision"]
        try:
            scene = self.document.at(revision)
        except KeyError:
            return _problem(404, f"no revision {revision} is kept")
        return Response(api.SceneRevision(revision=revision, scene=scene).model_dump_json(),
                        media_type="application/json")

    # -- cloud and assets ----------------------------------------------------------------
    async def get_cloud(self, request: Request) -> Response:
        text = request.query_params.get("max_points", str(DEFAULT_MAX_POINTS))
        if not text.isdigit() or int(text) < 1:
            return _problem(400, f"max_points={text!r} is not a positive integer")
        from starlette.concurrency import run_in_threadpool

        body, count, stride = await run_in_threadpool(self.cloud.level, int(text))
        return Response(body, media_type="application/octet-stream",
                        headers={"x-point-count": str(count), "x-total-points": str(self.cloud.total),
                                 "x-cloud-stride": str(stride), "x-bytes-per-point": "15"})

    async def get_assets(self, request: Request) -> Response:
        return Response(all_assets_json(), media_type="application/json")

    async def get_asset(self, request: Request) -> Response:
        template_id = request.path_params["template_id"]
        try:
            return Response(asset_mesh(template_id).model_dump_json(), media_type="application/json")
        except RoomflowError as error:
            return _problem(404, error.message)

    # -- what-if ---------------------------------------------------------------------------
    async def post_occupancy(self, request: Request) -> Response:
        data = await _json_body(request)
        try:
            body = api.OccupancyRequest.model_validate(data)
        except ValidationError as error:
            return _invalid(error, prefix="")
        scene = body.scene or self.document.current()[1]
        updated = apply_occupancy(scene, body.configuration, body.share, body.seed)
        chairs = [o for o in updated.objects_in(body.configuration) if o.category == "chair"]
        seated = [o.id for o in updated.occupants_in(body.configuration) if o.posture == "seated"]
        return Response(api.OccupancyResult(scene=updated, seated=seated, chairs=len(chairs)).model_dump_json(),
                        media_type="application/json")

    async def post_simulate(self, request: Request) -> Response:
        data = await _json_body(request)
        try:
            body = api.SimulateRequest.model_validate(data)
        except ValidationError as error:
            return _invalid(error, prefix="")
        revision, saved = self.document.current()
        scene = body.scene or saved
        scene.configuration(body.configuration)  # a clear 400 for an unknown name
        # the saved bytes when unchanged, so the stage cache sees exactly what `roomflow run` hashed
        scene_bytes = self.document.current_bytes() if scene == saved else (
            scene.model_dump_json(indent=1) + "\n").encode()
        job = self.simulator.submit(scene_bytes, body.configuration, cached_only=body.cached_only)
        from starlette.concurrency import run_in_threadpool

        job = await run_in_threadpool(self.simulator.wait, job.id, 0.5) or job
        return Response(job.model_dump_json(), status_code=202, media_type="application/json")

    async def get_job(self, request: Request) -> Response:
        job = self.simulator.get(request.path_params["job_id"])
        if job is None:
            return _problem(404, f"no job {request.path_params['job_id']!r}")
        return Response(job.model_dump_json(), media_type="application/json")

    async def get_openapi(self, request: Request) -> Response:
        return JSONResponse(openapi_document())

    async def api_not_found(self, request: Request) -> Response:
        return _problem(404, f"no API endpoint {request.method} {request.url.path}")

    # -- the page --------------------------------------------------------------------------
    async def get_static(self, request: Request) -> Response:
        name = request.path_params.get("name") or "index.html"
        path = self.static_files.get(name)
        if path is None:
            if not self.static_files:
                return _problem(404, "the editor page is not built: run `make web`")
            return _problem(404, "not found")
        media_type = mimetypes.guess_type(path.name)[0] or "application/octet-stream"
        if path.suffix == ".js":
            media_type = "text/javascript"
        return Response(path.read_bytes(), media_type=media_type)
