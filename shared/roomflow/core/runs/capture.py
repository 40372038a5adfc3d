"""A capture into the store: the given inputs of a run (``capture`` tree, ``truth`` for a synth capture)."""

from __future__ import annotations

import shutil
from pathlib import Path

from roomflow.core.contracts.artifact import ArtifactRef
from roomflow.core.contracts.capture import VIDEO_SUFFIXES
from roomflow.core.errors import InputError
from roomflow.core.store.base import ArtifactStore


def check_capture(capture: Path) -> None:
    """InputError unless ``capture`` is a folder or a video file (nothing is written)."""
    capture = Path(capture)
    if capture.is_dir() or (capture.is_file() and capture.suffix.lower() in VIDEO_SUFFIXES):
        return
    hint = "pass a 360 video, a folder of equirect frames, or a `roomflow synth` output folder"
    if not capture.exists():
        raise InputError(f"capture {capture} does not exist", hint=hint)
    raise InputError(f"capture {capture} is neither a folder nor a video ({', '.join(sorted(VIDEO_SUFFIXES))})",
                     hint=hint)


def stage_capture(capture: Path, staging: Path) -> Path:
    """A capture folder for the store: a folder as is, a single video wrapped in a folder."""
    capture = Path(capture)
    check_capture(capture)
    if capture.is_dir():
        return capture
    staging.mkdir(parents=True, exist_ok=True)
    target = staging / f"video{capture.suffix.lower()}"
    if target.exists():
        target.unlink()
    try:
        target.hardlink_to(capture)
    except OSError:
        shutil.copyfile(capture, target)
    return staging


def store_capture(capture: Path, store: ArtifactStore, staging: Path) -> dict[str, ArtifactRef]:
    """Put a capture (folder or video) into ``store``: the run's given inputs, ``capture`` and, for a
    synthetic capture, ``truth`` (its truth/scene.json)."""
    capture_ref = store.put_tree(stage_capture(capture, staging), name="capture")
    given: dict[str, ArtifactRef] = {"capture": capture_ref}
    members = store.tree_members(capture_ref)
    if "truth/scene.json" in members:
        given["truth"] = members["truth/scene.json"]
    return given
