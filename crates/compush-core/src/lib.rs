//! Push physics and the CoM-search task of the ComPush benchmark.
//!
//! A rigid planar payload rests on a floor with isotropic Coulomb friction; a robot attached
//! at one edge point by a rotary joint pushes it along a heading set in the payload's frame, and
//! the payload's measured rotation tells where its centre of mass lies (the line of action
//! through the attachment point that does not turn it passes through the centre of friction,
//! which is the CoM when friction is uniform).
//!
//! The crate is seven layers, lowest first; a module uses only its own layer and those below
//! it (`tests/layers_point_one_way.rs` fails on any reference upward or any cycle inside a
//! layer):
//!
//! | layer | what it holds | may use |
//! |---|---|---|
//! | [`geometry`] | [`Vec2`], shapes, grids of cells, maximum-entropy weights, poses, cubature | — |
//! | [`spec`] | the [`Scenario`] as data, one type per JSON section with its checks; presets, payload-family specs, the floor map's spec; [`ConfigError`], [`SimError`] | geometry |
//! | [`friction`] | the body's mass and pressure, what carries its weight, the [`LimitSurface`], the implicit friction step ([`friction::dynamics`]), the floor's μ map | geometry, spec |
//! | [`model`] | a validated scenario with everything derived from it ([`Model`]) | geometry, spec, friction |
//! | [`robot`] | the [`Pusher`] and its regulator, the point pusher, wheel slip and attitude lag, motion capture | geometry … model |
//! | [`task`] | the [`Episode`], its stop window, [`Observation`], [`LineOfAction`], the CoM estimate, the seeded streams | geometry … robot |
//! | [`runners`] | the [`Simulator`], the [`Batch`], the [`PayloadFamily`] | every layer |
//!
//! The names most code needs are re-exported here; the rest keep their layer's path
//! (`compush_core::spec::FrictionTier`, `compush_core::friction::body::Contact`).
//!
//! The crate knows nothing about Python; `compush-py` binds it.

pub mod friction;
pub mod geometry;
pub mod model;
pub mod robot;
pub mod runners;
pub mod spec;
pub mod task;

pub use friction::{LimitSurface, Motion};
pub use geometry::Vec2;
pub use model::Model;
pub use robot::{Pusher, PusherState, KINEMATIC_STIFFNESS};
pub use runners::batch::{Batch, BatchClocks, BatchError, BatchOutput, LaneReset};
pub use runners::family::PayloadFamily;
pub use runners::{SimState, Simulator, INTERRUPT_STEPS, SIM_SNAPSHOT_VERSION};
pub use spec::{
    ConfigError, PayloadFamilySpec, PushResponse, PusherMode, PusherSpec, Scenario, SimError, Split, StopRule,
};
pub use task::{
    Episode, EpisodeResult, LineOfAction, Observation, RewardTerms, StepOutcome, HEADING_LIMIT, OBS_HIGH, OBS_LOW,
    OBS_NAMES, OBS_SIZE,
};
