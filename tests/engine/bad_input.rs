//! Every bad input is refused at the door with `Error::Input` naming the offending key (its
//! dotted path) in one line. Inputs come as scene text (`Scene::parse`), built-in scenes with
//! `--set`-style overrides (`Scene::load`), or a scene that parses but cannot be built
//! (`Simulation::new`).

use sphjet::{Error, Scene, Simulation};

/// A small valid 2-D scene; tests edit one thing at a time.
const BASE: &str = r#"
name = "base"
dim = 2
dx = 0.01
h_over_dx = 1.3
gravity = [0.0, -9.81]

[domain]
min = [-0.1, -0.1]
max = [0.5, 0.5]

[fluid]
rho0 = 1000.0
viscosity = 1e-3

[eos]
v_ref = 1.0

[time]
t_end = 0.1

[[block]]
min = [0.0, 0.0]
max = [0.1, 0.1]

[[wall]]
min = [0.0, 0.0]
max = [0.3, 0.3]
sides = ["-x", "+x", "-y"]
"#;

fn set(k: &str, v: &str) -> Vec<(String, String)> {
    vec![(k.to_string(), v.to_string())]
}

/// Unwraps an `Error::Input`, checks that its Display is one line that starts with the field,
/// and returns (field, message).
fn input_error<T>(r: sphjet::Result<T>, what: &str) -> (String, String) {
    match r {
        Ok(_) => panic!("{what}: accepted, expected an input error"),
        Err(e @ Error::Input { .. }) => {
            let shown = e.to_string();
            assert!(!shown.contains('\n') && !shown.contains('\r'), "{what}: message is not one line: {shown:?}");
            assert!(!shown.trim().is_empty());
            let Error::Input { field, message } = e else { unreachable!() };
            assert!(shown.starts_with(&field), "{what}: Display {shown:?} does not lead with the field {field:?}");
            (field, message)
        }
        Err(e) => panic!("{what}: expected Error::Input, got {e:?}"),
    }
}

fn parse_err(text: &str, what: &str) -> (String, String) {
    input_error(Scene::parse("test scene", text, &[]), what)
}

fn override_err(scene: &str, k: &str, v: &str) -> (String, String) {
    input_error(Scene::load(scene, &set(k, v)), &format!("{scene} --set {k}={v}"))
}

#[test]
fn the_base_scene_is_valid() {
    let s = Scene::parse("test scene", BASE, &[]).expect("BASE must be valid");
    Simulation::<2>::new(s).expect("BASE must build");
    for (name, _) in sphjet::scene::builtin_scenes() {
        Scene::load(&name, &[]).unwrap_or_else(|e| panic!("built-in {name}: {e}"));
    }
}

#[test]
fn unknown_keys_are_named() {
    let (f, m) = parse_err(&format!("colour = \"blue\"\n{BASE}"), "unknown top-level key");
    assert_eq!(f, "colour");
    assert!(m.contains("unknown field"), "{m}");
    let (f, m) = parse_err(&BASE.replace("viscosity = 1e-3", "viscosty = 1e-3"), "misspelt fluid.viscosity");
    assert_eq!(f, "fluid.viscosty");
    assert!(m.contains("viscosity"), "the message lists the valid keys: {m}");
    let (f, _) = parse_err(&BASE.replace("v_ref = 1.0", "v_ref = 1.0\nvref = 2.0"), "unknown eos key");
    assert_eq!(f, "eos.vref");
    let (f, _) =
        parse_err(&BASE.replace("max = [0.1, 0.1]", "max = [0.1, 0.1]\nvelocty = [1.0, 0.0]"), "unknown block key");
    assert_eq!(f, "block.0.velocty");
    let (f, _) = parse_err(&format!("{BASE}\n[terms.xsph]\nenabled = true\neps = 0.3\n"), "unknown nested terms key");
    assert_eq!(f, "terms.xsph.eps");
}

#[test]
fn unknown_override_keys_are_named() {
    assert_eq!(override_err("dam-break-2d", "dxx", "1").0, "dxx");
    assert_eq!(override_err("dam-break-2d", "fluid.viscosty", "1").0, "fluid.viscosty");
    assert_eq!(override_err("dam-break-2d", "terms.xsph.enable", "true").0, "terms.xsph.enable");
    assert_eq!(override_err("dam-break-2d", "block.0.foo", "1").0, "block.0.foo");
    // An index past the end of an array, a path through a number, an empty key.
    assert_eq!(override_err("dam-break-2d", "block.3.min", "[0.0, 0.0]").0, "block.3.min");
    assert_eq!(override_err("dam-break-2d", "dx.value", "1").0, "dx.value");
    override_err("dam-break-2d", "time..cfl", "0.1");
}

