//! The cell-grid neighbour search against the brute-force reference: the same set of j and the
//! same x_ij for every particle, for random clouds (proptest) in 2-D and 3-D, open and periodic
//! axes in any combination, dense and sparse grids, and hand-made adversarial layouts (pairs
//! exactly one support apart, points on cell edges, across periodic edges, duplicates).
//!
//! The grid is used as the simulation uses it: `rebuild` on the unsorted positions, permute the
//! positions by `perm`, then query with sorted indices. The brute force runs on the same sorted
//! positions, so both sides speak of the same indices. Random clouds also mark their last
//! points as mirror images (`rebuild_with_images`): images must sort after every real point,
//! the slabs must hold the real points alone, and every query must still see all neighbours.

use nalgebra::SVector;
use proptest::prelude::*;
use sphjet::grid::{brute_force_neighbors, Grid, GridSpec};

type V<const D: usize> = SVector<f64, D>;

/// x_ij agreement. Both sides compute x_i − x_j exactly as written on open axes; across a
/// periodic edge the grid adds the period to x_i before subtracting and the brute force adds it
/// after, which can differ by an ulp of the larger operand: 1e-12 relative to the coordinate
/// scale (domain extent) covers that and nothing else.
fn xij_tol(spec_scale: f64) -> f64 {
    1e-12 * spec_scale.max(1.0)
}

/// Sorted positions and, for each sorted i, the neighbours (j, x_ij) in j order.
fn grid_lists<const D: usize>(
    grid: &mut Grid<D>,
    spec: &GridSpec<D>,
    x: &[V<D>],
) -> (Vec<V<D>>, Vec<Vec<(usize, V<D>)>>) {
    grid_lists_with_images(grid, spec, x, x.len())
}

/// [`grid_lists`] with the points from `n_real` on given to the grid as mirror images.
fn grid_lists_with_images<const D: usize>(
    grid: &mut Grid<D>,
    spec: &GridSpec<D>,
    x: &[V<D>],
    n_real: usize,
) -> (Vec<V<D>>, Vec<Vec<(usize, V<D>)>>) {
    grid.rebuild_with_images(spec, x, n_real).expect("rebuild");
    let n = x.len();
    assert_eq!(grid.perm.len(), n, "perm has one entry per particle");
    let mut seen = vec![false; n];
    for &p in &grid.perm {
        assert!(!seen[p as usize], "perm repeats index {p}");
        seen[p as usize] = true;
    }
    assert_eq!(grid.has_images(), n_real < n);
    assert!(grid.perm[..n_real].iter().all(|&p| (p as usize) < n_real), "an image sorted among the real points");
    // The slabs tile the real points, in order.
    let mut next = 0;
    for &(lo, hi) in grid.slabs() {
        assert_eq!(lo, next, "slabs are not contiguous");
        assert!(hi >= lo);
        next = hi;
    }
    assert_eq!(next, n_real, "the slabs do not end at the last real point");
    let xs: Vec<V<D>> = grid.perm.iter().map(|&k| x[k as usize]).collect();
    let lists = (0..n)
        .map(|i| {
            let mut l = Vec::new();
            grid.for_each_neighbor(&xs, i, |j, xij, r2| {
                // r² handed to the callback is |x_ij|² of the x_ij handed with it.
                assert_eq!(r2, xij.norm_squared());
                l.push((j, xij));
            });
            l.sort_by_key(|e| e.0);
            l
        })
        .collect();
    (xs, lists)
}

