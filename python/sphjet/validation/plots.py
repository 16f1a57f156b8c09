"""Figures of ``sphjet validate`` (matplotlib, Agg backend): speed against error per case, and
the pictures behind each case's numbers. Every function writes PNGs under ``out`` and returns
their file names. matplotlib is imported only when a figure is drawn (``sphjet.plots._pyplot``
defers it), so the runs themselves do not need it."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..plots import _pyplot, _save
from .claims import VISC_ETA
from .exact import H_TANK, L_CH, L_DAM, POWER_LAW, U_MAX, V0_COUETTE, couette_series, poiseuille_series, power_law_clamped, power_law_exact
from .references import dam_references
from .stability import STABILITY_SCENES


def speed_error(name, recs, summary, path):
    """Log-log wall time against error, one point per run (primary error), labelled with the
    resolution; the case's other error measures as open markers; the bound as a dashed line."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 4.8), constrained_layout=True)
    w = np.array([r["wall_seconds"] for r in recs])
    e = np.array([r["error"] for r in recs])
    ax.loglog(w, e, "o-", color="C0", lw=1.5, ms=7, label=f"{recs[0]['error_name']}")
    for r in recs:
        ax.annotate(f"{r['resolution']}", (r["wall_seconds"], r["error"]), textcoords="offset points", xytext=(5, 5), fontsize=8)
    markers = "s^vD<>ph"
    keys = [k for k in recs[0]["errors"] if not all(r["errors"].get(k) == r["error"] for r in recs)]
    for i, key in enumerate(keys):
        ek = np.array([r["errors"].get(key, np.nan) for r in recs])
        if np.all(ek > 0):
            ax.loglog(w, ek, markers[i % len(markers)] + ":", mfc="none", color=f"C{(i + 1) % 10}", lw=0.8, label=key)
    ax.axhline(summary["bound"], ls="--", color="gray", lw=1, label=f"bound {summary['bound']:g} (finest)")
    ax.set_xlabel(f"wall time (s), {recs[0]['threads']} threads")
    ax.set_ylabel("error")
    ax.set_title(f"{name}: speed against error (order {summary['order']:+.2f})", fontsize=10)
    ax.legend(fontsize=7, loc="best")
    ax.grid(True, which="both", alpha=0.3)
    _save(fig, path)
    plt.close(fig)


def channel_profiles(name, recs, exact, path, scale):
    plt = _pyplot()
    r = recs[-1]
    fig, ax = plt.subplots(figsize=(6.4, 4.8), constrained_layout=True)
    yy = np.linspace(0, L_CH, 201)
    for i, (label, prof) in enumerate(r["profiles"].items()):
        ax.plot(exact(yy, prof["t"]) / scale, yy / L_CH, "-", color=f"C{i}", lw=1)
        ax.plot(np.array(prof["u"]) / scale, np.array(prof["y"]) / L_CH, "o", ms=3, color=f"C{i}", label=f"{label}: L2 {r['errors'][label]:.2e}")
    ax.set_xlabel("u / u_scale")
    ax.set_ylabel("y / L")
    ax.set_title(f"{name}, {r['resolution']} across: row means (dots) against the series (lines)", fontsize=9)
    ax.legend(fontsize=7)
    _save(fig, path)
    plt.close(fig)


def tg_decay(recs, path):
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 4.8), constrained_layout=True)
    t = np.array(recs[-1]["ke_history"]["t"])
    ax.semilogy(t, recs[-1]["ke_history"]["exact"], "k-", lw=2, label="exact exp(2bt)")
    for i, r in enumerate(recs):
        ax.semilogy(r["ke_history"]["t"], r["ke_history"]["ke_over_ke0"], "o-", ms=3, color=f"C{i}", label=f"{r['resolution']}² particles")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("KE / KE0")
    ax.set_title("Taylor-Green, Re = 100: kinetic energy", fontsize=10)
    ax.legend(fontsize=8)
    ax.grid(True, which="both", alpha=0.3)
    _save(fig, path)
    plt.close(fig)


