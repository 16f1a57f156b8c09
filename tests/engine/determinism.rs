//! Every neighbour pass is a gather in which each particle writes only its own outputs, so a
//! run is bit-identical for any thread count. Checked on the flagship dam break (walls,
//! gravity, artificial viscosity) after 200 steps, with 1, 2 and 3 threads, compared by
//! particle id (the arrays are re-sorted into cell order every step).

use sphjet::Simulation;

#[derive(Debug, PartialEq)]
struct Snapshot {
    time: u64,
    dt: u64,
    /// (id, position bits, velocity bits, density bits) sorted by id.
    particles: Vec<(u64, Vec<u64>, Vec<u64>, u64)>,
}

fn run(threads: usize, steps: usize) -> Snapshot {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    pool.install(|| {
        let mut sim = Simulation::<2>::from_scene("dam-break-2d", &[]).expect("build dam-break-2d");
        for _ in 0..steps {
            sim.step().expect("step");
        }
        assert_eq!(sim.n_steps, steps as u64);
        let p = &sim.particles;
        let mut particles: Vec<_> = (0..p.len())
            .map(|i| {
                (
                    p.id[i],
                    p.x[i].iter().map(|c| c.to_bits()).collect(),
                    p.v[i].iter().map(|c| c.to_bits()).collect(),
                    p.rho[i].to_bits(),
                )
            })
            .collect();
        particles.sort_unstable_by_key(|e| e.0);
        Snapshot { time: sim.time.to_bits(), dt: sim.dt.to_bits(), particles }
    })
}

#[test]
fn bit_identical_for_1_2_and_3_threads() {
    let one = run(1, 200);
    let ids: Vec<u64> = one.particles.iter().map(|e| e.0).collect();
    assert_eq!(ids, (0..ids.len() as u64).collect::<Vec<_>>(), "ids are 0..n, each once");
    for threads in [2, 3] {
        let other = run(threads, 200);
        assert_eq!(one.time, other.time, "time differs with {threads} threads");
        assert_eq!(one.dt, other.dt, "dt differs with {threads} threads");
        let diff = one.particles.iter().zip(&other.particles).filter(|(a, b)| a != b).count();
        assert_eq!(diff, 0, "{diff} particles differ between 1 and {threads} threads");
        assert_eq!(one, other);
    }
}

/// The run really moved (so identical results are not identical because nothing happened).
#[test]
fn the_dam_break_moves_in_200_steps() {
    let mut sim = Simulation::<2>::from_scene("dam-break-2d", &[]).expect("build");
    let x0: std::collections::HashMap<u64, f64> =
        (0..sim.n_particles()).map(|i| (sim.particles.id[i], sim.particles.x[i][1])).collect();
    for _ in 0..200 {
        sim.step().expect("step");
    }
    let moved =
        (0..sim.n_particles()).filter(|&i| (sim.particles.x[i][1] - x0[&sim.particles.id[i]]).abs() > 1e-5).count();
    let vmax = sim.diagnostics().max_speed;
    eprintln!("t = {:.4} s: {moved} particles moved > 10 um, max speed {vmax:.4} m/s", sim.time);
    // After ~9.6 ms the column has started to collapse (g t ≈ 0.09 m/s at the free corner;
    // most particles have moved by more than 10 µm).
    let n_fluid = sim.particles.count(sphjet::particles::Kind::Fluid);
    assert!(moved >= n_fluid / 2 && vmax > 0.05, "only {moved} of {n_fluid} particles moved, max speed {vmax}");
}
