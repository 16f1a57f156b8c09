//! Checkpoints: the complete state of a run at a step boundary in one versioned binary file,
//! from which the run continues bit-identically to one that was never stopped.
//!
//! Between steps the state is the scene, the clock (t, Δt, step count), every particle array
//! in its current (cell-sorted) order including the rates of the last evaluation, and the
//! sources' counters (released particles, mass balance, probe crossings), the gauges' samples and
//! the ejection record (largest speed, ejected ids). The neighbour grid
//! is not saved: every step rebuilds it from the positions with a stable sort, so the order
//! the file restores is all it needs.
//!
//! Layout, little-endian:
//!
//! ```text
//! "SPHJETCK" | format version u32 | header length u64 | header (JSON)
//! | sections: name length u8, name, element size u8, count u64, raw elements
//! | checksum u64 of all the bytes before it
//! ```
//!
//! The header holds the dimension, the particle count, the sphjet version that wrote it, the
//! scene as TOML and an `extra` object owned by the caller (the run driver, `run`, keeps
//! its output state there). A file of another format version, a truncated or corrupted
//! file, or one whose sections do not match is refused with a message that says which.

use crate::error::{Error, Result};
use crate::math::Vector;
use crate::model::Model;
use crate::particles::{Kind, Particles};
use crate::scene::Scene;
use crate::sim::Simulation;
use crate::sources::{Crossing, Sources};
use crate::AnySimulation;
use std::io::{Read, Write};
use std::path::Path;

pub const MAGIC: &[u8; 8] = b"SPHJETCK";
/// Bump whenever the layout or the meaning of a section changes.
pub const FORMAT_VERSION: u32 = 4;
/// The checkpoint's file name inside a run's output folder.
pub const FILE_NAME: &str = "checkpoint.sphjet";

/// A fixed-size value stored as raw little-endian bytes.
trait Pod: Copy {
    const SIZE: usize;
    fn put(&self, out: &mut Vec<u8>);
    fn get(b: &[u8]) -> Self;
}

macro_rules! pod_int {
    ($($t:ty),*) => {$(
        impl Pod for $t {
            const SIZE: usize = std::mem::size_of::<$t>();
            fn put(&self, out: &mut Vec<u8>) {
                out.extend_from_slice(&self.to_le_bytes());
            }
            fn get(b: &[u8]) -> Self {
                <$t>::from_le_bytes(b.try_into().unwrap_or_default())
            }
        }
    )*};
}
pod_int!(u8, u16, u64, f64);

impl<const D: usize> Pod for Vector<D> {
    const SIZE: usize = 8 * D;
    fn put(&self, out: &mut Vec<u8>) {
        for v in self.iter() {
            v.put(out);
        }
    }
    fn get(b: &[u8]) -> Self {
        Vector::<D>::from_fn(|a, _| f64::get(&b[8 * a..8 * a + 8]))
    }
}

/// XXH3-64 of the stream: independent of how the stream is split into writes and reads, and
/// changed by any truncation, flipped bits or swapped section. (Format 2 hashed 8-byte words
/// with FNV-1a, whose multiply never carries a word's high bits down: two flips of the same
/// high bit in two words cancelled, and a mutated file loaded.)
#[derive(Clone)]
struct Checksum(Box<xxhash_rust::xxh3::Xxh3>);

impl Checksum {
    fn new() -> Self {
        Checksum(Box::default())
    }
    fn add(&mut self, bytes: &[u8]) {
        self.0.update(bytes);
    }
    /// The hash of everything added.
    fn value(&self) -> u64 {
        self.0.digest()
    }
}

/// Writes sections to `w`, hashing every byte.
struct Writer<'a> {
    w: &'a mut dyn Write,
    sum: Checksum,
}

impl Writer<'_> {
    fn raw(&mut self, bytes: &[u8]) -> std::io::Result<()> {
        self.sum.add(bytes);
        self.w.write_all(bytes)
    }
    fn section<T: Pod>(&mut self, name: &str, data: &[T]) -> std::io::Result<()> {
        let mut head = vec![name.len() as u8];
        head.extend_from_slice(name.as_bytes());
        head.push(T::SIZE as u8);
        head.extend_from_slice(&(data.len() as u64).to_le_bytes());
        self.raw(&head)?;
        // In slices of at most 1 MiB, so a large array is never copied whole.
        let per = (1 << 20) / T::SIZE.max(1);
        let mut buf = Vec::with_capacity(per.min(data.len()) * T::SIZE);
        for chunk in data.chunks(per.max(1)) {
            buf.clear();
            for v in chunk {
                v.put(&mut buf);
            }
            self.raw(&buf)?;
        }
        Ok(())
    }
}

