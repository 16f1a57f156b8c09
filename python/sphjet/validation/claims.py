"""The seed paper's two claims (Han, Qiang & Liu 2013), tested: K = 10 against K = 100 (the
dam break at its working resolution and the impinging jets), and the paper's artificial-stress
parameters against Monaghan's on a viscous dam break under compression; plus the sealed tank,
a wall asked to hold liquid in tension."""

from __future__ import annotations

import json
import subprocess
import sys
import time
import tomllib
from pathlib import Path

import numpy as np

from .. import Kind, Simulation, SimulationError
from .cases import dam_break, dam_front
from .exact import H_TANK, L_DAM
from .measures import Clock, disorder, settings, threads, time_label
from .stability import PAPER_MODEL

CLAIM_DAM_RES = 40


def claim_k_dam(log=print):
    """K = 10 against K = 100 on the dam break at the scene's resolution (40 across): front
    error (T ≤ 2.5), then on to t = 1 s for stability numbers."""
    out = []
    for K in (10.0, 100.0):
        rec = dam_break(CLAIM_DAM_RES, {"p0_factor": K, **PAPER_MODEL}, t_after=1.0, case=f"dam-break K={K:g}")
        rec["p0_factor"] = K
        out.append(rec)
        log(f"  dam-break K={K:g}: {rec['status']}, {rec['wall_seconds']:.1f} s, mean dt {rec['mean_dt']:.3g} s, K&O error {rec['error']:.3g}")
    return out


JETS_DX = 0.0004
JETS_T_END = 0.01


def claim_k_jets(work_dir: Path, log=print):
    """K = 10 against K = 100 on the impinging-jets scene at dx = 0.4 mm, t_end = 10 ms, run
    through the console script (so the jets diagnostics are computed)."""
    out = []
    for K in (10.0, 100.0):
        d = Path(work_dir) / f"jets-K{K:g}"
        # The full domain with the paper's 30 d outflow, as the claim was first measured (the
        # scene's defaults before issue 20).
        cmd = [sys.executable, "-m", "sphjet.cli", "run", "impinging-jets", "--out", str(d), "--t-end", repr(JETS_T_END),
               "--set", f"dx={JETS_DX!r}", "--set", f"p0_factor={K!r}", "--set", "symmetry=none",
               "--set", "outflow_radius=0.06"]
        t0 = time.perf_counter()
        proc = subprocess.run(cmd, capture_output=True, text=True)
        elapsed = time.perf_counter() - t0
        rec = {"case": "impinging-jets", "p0_factor": K, "dx": JETS_DX, "t_end": JETS_T_END, "returncode": proc.returncode,
               "stderr_tail": proc.stderr[-600:], "threads": threads(), "process_seconds": elapsed}
        try:
            s = json.loads((d / "summary.json").read_text())
            rec.update({k: s.get(k) for k in ("status", "n_particles", "n_steps", "wall_seconds", "particle_steps_per_second", "c0", "time")})
            rec["mean_dt"] = s["time"] / max(s["n_steps"], 1)
            rec["max_density_deviation"] = s["diagnostics"].get("max_density_deviation")
            j = s.get("jets", {})
            rec["sheet_speed_over_jet_speed"] = j.get("sheet_speed_over_jet_speed")
            rec["sheet_normal_angle_to_y_deg"] = j.get("sheet_normal_angle_to_y_deg")
            rec["hasson_peck_max_rel_dev_30deg"] = {f"{r['radius_over_d']:g}d": r["max_rel_dev_hasson_peck_30deg"] for r in j.get("radii", [])}
            rec["outflux_over_inflow"] = {f"{r['radius_over_d']:g}d": r["outflux_over_inflow"] for r in j.get("radii", [])}
            rec["jets_error"] = j.get("error")
        except (OSError, KeyError, ValueError) as e:
            rec["status"] = f"no summary ({type(e).__name__}: {e})"
        out.append(rec)
        log(f"  jets K={K:g}: {rec.get('status')}, {rec.get('wall_seconds')} s, mean dt {rec.get('mean_dt')}")
    return out


