//! `task` and `reward`: the search's stop rule, episode structure and reward weights, checked.

use serde::{Deserialize, Serialize};

use super::check::{non_negative, positive, within};
use super::error::ConfigError;
use super::family::{PayloadFamilyRef, FAMILIES};
use super::timing::{TimingSpec, MAX_STEPS_PER_PHASE};

/// Per-episode random CoM: uniform over a disk around the centroid.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ComSampling {
    /// Radius of the disk the body's CoM is drawn from \[m\], > 0, inside the shape.
    pub radius: f64,
}

/// The CoM-search task and its stop rule.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TaskSpec {
    /// Length of the trailing window the stop rule looks at \[s\], > 0. Default 3 (the study).
    pub t_check: f64,
    /// Rotation below which the payload counts as not turning \[deg\], > 0. Default 3 (the study).
    pub theta_min_deg: f64,
    /// Rotation that triggers a bound update in the study's search \[deg\], > `theta_min_deg`.
    /// Default 10 (the study). Not used by the stop rule: scripted agents read it.
    pub theta_max_deg: f64,
    /// How far the heading may wander over the window and still count as held \[deg\], ≥ 0.
    /// Default 0.5.
    pub heading_tol_deg: f64,
    /// Smallest fraction of valid (not occluded) measurements in the window for the stop rule
    /// to accept it, in \[0, 1\]. Default 0.5: a dropout holds the last yaw, which would
    /// otherwise look like a payload at rest.
    pub min_valid_fraction: f64,
    /// A phase that has not converged after this long ends unconverged \[s\], > `t_check`.
    /// Default 120.
    pub phase_time_limit: f64,
    /// Longest wait for the payload to come to rest before re-attaching \[s\], > 0. Default 5.
    pub settle_time_limit: f64,
    /// Draw the body's CoM per episode; `null` keeps `payload.com`. Default `null`.
    pub com_sampling: Option<ComSampling>,
    /// An episode succeeds when its error is below this \[% of the payload diameter\], > 0.
    /// Default 5.
    pub success_threshold_pct: f64,
    /// Bound on observation entry 0, the rotation since the phase began \[rad\], > 0; `null`
    /// bounds it at 2π rad/s over a whole phase (`2π·phase_time_limit`, 754 rad by default), a
    /// rotation no push reaches. Default `null`. A bound of 2π blinds an agent that differences
    /// it once a phase has turned the payload a full turn; the `fast-push*` presets set 2π, the
    /// bound their published numbers were measured with.
    pub rotation_observation_limit: Option<f64>,
    /// Which lines of action the CoM estimate intersects: `"accepted"` (the phases the stop rule
    /// ended; with fewer than two there is no estimate, the episode fails and takes the full
    /// error penalty) or `"all"` (timed-out phases too, on whatever heading the agent last
    /// held). Default `"accepted"`. `"all"` let a do-nothing policy score: holding ±90° on
    /// `paper-sim-3pt` with a centred CoM left three tangents meeting at the centroid. The
    /// `fast-push*` presets say `"all"`, the rule their published numbers were measured with.
    pub estimate_lines: EstimateLines,
    /// Run a payload family's scenarios instead of this payload: `null` (the default) or
    /// `{"name": "unseen-v1", "split": "train"}` (a shipped family, `crates/compush-core/families/`,
    /// and `"train"` or `"test"`; see `runners/family.rs`). The environments read it: each reset picks
    /// one of the split's scenarios (this scenario with the payload and floor drawn) and runs
    /// it ([`crate::Episode::reset_on`]); the split's scenarios are
    /// [`crate::runners::family::PayloadFamily`]'s. An [`crate::Episode`] of this scenario itself runs its
    /// own payload.
    pub payload_family: Option<PayloadFamilyRef>,
    /// Which heading the stop rule judges, and how still it must be: `"hold"` (the default) or
    /// `"spread"` (see [`StopRule`]). The `-v2` presets (`paper-sim-v2`, `paper-lab-v2`) say
    /// `"spread"`; the others hold their trajectories with `"hold"`.
    pub stop_rule: StopRule,
}

/// `task.stop_rule`: what "the heading held still" means over the trailing `t_check` window.
///
/// Both rules ask the measured rotation's range over the window to stay below `theta_min`;
/// they differ in the heading they judge. For an agent that holds one heading exactly (every
/// scripted agent) and a robot that delivers it at once (`pusher.response` none) they accept
/// the same steps and record the same line, bit for bit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StopRule {
    /// The commanded heading stays within `heading_tol_deg` of the current one over the
    /// window; the line is the current commanded heading. A policy that re-decides its heading
    /// every step from a noisy rotation rate rarely meets a 0.5° tolerance, however well it
    /// pushes on average.
    #[default]
    Hold,
    /// The heading the robot delivers (the commanded one after `pusher.response`, before slip
    /// and attitude errors, which the robot does not know) spans at most `2·heading_tol_deg`
    /// over the window: `hold`'s tolerance taken about the middle of the window's headings
    /// instead of about the latest one. The line is the middle of that span. A policy that
    /// re-decides its heading every step jitters around its choice; the payload, which did not
    /// turn over the window, was pushed on average along the middle, and that is the line.
    Spread,
}

