//! The disorder measure (`disorder.rs`): the grid pass against a brute-force scan, a lattice
//! against a clumped state, and the optional guard.

use sphjet::particles::Kind;
use sphjet::{Scene, Simulation};

fn sim(set: &[(&str, &str)]) -> Simulation<2> {
    let mut ov: Vec<(String, String)> = vec![("dx".into(), "0.01".into())];
    ov.extend(set.iter().map(|(k, v)| (k.to_string(), v.to_string())));
    Simulation::new(Scene::load("dam-break-2d", &ov).unwrap()).unwrap()
}

/// Minimum distance / dx and close-pair fraction by scanning every pair.
fn brute_force(s: &Simulation<2>) -> (f64, f64) {
    let p = &s.particles;
    let dx = s.scene.dx;
    let (mut min, mut close, mut n) = (f64::INFINITY, 0usize, 0usize);
    for i in 0..p.len() {
        if p.kind[i] != Kind::Fluid {
            continue;
        }
        n += 1;
        let m = (0..p.len()).filter(|&j| j != i).map(|j| (p.x[i] - p.x[j]).norm()).fold(f64::INFINITY, f64::min);
        min = min.min(m);
        close += usize::from(m < 0.5 * dx);
    }
    (min / dx, close as f64 / n as f64)
}

/// Every other fluid particle of the column moved to 0.2 dx from its right-hand neighbour.
fn clump(s: &mut Simulation<2>) {
    let dx = s.scene.dx;
    let p = &mut s.particles;
    let fluid: Vec<usize> = (0..p.len()).filter(|&i| p.kind[i] == Kind::Fluid).collect();
    for &i in &fluid {
        let col = ((p.x[i][0] - 0.5 * dx) / dx).round() as i64;
        if col % 2 == 0 {
            p.x[i][0] += 0.8 * dx;
        }
    }
}

#[test]
fn a_lattice_has_its_spacing_and_no_close_pair() {
    let s = sim(&[]);
    let d = s.disorder();
    let (min, frac) = brute_force(&s);
    assert!((d.min_pair_distance_over_dx - min).abs() < 1e-12, "{d:?} against {min}");
    assert!((d.min_pair_distance_over_dx - 1.0).abs() < 1e-9, "{d:?}");
    assert_eq!((d.close_pair_fraction, frac), (0.0, 0.0));
    assert_eq!(s.diagnostics().disorder, d);
}

#[test]
fn a_clumped_state_is_told_apart_and_matches_brute_force() {
    let mut s = sim(&[]);
    clump(&mut s);
    let d = s.disorder();
    let (min, frac) = brute_force(&s);
    assert!((d.min_pair_distance_over_dx - min).abs() < 1e-9, "{d:?} against {min}");
    assert!((d.close_pair_fraction - frac).abs() < 1e-12, "{d:?} against {frac}");
    assert!((d.min_pair_distance_over_dx - 0.2).abs() < 1e-6, "{d:?}");
    // Every fluid particle of an even column and its partner: most of the column.
    assert!(d.close_pair_fraction > 0.9, "{d:?}");
}

#[test]
fn after_steps_the_measure_matches_brute_force() {
    let mut s = sim(&[]);
    s.run_until(1.0, Some(200), |_| true).unwrap();
    let d = s.disorder();
    let (min, frac) = brute_force(&s);
    assert!(
        (d.min_pair_distance_over_dx - min).abs() < 1e-12 && d.close_pair_fraction == frac,
        "{d:?} against {min}, {frac}"
    );
}

#[test]
fn the_guard_trips_on_pairing_and_names_itself() {
    let mut s = sim(&[("guards.min_pair_fraction", "0.2")]);
    s.run_until(1.0, Some(3), |_| true).unwrap();
    clump(&mut s);
    let e = s.run_until(1.0, Some(5), |_| true).expect_err("the clumped state must trip the guard").to_string();
    assert!(e.starts_with("step 4, t = "), "{e}");
    assert!(e.contains("above guards.min_pair_fraction = 0.2"), "{e}");
}

#[test]
fn the_guard_refuses_a_bad_fraction() {
    for bad in ["0", "1.5", "nan"] {
        let e = Scene::load("dam-break-2d", &[("guards.min_pair_fraction".into(), bad.into())])
            .expect_err("a fraction outside (0, 1] must be refused")
            .to_string();
        assert!(e.contains("guards.min_pair_fraction: expected a fraction in (0, 1]"), "{e}");
    }
}
