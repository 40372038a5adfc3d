"""The ``synth`` stage: a synthetic 360 capture with ground truth (roomflow.contracts.capture)."""

from __future__ import annotations

from collections import Counter
from pathlib import Path

from roomflow.stages import StageContext, stage
from roomflow.synth.generate import SynthParams, synthesize


@stage("synth", version="1", params=SynthParams, inputs={},
       outputs={"capture": "capture folder (TREE): capture.json, frames/, video.mp4, truth/"})
def synth(ctx: StageContext, params: SynthParams) -> dict[str, Path]:
    """Render a synthetic room capture (equirect frames, video, true scene, depth, labels)."""
    out = ctx.output_path("capture")
    manifest, timings = synthesize(params, out, progress=ctx.progress)
    scene_text = (out / "truth" / "scene.json").read_text()
    from roomflow.contracts.scene import Scene

    scene = Scene.model_validate_json(scene_text)
    ctx.figures.update({f"objects_{k}": v for k, v in Counter(o.category for o in scene.objects).items()})
    ctx.figures.update(frames=len(manifest.frames), width=manifest.width, markers=len(manifest.markers),
                       patches=len(scene.patches), **{k: round(v, 3) for k, v in timings.items()})
    return {"capture": out}
