//! Fuzzing of the scene parser, validator and builder: tens of thousands of scene files made
//! by mutating the built-in scenes (their text, their parsed TOML tree, and `--set` overrides)
//! must each give a valid scene or one clear error, never a panic or a hang.
//!
//! Each input goes through `Scene::parse`; a valid scene must survive `to_toml` and parse back
//! equal; when its estimated particle count is small it is built (`AnySimulation::new`) and
//! stepped twice, and when the estimate exceeds the machine's memory it must be refused at
//! once. Every call runs under `catch_unwind`; an input over `SLOW` counts as a hang and a
//! watchdog ends the process on one that never returns. The mutations come from a fixed-seed
//! generator, so a run is reproducible: `SPHJET_FUZZ_CASES` sets the number of inputs
//! (default 30 000), `SPHJET_FUZZ_SEED` the seed.
//!
//! ```sh
//! cargo test --test engine fuzz_scenes:: -- --include-ignored --nocapture
//! SPHJET_FUZZ_CASES=300000 SPHJET_FUZZ_SEED=7 cargo test --test engine fuzz_scenes:: -- --include-ignored --nocapture
//! ```

use sphjet::scene::{Scene, ALIASES, BUILTIN};
use sphjet::{builder, with_sim, AnySimulation, Error};
use std::collections::BTreeMap;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// Scenes estimated below this many particles are built and stepped.
const BUILD_LIMIT: f64 = 30_000.0;
/// An input that takes longer than this is counted as a hang.
const SLOW: Duration = Duration::from_secs(2);
/// The watchdog ends the process when one input runs this long.
const STUCK: Duration = Duration::from_secs(30);

/// SplitMix64: small, fast, and the same on every platform.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
    fn chance(&mut self, p: f64) -> bool {
        ((self.next() >> 11) as f64 / (1u64 << 53) as f64) < p
    }
    fn pick<'a, T>(&mut self, xs: &'a [T]) -> &'a T {
        &xs[self.below(xs.len())]
    }
}

/// Values that break things: extremes, non-finite, wrong types, wrong lengths, enum names.
const SPECIAL: &[&str] = &[
    "0",
    "-0.0",
    "-1",
    "1",
    "2",
    "3",
    "4",
    "0.5",
    "1e308",
    "-1e308",
    "1.7976931348623157e308",
    "1e-308",
    "5e-324",
    "nan",
    "-nan",
    "inf",
    "-inf",
    "9223372036854775807",
    "-9223372036854775808",
    "4294967296",
    "1e30",
    "1e-30",
    "1e9",
    "1e-9",
    "\"\"",
    "\"abc\"",
    "\"\\n\"",
    "true",
    "false",
    "[]",
    "[0.0]",
    "[1.0, 2.0]",
    "[0.0, 0.0, 0.0]",
    "[1e308, -1e308, 1e308]",
    "[-1e308, -1e308, -1e308]",
    "[nan, nan]",
    "[inf, 0.0, 0.0]",
    "[true, 1]",
    "[[1.0]]",
    "[1, 2]",
    "{}",
    "{ a = 1 }",
    "{ enabled = true }",
    "1979-05-27T07:32:00Z",
    "\"plug\"",
    "\"parabolic\"",
    "\"sphere\"",
    "\"box\"",
    "\"newtonian\"",
    "\"power-law\"",
    "\"limiting\"",
    "\"shear-dependent\"",
    "\"uniform\"",
    "\"hydrostatic\"",
    "\"taylor-green\"",
    "\"off\"",
    "\"paper\"",
    "\"monaghan\"",
    "\"no-slip\"",
    "\"free-slip\"",
    "\"cubic\"",
    "\"wendland2\"",
    "[\"-x\", \"+y\"]",
    "[\"-z\", \"+z\"]",
    "[\"\"]",
    "[\"-\"]",
    "[true, false]",
    "[true, true, true]",
];

