//! Symmetry (mirror) planes: a scene that is symmetric about a plane is run as the half on one
//! side, and the half beyond the plane is represented by mirror images.
//!
//! A plane lies on a face of the domain (`[[symmetry]]` in the scene), and the domain is the
//! kept side. For each rate evaluation, every particle within the kernel support of a plane
//! gets a ghost: its position reflected, the normal components of its velocities reversed, its
//! density, mass and kind the same (near a corner of two planes, one ghost per subset of the
//! planes it is near). Ghosts join the grid in a layer of their own, after every real particle
//! ([`crate::grid::Grid::rebuild_with_images`]), so every pass sees a full support; after each
//! per-particle stage ([`Ghosts::sync`]) they copy the state their source computed (wall
//! pressure, viscosity, normals), since a ghost's own support reaches past the ghost layer.
//! Only real particles start a pair, and a ghost's side of a pair is never computed
//! ([`crate::pairs`]). Ghosts are removed when the evaluation ends, so nothing outside
//! [`crate::sim::Simulation::evaluate`] sees them, and checkpoints hold none.
//!
//! A fluid particle that the drift carries across a plane is reflected back ([`Planes::reflect`]):
//! its twin of the full flow crosses the other way.

use crate::math::Vector;
use crate::particles::{Particles, GHOST};
use crate::scene::Scene;

/// One plane: normal to `axis` at `position`; the kept side is where `sign·(x − position) > 0`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plane {
    pub axis: usize,
    pub position: f64,
    pub sign: f64,
}

/// The scene's planes (at most one per axis).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Planes<const D: usize> {
    pub planes: Vec<Plane>,
}

impl<const D: usize> Planes<D> {
    /// The planes of a validated scene.
    pub fn from_scene(s: &Scene) -> Self {
        let planes = (0..s.symmetry.len())
            .filter_map(|k| {
                let (axis, sign) = s.symmetry_side(k)?;
                Some(Plane { axis, position: s.symmetry[k].position, sign })
            })
            .collect();
        Planes { planes }
    }

    pub fn is_empty(&self) -> bool {
        self.planes.is_empty()
    }

    /// How many copies of the simulated part make the full flow: 2^(number of planes).
    pub fn copies(&self) -> f64 {
        (1u32 << self.planes.len()) as f64
    }

    /// Signed distance of `x` from plane `k`, positive on the kept side.
    #[inline(always)]
    pub fn distance(&self, k: usize, x: &Vector<D>) -> f64 {
        let pl = &self.planes[k];
        pl.sign * (x[pl.axis] - pl.position)
    }

    /// `x` reflected in the planes of `mask`.
    #[inline(always)]
    pub fn mirror_point(&self, mask: u8, x: &Vector<D>) -> Vector<D> {
        let mut y = *x;
        for (k, pl) in self.planes.iter().enumerate() {
            if mask & (1 << k) != 0 {
                y[pl.axis] = 2.0 * pl.position - y[pl.axis];
            }
        }
        y
    }

    /// A vector (velocity, normal) reflected in the planes of `mask`: normal components reversed.
    #[inline(always)]
    pub fn mirror_vector(&self, mask: u8, v: &Vector<D>) -> Vector<D> {
        let mut w = *v;
        for (k, pl) in self.planes.iter().enumerate() {
            if mask & (1 << k) != 0 {
                w[pl.axis] = -w[pl.axis];
            }
        }
        w
    }

    /// Bring a particle that crossed a plane back: position reflected, and the normal
    /// component of each of `vels` reversed. A no-op on the kept side (and without planes).
    #[inline(always)]
    pub fn reflect(&self, x: &mut Vector<D>, vels: &mut [&mut Vector<D>]) {
        for pl in &self.planes {
            if pl.sign * (x[pl.axis] - pl.position) < 0.0 {
                x[pl.axis] = 2.0 * pl.position - x[pl.axis];
                for v in vels.iter_mut() {
                    v[pl.axis] = -v[pl.axis];
                }
            }
        }
    }
}

