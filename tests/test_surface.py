"""The liquid's surface (sphjet.surface, the extra sphjet[surface], which the test extra
installs): the accuracy the issue asks of a sphere of particles, the units handed to
pysplashsurf, the run folder's files, the `sphjet surface` command, and one clear error for
each bad input."""

import json
import math
import shutil
import xml.etree.ElementTree as ET

import meshio
import numpy as np
import pytest
from test_package import _python

import sphjet
from sphjet import surface

JETS = {"dx": 0.0005, "t_end": 0.005, "output.surface": True}


def lattice_sphere(radius_over_dx, dx):
    """The points of a cubic lattice of spacing dx within radius_over_dx * dx of the origin."""
    n = int(radius_over_dx) + 1
    g = np.arange(-n, n + 1) * dx
    x = np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3)
    return x[np.linalg.norm(x, axis=1) <= radius_over_dx * dx * (1 + 1e-9)]


def test_a_sphere_of_particles_gives_a_closed_manifold_surface_of_their_volume():
    # The requirement: 2 % on the volume N dx³, 3 % on the area of the sphere of that
    # volume, with the defaults a run gets (h = 1.3 dx).
    dx = 1e-3
    x = lattice_sphere(12, dx)
    volume = len(x) * dx**3
    area = 4 * math.pi * (3 * volume / (4 * math.pi)) ** (2 / 3)
    m = surface.mesh_measures(surface.reconstruct(x, dx, 1.3 * dx))
    assert m["closed_manifold"] and m["triangles"] > 1000
    assert abs(m["volume"] / volume - 1) < 0.02, m  # positive: the mesh is oriented outward
    assert abs(m["area"] / area - 1) < 0.03, m
    # splashsurf's own iso level (0.6) puts the surface further out: over 2 % more volume.
    wide = surface.mesh_measures(surface.reconstruct(x, dx, 1.3 * dx, iso_surface_threshold=0.6))
    assert wide["volume"] / volume - 1 > 0.02, wide


def test_lengths_are_metres_at_any_scale():
    # pysplashsurf takes the smoothing length and cube size in particle radii: a wrong
    # conversion would make the surface of the same lattice depend on the unit of length.
    x = lattice_sphere(5, 1.0)
    big = surface.reconstruct(x, 1.0, 1.3)
    small = surface.reconstruct(x * 1e-3, 1e-3, 1.3e-3)
    assert np.allclose(np.sort(small.points, axis=0), np.sort(big.points, axis=0) * 1e-3, rtol=1e-6, atol=1e-12)
    # And in metres it holds the particles' volume (a smoothing length taken as metres where
    # pysplashsurf reads radii would leave specks of 1e-6 m around each particle).
    assert surface.mesh_measures(small)["volume"] == pytest.approx(len(x) * 1e-9, rel=0.1)


def test_iso_level_is_the_flat_face_at_half_a_spacing():
    # Wider kernels reach further out, so the level at the face rises with h.
    levels = [surface.iso_level(h) for h in (1.0, 1.3, 2.0)]
    assert levels == sorted(levels) and 0.55 < levels[1] < 0.7


def test_a_slab_of_six_layers_is_six_spacings_thick():
    # The thickness field of sheet_measures: the two faces of a flat sheet of 6 lattice layers
    # lie dx/2 beyond its outer layers, 6 dx apart.
    from sphjet.analysis import jets

    dx = 1e-3
    g = np.arange(-30, 31) * dx
    x = np.stack(np.meshgrid(g, (np.arange(6) - 2.5) * dx, g, indexing="ij"), -1).reshape(-1, 3)
    plane = jets.plane_from_normal(np.zeros(3), [0.0, 1.0, 0.0])
    rings = surface.sheet_measures(surface.reconstruct(x, dx, 1.3 * dx), plane, 0.004, dx, radii_d=(2, 3))["thickness"]["rings"]
    assert all(r["cells"] > 20 and r["p10"] == pytest.approx(6 * dx, rel=0.02) and r["p90"] == pytest.approx(6 * dx, rel=0.02) for r in rings), rings


