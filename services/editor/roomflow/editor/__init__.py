"""The browser scene editor (`roomflow edit`): QA of a fitted scene and what-if layouts, then simulate.

Modules: ``document`` (scene.json with revisions and history), ``source`` (what a run folder or a
scene file gives the editor), ``cloud_lod`` (the decimated binary cloud), ``meshes`` (asset templates
as drawable meshes), ``simulate`` (mesh -> solve -> metrics jobs through the core runner), ``api``
(the pydantic models of the JSON API), ``app`` (the Starlette app and its guards), ``openapi``,
``server`` (uvicorn on a loopback socket) and ``cli``. The page lives in services/editor/web and is
bundled into ``static/`` by `make web`.
"""
