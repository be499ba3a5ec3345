//! Layer 3, floor friction on the payload: body, support, limit surface, the step, floor map.
//!
//! Its mass and pressure ([`body`]), what carries its weight (`support`), the limit surface,
//! the implicit friction step with exact stick ([`dynamics`]) and the floor's μ map drawn per
//! episode ([`floor_map`]). Uses [`crate::geometry`] and [`crate::spec`].
//!
//! Inside the layer the order is `support` → `body` → `limit_surface` → `dynamics`, and
//! `floor_map` over `body`'s grids; `avx` holds the AVX2 forms of the `dynamics` and
//! `floor_map` lane kernels (the same bits as their SSE2 forms, chosen at run time), over
//! `cosine`, the floor map's portable lane-wise cosine.

mod avx;
pub mod body;
mod cosine;
pub mod dynamics;
pub mod floor_map;
pub(crate) mod limit_surface;
pub(crate) mod support;

pub use limit_surface::{LimitSurface, Motion};
