//! The particle lattice under a uniform pressure is an elastic solid (`sphjet::lattice`): its
//! shear moduli as lattice sums, checked against the kernel's analytic Hessian, and the engine's
//! own transverse wave on a periodic lattice against the sums' dispersion relation.

use sphjet::kernel::{CubicSpline, Kernel, WendlandC2};
use sphjet::lattice::{shear_moduli, shear_stiffness};
use sphjet::math::Vector;
use sphjet::{Scene, Simulation};

/// p̂·H·p̂ of the cubic spline, analytically: H = W'' ê êᵀ + (W'/r)(I − ê êᵀ).
fn cubic_hpp(h: f64, dim: usize, y: [f64; 3], p: [f64; 3]) -> f64 {
    let sigma =
        if dim == 2 { 10.0 / (7.0 * std::f64::consts::PI * h * h) } else { 1.0 / (std::f64::consts::PI * h.powi(3)) };
    let r = (y[0] * y[0] + y[1] * y[1] + y[2] * y[2]).sqrt();
    let q = r / h;
    let (d1, d2) = if q < 1.0 {
        (-3.0 * q + 2.25 * q * q, -3.0 + 4.5 * q)
    } else if q < 2.0 {
        (-0.75 * (2.0 - q).powi(2), 1.5 * (2.0 - q))
    } else {
        (0.0, 0.0)
    };
    let (w1, w2) = (sigma * d1 / h, sigma * d2 / (h * h));
    let pe = (p[0] * y[0] + p[1] * y[1] + p[2] * y[2]) / r;
    w2 * pe * pe + w1 / r * (1.0 - pe * pe)
}

