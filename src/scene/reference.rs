//! docs/scene-file.md, the scene file's reference, generated so that it cannot drift from the
//! code (`sphjet scene-reference > docs/scene-file.md`):
//!
//! - the keys, their order and their meanings are the fields of schema.rs and their `///`
//!   comments, read from the source text (embedded when the crate is built);
//! - a key's default is what serialising a scene that gives only the required keys holds;
//! - an enum key's allowed values are those serde names when it refuses one;
//! - units and bounds are [`KEYS`], one entry per key (the page is not written when a key has
//!   none, or an entry names no key). tests/engine/scene_reference.rs sets each numeric bound's
//!   edges in a scene and checks that the validation refuses a value just outside, naming the
//!   key, and accepts one just inside.

use super::*;
use crate::kernel::KernelKind;
use serde::de::{value::Error as DeError, DeserializeOwned, IntoDeserializer};

/// The schema's source, whose fields and `///` comments the page lists.
pub(super) const SCHEMA: &str = include_str!("schema.rs");

/// The command that writes docs/scene-file.md.
pub const COMMAND: &str = "sphjet scene-reference > docs/scene-file.md";

/// What values a key's validation accepts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Bound {
    /// Any value of the key's type.
    Any,
    /// One of the enum's names (listed from serde).
    Values,
    /// A number in an interval; `*_in`: the end is included. Infinite ends are open.
    Range { lo: f64, lo_in: bool, hi: f64, hi_in: bool },
    /// A whole number from `lo` to `hi`.
    Whole { lo: usize, hi: usize },
    /// A rule in words (shapes of lists, conditions between keys).
    Rule(&'static str),
}

const POSITIVE: Bound = Bound::Range { lo: 0.0, lo_in: false, hi: f64::INFINITY, hi_in: false };
const NON_NEGATIVE: Bound = Bound::Range { lo: 0.0, lo_in: true, hi: f64::INFINITY, hi_in: false };
const UNIT: Bound = Bound::Range { lo: 0.0, lo_in: true, hi: 1.0, hi_in: true };
const FACTOR: Bound = Bound::Range { lo: 0.0, lo_in: false, hi: 1.0, hi_in: true };
const POINT: Bound = Bound::Rule("`dim` finite numbers");
const OPTIONAL_POINT: Bound = Bound::Rule("`dim` finite numbers, or none");

