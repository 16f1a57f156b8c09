//! Times `step()` of a scene at a chosen particle count and reports peak memory; one JSON line
//! on stdout. Used by `scripts/perf_scaling.py` and `scripts/pysph_compare.py`.
//!
//! ```text
//! cargo run --release --example perf_step -- [--scene dam-break-3d] [--particles 100000 | --dx DX]
//!     [--steps 20] [--warmup 2] [--threads N] [--set KEY=VALUE]... [--alternate 1,2]
//! ```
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
    let (mut ra, mut sa, mut sb) = (Vec::new(), 0.0, 0.0);
    for k in 0..pairs {
        // Alternate which pool goes first, so a drift within a pair does not favour one.
        let (a, b) = if k % 2 == 0 {
            let a = timed(&pa);
            (a, timed(&pb))
        } else {
            let b = timed(&pb);
            (timed(&pa), b)
        };
        ra.push(a / b);
        (sa, sb) = (sa + a, sb + b);
    }
    ra.sort_by(f64::total_cmp);
    let q = |f: f64| ra[((ra.len() - 1) as f64 * f).round() as usize];
    let n = sim.n_particles();
    println!(
        "{{\"scene\": \"{scene}\", \"dx\": {dx:e}, \"n\": {n}, \"threads\": [{ta}, {tb}], \"pairs\": {pairs}, \
         \"speedup_median\": {:.3}, \"speedup_q1\": {:.3}, \"speedup_q3\": {:.3}, \"efficiency_median\": {:.3}, \
         \"ns_per_particle_step\": [{:.1}, {:.1}]}}",
        q(0.5),
        q(0.25),
        q(0.75),
        q(0.5) * ta as f64 / tb as f64,
        1e9 * sa / (n * pairs) as f64,
        1e9 * sb / (n * pairs) as f64,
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
    let mut sim = sphjet::Simulation::<3>::new(common::scene_at(&scene, &overrides, dx)).expect("build");
    let build_s = t0.elapsed().as_secs_f64();
    let build_peak_kb = status_kb("VmHWM:").unwrap_or(0);
    let n = sim.n_particles();
    let n_fluid = sim.particles.count(sphjet::particles::FLUID);
    for _ in 0..warmup {
        sim.step().expect("step");
    }
    if let Some((ta, tb)) = alternate {
        alternate_threads(&mut sim, ta, tb, steps, &scene, dx);
        return;
    }
    let trimmed = trim_heap();
    let reset = reset_peak();
    let (t1, c1) = (Instant::now(), cpu_seconds());
    for _ in 0..steps {
        sim.step().expect("step");
    }
    let secs = t1.elapsed().as_secs_f64();
    let cpu = cpu_seconds() - c1;
    let step_peak_kb = status_kb("VmHWM:").unwrap_or(0);
    if let Some(path) = dump {
        write_dump(&sim, &path);
    }
    let per = |kb: u64| (kb.saturating_sub(base_kb) * 1024) as f64 / n as f64;
    println!(
        "{{\"scene\": \"{scene}\", \"dx\": {dx:e}, \"h_over_dx\": {}, \"n\": {n}, \"n_fluid\": {n_fluid}, \
         \"threads\": {}, \"steps\": {steps}, \"seconds\": {secs:.6}, \"cpu_seconds\": {cpu:.2}, \"cpu_ns_per_particle_step\": {:.1}, \"particle_steps_per_second\": {:.6e}, \
         \"ns_per_particle_step\": {:.3}, \"build_seconds\": {build_s:.3}, \"base_kb\": {base_kb}, \
         \"build_peak_kb\": {build_peak_kb}, \"step_peak_kb\": {step_peak_kb}, \"peak_reset\": {reset}, \"heap_trimmed\": {trimmed}, \
         \"build_peak_bytes_per_particle\": {:.1}, \"step_peak_bytes_per_particle\": {:.1}}}",
        sim.model.h / dx,
        rayon::current_num_threads(),
        1e9 * cpu / (n * steps) as f64,
        (n * steps) as f64 / secs,
        1e9 * secs / (n * steps) as f64,
        per(build_peak_kb),
        per(step_peak_kb),
    );
}
