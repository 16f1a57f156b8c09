//! Symmetry planes: a symmetric scene run in full and as the part on the kept side of its
//! planes agree to round-off (the sums run in another order, and the adaptive Δt's maxima
//! may differ in their last bits), and no fluid particle of the part ever crosses a plane. A
//! full-run particle that crossed a plane is matched with its mirror image: the part holds it
//! reflected back.

use sphjet::{Scene, Simulation};
use std::collections::HashMap;

/// Lattice key of an initial position (positions are (i + ½) dx from domain.min, and both
/// runs' lattices coincide where they overlap).
fn key<const D: usize>(x: &sphjet::math::Vector<D>, dx: f64) -> [i64; D] {
    std::array::from_fn(|a| (x[a] / dx * 2.0).round() as i64)
}

/// Runs both for `steps` steps; returns the largest |x_part − x_full| / dx over the part's
/// fluid particles, and the mass, momentum and energy the two report.
fn compare<const D: usize>(full: &str, part: &str, steps: usize, dx: f64) -> f64 {
    let full_scene = Scene::parse("full", full, &[]).expect("full scene");
    let part_scene = Scene::parse("part", part, &[]).expect("part scene");
    compare_scenes::<D>(full_scene, part_scene, steps, dx, 0.05)
}

/// [`compare`] of two scenes; the full run must reach `min_speed` (m/s): it really moved.
fn compare_scenes<const D: usize>(full_scene: Scene, part_scene: Scene, steps: usize, dx: f64, min_speed: f64) -> f64 {
    let mut a = Simulation::<D>::new(full_scene).expect("build full");
    let mut b = Simulation::<D>::new(part_scene).expect("build part");
    let planes = b.planes.clone();
    assert!(!planes.is_empty());
    let initial = |s: &Simulation<D>| -> HashMap<u64, [i64; D]> {
        (0..s.n_particles()).map(|i| (s.particles.id[i], key(&s.particles.x[i], dx))).collect()
    };
    let (ka, kb) = (initial(&a), initial(&b));
    for step in 0..steps {
        a.step().expect("full step");
        b.step().expect("part step");
        let p = &b.particles;
        for i in 0..p.len() {
            if p.kind[i] == sphjet::particles::Kind::Fluid {
                for k in 0..planes.planes.len() {
                    assert!(
                        planes.distance(k, &p.x[i]) > 0.0,
                        "step {step}: particle {} at {:?} crossed plane {k}",
                        p.id[i],
                        p.x[i].as_slice()
                    );
                }
            }
        }
    }
    let by_key: HashMap<[i64; D], usize> = (0..a.n_particles())
        .filter(|&i| a.particles.kind[i] == sphjet::particles::Kind::Fluid)
        .map(|i| (ka[&a.particles.id[i]], i))
        .collect();
    let mut worst = 0.0f64;
    let mut matched = 0;
    for j in 0..b.n_particles() {
        if b.particles.kind[j] != sphjet::particles::Kind::Fluid {
            continue;
        }
        // A particle of the full run that crossed a plane is, in the part, its mirror image
        // reflected back: compare with the nearest image.
        let i = by_key[&kb[&b.particles.id[j]]];
        let nearest = (0..planes.copies() as u8)
            .map(|mask| (planes.mirror_point(mask, &a.particles.x[i]) - b.particles.x[j]).norm())
            .fold(f64::INFINITY, f64::min);
        worst = worst.max(nearest / dx);
        matched += 1;
    }
    let (da, db) = (a.diagnostics(), b.diagnostics());
    assert_eq!(da.n_fluid, matched * b.planes.copies() as usize, "the part is 1/2^planes of the full run");
    assert!((db.mass_held / da.mass_held - 1.0).abs() < 1e-12, "mass: {} against {}", db.mass_held, da.mass_held);
    let rel = (db.kinetic_energy - da.kinetic_energy).abs() / da.kinetic_energy;
    assert!(rel < 1e-9, "kinetic energy {} against {} (relative {rel:e})", db.kinetic_energy, da.kinetic_energy);
    for axis in 0..D {
        let scale = (2.0 * da.kinetic_energy * da.mass_held).sqrt();
        assert!((db.momentum[axis] - da.momentum[axis]).abs() < 1e-9 * scale, "momentum axis {axis}");
    }
    // The runs really moved: the flow is not trivially at rest.
    assert!(da.max_speed > min_speed, "max speed {}", da.max_speed);
    worst
}

const COLUMN_2D: &str = r#"
name = "NAME"
dim = 2
dx = 0.01
gravity = [0.0, -9.81]
[domain]
min = [XMIN, -0.05]
max = [0.45, 0.45]
[fluid]
rho0 = 1000.0
viscosity = 0.01
[eos]
p0_factor = 100.0
v_ref = 1.4
[terms]
laminar_viscosity = true
[terms.xsph]
enabled = true
[terms.artificial_viscosity]
enabled = true
alpha = 0.02
[terms.density_diffusion]
enabled = true
[time]
t_end = 1.0
[[block]]
min = [BMIN, 0.0]
max = [0.1, 0.2]
initial = "hydrostatic"
[[wall]]
min = [-0.4, 0.0]
max = [0.4, 0.4]
SYMMETRY
"#;

