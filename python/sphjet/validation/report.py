"""report.md of a ``sphjet validate`` run, written into its --out folder: one row per case
(its measure, the error at the finest resolution run, the bound, the verdict, the figures)
and the stability figures when the matrix ran. The repository's own page,
docs/reports/validation.md, is written by the laboratory (``python3 -m studies.validation_page``)."""

from __future__ import annotations

import os
from pathlib import Path

REPORT = "report.md"


def _cell(text) -> str:
    return str(text).replace("|", "\\|")


def report_lines(summaries: dict, plots: dict, info: dict) -> list[str]:
    """The lines of report.md for a run's case summaries, figure names and info."""
    m = info.get("machine", {})
    lines = [
        "# sphjet validate",
        "",
        f"`{info.get('command', 'sphjet validate')}` on {m.get('cpu', '?')}, {m.get('cores', '?')} cores, {m.get('threads', '?')} threads"
        + (f", {info['total_wall_seconds']:.0f} s" if info.get("total_wall_seconds") is not None else "")
        + ". Errors at the finest resolution run; the records are results.json, the figures beside this file.",
        "",
        "| case | measure | finest resolution | error | bound | verdict | figures |",
        "|---|---|---|---|---|---|---|",
    ]
    for name, s in summaries.items():
        verdict = "met" if s["bound_met_at_finest"] else "NOT met"
        figures = ", ".join(plots.get(name, []))
        lines.append(
            f"| {name} | {_cell(s['error_name'])} | {s['resolutions'][-1]} | {s['finest_error']:.3g} | ≤ {s['bound']:g} | {verdict} | {figures} |"
        )
    if plots.get("stability"):
        lines += ["", "Stability matrix (stability.json; the paper's claims in claims.json after a full run): figures " + ", ".join(plots["stability"]) + "."]
    return lines


def write_report(out: Path, summaries: dict, plots: dict, info: dict) -> Path:
    """OUT/report.md, written whole or not at all; returns its path."""
    path = Path(out) / REPORT
    tmp = path.with_name(f".{REPORT}.tmp")
    tmp.write_text("\n".join(report_lines(summaries, plots, info)) + "\n")
    os.replace(tmp, path)
    return path
