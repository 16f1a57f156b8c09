"""The state a user reads: from inside a run's callback, consistent with itself (p = EOS(ρ)),
with one mass rule for a given density or pressure, and the same on any thread count."""

import json

import numpy as np
import pytest

import sphjet
from test_api import COARSE

DAM = ("dam-break-2d", {"dx": 0.02})


def eos(sim, rho):
    par = sim.parameters
    return par["p0"] * ((rho / par["rho0"]) ** par["gamma"] - 1.0)


def state(sim):
    return sim.positions, sim.velocities, sim.density, sim.pressure, sim.ids


def test_a_callback_reads_the_simulation_itself_and_the_run_is_unchanged():
    plain = sphjet.Simulation.from_scene(*DAM)
    plain.run(max_steps=30)
    sim = sphjet.Simulation.from_scene(*DAM)
    seen = []

    def look(st):
        # Everything a user can read between steps, read from the simulation itself.
        g, d = sim.gauges(), sim.diagnostics()
        assert sim.time == st.time and sim.n_steps == st.n_steps
        assert np.array_equal(sim.positions, st.positions)
        assert d == st.diagnostics and d["n_steps"] == st.n_steps
        assert g.keys() == st.gauges.keys() and all(np.array_equal(g[k], st.gauges[k], equal_nan=True) for k in g)
        seen.append((st.n_steps, len(g["time"])))

    times = []
    sim.run(max_steps=30, callback=look, progress=lambda t, t_end: times.append(sim.time))
    assert [n for n, _ in seen] == list(range(1, 31))
    assert seen[-1][1] > 1  # the dam break's gauges sampled during the run
    for a, b in zip(state(sim), state(plain)):
        assert np.array_equal(a, b)
    assert sim.gauges().keys() == plain.gauges().keys()
    assert all(np.array_equal(sim.gauges()[k], plain.gauges()[k], equal_nan=True) for k in plain.gauges())


@pytest.mark.parametrize(
    "change",
    [
        lambda s: setattr(s, "velocities", s.velocities),
        lambda s: setattr(s, "positions", s.positions),
        lambda s: setattr(s, "density", s.density),
        lambda s: setattr(s, "pressure", s.pressure),
        lambda s: s.step(),
        lambda s: s.run(max_steps=1),
    ],
    ids=["velocities", "positions", "density", "pressure", "step", "run"],
)
def test_a_callback_that_changes_the_simulation_gets_a_clear_error(change, tmp_path):
    sim = sphjet.Simulation.from_scene(*DAM)

    def meddle(st):
        if st.n_steps == 5:
            change(sim)

    with pytest.raises(RuntimeError, match=r"the simulation is inside run\(\); a callback may read it") as e:
        sim.run(max_steps=20, callback=meddle, out=tmp_path / "o")
    assert "\n" not in str(e.value)
    # The run stopped at the step boundary of the call, and the simulation is usable again.
    assert sim.n_steps == 5
    sim.step()
    assert sim.n_steps == 6


def test_the_step_state_carries_gauges_and_diagnostics():
    sim = sphjet.Simulation.from_scene(*DAM)
    got = []
    sim.run(max_steps=4, callback=got.append, every=2)
    assert [s.n_steps for s in got] == [2, 4]
    assert got[-1].diagnostics == sim.diagnostics()
    assert set(got[-1].gauges) == set(sim.gauges()) and "wall_20mm.pressure" in got[-1].gauges


# Every built-in scene: COARSE's after 5 steps; the jet scenes after 60, once their nozzles
# have released fluid.
JETS = {"impinging-jets": {"dx": 4e-4}, "closed-rim-jets": COARSE["closed-rim-jets"], "fluid-chain": COARSE["fluid-chain"]}
EVERY_SCENE = {**{n: (ov, 5) for n, ov in COARSE.items()}, **{n: (ov, 60) for n, ov in JETS.items()}}


def test_every_builtin_scene_is_checked_for_its_pressure():
    assert set(EVERY_SCENE) == set(sphjet.scenes())