#[test]
fn wrong_types_are_named() {
    let (f, m) = parse_err(&BASE.replace("dx = 0.01", "dx = \"abc\""), "dx as a string");
    assert_eq!(f, "dx");
    assert_eq!(m, "expected a number, got the text \"abc\"");
    assert_eq!(override_err("dam-break-2d", "dx", "abc").0, "dx");
    assert_eq!(override_err("dam-break-2d", "dx", "").0, "dx");
    assert_eq!(override_err("dam-break-2d", "dim", "2.5").0, "dim");
    assert_eq!(override_err("dam-break-2d", "gravity", "9.81").0, "gravity");
    assert_eq!(override_err("dam-break-2d", "terms.xsph.enabled", "yes").0, "terms.xsph.enabled");
    assert_eq!(override_err("dam-break-2d", "kernel", "quintic").0, "kernel");
    assert_eq!(override_err("dam-break-2d", "walls.layers", "-2").0, "walls.layers");
    // Aliases report the full dotted path.
    assert_eq!(override_err("dam-break-2d", "t_end", "soon").0, "time.t_end");
    assert_eq!(override_err("dam-break-2d", "rho0", "[1000.0]").0, "fluid.rho0");
}

/// Rust's words for types, which a scene's author never wrote.
const RUST_WORDS: &[&str] = &["f64", "f32", "usize", "u64", "u32", "i64", "struct", "sequence", "enum", "\\n"];

#[test]
fn type_errors_speak_the_scene_language() {
    let cases = [
        ("dx", "abc", "expected a number, got the text \"abc\""),
        ("time.cfl", "[1]", "expected a number, got a list"),
        ("fluid.rho0", "true", "expected a number, got true"),
        ("walls.layers", "2.5", "expected a whole number >= 0, got 2.5"),
        ("walls.layers", "-1", "expected a whole number >= 0, got -1"),
        ("terms", "3", "expected a table, got 3"),
        ("block.0.min", "abc", "expected a list such as [1.0, 2.0], got the text \"abc\""),
        ("terms.xsph.enabled", "yes", "expected true or false, got the text \"yes\""),
    ];
    for (k, v, want) in cases {
        let (f, m) = override_err("dam-break-2d", k, v);
        assert_eq!(f, k, "{k}={v}");
        assert_eq!(m, want, "{k}={v}");
    }
    // Unclosed lists and tables are named as such, not read as text.
    let (f, m) = override_err("dam-break-2d", "gravity", "[0,-9.81");
    assert_eq!(f, "gravity");
    assert!(
        m.starts_with("expected a list such as [0.0, -9.81] (check its brackets and commas), got `[0,-9.81`"),
        "{m}"
    );
    let (f, m) = override_err("dam-break-2d", "terms.xsph", "{ enabled = true");
    assert_eq!(f, "terms.xsph");
    assert!(m.contains("inline table"), "{m}");
    // NaN and Inf as Rust prints them (the CLI's --t-end nan) are numbers, refused as such.
    let (f, m) = override_err("dam-break-2d", "time.t_end", "NaN");
    assert_eq!((f.as_str(), m.as_str()), ("time.t_end", "expected a positive finite number, got NaN"));
    assert_eq!(override_err("dam-break-2d", "dx", "-Inf").1, "expected a positive finite number, got -inf");
    // A huge number is quoted in exponent form, not as 301 digits.
    let (f, m) = override_err("dam-break-2d", "dx", "1e300");
    assert!(m.contains("1e300") && m.len() < 200, "{f}: {m}");
    for (k, v) in [
        ("dx", "abc"),
        ("dim", "2.5"),
        ("gravity", "9.81"),
        ("kernel", "quintic"),
        ("walls.layers", "-2"),
        ("time", "1"),
    ] {
        let (_, m) = override_err("dam-break-2d", k, v);
        for w in RUST_WORDS {
            assert!(!m.contains(w), "{k}={v}: {m:?} contains `{w}`");
        }
    }
}

