//! Layer 5, the robot: how it pushes, the imperfections of its push, and how it sees the payload.
//!
//! The push modes, the PI regulator and the direction response (`pusher`); the edge-sliding
//! pin of [`point_pusher`]; wheel slip and attitude lag ([`perturbation`]); motion capture
//! ([`sensing`]). Uses [`crate::geometry`], [`crate::spec`], [`crate::friction`] and
//! [`crate::model`].

pub mod perturbation;
pub mod point_pusher;
pub(crate) mod pusher;
pub mod sensing;

pub use pusher::{Pusher, PusherState, KINEMATIC_STIFFNESS};
