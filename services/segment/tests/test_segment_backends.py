"""segment: oracle (truth + corruption), onnx (a colour-threshold model built here), sam3 (stand-in processor)."""

from __future__ import annotations

import sys
import types
from pathlib import Path

import numpy as np
import pytest

from roomflow.core.contracts.cameras import CameraSet
from roomflow.core.contracts.loading import load_model
from roomflow.core.errors import BackendUnavailable, InputError
from roomflow.core.formats.masks import read_index, read_view_labels
from roomflow.testing.boxscene import CATEGORY_COLOURS, build_case, write_views
from roomflow.testing.stages import stage_context
from roomflow.segment.oracle import CorruptionParams, OracleSegmenter
from roomflow.segment.stage import SegmentParams, segment


@pytest.fixture(scope="module")
def case(tmp_path_factory):
    return build_case(tmp_path_factory.mktemp("segment"), frames=4, points_per_frame=2000)


def _iou(a: np.ndarray, b: np.ndarray) -> float:
    return float((a & b).sum() / max(1, (a | b).sum()))


def test_oracle_without_corruption_reproduces_the_truth_masks(case, tmp_path):
    clean = CorruptionParams(miss_rate=0, boundary_px=0, false_blobs_per_view=0, low_score_rate=0, min_area_px=0)
    params = SegmentParams(backend="oracle", corruption=clean)
    out = segment(stage_context("segment", {"cameras": case.cameras, "capture": case.capture}, tmp_path), params)
    cameras = load_model(CameraSet, case.cameras)
    truth = OracleSegmenter(case.capture, clean)
    index = read_index(out["masks"])
    assert set(index.views) == {v.name for v in cameras.views}
    for view in cameras.views[:8]:
        instance, _ = truth.truth_view(view)
        chair_ids = [k + 1 for k, o in enumerate(case.scene.objects) if o.category == "chair"]
        labels = read_view_labels(out["masks"], view.name, "chair")
        assert np.array_equal(labels > 0, np.isin(instance, chair_ids))
        assert len(index.views[view.name].scores.get("chair", [])) == len(np.intersect1d(instance, chair_ids))


def test_oracle_corruption_misses_about_the_set_rate_and_drops_low_scores(case):
    cameras = load_model(CameraSet, case.cameras)
    corrupted = OracleSegmenter(case.capture, CorruptionParams(miss_rate=0.3, false_blobs_per_view=0, low_score_rate=0))
    clean = OracleSegmenter(case.capture, CorruptionParams(miss_rate=0, false_blobs_per_view=0, low_score_rate=0))
    counts = np.array([(len(corrupted.segment(v, None, ["chair", "table"])), len(clean.segment(v, None, ["chair", "table"])))
                       for v in cameras.views])
    kept = counts[:, 0].sum() / counts[:, 1].sum()
    assert 0.55 < kept < 0.85  # 70 % kept, binomial spread over ~100 masks
    scores = [d.score for v in cameras.views for d in clean.segment(v, None, ["chair"])]
    assert min(scores) >= 0.5 and max(scores) <= 1.0
    low = OracleSegmenter(case.capture, CorruptionParams(low_score_rate=1.0, false_blobs_per_view=0))
    assert all(d.score < 0.5 for v in cameras.views[:6] for d in low.segment(v, None, ["chair"]))


def test_oracle_needs_the_capture(case, tmp_path):
    with pytest.raises(InputError, match="capture"):
        segment(stage_context("segment", {"cameras": case.cameras}, tmp_path), SegmentParams(backend="oracle"))


def _colour_model(path: Path, colours_rgb: list[tuple[int, int, int]]) -> None:
    """ONNX graph: mask logit = 0.15 - mean |image - colour[prompt]|, one mask, score 0.9."""
    import onnx
    from onnx import TensorProto, helper

    table = np.array(colours_rgb, dtype=np.float32).reshape(len(colours_rgb), 3, 1, 1) / 255.0
    nodes = [
        helper.make_node("Gather", ["palette", "prompt"], ["colour"], axis=0),  # (1,3,1,1)
        helper.make_node("Sub", ["image", "colour"], ["difference"]),
        helper.make_node("Abs", ["difference"], ["distance"]),
        helper.make_node("ReduceMean", ["distance", "axes"], ["mean"], keepdims=0),  # (1,H,W)
        helper.make_node("Sub", ["threshold", "mean"], ["masks"]),
        helper.make_node("Identity", ["score"], ["scores"]),
    ]
    graph = helper.make_graph(
        nodes, "colour_threshold",
        [helper.make_tensor_value_info("image", TensorProto.FLOAT, [1, 3, "H", "W"]),
         helper.make_tensor_value_info("prompt", TensorProto.INT64, [1])],
        [helper.make_tensor_value_info("masks", TensorProto.FLOAT, [1, "H", "W"]),
         helper.make_tensor_value_info("scores", TensorProto.FLOAT, [1])],
        initializer=[helper.make_tensor("palette", TensorProto.FLOAT, table.shape, table.ravel()),
                     helper.make_tensor("axes", TensorProto.INT64, [1], [1]),
                     helper.make_tensor("threshold", TensorProto.FLOAT, [], [0.15]),
                     helper.make_tensor("score", TensorProto.FLOAT, [1], [0.9])])
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 18)])
    onnx.checker.check_model(model)
    onnx.save(model, str(path))