#[test]
fn non_positive_and_non_finite_numbers_are_named() {
    for v in ["0", "-0.01", "nan", "-nan", "inf", "-inf"] {
        assert_eq!(override_err("dam-break-2d", "dx", v).0, "dx", "dx = {v}");
        assert_eq!(override_err("dam-break-2d", "h_over_dx", v).0, "h_over_dx", "h_over_dx = {v}");
        assert_eq!(override_err("dam-break-2d", "fluid.rho0", v).0, "fluid.rho0", "rho0 = {v}");
        assert_eq!(override_err("dam-break-2d", "time.t_end", v).0, "time.t_end", "t_end = {v}");
        assert_eq!(override_err("dam-break-2d", "eos.v_ref", v).0, "eos.v_ref", "v_ref = {v}");
    }
    // NaN and inf written in the scene text itself (TOML has nan and inf literals).
    assert_eq!(parse_err(&BASE.replace("dx = 0.01", "dx = nan"), "dx = nan").0, "dx");
    assert_eq!(parse_err(&BASE.replace("dx = 0.01", "dx = inf"), "dx = inf").0, "dx");
    assert_eq!(parse_err(&BASE.replace("gravity = [0.0, -9.81]", "gravity = [0.0, nan]"), "gravity nan").0, "gravity");
    assert_eq!(parse_err(&BASE.replace("max = [0.5, 0.5]", "max = [0.5, inf]"), "domain inf").0, "domain.max");
    assert_eq!(parse_err(&BASE.replace("max = [0.1, 0.1]", "max = [0.1, nan]"), "block nan").0, "block.0.max");
    // Negative where zero is allowed.
    assert_eq!(override_err("dam-break-2d", "viscosity", "-1e-3").0, "fluid.viscosity");
    for v in ["-0.07", "nan", "inf", "-inf"] {
        let (field, message) = override_err("laplace-2d", "sigma", v);
        assert_eq!(field, "fluid.surface_tension", "sigma = {v}");
        assert!(message.contains(">= 0"), "sigma = {v}: {message}");
    }
    let (field, _) =
        parse_err(&BASE.replace("viscosity = 1e-3", "viscosity = 1e-3\nsurface_tension = -1.0"), "sigma < 0");
    assert_eq!(field, "fluid.surface_tension");
    assert_eq!(
        override_err("dam-break-2d", "terms.artificial_viscosity.alpha", "-0.1").0,
        "terms.artificial_viscosity.alpha"
    );
    // Out of range.
    assert_eq!(override_err("dam-break-2d", "h_over_dx", "5").0, "h_over_dx");
    assert_eq!(override_err("dam-break-2d", "cfl", "1.5").0, "time.cfl");
    assert_eq!(override_err("dam-break-2d", "terms.xsph.epsilon", "2").0, "terms.xsph.epsilon");
    assert_eq!(override_err("dam-break-2d", "dim", "4").0, "dim");
    assert_eq!(override_err("dam-break-2d", "eos.gamma", "1").0, "eos.gamma");
}

#[test]
fn empty_scenes_are_refused() {
    for text in ["", "   \n", "# only a comment\n"] {
        let (f, m) = parse_err(text, "empty scene");
        assert_eq!(f, "test scene", "an empty scene names its origin");
        assert!(m.contains("empty"), "{m}");
    }
    // A scene without fluid blocks parses (fluid may come from arrays) but does not build alone.
    let no_block = BASE.replace("[[block]]\nmin = [0.0, 0.0]\nmax = [0.1, 0.1]\n", "");
    assert!(!no_block.contains("[[block]]"));
    let scene = Scene::parse("test scene", &no_block, &[]).expect("a scene without blocks parses");
    match sphjet::Simulation::<2>::new(scene) {
        Err(sphjet::Error::Input { field, .. }) => assert_eq!(field, "block"),
        Err(e) => panic!("expected an input error naming block, got {e}"),
        Ok(_) => panic!("a scene with no fluid was built"),
    }
}

#[test]
fn toml_syntax_errors_name_the_line() {
    let (f, _) = parse_err(&BASE.replace("dim = 2", "dim = = 2"), "syntax error");
    assert_eq!(f, "test scene line 3");
}

