//! Inflow nozzles, outflow removal and the mass bookkeeping, plus the sheet flux probes.
//!
//! A nozzle is a lattice of columns over its cross-section; each column holds `layers` buffer
//! particles (`Kind::Inlet`) upstream of the exit plane, moving at the column's speed with ρ0 and
//! zero pressure (a free jet's pressure), so the fluid downstream sees a continuous neighbour
//! field. When a buffer particle crosses the exit plane it becomes fluid and a new one is laid
//! `layers·dx` behind it: each column releases one particle per dx of travel, whatever Δt.
//! Particle masses are set so the nozzle delivers exactly ρ0 V π d²/4 (3-D) or ρ0 V d (2-D).

use crate::error::{Error, Result};
use crate::math::Vector;
use crate::particles::{Kind, Particles, POST_IMPINGEMENT};
use crate::scene::{OutflowShape, Profile, Scene};
use crate::symmetry::Planes;
use serde::Serialize;
use std::f64::consts::PI;

/// One nozzle, resolved.
#[derive(Clone, Debug)]
pub struct Nozzle<const D: usize> {
    pub centre: Vector<D>,
    pub dir: Vector<D>,
    pub diameter: f64,
    pub speed: f64,
    pub layers: usize,
    /// Particle mass of this nozzle's fluid.
    pub mass: f64,
    /// (lateral offset, speed) of each column.
    pub columns: Vec<(Vector<D>, f64)>,
    /// Particles released so far.
    pub released: u64,
    /// Lattice spacing along the axis (dx).
    pub mass_spacing: f64,
    /// The whole nozzle's mass flux, ρ0 V A: with symmetry planes `columns` holds only the
    /// columns on the simulated side (none for a nozzle beyond a plane, a kept one's mirror).
    pub full_mass_flux: f64,
}

impl<const D: usize> Nozzle<D> {
    /// The mass flux its simulated columns deliver by construction (kg/s, or kg/(s·m) in 2-D).
    pub fn mass_flux(&self) -> f64 {
        // From +0 (an empty iterator's sum is −0).
        self.columns.iter().fold(0.0, |s, (_, v)| s + self.mass * v) / self.mass_spacing
    }
}

#[derive(Clone, Debug)]
enum Region<const D: usize> {
    Sphere { centre: Vector<D>, r2: f64 },
    Box { min: Vector<D>, max: Vector<D> },
}

impl<const D: usize> Region<D> {
    fn contains(&self, x: &Vector<D>) -> bool {
        match self {
            Region::Sphere { centre, r2 } => (x - centre).norm_squared() <= *r2,
            Region::Box { min, max } => (0..D).all(|a| x[a] >= min[a] && x[a] <= max[a]),
        }
    }
}

/// One outward crossing of a probe sphere.
#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
pub struct Crossing {
    pub time: f64,
    pub radius: f64,
    pub x: [f64; 3],
    pub v: [f64; 3],
    pub mass: f64,
    /// 1 + index of the nozzle the particle came from.
    pub origin: u16,
}

/// Mass bookkeeping: fluid mass held = initial + in − out, particle for particle.
#[derive(Clone, Debug, Default, Serialize, PartialEq)]
pub struct MassBalance {
    pub initial: f64,
    pub mass_in: f64,
    pub mass_out: f64,
    pub particles_initial: u64,
    pub particles_in: u64,
    pub particles_out: u64,
}

#[derive(Clone, Debug)]
pub struct Sources<const D: usize> {
    pub nozzles: Vec<Nozzle<D>>,
    outflow: Option<Region<D>>,
    probe_centre: Vector<D>,
    impingement_r2: f64,
    probe_radii: Vec<f64>,
    pub crossings: Vec<Crossing>,
    pub balance: MassBalance,
    rho0: f64,
    keep: Vec<bool>,
    /// Symmetry planes: each crossing is recorded with its mirror images, for the full flow.
    planes: Planes<D>,
}

fn vec_of<const D: usize>(v: &[f64]) -> Vector<D> {
    Vector::<D>::from_iterator(v.iter().copied())
}

