"""docs/reports/validation.md from the results of a ``sphjet validate`` run: tables, figures
(copied to docs/reports/validation/), and the commentary.

    python3 -m studies.validation_page [--report-only] [--out DIR] [CASE... --update]

Without --report-only it runs the full validation (``sphjet validate --out out/validation``,
about 18 min on 2 cores; with ``CASE... --update`` only those cases, merged into the full run
in --out) and writes the page from it; with --report-only it rewrites the page from the run
stored in docs/reports/validation/ (results.json, summary.json, stability.json, claims.json),
running nothing. Every number in the text is read from the
run's results or computed from the cases' constants and exact solutions; the few figures
that this run does not measure (earlier runs, papers) are set apart by ``_quoted`` with
their source."""

from __future__ import annotations

import argparse
import math
import shutil
import sys
from pathlib import Path

import numpy as np

from sphjet.validation.claims import CLAIM_DAM_RES, JETS_DX, JETS_T_END, STRESS_LAMBDAS, TANK_RES, TANK_T_END, VISC_ETA, VISC_TIMES
from sphjet.validation.exact import (
    CHANNEL_TIMES,
    GRAVITY,
    L_CH,
    L_DAM,
    NU,
    PL_TIMES,
    POWER_LAW,
    RHO_WATER,
    T_STEADY,
    U_MAX,
    V0_COUETTE,
    couette_series,
    poiseuille_series,
    power_law_wall_viscosity,
    steady_residual,
)
from sphjet.validation.measures import parse_failure
from sphjet.validation.results import load_run, write_json
from sphjet.validation.stability import (
    AS_LEVELS,
    CFL_LEVELS,
    DISC_R,
    DISC_RES,
    DISC_V,
    FRAGMENT_RADIUS,
    H_LEVELS,
    K_LEVELS,
    STAB_DAM_RES,
    SCENE_T_END,
    STAB_TG_RES,
    STABILITY_SCENES,
    XSPH_LEVELS,
)

from .header import ROOT, measured, report_header
from .pages import write_page

# The command that regenerates docs/reports/validation.md with a full run (~18 min on 2 cores).
FULL_COMMAND = "python3 -m studies.validation_page"
REPORT_ONLY = FULL_COMMAND + " --report-only"
DOCS = ROOT / "docs" / "reports"
STORED = DOCS / "validation"
TAIT_GAMMA = 7.0  # the engine's Tait exponent (docs/model.md): P0 = K ρ0 v_ref² / γ
PAPER = "Han, Qiang & Liu 2013"


def _quoted(text, source):
    """A statement with figures this run does not measure, marked with where they come from."""
    return f"{text} *[Not measured by this run: {source}.]*"


def _f(x, spec=".3g"):
    if x is None:
        return "–"
    if isinstance(x, float) and not math.isfinite(x):
        return "nan"
    return format(x, spec)


def _pct(x, spec=".2f"):
    return "–" if x is None or (isinstance(x, float) and not math.isfinite(x)) else f"{100 * x:{spec}} %"


def _cell(c):
    return str(c).replace("|", "\\|")


def _table(head, rows):
    out = ["| " + " | ".join(_cell(h) for h in head) + " |", "|" + "|".join("---" for _ in head) + "|"]
    out += ["| " + " | ".join(_cell(c) for c in r) + " |" for r in rows]
    return "\n".join(out)


REFERENCES = {
    "poiseuille": "Morris, Fox & Zhu (1997) transient series",
    "couette": "transient series (physics.md §6)",
    "taylor-green": "KE/KE0 = exp(2bt), b = −8π²/Re",
    "hydrostatic": "p = ρ0 g (H − y)",
    "dam-break": "Koshizuka & Oka (1996) experiment; Martin & Moyce (1952)",
    "power-law-n0.5": "u = n/(n+1) (G/k)^{1/n} [H^{(n+1)/n} − |y − H|^{(n+1)/n}]",
    "power-law-n1.5": "the same, n = 1.5",
    "laplace-2d": "Laplace: Δp = σ/R, R from the drop's area",
    "laplace-3d": "Laplace: Δp = 2σ/R, R from the drop's volume",
    "drop-oscillation-2d": "the viscous drop's exact linear mode n = 2 (a cylinder's plane modes, derived as Reid 1960 does a sphere's); its limits Rayleigh (1879), ω² = n(n²−1) σ/(ρR³), and Lamb's 2n(n−1)ν/R²",
    "drop-oscillation-3d": "the viscous drop's exact linear mode n = 2 (Chandrasekhar 1959, Reid 1960); its limits Rayleigh (1879), ω² = n(n−1)(n+2) σ/(ρR³), and Lamb (1932), (n−1)(2n+1)ν/R²",
    "rayleigh-plateau-kr0.5": "Rayleigh (1878): s² = σ/(ρR³) kR (1 − k²R²) I1(kR)/I0(kR), kR = 0.5",
    "rayleigh-plateau-kr0.7": "Rayleigh (1878): the same, kR = 0.7 (near the fastest mode, 0.697)",
    "sheet-retraction-2d": "Taylor (1959), Culick (1960): V = sqrt(2σ/(ρe))",
}


def _ladder_table(recs):
    keys = list(recs[0]["errors"])
    head = ["resolution", "N (all)", "N fluid", "steps", "wall s", "particle-steps/s", "threads", "error"] + keys
    rows = []
    for r in recs:
        rows.append(
            [r["resolution"], r["n_particles"], r["n_fluid"], r["n_steps"], f"{r['wall_seconds']:.2f}", f"{r['particle_steps_per_second']:.3g}", r["threads"], f"**{r['error']:.3g}**"]
            + [f"{r['errors'][k]:.3g}" for k in keys]
        )
    return _table(head, rows)


def _settings_line(r):
    s = r["settings"]
    parts = [f"kernel {s['kernel']}", f"h/Δx = {s['h_over_dx']:g}", f"c0 = {s['c0']:.4g} m/s"]
    if s.get("p0_factor") is not None and s.get("v_ref") is not None:
        parts.append(f"K = {s['p0_factor']:g} (v_ref = {s['v_ref']:g} m/s)")
    parts.append(f"CFL {s['cfl']:g}")
    parts.append("terms: " + ", ".join(s["terms"]))
    if s.get("artificial_viscosity"):
        parts.append(f"artificial viscosity α = {s['artificial_viscosity'].get('alpha')}")
    parts.append(f"artificial stress {s['artificial_stress']}")
    parts.append(f"XSPH {'on' if s['xsph'] else 'off'}")
    if s.get("power_law"):
        pl = s["power_law"]
        parts.append(f"power law k = {pl['consistency']:.4g}, n = {pl['flow_index']:g}, η ∈ [{pl['viscosity_min']:g}, {pl['viscosity_max']:g}] Pa s")
    return "Settings: " + "; ".join(parts) + "."


