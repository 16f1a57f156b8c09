//! Walls: the dam break never lets fluid through the first layer of wall particles, and the
//! no-slip walls give the analytic steady profiles of plane Poiseuille and Couette flow
//! (Morris, Fox & Zhu 1997).

use sphjet::particles::Kind;
use sphjet::Simulation;

/// dam-break-2d to t = 0.6 s (surge, impact on the far wall at t ≈ 0.35 s, run-up and
/// overturning): every fluid particle stays strictly inside the first wall layer, whose
/// centres sit at x = −dx/2, x = 0.584 + dx/2 and y = −dx/2.
#[test]
#[ignore = "slow tier (55 s on 2 cores): cargo test -- --ignored"]
fn dam_break_fluid_stays_inside_the_tank() {
    let mut sim = Simulation::<2>::from_scene("dam-break-2d", &[]).expect("build dam-break-2d");
    let dx = sim.scene.dx;
    assert_eq!(dx, 0.00365);
    let (x_lo, x_hi, y_lo) = (-0.5 * dx, 0.584 + 0.5 * dx, -0.5 * dx);
    // The first wall layer really is where the test says (so the bounds test the walls).
    {
        let p = &sim.particles;
        let walls: Vec<usize> = (0..p.len()).filter(|&i| p.kind[i] == Kind::Wall).collect();
        let min_x = walls.iter().map(|&i| p.x[i][0]).fold(f64::INFINITY, f64::min);
        let inner_left = walls
            .iter()
            .filter(|&&i| p.x[i][1] > 0.0)
            .map(|&i| p.x[i][0])
            .filter(|&x| x < 0.0)
            .fold(f64::NEG_INFINITY, f64::max);
        let inner_right = walls
            .iter()
            .filter(|&&i| p.x[i][1] > 0.0)
            .map(|&i| p.x[i][0])
            .filter(|&x| x > 0.5)
            .fold(f64::INFINITY, f64::min);
        let inner_floor = walls
            .iter()
            .filter(|&&i| p.x[i][0] > 0.0 && p.x[i][0] < 0.584)
            .map(|&i| p.x[i][1])
            .fold(f64::NEG_INFINITY, f64::max);
        assert!(
            (inner_left - x_lo).abs() < 1e-12
                && (inner_right - x_hi).abs() < 1e-12
                && (inner_floor - y_lo).abs() < 1e-12
        );
        assert!(min_x < x_lo - dx, "walls have more than one layer");
    }
    let mut worst: (f64, f64, f64) = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY);
    let mut violation: Option<String> = None;
    let mut max_x_front: f64 = 0.0;
    sim.run_until(0.6, Some(100_000), |s| {
        let p = &s.particles;
        for i in 0..p.len() {
            if p.kind[i] != Kind::Fluid {
                continue;
            }
            let x = p.x[i];
            worst.0 = worst.0.min(x[0]);
            worst.1 = worst.1.max(x[0]);
            worst.2 = worst.2.min(x[1]);
            max_x_front = max_x_front.max(x[0]);
            if violation.is_none() && !(x[0] > x_lo && x[0] < x_hi && x[1] > y_lo) {
                violation = Some(format!(
                    "t = {:.4} s, step {}: fluid particle {} at {:?}",
                    s.time,
                    s.n_steps,
                    p.id[i],
                    x.as_slice()
                ));
            }
        }
        true
    })
    .expect("dam break runs to 0.6 s");
    eprintln!(
        "dam-break-2d to t = {:.3} s in {} steps: fluid x in [{:.5}, {:.5}], min y {:.5} (limits {x_lo:.5}, {x_hi:.5}, {y_lo:.5})",
        sim.time, sim.n_steps, worst.0, worst.1, worst.2
    );
    assert!((sim.time - 0.6).abs() < 1e-12);
    // The surge reached the far wall (so the impact really was tested).
    assert!(max_x_front > 0.57, "the front only reached x = {max_x_front}");
    assert!(violation.is_none(), "{}", violation.unwrap());
}