/// Unit vectors spanning the plane perpendicular to `dir` (D − 1 of them).
fn lateral_basis<const D: usize>(dir: &Vector<D>) -> Vec<Vector<D>> {
    if D == 2 {
        let mut e = Vector::<D>::zeros();
        e[0] = -dir[1];
        e[1] = dir[0];
        return vec![e];
    }
    // 3-D: the first basis vector is along the coordinate axis least aligned with dir, made
    // perpendicular, so two mirror-image jets get mirror-image lattices.
    let a = (0..D).min_by(|&i, &j| dir[i].abs().total_cmp(&dir[j].abs())).unwrap_or(2);
    let mut e1 = Vector::<D>::zeros();
    e1[a] = 1.0;
    e1 -= dir * dir.dot(&e1);
    e1 /= e1.norm();
    let mut e2 = Vector::<D>::zeros();
    // e2 = dir × e1
    e2[0] = dir[1] * e1[2] - dir[2] * e1[1];
    e2[1] = dir[2] * e1[0] - dir[0] * e1[2];
    e2[2] = dir[0] * e1[1] - dir[1] * e1[0];
    vec![e1, e2]
}

impl<const D: usize> Sources<D> {
    /// Resolve the scene's nozzles, outflow and probes; lays the initial buffer particles.
    pub fn build(s: &Scene, particles: &mut Particles<D>) -> Result<Self> {
        let dx = s.dx;
        let rho0 = s.fluid.rho0;
        let planes = Planes::<D>::from_scene(s);
        let mut nozzles = Vec::new();
        for (k, n) in s.nozzles.iter().enumerate() {
            // Scaled by its largest component first, so [1e300, 1e300] does not overflow.
            let raw = vec_of::<D>(&n.direction);
            let dir = (raw / raw.amax()).normalize();
            let speed = n.speed.or(s.jet_speed).unwrap_or(0.0);
            let basis = lateral_basis(&dir);
            let r = 0.5 * n.diameter;
            let half = ((r / dx).ceil() as i64).saturating_add(1);
            let mut columns = Vec::new();
            let lateral_dims = D - 1;
            let mut idx = vec![-half; lateral_dims];
            loop {
                let mut off = Vector::<D>::zeros();
                for (b, i) in idx.iter().enumerate() {
                    off += basis[b] * ((*i as f64 + 0.5) * dx);
                }
                let rr = off.norm();
                if rr <= r {
                    let v = match n.profile {
                        Profile::Plug => speed,
                        Profile::Parabolic => 2.0 * speed * (1.0 - (rr / r).powi(2)),
                    };
                    columns.push((off, v));
                }
                let mut b = 0;
                loop {
                    idx[b] += 1;
                    if idx[b] < half {
                        break;
                    }
                    idx[b] = -half;
                    b += 1;
                    if b == lateral_dims {
                        break;
                    }
                }
                if b == lateral_dims {
                    break;
                }
            }
            if columns.is_empty() {
                return Err(Error::input(
                    format!("nozzle.{k}.diameter"),
                    "no lattice point fits in the nozzle; use a smaller dx",
                ));
            }
            // Exact flux: Σ_columns m v / dx = ρ0 V A.
            let area = if D == 3 { PI * r * r } else { n.diameter };
            let sum_v: f64 = columns.iter().map(|(_, v)| v).sum();
            // Written so that a NaN sum fails too.
            #[allow(clippy::neg_cmp_op_on_partial_ord)]
            if !(sum_v > 0.0) {
                return Err(Error::input(
                    format!("nozzle.{k}.diameter"),
                    "every lattice column sits on the rim, where the parabolic profile has no speed; use a smaller dx",
                ));
            }
            let mass = rho0 * speed * area * dx / sum_v;
            let full_mass_flux = mass * sum_v / dx;
            let layers = n.buffer_layers.unwrap_or_else(|| s.wall_layers() + 1);
            let centre = vec_of::<D>(&n.centre);
            // Only the columns on the simulated side of every symmetry plane are built.
            columns.retain(|(off, _)| (0..planes.planes.len()).all(|k| planes.distance(k, &(centre + off)) >= 0.0));
            for (off, v) in &columns {
                for l in 0..layers {
                    let x = centre + off - dir * ((l as f64 + 0.5) * dx);
                    particles.push_from(x, dir * *v, rho0, mass, Kind::Inlet, (k + 1) as u16);
                }
            }
            nozzles.push(Nozzle {
                centre,
                dir,
                diameter: n.diameter,
                speed,
                layers,
                mass,
                columns,
                released: 0,
                mass_spacing: dx,
                full_mass_flux,
            });
        }
        let outflow = s.outflow.as_ref().map(|o| match o.shape {
            OutflowShape::Sphere => {
                let r = o.radius.unwrap_or(0.0);
                Region::Sphere { centre: vec_of(&o.centre), r2: r * r }
            }
            OutflowShape::Box => Region::Box { min: vec_of(&o.min), max: vec_of(&o.max) },
        });
        let (probe_centre, impingement_r2, probe_radii) = match &s.probes {
            Some(p) => (vec_of(&p.centre), p.impingement_radius.powi(2), p.radii.clone()),
            None => (Vector::zeros(), 0.0, Vec::new()),
        };
        let mut balance = MassBalance::default();
        for i in 0..particles.len() {
            if particles.kind[i] == Kind::Fluid {
                balance.initial += particles.m[i];
                balance.particles_initial += 1;
            }
        }
        Ok(Self {
            nozzles,
            outflow,
            probe_centre,
            impingement_r2,
            probe_radii,
            crossings: Vec::new(),
            balance,
            rho0,
            keep: Vec::new(),
            planes,
        })
    }