@pytest.mark.parametrize("name", sorted(EVERY_SCENE))
def test_pressure_is_the_equation_of_state_of_density_after_steps(name):
    overrides, steps = EVERY_SCENE[name]
    sim = sphjet.Simulation.from_scene(name, overrides)
    sim.step(steps)
    fluid = sim.kind == sphjet.Kind.FLUID
    assert fluid.any()
    p, rho = sim.pressure[fluid], sim.density[fluid]
    np.testing.assert_allclose(p, eos(sim, rho), rtol=0, atol=1e-12 * sim.parameters["p0"])
    # Walls carry a pressure of their own density too (Adami's, inverted through the EOS).
    wall = sim.kind == sphjet.Kind.WALL
    np.testing.assert_allclose(sim.pressure[wall], eos(sim, sim.density[wall]), rtol=0, atol=1e-9 * sim.parameters["p0"])


def drop_2d(dx=0.005, radius=0.05, centre=(0.3, 0.5)):
    r = np.arange(-radius, radius + dx / 2, dx)
    g = np.array([(x, y) for x in r for y in r])
    return g[(g**2).sum(1) < radius**2] + centre


def added_rows(sim, n):
    """Row indices of the n particles added from arrays, in the order they were given."""
    ids = sim.ids
    mine = np.flatnonzero(ids >= ids.max() + 1 - n)
    return mine[np.argsort(ids[mine])]


def test_both_routes_to_a_pressure_field_give_the_same_masses():
    ov = {"dx": 0.005}
    x = drop_2d()
    p = 1000.0 * 9.81 * 3.0 * (1.0 - (x[:, 1] - 0.45) / 0.1)  # up to 0.4 % denser
    given = sphjet.Simulation.from_particles("dam-break-2d", fluid={"positions": x, "pressure": p}, overrides=ov)
    later = sphjet.Simulation.from_particles("dam-break-2d", fluid={"positions": x}, overrides=ov)
    rows_a, rows_b = added_rows(given, len(x)), added_rows(later, len(x))
    want = later.pressure
    want[rows_b] = p
    later.pressure = want
    np.testing.assert_allclose(later.mass[rows_b], given.mass[rows_a], rtol=1e-12)
    # ... and that mass is ρ(p) dx², above ρ0 dx² where the pressure is.
    rho0 = given.parameters["rho0"]
    np.testing.assert_allclose(given.mass[rows_a], given.density[rows_a] * 0.005**2, rtol=1e-12)
    assert given.mass[rows_a].max() / (rho0 * 0.005**2) - 1 > 0.003


def test_setting_density_keeps_each_particles_volume_and_the_mass_balance():
    sim = sphjet.Simulation.from_scene("hydrostatic-2d", {"dx": 0.02})
    fluid = sim.kind == sphjet.Kind.FLUID
    vol = sim.mass / sim.density
    before = sim.diagnostics()
    sim.density = np.where(fluid, sim.density * 1.001, sim.density)
    np.testing.assert_allclose(sim.mass[fluid], sim.density[fluid] * vol[fluid], rtol=1e-14)
    after = sim.diagnostics()
    assert after["mass_held"] == pytest.approx(before["mass_held"] * 1.001, rel=1e-9)
    assert after["mass_initial"] == pytest.approx(after["mass_held"], rel=1e-12)


def test_thread_counts_give_bit_identical_runs_and_bad_counts_are_refused():
    one = sphjet.Simulation.from_scene(*DAM, threads=1)
    two = sphjet.Simulation.from_scene(*DAM, threads=2)
    assert (one.threads, two.threads) == (1, 2)
    one.run(max_steps=25)
    two.run(max_steps=25)
    for a, b in zip(state(one), state(two)):
        assert np.array_equal(a, b)
    for bad in (0, -1, 10_000):
        with pytest.raises(ValueError, match=r"^threads: expected 1 to \d+ \(4x the \d+ cores\), got"):
            sphjet.Simulation.from_scene(*DAM, threads=bad)
        with pytest.raises(ValueError, match=r"^threads: expected 1 to"):
            sphjet.set_threads(bad)


def test_set_threads_is_the_default_of_simulations_without_their_own(tmp_path):
    sim = sphjet.Simulation.from_scene(*DAM)
    own = sphjet.Simulation.from_scene(*DAM, threads=2)
    try:
        sphjet.set_threads(1)
        assert sim.threads == 1 and own.threads == 2
        sim.save(tmp_path / "c.sphjet")
        assert sphjet.Simulation.load(tmp_path / "c.sphjet", threads=2).threads == 2
        assert sphjet.Simulation.load(tmp_path / "c.sphjet").threads == 1
    finally:
        sphjet.set_threads(None)
    assert sim.threads >= 1


