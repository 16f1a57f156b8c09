//! The scene file format (TOML) and its validation.
//!
//! A scene states everything a run needs: geometry (fluid blocks, walls, domain), fluid
//! properties, the EOS, the enabled terms and time control. Unknown keys are errors; every
//! error names the dotted key and what was expected. `--set KEY=VALUE` overrides edit the
//! parsed TOML tree before it is checked, so they go through exactly the same validation.

use crate::error::{Error, Result};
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
    #[serde(default)]
    pub description: String,
    /// 2 or 3.
    pub dim: usize,
    /// Initial particle spacing Δx (m).
    pub dx: f64,
    /// Smoothing length over spacing, h/Δx.
    #[serde(default = "d_h_over_dx")]
    pub h_over_dx: f64,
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
    /// The Weber number on the jet radius, We = ρ0 V² R_j / σ: when given, it sets jet_speed
    /// (see [`Scene::resolve_weber`]).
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
    /// string form `symmetry = "yz"` is expanded by [`expand_symmetry_shortcut`].
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub symmetry: Vec<SymmetryPlane>,
}

/// A symmetry plane normal to `axis` ("x", "y" or "z") at `position`, which must be a face of
/// the domain: the domain is the half that is simulated, the other half its mirror image.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SymmetryPlane {
    pub axis: String,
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

/// `symmetry = "none" | "z" | "yz" | ...` (a string, as `--set symmetry=yz` gives): one plane
/// through the domain's centre normal to each listed axis, keeping the upper half: the domain's
/// min on that axis becomes its centre, and box blocks across the centre are cut there (their
/// lattice then starts at the plane, mirror-symmetric about it; it is the full block's lattice
/// when the cut falls on one of its lines). Blocks of other shapes across the centre are left
/// whole and refused as straddling. Replaced in the tree by the `[[symmetry]]` tables.
fn expand_symmetry_shortcut(tree: &mut toml::Value) -> Result<()> {
    let Some(toml::Value::String(axes)) = tree.get("symmetry").cloned() else { return Ok(()) };
    let table = tree.as_table_mut().expect("a scene is a table");
    let number = |v: &toml::Value| v.as_float().or(v.as_integer().map(|i| i as f64));
    let expected = "expected \"none\" or the axes of planes through the domain's centre, such as \"z\" or \"yz\"";
    let mut planes = toml::value::Array::new();
    if axes != "none" {
        let mut seen = Vec::new();
        for c in axes.chars() {
            if !matches!(c, 'x' | 'y' | 'z') || seen.contains(&c) {
                return Err(Error::input("symmetry", format!("{expected}, got `{}`", printable(&axes))));
            }
            seen.push(c);
            let a = (c as u8 - b'x') as usize;
            let corner = |t: &toml::value::Table, k: &str| {
                t.get("domain").and_then(|d| d.get(k)).and_then(|m| m.get(a)).and_then(number)
            };
            let (Some(lo), Some(hi)) = (corner(table, "min"), corner(table, "max")) else {
                return Err(Error::input("symmetry", format!("axis {c}: the scene's domain has no such axis")));
            };
            let centre = 0.5 * (lo + hi);
            if let Some(m) = table.get_mut("domain").and_then(|d| d.get_mut("min")).and_then(|m| m.as_array_mut()) {
                m[a] = toml::Value::Float(centre);
            }
            for b in table.get_mut("block").and_then(|b| b.as_array_mut()).into_iter().flatten() {
                let is_box =
                    b.get("shape").and_then(|s| s.as_str()).is_none_or(|s| s == "box") && b.get("mesh").is_none();
                let spans = |k: &str| b.get(k).and_then(|m| m.get(a)).and_then(number);
                if let (true, Some(bl), Some(bh)) = (is_box, spans("min"), spans("max")) {
                    if bl < centre && bh > centre {
                        if let Some(m) = b.get_mut("min").and_then(|m| m.as_array_mut()) {
                            m[a] = toml::Value::Float(centre);
                        }
                    }
                }
            }
            let mut plane = toml::value::Table::new();
            plane.insert("axis".into(), toml::Value::String(c.to_string()));
            plane.insert("position".into(), toml::Value::Float(centre));
            planes.push(toml::Value::Table(plane));
        }
    }
    table.insert("symmetry".into(), toml::Value::Array(planes));
    Ok(())
}

/// The most samples the gauges may take up to time.t_end (their rows are kept in memory).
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
}

/// A gauge: `[[gauge]]` with `name`, `kind`, `position`, sampled every `interval` seconds.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct GaugeSpec {
    /// Column prefix in gauges.csv (`NAME.pressure`, `NAME.elevation`).
    pub name: String,
    pub kind: GaugeKind,
    /// The point (kind = "point") or a point of the vertical line (kind = "elevation").
    pub position: Vec<f64>,
    /// Seconds between samples; every gauge of a scene shares one clock. Default: the
    /// output interval.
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
    pub diameter: f64,
    /// Mean jet speed (m/s); `jet_speed` when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed: Option<f64>,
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
    pub shape: OutflowShape,
    /// Sphere: centre and radius.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub centre: Vec<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius: Option<f64>,
    /// Box: min and max corners.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub min: Vec<f64>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub max: Vec<f64>,
}

/// Sheet flux probes about `centre`: a fluid particle is marked post-impingement once it comes
/// within `impingement_radius` of the centre; its outward crossings of each sphere of radius in
/// `radii` are recorded (time, radius, position, velocity, mass).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Probes {
    pub centre: Vec<f64>,
    pub impingement_radius: f64,
    pub radii: Vec<f64>,
}

