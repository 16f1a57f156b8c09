"""The Python face: construction, stepping, state arrays, parameters, diagnostics."""

import signal
import threading

import numpy as np
import pytest

import sphjet

# Coarse settings so each built-in scene builds and steps in well under a second.
COARSE = {
    "dam-break-2d": {"dx": 0.01},
    "dam-break-3d": {"dx": 0.02},
    "hydrostatic-2d": {"dx": 0.02},
    "poiseuille-2d": {"dx": 5e-5},
    "couette-2d": {"dx": 5e-5},
    "taylor-green-2d": {"dx": 0.05},
    "laplace-2d": {},
    "laplace-3d": {"dx": 2e-4},
    "drop-oscillation-2d": {"dx": 1e-4},
    "drop-oscillation-3d": {"dx": 2e-4},
    "sheet-retraction-2d": {"dx": 5e-5},
    "rayleigh-plateau-3d": {"dx": 1.5e-4},
    "closed-rim-jets": {"dx": 4e-4},
    "fluid-chain": {"dx": 1e-3},
}


def test_scenes_lists_the_builtins():
    names = sphjet.scenes()
    for required in COARSE:
        assert required in names
    descriptions = dict(sphjet.scene_descriptions())
    assert all(descriptions[n] for n in names)


@pytest.mark.parametrize("name", sorted(COARSE))
def test_every_builtin_scene_steps(name):
    sim = sphjet.Simulation.from_scene(name, COARSE[name])
    n = sim.n_particles
    sim.step(5)
    assert sim.n_steps == 5
    assert sim.time > 0
    assert sim.positions.shape == (n, sim.dim)
    assert np.isfinite(sim.positions).all() and np.isfinite(sim.velocities).all()
    diag = sim.diagnostics()
    assert diag["n_fluid"] + diag["n_wall"] + diag["n_inlet"] == n


def test_state_arrays_have_the_documented_shapes_and_types():
    sim = sphjet.Simulation.from_scene("dam-break-2d", {"dx": 0.01})
    n = sim.n_particles
    assert sim.dim == 2
    assert sim.positions.dtype == np.float64 and sim.positions.shape == (n, 2)
    assert sim.velocities.dtype == np.float64 and sim.velocities.shape == (n, 2)
    for name in ("density", "pressure", "mass"):
        arr = getattr(sim, name)
        assert arr.dtype == np.float64 and arr.shape == (n,)
    assert set(np.unique(sim.kind)) == {sphjet.Kind.FLUID, sphjet.Kind.WALL}
    assert sorted(sim.ids.tolist()) == list(range(n))


def test_parameters_are_the_resolved_physics():
    sim = sphjet.Simulation.from_scene("dam-break-2d", {"dx": 0.01, "p0_factor": 10.0})
    p = sim.parameters
    assert p["rho0"] == 1000.0
    assert p["gravity"] == [0.0, -9.81]
    assert p["dx"] == 0.01
    assert p["h"] == pytest.approx(0.013)
    # c0 = sqrt(K) v_ref, P0 = rho0 c0^2 / gamma (physics.md section 2).
    assert p["c0"] == pytest.approx(np.sqrt(10.0) * 2.394)
    assert p["p0"] == pytest.approx(1000.0 * p["c0"] ** 2 / 7.0)
    assert p["viscosity"] == 0.0
    visc = sphjet.Simulation.from_scene("poiseuille-2d", {"dx": 5e-5}).parameters
    assert visc["viscosity"] == 1e-3


