//! The two laminar-viscosity operators (`terms.viscous_form`) on a pure strain v = ε (x, −y)
//! (3-D: ε (x, −y, 0)) of a free block of liquid. Such a field has ∇²v = 0, so neither operator
//! exerts a force in the bulk, but the physical dissipation is 2η e:e per unit volume and the
//! drop-oscillation cases' damping depends on what the operator dissipates. The power
//! Σ m_i v_i·a_i of the viscous term alone against −2η e:e V: Monaghan-Cleary's tends to 1 and
//! Morris's to ½ (its η|∇v|²), each with a first-order deficit from the block's surface layer,
//! where the kernel is truncated.

use sphjet::kernel::{CubicSpline, Kernel};
use sphjet::math::Vector;
use sphjet::particles::Kind;
use sphjet::physics::force_pass_gather;
use sphjet::terms::{PairConstants, Terms};
use sphjet::Simulation;

const ETA: f64 = 0.05;
const STRAIN: f64 = 100.0;

/// P / (−2η e:e V) for a block of `scene` (a square or cube) at spacing `dx`.
fn dissipation_ratio<const D: usize>(scene: &str, dx: f64, form: &str) -> f64 {
    // The lattice sums below are the cubic spline's at h = 1.3 Δx, whatever the scene uses.
    let o: Vec<(String, String)> = [
        ("dx", dx.to_string()),
        ("terms.viscous_form", form.to_string()),
        ("kernel", "cubic".to_string()),
        ("h_over_dx", "1.3".to_string()),
    ]
    .into_iter()
    .map(|(k, v)| (k.to_string(), v))
    .collect();
    let mut s = Simulation::<D>::from_scene(scene, &o).unwrap();
    let p = &mut s.particles;
    for i in 0..p.len() {
        let mut v = Vector::<D>::zeros();
        v[0] = STRAIN * p.x[i][0];
        v[1] = -STRAIN * p.x[i][1];
        (p.v[i], p.v_eval[i], p.v_visc[i]) = (v, v, v);
        p.eta[i] = ETA;
        p.p_over_rho2[i] = 0.0;
    }
    let c = PairConstants::<D>::new(&s.model);
    let n = p.len();
    let (mut a, mut drho, mut xs) = (vec![Vector::<D>::zeros(); n], vec![0.0; n], vec![Vector::<D>::zeros(); n]);
    type Viscous = Terms<false, true, false, false, false>;
    let k = CubicSpline::new(s.model.h, D);
    force_pass_gather::<CubicSpline, Viscous, D>(&c, k, &s.grid, &s.particles, &mut a, &mut drho, &mut xs);
    let p = &s.particles;
    let (mut power, mut volume) = (0.0, 0.0);
    for i in (0..n).filter(|&i| p.kind[i] == Kind::Fluid) {
        power += p.m[i] * p.v[i].dot(&(a[i] - c.gravity));
        volume += p.m[i] / p.rho[i];
    }
    // e = diag(ε, −ε[, 0]): 2η e:e = 4η ε².
    power / (-4.0 * ETA * STRAIN * STRAIN * volume)
}

/// The same ratio for a particle deep inside a lattice of spacing `dx`: the two operators'
/// pair sums written out over the lattice offsets (the reference for the block's bulk).
/// Morris: −Σ V F_reg |A r|²/(4ε²); Monaghan-Cleary: −(D + 2) Σ V F (r·A r)²/((r² + 0.01h²) 4ε²),
/// F_reg = F r²/(r² + 0.01h²).
fn lattice_bulk_ratio<const D: usize>(dx: f64, form: &str) -> f64 {
    let h = 1.3 * dx;
    let k = CubicSpline::new(h, D);
    let reach = (k.support() / dx).ceil() as i64;
    let vol = dx.powi(D as i32);
    let mut sum = 0.0;
    let range = |d: usize| if d < D { -reach..=reach } else { 0..=0 };
    for a in range(0) {
        for b in range(1) {
            for c in range(2) {
                let r = [a as f64 * dx, b as f64 * dx, c as f64 * dx];
                let r2 = r[0] * r[0] + r[1] * r[1] + r[2] * r[2];
                if r2 == 0.0 {
                    continue;
                }
                let f = k.dw_over_r(r2.sqrt()) / (r2 + 0.01 * h * h);
                let ar = [r[0], -r[1]]; // A r / ε
                sum += vol
                    * f
                    * match form {
                        "morris" => r2 * (ar[0] * ar[0] + ar[1] * ar[1]),
                        _ => (D as f64 + 2.0) * (r[0] * ar[0] + r[1] * ar[1]).powi(2),
                    };
            }
        }
    }
    -sum / 4.0
}

/// The block's ratio for `across` = 18, 36, 72 (2-D) or 10, 20 (3-D) against the lattice bulk
/// value: the deficit is the surface layer's, first order in Δx/L.
fn check<const D: usize>(scene: &str, side: f64, across: &[f64]) {
    for form in ["monaghan-cleary", "morris"] {
        let bulk = lattice_bulk_ratio::<D>(side / across[0], form);
        let deficits: Vec<f64> =
            across.iter().map(|n| 1.0 - dissipation_ratio::<D>(scene, side / n, form) / bulk).collect();
        eprintln!("{D}-D {form}: lattice bulk {bulk:.4}, block deficits {deficits:?}");
        // Isotropically 1 and ½; the lattice's fourth moment at h = 1.3 Δx is not isotropic,
        // which Monaghan-Cleary's operator (built on it) shows and Morris's (on the second) less.
        let (iso, tol) = if form == "morris" { (0.5, 0.03) } else { (1.0, 0.15) };
        assert!((bulk / iso - 1.0).abs() < tol, "{form}: lattice bulk {bulk}");
        for w in deficits.windows(2) {
            let order = (w[0] / w[1]).log2();
            assert!(w[1] > 0.0 && (0.8..1.25).contains(&order), "{form}: deficits {deficits:?}");
        }
    }
}

#[test]
fn monaghan_cleary_dissipates_a_pure_strain_at_the_physical_rate_morris_at_half() {
    // Side 1.77 mm.
    check::<2>("laplace-2d", 2.0 * 0.00088623, &[18.0, 36.0, 72.0]);
}

#[test]
fn the_same_in_3d() {
    check::<3>("laplace-3d", 2.0 * 0.000806, &[10.0, 20.0]);
}

#[test]
fn the_viscous_time_step_limit_is_a_third_for_monaghan_cleary() {
    // 10 Pa s: the viscous limit is the smallest of the drop's state-independent limits.
    let floor = |form: &str| {
        let o: Vec<(String, String)> = [("viscosity", "10"), ("terms.viscous_form", form)]
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
        Simulation::<2>::from_scene("laplace-2d", &o).unwrap().dt_floor()
    };
    let ratio = floor("morris") / floor("monaghan-cleary");
    assert!((ratio - 3.0).abs() < 1e-12, "{ratio}");
}
