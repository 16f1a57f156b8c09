//! The gather passes of one rate evaluation: every particle visits all its neighbours and
//! writes only its own outputs, so each is bit-identical for any thread count.
//!
//! * [`wall_pass`]: Adami, Hu & Adams (2012) wall state (pressure, density, no-slip velocity)
//!   extrapolated from the fluid.
//! * [`shear_rate_pass`]: power-law apparent viscosity from an SPH velocity gradient.
//! * [`force_pass_gather`]: the pair terms of [`crate::terms`] (continuity (7), momentum (13)
//!   with pressure, artificial stress, Morris viscosity and artificial viscosity, XSPH (12),
//!   density diffusion) summed over every particle's neighbours: the reference the pair pass
//!   ([`crate::pairs`], which the step runs) is tested against.
//! * [`shifting_pass`]: the particle-shifting velocity, a pass of its own that only scenes
//!   with `terms.shifting` run.
//!
//! Also the per-particle preparations of the pair terms: EOS, P/ρ², artificial-stress factors.

use crate::grid::{Grid, NeighbourCells};
use crate::kernel::Kernel;
use crate::math::Vector;
use crate::model::{Model, Shifting, Viscosity};
use crate::particles::{Kind, Particles, GHOST};
use crate::shared::SharedMut;
use crate::terms::{self, add_pair_terms, Pair, PairConstants, PairInputs, Rates, TermSet};
use rayon::prelude::*;

/// Particles per rayon task: large enough to amortise scheduling, small enough to balance.
const CHUNK: usize = 256;

/// Pressure from density for fluid particles; zero for the others (nozzle buffers keep zero,
/// walls get theirs from [`wall_pass`]), so `p` is fully rewritten and need not be permuted.
pub fn equation_of_state<const D: usize>(model: &Model, p: &mut Particles<D>) {
    let eos = model.eos;
    p.p.par_iter_mut().zip(p.rho_eval.par_iter()).zip(p.kind.par_iter()).for_each(|((pi, &r), &k)| {
        *pi = if k == Kind::Fluid { eos.pressure(r) } else { 0.0 };
    });
}

/// R_i = −λ1 P_i/ρ_i² for P_i < 0, λ2 P_i/ρ_i² otherwise (Monaghan 2000; seed paper §1),
/// from the P/ρ² of [`pressure_over_density2`].
pub fn artificial_stress_factors<const D: usize>(model: &Model, p: &mut Particles<D>) {
    let Some(st) = model.artificial_stress else { return };
    p.stress.par_iter_mut().zip(p.p.par_iter()).zip(p.p_over_rho2.par_iter()).for_each(|((r, &pi), &q)| {
        *r = if pi < 0.0 { -st.lambda1 * q } else { st.lambda2 * q };
    });
}

/// P_i/ρ_i² of every particle, after the EOS and the wall pass have set P and ρ.
pub fn pressure_over_density2<const D: usize>(p: &mut Particles<D>) {
    let mut out = std::mem::take(&mut p.p_over_rho2);
    out.resize(p.len(), 0.0);
    out.par_iter_mut().zip(p.p.par_iter()).zip(p.rho_eval.par_iter()).for_each(|((o, &pi), &rho)| {
        *o = pi / (rho * rho);
    });
    p.p_over_rho2 = out;
}

/// Fills [`Particles::fluid_before`] for the current (sorted) order, in its own buffer.
pub(crate) fn count_fluid_before<const D: usize>(p: &mut Particles<D>) {
    let f = &mut p.fluid_before;
    f.clear();
    f.push(0u32);
    let mut count = 0u32;
    f.extend(p.kind.iter().map(|&k| {
        count += (k == Kind::Fluid) as u32;
        count
    }));
}

