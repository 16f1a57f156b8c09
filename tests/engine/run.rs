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
    let mut stop_at_5 = |_t: f64| {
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

    let mut folder = Folder::create(&straight, &scene).unwrap();
    let mut a = Simulation::<2>::new(scene.clone()).unwrap();
    assert_eq!(drive(&mut a, Some(&mut folder), &options(t_end), &mut |_| Control::Continue).unwrap(), Outcome::Completed);

    let mut folder = Folder::create(&stopped, &scene).unwrap();
    let mut b = Simulation::<2>::new(scene).unwrap();
    let mut stop_mid = |t: f64| if t > 0.4 * t_end { Control::Stop } else { Control::Continue };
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
    assert_eq!(drive(&mut c, Some(&mut folder), &options(t_end), &mut |_| Control::Continue).unwrap(), Outcome::Completed);
    assert_eq!((c.n_steps, c.time.to_bits()), (a.n_steps, a.time.to_bits()));
    assert_eq!(c.particles.id, a.particles.id);
    assert!(c.particles.x.iter().zip(&a.particles.x).all(|(p, q)| p == q), "positions differ");
    // The resumed folder's frame series is the unstopped one's.
    assert_eq!(pvd_times(&stopped), pvd_times(&straight));
    for d in [stopped, straight] {
        let _ = std::fs::remove_dir_all(d);
    }
}
