//! Uniform cell grid for neighbour search.
//!
//! Cells are half the kernel support wide ([`CELLS_PER_SUPPORT`] = 2), so a particle's
//! neighbours lie in the 5^D surrounding cells: in 3-D, 15.6 support³ of candidates instead of
//! the 27 of support-wide cells (−42 % distance tests). Every rebuild sorts particles by cell (a
//! counting sort when the grid is dense, a stable sort of occupied cells when it is sparse, as
//! for jets in a large empty domain) and returns the permutation, which the caller applies to
//! every particle array. Cells in a row along axis 0 are adjacent in memory, so the
//! neighbourhood of a cell is (2·2+1)^(D−1) contiguous *segments* of sorted particles (two
//! where a row wraps a periodic edge), each with the periodic shift to add to x_i − x_j. They
//! are computed when a pass reaches a new cell and kept in a [`NeighbourCells`] cache for the
//! particles of that cell, not stored for every cell.
//!
//! Mirror images ([`crate::symmetry`]) are sorted into a second layer of cells, after every real
//! particle ([`Grid::rebuild_with_images`]). A cell's neighbourhood spans both layers (the
//! images' segments after the real ones), so gather passes see images like any neighbour,
//! while the pair pass runs over real particles alone: from a real particle, "the neighbours
//! above" are then the real ones above it and all its images, and no image ever scans.

use crate::error::{Error, Result};
use crate::math::Vector;
use rayon::prelude::*;

/// Largest number of cells along one axis (keeps cell keys within 60 bits).
const MAX_CELLS_PER_AXIS: usize = 1 << 20;

/// A contiguous range of sorted particles and the shift to add to x_i − x_j for them, as an
/// index into [`Grid::shifts`] (12 bytes a segment instead of 8 + 8 D).
#[derive(Clone, Copy, Debug)]
pub struct Segment {
    pub start: u32,
    pub end: u32,
    pub shift: u32,
}

/// The grid's fixed geometry: periodic axes and the domain box they wrap in.
#[derive(Clone, Debug)]
pub struct GridSpec<const D: usize> {
    pub support: f64,
    pub periodic: [bool; D],
    pub lo: [f64; D],
    pub hi: [f64; D],
}

/// Cells per kernel support along each axis: a neighbour is at most this many cells away.
pub const CELLS_PER_SUPPORT: usize = 2;
/// Cells in a neighbourhood row: the cell and [`CELLS_PER_SUPPORT`] on each side.
const ROW_CELLS: usize = 2 * CELLS_PER_SUPPORT + 1;
/// Most segments of one cell's neighbourhood in one layer: ROW_CELLS^(D−1) rows (D ≤ 3), each in
/// at most two pieces (a row wraps at one periodic edge at most, as a periodic axis has ≥
/// ROW_CELLS cells).
pub const MAX_SEGMENTS: usize = 2 * ROW_CELLS * ROW_CELLS;
/// Layers of cells: real particles, and mirror images.
const MAX_LAYERS: usize = 2;

/// A grid with up to this many cells per particle (or 4096 cells) is dense: a table of 4 B per
/// cell gives each row of neighbour cells in two reads. Sparser grids (the jets' spray in its
/// large bounding box: about 60 cells a particle) search their occupied cells instead.
const DENSE_CELLS_PER_PARTICLE: u128 = 4;

/// On an open last axis the pair pass's slab count is a multiple of this where the layers
/// allow: an even number of slabs in each of its two classes, shared evenly by 2 (or 4) threads.
pub const SLAB_MULTIPLE: usize = 4;

/// Source of [`Grid`] rebuild identities, so a [`NeighbourCells`] cache never serves a cell of
/// another grid or of an earlier rebuild.
static NEXT_REBUILD: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(1);

/// The neighbour segments of one cell, cached by a pass while it visits that cell's particles
/// (consecutive sorted particles share a cell). One per task; it refills itself as needed.
#[derive(Clone, Debug)]
pub struct NeighbourCells {
    rebuild: u64,
    key: u64,
    len: usize,
    seg: [Segment; MAX_LAYERS * MAX_SEGMENTS],
    /// Sparse grids: where each row piece's search ended for the last cell (layer l, row r,
    /// piece p at l·MAX_SEGMENTS + 2r + p), the start of the next cell's search.
    hint: [u32; MAX_LAYERS * MAX_SEGMENTS],
}

