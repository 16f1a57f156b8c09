//! `Simulation<D>`: the state of one run and the step, in the order data flows through it:
//!
//! ```text
//! gauges due in this step sampled at t
//!   → kick ½Δt (v, ρ) → drift Δt (x, with XSPH and shifting; reflected at symmetry planes,
//!     wrapped on periodic axes) → predict v, ρ at t+Δt
//!   → probe crossings → nozzles release, outflow removes
//!   → evaluate: mirror images added → grid rebuild + reorder → EOS → walls → viscosity
//!     → pair force pass → shifting → surface tension → mirror images removed
//!   → kick ½Δt → guards (finite, in the domain, pairing) → gauges sampled at t+Δt
//!   → next Δt from all active limits → guard on Δt
//! ```
//!
//! The integrator is kick-drift-kick leapfrog with one rate evaluation per step; the
//! velocity-dependent terms (viscosity, artificial viscosity, XSPH, continuity) are evaluated
//! at the predicted velocity v_{n+½} + ½Δt a_n and density, whose O(Δt²) error enters only
//! through a half kick, so the scheme stays second order (Springel 2005 uses the same
//! prediction for viscous forces).

use crate::builder;
use crate::disorder::{self, Disorder};
use crate::ejection::{Ejection, EjectionReport};
use crate::error::{Error, Result};
use crate::gauges::Gauges;
use crate::grid::{Grid, GridSpec};
use crate::kernel::{CubicSpline, Kernel, KernelKind, WendlandC2};
use crate::math::Vector;
use crate::model::Model;
use crate::pairs;
use crate::particles::{Kind, Particles, PermuteScratch};
use crate::physics;
use crate::scene::Scene;
use crate::sources::{MassBalance, Sources};
use crate::surface_tension;
use crate::symmetry::{Ghosts, Planes};
use crate::terms::{dispatch_terms, PairConstants, TermSet};
use rayon::prelude::*;
use serde::Serialize;

/// Particles per rayon task in the integrator loops.
const CHUNK: usize = 1024;

/// Global measures of the state.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Diagnostics {
    pub time: f64,
    pub n_steps: u64,
    pub dt: f64,
    pub n_fluid: usize,
    pub n_wall: usize,
    /// Σ ½ m |v|² over fluid particles (J, or J/m in 2-D).
    pub kinetic_energy: f64,
    /// Σ m v over fluid particles.
    pub momentum: Vec<f64>,
    /// max |ρ/ρ0 − 1| over fluid particles.
    pub max_density_deviation: f64,
    /// max |v| over fluid particles.
    pub max_speed: f64,
    /// Nozzle buffer particles.
    pub n_inlet: usize,
    /// Σ m over fluid particles.
    pub mass_held: f64,
    /// Fluid mass in (nozzles) and out (outflow), with particle counts.
    pub mass_balance: MassBalance,
    /// How close fluid particles have come to each other (`disorder.rs`).
    #[serde(flatten)]
    pub disorder: Disorder,
    /// The largest speed over the run and the particles ejected (`ejection.rs`).
    #[serde(flatten)]
    pub ejection: EjectionReport,
    /// Copies of the simulated part that make the full flow (2^planes with symmetry planes,
    /// else 1). The sums above (energy, momentum, masses and their particle counts) are the full
    /// flow's; the particle counts n_fluid, n_wall, n_inlet are those simulated.
    pub symmetry_copies: f64,
}

pub struct Simulation<const D: usize> {
    pub scene: Scene,
    pub model: Model,
    pub particles: Particles<D>,
    pub grid: Grid<D>,
    pub spec: GridSpec<D>,
    pub time: f64,
    pub dt: f64,
    pub n_steps: u64,
    pub sources: Sources<D>,
    /// Gauges and their samples so far.
    pub gauges: Gauges,
    /// Symmetry planes, and the mirror images of the evaluation in progress.
    pub planes: Planes<D>,
    /// The largest fluid speed over the run and the particles thrown faster than the flow.
    pub ejection: Ejection,
    ghosts: Ghosts<D>,
    /// Probe radius of each particle before the drift (probe scenes only).
    r0: Vec<f64>,
    scratch: PermuteScratch<D>,
}

