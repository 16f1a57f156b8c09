"""Type stubs for the Rust extension module ``sphjet._core`` (src/python.rs): the engine's
classes and functions, documented here for the API reference."""

from os import PathLike
from pathlib import Path
from typing import Any, Callable

import numpy as np
import numpy.typing as npt

#: The version of the engine (Cargo.toml's); ``sphjet.__version__``.
__version__: str
#: Columns of ``crossings.npy`` and of ``Simulation.crossings()``.
CROSSING_COLUMNS: tuple[str, ...]
#: Bit of ``flags`` set on fluid that has passed the impingement point.
POST_IMPINGEMENT: int
#: The particle kinds' byte values by name, as the engine defines them (``sphjet.Kind`` has the same).
KINDS: dict[str, int]

class SimulationError(RuntimeError):
    """The simulation produced a state it cannot continue from (names step, time, particle)."""

class Simulation:
    """A running SPH simulation (2-D or 3-D), built from a scene."""

    def __init__(
        self,
        scene: str | None = None,
        overrides: dict[str, Any] | None = None,
        *,
        toml: str | None = None,
        checkpoint: str | PathLike[str] | None = None,
        fluid: dict[str, npt.ArrayLike] | None = None,
        walls: dict[str, npt.ArrayLike] | None = None,
        threads: int | None = None,
    ) -> None:
        """``scene`` is a built-in name or a TOML path, or ``toml`` holds the scene text;
        ``overrides`` maps keys (as for ``sphjet run --set``) to values. ``checkpoint``: a
        saved state instead (no scene with it). ``fluid`` and ``walls``: particles from arrays
        (see ``sphjet.Simulation.from_particles``). ``threads``: this simulation's worker
        threads, 1 to 4× the cores (default: ``set_threads``'s, else all cores or
        ``RAYON_NUM_THREADS``)."""
    def save(self, path: str | PathLike[str]) -> None:
        """Save the complete state to ``path`` (atomically); ``Simulation.load(path)``
        continues it bit-identically."""
    def step(self, n: int = 1) -> None:
        """Advance ``n`` steps."""
    def run(
        self,
        t_end: float | None = None,
        max_steps: int | None = None,
        out: str | PathLike[str] | None = None,
        progress: bool | Callable[[float, float], Any] | None = None,
        checkpoint_every: float | None = None,
        force: bool = False,
        callback: Callable[[StepState], Any] | None = None,
        every: int = 1,
    ) -> None:
        """Run to ``t_end`` (default: the scene's) or for ``max_steps``. ``progress``: True for a
        line on stderr, or a callable ``f(time, t_end)``. With ``out``, write the folder that
        ``sphjet run`` writes (frames, run.pvd, scene.toml, summary.json, crossings.npy and
        ``out/checkpoint.sphjet`` every ``checkpoint_every`` simulated seconds: default at every
        frame, 0 only at the end). A folder holding another run is refused unless
        ``force=True``. ``callback(state)`` is called after every ``every`` steps with a
        ``StepState``; it and a ``progress`` callable may read the simulation (not change it:
        RuntimeError), and neither changes the steps. The last step is shortened to land on
        ``t_end``. Ctrl-C stops at a step boundary with KeyboardInterrupt, the state
        consistent."""
    def write_vtu(self, path: str | PathLike[str]) -> None:
        """Write the particles to ``path`` as a VTU file (atomically), the same file as a frame
        of ``run(out=...)``: velocity, density, pressure, mass, kind, id, origin, flags."""
    @property
    def threads(self) -> int:
        """The worker threads this simulation steps with."""
    @property
    def time(self) -> float:
        """Simulated time (s)."""
    @property
    def dt(self) -> float:
        """The current time step (s)."""
    @property
    def n_steps(self) -> int:
        """Steps taken so far."""
    @property
    def n_particles(self) -> int:
        """Particles of every kind (fluid, wall, nozzle buffer)."""
    @property
    def dim(self) -> int:
        """2 or 3."""
    @property
    def positions(self) -> npt.NDArray[np.float64]:
        """Positions, N × dim (a copy; particles are kept in cell order, see ``ids``).
        Setting it replaces the fluid positions (wall and nozzle rows unchanged) and re-sorts
        the particles: read ``ids`` again to follow them."""
    @positions.setter
    def positions(self, x: npt.ArrayLike) -> None: ...
    @property
    def velocities(self) -> npt.NDArray[np.float64]:
        """Velocities, N × dim (a copy). Setting it replaces the fluid velocities (wall and
        nozzle rows are ignored) and re-evaluates the rates."""
    @velocities.setter
    def velocities(self, v: npt.ArrayLike) -> None: ...
    @property
    def density(self) -> npt.NDArray[np.float64]:
        """Densities at ``time``, N (a copy). Setting it replaces the fluid densities; the
        pressure follows from the equation of state, and each particle keeps its volume m/ρ,
        so its mass becomes ρ·V (as ``from_particles`` gives it)."""
    @density.setter
    def density(self, rho: npt.ArrayLike) -> None: ...
    @property
    def pressure(self) -> npt.NDArray[np.float64]:
        """Pressures at ``time``, N (a copy): for fluid the equation of state of ``density``;
        for walls Adami's extrapolation from the fluid at the last evaluation (the predicted
        state of the step's end); 0 for nozzle buffers. Setting it replaces the fluid pressures
        through the inverse equation of state (the density, and the mass ρ·V, as the
        ``density`` setter)."""
    @pressure.setter
    def pressure(self, p: npt.ArrayLike) -> None: ...
    @property
    def mass(self) -> npt.NDArray[np.float64]:
        """Particle masses, N (a copy)."""
    @property
    def kind(self) -> npt.NDArray[np.uint8]:
        """What each particle is: the values of ``sphjet.Kind`` (0 fluid, 1 wall, 2 nozzle buffer)."""
    @property
    def ids(self) -> npt.NDArray[np.uint64]:
        """Stable particle identities (the arrays are reordered by cell every step)."""
    @property
    def parameters(self) -> dict[str, Any]:
        """The resolved physical settings: the engine's model through serde. Keys: ``dim``,
        ``kernel``, ``dx``, ``h``, ``h_over_dx``, ``rho0``, ``gamma``, ``p0``, ``c0``,
        ``gravity``, ``rheology`` (``"inviscid"``, ``{"constant": η}`` or ``{"power_law":
        {"k", "n", "min", "max"}}``), ``viscosity`` (the largest η), ``viscous_form``,
        ``artificial_viscosity`` (``{"alpha", "beta"}``), ``artificial_stress``
        (``{"lambda1", "lambda2", "exponent"}``), ``xsph_epsilon``,
        ``density_diffusion_delta``, ``shifting`` (``{"scale", "tangential_at_surface"}``),
        ``surface_tension`` (σ), ``slip``, ``clamp_wall_pressure``, ``cfl``, ``force_factor``,
        ``viscous_factor`` and ``terms`` (the active terms' names). A term that is off is None."""
    @property
    def scene_toml(self) -> str:
        """The scene as a complete TOML template (every key; unset ones commented)."""
    def diagnostics(self) -> dict[str, Any]:
        """Kinetic energy, momentum, max |ρ/ρ0 − 1|, particle counts, time, step, Δt and the
        mass balance (``mass_initial``, ``mass_in``, ``mass_out``, ``particles_initial``,
        ``particles_in``, ``particles_out``), the disorder and the ejection record
        (``max_speed_over_run``, ``reference_speed``, ``ejected_particles``, ...); non-finite
        values as None, as in summary.json."""
    def crossings(self) -> npt.NDArray[np.float64]:
        """Outward probe crossings so far, one row each, columns ``CROSSING_COLUMNS``."""
    def nozzles(self) -> list[dict[str, Any]]:
        """Per nozzle: diameter, speed, number of lattice columns, particle mass, mass flux,
        released count."""
    def gauges(self) -> dict[str, npt.NDArray[np.float64]]:
        """The gauges' samples so far, as gauges.csv holds them: 1-D arrays keyed by column
        (``time``, ``NAME.pressure``, ..., ``NAME.elevation``); NaN where a gauge was dry."""