    pub fn has_probes(&self) -> bool {
        !self.probe_radii.is_empty()
    }

    pub fn is_active(&self) -> bool {
        !self.nozzles.is_empty() || self.outflow.is_some() || !self.probe_radii.is_empty()
    }

    /// Before a drift: distances from the probe centre (to detect crossings afterwards).
    pub fn probe_radius_of(&self, x: &Vector<D>) -> f64 {
        (x - self.probe_centre).norm()
    }

    /// Record probe crossings of fluid particle i that moved from radius r0 to its current
    /// position, and mark it post-impingement when it is inside the impingement region.
    pub fn observe(&mut self, p: &mut Particles<D>, i: usize, r0: f64, time: f64) {
        if self.probe_radii.is_empty() {
            return;
        }
        let d = p.x[i] - self.probe_centre;
        let r2 = d.norm_squared();
        if r2 <= self.impingement_r2 {
            p.flags[i] |= POST_IMPINGEMENT;
        }
        if p.flags[i] & POST_IMPINGEMENT == 0 {
            return;
        }
        let r1 = r2.sqrt();
        for &radius in &self.probe_radii {
            if r0 < radius && r1 >= radius {
                for mask in 0..self.planes.copies() as u8 {
                    let (xm, vm) = (self.planes.mirror_point(mask, &p.x[i]), self.planes.mirror_vector(mask, &p.v[i]));
                    let mut x = [0.0; 3];
                    let mut v = [0.0; 3];
                    for a in 0..D {
                        x[a] = xm[a];
                        v[a] = vm[a];
                    }
                    self.crossings.push(Crossing { time, radius, x, v, mass: p.m[i], origin: p.origin[i] });
                }
            }
        }
    }

    /// After a drift: buffer particles past their exit plane become fluid (and are replaced
    /// upstream); fluid outside the outflow region is removed. Returns whether particles changed.
    pub fn update(&mut self, p: &mut Particles<D>) -> bool {
        let mut changed = false;
        let n = p.len();
        for i in 0..n {
            if p.kind[i] != Kind::Inlet {
                continue;
            }
            let nz = &mut self.nozzles[p.origin[i] as usize - 1];
            if (p.x[i] - nz.centre).dot(&nz.dir) >= 0.0 {
                p.kind[i] = Kind::Fluid;
                p.rho[i] = self.rho0;
                p.rho_eval[i] = self.rho0;
                nz.released += 1;
                self.balance.mass_in += p.m[i];
                self.balance.particles_in += 1;
                let x = p.x[i] - nz.dir * (nz.layers as f64 * nz.mass_spacing);
                let (v, m, o) = (p.v[i], p.m[i], p.origin[i]);
                p.push_from(x, v, self.rho0, m, Kind::Inlet, o);
                changed = true;
            }
        }
        if let Some(region) = &self.outflow {
            self.keep.clear();
            self.keep.resize(p.len(), true);
            let mut removed = false;
            for i in 0..p.len() {
                if p.kind[i] == Kind::Fluid && !region.contains(&p.x[i]) {
                    self.keep[i] = false;
                    self.balance.mass_out += p.m[i];
                    self.balance.particles_out += 1;
                    removed = true;
                }
            }
            if removed {
                p.retain(&self.keep);
                changed = true;
            }
        }
        changed
    }
}
