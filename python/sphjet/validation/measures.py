"""Measures shared by every validation run: the machine and thread count, the wall clock
around ``sim.run``, the settings that matter, one record per run, error norms, the observed
convergence order, particle disorder, and the step/time of an engine failure."""

from __future__ import annotations

import os
import platform
import re
import time
import tomllib
from pathlib import Path

import numpy as np

from ..kind import Kind


def threads() -> int:
    """Worker threads of the engine: rayon's global pool uses RAYON_NUM_THREADS or all cores."""
    env = os.environ.get("RAYON_NUM_THREADS")
    return int(env) if env and env.isdigit() and int(env) > 0 else (os.cpu_count() or 1)


def machine() -> dict:
    """CPU model, cores, threads, memory, system and Python of this machine."""
    model = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    mem = None
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemTotal"):
                mem = round(int(line.split()[1]) / 2**20, 1)
    except OSError:
        pass
    return {
        "cpu": model,
        "cores": os.cpu_count(),
        "threads": threads(),
        "memory_gib": mem,
        "system": f"{platform.system()} {platform.release()}",
        "python": platform.python_version(),
    }



class Clock:
    """Accumulates wall time spent inside ``sim.run`` (not in the Python analysis)."""

    def __init__(self):
        self.wall = 0.0

    def run(self, sim, t_end: float) -> None:
        t0 = time.perf_counter()
        try:
            sim.run(t_end=t_end)
        finally:
            self.wall += time.perf_counter() - t0


def settings(sim) -> dict:
    """The settings that matter, from the resolved scene and sim.parameters."""
    s = tomllib.loads(sim.scene_toml)
    p = sim.parameters
    t = s.get("terms", {})
    out = {
        "kernel": p["kernel"],
        "h_over_dx": p["h_over_dx"],
        "dx": p["dx"],
        "h": p["h"],
        "p0_factor": s["eos"].get("p0_factor"),
        "v_ref": s["eos"].get("v_ref"),
        "c0": p["c0"],
        "cfl": s["time"]["cfl"],
        "terms": list(p["terms"]),
        "artificial_viscosity": t.get("artificial_viscosity", {}) if t.get("artificial_viscosity", {}).get("enabled") else None,
        "artificial_stress": t.get("artificial_stress", {}).get("preset", "off"),
        "xsph": bool(t.get("xsph", {}).get("enabled", False)),
        "viscosity": s["fluid"].get("viscosity", 0.0),
        "rheology": s["fluid"].get("rheology", "newtonian"),
        "wall_slip": s.get("walls", {}).get("slip"),
        "density_diffusion": t.get("density_diffusion", {}).get("delta") if t.get("density_diffusion", {}).get("enabled") else None,
        "shifting": t.get("shifting", {}).get("coefficient") if t.get("shifting", {}).get("enabled") else None,
    }
    if s["fluid"].get("power_law"):
        out["power_law"] = s["fluid"]["power_law"]
    return out


def record(case, resolution, sim, clock, error_name, error, errors=None, **extra) -> dict:
    """One run's record: size, steps, time inside ``sim.run``, speed, the primary error and the others."""
    n, steps = int(sim.n_particles), int(sim.n_steps)
    rec = {
        "case": case,
        "resolution": resolution,
        "n_particles": n,
        "n_fluid": int(np.count_nonzero(np.asarray(sim.kind) == Kind.FLUID)),
        "n_steps": steps,
        "t_end": float(sim.time),
        "wall_seconds": clock.wall,
        "particle_steps_per_second": n * steps / clock.wall if clock.wall > 0 else float("nan"),
        "threads": threads(),
        "error_name": error_name,
        "error": float(error),
        "errors": {k: float(v) for k, v in (errors or {}).items()},
        "settings": settings(sim),
    }
    rec.update(extra)
    return rec


def rel_l2(u, ref) -> float:
    """‖u − ref‖₂ / ‖ref‖₂."""
    u, ref = np.asarray(u), np.asarray(ref)
    return float(np.sqrt(np.sum((u - ref) ** 2) / np.sum(ref**2)))


def convergence_order(resolutions, errors) -> float:
    """Observed order: least-squares slope of −log(error) against log(resolution)."""
    r = np.asarray(resolutions, float)
    e = np.asarray(errors, float)
    ok = np.isfinite(e) & (e > 0)
    if ok.sum() < 2:
        return float("nan")
    slope = np.polyfit(np.log(r[ok]), np.log(e[ok]), 1)[0]
    return float(-slope)


def rows_mean(y, u, dx):
    """Mean of u over particles in the same lattice row (y rounded to the spacing)."""
    key = np.round(y / dx - 0.5).astype(np.int64)
    ks, inv = np.unique(key, return_inverse=True)
    cnt = np.bincount(inv)
    return np.bincount(inv, y) / cnt, np.bincount(inv, u) / cnt


def time_label(t) -> str:
    """The key of a sampled time in per-time error dicts: ``t=0.1``."""
    return f"t={t:g}"


def _nn(x, box=None, chunk=256):
    """Nearest-neighbour distance of every point (minimum image on a periodic box)."""
    n = len(x)
    d = np.empty(n)
    for s in range(0, n, chunk):
        diff = x[s : s + chunk, None, :] - x[None, :, :]
        if box is not None:
            diff -= box * np.round(diff / box)
        r2 = np.einsum("ijk,ijk->ij", diff, diff)
        r2[np.arange(r2.shape[0]), np.arange(s, s + r2.shape[0])] = np.inf
        d[s : s + chunk] = np.sqrt(r2.min(axis=1))
    return d


def disorder(x, dx, box=None, h=None):
    """Particle disorder: the coefficient of variation (std/mean) of the nearest-neighbour
    distance over fluid particles that have a neighbour within the kernel support (isolated
    splash particles are counted apart); 0 on the initial lattice. Also min NN distance / Δx
    (pairing or clumping shows as a small value)."""
    if len(x) < 2:
        return {"nn_cv": float("nan"), "nn_min_over_dx": float("nan"), "n_isolated": int(len(x))}
    d = _nn(np.asarray(x), box)
    cutoff = 2 * (h if h is not None else 1.5 * dx)
    ok = d < cutoff
    dd = d[ok]
    return {
        "nn_cv": float(np.std(dd) / np.mean(dd)) if len(dd) else float("nan"),
        "nn_min_over_dx": float(dd.min() / dx) if len(dd) else float("nan"),
        "n_isolated": int(np.count_nonzero(~ok)),
    }


FAIL_RE = re.compile(r"step (\d+), t = ([0-9.eE+-]+) s")


def parse_failure(msg) -> tuple[int | None, float | None]:
    """(step, time) named in an engine error message, or (None, None)."""
    m = FAIL_RE.search(msg or "")
    return (int(m.group(1)), float(m.group(2))) if m else (None, None)