/// Check the grid against the brute force for every particle; returns (pairs that agree,
/// marginal pairs). Membership is compared exactly except in a band of rounding width around
/// the support radius, where two effects let the lists differ legitimately or by a known
/// defect: (1) across a periodic edge the grid forms (x_i + L) − x_j and the brute force
/// (x_i − x_j) + L, which round apart by an ulp of the coordinates; (2) the grid's cell
/// assignment rounds (with cells exactly one support wide this hid pairs within ~ulp(x) inside
/// the radius; see `pairs_just_inside_the_radius_two_cells_apart`, now fixed in the grid).
/// Both are bounded by a few ulps of the coordinate scale in |x_ij|, i.e. |r² − s²| ≤
/// 64 ε · scale · s. Such pairs may appear in either list and are counted as marginal; a pair
/// missing anywhere else fails the test.
fn check_against_brute<const D: usize>(
    grid: &mut Grid<D>,
    spec: &GridSpec<D>,
    x: &[V<D>],
) -> Result<(usize, usize), TestCaseError> {
    check_against_brute_with_images(grid, spec, x, x.len())
}

/// [`check_against_brute`] with the points from `n_real` on given as mirror images.
fn check_against_brute_with_images<const D: usize>(
    grid: &mut Grid<D>,
    spec: &GridSpec<D>,
    x: &[V<D>],
    n_real: usize,
) -> Result<(usize, usize), TestCaseError> {
    let (xs, lists) = grid_lists_with_images(grid, spec, x, n_real);
    let scale = (0..D)
        .map(|a| spec.hi[a].abs().max(spec.lo[a].abs()))
        .fold(0.0, f64::max)
        .max(x.iter().flat_map(|p| p.iter().map(|c| c.abs())).fold(0.0, f64::max));
    let tol = xij_tol(scale);
    let s2 = spec.support * spec.support;
    let marginal =
        |d: &V<D>| (d.norm_squared() - s2).abs() <= 64.0 * f64::EPSILON * scale.max(spec.support) * spec.support;
    let mut pairs = 0;
    let mut marginal_pairs = 0;
    // The grid's own lists are symmetric: j ∈ N(i) ⇔ i ∈ N(j), with x_ji = −x_ij (to the
    // periodic-shift rounding; exactly-on-radius pairs across a periodic edge may round apart).
    for i in 0..xs.len() {
        for &(j, xij) in &lists[i] {
            match lists[j].binary_search_by_key(&i, |e| e.0) {
                Ok(k) => {
                    let xji = lists[j][k].1;
                    prop_assert!((xij + xji).amax() <= tol, "x_ij {:?} vs x_ji {:?}", xij, xji);
                }
                Err(_) => prop_assert!(marginal(&xij), "i={} lists j={} but j does not list i (x_ij {:?})", i, j, xij),
            }
        }
    }
    for i in 0..xs.len() {
        let mut brute = brute_force_neighbors(spec, &xs, i);
        brute.sort_by_key(|e| e.0);
        let got = &lists[i];
        // Self is always visited, with x_ii = 0 exactly.
        let me = got.iter().filter(|e| e.0 == i).collect::<Vec<_>>();
        prop_assert_eq!(me.len(), 1, "particle {} must visit itself exactly once", i);
        prop_assert!(me[0].1.iter().all(|c| *c == 0.0), "x_ii = {:?}", me[0].1);
        // No j twice (each neighbour through one periodic image only).
        for w in got.windows(2) {
            prop_assert!(w[0].0 != w[1].0, "particle {} visits {} twice", i, w[0].0);
        }
        let (mut a, mut b) = (0, 0);
        while a < got.len() || b < brute.len() {
            match (got.get(a), brute.get(b)) {
                (Some(g), Some(r)) if g.0 == r.0 => {
                    let err = (g.1 - r.1).amax();
                    prop_assert!(err <= tol, "i={} j={}: grid x_ij {:?} vs brute {:?}", i, g.0, g.1, r.1);
                    a += 1;
                    b += 1;
                    pairs += 1;
                }
                (Some(g), r) if r.is_none_or(|r| g.0 < r.0) => {
                    prop_assert!(
                        marginal(&g.1),
                        "i={}: grid has j={} (x_ij {:?}, r²={:e} vs support² {:e}), brute force does not",
                        i,
                        g.0,
                        g.1,
                        g.1.norm_squared(),
                        s2
                    );
                    marginal_pairs += 1;
                    a += 1;
                }
                (_, Some(r)) => {
                    prop_assert!(
                        marginal(&r.1),
                        "i={}: brute force has j={} (x_ij {:?}, r={:e}, support {:e}), grid misses it",
                        i,
                        r.0,
                        r.1,
                        r.1.norm(),
                        spec.support
                    );
                    marginal_pairs += 1;
                    b += 1;
                }
                _ => unreachable!(),
            }
        }
    }
    Ok((pairs, marginal_pairs))
}

