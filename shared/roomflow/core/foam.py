"""Typed OpenFOAM (v1912) case writer and runner, shared by the mesh, solve and validation code.

Three layers, each usable alone:

1. **Serialisation** -- :func:`foam_text` turns a plain Python mapping into OpenFOAM dictionary
   text, :func:`write_foam_file` adds the ``FoamFile`` header. Mapping values: ``dict`` -> sub-dict,
   ``list``/``tuple`` -> ``( ... )`` written exactly as given (no guessing of vectors from lengths),
   ``bool`` -> ``true``/``false``, numbers -> ``repr``, ``str`` -> written verbatim (so
   ``"uniform (0 0 -0.5)"`` or ``"$internalField"`` pass through). Keys are written verbatim: pass
   regex keys with their quotes (``'"(U|k|epsilon)"'``). Keys starting with ``#`` are directives
   (``{"#includeEtc": '"caseDicts/..."'}``) written without a semicolon.
2. **Case dictionaries** -- :func:`control_dict`, :func:`steady_fv_schemes`,
   :func:`steady_fv_solution`, :func:`scalar_fv_schemes`, :func:`scalar_fv_solution`,
   :func:`turbulence_properties`, :func:`transport_properties`, :func:`boundary_fields`, and the
   two complete set-ups :func:`write_steady_case` (simpleFoam, SIMPLEC, RANS) and
   :func:`write_scalar_case` (frozen-flow passive scalar with pimpleFoam + ``scalarTransport``).
   They take plain parameters (turbulence model name, iterations, a :class:`PatchGroups`), so a
   2D blockMesh-only case (IEA Annex 20) goes through the same code as a snappy room.
3. **Running** -- :func:`run_foam_app` runs one binary (serial or ``mpirun -np N ... -parallel``),
   streams its log to a file, parses time / residuals into a :class:`FoamLog`, forwards progress,
   and raises :class:`FoamRunError` on a non-zero exit, NaN/Inf or residual blow-up (logs kept).

Physics defaults are METHOD.md steps 15-16: incompressible, isothermal, steady RANS, standard
k-epsilon (C_mu 0.09, C1 1.44, C2 1.92, sigma_k 1.0, sigma_eps 1.3), wall functions,
nu = 1.5e-5 m^2/s, SIMPLEC (consistent yes), relaxation 0.7 for U, k, epsilon.
"""

from __future__ import annotations

import logging
import math
import os
import re
import shutil
import signal
import subprocess
import time
from collections import deque
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, Field

from roomflow.core.errors import RoomflowError
from roomflow.core.params import StageParams
from roomflow.core.progress import Progress

log = logging.getLogger("roomflow.core.foam")

WM_PROJECT_DIR = "/usr/share/openfoam"
TurbulenceModel = Literal["kEpsilon", "realizableKE", "kOmegaSST"]
TURBULENCE_MODELS: tuple[str, ...] = ("kEpsilon", "realizableKE", "kOmegaSST")
C_MU = 0.09


# ---------------------------------------------------------------------------------------------
# 1. serialisation
# ---------------------------------------------------------------------------------------------
def _value_text(value: Any, indent: int) -> str:
    pad = "    " * indent
    if isinstance(value, Mapping):
        return "\n" + pad + "{\n" + _entries_text(value, indent + 1) + pad + "}"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        if isinstance(value, float) and not math.isfinite(value):
            raise ValueError(f"cannot write a non-finite number {value!r} to an OpenFOAM dictionary")
        return repr(value)
    if isinstance(value, (list, tuple)):
        if any(isinstance(item, Mapping) for item in value):
            inner = "".join(pad + "    " + item.get("__name__", "") + _value_text(
                {k: v for k, v in item.items() if k != "__name__"}, indent + 1).replace(
                "\n", "", 1 if "__name__" in item else 0).lstrip(" ") + "\n"
                if isinstance(item, Mapping) else pad + "    " + _value_text(item, indent + 1) + "\n"
                for item in value)
            return "\n" + pad + "(\n" + inner + pad + ")"
        return "(" + " ".join(_value_text(item, indent) for item in value) + ")"
    if isinstance(value, str):
        return value
    raise TypeError(f"cannot write {type(value).__name__} to an OpenFOAM dictionary")


def _entries_text(entries: Mapping[str, Any], indent: int) -> str:
    pad = "    " * indent
    lines = []
    for key, value in entries.items():
        if key.startswith("#"):
            lines.append(f"{pad}{key} {value}\n")
        elif isinstance(value, Mapping):
            lines.append(f"{pad}{key}{_value_text(value, indent)}\n")
        elif isinstance(value, (list, tuple)) and any(isinstance(i, Mapping) for i in value):
            lines.append(f"{pad}{key}{_value_text(value, indent)};\n")
        else:
            lines.append(f"{pad}{key:<15} {_value_text(value, indent)};\n")
    return "".join(lines)


def foam_text(entries: Mapping[str, Any]) -> str:
    """OpenFOAM dictionary text (no header) for a mapping; see the module docstring for types."""
    return _entries_text(entries, 0)


