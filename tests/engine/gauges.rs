//! Gauges: point values and the free-surface elevation against a hydrostatic column, samples on
//! the fixed clock without changing the steps, and bad gauge tables refused by name.

use sphjet::gauges::Gauges;
use sphjet::{Scene, Simulation};

fn scene(name: &str, set: &[(&str, &str)]) -> Scene {
    let ov: Vec<(String, String)> = set.iter().map(|(k, v)| (k.to_string(), v.to_string())).collect();
    Scene::load(name, &ov).unwrap()
}

fn column(sim: &Simulation<2>, name: &str) -> Vec<f64> {
    let columns = sim.gauges.columns(2);
    let c = columns.iter().position(|n| n == name).unwrap_or_else(|| panic!("no column {name} in {columns:?}"));
    sim.gauges.rows.iter().skip(c).step_by(columns.len()).copied().collect()
}

const TANK_GAUGES: &str = r#"[
  {name = "mid", kind = "point", position = [0.1, 0.1], interval = 0.002},
  {name = "floor", kind = "point", position = [0.1, 0.0]},
  {name = "air", kind = "point", position = [0.1, 0.27]},
  {name = "level", kind = "elevation", position = [0.07, 0.05]}
]"#;

/// The built-in tank (water 0.2 m deep at rest, exact Tait hydrostatic start, dx = 5 mm): a
/// point at mid-depth reads ρ0 g (H/2), the floor (a wall face) reads ρ0 g H less the offset
/// of a one-sided average, the air is dry, and the surface is at H.
#[test]
fn hydrostatic_column_pressure_and_level() {
    let mut sim = Simulation::<2>::new(scene("hydrostatic-2d", &[("gauge", TANK_GAUGES), ("t_end", "0.02")])).unwrap();
    sim.run_until(0.02, None, |_| true).unwrap();
    let (rho0, g, h_col, dx, h) = (1000.0, 9.81, 0.2, sim.scene.dx, sim.model.h);
    let time = column(&sim, "time");
    assert_eq!(time.len(), 11, "samples at 0, 2, ..., 20 ms: {time:?}");
    for (k, t) in time.iter().enumerate() {
        assert_eq!(*t, k as f64 * 0.002, "sample {k} is at k × interval");
    }
    let mid = column(&sim, "mid.pressure");
    let floor = column(&sim, "floor.pressure");
    let level = column(&sim, "level.elevation");
    eprintln!("mid {:?}\nfloor {:?}\nlevel {:?}", mid, floor, level);
    // At the start (the exact Tait hydrostatic lattice) a kernel average of the linear field
    // is exact to the lattice's discreteness.
    let (p_mid, p_floor) = (rho0 * g * (h_col - 0.1), rho0 * g * h_col);
    assert!((mid[0] - p_mid).abs() < 0.002 * p_mid, "mid-depth pressure {} at t = 0, expected {p_mid}", mid[0]);
    for k in 0..time.len() {
        // Later, the start's acoustic transient (weak compressibility, K = 100) moves the
        // pressure by up to 2.5 %.
        assert!(
            (mid[k] - p_mid).abs() < 0.03 * p_mid,
            "mid-depth pressure {} at t = {}, expected {p_mid}",
            mid[k],
            time[k]
        );
        // On the floor only fluid above it is averaged: the reading is that of a point at most h
        // above the face.
        assert!(
            floor[k] < p_floor && floor[k] > p_floor - rho0 * g * h,
            "floor pressure {} at t = {}",
            floor[k],
            time[k]
        );
        assert!((level[k] - h_col).abs() < 0.5 * dx, "elevation {} at t = {}, expected {h_col}", level[k], time[k]);
    }
    // The last sample is the final state: it agrees with the particles next to the point.
    let p = &sim.particles;
    let close: Vec<f64> = (0..p.len())
        .filter(|&i| {
            p.kind[i] == sphjet::particles::Kind::Fluid
                && ((p.x[i][0] - 0.1).powi(2) + (p.x[i][1] - 0.1).powi(2)).sqrt() < dx
        })
        .map(|i| sim.model.eos.pressure(p.rho[i]))
        .collect();
    let near = close.iter().sum::<f64>() / close.len() as f64;
    assert!(
        close.len() >= 3 && (mid[10] - near).abs() < 0.01 * near,
        "gauge {} against the {} particles within dx: {near}",
        mid[10],
        close.len()
    );
    assert!(column(&sim, "air.pressure").iter().all(|v| v.is_nan()), "a point 70 mm above the water is dry");
    assert!(column(&sim, "mid.velocity_y").iter().all(|v| v.abs() < 0.01), "the column is at rest");
    let density = column(&sim, "mid.density");
    let rho_mid = sim.model.eos.density(p_mid);
    assert!(density.iter().all(|r| (r / rho_mid - 1.0).abs() < 1e-4), "{density:?} against {rho_mid}");
}