/// One rate evaluation with kernel `K` and the pair terms `T` (see [`dispatch_terms!`]).
/// Mirror images (`ghosts`) copy their source's state after each pass that gathers it.
fn evaluate_with<K: Kernel, T: TermSet, const D: usize>(
    model: &Model,
    grid: &Grid<D>,
    p: &mut Particles<D>,
    ghosts: &Ghosts<D>,
) {
    let kernel = K::new(model.h, D);
    physics::count_fluid_before(p);
    physics::equation_of_state(model, p);
    if p.kind.contains(&Kind::Wall) {
        physics::wall_pass(model, kernel, grid, p);
        ghosts.sync(&mut [&mut p.p, &mut p.rho_eval, &mut p.rho], &mut [&mut p.v_visc]);
    }
    physics::pressure_over_density2(p);
    physics::artificial_stress_factors(model, p);
    physics::shear_rate_pass(model, kernel, grid, p);
    ghosts.sync(&mut [&mut p.eta], &mut []);
    let c = PairConstants::<D>::new(model);
    // The outputs are moved out for the pass so it can read the rest of `p` while writing them.
    let (mut a, mut drho) = (std::mem::take(&mut p.a), std::mem::take(&mut p.drho));
    let mut drift = std::mem::take(&mut p.drift);
    pairs::force_pass_pairs::<K, T, D>(&c, kernel, grid, p, &mut a, &mut drho, &mut drift);
    if let Some(s) = &model.shifting {
        physics::shifting_pass(s, kernel, grid, p, &mut a, &mut drho, &mut drift);
    }
    if let Some(st) = &model.surface_tension {
        surface_tension::surface_tension_pass(st, kernel, model.h, grid, p, &mut a, ghosts);
    }
    (p.a, p.drho, p.drift) = (a, drho, drift);
}

impl<const D: usize> Simulation<D> {
    /// Build the particles of a validated scene and evaluate the initial rates.
    pub fn new(scene: Scene) -> Result<Self> {
        Self::with_particles(scene, &builder::Added::default())
    }

    /// [`Simulation::new`] with particles from arrays added to the scene's own (see
    /// [`builder::Added`]); two particles at one position are refused.
    pub fn with_particles(scene: Scene, added: &builder::Added<D>) -> Result<Self> {
        if scene.dim != D {
            return Err(Error::input("dim", format!("expected {D}, got {}", scene.dim)));
        }
        let model = Model::from_scene(&scene);
        let est = builder::estimate_particles(&scene);
        let limit = crate::memory_limit_particles(D);
        if est > limit {
            return Err(Error::input(
                "dx",
                if est.is_finite() {
                    format!(
                        "the scene needs about {est:.3e} particles ({:.1} GiB), more than this machine's memory allows ({limit:.3e}); use a larger dx{}",
                        est * crate::BYTES_PER_PARTICLE_ESTIMATE as f64 / (1u64 << 30) as f64,
                        if scene.nozzles.is_empty() { "" } else { ", a shorter time.t_end or an [outflow] region" }
                    )
                } else {
                    format!("the scene needs more particles than can be counted (over 1e308 particles, beyond any GiB figure), more than this machine's memory allows ({limit:.3e}); use a larger dx or smaller blocks")
                },
            ));
        }
        let mut particles = builder::build::<D>(&scene, &model.eos, !added.fluid_positions.is_empty())?;
        if !added.is_empty() {
            added.append_to(&scene, &model.eos, &mut particles)?;
        }
        builder::clip_to_symmetry(&scene, &mut particles)?;
        let sources = Sources::build(&scene, &mut particles)?;
        let mut sim = Self::assemble(scene, model, particles, sources);
        if !added.is_empty() {
            let d = disorder::measure_unsorted(
                &sim.spec,
                &sim.particles.x,
                &sim.particles.kind,
                &sim.particles.volumes(),
                sim.scene.dx,
            )?;
            if d.min_pair_distance_over_dx == 0.0 {
                return Err(Error::input(
                    if added.fluid_positions.is_empty() { "walls.positions" } else { "fluid.positions" },
                    "expected distinct positions; two fluid particles, or a fluid and a wall particle, are at the same position (the scene's blocks and walls included)",
                ));
            }
        }
        sim.check_domain()?;
        sim.evaluate()?;
        sim.check_finite()?;
        sim.dt = sim.next_dt();
        sim.check_dt()?;
        sim.check_gauges()?;
        sim.ejection.record(&sim.particles, sim.time);
        Ok(sim)
    }

