//! Gauges: point values, the free-surface elevation and the wall pressure against a hydrostatic
//! column, samples on the fixed clock or every step without changing the steps, gauges.json,
//! and bad gauge tables (inside a wall, away from one) refused by name.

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
    g.record(0.0, Some(&[1.0, 2.0, 3.0, 4.0]), 0.1, &[5.0, 6.0, 7.0, 8.0]).unwrap();
    assert_eq!(g.rows, vec![0.0, 1.0, 2.0, 3.0, 4.0]);
    g.record(0.1, Some(&[0.0; 4]), 0.35, &[1.0, 10.0, -1.0, 0.0]).unwrap();
    assert_eq!(g.next, 2);
    let expect = [0.25, 0.6, 6.0, -0.6, 0.0];
    assert!(g.rows[5..].iter().zip(expect).all(|(a, b)| (a - b).abs() < 1e-12), "{:?}", &g.rows[5..]);
    g.record(0.35, Some(&[9.0; 4]), 0.5, &[7.0; 4]).unwrap();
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
        (r#"[{name = "a", kind = "point", position = [0.1, 0.1], interval = -0.1}]"#, "gauge.0.interval"),
        (r#"[{name = "a", kind = "point", position = [0.1, 0.1], interval = 1e-30}]"#, "gauge.0.interval"),
        (
            r#"[{name = "a", kind = "point", position = [0.1, 0.1], interval = 0.1}, {name = "b", kind = "point", position = [0.1, 0.1], interval = 0.2}]"#,
            "gauge.1.interval",
        ),
        (r#"[{name = "a", kind = "point", position = [0.1, 0.1], dry_fraction = 1.5}]"#, "gauge.0.dry_fraction"),
        (r#"[{name = "a", kind = "elevation", position = [0.1, 0.1], dry_fraction = 0.5}]"#, "gauge.0.dry_fraction"),
        (r#"[{name = "a", kind = "wall", position = [0.0, 0.1], dry_fraction = 0.5}]"#, "gauge.0.dry_fraction"),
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

const WALL_GAUGES: &str = r#"[
  {name = "w05", kind = "wall", position = [0.0, 0.05], interval = 0.01},
  {name = "w10", kind = "wall", position = [0.0, 0.10]},
  {name = "w15", kind = "wall", position = [0.0, 0.15]},
  {name = "floor", kind = "wall", position = [0.1, 0.0]},
  {name = "fluid10", kind = "point", position = [0.01, 0.10]},
  {name = "dry", kind = "wall", position = [0.2, 0.24]}
]"#;

/// Wall gauges on the tank's left wall at three heights and on its floor read ρ0 g (H − y):
/// within 0.3 % at the exact Tait start, and within 1 % averaged over 0.1-0.3 s, five periods
/// of the column's acoustic mode (4H/c0 = 0.04 s) after the start's transient. They follow the
/// fluid beside them: the settled column itself reads 0.6-0.9 % low (a point gauge in the fluid
/// 10 mm from the wall at y = 0.1 reads, on average, what the wall gauge there reads, to 0.15 %).
/// A wall gauge above the water reads 0.
#[test]
fn wall_gauges_read_the_hydrostatic_pressure() {
    let mut sim = Simulation::<2>::new(scene("hydrostatic-2d", &[("gauge", WALL_GAUGES), ("t_end", "0.3")])).unwrap();
    sim.run_until(0.3, None, |_| true).unwrap();
    let (rho0, g, h_col) = (1000.0, 9.81, 0.2);
    let time = column(&sim, "time");
    assert_eq!(time.len(), 31, "samples at 0, 10, ..., 300 ms: {time:?}");
    let settled: Vec<usize> = (0..time.len()).filter(|&k| time[k] >= 0.1 - 1e-12).collect();
    for (name, y) in [("w05", 0.05), ("w10", 0.1), ("w15", 0.15), ("floor", 0.0)] {
        let p = column(&sim, &format!("{name}.pressure"));
        let expect = rho0 * g * (h_col - y);
        let mean = settled.iter().map(|&k| p[k]).sum::<f64>() / settled.len() as f64;
        eprintln!(
            "{name}: {:+.3} % at t = 0, {:+.3} % over 0.1-0.3 s",
            100.0 * (p[0] / expect - 1.0),
            100.0 * (mean / expect - 1.0)
        );
        assert!((p[0] - expect).abs() < 0.003 * expect, "{name} reads {} Pa at t = 0, expected {expect}", p[0]);
        assert!((mean - expect).abs() < 0.01 * expect, "{name} reads {mean} Pa over 0.1-0.3 s, expected {expect}");
    }
    // 40 mm above the water no wall particle has fluid near it: each carries 0, and so does the face.
    assert!(column(&sim, "dry.pressure").iter().all(|&p| p == 0.0), "{:?}", column(&sim, "dry.pressure"));
    let mean = |name: &str| settled.iter().map(|&k| column(&sim, name)[k]).sum::<f64>() / settled.len() as f64;
    let (wall, fluid) = (mean("w10.pressure"), mean("fluid10.pressure"));
    assert!((wall - fluid).abs() < 0.0015 * fluid, "over 0.1-0.3 s: wall {wall} Pa, fluid beside it {fluid} Pa");
}

fn refusal(gauges: &str) -> String {
    match Simulation::<2>::new(scene("hydrostatic-2d", &[("gauge", gauges)])) {
        Ok(_) => format!("accepted: {gauges}"),
        Err(e) => e.to_string(),
    }
}

/// A point or elevation gauge at least Δx/2 deep in a wall (the tank's floor and side walls are
/// three layers of Δx = 5 mm) reads nothing but NaN; it is refused, as is a wall gauge with no
/// wall particle within 2h. A point on a face, or less than Δx/2 into the wall (a box side that
/// is not a whole number of spacings puts the lattice's face up to Δx/2 off), is accepted.
#[test]
fn gauges_inside_walls_or_away_from_them_are_refused() {
    let refused = [
        r#"[{name = "a", kind = "point", position = [0.1, -0.01]}]"#,
        r#"[{name = "a", kind = "point", position = [0.1, -0.003]}]"#,
        r#"[{name = "a", kind = "point", position = [-0.007, 0.1]}]"#,
        r#"[{name = "a", kind = "point", position = [0.207, 0.1]}]"#,
        r#"[{name = "a", kind = "elevation", position = [-0.01, 0.1]}]"#,
        r#"[{name = "a", kind = "point", position = [0.1, 0.1]}, {name = "b", kind = "wall", position = [0.1, 0.1]}]"#,
        r#"[{name = "a", kind = "wall", position = [0.1, 0.02]}]"#,
    ];
    for (k, gauges) in refused.iter().enumerate() {
        let e = refusal(gauges);
        let field = if k == 5 { "gauge.1.position" } else { "gauge.0.position" };
        assert!(e.starts_with(field) && !e.contains('\n'), "{gauges}: expected one line naming {field}, got: {e}");
    }
    let accepted = [
        r#"[{name = "a", kind = "point", position = [0.1, 0.0]}]"#,
        r#"[{name = "a", kind = "point", position = [0.1, -0.002]}]"#,
        r#"[{name = "a", kind = "point", position = [-0.05, 0.28]}]"#,
        r#"[{name = "a", kind = "wall", position = [0.2, 0.1]}]"#,
        r#"[{name = "a", kind = "wall", position = [0.1, 0.01]}]"#,
        r#"[{name = "a", kind = "wall", position = [0.1, -0.01]}]"#,
    ];
    for gauges in accepted {
        let e = refusal(gauges);
        assert!(e.starts_with("accepted"), "{gauges}: {e}");
    }
    // Outside the domain: refused with the scene, before any particle is made.
    let e = Scene::load(
        "hydrostatic-2d",
        &[("gauge".into(), r#"[{name = "a", kind = "wall", position = [0.1, -0.06]}]"#.into())],
    )
    .unwrap_err()
    .to_string();
    assert!(e.starts_with("gauge.0.position"), "{e}");
}

/// `interval = 0`: one sample at the start and one at the end of every step, at the steps'
/// times, each the state's values then (no interpolation).
#[test]
fn interval_zero_samples_every_step() {
    let gauges = r#"[{name = "a", kind = "point", position = [0.1, 0.1], interval = 0},
                     {name = "f", kind = "wall", position = [0.1, 0.0]}]"#;
    let mut sim = Simulation::<2>::new(scene("hydrostatic-2d", &[("gauge", gauges)])).unwrap();
    let mut times = vec![sim.time];
    let mut values = vec![sim.gauge_values()];
    for _ in 0..7 {
        sim.step().unwrap();
        times.push(sim.time);
        values.push(sim.gauge_values());
    }
    // A run that lands on t_end shortens its last step: that one is sampled at t_end.
    sim.run_until(sim.time + 0.5 * sim.dt, None, |_| true).unwrap();
    times.push(sim.time);
    values.push(sim.gauge_values());
    assert_eq!(sim.n_steps, 8);
    let width = sim.gauges.columns(2).len();
    assert_eq!(width, 1 + 4 + 1);
    assert_eq!(sim.gauges.n_samples(2), 9, "8 steps give 9 samples");
    for (k, row) in sim.gauges.rows.chunks_exact(width).enumerate() {
        assert_eq!(row[0].to_bits(), times[k].to_bits(), "sample {k} at t = {}, step end at {}", row[0], times[k]);
        for (a, b) in row[1..].iter().zip(&values[k]) {
            assert_eq!(a.to_bits(), b.to_bits(), "sample {k}: {row:?} against {:?}", values[k]);
        }
    }
    assert!(times.windows(2).all(|w| w[1] > w[0]));
}

/// Every-step gauges keep at most MAX_GAUGE_SAMPLES rows: a scene whose t_end over the first Δt
/// exceeds it is refused when built, and a run that reaches it stops with an error naming the
/// interval.
#[test]
fn every_step_gauges_are_bounded() {
    let gauges = r#"[{name = "a", kind = "point", position = [0.1, 0.1]}, {name = "b", kind = "wall", position = [0.0, 0.1], interval = 0}]"#;
    let e = Simulation::<2>::new(scene("hydrostatic-2d", &[("gauge", gauges), ("t_end", "1000")]))
        .err()
        .unwrap()
        .to_string();
    assert!(e.starts_with("gauge.1.interval") && e.contains("samples"), "{e}");
    let mut g = Gauges::new(&scene("hydrostatic-2d", &[("gauge", gauges)]));
    assert!(g.every_step());
    g.record(0.0, Some(&[1.0; 5]), 0.1, &[2.0; 5]).unwrap();
    assert_eq!(g.rows, [0.0, 1.0, 1.0, 1.0, 1.0, 1.0, 0.1, 2.0, 2.0, 2.0, 2.0, 2.0]);
    g.next = sphjet::scene::MAX_GAUGE_SAMPLES as u64;
    let e = g.record(0.1, None, 0.2, &[3.0; 5]).unwrap_err().to_string();
    assert!(e.starts_with("gauge.1.interval"), "{e}");
}

/// gauges.json holds no null: a point gauge's dry_fraction is the one it runs with (the
/// default when unset), and the other kinds have none.
#[test]
fn gauges_json_has_no_null() {
    let gauges = r#"[{name = "a", kind = "point", position = [0.1, 0.1]},
                     {name = "b", kind = "point", position = [0.1, 0.05], dry_fraction = 0.3},
                     {name = "h", kind = "elevation", position = [0.1, 0.1]},
                     {name = "w", kind = "wall", position = [0.0, 0.1], interval = 0}]"#;
    let mut sim = Simulation::<2>::new(scene("hydrostatic-2d", &[("gauge", gauges)])).unwrap();
    sim.step().unwrap();
    let dir = std::env::temp_dir().join(format!("sphjet-gauges-json-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    sphjet::io::write_gauges(&sim.gauges, &dir, 2).unwrap();
    let text = std::fs::read_to_string(dir.join("gauges.json")).unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
    assert!(!text.contains("null"), "{text}");
    let meta: serde_json::Value = serde_json::from_str(&text).unwrap();
    let g = meta["gauges"].as_array().unwrap();
    assert_eq!(g[0]["dry_fraction"], sphjet::gauges::DRY_FRACTION);
    assert_eq!(g[1]["dry_fraction"], 0.3);
    assert!(g[2].get("dry_fraction").is_none() && g[3].get("dry_fraction").is_none(), "{text}");
    assert_eq!(g[3]["kind"], "wall");
    assert_eq!(g[3]["columns"], serde_json::json!(["w.pressure"]));
    assert_eq!(
        (meta["interval"].as_f64(), meta["every_step"].as_bool(), meta["samples"].as_u64()),
        (Some(0.0), Some(true), Some(2))
    );
}
