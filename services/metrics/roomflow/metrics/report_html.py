"""A short self-contained HTML report of the CFD runs (plots embedded as base64 PNG)."""

from __future__ import annotations

import base64
import html
from pathlib import Path

from roomflow.core.contracts.metrics import MetricsReport
from roomflow.core.headline import HEADLINE_STYLE, headline_html, headlines


def _fmt(value: float | None, digits: int = 1) -> str:
    return "-" if value is None else f"{value:.{digits}f}"


def _image(path: Path) -> str:
    data = base64.b64encode(path.read_bytes()).decode()
    return f'<figure><img alt="{html.escape(path.stem)}" src="data:image/png;base64,{data}"><figcaption>{html.escape(path.stem)}</figcaption></figure>'


def render_report(report: MetricsReport, plots: list[Path]) -> str:
    """The what-if table, ventilation figures, mass-balance check and the plots, as one HTML page."""
    parts = ["<!doctype html><html><head><meta charset='utf-8'><title>roomflow CFD report</title><style>",
             "body{font-family:sans-serif;max-width:1100px;margin:2em auto}table{border-collapse:collapse}"
             "td,th{border:1px solid #bbb;padding:3px 8px;text-align:right}th{background:#eee}"
             ".fail{background:#fdd;color:#900;font-weight:bold}.ok{color:#070}img{max-width:100%}"
             "figure{display:inline-block;width:48%;margin:0.5%}" + HEADLINE_STYLE + "</style></head><body>",
             "<h1>Ventilation: contaminant clearance</h1>", "<h2>Headline</h2>",
             headline_html(headlines(report), report.baseline_configuration)]
    if report.failures:
        parts.append("<div class='fail'><p>PROBLEMS:</p><ul>" +
                     "".join(f"<li>{html.escape(f)}</li>" for f in report.failures) + "</ul></div>")
    parts.append("<h2>What-if table</h2><p>C* = C/C0 after a uniform release; t50 interpolated, t80/t90 first "
                 f"sampled time below 0.2/0.1; '-' = not reached. Baseline: {html.escape(str(report.baseline_configuration))}."
                 "</p><table id='what-if'><tr><th>configuration</th><th>monitor</th><th>t50 (s)</th>"
                 "<th>t80 (s)</th><th>t90 (s)</th><th>AUC (s)</th><th>C*(T)</th><th>mean age (s)</th>"
                 "<th>ACH (1/h)</th><th>t50 vs baseline</th></tr>")
    for row in report.what_if:
        change = "-" if row.t50_change_vs_baseline is None else f"{100 * row.t50_change_vs_baseline:+.1f}%"
        parts.append(f"<tr><td>{html.escape(row.configuration)}</td><td>{html.escape(row.monitor_id)}</td>"
                     f"<td>{_fmt(row.t50_s)}</td><td>{_fmt(row.t80_s)}</td><td>{_fmt(row.t90_s)}</td>"
                     f"<td>{_fmt(row.auc_s)}</td><td>{_fmt(row.c_star_end, 3)}</td><td>{_fmt(row.mean_age_s)}</td>"
                     f"<td>{_fmt(row.air_changes_per_hour, 2)}</td><td>{change}</td></tr>")
    parts.append("</table><h2>Ventilation figures and mass balance</h2><table id='mass-balance'><tr>"
                 "<th>configuration</th><th>cells</th><th>V (m³)</th><th>Q (m³/s)</th><th>τn (s)</th>"
                 "<th>ln2·τn (s)</th><th>volume t50 / ln2·τn</th><th>room mean age (s)</th><th>air change eff.</th><th>CRE</th>"
                 "<th>removed (m³)</th><th>outflow (m³)</th><th>closure</th></tr>")
    for name, run in report.configurations.items():
        balance = run.mass_balance
        css = "ok" if balance.closes else "fail"
        verdict = "closes" if balance.closes else "FAILS"
        mixing = run.volume_average.t50_s / run.well_mixed_t50_s if run.volume_average.t50_s else None
        parts.append(f"<tr><td>{html.escape(name)}</td><td>{run.cells or '-'}</td><td>{run.volume_m3:.2f}</td>"
                     f"<td>{run.supply_flow_m3s:.4f}</td><td>{run.nominal_time_constant_s:.1f}</td>"
                     f"<td>{run.well_mixed_t50_s:.1f}</td><td>{_fmt(mixing, 3)}</td><td>{_fmt(run.room_mean_age_s)}</td>"
                     f"<td>{_fmt(run.air_change_efficiency, 3)}</td>"
                     f"<td>{_fmt(run.contaminant_removal_effectiveness, 3)}</td>"
                     f"<td>{balance.removed_from_volume_m3:.4g}</td><td>{balance.outlet_outflow_m3:.4g}</td>"
                     f"<td class='{css}'>{100 * balance.closure_error:+.3f}% {verdict}</td></tr>")
    parts.append(f"</table><p>Mean ages: {html.escape(report.tail_method)}. Closure tolerance "
                 f"{100 * next(iter(report.configurations.values())).mass_balance.tolerance:.1f}% of "
                 "V(&lt;C&gt;(0) − &lt;C&gt;(T)). CRE = ∫C_outlet dt / ∫&lt;C&gt; dt, C_outlet = outlet flux / Q.</p>")
    warnings = [(name, w) for name, run in report.configurations.items() for w in run.warnings]
    if warnings:
        parts.append("<h3>Warnings</h3><ul>" + "".join(
            f"<li>{html.escape(n)}: {html.escape(w)}</li>" for n, w in warnings) + "</ul>")
    parts.append("<h2>Plots</h2>" + "".join(_image(p) for p in plots) + "</body></html>")
    return "".join(parts)
