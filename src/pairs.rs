//! The force pass visiting every pair once (Newton's third law): the pair (i, j) is set up
//! once from the lower index and its terms ([`crate::terms`]) are added to both particles. Against the gather pass
//! ([`crate::physics::force_pass_gather`], which every particle runs over all its neighbours)
//! it halves the distance tests and the shared part of each pair's work.
//!
//! A pair's second particle lies in the same slab of cell layers as the first or in the next
//! one, or across a periodic last axis in the last slab ([`Grid::slab_plan`]). So the slabs run
//! in classes, one class after another, the slabs of a class in parallel: even and odd slabs,
//! or, on a periodic last axis, slab index mod 3. Each slab runs in index order. Every particle
//! therefore receives its terms in an order fixed by the grid alone: the result is the same for
//! any thread count, and equals the gather pass's to round-off (the sums run in another order).

use crate::grid::{Grid, NeighbourCells};
use crate::kernel::Kernel;
use crate::math::Vector;
use crate::particles::{Kind, Particles, GHOST};
use crate::shared::SharedMut;
use crate::symmetry::{GhostPair, Ghosts};
use crate::terms::{self, add_pair_terms, Pair, PairConstants, PairInputs, Rates, TermSet};
use rayon::prelude::*;

/// dρ/dt, dv/dt and the drift velocity (XSPH) of every fluid particle (zero for other kinds),
/// as [`crate::physics::force_pass_gather`] computes them.
pub fn force_pass_pairs<K: Kernel, T: TermSet, const D: usize>(
    c: &PairConstants<D>,
    kernel: K,
    grid: &Grid<D>,
    p: &Particles<D>,
    a: &mut [Vector<D>],
    drho: &mut [f64],
    drift: &mut [Vector<D>],
    ghosts: &Ghosts<D>,
) {
    let planes = ghosts.any();
    a.par_iter_mut().for_each(|v| *v = Vector::<D>::zeros());
    drho.par_iter_mut().for_each(|v| *v = 0.0);
    drift.par_iter_mut().for_each(|v| *v = Vector::<D>::zeros());
    // A wall or nozzle particle has terms to give only to fluid, so its segments without fluid
    // above it are skipped unread.
    let fluid_before = &p.fluid_before[..];
    assert_eq!(fluid_before.len(), p.x.len() + 1, "Particles::fluid_before is stale: evaluate first");
    let slabs = grid.slabs();
    let out = Outputs { a: SharedMut::new(a), drho: SharedMut::new(drho), drift: SharedMut::new(drift) };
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
                // A mirror image pairs only with real particles: the terms between two images
                // would go to images alone, whose rates are discarded.
                let fluid = p.kind[i] == Kind::Fluid;
                let ghost = p.flags[i] & GHOST != 0;
                let args = (c, kernel, grid, p, i, fluid_before, &mut cells, &out, ghosts);
                unsafe {
                    match (fluid, ghost, planes) {
                        (true, false, false) => particle_pairs::<K, T, D, true, false, false>(args),
                        (false, false, false) => particle_pairs::<K, T, D, false, false, false>(args),
                        (true, false, true) => particle_pairs::<K, T, D, true, false, true>(args),
                        (false, false, true) => particle_pairs::<K, T, D, false, false, true>(args),
                        (true, true, _) => particle_pairs::<K, T, D, true, true, true>(args),
                        (false, true, _) => particle_pairs::<K, T, D, false, true, true>(args),
                    }
                }
            }
        });
    }
    ghosts.fold_into_sources(|k| p.kind[k] == Kind::Fluid, a, drho, drift);
    // Gravity and the XSPH factor, as the gather pass applies them to its sums.
    a.par_iter_mut().zip(drift.par_iter_mut()).zip(p.kind.par_iter()).for_each(|((a, d), &k)| {
        if k == Kind::Fluid {
            terms::finish(c, a, d);
        }
    });
}

struct Outputs<const D: usize> {
    a: SharedMut<Vector<D>>,
    drho: SharedMut<f64>,
    drift: SharedMut<Vector<D>>,
}

impl<const D: usize> Outputs<D> {
    /// Adds `r` to particle `k`'s outputs.
    ///
    /// # Safety
    /// No other thread writes or reads the outputs of `k` meanwhile.
    #[inline(always)]
    unsafe fn add<T: TermSet>(&self, k: usize, r: &Rates<D>) {
        unsafe {
            self.drho.write(k, self.drho.read(k) + r.drho);
            self.a.write(k, self.a.read(k) + r.a);
            if T::DRIFT {
                self.drift.write(k, self.drift.read(k) + r.drift);
            }
        }
    }
}

