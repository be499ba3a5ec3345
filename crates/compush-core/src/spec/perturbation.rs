//! `slip` and `attitude`: the robot's wheel-slip and attitude-lag parameters and their checks.

use serde::{Deserialize, Serialize};

use super::check::{at_least, finite, join, non_negative, positive, within};
use super::error::ConfigError;

/// Wheel-slip parameters (`scenario.slip`). `Default` is no slip (rate 0).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SlipSpec {
    /// Mean slip events per second of slip-free time \[1/s\] (hazard while no event is in progress);
    /// finite, `>= 0`; 0 disables; default 0.
    pub rate: f64,
    /// Mean length of an event \[s\], exponentially distributed; finite, `> 0`; default 0.2.
    pub mean_duration: f64,
    /// Fraction of the commanded force lost during an event \[-\]; in `[0, 1]`; default 0.5.
    pub force_loss: f64,
    /// Standard deviation of the force heading error drawn once per event \[deg\]; finite, `>= 0`; default 5.
    pub heading_error_deg: f64,
}

impl Default for SlipSpec {
    fn default() -> Self {
        Self { rate: 0.0, mean_duration: 0.2, force_loss: 0.5, heading_error_deg: 5.0 }
    }
}

impl SlipSpec {
    /// Checks every field, naming it from `path`, this section's own path (`slip`).
    pub(crate) fn validate(&self, path: &str) -> Result<(), ConfigError> {
        non_negative(&join(path, "rate"), self.rate, "1/s")?;
        positive(&join(path, "mean_duration"), self.mean_duration, "s")?;
        within(&join(path, "force_loss"), self.force_loss, 0.0, 1.0, "")?;
        non_negative(&join(path, "heading_error_deg"), self.heading_error_deg, "deg")
    }
}

/// Attitude-correction parameters (`scenario.attitude`). `Default` is disabled (the robot stays aligned).
///
/// Corrective yaw rate of the study (Eq. 3/5): `u_r = e_r` for `|e_r| <= linear_threshold_deg`,
/// else `sign(e_r) * gain_a * gain_b^(|e_r| + gain_c)`, with `e_r` in deg and `u_r` in deg/s,
/// capped at `max_rate_deg`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AttitudeSpec {
    /// Whether the attitude lag is modelled; default false.
    pub enabled: bool,
    /// Error below which the correction is linear (`u_r = e_r`, i.e. 1/s) \[deg\]; finite, `>= 0`; default 5.
    pub linear_threshold_deg: f64,
    /// Factor A of the exponential branch \[deg/s\]; finite, `> 0`; default 1.5.
    pub gain_a: f64,
    /// Base B of the exponential branch \[-\]; finite, `>= 1` (rate must not fall as the error grows); default 1.1.
    pub gain_b: f64,
    /// Offset C added to |e_r| in the exponent \[deg\]; finite; default 26.
    pub gain_c: f64,
    /// Cap on the corrective yaw rate \[deg/s\]; finite, `> 0`; default 180.
    pub max_rate_deg: f64,
    /// Yaw rate the robot turns at per unit of the study's `u_r` \[deg/s\]; finite, `> 0`;
    /// default 1 (`u_r` read as deg/s). The study gives Eqs. 3/5 without the unit of `u_r`,
    /// which its firmware turned into wheel speeds: this is that unknown unit, identified for
    /// `paper-lab-v2` (docs/fidelity.md). It scales both branches before the cap.
    pub rate_scale: f64,
}

impl Default for AttitudeSpec {
    fn default() -> Self {
        Self {
            enabled: false,
            linear_threshold_deg: 5.0,
            gain_a: 1.5,
            gain_b: 1.1,
            gain_c: 26.0,
            max_rate_deg: 180.0,
            rate_scale: 1.0,
        }
    }
}

impl AttitudeSpec {
    /// Checks every field (also when disabled), naming it from `path`, this section's own
    /// path (`attitude`).
    pub(crate) fn validate(&self, path: &str) -> Result<(), ConfigError> {
        non_negative(&join(path, "linear_threshold_deg"), self.linear_threshold_deg, "deg")?;
        positive(&join(path, "gain_a"), self.gain_a, "deg/s")?;
        // The rate must not fall as the error grows.
        at_least(&join(path, "gain_b"), self.gain_b, 1.0, "")?;
        finite(&join(path, "gain_c"), self.gain_c, "deg")?;
        positive(&join(path, "max_rate_deg"), self.max_rate_deg, "deg/s")?;
        positive(&join(path, "rate_scale"), self.rate_scale, "deg/s")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn validate_names_bad_fields_by_their_full_path() {
        assert_eq!(SlipSpec::default().validate("slip"), Ok(()));
        assert_eq!(AttitudeSpec::default().validate("attitude"), Ok(()));
        let err = SlipSpec { force_loss: 1.5, ..SlipSpec::default() }.validate("slip").unwrap_err();
        assert_eq!(err, ConfigError::invalid("slip.force_loss", 1.5, "must be in [0, 1]"));
        let err = SlipSpec { mean_duration: 0.0, ..SlipSpec::default() }.validate("slip").unwrap_err();
        assert_eq!(err, ConfigError::invalid("slip.mean_duration", 0, "must be a finite number > 0 [s]"));
        let bad_rate = SlipSpec { rate: -1.0, ..SlipSpec::default() };
        assert_eq!(bad_rate.validate("slip").unwrap_err().field(), Some("slip.rate"));
        let bad_b = AttitudeSpec { gain_b: 0.5, ..AttitudeSpec::default() };
        assert_eq!(
            bad_b.validate("attitude").unwrap_err(),
            ConfigError::invalid("attitude.gain_b", 0.5, "must be a finite number >= 1")
        );
        let bad_c = AttitudeSpec { gain_c: f64::INFINITY, ..AttitudeSpec::default() };
        assert_eq!(bad_c.validate("attitude").unwrap_err().field(), Some("attitude.gain_c"));
        assert!(serde_json::from_str::<SlipSpec>(r#"{"rate": 1, "loss": 0.2}"#).is_err());
        let parsed: SlipSpec = serde_json::from_str(r#"{"rate": 1}"#).unwrap();
        assert_eq!(parsed.mean_duration, 0.2);
    }
}