/// Adami et al. (2012) wall state: p_w = (Σ_f p_f W + (g − a_w)·Σ_f ρ_f x_wf W) / Σ_f W,
/// ρ_w from the inverse EOS, no-slip velocity 2 v_w − Σ_f v_f W / Σ_f W.
pub fn wall_pass<K: Kernel, const D: usize>(model: &Model, kernel: K, grid: &Grid<D>, p: &mut Particles<D>) {
    let g = Vector::<D>::from_iterator(model.gravity.iter().copied());
    let eos = model.eos;
    let clamp = model.clamp_wall_pressure;
    // A segment holds fluid iff its fluid count is > 0, so walls far from the fluid (most of a
    // tank's) cost a few lookups, not a neighbour loop.
    let fluid_before = &p.fluid_before;
    let has_fluid = |a: u32, b: u32| fluid_before[b as usize] > fluid_before[a as usize];
    // Walls write their own entries of p, ρ_eval, ρ and v_visc in place (no per-step state
    // buffer); they read only fluid entries, so no entry is both read and written.
    let (pp, rho_eval) = (SharedMut::new(&mut p.p), SharedMut::new(&mut p.rho_eval));
    let (rho, v_visc) = (SharedMut::new(&mut p.rho), SharedMut::new(&mut p.v_visc));
    let (x, v, v_eval, kind, p_flags) = (&p.x, &p.v, &p.v_eval, &p.kind, &p.flags);
    (0..kind.len()).into_par_iter().with_min_len(CHUNK).for_each_init(NeighbourCells::default, |cells, w| {
        // A mirror image copies its source's state afterwards (`symmetry`).
        if kind[w] != Kind::Wall || p_flags[w] & GHOST != 0 {
            return;
        }
        let (mut sw, mut spw, mut svw) = (0.0, 0.0, Vector::<D>::zeros());
        let mut srx = Vector::<D>::zeros();
        grid.for_each_neighbor_in(x, w, cells, has_fluid, |j, xwf, r2| {
            if kind[j] != Kind::Fluid {
                return;
            }
            let wk = kernel.w(r2.sqrt());
            sw += wk;
            // SAFETY: j is fluid, and only wall entries are written in this loop.
            let (pj, rj) = unsafe { (pp.read(j), rho_eval.read(j)) };
            spw += pj * wk;
            srx += xwf * (rj * wk);
            svw += v_eval[j] * wk;
        });
        let vw = v[w];
        let (pw, rw, vv) = if sw > 0.0 {
            let mut pw = (spw + g.dot(&srx)) / sw;
            if clamp {
                pw = pw.max(0.0);
            }
            (pw, eos.density(pw), vw * 2.0 - svw / sw)
        } else {
            (0.0, eos.rho0, vw)
        };
        // SAFETY: w is a wall, written by this iteration only and read by no other.
        unsafe {
            pp.write(w, pw);
            rho_eval.write(w, rw);
            rho.write(w, rw);
            v_visc.write(w, vv);
        }
    });
}

/// Shear rate γ̇ = sqrt(½ γ̇:γ̇), γ̇ = ∇v + ∇vᵀ with ∇v_i = Σ_j V_j (v_j − v_i) ⊗ ∇_i W_ij
/// (walls enter with their no-slip velocity), then η_i = clamp(k γ̇^(n−1), η_min, η_max).
pub fn shear_rate_pass<K: Kernel, const D: usize>(model: &Model, kernel: K, grid: &Grid<D>, p: &mut Particles<D>) {
    let n = p.len();
    match model.viscosity {
        Viscosity::Inviscid => p.eta.iter_mut().for_each(|e| *e = 0.0),
        Viscosity::Constant(eta) => p.eta.iter_mut().for_each(|e| *e = eta),
        Viscosity::PowerLaw { k, n: index, min, max } => {
            let mut eta = std::mem::take(&mut p.eta);
            eta.resize(n, 0.0);
            let pr = &*p;
            eta.par_chunks_mut(CHUNK).enumerate().for_each(|(c, out)| {
                let mut cells = NeighbourCells::default();
                for (o, e) in out.iter_mut().enumerate() {
                    let i = c * CHUNK + o;
                    if pr.kind[i] != Kind::Fluid || pr.flags[i] & GHOST != 0 {
                        *e = max;
                        continue;
                    }
                    let vi = pr.v_eval[i];
                    let mut grad = nalgebra::SMatrix::<f64, D, D>::zeros();
                    grid.for_each_neighbor_with(&pr.x, i, &mut cells, |j, xij, r2| {
                        if j == i {
                            return;
                        }
                        let gw = xij * kernel.dw_over_r(r2.sqrt());
                        let vol = pr.m[j] / pr.rho_eval[j];
                        grad += (pr.v_visc[j] - vi) * (gw.transpose() * vol);
                    });
                    let s = grad + grad.transpose();
                    let gdot = (0.5 * s.norm_squared()).sqrt();
                    *e = if gdot > 0.0 {
                        (k * gdot.powf(index - 1.0)).clamp(min, max)
                    } else if index < 1.0 {
                        max
                    } else {
                        min
                    };
                }
            });
            p.eta = eta;
        }
    }
}

