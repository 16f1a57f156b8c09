//! The ejection record: the largest fluid speed over a run and the particles thrown faster than
//! 1.5 v_ref, with v_ref = c0/√p0_factor; kept across a checkpoint.

use sphjet::checkpoint;
use sphjet::ejection::{Ejection, EJECTION_FACTOR};
use sphjet::math::Vector;
use sphjet::particles::{Kind, Particles};
use sphjet::{Scene, Simulation};

fn hydrostatic() -> Simulation<2> {
    let ov = [("dx".to_string(), "0.01".to_string())];
    Simulation::<2>::new(Scene::load("hydrostatic-2d", &ov).unwrap()).unwrap()
}

#[test]
fn reference_speed_is_the_speed_the_eos_was_sized_for() {
    let sim = hydrostatic();
    let e = sim.diagnostics().ejection;
    let expected = sim.model.eos.c0 / sim.scene.eos.p0_factor.sqrt();
    assert!((e.reference_speed - expected).abs() < 1e-12 * expected, "{e:?}");
    assert_eq!(e.ejection_threshold, EJECTION_FACTOR * e.reference_speed);
    assert_eq!(e.ejected_particles, 0);
    assert_eq!(e.first_ejection_time, None);
}

#[test]
fn a_thrown_particle_is_counted_once_and_kept_across_a_checkpoint() {
    let mut sim = hydrostatic();
    sim.run_until(1.0, Some(5), |_| true).unwrap();
    assert_eq!(sim.diagnostics().ejection.ejected_particles, 0, "a liquid at rest ejects nothing");
    // Throw one fluid particle upward at 3 v_ref, as a spurious force would.
    let v_ref = sim.ejection.reference_speed;
    let k = (0..sim.particles.len()).find(|&i| sim.particles.kind[i] == Kind::Fluid).unwrap();
    let id = sim.particles.id[k];
    sim.particles.v[k][1] = 3.0 * v_ref;
    sim.run_until(1.0, Some(1), |_| true).unwrap();
    let first = sim.time;
    sim.run_until(1.0, Some(2), |_| true).unwrap();
    let e = sim.diagnostics().ejection;
    assert_eq!(e.ejected_particles, 1, "{e:?}");
    assert_eq!(e.first_ejection_time, Some(first));
    assert!(e.max_speed_over_run_ratio > 2.0, "{e:?}");
    assert!(sim.ejection.ejected.contains(&id));

    let dir = std::env::temp_dir().join(format!("sphjet-ejection-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(checkpoint::FILE_NAME);
    checkpoint::save(&sim, &path, &serde_json::json!({})).unwrap();
    let (back, _) = checkpoint::load_as::<2>(&path).unwrap();
    assert_eq!(back.diagnostics().ejection, e);
    assert_eq!(back.ejection.ejected, sim.ejection.ejected);
    assert_eq!(back.ejection.max_speed_id, sim.ejection.max_speed_id);
    let _ = std::fs::remove_dir_all(dir);
}

fn particles(speeds: &[f64]) -> Particles<2> {
    let mut p = Particles::<2>::default();
    for (k, &s) in speeds.iter().enumerate() {
        p.push(Vector::<2>::new(k as f64, 0.0), Vector::<2>::new(0.0, s), 1000.0, 1.0, Kind::Fluid);
    }
    p
}

#[test]
fn counts_each_fast_particle_once_and_keeps_the_largest_speed() {
    let mut e = Ejection::new(2.0);
    e.record(&particles(&[1.0, 2.9, 0.5]), 0.1);
    assert_eq!(e.report().ejected_particles, 0);
    assert_eq!(e.report().first_ejection_time, None);
    e.record(&particles(&[3.5, 3.1, 0.5]), 0.2);
    e.record(&particles(&[3.2, 1.0, 4.0]), 0.3);
    let r = e.report();
    assert_eq!(r.ejected_particles, 3);
    assert_eq!(r.first_ejection_time, Some(0.2));
    assert_eq!((r.max_speed_over_run, r.max_speed_over_run_time), (4.0, 0.3));
    assert_eq!(r.max_speed_over_run_ratio, 2.0);
    assert_eq!(r.ejection_threshold, 3.0);
}
