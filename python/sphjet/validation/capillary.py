"""The surface-tension cases: a drop at rest (Laplace pressure), started as a square or cube
so that it must first relax to a disc or sphere; an oscillating drop (Rayleigh's frequency,
Lamb's damping); a retracting sheet (Taylor–Culick's speed); and a periodic liquid column
(Rayleigh–Plateau growth rate and pinch-off). Each builds a built-in scene with overrides and
returns one record (``measures.record``); a run that fails part-way is measured on the samples
before the failure and its record says so (``status``, ``message``)."""

from __future__ import annotations

import math

import numpy as np

from .. import Kind, Simulation, SimulationError
from .exact import (
    E_SHEET,
    R_JET,
    RP_EPSILON,
    RP_T_END,
    bessel_i,
    rayleigh_plateau_rate,
    L_SHEET,
    LAPLACE_AVERAGE_FROM,
    LAPLACE_TIMES,
    SHEET_TIMES,
    OSC_EPSILON,
    OSC_TIMES,
    R_DROP,
    lamb_damping,
    laplace_pressure,
    rayleigh_frequency,
    taylor_culick,
    viscous_drop_mode,
)
from .measures import Clock, record


def run_sampled(sim, clock, times, sample):
    """Run to each of ``times`` in turn and call ``sample(t)`` after each. A run that fails ends
    the loop: the caller measures the samples taken before, and the record says it failed.
    Returns (status, message): ("ok", None), or ("blew up", the engine's error)."""
    for t in times:
        try:
            clock.run(sim, t)
        except (SimulationError, ValueError) as e:
            return "blew up", str(e)
        sample(t)
    return "ok", None


def drop_state(sim):
    """Centre, equivalent radius (from the fluid volume Σ m/ρ), and the fluid arrays."""
    f = np.asarray(sim.kind) == Kind.FLUID
    x = sim.positions[f]
    m = sim.mass[f]
    rho = sim.density[f]
    c = (m[:, None] * x).sum(axis=0) / m.sum()
    vol = float(np.sum(m / rho))
    dim = x.shape[1]
    r_eq = math.sqrt(vol / math.pi) if dim == 2 else (3 * vol / (4 * math.pi)) ** (1 / 3)
    return c, r_eq, x, f


def inner_pressure(sim):
    """(mean pressure inside r < R/2, R_eq, max |u|, roundness): roundness is the standard
    deviation of the outermost particles' distances from the centre over Δx."""
    c, r_eq, x, f = drop_state(sim)
    r = np.linalg.norm(x - c, axis=1)
    p = sim.pressure[f]
    inner = r < 0.5 * r_eq
    speed = float(np.max(np.linalg.norm(sim.velocities[f], axis=1)))
    dx = sim.parameters["dx"]
    outer = r > r.max() - 1.5 * dx
    return float(np.mean(p[inner])), r_eq, speed, float(np.std(r[outer]) / dx)


