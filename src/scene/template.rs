//! The scene as a complete template (`Scene::to_toml`, hence `sphjet show`, scene.toml in a
//! run's folder and `Simulation.scene_toml`): every key of the schema in its table. A key that
//! is set, or has a default, is written with its value; an optional key that is unset is a
//! commented line `# key = ...  # unset: <its meaning>`; an optional table that is absent (or
//! an array of tables with no entry) is commented out whole, its header marked `unset` (or
//! `none`) and each key shown with its default, `required` or `unset`. The keys, their order
//! and their meanings are those docs/scene-file.md lists, read from schema.rs by
//! [`super::reference`]. Parsing the text gives the scene back.

use super::reference::{attr, find_item, items, skipped_value, Item, MINIMAL, SCHEMA};
use super::Scene;
use toml::{Table, Value};

/// The template of `scene`.
pub fn template(scene: &Scene) -> Result<String, toml::ser::Error> {
    let items = items(SCHEMA);
    let value = Value::try_from(scene)?;
    let minimal: Scene = toml::from_str(MINIMAL).expect("the minimal scene parses");
    let defaults = Value::try_from(&minimal)?;
    let mut out = Vec::new();
    let w = Writer { items: &items };
    w.keys("Scene", "", value.as_table(), defaults.as_table(), &mut out);
    out.push(String::new());
    Ok(out.join("\n"))
}

struct Writer<'a> {
    items: &'a [Item],
}

/// A `///` comment on one line, rustdoc links as code.
fn meaning(doc: &str) -> String {
    doc.replace("[`", "`").replace("`]", "`")
}

impl Writer<'_> {
    /// The struct of schema.rs named `ty`, when it is one (not an enum or a plain type).
    fn table_type(&self, ty: &str) -> Option<&Item> {
        find_item(self.items, ty).filter(|i| !i.is_enum)
    }

    /// The keys of struct `name` at `prefix` (`terms.`): from `here`, the serialised table, or
    /// commented out when `here` is None (the table is absent), with `defaults` the minimal
    /// scene's table there.
    fn keys(&self, name: &str, prefix: &str, here: Option<&Table>, defaults: Option<&Table>, out: &mut Vec<String>) {
        let this = find_item(self.items, name).unwrap_or_else(|| panic!("schema.rs has no struct {name}"));
        let mut tables = Vec::new();
        for member in &this.members {
            let (field, ty, doc, attrs) = member;
            let key = attr(attrs, "rename").unwrap_or(field);
            let (optional, inner) = match ty.strip_prefix("Option<").and_then(|t| t.strip_suffix('>')) {
                Some(t) => (true, t),
                None => (false, ty.as_str()),
            };
            let element = inner.strip_prefix("Vec<").and_then(|t| t.strip_suffix('>'));
            if self.table_type(inner).is_some() || element.and_then(|e| self.table_type(e)).is_some() {
                tables.push(member);
                continue;
            }
            let doc = meaning(doc);
            let value =
                here.and_then(|t| t.get(key)).map(Value::to_string).or(skipped_value(attrs).map(str::to_string));
            out.push(match (here, value) {
                (Some(_), Some(v)) => format!("{key} = {v}"),
                (Some(_), None) => format!("# {key} = ...  # unset: {doc}"),
                (None, _) if !optional && !attrs.contains("default") => format!("# {key} = ...  # required: {doc}"),
                (None, _) => match defaults
                    .and_then(|t| t.get(key))
                    .map(Value::to_string)
                    .or(skipped_value(attrs).map(str::to_string))
                {
                    Some(v) => format!("# {key} = {v}  # {doc}"),
                    None => format!("# {key} = ...  # unset: {doc}"),
                },
            });
        }
        for (field, ty, doc, attrs) in tables {
            let key = attr(attrs, "rename").unwrap_or(field);
            let path = format!("{prefix}{key}");
            let inner = ty.strip_prefix("Option<").and_then(|t| t.strip_suffix('>')).unwrap_or(ty);
            fn at<'t>(t: Option<&'t Table>, key: &str) -> Option<&'t Value> {
                t.and_then(|t| t.get(key))
            }
            if let Some(element) = inner.strip_prefix("Vec<").and_then(|t| t.strip_suffix('>')) {
                let entries: Vec<&Table> =
                    at(here, key).and_then(Value::as_array).into_iter().flatten().filter_map(Value::as_table).collect();
                let first_default = at(defaults, key).and_then(|a| a.get(0)).and_then(Value::as_table);
                for entry in &entries {
                    out.extend([String::new(), format!("[[{path}]]")]);
                    self.keys(element, &format!("{path}."), Some(entry), first_default, out);
                }
                if entries.is_empty() {
                    let doc = meaning(if doc.is_empty() { self.item_doc(element) } else { doc });
                    out.extend([String::new(), format!("# [[{path}]]  # none: {doc}")]);
                    self.keys(element, &format!("{path}."), None, first_default, out);
                }
                continue;
            }
            let table = at(here, key).and_then(Value::as_table);
            out.push(String::new());
            match table {
                Some(_) => out.push(format!("[{path}]")),
                None => {
                    let doc = meaning(if doc.is_empty() { self.item_doc(inner) } else { doc });
                    out.push(format!("# [{path}]  # unset: {doc}"));
                }
            }
            self.keys(inner, &format!("{path}."), table, at(defaults, key).and_then(Value::as_table), out);
        }
    }

    /// The `///` comment of struct `name`.
    fn item_doc(&self, name: &str) -> &str {
        find_item(self.items, name).map_or("", |i| i.doc.as_str())
    }
}
