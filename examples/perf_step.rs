//! Times `step()` of a scene at a chosen particle count and reports peak memory; one JSON line
//! on stdout. Used by `python3 -m studies.performance` (studies/perf_scaling.py).
//!
//! ```text
//! cargo run --release --example perf_step -- [--scene dam-break-3d] [--particles 100000 | --dx DX]
//!     [--steps 20] [--warmup 2] [--threads N] [--set KEY=VALUE]... [--alternate 1,2]
//!     [--against-dx DX2] [--resume CHECKPOINT]
//! ```
//!
//! `--resume CHECKPOINT` times a state saved by `sphjet run` (a `checkpoint.sphjet` file or the
//! run's folder) instead of a fresh build: the way to time a scene that grows, such as the jets,
//! at a later time. Particle-steps are counted step by step, so growth during the run is counted.
//!
//! `--against-dx DX2` compares the cost per particle-step at two sizes of one scene on a machine
//! whose speed drifts: a second simulation is built at DX2, and blocks of two steps alternate
//! between the two, the second step of each block timed (the first brings the other's data back
//! into cache). Each adjacent pair of blocks gives one ratio of ns per particle-step, A over B;
//! it prints their median and quartiles.
//!
//! `--alternate A,B` measures the speed-up from A to B threads on a machine whose speed drifts
//! (this project's varies by ±30 % over seconds): steps alternate between a pool of A threads
//! and one of B, each timed alone, and each adjacent pair gives one ratio t_A / t_B. It prints
//! the median and quartiles of the ratios instead of the usual line.
//!
//! Memory: `VmHWM` (peak resident set) from /proc/self/status before the build, after the
//! build, and over the steps alone (the peak is reset through /proc/self/clear_refs after the
//! build, where the kernel allows it), so bytes per particle exclude the program's own baseline.

#[path = "../benches/common/mod.rs"]
mod common;

use std::time::Instant;

fn status_kb(field: &str) -> Option<u64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with(field))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

/// CPU seconds (user + system) of the whole process so far: with other work on the machine
/// this is steadier than wall time (which counts time spent waiting for a core).
fn cpu_seconds() -> f64 {
    let s = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    // Fields after the ")" that closes the command name: utime and stime are the 12th and 13th.
    let rest = s.rsplit(')').next().unwrap_or("");
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks = |k: usize| f.get(k).and_then(|v| v.parse::<f64>().ok()).unwrap_or(0.0);
    (ticks(11) + ticks(12)) / 100.0
}

/// The machine's CPU ticks so far, (steal, total), from the first line of /proc/stat: time a
/// hypervisor gave this machine's virtual CPUs to others counts as steal.
fn cpu_ticks() -> (u64, u64) {
    let s = std::fs::read_to_string("/proc/stat").unwrap_or_default();
    let v: Vec<u64> =
        s.lines().next().unwrap_or("").split_whitespace().skip(1).filter_map(|t| t.parse().ok()).collect();
    (v.get(7).copied().unwrap_or(0), v.iter().take(8).sum())
}

/// Fraction of the machine's CPU time stolen by the hypervisor since `since` (`cpu_ticks`).
fn steal_since(since: (u64, u64)) -> f64 {
    let now = cpu_ticks();
    let total = now.1.saturating_sub(since.1);
    if total == 0 {
        0.0
    } else {
        now.0.saturating_sub(since.0) as f64 / total as f64
    }
}

/// The timed loop shared by `--alternate` and `--against-dx`: `pairs` rounds of one measurement
/// of A and one of B (`time(true)` and `time(false)`), in alternating order so that a drift
/// within a round favours neither. Returns the ratios A/B, the sums of A and of B, and the
/// steal fraction over the loop.
fn interleave(pairs: usize, mut time: impl FnMut(bool) -> f64) -> (Vec<f64>, f64, f64, f64) {
    let (mut ratio, mut sa, mut sb) = (Vec::new(), 0.0, 0.0);
    let ticks = cpu_ticks();
    for k in 0..pairs {
        let (a, b) = if k % 2 == 0 {
            let a = time(true);
            (a, time(false))
        } else {
            let b = time(false);
            (time(true), b)
        };
        ratio.push(a / b);
        (sa, sb) = (sa + a, sb + b);
    }
    (ratio, sa, sb, steal_since(ticks))
}

/// Median, first and third quartile of `v` (sorted here).
fn quartiles(v: &mut [f64]) -> (f64, f64, f64) {
    v.sort_by(f64::total_cmp);
    let q = |f: f64| v[((v.len() - 1) as f64 * f).round() as usize];
    (q(0.5), q(0.25), q(0.75))
}

/// Hand memory the build freed (the builder's many small allocations) back to the OS, so that
/// the step's peak measures what the step holds, not the allocator's leftovers.
#[cfg(all(target_os = "linux", target_env = "gnu"))]
fn trim_heap() -> bool {
    extern "C" {
        fn malloc_trim(pad: usize) -> i32;
    }
    // SAFETY: glibc's malloc_trim takes a byte count and only releases free memory.
    unsafe { malloc_trim(0) == 1 }
}
#[cfg(not(all(target_os = "linux", target_env = "gnu")))]
fn trim_heap() -> bool {
    false
}