/// Reads sections from `r`, checking names, element sizes and counts against expectations.
struct Reader<'a> {
    r: &'a mut dyn Read,
    sum: Checksum,
    origin: String,
}

impl Reader<'_> {
    fn corrupt(&self, what: impl std::fmt::Display) -> Error {
        Error::input("checkpoint", format!("{}: {what}", self.origin))
    }
    fn raw(&mut self, n: usize) -> Result<Vec<u8>> {
        let mut buf = vec![0u8; n];
        self.r
            .read_exact(&mut buf)
            .map_err(|e| self.corrupt(format!("truncated or unreadable ({e}); the file is incomplete")))?;
        self.sum.add(&buf);
        Ok(buf)
    }
    fn section<T: Pod>(&mut self, name: &str, expected: Option<usize>) -> Result<Vec<T>> {
        let len = self.raw(1)?[0] as usize;
        let found = String::from_utf8_lossy(&self.raw(len)?).into_owned();
        if found != name {
            return Err(self.corrupt(format!("expected section `{name}`, found `{found}`")));
        }
        let size = self.raw(1)?[0] as usize;
        if size != T::SIZE {
            return Err(self.corrupt(format!("section `{name}`: element size {size}, expected {}", T::SIZE)));
        }
        let count = u64::get(&self.raw(8)?) as usize;
        if let Some(e) = expected {
            if count != e {
                return Err(self.corrupt(format!("section `{name}`: {count} elements, expected {e}")));
            }
        }
        if count > (1usize << 40) / T::SIZE.max(1) {
            return Err(self.corrupt(format!("section `{name}`: implausible length {count}")));
        }
        // Grown slice by slice, never reserved from the stored count: a corrupted count then
        // ends in a "truncated" error at the end of the file, not in a huge allocation.
        let mut out = Vec::new();
        let per = (1 << 20) / T::SIZE.max(1);
        let mut left = count;
        while left > 0 {
            let k = left.min(per);
            let bytes = self.raw(k * T::SIZE)?;
            out.reserve(k);
            out.extend(bytes.chunks_exact(T::SIZE).map(T::get));
            left -= k;
        }
        Ok(out)
    }
}

fn header_json<const D: usize>(sim: &Simulation<D>, extra: &serde_json::Value) -> serde_json::Value {
    serde_json::json!({
        "format_version": FORMAT_VERSION,
        "sphjet_version": env!("CARGO_PKG_VERSION"),
        "dim": D,
        "particles": sim.particles.len(),
        "time": sim.time,
        "n_steps": sim.n_steps,
        "scene": sim.scene.to_toml(),
        "extra": extra,
    })
}

/// Write the state of `sim` to `w` (see the module docs for the layout).
pub fn write_to<const D: usize>(
    sim: &Simulation<D>,
    extra: &serde_json::Value,
    w: &mut dyn Write,
) -> std::io::Result<()> {
    let header = serde_json::to_vec(&header_json(sim, extra)).map_err(std::io::Error::other)?;
    let mut out = Writer { w, sum: Checksum::new() };
    out.raw(MAGIC)?;
    out.raw(&FORMAT_VERSION.to_le_bytes())?;
    out.raw(&(header.len() as u64).to_le_bytes())?;
    out.raw(&header)?;
    out.section("clock", &[sim.time, sim.dt])?;
    out.section("counters", &[sim.n_steps, sim.particles.next_id])?;
    let p = &sim.particles;
    out.section("x", &p.x)?;
    out.section("v", &p.v)?;
    out.section("v_eval", &p.v_eval)?;
    out.section("v_visc", &p.v_visc)?;
    out.section("a", &p.a)?;
    out.section("xsph", &p.drift)?;
    out.section("rho", &p.rho)?;
    out.section("rho_eval", &p.rho_eval)?;
    out.section("drho", &p.drho)?;
    out.section("p", &p.p)?;
    out.section("m", &p.m)?;
    out.section("eta", &p.eta)?;
    out.section("stress", &p.stress)?;
    out.section("kind", &p.kind.iter().map(|&k| k as u8).collect::<Vec<u8>>())?;
    out.section("id", &p.id)?;
    out.section("origin", &p.origin)?;
    out.section("flags", &p.flags)?;
    let src = &sim.sources;
    out.section("nozzle.released", &src.nozzles.iter().map(|n| n.released).collect::<Vec<u64>>())?;
    let b = &src.balance;
    out.section("balance.mass", &[b.initial, b.mass_in, b.mass_out])?;
    out.section("balance.particles", &[b.particles_initial, b.particles_in, b.particles_out])?;
    let rows: Vec<f64> = src
        .crossings
        .iter()
        .flat_map(|c| [c.time, c.radius, c.x[0], c.x[1], c.x[2], c.v[0], c.v[1], c.v[2], c.mass])
        .collect();
    out.section("crossings", &rows)?;
    out.section("crossings.origin", &src.crossings.iter().map(|c| c.origin).collect::<Vec<u16>>())?;
    out.section("gauges.next", &[sim.gauges.next])?;
    out.section("gauges.rows", &sim.gauges.rows)?;
    let e = &sim.ejection;
    out.section("ejection.max", &[e.max_speed, e.max_speed_time, e.first_time])?;
    out.section("ejection.max_id", &[e.max_speed_id])?;
    out.section("ejection.ids", &e.ejected.iter().copied().collect::<Vec<u64>>())?;
    let sum = out.sum.value();
    out.w.write_all(&sum.to_le_bytes())?;
    out.w.flush()
}

