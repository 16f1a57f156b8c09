//! The scene's tables and keys, with their defaults (`#[serde(default)]`), and what is derived
//! from them. The `///` comments on the fields are the meanings docs/scene-file.md lists
//! ([`super::reference`]).

use crate::kernel::KernelKind;
use serde::{Deserialize, Serialize};

fn d_h_over_dx() -> f64 {
    1.3
}
fn d_kernel() -> KernelKind {
    KernelKind::Cubic
}
fn d_true() -> bool {
    true
}
fn d_p0_factor() -> f64 {
    10.0
}
fn d_gamma() -> f64 {
    7.0
}
fn d_cfl() -> f64 {
    0.25
}
fn d_force_factor() -> f64 {
    0.25
}
fn d_viscous_factor() -> f64 {
    0.125
}
fn d_alpha() -> f64 {
    0.05
}
fn d_xsph_eps() -> f64 {
    0.3
}
fn is_false(b: &bool) -> bool {
    !*b
}

/// A complete scene.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// Short name, used for the output folder.
    pub name: String,
    /// One line about the scene (`sphjet scenes` lists it).
    #[serde(default)]
    pub description: String,
    /// The number of space dimensions, 2 or 3.
    pub dim: usize,
    /// Initial particle spacing Δx (m).
    pub dx: f64,
    /// Smoothing length over spacing, h/Δx.
    #[serde(default = "d_h_over_dx")]
    pub h_over_dx: f64,
    /// The smoothing kernel: the cubic spline or the Wendland C2, both with support 2h.
    #[serde(default = "d_kernel")]
    pub kernel: KernelKind,
    /// Body force per unit mass (m/s²), `dim` components; zero when absent.
    #[serde(default)]
    pub gravity: Vec<f64>,
    pub domain: Domain,
    pub fluid: Fluid,
    pub eos: EosSpec,
    #[serde(default)]
    pub terms: Terms,
    pub time: TimeSpec,
    #[serde(default)]
    pub output: OutputSpec,
    #[serde(default)]
    pub walls: WallSettings,
    /// When a run stops as blown up (checked after every step).
    #[serde(default)]
    pub guards: Guards,
    /// Fluid blocks, `[[block]]` in TOML.
    #[serde(default, rename = "block")]
    pub blocks: Vec<FluidBlock>,
    /// Wall boxes, `[[wall]]` in TOML.
    #[serde(default, rename = "wall")]
    pub wall_boxes: Vec<WallBox>,
    /// Speed of every nozzle that states none, and the default eos.v_ref (m/s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub jet_speed: Option<f64>,
    /// The Weber number on the jet radius, We = ρ0 V² R_j / σ: when given, it sets jet_speed to
    /// V = sqrt(We σ / (ρ0 R_j)), R_j half the nozzles' common diameter (`Scene::resolve_weber`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub weber: Option<f64>,
    /// Inflow nozzles, `[[nozzle]]` in TOML.
    #[serde(default, rename = "nozzle", skip_serializing_if = "Vec::is_empty")]
    pub nozzles: Vec<Nozzle>,
    /// Fluid leaving this region is removed (and counted as mass out).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub outflow: Option<Outflow>,
    /// Flux probes: outward crossings of spheres by post-impingement particles.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub probes: Option<Probes>,
    /// Gauges sampled on a fixed clock, `[[gauge]]` in TOML (see `gauges`).
    #[serde(default, rename = "gauge", skip_serializing_if = "Vec::is_empty")]
    pub gauges: Vec<GaugeSpec>,
    /// Mirror planes on faces of the domain, `[[symmetry]]` in TOML (see `symmetry`); the
    /// string form `symmetry = "yz"` is expanded by `overrides::expand_symmetry_shortcut`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub symmetry: Vec<SymmetryPlane>,
}

/// A symmetry plane normal to `axis` ("x", "y" or "z") at `position`, which must be a face of
/// the domain: the domain is the half that is simulated, the other half its mirror image.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SymmetryPlane {
    /// The axis the plane is normal to.
    pub axis: String,
    /// Where the plane cuts that axis (m): a face of the domain.
    pub position: f64,
}

