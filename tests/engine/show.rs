//! `Scene::to_toml`, the text `sphjet show` prints: a complete template (every key of the
//! schema in its table, the unset ones commented) that parses back to the same scene and so
//! gives the same run.

use sphjet::scene::reference::KEYS;
use sphjet::scene::BUILTIN;
use sphjet::{Scene, Simulation};

/// (table, key) of every `key = ` line of `text`, commented or not, with the table of the
/// last header above it (commented or not; `block` for `[[block]]`).
fn keys_shown(text: &str) -> Vec<(String, String)> {
    let mut table = String::new();
    let mut out = Vec::new();
    for line in text.lines() {
        let line = line.strip_prefix("# ").unwrap_or(line);
        if let Some(h) = line.strip_prefix('[') {
            table = h.trim_start_matches('[').split(']').next().unwrap_or_default().to_string();
        } else if let Some((key, _)) = line.split_once(" = ") {
            if key.chars().all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_') {
                out.push((table.clone(), key.to_string()));
            }
        }
    }
    out
}

#[test]
fn show_prints_every_key_of_the_schema() {
    for (name, _) in BUILTIN {
        let text = Scene::load(name, &[]).unwrap().to_toml();
        let shown = keys_shown(&text);
        for (path, _, _) in KEYS {
            let (table, key) = path.rsplit_once('.').unwrap_or(("", path));
            let table = table.trim_end_matches(".N");
            assert!(
                shown.iter().any(|(t, k)| t == table && k == key),
                "{name}: `sphjet show` has no line for {path}:\n{text}"
            );
        }
    }
    // An unset optional key is a commented line that says what unset means; a set one is a key.
    let text = Scene::load("dam-break-2d", &[]).unwrap().to_toml();
    assert!(text.contains("\n# min_pair_fraction = ...  # unset: "), "{text}");
    let set = Scene::load("dam-break-2d", &[("guards.min_pair_fraction".into(), "0.25".into())]).unwrap();
    assert!(set.to_toml().contains("\nmin_pair_fraction = 0.25\n"));
}

#[test]
fn show_parses_back_to_the_same_scene() {
    let mut scenes: Vec<Scene> = BUILTIN.iter().map(|(name, _)| Scene::load(name, &[]).unwrap()).collect();
    // Optional keys set, tables present that the built-in scenes leave out.
    let set = |k: &str, v: &str| (k.to_string(), v.to_string());
    scenes.push(
        Scene::load(
            "dam-break-2d",
            &[
                set("guards.min_pair_fraction", "0.25"),
                set("terms.shifting.reference_speed", "3.0"),
                set("gauge.0.dry_fraction", "0.2"),
                set("walls.layers", "4"),
                set("fluid.surface_tension", "0.07"),
                set("block.0.shape", "\"ellipsoid\""),
                set("terms.artificial_stress.preset", "\"paper\""),
                set("terms.artificial_stress.lambda1", "0.01"),
            ],
        )
        .unwrap(),
    );
    for scene in scenes {
        let text = scene.to_toml();
        let back = Scene::parse("shown", &text, &[]).unwrap_or_else(|e| panic!("{}: {e}\n{text}", scene.name));
        assert_eq!(back, scene, "{}", scene.name);
        assert_eq!(back.to_toml(), text, "{}", scene.name);
    }
}

#[test]
fn a_shown_scene_runs_bit_identically() {
    for name in ["dam-break-2d", "drop-oscillation-2d"] {
        let dx = if name == "dam-break-2d" { "0.01" } else { "1e-4" };
        let scene = Scene::load(name, &[("dx".into(), dx.into())]).unwrap();
        let shown = Scene::parse("shown", &scene.to_toml(), &[]).unwrap();
        let (mut a, mut b) = (Simulation::<2>::new(scene).unwrap(), Simulation::<2>::new(shown).unwrap());
        a.run_until(1.0, Some(20), |_| true).unwrap();
        b.run_until(1.0, Some(20), |_| true).unwrap();
        assert_eq!(a.n_steps, 20);
        assert_eq!((a.time.to_bits(), a.n_steps), (b.time.to_bits(), b.n_steps), "{name}");
        assert!(a.particles.x == b.particles.x && a.particles.v == b.particles.v, "{name}");
        assert!(a.particles.rho.iter().zip(&b.particles.rho).all(|(p, q)| p.to_bits() == q.to_bits()), "{name}");
        assert_eq!(format!("{:?}", a.diagnostics()), format!("{:?}", b.diagnostics()), "{name}");
    }
}
