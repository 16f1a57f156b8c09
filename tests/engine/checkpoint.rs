//! Checkpoints: a run saved and loaded continues bit-identically; bad files are refused with a
//! message saying why; an interrupted write never replaces a good file.

use sphjet::checkpoint;
use sphjet::{Scene, Simulation};
use std::path::{Path, PathBuf};

fn tmpdir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sphjet-ckpt-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn scene(name: &str, set: &[(&str, &str)]) -> Scene {
    let ov: Vec<(String, String)> = set.iter().map(|(k, v)| (k.to_string(), v.to_string())).collect();
    Scene::load(name, &ov).unwrap()
}

/// Every array and counter of two simulations, compared bit for bit.
fn assert_identical<const D: usize>(a: &Simulation<D>, b: &Simulation<D>) {
    assert_eq!(a.n_steps, b.n_steps);
    assert_eq!(a.time.to_bits(), b.time.to_bits(), "time");
    assert_eq!(a.dt.to_bits(), b.dt.to_bits(), "dt");
    let (p, q) = (&a.particles, &b.particles);
    assert_eq!(p.len(), q.len());
    assert_eq!(p.id, q.id, "particle order");
    assert_eq!(p.kind, q.kind);
    for i in 0..p.len() {
        for k in 0..D {
            assert_eq!(p.x[i][k].to_bits(), q.x[i][k].to_bits(), "x of particle {}", p.id[i]);
            assert_eq!(p.v[i][k].to_bits(), q.v[i][k].to_bits(), "v of particle {}", p.id[i]);
        }
        assert_eq!(p.rho[i].to_bits(), q.rho[i].to_bits(), "rho of particle {}", p.id[i]);
        assert_eq!(p.p[i].to_bits(), q.p[i].to_bits(), "p of particle {}", p.id[i]);
    }
    assert_eq!(a.sources.crossings, b.sources.crossings);
    assert_eq!(a.gauges.next, b.gauges.next, "gauge samples");
    assert_eq!(
        a.gauges.rows.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
        b.gauges.rows.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
        "gauge samples"
    );
    assert_eq!(a.sources.balance, b.sources.balance);
    assert_eq!(a.ejection.report(), b.ejection.report(), "ejection record");
    assert_eq!(a.ejection.ejected, b.ejection.ejected, "ejected ids");
    assert_eq!(
        a.sources.nozzles.iter().map(|n| n.released).collect::<Vec<_>>(),
        b.sources.nozzles.iter().map(|n| n.released).collect::<Vec<_>>()
    );
}

fn restart_is_bit_identical<const D: usize>(s: Scene, n: u64, m: u64, tag: &str) -> usize {
    let dir = tmpdir(tag);
    let path = dir.join(checkpoint::FILE_NAME);
    let t_end = s.time.t_end;
    let mut straight = Simulation::<D>::new(s).unwrap();
    straight.run_until(t_end, Some(n), |_| true).unwrap();
    checkpoint::save(&straight, &path, &serde_json::json!({"tag": tag})).unwrap();
    straight.run_until(t_end, Some(m), |_| true).unwrap();

    let (mut resumed, extra) = checkpoint::load_as::<D>(&path).unwrap();
    assert_eq!(extra["tag"], tag);
    assert_eq!(resumed.n_steps, n);
    resumed.run_until(t_end, Some(m), |_| true).unwrap();
    assert_identical(&straight, &resumed);
    let _ = std::fs::remove_dir_all(dir);
    straight.sources.crossings.len()
}

#[test]
fn dam_break_2d_restart_is_bit_identical() {
    // With gauges, whose samples fall on both sides of the checkpoint.
    let gauges = r#"[{name = "wall", kind = "point", position = [0.584, 0.02], interval = 0.002},
                     {name = "level", kind = "elevation", position = [0.07, 0.1]}]"#;
    let s = scene("dam-break-2d", &[("dx", "0.01"), ("terms.xsph.enabled", "true"), ("gauge", gauges)]);
    restart_is_bit_identical::<2>(s, 60, 60, "db2");
}

#[test]
fn every_step_wall_gauges_restart_is_bit_identical() {
    let gauges = r#"[{name = "floor", kind = "wall", position = [0.1, 0.0], interval = 0},
                     {name = "mid", kind = "point", position = [0.1, 0.1]}]"#;
    let s = scene("hydrostatic-2d", &[("dx", "0.01"), ("gauge", gauges)]);
    restart_is_bit_identical::<2>(s, 20, 20, "every-step");
}