/// Reset VmHWM to the current RSS (Linux ≥ 4.0); false if not allowed.
fn reset_peak() -> bool {
    std::fs::write("/proc/self/clear_refs", "5").is_ok()
}

/// Every particle's id, x, v, ρ, p and a as exact bit patterns, ordered by id (for comparing
/// two builds: identical files mean bit-identical states).
fn write_dump(sim: &sphjet::Simulation<3>, path: &str) {
    use std::fmt::Write;
    let p = &sim.particles;
    let mut order: Vec<usize> = (0..p.len()).collect();
    order.sort_by_key(|&i| p.id[i]);
    let mut s = format!("t {:x} dt {:x}\n", sim.time.to_bits(), sim.dt.to_bits());
    for i in order {
        let bits = |v: &[f64]| v.iter().map(|c| format!("{:x}", c.to_bits())).collect::<Vec<_>>().join(" ");
        let _ = writeln!(
            s,
            "{} {} {} {} {} {}",
            p.id[i],
            bits(p.x[i].as_slice()),
            bits(p.v[i].as_slice()),
            bits(&[p.rho[i]]),
            bits(&[p.p[i]]),
            bits(p.a[i].as_slice())
        );
    }
    std::fs::write(path, s).expect("write dump");
}

/// Steps alternating between pools of `ta` and `tb` threads; prints the ratios t_ta / t_tb:
/// median and quartiles (one ratio per adjacent pair of steps) as one JSON line.
fn alternate_threads(sim: &mut sphjet::Simulation<3>, ta: usize, tb: usize, pairs: usize, scene: &str, dx: f64) {
    let pool = |t| rayon::ThreadPoolBuilder::new().num_threads(t).build().expect("thread pool");
    let (pa, pb) = (pool(ta), pool(tb));
    let mut timed = |p: &rayon::ThreadPool| {
        let t = Instant::now();
        p.install(|| sim.step()).expect("step");
        t.elapsed().as_secs_f64()
    };
    // One untimed step in each pool first (thread start-up, first-touch of per-pool state).
    timed(&pa);
    timed(&pb);
    let (mut ra, sa, sb, steal) = interleave(pairs, |first| timed(if first { &pa } else { &pb }));
    let (med, q1, q3) = quartiles(&mut ra);
    let n = sim.n_particles();
    println!(
        "{{\"scene\": \"{scene}\", \"dx\": {dx:e}, \"n\": {n}, \"threads\": [{ta}, {tb}], \"pairs\": {pairs}, \
         \"speedup_median\": {med:.3}, \"speedup_q1\": {q1:.3}, \"speedup_q3\": {q3:.3}, \"efficiency_median\": {:.3}, \
         \"ns_per_particle_step\": [{:.1}, {:.1}], \"steal_fraction\": {steal:.4}}}",
        med * ta as f64 / tb as f64,
        1e9 * sa / (n * pairs) as f64,
        1e9 * sb / (n * pairs) as f64,
    );
}

/// Blocks of two steps alternating between `a` and `b` (the first of each block untimed);
/// prints the ratios of ns per particle-step, a over b: median and quartiles as one JSON line.
fn alternate_sizes(
    a: &mut sphjet::Simulation<3>,
    b: &mut sphjet::Simulation<3>,
    pairs: usize,
    scene: &str,
    dx: [f64; 2],
) {
    // Seconds per particle of the second of two steps.
    let timed = |sim: &mut sphjet::Simulation<3>| {
        sim.step().expect("step");
        let n = sim.n_particles();
        let t = Instant::now();
        sim.step().expect("step");
        t.elapsed().as_secs_f64() / n as f64
    };
    let (mut ratio, sa, sb, steal) = interleave(pairs, |first| if first { timed(&mut *a) } else { timed(&mut *b) });
    let (med, q1, q3) = quartiles(&mut ratio);
    println!(
        "{{\"scene\": \"{scene}\", \"dx\": [{:e}, {:e}], \"n\": [{}, {}], \"threads\": {}, \"pairs\": {pairs}, \
         \"cost_ratio_median\": {med:.3}, \"cost_ratio_q1\": {q1:.3}, \"cost_ratio_q3\": {q3:.3}, \
         \"ns_per_particle_step\": [{:.1}, {:.1}], \"steal_fraction\": {steal:.4}}}",
        dx[0],
        dx[1],
        a.n_particles(),
        b.n_particles(),
        rayon::current_num_threads(),
        1e9 * sa / pairs as f64,
        1e9 * sb / pairs as f64,
    );
}