/// The box particles must stay in; periodic axes wrap in it.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Domain {
    pub min: Vec<f64>,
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

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Fluid {
    /// Reference density ρ0 (kg/m³).
    pub rho0: f64,
    /// Newtonian dynamic viscosity η (Pa·s); 0 for an inviscid fluid.
    #[serde(default)]
    pub viscosity: f64,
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
    pub viscosity_min: f64,
    pub viscosity_max: f64,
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
    #[serde(default = "d_gamma")]
    pub gamma: f64,
}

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
    #[serde(default)]
    pub enabled: bool,
    #[serde(default = "d_alpha")]
    pub alpha: f64,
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
    #[serde(default)]
    pub enabled: bool,
    #[serde(default = "d_xsph_eps")]
    pub epsilon: f64,
}
impl Default for Xsph {
    fn default() -> Self {
        Self { enabled: false, epsilon: d_xsph_eps() }
    }
}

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
    /// Largest fraction of fluid particles allowed a neighbour closer than Δx/2 (particles
    /// pairing up: the tensile instability); off by default. Checked every step when set.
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
    /// The (elliptic) cylinder inscribed in the box along x, y or z (3-D): a jet or a column.
    CylinderX,
    CylinderY,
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
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub max: Vec<f64>,
    /// A closed surface mesh (any format meshio reads; a path relative to the scene file):
    /// the fluid fills its inside on the lattice domain.min + (i + ½) dx. Needs the Python
    /// package (`sphjet.geometry`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mesh: Option<String>,
    #[serde(default = "d_shape", skip_serializing_if = "is_box")]
    pub shape: Shape,
    #[serde(default)]
    pub velocity: Vec<f64>,
    #[serde(default = "d_initial")]
    pub initial: Initial,
    /// Peak speed U of the Taylor-Green initial field.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed: Option<f64>,
    /// A linear velocity field added to `velocity`: v += G (x − c), G given row by row
    /// (G[a][b] = ∂v_a/∂x_b, 1/s), c = `velocity_centre`.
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

/// Built-in scenes: (name, TOML text), the files under cases/ embedded in the binary.
pub const BUILTIN: &[(&str, &str)] = &[
    ("dam-break-2d", include_str!("../cases/dam-break-2d.toml")),
    ("dam-break-3d", include_str!("../cases/dam-break-3d.toml")),
    ("hydrostatic-2d", include_str!("../cases/hydrostatic-2d.toml")),
    ("poiseuille-2d", include_str!("../cases/poiseuille-2d.toml")),
    ("couette-2d", include_str!("../cases/couette-2d.toml")),
    ("taylor-green-2d", include_str!("../cases/taylor-green-2d.toml")),
    ("impinging-jets", include_str!("../cases/impinging-jets.toml")),
    ("laplace-2d", include_str!("../cases/laplace-2d.toml")),
    ("laplace-3d", include_str!("../cases/laplace-3d.toml")),
    ("drop-oscillation-2d", include_str!("../cases/drop-oscillation-2d.toml")),
    ("drop-oscillation-3d", include_str!("../cases/drop-oscillation-3d.toml")),
    ("sheet-retraction-2d", include_str!("../cases/sheet-retraction-2d.toml")),
    ("rayleigh-plateau-3d", include_str!("../cases/rayleigh-plateau-3d.toml")),
    ("closed-rim-jets", include_str!("../cases/closed-rim-jets.toml")),
    ("fluid-chain", include_str!("../cases/fluid-chain.toml")),
];

/// Short names for the settings users change most, mapped to their dotted paths.
pub const ALIASES: &[(&str, &str)] = &[
    ("cfl", "time.cfl"),
    ("t_end", "time.t_end"),
    ("output_interval", "time.output_interval"),
    ("p0_factor", "eos.p0_factor"),
    ("c0", "eos.c0"),
    ("v_ref", "eos.v_ref"),
    ("rho0", "fluid.rho0"),
    ("viscosity", "fluid.viscosity"),
    ("sigma", "fluid.surface_tension"),
    ("artificial_stress", "terms.artificial_stress.preset"),
    ("xsph", "terms.xsph.enabled"),
    ("shifting", "terms.shifting.enabled"),
    ("jet_speed", "jet_speed"),
    ("weber", "weber"),
    ("outflow_radius", "outflow.radius"),
];

/// Name and one-line description of each built-in scene.
pub fn builtin_scenes() -> Vec<(String, String)> {
    BUILTIN
        .iter()
        .map(|(name, text)| {
            let desc = toml::from_str::<toml::Table>(text)
                .ok()
                .and_then(|t| t.get("description").and_then(|d| d.as_str().map(str::to_owned)))
                .unwrap_or_default();
            (name.to_string(), desc)
        })
        .collect()
}

/// The TOML text of a built-in scene name or a file path.
pub fn scene_source(name_or_path: &str) -> Result<(String, String)> {
    if let Some((_, text)) = BUILTIN.iter().find(|(n, _)| *n == name_or_path) {
        return Ok((format!("built-in scene `{name_or_path}`"), text.to_string()));
    }
    let path = std::path::Path::new(name_or_path);
    if path.is_file() || name_or_path.ends_with(".toml") || name_or_path.contains('/') {
        let bytes = std::fs::read(path).map_err(|e| Error::io(name_or_path, e))?;
        let text = String::from_utf8(bytes).map_err(|_| {
            Error::input("scene", format!("{} is not UTF-8 text; expected a TOML scene file", printable(name_or_path)))
        })?;
        return Ok((name_or_path.to_string(), text));
    }
    let names: Vec<&str> = BUILTIN.iter().map(|(n, _)| *n).collect();
    Err(Error::input(
        "scene",
        format!("no built-in scene or file named `{}` (built-in: {})", printable(name_or_path), names.join(", ")),
    ))
}

fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// `s` with control characters escaped (`\n`, `\r`, ...), so a key or value quoted in a
/// message keeps the message on one line and shows what was written.
fn printable(s: &str) -> String {
    s.chars().map(|c| if c.is_control() { c.escape_default().to_string() } else { c.to_string() }).collect()
}

/// A deserialiser's message in the scene's words: "invalid type: string "abc", expected f64"
/// becomes "expected a number, got the text "abc"", with no Rust type names in it.
fn plain_message(msg: &str) -> String {
    fn expected(what: &str) -> String {
        let what = what.trim();
        match what {
            "f64" | "f32" => "a number".into(),
            "usize" | "u64" | "u32" | "u16" | "u8" => "a whole number >= 0".into(),
            "i64" | "i32" | "i16" | "i8" | "isize" => "a whole number".into(),
            "a boolean" | "bool" => "true or false".into(),
            "a sequence" => "a list such as [1.0, 2.0]".into(),
            "a map" => "a table".into(),
            w if w.starts_with("struct ") || w.starts_with("a struct") => "a table".into(),
            w if w.starts_with("tuple struct ") => "a list".into(),
            w => w.to_string(),
        }
    }
    fn got(what: &str) -> String {
        let what = what.trim();
        for (prefix, name) in [("string ", "the text "), ("integer ", ""), ("floating point ", ""), ("boolean ", "")] {
            if let Some(v) = what.strip_prefix(prefix) {
                return format!("{name}{}", v.trim_matches('`'));
            }
        }
        match what {
            "sequence" => "a list".into(),
            "map" => "a table".into(),
            w => w.to_string(),
        }
    }
    for kind in ["invalid type: ", "invalid value: "] {
        if let Some((g, e)) = msg.strip_prefix(kind).and_then(|r| r.split_once(", expected ")) {
            return format!("expected {}, got {}", expected(e), got(g));
        }
    }
    if let Some((n, e)) = msg.strip_prefix("invalid length ").and_then(|r| r.split_once(", expected ")) {
        return format!("expected {}, got {n} entries", expected(e));
    }
    msg.to_string()
}

