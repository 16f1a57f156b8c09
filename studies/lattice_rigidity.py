"""The particle lattice's shear moduli under pressure against the 3-D drop's frequency
(docs/model.md, "The lattice is a solid under pressure").

    python3 -m studies.lattice_rigidity [--records DIR] [--reuse-only | --records-only]

For each (kernel, h/Δx) in KERNELS, the drop of R = 1 mm at R = 10 Δx (the
`drop-oscillation-3d` scene otherwise) is cut from the cubic lattice as a sphere and started
with its mode-2 potential flow u = ½εω (2x, −y, −z), so the lattice it oscillates about is the
sphere's own; its frequency from the damped-cosine fit of the mode-2 moment is set beside the
lattice's two shear moduli over P (`sphjet._core.lattice_shear_moduli`). About 5 minutes on
2 cores; each run is saved to --records and reused. Writes docs/reports/validation/lattice-rigidity.json
and the table between the markers in docs/model.md; --records-only rewrites that table from
lattice-rigidity.json alone.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np

from sphjet import Simulation, _core
from sphjet.validation import capillary, exact
from sphjet.validation.measures import Clock

from .pages import table_study

ROOT = Path(__file__).resolve().parent.parent
OUT_JSON = ROOT / "docs" / "reports" / "validation" / "lattice-rigidity.json"
MODEL_MD = ROOT / "docs" / "model.md"
BEGIN, END = "<!-- lattice-rigidity: begin -->", "<!-- lattice-rigidity: end -->"
RES = 10
KERNELS = [("cubic", 1.2), ("cubic", 1.3), ("cubic", 1.4), ("cubic", 1.5), ("cubic", 1.6), ("cubic", 2.0), ("wendland2", 1.75)]


def velocity_start(kernel, h_over_dx):
    """The sphere at rest in shape, moving with the mode-2 flow: its fitted ω and γ."""
    r_drop = capillary.R_DROP
    ov = {
        "dx": r_drop / RES,
        "kernel": kernel,
        "h_over_dx": h_over_dx,
        "block.0.min": [-r_drop] * 3,
        "block.0.max": [r_drop] * 3,
    }
    sim = Simulation.from_scene("drop-oscillation-3d", ov)
    prm = sim.parameters
    sigma, rho0, nu = prm["surface_tension"], prm["rho0"], prm["viscosity"] / prm["rho0"]
    centre, r_eq, x, fluid = capillary.drop_state(sim)
    omega = exact.viscous_drop_mode(2, sigma, rho0, nu, r_eq, 3).imag
    v = np.zeros_like(sim.velocities)
    v[fluid] = 0.5 * capillary.OSC_EPSILON * omega * (x - centre) * np.array([2.0, -1.0, -1.0])
    sim.velocities = v
    t_s, q_s = [0.0], [capillary.mode2_moment(sim)]

    def sample(t):
        t_s.append(t)
        q_s.append(capillary.mode2_moment(sim))

    clock = Clock()
    status, message = capillary.run_sampled(sim, clock, capillary.OSC_TIMES, sample)
    fit = capillary.drop_fit(np.array(t_s), np.array(q_s), sigma, rho0, nu, r_eq, 3)
    c44, c_prime = _core.lattice_shear_moduli(kernel, h_over_dx, 3)
    return {
        "kernel": kernel,
        "h_over_dx": h_over_dx,
        "resolution": RES,
        "c44": c44,
        "c_prime": c_prime,
        "omega": fit["omega"],
        "omega_exact": fit["omega_exact"],
        "damping_rate": fit["damping_rate"],
        "damping_rate_exact": fit["damping_rate_exact"],
        "errors": fit["errors"],
        "n_particles": sim.n_particles,
        "wall_seconds": clock.wall,
        "status": status,
        "message": message,
        "moment": {"t": t_s, "q": q_s},
    }


def get_record(kernel, h, records, reuse_only):
    path = records / f"drop3d-velocity-{kernel}-{h:g}.json"
    if path.exists():
        return json.loads(path.read_text())
    if reuse_only:
        raise SystemExit(f"lattice_rigidity: no record {path} (--reuse-only)")
    print(f"running the 3-D drop at R = {RES} Δx with {kernel}, h = {h:g} Δx", flush=True)
    r = velocity_start(kernel, h)
    records.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(r, default=float))
    return r


def render(rows):
    lines = [
        "| kernel | h/Δx | c44 / P | (c11 − c12)/2 / P | ω against the exact mode | γ / exact | fit residual |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        w = r["omega"] / r["omega_exact"] - 1
        g = r["damping_rate"] / r["damping_rate_exact"]
        end = "" if r["status"] == "ok" else f" (blew up: {r['message']})"
        lines.append(
            f"| {r['kernel']} | {r['h_over_dx']:g} | {r['c44']:+.3f} | {r['c_prime']:+.3f} | "
            f"{100 * w:+.1f} % | {g:.2f} | {r['errors']['fit residual']:.2f}{end} |"
        )
    return lines


def measure(records, reuse_only):
    """Every (kernel, h/Δx) of KERNELS, run or read from ``records``; writes OUT_JSON."""
    rows = [get_record(k, h, records, reuse_only) for k, h in KERNELS]
    OUT_JSON.write_text(json.dumps([{k: v for k, v in r.items() if k != "moment"} for r in rows], indent=1, default=float) + "\n")
    return rows


def main(argv=None):
    rows = table_study(argv, name="lattice_rigidity", doc=__doc__, records=ROOT / "out" / "lattice-rigidity", out_json=OUT_JSON,
                       measure=measure, render=render, page=MODEL_MD, begin=BEGIN, end=END)
    return 0 if all(math.isfinite(r["omega"]) for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