def write_foam_file(path: Path, entries: Mapping[str, Any], foam_class: str = "dictionary",
                    location: str | None = None) -> Path:
    """Write ``entries`` as an OpenFOAM file with its ``FoamFile`` header (object = file name)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    header: dict[str, Any] = {"version": "2.0", "format": "ascii", "class": foam_class}
    if location is not None:
        header["location"] = f'"{location}"'
    header["object"] = path.name
    path.write_text("FoamFile\n{\n" + _entries_text(header, 1) + "}\n\n" + foam_text(entries))
    return path


# ---------------------------------------------------------------------------------------------
# 2. case dictionaries
# ---------------------------------------------------------------------------------------------
class InletPatch(BaseModel):
    """A fixed-velocity supply patch (METHOD.md step 16)."""

    name: str
    velocity: tuple[float, float, float] = Field(default=(0.0, 0.0, -0.5), description="m/s, room frame")
    k: float = Field(default=0.015, gt=0, description="m^2/s^2")
    epsilon: float = Field(default=0.004, gt=0, description="m^2/s^3")
    concentration: float = Field(default=0.0, ge=0, description="scalar C at the supply")
    flow_m3s: float | None = Field(
        default=None, gt=0, description="imposed volumetric flow, m^3/s (flowRateInletVelocity: normal to the patch, "
                                        "whatever its meshed area); None: fixed ``velocity``")

    @property
    def omega(self) -> float:
        """Specific dissipation 1/s from k and epsilon (omega = epsilon / (C_mu k))."""
        return self.epsilon / (C_MU * self.k)


class PatchGroups(BaseModel):
    """Which mesh patches get which boundary condition. Every patch not named here is a wall
    (noSlip + wall functions); ``empty`` patches are the front/back of a 2D case, ``symmetry``
    patches mirror planes (symmetryPlane for every field)."""

    inlets: list[InletPatch]
    outlets: list[str]
    empty: list[str] = Field(default_factory=list)
    symmetry: list[str] = Field(default_factory=list)


class SteadyNumerics(StageParams):
    """Discretisation and solver choices of the steady solve that do not change its converged
    answer's physics but decide whether (and how fast) SIMPLE gets there. The defaults are
    METHOD.md's (PCG, unlimited linearUpwind, no non-orthogonal correction)."""

    pressure_solver: Literal["PCG", "GAMG"] = Field(
        default="PCG", description="p solver: PCG+DIC (METHOD.md) or GAMG (GaussSeidel smoother; same tolerances)")
    velocity_gradient_limiter: float | None = Field(
        default=None, ge=0, le=1, description="cellLimited coefficient of grad(U) inside linearUpwind "
                                              "(1: bounded by the neighbours; None: METHOD.md's unlimited Gauss linear)")
    non_orthogonal_correctors: int = Field(default=0, ge=0, le=5, description="nNonOrthogonalCorrectors")
    laplacian_limiter: float = Field(
        default=1.0, ge=0, le=1, description="limited corrected coefficient of the laplacian/snGrad schemes "
                                             "(1: Gauss linear corrected; 0.5 is common on snapped meshes)")


class PhysicsParams(BaseModel):
    """Steady RANS set-up (METHOD.md step 15)."""

    turbulence_model: TurbulenceModel = "kEpsilon"
    nu: float = Field(default=1.5e-5, gt=0, description="kinematic viscosity, m^2/s")
    iterations: int = Field(default=1000, ge=1, description="SIMPLE iterations (fixed budget)")
    relaxation: float = Field(default=0.7, gt=0, le=1, description="equation relaxation for U, k, epsilon/omega")
    initial_k: float = Field(default=0.015, gt=0, description="initial k everywhere, m^2/s^2")
    initial_epsilon: float = Field(default=0.004, gt=0, description="initial epsilon everywhere, m^2/s^3")
    numerics: SteadyNumerics = Field(default_factory=SteadyNumerics,
                                     description="pressure solver, gradient limiter, non-orthogonal correction")


def turbulence_fields(model: str) -> list[str]:
    """The turbulence fields a model reads besides nut."""
    if model not in TURBULENCE_MODELS:
        raise RoomflowError(f"unknown turbulence model {model!r}", hint=f"use one of {TURBULENCE_MODELS}")
    return ["k", "omega"] if model == "kOmegaSST" else ["k", "epsilon"]


def control_dict(application: str, end_time: float, delta_t: float, write_interval: float,
                 functions: Mapping[str, Any] | None = None, write_control: str = "timeStep",
                 purge_write: int = 0) -> dict[str, Any]:
    """controlDict entries: ascii output, fixed step, optional function objects."""
    return {
        "application": application, "startFrom": "startTime", "startTime": 0, "stopAt": "endTime",
        "endTime": end_time, "deltaT": delta_t, "writeControl": write_control,
        "writeInterval": write_interval, "purgeWrite": purge_write, "writeFormat": "ascii",
        "writePrecision": 10, "writeCompression": "off", "timeFormat": "general", "timePrecision": 8,
        "runTimeModifiable": "false", "functions": dict(functions or {}),
    }


def turbulence_properties(model: str = "kEpsilon", turbulence: bool = True) -> dict[str, Any]:
    """turbulenceProperties; standard k-epsilon coefficients written explicitly (METHOD.md 15).
    ``turbulence=False`` freezes nut as read (the frozen-flow scalar run)."""
    turbulence_fields(model)
    ras: dict[str, Any] = {"RASModel": model, "turbulence": "on" if turbulence else "off", "printCoeffs": "on"}
    if model == "kEpsilon":
        ras["kEpsilonCoeffs"] = {"Cmu": 0.09, "C1": 1.44, "C2": 1.92, "C3": 0.0, "sigmak": 1.0, "sigmaEps": 1.3}
    return {"simulationType": "RAS", "RAS": ras}


