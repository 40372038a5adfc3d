"""The ``synth`` stage: a synthetic 360 capture with ground truth (roomflow.core.contracts.capture).

Output ``capture`` (a folder, TREE artifact): capture.json (CaptureManifest: per-frame truth
centre and world_from_pano, markers with their true corners, categories), frames/frame_NNNN.jpg
(equirect, 2:1), video.mp4 (every frame once, at CaptureManifest.fps: the walk timed at 0.5 m/s, so
ingest's metres_per_frame with its default walking speed finds the frames' spacing), truth/scene.json (the true Scene with the paper's configurations),
truth/depth/*.npy (float32 m along the ray), truth/labels/*.npz ('instance' int32, 'category' uint8).

Conventions other stages rely on: supply diffusers are 0.60 x 0.60 m squares and exhausts
0.60 x 0.30 m rectangles (VentPatch.size); doors and windows are wall texture patches listed in
scene.metadata['openings']; occupants are in the truth scene but drawn only when the spec's
occupants.rendered is true (the paper added mannequins in the editor). Params: SynthParams.
"""

from __future__ import annotations

from collections import Counter
from pathlib import Path

from roomflow.core.stages import StageContext, stage
from roomflow.synth.generate import SynthParams, synthesize


@stage("synth", version="2", params=SynthParams, inputs={},
       outputs={"capture": "capture folder (TREE): capture.json, frames/, video.mp4, truth/"})
def synth(ctx: StageContext, params: SynthParams) -> dict[str, Path]:
    """Render a synthetic room capture (equirect frames, video, true scene, depth, labels)."""
    out = ctx.output_path("capture")
    manifest, timings = synthesize(params, out, progress=ctx.progress)
    scene_text = (out / "truth" / "scene.json").read_text()
    from roomflow.core.contracts.scene import Scene

    scene = Scene.model_validate_json(scene_text)
    ctx.figures.update({f"objects_{k}": v for k, v in Counter(o.category for o in scene.objects).items()})
    ctx.figures.update(frames=len(manifest.frames), width=manifest.width, markers=len(manifest.markers),
                       patches=len(scene.patches), **{k: round(v, 3) for k, v in timings.items()})
    return {"capture": out}