/// Unit and bound of every key, by dotted path (`N`: the index of an array of tables), as the
/// checks in validate.rs (and `Scene::resolve_weber` in load.rs) apply them.
pub const KEYS: &[(&str, &str, Bound)] = &[
    ("name", "", Bound::Rule("a plain file name: not empty, `.` or `..`, no `/`, `\\` or control characters, at most 200 bytes")),
    ("description", "", Bound::Any),
    ("dim", "", Bound::Rule("2 or 3")),
    ("dx", "m", POSITIVE),
    ("h_over_dx", "", Bound::Range { lo: 0.5, lo_in: true, hi: 3.0, hi_in: true }),
    ("kernel", "", Bound::Values),
    ("gravity", "m/s²", OPTIONAL_POINT),
    ("domain.min", "m", POINT),
    ("domain.max", "m", Bound::Rule("`dim` finite numbers, each > domain.min's")),
    ("domain.periodic", "", Bound::Rule("`dim` flags, or none; a periodic axis is a whole number of dx long and at least 6h")),
    ("fluid.rho0", "kg/m³", POSITIVE),
    ("fluid.viscosity", "Pa·s", NON_NEGATIVE),
    ("fluid.rheology", "", Bound::Values),
    ("fluid.power_law.consistency", "Pa·sⁿ", POSITIVE),
    ("fluid.power_law.flow_index", "", POSITIVE),
    ("fluid.power_law.viscosity_min", "Pa·s", POSITIVE),
    ("fluid.power_law.viscosity_max", "Pa·s", Bound::Rule("> 0 and ≥ viscosity_min")),
    ("fluid.power_law.mode", "", Bound::Values),
    ("fluid.power_law.limiting_viscosity", "Pa·s", Bound::Rule("> 0; given when mode = \"limiting\", and only then")),
    ("fluid.surface_tension", "N/m", NON_NEGATIVE),
    ("eos.p0_factor", "", POSITIVE),
    ("eos.v_ref", "m/s", Bound::Rule("> 0; not with eos.c0; without either, jet_speed must be given")),
    ("eos.c0", "m/s", Bound::Rule("> 0; not with eos.v_ref")),
    ("eos.gamma", "", Bound::Range { lo: 1.0, lo_in: false, hi: f64::INFINITY, hi_in: false }),
    ("terms.laminar_viscosity", "", Bound::Any),
    ("terms.viscous_form", "", Bound::Values),
    ("terms.artificial_viscosity.enabled", "", Bound::Any),
    ("terms.artificial_viscosity.alpha", "", NON_NEGATIVE),
    ("terms.artificial_viscosity.beta", "", NON_NEGATIVE),
    ("terms.artificial_stress.preset", "", Bound::Values),
    ("terms.artificial_stress.lambda1", "", NON_NEGATIVE),
    ("terms.artificial_stress.lambda2", "", NON_NEGATIVE),
    ("terms.artificial_stress.exponent", "", POSITIVE),
    ("terms.xsph.enabled", "", Bound::Any),
    ("terms.xsph.epsilon", "", UNIT),
    ("terms.density_diffusion.enabled", "", Bound::Any),
    ("terms.density_diffusion.delta", "", UNIT),
    ("terms.shifting.enabled", "", Bound::Any),
    ("terms.shifting.coefficient", "", Bound::Range { lo: 0.0, lo_in: true, hi: 100.0, hi_in: true }),
    ("terms.shifting.reference_speed", "m/s", POSITIVE),
    ("terms.shifting.free_surface", "", Bound::Values),
    ("time.t_end", "s", POSITIVE),
    ("time.cfl", "", FACTOR),
    ("time.force_factor", "", FACTOR),
    ("time.viscous_factor", "", FACTOR),
    ("time.output_interval", "s", POSITIVE),
    ("output.surface", "", Bound::Rule("false in 2-D (a surface is of a 3-D flow)")),
    ("walls.slip", "", Bound::Values),
    ("walls.layers", "", Bound::Whole { lo: 1, hi: 10 }),
    ("walls.clamp_negative_pressure", "", Bound::Any),
    ("guards.density_band", "", POSITIVE),
    ("guards.min_dt_fraction", "", Bound::Range { lo: 0.0, lo_in: true, hi: 1.0, hi_in: false }),
    ("guards.min_pair_fraction", "", FACTOR),
    ("block.N.min", "m", Bound::Rule("`dim` finite numbers, inside the domain; none with mesh")),
    ("block.N.max", "m", Bound::Rule("`dim` finite numbers, at least dx above min on every axis, inside the domain")),
    ("block.N.mesh", "", Bound::Rule("the path of a closed surface mesh")),
    ("block.N.shape", "", Bound::Values),
    ("block.N.velocity", "m/s", OPTIONAL_POINT),
    ("block.N.initial", "", Bound::Values),
    ("block.N.speed", "m/s", Bound::Rule("> 0; given when initial = \"taylor-green\", and only then")),
    ("block.N.velocity_gradient", "1/s", Bound::Rule("`dim` rows of `dim` finite numbers, or none")),
    ("block.N.angular_velocity", "rad/s", Bound::Rule("1 finite number in 2-D, 3 in 3-D, or none")),
    ("block.N.velocity_centre", "m", OPTIONAL_POINT),
    ("wall.N.min", "m", Bound::Rule("`dim` finite numbers; none with mesh")),
    ("wall.N.max", "m", Bound::Rule("`dim` finite numbers, each > min's; none with mesh")),
    ("wall.N.mesh", "", Bound::Rule("the path of a closed surface mesh, not empty")),
    ("wall.N.solid", "", Bound::Values),
    ("wall.N.sides", "", Bound::Rule("among -x, +x, -y, +y (-z, +z in 3-D), none on a periodic axis; none with mesh")),
    ("wall.N.velocity", "m/s", OPTIONAL_POINT),
    ("wall.N.inverted", "", Bound::Rule("false")),
    ("jet_speed", "m/s", POSITIVE),
    ("weber", "", POSITIVE),
    ("nozzle.N.centre", "m", Bound::Rule("`dim` finite numbers, inside the domain (or the mirror image of another nozzle's, beyond a symmetry plane)")),
    ("nozzle.N.direction", "", Bound::Rule("`dim` finite numbers, not all zero")),
    ("nozzle.N.diameter", "m", Bound::Rule("≥ dx")),
    ("nozzle.N.speed", "m/s", POSITIVE),
    ("nozzle.N.profile", "", Bound::Values),
    ("nozzle.N.buffer_layers", "", Bound::Whole { lo: 1, hi: 20 }),
    ("outflow.shape", "", Bound::Values),
    ("outflow.centre", "m", Bound::Rule("`dim` finite numbers with shape = \"sphere\"; none with \"box\"")),
    ("outflow.radius", "m", Bound::Rule("> 0 with shape = \"sphere\"; none with \"box\"")),
    ("outflow.min", "m", Bound::Rule("`dim` finite numbers with shape = \"box\"; none with \"sphere\"")),
    ("outflow.max", "m", Bound::Rule("`dim` finite numbers, each > min's, with shape = \"box\"")),
    ("probes.centre", "m", POINT),
    ("probes.impingement_radius", "m", POSITIVE),
    ("probes.radii", "m", Bound::Rule("at least one, each > 0")),
    ("gauge.N.name", "", Bound::Rule("letters, digits, `_` or `-`, not empty; unique")),
    ("gauge.N.kind", "", Bound::Values),
    ("gauge.N.position", "m", Bound::Rule("`dim` finite numbers, inside the domain; kind point or elevation: not Δx/2 deep in a wall; kind wall: a wall particle within 2h")),
    ("gauge.N.interval", "s", Bound::Rule("at least time.t_end / 1e6, or 0: every step (t_end / the first Δt at most 1e6); the same for every gauge that states one")),
    ("gauge.N.dry_fraction", "", Bound::Range { lo: 0.0, lo_in: false, hi: 1.0, hi_in: false }),
    ("symmetry.N.axis", "", Bound::Rule("\"x\", \"y\" (or \"z\" in 3-D), not a periodic axis, one plane per axis")),
    ("symmetry.N.position", "m", Bound::Rule("domain.min or domain.max on that axis")),
];

