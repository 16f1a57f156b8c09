//! Kernel properties: normalisation, vanishing gradient integral, first-moment identity, the
//! analytic gradient against finite differences, compact support, positivity and monotonicity.
//! Every check runs for both kernels in 2-D and 3-D and for several smoothing lengths, so a
//! wrong σ_d, a wrong h power in the gradient or a wrong branch would all be caught.

use sphjet::kernel::{CubicSpline, Kernel, KernelKind, WendlandC2};
use std::f64::consts::PI;

/// Smoothing lengths spanning the scenes' range (Poiseuille's 3e-5 m to a unit box).
const HS: [f64; 4] = [3.25e-5, 0.004745, 0.1, 1.0];

/// Composite Simpson's rule of `f` on [a, b] with `n` (even) intervals.
fn simpson(f: impl Fn(f64) -> f64, a: f64, b: f64, n: usize) -> f64 {
    assert!(n % 2 == 0);
    let step = (b - a) / n as f64;
    let mut s = f(a) + f(b);
    for k in 1..n {
        let x = a + k as f64 * step;
        s += if k % 2 == 1 { 4.0 * f(x) } else { 2.0 * f(x) };
    }
    s * step / 3.0
}

/// ∫_0^{2h} g(r) S_d(r) dr, S_d = 2πr (2-D) or 4πr² (3-D), split at r = h where the cubic
/// spline changes polynomial (each piece is then a polynomial and Simpson converges as n⁻⁴).
fn radial_integral(g: impl Fn(f64) -> f64, h: f64, dim: usize) -> f64 {
    let measure = |r: f64| if dim == 2 { 2.0 * PI * r } else { 4.0 * PI * r * r };
    let f = |r: f64| g(r) * measure(r);
    simpson(&f, 0.0, h, 20_000) + simpson(&f, h, 2.0 * h, 20_000)
}

fn kernels_for(h: f64, dim: usize) -> Vec<(&'static str, Box<dyn Fn(f64) -> f64>, Box<dyn Fn(f64) -> f64>, f64)> {
    let c = CubicSpline::new(h, dim);
    let w = WendlandC2::new(h, dim);
    vec![
        ("cubic", Box::new(move |r| c.w(r)), Box::new(move |r| c.dw_over_r(r)), c.support()),
        ("wendland2", Box::new(move |r| w.w(r)), Box::new(move |r| w.dw_over_r(r)), w.support()),
    ]
}

#[test]
fn normalised_to_one_by_radial_quadrature() {
    for dim in [2, 3] {
        for h in HS {
            for (name, w, _, _) in kernels_for(h, dim) {
                let integral = radial_integral(&w, h, dim);
                // Simpson on 2×20 000 intervals of piecewise polynomials of degree ≤ 7 is exact
                // to ~1e-15; 1e-6 is the normalisation accuracy asked for, and a wrong σ_d is
                // off by tens of percent.
                assert!((integral - 1.0).abs() < 1e-6, "{name} {dim}-D h={h}: ∫W dV = {integral}");
            }
        }
    }
}

/// First moment of the gradient: ∫ x_a ∂_b W dV = −δ_ab (integration by parts with ∫W = 1).
/// In radial form, ∫ r² (1/r)(dW/dr) dV = −dim. This checks the gradient's normalisation
/// (σ_d/h² and the polynomial coefficients) independently of finite differences.
#[test]
fn gradient_first_moment_is_minus_identity() {
    for dim in [2, 3] {
        for h in HS {
            for (name, _, dw, _) in kernels_for(h, dim) {
                let m = radial_integral(|r| r * r * dw(r), h, dim) / dim as f64;
                // Same quadrature accuracy as the normalisation check.
                assert!((m + 1.0).abs() < 1e-6, "{name} {dim}-D h={h}: ∫ x_a ∂_a W = {m}, expected -1");
            }
        }
    }
}

/// Lattice sums over a fine lattice with a generic (non-symmetric) offset, so symmetry does not
/// make the sums trivially right: Σ W ΔV ≈ 1, Σ ∇W ΔV ≈ 0, Σ x ⊗ ∇W ΔV ≈ −I.
fn lattice_sums<const D: usize>(
    w: &dyn Fn(f64) -> f64,
    dw: &dyn Fn(f64) -> f64,
    h: f64,
) -> (f64, [f64; D], [[f64; D]; D], f64) {
    let n = 40; // lattice points per h
    let dx = h / n as f64;
    let offset = [0.3141592, 0.2718281, 0.5772156];
    let range: usize = 2 * n + 2;
    let dv = dx.powi(D as i32);
    let mut sw = 0.0;
    let mut sg = [0.0; D];
    let mut sabs = 0.0;
    let mut sm = [[0.0; D]; D];
    let total = (2 * range + 1).pow(D as u32);
    for flat in 0..total {
        let mut rem = flat;
        let mut x = [0.0; D];
        for a in 0..D {
            let k = (rem % (2 * range + 1)) as f64 - range as f64;
            rem /= 2 * range + 1;
            x[a] = (k + offset[a]) * dx;
        }
        let r = x.iter().map(|v| v * v).sum::<f64>().sqrt();
        sw += w(r) * dv;
        let f = dw(r);
        for a in 0..D {
            sg[a] += x[a] * f * dv;
            sabs += (x[a] * f).abs() * dv;
            for b in 0..D {
                sm[a][b] += x[a] * x[b] * f * dv;
            }
        }
    }
    (sw, sg, sm, sabs)
}

