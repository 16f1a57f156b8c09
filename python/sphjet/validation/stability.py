"""The stability matrix (``sphjet validate --stability``): a fractional design over CFL,
h/Δx, K, artificial stress and XSPH, run on three hard scenes (the dam break's impact, the
Taylor-Green vortex in tension, a spinning disc that holds itself together by tension), each
run recorded with its outcome, density noise, energy and particle disorder."""

from __future__ import annotations

import math

import numpy as np

from .. import Kind, Simulation, SimulationError
from .exact import L_DAM
from .cases import dam_state
from .measures import Clock, disorder, parse_failure, settings, threads

# Fractional design: the L9(3^4) orthogonal array for CFL, h/dx, artificial stress and XSPH
# (XSPH on its 3-level column with a dummy level: 0 = off, 1 = on, 2 = on), crossed with
# K ∈ {10, 100}: 18 runs, every pair of factors balanced, and every L9 setting run at both K
# (a paired K comparison). Plus the scene's own settings and the paper's preset.
CFL_LEVELS = [0.25, 0.4, 0.6]
H_LEVELS = [1.0, 1.3, 1.5]
AS_LEVELS = ["off", "paper", "monaghan"]
XSPH_LEVELS = [False, True, True]
K_LEVELS = [10.0, 100.0]


def l9():
    """The rows of the L9(3^4) orthogonal array, as level indices."""
    rows = [(a, b, (a + b) % 3, (a + 2 * b) % 3) for a in range(3) for b in range(3)]
    # Orthogonality: every pair of columns shows each of the 9 level pairs exactly once.
    for c1 in range(4):
        for c2 in range(c1 + 1, 4):
            assert len({(r[c1], r[c2]) for r in rows}) == 9
    return rows


def stability_design():
    """The runs of the matrix: scene defaults, the paper's preset, then the L9 rows at each K."""
    runs = [{"label": "scene defaults", "factors": {}}]
    runs.append(
        {
            "label": "paper preset",
            "factors": {"cfl": 0.25, "h_over_dx": 1.0, "p0_factor": 10.0, "artificial_stress": "paper", "xsph": True},
        }
    )
    for i, (a, b, c, d) in enumerate(l9()):
        for K in K_LEVELS:
            runs.append(
                {
                    "label": f"L9-{i + 1} K={K:g}",
                    "l9_row": i + 1,
                    "factors": {
                        "cfl": CFL_LEVELS[a],
                        "h_over_dx": H_LEVELS[b],
                        "p0_factor": K,
                        "artificial_stress": AS_LEVELS[c],
                        "xsph": XSPH_LEVELS[d],
                    },
                }
            )
    return runs


def _factor_overrides(factors):
    ov = {}
    for key, value in factors.items():
        if key == "artificial_stress":
            ov["terms.artificial_stress.preset"] = value
        elif key == "xsph":
            ov["terms.xsph.enabled"] = bool(value)
        else:
            ov[key] = value
    return ov


# --- the three hard scenes ------------------------------------------------------------

# Each scene's run ends here (s): the dam break's impact and sloshing, the vortex down to a
# vanishing KE, the disc's 3 turns.
SCENE_T_END = {"dam-break": 3.0, "taylor-green": 5.0, "spinning-disc": 1.0}
STAB_DAM_RES = 10  # 10 particles across the column (dx = 14.6 mm): each run takes seconds
STAB_TG_RES = 32
DISC_R = 0.05
DISC_RES = 15  # particles per radius
DISC_V = 1.0  # rim speed (m/s): Ω = 20 rad/s
FRAGMENT_RADIUS = 1.1  # the disc has fragmented once its RMS radius exceeds this times the initial one