impl SymmetryPlane {
    /// 0, 1, 2 for "x", "y", "z".
    pub fn axis_index(&self) -> Option<usize> {
        match self.axis.as_str() {
            "x" => Some(0),
            "y" => Some(1),
            "z" => Some(2),
            _ => None,
        }
    }
}

/// The most samples the gauges may take (their rows are kept in memory): up to time.t_end on
/// a clock, and in all for `interval = 0` (every step; estimated as t_end / the first Δt when
/// the simulation is built, and a run error when a run reaches it).
pub const MAX_GAUGE_SAMPLES: f64 = 1e6;

/// What a gauge measures.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum GaugeKind {
    /// Pressure, density and velocity at `position`: a Shepard-normalised kernel average of
    /// the fluid particles around it.
    Point,
    /// The free-surface height along the vertical line through `position`.
    Elevation,
    /// The pressure on a wall face at `position`: a Shepard-normalised kernel average of the
    /// pressure the wall particles within 2h carry (Adami's extrapolation from the fluid), each
    /// moved to the point by that extrapolation's body-force term.
    Wall,
}

/// A gauge: `[[gauge]]` with `name`, `kind`, `position`, sampled every `interval` seconds.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct GaugeSpec {
    /// Column prefix in gauges.csv (`NAME.pressure`, `NAME.elevation`).
    pub name: String,
    /// What the gauge measures.
    pub kind: GaugeKind,
    /// The point (kind = "point"), a point of the vertical line (kind = "elevation") or a point
    /// on a wall face (kind = "wall").
    pub position: Vec<f64>,
    /// Seconds between samples, or 0 for every step; every gauge of a scene shares one clock.
    /// Default: the output interval.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub interval: Option<f64>,
    /// kind = "point": the point is dry (its values NaN) when the fluid fills less than this
    /// fraction of its kernel support (Σ V_j W_j); default 0.1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dry_fraction: Option<f64>,
}

#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum Profile {
    /// Uniform speed over the cross-section (the seed paper's choice).
    Plug,
    /// Fully developed laminar profile 2V(1 − (2r/d)²), mean speed V.
    Parabolic,
}

/// A nozzle injecting liquid: particles on a lattice over its cross-section (a disk of
/// `diameter` in 3-D, a slot in 2-D) released every dx/V, behind a buffer of moving particles.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Nozzle {
    /// Centre of the exit plane (m).
    pub centre: Vec<f64>,
    /// Jet direction (normalised here).
    pub direction: Vec<f64>,
    /// Diameter of the exit disk (3-D) or width of the slot (2-D) (m).
    pub diameter: f64,
    /// Mean jet speed (m/s); `jet_speed` when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed: Option<f64>,
    /// The speed profile over the exit cross-section.
    #[serde(default = "d_profile")]
    pub profile: Profile,
    /// Buffer thickness in layers upstream of the exit plane; by default the kernel support + 1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub buffer_layers: Option<usize>,
}
fn d_profile() -> Profile {
    Profile::Plug
}

#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum OutflowShape {
    Sphere,
    Box,
}

/// The region of interest: fluid outside it is removed.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Outflow {
    /// The region's shape.
    pub shape: OutflowShape,
    /// Sphere: centre and radius.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub centre: Vec<f64>,
    /// Sphere: the radius (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius: Option<f64>,
    /// Box: min and max corners.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub min: Vec<f64>,
    /// Box: the max corner (m).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub max: Vec<f64>,
}

/// Sheet flux probes about `centre`: a fluid particle is marked post-impingement once it comes
/// within `impingement_radius` of the centre; its outward crossings of each sphere of radius in
/// `radii` are recorded (time, radius, position, velocity, mass).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Probes {
    /// The point the sheet spreads from, the centre of the probe spheres (m).
    pub centre: Vec<f64>,
    /// A fluid particle that comes this close to the centre is post-impingement (m).
    pub impingement_radius: f64,
    /// Radii of the probe spheres (m).
    pub radii: Vec<f64>,
}

/// The box particles must stay in; periodic axes wrap in it.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Domain {
    /// The domain's min corner (m).
    pub min: Vec<f64>,
    /// The domain's max corner (m).
    pub max: Vec<f64>,
    /// One flag per axis; all false when absent.
    #[serde(default)]
    pub periodic: Vec<bool>,
}

