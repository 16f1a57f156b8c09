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

fn fluid_count<const D: usize>(s: Scene) -> usize {
    let sim = Simulation::<D>::new(s).unwrap();
    sim.particles.kind.iter().filter(|&&k| k == Kind::Fluid).count()
}

/// Named shapes fill their inscribed figure: counts against the figure's volume / dx^D.
#[test]
fn sphere_circle_cylinder_and_slot_fill_their_figure() {
    let dx: f64 = 4e-5;
    // Laplace-3d's cube has half-side 0.806 mm: a sphere of R = 20 dx.
    let r3: f64 = 0.000806;
    let sphere = fluid_count::<3>(scene("laplace-3d", &[("dx", "4e-5"), ("block.0.shape", "\"sphere\"")]).unwrap());
    let want = 4.0 / 3.0 * std::f64::consts::PI * r3.powi(3) / dx.powi(3);
    assert!((sphere as f64 / want - 1.0).abs() < 0.02, "sphere: {sphere} particles, volume/dx³ = {want:.0}");
    // A cylinder along z: radius 0.806 mm, length 0.806 mm (the box halved along z).
    let cyl = scene(
        "laplace-3d",
        &[("dx", "4e-5"), ("block.0.shape", "\"cylinder\""), ("block.0.max", "[0.000806, 0.000806, 0.0]")],
    )
    .unwrap();
    assert_eq!(cyl.blocks[0].cylinder_axis(), Some(2));
    let n = fluid_count::<3>(cyl);
    let want = std::f64::consts::PI * r3 * r3 * r3 / dx.powi(3);
    assert!((n as f64 / want - 1.0).abs() < 0.02, "cylinder: {n} particles, volume/dx³ = {want:.0}");
    // 2-D: a circle of R = 0.886 mm and a slot 2R × R (two half-discs and a square).
    let r2 = 0.00088623;
    let circle = fluid_count::<2>(scene("laplace-2d", &[("dx", "4e-5"), ("block.0.shape", "\"circle\"")]).unwrap());
    let want = std::f64::consts::PI * r2 * r2 / (dx * dx);
    assert!((circle as f64 / want - 1.0).abs() < 0.02, "circle: {circle} particles, area/dx² = {want:.0}");
    let slot =
        scene("laplace-2d", &[("dx", "4e-5"), ("block.0.shape", "\"slot\""), ("block.0.min", "[-0.00088623, 0.0]")])
            .unwrap();
    let n = fluid_count::<2>(slot);
    let r = 0.5 * r2;
    let want = (std::f64::consts::PI * r * r + (2.0 * r2 - 2.0 * r) * 2.0 * r) / (dx * dx);
    assert!((n as f64 / want - 1.0).abs() < 0.02, "slot: {n} particles, area/dx² = {want:.0}");
}

#[test]
fn shapes_that_do_not_fit_their_box_or_dimension_are_refused() {
    let cases: [(&str, &[(&str, &str)], &str); 5] = [
        ("laplace-3d", &[("block.0.shape", "\"circle\"")], "block.0.shape"),
        ("laplace-2d", &[("block.0.shape", "\"sphere\"")], "block.0.shape"),
        ("laplace-2d", &[("block.0.shape", "\"circle\""), ("block.0.min", "[-0.00088623, 0.0]")], "block.0.max"),
        ("laplace-3d", &[("block.0.shape", "\"cylinder\"")], "block.0.shape"),
        ("laplace-3d", &[("block.0.shape", "\"sphere\""), ("block.0.max", "[0.000806, 0.000806, 0.0]")], "block.0.max"),
    ];
    for (name, set, field) in cases {
        let e = scene(name, set).unwrap_err().to_string();
        assert!(e.starts_with(field), "{set:?}: expected an error naming {field}, got: {e}");
    }
}

/// Particles from arrays join the scene's own; bad arrays are refused by key.
#[test]
fn particles_from_arrays_join_the_scene() {
    use sphjet::builder::Added;
    use sphjet::math::Vector;
    let s = scene("dam-break-2d", &[("dx", "0.02")]).unwrap();
    let n_scene = Simulation::<2>::new(s.clone()).unwrap().n_particles();
    let drop: Vec<Vector<2>> = (0..10).map(|i| Vector::<2>::new(0.3 + 0.02 * i as f64, 0.8)).collect();
    let added = Added {
        fluid_positions: drop.clone(),
        fluid_velocities: Some(vec![Vector::<2>::new(0.0, -1.0); 10]),
        fluid_pressure: Some(vec![500.0; 10]),
        ..Default::default()
    };
    let sim = Simulation::<2>::with_particles(s.clone(), &added).unwrap();
    assert_eq!(sim.n_particles(), n_scene + 10);
    let p = &sim.particles;
    let mine: Vec<usize> = (0..p.len()).filter(|&i| p.id[i] >= n_scene as u64).collect();
    assert_eq!(mine.len(), 10);
    for &i in &mine {
        assert_eq!(p.v[i], Vector::<2>::new(0.0, -1.0));
        assert!((sim.model.eos.pressure(p.rho[i]) - 500.0).abs() < 1e-9);
        assert!((p.m[i] - p.rho[i] * 0.02 * 0.02).abs() < 1e-15);
    }
    let bad = |a: Added<2>| match Simulation::<2>::with_particles(s.clone(), &a) {
        Ok(_) => panic!("accepted {a:?}"),
        Err(e) => e.to_string(),
    };
    let e = bad(Added { fluid_positions: vec![Vector::<2>::new(9.0, 0.5)], ..Default::default() });
    assert!(e.starts_with("fluid.positions") && e.contains("outside the domain"), "{e}");
    let e = bad(Added { fluid_positions: vec![drop[0], drop[0]], ..Default::default() });
    assert!(e.starts_with("fluid.positions") && e.contains("distinct"), "{e}");
    let e = bad(Added { fluid_positions: drop.clone(), fluid_mass: Some(vec![0.0; 10]), ..Default::default() });
    assert!(e.starts_with("fluid.mass"), "{e}");
    let e = bad(Added { fluid_positions: drop.clone(), fluid_density: Some(vec![1.0; 10]), ..Default::default() });
    assert!(e.starts_with("fluid.density") && e.contains("density_band"), "{e}");
    let e = bad(Added { fluid_positions: drop, fluid_density: Some(vec![1000.0; 9]), ..Default::default() });
    assert!(e.starts_with("fluid.density") && e.contains("10 rows"), "{e}");
}
