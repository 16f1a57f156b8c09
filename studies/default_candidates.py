"""Candidates for a finer default `sphjet run` (issue 20): wall time against the Hasson & Peck
deviation at 5 d, measured back to back.

    python3 -m studies.default_candidates [--reuse-only]

Runs `impinging-jets` (``studies.runner``: the run and its post-processing, as a user runs
the main job) with today's defaults and with each candidate's overrides, one after the other,
into out/default-candidates/<name>. For each it records the command's wall time, the run's
own `wall_seconds`, and the mean |relative deviation| from Hasson & Peck over |φ| ≤ 30° at
5 d over the default window (the last 40 % of the run) and over the windows [0.6 T, T] for
shorter T, which show how much the measure moves with the window alone. Writes
docs/reports/jets/default_candidates.json (under --reuse-only a run whose folder is gone is
taken from it); the section "A finer default: candidates" of docs/reports/jets.md
(``python3 -m studies.jets_page``) is :func:`render`.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from . import runner
from .jets_common import measured_by, JETS, ROOT, fmt, hp_error, machine, stored, window_deviation

OUT_JSON = JETS / "default_candidates.json"
#: A fresh run's command wall time, kept in its folder (a reused run keeps its first).
WALL_FILE = "study-wall.json"
# The bound: at least as accurate as the 0.2 mm full-domain run (5 d deviation 0.139).
TARGET = 0.14
# (name, overrides); every ratio is against "previous_default", measured back to back with the rest.
# Before issue 20 the scene's defaults were the full domain at 0.3 mm with the 30 d outflow, to
# 20 ms; since, the yz quarter at 0.2 mm with the 10 d outflow, to 12 ms (cases/impinging-jets.toml).
PREVIOUS_DEFAULT = {"dx": 0.0003, "symmetry": "none", "outflow_radius": 0.06, "t_end": 0.02}
QUARTER = {"symmetry": "yz", "outflow_radius": 0.02}
CANDIDATES = [
    ("previous_default", PREVIOUS_DEFAULT),
    ("default", {}),
    ("yz_dx0.225mm_10d_12ms", {"dx": 0.000225, **QUARTER, "t_end": 0.012}),
    ("yz_dx0.2mm_10d_16ms", {"dx": 0.0002, **QUARTER, "t_end": 0.016}),
]
# Ends of the shorter windows [0.6 T, T] (s); the run's own t_end (20 ms) is the default window.
WINDOW_ENDS = [0.010, 0.012, 0.014, 0.016]


def measure(name, overrides, runs_dir, reuse_only, recorded=None):
    """One candidate's record; under ``reuse_only`` a run whose folder is gone is taken from
    ``recorded``, else "not run"."""
    out = Path(runs_dir) / name
    t0 = time.perf_counter()
    s, cmd = runner.run_one("impinging-jets", name, overrides, runs_dir, reuse_only=reuse_only)
    if s is None:
        return (recorded or {}).get(name) if reuse_only and name in (recorded or {}) else {"name": name, "overrides": overrides, "status": "not run"}
    if not (out / WALL_FILE).exists():
        (out / WALL_FILE).write_text(json.dumps({"command_wall_seconds": time.perf_counter() - t0}))
    if s["status"] != "completed":
        return {"name": name, "overrides": overrides, "status": s["status"]}
    t_end = float(s["time"])
    return {
        "name": name,
        "overrides": overrides,
        "status": s["status"],
        "command": cmd,
        "command_wall_seconds": json.loads((out / WALL_FILE).read_text())["command_wall_seconds"],
        "wall_seconds": s["wall_seconds"],
        "n_steps": s["n_steps"],
        "n_particles_final": s["n_particles"],
        "t_end": t_end,
        "hp_dev_5d": hp_error(s, 5),
        "hp_dev_5d_by_window_end_ms": {f"{1e3 * t:g}": window_deviation(out, t) for t in WINDOW_ENDS if t < t_end - 1e-12},
    }


def render(res, when) -> list[str]:
    """The docs/reports/jets.md section for docs/reports/jets/default_candidates.json, measured
    at ``when``."""
    runs = res["runs"]
    base = next((r for r in runs if r["name"] == "previous_default" and "wall_seconds" in r), None)
    ends = [f"{1e3 * t:g}" for t in res["window_ends"]]
    L = [
        "## A finer default: candidates",
        "",
        measured_by("default_candidates", OUT_JSON, when) + ",",
        f"on {res['machine']['cpus']} CPUs ({res['machine']['processor']}), 2 threads, the candidates back to back on an",
        "otherwise idle machine. Each is `sphjet run impinging-jets` with the overrides listed (4.7 m/s); the",
        "command's wall time includes the post-processing a user waits for. `previous_default` is the scene's",
        "defaults before issue 20 (the full domain at Δx = 0.3 mm, the 30 d outflow, 20 ms), `default` today's",
        "(the yz quarter at 0.2 mm, the 10 d outflow, 12 ms). The issue asks for a default at least as accurate as",
        f"the Δx = 0.2 mm full-domain run (mean Hasson & Peck deviation at 5 d ≤ {TARGET}) in no more wall time than",
        "the previous default. One run's deviation moves by a few hundredths from run to run: the accuracy is",
        "decided on ensembles (next section); the columns here are single runs, over the last 40 % of each run",
        "and over shorter windows [0.6 T, T].",
        "",
        "| candidate | overrides | particles at end | steps | run wall (s) | command wall (s) | run wall / previous default | command wall / previous default | 5 d dev. (last 40 %) | "
        + " | ".join(f"T = {e} ms" for e in ends)
        + " |",
        "|---|---|---|---|---|---|---|---|---|" + "---|" * len(ends),
    ]
    for r in runs:
        ov = ", ".join(f"{k}={v}" for k, v in r["overrides"].items()) or "(the scene's defaults)"
        if "wall_seconds" not in r:
            L.append(f"| {r['name']} | {ov} | {r['status']} |" + " |" * (6 + len(ends)))
            continue
        ratio = r["wall_seconds"] / base["wall_seconds"] if base else float("nan")
        cratio = r["command_wall_seconds"] / base["command_wall_seconds"] if base else float("nan")
        win = " | ".join(fmt(r["hp_dev_5d_by_window_end_ms"].get(e), ".3f") for e in ends)
        L.append(
            f"| {r['name']} | {ov} | {r['n_particles_final']} | {r['n_steps']} | {r['wall_seconds']:.1f} | "
            f"{r['command_wall_seconds']:.1f} | {ratio:.2f} | {cratio:.2f} | {r['hp_dev_5d']:.3f} | {win} |"
        )
    L.append("")
    return L


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs-dir", default=str(ROOT / "out" / "default-candidates"))
    ap.add_argument("--reuse-only", action="store_true")
    a = ap.parse_args(argv)
    recorded = stored(OUT_JSON)
    host = machine()
    runs = [measure(name, ov, a.runs_dir, a.reuse_only, recorded) for name, ov in CANDIDATES]
    res = {"runs": runs, "window_ends": WINDOW_ENDS, "target": TARGET, "machine": {"cpus": host["cpus"], "processor": host["processor"]}}
    OUT_JSON.write_text(json.dumps(res, indent=1))
    print(f"wrote {OUT_JSON}; the page: python3 -m studies.jets_page")


if __name__ == "__main__":
    main()
