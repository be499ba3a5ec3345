//! `pusher`: the robot's push mode, regulator, traction and direction response, and their checks.

use serde::{Deserialize, Serialize};

use super::check::{non_negative, positive};
use super::error::ConfigError;

/// How the robot turns its commanded speed (or force) into the push it delivers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PusherMode {
    /// P-only speed regulator:
    /// force = clamp(`gain` · (`speed` − v), ±F_max), v the attachment point's speed along the
    /// push direction, F_max = min(`max_force`, traction limit). Known flaw: against a friction
    /// load F_friction the point moves at `speed` − F_friction/`gain`, not at `speed` (about
    /// 4 mm/s short of 0.03 m/s on `paper-sim`), and for `speed` below F_breakaway/`gain`
    /// (0.0042 m/s on `paper-sim`) the payload never moves at all. The `fast-push*` presets
    /// use it, so that their published trajectories (and the golden hash) hold bit for bit.
    Proportional,
    /// PI speed regulator that reaches its target: force = clamp(`gain` · (`speed` − v) + I,
    /// ±F_max), with the integral state I \[N\] updated once per control step after the physics,
    /// I ← clamp(I + (`gain`/`integral_time`) · (`speed` − v) · dt, ±F_max) (anti-windup by
    /// clamping), v the point's true speed along the push direction after the step (the
    /// robot's wheel odometry). I is 0 at every phase start (the robot re-attaches at rest) and
    /// is part of the snapshot. The default.
    #[default]
    Regulated,
    /// A constant force of F_max = min(`max_force`, traction limit) along the delivered
    /// direction: the literal reading of the study's simulated agent, "a point force, magnitude
    /// limited to the maximum". `speed` and `gain` are unused. Above breakaway (F_max > μ·m·g on
    /// a push through the CoM) the payload accelerates without bound until the phase ends.
    Constant,
    /// The attachment point is driven at `speed` along the delivered direction, whatever force
    /// that takes: a stiff regulator, gain `KINEMATIC_STIFFNESS` · m / h (m the payload's mass,
    /// h the physics step; see `robot/pusher.rs`), unsaturated. Its speed error is force/gain, at
    /// most 1e-4 of the speed change the step's force could make. An ideal kinematic drive
    /// does not slip: `max_force`, the traction limit and the slip model (force loss and
    /// heading error) do not apply; the attitude error (a frame misalignment, not a traction
    /// effect) still rotates the direction.
    Kinematic,
}

/// How the delivered push direction follows the commanded heading (the agent's action).
///
/// Why a lag at all: the study names a late response to direction changes ("residual
/// momentum") as an error source of its experiment; a small omni robot turns its push
/// direction through its wheel-speed loop and has to swing its own 250 g with it, so the
/// direction it pushes along trails the one it was told. The delivered heading is episode
/// state (in the snapshot), 0 (the inward normal) at each phase start, updated once per
/// control step before that step's physics. The stop rule, the observation's `heading` and the
/// recorded line of action keep the commanded heading. Default `none`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum PushResponse {
    /// The delivered heading is the commanded one, immediately.
    #[default]
    None,
    /// First-order lag: δ ← δ + (φ − δ) · (1 − exp(−dt/τ)) per control step (δ delivered, φ
    /// commanded); a step change is 1 − e⁻¹ complete after τ.
    Lag {
        /// Time constant τ \[s\], finite, > 0. A wheel-speed loop of a small robot: 0.05–0.3.
        time_constant: f64,
    },
    /// Rate limit: δ ← δ + clamp(φ − δ, ±r · dt) per control step.
    RateLimit {
        /// Largest turn rate r of the delivered direction \[deg/s\], finite, > 0.
        max_rate_deg: f64,
    },
}

