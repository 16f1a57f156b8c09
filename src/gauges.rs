//! Gauges: point probes (pressure, density, velocity), free-surface elevation and wall
//! pressure, sampled on a fixed clock or at every step without changing the time-step sequence.
//!
//! On a clock, sample k is taken at t_k = k · interval. A step from t to t + Δt that passes
//! sample times evaluates the gauges on the states at both ends and interpolates each value
//! linearly in time; the step itself is never shortened. With `interval = 0` the first sample
//! is the state at the start and every step adds one at its end. The samples live in the
//! simulation (and its checkpoints), so a resumed run's gauges.csv is the unstopped run's.
//!
//! Every evaluation visits all particles once per gauge (a brute-force search, parallel,
//! done at most twice per sample) and sums the contributions in particle-id order, so the
//! values do not depend on the particles' storage order or the thread count.

use crate::error::{Error, Result};
use crate::kernel::{CubicSpline, Kernel, KernelKind, WendlandC2};
use crate::math::Vector;
use crate::model::Model;
use crate::particles::{Kind, Particles};
use crate::scene::{GaugeKind, GaugeSpec, Scene, MAX_GAUGE_SAMPLES};
use crate::symmetry::Planes;
use rayon::prelude::*;

/// A point gauge is dry (NaN) below this fraction of a full support, Σ V_j W_j, by default.
pub const DRY_FRACTION: f64 = 0.1;
/// The free surface seen by an elevation gauge: where the fluid fills half the support.
pub const SURFACE_FRACTION: f64 = 0.5;

/// The gauges of a scene and the samples taken so far.
#[derive(Clone, Debug, Default)]
pub struct Gauges {
    pub specs: Vec<GaugeSpec>,
    /// Seconds between samples.
    pub interval: f64,
    /// Index of the next sample time.
    pub next: u64,
    /// Samples, row by row: time, then each gauge's values in [`Gauges::columns`] order.
    pub rows: Vec<f64>,
    /// "Up" for elevation gauges: axis and sign.
    pub up: (usize, f64),
}

impl Gauges {
    pub fn new(scene: &Scene) -> Self {
        Gauges {
            specs: scene.gauges.clone(),
            interval: scene.gauge_interval(),
            next: 0,
            rows: Vec::new(),
            up: scene.up_axis().unwrap_or((scene.dim - 1, 1.0)),
        }
    }

    pub fn is_empty(&self) -> bool {
        self.specs.is_empty()
    }

    /// The columns of gauges.csv: `time`, then `NAME.QUANTITY` for every gauge.
    pub fn columns(&self, dim: usize) -> Vec<String> {
        let mut c = vec!["time".to_string()];
        for g in &self.specs {
            for q in quantities(g.kind, dim) {
                c.push(format!("{}.{q}", g.name));
            }
        }
        c
    }

    pub fn n_samples(&self, dim: usize) -> usize {
        self.rows.len() / self.columns(dim).len()
    }

    /// Whether the gauges sample every step (`interval = 0`) rather than on a clock.
    pub fn every_step(&self) -> bool {
        self.interval == 0.0
    }

    fn sample_time(&self, k: u64) -> f64 {
        k as f64 * self.interval
    }

    /// Whether a step that ends at `t_new` takes a sample: every step with `interval = 0`,
    /// else when it passes a sample time not yet taken.
    pub fn due(&self, t_new: f64) -> bool {
        !self.is_empty() && (self.every_step() || self.sample_time(self.next) <= t_new + 1e-9 * self.interval)
    }

    /// Whether a due step needs the values at its start: on a clock, to interpolate; every
    /// step, only for the first sample (the state at the run's start).
    pub fn needs_start(&self) -> bool {
        !self.every_step() || self.next == 0
    }

