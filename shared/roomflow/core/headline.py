"""The engineer's headline of a metrics report: one row per configuration, first in every report.

t50 (first monitor and room average), room mean age of air, ACH, air change efficiency and the
imposed / design supply flow, to 3 significant figures with units, the change against the
baseline configuration in %, and the marks an engineer checks before reading a number:
converged, flow check, mass balance, grid convergence index (or that none was computed).
"""

from __future__ import annotations

import math

from pydantic import BaseModel, Field

from roomflow.core.contracts.metrics import ConfigurationMetrics, MetricsReport


def sig3(value: float | None, unit: str = "") -> str:
    """``value`` to 3 significant figures (no exponent for 1e-3 .. 1e6) with its unit; '-' for None."""
    if value is None or not math.isfinite(value):
        return "-"
    if value == 0:
        text = "0"
    else:
        digits = 2 - math.floor(math.log10(abs(value)))
        text = f"{round(value, digits):.{max(0, digits)}f}"
    return f"{text} {unit}".rstrip()


def percent(value: float | None) -> str:
    """A signed change in %, 3 significant figures at most one decimal ('-' for None)."""
    return "-" if value is None else f"{100 * value:+.1f} %"


class Mark(BaseModel):
    """A check shown beside the numbers: ok True (green), False (red), None (not computed, grey)."""

    name: str
    ok: bool | None
    text: str


class Headline(BaseModel):
    configuration: str
    figures: dict[str, str] = Field(description="label -> value with unit, 3 significant figures")
    changes: dict[str, str] = Field(description="label -> change against the baseline, %")
    marks: list[Mark]

    @property
    def trustworthy(self) -> bool:
        return all(mark.ok is not False for mark in self.marks)


def _change(value: float | None, base: float | None) -> float | None:
    return value / base - 1 if value is not None and base else None


def _values(run: ConfigurationMetrics) -> dict[str, float | None]:
    first = run.monitors[0] if run.monitors else None
    return {
        f"t50 at {first.monitor_id}" if first else "t50 at a monitor": first.t50_s if first else None,
        "t50 room average": run.volume_average.t50_s,
        "mean age of air": run.room_mean_age_s,
        "ACH": run.air_changes_per_hour,
        "air change efficiency": run.air_change_efficiency,
    }


_UNITS = {"ACH": "1/h", "air change efficiency": ""}


def _marks(run: ConfigurationMetrics) -> list[Mark]:
    record = run.convergence
    if record is None:
        converged = Mark(name="converged", ok=None, text="no convergence record")
    elif record.converged:
        converged = Mark(name="converged", ok=True, text=f"converged in {record.iterations} iterations")
    elif record.verdict == "time-averaged":
        held = max(record.average_monitor_change.values(), default=0.0)
        converged = Mark(name="converged", ok=True, text=(
            f"time-averaged over {record.averaged_iterations} iterations (steady SIMPLE did not settle; the mean "
            f"monitor speed of the window's halves agree within {100 * held:.2g} %, limit "
            f"{100 * (record.average_monitor_change_limit or 0):g} %)"))
    else:
        converged = Mark(name="converged", ok=False, text=f"NOT CONVERGED ({record.reason})")
    if run.flow_ok is None:
        flow = Mark(name="flow check", ok=None, text="no design flow")
    else:
        supplies = [v for v in run.vents if v.kind == "supply"]
        area = [v for v in run.vents if v.area_difference is not None and abs(v.area_difference) > 0.2]
        text = ("flow within 1 % of design" if run.flow_ok else "FLOW OFF DESIGN") + \
            (f" ({len(area)} of {len(run.vents)} vents meshed >20 % off their area)" if area else "")
        flow = Mark(name="flow check", ok=run.flow_ok, text=text if supplies else "no supply record")
    balance = Mark(name="mass balance", ok=run.mass_balance.closes,
                   text=f"mass balance {100 * run.mass_balance.closure_error:+.2f} %")
    gci = run.gci_t50
    grid = Mark(name="GCI", ok=None if gci is None else gci <= 0.05,
                text="GCI: none computed for this mesh" if gci is None else f"GCI on t50 {100 * gci:.1f} %")
    return [converged, flow, balance, grid]


def headlines(report: MetricsReport) -> list[Headline]:
    """One headline per configuration, the baseline first (changes against it)."""
    base = report.configurations.get(report.baseline_configuration or "")
    base_values = _values(base) if base is not None else {}
    rows = []
    for name, run in report.configurations.items():
        values = _values(run)
        figures = {label: sig3(value, _UNITS.get(label, "s")) for label, value in values.items()}
        design = run.design_supply_flow_m3s
        figures["supply flow (imposed / design)"] = (f"{sig3(1000 * run.supply_flow_m3s)} / "
                                                     f"{sig3(1000 * design) if design else '-'} L/s")
        figures["physics"] = run.physics
        changes = {label: percent(_change(value, base_values.get(_same_label(label, base_values))))
                   for label, value in values.items()} if name != report.baseline_configuration else {}
        rows.append(Headline(configuration=name, figures=figures, changes=changes, marks=_marks(run)))
    return rows


def _same_label(label: str, base_values: dict[str, float | None]) -> str:
    """The baseline's label for ``label`` (the first monitor may differ only by id)."""
    if label in base_values or not label.startswith("t50 at "):
        return label
    return next((k for k in base_values if k.startswith("t50 at ")), label)


HEADLINE_STYLE = (".headline td{vertical-align:top}.headline .chg{display:block;color:#555;font-size:.8em}"
                  ".mark{display:inline-block;margin:1px 4px 1px 0;padding:0 4px;border-radius:3px;font-size:.85em}"
                  ".mark-ok{background:#dfd;color:#060}.mark-bad{background:#fdd;color:#b00;font-weight:bold}"
                  ".mark-none{background:#eee;color:#555}tr.untrusted td:first-child{color:#b00;font-weight:bold}")


def headline_html(rows: list[Headline], baseline: str | None) -> str:
    """The headline table (HTML fragment; style in :data:`HEADLINE_STYLE`): red marks and a red
    configuration name where a check failed."""
    import html

    if not rows:
        return "<p>no CFD results in this run.</p>"
    labels = list(rows[0].figures)
    head = "".join(f"<th>{html.escape(label)}</th>" for label in ["configuration", *labels, "checks"])
    body = []
    for row in rows:
        cells = []
        for label in labels:
            change = row.changes.get(label)
            extra = f"<span class='chg'>{html.escape(change)} vs {html.escape(str(baseline))}</span>" if change else ""
            cells.append(f"<td>{html.escape(row.figures.get(label, '-'))}{extra}</td>")
        marks = "".join(
            f"<span class='mark mark-{'none' if m.ok is None else 'ok' if m.ok else 'bad'}'>{html.escape(m.text)}</span>"
            for m in row.marks)
        css = "" if row.trustworthy else " class='untrusted'"
        body.append(f"<tr{css}><td>{html.escape(row.configuration)}</td>{''.join(cells)}<td>{marks}</td></tr>")
    return f"<table class='headline' id='headline'><tr>{head}</tr>{''.join(body)}</table>"