/// Every key of the schema, some near misses, and keys TOML must quote.
const KEYS: &[&str] = &[
    "name",
    "description",
    "dim",
    "dx",
    "h_over_dx",
    "kernel",
    "gravity",
    "domain",
    "fluid",
    "eos",
    "terms",
    "time",
    "walls",
    "guards",
    "block",
    "wall",
    "jet_speed",
    "nozzle",
    "outflow",
    "probes",
    "min",
    "max",
    "periodic",
    "rho0",
    "viscosity",
    "rheology",
    "power_law",
    "consistency",
    "flow_index",
    "viscosity_min",
    "viscosity_max",
    "mode",
    "limiting_viscosity",
    "p0_factor",
    "v_ref",
    "c0",
    "gamma",
    "laminar_viscosity",
    "artificial_viscosity",
    "enabled",
    "alpha",
    "beta",
    "artificial_stress",
    "preset",
    "lambda1",
    "lambda2",
    "exponent",
    "xsph",
    "epsilon",
    "t_end",
    "cfl",
    "force_factor",
    "viscous_factor",
    "output_interval",
    "slip",
    "layers",
    "clamp_negative_pressure",
    "velocity",
    "initial",
    "speed",
    "sides",
    "inverted",
    "centre",
    "direction",
    "diameter",
    "profile",
    "buffer_layers",
    "shape",
    "radius",
    "impingement_radius",
    "radii",
    "density_band",
    "min_dt_fraction",
    "density_diffusion",
    "delta",
    "dxx",
    "colour",
    "\"a\\nb\"",
    "\"\\r\"",
    "\"é∞\"",
    "\"\"",
    "a.b",
    "block.min",
];

/// Table headers, including ones that clash with the schema or with TOML.
const HEADERS: &[&str] = &[
    "[domain]",
    "[fluid]",
    "[fluid.power_law]",
    "[eos]",
    "[terms]",
    "[terms.xsph]",
    "[terms.artificial_stress]",
    "[terms.artificial_viscosity]",
    "[terms.density_diffusion]",
    "[time]",
    "[walls]",
    "[guards]",
    "[[block]]",
    "[[wall]]",
    "[[nozzle]]",
    "[outflow]",
    "[probes]",
    "[block]",
    "[[domain]]",
    "[[fluid.power_law]]",
    "[a.b.c]",
    "[\"\\n\"]",
    "[]",
    "[[",
];

/// Bytes and characters dropped into the text.
const CHARS: &[&str] = &[
    "=",
    "[",
    "]",
    "[[",
    "]]",
    "\"",
    "'",
    "#",
    ".",
    ",",
    "\\",
    "\n",
    "\r\n",
    "\t",
    " ",
    "{",
    "}",
    "-",
    "+",
    "e",
    "0",
    "9",
    "_",
    "\u{0}",
    "é",
    "∞",
    "\u{feff}",
    "\u{10ffff}",
    "\"\"\"",
    "'''",
];

/// Scene fragments added whole to a parsed tree (nozzles in 2-D scenes, outflow in tanks ...).
const FRAGMENTS: &[&str] = &[
    "[[nozzle]]\ncentre = [0.0, 0.0]\ndirection = [1.0, 0.0]\ndiameter = 0.05\nspeed = 1.0",
    "[[nozzle]]\ncentre = [0.0, 0.0, 0.0]\ndirection = [0.0, 0.0, 1.0]\ndiameter = 0.05\nprofile = \"parabolic\"",
    "[[nozzle]]\ncentre = [0.0, 0.0]\ndirection = [0.0, 0.0]\ndiameter = 1e300\nspeed = 1e300",
    "[[nozzle]]\ncentre = [0.0, 0.0]\ndirection = [1e300, 1e300]\ndiameter = 0.01\nbuffer_layers = 20",
    "[outflow]\nshape = \"sphere\"\ncentre = [0.0, 0.0]\nradius = 0.5",
    "[outflow]\nshape = \"box\"\nmin = [-1.0, -1.0, -1.0]\nmax = [1.0, 1.0, 1.0]",
    "[probes]\ncentre = [0.0, 0.0]\nimpingement_radius = 0.01\nradii = [0.02, 0.03]",
    "[fluid.power_law]\nconsistency = 1.0\nflow_index = 0.5\nviscosity_min = 1e-3\nviscosity_max = 1.0",
    "[fluid.power_law]\nconsistency = 1.0\nflow_index = 0.5\nviscosity_min = 1e-3\nviscosity_max = 1.0\nmode = \"limiting\"\nlimiting_viscosity = 0.1",
    "[[block]]\nmin = [0.0, 0.0]\nmax = [0.1, 0.1]\ninitial = \"taylor-green\"\nspeed = 1.0",
    "[[block]]\nmin = [-1e300, -1e300]\nmax = [1e300, 1e300]",
    "[[block]]\nmin = [0.0, 0.0, 0.0]\nmax = [0.05, 0.05, 0.05]\ninitial = \"hydrostatic\"",
    "[[wall]]\nmin = [-1e6, -1e6]\nmax = [1e6, 1e6]",
    "[[wall]]\nmin = [0.0, 0.0, 0.0]\nmax = [0.1, 0.1, 0.1]\nsides = [\"-z\"]\nvelocity = [1.0, 0.0, 0.0]",
    "[walls]\nslip = \"free-slip\"\nlayers = 10\nclamp_negative_pressure = false",
    "[terms]\nartificial_viscosity = { enabled = true, alpha = 1.0, beta = 2.0 }\nartificial_stress = { preset = \"monaghan\", lambda1 = 0.0 }\nxsph = { enabled = true, epsilon = 1.0 }\ndensity_diffusion = { enabled = true, delta = 1.0 }",
    "[domain]\nmin = [-1e308, -1e308]\nmax = [1e308, 1e308]\nperiodic = [true, true]",
    "[domain]\nmin = [0.0, 0.0, 0.0]\nmax = [1e5, 1e5, 1e5]\nperiodic = [true, true, true]",
    "[eos]\nc0 = 1e300",
    "[eos]\nv_ref = 1e-300\np0_factor = 1e-300\ngamma = 1.0000001",
];

