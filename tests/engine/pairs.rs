//! The pair pass (each pair once, terms added to both particles) against the gather pass it
//! replaced (every particle over all its neighbours): the same dρ/dt, dv/dt and XSPH sums to
//! round-off on walls, periodic boxes, nozzles and a sparse grid, with every term on and with
//! pressure alone; and bit-identical for any thread count.

use sphjet::kernel::{CubicSpline, Kernel};
use sphjet::math::Vector;
use sphjet::pairs::force_pass_pairs;
use sphjet::physics::force_pass_gather;
use sphjet::terms::{PairConstants, TermSet, Terms};
use sphjet::Simulation;

type Rates<const D: usize> = (Vec<Vector<D>>, Vec<f64>, Vec<Vector<D>>);

fn ov(pairs: &[(&str, &str)]) -> Vec<(String, String)> {
    pairs.iter().map(|(k, v)| (k.to_string(), v.to_string())).collect()
}

/// Every term the force loop has, on.
const ALL_TERMS: &[(&str, &str)] = &[
    ("artificial_stress", "paper"),
    ("viscosity", "0.001"),
    ("terms.laminar_viscosity", "true"),
    ("terms.artificial_viscosity.enabled", "true"),
    ("xsph", "true"),
    ("terms.density_diffusion.enabled", "true"),
];

/// A scene stepped `steps` times (disordered, moving), its state after the last evaluation.
fn stepped<const D: usize>(scene: &str, extra: &[(&str, &str)], steps: usize) -> Simulation<D> {
    let mut o = ov(ALL_TERMS);
    o.extend(ov(extra));
    let mut s = Simulation::<D>::from_scene(scene, &o).unwrap_or_else(|e| panic!("{scene}: {e}"));
    for _ in 0..steps {
        s.step().unwrap();
    }
    s
}

fn rates<T: TermSet, const D: usize>(s: &Simulation<D>, pairs: bool) -> Rates<D> {
    let c = PairConstants::<D>::new(&s.model);
    let k = CubicSpline::new(s.model.h, D);
    let n = s.particles.len();
    let (mut a, mut drho, mut xs) = (vec![Vector::<D>::zeros(); n], vec![0.0; n], vec![Vector::<D>::zeros(); n]);
    if pairs {
        force_pass_pairs::<CubicSpline, T, D>(&c, k, &s.grid, &s.particles, &mut a, &mut drho, &mut xs);
    } else {
        force_pass_gather::<CubicSpline, T, D>(&c, k, &s.grid, &s.particles, &mut a, &mut drho, &mut xs);
    }
    (a, drho, xs)
}

/// Largest difference relative to the largest magnitude of each output.
fn rel_diff<const D: usize>(x: &Rates<D>, y: &Rates<D>) -> [f64; 3] {
    let vec_diff = |u: &[Vector<D>], v: &[Vector<D>]| {
        let scale = u.iter().map(|a| a.norm()).fold(0.0, f64::max).max(1e-300);
        u.iter().zip(v).map(|(a, b)| (a - b).norm()).fold(0.0, f64::max) / scale
    };
    let scale = x.1.iter().map(|d| d.abs()).fold(0.0, f64::max).max(1e-300);
    let d = x.1.iter().zip(&y.1).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max) / scale;
    [vec_diff(&x.0, &y.0), d, vec_diff(&x.2, &y.2)]
}

/// The two passes agree to 1e-12 of each output's largest value, with all terms and with
/// pressure alone. A lost or doubled pair, a wrong sign on j's side or a wall pressure not
/// clamped moves some particle's rates by far more (checked by breaking each on purpose).
fn agree<const D: usize>(name: &str, s: &Simulation<D>) {
    type All = Terms<true, true, true, true, true>;
    type Pressure = Terms<false, false, false, false, false>;
    let fluid = s.particles.kind.iter().filter(|&&k| k == sphjet::particles::Kind::Fluid).count();
    assert!(fluid > 50, "{name}: only {fluid} fluid particles");
    for (label, d) in [
        ("all terms", rel_diff(&rates::<All, D>(s, true), &rates::<All, D>(s, false))),
        ("pressure only", rel_diff(&rates::<Pressure, D>(s, true), &rates::<Pressure, D>(s, false))),
    ] {
        assert!(d.iter().all(|&e| e < 1e-12), "{name}, {label}: relative differences (a, dρ, xsph) = {d:?}");
    }
}

#[test]
fn pairs_equal_gather_on_the_3d_dam_break_with_walls() {
    agree("dam-break-3d", &stepped::<3>("dam-break-3d", &[("dx", "0.04")], 20));
}

#[test]
fn pairs_equal_gather_on_the_2d_dam_break_unclamped_and_free_slip() {
    let s = stepped::<2>(
        "dam-break-2d",
        &[("dx", "0.02"), ("walls.clamp_negative_pressure", "false"), ("walls.slip", "free-slip")],
        30,
    );
    agree("dam-break-2d", &s);
}

#[test]
fn pairs_equal_gather_on_the_periodic_taylor_green_box() {
    agree("taylor-green-2d", &stepped::<2>("taylor-green-2d", &[("dx", "0.05")], 10));
}

