//! Layer 2, the scenario as data: one type per JSON section, each with its checks, and errors.
//!
//! Every parameter of a run, the shipped presets and payload families, and the errors that name
//! a field. Uses only [`crate::geometry`].
//!
//! Nothing here simulates: a [`Scenario`] is parsed ([`Scenario::from_json`]) and its values
//! checked ([`Scenario::validate_values`]); [`Model::new`](crate::Model::new) derives what the
//! physics needs and checks what depends on the shape.
//!
//! - `scenario`: [`Scenario`], the presets, [`PHYSICAL_RANGES`] and the parsing rules.
//! - one module per section: `payload`, `floor` (with the floor's μ map, [`MuMap`], and its
//!   limits), `pusher`, `timing`, `task` (with `reward`), `sensing`, `perturbation` (`slip`
//!   and `attitude`), `family` (`task.payload_family` and [`PayloadFamilySpec`], the family
//!   files, with their limits).
//! - `error`: [`ConfigError`] and [`SimError`]; `check`: the value checks that name a field.
//!
//! The family *draw* needs the model and lives in [`crate::runners`]; the floor map's draw and
//! evaluation live in [`crate::friction`].

pub(crate) mod check;
mod error;
mod family;
mod floor;
mod payload;
mod perturbation;
mod pusher;
mod scenario;
mod sensing;
mod task;
mod timing;

pub use error::{ConfigError, SimError, NAMED_VALUES};
pub use family::{
    ComFamily, DiskFamily, MuFieldFamily, PayloadFamilyRef, PayloadFamilySpec, PolygonFamily, RectangleFamily,
    ShapeFamily, Split, SupportFamily, FAMILIES, MAX_DRAWN_FEET, MAX_GENERATED_VERTICES, MAX_SPLIT,
};
pub use floor::{
    FloorSpec, FrictionTier, MuField, MuMap, SupportSpec, DEFAULT_FEATURES, MAX_AMPLITUDE, MAX_FEATURES,
    MAX_SUPPORT_POINTS, MIN_CORRELATION_LENGTH,
};
pub use payload::{PayloadSpec, PointMassSpec, ShapeSpec};
pub use perturbation::{AttitudeSpec, SlipSpec};
pub use pusher::{PushResponse, PusherMode, PusherSpec};
pub use scenario::{Scenario, PHYSICAL_RANGES, PRESETS, STRUCT_FIELDS};
pub use sensing::{OcclusionSpec, SensingSpec, MAX_LATENCY_STEPS};
pub use task::{ComSampling, EstimateLines, RewardSpec, StopRule, TaskSpec};
pub use timing::{TimingSpec, MAX_STEPS_PER_PHASE, MIN_DT_CONTROL, MIN_DT_PHYSICS};
