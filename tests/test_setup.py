"""Setting up what no built-in scene holds: particles from numpy arrays, fluid and walls from
surface meshes in scene files, and gauges (gauges.csv, Simulation.gauges(), across a resume)."""

import csv

import meshio
import numpy as np
import pytest
import sphjet
from test_geometry import cube, icosphere, write_stl

DX = 0.01


def drop_2d(radius=0.08, centre=(0.3, 0.5)):
    """Lattice points of a disc."""
    g = np.mgrid[-0.1 : 0.1 : DX, -0.1 : 0.1 : DX].reshape(2, -1).T + DX / 2
    return g[(g**2).sum(1) < radius**2] + centre


def test_from_particles_a_strained_drop_with_its_pressure():
    x = drop_2d()
    strain = np.c_[x[:, 0] - 0.3, -(x[:, 1] - 0.5)]  # v = (x, −y) about the centre
    p = 50.0 * np.ones(len(x))
    sim = sphjet.Simulation.from_particles("dam-break-2d", fluid={"positions": x, "velocities": strain, "pressure": p}, overrides={"dx": DX})
    ids = sim.ids
    mine = ids >= ids.max() + 1 - len(x)
    assert mine.sum() == len(x)
    order = np.argsort(ids[mine])
    np.testing.assert_allclose(sim.positions[mine][order], x, rtol=0, atol=0)
    np.testing.assert_allclose(sim.velocities[mine][order], strain, rtol=0, atol=0)
    np.testing.assert_allclose(sim.pressure[mine], 50.0, rtol=1e-9)
    sim.run(max_steps=5)
    assert sim.n_steps == 5


@pytest.mark.parametrize(
    "fluid, walls, match",
    [
        ({"positions": np.zeros((4, 1))}, None, r"fluid\.positions: expected a real array of shape \(N, 2\)"),
        ({"positions": "abc"}, None, r"fluid\.positions: expected a real array"),
        ({"velocities": np.zeros((4, 2))}, None, r"fluid\.positions: expected"),
        ({"positions": drop_2d(), "colour": 1}, None, r"fluid\.colour: unknown key"),
        ({"positions": drop_2d(), "pressure": np.ones(3)}, None, r"fluid\.pressure: expected a real array of shape \(\d+,\)"),
        ({"positions": drop_2d() + [5.0, 0.0]}, None, r"fluid\.positions: row 0 is outside the domain"),
        ({"positions": np.vstack([drop_2d(), drop_2d()[:1]])}, None, r"fluid\.positions: expected distinct positions"),
        ({"positions": drop_2d(), "density": np.full(len(drop_2d()), 1.0)}, None, r"fluid\.density: expected a density within"),
        ({"positions": drop_2d(), "mass": np.full(len(drop_2d()), np.nan)}, None, r"fluid\.mass: expected positive"),
        (None, {"positions": np.full((3, 2), np.inf)}, r"walls\.positions: expected finite values"),
    ],
)
def test_from_particles_refuses_bad_arrays_by_key(fluid, walls, match):
    with pytest.raises(ValueError, match=match):
        sphjet.Simulation.from_particles("dam-break-2d", fluid=fluid, walls=walls, overrides={"dx": DX})


MESH_SCENE = """
name = "mesh-drop"
dim = 3
dx = {dx}
gravity = [0.0, 0.0, -9.81]
[domain]
min = [-0.03, -0.03, -0.03]
max = [0.03, 0.03, 0.03]
[fluid]
rho0 = 1000.0
viscosity = 1e-3
[eos]
v_ref = 1.0
[time]
t_end = 0.01
[[block]]
mesh = "drop.stl"
[[wall]]
mesh = "tank.stl"
solid = "outside"
"""


