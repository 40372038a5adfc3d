"""Meshing dictionaries (plain mappings for roomflow.core.foam.write_foam_file): snappyHexMesh,
surfaceFeatureExtract, topoSet and createPatch for ceiling vents. Room frame, metres."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from pydantic import BaseModel, Field


class RefinementBox(BaseModel):
    """An axis-aligned box refined to ``level`` (snappy 'inside' mode), metres."""

    lower: tuple[float, float, float]
    upper: tuple[float, float, float]
    level: int = Field(ge=0)


def snappy_dict(surfaces: Sequence[str], location: Sequence[float], surface_level: tuple[int, int],
                distance_m: float, distance_level: int, boxes: Sequence[RefinementBox],
                feature_level: int, max_global_cells: int = 20_000_000, snap: bool = True) -> dict[str, Any]:
    """snappyHexMeshDict: castellate + snap (``snap=False``: stair-step hex cells only), no layers, every
    surface a wall patch named after its
    STL (``<name>.stl``), refinement ``surface_level`` on the surfaces, ``distance_level`` within
    ``distance_m`` of them (skipped when distance_m <= 0) and refinement boxes."""
    geometry: dict[str, Any] = {f"{name}.stl": {"type": "triSurfaceMesh", "name": name} for name in surfaces}
    regions: dict[str, Any] = {}
    for index, box in enumerate(boxes):
        geometry[f"box{index}"] = {"type": "searchableBox", "min": tuple(box.lower), "max": tuple(box.upper)}
        regions[f"box{index}"] = {"mode": "inside", "levels": [(1e15, box.level)]}
    if distance_m > 0:
        for name in surfaces:
            regions[name] = {"mode": "distance", "levels": [(float(distance_m), int(distance_level))]}
    return {
        "castellatedMesh": "true", "snap": "true" if snap else "false", "addLayers": "false",
        "geometry": geometry,
        "castellatedMeshControls": {
            "maxLocalCells": max_global_cells, "maxGlobalCells": max_global_cells, "minRefinementCells": 0,
            "maxLoadUnbalance": 0.1, "nCellsBetweenLevels": 2, "resolveFeatureAngle": 30,
            "allowFreeStandingZoneFaces": "true", "locationInMesh": tuple(float(c) for c in location),
            "features": [{"file": f'"{name}.eMesh"', "level": int(feature_level)} for name in surfaces],
            "refinementSurfaces": {name: {"level": tuple(surface_level), "patchInfo": {"type": "wall"}}
                                   for name in surfaces},
            "refinementRegions": regions,
        },
        "snapControls": {"nSmoothPatch": 3, "tolerance": 2.0, "nSolveIter": 50, "nRelaxIter": 5,
                         "nFeatureSnapIter": 10, "implicitFeatureSnap": "false", "explicitFeatureSnap": "true",
                         "multiRegionFeatureSnap": "false"},
        "addLayersControls": {"relativeSizes": "true", "layers": {}, "expansionRatio": 1.2,
                              "finalLayerThickness": 0.5, "minThickness": 0.1, "nGrow": 0, "featureAngle": 60,
                              "nRelaxIter": 3, "nSmoothSurfaceNormals": 1, "nSmoothNormals": 3,
                              "nSmoothThickness": 10, "maxFaceThicknessRatio": 0.5,
                              "maxThicknessToMedialRatio": 0.3, "minMedialAxisAngle": 90,
                              "nBufferCellsNoExtrude": 0, "nLayerIter": 50},
        # snappy's defaults allow boundary skewness up to 20, which checkMesh then fails (> 4):
        # hold snapping to checkMesh's own limits so an accepted mesh also passes checkMesh
        "meshQualityControls": {"#includeEtc": '"caseDicts/mesh/generation/meshQualityDict.cfg"',
                                "maxNonOrtho": 65, "maxBoundarySkewness": 3.5, "maxInternalSkewness": 3.5,
                                "minTetQuality": 1e-9, "relaxed": {"maxNonOrtho": 70}},
        "writeFlags": [],
        "mergeTolerance": 1e-6,
    }


def surface_feature_dict(surfaces: Sequence[str], included_angle: float = 150.0) -> dict[str, Any]:
    """surfaceFeatureExtractDict: feature edges of every ``<name>.stl``."""
    return {f"{name}.stl": {"extractionMethod": "extractFromSurface", "includedAngle": included_angle,
                            "subsetFeatures": {"nonManifoldEdges": "no", "openEdges": "yes"},
                            "writeObj": "no"} for name in surfaces}


def vent_topo_set_dict(vents: Sequence[tuple[str, tuple[float, float], tuple[float, float]]],
                       ceiling_z: float, ceiling_patch: str = "ceiling") -> dict[str, Any]:
    """topoSetDict: one faceSet per vent (name, centre (x, y), size (w, d)): the ceiling-patch faces
    whose centres lie inside the rectangle."""
    tolerance = 1e-4 * max(1.0, ceiling_z)
    actions = []
    for name, (cx, cy), (width, depth) in vents:
        lower = f"({cx - width / 2!r} {cy - depth / 2!r} {ceiling_z - tolerance!r})"
        upper = f"({cx + width / 2!r} {cy + depth / 2!r} {ceiling_z + tolerance!r})"
        actions.append({"name": name, "type": "faceSet", "action": "new", "source": "boxToFace",
                        "box": f"{lower} {upper}"})
        actions.append({"name": name, "type": "faceSet", "action": "subset", "source": "patchToFace",
                        "patch": ceiling_patch})
    return {"actions": actions}


def vent_create_patch_dict(vents: Sequence[tuple[str, str]]) -> dict[str, Any]:
    """createPatchDict: each (name, group) faceSet becomes patch ``name`` in group ``group``
    (inlet / outlet)."""
    return {"pointSync": "false",
            "patches": [{"name": name, "patchInfo": {"type": "patch", "inGroups": [group]},
                         "constructFrom": "set", "set": name} for name, group in vents]}