/// Relative L2 error of the fluid's u_x(y) against `exact`, over all fluid particles.
fn profile_error(sim: &Simulation<2>, exact: impl Fn(f64) -> f64) -> (f64, f64) {
    let p = &sim.particles;
    let (mut num, mut den, mut vy_max) = (0.0, 0.0, 0.0f64);
    for i in 0..p.len() {
        if p.kind[i] != Kind::Fluid {
            continue;
        }
        let u = exact(p.x[i][1]);
        num += (p.v[i][0] - u).powi(2);
        den += u * u;
        vy_max = vy_max.max(p.v[i][1].abs());
    }
    ((num / den).sqrt(), vy_max)
}

/// Plane Poiseuille flow, L = 1 mm, ν = 1e-6 m²/s, F = 1e-4 m/s², to t = 1 s = L²/ν: the
/// slowest transient mode has decayed by exp(−π²) ≈ 5e-5, so the profile is the steady
/// parabola u = F/(2ν) y (L − y).
#[test]
fn poiseuille_steady_profile() {
    let mut sim = Simulation::<2>::from_scene("poiseuille-2d", &[]).expect("build poiseuille-2d");
    let (l, nu, f) = (1e-3, 1e-6, 1e-4);
    assert_eq!(sim.scene.gravity, vec![f, 0.0]);
    assert_eq!(sim.scene.fluid.viscosity / sim.scene.fluid.rho0, nu);
    sim.run_until(sim.scene.time.t_end, Some(100_000), |_| true).expect("run");
    assert!((sim.time - 1.0).abs() < 1e-12);
    let exact = |y: f64| f / (2.0 * nu) * y * (l - y);
    let (err, vy) = profile_error(&sim, exact);
    let umax = f * l * l / (8.0 * nu);
    eprintln!(
        "poiseuille-2d at t = {:.3} s ({} steps): relative L2 error {:.4} %, max |v_y| {:.2e} of u_max",
        sim.time,
        sim.n_steps,
        100.0 * err,
        vy / umax
    );
    // 1 %: at L/Δx = 40 the SPH discretisation error of the Morris viscosity with Adami walls
    // is a few tenths of a percent; a wall half a spacing off costs ~2.5 % (physics.md §6)
    // and free-slip walls or a missing viscous term would be off by order one.
    assert!(err < 0.01, "Poiseuille relative L2 error {:.3} %", 100.0 * err);
    // The flow is parallel: transverse velocity stays tiny (1 % of u_max).
    assert!(vy < 0.01 * umax, "max |v_y| = {vy:e}");
}

/// Plane Couette flow, top plate at V0 = 1.25e-5 m/s, to t = 1 s: the slowest transient mode
/// has decayed by exp(−π²), so the profile is linear, u = V0 y / L.
#[test]
fn couette_steady_profile() {
    let mut sim = Simulation::<2>::from_scene("couette-2d", &[]).expect("build couette-2d");
    let (l, v0) = (1e-3, 1.25e-5);
    sim.run_until(sim.scene.time.t_end, Some(100_000), |_| true).expect("run");
    assert!((sim.time - 1.0).abs() < 1e-12);
    let (err, vy) = profile_error(&sim, |y| v0 * y / l);
    eprintln!(
        "couette-2d at t = {:.3} s ({} steps): relative L2 error {:.4} %, max |v_y| {:.2e} of V0",
        sim.time,
        sim.n_steps,
        100.0 * err,
        vy / v0
    );
    // 1 %: same reasoning as Poiseuille; a moving wall that did not drag the fluid, or a wall
    // velocity not extrapolated as no-slip, gives errors of order one.
    assert!(err < 0.01, "Couette relative L2 error {:.3} %", 100.0 * err);
    assert!(vy < 0.01 * v0, "max |v_y| = {vy:e}");
}