def _notes(name, recs, s):
    """Commentary of each case; every number is read from the run."""
    fin = recs[-1]
    met = s["bound_met_at_finest"]
    o = s["order"]
    lines = []
    exact_of = {"poiseuille": (poiseuille_series, U_MAX), "couette": (couette_series, V0_COUETTE)}
    if name in ("poiseuille", "couette"):
        worst = max(fin["errors"], key=fin["errors"].get)
        lines.append(
            f"At {fin['resolution']} particles across the largest error over the compared times is {_pct(fin['error'])} ({worst}); "
            f"the bound (1 % at every compared time) is {'met' if met else 'NOT met'}. Observed order {o:.2f} "
            f"({'≥ 1 as required' if o >= 1 else 'below the required 1'}); per time: "
            + ", ".join(f"{k} {val:.2f}" for k, val in s["orders"].items())
            + "."
        )
        if name == "poiseuille":
            mid = fin["mid_channel_u_over_scale"]
            series = [poiseuille_series(np.array([0.5 * L_CH]), t)[0] / U_MAX for t in CHANNEL_TIMES + [T_STEADY]]
            lines.append(
                "Mid-channel u/u_max at the finest resolution: "
                + ", ".join(f"{k} {val:.4f}" for k, val in mid.items())
                + " (the exact series, the curves of Morris et al. 1997: "
                + ", ".join(f"{u:.4f}" for u in series)
                + ")."
            )
        lines.append(
            "Walls are the scene's: plates at y = 0 and y = L half a spacing beyond the outermost fluid rows; the periodic length is "
            f"max(0.4 mm, 8 Δx) so that it exceeds three kernel supports at every resolution ({fin['periodic_length'] * 1e3:.3g} mm at "
            f"{fin['resolution']} across). \"Steady\" is t = {T_STEADY:g} s, where the series' transient is "
            f"{steady_residual(*exact_of[name]):.1e} of the {'u_max' if name == 'poiseuille' else 'plate speed'}."
        )
        lines.append(
            f"Max |ρ/ρ0 − 1| at t = {T_STEADY:g} s: {fin['max_density_deviation']:.2g} (c0 = {fin['settings']['c0']:.2g} m/s). "
            + _quoted(
                "In longer runs this slowly grows (continuity density of sliding lattice rows); with c0 this small the resulting "
                "pressure noise becomes comparable to the driving force after a few seconds, which is why the comparison stops here.",
                "longer runs made when the case was set up (issue 3)",
            )
        )
    elif name == "taylor-green":
        shifted = "shifting" in fin["settings"]["terms"]
        lines.append(
            f"At {fin['resolution']}² the computed KE/KE0 at t = 2 is {fin['ke_over_ke0_t2']:.4g} against the exact "
            f"{fin['exact_ke_over_ke0_t2']:.4f} (error {_pct(fin['error'], '.1f')}); the bound (5 %) is "
            f"{'met' if met else 'NOT met'}. By rung: "
            + ", ".join(f"{r['resolution']}²: {_pct(r['error'], '.1f')}" for r in recs)
            + f"; the 'order' ({o:+.2f}) is not a convergence order: the error is not monotone in resolution. "
            f"L∞ velocity error at t = 2: {_pct(fin['errors']['Linf velocity at t=2'], '.1f')} of the exact peak speed; particle "
            f"disorder at t = 2 (CV of the nearest-neighbour distance) {fin['disorder']['nn_cv']:.3f}, minimum NN distance "
            f"{fin['disorder']['nn_min_over_dx']:.2f} Δx."
        )
        if shifted:
            st = fin["settings"]
            lines.append(
                "Scheme: the scene starts from the vortex's own pressure p = −(ρU²/4)(cos 4πx + cos 4πy), mean zero, so half the "
                "box is in tension, where plain WCSPH is tensile-unstable. "
                + _quoted(
                    "Without the two terms below the KE error at t = 2 was 93.8 / 99.7 / 92.4 % at 25² / 50² / 100², the "
                    "particles lining up in strands from t ≈ 0.15 s (`--set terms.shifting.enabled=false --set "
                    "terms.density_diffusion.enabled=false` reproduces it).",
                    "the full run before shifting existed, docs/reports/validation/results.json at commit caa096f",
                )
                + " The scene therefore runs with particle shifting (`terms.shifting`, Sun et al. 2017's δ+-SPH form with the "
                "convective correction of the relative motion"
                + (f", coefficient A = {st['shifting']:g}" if st.get("shifting") is not None else "")
                + "; see docs/model.md) and δ-SPH density diffusion"
                + (f" (δ = {st['density_diffusion']:g})" if st.get("density_diffusion") is not None else "")
                + "."
            )
            h = fin["ke_history"]
            t = np.array(h["t"])
            rel = np.abs(np.array(h["ke_over_ke0"]) / np.array(h["exact"]) - 1)
            off = t[rel > 0.005]
            late = t >= 1.0
            # Decay rate of log KE over t ≥ 1 against the exact 2b: the extra dissipation.
            extra = np.polyfit(t[late], np.log(np.array(h["ke_over_ke0"])[late]), 1)[0] / np.polyfit(t[late], np.log(np.array(h["exact"])[late]), 1)[0] - 1
            lines.append(
                f"What the remaining error is: at {fin['resolution']}² the KE follows the exact decay to within 0.5 % up to "
                f"t = {_f(float(off[0]) if len(off) else float('nan'), '.2g')} and over t ≥ 1 decays {_pct(float(extra), '.1f')} faster "
                "than the exact one (an extra dissipation). "
                + _quoted(
                    "It grows with the sound speed: with c0 doubled (`eos.p0_factor = 400`) the error at t = 2 is 10.2 % (50²: 6.2 %), "
                    "so it is the numerical dissipation of the weakly compressible pressure noise, not of the viscous term. Without "
                    "δ-SPH it is 7.3 %; without the convective correction of the shift 6.2 % (with δ-SPH). Smaller shifting "
                    "coefficients trade it for an early loss (A = 1: −5.9 % at t = 0.2, −1.1 % at t = 2); h/Δx = 1.0 gives 5.3 %, "
                    "1.5 gives 11.9 %.",
                    "single runs at 100² (`taylor_green(100, overrides)` of sphjet.validation.cases) reported in docs/reports/validation.md "
                    "at commit c91d3b3",
                )
                + " Nothing here was chosen to pass: A = 4 is Sun et al.'s (2017) coefficient and δ = 0.1 the customary one. "
                + _quoted("For scale, PySPH's EDAC scheme keeps the peak speed within 1.5-1.8 %.", "issue 3")
            )
        else:
            lines.append(
                "Why: the scene starts from the vortex's own pressure, whose mean is zero, with the Tait EOS and no background "
                "pressure, so half the box is in tension, where plain WCSPH is tensile-unstable; `terms.shifting` is off in this run."
            )
    elif name == "hydrostatic":
        h = fin["history"]
        lines.append(
            f"At {fin['resolution']} particles across the depth the RMS pressure error at t = 1 s is {_pct(fin['error'])} of ρ0 g H "
            f"(max {_pct(fin['errors']['pressure max'], '.1f')}); the bound (1 %) is {'met' if met else 'NOT met'}. "
            f"Order {o:+.2f}. The best rung is {min(recs, key=lambda r: r['error'])['resolution']} across "
            f"({_pct(min(r['error'] for r in recs))}). The pressure-depth slope is {fin['dp_dy_over_minus_rho0_g']:.4f} of −ρ0 g; "
            f"spurious KE / (M g H) = {fin['spurious_ke_over_MgH']:.2g}, max speed {fin['max_speed_over_sqrt_gH']:.2g} sqrt(gH)."
        )
        if not met:
            lines.append(
                "Why: the finest run's error history ("
                + ", ".join(f"t = {t:g}: {100 * e:.2f} %" for t, e in zip(h["t"], h["pressure_rms"]))
                + f") is not a settling transient if it grows with time; the mean profile stays right (slope "
                f"{100 * abs(fin['dp_dy_over_minus_rho0_g'] - 1):.1f} % off), so the error is pressure noise about it (see the "
                "error field)."
            )
        st = fin["settings"]
        av = (st.get("artificial_viscosity") or {}).get("alpha")
        lines.append(
            "The scene runs with δ-SPH density diffusion ("
            + (f"δ = {st['density_diffusion']:g}, " if st.get("density_diffusion") is not None else "")
            + f"hydrostatic part removed; docs/model.md) and artificial viscosity α = {_f(av, 'g')}. "
            + _quoted(
                "Without density diffusion the compressed square lattice rearranges along the diagonals after t ≈ 0.5 s into a "
                "checkerboard of ±5 % pressure noise, growing with resolution: RMS 3.8 % of ρ0 g H at 80 across at t = 1 s (to see "
                "it: `sphjet run hydrostatic-2d --set dx=0.0025 --set terms.density_diffusion.enabled=false`).",
                "the full run before the term existed, docs/reports/validation/results.json at commit f3e3325",
            )
        )
    elif name == "dam-break":
        comp = fin["compared"]["K&O 1996"]
        lines.append(
            "The scene as users run it: with δ-SPH (δ = 0.1) since commit d7af88c (2026-12-18), for usable wall pressure (docs/setup.md). "
            f"At {fin['resolution']} particles across the column the front is {_pct(fin['error'], '.1f')} off K&O at worst "
            f"(T ≤ 2.5; bound {_pct(s['bound'], 'g')}: {'met' if met else 'NOT met'}); against Martin & Moyce "
            f"{_pct(fin['errors']['M&M 1952 a=1.125in'], '.1f')} (a = 1.125 in) and {_pct(fin['errors']['M&M 1952 a=2.25in'], '.1f')} "
            f"(a = 2.25 in). Order {o:+.2f}"
            + (": the error grows with resolution, the computed front converging to a position ahead of the experiments" if o < 0 else "")
            + ". Point by point (finest): "
            + ", ".join(f"T = {c['T']:.3g}: {c['sim']:.3f} vs {c['ref']:.3f}" for c in comp)
            + "."
        )
        # The earliest compared time from which the front leads every experiment at every later point.
        points = sorted((c["T"], c["rel"]) for cs in fin["compared"].values() for c in cs)
        ahead = next((T for i, (T, _) in enumerate(points) if all(r > 0 for _, r in points[i:])), None)
        av = (fin["settings"].get("artificial_viscosity") or {}).get("alpha")
        if not met:
            lines.append(
                "Why not met: "
                + (f"from T = {ahead:.3g} on, the computed front runs ahead of all three experimental series" if ahead is not None else "")
                + (
                    " and the gap does not close with resolution (negative order: the coarse runs are closer, their larger "
                    "numerical dissipation slowing the front). "
                    if o < 0
                    else ". "
                )
                + "The model is an instantaneous release of an almost inviscid liquid (artificial viscosity "
                f"α = {_f(av, 'g')}, physical viscosity {_f(fin['settings']['viscosity'], 'g')} Pa s, no surface tension) whose no-slip "
                "floor is not resolved at these spacings; the experiments had a finite gate-removal time and a real, initially dry "
                "floor, which retard the surge tip. Numerical solutions of this geometry commonly lead the measured fronts for these "
                "reasons; no time shift or other adjustment is applied here."
            )
        lines.append(
            "For scale, shallow-water theory (Ritter) gives x/L = 1 + 2T, far ahead of everything. The front is the largest x of "
            "fluid particles in the two layers nearest the floor (y < 2Δx) plus Δx/2 (so x/L = 1 at T = 0)."
        )
    elif name.startswith("power-law"):
        n, k = fin["flow_index"], fin["consistency"]
        lim = POWER_LAW[n]
        eta_wall = power_law_wall_viscosity(n, k)
        lines.append(
            f"At {fin['resolution']} particles across the steady profile (t = {PL_TIMES[-1]:g} s; its change over the last "
            f"{PL_TIMES[-1] - PL_TIMES[-2]:g} s is {fin['steady_change_last_interval']:.1e} of u_max) is {_pct(fin['error'])} off the "
            f"power-law solution (bound {_pct(s['bound'], 'g')}: {'met' if met else 'NOT met'}), order {o:+.2f}. "
            f"k = {k:.4g} Pa sⁿ puts the analytic centreline speed at {fin['u_max_exact']:.3g} m/s (sphjet: {fin['u_max_sim']:.3g} m/s)."
        )
        if n < 1:
            lines.append(
                f"The clamp η ≤ η_max binds only within |y − H| < {fin['clamp_band_m'] * 1e6:.0f} µm of the centreline "
                f"({100 * fin['clamp_band_m'] / L_CH:.1f} % of L), where the fluid becomes a near-plug of viscosity η_max; the clamped "
                f"model's exact profile differs from the pure power law by {_pct(fin['errors']['clamped model vs power law'], '.3f')} (L2), "
                f"and against the clamped model's own solution the error is {_pct(fin['errors']['steady vs clamped model'])}. "
                f"η_min = {lim['viscosity_min']:g} Pa s never binds (the smallest steady viscosity, at the walls, is {eta_wall:.2g} Pa s). "
                f"η_max = {lim['viscosity_max']:g} Pa s sets the viscous time step ({lim['viscosity_max'] / (RHO_WATER * NU):.3g} times "
                "shorter than the Newtonian case's)."
            )
        else:
            lines.append(
                f"η_min = {lim['viscosity_min']:g} Pa s binds only within {fin['clamp_band_m']:.1g} m of the centreline, η_max = "
                f"{lim['viscosity_max']:g} Pa s never (the largest steady viscosity, at the walls, is {eta_wall:.2g} Pa s); "
                f"the clamped and pure solutions differ by {_pct(fin['errors']['clamped model vs power law'], '.1e')}."
            )
    if name.startswith("laplace-"):
        for r in recs:
            if r.get("status") != "ok":
                lines.append(f"At {r['resolution']} across the run failed before its end: {r.get('message')}.")
        ok = [r for r in recs if r.get("status") == "ok"]
        if ok:
            best = ok[-1]
            lines.append(
                f"At {best['resolution']} across (R = {best['r_over_dx']:.1f} Δx) the pressure inside is {best['delta_p_over_exact']:.4f} of "
                f"the Laplace value, averaged over t ≥ 20 ms with a spread of {_pct(best['errors']['pressure spread over the average'], '.1f')} "
                f"(acoustic and shape oscillations); the spurious currents left are at capillary number {best['capillary_number']:.2g} "
                f"(μ max|u|/σ). The drop started as a {'square' if name.endswith('2d') else 'cube'} of the same "
                f"{'area' if name.endswith('2d') else 'volume'}; its outermost particles lie within {best['roundness_over_dx']:.2f} Δx "
                "(standard deviation) of one radius at the end."
            )
    if name.startswith("drop-oscillation-"):
        met = abs(fin["damping_rate"] / fin["damping_rate_exact"] - 1) <= 0.2
        lines.append(
            f"At {fin['resolution']} across ω = {fin['omega']:.1f} rad/s against the exact mode's {fin['omega_exact']:.1f} "
            f"(Rayleigh's inviscid {fin['omega_rayleigh']:.1f}); the fitted decay rate is {fin['damping_rate']:.1f} /s against the "
            f"exact mode's {fin['damping_rate_exact']:.1f} /s (Lamb's {fin['damping_rate_lamb']:.1f} /s is its limit as sqrt(ν/(ωR²)) → 0; "
            f"at this viscosity, 20 times water's, the exact rate is {fin['damping_rate_exact'] / fin['damping_rate_lamb']:.3f} of it), "
            f"so the issue's 20 % bound on the damping is {'met' if met else '**not met**'} "
            f"({_pct(fin['errors']['damping rate'], '.1f')}). The viscous term is Monaghan–Cleary's (`terms.viscous_form`): "
            "Morris's operator dissipates half of a pure strain's 2η e:e (tests/engine/viscosity.rs), and the mode-2 flow is one."
        )
        if not met:
            ok = [r for r in recs if r.get("status") == "ok" and math.isfinite(r.get("damping_rate", math.nan))]
            dim = 2 if name.endswith("2d") else 3
            layer = 2 * fin["settings"]["h_over_dx"] / fin["r_over_dx"]
            lines.append(
                "The decay rate converges slowly: "
                + ", ".join(f"{r['damping_rate'] / r['damping_rate_exact']:.2f}" for r in ok)
                + " of the exact mode's at "
                + ", ".join(str(r["resolution"]) for r in ok)
                + " across. The operator's dissipation falls short at first order where the free surface cuts the "
                "kernel (the pure strain of tests/engine/viscosity.rs), and that layer, 2h deep, holds "
                f"{100 * (1 - (1 - layer) ** dim):.0f} % of the drop's volume at {fin['resolution']} across."
            )
    if name.startswith("rayleigh-plateau-"):
        for r in recs:
            if r.get("status") != "ok":
                lines.append(f"At R = {r['resolution']} Δx the run failed before its end: {r.get('message')}.")
        parts = []
        for r in recs:
            t_p = r.get("pinch_off_time")
            pinch = (
                f"pinched off by {1e3 * t_p:.2f} ms into {r['n_satellites'] + 1} piece(s), the largest "
                f"{r['main_drop_over_wavelength_volume']:.3f} of one wavelength's volume"
                if t_p is not None
                else "no pinch-off within the run"
            )
            parts.append(
                f"R = {r['resolution']} Δx: s = {r['growth_rate']:.1f} /s against Rayleigh's {r['growth_rate_rayleigh']:.1f} /s "
                f"(kR = {r['kr']:.3f}, fitted over {r.get('linear_samples', 'n/a')} samples of the linear phase), {pinch}"
            )
        lines.append(
            "The column starts with the growing mode's velocity (surface speed 2 % of R s), undisplaced, so the mode's amplitude "
            "follows ζ = A sinh(st); s is fitted while ζ < 0.3 R. " + "; ".join(parts) + "."
        )
    if name == "sheet-retraction-2d":
        for r in recs:
            if r.get("status") != "ok":
                lines.append(f"At e = {r['resolution']} Δx the run failed before its end: {r.get('message')}.")
        parts = [
            f"e = {r['resolution']} Δx: rims {r['speed'] / r['speed_taylor_culick']:.3f}, tips {r['tip_speed'] / r['speed_taylor_culick']:.3f}"
            for r in recs
        ]
        lines.append(
            f"Speeds over Taylor–Culick's {fin['speed_taylor_culick']:.3f} m/s, fitted over the second half of the run (the sheet is 10 times "
            "as viscous as water, Oh = μ/sqrt(ρσe) = 0.08): " + "; ".join(parts) + ". The rim is the fluid from the tip inward, past the rim's "
            "thickest Δx-wide slice, to the first slice no thicker than 1.2 e; its centroid moves at the Taylor–Culick speed in the theory, while the tip trails it by the "
            "rim's growing radius."
        )
    return "\n\n".join(lines)