#[test]
fn pairs_equal_gather_on_a_periodic_3d_box() {
    let s = stepped::<3>("benches/scenes/fluid-box-3d.toml", &[("dx", "0.025")], 5);
    agree("fluid-box-3d", &s);
}

#[test]
fn pairs_equal_gather_on_the_impinging_jets_sparse_grid() {
    // The full domain: with symmetry planes the grid held the images, removed after the step.
    let s = stepped::<3>("impinging-jets", &[("dx", "0.0004"), ("symmetry", "none")], 150);
    agree("impinging-jets", &s);
}

#[test]
fn pair_pass_is_bit_identical_for_any_thread_count() {
    type All = Terms<true, true, true, true, true>;
    identical_for_any_thread_count::<All, 3>(&stepped("dam-break-3d", &[("dx", "0.04")], 10));
    // Periodic on both axes, so on the last: three classes of slabs, slab 0 writing the last.
    let s = stepped::<2>("taylor-green-2d", &[("dx", "0.02")], 10);
    assert_eq!(s.grid.slab_colours(), 3);
    identical_for_any_thread_count::<All, 2>(&s);
}

fn identical_for_any_thread_count<T: TermSet, const D: usize>(s: &Simulation<D>) {
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| rates::<T, D>(s, true))
    };
    let one = run(1);
    for t in [2, 3, 7] {
        let r = run(t);
        let bits = |v: &Rates<D>| {
            let mut b: Vec<u64> = v.0.iter().chain(&v.2).flat_map(|x| x.iter().map(|c| c.to_bits())).collect();
            b.extend(v.1.iter().map(|d| d.to_bits()));
            b
        };
        assert!(bits(&r) == bits(&one), "{t} threads differ from 1 thread");
    }
}

/// The invariant the pair pass's parallel writes rest on: the slabs partition the sorted
/// particles in order; both particles of every pair (i, j > i) lie in one slab or in two
/// consecutive ones (or, across a periodic last axis, the first and the last); and the slabs of
/// one class (slab index mod `slab_colours`) never write the same particle: the slabs that the
/// pairs visited from one slab reach are disjoint from those reached from any other of its class.
#[test]
fn slabs_of_one_class_never_write_the_same_particle() {
    fn check<const D: usize>(name: &str, s: &Simulation<D>, periodic_last: bool) {
        let mut slabs = Vec::new();
        s.grid.layer_slabs(&mut slabs);
        assert_eq!(slabs, s.grid.slabs(), "{name}: the rebuild's slabs");
        let n = s.particles.len();
        assert_eq!(slabs.first().map(|r| r.0), Some(0), "{name}");
        assert_eq!(slabs.last().map(|r| r.1), Some(n), "{name}");
        assert!(slabs.windows(2).all(|w| w[0].1 == w[1].0 && w[0].0 <= w[0].1), "{name}: not a partition");
        let colours = s.grid.slab_colours();
        let slab_of = |i: usize| slabs.partition_point(|r| r.1 <= i);
        let last = slabs.len() - 1;
        let mut pairs = 0usize;
        // reach[s]: the slabs written by the pairs visited from slab s (its own included).
        let mut reach = vec![std::collections::BTreeSet::new(); slabs.len()];
        for i in 0..n {
            reach[slab_of(i)].insert(slab_of(i));
            s.grid.for_each_neighbor(&s.particles.x, i, |j, _, _| {
                if j > i {
                    pairs += 1;
                    let (a, b) = (slab_of(i), slab_of(j));
                    assert!(
                        b == a || b == a + 1 || (periodic_last && a == 0 && b == last),
                        "{name}: pair ({i}, {j}) in slabs {a} and {b}"
                    );
                    reach[a].insert(b);
                }
            });
        }
        // The pair pass runs the classes' slabs from slab_class: each slab once, in its class.
        let mut listed: Vec<u32> = (0..colours).flat_map(|c| s.grid.slab_class(c).to_vec()).collect();
        for c in 0..colours {
            assert!(s.grid.slab_class(c).iter().all(|&k| k as usize % colours == c), "{name}: class {c}");
        }
        listed.sort_unstable();
        assert_eq!(listed, (0..slabs.len() as u32).collect::<Vec<_>>(), "{name}: slab_class");
        for c in 0..colours {
            let mut writer = vec![None; slabs.len()];
            for a in (c..slabs.len()).step_by(colours) {
                for &b in &reach[a] {
                    if let Some(other) = writer[b] {
                        panic!("{name}: slabs {other} and {a} of class {c} (of {colours}) both write slab {b}");
                    }
                    writer[b] = Some(a);
                }
            }
        }
        assert!(pairs > 1000 && slabs.len() >= 4, "{name}: {pairs} pairs, {} slabs", slabs.len());
    }
    check("dam-break-3d", &stepped::<3>("dam-break-3d", &[("dx", "0.03")], 5), false);
    check("taylor-green-2d", &stepped::<2>("taylor-green-2d", &[("dx", "0.02")], 5), true);
    check("fluid-box-3d", &stepped::<3>("benches/scenes/fluid-box-3d.toml", &[("dx", "0.015")], 2), true);
}
