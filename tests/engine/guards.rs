//! Blow-up guards: each trips on a planted fault with a message naming the step, time,
//! particle and quantity; the defaults leave room for legitimate runs.

use sphjet::{Scene, Simulation};

fn sim(set: &[(&str, &str)]) -> Simulation<2> {
    let mut ov: Vec<(String, String)> = vec![("dx".into(), "0.01".into())];
    ov.extend(set.iter().map(|(k, v)| (k.to_string(), v.to_string())));
    Simulation::new(Scene::load("dam-break-2d", &ov).unwrap()).unwrap()
}

/// Index of a fluid particle in the middle of the column.
fn fluid_index(s: &Simulation<2>) -> usize {
    (0..s.n_particles())
        .find(|&i| s.particles.kind[i] == sphjet::particles::Kind::Fluid && s.particles.x[i][1] > 0.1)
        .unwrap()
}

fn trip(s: &mut Simulation<2>) -> String {
    s.run_until(1.0, Some(5), |_| true).expect_err("the planted fault must stop the run").to_string()
}

#[test]
fn non_finite_velocity_trips() {
    let mut s = sim(&[]);
    s.run_until(1.0, Some(3), |_| true).unwrap();
    let i = fluid_index(&s);
    s.particles.v[i][0] = f64::NAN;
    let e = trip(&mut s);
    // The NaN reaches the particle's neighbours within the step; the first one found is named.
    assert!(e.starts_with("step 4, t = "), "{e}");
    assert!(e.contains("(fluid) has a non-finite"), "{e}");
}

#[test]
fn density_outside_the_band_trips_and_names_the_band() {
    let mut s = sim(&[("guards.density_band", "0.2")]);
    let i = fluid_index(&s);
    let id = s.particles.id[i];
    s.particles.rho[i] = 1300.0;
    let e = trip(&mut s);
    assert!(e.contains(&format!("particle {id} (fluid) has density")), "{e}");
    assert!(e.contains("outside guards.density_band = 0.2 around ρ0 = 1000"), "{e}");
    // The same state within the default band (0.75) runs on.
    let mut s = sim(&[]);
    let i = fluid_index(&s);
    s.particles.rho[i] = 1300.0;
    s.run_until(1.0, Some(5), |_| true).unwrap();
}

#[test]
fn fluid_leaving_the_domain_trips() {
    let mut s = sim(&[]);
    let i = fluid_index(&s);
    let id = s.particles.id[i];
    s.particles.v[i][1] = 1e5; // 13 m in the first step, out through domain.max[1] = 3 m
    let e = trip(&mut s);
    assert!(e.contains(&format!("particle {id} (fluid)")), "{e}");
    assert!(
        e.starts_with("step 1, ") && e.contains("left the domain on axis 1 at") && e.contains("domain [-0.05, 3]"),
        "{e}"
    );
}

#[test]
fn collapsing_time_step_trips_at_the_floor() {
    // A speed that keeps the particle inside the domain for one step but drives the CFL limit
    // below 1e-3 of the at-rest limit.
    let mut s = sim(&[]);
    let i = fluid_index(&s);
    let id = s.particles.id[i];
    let c0 = s.model.eos.c0;
    s.particles.v[i][0] = 3000.0 * c0;
    let dt0 = s.dt;
    let floor = s.dt_floor();
    assert!(floor > 0.0 && floor < dt0);
    // The step itself moves the particle by v·dt0, far outside: set the domain huge instead.
    s.spec.lo = [-1e9, -1e9];
    s.spec.hi = [1e9, 1e9];
    let e = trip(&mut s);
    assert!(e.contains(&format!("particle {id} (fluid)")), "{e}");
    assert!(e.contains("the time step collapsed to") && e.contains("below the floor"), "{e}");
    assert!(e.contains("guards.min_dt_fraction = 0.001"), "{e}");
}

#[test]
fn bad_guard_settings_are_refused() {
    for (k, v, msg) in [
        ("guards.density_band", "0", "guards.density_band"),
        ("guards.density_band", "-1", "guards.density_band"),
        ("guards.min_dt_fraction", "1.5", "guards.min_dt_fraction: expected a value in [0, 1)"),
        ("guards.min_dt_fraction", "nan", "guards.min_dt_fraction"),
        ("guards.speed", "1", "guards"),
    ] {
        let ov = vec![(k.to_string(), v.to_string())];
        let e = Scene::load("dam-break-2d", &ov).unwrap_err().to_string();
        assert!(e.contains(msg), "{k}={v}: {e}");
    }
}