fn check_lattice<const D: usize>() {
    for h in [0.1, 1.0] {
        for (name, w, dw, _) in kernels_for(h, D) {
            let (sw, sg, sm, sabs) = lattice_sums::<D>(&w, &dw, h);
            // A lattice of 40 points per h converges fast for these C² kernels (the lattice sum
            // of a compactly supported C² function errs by O((Δx/h)^4) ≈ 4e-7 or less); 1e-5
            // leaves margin but is still far below any normalisation or coefficient error.
            assert!((sw - 1.0).abs() < 1e-5, "{name} {D}-D: lattice Σ W ΔV = {sw}");
            for a in 0..D {
                // ∫∇W = 0: relative to ∫|∂_a W|, the scale of the individual contributions.
                assert!(sg[a].abs() < 1e-6 * sabs, "{name} {D}-D: lattice Σ ∂_{a} W ΔV = {} (scale {sabs})", sg[a]);
                for b in 0..D {
                    let expect = if a == b { -1.0 } else { 0.0 };
                    assert!((sm[a][b] - expect).abs() < 1e-5, "{name} {D}-D: Σ x_{a} ∂_{b} W ΔV = {}", sm[a][b]);
                }
            }
        }
    }
}

#[test]
fn lattice_moments_2d() {
    check_lattice::<2>();
}

#[test]
fn lattice_moments_3d() {
    check_lattice::<3>();
}

#[test]
fn gradient_matches_central_differences() {
    for dim in [2, 3] {
        for h in HS {
            for (name, w, dw, support) in kernels_for(h, dim) {
                // Scale of the derivative, for an absolute floor where dW/dr → 0 (r → 0, r → 2h).
                let dmax = (0..=2000)
                    .map(|k| (k as f64 / 1000.0 * h) * dw(k as f64 / 1000.0 * h))
                    .map(f64::abs)
                    .fold(0.0, f64::max);
                let mut tested = 0;
                for k in 1..2000 {
                    // 1999 radii in (0, 2h), including q = 1 where the cubic spline switches piece.
                    let r = support * k as f64 / 2000.0;
                    // δ = 1e-5 h: truncation error δ² W''' / 6 ≈ 1e-11 relative, round-off
                    // ε W / δ ≈ 1e-11 relative; both far below 1e-6.
                    let d = 1e-5 * h;
                    let fd = (w(r + d) - w(r - d)) / (2.0 * d);
                    let an = r * dw(r);
                    let err = (fd - an).abs();
                    // Relative 1e-6 of the value, with a floor of 1e-8 of the largest slope near
                    // the ends where the slope itself vanishes (there the error is round-off).
                    assert!(
                        err <= 1e-6 * an.abs() + 1e-8 * dmax,
                        "{name} {dim}-D h={h} r/h={}: FD {fd} vs analytic {an}",
                        r / h
                    );
                    tested += 1;
                }
                assert_eq!(tested, 1999);
            }
        }
    }
}

#[test]
fn gradient_factor_finite_at_origin_and_continuous() {
    for dim in [2, 3] {
        for h in HS {
            for (name, _, dw, _) in kernels_for(h, dim) {
                let d0 = dw(0.0);
                assert!(d0.is_finite() && d0 < 0.0, "{name}: (1/r) dW/dr at 0 = {d0}");
                // (1/r) dW/dr is continuous at 0: the value at r = 1e-9 h agrees to 1e-8.
                let d1 = dw(1e-9 * h);
                assert!((d1 - d0).abs() <= 1e-8 * d0.abs(), "{name}: {d0} vs {d1}");
            }
        }
    }
}