# --- stability -------------------------------------------------------------------------


def _status(r):
    if r["status"] != "survived":
        return f"**blew up** step {r['fail_step']}, t = {_f(r['fail_time'], '.3g')} s"
    if r.get("fragment_time") is not None:
        return f"**fragmented** t ≈ {r['fragment_time']:.3g} s"
    if r.get("energy_grew"):
        return f"ran, **energy grew** (+{100 * r['energy_max_gain']:.0f} %)"
    return "survived"


def _factor_cells(r):
    s = r["settings"]
    return [
        _f(s.get("p0_factor"), "g"),
        _f(s["cfl"], "g"),
        _f(s["h_over_dx"], "g"),
        s["artificial_stress"],
        "on" if s["xsph"] else "off",
    ]


def _stability_table(recs, scene):
    head = ["run", "K", "CFL", "h/Δx", "stress", "XSPH", "outcome", "wall s", "mean Δt (s)", "max |ρ/ρ0−1|", "RMS (end)", "energy", "disorder end (max)"]
    if scene == "dam-break":
        head += ["max y end (m)", "past walls"]
    if scene == "spinning-disc":
        head += ["core disorder t=0.1", "L drift", "core p while intact (exact)"]
    rows = []
    for r in recs:
        row = [r["label"]] + _factor_cells(r) + [
            _status(r),
            f"{r['wall_seconds']:.2f}",
            f"{r['mean_dt']:.3g}",
            _f(r["density_noise_max"]),
            _f(r["density_noise_rms"]),
            _f(r.get("energy_drift"), "+.3g") if r["status"] == "survived" else "–",
            f"{_f(r['nn_cv'], '.2f')} ({_f(r['disorder_max'], '.2f')})",
        ]
        if scene == "dam-break":
            row += [_f(r.get("max_y_end"), ".3g"), r.get("particles_past_walls_end")]
        if scene == "spinning-disc":
            row += [_f(r.get("core_disorder_t0.1"), ".2f"), _f(r.get("angular_momentum_drift"), "+.1e"), f"{_f(r.get('core_pressure_mean_intact'), '.0f')} ({_f(r.get('core_pressure_exact'), '.0f')})"]
        rows.append(row)
    return _table(head, rows)