/// The built-in scenes' texts, and each one's full TOML (defaults written out) at a coarse dx.
fn seeds() -> Vec<String> {
    let mut out: Vec<String> = BUILTIN.iter().map(|(_, t)| t.to_string()).collect();
    for (name, _) in BUILTIN {
        for dx in ["0.02", "0.01", "0.001", "1e-4"] {
            if let Ok(s) = Scene::load(name, &[("dx".into(), dx.into())]) {
                if builder::estimate_particles(&s) < 5000.0 {
                    out.push(s.to_toml());
                    break;
                }
            }
        }
    }
    out
}

/// A number near `x`: scaled, negated, nudged.
fn scaled(rng: &mut Rng, x: f64) -> String {
    let f = if rng.chance(0.6) {
        *rng.pick(&[0.5, 0.9, 1.1, 1.5, 2.0, 3.0])
    } else {
        *rng.pick(&[0.0, -1.0, 10.0, 0.1, 1e3, 1e-3, 1e300, 1e-300, 1.0000001])
    };
    format!("{:?}", x * f)
}

fn special_or_scaled(rng: &mut Rng, old: &str) -> String {
    match old.trim().parse::<f64>() {
        Ok(x) if rng.chance(0.6) => scaled(rng, x),
        _ => rng.pick(SPECIAL).to_string(),
    }
}

/// Byte ranges of the numbers in `s` (a rough scan; anything that starts like a number).
fn number_spans(s: &str) -> Vec<(usize, usize)> {
    let b = s.as_bytes();
    let mut spans = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let starts = b[i].is_ascii_digit() || (b[i] == b'-' && i + 1 < b.len() && b[i + 1].is_ascii_digit());
        if starts && (i == 0 || !(b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_')) {
            let j0 = i;
            i += 1;
            while i < b.len() && (b[i].is_ascii_digit() || b"eE.+-_".contains(&b[i])) {
                i += 1;
            }
            spans.push((j0, i));
        } else {
            i += 1;
        }
    }
    spans
}

/// Largest char boundary <= i.
fn floor_boundary(s: &str, mut i: usize) -> usize {
    i = i.min(s.len());
    while !s.is_char_boundary(i) {
        i -= 1;
    }
    i
}