/// Parse a `--set` value as a TOML literal; anything that is not one is taken as a string,
/// except what opens like a list, table or quoted string (a typo there is reported, not
/// silently passed on as text). `nan` and `inf` are read in any case (`NaN`, `Inf`).
fn parse_value(key: &str, raw: &str) -> Result<toml::Value> {
    let lower = raw.trim().to_ascii_lowercase();
    let literal = match lower.as_str() {
        "nan" | "+nan" | "-nan" | "inf" | "+inf" | "-inf" => lower.as_str(),
        _ => raw,
    };
    match toml::from_str::<toml::Table>(&format!("v = {literal}")) {
        Ok(mut t) => Ok(t.remove("v").unwrap_or(toml::Value::String(raw.to_string()))),
        Err(e) => {
            let opening = raw.trim_start().chars().next();
            if let Some(c @ ('[' | '{' | '"' | '\'')) = opening {
                let what = match c {
                    '[' => "a list such as [0.0, -9.81] (check its brackets and commas)",
                    '{' => "an inline table such as { enabled = true } (check its braces)",
                    _ => "a quoted string with its closing quote",
                };
                return Err(Error::input(
                    key,
                    format!("expected {what}, got `{}` ({})", printable(raw), one_line(e.message())),
                ));
            }
            Ok(toml::Value::String(raw.to_string()))
        }
    }
}

/// Apply `key = value` to a TOML tree; `key` is an alias or a dotted path (array index allowed).
pub fn apply_override(tree: &mut toml::Value, key: &str, raw: &str) -> Result<()> {
    let path = ALIASES.iter().find(|(a, _)| *a == key).map(|(_, p)| *p).unwrap_or(key);
    let parts: Vec<&str> = path.split('.').collect();
    if parts.iter().any(|p| p.is_empty()) {
        let field = if key.is_empty() { "override".to_string() } else { printable(key) };
        return Err(Error::input(
            field,
            format!("key `{}`: expected KEY=VALUE with KEY a name or dotted path such as time.cfl", printable(key)),
        ));
    }
    let key = &printable(key);
    let mut cur = tree;
    for (depth, part) in parts.iter().enumerate() {
        let last = depth + 1 == parts.len();
        cur = match cur {
            toml::Value::Table(t) => {
                if last {
                    t.insert(part.to_string(), parse_value(key, raw)?);
                    return Ok(());
                }
                t.entry(part.to_string()).or_insert_with(|| toml::Value::Table(Default::default()))
            }
            toml::Value::Array(a) => {
                let len = a.len();
                let slot = part.parse::<usize>().ok().and_then(|i| a.get_mut(i)).ok_or_else(|| {
                    Error::input(key, format!("`{part}` is not an index into this array of {len} entries"))
                })?;
                if last {
                    *slot = parse_value(key, raw)?;
                    return Ok(());
                }
                slot
            }
            _ => return Err(Error::input(key, format!("`{part}` is inside a value that is not a table"))),
        };
    }
    Ok(())
}

impl Scene {
    /// Parse and validate scene text, applying `overrides` (`(key, value)`) first.
    pub fn parse(origin: &str, text: &str, overrides: &[(String, String)]) -> Result<Scene> {
        Self::parse_in(origin, text, overrides, std::path::Path::new(""))
    }

    /// [`Scene::parse`] of a file in `folder`: relative mesh paths are taken from there and
    /// stored absolute, so that scene.toml in a run folder and a checkpoint find them too.
    pub fn parse_in(
        origin: &str,
        text: &str,
        overrides: &[(String, String)],
        folder: &std::path::Path,
    ) -> Result<Scene> {
        let tree: toml::Table = toml::from_str(text).map_err(|e| {
            let line = e.span().map(|s| text.bytes().take(s.start).filter(|&b| b == b'\n').count() + 1).unwrap_or(0);
            Error::input(format!("{origin} line {line}"), one_line(e.message()))
        })?;
        if tree.is_empty() {
            return Err(Error::input(
                origin,
                "the scene is empty (expected name, dim, dx, domain, fluid, eos, time, [[block]])",
            ));
        }
        let mut value = toml::Value::Table(tree);
        for (k, v) in overrides {
            apply_override(&mut value, k, v)?;
        }
        expand_symmetry_shortcut(&mut value)?;
        let scene: Scene = serde_path_to_error::deserialize(value).map_err(|e| {
            let path = e.path().to_string();
            let mut field =
                if path == "." || path.is_empty() { String::new() } else { path.replace('[', ".").replace(']', "") };
            let msg = plain_message(&printable(e.inner().message()));
            // A missing key is reported at its parent table: name the key itself.
            if let Some(key) = msg.strip_prefix("missing field `").and_then(|r| r.split('`').next()) {
                field = if field.is_empty() { key.to_string() } else { format!("{field}.{key}") };
            }
            if field.is_empty() {
                field = origin.to_string();
            }
            Error::input(printable(&field), msg)
        })?;
        let mut scene = scene;
        let base = std::env::current_dir().unwrap_or_default().join(folder);
        let meshes =
            scene.blocks.iter_mut().map(|b| &mut b.mesh).chain(scene.wall_boxes.iter_mut().map(|w| &mut w.mesh));
        for m in meshes.flatten() {
            if std::path::Path::new(m.as_str()).is_relative() {
                *m = base.join(m.as_str()).to_string_lossy().into_owned();
            }
        }
        scene.resolve_weber()?;
        scene.validate()?;
        Ok(scene)
    }