fn column_2d(half: bool) -> String {
    let (xmin, bmin, sym) =
        if half { ("0.0", "0.0", "[[symmetry]]\naxis = \"x\"\nposition = 0.0") } else { ("-0.45", "-0.1", "") };
    COLUMN_2D.replace("XMIN", xmin).replace("BMIN", bmin).replace("SYMMETRY", sym).replace("NAME", "column")
}

#[test]
fn a_2d_column_collapsing_both_ways_matches_its_half() {
    let worst = compare::<2>(&column_2d(false), &column_2d(true), 400, 0.01);
    println!("2-D column, 400 steps: max |x_half - x_full| = {worst:.3e} dx");
    assert!(worst < 1e-9, "half and full runs differ by {worst:e} dx");
}

/// Two planes (a corner, where particles have three images) and surface tension (whose normals
/// the images copy): a square drop relaxing, without gravity, as a quarter.
#[test]
fn a_2d_drop_with_surface_tension_matches_its_quarter() {
    let text = |quarter: bool| {
        let (lo, sym) = if quarter {
            ("0.0", "[[symmetry]]\naxis = \"x\"\nposition = 0.0\n[[symmetry]]\naxis = \"y\"\nposition = 0.0")
        } else {
            ("-0.004", "")
        };
        format!(
            r#"
name = "drop"
dim = 2
dx = 0.0001
[domain]
min = [{lo}, {lo}]
max = [0.004, 0.004]
[fluid]
rho0 = 1000.0
viscosity = 0.02
surface_tension = 0.0728
[eos]
c0 = 5.0
[terms]
laminar_viscosity = true
[time]
t_end = 1.0
[[block]]
min = [{b}, {b}]
max = [0.0015, 0.0015]
{sym}
"#,
            b = if quarter { "0.0" } else { "-0.0015" }
        )
    };
    let worst = compare::<2>(&text(false), &text(true), 300, 0.0001);
    println!("2-D drop, 300 steps: max |x_quarter - x_full| = {worst:.3e} dx");
    assert!(worst < 1e-9, "quarter and full runs differ by {worst:e} dx");
}

/// 3-D: a column in the middle of a tank, as a quarter with planes x = 0 and z = 0.
#[test]
fn a_3d_column_matches_its_quarter() {
    let text = |quarter: bool| {
        let (lo, b, sym) = if quarter {
            ("0.0", "0.0", "[[symmetry]]\naxis = \"x\"\nposition = 0.0\n[[symmetry]]\naxis = \"z\"\nposition = 0.0")
        } else {
            ("-0.25", "-0.06", "")
        };
        format!(
            r#"
name = "column-3d"
dim = 3
dx = 0.02
gravity = [0.0, -9.81, 0.0]
[domain]
min = [{lo}, -0.1, {lo}]
max = [0.25, 0.3, 0.25]
[fluid]
rho0 = 1000.0
viscosity = 0.0
[eos]
p0_factor = 100.0
v_ref = 1.4
[terms.artificial_viscosity]
enabled = true
alpha = 0.02
[terms.xsph]
enabled = true
[time]
t_end = 1.0
[[block]]
min = [{b}, 0.0, {b}]
max = [0.06, 0.2, 0.06]
initial = "hydrostatic"
[[wall]]
min = [-0.2, 0.0, -0.2]
max = [0.2, 0.28, 0.2]
{sym}
"#
        )
    };
    let worst = compare::<3>(&text(false), &text(true), 150, 0.02);
    println!("3-D column, 150 steps: max |x_quarter - x_full| = {worst:.3e} dx");
    assert!(worst < 1e-9, "quarter and full runs differ by {worst:e} dx");
}

/// Two blocks colliding head-on at the plane (the part: one block driven into it), with a
/// power-law fluid, artificial stress and particle shifting: the fluid is pushed against the
/// plane for the whole run, and the reflection keeps it on its side.
#[test]
fn a_2d_head_on_collision_matches_its_half() {
    let text = |half: bool| {
        let sym = if half { "[[symmetry]]\naxis = \"x\"\nposition = 0.0" } else { "" };
        let lo = if half { "0.0" } else { "-0.2" };
        let mirror = if half {
            String::new()
        } else {
            "[[block]]\nmin = [-0.08, -0.04]\nmax = [-0.005, 0.04]\nvelocity = [1.0, 0.0]\n".to_string()
        };
        format!(
            r#"
name = "collision"
dim = 2
dx = 0.0025
[domain]
min = [{lo}, -0.2]
max = [0.2, 0.2]
[fluid]
rho0 = 1000.0
rheology = "power-law"
[fluid.power_law]
consistency = 0.05
flow_index = 0.6
viscosity_min = 0.001
viscosity_max = 1.0
[eos]
p0_factor = 10.0
v_ref = 1.0
[terms]
laminar_viscosity = true
[terms.artificial_stress]
preset = "paper"
[terms.shifting]
enabled = true
[time]
t_end = 1.0
[[block]]
min = [0.005, -0.04]
max = [0.08, 0.04]
velocity = [-1.0, 0.0]
{mirror}
{sym}
"#
        )
    };
    // The impact is violent: round-off grows from 1e-14 dx at 100 steps to 1e-10 dx at 400.
    let worst = compare::<2>(&text(false), &text(true), 300, 0.0025);
    println!("2-D collision, 300 steps: max |x_half - x_full| = {worst:.3e} dx");
    assert!(worst < 1e-9, "half and full runs differ by {worst:e} dx");
}

