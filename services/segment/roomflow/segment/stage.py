"""The segment stage: text-prompted 2D instance masks per view (METHOD.md step 5).

Inputs: ``cameras`` (camera set JSON), ``views`` (folder of the pinhole images named by
CameraView.image; not needed by the oracle), optional ``capture`` (synthetic capture folder, for
the oracle). Output ``masks``: a mask set folder (roomflow.core.formats.masks: index.json + one npz
of uint16 label images per view), holding only masks with score >= tau_conf.
"""

from __future__ import annotations

from pathlib import Path
from typing import Literal

import cv2
import numpy as np
from pydantic import Field

from roomflow.core.contracts.cameras import CameraSet
from roomflow.core.contracts.loading import load_model
from roomflow.core.errors import InputError
from roomflow.core.formats.masks import MaskIndex, write_index
from roomflow.segment.detections import Segmenter, write_detections
from roomflow.segment.oracle import CorruptionParams
from roomflow.core.params import StageParams
from roomflow.core.stages import StageContext, stage

DEFAULT_PROMPTS = {"chair": "chair", "table": "big table", "vent": "ceiling air diffuser", "person": "person"}


class SegmentParams(StageParams):
    backend: Literal["sam3", "onnx", "oracle"] = Field(default="oracle", description=(
        "oracle (synthetic captures: truth labels through the corruption model; runs anywhere) | sam3 (GPU + checkpoint) | onnx"))
    categories: list[str] = Field(default_factory=lambda: ["chair", "table", "vent", "person"])
    prompts: dict[str, str] = Field(default_factory=lambda: dict(DEFAULT_PROMPTS),
                                    description="text prompt per category (sam3)")
    tau_conf: float = Field(default=0.5, ge=0, le=1, description="keep masks with score >= tau_conf")
    sam3_checkpoint: str | None = Field(default=None, description="local path of the SAM 3 checkpoint (sam3.pt)")
    sam3_bpe: str | None = Field(default=None, description="path of bpe_simple_vocab_16e6.txt.gz (default: open_clip's)")
    device: str | None = Field(default=None, description="torch device for sam3 (default cuda when available)")
    onnx_model: str | None = Field(default=None, description="path of the exported .onnx model (onnx backend)")
    onnx_prompts: list[str] | None = Field(default=None,
                                           description="category of each prompt index of the onnx model (default: categories)")
    corruption: CorruptionParams = Field(default_factory=CorruptionParams, description="oracle error model")


def make_segmenter(params: SegmentParams, ctx: StageContext) -> Segmenter:
    if params.backend == "oracle":
        from roomflow.segment.oracle import OracleSegmenter

        if not ctx.has_input("capture"):
            raise InputError("segment backend oracle needs the input 'capture' (a synthetic capture folder)",
                             hint="pass --in capture=<capture dir>, or choose --backend segment=sam3/onnx")
        return OracleSegmenter(ctx.inputs["capture"], params.corruption)
    if params.backend == "onnx":
        from roomflow.segment.onnx_backend import OnnxSegmenter

        if not params.onnx_model:
            from roomflow.core.errors import BackendUnavailable

            raise BackendUnavailable("segment backend onnx needs param onnx_model (an exported .onnx file)",
                                     hint="pass --param onnx_model=<path> (roomflow stage) or params: {segment: {onnx_model: <path>}} (run config)")
        return OnnxSegmenter(Path(params.onnx_model), params.onnx_prompts or params.categories)
    from roomflow.segment.sam3_backend import load_sam3

    return load_sam3(params.sam3_checkpoint, params.device, params.sam3_bpe, params.tau_conf, params.prompts)


def read_view_image(views_dir: Path, name: str) -> np.ndarray:
    """RGB uint8 image of a view."""
    path = views_dir / name
    image = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if image is None:
        raise InputError(f"segment: cannot read view image {path}", hint="the views folder must hold every CameraView.image")
    return cv2.cvtColor(image, cv2.COLOR_BGR2RGB)


@stage("segment", version="2", params=SegmentParams, resources="gpu",
       inputs={"cameras": "camera set JSON", "views": "folder of pinhole view images",
               "capture": "synthetic capture folder (oracle backend)"},
       optional_inputs=("views", "capture"),
       outputs={"masks": "mask set folder: index.json + <view>.npz uint16 label images per category"})
def segment(ctx: StageContext, params: SegmentParams) -> dict[str, Path]:
    """Text-prompted instance masks per view and category (sam3 | onnx | oracle)."""
    cameras = load_model(CameraSet, ctx.inputs["cameras"])
    if not params.categories:
        raise InputError("segment: params.categories is empty", hint="name at least one category, e.g. chair")
    segmenter = make_segmenter(params, ctx)
    needs_images = params.backend != "oracle"
    if needs_images and not ctx.has_input("views"):
        raise InputError(f"segment backend {params.backend} needs the input 'views' (pinhole images)",
                         hint="pass the views folder the sfm stage wrote")
    out = ctx.output_path("masks")
    partial = out.with_name("masks.partial")
    index = MaskIndex(categories=list(params.categories), backend=params.backend, score_threshold=params.tau_conf,
                      views={})
    kept = {category: 0 for category in params.categories}
    for view in ctx.progress.track(cameras.views, desc="views"):
        image = read_view_image(Path(ctx.inputs["views"]), view.image) if needs_images else None
        if image is not None and image.shape[:2] != (view.height, view.width):
            raise InputError(f"segment: image of {view.name} is {image.shape[1]}x{image.shape[0]}, camera says "
                             f"{view.width}x{view.height}", hint="use the views written with this camera set")
        detections = segmenter.segment(view, image, params.categories)
        view_masks = write_detections(partial, view, detections, params.categories, params.tau_conf)
        index.views[view.name] = view_masks
        for category, scores in view_masks.scores.items():
            kept[category] += len(scores)
    write_index(partial, index)
    partial.replace(out)
    ctx.figures.update({f"masks_{category}": count for category, count in kept.items()})
    ctx.figures["views"] = len(cameras.views)
    return {"masks": out}
