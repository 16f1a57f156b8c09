"""The analytic side of the validation cases: their constants (geometry, fluid, sample
times) and exact solutions. No engine here: the case runners (``cases``), the figures and
the report all take their references from this module."""

from __future__ import annotations

import cmath
import math

import numpy as np

# --------------------------------------------------------------------------------------
# Channel flows: Poiseuille and Couette (Morris et al. 1997)
# --------------------------------------------------------------------------------------

GRAVITY = 9.81  # |g| of the built-in scenes (m/s²)
RHO_WATER = 1000.0  # ρ0 of the built-in scenes (kg/m³)
L_CH = 1e-3  # channel width (m)
NU = 1e-6  # kinematic viscosity (m²/s)
F_BODY = 1e-4  # body force (m/s²)
U_MAX = F_BODY * L_CH**2 / (8 * NU)  # 1.25e-5 m/s
V0_COUETTE = 1.25e-5
CHANNEL_TIMES = [0.0225, 0.045, 0.1125, 0.225]
T_STEADY = 1.0  # the transient left at t = 1 s is 5e-5 u_max (Poiseuille), 3e-5 V0 (Couette)


def poiseuille_series(y, t, n_terms=200):
    """Morris et al. (1997) transient Poiseuille solution u(y, t) for walls at 0 and L."""
    y = np.asarray(y, float)
    u = F_BODY / (2 * NU) * y * (L_CH - y)
    k = 2 * np.arange(n_terms)[:, None] + 1
    u = u - np.sum(
        4 * F_BODY * L_CH**2 / (NU * np.pi**3 * k**3) * np.sin(k * np.pi * y[None, :] / L_CH) * np.exp(-(k**2) * np.pi**2 * NU * t / L_CH**2),
        axis=0,
    )
    return u


def couette_series(y, t, n_terms=400):
    """Transient Couette solution, bottom plate fixed at 0, top plate at L moving at V0."""
    y = np.asarray(y, float)
    n = np.arange(1, n_terms + 1)[:, None]
    u = V0_COUETTE * y / L_CH + np.sum(
        2 * V0_COUETTE * (-1.0) ** n / (n * np.pi) * np.sin(n * np.pi * y[None, :] / L_CH) * np.exp(-NU * n**2 * np.pi**2 * t / L_CH**2),
        axis=0,
    )
    return u


def steady_residual(exact, u_scale, t=T_STEADY, m=201):
    """Largest |u(y, t) − u(y, ∞)| / u_scale of a series: how far from steady "steady" is."""
    y = np.linspace(0.0, L_CH, m)
    return float(np.max(np.abs(exact(y, t) - exact(y, 1e6))) / u_scale)


# --------------------------------------------------------------------------------------
# Taylor-Green vortex, Re = 100
# --------------------------------------------------------------------------------------

TG_TIMES = [0.025 * i for i in range(1, 13)] + [0.1 * i for i in range(4, 21)]


def tg_exact_velocity(x, t, b, u0=1.0):
    """The Taylor-Green velocity at positions x (N×2), time t, decay rate b."""
    e = u0 * math.exp(b * t)
    k = 2 * np.pi
    return np.stack([-e * np.cos(k * x[:, 0]) * np.sin(k * x[:, 1]), e * np.sin(k * x[:, 0]) * np.cos(k * x[:, 1])], axis=1)


# --------------------------------------------------------------------------------------
# Hydrostatic tank; dam break (Koshizuka & Oka 1996; Martin & Moyce 1952)
# --------------------------------------------------------------------------------------

H_TANK = 0.2  # water depth (m)
HYDRO_TIMES = [0.1, 0.25, 0.5, 0.75, 1.0]
L_DAM = 0.146  # column width (m); the column is 2 L high
T_COMPARE = 2.5  # fronts compared for 0 < T ≤ 2.5, T = t sqrt(2g/L)

# --------------------------------------------------------------------------------------
# Power-law Poiseuille
# --------------------------------------------------------------------------------------

G_PL = RHO_WATER * F_BODY  # ρ F (Pa/m)
H_PL = L_CH / 2
POWER_LAW = {
    # viscosity_max for n = 0.5 binds only within |y − H| < 3.3e-5 m of the centreline; for
    # n = 1.5 the largest steady viscosity is 1.2e-3 Pa s (at the walls) and viscosity_min binds
    # only within 3e-10 m of the centreline. viscosity_max sets the viscous time step.
    0.5: {"viscosity_min": 1e-5, "viscosity_max": 1e-2},
    1.5: {"viscosity_min": 1e-5, "viscosity_max": 5e-3},
}
PL_TIMES = [0.5, 1.0, 1.5, 2.0]


