"""The impinging-jet scene against the seed paper and sheet theory: the paper's three speeds
at its resolution, a resolution ladder, K = 10 against K = 100, the artificial-stress presets,
the paper's h = dx and unequal jets.

    python3 -m studies.jets_report [--quick] [--runs-dir DIR] [--reuse-only]

Runs the built-in `impinging-jets` scene (``studies.runner``: a finished run of the same
settings is reused) into out/jets-report/NAME, writes docs/reports/jets/results.json, the
runs' pictures and the distribution plots under docs/reports/jets/. The page is
docs/reports/jets.md (``python3 -m studies.jets_page``); :func:`render` is its first part.
--quick runs everything coarser and shorter (for checking the study, not for the page);
--reuse-only runs nothing (a run whose folder is gone is taken from results.json).
"""

from __future__ import annotations

import argparse
import json
import math

import numpy as np

from sphjet.analysis import jets

from .jets_common import measured_by, D, JETS, PAPER_DX, RUNS, at_radius, fmt, hp_error, machine, run, stored

OUT_JSON = JETS / "results.json"


def distribution_plot(recs, path, rd=5):
    from sphjet.plots import _pyplot

    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7, 4.5), constrained_layout=True)
    phi = np.linspace(-math.pi, math.pi, 721)
    ax.plot(np.degrees(phi), jets.hasson_peck(phi, math.radians(30)), "k-", label="Hasson & Peck (1964)")
    ax.plot(np.degrees(phi), jets.ibrahim_przekwas(phi, math.radians(30)), "k--", label="Ibrahim & Przekwas (1991)")
    for label, r in recs:
        e = at_radius(r, rd)
        if e:
            ax.plot(e["phi_deg"], e["h_r_over_Rj2"], "o-", ms=3, label=label)
    ax.set_yscale("log")
    ax.set_xlabel("azimuth φ (deg)")
    ax.set_ylabel("h r / R_j²  =  2π (dṁ/dφ) / ṁ_out")
    ax.set_title(f"sheet mass-flux distribution at r = {rd} d")
    ax.legend(fontsize=8)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plots(res):
    """The two distribution plots of the page, from the records."""
    distribution_plot([(f"V = {r['overrides']['jet_speed']} m/s", r) for r in res["speeds"]], JETS / "distribution_speeds.png")
    distribution_plot([(f"Δx = {r['overrides']['dx'] * 1e3:g} mm", r) for r in res["ladder"]], JETS / "distribution_ladder.png")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--runs-dir", default=str(RUNS))
    ap.add_argument("--reuse-only", action="store_true", help="run nothing: the finished runs, else the stored records")
    args = ap.parse_args(argv)
    q = args.quick
    dx_paper = 0.0004 if q else PAPER_DX
    scale = 0.3 if q else 1.0
    recorded = stored(OUT_JSON)
    results = {}

    def speed_run(v, t_end, dx=dx_paper, extra=None, name=None):
        # The flux window: the last 40 % of the run, after the sheet has passed 8 d.
        window = (0.6 * t_end * scale, t_end * scale)
        ov = {"dx": dx, "jet_speed": v, **(extra or {})}
        return run(name or f"v{v}_dx{dx * 1e3:g}mm", args.runs_dir, ov, t_end * scale, window, reuse_only=args.reuse_only, recorded=recorded)

    # The paper's three speeds at its resolution.
    results["speeds"] = [speed_run(4.7, 0.016), speed_run(13.6, 0.004), speed_run(32.6, 0.0022)]
    # Resolution ladder at 4.7 m/s, same window.
    ladder = [0.0006, 0.0004] if q else [0.0003, 0.0002]
    results["ladder"] = [speed_run(4.7, 0.010, dx=dx) for dx in ladder] + [results["speeds"][0]]
    dx_cmp = 0.0004 if q else 0.0003
    results["eos_factor"] = [
        speed_run(4.7, 0.010, dx=dx_cmp, name="K10"),
        speed_run(4.7, 0.010, dx=dx_cmp, extra={"p0_factor": 100}, name="K100"),
    ]
    results["stress"] = [
        speed_run(4.7, 0.010, dx=dx_cmp, extra={"artificial_stress": "off"}, name="stress_off"),
        results["eos_factor"][0],
        speed_run(4.7, 0.010, dx=dx_cmp, extra={"artificial_stress": "monaghan"}, name="stress_monaghan"),
    ]
    results["paper_h"] = [speed_run(4.7, 0.010, dx=dx_cmp, extra={"h_over_dx": 1.0}, name="h_equals_dx")]
    results["unequal"] = [
        speed_run(4.7, 0.010, dx=dx_cmp, extra={"nozzle.0.speed": 4.7, "nozzle.1.speed": 3.3}, name="unequal_4.7_3.3")
    ]
    results["machine"] = machine()
    results["quick"] = q
    JETS.mkdir(parents=True, exist_ok=True)
    OUT_JSON.write_text(json.dumps(results, indent=1))
    plots(results)
    print(f"wrote {OUT_JSON}; the page: python3 -m studies.jets_page")


