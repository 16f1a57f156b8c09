"""Symmetry planes from Python and the command line: the jets as a quarter against the full
domain, the run folder's full-flow outputs, and unfolding frames."""

import json

import meshio
import numpy as np
import pytest
import sphjet
from sphjet.io import read_frames, symmetry_planes, unfold_frame

SHORT = ["--set", "dx=0.0005", "--t-end", "0.006"]


def _summary(out):
    return json.loads((out / "summary.json").read_text())


@pytest.fixture(scope="module")
def jets_full_and_quarter(tmp_path_factory):
    """The coarse jets to 6 ms in full and as the yz quarter (about 5 s each)."""
    base = tmp_path_factory.mktemp("sym")
    outs = {}
    for sym in ("none", "yz"):
        out = base / sym
        sim = sphjet.Simulation("impinging-jets", overrides={"dx": 0.0005, "t_end": 0.006, "symmetry": sym})
        sim.run(out=str(out))
        outs[sym] = out
    return outs


@pytest.mark.slow
def test_the_quarter_reports_the_full_flow(jets_full_and_quarter):
    full, quarter = (_summary(jets_full_and_quarter[k]) for k in ("none", "yz"))
    assert quarter["symmetry"] == [{"axis": "y", "position": 0.0}, {"axis": "z", "position": 0.0}]
    assert full["symmetry"] == []
    # A quarter of the particles, the full flow's sums.
    assert quarter["n_particles"] * 4 == full["n_particles"]
    dq, df = quarter["diagnostics"], full["diagnostics"]
    assert dq["symmetry_copies"] == 4.0
    assert dq["mass_held"] == pytest.approx(df["mass_held"], rel=1e-12)
    assert dq["kinetic_energy"] == pytest.approx(df["kinetic_energy"], rel=1e-9)
    assert dq["mass_balance"]["particles_in"] == df["mass_balance"]["particles_in"]
    # Momentum normal to the planes cancels in the full flow.
    assert dq["momentum"][1] == 0.0 and dq["momentum"][2] == 0.0
    assert dq["momentum"][0] == pytest.approx(df["momentum"][0], rel=1e-9)
    # Both nozzles are listed with their whole flux; the quarter simulates half of one.
    assert [n["mass_flux"] for n in quarter["nozzles"]] == pytest.approx([n["mass_flux"] for n in full["nozzles"]])
    simulated = [n["mass_flux_simulated"] for n in quarter["nozzles"]]
    assert simulated[0] == pytest.approx(full["nozzles"][0]["mass_flux"] / 2, rel=1e-12) and simulated[1] == 0.0


@pytest.mark.slow
def test_the_quarter_gives_the_full_runs_jets_diagnostics(jets_full_and_quarter):
    # Over a short run the two agree to round-off, so every diagnostic agrees closely.
    full, quarter = (_summary(jets_full_and_quarter[k]) for k in ("none", "yz"))
    jf, jq = full["jets"], quarter["jets"]
    assert jq["sheet_speed_over_jet_speed"] == pytest.approx(jf["sheet_speed_over_jet_speed"], rel=1e-6)
    assert jq["sheet_normal_angle_to_y_deg"] == pytest.approx(jf["sheet_normal_angle_to_y_deg"], abs=1e-6)
    for ef, eq in zip(jf["radii"], jq["radii"]):
        assert eq["outflux_over_inflow"] == pytest.approx(ef["outflux_over_inflow"], rel=1e-9)
        np.testing.assert_allclose(eq["h_r_over_Rj2"], ef["h_r_over_Rj2"], rtol=1e-9, atol=1e-12)
    # crossings.npy holds every crossing with its three images.
    cf = np.load(jets_full_and_quarter["none"] / "crossings.npy")
    cq = np.load(jets_full_and_quarter["yz"] / "crossings.npy")
    assert len(cq) == len(cf) > 0
    # The spray sees the unfolded sheet: one intact sheet, the same breakup length.
    assert quarter["spray"]["breakup_length"]["mean"] == pytest.approx(full["spray"]["breakup_length"]["mean"], rel=1e-6)


@pytest.mark.slow
def test_frames_hold_the_part_and_read_back_unfolded(jets_full_and_quarter):
    out = jets_full_and_quarter["yz"]
    assert symmetry_planes(out) == [(1, 0.0), (2, 0.0)]
    raw = [m for _, m in read_frames(out, unfold=False)][-1]
    full = [m for _, m in read_frames(out)][-1]
    assert len(full.points) == 4 * len(raw.points)
    fluid = np.asarray(raw.point_data["kind"]).ravel() == sphjet.Kind.FLUID
    assert np.all(raw.points[fluid, 1] > 0) and np.all(raw.points[fluid, 2] > 0)
    ref = [m for _, m in read_frames(jets_full_and_quarter["none"])][-1]
    assert len(full.points) == len(ref.points)


def test_unfold_frame_mirrors_points_and_vectors():
    points = np.array([[1.0, 2.0, 3.0], [0.5, 0.0, 1.0]])
    vel = np.array([[1.0, -2.0, 3.0], [4.0, 5.0, 6.0]])
    mesh = meshio.Mesh(points, [("vertex", np.arange(2).reshape(-1, 1))], point_data={"velocity": vel, "mass": np.array([1.0, 2.0])})
    out = unfold_frame(mesh, [(1, 0.0)])
    # The second point is on the plane y = 0: its own image, not doubled.
    np.testing.assert_array_equal(out.points, [[1, 2, 3], [0.5, 0, 1], [1, -2, 3]])
    np.testing.assert_array_equal(out.point_data["velocity"], [[1, -2, 3], [4, 5, 6], [1, 2, 3]])
    np.testing.assert_array_equal(out.point_data["mass"], [1, 2, 1])
    two = unfold_frame(mesh, [(1, 0.0), (0, 2.0)])
    assert len(two.points) == 6
    np.testing.assert_array_equal(two.points[-1], [3.0, -2.0, 3.0])
    assert unfold_frame(mesh, []) is mesh


def test_bad_symmetry_is_one_line_naming_the_key():
    with pytest.raises(ValueError, match=r"^symmetry: expected"):
        sphjet.Simulation("impinging-jets", overrides={"symmetry": "w"})
    with pytest.raises(ValueError, match=r"^symmetry\.0\.position: expected a face of the domain"):
        sphjet.Simulation("dam-break-2d", overrides={"symmetry": [{"axis": "x", "position": 0.3}]})