def hydrostatic_plots(recs, path_profile, path_field):
    plt = _pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.6), constrained_layout=True)
    ax = axes[0]
    yy = np.linspace(0, H_TANK, 50)
    ax.plot(1000 * 9.81 * (H_TANK - yy), yy, "k-", lw=2, label="ρ0 g (H − y)")
    for i, r in enumerate(recs):
        ax.plot(r["pressure_rows"]["p"], r["pressure_rows"]["y"], ".", ms=3, color=f"C{i}", label=f"{r['resolution']} across (row means)")
    ax.set_xlabel("p (Pa)")
    ax.set_ylabel("y (m)")
    ax.legend(fontsize=7)
    ax.set_title("pressure at t = 1 s", fontsize=10)
    ax = axes[1]
    for i, r in enumerate(recs):
        ax.semilogy(r["history"]["t"], r["history"]["pressure_rms"], "o-", ms=3, color=f"C{i}", label=f"{r['resolution']}: pressure RMS / ρ0gH")
        ax.semilogy(r["history"]["t"], r["history"]["max_speed_over_sqrt_gH"], "x:", ms=4, color=f"C{i}", label=f"{r['resolution']}: max|v| / sqrt(gH)")
    ax.axhline(0.01, ls="--", color="gray", lw=1)
    ax.set_xlabel("t (s)")
    ax.set_title("settling: pressure error and spurious speed", fontsize=10)
    ax.legend(fontsize=6, ncol=2)
    _save(fig, path_profile)
    plt.close(fig)
    r = recs[-1]
    fig, ax = plt.subplots(figsize=(6.4, 5.4), constrained_layout=True)
    e = np.array(r["field"]["p_error_over_rho0_g_H"])
    sc = ax.scatter(r["field"]["x"], r["field"]["y"], c=e, s=max(2.0, 1200.0 / r["resolution"] ** 1.3), cmap="RdBu_r", vmin=-0.05, vmax=0.05, linewidths=0)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    fig.colorbar(sc, ax=ax, label="(p − ρ0 g (H − y)) / (ρ0 g H)")
    ax.set_title(f"hydrostatic tank, {r['resolution']} across, t = 1 s: pressure error per particle", fontsize=9)
    _save(fig, path_field)
    plt.close(fig)


def dam_front_figure(recs, refs, path, title="dam break: surge front"):
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 4.8), constrained_layout=True)
    for i, r in enumerate(recs):
        lab = r.get("label") or f"{r['resolution']} across"
        ax.plot(r["front"]["T"], r["front"]["x_over_L"], "-", color=f"C{i}", lw=1.2, label=f"sphjet, {lab}")
    for (key, ref), m in zip(refs.items(), "os^"):
        ax.plot(ref["T"], ref["x"], m, mfc="none", color="k", ms=6, label=key)
    ax.axvline(2.5, ls="--", color="gray", lw=1)
    ax.axhline(4.0, ls=":", color="gray", lw=1)
    ax.text(0.1, 4.02, "far wall", fontsize=7, color="gray")
    ax.set_xlim(0, 3.2)
    ax.set_ylim(0.9, 4.3)
    ax.set_xlabel("T = t sqrt(2g/L)")
    ax.set_ylabel("x / L")
    ax.set_title(title, fontsize=10)
    ax.legend(fontsize=7)
    ax.grid(True, alpha=0.3)
    _save(fig, path)
    plt.close(fig)


def power_law_profile(name, recs, path):
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 4.8), constrained_layout=True)
    n, k = recs[-1]["flow_index"], recs[-1]["consistency"]
    yy = np.linspace(0, L_CH, 401)
    lim = POWER_LAW[n]
    ax.plot(power_law_exact(yy, n, k) * 1e6, yy / L_CH, "k-", lw=2, label="power law (analytic)")
    ax.plot(power_law_clamped(yy, n, k, lim["viscosity_min"], lim["viscosity_max"]) * 1e6, yy / L_CH, "k--", lw=1, label="clamped model (analytic)")
    for i, r in enumerate(recs):
        ax.plot(np.array(r["profile"]["u"]) * 1e6, np.array(r["profile"]["y"]) / L_CH, "o", ms=3, color=f"C{i}", label=f"{r['resolution']} across: L2 {r['error']:.2e}")
    ax.set_xlabel("u (µm/s)")
    ax.set_ylabel("y / L")
    ax.set_title(f"{name}: steady profile (row means), k = {k:.4g} Pa s^n", fontsize=9)
    ax.legend(fontsize=7)
    _save(fig, path)
    plt.close(fig)