impl NeighbourCells {
    /// Appends the segment [start, end) with this shift code, if it holds any particle.
    #[inline(always)]
    fn push(&mut self, start: u32, end: u32, shift: u32) {
        if end > start {
            self.seg[self.len] = Segment { start, end, shift };
            self.len += 1;
        }
    }
}

impl Default for NeighbourCells {
    fn default() -> Self {
        Self {
            rebuild: 0,
            key: 0,
            len: 0,
            seg: [Segment { start: 0, end: 0, shift: 0 }; MAX_LAYERS * MAX_SEGMENTS],
            hint: [0; MAX_LAYERS * MAX_SEGMENTS],
        }
    }
}

#[derive(Clone, Debug)]
pub struct Grid<const D: usize> {
    origin: [f64; D],
    inv_cell: [f64; D],
    dims: [usize; D],
    period: [f64; D],
    periodic: [bool; D],
    support2: f64,
    /// Cells in one layer (the product of `dims`), and the layers in use: 2 when mirror
    /// images were given, whose keys are their cell's plus `layer_cells`.
    layer_cells: u64,
    layers: u64,
    /// Real particles (the first `n_real` in sorted order; images follow).
    n_real: usize,
    /// Identity of the last rebuild (0: never built).
    rebuild_id: u64,
    /// Sorted position → previous position (apply to every array after `rebuild`).
    pub perm: Vec<u32>,
    /// Cell key of each particle in the order given to `rebuild` (not sorted: the sorted key
    /// of position i is keys[perm[i]], which saves a second array).
    keys: Vec<u64>,
    /// Dense grids: first sorted index of each cell key, and n at the end (`layers ·
    /// layer_cells + 1` entries). Empty for sparse grids, which use `cell_keys` and
    /// `cell_start` instead.
    dense_begin: Vec<u32>,
    /// Sparse grids: occupied cells in key order, their first sorted index, and n at the end.
    cell_keys: Vec<u64>,
    cell_start: Vec<u32>,
    /// Periodic shifts by code: digit a (base 3) of the code is 0, 1, 2 for −L, 0, +L on axis a.
    shifts: Vec<Vector<D>>,
    /// [`Grid::interior_row_offsets`] of the current dimensions (filled by every rebuild).
    row_offsets: Vec<i64>,
    /// Counting sort's running slots (kept so that a rebuild allocates nothing).
    sort_scratch: Vec<u32>,
    /// [`Grid::layer_slabs`] of the current grid (filled by every rebuild).
    slabs: Vec<(usize, usize)>,
    /// The slab indices of each class in turn, each class's heaviest first ([`Grid::slab_class`]).
    slab_order: Vec<u32>,
    /// Where each class starts in `slab_order`, and its end after the last class.
    class_start: [usize; 4],
}

impl<const D: usize> Default for Grid<D> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const D: usize> Grid<D> {
    pub fn new() -> Self {
        Self {
            origin: [0.0; D],
            inv_cell: [1.0; D],
            dims: [1; D],
            period: [0.0; D],
            periodic: [false; D],
            support2: 0.0,
            layer_cells: 1,
            layers: 1,
            n_real: 0,
            rebuild_id: 0,
            perm: Vec::new(),
            keys: Vec::new(),
            dense_begin: Vec::new(),
            cell_keys: Vec::new(),
            cell_start: Vec::new(),
            shifts: Vec::new(),
            row_offsets: Vec::new(),
            sort_scratch: Vec::new(),
            slabs: Vec::new(),
            slab_order: Vec::new(),
            class_start: [0; 4],
        }
    }

    pub fn support2(&self) -> f64 {
        self.support2
    }

    /// Whether the last rebuild was given mirror images ([`Grid::rebuild_with_images`]).
    pub fn has_images(&self) -> bool {
        self.layers > 1
    }

