//! Conservation in a closed periodic box (no gravity, no walls): every pair term of the
//! momentum equation is antisymmetric in i and j, so Σ m v changes only by round-off, and the
//! particle masses never change. All optional pair terms are switched on (laminar viscosity,
//! artificial viscosity, artificial stress, XSPH) so that each is covered.

use nalgebra::SVector;
use sphjet::{Scene, Simulation};

/// SplitMix64: a fixed-seed generator for the initial velocities.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E3779B97F4A7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58476D1CE4E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D049BB133111EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// A periodic box of `cells` spacings per axis, filled with one fluid block.
fn box_scene(dim: usize, cells: usize) -> Scene {
    let dx = 0.01;
    let l = dx * cells as f64;
    let v = |x: f64| vec![x; dim];
    let fmt = |xs: Vec<f64>| format!("[{}]", xs.iter().map(|x| format!("{x:?}")).collect::<Vec<_>>().join(", "));
    let text = format!(
        r#"
name = "periodic-box"
dim = {dim}
dx = {dx:?}
h_over_dx = 1.3

[domain]
min = {zero}
max = {len}
periodic = {per}

[fluid]
rho0 = 1000.0
viscosity = 1e-3

[eos]
v_ref = 1.0
p0_factor = 100.0

[terms.artificial_viscosity]
enabled = true
alpha = 0.1
beta = 0.1

[terms.artificial_stress]
preset = "monaghan"

[terms.xsph]
enabled = true

[time]
t_end = 1.0

[[block]]
min = {zero}
max = {len}
"#,
        zero = fmt(v(0.0)),
        len = fmt(v(l)),
        per = format!("[{}]", vec!["true"; dim].join(", ")),
    );
    Scene::parse("periodic box", &text, &[]).expect("valid periodic-box scene")
}

/// Σ m v over all particles (all are fluid here) and Σ m |v|.
fn momentum<const D: usize>(sim: &Simulation<D>) -> (SVector<f64, D>, f64) {
    let p = &sim.particles;
    let mut mv = SVector::<f64, D>::zeros();
    let mut s = 0.0;
    for i in 0..p.len() {
        mv += p.v[i] * p.m[i];
        s += p.m[i] * p.v[i].norm();
    }
    (mv, s)
}

/// (id, mass bits) sorted by id: the particles are re-sorted into cell order every step.
fn masses<const D: usize>(sim: &Simulation<D>) -> Vec<(u64, u64)> {
    let p = &sim.particles;
    let mut m: Vec<(u64, u64)> = (0..p.len()).map(|i| (p.id[i], p.m[i].to_bits())).collect();
    m.sort_unstable();
    m
}

fn run_box<const D: usize>(cells: usize, steps: usize, seed: u64) {
    let mut sim = Simulation::<D>::new(box_scene(D, cells)).expect("build");
    assert_eq!(sim.particles.count(sphjet::particles::Kind::Wall), 0, "no walls in this scene");
    // Random velocities of up to 0.1 m/s per component (Mach ≤ 0.02 against c0 = 10 m/s),
    // with a non-zero mean, so the total momentum is not trivially zero.
    let mut rng = Rng(seed);
    for i in 0..sim.particles.len() {
        let mut v = SVector::<f64, D>::zeros();
        for a in 0..D {
            v[a] = 0.1 * (2.0 * rng.next() - 1.0) + 0.02;
        }
        sim.particles.v[i] = v;
        sim.particles.v_eval[i] = v;
    }
    sim.evaluate().expect("evaluate");
    sim.dt = sim.next_dt();
    let (mv0, s0) = momentum(&sim);
    let m0 = masses(&sim);
    let n0 = sim.n_particles();
    let mut worst = 0.0f64;
    for _ in 0..steps {
        sim.step().expect("step");
        let (mv, _) = momentum(&sim);
        worst = worst.max((mv - mv0).amax());
    }
    eprintln!("{D}-D box, {steps} steps: max |Δ Σ m v| / Σ m|v| = {:e}", worst / s0);
    // Round-off bound: each step adds O(ε) relative errors of forces summed over ~N·50 pairs;
    // over 1000 steps that is ~1e-13 of Σ m|v|. 1e-10 is the bound asked for, three orders
    // above round-off; a single non-antisymmetric term (e.g. a wrong sign in one pair, or
    // η_i + η_j replaced by 2 η_i with unequal η) would break it by many orders.
    assert!(
        worst < 1e-10 * s0,
        "{D}-D box: |Δ Σ m v| reached {worst:e}, bound 1e-10 · Σ m|v| = {:e} (initial Σ m v = {mv0:?})",
        1e-10 * s0
    );
    // The flow did something: speeds changed by far more than the momentum bound.
    let (_, s1) = momentum(&sim);
    assert!((s1 - s0).abs() > 1e-4 * s0, "the velocities barely changed: Σ m|v| {s0} → {s1}");
    assert!(sim.diagnostics().max_density_deviation > 1e-6, "the density field never varied");
    // Mass: same particles, each with bit-identical mass.
    assert_eq!(sim.n_particles(), n0);
    assert_eq!(masses(&sim), m0, "particle masses changed");
}

#[test]
fn momentum_and_mass_conserved_2d_periodic_box() {
    // 30 × 30 = 900 particles, 1000 steps.
    run_box::<2>(30, 1000, 42);
}

#[test]
fn momentum_and_mass_conserved_3d_periodic_box() {
    // 10³ = 1000 particles (a periodic axis must be ≥ 6h = 7.8 dx), 200 steps.
    run_box::<3>(10, 200, 7);
}

/// With everything at rest and uniform density, nothing moves: a uniform lattice in a periodic
/// box is an exact equilibrium (every particle sees the same symmetric neighbourhood).
#[test]
fn uniform_lattice_at_rest_stays_at_rest() {
    let mut sim = Simulation::<2>::new(box_scene(2, 20)).expect("build");
    for _ in 0..50 {
        sim.step().expect("step");
    }
    let d = sim.diagnostics();
    // At ρ = ρ0 the pressure is zero and the velocity differences vanish, so every pair term
    // is zero to round-off; 1e-12 m/s is far below anything a spurious force would produce
    // (gravity leaking in, a wrong wrap shifting a neighbour) in 50 steps of ~1e-4 s.
    assert!(d.max_speed < 1e-12, "max speed {:e} on a lattice at rest", d.max_speed);
    assert!(d.momentum.iter().all(|m| m.abs() < 1e-12));
}
