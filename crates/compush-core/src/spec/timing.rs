//! `timing`: the control and physics steps, their limits and their checks.

use serde::{Deserialize, Serialize};

use super::check::positive;
use super::error::ConfigError;

/// Smallest accepted control step \[s\].
pub const MIN_DT_CONTROL: f64 = 1e-4;
/// Smallest accepted physics step \[s\].
pub const MIN_DT_PHYSICS: f64 = 1e-5;
/// Most control steps a phase, its window or its settling may span (keeps buffers and loops bounded).
pub const MAX_STEPS_PER_PHASE: f64 = 1e7;

/// Time steps.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TimingSpec {
    /// Control (and measurement) period \[s\], > 0. Default 0.02 (50 Hz; motion capture runs at
    /// 100–240 Hz, so the measurement is never the bottleneck).
    pub dt_control: f64,
    /// Physics step \[s\], > 0, dividing `dt_control` into a whole number of substeps. Default
    /// 0.01 (2 substeps): after a 10 s off-CoM push (about 0.3 m) the end state is within
    /// 0.13 mm and 0.003° of the converged one (`tests/dt_convergence.rs`, docs/physics.md),
    /// far below the millimetre scale of CoM errors.
    pub dt_physics: f64,
}

impl Default for TimingSpec {
    fn default() -> Self {
        TimingSpec { dt_control: 0.02, dt_physics: 0.01 }
    }
}

impl TimingSpec {
    /// Checks both steps, naming them `timing.…`: each positive and bounded, the physics step
    /// dividing the control step into a whole number of substeps.
    pub(crate) fn validate(&self) -> Result<(), ConfigError> {
        positive("timing.dt_control", self.dt_control, "s")?;
        positive("timing.dt_physics", self.dt_physics, "s")?;
        // Bounds that keep every loop and buffer finite: a 100 µs control step is far below any
        // robot's, a 10 µs physics step below any need of this model.
        if !(MIN_DT_CONTROL..=1.0).contains(&self.dt_control) {
            return Err(ConfigError::invalid(
                "timing.dt_control",
                self.dt_control,
                format!("must be in [{MIN_DT_CONTROL}, 1] s"),
            ));
        }
        if self.dt_physics < MIN_DT_PHYSICS {
            return Err(ConfigError::invalid(
                "timing.dt_physics",
                self.dt_physics,
                format!("must be at least {MIN_DT_PHYSICS} s"),
            ));
        }
        if self.dt_physics > self.dt_control {
            return Err(ConfigError::invalid(
                "timing.dt_physics",
                self.dt_physics,
                format!("must not exceed timing.dt_control = {}", self.dt_control),
            ));
        }
        let ratio = self.dt_control / self.dt_physics;
        if (ratio - ratio.round()).abs() > 1e-6 * ratio || ratio.round() > 10_000.0 {
            return Err(ConfigError::invalid(
                "timing.dt_physics",
                self.dt_physics,
                format!(
                    "must divide timing.dt_control = {} into a whole number of substeps (at most 10000)",
                    self.dt_control
                ),
            ));
        }
        Ok(())
    }
}