/// Save `sim` to `path` atomically: a temporary file in the same folder, synced, then renamed,
/// so `path` always holds either the previous checkpoint or the complete new one.
pub fn save<const D: usize>(sim: &Simulation<D>, path: &Path, extra: &serde_json::Value) -> Result<()> {
    crate::io::atomic_write_with(path, |w| write_to(sim, extra, w))
}

/// Whether `path` is a file that starts with the checkpoint signature.
pub fn is_checkpoint(path: &Path) -> bool {
    let mut magic = [0u8; 8];
    std::fs::File::open(path).and_then(|mut f| f.read_exact(&mut magic)).is_ok() && &magic == MAGIC
}

/// The header of a checkpoint file and a reader positioned after it.
fn open(path: &Path) -> Result<(serde_json::Value, Box<dyn Read>, Checksum)> {
    let f = std::fs::File::open(path).map_err(|e| Error::io(path.display(), e))?;
    let mut r: Box<dyn Read> = Box::new(std::io::BufReader::with_capacity(1 << 20, f));
    let origin = path.display().to_string();
    let mut rd = Reader { r: &mut r, sum: Checksum::new(), origin: origin.clone() };
    let magic = rd.raw(8).map_err(|_| rd.corrupt("not a sphjet checkpoint (too short)"))?;
    if magic != MAGIC {
        return Err(rd.corrupt("not a sphjet checkpoint (no SPHJETCK signature)"));
    }
    let version = u32::from_le_bytes(rd.raw(4)?.try_into().unwrap_or_default());
    if version != FORMAT_VERSION {
        return Err(rd.corrupt(format!(
            "checkpoint format version {version}, but this sphjet ({}) reads version {FORMAT_VERSION}; resume it with the sphjet that wrote it",
            env!("CARGO_PKG_VERSION")
        )));
    }
    let len = u64::get(&rd.raw(8)?) as usize;
    if len > 64 << 20 {
        return Err(rd.corrupt(format!("implausible header length {len}")));
    }
    let bytes = rd.raw(len)?;
    let header: serde_json::Value =
        serde_json::from_slice(&bytes).map_err(|e| rd.corrupt(format!("unreadable header ({e})")))?;
    let sum = rd.sum;
    Ok((header, r, sum))
}

/// The `kind` section: one byte a particle, each a [`Kind`].
fn kinds(rd: &mut Reader<'_>, n: usize) -> Result<Vec<Kind>> {
    let bytes = rd.section::<u8>("kind", Some(n))?;
    bytes
        .iter()
        .map(|&b| {
            Kind::from_u8(b).ok_or_else(|| {
                rd.corrupt(format!(
                    "section `kind`: particle kind {b}, expected 0 (fluid), 1 (wall) or 2 (nozzle buffer)"
                ))
            })
        })
        .collect()
}

