"""Impinging jets: nozzle injection, outflow accounting, sheet diagnostics on synthetic data
with known answers, and a short low-resolution run of the scene."""

import json
import math
from pathlib import Path

import numpy as np
import pytest

import sphjet
from sphjet.analysis import jets

THETA = math.radians(30)
COARSE = {"dx": 0.0005}


def test_hasson_peck_values_and_mass_conservation():
    # physics.md §5: h r / R_j² = 6.964 at 0, 0.125 at 90°, 0.0359 at 180° for 2θ = 60°.
    np.testing.assert_allclose(jets.hasson_peck([0, math.pi / 2, math.pi], THETA), [6.964, 0.125, 0.0359], atol=5e-4)
    phi = np.linspace(-math.pi, math.pi, 200001)
    assert np.trapezoid(jets.hasson_peck(phi, THETA), phi) == pytest.approx(2 * math.pi, rel=1e-6)
    # h r/R_j² = 1 at |φ| = 41.7°.
    assert jets.hasson_peck(math.radians(41.7), THETA) == pytest.approx(1.0, abs=0.01)


def test_ibrahim_przekwas_beta_and_normalisation():
    assert jets.ibrahim_przekwas_beta(THETA) == pytest.approx(7.967, abs=2e-3)
    phi = np.linspace(-math.pi, math.pi, 200001)
    assert np.trapezoid(jets.ibrahim_przekwas(phi, THETA), phi) == pytest.approx(2 * math.pi, rel=1e-4)


def test_momentum_balance_angle():
    assert jets.momentum_balance_angle(1, 1, THETA, 1, 1, THETA) == 0.0
    # Only jet 1 (from +y side travelling at −30°): the sheet follows it.
    assert jets.momentum_balance_angle(1, 1, THETA, 0, 1, THETA) == pytest.approx(THETA)


def _synthetic_crossings(n, radius, rng, tilt=0.0):
    """Crossings whose azimuth follows Hasson & Peck, in a plane tilted by `tilt` about z."""
    phi = []
    fmax = jets.hasson_peck(0.0, THETA)
    while len(phi) < n:
        p = rng.uniform(-math.pi, math.pi, 4 * n)
        keep = rng.uniform(0, fmax, 4 * n) < jets.hasson_peck(p, THETA)
        phi.extend(p[keep].tolist())
    phi = np.array(phi[:n])
    e1 = np.array([math.cos(tilt), math.sin(tilt), 0.0])
    e2 = np.array([0.0, 0.0, -1.0])  # normal × e1 for normal (−sin, cos, 0)
    pts = radius * (np.cos(phi)[:, None] * e1 + np.sin(phi)[:, None] * e2)
    rows = np.zeros((n, len(jets.CROSSING_COLUMNS)))
    rows[:, 0] = rng.uniform(0, 1, n)
    rows[:, 1] = radius
    rows[:, 2:5] = pts
    rows[:, 5:8] = 4.7 * pts / radius
    rows[:, 8] = 1e-7
    rows[:, 9] = 1
    return rows, phi


def test_azimuthal_distribution_recovers_hasson_peck():
    rng = np.random.default_rng(1)
    rows, _ = _synthetic_crossings(200_000, 0.01, rng)
    plane = jets.fit_plane(rows[:, 2:5], centre=np.zeros(3))
    phi, dist = jets.azimuthal_distribution(rows, plane, 0.01, bins=36)
    hp = jets.hasson_peck(phi, THETA)
    close = np.abs(phi) <= math.radians(30)
    # Bin averages of a peaked curve and counting noise: a few per cent near the peak.
    assert np.max(np.abs(dist[close] / hp[close] - 1)) < 0.05
    assert np.sum(dist) * (2 * math.pi / 36) == pytest.approx(2 * math.pi)
    assert jets.mass_flux(rows, 0.01, 0.0, 1.0) == pytest.approx(200_000 * 1e-7)
    assert jets.sheet_speed(rows, 0.005, 0.02) == pytest.approx(4.7)


