"""When the jets with σ throw particles faster than the flow, with and without density
diffusion (docs/model.md, "Through breakup", the jets' table).

    python3 -m studies.ejection_history [--t-end T] [--dx DX]

Runs `impinging-jets` with σ = 0.0728 N/m at 13.6 m/s on the yz quarter (Δx = 0.2 mm, to 6 ms
by default) twice, the paper's model and the same with `terms.density_diffusion` (δ = 0.1),
one thread each, side by side. Every 0.25 ms it reads the run's ejection record (particles
ever faster than 1.5 V) and counts the fluid particles above 1.5 V and 1.2 V at that instant.
About 4 minutes on 2 cores. Writes docs/reports/validation/ejection-history.json and prints
the table.
"""

from __future__ import annotations

import argparse
import json
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from .header import report_header

ROOT = Path(__file__).resolve().parent.parent
OUT_JSON = ROOT / "docs" / "reports" / "validation" / "ejection-history.json"
SPEED = 13.6
SAMPLE = 2.5e-4
VARIANTS = {"the paper's model": {}, "with density diffusion": {"terms.density_diffusion.enabled": True}}


def history(label: str, t_end: float, dx: float) -> dict:
    """One run's samples: (t, particles ever above 1.5 V, above 1.5 V now, above 1.2 V now,
    largest speed now / V)."""
    import sphjet

    sphjet.set_threads(1)
    ov = {"sigma": 0.0728, "jet_speed": SPEED, "dx": dx, "t_end": t_end, **VARIANTS[label]}
    sim = sphjet.Simulation.from_scene("impinging-jets", ov)
    samples = []
    for k in range(1, round(t_end / SAMPLE) + 1):
        sim.run(t_end=min(k * SAMPLE, t_end))
        fluid = sim.kind == sphjet.Kind.FLUID
        speed = np.linalg.norm(sim.velocities[fluid], axis=1)
        ever = sim.diagnostics()["ejected_particles"]
        samples.append([sim.time, ever, int((speed > 1.5 * SPEED).sum()), int((speed > 1.2 * SPEED).sum()), float(speed.max() / SPEED)])
    d = sim.diagnostics()
    return {
        "variant": label,
        "overrides": ov,
        "max_speed_over_run_ratio": d["max_speed_over_run_ratio"],
        "ejected_particles": d["ejected_particles"],
        "first_ejection_time": d["first_ejection_time"],
        "max_density_deviation": d["max_density_deviation"],
        "samples": samples,
    }


def row(rec: dict, settled: float) -> str:
    s = np.array(rec["samples"])
    late = s[s[:, 0] >= settled - 1e-12]
    ever = s[:, 1]
    last = s[np.argmax(ever == ever[-1]), 0] if ever[-1] > 0 else float("nan")
    return (
        f"| {rec['variant']} | {rec['max_speed_over_run_ratio']:.2f} | {rec['ejected_particles']} | "
        f"{rec['first_ejection_time'] * 1e3:.2f} to {last * 1e3:.2f} | {late[:, 2].min():.0f}-{late[:, 2].max():.0f} | "
        f"{late[:, 3].min():.0f}-{late[:, 3].max():.0f} | {rec['max_density_deviation']:.3f} |"
    )


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--t-end", type=float, default=0.006)
    ap.add_argument("--dx", type=float, default=0.0002)
    ap.add_argument("--settled", type=float, default=0.002, help="the samples counted per row start here (s)")
    args = ap.parse_args(argv)
    with ProcessPoolExecutor(len(VARIANTS)) as pool:
        recs = list(pool.map(history, VARIANTS, [args.t_end] * len(VARIANTS), [args.dx] * len(VARIANTS)))
    OUT_JSON.write_text(json.dumps({"header": report_header("python3 -m studies.ejection_history"), "runs": recs}, indent=1))
    print(f"| | largest speed / V | particles ever above 1.5 V | when they first pass it (ms, by sample) | above 1.5 V per sample, from {args.settled * 1e3:g} ms | above 1.2 V per sample, from {args.settled * 1e3:g} ms | max |ρ/ρ0 − 1| |")
    print("|---|---|---|---|---|---|---|")
    for rec in recs:
        print(row(rec, args.settled))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
