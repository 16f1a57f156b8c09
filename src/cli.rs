//! The command line: argument parsing, then the run driver (`run`). One implementation
//! behind two doors: the Rust binary (`cargo run --release --bin sphjet`) and the `sphjet`
//! console script of the Python package.

use crate::error::{Error, Result};
use crate::run::{check_new_run, drive, load_scene, report, Control, Folder, Outcome, RunOptions};
use crate::scene::builtin_scenes;
use crate::{with_sim, AnySimulation};
use clap::{Parser, Subcommand};
use std::io::Write;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};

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
    Run(RunArgs),
    /// List the built-in scenes.
    Scenes,
    /// Print a scene as a complete TOML template: every key, set, defaulted or commented as unset.
    Show {
        scene: String,
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
    },
    /// Print docs/scene-file.md, the scene file's reference, from the schema.
    #[command(name = "scene-reference", hide = true)]
    SceneReference,
    /// Run the validation cases against their references (run by the `sphjet` console script
    /// of the Python package; `sphjet validate --help` lists its options).
    #[command(disable_help_flag = true)]
    Validate {
        #[arg(trailing_var_arg = true, allow_hyphen_values = true, value_name = "ARGS")]
        args: Vec<String>,
    },
    /// Reconstruct the liquid's surface of a 3-D run's frames (run by the `sphjet` console
    /// script of the Python package, with the extra sphjet[surface]; `sphjet surface --help`
    /// lists its options).
    #[command(disable_help_flag = true)]
    Surface {
        #[arg(trailing_var_arg = true, allow_hyphen_values = true, value_name = "ARGS")]
        args: Vec<String>,
    },
    /// Run a sweep file's runs as Dask tasks (run by the `sphjet` console script of the Python
    /// package; `sphjet sweep --help` lists its options).
    #[command(disable_help_flag = true)]
    Sweep {
        #[arg(trailing_var_arg = true, allow_hyphen_values = true, value_name = "ARGS")]
        args: Vec<String>,
    },
}

/// The arguments of `sphjet run`.
#[derive(clap::Args, Debug)]
struct RunArgs {
    scene: Option<String>,
    /// Output folder (default out/<scene name>). A folder holding another run is refused
    /// unless --force.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Replace the run in the output folder: its own files (frames/, run.pvd, summary.json,
    /// checkpoint.sphjet, crossings.npy, drops.npy, gauges.csv, gauges.json, scene.toml, views.png, views.gif, spray.png, surface/, surface.pvd) are removed once
    /// the new scene has been built; other files in the folder are left alone.
    #[arg(long, conflicts_with = "resume")]
    force: bool,
    /// End time in seconds (overrides time.t_end; with --resume, a time after the checkpoint's).
    #[arg(long, value_name = "T", allow_negative_numbers = true)]
    t_end: Option<f64>,
    /// Stop after this many steps.
    #[arg(long, value_name = "N", allow_negative_numbers = true)]
    max_steps: Option<i64>,
    /// Worker threads (default: all cores). At most 4x the cores: more only adds switching
    /// between threads (1000 threads on 2 cores ran 100x slower).
    #[arg(long, value_name = "N", allow_negative_numbers = true)]
    threads: Option<i64>,
    /// Override a scene setting, e.g. --set dx=0.002 --set terms.xsph.enabled=false.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Write DIR/checkpoint.sphjet every T seconds of simulated time (default: at every
    /// output frame; 0 for only on interrupts and faults).
    #[arg(long, value_name = "T", allow_negative_numbers = true)]
    checkpoint_every: Option<f64>,
    /// Reconstruct the liquid's surface after the run (sets output.surface = true: 3-D scenes;
    /// needs the Python extra sphjet[surface]).
    #[arg(long, conflicts_with = "resume")]
    surface: bool,
    /// Continue the run whose output folder is DIR from its checkpoint (bit-identically).
    #[arg(long, value_name = "DIR", conflicts_with_all = ["scene", "set", "out"])]
    resume: Option<PathBuf>,
}

static INTERRUPTED: AtomicBool = AtomicBool::new(false);

/// How a command line ended: the exit status and, for `sphjet run`, the run's folder once it
/// was created or resumed, whatever the outcome (the caller post-processes it).
#[derive(Debug)]
pub struct Exit {
    pub code: i32,
    pub output_dir: Option<PathBuf>,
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

/// Run the CLI on `args` (args[0] is the program name): the exit status and the run's folder.
pub fn main(args: Vec<String>) -> Exit {
    let cli = match Cli::try_parse_from(&args) {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return Exit { code, output_dir: None };
        }
    };
    let mut output_dir = None;
    let code = match execute(cli, &mut output_dir) {
        Ok(()) => 0,
        Err(Error::Interrupted) => 130,
        Err(e) => {
            report(format_args!("sphjet: error: {e}"));
            1
        }
    };
    Exit { code, output_dir }
}

