//! The command-line runner, one implementation behind two doors: the Rust binary
//! (`cargo run --release --bin sphjet`) and the `sphjet` console script of the Python package.

use crate::error::{Error, Result};
use crate::io::{atomic_write, Output};
use crate::scene::{builtin_scenes, Scene};
use crate::sim::Simulation;
use crate::{with_sim, AnySimulation};
use clap::{Parser, Subcommand};
use std::io::Write;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// The scene `sphjet run` runs when none is named.
pub const FLAGSHIP_SCENE: &str = "impinging-jets";

#[derive(Parser, Debug)]
#[command(name = "sphjet", version, about = "Weakly compressible SPH for free-surface liquid flow and impinging jets")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Run a scene (a built-in name or a TOML file; the flagship scene when omitted).
    Run {
        scene: Option<String>,
        /// Output folder (default out/<scene name>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// End time in seconds (overrides time.t_end).
        #[arg(long)]
        t_end: Option<f64>,
        /// Stop after this many steps.
        #[arg(long)]
        max_steps: Option<u64>,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
        /// Override a scene setting, e.g. --set dx=0.002 --set terms.xsph.enabled=false.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Write DIR/checkpoint.sphjet every T seconds of simulated time (default: at every
        /// output frame; 0 for only on interrupts and faults).
        #[arg(long, value_name = "T", allow_negative_numbers = true)]
        checkpoint_every: Option<f64>,
        /// Continue the run whose output folder is DIR from its checkpoint (bit-identically).
        #[arg(long, value_name = "DIR", conflicts_with_all = ["scene", "set", "out"])]
        resume: Option<PathBuf>,
    },
    /// List the built-in scenes.
    Scenes,
    /// Print a scene's full TOML, defaults included.
    Show {
        scene: String,
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
    },
}

/// One line on stderr; a closed stderr (a parent that went away) must not abort the run.
pub(crate) fn say(args: std::fmt::Arguments<'_>) {
    let _ = writeln!(std::io::stderr(), "{args}");
}

static INTERRUPTED: AtomicBool = AtomicBool::new(false);
static LAST_OUTPUT: std::sync::Mutex<Option<PathBuf>> = std::sync::Mutex::new(None);

/// The output folder of the last `run` in this process (for post-processing by the caller).
pub fn last_output_dir() -> Option<PathBuf> {
    LAST_OUTPUT.lock().ok().and_then(|g| g.clone())
}

/// Parse `KEY=VALUE` pairs.
pub fn parse_overrides(set: &[String]) -> Result<Vec<(String, String)>> {
    set.iter()
        .map(|kv| {
            let (k, v) =
                kv.split_once('=').ok_or_else(|| Error::input("--set", format!("expected KEY=VALUE, got `{kv}`")))?;
            Ok((k.trim().to_string(), v.trim().to_string()))
        })
        .collect()
}

/// Run the CLI on `args` (args[0] is the program name); returns the exit status.
pub fn main(args: Vec<String>) -> i32 {
    let cli = match Cli::try_parse_from(&args) {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return code;
        }
    };
    match execute(cli) {
        Ok(()) => 0,
        Err(Error::Interrupted) => 130,
        Err(e) => {
            say(format_args!("sphjet: error: {e}"));
            1
        }
    }
}

