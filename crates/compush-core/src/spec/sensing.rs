//! `sensing`: the motion-capture model's noise, latency, quantisation and occlusion, and their checks.

use serde::{Deserialize, Serialize};

use super::check::{count_within, join, non_negative, positive};
use super::error::ConfigError;

/// Largest accepted `latency_steps`: bounds the latency buffer's memory.
/// `Mocap::new` clamps larger (unvalidated) values to it instead of allocating without bound.
pub const MAX_LATENCY_STEPS: u32 = 1000;

/// Sensing parameters (`scenario.sensing`). `Default` is ideal sensing: no noise, no latency, no quantisation, no occlusion.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SensingSpec {
    /// Standard deviation of the Gaussian noise added to the measured yaw \[deg\]; finite, `>= 0`; 0 disables; default 0.
    pub yaw_noise_deg: f64,
    /// Standard deviation of the Gaussian noise added to each axis (x and y) of the measured position \[m\]; finite, `>= 0`; 0 disables; default 0.
    pub position_noise: f64,
    /// Measurement delay in whole control steps \[steps\]; at most [`MAX_LATENCY_STEPS`]; default 0.
    pub latency_steps: u32,
    /// Yaw quantisation step \[deg\]: the measured yaw is snapped to the nearest multiple; finite, `>= 0`; 0 disables; default 0.
    pub yaw_quantum_deg: f64,
    /// Bursty marker dropouts; `None` (the default) means the body is always visible.
    pub occlusion: Option<OcclusionSpec>,
}

impl Default for SensingSpec {
    fn default() -> Self {
        Self { yaw_noise_deg: 0.0, position_noise: 0.0, latency_steps: 0, yaw_quantum_deg: 0.0, occlusion: None }
    }
}

impl SensingSpec {
    /// Checks every field, naming it from `path`, this section's own path (`sensing`).
    pub(crate) fn validate(&self, path: &str) -> Result<(), ConfigError> {
        non_negative(&join(path, "yaw_noise_deg"), self.yaw_noise_deg, "deg")?;
        non_negative(&join(path, "position_noise"), self.position_noise, "m")?;
        count_within(
            &join(path, "latency_steps"),
            self.latency_steps as usize,
            0,
            MAX_LATENCY_STEPS as usize,
            "steps",
        )?;
        non_negative(&join(path, "yaw_quantum_deg"), self.yaw_quantum_deg, "deg")?;
        if let Some(occlusion) = &self.occlusion {
            occlusion.validate(&join(path, "occlusion"))?;
        }
        Ok(())
    }
}

/// Bursty dropouts as a two-state Markov chain stepped once per control step: the Gilbert–Elliott
/// burst-error channel (Gilbert 1960, Elliott 1963), used here because marker occlusions come in runs.
/// Both fields are required when the section is present: there is no meaningful default dropout rate.
///
/// The per-step switching probabilities `1 - exp(-dt / mean)` make the sojourn in each state
/// exponential at the sample instants; counted in whole steps a dropout lasts on average
/// `dt / (1 - exp(-dt / mean_duration)) ≈ mean_duration + dt / 2`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OcclusionSpec {
    /// Mean time the body stays visible between dropouts \[s\]; finite, `> 0`; required (no default).
    pub mean_time_between: f64,
    /// Mean length of a dropout \[s\]; finite, `> 0`; required (no default).
    pub mean_duration: f64,
}

impl OcclusionSpec {
    /// Checks both fields, naming them from `path`, this section's own path.
    pub(crate) fn validate(&self, path: &str) -> Result<(), ConfigError> {
        positive(&join(path, "mean_time_between"), self.mean_time_between, "s")?;
        positive(&join(path, "mean_duration"), self.mean_duration, "s")
    }
}