    /// Record the samples of a step from t0 to t1: on a clock, every sample time in (t0, t1]
    /// (and t0 itself for the first sample), linearly interpolated between `pre` (the values
    /// at t0) and `post` (at t1); every step, t1's values (and t0's for the first sample).
    /// `pre` is needed where [`Gauges::needs_start`] says so. An every-step run that reaches
    /// [`MAX_GAUGE_SAMPLES`] samples is stopped with an error.
    pub fn record(&mut self, t0: f64, pre: Option<&[f64]>, t1: f64, post: &[f64]) -> Result<()> {
        let pre = || pre.expect("the values at the step's start, as `needs_start` asks");
        if self.every_step() {
            if self.next == 0 {
                self.rows.push(t0);
                self.rows.extend_from_slice(pre());
                self.next += 1;
            }
            if self.next as f64 >= MAX_GAUGE_SAMPLES {
                return Err(Error::input(
                    self.interval_field(),
                    format!(
                        "the every-step gauges reached {MAX_GAUGE_SAMPLES:e} samples at t = {t1:e} s, the most kept in memory; expected an interval of at least time.t_end / {MAX_GAUGE_SAMPLES:e} s, or a shorter run"
                    ),
                ));
            }
            self.rows.push(t1);
            self.rows.extend_from_slice(post);
            self.next += 1;
            return Ok(());
        }
        while self.due(t1) {
            let t = self.sample_time(self.next);
            let w = if t1 > t0 { ((t - t0) / (t1 - t0)).clamp(0.0, 1.0) } else { 1.0 };
            self.rows.push(t);
            for (a, b) in pre().iter().zip(post) {
                // Exact at the ends, so a sample that falls on a step is that step's value.
                self.rows.push(if w == 0.0 {
                    *a
                } else if w == 1.0 {
                    *b
                } else {
                    a + w * (b - a)
                });
            }
            self.next += 1;
        }
        Ok(())
    }

    /// The key the clock comes from: the first gauge that states an interval.
    fn interval_field(&self) -> String {
        match self.specs.iter().position(|g| g.interval.is_some()) {
            Some(i) => format!("gauge.{i}.interval"),
            None => "time.output_interval".to_string(),
        }
    }

    /// The checks that need the particles, made when a simulation is built: a point or
    /// elevation gauge must not lie inside a wall (see [`inside_wall`]), a wall gauge must have
    /// a wall particle within its kernel support, and every-step gauges must not be expected
    /// to take more than [`MAX_GAUGE_SAMPLES`] samples (time.t_end / `dt`, the first Δt).
    #[allow(clippy::too_many_arguments)]
    pub fn check<const D: usize>(
        &self,
        model: &Model,
        periodic: &[Option<f64>; D],
        planes: &Planes<D>,
        p: &Particles<D>,
        dx: f64,
        t_end: f64,
        dt: f64,
    ) -> Result<()> {
        let space = Space { periodic, planes };
        let support = 2.0 * model.h;
        for (i, g) in self.specs.iter().enumerate() {
            let at = Vector::<D>::from_fn(|a, _| g.position[a]);
            match g.kind {
                GaugeKind::Point | GaugeKind::Elevation if inside_wall(&space, p, &at, dx) => {
                    return Err(Error::input(
                        format!("gauge.{i}.position"),
                        format!(
                            "{:?} lies inside a wall (at least Δx/2 = {:e} m deep in the wall particles' cells), where no fluid comes; expected a point in the fluid's region or on a wall's face (kind = \"wall\" reads the pressure on the face)",
                            g.position,
                            0.5 * dx
                        ),
                    ));
                }
                GaugeKind::Wall if !near_wall(&space, p, &at, support) => {
                    return Err(Error::input(
                        format!("gauge.{i}.position"),
                        format!(
                            "no wall particle lies within the kernel support (2h = {support:e} m) of {:?}; expected a point on a wall's face",
                            g.position
                        ),
                    ));
                }
                _ => {}
            }
        }
        if self.every_step() && !self.is_empty() && t_end / dt > MAX_GAUGE_SAMPLES {
            return Err(Error::input(
                self.interval_field(),
                format!(
                    "every-step gauges would take about {:.3e} samples (time.t_end / the first Δt = {t_end:e} / {dt:e} s); expected at most {MAX_GAUGE_SAMPLES:e}: an interval of at least t_end / {MAX_GAUGE_SAMPLES:e} s, or a shorter t_end",
                    t_end / dt
                ),
            ));
        }
        Ok(())
    }

    /// Every gauge's values on the current state, in column order (time excluded).
    /// With symmetry `planes`, the particles' mirror images count too.
    pub fn evaluate<const D: usize>(
        &self,
        model: &Model,
        periodic: &[Option<f64>; D],
        planes: &Planes<D>,
        p: &Particles<D>,
    ) -> Vec<f64> {
        let space = Space { periodic, planes };
        match model.kernel {
            KernelKind::Cubic => self.evaluate_with(CubicSpline::new(model.h, D), model, &space, p),
            KernelKind::Wendland2 => self.evaluate_with(WendlandC2::new(model.h, D), model, &space, p),
        }
    }

    fn evaluate_with<K: Kernel, const D: usize>(
        &self,
        kernel: K,
        model: &Model,
        space: &Space<D>,
        p: &Particles<D>,
    ) -> Vec<f64> {
        let mut out = Vec::new();
        for g in &self.specs {
            let at = Vector::<D>::from_fn(|a, _| g.position[a]);
            match g.kind {
                GaugeKind::Point => {
                    point(kernel, model, space, p, &at, g.dry_fraction.unwrap_or(DRY_FRACTION), &mut out)
                }
                GaugeKind::Elevation => out.push(elevation(kernel, model, space, p, &at, self.up)),
                GaugeKind::Wall => out.push(wall(kernel, model, space, p, &at)),
            }
        }
        out
    }
}