fn execute(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Scenes => {
            for (name, desc) in builtin_scenes() {
                let _ = writeln!(std::io::stdout(), "{name:<18} {desc}");
            }
            Ok(())
        }
        Command::Show { scene, set } => {
            let s = Scene::load(&scene, &parse_overrides(&set)?)?;
            let _ = write!(std::io::stdout(), "{}", s.to_toml());
            Ok(())
        }
        Command::Run { scene, out, t_end, max_steps, threads, set, checkpoint_every, resume } => {
            if let Some(t) = checkpoint_every {
                if !(t.is_finite() && t >= 0.0) {
                    return Err(Error::input("--checkpoint-every", format!("expected a time >= 0 s, got {t}")));
                }
            }
            let threads = match threads {
                Some(0) => return Err(Error::input("--threads", "expected at least 1")),
                Some(n) => n,
                None => std::thread::available_parallelism().map_or(1, |n| n.get()),
            };
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .map_err(|e| Error::input("--threads", e.to_string()))?;
            let _ = ctrlc::set_handler(|| INTERRUPTED.store(true, Ordering::SeqCst));
            INTERRUPTED.store(false, Ordering::SeqCst);
            let stop = || INTERRUPTED.load(Ordering::SeqCst);
            let opts = RunOptions { max_steps, threads, checkpoint_every, interrupted: &stop };
            if let Some(dir) = resume {
                remember_output(&dir);
                return pool.install(|| resume_run(&dir, t_end, &opts));
            }
            let mut overrides = parse_overrides(&set)?;
            if let Some(t) = t_end {
                overrides.push(("time.t_end".into(), format!("{t:e}")));
            }
            let scene = Scene::load(scene.as_deref().unwrap_or(FLAGSHIP_SCENE), &overrides)?;
            let dir = out.unwrap_or_else(|| PathBuf::from("out").join(&scene.name));
            remember_output(&dir);
            pool.install(|| run_scene(scene, &dir, &opts))
        }
    }
}

fn remember_output(dir: &std::path::Path) {
    if let Ok(mut g) = LAST_OUTPUT.lock() {
        *g = Some(dir.to_path_buf());
    }
}

/// How a run is driven: limits, threads, checkpoints and the interrupt flag.
pub struct RunOptions<'a> {
    pub max_steps: Option<u64>,
    pub threads: usize,
    /// Simulated seconds between checkpoints; None: at every frame; 0: only on stops.
    pub checkpoint_every: Option<f64>,
    /// Polled after every step; true stops the run cleanly at that step boundary.
    pub interrupted: &'a (dyn Fn() -> bool + Sync),
}

/// Run a scene to its end time writing frames, run.pvd, summary.json and checkpoints under `dir`.
pub fn run_scene(scene: Scene, dir: &std::path::Path, opts: &RunOptions<'_>) -> Result<()> {
    let mut output = Output::create(dir, scene.output_interval())?;
    // The resolved scene, defaults included: the run can be repeated from this file alone.
    atomic_write(&dir.join("scene.toml"), scene.to_toml().as_bytes())?;
    let mut sim = AnySimulation::new(scene)?;
    with_sim!(&mut sim, s => drive(s, &mut output, opts, None))
}

/// Continue the run in `dir` from `dir/checkpoint.sphjet`, optionally to a new end time.
pub fn resume_run(dir: &std::path::Path, t_end: Option<f64>, opts: &RunOptions<'_>) -> Result<()> {
    let path = dir.join(crate::checkpoint::FILE_NAME);
    let (mut sim, extra) = crate::checkpoint::load(&path)?;
    let mut output = Output::resume(dir, &extra["output"])?;
    if let Some(t) = t_end {
        if !(t.is_finite() && t > 0.0) {
            return Err(Error::input("--t-end", format!("expected a positive time, got {t}")));
        }
        with_sim!(&mut sim, s => s.scene.time.t_end = t);
    }
    let steps = with_sim!(&sim, s => s.n_steps);
    say(format_args!("sphjet: resuming {} at step {steps}", path.display()));
    with_sim!(&mut sim, s => drive(s, &mut output, opts, Some(steps)))
}