/// Deterministic generator for the hand-made cases (SplitMix64).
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

/// A random case: the box (in supports) and flags, and the points as fractions.
#[derive(Debug, Clone)]
struct Case<const D: usize> {
    periodic: [bool; D],
    /// Box length per axis in supports.
    len: [f64; D],
    lo: [f64; D],
    support: f64,
    /// Points as fractions of the box (dense) or cluster offsets (sparse).
    frac: Vec<[f64; D]>,
    /// Round coordinates to multiples of support / snap (ties on the radius, cell edges,
    /// duplicates); 0 = no rounding.
    snap: u32,
    sparse: bool,
    /// Cluster centres (fractions of the box) for the sparse layout.
    centres: Vec<[f64; D]>,
    /// Share of the points (the last ones) given to the grid as mirror images.
    images: f64,
}

fn case_strategy<const D: usize>(sparse: bool) -> impl Strategy<Value = Case<D>> {
    // Periodic axes need a little over 3 supports (see `shortest_periodic_axis`).
    let len = if sparse { 2000.0..20000.0 } else { 3.001..9.0 };
    (
        prop::array::uniform::<_, D>(any::<bool>()),
        prop::array::uniform::<_, D>(len),
        prop::array::uniform::<_, D>(-50.0..50.0f64),
        prop_oneof![Just(0.25), Just(1.0), 0.01..2.0f64],
        prop::collection::vec(prop::array::uniform::<_, D>(0.0..1.0f64), 1..250),
        prop_oneof![Just(0u32), Just(1), Just(2), Just(4)],
        prop::collection::vec(prop::array::uniform::<_, D>(0.0..1.0f64), 1..6),
        prop_oneof![Just(0.0), 0.0..=1.0f64],
    )
        .prop_map(move |(periodic, len, lo, support, frac, snap, centres, images)| Case {
            periodic,
            len,
            lo,
            support,
            frac,
            snap,
            sparse,
            centres,
            images,
        })
}

fn realise<const D: usize>(c: &Case<D>) -> (GridSpec<D>, Vec<V<D>>) {
    let mut lo = [0.0; D];
    let mut hi = [0.0; D];
    for a in 0..D {
        // The domain box: open axes ignore it, periodic axes wrap in it.
        lo[a] = (c.lo[a] * c.support * 4.0).round() / 4.0;
        hi[a] = lo[a] + c.len[a] * c.support;
    }
    let spec = GridSpec { support: c.support, periodic: c.periodic, lo, hi };
    let mut x = Vec::with_capacity(c.frac.len());
    for (k, f) in c.frac.iter().enumerate() {
        let mut p = V::<D>::zeros();
        for a in 0..D {
            let base = if c.sparse {
                // Clusters a few supports wide, far apart in a huge box: the sparse path.
                let centre = lo[a] + c.centres[k % c.centres.len()][a] * (hi[a] - lo[a]);
                centre + (f[a] - 0.5) * 4.0 * c.support
            } else {
                lo[a] + f[a] * (hi[a] - lo[a])
            };
            p[a] = if c.snap > 0 {
                let q = c.support / c.snap as f64;
                lo[a] + ((base - lo[a]) / q).round() * q
            } else {
                base
            };
        }
        // As the simulation does: periodic coordinates live in [lo, hi).
        Grid::wrap(&spec, &mut p);
        x.push(p);
    }
    (spec, x)
}

