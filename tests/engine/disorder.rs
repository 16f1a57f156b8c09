//! The disorder measure (`disorder.rs`): the grid pass against a brute-force scan, lattices
//! (strained or not, with or without pairs) read directly, a clumped state, and the optional
//! guard.

use sphjet::disorder::{measure_unsorted, Disorder, CLOSE_PAIR};
use sphjet::grid::GridSpec;
use sphjet::math::Vector;
use sphjet::particles::Kind;
use sphjet::{Scene, Simulation};

fn sim(set: &[(&str, &str)]) -> Simulation<2> {
    let mut ov: Vec<(String, String)> = vec![("dx".into(), "0.01".into())];
    ov.extend(set.iter().map(|(k, v)| (k.to_string(), v.to_string())));
    Simulation::new(Scene::load("dam-break-2d", &ov).unwrap()).unwrap()
}

/// Minimum distance / dx and close-pair fraction by scanning every pair: a fluid particle is
/// paired when its nearest neighbour is closer than CLOSE_PAIR times both its own spacing
/// sqrt(m/ρ) and its nearest neighbour on the far side, within the kernel support (the scene
/// is not periodic).
fn brute_force(s: &Simulation<2>) -> (f64, f64) {
    let p = &s.particles;
    let (dx, support) = (s.scene.dx, s.spec.support);
    let (mut min, mut close, mut n) = (f64::INFINITY, 0usize, 0usize);
    for i in 0..p.len() {
        if p.kind[i] != Kind::Fluid {
            continue;
        }
        n += 1;
        let near: Vec<_> =
            (0..p.len()).filter(|&j| j != i).map(|j| p.x[i] - p.x[j]).filter(|r| r.norm() < support).collect();
        let Some(r1) = near.iter().min_by(|a, b| a.norm().total_cmp(&b.norm())) else { continue };
        let far = near.iter().filter(|r| r.dot(r1) < 0.0).map(|r| r.norm()).fold(f64::INFINITY, f64::min);
        min = min.min(r1.norm());
        let own = (p.m[i] / p.rho[i]).sqrt();
        close += usize::from(far.is_finite() && r1.norm() < CLOSE_PAIR * far.min(own));
    }
    (min / dx, close as f64 / n as f64)
}

const DX: f64 = 0.01;

/// A lattice of n^D fluid particles with spacing `step[a]` · Δx along axis a, sheared by
/// `shear` (x += shear · y).
fn lattice<const D: usize>(n: usize, step: [f64; D], shear: f64) -> Vec<Vector<D>> {
    (0..n.pow(D as u32))
        .map(|k| {
            let mut x = Vector::<D>::from_fn(|a, _| ((k / n.pow(a as u32)) % n) as f64 * step[a] * DX);
            x[0] += shear * x[1];
            x
        })
        .collect()
}

/// The disorder of `x`, particles of volume `volume` Δx^D (the lattice's cell: its density),
/// with the kernel support of h = 1.3 Δx.
fn read<const D: usize>(x: &[Vector<D>], volume: f64) -> Disorder {
    let lo = std::array::from_fn(|a| x.iter().map(|p| p[a]).fold(f64::INFINITY, f64::min) - DX);
    let hi = std::array::from_fn(|a| x.iter().map(|p| p[a]).fold(f64::NEG_INFINITY, f64::max) + DX);
    let spec = GridSpec { support: 2.6 * DX, periodic: [false; D], lo, hi };
    let volumes = vec![volume * DX.powi(D as i32); x.len()];
    measure_unsorted(&spec, x, &vec![Kind::Fluid; x.len()], &volumes, DX).unwrap()
}