def laplace(dim, res, overrides=None):
    """A square (cube) of the disc's (sphere's) area (volume), R = 1 mm and R/Δx = ``res``,
    relaxed at rest; the pressure inside against σ/R (2-D) or 2σ/R (3-D) of the equivalent
    radius, and the spurious currents left (capillary number μ max|u| / σ). The pressure is
    averaged over the particles inside R/2 and over the samples of the last third of the
    run (t ≥ 20 ms), which spans many acoustic periods 2R/c0 of the drop."""
    dx = R_DROP / res
    side_cells = round((math.sqrt(math.pi) if dim == 2 else (4 * math.pi / 3) ** (1 / 3)) * res)
    half = 0.5 * side_cells * dx
    ov = {"dx": dx, "block.0.min": [-half] * dim, "block.0.max": [half] * dim, "t_end": LAPLACE_TIMES[-1]}
    ov.update(overrides or {})
    sim = Simulation.from_scene(f"laplace-{dim}d", ov)
    sigma = sim.parameters["surface_tension"]
    mu = sim.parameters["viscosity"]
    clock = Clock()
    history = {"t": [], "p_inner_over_exact": [], "capillary_number": [], "roundness_over_dx": []}
    t_avg = LAPLACE_AVERAGE_FROM

    def sample(t):
        p_in, r_eq, speed, round_dx = inner_pressure(sim)
        history["t"].append(t)
        history["p_inner_over_exact"].append(p_in / laplace_pressure(sigma, r_eq, dim))
        history["capillary_number"].append(mu * speed / sigma)
        history["roundness_over_dx"].append(round_dx)

    status, message = run_sampled(sim, clock, LAPLACE_TIMES, sample)
    late = np.array(history["t"]) >= t_avg - 1e-12
    if status == "ok" and late.any():
        ratio = float(np.mean(np.array(history["p_inner_over_exact"])[late]))
        spread = float(np.std(np.array(history["p_inner_over_exact"])[late]))
        ca = float(np.max(np.array(history["capillary_number"])[late]))
    else:
        ratio = spread = ca = float("nan")
    p_in, r_eq, speed, round_dx = inner_pressure(sim)
    exact = laplace_pressure(sigma, r_eq, dim)
    err = abs(ratio - 1)
    return record(
        f"laplace-{dim}d",
        res,
        sim,
        clock,
        f"|Δp/Δp_exact − 1|, Δp the pressure inside r < R/2 averaged over t ≥ {t_avg:g} s",
        err,
        {"Laplace pressure": err, "capillary number": ca, "pressure spread over the average": spread},
        r_eq_m=r_eq,
        r_over_dx=r_eq / dx,
        delta_p_over_exact=ratio,
        delta_p_exact_pa=exact,
        capillary_number=ca,
        roundness_over_dx=round_dx,
        history=history,
        max_density_deviation=sim.diagnostics()["max_density_deviation"],
        status=status,
        message=message,
    )


def mode2_moment(sim):
    """Q = Σ m [x² − mean of the other axes' squares] about the centre of mass: the mode-2
    deformation along x (linear in its amplitude), over the fluid mass."""
    f = np.asarray(sim.kind) == Kind.FLUID
    x = sim.positions[f]
    m = sim.mass[f]
    c = (m[:, None] * x).sum(axis=0) / m.sum()
    d = x - c
    other = np.mean(d[:, 1:] ** 2, axis=1)
    return float(np.sum(m * (d[:, 0] ** 2 - other)) / m.sum())


def fit_damped_cosine(t, q, omega_guess, gamma_guess):
    """Least-squares fit of q(t) = e^(−γt) (a cos ωt + b sin ωt) + c: for each (ω, γ) the
    fit is linear in (a, b, c); (ω, γ) minimise the residual, found on a grid around the
    guesses and refined on finer grids. Returns (ω, γ, relative RMS residual)."""
    t, q = np.asarray(t, float), np.asarray(q, float)

    def residuals(om, ga):
        e = np.exp(-ga[None, :, None] * t[None, None, :])
        wt = om[:, None, None] * t[None, None, :]
        basis = np.stack(np.broadcast_arrays(e * np.cos(wt), e * np.sin(wt), np.ones_like(e * wt)), axis=-1)
        # Normal equations for every (ω, γ) at once.
        ata = np.einsum("ijtk,ijtl->ijkl", basis, basis)
        atq = np.einsum("ijtk,t->ijk", basis, q)
        coef = np.linalg.solve(ata, atq[..., None])[..., 0]
        fit = np.einsum("ijtk,ijk->ijt", basis, coef)
        return np.sum((fit - q) ** 2, axis=-1)

    om_lo, om_hi = 0.5 * omega_guess, 1.5 * omega_guess
    ga_lo, ga_hi = 0.0, 5.0 * gamma_guess + 0.2 * omega_guess
    for _ in range(4):
        om = np.linspace(om_lo, om_hi, 61)
        ga = np.linspace(ga_lo, ga_hi, 41)
        r = residuals(om, ga)
        i, j = np.unravel_index(np.argmin(r), r.shape)
        dom, dga = om[1] - om[0], ga[1] - ga[0]
        om_lo, om_hi = om[i] - 2 * dom, om[i] + 2 * dom
        ga_lo, ga_hi = max(0.0, ga[j] - 2 * dga), ga[j] + 2 * dga
    best = float(r[i, j])
    scale = float(np.sum((q - q.mean()) ** 2)) or 1.0
    return float(om[i]), float(ga[j]), math.sqrt(best / scale)


