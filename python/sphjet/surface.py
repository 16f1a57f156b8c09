"""The liquid's surface reconstructed from a run's particles (the extra ``sphjet[surface]``:
splashsurf's marching cubes over an SPH colour field, through ``pysplashsurf``).

- :func:`reconstruct`: the triangle mesh (a ``meshio.Mesh``) of a set of fluid particles;
- :func:`reconstruct_frame`: the same for a frame's fluid particles (its ``kind`` field);
- :func:`reconstruct_run`: every frame of a run folder as ``surface/surface_NNNNN.vtu`` and
  ``surface.pvd``, the unfolded flow's for a run with symmetry planes;
- :func:`read_surfaces`: the surfaces a run folder's ``surface.pvd`` lists;
- :func:`mesh_measures`: volume, area and whether a mesh is closed and manifold;
- :func:`sheet_measures`: a jets frame's intact sheet (area, edge) and thickness field.

The parameter mapping (splashsurf's names, sphjet's symbols): splashsurf gives a particle the
volume (4/3)π r³, so ``particle_radius`` r = (3/(4π))^(1/3) Δx = 0.620 Δx gives it Δx³, its
lattice cell; its kernel is the cubic spline with support 2 × ``smoothing_length``, sphjet's
cubic kernel with support 2h, so its smoothing length is the run's h. pysplashsurf takes the
smoothing length and the cube size in multiples of r (h / r = 1.61 h/Δx): so its CLI and
``reconstruction_pipeline`` say, and so 0.14.1's ``reconstruct_surface`` does too, though its
docstring says absolute units (a particle's neighbour count and the grid's cell size show
it). The colour field is Σ_j (m/ρ_j) W(x − x_j) with ρ_j splashsurf's own kernel sum, so r
and the rest density cancel out of it: the surface depends on h, the iso level and the cube
size only. :func:`reconstruct` takes every length in metres and converts. See
docs/surface.md for the defaults and what they measure on a sphere of particles.
"""

from __future__ import annotations

import functools
import math
import numbers
import os
import sys
import time
import tomllib
import xml.etree.ElementTree as ET
from pathlib import Path

import meshio
import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from .atomic import atomic_write
from .extras import MissingExtra
from .io import read_frames, triangles
from .kind import Kind

#: r / Δx: splashsurf's particle volume (4/3)π r³ equals the lattice cell's Δx³.
RADIUS_OVER_DX = (3.0 / (4.0 * math.pi)) ** (1.0 / 3.0)
#: Marching-cubes cell over Δx.
CUBE_OVER_DX = 0.5


class SurfaceError(ValueError):
    """A folder or an input that no surface can be reconstructed from; the message says why."""


def require_extra() -> None:
    """Raise :class:`sphjet.extras.MissingExtra` when pysplashsurf (``sphjet[surface]``) is
    not installed."""
    _splashsurf()


def _splashsurf():
    try:
        import pysplashsurf
    except ImportError as e:
        raise MissingExtra("surface", "pysplashsurf") from e
    return pysplashsurf


def _kernel(q):
    """The cubic spline's shape (unnormalised: the colour field is a ratio of kernel sums)."""
    return np.where(q < 1, 1 - 1.5 * q**2 + 0.75 * q**3, np.where(q < 2, 0.25 * (2 - q) ** 3, 0.0))


@functools.lru_cache(maxsize=16)
def iso_level(smoothing_over_dx: float, samples: int = 7) -> float:
    """The colour-field value Δx/2 outside the top layer of a half-space of particles on a
    cubic lattice (averaged over the cell above a particle): the level at which a flat face
    of the liquid sits where its particles' cells end, so the surface encloses N Δx³ there.
    ``smoothing_over_dx``: the reconstruction kernel's h / Δx."""
    H = float(smoothing_over_dx)
    reach = int(math.ceil(2 * H)) + 1
    g = np.arange(-reach, reach + 1)
    ix, iy, iz = np.meshgrid(g, g, np.arange(-2 * reach, 1), indexing="ij")
    # Kernel sum of a particle k layers below the top (its ρ/m in splashsurf's colour field).
    sums = {k: _kernel(np.sqrt(ix**2 + iy**2 + (iz + k) ** 2) / H).sum() for k in range(0, 2 * reach + 1)}
    weight = 1.0 / np.vectorize(lambda z: sums[-z])(iz)
    s = (np.arange(samples) + 0.5) / samples
    values = [(_kernel(np.sqrt((ix - x) ** 2 + (iy - y) ** 2 + (iz - 0.5) ** 2) / H) * weight).sum() for x in s for y in s]
    return float(np.mean(values))