def test_parameters_hold_every_term_of_the_model_as_the_scene_sets_it():
    # Simulation.parameters is the model through serde: density diffusion, shifting and the
    # viscous form are there with the scene's values, and a term that is off is None.
    sim = sphjet.Simulation.from_scene(
        "taylor-green-2d",
        {
            "dx": 0.1,
            "terms.density_diffusion.delta": 0.07,
            "terms.shifting.free_surface": "tangential",
            "terms.viscous_form": "monaghan-cleary",
            "terms.xsph.enabled": True,
        },
    )
    p = sim.parameters
    assert p["density_diffusion_delta"] == 0.07
    assert p["viscous_form"] == "monaghan-cleary"
    assert p["shifting"]["tangential_at_surface"] is True
    # The shift's scale A h U, capped so that D dt/h^2 <= 0.1 at the acoustic time step.
    assert 0 < p["shifting"]["scale"] <= 0.1 * p["h"] * p["c0"] / p["cfl"] * (1 + 1e-12)
    assert p["xsph_epsilon"] == 0.3
    assert p["rheology"] == {"constant": p["viscosity"]} and p["viscosity"] > 0
    assert {"density_diffusion", "shifting", "monaghan_cleary_form", "xsph"} <= set(p["terms"])
    assert p["artificial_viscosity"] is None and p["artificial_stress"] is None and p["surface_tension"] is None
    assert p["slip"] == "no-slip" and p["clamp_wall_pressure"] is True
    assert (p["cfl"], p["force_factor"], p["viscous_factor"]) == (0.25, 0.25, 0.125)
    off = sphjet.Simulation.from_scene(
        "taylor-green-2d", {"dx": 0.1, "terms.density_diffusion.enabled": False, "terms.shifting.enabled": False}
    ).parameters
    assert off["density_diffusion_delta"] is None and off["shifting"] is None
    assert off["viscous_form"] == "morris" and not {"density_diffusion", "shifting"} & set(off["terms"])
    drop = sphjet.Simulation.from_scene("laplace-2d").parameters
    assert drop["surface_tension"] == 0.0728 and "surface_tension" in drop["terms"]


def test_overrides_change_the_scene():
    coarse = sphjet.Simulation.from_scene("taylor-green-2d", {"dx": 0.1})
    fine = sphjet.Simulation.from_scene("taylor-green-2d", {"dx": 0.05})
    assert coarse.n_particles == 100 and fine.n_particles == 400
    wend = sphjet.Simulation.from_scene("taylor-green-2d", {"dx": 0.1, "kernel": "wendland2", "h_over_dx": 1.5})
    assert wend.parameters["kernel"] == "wendland2"
    assert wend.parameters["h_over_dx"] == pytest.approx(1.5)
    stress = sphjet.Simulation.from_scene("taylor-green-2d", {"dx": 0.1, "terms.artificial_stress.preset": "paper"})
    assert stress.parameters["artificial_stress"] == {"lambda1": 0.01, "lambda2": 0.001, "exponent": 4.0}


def test_from_toml_builds_from_text():
    text = sphjet.show_scene("taylor-green-2d", {"dx": 0.1})
    sim = sphjet.Simulation.from_toml(text)
    assert sim.n_particles == 100
    assert isinstance(sim, sphjet.Simulation)


def test_run_to_t_end_lands_on_it():
    sim = sphjet.Simulation.from_scene("taylor-green-2d", {"dx": 0.1})
    sim.run(t_end=0.05)
    assert sim.time == pytest.approx(0.05, rel=1e-12)
    steps = sim.n_steps
    sim.run(t_end=0.2, max_steps=3)
    assert sim.n_steps == steps + 3


def test_progress_callable_is_called():
    calls = []
    sim = sphjet.Simulation.from_scene("taylor-green-2d", {"dx": 0.1})
    sim.run(t_end=0.05, progress=lambda t, t_end: calls.append((t, t_end)))
    assert calls and calls[-1] == (pytest.approx(0.05), 0.05)


def test_velocities_setter_replaces_fluid_velocities():
    sim = sphjet.Simulation.from_scene("taylor-green-2d", {"dx": 0.1})
    v = np.full((sim.n_particles, 2), 0.5)
    sim.velocities = v
    assert np.array_equal(sim.velocities, v)
    with pytest.raises(ValueError, match="velocities"):
        sim.velocities = np.zeros((3, 2))
    with pytest.raises(ValueError, match="finite"):
        sim.velocities = np.full((sim.n_particles, 2), np.nan)


def test_diagnostics_report_conserved_quantities():
    sim = sphjet.Simulation.from_scene("taylor-green-2d", {"dx": 0.1})
    d0 = sim.diagnostics()
    for key in ("kinetic_energy", "momentum", "max_density_deviation", "n_fluid", "n_wall", "time", "n_steps", "dt"):
        assert key in d0
    # The periodic lattice: nearest neighbours dx apart, none closer than dx/2.
    assert abs(d0["min_pair_distance_over_dx"] - 1.0) < 1e-9 and d0["close_pair_fraction"] == 0.0
    sim.step(20)
    d1 = sim.diagnostics()
    # A periodic box with no body force: total momentum stays at round-off.
    scale = np.sum(sim.mass * np.linalg.norm(sim.velocities, axis=1))
    assert np.abs(np.subtract(d1["momentum"], d0["momentum"])).max() < 1e-10 * scale
    # Viscous decay: kinetic energy falls.
    assert d1["kinetic_energy"] < d0["kinetic_energy"]


