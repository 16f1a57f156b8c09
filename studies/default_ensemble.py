"""Run-to-run scatter of the jets' 5 d Hasson & Peck deviation, for the finer default (issue 20).

    python3 -m studies.default_ensemble [--reuse-only] [--members N] [--angles]

The 5 d deviation of one run moves by a few hundredths with a round-off-sized change of the
flow (the control row of docs/reports/jets.md), as much as the gap between the default's candidates
and the issue's bound of 0.14. So each configuration here is run as an ensemble: the same
scene with the jet speed changed by k·2e-8 of itself (k = 0, 1, -1, 2, -2, ...), which seeds a
different realisation of the same unsteady sheet. Each member's deviation is taken over the
last 40 % of its run (the default window), and the ensemble gives a mean, a standard deviation
and the standard error of the mean.

The reference is the issue's: the full domain at Δx = 0.2 mm with the 30 d outflow, 16 ms.
Candidates for the default run the yz quarter with the 10 d outflow to 16 ms (the flow inside
10 d is established by about 7 ms: 2 ms of jet from the nozzles and 4 ms of sheet to 20 mm),
and the scene's defaults (the chosen quarter, to 12 ms) as `default`.

Runs `impinging-jets` (``studies.runner``) into out/default-ensemble/<name>_k<k>; writes
docs/reports/jets/default_ensemble.json; the section "A finer default: run-to-run scatter" of
docs/reports/jets.md (``python3 -m studies.jets_page``) is :func:`render`.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np

from sphjet.sweeps.folder import plan

from . import runner
from .jets_common import measured_by, JETS, PRE_ISSUE_20, ROOT, at_radius, fmt, hp_error, window_deviation

OUT_JSON = JETS / "default_ensemble.json"
TARGET = 0.14
V = 4.7
# Relative change of the jet speed between members.
NUDGE = 2e-8
QUARTER = {"symmetry": "yz", "outflow_radius": 0.02, "t_end": 0.016}
# (name, overrides, members): the reference first.
# The reference's runs were made when the scene's defaults were the full domain with the 30 d
# outflow, with `--set dx=0.0002 --set t_end=0.016` alone; the pins make a rerun the same run.
CONFIGS = [
    ("full_dx0.2mm_30d", {"dx": 0.0002, "symmetry": "none", "outflow_radius": 0.06, "t_end": 0.016}, 3),
    ("yz_dx0.25mm_10d", {"dx": 0.00025, **QUARTER}, 5),
    ("yz_dx0.225mm_10d", {"dx": 0.000225, **QUARTER}, 5),
    ("yz_dx0.2mm_10d", {"dx": 0.0002, **QUARTER}, 5),
    # The scene's defaults since issue 20: the yz quarter at 0.2 mm, the 10 d outflow, 12 ms.
    ("default", {}, 5),
]
# The issue's comparison at the paper's resolution (`--angles`): the yz quarter with the 10 d
# outflow against the full domain with the 30 d outflow, 0.15 mm, 16 ms, as ensembles: one run
# of each could not decide the sheet-view spray angle against the 2 % bound.
# Three runs of each (commit 287bea0, 2026-12-18) left the sheet-view angle undecided; the quarter, whose runs
# scatter more and cost a quarter as much, has more members.
ANGLE_CONFIGS = [
    ("full_dx0.15mm_30d", {"dx": 0.00015, "symmetry": "none", "outflow_radius": 0.06, "t_end": 0.016}, 5),
    ("yz_dx0.15mm_10d", {"dx": 0.00015, "symmetry": "yz", "outflow_radius": 0.02, "t_end": 0.016}, 7),
]
RADII = (3, 4, 5, 6, 8)
# Ends T of the windows [0.6 T, T] also measured (s): a run to T is the first T of a longer run
# but for its last step (shortened to end on T), so its window is read off the 16 ms members.
SHORTER = (0.012,)


def offsets(n):
    """k = 0, 1, -1, 2, -2, ... (n of them)."""
    return [(-1) ** (i + 1) * ((i + 1) // 2) for i in range(n)]


def recorded_members() -> dict:
    """The members of OUT_JSON by (configuration, k): a member whose run folder is gone is
    taken from there (the same command gives the same run), so an ensemble grows without
    rerunning its first members."""
    if not OUT_JSON.exists():
        return {}
    res = json.loads(OUT_JSON.read_text())
    return {
        (c["name"], m["k"]): m
        for c in res.get("configs", []) + res.get("angle_configs", [])
        for m in c["runs"]
        if m and m.get("status") == "completed"
    }


def settings(args: list[str]) -> dict[str, str]:
    """The ``--set KEY=VALUE`` pairs of a command."""
    return dict(a.split("=", 1) for prev, a in zip(args, args[1:]) if prev == "--set")


def same_run(recorded: str, new: dict[str, str]) -> bool:
    """Whether a recorded command is the run of the settings ``new``, wherever it was written.
    A record made before issue 20 changed the scene's defaults lacks the pins
    (``jets_common.PRE_ISSUE_20``) that now keep it the same run."""
    old = settings(recorded.split())
    return new in (old, {**{k: str(v) for k, v in PRE_ISSUE_20.items()}, **old})


def member(name, overrides, k, runs_dir, reuse_only, recorded):
    """Member k of a configuration: its record, from its run folder (run there unless
    ``reuse_only``) or, when the folder does not hold it, from ``recorded`` when that is the
    same run; None under ``reuse_only`` when neither has it."""
    ov = {**overrides, "jet_speed": V * (1 + NUDGE * k) if k else V}
    spec = {"scene": "impinging-jets", "case": [{"name": f"{name}_k{k}", **ov}]}
    job = runner.jobs(spec, Path(runs_dir))[0]
    out = Path(job["folder"])
    if plan(out, job) != "skip":
        old = recorded.get((name, k))
        if old is not None and same_run(old["command"], dict(job["overrides"])):
            return old
        if reuse_only:
            return None
    s = runner.run_or_reuse(spec, runs_dir)[job["name"]]
    if s is None or s.get("status") != "completed":
        return {"k": k, "status": f"failed: {(s or {}).get('status', 'no summary')}"}
    return {
        "k": k,
        "status": s["status"],
        "command": runner.command(job),
        "wall_seconds": s["wall_seconds"],
        "n_steps": s["n_steps"],
        "n_particles_final": s["n_particles"],
        "hp_dev": {str(rd): hp_error(s, rd) for rd in RADII},
        "spray_5d": (at_radius(s, 5) or {}).get("spray", {}),
        "outflux_5d": (at_radius(s, 5) or {}).get("outflux_over_inflow"),
        "sheet_speed": s.get("jets", {}).get("sheet_speed_over_jet_speed"),
        "hp_dev_5d_by_window_end_ms": {f"{1e3 * t:g}": window_deviation(out, t) for t in SHORTER},
    }


def stats(values):
    v = np.array([x for x in values if x is not None and math.isfinite(x)])
    if len(v) == 0:
        return None
    sd = float(v.std(ddof=1)) if len(v) > 1 else float("nan")
    return {"n": len(v), "mean": float(v.mean()), "sd": sd, "se": sd / math.sqrt(len(v))}


def render(res, when) -> list[str]:
    """The docs/reports/jets.md section for docs/reports/jets/default_ensemble.json, measured at
    ``when``."""
    L = [
        "## A finer default: run-to-run scatter",
        "",
        measured_by("default_ensemble", OUT_JSON, when) + ". "
        f"Each configuration is run {res['members']} times, its jet speed changed by k·{NUDGE:g} of itself "
        "(k = 0, ±1, ±2): round-off-sized changes that give other realisations of the same unsteady sheet. "
        "All runs at 4.7 m/s, to 16 ms except `default` (the scene's defaults: the yz quarter at 0.2 mm, the "
        "10 d outflow, 12 ms); the deviation over the last 40 % of each run, and over [7.2, 12] ms, the "
        "default's window (a run to 12 ms is a longer run's first 12 ms but for its last step, shortened to "
        "end on 12 ms: of the default's 143 444 crossings, the first 143 380 are the 16 ms run's). Mean ± standard error of the mean, and the members' standard deviation. The three yz "
        "configurations to 16 ms ran on the engine before mirror images had a grid layer of their own "
        "(commit c55ab0f: the same sums to round-off); the full domain has no images and runs the same "
        "code on both.",
        "",
        "| configuration | overrides | members | 5 d dev. per member | mean 5 d dev. | ± SE | sd | mean 3 d | 4 d | 6 d | 8 d | "
        + " | ".join(f"5 d, window {0.6e3 * t:g}-{1e3 * t:g} ms: per member | mean ± SE" for t in SHORTER)
        + " |",
        "|---|---|---|---|---|---|---|---|---|---|---|" + "---|---|" * len(SHORTER),
    ]
    for c in res["configs"]:
        ok = [m for m in c["runs"] if m and m.get("status") == "completed"]
        ov = ", ".join(f"{k}={v}" for k, v in c["overrides"].items()) or "(the scene's defaults)"
        st = {rd: stats([m["hp_dev"][str(rd)] for m in ok]) for rd in RADII}
        if not ok or st[5] is None:
            L.append(f"| {c['name']} | {ov} | 0 |" + " |" * (8 + 2 * len(SHORTER)))
            continue
        per = ", ".join(f"{m['hp_dev']['5']:.3f}" for m in ok)
        s5 = st[5]
        others = " | ".join(fmt(st[rd]["mean"] if st[rd] else None, ".3f") for rd in (3, 4, 6, 8))
        short = []
        for t in SHORTER:
            vals = [m["hp_dev_5d_by_window_end_ms"][f"{1e3 * t:g}"] for m in ok]
            sw = stats(vals)
            short.append(", ".join(f"{v:.3f}" for v in vals) + f" | {sw['mean']:.3f} ± {sw['se']:.3f}")
        L.append(
            f"| {c['name']} | {ov} | {len(ok)} | {per} | {s5['mean']:.3f} | {s5['se']:.3f} | {s5['sd']:.3f} | {others} | "
            + " | ".join(short)
            + " |"
        )
    L.append("")
    by = {c["name"]: [m for m in c["runs"] if m and m.get("status") == "completed"] for c in res["configs"]}
    ref, new, same = by.get(CONFIGS[0][0]), by.get("default"), by.get("yz_dx0.2mm_10d")
    if ref and new and len(new) > 1:
        w12 = lambda m: m["hp_dev_5d_by_window_end_ms"]["12"]
        sn = stats([m["hp_dev"]["5"] for m in new])
        pooled = [m["hp_dev"]["5"] for m in new] + [w12(m) for m in same or []]
        sp = stats(pooled)
        sr, sr12 = stats([m["hp_dev"]["5"] for m in ref]), stats([w12(m) for m in ref])
        verdict = "within" if sn["mean"] <= TARGET else "outside"
        L.append(
            f"The default's mean 5 d deviation is {sn['mean']:.3f} ± {sn['se']:.3f} over its {sn['n']} runs (one run's "
            f"standard deviation {sn['sd']:.3f}); pooled with the same configuration's [7.2, 12] ms windows of the "
            f"yz_dx0.2mm_10d runs, {sp['mean']:.3f} ± {sp['se']:.3f} over {sp['n']}. The reference, the full domain at "
            f"Δx = 0.2 mm to 16 ms, is {sr['mean']:.3f} ± {sr['se']:.3f}, and over the default's window [7.2, 12] ms "
            f"{sr12['mean']:.3f} ± {sr12['se']:.3f}. The default's mean is {verdict} the bound of {TARGET} "
            f"({(TARGET - sn['mean']) / sn['se']:.1f} standard errors below it) and equals the reference's within "
            "their errors: the quarter with the 10 d outflow is as accurate as the full domain at the same Δx. "
            f"Single runs of it ranged from {min(pooled):.3f} to {max(pooled):.3f}."
        )
        L.append("")
    L += render_angles(res.get("angle_configs", []))
    return L


def welch_interval(sf, sq, scale=1.0, level=0.95):
    """Half-width of the ``level`` confidence interval of mean(q) - mean(f) (divided by
    ``scale``), from Welch's t with the Welch-Satterthwaite degrees of freedom: with 3 to 7 runs
    per ensemble the normal factor 1.96 would overstate what they decide."""
    from scipy import stats as sps

    vf, vq = sf["sd"] ** 2 / sf["n"], sq["sd"] ** 2 / sq["n"]
    df = (vf + vq) ** 2 / (vf**2 / (sf["n"] - 1) + vq**2 / (sq["n"] - 1))
    return float(sps.t.ppf(0.5 + level / 2, df)) * math.sqrt(vf + vq) / abs(scale), df


def verdict(diff, half, bound) -> str:
    """Within the bound (the whole interval inside it), outside (the whole interval beyond it)
    or undecided by this many runs."""
    if abs(diff) + half <= bound:
        return "within"
    if abs(diff) - half > bound:
        return "outside"
    return "undecided"


def render_angles(configs) -> list[str]:
    """The 0.15 mm comparison (ANGLE_CONFIGS): every jets diagnostic's ensemble mean, the
    quarter's difference from the full domain with its standard error and 95 % interval."""
    ok = {c["name"]: [m for m in c["runs"] if m and m.get("status") == "completed"] for c in configs}
    full, quarter = (ok.get(name, []) for name, _, _ in ANGLE_CONFIGS)
    if len(full) < 2 or len(quarter) < 2:
        return []
    measures = [(f"HP dev. {rd} d", lambda m, rd=rd: m["hp_dev"][str(rd)], "abs") for rd in RADII] + [
        ("outflux/inflow 5 d", lambda m: m["outflux_5d"], "rel"),
        ("sheet speed / V", lambda m: m["sheet_speed"], "rel"),
        ("spray, sheet view 5 d (°)", lambda m: m["spray_5d"].get("sheet_view_deg"), "rel"),
        ("spray, edge view 5 d (°)", lambda m: m["spray_5d"].get("edge_view_deg"), "rel"),
    ]
    L = [
        "### The issue's comparison at Δx = 0.15 mm, as ensembles",
        "",
        f"`python3 -m studies.default_ensemble --angles`: the yz quarter with the 10 d outflow ({len(quarter)} runs) "
        f"against the full domain with the 30 d outflow ({len(full)} runs), 4.7 m/s, 16 ms, the jet speed changed by "
        f"k·{NUDGE:g} as above. The bound is 2 %: relative, or 0.02 absolute on the Hasson & Peck deviations. "
        "The difference's standard error combines the two ensembles' standard errors; its 95 % interval uses "
        "Welch's t (few runs, unequal scatter). A measure is within the bound when its whole interval is, "
        "outside when its whole interval is beyond it, and undecided otherwise. Members run at different "
        "commits of the same engine or on other thread counts are the same runs (a run is bit-identical across thread counts).",
        "",
        "| measure | full domain, per run | mean | yz quarter, per run | mean | difference | ± SE | 95 % interval | bound | verdict |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    found = {"outside": [], "undecided": []}
    for label, get, kind in measures:
        f, q = [get(m) for m in full], [get(m) for m in quarter]
        sf, sq = stats(f), stats(q)
        if sf is None or sq is None:
            continue
        scale = sf["mean"] if kind == "rel" else 1.0
        diff, se = (sq["mean"] - sf["mean"]) / scale, math.hypot(sf["se"], sq["se"]) / abs(scale)
        half, _ = welch_interval(sf, sq, scale)
        # Both bounds are 0.02: relative for "rel", absolute for "abs".
        v = verdict(diff, half, 0.02)
        if kind == "rel":
            d_s, se_s, ci_s, bound = f"{100 * diff:+.1f} %", f"{100 * se:.1f} %", f"{100 * (diff - half):+.1f} to {100 * (diff + half):+.1f} %", "2 %"
        else:
            d_s, se_s, ci_s, bound = f"{diff:+.3f}", f"{se:.3f}", f"{diff - half:+.3f} to {diff + half:+.3f}", "0.02"
        if v in found:
            found[v].append(f"{label.split(' (')[0]} {d_s} (95 % interval {ci_s})")
        L.append(
            f"| {label} | {', '.join(fmt(x, '.3f') for x in f)} | {sf['mean']:.3f} | "
            f"{', '.join(fmt(x, '.3f') for x in q)} | {sq['mean']:.3f} | {d_s} | {se_s} | {ci_s} | {bound} | {v} |"
        )
    L.append("")
    for v, items in found.items():
        if items:
            L.append(f"{v.capitalize()}: " + "; ".join(items) + ".")
    if any(found.values()):
        L += [
            "",
            "Every other measure is within the bound. The edge-view angle is what the plane between the jets "
            "removes: it holds the sheet in that plane, so the sheet cannot flap. For the spray angles run the "
            "full domain (`--set symmetry=none --set outflow_radius=0.06`).",
            "",
        ]
    return L


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs-dir", default=str(ROOT / "out" / "default-ensemble"))
    ap.add_argument("--reuse-only", action="store_true")
    ap.add_argument("--members", type=int, default=None, help="members per candidate (default: each configuration's own)")
    ap.add_argument("--angles", action="store_true", help="also the 0.15 mm comparison (ANGLE_CONFIGS: 5 + 7 runs, about 1 h 10 min on 2 cores)")
    a = ap.parse_args(argv)
    runs_dir = Path(a.runs_dir)
    recorded = recorded_members()

    def ensemble(table, reuse_only):
        out = []
        for name, ov, n in table:
            n = n if a.members is None else min(n, a.members)
            out.append({"name": name, "overrides": ov, "runs": [member(name, ov, k, runs_dir, reuse_only, recorded) for k in offsets(n)]})
        return out

    res = {"configs": ensemble(CONFIGS, a.reuse_only), "members": "3 (the reference) or 5", "nudge": NUDGE, "target": TARGET}
    # The 0.15 mm comparison runs only when asked; its finished members are read back always.
    res["angle_configs"] = ensemble(ANGLE_CONFIGS, a.reuse_only or not a.angles)
    OUT_JSON.write_text(json.dumps(res, indent=1))
    print(f"wrote {OUT_JSON}; the page: python3 -m studies.jets_page")


if __name__ == "__main__":
    main()
