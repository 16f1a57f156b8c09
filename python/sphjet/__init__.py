"""sphjet: weakly compressible SPH for free-surface liquid flow and impinging liquid jets.

The engine is Rust (``sphjet._core``); this package adds case set-up helpers and I/O. Beside
``Simulation``: ``Kind`` (the particle kinds of ``Simulation.kind`` and of the frames),
``CROSSING_COLUMNS`` (the columns of ``crossings.npy`` and ``Simulation.crossings()``) and
``lattice_shear_moduli`` (the particle lattice's shear rigidity under pressure).

>>> import sphjet
>>> sim = sphjet.Simulation.from_scene("dam-break-2d", {"dx": 0.01, "t_end": 0.05})
>>> sim.run()
>>> sim.write_vtu("frame.vtu")
"""

from __future__ import annotations

import sys
from os import PathLike
from typing import Any, Callable

from . import _core
from ._core import (
    CROSSING_COLUMNS,
    SimulationError,
    lattice_shear_moduli,
    scene_descriptions,
    scenes,
    set_threads,
    show_scene,
)
from .kind import Kind
from .post import post_process

__all__ = [
    "CROSSING_COLUMNS",
    "Kind",
    "Simulation",
    "SimulationError",
    "lattice_shear_moduli",
    "scenes",
    "scene_descriptions",
    "set_threads",
    "show_scene",
    "sweep",
    "__version__",
]
#: The version of the engine and the package (Cargo.toml's), as ``sphjet --version`` prints it.
__version__: str = _core.__version__


class Simulation(_core.Simulation):
    """A 2-D or 3-D SPH simulation built from a scene (a built-in name or a TOML file).

    ``overrides`` takes the same keys as ``sphjet run --set``: ``dx``, ``h_over_dx``,
    ``kernel``, ``cfl``, ``p0_factor``, ``t_end`` or any dotted path such as
    ``"terms.xsph.enabled"``.

    ``threads``: the worker threads of this simulation (1 to 4× the cores); by default those
    of ``sphjet.set_threads``, else all cores (or ``RAYON_NUM_THREADS``). Results are
    bit-identical for any thread count.
    """

    @classmethod
    def from_scene(
        cls, name_or_path: str | PathLike, overrides: dict | None = None, *, threads: int | None = None
    ) -> "Simulation":
        """Build the simulation of a built-in scene name or a TOML scene file."""
        return cls(str(name_or_path), overrides, threads=threads)

    @classmethod
    def from_toml(cls, text: str, overrides: dict | None = None, *, threads: int | None = None) -> "Simulation":
        """Build from scene TOML text."""
        return cls(None, overrides, toml=text, threads=threads)

    @classmethod
    def from_particles(
        cls,
        scene: str | PathLike,
        fluid: dict | None = None,
        walls: dict | None = None,
        overrides: dict | None = None,
        *,
        threads: int | None = None,
    ) -> "Simulation":
        """Build a scene (as ``from_scene``) with particles from numpy arrays added to its
        own blocks and walls.

        ``fluid``: ``positions`` (N × dim), and optionally ``velocities`` (N × dim, default
        0), ``density`` or ``pressure`` (N; not both; default ρ0) and ``mass`` (N, default
        ρ dx^dim, with ρ the given density or that of the given pressure: the rule the
        ``density`` and ``pressure`` setters follow too). ``walls``: ``positions`` and optionally ``velocities`` (a prescribed wall
        velocity). Every array is checked: shape, dtype, finite values, inside the domain, no
        two particles at one position; an error names the key (``fluid.pressure``).
        """
        return cls(str(scene), overrides, fluid=fluid, walls=walls, threads=threads)

    @classmethod
    def load(cls, path: str | PathLike, *, threads: int | None = None) -> "Simulation":
        """Continue a run from a checkpoint written by ``save`` or by ``sphjet run`` (bit-identically)."""
        return cls(checkpoint=str(path), threads=threads)

    def run(
        self,
        t_end: float | None = None,
        max_steps: int | None = None,
        out: str | PathLike | None = None,
        progress: bool | Callable[[float, float], Any] | None = None,
        checkpoint_every: float | None = None,
        force: bool = False,
        callback: Callable[[Any], Any] | None = None,
        every: int = 1,
    ) -> None:
        """Run to ``t_end`` (default: the scene's) or for ``max_steps`` steps.

        With ``out``, write the folder ``sphjet run`` writes, post-processing included
        (``sphjet.post.post_process``: for a scene with ``[output] surface = true`` also the
        liquid's surface, ``sphjet.surface``); see ``sphjet._core.Simulation.run``. ``callback(state)``
        is called after every step whose number is a multiple of ``every``, with a
        ``sphjet._core.StepState`` (time, dt, n_steps, copies of the particle arrays, the
        gauges so far and the diagnostics); an exception in it stops the run at that step
        boundary, the state intact, and is raised. The callback (and a ``progress`` callable)
        may read this simulation too (``sim.time``, its arrays, ``gauges()``,
        ``diagnostics()``, ``save``); changing it (a setter, ``step``, ``run``) raises
        RuntimeError. Neither changes the run: its steps are those of a run without them.

        The last step is shortened to land on ``t_end`` exactly, so a run in pieces
        (``run(t_end=a)`` then ``run(t_end=b)``) is not step for step the run to ``b``: use
        ``callback`` to watch a run, or ``max_steps``, which never shortens a step.
        """
        try:
            super().run(t_end, max_steps, out, progress, checkpoint_every, force, callback, every)
        except (SimulationError, KeyboardInterrupt):
            # As the console script does after a stopped or failed run: the folder is complete.
            # A refused run (ValueError) wrote nothing, and a folder it refused is another run's.
            if out is not None:
                _post_process_quietly(out)
            raise
        if out is not None:
            post_process(out)


def sweep(spec, out="out/sweep", client=None, **options):
    """Run a sweep file (a path, or the same as a dict) on Dask and return its results table
    (a pandas DataFrame); see ``sphjet.sweeps.api.sweep`` for the options. Needs the extra
    ``sphjet[sweeps]``: without it, ``sphjet.extras.MissingExtra`` (an ImportError) says so."""
    from .sweeps import sweep as run_sweep

    return run_sweep(spec, out=out, client=client, **options)


def _post_process_quietly(out: str | PathLike) -> None:
    try:
        post_process(out)
    except Exception as e:  # the run's own error is the one to raise
        print(f"sphjet: post-processing failed: {type(e).__name__}: {e}", file=sys.stderr)
