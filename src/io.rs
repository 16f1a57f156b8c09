//! Output: VTU particle frames, a ParaView `.pvd` time series, `summary.json`. Every file is
//! written to a temporary name in the same folder and renamed, so a reader never sees a
//! half-written file under a valid name.

use crate::error::{Error, Result};
use crate::gauges::Gauges;
use crate::scene::GaugeKind;
use crate::sim::Simulation;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Write `bytes` to `path` atomically (temporary file + rename).
pub fn atomic_write(path: &Path, bytes: &[u8]) -> Result<()> {
    atomic_write_with(path, |w| w.write_all(bytes))
}

/// Stream a file to `path` atomically: `fill` writes into a temporary file in the same folder,
/// which is synced and renamed over `path` only when everything succeeded. On any failure (a
/// full disk, a read-only folder, an error from `fill`) the temporary file is removed and
/// whatever `path` held before is left untouched.
pub fn atomic_write_with(path: &Path, fill: impl FnOnce(&mut dyn std::io::Write) -> std::io::Result<()>) -> Result<()> {
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("out");
    let tmp = dir.join(format!(".{name}.tmp-{}", std::process::id()));
    let result = (|| {
        let f = std::fs::File::create(&tmp)?;
        let mut w = std::io::BufWriter::with_capacity(1 << 20, f);
        fill(&mut w)?;
        let f = w.into_inner().map_err(|e| e.into_error())?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    result.map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        Error::io(path.display(), e)
    })
}

const B64: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

fn base64(data: &[u8], out: &mut String) {
    for chunk in data.chunks(3) {
        let b = [chunk[0], *chunk.get(1).unwrap_or(&0), *chunk.get(2).unwrap_or(&0)];
        let n = (b[0] as u32) << 16 | (b[1] as u32) << 8 | b[2] as u32;
        out.push(B64[(n >> 18) as usize & 63] as char);
        out.push(B64[(n >> 12) as usize & 63] as char);
        out.push(if chunk.len() > 1 { B64[(n >> 6) as usize & 63] as char } else { '=' });
        out.push(if chunk.len() > 2 { B64[n as usize & 63] as char } else { '=' });
    }
}

/// One VTK binary data block: a UInt64 byte count, then the little-endian values, base64.
/// Scalars carry no NumberOfComponents (VTK's default is 1), so readers such as meshio give
/// them as 1-D arrays, as they did from the files python/sphjet wrote through meshio.
fn data_array(out: &mut String, name: &str, ty: &str, comps: usize, bytes: &[u8]) {
    let _ = write!(out, "<DataArray type=\"{ty}\" Name=\"{name}\"");
    if comps > 1 {
        let _ = write!(out, " NumberOfComponents=\"{comps}\"");
    }
    out.push_str(" format=\"binary\">");
    let mut block = Vec::with_capacity(8 + bytes.len());
    block.extend_from_slice(&(bytes.len() as u64).to_le_bytes());
    block.extend_from_slice(bytes);
    base64(&block, out);
    out.push_str("</DataArray>\n");
}

fn f64_bytes(v: impl Iterator<Item = f64>) -> Vec<u8> {
    v.flat_map(|x| x.to_le_bytes()).collect()
}

