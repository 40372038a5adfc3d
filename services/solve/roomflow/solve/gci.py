"""Grid convergence index (Roache), following Celik et al., ASME J. Fluids Eng. 130 (2008) 078001.

Three solutions phi1 (finest) .. phi3 (coarsest) on meshes of representative cell size
h = (V / N)^(1/3); refinement ratios r21 = h2 / h1, r32 = h3 / h2 (>= 1.3 recommended). The
observed order p solves p = |ln|e32 / e21| + q(p)| / ln r21 with q(p) = ln((r21^p - s) /
(r32^p - s)), s = sign(e32 / e21) (fixed-point iteration); then the Richardson extrapolation
phi_ext = (r21^p phi1 - phi2) / (r21^p - 1), the approximate relative error e_a = |(phi1 - phi2)
/ phi1|, the extrapolated relative error e_ext = |(phi_ext - phi1) / phi_ext| and
GCI_fine = 1.25 e_a / (r21^p - 1).

Richardson's assumption needs monotone convergence in the asymptotic range. When the observed
order falls outside [0.5, 2] (2 = the formal order of the schemes used), the index is formed
with p clipped into that range and a safety factor of 3 (Roache's for doubtful cases). When the
three solutions oscillate (e32 / e21 < 0) there is no order to observe: the band is half the
range of the three solutions (Stern et al., J. Fluids Eng. 123, 2001), times the safety factor
3, relative to phi1. ``conservative`` marks both.
"""

from __future__ import annotations

import math

from pydantic import BaseModel, Field

SAFETY_FACTOR = 1.25
CONSERVATIVE_SAFETY_FACTOR = 3.0
ORDER_RANGE = (0.5, 2.0)


class GridConvergence(BaseModel):
    """The GCI analysis of one quantity on three meshes (index 1 = finest)."""

    quantity: str
    cells: tuple[int, int, int] = Field(description="N1 (finest), N2, N3")
    h_m: tuple[float, float, float] = Field(description="representative cell size (V/N)^(1/3), m")
    r21: float
    r32: float
    values: tuple[float, float, float] = Field(description="phi1 (finest), phi2, phi3")
    oscillatory: bool = Field(description="e32 / e21 < 0: the solutions do not converge monotonically")
    observed_order: float | None = Field(description="p; None when it cannot be formed (e21 = 0 or no fixed point)")
    extrapolated: float | None = Field(description="Richardson-extrapolated phi_ext21")
    approximate_error: float = Field(description="e_a21 = |(phi1 - phi2) / phi1|")
    extrapolated_error: float | None = Field(description="e_ext21 = |(phi_ext21 - phi1) / phi_ext21|")
    gci_fine: float | None = Field(description="GCI_fine21 = Fs e_a21 / (r21^p - 1), fraction")
    conservative: bool = Field(default=False, description="oscillatory or p outside [0.5, 2]: p clipped, Fs = 3")


def representative_size(volume_m3: float, cells: int) -> float:
    """h = (V / N)^(1/3), metres."""
    return (volume_m3 / cells) ** (1.0 / 3.0)


def observed_order(r21: float, r32: float, e21: float, e32: float, iterations: int = 200) -> float | None:
    """p from the fixed-point iteration of Celik et al. (eq. 3); None when it does not settle."""
    if e21 == 0 or e32 == 0:
        return None
    s = math.copysign(1.0, e32 / e21)
    ratio = math.log(abs(e32 / e21))
    p = abs(ratio) / math.log(r21)
    for _ in range(iterations):
        argument = (r21**p - s) / (r32**p - s)
        if argument <= 0:
            return None
        updated = abs(ratio + math.log(argument)) / math.log(r21)
        if abs(updated - p) < 1e-10:
            return updated
        p = updated
    return None


def grid_convergence(quantity: str, cells: tuple[int, int, int], volume_m3: float | tuple[float, float, float],
                     values: tuple[float, float, float]) -> GridConvergence:
    """The GCI analysis of ``values`` (finest first) on meshes of ``cells`` cells over ``volume_m3``."""
    volumes = volume_m3 if isinstance(volume_m3, tuple) else (volume_m3,) * 3
    h = tuple(representative_size(v, n) for v, n in zip(volumes, cells))
    return grid_convergence_h(quantity, cells, h, values)


def grid_convergence_h(quantity: str, cells: tuple[int, int, int], h: tuple[float, float, float],
                       values: tuple[float, float, float]) -> GridConvergence:
    """As :func:`grid_convergence` with the representative sizes given (h1 < h2 < h3)."""
    r21, r32 = h[1] / h[0], h[2] / h[1]
    phi1, phi2, phi3 = values
    e21, e32 = phi2 - phi1, phi3 - phi2
    p = observed_order(r21, r32, e21, e32)
    approximate = abs((phi1 - phi2) / phi1) if phi1 else math.inf
    extrapolated = extrapolated_error = gci = None
    oscillatory = e21 * e32 < 0
    conservative = oscillatory or p is None or not ORDER_RANGE[0] <= p <= ORDER_RANGE[1]
    if p is not None and p > 0 and not oscillatory:
        extrapolated = (r21**p * phi1 - phi2) / (r21**p - 1)
        extrapolated_error = abs((extrapolated - phi1) / extrapolated) if extrapolated else None
    if oscillatory:
        gci = CONSERVATIVE_SAFETY_FACTOR * 0.5 * (max(values) - min(values)) / abs(phi1) if phi1 else None
    elif e21 != 0:
        used = min(max(p if p is not None else ORDER_RANGE[0], ORDER_RANGE[0]), ORDER_RANGE[1]) if conservative else p
        factor = CONSERVATIVE_SAFETY_FACTOR if conservative else SAFETY_FACTOR
        gci = factor * approximate / (r21**used - 1)
    elif e32 == 0:
        gci = 0.0
    return GridConvergence(quantity=quantity, cells=cells, h_m=h, r21=r21, r32=r32, values=values,
                           oscillatory=oscillatory, observed_order=p, extrapolated=extrapolated,
                           approximate_error=approximate, extrapolated_error=extrapolated_error,
                           gci_fine=gci, conservative=conservative)