/// One random edit of the text.
fn mutate_text(rng: &mut Rng, text: &str, seeds: &[String]) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_owned).collect();
    if lines.is_empty() {
        lines.push(String::new());
    }
    let n = lines.len();
    match rng.below(13) {
        0 => {
            lines.remove(rng.below(n));
        }
        1 => {
            let i = rng.below(n);
            let l = lines[i].clone();
            lines.insert(rng.below(n + 1), l);
        }
        2 => {
            let (i, j) = (rng.below(n), rng.below(n));
            lines.swap(i, j);
        }
        3 => {
            // Replace the value of a `key = value` line.
            let cands: Vec<usize> = (0..n).filter(|&i| lines[i].contains('=')).collect();
            if !cands.is_empty() {
                let i = *rng.pick(&cands);
                let (k, v) = lines[i].split_once('=').unwrap();
                let v = special_or_scaled(rng, v);
                lines[i] = format!("{k}= {v}");
            }
        }
        4 => {
            // Replace one number anywhere (also inside arrays).
            let spans = number_spans(text);
            if !spans.is_empty() {
                let (a, b) = *rng.pick(&spans);
                let v = special_or_scaled(rng, &text[a..b]);
                return format!("{}{}{}", &text[..a], v, &text[b..]);
            }
        }
        5 => {
            let line = format!("{} = {}", rng.pick(KEYS), rng.pick(SPECIAL));
            lines.insert(rng.below(n + 1), line);
        }
        6 => {
            let mut block = vec![rng.pick(HEADERS).to_string()];
            for _ in 0..rng.below(4) {
                block.push(format!("{} = {}", rng.pick(KEYS), rng.pick(SPECIAL)));
            }
            let at = rng.below(n + 1);
            lines.splice(at..at, block);
        }
        7 => {
            // Overwrite or insert characters at a random byte.
            let i = floor_boundary(text, rng.below(text.len() + 1));
            let c = rng.pick(CHARS);
            let next = text[i..].chars().next().map_or(0, char::len_utf8);
            let j = if rng.chance(0.5) { i + next } else { i };
            return format!("{}{}{}", &text[..i], c, &text[j..]);
        }
        8 => {
            return text[..floor_boundary(text, rng.below(text.len() + 1))].to_string();
        }
        9 => {
            let i = floor_boundary(text, rng.below(text.len() + 1));
            let j = floor_boundary(text, i + rng.below(64)).max(i);
            return format!("{}{}", &text[..i], &text[j..]);
        }
        10 => {
            // A random byte, lossily decoded (invalid UTF-8 becomes U+FFFD).
            let mut bytes = text.as_bytes().to_vec();
            if !bytes.is_empty() {
                let i = rng.below(bytes.len());
                bytes[i] = rng.next() as u8;
            }
            return String::from_utf8_lossy(&bytes).into_owned();
        }
        11 => {
            // A few lines from another seed.
            let other: Vec<&str> = rng.pick(seeds).lines().collect();
            if !other.is_empty() {
                let a = rng.below(other.len());
                let b = (a + 1 + rng.below(6)).min(other.len());
                let at = rng.below(n + 1);
                lines.splice(at..at, other[a..b].iter().map(|s| s.to_string()));
            }
        }
        _ => {
            // Add or drop an element of an inline array.
            let cands: Vec<usize> = (0..n).filter(|&i| lines[i].contains('[') && lines[i].contains('=')).collect();
            if !cands.is_empty() {
                let i = *rng.pick(&cands);
                let l = &lines[i];
                if let (Some(a), Some(b)) = (l.find('['), l.rfind(']')) {
                    if a < b {
                        let inner = &l[a + 1..b];
                        let mut items: Vec<String> = inner.split(',').map(|s| s.trim().to_string()).collect();
                        if rng.chance(0.5) && !items.is_empty() {
                            items.remove(rng.below(items.len()));
                        } else {
                            let v = items.first().cloned().unwrap_or_else(|| "0.0".into());
                            items.push(v);
                        }
                        lines[i] = format!("{}[{}]{}", &l[..a], items.join(", "), &l[b + 1..]);
                    }
                }
            }
        }
    }
    let mut out = lines.join("\n");
    out.push('\n');
    out
}

/// Dotted paths of every value in the tree (array elements by index).
fn paths(v: &toml::Value, prefix: &str, out: &mut Vec<String>) {
    match v {
        toml::Value::Table(t) => {
            for (k, x) in t {
                let p = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
                out.push(p.clone());
                paths(x, &p, out);
            }
        }
        toml::Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                let p = format!("{prefix}.{i}");
                out.push(p.clone());
                paths(x, &p, out);
            }
        }
        _ => {}
    }
}

/// The value at a dotted path, for editing.
fn at_path<'a>(v: &'a mut toml::Value, path: &str) -> Option<&'a mut toml::Value> {
    let mut cur = v;
    for part in path.split('.') {
        cur = match cur {
            toml::Value::Table(t) => t.get_mut(part)?,
            toml::Value::Array(a) => a.get_mut(part.parse::<usize>().ok()?)?,
            _ => return None,
        };
    }
    Some(cur)
}

fn literal(raw: &str) -> toml::Value {
    toml::from_str::<toml::Table>(&format!("v = {raw}"))
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or(toml::Value::String(raw.to_string()))
}

