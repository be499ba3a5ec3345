//! What the agent observes (the observation, its bounds and names) and the line a phase records.

use serde::{Deserialize, Serialize};

use crate::geometry::Vec2;
use crate::model::Model;
use crate::spec::EstimateLines;

/// Largest heading magnitude \[rad\]: headings are clipped to ±π/2 from the inward normal (a
/// push along the tangent); the environments scale the action ±1 to it.
pub const HEADING_LIMIT: f64 = std::f64::consts::FRAC_PI_2;

/// Number of entries of [`Observation::to_array`].
pub const OBS_SIZE: usize = 8;
/// Lower bounds of the observation entries (the values are clipped to them). Entry 0, the
/// rotation since the phase began, has no fixed bound here: a phase may turn the payload many
/// times before its time limit, and an agent that differences entry 0 must not go blind after
/// one turn. [`Model::observation_bounds`] gives a scenario's bounds (2π rad/s over a
/// whole phase by default; ±2π for the `fast-push*` presets, via `task.rotation_observation_limit`).
pub const OBS_LOW: [f32; OBS_SIZE] = [f32::NEG_INFINITY, -OBS_ROT, -OBS_RATE, -HALF_PI_F32, 0.0, 0.0, 0.0, 0.0];
/// Upper bounds of the observation entries (entry 0: see [`OBS_LOW`]).
pub const OBS_HIGH: [f32; OBS_SIZE] = [f32::INFINITY, OBS_ROT, OBS_RATE, HALF_PI_F32, 1.0, 1.0, 1.0, 1.0];
const OBS_ROT: f32 = 2.0 * std::f32::consts::PI;
const OBS_RATE: f32 = 2.0 * std::f32::consts::PI;
const HALF_PI_F32: f32 = std::f32::consts::FRAC_PI_2;
/// Names of the observation entries, in order.
pub const OBS_NAMES: [&str; OBS_SIZE] = [
    "rotation_since_phase_start",
    "rotation_over_window",
    "rotation_rate",
    "heading",
    "heading_hold_fraction",
    "phase_fraction",
    "valid",
    "phase_time_fraction",
];

/// What the agent observes after each control step; everything is measured, nothing is true state.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Observation {
    /// Measured payload rotation since the phase began \[rad\].
    pub rotation_since_phase_start: f64,
    /// Measured rotation over the trailing `t_check` window (since the phase began while the
    /// window is not yet full) \[rad\]: what the stop rule looks at.
    pub rotation_over_window: f64,
    /// Measured rotation rate over the last control step \[rad/s\] (0 while occluded).
    pub rotation_rate: f64,
    /// The heading in force, from the inward normal, counter-clockwise \[rad\].
    pub heading: f64,
    /// How long the heading has been held (within `heading_tol`), as a fraction of `t_check`,
    /// capped at 1.
    pub heading_hold_fraction: f64,
    /// Index of the current phase over the number of phases, in [0, 1).
    pub phase_fraction: f64,
    /// 1 while the payload is tracked, 0 while occluded (the values above are then held).
    pub valid: bool,
    /// Time in the current phase over `phase_time_limit`, in \[0, 1\].
    pub phase_time_fraction: f64,
}

impl Observation {
    /// The observation as float32 values clipped to [`OBS_LOW`], [`OBS_HIGH`], in [`OBS_NAMES`] order.
    pub fn to_array(&self) -> [f32; OBS_SIZE] {
        let raw = [
            self.rotation_since_phase_start,
            self.rotation_over_window,
            self.rotation_rate,
            self.heading,
            self.heading_hold_fraction,
            self.phase_fraction,
            if self.valid { 1.0 } else { 0.0 },
            self.phase_time_fraction,
        ];
        let mut out = [0.0f32; OBS_SIZE];
        for i in 0..OBS_SIZE {
            out[i] = (raw[i] as f32).clamp(OBS_LOW[i], OBS_HIGH[i]);
        }
        out
    }
}

/// A line of action found in one phase, payload frame, from the centroid.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LineOfAction {
    /// The attachment point \[m\].
    pub point: Vec2,
    /// Unit direction of the heading in force when the phase ended.
    pub direction: Vec2,
    /// The heading, from the inward normal \[rad\].
    pub heading: f64,
    /// Whether the stop rule accepted it (false: the phase hit its time limit).
    pub converged: bool,
    /// Simulated time the phase took \[s\].
    pub duration: f64,
    /// The payload's measured mean speed over the phase's final hold (the measured centroid's
    /// displacement since the heading last moved by more than `task.heading_tol`, over that
    /// time) \[m/s\]; it sets the stop rule's band of accepted lines (`task/estimate.rs`).
    #[serde(default)]
    pub speed: f64,
    /// Standard deviation of the line's perpendicular offset from the CoM \[m\] (`task/estimate.rs`):
    /// set by [`Episode`](crate::task::Episode) when the episode ends, for the lines the estimate uses; `None` for a
    /// line the stop rule did not accept or whose payload did not move.
    #[serde(default)]
    pub offset_sd: Option<f64>,
}

/// The task's reading of a model: the observation bounds and which lines the estimate uses.
impl Model {
    /// The observation's lower and upper bounds for this scenario: [`OBS_LOW`] and
    /// [`OBS_HIGH`] with entry 0 bounded by `task.rotation_observation_limit`.
    pub fn observation_bounds(&self) -> ([f32; OBS_SIZE], [f32; OBS_SIZE]) {
        let (mut low, mut high) = (OBS_LOW, OBS_HIGH);
        let limit = self.rotation_observation_limit();
        (low[0], high[0]) = (-limit as f32, limit as f32);
        (low, high)
    }

    /// Whether the CoM estimate uses `line`: every line with `task.estimate_lines = "all"`,
    /// else only those the stop rule accepted.
    pub fn line_in_estimate(&self, line: &LineOfAction) -> bool {
        line.converged || self.scenario.task.estimate_lines == EstimateLines::All
    }
}