def test_a_progress_callable_reads_the_simulation_during_the_run():
    sim = sphjet.Simulation.from_scene("dam-break-2d", {"dx": 0.01})
    seen = []
    # Reported every 500 ms while running, and once at the end.
    sim.run(t_end=0.3, progress=lambda t, t_end: seen.append((t, sim.time, sim.diagnostics()["time"])))
    assert len(seen) >= 2, "the run was too short to report during it"
    assert all(t == time == d for t, time, d in seen)
    assert seen[0][0] < seen[-1][0] == sim.time


def test_every_step_gauges_and_a_wall_gauge_watched_from_a_callback():
    gauges = [
        {"name": "side", "kind": "wall", "position": [0.0, 0.05], "interval": 0.0},
        {"name": "mid", "kind": "point", "position": [0.1, 0.05]},
    ]
    sim = sphjet.Simulation.from_scene("hydrostatic-2d", {"dx": 0.01, "gauge": gauges})
    counts = []
    sim.run(max_steps=12, callback=lambda st: counts.append((st.n_steps, len(sim.gauges()["time"]))))
    # One sample per step, after the one at t = 0.
    assert counts == [(n, n + 1) for n in range(1, 13)]
    g = sim.gauges()
    rho0, gy = 1000.0, 9.81
    np.testing.assert_allclose(g["side.pressure"][0], rho0 * gy * (0.2 - 0.05), rtol=0.005)
    assert np.isfinite(g["side.pressure"]).all() and np.isfinite(g["mid.pressure"]).all()
    with pytest.raises(ValueError, match=r"^gauge\.0\.position: "):
        sphjet.Simulation.from_scene("hydrostatic-2d", {"dx": 0.01, "gauge": [{"name": "in", "kind": "point", "position": [0.1, -0.02]}]})


def test_the_ejection_record_is_the_largest_speed_of_every_step(tmp_path):
    # A coarse dam break up to its splash on the far wall, watched after every step.
    sim = sphjet.Simulation.from_scene("dam-break-2d", {"dx": 0.02, "t_end": 0.3})
    d0 = sim.diagnostics()
    threshold = d0["ejection_threshold"]
    speeds, fast, first = [d0["max_speed"]], set(), []

    def watch(st):
        f = st.kind == 0
        v = np.linalg.norm(st.velocities[f], axis=1)
        speeds.append(st.diagnostics["max_speed"])
        ids = set(st.ids[f][v > threshold].tolist())
        if ids and not fast:
            first.append(st.time)
        fast.update(ids)

    sim.run(out=tmp_path / "run", callback=watch, every=1)
    d = sim.diagnostics()
    # The scene's eos.v_ref = sqrt(2 g H), with p0_factor = 100: c0 = 10 v_ref.
    assert d["reference_speed"] == pytest.approx(2.394, rel=1e-12)
    assert sim.parameters["c0"] == pytest.approx(10.0 * 2.394, rel=1e-12)
    assert threshold == pytest.approx(1.5 * d["reference_speed"], rel=1e-12)
    assert d["max_speed_over_run"] == max(speeds)
    assert d["max_speed_over_run_ratio"] == pytest.approx(max(speeds) / d["reference_speed"], rel=1e-12)
    assert 0.0 < d["max_speed_over_run_time"] <= sim.time
    # The splash on the far wall throws particles past 1.5 v_ref at this Δx (v_ref is the
    # scene's sqrt(2 g H); Ritter's front alone runs at 2 sqrt(g H) = 1.41 of it).
    assert d["ejected_particles"] == len(fast) > 0
    assert d["first_ejection_time"] == first[0]
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    for key in ("reference_speed", "max_speed_over_run", "ejected_particles", "first_ejection_time"):
        assert summary["diagnostics"][key] == d[key]


def test_a_particle_thrown_faster_than_the_flow_is_counted():
    sim = sphjet.Simulation.from_scene("hydrostatic-2d", {"dx": 0.01})
    sim.run(max_steps=3)
    v = sim.velocities.copy()
    fluid = np.flatnonzero(sim.kind == 0)
    v_ref = sim.diagnostics()["reference_speed"]
    v[fluid[:2], 1] = 2.0 * v_ref
    sim.velocities = v
    sim.run(max_steps=2)
    d = sim.diagnostics()
    assert d["ejected_particles"] == 2
    assert d["first_ejection_time"] is not None and d["max_speed_over_run_ratio"] > 1.5