def _ok(r):
    """Survived: ran to the end, held together, and no energy appeared from nowhere."""
    return r["status"] == "survived" and r.get("fragment_time") is None and not r.get("energy_grew")


def _main_effects(recs):
    """Over the design runs of one scene: for each factor level, the fraction that survived,
    the median max density deviation and the median final disorder."""
    design = [r for r in recs if "l9_row" in r]
    rows = []
    for name, key, levels in [
        ("K", "p0_factor", K_LEVELS),
        ("CFL", "cfl", CFL_LEVELS),
        ("h/Δx", "h_over_dx", H_LEVELS),
        ("stress", "artificial_stress", AS_LEVELS),
        ("XSPH", "xsph", [False, True]),
    ]:
        for lev in levels:
            sub = [r for r in design if r["factors"][key] == lev]
            if not sub:
                continue
            surv = sum(_ok(r) for r in sub)
            rows.append(
                [
                    name,
                    ("on" if lev else "off") if key == "xsph" else lev,
                    len(sub),
                    f"{surv}/{len(sub)}",
                    _f(float(np.median([r["density_noise_max"] for r in sub]))),
                    _f(float(np.nanmedian([r["nn_cv"] for r in sub])), ".2f"),
                    _f(float(np.median([r["wall_seconds"] for r in sub])), ".2f"),
                ]
            )
    return _table(["factor", "level", "runs", "survived", "median max |ρ/ρ0−1|", "median disorder (end)", "median wall s"], rows)


def _k_pairs(recs):
    design = [r for r in recs if "l9_row" in r]
    rows = []
    for i in range(1, 10):
        pair = {r["factors"]["p0_factor"]: r for r in design if r["l9_row"] == i}
        if len(pair) != 2:
            continue
        a, b = pair[10.0], pair[100.0]
        f = a["factors"]
        rows.append(
            [
                f"L9-{i}",
                f"CFL {f['cfl']:g}, h/Δx {f['h_over_dx']:g}, {f['artificial_stress']}, XSPH {'on' if f['xsph'] else 'off'}",
                _status(a),
                _status(b),
                f"{b['mean_dt'] / a['mean_dt']:.2f}",
                f"{b['wall_seconds'] / a['wall_seconds']:.2f}",
                f"{_f(a['density_noise_max'])} / {_f(b['density_noise_max'])}",
            ]
        )
    return _table(["row", "other factors", "K = 10", "K = 100", "Δt(100)/Δt(10)", "wall(100)/wall(10)", "max |ρ/ρ0−1| (10 / 100)"], rows)


def write_report(docs, out, records, summaries, stability, claims, info, command=REPORT_ONLY, dated_by=None):
    """DOCS/validation.md, its figures (the PNGs of ``out``) and the run's JSON, slimmed of the
    per-particle fields, in DOCS/validation/: enough to rewrite the page with ``--report-only``.
    ``command`` is the one the page names as its generator; the figures are dated by the last
    commit of the record ``dated_by`` (default: the results.json written here). Returns the
    page's path."""
    docs = Path(docs)
    fig_dir = docs / "validation"
    fig_dir.mkdir(parents=True, exist_ok=True)
    out = Path(out)
    if out.resolve() != fig_dir.resolve():
        for p in out.glob("*.png"):
            shutil.copy2(p, fig_dir / p.name)
    write_json(fig_dir / "results.json", [{k: val for k, val in r.items() if k not in ("field", "profiles", "pressure_rows")} for r in records])
    write_json(fig_dir / "summary.json", {"info": info, "cases": summaries})
    if stability is not None:
        write_json(fig_dir / "stability.json", [{k: val for k, val in r.items() if k != "history"} for r in stability])
    if claims is not None:
        write_json(fig_dir / "claims.json", claims, default=str)
    m = info["machine"]
    L = []
    L.append("# Validation: speed against error, and stability on hard cases")
    L.append("")
    L += report_header(command, measured=measured(dated_by or fig_dir / "results.json", f"{m['cpu']}, {m['cores']} cores, {m['threads']} threads"))
    L.append(
        "Regenerate everything on this page (tables, figures, `docs/reports/validation/*.json`) from the repository root with one "
        f"command, a full run (`sphjet validate --out out/validation`, then this page from it):\n\n```sh\n{FULL_COMMAND}\n```\n"
    )
    L.append(
        f"Machine: {m['cpu']}, **{m['cores']} cores**, {m['memory_gib']} GiB, {m['system']}, Python {m['python']}; the engine ran "
        f"on **{m['threads']} threads** (rayon's pool over all cores). The whole run took {info['total_wall_seconds'] / 60:.1f} min. "
        "Wall times are the time spent inside `sim.run` (the Python analysis is not counted); other work on the machine "
        "shares the cores, so timings carry some noise. `sphjet validate --quick` runs the two coarsest rungs of every ladder "
        "(the pytest `tests/test_validation.py`); `sphjet validate CASE...` runs chosen cases; `--stability` the stability section "
        "alone; `{REPORT_ONLY}` rewrites this page from the results stored in `docs/reports/validation/`. "
        "The cases are the package `sphjet.validation` (python/sphjet/validation/: `exact`, `measures`, `references` and its `data/`, "
        "`results`, `cases`, `stability`, `claims`, `plots`, `report` for the run's own report.md, `cli`); this page's text is "
        "`studies/validation_page.py`."
    )
    for u in info.get("updated", []):
        L.append("")
        L.append(
            f"Updated {u['date']}: the case(s) {', '.join(u['cases'])} were rerun after an engine change and merged into the full "
            f"run with `sphjet validate {' '.join(u['cases'])} --update` ({u['wall_seconds'] / 60:.1f} min); every other number on "
            "this page is from the full run above."
        )
    L.append("")
    L.append("Resolution is the number of particles across each case's characteristic length; every ladder refines by 2, or by 1.5-1.7 for "
             "the drops. The observed "
             "order is the least-squares slope of −log(error) against log(resolution) over the ladder.")
    L.append("")
    L.append("## Summary")
    L.append("")
    rows = []
    for name, s in summaries.items():
        rows.append(
            [
                name,
                REFERENCES.get(name, ""),
                s["error_name"],
                s["resolutions"][-1],
                f"{s['finest_error']:.3g}",
                f"≤ {s['bound']:g}",
                "yes" if s["bound_met_at_finest"] else "**no**",
                f"{s['order']:+.2f}",
                f"{s['finest_wall_seconds']:.1f}",
            ]
        )
    L.append(_table(["case", "reference", "error", "finest res.", "error at finest", "bound", "met", "order", "wall s (finest)"], rows))
    L.append("")
    why = {
        "taylor-green": "with shifting and δ-SPH the vortex is kept, but an extra dissipation remains (pressure noise of the weakly compressible scheme)",
        "hydrostatic": "pressure noise of the compressed lattice that density diffusion does not remove at this resolution",
        "dam-break": "the computed front converges ahead of both experiments (gate removal and floor conditions of the experiments are not modelled); no time shift applied",
    }
    missed = [n for n, s_ in summaries.items() if not s_["bound_met_at_finest"]]
    if missed:
        L.append("Not met, and why (details in each section):")
        L.append("")
        for n in missed:
            within = [r["resolution"] for r in records if r["case"] == n and r["error"] <= summaries[n]["bound"]]
            L.append(
                f"- **{n}**: {_f(summaries[n]['finest_error'], '.3g')} against ≤ {summaries[n]['bound']:g} — {why.get(n, 'see its section')}"
                + (f"; within the bound at {', '.join(map(str, within))} across" if within else "")
                + "."
            )
        L.append("")
    low = [n for n in ("poiseuille", "couette") if n in summaries and summaries[n]["order"] < 1]
    L.append(
        "Observed order ≥ 1 for Poiseuille and Couette (issue 3): "
        + ("met" if not low else "NOT met for " + ", ".join(low))
        + " ("
        + ", ".join(f"{n} {summaries[n]['order']:.2f}" for n in ("poiseuille", "couette") if n in summaries)
        + ")."
    )
    L.append("")
    for name, s in summaries.items():
        recs = [r for r in records if r["case"] == name]
        L.append(f"## {name}")
        L.append("")
        L.append(f"Reference: {REFERENCES.get(name, '')}. Characteristic length: {s['characteristic_length']}. Error: {s['error_name']}; bound at the finest resolution: {s['bound']:g} ({s['bound_reason']}).")
        L.append("")
        L.append(_ladder_table(recs))
        L.append("")
        L.append("Observed order per measure: " + ", ".join(f"{k}: {o:+.2f}" for k, o in s["orders"].items()) + ".")
        L.append("")
        L.append(_settings_line(recs[-1]))
        L.append("")
        L.append(_notes(name, recs, s))
        L.append("")
        for p in sorted(fig_dir.glob(f"{name}-*.png")):
            L.append(f"![{p.stem}](validation/{p.name})")
        L.append("")
    if stability is not None:
        L += _stability_section(stability)
    if claims is not None:
        L += _claims_section(claims, stability)
    L += _engine_section(summaries, stability, claims)
    path = docs / "validation.md"
    write_page(path, "\n".join(L) + "\n")
    return path


