//! Smoothing kernels. Each kernel is a small `Copy` value holding its normalisation for one
//! (h, dimension); the neighbour loop is generic over [`Kernel`], so nothing is virtual there.

use std::f64::consts::PI;

/// A radial SPH kernel with compact support `2h`.
pub trait Kernel: Copy + Send + Sync + 'static {
    /// Name as written in scene files.
    const NAME: &'static str;
    /// The kernel for smoothing length `h` in `dim` dimensions (2 or 3).
    fn new(h: f64, dim: usize) -> Self;
    /// W(r).
    fn w(&self, r: f64) -> f64;
    /// (1/r) dW/dr, finite at r = 0; the gradient is ∇_i W_ij = x_ij · dw_over_r(r_ij).
    fn dw_over_r(&self, r: f64) -> f64;
    /// `(w(r), dw_over_r(r))`, bit for bit, sharing q and the branch where a kernel can.
    #[inline(always)]
    fn w_and_dw_over_r(&self, r: f64) -> (f64, f64) {
        (self.w(r), self.dw_over_r(r))
    }
    /// Support radius (2h).
    fn support(&self) -> f64;
}

/// Cubic B-spline (M4) of Monaghan & Lattanzio (1985), support 2h.
#[derive(Clone, Copy, Debug)]
pub struct CubicSpline {
    inv_h: f64,
    sigma: f64,
    sigma_grad: f64,
}

impl Kernel for CubicSpline {
    const NAME: &'static str = "cubic";
    fn new(h: f64, dim: usize) -> Self {
        let sigma = match dim {
            1 => 2.0 / (3.0 * h),
            2 => 10.0 / (7.0 * PI * h * h),
            3 => 1.0 / (PI * h * h * h),
            _ => panic!("kernel dimension must be 1, 2 or 3"),
        };
        Self { inv_h: 1.0 / h, sigma, sigma_grad: sigma / (h * h) }
    }
    #[inline(always)]
    fn w(&self, r: f64) -> f64 {
        let q = r * self.inv_h;
        if q <= 1.0 {
            self.sigma * (1.0 - 1.5 * q * q + 0.75 * q * q * q)
        } else if q < 2.0 {
            let t = 2.0 - q;
            self.sigma * 0.25 * t * t * t
        } else {
            0.0
        }
    }
    #[inline(always)]
    fn dw_over_r(&self, r: f64) -> f64 {
        let q = r * self.inv_h;
        if q <= 1.0 {
            self.sigma_grad * (-3.0 + 2.25 * q)
        } else if q < 2.0 {
            let t = 2.0 - q;
            -self.sigma_grad * 0.75 * t * t / q
        } else {
            0.0
        }
    }
    #[inline(always)]
    fn w_and_dw_over_r(&self, r: f64) -> (f64, f64) {
        let q = r * self.inv_h;
        if q <= 1.0 {
            (self.sigma * (1.0 - 1.5 * q * q + 0.75 * q * q * q), self.sigma_grad * (-3.0 + 2.25 * q))
        } else if q < 2.0 {
            let t = 2.0 - q;
            (self.sigma * 0.25 * t * t * t, -self.sigma_grad * 0.75 * t * t / q)
        } else {
            (0.0, 0.0)
        }
    }
    fn support(&self) -> f64 {
        2.0 / self.inv_h
    }
}

/// Wendland C2 kernel (Wendland 1995), support 2h: f = (1 − q/2)⁴ (2q + 1).
#[derive(Clone, Copy, Debug)]
pub struct WendlandC2 {
    inv_h: f64,
    sigma: f64,
    sigma_grad: f64,
}

impl Kernel for WendlandC2 {
    const NAME: &'static str = "wendland2";
    fn new(h: f64, dim: usize) -> Self {
        let sigma = match dim {
            2 => 7.0 / (4.0 * PI * h * h),
            3 => 21.0 / (16.0 * PI * h * h * h),
            _ => panic!("Wendland C2 is defined here for 2 or 3 dimensions"),
        };
        Self { inv_h: 1.0 / h, sigma, sigma_grad: sigma / (h * h) }
    }
    #[inline(always)]
    fn w(&self, r: f64) -> f64 {
        let q = r * self.inv_h;
        if q < 2.0 {
            let t = 1.0 - 0.5 * q;
            let t2 = t * t;
            self.sigma * t2 * t2 * (2.0 * q + 1.0)
        } else {
            0.0
        }
    }
    #[inline(always)]
    fn dw_over_r(&self, r: f64) -> f64 {
        let q = r * self.inv_h;
        if q < 2.0 {
            let t = 1.0 - 0.5 * q;
            -5.0 * self.sigma_grad * t * t * t
        } else {
            0.0
        }
    }
    fn support(&self) -> f64 {
        2.0 / self.inv_h
    }
}

/// The kernels a scene can name.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum KernelKind {
    #[serde(rename = "cubic")]
    Cubic,
    #[serde(rename = "wendland2")]
    Wendland2,
}

impl KernelKind {
    /// Every kind, in the order error messages list them.
    pub const ALL: [KernelKind; 2] = [KernelKind::Cubic, KernelKind::Wendland2];

    /// The kind a scene file names `name`, if any.
    pub fn from_name(name: &str) -> Option<KernelKind> {
        Self::ALL.into_iter().find(|k| k.name() == name)
    }

    pub fn name(self) -> &'static str {
        match self {
            KernelKind::Cubic => CubicSpline::NAME,
            KernelKind::Wendland2 => WendlandC2::NAME,
        }
    }
    /// W(r) for this kind, for set-up code outside the hot loop.
    pub fn w(self, r: f64, h: f64, dim: usize) -> f64 {
        match self {
            KernelKind::Cubic => CubicSpline::new(h, dim).w(r),
            KernelKind::Wendland2 => WendlandC2::new(h, dim).w(r),
        }
    }
}
