#!/usr/bin/env python3
"""Scaling of one step from about 10k to 2M particles, 1 and 2 threads, with peak memory per
particle; prints a Markdown table (docs/reports/performance.md). The scene is the 3-D dam break by
default; `--scene benches/scenes/fluid-box-3d.toml` (a periodic box of water, no walls) keeps
the same composition at every size.

Runs the Rust example `perf_step` (build it first: `cargo build --release --example perf_step`)
once per (size, threads); each run builds the scene, takes `--warmup` steps, then times
`--steps` steps and reports wall and CPU seconds and VmHWM (see examples/perf_step.rs).

    python3 studies/perf_scaling.py [--scene S] [--sizes 10000,100000,...] [--threads 1,2] [--json out.json]

With `--against K` (a per-axis count, with `--per-axis`), each size is instead timed in one
process with the box of K per side, blocks of two steps alternating between the two
(`perf_step --against-dx`): the table gives each size's cost per particle-step relative to
K's, median and quartiles of the pairs, which a machine whose speed drifts between runs
cannot bias.
"""
import argparse
import json
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
EXE = os.path.join(ROOT, "target", "release", "examples", "perf_step")


def run(n, threads, extra, scene, dx=None):
    # Enough steps for about 1e7 particle-steps (at least 3), so small cases are not all noise.
    steps = max(3, min(200, int(1e7 // n)))
    size = ["--dx", repr(dx)] if dx else ["--particles", str(n)]
    cmd = [EXE, "--scene", scene, *size, "--steps", str(steps), "--warmup", "2", "--threads", str(threads)] + extra
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    d = json.loads(out.strip().splitlines()[-1])
    d["command"] = " ".join(["target/release/examples/perf_step"] + cmd[1:])
    return d


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scene", default="dam-break-3d", help="built-in scene or TOML file (default dam-break-3d)")
    ap.add_argument("--sizes", default="10000,30000,100000,300000,1000000,2000000")
    ap.add_argument("--threads", default="1,2")
    ap.add_argument("--per-axis", help="instead of --sizes: particles per box side, for a periodic box of side L "
                    "(dx = L/n must divide it), e.g. 22,46,100,126 for about 10k, 100k, 1M, 2M")
    ap.add_argument("--set", action="append", default=[], help="scene override KEY=VALUE")
    ap.add_argument("--against", type=int, help="with --per-axis: time every size interleaved with this one")
    ap.add_argument("--pairs", type=int, default=10, help="with --against: alternating block pairs per run")
    ap.add_argument("--json", help="write all results here")
    a = ap.parse_args()
    if not os.path.exists(EXE):
        sys.exit(f"{EXE} missing: cargo build --release --example perf_step")
    extra = [x for kv in a.set for x in ("--set", kv)]
    rows = []
    if a.per_axis:
        import tomllib

        with open(a.scene, "rb") as f:
            dom = tomllib.load(f)["domain"]
        side = dom["max"][0] - dom["min"][0]
        cases = [(k ** 3, side / k) for k in (int(s) for s in a.per_axis.split(","))]
    else:
        cases = [(int(s), None) for s in a.sizes.split(",")]
    if a.against:
        if not a.per_axis:
            sys.exit("--against needs --per-axis")
        return interleaved(a, extra, cases, side / a.against)
    for n, dx in cases:
        for t in [int(s) for s in a.threads.split(",")]:
            d = run(n, t, extra, a.scene, dx)
            rows.append(d)
            print(json.dumps(d), file=sys.stderr, flush=True)
    print("| particles (fluid) | threads | steps | ns/particle-step (wall) | ns/particle-step (CPU) "
          "| particle-steps/s | peak B/particle (steps) | peak B/particle (build) |")
    print("|---|---|---|---|---|---|---|---|")
    for d in rows:
        print(f"| {d['n']} ({d['n_fluid']}) | {d['threads']} | {d['steps']} | {d['ns_per_particle_step']:.0f} "
              f"| {d['cpu_ns_per_particle_step']:.0f} | {d['particle_steps_per_second']:.3g} "
              f"| {d['step_peak_bytes_per_particle']:.0f} | {d['build_peak_bytes_per_particle']:.0f} |")
    by = {(d["n"], d["threads"]): d for d in rows}
    print()
    print("| particles | 1 → 2 threads speed-up | parallel efficiency |")
    print("|---|---|---|")
    for (n, t), d in sorted(by.items()):
        if t == 2 and (n, 1) in by:
            s = by[(n, 1)]["seconds"] / d["seconds"]
            print(f"| {n} | {s:.2f} | {100 * s / 2:.0f} % |")
    if a.json:
        with open(a.json, "w") as f:
            json.dump(rows, f, indent=1)


def interleaved(a, extra, cases, ref_dx):
    rows = []
    for n, dx in cases:
        if abs(dx - ref_dx) < 1e-12 * ref_dx:
            continue
        for t in [int(s) for s in a.threads.split(",")]:
            cmd = [EXE, "--scene", a.scene, "--dx", repr(dx), "--against-dx", repr(ref_dx), "--steps", str(a.pairs),
                   "--warmup", "1", "--threads", str(t)] + extra
            out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
            d = json.loads(out.strip().splitlines()[-1])
            d["command"] = " ".join(["target/release/examples/perf_step"] + cmd[1:])
            rows.append(d)
            print(json.dumps(d), file=sys.stderr, flush=True)
    print("| particles | against | threads | cost ratio: median (quartiles) | ns/particle-step | steal |")
    print("|---|---|---|---|---|---|")
    for d in rows:
        print(f"| {d['n'][0]} | {d['n'][1]} | {d['threads']} | {d['cost_ratio_median']:.3f} "
              f"({d['cost_ratio_q1']:.3f}-{d['cost_ratio_q3']:.3f}) | {d['ns_per_particle_step'][0]:.0f} / "
              f"{d['ns_per_particle_step'][1]:.0f} | {100 * d['steal_fraction']:.1f} % |")
    if a.json:
        with open(a.json, "w") as f:
            json.dump(rows, f, indent=1)


if __name__ == "__main__":
    main()
