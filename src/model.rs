//! The resolved model: which terms a scene enabled and their constants, in SI units.
//! Built once from a [`Scene`]; the step reads its physics from this (the guards and the
//! domain it reads from the scene).

use crate::eos::Tait;
use crate::kernel::{CubicSpline, Kernel, KernelKind, WendlandC2};
use crate::scene::{PowerLawMode, Rheology, Scene, Slip};
use crate::surface_tension::{flat_surface_delta, SurfaceTension};
use serde::{Serialize, Serializer};

/// How η is obtained for each particle (serialized as `"inviscid"`, `{"constant": η}` or
/// `{"power_law": {"k", "n", "min", "max"}}`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Viscosity {
    /// No viscous term.
    Inviscid,
    /// Constant η (Newtonian, or the power-law's constant limiting viscosity).
    Constant(f64),
    /// η = k γ̇^(n−1) clamped to [min, max], from an SPH velocity gradient every step.
    PowerLaw { k: f64, n: f64, min: f64, max: f64 },
}

#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ArtificialViscosity {
    pub alpha: f64,
    pub beta: f64,
}

#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ArtificialStress {
    pub lambda1: f64,
    pub lambda2: f64,
    pub exponent: f64,
    /// 1 / W(Δx): the seed paper's Δp is the initial spacing.
    #[serde(skip)]
    pub inv_w_dx: f64,
}

/// Largest D Δt/h² of the shifting 'diffusion' at the acoustic time step.
pub const MAX_SHIFT_DIFFUSION_NUMBER: f64 = 0.1;

/// Particle shifting, resolved: u_s = −scale Σ_j [1 + R (W_ij/W(Δx))⁴] ∇_i W_ij m_j/ρ_j.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Shifting {
    /// A h U (m²/s).
    pub scale: f64,
    #[serde(skip)]
    pub inv_w_dx: f64,
    /// Free-surface particles shifted in their tangent plane (else not shifted).
    pub tangential_at_surface: bool,
}

/// Serialized (`Simulation.parameters`) with the equation of state's constants at the top
/// level (`rho0`, `gamma`, `p0`, `c0`), `viscosity` as `rheology`, `xsph` as `xsph_epsilon`,
/// `density_diffusion` as `density_diffusion_delta` and `surface_tension` as σ; a term that is
/// off is null. Derived constants (1/W(Δx), 1/S) are left out.
#[derive(Clone, Debug, Serialize)]
pub struct Model {
    pub dim: usize,
    pub kernel: KernelKind,
    pub dx: f64,
    pub h: f64,
    #[serde(flatten)]
    pub eos: Tait,
    pub gravity: Vec<f64>,
    #[serde(rename = "rheology")]
    pub viscosity: Viscosity,
    pub viscous_form: crate::scene::ViscousForm,
    pub artificial_viscosity: Option<ArtificialViscosity>,
    pub artificial_stress: Option<ArtificialStress>,
    #[serde(rename = "xsph_epsilon")]
    pub xsph: Option<f64>,
    /// δ of the density-diffusion term, when enabled.
    #[serde(rename = "density_diffusion_delta")]
    pub density_diffusion: Option<f64>,
    pub shifting: Option<Shifting>,
    /// Free-surface tension, when fluid.surface_tension > 0.
    #[serde(serialize_with = "sigma_of")]
    pub surface_tension: Option<SurfaceTension>,
    pub slip: Slip,
    pub clamp_wall_pressure: bool,
    pub cfl: f64,
    pub force_factor: f64,
    pub viscous_factor: f64,
}

/// Surface tension serialized as its σ (N/m), null when off.
fn sigma_of<S: Serializer>(st: &Option<SurfaceTension>, s: S) -> Result<S::Ok, S::Error> {
    st.map(|t| t.sigma).serialize(s)
}

