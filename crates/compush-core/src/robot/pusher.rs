//! The pushing robot's controller: the push mode (`pusher.mode`), the PI regulator's integral
//! state and the response of the delivered push direction to the commanded heading
//! (`pusher.response`).
//!
//! Per control step the task calls, in order: [`Pusher::respond`] (delivered heading from the
//! commanded one), [`Pusher::push`] (the step's [`Push`], held over its physics substeps),
//! the physics, then [`Pusher::after_step`] (the integral update from the point's speed).
//! Only [`PusherState`] changes; it is episode state and goes into snapshots.

use serde::{Deserialize, Serialize};

use super::perturbation::ForcePerturbation;
use crate::friction::dynamics::{PayloadState, Push};
use crate::geometry::Vec2;
use crate::model::Model;
use crate::spec::{PushResponse, PusherMode};

/// Stiffness of the `kinematic` pusher: its regulator gain is `KINEMATIC_STIFFNESS · m / h`
/// (m the payload's mass \[kg\], h the physics step \[s\]). One implicit step then leaves
/// `1/(1 + KINEMATIC_STIFFNESS)` of a speed error (for a push off the CoM less, since the
/// payload's effective mass along the push is below m), and the steady speed error is
/// `F / gain` for the force F the drive delivers: with friction μ·m·g it is
/// `μ·g·h / KINEMATIC_STIFFNESS` ≈ 1.2e-6 m/s on `paper-sim` (4e-5 of 0.03 m/s). Stiffer
/// still would only worsen the conditioning of the step (M + h·gain·a·aᵀ) for no visible gain.
pub const KINEMATIC_STIFFNESS: f64 = 1e4;

/// The controller's state: integral of the PI regulator and delivered heading. Both are 0 at
/// every phase start (the robot re-attaches at rest, pushing along the inward normal).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PusherState {
    /// Integral term I of the `regulated` mode \[N\], in ±F_max (0 in the other modes).
    integral: f64,
    /// Delivered heading δ, from the inward normal, counter-clockwise \[rad\].
    delivered_heading: f64,
}

impl PusherState {
    /// At rest: no integral, delivered heading along the inward normal.
    pub const AT_REST: PusherState = PusherState { integral: 0.0, delivered_heading: 0.0 };

    /// Integral term of the PI regulator \[N\].
    pub fn integral(&self) -> f64 {
        self.integral
    }

    /// Delivered heading, from the inward normal, counter-clockwise \[rad\] (before the slip and
    /// attitude perturbations rotate it).
    pub fn delivered_heading(&self) -> f64 {
        self.delivered_heading
    }

    /// Whether both entries are finite (a snapshot is data from outside).
    pub fn is_finite(&self) -> bool {
        self.integral.is_finite() && self.delivered_heading.is_finite()
    }
}

impl Default for PusherState {
    fn default() -> Self {
        Self::AT_REST
    }
}

/// How the delivered heading moves in one control step.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Response {
    None,
    /// Fraction `1 − exp(−dt/τ)` of the remaining difference closed per step.
    Lag(f64),
    /// Largest change per step, `r · dt` \[rad\].
    RateLimit(f64),
}

/// The controller's constants, derived once from a model (never serialised).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pusher {
    mode: PusherMode,
    /// Target speed v* \[m/s\].
    speed: f64,
    /// Proportional gain \[N/(m/s)\].
    gain: f64,
    /// F_max = min(max_force, traction limit) \[N\].
    force_limit: f64,
    /// `gain / integral_time` \[N/m\].
    integral_gain: f64,
    /// Gain of the kinematic drive \[N/(m/s)\].
    kinematic_gain: f64,
    response: Response,
}

impl Pusher {
    /// The controller of `model`'s scenario, for control steps of `timing.dt_control`.
    pub fn of(model: &Model) -> Pusher {
        let s = &model.scenario;
        let p = &s.pusher;
        let dt = s.timing.dt_control;
        let response = match p.response {
            PushResponse::None => Response::None,
            PushResponse::Lag { time_constant } => Response::Lag(-(-dt / time_constant).exp_m1()),
            PushResponse::RateLimit { max_rate_deg } => Response::RateLimit(max_rate_deg.to_radians() * dt),
        };
        Pusher {
            mode: p.mode,
            speed: p.speed,
            gain: p.gain,
            force_limit: model.force_limit,
            integral_gain: p.gain / p.integral_time,
            kinematic_gain: KINEMATIC_STIFFNESS * model.nominal_body.mass.mass / model.dt_physics(),
            response,
        }
    }

