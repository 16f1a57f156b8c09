//! Surface tension through breakup: the drops a pinch-off leaves, resolved or not, and lone
//! particles (issue 39). Each scene is small enough for the quick tier.

use sphjet::builder::Added;
use sphjet::math::Vector;
use sphjet::surface_tension::drop_curvature;
use sphjet::{Scene, Simulation};

const DX: f64 = 8.333333333333333e-5;

/// Water drops at Δx = 83 µm (the Rayleigh–Plateau scene's), cubic spline at h = 1.3 Δx,
/// c0 = 5 m/s (v_ref = 1.58 m/s), no gravity unless `gravity` is given.
fn scene(gravity: f64, t_end: f64) -> Scene {
    let text = format!(
        r#"name = "small-drops"
dim = 3
dx = {DX}
h_over_dx = 1.3
kernel = "cubic"
gravity = [0.0, 0.0, {gravity}]
[domain]
min = [-0.002, -0.002, -0.002]
max = [0.002, 0.002, 0.002]
[fluid]
rho0 = 1000.0
viscosity = 1e-3
surface_tension = 0.0728
[eos]
c0 = 5.0
[terms]
viscous_form = "monaghan-cleary"
[time]
t_end = {t_end}
"#
    );
    Scene::parse("small-drops (test)", &text, &[]).unwrap()
}

/// The `n` lattice points nearest the origin (a ball of the lattice), at spacing DX, shifted
/// by `at`.
fn lattice_ball(n: usize, at: [f64; 3]) -> Vec<Vector<3>> {
    let mut pts: Vec<Vector<3>> = Vec::new();
    for i in -4..=4 {
        for j in -4..=4 {
            for k in -4..=4 {
                pts.push(Vector::<3>::new(i as f64, j as f64, k as f64));
            }
        }
    }
    pts.sort_by(|a, b| a.norm().total_cmp(&b.norm()).then(a[0].total_cmp(&b[0])).then(a[1].total_cmp(&b[1])));
    pts.truncate(n);
    pts.iter().map(|p| p * DX + Vector::<3>::new(at[0], at[1], at[2])).collect()
}

fn with_fluid(scene: Scene, x: Vec<Vector<3>>) -> Simulation<3> {
    Simulation::<3>::with_particles(scene, &Added { fluid_positions: x, ..Default::default() }).unwrap()
}

#[test]
fn drops_within_one_support_take_the_curvature_of_their_sphere() {
    let h = 1.3 * DX;
    let ball = |r: f64| 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
    // A drop of 5 lattice particles: κ = 2/R of the ball of 5 Δx³, whatever the normals said.
    let v = 5.0 * DX.powi(3);
    let r = (3.0 * v / (4.0 * std::f64::consts::PI)).cbrt();
    for raw in [-3.0e4, 0.0, 7.0e3] {
        assert!((drop_curvature::<3>(raw, v, h) - 2.0 / r).abs() < 1e-9 / DX);
    }
    // Up to the ball of radius h; beyond it the normals' estimate stands.
    assert!((drop_curvature::<3>(1.0, ball(h), h) - 2.0 / h).abs() < 1e-9 / DX);
    assert_eq!(drop_curvature::<3>(1234.5, ball(h) * 1.001, h), 1234.5);
    // 2-D: the disc of the area, κ = 1/R.
    let a = 3.0 * DX * DX;
    assert!((drop_curvature::<2>(0.0, a, h) - 1.0 / (a / std::f64::consts::PI).sqrt()).abs() < 1e-9 / DX);
}

#[test]
fn drops_of_a_few_particles_stay_together() {
    // Drops of up to 9 particles (a ball of radius h = 1.3 Δx holds 9.2 Δx³) fit inside every
    // member's support. Before drop_curvature (issue 39) the drops of 4 and 9 threw particles
    // out of the 4 mm box at up to 2.4 m/s within 10 ms, from rest.
    for n in [2, 3, 4, 5, 7, 9] {
        let mut sim = with_fluid(scene(0.0, 0.01), lattice_ball(n, [0.0; 3]));
        sim.run_until(0.01, None, |_| true).unwrap_or_else(|e| panic!("{n} particles: {e}"));
        let p = &sim.particles;
        let centre = p.x.iter().fold(Vector::<3>::zeros(), |s, x| s + x) / n as f64;
        let spread = p.x.iter().map(|x| (x - centre).norm()).fold(0.0, f64::max) / DX;
        let radius = (3.0 * n as f64 / (4.0 * std::f64::consts::PI)).cbrt();
        let e = sim.diagnostics().ejection;
        eprintln!(
            "{n:2} particles: spread {spread:.2} dx (ball of the volume {radius:.2} dx), largest speed {:.3} m/s",
            e.max_speed_over_run
        );
        assert!(spread < radius + 1.0, "{n} particles: spread {spread} dx");
        // Nothing near the speed the EOS was sized for, let alone 1.5 times it.
        assert_eq!(e.ejected_particles, 0, "{n} particles: {e:?}");
        assert!(e.max_speed_over_run < 0.5 * e.reference_speed, "{n} particles: {e:?}");
    }
}

#[test]
fn a_lone_particle_moves_ballistically() {
    // A lone particle beside a drop of 27, under gravity: no neighbour, so no pressure and no
    // capillary force; it falls as x0 + v0 t + g t²/2.
    let mut x = lattice_ball(27, [0.0, 0.0, 0.0]);
    let x0 = Vector::<3>::new(1e-3, 0.0, 1e-3);
    x.push(x0);
    let v0 = Vector::<3>::new(-0.05, 0.02, 0.1);
    let mut v = vec![Vector::<3>::zeros(); x.len()];
    *v.last_mut().unwrap() = v0;
    let added = Added { fluid_positions: x, fluid_velocities: Some(v), ..Default::default() };
    let mut sim = Simulation::<3>::with_particles(scene(-9.81, 0.005), &added).unwrap();
    let id = 27;
    sim.run_until(0.005, None, |_| true).unwrap();
    let p = &sim.particles;
    let k = (0..p.len()).find(|&i| p.id[i] == id).unwrap();
    let t = sim.time;
    let g = Vector::<3>::new(0.0, 0.0, -9.81);
    let expected = x0 + v0 * t + g * (0.5 * t * t);
    assert!((p.x[k] - expected).norm() < 1e-12, "{:?} against {expected:?}", p.x[k]);
    assert!((p.v[k] - (v0 + g * t)).norm() < 1e-12);
    assert_eq!(p.rho[k], 1000.0);
}