fn main() {
    let mut scene = "dam-break-3d".to_string();
    let mut target: Option<usize> = None;
    let mut dx: Option<f64> = None;
    let (mut steps, mut warmup) = (20usize, 2usize);
    let mut threads: Option<usize> = None;
    let mut overrides: Vec<(String, String)> = Vec::new();
    let mut dump: Option<String> = None;
    let mut alternate: Option<(usize, usize)> = None;
    let mut against_dx: Option<f64> = None;
    let mut resume: Option<String> = None;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut val = || args.next().unwrap_or_else(|| panic!("{a} needs a value"));
        match a.as_str() {
            "--scene" => scene = val(),
            "--particles" => target = Some(val().parse().expect("--particles N")),
            "--dx" => dx = Some(val().parse().expect("--dx DX")),
            "--steps" => steps = val().parse().expect("--steps N"),
            "--warmup" => warmup = val().parse().expect("--warmup N"),
            "--threads" => threads = Some(val().parse().expect("--threads N")),
            "--dump" => dump = Some(val()),
            "--against-dx" => against_dx = Some(val().parse().expect("--against-dx DX2")),
            "--resume" => resume = Some(val()),
            "--alternate" => {
                let v = val();
                let (a, b) = v.split_once(',').expect("--alternate A,B");
                alternate = Some((a.parse().expect("--alternate A,B"), b.parse().expect("--alternate A,B")));
            }
            "--set" => {
                let kv = val();
                let (k, v) = kv.split_once('=').expect("--set KEY=VALUE");
                overrides.push((k.to_string(), v.to_string()));
            }
            _ => panic!("unknown argument {a}"),
        }
    }
    if let Some(t) = threads {
        rayon::ThreadPoolBuilder::new().num_threads(t).build_global().expect("thread pool");
    }
    let dx = match (dx, target) {
        (Some(d), _) => d,
        (None, Some(t)) => common::dx_for(&scene, &overrides, t).0,
        (None, None) => sphjet::Scene::load(&scene, &overrides).expect("scene").dx,
    };
    let base_kb = status_kb("VmHWM:").unwrap_or(0);
    let t0 = Instant::now();
    let mut sim = match &resume {
        Some(path) => {
            let mut file = std::path::PathBuf::from(path);
            if file.is_dir() {
                file.push("checkpoint.sphjet");
            }
            sphjet::checkpoint::load_as::<3>(&file).unwrap_or_else(|e| panic!("--resume {path}: {e}")).0
        }
        None => sphjet::Simulation::<3>::new(common::scene_at(&scene, &overrides, dx)).expect("build"),
    };
    let build_s = t0.elapsed().as_secs_f64();
    let dx = sim.scene.dx;
    if resume.is_some() {
        scene = sim.scene.name.clone();
    }
    let build_peak_kb = status_kb("VmHWM:").unwrap_or(0);
    let n = sim.n_particles();
    let n_fluid = sim.particles.count(sphjet::particles::Kind::Fluid);
    for _ in 0..warmup {
        sim.step().expect("step");
    }
    if let Some((ta, tb)) = alternate {
        alternate_threads(&mut sim, ta, tb, steps, &scene, dx);
        return;
    }
    if let Some(dx2) = against_dx {
        let mut other = sphjet::Simulation::<3>::new(common::scene_at(&scene, &overrides, dx2)).expect("build");
        for _ in 0..warmup {
            other.step().expect("step");
        }
        alternate_sizes(&mut sim, &mut other, steps, &scene, [dx, dx2]);
        return;
    }
    let trimmed = trim_heap();
    let reset = reset_peak();
    let (t1, c1, ticks) = (Instant::now(), cpu_seconds(), cpu_ticks());
    // Particle-steps counted at the start of each step (a scene with sources grows).
    let mut particle_steps = 0usize;
    for _ in 0..steps {
        particle_steps += sim.n_particles();
        sim.step().expect("step");
    }
    let secs = t1.elapsed().as_secs_f64();
    let cpu = cpu_seconds() - c1;
    let steal = steal_since(ticks);
    let step_peak_kb = status_kb("VmHWM:").unwrap_or(0);
    if let Some(path) = dump {
        write_dump(&sim, &path);
    }
    let per = |kb: u64| (kb.saturating_sub(base_kb) * 1024) as f64 / n as f64;
    println!(
        "{{\"scene\": \"{scene}\", \"dx\": {dx:e}, \"h_over_dx\": {}, \"n\": {n}, \"n_fluid\": {n_fluid}, \"n_end\": {}, \
         \"threads\": {}, \"steps\": {steps}, \"seconds\": {secs:.6}, \"cpu_seconds\": {cpu:.2}, \"cpu_ns_per_particle_step\": {:.1}, \"particle_steps_per_second\": {:.6e}, \
         \"ns_per_particle_step\": {:.3}, \"steal_fraction\": {steal:.4}, \"build_seconds\": {build_s:.3}, \"base_kb\": {base_kb}, \
         \"build_peak_kb\": {build_peak_kb}, \"step_peak_kb\": {step_peak_kb}, \"peak_reset\": {reset}, \"heap_trimmed\": {trimmed}, \
         \"build_peak_bytes_per_particle\": {:.1}, \"step_peak_bytes_per_particle\": {:.1}}}",
        sim.model.h / dx,
        sim.n_particles(),
        rayon::current_num_threads(),
        1e9 * cpu / particle_steps as f64,
        particle_steps as f64 / secs,
        1e9 * secs / particle_steps as f64,
        per(build_peak_kb),
        per(step_peak_kb),
    );
}
