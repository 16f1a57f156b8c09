"""docs/reports/spray.md: the closed-rim sheets of `closed-rim-jets` against Taylor's rim, and the spray
of the impinging jets with surface tension.

    python3 -m studies.spray_report [--reuse-only | --records-only]

Runs `closed-rim-jets` at each (We, Δx) of MATRIX, `fluid-chain` at each Δx of CHAIN_DX and
`impinging-jets` with σ at the paper's speeds on each (Δx, domain) of PAPER_RUNGS
(``studies.runner``: a finished run of the same settings is reused) into
out/spray-report/<name>, post-processes each folder (`sphjet.post.post_process`:
summary.json's `closed_sheet` and `spray` sections, spray.png, views.png), writes
docs/reports/spray/results.json and the pictures under docs/reports/spray/, and renders
docs/reports/spray.md. --reuse-only runs nothing (a run whose folder is gone is taken from
results.json); --records-only rewrites the page from results.json alone. The jets' spray
(σ = 0 against σ = 0.0728 N/m) is read from ``studies.sigma_study``'s runs in out/jets-report,
post-processed here when their spray.png is missing.
"""

from __future__ import annotations

import argparse
import json
import math
import shutil
from pathlib import Path

import numpy as np

from sphjet import Kind

from . import runner
from .header import ROOT, measured, report_header
from .jets_common import RUNS as JETS_RUNS_DIR
from .jets_common import machine, pinned
from .pages import write_page

COMMAND = "python3 -m studies.spray_report --records-only"
PAGE = ROOT / "docs" / "reports" / "spray.md"
PICS = ROOT / "docs" / "reports" / "spray"
OUT_JSON = PICS / "results.json"
#: Where the records without a machine of their own were measured (the page of their commit says so).
RECORDED_ON = "2 CPUs, x86_64"
HALF_ANGLE = math.radians(30)

# (We, Δx, t_end, outflow radius): R_j/Δx = 5 and 8 (We = 4), 5 and 6.7 (We = 8) for d = 2 mm;
# We = 8 at R_j/Δx = 8 would take about an hour on 2 cores. The outflow is beyond the sheets'
# measured ends (well short of Taylor's r(0) = 3.48 We R_j: see the report). The runs are as
# long as the start-up needs: at R_j/Δx = 5 the first link's end settled after about 95 ms at
# We = 4 and 40 ms at We = 8.
MATRIX = [
    (4.0, 0.0002, 0.16, 0.025),
    (4.0, 0.000125, 0.12, 0.025),
    (8.0, 0.0002, 0.1, 0.04),
    (8.0, 0.00015, 0.08, 0.04),
]
# The same jets without surface tension at the coarse Δx (a control: what σ changes). `weber`
# needs σ, so the control gives We = 4's jet speed instead.
CONTROL = {"weber": 4.0, "dx": 0.0002, "t_end": 0.05}
# The paper's three speeds with σ (impinging-jets) on a ladder of (Δx, domain) rungs; each run
# lasts as many transits as 16 ms at 4.7 m/s (t_end and the output interval scale as 1/V). The
# full domain at 0.15 mm would take about 40 min a speed here, so the finest rung is the yz
# quarter, and the quarter also runs at 0.2 mm to measure what the quarter itself changes.
PAPER_SPEEDS = [4.7, 13.6, 32.6]
PAPER_RUNGS = [(0.0003, "none"), (0.0002, "none"), (0.0002, "yz"), (0.00015, "yz")]
SIGMA = 0.0728
# Sanjay & Das (2017)'s fluid chain (`fluid-chain`, the yz quarter) at R_j/Δx = 5 and 6.25.
CHAIN_DX = [0.0005, 0.0004]
# The chain's views span ±30 mm (6 d) across the bisector; particles beyond are counted.
CHAIN_VIEW_HALF_WIDTH = 30.0
JETS_RUNS = ["sigma0_none_dx0.3mm", "sigma0.0728_none_dx0.3mm", "sigma0_yz_dx0.15mm", "sigma0.0728_yz_dx0.15mm"]


def name_of(we, dx):
    return f"we{we:g}_dx{dx * 1e3:g}mm"


def closed_overrides(we, dx, t_end, outflow):
    return {"weber": we, "dx": dx, "t_end": t_end, "outflow_radius": outflow}


def paper_name(v, dx, symmetry="none"):
    return f"paper_v{v:g}_dx{dx * 1e3:g}mm" + ("" if symmetry == "none" else f"_{symmetry}")