#[test]
fn geometry_errors_are_named() {
    // Fluid block outside the domain.
    let (f, m) = override_err("dam-break-2d", "block.0.max", "[0.146, 3.5]");
    assert_eq!(f, "block.0.min");
    assert!(m.contains("outside the domain"), "{m}");
    assert!(override_err("dam-break-2d", "block.0.min", "[-1.0, 0.0]").0.starts_with("block.0"));
    // Block thinner than one spacing, inverted domain, wrong number of components.
    assert_eq!(override_err("dam-break-2d", "block.0.max", "[0.001, 0.292]").0, "block.0.max");
    assert_eq!(override_err("dam-break-2d", "domain.max", "[-1.0, 3.0]").0, "domain.max");
    assert_eq!(override_err("dam-break-2d", "gravity", "[0.0, -9.81, 0.0]").0, "gravity");
    assert_eq!(override_err("dam-break-2d", "domain.periodic", "[true]").0, "domain.periodic");
    assert_eq!(override_err("dam-break-2d", "wall.0.sides", "[\"-w\"]").0, "wall.0.sides");
    // A wall on a periodic axis.
    assert_eq!(override_err("poiseuille-2d", "wall.0.sides", "[\"-x\"]").0, "wall.0.sides");
}

#[test]
fn periodic_axis_too_short_or_not_whole_spacings() {
    // poiseuille-2d is periodic in x; 6h = 7.8 dx = 1.95e-4 m.
    let (f, m) = override_err("poiseuille-2d", "domain.max", "[1e-4, 1.2e-3]");
    assert_eq!(f, "domain");
    assert!(m.contains("periodic axis 0"), "{m}");
    // Not a whole number of spacings.
    let (f, _) = input_error(
        Scene::load(
            "poiseuille-2d",
            &[("domain.max".into(), "[4.1e-4, 1.2e-3]".into()), ("block.0.max".into(), "[4.1e-4, 1e-3]".into())],
        ),
        "periodic length 16.4 dx",
    );
    assert_eq!(f, "domain");
}

#[test]
fn missing_reference_speed_and_conflicting_eos() {
    let (f, m) = parse_err(&BASE.replace("v_ref = 1.0", ""), "no v_ref");
    assert_eq!(f, "eos.v_ref");
    assert!(m.contains("c0"), "the message offers c0 too: {m}");
    assert_eq!(parse_err(&BASE.replace("v_ref = 1.0", "v_ref = 1.0\nc0 = 10.0"), "v_ref and c0").0, "eos.c0");
}

#[test]
fn missing_scene_files_and_names() {
    match Scene::load("/nonexistent/dir/scene.toml", &[]) {
        Err(Error::Io { path, message }) => {
            assert_eq!(path, "/nonexistent/dir/scene.toml");
            assert!(!message.contains('\n'));
        }
        other => panic!("expected Error::Io, got {other:?}"),
    }
    let (f, m) = input_error(Scene::load("dam-brake-2d", &[]), "misspelt built-in name");
    assert_eq!(f, "scene");
    assert!(m.contains("dam-break-2d"), "the message lists the built-in scenes: {m}");
    assert!(Simulation::<2>::from_scene("no-such-scene", &[]).is_err());
}

/// A required key that is absent is named by its own path, not only by the scene's origin.
#[test]
fn missing_required_keys_are_named() {
    assert_eq!(parse_err(&BASE.replace("dim = 2\n", ""), "no dim").0, "dim");
    assert_eq!(parse_err(&BASE.replace("rho0 = 1000.0\n", ""), "no rho0").0, "fluid.rho0");
    assert_eq!(parse_err(&BASE.replace("t_end = 0.1\n", ""), "no t_end").0, "time.t_end");
}

/// What does hold today for missing keys: an input error whose message names the key.
#[test]
fn missing_required_keys_are_refused() {
    for (cut, key) in
        [("dim = 2\n", "dim"), ("rho0 = 1000.0\n", "rho0"), ("t_end = 0.1\n", "t_end"), ("dx = 0.01\n", "dx")]
    {
        let (_, m) = parse_err(&BASE.replace(cut, ""), key);
        assert!(m.contains(key), "message for missing {key}: {m}");
    }
}