def test_velocity_azimuth_removes_a_near_field_origin_offset():
    # Particles that leave in Hasson & Peck directions on straight paths from a point 1 mm
    # upstream of the origin (x = −1 mm): by crossing position the distribution seen at 6 mm
    # is distorted (the centre is depleted: paths near φ = 0 are seen at larger angles' bins);
    # by crossing velocity it is the far-field one at any radius.
    rng = np.random.default_rng(4)
    n, r = 200_000, 0.006
    _, phi = _synthetic_crossings(n, 1.0, rng)
    u = np.stack([np.cos(phi), np.zeros(n), -np.sin(phi)], axis=1)
    o = np.array([-0.001, 0.0, 0.0])
    # Distance s along u from o to the sphere |o + s u| = r.
    b = u @ o
    s = -b + np.sqrt(b * b - (o @ o - r * r))
    rows = np.zeros((n, len(jets.CROSSING_COLUMNS)))
    rows[:, 0] = rng.uniform(0, 1, n)
    rows[:, 1] = r
    rows[:, 2:5] = o + s[:, None] * u
    rows[:, 5:8] = 4.7 * u
    rows[:, 8] = 1e-7
    rows[:, 9] = 1
    plane = jets.fit_plane(rows[:, 2:5], centre=np.zeros(3))
    centres, by_pos = jets.azimuthal_distribution(rows, plane, r, bins=36)
    _, by_vel = jets.azimuthal_distribution(rows, plane, r, bins=36, by="velocity")
    hp = jets.bin_average(lambda p: jets.hasson_peck(p, THETA), centres)
    close = np.abs(centres) <= math.radians(30)
    assert np.max(np.abs(by_vel[close] / hp[close] - 1)) < 0.03
    centre_bins = np.abs(centres) < math.radians(10)
    assert np.all(by_pos[centre_bins] / hp[centre_bins] - 1 < -0.1), by_pos[centre_bins] / hp[centre_bins]
    with pytest.raises(ValueError, match="by: expected"):
        jets.azimuthal_distribution(rows, plane, r, by="speed")


def test_fit_plane_finds_a_tilted_sheet():
    rng = np.random.default_rng(2)
    tilt = math.radians(7)
    rows, _ = _synthetic_crossings(20_000, 0.01, rng, tilt=tilt)
    pts = rows[:, 2:5] * rng.uniform(0.3, 1.0, (len(rows), 1))
    normal = np.array([-math.sin(tilt), math.cos(tilt), 0.0])
    pts += rng.normal(0, 1e-5, (len(pts), 1)) * normal  # thickness noise
    plane = jets.fit_plane(pts, centre=np.zeros(3))
    assert plane.normal_angle_to(normal) < 0.05
    assert math.degrees(math.atan2(-plane.normal[0], plane.normal[1])) == pytest.approx(7.0, abs=0.05)


def test_spray_angle_of_a_uniform_fan():
    rng = np.random.default_rng(3)
    a = math.radians(50)
    phi = rng.uniform(-a, a, 100_000)
    assert math.degrees(jets.containing_angle(phi, np.ones_like(phi), 0.9)) == pytest.approx(45.0, abs=0.3)


def test_thickness_of_a_uniform_disk_sheet():
    # A sheet of thickness 0.5 mm filling r in [2, 10] mm: h = Σ m/ρ0 / (r Δr Δφ) = 0.5 mm.
    rng = np.random.default_rng(4)
    n = 400_000
    r = np.sqrt(rng.uniform(0.002**2, 0.01**2, n))
    phi = rng.uniform(-math.pi, math.pi, n)
    y = rng.uniform(-0.25e-3, 0.25e-3, n)
    pts = np.column_stack([r * np.cos(phi), y, r * np.sin(phi)])
    volume = math.pi * (0.01**2 - 0.002**2) * 0.5e-3
    masses = np.full(n, 1000.0 * volume / n)
    plane = jets.fit_plane(pts, centre=np.zeros(3))
    h = jets.thickness(pts, masses, 1000.0, plane, np.linspace(0.003, 0.009, 7), np.linspace(-math.pi, math.pi, 9))
    np.testing.assert_allclose(h, 0.5e-3, rtol=0.05)