impl Model {
    pub fn from_scene(s: &Scene) -> Model {
        let h = s.h();
        let eos = match (s.v_ref(), s.eos.c0) {
            (_, Some(c0)) => Tait::from_c0(s.fluid.rho0, s.eos.gamma, c0),
            (Some(v), None) => Tait::from_factor(s.fluid.rho0, s.eos.gamma, s.eos.p0_factor, v),
            (None, None) => unreachable!("validated: v_ref or c0"),
        };
        let viscosity = if !s.terms.laminar_viscosity {
            Viscosity::Inviscid
        } else {
            match (s.fluid.rheology, &s.fluid.power_law) {
                (Rheology::PowerLaw, Some(pl)) => match pl.mode {
                    PowerLawMode::Limiting => Viscosity::Constant(pl.limiting_viscosity.unwrap_or(pl.viscosity_min)),
                    PowerLawMode::ShearDependent => Viscosity::PowerLaw {
                        k: pl.consistency,
                        n: pl.flow_index,
                        min: pl.viscosity_min,
                        max: pl.viscosity_max,
                    },
                },
                _ if s.fluid.viscosity > 0.0 => Viscosity::Constant(s.fluid.viscosity),
                _ => Viscosity::Inviscid,
            }
        };
        let av = &s.terms.artificial_viscosity;
        let mut gravity = s.gravity.clone();
        gravity.resize(s.dim, 0.0);
        Model {
            dim: s.dim,
            kernel: s.kernel,
            dx: s.dx,
            h,
            eos,
            gravity,
            viscosity,
            viscous_form: s.terms.viscous_form,
            artificial_viscosity: av.enabled.then_some(ArtificialViscosity { alpha: av.alpha, beta: av.beta }),
            artificial_stress: s.terms.artificial_stress.resolved().map(|(l1, l2, n)| ArtificialStress {
                lambda1: l1,
                lambda2: l2,
                exponent: n,
                inv_w_dx: 1.0 / s.kernel.w(s.dx, h, s.dim),
            }),
            xsph: s.terms.xsph.enabled.then_some(s.terms.xsph.epsilon),
            density_diffusion: s.terms.density_diffusion.enabled.then_some(s.terms.density_diffusion.delta),
            shifting: s.terms.shifting.enabled.then(|| Shifting {
                // u_s = −D ∇C moves particles like a diffusion of coefficient D, integrated
                // explicitly: D Δt/h² = A·CFL·Ma at the acoustic Δt. It is held at ≤ 0.1, Sun et
                // al.'s value (A = 4, CFL 0.25, Ma 0.1); at Ma 0.3 (K = 10) and h = Δx the
                // uncapped shift blew up 4 Taylor-Green stability runs, three within 0.06 s.
                scale: (s.terms.shifting.coefficient * h * s.shifting_speed().unwrap_or(0.0))
                    .min(MAX_SHIFT_DIFFUSION_NUMBER * h * eos.c0 / s.time.cfl),
                inv_w_dx: 1.0 / s.kernel.w(s.dx, h, s.dim),
                tangential_at_surface: s.terms.shifting.free_surface == crate::scene::ShiftFreeSurface::Tangential,
            }),
            surface_tension: (s.fluid.surface_tension > 0.0).then(|| {
                let delta = match s.kernel {
                    KernelKind::Cubic => flat_surface_delta(CubicSpline::new(h, s.dim), h, s.dx, s.dim),
                    KernelKind::Wendland2 => flat_surface_delta(WendlandC2::new(h, s.dim), h, s.dx, s.dim),
                };
                SurfaceTension { sigma: s.fluid.surface_tension, inv_delta: 1.0 / delta }
            }),
            slip: s.walls.slip,
            clamp_wall_pressure: s.walls.clamp_negative_pressure,
            cfl: s.time.cfl,
            force_factor: s.time.force_factor,
            viscous_factor: s.time.viscous_factor,
        }
    }

    /// The largest dynamic viscosity any particle can have (for the viscous time-step limit).
    pub fn eta_max(&self) -> f64 {
        match self.viscosity {
            Viscosity::Inviscid => 0.0,
            Viscosity::Constant(e) => e,
            Viscosity::PowerLaw { max, .. } => max,
        }
    }

    /// Names of the active terms, for summaries and reports.
    pub fn active_terms(&self) -> Vec<&'static str> {
        let mut t = vec!["pressure", "continuity"];
        match self.viscosity {
            Viscosity::Inviscid => {}
            Viscosity::Constant(_) => t.push("laminar_viscosity"),
            Viscosity::PowerLaw { .. } => t.extend(["laminar_viscosity", "power_law"]),
        }
        if self.viscosity != Viscosity::Inviscid && self.viscous_form == crate::scene::ViscousForm::MonaghanCleary {
            t.push("monaghan_cleary_form");
        }
        if self.artificial_viscosity.is_some() {
            t.push("artificial_viscosity");
        }
        if self.artificial_stress.is_some() {
            t.push("artificial_stress");
        }
        if self.xsph.is_some() {
            t.push("xsph");
        }
        if self.density_diffusion.is_some() {
            t.push("density_diffusion");
        }
        if self.shifting.is_some() {
            t.push("shifting");
        }
        if self.surface_tension.is_some() {
            t.push("surface_tension");
        }
        if self.gravity.iter().any(|g| *g != 0.0) {
            t.push("gravity");
        }
        t
    }
}