def paper_overrides(v, dx, symmetry="none"):
    scale = 4.7 / v
    ov = {"jet_speed": v, "dx": dx, "sigma": SIGMA, "t_end": round(0.016 * scale, 6), "output_interval": round(0.0005 * scale, 7)}
    if symmetry != "none":
        ov["symmetry"] = symmetry
    return ov


def jet_speed(we, sigma=0.0728, rho0=998.2, r_j=0.001):
    return math.sqrt(we * sigma / (rho0 * r_j))


# A paper-speed run that fails this late (a fraction of t_end) is measured on the frames it has:
# its window, the last 40 % of the time it reached, is still nearly the planned one.
MEASURE_FAILED_AFTER = 0.9


def measurable(summary):
    """Whether a run's frames can be measured: it completed, or it failed after
    MEASURE_FAILED_AFTER of its end time."""
    if summary.get("status") == "completed":
        return True
    return str(summary.get("status", "")).startswith("failed") and summary["time"] >= MEASURE_FAILED_AFTER * summary["t_end"]


def run(out, scene, overrides, reuse_only):
    """Run (or reuse) one scene into ``out`` and post-process it (a late failure too:
    :func:`measurable`); returns its summary or None."""
    from sphjet.post import post_process

    if scene == "impinging-jets":
        overrides = pinned(overrides)
    summary, _ = runner.run_one(scene, out.name, overrides, out.parent, reuse_only=reuse_only)
    if summary is not None and measurable(summary) and "spray" not in summary:
        post_process(out)
        summary = runner.summary(out)
    return summary


def views(out, path, title, weber=None, half_width=None):
    """Face-on (x-z) and side (x-y) views of the last frame, with Taylor's rim on the first;
    ``half_width`` (mm) limits both views across the bisector. Returns how many fluid particles
    lie beyond it (0 without a limit)."""
    from sphjet.analysis.jets import taylor_rim
    from sphjet.io import read_last_frame
    from sphjet.plots import _pyplot, _save

    plt = _pyplot()
    f = read_last_frame(out)
    x = np.asarray(f.points)[np.asarray(f.point_data["kind"]).ravel() == Kind.FLUID] * 1e3
    fig, axes = plt.subplots(2, 1, figsize=(9, 6.5), constrained_layout=True)
    for ax, j, label in ((axes[0], 2, "z (mm): face-on, the sheet plane"), (axes[1], 1, "y (mm): edge-on, the jets' plane")):
        ax.scatter(x[:, 0], x[:, j], s=0.3, c="tab:blue", linewidths=0)
        ax.set_aspect("equal")
        if half_width is not None:
            ax.set_ylim(-half_width, half_width)
        ax.set_xlim(-6, max(30.0, 1.05 * float(x[:, 0].max())))
        ax.set_ylabel(label)
    if weber is not None:
        phi = np.linspace(-math.pi / 2, math.pi / 2, 200)
        r = taylor_rim(phi, weber, HALF_ANGLE)  # in R_j = 1 mm
        axes[0].plot(r * np.cos(phi), r * np.sin(phi), "r--", lw=1, label="Taylor's rim (1960)")
        axes[0].legend(loc="upper right", fontsize=8)
    axes[1].set_xlabel("x (mm)")
    fig.suptitle(title)
    _save(fig, path)
    plt.close(fig)
    return 0 if half_width is None else int(np.count_nonzero(np.abs(x[:, 1:]).max(axis=1) > half_width))


def fmt(v, spec=".2f"):
    return "–" if v is None or (isinstance(v, float) and not math.isfinite(v)) else format(v, spec)


def closed_row(rec):
    c = rec["closed_sheet"]
    phi = np.array(c["phi_deg"])
    edge = np.array([np.nan if v is None else v for v in c["edge_over_Rj"]])
    taylor = np.array(c["taylor_over_Rj"])
    dev = np.abs(edge / taylor - 1)
    thin = taylor >= 2.0  # where Taylor's rim lies beyond the jets' own width
    mean = c["closure_over_Rj"]["mean"]
    return {
        "We": c["weber"],
        "R_over_dx": c["jet_radius_over_dx"],
        "closure": mean,
        "closure_std": c["closure_over_Rj"]["std"],
        "closed": f"{c['closure_over_Rj']['frames_closed']}/{c['frames']}",
        "taylor": c["taylor_closure_over_Rj"],
        "ratio": None if mean is None else mean / c["taylor_closure_over_Rj"],
        "max_dev_90": float(np.nanmax(dev[np.abs(phi) <= 90])) if np.isfinite(dev).any() else None,
        "max_dev_thin": float(np.nanmax(dev[thin])) if np.isfinite(dev[thin]).any() else None,
        "thin_phi": float(np.max(np.abs(phi[thin]))) if thin.any() else None,
    }


