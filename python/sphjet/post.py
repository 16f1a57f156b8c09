"""Post-processing of a run's output folder, the one step after the run driver (src/run.rs)
that lives in Python: ``sphjet run`` (the console script) and ``Simulation.run(out=...)`` both
call ``post_process``, so both leave the same folder. For runs with flux probes (the
impinging jets): the sheet diagnostics (``summary.json`` gains a ``jets`` section), the spray
(a ``spray`` section, ``drops.npy`` and ``spray.png``, ``sphjet.analysis.spray.analyse_run``;
for a scene with a Weber number also a ``closed_sheet`` section), the two
views as ``views.png`` and their animation over the run's frames as ``views.gif``. The frames
are read once (``sphjet.io.read_frames``) and handed to each of these. For a 3-D run whose
scene asks for it (``[output] surface = true``, ``sphjet run --surface``), the liquid's
surface (``sphjet.surface``): ``surface/*.vtu`` and ``surface.pvd``, and for a jets run the
views drawn from it and a ``surface`` section in summary.json."""

from __future__ import annotations

import json
import os
import sys
import time
import tomllib
from pathlib import Path

import numpy as np

from .atomic import atomic_write


def post_process(out_dir: str | os.PathLike) -> None:
    """Post-process a run's folder: the jets diagnostics when it has probe crossings, and the
    surface when its scene.toml asks for it. A failed surface is raised after the rest is
    written."""
    out_dir = Path(out_dir)
    surface = _wants_surface(out_dir)
    if (out_dir / "crossings.npy").exists():
        _post_process_jets(out_dir, surface)
    elif surface:
        _surfaces(out_dir, None)


def _wants_surface(out_dir: Path) -> bool:
    """``[output] surface`` of the run's scene.toml (false without one)."""
    path = out_dir / "scene.toml"
    if not path.is_file():
        return False
    output = tomllib.loads(path.read_text()).get("output", {})
    return isinstance(output, dict) and output.get("surface") is True


def _surfaces(out_dir: Path, frames: list | None, pick=None) -> dict:
    """The surfaces of the run's frames (``sphjet.surface.reconstruct_run``, a progress bar on
    stderr): {frame number: mesh}."""
    from .surface import reconstruct_run

    return reconstruct_run(out_dir, frames=frames, pick=pick)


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


def _surface_section(out_dir: Path, surface, frame, jets_result: dict, summary: dict, seconds: float, count: int) -> dict:
    """summary.json's ``surface`` section: the last frame's surface measured
    (``sphjet.surface.mesh_measures``, ``sheet_measures``) beside the particles' own sheet
    thickness (``sphjet.analysis.jets.thickness``, in the same rings and band) and breakup
    length (the spray section's, last frame)."""
    from .analysis import jets, spray
    from .surface import CUBE_OVER_DX, iso_level, mesh_measures, scene_lengths, sheet_measures

    dx, h = scene_lengths(out_dir)
    section = {
        "file": "surface.pvd",
        "frames": count,
        "seconds_per_frame": seconds / max(count, 1),
        "smoothing_length": h,
        "cube_size": CUBE_OVER_DX * dx,
        "iso_surface_threshold": iso_level(round(h / dx, 6)),
        "last_frame": mesh_measures(surface),
    }
    if "error" in jets_result:
        return section
    d = jets_result["diameter"]
    plane = jets.plane_from_normal(np.zeros(3), jets_result["sheet_normal"])
    sheet = sheet_measures(surface, plane, d, dx)
    section["sheet"] = sheet
    # The particles' thickness, volume per sheet area in 10° sectors of each ring (the same band).
    rho0 = tomllib.loads((out_dir / "scene.toml").read_text())["fluid"]["rho0"]
    x = np.asarray(frame.points, dtype=float)
    post = spray.post_impingement(frame)
    keep = post & (np.abs(x @ plane.normal) <= d)
    phi_edges = np.radians(np.arange(-180.0, 180.1, 10.0))
    for ring in sheet.get("thickness", {}).get("rings", []):
        rd = ring["radius_over_d"]
        hp = jets.thickness(x[keep], frame.point_data["mass"].ravel()[keep], rho0, plane, np.array([rd - 0.5, rd + 0.5]) * d, phi_edges)
        ring["particles_median"] = float(np.nanmedian(hp)) if np.isfinite(hp).any() else None
    per_frame = summary.get("spray", {}).get("breakup_length", {}).get("per_frame")
    if per_frame:
        section["particles_breakup_length_last_frame"] = per_frame[-1][1]
    # The particles' intact sheet at this frame, as the spray section takes it, and its edge.
    if post.any():
        intact = spray.intact_sheet(frame, spray.DEFAULT_LINK_OVER_DX * dx, plane.centre)
        edge = spray.sheet_edge(intact, plane, np.radians(sheet["edge"]["phi_deg_edges"]))
        sheet["edge"]["particles_radius"] = [None if not np.isfinite(r) else float(r) for r in edge]
    return section