def transport_properties(nu: float = 1.5e-5) -> dict[str, Any]:
    """Newtonian transportProperties, nu in m^2/s."""
    return {"transportModel": "Newtonian", "nu": f"[0 2 -1 0 0 0 0] {nu!r}"}


def _uniform(value: float | Sequence[float]) -> str:
    if isinstance(value, (int, float)):
        return f"uniform {float(value)!r}"
    return "uniform (" + " ".join(repr(float(v)) for v in value) + ")"


_DIMENSIONS = {"U": "[0 1 -1 0 0 0 0]", "p": "[0 2 -2 0 0 0 0]", "k": "[0 2 -2 0 0 0 0]",
               "epsilon": "[0 2 -3 0 0 0 0]", "omega": "[0 0 -1 0 0 0 0]", "nut": "[0 2 -1 0 0 0 0]",
               "C": "[0 0 0 0 0 0 0]", "age": "[0 0 1 0 0 0 0]"}


def boundary_fields(groups: PatchGroups, model: str = "kEpsilon", initial_k: float = 0.015,
                    initial_epsilon: float = 0.004, with_scalar: bool = False
                    ) -> dict[str, tuple[str, str, dict[str, Any]]]:
    """Field name -> (class, internalField, boundaryField) per METHOD.md step 16.

    Walls (every patch not named, through a ``".*"`` default): U noSlip, p/C zeroGradient,
    k kqRWallFunction, epsilon epsilonWallFunction, omega omegaWallFunction, nut nutkWallFunction.
    Inlets: fixedValue U/k/epsilon(/omega)/C (U: flowRateInletVelocity when the inlet has ``flow_m3s``),
    p zeroGradient. Outlets: p fixedValue 0, the rest
    zeroGradient (nut calculated)."""
    fields = ["U", "p", "nut", *turbulence_fields(model)] + (["C"] if with_scalar else [])
    initial_omega = initial_epsilon / (C_MU * initial_k)
    wall = {"U": {"type": "noSlip"}, "p": {"type": "zeroGradient"},
            "k": {"type": "kqRWallFunction", "value": "$internalField"},
            "epsilon": {"type": "epsilonWallFunction", "value": "$internalField"},
            "omega": {"type": "omegaWallFunction", "value": "$internalField"},
            "nut": {"type": "nutkWallFunction", "value": "uniform 0"}, "C": {"type": "zeroGradient"}}
    internal = {"U": _uniform((0, 0, 0)), "p": _uniform(0), "k": _uniform(initial_k),
                "epsilon": _uniform(initial_epsilon), "omega": _uniform(initial_omega),
                "nut": _uniform(0), "C": _uniform(1)}
    result = {}
    for name in fields:
        boundary: dict[str, Any] = {'".*"': wall[name]}
        for inlet in groups.inlets:
            values = {"U": _uniform(inlet.velocity), "k": _uniform(inlet.k), "epsilon": _uniform(inlet.epsilon),
                      "omega": _uniform(inlet.omega), "C": _uniform(inlet.concentration)}
            if name == "p":
                boundary[inlet.name] = {"type": "zeroGradient"}
            elif name == "U" and inlet.flow_m3s is not None:
                boundary[inlet.name] = {"type": "flowRateInletVelocity", "volumetricFlowRate": f"constant {inlet.flow_m3s!r}",
                                        "extrapolateProfile": "no", "value": "uniform (0 0 0)"}
            elif name == "nut":
                boundary[inlet.name] = {"type": "calculated", "value": "uniform 0"}
            else:
                boundary[inlet.name] = {"type": "fixedValue", "value": values[name]}
        for outlet in groups.outlets:
            if name == "p":
                boundary[outlet] = {"type": "fixedValue", "value": "uniform 0"}
            elif name == "nut":
                boundary[outlet] = {"type": "calculated", "value": "uniform 0"}
            else:
                boundary[outlet] = {"type": "zeroGradient"}
        for empty in groups.empty:
            boundary[empty] = {"type": "empty"}
        for plane in groups.symmetry:
            boundary[plane] = {"type": "symmetryPlane"}
        foam_class = "volVectorField" if name == "U" else "volScalarField"
        result[name] = (foam_class, internal[name], boundary)
    return result


def write_fields(time_dir: Path, fields: Mapping[str, tuple[str, str, dict[str, Any]]]) -> None:
    """Write field files (from :func:`boundary_fields`) into ``time_dir``."""
    for name, (foam_class, internal, boundary) in fields.items():
        write_foam_file(Path(time_dir) / name, {"dimensions": _DIMENSIONS[name], "internalField": internal,
                                                "boundaryField": boundary},
                        foam_class=foam_class, location=Path(time_dir).name)


def steady_fv_schemes(model: str = "kEpsilon", numerics: SteadyNumerics | None = None) -> dict[str, Any]:
    """Steady schemes: Gauss linear gradients, bounded linearUpwind for U, bounded upwind for the
    turbulence fields, Gauss linear corrected laplacians (METHOD.md 16). ``numerics`` may limit the
    gradient linearUpwind extrapolates with (``cellLimited Gauss linear c``, a named scheme
    ``limitedU``) and the non-orthogonal correction (``limited corrected c``)."""
    numerics = numerics or SteadyNumerics()
    grads: dict[str, Any] = {"default": "Gauss linear"}
    upwind_gradient = "grad(U)"
    if numerics.velocity_gradient_limiter is not None:
        grads["limitedU"] = f"cellLimited Gauss linear {numerics.velocity_gradient_limiter!r}"
        upwind_gradient = "limitedU"
    div = {"default": "none", "div(phi,U)": f"bounded Gauss linearUpwind {upwind_gradient}",
           **{f"div(phi,{name})": "bounded Gauss upwind" for name in turbulence_fields(model)},
           "div((nuEff*dev2(T(grad(U)))))": "Gauss linear"}
    correction = "corrected" if numerics.laplacian_limiter >= 1 else f"limited corrected {numerics.laplacian_limiter!r}"
    return {
        "ddtSchemes": {"default": "steadyState"},
        "gradSchemes": grads,
        "divSchemes": div,
        "laplacianSchemes": {"default": f"Gauss linear {correction}"},
        "interpolationSchemes": {"default": "linear"},
        "snGradSchemes": {"default": correction},
        "wallDist": {"method": "meshWave"},
    }