/// A scene that gives only the keys that have no default, and every optional table, so that
/// serialising it shows every default.
pub(super) const MINIMAL: &str = r#"
name = "minimal"
dim = 3
dx = 0.01
domain = { min = [0.0, 0.0, 0.0], max = [1.0, 1.0, 1.0] }
eos = {}
time = { t_end = 1.0 }
outflow = { shape = "sphere" }
probes = { centre = [0.0, 0.0, 0.0], impingement_radius = 0.1, radii = [0.2] }
[fluid]
rho0 = 1000.0
power_law = { consistency = 1.0, flow_index = 1.0, viscosity_min = 1.0, viscosity_max = 1.0 }
[[block]]
[[wall]]
[[nozzle]]
centre = [0.5, 0.5, 0.5]
direction = [0.0, 0.0, 1.0]
diameter = 0.1
[[gauge]]
name = "g"
kind = "point"
position = [0.5, 0.5, 0.5]
[[symmetry]]
axis = "x"
position = 0.0
"#;

/// A struct or enum of schema.rs: its `///` comment and its fields or variants.
pub(super) struct Item {
    pub name: String,
    pub doc: String,
    pub is_enum: bool,
    /// (name, type, `///` comment, attributes).
    pub members: Vec<(String, String, String, String)>,
}

