//! Particle shifting: silent on a regular lattice, pushes particles from crowded to sparse
//! regions (so a disordered lattice relaxes), leaves free-surface particles alone or (with
//! `free_surface = "tangential"`) shifts them only along the surface, and carries the
//! convective correction (u_s·∇)v of the relative motion.

use sphjet::math::Vector;
use sphjet::{Scene, Simulation};

fn ov(pairs: &[(&str, &str)]) -> Vec<(String, String)> {
    pairs.iter().map(|(k, v)| (k.to_string(), v.to_string())).collect()
}

/// The periodic Taylor-Green box at rest (uniform block), inviscid, 20 × 20.
fn box_at_rest(shifting: bool) -> Simulation<2> {
    let on = if shifting { "true" } else { "false" };
    let o = ov(&[
        ("dx", "0.05"),
        ("viscosity", "0.0"),
        ("terms.shifting.enabled", on),
        ("terms.density_diffusion.enabled", "false"),
    ]);
    let mut scene = Scene::load("taylor-green-2d", &o).unwrap();
    scene.blocks[0].initial = sphjet::scene::Initial::Uniform;
    scene.blocks[0].speed = None;
    Simulation::new(scene).unwrap()
}

/// Coefficient of variation of the nearest-neighbour distance (periodic unit box).
fn disorder(s: &Simulation<2>) -> f64 {
    let x = &s.particles.x;
    let d: Vec<f64> = (0..x.len())
        .map(|i| {
            (0..x.len())
                .filter(|&j| j != i)
                .map(|j| {
                    let mut r = x[i] - x[j];
                    for a in 0..2 {
                        r[a] -= r[a].round();
                    }
                    r.norm()
                })
                .fold(f64::INFINITY, f64::min)
        })
        .collect();
    let mean = d.iter().sum::<f64>() / d.len() as f64;
    (d.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / d.len() as f64).sqrt() / mean
}

/// Deterministic pseudo-random displacement in [−1, 1]² for particle i.
fn jitter(i: usize) -> Vector<2> {
    let f = |k: f64| ((i as f64 + 1.0) * k).sin() * 43758.5453 % 1.0;
    Vector::<2>::new(f(12.9898), f(78.233))
}

#[test]
fn lattice_gets_no_shift() {
    let s = box_at_rest(true);
    let p = &s.particles;
    let max = p.drift.iter().map(|u| u.norm()).fold(0.0, f64::max);
    // U = 1 m/s: a shift velocity of 1e-10 U is round-off on a perfect lattice.
    assert!(max < 1e-10, "max |u_s| on the lattice = {max:e}");
}

#[test]
fn shift_points_away_from_a_crowded_neighbour_and_relaxes_disorder() {
    let mut s = box_at_rest(true);
    let dx = s.model.dx;
    // Move one particle a third of the way toward its right-hand neighbour.
    let i = 0;
    let xi = s.particles.x[i];
    let right =
        (0..s.particles.len()).find(|&j| ((s.particles.x[j] - xi) - Vector::<2>::new(dx, 0.0)).norm() < 1e-9).unwrap();
    let id_i = s.particles.id[i];
    let id_r = s.particles.id[right];
    s.particles.x[i][0] += dx / 3.0;
    s.evaluate().unwrap();
    let p = &s.particles;
    let find = |id| p.id.iter().position(|&k| k == id).unwrap();
    let (ui, ur) = (p.drift[find(id_i)], p.drift[find(id_r)]);
    assert!(ui[0] < 0.0 && ur[0] > 0.0, "the pair should be pushed apart: u_i = {ui:?}, u_right = {ur:?}");
    assert!(ui[1].abs() < 1e-3 * ui[0].abs(), "a shift along x only, by symmetry: {ui:?}");

    // A lattice jittered by ±0.2 Δx relaxes when particles move with u_s alone.
    let mut s = box_at_rest(true);
    for k in 0..s.particles.len() {
        s.particles.x[k] += jitter(k) * (0.2 * dx);
    }
    s.evaluate().unwrap();
    let before = disorder(&s);
    // Pseudo-time step: at most 0.05 Δx per move.
    for _ in 0..40 {
        let umax = s.particles.drift.iter().map(|u| u.norm()).fold(0.0, f64::max);
        let tau = 0.05 * dx / umax;
        for k in 0..s.particles.len() {
            let u = s.particles.drift[k];
            s.particles.x[k] += u * tau;
            for a in 0..2 {
                s.particles.x[k][a] = s.particles.x[k][a].rem_euclid(1.0);
            }
        }
        s.evaluate().unwrap();
    }
    let after = disorder(&s);
    assert!(after < 0.5 * before, "disorder {before:.4} → {after:.4}");
}

