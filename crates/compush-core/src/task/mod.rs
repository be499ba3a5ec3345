//! Layer 6, the CoM-search task: episode, observation, stop window, estimate, seeded streams.
//!
//! An [`Episode`] of search phases with its stop rule (over the stop window), the observation
//! and the lines of action it records, the CoM estimate and how sure it is ([`estimate`]), and
//! the seeded random streams every noise source draws from. Uses
//! every layer below it: [`crate::geometry`], [`crate::spec`], [`crate::friction`],
//! [`crate::model`] and [`crate::robot`].
//!
//! Inside the layer: `seeded`, `observation`, `window` and [`estimate`] use none of their
//! siblings; `episode` uses them all.

mod episode;
pub mod estimate;
mod observation;
mod seeded;
pub(crate) mod window;

pub use episode::{intersect_lines, Episode, EpisodeResult, RewardTerms, StepOutcome};
pub use observation::{LineOfAction, Observation, HEADING_LIMIT, OBS_HIGH, OBS_LOW, OBS_NAMES, OBS_SIZE};
pub use seeded::{stream, streams};
