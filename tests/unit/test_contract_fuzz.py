"""Fuzz of the scene, capture and job contracts (hypothesis): a valid document mutated at random
(values replaced by any JSON-like value, NaN and infinity included; keys dropped or added) is
either valid, and then round-trips through JSON unchanged, or refused with exactly one InputError,
never another exception. Bounded to a few hundred documents per contract (~20 s in all)."""

from __future__ import annotations

import copy
import math
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from roomflow.core.contracts.capture import CaptureManifest
from roomflow.core.contracts.job import StageJob
from roomflow.core.contracts.loading import parse_model
from roomflow.core.contracts.scene import Scene
from roomflow.core.errors import InputError

SHA = "ab" * 32
SCENE = {
    "name": "fuzz room",
    "shell": {"kind": "tiered", "size": [5.0, 6.0, 3.0],
              "tiers": [{"axis": "y", "start": 4.0, "end": 6.0, "floor_z": 0.3}]},
    "patches": [{"id": "s1", "kind": "supply", "centre": [1.5, 1.5], "size": [0.6, 0.6], "velocity": [0, 0, -0.5]},
                {"id": "e1", "kind": "exhaust", "centre": [3.5, 4.5], "size": [0.6, 0.3]}],
    "objects": [{"id": "c1", "category": "chair", "template_id": "chair-four-leg",
                 "pose": {"position": [2.0, 2.0, 0.0], "yaw_deg": 90.0}, "size": [0.5, 0.5, 0.9],
                 "fitness": 0.8, "flags": ["edited"], "provenance": {"source": "fit", "instance_id": 3}},
                {"id": "t1", "category": "table", "procedural": {"top_length": 1.2, "top_width": 0.6, "height": 0.74},
                 "pose": {"position": [2.5, 3.0, 0.0],
                          "matrix": [[1, 0, 0, 2.5], [0, 1, 0, 3.0], [0, 0, 1, 0], [0, 0, 0, 1]]},
                 "size": [1.2, 0.6, 0.74]}],
    "occupants": [{"id": "p1", "posture": "seated", "chair_id": "c1"},
                  {"id": "p2", "posture": "standing", "pose": {"position": [4.0, 1.0, 0.0]}}],
    "monitors": [{"id": "m1", "position": [2.5, 3.0, 1.1]}],
    "configurations": [{"name": "chairs", "object_ids": ["c1"], "occupant_ids": ["p1"]}],
    "metadata": {"capture": "fuzz", "scale": 1.0},
}
CAPTURE = {
    "kind": "synthetic", "width": 64, "height": 32, "fps": 30.0, "video": "video.mp4",
    "frames": [{"index": 0, "image": "frames/frame_0000.jpg", "time_s": 0.0, "centre": [1.0, 1.0, 1.4],
                "world_from_pano": [[1, 0, 0], [0, 1, 0], [0, 0, 1]], "depth": "truth/depth/frame_0000.npy"}],
    "markers": [{"id": 3, "size_m": 0.2, "corners": [[0, 1, 1], [0, 1.2, 1], [0, 1.2, 0.8], [0, 1, 0.8]]}],
    "room_height_m": 3.0,
}
JOB = {
    "job_id": "j1", "run_id": "r1", "stage": "voxeldown",
    "inputs": {"cloud": {"uri": f"file:///store/objects/ab/{SHA}", "sha256": SHA, "size": 15, "name": "cloud.npy",
                         "media_type": "application/vnd.roomflow.cloud+npy"}},
    "params": {"voxel_m": 0.05},
}

json_values = st.recursive(
    st.none() | st.booleans() | st.integers(min_value=-10**20, max_value=10**20)
    | st.floats(allow_nan=True, allow_infinity=True) | st.text(max_size=12)
    | st.sampled_from(["../x", "/etc/passwd", "a\\b", "", "chair", "supply", "tiered", "y", SHA]),
    lambda children: st.lists(children, max_size=4) | st.dictionaries(st.text(max_size=6), children, max_size=3),
    max_leaves=8)


