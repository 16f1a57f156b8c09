//! The run driver: the one loop behind `sphjet run` and `Simulation.run(out=...)`.
//!
//! A run steps a simulation to an end time and, when it writes into an output [`Folder`],
//! keeps there: the frames and run.pvd ([`Output`]), the scene copy (scene.toml), checkpoints
//! on a schedule, the last good state after a numerical fault (replayed from the newest
//! checkpoint), the closing frame and final checkpoint (on completion and on a stop),
//! summary.json, for probe scenes crossings.npy, and for scenes with gauges gauges.csv and
//! gauges.json. The caller's callback runs between
//! steps and can stop the run at that step boundary (the CLI polls its Ctrl-C flag there,
//! Python its signals). Post-processing belongs to the caller, after [`drive`] returns: the
//! Python package runs the jets diagnostics on the finished folder (`sphjet.post.post_process`).

use crate::checkpoint;
use crate::error::{Error, Result};
use crate::io::{atomic_write, crossing_rows, write_npy, Output, CROSSING_COLUMNS};
use crate::scene::Scene;
use crate::sim::Simulation;
use crate::AnySimulation;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// One line on stderr: every message of a run goes through here. A closed stderr (a parent
/// that went away) must not abort the run, so write errors are dropped.
pub fn report(args: std::fmt::Arguments<'_>) {
    let _ = writeln!(std::io::stderr(), "{args}");
}

/// What the between-steps callback asks of the driver.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Control {
    Continue,
    /// Stop cleanly at this step boundary (an interrupt).
    Stop,
    /// Return from [`Driver::advance`] at this step boundary, to be called again.
    Pause,
}

/// How a run that raised no error ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Outcome {
    Completed,
    /// The callback asked to stop; the folder holds the closing frame and a checkpoint.
    Stopped,
}

/// The limits and settings of one run.
#[derive(Clone, Debug)]
pub struct RunOptions {
    /// Simulated time to stop at.
    pub t_end: f64,
    /// Stop after this many steps of this run.
    pub max_steps: Option<u64>,
    /// Worker threads, as reported in summary.json.
    pub threads: usize,
    /// Simulated seconds between checkpoints; None: at every frame; 0: only at the end.
    pub checkpoint_every: Option<f64>,
    /// A progress bar on stderr (shown only when stderr is a terminal).
    pub progress_bar: bool,
}

/// A requested thread count checked: 1 to 4× the cores (more only adds switching between
/// threads: 1000 threads on 2 cores ran 100× slower); errors name `field`.
pub fn thread_count(field: &str, n: i64) -> Result<usize> {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    if n < 1 || n as u64 > 4 * cores as u64 {
        return Err(Error::input(field, format!("expected 1 to {} (4x the {cores} cores), got {n}", 4 * cores)));
    }
    Ok(n as usize)
}

/// The files a run writes into its folder (frames/ is a folder), and so the files that a
/// forced new run removes: a user's other files in the folder are left alone.
pub const RUN_FILES: [&str; 14] = [
    "frames",
    "run.pvd",
    "summary.json",
    checkpoint::FILE_NAME,
    "crossings.npy",
    "drops.npy",
    "gauges.csv",
    "gauges.json",
    "scene.toml",
    "views.png",
    "views.gif",
    "spray.png",
    "surface",
    "surface.pvd",
];

/// The files in `dir` that show it holds a run (a scene.toml alone is only a scene).
fn earlier_run(dir: &Path) -> Vec<&'static str> {
    ["summary.json", checkpoint::FILE_NAME, "run.pvd", "frames"].into_iter().filter(|f| dir.join(f).exists()).collect()
}

/// Refuse a new run into `dir` when it holds another run, unless `force`. Reads only, so a
/// caller checks this before building a scene that may take long to build.
pub fn check_new_run(dir: &Path, force: bool) -> Result<()> {
    let found = earlier_run(dir);
    if force || found.is_empty() {
        return Ok(());
    }
    let d = dir.display();
    Err(Error::input(
        "--out",
        format!(
            "{d} holds another run ({}); replace it with --force (force=True in Python), write to another --out, or continue it with --resume {d}",
            found.join(", ")
        ),
    ))
}

