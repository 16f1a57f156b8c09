//! Throughput of one full `step()` of the 3-D dam break (`dam-break-3d`) at about 10k, 100k
//! and 1M particles (fluid and walls together), reported by criterion as particle-steps per
//! second (`Throughput::Elements(n_particles)`), and of the neighbour grid's `rebuild` alone at
//! about 100k particles; the cost of each optional term against a pressure-only step at about
//! 100k (`terms_100k`); and the DualSPHysics dam-break settings (h = 1.73 dx and 1.3 dx, about
//! 70k particles, `dualsphysics_like_70k`).
//!
//! The sizes come from overriding `dx`: the exact particle count of a scene is computed from
//! its lattices (see `count_particles`), `dx` is bisected to the target, and the count is
//! checked against the built simulation's `n_particles()`. Each benchmark builds its scene only
//! when criterion's filter selects it, so one size can be run alone:
//!
//! ```text
//! cargo bench --bench step -- 'dam_break_3d_step/10k'
//! cargo bench --bench step -- 'dam_break_3d_step/100k|grid_rebuild'
//! cargo bench --bench step -- terms_100k                     # each optional term's cost
//! cargo bench --bench step -- dualsphysics_like              # h = 1.73 dx and 1.3 dx, ~70k
//! cargo bench --bench step                                   # all, 1M included
//! ```
//!
//! Samples are few and short (sample_size 10, flat sampling) so the whole file runs in a few
//! minutes on 2 cores; the 1M case dominates. The state advances from one iteration to the
//! next (a dam break barely changes over a few hundred steps of ~1e-4 s).

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, SamplingMode, Throughput};
use sphjet::grid::Grid;
use sphjet::Simulation;
use std::hint::black_box;
use std::time::{Duration, Instant};

#[path = "common/mod.rs"]
mod common;

const SCENE: &str = "dam-break-3d";

fn dx_for(target: usize) -> (f64, usize) {
    common::dx_for(SCENE, &[], target)
}

fn build(dx: f64, expect: usize) -> Simulation<3> {
    build_with(&[], dx, expect)
}

fn build_with(overrides: &[(String, String)], dx: f64, expect: usize) -> Simulation<3> {
    let t = Instant::now();
    let sim = Simulation::<3>::new(common::scene_at(SCENE, overrides, dx)).expect("build dam-break-3d");
    assert_eq!(sim.n_particles(), expect, "count_particles disagrees with the builder at dx = {dx:e}");
    eprintln!(
        "built {SCENE} at dx = {dx:.4e}: {} particles ({} fluid) in {:.2} s",
        expect,
        sim.particles.count(sphjet::particles::Kind::Fluid),
        t.elapsed().as_secs_f64()
    );
    sim
}

const SIZES: [(&str, usize); 3] = [("10k", 10_000), ("100k", 100_000), ("1M", 1_000_000)];

fn step_bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("dam_break_3d_step");
    group.sample_size(10).sampling_mode(SamplingMode::Flat).warm_up_time(Duration::from_secs(1));
    for (label, target) in SIZES {
        let (dx, n) = dx_for(target);
        // 10 samples of at least one step each: ~0.85 s per step at 1M on 2 cores.
        group.measurement_time(Duration::from_secs(if target >= 1_000_000 { 10 } else { 4 }));
        group.throughput(Throughput::Elements(n as u64));
        // Built on first use (criterion calls the closure for warm-up and for each sample).
        let mut sim: Option<Simulation<3>> = None;
        group.bench_function(BenchmarkId::new(label, n), |b| {
            let sim = sim.get_or_insert_with(|| build(dx, n));
            b.iter(|| sim.step().expect("step"));
            black_box(sim.time);
        });
    }
    group.finish();
}

fn rebuild_bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("grid_rebuild");
    group
        .sample_size(10)
        .sampling_mode(SamplingMode::Flat)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3));
    let (dx, n) = dx_for(100_000);
    group.throughput(Throughput::Elements(n as u64));
    let mut state: Option<(Simulation<3>, Grid<3>)> = None;
    group.bench_function(BenchmarkId::new("100k", n), |b| {
        let (sim, grid) = state.get_or_insert_with(|| (build(dx, n), Grid::<3>::new()));
        // Positions in the order a step hands them over: already sorted by the last rebuild.
        let x = &sim.particles.x;
        b.iter(|| grid.rebuild(&sim.spec, black_box(x)).expect("rebuild"));
        black_box(grid.perm.len());
    });
    group.finish();
}

fn ov(pairs: &[(&str, &str)]) -> Vec<(String, String)> {
    pairs.iter().map(|(k, v)| (k.to_string(), v.to_string())).collect()
}

/// One step of the 3-D dam break at about 100k particles with a single optional term on top of
/// pressure only (artificial viscosity switched off), and pressure only itself: the difference
/// in time per step is the term's cost. The same dx for all, so the particles are the same.
fn terms_bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("terms_100k");
    group
        .sample_size(10)
        .sampling_mode(SamplingMode::Flat)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(4));
    let base = [("terms.artificial_viscosity.enabled", "false")];
    let power_law = [
        ("fluid.rheology", "power-law"),
        ("fluid.power_law.consistency", "0.01"),
        ("fluid.power_law.flow_index", "0.5"),
        ("fluid.power_law.viscosity_min", "1e-4"),
        ("fluid.power_law.viscosity_max", "0.1"),
    ];
    let cases: [(&str, Vec<(&str, &str)>); 6] = [
        ("pressure_only", vec![]),
        ("artificial_stress", vec![("artificial_stress", "paper")]),
        ("morris_viscosity", vec![("viscosity", "0.001")]),
        ("power_law_viscosity", power_law.to_vec()),
        ("artificial_viscosity", vec![("terms.artificial_viscosity.enabled", "true")]),
        ("xsph", vec![("xsph", "true")]),
    ];
    let (dx, n) = dx_for(100_000);
    group.throughput(Throughput::Elements(n as u64));
    for (label, extra) in cases {
        let mut o = ov(&base);
        o.extend(ov(&extra));
        let mut sim: Option<Simulation<3>> = None;
        group.bench_function(BenchmarkId::new(label, n), |b| {
            let sim = sim.get_or_insert_with(|| build_with(&o, dx, n));
            b.iter(|| sim.step().expect("step"));
            black_box(sim.time);
        });
    }
    group.finish();
}

/// The DualSPHysics 3-D dam-break settings as close as sphjet allows: cubic spline,
/// h = 1.73 dx (support 3.46 dx), about 70k particles with walls, artificial viscosity; and the
/// same particle count at h = 1.3 dx. Thread count from RAYON_NUM_THREADS (2 on the project's
/// machine).
fn dualsphysics_bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("dualsphysics_like_70k");
    group
        .sample_size(10)
        .sampling_mode(SamplingMode::Flat)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(4));
    for (label, h) in [("h1.73", "1.73"), ("h1.3", "1.3")] {
        let o = ov(&[("h_over_dx", h), ("kernel", "cubic")]);
        let (dx, n) = common::dx_for(SCENE, &o, 70_000);
        group.throughput(Throughput::Elements(n as u64));
        let mut sim: Option<Simulation<3>> = None;
        group.bench_function(BenchmarkId::new(label, n), |b| {
            let sim = sim.get_or_insert_with(|| build_with(&o, dx, n));
            b.iter(|| sim.step().expect("step"));
            black_box(sim.time);
        });
    }
    group.finish();
}

criterion_group!(benches, step_bench, rebuild_bench, terms_bench, dualsphysics_bench);
criterion_main!(benches);