#[test]
fn build_errors_are_named() {
    // Fluid overlapping a wall: the wall box moved so its left wall (aligned with the fluid
    // lattice: 0.05 m = 5 dx) cuts through the fluid block.
    let s = Scene::parse(
        "test scene",
        &BASE.replace("min = [0.0, 0.0]\nmax = [0.3, 0.3]", "min = [0.05, 0.0]\nmax = [0.3, 0.3]"),
        &[],
    )
    .expect("parses");
    let (f, m) = input_error(Simulation::<2>::new(s), "wall through the fluid");
    assert!(f.starts_with("block"), "{f}");
    assert!(m.contains("wall"), "{m}");
    // Two fluid blocks on top of each other.
    let two = format!("{BASE}\n[[block]]\nmin = [0.05, 0.05]\nmax = [0.15, 0.15]\n");
    let s = Scene::parse("test scene", &two, &[]).expect("parses");
    assert!(input_error(Simulation::<2>::new(s), "overlapping blocks").0.starts_with("block"));
    // Dimension mismatch between the scene and Simulation<D>.
    let s = Scene::load("dam-break-3d", &[]).unwrap();
    assert_eq!(input_error(Simulation::<2>::new(s), "3-D scene in Simulation<2>").0, "dim");
    // More particles than memory allows is refused before allocating.
    let s = Scene::load("dam-break-3d", &set("dx", "1e-5")).unwrap();
    assert_eq!(input_error(Simulation::<3>::new(s), "1e13 particles").0, "dx");
    assert!(sphjet::AnySimulation::new(Scene::load("dam-break-2d", &[]).unwrap()).is_ok());
}

/// A wall that cuts through a fluid block is an overlap whatever the lattice offset between
/// the two; today only particles closer than dx/2 are caught, so a wall box whose lattice is
/// offset by 0.4 dx on both axes from the fluid's (nearest distance 0.57 dx) slips through.
#[test]
fn wall_through_fluid_at_any_offset_is_refused() {
    let s = Scene::parse(
        "test scene",
        &BASE.replace("min = [0.0, 0.0]\nmax = [0.3, 0.3]", "min = [0.054, 0.004]\nmax = [0.3, 0.3]"),
        &[],
    )
    .expect("parses");
    input_error(Simulation::<2>::new(s), "wall through the fluid, offset lattice");
}

/// Inputs that tests/fuzz_scenes.rs found panicking or hanging, now each a one-line error
/// naming the field (`input_error` checks the one line).
#[test]
fn fuzz_findings_are_clear_errors() {
    // An empty or multi-byte side name panicked slicing its first byte.
    for side in ["\"\"", "\"é\"", "\"-\""] {
        assert_eq!(override_err("dam-break-2d", "wall.0.sides", &format!("[{side}]")).0, "wall.0.sides", "{side}");
    }
    // An empty override key gave an error with an empty field.
    let (f, m) = override_err("dam-break-2d", "", "1");
    assert_eq!(f, "override");
    assert!(m.contains("KEY=VALUE"), "{m}");
    // Control characters in keys and values broke the message over lines; they are escaped.
    let (f, m) = parse_err(&format!("{BASE}\n[terms.xsph]\n\"a\\nb\" = 1\n"), "newline in a key");
    assert_eq!(f, "terms.xsph.a\\nb");
    assert!(m.contains("unknown field"), "{m}");
    let (_, m) = override_err("dam-break-2d", "wall.0.sides", "[\"x\\ny\"]");
    assert!(m.contains("x\\ny"), "{m}");
    // A syntax error after multi-byte text still names its line.
    assert_eq!(
        parse_err(&format!("description = \"é∞\"\n{}", BASE.replace("dim = 2", "dim = = 2")), "utf-8").0,
        "test scene line 4"
    );
}

/// Runs `f` on a thread and fails if it does not return within `secs`: a hang fails the test
/// instead of stopping the suite.
fn within<T: Send + 'static>(secs: u64, what: &str, f: impl FnOnce() -> T + Send + 'static) -> T {
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(f());
    });
    rx.recv_timeout(std::time::Duration::from_secs(secs)).unwrap_or_else(|_| panic!("{what}: no answer in {secs} s"))
}

/// A wall box is built without visiting its interior: a box of 1e8 x 1e8 spacings around a
/// periodic square (no side can carry particles) and a 1e5 x 1e5 one with only its floor
/// once took hours.
#[test]
fn huge_wall_boxes_build_in_time_proportional_to_their_particles() {
    let s = Scene::load("taylor-green-2d", &[("wall".into(), "[{ min = [-1e6, -1e6], max = [1e6, 1e6] }]".into())])
        .expect("valid");
    let n = within(20, "periodic wall box", move || Simulation::<2>::new(s).map(|s| s.n_particles()));
    assert_eq!(n.expect("builds"), 2500);
    let s = Scene::parse(
        "test scene",
        &BASE.replace("max = [0.3, 0.3]\nsides = [\"-x\", \"+x\", \"-y\"]", "max = [1000.0, 1000.0]\nsides = [\"-y\"]"),
        &[],
    )
    .expect("valid");
    let eos = sphjet::model::Model::from_scene(&s).eos;
    let p =
        within(20, "floor of a 1e5-spacing box", move || sphjet::builder::build::<2>(&s, &eos, false).map(|p| p.len()));
    // 100 fluid particles and 3 layers under 1e5 + 6 columns.
    assert_eq!(p.expect("builds"), 100 + 3 * 100_006);
}

