//! The pair terms of the force pass, each written once.
//!
//! A pair (i, j) is described once by a [`Pair`] (distance, x_ij, W and ∇_i W, v_ij and the
//! parts every term of the pair shares), with the two particles as [`Side`]s. Each term is a
//! small function returning its contribution to the particle the pair is seen from ("own"),
//! and [`add_pair_terms`] adds every enabled one in a fixed order. Both loop skeletons call
//! it: the pair pass ([`crate::pairs`]) for i and, through [`Pair::mirrored`], for j; the
//! gather reference ([`crate::physics::force_pass_gather`]) for every particle over all its
//! neighbours.
//!
//! Which optional terms a compiled loop contains is a [`TermSet`] of const flags, chosen at
//! run time by [`dispatch_terms!`], so a scene pays only for what it enabled.

use crate::kernel::Kernel;
use crate::math::Vector;
use crate::model::{ArtificialViscosity, Model};
use crate::particles::{Kind, Particles};
use crate::scene::Slip;

/// Which optional pair terms a compiled force loop contains.
pub trait TermSet: Send + Sync + 'static {
    const STRESS: bool;
    const VISCOSITY: bool;
    const ARTIFICIAL_VISCOSITY: bool;
    const XSPH: bool;
    const DIFFUSION: bool;
    /// Whether any enabled pair term adds to the drift velocity.
    const DRIFT: bool = Self::XSPH;
}

/// A [`TermSet`] from five flags: artificial stress, laminar viscosity, artificial
/// viscosity, XSPH, density diffusion.
pub struct Terms<const S: bool, const V: bool, const A: bool, const X: bool, const DD: bool>;
impl<const S: bool, const V: bool, const A: bool, const X: bool, const DD: bool> TermSet for Terms<S, V, A, X, DD> {
    const STRESS: bool = S;
    const VISCOSITY: bool = V;
    const ARTIFICIAL_VISCOSITY: bool = A;
    const XSPH: bool = X;
    const DIFFUSION: bool = DD;
}

/// `dispatch_terms!(Kernel, model, f, args..)` calls `f::<Kernel, Terms<..>, D>(args..)`
/// with the flags the model enabled: one branch per combination, so each is compiled on its
/// own and a disabled term costs nothing. `D` is the caller's dimension parameter.
macro_rules! dispatch_terms {
    ($k:ty, $m:expr, $f:ident, $($arg:expr),*) => {{
        let m: &$crate::model::Model = &$m;
        let flags = (
            m.artificial_stress.is_some(),
            m.viscosity != $crate::model::Viscosity::Inviscid,
            m.artificial_viscosity.is_some(),
            m.xsph.is_some(),
            m.density_diffusion.is_some(),
        );
        $crate::terms::terms_rec!($k, $f, ($($arg),*), [flags.0, flags.1, flags.2, flags.3, flags.4], [])
    }};
}
pub(crate) use dispatch_terms;

/// Expands `$f::<$k, Terms<..>, D>(args)` for every combination of the runtime flags.
macro_rules! terms_rec {
    ($k:ty, $f:ident, $args:tt, [], [$($b:tt),*]) => {
        $f::<$k, $crate::terms::Terms<$($b),*>, D> $args
    };
    ($k:ty, $f:ident, $args:tt, [$head:expr $(, $rest:expr)*], [$($b:tt),*]) => {
        if $head {
            $crate::terms::terms_rec!($k, $f, $args, [$($rest),*], [$($b,)* true])
        } else {
            $crate::terms::terms_rec!($k, $f, $args, [$($rest),*], [$($b,)* false])
        }
    };
}
pub(crate) use terms_rec;