    #[inline(always)]
    fn cell_coords(&self, x: &Vector<D>) -> [usize; D] {
        let mut c = [0usize; D];
        for a in 0..D {
            // Truncation is floor for f ≥ 0 (a libm call on baseline x86-64); f < 0 and NaN
            // give cell 0 as floor-then-clamp did.
            let f = (x[a] - self.origin[a]) * self.inv_cell[a];
            c[a] = (if f > 0.0 { f as usize } else { 0 }).min(self.dims[a] - 1);
        }
        c
    }

    #[inline(always)]
    fn key_of(&self, c: &[usize; D]) -> u64 {
        let mut k = 0u64;
        for a in (0..D).rev() {
            k = k * self.dims[a] as u64 + c[a] as u64;
        }
        k
    }

    /// Sort `x` into cell order: fills `perm` and the neighbour segments for the sorted order.
    /// `x` is not reordered here; the caller permutes it (and all other arrays) with `perm`.
    pub fn rebuild(&mut self, spec: &GridSpec<D>, x: &[Vector<D>]) -> Result<()> {
        self.rebuild_with_images(spec, x, x.len())
    }

    /// [`Grid::rebuild`] where the particles from `n_real` on are mirror images: they sort
    /// after every real particle, into the second layer of cells.
    pub fn rebuild_with_images(&mut self, spec: &GridSpec<D>, x: &[Vector<D>], n_real: usize) -> Result<()> {
        let n = x.len();
        assert!(n_real <= n, "rebuild_with_images: n_real {n_real} > {n} particles");
        self.support2 = spec.support * spec.support;
        self.periodic = spec.periodic;
        // Bounding box of the particles on open axes; the domain box on periodic axes.
        let (bmin, bmax) = x
            .par_iter()
            .fold(
                || ([f64::INFINITY; D], [f64::NEG_INFINITY; D]),
                |(mut lo, mut hi), p| {
                    for a in 0..D {
                        lo[a] = lo[a].min(p[a]);
                        hi[a] = hi[a].max(p[a]);
                    }
                    (lo, hi)
                },
            )
            .reduce(
                || ([f64::INFINITY; D], [f64::NEG_INFINITY; D]),
                |(l1, h1), (l2, h2)| {
                    let mut lo = l1;
                    let mut hi = h1;
                    for a in 0..D {
                        lo[a] = lo[a].min(l2[a]);
                        hi[a] = hi[a].max(h2[a]);
                    }
                    (lo, hi)
                },
            );
        // Cells a hair wider than support / CELLS_PER_SUPPORT, so that rounding in the cell
        // index can never put two particles closer than the support more cells apart.
        let width = spec.support / CELLS_PER_SUPPORT as f64 * (1.0 + 1e-9);
        let mut total: u128 = 1;
        for a in 0..D {
            if spec.periodic[a] {
                let len = spec.hi[a] - spec.lo[a];
                // A period of exactly 3 supports gives 5 cells (6 less the margin), enough for
                // a ROW_CELLS row never to meet a cell twice.
                if (len / spec.support).floor() < 3.0 {
                    return Err(Error::input(
                        "domain",
                        format!(
                            "periodic axis {a} must be at least 3 kernel supports long ({:.6e}), got {:.6e}",
                            3.0 * spec.support,
                            len
                        ),
                    ));
                }
                let cells = (len / width).floor();
                if cells > MAX_CELLS_PER_AXIS as f64 {
                    return Err(Error::input(
                        "domain",
                        format!(
                            "periodic axis {a} is {len:.3e} m long, more than {MAX_CELLS_PER_AXIS} cells of {width:.3e} m (half the kernel support)"
                        ),
                    ));
                }
                let cells = (cells as usize).max(ROW_CELLS);
                self.origin[a] = spec.lo[a];
                self.dims[a] = cells;
                self.inv_cell[a] = cells as f64 / len;
                self.period[a] = len;
            } else {
                let (lo, hi) = if n == 0 { (0.0, 0.0) } else { (bmin[a], bmax[a]) };
                if !(lo.is_finite() && hi.is_finite()) {
                    return Err(Error::numerical("non-finite particle position in neighbour search"));
                }
                let cells = ((hi - lo) / width).floor() + 1.0;
                if cells > MAX_CELLS_PER_AXIS as f64 {
                    return Err(Error::numerical(format!(
                        "particles spread over {:.3e} m along axis {a}, more than {MAX_CELLS_PER_AXIS} cells",
                        hi - lo
                    )));
                }
                self.origin[a] = lo;
                self.dims[a] = cells as usize;
                self.inv_cell[a] = 1.0 / width;
                self.period[a] = 0.0;
            }
            total *= self.dims[a] as u128;
        }

        // Keys, then the permutation that sorts them (stable: equal keys keep their order).
        // Into the previous step's buffer: a fresh one would double this array at the peak.
        let mut keys = std::mem::take(&mut self.keys);
        keys.clear();
        self.layer_cells = total as u64;
        self.layers = if n_real < n { 2 } else { 1 };
        self.n_real = n_real;
        let me = &*self;
        let layer = me.layer_cells;
        keys.par_extend(
            x.par_iter().enumerate().map(|(i, p)| me.key_of(&me.cell_coords(p)) + if i < n_real { 0 } else { layer }),
        );
        self.keys = keys;
        self.perm.clear();
        self.perm.extend(0..n as u32);
        let total = total * self.layers as u128;
        let dense = total <= (DENSE_CELLS_PER_PARTICLE * n as u128).max(4096);
        self.dense_begin.clear();
        self.cell_keys.clear();
        self.cell_start.clear();
        if dense {
            // Counting sort; the prefix counts are the first sorted index of every cell.
            let ncell = total as usize;
            let mut begin = std::mem::take(&mut self.dense_begin);
            begin.resize(ncell + 1, 0);
            for &k in &self.keys {
                begin[k as usize + 1] += 1;
            }
            for c in 0..ncell {
                begin[c + 1] += begin[c];
            }
            let mut next = std::mem::take(&mut self.sort_scratch);
            next.clear();
            next.extend_from_slice(&begin);
            for (i, &k) in self.keys.iter().enumerate() {
                let slot = &mut next[k as usize];
                self.perm[*slot as usize] = i as u32;
                *slot += 1;
            }
            self.sort_scratch = next;
            self.dense_begin = begin;
        } else {
            // Ties broken by index: the order a stable sort gives, without its n-sized buffer.
            let keys = &self.keys;
            self.perm.par_sort_unstable_by_key(|&i| (keys[i as usize], i));
            for i in 0..n {
                let k = self.keys[self.perm[i] as usize];
                if self.cell_keys.last() != Some(&k) {
                    self.cell_keys.push(k);
                    self.cell_start.push(i as u32);
                }
            }
            self.cell_start.push(n as u32);
        }
        let period = self.period;
        self.shifts.clear();
        self.shifts.extend((0..3usize.pow(D as u32)).map(|code| {
            let mut v = Vector::<D>::zeros();
            let mut c = code;
            for a in 0..D {
                v[a] = (c % 3) as f64 - 1.0;
                c /= 3;
                v[a] *= period[a];
            }
            v
        }));
        let mut rows = std::mem::take(&mut self.row_offsets);
        self.interior_row_offsets(&mut rows);
        self.row_offsets = rows;
        let mut slabs = std::mem::take(&mut self.slabs);
        self.layer_slabs(&mut slabs);
        self.slabs = slabs;
        let colours = self.slab_colours();
        self.slab_order.clear();
        for c in 0..colours {
            self.class_start[c] = self.slab_order.len();
            self.slab_order.extend((c..self.slabs.len()).step_by(colours).map(|s| s as u32));
            let slabs = &self.slabs;
            let size = |s: u32| slabs[s as usize].1 - slabs[s as usize].0;
            self.slab_order[self.class_start[c]..].sort_unstable_by_key(|&s| (std::cmp::Reverse(size(s)), s));
        }
        self.class_start[colours] = self.slab_order.len();
        self.rebuild_id = NEXT_REBUILD.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        Ok(())
    }