/// The refusal of a scene too large for the machine's memory, with the estimate, in well
/// under a second whatever the request.
fn refused_as_huge<const D: usize>(s: Scene, what: &str) -> String {
    let t0 = std::time::Instant::now();
    let (f, m) = input_error(within(20, what, move || Simulation::<D>::new(s).map(|_| ())), what);
    assert!(t0.elapsed().as_secs_f64() < 2.0, "{what}: took {:?}", t0.elapsed());
    assert_eq!(f, "dx", "{what}");
    assert!(m.contains("particles") && m.contains("GiB") && m.contains("memory"), "{what}: {m}");
    m
}

#[test]
fn huge_requests_are_refused_before_allocation() {
    // A 3-D scene at a tiny dx: about 1e13 particles.
    refused_as_huge::<3>(Scene::load("dam-break-3d", &set("dx", "1e-5")).unwrap(), "tiny dx");
    // Giant extents: a block of 1e8 x 1e8 spacings, and one whose count overflows any integer.
    for size in ["1e6", "1e300"] {
        let s = Scene::load(
            "dam-break-2d",
            &[("domain.max".into(), format!("[{size}, {size}]")), ("block.0.max".into(), format!("[{size}, {size}]"))],
        )
        .unwrap();
        let m = refused_as_huge::<2>(s, &format!("block of {size} m"));
        assert!(m.contains("e") || m.contains("inf"), "{m}");
    }
    // A wall box of 1e20 m: its shell of 2.4e23 particles once vanished in the difference of
    // two products of 4e44 and the box was built.
    let s = Scene::parse(
        "test scene",
        &BASE.replace("min = [0.0, 0.0]\nmax = [0.3, 0.3]", "min = [-1e20, -1e20]\nmax = [1e20, 1e20]"),
        &[],
    )
    .unwrap();
    refused_as_huge::<2>(s, "wall box of 1e20 m");
    // With only its -x side that box would be small, but its +x side lies 1e22 spacings away.
    let s = Scene::parse(
        "test scene",
        &BASE.replace(
            "min = [0.0, 0.0]\nmax = [0.3, 0.3]\nsides = [\"-x\", \"+x\", \"-y\"]",
            "min = [-1e20, 0.0]\nmax = [1e20, 0.3]\nsides = [\"+x\"]",
        ),
        &[],
    )
    .unwrap();
    assert_eq!(input_error(Simulation::<2>::new(s), "side 1e22 spacings away").0, "wall.0.max");
    // A nozzle 1 km across: its buffer columns (once not counted) are refused, not laid.
    // (The full domain: nozzle 0 changed alone has no mirror image.)
    let huge_nozzle = [("nozzle.0.diameter".into(), "1e3".into()), ("symmetry".into(), "none".into())];
    refused_as_huge::<3>(Scene::load("impinging-jets", &huge_nozzle).unwrap(), "1 km nozzle");
    // Without an outflow every injected particle stays: 1e6 s of two jets in a 20 m box.
    let mut s = Scene::load(
        "impinging-jets",
        &[("domain.min".into(), "[-10.0, -10.0, -10.0]".into()), ("domain.max".into(), "[10.0, 10.0, 10.0]".into())],
    )
    .unwrap();
    s.time.t_end = 1e6;
    let with_outflow = s.clone();
    s.outflow = None;
    s.validate().unwrap();
    refused_as_huge::<3>(s, "jets without outflow for 1e6 s");
    // With the outflow, what is injected also leaves: only the buffers count, and it builds.
    let est = sphjet::builder::estimate_particles(&with_outflow);
    let sim = Simulation::<3>::new(with_outflow).expect("builds");
    assert!(est >= sim.n_particles() as f64 && est < 4.0 * sim.n_particles() as f64, "{est} vs {}", sim.n_particles());
}