#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum Rheology {
    Newtonian,
    PowerLaw,
}

#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum PowerLawMode {
    /// η = k γ̇^(n−1), clamped to [viscosity_min, viscosity_max].
    ShearDependent,
    /// The seed paper's simplification: a constant limiting viscosity.
    Limiting,
}

/// The liquid's properties.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Fluid {
    /// Reference density ρ0 (kg/m³).
    pub rho0: f64,
    /// Newtonian dynamic viscosity η (Pa·s); 0 for an inviscid fluid.
    #[serde(default)]
    pub viscosity: f64,
    /// Constant viscosity (`viscosity`) or a power law (`[fluid.power_law]`).
    #[serde(default = "d_rheology")]
    pub rheology: Rheology,
    /// Power-law parameters; required when rheology = "power-law".
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub power_law: Option<PowerLaw>,
    /// Surface tension σ (N/m) of the liquid's free surface; 0 (the default) leaves the term out.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub surface_tension: f64,
}
fn is_zero(v: &f64) -> bool {
    *v == 0.0
}
fn d_rheology() -> Rheology {
    Rheology::Newtonian
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PowerLaw {
    /// Consistency k (Pa·sⁿ), with the shear rate γ̇ = sqrt(½ γ̇:γ̇) (|du/dy| in simple shear).
    pub consistency: f64,
    /// Flow index n (< 1 shear-thinning, > 1 shear-thickening).
    pub flow_index: f64,
    /// Lower clamp of the power-law viscosity η (Pa·s).
    pub viscosity_min: f64,
    /// Upper clamp of the power-law viscosity η (Pa·s).
    pub viscosity_max: f64,
    /// How the viscosity follows the shear rate.
    #[serde(default = "d_pl_mode")]
    pub mode: PowerLawMode,
    /// The constant viscosity used when mode = "limiting" (Pa·s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub limiting_viscosity: Option<f64>,
}
fn d_pl_mode() -> PowerLawMode {
    PowerLawMode::ShearDependent
}

/// Tait EOS: P0 = p0_factor ρ0 v_ref² / γ, or P0 = ρ0 c0² / γ when c0 is given.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct EosSpec {
    /// K in P0 = K ρ0 v_ref²/γ (10 in the seed paper, 100 in Monaghan's rule).
    #[serde(default = "d_p0_factor")]
    pub p0_factor: f64,
    /// The scene's reference speed (m/s). Exactly one of v_ref and c0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub v_ref: Option<f64>,
    /// Reference sound speed (m/s), instead of v_ref and p0_factor.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub c0: Option<f64>,
    /// Exponent γ of the Tait equation p = P0 ((ρ/ρ0)^γ − 1).
    #[serde(default = "d_gamma")]
    pub gamma: f64,
}

/// The terms the equations carry beside pressure and gravity, and their coefficients.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Terms {
    /// Laminar viscosity, active when the fluid has a viscosity (its operator: `viscous_form`).
    #[serde(default = "d_true")]
    pub laminar_viscosity: bool,
    /// Which discrete operator the laminar viscosity is.
    #[serde(default)]
    pub viscous_form: ViscousForm,
    #[serde(default)]
    pub artificial_viscosity: ArtificialViscosity,
    #[serde(default)]
    pub artificial_stress: ArtificialStress,
    #[serde(default)]
    pub xsph: Xsph,
    /// δ-SPH density diffusion in the continuity equation.
    #[serde(default)]
    pub density_diffusion: DensityDiffusion,
    /// Particle shifting in the drift (confined flows).
    #[serde(default)]
    pub shifting: Shifting,
}
impl Default for Terms {
    fn default() -> Self {
        Self {
            laminar_viscosity: true,
            viscous_form: ViscousForm::default(),
            artificial_viscosity: Default::default(),
            artificial_stress: Default::default(),
            xsph: Default::default(),
            density_diffusion: Default::default(),
            shifting: Default::default(),
        }
    }
}