def _stability_section(stability):
    L = ["## Stability on hard cases", ""]
    per_scene = {sc: [r for r in stability if r["scene"] == sc] for sc in STABILITY_SCENES}
    n_runs = sorted({len(recs) for recs in per_scene.values() if recs})
    n_design = max((sum("l9_row" in r for r in recs) for recs in per_scene.values()), default=0)
    factorial = len(CFL_LEVELS) * len(H_LEVELS) * len(AS_LEVELS) * len(set(XSPH_LEVELS)) * len(K_LEVELS)
    paper = next((r["factors"] for r in stability if r["label"] == "paper preset"), None)
    lam = STRESS_LAMBDAS["paper"]
    L.append(
        f"Three scenes, each run {' or '.join(map(str, n_runs))} times: the scene's own settings, the seed paper's preset"
        + (f" (K = {paper['p0_factor']:g}, h/Δx = {paper['h_over_dx']:g}, artificial stress λ1 = {lam[0]:g}, λ2 = {lam[1]:g}, "
           f"XSPH {'on' if paper['xsph'] else 'off'}, CFL {paper['cfl']:g})" if paper else "")
        + f", and a fractional design of {n_design} runs — the L9(3⁴) orthogonal array over CFL ∈ "
        f"{{{', '.join(f'{c:g}' for c in CFL_LEVELS)}}}, h/Δx ∈ {{{', '.join(f'{c:g}' for c in H_LEVELS)}}}, artificial stress ∈ "
        f"{{{', '.join(AS_LEVELS)}}} and XSPH (its three-level column with a dummy level: "
        f"{', '.join('on' if x else 'off' for x in XSPH_LEVELS)}), crossed with K ∈ {{{', '.join(f'{k:g}' for k in K_LEVELS)}}}. "
        f"Every pair of factors is balanced and each of the 9 settings runs at every K, so the K comparison is paired. The full "
        f"factorial ({factorial} runs per scene) was not run."
        + (" This run is the quick one: only the first two runs of each scene." if n_design == 0 else "")
    )
    L.append("")
    omega = DISC_V / DISC_R
    tension = 0.5 * RHO_WATER * DISC_V**2
    p0 = {k: k * RHO_WATER * DISC_V**2 / TAIT_GAMMA for k in K_LEVELS}
    t_disc = SCENE_T_END["spinning-disc"]
    L.append(
        f"- **dam break** (dam-break-2d, {STAB_DAM_RES} particles across the column, Δx = {L_DAM / STAB_DAM_RES * 1e3:.1f} mm, "
        f"to t = {SCENE_T_END['dam-break']:g} s: the impact on the far wall, the plunging wave and sloshing after it; on the "
        "paper's model, without the δ-SPH term the scene enables since commit d7af88c (2026-12-18), which would mask the factors);\n"
        f"- **Taylor-Green** (taylor-green-2d, {STAB_TG_RES}² particles, to t = {SCENE_T_END['taylor-green']:g} s);\n"
        f"- **spinning disc** (sustained negative pressure; TOML built by `sphjet.validation.stability.spinning_disc_toml`): a "
        f"disc of water, R = {DISC_R * 100:g} cm, {DISC_RES} particles per radius, no gravity, no walls, set in rigid rotation with "
        f"rim speed {DISC_V:g} m/s (= v_ref). Its exact steady state is rigid rotation with p = ρ0 Ω² (r² − R²)/2: the liquid holds "
        f"itself together by tension alone, −ρ0 v²/2 = −{tension:.0f} Pa at the centre ("
        + ", ".join(f"{_pct(tension / p0[k], '.3g')} of P0 at K = {k:g}" for k in K_LEVELS)
        + "), for as long as it spins. It starts at ρ0 (p = 0), so it first expands slightly and breathes about that state. Why "
        "not a block pulled off a floor, or a sealed tank: the tension must be held by the liquid itself, not by a wall (see "
        "'Engine findings', the sealed-tank check). Caveat: the disc's rim is Rayleigh-Taylor unstable even in the continuum (the "
        "centrifugal acceleration points from liquid to void and there is no surface tension), so break-up starting at the rim is "
        "partly physical; its core (r < R/2), in tension and far from the surface, is not, and the core's disorder at t = 0.1 s is "
        f"the tensile-instability measure. Run to t = {t_disc:g} s ({omega * t_disc / (2 * math.pi):.1f} turns); 'fragmented' is the first sample where the RMS radius exceeds {FRAGMENT_RADIUS:g} times its initial value."
    )
    L.append("")
    c0 = {r["factors"].get("p0_factor"): r["settings"]["c0"] for r in per_scene["dam-break"] if "l9_row" in r}
    compression = ", ".join(f"{_pct(GRAVITY * 2 * L_DAM / c**2, '.2g')} at K = {k:g}" for k, c in sorted(c0.items()))
    L.append(
        "Measures: outcome (the engine's error names the step and time; 'left the domain' counts as blown up), density noise max "
        "|ρ/ρ0 − 1| over all samples and its RMS over fluid particles at the end (for the dam break this includes the hydrostatic "
        f"compression, ≈ g H/c0²{': ' + compression if compression else ''}), energy (dam break: (E − E0)/E0 with E = KE + PE above "
        "the floor, negative = dissipated; Taylor-Green: KE/KE_exact − 1 at the end; disc: KE/KE0 − 1), and particle disorder: the "
        "coefficient of variation (std/mean) of the nearest-neighbour distance over fluid particles that have a neighbour within "
        "2h (0 on the initial lattice; isolated splash particles are left out), at the end and its maximum over the run."
    )
    L.append("")
    for scene in STABILITY_SCENES:
        recs = per_scene[scene]
        if not recs:
            continue
        L.append(f"### {scene}")
        L.append("")
        L.append(_stability_table(recs, scene))
        L.append("")
        if any("l9_row" in r for r in recs):
            L.append(f"Main effects over the {sum('l9_row' in r for r in recs)} design runs:")
            L.append("")
            L.append(_main_effects(recs))
            L.append("")
        L.append(_stability_notes(scene, recs))
        L.append("")
    L.append("![stability histories](validation/stability-histories.png)")
    L.append("")
    return L