def spinning_disc_toml(dx, radius=DISC_R, v_ref=DISC_V):
    """A 2-D disc of water (square-lattice particles inside radius R, as one block per row), no
    gravity, no walls. The Python side gives it rigid rotation Ω = v_ref/R: its exact steady
    state keeps p = ρ0 Ω² (r² − R²)/2 < 0 inside, a sustained tension of ρ0 v_ref²/2 at the
    centre held by nothing but the liquid itself."""
    n = int(round(2 * radius / dx))
    blocks = []
    for j in range(n):
        yc = -radius + (j + 0.5) * dx
        inside = [i for i in range(n) if (-radius + (i + 0.5) * dx) ** 2 + yc**2 <= radius**2]
        if not inside:
            continue
        i0, i1 = inside[0], inside[-1]
        blocks.append(
            "[[block]]\n"
            f"min = [{-radius + i0 * dx!r}, {-radius + j * dx!r}]\n"
            f"max = [{-radius + (i1 + 1) * dx!r}, {-radius + (j + 1) * dx!r}]\n"
        )
    return f"""name = "spinning-disc-2d"
description = "2-D disc of water in rigid rotation, rim speed {v_ref} m/s: sustained negative pressure in its core"
dim = 2
dx = {dx!r}
h_over_dx = 1.3
kernel = "cubic"

[domain]
min = [-0.5, -0.5]
max = [0.5, 0.5]

[fluid]
rho0 = 1000.0
viscosity = 0.0

[eos]
p0_factor = 10.0
v_ref = {v_ref!r}

[terms.artificial_viscosity]
enabled = true
alpha = 0.02

[time]
t_end = 1.0
cfl = 0.25
output_interval = 0.1

""" + "\n".join(blocks)


def _energy_dam(sim):
    f = np.asarray(sim.kind) == Kind.FLUID
    m = sim.mass[f]
    g = abs(sim.parameters["gravity"][1])
    return float(0.5 * np.sum(m * np.sum(sim.velocities[f] ** 2, axis=1)) + np.sum(m * g * sim.positions[f, 1]))


def _angular_momentum(sim):
    f = np.asarray(sim.kind) == Kind.FLUID
    x, v, m = sim.positions[f], sim.velocities[f], sim.mass[f]
    return float(np.sum(m * (x[:, 0] * v[:, 1] - x[:, 1] * v[:, 0])))


#: The stability matrix and the paper's claims vary the paper's factors on its model: the
#: delta-SPH term that dam-break-2d enables (for usable wall pressure, since commit d7af88c,
#: 2026-12-18) would mask them, so their dam breaks run without it.
PAPER_MODEL = {"terms.density_diffusion.enabled": False}