#[test]
fn an_ordered_lattice_reads_no_pairs_however_strained() {
    // Spacings in Δx: uniform compression and stretch, one axis compressed by 10, 20, 55 and
    // 70 %, a drop squeezed at constant area (0.45 × 1/0.45), and a shear.
    let cases_2d: [([f64; 2], f64); 9] = [
        ([0.45, 0.45], 0.0),
        ([0.8, 0.8], 0.0),
        ([1.5, 1.5], 0.0),
        ([1.0, 0.9], 0.0),
        ([1.0, 0.8], 0.0),
        ([1.0, 0.45], 0.0),
        ([1.0, 0.3], 0.0),
        ([1.0 / 0.45, 0.45], 0.0),
        ([1.0, 1.0], 0.7),
    ];
    for (step, shear) in cases_2d {
        let d = read(&lattice::<2>(30, step, shear), step[0] * step[1]);
        assert_eq!(d.close_pair_fraction, 0.0, "2-D lattice {step:?}, shear {shear}: {d:?}");
        let nearest = step.iter().copied().fold(f64::INFINITY, f64::min);
        if shear == 0.0 {
            assert!((d.min_pair_distance_over_dx - nearest).abs() < 1e-9, "{step:?}: {d:?}");
        }
    }
    // In 3-D: uniform compression, and rows a, 2a, 3a apart along z (the mean distance of the
    // six nearest neighbours is then twice the nearest).
    for step in [[0.45, 0.45, 0.45], [1.0, 1.0, 0.3], [1.0, 0.8, 0.3]] {
        let d = read(&lattice::<3>(12, step, 0.0), step.iter().product());
        assert_eq!(d.close_pair_fraction, 0.0, "3-D lattice {step:?}: {d:?}");
        // Against Δx, a compressed lattice has every particle within Δx/2 of another.
        assert!(step.iter().all(|&s| s >= 0.5) || d.min_pair_distance_over_dx < 0.5, "{step:?}: {d:?}");
    }
}

/// `x` (a lattice of n per axis, spacing `s` Δx along x) with the particles at lattice index
/// i ≡ 1 (mod 4) along x and ≡ 1 (mod 3) along the other axes, away from the edges, moved
/// along x to 0.3 s from their +x neighbour; the number moved.
fn pair_up<const D: usize>(x: &mut [Vector<D>], n: usize, s: f64) -> usize {
    let mut moved = 0;
    for (k, p) in x.iter_mut().enumerate() {
        let idx: Vec<usize> = (0..D).map(|a| (k / n.pow(a as u32)) % n).collect();
        let inner = idx.iter().all(|&i| i > 0 && i + 2 < n);
        if inner && idx[0] % 4 == 1 && idx[1..].iter().all(|&i| i % 3 == 1) {
            p[0] += 0.7 * s * DX;
            moved += 1;
        }
    }
    moved
}

#[test]
fn pairs_read_as_their_fraction_at_any_spacing() {
    // Both particles of each pair count: twice the fraction moved. Today's Δx/2 rule read
    // every particle of the compressed lattice as paired, and none of the stretched one's.
    for s in [0.45, 1.0, 2.0] {
        let n = 30;
        let mut x = lattice::<2>(n, [s, s], 0.0);
        let moved = pair_up(&mut x, n, s);
        let d = read(&x, s * s);
        assert_eq!(d.close_pair_fraction, 2.0 * moved as f64 / x.len() as f64, "spacing {s} Δx: {d:?}");
        assert!((d.min_pair_distance_over_dx - 0.3 * s).abs() < 1e-9, "{d:?}");
        // The same pairs in a lattice compressed along y only.
        let mut x = lattice::<2>(n, [s, 0.5 * s], 0.0);
        let moved_y = pair_up(&mut x, n, s);
        let d = read(&x, 0.5 * s * s);
        assert_eq!(d.close_pair_fraction, 2.0 * moved_y as f64 / x.len() as f64, "spacing {s} × {} Δx: {d:?}", 0.5 * s);
    }
    let n = 12;
    let mut x = lattice::<3>(n, [0.8; 3], 0.0);
    let moved = pair_up(&mut x, n, 0.8);
    assert!(moved > 20);
    assert_eq!(read(&x, 0.8f64.powi(3)).close_pair_fraction, 2.0 * moved as f64 / x.len() as f64);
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