/// The pushing robot and its speed regulator.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PusherSpec {
    /// How the push is generated: `"proportional"`, `"regulated"`, `"constant"` or
    /// `"kinematic"` (see [`PusherMode`]). Default `"regulated"`, the PI regulator that holds
    /// `speed`; the `fast-push*` presets say `"proportional"`, the regulator their published
    /// numbers were measured with.
    pub mode: PusherMode,
    /// Saturation of the push force \[N\], > 0. Default 0.4 (the study's nominal maximum).
    pub max_force: f64,
    /// Target speed of the attachment point along the heading \[m/s\], > 0. Default 0.0035. Not
    /// given by the study, and it sets the benchmark's error: the stop rule accepts a heading
    /// whose moment arm about the CoM is below c²·(θ_min/t_check)/v (c ≈ R/2 near pure
    /// translation). Identified from the study's simulated mean error (8.51 mm) by
    /// `baselines/identify.py` (docs/fidelity.md): the error is a staircase in v (the search's
    /// headings are discrete) and 3.5 mm/s is the middle of the step that holds the target
    /// (7.8 mm from 3.33 to 3.66 mm/s). The experiment's robot pushed faster (`paper-lab`: 10
    /// mm/s, from its time per line); `fast-push` pushes at 0.03.
    pub speed: f64,
    /// Proportional gain of the speed regulator \[N/(m/s)\], > 0: force = gain · (speed − v),
    /// saturated at ±`max_force` (plus the integral term in `regulated` mode). Default 50 (the
    /// P-only regulator holds the speed within 0.2/50 = 4 mm/s against the friction load).
    /// Integrated implicitly, so any gain is stable.
    pub gain: f64,
    /// Integral time T_i of the `regulated` mode's PI regulator \[s\], finite, > 0: the integral
    /// gain is `gain`/T_i. Default 0.2: a wheel-speed loop of a small robot settles in a few
    /// tenths of a second. The integral is updated explicitly once per control step; against a
    /// friction load its error shrinks by the factor 1 − dt/T_i per step (dt =
    /// `timing.dt_control`), so T_i must be long compared with dt (T_i > dt/2 for stability,
    /// T_i ≥ dt for no oscillation); 0.2 s is ten control steps of the default 0.02 s, and the
    /// speed is within 1 % of its target about a second after breakaway.
    pub integral_time: f64,
    /// The robot's mass \[kg\] (the study's: 0.250); with `wheel_mu` it caps the force the
    /// wheels can deliver.
    pub robot_mass: f64,
    /// Wheel–floor friction coefficient of the robot's omni wheels, > 0. Default 0.5 (rubber
    /// rollers): traction limit 0.25 · 9.81 · 0.5 ≈ 1.2 N, above `max_force`, so nominal pushes
    /// are not traction-limited.
    pub wheel_mu: f64,
    /// How the delivered push direction follows the commanded heading: `{"kind": "none"}`,
    /// `{"kind": "lag", "time_constant": s}` or `{"kind": "rate_limit", "max_rate_deg": deg/s}`
    /// (see [`PushResponse`]). Default `{"kind": "none"}`.
    pub response: PushResponse,
    /// Coulomb friction coefficient between a point pusher and the payload's edge, ≥ 0 (used by
    /// [`crate::robot::point_pusher::PointPusher`] only: the rotary joint holds its point and does not
    /// slide). Default 0.5, the value Zhou et al.'s force directions show for a steel pin on
    /// their block (90 % of the mean forces within 27° of the edge normal, tan 27° ≈ 0.51).
    pub contact_mu: f64,
}

impl Default for PusherSpec {
    fn default() -> Self {
        PusherSpec {
            mode: PusherMode::Regulated,
            max_force: 0.4,
            speed: 0.0035,
            gain: 50.0,
            integral_time: 0.2,
            robot_mass: 0.25,
            wheel_mu: 0.5,
            response: PushResponse::None,
            contact_mu: 0.5,
        }
    }
}

impl PusherSpec {
    /// Checks the pusher's own fields, naming them `pusher.…`.
    pub(crate) fn validate(&self) -> Result<(), ConfigError> {
        positive("pusher.max_force", self.max_force, "N")?;
        positive("pusher.speed", self.speed, "m/s")?;
        positive("pusher.gain", self.gain, "N/(m/s)")?;
        positive("pusher.integral_time", self.integral_time, "s")?;
        positive("pusher.robot_mass", self.robot_mass, "kg")?;
        positive("pusher.wheel_mu", self.wheel_mu, "")?;
        non_negative("pusher.contact_mu", self.contact_mu, "")?;
        match self.response {
            PushResponse::None => Ok(()),
            PushResponse::Lag { time_constant } => positive("pusher.response.time_constant", time_constant, "s"),
            PushResponse::RateLimit { max_rate_deg } => positive("pusher.response.max_rate_deg", max_rate_deg, "deg/s"),
        }
    }
}