def drop_fit(t, q, sigma, rho0, nu, r_eq, dim):
    """Frequency and decay rate of a mode-2 moment series q(t) from a damped-cosine fit, against
    the viscous drop's exact linear mode, Rayleigh's inviscid frequency and Lamb's rate."""
    omega_r = rayleigh_frequency(2, sigma, rho0, r_eq, dim)
    gamma_l = lamb_damping(2, nu, r_eq, dim)
    mode = viscous_drop_mode(2, sigma, rho0, nu, r_eq, dim)
    omega_x, gamma_x = mode.imag, -mode.real
    om, ga, resid = fit_damped_cosine(np.asarray(t), np.asarray(q), omega_x, gamma_x)
    return {
        "errors": {
            "frequency": abs(om / omega_x - 1),
            "damping rate": abs(ga / gamma_x - 1),
            "frequency against Rayleigh": abs(om / omega_r - 1),
            "damping rate against Lamb": abs(ga / gamma_l - 1),
            "fit residual": resid,
        },
        "omega": om,
        "omega_exact": omega_x,
        "omega_rayleigh": omega_r,
        "damping_rate": ga,
        "damping_rate_exact": gamma_x,
        "damping_rate_lamb": gamma_l,
    }


def drop_oscillation(dim, res, overrides=None):
    """A drop of R = 1 mm, R/Δx = ``res``, started as an ellipse (prolate spheroid) of mode-2
    amplitude ε at rest: the frequency and decay rate of its mode-2 moment, from a damped-cosine
    fit over the run, against the exact linear mode of a viscous drop (``exact.viscous_drop_mode``),
    with Rayleigh's inviscid frequency and Lamb's small-viscosity rate beside them."""
    dx = R_DROP / res
    a = R_DROP * (1 + OSC_EPSILON)
    b = R_DROP / (1 + OSC_EPSILON) if dim == 2 else R_DROP / math.sqrt(1 + OSC_EPSILON)
    ov = {"dx": dx, "block.0.min": [-a] + [-b] * (dim - 1), "block.0.max": [a] + [b] * (dim - 1)}
    ov.update(overrides or {})
    sim = Simulation.from_scene(f"drop-oscillation-{dim}d", ov)
    prm = sim.parameters
    sigma, rho0, mu = prm["surface_tension"], prm["rho0"], prm["viscosity"]
    clock = Clock()
    _, r_eq, _, _ = drop_state(sim)
    t_s, q_s = [0.0], [mode2_moment(sim)]

    def sample(t):
        t_s.append(t)
        q_s.append(mode2_moment(sim))

    status, message = run_sampled(sim, clock, OSC_TIMES, sample)
    _, r_eq, _, _ = drop_state(sim)
    t_arr, q_arr = np.array(t_s), np.array(q_s)
    fit = drop_fit(t_arr, q_arr, sigma, rho0, mu / rho0, r_eq, dim)
    return record(
        f"drop-oscillation-{dim}d",
        res,
        sim,
        clock,
        "|ω/ω_exact − 1|, ω from a damped-cosine fit of the mode-2 moment, ω_exact the viscous drop's linear mode",
        fit["errors"]["frequency"],
        fit["errors"],
        r_eq_m=r_eq,
        r_over_dx=r_eq / dx,
        **{k: v for k, v in fit.items() if k != "errors"},
        moment={"t": t_arr.tolist(), "q": q_arr.tolist()},
        max_density_deviation=sim.diagnostics()["max_density_deviation"],
        status=status,
        message=message,
    )