def _momentum_solvers(final: bool = False) -> dict[str, Any]:
    suffix = "(Final)?" if final else ""
    return {
        f'"p{suffix}"' if final else "p": {"solver": "PCG", "preconditioner": "DIC", "tolerance": 1e-6, "relTol": 0.01},
        f'"(U|k|epsilon|omega){suffix}"': {"solver": "PBiCGStab", "preconditioner": "DILU",
                                           "tolerance": 1e-7, "relTol": 0.1},
    }


def pressure_solver(numerics: SteadyNumerics | None = None, tolerance: float = 1e-6, rel_tol: float = 0.01
                    ) -> dict[str, Any]:
    """The p (or p_rgh) solver entry: METHOD.md's PCG+DIC, or GAMG with the same tolerances."""
    if numerics is not None and numerics.pressure_solver == "GAMG":
        return {"solver": "GAMG", "smoother": "GaussSeidel", "tolerance": tolerance, "relTol": rel_tol}
    return {"solver": "PCG", "preconditioner": "DIC", "tolerance": tolerance, "relTol": rel_tol}


def steady_fv_solution(model: str = "kEpsilon", relaxation: float = 0.7,
                       numerics: SteadyNumerics | None = None) -> dict[str, Any]:
    """SIMPLEC (consistent yes) with METHOD.md's solvers; relaxation only for the named equations
    (U and the turbulence fields; no regex that could catch another field)."""
    equations = {"U": relaxation, **{name: relaxation for name in turbulence_fields(model)}}
    solvers = _momentum_solvers()
    solvers["p"] = pressure_solver(numerics)
    correctors = numerics.non_orthogonal_correctors if numerics is not None else 0
    return {
        "solvers": solvers,
        "SIMPLE": {"nNonOrthogonalCorrectors": correctors, "consistent": "yes", "residualControl": {}},
        "relaxationFactors": {"equations": equations},
    }


def scalar_fv_schemes(model: str = "kEpsilon", time_scheme: Literal["Euler", "backward"] = "Euler") -> dict[str, Any]:
    """Transient schemes for the frozen-flow scalar: Euler (METHOD.md 15-16; or ``backward``, the
    second-order implicit BDF2 that takes variable steps), Gauss upwind for C.

    div(phi,U) is plain upwind here: pimpleFoam still assembles the momentum matrix every step but
    never solves or uses it (no predictor, no pressure corrector), and upwind skips the grad(U) that
    linearUpwind computes (a quarter of a scalar step's cost on the tiny room)."""
    schemes = steady_fv_schemes(model)
    schemes["ddtSchemes"] = {"default": time_scheme}
    schemes["divSchemes"]["div(phi,C)"] = "Gauss upwind"
    schemes["divSchemes"]["div(phi,U)"] = "Gauss upwind"
    return schemes


def scalar_fv_solution() -> dict[str, Any]:
    """PIMPLE with no momentum predictor and no pressure corrector (U, phi frozen as read), the C
    solver PBiCGStab+DILU tol 1e-8 relTol 0, and NO relaxation factors at all (a relaxation factor
    matching C silently changes the decay)."""
    solvers = _momentum_solvers(final=True)
    solvers['"C(Final)?"'] = {"solver": "PBiCGStab", "preconditioner": "DILU", "tolerance": 1e-8, "relTol": 0}
    return {
        "solvers": solvers,
        "PIMPLE": {"momentumPredictor": "no", "nOuterCorrectors": 1, "nCorrectors": 0,
                   "nNonOrthogonalCorrectors": 0, "pRefCell": 0, "pRefValue": 0},  # p of a buoyant run needs a reference
    }


def decompose_par_dict(ranks: int, method: Literal["hierarchical", "simple"] = "hierarchical") -> dict[str, Any]:
    """decomposeParDict splitting along x (Debian's scotch is a stub, so no scotch)."""
    coeffs = {"n": (ranks, 1, 1), "delta": 0.001}
    entries: dict[str, Any] = {"numberOfSubdomains": ranks, "method": method, f"{method}Coeffs": coeffs}
    if method == "hierarchical":
        coeffs["order"] = "xyz"
    return entries