/// Run the parsed command; `sphjet run` sets `output_dir` once its folder exists.
fn execute(cli: Cli, output_dir: &mut Option<PathBuf>) -> Result<()> {
    match cli.command {
        Command::Scenes => {
            for (name, desc) in builtin_scenes() {
                let _ = writeln!(std::io::stdout(), "{name:<18} {desc}");
            }
            Ok(())
        }
        Command::Show { scene, set } => {
            let s = load_scene(&scene, &parse_overrides(&set)?)?;
            let _ = write!(std::io::stdout(), "{}", s.to_toml());
            Ok(())
        }
        Command::SceneReference => {
            let _ = write!(std::io::stdout(), "{}", crate::scene::reference::markdown());
            Ok(())
        }
        Command::Validate { .. } => Err(Error::input(
            "validate",
            "the validation suite is Python: run it with the `sphjet` console script of the Python package (pip install .)",
        )),
        Command::Surface { .. } => Err(Error::input(
            "surface",
            "the surface reconstruction is Python: run it with the `sphjet` console script of the Python package (pip install '.[surface]')",
        )),
        Command::Sweep { .. } => Err(Error::input(
            "sweep",
            "sweeps run on Dask, from Python: run them with the `sphjet` console script of the Python package (pip install .)",
        )),
        Command::Run(args) => {
            if let Some(t) = args.checkpoint_every {
                if !(t.is_finite() && t >= 0.0) {
                    return Err(Error::input("--checkpoint-every", format!("expected a time >= 0 s, got {t}")));
                }
            }
            let threads = match args.threads {
                Some(n) => crate::run::thread_count("--threads", n)?,
                None => std::thread::available_parallelism().map_or(1, |n| n.get()),
            };
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .map_err(|e| Error::input("--threads", e.to_string()))?;
            let _ = ctrlc::set_handler(|| INTERRUPTED.store(true, Ordering::SeqCst));
            INTERRUPTED.store(false, Ordering::SeqCst);
            pool.install(|| run(args, threads, output_dir))
        }
    }
}

/// `sphjet run`: a new run of a scene into its folder, or `--resume DIR` of an earlier one.
fn run(args: RunArgs, threads: usize, output_dir: &mut Option<PathBuf>) -> Result<()> {
    let RunArgs { scene, out, force, t_end, max_steps, set, checkpoint_every, surface, resume, .. } = args;
    if let Some(t) = t_end {
        if !(t.is_finite() && t > 0.0) {
            return Err(Error::input("--t-end", format!("expected a positive time in s, got {t}")));
        }
    }
    let max_steps = match max_steps {
        Some(n) if n < 0 => return Err(Error::input("--max-steps", format!("expected a step count >= 0, got {n}"))),
        n => n.map(|n| n as u64),
    };
    let (mut sim, mut folder) = match resume {
        Some(given) => {
            let (mut sim, folder) = Folder::resume(&given)?;
            let (time, t_scene) = with_sim!(&sim, s => (s.time, s.scene.time.t_end));
            let dir = folder.dir().display();
            match t_end {
                Some(t) if t <= time => {
                    return Err(Error::input(
                        "--t-end",
                        format!("expected a time after the checkpoint's t = {time:e} s in {dir}, got {t:e} s"),
                    ))
                }
                Some(t) => with_sim!(&mut sim, s => s.scene.time.t_end = t),
                None if time >= t_scene => {
                    return Err(Error::input(
                        "--resume",
                        format!("the run in {dir} already reached its t_end = {t_scene:e} s; extend it with --t-end T (T > {time:e} s)"),
                    ))
                }
                None => {}
            }
            let steps = with_sim!(&sim, s => s.n_steps);
            report(format_args!(
                "sphjet: resuming {} at step {steps}",
                folder.dir().join(crate::checkpoint::FILE_NAME).display()
            ));
            *output_dir = Some(folder.dir().to_path_buf());
            (sim, folder)
        }
        None => {
            let mut overrides = parse_overrides(&set)?;
            if let Some(t) = t_end {
                overrides.push(("time.t_end".into(), format!("{t:e}")));
            }
            if surface {
                overrides.push(("output.surface".into(), "true".into()));
            }
            let scene = load_scene(scene.as_deref().unwrap_or(FLAGSHIP_SCENE), &overrides)?;
            let dir = out.unwrap_or_else(|| PathBuf::from("out").join(&scene.name));
            check_new_run(&dir, force)?;
            // The scene is built before anything is written: a rejected scene leaves no
            // folder and replaces no file (not even the scene.toml it may have been read from).
            let sim = AnySimulation::new(scene)?;
            let folder = Folder::create(&dir, sim.scene(), force)?;
            *output_dir = Some(dir);
            (sim, folder)
        }
    };
    let opts = RunOptions { t_end: sim.scene().time.t_end, max_steps, threads, checkpoint_every, progress_bar: true };
    let poll = || if INTERRUPTED.load(Ordering::SeqCst) { Control::Stop } else { Control::Continue };
    match with_sim!(&mut sim, s => drive(s, Some(&mut folder), &opts, &mut |_| poll()))? {
        Outcome::Completed => Ok(()),
        Outcome::Stopped => Err(Error::Interrupted),
    }
}