def sheet_tips(sim):
    """x of the sheet's two ends: the extreme fluid particles, plus/minus Δx/2."""
    f = np.asarray(sim.kind) == Kind.FLUID
    x = sim.positions[f, 0]
    half = 0.5 * sim.parameters["dx"]
    return float(x.min() - half), float(x.max() + half)


def rim_centroids(sim, thickness):
    """x of the centroid of each edge's rim (left, right): the fluid from the tip inward, past
    the rim's thickest Δx-wide slice, to the first slice no thicker than 1.2 e, where the rim has
    joined the flat sheet (nan before a rim thicker than that has formed). The rim's centre
    moves at the Taylor–Culick speed; its tip trails it by the rim's growing radius."""
    f = np.asarray(sim.kind) == Kind.FLUID
    x, y = sim.positions[f, 0], sim.positions[f, 1]
    dx = sim.parameters["dx"]
    out = []
    for sign in (-1.0, 1.0):
        # Distance inward from this edge's tip, slice by slice.
        depth = (sign * x).max() - sign * x
        k = (depth / dx).astype(int)
        n = int(k.max()) + 1
        lo = np.full(n, np.inf)
        hi = np.full(n, -np.inf)
        np.minimum.at(lo, k, y)
        np.maximum.at(hi, k, y)
        thick = np.where(np.isfinite(lo), hi - lo + dx, 0.0)
        # The rim's front slices are thin too (it is round): the neck lies inward of the rim's
        # thickest slice, the thickest of this edge's half of the sheet.
        near = thick[: max(1, n // 2)]
        top = int(np.argmax(near))
        if near[top] <= 1.2 * thickness:
            out.append(float("nan"))
            continue
        flat = np.nonzero(thick[top:] <= 1.2 * thickness)[0]
        end = top + flat[0] if len(flat) else n
        out.append(float(x[k < end].mean()))
    return out[0], out[1]


def sheet_retraction(res, overrides=None):
    """A sheet of thickness e = 0.2 mm (e/Δx = ``res``) and length 6 mm, at rest with two free
    edges: the speed of each edge's rim, its centroid's retraction fitted over the second half of
    the run (the rim has formed by then), against Taylor–Culick's sqrt(2σ/(ρe)). The tips'
    speed is recorded beside it."""
    dx = E_SHEET / res
    half_l = 0.5 * L_SHEET
    ov = {
        "dx": dx,
        "domain.min": [-0.005, -0.004],
        "domain.max": [0.005, 0.004],
        "viscosity": 0.01,
        "block.0.min": [-half_l, -0.5 * E_SHEET],
        "block.0.max": [half_l, 0.5 * E_SHEET],
    }
    ov.update(overrides or {})
    sim = Simulation.from_scene("sheet-retraction-2d", ov)
    prm = sim.parameters
    v_tc = taylor_culick(prm["surface_tension"], prm["rho0"], E_SHEET)
    clock = Clock()
    samples = {"t": [], "tip_left": [], "tip_right": [], "rim_left": [], "rim_right": []}

    def sample(t):
        lo, hi = sheet_tips(sim)
        cl, cr = rim_centroids(sim, E_SHEET)
        for key, v in zip(samples, (t, lo, hi, cl, cr)):
            samples[key].append(v)

    sample(0.0)
    status, message = run_sampled(sim, clock, SHEET_TIMES, sample)
    t_arr = np.array(samples["t"])
    late = t_arr >= 0.5 * SHEET_TIMES[-1]

    def speed(key, sign):
        """Retraction speed of one series over the late samples (nan with fewer than 3)."""
        y = np.array(samples[key])
        ok = late & np.isfinite(y)
        return float(sign * np.polyfit(t_arr[ok], y[ok], 1)[0]) if ok.sum() >= 3 else float("nan")

    rim = {"left": speed("rim_left", 1.0), "right": speed("rim_right", -1.0)}
    tip = {"left": speed("tip_left", 1.0), "right": speed("tip_right", -1.0)}
    v_rim = 0.5 * (rim["left"] + rim["right"])
    v_tip = 0.5 * (tip["left"] + tip["right"])
    err = abs(v_rim / v_tc - 1)
    return record(
        "sheet-retraction-2d",
        res,
        sim,
        clock,
        "|V/V_TC − 1|, V the mean speed of the two rims' centroids over the second half of the run",
        err,
        {"retraction speed": err, "left rim": abs(rim["left"] / v_tc - 1), "right rim": abs(rim["right"] / v_tc - 1), "tips": abs(v_tip / v_tc - 1)},
        e_over_dx=E_SHEET / dx,
        speed=v_rim,
        tip_speed=v_tip,
        speed_taylor_culick=v_tc,
        rim_speeds=rim,
        tip_speeds=tip,
        retraction=samples,
        max_density_deviation=sim.diagnostics()["max_density_deviation"],
        status=status,
        message=message,
    )


def column_profile(sim, length, nbins):
    """Radius of each slice of the periodic column from its fluid volume, R = sqrt(V/(π Δz)),
    and the slices' volumes, over ``nbins`` slices of [0, length)."""
    f = np.asarray(sim.kind) == Kind.FLUID
    z = np.mod(sim.positions[f, 2], length)
    vol = sim.mass[f] / sim.density[f]
    dz = length / nbins
    v = np.bincount(np.minimum((z / dz).astype(int), nbins - 1), weights=vol, minlength=nbins)
    return np.sqrt(v / (math.pi * dz)), v


def column_pieces(volumes):
    """The volumes of the column's pieces: runs of non-empty slices, the run through z = 0
    joined to the one that wraps around. One piece while the column is whole."""
    occupied = volumes > 0
    if occupied.all():
        return [float(volumes.sum())]
    start = int(np.argmin(occupied))  # an empty slice: runs are read from there around
    order = np.roll(np.arange(len(volumes)), -start)
    pieces, current = [], 0.0
    for i in order:
        if occupied[i]:
            current += volumes[i]
        elif current > 0:
            pieces.append(float(current))
            current = 0.0
    if current > 0:
        pieces.append(float(current))
    return pieces


def rayleigh_plateau(kr, res, overrides=None):
    """A liquid column of R = 0.5 mm (R/Δx = ``res``), periodic over one wavelength 2π/k,
    started with the velocity of its growing mode at kR (potential flow φ ∝ I0(kr) cos kz,
    surface speed ε R s): the growth rate of the slices' radius mode against Rayleigh's, and
    the pieces after pinch-off (main drop and satellites, against one wavelength's volume)."""
    dx = R_JET / res
    cells = max(round(2 * math.pi / kr * res), 8)
    length = cells * dx
    kr_actual = 2 * math.pi * R_JET / length
    ov = {
        "dx": dx,
        "domain.max": [0.0016, 0.0016, length],
        "block.0.min": [-R_JET, -R_JET, 0.0],
        "block.0.max": [R_JET, R_JET, length],
        "t_end": RP_T_END,
    }
    ov.update(overrides or {})
    sim = Simulation.from_scene("rayleigh-plateau-3d", ov)
    prm = sim.parameters
    sigma, rho0 = prm["surface_tension"], prm["rho0"]
    s_exact = rayleigh_plateau_rate(sigma, rho0, R_JET, kr_actual)
    k = 2 * math.pi / length
    x = sim.positions
    f = np.asarray(sim.kind) == Kind.FLUID
    r = np.hypot(x[:, 0], x[:, 1])
    amp = s_exact * RP_EPSILON * R_JET / (k * float(bessel_i(1, kr_actual)))
    v = np.zeros_like(x)
    ur = amp * k * bessel_i(1, k * r) * np.cos(k * x[:, 2])
    with np.errstate(invalid="ignore", divide="ignore"):
        cos_t, sin_t = np.where(r > 0, x[:, 0] / r, 0.0), np.where(r > 0, x[:, 1] / r, 0.0)
    v[:, 0], v[:, 1] = ur * cos_t, ur * sin_t
    v[:, 2] = -amp * k * bessel_i(0, k * r) * np.sin(k * x[:, 2])
    v[~f] = 0.0
    sim.velocities = v
    clock = Clock()
    nbins = cells
    zc = (np.arange(nbins) + 0.5) * length / nbins
    t_s, zeta, r_min = [0.0], [0.0], [R_JET]
    t_pinch = None
    times, t = [], 0.0
    while t < RP_T_END - 1e-12:
        t = min(RP_T_END, t + 2.5e-4)
        times.append(t)

    def sample(t):
        nonlocal t_pinch
        radius, vols = column_profile(sim, length, nbins)
        t_s.append(t)
        zeta.append(float(2 * np.mean(radius * np.cos(k * zc))))
        r_min.append(float(radius.min()))
        # One wavelength of a periodic column: the first empty slice is the pinch-off.
        if t_pinch is None and not (vols > 0).all():
            t_pinch = t

    status, message = run_sampled(sim, clock, times, sample)
    t_arr, z_arr = np.array(t_s), np.array(zeta)
    # The linear phase: the mode's amplitude below 0.3 R (ζ = A sinh(st) from a start at rest).
    big = np.nonzero(np.abs(z_arr) >= 0.3 * R_JET)[0]
    t_big = t_arr[big[0]] if len(big) else np.inf
    lin = (t_arr > 0) & (t_arr < t_big)
    s_fit, a_fit = fit_sinh(t_arr[lin], z_arr[lin], s_exact)
    # Cross-check: the slope of log ζ while 0.03 R < ζ < 0.3 R, where ζ ∝ e^(st) whatever the
    # start left (the lattice column's own relaxation moves the surface by more than the seed).
    grow = lin & (z_arr > 0.03 * R_JET)
    s_exp = float(np.polyfit(t_arr[grow], np.log(z_arr[grow]), 1)[0]) if grow.sum() >= 4 else float("nan")
    _, vols = column_profile(sim, length, nbins)
    pieces = sorted(column_pieces(vols), reverse=True)
    wavelength_vol = math.pi * R_JET**2 * length
    err = abs(s_fit / s_exact - 1)
    return record(
        f"rayleigh-plateau-kr{kr:g}",
        res,
        sim,
        clock,
        "|s/s_Rayleigh − 1|, s from ζ = A sinh(st) fitted to the radius mode while ζ < 0.3 R",
        err,
        {"growth rate": err, "growth rate, exponential fit": abs(s_exp / s_exact - 1)},
        kr=kr_actual,
        growth_rate_exponential=s_exp,
        r_over_dx=res,
        growth_rate=s_fit,
        growth_rate_rayleigh=s_exact,
        pinch_off_time=t_pinch,
        pieces_over_wavelength_volume=[p / wavelength_vol for p in pieces],
        main_drop_over_wavelength_volume=pieces[0] / wavelength_vol if t_pinch is not None else None,
        n_satellites=len(pieces) - 1 if t_pinch is not None else 0,
        mode={"t": t_arr.tolist(), "zeta_over_r": (z_arr / R_JET).tolist(), "r_min_over_r": (np.array(r_min) / R_JET).tolist()},
        linear_samples=int(np.count_nonzero(lin)),
        status=status,
        message=message,
    )


def fit_sinh(t, z, s_guess):
    """Least squares of z = A sinh(s t): A linear for each s, s on a grid around the guess and
    refined. Returns (s, A); (nan, nan) with fewer than 4 samples."""
    if len(t) < 4:
        return float("nan"), float("nan")
    lo, hi = 0.2 * s_guess, 2.0 * s_guess
    for _ in range(4):
        s = np.linspace(lo, hi, 201)
        b = np.sinh(s[:, None] * t[None, :])
        a = (b @ z) / np.sum(b * b, axis=1)
        res = np.sum((a[:, None] * b - z[None, :]) ** 2, axis=1)
        i = int(np.argmin(res))
        ds = s[1] - s[0]
        lo, hi = max(1e-9, s[i] - 2 * ds), s[i] + 2 * ds
    return float(s[i]), float(a[i])