/// The laminar viscosity's pair operator. Both approximate η∇²v in the bulk of an
/// incompressible flow; they differ in the dissipation a pure strain carries and at a free
/// surface (docs/model.md).
/// - `morris` (the default, the seed paper's; Morris, Fox & Zhu 1997): m_j (η_i + η_j)/(ρ_i ρ_j)
///   v_ij r² F/(r² + 0.01h²), along v_ij. It dissipates η|∇v|², half of a pure strain's 2η e:e.
/// - `monaghan-cleary` (Monaghan 1997; Cleary 1998): (D + 2) m_j (η_i + η_j)/(ρ_i ρ_j)
///   (v_ij·x_ij) F x_ij/(r² + 0.01h²), along x_ij (central, so it conserves angular momentum).
///   In the bulk η(∇²v + 2∇(∇·v)); it dissipates a pure strain's 2η e:e.
#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum ViscousForm {
    #[default]
    Morris,
    MonaghanCleary,
}

impl ViscousForm {
    /// The operator's fastest viscous rate over Morris's, for the viscous Δt limit: on a
    /// compressional wave η(∇²v + 2∇(∇·v)) relaxes at 3ηk² where η∇²v does at ηk².
    pub fn stiffness(self) -> f64 {
        match self {
            ViscousForm::Morris => 1.0,
            ViscousForm::MonaghanCleary => 3.0,
        }
    }
}

/// Particle shifting (Sun et al. 2017, the δ+-SPH form of Lind et al. 2012): fluid particles
/// drift with an extra velocity −A h U Σ_j [1 + 0.2 (W_ij/W(Δx))⁴] ∇_i W_ij m_j/ρ_j that moves
/// them from crowded to sparse regions, which keeps the particle distribution regular where
/// the pressure is negative. Particles with a truncated kernel (a free surface) are not
/// shifted, or only along the surface (`free_surface = "tangential"`). The shift is capped so that D Δt/h² ≤ 0.1 at the acoustic
/// Δt (`model::MAX_SHIFT_DIFFUSION_NUMBER`).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Shifting {
    /// Whether the fluid particles are shifted.
    #[serde(default)]
    pub enabled: bool,
    /// A; Sun et al. (2017) use CFL·Ma·(2h)² per step, which is A = 4 at the acoustic Δt.
    #[serde(default = "d_shift_coefficient")]
    pub coefficient: f64,
    /// U (m/s), the flow's largest speed; defaults to eos.v_ref (or the jet speed).
    #[serde(default)]
    pub reference_speed: Option<f64>,
    /// What particles with a truncated kernel (a free surface) do.
    #[serde(default)]
    pub free_surface: ShiftFreeSurface,
}
fn d_shift_coefficient() -> f64 {
    4.0
}
impl Default for Shifting {
    fn default() -> Self {
        Self {
            enabled: false,
            coefficient: d_shift_coefficient(),
            reference_speed: None,
            free_surface: ShiftFreeSurface::default(),
        }
    }
}

/// Shifting at a free surface: `skip` (not shifted, the default) or `tangential` (Lind et al.
/// 2012: the shift projected onto the plane normal to the colour gradient Σ_j V_j ∇_i W_ij, so
/// that the particles are evened out along the surface without being moved across it).
#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum ShiftFreeSurface {
    #[default]
    Skip,
    Tangential,
}

/// Density diffusion (Molteni & Colagrossi 2009) with the hydrostatic part of the density
/// difference taken out (Fourtakas et al. 2019): δ h c0 Σ_j ψ_ij·∇W_ij m_j/ρ_j between fluid
/// particles. Damps the high-frequency pressure noise of weakly compressible SPH.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct DensityDiffusion {
    /// Whether the continuity equation carries the diffusion term.
    #[serde(default)]
    pub enabled: bool,
    /// δ; 0.1 is the customary value.
    #[serde(default = "d_delta")]
    pub delta: f64,
}
fn d_delta() -> f64 {
    0.1
}
impl Default for DensityDiffusion {
    fn default() -> Self {
        Self { enabled: false, delta: d_delta() }
    }
}