def box_block_mesh_dict(lower: Sequence[float], upper: Sequence[float], cells: Sequence[int],
                        face_patches: Mapping[str, tuple[str, str]],
                        sections: Sequence[Sequence[tuple[float, int]]] | None = None) -> dict[str, Any]:
    """blockMeshDict for one hex block [lower, upper] (m) with ``cells`` (nx, ny, nz).

    ``face_patches`` maps each face key (xmin, xmax, ymin, ymax, zmin, zmax) to (patch name,
    patch type: wall | patch | empty); faces sharing a name become one patch. ``sections``, per
    axis, [(length m, cells)]: uniform cells within each section (blockMesh multi-grading), the
    cell counts then being the sections' sums (``cells`` is ignored)."""
    (x0, y0, z0), (x1, y1, z1) = lower, upper
    vertices = [(x0, y0, z0), (x1, y0, z0), (x1, y1, z0), (x0, y1, z0),
                (x0, y0, z1), (x1, y0, z1), (x1, y1, z1), (x0, y1, z1)]
    faces = {"xmin": (0, 4, 7, 3), "xmax": (1, 2, 6, 5), "ymin": (0, 1, 5, 4), "ymax": (3, 7, 6, 2),
             "zmin": (0, 3, 2, 1), "zmax": (4, 5, 6, 7)}
    patches: dict[str, dict[str, Any]] = {}
    for key, (name, kind) in face_patches.items():
        entry = patches.setdefault(name, {"type": kind, "faces": []})
        entry["faces"].append(faces[key])
    missing = set(faces) - set(face_patches)
    if missing:
        raise ValueError(f"box_block_mesh_dict: no patch for faces {sorted(missing)}")
    boundary = [{"__name__": name, **entry} for name, entry in patches.items()]
    grading = ["1", "1", "1"]
    if sections is not None:
        cells = [sum(n for _, n in axis) for axis in sections]
        grading = [_multi_grading(axis, total) for axis, total in zip(sections, cells)]
    return {"scale": 1, "vertices": vertices,
            "blocks": [f"hex (0 1 2 3 4 5 6 7) ({int(cells[0])} {int(cells[1])} {int(cells[2])}) "
                       f"simpleGrading ({' '.join(grading)})"],
            "edges": [], "boundary": boundary, "mergePatchPairs": []}


def _multi_grading(sections: Sequence[tuple[float, int]], total_cells: int) -> str:
    """blockMesh multi-grading of one axis: (length fraction, cell fraction, expansion 1) per section."""
    if len(sections) == 1:
        return "1"
    length = sum(size for size, _ in sections)
    parts = " ".join(f"({size / length!r} {cells / total_cells!r} 1)" for size, cells in sections)
    return f"({parts})"


def probes_function(locations: Sequence[Sequence[float]], fields: Sequence[str] = ("C",)) -> dict[str, Any]:
    """probes function object sampling ``fields`` at ``locations`` (m) every time step."""
    return {"type": "probes", "libs": '("libsampling.so")', "writeControl": "timeStep", "writeInterval": 1,
            "fields": list(fields), "probeLocations": [tuple(float(c) for c in p) for p in locations]}


def volume_average_function(field_name: str = "C") -> dict[str, Any]:
    """volFieldValue: volume average of ``field_name`` over all cells every time step."""
    return {"type": "volFieldValue", "libs": '("libfieldFunctionObjects.so")', "writeControl": "timeStep",
            "writeInterval": 1, "log": "false", "writeFields": "false", "regionType": "all",
            "operation": "volAverage", "fields": [field_name]}


def patch_flux_function(patch: str, field_name: str | None = "C") -> dict[str, Any]:
    """surfaceFieldValue on one patch: sum of phi * field (m^3/s x field, positive outward); with
    ``field_name=None`` the sum of phi (the volumetric flow, m^3/s)."""
    entries: dict[str, Any] = {"type": "surfaceFieldValue", "libs": '("libfieldFunctionObjects.so")',
                               "writeControl": "timeStep", "writeInterval": 1, "log": "false",
                               "writeFields": "false", "regionType": "patch", "name": patch}
    if field_name is None:
        entries.update(operation="sum", fields=["phi"])
    else:
        entries.update(operation="weightedSum", weightField="phi", fields=[field_name])
    return entries


def field_average_function(fields: Sequence[str], time_start: float) -> dict[str, Any]:
    """fieldAverage: the mean of ``fields`` (vol or surface, e.g. ``phi``) over the steps after
    ``time_start`` (SIMPLE iterations in a steady run), written as ``<field>Mean`` at write time."""
    entry = {"mean": "on", "prime2Mean": "off", "base": "iteration"}
    return {"type": "fieldAverage", "libs": '("libfieldFunctionObjects.so")', "writeControl": "writeTime",
            "timeStart": float(time_start), "restartOnRestart": "false",
            "fields": [{"__name__": name, **entry} for name in fields]}


def scalar_transport_function(field_name: str = "C", schmidt_turbulent: float = 0.7) -> dict[str, Any]:
    """scalarTransport: C with diffusivity alphaD * nu + alphaDt * nut; with nu = D = 1.5e-5 m^2/s,
    alphaD = 1 gives D and alphaDt = 1 / Sc_t gives nu_t / Sc_t (METHOD.md 15)."""
    return {"type": "scalarTransport", "libs": '("libsolverFunctionObjects.so")', "field": field_name,
            "schemesField": field_name, "alphaD": 1.0, "alphaDt": 1.0 / schmidt_turbulent,
            "resetOnStartUp": "false", "nCorr": 0, "writeControl": "writeTime"}