/// One random edit of the parsed tree.
fn mutate_tree(rng: &mut Rng, tree: &mut toml::Value) {
    let mut ps = Vec::new();
    paths(tree, "", &mut ps);
    if ps.is_empty() || rng.chance(0.12) {
        // Merge a fragment: tables replace, arrays of tables grow.
        let frag: toml::Table = toml::from_str(*rng.pick(FRAGMENTS)).expect("fragments are valid TOML");
        if let toml::Value::Table(t) = tree {
            for (k, v) in frag {
                match (t.get_mut(&k), v) {
                    (Some(toml::Value::Array(a)), toml::Value::Array(b)) => a.extend(b),
                    (_, v) => {
                        t.insert(k, v);
                    }
                }
            }
        }
        return;
    }
    let path = rng.pick(&ps).clone();
    let (parent, last) = match path.rsplit_once('.') {
        Some((p, l)) => (Some(p.to_string()), l.to_string()),
        None => (None, path.clone()),
    };
    let op = rng.below(6);
    if op == 0 {
        // Remove the key (or array element).
        let holder = match &parent {
            Some(p) => at_path(tree, p),
            None => Some(&mut *tree),
        };
        match holder {
            Some(toml::Value::Table(t)) => {
                t.remove(&last);
            }
            Some(toml::Value::Array(a)) => {
                if let Ok(i) = last.parse::<usize>() {
                    if i < a.len() {
                        a.remove(i);
                    }
                }
            }
            _ => {}
        }
        return;
    }
    let Some(slot) = at_path(tree, &path) else { return };
    match (op, &mut *slot) {
        (1, toml::Value::Float(x)) => *slot = literal(&scaled(rng, *x)),
        (1, toml::Value::Integer(i)) => {
            *slot = toml::Value::Integer(*rng.pick(&[
                0,
                -1,
                1,
                2,
                3,
                4,
                11,
                21,
                i64::MAX,
                i64::MIN,
                i.wrapping_add(1),
                i.wrapping_sub(1),
            ]))
        }
        (2, toml::Value::Array(a)) => {
            if rng.chance(0.5) && !a.is_empty() {
                a.pop();
            } else if let Some(x) = a.first().cloned() {
                a.push(x);
            } else {
                a.push(toml::Value::Float(0.0));
            }
        }
        (3, toml::Value::Table(t)) => {
            t.insert(rng.pick(KEYS).trim_matches('"').to_string(), literal(*rng.pick(SPECIAL)));
        }
        (4, toml::Value::Float(x)) => *slot = toml::Value::Integer(*x as i64),
        (4, toml::Value::Integer(i)) => *slot = toml::Value::Float(*i as f64),
        _ => *slot = literal(*rng.pick(SPECIAL)),
    }
}

/// A random `--set` override: an alias, a path of the scene, or a bad path; a literal or junk.
fn random_override(rng: &mut Rng, tree: &toml::Value) -> (String, String) {
    let mut ps = Vec::new();
    paths(tree, "", &mut ps);
    let key = match rng.below(4) {
        0 => ALIASES[rng.below(ALIASES.len())].0.to_string(),
        1 => rng
            .pick(&[
                "",
                ".",
                "..",
                "block.",
                ".dx",
                "block.-1.min",
                "block.99.min",
                "block.0.min.0",
                "block.0.min.7",
                "dx.x",
                "a.b.c.d",
                "wall.0.sides.0",
                "nozzle.0.centre",
                "time..cfl",
                "domain.min.0.x",
                "terms.xsph.enabled.x",
                "block.18446744073709551616",
                "guards.density_band",
            ])
            .to_string(),
        _ if !ps.is_empty() => rng.pick(&ps).clone(),
        _ => "dx".to_string(),
    };
    let raw = match rng.below(3) {
        0 => rng.pick(SPECIAL).to_string(),
        1 => {
            rng.pick(&["", "[", "]]", "\"", "1e", "--", "=", "a = 1", "[1,", "{", "x\ny", "0x10", "1_000"]).to_string()
        }
        _ => match at_path(&mut tree.clone(), &key).and_then(|v| v.as_float()) {
            Some(x) => scaled(rng, x),
            None => rng.pick(SPECIAL).to_string(),
        },
    };
    (key, raw)
}

/// What happened to one input.
#[derive(Default)]
struct Tally {
    inputs: u64,
    by_kind: [u64; 3],
    valid_by_kind: [u64; 3],
    rejected: u64,
    valid: u64,
    built: u64,
    build_errors: u64,
    refused_memory: u64,
    skipped_large: u64,
    stepped: u64,
    step_errors: u64,
    panics: Vec<String>,
    hangs: Vec<String>,
    bad_messages: Vec<String>,
    roundtrip_failures: Vec<String>,
    slowest: Duration,
    fields: BTreeMap<String, u64>,
}

