//! The fused force pass visiting every pair once (Newton's third law): the terms of (i, j)
//! are computed from the lower index and added to both particles. Against the gather pass
//! ([`crate::physics::force_pass_gather`], which every particle runs over all its neighbours)
//! it halves the distance tests and the shared part of each pair's work.
//!
//! A pair's second particle lies in the same slab of cell layers as the first or in the next
//! one, or across a periodic last axis in the last slab ([`Grid::slab_plan`]). So the slabs run
//! in classes, one class after another, the slabs of a class in parallel: even and odd slabs,
//! or, on a periodic last axis, slab index mod 3. Each slab runs in index order. Every particle
//! therefore receives its terms in an order fixed by the grid alone: the result is the same for
//! any thread count, and equals the gather pass's to round-off (the sums run in another order).

use crate::grid::{Grid, NeighbourCells, Vector};
use crate::kernel::Kernel;
use crate::particles::{Particles, FLUID};
use crate::physics::{PairConstants, SharedMut, TermSet};
use rayon::prelude::*;

/// dρ/dt, dv/dt and the XSPH correction of every fluid particle (zero for other kinds), as
/// [`crate::physics::force_pass_gather`] computes them.
pub fn force_pass_pairs<K: Kernel, T: TermSet, const D: usize>(
    c: &PairConstants<D>,
    kernel: K,
    grid: &Grid<D>,
    p: &Particles<D>,
    a: &mut [Vector<D>],
    drho: &mut [f64],
    xsph: &mut [Vector<D>],
) {
    a.par_iter_mut().for_each(|v| *v = Vector::<D>::zeros());
    drho.par_iter_mut().for_each(|v| *v = 0.0);
    xsph.par_iter_mut().for_each(|v| *v = Vector::<D>::zeros());
    // A wall or nozzle particle has terms to give only to fluid, so its segments without fluid
    // above it are skipped unread.
    let fluid_before = &p.fluid_before[..];
    assert_eq!(fluid_before.len(), p.x.len() + 1, "Particles::fluid_before is stale: evaluate first");
    let slabs = grid.slabs();
    let out = Outputs { a: SharedMut::new(a), drho: SharedMut::new(drho), xsph: SharedMut::new(xsph) };
    for colour in 0..grid.slab_colours() {
        // One task per slab, each free to be stolen, heaviest first: rayon's default split of
        // a class into halves left one thread all of the jets' dense slabs and the other idle.
        grid.slab_class(colour).par_iter().with_max_len(1).for_each(|&s| {
            let (lo, hi) = slabs[s as usize];
            let mut cells = NeighbourCells::default();
            for i in lo..hi {
                // SAFETY: the slabs of one class never write the same particle (`slab_plan`),
                // and nothing reads the outputs meanwhile.
                // The loop is compiled apart for fluid and for other i, so that the common fluid
                // case carries no test of i's kind per pair.
                unsafe {
                    if p.kind[i] == FLUID {
                        particle_pairs::<K, T, D, true>(c, kernel, grid, p, i, fluid_before, &mut cells, &out)
                    } else {
                        particle_pairs::<K, T, D, false>(c, kernel, grid, p, i, fluid_before, &mut cells, &out)
                    }
                }
            }
        });
    }
    // Gravity and the XSPH factor, as the gather pass applies them to its sums.
    let (g, eps) = (c.gravity, c.xsph_eps);
    a.par_iter_mut().zip(xsph.par_iter_mut()).zip(p.kind.par_iter()).for_each(|((a, x), &k)| {
        if k == FLUID {
            *a += g;
            *x *= eps;
        }
    });
}

struct Outputs<const D: usize> {
    a: SharedMut<Vector<D>>,
    drho: SharedMut<f64>,
    xsph: SharedMut<Vector<D>>,
}