def power_law_consistency(n, u_max=U_MAX):
    """k such that the analytic centreline speed is u_max."""
    return G_PL / (u_max * (n + 1) / (n * H_PL ** ((n + 1) / n))) ** n


def power_law_exact(y, n, k):
    """Steady power-law Poiseuille profile u(y), walls at 0 and L, centreline at H = L/2."""
    return n / (n + 1) * (G_PL / k) ** (1 / n) * (H_PL ** ((n + 1) / n) - np.abs(np.asarray(y) - H_PL) ** ((n + 1) / n))


def power_law_clamped(y, n, k, eta_min, eta_max, m=200001):
    """The steady profile of the clamped model, η = clip(k γ̇^(n−1), η_min, η_max): the shear
    stress is G |y − H|, γ̇ from inverting τ = η(γ̇) γ̇, u integrated from the wall."""
    s = np.linspace(0.0, H_PL, m)  # distance from the wall
    tau = G_PL * (H_PL - s)
    gpl = (tau / k) ** (1 / n)
    with np.errstate(divide="ignore", invalid="ignore"):
        eta = np.where(gpl > 0, k * gpl ** (n - 1), np.inf if n < 1 else 0.0)
    gd = np.where(eta > eta_max, tau / eta_max, np.where(eta < eta_min, tau / eta_min, gpl))
    u = np.concatenate([[0.0], np.cumsum(0.5 * (gd[1:] + gd[:-1]) * np.diff(s))])
    dist = np.minimum(np.asarray(y), L_CH - np.asarray(y))
    return np.interp(dist, s, u)


def power_law_wall_viscosity(n, k):
    """Steady viscosity k γ̇^(n−1) at the walls, where the shear stress is largest (G H)."""
    rate = (G_PL * H_PL / k) ** (1 / n)
    return float(k * rate ** (n - 1))


# --------------------------------------------------------------------------------------
# Capillary flows: drops (Laplace, Rayleigh, Lamb)
# --------------------------------------------------------------------------------------

R_DROP = 1e-3  # drop radius (m)
# Samples of the relaxation to t = 30 ms, every 0.25 ms: the pressure is averaged over the
# last third (40 samples over 25 acoustic periods 2R/c0 = 0.4 ms), after the shape's
# oscillations have died out (at R = 20 Δx in 2-D the pressure settles within 1 % by 25 ms).
LAPLACE_TIMES = [2.5e-4 * i for i in range(1, 121)]
LAPLACE_AVERAGE_FROM = 0.02
OSC_EPSILON = 0.05  # mode-2 amplitude of the oscillating drop's initial ellipse (ellipsoid)
OSC_TIMES = [2e-4 * i for i in range(1, 151)]  # mode-2 moment samples, to t = 30 ms


def laplace_pressure(sigma, radius, dim):
    """Pressure jump across a drop's surface: σ/R (2-D), 2σ/R (3-D)."""
    return (dim - 1) * sigma / radius


def rayleigh_frequency(n, sigma, rho, radius, dim):
    """Angular frequency of mode n of an inviscid drop in vacuum (Rayleigh 1879):
    ω² = n(n−1)(n+2) σ/(ρR³) in 3-D, n(n²−1) σ/(ρR³) in 2-D."""
    k = n * (n - 1) * (n + 2) if dim == 3 else n * (n * n - 1)
    return math.sqrt(k * sigma / (rho * radius**3))


def lamb_damping(n, nu, radius, dim):
    """Amplitude decay rate of mode n at small viscosity (Lamb 1932): (n−1)(2n+1)ν/R² in 3-D;
    2n(n−1)ν/R² in 2-D (the same boundary-layer argument for a cylinder's surface modes)."""
    k = (n - 1) * (2 * n + 1) if dim == 3 else 2 * n * (n - 1)
    return k * nu / radius**2


