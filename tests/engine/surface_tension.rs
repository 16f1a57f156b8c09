//! Surface tension: the surface delta's lattice integral, no force on a flat surface, the
//! integrated force on a disc and a sphere against σκ over their surface, σ = 0 leaving a
//! scene's rates untouched, and the capillary time-step limit.

use sphjet::kernel::{CubicSpline, Kernel, WendlandC2};
use sphjet::math::Vector;
use sphjet::surface_tension::{capillary_dt, flat_surface_delta};
use sphjet::{Scene, Simulation};

fn ov(pairs: &[(&str, String)]) -> Vec<(String, String)> {
    pairs.iter().map(|(k, v)| (k.to_string(), v.clone())).collect()
}

#[test]
fn flat_surface_delta_is_about_one_half() {
    // Without air particles the colour gradient integrates to about ½ across a surface
    // (the Shepard sum falls from 1 to about ½); the surface layer alone carries most of it.
    for dim in [2, 3] {
        for hdx in [1.0, 1.3, 1.5, 2.0] {
            let (dx, h) = (1e-4, hdx * 1e-4);
            let s_cubic = flat_surface_delta(CubicSpline::new(h, dim), h, dx, dim);
            let s_wendland = flat_surface_delta(WendlandC2::new(h, dim), h, dx, dim);
            for (name, s) in [("cubic", s_cubic), ("wendland2", s_wendland)] {
                assert!((0.44..0.53).contains(&s), "{name}, {dim}-D, h/dx = {hdx}: S = {s}");
            }
        }
    }
}

/// The fluid accelerations of a scene, with the overrides, evaluated at t = 0.
fn rates<const D: usize>(scene: &str, o: &[(String, String)]) -> Simulation<D> {
    Simulation::<D>::new(Scene::load(scene, o).unwrap()).unwrap()
}

#[test]
fn a_flat_surface_feels_no_surface_tension() {
    // A slab, periodic along x, free above and below: every layer's normals are parallel, so
    // κ = 0 and the rates equal those without σ to round-off.
    let base = |sigma: &str| {
        ov(&[
            ("sigma", sigma.into()),
            ("domain.min", "[0.0, -0.002]".into()),
            ("domain.max", "[0.001, 0.002]".into()),
            ("domain.periodic", "[true, false]".into()),
            ("dx", "5e-5".into()),
            ("block.0.min", "[0.0, -0.0005]".into()),
            ("block.0.max", "[0.001, 0.0005]".into()),
        ])
    };
    let with = rates::<2>("laplace-2d", &base("0.0728"));
    let without = rates::<2>("laplace-2d", &base("0"));
    let scale = 0.0728 / (1000.0 * 5e-5 * 5e-5); // σ/(ρ Δx²), the size of a surface force per unit mass
    for (a, b) in with.particles.a.iter().zip(&without.particles.a) {
        assert!((a - b).norm() < 1e-9 * scale, "|Δa| = {:e}", (a - b).norm());
    }
}

/// Particles of a smooth drop of radius `r`, spacing about `dx`: rings (2-D) or shells of
/// golden-spiral points (3-D) at radii r − (k + ½) dx, each particle of the same volume.
fn smooth_drop<const D: usize>(r: f64, dx: f64) -> Vec<Vector<D>> {
    let mut x = Vec::new();
    let layers = (r / dx).round() as usize;
    for k in 0..layers {
        let rk = r - (k as f64 + 0.5) * dx;
        let count = if D == 2 {
            (2.0 * std::f64::consts::PI * rk / dx).round().max(1.0) as usize
        } else {
            (4.0 * std::f64::consts::PI * rk * rk / (dx * dx)).round().max(1.0) as usize
        };
        for n in 0..count {
            let mut p = Vector::<D>::zeros();
            if D == 2 {
                let a = 2.0 * std::f64::consts::PI * (n as f64 + 0.5 * (k % 2) as f64) / count as f64;
                p[0] = rk * a.cos();
                p[1] = rk * a.sin();
            } else {
                let z = 1.0 - (2.0 * n as f64 + 1.0) / count as f64;
                let a = n as f64 * std::f64::consts::PI * (3.0 - 5f64.sqrt()) + k as f64;
                let s = (1.0 - z * z).sqrt();
                p[0] = rk * s * a.cos();
                p[1] = rk * s * a.sin();
                p[2] = rk * z;
            }
            x.push(p);
        }
    }
    x
}