    fn decode(&self, mut key: u64) -> [usize; D] {
        let mut c = [0usize; D];
        for (ca, &d) in c.iter_mut().zip(&self.dims) {
            *ca = (key % d as u64) as usize;
            key /= d as u64;
        }
        c
    }

    /// Sorted-index range of the `cells` consecutive cell keys from `key` (one row piece).
    #[inline]
    fn row_range(&self, key: u64, cells: u64) -> (u32, u32) {
        self.row_range_from(key, cells, &mut 0)
    }

    /// [`Grid::row_range`], where on sparse grids `hint` is where the search for `key` starts
    /// (any value is correct; close below the answer is fast) and receives the answer.
    #[inline]
    fn row_range_from(&self, key: u64, cells: u64, hint: &mut u32) -> (u32, u32) {
        if !self.dense_begin.is_empty() {
            let last = self.dense_begin.len() - 1;
            let at = |k: u64| self.dense_begin[(k as usize).min(last)];
            (at(key), at(key + cells))
        } else {
            // The first occupied cell ≥ key, then at most `cells` steps over the row.
            let a = self.sparse_lower_bound(key, *hint as usize);
            *hint = a as u32;
            let mut b = a;
            while b < self.cell_keys.len() && self.cell_keys[b] < key + cells {
                b += 1;
            }
            (self.cell_start[a], self.cell_start[b])
        }
    }

