//! The robot: how it pushes (the push modes, the PI regulator and the direction response of
//! `pusher`; the edge-sliding pin of [`point_pusher`]), the imperfections of its push
//! ([`perturbation`]: wheel slip, attitude lag) and how it sees the payload ([`sensing`]:
//! motion capture). Uses [`crate::geometry`], [`crate::spec`], [`crate::friction`] and
//! [`crate::model`].

pub mod perturbation;
pub mod point_pusher;
pub(crate) mod pusher;
pub mod sensing;

pub use pusher::{Pusher, PusherState, KINEMATIC_STIFFNESS};