    /// A simulation at t = 0 around given particles and sources; nothing is evaluated (the
    /// caller evaluates, or restores rates and the clock from a checkpoint).
    pub(crate) fn assemble(scene: Scene, model: Model, particles: Particles<D>, sources: Sources<D>) -> Self {
        let mut lo = [0.0; D];
        let mut hi = [0.0; D];
        let mut periodic = [false; D];
        for a in 0..D {
            lo[a] = scene.domain.min[a];
            hi[a] = scene.domain.max[a];
            periodic[a] = scene.periodic(a);
        }
        let spec = GridSpec { support: 2.0 * model.h, periodic, lo, hi };
        let gauges = Gauges::new(&scene);
        let planes = Planes::from_scene(&scene);
        let ejection = Ejection::new(model.eos.c0 / scene.eos.p0_factor.sqrt());
        Simulation {
            scene,
            model,
            particles,
            grid: Grid::new(),
            spec,
            time: 0.0,
            dt: 0.0,
            n_steps: 0,
            sources,
            gauges,
            ejection,
            ghosts: Ghosts::new(planes.clone()),
            planes,
            r0: Vec::new(),
            scratch: PermuteScratch::default(),
        }
    }

    /// Load a built-in scene or file with `--set` overrides and build it.
    pub fn from_scene(name_or_path: &str, overrides: &[(String, String)]) -> Result<Self> {
        Self::new(Scene::load(name_or_path, overrides)?)
    }

    pub fn n_particles(&self) -> usize {
        self.particles.len()
    }

    /// Rebuild the grid, reorder, and evaluate a, dρ/dt and the drift at (x, v_eval, ρ_eval).
    /// With symmetry planes the grid is built with the mirror images, which are removed at the
    /// end: the grid then no longer indexes the particles (see [`Simulation::grid_is_current`]).
    pub fn evaluate(&mut self) -> Result<()> {
        let n_real = self.particles.len();
        self.ghosts.append(&mut self.particles, self.spec.support);
        if let Err(e) = self.grid.rebuild_with_images(&self.spec, &self.particles.x, n_real) {
            self.ghosts.discard_unsorted(&mut self.particles);
            return Err(e);
        }
        self.particles.apply_permutation(&self.grid.perm, &mut self.scratch);
        self.ghosts.locate(&self.grid.perm);
        let (p, g) = (&mut self.particles, &self.ghosts);
        match self.model.kernel {
            KernelKind::Cubic => {
                dispatch_terms!(CubicSpline, self.model, evaluate_with, &self.model, &self.grid, p, g)
            }
            KernelKind::Wendland2 => {
                dispatch_terms!(WendlandC2, self.model, evaluate_with, &self.model, &self.grid, p, g)
            }
        }
        self.ghosts.remove(&mut self.particles);
        Ok(())
    }

    /// Whether `grid` indexes the particles as they are (false with symmetry planes, whose
    /// mirror images were in the grid).
    pub fn grid_is_current(&self) -> bool {
        self.planes.is_empty()
    }

    /// Δt = min(C_cfl h/(c_max + max|v|), C_f sqrt(h/max|a|), C_ν ρ0 h²/η_max), with the
    /// capillary limit 0.25 sqrt(ρ0 h³/(2πσ)) when surface tension is on.
    pub fn next_dt(&self) -> f64 {
        let p = &self.particles;
        // Maxima are exact whatever the reduction order, so this stays deterministic.
        let (vmax2, amax2, rhomax) = (0..p.len())
            .into_par_iter()
            .map(|i| match p.kind[i] {
                Kind::Fluid => (p.v[i].norm_squared(), p.a[i].norm_squared(), p.rho[i]),
                Kind::Inlet => (p.v[i].norm_squared(), 0.0, 0.0),
                _ => (0.0, 0.0, 0.0),
            })
            .reduce(|| (0.0f64, 0.0f64, 0.0f64), |x, y| (x.0.max(y.0), x.1.max(y.1), x.2.max(y.2)));
        let m = &self.model;
        let cmax = m.eos.sound_speed(rhomax.max(m.eos.rho0));
        let mut dt = m.cfl * m.h / (cmax + vmax2.sqrt());
        if amax2 > 0.0 {
            dt = dt.min(m.force_factor * (m.h / amax2.sqrt()).sqrt());
        }
        dt.min(self.fixed_dt_limit())
    }