    /// First index of `cell_keys` whose key is ≥ `key`. When every key before `hint` is below
    /// `key`, the search gallops forward from `hint` (a neighbouring cell's answer for the same
    /// row is a few cells back); otherwise it is one binary search over all occupied cells.
    #[inline]
    fn sparse_lower_bound(&self, key: u64, hint: usize) -> usize {
        let k = &self.cell_keys;
        if hint > k.len() || (hint > 0 && k[hint - 1] >= key) {
            return k.partition_point(|&c| c < key);
        }
        // Invariant: every key before `lo` is < key.
        let (mut lo, mut step) = (hint, 1);
        while lo + step <= k.len() && k[lo + step - 1] < key {
            lo += step;
            step *= 2;
        }
        let hi = (lo + step).min(k.len());
        lo + k[lo..hi].partition_point(|&c| c < key)
    }

    /// Shift code of a row not shifted on axes 1..D (digit 1 on each); axis 0's digit is added
    /// per row piece.
    const UNSHIFTED_ROWS_CODE: u32 = {
        let (mut code, mut a) = (0u32, 1);
        while a < D {
            code += 3u32.pow(a as u32);
            a += 1;
        }
        code
    };

    /// The neighbour segments of the cell with this key (of either layer), into `out`: the
    /// real layer's, then the images'.
    fn segments_of_cell(&self, key: u64, out: &mut NeighbourCells) {
        let key = key % self.layer_cells;
        out.len = 0;
        for layer in 0..self.layers {
            self.layer_segments(key, layer * self.layer_cells, layer as usize * MAX_SEGMENTS, out);
        }
    }

