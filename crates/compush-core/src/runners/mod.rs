//! Layer 7, what runs models: the simulator, the batch of episodes, the payload families.
//!
//! The [`Simulator`] (the physics without the task), the [`batch`] of N episodes stepped at
//! once, and the payload [`family`] that draws scenarios and holds their models. The top layer:
//! it may use every other.

pub mod batch;
pub mod family;
mod sim;

pub use sim::{SimState, Simulator, INTERRUPT_STEPS, SIM_SNAPSHOT_VERSION};