/// Pair constants of the force loop, resolved from the model.
#[derive(Clone, Copy)]
pub struct PairConstants<const D: usize> {
    pub h: f64,
    pub gravity: Vector<D>,
    pub av_alpha: f64,
    pub av_beta: f64,
    pub eps_h2: f64,
    pub visc_reg: f64,
    /// The laminar viscosity is the Monaghan-Cleary form (else Morris's).
    pub central_viscosity: bool,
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
        let av = m.artificial_viscosity.unwrap_or(ArtificialViscosity { alpha: 0.0, beta: 0.0 });
        let st = m.artificial_stress;
        Self {
            h: m.h,
            gravity: Vector::<D>::from_iterator(m.gravity.iter().copied()),
            av_alpha: av.alpha,
            av_beta: av.beta,
            eps_h2: 0.01 * m.h * m.h,
            visc_reg: 0.01 * m.h * m.h,
            central_viscosity: m.viscous_form == crate::scene::ViscousForm::MonaghanCleary,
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

    /// A particle's P/ρ² as it pushes against a wall or nozzle particle. Clamped walls (the
    /// default) drop the fluid's own tension there, so walls only ever push; unclamped walls
    /// can hold liquid in tension.
    #[inline(always)]
    fn against_wall(&self, p_over_rho2: f64) -> f64 {
        if self.clamp_wall_pressure {
            p_over_rho2.max(0.0)
        } else {
            p_over_rho2
        }
    }
}

/// Outputs of the force pass for one particle: dv/dt, dρ/dt and the drift velocity.
#[derive(Clone, Copy)]
pub struct Rates<const D: usize> {
    pub a: Vector<D>,
    pub drho: f64,
    pub drift: Vector<D>,
}
impl<const D: usize> Default for Rates<D> {
    fn default() -> Self {
        Self { a: Vector::zeros(), drho: 0.0, drift: Vector::zeros() }
    }
}
impl<const D: usize> Rates<D> {
    /// −0.0 everywhere, the exact additive identity (−0 + x = x for every x, where +0 + −0
    /// is +0): a sum started here costs no addition for its first term, which the compiler
    /// may not drop from a sum started at +0.
    #[inline(always)]
    pub fn identity() -> Self {
        Self { a: Vector::repeat(-0.0), drho: -0.0, drift: Vector::repeat(-0.0) }
    }
}

/// One particle of a pair, as the terms read it. Fields of disabled terms are zero.
#[derive(Clone, Copy)]
pub struct Side<const D: usize> {
    pub fluid: bool,
    pub m: f64,
    /// ρ at which the rates are evaluated.
    pub rho: f64,
    /// Velocity at which the rates are evaluated.
    pub v: Vector<D>,
    /// The velocity this particle shows to the viscous term (walls: no-slip extrapolation).
    pub v_visc: Vector<D>,
    /// P/ρ².
    pub p_over_rho2: f64,
    /// Artificial-stress factor R.
    pub stress: f64,
    /// Dynamic viscosity η.
    pub eta: f64,
    /// Sound speed at ρ.
    pub c: f64,
}

/// The particle arrays the pair terms read, all sliced to the particle count.
pub struct PairInputs<'a, const D: usize> {
    m: &'a [f64],
    rho: &'a [f64],
    v: &'a [Vector<D>],
    v_visc: &'a [Vector<D>],
    kind: &'a [Kind],
    p_over_rho2: &'a [f64],
    stress: &'a [f64],
    eta: &'a [f64],
}

impl<'a, const D: usize> PairInputs<'a, D> {
    /// Inlined, so that the compiler sees every slice's length equal the particle count and
    /// checks a neighbour index once, not once per array (called once per particle i).
    #[inline(always)]
    pub fn new(p: &'a Particles<D>) -> Self {
        let n = p.x.len();
        Self {
            m: &p.m[..n],
            rho: &p.rho_eval[..n],
            v: &p.v_eval[..n],
            v_visc: &p.v_visc[..n],
            kind: &p.kind[..n],
            p_over_rho2: &p.p_over_rho2[..n],
            stress: &p.stress[..n],
            eta: &p.eta[..n],
        }
    }

    /// Whether particle `i` is fluid.
    #[inline(always)]
    pub fn fluid(&self, i: usize) -> bool {
        self.kind[i] == Kind::Fluid
    }

    /// Particle `i` as the terms of `T` read it.
    #[inline(always)]
    pub fn side<T: TermSet>(&self, c: &PairConstants<D>, i: usize) -> Side<D> {
        let rho = self.rho[i];
        Side {
            fluid: self.fluid(i),
            m: self.m[i],
            rho,
            v: self.v[i],
            v_visc: if T::VISCOSITY { self.v_visc[i] } else { Vector::zeros() },
            p_over_rho2: self.p_over_rho2[i],
            stress: if T::STRESS { self.stress[i] } else { 0.0 },
            eta: if T::VISCOSITY { self.eta[i] } else { 0.0 },
            c: if T::ARTIFICIAL_VISCOSITY { c.sound_speed(rho) } else { 0.0 },
        }
    }
}