/// Σ m a_σ·(−r̂) over a smooth drop of R = `res` Δx (a_σ the surface-tension part of the
/// rates) against ∮ σ κ dA: 2πσ per unit depth for a disc (κ = 1/R), 8πσR for a sphere
/// (κ = 2/R); and |Σ m a_σ| / Σ m |a_σ|.
fn inward_force<const D: usize>(scene: &str, kernel: (&str, &str), res: f64) -> (f64, f64) {
    let (r, dx) = (1e-3, 1e-3 / res);
    let drop = smooth_drop::<D>(r, dx);
    let ball = if D == 2 { std::f64::consts::PI * r * r } else { 4.0 / 3.0 * std::f64::consts::PI * r.powi(3) };
    let m = 1000.0 * ball / drop.len() as f64;
    let rates_of = |sigma: &str| {
        let o = [
            ("sigma", sigma.into()),
            ("dx", dx.to_string()),
            ("kernel", kernel.0.into()),
            ("h_over_dx", kernel.1.into()),
        ];
        let mut sim = rates::<D>(scene, &ov(&o));
        let mut p = sphjet::particles::Particles::<D>::default();
        for x in &drop {
            p.push(*x, Vector::<D>::zeros(), 1000.0, m, sphjet::particles::Kind::Fluid);
        }
        sim.particles = p;
        sim.evaluate().unwrap();
        // Back to creation order, so the two runs compare particle by particle.
        let p = &sim.particles;
        let mut by_id: Vec<(u64, Vector<D>, Vector<D>)> = (0..p.len()).map(|i| (p.id[i], p.x[i], p.a[i])).collect();
        by_id.sort_by_key(|e| e.0);
        by_id
    };
    let (with, without) = (rates_of("0.0728"), rates_of("0"));
    let (mut inward, mut total, mut magnitude) = (0.0, Vector::<D>::zeros(), 0.0);
    for ((_, x, a), (_, _, a0)) in with.iter().zip(&without) {
        let f = (a - a0) * m;
        inward -= f.dot(&x.normalize());
        total += f;
        magnitude += f.norm();
    }
    let exact = if D == 2 { 2.0 * std::f64::consts::PI * 0.0728 } else { 8.0 * std::f64::consts::PI * 0.0728 * r };
    (inward / exact, total.norm() / magnitude)
}

/// Errors |ratio − 1| of the integrated force over `ladder`: each below the last, the finest
/// below `finest`, and the observed order (log-log slope) between ½ and 2; the bias is the
/// O(h/R) excess of a curved surface's colour gradient over a flat one's, which the flat
/// normalisation S does not see.
fn check_ladder<const D: usize>(scene: &str, kernel: (&str, &str), ladder: &[f64], finest: f64) {
    let mut errors = Vec::new();
    for &res in ladder {
        let (ratio, net) = inward_force::<D>(scene, kernel, res);
        eprintln!("{D}-D drop, {kernel:?}, R = {res} dx: inward force / ∮σκ = {ratio:.4}, |net| / Σ|f| = {net:.2e}");
        // A symmetric drop: its surface forces cancel to the particle placement's asymmetry.
        assert!(net < 0.01, "R = {res} dx: net force / Σ|f| = {net:e}");
        errors.push((ratio - 1.0).abs());
    }
    for (k, w) in errors.windows(2).enumerate() {
        assert!(w[1] < w[0], "{D}-D: the error grows from R = {} to {} dx: {errors:?}", ladder[k], ladder[k + 1]);
    }
    let (a, b) = (ladder[0], ladder[ladder.len() - 1]);
    let order = (errors[0] / errors[errors.len() - 1]).ln() / (b / a).ln();
    assert!((0.5..2.0).contains(&order), "{D}-D: observed order {order} from {errors:?}");
    assert!(errors[errors.len() - 1] < finest, "{D}-D, R = {b} dx: error {}", errors[errors.len() - 1]);
}

#[test]
fn the_force_on_a_disc_integrates_to_sigma_kappa_over_its_perimeter() {
    // Measured: 6.0, 4.3, 2.3 % high at R = 10, 20, 40 dx.
    check_ladder::<2>("laplace-2d", ("cubic", "1.3"), &[10.0, 20.0, 40.0], 0.03);
}

#[test]
fn the_force_on_a_sphere_integrates_to_sigma_kappa_over_its_area() {
    // Measured: 5.8, 4.4, 3.7 % high at R = 8, 12, 16 dx with the cubic spline at h = 1.3 dx.
    check_ladder::<3>("laplace-3d", ("cubic", "1.3"), &[8.0, 12.0, 16.0], 0.04);
}

#[test]
fn the_same_with_the_3d_drops_kernel() {
    // The 3-D drop scenes' Wendland C2 at h = 1.75 dx (docs/model.md). Measured: 2.7, 2.0,
    // 1.6 % high at R = 8, 12, 16 dx, and a net force 100 times smaller than the cubic spline's.
    check_ladder::<3>("laplace-3d", ("wendland2", "1.75"), &[8.0, 12.0, 16.0], 0.02);
}

#[test]
fn without_sigma_nothing_changes_and_with_it_the_capillary_limit_joins_dt() {
    let off = Scene::load("laplace-2d", &ov(&[("sigma", "0".into())])).unwrap();
    let s_off = Simulation::<2>::new(off).unwrap();
    assert!(!s_off.model.active_terms().contains(&"surface_tension"));
    assert!(s_off.model.surface_tension.is_none());
    let on = Simulation::<2>::new(Scene::load("laplace-2d", &[]).unwrap()).unwrap();
    assert!(on.model.active_terms().contains(&"surface_tension"));
    let m = &on.model;
    let cap = capillary_dt(m.eos.rho0, m.h, 0.0728);
    // 0.25 sqrt(ρ h³/(2πσ)) by hand for h = 1.3 × 4.9237e-5 m.
    let h: f64 = 1.3 * 4.9237e-5;
    assert!((cap - 0.25 * (1000.0 * h.powi(3) / (2.0 * std::f64::consts::PI * 0.0728)).sqrt()).abs() < 1e-15);
    assert!(on.next_dt() <= cap);
    // A large σ makes the capillary limit the binding one.
    let strong = Scene::load("laplace-2d", &ov(&[("sigma", "50".into())])).unwrap();
    let s = Simulation::<2>::new(strong).unwrap();
    let cap = capillary_dt(s.model.eos.rho0, s.model.h, 50.0);
    assert_eq!(s.next_dt(), cap);
    assert!(s.dt_floor() <= s.scene.guards.min_dt_fraction * cap);
}
