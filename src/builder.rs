//! Turns a validated [`Scene`] into particles: fluid blocks and walls on lattices of spacing dx.

use crate::eos::Tait;
use crate::error::{Error, Result};
use crate::math::Vector;
use crate::particles::{Kind, Particles};
use crate::scene::{side_axis, Initial, Scene, Shape, WallBox};
use std::f64::consts::PI;

/// Particles needed by the scene, counted before anything is allocated: box blocks and walls
/// exactly (an ellipsoid or cylinder block as its whole box, an upper bound), nozzle buffers,
/// and in a scene without an outflow region every particle its nozzles inject up to
/// `time.t_end` (none leave; at most the domain's volume / dx^D of them).
/// Infinite when a count overflows, so a huge request is refused rather than built.
pub fn estimate_particles(s: &Scene) -> f64 {
    let d = s.dim;
    let mut n = 0.0;
    for b in &s.blocks {
        n += (0..d).map(|a| axis_count_f(b.min[a], b.max[a], s.dx)).product::<f64>();
    }
    let layers = s.wall_layers() as f64;
    for w in &s.wall_boxes {
        // Points of the padded box minus those in no enabled side, summed slab by slab (the
        // difference of two products would cancel to nothing for a box of 1e20 spacings):
        // Π o − Π r = Σ_a (Π_{b<a} r_b) (o_a − r_a) (Π_{b>a} o_b).
        let sides = wall_sides(s, w, d);
        let inner: Vec<f64> = (0..d).map(|a| axis_count_f(w.min[a], w.max[a], s.dx)).collect();
        let pad: Vec<f64> = (0..d).map(|a| if s.periodic(a) { 0.0 } else { layers }).collect();
        let outer: Vec<f64> = (0..d).map(|a| inner[a] + 2.0 * pad[a]).collect();
        let on: Vec<f64> = (0..d).map(|a| pad[a] * (sides[a][0] as u8 + sides[a][1] as u8) as f64).collect();
        for a in 0..d {
            let below: f64 = (0..a).map(|b| outer[b] - on[b]).product();
            let above: f64 = (a + 1..d).map(|b| outer[b]).product();
            if on[a] > 0.0 {
                n += below * on[a] * above;
            }
        }
    }
    let capacity: f64 = (0..d).map(|a| (s.domain.max[a] - s.domain.min[a]) / s.dx).product();
    for z in &s.nozzles {
        let across = 0.5 * z.diameter / s.dx + 1.0;
        let columns = if d == 3 { PI * across * across } else { 2.0 * across };
        let layers = z.buffer_layers.unwrap_or_else(|| s.wall_layers() + 1) as f64;
        n += columns * layers;
        if s.outflow.is_none() {
            let speed = z.speed.or(s.jet_speed).unwrap_or(0.0);
            n += (columns * speed * s.time.t_end / s.dx).min(capacity);
        }
    }
    if n.is_nan() {
        f64::INFINITY
    } else {
        n
    }
}

/// Lattice points along one axis of [min, max] (as `axis_count`, in floating point).
fn axis_count_f(min: f64, max: f64, dx: f64) -> f64 {
    ((max - min) / dx).round().max(1.0)
}

/// Which sides of a wall box carry particles: `[axis][0]` the − side, `[axis][1]` the + side.
/// All sides when none are listed; never a periodic axis.
fn wall_sides(s: &Scene, w: &WallBox, d: usize) -> Vec<[bool; 2]> {
    let mut enabled = vec![[false; 2]; d];
    for (a, e) in enabled.iter_mut().enumerate() {
        if !s.periodic(a) && w.sides.is_empty() {
            *e = [true, true];
        }
    }
    for sd in &w.sides {
        if let Some((a, sign)) = side_axis(sd) {
            if a < d && !s.periodic(a) {
                enabled[a][(sign > 0) as usize] = true;
            }
        }
    }
    enabled
}

/// Lattice coordinates along one axis: min + (i + ½) dx for i in 0..count.
fn axis_count(min: f64, max: f64, dx: f64) -> usize {
    ((max - min) / dx).round().max(1.0) as usize
}

/// Calls `f` at the points of a wall box's padded lattice that lie in an enabled side, in the
/// order of `lattice` (axis 0 fastest), without visiting the interior: the work is proportional
/// to the particles made, whatever the size of the box.
fn wall_lattice<const D: usize>(
    min: &[f64],
    inner: [isize; D],
    pad: [isize; D],
    sides: &[[bool; 2]],
    dx: f64,
    f: &mut impl FnMut(Vector<D>),
) {
    let mut idx = [0isize; D];
    wall_level::<D>(D - 1, false, &mut idx, min, &inner, &pad, sides, dx, f);
}