#[test]
fn nozzle_and_domain_extremes_are_named() {
    // A direction of huge components is a direction (it overflowed to NaN when normalised).
    let s = Scene::load(
        "impinging-jets",
        &[("nozzle.0.direction".into(), "[1e300, -1e300, 0.0]".into()), ("symmetry".into(), "none".into())],
    )
    .unwrap();
    let sim = Simulation::<3>::new(s).expect("builds");
    assert!(sim.particles.v.iter().all(|v| v.iter().all(|x| x.is_finite())));
    // A parabolic nozzle one dx wide has columns only on its rim, where the speed is zero.
    let (f, m) = input_error(
        Simulation::<2>::new(
            Scene::parse(
                "test scene",
                &format!(
                    "{BASE}\n[[nozzle]]\ncentre = [0.2, 0.2]\ndirection = [1.0, 0.0]\ndiameter = 0.01\nspeed = 1.0\nprofile = \"parabolic\"\n"
                ),
                &[],
            )
            .expect("valid"),
        ),
        "parabolic rim",
    );
    assert_eq!(f, "nozzle.0.diameter");
    assert!(m.contains("parabolic"), "{m}");
    // A domain of infinite extent; on a periodic axis its NaN count of spacings once passed
    // the whole-number check and the scene was built with an infinite period.
    for scene in ["dam-break-2d", "taylor-green-2d"] {
        let (f, m) = input_error(
            Scene::load(
                scene,
                &[("domain.min".into(), "[-1e308, -1e308]".into()), ("domain.max".into(), "[1e308, 1e308]".into())],
            ),
            "infinite extent",
        );
        assert_eq!(f, "domain.max", "{scene}");
        assert!(m.contains("finite extent on axis 0"), "{scene}: {m}");
    }
}

/// Build BASE with extra TOML appended and the given overrides; the error text or "ok".
fn build_outcome(extra: &str, ov: &[(&str, &str)]) -> String {
    let ov: Vec<(String, String)> = ov.iter().map(|(k, v)| (k.to_string(), v.to_string())).collect();
    let scene = match Scene::parse("test", &format!("{BASE}{extra}"), &ov) {
        Ok(s) => s,
        Err(e) => return format!("parse: {e}"),
    };
    match Simulation::<2>::new(scene) {
        Ok(_) => "ok".to_string(),
        Err(e) => e.to_string(),
    }
}

#[test]
fn overlapping_blocks_and_walls_are_refused_and_touching_ones_are_not() {
    // The block sits inside the tank: fine. Moved into the floor's layers: refused, naming both.
    assert_eq!(build_outcome("", &[]), "ok");
    let e = build_outcome("", &[("block.0.min", "[0.0, -0.02]")]);
    assert!(e.contains("block.0") && e.contains("overlaps a wall (wall.0)"), "{e}");
    // A second block beside the first, sharing the lattice: touching is allowed ...
    let beside = "\n[[block]]\nmin = [0.1, 0.0]\nmax = [0.2, 0.1]\n";
    assert_eq!(build_outcome(beside, &[]), "ok");
    // ... sharing space is not, at any offset of its lattice (here a third of dx).
    let inside = "\n[[block]]\nmin = [0.0533, 0.0033]\nmax = [0.1533, 0.1033]\n";
    let e = build_outcome(inside, &[]);
    assert!(e.contains("overlaps another fluid block"), "{e}");
    assert!(e.contains("block.0") && e.contains("block.1"), "{e}");
    // A block entirely in the open, away from everything: fine.
    let apart = "\n[[block]]\nmin = [0.35, 0.35]\nmax = [0.45, 0.45]\n";
    assert_eq!(build_outcome(apart, &[]), "ok");
}

#[test]
fn scene_names_are_plain_file_names() {
    // The name becomes the default output folder out/<name>: nothing that leaves out/.
    for bad in ["", ".", "..", "/abs/path", "../../x", "a/b", "a\\b", "tab\there"] {
        let (f, m) = override_err("dam-break-2d", "name", &toml::Value::String(bad.into()).to_string());
        assert_eq!(f, "name", "name = {bad:?}");
        assert!(m.starts_with("expected a plain file name"), "name = {bad:?}: {m}");
    }
    for good in ["my-run", "run_2.5", "Sprühnebel", "a b"] {
        assert!(
            Scene::load("dam-break-2d", &set("name", &toml::Value::String(good.into()).to_string())).is_ok(),
            "{good}"
        );
    }
}