/// The quantities of a gauge kind, in column order.
pub fn quantities(kind: GaugeKind, dim: usize) -> Vec<&'static str> {
    match kind {
        GaugeKind::Point => {
            let mut q = vec!["pressure", "density", "velocity_x", "velocity_y"];
            if dim == 3 {
                q.push("velocity_z");
            }
            q
        }
        GaugeKind::Elevation => vec!["elevation"],
        GaugeKind::Wall => vec!["pressure"],
    }
}

/// The geometry gauges see: periodic axes (their period given) and symmetry planes.
struct Space<'a, const D: usize> {
    periodic: &'a [Option<f64>; D],
    planes: &'a Planes<D>,
}

impl<const D: usize> Space<'_, D> {
    /// Plane masks of a particle's images (0: the particle itself).
    fn images(&self) -> std::ops::Range<u8> {
        0..self.planes.copies() as u8
    }
}

/// x − y with the minimum image on periodic axes.
#[inline]
fn separation<const D: usize>(x: &Vector<D>, y: &Vector<D>, space: &Space<D>) -> Vector<D> {
    let mut d = x - y;
    for a in 0..D {
        if let Some(len) = space.periodic[a] {
            d[a] -= len * (d[a] / len).round();
        }
    }
    d
}

/// The particles of `kind` and their mirror images within the support of `at`, as (id, image
/// mask, index, V_j W_j), in (id, mask) order.
fn weights<K: Kernel, const D: usize>(
    kernel: K,
    space: &Space<D>,
    p: &Particles<D>,
    at: &Vector<D>,
    kind: Kind,
) -> Vec<(u64, u8, usize, f64)> {
    let support2 = kernel.support() * kernel.support();
    let mut w: Vec<(u64, u8, usize, f64)> = (0..p.len())
        .into_par_iter()
        .flat_map_iter(|j| {
            space.images().filter_map(move |m| {
                if p.kind[j] != kind {
                    return None;
                }
                let r2 = separation(at, &space.planes.mirror_point(m, &p.x[j]), space).norm_squared();
                (r2 < support2).then(|| (p.id[j], m, j, p.m[j] / p.rho[j] * kernel.w(r2.sqrt())))
            })
        })
        .collect();
    w.sort_unstable_by_key(|c| (c.0, c.1));
    w
}

/// Pressure (from each particle's density by the EOS), density and velocity at `at`,
/// Shepard-normalised: Σ V_j W_j f_j / Σ V_j W_j over fluid particles; NaN when dry.
fn point<K: Kernel, const D: usize>(
    kernel: K,
    model: &Model,
    space: &Space<D>,
    p: &Particles<D>,
    at: &Vector<D>,
    dry: f64,
    out: &mut Vec<f64>,
) {
    let w = weights(kernel, space, p, at, Kind::Fluid);
    let sum: f64 = w.iter().map(|c| c.3).sum();
    if sum < dry {
        out.extend(std::iter::repeat_n(f64::NAN, 2 + D));
        return;
    }
    let mean = |f: &dyn Fn(u8, usize) -> f64| w.iter().map(|&(_, m, j, wj)| wj * f(m, j)).sum::<f64>() / sum;
    out.push(mean(&|_, j| model.eos.pressure(p.rho[j])));
    out.push(mean(&|_, j| p.rho[j]));
    for a in 0..D {
        out.push(mean(&|m, j| space.planes.mirror_vector(m, &p.v[j])[a]));
    }
}