# The viscous dam break of claim 2: water made 50 times more viscous than the K&O runs would
# need (η = 0.05 Pa s, laminar viscosity on), so the viscous term matters in the impact.
VISC_ETA = 0.05
VISC_TIMES = [0.2, 0.25, 0.3, 0.35, 0.4]
# (λ1, λ2) of the engine's artificial-stress presets: the seed paper's and Monaghan's (2000).
STRESS_LAMBDAS = {"paper": (0.01, 0.001), "monaghan": (0.2, 0.01)}


def _cubic(q):
    return np.where(q <= 1, 1 - 1.5 * q**2 + 0.75 * q**3, np.where(q <= 2, 0.25 * (2 - q) ** 3, 0.0))


def _cubic_dq(q):
    return np.where(q <= 1, -3 * q + 2.25 * q**2, np.where(q <= 2, -0.75 * (2 - q) ** 2, 0.0))


def stress_to_viscous_ratio(sim, lambdas, eta, chunk=256):
    """On one state, for fluid particles with p > 0: |a_stress| / |a_visc|, the artificial-stress
    acceleration −Σ m_j f_ij^n (R_i + R_j) ∇W_ij against the Morris viscous acceleration, both
    over fluid neighbours only (2-D cubic spline, f_ij = W(r)/W(Δx)). Median and 90th
    percentile for each λ set."""
    f = np.asarray(sim.kind) == Kind.FLUID
    x, v = sim.positions[f], sim.velocities[f]
    rho, p, m = sim.density[f], sim.pressure[f], sim.mass[f]
    h, dx = sim.parameters["h"], sim.parameters["dx"]
    sigma = 10 / (7 * np.pi * h**2)
    w_dx = sigma * _cubic(np.array(dx / h))
    n = len(x)
    a_visc = np.zeros((n, 2))
    a_st = {name: np.zeros((n, 2)) for name in lambdas}
    for s in range(0, n, chunk):
        xi = x[s : s + chunk, None, :]
        xij = xi - x[None, :, :]
        r = np.sqrt(np.sum(xij**2, axis=2))
        q = r / h
        near = (q < 2) & (r > 0)
        gradw = np.where(near, sigma * _cubic_dq(q) / h / np.where(r > 0, r, 1.0), 0.0)[..., None] * xij  # ∇_i W_ij
        vij = v[s : s + chunk, None, :] - v[None, :, :]
        coef = m[None, :] * 2 * eta / (rho[s : s + chunk, None] * rho[None, :]) * np.sum(xij * gradw, axis=2) / (r**2 + 0.01 * h**2)
        a_visc[s : s + chunk] = np.sum(np.where(near, coef, 0.0)[..., None] * vij, axis=1)
        fij = np.where(near, sigma * _cubic(q) / w_dx, 0.0)
        for name, (l1, l2, ns) in lambdas.items():
            ri = np.where(p < 0, -l1 * p / rho**2, l2 * p / rho**2)
            rij = ri[s : s + chunk, None] + ri[None, :]
            a_st[name][s : s + chunk] = -np.sum((m[None, :] * fij**ns * rij)[..., None] * gradw, axis=1)
    pos = p > 0
    out = {"n_compressed": int(pos.sum())}
    nv = np.linalg.norm(a_visc, axis=1)
    for name in lambdas:
        ratio = np.linalg.norm(a_st[name], axis=1)[pos] / np.maximum(nv[pos], 1e-300)
        out[name] = {"median": float(np.median(ratio)), "p90": float(np.percentile(ratio, 90))}
    return out