/// An error must be one non-empty line; an input error must name its field.
fn check_error(e: &Error, tally: &mut Tally, what: &str) {
    let shown = e.to_string();
    let ok = match e {
        Error::Input { field, message } => !field.trim().is_empty() && !message.trim().is_empty(),
        _ => !shown.trim().is_empty(),
    };
    if !ok || shown.contains('\n') || shown.contains('\r') {
        tally.bad_messages.push(format!("{what}: {shown:?}"));
    }
    if let Error::Input { field, .. } = e {
        let head = field.split(" line ").next().unwrap_or(field);
        let head: String = head.split('.').filter(|p| p.parse::<usize>().is_err()).collect::<Vec<_>>().join(".");
        *tally.fields.entry(head).or_default() += 1;
    }
}

fn run_one(text: &str, overrides: &[(String, String)], tally: &mut Tally) {
    let scene = match Scene::parse("fuzz", text, overrides) {
        Err(e) => {
            tally.rejected += 1;
            check_error(&e, tally, "parse");
            return;
        }
        Ok(s) => s,
    };
    tally.valid += 1;
    // What `sphjet show` prints must load back as the same scene.
    match Scene::parse("shown", &scene.to_toml(), &[]) {
        Ok(back) if back == scene => {}
        Ok(_) => tally.roundtrip_failures.push(format!("differs after to_toml: {}", scene.to_toml())),
        Err(e) => tally.roundtrip_failures.push(format!("{e}: {}", scene.to_toml())),
    }
    let est = builder::estimate_particles(&scene);
    let huge = est > sphjet::memory_limit_particles(scene.dim);
    if !huge && est > BUILD_LIMIT {
        tally.skipped_large += 1;
        return;
    }
    let t0 = Instant::now();
    match AnySimulation::new(scene) {
        Err(e) => {
            check_error(&e, tally, "build");
            if huge {
                tally.refused_memory += 1;
                let msg = e.to_string();
                if !msg.contains("particles") || t0.elapsed() > Duration::from_millis(500) {
                    tally.bad_messages.push(format!("memory refusal without the estimate or slow: {msg}"));
                }
            } else {
                tally.build_errors += 1;
            }
        }
        Ok(_) if huge => tally.bad_messages.push(format!("a scene needing {est:.3e} particles was built")),
        Ok(mut sim) => {
            tally.built += 1;
            let r = with_sim!(&mut sim, s => (0..2).try_for_each(|_| s.step()));
            match r {
                Ok(()) => tally.stepped += 1,
                Err(e) => {
                    tally.step_errors += 1;
                    check_error(&e, tally, "step");
                }
            }
        }
    }
}

/// The last panic's message and location (the default hook would print every one).
static LAST_PANIC: Mutex<String> = Mutex::new(String::new());

fn fuzz(cases: u64, seed: u64) -> Tally {
    // The tests share one process: only this thread's panics are recorded here, the other
    // tests' go to the default hook and keep their messages.
    let fuzz_thread = std::thread::current().id();
    let default_hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        if std::thread::current().id() == fuzz_thread {
            *LAST_PANIC.lock().unwrap_or_else(|e| e.into_inner()) = info.to_string();
        } else {
            default_hook(info);
        }
    }));
    // The input in progress and when it started, for the watchdog.
    let current: Arc<Mutex<(Instant, String, bool)>> = Arc::new(Mutex::new((Instant::now(), String::new(), false)));
    {
        let current = Arc::clone(&current);
        std::thread::spawn(move || loop {
            std::thread::sleep(Duration::from_millis(200));
            let g = current.lock().unwrap_or_else(|e| e.into_inner());
            if g.2 && g.0.elapsed() > STUCK {
                eprintln!("fuzz: input stuck for {STUCK:?} (a hang):\n{}", g.1);
                std::process::exit(101);
            }
        });
    }
    let seeds = seeds();
    let trees: Vec<toml::Value> = seeds.iter().map(|s| toml::from_str(s).expect("seeds parse")).collect();
    let mut rng = Rng(seed);
    let mut tally = Tally::default();
    for case in 0..cases {
        let k = rng.below(seeds.len());
        // Mostly one edit, so that many inputs stay valid and reach the builder.
        let edits = *rng.pick(&[1, 1, 1, 1, 1, 2, 2, 3, 4]);
        let kind = (case % 3) as usize;
        let (text, overrides) = match kind {
            0 => {
                let mut t = seeds[k].clone();
                for _ in 0..edits {
                    t = mutate_text(&mut rng, &t, &seeds);
                }
                (t, Vec::new())
            }
            1 => {
                let mut tree = trees[k].clone();
                for _ in 0..edits {
                    mutate_tree(&mut rng, &mut tree);
                }
                match toml::to_string(&tree) {
                    Ok(t) => (t, Vec::new()),
                    Err(_) => (seeds[k].clone(), vec![random_override(&mut rng, &trees[k])]),
                }
            }
            _ => {
                let ov: Vec<(String, String)> = (0..edits).map(|_| random_override(&mut rng, &trees[k])).collect();
                (seeds[k].clone(), ov)
            }
        };
        let describe = || format!("case {case}, overrides {overrides:?}, text:\n{text}");
        {
            let mut g = current.lock().unwrap();
            *g = (Instant::now(), describe(), true);
        }
        tally.inputs += 1;
        tally.by_kind[kind] += 1;
        let t0 = Instant::now();
        let valid_before = tally.valid;
        let r = catch_unwind(AssertUnwindSafe(|| run_one(&text, &overrides, &mut tally)));
        tally.valid_by_kind[kind] += tally.valid - valid_before;
        let dt = t0.elapsed();
        current.lock().unwrap().2 = false;
        if r.is_err() {
            let msg = LAST_PANIC.lock().unwrap_or_else(|e| e.into_inner()).clone();
            tally.panics.push(format!("{msg}\n{}", describe()));
        }
        if dt > SLOW {
            tally.hangs.push(format!("{dt:?}: {}", describe()));
        }
        tally.slowest = tally.slowest.max(dt);
    }
    let _ = std::panic::take_hook();
    tally
}