fn restore<const D: usize>(header: &serde_json::Value, rd: &mut Reader<'_>) -> Result<Simulation<D>> {
    let toml = header["scene"].as_str().ok_or_else(|| rd.corrupt("header has no scene"))?;
    let n = header["particles"].as_u64().ok_or_else(|| rd.corrupt("header has no particle count"))? as usize;
    let scene = Scene::parse(&format!("{} (scene)", rd.origin), toml, &[])?;
    let model = Model::from_scene(&scene);
    // The sources' geometry comes from the scene; their counters from the file. The buffer
    // particles `build` lays go to a throwaway set: the file holds the current ones.
    let mut sources = Sources::build(&scene, &mut Particles::<D>::default())?;
    let clock = rd.section::<f64>("clock", Some(2))?;
    let counters = rd.section::<u64>("counters", Some(2))?;
    let mut p = Particles::<D> {
        x: rd.section("x", Some(n))?,
        v: rd.section("v", Some(n))?,
        v_eval: rd.section("v_eval", Some(n))?,
        v_visc: rd.section("v_visc", Some(n))?,
        a: rd.section("a", Some(n))?,
        drift: rd.section("xsph", Some(n))?,
        rho: rd.section("rho", Some(n))?,
        rho_eval: rd.section("rho_eval", Some(n))?,
        drho: rd.section("drho", Some(n))?,
        p: rd.section("p", Some(n))?,
        m: rd.section("m", Some(n))?,
        eta: rd.section("eta", Some(n))?,
        stress: rd.section("stress", Some(n))?,
        kind: kinds(rd, n)?,
        id: rd.section("id", Some(n))?,
        origin: rd.section("origin", Some(n))?,
        flags: rd.section("flags", Some(n))?,
        ..Default::default()
    };
    p.next_id = counters[1];
    let released = rd.section::<u64>("nozzle.released", Some(sources.nozzles.len()))?;
    for (nz, r) in sources.nozzles.iter_mut().zip(released) {
        nz.released = r;
    }
    let mass = rd.section::<f64>("balance.mass", Some(3))?;
    let count = rd.section::<u64>("balance.particles", Some(3))?;
    let b = &mut sources.balance;
    (b.initial, b.mass_in, b.mass_out) = (mass[0], mass[1], mass[2]);
    (b.particles_initial, b.particles_in, b.particles_out) = (count[0], count[1], count[2]);
    let rows = rd.section::<f64>("crossings", None)?;
    let origins = rd.section::<u16>("crossings.origin", Some(rows.len() / 9))?;
    if rows.len() % 9 != 0 {
        return Err(rd.corrupt("section `crossings`: not a whole number of rows"));
    }
    sources.crossings = rows
        .chunks_exact(9)
        .zip(origins)
        .map(|(r, origin)| Crossing {
            time: r[0],
            radius: r[1],
            x: [r[2], r[3], r[4]],
            v: [r[5], r[6], r[7]],
            mass: r[8],
            origin,
        })
        .collect();
    let next = rd.section::<u64>("gauges.next", Some(1))?[0];
    let gauge_rows = rd.section::<f64>("gauges.rows", None)?;
    let ejection_max = rd.section::<f64>("ejection.max", Some(3))?;
    let ejection_max_id = rd.section::<u64>("ejection.max_id", Some(1))?[0];
    let ejected = rd.section::<u64>("ejection.ids", None)?;
    let computed = rd.sum.value();
    let mut tail = [0u8; 8];
    rd.r.read_exact(&mut tail).map_err(|_| rd.corrupt("truncated (no checksum); the file is incomplete"))?;
    if u64::from_le_bytes(tail) != computed {
        return Err(rd.corrupt("checksum mismatch: the file is corrupted"));
    }
    if rd.r.read(&mut [0u8; 1]).unwrap_or(0) != 0 {
        return Err(rd.corrupt("trailing bytes after the checksum"));
    }
    let mut sim = Simulation::assemble(scene, model, p, sources);
    let width = sim.gauges.columns(D).len();
    if gauge_rows.len() % width != 0 || (gauge_rows.len() / width) as u64 != next {
        return Err(rd.corrupt("section `gauges.rows`: not one row of the scene's gauges per sample taken"));
    }
    (sim.gauges.next, sim.gauges.rows) = (next, gauge_rows);
    let e = &mut sim.ejection;
    (e.max_speed, e.max_speed_time, e.first_time) = (ejection_max[0], ejection_max[1], ejection_max[2]);
    e.max_speed_id = ejection_max_id;
    e.ejected = ejected.into_iter().collect();
    sim.time = clock[0];
    sim.dt = clock[1];
    sim.n_steps = counters[0];
    Ok(sim)
}

/// Load a checkpoint written by [`save`]: the simulation (2-D or 3-D) and the caller's `extra`.
pub fn load(path: &Path) -> Result<(AnySimulation, serde_json::Value)> {
    let (header, mut r, sum) = open(path)?;
    let mut rd = Reader { r: &mut r, sum, origin: path.display().to_string() };
    let sim = match header["dim"].as_u64() {
        Some(2) => AnySimulation::D2(restore::<2>(&header, &mut rd)?),
        Some(3) => AnySimulation::D3(restore::<3>(&header, &mut rd)?),
        d => return Err(rd.corrupt(format!("dimension {d:?} in the header, expected 2 or 3"))),
    };
    Ok((sim, header["extra"].clone()))
}

/// [`load`] for a caller that knows the dimension; a checkpoint of another one is refused.
pub fn load_as<const D: usize>(path: &Path) -> Result<(Simulation<D>, serde_json::Value)> {
    let (header, mut r, sum) = open(path)?;
    let mut rd = Reader { r: &mut r, sum, origin: path.display().to_string() };
    if header["dim"].as_u64() != Some(D as u64) {
        return Err(rd.corrupt(format!("dimension {} in the header, expected {D}", header["dim"])));
    }
    Ok((restore::<D>(&header, &mut rd)?, header["extra"].clone()))
}