    /// `weber = We` sets the jet speed V = sqrt(We σ / (ρ0 R_j)) from the Weber number on the
    /// jet radius R_j (half the nozzles' common diameter), so that a capillary scene is set by
    /// its one dimensionless number. A jet_speed or nozzle speed beside it must agree (a run's
    /// scene.toml holds both): otherwise it is an error naming the speed's key.
    fn resolve_weber(&mut self) -> Result<()> {
        let Some(we) = self.weber else { return Ok(()) };
        positive("weber", we)?;
        let (sigma, rho0) = (self.fluid.surface_tension, self.fluid.rho0);
        if !(sigma.is_finite() && sigma >= 0.0 && rho0.is_finite() && rho0 > 0.0) {
            return Ok(()); // `validate` names fluid.surface_tension or fluid.rho0
        }
        if sigma == 0.0 {
            return Err(Error::input(
                "weber",
                format!(
                    "the Weber number needs a surface tension: expected fluid.surface_tension > 0 (N/m), got {sigma}"
                ),
            ));
        }
        let Some(first) = self.nozzles.first() else {
            return Err(Error::input(
                "weber",
                "the Weber number is on the jet radius: expected at least one [[nozzle]]",
            ));
        };
        let d = first.diameter;
        positive("nozzle.0.diameter", d)?;
        if let Some(i) = self.nozzles.iter().position(|n| n.diameter != d) {
            return Err(Error::input(
                format!("nozzle.{i}.diameter"),
                format!(
                    "weber needs nozzles of one diameter: expected {d} (nozzle 0's), got {}",
                    self.nozzles[i].diameter
                ),
            ));
        }
        let v = (we * sigma / (rho0 * 0.5 * d)).sqrt();
        let clash = |given: f64| (given - v).abs() > 1e-9 * v;
        if let Some(j) = self.jet_speed.filter(|&j| clash(j)) {
            return Err(Error::input(
                "jet_speed",
                format!("{j} m/s disagrees with weber = {we}, which sets the jet speed to {v} m/s: give one of them"),
            ));
        }
        if let Some((i, n)) = self.nozzles.iter().enumerate().find(|(_, n)| n.speed.is_some_and(clash)) {
            return Err(Error::input(
                format!("nozzle.{i}.speed"),
                format!(
                    "{} m/s disagrees with weber = {we}, which sets the jet speed to {v} m/s: give one of them",
                    n.speed.unwrap_or_default()
                ),
            ));
        }
        self.jet_speed = Some(v);
        Ok(())
    }

    /// Load a built-in scene or a file, with overrides.
    pub fn load(name_or_path: &str, overrides: &[(String, String)]) -> Result<Scene> {
        let (origin, text) = scene_source(name_or_path)?;
        // Mesh paths are relative to the scene file (to the working folder for a built-in
        // scene).
        let folder = match BUILTIN.iter().any(|(n, _)| *n == name_or_path) {
            true => std::path::PathBuf::new(),
            false => std::path::Path::new(name_or_path).parent().map(|p| p.to_path_buf()).unwrap_or_default(),
        };
        Self::parse_in(&origin, &text, overrides, &folder)
    }

