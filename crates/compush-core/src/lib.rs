//! Push physics and the CoM-search task of the ComPush benchmark.
//!
//! A rigid planar payload rests on a floor with isotropic Coulomb friction; a robot attached
//! at one edge point by a rotary joint pushes it along a heading set in the payload's frame, and
//! the payload's measured rotation tells where its centre of mass lies (the line of action
//! through the attachment point that does not turn it passes through the centre of friction,
//! which is the CoM when friction is uniform).
//!
//! - [`scenario`]: every parameter as data, loaded from JSON presets and validated once.
//! - [`model`] and [`body`]: derived quantities (inertia, pressure field, limit surface).
//! - [`floor_map`]: friction that varies over the floor, drawn per episode.
//! - [`family`]: payload families, seeded generators of payloads and floors with a fixed train
//!   split and a held-out test split (the unseen-payloads track).
//! - [`SupportSpec`](scenario::SupportSpec): what carries the weight (the face, feet, point
//!   loads); [`LimitSurface`]: the friction wrench for a twist and the twist for a wrench.
//! - [`dynamics`]: one implicit friction step with exact stick.
//! - [`sensing`], [`perturbation`]: motion capture, occlusion, wheel slip, attitude correction.
//! - [`Pusher`]: the robot's push modes, its PI regulator state and its direction response;
//!   [`point_pusher`]: a pin that touches an edge and may slide along it, replayed quasi-statically.
//! - [`task`]: the search episode, its stop rule and the LoA intersection; [`estimate`]: how sure
//!   that intersection is (per-line offsets, covariance, 95 % region); [`batch`]: N at once.
//! - [`Simulator`]: the physics without the task.
//!
//! The other modules (the friction-field compression, the support's normal forces, the stop
//! window, the value checks) are internal; what of them is public API is re-exported here.
//!
//! The crate knows nothing about Python; `compush-py` binds it.

pub mod batch;
pub mod body;
mod check;
mod cubature;
pub mod dynamics;
mod error;
pub mod estimate;
pub mod family;
pub mod floor_map;
pub mod geometry;
mod limit_surface;
pub mod model;
pub mod perturbation;
pub mod point_pusher;
mod pusher;
pub mod scenario;
pub mod sensing;
mod sim;
mod support;
pub mod task;
mod window;

pub use batch::{Batch, BatchClocks, BatchError, BatchOutput, LaneReset};
pub use error::{ConfigError, SimError};
pub use family::{PayloadFamily, PayloadFamilySpec, Split};
pub use geometry::Vec2;
pub use limit_surface::{LimitSurface, Motion};
pub use model::Model;
pub use pusher::{Pusher, PusherState, KINEMATIC_STIFFNESS};
pub use scenario::{PushResponse, PusherMode, PusherSpec, Scenario, StopRule};
pub use sim::{SimState, Simulator, INTERRUPT_STEPS, SIM_SNAPSHOT_VERSION};
pub use task::{
    Episode, EpisodeResult, LineOfAction, Observation, RewardTerms, StepOutcome, HEADING_LIMIT, OBS_HIGH, OBS_LOW,
    OBS_NAMES, OBS_SIZE,
};