/// The force pass as a gather: every fluid particle sums the pair terms over all its
/// neighbours and writes only its own outputs (zero for other kinds). Twice the pair work of
/// [`crate::pairs::force_pass_pairs`]; kept as its reference.
pub fn force_pass_gather<K: Kernel, T: TermSet, const D: usize>(
    c: &PairConstants<D>,
    kernel: K,
    grid: &Grid<D>,
    p: &Particles<D>,
    a: &mut [Vector<D>],
    drho: &mut [f64],
    drift: &mut [Vector<D>],
) {
    let inputs = PairInputs::new(p);
    a.par_chunks_mut(CHUNK).zip(drho.par_chunks_mut(CHUNK)).zip(drift.par_chunks_mut(CHUNK)).enumerate().for_each(
        |(chunk, ((a, drho), drift))| {
            let mut cells = NeighbourCells::default();
            for o in 0..a.len() {
                let i = chunk * CHUNK + o;
                let mut r = Rates::default();
                if inputs.fluid(i) {
                    let own = inputs.side::<T>(c, i);
                    grid.for_each_neighbor_with(&p.x, i, &mut cells, |j, xij, r2| {
                        if j != i {
                            let other = inputs.side::<T>(c, j);
                            let pair = Pair::new::<K, T>(c, kernel, xij, r2, &own, &other);
                            add_pair_terms::<T, D>(c, &pair, &own, &other, &mut r);
                        }
                    });
                    terms::finish(c, &mut r.a, &mut r.drift);
                }
                a[o] = r.a;
                drho[o] = r.drho;
                drift[o] = r.drift;
            }
        },
    );
}

/// Kernel sum below which a particle counts as at a free surface and is not shifted (a full
/// support gives Σ_j V_j W_ij ≈ 1; a flat surface about 0.5).
const SHIFT_SURFACE_KERNEL_SUM: f64 = 0.9;

/// Particle shifting (Sun et al. 2017; Lind et al. 2012): adds to each fluid particle's drift
/// correction u_s,i = −A h U Σ_j [1 + 0.2 (W_ij/W(Δx))⁴] ∇_i W_ij m_j/ρ_j, a velocity down
/// the gradient of particle concentration. Every kind of neighbour counts, so walls and
/// nozzle buffers fill the support; particles with a truncated support keep u_s = 0, or with
/// `tangential_at_surface` (Lind et al. 2012) keep only its part normal to their colour
/// gradient Σ_j V_j ∇_i W_ij: they are evened out along the surface, not moved across it.
///
/// A shifted particle no longer moves with the fluid, so the rates it carries get the
/// convective terms of that relative motion, a_i += (u_s·∇)v and dρ_i/dt += u_s·∇ρ, with
/// first-order SPH gradients Σ_j V_j (f_j − f_i) ∇_i W_ij (walls enter with their no-slip
/// velocity). Without them the shift acts as a velocity diffusion that grows with time.
pub fn shifting_pass<K: Kernel, const D: usize>(
    s: &Shifting,
    kernel: K,
    grid: &Grid<D>,
    p: &Particles<D>,
    a: &mut [Vector<D>],
    drho: &mut [f64],
    drift: &mut [Vector<D>],
) {
    let w0 = kernel.w(0.0);
    a.par_chunks_mut(CHUNK).zip(drho.par_chunks_mut(CHUNK)).zip(drift.par_chunks_mut(CHUNK)).enumerate().for_each(
        |(chunk, ((a, drho), drift))| {
            let mut cells = NeighbourCells::default();
            for o in 0..a.len() {
                let i = chunk * CHUNK + o;
                if p.kind[i] != Kind::Fluid || p.flags[i] & GHOST != 0 {
                    continue;
                }
                let (vi, rho_i) = (p.v_eval[i], p.rho_eval[i]);
                let mut conc = Vector::<D>::zeros();
                let mut grad_v = nalgebra::SMatrix::<f64, D, D>::zeros();
                let mut grad_rho = Vector::<D>::zeros();
                let mut sum = w0 * p.m[i] / rho_i;
                let mut colour = Vector::<D>::zeros();
                grid.for_each_neighbor_with(&p.x, i, &mut cells, |j, xij, r2| {
                    if j == i {
                        return;
                    }
                    let r = r2.sqrt();
                    let vol = p.m[j] / p.rho_eval[j];
                    let w = kernel.w(r);
                    let f = w * s.inv_w_dx;
                    let f2 = f * f;
                    let gw = xij * (kernel.dw_over_r(r) * vol);
                    sum += w * vol;
                    conc += gw * (1.0 + 0.2 * f2 * f2);
                    colour += gw;
                    grad_v += (p.v_visc[j] - vi) * gw.transpose();
                    if p.kind[j] == Kind::Fluid {
                        grad_rho += gw * (p.rho_eval[j] - rho_i);
                    }
                });
                let mut us = conc * -s.scale;
                let shifted = if sum >= SHIFT_SURFACE_KERNEL_SUM {
                    true
                } else if s.tangential_at_surface && colour.norm_squared() > 0.0 {
                    let nrm = colour / colour.norm();
                    us -= nrm * nrm.dot(&us);
                    true
                } else {
                    false
                };
                if shifted {
                    drift[o] += us;
                    a[o] += grad_v * us;
                    drho[o] += grad_rho.dot(&us);
                }
            }
        },
    );
}
