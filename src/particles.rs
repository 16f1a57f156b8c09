//! Particle storage: struct of arrays, kept in cell order (the grid's permutation is applied
//! to every array each rebuild so that neighbours sit close in memory).

use crate::math::Vector;
use rayon::prelude::*;

/// What a particle is. The byte values are those of checkpoints, VTU frames and Python's
/// `Simulation.kind`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum Kind {
    Fluid = 0,
    /// A wall (boundary) particle.
    Wall = 1,
    /// A nozzle buffer particle: moving at the jet speed, ρ0 and zero pressure, it becomes
    /// fluid when it crosses the nozzle's exit plane.
    Inlet = 2,
}

impl Kind {
    /// The kind stored as byte `b`, if it is one.
    pub fn from_u8(b: u8) -> Option<Kind> {
        match b {
            0 => Some(Kind::Fluid),
            1 => Some(Kind::Wall),
            2 => Some(Kind::Inlet),
            _ => None,
        }
    }

    /// The name error messages use.
    pub fn name(self) -> &'static str {
        match self {
            Kind::Fluid => "fluid",
            Kind::Wall => "wall",
            Kind::Inlet => "nozzle buffer",
        }
    }
}

/// `flags` bit: the particle has passed through the impingement region (see `Probes`).
pub const POST_IMPINGEMENT: u8 = 1;
/// `flags` bit: a mirror image of a symmetry plane (`symmetry`), which exists only inside a
/// rate evaluation; passes skip computing what such a particle copies from its source.
pub const GHOST: u8 = 2;

#[derive(Clone, Debug, Default)]
pub struct Particles<const D: usize> {
    /// Position.
    pub x: Vec<Vector<D>>,
    /// Velocity: v_n between steps, v_{n+½} inside one. Walls: their prescribed velocity.
    pub v: Vec<Vector<D>>,
    /// Velocity at which the rates are evaluated (predicted v_{n+1}).
    pub v_eval: Vec<Vector<D>>,
    /// Velocity walls show to the viscous term (Adami's no-slip extrapolation); fluid: v_eval.
    pub v_visc: Vec<Vector<D>>,
    /// Acceleration dv/dt from the last evaluation.
    pub a: Vec<Vector<D>>,
    /// Drift velocity added to v when positions advance, from the last evaluation: the XSPH
    /// correction, plus the shifting velocity when shifting is enabled.
    pub drift: Vec<Vector<D>>,
    /// Density: ρ_n between steps, ρ_{n+½} inside one. Walls: extrapolated.
    pub rho: Vec<f64>,
    /// Density at which the rates are evaluated (predicted ρ_{n+1}).
    pub rho_eval: Vec<f64>,
    /// dρ/dt from the last evaluation.
    pub drho: Vec<f64>,
    /// Pressure at the last evaluation.
    pub p: Vec<f64>,
    /// P/ρ² at the last evaluation (the pressure term of each pair, computed once per
    /// particle instead of once per pair); rewritten, and resized, by every evaluation.
    pub p_over_rho2: Vec<f64>,
    /// Fluid particles before each index (n + 1 entries), rewritten by every evaluation:
    /// [a, b) holds fluid iff `fluid_before[b] > fluid_before[a]`, so the wall and pair passes
    /// skip neighbour ranges without fluid unread.
    pub fluid_before: Vec<u32>,
    pub m: Vec<f64>,
    /// Dynamic viscosity of each particle at the last evaluation.
    pub eta: Vec<f64>,
    /// Artificial-stress factor R_i at the last evaluation.
    pub stress: Vec<f64>,
    pub kind: Vec<Kind>,
    /// Stable identity (creation order), permuted with the particles.
    pub id: Vec<u64>,
    /// 1 + index of the nozzle a particle came from; 0 for particles of blocks and walls.
    pub origin: Vec<u16>,
    /// Bit flags such as [`POST_IMPINGEMENT`].
    pub flags: Vec<u8>,
    /// The id the next particle gets.
    pub next_id: u64,
}

/// Reusable buffers for permuting arrays without allocating each step.
#[derive(Clone, Debug, Default)]
pub struct PermuteScratch<const D: usize> {
    vec: Vec<Vector<D>>,
    /// 8-byte words: f64 arrays (as bits) and ids share one buffer.
    w8: Vec<u64>,
    kind: Vec<Kind>,
    flags: Vec<u8>,
    origin: Vec<u16>,
}

