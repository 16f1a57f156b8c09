//! docs/scene-file.md is what `sphjet scene-reference` writes now, and the numeric bounds it
//! lists are those the validation applies.

use sphjet::scene::reference::{markdown, Bound, COMMAND, KEYS};
use sphjet::{Error, Scene};

#[test]
fn scene_file_page_is_current() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/docs/scene-file.md");
    let committed = std::fs::read_to_string(path).unwrap_or_default();
    assert!(committed == markdown(), "docs/scene-file.md is stale: regenerate it with `{COMMAND}`");
}

/// A scene in which every key with a numeric bound is checked: power-law fluid in limiting
/// mode, a Taylor-Green block, nozzles, walls, gauges, probes and the optional terms on.
const BASE: &str = r#"
name = "bounds"
dim = 3
dx = 0.01
jet_speed = 1.0
domain = { min = [0.0, 0.0, 0.0], max = [1.0, 1.0, 1.0] }
eos = { v_ref = 1.0 }
time = { t_end = 1.0, output_interval = 0.1 }
walls = { layers = 3 }
guards = { min_pair_fraction = 0.5 }
outflow = { shape = "sphere", centre = [0.5, 0.5, 0.5], radius = 2.0 }
probes = { centre = [0.5, 0.5, 0.5], impingement_radius = 0.1, radii = [0.2] }
[fluid]
rho0 = 1000.0
surface_tension = 0.07
rheology = "power-law"
power_law = { consistency = 0.01, flow_index = 0.5, viscosity_min = 1e-4, viscosity_max = 0.1, mode = "limiting", limiting_viscosity = 0.01 }
[terms]
artificial_stress = { preset = "paper" }
shifting = { enabled = true, reference_speed = 1.0 }
[[block]]
min = [0.1, 0.1, 0.1]
max = [0.5, 0.5, 0.5]
initial = "taylor-green"
speed = 1.0
[[wall]]
min = [0.0, 0.0, 0.0]
max = [1.0, 1.0, 1.0]
[[nozzle]]
centre = [0.5, 0.5, 0.9]
direction = [0.0, 0.0, -1.0]
diameter = 0.1
speed = 1.0
buffer_layers = 3
[[gauge]]
name = "g"
kind = "point"
position = [0.5, 0.5, 0.5]
interval = 0.01
dry_fraction = 0.2
"#;

/// The field of the first error of BASE with `key = value`, if any.
fn refused(key: &str, value: &str) -> Option<String> {
    match Scene::parse("bounds", BASE, &[(key.to_string(), value.to_string())]) {
        Ok(_) => None,
        Err(Error::Input { field, .. }) => Some(field),
        Err(e) => Some(format!("not an input error: {e}")),
    }
}

#[test]
fn numeric_bounds_are_the_validations() {
    assert_eq!(refused("name", "bounds"), None, "the base scene is valid");
    let mut probed = 0;
    for &(path, _, bound) in KEYS {
        let key = path.replace(".N.", ".0.");
        let (inside, outside): (Vec<String>, Vec<String>) = match bound {
            Bound::Range { lo, lo_in, hi, hi_in } => {
                let step = |x: f64| 1e-6 * x.abs().max(1.0);
                let mut inside = vec![if lo_in { lo } else { lo + step(lo) }];
                let mut outside = vec![if lo_in { lo - step(lo) } else { lo }];
                if hi.is_finite() {
                    inside.push(if hi_in { hi } else { hi - step(hi) });
                    outside.push(if hi_in { hi + step(hi) } else { hi });
                }
                let show = |v: Vec<f64>| v.into_iter().map(|x| format!("{x:?}")).collect();
                (show(inside), show(outside))
            }
            Bound::Whole { lo, hi } => {
                (vec![lo.to_string(), hi.to_string()], vec![(lo as i64 - 1).to_string(), (hi + 1).to_string()])
            }
            _ => continue,
        };
        for v in &inside {
            let got = refused(&key, v);
            assert!(got.as_deref() != Some(key.as_str()), "{key} = {v} is inside its bound {bound:?}, yet refused");
        }
        for v in &outside {
            assert_eq!(refused(&key, v).as_deref(), Some(key.as_str()), "{key} = {v} is outside its bound {bound:?}");
        }
        probed += 1;
    }
    assert!(probed >= 30, "only {probed} numeric bounds probed");
}