/// The mirror images are made and synced in particle order: a run with planes is
/// bit-identical for any thread count.
#[test]
fn a_run_with_planes_is_bit_identical_for_1_and_3_threads() {
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let s = Scene::load("impinging-jets", &[("dx".into(), "0.0005".into()), ("symmetry".into(), "yz".into())])
                .unwrap();
            let mut sim = Simulation::<3>::new(s).unwrap();
            for _ in 0..150 {
                sim.step().unwrap();
            }
            let p = &sim.particles;
            let mut rows: Vec<(u64, Vec<u64>)> = (0..p.len())
                .map(|i| (p.id[i], p.x[i].iter().chain(p.v[i].iter()).map(|c| c.to_bits()).collect()))
                .collect();
            rows.sort_unstable();
            (sim.time.to_bits(), rows)
        })
    };
    assert_eq!(run(1), run(3));
}

/// The built-in 3-D dam break as its half across the tank's width (`--set symmetry=z`: the
/// plane through the domain's centre, z = 0.073 m, with the block cut there).
#[test]
#[ignore = "slow tier (7 s on 2 cores): cargo test -- --ignored"]
fn the_3d_dam_break_matches_its_half_across_the_width() {
    let set = |extra: &[(&str, &str)]| -> Vec<(String, String)> {
        [("dx", "0.0146")].iter().chain(extra).map(|(k, v)| (k.to_string(), v.to_string())).collect()
    };
    let full = Scene::load("dam-break-3d", &set(&[])).unwrap();
    let half = Scene::load("dam-break-3d", &set(&[("symmetry", "z")])).unwrap();
    assert_eq!(half.symmetry.len(), 1);
    assert!((half.symmetry[0].position - 0.073).abs() < 1e-12 && (half.blocks[0].min[2] - 0.073).abs() < 1e-12);
    let worst = compare_scenes::<3>(full, half, 200, 0.0146, 0.05);
    println!("3-D dam break, 200 steps: max |x_half - x_full| = {worst:.3e} dx");
    assert!(worst < 1e-9, "half and full runs differ by {worst:e} dx");
}

/// Gauges count the mirror images: a point gauge, an elevation gauge and a wall gauge (on the
/// floor) on the plane read in the half what they read in the full run.
#[test]
fn gauges_on_the_plane_read_as_in_the_full_run() {
    let gauges = "[[gauge]]\nname = \"p\"\nkind = \"point\"\nposition = [0.0, 0.05]\n[[gauge]]\nname = \"h\"\nkind = \"elevation\"\nposition = [0.0, 0.1]\n[[gauge]]\nname = \"side\"\nkind = \"point\"\nposition = [0.08, 0.02]\n[[gauge]]\nname = \"floor\"\nkind = \"wall\"\nposition = [0.0, 0.0]\n";
    let build = |half: bool| {
        let text = format!("{}\n{gauges}", column_2d(half));
        Simulation::<2>::new(Scene::parse("g", &text, &[]).unwrap()).unwrap()
    };
    let (mut full, mut half) = (build(false), build(true));
    for _ in 0..200 {
        full.step().unwrap();
        half.step().unwrap();
    }
    let (a, b) = (full.gauge_values(), half.gauge_values());
    assert_eq!(a.len(), b.len());
    for (k, (x, y)) in a.iter().zip(&b).enumerate() {
        assert!(x.is_finite(), "gauge column {k} is dry in the full run");
        // Velocities across the plane are zero in both, to round-off.
        assert!((x - y).abs() <= 1e-9 * x.abs().max(1e-3), "gauge column {k}: {x} in full, {y} in half");
    }
}

/// A periodic axis beside a plane: Poiseuille flow (periodic in x) as the half channel between
/// one wall and the plane through the centre line (`--set symmetry=y`).
#[test]
fn poiseuille_flow_matches_its_half_channel() {
    let set = |extra: &[(&str, &str)]| -> Vec<(String, String)> {
        extra.iter().map(|(k, v)| (k.to_string(), v.to_string())).collect()
    };
    let full = Scene::load("poiseuille-2d", &set(&[])).unwrap();
    let half = Scene::load("poiseuille-2d", &set(&[("symmetry", "y")])).unwrap();
    assert!((half.symmetry[0].position - 5e-4).abs() < 1e-15);
    let worst = compare_scenes::<2>(full, half, 500, 2.5e-5, 1e-6);
    println!("Poiseuille, 500 steps: max |x_half - x_full| = {worst:.3e} dx");
    assert!(worst < 1e-9, "half and full runs differ by {worst:e} dx");
}