fn run_case<const D: usize>(c: &Case<D>) -> Result<(), TestCaseError> {
    let (spec, x) = realise(c);
    let mut grid = Grid::<D>::new();
    // Build once on a different cloud first, so stale buffers from an earlier rebuild (dense
    // lookup table, segments, cell lists) would show.
    let warm_len = if c.sparse { 4.5 } else { 3000.0 };
    let (spec2, x2) = realise(&Case { sparse: !c.sparse, len: [warm_len; D], ..c.clone() });
    grid.rebuild(&spec2, &x2).expect("warm-up rebuild");
    let n_real = x.len() - (c.images * x.len() as f64).floor() as usize;
    check_against_brute_with_images(&mut grid, &spec, &x, n_real)?;
    Ok(())
}

proptest! {
    // 64 cases per configuration keeps the file well under a second; PROPTEST_CASES raises it.
    #![proptest_config(ProptestConfig {
        cases: std::env::var("PROPTEST_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(64),
        ..ProptestConfig::default()
    })]

    #[test]
    fn grid_equals_brute_force_2d_dense(c in case_strategy::<2>(false)) { run_case(&c)?; }

    #[test]
    fn grid_equals_brute_force_2d_sparse(c in case_strategy::<2>(true)) { run_case(&c)?; }

    #[test]
    fn grid_equals_brute_force_3d_dense(c in case_strategy::<3>(false)) { run_case(&c)?; }

    #[test]
    fn grid_equals_brute_force_3d_sparse(c in case_strategy::<3>(true)) { run_case(&c)?; }
}

fn spec<const D: usize>(support: f64, periodic: [bool; D], lo: [f64; D], hi: [f64; D]) -> GridSpec<D> {
    GridSpec { support, periodic, lo, hi }
}

fn neighbours_of<const D: usize>(spec: &GridSpec<D>, x: &[V<D>]) -> (Vec<V<D>>, Vec<Vec<(usize, V<D>)>>) {
    let mut g = Grid::new();
    grid_lists(&mut g, spec, x)
}

/// Pairs exactly one support apart (exactly representable: powers of two) are excluded by both
/// (r² < support² is strict), and pairs one ulp closer are included.
#[test]
fn pairs_exactly_on_the_support_radius() {
    let s = 0.25;
    for periodic in [[false, false], [true, false], [false, true], [true, true]] {
        // Lattice of spacing s over a 6s box: every non-self pair is at ≥ s, so nobody has a
        // neighbour but itself.
        let mut x = Vec::new();
        for i in 0..6 {
            for j in 0..6 {
                x.push(V::<2>::new(i as f64 * s, j as f64 * s));
            }
        }
        let sp = spec(s, periodic, [0.0, 0.0], [6.0 * s, 6.0 * s]);
        let (pairs, marg) = check_against_brute(&mut Grid::new(), &sp, &x).unwrap();
        assert_eq!(marg, 0, "exact arithmetic: no marginal pairs");
        assert_eq!(pairs, x.len(), "only self pairs at spacing == support (periodic {periodic:?})");
        // Now one point moved one ulp towards its +x neighbour: exactly one new pair each way.
        let k = 2 * 6 + 3; // (i=2, j=3)
        x[k][0] = f64::from_bits((2.0 * s).to_bits() + 1); // a hair past 2s, towards 3s
        let (pairs, marg) = check_against_brute(&mut Grid::new(), &sp, &x).unwrap();
        assert_eq!(marg, 0);
        assert_eq!(pairs, x.len() + 2, "the pair one ulp inside the radius is found (periodic {periodic:?})");
    }
}