def test_fluid_and_walls_from_meshes_in_a_scene_file(tmp_path):
    """A sphere of fluid (an icosphere STL) in a cubic tank whose walls surround a cube STL."""
    dx = 0.002
    pts, tris = icosphere(3)
    write_stl(tmp_path / "drop.stl", pts * 0.012, tris)
    write_stl(tmp_path / "tank.stl", *cube((-0.02,) * 3, (0.02,) * 3))
    (tmp_path / "scene.toml").write_text(MESH_SCENE.format(dx=dx))
    sim = sphjet.Simulation.from_scene(tmp_path / "scene.toml")
    fluid = sim.kind == sphjet.Kind.FLUID
    x = sim.positions
    # The fluid fills the sphere on the lattice domain.min + (i + 1/2) dx.
    assert abs(fluid.sum() / (4 / 3 * np.pi * 0.012**3 / dx**3) - 1) < 0.03
    np.testing.assert_allclose(((x[fluid] + 0.03) / dx - 0.5) % 1.0, 0.0, atol=1e-9)
    # Walls: every lattice point outside the cube within walls.layers spacings of it.
    # (h/dx = 1.3: 3 layers, the kernel support rounded up.)
    walls = x[sim.kind == sphjet.Kind.WALL]
    axis = -0.03 + (np.arange(30) + 0.5) * dx
    grid = np.stack(np.meshgrid(axis, axis, axis, indexing="ij"), -1).reshape(-1, 3)
    gap = np.linalg.norm(np.maximum(np.abs(grid) - 0.02, 0.0), axis=1)
    expected = grid[(gap > 0) & (gap <= 3 * dx + 1e-12)]
    assert len(walls) == len(expected)
    np.testing.assert_allclose(np.sort(walls.view("f8,f8,f8"), axis=0).view("f8"), np.sort(expected.view("f8,f8,f8"), axis=0).view("f8"), atol=1e-12)
    # scene.toml in a run folder names the mesh by its absolute path.
    assert f'mesh = "{tmp_path / "drop.stl"}"' in sim.scene_toml
    # The drop falls 8 mm onto the mesh tank's floor (at t = 40 ms) and spreads on it: no
    # particle reaches the first layer of wall particles, dx/2 behind the face at 20 mm (the
    # impact may push the fluid a fraction of dx past the face).
    sim.run(t_end=0.08)
    assert (sim.kind == sphjet.Kind.FLUID).sum() == fluid.sum()
    xf = sim.positions[sim.kind == sphjet.Kind.FLUID]
    assert np.abs(xf).max() < 0.02 + 0.5 * dx
    assert xf[:, 2].min() < -0.016 and np.ptp(xf[:, 0]) > 0.024


def test_a_bad_mesh_is_refused_naming_the_key(tmp_path):
    pts, tris = cube((-0.01,) * 3, (0.01,) * 3)
    write_stl(tmp_path / "drop.stl", pts, tris[:-1])  # one triangle missing: not closed
    write_stl(tmp_path / "tank.stl", *cube((-0.02,) * 3, (0.02,) * 3))
    (tmp_path / "scene.toml").write_text(MESH_SCENE.format(dx=0.002))
    with pytest.raises(ValueError, match=r"block\.0\.mesh: .*drop\.stl: the surface is not closed"):
        sphjet.Simulation.from_scene(tmp_path / "scene.toml")
    (tmp_path / "drop.stl").unlink()
    with pytest.raises(ValueError, match=r"block\.0\.mesh: no such file"):
        sphjet.Simulation.from_scene(tmp_path / "scene.toml")


GAUGE_TOML = (
    '[{name = "wall", kind = "point", position = [0.584, 0.03], interval = 0.01},'
    ' {name = "level", kind = "elevation", position = [0.05, 0.1]}]'
)
GAUGES = {
    "gauge": [
        {"name": "wall", "kind": "point", "position": [0.584, 0.03], "interval": 0.01},
        {"name": "level", "kind": "elevation", "position": [0.05, 0.1]},
    ],
    "dx": 0.02,
    "t_end": 0.3,
}