def test_nozzle_injects_its_mass_flux_and_particle_rate():
    # The full domain: both nozzles, whole.
    sim = sphjet.Simulation.from_scene("impinging-jets", {**COARSE, "outflow.radius": 0.05, "symmetry": "none"})
    noz = sim.nozzles()
    assert len(noz) == 2
    for n in noz:
        # Masses are set so the lattice delivers exactly ρ0 V π d²/4.
        assert n["mass_flux"] == pytest.approx(998.2 * 4.7 * math.pi * 0.002**2 / 4, rel=1e-12)
    sim.run(t_end=0.002)
    for n in sim.nozzles():
        # One particle per column for every dx of travel; a column releases within one step of
        # its crossing, so the count is within one layer of V t / dx.
        layers = n["released"] / n["columns"]
        assert abs(layers - 4.7 * sim.time / COARSE["dx"]) <= 1.0
        rate = n["released"] * n["particle_mass"] / sim.time
        assert rate == pytest.approx(n["mass_flux"], rel=2 * COARSE["dx"] / (4.7 * sim.time))


def test_outflow_accounting_balances_exactly():
    # A small region of interest (12 mm; the nozzles sit 10 mm out) so the sheet leaves it by 5 ms.
    # The full domain, where the particle counts are the simulated ones (a quarter reports the
    # full flow's fluxes; tests/test_symmetry.py).
    sim = sphjet.Simulation.from_scene("impinging-jets", {**COARSE, "outflow.radius": 0.012, "symmetry": "none"})
    sim.run(t_end=0.006)
    d = sim.diagnostics()
    assert d["particles_out"] > 100
    assert d["particles_initial"] + d["particles_in"] - d["particles_out"] == d["n_fluid"]
    assert d["mass_initial"] + d["mass_in"] - d["mass_out"] == pytest.approx(d["mass_held"], rel=1e-12)
    r = np.linalg.norm(sim.positions[sim.kind == sphjet.Kind.FLUID], axis=1)
    assert r.max() <= 0.012


def test_short_low_resolution_run_of_the_scene(run_cli, tmp_path):
    out = tmp_path / "jets"
    r = run_cli("run", "impinging-jets", "--out", str(out), "--set", "dx=0.0005", "--t-end", "0.005")
    assert r.returncode == 0, r.stderr
    summary = json.loads((out / "summary.json").read_text())
    j = summary["jets"]
    # Equal jets: the sheet is the x-z plane.
    assert j["sheet_normal_angle_to_y_deg"] < 2.0
    assert 0.8 < j["sheet_speed_over_jet_speed"] < 1.2
    assert (out / "views.png").stat().st_size > 10_000
    # The animation: one GIF frame per output frame, at most 40.
    from PIL import Image

    with Image.open(out / "views.gif") as gif:
        assert gif.n_frames == min(40, summary["frames"])
    assert "sphjet: jets: sheet normal" in r.stderr
    # The spray: drops per frame in drops.npy, the intact sheet's breakup length in summary.json.
    spray = summary["spray"]
    assert "error" not in spray, spray
    rows = np.load(out / "drops.npy")
    assert rows.shape[1] == len(spray["columns"]) == 12
    intact = rows[:, spray["columns"].index("intact")] == 1
    times = np.unique(rows[:, 0])
    assert np.all(np.isin(rows[intact, 0], times)) and intact.sum() == len(times)
    # The intact sheet holds most of the post-impingement liquid and reaches beyond the
    # impingement region; every drop's volume is a sum of particle volumes (about dx³ each).
    for t in times:
        here = rows[:, 0] == t
        assert rows[here & intact, 2][0] >= 0.5 * rows[here, 2].sum()
    assert 0 < spray["breakup_length"]["mean"] < 0.05
    assert abs(rows[:, 2] / rows[:, 1] / 0.0005**3 - 1).max() < 0.2
    assert np.all(rows[:, spray["columns"].index("elongation")] >= 1.0)
    # The sheet's edge downstream (φ = ±5°) reaches beyond the impingement region and no
    # farther than the breakup length; spray.png is drawn.
    edge = dict(zip(spray["edge"]["phi_deg"], spray["edge"]["radius_mean"]))
    assert 0.002 < edge[5.0] <= spray["breakup_length"]["mean"] * (1 + 1e-9)
    assert spray["ligaments"]["per_frame"] >= 0
    # With enough resolved drops, both fits and the speed by size class.
    fitted = "rosin_rammler" in spray["drops"]
    assert fitted == ("gamma" in spray["drops"]) == ("by_size" in spray["drops"])
    if fitted:
        assert sum(c["count"] for c in spray["drops"]["by_size"]) == spray["drops"]["count"]
    assert (out / "spray.png").stat().st_size > 10_000 and spray["picture"] == "spray.png"