def _stability_run(scene, factors, label):
    """One run of a stability scene; returns its record."""
    ov = _factor_overrides(factors)
    if scene == "dam-break":
        dx = L_DAM / STAB_DAM_RES
        ov.update({"dx": dx, "t_end": SCENE_T_END[scene], **PAPER_MODEL})
        sim = Simulation.from_scene("dam-break-2d", ov)
        samples = [0.25 * i for i in range(1, 13)]
        box = None
        e0 = _energy_dam(sim)
    elif scene == "taylor-green":
        dx = 1.0 / STAB_TG_RES
        ov.update({"dx": dx, "t_end": SCENE_T_END[scene]})
        sim = Simulation.from_scene("taylor-green-2d", ov)
        samples = [0.25 * i for i in range(1, 21)]
        box = np.array([1.0, 1.0])
        re = 1.0 / (sim.parameters["viscosity"] / sim.parameters["rho0"])
        b = -8 * np.pi**2 / re
        ke0 = sim.diagnostics()["kinetic_energy"]
    elif scene == "spinning-disc":
        dx = DISC_R / DISC_RES
        ov.update({"t_end": SCENE_T_END[scene]})
        sim = Simulation.from_toml(spinning_disc_toml(dx), ov)
        x = sim.positions
        omega = DISC_V / DISC_R
        sim.velocities = np.stack([-omega * x[:, 1], omega * x[:, 0]], axis=1)
        samples = [0.025 * i for i in range(1, 41)]
        box = None
        ke0 = sim.diagnostics()["kinetic_energy"]
        l0 = _angular_momentum(sim)
        r0 = float(np.sqrt(np.mean(np.sum(x**2, axis=1))))
    else:
        raise ValueError(scene)
    rho0 = sim.parameters["rho0"]
    h = sim.parameters["h"]
    clock = Clock()
    status, message = "survived", None
    dmax_hist, drms_hist, core_p, t_hist, cv_hist, radius_hist, e_hist, core_cv = [], [], [], [], [], [], [], []
    try:
        for t in samples:
            clock.run(sim, t)
            f = np.asarray(sim.kind) == Kind.FLUID
            dev = np.abs(sim.density[f] / rho0 - 1)
            t_hist.append(t)
            dmax_hist.append(float(dev.max()))
            drms_hist.append(float(np.sqrt(np.mean(dev**2))))
            cv_hist.append(disorder(sim.positions[f], dx, box, h)["nn_cv"])
            if scene == "dam-break":
                e_hist.append(_energy_dam(sim) / e0 - 1)
            else:
                e_hist.append(sim.diagnostics()["kinetic_energy"] / ke0)
            if scene == "spinning-disc":
                x = sim.positions[f]
                r = np.linalg.norm(x - x.mean(axis=0), axis=1)
                radius_hist.append(float(np.sqrt(np.mean(r**2)) / r0))
                core = r < 0.5 * DISC_R
                core_p.append(float(np.mean(sim.pressure[f][core])) if core.any() else float("nan"))
                core_cv.append(disorder(x[core], dx, None, h)["nn_cv"] if core.sum() > 2 else float("nan"))
    except (SimulationError, ValueError) as e:
        status, message = "blew up", str(e)
    f = np.asarray(sim.kind) == Kind.FLUID
    x = sim.positions[f]
    finite = bool(np.all(np.isfinite(x)) and np.all(np.isfinite(sim.velocities[f])))
    fail_step, fail_time = parse_failure(message)
    rec = {
        "scene": scene,
        "label": label,
        "factors": factors,
        "status": status,
        "message": message,
        "fail_step": fail_step,
        "fail_time": fail_time,
        "t_reached": float(sim.time),
        "n_particles": int(sim.n_particles),
        "n_steps": int(sim.n_steps),
        "wall_seconds": clock.wall,
        "mean_dt": float(sim.time / max(sim.n_steps, 1)),
        "threads": threads(),
        "density_noise_max": max(dmax_hist) if dmax_hist else float("nan"),
        "density_noise_rms": drms_hist[-1] if drms_hist else float("nan"),
        "density_noise_rms_max": max(drms_hist) if drms_hist else float("nan"),
        "disorder_max": float(np.nanmax(cv_hist)) if cv_hist else float("nan"),
        "history": {"t": t_hist, "density_noise_max": dmax_hist, "density_noise_rms": drms_hist, "nn_cv": cv_hist, "energy": e_hist},
        "settings": settings(sim),
    }
    rec.update(disorder(x, dx, box, h) if finite else {"nn_cv": float("nan"), "nn_min_over_dx": float("nan"), "n_isolated": None})
    # Energy that grows has a spurious source: the dam break's E = KE + PE can only be
    # dissipated (beyond a few per cent of elastic energy), the Taylor-Green KE only decays,
    # and the disc's KE only drops (artificial viscosity) or trades a few per cent with the
    # elastic energy of its breathing.
    if scene == "dam-break":
        grew = max(e_hist, default=0.0) > 0.05
        rec["energy_max_gain"] = max(e_hist, default=0.0)
    elif scene == "taylor-green":
        # KE/KE0 rising by more than 1 % of KE0 between two samples (0.25 s apart, over which
        # the exact KE falls by a third); relative rises of an already vanished KE are noise.
        steps = [b - a for a, b in zip([1.0] + e_hist[:-1], e_hist)]
        grew = max(steps, default=0.0) > 0.01
        rec["energy_max_gain"] = max(steps, default=0.0)
    else:
        grew = max(e_hist, default=1.0) - 1 > 0.05
        rec["energy_max_gain"] = max(e_hist, default=1.0) - 1
    rec["energy_grew"] = bool(grew)
    if not finite:
        rec["energy_drift"] = float("nan")
    elif scene == "dam-break":
        # (KE + PE − E0)/E0, PE above the floor: artificial viscosity dissipates, so < 0.
        rec["energy_drift"] = (_energy_dam(sim) - e0) / e0
        rec["energy_name"] = "(E − E0)/E0, E = KE + PE"
        st = dam_state(sim, dx)
        rec["max_y_end"] = st["max_y"]
        rec["particles_past_walls_end"] = st["past_walls"]
    elif scene == "taylor-green":
        ke = sim.diagnostics()["kinetic_energy"] / ke0
        exact = math.exp(2 * b * sim.time)
        rec["energy_drift"] = ke / exact - 1
        rec["energy_name"] = "KE/KE_exact − 1 at the end"
        rec["ke_over_ke0_end"] = ke
        rec["exact_ke_over_ke0_end"] = exact
    else:
        rec["energy_drift"] = sim.diagnostics()["kinetic_energy"] / ke0 - 1
        rec["energy_name"] = "KE/KE0 − 1 at the end"
        rec["angular_momentum_drift"] = _angular_momentum(sim) / l0 - 1
        rr = np.linalg.norm(x - x.mean(axis=0), axis=1)
        rec["rms_radius_growth"] = float(np.sqrt(np.mean(rr**2)) / r0 - 1)
        rec["history"]["rms_radius_over_initial"] = radius_hist
        rec["history"]["core_pressure"] = core_p
        rec["history"]["core_nn_cv"] = core_cv
        # Disorder of the core (r < R/2, under tension, no free surface): the tensile-instability measure.
        i01 = int(np.argmin(np.abs(np.array(t_hist) - 0.1))) if t_hist else None
        rec["core_disorder_t0.1"] = core_cv[i01] if i01 is not None and len(core_cv) > i01 else float("nan")
        # The disc holds together while its RMS radius stays within 10 % of the initial one.
        big = [t for t, r in zip(t_hist, radius_hist) if r > FRAGMENT_RADIUS]
        rec["fragment_time"] = big[0] if big else (fail_time if fail_time is not None else None)
        pc = np.array(core_p)
        pc = pc[: len([r for r in radius_hist if r <= FRAGMENT_RADIUS])]
        # Mean of ρ0 Ω² (r² − R²)/2 over the core r < R/2 (mean r² = R²/8): −(7/16) ρ0 Ω² R².
        exact_core = -7.0 / 16.0 * rho0 * (DISC_V / DISC_R) ** 2 * DISC_R**2
        # Over the samples while the disc holds together.
        rec["core_pressure_mean_intact"] = float(np.mean(pc)) if len(pc) else float("nan")
        rec["core_pressure_exact"] = float(exact_core)
    return rec