def claim_stress(log=print):
    """Artificial stress off / paper / Monaghan on the viscous dam break (40 across), velocity
    fields compared by particle id with the run without artificial stress, near the wall impact."""
    res = CLAIM_DAM_RES
    dx = L_DAM / res
    states = {}
    runs = []
    # "control": no artificial stress, CFL 0.2 instead of 0.25 — a change that leaves the model
    # alone, to show how far any small perturbation moves the flow after the impact.
    # "off inviscid" / "monaghan inviscid": the same pair without physical viscosity, to see
    # whether what Monaghan's parameters do depends on the viscous term at all.
    # "λ1 only" / "λ2 only": Monaghan's value for one coefficient, the paper's for the other,
    # to find which one does the damage.
    for preset in ("off", "control", "paper", "monaghan", "monaghan λ1 only", "monaghan λ2 only", "off inviscid", "monaghan inviscid"):
        ov = {"dx": dx, "t_end": VISC_TIMES[-1], "viscosity": VISC_ETA, "terms.laminar_viscosity": True, **PAPER_MODEL}
        if preset == "control":
            ov.update({"terms.artificial_stress.preset": "off", "cfl": 0.2})
        elif preset.endswith("inviscid"):
            ov.update({"viscosity": 0.0, "terms.artificial_stress.preset": preset.split()[0]})
        elif preset == "monaghan λ1 only":
            ov.update({"terms.artificial_stress.preset": "monaghan", "terms.artificial_stress.lambda2": STRESS_LAMBDAS["paper"][1]})
        elif preset == "monaghan λ2 only":
            ov.update({"terms.artificial_stress.preset": "monaghan", "terms.artificial_stress.lambda1": STRESS_LAMBDAS["paper"][0]})
        else:
            ov["terms.artificial_stress.preset"] = preset
        sim = Simulation.from_scene("dam-break-2d", ov)
        clock = Clock()
        snaps = {}
        status, message = "ok", None
        ratio = None
        try:
            for t in VISC_TIMES:
                clock.run(sim, t)
                f = np.asarray(sim.kind) == Kind.FLUID
                order = np.argsort(sim.ids[f])
                snaps[t] = {"v": sim.velocities[f][order], "ids": sim.ids[f][order], "x": sim.positions[f][order]}
                if preset == "off" and abs(t - 0.3) < 1e-9:
                    ratio = stress_to_viscous_ratio(sim, {k: (*lam, 4.0) for k, lam in STRESS_LAMBDAS.items()}, VISC_ETA)
        except (SimulationError, ValueError) as e:
            status, message = "blew up", str(e)
        f = np.asarray(sim.kind) == Kind.FLUID
        st = tomllib.loads(sim.scene_toml)["terms"]["artificial_stress"]
        lam = STRESS_LAMBDAS.get(st["preset"])
        if lam is not None:
            lam = (st.get("lambda1", lam[0]), st.get("lambda2", lam[1]))
        rec = {
            "preset": preset,
            "lambdas": lam,
            "min_pressure_end": float(np.min(sim.pressure[np.asarray(sim.kind) == Kind.FLUID])),
            "p0": sim.parameters["p0"],
            "status": status,
            "message": message,
            "wall_seconds": clock.wall,
            "n_steps": int(sim.n_steps),
            "n_particles": int(sim.n_particles),
            "mean_dt": float(sim.time / max(sim.n_steps, 1)),
            "max_density_deviation": float(np.max(np.abs(sim.density[f] / sim.parameters["rho0"] - 1))),
            "front_x_over_L_end": dam_front(sim, dx),
            "settings": settings(sim),
            "threads": threads(),
        }
        rec.update(disorder(sim.positions[f], dx, None, sim.parameters["h"]))
        if ratio is not None:
            rec["stress_to_viscous_ratio_t0.3"] = ratio
        states[preset] = snaps
        runs.append(rec)
    for rec in runs:
        base = states["off inviscid"] if rec["preset"].endswith("inviscid") else states["off"]
        rec["compared_with"] = "off inviscid" if rec["preset"].endswith("inviscid") else "off"
        diffs = {}
        for t in VISC_TIMES:
            a, b = states[rec["preset"]].get(t), base.get(t)
            if a is None or b is None or not np.array_equal(a["ids"], b["ids"]):
                diffs[time_label(t)] = float("nan")
                continue
            num = np.sqrt(np.mean(np.sum((a["v"] - b["v"]) ** 2, axis=1)))
            den = np.sqrt(np.mean(np.sum(b["v"] ** 2, axis=1)))
            diffs[time_label(t)] = float(num / den)
        rec["rms_velocity_difference_vs_off"] = diffs
        # The impact zone: particles within 2 column widths... of the far wall (x > 3L) at t = 0.3.
        a, b = states[rec["preset"]].get(0.3), base.get(0.3)
        if a is not None and b is not None and np.array_equal(a["ids"], b["ids"]):
            zone = b["x"][:, 0] > 3 * L_DAM
            if zone.any():
                num = np.sqrt(np.mean(np.sum((a["v"][zone] - b["v"][zone]) ** 2, axis=1)))
                den = np.sqrt(np.mean(np.sum(b["v"][zone] ** 2, axis=1)))
                rec["rms_velocity_difference_vs_off_impact_zone_t0.3"] = float(num / den)
        log(f"  viscous dam break, stress {rec['preset']:8s}: {rec['status']}, {rec['wall_seconds']:.1f} s, rms Δv/|v| {diffs}")
    return runs