def test_ctrl_c_stops_at_a_step_boundary_with_a_consistent_state():
    sim = sphjet.Simulation.from_scene("dam-break-2d", {"dx": 0.005})
    # Python's own SIGINT handler, whatever this process inherited: a job started in the
    # background by a non-interactive shell starts with SIGINT ignored, and then Ctrl-C is
    # (rightly) ignored by the run too.
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    timer = threading.Timer(0.5, signal.raise_signal, args=(signal.SIGINT,))
    timer.start()
    try:
        # t_end takes seconds to reach, so a lost interrupt fails the test instead of hanging it.
        with pytest.raises(KeyboardInterrupt):
            sim.run(t_end=5.0)
    finally:
        timer.cancel()
        signal.signal(signal.SIGINT, previous)
    assert 0 < sim.time < 5.0
    assert np.isfinite(sim.positions).all()
    steps = sim.n_steps
    sim.step()
    assert sim.n_steps == steps + 1


def test_free_slip_walls_do_not_drag_the_fluid():
    # Couette flow: a moving no-slip lid drags the fluid; a free-slip lid transmits no shear.
    common = {"dx": 5e-5, "t_end": 0.05}
    no_slip = sphjet.Simulation.from_scene("couette-2d", common)
    free = sphjet.Simulation.from_scene("couette-2d", {**common, "walls.slip": "free-slip"})
    no_slip.run()
    free.run()
    u_no_slip = no_slip.velocities[no_slip.kind == sphjet.Kind.FLUID, 0]
    u_free = free.velocities[free.kind == sphjet.Kind.FLUID, 0]
    assert u_no_slip.max() > 0.3 * 1.25e-5
    assert np.abs(u_free).max() < 1e-3 * 1.25e-5


def test_diagnostics_report_particles_pairing_up():
    # Every other column of the Taylor-Green lattice moved to 0.1 dx from its neighbour.
    sim = sphjet.Simulation.from_scene("taylor-green-2d", {"dx": 0.1})
    x = sim.positions
    col = np.round((x[:, 0] - 0.05) / 0.1).astype(int)
    x[col % 2 == 0, 0] += 0.09
    sim.positions = x
    d = sim.diagnostics()
    assert abs(d["min_pair_distance_over_dx"] - 0.1) < 1e-9
    assert d["close_pair_fraction"] == 1.0
    guarded = sphjet.Simulation.from_scene("taylor-green-2d", {"dx": 0.1, "guards.min_pair_fraction": 0.5})
    guarded.positions = x
    with pytest.raises(sphjet.SimulationError, match="guards.min_pair_fraction = 0.5"):
        guarded.step()


def tank():
    return sphjet.Simulation.from_scene("hydrostatic-2d", {"dx": 0.02})


def test_positions_setter_moves_the_fluid_and_refuses_what_it_cannot_be():
    sim = tank()
    fluid = sim.kind == sphjet.Kind.FLUID
    x, ids = sim.positions, sim.ids
    moved = x.copy()
    moved[fluid, 0] += 0.003
    sim.positions = moved
    # Rows are re-sorted into cell order; follow them by id.
    back = dict(zip(sim.ids.tolist(), sim.positions.tolist()))
    assert all(np.allclose(back[i], p) for i, p in zip(ids.tolist(), moved.tolist()))
    before = sim.positions
    wall = int(np.flatnonzero(sim.kind == sphjet.Kind.WALL)[0])
    first = int(np.flatnonzero(sim.kind == sphjet.Kind.FLUID)[0])
    second = int(np.flatnonzero(sim.kind == sphjet.Kind.FLUID)[1])
    cases = []
    bad = before.copy(); bad[wall, 0] += 0.001; cases.append((bad, f"row {wall} is a wall particle, which cannot be moved"))
    bad = before.copy(); bad[first] = bad[second]; cases.append((bad, "expected distinct positions"))
    bad = before.copy(); bad[first, 1] = 50.0; cases.append((bad, f"row {first} is outside the domain on axis 1"))
    bad = before.copy(); bad[first, 0] = np.inf; cases.append((bad, "expected finite values"))
    cases.append((before[:-1], f"expected a real array of shape \\({sim.n_particles}, 2\\)"))
    cases.append((before.astype(str), "got dtype <U"))
    for arr, msg in cases:
        with pytest.raises(ValueError, match=msg) as e:
            sim.positions = arr
        assert str(e.value).startswith("positions: ") and "\n" not in str(e.value)
        assert np.array_equal(sim.positions, before)


