"""One entry point for the CLI, the stage and the benchmark: spec or preset -> capture folder."""

from __future__ import annotations

from pathlib import Path
from typing import Literal

from pydantic import Field

from roomflow.core.contracts.capture import CAPTURE_MANIFEST_NAME, CaptureManifest
from roomflow.core.errors import InputError
from roomflow.core.params import StageParams
from roomflow.core.progress import Progress
from roomflow.synth.capture import render_capture
from roomflow.synth.layout import SynthRoom, build_room
from roomflow.synth.render import CATEGORIES
from roomflow.synth.spec import RoomSpec, load_spec, parse_spec, preset_spec


class SynthParams(StageParams):
    """Parameters of the synth stage (and `roomflow synth`)."""

    preset: str | None = Field(default="tiny", description="built-in room: tiny, classroom-mixed, classroom-chairs, auditorium-tiered")
    spec: dict | None = Field(default=None, description="a RoomSpec as a mapping (wins over preset)")
    seed: int = Field(default=0, description="random seed of the layout jitter, camera path and textures")
    frames: int | None = Field(default=None, ge=0, le=2000, description=(
        "number of 360 frames (default: the spec's); 0: no rendering, only capture.json (no frames) and "
        "truth/scene.json, for benches that need the true scene alone"))
    width: int = Field(default=2048, ge=64, le=8192, description="equirect width in pixels (height = width / 2)")
    video: bool = Field(default=True, description="also write video.mp4")
    random: int | None = Field(default=None, description="draw random room number RANDOM (wins over preset and spec)")
    kind: Literal["classroom", "chairs", "tiered"] = Field(default="classroom", description="kind of random room")
    metres_per_frame: float | None = Field(default=None, gt=0, description=(
        "space the frames this far apart along the walk, metres (wins over frames; random rooms default 0.8)"))


def resolve_spec(params: SynthParams, spec_file: str | Path | None = None) -> RoomSpec:
    if params.random is not None:
        from roomflow.synth.random_rooms import random_spec

        return random_spec(params.random, params.kind)
    if spec_file is not None:
        return load_spec(spec_file)
    if params.spec is not None:
        return parse_spec(params.spec)
    if params.preset is None:
        raise InputError("synth needs a preset or a spec", hint="pass --preset NAME or --spec FILE")
    return preset_spec(params.preset)


def synthesize(params: SynthParams, out_dir: Path, progress: Progress | None = None,
               spec_file: str | Path | None = None) -> tuple[CaptureManifest, dict[str, float]]:
    """Generate the room (validated before any rendering) and render its capture into out_dir."""
    spec = resolve_spec(params, spec_file)
    room = build_room(spec, seed=params.seed)
    frames = spec.frames if params.frames is None else params.frames
    if params.metres_per_frame is not None:
        from roomflow.synth.random_rooms import frames_for

        frames = frames_for(spec.size, spec.path, params.metres_per_frame)
    name = params.preset if spec_file is None and params.spec is None and params.random is None else spec.name
    if frames == 0:
        return write_truth_only(room, out_dir, name, params), {}
    return render_capture(room, spec, out_dir, frames=frames, width=params.width, seed=params.seed,
                          progress=progress, preset=name, video=params.video)


def write_truth_only(room: SynthRoom, out_dir: Path, name: str | None, params: SynthParams) -> CaptureManifest:
    """A capture of zero frames: truth/scene.json and a capture.json listing no frame (markers, height)."""
    (out_dir / "truth").mkdir(parents=True, exist_ok=True)
    (out_dir / "truth" / "scene.json").write_text(room.scene.model_dump_json(indent=1))
    manifest = CaptureManifest(kind="synthetic", preset=name, seed=params.seed, width=params.width,
                               height=params.width // 2, video=None, frames=[], categories=list(CATEGORIES),
                               markers=room.markers, truth_scene="truth/scene.json",
                               room_height_m=room.scene.shell.size[2])
    (out_dir / CAPTURE_MANIFEST_NAME).write_text(manifest.model_dump_json(indent=1))
    return manifest