/// A 2-D block `width` m wide in a large box, no walls, no gravity, shifting on with
/// `free_surface` = `mode`: the outer rows have a truncated kernel.
fn free_block(mode: &str, width: f64) -> Scene {
    let max = format!("[{width}, 0.292]");
    let mode = format!("\"{mode}\"");
    let o = ov(&[
        ("dx", "0.01"),
        ("gravity", "[0.0, 0.0]"),
        ("block.0.initial", "\"uniform\""),
        ("terms.shifting.enabled", "true"),
        ("terms.shifting.reference_speed", "1.0"),
        ("terms.shifting.free_surface", &mode),
        ("viscosity", "0.0"),
        ("block.0.max", &max),
    ]);
    let mut scene = Scene::load("dam-break-2d", &o).unwrap();
    scene.wall_boxes.clear();
    scene.domain.min = vec![-1.0, -1.0];
    scene.domain.max = vec![2.0, 2.0];
    scene
}

#[test]
fn free_surface_particles_are_not_shifted() {
    let s = Simulation::<2>::new(free_block("skip", 0.146)).unwrap();
    let p = &s.particles;
    let (lo, hi) =
        p.x.iter()
            .fold((Vector::<2>::repeat(f64::MAX), Vector::<2>::repeat(f64::MIN)), |(l, h), x| (l.inf(x), h.sup(x)));
    let h = s.model.h;
    let (mut edge, mut inner) = (0, 0);
    for (x, u) in p.x.iter().zip(&p.drift) {
        let d = (x - lo).min().min((hi - x).min());
        if d < 0.5 * s.model.dx {
            assert_eq!(u.norm(), 0.0, "surface particle at {x:?} shifted by {u:?}");
            edge += 1;
        } else if d > 2.0 * h {
            assert!(u.norm() < 1e-10, "interior particle at {x:?} shifted by {u:?}");
            inner += 1;
        }
    }
    assert!(edge > 10 && inner > 10, "{edge} surface and {inner} interior particles checked");
}

#[test]
fn shifted_particles_carry_the_convective_correction() {
    // A linear shear v = (S y, 0) on a lattice with one particle displaced: the extra
    // acceleration of shifting must be (u_s·∇)v = (S u_s,y, 0).
    let shear = 2.0;
    let rates = |shifting: bool| {
        let mut s = box_at_rest(shifting);
        let dx = s.model.dx;
        let p = &mut s.particles;
        // Inner particle: away from the periodic seam, where v = S y jumps.
        let i = (0..p.len())
            .find(|&k| (p.x[k] - Vector::<2>::new(0.5 * dx + 10.0 * dx, 0.5 * dx + 9.0 * dx)).norm() < 1e-9)
            .unwrap();
        let id = p.id[i];
        p.x[i] += Vector::<2>::new(0.2 * dx, 0.3 * dx);
        for k in 0..p.len() {
            let v = Vector::<2>::new(shear * p.x[k][1], 0.0);
            p.v[k] = v;
            p.v_eval[k] = v;
        }
        s.evaluate().unwrap();
        let p = &s.particles;
        let k = p.id.iter().position(|&q| q == id).unwrap();
        (p.a[k], p.drift[k])
    };
    let (a_off, _) = rates(false);
    let (a_on, us) = rates(true);
    let extra = a_on - a_off;
    let expect = Vector::<2>::new(shear * us[1], 0.0);
    assert!(us.norm() > 0.0);
    // The SPH gradient of a linear field is exact to a few per cent on a near-lattice.
    assert!((extra - expect).norm() <= 0.05 * expect.norm(), "extra a = {extra:?}, (u_s·∇)v = {expect:?}");
}

#[test]
fn shifting_needs_a_reference_speed() {
    // With c0 given and no v_ref, the shift has no speed scale.
    let mut scene = Scene::load("taylor-green-2d", &[]).unwrap();
    scene.eos.v_ref = None;
    scene.eos.c0 = Some(10.0);
    scene.terms.shifting.enabled = true;
    let err = scene.validate().unwrap_err().to_string();
    assert!(err.contains("terms.shifting.reference_speed"), "{err}");
}