def _mesh(vertices, triangles) -> meshio.Mesh:
    return meshio.Mesh(np.asarray(vertices, dtype=float).reshape(-1, 3), [("triangle", np.asarray(triangles, dtype=np.int64).reshape(-1, 3))])


def reconstruct(
    positions,
    dx: float,
    h: float | None = None,
    *,
    particle_radius: float | None = None,
    smoothing_length: float | None = None,
    cube_size: float | None = None,
    iso_surface_threshold: float | None = None,
) -> meshio.Mesh:
    """The triangle mesh of the liquid surface around ``positions`` (N × 3, m), the fluid
    particles of a run with spacing ``dx`` and smoothing length ``h`` (m).

    Every length is in metres. Defaults: ``particle_radius`` (3/(4π))^(1/3) dx (a particle's
    volume dx³); ``smoothing_length`` h (1.3 dx when h is not given; the kernel's support is
    twice it); ``cube_size`` :data:`CUBE_OVER_DX` dx (the marching-cubes cell);
    ``iso_surface_threshold`` :func:`iso_level` of that smoothing length (the level at which
    a flat lattice face sits dx/2 beyond its outer particles; splashsurf's own default 0.6
    puts it further out). An empty ``positions`` gives an empty mesh."""
    x = np.asarray(positions, dtype=np.float64)
    if x.ndim != 2 or x.shape[1] != 3:
        raise SurfaceError(f"positions: expected an N x 3 array of 3-D points, got shape {x.shape}")
    if not np.isfinite(x).all():
        raise SurfaceError("positions: expected finite coordinates, got NaN or infinity")
    if not (isinstance(dx, numbers.Real) and math.isfinite(dx) and dx > 0):
        raise SurfaceError(f"dx: expected the particle spacing, a length > 0 in m, got {dx!r}")
    for name, value in (("h", h), ("particle_radius", particle_radius), ("smoothing_length", smoothing_length), ("cube_size", cube_size)):
        if value is not None and not (math.isfinite(value) and value > 0):
            raise SurfaceError(f"{name}: expected a length > 0 in m, got {value}")
    if iso_surface_threshold is not None and not (math.isfinite(iso_surface_threshold) and 0 < iso_surface_threshold < 1):
        raise SurfaceError(f"iso_surface_threshold: expected a colour-field level in (0, 1), got {iso_surface_threshold}")
    ps = _splashsurf()
    if len(x) == 0:
        return _mesh(np.zeros((0, 3)), np.zeros((0, 3)))
    smoothing = smoothing_length or h or 1.3 * dx
    iso = iso_surface_threshold or iso_level(round(smoothing / dx, 6))
    r = particle_radius or RADIUS_OVER_DX * dx
    rec = ps.reconstruct_surface(
        np.ascontiguousarray(x),
        particle_radius=r,
        rest_density=1000.0,  # cancels out of the colour field (m/ρ_j is 1/ρ_j's kernel sum)
        smoothing_length=smoothing / r,  # in multiples of r (see the module's docstring)
        cube_size=(cube_size or CUBE_OVER_DX * dx) / r,
        iso_surface_threshold=iso,
    )
    return _mesh(rec.mesh.vertices, rec.mesh.triangles)


def fluid_positions(frame: meshio.Mesh) -> np.ndarray:
    """The fluid particles' positions of a frame (its ``kind`` field; walls and nozzle buffer
    particles left out)."""
    if "kind" not in frame.point_data:
        raise SurfaceError("frame: expected a `kind` point-data field (a frame written by sphjet), found none")
    kind = np.asarray(frame.point_data["kind"]).ravel()
    return np.asarray(frame.points, dtype=float)[kind == Kind.FLUID]