def yoon_diameter(speed, d=0.002, rho_l=998.2, rho_g=1.2, sigma=SIGMA):
    """Yoon (2004)'s correlation as the project's reference notes give it (docs: capillary
    references): D = 1.64 d (ρg/ρl)^(−1/6) We^(−1/3), We = ρl V² d / σ."""
    return 1.64 * d * (rho_g / rho_l) ** (-1 / 6) * (rho_l * speed**2 * d / sigma) ** (-1 / 3)


def drop_row(name, s):
    d = s.get("drops", {}) if s else {}
    b = s.get("breakup_length", {}) if s else {}
    d32 = d.get("D32")
    return (
        f"| {name} | {d.get('count', '–')} | {fmt(None if d32 is None else d32 * 1e3)} | "
        f"{fmt(None if d32 is None else d32 / s['dx'], '.1f')} | {fmt(None if d.get('Dv50') is None else d['Dv50'] * 1e3)} | "
        f"{fmt((s or {}).get('ligaments', {}).get('per_frame'), '.1f')} | "
        f"{fmt(None if b.get('mean') is None else b['mean'] * 1e3, '.1f')} ± {fmt(None if b.get('std') is None else b['std'] * 1e3, '.1f')} |"
    )


def exponent(coarse, fine, ratio):
    """p in measure ∝ Δx^p from two resolutions Δx ratio apart (None without both)."""
    if not coarse or not fine or coarse <= 0 or fine <= 0:
        return None
    return math.log(coarse / fine) / math.log(ratio)


DOMAIN_WORDS = {"none": "full", "yz": "yz quarter"}


def picture_lines(recs, caption):
    """Markdown pictures of the records that have one, captioned by ``caption(record)``."""
    return [f"![{caption(r)}]({r['picture']})" for r in recs if r.get("picture")] + [""]


def paper_measures(rec):
    """(D32, breakup length) of one paper-speed run, None where missing."""
    sp = rec.get("spray") or {}
    return (sp.get("drops") or {}).get("D32"), (sp.get("breakup_length") or {}).get("mean")