    /// The limits that do not depend on the state: viscous, C_ν ρ0 h²/(η_max × the operator's
    /// stiffness), and capillary, 0.25 sqrt(ρ0 h³/(2πσ)); infinite when neither term is on.
    fn fixed_dt_limit(&self) -> f64 {
        let m = &self.model;
        let mut dt = f64::INFINITY;
        let eta = m.eta_max() * m.viscous_form.stiffness();
        if eta > 0.0 {
            dt = dt.min(m.viscous_factor * m.eos.rho0 * m.h * m.h / eta);
        }
        if let Some(st) = &m.surface_tension {
            dt = dt.min(surface_tension::capillary_dt(m.eos.rho0, m.h, st.sigma));
        }
        dt
    }

    /// Advance one step of the current Δt (or less, to land on `t_stop`).
    pub fn step(&mut self) -> Result<()> {
        self.step_to(f64::INFINITY)
    }

    /// Advance one step of the current Δt, shortened if needed so time does not pass `t_stop`.
    ///
    /// The step runs as one job on a rayon worker thread: its few dozen parallel loops then
    /// start from inside the pool instead of each being handed over from the calling thread,
    /// which cost about 2 ms a step in thread wake-ups (a 10k-particle step takes 6 ms).
    pub fn step_to(&mut self, t_stop: f64) -> Result<()> {
        if rayon::current_thread_index().is_some() {
            self.step_to_in_pool(t_stop)
        } else {
            rayon::scope(|_| self.step_to_in_pool(t_stop))
        }
    }

    fn step_to_in_pool(&mut self, t_stop: f64) -> Result<()> {
        let mut dt = self.dt;
        if self.time + dt > t_stop {
            dt = (t_stop - self.time).max(0.0);
        }
        let half = 0.5 * dt;
        let spec = self.spec.clone();
        let t_new = self.time + dt;
        // Gauges that fall in this step are interpolated between its two ends.
        let t_old = self.time;
        let gauges_due = self.gauges.due(t_new);
        let gauges_before = (gauges_due && self.gauges.needs_start()).then(|| self.gauge_values());
        let probes = self.sources.has_probes();
        if probes {
            let (src, p) = (&self.sources, &self.particles);
            self.r0.clear();
            self.r0.par_extend(p.x.par_iter().map(|x| src.probe_radius_of(x)));
        }
        {
            // Kick ½Δt, drift Δt (with XSPH and shifting), predict v and ρ at t + Δt; walls and
            // buffers move at their prescribed velocity.
            let p = &mut self.particles;
            let planes = &self.planes;
            let (a, drho, drift, kind) = (&p.a, &p.drho, &p.drift, &p.kind);
            p.x.par_chunks_mut(CHUNK)
                .zip(p.v.par_chunks_mut(CHUNK))
                .zip(p.v_eval.par_chunks_mut(CHUNK))
                .zip(p.rho.par_chunks_mut(CHUNK))
                .zip(p.rho_eval.par_chunks_mut(CHUNK))
                .enumerate()
                .for_each(|(c, ((((x, v), ve), rho), rhoe))| {
                    for k in 0..x.len() {
                        let i = c * CHUNK + k;
                        if kind[i] == Kind::Fluid {
                            v[k] += a[i] * half;
                            rho[k] += drho[i] * half;
                            x[k] += (v[k] + drift[i]) * dt;
                            ve[k] = v[k] + a[i] * half;
                            rhoe[k] = rho[k] + drho[i] * half;
                            planes.reflect(&mut x[k], &mut [&mut v[k], &mut ve[k]]);
                        } else {
                            x[k] += v[k] * dt;
                            ve[k] = v[k];
                        }
                        Grid::wrap(&spec, &mut x[k]);
                    }
                });
        }
        let p = &mut self.particles;
        let src = &mut self.sources;
        if probes {
            for i in 0..p.len() {
                if p.kind[i] == Kind::Fluid {
                    src.observe(p, i, self.r0[i], t_new);
                }
            }
        }
        if src.is_active() {
            src.update(p);
        }
        self.evaluate()?;
        // The closing half kick. The pressure the evaluation used was that of the predicted
        // density; the state at t + Δt carries the pressure of its own density, so that
        // `pressure`, the frames and the gauges agree (the next evaluation recomputes it anyway).
        let p = &mut self.particles;
        let eos = self.model.eos;
        let (a, drho, kind) = (&p.a, &p.drho, &p.kind);
        p.v.par_iter_mut().zip(p.rho.par_iter_mut()).zip(p.p.par_iter_mut()).enumerate().for_each(
            |(i, ((v, rho), pressure))| {
                if kind[i] == Kind::Fluid {
                    *v += a[i] * half;
                    *rho += drho[i] * half;
                    *pressure = eos.pressure(*rho);
                }
            },
        );
        self.time += dt;
        self.n_steps += 1;
        self.check_finite()?;
        self.ejection.record(&self.particles, self.time);
        self.check_domain()?;
        self.check_disorder()?;
        if gauges_due {
            let after = self.gauge_values();
            self.gauges.record(t_old, gauges_before.as_deref(), self.time, &after)?;
        }
        self.dt = self.next_dt();
        self.check_dt()
    }