def write_steady_case(case_dir: Path, groups: PatchGroups, physics: PhysicsParams,
                      functions: Mapping[str, Any] | None = None, ranks: int = 1) -> None:
    """Write system/, constant/ (not the mesh) and 0/ for simpleFoam into an existing meshed case.

    Writes only the final time (writeInterval = iterations) to keep the case small."""
    case_dir = Path(case_dir)
    model = physics.turbulence_model
    write_foam_file(case_dir / "system/controlDict",
                    control_dict("simpleFoam", physics.iterations, 1, physics.iterations, functions))
    write_foam_file(case_dir / "system/fvSchemes", steady_fv_schemes(model, physics.numerics))
    write_foam_file(case_dir / "system/fvSolution", steady_fv_solution(model, physics.relaxation, physics.numerics))
    write_foam_file(case_dir / "constant/turbulenceProperties", turbulence_properties(model))
    write_foam_file(case_dir / "constant/transportProperties", transport_properties(physics.nu))
    if ranks > 1:
        write_foam_file(case_dir / "system/decomposeParDict", decompose_par_dict(ranks))
    zero = case_dir / "0"
    if zero.exists():
        shutil.rmtree(zero)
    write_fields(zero, boundary_fields(groups, model, physics.initial_k, physics.initial_epsilon))


def write_scalar_case(scalar_dir: Path, steady_dir: Path, steady_time: str, groups: PatchGroups,
                      model: str, end_time: float, delta_t: float, nu: float = 1.5e-5,
                      functions: Mapping[str, Any] | None = None, ranks: int = 1,
                      schmidt_turbulent: float = 0.7, inlet_turbulent_diffusion: bool = False,
                      max_delta_t: float | None = None, time_scheme: Literal["Euler", "backward"] = "Euler") -> None:
    """A frozen-flow scalar case in ``scalar_dir`` from the steady case's time ``steady_time``.

    Copies the mesh and the steady U, p, phi, nut and turbulence fields into 0/, adds C = 1
    everywhere (fixedValue at inlets, zeroGradient elsewhere), pimpleFoam with no momentum
    predictor and no pressure correctors, ``turbulence off`` (nut stays as solved), and the
    scalarTransport function object. Only the final time is written.

    ``inlet_turbulent_diffusion=False`` (default) fixes nut = 0 on the supply faces of the scalar
    run: there the fixedValue C = 0 face would otherwise diffuse C out of the room with
    nu_t = C_mu k^2 / epsilon of the supply values (0.005 m^2/s for METHOD.md's k, epsilon), a
    back-diffusion into the duct against a 0.5 m/s jet that is not physical and that leaves the
    outlet-flux mass balance ~2% open. Only molecular D acts across the supply face then. U, phi
    and nut inside the room are unchanged.

    ``max_delta_t`` (s) makes the step adaptive: it starts at ``delta_t`` and grows by x1.2 per
    step (pimpleFoam's adjustTimeStep with the Courant limit lifted: implicit Euler with upwind C
    is unconditionally stable on a frozen flow) up to ``max_delta_t``, landing on ``end_time``
    exactly (adjustableRunTime). Probes still sample every step."""
    scalar_dir, steady_dir = Path(scalar_dir), Path(steady_dir)
    if scalar_dir.exists():
        shutil.rmtree(scalar_dir)
    (scalar_dir / "constant").mkdir(parents=True)
    shutil.copytree(steady_dir / "constant/polyMesh", scalar_dir / "constant/polyMesh", copy_function=shutil.copyfile)
    source = steady_dir / steady_time
    zero = scalar_dir / "0"
    zero.mkdir()
    for name in ["U", "p", "phi", "nut", *turbulence_fields(model)]:
        text = re.sub(r'location\s+"[^"]*";', 'location    "0";', (source / name).read_text(), count=1)
        if name == "nut" and not inlet_turbulent_diffusion:
            for inlet in groups.inlets:
                text = set_patch_entry(text, inlet.name, {"type": "fixedValue", "value": "uniform 0"})
        (zero / name).write_text(text)
    write_fields(zero, {"C": boundary_fields(groups, model, with_scalar=True)["C"]})
    all_functions = {"C": scalar_transport_function("C", schmidt_turbulent), **dict(functions or {})}
    steps = max(1, round(end_time / delta_t))
    control = control_dict("pimpleFoam", end_time, delta_t, steps, all_functions)
    if max_delta_t is not None and max_delta_t > delta_t:
        control.update(writeControl="adjustableRunTime", writeInterval=end_time, adjustTimeStep="yes",
                       maxCo=1e6, maxDeltaT=max_delta_t)
    write_foam_file(scalar_dir / "system/controlDict", control)
    write_foam_file(scalar_dir / "system/fvSchemes", scalar_fv_schemes(model, time_scheme))
    write_foam_file(scalar_dir / "system/fvSolution", scalar_fv_solution())
    write_foam_file(scalar_dir / "constant/turbulenceProperties", turbulence_properties(model, turbulence=False))
    write_foam_file(scalar_dir / "constant/transportProperties", transport_properties(nu))
    if ranks > 1:
        write_foam_file(scalar_dir / "system/decomposeParDict", decompose_par_dict(ranks))


def age_transport_function(schmidt_turbulent: float = 0.7) -> dict[str, Any]:
    """scalarTransport of the local mean age of air ``age`` (s): the C equation's convection and
    diffusivity (alphaD nu + alphaDt nut, METHOD.md 15) with a unit volumetric source
    (scalarSemiImplicitSource, 1 s/s everywhere; v1912 has no ``age`` function object), solved
    with C's schemes and solver."""
    entry = scalar_transport_function("age", schmidt_turbulent)
    entry["schemesField"] = "C"
    entry["fvOptions"] = {"ageSource": {"type": "scalarSemiImplicitSource", "selectionMode": "all",
                                        "volumeMode": "specific", "injectionRateSuSp": {"age": (1, 0)}}}
    return entry