/// The folder of a checkpoint given either as its run folder or as the checkpoint file.
pub fn resume_dir(given: &Path) -> &Path {
    match given.parent() {
        Some(p) if given.is_file() => {
            if p.as_os_str().is_empty() {
                Path::new(".")
            } else {
                p
            }
        }
        _ => given,
    }
}

/// Load a scene (a built-in name or a TOML file) with overrides; a checkpoint given in its
/// place is refused with the way to continue it (scene.rs cannot know checkpoints).
pub fn load_scene(name_or_path: &str, overrides: &[(String, String)]) -> Result<Scene> {
    if checkpoint::is_checkpoint(Path::new(name_or_path)) {
        return Err(Error::input(
            "scene",
            format!("{name_or_path} is a checkpoint, not a scene file; continue its run with sphjet run --resume DIR (its folder)"),
        ));
    }
    Scene::load(name_or_path, overrides)
}

/// A run's output folder: frames and run.pvd, the checkpoint and what the driver knows of it.
pub struct Folder {
    pub output: Output,
    checkpoint: PathBuf,
    /// Step count of the newest checkpoint on disk (the replay origin after a fault).
    saved_at: Option<u64>,
    /// Wall-clock seconds of the earlier parts of a resumed run (0 for a new run).
    wall_before: f64,
    /// When this invocation's part of the run started stepping.
    started: Instant,
    /// Whether a run at step 0 starts from its scene's state, so that a fault is replayed
    /// from the scene; false makes the driver checkpoint the start as the replay origin.
    pub start_is_scene: bool,
}

impl Folder {
    /// Open `dir` for a new run of the (already built) `scene`: refused when `dir` holds
    /// another run unless `force`, which removes that run's files ([`RUN_FILES`]) first. The
    /// scene (defaults included) is written as scene.toml, so the run can be repeated from
    /// that file alone. Call it only once the scene has been built, so a rejected scene
    /// leaves no folder and replaces no file.
    pub fn create(dir: &Path, scene: &Scene, force: bool) -> Result<Self> {
        check_new_run(dir, force)?;
        for f in RUN_FILES {
            let path = dir.join(f);
            let removed = if path.is_dir() { std::fs::remove_dir_all(&path) } else { std::fs::remove_file(&path) };
            match removed {
                Err(e) if e.kind() != std::io::ErrorKind::NotFound => return Err(Error::io(path.display(), e)),
                _ => {}
            }
        }
        let output = Output::create(dir, scene.output_interval())?;
        atomic_write(&dir.join("scene.toml"), scene.to_toml().as_bytes())?;
        Ok(Self {
            output,
            checkpoint: dir.join(checkpoint::FILE_NAME),
            saved_at: None,
            wall_before: 0.0,
            started: Instant::now(),
            start_is_scene: true,
        })
    }

    /// Reopen the folder of an earlier run (given as the folder or its checkpoint file) and
    /// load the simulation from its checkpoint.
    pub fn resume(given: &Path) -> Result<(AnySimulation, Self)> {
        let dir = resume_dir(given);
        let path = dir.join(checkpoint::FILE_NAME);
        let (sim, extra) = checkpoint::load(&path)?;
        let output = Output::resume(dir, &extra["output"])?;
        let steps = crate::with_sim!(&sim, s => s.n_steps);
        let wall_before = extra["wall_seconds_total"].as_f64().unwrap_or(0.0);
        let started = Instant::now();
        Ok((sim, Self { output, checkpoint: path, saved_at: Some(steps), wall_before, started, start_is_scene: true }))
    }

    /// Wall-clock seconds of the whole run so far, earlier resumed parts included.
    fn wall_total(&self) -> f64 {
        self.wall_before + self.started.elapsed().as_secs_f64()
    }