    /// The gauges' values on the current state (see [`Gauges::evaluate`]).
    pub fn gauge_values(&self) -> Vec<f64> {
        self.gauges.evaluate(&self.model, &self.periods(), &self.planes, &self.particles)
    }

    /// The gauges' checks against the particles and the first Δt (see [`Gauges::check`]).
    fn check_gauges(&self) -> Result<()> {
        let (s, p) = (&self.scene, &self.particles);
        self.gauges.check(&self.model, &self.periods(), &self.planes, p, s.dx, s.time.t_end, self.dt)
    }

    /// Each axis's period, None where it is not periodic.
    fn periods(&self) -> [Option<f64>; D] {
        std::array::from_fn(|a| self.spec.periodic[a].then(|| self.spec.hi[a] - self.spec.lo[a]))
    }

    /// guards.min_pair_fraction, when set: the fraction of fluid particles that are paired
    /// (`disorder::Disorder::close_pair_fraction`).
    fn check_disorder(&self) -> Result<()> {
        let Some(limit) = self.scene.guards.min_pair_fraction else { return Ok(()) };
        // Right after a step the simulation's grid is that of the current positions, unless
        // mirror images were in it.
        let d = if self.grid_is_current() {
            disorder::measure(
                &self.particles.x,
                &self.particles.kind,
                &self.particles.volumes(),
                &self.grid,
                self.scene.dx,
            )
        } else {
            self.disorder()
        };
        if d.close_pair_fraction <= limit {
            return Ok(());
        }
        Err(Error::numerical(format!(
            "step {}, t = {:.6e} s: {:.1} % of the fluid particles have a neighbour closer than {} of their local spacing (the distance to their nearest neighbour on the far side; the closest pair {:.3} dx apart), above guards.min_pair_fraction = {limit}: the particles are pairing up (tensile instability)",
            self.n_steps,
            self.time,
            100.0 * d.close_pair_fraction,
            disorder::CLOSE_PAIR,
            d.min_pair_distance_over_dx
        )))
    }

