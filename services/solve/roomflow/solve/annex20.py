"""The IEA Annex 20 2D room (Nielsen 1990) as an OpenFOAM case, through the solve stage's writer.

Geometry (OpenFOAM frame here: x along the room, y up, z the one-cell thickness, metres):
H = 3.0, L = 3 H, inlet slot at the top of the left wall (height h = 0.056 H), outlet at the
bottom of the right wall (height t = 0.16 H), U_in = 0.455 m/s (Re = U_in h / nu ~ 5100).
Three blocks stacked in y (outlet band, middle, inlet band), graded towards every wall and
towards the slot edges. ``geometry="2d"``: one cell thick, front/back ``empty`` (the usual 2D
reading of the benchmark). ``geometry="3d"``: the benchmark room's width W = H (Nielsen 1990:
W / H = 1, both slots spanning the width) as its half, side wall at z = 0 (graded towards it) and
a symmetry plane at z = W / 2 where the profiles are sampled (the measurements are in that plane).
Fields, schemes and solver settings come from
:mod:`roomflow.core.foam` (the same code as the room cases); simpleFoam runs until the
residual controls are met or the iteration budget ends.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np
from pydantic import BaseModel, Field

from roomflow.core.errors import RoomflowError
from roomflow.core.progress import Progress
from roomflow.core import foam

MeshName = Literal["coarse", "medium", "fine"]
MESH_NAMES: tuple[str, ...] = ("coarse", "medium", "fine")
STATIONS: tuple[float, ...] = (1.0, 2.0)  # x / H of the profiles


class Annex20Params(BaseModel):
    """Case definition; defaults are the benchmark's (Nielsen 1990) and METHOD.md's physics."""

    height_m: float = Field(default=3.0, gt=0, description="room height H, m")
    length_over_h: float = Field(default=3.0, gt=0, description="L / H")
    inlet_over_h: float = Field(default=0.056, gt=0, description="slot height h / H")
    outlet_over_h: float = Field(default=0.16, gt=0, description="outlet height t / H")
    inlet_velocity: float = Field(default=0.455, gt=0, description="U_in, m/s")
    nu: float = Field(default=1.5e-5, gt=0, description="kinematic viscosity, m^2/s")
    inlet_turbulence_intensity: float = Field(default=0.10, gt=0, description="Tu = u'/U_in at the slot")
    inlet_length_scale_over_slot: float = Field(
        default=0.3, gt=0, description="turbulent length scale at the slot / h (epsilon = C_mu^0.75 k^1.5 / l)")
    turbulence_model: foam.TurbulenceModel = "kEpsilon"
    max_iterations: int = Field(default=4000, ge=10, description="SIMPLE iteration budget")
    residual_target: float = Field(default=1e-5, gt=0, description="converged when the initial residuals of p and U are below")
    turbulence_residual_target: float = Field(
        default=5e-5, gt=0, description="... and those of k and epsilon/omega (k plateaus near 1.5e-5 on the fine mesh)")
    thickness_m: float = Field(default=0.1, gt=0, description="one-cell thickness of the 2D case, m")
    geometry: Literal["2d", "3d"] = Field(
        default="2d", description="2d: one cell thick, front/back empty; 3d: half the room's width, side wall "
                                  "and centre symmetry plane")
    width_over_h: float = Field(default=1.0, gt=0, description="room width W / H (3d; Nielsen 1990: 1.0)")
    wall_nut: Literal["nutkWallFunction", "nutUSpaldingWallFunction"] = Field(
        default="nutUSpaldingWallFunction", description="nut wall function on the walls")

    @property
    def depth_m(self) -> float:
        """z extent of the case, m: half the room's width (3d) or the one-cell thickness (2d)."""
        return self.width_over_h * self.height_m / 2 if self.geometry == "3d" else self.thickness_m

    @property
    def slot_m(self) -> float:
        return self.inlet_over_h * self.height_m

    @property
    def inlet_k(self) -> float:
        """k = 1.5 (Tu U_in)^2, m^2/s^2."""
        return 1.5 * (self.inlet_turbulence_intensity * self.inlet_velocity) ** 2

    @property
    def inlet_epsilon(self) -> float:
        """epsilon = C_mu^0.75 k^1.5 / l with l = (l/h) h, m^2/s^3."""
        return foam.C_MU ** 0.75 * self.inlet_k ** 1.5 / (self.inlet_length_scale_over_slot * self.slot_m)

    @property
    def reynolds(self) -> float:
        return self.inlet_velocity * self.slot_m / self.nu