/// The highest point of the vertical line through `at` where the fluid fills
/// [`SURFACE_FRACTION`] of the support (Σ V_j W_j), found by a downward march of dx/4 and
/// bisection; NaN when the line holds no fluid.
fn elevation<K: Kernel, const D: usize>(
    kernel: K,
    model: &Model,
    space: &Space<D>,
    p: &Particles<D>,
    at: &Vector<D>,
    (up, sign): (usize, f64),
) -> f64 {
    let support = kernel.support();
    // The particles and images within the support of the line: (id, mask, height along up,
    // squared distance across, volume).
    let mut near: Vec<(u64, u8, f64, f64, f64)> = (0..p.len())
        .into_par_iter()
        .flat_map_iter(|j| {
            space.images().filter_map(move |m| {
                if p.kind[j] != Kind::Fluid {
                    return None;
                }
                let xj = space.planes.mirror_point(m, &p.x[j]);
                let mut d = separation(at, &xj, space);
                d[up] = 0.0;
                let across2 = d.norm_squared();
                (across2 < support * support).then(|| (p.id[j], m, sign * xj[up], across2, p.m[j] / p.rho[j]))
            })
        })
        .collect();
    if near.is_empty() {
        return f64::NAN;
    }
    near.sort_unstable_by_key(|c| (c.0, c.1));
    let fill = |u: f64| -> f64 {
        near.iter().map(|&(_, _, uj, across2, vol)| vol * kernel.w((across2 + (u - uj) * (u - uj)).sqrt())).sum()
    };
    let lowest = near.iter().map(|c| c.2).fold(f64::INFINITY, f64::min) - support;
    let mut above = near.iter().map(|c| c.2).fold(f64::NEG_INFINITY, f64::max) + support;
    let step = 0.25 * model.dx;
    let mut below = above - step;
    while fill(below) < SURFACE_FRACTION {
        if below < lowest {
            return f64::NAN;
        }
        above = below;
        below -= step;
    }
    for _ in 0..40 {
        let mid = 0.5 * (above + below);
        if fill(mid) < SURFACE_FRACTION {
            above = mid;
        } else {
            below = mid;
        }
    }
    sign * 0.5 * (above + below)
}

/// Whether `at` lies at least Δx/2 deep in the walls: the 2^D corners of the cube of side Δx
/// centred on it (shrunk by 1e-6 Δx) each lie in the Δx cell of a wall particle or image. A
/// point on a face, or up to Δx/2 beyond the lattice's face (a box side that is not a whole
/// number of spacings is rounded to one), is not inside.
fn inside_wall<const D: usize>(space: &Space<D>, p: &Particles<D>, at: &Vector<D>, dx: f64) -> bool {
    let corners = 1u32 << D;
    let half = 0.5 * dx * (1.0 - 1e-6);
    let corner = |k: u32| Vector::<D>::from_fn(|a, _| at[a] + if k >> a & 1 == 1 { half } else { -half });
    // Which corners each wall particle's cell holds, OR-ed: the same whatever the order.
    let covered = (0..p.len())
        .into_par_iter()
        .filter(|&j| p.kind[j] == Kind::Wall)
        .map(|j| {
            let mut bits = 0u32;
            for m in space.images() {
                let xj = space.planes.mirror_point(m, &p.x[j]);
                for k in 0..corners {
                    if separation(&corner(k), &xj, space).amax() <= 0.5 * dx {
                        bits |= 1 << k;
                    }
                }
            }
            bits
        })
        .reduce(|| 0, |a, b| a | b);
    covered == (1u32 << corners) - 1
}

/// Whether a wall particle or image lies within `support` of `at`.
fn near_wall<const D: usize>(space: &Space<D>, p: &Particles<D>, at: &Vector<D>, support: f64) -> bool {
    (0..p.len()).into_par_iter().any(|j| {
        p.kind[j] == Kind::Wall
            && space.images().any(|m| {
                separation(at, &space.planes.mirror_point(m, &p.x[j]), space).norm_squared() < support * support
            })
    })
}

/// The pressure on a wall face at `at`: Σ V_j W_j p̂_j / Σ V_j W_j over the wall particles
/// and images within the support, V_j = m_j/ρ_j, where p̂_j = p_j + ρ_j g·(x_at − x_j) is the
/// pressure wall particle j carries (Adami's extrapolation from the fluid at the last
/// evaluation) moved to the point by the body-force term of that extrapolation, so that the
/// wall's deeper layers do not read the hydrostatic pressure below the face; a particle that
/// carries 0 (no fluid near it, or clamped) counts as 0. NaN with no wall particle in the
/// support.
fn wall<K: Kernel, const D: usize>(
    kernel: K,
    model: &Model,
    space: &Space<D>,
    p: &Particles<D>,
    at: &Vector<D>,
) -> f64 {
    let g = Vector::<D>::from_iterator(model.gravity.iter().copied());
    let w = weights(kernel, space, p, at, Kind::Wall);
    let sum: f64 = w.iter().map(|c| c.3).sum();
    if sum == 0.0 {
        return f64::NAN;
    }
    let moved = |m: u8, j: usize| {
        // A wall particle without fluid in its support carries 0 (also where clamped).
        if p.p[j] == 0.0 {
            0.0
        } else {
            p.p[j] + p.rho[j] * g.dot(&separation(at, &space.planes.mirror_point(m, &p.x[j]), space))
        }
    };
    w.iter().map(|&(_, m, j, wj)| wj * moved(m, j)).sum::<f64>() / sum
}
