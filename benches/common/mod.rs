//! Shared by the benchmarks and `examples/perf_step.rs`: scenes at a chosen particle count.
//!
//! The exact particle count of a scene is computed from its lattices ([`count_particles`]),
//! and `dx` is bisected to the target ([`dx_for`]); callers check the count against the built
//! simulation's `n_particles()`.

#![allow(dead_code)]

use sphjet::Scene;

/// `name` with `overrides` and `dx` set last.
pub fn scene_at(name: &str, overrides: &[(String, String)], dx: f64) -> Scene {
    let mut o = overrides.to_vec();
    o.push(("dx".to_string(), format!("{dx:e}")));
    Scene::load(name, &o).unwrap_or_else(|e| panic!("{name} with {o:?}: {e}"))
}

/// Particles `sphjet::builder::build` creates for a scene, without building it: per fluid block
/// Π round(extent/dx); per wall box the padded lattice minus the part outside no enabled side
/// (mirrors the builder's lattice rules).
pub fn count_particles(s: &Scene) -> usize {
    let d = s.dim;
    let cells = |lo: f64, hi: f64| ((hi - lo) / s.dx).round().max(1.0) as usize;
    let mut n = 0;
    for b in &s.blocks {
        n += (0..d).map(|a| cells(b.min[a], b.max[a])).product::<usize>();
    }
    let layers = s.wall_layers();
    for w in &s.wall_boxes {
        let all: Vec<String> = ["-x", "+x", "-y", "+y", "-z", "+z"].iter().take(2 * d).map(|x| x.to_string()).collect();
        let sides = if w.sides.is_empty() { &all } else { &w.sides };
        let (mut outer, mut inside) = (1usize, 1usize);
        for a in 0..d {
            let inner = cells(w.min[a], w.max[a]);
            let pad = if s.periodic(a) { 0 } else { layers };
            let axis = ["x", "y", "z"][a];
            let lo_on = pad > 0 && sides.iter().any(|x| *x == format!("-{axis}"));
            let hi_on = pad > 0 && sides.iter().any(|x| *x == format!("+{axis}"));
            outer *= inner + 2 * pad;
            inside *= inner + if lo_on { 0 } else { pad } + if hi_on { 0 } else { pad };
        }
        n += outer - inside;
    }
    n
}

/// The dx whose particle count is closest to `target` (bisection on log dx; the count falls
/// monotonically, in steps, as dx grows).
pub fn dx_for(name: &str, overrides: &[(String, String)], target: usize) -> (f64, usize) {
    let count = |dx: f64| count_particles(&scene_at(name, overrides, dx));
    let (mut lo, mut hi) = (1e-4f64, 0.1f64); // count(lo) > target > count(hi)
    for _ in 0..60 {
        let mid = (lo * hi).sqrt();
        if count(mid) > target {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let (nl, nh) = (count(lo), count(hi));
    if nl.abs_diff(target) < nh.abs_diff(target) {
        (lo, nl)
    } else {
        (hi, nh)
    }
}
