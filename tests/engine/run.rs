//! The run driver (`sphjet::run`): a stop at a step boundary leaves the closing frame and a
//! checkpoint from which a resumed run ends bit-identically to an unstopped one.

use sphjet::run::{drive, Control, Folder, Outcome, RunOptions};
use sphjet::{AnySimulation, Scene, Simulation};
use std::path::PathBuf;

fn tmpdir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sphjet-run-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn dam() -> Scene {
    let set = [("dx", "0.02"), ("t_end", "0.02"), ("output_interval", "0.005")];
    Scene::load("dam-break-2d", &set.map(|(k, v)| (k.to_string(), v.to_string()))).unwrap()
}

fn options(t_end: f64) -> RunOptions {
    RunOptions { t_end, max_steps: None, threads: 1, checkpoint_every: None, progress_bar: false }
}

fn pvd_times(dir: &std::path::Path) -> Vec<String> {
    let text = std::fs::read_to_string(dir.join("run.pvd")).unwrap();
    text.split("timestep=\"").skip(1).map(|s| s.split('"').next().unwrap().to_string()).collect()
}

#[test]
fn without_a_folder_the_callback_stops_the_run_and_nothing_is_written() {
    let scene = dam();
    let t_end = scene.time.t_end;
    let mut sim = Simulation::<2>::new(scene).unwrap();
    let mut calls = 0;
    let mut stop_at_5 = |_s: &Simulation<2>| {
        calls += 1;
        if calls == 5 {
            Control::Stop
        } else {
            Control::Continue
        }
    };
    assert_eq!(drive(&mut sim, None, &options(t_end), &mut stop_at_5).unwrap(), Outcome::Stopped);
    assert_eq!(sim.n_steps, 5);
    let outcome = drive(&mut sim, None, &options(t_end), &mut |_| Control::Continue).unwrap();
    assert_eq!(outcome, Outcome::Completed);
    assert_eq!(sim.time, t_end, "the last step lands on t_end");
}

#[test]
fn a_stopped_run_resumed_from_its_folder_ends_as_an_unstopped_one() {
    let (stopped, straight) = (tmpdir("stopped"), tmpdir("straight"));
    let scene = dam();
    let t_end = scene.time.t_end;

    let mut folder = Folder::create(&straight, &scene, false).unwrap();
    let mut a = Simulation::<2>::new(scene.clone()).unwrap();
    assert_eq!(
        drive(&mut a, Some(&mut folder), &options(t_end), &mut |_| Control::Continue).unwrap(),
        Outcome::Completed
    );

    let mut folder = Folder::create(&stopped, &scene, false).unwrap();
    let mut b = Simulation::<2>::new(scene).unwrap();
    let mut stop_mid = |s: &Simulation<2>| if s.time > 0.4 * t_end { Control::Stop } else { Control::Continue };
    assert_eq!(drive(&mut b, Some(&mut folder), &options(t_end), &mut stop_mid).unwrap(), Outcome::Stopped);
    // The closing frame is the stopped state, off the frame schedule.
    assert_eq!(pvd_times(&stopped).last().unwrap().parse::<f64>().unwrap(), b.time);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(stopped.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["status"], "interrupted");
    assert_eq!(summary["n_steps"], b.n_steps);

    let (sim, mut folder) = Folder::resume(&stopped).unwrap();
    let AnySimulation::D2(mut c) = sim else { panic!("a 2-D checkpoint") };
    assert_eq!((c.n_steps, c.time), (b.n_steps, b.time));
    assert_eq!(
        drive(&mut c, Some(&mut folder), &options(t_end), &mut |_| Control::Continue).unwrap(),
        Outcome::Completed
    );
    assert_eq!((c.n_steps, c.time.to_bits()), (a.n_steps, a.time.to_bits()));
    assert_eq!(c.particles.id, a.particles.id);
    assert!(c.particles.x.iter().zip(&a.particles.x).all(|(p, q)| p == q), "positions differ");
    // The resumed folder's frame series is the unstopped one's.
    assert_eq!(pvd_times(&stopped), pvd_times(&straight));
    for d in [stopped, straight] {
        let _ = std::fs::remove_dir_all(d);
    }
}

#[test]
fn a_new_run_into_a_run_folder_is_refused_unless_forced_which_removes_only_run_files() {
    let dir = tmpdir("force");
    let scene = dam();
    let t_end = scene.time.t_end;
    let mut folder = Folder::create(&dir, &scene, false).unwrap();
    let mut a = Simulation::<2>::new(scene.clone()).unwrap();
    drive(&mut a, Some(&mut folder), &options(t_end), &mut |_| Control::Continue).unwrap();
    let old_frames = std::fs::read_dir(dir.join("frames")).unwrap().count();
    assert!(old_frames > 2);
    std::fs::write(dir.join("notes.txt"), "mine").unwrap();
    std::fs::write(dir.join("views.png"), "old").unwrap();

    let e = Folder::create(&dir, &scene, false).err().expect("refused").to_string();
    assert!(e.starts_with("--out: ") && e.contains("--force") && e.contains("--resume"), "{e}");
    assert!(!e.contains('\n'));
    assert_eq!(std::fs::read_dir(dir.join("frames")).unwrap().count(), old_frames, "nothing removed on refusal");

    let mut folder = Folder::create(&dir, &scene, true).unwrap();
    for f in ["frames/frame_00001.vtu", "run.pvd", "summary.json", "checkpoint.sphjet", "views.png"] {
        assert!(!dir.join(f).exists(), "{f} of the old run remains");
    }
    assert_eq!(std::fs::read_to_string(dir.join("notes.txt")).unwrap(), "mine", "a user's file is kept");
    let mut b = Simulation::<2>::new(scene).unwrap();
    let short = RunOptions { max_steps: Some(2), ..options(t_end) };
    drive(&mut b, Some(&mut folder), &short, &mut |_| Control::Continue).unwrap();
    assert_eq!(pvd_times(&dir).len(), std::fs::read_dir(dir.join("frames")).unwrap().count());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn resume_accepts_the_checkpoint_file_as_well_as_its_folder() {
    let dir = tmpdir("resume-file");
    let scene = dam();
    let mut folder = Folder::create(&dir, &scene, false).unwrap();
    let mut a = Simulation::<2>::new(scene).unwrap();
    let opts = RunOptions { max_steps: Some(3), ..options(0.02) };
    drive(&mut a, Some(&mut folder), &opts, &mut |_| Control::Continue).unwrap();
    let (from_dir, _) = Folder::resume(&dir).unwrap();
    let (from_file, f) = Folder::resume(&dir.join("checkpoint.sphjet")).unwrap();
    assert_eq!(from_dir.scene().name, from_file.scene().name);
    assert_eq!(f.dir(), dir.as_path());
    let _ = std::fs::remove_dir_all(&dir);
}
