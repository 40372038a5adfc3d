"""Asset templates as meshes the page draws (``GET /api/assets``): the core library, unchanged.

Procedural tables are drawn by the page from their parameters (a slab and four legs, the same
construction as roomflow.core.assets.procedural_table_mesh).
"""

from __future__ import annotations

import functools

import numpy as np

from roomflow.core import assets
from roomflow.editor.api import AssetMesh, Assets


def asset_mesh(template_id: str) -> AssetMesh:
    """One template in its object frame; positions rounded to 0.1 mm (they are drawn, not meshed)."""
    mesh = assets.template_mesh(template_id)
    info = assets.template_info(template_id)
    positions = np.round(np.asarray(mesh.vertices, dtype=float), 4).ravel().tolist()
    return AssetMesh(id=template_id, category=info.category, size=info.size, positions=positions,
                     indices=np.asarray(mesh.faces, dtype=np.int64).ravel().tolist())


@functools.lru_cache(maxsize=1)
def all_assets_json() -> bytes:
    """Every template of the library, serialised once per process."""
    return Assets(templates=[asset_mesh(t) for t in assets.TEMPLATE_IDS]).model_dump_json().encode()