def reconstruct_frame(frame: meshio.Mesh, dx: float, h: float | None = None, **options) -> meshio.Mesh:
    """:func:`reconstruct` of a frame's fluid particles."""
    return reconstruct(fluid_positions(frame), dx, h, **options)


def mesh_measures(mesh: meshio.Mesh) -> dict:
    """Enclosed volume (divergence theorem: Σ v0·(v1 × v2)/6, m³; the sign is the
    orientation's), area (m²), triangle count, and whether every edge is shared by exactly two
    triangles (``closed_manifold``)."""
    v = np.asarray(mesh.points, dtype=float)
    t = triangles(mesh)
    a, b, c = v[t[:, 0]], v[t[:, 1]], v[t[:, 2]]
    edges = np.sort(np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]]), axis=1)
    _, count = np.unique(edges, axis=0, return_counts=True)
    return {
        "volume": float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0),
        "area": float(0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1).sum()),
        "triangles": int(len(t)),
        "closed_manifold": bool(len(t) > 0 and (count == 2).all()),
    }


# --------------------------------------------------------------------------- run folders


def scene_lengths(out_dir: str | os.PathLike) -> tuple[float, float]:
    """(dx, h) of a 3-D run folder, from its scene.toml (every default written out by the
    run); a SurfaceError for a folder that is no run or a 2-D run."""
    out_dir = Path(out_dir)
    if not out_dir.is_dir():
        raise SurfaceError(f"{out_dir}: no such folder; expected a run's output folder (sphjet run --out DIR)")
    if not (out_dir / "run.pvd").is_file():
        raise SurfaceError(f"{out_dir}: no run.pvd, so no frames to reconstruct; expected a run's output folder (sphjet run --out DIR)")
    path = out_dir / "scene.toml"
    try:
        scene = tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise SurfaceError(f"{path}: not found; a run's folder holds the scene it ran (sphjet run writes it)") from None
    except tomllib.TOMLDecodeError as e:
        raise SurfaceError(f"{path}: not a scene file: {e}") from None
    if scene.get("dim") != 3:
        raise SurfaceError(f"{out_dir}: a {scene.get('dim')}-D run (scene.toml: dim = {scene.get('dim')}); a surface is reconstructed for 3-D runs only (dim = 3)")
    if not isinstance(scene.get("dx"), (int, float)):
        raise SurfaceError(f"{path}: no `dx`; expected the scene as its run wrote it, every default written out")
    dx = float(scene["dx"])
    return dx, float(scene.get("h_over_dx", 1.3)) * dx


def _pvd(entries) -> str:
    """run.pvd's format (src/io.rs): one DataSet per frame, time and file."""
    lines = ['<?xml version="1.0"?>', '<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">', "<Collection>"]
    lines += [f'  <DataSet timestep="{t!r}" group="" part="0" file="{f}"/>' for t, f in entries]
    return "\n".join(lines + ["</Collection>", "</VTKFile>", ""])


class _Progress:
    """A bar on stderr: frames done, seconds per frame and the time left."""

    def __init__(self, total: int, label: str, stream=None):
        self.total, self.label, self.stream = total, label, stream or sys.stderr
        self.started = time.perf_counter()
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()

    def update(self, done: int) -> None:
        spent = time.perf_counter() - self.started
        bar = "#" * round(20 * done / max(self.total, 1))
        left = f", {spent / done * (self.total - done):.0f} s left" if 0 < done < self.total else f", {spent:.1f} s" if done else ""
        line = f"{self.label} [{bar:<20}] {done}/{self.total} frames{left}"
        if self.tty:
            print("\r" + line, end="\n" if done == self.total else "", file=self.stream, flush=True)
        elif done == self.total:
            print(line, file=self.stream, flush=True)