def _stability_notes(scene, recs):
    design = [r for r in recs if "l9_row" in r]
    n_ok = sum(_ok(r) for r in design)
    base = next((r for r in recs if r["label"] == "scene defaults"), None)
    paper = next((r for r in recs if r["label"] == "paper preset"), None)
    lines = [f"{n_ok} of {len(design)} design runs survived to the end."]
    failed = [r for r in design if not _ok(r)]
    if failed:
        lines.append("Failures: " + "; ".join(f"{r['label']} ({_factor_desc(r)}): {_status(r)}" for r in failed) + ".")
    if scene == "taylor-green":
        grew = [r["label"] for r in recs if r.get("energy_grew")]
        drift = [r["energy_drift"] for r in recs if _ok(r) and r.get("energy_drift") is not None]
        lines.append(
            "All runs have the scene's particle shifting and δ-SPH. "
            + (f"KE/KE_exact − 1 at the end (t = {recs[0]['t_reached']:g}) spans {min(drift):+.2f} to {max(drift):+.2f} over the "
               f"survivors (exact KE/KE0 {_pct(recs[0].get('exact_ke_over_ke0_end', float('nan')), '.2g')} of the start, so this "
               "measure is sensitive); " if drift else "")
            + (f"in {', '.join(grew)} the kinetic energy grows between samples (noise fed by the integrator at large CFL)" if grew else "no run gains energy between samples")
            + "."
        )
    if scene == "spinning-disc":
        ft = [r["fragment_time"] for r in recs if r.get("fragment_time") is not None]
        bt = [r["fail_time"] for r in recs if r.get("fail_time") is not None]
        by_as = {}
        for r in design:
            by_as.setdefault(r["factors"]["artificial_stress"], []).append(r.get("core_disorder_t0.1", float("nan")))
        ldrift = max((abs(r.get("angular_momentum_drift") or 0.0) for r in recs if not r["settings"]["xsph"]), default=float("nan"))
        ldrift_x = max((abs(r.get("angular_momentum_drift") or 0.0) for r in recs if r["settings"]["xsph"]), default=float("nan"))
        if ft:
            lines.append(
                f"The disc fragments in {len(ft)} of {len(recs)} runs (RMS radius > {FRAGMENT_RADIUS:g} R_rms,0 first at "
                f"t = {min(ft):.3g}-{max(ft):.3g} s)"
                + (f" and the run then stops when a piece leaves the domain (t = {min(bt):.3g}-{max(bt):.3g} s)" if bt else "")
                + "."
            )
        if by_as:
            medians = {k: float(np.nanmedian(vals)) for k, vals in by_as.items()}
            lines.append(
                "Core disorder at t = 0.1 s (the core is in tension and far from the surface: the tensile-instability measure), "
                "median by artificial stress: "
                + ", ".join(f"{k} {m:.2f}" for k, m in medians.items())
                + f"; most ordered with {min(medians, key=medians.get)}."
                + (" No setting keeps the disc together: its rim sheds fingers (Rayleigh-Taylor)." if len(ft) == len(recs) else "")
            )
        lines.append(
            f"Angular momentum is conserved to {ldrift:.1e} without XSPH (pairwise central forces) and {ldrift_x:.1e} with it "
            "(XSPH moves particles off their momentum)."
        )
    if base and paper:
        lines.append(f"Scene defaults: {_status(base)}; paper preset: {_status(paper)}.")
    return " ".join(lines)


def _factor_desc(r):
    f = r["factors"]
    return f"K {f['p0_factor']:g}, CFL {f['cfl']:g}, h/Δx {f['h_over_dx']:g}, stress {f['artificial_stress']}, XSPH {'on' if f['xsph'] else 'off'}"


def _claims_section(claims, stability):
    L = ["## The seed paper's two claims", ""]
    L.append("### 1. K = 10 against K = 100")
    L.append("")
    ks = sorted(r["p0_factor"] for r in claims["k_dam_break"])
    L.append(
        f"The paper ({PAPER}) chose K = 10 in P0 = K ρ0 v_ref²/γ because K = 100 made its high-speed runs unstable and "
        "slow. K sets c0 = sqrt(K) v_ref, hence the acoustic time step (Δt ∝ 1/c0"
        + (f": {math.sqrt(ks[-1] / ks[0]):.3g} times shorter at K = {ks[-1]:g}" if len(ks) > 1 else "")
        + ") and the compressibility (density variation ≈ M²/2 = 1/(2K))."
    )
    L.append("")
    rows = []
    for r in claims["k_dam_break"]:
        a = r.get("after", {})
        rows.append(
            [
                f"K = {r['p0_factor']:g}",
                r["status"],
                f"{r['wall_seconds']:.1f}",
                r["n_steps"],
                f"{r['mean_dt']:.3g}",
                _pct(r["error"], ".1f"),
                _pct(r["errors"]["M&M 1952 a=2.25in"], ".1f"),
                _f(a.get("max_density_deviation")),
                _f(a.get("max_splash_height_m")),
                a.get("max_particles_past_walls", "–"),
            ]
        )
    L.append(
        f"Dam break, {CLAIM_DAM_RES} particles across (the scene's resolution), run to t = 1 s (the front error is taken for T ≤ 2.5, "
        "the rest over 0 < t ≤ 1 s):"
    )
    L.append("")
    L.append(_table(["run", "outcome", "wall s", "steps", "mean Δt (s)", "front vs K&O (max)", "front vs M&M 2.25 in", "max |ρ/ρ0−1|", "max splash y (m)", "fluid past walls"], rows))
    L.append("")
    L.append("![K fronts](validation/claim-k-dam-front.png)")
    L.append("")
    rows = []
    for r in claims["k_jets"]:
        hp = r.get("hasson_peck_max_rel_dev_30deg") or {}
        of = r.get("outflux_over_inflow") or {}
        rows.append(
            [
                f"K = {r['p0_factor']:g}",
                r.get("status"),
                _f(r.get("wall_seconds"), ".1f"),
                r.get("n_steps"),
                _f(r.get("mean_dt")),
                _f(r.get("c0"), ".3g"),
                _f(r.get("max_density_deviation")),
                _f(r.get("sheet_speed_over_jet_speed"), ".3f"),
                _f(hp.get("5d"), ".3f"),
                _f(of.get("5d"), ".3f"),
            ]
        )
    L.append(f"Impinging jets (the scene of the paper's 4.7 m/s case), Δx = {JETS_DX * 1e3:g} mm, t_end = {JETS_T_END * 1e3:g} ms, through `sphjet run impinging-jets --set dx={JETS_DX} --set p0_factor=K --set symmetry=none --set outflow_radius=0.06`:")
    L.append("")
    L.append(_table(["run", "status", "wall s", "steps", "mean Δt (s)", "c0 (m/s)", "max |ρ/ρ0−1|", "sheet speed / V", "max dev. from Hasson-Peck, |φ| ≤ 30°, r = 5d", "outflux / inflow at 5d"], rows))
    L.append("")
    if stability:
        for scene in STABILITY_SCENES:
            recs = [r for r in stability if r["scene"] == scene]
            if any("l9_row" in r for r in recs):
                L.append(f"Paired K runs of the stability matrix, {scene}:")
                L.append("")
                L.append(_k_pairs(recs))
                L.append("")
    L.append(_claim1_verdict(claims, stability))
    L.append("")
    L.append("### 2. Monaghan's artificial-stress parameters against the paper's")
    L.append("")
    off = next(r for r in claims["stress_viscous_dam_break"] if r["preset"] == "off")
    st = off["settings"]
    (m1, m2), (p1, p2) = STRESS_LAMBDAS["monaghan"], STRESS_LAMBDAS["paper"]
    L.append(
        f"The paper replaced Monaghan's λ1 = {m1:g}, λ2 = {m2:g} by λ1 = {p1:g}, λ2 = {p2:g} because, it says, Monaghan's values let the "
        "stress term swamp the viscous term under compression ('viscous distortion'). Test: the dam break made viscous "
        f"(η = {VISC_ETA} Pa s, Morris laminar viscosity on, the scene's α = {_f((st.get('artificial_viscosity') or {}).get('alpha'), 'g')} "
        f"artificial viscosity kept), {CLAIM_DAM_RES} particles across, K = {_f(st.get('p0_factor'), 'g')}, run with artificial stress "
        f"off, paper and monaghan (f = W(r)/W(Δx), h = {st['h_over_dx']:g} Δx) to t = {VISC_TIMES[-1]:g} s, "
        "past the impact on the far wall. Each run's velocity field is compared, particle by particle (by id), with the "
        "run without artificial stress: RMS over fluid particles of |v − v_off|, over the RMS of |v_off|. Extra runs calibrate and "
        "dissect it: 'control' (no stress, CFL 0.2 instead of 0.25: a change that leaves the model alone, so it shows how much any "
        "small perturbation moves this flow), Monaghan's λ1 with the paper's λ2 and the other way round (which coefficient matters?), "
        "and the off/monaghan pair without physical viscosity (does the effect need the viscous term at all?)."
    )
    L.append("")
    rows = []
    times = None
    for r in claims["stress_viscous_dam_break"]:
        d = r["rms_velocity_difference_vs_off"]
        times = list(d)
        lam = r.get("lambdas")
        rows.append(
            [r["preset"], f"{lam[0]:g}, {lam[1]:g}" if lam else "–", r.get("compared_with", "off"), _status_claim(r), f"{r['wall_seconds']:.1f}", f"{r['mean_dt']:.3g}"]
            + [_pct(x, ".2f") for x in d.values()]
            + [_pct(r.get("rms_velocity_difference_vs_off_impact_zone_t0.3"), ".2f"), _f(r["max_density_deviation"]),
               f"{r['min_pressure_end'] / r['p0']:.2f}" if r.get("min_pressure_end") is not None else "–", _f(r["nn_cv"], ".3f")]
        )
    L.append(_table(["run", "λ1, λ2", "compared with", "outcome", "wall s", "mean Δt"] + [f"RMS Δv/|v| {t}" for t in (times or [])] + ["same, x > 3L at t = 0.3", "max |ρ/ρ0−1| end", "min p / P0 end", "disorder end"], rows))
    L.append("")
    ratio = off.get("stress_to_viscous_ratio_t0.3")
    if ratio:
        L.append(
            f"Size of the terms on one state (the no-stress run at t = 0.3 s, {ratio['n_compressed']} fluid particles with p > 0, "
            "fluid-fluid pairs only): |a_stress| / |a_viscous| has median "
            f"{ratio['paper']['median']:.3g} (90th percentile {ratio['paper']['p90']:.3g}) with the paper's λ and median "
            f"{ratio['monaghan']['median']:.3g} (90th percentile {ratio['monaghan']['p90']:.3g}) with Monaghan's."
        )
        L.append("")
    L.append("![stress](validation/claim-stress-velocity.png)")
    L.append("")
    L.append(_claim2_verdict(claims))
    L.append("")
    return L


