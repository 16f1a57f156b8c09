//! δ-SPH density diffusion: conservative pair by pair, diffusive, and silent on the
//! hydrostatic density field it is corrected for.

use sphjet::{Scene, Simulation};

fn sim(gravity: &str) -> Simulation<2> {
    let ov: Vec<(String, String)> = [
        ("dx", "0.01"),
        ("gravity", gravity),
        ("block.0.initial", "\"uniform\""),
        ("terms.density_diffusion.enabled", "true"),
        ("terms.artificial_viscosity.enabled", "false"),
        ("viscosity", "0.0"),
    ]
    .iter()
    .map(|(k, v)| (k.to_string(), v.to_string()))
    .collect();
    Simulation::new(Scene::load("hydrostatic-2d", &ov).unwrap()).unwrap()
}

/// Set the fluid density to `f(x)` (walls keep theirs) and evaluate the rates at rest.
fn rates_at_rest(s: &mut Simulation<2>, f: impl Fn(&sphjet::math::Vector<2>) -> f64) -> Vec<f64> {
    let p = &mut s.particles;
    for i in 0..p.len() {
        if p.kind[i] == sphjet::particles::Kind::Fluid {
            p.rho[i] = f(&p.x[i]);
            p.rho_eval[i] = p.rho[i];
        }
    }
    s.evaluate().unwrap();
    s.particles.drho.clone()
}

#[test]
fn diffusion_conserves_volume_weighted_density_and_smooths_a_bump() {
    let mut s = sim("[0.0, 0.0]");
    // A smooth-free field: pseudo-random densities within ±1 %.
    let noise = |x: &sphjet::math::Vector<2>| 1000.0 * (1.0 + 0.01 * ((x[0] * 7919.0 + x[1] * 104729.0).sin()));
    let drho = rates_at_rest(&mut s, noise);
    let p = &s.particles;
    let (mut sum, mut abs) = (0.0, 0.0);
    for i in 0..p.len() {
        if p.kind[i] == sphjet::particles::Kind::Fluid {
            let t = p.m[i] / p.rho[i] * drho[i];
            sum += t;
            abs += t.abs();
        }
    }
    assert!(abs > 0.0);
    // Fluid–fluid pairs are antisymmetric: Σ V_i dρ_i/dt vanishes to round-off.
    assert!(sum.abs() < 1e-12 * abs, "Σ V dρ/dt = {sum:e} of Σ|.| = {abs:e}");
    // Diffusive: a particle above all its neighbours loses density, they gain.
    let mut s = sim("[0.0, 0.0]");
    let k = (0..s.n_particles())
        .find(|&i| s.particles.kind[i] == sphjet::particles::Kind::Fluid && s.particles.x[i][1] > 0.1)
        .unwrap();
    let xk = s.particles.x[k];
    let drho = rates_at_rest(&mut s, |x| if *x == xk { 1010.0 } else { 1000.0 });
    let k = (0..s.n_particles()).find(|&i| s.particles.x[i] == xk).unwrap();
    assert!(drho[k] < 0.0, "the bump must lose density, got {}", drho[k]);
    let h = s.model.h;
    for i in 0..s.n_particles() {
        let r = (s.particles.x[i] - xk).norm();
        if i != k && s.particles.kind[i] == sphjet::particles::Kind::Fluid && r < 1.9 * h {
            assert!(drho[i] > 0.0, "neighbour at r = {r:e} must gain density, got {}", drho[i]);
        }
    }
}

#[test]
fn hydrostatic_density_is_not_diffused_even_at_the_free_surface() {
    // Linearised Tait hydrostatics ρ = ρ0 (1 + |g| (H − y)/c0²): the corrected difference
    // vanishes pair by pair, so dρ/dt = 0 everywhere, surface rows included.
    let mut s = sim("[0.0, -9.81]");
    let c0 = s.model.eos.c0;
    let hydro = |x: &sphjet::math::Vector<2>| 1000.0 * (1.0 + 9.81 * (0.2 - x[1]) / (c0 * c0));
    let drho = rates_at_rest(&mut s, hydro);
    let p = &s.particles;
    // Scale: what the same density field gives without the correction (Molteni's form) at
    // the free surface, where the kernel is truncated.
    let mut s0 = sim("[0.0, 0.0]");
    let drho0 = rates_at_rest(&mut s0, hydro);
    let surface = |y: f64| y > 0.2 - 0.01 * 2.0;
    let worst = (0..p.len())
        .filter(|&i| p.kind[i] == sphjet::particles::Kind::Fluid)
        .map(|i| drho[i].abs())
        .fold(0.0, f64::max);
    let uncorrected = (0..s0.n_particles())
        .filter(|&i| s0.particles.kind[i] == sphjet::particles::Kind::Fluid && surface(s0.particles.x[i][1]))
        .map(|i| drho0[i].abs())
        .fold(0.0, f64::max);
    assert!(uncorrected > 0.0);
    // Fluid next to the walls still sees their extrapolated density through continuity only
    // (zero at rest), so the whole field must be quiet.
    assert!(worst < 1e-9 * uncorrected.max(1e-300) + 1e-9, "max |dρ/dt| {worst:e} against {uncorrected:e} uncorrected");
}