/// The particles as a VTK UnstructuredGrid of vertices: points (3-D, z = 0 in 2-D) and point
/// data velocity, density, pressure, mass, kind (0 fluid, 1 wall, 2 nozzle buffer), id,
/// origin (1 + nozzle index, 0 for none) and flags (bit 0: post-impingement).
pub fn vtu_string<const D: usize>(sim: &Simulation<D>) -> String {
    let p = &sim.particles;
    let n = p.len();
    let pad3 = |v: &crate::math::Vector<D>| {
        let v = *v;
        (0..3).map(move |a| if a < D { v[a] } else { 0.0 })
    };
    let mut s = String::with_capacity(n * 120 + 1024);
    s.push_str("<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n<UnstructuredGrid>\n");
    let _ = writeln!(s, "<FieldData><DataArray type=\"Float64\" Name=\"TimeValue\" NumberOfTuples=\"1\" format=\"ascii\">{:e}</DataArray></FieldData>", sim.time);
    let _ = writeln!(s, "<Piece NumberOfPoints=\"{n}\" NumberOfCells=\"{n}\">");
    s.push_str("<Points>\n");
    data_array(&mut s, "Points", "Float64", 3, &f64_bytes(p.x.iter().flat_map(pad3)));
    s.push_str("</Points>\n<Cells>\n");
    data_array(&mut s, "connectivity", "Int64", 1, &(0..n as i64).flat_map(|i| i.to_le_bytes()).collect::<Vec<_>>());
    data_array(&mut s, "offsets", "Int64", 1, &(1..=n as i64).flat_map(|i| i.to_le_bytes()).collect::<Vec<_>>());
    data_array(&mut s, "types", "UInt8", 1, &vec![1u8; n]);
    s.push_str("</Cells>\n<PointData>\n");
    data_array(&mut s, "velocity", "Float64", 3, &f64_bytes(p.v.iter().flat_map(pad3)));
    data_array(&mut s, "density", "Float64", 1, &f64_bytes(p.rho.iter().copied()));
    data_array(&mut s, "pressure", "Float64", 1, &f64_bytes(p.p.iter().copied()));
    data_array(&mut s, "mass", "Float64", 1, &f64_bytes(p.m.iter().copied()));
    data_array(&mut s, "kind", "Int32", 1, &p.kind.iter().flat_map(|&k| (k as i32).to_le_bytes()).collect::<Vec<_>>());
    data_array(&mut s, "id", "Int64", 1, &p.id.iter().flat_map(|&k| (k as i64).to_le_bytes()).collect::<Vec<_>>());
    data_array(
        &mut s,
        "origin",
        "Int32",
        1,
        &p.origin.iter().flat_map(|&k| (k as i32).to_le_bytes()).collect::<Vec<_>>(),
    );
    data_array(
        &mut s,
        "flags",
        "Int32",
        1,
        &p.flags.iter().flat_map(|&k| (k as i32).to_le_bytes()).collect::<Vec<_>>(),
    );
    s.push_str("</PointData>\n</Piece>\n</UnstructuredGrid>\n</VTKFile>\n");
    s
}

pub fn write_vtu<const D: usize>(path: &Path, sim: &Simulation<D>) -> Result<()> {
    atomic_write(path, vtu_string(sim).as_bytes())
}

/// Temporary files of `atomic_write_with` left by a process that was killed mid-write.
fn remove_stale_temporaries(dir: &Path) {
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    for e in entries.flatten() {
        let name = e.file_name();
        let name = name.to_string_lossy();
        if name.starts_with('.') && name.contains(".tmp-") {
            let _ = std::fs::remove_file(e.path());
        }
    }
}

/// A run's output folder: frames/*.vtu at every output interval, run.pvd kept current.
pub struct Output {
    pub dir: PathBuf,
    pub interval: f64,
    next: f64,
    frames: Vec<(f64, String)>,
}

impl Output {
    /// Create (or reuse) `dir` and `dir/frames`, checking it is writable.
    pub fn create(dir: &Path, interval: f64) -> Result<Self> {
        std::fs::create_dir_all(dir.join("frames")).map_err(|e| Error::io(dir.display(), e))?;
        let probe = dir.join(".sphjet-write-test");
        std::fs::write(&probe, b"")
            .map_err(|e| Error::io(dir.display(), format!("output folder is not writable: {e}")))?;
        let _ = std::fs::remove_file(probe);
        remove_stale_temporaries(dir);
        remove_stale_temporaries(&dir.join("frames"));
        Ok(Self { dir: dir.to_path_buf(), interval, next: 0.0, frames: Vec::new() })
    }

    /// Write a frame if the simulation has reached the next output time (always for `force`).
    pub fn maybe_write<const D: usize>(&mut self, sim: &Simulation<D>, force: bool) -> Result<bool> {
        let due = sim.time >= self.next * (1.0 - 1e-9) - 1e-300;
        if !due && !force {
            return Ok(false);
        }
        if self.frames.last().is_some_and(|(t, _)| *t == sim.time) {
            return Ok(false);
        }
        let name = format!("frames/frame_{:05}.vtu", self.frames.len());
        write_vtu(&self.dir.join(&name), sim)?;
        self.frames.push((sim.time, name));
        while self.next <= sim.time * (1.0 + 1e-9) {
            self.next += self.interval;
        }
        self.write_pvd()?;
        Ok(true)
    }

    pub fn n_frames(&self) -> usize {
        self.frames.len()
    }

    /// What a resumed run needs to continue this folder's frame series (kept in checkpoints).
    pub fn state(&self) -> serde_json::Value {
        serde_json::json!({ "interval": self.interval, "next": self.next, "frames": self.frames })
    }

    /// Reopen `dir` to continue the series described by `state` (from [`Output::state`]).
    pub fn resume(dir: &Path, state: &serde_json::Value) -> Result<Self> {
        let bad = || {
            Error::input("checkpoint", format!("{}: the output state in the checkpoint is unreadable", dir.display()))
        };
        let interval = state["interval"].as_f64().ok_or_else(bad)?;
        let next = state["next"].as_f64().ok_or_else(bad)?;
        let frames: Vec<(f64, String)> = serde_json::from_value(state["frames"].clone()).map_err(|_| bad())?;
        let mut out = Self::create(dir, interval)?;
        out.next = next;
        out.frames = frames;
        Ok(out)
    }