/// One pair as seen from its "own" particle, computed once per pair.
#[derive(Clone, Copy)]
pub struct Pair<const D: usize> {
    pub r2: f64,
    /// x_own − x_other.
    pub x: Vector<D>,
    /// F = (1/r) dW/dr (the same from both sides).
    pub fw: f64,
    /// ∇_own W = x F.
    pub grad_w: Vector<D>,
    /// v_own − v_other.
    pub v: Vector<D>,
    /// v · ∇_own W (the same from both sides).
    pub v_dot_grad_w: f64,
    /// Artificial stress in the pressure bracket, f^n (R_own + R_other).
    pub stress: f64,
    /// Artificial viscosity Π in the pressure bracket.
    pub pi_visc: f64,
    /// Morris factor r² F/(r² + 0.01h²).
    pub morris: f64,
    /// ρ0 g·x/c0² (density diffusion only): the hydrostatic part of ρ_other − ρ_own, with
    /// the sign of x.
    pub hydrostatic_drho: f64,
    /// XSPH weight W/ρ̄ of a fluid pair (zero otherwise).
    pub xsph_w: f64,
}

impl<const D: usize> Pair<D> {
    /// The pair of `own` and `other` at separation `x` = x_own − x_other, |x|² = `r2`.
    #[inline(always)]
    pub fn new<K: Kernel, T: TermSet>(
        c: &PairConstants<D>,
        kernel: K,
        x: Vector<D>,
        r2: f64,
        own: &Side<D>,
        other: &Side<D>,
    ) -> Self {
        let r = r2.sqrt();
        let (w, fw) = if T::STRESS || T::XSPH { kernel.w_and_dw_over_r(r) } else { (0.0, kernel.dw_over_r(r)) };
        let grad_w = x * fw;
        let v = own.v - other.v;
        let stress = if T::STRESS { artificial_stress(c, w, own, other) } else { 0.0 };
        let pi_visc = if T::ARTIFICIAL_VISCOSITY { artificial_viscosity(c, &x, &v, r2, own, other) } else { 0.0 };
        let xsph_w = if T::XSPH && own.fluid && other.fluid { w / (0.5 * (own.rho + other.rho)) } else { 0.0 };
        Pair {
            r2,
            x,
            fw,
            grad_w,
            v,
            v_dot_grad_w: v.dot(&grad_w),
            stress,
            pi_visc,
            morris: r2 * fw / (r2 + c.visc_reg),
            hydrostatic_drho: if T::DIFFUSION { c.hydrostatic_drho.dot(&x) } else { 0.0 },
            xsph_w,
        }
    }

    /// The same pair seen from the other particle: x_ji = −x_ij, ∇_j W = −∇_i W,
    /// v_ji = −v_ij (and the hydrostatic step changes sign); the symmetric parts are shared,
    /// not recomputed.
    #[inline(always)]
    pub fn mirrored(&self) -> Self {
        Pair { x: -self.x, grad_w: -self.grad_w, v: -self.v, hydrostatic_drho: -self.hydrostatic_drho, ..*self }
    }
}

/// Monaghan (2000) artificial stress in the pressure bracket: f^n (R_own + R_other),
/// f = W(r)/W(Δx).
#[inline(always)]
fn artificial_stress<const D: usize>(c: &PairConstants<D>, w: f64, own: &Side<D>, other: &Side<D>) -> f64 {
    c.stress_factor(w) * (own.stress + other.stress)
}

/// Monaghan (1992) artificial viscosity Π for approaching pairs, with μ = h v·x/(r² + 0.01h²)
/// and pair means c̄, ρ̄. The other particle's sound speed is computed only here, for the
/// approaching half of the pairs.
#[inline(always)]
fn artificial_viscosity<const D: usize>(
    c: &PairConstants<D>,
    x: &Vector<D>,
    v: &Vector<D>,
    r2: f64,
    own: &Side<D>,
    other: &Side<D>,
) -> f64 {
    let vx = v.dot(x);
    if vx < 0.0 {
        let mu = c.h * vx / (r2 + c.eps_h2);
        let cbar = 0.5 * (own.c + c.sound_speed(other.rho));
        let rhobar = 0.5 * (own.rho + other.rho);
        (-c.av_alpha * cbar * mu + c.av_beta * mu * mu) / rhobar
    } else {
        0.0
    }
}

/// Continuity (7): m_j v_ij·∇_i W_ij.
#[inline(always)]
pub fn continuity<const D: usize>(pair: &Pair<D>, other: &Side<D>) -> f64 {
    other.m * pair.v_dot_grad_w
}

