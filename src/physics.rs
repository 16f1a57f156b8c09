//! The neighbour passes of one rate evaluation, each bit-identical for any thread count: the
//! gathers, in which every particle writes only its own outputs, and the force pass, which
//! visits each pair once ([`crate::pairs`]).
//!
//! * [`wall_pass`]: Adami, Hu & Adams (2012) wall state (pressure, density, no-slip velocity)
//!   extrapolated from the fluid.
//! * [`shear_rate_pass`]: power-law apparent viscosity from an SPH velocity gradient.
//! * [`force_pass`]: the fused pass — continuity (7), momentum (13) with pressure, artificial
//!   stress, Morris viscosity and artificial viscosity, and XSPH (12). The terms are chosen at
//!   compile time through [`TermSet`], so a scene pays only for what it enabled. Its gather
//!   form, [`force_pass_gather`], is the reference the pair pass is tested against.
//! * [`shifting_pass`]: the particle-shifting velocity, a pass of its own that only scenes
//!   with `terms.shifting` run.

use crate::grid::{Grid, NeighbourCells, Vector};
use crate::kernel::Kernel;
use crate::model::{Model, Shifting, Viscosity};
use crate::particles::{Particles, FLUID, WALL};
use crate::scene::Slip;
use rayon::prelude::*;

/// Which optional pair terms a compiled force loop contains.
pub trait TermSet: Send + Sync + 'static {
    const STRESS: bool;
    const VISCOSITY: bool;
    const ARTIFICIAL_VISCOSITY: bool;
    const XSPH: bool;
    const DIFFUSION: bool;
}

/// A [`TermSet`] from four flags: artificial stress, laminar viscosity, artificial viscosity, XSPH.
pub struct Terms<const S: bool, const V: bool, const A: bool, const X: bool, const DD: bool>;
impl<const S: bool, const V: bool, const A: bool, const X: bool, const DD: bool> TermSet for Terms<S, V, A, X, DD> {
    const STRESS: bool = S;
    const VISCOSITY: bool = V;
    const ARTIFICIAL_VISCOSITY: bool = A;
    const XSPH: bool = X;
    const DIFFUSION: bool = DD;
}

/// Particles per rayon task: large enough to amortise scheduling, small enough to balance.
const CHUNK: usize = 256;

/// Pair constants of the force loop, resolved from the model.
#[derive(Clone, Copy)]
pub struct PairConstants<const D: usize> {
    pub h: f64,
    pub gravity: Vector<D>,
    pub av_alpha: f64,
    pub av_beta: f64,
    pub eps_h2: f64,
    pub visc_reg: f64,
    pub stress_exponent: f64,
    pub stress_inv_w_dx: f64,
    pub xsph_eps: f64,
    pub no_slip: bool,
    pub c0: f64,
    pub inv_rho0: f64,
    pub gamma7: bool,
    pub gamma: f64,
    pub clamp_wall_pressure: bool,
    /// 2 δ h c0 of the density-diffusion term.
    pub diffusion: f64,
    /// ρ0 g / c0²: the hydrostatic density gradient removed from the diffused difference.
    pub hydrostatic_drho: Vector<D>,
}

impl<const D: usize> PairConstants<D> {
    pub fn new(m: &Model) -> Self {
        let av = m.artificial_viscosity.unwrap_or(crate::model::ArtificialViscosity { alpha: 0.0, beta: 0.0 });
        let st = m.artificial_stress;
        Self {
            h: m.h,
            gravity: Vector::<D>::from_iterator(m.gravity.iter().copied()),
            av_alpha: av.alpha,
            av_beta: av.beta,
            eps_h2: 0.01 * m.h * m.h,
            visc_reg: 0.01 * m.h * m.h,
            stress_exponent: st.map_or(4.0, |s| s.exponent),
            stress_inv_w_dx: st.map_or(0.0, |s| s.inv_w_dx),
            xsph_eps: m.xsph.unwrap_or(0.0),
            no_slip: m.slip == Slip::NoSlip,
            c0: m.eos.c0,
            inv_rho0: 1.0 / m.eos.rho0,
            gamma7: m.eos.gamma == 7.0,
            gamma: m.eos.gamma,
            clamp_wall_pressure: m.clamp_wall_pressure,
            diffusion: 2.0 * m.density_diffusion.unwrap_or(0.0) * m.h * m.eos.c0,
            hydrostatic_drho: Vector::<D>::from_iterator(m.gravity.iter().copied())
                * (m.eos.rho0 / (m.eos.c0 * m.eos.c0)),
        }
    }

