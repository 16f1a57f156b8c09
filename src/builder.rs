//! Turns a validated [`Scene`] into particles: fluid blocks and walls on lattices of spacing dx.

use crate::eos::Tait;
use crate::error::{Error, Result};
use crate::math::Vector;
use crate::particles::{Kind, Particles};
use crate::scene::{side_axis, Initial, MeshSide, Scene, Shape, WallBox};
use std::f64::consts::PI;

/// Particles needed by the scene, counted before anything is allocated: box blocks and walls
/// exactly (an ellipsoid or cylinder block as its whole box, an upper bound), nozzle buffers,
/// and in a scene without an outflow region every particle its nozzles inject up to
/// `time.t_end` (none leave; at most the domain's volume / dx^D of them).
/// Infinite when a count overflows, so a huge request is refused rather than built.
pub fn estimate_particles(s: &Scene) -> f64 {
    let d = s.dim;
    let mut n = 0.0;
    // Mesh blocks and walls are counted by their reader, which refuses a mesh whose lattice
    // would be too large (sphjet.geometry's max_points).
    for b in s.blocks.iter().filter(|b| b.mesh.is_none()) {
        n += (0..d).map(|a| axis_count_f(b.min[a], b.max[a], s.dx)).product::<f64>();
    }
    let layers = s.wall_layers() as f64;
    for w in s.wall_boxes.iter().filter(|w| w.mesh.is_none()) {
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
        // A nozzle beyond a symmetry plane is not built; one centred on a plane, half of it.
        if s.beyond_symmetry(&z.centre).is_some() {
            continue;
        }
        let halves = (0..s.symmetry.len())
            .filter_map(|k| s.symmetry_side(k).map(|(a, _)| (a, s.symmetry[k].position)))
            .filter(|&(a, pos)| a < z.centre.len() && (z.centre[a] - pos).abs() <= 1e-9 * z.diameter)
            .count();
        let across = 0.5 * z.diameter / s.dx + 1.0;
        let columns = if d == 3 { PI * across * across } else { 2.0 * across } * 0.5f64.powi(halves as i32);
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

/// Build all particles of a scene; `more_fluid`: fluid will be added from arrays, so a
/// scene without blocks or nozzles is not refused.
pub fn build<const D: usize>(s: &Scene, eos: &Tait, more_fluid: bool) -> Result<Particles<D>> {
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
    for (bi, given) in s.blocks.iter().enumerate() {
        // A mesh block's points come from its reader; its box is their bounding box.
        let (b, mesh) = match &given.mesh {
            Some(path) => {
                let points = mesh_points::<D>(s, &format!("block.{bi}.mesh"), path, MeshFill::Fluid)?;
                let mut b = given.clone();
                b.min = (0..D).map(|a| points.iter().map(|x| x[a]).fold(f64::INFINITY, f64::min) - 0.5 * dx).collect();
                b.max =
                    (0..D).map(|a| points.iter().map(|x| x[a]).fold(f64::NEG_INFINITY, f64::max) + 0.5 * dx).collect();
                (std::borrow::Cow::Owned(b), Some(points))
            }
            None => (std::borrow::Cow::Borrowed(given), None),
        };
        let counts: [isize; D] = std::array::from_fn(|a| axis_count(b.min[a], b.max[a], dx) as isize);
        let mut vel0 = Vector::<D>::zeros();
        for (a, v) in b.velocity.iter().enumerate() {
            vel0[a] = *v;
        }
        let (grad, centre) = (b.field_gradient::<D>(), Vector::<D>::from_fn(|a, _| b.field_centre(a)));
        // The free surface of a hydrostatic block: its corner farthest against gravity.
        let ghat = if gmag > 0.0 { g / gmag } else { g };
        let surface: Vec<f64> = (0..D).map(|a| if ghat[a] < 0.0 { b.max[a] } else { b.min[a] }).collect();
        let along = b.cylinder_axis();
        let (centre_of, half) = (|a: usize| 0.5 * (b.min[a] + b.max[a]), |a: usize| 0.5 * (b.max[a] - b.min[a]));
        let inside = |x: &Vector<D>| match b.shape {
            Shape::Box => true,
            Shape::Slot => {
                // Long axis l, short axis s: a rectangle of half-length half(l) − r with
                // semicircular ends of radius r = half(s).
                let (l, sh) = if half(0) >= half(1) { (0, 1) } else { (1, 0) };
                let r = half(sh);
                let along_l = ((x[l] - centre_of(l)).abs() - (half(l) - r)).max(0.0);
                along_l * along_l + (x[sh] - centre_of(sh)).powi(2) <= r * r
            }
            _ => {
                let q: f64 =
                    (0..D).filter(|&a| Some(a) != along).map(|a| ((x[a] - centre_of(a)) / half(a)).powi(2)).sum();
                q <= 1.0
            }
        };
        let mut add = |x: Vector<D>| {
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
        };
        match mesh {
            Some(points) => points.into_iter().for_each(&mut add),
            None => lattice::<D>(&b.min, counts, [0; D], dx, |_, x| {
                if inside(&x) {
                    add(x)
                }
            }),
        }
    }
    let n_fluid = p.len();
    if n_fluid == 0 && s.nozzles.is_empty() && !more_fluid {
        return Err(Error::input("block", "the scene has no fluid particles"));
    }
    let layers = s.wall_layers() as isize;
    for (wi, w) in s.wall_boxes.iter().enumerate() {
        let mut vel = Vector::<D>::zeros();
        for (a, v) in w.velocity.iter().enumerate() {
            vel[a] = *v;
        }
        if let Some(path) = &w.mesh {
            let fill = MeshFill::Wall { layers: s.wall_layers(), solid: w.solid.unwrap_or(MeshSide::Inside) };
            for x in mesh_points::<D>(s, &format!("wall.{wi}.mesh"), path, fill)? {
                p.push(x, vel, eos.rho0, eos.rho0 * vol, Kind::Wall);
                source.push((s.blocks.len() + wi) as u32);
            }
            continue;
        }
        let sides = wall_sides(s, w, D);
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

/// Walls beyond a symmetry plane are dropped (their mirror images stand in for them); fluid
/// must lie strictly on the kept side. Run on every particle a simulation starts with.
pub fn clip_to_symmetry<const D: usize>(s: &Scene, p: &mut Particles<D>) -> Result<()> {
    let planes = crate::symmetry::Planes::<D>::from_scene(s);
    if planes.is_empty() {
        return Ok(());
    }
    let mut keep = vec![true; p.len()];
    for i in 0..p.len() {
        for (k, pl) in planes.planes.iter().enumerate() {
            let d = planes.distance(k, &p.x[i]);
            match p.kind[i] {
                Kind::Wall if d < 0.0 => keep[i] = false,
                Kind::Fluid if d <= 0.0 => {
                    return Err(Error::input(
                        format!("symmetry.{k}.position"),
                        format!(
                            "a fluid particle at {:?} lies on or beyond the plane at {} = {}; expected all fluid strictly on the domain's side of it",
                            p.x[i].as_slice(),
                            ["x", "y", "z"][pl.axis],
                            pl.position
                        ),
                    ))
                }
                _ => {}
            }
        }
    }
    p.retain(&keep);
    Ok(())
}

/// What a mesh's lattice points are for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MeshFill {
    /// The points inside the closed surface.
    Fluid,
    /// The points within `layers` spacings of the surface on its `solid` side.
    Wall { layers: usize, solid: MeshSide },
}

/// Reads a closed surface mesh at `path` and returns the lattice points domain.min + (i + ½) dx
/// that `fill` asks for, flat (`dim` numbers a point), or a one-line message of what is wrong.
pub type MeshReader =
    fn(path: &str, dim: usize, dx: f64, origin: &[f64], fill: MeshFill) -> std::result::Result<Vec<f64>, String>;

static MESH_READER: std::sync::OnceLock<MeshReader> = std::sync::OnceLock::new();

/// Install the mesh reader (the Python module installs `sphjet.geometry`, which reads meshes
/// with meshio); without one a scene with meshes is refused.
pub fn set_mesh_reader(reader: MeshReader) {
    let _ = MESH_READER.set(reader);
}

/// The lattice points of a mesh block or wall, through the installed reader.
fn mesh_points<const D: usize>(s: &Scene, field: &str, path: &str, fill: MeshFill) -> Result<Vec<Vector<D>>> {
    let Some(read) = MESH_READER.get() else {
        return Err(Error::input(
            field,
            "meshes are read by the Python package (sphjet.geometry, with meshio): run this scene through the `sphjet` console script or Python",
        ));
    };
    if !std::path::Path::new(path).is_file() {
        return Err(Error::input(
            field,
            format!("no such file: {path}; expected a closed surface mesh (STL, OBJ, VTK, ... as meshio reads)"),
        ));
    }
    let flat = read(path, D, s.dx, &s.domain.min, fill).map_err(|e| Error::input(field, e))?;
    if flat.len() % D != 0 || flat.iter().any(|v| !v.is_finite()) {
        return Err(Error::input(field, "the mesh reader returned malformed points"));
    }
    if flat.is_empty() {
        return Err(Error::input(
            field,
            format!("the mesh holds no lattice point at dx = {}; expected a mesh larger than dx", s.dx),
        ));
    }
    Ok(flat.chunks_exact(D).map(Vector::<D>::from_column_slice).collect())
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

/// Densities from pressures by the inverse EOS; a pressure that is not finite or not above
/// −P0 is refused, naming `field` and the row.
pub fn densities_from_pressures(field: &str, pressure: &[f64], eos: &Tait) -> Result<Vec<f64>> {
    if let Some(i) = pressure.iter().position(|q| !q.is_finite() || *q <= -eos.p0) {
        return Err(Error::input(
            field,
            format!("expected a finite pressure above -P0 = {:e} Pa, got {} in row {i}", -eos.p0, pressure[i]),
        ));
    }
    Ok(pressure.iter().map(|&q| eos.density(q)).collect())
}

/// Every density of the rows `checked` selects must be positive, finite and within `band`
/// (guards.density_band) of ρ0; the first that is not is refused, naming `field` and the row.
pub fn check_densities(field: &str, rho: &[f64], eos: &Tait, band: f64, checked: impl Fn(usize) -> bool) -> Result<()> {
    let bad = |r: f64| !(r.is_finite() && r > 0.0 && (r / eos.rho0 - 1.0).abs() <= band);
    match (0..rho.len()).find(|&i| checked(i) && bad(rho[i])) {
        Some(i) => Err(Error::input(
            field,
            format!(
                "expected a density within guards.density_band = {band} of rho0 = {} kg/m³, got {} in row {i}",
                eos.rho0, rho[i]
            ),
        )),
        None => Ok(()),
    }
}

/// Particles given as arrays (Python's `Simulation.from_particles`), added to a scene's own
/// blocks and walls before the first step. Fluid rows take a velocity (default 0), a density
/// or a pressure (not both; default ρ0) and a mass (default ρ dx^D); wall rows a prescribed
/// velocity (default 0). The wall model (Adami boundary particles) needs no normals.
#[derive(Clone, Debug, Default)]
pub struct Added<const D: usize> {
    pub fluid_positions: Vec<Vector<D>>,
    pub fluid_velocities: Option<Vec<Vector<D>>>,
    pub fluid_density: Option<Vec<f64>>,
    pub fluid_pressure: Option<Vec<f64>>,
    pub fluid_mass: Option<Vec<f64>>,
    pub wall_positions: Vec<Vector<D>>,
    pub wall_velocities: Option<Vec<Vector<D>>>,
}

impl<const D: usize> Added<D> {
    pub fn is_empty(&self) -> bool {
        self.fluid_positions.is_empty() && self.wall_positions.is_empty()
    }

    /// Check every array (lengths, finite values, positions inside the domain, positive
    /// masses, densities within the guard band) and append the rows to `p`.
    pub fn append_to(&self, s: &Scene, eos: &Tait, p: &mut Particles<D>) -> Result<()> {
        let n = self.fluid_positions.len();
        let rows = |field: &str, len: usize, n: usize| -> Result<()> {
            if len != n {
                return Err(Error::input(
                    field,
                    format!("expected {n} rows (one per row of its positions), got {len}"),
                ));
            }
            Ok(())
        };
        let finite = |field: &str, v: &[f64], i: usize| -> Result<()> {
            match v.iter().find(|c| !c.is_finite()) {
                Some(c) => Err(Error::input(field, format!("expected finite values, got {c} in row {i}"))),
                None => Ok(()),
            }
        };
        let inside = |field: &str, x: &Vector<D>, i: usize| -> Result<()> {
            for a in 0..D {
                if !(s.domain.min[a]..=s.domain.max[a]).contains(&x[a]) {
                    return Err(Error::input(
                        field,
                        format!(
                            "row {i} is outside the domain on axis {a}: {:e} not in [{}, {}]",
                            x[a], s.domain.min[a], s.domain.max[a]
                        ),
                    ));
                }
            }
            Ok(())
        };
        if self.fluid_density.is_some() && self.fluid_pressure.is_some() {
            return Err(Error::input("fluid.pressure", "give the fluid's density or its pressure, not both"));
        }
        for (i, x) in self.fluid_positions.iter().enumerate() {
            finite("fluid.positions", x.as_slice(), i)?;
            inside("fluid.positions", x, i)?;
        }
        if let Some(v) = &self.fluid_velocities {
            rows("fluid.velocities", v.len(), n)?;
            for (i, vi) in v.iter().enumerate() {
                finite("fluid.velocities", vi.as_slice(), i)?;
            }
        }
        let band = s.guards.density_band;
        let density: Vec<f64> = match (&self.fluid_density, &self.fluid_pressure) {
            (Some(rho), _) => {
                rows("fluid.density", rho.len(), n)?;
                rho.clone()
            }
            (None, Some(pr)) => {
                rows("fluid.pressure", pr.len(), n)?;
                densities_from_pressures("fluid.pressure", pr, eos)?
            }
            (None, None) => vec![eos.rho0; n],
        };
        let field = if self.fluid_density.is_some() { "fluid.density" } else { "fluid.pressure" };
        check_densities(field, &density, eos, band, |_| true)?;
        let vol = s.dx.powi(D as i32);
        if let Some(m) = &self.fluid_mass {
            rows("fluid.mass", m.len(), n)?;
            if let Some(i) = m.iter().position(|v| !(v.is_finite() && *v > 0.0)) {
                return Err(Error::input(
                    "fluid.mass",
                    format!("expected positive finite masses (kg), got {} in row {i}", m[i]),
                ));
            }
        }
        let nw = self.wall_positions.len();
        for (i, x) in self.wall_positions.iter().enumerate() {
            finite("walls.positions", x.as_slice(), i)?;
            inside("walls.positions", x, i)?;
        }
        if let Some(v) = &self.wall_velocities {
            rows("walls.velocities", v.len(), nw)?;
            for (i, vi) in v.iter().enumerate() {
                finite("walls.velocities", vi.as_slice(), i)?;
            }
        }
        for i in 0..n {
            let v = self.fluid_velocities.as_ref().map_or(Vector::zeros(), |v| v[i]);
            let m = self.fluid_mass.as_ref().map_or(density[i] * vol, |m| m[i]);
            p.push(self.fluid_positions[i], v, density[i], m, Kind::Fluid);
        }
        for i in 0..nw {
            let v = self.wall_velocities.as_ref().map_or(Vector::zeros(), |v| v[i]);
            p.push(self.wall_positions[i], v, eos.rho0, eos.rho0 * vol, Kind::Wall);
        }
        Ok(())
    }
}
