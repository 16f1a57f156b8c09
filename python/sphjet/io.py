"""Read a run's frames (``run.pvd`` and its VTU files) through meshio, and the triangles of
a surface mesh (:func:`triangles`).

Frames are written by the engine only (``Simulation.write_vtu``, ``Simulation.run(out=...)``,
``sphjet run``): one writer, one set of fields."""

from __future__ import annotations

import json
import os
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Iterator

import meshio
import numpy as np


def read_frames(out_dir: str | os.PathLike, unfold: bool = True) -> Iterator[tuple[float, meshio.Mesh]]:
    """Yield (time, mesh) for each frame listed in ``out_dir/run.pvd``, in time order.

    A run with symmetry planes stores the simulated part only; with ``unfold`` (the default)
    each frame comes back as the full flow (:func:`unfold_frame`)."""
    out_dir = Path(out_dir)
    root = ET.parse(out_dir / "run.pvd").getroot()
    planes = symmetry_planes(out_dir) if unfold else []
    for ds in root.iter("DataSet"):
        yield float(ds.get("timestep")), unfold_frame(meshio.read(out_dir / ds.get("file")), planes)


def read_last_frame(out_dir: str | os.PathLike, unfold: bool = True) -> meshio.Mesh:
    """The last frame of ``out_dir/run.pvd`` (unfolded as :func:`read_frames` does)."""
    out_dir = Path(out_dir)
    files = [ds.get("file") for ds in ET.parse(out_dir / "run.pvd").getroot().iter("DataSet")]
    return unfold_frame(meshio.read(out_dir / files[-1]), symmetry_planes(out_dir) if unfold else [])


_AXES = {"x": 0, "y": 1, "z": 2}


def symmetry_planes(out_dir: str | os.PathLike) -> list[tuple[int, float]]:
    """(axis, position) of each symmetry plane of a run folder (``summary.json``'s
    ``symmetry``; none when it has no such entry)."""
    path = Path(out_dir) / "summary.json"
    if not path.exists():
        return []
    planes = json.loads(path.read_text()).get("symmetry") or []
    return [(_AXES[p["axis"]], float(p["position"])) for p in planes]


def unfold_frame(mesh: meshio.Mesh, planes) -> meshio.Mesh:
    """The full flow from the part a run with symmetry planes simulated: every point with its
    mirror images in each subset of ``planes`` ((axis, position) pairs), point data copied, the
    normal component of vector data (velocity) reversed. Points on a plane are their own image
    and are not doubled. Without planes, ``mesh`` itself."""
    if not planes:
        return mesh
    points = np.asarray(mesh.points, dtype=float)
    data = {k: np.asarray(v) for k, v in mesh.point_data.items()}
    for axis, position in planes:
        off = points[:, axis] != position
        image = points[off].copy()
        image[:, axis] = 2.0 * position - image[:, axis]
        points = np.concatenate([points, image])
        for k, v in data.items():
            w = v[off].copy()
            if w.ndim == 2 and w.shape[1] == points.shape[1]:
                w[:, axis] = -w[:, axis]
            data[k] = np.concatenate([v, w])
    return meshio.Mesh(points, [("vertex", np.arange(len(points)).reshape(-1, 1))], point_data=data)


def triangles(mesh: meshio.Mesh) -> np.ndarray:
    """The triangles of a meshio mesh (its "triangle" cell blocks, joined), as an M × 3 index
    array; none for a mesh without them."""
    blocks = [np.asarray(c.data, dtype=np.int64) for c in mesh.cells if c.type == "triangle"]
    return np.concatenate(blocks) if blocks else np.zeros((0, 3), dtype=np.int64)
