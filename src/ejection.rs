//! Numerical ejection: fluid particles moving faster than the flow's own speeds allow.
//!
//! A weakly compressible scene is sized for a largest speed v_ref: its EOS has
//! P0 = p0_factor ρ0 v_ref²/γ, so c0 = √p0_factor · v_ref (the jet speed for the jets, the speed
//! behind `eos.c0` otherwise: c0/√10 by default). Nothing in a physical solution outruns it by
//! much (a sheet fed by jets at V holds speeds up to V; Bernoulli bounds a dam break's front),
//! and past it the density error of the weakly compressible model is no longer small. A particle
//! faster than [`EJECTION_FACTOR`] · v_ref has been thrown by a numerical force. The record
//! keeps, over the whole run, the largest fluid speed and every particle (by id) that has
//! once passed the threshold.

use crate::math::Vector;
use crate::particles::{Kind, Particles, GHOST};
use rayon::prelude::*;
use serde::Serialize;
use std::collections::BTreeSet;

/// A particle faster than this multiple of the reference speed is ejected.
pub const EJECTION_FACTOR: f64 = 1.5;

/// The ejection record of a run so far.
#[derive(Clone, Debug, PartialEq)]
pub struct Ejection {
    /// v_ref = c0/√p0_factor (m/s).
    pub reference_speed: f64,
    /// Largest fluid speed seen at the end of any step (or at the start), its time and id.
    pub max_speed: f64,
    pub max_speed_time: f64,
    pub max_speed_id: u64,
    /// Ids of the particles that have been faster than EJECTION_FACTOR · v_ref.
    pub ejected: BTreeSet<u64>,
    /// When the first of them was (NaN while there is none).
    pub first_time: f64,
}

/// The record as the diagnostics report it.
#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
pub struct EjectionReport {
    /// v_ref (m/s): the speed the EOS was sized for.
    pub reference_speed: f64,
    /// EJECTION_FACTOR · v_ref (m/s).
    pub ejection_threshold: f64,
    /// Largest fluid speed over the run so far (m/s), over v_ref, and when (s).
    pub max_speed_over_run: f64,
    pub max_speed_over_run_ratio: f64,
    pub max_speed_over_run_time: f64,
    /// Distinct fluid particles that have been faster than the threshold, and when the first
    /// was (s; null while there is none).
    pub ejected_particles: usize,
    pub first_ejection_time: Option<f64>,
}

impl Ejection {
    pub fn new(reference_speed: f64) -> Self {
        Ejection {
            reference_speed,
            max_speed: 0.0,
            max_speed_time: 0.0,
            max_speed_id: 0,
            ejected: BTreeSet::new(),
            first_time: f64::NAN,
        }
    }

    pub fn threshold(&self) -> f64 {
        EJECTION_FACTOR * self.reference_speed
    }

    /// Take in the fluid speeds of the state at `time` (mirror images left out).
    pub fn record<const D: usize>(&mut self, p: &Particles<D>, time: f64) {
        let limit2 = self.threshold() * self.threshold();
        let fluid = |i: usize| p.kind[i] == Kind::Fluid && p.flags[i] & GHOST == 0;
        let speed2 = |v: &Vector<D>| v.norm_squared();
        let (best2, best_i) = (0..p.len())
            .into_par_iter()
            .with_min_len(4096)
            .filter(|&i| fluid(i))
            .map(|i| (speed2(&p.v[i]), i))
            .reduce(|| (-1.0, usize::MAX), |a, b| if b.0 > a.0 || (b.0 == a.0 && b.1 < a.1) { b } else { a });
        if best_i != usize::MAX && best2.sqrt() > self.max_speed {
            self.max_speed = best2.sqrt();
            self.max_speed_time = time;
            self.max_speed_id = p.id[best_i];
        }
        if best2 > limit2 {
            let fast: Vec<u64> =
                (0..p.len()).filter(|&i| fluid(i) && speed2(&p.v[i]) > limit2).map(|i| p.id[i]).collect();
            if self.ejected.is_empty() {
                self.first_time = time;
            }
            self.ejected.extend(fast);
        }
    }

    pub fn report(&self) -> EjectionReport {
        EjectionReport {
            reference_speed: self.reference_speed,
            ejection_threshold: self.threshold(),
            max_speed_over_run: self.max_speed,
            max_speed_over_run_ratio: self.max_speed / self.reference_speed,
            max_speed_over_run_time: self.max_speed_time,
            ejected_particles: self.ejected.len(),
            first_ejection_time: (!self.ejected.is_empty()).then_some(self.first_time),
        }
    }
}
