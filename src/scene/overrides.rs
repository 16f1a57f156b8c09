//! `--set KEY=VALUE` overrides, the short names for the common keys ([`ALIASES`]) and the
//! `symmetry = "yz"` shortcut: edits of the parsed TOML tree, made before it is deserialised
//! and checked.

use super::one_line;
use super::printable;
use crate::error::{Error, Result};

/// Short names for the settings users change most, mapped to their dotted paths.
pub const ALIASES: &[(&str, &str)] = &[
    ("cfl", "time.cfl"),
    ("t_end", "time.t_end"),
    ("output_interval", "time.output_interval"),
    ("p0_factor", "eos.p0_factor"),
    ("c0", "eos.c0"),
    ("v_ref", "eos.v_ref"),
    ("rho0", "fluid.rho0"),
    ("viscosity", "fluid.viscosity"),
    ("sigma", "fluid.surface_tension"),
    ("artificial_stress", "terms.artificial_stress.preset"),
    ("xsph", "terms.xsph.enabled"),
    ("shifting", "terms.shifting.enabled"),
    ("jet_speed", "jet_speed"),
    ("weber", "weber"),
    ("outflow_radius", "outflow.radius"),
];
/// Parse a `--set` value as a TOML literal; anything that is not one is taken as a string,
/// except what opens like a list, table or quoted string (a typo there is reported, not
/// silently passed on as text). `nan` and `inf` are read in any case (`NaN`, `Inf`).
fn parse_value(key: &str, raw: &str) -> Result<toml::Value> {
    let lower = raw.trim().to_ascii_lowercase();
    let literal = match lower.as_str() {
        "nan" | "+nan" | "-nan" | "inf" | "+inf" | "-inf" => lower.as_str(),
        _ => raw,
    };
    match toml::from_str::<toml::Table>(&format!("v = {literal}")) {
        Ok(mut t) => Ok(t.remove("v").unwrap_or(toml::Value::String(raw.to_string()))),
        Err(e) => {
            let opening = raw.trim_start().chars().next();
            if let Some(c @ ('[' | '{' | '"' | '\'')) = opening {
                let what = match c {
                    '[' => "a list such as [0.0, -9.81] (check its brackets and commas)",
                    '{' => "an inline table such as { enabled = true } (check its braces)",
                    _ => "a quoted string with its closing quote",
                };
                return Err(Error::input(
                    key,
                    format!("expected {what}, got `{}` ({})", printable(raw), one_line(e.message())),
                ));
            }
            Ok(toml::Value::String(raw.to_string()))
        }
    }
}

/// Apply `key = value` to a TOML tree; `key` is an alias or a dotted path (array index allowed).
pub fn apply_override(tree: &mut toml::Value, key: &str, raw: &str) -> Result<()> {
    let path = ALIASES.iter().find(|(a, _)| *a == key).map(|(_, p)| *p).unwrap_or(key);
    let parts: Vec<&str> = path.split('.').collect();
    if parts.iter().any(|p| p.is_empty()) {
        let field = if key.is_empty() { "override".to_string() } else { printable(key) };
        return Err(Error::input(
            field,
            format!("key `{}`: expected KEY=VALUE with KEY a name or dotted path such as time.cfl", printable(key)),
        ));
    }
    let key = &printable(key);
    let mut cur = tree;
    for (depth, part) in parts.iter().enumerate() {
        let last = depth + 1 == parts.len();
        cur = match cur {
            toml::Value::Table(t) => {
                if last {
                    t.insert(part.to_string(), parse_value(key, raw)?);
                    return Ok(());
                }
                t.entry(part.to_string()).or_insert_with(|| toml::Value::Table(Default::default()))
            }
            toml::Value::Array(a) => {
                let len = a.len();
                let slot = part.parse::<usize>().ok().and_then(|i| a.get_mut(i)).ok_or_else(|| {
                    Error::input(key, format!("`{part}` is not an index into this array of {len} entries"))
                })?;
                if last {
                    *slot = parse_value(key, raw)?;
                    return Ok(());
                }
                slot
            }
            _ => return Err(Error::input(key, format!("`{part}` is inside a value that is not a table"))),
        };
    }
    Ok(())
}
/// `symmetry = "none" | "z" | "yz" | ...` (a string, as `--set symmetry=yz` gives): one plane
/// through the domain's centre normal to each listed axis, keeping the upper half: the domain's
/// min on that axis becomes its centre, and box blocks across the centre are cut there (their
/// lattice then starts at the plane, mirror-symmetric about it; it is the full block's lattice
/// when the cut falls on one of its lines). Blocks of other shapes across the centre are left
/// whole and refused as straddling. Replaced in the tree by the `[[symmetry]]` tables.
pub(super) fn expand_symmetry_shortcut(tree: &mut toml::Value) -> Result<()> {
    let Some(toml::Value::String(axes)) = tree.get("symmetry").cloned() else { return Ok(()) };
    let table = tree.as_table_mut().expect("a scene is a table");
    let number = |v: &toml::Value| v.as_float().or(v.as_integer().map(|i| i as f64));
    let expected = "expected \"none\" or the axes of planes through the domain's centre, such as \"z\" or \"yz\"";
    let mut planes = toml::value::Array::new();
    if axes != "none" {
        let mut seen = Vec::new();
        for c in axes.chars() {
            if !matches!(c, 'x' | 'y' | 'z') || seen.contains(&c) {
                return Err(Error::input("symmetry", format!("{expected}, got `{}`", printable(&axes))));
            }
            seen.push(c);
            let a = (c as u8 - b'x') as usize;
            let corner = |t: &toml::value::Table, k: &str| {
                t.get("domain").and_then(|d| d.get(k)).and_then(|m| m.get(a)).and_then(number)
            };
            let (Some(lo), Some(hi)) = (corner(table, "min"), corner(table, "max")) else {
                return Err(Error::input("symmetry", format!("axis {c}: the scene's domain has no such axis")));
            };
            let centre = 0.5 * (lo + hi);
            if let Some(m) = table.get_mut("domain").and_then(|d| d.get_mut("min")).and_then(|m| m.as_array_mut()) {
                m[a] = toml::Value::Float(centre);
            }
            for b in table.get_mut("block").and_then(|b| b.as_array_mut()).into_iter().flatten() {
                let is_box =
                    b.get("shape").and_then(|s| s.as_str()).is_none_or(|s| s == "box") && b.get("mesh").is_none();
                let spans = |k: &str| b.get(k).and_then(|m| m.get(a)).and_then(number);
                if let (true, Some(bl), Some(bh)) = (is_box, spans("min"), spans("max")) {
                    if bl < centre && bh > centre {
                        if let Some(m) = b.get_mut("min").and_then(|m| m.as_array_mut()) {
                            m[a] = toml::Value::Float(centre);
                        }
                    }
                }
            }
            let mut plane = toml::value::Table::new();
            plane.insert("axis".into(), toml::Value::String(c.to_string()));
            plane.insert("position".into(), toml::Value::Float(centre));
            planes.push(toml::Value::Table(plane));
        }
    }
    table.insert("symmetry".into(), toml::Value::Array(planes));
    Ok(())
}