/// The structs and enums of `src`, read line by line (the layout rustfmt gives them).
pub(super) fn items(src: &str) -> Vec<Item> {
    let (mut items, mut doc, mut attrs) = (Vec::new(), Vec::<&str>::new(), String::new());
    let mut current: Option<Item> = None;
    for line in src.lines() {
        let t = line.trim();
        if let Some(d) = t.strip_prefix("///") {
            doc.push(d.trim());
            continue;
        }
        if t.starts_with("#[") {
            attrs.push_str(t);
            continue;
        }
        match current.as_mut() {
            None => {
                let head = line.strip_prefix("pub struct ").map(|r| (r, false));
                if let Some((rest, is_enum)) = head.or(line.strip_prefix("pub enum ").map(|r| (r, true))) {
                    let name = rest.split([' ', '{', '<']).next().unwrap_or_default().to_string();
                    current = Some(Item { name, doc: doc.join(" "), is_enum, members: Vec::new() });
                }
            }
            Some(_) if line == "}" => items.extend(current.take()),
            Some(item) if !item.is_enum => {
                if let Some((name, ty)) = t.strip_prefix("pub ").and_then(|r| r.split_once(": ")) {
                    let ty = ty.trim_end_matches(',').to_string();
                    item.members.push((name.to_string(), ty, doc.join(" "), attrs.clone()));
                }
            }
            Some(item) => {
                let name = t.trim_end_matches(',');
                if !name.is_empty() && name.chars().all(|c| c.is_ascii_alphanumeric()) {
                    item.members.push((name.to_string(), String::new(), doc.join(" "), attrs.clone()));
                }
            }
        }
        doc.clear();
        attrs.clear();
    }
    items
}

/// The value of `name = "..."` in an attribute line.
pub(super) fn attr<'a>(attrs: &'a str, name: &str) -> Option<&'a str> {
    let at = attrs.find(&format!("{name} = \""))? + name.len() + 4;
    attrs[at..].split('"').next()
}

/// The value a key has when its `skip_serializing_if` left it out of the serialised scene,
/// for the predicates that hold for one value only (`Vec::is_empty` and `Option::is_none`
/// leave a key unset instead).
pub(super) fn skipped_value(attrs: &str) -> Option<&'static str> {
    match attr(attrs, "skip_serializing_if")? {
        "is_false" => Some("false"),
        "is_zero" => Some("0.0"),
        "is_box" => Some("\"box\""),
        _ => None,
    }
}

/// serde's kebab-case of a variant name: `CylinderX` → `cylinder-x`.
fn kebab(name: &str) -> String {
    let mut out = String::new();
    for (k, c) in name.chars().enumerate() {
        if c.is_ascii_uppercase() && k > 0 {
            out.push('-');
        }
        out.push(c.to_ascii_lowercase());
    }
    out
}

/// The names serde accepts for the enum type `ty` (None when `ty` is no enum of the scene).
fn enum_values(ty: &str) -> Option<Vec<String>> {
    fn of<T: DeserializeOwned>() -> Vec<String> {
        let refusal = match T::deserialize(IntoDeserializer::<DeError>::into_deserializer("\u{1}")) {
            Err(e) => e.to_string(),
            Ok(_) => String::new(),
        };
        let expected = refusal.split_once("expected").map_or("", |(_, e)| e);
        expected.split('`').skip(1).step_by(2).map(str::to_string).collect()
    }
    Some(match ty {
        "KernelKind" => of::<KernelKind>(),
        "GaugeKind" => of::<GaugeKind>(),
        "Profile" => of::<Profile>(),
        "OutflowShape" => of::<OutflowShape>(),
        "Rheology" => of::<Rheology>(),
        "PowerLawMode" => of::<PowerLawMode>(),
        "ViscousForm" => of::<ViscousForm>(),
        "ShiftFreeSurface" => of::<ShiftFreeSurface>(),
        "StressPreset" => of::<StressPreset>(),
        "Slip" => of::<Slip>(),
        "Initial" => of::<Initial>(),
        "Shape" => of::<Shape>(),
        "MeshSide" => of::<MeshSide>(),
        _ => return None,
    })
}

/// How the page names a plain field type (None for any other type).
fn type_name(ty: &str) -> Option<&'static str> {
    Some(match ty {
        "f64" => "number",
        "usize" => "whole number",
        "bool" => "true or false",
        "String" => "text",
        "Vec<f64>" => "list of numbers",
        "Vec<bool>" => "list of true or false",
        "Vec<String>" => "list of texts",
        "Vec<Vec<f64>>" => "list of lists of numbers",
        _ => return None,
    })
}

/// A number as the page writes a bound's end.
fn number(x: f64) -> String {
    if x.is_infinite() {
        "∞".into()
    } else {
        format!("{x}")
    }
}

