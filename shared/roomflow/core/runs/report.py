"""report.html and report.json for a `roomflow run`: what ran with which backend, reconstruction
accuracy against truth, pictures, and the ventilation metrics table."""

from __future__ import annotations

import html
import json
import logging
import shutil
from pathlib import Path
from typing import Any

from roomflow.core.contracts.metrics import MetricsReport
from roomflow.core.headline import HEADLINE_STYLE, headline_html, headlines
from roomflow.core.runs.config import RunConfig
from roomflow.core.runner import RunManifest

log = logging.getLogger("roomflow.workflow")


def _output(manifest: RunManifest | None, step: str, name: str):
    if manifest is None:
        return None
    try:
        return manifest.output(step, name)
    except KeyError:
        return None


def _fmt(value: Any) -> str:
    if value is None:
        return "-"
    if isinstance(value, float):
        return f"{value:.4g}"
    if isinstance(value, (list, tuple)) and all(isinstance(v, (int, float)) for v in value) and len(value) <= 4:
        return ", ".join(_fmt(v) for v in value)
    if isinstance(value, (dict, list)):
        return html.escape(json.dumps(value)[:200])
    return html.escape(str(value))


def _table(rows: list[dict[str, Any]], columns: list[str] | None = None) -> str:
    if not rows:
        return "<p>-</p>"
    columns = columns or list(dict.fromkeys(key for row in rows for key in row))
    head = "".join(f"<th>{html.escape(c)}</th>" for c in columns)
    body = "".join("<tr>" + "".join(f"<td>{_fmt(row.get(c))}</td>" for c in columns) + "</tr>" for row in rows)
    return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def _flat(figures: dict[str, Any], limit: int = 6) -> str:
    scalars = [(k, v) for k, v in figures.items() if isinstance(v, (int, float, str)) and not isinstance(v, bool)]
    return "; ".join(f"{k}={_fmt(v)}" for k, v in scalars[:limit])


def collect(store, manifest: RunManifest | None, out: Path) -> dict[str, Any]:
    """Copy what a person looks at into OUT and read the JSON documents for the report."""
    files = out / "report_files"
    files.mkdir(parents=True, exist_ok=True)
    found: dict[str, Any] = {"pictures": []}
    for step, name, target in [("fit", "scene", "scene.json"), ("evaluate", "evaluation", "evaluation.json"),
                               ("metrics", "metrics", "metrics.json")]:
        ref = _output(manifest, step, name)
        if ref is not None:
            store.materialize(ref, out / target)
            found[name] = json.loads((out / target).read_text())
    plots = _output(manifest, "metrics", "plots")
    if plots is not None:
        folder = store.materialize(plots, files / "cfd")
        found["pictures"] += [(f"report_files/cfd/{p.relative_to(folder).as_posix()}", p.stem.replace("_", " "))
                              for p in sorted(folder.rglob("*.png"))]
    metrics_html = _output(manifest, "metrics", "report")
    if metrics_html is not None:
        store.materialize(metrics_html, files / "cfd_report.html")
        found["cfd_report"] = "report_files/cfd_report.html"
    return found