/// One axis of `wall_lattice`; `on_side`: a higher axis already puts the point in a side.
#[allow(clippy::too_many_arguments)]
fn wall_level<const D: usize>(
    a: usize,
    on_side: bool,
    idx: &mut [isize; D],
    min: &[f64],
    inner: &[isize; D],
    pad: &[isize; D],
    sides: &[[bool; 2]],
    dx: f64,
    f: &mut impl FnMut(Vector<D>),
) {
    // Off every side so far and no lower axis with a side: only this axis's sides can hold points.
    let lower = (0..a).any(|b| pad[b] > 0 && (sides[b][0] || sides[b][1]));
    let all = on_side || lower;
    for (range, side) in [(-pad[a]..0, sides[a][0]), (0..inner[a], false), (inner[a]..inner[a] + pad[a], sides[a][1])] {
        if !(all || side) {
            continue;
        }
        for i in range {
            idx[a] = i;
            if a > 0 {
                wall_level::<D>(a - 1, on_side || side, idx, min, inner, pad, sides, dx, f);
            } else if on_side || side {
                let mut x = Vector::<D>::zeros();
                for b in 0..D {
                    x[b] = min[b] + (idx[b] as f64 + 0.5) * dx;
                }
                f(x);
            }
        }
    }
}

fn lattice<const D: usize>(
    min: &[f64],
    counts: [isize; D],
    lo: [isize; D],
    dx: f64,
    mut f: impl FnMut([isize; D], Vector<D>),
) {
    let mut idx = lo;
    loop {
        let mut x = Vector::<D>::zeros();
        for a in 0..D {
            x[a] = min[a] + (idx[a] as f64 + 0.5) * dx;
        }
        f(idx, x);
        let mut a = 0;
        loop {
            idx[a] += 1;
            if idx[a] < lo[a] + counts[a] {
                break;
            }
            idx[a] = lo[a];
            a += 1;
            if a == D {
                return;
            }
        }
    }
}

/// Build all particles of a scene.
pub fn build<const D: usize>(s: &Scene, eos: &Tait) -> Result<Particles<D>> {
    let mut p = Particles::<D>::default();
    // The block or wall box each particle came from, for error messages (see `source_name`).
    let mut source: Vec<u32> = Vec::new();
    let dx = s.dx;
    let vol = dx.powi(D as i32);
    let g = {
        let mut g = s.gravity.clone();
        g.resize(D, 0.0);
        Vector::<D>::from_iterator(g)
    };
    let gmag = g.norm();
    for (bi, b) in s.blocks.iter().enumerate() {
        let counts: [isize; D] = std::array::from_fn(|a| axis_count(b.min[a], b.max[a], dx) as isize);
        let mut vel0 = Vector::<D>::zeros();
        for (a, v) in b.velocity.iter().enumerate() {
            vel0[a] = *v;
        }
        let (grad, centre) = (b.field_gradient::<D>(), Vector::<D>::from_fn(|a, _| b.field_centre(a)));
        // The free surface of a hydrostatic block: its corner farthest against gravity.
        let ghat = if gmag > 0.0 { g / gmag } else { g };
        let surface: Vec<f64> = (0..D).map(|a| if ghat[a] < 0.0 { b.max[a] } else { b.min[a] }).collect();
        let inside = |x: &Vector<D>| match b.shape {
            Shape::Box => true,
            Shape::Ellipsoid | Shape::CylinderX | Shape::CylinderY | Shape::CylinderZ => {
                let along = b.shape.cylinder_axis();
                let q: f64 = (0..D)
                    .filter(|&a| Some(a) != along)
                    .map(|a| {
                        let (c, half) = (0.5 * (b.min[a] + b.max[a]), 0.5 * (b.max[a] - b.min[a]));
                        ((x[a] - c) / half).powi(2)
                    })
                    .sum();
                q <= 1.0
            }
        };
        lattice::<D>(&b.min, counts, [0; D], dx, |_, x| {
            if !inside(&x) {
                return;
            }
            let vel = vel0 + grad * (x - centre);
            let (v, rho) = match b.initial {
                Initial::Uniform => (vel, eos.rho0),
                Initial::Hydrostatic => {
                    let depth: f64 = (0..D).map(|a| ghat[a] * (x[a] - surface[a])).sum();
                    (vel, eos.density(eos.hydrostatic_pressure(gmag, depth.max(0.0))))
                }
                Initial::TaylorGreen => {
                    let u = b.speed.unwrap_or(1.0);
                    let l = b.max[0] - b.min[0];
                    let k = 2.0 * PI / l;
                    let (xx, yy) = (x[0] - b.min[0], x[1] - b.min[1]);
                    let mut v = vel;
                    v[0] += -u * (k * xx).cos() * (k * yy).sin();
                    v[1] += u * (k * xx).sin() * (k * yy).cos();
                    let pr = -eos.rho0 * u * u / 4.0 * ((2.0 * k * xx).cos() + (2.0 * k * yy).cos());
                    (v, eos.density(pr))
                }
            };
            p.push(x, v, rho, rho * vol, Kind::Fluid);
            source.push(bi as u32);
        });
    }
    let n_fluid = p.len();
    if n_fluid == 0 && s.nozzles.is_empty() {
        return Err(Error::input("block", "the scene has no fluid particles"));
    }
    let layers = s.wall_layers() as isize;
    for (wi, w) in s.wall_boxes.iter().enumerate() {
        let sides = wall_sides(s, w, D);
        let mut vel = Vector::<D>::zeros();
        for (a, v) in w.velocity.iter().enumerate() {
            vel[a] = *v;
        }
        let mut inner = [0isize; D];
        let mut pad = [0isize; D];
        for a in 0..D {
            // Only the sides are built, so a side may face a box too wide to count in integers.
            let c = axis_count_f(w.min[a], w.max[a], dx);
            if c > 1e15 {
                return Err(Error::input(
                    format!("wall.{wi}.max"),
                    format!("expected a box at most 1e15 spacings wide, got {c:.3e} on axis {a}"),
                ));
            }
            inner[a] = c as isize;
            pad[a] = if s.periodic(a) { 0 } else { layers };
        }
        wall_lattice::<D>(&w.min, inner, pad, &sides, dx, &mut |x| {
            p.push(x, vel, eos.rho0, eos.rho0 * vol, Kind::Wall);
            source.push((s.blocks.len() + wi) as u32);
        });
    }
    check_overlap(s, &p, &source)?;
    Ok(p)
}