fn env_u64(name: &str, default: u64) -> u64 {
    std::env::var(name).ok().and_then(|v| v.parse().ok()).unwrap_or(default)
}

#[test]
#[ignore = "slow tier (100 s on 2 cores): cargo test -- --ignored"]
fn mutated_scenes_give_a_scene_or_a_clear_error() {
    let cases = env_u64("SPHJET_FUZZ_CASES", 30_000);
    let seed = env_u64("SPHJET_FUZZ_SEED", 2024);
    let t0 = Instant::now();
    let t = fuzz(cases, seed);
    let wall = t0.elapsed();
    println!(
        "fuzz_scenes: {} inputs (seed {seed}; {} text, {} tree, {} override mutations) in {:.1} s: \
         {} rejected with an error, {} valid ({:?} by kind; {} built and stepped twice: {} ok, {} stopped by a numerical error; \
         {} refused at build; {} refused as needing more memory than the machine has; {} valid but not built, \
         estimate > {BUILD_LIMIT}); panics {}, hangs {} (slowest input {:.3} s), bad messages {}, round-trip failures {}",
        t.inputs,
        t.by_kind[0],
        t.by_kind[1],
        t.by_kind[2],
        wall.as_secs_f64(),
        t.rejected,
        t.valid,
        t.valid_by_kind,
        t.built,
        t.stepped,
        t.step_errors,
        t.build_errors,
        t.refused_memory,
        t.skipped_large,
        t.panics.len(),
        t.hangs.len(),
        t.slowest.as_secs_f64(),
        t.bad_messages.len(),
        t.roundtrip_failures.len(),
    );
    let mut fields: Vec<_> = t.fields.iter().collect();
    fields.sort_by(|a, b| b.1.cmp(a.1));
    println!(
        "fuzz_scenes: {} distinct fields named in errors; most often: {}",
        fields.len(),
        fields.iter().take(12).map(|(f, n)| format!("{f} ({n})")).collect::<Vec<_>>().join(", ")
    );
    for (what, list) in [
        ("panic", &t.panics),
        ("hang", &t.hangs),
        ("bad message", &t.bad_messages),
        ("round trip", &t.roundtrip_failures),
    ] {
        for item in list.iter().take(env_u64("SPHJET_FUZZ_SHOW", 3) as usize) {
            println!("--- {what}: {item}");
        }
    }
    assert!(t.panics.is_empty(), "{} inputs panicked", t.panics.len());
    assert!(t.hangs.is_empty(), "{} inputs took over {SLOW:?}", t.hangs.len());
    assert!(t.bad_messages.is_empty(), "{} errors were not one clear line", t.bad_messages.len());
    assert!(t.roundtrip_failures.is_empty(), "{} valid scenes did not survive to_toml", t.roundtrip_failures.len());
    // The campaign must reach the builder, not only the parser.
    assert!(t.built > cases / 50, "only {} of {cases} inputs were built", t.built);
    assert!(t.rejected > cases / 10 && t.valid > cases / 10, "{} rejected, {} valid", t.rejected, t.valid);
}