    /// The time step must stay positive and finite (a collapse to zero would never end a run).
    fn check_dt(&self) -> Result<()> {
        let floor = self.dt_floor();
        if self.dt.is_finite() && self.dt > 0.0 && self.dt >= floor {
            return Ok(());
        }
        let p = &self.particles;
        let worst = (0..p.len())
            .filter(|&i| p.kind[i] == Kind::Fluid)
            .max_by(|&i, &j| {
                let rate = |k: usize| p.a[k].norm() + p.v[k].norm() / self.model.h;
                rate(i).total_cmp(&rate(j))
            })
            .unwrap_or(0);
        Err(self.fault(
            worst,
            &format!(
                "has acceleration {:.3e} m/s² and speed {:.3e} m/s: the time step collapsed to {:.3e} s, below the floor {:.3e} s (guards.min_dt_fraction = {})",
                p.a[worst].norm(),
                p.v[worst].norm(),
                self.dt,
                floor,
                self.scene.guards.min_dt_fraction
            ),
        ))
    }

    /// guards.min_dt_fraction of the state-independent limits: the acoustic one at rest,
    /// cfl·h/c0, the viscous one at the largest viscosity the model allows, and the capillary one.
    pub fn dt_floor(&self) -> f64 {
        let m = &self.model;
        let dt = (m.cfl * m.h / m.eos.c0).min(self.fixed_dt_limit());
        self.scene.guards.min_dt_fraction * dt
    }

    /// Step until `t_end` or `max_steps`, calling `keep_going` after each step (false stops).
    pub fn run_until(
        &mut self,
        t_end: f64,
        max_steps: Option<u64>,
        mut keep_going: impl FnMut(&Self) -> bool,
    ) -> Result<()> {
        let start = self.n_steps;
        while self.time < t_end * (1.0 - 1e-12) {
            if max_steps.is_some_and(|m| self.n_steps - start >= m) {
                break;
            }
            self.step_to(t_end)?;
            if !keep_going(self) {
                break;
            }
        }
        Ok(())
    }

    fn fault(&self, i: usize, what: &str) -> Error {
        Error::numerical(format!(
            "step {}, t = {:.6e} s: particle {} ({}) {what}",
            self.n_steps,
            self.time,
            self.particles.id[i],
            self.particles.kind[i].name()
        ))
    }

    /// A cheap parallel test of every particle; the sequential scan that names the first
    /// offender only runs when something is wrong.
    /// Non-finite values anywhere, and fluid density outside guards.density_band around ρ0.
    fn check_finite(&self) -> Result<()> {
        let p = &self.particles;
        let rho0 = self.model.eos.rho0;
        let band = self.scene.guards.density_band;
        let (lo, hi) = ((1.0 - band) * rho0, (1.0 + band) * rho0);
        let in_band = |i: usize| p.kind[i] != Kind::Fluid || (p.rho[i] >= lo && p.rho[i] <= hi);
        let ok = (0..p.len()).into_par_iter().all(|i| {
            p.x[i].iter().chain(p.v[i].iter()).chain(p.a[i].iter()).all(|v| v.is_finite())
                && p.rho[i].is_finite()
                && p.rho[i] > 0.0
                && in_band(i)
        });
        if ok {
            return Ok(());
        }
        for i in 0..p.len() {
            if !p.x[i].iter().all(|v| v.is_finite()) {
                return Err(self.fault(i, "has a non-finite position"));
            }
            if !p.v[i].iter().all(|v| v.is_finite()) || !p.a[i].iter().all(|v| v.is_finite()) {
                return Err(self.fault(i, "has a non-finite velocity or acceleration"));
            }
            if !(p.rho[i].is_finite() && p.rho[i] > 0.0) {
                return Err(self.fault(i, &format!("has density {}", p.rho[i])));
            }
            if !in_band(i) {
                return Err(self.fault(
                    i,
                    &format!(
                        "has density {:.6e} kg/m³ (ρ/ρ0 − 1 = {:+.3}), outside guards.density_band = {band} around ρ0 = {rho0}",
                        p.rho[i],
                        p.rho[i] / rho0 - 1.0
                    ),
                ));
            }
        }
        Ok(())
    }

