//! Surface tension of a free surface with a physical σ (N/m), single phase: a continuum
//! surface force (Brackbill et al. 1992; Morris 2000) in the form a free surface needs.
//!
//! Two gather passes, run only by scenes with `fluid.surface_tension > 0`:
//!
//! 1. **Normals.** n_i = Σ_j V_j ∇_i W_ij over neighbours of every kind, the gradient of the
//!    Shepard colour sum: zero in the bulk, pointing into the liquid at its surface. Walls and
//!    nozzle buffers count as liquid, so the liquid has no surface against them (a neutral,
//!    90° wall).
//! 2. **Curvature and force.** Where |n_i| h ≥ [`NORMAL_THRESHOLD`], κ_i = ∇·n̂_out is the
//!    divergence of the outward unit normal over the fluid neighbours that have a normal,
//!    taken in the surface's tangent plane with a first-order kernel-gradient correction
//!    (κ = tr[(Tᵀ G T)(Tᵀ M T)⁻¹], G = Σ_j V_j (n̂_j − n̂_i) ⊗ ∇_i W_ij, M = Σ_j V_j (x_j − x_i)
//!    ⊗ ∇_i W_ij, T the tangent basis). The correction makes κ exact for a linear normal
//!    field however truncated the support is, which it always is at a free surface; the
//!    tangent plane leaves out the normal direction, along which a surface's normals do not
//!    turn and in which M is nearly singular there. A drop too small to turn its normals
//!    smoothly takes the curvature of the sphere of its volume instead ([`drop_curvature`]).
//!    Then a_i += (σ/ρ_i) κ_i n_i / S.
//!
//! S is the surface delta's integral: with air particles the colour gradient would integrate
//! to 1 across the surface, without them it integrates to about ½. [`flat_surface_delta`]
//! evaluates it exactly, once per scene, for a flat surface of the initial lattice (same
//! kernel, h/Δx and dimension), so that a flat surface carries σκ per unit area. No
//! coefficient is fitted: S is a lattice sum of the kernel gradient.
//!
//! The force is not pairwise, so momentum is conserved only as far as the surface forces of
//! the whole liquid cancel (exactly for a symmetric drop); the tests measure the drift.

use crate::grid::{Grid, NeighbourCells};
use crate::kernel::Kernel;
use crate::math::Vector;
use crate::particles::{Kind, Particles, GHOST};
use crate::symmetry::Ghosts;
use rayon::prelude::*;

/// Particles per rayon task.
const CHUNK: usize = 256;

/// |n| h below which a particle has no surface normal (the bulk). The lattice's surface layer
/// has |n| h ≈ 0.59 at h = 1.3 Δx, the layer below 0.06-0.3 (h = 1.3-2 Δx); the bulk's noise
/// in a disordered liquid stays below about 0.05.
pub const NORMAL_THRESHOLD: f64 = 0.05;

/// Surface tension, resolved for one scene.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceTension {
    /// σ (N/m).
    pub sigma: f64,
    /// 1/S, S the integral of |n| across a flat surface of the initial lattice.
    pub inv_delta: f64,
}

/// S = Σ_k Δx |n_k|: the colour gradient summed over the layers k of a flat free surface of a
/// square (cubic) lattice of spacing `dx`, for `kernel` in `dim` dimensions. |n_k| is the
/// normal component of Σ_j V_j ∇W over the half lattice, layers with |n| h below
/// [`NORMAL_THRESHOLD`] left out, as the force pass leaves them out.
pub fn flat_surface_delta<K: Kernel>(kernel: K, h: f64, dx: f64, dim: usize) -> f64 {
    let reach = (kernel.support() / dx).ceil() as i64 + 1;
    let vol = dx.powi(dim as i32);
    let mut total = 0.0;
    for layer in 0..=reach {
        // Particle at depth `layer`; its neighbours at depths 0..=layer+reach below the surface.
        let mut n = 0.0;
        let lateral = if dim == 3 { reach } else { 0 };
        for a in -reach..=reach {
            for b in -lateral..=lateral {
                for depth in 0..=(layer + reach) {
                    let dz = (layer - depth) as f64 * dx; // z_i − z_j, z pointing out of the liquid
                    let (dxa, dxb) = (a as f64 * dx, b as f64 * dx);
                    let r = (dxa * dxa + dxb * dxb + dz * dz).sqrt();
                    if r > 0.0 {
                        n += vol * dz * kernel.dw_over_r(r);
                    }
                }
            }
        }
        let n = n.abs();
        if n * h >= NORMAL_THRESHOLD {
            total += dx * n;
        }
    }
    total
}