fn bound_text(b: &Bound, values: Option<&[String]>) -> String {
    match (b, values) {
        (Bound::Values, Some(v)) => v.iter().map(|s| format!("`\"{s}\"`")).collect::<Vec<_>>().join(", "),
        (Bound::Any, _) => "any".into(),
        (Bound::Range { lo, lo_in, hi, hi_in }, _) if hi.is_infinite() => {
            format!("{} {}", if *lo_in { "≥" } else { ">" }, number(*lo))
        }
        (Bound::Range { lo, lo_in, hi, hi_in }, _) => format!(
            "{}{}, {}{}",
            if *lo_in { "[" } else { "(" },
            number(*lo),
            number(*hi),
            if *hi_in { "]" } else { ")" }
        ),
        (Bound::Whole { lo, hi }, _) => format!("{lo} to {hi}"),
        (Bound::Rule(r), _) => r.to_string(),
        (Bound::Values, None) => panic!("Bound::Values is for enum keys"),
    }
}

/// `s` fit for a markdown table cell: rustdoc links as code, `|` and `<` escaped.
fn cell(s: &str) -> String {
    s.replace("[`", "`").replace("`]", "`").replace('|', "\\|").replace('<', "&lt;")
}

/// One table of the page: its heading, its description and its keys' rows.
struct Section {
    heading: String,
    doc: String,
    rows: Vec<String>,
}

struct Walk<'a> {
    items: &'a [Item],
    sections: Vec<Section>,
    /// The KEYS entries used so far.
    used: Vec<&'static str>,
}

pub(super) fn find_item<'a>(items: &'a [Item], name: &str) -> Option<&'a Item> {
    items.iter().find(|i| i.name == name)
}

impl Walk<'_> {
    /// The keys of struct `name` at `prefix`, with `defaults` the serialised table there.
    fn table(&mut self, name: &str, prefix: &str, heading: String, doc: String, defaults: Option<&toml::Value>) {
        let this = find_item(self.items, name).unwrap_or_else(|| panic!("schema.rs has no struct {name}"));
        let own = self.sections.len();
        self.sections.push(Section {
            heading,
            doc: if this.doc.is_empty() { doc } else { this.doc.clone() },
            rows: Vec::new(),
        });
        for (field, ty, doc, attrs) in &this.members {
            let key = attr(attrs, "rename").unwrap_or(field);
            let path = format!("{prefix}{key}");
            let (optional, inner) = match ty.strip_prefix("Option<").and_then(|t| t.strip_suffix('>')) {
                Some(t) => (true, t),
                None => (false, ty.as_str()),
            };
            let here = defaults.and_then(|d| d.get(key));
            if let Some(elem) = inner.strip_prefix("Vec<").and_then(|t| t.strip_suffix('>')) {
                if find_item(self.items, elem).is_some_and(|i| !i.is_enum) {
                    let first = here.and_then(|a| a.get(0));
                    self.table(elem, &format!("{path}.N."), format!("[[{path}]]"), doc.clone(), first);
                    continue;
                }
            }
            if find_item(self.items, inner).is_some_and(|i| !i.is_enum) {
                self.table(inner, &format!("{path}."), format!("[{path}]"), doc.clone(), here);
                continue;
            }
            let default = if optional {
                "unset".to_string()
            } else if !attrs.contains("default") {
                "required".to_string()
            } else {
                let shown = here.map(|v| v.to_string()).unwrap_or_else(|| match skipped_value(attrs) {
                    Some(v) => v.to_string(),
                    None if attr(attrs, "skip_serializing_if") == Some("Vec::is_empty") => "[]".to_string(),
                    None => panic!("{path}: no default serialised and no known skip_serializing_if ({attrs})"),
                });
                format!("`{shown}`")
            };
            let Some(&(entry, unit, bound)) = KEYS.iter().find(|(p, _, _)| *p == path) else {
                panic!("{path} has no unit and bound in scene::reference::KEYS")
            };
            self.used.push(entry);
            let values = enum_values(inner);
            assert_eq!(
                values.is_some(),
                bound == Bound::Values,
                "{path}: Bound::Values is for enum keys, and only them"
            );
            let type_shown = match (&values, type_name(inner)) {
                (Some(_), _) => "text",
                (None, Some(t)) => t,
                (None, None) => panic!("{path}: type {inner} is neither a scene table, an enum nor a plain value"),
            };
            let mut meaning = doc.clone();
            if let (Some(values), Some(e)) = (&values, find_item(self.items, inner)) {
                let named: Vec<String> =
                    e.members.iter().map(|(v, _, _, a)| attr(a, "rename").map_or(kebab(v), str::to_string)).collect();
                assert_eq!(
                    &named, values,
                    "{path}: the variants of {inner} read from schema.rs are not the names serde takes"
                );
                let described: Vec<String> = named
                    .iter()
                    .zip(&e.members)
                    .filter(|(_, (_, _, d, _))| !d.is_empty())
                    .map(|(n, (_, _, d, _))| format!("`\"{n}\"`: {d}"))
                    .collect();
                if !described.is_empty() {
                    meaning = format!("{meaning} {}", described.join(" "));
                }
            }
            assert!(!meaning.is_empty(), "{path} has no `///` comment in schema.rs");
            let row = [
                format!("`{path}`"),
                type_shown.to_string(),
                default,
                if unit.is_empty() { "–".into() } else { unit.to_string() },
                bound_text(&bound, values.as_deref()),
                meaning,
            ];
            let row: Vec<String> = row.iter().map(|c| cell(c)).collect();
            self.sections[own].rows.push(format!("| {} |", row.join(" | ")));
        }
    }
}