#[test]
fn power_law_couette_restart_is_bit_identical() {
    let s = scene(
        "couette-2d",
        &[
            ("fluid.rheology", "\"power-law\""),
            ("fluid.power_law", "{ consistency = 1e-3, flow_index = 0.6, viscosity_min = 1e-5, viscosity_max = 1.0 }"),
        ],
    );
    restart_is_bit_identical::<2>(s, 40, 40, "couette-pl");
}

#[test]
fn impinging_jets_restart_is_bit_identical() {
    // Coarse jets: nozzles release particles, the outflow removes them and probes record
    // crossings across the checkpoint; the stress term is on.
    let s = scene("impinging-jets", &[("dx", "0.0005"), ("t_end", "0.02")]);
    let dx = 0.0005;
    assert!(s.dx == dx);
    let crossings = restart_is_bit_identical::<3>(s, 300, 200, "jets");
    assert!(crossings > 0, "the jets test must cover probe crossings (got none)");
}

fn saved_file(tag: &str) -> (PathBuf, Vec<u8>) {
    let dir = tmpdir(tag);
    let path = dir.join(checkpoint::FILE_NAME);
    let mut sim = Simulation::<2>::new(scene("dam-break-2d", &[("dx", "0.02")])).unwrap();
    sim.run_until(1.0, Some(5), |_| true).unwrap();
    checkpoint::save(&sim, &path, &serde_json::Value::Null).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    (path, bytes)
}

fn load_error(path: &Path) -> String {
    match checkpoint::load(path) {
        Ok(_) => panic!("{} loaded", path.display()),
        Err(e) => e.to_string(),
    }
}

#[test]
fn truncated_corrupted_and_foreign_files_are_refused() {
    let (path, bytes) = saved_file("bad");
    for cut in [0, 5, 13, 40, bytes.len() / 2, bytes.len() - 1] {
        std::fs::write(&path, &bytes[..cut]).unwrap();
        let e = load_error(&path);
        assert!(e.starts_with("checkpoint: "), "{e}");
        assert!(e.contains("truncated") || e.contains("too short") || e.contains("incomplete"), "cut {cut}: {e}");
    }
    // A flipped bit in the particle data: the checksum catches it.
    let mut flipped = bytes.clone();
    let k = bytes.len() / 2;
    flipped[k] ^= 0x10;
    std::fs::write(&path, &flipped).unwrap();
    assert!(load_error(&path).contains("checksum mismatch"));
    // Another format version.
    let mut other = bytes.clone();
    other[8..12].copy_from_slice(&(checkpoint::FORMAT_VERSION + 1).to_le_bytes());
    std::fs::write(&path, &other).unwrap();
    let e = load_error(&path);
    assert!(e.contains(&format!("format version {}", checkpoint::FORMAT_VERSION + 1)), "{e}");
    assert!(e.contains(&format!("reads version {}", checkpoint::FORMAT_VERSION)), "{e}");
    // Not a checkpoint at all.
    std::fs::write(&path, b"name = \"dam-break-2d\"\n").unwrap();
    assert!(load_error(&path).contains("not a sphjet checkpoint"));
    // Trailing garbage.
    let mut longer = bytes.clone();
    longer.extend_from_slice(b"xx");
    std::fs::write(&path, &longer).unwrap();
    assert!(load_error(&path).contains("trailing bytes"));
    // Missing file: an I/O error naming the path.
    let missing = path.with_file_name("none.sphjet");
    assert!(load_error(&missing).contains("none.sphjet"));
    // The intact file still loads.
    std::fs::write(&path, &bytes).unwrap();
    assert!(checkpoint::load(&path).is_ok());
}

#[test]
fn failed_write_keeps_the_previous_file_and_leaves_no_temporary() {
    let (path, bytes) = saved_file("atomic");
    // A write that fails halfway (as a full disk would).
    let r = sphjet::io::atomic_write_with(&path, |w| {
        w.write_all(&bytes[..bytes.len() / 2])?;
        Err(std::io::Error::new(std::io::ErrorKind::StorageFull, "No space left on device"))
    });
    let e = r.unwrap_err().to_string();
    assert!(e.contains(checkpoint::FILE_NAME) && e.contains("No space left"), "{e}");
    assert_eq!(std::fs::read(&path).unwrap(), bytes, "the previous checkpoint must be untouched");
    let dir = path.parent().unwrap();
    let names: Vec<String> =
        std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().into_string().unwrap()).collect();
    assert_eq!(names, vec![checkpoint::FILE_NAME.to_string()], "no temporary file may remain");
    // A folder that does not exist (or is not a folder): one clear error.
    let sim = Simulation::<2>::new(scene("dam-break-2d", &[("dx", "0.02")])).unwrap();
    let bad = path.join("sub").join("x.sphjet");
    let e = checkpoint::save(&sim, &bad, &serde_json::Value::Null).unwrap_err().to_string();
    assert!(e.contains("x.sphjet"), "{e}");
    let _ = std::fs::remove_dir_all(dir);
}