/// Monaghan artificial viscosity Π_ij (inside the pressure bracket).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ArtificialViscosity {
    /// Whether the pressure bracket carries Π_ij.
    #[serde(default)]
    pub enabled: bool,
    /// α: Π_ij = (−α c̄ μ + β μ²)/ρ̄ with μ = h v_ij·x_ij/(r² + 0.01h²), for approaching pairs.
    #[serde(default = "d_alpha")]
    pub alpha: f64,
    /// β, the coefficient of Π_ij's quadratic term (see alpha).
    #[serde(default)]
    pub beta: f64,
}
impl Default for ArtificialViscosity {
    fn default() -> Self {
        Self { enabled: false, alpha: d_alpha(), beta: 0.0 }
    }
}

#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum StressPreset {
    Off,
    /// Han, Qiang & Liu (2013): λ1 = 0.01, λ2 = 0.001, n_s = 4.
    Paper,
    /// Monaghan (2000): λ1 = 0.2, λ2 = 0.01, n_s = 4.
    Monaghan,
}

/// Monaghan (2000) artificial stress. Explicit lambda1/lambda2/exponent override the preset.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ArtificialStress {
    /// The coefficients λ1, λ2, n_s; `"off"` leaves the term out.
    #[serde(default = "d_preset")]
    pub preset: StressPreset,
    /// Factor for negative pressure (tension).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lambda1: Option<f64>,
    /// Factor for positive pressure.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lambda2: Option<f64>,
    /// Exponent n_s of f_ij = W(r)/W(Δx).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub exponent: Option<f64>,
}
fn d_preset() -> StressPreset {
    StressPreset::Off
}
impl Default for ArtificialStress {
    fn default() -> Self {
        Self { preset: StressPreset::Off, lambda1: None, lambda2: None, exponent: None }
    }
}
impl ArtificialStress {
    /// (λ1, λ2, n_s), or None when off.
    pub fn resolved(&self) -> Option<(f64, f64, f64)> {
        let (l1, l2, n) = match self.preset {
            StressPreset::Off => return None,
            StressPreset::Paper => (0.01, 0.001, 4.0),
            StressPreset::Monaghan => (0.2, 0.01, 4.0),
        };
        Some((self.lambda1.unwrap_or(l1), self.lambda2.unwrap_or(l2), self.exponent.unwrap_or(n)))
    }
}

/// XSPH velocity smoothing of the position update (Monaghan 1989).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Xsph {
    /// Whether the drift carries the XSPH correction.
    #[serde(default)]
    pub enabled: bool,
    /// ε: the drift is v + ε Σ_j m_j (v_j − v_i) W_ij / ρ̄_ij.
    #[serde(default = "d_xsph_eps")]
    pub epsilon: f64,
}
impl Default for Xsph {
    fn default() -> Self {
        Self { enabled: false, epsilon: d_xsph_eps() }
    }
}

/// The end time, the factors of the time-step limits and the output clock.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TimeSpec {
    /// End time (s).
    pub t_end: f64,
    /// Courant factor of Δt ≤ cfl h / (c_max + max|v|).
    #[serde(default = "d_cfl")]
    pub cfl: f64,
    /// Factor of Δt ≤ force_factor sqrt(h / max|a|).
    #[serde(default = "d_force_factor")]
    pub force_factor: f64,
    /// Factor of Δt ≤ viscous_factor ρ0 h² / η_max.
    #[serde(default = "d_viscous_factor")]
    pub viscous_factor: f64,
    /// Time between output frames (s); t_end / 50 when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub output_interval: Option<f64>,
}

/// What the post-processing of a run adds to its folder (Python, `sphjet.post.post_process`).
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct OutputSpec {
    /// Reconstruct the liquid's surface from the frames after the run: surface/*.vtu and surface.pvd, and the jets' views drawn from it (`sphjet run --surface` sets it; needs the extra `sphjet[surface]`).
    #[serde(default)]
    pub surface: bool,
}