    pub fn dir(&self) -> &Path {
        &self.output.dir
    }

    fn save<const D: usize>(&mut self, sim: &Simulation<D>) -> Result<()> {
        // The output state goes along so that `--resume` continues this folder's frame series.
        // The wall time so far goes along so that the summary of a resumed run reports all parts.
        let extra = serde_json::json!({ "output": self.output.state(), "wall_seconds_total": self.wall_total() });
        checkpoint::save(sim, &self.checkpoint, &extra)?;
        self.saved_at = Some(sim.n_steps);
        Ok(())
    }

    /// Save unless the newest checkpoint already holds this step.
    fn save_final<const D: usize>(&mut self, sim: &Simulation<D>) -> Result<()> {
        if self.saved_at == Some(sim.n_steps) {
            return Ok(());
        }
        self.save(sim)
    }

    /// After a fault in the step after `good_steps`: rebuild that last good state by replaying
    /// from the newest checkpoint (or the scene's start) and save it. Determinism makes the
    /// replay reproduce the run exactly (with the run's own `t_end`, which shortens its last
    /// step); its cost is at most one checkpoint interval.
    fn save_last_good<const D: usize>(&mut self, failed: &Simulation<D>, good_steps: u64, t_end: f64) -> Result<()> {
        let mut sim = match self.saved_at {
            Some(at) if at == good_steps => return Ok(()),
            Some(at) if at < good_steps => checkpoint::load_as::<D>(&self.checkpoint)?.0,
            _ => Simulation::<D>::new(failed.scene.clone())?,
        };
        report(format_args!(
            "sphjet: replaying steps {} to {good_steps} to checkpoint the last good state",
            sim.n_steps
        ));
        while sim.n_steps < good_steps {
            sim.step_to(t_end)?;
        }
        self.save(&sim)?;
        report(format_args!(
            "sphjet: checkpoint of step {good_steps} (t = {:.6e} s) in {}",
            sim.time,
            self.checkpoint.display()
        ));
        Ok(())
    }
}

/// When the next checkpoint is due, every `every` simulated seconds (0: never by time).
struct Schedule {
    every: f64,
    next: f64,
}

impl Schedule {
    fn new(time: f64, every: f64) -> Self {
        Self { every, next: if every > 0.0 { (time / every).floor() * every + every } else { f64::INFINITY } }
    }

    fn due(&mut self, time: f64) -> bool {
        if self.every <= 0.0 || time < self.next * (1.0 - 1e-9) {
            return false;
        }
        while self.next <= time * (1.0 + 1e-9) {
            self.next += self.every;
        }
        true
    }
}

fn progress_bar(show: bool) -> indicatif::ProgressBar {
    if !show {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new(1000);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{bar:40} {percent:>3}% t = {msg} [{elapsed_precise} < {eta_precise}]")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar
}

/// Run `sim` to `opts.t_end` (or `opts.max_steps`), writing into `folder` when given, and
/// calling `between(sim)` after every step. Without a folder nothing is written.
///
/// A numerical fault returns its error after the folder received the last good state's
/// checkpoint and a summary with status "failed"; an output error returns after the summary
/// (when it can still be written).
pub fn drive<const D: usize>(
    sim: &mut Simulation<D>,
    folder: Option<&mut Folder>,
    opts: &RunOptions,
    between: &mut dyn FnMut(&Simulation<D>) -> Control,
) -> Result<Outcome> {
    let mut driver = Driver::begin(sim, folder, opts)?;
    while driver.advance(sim, between) {}
    driver.finish(sim)
}

/// [`drive`] in three parts, for a caller that must give the simulation up between steps
/// (Python, whose callbacks read it): [`Driver::begin`], [`Driver::advance`] until it returns
/// false, [`Driver::finish`]. The simulation is lent to each call, not held, and every call
/// must be given the same one.
pub struct Driver<'f> {
    folder: Option<&'f mut Folder>,
    opts: RunOptions,
    schedule: Option<Schedule>,
    bar: indicatif::ProgressBar,
    start: Instant,
    steps0: u64,
    good_steps: u64,
    run: Result<()>,
    failure: Result<()>,
    stopped: bool,
    done: bool,
}