/// Adds the surface-tension acceleration to `a` of every fluid particle.
pub fn surface_tension_pass<K: Kernel, const D: usize>(
    st: &SurfaceTension,
    kernel: K,
    h: f64,
    grid: &Grid<D>,
    p: &Particles<D>,
    a: &mut [Vector<D>],
    ghosts: &Ghosts<D>,
) {
    let n = p.len();
    let mut normal = vec![Vector::<D>::zeros(); n];
    normal.par_chunks_mut(CHUNK).enumerate().for_each(|(chunk, out)| {
        let mut cells = NeighbourCells::default();
        for (o, ni) in out.iter_mut().enumerate() {
            let i = chunk * CHUNK + o;
            // A mirror image takes its source's normal (below).
            if p.kind[i] != Kind::Fluid || p.flags[i] & GHOST != 0 {
                continue;
            }
            let mut s = Vector::<D>::zeros();
            grid.for_each_neighbor_with(&p.x, i, &mut cells, |j, xij, r2| {
                if j != i {
                    s += xij * (kernel.dw_over_r(r2.sqrt()) * p.m[j] / p.rho_eval[j]);
                }
            });
            *ni = s;
        }
    });
    // A mirror image's own support reaches past the ghost layer: it takes its source's normal.
    ghosts.sync(&mut [], &mut [&mut normal]);
    // Outward unit normals (the colour gradient points into the liquid), zero where a
    // particle has none: once per particle, not once per pair.
    let threshold = NORMAL_THRESHOLD / h;
    let unit: Vec<Option<Vector<D>>> = normal
        .par_iter()
        .zip(p.kind.par_iter())
        .map(|(nv, &k)| {
            let len = nv.norm();
            (k == Kind::Fluid && len >= threshold).then(|| -nv / len)
        })
        .collect();
    let support2 = 4.0 * h * h;
    a.par_iter_mut().enumerate().with_min_len(CHUNK).for_each_init(NeighbourCells::default, |cells, (i, ai)| {
        let Some(out_i) = unit[i] else { return };
        if p.flags[i] & GHOST != 0 {
            return;
        }
        let ni = normal[i];
        let mut g = nalgebra::SMatrix::<f64, D, D>::zeros();
        let mut m = nalgebra::SMatrix::<f64, D, D>::zeros();
        let mut liquid = 0.0;
        grid.for_each_neighbor_with(&p.x, i, cells, |j, xij, r2| {
            if p.kind[j] == Kind::Fluid && r2 < support2 {
                liquid += p.m[j] / p.rho_eval[j];
            }
            let Some(out_j) = unit[j] else { return };
            if j == i {
                return;
            }
            let vol = p.m[j] / p.rho_eval[j];
            let gw = xij * (kernel.dw_over_r(r2.sqrt()) * vol);
            g += (out_j - out_i) * gw.transpose();
            m -= xij * gw.transpose();
        });
        let kappa = drop_curvature::<D>(tangential_divergence(&out_i, &g, &m), liquid, h);
        *ai += ni * (st.sigma * kappa * st.inv_delta / p.rho_eval[i]);
    });
}

/// Volume of a ball (3-D) or area of a disc (2-D) of radius `r`.
fn ball<const D: usize>(r: f64) -> f64 {
    if D == 3 {
        4.0 / 3.0 * std::f64::consts::PI * r * r * r
    } else {
        std::f64::consts::PI * r * r
    }
}

/// Radius of the ball (disc) of volume (area) `v`.
fn ball_radius<const D: usize>(v: f64) -> f64 {
    if D == 3 {
        (3.0 * v / (4.0 * std::f64::consts::PI)).cbrt()
    } else {
        (v / std::f64::consts::PI).sqrt()
    }
}