def test_only_fluid_particles_make_the_surface():
    dx = 1e-3
    fluid = lattice_sphere(5, dx)
    g = np.arange(-10, 11) * dx
    wall = np.stack(np.meshgrid(g, g, [0.02], indexing="ij"), -1).reshape(-1, 3)
    kind = np.concatenate([np.full(len(fluid), sphjet.Kind.FLUID), np.full(len(wall), sphjet.Kind.WALL)])
    frame = meshio.Mesh(np.concatenate([fluid, wall]), [("vertex", np.arange(len(kind)).reshape(-1, 1))], point_data={"kind": kind})
    mesh = surface.reconstruct_frame(frame, dx, 1.3 * dx)
    assert np.abs(mesh.points).max() < 7 * dx
    with pytest.raises(surface.SurfaceError, match="kind"):
        surface.reconstruct_frame(meshio.Mesh(fluid, []), dx)


def test_bad_lengths_and_positions_are_refused():
    x = lattice_sphere(3, 1.0)
    for kwargs, key in [({"cube_size": 0.0}, "cube_size"), ({"smoothing_length": -1.0}, "smoothing_length"), ({"iso_surface_threshold": 1.5}, "iso_surface_threshold")]:
        with pytest.raises(surface.SurfaceError, match=key):
            surface.reconstruct(x, 1.0, **kwargs)
    with pytest.raises(surface.SurfaceError, match="N x 3"):
        surface.reconstruct(x[:, :2], 1.0)
    with pytest.raises(surface.SurfaceError, match="dx"):
        surface.reconstruct(x, float("nan"))


@pytest.fixture(scope="module")
def jets_run(tmp_path_factory):
    """A short, coarse jets run whose scene asks for the surface (``[output] surface``)."""
    out = tmp_path_factory.mktemp("surface") / "jets"
    sim = sphjet.Simulation.from_scene("impinging-jets", JETS, threads=2)
    sim.run(out=out)
    return out


def _entries(out):
    return [(float(d.get("timestep")), d.get("file")) for d in ET.parse(out / "surface.pvd").getroot().iter("DataSet")]


def test_a_run_with_the_scene_key_writes_surfaces_meshio_reads(jets_run):
    out = jets_run
    frames = [d.get("file") for d in ET.parse(out / "run.pvd").getroot().iter("DataSet")]
    entries = _entries(out)
    # The first frame holds only the nozzles' buffer particles: no fluid, no surface.
    assert len(entries) == len(frames) - 1 and entries[-1][1] == f"surface/surface_{len(frames) - 1:05d}.vtu"
    last = meshio.read(out / entries[-1][1])
    m = surface.mesh_measures(last)
    assert m["triangles"] > 0 and m["closed_manifold"]
    assert not list(out.glob("surface/.*")) and not list(out.glob(".*tmp*"))  # no temporary file left
    # The symmetric run is unfolded: the surface spans both sides of each symmetry plane.
    assert last.points[:, 1].min() < -1e-3 < 1e-3 < last.points[:, 1].max()
    assert last.points[:, 2].min() < -1e-3 < 1e-3 < last.points[:, 2].max()
    summary = json.loads((out / "summary.json").read_text())
    s = summary["surface"]
    assert "error" not in s, s
    assert s["file"] == "surface.pvd" and s["last_frame"]["triangles"] == m["triangles"]
    sheet = s["sheet"]
    assert sheet["intact_sheet_area"] > 0 and sheet["edge"]["max_radius"] > 2 * summary["jets"]["diameter"]
    assert any(r["cells"] > 0 and r["median"] > 0 for r in sheet["thickness"]["rings"])
    assert any(r is not None for r in sheet["edge"]["particles_radius"])  # the particles' edge beside it
    assert (out / "views.png").stat().st_size > 10_000 and (out / "views.gif").exists()