def _jets_surfaces(out_dir: Path, frames: list, summary: dict, pick) -> tuple[dict | None, Exception | None]:
    """The surfaces of a jets run's ``pick``-ed frames (the last among them) and summary.json's
    ``surface`` section, set in ``summary``; a failure is reported there and returned."""
    try:
        started = time.perf_counter()
        surfaces = _surfaces(out_dir, frames, pick)
        spent = time.perf_counter() - started
        last = surfaces[len(frames) - 1]
        summary["surface"] = _surface_section(out_dir, last, frames[-1][1], summary["jets"], summary, spent, len(surfaces))
        return surfaces, None
    except Exception as e:  # the particle views and the jets diagnostics stay
        summary["surface"] = {"error": f"{type(e).__name__}: {e}"}
        return None, e


def _draw_views(out_dir: Path, frames: list, summary: dict, surfaces: dict | None) -> None:
    from .plots import jet_animation, jet_views

    title = f"{summary['scene']}, t = {summary['time'] * 1e3:.2f} ms"
    jet_views(frames[-1][1], out_dir / "views.png", title=title, surface=surfaces[len(frames) - 1] if surfaces else None)
    jet_animation(out_dir, out_dir / "views.gif", frames=frames, surfaces=surfaces)


def _post_process_jets(out_dir: Path, surface: bool = False) -> None:
    from .analysis import jets
    from .io import read_frames
    from .plots import pick_frames

    summary_path = out_dir / "summary.json"
    frames = list(read_frames(out_dir))  # each frame read once, for every step below
    frame = frames[-1][1]
    result = jets.analyse(out_dir, frame=frame)
    summary = json.loads(summary_path.read_text())
    summary["jets"] = result
    summary["spray"], closed = _spray(out_dir, result, summary, frames)
    if closed is not None:
        summary["closed_sheet"] = closed
    # The surfaces of the frames the animation draws (all, up to 40; the last among them).
    surfaces, failed = _jets_surfaces(out_dir, frames, summary, pick_frames(len(frames))) if surface else (None, None)
    atomic_write(summary_path, json.dumps(summary, indent=2))
    _draw_views(out_dir, frames, summary, surfaces)
    if "error" in result:
        print(f"sphjet: jets: {result['error']}; views in {out_dir / 'views.png'}", file=sys.stderr)
    else:
        at5 = min(result["radii"], key=lambda e: abs(e["radius_over_d"] - 5), default=None)
        flux = f", outflux/inflow at {at5['radius_over_d']:.0f} d = {at5['outflux_over_inflow']:.3f}" if at5 else ""
        print(
            f"sphjet: jets: sheet normal {result['sheet_normal_angle_to_y_deg']:.2f} deg from y{flux}, "
            f"sheet speed/V = {result['sheet_speed_over_jet_speed']:.3f}; views in {out_dir / 'views.png'}",
            file=sys.stderr,
        )
    if failed is not None:
        raise failed


def post_process_surface(out_dir: str | os.PathLike, max_frames: int | None = None, views: bool = True) -> dict:
    """``sphjet surface DIR``: the surfaces of a finished 3-D run's frames (all, or at most
    ``max_frames`` evenly picked with the last), and for a jets run the summary's ``surface``
    section and, with ``views``, views.png and views.gif drawn from the surfaces (the GIF
    from the frames reconstructed). Returns {frame number: surface}."""
    from .io import read_frames
    from .plots import pick_frames
    from .surface import SurfaceError, reconstruct_run, require_extra, scene_lengths

    require_extra()  # said first: a missing extra is the one thing to fix, whatever the folder
    out_dir = Path(out_dir)
    if max_frames is not None and max_frames < 1:
        raise SurfaceError(f"--max-frames: expected a frame count >= 1, got {max_frames}")
    scene_lengths(out_dir)  # a folder that is no 3-D run is refused before its frames are read
    frames = list(read_frames(out_dir))
    pick = None if max_frames is None else pick_frames(len(frames), max_frames)
    summary_path = out_dir / "summary.json"
    summary = json.loads(summary_path.read_text()) if summary_path.is_file() else {}
    if "jets" not in summary or not frames:
        return reconstruct_run(out_dir, frames=frames, pick=pick)
    surfaces, failed = _jets_surfaces(out_dir, frames, summary, pick)
    if failed is not None:
        raise failed
    atomic_write(summary_path, json.dumps(summary, indent=2))
    if views:
        _draw_views(out_dir, frames, summary, surfaces)
    return surfaces


def surface_command(argv: list[str]) -> int:
    """The ``sphjet surface`` command line (:func:`post_process_surface`)."""
    import argparse

    from .surface import SurfaceError

    parser = argparse.ArgumentParser(
        prog="sphjet surface",
        description="Reconstruct the liquid's surface of a finished 3-D run's frames (splashsurf): "
        "DIR/surface/surface_NNNNN.vtu and DIR/surface.pvd; for a jets run also the summary's "
        "surface section and views.png, views.gif drawn from the surface.",
    )
    parser.add_argument("dir", metavar="DIR", help="the run's output folder (sphjet run --out DIR)")
    parser.add_argument("--max-frames", type=int, metavar="N", help="at most N frames, evenly picked, the last included (default: all)")
    parser.add_argument("--particle-views", action="store_true", help="leave views.png and views.gif drawn from the particles")
    args = parser.parse_args(argv)
    try:
        surfaces = post_process_surface(args.dir, max_frames=args.max_frames, views=not args.particle_views)
    except SurfaceError as e:
        print(f"sphjet: error: {e}", file=sys.stderr)
        return 1
    print(f"sphjet: {len(surfaces)} surfaces in {Path(args.dir) / 'surface.pvd'}", file=sys.stderr)
    return 0