    /// The mode.
    pub fn mode(&self) -> PusherMode {
        self.mode
    }

    /// Gain of the `kinematic` drive \[N/(m/s)\]: its speed error is the delivered force over it.
    pub fn kinematic_gain(&self) -> f64 {
        self.kinematic_gain
    }

    /// Moves the delivered heading toward `commanded` \[rad\] by one control step and returns it.
    /// With no response it is `commanded` itself, bit for bit.
    #[inline]
    pub fn respond(&self, state: &mut PusherState, commanded: f64) -> f64 {
        state.delivered_heading = match self.response {
            Response::None => commanded,
            Response::Lag(alpha) => state.delivered_heading + (commanded - state.delivered_heading) * alpha,
            Response::RateLimit(step) => {
                state.delivered_heading + (commanded - state.delivered_heading).clamp(-step, step)
            }
        };
        state.delivered_heading
    }

    /// The perturbation that acts on this mode's push, given the slip and attitude ones: both
    /// composed, except that the kinematic drive does not slip (only the attitude error
    /// rotates it).
    #[inline]
    pub fn perturbation(&self, slip: ForcePerturbation, attitude: ForcePerturbation) -> ForcePerturbation {
        match self.mode {
            PusherMode::Kinematic => attitude,
            _ => slip.then(attitude),
        }
    }

    /// The push of one control step at `point` (from the CoM, body frame \[m\]) along the unit
    /// `direction` (body frame, perturbation rotation included), with the perturbation's
    /// `force_scale` applied to the force.
    #[inline]
    pub fn push(&self, state: &PusherState, point: Vec2, direction: Vec2, force_scale: f64) -> Push {
        match self.mode {
            PusherMode::Proportional => Push::Regulated {
                point,
                direction,
                speed: self.speed,
                gain: self.gain * force_scale,
                max_force: self.force_limit * force_scale,
            },
            // gain·(v* − v) + I = gain·(v* + I/gain − v): the integral, constant within the
            // step, is a shifted speed target of the implicit regulator. Scaling gain and limit
            // by force_scale scales the whole saturated force, as in the proportional mode.
            PusherMode::Regulated => Push::Regulated {
                point,
                direction,
                speed: self.speed + state.integral / self.gain,
                gain: self.gain * force_scale,
                max_force: self.force_limit * force_scale,
            },
            PusherMode::Constant => Push::Constant { point, direction, force: self.force_limit * force_scale },
            PusherMode::Kinematic => Push::Regulated {
                point,
                direction,
                speed: self.speed,
                gain: self.kinematic_gain,
                max_force: f64::INFINITY,
            },
        }
    }

    /// The integral update after the step's physics: `v_along` is the attachment point's true
    /// speed along the push direction after it \[m/s\], `dt` the control step \[s\]. Only the
    /// `regulated` mode has an integral.
    #[inline]
    pub fn after_step(&self, state: &mut PusherState, v_along: f64, dt: f64) {
        if self.mode == PusherMode::Regulated {
            let i = state.integral + self.integral_gain * (self.speed - v_along) * dt;
            // max/min instead of clamp: never panics, even on a corrupt limit.
            state.integral = i.min(self.force_limit).max(-self.force_limit);
        }
    }

    /// Whether the delivered heading is the commanded one at once (no `pusher.response`).
    #[inline]
    pub fn responds_at_once(&self) -> bool {
        self.response == Response::None
    }

    /// Whether [`Pusher::after_step`] does anything (so that callers can skip computing the speed).
    #[inline]
    pub fn has_integral(&self) -> bool {
        self.mode == PusherMode::Regulated
    }
}

/// Speed along the body-frame unit `direction` of the body-frame `point` (from the CoM \[m\]) of
/// a payload in `state`, whose yaw's `sin_cos` is `(s, c)` \[m/s\].
#[inline]
pub fn point_speed_along(state: &PayloadState, (s, c): (f64, f64), point: Vec2, direction: Vec2) -> f64 {
    // World → body: u = Rᵀ v; the point moves at u + ω ẑ × p.
    let u = Vec2::new(c * state.velocity.x + s * state.velocity.y, -s * state.velocity.x + c * state.velocity.y);
    let vp = Vec2::new(u.x - state.omega * point.y, u.y + state.omega * point.x);
    vp.dot(&direction)
}
