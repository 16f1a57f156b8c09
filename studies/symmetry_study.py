"""Speed against error for the jets: full, z and yz domains, outflow at 30 d and 10 d, Δx = 0.3,
0.2 and 0.15 mm (and 0.1 mm as a quarter), 4.7 m/s to 16 ms.

    python3 -m studies.symmetry_study [--quick] [--runs-dir DIR] [--reuse-only]

Runs the built-in `impinging-jets` scene (``studies.jets_common.run``: finished runs of the
same settings are reused; under --reuse-only a run whose folder is gone is taken from the
stored record), writes docs/reports/jets/symmetry.json and the plot
docs/reports/jets/symmetry_speed_error.png. The section "Speed against error: symmetry planes
and the outflow radius" of docs/reports/jets.md (``python3 -m studies.jets_page``) is rendered
from that file by :func:`render`.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

from . import jets_common
from .jets_common import measured_by, JETS, RADII_D, ROOT, RUNS, at_radius, fmt, machine, measures, run, stored, study_overrides

OUT_JSON = JETS / "symmetry.json"
PLOT = JETS / "symmetry_speed_error.png"
T_END = 0.016
SPEED = 4.7
# The smaller outflow: the largest probe radius (8 d = 16 mm) plus 2 d.
SMALL_OUTFLOW = 0.02
# (Δx, symmetry, outflow radius), cheapest first; Δx = 0.15 mm only where it is needed (the
# full domain is the reference, 28 min on two cores).
MATRIX = (
    [(0.0003, s, r) for s in ("none", "z", "yz") for r in (0.06, SMALL_OUTFLOW)]
    + [(0.0002, s, r) for s in ("none", "z", "yz") for r in (0.06, SMALL_OUTFLOW)]
    + [(0.00015, "yz", SMALL_OUTFLOW), (0.00015, "none", 0.06), (0.0001, "yz", SMALL_OUTFLOW)]
    + [(0.00015, "yz", 0.06), (0.00015, "z", SMALL_OUTFLOW)]
)
# The noise floor: the full domain again with the jet speed changed by 2e-8 (relative), a
# round-off-sized perturbation that the flow amplifies; its differences from the unperturbed
# run are what any change of the summation order does (run with one thread beside the study,
# so its wall time is not comparable).
CONTROL = (0.0002, 4.7000001)


# The runs whose views go into the docs (the runner copies every run's; the rest are removed).
PICTURES = {(0.00015, "none", 0.06), (0.00015, "yz", SMALL_OUTFLOW), (0.0001, "yz", SMALL_OUTFLOW)}


def keep_picture(rec, keep):
    if not keep and rec.get("picture"):
        (ROOT / "docs" / rec.pop("picture")).unlink(missing_ok=True)


def name_of(dx, sym, radius):
    return f"sym_{sym}_R{radius * 1e3:g}mm_dx{dx * 1e3:g}mm"


# The spray angles' own noise: each run's window cut into this many equal blocks (batch means).
ANGLE_BLOCKS = 4
# The pairs whose angles are compared block by block: the issue's comparison, and the control.
ANGLE_PAIRS = [((0.00015, "yz", SMALL_OUTFLOW), (0.00015, "none", 0.06)), ("control", (0.0002, "none", 0.06))]


def angle_blocks(out_dir, window, n=ANGLE_BLOCKS):
    """The spray angles at 5 d (sheet and edge views, degrees) over n equal blocks of the window,
    and their means and standard errors (sd/sqrt(n), treating the blocks as independent)."""
    import numpy as np
    from sphjet.analysis import jets

    t0, t1 = window
    cuts = np.linspace(t0, t1, n + 1)
    per = {"sheet_view_deg": [], "edge_view_deg": []}
    for a, b in zip(cuts[:-1], cuts[1:]):
        e5 = at_radius({"jets": jets.analyse(out_dir, window=(a, b))}, 5) or {}
        for k in per:
            per[k].append(e5.get("spray", {}).get(k, float("nan")))
    out = {"blocks": n}
    for k, v in per.items():
        v = np.array(v, float)
        out[k] = {"per_block": v.tolist(), "mean": float(v.mean()), "se": float(v.std(ddof=1) / math.sqrt(n))}
    return out


def angle_comparison(runs, runs_dir, window, recorded=()):
    """Block statistics of the spray angles for each pair of ANGLE_PAIRS found among the runs;
    a pair whose run folders are gone is taken from ``recorded`` (the stored comparison)."""
    def find(key):
        if key == "control":
            return next((r for r in runs if r.get("control")), None)
        return next((r for r in runs if (r["dx"], r["symmetry"], r["outflow_radius"]) == key and not r.get("control")), None)

    out = []
    for a, b in ANGLE_PAIRS:
        ra, rb = find(a), find(b)
        if not (ra and rb and ra.get("status") == rb.get("status") == "completed"):
            continue
        if not all((Path(runs_dir) / r["name"] / "summary.json").exists() for r in (ra, rb)):
            out += [row for row in recorded if (row["run"], row["reference"]) == (ra["name"], rb["name"])]
            continue
        sa, sb = (angle_blocks(Path(runs_dir) / r["name"], window) for r in (ra, rb))
        row = {"run": ra["name"], "reference": rb["name"], "run_blocks": sa, "reference_blocks": sb}
        for k in ("sheet_view_deg", "edge_view_deg"):
            row[k] = {"difference": sa[k]["mean"] - sb[k]["mean"], "se": math.hypot(sa[k]["se"], sb[k]["se"]),
                      "relative": sa[k]["mean"] / sb[k]["mean"] - 1.0}
        out.append(row)
    return out


def compare(part, ref):
    """Each measure's difference from the reference run: relative, except for the Hasson & Peck
    deviations and the angles, which are compared absolutely (the issue: 2 % relative or 0.02
    absolute on the deviations)."""
    out = {}
    for k, v in part.items():
        r = ref.get(k)
        if v is None or r is None:
            out[k] = None
        elif k.startswith("hp_mean_dev") or k.endswith(("_deg", "deg_5d")):
            out[k] = v - r
        else:
            out[k] = v / r - 1.0 if r else None
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="coarse and short: checks the script, not for the report")
    ap.add_argument("--runs-dir", default=str(RUNS))
    ap.add_argument("--reuse-only", action="store_true")
    ap.add_argument("--max-dx-index", type=int, default=None, help="stop after this many matrix entries")
    args = ap.parse_args(argv)
    runs_dir = Path(args.runs_dir)
    recorded = stored(OUT_JSON)
    matrix = [(0.0006, s, r) for s in ("none", "yz") for r in (0.06, SMALL_OUTFLOW)] if args.quick else MATRIX
    t_end = 0.004 if args.quick else T_END
    runs = []
    for dx, sym, radius in matrix[: args.max_dx_index]:
        ov = study_overrides(dx, SPEED, sym, **({} if radius == 0.06 else {"outflow_radius": radius}))
        rec = run(name_of(dx, sym, radius), runs_dir, ov, t_end, (0.6 * t_end, t_end), reuse_only=args.reuse_only, recorded=recorded)
        keep_picture(rec, (dx, sym, radius) in PICTURES)
        rec.update({"dx": dx, "symmetry": sym, "outflow_radius": radius, "measures": measures(rec)})
        runs.append(rec)
    if not args.quick:
        dx, v = CONTROL
        rec = run(f"control_perturbed_dx{dx * 1e3:g}mm", runs_dir, {"dx": dx, "jet_speed": v}, t_end, (0.6 * t_end, t_end), reuse_only=args.reuse_only, recorded=recorded)
        keep_picture(rec, False)
        rec.update({"dx": dx, "symmetry": "none", "outflow_radius": 0.06, "control": True, "measures": measures(rec)})
        runs.append(rec)
    for rec in runs:
        ref = next((r for r in runs if r["dx"] == rec["dx"] and r["symmetry"] == "none" and r["outflow_radius"] == 0.06 and not r.get("control")), None)
        rec["against_full"] = compare(rec["measures"], ref["measures"]) if ref and ref.get("jets") and rec.get("jets") else None
        if ref and ref.get("n_steps") and rec.get("n_steps") and not rec.get("control"):
            rec["wall_over_full"] = rec["wall_seconds"] / ref["wall_seconds"] if ref["wall_seconds"] else None
            # Work: final particle count × steps (a proxy for Σ particles per step).
            rec["particle_steps_over_full"] = (rec["n_particles_final"] * rec["n_steps"]) / (ref["n_particles_final"] * ref["n_steps"])
    old_blocks = json.loads(OUT_JSON.read_text()).get("angle_blocks", []) if OUT_JSON.exists() else []
    res = {"runs": runs, "t_end": t_end, "speed": SPEED, "quick": args.quick, "machine": machine(),
           "angle_blocks": angle_comparison(runs, runs_dir, (0.6 * t_end, t_end), old_blocks)}
    OUT_JSON.parent.mkdir(parents=True, exist_ok=True)
    OUT_JSON.write_text(json.dumps(res, indent=1))
    plot(res)
    print(f"wrote {OUT_JSON}; the page: python3 -m studies.jets_page")


def plot(res):
    from sphjet.plots import _pyplot

    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7, 4.5), constrained_layout=True)
    marks = {"none": "o", "z": "s", "yz": "^"}
    drawn = 0
    colours = {0.0003: "tab:blue", 0.0002: "tab:orange", 0.00015: "tab:green", 0.0001: "tab:red"}
    for rec in res["runs"]:
        err = rec["measures"].get("hp_mean_dev_5d")
        if rec.get("wall_seconds") is None or err is None:
            continue
        drawn += 1
        filled = rec["outflow_radius"] == 0.06
        ax.scatter(
            rec["wall_seconds"],
            err,
            marker=marks[rec["symmetry"]],
            s=55,
            facecolors=colours.get(rec["dx"], "k") if filled else "none",
            edgecolors=colours.get(rec["dx"], "k"),
        )
    for dx, c in colours.items():
        ax.scatter([], [], color=c, label=f"Δx = {dx * 1e3:g} mm")
    for s, mk in marks.items():
        ax.scatter([], [], marker=mk, color="grey", label={"none": "full", "z": "z half", "yz": "yz quarter"}[s])
    ax.scatter([], [], marker="o", facecolors="none", edgecolors="grey", label="outflow 10 d (open)")
    if drawn:
        ax.set_xscale("log")
    ax.set_xlabel("wall time (s), 4.7 m/s to 16 ms")
    ax.set_ylabel("mean |deviation| from Hasson & Peck at 5 d")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.savefig(PLOT, dpi=120)
    plt.close(fig)


def render(res, when) -> list[str]:
    """The docs/reports/jets.md section for docs/reports/jets/symmetry.json, measured at ``when``."""
    L = []
    w = L.append
    w("## Speed against error: symmetry planes and the outflow radius\n")
    w(measured_by("symmetry_study", OUT_JSON, when) + f". All runs at {res['speed']} m/s "
      f"to {res['t_end'] * 1e3:g} ms, the flux window the last 40 %. `symmetry=z` simulates the half above the jets' plane, "
      "`symmetry=yz` also cuts at the plane between the jets (a quarter); `outflow_radius` removes fluid beyond that radius "
      "(30 d = 60 mm is the paper's, 10 d = 20 mm is the largest probe radius plus 2 d). Differences are against the full "
      "domain with the 30 d outflow at the same Δx: relative for fluxes, speeds and distances, absolute for the Hasson & Peck "
      "deviations and the angles. The yz quarter forces the sheet to stay in the plane between the jets: antisymmetric "
      "motion (flapping, an impact wave that is not mirror-symmetric) cannot develop.\n")
    w("| Δx (mm) | domain | outflow | status | particles at end | steps | wall (s) | wall / full | particle-steps / full | HP dev. 3 d | 4 d | 5 d | 6 d | 8 d | outflux/inflow 5 d | sheet speed / V | spray, sheet view (°) | edge view (°) | breakup distance (mm) |")
    w("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in res["runs"]:
        m = r["measures"]
        label = "full, V + 2e-8 V (control)" if r.get("control") else jets_common.label(r["symmetry"])
        w(
            f"| {r['dx'] * 1e3:g} | {label} | {r['outflow_radius'] / 0.002:g} d | {r['status']} | {fmt(r['n_particles_final'], 'd') if r['n_particles_final'] else 'n/a'} | {r['n_steps']} | "
            f"{fmt(r['wall_seconds'], '.0f')} | {fmt(r.get('wall_over_full'), '.3f')} | {fmt(r.get('particle_steps_over_full'), '.3f')} | "
            + " | ".join(fmt(m.get(f"hp_mean_dev_{rd}d"), ".3f") for rd in RADII_D)
            + f" | {fmt(m.get('outflux_over_inflow_5d'), '.3f')} | {fmt(m.get('sheet_speed_over_V'), '.3f')} | {fmt(m.get('spray_sheet_view_deg_5d'), '.1f')} | {fmt(m.get('spray_edge_view_deg_5d'), '.1f')} | {fmt(m.get('breakup_distance_mm'), '.1f')} |"
        )
    w("")
    w("Largest difference from the full domain (30 d outflow, same Δx), over the flux and sheet measures (Hasson & Peck "
      "deviations at 3-8 d, outflux/inflow at 3-8 d, sheet speed, spray angles at 5 d; the breakup distance apart, since the "
      "10 d outflow cuts the sheet):\n")
    w("| Δx (mm) | domain | outflow | largest HP deviation change (abs.) | largest outflux/inflow change (rel.) | sheet speed (rel.) | spray angles (abs., °) | breakup distance (rel.) |")
    w("|---|---|---|---|---|---|---|---|")
    for r in res["runs"]:
        c = r.get("against_full")
        if not c or (r["symmetry"] == "none" and r["outflow_radius"] == 0.06 and not r.get("control")):
            continue
        hp = [c[f"hp_mean_dev_{rd}d"] for rd in RADII_D if c.get(f"hp_mean_dev_{rd}d") is not None]
        fl = [c[f"outflux_over_inflow_{rd}d"] for rd in RADII_D if c.get(f"outflux_over_inflow_{rd}d") is not None]
        ang = [c[k] for k in ("spray_sheet_view_deg_5d", "spray_edge_view_deg_5d") if c.get(k) is not None]
        big = lambda xs: max(xs, key=abs) if xs else None
        label = "full, V + 2e-8 V (control)" if r.get("control") else jets_common.label(r["symmetry"])
        w(f"| {r['dx'] * 1e3:g} | {label} | {r['outflow_radius'] / 0.002:g} d | {fmt(big(hp), '+.3f')} | {fmt(big(fl), '+.3f')} | "
          f"{fmt(c.get('sheet_speed_over_V'), '+.3f')} | {fmt(big(ang), '+.1f')} | {fmt(c.get('breakup_distance_mm'), '+.2f')} |")
    w("")
    pair = {(r["symmetry"], r["outflow_radius"]): r for r in res["runs"] if r["dx"] == 0.00015 and not r.get("control")}
    full, quarter = pair.get(("none", 0.06)), pair.get(("yz", SMALL_OUTFLOW))
    if full and quarter and full.get("wall_seconds") and quarter.get("wall_seconds"):
        w(f"The issue's comparison at Δx = 0.15 mm: the yz quarter with the 10 d outflow ran in {quarter['wall_seconds']:.0f} s, the "
          f"full domain with the 30 d outflow in {full['wall_seconds']:.0f} s, a ratio of **{quarter['wall_seconds'] / full['wall_seconds']:.3f}** "
          "(bound 1/4).\n")
    w("How the wall times were taken (2-core Intel Xeon, 2 threads): the two Δx = 0.15 mm rows of the issue's comparison "
      "were rerun at commit 1341807 (2026-12-18), back to back on an otherwise idle machine, with the engine that computes only one of each "
      "real-ghost pair and its mirror twin (below); every other row is from the engine of commit 19b5215 (2026-12-18), which computed both twins "
      "(the same sums to round-off), and ran while builds and tests shared the cores, so its wall time is an upper bound and "
      "its ratio is noisy (the particle-steps column, final particle count × steps, is not). The control row ran on one "
      "thread. What the planes cost: every particle within 2h of a plane has a mirror image in the grid, and the sheet lies "
      "in the plane between the jets, so the yz quarter carries about one image per real particle (13 055 images for 14 378 "
      "particles at 0.15 mm, 10 d), against 0.15 per particle for the z half at 0.2 mm. Images pair only with real "
      "particles, which took 15 % off a 0.2 mm quarter's step (identical frames); a real-ghost pair (i, image of j) and its "
      "twin (j, image of i) are mirror images, so only the one whose real particle has the lower id is computed and the "
      "image's side of it is mirrored into its source: another 14 % off the 0.15 mm quarter (159 s → 137 s). The control "
      "row is the noise floor: a round-off-sized change of the jet speed moves the Hasson & Peck deviations by up to 0.014 "
      "and the sheet-view spray angle by 2.3°.\n")
    if res.get("angle_blocks"):
        w(f"The spray angles' own noise: each run's window cut into {ANGLE_BLOCKS} blocks of equal length, the angle at 5 d "
          "measured in each, and the difference of the block means with its standard error (sd/sqrt(blocks) of each run, "
          "combined; the blocks are treated as independent, so this is a lower bound on the error):\n")
        w("| run | reference | view | run's blocks (°) | reference's blocks (°) | difference (°) | ± SE (°) | relative |")
        w("|---|---|---|---|---|---|---|---|")
        for row in res["angle_blocks"]:
            for k, view in (("sheet_view_deg", "sheet"), ("edge_view_deg", "edge")):
                blocks = lambda b: ", ".join(f"{v:.1f}" if k == "sheet_view_deg" else f"{v:.2f}" for v in b[k]["per_block"])
                d = row[k]
                w(f"| {row['run']} | {row['reference']} | {view} | {blocks(row['run_blocks'])} | {blocks(row['reference_blocks'])} | "
                  f"{d['difference']:+.2f} | {d['se']:.2f} | {100 * d['relative']:+.1f} % |")
        w("")
        row = res["angle_blocks"][0]
        sv, ev = row["sheet_view_deg"], row["edge_view_deg"]
        ref_sheet = row["reference_blocks"]["sheet_view_deg"]["mean"]
        bound = 0.02 * ref_sheet
        text = (f"For the issue's comparison ({row['run']} against {row['reference']}) the sheet-view angle differs by "
                f"{sv['difference']:+.2f}° ({abs(sv['difference']) / sv['se']:.1f} standard errors); the 2 % bound is "
                f"{bound:.2f}°, ")
        text += ("less than twice the standard error of the difference: one run of each cannot tell whether the quarter "
                 "meets it. " if bound < 2 * sv["se"] else "more than twice the standard error of the difference. ")
        text += (f"The edge-view angle differs by {ev['difference']:+.2f}° ({abs(ev['difference']) / ev['se']:.1f} standard "
                 "errors)")
        text += (": far beyond its noise, it is the plane between the jets holding the sheet flat (no flapping), the "
                 "physics the quarter leaves out.\n" if abs(ev["difference"]) > 3 * ev["se"] else ", within its noise.\n")
        w(text)
    w("![mean deviation from Hasson & Peck at 5 d against wall time](jets/symmetry_speed_error.png)\n")
    w("Does the near-field deviation fall with resolution? The yz quarter with the 10 d outflow, down to Δx = 0.1 mm "
      "(d/Δx = 20): the largest deviation from Hasson & Peck over |φ| ≤ 30°, with φ of the crossing point (the issue's "
      "measure) and with φ of the crossing velocity (the far-field curve, docs/reports/jets.md above):\n")
    w("| Δx (mm) | d/Δx | max dev. 3 d | 5 d | 8 d | by velocity, 3 d | 5 d | 8 d |")
    w("|---|---|---|---|---|---|---|---|")
    for r in res["runs"]:
        if r["symmetry"] != "yz" or r["outflow_radius"] != SMALL_OUTFLOW or not r.get("jets"):
            continue
        e = {rd: at_radius(r, rd) or {} for rd in (3, 5, 8)}
        pos = " | ".join(fmt(e[rd].get("max_rel_dev_hasson_peck_30deg"), ".3f") for rd in (3, 5, 8))
        vel = " | ".join(fmt(e[rd].get("max_rel_dev_hasson_peck_30deg_by_velocity"), ".3f") for rd in (3, 5, 8))
        w(f"| {r['dx'] * 1e3:g} | {0.002 / r['dx']:.1f} | {pos} | {vel} |")
    w("")
    w("The position-binned deviation at 3 d does not fall from 0.15 to 0.1 mm (0.25 to 0.27): it is the near-field "
      "geometry described above, not resolution. Binned by the crossing velocity, the deviation halves with each "
      "refinement, to 3-4 % at 0.1 mm.\n")
    w("A finer default: since commit 7dd6c7a (2026-12-18) the scene's defaults are the yz quarter at 0.2 mm with the 10 d outflow, "
      "to 12 ms (the sections \"A finer default\" below: the candidates measured back to back by "
      "`python3 -m studies.default_candidates`, and their run-to-run scatter by `python3 -m studies.default_ensemble`). The runs of "
      "this study were made when the defaults were the full domain at 0.3 mm with the 30 d outflow; every row sets "
      "its domain and outflow.\n")
    for r in res["runs"]:
        if r.get("picture"):
            label = {"none": "full domain", "z": "z half", "yz": "yz quarter, unfolded"}[r["symmetry"]]
            w(f"![Δx = {r['dx'] * 1e3:g} mm, {label}, outflow {r['outflow_radius'] / 0.002:g} d]({r['picture']})\n")
    return L


if __name__ == "__main__":
    main()