    /// The neighbour segments of the real-layer cell `key` in the layer whose keys start at
    /// `base`, appended to `out` (sparse grids' search hints from `hints` on).
    fn layer_segments(&self, key: u64, base: u64, hints: usize, out: &mut NeighbourCells) {
        let c = self.decode(key);
        let reach = CELLS_PER_SUPPORT as isize;
        // Along axis 0 a row's cells have consecutive keys: one range, or two where it wraps a
        // periodic edge (the wrapped part first, in cell order). The same for every row:
        // cells a..=b counted from the row's cell 0, with axis-0 shift digit s0.
        let n0 = self.dims[0] as isize;
        let (lo, hi) = (c[0] as isize - reach, c[0] as isize + reach);
        let (pieces, np) = if self.periodic[0] && lo < 0 {
            ([(lo + n0, n0 - 1, 2u32), (0, hi, 1)], 2)
        } else if self.periodic[0] && hi >= n0 {
            ([(lo, n0 - 1, 1), (0, hi - n0, 0)], 2)
        } else {
            ([(lo.max(0), hi.min(n0 - 1), 1), (0, 0, 0)], 1)
        };
        // Sparse grids: each row piece's search starts where the previous cell's ended.
        let mut push_row = |r: usize, k_row: u64, digit: u32| {
            for (piece, &(a, b, s0)) in pieces[..np].iter().enumerate() {
                let hint = &mut out.hint[hints + 2 * r + piece];
                let (start, end) = self.row_range_from(base + k_row + a as u64, (b - a + 1) as u64, hint);
                out.push(start, end, digit + s0);
            }
        };
        let row0 = key - c[0] as u64;
        if (1..D).all(|a| c[a] >= CELLS_PER_SUPPORT && c[a] + CELLS_PER_SUPPORT < self.dims[a]) {
            // Away from the edges of axes 1..D no row wraps or leaves the grid: fixed offsets.
            if np == 1 && !self.dense_begin.is_empty() {
                // The common case, a dense grid away from every edge: two table reads a row.
                let (a, b, s0) = pieces[0];
                let first = (base + row0) as i64 + a as i64;
                let cells = (b - a + 1) as usize;
                let begin = &self.dense_begin[..];
                for &off in &self.row_offsets {
                    let k = (first + off) as usize;
                    out.push(begin[k], begin[k + cells], Self::UNSHIFTED_ROWS_CODE + s0);
                }
                return;
            }
            for (r, &off) in self.row_offsets.iter().enumerate() {
                push_row(r, row0.wrapping_add(off as u64), Self::UNSHIFTED_ROWS_CODE);
            }
            return;
        }
        for r in 0..ROW_CELLS.pow(D as u32 - 1) {
            // Offsets on axes 1..D for this row; skip rows outside open axes.
            let mut nc = c;
            // Shift code of axes 1..D, from no shift on any; axis 0 added below.
            let mut shift = Self::UNSHIFTED_ROWS_CODE;
            let mut code = r;
            let mut ok = true;
            for a in 1..D {
                let o = (code % ROW_CELLS) as isize - reach;
                code /= ROW_CELLS;
                let v = c[a] as isize + o;
                if v < 0 || v >= self.dims[a] as isize {
                    if !self.periodic[a] {
                        ok = false;
                        break;
                    }
                    // Wrapped from below: the image sits one period lower, so x_i − x_j gains +L.
                    if v < 0 {
                        shift += 3u32.pow(a as u32);
                    } else {
                        shift -= 3u32.pow(a as u32);
                    }
                    nc[a] = v.rem_euclid(self.dims[a] as isize) as usize;
                } else {
                    nc[a] = v as usize;
                }
            }
            if ok {
                nc[0] = 0;
                push_row(r, self.key_of(&nc), shift);
            }
        }
    }

    /// Key offset of each row of a neighbourhood whose rows neither wrap nor leave the grid,
    /// in the row order of [`Grid::segments_of_cell`] (their shift code is `UNSHIFTED_ROWS_CODE`).
    fn interior_row_offsets(&self, out: &mut Vec<i64>) {
        let reach = CELLS_PER_SUPPORT as i64;
        out.clear();
        out.extend((0..ROW_CELLS.pow(D as u32 - 1)).map(|r| {
            let (mut code, mut off, mut stride) = (r, 0i64, 1i64);
            for a in 1..D {
                stride *= self.dims[a - 1] as i64;
                off += ((code % ROW_CELLS) as i64 - reach) * stride;
                code /= ROW_CELLS;
            }
            off
        }));
    }