/// The same on a 3-D lattice, and across the periodic edge where the distance is only exact
/// through the wrap: x = lo + s/2 and x = hi − s/2 with period 4s are one support apart.
#[test]
fn pairs_exactly_on_the_radius_across_periodic_edges() {
    let s = 0.5;
    let lo = [-1.0, 0.0, 2.0];
    let hi = [lo[0] + 4.0 * s, lo[1] + 4.0 * s, lo[2] + 4.0 * s];
    for mask in 0..8u32 {
        let periodic = [mask & 1 != 0, mask & 2 != 0, mask & 4 != 0];
        let sp = spec(s, periodic, lo, hi);
        let mut x = Vec::new();
        for i in 0..4 {
            for j in 0..4 {
                for k in 0..4 {
                    x.push(V::<3>::new(
                        lo[0] + (i as f64 + 0.5) * s,
                        lo[1] + (j as f64 + 0.5) * s,
                        lo[2] + (k as f64 + 0.5) * s,
                    ));
                }
            }
        }
        let (pairs, marg) = check_against_brute(&mut Grid::new(), &sp, &x).unwrap();
        assert_eq!(marg, 0, "power-of-two coordinates: the wrap is exact");
        assert_eq!(pairs, x.len(), "spacing == support: self pairs only (periodic {periodic:?})");
    }
}

/// Points on cell edges: coordinates at exact multiples of the support from the lowest point
/// (the grid's origin on open axes) land on the lower edge of their cell; with a half-support
/// lattice each has its 8 (2-D) axis and diagonal neighbours at s/2 and s/√2 inside the radius.
#[test]
fn points_on_cell_edges() {
    for s in [0.25, 0.1, 0.37] {
        for periodic in [[false, false], [true, true]] {
            let mut x = Vec::new();
            let n = 12;
            for i in 0..n {
                for j in 0..n {
                    x.push(V::<2>::new(1.0 + i as f64 * 0.5 * s, -3.0 + j as f64 * 0.5 * s));
                }
            }
            let sp = spec(s, periodic, [1.0, -3.0], [1.0 + n as f64 * 0.5 * s, -3.0 + n as f64 * 0.5 * s]);
            let x: Vec<_> = x
                .into_iter()
                .map(|mut p| {
                    Grid::wrap(&sp, &mut p);
                    p
                })
                .collect();
            let (pairs, _) = check_against_brute(&mut Grid::new(), &sp, &x).unwrap();
            if periodic == [true, true] {
                // Each point: itself, 4 at s/2, 4 at s/√2, 4 at s (excluded or marginal) → 9.
                assert!(pairs >= 9 * x.len() && pairs <= 13 * x.len(), "{pairs}");
            }
        }
    }
}

/// Points a hair inside the two ends of a periodic axis are neighbours through the wrap, with
/// x_ij the short way round; on an open axis they are not neighbours at all.
#[test]
fn neighbours_across_the_periodic_edge() {
    let s = 0.1;
    let (lo, hi) = (-0.35, 0.55); // 9 supports, not a power of two
    let eps = 1e-9;
    let x = vec![
        V::<2>::new(lo + eps, 0.2),
        V::<2>::new(hi - eps, 0.2),
        V::<2>::new(hi - 0.05, 0.2 + 0.05),
        V::<2>::new(0.1, 0.1),
    ];
    let sp = spec(s, [true, false], [lo, -1.0], [hi, 1.0]);
    let (xs, lists) = neighbours_of(&sp, &x);
    check_against_brute(&mut Grid::new(), &sp, &x).unwrap();
    let find = |p: V<2>| xs.iter().position(|q| *q == p).unwrap();
    let a = find(x[0]);
    let b = find(x[1]);
    let c = find(x[2]);
    let la: Vec<usize> = lists[a].iter().map(|e| e.0).collect();
    assert!(la.contains(&b) && la.contains(&c), "{la:?}");
    let xab = lists[a].iter().find(|e| e.0 == b).unwrap().1;
    // x_a − x_b the short way: +2ε (a sits just above lo, b just below hi ≡ lo).
    assert!((xab[0] - 2.0 * eps).abs() < 1e-15 && xab[1] == 0.0, "x_ab = {xab:?}");
    // The open-axis version: far apart.
    let sp_open = spec(s, [false, false], [lo, -1.0], [hi, 1.0]);
    let (xs, lists) = neighbours_of(&sp_open, &x);
    check_against_brute(&mut Grid::new(), &sp_open, &x).unwrap();
    let a = xs.iter().position(|q| *q == x[0]).unwrap();
    assert_eq!(lists[a].len(), 1, "only itself on an open axis");
}