    fn check_domain(&self) -> Result<()> {
        let p = &self.particles;
        let spec = &self.spec;
        let inside = (0..p.len()).into_par_iter().all(|i| {
            p.kind[i] != Kind::Fluid
                || (0..D).all(|a| spec.periodic[a] || (p.x[i][a] >= spec.lo[a] && p.x[i][a] <= spec.hi[a]))
        });
        if inside {
            return Ok(());
        }
        for i in 0..p.len() {
            if p.kind[i] != Kind::Fluid {
                continue;
            }
            for a in 0..D {
                if !self.spec.periodic[a] && (p.x[i][a] < self.spec.lo[a] || p.x[i][a] > self.spec.hi[a]) {
                    return Err(self.fault(
                        i,
                        &format!(
                            "left the domain on axis {a} at {:.6e} (domain [{}, {}])",
                            p.x[i][a], self.spec.lo[a], self.spec.hi[a]
                        ),
                    ));
                }
            }
        }
        Ok(())
    }

    /// Replace the fluid particles' positions (rows in the current order; wall and nozzle rows
    /// must be unchanged), then re-evaluate the rates. Refused, with the state left as it was:
    /// a wrong length, a non-finite value, a fluid particle outside the domain, a moved wall,
    /// two particles at one position.
    pub fn set_fluid_positions(&mut self, x: &[Vector<D>]) -> Result<()> {
        self.check_rows("positions", x.len())?;
        let p = &self.particles;
        for i in 0..p.len() {
            if !x[i].iter().all(|c| c.is_finite()) {
                return Err(Error::input(
                    "positions",
                    format!("expected finite values, got {:?} in row {i}", x[i].as_slice()),
                ));
            }
            if p.kind[i] != Kind::Fluid && x[i] != p.x[i] {
                return Err(Error::input(
                    "positions",
                    format!(
                        "row {i} is a {} particle, which cannot be moved; expected its position unchanged",
                        p.kind[i].name()
                    ),
                ));
            }
            for a in 0..D {
                if p.kind[i] == Kind::Fluid
                    && !self.spec.periodic[a]
                    && !(self.spec.lo[a]..=self.spec.hi[a]).contains(&x[i][a])
                {
                    return Err(Error::input(
                        "positions",
                        format!(
                            "row {i} is outside the domain on axis {a}: {:e} not in [{}, {}]",
                            x[i][a], self.spec.lo[a], self.spec.hi[a]
                        ),
                    ));
                }
            }
        }
        let mut wrapped = x.to_vec();
        for xi in &mut wrapped {
            Grid::wrap(&self.spec, xi);
        }
        let d = disorder::measure_unsorted(
            &self.spec,
            &wrapped,
            &self.particles.kind,
            &self.particles.volumes(),
            self.scene.dx,
        )?;
        if d.min_pair_distance_over_dx == 0.0 {
            return Err(Error::input("positions", "expected distinct positions; two fluid particles, or a fluid and a wall particle, are at the same position"));
        }
        self.particles.x = wrapped;
        self.re_evaluate()
    }

    /// Replace the fluid particles' velocities (wall and nozzle rows are ignored: they keep
    /// their own), then re-evaluate the rates.
    pub fn set_fluid_velocities(&mut self, v: &[Vector<D>]) -> Result<()> {
        self.check_rows("velocities", v.len())?;
        if let Some(i) = v.iter().position(|vi| !vi.iter().all(|c| c.is_finite())) {
            return Err(Error::input(
                "velocities",
                format!("expected finite values, got {:?} in row {i}", v[i].as_slice()),
            ));
        }
        let p = &mut self.particles;
        for i in 0..p.len() {
            if p.kind[i] == Kind::Fluid {
                p.v[i] = v[i];
            }
        }
        self.re_evaluate()
    }

    /// Replace the fluid particles' densities (wall and nozzle rows are ignored); the pressure
    /// follows from the equation of state. Each must be positive and within guards.density_band.
    /// Each particle keeps its volume m/ρ, so its mass becomes ρ·V (as a particle built with
    /// that density has); the mass balance's initial mass follows.
    pub fn set_fluid_density(&mut self, rho: &[f64]) -> Result<()> {
        self.check_rows("density", rho.len())?;
        self.apply_fluid_density("density", rho)
    }

    /// Replace the fluid particles' pressures (wall and nozzle rows are ignored) through the
    /// inverse equation of state: the density is set (with the mass, as by
    /// [`Simulation::set_fluid_density`]), and the pressure is the EOS's of it.
    pub fn set_fluid_pressure(&mut self, pressure: &[f64]) -> Result<()> {
        self.check_rows("pressure", pressure.len())?;
        let rho = builder::densities_from_pressures("pressure", pressure, &self.model.eos)?;
        self.apply_fluid_density("pressure", &rho)
    }