#[test]
fn compact_support_positive_and_monotone() {
    for dim in [2, 3] {
        for h in HS {
            for (name, w, dw, support) in kernels_for(h, dim) {
                assert!((support - 2.0 * h).abs() <= 1e-15 * h, "{name}: support {support} != 2h");
                assert_eq!(w(2.0 * h), 0.0, "{name}: W(2h) must be exactly 0");
                assert_eq!(dw(2.0 * h), 0.0, "{name}: dW/dr at 2h must be exactly 0");
                for r in [2.0 * h * (1.0 + 1e-12), 2.5 * h, 10.0 * h, 1e300] {
                    assert_eq!(w(r), 0.0, "{name}: W({r}) beyond the support");
                    assert_eq!(dw(r), 0.0, "{name}: dW/dr({r}) beyond the support");
                }
                // Just inside the support W is positive but tiny: continuity at 2h.
                let inside = w(2.0 * h * (1.0 - 1e-6));
                assert!(inside > 0.0 && inside < 1e-12 * w(0.0), "{name}: W just inside 2h = {inside}");
                let mut prev = f64::INFINITY;
                for k in 0..=4000 {
                    let r = support * k as f64 / 4000.0;
                    let v = w(r);
                    assert!(v >= 0.0, "{name}: W({r}) = {v} < 0");
                    assert!(v <= prev, "{name}: W not monotone at r/h = {}", r / h);
                    assert!(dw(r) <= 0.0, "{name}: dW/dr > 0 at r/h = {}", r / h);
                    prev = v;
                }
                // Continuity at q = 1 (the cubic spline's branch point): both sides agree.
                let (a, b) = (w(h * (1.0 - 1e-12)), w(h * (1.0 + 1e-12)));
                assert!((a - b).abs() <= 1e-10 * a, "{name}: W jumps at q = 1: {a} vs {b}");
                let (a, b) = (dw(h * (1.0 - 1e-12)), dw(h * (1.0 + 1e-12)));
                assert!((a - b).abs() <= 1e-10 * a.abs(), "{name}: dW/dr jumps at q = 1: {a} vs {b}");
            }
        }
    }
}

#[test]
fn peak_values_match_the_documented_normalisation() {
    // physics.md §3: cubic σ2 = 10/(7πh²), σ3 = 1/(πh³), f(0) = 1; Wendland σ2 = 7/(4πh²),
    // σ3 = 21/(16πh³), f(0) = 1. Exact to rounding.
    let h = 0.37;
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-14 * b.abs();
    assert!(close(CubicSpline::new(h, 2).w(0.0), 10.0 / (7.0 * PI * h * h)));
    assert!(close(CubicSpline::new(h, 3).w(0.0), 1.0 / (PI * h * h * h)));
    assert!(close(WendlandC2::new(h, 2).w(0.0), 7.0 / (4.0 * PI * h * h)));
    assert!(close(WendlandC2::new(h, 3).w(0.0), 21.0 / (16.0 * PI * h * h * h)));
    // Cubic at q = 1: f = 0.25.
    assert!(close(CubicSpline::new(h, 2).w(h), 0.25 * 10.0 / (7.0 * PI * h * h)));
}

#[test]
fn kernel_kind_dispatch_matches_the_types() {
    for dim in [2, 3] {
        for k in 0..50 {
            let h = 0.01;
            let r = 2.0 * h * k as f64 / 49.0;
            assert_eq!(KernelKind::Cubic.w(r, h, dim), CubicSpline::new(h, dim).w(r));
            assert_eq!(KernelKind::Wendland2.w(r, h, dim), WendlandC2::new(h, dim).w(r));
        }
    }
    assert_eq!(KernelKind::Cubic.name(), CubicSpline::NAME);
    assert_eq!(KernelKind::Wendland2.name(), WendlandC2::NAME);
}

/// The fused value-and-gradient call the pair pass uses is the two separate calls, bit for bit,
/// on both sides of each branch point (q = 1, q = 2) and at the origin.
#[test]
fn fused_value_and_gradient_equal_the_separate_calls() {
    fn check<K: Kernel>(k: K, h: f64) {
        let mut rs: Vec<f64> = (0..=2600).map(|i| i as f64 * 1e-3 * h).collect();
        for q in [1.0f64, 2.0] {
            let r = q * h;
            rs.extend([r, f64::from_bits(r.to_bits() - 1), f64::from_bits(r.to_bits() + 1)]);
        }
        for r in rs {
            let (w, fw) = k.w_and_dw_over_r(r);
            assert_eq!(w.to_bits(), k.w(r).to_bits(), "{} w at r = {r:e}", K::NAME);
            assert_eq!(fw.to_bits(), k.dw_over_r(r).to_bits(), "{} dw_over_r at r = {r:e}", K::NAME);
        }
    }
    for dim in [2, 3] {
        check(CubicSpline::new(0.013, dim), 0.013);
        check(WendlandC2::new(0.013, dim), 0.013);
    }
    check(CubicSpline::new(0.7, 1), 0.7);
}
