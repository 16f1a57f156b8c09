"""The accuracy cases: each is a function ``case(resolution) -> record`` that builds a run
from a built-in scene with overrides, samples it at the reference times (successive
``sim.run(t_end=t)``) and returns one record (``measures.record``). ``CASES`` is the registry:
name → ``Case`` (function, resolution ladder, bound at the finest rung and its reason, the
characteristic length that the resolution counts particles across)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import partial
from typing import Callable

import numpy as np

from .. import Kind, Simulation, SimulationError
from .exact import (
    CHANNEL_TIMES,
    G_PL,
    H_PL,
    H_TANK,
    HYDRO_TIMES,
    L_CH,
    L_DAM,
    PL_TIMES,
    POWER_LAW,
    T_COMPARE,
    T_STEADY,
    TG_TIMES,
    U_MAX,
    V0_COUETTE,
    couette_series,
    poiseuille_series,
    power_law_clamped,
    power_law_consistency,
    power_law_exact,
    tg_exact_velocity,
)
from .measures import Clock, convergence_order, disorder, record, rel_l2, rows_mean, time_label
from .capillary import drop_oscillation, laplace, rayleigh_plateau, sheet_retraction
from .references import dam_references

# --------------------------------------------------------------------------------------
# Channel flows: Poiseuille and Couette (Morris et al. 1997)
# --------------------------------------------------------------------------------------

def channel_overrides(res, n_walls, h_over_dx=1.3):
    """dx = L/res; the periodic length is the scene's 0.4 mm or 8 dx, whichever is longer
    (the period must exceed 3 kernel supports, 6h = 7.8 dx); the domain is widened so every
    wall layer lies inside it."""
    dx = L_CH / res
    nx = max(int(round(4e-4 / dx)), int(math.floor(6 * h_over_dx)) + 1)
    lx = nx * dx
    pad = max(2e-4, (math.ceil(2 * h_over_dx) + 1) * dx)
    ov = {
        "dx": dx,
        "t_end": T_STEADY,
        "domain.min": [0.0, -pad],
        "domain.max": [lx, L_CH + pad],
        "block.0.max": [lx, L_CH],
    }
    for w in range(n_walls):
        ov[f"wall.{w}.max"] = [lx, L_CH]
    return ov


def _channel_case(case, scene, n_walls, exact, res, u_scale):
    ov = channel_overrides(res, n_walls)
    sim = Simulation.from_scene(scene, ov)
    clock = Clock()
    dx = ov["dx"]
    errors, profiles, mid = {}, {}, {}
    for t in CHANNEL_TIMES + [T_STEADY]:
        clock.run(sim, t)
        f = np.asarray(sim.kind) == Kind.FLUID
        y = sim.positions[f, 1]
        u = sim.velocities[f, 0]
        ue = exact(y, t)
        label = time_label(t) if t != T_STEADY else f"steady (t={T_STEADY:g})"
        errors[label] = rel_l2(u, ue)
        yr, ur = rows_mean(y, u, dx)
        profiles[label] = {"t": t, "y": yr.tolist(), "u": ur.tolist()}
        central = np.abs(yr - 0.5 * L_CH) <= 0.5 * dx + 1e-12
        mid[label] = float(np.mean(ur[central]) / u_scale) if central.any() else float(np.interp(0.5 * L_CH, yr, ur) / u_scale)
    return record(
        case,
        res,
        sim,
        clock,
        "max over compared times of the relative L2 error of u(y)",
        max(errors.values()),
        errors,
        profiles=profiles,
        mid_channel_u_over_scale=mid,
        max_density_deviation=sim.diagnostics()["max_density_deviation"],
        periodic_length=ov["domain.max"][0],
    )


def poiseuille(res):
    return _channel_case("poiseuille", "poiseuille-2d", 1, poiseuille_series, res, U_MAX)


def couette(res):
    return _channel_case("couette", "couette-2d", 2, couette_series, res, V0_COUETTE)


# --------------------------------------------------------------------------------------
# Taylor-Green vortex, Re = 100
# --------------------------------------------------------------------------------------

def taylor_green(res, overrides=None):
    ov = {"dx": 1.0 / res, "t_end": 2.0}
    ov.update(overrides or {})
    sim = Simulation.from_scene("taylor-green-2d", ov)
    rho0 = sim.parameters["rho0"]
    re = 1.0 * 1.0 / (sim.parameters["viscosity"] / rho0)
    b = -8 * np.pi**2 / re
    clock = Clock()
    ke0 = sim.diagnostics()["kinetic_energy"]
    hist_t, hist_ke = [0.0], [1.0]
    for t in TG_TIMES:
        clock.run(sim, t)
        hist_t.append(t)
        hist_ke.append(sim.diagnostics()["kinetic_energy"] / ke0)
    t_arr, ke = np.array(hist_t), np.array(hist_ke)
    exact = np.exp(2 * b * t_arr)
    rel = np.abs(ke / exact - 1)
    f = np.asarray(sim.kind) == Kind.FLUID
    x = sim.positions[f]
    v = sim.velocities[f]
    linf = float(np.max(np.linalg.norm(v - tg_exact_velocity(x, 2.0, b), axis=1)) / math.exp(2 * b))
    dev5 = t_arr[np.argmax(rel > 0.05)] if (rel > 0.05).any() else float("nan")
    i01 = int(np.argmin(np.abs(t_arr - 0.1)))
    errors = {
        "KE at t=2": float(rel[-1]),
        "KE at t=0.1": float(rel[i01]),
        "KE max over t<=2": float(rel.max()),
        "Linf velocity at t=2": linf,
    }
    return record(
        "taylor-green",
        res,
        sim,
        clock,
        "relative error of KE/KE0 against exp(2bt) at t = 2",
        errors["KE at t=2"],
        errors,
        reynolds=re,
        ke_history={"t": t_arr.tolist(), "ke_over_ke0": ke.tolist(), "exact": exact.tolist()},
        ke_over_ke0_t2=float(ke[-1]),
        exact_ke_over_ke0_t2=float(exact[-1]),
        first_time_ke_off_by_5pct=float(dev5),
        disorder=disorder(x, sim.parameters["dx"], box=np.array([1.0, 1.0])),
    )


# --------------------------------------------------------------------------------------
# Hydrostatic tank
# --------------------------------------------------------------------------------------

def hydrostatic(res):
    dx = H_TANK / res
    sim = Simulation.from_scene("hydrostatic-2d", {"dx": dx, "t_end": 1.0, "domain.min": [-0.1, -0.1]})
    clock = Clock()
    g = abs(sim.parameters["gravity"][1])
    rho0 = sim.parameters["rho0"]
    scale = rho0 * g * H_TANK
    history = {"t": [], "pressure_rms": [], "max_speed_over_sqrt_gH": []}
    for t in HYDRO_TIMES:
        clock.run(sim, t)
        f = np.asarray(sim.kind) == Kind.FLUID
        e = (sim.pressure[f] - rho0 * g * (H_TANK - sim.positions[f, 1])) / scale
        history["t"].append(t)
        history["pressure_rms"].append(float(np.sqrt(np.mean(e**2))))
        history["max_speed_over_sqrt_gH"].append(float(np.max(np.linalg.norm(sim.velocities[f], axis=1)) / math.sqrt(g * H_TANK)))
    f = np.asarray(sim.kind) == Kind.FLUID
    y = sim.positions[f, 1]
    p = sim.pressure[f]
    pe = rho0 * g * (H_TANK - y)
    err_rms = float(np.sqrt(np.mean((p - pe) ** 2)) / scale)
    err_max = float(np.max(np.abs(p - pe)) / scale)
    slope = float(np.polyfit(y, p, 1)[0] / (-rho0 * g))
    m = sim.mass[f]
    ke = float(0.5 * np.sum(m * np.sum(sim.velocities[f] ** 2, axis=1)))
    ke_rel = ke / float(np.sum(m) * g * H_TANK)
    vmax = float(np.max(np.linalg.norm(sim.velocities[f], axis=1)) / math.sqrt(g * H_TANK))
    yr, pr = rows_mean(y, p, dx)
    return record(
        "hydrostatic",
        res,
        sim,
        clock,
        "RMS |p − ρ0 g (H − y)| over fluid particles / (ρ0 g H), t = 1 s",
        err_rms,
        {"pressure RMS": err_rms, "pressure max": err_max, "KE / (M g H)": ke_rel, "max speed / sqrt(gH)": vmax},
        dp_dy_over_minus_rho0_g=slope,
        pressure_rows={"y": yr.tolist(), "p": pr.tolist()},
        history=history,
        field={
            "x": np.round(sim.positions[f, 0], 6).tolist(),
            "y": np.round(y, 6).tolist(),
            "p_error_over_rho0_g_H": np.round((p - pe) / scale, 5).tolist(),
        },
        spurious_ke_over_MgH=ke_rel,
        max_speed_over_sqrt_gH=vmax,
    )


# --------------------------------------------------------------------------------------
# Dam break, 2-D (Koshizuka & Oka 1996; Martin & Moyce 1952)
# --------------------------------------------------------------------------------------

def dam_front(sim, dx):
    """Surge front x/L: the largest x of fluid particles in the two layers nearest the floor
    (y < 2Δx), plus Δx/2 (a particle's half-spacing, so the front is exactly x/L = 1 at T = 0)."""
    f = np.asarray(sim.kind) == Kind.FLUID
    x = sim.positions[f]
    low = x[:, 1] < 2 * dx
    return float((x[low, 0].max() + 0.5 * dx) / L_DAM) if low.any() else float("nan")


def dam_break(res, overrides=None, t_after=None, case="dam-break"):
    """Front position against K&O (T ≤ 2.5, the primary error) and Martin & Moyce. With
    ``t_after``, the run continues to that time (s) for the stability numbers of claim 1."""
    dx = L_DAM / res
    ov = {"dx": dx, "t_end": 1.0}
    ov.update(overrides or {})
    sim = Simulation.from_scene("dam-break-2d", ov)
    g = abs(sim.parameters["gravity"][1])
    tscale = math.sqrt(2 * g / L_DAM)  # T = t sqrt(2g/L)
    refs = dam_references()
    compare_T = set()
    for ref in refs.values():
        compare_T.update(float(T) for T in ref["T"] if 0 < T <= T_COMPARE)
    curve_T = [0.1 * i for i in range(1, 31)]
    Ts = sorted(compare_T | set(round(T, 6) for T in curve_T))
    clock = Clock()
    front = {0.0: dam_front(sim, dx)}
    status, message = "ok", None
    try:
        for T in Ts:
            clock.run(sim, T / tscale)
            front[T] = dam_front(sim, dx)
    except (SimulationError, ValueError) as e:
        status, message = "blew up", str(e)
    errs = {}
    per_point = {}
    for key, ref in refs.items():
        rel = []
        for T, xr in zip(ref["T"], ref["x"]):
            if 0 < T <= T_COMPARE and float(T) in front:
                r = front[float(T)] / xr - 1
                rel.append(r)
                per_point.setdefault(key, []).append({"T": float(T), "ref": float(xr), "sim": front[float(T)], "rel": float(r)})
        errs[key] = float(np.max(np.abs(rel))) if rel else float("nan")
    extra = {}
    if t_after is not None and status == "ok":
        stats = [dam_state(sim, dx)]
        try:
            t = sim.time
            while t < t_after - 1e-12:
                t = min(t_after, t + 0.05)
                clock.run(sim, t)
                stats.append(dam_state(sim, dx))
        except (SimulationError, ValueError) as e:
            status, message = "blew up", str(e)
        # Up to t_after, or up to the last sample before a failure.
        extra["after"] = {
            "t": float(sim.time),
            "max_density_deviation": max(s["max_density_deviation"] for s in stats),
            "max_splash_height_m": max(s["max_y"] for s in stats),
            "max_particles_past_walls": max(s["past_walls"] for s in stats),
        }
    Tk = sorted(front)
    return record(
        case,
        res,
        sim,
        clock,
        "max relative error of front x/L against K&O 1996, 0 < T ≤ 2.5",
        errs["K&O 1996"],
        errs,
        status=status,
        message=message,
        front={"T": Tk, "x_over_L": [front[T] for T in Tk]},
        compared=per_point,
        mean_dt=float(sim.time / max(sim.n_steps, 1)),
        **extra,
    )


def dam_state(sim, dx):
    """Max density deviation, highest fluid particle and fluid particles past the wall planes."""
    f = np.asarray(sim.kind) == Kind.FLUID
    x = sim.positions[f]
    rho0 = sim.parameters["rho0"]
    past = int(np.count_nonzero((x[:, 0] < 0) | (x[:, 0] > 4 * L_DAM) | (x[:, 1] < 0)))
    return {
        "max_density_deviation": float(np.max(np.abs(sim.density[f] / rho0 - 1))),
        "max_y": float(x[:, 1].max()),
        "past_walls": past,
    }


# --------------------------------------------------------------------------------------
# Power-law Poiseuille
# --------------------------------------------------------------------------------------

def power_law(n, res):
    k = power_law_consistency(n)
    lim = POWER_LAW[n]
    ov = channel_overrides(res, 1)
    ov.update(
        {
            "t_end": PL_TIMES[-1],
            "fluid.rheology": "power-law",
            "fluid.power_law.consistency": k,
            "fluid.power_law.flow_index": n,
            "fluid.power_law.viscosity_min": lim["viscosity_min"],
            "fluid.power_law.viscosity_max": lim["viscosity_max"],
        }
    )
    sim = Simulation.from_scene("poiseuille-2d", ov)
    clock = Clock()
    errors, prev, change = {}, None, float("nan")
    for t in PL_TIMES:
        clock.run(sim, t)
        f = np.asarray(sim.kind) == Kind.FLUID
        order = np.argsort(sim.ids[f])
        y = sim.positions[f, 1][order]
        u = sim.velocities[f, 0][order]
        ue = power_law_exact(y, n, k)
        errors[time_label(t)] = rel_l2(u, ue)
        if prev is not None and len(prev) == len(u):
            change = float(np.sqrt(np.sum((u - prev) ** 2) / np.sum(ue**2)))
        prev = u
    uc = power_law_clamped(y, n, k, lim["viscosity_min"], lim["viscosity_max"])
    err = errors[time_label(PL_TIMES[-1])]
    if n < 1:
        band = (lim["viscosity_max"] / k) ** (1 / (n - 1)) * lim["viscosity_max"] / G_PL
    else:
        band = (lim["viscosity_min"] / k) ** (1 / (n - 1)) * lim["viscosity_min"] / G_PL
    yr, ur = rows_mean(y, u, ov["dx"])
    return record(
        f"power-law-n{n:g}",
        res,
        sim,
        clock,
        f"relative L2 error of the steady u(y) (t = {PL_TIMES[-1]:g} s) against the power-law solution",
        err,
        {
            "steady vs power law": err,
            "steady vs clamped model": rel_l2(u, uc),
            "clamped model vs power law": rel_l2(uc, ue),
            **{f"{key} (transient)": v for key, v in errors.items() if key != time_label(PL_TIMES[-1])},
        },
        flow_index=n,
        consistency=k,
        clamp_band_m=float(band),
        steady_change_last_interval=change,
        profile={"y": yr.tolist(), "u": ur.tolist()},
        u_max_sim=float(np.max(ur)),
        u_max_exact=float(power_law_exact(np.array([H_PL]), n, k)[0]),
    )


# --------------------------------------------------------------------------------------
# The case registry
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Case:
    """One accuracy case: ``function(resolution) -> record``, its resolution ladder, the bound
    on the primary error at the finest rung and where the bound comes from, and the length
    that the resolution counts particles across."""

    function: Callable[[int], dict]
    ladder: tuple[int, ...]
    bound: float
    reason: str
    characteristic_length: str


CASES: dict[str, Case] = {
    "poiseuille": Case(poiseuille, (10, 20, 40, 80), 0.01, "issue 3: L2 ≤ 1 % at every compared time", "channel width L = 1 mm"),
    "couette": Case(couette, (10, 20, 40, 80), 0.01, "issue 3: L2 ≤ 1 % at every compared time", "channel width L = 1 mm"),
    "taylor-green": Case(taylor_green, (25, 50, 100), 0.05, "issue 3: KE error at t = 2 ≤ 5 %", "box side L = 1 m"),
    "hydrostatic": Case(hydrostatic, (10, 20, 40, 80), 0.01, "issue 3: ≤ 1 % of ρ0 g H", "water depth H = 0.2 m"),
    "dam-break": Case(dam_break, (10, 20, 40, 80), 0.05, "issue 3: front within 5 % of K&O for T ≤ 2.5", "column width L = 0.146 m"),
    "power-law-n0.5": Case(partial(power_law, 0.5), (10, 20, 40), 0.02, "issue 3: ≤ 2 %", "channel width L = 1 mm"),
    "power-law-n1.5": Case(partial(power_law, 1.5), (10, 20, 40), 0.02, "issue 3: ≤ 2 %", "channel width L = 1 mm"),
    "laplace-2d": Case(partial(laplace, 2), (10, 15, 25, 40), 0.05, "issue 16: Δp within 5 % at R ≥ 40 Δx", "drop radius R = 1 mm"),
    "laplace-3d": Case(partial(laplace, 3), (4, 6, 10, 16), 0.05, "issue 16: Δp within 5 % at R ≥ 16 Δx", "drop radius R = 1 mm"),
    "drop-oscillation-2d": Case(partial(drop_oscillation, 2), (10, 15, 25, 40), 0.05, "issue 16: frequency within 5 %", "drop radius R = 1 mm"),
    "drop-oscillation-3d": Case(partial(drop_oscillation, 3), (4, 6, 10, 16), 0.05, "issue 16: frequency within 5 %", "drop radius R = 1 mm"),
    "rayleigh-plateau-kr0.5": Case(partial(rayleigh_plateau, 0.5), (4, 6, 9), 0.10, "issue 16: growth rate within 10 %", "column radius R = 0.5 mm"),
    "rayleigh-plateau-kr0.7": Case(partial(rayleigh_plateau, 0.7), (4, 6, 9), 0.10, "issue 16: growth rate within 10 %", "column radius R = 0.5 mm"),
    "sheet-retraction-2d": Case(sheet_retraction, (8, 12, 18), 0.10, "issue 16: Taylor–Culick speed within 10 % (e ≥ 8 Δx)", "sheet thickness e = 0.2 mm"),
}


def ladder(name, quick=False):
    """The resolutions of a case's ladder (``quick``: the two coarsest)."""
    return CASES[name].ladder[:2] if quick else CASES[name].ladder


def run_rung(name, res):
    """One rung of a case: its record (a task of its own under ``validate --workers``)."""
    return CASES[name].function(res)


def rung_line(name, rec):
    """The log line of one rung."""
    return (
        f"  {name:15s} res {rec['resolution']:4d}  N {rec['n_particles']:6d}  steps {rec['n_steps']:7d}  "
        f"{rec['wall_seconds']:7.2f} s  error {rec['error']:.4g}"
    )


def run_case(name, quick=False, log=print):
    """The records of one case over its ladder, one rung after another."""
    recs = []
    for res in ladder(name, quick):
        recs.append(run_rung(name, res))
        log(rung_line(name, recs[-1]))
    return recs


def case_summary(name, recs):
    """Orders, finest errors and whether the bound holds at the finest rung of ``recs``."""
    case = CASES[name]
    res = [r["resolution"] for r in recs]
    return {
        "case": name,
        "resolutions": res,
        "characteristic_length": case.characteristic_length,
        "error_name": recs[0]["error_name"],
        "order": convergence_order(res, [r["error"] for r in recs]),
        "orders": {k: convergence_order(res, [r["errors"][k] for r in recs]) for k in recs[0]["errors"]},
        "finest_error": recs[-1]["error"],
        "finest_errors": recs[-1]["errors"],
        "finest_wall_seconds": recs[-1]["wall_seconds"],
        "bound": case.bound,
        "bound_reason": case.reason,
        "bound_met_at_finest": bool(recs[-1]["error"] <= case.bound),
    }