def case_plots(name, recs, summary, out):
    out = Path(out)
    files = []
    p = out / f"{name}-speed-error.png"
    speed_error(name, recs, summary, p)
    files.append(p.name)
    if name == "poiseuille":
        p = out / "poiseuille-profiles.png"
        channel_profiles(name, recs, poiseuille_series, p, U_MAX)
        files.append(p.name)
    elif name == "couette":
        p = out / "couette-profiles.png"
        channel_profiles(name, recs, couette_series, p, V0_COUETTE)
        files.append(p.name)
    elif name == "taylor-green":
        p = out / "taylor-green-ke.png"
        tg_decay(recs, p)
        files.append(p.name)
    elif name == "hydrostatic":
        p1, p2 = out / "hydrostatic-pressure.png", out / "hydrostatic-error-field.png"
        hydrostatic_plots(recs, p1, p2)
        files += [p1.name, p2.name]
    elif name == "dam-break":
        p = out / "dam-break-front.png"
        dam_front_figure(recs, dam_references(), p)
        files.append(p.name)
    elif name.startswith("power-law"):
        p = out / f"{name}-profile.png"
        power_law_profile(name, recs, p)
        files.append(p.name)
    return files


def stability_plots(stability, claims, out):
    """Disorder against time for every stability run (one panel per scene, red = blew up),
    the K = 10 / 100 dam-break fronts, and the viscous dam break's velocity differences."""
    plt = _pyplot()
    out = Path(out)
    files = []
    scenes = [s for s in STABILITY_SCENES if any(r["scene"] == s for r in stability)]
    fig, axes = plt.subplots(2, len(scenes), figsize=(5 * len(scenes), 7.5), constrained_layout=True, squeeze=False)
    for j, scene in enumerate(scenes):
        for r in (r for r in stability if r["scene"] == scene):
            h = r["history"]
            col = "C3" if r["status"] != "survived" or (r.get("fragment_time") is not None) else "C0"
            lw = 2.2 if r["label"] in ("scene defaults", "paper preset") else 0.8
            ls = "--" if r["label"] == "paper preset" else "-"
            axes[0, j].plot(h["t"], h["nn_cv"], ls, color=col, lw=lw, alpha=0.8)
            axes[1, j].semilogy(h["t"], h["density_noise_max"], ls, color=col, lw=lw, alpha=0.8)
        axes[0, j].set_title(f"{scene}: disorder (CV of NN distance)", fontsize=9)
        axes[1, j].set_title(f"{scene}: max |ρ/ρ0 − 1|", fontsize=9)
        axes[1, j].set_xlabel("t (s)")
    axes[0, 0].plot([], [], "C0-", label="survived")
    axes[0, 0].plot([], [], "C3-", label="blew up / fragmented")
    axes[0, 0].plot([], [], "k-", lw=2.2, label="scene defaults")
    axes[0, 0].plot([], [], "k--", lw=2.2, label="paper preset")
    axes[0, 0].legend(fontsize=7)
    p = out / "stability-histories.png"
    _save(fig, p)
    plt.close(fig)
    files.append(p.name)
    if claims:
        recs = claims["k_dam_break"]
        for r in recs:
            r["label"] = f"K = {r['p0_factor']:g}, {r['resolution']} across"
        p = out / "claim-k-dam-front.png"
        dam_front_figure(recs, dam_references(), p, title="dam break front: K = 10 against K = 100")
        files.append(p.name)
        fig, ax = plt.subplots(figsize=(6.4, 4.8), constrained_layout=True)
        for i, r in enumerate(claims["stress_viscous_dam_break"]):
            if r["preset"] == r.get("compared_with", "off"):
                continue
            d = r["rms_velocity_difference_vs_off"]
            ts = [float(k.split("=")[1]) for k in d]
            ax.semilogy(ts, list(d.values()), "o-", color=f"C{i}", label=f"{r['preset']} vs {r.get('compared_with', 'off')}")
        ax.set_xlabel("t (s)")
        ax.set_ylabel("RMS |v − v_off| / RMS |v_off|")
        ax.set_title(f"viscous dam break (η = {VISC_ETA} Pa s): artificial stress against none", fontsize=9)
        ax.axvline(2.5 / math.sqrt(2 * 9.81 / L_DAM), ls=":", color="gray")
        ax.legend(fontsize=8)
        ax.grid(True, alpha=0.3)
        p = out / "claim-stress-velocity.png"
        _save(fig, p)
        plt.close(fig)
        files.append(p.name)
    return files