/// Blow-up guards, checked after every step besides non-finite values and fluid leaving the
/// domain (always on).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Guards {
    /// Largest |ρ/ρ0 − 1| a fluid particle may reach. The default leaves room for what K = 10
    /// legitimately produces (about 0.05 at stagnation, 0.1 in transients, up to 0.6 in isolated
    /// droplets at the paper's resolution) and trips before a collapse to zero density.
    #[serde(default = "d_density_band")]
    pub density_band: f64,
    /// Smallest Δt allowed, as a fraction of the state-independent limits (acoustic at rest,
    /// cfl·h/c0, and viscous at the largest viscosity).
    #[serde(default = "d_min_dt_fraction")]
    pub min_dt_fraction: f64,
    /// Largest fraction of fluid particles allowed to be paired (the tensile instability): with
    /// a neighbour closer than half both their own spacing (m/ρ)^(1/dim) and the distance to
    /// their nearest neighbour on the far side, so that a lattice reads 0 however compressed
    /// (`close_pair_fraction` in the diagnostics); off by default. Checked every step when set.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_pair_fraction: Option<f64>,
}
fn d_density_band() -> f64 {
    0.75
}
fn d_min_dt_fraction() -> f64 {
    1e-3
}
impl Default for Guards {
    fn default() -> Self {
        Self { density_band: d_density_band(), min_dt_fraction: d_min_dt_fraction(), min_pair_fraction: None }
    }
}

#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum Slip {
    NoSlip,
    FreeSlip,
}

/// How walls act on the fluid (Adami, Hu & Adams 2012 boundary particles).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct WallSettings {
    /// The walls' condition on the fluid's velocity.
    #[serde(default = "d_slip")]
    pub slip: Slip,
    /// Wall thickness in particle layers; by default enough to cover the kernel support.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub layers: Option<usize>,
    /// Clamp extrapolated wall pressure at zero so walls never pull fluid (free surfaces).
    #[serde(default = "d_true")]
    pub clamp_negative_pressure: bool,
}
fn d_slip() -> Slip {
    Slip::NoSlip
}
impl Default for WallSettings {
    fn default() -> Self {
        Self { slip: Slip::NoSlip, layers: None, clamp_negative_pressure: true }
    }
}

#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum Initial {
    /// Uniform velocity `velocity`, density ρ0.
    Uniform,
    /// At rest with the exact Tait hydrostatic density under `gravity`, free surface at the block's top.
    Hydrostatic,
    /// Taylor-Green vortex over the block (its period), peak speed `speed`, with its pressure field.
    TaylorGreen,
}

/// The region of a block's box that its particles fill.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum Shape {
    /// The whole box.
    Box,
    /// The ellipse (2-D) or ellipsoid (3-D) inscribed in the box: a drop.
    Ellipsoid,
    /// The (elliptic) cylinder inscribed in the box along x (3-D): a jet or a column.
    CylinderX,
    /// The (elliptic) cylinder inscribed in the box along y (3-D).
    CylinderY,
    /// The (elliptic) cylinder inscribed in the box along z (3-D).
    CylinderZ,
    /// The sphere inscribed in a cubic box (3-D).
    Sphere,
    /// The circle inscribed in a square box (2-D).
    Circle,
    /// The circular cylinder inscribed in the box along its one longer (or shorter) axis (3-D).
    Cylinder,
    /// The slot (stadium) inscribed in the box (2-D): a rectangle along the longer axis with
    /// semicircular ends.
    Slot,
}

impl Shape {
    /// The axis a cylinder runs along (none for the other shapes; `Cylinder` takes it from
    /// its box, see [`FluidBlock::cylinder_axis`]).
    pub fn cylinder_axis(self) -> Option<usize> {
        match self {
            Shape::CylinderX => Some(0),
            Shape::CylinderY => Some(1),
            Shape::CylinderZ => Some(2),
            _ => None,
        }
    }
}