/// The ghosts of one evaluation: where each is, whose image it is and in which planes.
#[derive(Clone, Debug, Default)]
pub struct Ghosts<const D: usize> {
    /// Particles before the ghosts were appended.
    n_real: usize,
    /// (source index, plane mask) of each ghost, in the order appended.
    appended: Vec<(u32, u8)>,
    /// (ghost index, source index, plane mask) in the current (sorted) order.
    pub pairs: Vec<(u32, u32, u8)>,
    planes: Planes<D>,
}

impl<const D: usize> Ghosts<D> {
    pub fn new(planes: Planes<D>) -> Self {
        Ghosts { planes, ..Default::default() }
    }

    /// Append a ghost of every particle within `support` of a plane (one per non-empty subset of
    /// the planes it is near). Particles on a plane are their own image and get none.
    pub fn append(&mut self, p: &mut Particles<D>, support: f64) {
        self.n_real = p.len();
        self.appended.clear();
        self.pairs.clear();
        if self.planes.is_empty() {
            return;
        }
        let np = self.planes.planes.len();
        for i in 0..self.n_real {
            let near = (0..np).filter(|&k| {
                let d = self.planes.distance(k, &p.x[i]);
                d > 0.0 && d < support
            });
            let near: u8 = near.fold(0, |m, k| m | 1 << k);
            // Every non-empty subset of `near`, in increasing order.
            let mut sub = near;
            let mut subsets = Vec::new();
            while sub != 0 {
                subsets.push(sub);
                sub = (sub - 1) & near;
            }
            for &mask in subsets.iter().rev() {
                self.appended.push((i as u32, mask));
            }
        }
        let next_id = p.next_id;
        for &(s, mask) in &self.appended {
            let s = s as usize;
            let x = self.planes.mirror_point(mask, &p.x[s]);
            let v = self.planes.mirror_vector(mask, &p.v[s]);
            let (rho, m, kind, origin) = (p.rho[s], p.m[s], p.kind[s], p.origin[s]);
            p.push_from(x, v, rho, m, kind, origin);
            let g = p.len() - 1;
            p.v_eval[g] = self.planes.mirror_vector(mask, &p.v_eval[s]);
            p.rho_eval[g] = p.rho_eval[s];
            p.id[g] = p.id[s];
            p.flags[g] = p.flags[s] | GHOST;
        }
        // Ghosts are not particles of the run: the ids of real particles stay as without them.
        p.next_id = next_id;
    }

    /// After the grid's permutation `perm` (new index → old index) was applied: where each
    /// ghost and its source now are.
    pub fn locate(&mut self, perm: &[u32]) {
        if self.appended.is_empty() {
            return;
        }
        let mut new_of_old = vec![0u32; perm.len()];
        for (new, &old) in perm.iter().enumerate() {
            new_of_old[old as usize] = new as u32;
        }
        self.pairs.clear();
        for (k, &(s, mask)) in self.appended.iter().enumerate() {
            let g = new_of_old[self.n_real + k];
            self.pairs.push((g, new_of_old[s as usize], mask));
        }
    }

    /// Copy to every ghost its source's state that a pass has just computed: scalars as they
    /// are, vectors reflected.
    pub fn sync(&self, scalars: &mut [&mut [f64]], vectors: &mut [&mut [Vector<D>]]) {
        for &(g, s, mask) in &self.pairs {
            let (g, s) = (g as usize, s as usize);
            for f in scalars.iter_mut() {
                f[g] = f[s];
            }
            for f in vectors.iter_mut() {
                f[g] = self.planes.mirror_vector(mask, &f[s]);
            }
        }
    }

    /// Remove the ghosts, which the grid sorted after every real particle.
    pub fn remove(&mut self, p: &mut Particles<D>) {
        if !self.pairs.is_empty() {
            debug_assert!(self.pairs.iter().all(|&(g, _, _)| g as usize >= self.n_real));
            p.truncate(self.n_real);
        }
        self.pairs.clear();
        self.appended.clear();
    }

    /// Drop ghosts appended but not yet sorted (an evaluation that failed before `locate`).
    pub fn discard_unsorted(&mut self, p: &mut Particles<D>) {
        if self.appended.is_empty() || p.len() != self.n_real + self.appended.len() {
            return;
        }
        let keep: Vec<bool> = (0..p.len()).map(|i| i < self.n_real).collect();
        p.retain(&keep);
        self.appended.clear();
    }
}
