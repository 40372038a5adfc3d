"""SAM 3 segment backend (facebookresearch/sam3), text prompts per category.

Needs the ``sam3`` package, torch and a local checkpoint (weights are never downloaded:
``load_from_HF=False``). Three known problems of the package are handled here:

- device: parts of the package hard-code ``device="cuda"``; the builder and processor get the
  device explicitly when their signature takes it, ``sam3.device_utils.DEVICE`` (where present)
  is overridden, and on CPU ``torch.Tensor.cuda`` is redirected to ``.to("cpu")``;
- ``pin_memory`` fails without CUDA: on CPU it is made a no-op;
- the BPE vocabulary ``bpe_simple_vocab_16e6.txt.gz`` is missing from the wheel: the same file
  shipped by open_clip_torch is passed as ``bpe_path`` (or param ``sam3_bpe``).

:class:`Sam3Segmenter` only needs an object with the processor interface
(``set_image(image) -> state``, ``set_text_prompt(prompt=..., state=...) -> state`` with
``masks`` (N, 1, H, W) and ``scores`` (N,)), so it runs against a stand-in in tests.
"""

from __future__ import annotations

import importlib.util
import inspect
import logging
from pathlib import Path
from typing import Any

import numpy as np

from roomflow.core.contracts.cameras import CameraView
from roomflow.core.errors import BackendUnavailable
from roomflow.segment.detections import Detection

log = logging.getLogger("roomflow.segment.sam3")
BPE_NAME = "bpe_simple_vocab_16e6.txt.gz"
UNAVAILABLE_HINT = "run with --backend segment=oracle (synthetic) or segment=onnx, or install sam3 + torch " \
                   "and set param sam3_checkpoint to a local sam3.pt on a GPU node (docker/segment)"


def _to_numpy(value: Any) -> np.ndarray:
    if hasattr(value, "detach"):
        value = value.detach()
    if hasattr(value, "float") and getattr(value, "dtype", None) is not None and "bfloat16" in str(value.dtype):
        value = value.float()
    if hasattr(value, "cpu"):
        value = value.cpu()
    if hasattr(value, "numpy"):
        value = value.numpy()
    return np.asarray(value)


class Sam3Segmenter:
    """Text-prompted masks from a Sam3Processor-like object; keeps masks with score >= tau_conf."""

    def __init__(self, processor: Any, prompts: dict[str, str], tau_conf: float = 0.5) -> None:
        self.processor = processor
        self.prompts = prompts
        self.tau_conf = tau_conf

    def segment(self, view: CameraView, image: np.ndarray | None, categories: list[str]) -> list[Detection]:
        from PIL import Image

        state = self.processor.set_image(Image.fromarray(image))
        detections = []
        for category in categories:
            output = self.processor.set_text_prompt(prompt=self.prompts.get(category, category), state=state)
            masks, scores = _to_numpy(output["masks"]), _to_numpy(output["scores"]).reshape(-1)
            masks = masks.reshape(len(scores), *masks.shape[-2:]) if len(scores) else masks
            for mask, score in zip(masks, scores):
                mask = mask > 0.5 if mask.dtype != bool else mask
                if score >= self.tau_conf and mask.any():
                    detections.append(Detection(category, mask.astype(bool), float(score)))
        return detections


def find_bpe(explicit: str | None = None) -> Path:
    """The CLIP BPE vocabulary: the param, else sam3's assets, else open_clip's copy."""
    candidates = [Path(explicit)] if explicit else []
    for package in ("sam3", "open_clip"):
        spec = importlib.util.find_spec(package)
        if spec and spec.submodule_search_locations:
            root = Path(list(spec.submodule_search_locations)[0])
            candidates += [root / BPE_NAME, root / "assets" / BPE_NAME, root.parent / "assets" / BPE_NAME]
    for candidate in candidates:
        if candidate.is_file():
            return candidate
    raise BackendUnavailable(f"sam3: BPE vocabulary {BPE_NAME} not found (sam3 wheels lack it)",
                             hint="pip install open_clip_torch (ships the same file) or set param sam3_bpe")


def _call_with_supported(function, **kwargs):
    """Call with the keyword arguments the function's signature accepts."""
    try:
        parameters = inspect.signature(function).parameters
    except (TypeError, ValueError):
        return function(**kwargs)
    if any(p.kind == p.VAR_KEYWORD for p in parameters.values()):
        return function(**kwargs)
    return function(**{k: v for k, v in kwargs.items() if k in parameters})


def _patch_for_device(torch: Any, device: str) -> None:
    """Work around sam3's hard-coded CUDA use when running elsewhere."""
    try:
        import sam3.device_utils as device_utils  # newer versions centralise the device here

        device_utils.DEVICE = device
    except ImportError:
        pass
    if device.startswith("cuda"):
        return
    torch.Tensor.pin_memory = lambda self, *args, **kwargs: self
    torch.Tensor.cuda = lambda self, *args, **kwargs: self.to(device)


def load_sam3(checkpoint: str | None, device: str | None, bpe: str | None, tau_conf: float,
              prompts: dict[str, str]) -> Sam3Segmenter:
    """Build the SAM 3 image model from a local checkpoint; BackendUnavailable when it cannot run here."""
    if importlib.util.find_spec("torch") is None or importlib.util.find_spec("sam3") is None:
        raise BackendUnavailable("segment backend sam3: the sam3 package and torch are not installed here",
                                 hint=UNAVAILABLE_HINT)
    if not checkpoint or not Path(checkpoint).is_file():
        raise BackendUnavailable(f"segment backend sam3: checkpoint {checkpoint!r} not found "
                                 "(param sam3_checkpoint; weights cannot be downloaded)", hint=UNAVAILABLE_HINT)
    import torch
    from sam3.model.sam3_image_processor import Sam3Processor
    from sam3.model_builder import build_sam3_image_model

    device = device or ("cuda" if torch.cuda.is_available() else "cpu")
    _patch_for_device(torch, device)
    bpe_path = find_bpe(bpe)
    log.info("sam3: checkpoint %s on %s, bpe %s", checkpoint, device, bpe_path)
    model = _call_with_supported(build_sam3_image_model, bpe_path=str(bpe_path), device=device,
                                 checkpoint_path=str(checkpoint), load_from_HF=False, eval_mode=True)
    if hasattr(model, "to"):
        model = model.to(device)
    processor = _call_with_supported(Sam3Processor, model=model, device=device, confidence_threshold=tau_conf)
    return Sam3Segmenter(processor, prompts, tau_conf)