impl<'f> Driver<'f> {
    /// Open the run: the first frame, and the replay-origin checkpoint when the run does not
    /// start from its scene.
    pub fn begin<const D: usize>(
        sim: &mut Simulation<D>,
        mut folder: Option<&'f mut Folder>,
        opts: &RunOptions,
    ) -> Result<Self> {
        let schedule =
            folder.as_deref().map(|f| Schedule::new(sim.time, opts.checkpoint_every.unwrap_or(f.output.interval)));
        if let Some(f) = folder.as_deref_mut() {
            f.started = Instant::now();
            // A resumed folder already holds the frame of its checkpoint's state.
            if f.saved_at != Some(sim.n_steps) {
                f.output.maybe_write(sim, true)?;
            }
            // A run that starts past step 0 with no checkpoint (a Python simulation stepped
            // before `run(out=...)`), or from a state the caller changed, is not the scene's
            // start: checkpoint it as the replay origin.
            if f.saved_at.is_none() && (sim.n_steps > 0 || !f.start_is_scene) {
                f.save(sim)?;
            }
        }
        Ok(Self {
            folder,
            opts: opts.clone(),
            schedule,
            bar: progress_bar(opts.progress_bar),
            start: Instant::now(),
            steps0: sim.n_steps,
            good_steps: sim.n_steps,
            run: Ok(()),
            failure: Ok(()),
            stopped: false,
            done: false,
        })
    }

    /// Step until the run ends or `between` asks to stop or pause; true while steps remain
    /// (after a [`Control::Pause`]), false once the run is over.
    pub fn advance<const D: usize>(
        &mut self,
        sim: &mut Simulation<D>,
        between: &mut dyn FnMut(&Simulation<D>) -> Control,
    ) -> bool {
        if self.done {
            return false;
        }
        let t_end = self.opts.t_end;
        let remaining = self.opts.max_steps.map(|m| m.saturating_sub(sim.n_steps - self.steps0));
        let mut paused = false;
        let (folder, schedule, bar) = (&mut self.folder, &mut self.schedule, &self.bar);
        let (good_steps, failure, stopped) = (&mut self.good_steps, &mut self.failure, &mut self.stopped);
        self.run = sim.run_until(t_end, remaining, |s| {
            *good_steps = s.n_steps;
            if let (Some(f), Some(sch)) = (folder.as_deref_mut(), schedule.as_mut()) {
                let written =
                    f.output.maybe_write(s, false).and_then(|_| if sch.due(s.time) { f.save(s) } else { Ok(()) });
                if let Err(e) = written {
                    *failure = Err(e);
                    return false;
                }
            }
            bar.set_position((1000.0 * s.time / t_end) as u64);
            bar.set_message(format!("{:.4e} s", s.time));
            match between(s) {
                Control::Continue => true,
                Control::Stop => {
                    *stopped = true;
                    false
                }
                Control::Pause => {
                    paused = true;
                    false
                }
            }
        });
        self.done = !paused || self.run.is_err() || self.failure.is_err();
        !self.done
    }

    /// Stop the run at this step boundary (as [`Control::Stop`] does), from outside `advance`.
    pub fn stop(&mut self) {
        self.stopped = true;
        self.done = true;
    }