/// The curvature of particle i, given its estimate `kappa` from the normals and the `liquid`
/// volume (fluid m/ρ) within its kernel support 2h.
///
/// Where the liquid in the support is no more than a ball of radius h, the particle is in a drop
/// that fits inside the support of every one of its particles (diameter ≤ 2h: about 9 particles
/// at h = 1.3 Δx, 22 at 1.75 Δx). Its normals cannot turn smoothly over so few particles, and
/// their divergence is noise (such drops were thrown apart at up to 2.4 m/s from rest). It takes
/// the curvature of the sphere (disc) of that volume, (D − 1)/R_l, the same for every particle of
/// the drop, so that the drop's capillary forces cancel (Σ_i V_i n_i = 0 by the kernel gradient's
/// antisymmetry) and squeeze it evenly. Elsewhere the estimate stands.
pub fn drop_curvature<const D: usize>(kappa: f64, liquid: f64, h: f64) -> f64 {
    if liquid <= ball::<D>(h) {
        (D - 1) as f64 / ball_radius::<D>(liquid)
    } else {
        kappa
    }
}

/// tr[(Tᵀ G T)(Tᵀ M T)⁻¹] for an orthonormal basis T of the plane normal to `nrm`: the
/// divergence of a field whose corrected gradient is G M⁻¹, in that plane only. Zero where
/// the neighbours do not span the plane.
fn tangential_divergence<const D: usize>(
    nrm: &Vector<D>,
    g: &nalgebra::SMatrix<f64, D, D>,
    m: &nalgebra::SMatrix<f64, D, D>,
) -> f64 {
    let t = tangent_basis(nrm);
    match D {
        2 => {
            let t0 = t[0];
            let mt = t0.dot(&(m * t0));
            if mt > 1e-3 {
                t0.dot(&(g * t0)) / mt
            } else {
                0.0
            }
        }
        _ => {
            let proj = |a: &nalgebra::SMatrix<f64, D, D>| {
                nalgebra::Matrix2::new(
                    t[0].dot(&(a * t[0])),
                    t[0].dot(&(a * t[1])),
                    t[1].dot(&(a * t[0])),
                    t[1].dot(&(a * t[1])),
                )
            };
            let (gt, mt) = (proj(g), proj(m));
            // A plane support keeps det(Tᵀ M T) near 1/4 or more; below 1e-3 the neighbours
            // are (nearly) on a line.
            match mt.try_inverse() {
                Some(inv) if mt.determinant() > 1e-3 => (gt * inv).trace(),
                _ => 0.0,
            }
        }
    }
}

/// D − 1 orthonormal vectors normal to the unit vector `nrm` (D = 2 or 3).
fn tangent_basis<const D: usize>(nrm: &Vector<D>) -> [Vector<D>; 2] {
    let mut t0 = Vector::<D>::zeros();
    let mut t1 = Vector::<D>::zeros();
    if D == 2 {
        t0[0] = -nrm[1];
        t0[1] = nrm[0];
    } else {
        // The axis least aligned with the normal, made orthogonal to it.
        let k = (0..D).min_by(|&a, &b| nrm[a].abs().total_cmp(&nrm[b].abs())).unwrap_or(0);
        let mut e = Vector::<D>::zeros();
        e[k] = 1.0;
        t0 = e - nrm * nrm.dot(&e);
        t0 /= t0.norm();
        // t1 = nrm × t0.
        t1[0] = nrm[1] * t0[2] - nrm[2] * t0[1];
        t1[1] = nrm[2] * t0[0] - nrm[0] * t0[2];
        t1[2] = nrm[0] * t0[1] - nrm[1] * t0[0];
    }
    [t0, t1]
}

/// The capillary time-step limit Δt ≤ 0.25 sqrt(ρ0 h³ / (2π σ)) (Brackbill et al. 1992).
pub fn capillary_dt(rho0: f64, h: f64, sigma: f64) -> f64 {
    0.25 * (rho0 * h * h * h / (2.0 * std::f64::consts::PI * sigma)).sqrt()
}