/// A block of fluid particles on a lattice of spacing dx, filling [min, max] (or the
/// ellipsoid inscribed in it).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct FluidBlock {
    /// The box [min, max] (absent for a mesh block, whose extent is the mesh's).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub min: Vec<f64>,
    /// The box's max corner (m).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub max: Vec<f64>,
    /// A closed surface mesh (any format meshio reads; a path relative to the scene file):
    /// the fluid fills its inside on the lattice domain.min + (i + ½) dx. Needs the Python
    /// package (`sphjet.geometry`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mesh: Option<String>,
    /// The region of the box the particles fill.
    #[serde(default = "d_shape", skip_serializing_if = "is_box")]
    pub shape: Shape,
    /// Uniform initial velocity (m/s); zero when absent.
    #[serde(default)]
    pub velocity: Vec<f64>,
    /// The initial velocity and density field.
    #[serde(default = "d_initial")]
    pub initial: Initial,
    /// Peak speed U of the Taylor-Green initial field.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed: Option<f64>,
    /// A linear velocity field added to `velocity`: v += G (x − c), G given row by row
    /// (`G[a][b]` = ∂v_a/∂x_b, 1/s), c = `velocity_centre`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub velocity_gradient: Vec<Vec<f64>>,
    /// A rigid rotation added to `velocity`: v += ω × (x − c), ω in rad/s (one component in
    /// 2-D, about the out-of-plane axis; three in 3-D).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub angular_velocity: Vec<f64>,
    /// The point c about which `velocity_gradient` and `angular_velocity` act (default: the
    /// centre of the block's box).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub velocity_centre: Vec<f64>,
}

impl FluidBlock {
    /// The axis of a cylinder block: that of `cylinder-x|y|z`, or for `cylinder` the one
    /// axis whose extent differs from the other two (None when there is not exactly one).
    pub fn cylinder_axis(&self) -> Option<usize> {
        if self.shape != Shape::Cylinder {
            return self.shape.cylinder_axis();
        }
        let w: Vec<f64> = (0..self.min.len().min(self.max.len())).map(|a| self.max[a] - self.min[a]).collect();
        let same = |a: usize, b: usize| (w[a] - w[b]).abs() <= 1e-9 * w[a].abs().max(w[b].abs());
        match w.len() {
            3 if same(1, 2) && !same(0, 1) => Some(0),
            3 if same(0, 2) && !same(0, 1) => Some(1),
            3 if same(0, 1) && !same(0, 2) => Some(2),
            _ => None,
        }
    }

    /// The velocity field's gradient: `velocity_gradient` plus the rotation's antisymmetric part.
    pub fn field_gradient<const D: usize>(&self) -> nalgebra::SMatrix<f64, D, D> {
        let mut g = nalgebra::SMatrix::<f64, D, D>::zeros();
        for (a, row) in self.velocity_gradient.iter().enumerate() {
            for (b, v) in row.iter().enumerate() {
                g[(a, b)] = *v;
            }
        }
        match (D, self.angular_velocity.as_slice()) {
            (2, [w]) => {
                g[(0, 1)] -= w;
                g[(1, 0)] += w;
            }
            (3, [wx, wy, wz]) => {
                // ω × r = [[0, −ωz, ωy], [ωz, 0, −ωx], [−ωy, ωx, 0]] r
                g[(0, 1)] -= wz;
                g[(0, 2)] += wy;
                g[(1, 0)] += wz;
                g[(1, 2)] -= wx;
                g[(2, 0)] -= wy;
                g[(2, 1)] += wx;
            }
            _ => {}
        }
        g
    }

    /// The point the linear field acts about.
    pub fn field_centre(&self, a: usize) -> f64 {
        self.velocity_centre.get(a).copied().unwrap_or(0.5 * (self.min[a] + self.max[a]))
    }
}
fn d_shape() -> Shape {
    Shape::Box
}
fn is_box(s: &Shape) -> bool {
    *s == Shape::Box
}
fn d_initial() -> Initial {
    Initial::Uniform
}

/// Walls built from boundary particles around the box [min, max] (the fluid side), on the sides
/// listed (`-x`, `+x`, `-y`, `+y`, `-z`, `+z`; all non-periodic sides when absent).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct WallBox {
    /// The fluid-side box [min, max] (absent for a mesh wall).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub min: Vec<f64>,
    /// The fluid-side box's max corner (m).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub max: Vec<f64>,
    /// A closed surface mesh (as for blocks): wall particles fill `walls.layers` spacings of
    /// lattice on its `solid` side of the surface.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mesh: Option<String>,
    /// Which side of a wall mesh's surface is solid: "inside" (an obstacle, the default) or
    /// "outside" (the mesh bounds the fluid's region, a container).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub solid: Option<MeshSide>,
    /// The sides of the box that get a wall: `-x`, `+x`, `-y`, `+y`, `-z`, `+z` (all non-periodic sides when absent).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub sides: Vec<String>,
    /// Constant wall velocity (m/s), e.g. the moving lid of a Couette flow.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub velocity: Vec<f64>,
    /// Reserved for future shapes; must be false.
    #[serde(default, skip_serializing_if = "is_false")]
    pub inverted: bool,
}