def test_pressure_and_density_setters_impose_a_field_through_the_eos():
    sim = tank()
    fluid = sim.kind == sphjet.Kind.FLUID
    rho0 = sim.parameters["rho0"]
    y = sim.positions[:, 1]
    want = np.where(fluid, 1000.0 * (1 + y), 0.0)
    sim.pressure = want
    assert np.allclose(sim.pressure[fluid], want[fluid], rtol=1e-9, atol=1e-6)
    rho = sim.density
    sim.density = rho
    assert np.array_equal(sim.density, rho)
    with pytest.raises(ValueError, match="density: expected a density within guards.density_band"):
        sim.density = np.where(fluid, 2.5 * rho0, rho)
    with pytest.raises(ValueError, match="pressure: expected a finite pressure above -P0"):
        sim.pressure = np.full(sim.n_particles, -1e12)
    with pytest.raises(ValueError, match=r"density: expected a real array of shape"):
        sim.density = rho[:3]
    assert np.array_equal(sim.density, rho)


def test_a_state_set_from_numpy_checkpoints_and_restarts_bit_identically(tmp_path):
    sim = tank()
    fluid = sim.kind == sphjet.Kind.FLUID
    v = sim.velocities
    v[fluid, 0] = 0.01 * np.sin(sim.positions[fluid, 1] * 10)
    sim.velocities = v
    sim.pressure = np.where(fluid, sim.pressure * 1.01, sim.pressure)
    sim.save(tmp_path / "c.sphjet")
    sim.step(30)
    again = sphjet.Simulation.load(tmp_path / "c.sphjet")
    again.step(30)
    assert np.array_equal(again.positions, sim.positions) and np.array_equal(again.velocities, sim.velocities)
    assert np.array_equal(again.density, sim.density)


def test_the_callback_sees_every_step_and_does_not_change_the_trajectory():
    plain = tank()
    plain.run(max_steps=40)
    seen = []
    sim = tank()
    sim.run(max_steps=40, callback=lambda s: seen.append((s.n_steps, s.time, s.positions.shape, s)))
    assert [n for n, *_ in seen] == list(range(1, 41))
    assert all(shape == (sim.n_particles, 2) for *_, shape, _ in seen)
    assert seen[-1][1] == sim.time and np.array_equal(seen[-1][3].positions, sim.positions)
    assert np.array_equal(sim.positions, plain.positions) and np.array_equal(sim.velocities, plain.velocities)
    every = []
    sphjet.Simulation.from_scene("hydrostatic-2d", {"dx": 0.02}).run(max_steps=40, callback=lambda s: every.append(s.n_steps), every=15)
    assert every == [15, 30]


def test_an_exception_in_the_callback_stops_the_run_with_the_state_intact(tmp_path):
    sim = tank()

    def stop_at_7(state):
        if state.n_steps == 7:
            raise RuntimeError("enough")

    with pytest.raises(RuntimeError, match="enough"):
        sim.run(max_steps=40, callback=stop_at_7, out=tmp_path / "o")
    assert sim.n_steps == 7
    assert sphjet.Simulation.load(tmp_path / "o" / "checkpoint.sphjet").n_steps == 7
    with pytest.raises(ValueError, match="every: expected a step count >= 1"):
        sim.run(max_steps=1, callback=print, every=0)
    with pytest.raises(ValueError, match="callback: expected a callable"):
        sim.run(max_steps=1, callback=3)


def test_lattice_shear_moduli_and_the_3d_drops_kernel():
    # The lattice under a pressure P has shear moduli g P (src/lattice.rs, docs/model.md): the
    # cubic spline's at h = 1.3 Δx are 0.059 and 0.091 in 3-D; the 3-D drop scenes use a kernel
    # and h/Δx where both are small, so that the drop is not stiffened by its own lattice.
    c44, cp = sphjet._core.lattice_shear_moduli("cubic", 1.3, 3)
    assert abs(c44 - 0.059) < 5e-4 and abs(cp - 0.091) < 5e-4
    for scene in ("laplace-3d", "drop-oscillation-3d"):
        prm = sphjet.Simulation.from_scene(scene, {"dx": 2.5e-4}).parameters
        g = sphjet._core.lattice_shear_moduli(prm["kernel"], prm["h_over_dx"], 3)
        assert max(abs(v) for v in g) <= 0.005, (scene, prm["kernel"], prm["h_over_dx"], g)