def _make_pictures(store, manifest: RunManifest, found: dict[str, Any], out: Path) -> None:
    from roomflow.core.contracts.scene import Scene
    from roomflow.core.formats.cloud import open_cloud
    from roomflow.core.runs.pictures import frame_jpeg, top_view_png

    files = out / "report_files"
    pictures = []
    capture = manifest.given.get("capture")
    if capture is not None:
        members = store.tree_members(capture)
        frames = sorted(path for path in members if path.startswith("frames/") and path.endswith((".jpg", ".png")))
        if frames:
            local = store.materialize(members[frames[len(frames) // 2]], files / "source_frame" / Path(frames[0]).name)
            frame_jpeg(local, files / "frame.jpg")
            pictures.append(("report_files/frame.jpg", "a 360 frame of the capture (equirectangular)"))
    cloud_ref = _output(manifest, "nerf", "cloud")
    scene = Scene.model_validate(found["scene"]) if "scene" in found else None
    if cloud_ref is not None or scene is not None:
        cloud = open_cloud(store.materialize(cloud_ref, files / "cloud.npy")) if cloud_ref is not None else None
        top_view_png(cloud, scene, files / "plan.png")
        pictures.append(("report_files/plan.png", "dense cloud with fitted objects, from above"))
        (files / "cloud.npy").unlink(missing_ok=True)
    found["pictures"] = pictures + found["pictures"]


def write_report(store, manifest: RunManifest | None, summary, config: RunConfig, out: Path) -> Path:
    """Write OUT/report.json and OUT/report.html (also for a partial run)."""
    found = collect(store, manifest, out)
    if manifest is not None:
        try:
            _make_pictures(store, manifest, found, out)
        except Exception as error:  # noqa: BLE001 - a picture must not hide the results
            log.warning("report pictures failed: %s", error)
    document = {
        "summary": summary.model_dump(mode="json"),
        "backends": config.resolved_backends(),
        "configurations": config.configurations,
        "evaluation": found.get("evaluation"),
        "metrics": found.get("metrics"),
        "pictures": [path for path, _ in found["pictures"]],
    }
    (out / "report.json").write_text(json.dumps(document, indent=1, default=str))
    shutil.rmtree(out / "report_files" / "source_frame", ignore_errors=True)
    (out / "report.html").write_text(render_html(document, found))
    return out / "report.html"


def _evaluation_rows(evaluation: dict[str, Any] | None) -> list[dict[str, Any]]:
    """One row per category and per vent kind, from an EvaluationReport."""
    if not evaluation:
        return []
    rows = []
    for group in ("categories", "patches"):
        for name, score in (evaluation.get(group) or {}).items():
            rows.append({
                "what": name if group == "categories" else f"{name} vent",
                "true": score["true_count"], "found": score["pred_count"], "count error": score["count_error"],
                "precision": score["precision"], "recall": score["recall"],
                "centre median (cm)": score["centre_error_cm"].get("median"),
                "centre p95 (cm)": score["centre_error_cm"].get("p95"),
                "yaw median (deg)": (score.get("yaw_error_deg") or {}).get("median"),
                "yaw p95 (deg)": (score.get("yaw_error_deg") or {}).get("p95"),
                "size median (cm)": (score.get("size_error_cm") or {}).get("median"),
            })
    return rows


def _shell_rows(evaluation: dict[str, Any] | None) -> list[dict[str, Any]]:
    shell = (evaluation or {}).get("shell")
    if not shell:
        return []
    return [{"shell": "Lx, Ly, H (m)", "true": shell["true_size"], "reconstructed": shell["pred_size"],
             "error (%)": shell["error_pct"], "volume error (%)": shell["volume_error_pct"],
             "tiers true / found": f"{shell['tiers_true']} / {shell['tiers_pred']}"}]


def _seconds(value: float) -> str:
    """Wall seconds to the digits that mean something: 0.1 s below 100 s, whole seconds above."""
    return f"{value:.1f}" if value < 100 else f"{value:.0f}"


def _stage_seconds(stage: dict[str, Any]) -> str:
    """A stage's seconds; a cached one shows the seconds it took when it ran, marked cached."""
    if stage["cached"]:
        original = stage.get("original_seconds")
        return "cached" if original is None else f"{_seconds(original)} (cached)"
    return _seconds(stage["wall_seconds"])


def _percent_change(fraction: float | None) -> str | None:
    return None if fraction is None else f"{fraction * 100:+.1f} %"


def _headline(metrics: dict[str, Any] | None) -> str:
    """The per-configuration headline (t50, mean age, ACH, ACE, flow, marks) first in the report."""
    if not metrics:
        return ""
    try:
        report = MetricsReport.model_validate(metrics)
    except ValueError as error:
        return f"<p class='bad'>metrics.json could not be read for the headline: {html.escape(str(error)[:200])}</p>"
    return "<h2>Headline</h2>" + headline_html(headlines(report), report.baseline_configuration)


def _metrics_rows(metrics: dict[str, Any] | None) -> list[dict[str, Any]]:
    """The what-if table of a MetricsReport: one row per configuration x monitor (and volume average)."""
    if not metrics:
        return []
    rows = []
    for row in metrics.get("what_if") or []:
        configuration = (metrics.get("configurations") or {}).get(row["configuration"], {})
        rows.append({
            "configuration": row["configuration"], "monitor": row["monitor_id"],
            "t50 (s)": row["t50_s"], "t80 (s)": row["t80_s"], "t90 (s)": row["t90_s"], "AUC (s)": row["auc_s"],
            "C*(T)": row["c_star_end"], "mean age (s)": row["mean_age_s"], "ACH (1/h)": row["air_changes_per_hour"],
            "t50 vs baseline": _percent_change(row.get("t50_change_vs_baseline")),
            "cells": configuration.get("cells"),
            "mass balance": "closes" if (configuration.get("mass_balance") or {}).get("closes") else "FAILS",
        })
    return rows


STYLE = """body{font-family:system-ui,sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;color:#222}
table{border-collapse:collapse;margin:.5em 0 1.5em;font-size:.9em}td,th{border:1px solid #ccc;padding:.25em .5em;text-align:right}
th{background:#f3f3f3}td:first-child,th:first-child{text-align:left}figure{display:inline-block;margin:.5em;max-width:100%}
img{max-width:100%;border:1px solid #ddd}.bad{color:#b00}.note{color:#555;font-size:.9em}"""


def render_html(document: dict[str, Any], found: dict[str, Any]) -> str:
    summary = document["summary"]
    stage_rows = [{"stage": s["step"], "backend": s["backend"] or "-", "seconds": _stage_seconds(s),
                   "cached": "yes" if s["cached"] else "", "ok": "ok" if s["ok"] else "FAILED",
                   "figures": _flat(s["figures"])} for s in summary["stages"]]
    served = sum(s.get("original_seconds") or 0.0 for s in summary["stages"] if s["cached"])
    parts = [f"<!doctype html><html><head><meta charset='utf-8'><title>roomflow report</title><style>{STYLE}{HEADLINE_STYLE}</style></head><body>",
             "<h1>roomflow ventilation report</h1>", _headline(document.get("metrics")),
             f"<p>capture <code>{html.escape(summary['capture'])}</code>, run <code>{summary['run_id']}</code>, "
             f"{summary['total_seconds']:.0f} s in total"
             + (f" ({served:.0f} s of stage time served from the cache; cached stages show the time they took "
                "when they ran)" if served else "") + ".</p>"]
    if summary.get("error"):
        parts.append(f"<p class='bad'><b>stopped:</b> {html.escape(summary['error'])}</p>")
    backends = ", ".join(f"{k}: <b>{html.escape(v)}</b>" for k, v in document["backends"].items())
    parts.append(f"<h2>What ran</h2><p>backends: {backends}. "
                 "<span class='note'>segment 'oracle' reads the synthetic capture's truth labels (with a corruption "
                 "model), because no segmentation weights can be downloaded here.</span></p>")
    parts.append(_table(stage_rows, ["stage", "backend", "seconds", "cached", "ok", "figures"]))
    parts.append("<h2>Reconstruction accuracy against the truth</h2>")
    evaluation_rows = _evaluation_rows(document.get("evaluation"))
    parts.append(_table(evaluation_rows) if evaluation_rows else "<p>no truth scene in this capture.</p>")
    if document.get("evaluation"):
        parts.append(_table(_shell_rows(document["evaluation"])))
        parts.append(f"<p class='note'>objects matched to the truth per category (Hungarian assignment on centre "
                     f"distance, gate {document['evaluation'].get('gate_m')} m); yaw modulo each template's symmetry.</p>")
    parts.append("<h2>Ventilation metrics</h2>")
    metric_rows = _metrics_rows(document.get("metrics"))
    parts.append(_table(metric_rows) if metric_rows else "<p>no CFD results in this run.</p>")
    for failure in (document.get("metrics") or {}).get("failures") or []:
        parts.append(f"<p class='bad'>{html.escape(failure)}</p>")
    if found.get("cfd_report"):
        parts.append(f"<p><a href='{found['cfd_report']}'>detailed CFD report</a></p>")
    parts.append("<h2>Check and edit the scene</h2><p>Fix the reconstruction and try what-if layouts (occupancy, "
                 f"standing people) in the browser editor, then simulate them: <code>roomflow edit "
                 f"{html.escape(summary['out'])}</code> prints a local link to open (with its access token). "
                 "It edits <a href='scene.json'>scene.json</a> and keeps every saved revision.</p>")
    parts.append("<h2>Pictures</h2>")
    for path, caption in found["pictures"]:
        parts.append(f"<figure><img src='{html.escape(path)}' alt='{html.escape(caption)}'><figcaption>{html.escape(caption)}</figcaption></figure>")
    parts.append("</body></html>")
    return "\n".join(parts)