/// Periodic axes just over 3 supports long (the shortest the grid takes: it needs 3 cells of at
/// least one support): every cell neighbours every other, and each particle must still be
/// visited once, through the nearest image.
#[test]
fn shortest_periodic_axis() {
    let s = 1.0;
    let len = 3.0 * (1.0 + 1e-6);
    let mut rng = Rng(7);
    for _ in 0..20 {
        let x: Vec<V<2>> = (0..40).map(|_| V::<2>::new(len * rng.next(), len * rng.next())).collect();
        let sp = spec(s, [true, true], [0.0, 0.0], [len, len]);
        check_against_brute(&mut Grid::new(), &sp, &x).unwrap();
    }
    // Shorter than 3 supports is refused with an input error naming the domain.
    let sp = spec(s, [true, false], [0.0, 0.0], [2.9, 3.0]);
    match Grid::<2>::new().rebuild(&sp, &[V::<2>::new(1.0, 1.0)]) {
        Err(sphjet::Error::Input { field, .. }) => assert_eq!(field, "domain"),
        other => panic!("expected an input error, got {other:?}"),
    }
    // So is one of more cells than a key holds (a fuzzed scene had a 1e308 m period, and the
    // pair pass's slab loop ran over its layers without end).
    let sp = spec(s, [false, true], [0.0, -1e308], [3.0, 1.0]);
    match Grid::<2>::new().rebuild(&sp, &[V::<2>::new(1.0, 0.5)]) {
        Err(sphjet::Error::Input { field, message }) => {
            assert_eq!(field, "domain");
            assert!(message.contains("periodic axis 1"), "{message}");
        }
        other => panic!("expected an input error, got {other:?}"),
    }
}

/// Scene validation accepts a periodic axis of at least 3 supports (6h), so the grid must take
/// one of exactly 3 supports too. Since the grid's cells became support · (1 + 1e-9) wide it
/// counts floor(3 / (1 + 1e-9)) = 2 cells and refuses the length it is told is allowed.
#[test]
fn periodic_axis_of_exactly_three_supports() {
    // Through a scene: h = 1.5 dx, periodic axes of 9 dx = 6h (exact in binary), which
    // `Scene::parse` accepts; building it must then work too.
    let text = r#"
name = "six-h"
dim = 2
dx = 0.25
h_over_dx = 1.5
[domain]
min = [0.0, 0.0]
max = [2.25, 2.25]
periodic = [true, true]
[fluid]
rho0 = 1000.0
[eos]
v_ref = 1.0
[time]
t_end = 1.0
[[block]]
min = [0.0, 0.0]
max = [2.25, 2.25]
"#;
    let scene = sphjet::Scene::parse("six-h", text, &[]).expect("a periodic axis of 6h passes validation");
    sphjet::Simulation::<2>::new(scene).expect("and must then build");
    // The grid alone.
    let s = 0.25; // exact in binary: len = 0.75 is exactly 3 supports
    let sp = spec(s, [true, false], [0.0, 0.0], [3.0 * s, 1.0]);
    let x: Vec<V<2>> = (0..12).map(|k| V::<2>::new(k as f64 * 0.0625, 0.5)).collect();
    check_against_brute(&mut Grid::new(), &sp, &x).unwrap();
}