/// `task.estimate_lines`: which phases' lines the CoM estimate uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EstimateLines {
    /// Only the lines the stop rule accepted.
    #[default]
    Accepted,
    /// Every phase's line, timed-out ones included (the `fast-push*` presets).
    All,
}

impl Default for TaskSpec {
    fn default() -> Self {
        TaskSpec {
            t_check: 3.0,
            theta_min_deg: 3.0,
            theta_max_deg: 10.0,
            heading_tol_deg: 0.5,
            min_valid_fraction: 0.5,
            phase_time_limit: 120.0,
            settle_time_limit: 5.0,
            com_sampling: None,
            success_threshold_pct: 5.0,
            rotation_observation_limit: None,
            estimate_lines: EstimateLines::Accepted,
            payload_family: None,
            stop_rule: StopRule::Hold,
        }
    }
}

/// Reward weights: reward = −`error_weight` · min(error / diameter, 1) at the end of the
/// episode − `time_weight` · (simulated seconds) every step.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RewardSpec {
    /// Weight of the final error term \[1 per diameter\], ≥ 0. Default 1.
    pub error_weight: f64,
    /// Weight of the time cost \[1/s\], ≥ 0. Default 0.002 (a 60 s episode costs 0.12, about
    /// the price of 12 % of the diameter).
    pub time_weight: f64,
}

impl Default for RewardSpec {
    fn default() -> Self {
        RewardSpec { error_weight: 1.0, time_weight: 0.002 }
    }
}

impl TaskSpec {
    /// Checks the task's values, naming them `task.…`; the window and the time limits are
    /// checked against `timing`'s control step.
    pub(crate) fn validate(&self, timing: &TimingSpec) -> Result<(), ConfigError> {
        positive("task.t_check", self.t_check, "s")?;
        positive("task.theta_min_deg", self.theta_min_deg, "deg")?;
        positive("task.theta_max_deg", self.theta_max_deg, "deg")?;
        if self.theta_max_deg <= self.theta_min_deg {
            return Err(ConfigError::invalid(
                "task.theta_max_deg",
                self.theta_max_deg,
                format!("must exceed task.theta_min_deg = {}", self.theta_min_deg),
            ));
        }
        non_negative("task.heading_tol_deg", self.heading_tol_deg, "deg")?;
        within("task.min_valid_fraction", self.min_valid_fraction, 0.0, 1.0, "")?;
        positive("task.phase_time_limit", self.phase_time_limit, "s")?;
        if self.phase_time_limit <= self.t_check {
            return Err(ConfigError::invalid(
                "task.phase_time_limit",
                self.phase_time_limit,
                format!("must exceed task.t_check = {}", self.t_check),
            ));
        }
        if self.t_check < timing.dt_control {
            return Err(ConfigError::invalid(
                "task.t_check",
                self.t_check,
                format!("must be at least timing.dt_control = {}", timing.dt_control),
            ));
        }
        positive("task.settle_time_limit", self.settle_time_limit, "s")?;
        for (field, value) in [
            ("task.t_check", self.t_check),
            ("task.phase_time_limit", self.phase_time_limit),
            ("task.settle_time_limit", self.settle_time_limit),
        ] {
            if value / timing.dt_control > MAX_STEPS_PER_PHASE {
                return Err(ConfigError::invalid(
                    field,
                    value,
                    format!(
                        "is more than {MAX_STEPS_PER_PHASE:e} control steps of timing.dt_control = {} s",
                        timing.dt_control
                    ),
                ));
            }
        }
        if let Some(s) = &self.com_sampling {
            positive("task.com_sampling.radius", s.radius, "m")?;
        }
        positive("task.success_threshold_pct", self.success_threshold_pct, "%")?;
        if let Some(family) = &self.payload_family {
            if !FAMILIES.iter().any(|(name, _)| *name == family.name) {
                let known: Vec<&str> = FAMILIES.iter().map(|(n, _)| *n).collect();
                return Err(ConfigError::invalid(
                    "task.payload_family.name",
                    &family.name,
                    format!("no such family; the shipped ones are {}", known.join(", ")),
                ));
            }
        }
        if let Some(limit) = self.rotation_observation_limit {
            positive("task.rotation_observation_limit", limit, "rad")?;
        }
        Ok(())
    }
}

impl RewardSpec {
    /// Checks both weights, naming them `reward.…`.
    pub(crate) fn validate(&self) -> Result<(), ConfigError> {
        non_negative("reward.error_weight", self.error_weight, "")?;
        non_negative("reward.time_weight", self.time_weight, "1/s")
    }
}
