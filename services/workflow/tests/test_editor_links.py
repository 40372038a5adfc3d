"""`roomflow run`'s report.html and `make demo` point the user at the browser editor (`roomflow edit OUT`)."""

from __future__ import annotations

import pytest


def test_report_links_the_editor_command() -> None:
    html = pytest.importorskip("roomflow.core.runs.report")
    document = {"summary": {"stages": [], "capture": "cap", "run_id": "r1", "total_seconds": 1.0, "out": "demo-out",
                            "error": None}, "backends": {}, "evaluation": None, "metrics": None}
    page = html.render_html(document, {"pictures": []})
    assert "<code>roomflow edit demo-out</code>" in page and "href='scene.json'" in page


def test_demo_ends_with_the_editor_command(monkeypatch, capsys, tmp_path) -> None:
    demo = pytest.importorskip("roomflow.workflow.demo")
    import argparse

    monkeypatch.setattr(demo, "render_capture", lambda *args, **kwargs: tmp_path)
    run = pytest.importorskip("roomflow.workflow.run")
    monkeypatch.setattr(run, "run_capture", lambda *args, **kwargs: (None, None))
    monkeypatch.setattr(run, "print_summary", lambda summary: None)
    demo.run_demo(argparse.Namespace(out=str(tmp_path / "demo-out"), preset="tiny", frames=2, width=64))
    assert capsys.readouterr().out.rstrip().splitlines()[-1].endswith(f"roomflow edit {tmp_path / 'demo-out'}")