def read_gauges(path):
    """gauges.csv as {column: float64 array}, a dry sample's empty cell or nan as NaN (the
    core's tests need no pandas: it comes with the sweeps extra)."""
    rows = list(csv.reader(path.read_text().splitlines()))
    return {name: np.array([float(r[i]) if r[i] else np.nan for r in rows[1:]]) for i, name in enumerate(rows[0])}


def test_gauges_csv_of_a_resumed_run_is_the_unstopped_runs(tmp_path, run_cli):
    sets = ["--set", f"gauge={GAUGE_TOML}", "--set", "dx=0.02", "--set", "t_end=0.3"]
    straight = run_cli("run", "dam-break-2d", "--out", "a", *sets)
    assert straight.returncode == 0, straight.stderr
    part = run_cli("run", "dam-break-2d", "--out", "b", "--max-steps", "150", *sets)
    assert part.returncode == 0, part.stderr
    resumed = run_cli("run", "--resume", "b")
    assert resumed.returncode == 0, resumed.stderr
    a, b = (tmp_path / "a" / "gauges.csv").read_text(), (tmp_path / "b" / "gauges.csv").read_text()
    assert a == b
    rows = list(csv.reader(a.splitlines()))
    assert rows[0] == ["time", "wall.pressure", "wall.density", "wall.velocity_x", "wall.velocity_y", "level.elevation"]
    table = read_gauges(tmp_path / "a" / "gauges.csv")
    np.testing.assert_allclose(table["time"], np.arange(31) * 0.01, rtol=0, atol=1e-15)
    # The surge reaches the far wall (x = 0.584 m) after about 0.2 s: dry before, wet after.
    assert np.isnan(table["wall.pressure"][table["time"] < 0.1]).all()
    assert np.isfinite(table["wall.pressure"][-3:]).all()
    # The column (0.292 m) falls.
    assert abs(table["level.elevation"][0] - 0.292) < 0.5 * 0.02
    assert table["level.elevation"][-1] < 0.2
    meta = __import__("json").loads((tmp_path / "a" / "gauges.json").read_text())
    assert meta["interval"] == 0.01 and meta["samples"] == 31 and meta["up"] == "+y"
    assert [g["name"] for g in meta["gauges"]] == ["wall", "level"]


def test_simulation_gauges_are_the_files_columns(tmp_path):
    sim = sphjet.Simulation.from_scene("dam-break-2d", GAUGES)
    sim.run(out=tmp_path / "run")
    got = sim.gauges()
    table = read_gauges(tmp_path / "run" / "gauges.csv")
    assert list(got) == list(table)
    for c in table:
        np.testing.assert_array_equal(got[c], table[c])
    assert sphjet.Simulation.from_scene("dam-break-2d", {"dx": 0.02, "gauge": []}).gauges() == {}


def test_a_simulation_from_arrays_restarts_bit_identically(tmp_path):
    x = drop_2d()
    spin = 3.0 * np.c_[-(x[:, 1] - 0.5), x[:, 0] - 0.3]
    args = dict(fluid={"positions": x, "velocities": spin}, overrides={"dx": DX, "gauge": GAUGES["gauge"]})
    straight = sphjet.Simulation.from_particles("dam-break-2d", **args)
    straight.run(max_steps=40)
    straight.save(tmp_path / "c.sphjet")
    straight.run(max_steps=40)
    resumed = sphjet.Simulation.load(tmp_path / "c.sphjet")
    resumed.run(max_steps=40)
    assert resumed.n_steps == straight.n_steps == 80
    np.testing.assert_array_equal(resumed.ids, straight.ids)
    np.testing.assert_array_equal(resumed.positions, straight.positions)
    np.testing.assert_array_equal(resumed.velocities, straight.velocities)
    for c, v in straight.gauges().items():
        np.testing.assert_array_equal(resumed.gauges()[c], v)
