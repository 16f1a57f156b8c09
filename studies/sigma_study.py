"""The impinging jets with and without surface tension (water, σ = 0.0728 N/m), 4.7 m/s to 16 ms:
at the default Δx = 0.3 mm on the full domain, and at the paper's Δx = 0.15 mm as the yz quarter
with the paper's 30 d outflow (docs/reports/jets.md, "Speed against error": within 2 % of the full
domain on every diagnostic but the edge-view angle).

    python3 -m studies.sigma_study [--reuse-only]

Runs through ``studies.jets_common.run`` (finished runs of the same settings are reused; under
--reuse-only a run whose folder is gone is taken from the stored record) and writes
docs/reports/jets/sigma.json. The section "Surface tension" of docs/reports/jets.md
(``python3 -m studies.jets_page``) is rendered from that file by :func:`render`.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from .jets_common import measured_by, JETS, RUNS, fmt, machine, measures, run, stored, study_overrides

OUT_JSON = JETS / "sigma.json"
T_END = 0.016
SPEED = 4.7
SIGMA = 0.0728
# (Δx, symmetry), each run with σ = 0 and σ = SIGMA.
MATRIX = [(0.0003, "none"), (0.00015, "yz")]


def name_of(dx, sym, sigma):
    return f"sigma{sigma:g}_{sym}_dx{dx * 1e3:g}mm"


def spray_measures(out):
    """Breakup length and the resolved drops' sizes from the run's summary.json spray section."""
    s = json.loads((out / "summary.json").read_text()).get("spray") or {}
    b, d = s.get("breakup_length") or {}, s.get("drops") or {}
    return {
        "breakup_length_mm": None if b.get("mean") is None else 1e3 * b["mean"],
        "breakup_std_mm": None if b.get("std") is None else 1e3 * b["std"],
        "drops_resolved": d.get("count"),
        "drops_unresolved": d.get("count_unresolved"),
        "D32_mm": None if d.get("D32") is None else 1e3 * d["D32"],
        "resolved_min_diameter_mm": None if d.get("resolved_min_diameter") is None else 1e3 * d["resolved_min_diameter"],
    }


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs-dir", default=str(RUNS))
    ap.add_argument("--reuse-only", action="store_true")
    args = ap.parse_args(argv)
    runs_dir = Path(args.runs_dir)
    recorded = stored(OUT_JSON)
    runs = []
    for dx, sym in MATRIX:
        for sigma in (0.0, SIGMA):
            ov = study_overrides(dx, SPEED, sym, **({"sigma": sigma} if sigma else {}))
            name = name_of(dx, sym, sigma)
            rec = run(name, runs_dir, ov, T_END, (0.6 * T_END, T_END), reuse_only=args.reuse_only, recorded=recorded)
            rec.update({"dx": dx, "symmetry": sym, "sigma": sigma, "measures": measures(rec)})
            if (runs_dir / name / "summary.json").exists():
                rec["spray"] = spray_measures(runs_dir / name)
            runs.append(rec)
    res = {"runs": runs, "t_end": T_END, "speed": SPEED, "machine": machine()}
    OUT_JSON.parent.mkdir(parents=True, exist_ok=True)
    OUT_JSON.write_text(json.dumps(res, indent=1))
    print(f"wrote {OUT_JSON}; the page: python3 -m studies.jets_page")


def render(res, when) -> list[str]:
    """The docs/reports/jets.md section for docs/reports/jets/sigma.json, measured at ``when``."""
    L = []
    w = L.append
    w("## Surface tension\n")
    w(measured_by("sigma_study", OUT_JSON, when) + f". Water jets at {res['speed']} m/s to "
      f"{res['t_end'] * 1e3:g} ms, without surface tension and with σ = {SIGMA} N/m (`--set sigma={SIGMA}`; docs/model.md, "
      "\"Surface tension\"), at the default Δx = 0.3 mm on the full domain and at the paper's 0.15 mm as the yz quarter with "
      "the 30 d outflow (unfolded into the full flow for every measure). The Weber number on the jet diameter is "
      f"ρV²d/σ = {998.2 * res['speed'] ** 2 * 0.002 / SIGMA:.0f}. Drops are connected components (link 1.5 Δx) of at least 14 "
      "particles, pooled over the last 40 % of the run (`sphjet.analysis.spray`).\n")
    w("| Δx (mm) | domain | σ (N/m) | status | particles at end | steps | wall (s) | HP dev. 3 d | 5 d | 8 d | outflux/inflow 5 d | sheet speed / V | spray, sheet view (°) | edge view (°) | breakup length (mm) | resolved drops | D32 (mm) | smallest resolved D (mm) |")
    w("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in res["runs"]:
        m, s = r["measures"], r.get("spray") or {}
        label = {"none": "full", "yz": "yz quarter"}[r["symmetry"]]
        bl = "n/a" if s.get("breakup_length_mm") is None else f"{s['breakup_length_mm']:.1f} ± {s['breakup_std_mm']:.1f}"
        w(
            f"| {r['dx'] * 1e3:g} | {label} | {r['sigma']:g} | {r['status']} | {fmt(r['n_particles_final'], 'd') if r['n_particles_final'] else 'n/a'} | "
            f"{r['n_steps']} | {fmt(r['wall_seconds'], '.0f')} | "
            + " | ".join(fmt(m.get(f"hp_mean_dev_{rd}d"), ".3f") for rd in (3, 5, 8))
            + f" | {fmt(m.get('outflux_over_inflow_5d'), '.3f')} | {fmt(m.get('sheet_speed_over_V'), '.3f')} | "
            f"{fmt(m.get('spray_sheet_view_deg_5d'), '.1f')} | {fmt(m.get('spray_edge_view_deg_5d'), '.1f')} | {bl} | "
            f"{s.get('drops_resolved', 'n/a')} | {fmt(s.get('D32_mm'), '.2f')} | {fmt(s.get('resolved_min_diameter_mm'), '.2f')} |"
        )
    w("")
    with_sigma = [r for r in res["runs"] if r["sigma"] and (r.get("spray") or {}).get("D32_mm")]
    if with_sigma:
        parts = [f"D32 = {r['spray']['D32_mm']:.2f} mm = {r['spray']['D32_mm'] / (r['dx'] * 1e3):.1f} Δx at Δx = {r['dx'] * 1e3:g} mm"
                 for r in with_sigma]
        ratios = [r["spray"]["D32_mm"] / (r["dx"] * 1e3) for r in with_sigma]
        follows = len(ratios) > 1 and max(ratios) / min(ratios) < 1.25
        verdict = ("The Sauter diameter follows the spacing (its ratio to Δx changes by less than 25 % when Δx halves): it is "
                   "resolution, not physics (issue 17)." if follows else
                   "The Sauter diameter does not simply follow the spacing (its ratio to Δx changes by 25 % or more when Δx "
                   "halves).")
        pairs = []
        for r in with_sigma:
            base = next((b for b in res["runs"] if b["dx"] == r["dx"] and b["symmetry"] == r["symmetry"] and not b["sigma"]), None)
            if base and base.get("spray"):
                pairs.append(f"{r['spray']['drops_resolved']} resolved drops against {base['spray']['drops_resolved']} without σ, "
                             f"breakup length {r['spray']['breakup_length_mm']:.1f} against {base['spray']['breakup_length_mm']:.1f} mm "
                             f"at Δx = {r['dx'] * 1e3:g} mm")
        w("With σ the sheet breaks into drops: " + "; ".join(parts) + ". " + verdict + " The lace that the sheet tears into "
          "without σ (it thins below the spacing) is collected by σ into fewer, larger drops (" + "; ".join(pairs) + "); the "
          "sheet still tears where it thins to about the spacing, so its breakup length is the resolution's, not σ's. "
          "Resolving the sheet to its physical breakup takes finer spacings than these (issue 17).\n")
    w("Wall times: runs on a 2-core Intel Xeon with 2 threads while other work shared the cores (upper bounds); the cost "
      "of the surface-tension passes alone is in docs/reports/performance.md.\n")
    for r in res["runs"]:
        if r.get("picture"):
            label = {"none": "full domain", "yz": "yz quarter, unfolded"}[r["symmetry"]]
            w(f"![Δx = {r['dx'] * 1e3:g} mm, {label}, σ = {r['sigma']:g} N/m]({r['picture']})\n")
    return L


if __name__ == "__main__":
    main()