def reconstruct_run(out_dir: str | os.PathLike, frames=None, pick=None, progress: bool = True, **options) -> dict[int, meshio.Mesh]:
    """Reconstruct the surface of each frame of a run folder (``sphjet.io.read_frames``:
    unfolded into the full flow for a run with symmetry planes) and write it as
    ``surface/surface_NNNNN.vtu`` (NNNNN the frame's number in run.pvd) and the time series
    ``surface.pvd``, each file atomically. A frame without fluid (a jets run's first: only
    the nozzles' buffer particles) has no surface: it gets no file and no entry (meshio
    cannot read back a mesh without points). ``frames``: the run's (time, mesh) pairs when
    the caller has read them; ``pick``: the frame numbers to reconstruct (default all);
    ``progress``: a bar on stderr; ``options``: :func:`reconstruct`'s. Returns {frame
    number: surface}, the empty ones included."""
    out_dir = Path(out_dir)
    dx, h = scene_lengths(out_dir)
    _splashsurf()  # a missing extra stops here, before any file is written
    frames = list(read_frames(out_dir)) if frames is None else list(frames)
    if not frames:
        raise SurfaceError(f"{out_dir / 'run.pvd'}: lists no frame; nothing to reconstruct")
    numbers = sorted(set(range(len(frames)) if pick is None else (int(k) for k in pick)))
    if not numbers or not 0 <= numbers[0] <= numbers[-1] < len(frames):
        raise SurfaceError(f"pick: expected frame numbers in 0..{len(frames) - 1}, got {numbers}")
    (out_dir / "surface").mkdir(exist_ok=True)
    bar = _Progress(len(numbers), "sphjet surface") if progress else None
    out, entries = {}, []
    for done, k in enumerate(numbers, 1):
        t, frame = frames[k]
        mesh = out[k] = reconstruct_frame(frame, dx, h, **options)
        if len(mesh.points):
            name = f"surface/surface_{k:05d}.vtu"
            atomic_write(out_dir / name, lambda tmp, m=mesh: meshio.write(tmp, m, file_format="vtu"))
            entries.append((t, name))
        if bar:
            bar.update(done)
    atomic_write(out_dir / "surface.pvd", _pvd(entries))
    return out


def read_surfaces(out_dir: str | os.PathLike) -> list[tuple[float, meshio.Mesh]]:
    """(time, mesh) of each surface listed in ``out_dir/surface.pvd``."""
    out_dir = Path(out_dir)
    root = ET.parse(out_dir / "surface.pvd").getroot()
    return [(float(ds.get("timestep")), meshio.read(out_dir / ds.get("file"))) for ds in root.iter("DataSet")]


# --------------------------------------------------------------------------- what it measures


def _components(n_vertices: int, triangles: np.ndarray) -> np.ndarray:
    """The connected component of each vertex (vertices linked by the triangles' edges)."""
    i = np.concatenate([triangles[:, 0], triangles[:, 1], triangles[:, 2]])
    j = np.concatenate([triangles[:, 1], triangles[:, 2], triangles[:, 0]])
    graph = coo_matrix((np.ones(len(i)), (i, j)), shape=(n_vertices, n_vertices))
    return connected_components(graph, directed=False)[1]