/// xorshift64*: a fixed-seed generator, so a failure names a reproducible case.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

/// The same high bit flipped in two 8-byte words of the particle data: the word-wise FNV-1a
/// of format 2 never carried a word's top bit down, so such a pair left its hash unchanged.
#[test]
fn two_flips_of_one_high_bit_are_refused() {
    let (path, bytes) = saved_file("highbits");
    let n = bytes.len();
    for (a, b) in [(n / 3 & !7, n / 2 & !7), (n / 4 & !7, n / 4 + 8 & !7)] {
        let mut m = bytes.clone();
        m[a + 7] ^= 0x80;
        m[b + 7] ^= 0x80;
        std::fs::write(&path, &m).unwrap();
        let e = load_error(&path);
        assert!(e.contains("checksum mismatch") || e.contains("corrupt"), "{e}");
    }
    let _ = std::fs::remove_dir_all(path.parent().unwrap());
}

#[test]
#[ignore = "slow tier (9 s on 2 cores): cargo test -- --ignored"]
fn mutated_checkpoints_are_refused_without_panics() {
    let (path, bytes) = saved_file("fuzz");
    let mut rng = Rng(0x5eed_cafe);
    let (mut refused, mut loaded, mut unchanged) = (0, 0, 0);
    let cases = 3000;
    for case in 0..cases {
        let mut b = bytes.clone();
        match case % 4 {
            // Flip a few random bits anywhere.
            0 => {
                for _ in 0..1 + rng.below(4) {
                    let k = rng.below(b.len());
                    b[k] ^= 1 << rng.below(8);
                }
            }
            // Overwrite 8 bytes with an extreme value (lengths, counts, sizes).
            1 => {
                let k = rng.below(b.len() - 8);
                let v = [u64::MAX, 1 << 40, 0, 1 << 62, rng.next()][rng.below(5)];
                b[k..k + 8].copy_from_slice(&v.to_le_bytes());
            }
            // Truncate.
            2 => b.truncate(rng.below(b.len())),
            // Mutate the JSON header's text (dimension, counts, scene).
            _ => {
                let end = 20 + u64::from_le_bytes(b[12..20].try_into().unwrap()) as usize;
                let k = 20 + rng.below(end - 20);
                b[k] = b"0123456789{}[]\",:-e.9x "[rng.below(23)];
            }
        }
        if b == bytes {
            unchanged += 1;
            continue;
        }
        std::fs::write(&path, &b).unwrap();
        let outcome = std::panic::catch_unwind(|| checkpoint::load(&path).map(|_| ()));
        match outcome {
            Ok(Ok(())) => loaded += 1,
            Ok(Err(e)) => {
                assert!(!e.to_string().is_empty());
                refused += 1;
            }
            Err(_) => panic!("case {case}: loading a mutated checkpoint panicked"),
        }
    }
    println!(
        "mutated checkpoints: {cases} cases, {unchanged} left the bytes unchanged, {refused} refused with an error, {loaded} loaded, 0 panics"
    );
    // The checksum lets no mutation through that changed the bytes covered by it.
    assert_eq!(loaded, 0, "a mutated checkpoint loaded");
    let _ = std::fs::remove_dir_all(path.parent().unwrap());
}

#[test]
fn a_particle_kind_outside_the_enum_is_refused() {
    let (path, mut bytes) = saved_file("kind");
    // The `kind` section: name length, name, element size 1, u64 count, then a byte a particle.
    let tag = b"\x04kind\x01";
    let at = bytes.windows(tag.len()).position(|w| w == tag).expect("a kind section") + tag.len() + 8;
    assert!(bytes[at] <= 2, "the section holds kinds: {}", bytes[at]);
    bytes[at] = 7;
    std::fs::write(&path, &bytes).unwrap();
    let e = load_error(&path);
    assert!(e.starts_with("checkpoint: "), "{e}");
    assert!(e.contains("section `kind`: particle kind 7, expected 0 (fluid), 1 (wall) or 2 (nozzle buffer)"), "{e}");
}

#[test]
fn impinging_jets_with_symmetry_planes_restart_is_bit_identical() {
    // A quarter of the jets (planes y = 0 and z = 0): mirror images are rebuilt in every
    // evaluation and are not part of the checkpoint.
    let s = scene("impinging-jets", &[("dx", "0.0005"), ("t_end", "0.02"), ("symmetry", "yz")]);
    assert_eq!(s.symmetry.len(), 2);
    let crossings = restart_is_bit_identical::<3>(s, 300, 200, "jets-yz");
    assert!(crossings > 0, "the test must cover probe crossings (got none)");
}