/// The arguments of [`particle_pairs`]: the pass's inputs and outputs, particle i and a
/// scratch cell list.
type PairArgs<'a, K, const D: usize> = (
    &'a PairConstants<D>,
    K,
    &'a Grid<D>,
    &'a Particles<D>,
    usize,
    &'a [u32],
    &'a mut NeighbourCells,
    &'a Outputs<D>,
    &'a Ghosts<D>,
);

/// The pairs (i, j > i): i's terms summed here and added once, j's added pair by pair.
/// `FLUID_I` is whether i is fluid, `GHOST_I` whether it is a mirror image (which pairs with
/// real particles only), `PLANES` whether this evaluation has mirror images at all (a real i
/// then tests each j for one, see [`GhostPair`]).
///
/// # Safety
/// No other thread writes or reads the outputs of i or of any neighbour j > i meanwhile.
#[inline(always)]
unsafe fn particle_pairs<
    K: Kernel,
    T: TermSet,
    const D: usize,
    const FLUID_I: bool,
    const GHOST_I: bool,
    const PLANES: bool,
>(
    (c, kernel, grid, p, i, fluid_before, cells, out, ghosts): PairArgs<'_, K, D>,
) {
    let inputs = PairInputs::new(p);
    let own_i = terms::Side { fluid: FLUID_I, ..inputs.side::<T>(c, i) };
    let mut acc_i = Rates::default();
    // A ghost i's terms from pairs whose twin gives them to its source are dropped here.
    let mut dropped = Rates::default();
    let keep = |a: u32, b: u32| FLUID_I || fluid_before[b as usize] > fluid_before[a as usize];
    grid.for_each_neighbor_above(&p.x, i, cells, keep, |j, xij, r2| {
        let (mut acc, mut add_j) = (&mut acc_i, true);
        if GHOST_I {
            if p.flags[j] & GHOST != 0 {
                return;
            }
            match ghosts.pair_rule(&p.id, j, i) {
                GhostPair::Both => {}
                GhostPair::RealOnly => acc = &mut dropped,
                GhostPair::Skip => return,
            }
        } else if PLANES && p.flags[j] & GHOST != 0 {
            match ghosts.pair_rule(&p.id, i, j) {
                GhostPair::Both => {}
                GhostPair::RealOnly => add_j = false,
                GhostPair::Skip => return,
            }
        }
        // j's kind is tested once and each case compiled apart (as i's is), so the terms see
        // it as a constant: the fluid-fluid pair carries no wall clamp or kind test.
        // SAFETY: the caller's contract, passed on.
        if inputs.fluid(j) {
            unsafe { pair_terms::<K, T, D, FLUID_I, true>(c, kernel, &inputs, &own_i, acc, j, xij, r2, out, add_j) }
        } else if FLUID_I {
            unsafe { pair_terms::<K, T, D, FLUID_I, false>(c, kernel, &inputs, &own_i, acc, j, xij, r2, out, add_j) }
        }
    });
    if FLUID_I {
        // SAFETY: as above, for i.
        unsafe { out.add::<T>(i, &acc_i) };
    }
}

/// One pair (i, j > i) of [`particle_pairs`], j's kind known: its terms added to i's sum
/// (`FLUID_I`) and to j's outputs (`FLUID_J`, and `add_j`: false for a ghost j whose terms
/// its source gets from the twin pair).
///
/// # Safety
/// As [`particle_pairs`], for j.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
unsafe fn pair_terms<K: Kernel, T: TermSet, const D: usize, const FLUID_I: bool, const FLUID_J: bool>(
    c: &PairConstants<D>,
    kernel: K,
    inputs: &PairInputs<'_, D>,
    own_i: &terms::Side<D>,
    acc_i: &mut Rates<D>,
    j: usize,
    xij: Vector<D>,
    r2: f64,
    out: &Outputs<D>,
    add_j: bool,
) {
    let side_j = terms::Side { fluid: FLUID_J, ..inputs.side::<T>(c, j) };
    let pair = Pair::new::<K, T>(c, kernel, xij, r2, own_i, &side_j);
    if FLUID_I {
        add_pair_terms::<T, D>(c, &pair, own_i, &side_j, acc_i);
    }
    if FLUID_J && add_j {
        let mut acc_j = Rates::identity();
        add_pair_terms::<T, D>(c, &pair.mirrored(), &side_j, own_i, &mut acc_j);
        // SAFETY: j's outputs are this slab pair's alone (the caller's contract).
        unsafe { out.add::<T>(j, &acc_j) };
    }
}
