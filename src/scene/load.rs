//! Reading a scene: the built-in scenes, scene files, and parsing TOML text into a checked
//! [`Scene`].

use super::overrides::expand_symmetry_shortcut;
use super::validate::positive;
use super::{apply_override, one_line, printable, Scene};
use crate::error::{Error, Result};

/// Built-in scenes: (name, TOML text), the files under cases/ embedded in the binary.
pub const BUILTIN: &[(&str, &str)] = &[
    ("dam-break-2d", include_str!("../../cases/dam-break-2d.toml")),
    ("dam-break-3d", include_str!("../../cases/dam-break-3d.toml")),
    ("hydrostatic-2d", include_str!("../../cases/hydrostatic-2d.toml")),
    ("poiseuille-2d", include_str!("../../cases/poiseuille-2d.toml")),
    ("couette-2d", include_str!("../../cases/couette-2d.toml")),
    ("taylor-green-2d", include_str!("../../cases/taylor-green-2d.toml")),
    ("impinging-jets", include_str!("../../cases/impinging-jets.toml")),
    ("laplace-2d", include_str!("../../cases/laplace-2d.toml")),
    ("laplace-3d", include_str!("../../cases/laplace-3d.toml")),
    ("drop-oscillation-2d", include_str!("../../cases/drop-oscillation-2d.toml")),
    ("drop-oscillation-3d", include_str!("../../cases/drop-oscillation-3d.toml")),
    ("sheet-retraction-2d", include_str!("../../cases/sheet-retraction-2d.toml")),
    ("rayleigh-plateau-3d", include_str!("../../cases/rayleigh-plateau-3d.toml")),
    ("closed-rim-jets", include_str!("../../cases/closed-rim-jets.toml")),
    ("fluid-chain", include_str!("../../cases/fluid-chain.toml")),
];
/// Name and one-line description of each built-in scene.
pub fn builtin_scenes() -> Vec<(String, String)> {
    BUILTIN
        .iter()
        .map(|(name, text)| {
            let desc = toml::from_str::<toml::Table>(text)
                .ok()
                .and_then(|t| t.get("description").and_then(|d| d.as_str().map(str::to_owned)))
                .unwrap_or_default();
            (name.to_string(), desc)
        })
        .collect()
}

/// The TOML text of a built-in scene name or a file path.
pub fn scene_source(name_or_path: &str) -> Result<(String, String)> {
    if let Some((_, text)) = BUILTIN.iter().find(|(n, _)| *n == name_or_path) {
        return Ok((format!("built-in scene `{name_or_path}`"), text.to_string()));
    }
    let path = std::path::Path::new(name_or_path);
    if path.is_file() || name_or_path.ends_with(".toml") || name_or_path.contains('/') {
        let bytes = std::fs::read(path).map_err(|e| Error::io(name_or_path, e))?;
        let text = String::from_utf8(bytes).map_err(|_| {
            Error::input("scene", format!("{} is not UTF-8 text; expected a TOML scene file", printable(name_or_path)))
        })?;
        return Ok((name_or_path.to_string(), text));
    }
    let names: Vec<&str> = BUILTIN.iter().map(|(n, _)| *n).collect();
    Err(Error::input(
        "scene",
        format!("no built-in scene or file named `{}` (built-in: {})", printable(name_or_path), names.join(", ")),
    ))
}
/// A deserialiser's message in the scene's words: "invalid type: string "abc", expected f64"
/// becomes "expected a number, got the text "abc"", with no Rust type names in it.
fn plain_message(msg: &str) -> String {
    fn expected(what: &str) -> String {
        let what = what.trim();
        match what {
            "f64" | "f32" => "a number".into(),
            "usize" | "u64" | "u32" | "u16" | "u8" => "a whole number >= 0".into(),
            "i64" | "i32" | "i16" | "i8" | "isize" => "a whole number".into(),
            "a boolean" | "bool" => "true or false".into(),
            "a sequence" => "a list such as [1.0, 2.0]".into(),
            "a map" => "a table".into(),
            w if w.starts_with("struct ") || w.starts_with("a struct") => "a table".into(),
            w if w.starts_with("tuple struct ") => "a list".into(),
            w => w.to_string(),
        }
    }
    fn got(what: &str) -> String {
        let what = what.trim();
        for (prefix, name) in [("string ", "the text "), ("integer ", ""), ("floating point ", ""), ("boolean ", "")] {
            if let Some(v) = what.strip_prefix(prefix) {
                return format!("{name}{}", v.trim_matches('`'));
            }
        }
        match what {
            "sequence" => "a list".into(),
            "map" => "a table".into(),
            w => w.to_string(),
        }
    }
    for kind in ["invalid type: ", "invalid value: "] {
        if let Some((g, e)) = msg.strip_prefix(kind).and_then(|r| r.split_once(", expected ")) {
            return format!("expected {}, got {}", expected(e), got(g));
        }
    }
    if let Some((n, e)) = msg.strip_prefix("invalid length ").and_then(|r| r.split_once(", expected ")) {
        return format!("expected {}, got {n} entries", expected(e));
    }
    msg.to_string()
}
impl Scene {
    /// Parse and validate scene text, applying `overrides` (`(key, value)`) first.
    pub fn parse(origin: &str, text: &str, overrides: &[(String, String)]) -> Result<Scene> {
        Self::parse_in(origin, text, overrides, std::path::Path::new(""))
    }

