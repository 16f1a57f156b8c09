//! The engine's module graph has no cycle: every `crate::X` path in a src/ module (comments
//! aside) is an edge to module X, and following the edges never comes back. `lib.rs` is the
//! root that declares the modules, not one of them; `src/bin/` uses the crate from outside.

use std::collections::BTreeMap;

type Graph = BTreeMap<String, Vec<String>>;

/// The modules `crate::` paths in `code` name, among `modules`.
fn crate_paths(code: &str, modules: &[String]) -> Vec<String> {
    let mut found = Vec::new();
    for line in code.lines() {
        let line = line.split("//").next().unwrap_or("");
        let mut rest = line;
        while let Some(k) = rest.find("crate::") {
            rest = &rest[k + "crate::".len()..];
            let heads: Vec<&str> = if let Some(group) = rest.strip_prefix('{') {
                // `crate::{a::X, b}`: the first name of each top-level item.
                let (mut depth, mut end) = (0usize, group.len());
                for (n, ch) in group.char_indices() {
                    match ch {
                        '{' => depth += 1,
                        '}' if depth == 0 => {
                            end = n;
                            break;
                        }
                        '}' => depth -= 1,
                        _ => {}
                    }
                }
                let mut items = Vec::new();
                let (mut depth, mut start) = (0usize, 0);
                let inner = &group[..end];
                for (n, ch) in inner.char_indices() {
                    match ch {
                        '{' => depth += 1,
                        '}' => depth -= 1,
                        ',' if depth == 0 => {
                            items.push(&inner[start..n]);
                            start = n + 1;
                        }
                        _ => {}
                    }
                }
                items.push(&inner[start..]);
                items
            } else {
                vec![rest]
            };
            for h in heads {
                let name: String = h.trim().chars().take_while(|c| c.is_alphanumeric() || *c == '_').collect();
                if modules.contains(&name) && !found.contains(&name) {
                    found.push(name);
                }
            }
        }
    }
    found
}

fn src_graph() -> Graph {
    let src = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files: Vec<(String, String)> = std::fs::read_dir(&src)
        .expect("read src/")
        .filter_map(|e| {
            let path = e.ok()?.path();
            let name = path.file_stem()?.to_str()?.to_string();
            (path.extension()? == "rs" && name != "lib")
                .then(|| (name, std::fs::read_to_string(&path).expect("read a module")))
        })
        .collect();
    files.sort();
    let modules: Vec<String> = files.iter().map(|(n, _)| n.clone()).collect();
    files
        .iter()
        .map(|(name, code)| (name.clone(), crate_paths(code, &modules).into_iter().filter(|m| m != name).collect()))
        .collect()
}

/// A cycle of `g` as a path `a → b → … → a`, if there is one.
fn find_cycle(g: &Graph) -> Option<Vec<String>> {
    fn visit(g: &Graph, m: &str, state: &mut BTreeMap<String, u8>, path: &mut Vec<String>) -> Option<Vec<String>> {
        match state.get(m) {
            Some(2) => return None,
            Some(1) => {
                let at = path.iter().position(|p| p == m).unwrap_or(0);
                let mut cycle = path[at..].to_vec();
                cycle.push(m.to_string());
                return Some(cycle);
            }
            _ => {}
        }
        state.insert(m.to_string(), 1);
        path.push(m.to_string());
        for next in g.get(m).into_iter().flatten() {
            if let Some(c) = visit(g, next, state, path) {
                return Some(c);
            }
        }
        path.pop();
        state.insert(m.to_string(), 2);
        None
    }
    let mut state = BTreeMap::new();
    g.keys().find_map(|m| visit(g, m, &mut state, &mut Vec::new()))
}

#[test]
fn src_modules_import_each_other_without_a_cycle() {
    let g = src_graph();
    // The parser sees the edges it must see (a test that found no edges would pass vacuously).
    for (from, to) in
        [("sim", "pairs"), ("sim", "terms"), ("pairs", "terms"), ("physics", "terms"), ("pairs", "shared")]
    {
        assert!(g[from].iter().any(|m| m == to), "{from} → {to} not found; edges of {from}: {:?}", g[from]);
    }
    assert!(!g["physics"].iter().any(|m| m == "pairs"), "physics imports pairs: {:?}", g["physics"]);
    if let Some(cycle) = find_cycle(&g) {
        panic!("import cycle among src/ modules: {}", cycle.join(" → "));
    }
}

#[test]
fn the_cycle_check_finds_a_cycle_through_grouped_imports() {
    let modules: Vec<String> = ["a", "b", "c"].iter().map(|s| s.to_string()).collect();
    let a = crate_paths("use crate::{b::X, math};\n// crate::c in a comment\n", &modules);
    assert_eq!(a, ["b"]);
    let mut g = Graph::new();
    g.insert("a".into(), a);
    g.insert("b".into(), crate_paths("fn f() { $crate::c::g() }", &modules));
    g.insert("c".into(), crate_paths("use crate::{x, a::{Y, Z}};", &modules));
    assert_eq!(find_cycle(&g), Some(["a", "b", "c", "a"].map(String::from).to_vec()));
    g.insert("c".into(), Vec::new());
    assert_eq!(find_cycle(&g), None);
}