/// Wall particles as the builder made them before it learnt to skip a wall box's interior:
/// every point of the padded lattice, kept when it lies in an enabled side.
fn walls_by_full_scan<const D: usize>(s: &Scene) -> Vec<[f64; D]> {
    let layers = s.wall_layers() as isize;
    let mut out = Vec::new();
    for w in &s.wall_boxes {
        let mut enabled = [[false; 2]; D];
        let all = ["-x", "+x", "-y", "+y", "-z", "+z"].map(String::from);
        for sd in if w.sides.is_empty() { &all[..2 * D] } else { &w.sides[..] } {
            if let Some((a, sign)) = sphjet::scene::side_axis(sd) {
                if a < D && !s.periodic(a) {
                    enabled[a][(sign > 0) as usize] = true;
                }
            }
        }
        let mut inner = [0isize; D];
        let mut lo = [0isize; D];
        let mut hi = [0isize; D];
        for a in 0..D {
            inner[a] = ((w.max[a] - w.min[a]) / s.dx).round().max(1.0) as isize;
            let pad = if s.periodic(a) { 0 } else { layers };
            lo[a] = -pad;
            hi[a] = inner[a] + pad;
        }
        let mut idx = lo;
        'scan: loop {
            if (0..D).any(|a| idx[a] < 0 && enabled[a][0] || idx[a] >= inner[a] && enabled[a][1]) {
                out.push(std::array::from_fn(|a| w.min[a] + (idx[a] as f64 + 0.5) * s.dx));
            }
            let mut a = 0;
            loop {
                idx[a] += 1;
                if idx[a] < hi[a] {
                    break;
                }
                idx[a] = lo[a];
                a += 1;
                if a == D {
                    break 'scan;
                }
            }
        }
    }
    out
}

fn walls_built<const D: usize>(s: &Scene) -> Vec<[f64; D]> {
    let eos = sphjet::model::Model::from_scene(s).eos;
    let p = builder::build::<D>(s, &eos, false).expect("builds");
    (0..p.len())
        .filter(|&i| p.kind[i] == sphjet::particles::Kind::Wall)
        .map(|i| std::array::from_fn(|a| p.x[i][a]))
        .collect()
}

/// The builder's wall lattice, which skips the interior, makes the same particles in the same
/// order as a scan of the whole padded box, for every built-in scene and for mutated sides,
/// layers and periodic axes; the estimate counts them exactly.
#[test]
fn walls_match_a_full_scan_of_the_box() {
    let mut rng = Rng(11);
    let sides = ["-x", "+x", "-y", "+y", "-z", "+z"];
    let mut checked = 0;
    for (name, _) in BUILTIN {
        for trial in 0..40 {
            let Ok(mut s) = Scene::load(name, &[("dx".into(), if s_is_3d(name) { "0.02" } else { "0.01" }.into())])
                .or_else(|_| Scene::load(name, &[]))
            else {
                continue;
            };
            if trial > 0 {
                for w in &mut s.wall_boxes {
                    w.sides = sides[..2 * s.dim].iter().filter(|_| rng.chance(0.5)).map(|x| x.to_string()).collect();
                }
                s.walls.layers = Some(1 + rng.below(4));
                if s.validate().is_err() {
                    continue;
                }
            }
            let n_walls = if s.dim == 2 {
                let (a, b) = (walls_built::<2>(&s), walls_by_full_scan::<2>(&s));
                assert_eq!(a, b, "{name} trial {trial}");
                a.len()
            } else {
                let (a, b) = (walls_built::<3>(&s), walls_by_full_scan::<3>(&s));
                assert_eq!(a, b, "{name} trial {trial}");
                a.len()
            };
            let fluid: f64 = s
                .blocks
                .iter()
                .map(|b| {
                    builder::estimate_particles(&Scene {
                        wall_boxes: vec![],
                        nozzles: vec![],
                        blocks: vec![b.clone()],
                        ..s.clone()
                    })
                })
                .sum();
            let est = builder::estimate_particles(&Scene { nozzles: vec![], ..s.clone() });
            assert_eq!(est, fluid + n_walls as f64, "{name} trial {trial}: estimate");
            checked += 1;
        }
    }
    assert!(checked > 100, "{checked}");
}

fn s_is_3d(name: &str) -> bool {
    name.contains("3d") || name.contains("jets")
}
