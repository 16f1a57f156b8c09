"""Post-processing of a run's output folder, the one step after the run driver (src/run.rs)
that lives in Python: ``sphjet run`` (the console script) and ``Simulation.run(out=...)`` both
call ``post_process``, so both leave the same folder. For runs with flux probes (the
impinging jets): the sheet diagnostics (``summary.json`` gains a ``jets`` section), the spray
(a ``spray`` section, ``drops.npy`` and ``spray.png``, ``sphjet.analysis.spray.analyse_run``;
for a scene with a Weber number also a ``closed_sheet`` section), the two
views as ``views.png`` and their animation over the run's frames as ``views.gif``. The frames
are read once (``sphjet.io.read_frames``) and handed to each of these."""

from __future__ import annotations

import json
import os
import sys
import tomllib
from pathlib import Path

import numpy as np

from .atomic import atomic_write


def post_process(out_dir: str | os.PathLike) -> None:
    """Post-process a run's folder: the jets diagnostics when it has probe crossings."""
    out_dir = Path(out_dir)
    if (out_dir / "crossings.npy").exists():
        _post_process_jets(out_dir)


def _spray(out_dir: Path, jets_result: dict, summary: dict, frames: list) -> tuple[dict, dict | None]:
    """The spray section (``sphjet.analysis.spray.analyse_run``, in the fitted sheet plane),
    drops.npy and spray.png, written atomically, and for a scene with a Weber number the
    closed-sheet section (``analyse_closed_sheet``: the sheet's outline against Taylor's rim).
    ``frames``: the run's (time, mesh) pairs. A failure is reported in the section, not
    raised, so the jets diagnostics stay."""
    from .analysis import jets, spray
    from .plots import spray_figure

    closed = None
    try:
        centre = np.zeros(3)
        normal = jets_result.get("sheet_normal", [0.0, 1.0, 0.0])
        plane = jets.plane_from_normal(centre, normal)
        section, rows = spray.analyse_run(out_dir, plane=plane, frames=frames)
        atomic_write(out_dir / "drops.npy", lambda tmp: np.save(tmp, rows))
        section["file"] = "drops.npy"
        taylor = None
        if "weber" in tomllib.loads((out_dir / "scene.toml").read_text()):
            closed = spray.analyse_closed_sheet(out_dir, frames=frames)
            phi = np.radians(np.linspace(-90.0, 90.0, 181))
            taylor = (phi, closed["jet_radius"] * jets.taylor_rim(phi, closed["weber"], np.radians(closed["half_angle_deg"])))
        title = f"{summary['scene']}, dx = {section['dx'] * 1e3:g} mm"
        spray_figure(section, rows, frames[-1][1], plane, out_dir / "spray.png", title=title, taylor=taylor)
        section["picture"] = "spray.png"
    except Exception as e:  # reported in summary.json and on stderr
        print(f"sphjet: spray diagnostics failed: {type(e).__name__}: {e}", file=sys.stderr)
        return {"error": f"{type(e).__name__}: {e}"}, closed
    return section, closed


def _post_process_jets(out_dir: Path) -> None:
    from .analysis import jets
    from .io import read_frames
    from .plots import jet_animation, jet_views

    summary_path = out_dir / "summary.json"
    frames = list(read_frames(out_dir))  # each frame read once, for every step below
    frame = frames[-1][1]
    result = jets.analyse(out_dir, frame=frame)
    summary = json.loads(summary_path.read_text())
    summary["jets"] = result
    summary["spray"], closed = _spray(out_dir, result, summary, frames)
    if closed is not None:
        summary["closed_sheet"] = closed
    atomic_write(summary_path, json.dumps(summary, indent=2))
    jet_views(frame, out_dir / "views.png", title=f"{summary['scene']}, t = {summary['time'] * 1e3:.2f} ms")
    jet_animation(out_dir, out_dir / "views.gif", frames=frames)
    if "error" in result:
        print(f"sphjet: jets: {result['error']}; views in {out_dir / 'views.png'}", file=sys.stderr)
        return
    at5 = min(result["radii"], key=lambda e: abs(e["radius_over_d"] - 5), default=None)
    flux = f", outflux/inflow at {at5['radius_over_d']:.0f} d = {at5['outflux_over_inflow']:.3f}" if at5 else ""
    print(
        f"sphjet: jets: sheet normal {result['sheet_normal_angle_to_y_deg']:.2f} deg from y{flux}, "
        f"sheet speed/V = {result['sheet_speed_over_jet_speed']:.3f}; views in {out_dir / 'views.png'}",
        file=sys.stderr,
    )