class StepState:
    """The state after a step, as run(callback=f) gives it to f: copies."""

    #: The gauges' samples so far, as ``Simulation.gauges()``.
    gauges: dict[str, npt.NDArray[np.float64]]
    #: The diagnostics of this state, as ``Simulation.diagnostics()``.
    diagnostics: dict[str, Any]
    time: float
    dt: float
    n_steps: int
    positions: npt.NDArray[np.float64]
    velocities: npt.NDArray[np.float64]
    density: npt.NDArray[np.float64]
    pressure: npt.NDArray[np.float64]
    mass: npt.NDArray[np.float64]
    kind: npt.NDArray[np.uint8]
    ids: npt.NDArray[np.uint64]

def scenes() -> list[str]:
    """Names of the built-in scenes."""
def set_threads(n: int | None) -> None:
    """The worker threads (1 to 4× the cores) of every simulation not given its own
    ``threads=``, from its next call on; None: back to all cores (or ``RAYON_NUM_THREADS``)."""
def scene_descriptions() -> list[tuple[str, str]]:
    """(name, one-line description) of each built-in scene."""
def show_scene(scene: str, overrides: dict[str, Any] | None = None) -> str:
    """The full TOML of a scene with overrides applied: every key, unset ones commented."""
def cli_main(argv: list[str]) -> tuple[int, Path | None]:
    """Run the command line on ``argv`` (argv[0] is the program name): (exit status, the
    output folder of ``sphjet run`` once it was created or resumed, else None)."""
def lattice_shear_moduli(kernel: str, h_over_dx: float, dim: int) -> tuple[float, float]:
    """The particle lattice's shear moduli under a uniform pressure P, over P: ``(c44,
    c_prime)`` for ``kernel`` (``"cubic"`` or ``"wendland2"``) at ``h_over_dx`` on the square
    (``dim`` = 2) or cubic (3) lattice. A liquid has none; the lattice's are not zero."""