/// The offsets y ≠ 0 of the square (cubic) lattice of spacing `dx` within `reach` of the origin.
fn offsets(reach: f64, dx: f64, dim: usize) -> Vec<[f64; 3]> {
    let n = (reach / dx).ceil() as i64;
    let lateral = if dim == 3 { n } else { 0 };
    let mut out = Vec::new();
    for a in -n..=n {
        for b in -n..=n {
            for c in -lateral..=lateral {
                if (a, b, c) != (0, 0, 0) {
                    out.push([a as f64 * dx, b as f64 * dx, c as f64 * dx]);
                }
            }
        }
    }
    out
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn cubic_stiffness_analytic(h: f64, dim: usize, k: [f64; 3], p: [f64; 3]) -> f64 {
    offsets(2.0 * h, 1.0, dim).into_iter().map(|y| cubic_hpp(h, dim, y, p) * dot(k, y).powi(2)).sum()
}

const D: f64 = std::f64::consts::FRAC_1_SQRT_2;

#[test]
fn shear_moduli_match_the_analytic_hessian() {
    for dim in [2, 3] {
        for h in [1.0, 1.2, 1.3, 1.5, 1.75, 2.0] {
            let g = shear_moduli(CubicSpline::new(h, dim), 1.0, dim);
            let c44 = cubic_stiffness_analytic(h, dim, [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]);
            let cp = cubic_stiffness_analytic(h, dim, [D, D, 0.0], [D, -D, 0.0]);
            // The central difference straddles the kinks of W''' (q = 1, 2): about 1e-5 h/Δx.
            assert!((g.c44 - c44).abs() < 1e-5, "dim {dim} h {h}: c44 {} against {c44}", g.c44);
            assert!((g.c_prime - cp).abs() < 1e-5, "dim {dim} h {h}: c' {} against {cp}", g.c_prime);
        }
    }
    // The values docs/model.md quotes for the scenes' h = 1.3 Δx.
    let g3 = shear_moduli(CubicSpline::new(1.3, 3), 1.0, 3);
    assert!((g3.c44 - 0.059).abs() < 5e-4 && (g3.c_prime - 0.091).abs() < 5e-4, "{g3:?}");
    let g2 = shear_moduli(CubicSpline::new(1.3, 2), 1.0, 2);
    assert!((g2.c44 - 0.070).abs() < 5e-4 && (g2.c_prime - 0.032).abs() < 5e-4, "{g2:?}");
}

#[test]
fn shear_moduli_vanish_as_the_kernel_widens() {
    // The continuum has no shear modulus; the lattice sum tends to the integral as h/Δx grows.
    for dim in [2, 3] {
        let near = shear_moduli(CubicSpline::new(1.3, dim), 1.0, dim);
        let wide = shear_moduli(CubicSpline::new(4.0, dim), 1.0, dim);
        let w = shear_moduli(WendlandC2::new(4.0, dim), 1.0, dim);
        let largest = [wide.c44, wide.c_prime, w.c44, w.c_prime].iter().fold(0.0f64, |m, v| m.max(v.abs()));
        assert!(largest < 3e-3, "dim {dim}: moduli at h = 4 Δx {wide:?} {w:?}");
        assert!(near.c44.abs().max(near.c_prime.abs()) > 15.0 * largest, "dim {dim}: {near:?}");
    }
}

/// ω² of a transverse wave exp(i k·x) with polarisation p̂ on the lattice under pressure P, in
/// the linearised pressure term: (2P/ρ) V Σ_j (p̂·H·p̂)(1 − cos k·y_j). Its long-wave limit is
/// g (P/ρ) k², g = `shear_stiffness`; at the test boxes' k this exact form is used.
fn lattice_omega2(h: f64, dx: f64, dim: usize, k: [f64; 3], p: [f64; 3], pressure: f64, rho: f64) -> f64 {
    let vol = dx.powi(dim as i32);
    let s: f64 =
        offsets(2.0 * h, dx, dim).into_iter().map(|y| vol * cubic_hpp(h, dim, y, p) * (1.0 - dot(k, y).cos())).sum();
    2.0 * pressure / rho * s
}

/// A periodic box of n Δx a side, at a uniform pressure, with the transverse velocity wave
/// U p̂ sin(k·x): the time of the first zero of its amplitude, or None if it does not cross zero
/// before `t_max` (a liquid's shear wave only decays).
fn first_zero<const DIM: usize>(n: usize, pressure: f64, diagonal: bool, t_max: f64) -> Option<f64> {
    let dx = 1e-4;
    let l = n as f64 * dx;
    let axes = if DIM == 3 { "[true, true, true]" } else { "[true, true]" };
    let zeros = if DIM == 3 { "[0.0, 0.0, 0.0]" } else { "[0.0, 0.0]" };
    let top = if DIM == 3 { format!("[{l}, {l}, {l}]") } else { format!("[{l}, {l}]") };
    let text = format!(
        "name = \"shear box\"\ndim = {DIM}\ndx = {dx}\nh_over_dx = 1.3\nkernel = \"cubic\"\n\
         [domain]\nmin = {zeros}\nmax = {top}\nperiodic = {axes}\n\
         [fluid]\nrho0 = 1000.0\nviscosity = 0.0005\n[eos]\nc0 = 20.0\n\
         [time]\nt_end = 1.0\noutput_interval = 1.0\n\
         [[block]]\nmin = {zeros}\nmax = {top}\n"
    );
    let scene = Scene::parse("shear box", &text, &[]).unwrap();
    let mut s = Simulation::<DIM>::new(scene).unwrap();
    let np = s.n_particles();
    s.set_fluid_pressure(&vec![pressure; np]).unwrap();
    let k0 = 2.0 * std::f64::consts::PI / l;
    let (k, p) = if diagonal { ([k0, k0, 0.0], [D, -D, 0.0]) } else { ([0.0, k0, 0.0], [1.0, 0.0, 0.0]) };
    let phase = |x: &Vector<DIM>| k[0] * x[0] + k[1] * x[1];
    let u = 1e-3;
    let v: Vec<Vector<DIM>> =
        s.particles.x.iter().map(|x| Vector::<DIM>::from_fn(|a, _| u * p[a] * phase(x).sin())).collect();
    s.set_fluid_velocities(&v).unwrap();
    let amplitude = |s: &Simulation<DIM>| -> f64 {
        let ps = &s.particles;
        (0..ps.len()).map(|i| (ps.v[i][0] * p[0] + ps.v[i][1] * p[1]) * phase(&ps.x[i]).sin()).sum::<f64>()
    };
    let (mut t0, mut a0) = (s.time, amplitude(&s));
    while s.time < t_max {
        s.step().unwrap();
        let a1 = amplitude(&s);
        if a1 <= 0.0 {
            return Some(t0 + (s.time - t0) * a0 / (a0 - a1));
        }
        (t0, a0) = (s.time, a1);
    }
    None
}

/// The wave's quarter period against the sums' (measured: within 0.2 % in 2-D and 3-D, along an
/// axis and a diagonal), and no turn at P = 0.
fn check_wave<const DIM: usize>(n: usize, diagonal: bool) {
    let (pressure, rho, dx) = (1456.0, 1000.0, 1e-4);
    let k0 = 2.0 * std::f64::consts::PI / (n as f64 * dx);
    let (k, p) = if diagonal { ([k0, k0, 0.0], [D, -D, 0.0]) } else { ([0.0, k0, 0.0], [1.0, 0.0, 0.0]) };
    // The pressure is set through the EOS, so ρ is slightly above ρ0; the sums use ρ0 and the
    // particles' mass over ρ0 Δx^D, which is what the pressure term sees to O(P/(ρ0 c0²)).
    let omega = lattice_omega2(1.3e-4, dx, DIM, k, p, pressure, rho).sqrt();
    let t_quarter = std::f64::consts::FRAC_PI_2 / omega;
    let t = first_zero::<DIM>(n, pressure, diagonal, 3.0 * t_quarter).unwrap_or_else(|| {
        panic!("dim {DIM}, diagonal {diagonal}: the shear wave did not turn within 3 quarter periods")
    });
    println!("dim {DIM}, diagonal {diagonal}: quarter period {t:.4e} s, lattice sum {t_quarter:.4e} s");
    assert!(
        (t / t_quarter - 1.0).abs() < 0.02,
        "dim {DIM}, diagonal {diagonal}: quarter period {t} against the lattice sum's {t_quarter}"
    );
    // At zero pressure the same wave only decays: no zero within three times that.
    assert_eq!(first_zero::<DIM>(n, 0.0, diagonal, 3.0 * t_quarter), None, "dim {DIM}: a liquid at P = 0 turned");
}

#[test]
fn a_pressurised_lattice_carries_a_shear_wave_2d() {
    check_wave::<2>(16, false);
    check_wave::<2>(16, true);
}

#[test]
#[ignore = "slow tier (12 s on 2 cores): cargo test -- --ignored"]
fn a_pressurised_lattice_carries_a_shear_wave_3d() {
    check_wave::<3>(10, false);
    check_wave::<3>(10, true);
}

#[test]
fn stiffness_is_the_long_wave_limit_of_the_dispersion() {
    // g (P/ρ) k² against the finite-k sum at a long wave: the two definitions agree.
    for dim in [2, 3] {
        let g = shear_stiffness(CubicSpline::new(1.3, dim), 1.0, dim, [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]);
        let k = 1e-3;
        let w2 = lattice_omega2(1.3, 1.0, dim, [0.0, k, 0.0], [1.0, 0.0, 0.0], 1.0, 1.0);
        assert!((w2 / (g * k * k) - 1.0).abs() < 1e-4, "dim {dim}: {w2} against {}", g * k * k);
    }
}
