//! The scene file format (TOML) and its validation.
//!
//! A scene states everything a run needs: geometry (fluid blocks, walls, domain), fluid
//! properties, the EOS, the enabled terms and time control. Unknown keys are errors; every
//! error names the dotted key and what was expected. `--set KEY=VALUE` overrides edit the
//! parsed TOML tree before it is checked, so they go through exactly the same validation.
//!
//! - `schema`: the tables and keys, with their defaults;
//! - `overrides`: `--set` overrides, the short names ([`ALIASES`]) and the `symmetry`
//!   string shortcut;
//! - `load`: built-in scenes, files, and parsing into a [`Scene`];
//! - `validate`: the checks, table by table;
//! - [`reference`]: docs/scene-file.md, generated from the schema and the checks' bounds;
//! - `template`: the scene as a complete template, every key shown (`Scene::to_toml`).

mod load;
mod overrides;
pub mod reference;
mod schema;
mod template;
mod validate;

pub use load::{builtin_scenes, scene_source, BUILTIN};
pub use overrides::{apply_override, ALIASES};
pub use schema::*;

fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// `s` with control characters escaped (`\n`, `\r`, ...), so a key or value quoted in a
/// message keeps the message on one line and shows what was written.
fn printable(s: &str) -> String {
    s.chars().map(|c| if c.is_control() { c.escape_default().to_string() } else { c.to_string() }).collect()
}
