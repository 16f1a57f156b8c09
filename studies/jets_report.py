"""Regenerate docs/reports/jets.md: the impinging-jet scene against the seed paper and sheet theory.

    python3 studies/jets_report.py [--quick] [--runs-dir DIR]

Runs the built-in `impinging-jets` scene (through the installed `sphjet` command) at the
paper's three speeds and resolution, a resolution ladder, K = 10 against K = 100, the
artificial-stress presets and the paper's h = dx; then writes docs/reports/jets.md with tables and
pictures (docs/reports/jets/*.png) and docs/reports/jets/results.json. --quick runs everything coarser and
shorter (for checking the script, not for the report).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import shutil
import subprocess
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent

# The installed package (pip install), never the source tree: python/ holds no compiled engine.
from sphjet.analysis import jets

D = 0.002
PAPER_DX = 0.00015
# --reuse-only: write the report from the runs already finished, running nothing new.
REUSE_ONLY = False


# The scene's defaults before issue 20 (the full domain at 0.3 mm with the 30 d outflow), which the
# studies' records were made with. They are pinned where a study does not set them, and a record of
# the command without the pins is the same run.
PRE_ISSUE_20 = {"dx": 0.0003, "symmetry": "none", "outflow_radius": 0.06}


def pinned(args, overrides):
    """``args`` with PRE_ISSUE_20's keys that ``overrides`` does not set, and the command as it
    was recorded before the pins (``args`` itself), for the reuse test."""
    extra = [a for k, v in PRE_ISSUE_20.items() if k not in overrides for a in ("--set", f"{k}={v}")]
    return args + extra, " ".join(args)


def run(name, runs_dir, overrides, t_end, window):
    out = runs_dir / name
    # The Rust runner of this checkout when built (cargo build --release), else the console script;
    # the diagnostics and pictures are made here either way.
    exe = ROOT / "target" / "release" / "sphjet"
    args = ["sphjet", "run", "impinging-jets", "--out", str(out), "--t-end", repr(t_end)]
    for k, v in overrides.items():
        args += ["--set", f"{k}={v}"]
    args, legacy = pinned(args, overrides)
    cmd_file = out / "command.txt"
    # A finished run of the same command is reused (delete the folder to force a rerun).
    done = cmd_file.exists() and cmd_file.read_text() in (" ".join(args), legacy) and (out / "summary.json").exists()
    # A run that failed is rerun (the engine may have changed), except under --reuse-only,
    # which reports it as it ended.
    if done and not REUSE_ONLY and json.loads((out / "summary.json").read_text()).get("status") != "completed":
        done = False
    if not done and REUSE_ONLY:
        print("not run (--reuse-only):", name, flush=True)
        return {"name": name, "command": " ".join(args), "overrides": overrides, "t_end": t_end, "status": "not run",
                "time": None, "n_steps": None, "n_particles_final": None, "wall_seconds": None,
                "particle_steps_per_second": None, "threads": None, "max_density_deviation": None,
                "mass_balance": None, "mass_held": None}
    if not done:
        if out.exists():
            shutil.rmtree(out)
        print("$", " ".join(args), flush=True)
        proc = subprocess.run([str(exe) if exe.exists() else "sphjet", *args[1:]], capture_output=True, text=True)
        print(proc.stderr.strip(), flush=True)
        if out.exists():
            cmd_file.write_text(" ".join(args))
    else:
        print("reusing", out, flush=True)
        proc = subprocess.CompletedProcess(args, 0)
    summary = json.loads((out / "summary.json").read_text()) if (out / "summary.json").exists() else {}
    if summary.get("status") == "completed" and (not (out / "views.png").exists() or "jets" not in summary):
        from sphjet.post import post_process

        post_process(out)
        summary = json.loads((out / "summary.json").read_text())
    rec = {
        "name": name,
        "command": " ".join(args),
        "overrides": overrides,
        "t_end": t_end,
        "status": summary.get("status", f"no summary (exit {proc.returncode})"),
        "time": summary.get("time"),
        "n_steps": summary.get("n_steps"),
        "n_particles_final": summary.get("n_particles"),
        "wall_seconds": summary.get("wall_seconds"),
        "particle_steps_per_second": summary.get("particle_steps_per_second"),
        "threads": summary.get("threads"),
        "max_density_deviation": summary.get("diagnostics", {}).get("max_density_deviation"),
        "mass_balance": summary.get("diagnostics", {}).get("mass_balance"),
        "mass_held": summary.get("diagnostics", {}).get("mass_held"),
    }
    if summary.get("status") == "completed":
        a = jets.analyse(out, window=window)
        rec["jets"] = a
        pic = ROOT / "docs" / "reports" / "jets" / f"{name}.png"
        pic.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(out / "views.png", pic)
        rec["picture"] = f"jets/{name}.png"
    return rec


def at_radius(rec, rd):
    for e in rec.get("jets", {}).get("radii", []):
        if abs(e["radius_over_d"] - rd) < 1e-6:
            return e
    return None


def hp_error(rec, rd=5):
    """Mean |relative deviation| from Hasson & Peck over |φ| ≤ 30° at r = rd·d."""
    e = at_radius(rec, rd)
    if e is None:
        return float("nan")
    phi = np.radians(e["phi_deg"])
    sel = np.abs(phi) <= math.radians(30)
    return float(np.mean(np.abs(np.array(e["h_r_over_Rj2"])[sel] / np.array(e["hasson_peck"])[sel] - 1)))


def fmt(x, spec=".3g"):
    return "n/a" if x is None or (isinstance(x, float) and not math.isfinite(x)) else format(x, spec)


def distribution_plot(recs, path, rd=5):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.5), constrained_layout=True)
    phi = np.linspace(-math.pi, math.pi, 721)
    ax.plot(np.degrees(phi), jets.hasson_peck(phi, math.radians(30)), "k-", label="Hasson & Peck (1964)")
    ax.plot(np.degrees(phi), jets.ibrahim_przekwas(phi, math.radians(30)), "k--", label="Ibrahim & Przekwas (1991)")
    for r in recs:
        e = at_radius(r, rd)
        if e:
            ax.plot(e["phi_deg"], e["h_r_over_Rj2"], "o-", ms=3, label=r["label"])
    ax.set_yscale("log")
    ax.set_xlabel("azimuth φ (deg)")
    ax.set_ylabel("h r / R_j²  =  2π (dṁ/dφ) / ṁ_out")
    ax.set_title(f"sheet mass-flux distribution at r = {rd} d")
    ax.legend(fontsize=8)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--runs-dir", default=str(ROOT / "out" / "jets-report"))
    ap.add_argument("--reuse-only", action="store_true", help="report the finished runs, run nothing")
    args = ap.parse_args()
    global REUSE_ONLY
    REUSE_ONLY = args.reuse_only
    runs_dir = Path(args.runs_dir)
    runs_dir.mkdir(parents=True, exist_ok=True)
    q = args.quick
    dx_paper = 0.0004 if q else PAPER_DX
    scale = 0.3 if q else 1.0
    results = {}

    def speed_run(v, t_end, dx=dx_paper, extra=None, name=None):
        # The flux window: the last 40 % of the run, after the sheet has passed 8 d.
        window = (0.6 * t_end * scale, t_end * scale)
        ov = {"dx": dx, "jet_speed": v, **(extra or {})}
        return run(name or f"v{v}_dx{dx * 1e3:g}mm", runs_dir, ov, t_end * scale, window)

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
    results["machine"] = {"cpus": os.cpu_count(), "platform": platform.platform(), "processor": platform.processor()}
    results["quick"] = q
    (ROOT / "docs" / "reports" / "jets").mkdir(parents=True, exist_ok=True)
    (ROOT / "docs" / "reports" / "jets" / "results.json").write_text(json.dumps(results, indent=1))
    write_report(results)


def write_report(res):
    L = []
    w = L.append
    w("# Impinging jets: the seed paper reproduced\n")
    w("Generated by `python3 studies/jets_report.py` (all numbers and pictures below come from that one")
    w(f"command; raw results in `docs/reports/jets/results.json`). Machine: {res['machine']['cpus']} CPUs, {res['machine']['platform']};")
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
    for r in res["speeds"]:
        r["label"] = f"V = {r['overrides']['jet_speed']} m/s"
    distribution_plot(res["speeds"], ROOT / "docs" / "reports" / "jets" / "distribution_speeds.png")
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
    for r in res["ladder"]:
        r["label"] = f"Δx = {r['overrides']['dx'] * 1e3:g} mm"
    distribution_plot(res["ladder"], ROOT / "docs" / "reports" / "jets" / "distribution_ladder.png")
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
    # The symmetry-plane study (studies/symmetry_study.py) has its own runs and results file.
    sym = ROOT / "docs" / "reports" / "jets" / "symmetry.json"
    if sym.exists():
        import symmetry_study

        L += symmetry_study.render(json.loads(sym.read_text()))
    # The finer-default candidates (studies/default_candidates.py), likewise.
    cand = ROOT / "docs" / "reports" / "jets" / "default_candidates.json"
    if cand.exists():
        import default_candidates

        L += default_candidates.render(json.loads(cand.read_text()))
    # The finer default's run-to-run scatter (studies/default_ensemble.py), likewise.
    ens = ROOT / "docs" / "reports" / "jets" / "default_ensemble.json"
    if ens.exists():
        import default_ensemble

        L += default_ensemble.render(json.loads(ens.read_text()))
    # The surface-tension comparison (studies/sigma_study.py), likewise.
    sig = ROOT / "docs" / "reports" / "jets" / "sigma.json"
    if sig.exists():
        import sigma_study

        L += sigma_study.render(json.loads(sig.read_text()))
    (ROOT / "docs" / "reports" / "jets.md").write_text("\n".join(L) + "\n")
    print("wrote docs/reports/jets.md")


if __name__ == "__main__":
    main()
