"""The ``toycount`` stage: how many points of a cloud lie above a height (room frame, metres)."""

from __future__ import annotations

import json
from pathlib import Path

from pydantic import Field

from roomflow.core.formats.cloud import open_cloud, xyz_of
from roomflow.core.params import StageParams
from roomflow.core.stages import StageContext, stage


class ToyCountParams(StageParams):
    min_height_m: float = Field(default=1.0, description="count points with z above this, metres")


@stage("toycount", version="1", params=ToyCountParams, inputs={"cloud": "a cloud"},
       outputs={"count": "JSON: points above min_height_m"})
def toy_count(ctx: StageContext, params: ToyCountParams) -> dict[str, Path]:
    """Count the points of a cloud above a height."""
    xyz = xyz_of(open_cloud(ctx.inputs["cloud"]))
    above = int((xyz[:, 2] > params.min_height_m).sum())
    path = ctx.output_path("count.json")
    path.write_text(json.dumps({"above": above, "points": int(len(xyz))}))
    ctx.figures["above"] = above
    return {"count": path}
