//! Particle disorder: how close fluid particles have come to each other, the mark of the
//! tensile instability (particles pairing up) that the density and velocity guards cannot
//! see. One neighbour pass over the grid of the last step.
//!
//! A fluid particle is paired when its nearest neighbour is closer than half its local
//! spacing, the smaller of two estimates: its own spacing (m/ρ)^(1/dim), and the distance to
//! its nearest neighbour on the far side (the half-space away from the nearest one). The
//! first alone would read a lattice squeezed at constant volume (a squeezed drop, rows closer
//! than half their spacing) as paired: a weakly compressible liquid keeps m/ρ within about 1 %
//! of Δx^dim. The second alone would read a free-surface particle as paired when the only
//! particle beyond it is near the edge of the kernel support. Together: no particle of a
//! lattice, however compressed, stretched or sheared, is paired inside it (its far neighbour is
//! its nearest one's mirror image, at the same distance); at its edge only if its nearest
//! neighbour is also closer than half its own spacing; a pair or a clump is paired at any
//! spacing.

use crate::error::Result;
use crate::grid::{Grid, GridSpec, NeighbourCells};
use crate::math::Vector;
use crate::particles::Kind;
use rayon::prelude::*;
use serde::Serialize;

/// A fluid particle whose nearest neighbour is closer than this fraction of its local spacing
/// is paired. On a lattice the fraction is 1.
pub const CLOSE_PAIR: f64 = 0.5;

/// The disorder of the fluid.
#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
pub struct Disorder {
    /// Smallest distance from a fluid particle to any other particle, over the initial Δx (∞
    /// with no neighbour within the kernel support): 1 on the initial lattice, below 1 where
    /// the fluid is compressed, ordered or not.
    pub min_pair_distance_over_dx: f64,
    /// Fraction of fluid particles that are paired: whose nearest neighbour (fluid or wall) is
    /// closer than [`CLOSE_PAIR`] times both their own spacing (m/ρ)^(1/dim) and the distance to
    /// their nearest neighbour on the far side, within the kernel support. Both particles of a
    /// pair count; a particle with no neighbour on the far side does not. 0 on any lattice with
    /// its density, compressed, stretched or sheared.
    pub close_pair_fraction: f64,
}

/// Squared distances of i's nearest neighbour and of its nearest neighbour on the far side
/// (r · r_nearest < 0), among `near`: (x_i − x_j, r²) of every neighbour j ≠ i.
fn nearest_and_far<const D: usize>(near: &[(Vector<D>, f64)]) -> (f64, f64) {
    let Some(&(r1, d1)) = near.iter().min_by(|a, b| a.1.total_cmp(&b.1)) else {
        return (f64::INFINITY, f64::INFINITY);
    };
    let far = near.iter().filter(|(r, _)| r.dot(&r1) < 0.0).map(|n| n.1).fold(f64::INFINITY, f64::min);
    (d1, far)
}

/// The disorder of the fluid among particles at `x` (of kinds `kind`, volumes m/ρ `volume`),
/// in the sorted order that `grid` was built for.
pub fn measure<const D: usize>(x: &[Vector<D>], kind: &[Kind], volume: &[f64], grid: &Grid<D>, dx: f64) -> Disorder {
    let close2 = CLOSE_PAIR * CLOSE_PAIR;
    let (min2, n_close, n_fluid) = (0..x.len())
        .into_par_iter()
        .with_min_len(1024)
        .map_init(
            || (NeighbourCells::default(), Vec::new()),
            |(cells, near), i| {
                if kind[i] != Kind::Fluid {
                    return (f64::INFINITY, 0usize, 0usize);
                }
                near.clear();
                grid.for_each_neighbor_with(x, i, cells, |j, r, r2| {
                    if j != i {
                        near.push((r, r2));
                    }
                });
                let (d1, far) = nearest_and_far(near);
                let own = volume[i].powf(2.0 / D as f64);
                (d1, usize::from(far.is_finite() && d1 < close2 * far.min(own)), 1)
            },
        )
        .reduce(|| (f64::INFINITY, 0, 0), |a, b| (a.0.min(b.0), a.1 + b.1, a.2 + b.2));
    Disorder {
        min_pair_distance_over_dx: min2.sqrt() / dx,
        close_pair_fraction: if n_fluid == 0 { 0.0 } else { n_close as f64 / n_fluid as f64 },
    }
}

/// [`measure`] on a grid of its own: for particles in any order (a restored checkpoint, whose
/// grid is built only by its next step).
pub fn measure_unsorted<const D: usize>(
    spec: &GridSpec<D>,
    x: &[Vector<D>],
    kind: &[Kind],
    volume: &[f64],
    dx: f64,
) -> Result<Disorder> {
    let mut grid = Grid::new();
    grid.rebuild(spec, x)?;
    let xs: Vec<Vector<D>> = grid.perm.iter().map(|&i| x[i as usize]).collect();
    let ks: Vec<Kind> = grid.perm.iter().map(|&i| kind[i as usize]).collect();
    let vs: Vec<f64> = grid.perm.iter().map(|&i| volume[i as usize]).collect();
    Ok(measure(&xs, &ks, &vs, &grid, dx))
}
