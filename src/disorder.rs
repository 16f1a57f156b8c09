//! Particle disorder: how close fluid particles have come to each other, the mark of the
//! tensile instability (particles pairing up) that the density and velocity guards cannot
//! see. One neighbour pass over the grid of the last step.

use crate::error::Result;
use crate::grid::{Grid, GridSpec, NeighbourCells};
use crate::math::Vector;
use crate::particles::Kind;
use rayon::prelude::*;
use serde::Serialize;

/// A pair closer than this fraction of Δx counts as close (a lattice has none: its nearest
/// neighbours are Δx apart).
pub const CLOSE_PAIR: f64 = 0.5;

/// The disorder of the fluid.
#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
pub struct Disorder {
    /// Smallest distance from a fluid particle to any other particle, over Δx (∞ with no
    /// neighbour within the kernel support).
    pub min_pair_distance_over_dx: f64,
    /// Fraction of fluid particles with a neighbour closer than [`CLOSE_PAIR`] Δx.
    pub close_pair_fraction: f64,
}

/// The disorder of the fluid among particles at `x` (of kinds `kind`), in the sorted order
/// that `grid` was built for.
pub fn measure<const D: usize>(x: &[Vector<D>], kind: &[Kind], grid: &Grid<D>, dx: f64) -> Disorder {
    let close2 = (CLOSE_PAIR * dx) * (CLOSE_PAIR * dx);
    let (min2, n_close, n_fluid) = (0..x.len())
        .into_par_iter()
        .with_min_len(1024)
        .map_init(NeighbourCells::default, |cells, i| {
            if kind[i] != Kind::Fluid {
                return (f64::INFINITY, 0usize, 0usize);
            }
            let mut m = f64::INFINITY;
            grid.for_each_neighbor_with(x, i, cells, |j, _, r2| {
                if j != i && r2 < m {
                    m = r2;
                }
            });
            (m, usize::from(m < close2), 1)
        })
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
    dx: f64,
) -> Result<Disorder> {
    let mut grid = Grid::new();
    grid.rebuild(spec, x)?;
    let xs: Vec<Vector<D>> = grid.perm.iter().map(|&i| x[i as usize]).collect();
    let ks: Vec<Kind> = grid.perm.iter().map(|&i| kind[i as usize]).collect();
    Ok(measure(&xs, &ks, &grid, dx))
}