/// Which side of a wall mesh's surface holds the wall particles.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum MeshSide {
    Inside,
    Outside,
}

impl Scene {
    /// The full scene as TOML, a complete template: every key of the schema, set or with its
    /// default, and the unset optional keys and absent optional tables as commented lines
    /// (`template`). Parsing it gives this scene back.
    pub fn to_toml(&self) -> String {
        super::template::template(self).unwrap_or_else(|e| format!("# could not serialise scene: {e}\n"))
    }

    /// The reference speed of the EOS: eos.v_ref, else jet_speed (None when c0 is given).
    pub fn v_ref(&self) -> Option<f64> {
        if self.eos.c0.is_some() {
            None
        } else {
            self.eos.v_ref.or(self.jet_speed)
        }
    }

    /// U of the shifting term: terms.shifting.reference_speed, else eos.v_ref or the jet speed.
    pub fn shifting_speed(&self) -> Option<f64> {
        self.terms.shifting.reference_speed.or(self.eos.v_ref).or(self.jet_speed)
    }

    /// Smoothing length h = h_over_dx · dx.
    pub fn h(&self) -> f64 {
        self.h_over_dx * self.dx
    }

    /// Wall thickness in layers: the kernel support (2h) rounded up, unless given.
    pub fn wall_layers(&self) -> usize {
        self.walls.layers.unwrap_or_else(|| (2.0 * self.h_over_dx - 1e-9).ceil() as usize)
    }

    pub fn output_interval(&self) -> f64 {
        self.time.output_interval.unwrap_or(self.time.t_end / 50.0)
    }

    /// Symmetry plane k's axis and kept side: +1 when it is the domain's min face (the domain
    /// lies above it), −1 at the max face; None for an axis the domain does not have.
    pub fn symmetry_side(&self, k: usize) -> Option<(usize, f64)> {
        let p = &self.symmetry[k];
        let a = p.axis_index().filter(|&a| a < self.domain.min.len() && a < self.domain.max.len())?;
        let at_min = (p.position - self.domain.min[a]).abs() <= (p.position - self.domain.max[a]).abs();
        Some((a, if at_min { 1.0 } else { -1.0 }))
    }

    /// The first symmetry plane that `x` lies strictly beyond (on the side that is not simulated).
    pub fn beyond_symmetry(&self, x: &[f64]) -> Option<usize> {
        (0..self.symmetry.len()).find(|&k| {
            self.symmetry_side(k)
                .is_some_and(|(a, sign)| a < x.len() && sign * (x[a] - self.symmetry[k].position) < 0.0)
        })
    }
    /// The gauges' common sampling interval (s): the first stated, else the output interval.
    pub fn gauge_interval(&self) -> f64 {
        self.gauges.iter().find_map(|g| g.interval).unwrap_or_else(|| self.output_interval())
    }

    /// The axis "up" points along for elevation gauges, and its sign: against gravity, or +
    /// the last axis without gravity. None when gravity is not along one axis.
    pub fn up_axis(&self) -> Option<(usize, f64)> {
        let g: Vec<(usize, f64)> = self.gravity.iter().copied().enumerate().filter(|(_, v)| *v != 0.0).collect();
        match g.as_slice() {
            [] => Some((self.dim - 1, 1.0)),
            [(a, v)] => Some((*a, -v.signum())),
            _ => None,
        }
    }
    pub fn periodic(&self, axis: usize) -> bool {
        self.domain.periodic.get(axis).copied().unwrap_or(false)
    }
}

/// (axis, +1/−1) of a side name such as "-y".
pub fn side_axis(s: &str) -> Option<(usize, i32)> {
    let sign = match s.get(..1)? {
        "-" => -1,
        "+" => 1,
        _ => return None,
    };
    let axis = match &s[1..] {
        "x" => 0,
        "y" => 1,
        "z" => 2,
        _ => return None,
    };
    Some((axis, sign))
}