/// δ-SPH density diffusion between fluid particles: −2δhc0 (ρ_j − ρ_i − Δρ_H) F r²/(r² +
/// 0.01h²) m_j/ρ_j, i.e. 2δhc0 (ρ_j − ρ_i − Δρ_H) (x_ji·∇_iW)/(r² + 0.01h²) m_j/ρ_j, with the
/// hydrostatic difference Δρ_H = ρ0 g·x_ji/c0² taken out so a fluid at rest under gravity is
/// not diffused.
#[inline(always)]
pub fn density_diffusion<const D: usize>(c: &PairConstants<D>, pair: &Pair<D>, own: &Side<D>, other: &Side<D>) -> f64 {
    let d = other.rho - own.rho + pair.hydrostatic_drho;
    -(c.diffusion * d * pair.r2 * pair.fw / (pair.r2 + c.eps_h2) * other.m / other.rho)
}

/// Momentum (13): −m_j (P_i/ρ_i² + P_j/ρ_j² + stress + Π) ∇_i W_ij; against a wall or
/// nozzle particle the own P/ρ² is clamped as [`PairConstants`] says.
#[inline(always)]
pub fn pressure<T: TermSet, const D: usize>(
    c: &PairConstants<D>,
    pair: &Pair<D>,
    own: &Side<D>,
    other: &Side<D>,
) -> Vector<D> {
    let own_p = if other.fluid { own.p_over_rho2 } else { c.against_wall(own.p_over_rho2) };
    let mut bracket = own_p + other.p_over_rho2;
    if T::STRESS {
        bracket += pair.stress;
    }
    if T::ARTIFICIAL_VISCOSITY {
        bracket += pair.pi_visc;
    }
    -(pair.grad_w * (other.m * bracket))
}

/// Laminar viscosity ([`crate::scene::ViscousForm`]): Morris et al. (1997), m_j (η_i + η_j)/(ρ_i
/// ρ_j) v_ij r² F/(r² + 0.01h²), or Monaghan-Cleary, (D + 2) m_j (η_i + η_j)/(ρ_i ρ_j) (v_ij·x)
/// F x/(r² + 0.01h²); a wall shows its no-slip velocity and the own η twice.
#[inline(always)]
pub fn laminar_viscosity<const D: usize>(
    c: &PairConstants<D>,
    pair: &Pair<D>,
    own: &Side<D>,
    other: &Side<D>,
) -> Vector<D> {
    let eta_sum = if other.fluid { own.eta + other.eta } else { 2.0 * own.eta };
    let v = own.v - other.v_visc;
    let coef = other.m * eta_sum / (own.rho * other.rho);
    if c.central_viscosity {
        pair.x * (coef * (D as f64 + 2.0) * v.dot(&pair.x) * pair.fw / (pair.r2 + c.visc_reg))
    } else {
        v * (coef * pair.morris)
    }
}

/// XSPH (12) before the factor ε: −m_j v_ij W_ij/ρ̄_ij, fluid neighbours only.
#[inline(always)]
pub fn xsph<const D: usize>(pair: &Pair<D>, other: &Side<D>) -> Vector<D> {
    -(pair.v * (other.m * pair.xsph_w))
}

/// Every enabled term of the pair for `own`, a fluid particle, added to `acc` term by term
/// in this fixed order (both loop skeletons rely on it for their bit patterns).
#[inline(always)]
pub fn add_pair_terms<T: TermSet, const D: usize>(
    c: &PairConstants<D>,
    pair: &Pair<D>,
    own: &Side<D>,
    other: &Side<D>,
    acc: &mut Rates<D>,
) {
    acc.drho += continuity(pair, other);
    if T::DIFFUSION && other.fluid {
        acc.drho += density_diffusion(c, pair, own, other);
    }
    acc.a += pressure::<T, D>(c, pair, own, other);
    if T::VISCOSITY && (other.fluid || c.no_slip) {
        acc.a += laminar_viscosity(c, pair, own, other);
    }
    if T::XSPH && other.fluid {
        acc.drift += xsph(pair, other);
    }
}

/// Gravity and the XSPH factor ε, applied once to a fluid particle's summed pair terms.
#[inline(always)]
pub fn finish<const D: usize>(c: &PairConstants<D>, a: &mut Vector<D>, drift: &mut Vector<D>) {
    *a += c.gravity;
    *drift *= c.xsph_eps;
}