class MeshSpec(BaseModel):
    """Cells and grading of the three-block mesh. Expansion ratios are last cell / first cell
    within each graded part; ``wall_fraction`` of a direction's length holds its graded parts."""

    nx: int = Field(gt=4)
    ny_outlet: int = Field(gt=1, description="cells across the outlet band 0 < y < t")
    ny_middle: int = Field(gt=2)
    ny_inlet: int = Field(gt=1, description="cells across the slot H - h < y < H")
    wall_expansion: float = Field(default=6.0, gt=0, description="cell-size growth away from the end walls (x)")
    band_expansion: float = Field(default=4.0, gt=0, description="growth away from the slot/outlet edges (middle band)")
    floor_expansion: float = Field(default=2.0, gt=0, description="growth up from the floor in the outlet band")
    ceiling_expansion: float = Field(default=4.0, gt=0, description="growth down from the ceiling in the slot band")
    nz: int = Field(default=1, ge=1, description="cells from the side wall to the centre plane (3d; 1 in 2d)")
    side_expansion: float = Field(default=6.0, gt=0, description="growth away from the side wall (3d)")

    @property
    def cells(self) -> int:
        return self.nx * (self.ny_outlet + self.ny_middle + self.ny_inlet) * self.nz


#: a refinement series: each level about 1.5x the cells per direction of the one before
MESHES: dict[str, MeshSpec] = {
    "coarse": MeshSpec(nx=60, ny_outlet=8, ny_middle=30, ny_inlet=12),
    "medium": MeshSpec(nx=90, ny_outlet=12, ny_middle=45, ny_inlet=18),
    "fine": MeshSpec(nx=135, ny_outlet=18, ny_middle=68, ny_inlet=27),
}
#: cells across the half width in the 3d geometry, per mesh of the series (same 1.5x steps)
MESH_NZ: dict[str, int] = {"coarse": 12, "medium": 18, "fine": 27}


def mesh_spec(mesh: str, params: "Annex20Params") -> MeshSpec:
    """The series' mesh ``mesh`` for the case's geometry (2d: one cell thick)."""
    spec = MESHES[mesh]
    return spec.model_copy(update={"nz": MESH_NZ[mesh]}) if params.geometry == "3d" else spec


def _grading_x(spec: MeshSpec) -> str:
    """Symmetric multi-grading: fine at both end walls, coarse mid-room."""
    e = spec.wall_expansion
    return f"((0.3 0.4 {e!r}) (0.4 0.2 1) (0.3 0.4 {1 / e!r}))"