/// Duplicates: coincident points are mutual neighbours with x_ij = 0, each listed once.
#[test]
fn duplicate_points() {
    let s = 0.2;
    let mut x = Vec::new();
    for _ in 0..5 {
        x.push(V::<3>::new(0.1, 0.1, 0.1));
    }
    for _ in 0..3 {
        x.push(V::<3>::new(0.1 + 0.5 * s, 0.1, 0.1));
    }
    x.push(V::<3>::new(5.0, 5.0, 5.0));
    for periodic in [[false; 3], [true, false, true]] {
        let sp = spec(s, periodic, [0.0; 3], [6.0; 3]);
        let (pairs, marg) = check_against_brute(&mut Grid::new(), &sp, &x).unwrap();
        assert_eq!(marg, 0);
        // 8 mutually close points (all pairs, self included: 64) and one loner.
        assert_eq!(pairs, 64 + 1);
    }
    // All points at one spot, 2-D, periodic box.
    let x = vec![V::<2>::new(0.5, 0.5); 30];
    let sp = spec(0.1, [true, true], [0.0; 2], [1.0; 2]);
    let (pairs, _) = check_against_brute(&mut Grid::new(), &sp, &x).unwrap();
    assert_eq!(pairs, 900);
}

/// Empty and single-particle inputs work and reuse of one grid across sizes is safe.
#[test]
fn empty_single_and_reuse() {
    let sp = spec(0.1, [false, true], [0.0; 2], [1.0; 2]);
    let mut g = Grid::<2>::new();
    g.rebuild(&sp, &[]).expect("empty rebuild");
    assert!(g.perm.is_empty());
    let (pairs, _) = check_against_brute(&mut g, &sp, &[V::<2>::new(0.3, 0.999)]).unwrap();
    assert_eq!(pairs, 1);
    let mut rng = Rng(11);
    for n in [500usize, 3, 2000, 1] {
        let x: Vec<V<2>> = (0..n).map(|_| V::<2>::new(rng.next() * 2.0 - 0.5, rng.next())).collect();
        check_against_brute(&mut g, &sp, &x).unwrap();
    }
}

/// One `NeighbourCells` cache kept across particles visited in any order and across rebuilds
/// (the same cell key may mean other particles after a rebuild, or in another grid) gives
/// exactly the neighbours of an uncached query.
#[test]
fn neighbour_cells_cache_follows_cells_rebuilds_and_grids() {
    let sp = spec(0.1, [true, false, false], [0.0; 3], [1.0, 0.5, 0.5]);
    let mut rng = Rng(5);
    let mut cells = sphjet::grid::NeighbourCells::default();
    let mut other = Grid::<3>::new();
    let y: Vec<V<3>> = (0..300).map(|_| V::<3>::new(rng.next(), rng.next() * 0.5, rng.next() * 0.5)).collect();
    other.rebuild(&sp, &y).expect("rebuild");
    let mut g = Grid::<3>::new();
    for round in 0..3 {
        let n = 400 + 300 * round;
        let x: Vec<V<3>> = (0..n).map(|_| V::<3>::new(rng.next(), rng.next() * 0.5, rng.next() * 0.5)).collect();
        g.rebuild(&sp, &x).expect("rebuild");
        let xs: Vec<V<3>> = g.perm.iter().map(|&k| x[k as usize]).collect();
        // Sorted order (the cache hits), then a stride that changes cell almost every query.
        for i in (0..n).chain((0..n).map(|k| (k * 37) % n)) {
            let (mut cached, mut fresh) = (Vec::new(), Vec::new());
            g.for_each_neighbor_with(&xs, i, &mut cells, |j, _, _| cached.push(j));
            g.for_each_neighbor(&xs, i, |j, _, _| fresh.push(j));
            assert_eq!(cached, fresh, "round {round}, particle {i}");
            // A query on another grid in between must not leave its cell behind.
            other.for_each_neighbor_with(&y, i % y.len(), &mut cells, |_, _, _| {});
        }
    }
}