def _status_claim(r):
    if r["status"] == "ok":
        return "ran"
    step, t = parse_failure(r.get("message"))
    return f"**blew up** t = {t:.3g} s" if t is not None else "**blew up**"


def _claim1_verdict(claims, stability):
    d = {r["p0_factor"]: r for r in claims["k_dam_break"]}
    j = {r["p0_factor"]: r for r in claims["k_jets"]}
    parts = []
    if 10.0 in d and 100.0 in d:
        a, b = d[10.0], d[100.0]
        per = a["t_end"] / b["t_end"]
        txt = (
            f"**Speed: agrees with the paper.** Per simulated second, K = 100 takes {b['n_steps'] / a['n_steps'] * per:.2f} times the "
            f"steps of K = 10 on the dam break (wall time ×{b['wall_seconds'] / a['wall_seconds'] * per:.2f})"
        )
        if j.get(10.0, {}).get("n_steps") and j.get(100.0, {}).get("n_steps"):
            txt += f" and {j[100.0]['n_steps'] / j[10.0]['n_steps']:.2f} times on the jets (wall ×{j[100.0]['wall_seconds'] / j[10.0]['wall_seconds']:.2f})"
        txt += (
            f"; the acoustic limit sets Δt, so the cost grows as about sqrt({b['p0_factor']:g}/{a['p0_factor']:g}) = "
            f"{math.sqrt(b['p0_factor'] / a['p0_factor']):.3g} (less where the force limit binds)."
        )
        parts.append(txt)
        aa, ba = a.get("after", {}), b.get("after", {})
        parts.append(
            f"**Accuracy and stability on the dam break: against the paper.** K = 10's front error against K&O is "
            f"{_pct(a['error'], '.1f')} against {_pct(b['error'], '.1f')} at K = 100, it compresses the water by up to "
            f"{_f(aa.get('max_density_deviation'))} (K = 100: {_f(ba.get('max_density_deviation'))}) and lets up to "
            f"{aa.get('max_particles_past_walls', '–')} fluid particles past the wall planes (K = 100: {ba.get('max_particles_past_walls', '–')}); "
            f"K = 10 {'survived' if a['status'] == 'ok' else 'blew up: ' + (a.get('message') or '')}; K = 100 "
            f"{'survived to t = 1 s' if b['status'] == 'ok' else 'blew up: ' + (b.get('message') or '')}."
        )
    if 10.0 in j and 100.0 in j:
        hp10 = (j[10.0].get("hasson_peck_max_rel_dev_30deg") or {}).get("5d")
        hp100 = (j[100.0].get("hasson_peck_max_rel_dev_30deg") or {}).get("5d")
        parts.append(
            "**Jets (the 4.7 m/s case, coarse)"
            + (f": K = {'10' if hp10 < hp100 else '100'} is closer to sheet theory here" if hp10 is not None and hp100 is not None else "")
            + f".** Status K = 10 {j[10.0].get('status')}, "
            f"K = 100 {j[100.0].get('status')}; sheet speed/V {_f(j[10.0].get('sheet_speed_over_jet_speed'), '.3f')} against "
            f"{_f(j[100.0].get('sheet_speed_over_jet_speed'), '.3f')}, largest deviation from Hasson-Peck (|φ| ≤ 30°, 5d) "
            f"{_f(hp10, '.2f')} against {_f(hp100, '.2f')}. The max density deviation is about the same at both K "
            f"({_f(j[10.0].get('max_density_deviation'))}, {_f(j[100.0].get('max_density_deviation'))}); M²/2 = 1/(2K) differs tenfold."
        )
    if stability:
        counts = []
        for scene in STABILITY_SCENES:
            design = [r for r in stability if r["scene"] == scene and "l9_row" in r]
            if not design:
                continue
            s10 = sum(_ok(r) for r in design if r["factors"]["p0_factor"] == 10.0)
            s100 = sum(_ok(r) for r in design if r["factors"]["p0_factor"] == 100.0)
            n = sum(1 for r in design if r["factors"]["p0_factor"] == 10.0)
            counts.append((scene, s10, s100, n))
        tot10 = sum(c[1] for c in counts)
        tot100 = sum(c[2] for c in counts)
        desc = "; ".join(f"{sc} {a}/{n} against {b}/{n}" for sc, a, b, n in counts)
        if abs(tot10 - tot100) <= 1:
            verdict = "no difference in robustness between the two K"
        elif tot100 < tot10:
            verdict = f"fewer K = 100 runs survive ({tot100} against {tot10}), in the paper's direction"
        else:
            verdict = f"more K = 100 runs survive ({tot100} against {tot10}), against the paper"
        # Failures by factor level over the scenes where some runs survive (all disc runs fail).
        pool = [r for r in stability if "l9_row" in r and any(_ok(q) for q in stability if q["scene"] == r["scene"] and "l9_row" in q)]
        def fails(key, lev):
            sub = [r for r in pool if r["factors"][key] == lev]
            return f"{sum(not _ok(r) for r in sub)}/{len(sub)}"
        scenes_in = sorted({r["scene"] for r in pool})
        parts.append(
            f"**Stability matrix (coarse):** runs that survived (ran to the end, held together, no energy from nowhere) at K = 10 "
            f"against K = 100: {desc} — {verdict}. Failures by level over {' and '.join(scenes_in)}: CFL "
            + ", ".join(f"{c:g}: {fails('cfl', c)}" for c in CFL_LEVELS)
            + "; stress "
            + ", ".join(f"{a}: {fails('artificial_stress', a)}" for a in AS_LEVELS)
            + "; K "
            + ", ".join(f"{k:g}: {fails('p0_factor', k)}" for k in K_LEVELS)
            + "."
        )
    if 10.0 in d and 100.0 in d:
        a, b = d[10.0], d[100.0]
        ov = [f"**Overall:** K = 100 costs {b['n_steps'] / a['n_steps'] * (a['t_end'] / b['t_end']):.1f} times the steps per simulated second (as the paper says)."]
        if b["status"] == "ok" and a["status"] != "ok":
            ov.append("At the dam break's working resolution it is K = 10 that fails, not K = 100.")
        elif a["status"] == "ok" and b["status"] != "ok":
            ov.append("At the dam break's working resolution K = 100 fails and K = 10 does not, as the paper says.")
        ov.append(
            f"K = 100's front is {'closer to' if b['error'] < a['error'] else 'farther from'} K&O ({_pct(b['error'], '.1f')} against {_pct(a['error'], '.1f')})."
        )
        if 10.0 in j and 100.0 in j:
            hp10 = (j[10.0].get("hasson_peck_max_rel_dev_30deg") or {}).get("5d")
            hp100 = (j[100.0].get("hasson_peck_max_rel_dev_30deg") or {}).get("5d")
            if hp10 is not None and hp100 is not None:
                ov.append(f"On the jets (Δx = {JETS_DX * 1e3:g} mm) K = {'10' if hp10 < hp100 else '100'} is the closer to Hasson-Peck.")
        ov.append(_quoted("The paper's instability at K = 100 was reported at 13.6 and 32.6 m/s, which this report does not run.", PAPER))
        parts.append(" ".join(ov))
    return "\n\n".join(parts)


