"""Seated mannequins on a share of a configuration's chairs: the ONE placement implementation.

Used by the editor (the occupancy slider, ``POST /api/occupancy``) and by the pipeline (the synth
stage's seated occupants), so the same seed gives the same people everywhere.

Determinism: the chairs of a configuration (in scene order) are ranked by one random permutation
drawn from ``numpy.random.default_rng(seed)``; a share s seats the first ``round(s * chairs)`` of
that ranking. A larger share therefore keeps every person of a smaller one (moving the slider adds
or removes people, it never reshuffles them).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from roomflow.core.contracts.scene import Category, Occupant, Scene

#: flag of the seated occupants this module created (they are removed again when no configuration uses them)
OCCUPANCY_FLAG = "occupancy"


def seated_count(chairs: int, share: float) -> int:
    """Number of seated people for a share 0..1 of ``chairs`` (half up: 50 % of 5 chairs seats 3)."""
    if not 0.0 <= share <= 1.0 or not math.isfinite(share):
        from roomflow.core.errors import InputError

        raise InputError(f"occupancy share {share} is not between 0 and 1", hint="give a fraction, e.g. 0.5 for 50 %")
    return min(chairs, int(math.floor(share * chairs + 0.5)))


def choose_chairs(chair_ids: Sequence[str], count: int, rng: np.random.Generator) -> list[str]:
    """``count`` chairs of ``chair_ids`` ranked first by one permutation drawn from ``rng``, in the given order."""
    if count > len(chair_ids):
        from roomflow.core.errors import InputError

        raise InputError(f"{count} seated occupants but only {len(chair_ids)} chairs", hint="seat fewer people")
    ranking = rng.permutation(len(chair_ids))[:count]
    return [chair_ids[index] for index in sorted(ranking)]


def seated_occupant_id(chair_id: str) -> str:
    """The id of the occupancy mannequin on a chair (one per chair, shared by configurations)."""
    return f"seated-{chair_id}"


def apply_occupancy(scene: Scene, configuration: str, share: float, seed: int) -> Scene:
    """A copy of ``scene`` whose configuration seats people on ``share`` of its chairs (seeded).

    The configuration's previous seated occupants leave it (standing ones stay); a chair that already
    carries a seated occupant keeps that one, others get ``seated-<chair id>`` flagged ``occupancy``.
    Occupancy mannequins no configuration uses any more are dropped. The choice is recorded in
    ``metadata['occupancy'][configuration] = {'share', 'seed'}``.
    """
    config = scene.configuration(configuration)
    chairs = [o.id for o in scene.objects_in(configuration) if o.category == Category.CHAIR]
    chosen = choose_chairs(chairs, seated_count(len(chairs), share), np.random.default_rng(seed))
    by_id = {o.id: o for o in scene.occupants}
    seated_on = {o.chair_id: o for o in scene.occupants if o.posture == "seated" and o.chair_id}
    kept = [i for i in config.occupant_ids if i in by_id and by_id[i].posture != "seated"]
    occupants = list(scene.occupants)
    for chair_id in chosen:
        occupant = seated_on.get(chair_id)
        if occupant is None:
            occupant = Occupant(id=seated_occupant_id(chair_id), posture="seated", chair_id=chair_id,
                                flags=[OCCUPANCY_FLAG])
            occupants.append(occupant)
        kept.append(occupant.id)
    configurations = [c.model_copy(update={"occupant_ids": kept}) if c.name == configuration else c
                      for c in scene.configurations]
    used = {i for c in configurations for i in c.occupant_ids}
    occupants = [o for o in occupants if o.id in used or OCCUPANCY_FLAG not in o.flags]
    metadata = dict(scene.metadata)
    metadata["occupancy"] = {**metadata.get("occupancy", {}), configuration: {"share": share, "seed": seed}}
    return Scene.model_validate({**scene.model_dump(), "occupants": [o.model_dump() for o in occupants],
                                 "configurations": [c.model_dump() for c in configurations], "metadata": metadata})