def block_mesh_dict(params: Annex20Params, spec: MeshSpec) -> dict:
    """blockMeshDict entries: 3 blocks stacked in y, patches inlet/outlet/walls/frontAndBack."""
    height, length = params.height_m, params.length_over_h * params.height_m
    levels = [0.0, params.outlet_over_h * height, height - params.slot_m, height]
    three_d = params.geometry == "3d"
    z = (0.0, params.depth_m)

    def vertex(i: int, j: int, k: int) -> int:
        return k * 8 + j * 2 + i

    vertices = [((0.0, length)[i], levels[j], z[k]) for k in range(2) for j in range(4) for i in range(2)]
    blocks, faces = [], {}
    band_cells = (spec.ny_outlet, spec.ny_middle, spec.ny_inlet)
    e = spec.band_expansion
    # y grading (last / first cell): fine at the floor, at both slot edges and at the ceiling
    band_grading = (f"{spec.floor_expansion!r}", f"((0.5 0.5 {e!r}) (0.5 0.5 {1 / e!r}))",
                    f"{1 / spec.ceiling_expansion!r}")
    for band in range(3):
        local = [vertex(0, band, 0), vertex(1, band, 0), vertex(1, band + 1, 0), vertex(0, band + 1, 0),
                 vertex(0, band, 1), vertex(1, band, 1), vertex(1, band + 1, 1), vertex(0, band + 1, 1)]
        blocks.append(f"hex ({' '.join(map(str, local))}) ({spec.nx} {band_cells[band]} {spec.nz}) "
                      f"simpleGrading ({_grading_x(spec)} {band_grading[band]} "
                      f"{spec.side_expansion if three_d else 1!r})")
        faces[band] = {name: tuple(local[i] for i in idx) for name, idx in {
            "xmin": (0, 4, 7, 3), "xmax": (1, 2, 6, 5), "ymin": (0, 1, 5, 4), "ymax": (3, 7, 6, 2),
            "zmin": (0, 3, 2, 1), "zmax": (4, 5, 6, 7)}.items()}
    boundary = [
        {"__name__": "inlet", "type": "patch", "faces": [faces[2]["xmin"]]},
        {"__name__": "outlet", "type": "patch", "faces": [faces[0]["xmax"]]},
        {"__name__": "walls", "type": "wall", "faces": [faces[0]["xmin"], faces[1]["xmin"], faces[1]["xmax"],
                                                       faces[2]["xmax"], faces[0]["ymin"], faces[2]["ymax"]]},
    ]
    if three_d:  # side wall at z = 0, the room's centre plane at z = W / 2
        next(p for p in boundary if p["__name__"] == "walls")["faces"] += [faces[b]["zmin"] for b in range(3)]
        boundary.append({"__name__": "centrePlane", "type": "symmetryPlane", "faces": [faces[b]["zmax"] for b in range(3)]})
    else:
        boundary.append({"__name__": "frontAndBack", "type": "empty",
                         "faces": [faces[b][side] for b in range(3) for side in ("zmin", "zmax")]})
    return {"scale": 1, "vertices": vertices, "blocks": blocks, "edges": [], "boundary": boundary,
            "mergePatchPairs": []}


def sample_lines_function(params: Annex20Params, points: int = 301) -> dict:
    """``sets`` function object: vertical lines at x / H = 1 and 2 (cellPoint interpolation), in
    the middle of the 2D slab or (3d) just inside the centre plane."""
    height = params.height_m
    mid_z = params.depth_m * (1 - 1e-4) if params.geometry == "3d" else params.depth_m / 2
    sets = [{"__name__": f"x{station:g}", "type": "uniform", "axis": "y", "start": (station * height, 0.0, mid_z),
             "end": (station * height, height, mid_z), "nPoints": points} for station in STATIONS]
    return {"type": "sets", "libs": '("libsampling.so")', "writeControl": "writeTime",
            "interpolationScheme": "cellPoint", "setFormat": "raw", "fields": ["U"], "sets": sets}


def write_case(case_dir: Path, params: Annex20Params, spec: MeshSpec) -> None:
    """blockMeshDict + the solve writer's steady case (inlet/outlet/empty patch groups)."""
    foam.write_foam_file(case_dir / "system/blockMeshDict", block_mesh_dict(params, spec))
    groups = foam.PatchGroups(
        inlets=[foam.InletPatch(name="inlet", velocity=(params.inlet_velocity, 0.0, 0.0),
                                k=params.inlet_k, epsilon=params.inlet_epsilon)],
        outlets=["outlet"], **({"symmetry": ["centrePlane"]} if params.geometry == "3d" else {"empty": ["frontAndBack"]}))
    physics = foam.PhysicsParams(turbulence_model=params.turbulence_model, nu=params.nu,
                                 iterations=params.max_iterations, initial_k=params.inlet_k,
                                 initial_epsilon=params.inlet_epsilon)
    foam.write_steady_case(case_dir, groups, physics, functions={"profiles": sample_lines_function(params)})
    if params.wall_nut != "nutkWallFunction":
        fields = foam.boundary_fields(groups, params.turbulence_model, params.inlet_k, params.inlet_epsilon)
        foam_class, internal, boundary = fields["nut"]
        boundary['".*"'] = {"type": params.wall_nut, "value": "uniform 0"}
        foam.write_fields(case_dir / "0", {"nut": (foam_class, internal, boundary)})
    solution = foam.steady_fv_solution(params.turbulence_model, physics.relaxation)
    solution["SIMPLE"]["residualControl"] = {"p": params.residual_target, "U": params.residual_target,
                                             '"(k|epsilon|omega)"': params.turbulence_residual_target}
    foam.write_foam_file(case_dir / "system/fvSolution", solution)