    /// Slab count of [`Grid::layer_slabs`] and the number of classes the pair pass runs them in
    /// one after another (slab s in class s mod colours).
    ///
    /// Each slab is at least [`CELLS_PER_SUPPORT`] layers (a support) thick, so the pairs
    /// (i, j > i) visited from slab s write only to slabs s and s + 1, and, across a periodic
    /// last axis, slab 0 also to the last one. Two colours keep the writers of one class apart
    /// on an open axis. A periodic axis closes the chain into a ring, where slab 0 and the
    /// last but one both write to the last: there three colours are needed and the count is a
    /// multiple of three.
    ///
    /// For load balance each class holds an even number of slabs where the layers allow (the
    /// count a multiple of [`SLAB_MULTIPLE`], or of 6 on a periodic axis). Count and colours
    /// depend on the grid alone, never on the threads.
    pub fn slab_plan(&self) -> (usize, usize) {
        let most = self.dims[D - 1] / CELLS_PER_SUPPORT;
        if !self.periodic[D - 1] {
            let count = if most >= SLAB_MULTIPLE { most - most % SLAB_MULTIPLE } else { most.max(1) };
            return (count, 2);
        }
        match most {
            0..=2 => (most.max(1), 2),
            3..=5 => (3, 3),
            _ => (most - most % 6, 3),
        }
    }

    /// How many classes of slabs the pair pass runs one after another ([`Grid::slab_plan`]).
    pub fn slab_colours(&self) -> usize {
        self.slab_plan().1
    }

    /// The indices into [`Grid::slabs`] of class `c` (slab index mod [`Grid::slab_colours`]),
    /// the slabs with the most particles first: a thread that starts on a heavy slab leaves the
    /// light ones to the others, instead of taking a heavy one last.
    pub fn slab_class(&self, c: usize) -> &[u32] {
        &self.slab_order[self.class_start[c]..self.class_start[c + 1]]
    }

    /// Splits the sorted particles into [`Grid::slab_plan`]'s count of slabs of whole cell
    /// layers along the last axis (the most significant of the cell key, so each slab is one
    /// index range), each at least [`CELLS_PER_SUPPORT`] layers thick, cut where the particle
    /// count is closest to equal shares.
    pub fn layer_slabs(&self, out: &mut Vec<(usize, usize)>) {
        out.clear();
        let layers = self.dims[D - 1];
        let count = self.slab_plan().0;
        let stride: u64 = self.dims[..D - 1].iter().map(|&d| d as u64).product();
        // Slabs hold the real particles only: images never start a pair.
        let n = self.n_real;
        let layer_start = |z: usize| {
            if z >= layers {
                n
            } else {
                self.row_range(z as u64 * stride, 0).0 as usize
            }
        };
        let (mut z0, mut start) = (0usize, 0usize);
        for s in 1..=count {
            let z1 = if s == count {
                layers
            } else {
                // The first layer at or past an equal share of the particles, kept at least
                // CELLS_PER_SUPPORT layers from both neighbouring cuts.
                let target = s * n / count;
                let (lo, hi) = (z0 + CELLS_PER_SUPPORT, layers - CELLS_PER_SUPPORT * (count - s));
                let (mut a, mut b) = (lo, hi);
                while a < b {
                    let mid = (a + b) / 2;
                    if layer_start(mid) < target {
                        a = mid + 1;
                    } else {
                        b = mid;
                    }
                }
                a
            };
            let end = layer_start(z1);
            out.push((start, end));
            (z0, start) = (z1, end);
        }
    }

    /// The slabs of [`Grid::layer_slabs`] for the current rebuild.
    pub fn slabs(&self) -> &[(usize, usize)] {
        &self.slabs
    }