/// `block.N` or `wall.N` for a source index of [`build`] (blocks first, then wall boxes).
fn source_name(s: &Scene, src: u32) -> String {
    let i = src as usize;
    if i < s.blocks.len() {
        format!("block.{i}")
    } else {
        format!("wall.{}", i - s.blocks.len())
    }
}

/// Fluid particles may not sit closer than 0.9 dx to a wall particle or to a particle of
/// another block: on a shared lattice neighbours are dx apart, so anything closer means the
/// two share space, whatever the offset between their lattices.
///
/// Particles are binned in cells of dx, keyed linearly over their bounding box and sorted
/// (16 B a particle, where a hash map of cell lists took over 100); the three cells along the
/// last axis are one key range, so each fluid particle makes 3^(D−1) binary searches.
fn check_overlap<const D: usize>(s: &Scene, p: &Particles<D>, source: &[u32]) -> Result<()> {
    let dx = s.dx;
    let n = p.len();
    if n == 0 {
        return Ok(());
    }
    let cell = |x: &Vector<D>, a: usize| (x[a] / dx).floor() as i64;
    let mut lo = [i64::MAX; D];
    let mut hi = [i64::MIN; D];
    for x in &p.x {
        for a in 0..D {
            lo[a] = lo[a].min(cell(x, a));
            hi[a] = hi[a].max(cell(x, a));
        }
    }
    // Strides of the linear key, with a cell of margin on each side for the ±1 offsets.
    let mut stride = [0u64; D];
    let mut total: u64 = 1;
    for a in (0..D).rev() {
        stride[a] = total;
        let too_wide =
            || Error::input("dx", "the scene spans more cells of dx than a 64-bit key holds; use a larger dx");
        let extent = u64::try_from(hi[a] as i128 - lo[a] as i128 + 3).map_err(|_| too_wide())?;
        total = total.checked_mul(extent).ok_or_else(too_wide)?;
    }
    let key = |c: &[i64; D]| -> u64 { (0..D).map(|a| (c[a] - lo[a] + 1) as u64 * stride[a]).sum() };
    let mut sorted: Vec<(u64, u32)> = Vec::with_capacity(n);
    for (i, x) in p.x.iter().enumerate() {
        let c: [i64; D] = std::array::from_fn(|a| cell(x, a));
        sorted.push((key(&c), i as u32));
    }
    sorted.sort_unstable();
    let lim2 = (0.9 * dx) * (0.9 * dx);
    let last = D - 1;
    for i in (0..n).filter(|&i| p.kind[i] != Kind::Wall) {
        let x = &p.x[i];
        let base: [i64; D] = std::array::from_fn(|a| cell(x, a));
        // Offsets −1..=1 on every axis but the last, which is the contiguous key range.
        for code in 0..3usize.pow(last as u32) {
            let mut c = base;
            let mut rest = code;
            for ca in c.iter_mut().take(last) {
                *ca += (rest % 3) as i64 - 1;
                rest /= 3;
            }
            c[last] -= 1;
            let k0 = key(&c);
            let k1 = k0 + 2 * stride[last];
            let from = sorted.partition_point(|&(k, _)| k < k0);
            for &(k, j) in &sorted[from..] {
                if k > k1 {
                    break;
                }
                let j = j as usize;
                if j == i || source[i] == source[j] || (p.x[j] - x).norm_squared() >= lim2 {
                    continue;
                }
                let what = if p.kind[j] == Kind::Wall { "a wall" } else { "another fluid block" };
                return Err(Error::input(
                    source_name(s, source[i]),
                    format!(
                        "fluid overlaps {what} ({}) near {:?}: move the block or the wall so they do not share space",
                        source_name(s, source[j]),
                        x.as_slice()
                    ),
                ));
            }
        }
    }
    Ok(())
}