STABILITY_SCENES = ["dam-break", "taylor-green", "spinning-disc"]


def stability_runs(quick=False, scenes=STABILITY_SCENES):
    """The (scene, design run) pairs of the matrix (``quick``: each scene's first two runs,
    the scene's and the paper's settings)."""
    design = stability_design()
    if quick:
        design = design[:2]
    return [(scene, run) for scene in scenes for run in design]


def stability_rung(scene, run):
    """One run of the matrix: its record (a task of its own under ``validate --workers``)."""
    rec = _stability_run(scene, run["factors"], run["label"])
    if "l9_row" in run:
        rec["l9_row"] = run["l9_row"]
    return rec


def stability_line(rec):
    """The log line of one stability run."""
    when = f" at step {rec['fail_step']}, t = {rec['fail_time']:.4g} s" if rec["fail_step"] is not None else ""
    return (
        f"  {rec['scene']:13s} {rec['label']:18s} {rec['status']}{when}  {rec['wall_seconds']:6.2f} s  "
        f"dρ max {rec['density_noise_max']:.3g}  disorder {rec['nn_cv']:.3g}  energy {rec['energy_drift']:+.3g}"
    )


def run_stability(quick=False, log=print, scenes=STABILITY_SCENES):
    """Records of the design on each scene, one run after another."""
    out = []
    for scene, run in stability_runs(quick, scenes):
        out.append(stability_rung(scene, run))
        log(stability_line(out[-1]))
    return out
