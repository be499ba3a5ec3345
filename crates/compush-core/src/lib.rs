//! Push physics and the CoM-search task of the ComPush benchmark.
pub mod geometry;
pub mod perturbation;
pub mod sensing;