def test_onnx_backend_segments_the_rendered_views(case, tmp_path):
    cameras = load_model(CameraSet, case.cameras)
    write_views(case.scene, cameras, tmp_path / "views")
    prompts = ["chair", "table"]
    _colour_model(tmp_path / "model.onnx", [CATEGORY_COLOURS[c][::-1] for c in prompts])
    params = SegmentParams(backend="onnx", onnx_model=str(tmp_path / "model.onnx"), onnx_prompts=prompts,
                           categories=prompts)
    out = segment(stage_context("segment", {"cameras": case.cameras, "views": tmp_path / "views"}, tmp_path / "w"),
                  params)
    truth = OracleSegmenter(case.capture, CorruptionParams())
    ious = []
    for view in cameras.views:
        instance, _ = truth.truth_view(view)
        ids = [k + 1 for k, o in enumerate(case.scene.objects) if o.category == "table"]
        expected = np.isin(instance, ids)
        if expected.sum() > 50:
            ious.append(_iou(read_view_labels(out["masks"], view.name, "table") > 0, expected))
    assert len(ious) > 5 and np.median(ious) > 0.9


def test_onnx_backend_without_a_model_names_the_param(case, tmp_path):
    with pytest.raises(BackendUnavailable, match="onnx_model"):
        segment(stage_context("segment", {"cameras": case.cameras, "views": tmp_path}, tmp_path),
                SegmentParams(backend="onnx"))


def test_sam3_without_package_or_checkpoint_names_the_flag(case, tmp_path, monkeypatch):
    with pytest.raises(BackendUnavailable) as caught:
        segment(stage_context("segment", {"cameras": case.cameras, "views": tmp_path}, tmp_path),
                SegmentParams(backend="sam3", sam3_checkpoint=str(tmp_path / "missing.pt")))
    assert "--backend segment=oracle" in str(caught.value) and "sam3_checkpoint" in str(caught.value)


class StandInProcessor:
    """Same interface as sam3's Sam3Processor: set_image -> state; set_text_prompt -> masks (N,1,H,W), scores."""

    def __init__(self) -> None:
        self.prompts: list[str] = []

    def set_image(self, image, state=None):
        return {"size": image.size}

    def set_text_prompt(self, prompt, state):
        self.prompts.append(prompt)
        width, height = state["size"]
        masks = np.zeros((3, 1, height, width), dtype=bool)
        masks[0, 0, :10, :10] = masks[1, 0, 20:30, 20:30] = masks[2, 0, 40:50, 40:50] = True
        return {**state, "masks": masks, "scores": np.array([0.9, 0.49, 0.6], dtype=np.float32)}


def test_sam3_segmenter_keeps_scores_at_or_above_tau_conf(case):
    from roomflow.segment.sam3_backend import Sam3Segmenter

    view = load_model(CameraSet, case.cameras).views[0]
    processor = StandInProcessor()
    detections = Sam3Segmenter(processor, {"table": "big table"}, tau_conf=0.5).segment(
        view, np.zeros((view.height, view.width, 3), np.uint8), ["chair", "table"])
    assert processor.prompts == ["chair", "big table"]
    assert sorted(round(d.score, 2) for d in detections) == [0.6, 0.6, 0.9, 0.9]
    assert all(d.mask.shape == (view.height, view.width) and d.mask.sum() == 100 for d in detections)


def test_sam3_loader_passes_local_checkpoint_bpe_and_device(tmp_path, monkeypatch):
    from roomflow.segment import sam3_backend

    checkpoint = tmp_path / "sam3.pt"
    checkpoint.write_bytes(b"weights")
    bpe = tmp_path / sam3_backend.BPE_NAME
    bpe.write_bytes(b"vocab")
    calls = {}

    class FakeTensor:
        def pin_memory(self):
            raise RuntimeError("no CUDA")

    torch = types.ModuleType("torch")
    torch.Tensor = FakeTensor
    torch.cuda = types.SimpleNamespace(is_available=lambda: False)
    builder = types.ModuleType("sam3.model_builder")
    builder.build_sam3_image_model = lambda bpe_path=None, device="cuda", checkpoint_path=None, load_from_HF=True, \
        eval_mode=True: calls.update(bpe=bpe_path, device=device, checkpoint=checkpoint_path, hf=load_from_HF) or "model"
    processor_module = types.ModuleType("sam3.model.sam3_image_processor")
    processor_module.Sam3Processor = lambda model, device="cuda", confidence_threshold=0.5: \
        calls.update(processor_device=device) or StandInProcessor()
    for name, module in {"torch": torch, "sam3": types.ModuleType("sam3"), "sam3.model": types.ModuleType("sam3.model"),
                         "sam3.model_builder": builder, "sam3.model.sam3_image_processor": processor_module}.items():
        monkeypatch.setitem(sys.modules, name, module)
    monkeypatch.setattr(sam3_backend.importlib.util, "find_spec", lambda name: types.SimpleNamespace(
        submodule_search_locations=None))
    segmenter = sam3_backend.load_sam3(str(checkpoint), None, str(bpe), 0.5, {})
    assert calls == {"bpe": str(bpe), "device": "cpu", "checkpoint": str(checkpoint), "hf": False,
                     "processor_device": "cpu"}
    assert FakeTensor().pin_memory() is not None  # patched to a no-op on CPU
    assert isinstance(segmenter.processor, StandInProcessor)