def test_sphjet_surface_reconstructs_a_finished_run(jets_run, run_cli, tmp_path):
    out = tmp_path / "again"
    shutil.copytree(jets_run, out)
    shutil.rmtree(out / "surface")
    (out / "surface.pvd").unlink()
    r = run_cli("surface", str(out), "--max-frames", "3")
    assert r.returncode == 0, r.stderr
    assert "3/3 frames" in r.stderr and "Traceback" not in r.stderr
    # Frames 0, 5 and 10 of 11, the first without fluid (no file).
    entries = _entries(out)
    assert [f for _, f in entries] == ["surface/surface_00005.vtu", "surface/surface_00010.vtu"]
    assert all(meshio.read(out / f).points.size for _, f in entries)
    assert json.loads((out / "summary.json").read_text())["surface"]["frames"] == 3


def _one_error(r, *needles):
    lines = [line for line in r.stderr.splitlines() if line.strip()]
    assert r.returncode == 1, r.stderr
    assert len(lines) == 1 and "Traceback" not in r.stderr, r.stderr
    for needle in needles:
        assert needle in lines[0], lines[0]
    return lines[0]


def test_sphjet_surface_on_a_folder_without_frames(run_cli, tmp_path):
    _one_error(run_cli("surface", str(tmp_path)), "no run.pvd")
    _one_error(run_cli("surface", str(tmp_path / "nowhere")), "no such folder")
    (tmp_path / "run.pvd").write_text('<?xml version="1.0"?>\n<VTKFile type="Collection" version="0.1">\n<Collection>\n</Collection>\n</VTKFile>\n')
    r = run_cli("show", "impinging-jets")
    (tmp_path / "scene.toml").write_text(r.stdout)
    _one_error(run_cli("surface", str(tmp_path)), "lists no frame")
    _one_error(run_cli("surface", str(tmp_path), "--max-frames", "0"), "--max-frames")


def test_a_2d_run_has_no_surface(run_cli, tmp_path):
    out = tmp_path / "tg"
    assert run_cli("run", "taylor-green-2d", "--set", "dx=0.1", "--t-end", "0.01", "--out", str(out)).returncode == 0
    _one_error(run_cli("surface", str(out)), "2-D run", "dim = 3")
    # Asking a 2-D scene for a surface is refused before the run, naming the key.
    _one_error(run_cli("run", "taylor-green-2d", "--set", "dx=0.1", "--out", str(tmp_path / "tg2"), "--surface"), "output.surface", "3-D")
    assert not (tmp_path / "tg2").exists()


def test_a_forced_run_removes_the_surfaces_of_the_run_it_replaces(jets_run, run_cli, tmp_path):
    out = tmp_path / "forced"
    shutil.copytree(jets_run, out)
    r = run_cli("run", "impinging-jets", "--set", "dx=0.0005", "--t-end", "0.001", "--out", str(out), "--force")
    assert r.returncode == 0, r.stderr
    assert not (out / "surface").exists() and not (out / "surface.pvd").exists()


def test_without_the_extra_surface_commands_say_how_to_get_it(tmp_path):
    r = _python(
        """
        import json
        from sphjet.cli import main
        print(json.dumps({"run": main(["run", "impinging-jets", "--set", "dx=0.0005", "--t-end", "0.001", "--out", "jets", "--surface"])}))
        print(json.dumps({"surface": main(["surface", "nowhere"])}))
        import sphjet.surface
        try:
            sphjet.surface.reconstruct([[0.0, 0.0, 0.0]], 1.0)
        except ImportError as e:
            print(json.dumps({"api": type(e).__name__, "message": str(e)}))
        """,
        tmp_path,
        blocked=("pysplashsurf",),
    )
    lines = [json.loads(line) for line in r.stdout.splitlines() if line.startswith("{")]
    assert lines[:2] == [{"run": 1}, {"surface": 1}], r.stdout + r.stderr
    assert not (tmp_path / "jets").exists()  # refused before the run
    hint = "pip install 'sphjet[surface]'"
    errors = [line for line in r.stderr.splitlines() if line.strip()]
    assert len(errors) == 2 and all(line.startswith("sphjet: ") and hint in line for line in errors), r.stderr
    assert lines[2]["api"] == "MissingExtra" and hint in lines[2]["message"]