/// The pairs (i, j > i): i's terms summed here and added once, j's added as they come.
/// `FLUID_I` is whether i is fluid.
///
/// # Safety
/// No other thread writes or reads the outputs of i or of any neighbour j > i meanwhile.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
unsafe fn particle_pairs<K: Kernel, T: TermSet, const D: usize, const FLUID_I: bool>(
    c: &PairConstants<D>,
    kernel: K,
    grid: &Grid<D>,
    p: &Particles<D>,
    i: usize,
    fluid_before: &[u32],
    cells: &mut NeighbourCells,
    out: &Outputs<D>,
) {
    let n = p.x.len();
    let (m, rho_e, v_e, kind, prho2) = (&p.m[..n], &p.rho_eval[..n], &p.v_eval[..n], &p.kind[..n], &p.p_over_rho2[..n]);
    let fluid_i = FLUID_I;
    let (vi, rho_i, m_i) = (v_e[i], rho_e[i], m[i]);
    // Walls and nozzle particles push with their clamped pressure, as in the gather pass.
    let clamp = |t: f64| if c.clamp_wall_pressure { t.max(0.0) } else { t };
    let pi_term = prho2[i];
    let r_i = if T::STRESS { p.stress[i] } else { 0.0 };
    let eta_i = if T::VISCOSITY { p.eta[i] } else { 0.0 };
    let c_i = if T::ARTIFICIAL_VISCOSITY { c.sound_speed(rho_i) } else { 0.0 };
    let (mut ai, mut drho_i, mut xs_i) = (Vector::<D>::zeros(), 0.0, Vector::<D>::zeros());
    let keep = |a: u32, b: u32| fluid_i || fluid_before[b as usize] > fluid_before[a as usize];
    grid.for_each_neighbor_above(&p.x, i, cells, keep, |j, xij, r2| {
        let fluid_j = kind[j] == FLUID;
        if !(fluid_i || fluid_j) {
            return;
        }
        let r = r2.sqrt();
        let (w, fw) = if T::STRESS || T::XSPH { kernel.w_and_dw_over_r(r) } else { (0.0, kernel.dw_over_r(r)) };
        let gw = xij * fw;
        let (m_j, rho_j) = (m[j], rho_e[j]);
        let vij = vi - v_e[j];
        let vg = vij.dot(&gw);
        let stress = if T::STRESS { c.stress_factor(w) * (r_i + p.stress[j]) } else { 0.0 };
        let mut av = 0.0;
        if T::ARTIFICIAL_VISCOSITY {
            let vx = vij.dot(&xij);
            if vx < 0.0 {
                let mu = c.h * vx / (r2 + c.eps_h2);
                let cbar = 0.5 * (c_i + c.sound_speed(rho_j));
                let rhobar = 0.5 * (rho_i + rho_j);
                av = (-c.av_alpha * cbar * mu + c.av_beta * mu * mu) / rhobar;
            }
        }
        // The Morris factor r² F/(r² + 0.01h²) and the δ-SPH density difference, shared.
        let morris = r2 * fw / (r2 + c.visc_reg);
        let bracket = |own: f64, other_fluid: bool, other: f64| {
            let mut b = if other_fluid { own } else { clamp(own) } + other;
            if T::STRESS {
                b += stress;
            }
            if T::ARTIFICIAL_VISCOSITY {
                b += av;
            }
            b
        };
        let pj_term = prho2[j];
        // XSPH's W / ρ̄ of the pair, one division for both particles.
        let xsph_w = if T::XSPH && fluid_i && fluid_j { w / (0.5 * (rho_i + rho_j)) } else { 0.0 };
        if fluid_i {
            drho_i += m_j * vg;
            if T::DIFFUSION && fluid_j {
                let d = rho_j - rho_i + c.hydrostatic_drho.dot(&xij);
                drho_i -= c.diffusion * d * r2 * fw / (r2 + c.eps_h2) * m_j / rho_j;
            }
            ai -= gw * (m_j * bracket(pi_term, fluid_j, pj_term));
            if T::VISCOSITY && (fluid_j || c.no_slip) {
                let eta_sum = if fluid_j { eta_i + p.eta[j] } else { 2.0 * eta_i };
                ai += (vi - p.v_visc[j]) * (m_j * eta_sum / (rho_i * rho_j) * morris);
            }
            if T::XSPH && fluid_j {
                xs_i -= vij * (m_j * xsph_w);
            }
        }
        if fluid_j {
            // The same terms seen from j: x_ji = −x_ij, ∇_j W = −∇_i W, v_ji = −v_ij.
            let mut dj = m_i * vg;
            if T::DIFFUSION && fluid_i {
                let d = rho_i - rho_j - c.hydrostatic_drho.dot(&xij);
                dj -= c.diffusion * d * r2 * fw / (r2 + c.eps_h2) * m_i / rho_i;
            }
            let mut aj = gw * (m_i * bracket(pj_term, fluid_i, pi_term));
            if T::VISCOSITY && (fluid_i || c.no_slip) {
                let eta_j = p.eta[j];
                let eta_sum = if fluid_i { eta_j + eta_i } else { 2.0 * eta_j };
                aj += (v_e[j] - p.v_visc[i]) * (m_i * eta_sum / (rho_j * rho_i) * morris);
            }
            // SAFETY: j's outputs are this slab pair's alone (the caller's contract).
            unsafe {
                out.drho.write(j, out.drho.read(j) + dj);
                out.a.write(j, out.a.read(j) + aj);
                if T::XSPH && fluid_i {
                    out.xsph.write(j, out.xsph.read(j) + vij * (m_i * xsph_w));
                }
            }
        }
    });
    if fluid_i {
        // SAFETY: as above, for i.
        unsafe {
            out.drho.write(i, out.drho.read(i) + drho_i);
            out.a.write(i, out.a.read(i) + ai);
            out.xsph.write(i, out.xsph.read(i) + xs_i);
        }
    }
}