def _drop_mode_determinant(s, n, sigma, rho, nu, radius, dim):
    """Determinant of the two free-surface conditions (no tangential stress; normal stress
    against the curvature's pull) for a normal mode e^{st} of mode n of a viscous drop in
    vacuum. The velocity is a potential part ∇(A r^n Y) and a vortical part that diffuses,
    B J_n(kr) (2-D: a stream function) or B j_n(kr) (3-D: a poloidal field), k² = −s/ν; the
    pressure is −ρ s φ. 2-D: Y = cos nθ; 3-D: Y = P_n(cos θ) (Chandrasekhar 1959, Reid 1960)."""
    from scipy.special import jv, jvp, spherical_jn

    mu = rho * nu
    k = cmath.sqrt(-s / nu)
    x = k * radius
    r = radius
    if dim == 2:
        j, jp = jv(n, x), jvp(n, x)
        # u_r = n A r^{n-1} + n B J/r; curvature change (n² − 1) ζ/R².
        ur_a, ur_b = n * r ** (n - 1), n * j / r
        dur_a, dur_b = n * (n - 1) * r ** (n - 2), n * (k * jp / r - j / r**2)
        tan_a, tan_b = -2 * n * (n - 1) * r ** (n - 2), 2 * k * jp / r + (k * k - 2 * n * n / r**2) * j
        curv = n * n - 1
    else:
        j, jp = spherical_jn(n, x), spherical_jn(n, x, derivative=True)
        # u_r = n A r^{n-1} + n(n+1) B j/r; curvature change (n − 1)(n + 2) ζ/R².
        ur_a, ur_b = n * r ** (n - 1), n * (n + 1) * j / r
        dur_a, dur_b = n * (n - 1) * r ** (n - 2), n * (n + 1) * (k * jp / r - j / r**2)
        tan_a, tan_b = 2 * (n - 1) * r ** (n - 2), -2 * k * jp / r + (2 * (n * n + n - 1) / r**2 - k * k) * j
        curv = (n - 1) * (n + 2)
    c = sigma * curv / (s * r * r)  # ζ = u_r/s
    norm_a = rho * s * r**n + 2 * mu * dur_a + c * ur_a
    norm_b = 2 * mu * dur_b + c * ur_b
    return tan_a * norm_b - tan_b * norm_a


def viscous_drop_mode(n, sigma, rho, nu, radius, dim):
    """The exact linear normal mode of an oscillating viscous drop in vacuum: s = −γ + iω, the
    root of ``_drop_mode_determinant`` reached from Lamb's γ and Rayleigh's ω (secant
    iteration). Its small-ν limit is Lamb's rate and Rayleigh's frequency; its 3-D large-ν
    limit is the creeping relaxation s = −20σ/(19μR) for n = 2 (tests/test_validation.py).
    At the drop cases' ν = 2e-5 m²/s and R = 1 mm, γ is 0.855 (2-D) and 0.842 (3-D) of
    Lamb's, which is only the first term in sqrt(ν/(ωR²)) of this."""
    s0 = complex(-lamb_damping(n, nu, radius, dim), rayleigh_frequency(n, sigma, rho, radius, dim))
    s1 = s0 * (1 + 1e-3)
    f0 = _drop_mode_determinant(s0, n, sigma, rho, nu, radius, dim)
    f1 = _drop_mode_determinant(s1, n, sigma, rho, nu, radius, dim)
    for _ in range(100):
        if f1 == f0:
            break
        s0, f0, s1 = s1, f1, s1 - f1 * (s1 - s0) / (f1 - f0)
        f1 = _drop_mode_determinant(s1, n, sigma, rho, nu, radius, dim)
        if abs(s1 - s0) <= 1e-13 * abs(s1):
            return s1
    raise ArithmeticError(f"viscous_drop_mode: no root for n={n}, nu={nu}, R={radius}, dim={dim}")


E_SHEET = 2e-4  # thickness of the retracting sheet (m)
L_SHEET = 6e-3  # its initial length (m)
SHEET_TIMES = [1e-4 * i for i in range(1, 26)]  # tip samples, to t = 2.5 ms


def taylor_culick(sigma, rho, thickness):
    """Retraction speed of a free sheet edge once its rim has formed (Taylor 1959; Culick
    1960): V = sqrt(2σ/(ρe))."""
    return math.sqrt(2 * sigma / (rho * thickness))


R_JET = 5e-4  # radius of the Rayleigh-Plateau column (m)
RP_EPSILON = 0.02  # its initial perturbation: the growing mode's velocity for a surface rate ε R s
RP_T_END = 0.025  # pinch-off by then at kR = 0.5 and 0.7


def bessel_i(order, x, terms=40):
    """Modified Bessel function of the first kind I_0 or I_1 (power series; x ≤ 10)."""
    x = np.asarray(x, float)
    total = np.zeros_like(x)
    term = (x / 2) ** order / math.factorial(order)
    for m in range(terms):
        total = total + term
        term = term * (x / 2) ** 2 / ((m + 1) * (m + 1 + order))
    return total


def rayleigh_plateau_rate(sigma, rho, radius, kr):
    """Growth rate s of an inviscid liquid column (Rayleigh 1878):
    s² = σ/(ρR³) kR (1 − k²R²) I1(kR)/I0(kR); 0 where the mode is stable (kR ≥ 1)."""
    s2 = sigma / (rho * radius**3) * kr * (1 - kr * kr) * float(bessel_i(1, kr) / bessel_i(0, kr))
    return math.sqrt(s2) if s2 > 0 else 0.0
