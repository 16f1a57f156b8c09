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
//!
//! With symmetry planes the mirror images sort after all real particles (the grid's second
//! layer, [`Grid::rebuild_with_images`]) and the slabs hold real particles only. A real i's
//! neighbours above it are then the real ones above and all of its images; for an image j only
//! i's side of the pair is computed (an image's rates would be discarded). So each pair of
//! real particles is set up once, each real-image pair once, and no image scans.

use crate::grid::{Grid, NeighbourCells};
use crate::kernel::Kernel;
use crate::math::Vector;
use crate::particles::{Kind, Particles, GHOST};
use crate::shared::SharedMut;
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
) {
    let planes = grid.has_images();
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
                let fluid = p.kind[i] == Kind::Fluid;
                let args = (c, kernel, grid, p, i, fluid_before, &mut cells, &out);
                unsafe {
                    match (fluid, planes) {
                        (true, false) => particle_pairs::<K, T, D, true, false>(args),
                        (false, false) => particle_pairs::<K, T, D, false, false>(args),
                        (true, true) => particle_pairs::<K, T, D, true, true>(args),
                        (false, true) => particle_pairs::<K, T, D, false, true>(args),
                    }
                }
            }
        });
    }
    // Gravity and the XSPH factor, as the gather pass applies them to its sums.
    a.par_iter_mut().zip(drift.par_iter_mut()).zip(p.kind.par_iter()).for_each(|((a, d), &k)| {
        if k == Kind::Fluid {
            terms::finish(c, a, d);
        }
    });
}

struct Outputs<'a, const D: usize> {
    a: SharedMut<'a, Vector<D>>,
    drho: SharedMut<'a, f64>,
    drift: SharedMut<'a, Vector<D>>,
}

impl<const D: usize> Outputs<'_, D> {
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
    &'a Outputs<'a, D>,
);

/// The pairs (i, j > i) of a real particle i: i's terms summed here and added once, j's added
/// pair by pair (none to a mirror image j). `FLUID_I` is whether i is fluid, `PLANES` whether
/// this evaluation has mirror images at all (i then tests each j for one).
///
/// # Safety
/// No other thread writes or reads the outputs of i or of any neighbour j > i meanwhile.
#[inline(always)]
unsafe fn particle_pairs<K: Kernel, T: TermSet, const D: usize, const FLUID_I: bool, const PLANES: bool>(
    (c, kernel, grid, p, i, fluid_before, cells, out): PairArgs<'_, K, D>,
) {
    let inputs = PairInputs::new(p);
    let own_i = terms::Side { fluid: FLUID_I, ..inputs.side::<T>(c, i) };
    let mut acc_i = Rates::default();
    let keep = |a: u32, b: u32| FLUID_I || fluid_before[b as usize] > fluid_before[a as usize];
    grid.for_each_neighbor_above(&p.x, i, cells, keep, |j, xij, r2| {
        let acc = &mut acc_i;
        // An image's rates are discarded: of a pair with one, only i's side is computed, and a
        // wall i (which gives terms only to fluid j) has none to compute.
        let add_j = !(PLANES && p.flags[j] & GHOST != 0);
        if !FLUID_I && !add_j {
            return;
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
/// (`FLUID_I`) and to j's outputs (`FLUID_J`, and `add_j`: false for a mirror image j, whose
/// side of the pair is never computed: an image's rates would be discarded).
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
    out: &Outputs<'_, D>,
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
