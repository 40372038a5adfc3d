"""roomflow.core.occupancy: the one seated-mannequin placement (editor slider and pipeline)."""

from __future__ import annotations

import numpy as np
import pytest

from roomflow.core.errors import InputError
from roomflow.core.occupancy import OCCUPANCY_FLAG, apply_occupancy, choose_chairs, seated_count
from roomflow.editor.sample import sample_scene


def seated_chairs(scene, configuration: str) -> set[str]:
    return {o.chair_id for o in scene.occupants_in(configuration) if o.posture == "seated"}


def test_same_seed_same_people_other_seed_other_people() -> None:
    scene = sample_scene(rows=3, columns=3)  # 18 chairs
    first = apply_occupancy(scene, "furnished", 0.5, seed=11)
    again = apply_occupancy(scene, "furnished", 0.5, seed=11)
    assert first == again
    assert len(seated_chairs(first, "furnished")) == 9
    others = [seated_chairs(apply_occupancy(scene, "furnished", 0.5, seed=s), "furnished") for s in range(12, 16)]
    assert any(chosen != seated_chairs(first, "furnished") for chosen in others)


def test_a_larger_share_keeps_the_people_of_a_smaller_one() -> None:
    scene = sample_scene(rows=3, columns=3)
    previous: set[str] = set()
    for share in (0.0, 0.25, 0.5, 0.75, 1.0):
        chosen = seated_chairs(apply_occupancy(scene, "furnished", share, seed=3), "furnished")
        assert previous <= chosen and len(chosen) == seated_count(18, share)
        previous = chosen
    assert len(previous) == 18


def test_rounding_and_bounds() -> None:
    assert [seated_count(5, s) for s in (0.0, 0.1, 0.5, 0.99, 1.0)] == [0, 1, 3, 5, 5]
    with pytest.raises(InputError):
        seated_count(5, 1.2)
    with pytest.raises(InputError):
        choose_chairs(["a", "b"], 3, np.random.default_rng(0))
    assert choose_chairs(["a", "b", "c"], 3, np.random.default_rng(0)) == ["a", "b", "c"]  # order kept


def test_only_the_configuration_changes_and_unused_mannequins_go() -> None:
    scene = sample_scene()
    seated = apply_occupancy(scene, "furnished", 1.0, seed=0)
    assert len(seated.occupants_in("furnished")) == 8 and not seated.occupants_in("chairs")
    assert all(OCCUPANCY_FLAG in o.flags for o in seated.occupants)
    assert seated.metadata["occupancy"]["furnished"] == {"share": 1.0, "seed": 0}
    shared = apply_occupancy(seated, "chairs", 0.25, seed=0)  # seed 0 again: the same ranking, a subset
    assert seated_chairs(shared, "chairs") <= seated_chairs(shared, "furnished")
    emptied = apply_occupancy(apply_occupancy(shared, "furnished", 0.0, seed=0), "chairs", 0.0, seed=0)
    assert emptied.occupants == []  # nothing uses them any more