    /// Neighbour segments of sorted particle `i`, from `cells` when it already holds i's cell.
    #[inline(always)]
    pub fn segments<'c>(&self, i: usize, cells: &'c mut NeighbourCells) -> &'c [Segment] {
        let key = self.keys[self.perm[i] as usize];
        if cells.rebuild != self.rebuild_id || cells.key != key {
            self.segments_of_cell(key, cells);
            cells.rebuild = self.rebuild_id;
            cells.key = key;
        }
        &cells.seg[..cells.len]
    }

    /// Calls `f(j, x_ij, r²)` for every particle j (j = i included) within the support of
    /// sorted particle i, in a fixed order. `x` must be in sorted order. Passes over many
    /// particles use [`Grid::for_each_neighbor_with`] and one cache per task.
    #[inline(always)]
    pub fn for_each_neighbor<F: FnMut(usize, Vector<D>, f64)>(&self, x: &[Vector<D>], i: usize, f: F) {
        self.for_each_neighbor_in(x, i, &mut NeighbourCells::default(), |_, _| true, f)
    }

    /// As [`Grid::for_each_neighbor`], with the segments of i's cell cached in `cells`.
    #[inline(always)]
    pub fn for_each_neighbor_with<F: FnMut(usize, Vector<D>, f64)>(
        &self,
        x: &[Vector<D>],
        i: usize,
        cells: &mut NeighbourCells,
        f: F,
    ) {
        self.for_each_neighbor_in(x, i, cells, |_, _| true, f)
    }

    /// As [`Grid::for_each_neighbor_with`], visiting only the segments `[start, end)` for
    /// which `keep(start, end)` holds (e.g. those that contain fluid).
    #[inline(always)]
    pub fn for_each_neighbor_in<K: Fn(u32, u32) -> bool, F: FnMut(usize, Vector<D>, f64)>(
        &self,
        x: &[Vector<D>],
        i: usize,
        cells: &mut NeighbourCells,
        keep: K,
        f: F,
    ) {
        self.scan_from(x, i, 0, cells, keep, f)
    }

    /// As [`Grid::for_each_neighbor_in`] for the neighbours j > i only: every pair once, from
    /// its lower index. Segments wholly below i+1 are skipped without a distance test.
    #[inline(always)]
    pub fn for_each_neighbor_above<K: Fn(u32, u32) -> bool, F: FnMut(usize, Vector<D>, f64)>(
        &self,
        x: &[Vector<D>],
        i: usize,
        cells: &mut NeighbourCells,
        keep: K,
        f: F,
    ) {
        self.scan_from(x, i, i as u32 + 1, cells, keep, f)
    }

    /// The neighbours j ≥ `first` of i, over the kept parts `[max(start, first), end)` of its
    /// segments.
    #[inline(always)]
    fn scan_from<K: Fn(u32, u32) -> bool, F: FnMut(usize, Vector<D>, f64)>(
        &self,
        x: &[Vector<D>],
        i: usize,
        first: u32,
        cells: &mut NeighbourCells,
        keep: K,
        mut f: F,
    ) {
        let xi = x[i];
        let h2 = self.support2;
        for s in self.segments(i, cells) {
            let start = s.start.max(first);
            if start >= s.end || !keep(start, s.end) {
                continue;
            }
            let xs = xi + self.shifts[s.shift as usize];
            let start = start as usize;
            // A slice of the segment: one bounds check per segment, none per candidate.
            for (k, xj) in x[start..s.end as usize].iter().enumerate() {
                let xij = xs - xj;
                let r2 = xij.norm_squared();
                if r2 < h2 {
                    f(start + k, xij, r2);
                }
            }
        }
    }

    /// Wrap a position into the periodic box (no-op on open axes).
    #[inline]
    pub fn wrap(spec: &GridSpec<D>, x: &mut Vector<D>) {
        for a in 0..D {
            if spec.periodic[a] {
                let len = spec.hi[a] - spec.lo[a];
                if x[a] < spec.lo[a] || x[a] >= spec.hi[a] {
                    x[a] = spec.lo[a] + (x[a] - spec.lo[a]).rem_euclid(len);
                    if x[a] >= spec.hi[a] {
                        x[a] = spec.lo[a];
                    }
                }
            }
        }
    }
}

/// Reference neighbour search for tests: all j with |x_i − x_j|_min-image < support, and x_ij.
pub fn brute_force_neighbors<const D: usize>(spec: &GridSpec<D>, x: &[Vector<D>], i: usize) -> Vec<(usize, Vector<D>)> {
    let mut out = Vec::new();
    for (j, xj) in x.iter().enumerate() {
        let mut d = x[i] - xj;
        for a in 0..D {
            if spec.periodic[a] {
                let len = spec.hi[a] - spec.lo[a];
                d[a] -= len * (d[a] / len).round();
            }
        }
        if d.norm_squared() < spec.support * spec.support {
            out.push((j, d));
        }
    }
    out
}