    /// [`Scene::parse`] of a file in `folder`: relative mesh paths are taken from there and
    /// stored absolute, so that scene.toml in a run folder and a checkpoint find them too.
    pub fn parse_in(
        origin: &str,
        text: &str,
        overrides: &[(String, String)],
        folder: &std::path::Path,
    ) -> Result<Scene> {
        let tree: toml::Table = toml::from_str(text).map_err(|e| {
            let line = e.span().map(|s| text.bytes().take(s.start).filter(|&b| b == b'\n').count() + 1).unwrap_or(0);
            Error::input(format!("{origin} line {line}"), one_line(e.message()))
        })?;
        if tree.is_empty() {
            return Err(Error::input(
                origin,
                "the scene is empty (expected name, dim, dx, domain, fluid, eos, time, [[block]])",
            ));
        }
        let mut value = toml::Value::Table(tree);
        for (k, v) in overrides {
            apply_override(&mut value, k, v)?;
        }
        expand_symmetry_shortcut(&mut value)?;
        let scene: Scene = serde_path_to_error::deserialize(value).map_err(|e| {
            let path = e.path().to_string();
            let mut field =
                if path == "." || path.is_empty() { String::new() } else { path.replace('[', ".").replace(']', "") };
            let msg = plain_message(&printable(e.inner().message()));
            // A missing key is reported at its parent table: name the key itself.
            if let Some(key) = msg.strip_prefix("missing field `").and_then(|r| r.split('`').next()) {
                field = if field.is_empty() { key.to_string() } else { format!("{field}.{key}") };
            }
            if field.is_empty() {
                field = origin.to_string();
            }
            Error::input(printable(&field), msg)
        })?;
        let mut scene = scene;
        let base = std::env::current_dir().unwrap_or_default().join(folder);
        let meshes =
            scene.blocks.iter_mut().map(|b| &mut b.mesh).chain(scene.wall_boxes.iter_mut().map(|w| &mut w.mesh));
        for m in meshes.flatten() {
            if std::path::Path::new(m.as_str()).is_relative() {
                *m = base.join(m.as_str()).to_string_lossy().into_owned();
            }
        }
        scene.resolve_weber()?;
        scene.validate()?;
        Ok(scene)
    }

    /// `weber = We` sets the jet speed V = sqrt(We σ / (ρ0 R_j)) from the Weber number on the
    /// jet radius R_j (half the nozzles' common diameter), so that a capillary scene is set by
    /// its one dimensionless number. A jet_speed or nozzle speed beside it must agree (a run's
    /// scene.toml holds both): otherwise it is an error naming the speed's key.
    fn resolve_weber(&mut self) -> Result<()> {
        let Some(we) = self.weber else { return Ok(()) };
        positive("weber", we)?;
        let (sigma, rho0) = (self.fluid.surface_tension, self.fluid.rho0);
        if !(sigma.is_finite() && sigma >= 0.0 && rho0.is_finite() && rho0 > 0.0) {
            return Ok(()); // `validate` names fluid.surface_tension or fluid.rho0
        }
        if sigma == 0.0 {
            return Err(Error::input(
                "weber",
                format!(
                    "the Weber number needs a surface tension: expected fluid.surface_tension > 0 (N/m), got {sigma}"
                ),
            ));
        }
        let Some(first) = self.nozzles.first() else {
            return Err(Error::input(
                "weber",
                "the Weber number is on the jet radius: expected at least one [[nozzle]]",
            ));
        };
        let d = first.diameter;
        positive("nozzle.0.diameter", d)?;
        if let Some(i) = self.nozzles.iter().position(|n| n.diameter != d) {
            return Err(Error::input(
                format!("nozzle.{i}.diameter"),
                format!(
                    "weber needs nozzles of one diameter: expected {d} (nozzle 0's), got {}",
                    self.nozzles[i].diameter
                ),
            ));
        }
        let v = (we * sigma / (rho0 * 0.5 * d)).sqrt();
        let clash = |given: f64| (given - v).abs() > 1e-9 * v;
        if let Some(j) = self.jet_speed.filter(|&j| clash(j)) {
            return Err(Error::input(
                "jet_speed",
                format!("{j} m/s disagrees with weber = {we}, which sets the jet speed to {v} m/s: give one of them"),
            ));
        }
        if let Some((i, n)) = self.nozzles.iter().enumerate().find(|(_, n)| n.speed.is_some_and(clash)) {
            return Err(Error::input(
                format!("nozzle.{i}.speed"),
                format!(
                    "{} m/s disagrees with weber = {we}, which sets the jet speed to {v} m/s: give one of them",
                    n.speed.unwrap_or_default()
                ),
            ));
        }
        self.jet_speed = Some(v);
        Ok(())
    }

    /// Load a built-in scene or a file, with overrides.
    pub fn load(name_or_path: &str, overrides: &[(String, String)]) -> Result<Scene> {
        let (origin, text) = scene_source(name_or_path)?;
        // Mesh paths are relative to the scene file (to the working folder for a built-in
        // scene).
        let folder = match BUILTIN.iter().any(|(n, _)| *n == name_or_path) {
            true => std::path::PathBuf::new(),
            false => std::path::Path::new(name_or_path).parent().map(|p| p.to_path_buf()).unwrap_or_default(),
        };
        Self::parse_in(&origin, &text, overrides, &folder)
    }
}