fn drive<const D: usize>(
    sim: &mut Simulation<D>,
    output: &mut Output,
    opts: &RunOptions<'_>,
    resumed_at: Option<u64>,
) -> Result<()> {
    let t_end = sim.scene.time.t_end;
    let every = opts.checkpoint_every.unwrap_or(output.interval);
    let mut ckpt = crate::checkpoint::Checkpoints::new(sim, output, every, resumed_at);
    let bar = indicatif::ProgressBar::new(1000);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{bar:40} {percent:>3}% t = {msg} [{elapsed_precise} < {eta_precise}]")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    if resumed_at.is_none() {
        output.maybe_write(sim, true)?;
    }
    let start = Instant::now();
    let steps0 = sim.n_steps;
    let mut good_steps = sim.n_steps;
    let mut result: Result<()> = Ok(());
    let mut stopped = false;
    let run = sim.run_until(t_end, opts.max_steps, |s| {
        good_steps = s.n_steps;
        if let Err(e) = output.maybe_write(s, false) {
            result = Err(e);
            return false;
        }
        if ckpt.due(s) {
            if let Err(e) = ckpt.save(s, output) {
                result = Err(e);
                return false;
            }
        }
        bar.set_position((1000.0 * s.time / t_end) as u64);
        bar.set_message(format!("{:.4e} s", s.time));
        if (opts.interrupted)() {
            stopped = true;
            return false;
        }
        true
    });
    bar.finish_and_clear();
    let wall = start.elapsed().as_secs_f64();
    let status = match (&run, &result) {
        (Err(e), _) | (Ok(()), Err(e)) => format!("failed: {e}"),
        _ if stopped => "interrupted".to_string(),
        _ => "completed".to_string(),
    };
    if run.is_ok() && result.is_ok() {
        // The final state is always checkpointed: an interrupted run resumes from it, a
        // completed one can be extended with --resume DIR --t-end T. The checkpoint is taken
        // before the closing frame, which is off the output schedule when the run was stopped:
        // a resumed run writes its next scheduled frame over it, so its series is the one an
        // unstopped run writes.
        result = ckpt.save_final(sim, output);
        let _ = output.maybe_write(sim, true);
    } else if matches!(run, Err(Error::Numerical { .. })) {
        if let Err(e) = ckpt.save_last_good(sim, good_steps, output) {
            say(format_args!("sphjet: could not checkpoint the last good state: {e}"));
        }
    }
    write_summary(sim, output, wall, sim.n_steps - steps0, opts.threads, &status)?;
    if sim.scene.probes.is_some() {
        let rows = crate::io::crossing_rows(&sim.sources.crossings);
        crate::io::write_npy(&output.dir.join("crossings.npy"), &rows, crate::io::CROSSING_COLUMNS.len())?;
    }
    let steps = sim.n_steps - steps0;
    if run.is_err() || result.is_err() {
        return run.and(result);
    }
    say(format_args!(
        "sphjet: {} {status}: {} particles, {} steps to t = {:.4e} s in {:.2} s ({:.3e} particle-steps/s, {} threads), {} frames in {}",
        sim.scene.name,
        sim.n_particles(),
        steps,
        sim.time,
        wall,
        sim.n_particles() as f64 * steps as f64 / wall.max(1e-12),
        opts.threads,
        output.n_frames(),
        output.dir.display()
    ));
    if stopped {
        say(format_args!("sphjet: resume with: sphjet run --resume {}", output.dir.display()));
        return Err(Error::Interrupted);
    }
    Ok(())
}

fn write_summary<const D: usize>(
    sim: &Simulation<D>,
    output: &Output,
    wall: f64,
    steps: u64,
    threads: usize,
    status: &str,
) -> Result<()> {
    let s = &sim.scene;
    let summary = serde_json::json!({
        "scene": s.name,
        "status": status,
        "dim": D,
        "n_particles": sim.n_particles(),
        "n_steps": sim.n_steps,
        "t_end": s.time.t_end,
        "time": sim.time,
        "wall_seconds": wall,
        "particle_steps_per_second": sim.n_particles() as f64 * steps as f64 / wall.max(1e-12),
        "threads": threads,
        "dx": s.dx,
        "h_over_dx": s.h_over_dx,
        "kernel": s.kernel.name(),
        "c0": sim.model.eos.c0,
        "p0": sim.model.eos.p0,
        "terms": sim.model.active_terms(),
        "frames": output.n_frames(),
        "diagnostics": sim.diagnostics(),
        "nozzles": sim.sources.nozzles.iter().map(|n| serde_json::json!({
            "diameter": n.diameter,
            "speed": n.speed,
            "centre": n.centre.iter().copied().collect::<Vec<f64>>(),
            "direction": n.dir.iter().copied().collect::<Vec<f64>>(),
            "columns": n.columns.len(),
            "particle_mass": n.mass,
            "mass_flux": n.mass_flux(),
            "released": n.released,
        })).collect::<Vec<_>>(),
        "crossings_columns": crate::io::CROSSING_COLUMNS,
    });
    let text = serde_json::to_string_pretty(&summary).map_err(|e| Error::io("summary.json", e))?;
    atomic_write(&output.dir.join("summary.json"), text.as_bytes())
}