    /// The full scene as TOML, defaults included.
    pub fn to_toml(&self) -> String {
        toml::to_string(self).unwrap_or_else(|e| format!("# could not serialise scene: {e}\n"))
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

    /// Check every value; the first problem found is returned, naming its key.
    pub fn validate(&self) -> Result<()> {
        // The name is the default output folder (out/<name>), so it must be one plain file name.
        let bad_name = self.name.is_empty()
            || self.name == "."
            || self.name == ".."
            || self.name.len() > 200
            || self.name.chars().any(|c| c == '/' || c == '\\' || c.is_control());
        if bad_name {
            return Err(Error::input(
                "name",
                format!(
                    "expected a plain file name, the default output folder out/<name> (no '/' or '\\', not empty, '.' or '..'), got `{}`",
                    printable(&self.name)
                ),
            ));
        }
        let d = self.dim;
        if d != 2 && d != 3 {
            return Err(Error::input("dim", format!("expected 2 or 3, got {d}")));
        }
        positive("dx", self.dx)?;
        positive("h_over_dx", self.h_over_dx)?;
        if !(0.5..=3.0).contains(&self.h_over_dx) {
            return Err(Error::input("h_over_dx", format!("expected a value in [0.5, 3], got {}", self.h_over_dx)));
        }
        vector("gravity", &self.gravity, d, true)?;
        vector("domain.min", &self.domain.min, d, false)?;
        vector("domain.max", &self.domain.max, d, false)?;
        for a in 0..d {
            if !(self.domain.max[a] - self.domain.min[a]).is_finite() {
                return Err(Error::input(
                    "domain.max",
                    format!(
                        "expected a finite extent on axis {a}, got {} - {}",
                        self.domain.max[a], self.domain.min[a]
                    ),
                ));
            }
            if self.domain.max[a] <= self.domain.min[a] {
                return Err(Error::input(
                    "domain.max",
                    format!(
                        "expected domain.max > domain.min on axis {a}, got {} <= {}",
                        self.domain.max[a], self.domain.min[a]
                    ),
                ));
            }
        }
        if !self.domain.periodic.is_empty() && self.domain.periodic.len() != d {
            return Err(Error::input(
                "domain.periodic",
                format!("expected {d} flags, got {}", self.domain.periodic.len()),
            ));
        }
        for a in 0..d {
            if self.periodic(a) {
                let len = self.domain.max[a] - self.domain.min[a];
                let cells = len / self.dx;
                if (cells - cells.round()).abs() > 1e-6 * cells.max(1.0) {
                    return Err(Error::input(
                        "domain",
                        format!("periodic axis {a}: length {len} must be a whole number of dx ({}), got {cells:.4} spacings", self.dx),
                    ));
                }
                if len < 3.0 * 2.0 * self.h() {
                    return Err(Error::input(
                        "domain",
                        format!(
                            "periodic axis {a}: length {len} must be at least 3 kernel supports (6h = {})",
                            6.0 * self.h()
                        ),
                    ));
                }
            }
        }
        positive("fluid.rho0", self.fluid.rho0)?;
        non_negative("fluid.viscosity", self.fluid.viscosity)?;
        non_negative("fluid.surface_tension", self.fluid.surface_tension)?;
        match (self.fluid.rheology, &self.fluid.power_law) {
            (Rheology::PowerLaw, None) => {
                return Err(Error::input("fluid.power_law", "rheology = \"power-law\" needs a [fluid.power_law] table (consistency, flow_index, viscosity_min, viscosity_max)"))
            }
            (Rheology::Newtonian, Some(_)) => {
                return Err(Error::input("fluid.power_law", "given, but fluid.rheology is \"newtonian\"; set rheology = \"power-law\""))
            }
            (Rheology::PowerLaw, Some(pl)) => {
                positive("fluid.power_law.consistency", pl.consistency)?;
                positive("fluid.power_law.flow_index", pl.flow_index)?;
                positive("fluid.power_law.viscosity_min", pl.viscosity_min)?;
                positive("fluid.power_law.viscosity_max", pl.viscosity_max)?;
                if pl.viscosity_max < pl.viscosity_min {
                    return Err(Error::input("fluid.power_law.viscosity_max", "expected viscosity_max >= viscosity_min"));
                }
                match (pl.mode, pl.limiting_viscosity) {
                    (PowerLawMode::Limiting, None) => {
                        return Err(Error::input("fluid.power_law.limiting_viscosity", "mode = \"limiting\" needs limiting_viscosity (Pa s)"))
                    }
                    (PowerLawMode::Limiting, Some(v)) => positive("fluid.power_law.limiting_viscosity", v)?,
                    (PowerLawMode::ShearDependent, Some(_)) => {
                        return Err(Error::input("fluid.power_law.limiting_viscosity", "only used with mode = \"limiting\""))
                    }
                    _ => {}
                }
            }
            _ => {}
        }
        positive("eos.p0_factor", self.eos.p0_factor)?;
        if !(self.eos.gamma.is_finite() && self.eos.gamma > 1.0) {
            return Err(Error::input("eos.gamma", format!("expected a finite number > 1, got {}", self.eos.gamma)));
        }
        if let Some(v) = self.jet_speed {
            positive("jet_speed", v)?;
        }
        match (self.eos.v_ref.or(self.jet_speed.filter(|_| self.eos.c0.is_none())), self.eos.c0) {
            (None, None) => {
                return Err(Error::input(
                    "eos.v_ref",
                    "every scene must state its reference speed: eos.v_ref (m/s), eos.c0, or jet_speed",
                ))
            }
            (Some(_), Some(_)) => return Err(Error::input("eos.c0", "give either eos.v_ref or eos.c0, not both")),
            (Some(v), None) => positive("eos.v_ref", v)?,
            (None, Some(c)) => positive("eos.c0", c)?,
        }
        let av = &self.terms.artificial_viscosity;
        non_negative("terms.artificial_viscosity.alpha", av.alpha)?;
        non_negative("terms.artificial_viscosity.beta", av.beta)?;
        let st = &self.terms.artificial_stress;
        if st.preset == StressPreset::Off && (st.lambda1.is_some() || st.lambda2.is_some() || st.exponent.is_some()) {
            return Err(Error::input(
                "terms.artificial_stress.preset",
                "lambda1/lambda2/exponent given but preset = \"off\"; choose \"paper\" or \"monaghan\"",
            ));
        }
        if let Some((l1, l2, n)) = st.resolved() {
            non_negative("terms.artificial_stress.lambda1", l1)?;
            non_negative("terms.artificial_stress.lambda2", l2)?;
            positive("terms.artificial_stress.exponent", n)?;
        }
        non_negative("terms.xsph.epsilon", self.terms.xsph.epsilon)?;
        if self.terms.xsph.epsilon > 1.0 {
            return Err(Error::input(
                "terms.xsph.epsilon",
                format!("expected a value in [0, 1], got {}", self.terms.xsph.epsilon),
            ));
        }
        non_negative("terms.density_diffusion.delta", self.terms.density_diffusion.delta)?;
        if self.terms.density_diffusion.delta > 1.0 {
            return Err(Error::input(
                "terms.density_diffusion.delta",
                format!("expected a value in [0, 1], got {}", self.terms.density_diffusion.delta),
            ));
        }
        let sh = &self.terms.shifting;
        non_negative("terms.shifting.coefficient", sh.coefficient)?;
        if sh.coefficient > 100.0 {
            return Err(Error::input(
                "terms.shifting.coefficient",
                format!("expected a value in [0, 100], got {}", sh.coefficient),
            ));
        }
        if let Some(u) = sh.reference_speed {
            positive("terms.shifting.reference_speed", u)?;
        }
        if sh.enabled && self.shifting_speed().is_none() {
            return Err(Error::input(
                "terms.shifting.reference_speed",
                "expected a positive speed (m/s): the scene sets eos.c0, so there is no eos.v_ref to default to",
            ));
        }
        positive("time.t_end", self.time.t_end)?;
        for (k, v) in [
            ("time.cfl", self.time.cfl),
            ("time.force_factor", self.time.force_factor),
            ("time.viscous_factor", self.time.viscous_factor),
        ] {
            positive(k, v)?;
            if v > 1.0 {
                return Err(Error::input(k, format!("expected a value in (0, 1], got {v}")));
            }
        }
        if let Some(o) = self.time.output_interval {
            positive("time.output_interval", o)?;
        }
        positive("guards.density_band", self.guards.density_band)?;
        if !(self.guards.min_dt_fraction.is_finite() && (0.0..1.0).contains(&self.guards.min_dt_fraction)) {
            return Err(Error::input(
                "guards.min_dt_fraction",
                format!("expected a value in [0, 1), got {}", self.guards.min_dt_fraction),
            ));
        }
        if let Some(f) = self.guards.min_pair_fraction {
            if !(f.is_finite() && f > 0.0 && f <= 1.0) {
                return Err(Error::input(
                    "guards.min_pair_fraction",
                    format!("expected a fraction in (0, 1], got {f}"),
                ));
            }
        }
        if let Some(l) = self.walls.layers {
            if l == 0 || l > 10 {
                return Err(Error::input("walls.layers", format!("expected 1 to 10 layers, got {l}")));
            }
        }
        for (i, n) in self.nozzles.iter().enumerate() {
            let f = |k: &str| format!("nozzle.{i}.{k}");
            vector(&f("centre"), &n.centre, d, false)?;
            vector(&f("direction"), &n.direction, d, false)?;
            let big = n.direction.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            if big == 0.0 || big * n.direction.iter().map(|x| (x / big).powi(2)).sum::<f64>().sqrt() < 1e-12 {
                return Err(Error::input(f("direction"), "expected a non-zero vector"));
            }
            positive(&f("diameter"), n.diameter)?;
            if n.diameter < self.dx {
                return Err(Error::input(
                    f("diameter"),
                    format!("expected at least dx = {}, got {}", self.dx, n.diameter),
                ));
            }
            match n.speed.or(self.jet_speed) {
                None => return Err(Error::input(f("speed"), "expected a speed (m/s), or a top-level jet_speed")),
                Some(v) => positive(&f("speed"), v)?,
            }
            if let Some(l) = n.buffer_layers {
                if l == 0 || l > 20 {
                    return Err(Error::input(f("buffer_layers"), format!("expected 1 to 20, got {l}")));
                }
            }
            // A nozzle beyond a symmetry plane is the mirror image of a kept one, and not built.
            if self.beyond_symmetry(&n.centre).is_none() {
                for a in 0..d {
                    if n.centre[a] < self.domain.min[a] || n.centre[a] > self.domain.max[a] {
                        return Err(Error::input(f("centre"), "the nozzle lies outside the domain"));
                    }
                }
            }
        }
        self.validate_symmetry()?;
        if let Some(o) = &self.outflow {
            match o.shape {
                OutflowShape::Sphere => {
                    vector("outflow.centre", &o.centre, d, false)?;
                    positive("outflow.radius", o.radius.unwrap_or(f64::NAN))?;
                    if !o.min.is_empty() || !o.max.is_empty() {
                        return Err(Error::input("outflow.min", "min/max are for shape = \"box\""));
                    }
                }
                OutflowShape::Box => {
                    vector("outflow.min", &o.min, d, false)?;
                    vector("outflow.max", &o.max, d, false)?;
                    if o.radius.is_some() || !o.centre.is_empty() {
                        return Err(Error::input("outflow.radius", "centre/radius are for shape = \"sphere\""));
                    }
                    if (0..d).any(|a| o.max[a] <= o.min[a]) {
                        return Err(Error::input("outflow.max", "expected max > min on every axis"));
                    }
                }
            }
        }
        self.validate_gauges()?;
        if let Some(p) = &self.probes {
            vector("probes.centre", &p.centre, d, false)?;
            positive("probes.impingement_radius", p.impingement_radius)?;
            if p.radii.is_empty() {
                return Err(Error::input("probes.radii", "expected at least one radius"));
            }
            for r in &p.radii {
                positive("probes.radii", *r)?;
            }
        }
        for (i, b) in self.blocks.iter().enumerate() {
            let f = |k: &str| format!("block.{i}.{k}");
            if b.mesh.is_some() {
                self.validate_mesh_block(i, b)?;
                self.validate_block_velocity(i, b)?;
                continue;
            }
            self.validate_shape(i, b)?;
            vector(&f("min"), &b.min, d, false)?;
            vector(&f("max"), &b.max, d, false)?;
            self.validate_block_velocity(i, b)?;
            for a in 0..d {
                if b.max[a] - b.min[a] < self.dx * (1.0 - 1e-9) {
                    return Err(Error::input(
                        f("max"),
                        format!("expected the block to be at least dx = {} wide on axis {a}", self.dx),
                    ));
                }
                let tol = 1e-9 * (self.domain.max[a] - self.domain.min[a]);
                if b.min[a] < self.domain.min[a] - tol || b.max[a] > self.domain.max[a] + tol {
                    return Err(Error::input(
                        f("min"),
                        format!(
                            "fluid block [{:?}, {:?}] lies outside the domain [{:?}, {:?}]",
                            b.min, b.max, self.domain.min, self.domain.max
                        ),
                    ));
                }
            }
            match (b.initial, b.speed) {
                (Initial::TaylorGreen, None) => {
                    return Err(Error::input(f("speed"), "initial = \"taylor-green\" needs speed (m/s)"))
                }
                (Initial::TaylorGreen, Some(u)) => positive(&f("speed"), u)?,
                (_, Some(_)) => return Err(Error::input(f("speed"), "only used with initial = \"taylor-green\"")),
                _ => {}
            }
            if b.initial == Initial::Hydrostatic && self.gravity.iter().all(|g| *g == 0.0) {
                return Err(Error::input(f("initial"), "\"hydrostatic\" needs a non-zero gravity"));
            }
        }
        for (i, w) in self.wall_boxes.iter().enumerate() {
            let f = |k: &str| format!("wall.{i}.{k}");
            if let Some(m) = &w.mesh {
                if m.is_empty() {
                    return Err(Error::input(f("mesh"), "expected the path of a closed surface mesh"));
                }
                for (key, given) in
                    [("min", !w.min.is_empty()), ("max", !w.max.is_empty()), ("sides", !w.sides.is_empty())]
                {
                    if given {
                        return Err(Error::input(
                            f(key),
                            "a mesh wall is the mesh's surface; expected no min, max or sides with mesh",
                        ));
                    }
                }
                vector(&f("velocity"), &w.velocity, d, true)?;
                continue;
            }
            if w.solid.is_some() {
                return Err(Error::input(f("solid"), "only for a mesh wall (mesh = \"part.stl\")"));
            }
            vector(&f("min"), &w.min, d, false)?;
            vector(&f("max"), &w.max, d, false)?;
            vector(&f("velocity"), &w.velocity, d, true)?;
            for a in 0..d {
                if w.max[a] <= w.min[a] {
                    return Err(Error::input(f("max"), format!("expected max > min on axis {a}")));
                }
            }
            for s in &w.sides {
                match side_axis(s) {
                    Some((a, _)) if a < d => {
                        if self.periodic(a) {
                            return Err(Error::input(f("sides"), format!("side `{s}` is on periodic axis {a}")));
                        }
                    }
                    _ => {
                        return Err(Error::input(
                            f("sides"),
                            format!(
                                "expected sides among -x, +x, -y, +y{}, got `{}`",
                                if d == 3 { ", -z, +z" } else { "" },
                                printable(s)
                            ),
                        ))
                    }
                }
            }
            if w.inverted {
                return Err(Error::input(f("inverted"), "not supported yet; expected false"));
            }
        }
        Ok(())
    }

    /// A block's shape against its dimension and box.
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

    /// Symmetry planes: a known axis, on a face of the domain, not periodic, one per axis; no
    /// block reaching beyond one; a nozzle beyond one must be a kept nozzle's mirror image.
    fn validate_symmetry(&self) -> Result<()> {
        let d = self.dim;
        let mut axes = Vec::new();
        for (k, p) in self.symmetry.iter().enumerate() {
            let f = |key: &str| format!("symmetry.{k}.{key}");
            let letters = if d == 3 { "\"x\", \"y\" or \"z\"" } else { "\"x\" or \"y\"" };
            let a = p
                .axis_index()
                .filter(|&a| a < d)
                .ok_or_else(|| Error::input(f("axis"), format!("expected {letters}, got `{}`", printable(&p.axis))))?;
            if self.periodic(a) {
                return Err(Error::input(
                    f("axis"),
                    format!("axis {} is periodic; a symmetry plane needs an open axis", p.axis),
                ));
            }
            if axes.contains(&a) {
                return Err(Error::input(
                    f("axis"),
                    format!("a second plane on axis {}; expected at most one per axis", p.axis),
                ));
            }
            axes.push(a);
            let (lo, hi) = (self.domain.min[a], self.domain.max[a]);
            let tol = 1e-9 * (hi - lo);
            if !p.position.is_finite() || ((p.position - lo).abs() > tol && (p.position - hi).abs() > tol) {
                return Err(Error::input(
                    f("position"),
                    format!(
                        "expected a face of the domain on axis {} (domain.min = {lo} or domain.max = {hi}: the domain is the simulated half), got {}",
                        p.axis, p.position
                    ),
                ));
            }
            for (i, b) in self.blocks.iter().enumerate().filter(|(_, b)| b.mesh.is_none() && b.min.len() == d) {
                let (out_lo, out_hi) = (b.min[a] < lo - tol, b.max[a] > hi + tol);
                if ((p.position - lo).abs() <= tol && out_lo) || ((p.position - hi).abs() <= tol && out_hi) {
                    return Err(Error::input(
                        f("position"),
                        format!(
                            "block {i} [{:?}, {:?}] reaches beyond the plane at {} = {}: its particles would straddle it; cut the block at the plane",
                            b.min, b.max, p.axis, p.position
                        ),
                    ));
                }
            }
        }
        for (i, n) in self.nozzles.iter().enumerate() {
            let Some(k) = self.beyond_symmetry(&n.centre) else { continue };
            let a = self.symmetry[k].axis_index().unwrap_or(0);
            let pos = self.symmetry[k].position;
            let mirrored = |v: &[f64], point: bool| -> Vec<f64> {
                let mut w = v.to_vec();
                w[a] = if point { 2.0 * pos - w[a] } else { -w[a] };
                w
            };
            let close = |u: &[f64], v: &[f64], scale: f64| u.iter().zip(v).all(|(x, y)| (x - y).abs() <= 1e-9 * scale);
            let (c, dir) = (mirrored(&n.centre, true), mirrored(&n.direction, false));
            let scale = (0..d).map(|b| self.domain.max[b] - self.domain.min[b]).fold(0.0, f64::max);
            let twin = self.nozzles.iter().enumerate().any(|(j, m)| {
                let dir_norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
                j != i
                    && close(&m.centre, &c, scale)
                    && close(
                        &m.direction.iter().map(|x| x / dir_norm(&m.direction)).collect::<Vec<_>>(),
                        &dir.iter().map(|x| x / dir_norm(&dir)).collect::<Vec<_>>(),
                        1.0,
                    )
                    && m.diameter == n.diameter
                    && m.speed == n.speed
                    && m.profile == n.profile
            });
            if !twin {
                return Err(Error::input(
                    format!("nozzle.{i}.centre"),
                    format!(
                        "the nozzle lies beyond the symmetry plane at {} = {pos} and is not the mirror image of another nozzle (same diameter, speed and profile, centre and direction mirrored): a scene with symmetry planes must be symmetric about them (symmetry = \"none\" runs the whole domain)",
                        self.symmetry[k].axis
                    ),
                ));
            }
        }
        Ok(())
    }

    fn validate_shape(&self, i: usize, b: &FluidBlock) -> Result<()> {
        let f = |k: &str| format!("block.{i}.{k}");
        let three =
            matches!(b.shape, Shape::CylinderX | Shape::CylinderY | Shape::CylinderZ | Shape::Cylinder | Shape::Sphere);
        let two = matches!(b.shape, Shape::Circle | Shape::Slot);
        if three && self.dim != 3 {
            return Err(Error::input(
                f("shape"),
                "this shape needs dim = 3; in 2-D use \"box\" (a strip), \"circle\", \"slot\" or \"ellipsoid\"",
            ));
        }
        if two && self.dim != 2 {
            return Err(Error::input(
                f("shape"),
                "this shape needs dim = 2; in 3-D use \"sphere\", \"cylinder\" or \"ellipsoid\"",
            ));
        }
        if b.min.len() != self.dim || b.max.len() != self.dim {
            return Ok(()); // reported with min and max
        }
        let w: Vec<f64> = (0..self.dim).map(|a| b.max[a] - b.min[a]).collect();
        let equal = w.iter().all(|x| (x - w[0]).abs() <= 1e-9 * w[0].abs());
        if matches!(b.shape, Shape::Sphere | Shape::Circle) && !equal {
            return Err(Error::input(f("max"), format!("a sphere or circle needs a box of equal sides, got {w:?}; use shape = \"ellipsoid\" for an ellipsoid")));
        }
        if b.shape == Shape::Cylinder && b.cylinder_axis().is_none() {
            return Err(Error::input(f("shape"), format!("\"cylinder\" needs a box with two equal sides (the cross-section) and a third that differs (the axis), got {w:?}; or name the axis: \"cylinder-x\", \"cylinder-y\", \"cylinder-z\"")));
        }
        Ok(())
    }

    /// A block's velocity, velocity_centre, velocity_gradient and angular_velocity.
    fn validate_block_velocity(&self, i: usize, b: &FluidBlock) -> Result<()> {
        let f = |k: &str| format!("block.{i}.{k}");
        let d = self.dim;
        vector(&f("velocity"), &b.velocity, d, true)?;
        vector(&f("velocity_centre"), &b.velocity_centre, d, true)?;
        if !b.velocity_gradient.is_empty() {
            if b.velocity_gradient.len() != d || b.velocity_gradient.iter().any(|r| r.len() != d) {
                return Err(Error::input(
                    f("velocity_gradient"),
                    format!("expected {d} rows of {d} numbers (∂v_a/∂x_b in 1/s, dim = {d})"),
                ));
            }
            for row in &b.velocity_gradient {
                vector(&f("velocity_gradient"), row, d, false)?;
            }
        }
        let spin = if d == 2 { 1 } else { 3 };
        if !b.angular_velocity.is_empty() {
            if b.angular_velocity.len() != spin {
                return Err(Error::input(
                    f("angular_velocity"),
                    format!(
                        "expected {spin} component{} in {d}-D (rad/s), got {}",
                        if spin == 1 { "" } else { "s" },
                        b.angular_velocity.len()
                    ),
                ));
            }
            vector(&f("angular_velocity"), &b.angular_velocity, spin, false)?;
        }
        Ok(())
    }

    /// A mesh block: a readable path, no box or shape, the velocity fields as for boxes.
    fn validate_mesh_block(&self, i: usize, b: &FluidBlock) -> Result<()> {
        let f = |k: &str| format!("block.{i}.{k}");
        for (key, given) in [("min", !b.min.is_empty()), ("max", !b.max.is_empty()), ("shape", b.shape != Shape::Box)] {
            if given {
                return Err(Error::input(
                    f(key),
                    "a mesh block fills the mesh's inside; expected no min, max or shape with mesh",
                ));
            }
        }
        if b.initial == Initial::TaylorGreen {
            return Err(Error::input(f("initial"), "a mesh block takes \"uniform\" or \"hydrostatic\""));
        }
        if b.initial == Initial::Hydrostatic && self.up_axis().is_none_or(|_| self.gravity.iter().all(|g| *g == 0.0)) {
            return Err(Error::input(f("initial"), "\"hydrostatic\" needs a non-zero gravity along one axis"));
        }
        if (!b.velocity_gradient.is_empty() || !b.angular_velocity.is_empty()) && b.velocity_centre.is_empty() {
            return Err(Error::input(
                f("velocity_centre"),
                "a mesh block's velocity_gradient or angular_velocity needs velocity_centre (the point it acts about)",
            ));
        }
        Ok(())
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

    fn validate_gauges(&self) -> Result<()> {
        let d = self.dim;
        let mut names = std::collections::HashSet::new();
        for (i, g) in self.gauges.iter().enumerate() {
            let f = |k: &str| format!("gauge.{i}.{k}");
            let ok_name =
                !g.name.is_empty() && g.name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
            if !ok_name {
                return Err(Error::input(
                    f("name"),
                    format!(
                        "expected a name of letters, digits, _ or - (a gauges.csv column prefix), got `{}`",
                        printable(&g.name)
                    ),
                ));
            }
            if !names.insert(g.name.as_str()) {
                return Err(Error::input(
                    f("name"),
                    format!("`{}` names another gauge too; expected unique names", g.name),
                ));
            }
            vector(&f("position"), &g.position, d, false)?;
            for a in 0..d {
                let tol = 1e-9 * (self.domain.max[a] - self.domain.min[a]);
                if g.position[a] < self.domain.min[a] - tol || g.position[a] > self.domain.max[a] + tol {
                    return Err(Error::input(
                        f("position"),
                        format!(
                            "expected a point inside the domain [{:?}, {:?}], got {:?}",
                            self.domain.min, self.domain.max, g.position
                        ),
                    ));
                }
            }
            if let Some(t) = g.interval {
                positive(&f("interval"), t)?;

                let first = self.gauge_interval();
                if t != first {
                    return Err(Error::input(
                        f("interval"),
                        format!("all gauges share one sampling clock (gauges.csv has one time column); expected {first}, as the first gauge that states one, or no interval"),
                    ));
                }
            }
            match (g.kind, g.dry_fraction) {
                (GaugeKind::Point, Some(t)) if !(t.is_finite() && t > 0.0 && t < 1.0) => {
                    return Err(Error::input(f("dry_fraction"), format!("expected a number in (0, 1), got {t}")));
                }
                (GaugeKind::Elevation, Some(_)) => {
                    return Err(Error::input(
                        f("dry_fraction"),
                        "only for kind = \"point\"; an elevation gauge finds the surface where the fluid fills half the kernel support",
                    ));
                }
                _ => {}
            }
            if g.kind == GaugeKind::Elevation && self.up_axis().is_none() {
                return Err(Error::input(
                    f("kind"),
                    "an elevation gauge needs gravity along one axis (or none), to know which way is up",
                ));
            }
        }
        if let Some(first) = self.gauges.first() {
            let t = self.gauge_interval();
            if self.time.t_end / t > MAX_GAUGE_SAMPLES {
                let field = match self.gauges.iter().position(|g| g.interval.is_some()) {
                    Some(i) => format!("gauge.{i}.interval"),
                    None => "time.output_interval".to_string(),
                };
                return Err(Error::input(
                    field,
                    format!(
                        "the gauges (first: {}) would take {:.3e} samples to time.t_end; expected an interval of at least t_end / {MAX_GAUGE_SAMPLES:e} = {:e} s, got {t:e}",
                        first.name,
                        self.time.t_end / t,
                        self.time.t_end / MAX_GAUGE_SAMPLES
                    ),
                ));
            }
        }
        Ok(())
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

fn positive(field: &str, v: f64) -> Result<()> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(Error::input(field, format!("expected a positive finite number, got {v}")))
    }
}

fn non_negative(field: &str, v: f64) -> Result<()> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(Error::input(field, format!("expected a finite number >= 0, got {v}")))
    }
}

fn vector(field: &str, v: &[f64], dim: usize, may_be_empty: bool) -> Result<()> {
    if v.is_empty() && may_be_empty {
        return Ok(());
    }
    if v.len() != dim {
        return Err(Error::input(field, format!("expected {dim} components (dim = {dim}), got {}", v.len())));
    }
    if let Some(x) = v.iter().find(|x| !x.is_finite()) {
        return Err(Error::input(field, format!("expected finite numbers, got {x}")));
    }
    Ok(())
}