nearby_numbers = (st.floats(min_value=-1.0, max_value=7.0) | st.integers(-2, 8)
                  | st.sampled_from([math.nan, math.inf, -math.inf, 0.0, 1e308, -1e-300]))


def _paths(value: Any, prefix: tuple = ()) -> list[tuple]:
    """Every location in a JSON-like document, the root excluded."""
    found = []
    items = value.items() if isinstance(value, dict) else enumerate(value) if isinstance(value, list) else []
    for key, child in items:
        found.append((*prefix, key))
        found.extend(_paths(child, (*prefix, key)))
    return found


@st.composite
def mutated(draw, base: dict) -> dict:
    document = copy.deepcopy(base)
    for _ in range(draw(st.integers(1, 3))):
        paths = _paths(document)
        if not paths:
            break
        path = draw(st.sampled_from(paths))
        parent = document
        for key in path[:-1]:
            parent = parent[key]
        action = draw(st.sampled_from(["nudge", "nudge", "nudge", "replace", "replace", "drop", "add"]))
        current = parent[path[-1]]
        if action == "nudge" and isinstance(current, (int, float)) and not isinstance(current, bool):
            parent[path[-1]] = draw(nearby_numbers)  # same type, plausible or non-finite value
        elif action == "nudge" and isinstance(current, str):
            parent[path[-1]] = draw(st.sampled_from([current + "x", "../" + current, "/" + current, "", "c1", "t1"]))
        elif action in ("nudge", "replace"):
            parent[path[-1]] = draw(json_values)
        elif action == "drop":
            del parent[path[-1]]
        elif isinstance(parent, dict):
            parent[draw(st.text(max_size=8))] = draw(json_values)
        else:
            parent.append(draw(json_values))
    return document


COUNTS: dict[str, dict[str, int]] = {}


def _check(model, document: dict, name: str) -> None:
    tally = COUNTS.setdefault(name, {"valid": 0, "refused": 0})
    try:
        parsed = parse_model(model, document, f"{name}.json")
    except InputError as error:
        assert error.message.startswith(f"{name}.json"), error.message
        tally["refused"] += 1
        return
    tally["valid"] += 1
    again = model.model_validate_json(parsed.model_dump_json())
    assert again == parsed, "a valid document must round-trip through JSON unchanged"
    assert _finite(parsed.model_dump(mode="python"))


def _finite(value: Any) -> bool:
    if isinstance(value, float):
        return math.isfinite(value)
    if isinstance(value, dict):
        return all(_finite(v) for v in value.values())
    if isinstance(value, (list, tuple)):
        return all(_finite(v) for v in value)
    return True


FUZZ = settings(max_examples=400, deadline=None, derandomize=True, database=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


@pytest.mark.parametrize("model,base,name", [(Scene, SCENE, "scene"), (CaptureManifest, CAPTURE, "capture"),
                                             (StageJob, JOB, "job")])
def test_the_base_documents_are_valid(model, base, name):
    parse_model(model, base, name)


@FUZZ
@given(mutated(SCENE))
def test_fuzz_scene(document):
    _check(Scene, document, "scene")


@FUZZ
@given(mutated(CAPTURE))
def test_fuzz_capture(document):
    _check(CaptureManifest, document, "capture")


@FUZZ
@given(mutated(JOB))
def test_fuzz_job(document):
    _check(StageJob, document, "job")


def test_fuzz_counts():
    """Runs last in this module: every contract saw both outcomes (so the fuzz reaches both branches)."""
    print("fuzz cases:", COUNTS, "total", sum(sum(t.values()) for t in COUNTS.values()))
    for name in ("scene", "capture", "job"):
        if name in COUNTS:
            assert COUNTS[name]["valid"] > 0 and COUNTS[name]["refused"] > 0, COUNTS
