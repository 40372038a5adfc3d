"""The OpenAPI 3.1 document of the editor API, generated from the pydantic models of roomflow.editor.api."""

from __future__ import annotations

import functools

from pydantic.json_schema import models_json_schema

from roomflow.editor import api

_MODELS = [api.SceneRevision, api.Saved, api.Stale, api.Invalid, api.Problem, api.History, api.Assets,
           api.AssetMesh, api.OccupancyRequest, api.OccupancyResult, api.SimulateRequest, api.Job]


def _ref(model: type) -> dict:
    return {"$ref": f"#/components/schemas/{model.__name__}"}


def _json(model: type, description: str) -> dict:
    return {"description": description, "content": {"application/json": {"schema": _ref(model)}}}


def _errors(*codes: int) -> dict:
    text = {401: "no or wrong token", 404: "not found", 409: "stale revision", 413: "body over the limit",
            422: "the Scene model rejected the body (field paths)", 400: "not JSON"}
    models = {409: api.Stale, 422: api.Invalid}
    return {str(code): _json(models.get(code, api.Problem), text[code]) for code in codes}


@functools.lru_cache(maxsize=1)
def openapi_document() -> dict:
    _, schema = models_json_schema([(model, "validation") for model in _MODELS],
                                   ref_template="#/components/schemas/{model}")
    security = [{"token": []}]
    paths = {
        "/api/scene": {
            "get": {"summary": "the current scene and its revision", "security": security,
                    "responses": {"200": _json(api.SceneRevision, "scene at the current revision"), **_errors(401)}},
            "put": {"summary": "save a scene edited from `revision`; every revision is kept", "security": security,
                    "requestBody": {"required": True, "content": {"application/json": {"schema": _ref(api.SceneRevision)}}},
                    "responses": {"200": _json(api.Saved, "the new revision"), **_errors(400, 401, 409, 413, 422)}},
        },
        "/api/history": {"get": {"summary": "every kept revision", "security": security,
                                 "responses": {"200": _json(api.History, "revisions, oldest first"), **_errors(401)}}},
        "/api/history/{revision}": {"get": {
            "summary": "the scene of a kept revision (undo across sessions)", "security": security,
            "parameters": [{"name": "revision", "in": "path", "required": True, "schema": {"type": "integer"}}],
            "responses": {"200": _json(api.SceneRevision, "that revision"), **_errors(401, 404)}}},
        "/api/cloud": {"get": {
            "summary": "the decimated cloud: N*3 float32 positions then N*3 uint8 colours (15 bytes/point)",
            "security": security,
            "parameters": [{"name": "max_points", "in": "query", "required": False,
                            "schema": {"type": "integer", "minimum": 1, "default": 2_000_000}}],
            "responses": {"200": {"description": "binary cloud; X-Point-Count, X-Total-Points, X-Cloud-Stride",
                                  "content": {"application/octet-stream": {"schema": {"type": "string",
                                                                                      "format": "binary"}}}},
                          **_errors(401)}}},
        "/api/assets": {"get": {"summary": "every template as a mesh", "security": security,
                                "responses": {"200": _json(api.Assets, "templates"), **_errors(401)}}},
        "/api/assets/{template_id}": {"get": {
            "summary": "one template as a mesh", "security": security,
            "parameters": [{"name": "template_id", "in": "path", "required": True, "schema": {"type": "string"}}],
            "responses": {"200": _json(api.AssetMesh, "the template"), **_errors(401, 404)}}},
        "/api/occupancy": {"post": {
            "summary": "seat mannequins on a share of a configuration's chairs (deterministic per seed)",
            "security": security,
            "requestBody": {"required": True, "content": {"application/json": {"schema": _ref(api.OccupancyRequest)}}},
            "responses": {"200": _json(api.OccupancyResult, "the scene with the configuration's seated people"),
                          **_errors(400, 401, 413, 422)}}},
        "/api/simulate": {"post": {
            "summary": "mesh -> solve -> metrics of a configuration as a job (cached steps return at once)",
            "security": security,
            "requestBody": {"required": True, "content": {"application/json": {"schema": _ref(api.SimulateRequest)}}},
            "responses": {"202": _json(api.Job, "the job (done already when every step was cached)"),
                          **_errors(400, 401, 413, 422)}}},
        "/api/jobs/{job_id}": {"get": {
            "summary": "a job's progress, then its results row and decay curve", "security": security,
            "parameters": [{"name": "job_id", "in": "path", "required": True, "schema": {"type": "string"}}],
            "responses": {"200": _json(api.Job, "the job"), **_errors(401, 404)}}},
    }
    return {"openapi": "3.1.0",
            "info": {"title": "roomflow editor API", "version": "1",
                     "description": "Served by `roomflow edit` on loopback; see docs/editor.md."},
            "paths": paths,
            "components": {"schemas": schema.get("$defs", {}),
                           "securitySchemes": {"token": {"type": "http", "scheme": "bearer",
                                                         "description": "the token of the URL fragment #token=..."}}}}