    fn write_pvd(&self) -> Result<()> {
        let mut s = String::from("<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n<Collection>\n");
        for (t, f) in &self.frames {
            let _ = writeln!(s, "  <DataSet timestep=\"{t:e}\" group=\"\" part=\"0\" file=\"{f}\"/>");
        }
        s.push_str("</Collection>\n</VTKFile>\n");
        atomic_write(&self.dir.join("run.pvd"), s.as_bytes())
    }
}

/// Columns of `crossings.npy`, one row per outward probe crossing.
pub const CROSSING_COLUMNS: [&str; 10] = ["time", "radius", "x", "y", "z", "vx", "vy", "vz", "mass", "origin"];

/// The probe crossings as rows of `CROSSING_COLUMNS`.
pub fn crossing_rows(c: &[crate::sources::Crossing]) -> Vec<f64> {
    c.iter()
        .flat_map(|c| [c.time, c.radius, c.x[0], c.x[1], c.x[2], c.v[0], c.v[1], c.v[2], c.mass, c.origin as f64])
        .collect()
}

/// A 2-D float64 array in NumPy's `.npy` format (version 1.0), written atomically.
pub fn write_npy(path: &Path, data: &[f64], cols: usize) -> Result<()> {
    let rows = data.len().checked_div(cols).unwrap_or(0);
    let mut header = format!("{{'descr': '<f8', 'fortran_order': False, 'shape': ({rows}, {cols}), }}");
    // Magic (6) + version (2) + length (2) + header + '\n' must be a multiple of 64.
    while (10 + header.len() + 1) % 64 != 0 {
        header.push(' ');
    }
    header.push('\n');
    let mut bytes = Vec::with_capacity(10 + header.len() + 8 * data.len());
    bytes.extend_from_slice(b"\x93NUMPY\x01\x00");
    bytes.extend_from_slice(&(header.len() as u16).to_le_bytes());
    bytes.extend_from_slice(header.as_bytes());
    for v in data {
        bytes.extend_from_slice(&v.to_le_bytes());
    }
    atomic_write(path, &bytes)
}

/// gauges.csv (a header of [`Gauges::columns`], a row per sample; NaN where dry) and
/// gauges.json (each gauge's name, kind, position, columns; the clock and thresholds), each
/// written atomically.
pub fn write_gauges(g: &Gauges, dir: &Path, dim: usize) -> Result<()> {
    let columns = g.columns(dim);
    let mut csv = columns.join(",");
    csv.push('\n');
    for row in g.rows.chunks_exact(columns.len()) {
        let cells: Vec<String> = row.iter().map(|v| format!("{v:e}")).collect();
        csv.push_str(&cells.join(","));
        csv.push('\n');
    }
    atomic_write(&dir.join("gauges.csv"), csv.as_bytes())?;
    let gauges: Vec<serde_json::Value> = g
        .specs
        .iter()
        .map(|g| {
            let mut entry = serde_json::json!({
                "name": g.name,
                "kind": match g.kind { GaugeKind::Point => "point", GaugeKind::Elevation => "elevation", GaugeKind::Wall => "wall" },
                "position": g.position,
                "columns": crate::gauges::quantities(g.kind, dim).iter().map(|q| format!("{}.{q}", g.name)).collect::<Vec<_>>(),
            });
            // Only point gauges have a dry threshold: the resolved value, never null.
            if g.kind == GaugeKind::Point {
                entry["dry_fraction"] = g.dry_fraction.unwrap_or(crate::gauges::DRY_FRACTION).into();
            }
            entry
        })
        .collect();
    let axis = ["x", "y", "z"][g.up.0];
    let meta = serde_json::json!({
        "interval": g.interval,
        "every_step": g.every_step(),
        "samples": g.rows.len() / columns.len(),
        "columns": columns,
        "up": format!("{}{axis}", if g.up.1 > 0.0 { "+" } else { "-" }),
        "surface_fraction": crate::gauges::SURFACE_FRACTION,
        "gauges": gauges,
        "method": "point: Shepard-normalised kernel average of the fluid particles (pressure by the EOS from each particle's density); wall: the same average of the pressure the wall particles carry (Adami's extrapolation); samples interpolated linearly in time between the two steps around each sample time, or taken at every step's end when interval = 0",
    });
    let text = serde_json::to_string_pretty(&meta).map_err(|e| Error::io("gauges.json", e))?;
    atomic_write(&dir.join("gauges.json"), text.as_bytes())
}