/// Applies `f` (a closure-like expression over `v`, any array's Vec) to every per-particle array.
macro_rules! every_array {
    ($p:ident, |$v:ident| $e:expr) => {{
        {
            let $v = &mut $p.x;
            $e;
        }
        {
            let $v = &mut $p.v;
            $e;
        }
        {
            let $v = &mut $p.v_eval;
            $e;
        }
        {
            let $v = &mut $p.v_visc;
            $e;
        }
        {
            let $v = &mut $p.a;
            $e;
        }
        {
            let $v = &mut $p.drift;
            $e;
        }
        {
            let $v = &mut $p.rho;
            $e;
        }
        {
            let $v = &mut $p.rho_eval;
            $e;
        }
        {
            let $v = &mut $p.drho;
            $e;
        }
        {
            let $v = &mut $p.p;
            $e;
        }
        {
            let $v = &mut $p.p_over_rho2;
            $e;
        }
        {
            let $v = &mut $p.m;
            $e;
        }
        {
            let $v = &mut $p.eta;
            $e;
        }
        {
            let $v = &mut $p.stress;
            $e;
        }
        {
            let $v = &mut $p.kind;
            $e;
        }
        {
            let $v = &mut $p.id;
            $e;
        }
        {
            let $v = &mut $p.origin;
            $e;
        }
        {
            let $v = &mut $p.flags;
            $e;
        }
    }};
}

fn permute<T: Copy + Send + Sync>(v: &mut Vec<T>, perm: &[u32], scratch: &mut Vec<T>) {
    scratch.clear();
    scratch.par_extend(perm.par_iter().map(|&i| v[i as usize]));
    std::mem::swap(v, scratch);
}

/// As [`permute`] for f64 through a u64 scratch (gather the bits, copy back), so that f64
/// arrays and the u64 ids need one 8-byte buffer between them.
fn permute_f64(v: &mut [f64], perm: &[u32], scratch: &mut Vec<u64>) {
    scratch.clear();
    scratch.par_extend(perm.par_iter().map(|&i| v[i as usize].to_bits()));
    v.par_iter_mut().zip(scratch.par_iter()).for_each(|(a, &b)| *a = f64::from_bits(b));
}

impl<const D: usize> Particles<D> {
    /// Each particle's volume m/ρ.
    pub fn volumes(&self) -> Vec<f64> {
        self.m.iter().zip(&self.rho).map(|(m, rho)| m / rho).collect()
    }

    pub fn len(&self) -> usize {
        self.x.len()
    }
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// Append one particle with everything derived left at zero.
    pub fn push(&mut self, x: Vector<D>, v: Vector<D>, rho: f64, m: f64, kind: Kind) {
        self.push_from(x, v, rho, m, kind, 0);
    }

    /// Append one particle that came from source `origin` (1 + nozzle index, 0 for none).
    pub fn push_from(&mut self, x: Vector<D>, v: Vector<D>, rho: f64, m: f64, kind: Kind, origin: u16) {
        let id = self.next_id;
        self.next_id += 1;
        self.origin.push(origin);
        self.flags.push(0);
        self.x.push(x);
        self.v.push(v);
        self.v_eval.push(v);
        self.v_visc.push(v);
        self.a.push(Vector::zeros());
        self.drift.push(Vector::zeros());
        self.rho.push(rho);
        self.rho_eval.push(rho);
        self.drho.push(0.0);
        self.p.push(0.0);
        self.m.push(m);
        self.eta.push(0.0);
        self.stress.push(0.0);
        self.kind.push(kind);
        self.id.push(id);
    }

    /// Reorder the arrays that carry state across a rebuild. The rest are rewritten for every
    /// particle by the evaluation that follows each rebuild, so they are not moved: `a`, `drho`,
    /// `drift` (force pass), `p` (EOS and walls), `eta` (shear-rate pass), `stress` (only read
    /// when artificial stress is on, which recomputes it) and `v_visc` (a copy of `v_eval`).
    pub fn apply_permutation(&mut self, perm: &[u32], s: &mut PermuteScratch<D>) {
        permute(&mut self.x, perm, &mut s.vec);
        permute(&mut self.v, perm, &mut s.vec);
        permute(&mut self.v_eval, perm, &mut s.vec);
        permute_f64(&mut self.rho, perm, &mut s.w8);
        permute_f64(&mut self.rho_eval, perm, &mut s.w8);
        permute_f64(&mut self.m, perm, &mut s.w8);
        permute(&mut self.kind, perm, &mut s.kind);
        permute(&mut self.id, perm, &mut s.w8);
        permute(&mut self.origin, perm, &mut s.origin);
        permute(&mut self.flags, perm, &mut s.flags);
        self.v_visc.par_iter_mut().zip(self.v_eval.par_iter()).for_each(|(a, b)| *a = *b);
    }

    /// Keep only the particles with `keep[i]`, in order.
    pub fn retain(&mut self, keep: &[bool]) {
        fn r<T>(v: &mut Vec<T>, keep: &[bool]) {
            let mut k = keep.iter();
            v.retain(|_| *k.next().unwrap_or(&true));
        }
        every_array!(self, |v| r(v, keep));
    }

    /// Keep the first `n` particles.
    pub fn truncate(&mut self, n: usize) {
        every_array!(self, |v| v.truncate(n));
    }

    pub fn count(&self, kind: Kind) -> usize {
        self.kind.iter().filter(|&&k| k == kind).count()
    }
}