@dataclass
class Annex20Run:
    mesh: str
    cells: int
    iterations: int
    converged: bool
    final_residuals: dict[str, float]
    wall_seconds: dict[str, float]
    profiles: dict[float, tuple[np.ndarray, np.ndarray]]  # x/H -> (y_over_h, ux_over_uin)
    max_y_plus: float | None
    case_dir: Path


def read_profiles(case_dir: Path, params: Annex20Params) -> dict[float, tuple[np.ndarray, np.ndarray]]:
    """The sampled U_x / U_in against y / H at each station, from postProcessing/profiles/<last time>."""
    root = case_dir / "postProcessing/profiles"
    times = sorted((p for p in root.iterdir() if p.is_dir()), key=lambda p: float(p.name)) if root.is_dir() else []
    if not times:
        raise RoomflowError(f"annex20: no sampled profiles under {root}", hint="read log.simpleFoam in the case")
    profiles = {}
    for station in STATIONS:
        path = next(iter(times[-1].glob(f"x{station:g}_U*.xy")), None)
        if path is None:
            raise RoomflowError(f"annex20: profile x{station:g} missing in {times[-1]}")
        table = np.loadtxt(path, ndmin=2)
        profiles[station] = (table[:, 0] / params.height_m, table[:, 1] / params.inlet_velocity)
    return profiles


def _max_y_plus(case_dir: Path, progress: Progress | None) -> float | None:
    """Largest wall y+ at the last time (yPlus post-processing; None when it cannot be read)."""
    try:
        parsed_log = case_dir / "log.yPlus"
        foam.run_foam_app("simpleFoam", case_dir, ["-postProcess", "-func", "yPlus", "-latestTime"],
                          log_path=parsed_log, progress=None)
        values = [float(m) for m in re.findall(r"y\+ : min = \S+, max = (\S+), average", parsed_log.read_text())]
        return max(values) if values else None
    except RoomflowError:
        return None


def run_annex20(case_dir: Path, mesh: str, params: Annex20Params | None = None,
                progress: Progress | None = None, y_plus: bool = True) -> Annex20Run:
    """Build, mesh and solve one mesh of the series; returns the sampled profiles."""
    import time

    params = params or Annex20Params()
    if mesh not in MESHES:
        raise RoomflowError(f"annex20: unknown mesh {mesh!r}", hint=f"use one of {', '.join(MESH_NAMES)}")
    spec = mesh_spec(mesh, params)
    case_dir = Path(case_dir)
    case_dir.mkdir(parents=True, exist_ok=True)
    started = time.perf_counter()
    write_case(case_dir, params, spec)
    walls = {"write_case": time.perf_counter() - started}
    mesh_log = foam.run_foam_app("blockMesh", case_dir)
    walls["blockMesh"] = mesh_log.wall_seconds
    solve_log = foam.run_foam_app("simpleFoam", case_dir, progress=progress, end_time=params.max_iterations)
    walls["simpleFoam"] = solve_log.wall_seconds
    walls["log_parsing"] = solve_log.parse_seconds
    iterations = int(solve_log.times[-1]) if solve_log.times else 0
    converged = iterations < params.max_iterations or all(
        value < (params.turbulence_residual_target if name in ("k", "epsilon", "omega") else params.residual_target)
        for name, value in solve_log.final_residuals.items())
    return Annex20Run(mesh=mesh, cells=spec.cells, iterations=iterations, converged=converged,
                      final_residuals=solve_log.final_residuals, wall_seconds=walls,
                      profiles=read_profiles(case_dir, params),
                      max_y_plus=_max_y_plus(case_dir, progress) if y_plus else None, case_dir=case_dir)


def profile_rmse(y_over_h: np.ndarray, ux_over_uin: np.ndarray, measured_y: np.ndarray,
                 measured_u: np.ndarray) -> float:
    """RMSE of U_x / U_in at the measured heights (computed profile linearly interpolated)."""
    order = np.argsort(y_over_h)
    predicted = np.interp(measured_y, y_over_h[order], ux_over_uin[order])
    return float(math.sqrt(np.mean((predicted - measured_u) ** 2)))