#[test]
fn symmetry_plane_errors_are_named() {
    let plane = |axis: &str, pos: &str| format!("[{{axis = \"{axis}\", position = {pos}}}]");
    // Inside the domain, or outside it: not a face.
    let (f, m) = override_err("dam-break-2d", "symmetry", &plane("x", "0.2"));
    assert_eq!(f, "symmetry.0.position");
    assert!(m.contains("face of the domain"), "{m}");
    assert_eq!(override_err("dam-break-2d", "symmetry", &plane("x", "5.0")).0, "symmetry.0.position");
    assert_eq!(override_err("dam-break-2d", "symmetry", &plane("x", "nan")).0, "symmetry.0.position");
    // An axis the scene does not have, or a periodic one.
    assert_eq!(override_err("dam-break-2d", "symmetry", &plane("z", "0.0")).0, "symmetry.0.axis");
    assert_eq!(override_err("dam-break-2d", "symmetry", &plane("w", "0.0")).0, "symmetry.0.axis");
    let (f, m) = override_err("poiseuille-2d", "symmetry", &plane("x", "0.0"));
    assert_eq!(f, "symmetry.0.axis");
    assert!(m.contains("periodic"), "{m}");
    // Two planes on one axis.
    let two = "[{axis = \"x\", position = -0.05}, {axis = \"x\", position = 0.634}]";
    assert_eq!(override_err("dam-break-3d", "symmetry", two).0, "symmetry.1.axis");
    // A block cut by the plane: its particles would straddle it.
    let (f, m) = input_error(
        Scene::load(
            "dam-break-2d",
            &[("domain.min".into(), "[0.05, -0.05]".into()), ("symmetry".into(), plane("x", "0.05"))],
        ),
        "block across the plane",
    );
    assert_eq!(f, "symmetry.0.position");
    assert!(m.contains("straddle"), "{m}");
    // The shortcut takes axis letters only.
    assert_eq!(override_err("impinging-jets", "symmetry", "zz").0, "symmetry");
    assert_eq!(override_err("impinging-jets", "symmetry", "q").0, "symmetry");
    // A nozzle beyond the plane must be the mirror image of a kept one.
    assert_eq!(
        input_error(
            Scene::load(
                "impinging-jets",
                &[("symmetry".into(), "y".into()), ("nozzle.1.diameter".into(), "0.0025".into())]
            ),
            "unmatched nozzle"
        )
        .0,
        "nozzle.1.centre"
    );
    // Fluid from arrays beyond the plane.
    let s = Scene::load(
        "dam-break-2d",
        &[("domain.min".into(), "[0.0, -0.05]".into()), ("symmetry".into(), plane("x", "0.0"))],
    )
    .unwrap();
    let added = sphjet::builder::Added::<2> {
        fluid_positions: vec![sphjet::math::Vector::<2>::new(-0.001, 0.5)],
        ..Default::default()
    };
    let (f, _) = input_error(Simulation::<2>::with_particles(s, &added), "fluid beyond the plane");
    assert!(f == "symmetry.0.position" || f.starts_with("fluid"), "{f}");
}

#[test]
fn weber_sets_the_jet_speed_and_bad_weber_numbers_name_their_key() {
    // V = sqrt(We σ / (ρ0 R_j)) on the nozzles' radius.
    let s = Scene::load("closed-rim-jets", &set("weber", "8")).expect("closed-rim-jets at We = 8");
    let v = (8.0 * 0.0728 / (998.2 * 0.001_f64)).sqrt();
    assert!((s.jet_speed.unwrap() - v).abs() < 1e-12 * v, "{:?} against {v}", s.jet_speed);
    // A run's scene.toml holds both keys; it loads back to the same scene.
    assert_eq!(Scene::parse("scene.toml", &s.to_toml(), &[]).expect("round trip"), s);
    for (k, v, field) in [
        ("weber", "0", "weber"),
        ("weber", "-4", "weber"),
        ("weber", "nan", "weber"),
        ("sigma", "0", "weber"),
        ("sigma", "-1", "fluid.surface_tension"),
        ("jet_speed", "1.0", "jet_speed"),
        ("nozzle.1.speed", "2.0", "nozzle.1.speed"),
        ("nozzle.1.diameter", "0.003", "nozzle.1.diameter"),
    ] {
        let (f, m) = override_err("closed-rim-jets", k, v);
        assert_eq!(f, field, "--set {k}={v}: {m}");
    }
    // A scene without nozzles has no jet radius.
    let (f, m) = input_error(Scene::load("laplace-2d", &set("weber", "4")), "laplace-2d --set weber=4");
    assert_eq!(f, "weber", "{m}");
}