@pytest.mark.slow
def test_closed_rim_jets_report_their_sheet_against_taylor(run_cli, tmp_path):
    # A coarse, short run with surface tension (R_j/Δx = 2.5): the measures exist and carry
    # the scene's Weber number; their values are docs/reports/spray.md's business (finer, longer runs).
    out = tmp_path / "rim"
    r = run_cli("run", "closed-rim-jets", "--out", str(out), "--set", "dx=0.0004", "--set", "weber=6", "--t-end", "0.03")
    assert r.returncode == 0, r.stderr
    summary = json.loads((out / "summary.json").read_text())
    c = summary["closed_sheet"]
    assert c["weber"] == 6.0 and c["jet_radius_over_dx"] == pytest.approx(2.5)
    assert c["half_angle_deg"] == pytest.approx(30.0, abs=1e-4)  # from the nozzles' directions
    assert c["taylor_closure_over_Rj"] == pytest.approx(6 * 0.125 / (2 * (1 - math.cos(math.radians(30))) ** 2))
    assert len(c["phi_deg"]) == len(c["edge_over_Rj"]) == len(c["taylor_over_Rj"]) == 18
    assert c["frames"] == len(c["closure_per_frame"]) > 0
    # The first link's width: its widest in-plane extent, at least the jets' own diameter
    # (2 R_j, less the half spacing at each edge) where the sheet closed.
    width = c["link_width_over_Rj"]
    if c["closure_over_Rj"]["frames_closed"]:
        assert width["mean"] >= 2 - 1 / c["jet_radius_over_dx"] and width["std"] >= 0
    else:
        assert width["mean"] is None
    # V = sqrt(We σ / (ρ0 R_j)) on every nozzle.
    v = math.sqrt(6 * 0.0728 / (998.2 * 0.001))
    assert all(n["speed"] == pytest.approx(v, rel=1e-12) for n in summary["nozzles"])
    assert "error" not in summary["spray"] and (out / "spray.png").exists()


def test_post_processing_reads_each_frame_once(tmp_path, monkeypatch):
    # The sheet, the spray, the closed sheet (a scene with a Weber number), the views and the
    # animation all take the frames read once by sphjet.post.
    import meshio

    reads = []
    real = meshio.read
    monkeypatch.setattr(meshio, "read", lambda path, *a, **k: reads.append(Path(path).name) or real(path, *a, **k))
    sim = sphjet.Simulation.from_scene("closed-rim-jets", {"dx": 0.0004, "weber": 6})
    sim.run(t_end=0.006, out=tmp_path / "rim")
    summary = json.loads((tmp_path / "rim" / "summary.json").read_text())
    assert {"jets", "spray", "closed_sheet"} <= set(summary) and (tmp_path / "rim" / "views.gif").exists()
    frames = sorted(p.name for p in (tmp_path / "rim" / "frames").iterdir())
    assert len(frames) == summary["frames"] > 2
    assert sorted(reads) == frames


@pytest.mark.slow
def test_unequal_jets_sheet_follows_momentum_balance(run_cli, tmp_path):
    # Jet speeds 4.7 and 3.3 m/s: momentum balance turns the sheet by about 11° toward the
    # weaker jet's side; the fitted sheet plane (its geometry) must follow within 3°.
    out = tmp_path / "uneq"
    r = run_cli("run", "impinging-jets", "--out", str(out), "--set", "dx=0.0004", "--t-end", "0.008",
                "--set", "nozzle.0.speed=4.7", "--set", "nozzle.1.speed=3.3", "--set", "symmetry=z")
    assert r.returncode == 0, r.stderr
    j = json.loads((out / "summary.json").read_text())["jets"]
    assert abs(j["momentum_direction_deg"]) > 10
    assert j["sheet_direction_error_deg"] < 3.0
    assert (out / "scene.toml").exists()
