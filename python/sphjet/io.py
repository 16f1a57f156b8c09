"""Read a run's frames (``run.pvd`` and its VTU files) through meshio.

Frames are written by the engine only (``Simulation.write_vtu``, ``Simulation.run(out=...)``,
``sphjet run``): one writer, one set of fields."""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Iterator

import meshio


def read_frames(out_dir: str | os.PathLike) -> Iterator[tuple[float, meshio.Mesh]]:
    """Yield (time, mesh) for each frame listed in ``out_dir/run.pvd``, in time order."""
    out_dir = Path(out_dir)
    root = ET.parse(out_dir / "run.pvd").getroot()
    for ds in root.iter("DataSet"):
        yield float(ds.get("timestep")), meshio.read(out_dir / ds.get("file"))