TANK_RES = 20
TANK_T_END = 2.0


def sealed_tank(log=print):
    """A wall holding liquid in tension: the hydrostatic tank (20 across) closed by a lid at
    the water's top, started at ρ0 and rest. With a fixed volume the static state has mean
    pressure zero, p = ρ0 g (H/2 − y): tension −ρ0 g H/2 under the lid. Run with the walls'
    pressure clamp on (walls only push) and off."""
    out = []
    for clamp in (True, False):
        dx = H_TANK / TANK_RES
        sim = Simulation.from_scene(
            "hydrostatic-2d",
            {"dx": dx, "t_end": TANK_T_END, "domain.min": [-0.1, -0.1], "domain.max": [0.3, 0.3], "wall.0.max": [H_TANK, H_TANK],
             "wall.0.sides": ["-x", "+x", "-y", "+y"], "block.0.initial": "uniform", "walls.clamp_negative_pressure": clamp},
        )
        clock = Clock()
        clock.run(sim, TANK_T_END)
        f = np.asarray(sim.kind) == Kind.FLUID
        x, p = sim.positions[f], sim.pressure[f]
        g, rho0 = abs(sim.parameters["gravity"][1]), sim.parameters["rho0"]
        top = x[:, 1] > H_TANK - dx
        bottom = x[:, 1] < dx
        ex = rho0 * g * (H_TANK / 2 - x[:, 1])
        rec = {
            "clamp_negative_pressure": clamp,
            "wall_seconds": clock.wall,
            "top_row_pressure": float(p[top].mean()),
            "top_row_pressure_exact": float(ex[top].mean()),
            "bottom_row_pressure": float(p[bottom].mean()),
            "bottom_row_pressure_exact": float(ex[bottom].mean()),
            "pressure_rms_error_over_rho0_g_H": float(np.sqrt(np.mean((p - ex) ** 2)) / (rho0 * g * H_TANK)),
            "top_particle_y": float(x[:, 1].max()),
            "initial_top_particle_y": H_TANK - dx / 2,
        }
        out.append(rec)
        log(f"  sealed tank, clamp {clamp}: top-row p {rec['top_row_pressure']:.0f} Pa (exact {rec['top_row_pressure_exact']:.0f})")
    return out


def run_claims(work_dir, log=print):
    """Every claim run; the jets runs write their output folders under work_dir."""
    log("claim 1: K = 10 against K = 100")
    k_dam = claim_k_dam(log)
    k_jets = claim_k_jets(work_dir, log)
    log("claim 2: artificial stress, the paper's parameters against Monaghan's")
    stress = claim_stress(log)
    log("a wall holding liquid in tension")
    tank = sealed_tank(log)
    return {"k_dam_break": k_dam, "k_jets": k_jets, "stress_viscous_dam_break": stress, "sealed_tank": tank}