#[test]
fn shift_diffusion_number_is_capped() {
    // TG default: A = 4, CFL 0.25, Ma = 0.1 → D Δt/h² = 0.1, at the cap; K = 10 (Ma 0.32)
    // would be 0.32 uncapped, and must be held at 0.1.
    for (k, capped) in [("100.0", false), ("10.0", true)] {
        let s = Simulation::<2>::new(Scene::load("taylor-green-2d", &ov(&[("dx", "0.05"), ("p0_factor", k)])).unwrap())
            .unwrap();
        let m = &s.model;
        let sh = m.shifting.unwrap();
        let uncapped = 4.0 * m.h * 1.0;
        let number = sh.scale * (m.cfl * m.h / m.eos.c0) / (m.h * m.h);
        assert!(number <= sphjet::model::MAX_SHIFT_DIFFUSION_NUMBER * (1.0 + 1e-12), "K = {k}: D Δt/h² = {number}");
        if capped {
            assert!(sh.scale < 0.5 * uncapped, "K = {k}: scale {} against uncapped {uncapped}", sh.scale);
        } else {
            assert!((sh.scale - uncapped).abs() <= 1e-6 * uncapped, "K = {k}: scale {} against {uncapped}", sh.scale);
        }
    }
}

#[test]
fn tangential_mode_shifts_surface_particles_only_along_the_surface() {
    use sphjet::kernel::{CubicSpline, Kernel};
    // The same block; one particle of the top row, away from the corners, moved by 0.3 Δx
    // along the row towards its right-hand neighbour.
    let mut s = Simulation::<2>::new(free_block("tangential", 0.4)).unwrap();
    let dx = s.model.dx;
    let (top, mid) = {
        let x = &s.particles.x;
        let top = x.iter().map(|x| x[1]).fold(f64::MIN, f64::max);
        let (xmin, xmax) = x.iter().fold((f64::MAX, f64::MIN), |(l, h), x| (l.min(x[0]), h.max(x[0])));
        (top, 0.5 * (xmin + xmax))
    };
    let k = (0..s.particles.len())
        .filter(|&i| s.particles.x[i][1] == top)
        .min_by(|&a, &b| (s.particles.x[a][0] - mid).abs().total_cmp(&(s.particles.x[b][0] - mid).abs()))
        .unwrap();
    let id = s.particles.id[k];
    s.particles.x[k][0] += 0.3 * dx;
    s.evaluate().unwrap();
    let p = &s.particles;
    let i = (0..p.len()).find(|&i| p.id[i] == id).unwrap();
    // Its colour gradient Σ_j V_j ∇_i W_ij by brute force: the shift must be normal to it.
    let kernel = CubicSpline::new(s.model.h, 2);
    let mut colour = Vector::<2>::zeros();
    for j in 0..p.len() {
        let xij = p.x[i] - p.x[j];
        let r = xij.norm();
        if j != i && r < kernel.support() {
            colour += xij * (kernel.dw_over_r(r) * p.m[j] / p.rho_eval[j]);
        }
    }
    let u = p.drift[i];
    let n = colour.normalize();
    assert!(u.norm() > 0.0, "the displaced surface particle is not shifted");
    assert!(u.dot(&n).abs() < 1e-12 * u.norm(), "u_s = {u:?} has a component {:e} along n = {n:?}", u.dot(&n));
    // Back along the row, away from the neighbour it crowds.
    assert!(u[0] < 0.0, "u_s = {u:?}");
    // The undisturbed top row, beyond the support 2 h of the displaced particle and of the
    // block's ends: no shift (its concentration gradient is normal to the surface and
    // projected out).
    let (xmin, xmax) = p.x.iter().fold((f64::MAX, f64::MIN), |(l, h), x| (l.min(x[0]), h.max(x[0])));
    let reach = 2.0 * s.model.h + 1e-9;
    let mut checked = 0;
    for j in 0..p.len() {
        let xj = p.x[j][0];
        if p.x[j][1] == top && (xj - p.x[i][0]).abs() > reach && xj - xmin > reach && xmax - xj > reach {
            assert!(p.drift[j].norm() < 1e-10, "top-row particle at {:?} shifted by {:?}", p.x[j], p.drift[j]);
            checked += 1;
        }
    }
    assert!(checked > 10, "{checked} top-row particles checked");
}
