"""ONNX segment backend: any exported text-prompted instance segmenter run by onnxruntime (CPU or GPU).

Model signature (what an exporter must produce):

    inputs   image   float32 (1, 3, H, W)   RGB in 0..1 at the view's resolution
             prompt  int64   (1,)           index of the category in ``prompts`` (the model's vocabulary)
    outputs  masks   float32 (N, H, W)      instance mask logits, pixel inside when logit > 0
             scores  float32 (N,)           confidence of each mask, 0..1

N may be 0. The text prompt of each category is fixed at export time (e.g. "chair", "big table");
``prompts`` maps our category names to the model's prompt indices in that order.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from roomflow.core.contracts.cameras import CameraView
from roomflow.core.errors import BackendUnavailable, InputError
from roomflow.segment.detections import Detection


class OnnxSegmenter:
    def __init__(self, model_path: Path, prompts: list[str], providers: list[str] | None = None) -> None:
        import onnxruntime

        model_path = Path(model_path)
        if not model_path.is_file():
            raise BackendUnavailable(f"onnx segment model {model_path} does not exist",
                                     hint="set param onnx_model to an exported model, or --backend segment=oracle")
        available = onnxruntime.get_available_providers()
        chosen = [p for p in (providers or ["CUDAExecutionProvider", "CPUExecutionProvider"]) if p in available]
        self.session = onnxruntime.InferenceSession(str(model_path), providers=chosen or available)
        names_in = {i.name for i in self.session.get_inputs()}
        names_out = {o.name for o in self.session.get_outputs()}
        if not {"image", "prompt"} <= names_in or not {"masks", "scores"} <= names_out:
            raise InputError(f"onnx model {model_path} has inputs {sorted(names_in)} and outputs {sorted(names_out)}",
                             hint="export with inputs image, prompt and outputs masks, scores (see onnx_backend)")
        self.prompts = list(prompts)

    def segment(self, view: CameraView, image: np.ndarray | None, categories: list[str]) -> list[Detection]:
        if image is None:
            raise InputError(f"onnx segmenter: no image for view {view.name}", hint="give the segment input 'views'")
        tensor = np.ascontiguousarray(image.transpose(2, 0, 1)[None].astype(np.float32) / 255.0)
        detections = []
        for category in categories:
            if category not in self.prompts:
                continue
            prompt = np.array([self.prompts.index(category)], dtype=np.int64)
            masks, scores = self.session.run(["masks", "scores"], {"image": tensor, "prompt": prompt})
            for logits, score in zip(np.asarray(masks), np.asarray(scores).reshape(-1)):
                mask = logits > 0
                if mask.any():
                    detections.append(Detection(category, mask, float(score)))
        return detections
