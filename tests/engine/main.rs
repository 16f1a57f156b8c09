//! The Rust integration tests, one crate (one binary to link instead of one per file).

mod bad_input;
mod checkpoint;
mod conservation;
mod determinism;
mod diffusion;
mod disorder;
mod ejection;
mod eos;
mod fuzz_scenes;
mod gauges;
mod guards;
mod hydrostatic;
mod initial_state;
mod kernels;
mod lattice;
mod layout;
mod neighbors;
mod pairs;
mod run;
mod scene_reference;
mod shifting;
mod show;
mod surface_tension;
mod symmetry;
mod viscosity;
mod walls;