/// The text of docs/scene-file.md.
///
/// # Panics
/// When the schema and [`KEYS`] disagree (a key without an entry, an entry without a key, a
/// key without a `///` comment): the page is then not written, and its test fails.
pub fn markdown() -> String {
    let items = items(SCHEMA);
    let minimal: Scene = toml::from_str(MINIMAL).unwrap_or_else(|e| panic!("the minimal scene: {e}"));
    let defaults = toml::Value::try_from(&minimal).expect("a scene serialises");
    let mut walk = Walk { items: &items, sections: Vec::new(), used: Vec::new() };
    walk.table("Scene", "", "Top level".into(), String::new(), Some(&defaults));
    let unused: Vec<&str> = KEYS.iter().map(|k| k.0).filter(|k| !walk.used.contains(k)).collect();
    assert!(unused.is_empty(), "scene::reference::KEYS names keys the schema does not have: {unused:?}");

    let mut out = vec![
        format!("> Generated by `{COMMAND}` from the schema in src/scene/: edit the `///` comments of schema.rs and the units and bounds in reference.rs, not this page."),
        String::new(),
        "# The scene file".into(),
        String::new(),
        "A scene is a TOML file (or a built-in name: `sphjet scenes` lists them; `sphjet show NAME` prints one with every key: its value or default, or a commented line saying what leaving it unset means). Unknown keys are errors, and every error names the dotted key it is about.".into(),
        String::new(),
        "- **Key**: the dotted path, as `--set KEY=VALUE` and error messages name it; `N` is the index of a table in an array of tables (`[[block]]`: `block.0.min`), from 0.".into(),
        "- **Default**: *required* keys have none (within their table, when the table is optional); *unset* keys are optional and their meaning says what their absence does.".into(),
        "- **Bound**: what the validation accepts. Every number must be finite; `dim` is the scene's dimension.".into(),
        String::new(),
        "Short names for `--set`:".into(),
        String::new(),
        "| Short name | Key |".into(),
        "|---|---|".into(),
    ];
    out.extend(ALIASES.iter().map(|(short, path)| format!("| `{short}` | `{path}` |")));
    out.push(String::new());
    out.push("`symmetry` may also be a string: `\"none\"`, or the axes of planes through the domain's centre such as `\"z\"` or `\"yz\"`; each keeps the upper half of the domain and cuts the box blocks across the centre there.".into());
    for s in &walk.sections {
        if s.rows.is_empty() {
            continue;
        }
        out.push(String::new());
        out.push(format!("## {}", s.heading.replace(".N.", ".")));
        if !s.doc.is_empty() {
            out.push(String::new());
            out.push(s.doc.replace("[`", "`").replace("`]", "`"));
        }
        out.push(String::new());
        out.push("| Key | Type | Default | Unit | Bound | Meaning |".into());
        out.push("|---|---|---|---|---|---|".into());
        out.extend(s.rows.iter().cloned());
    }
    out.push(String::new());
    out.join("\n")
}
