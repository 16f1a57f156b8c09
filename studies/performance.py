"""Measures the step and writes docs/reports/performance.md with its record
docs/reports/performance/results.json.

    python3 -m studies.performance                 # about 5 minutes on 2 cores
    python3 -m studies.performance --quick         # a smoke run at tiny sizes
    python3 -m studies.performance --from-record   # the page again from the stored record

It builds `perf_step` and `sphjet` (`cargo build --release`), then measures, all through
`perf_step` (studies/perf_scaling.py): each scene's throughput at each thread count, the
speed-up from the fewest to the most threads within one process, the periodic box at two or
three sizes, the peak memory per particle, the cost of each optional term, and sphjet beside
the stored figures of its peers (studies/pysph_compare.py).
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import shlex
import subprocess
import sys
import tempfile
import time

from studies import perf_scaling as ps
from studies import pysph_compare as peers
from studies.header import commit, cpu_model, report_header

ROOT = ps.ROOT
COMMAND = "python3 -m studies.performance"
PAGE = ROOT / "docs" / "reports" / "performance.md"
RECORD = ROOT / "docs" / "reports" / "performance" / "results.json"

FULL = {"particles": 100_000, "box_sides": [22, 46, 100], "jets_time": 0.006, "particle_steps": 5e6,
        "pairs": 16, "term_rounds": 3, "sigma_dx": 6.25e-5}
QUICK = {"particles": 10_000, "box_sides": [12, 22], "jets_time": 0.001, "particle_steps": 3e5,
         "pairs": 3, "term_rounds": 1, "sigma_dx": 1.25e-4}

# Each optional term on top of the pressure-only base (scripts/term_instructions.sh's list).
TERM_BASE = ["--set", "terms.artificial_viscosity.enabled=false"]
TERMS = [
    ("artificial stress (paper)", ["artificial_stress=paper"]),
    ("Morris viscosity", ["viscosity=0.001"]),
    ("power-law viscosity (a shear-rate pass)", ["fluid.rheology=power-law", "fluid.power_law.consistency=0.01",
                                                 "fluid.power_law.flow_index=0.5", "fluid.power_law.viscosity_min=1e-4",
                                                 "fluid.power_law.viscosity_max=0.1"]),
    ("artificial viscosity", ["terms.artificial_viscosity.enabled=true"]),
    ("XSPH", ["xsph=true"]),
    ("δ-SPH density diffusion", ["terms.density_diffusion.enabled=true"]),
    ("particle shifting (a pass after the forces)", ["shifting=true"]),
]


def sets(pairs: list[str]) -> list[str]:
    return [a for kv in pairs for a in ("--set", kv)]


def scenes(o: dict, jets_dir: str) -> list[dict]:
    """The scenes of the throughput table: key, label, perf_step's scene arguments, a size hint."""
    n = o["particles"]
    mid = o["box_sides"][len(o["box_sides"]) // 2]
    size = [] if not o["quick"] else ["--particles", str(n)]
    return [
        {"key": "dam", "label": "dam break (dam-break-3d)", "source": ["--scene", "dam-break-3d", "--particles", str(n)],
         "n": n},
        {"key": "jets", "label": f"impinging jets, the main job's scene at t = {1e3 * o['jets_time']:g} ms",
         "source": ["--resume", jets_dir], "n": 6_000 if not o["quick"] else 1_000},
        {"key": "box", "label": "periodic box of water (fluid-box-3d)",
         "source": ["--scene", ps.BOX, "--dx", repr(ps.box_dx(mid))], "n": mid ** 3},
        {"key": "cube", "label": "PySPH's cube (pysph-cube-3d)", "source": ["--scene", peers.CUBE_SCENE, *size],
         "n": n if o["quick"] else peers.CUBE_PARTICLES},
        {"key": "dual", "label": "DualSPHysics' dam break (dualsphysics-dambreak-3d)",
         "source": ["--scene", peers.DAM_SCENE, *size], "n": n if o["quick"] else peers.DAM_PARTICLES},
        {"key": "dual13", "label": "the same at h = 1.3 Δx",
         "source": ["--scene", peers.DAM_SCENE, *size, "--set", "h_over_dx=1.3"],
         "n": n if o["quick"] else 114_174},
    ]


def jets_checkpoint(sphjet: str, t_end: float, threads: int, out: str) -> dict:
    """Run the main job's scene to ``t_end`` with a checkpoint at the end (what the jets' rows
    resume from); the command and its wall time."""
    cmd = [sphjet, "run", "impinging-jets", "--t-end", repr(t_end), "--out", out, "--checkpoint-every", "0",
           "--threads", str(threads)]
    t0 = time.perf_counter()
    ps.run_child(cmd)
    shown = [a for k, a in enumerate(cmd) if a != "--out" and (k == 0 or cmd[k - 1] != "--out")]
    return {"command": ps.shown(shown), "seconds": time.perf_counter() - t0}


def term_costs(exe: str, o: dict) -> list[dict]:
    """Each optional term's CPU time per particle-step against the pressure-only base, on 1
    thread; in each round the base runs first and last and each term between, and a term's
    ratio divides by the mean of that round's two base runs."""
    src = ["--scene", "dam-break-3d", "--particles", str(o["particles"]), *TERM_BASE]
    steps = ["--steps", str(ps.steps_for(o["particles"], o["particle_steps"] / 2)), "--warmup", "1", "--threads", "1"]
    rounds = []
    for _ in range(o["term_rounds"]):
        first = ps.perf_step(exe, [*src, *steps])
        runs = [ps.perf_step(exe, [*src, *sets(kv), *steps]) for _, kv in TERMS]
        last = ps.perf_step(exe, [*src, *steps])
        rounds.append((first, runs, last))
    cpu = "cpu_ns_per_particle_step"
    rows = [{"term": "pressure only", "cpu_ns": [b[cpu] for a, _, z in rounds for b in (a, z)],
             "ratio": [1.0], "command": rounds[0][0]["command"]}]
    for k, (label, _) in enumerate(TERMS):
        ratio = [2 * runs[k][cpu] / (a[cpu] + z[cpu]) for a, runs, z in rounds]
        rows.append({"term": label, "cpu_ns": [runs[k][cpu] for _, runs, _ in rounds],
                     "ratio": ratio, "command": rounds[0][1][k]["command"]})
    n = rounds[0][0]["n"], rounds[0][0]["n_fluid"]
    return [dict(r, n=n[0], n_fluid=n[1]) for r in rows] + [surface_tension_cost(exe, o)]


def surface_tension_cost(exe: str, o: dict) -> dict:
    """Surface tension's two passes (run only when σ > 0), on the cube that relaxes to a
    drop (laplace-3d, a quarter of its particles on the surface): σ on against σ = 0,
    1 thread, rounds as for the other terms."""
    src = ["--scene", "laplace-3d", "--dx", repr(o["sigma_dx"])]
    n = round(1.612e-3 / o["sigma_dx"]) ** 3  # the starting cube's edge is 1.612 mm
    steps = ["--steps", str(ps.steps_for(n, o["particle_steps"] / 10)), "--warmup", "1", "--threads", "1"]
    cpu, on_ns, ratio = "cpu_ns_per_particle_step", [], []
    for _ in range(o["term_rounds"]):
        off = ps.perf_step(exe, [*src, "--set", "sigma=0", *steps])
        on = ps.perf_step(exe, [*src, *steps])
        off2 = ps.perf_step(exe, [*src, "--set", "sigma=0", *steps])
        on_ns.append(on[cpu])
        ratio.append(2 * on[cpu] / (off[cpu] + off2[cpu]))
    return {"term": f"surface tension (laplace-3d, {num(on['n'])} particles, against σ = 0)",
            "cpu_ns": on_ns, "ratio": ratio, "n": on["n"], "n_fluid": on["n_fluid"], "command": on["command"]}


def measure(o: dict, log=print) -> dict:
    """Every measurement of the page; the record."""
    log("building perf_step and sphjet (cargo build --release)")
    t0 = time.perf_counter()
    exes = ps.build()
    build_s = time.perf_counter() - t0
    t0, load0 = time.perf_counter(), os.getloadavg()[0]
    exe = exes["perf_step"]
    threads = o["threads"]
    rec = {"command": o["command"], "quick": o["quick"], "commit": commit(), "date": datetime.date.today().isoformat(),
           "cpu": cpu_model(), "cores": os.cpu_count(), "options": {k: v for k, v in o.items() if k != "command"}}
    with tempfile.TemporaryDirectory(prefix="sphjet_perf_") as tmp:
        jets_dir = os.path.join(tmp, "jets")
        log(f"the jets to t = {o['jets_time']} s for a checkpoint")
        rec["jets_checkpoint"] = jets_checkpoint(exes["sphjet"], o["jets_time"], max(threads), jets_dir)
        log("the box at each size")
        rec["sizes"] = ps.size_scaling(exe, o["box_sides"], threads, o["particle_steps"], o["pairs"])
        mid = o["box_sides"][len(o["box_sides"]) // 2]
        rec["throughput"], rec["speedup"] = [], []
        for s in scenes(o, jets_dir):
            log(f"throughput: {s['label']}")
            for t in threads:
                if s["key"] == "box":
                    d = next(r for r in rec["sizes"] if r["side"] == mid and r["threads"] == t)
                else:
                    d = ps.throughput(exe, s["source"], t, o["particle_steps"], s["n"])
                rec["throughput"].append(dict(d, key=s["key"], label=s["label"]))
            if len(threads) > 1 and s["key"] != "dual13":
                d = ps.speedup(exe, s["source"], (min(threads), max(threads)), o["pairs"])
                rec["speedup"].append(dict(d, key=s["key"], label=s["label"]))
        log("the cost of each term")
        rec["terms"] = term_costs(exe, o)
        rec["peers"] = peers.PEERS
        rec["pysph_measured"] = None
        if o["pysph"]:
            log("PySPH's cube beside sphjet's")
            cube = next(s for s in scenes(dict(o, quick=False), jets_dir) if s["key"] == "cube")
            rec["pysph_measured"] = peers.side_by_side(
                o["pysph"], lambda t: ps.throughput(exe, cube["source"], t, 2e6, cube["n"]), threads)
    rec["seconds"], rec["build_seconds"] = time.perf_counter() - t0, build_s
    rec["load_average"] = [load0, os.getloadavg()[0]]
    return rec


# ---------------------------------------------------------------------------------- the page


def sci(x: float) -> str:
    """3 significant figures as a × 10ⁿ."""
    if x == 0:
        return "0"
    e = int(f"{x:e}".split("e")[1])
    sup = str(e).translate(str.maketrans("-0123456789", "⁻⁰¹²³⁴⁵⁶⁷⁸⁹"))
    return f"{x / 10 ** e:.2f} × 10{sup}"


def sci_span(v: list[float]) -> str:
    """One or two values in full, or the range of more."""
    return " / ".join(sci(x) for x in v) if len(v) <= 2 else f"{sci(min(v))} to {sci(max(v))}"


def num(n: int) -> str:
    """An integer with thin groups of three (103 823)."""
    return f"{n:,}".replace(",", " ")


def span(v: list[float], fmt: str = "{:.2f}") -> str:
    """A value, or the range of several."""
    lo, hi = min(v), max(v)
    return fmt.format(lo) if fmt.format(lo) == fmt.format(hi) else f"{fmt.format(lo)}-{fmt.format(hi)}"


def per_particle(d: dict, kb_key: str = "max_rss_kb") -> float:
    return d[kb_key] * 1024 / d["n"]


def now_for(rec: dict, scene: str, threads: int, per: str) -> float | None:
    """This run's sphjet figure on a peer's scene, in the peer's unit, or None where the run
    did not measure that scene at that thread count at full size."""
    key = {peers.CUBE_SCENE: "cube", peers.DAM_SCENE: "dual"}[scene]
    full = {"cube": peers.CUBE_PARTICLES, "dual": peers.DAM_PARTICLES}[key]
    for d in rec["throughput"]:
        if d["key"] == key and d["threads"] == threads and d["n"] == full:
            pps = d["particle_steps_per_second"]
            return pps * d["n_fluid"] / d["n"] if per == "fluid particle" else pps
    return None


def page(rec: dict, *, from_record: bool = False) -> list[str]:
    """The page's lines from a record (``measure``'s)."""
    measured = None
    if from_record:
        measured = f"commit {rec['commit']}, {rec['date']}, CPU {rec['cpu']}, {rec['cores']} cores"
    out = ["# Performance", ""] + report_header(rec["command"], measured=measured)
    o = rec["options"]
    out += [f"What one step of the engine costs, measured by the command above in {rec['seconds'] / 60:.1f} min "
            f"after a build of {rec['build_seconds'] / 60:.1f} min "
            f"(1-minute load average {rec['load_average'][0]:.1f} at the start, {rec['load_average'][1]:.1f} at the "
            "end). Every sphjet figure below comes from the step timer `perf_step` (examples/perf_step.rs); each "
            "run's exact command is in [performance/results.json](performance/results.json). Earlier figures and the changes "
            "that moved them are in git (`git log -p -- docs/reports/performance.md`) and in CHANGELOG.md.", ""]
    if rec["quick"]:
        out += ["**A quick run** (`--quick`): tiny sizes and few steps, to check the command; not figures to quote.",
                ""]
    out += ["## Throughput per scene", "",
            "A run builds the scene (the jets: loads the checkpoint of `" + rec["jets_checkpoint"]["command"] + "`, "
            f"a run of {rec['jets_checkpoint']['seconds']:.1f} s), "
            "takes 2 warm-up steps and times the steps that follow. Particle-steps count every particle, walls "
            "included; a growing scene is counted step by step.", "",
            "| scene | dim | particles (fluid) | h/Δx | threads | steps | particle-steps/s | ns/particle-step |",
            "|---|---|---|---|---|---|---|---|"]
    for d in rec["throughput"]:
        out.append(f"| {d['label']} | 3 | {num(d['n'])} ({num(d['n_fluid'])}) | {d['h_over_dx']:.3g} "
                   f"| {d['threads']} | {d['steps']} | {sci(d['particle_steps_per_second'])} "
                   f"| {d['ns_per_particle_step']:.0f} |")
    if rec["speedup"]:
        a, b = rec["speedup"][0]["threads"]
        out += ["", "## Scaling with threads", "",
                f"Steps alternate between a pool of {a} and one of {b} threads in one process "
                f"(`perf_step --alternate {a},{b}`, {rec['speedup'][0]['pairs']} pairs), so a machine whose speed "
                f"drifts cannot bias the ratio; each adjacent pair of steps gives t{a} / t{b}.", "",
                f"| scene | particles | speed-up {a} → {b} threads: median (quartiles) | parallel efficiency |",
                "|---|---|---|---|"]
        for d in rec["speedup"]:
            out.append(f"| {d['label']} | {num(d['n'])} | {d['speedup_median']:.2f} "
                       f"({d['speedup_q1']:.2f}-{d['speedup_q3']:.2f}) | {100 * d['efficiency_median']:.0f} % |")
    sizes = rec["sizes"]
    ref = o["box_sides"][len(o["box_sides"]) // 2]
    out += ["", "## Scaling with size", "",
            f"The periodic box of water ({ps.BOX}: no walls, h = 1.3 Δx), the same composition at every size. "
            f"The last column times each size against the {num(ref ** 3)}-particle box in one process "
            "(`perf_step --against-dx`: blocks of two steps alternate between the sizes, the second timed).", "",
            f"| particles | threads | steps | ns/particle-step | particle-steps/s | cost against {num(ref ** 3)}: "
            "median (quartiles) |", "|---|---|---|---|---|---|"]
    for d in sizes:
        r = d.get("ratio")
        cell = "1" if d["side"] == ref and d["threads"] == max(o["threads"]) else "—"
        if r:
            cell = f"{r['cost_ratio_median']:.2f} ({r['cost_ratio_q1']:.2f}-{r['cost_ratio_q3']:.2f})"
        out.append(f"| {num(d['n'])} | {d['threads']} | {d['steps']} | {d['ns_per_particle_step']:.0f} "
                   f"| {sci(d['particle_steps_per_second'])} | {cell} |")
    top = max(o["threads"])
    mem = [d for d in sizes if d["threads"] == top] + [d for d in rec["throughput"]
                                                        if d["threads"] == top and d["key"] != "box"]
    out += ["", "## Memory per particle", "",
            "The process's peak resident set (`ru_maxrss` of the child, the program's own few MB included) over its "
            "particle count; and the step's own peak: VmHWM over the timed steps, reset after the build, less the "
            f"program's baseline (perf_step). {top} threads.", "",
            "| scene | particles | process peak, B/particle | step's peak, B/particle | build's peak, B/particle |",
            "|---|---|---|---|---|"]
    for d in mem:
        label = d.get("label", "periodic box of water (fluid-box-3d)")
        out.append(f"| {label} | {num(d['n'])} | {per_particle(d):.0f} | {d['step_peak_bytes_per_particle']:.0f} "
                   f"| {d['build_peak_bytes_per_particle']:.0f} |")
    terms = rec["terms"]
    rounds = o["term_rounds"]
    out += ["", "## What each optional term costs", "",
            f"The dam break (dam-break-3d) at {num(terms[0]['n'])} particles ({num(terms[0]['n_fluid'])} fluid), 1 "
            "thread, artificial viscosity off as the pressure-only base, one term on top at a time (surface tension: "
            "its own scene, a cube of water relaxing to a drop, against σ = 0). CPU time per "
            f"particle-step; the ratio divides by the base runs of the same round ({rounds} round"
            f"{'s' if rounds > 1 else ''}: the base first and last, each term between).", "",
            "| term on top of pressure | CPU ns/particle-step | against pressure only |", "|---|---|---|"]
    for d in terms:
        out.append(f"| {d['term']} | {span(d['cpu_ns'], '{:.0f}')} | {span(d['ratio'])} |")
    out += peer_lines(rec)
    out += ["", "## Rerunning", "",
            "```sh",
            f"{COMMAND}                  # this page and its record, a few minutes on 2 cores",
            f"{COMMAND} --quick          # a smoke run at tiny sizes",
            f"{COMMAND} --from-record    # the page again from results.json",
            f"{COMMAND} --pysph /tmp/pysph-venv/bin/python   # PySPH measured again beside sphjet",
            "```", "",
            "Sizes and thread counts are options (`--help`). For comparing two builds: `scripts/compare_step.sh` "
            "(alternating runs of two `perf_step` binaries) and `scripts/term_instructions.sh` (instructions per "
            "step of each term, callgrind); `cargo bench --bench step` runs the criterion benchmarks.", ""]
    return out


def ratios_then(f: dict) -> list[float]:
    """sphjet over the peer in each stored run (by position where both sides list each run,
    else each sphjet run over the one peer figure)."""
    s, q = f["sphjet_then"], f["peer_pps"]
    return [a / b for a, b in zip(s, q)] if len(s) == len(q) else [a / q[0] for a in s]


def peer_lines(rec: dict) -> list[str]:
    out = ["", "## Beside other codes", "",
           "The peers are not installed here and take long to install and run, so their figures are stored "
           "(`PEERS` in studies/pysph_compare.py) with the commit and date of the page that recorded them and "
           "sphjet's figure from the same runs: the ratio \"then\" was measured side by side. \"Now\" divides this "
           "run's sphjet figure by the stored peer figure: another machine and date, an indication only. "
           "DualSPHysics is compared per fluid particle: sphjet's walls are as many layers as cover 2h, "
           "DualSPHysics' one.", "",
           "| peer | per | threads | peer, particle-steps/s | sphjet then | sphjet / peer then | recorded at | "
           "sphjet now | sphjet now / peer |", "|---|---|---|---|---|---|---|---|---|"]
    for p in rec["peers"]:
        m = p["measured"]
        for f in p["figures"]:
            then = f.get("then", m)
            ratio = ratios_then(f)
            now = now_for(rec, p["scene"], f["threads"], p["per"])
            now_cells = f"{sci(now)} | {span([now / q for q in f['peer_pps']])}" if now else "— | —"
            peer_cell = sci_span(f["peer_pps"])
            at = f"{m['commit']} ({m['date']})" + ("" if then is m else f"; sphjet {then['commit']}")
            out.append(f"| {p['peer']} | {p['per']} | {f['threads']} | {peer_cell} "
                       f"| {sci_span(f['sphjet_then'])} | {span(ratio)} | {at} | {now_cells} |")
    out.append("")
    for p in rec["peers"]:
        m = p["measured"]
        by = f" by `{m['command']}`" if m.get("command") else ""
        out.append(f"- {p['peer']}, {p['case']}. {p['source']}; recorded at {m['commit']} ({m['date']}){by}, "
                   f"CPU {m['cpu']}.")
    if rec.get("pysph_measured"):
        out += ["", "PySPH measured again by this run, beside sphjet:", "",
                "| threads | PySPH particle-steps/s | sphjet particle-steps/s | sphjet / PySPH |", "|---|---|---|---|"]
        for r in rec["pysph_measured"]:
            out.append(f"| {r['threads']} | {sci(r['peer']['pps'])} | {sci(r['sphjet']['particle_steps_per_second'])} "
                       f"| {r['ratio']:.2f} |")
    return out


def write(rec: dict, *, from_record: bool = False) -> None:
    """The record (unless it is the one read) and the page (its lines first: the header names
    the commit, which writing the record would mark as changed)."""
    lines = page(rec, from_record=from_record)
    if not from_record:
        RECORD.parent.mkdir(parents=True, exist_ok=True)
        tmp = RECORD.with_suffix(".json.tmp")
        tmp.write_text(json.dumps(rec, indent=1, ensure_ascii=False) + "\n")
        tmp.replace(RECORD)
    PAGE.write_text("\n".join(lines))


def options(argv: list[str]) -> dict:
    ap = argparse.ArgumentParser(prog=COMMAND, description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="tiny sizes and few steps (a smoke run of the command)")
    ap.add_argument("--threads", help="thread counts, comma-separated (default 1,2)")
    ap.add_argument("--particles", type=int, help="dam break particles, for its rows and the term costs "
                    "(default 100000; quick 10000, also the size of the peers' scenes)")
    ap.add_argument("--box-sides", help="periodic box particles per edge, comma-separated (default 22,46,100)")
    ap.add_argument("--jets-time", type=float, help="the jets are timed from this time in s (default 0.006)")
    ap.add_argument("--term-rounds", type=int, help="rounds of the term costs (default 3)")
    ap.add_argument("--pysph", metavar="PYTHON", help="a PySPH 1.0b2 interpreter: measure PySPH's cube again")
    ap.add_argument("--from-record", action="store_true", help="write the page from results.json, measure nothing")
    a = ap.parse_args(argv)
    o = dict(QUICK if a.quick else FULL, quick=a.quick, pysph=a.pysph, from_record=a.from_record)
    o["threads"] = [int(t) for t in (a.threads or "1,2").split(",")]
    if a.particles:
        o["particles"] = a.particles
    if a.box_sides:
        o["box_sides"] = [int(s) for s in a.box_sides.split(",")]
    if a.jets_time:
        o["jets_time"] = a.jets_time
    if a.term_rounds:
        o["term_rounds"] = a.term_rounds
    if any(t < 1 for t in o["threads"]):
        ap.error(f"--threads: expected counts >= 1, got {a.threads}")
    if a.pysph and not os.path.exists(a.pysph):
        ap.error(f"--pysph: no interpreter at {a.pysph} (studies/pysph_compare.py says how to install PySPH)")
    if any(s < 4 for s in o["box_sides"]):
        ap.error(f"--box-sides: expected sides >= 4, got {a.box_sides}")
    o["command"] = shlex.join([*COMMAND.split(), *(x for x in argv if x != "--from-record")])
    return o


def main(argv: list[str] | None = None) -> int:
    o = options(sys.argv[1:] if argv is None else argv)
    if o.pop("from_record"):
        write(json.loads(RECORD.read_text()), from_record=True)
    else:
        try:
            rec = measure(o, log=lambda m: print(m, file=sys.stderr, flush=True))
        except (subprocess.CalledProcessError, RuntimeError) as e:
            print(f"{COMMAND}: {e}", file=sys.stderr)
            return 1
        write(rec)
    print(PAGE.relative_to(ROOT))
    return 0


if __name__ == "__main__":
    sys.exit(main())
