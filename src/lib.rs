//! sphjet: weakly compressible SPH (WCSPH) for free-surface liquid flow, after Han, Qiang &
//! Liu (2013): cubic-spline or Wendland kernels, continuity density, Tait EOS with
//! P0 = K ρ0 v_ref²/γ, Morris laminar viscosity, Monaghan artificial stress and viscosity,
//! XSPH, Newtonian and power-law fluids, Adami walls, periodic axes.
//!
//! Data flow: [`scene::Scene`] (TOML) → [`sim::Simulation`] (particles, grid, model) → step
//! (see `sim`) → [`io`] frames. The Python bindings live in `python` (feature `python`).

pub mod builder;
pub mod checkpoint;
pub mod cli;
pub mod disorder;
pub mod ejection;
pub mod eos;
pub mod error;
pub mod gauges;
pub mod grid;
pub mod io;
pub mod kernel;
pub mod lattice;
pub mod math;
pub mod model;
pub mod pairs;
pub mod particles;
pub mod physics;
pub mod run;
pub mod scene;
mod shared;
pub mod sim;
pub mod sources;
pub mod surface_tension;
pub mod symmetry;
pub mod terms;

#[cfg(feature = "python")]
mod python;

pub use error::{Error, Result};
pub use scene::Scene;
pub use sim::{Diagnostics, Simulation};

/// Bytes a particle costs in memory, all arrays and grid buffers together (an upper estimate
/// used to refuse scenes that cannot fit before anything is allocated).
pub const BYTES_PER_PARTICLE_ESTIMATE: usize = 1024;

/// The most particles this machine's memory allows (half of physical memory).
pub fn memory_limit_particles(_dim: usize) -> f64 {
    let total = physical_memory_bytes().unwrap_or(8 << 30) as f64;
    0.5 * total / BYTES_PER_PARTICLE_ESTIMATE as f64
}

fn physical_memory_bytes() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemTotal:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// Either dimension behind one type, for the CLI and Python.
pub enum AnySimulation {
    D2(Simulation<2>),
    D3(Simulation<3>),
}

/// `with_sim!(any, s => expr)` runs `expr` with `s` the concrete `Simulation<D>`.
#[macro_export]
macro_rules! with_sim {
    ($any:expr, $s:ident => $body:expr) => {
        match $any {
            $crate::AnySimulation::D2($s) => $body,
            $crate::AnySimulation::D3($s) => $body,
        }
    };
}

impl AnySimulation {
    pub fn new(scene: Scene) -> Result<Self> {
        match scene.dim {
            2 => Ok(AnySimulation::D2(Simulation::new(scene)?)),
            3 => Ok(AnySimulation::D3(Simulation::new(scene)?)),
            d => Err(Error::input("dim", format!("expected 2 or 3, got {d}"))),
        }
    }
    pub fn scene(&self) -> &Scene {
        with_sim!(self, s => &s.scene)
    }
    pub fn dim(&self) -> usize {
        self.scene().dim
    }
}