/// `Grid::wrap` keeps periodic coordinates in [lo, hi), even for values a hair below lo whose
/// naive wrap rounds to hi, and leaves open axes alone.
#[test]
fn wrap_lands_in_the_half_open_box() {
    let sp = spec(0.1, [true, false], [-0.3, 0.0], [0.7, 1.0]);
    // One ulp below lo and below hi, and ordinary values either side.
    let below = |x: f64| if x > 0.0 { f64::from_bits(x.to_bits() - 1) } else { f64::from_bits(x.to_bits() + 1) };
    for v in [-0.3, 0.7, below(-0.3), below(0.7), below(-1.3), below(1.7), -0.31, 0.71, 12.345, -7.77] {
        let mut p = V::<2>::new(v, 5.0);
        Grid::wrap(&sp, &mut p);
        assert!(p[0] >= -0.3 && p[0] < 0.7, "wrap({v}) = {}", p[0]);
        assert_eq!(p[1], 5.0, "open axis untouched");
        let period = 1.0;
        let k = ((v - p[0]) / period).round();
        assert!((v - p[0] - k * period).abs() < 1e-12, "wrap({v}) = {} is not v mod L", p[0]);
    }
}

/// Next double towards +∞ / −∞ (f64::next_up/next_down need Rust 1.86; the crate says 1.85).
fn next_up(x: f64) -> f64 {
    if x == 0.0 {
        f64::from_bits(1)
    } else if x > 0.0 {
        f64::from_bits(x.to_bits() + 1)
    } else {
        f64::from_bits(x.to_bits() - 1)
    }
}
fn next_down(x: f64) -> f64 {
    -next_up(-x)
}

/// Pairs just inside the support radius that straddle two cell boundaries: x_i is the last
/// double that floor((x − origin) · (1/support)) puts in cell k − 1 and x_j the first it puts
/// in cell k + 1. With cells exactly one support wide (the grid before commit 4af7970) such a
/// pair, up to ~ulp(x) inside the radius, sat two cells apart and was missed; with the dam-break-2d
/// support and origin −0.05 m the first was at x ≈ −0.012, r = support · (1 − 2.2e-16). The
/// grid now makes cells a hair wider than the support; this pins that down. Strict comparison,
/// no marginal band.
#[test]
fn pairs_just_inside_the_radius_two_cells_apart() {
    let s = 2.0 * 1.3 * 0.00365; // dam-break-2d: 2h
    let inv = 1.0 / s; // the grid's inv_cell on open axes
    let mut inside = 0;
    let mut missed = 0;
    let mut example = None;
    for o in [-0.05, -123.456] {
        let cell = |x: f64| ((x - o) * inv).floor() as i64;
        // First double in cell ≥ k.
        let first_in = |k: i64| {
            let mut x = o + k as f64 * s;
            while cell(x) >= k {
                x = next_down(x);
            }
            while cell(x) < k {
                x = next_up(x);
            }
            x
        };
        let mut x = vec![V::<2>::new(o, 0.0)]; // the lowest point: the grid origin on axis 0
        for (n, k) in (1..300i64).chain((1000..20_000).step_by(97)).enumerate() {
            let xi = next_down(first_in(k)); // last double of cell k − 1
            let xj = first_in(k + 1); // first double of cell k + 1
            if (xj - xi) * (xj - xi) < s * s {
                inside += 1;
            }
            let y = 10.0 * s * (n + 1) as f64;
            x.push(V::<2>::new(xi, y));
            x.push(V::<2>::new(xj, y));
        }
        let sp = spec(s, [false, false], [0.0; 2], [1.0; 2]);
        let (xs, lists) = neighbours_of(&sp, &x);
        for i in 0..xs.len() {
            let brute = brute_force_neighbors(&sp, &xs, i);
            if brute.len() != lists[i].len() {
                missed += brute.len().abs_diff(lists[i].len());
                let d = brute.iter().find(|e| e.0 != i).map(|e| e.1);
                example.get_or_insert((xs[i], d, d.map(|d| 1.0 - d.norm() / s)));
            }
        }
    }
    assert!(inside > 0, "the construction found no pair inside the radius");
    assert_eq!(missed, 0, "{missed} one-sided visits of {inside} pairs inside the radius missed by the grid; e.g. (x_i, x_ij, 1 − r/support) = {example:?}");
}