    /// Close the run: the final checkpoint and frame (or the last good state after a fault),
    /// summary.json, crossings.npy and the gauges.
    pub fn finish<const D: usize>(self, sim: &mut Simulation<D>) -> Result<Outcome> {
        let Self { folder, opts, bar, start, steps0, good_steps, run, mut failure, stopped, .. } = self;
        let t_end = opts.t_end;
        bar.finish_and_clear();
        let wall = start.elapsed().as_secs_f64();
        let steps = sim.n_steps - steps0;
        let Some(f) = folder else {
            run.and(failure)?;
            return Ok(if stopped { Outcome::Stopped } else { Outcome::Completed });
        };
        let status = match (&run, &failure) {
            (Err(e), _) | (Ok(()), Err(e)) => format!("failed: {e}"),
            _ if stopped => "interrupted".to_string(),
            _ => "completed".to_string(),
        };
        if run.is_ok() && failure.is_ok() {
            // The final state is always checkpointed: a stopped run resumes from it, a completed
            // one can be extended with --resume DIR --t-end T. The checkpoint is taken before the
            // closing frame, which is off the output schedule when the run was stopped: a resumed
            // run writes its next scheduled frame over it, so its series is an unstopped run's.
            failure = f.save_final(sim).and_then(|()| f.output.maybe_write(sim, true).map(drop));
        } else if matches!(run, Err(Error::Numerical { .. })) {
            if let Err(e) = f.save_last_good(sim, good_steps, t_end) {
                report(format_args!("sphjet: could not checkpoint the last good state: {e}"));
            }
        }
        write_summary(sim, &f.output, &opts, (wall, f.wall_total()), steps, &status)?;
        if sim.scene.probes.is_some() {
            let rows = crossing_rows(&sim.sources.crossings);
            write_npy(&f.output.dir.join("crossings.npy"), &rows, CROSSING_COLUMNS.len())?;
        }
        if !sim.gauges.is_empty() {
            crate::io::write_gauges(&sim.gauges, &f.output.dir, D)?;
        }
        run.and(failure)?;
        let e = sim.ejection.report();
        report(format_args!(
            "sphjet: {} {status}: {} particles, {steps} steps to t = {:.4e} s in {wall:.2} s ({:.3e} particle-steps/s, {} threads), {} frames in {}; largest speed {:.3} m/s = {:.2} v_ref, {} particles ejected (faster than 1.5 v_ref = {:.3} m/s)",
            sim.scene.name,
            sim.n_particles(),
            sim.time,
            sim.n_particles() as f64 * steps as f64 / wall.max(1e-12),
            opts.threads,
            f.output.n_frames(),
            f.dir().display(),
            e.max_speed_over_run,
            e.max_speed_over_run_ratio,
            e.ejected_particles,
            e.ejection_threshold,
        ));
        if stopped {
            report(format_args!("sphjet: resume with: sphjet run --resume {}", f.dir().display()));
            return Ok(Outcome::Stopped);
        }
        Ok(Outcome::Completed)
    }
}

fn write_summary<const D: usize>(
    sim: &Simulation<D>,
    output: &Output,
    opts: &RunOptions,
    (wall, wall_total): (f64, f64),
    steps: u64,
    status: &str,
) -> Result<()> {
    let s = &sim.scene;
    let summary = serde_json::json!({
        "scene": s.name,
        "status": status,
        "dim": D,
        "n_particles": sim.n_particles(),
        "n_steps": sim.n_steps,
        "t_end": opts.t_end,
        "time": sim.time,
        "wall_seconds": wall,
        "wall_seconds_total": wall_total,
        "particle_steps_per_second": sim.n_particles() as f64 * steps as f64 / wall.max(1e-12),
        "threads": opts.threads,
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
            "mass_flux": n.full_mass_flux,
            "mass_flux_simulated": n.mass_flux(),
            "released": n.released,
        })).collect::<Vec<_>>(),
        "crossings_columns": CROSSING_COLUMNS,
        // Mirror planes: frames hold the simulated part only; crossings.npy, the nozzles' mass
        // flux and the diagnostics' sums are the full flow's.
        "symmetry": s.symmetry,
        "gauge_samples": sim.gauges.n_samples(D),
    });
    let text = serde_json::to_string_pretty(&summary).map_err(|e| Error::io("summary.json", e))?;
    atomic_write(&output.dir.join("summary.json"), text.as_bytes())
}