def _vertex_normals(v: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Area-weighted unit normals at the vertices (the mesh's orientation: outward)."""
    face = np.cross(v[t[:, 1]] - v[t[:, 0]], v[t[:, 2]] - v[t[:, 0]])
    n = np.zeros_like(v)
    for k in range(3):
        np.add.at(n, t[:, k], face)
    return n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-300)


def sheet_measures(mesh: meshio.Mesh, plane, diameter: float, dx: float, radii_d=(3, 4, 5, 6, 8), phi_step_deg: float = 10.0) -> dict:
    """What the surface of a jets frame says of its sheet, in ``plane`` (a
    :class:`sphjet.analysis.jets.Plane` through the impingement point).

    The intact sheet is the largest connected part of the mesh by area (the jets and the sheet
    they feed: the part nearest the impingement point can be a cavity inside the liquid), and
    its sheet part the triangles within one ``diameter`` of the plane. Returns its one-sided area (half
    the two faces' area, m²), its edge r(φ) (the largest in-plane distance of its vertices in
    φ bins of ``phi_step_deg``, edges ``phi_deg_edges``) with the closed outline's length
    through those points, and
    the thickness field: in-plane cells 2 dx wide, the height along the normal of the cell's
    upward-facing vertices (median) less that of its downward-facing ones, summarised in rings
    one diameter wide centred on ``radii_d`` diameters (median, 10th and 90th percentile)."""
    v = np.asarray(mesh.points, dtype=float)
    t = triangles(mesh)
    if len(t) == 0:
        return {"error": "the surface has no triangle"}
    p = v - plane.centre
    s, w, h = p @ plane.e1, p @ plane.e2, p @ plane.normal
    comp = _components(len(v), t)
    a = 0.5 * np.linalg.norm(np.cross(v[t[:, 1]] - v[t[:, 0]], v[t[:, 2]] - v[t[:, 0]]), axis=1)
    intact = comp == np.argmax(np.bincount(comp[t[:, 0]], weights=a, minlength=comp.max() + 1))
    centroid_h = h[t].mean(axis=1)
    sheet_tri = intact[t[:, 0]] & (np.abs(centroid_h) <= diameter)
    on = np.zeros(len(v), dtype=bool)
    on[t[sheet_tri].ravel()] = True
    r = np.hypot(s, w)
    phi = np.arctan2(w, s)
    edges = np.radians(np.arange(-180.0, 180.0 + 0.5 * phi_step_deg, phi_step_deg))
    k = np.clip(np.digitize(phi[on], edges) - 1, 0, len(edges) - 2)
    edge = np.full(len(edges) - 1, np.nan)
    np.fmax.at(edge, k, r[on])
    centres = 0.5 * (edges[1:] + edges[:-1])
    seen = np.isfinite(edge)
    xy = np.column_stack([edge[seen] * np.cos(centres[seen]), edge[seen] * np.sin(centres[seen])])
    outline = float(np.linalg.norm(np.diff(np.vstack([xy, xy[:1]]), axis=0), axis=1).sum()) if len(xy) > 2 else math.nan
    # Thickness: the two faces of the sheet in each in-plane cell.
    n = _vertex_normals(v, t) @ plane.normal
    cell = 2.0 * dx
    key = np.floor(np.column_stack([s, w]) / cell).astype(np.int64)
    rings = []
    up, down = on & (n > 0.5), on & (n < -0.5)
    thick = _two_sided(key, h, up, down)
    for rd in radii_d:
        sel = [(abs(math.hypot((i + 0.5) * cell, (j + 0.5) * cell) - rd * diameter) <= 0.5 * diameter) for (i, j) in thick]
        values = np.array([d for d, keep in zip(thick.values(), sel) if keep])
        entry = {"radius_over_d": rd, "cells": int(len(values))}
        if len(values):
            entry.update(median=float(np.median(values)), p10=float(np.percentile(values, 10)), p90=float(np.percentile(values, 90)))
        rings.append(entry)
    return {
        "triangles": int(len(t)),
        "intact_sheet_area": float(a[sheet_tri].sum() / 2.0),
        "edge": {
            "phi_deg": np.degrees(centres).tolist(),
            "phi_deg_edges": np.degrees(edges).tolist(),
            "radius": [None if not math.isfinite(x) else float(x) for x in edge],
            "max_radius": float(np.nanmax(edge)) if seen.any() else None,
            "outline_length": None if not math.isfinite(outline) else outline,
        },
        "thickness": {"cell": cell, "rings": rings},
    }


def _two_sided(key: np.ndarray, height: np.ndarray, up: np.ndarray, down: np.ndarray) -> dict:
    """{(i, j): thickness} of the cells that hold both faces: the median height of the
    upward-facing vertices less that of the downward-facing ones, where positive."""

    def medians(mask):
        kk, hh = key[mask], height[mask]
        order = np.lexsort((hh, kk[:, 1], kk[:, 0]))
        kk, hh = kk[order], hh[order]
        cells, start, count = np.unique(kk, axis=0, return_index=True, return_counts=True)
        return {tuple(c): float(np.median(hh[s0 : s0 + c0])) for c, s0, c0 in zip(cells, start, count)}

    top, bottom = medians(up), medians(down)
    out = {}
    for c, ht in top.items():
        if c in bottom and ht > bottom[c]:
            out[c] = ht - bottom[c]
    return out