    /// Sound speed c0 (ρ/ρ0)^((γ−1)/2).
    #[inline(always)]
    pub(crate) fn sound_speed(&self, rho: f64) -> f64 {
        let r = rho * self.inv_rho0;
        if self.gamma7 {
            self.c0 * r * r * r
        } else {
            self.c0 * r.powf(0.5 * (self.gamma - 1.0))
        }
    }

    /// f^n_s with f = W(r)/W(Δx); integer exponent 4 avoids powf.
    #[inline(always)]
    pub(crate) fn stress_factor(&self, w: f64) -> f64 {
        let f = w * self.stress_inv_w_dx;
        if self.stress_exponent == 4.0 {
            let f2 = f * f;
            f2 * f2
        } else {
            f.powf(self.stress_exponent)
        }
    }
}

/// Pressure from density for fluid particles; zero for the others (nozzle buffers keep zero,
/// walls get theirs from [`wall_pass`]), so `p` is fully rewritten and need not be permuted.
pub fn equation_of_state<const D: usize>(model: &Model, p: &mut Particles<D>) {
    let eos = model.eos;
    p.p.par_iter_mut().zip(p.rho_eval.par_iter()).zip(p.kind.par_iter()).for_each(|((pi, &r), &k)| {
        *pi = if k == FLUID { eos.pressure(r) } else { 0.0 };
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
        count += (k == FLUID) as u32;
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
    let (x, v, v_eval, kind) = (&p.x, &p.v, &p.v_eval, &p.kind);
    (0..kind.len()).into_par_iter().with_min_len(CHUNK).for_each_init(NeighbourCells::default, |cells, w| {
        if kind[w] != WALL {
            return;
        }
        let (mut sw, mut spw, mut svw) = (0.0, 0.0, Vector::<D>::zeros());
        let mut srx = Vector::<D>::zeros();
        grid.for_each_neighbor_in(x, w, cells, has_fluid, |j, xwf, r2| {
            if kind[j] != FLUID {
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

/// A slice that parallel iterations write at disjoint indices (each index by at most one
/// iteration, and never read by another while it may be written).
#[derive(Clone, Copy)]
pub(crate) struct SharedMut<T> {
    ptr: *mut T,
    len: usize,
}
unsafe impl<T: Send> Send for SharedMut<T> {}
unsafe impl<T: Send> Sync for SharedMut<T> {}
impl<T: Copy> SharedMut<T> {
    pub(crate) fn new(v: &mut [T]) -> Self {
        Self { ptr: v.as_mut_ptr(), len: v.len() }
    }
    /// # Safety
    /// No other iteration writes index `i` during the loop.
    #[inline(always)]
    pub(crate) unsafe fn read(&self, i: usize) -> T {
        assert!(i < self.len);
        unsafe { self.ptr.add(i).read() }
    }
    /// # Safety
    /// Index `i` is written by this iteration only and read by no other.
    #[inline(always)]
    pub(crate) unsafe fn write(&self, i: usize, v: T) {
        assert!(i < self.len);
        unsafe { self.ptr.add(i).write(v) }
    }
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
                    if pr.kind[i] != FLUID {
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

/// Outputs of the fused force pass for one particle.
#[derive(Clone, Copy)]
struct Rates<const D: usize> {
    pub a: Vector<D>,
    pub drho: f64,
    pub xsph: Vector<D>,
}
impl<const D: usize> Default for Rates<D> {
    fn default() -> Self {
        Self { a: Vector::zeros(), drho: 0.0, xsph: Vector::zeros() }
    }
}

/// The fused pass: dρ/dt, dv/dt and the XSPH correction of every fluid particle, written
/// straight into `a`, `drho` and `xsph` (zero for other kinds), with no per-step buffer.
/// Runs [`crate::pairs::force_pass_pairs`], each pair once; [`force_pass_gather`] is the
/// reference it is tested against.
pub fn force_pass<K: Kernel, T: TermSet, const D: usize>(
    c: &PairConstants<D>,
    kernel: K,
    grid: &Grid<D>,
    p: &Particles<D>,
    a: &mut [Vector<D>],
    drho: &mut [f64],
    xsph: &mut [Vector<D>],
) {
    crate::pairs::force_pass_pairs::<K, T, D>(c, kernel, grid, p, a, drho, xsph)
}

/// The fused pass as a gather: every fluid particle sums over all its neighbours and writes
/// only its own outputs. Twice the pair work of [`force_pass`]; kept as its reference.
pub fn force_pass_gather<K: Kernel, T: TermSet, const D: usize>(
    c: &PairConstants<D>,
    kernel: K,
    grid: &Grid<D>,
    p: &Particles<D>,
    a: &mut [Vector<D>],
    drho: &mut [f64],
    xsph: &mut [Vector<D>],
) {
    a.par_chunks_mut(CHUNK).zip(drho.par_chunks_mut(CHUNK)).zip(xsph.par_chunks_mut(CHUNK)).enumerate().for_each(
        |(chunk, ((a, drho), xsph))| {
            let mut cells = NeighbourCells::default();
            for o in 0..a.len() {
                let i = chunk * CHUNK + o;
                let r = if p.kind[i] == FLUID {
                    particle_rates::<K, T, D>(c, kernel, grid, p, i, &mut cells)
                } else {
                    Rates::default()
                };
                a[o] = r.a;
                drho[o] = r.drho;
                xsph[o] = r.xsph;
            }
        },
    );
}

#[inline(always)]
fn particle_rates<K: Kernel, T: TermSet, const D: usize>(
    c: &PairConstants<D>,
    kernel: K,
    grid: &Grid<D>,
    p: &Particles<D>,
    i: usize,
    cells: &mut NeighbourCells,
) -> Rates<D> {
    let vi = p.v_eval[i];
    let rho_i = p.rho_eval[i];
    let pi_term = p.p_over_rho2[i];
    // With clamped walls (the default) the fluid's own tension is dropped against a wall too,
    // so walls only ever push; unclamped walls can hold liquid in tension.
    let pi_term_wall = if c.clamp_wall_pressure { pi_term.max(0.0) } else { pi_term };
    let r_i = if T::STRESS { p.stress[i] } else { 0.0 };
    let eta_i = if T::VISCOSITY { p.eta[i] } else { 0.0 };
    let c_i = if T::ARTIFICIAL_VISCOSITY { c.sound_speed(rho_i) } else { 0.0 };
    let mut a = Vector::<D>::zeros();
    let mut drho = 0.0;
    let mut xs = Vector::<D>::zeros();
    // Every neighbour index is below x.len(): slicing the arrays to that length lets the
    // compiler drop their bounds checks in the loop.
    let n = p.x.len();
    let (m, rho_e, v_e, kind, prho2) = (&p.m[..n], &p.rho_eval[..n], &p.v_eval[..n], &p.kind[..n], &p.p_over_rho2[..n]);
    grid.for_each_neighbor_with(&p.x, i, cells, |j, xij, r2| {
        if j == i {
            return;
        }
        let r = r2.sqrt();
        let fw = kernel.dw_over_r(r);
        let gw = xij * fw;
        let m_j = m[j];
        let rho_j = rho_e[j];
        let vij = vi - v_e[j];
        let fluid_j = kind[j] == FLUID;
        // Continuity (7).
        drho += m_j * vij.dot(&gw);
        // δ-SPH: 2δhc0 (ρ_j − ρ_i − Δρ_H) (x_ji·∇_iW)/(r² + 0.01h²) m_j/ρ_j, where the
        // hydrostatic difference Δρ_H = ρ0 g·x_ji/c0² is taken out so a fluid at rest under
        // gravity is not diffused (fluid pairs only: wall densities are extrapolated).
        if T::DIFFUSION && fluid_j {
            let drho_dyn = rho_j - rho_i + c.hydrostatic_drho.dot(&xij);
            drho -= c.diffusion * drho_dyn * r2 * fw / (r2 + c.eps_h2) * m_j / rho_j;
        }
        // Pressure bracket of (13), with artificial stress and Π_ij inside it.
        let mut bracket = if fluid_j { pi_term } else { pi_term_wall } + prho2[j];
        if T::STRESS {
            bracket += c.stress_factor(kernel.w(r)) * (r_i + p.stress[j]);
        }
        if T::ARTIFICIAL_VISCOSITY {
            let vx = vij.dot(&xij);
            if vx < 0.0 {
                let mu = c.h * vx / (r2 + c.eps_h2);
                let cbar = 0.5 * (c_i + c.sound_speed(rho_j));
                let rhobar = 0.5 * (rho_i + rho_j);
                bracket += (-c.av_alpha * cbar * mu + c.av_beta * mu * mu) / rhobar;
            }
        }
        a -= gw * (m_j * bracket);
        // Morris et al. (1997) laminar viscosity; walls show their no-slip velocity.
        if T::VISCOSITY && (fluid_j || c.no_slip) {
            let eta_sum = if fluid_j { eta_i + p.eta[j] } else { 2.0 * eta_i };
            let vv = vi - p.v_visc[j];
            a += vv * (m_j * eta_sum / (rho_i * rho_j) * r2 * fw / (r2 + c.visc_reg));
        }
        // XSPH (12), fluid neighbours only.
        if T::XSPH && fluid_j {
            xs -= vij * (m_j * kernel.w(r) / (0.5 * (rho_i + rho_j)));
        }
    });
    Rates { a: a + c.gravity, drho, xsph: xs * c.xsph_eps }
}

/// Kernel sum below which a particle counts as at a free surface and is not shifted (a full
/// support gives Σ_j V_j W_ij ≈ 1; a flat surface about 0.5).
const SHIFT_SURFACE_KERNEL_SUM: f64 = 0.9;

/// Particle shifting (Sun et al. 2017; Lind et al. 2012): adds to each fluid particle's drift
/// correction u_s,i = −A h U Σ_j [1 + 0.2 (W_ij/W(Δx))⁴] ∇_i W_ij m_j/ρ_j, a velocity down
/// the gradient of particle concentration. Every kind of neighbour counts, so walls and
/// nozzle buffers fill the support; particles with a truncated support keep u_s = 0.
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
                if p.kind[i] != FLUID {
                    continue;
                }
                let (vi, rho_i) = (p.v_eval[i], p.rho_eval[i]);
                let mut conc = Vector::<D>::zeros();
                let mut grad_v = nalgebra::SMatrix::<f64, D, D>::zeros();
                let mut grad_rho = Vector::<D>::zeros();
                let mut sum = w0 * p.m[i] / rho_i;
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
                    grad_v += (p.v_visc[j] - vi) * gw.transpose();
                    if p.kind[j] == FLUID {
                        grad_rho += gw * (p.rho_eval[j] - rho_i);
                    }
                });
                if sum >= SHIFT_SURFACE_KERNEL_SUM {
                    let us = conc * -s.scale;
                    drift[o] += us;
                    a[o] += grad_v * us;
                    drho[o] += grad_rho.dot(&us);
                }
            }
        },
    );
}