def write_age_case(age_dir: Path, scalar_dir: Path, groups: PatchGroups, model: str,
                   functions: Mapping[str, Any] | None = None, schmidt_turbulent: float = 0.7,
                   sweeps: int = 3, ranks: int = 1) -> None:
    """A steady age-of-air case in ``age_dir`` on the frozen flow of the scalar case ``scalar_dir``
    (its mesh, 0/ fields and fvSolution): steadyState ddt, age = 0 at the supplies and zeroGradient
    elsewhere. The equation is linear on a frozen flow, so each of the ``sweeps`` time steps is a
    full linear solve (relTol 0); later ones only pick up boundary-value updates."""
    age_dir, scalar_dir = Path(age_dir), Path(scalar_dir)
    if age_dir.exists():
        shutil.rmtree(age_dir)
    for name in ("constant", "0"):
        shutil.copytree(scalar_dir / name, age_dir / name, copy_function=shutil.copyfile)
    (age_dir / "0/C").unlink(missing_ok=True)
    boundary: dict[str, Any] = {'".*"': {"type": "zeroGradient"}}
    boundary.update({inlet.name: {"type": "fixedValue", "value": "uniform 0"} for inlet in groups.inlets})
    boundary.update({empty: {"type": "empty"} for empty in groups.empty})
    write_fields(age_dir / "0", {"age": ("volScalarField", _uniform(0), boundary)})
    all_functions = {"age": age_transport_function(schmidt_turbulent), **dict(functions or {})}
    write_foam_file(age_dir / "system/controlDict", control_dict("pimpleFoam", sweeps, 1, sweeps, all_functions))
    schemes = scalar_fv_schemes(model)
    schemes["ddtSchemes"] = {"default": "steadyState"}
    write_foam_file(age_dir / "system/fvSchemes", schemes)
    write_foam_file(age_dir / "system/fvSolution", scalar_fv_solution())
    if ranks > 1:
        write_foam_file(age_dir / "system/decomposeParDict", decompose_par_dict(ranks))


def set_patch_entry(field_text: str, patch: str, entry: Mapping[str, Any]) -> str:
    """``field_text`` (an OpenFOAM field file) with the boundaryField entry of ``patch`` replaced."""
    pattern = re.compile(rf"^(\s+){re.escape(patch)}\s*\n\s*\{{[^}}]*\}}", re.M)
    match = pattern.search(field_text, field_text.index("boundaryField"))
    if match is None:
        raise ValueError(f"field has no boundary entry for patch {patch!r}")
    block = f"{match.group(1)}{patch}" + _value_text(dict(entry), 1)
    return field_text[: match.start()] + block + field_text[match.end():]


def relaxation_keys_matching(fv_solution_text: str, field_name: str) -> list[str]:
    """The relaxationFactors keys in an fvSolution text that would match ``field_name`` (exact
    names and quoted regexes): the check that nothing relaxes the scalar C."""
    match = re.search(r"relaxationFactors\s*\{(.*)\}", fv_solution_text, re.S)
    if not match:
        return []
    hits = []
    for key in re.findall(r'^\s*("[^"]+"|[A-Za-z_][\w.]*)\s+[\d.eE+-]+\s*;', match.group(1), re.M):
        pattern = key.strip('"')
        for candidate in (field_name, field_name + "Final"):
            if re.fullmatch(pattern, candidate):
                hits.append(key)
                break
    return hits


# ---------------------------------------------------------------------------------------------
# 3. running
# ---------------------------------------------------------------------------------------------
class FoamRunError(RoomflowError):
    """An OpenFOAM binary failed: non-zero exit, NaN/Inf, or residual blow-up (log path kept)."""


@dataclass
class FoamLog:
    """What :func:`run_foam_app` read from a log: times, per-time initial residuals, wall time."""

    times: list[float] = field(default_factory=list)
    stamps: list[float] = field(default_factory=list)  # perf_counter seconds at each ``Time =`` line
    execution_times: list[float] = field(default_factory=list)  # solver CPU seconds ("ExecutionTime =")
    residuals: list[dict[str, float]] = field(default_factory=list)
    lines: int = 0
    parse_seconds: float = 0.0
    wall_seconds: float = 0.0
    tail: list[str] = field(default_factory=list)
    stop_reason: str | None = None  # set when ``stop_when`` asked the solver to stop (write now and end)

    @property
    def seconds_per_step(self) -> float:
        """Mean wall seconds between consecutive ``Time =`` lines (start-up excluded; nan if < 2)."""
        if len(self.stamps) < 2:
            return float("nan")
        return (self.stamps[-1] - self.stamps[0]) / (len(self.stamps) - 1)

    @property
    def cpu_seconds_per_step(self) -> float:
        """Mean solver CPU seconds per time step from the ``ExecutionTime`` lines (robust to a
        busy machine, unlike wall time; per rank in parallel runs; nan if < 2 lines)."""
        if len(self.execution_times) < 2:
            return float("nan")
        return (self.execution_times[-1] - self.execution_times[0]) / (len(self.execution_times) - 1)

    @property
    def final_residuals(self) -> dict[str, float]:
        """Initial residual of the last iteration per field."""
        return dict(self.residuals[-1]) if self.residuals else {}


_TIME = re.compile(r"^Time = ([-+\deE.]+|nan|inf)\s*$")
_EXECUTION = re.compile(r"^ExecutionTime = ([\deE.+-]+) s")
_RESIDUAL = re.compile(r"Solving for (\w+), Initial residual = (\S+), Final residual = (\S+)")
_FATAL = re.compile(r"FOAM FATAL (IO )?ERROR|Floating point exception \(core dumped\)|^#0\s+Foam::error")