def render(res, when) -> list[str]:
    """The first part of docs/reports/jets.md, from docs/reports/jets/results.json measured at
    ``when`` (a commit and its date)."""
    L = []
    w = L.append
    w(measured_by("jets_report", OUT_JSON, when) + ", every number and picture of this part,")
    w(f"on {res['machine']['cpus']} CPUs, {res['machine']['platform']};")
    w("every run used all cores. Wall times were measured while other work shared the machine, so read")
    w("them as upper bounds.\n")
    w("Scene: `impinging-jets` (two water jets, d = 2 mm, 60° included angle, ρ0 = 998.2 kg/m³,")
    w("η = 1.017 mPa·s, K = 10, artificial stress λ1 = 0.01, λ2 = 0.001, n_s = 4, XSPH ε = 0.3, h = 1.3 Δx,")
    w("nozzles 5 d upstream, outflow sphere of 30 d). Flux diagnostics count outward crossings of spheres")
    w("at 3 d to 8 d by particles that passed within 1.5 d of the impingement point, averaged over the last")
    w("40 % of each run (after the sheet front has passed 8 d).\n")
    w("## The paper's three speeds at its resolution (Δx = 0.15 mm)\n")
    w("| V (m/s) | t_end (ms) | status | particles at end | steps | wall (s) | particle-steps/s | outflux/inflow at 5 d | sheet speed / V | normal vs y (°) | spray angle, sheet view at 5 d (°) | edge view (°) | max abs(ρ/ρ0 − 1) |")
    w("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in res["speeds"]:
        j = r.get("jets", {})
        e5 = at_radius(r, 5) or {}
        w(
            f"| {r['overrides']['jet_speed']} | {fmt(r['t_end'] * 1e3)} | {r['status']} | {fmt(r['n_particles_final'], 'd') if r['n_particles_final'] else 'n/a'} | {r['n_steps']} | {fmt(r['wall_seconds'], '.0f')} | {fmt(r['particle_steps_per_second'], '.2e')} | "
            f"{fmt(e5.get('outflux_over_inflow'), '.3f')} | {fmt(j.get('sheet_speed_over_jet_speed'), '.3f')} | {fmt(j.get('sheet_normal_angle_to_y_deg'), '.2f')} | "
            f"{fmt(e5.get('spray', {}).get('sheet_view_deg'), '.0f')} | {fmt(e5.get('spray', {}).get('edge_view_deg'), '.1f')} | {fmt(r['max_density_deviation'], '.3f')} |"
        )
    w("")
    for r in res["speeds"]:
        if r.get("picture"):
            w(f"![V = {r['overrides']['jet_speed']} m/s]({r['picture']})\n")
    w("![distribution](jets/distribution_speeds.png)\n")
    w("Mass-flux distribution against Hasson & Peck, relative deviation per 10° bin, |φ| ≤ 30°, 4.7 m/s:\n")
    w("| r / d | outflux / inflow | max deviation from Hasson & Peck, abs(φ) ≤ 30° | mean deviation | max deviation, φ of the crossing velocity | mean |")
    w("|---|---|---|---|---|---|")
    for rd in (3, 4, 5, 6, 8):
        e = at_radius(res["speeds"][0], rd)
        if e:
            phi = np.radians(e["phi_deg"])
            sel = np.abs(phi) <= math.radians(30)
            hp = np.array(e["hasson_peck"])[sel]
            dev = np.abs(np.array(e["h_r_over_Rj2"])[sel] / hp - 1)
            dev_v = np.abs(np.array(e["h_r_over_Rj2_by_velocity"])[sel] / hp - 1)
            w(f"| {rd} | {e['outflux_over_inflow']:.3f} | {dev.max():.2f} | {dev.mean():.2f} | {dev_v.max():.2f} | {dev_v.mean():.2f} |")
    w("")
    w("The issue's measure (φ of the crossing point, 10° bins) meets the 20 % bound from 4 d outward and misses it at 3 d. "
      "The miss is near-field geometry, not a flux error: the counted curve is flatter than Hasson & Peck's at the centre "
      "(φ = 0 is under-filled) by an amount that falls with r, while the same crossings binned by the direction of their "
      "velocity give one curve at every radius. In a free sheet a particle keeps its velocity, so that curve is the one the "
      "position-binned curve tends to as r → ∞, the far field that Hasson & Peck's thin-sheet model describes; the "
      "difference at small r is what straight paths starting about one diameter upstream of the impingement point, in the "
      "jets' collision zone, produce (tests/test_jets.py: an origin 1 mm upstream depletes the centre bins by 13 % at 3 d). "
      "Hasson & Peck's own measurements (the source of the model's check) were made farther out.\n")
    mb = res["speeds"][0].get("mass_balance") or {}
    if mb:
        w(f"Mass balance at 4.7 m/s: {mb['particles_in']} particles in, {mb['particles_out']} out, held {mb['particles_in'] - mb['particles_out']} "
          f"(initial {mb['particles_initial']}); mass in − out = {mb['mass_in'] - mb['mass_out']:.6e} kg, held {res['speeds'][0]['mass_held']:.6e} kg.\n")
    w("## Resolution ladder (4.7 m/s, 10 ms)\n")
    w("| Δx (mm) | d/Δx | wall (s) | particle-steps/s | mean dev. from Hasson & Peck at 5 d | outflux/inflow at 5 d | sheet speed / V |")
    w("|---|---|---|---|---|---|---|")
    for r in res["ladder"]:
        dx = r["overrides"]["dx"]
        e5 = at_radius(r, 5) or {}
        w(f"| {dx * 1e3:g} | {D / dx:.1f} | {fmt(r['wall_seconds'], '.0f')} | {fmt(r['particle_steps_per_second'], '.2e')} | {fmt(hp_error(r), '.3f')} | {fmt(e5.get('outflux_over_inflow'), '.3f')} | {fmt(r.get('jets', {}).get('sheet_speed_over_jet_speed'), '.3f')} |")
    w("")
    w("![ladder](jets/distribution_ladder.png)\n")
    w("## K = 10 against K = 100, the artificial-stress presets, and h = Δx (4.7 m/s)\n")
    w("All at Δx = 0.3 mm to 10 ms (the paper's h = Δx too).\n")
    w("| run | status | steps | wall (s) | mean dev. from Hasson & Peck at 5 d | sheet speed / V | max abs(ρ/ρ0 − 1) |")
    w("|---|---|---|---|---|---|---|")
    for r in res["eos_factor"] + res["stress"][::2] + res["paper_h"]:
        w(f"| {r['name']} ({', '.join(f'{k}={v}' for k, v in r['overrides'].items())}) | {r['status']} | {r['n_steps']} | {fmt(r['wall_seconds'], '.0f')} | {fmt(hp_error(r), '.3f')} | {fmt(r.get('jets', {}).get('sheet_speed_over_jet_speed'), '.3f')} | {fmt(r['max_density_deviation'], '.3f')} |")
    w("")
    w("## Unequal jets (4.7 and 3.3 m/s, Δx = 0.3 mm, 10 ms)\n")
    w("| fitted sheet direction (°) | momentum balance (°) | difference (°) | outflux/inflow at 5 d |")
    w("|---|---|---|---|")
    for r in res.get("unequal", []):
        j = r.get("jets", {})
        e5 = at_radius(r, 5) or {}
        w(f"| {fmt(j.get('sheet_direction_deg'), '.2f')} | {fmt(j.get('momentum_direction_deg'), '.2f')} | {fmt(j.get('sheet_direction_error_deg'), '.2f')} | {fmt(e5.get('outflux_over_inflow'), '.3f')} |")
    w("")
    return L
