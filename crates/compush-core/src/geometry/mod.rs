//! Layer 1, geometry of the plane: vectors, shapes, grids of cells, poses, cubature.
//!
//! The lowest layer: it uses no other.
//!
//! - `shape`: [`Vec2`], [`Polygon`] and [`Shape`] with their moments and boundary queries.
//! - `grid`: the shape cut into [`Cell`]s ([`support_grid`]), [`max_entropy_weights`] over them
//!   and [`convex_hull`].
//! - `pose`: [`CentroidPose`], where the payload's frame origin stands in the world.
//! - `cubature`: moment-matching compression of a measure to a few of its points (the
//!   `cubature` friction tier's rule).
//! - `cpu`: whether this CPU runs the crate's AVX2 kernels (one check for every layer).
//!
//! Spec types hold positions as `[f64; 2]` and shapes as data; this layer sits below the spec
//! so that the spec can build a [`Shape`] and name a [`GeometryError`].

mod cpu;
pub(crate) mod cubature;
mod grid;
mod pose;
mod shape;

pub(crate) use cpu::avx2_enabled;
pub use grid::{convex_hull, max_entropy_weights, support_grid, Cell, MaxEntropyCells};
pub use pose::CentroidPose;
pub use shape::{GeometryError, Polygon, Shape, Vec2, MAX_POLYGON_VERTICES};
