//! Tait equation of state, P = P0 [(ρ/ρ0)^γ − 1], with the reference pressure rule
//! P0 = K ρ0 v_ref² / γ (physics.md §2; K = 10 in the seed paper, 100 in Monaghan's rule).

/// Tait EOS with resolved constants (serialized: `rho0`, `gamma`, `p0`, `c0`).
#[derive(Clone, Copy, Debug, serde::Serialize)]
pub struct Tait {
    pub rho0: f64,
    pub gamma: f64,
    pub p0: f64,
    /// Reference sound speed, c0 = sqrt(γ P0 / ρ0).
    pub c0: f64,
    #[serde(skip)]
    inv_rho0: f64,
    /// γ == 7 exactly: use integer powers (the common case, and faster than powf).
    #[serde(skip)]
    gamma7: bool,
}

impl Tait {
    /// From a reference sound speed c0: P0 = ρ0 c0² / γ.
    pub fn from_c0(rho0: f64, gamma: f64, c0: f64) -> Self {
        let p0 = rho0 * c0 * c0 / gamma;
        Self { rho0, gamma, p0, c0, inv_rho0: 1.0 / rho0, gamma7: gamma == 7.0 }
    }
    /// From the paper's rule P0 = K ρ0 v_ref² / γ, i.e. c0 = sqrt(K) v_ref.
    pub fn from_factor(rho0: f64, gamma: f64, k: f64, v_ref: f64) -> Self {
        Self::from_c0(rho0, gamma, k.sqrt() * v_ref)
    }
    #[inline(always)]
    fn ratio_pow(&self, r: f64) -> f64 {
        if self.gamma7 {
            let r2 = r * r;
            r2 * r2 * r2 * r
        } else {
            r.powf(self.gamma)
        }
    }
    /// Pressure from density.
    #[inline(always)]
    pub fn pressure(&self, rho: f64) -> f64 {
        self.p0 * (self.ratio_pow(rho * self.inv_rho0) - 1.0)
    }
    /// Density from pressure (inverse EOS); pressures at or below −P0 map to a tiny positive density.
    #[inline]
    pub fn density(&self, p: f64) -> f64 {
        let base = (1.0 + p / self.p0).max(1e-12);
        self.rho0 * base.powf(1.0 / self.gamma)
    }
    /// Sound speed c = c0 (ρ/ρ0)^((γ−1)/2).
    #[inline]
    pub fn sound_speed(&self, rho: f64) -> f64 {
        self.c0 * (rho * self.inv_rho0).powf(0.5 * (self.gamma - 1.0))
    }
    /// Exact Tait hydrostatic pressure at depth `depth` below a free surface (dp/dz = ρ(p) g).
    pub fn hydrostatic_pressure(&self, g: f64, depth: f64) -> f64 {
        let e = (self.gamma - 1.0) / self.gamma;
        self.p0 * ((1.0 + e * self.rho0 * g * depth / self.p0).powf(1.0 / e) - 1.0)
    }
}
