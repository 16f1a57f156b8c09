//! Initial velocity fields of blocks: a linear field (`velocity_gradient`) and a rigid
//! rotation (`angular_velocity`) about the block's centre, exact at every particle.

use sphjet::particles::Kind;
use sphjet::{Scene, Simulation};

fn scene(name: &str, set: &[(&str, &str)]) -> sphjet::error::Result<Scene> {
    let ov: Vec<(String, String)> = set.iter().map(|(k, v)| (k.to_string(), v.to_string())).collect();
    Scene::load(name, &ov)
}

#[test]
fn a_linear_field_is_exact_about_the_block_centre() {
    let s = scene(
        "laplace-2d",
        &[
            ("dx", "1e-4"),
            ("block.0.velocity_gradient", "[[2.0, 0.5], [0.0, -2.0]]"),
            ("block.0.velocity", "[0.1, 0.0]"),
        ],
    )
    .unwrap();
    let b = s.blocks[0].clone();
    let c = [0.5 * (b.min[0] + b.max[0]), 0.5 * (b.min[1] + b.max[1])];
    let sim = Simulation::<2>::new(s).unwrap();
    let p = &sim.particles;
    let mut n = 0;
    for i in (0..p.len()).filter(|&i| p.kind[i] == Kind::Fluid) {
        let (x, y) = (p.x[i][0] - c[0], p.x[i][1] - c[1]);
        let want = [0.1 + 2.0 * x + 0.5 * y, -2.0 * y];
        assert!(
            (p.v[i][0] - want[0]).abs() < 1e-14 && (p.v[i][1] - want[1]).abs() < 1e-14,
            "{:?} against {want:?}",
            p.v[i]
        );
        n += 1;
    }
    assert!(n > 100);
}

#[test]
fn a_rigid_rotation_is_omega_cross_r_in_2d_and_3d() {
    let s = scene(
        "laplace-2d",
        &[("dx", "1e-4"), ("block.0.angular_velocity", "[3.0]"), ("block.0.velocity_centre", "[0.0, 0.0]")],
    )
    .unwrap();
    let sim = Simulation::<2>::new(s).unwrap();
    let p = &sim.particles;
    for i in (0..p.len()).filter(|&i| p.kind[i] == Kind::Fluid) {
        let want = [-3.0 * p.x[i][1], 3.0 * p.x[i][0]];
        assert!((p.v[i][0] - want[0]).abs() < 1e-14 && (p.v[i][1] - want[1]).abs() < 1e-14);
    }
    let s = scene("laplace-3d", &[("dx", "2.5e-4"), ("block.0.angular_velocity", "[1.0, -2.0, 3.0]")]).unwrap();
    let b = s.blocks[0].clone();
    let c: Vec<f64> = (0..3).map(|a| 0.5 * (b.min[a] + b.max[a])).collect();
    let sim = Simulation::<3>::new(s).unwrap();
    let p = &sim.particles;
    let w = sphjet::math::Vector::<3>::new(1.0, -2.0, 3.0);
    for i in (0..p.len()).filter(|&i| p.kind[i] == Kind::Fluid) {
        let r = p.x[i] - sphjet::math::Vector::<3>::new(c[0], c[1], c[2]);
        assert!((p.v[i] - w.cross(&r)).norm() < 1e-14, "{:?}", p.v[i]);
    }
}

#[test]
fn bad_fields_are_refused_naming_the_key() {
    for (key, value, msg) in [
        ("block.0.velocity_gradient", "[[1.0, 0.0]]", "block.0.velocity_gradient: expected 2 rows of 2 numbers"),
        ("block.0.velocity_gradient", "[[1.0, 0.0], [0.0, nan]]", "block.0.velocity_gradient: expected finite numbers"),
        ("block.0.angular_velocity", "[1.0, 2.0, 3.0]", "block.0.angular_velocity: expected 1 component in 2-D"),
        ("block.0.velocity_centre", "[1.0]", "block.0.velocity_centre: expected 2 components"),
    ] {
        let e = scene("laplace-2d", &[(key, value)]).expect_err(key).to_string();
        assert!(e.contains(msg), "{e}");
    }
}