def _claim2_verdict(claims):
    recs = {r["preset"]: r for r in claims["stress_viscous_dam_break"]}
    if not {"paper", "monaghan", "control"} <= set(recs):
        return ""
    d = {k: r["rms_velocity_difference_vs_off"] for k, r in recs.items()}
    t0 = next(iter(d["paper"]))  # the first compared time, before the impact
    dc = d["control"][t0]
    dp, dm = d["paper"][t0], d["monaghan"][t0]
    ratio = recs["off"].get("stress_to_viscous_ratio_t0.3", {})
    parts = [
        f"Before the impact ({t0}) the control — no artificial stress, only a smaller time step — already differs from the "
        f"reference by {_pct(dc, '.1f')} (RMS over particles: particle-level noise decorrelates under any perturbation), and by "
        f"{_pct(d['control'][list(d['control'])[-1]], '.0f')} after the impact. The paper's λ differ by {_pct(dp, '.1f')} "
        f"({dp / dc:.2f} times the control), Monaghan's by {_pct(dm, '.0f')} ({dm / dc:.0f} times)."
    ]
    m = recs["monaghan"]
    if m["status"] != "ok":
        parts.append(f"With Monaghan's parameters the viscous run blew up ({m['message']}).")
    if ratio:
        parts.append(
            f"On the compressed state at t = 0.3 s the stress term with Monaghan's λ is a median {ratio['monaghan']['median']:.2g} times "
            f"the viscous term (90th percentile {ratio['monaghan']['p90']:.3g}), with the paper's {ratio['paper']['median']:.2g}: "
            "the 'swamping' the paper describes is real in size."
        )
    l1, l2 = recs.get("monaghan λ1 only"), recs.get("monaghan λ2 only")
    if l1 and l2:
        a = l1["rms_velocity_difference_vs_off"][t0]
        b = l2["rms_velocity_difference_vs_off"][t0]
        parts.append(
            f"Which coefficient does it: Monaghan's λ1 = 0.2 with the paper's λ2 differs by {_pct(a, '.0f')} ({_status_claim(l1)}, "
            f"min p/P0 {l1['min_pressure_end'] / l1['p0']:.2f}); the paper's λ1 with Monaghan's λ2 = 0.01 by {_pct(b, '.1f')} "
            f"({_status_claim(l2)})."
        )
    mi = recs.get("monaghan inviscid")
    if mi:
        parts.append(
            f"Without physical viscosity Monaghan's parameters differ from the inviscid reference by "
            f"{_pct(mi['rms_velocity_difference_vs_off'][t0], '.0f')} at {t0} ({_status_claim(mi)})."
        )
    verdict = []
    if dm > 5 * dc and dp < 2 * dc:
        verdict.append(
            "**Agrees with the paper** on the outcome: Monaghan's parameters wreck this viscous flow under compression, the "
            "paper's leave it within the noise of the comparison (the control)."
        )
    elif dm > 5 * dc:
        verdict.append("**Agrees in part**: Monaghan's parameters wreck the flow, but the paper's also move it beyond the control's noise.")
    else:
        verdict.append("**Does not reproduce** the paper's claim: Monaghan's parameters move the flow no more than the control.")
    if l1 and l2 and mi:
        a = l1["rms_velocity_difference_vs_off"][t0]
        b = l2["rms_velocity_difference_vs_off"][t0]
        ai = mi["rms_velocity_difference_vs_off"][t0]
        if a > 5 * dc and b < 3 * dc and ai > 5 * dc:
            verdict.append(
                "**Disagrees on the mechanism**: the damage comes from λ1 = 0.2, the coefficient for *negative* pressure, and it "
                "happens just the same without physical viscosity. Where the collapsing column is in tension (by the back wall "
                "and floor, where walls cannot pull) the λ1 repulsion pushes particles apart, continuity lowers their density, "
                "the tension and with it the repulsion grow, and the pressure runs down to the Tait floor −P0 (min p/P0 = "
                f"{l1['min_pressure_end'] / l1['p0']:.2f} when the λ1-only run stops) — a runaway, not a distortion of the viscous "
                "term. Monaghan's λ2 = 0.01 under compression is large next to the viscous term but moves this flow no more than "
                "the control does."
            )
    parts += verdict
    return " ".join(parts)


def _engine_section(summaries, stability, claims):
    L = ["## Engine findings", ""]
    items = []
    items.append(
        "**Particle shifting (Taylor-Green).** The Tait EOS puts the Taylor-Green vortex (mean pressure 0) half in tension, "
        "where plain WCSPH is unstable. The engine has `terms.shifting` (Sun et al. 2017; a pass of its own after the fused force "
        "pass, run only when enabled): a drift velocity −A h U Σ_j [1 + 0.2 (W_ij/W(Δx))⁴] ∇W_ij V_j plus the convective terms "
        "(u_s·∇)v and u_s·∇ρ, skipped for particles with a truncated kernel (free surface), its diffusion number held at ≤ 0.1 "
        "per acoustic step. "
        + _quoted(
            "A background pressure p_b = P0 was tried first and did not help; uncapped, the shift blew up the K = 10 runs at "
            "h = Δx within 0.06 s.",
            "development runs, commit caa096f",
        )
        + " Enabled in `taylor-green-2d` only; the shear flows, the dam break and the jets run without it."
    )
    items.append(
        "**Density diffusion (hydrostatic tank).** The engine has δ-SPH as an optional, const-generic term "
        "(`terms.density_diffusion`, Molteni & Colagrossi 2009 with the hydrostatic part of the density difference removed after "
        "Fourtakas et al. 2019), enabled in `hydrostatic-2d` only, against the checkerboard pressure noise of the tank's "
        "compressed lattice (see the hydrostatic section); the shear flows, the dam break and the jets run without it, as the "
        "seed paper's model has none."
    )
    tank = (claims or {}).get("sealed_tank")
    if tank:
        on = next((t for t in tank if t["clamp_negative_pressure"]), None)
        off = next((t for t in tank if not t["clamp_negative_pressure"]), None)
        if off:
            # Held: the top row's tension within half of the exact one.
            held = abs(off["top_row_pressure"] - off["top_row_pressure_exact"]) <= 0.5 * abs(off["top_row_pressure_exact"])
            items.append(
                ("**A wall holds liquid in tension with `walls.clamp_negative_pressure = false`.** " if held else
                 "**A wall cannot hold liquid in tension, even with `walls.clamp_negative_pressure = false`.** ")
                + f"Sealed tank check (hydrostatic-2d closed by a lid at the water's top, {TANK_RES} across, started at ρ0 and rest, "
                f"to t = {TANK_T_END:g} s): the exact static state has p = ρ0 g (H/2 − y), {off['top_row_pressure_exact']:.0f} Pa on "
                f"the top row; sphjet gives {off['top_row_pressure']:.0f} Pa with the clamp off"
                + (f" and {on['top_row_pressure']:.0f} Pa with it on" if on else "")
                + f" (bottom row {off['bottom_row_pressure']:.0f} Pa against {off['bottom_row_pressure_exact']:.0f}; RMS pressure "
                f"error {_pct(off['pressure_rms_error_over_rho0_g_H'], '.0f')} of ρ0 g H)"
                + ("." if held else ": the water behaves as if the lid were not there (the wall term of `particle_rates` in "
                   "src/physics.rs, where the clamp acts). The stability section's tension scene has no walls for this reason.")
            )
    if claims and claims.get("k_dam_break"):
        k10 = next((r for r in claims["k_dam_break"] if r["p0_factor"] == 10.0), None)
        if k10 and k10["status"] != "ok":
            items.append(
                f"**Walls leak at K = 10.** The 2-D dam break at {CLAIM_DAM_RES} across and K = 10 stops with: {k10['message']} — a "
                "fluid particle crossed the wall layers after the impact. Boundary particles push only through the pressure bracket, "
                "so a particle fast enough passes between them; a no-penetration safeguard (e.g. reflecting "
                "fluid that crosses a wall plane, or a Lennard-Jones-like repulsion of the outer layer) would keep such runs alive."
            )
    if claims and claims.get("k_jets"):
        j = [r for r in claims["k_jets"] if r.get("max_density_deviation")]
        dev = [r["max_density_deviation"] for r in j]
        ks = [r["p0_factor"] for r in j]
        # "Independent of K": within a factor 2 while 1/(2K) changes by the K ratio.
        if len(j) > 1 and max(dev) <= 2 * min(dev) and max(ks) / min(ks) > 2:
            items.append(
                "**Jets density deviation independent of K** (for the jets engineer): max |ρ/ρ0 − 1| is "
                + ", ".join(f"{_f(r['max_density_deviation'])} at K = {r['p0_factor']:g}" for r in j)
                + f" (dx = {JETS_DX * 1e3:g} mm, {JETS_T_END * 1e3:g} ms), though the bulk compressibility 1/(2K) differs "
                f"{max(ks) / min(ks):g}-fold: not the bulk compressibility but a few outlying particles; worth locating (nozzle "
                "exits, impingement point or isolated spray particles)."
            )
    L += [f"{i + 1}. {t}" for i, t in enumerate(items)]
    L.append("")
    return L


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python3 -m studies.validation_page", description="docs/reports/validation.md from a full `sphjet validate` run, or from the run stored in docs/reports/validation/.")
    ap.add_argument("--report-only", action="store_true", help="run nothing: rewrite the page from the run stored in docs/reports/validation/")
    ap.add_argument("--out", default="out/validation", help="the run's folder (default out/validation)")
    args, rest = ap.parse_known_args(argv)
    if args.report_only:
        if rest:
            print(f"validation_page --report-only: runs nothing; unexpected {' '.join(rest)}", file=sys.stderr)
            return 2
        out, command = STORED, REPORT_ONLY
    else:
        from sphjet.validation import main as validate

        status = validate(["--out", args.out, *rest])
        if status == 2:
            return status
        out, command = Path(args.out), " ".join([FULL_COMMAND, *(argv if argv is not None else sys.argv[1:])])
    try:
        run = load_run(out)
    except (OSError, ValueError) as e:
        print(f"validation_page: needs a run's results.json in {out} ({e})", file=sys.stderr)
        return 2
    path = write_report(DOCS, out, run["records"], run["summary"]["cases"], run["stability"], run["claims"], run["summary"]["info"], command)
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
