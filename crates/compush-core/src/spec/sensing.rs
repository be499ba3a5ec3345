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

#[cfg(test)]
mod tests {
    use super::*;

    fn occluding(b: f64, d: f64) -> SensingSpec {
        SensingSpec {
            occlusion: Some(OcclusionSpec { mean_time_between: b, mean_duration: d }),
            ..SensingSpec::default()
        }
    }

    #[test]
    fn validate_names_bad_fields_by_their_full_path() {
        assert_eq!(SensingSpec::default().validate("sensing"), Ok(()));
        assert_eq!(occluding(2.0, 0.5).validate("sensing"), Ok(()));
        let field_of = |c: &SensingSpec| c.validate("sensing").unwrap_err().field().map(str::to_string);
        let bad = SensingSpec { yaw_noise_deg: -1.0, ..SensingSpec::default() };
        let err = bad.validate("sensing").unwrap_err();
        assert_eq!(err, ConfigError::invalid("sensing.yaw_noise_deg", -1, "must be a finite number >= 0 [deg]"));
        let bad = SensingSpec { position_noise: f64::NAN, ..SensingSpec::default() };
        assert_eq!(field_of(&bad).as_deref(), Some("sensing.position_noise"));
        let bad = SensingSpec { latency_steps: 1001, ..SensingSpec::default() };
        assert_eq!(
            bad.validate("sensing").unwrap_err(),
            ConfigError::invalid("sensing.latency_steps", 1001, "must be in 0..=1000 [steps]")
        );
        let err = occluding(2.0, 0.0).validate("sensing").unwrap_err();
        assert_eq!(err, ConfigError::invalid("sensing.occlusion.mean_duration", 0, "must be a finite number > 0 [s]"));
        assert_eq!(field_of(&occluding(-3.0, 1.0)).as_deref(), Some("sensing.occlusion.mean_time_between"));
    }

    #[test]
    fn config_json_defaults_and_unknown_fields() {
        let cfg: SensingSpec = serde_json::from_str("{}").unwrap();
        assert_eq!(cfg, SensingSpec::default());
        let cfg: SensingSpec = serde_json::from_str(
            r#"{"yaw_noise_deg": 0.5, "occlusion": {"mean_time_between": 2, "mean_duration": 0.5}}"#,
        )
        .unwrap();
        assert_eq!(cfg, {
            let mut c = occluding(2.0, 0.5);
            c.yaw_noise_deg = 0.5;
            c
        });
        assert!(serde_json::from_str::<SensingSpec>(r#"{"yaw_noise": 1}"#).is_err());
        assert!(serde_json::from_str::<SensingSpec>(r#"{"occlusion": {"mean_duration": 1}}"#).is_err());
    }
}