    /// Check the fluid rows of `rho` (errors name `field`), set them, re-evaluate.
    fn apply_fluid_density(&mut self, field: &str, rho: &[f64]) -> Result<()> {
        let kind = &self.particles.kind;
        builder::check_densities(field, rho, &self.model.eos, self.scene.guards.density_band, |i| {
            kind[i] == Kind::Fluid
        })?;
        let p = &mut self.particles;
        let mut added = 0.0;
        for i in 0..p.len() {
            if p.kind[i] == Kind::Fluid {
                let m = rho[i] * (p.m[i] / p.rho[i]);
                added += m - p.m[i];
                p.m[i] = m;
                p.rho[i] = rho[i];
            }
        }
        self.sources.balance.initial += added;
        self.re_evaluate()
    }

    fn check_rows(&self, field: &str, n: usize) -> Result<()> {
        if n != self.n_particles() {
            return Err(Error::input(
                field,
                format!("expected {} rows (one per particle), got {n}", self.n_particles()),
            ));
        }
        Ok(())
    }

    /// After the state was set from outside: the rates, the guards and Δt again, evaluated at
    /// the state as it is now (not at the last step's prediction).
    fn re_evaluate(&mut self) -> Result<()> {
        let p = &mut self.particles;
        for i in 0..p.len() {
            if p.kind[i] == Kind::Fluid {
                p.v_eval[i] = p.v[i];
                p.rho_eval[i] = p.rho[i];
            }
        }
        self.evaluate()?;
        self.check_finite()?;
        self.dt = self.next_dt();
        self.check_dt()
    }

    pub fn diagnostics(&self) -> Diagnostics {
        let p = &self.particles;
        let (mut ke, mut mom, mut dev, mut vmax) = (0.0, Vector::<D>::zeros(), 0.0f64, 0.0f64);
        let (mut nf, mut ni, mut held) = (0, 0, 0.0);
        for i in 0..p.len() {
            if p.kind[i] == Kind::Inlet {
                ni += 1;
            }
            if p.kind[i] == Kind::Fluid {
                nf += 1;
                held += p.m[i];
                ke += 0.5 * p.m[i] * p.v[i].norm_squared();
                mom += p.v[i] * p.m[i];
                dev = dev.max((p.rho[i] / self.model.eos.rho0 - 1.0).abs());
                vmax = vmax.max(p.v[i].norm());
            }
        }
        // The mirror images add their share; their momentum normal to a plane cancels.
        let copies = self.planes.copies();
        for pl in &self.planes.planes {
            mom[pl.axis] = 0.0;
        }
        let mut balance = self.sources.balance.clone();
        if copies > 1.0 {
            let n = copies as u64;
            balance.initial *= copies;
            balance.mass_in *= copies;
            balance.mass_out *= copies;
            balance.particles_initial *= n;
            balance.particles_in *= n;
            balance.particles_out *= n;
        }
        Diagnostics {
            time: self.time,
            n_steps: self.n_steps,
            dt: self.dt,
            n_fluid: nf,
            n_wall: p.len() - nf - ni,
            kinetic_energy: ke * copies,
            momentum: mom.iter().map(|m| m * copies).collect(),
            max_density_deviation: dev,
            max_speed: vmax,
            n_inlet: ni,
            mass_held: held * copies,
            mass_balance: balance,
            disorder: self.disorder(),
            ejection: self.ejection.report(),
            symmetry_copies: copies,
        }
    }

    /// The disorder of the fluid now (on a grid of its own: the state may have been restored
    /// from a checkpoint since the last step built the simulation's).
    pub fn disorder(&self) -> Disorder {
        let p = &self.particles;
        disorder::measure_unsorted(&self.spec, &p.x, &p.kind, &p.volumes(), self.scene.dx)
            .unwrap_or(Disorder { min_pair_distance_over_dx: f64::NAN, close_pair_fraction: f64::NAN })
    }
}