/// Gauges read the state and nothing else: the particles of a run with gauges are bit for bit
/// those of the same run without.
#[test]
fn gauges_do_not_change_the_steps() {
    let set = [("dx", "0.02"), ("t_end", "0.1")];
    let mut plain = Simulation::<2>::new(scene("dam-break-2d", &set)).unwrap();
    let gauges = r#"[{name = "wall", kind = "point", position = [0.584, 0.02], interval = 0.0037},
                     {name = "h", kind = "elevation", position = [0.07, 0.1]}]"#;
    let mut gauged = Simulation::<2>::new(scene("dam-break-2d", &[set[0], set[1], ("gauge", gauges)])).unwrap();
    plain.run_until(0.1, None, |_| true).unwrap();
    gauged.run_until(0.1, None, |_| true).unwrap();
    assert_eq!(plain.n_steps, gauged.n_steps);
    for (a, b) in plain.particles.x.iter().zip(&gauged.particles.x) {
        assert_eq!(a[0].to_bits(), b[0].to_bits());
        assert_eq!(a[1].to_bits(), b[1].to_bits());
    }
    let time = column(&gauged, "time");
    assert_eq!(time.len(), 28, "samples at k × 3.7 ms up to 0.1 s: {time:?}");
    let level = column(&gauged, "h.elevation");
    assert!((level[0] - 0.292).abs() < 0.5 * 0.02, "the dam's column is 0.292 m high: {}", level[0]);
    assert!(level.windows(2).all(|w| w[1] <= w[0] + 1e-3), "the collapsing column only falls: {level:?}");
    assert!(*level.last().unwrap() < 0.27, "the column has fallen by t = 0.1 s: {level:?}");
}

/// Samples between two steps are the straight line between the steps' values; a sample on a
/// step is that step's value exactly.
#[test]
fn samples_interpolate_linearly_between_steps() {
    let s = scene(
        "hydrostatic-2d",
        &[("gauge", r#"[{name = "a", kind = "point", position = [0.1, 0.1], interval = 0.25}]"#)],
    );
    let mut g = Gauges::new(&s);
    g.record(0.0, &[1.0, 2.0, 3.0, 4.0], 0.1, &[5.0, 6.0, 7.0, 8.0]);
    assert_eq!(g.rows, vec![0.0, 1.0, 2.0, 3.0, 4.0]);
    g.record(0.1, &[0.0; 4], 0.35, &[1.0, 10.0, -1.0, 0.0]);
    assert_eq!(g.next, 2);
    let expect = [0.25, 0.6, 6.0, -0.6, 0.0];
    assert!(g.rows[5..].iter().zip(expect).all(|(a, b)| (a - b).abs() < 1e-12), "{:?}", &g.rows[5..]);
    g.record(0.35, &[9.0; 4], 0.5, &[7.0; 4]);
    assert_eq!(&g.rows[10..], &[0.5, 7.0, 7.0, 7.0, 7.0]);
}

#[test]
fn bad_gauges_are_refused_by_name() {
    let cases = [
        (r#"[{name = "a b", kind = "point", position = [0.1, 0.1]}]"#, "gauge.0.name"),
        (
            r#"[{name = "a", kind = "point", position = [0.1, 0.1]}, {name = "a", kind = "point", position = [0.1, 0.2]}]"#,
            "gauge.1.name",
        ),
        (r#"[{name = "a", kind = "point", position = [0.1]}]"#, "gauge.0.position"),
        (r#"[{name = "a", kind = "point", position = [0.1, 9.0]}]"#, "gauge.0.position"),
        (r#"[{name = "a", kind = "point", position = [0.1, 0.1], interval = 0.0}]"#, "gauge.0.interval"),
        (r#"[{name = "a", kind = "point", position = [0.1, 0.1], interval = 1e-30}]"#, "gauge.0.interval"),
        (
            r#"[{name = "a", kind = "point", position = [0.1, 0.1], interval = 0.1}, {name = "b", kind = "point", position = [0.1, 0.1], interval = 0.2}]"#,
            "gauge.1.interval",
        ),
        (r#"[{name = "a", kind = "point", position = [0.1, 0.1], dry_fraction = 1.5}]"#, "gauge.0.dry_fraction"),
        (r#"[{name = "a", kind = "elevation", position = [0.1, 0.1], dry_fraction = 0.5}]"#, "gauge.0.dry_fraction"),
        (r#"[{name = "a", kind = "probe", position = [0.1, 0.1]}]"#, "gauge"),
    ];
    for (gauges, field) in cases {
        let e = Scene::load("hydrostatic-2d", &[("gauge".to_string(), gauges.to_string())]).unwrap_err().to_string();
        assert!(e.contains(field), "{gauges}: expected an error naming {field}, got: {e}");
    }
    let tilted = [
        ("gauge".to_string(), r#"[{name = "a", kind = "elevation", position = [0.1, 0.1]}]"#.to_string()),
        ("gravity".to_string(), "[3.0, -9.0]".to_string()),
    ];
    let e = Scene::load("hydrostatic-2d", &tilted).unwrap_err().to_string();
    assert!(e.contains("gauge.0.kind") && e.contains("gravity along one axis"), "{e}");
}
