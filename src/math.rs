//! The crate's vector type: a D-component f64 column vector (nalgebra), for positions,
//! velocities and accelerations alike.

/// A vector of D f64 components.
pub type Vector<const D: usize> = nalgebra::SVector<f64, D>;