def foam_env() -> dict[str, str]:
    """The environment every OpenFOAM binary needs (WM_PROJECT_DIR; root-safe mpirun)."""
    env = dict(os.environ)
    env.setdefault("WM_PROJECT_DIR", WM_PROJECT_DIR)
    env.update(OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1", OMPI_MCA_btl_vader_single_copy_mechanism="none",
               FOAM_SIGFPE="true")
    return env


def run_foam_app(app: str, case_dir: Path, args: Sequence[str] = (), log_path: Path | None = None,
                 progress: Progress | None = None, ranks: int = 1, end_time: float | None = None,
                 progress_span: tuple[float, float] = (0.0, 1.0), residual_limit: float = 1e3,
                 stop_when: Callable[[FoamLog], str | None] | None = None) -> FoamLog:
    """Run OpenFOAM binary ``app`` on ``case_dir`` and return the parsed :class:`FoamLog`.

    ``stop_when`` is called at every ``Time =`` line (the previous iteration's residuals are in
    ``log.residuals[-1]``); when it returns a reason the solver gets SIGUSR1, which
    ``-opt-switch stopAtWriteNowSignal=10`` turns into "finish this step, write it and end"
    (OpenFOAM reduces the flag over ranks, so mpirun's forwarding is parallel-safe); the reason
    lands in ``FoamLog.stop_reason``.

    ``ranks > 1`` runs ``mpirun -np ranks app -parallel`` (the case must be decomposed). The log
    streams to ``log_path`` (default ``case_dir/log.<app>``); every ``Time =`` line reports
    ``time / end_time`` mapped into ``progress_span`` with the latest residuals. Raises
    :class:`FoamRunError` naming the log on a non-zero exit, a NaN/Inf residual or time, or an
    initial residual above ``residual_limit``; the log is kept either way."""
    case_dir = Path(case_dir)
    log_path = Path(log_path or case_dir / f"log.{app}")
    log_path.parent.mkdir(parents=True, exist_ok=True)
    command = [app, "-case", str(case_dir), *args]
    if stop_when is not None:
        command += ["-opt-switch", f"stopAtWriteNowSignal={int(signal.SIGUSR1)}"]
    if ranks > 1:
        if shutil.which("mpirun") is None:
            raise FoamRunError("mpirun is not installed", hint="apt-get install -y openmpi-bin, or use ranks=1")
        command = ["mpirun", "--oversubscribe", "-np", str(ranks), *command, "-parallel"]
    if shutil.which(app) is None:
        raise FoamRunError(f"OpenFOAM binary {app!r} not found", hint="apt-get install openfoam")
    parsed = FoamLog()
    tail: deque[str] = deque(maxlen=30)
    started = time.perf_counter()
    current: dict[str, float] = {}
    failure: str | None = None
    fatal: str | None = None
    span_start, span_end = progress_span
    log.info("running %s (log %s)", " ".join(command), log_path)
    with open(log_path, "w") as log_file:
        process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                                   env=foam_env(), cwd=case_dir, bufsize=1)
        assert process.stdout is not None
        for line in process.stdout:
            log_file.write(line)
            tick = time.perf_counter()
            parsed.lines += 1
            if (residual := _RESIDUAL.search(line)) is not None:
                name, initial = residual.group(1), float(residual.group(2))
                current.setdefault(name, initial)  # first solve of the time step (PISO/PIMPLE loops)
                if not math.isfinite(initial) or initial > residual_limit:
                    failure = failure or f"{name} initial residual {initial:g} at time {parsed.times[-1] if parsed.times else 0:g}"
            elif (time_match := _TIME.match(line)) is not None:
                value = float(time_match.group(1))
                if current:
                    parsed.residuals.append(current)
                current = {}
                parsed.times.append(value)
                parsed.stamps.append(tick)
                if not math.isfinite(value):
                    failure = failure or f"time became {value}"
                if stop_when is not None and parsed.stop_reason is None and failure is None:
                    reason = stop_when(parsed)
                    if reason is not None:
                        parsed.stop_reason = reason
                        process.send_signal(signal.SIGUSR1)
                if progress is not None and end_time:
                    fraction = span_start + (span_end - span_start) * min(1.0, value / end_time)
                    last = parsed.residuals[-1] if parsed.residuals else {}
                    shown = " ".join(f"{k}={v:.2e}" for k, v in list(last.items())[:4])
                    progress.report(fraction, f"{app} t={value:g}/{end_time:g} {shown}".rstrip())
            elif line.startswith("ExecutionTime") and (execution := _EXECUTION.match(line)) is not None:
                parsed.execution_times.append(float(execution.group(1)))
            elif fatal is None and _FATAL.search(line):
                fatal = line.strip()
            tail.append(line.rstrip())
            parsed.parse_seconds += time.perf_counter() - tick
            if failure is not None and any(w in failure for w in ("residual", "time became")):
                process.kill()
                break
        process.wait()
    if current:
        parsed.residuals.append(current)
    parsed.tail = list(tail)
    parsed.wall_seconds = time.perf_counter() - started
    if failure is None and process.returncode != 0:
        failure = f"exit status {process.returncode}" + (f" ({fatal})" if fatal else "")
    if failure is not None:
        tail = "\n".join(parsed.tail[-8:])
        raise FoamRunError(f"{app} failed in {case_dir}: {failure}; log kept at {log_path}\n{tail}",
                           hint="read the log; a diverging solve needs a finer/better mesh or stronger relaxation")
    return parsed
