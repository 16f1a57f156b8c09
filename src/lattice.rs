//! The elastic response of the particle lattice itself under a uniform pressure.
//!
//! With a uniform pressure P the momentum equation's pressure term is
//! a_i = −(2P/ρ²) Σ_j m_j ∇_i W_ij, which is zero on a perfect lattice and pushes particles down
//! the gradient of their kernel sum when it is deformed. Linearised about a square (cubic)
//! lattice of spacing Δx, a transverse displacement wave of wavevector k ∥ k̂ and polarisation
//! p̂ ⊥ k̂ is restored with ω² = g (P/ρ) k², g = V Σ_j (p̂·H(y_j)·p̂)(k̂·y_j)², H the Hessian of W and
//! y_j the lattice offsets (long waves). In the continuum the sum is ∫ ∂_p∂_p W (k̂·y)² dV = 0 for
//! p̂ ⊥ k̂ (two integrations by parts): a liquid has no shear modulus. On the lattice it is not
//! zero, so a liquid at rest under a pressure P has a shear modulus G = g P. It does not fall with
//! resolution: a drop of radius R under its Laplace pressure 2σ/R stores an elastic restoring force
//! of order G R² against the capillary σ R, the same at every R/Δx (docs/model.md).
//!
//! Two moduli of the cubic lattice are independent: `c44` (k̂ along an axis, p̂ along another) and
//! `c_prime`, (c11 − c12)/2 (k̂ along a face diagonal, p̂ the other diagonal), the one a drop's
//! mode-2 stretch along an axis meets. Both are given in units of P.

use crate::kernel::{CubicSpline, Kernel, KernelKind, WendlandC2};

/// The lattice's two shear moduli under a uniform pressure, each over P.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShearModuli {
    /// Shear along a lattice axis (k̂ = x, p̂ = y), over P.
    pub c44: f64,
    /// (c11 − c12)/2: shear along a face diagonal (k̂ = (x + y)/√2, p̂ = (x − y)/√2), over P.
    pub c_prime: f64,
}

/// g = V Σ_j (p̂·H(y_j)·p̂)(k̂·y_j)² over the square (cubic) lattice of spacing `dx` in `dim`
/// dimensions, for unit vectors `k_hat` and `p_hat` (their first `dim` components).
/// p̂·H·p̂ is the derivative of p̂·∇W along p̂, taken by a central difference of the kernel
/// gradient (step 1e-5 h; the kernels are C², so it is exact to about 1e-9).
pub fn shear_stiffness<K: Kernel>(kernel: K, dx: f64, dim: usize, k_hat: [f64; 3], p_hat: [f64; 3]) -> f64 {
    let reach = (kernel.support() / dx).ceil() as i64;
    let vol = dx.powi(dim as i32);
    let eps = 1e-5 * kernel.support();
    let grad_along = |y: [f64; 3]| {
        // p̂·∇W(y) = (p̂·y) (1/r) dW/dr.
        let r = (y[0] * y[0] + y[1] * y[1] + y[2] * y[2]).sqrt();
        (p_hat[0] * y[0] + p_hat[1] * y[1] + p_hat[2] * y[2]) * kernel.dw_over_r(r)
    };
    let lateral = if dim == 3 { reach } else { 0 };
    let mut g = 0.0;
    for a in -reach..=reach {
        for b in -reach..=reach {
            for c in -lateral..=lateral {
                if a == 0 && b == 0 && c == 0 {
                    continue;
                }
                let y = [a as f64 * dx, b as f64 * dx, c as f64 * dx];
                let shifted = |s: f64| [y[0] + s * p_hat[0], y[1] + s * p_hat[1], y[2] + s * p_hat[2]];
                let hpp = (grad_along(shifted(eps)) - grad_along(shifted(-eps))) / (2.0 * eps);
                let ky = k_hat[0] * y[0] + k_hat[1] * y[1] + k_hat[2] * y[2];
                g += vol * hpp * ky * ky;
            }
        }
    }
    g
}

/// Both shear moduli of the lattice under pressure, over P, for `kernel` on the square (cubic)
/// lattice of spacing `dx` in `dim` dimensions.
pub fn shear_moduli<K: Kernel>(kernel: K, dx: f64, dim: usize) -> ShearModuli {
    let d = std::f64::consts::FRAC_1_SQRT_2;
    ShearModuli {
        c44: shear_stiffness(kernel, dx, dim, [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]),
        c_prime: shear_stiffness(kernel, dx, dim, [d, d, 0.0], [d, -d, 0.0]),
    }
}

/// [`shear_moduli`] for a scene's kernel kind at `h_over_dx` (Δx = 1).
pub fn shear_moduli_of(kind: KernelKind, h_over_dx: f64, dim: usize) -> ShearModuli {
    match kind {
        KernelKind::Cubic => shear_moduli(CubicSpline::new(h_over_dx, dim), 1.0, dim),
        KernelKind::Wendland2 => shear_moduli(WendlandC2::new(h_over_dx, dim), 1.0, dim),
    }
}
