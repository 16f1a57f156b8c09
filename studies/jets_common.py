"""What the jets studies share: the scene's constants, the pins that keep old records the same
runs, one run of `impinging-jets` made (or reused) and measured into a record, and the
measures read off a record. Imported by every jets study; imports none of them."""

from __future__ import annotations

import json
import math
import os
import platform
import shutil
from pathlib import Path

import numpy as np

from sphjet.analysis import jets

from . import runner
from .header import cpu_model

ROOT = Path(__file__).resolve().parent.parent
JETS = ROOT / "docs" / "reports" / "jets"
RUNS = ROOT / "out" / "jets-report"
D = 0.002
PAPER_DX = 0.00015
RADII_D = (3, 4, 5, 6, 8)

# The scene's defaults before issue 20 (the full domain at 0.3 mm with the 30 d outflow), which the
# studies' records were made with. They are pinned where a study does not set them.
PRE_ISSUE_20 = {"dx": 0.0003, "symmetry": "none", "outflow_radius": 0.06}


def pinned(overrides: dict) -> dict:
    """``overrides`` with PRE_ISSUE_20's keys that it does not set."""
    return {**overrides, **{k: v for k, v in PRE_ISSUE_20.items() if k not in overrides}}


def machine() -> dict:
    return {"cpus": os.cpu_count(), "platform": platform.platform(), "processor": cpu_model()}


def where(res: dict) -> str:
    """The machine a record names, in words."""
    m = res.get("machine") or {}
    cpu = m.get("processor") or m.get("platform") or "an unnamed CPU"
    return f"{m.get('cpus', '?')} CPUs, {cpu}"


def by_name(*records) -> dict:
    """The run records found in these (lists of records, or dicts holding such lists), by name."""
    found = {}
    for r in records:
        if isinstance(r, dict) and "name" in r and "overrides" in r:
            found[r["name"]] = r
        elif isinstance(r, dict):
            found.update(by_name(*r.values()))
        elif isinstance(r, list):
            found.update(by_name(*r))
    return found


def stored(path: Path) -> dict:
    """The run records of a study's JSON record, by name ({} without one)."""
    return by_name(json.loads(path.read_text())) if path.exists() else {}


def not_run(name, command, overrides, t_end) -> dict:
    keys = ("time", "n_steps", "n_particles_final", "wall_seconds", "particle_steps_per_second", "threads", "max_density_deviation", "mass_balance", "mass_held")
    return {"name": name, "command": command, "overrides": overrides, "t_end": t_end, "status": "not run", **dict.fromkeys(keys)}


def run(name, runs_dir, overrides, t_end, window, *, reuse_only=False, recorded=None):
    """One `impinging-jets` run (``overrides`` pinned, to ``t_end``) into ``runs_dir/name``,
    measured over ``window``: its record. Under ``reuse_only`` a run whose folder is not there
    is taken from ``recorded`` (a study's stored records by name), else reported "not run"."""
    from sphjet.post import post_process

    out = Path(runs_dir) / name
    ov = {**pinned(overrides), "t_end": t_end}
    summary, command = runner.run_one("impinging-jets", name, ov, runs_dir, reuse_only=reuse_only)
    if summary is None:
        if reuse_only and recorded and name in recorded:
            return recorded[name]
        return not_run(name, command, overrides, t_end)
    if summary.get("status") == "completed" and (not (out / "views.png").exists() or "jets" not in summary):
        post_process(out)
        summary = runner.summary(out)
    diag = summary.get("diagnostics", {})
    rec = {
        "name": name,
        "command": command,
        "overrides": overrides,
        "t_end": t_end,
        "status": summary.get("status", "no summary"),
        "time": summary.get("time"),
        "n_steps": summary.get("n_steps"),
        "n_particles_final": summary.get("n_particles"),
        "wall_seconds": summary.get("wall_seconds"),
        "particle_steps_per_second": summary.get("particle_steps_per_second"),
        "threads": summary.get("threads"),
        "max_density_deviation": diag.get("max_density_deviation"),
        "mass_balance": diag.get("mass_balance"),
        "mass_held": diag.get("mass_held"),
    }
    if summary.get("status") == "completed":
        rec["jets"] = jets.analyse(out, window=window)
        JETS.mkdir(parents=True, exist_ok=True)
        shutil.copy(out / "views.png", JETS / f"{name}.png")
        rec["picture"] = f"jets/{name}.png"
    return rec


def at_radius(rec, rd):
    for e in rec.get("jets", {}).get("radii", []):
        if abs(e["radius_over_d"] - rd) < 1e-6:
            return e
    return None


def hp_error(rec, rd=5):
    """Mean |relative deviation| from Hasson & Peck over |φ| ≤ 30° at r = rd·d."""
    e = at_radius(rec, rd)
    if e is None:
        return float("nan")
    phi = np.radians(e["phi_deg"])
    sel = np.abs(phi) <= math.radians(30)
    return float(np.mean(np.abs(np.array(e["h_r_over_Rj2"])[sel] / np.array(e["hasson_peck"])[sel] - 1)))


def fmt(x, spec=".3g"):
    return "n/a" if x is None or (isinstance(x, float) and not math.isfinite(x)) else format(x, spec)


def measures(rec):
    """Every jets diagnostic the comparisons cover, as one flat dict (None where missing)."""
    j = rec.get("jets", {})
    m = {}
    for rd in RADII_D:
        m[f"hp_mean_dev_{rd}d"] = hp_error(rec, rd)
        e = at_radius(rec, rd) or {}
        m[f"outflux_over_inflow_{rd}d"] = e.get("outflux_over_inflow")
    e5 = at_radius(rec, 5) or {}
    m["sheet_speed_over_V"] = j.get("sheet_speed_over_jet_speed")
    m["spray_sheet_view_deg_5d"] = e5.get("spray", {}).get("sheet_view_deg")
    m["spray_edge_view_deg_5d"] = e5.get("spray", {}).get("edge_view_deg")
    m["normal_vs_y_deg"] = j.get("sheet_normal_angle_to_y_deg")
    m["breakup_distance_mm"] = None if j.get("breakup_distance") is None else 1e3 * j["breakup_distance"]
    return {k: (None if v is None or (isinstance(v, float) and not math.isfinite(v)) else float(v)) for k, v in m.items()}


def window_deviation(out: Path, t_end: float) -> float:
    """The 5 d Hasson & Peck deviation of the run in ``out`` over the window [0.6 T, T]."""
    return hp_error({"jets": jets.analyse(out, window=(0.6 * t_end, t_end))}, 5)


def label(symmetry: str) -> str:
    return {"none": "full", "z": "z half", "yz": "yz quarter"}[symmetry]


def study_overrides(dx, speed, symmetry="none", **extra) -> dict:
    """The overrides of a study's run: Δx, the jet speed, the domain when not the full one."""
    ov = {"dx": dx, "jet_speed": speed}
    if symmetry != "none":
        ov["symmetry"] = symmetry
    return {**ov, **extra}


def measured_by(study: str, record: Path, when: str) -> str:
    """The opening words of a study's section: its command, when its record was measured, the record."""
    return f"Measured by `python3 -m studies.{study}` at commit {when} (raw results in `{record.relative_to(ROOT)}`)"