def paper_section(paper):
    lines = [
        "## The paper's speeds with surface tension",
        "",
        f"`sphjet run impinging-jets --set sigma={SIGMA} --set jet_speed=V --set dx=Δx [--set symmetry=yz]`, for as",
        "many transits as 16 ms at 4.7 m/s (t_end 16, 5.5 and 2.3 ms), on the full domain at Δx = 0.3 and",
        "0.2 mm and on the yz quarter (unfolded into the full flow for every measure) at 0.2 and 0.15 mm: the",
        "full domain at 0.15 mm would take about 40 minutes a speed on this machine. The two domains at",
        "0.2 mm show what the quarter itself changes: it keeps the sheet in the plane between the jets, so",
        "antisymmetric motion (flapping) cannot develop. Drops are the connected components",
        "(link 1.5 Δx) of the post-impingement liquid not attached to the sheet, pooled over the last 40 % of",
        "the run; resolved drops have at least 14 particles (D ≥ 3 Δx); ligaments are resolved drops of",
        "elongation ≥ 3 (a rod at least 2.6 diameters long); the breakup length is the intact sheet's reach.",
        "",
        "| V (m/s) | Δx (mm) | domain | particles | wall time | resolved drops | D32 (mm) | D32/Δx | Dv50 (mm) | ligaments per frame | breakup length (mm) |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for rec in paper:
        head = f"| {rec['speed']:g} | {rec['dx'] * 1e3:g} | {DOMAIN_WORDS[rec['symmetry']]}"
        if rec.get("spray") is None:
            lines.append(f"{head} | not run | | | | | | | |")
            continue
        row = drop_row("", rec["spray"]).split(" | ", 1)[1]
        wall = f"{rec['wall_seconds']:.0f} s" + (f" (failed at {rec['failed_at'] * 1e3:.2f} ms*)" if rec.get("failed_at") else "")
        lines.append(f"{head} | {rec['n_particles']} | {wall} | {row}")
    failed = [r for r in paper if r.get("failed_at")]
    if failed:
        lines += [""] + [
            f"\\* {r['speed']:g} m/s, {r['dx'] * 1e3:g} mm, {DOMAIN_WORDS[r['symmetry']]}: the run stopped at {r['failed_at'] * 1e3:.3f} ms of "
            f"{r['t_end'] * 1e3:.3f} ms ({r['status'].split(': ', 1)[1]}); it is measured on its frames up to then, the window"
            " the last 40 % of that time." for r in failed
        ]
    lines += [
        "",
        "**Converge or follow Δx?** The exponent p of measure ∝ Δx^p between two resolutions on the same",
        "domain (p ≈ 1: the measure follows the particle spacing, resolution; p ≈ 0: converged), and the",
        "quarter's value over the full domain's at 0.2 mm:",
        "",
        "| V (m/s) | p of D32, full 0.3 → 0.2 mm | quarter 0.2 → 0.15 mm | D32 quarter/full at 0.2 mm | p of the breakup length, full | quarter | breakup length quarter/full | Yoon (2004) D, order of magnitude only |",
        "|---|---|---|---|---|---|---|---|",
    ]
    by = {(r["speed"], r["dx"], r["symmetry"]): paper_measures(r) for r in paper}
    p_all = {"D32": [], "breakup": []}
    for v in PAPER_SPEEDS:
        cells = {}
        for which, (coarse, fine) in {"full": ((0.0003, "none"), (0.0002, "none")), "yz": ((0.0002, "yz"), (0.00015, "yz"))}.items():
            c, f = by.get((v, *coarse), (None, None)), by.get((v, *fine), (None, None))
            ratio = coarse[0] / fine[0]
            cells[which] = [exponent(c[k], f[k], ratio) for k in (0, 1)]
            p_all["D32"] += [cells[which][0]] if cells[which][0] is not None else []
            p_all["breakup"] += [cells[which][1]] if cells[which][1] is not None else []
        full, quarter = by.get((v, 0.0002, "none"), (None, None)), by.get((v, 0.0002, "yz"), (None, None))
        rel = [None if full[k] is None or quarter[k] is None else quarter[k] / full[k] for k in (0, 1)]
        lines.append(
            f"| {v:g} | {fmt(cells['full'][0])} | {fmt(cells['yz'][0])} | {fmt(rel[0])} | {fmt(cells['full'][1])} | "
            f"{fmt(cells['yz'][1])} | {fmt(rel[1])} | {yoon_diameter(v) * 1e3:.2f} mm |"
        )
    rels = [(by.get((v, 0.0002, "yz"), (None, None)), by.get((v, 0.0002, "none"), (None, None))) for v in PAPER_SPEEDS]
    d_rel = [q[0] / f[0] for q, f in rels if q[0] and f[0]]
    b_rel = [q[1] / f[1] for q, f in rels if q[1] and f[1]]
    if d_rel and b_rel:
        lines += [
            "",
            f"What the quarter changes at 0.2 mm: D32 is {min(d_rel):.2f} to {max(d_rel):.2f} of the full domain's, the breakup",
            f"length {min(b_rel):.2f} to {max(b_rel):.2f}. So the quarter's finest rung carries D32 within {100 * max(abs(1 - r) for r in d_rel):.0f} % of the full domain's, but",
            "its breakup length is its own (the sheet held in the plane between the jets tears sooner); the",
            "breakup length's exponents are therefore taken on each domain separately.",
        ]
    if p_all["D32"] and p_all["breakup"]:
        lines += [
            "",
            f"D32 falls with Δx as Δx^p, p = {min(p_all['D32']):.2f} to {max(p_all['D32']):.2f} over the rungs: more slowly than Δx, so the",
            "drops are not simply a few particles each, but not converged either. The breakup length grows as",
            f"Δx falls (p = {min(p_all['breakup']):.2f} to {max(p_all['breakup']):.2f}): the finer sheet holds together longer before it thins",
            "below Δx, so at these resolutions the breakup length is resolution, not physics.",
        ]
    lines += [
        "",
        "Yoon's correlation is for water jets in air (it holds the gas density, which a single-phase",
        "model does not have), written as the project's capillary references give it (its arithmetic",
        "checked here, its form not against the paper); it is put beside the runs as an order of",
        "magnitude, not a bound. Drops of 5 to 10 Δx cannot test it: the table says whether they follow Δx.",
        "",
    ]
    return lines + picture_lines(paper, lambda r: f"V = {r['speed']:g} m/s, dx = {r['dx'] * 1e3:g} mm, {DOMAIN_WORDS[r['symmetry']]}")


def chain_section(chain):
    """The fluid chain's first link against resolution."""
    lines = [
        "## A fluid chain: Sanjay & Das (2017)'s base case",
        "",
        "`sphjet run fluid-chain --set dx=Δx`: two glycerol–water jets (ρ = 1192.9 kg/m³, μ = 0.039 Pa s,",
        "σ = 0.0488 N/m), d = 5 mm, 60°, U = 0.554 m/s (Froude number 2.5 on the diameter; We = 37.5 and",
        "Re = 85 on the diameter), gravity along the jets' bisector, the yz quarter, 250 ms, outflow at 30 d. The first link",
        "is measured as the closed sheets above (`analyse_closed_sheet`, last 40 % of the run): its length",
        "is where its rims meet, from the impingement point along the bisector, its width the sheet's",
        "widest extent in its plane before that.",
        "",
        f"| Δx (mm) | R_j/Δx | particles | wall time | first link length / d (mean ± sd) | frames closed | width / d (mean ± sd) | particles beyond ±{CHAIN_VIEW_HALF_WIDTH:g} mm (last frame, unfolded) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for rec in chain:
        c = rec.get("closed_sheet")
        if c is None:
            lines.append(f"| {rec['dx'] * 1e3:.3g} | {0.0025 / rec['dx']:.3g} | not run | | | | | |")
            continue
        length, width = c["closure_over_Rj"], c.get("link_width_over_Rj") or {}
        half = lambda v: None if v is None else v / 2  # over R_j → over d
        lines.append(
            f"| {rec['dx'] * 1e3:.3g} | {c['jet_radius_over_dx']:.3g} | {rec['n_particles']} | {rec['wall_seconds']:.0f} s | "
            f"{fmt(half(length['mean']))} ± {fmt(half(length['std']))} | {length['frames_closed']}/{c['frames']} | "
            f"{fmt(half(width.get('mean')))} ± {fmt(half(width.get('std')))} | {rec.get('beyond', '–')} |"
        )
    done = [r for r in chain if r.get("closed_sheet")]
    if done:
        c = done[-1]["closed_sheet"]
        closed, frames = c["closure_over_Rj"]["frames_closed"], c["frames"]
        lines += [""]
        if closed < 0.5 * frames:
            lines.append(
                f"At the finest rung the sheet closes in {closed} of {frames} frames: at these resolutions the first link is not a "
                "steady closed link. The film between the rims thins below Δx and tears into holes before the rims meet "
                "(pictures): the rims run on side by side and break into drops, as the jets' sheets without enough "
                "resolution tear. A length in the table is that of the frames that closed."
            )
        ejecting = [r for r in done if r.get("beyond")]
        if ejecting:
            lines.append("")
            lines.append(
                "At " + ", ".join(f"R_j/Δx = {0.0025 / r['dx']:.3g}" for r in ejecting) + " single particles and small clusters "
                "are also thrown far across the chain (the last column). Whether they are spray or a numerical ejection "
                "(issue 16 records ejections in the 3-D surface-tension cases) is not separated here."
            )
    lines += [
        "",
        "Against what: Sanjay & Das computed this case with Gerris (VOF, with air, a laminar jet profile,",
        "jets 5 d long); their link dimensions are in their paper (Phys. Fluids 29:112101) and in data files",
        "of their repository (VatsalSy/FluidChains) that its stored snapshot does not hold, so no published",
        "value is put beside these. The scene's jets are plug flows 2 d long, and there is no air.",
        "",
    ]
    return lines + picture_lines(chain, lambda r: f"fluid chain, dx = {r['dx'] * 1e3:.3g} mm")


def resolution_sentence(rows):
    """How far the sheet's end moves between the rungs of each Weber number, against its spread."""
    parts = []
    for we in sorted({r["We"] for r in rows}):
        pair = sorted((r for r in rows if r["We"] == we and r["closure"] is not None), key=lambda r: r["R_over_dx"])
        if len(pair) < 2:
            continue
        c, f = pair[0], pair[-1]
        moved = abs(f["closure"] - c["closure"])
        spread = max(c["closure_std"], f["closure_std"])
        verdict = "less than" if moved < spread else "more than"
        parts.append(
            f"At We = {we:g} it moves by {moved:.2f} R_j from R_j/Δx = {c['R_over_dx']:.3g} to {f['R_over_dx']:.3g}, {verdict} its "
            f"frame-to-frame spread ({spread:.2f} R_j)."
        )
    return " ".join(parts) or "Only one resolution per Weber number has run."


def render(res):
    """docs/reports/spray.md from docs/reports/spray/results.json."""
    records, control, jets, paper, chain = (res[k] for k in ("closed_rim", "control", "jets", "paper_speeds", "chain"))
    m = res.get("machine")
    where = f"{m['cpus']} CPUs, {m['processor'] or m['platform']}" if m else RECORDED_ON
    lines = [
        "# Spray: closed-rim sheets and the jets' drops",
        "",
        *report_header(COMMAND, measured=measured(OUT_JSON, where)),
        "Made by `python3 -m studies.spray_report` (issue 17); every figure here is a measurement of",
        "the runs it lists. The analysis is `sphjet.analysis.spray` (drops, the sheet's edge,",
        "ligaments, the closed sheet's outline) and runs after every jets run (`summary.json` sections",
        "`spray` and, for a scene with a Weber number, `closed_sheet`; `drops.npy`; `spray.png`).",
        "",
        "## Closed-rim sheets against Taylor (1960)",
        "",
        "`sphjet run closed-rim-jets --set weber=We`: two equal water jets (d = 2 mm, 60°, ρ = 998.2 kg/m³,",
        "μ = 1.017 mPa s, σ = 0.0728 N/m, no gravity) at the jet speed the Weber number on the jet radius sets,",
        "V = sqrt(We σ/(ρ R_j)): 0.54 m/s at We = 4, 0.76 m/s at We = 8. The scene simulates the yz quarter",
        "(a closed sheet has no flapping to lose). Taylor's rim stands where the sheet's Taylor–Culick speed",
        "equals its speed; with Hasson & Peck's thickness, r/R_j = We sin³α / (2 (1 − cos φ cos α)²), α = 30°:",
        "3.48 We R_j downstream (φ = 0), We R_j at φ = 30°, 0.0625 We R_j at φ = 90°.",
        "",
        "**Measures** (`analyse_closed_sheet`, over the last 40 % of each run):",
        "- the sheet's end (`link_closure`): along the jets' bisector (x), the post-impingement liquid",
        "  connected to the impingement point is cut into slabs 2 Δx thick; the sheet starts at the first",
        "  slab wider in the sheet plane (half-width w along z) than across it (half-thickness t along y) by",
        "  20 %, and ends at the first slab after that where w ≤ t, where the cross-section turns into a",
        "  stream or the next link of a chain, which lies across the sheet's plane;",
        "- the edge r(φ) of the part upstream of that end (`sheet_edge`: the outermost particle in each",
        "  10° bin), against Taylor's law averaged over the bin.",
        "",
        "| We | R_j/Δx | sheet end / R_j (mean ± sd) | frames closed | Taylor r(0)/R_j | ratio | max edge deviation, \\|φ\\| ≤ 90° | max deviation where Taylor's r ≥ 2 R_j | particles | wall time | max \\|ρ/ρ0 − 1\\| (last state, any particle) |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for rec in records:
        if rec.get("closed_sheet") is None:
            lines.append(f"| {rec['we']:g} | {0.001 / rec['dx']:.3g} | not run | | | | | | | | |")
            continue
        r = closed_row(rec)
        lines.append(
            f"| {r['We']:g} | {r['R_over_dx']:.3g} | {fmt(r['closure'])} ± {fmt(r['closure_std'])} | {r['closed']} | "
            f"{r['taylor']:.1f} | {fmt(r['ratio'])} | {fmt(r['max_dev_90'])} | {fmt(r['max_dev_thin'])} (\\|φ\\| ≤ {fmt(r['thin_phi'], '.0f')}°) | "
            f"{rec['n_particles']} | {rec['wall_seconds']:.0f} s | {rec['max_density_deviation']:.3f} |"
        )
    lines += ["", "Pictures (last frame; face-on above with Taylor's rim, edge-on below):", ""]
    for rec in records:
        if rec.get("picture"):
            lines.append(f"![We = {rec['we']:g}, R_j/Δx = {0.001 / rec['dx']:.3g}]({rec['picture']})")
    if control:
        lines += [
            "",
            f"**Control without surface tension** (We = 4's speed, {CONTROL['dx'] * 1e3:g} mm, {CONTROL['t_end'] * 1e3:g} ms,"
            f" {control['wall_seconds']:.0f} s): the jets spread into a flat sheet out to the outflow sphere, thinner than Δx,",
            "which tears into a lace, as the σ = 0 jets do (docs/reports/jets.md). So the closed shapes above are the",
            "surface tension's doing, not the resolution's.",
            "",
            f"![control, sigma = 0]({control['picture']})",
        ]
    lines += [
        "",
        "**What this shows.**",
        "",
    ]
    rows = [closed_row(r) for r in records if r.get("closed_sheet")]
    ratios = [r["ratio"] for r in rows if r["ratio"] is not None]
    if ratios:
        lines += [
            "With σ the jets do not spread into Taylor's leaf. They merge into one stream whose cross-section",
            "swings between the sheet plane and the jets' plane (a fluid chain's links, as Bush & Hasha 2004",
            f"describe at low flow rates), and the first link ends at {min(ratios):.2f} to {max(ratios):.2f} of Taylor's r(0)",
            f"in these runs. {resolution_sentence(rows)} The control without σ spreads into a wide sheet",
            "instead. The issue's targets (the edge at φ = 0",
            "within 15 % of Taylor's law, the edge within 20 % over |φ| ≤ 90°) are **not met**. Why, as far as",
            "it was measured:",
            "- Taylor's law is a thin-sheet law (r ≫ h). At these Weber numbers the sheet is not thin: by Hasson",
            "  & Peck it is h = 7 R_j²/r thick on the axis (a jet radius thick at 7 R_j), and where Taylor's rim",
            "  comes within 2 R_j of the impingement point (|φ| beyond the angle in the table) it lies inside the",
            "  jets' own width. There the measured edge is the impingement region's, about 2 R_j, with or",
            "  without σ. Taylor's balance also leaves out the rim's own inertia and curvature, which Bush &",
            "  Hasha (2004) found to change the closed sheet's shape.",
            "- A thin sheet needs a larger We, and the sheet at the rim is 2 R_j/We thick: at R_j/Δx = 5, 2.5 Δx",
            "  at We = 4 and 1.25 Δx at We = 8. Four particles across it at We = 16 need R_j/Δx = 32, about 60",
            "  times the particles of R_j/Δx = 8: not run on this machine.",
            "- Not separated here: how much of the short first link is the physics of low-Weber water jets and",
            "  how much is the model's (the surface-tension model is validated on sheets 8 Δx and more thick",
            "  (docs/reports/validation.md); a 2-D sheet 4 Δx thick retracts at 0.91 of Taylor–Culick's speed, one 2.5",
            "  Δx thick at half of it (`capillary.sheet_retraction(4)` and `(2.5)`, at commit f01ed3f, 2026-12-18)). A published",
            "  measurement of a water chain at these conditions would settle it; none is in the references.",
            "",
        ]
    lines += chain_section(chain)
    lines += paper_section(paper)
    lines += ["## The jets' spray with and without surface tension", ""]
    if jets:
        lines += [
            "The runs of `python3 -m studies.sigma_study` (4.7 m/s, 16 ms; docs/reports/jets.md, \"Surface tension\"),",
            "post-processed with this analysis.",
            "",
            "| run | resolved drops | D32 (mm) | D32/Δx | Dv50 (mm) | ligaments per frame | breakup length (mm) |",
            "|---|---|---|---|---|---|---|",
        ]
        lines += [drop_row(name, s) for name, s in jets]
        lines.append("")
        for name, s in jets:
            if s.get("picture_doc"):
                lines.append(f"![{name}]({s['picture_doc']})")
    else:
        lines.append("The sigma-study runs are not in out/jets-report: run `python3 -m studies.sigma_study` first.")
    lines.append("")
    return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs-dir", default=str(ROOT / "out" / "spray-report"))
    ap.add_argument("--jets-dir", default=str(JETS_RUNS_DIR))
    mode = ap.add_mutually_exclusive_group()
    mode.add_argument("--reuse-only", action="store_true", help="run nothing: the finished runs, else the stored records")
    mode.add_argument("--records-only", action="store_true", help="rewrite the page from docs/reports/spray/results.json alone")
    a = ap.parse_args(argv)
    if a.records_only:
        write_page(PAGE, render(json.loads(OUT_JSON.read_text())))
        print("wrote", PAGE)
        return
    runs_dir = Path(a.runs_dir)
    runs_dir.mkdir(parents=True, exist_ok=True)
    PICS.mkdir(parents=True, exist_ok=True)
    before = json.loads(OUT_JSON.read_text()) if OUT_JSON.exists() else {}
    kept = {r["name"]: r for k in ("closed_rim", "paper_speeds", "chain") for r in before.get(k, [])}

    def recorded(name, rec, summary):
        """Under --reuse-only, a run whose folder is gone is its stored record."""
        return kept.get(name, rec) if a.reuse_only and summary is None else rec

    # The runs, cheapest first, so that an interrupted study leaves the most of them done.
    if not a.reuse_only:
        for we, dx, t_end, outflow in sorted(MATRIX, key=lambda m: -m[1]):
            if dx == max(m[1] for m in MATRIX):
                run(runs_dir / name_of(we, dx), "closed-rim-jets", closed_overrides(we, dx, t_end, outflow), False)
        for dx, sym in PAPER_RUNGS:
            for v in PAPER_SPEEDS:
                run(runs_dir / paper_name(v, dx, sym), "impinging-jets", paper_overrides(v, dx, sym), False)
    records = []
    for we, dx, t_end, outflow in MATRIX:
        name = name_of(we, dx)
        s = run(runs_dir / name, "closed-rim-jets", closed_overrides(we, dx, t_end, outflow), a.reuse_only)
        rec = {"name": name, "we": we, "dx": dx, "t_end": t_end}
        if s and s.get("status") == "completed":
            rec.update(
                closed_sheet=s.get("closed_sheet"),
                n_particles=s["n_particles"],
                wall_seconds=s["wall_seconds"],
                max_density_deviation=s["diagnostics"]["max_density_deviation"],
            )
            views(runs_dir / name, PICS / f"{name}.png", f"closed-rim-jets, We = {we:g}, R_j/Δx = {0.001 / dx:.3g}, t = {s['time'] * 1e3:.0f} ms", we)
            rec["picture"] = f"spray/{name}.png"
        records.append(recorded(name, rec, s))
    control = None
    scene = runs_dir / "control-sigma0.toml"
    text = (ROOT / "cases" / "closed-rim-jets.toml").read_text()
    text = text.replace("weber = 4.0", f"jet_speed = {jet_speed(CONTROL['weber'])!r}").replace("surface_tension = 0.0728", "")
    scene.write_text(text.replace('name = "closed-rim-jets"', 'name = "closed-rim-jets-sigma0"'))
    s = run(runs_dir / "control_sigma0", str(scene), {"dx": CONTROL["dx"], "t_end": CONTROL["t_end"]}, a.reuse_only)
    if s and s.get("status") == "completed":
        views(runs_dir / "control_sigma0", PICS / "control_sigma0.png", f"the same jets without surface tension, t = {s['time'] * 1e3:.0f} ms", 4.0)
        control = {"wall_seconds": s["wall_seconds"], "picture": "spray/control_sigma0.png"}
    elif s is None and a.reuse_only:
        control = before.get("control")
    paper = []
    for v in PAPER_SPEEDS:
        for dx, sym in PAPER_RUNGS:
            name = paper_name(v, dx, sym)
            ov = paper_overrides(v, dx, sym)
            s = run(runs_dir / name, "impinging-jets", ov, a.reuse_only)
            rec = {"name": name, "speed": v, "dx": dx, "symmetry": sym, "t_end": ov["t_end"]}
            if s and measurable(s):
                rec.update(spray=s.get("spray"), n_particles=s["n_particles"], wall_seconds=s["wall_seconds"])
                if s["status"] != "completed":
                    rec.update(failed_at=s["time"], status=s["status"])
                if (runs_dir / name / "spray.png").exists():
                    shutil.copy(runs_dir / name / "spray.png", PICS / f"{name}.png")
                    rec["picture"] = f"spray/{name}.png"
            paper.append(recorded(name, rec, s))
    chain = []
    for dx in CHAIN_DX:
        name = f"chain_dx{dx * 1e3:.3g}mm"
        s = run(runs_dir / name, "fluid-chain", {"dx": dx}, a.reuse_only)
        rec = {"name": name, "dx": dx}
        if s and s.get("status") == "completed":
            rec.update(closed_sheet=s.get("closed_sheet"), n_particles=s["n_particles"], wall_seconds=s["wall_seconds"])
            rec["beyond"] = views(runs_dir / name, PICS / f"{name}.png", f"fluid-chain, R_j/Δx = {0.0025 / dx:.3g}, t = {s['time'] * 1e3:.0f} ms",
                                  half_width=CHAIN_VIEW_HALF_WIDTH)
            rec["picture"] = f"spray/{name}.png"
        chain.append(recorded(name, rec, s))
    jets = []
    for name in JETS_RUNS:
        out = Path(a.jets_dir) / name
        if not (out / "summary.json").exists():
            jets += [e for e in before.get("jets", []) if a.reuse_only and e[0] == name]
            continue
        summary = json.loads((out / "summary.json").read_text())
        if "ligaments" not in summary.get("spray", {}) and not a.reuse_only:
            from sphjet.post import post_process

            print("post-processing", out, flush=True)
            post_process(out)
            summary = json.loads((out / "summary.json").read_text())
        sp = summary.get("spray", {})
        if (out / "spray.png").exists():
            shutil.copy(out / "spray.png", PICS / f"{name}.png")
            sp["picture_doc"] = f"spray/{name}.png"
        jets.append((name, sp))
    res = {"closed_rim": records, "control": control, "chain": chain, "jets": jets, "paper_speeds": paper, "machine": machine()}
    OUT_JSON.write_text(json.dumps(res, indent=1, default=float))
    write_page(PAGE, render(json.loads(OUT_JSON.read_text())))
    print("wrote", PAGE)


if __name__ == "__main__":
    main()
