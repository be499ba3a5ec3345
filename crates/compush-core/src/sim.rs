//! Low-level simulator: the push physics without the task, for research and system identification.

use std::sync::Arc;

use crate::body::Body;
use crate::dynamics::{self, PayloadState, Push};
use crate::error::{finite, ConfigError, SimError};
use crate::geometry::Vec2;
use crate::model::{rotate, Attachment, Model};

/// A payload on the floor with a robot attached at one edge point; world frame, CoM state.
#[derive(Debug, Clone)]
pub struct Simulator {
    model: Arc<Model>,
    body: Body,
    state: PayloadState,
    time: f64,
    attachment: Attachment,
}

/// Plain kinematic state of the payload's CoM, world frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimState {
    /// CoM x [m].
    pub x: f64,
    /// CoM y [m].
    pub y: f64,
    /// Yaw, unwrapped [rad].
    pub theta: f64,
    /// CoM velocity x [m/s].
    pub vx: f64,
    /// CoM velocity y [m/s].
    pub vy: f64,
    /// Angular velocity [rad/s].
    pub omega: f64,
    /// Simulated time since reset [s].
    pub t: f64,
}

/// Longest single call, to keep one call bounded [s].
const MAX_DURATION: f64 = 3600.0;
/// Most physics steps one call may take (about a second of CPU on the grid tier).
const MAX_STEPS_PER_CALL: f64 = 1e7;

impl Simulator {
    /// A simulator on `model`, payload at rest with its centroid at the origin, attached at the
    /// first attachment point.
    pub fn new(model: Arc<Model>) -> Simulator {
        let body = model.nominal_body.clone();
        let attachment = model.attachments[0];
        let state = PayloadState::at_rest(body.mass.com, 0.0);
        Simulator { model, body, state, time: 0.0, attachment }
    }

    /// Puts the payload at rest at the origin with the body CoM `com` (payload frame, from the
    /// centroid [m]), or `payload.com` when `None`.
    pub fn reset(&mut self, com: Option<Vec2>) -> Result<(), ConfigError> {
        let c = com.unwrap_or(Vec2::new(self.model.scenario.payload.com[0], self.model.scenario.payload.com[1]));
        if !(c.x.is_finite() && c.y.is_finite()) {
            return Err(ConfigError::invalid("com", format!("[{}, {}]", c.x, c.y), "must be two finite numbers"));
        }
        self.body = self.model.body(c, "com")?;
        self.state = PayloadState::at_rest(self.body.mass.com, 0.0);
        self.time = 0.0;
        Ok(())
    }

    /// Sets the CoM velocity, world frame [m/s, m/s, rad/s].
    pub fn set_velocity(&mut self, vx: f64, vy: f64, omega: f64) -> Result<(), SimError> {
        self.state.velocity = Vec2::new(finite("vx", vx)?, finite("vy", vy)?);
        self.state.omega = finite("omega", omega)?;
        Ok(())
    }

    /// Moves the robot to the boundary point at polar angle `angle_deg` [deg] from the centroid.
    pub fn attach(&mut self, angle_deg: f64) -> Result<(), SimError> {
        let angle = finite("angle_deg", angle_deg)?.to_radians();
        let (point, inward_normal) = self.model.shape.boundary_point(angle).ok_or(SimError::OutOfRange {
            what: "angle_deg",
            value: angle_deg,
            range: "directions in which the shape has a boundary point".into(),
        })?;
        self.attachment = Attachment { angle, point, inward_normal };
        Ok(())
    }

    /// Pushes with a constant `force` [N] (negative pulls) along `heading` [rad] from the inward
    /// normal at the attachment point, for `duration` [s] rounded to whole physics steps.
    pub fn push(&mut self, heading: f64, force: f64, duration: f64) -> Result<(), SimError> {
        finite("heading", heading)?;
        finite("force", force)?;
        let steps = self.steps_for(duration)?;
        let push = Push::Constant {
            point: self.attachment.point - self.body.mass.com,
            direction: self.attachment.direction(heading),
            force,
        };
        self.advance(push, steps);
        Ok(())
    }

    /// Pushes along `heading` [rad] from the inward normal with the scenario's speed regulator
    /// (`pusher.speed`, `pusher.gain`, saturated at the robot's force limit) for `duration` [s].
    pub fn push_regulated(&mut self, heading: f64, duration: f64) -> Result<(), SimError> {
        finite("heading", heading)?;
        let steps = self.steps_for(duration)?;
        let p = &self.model.scenario.pusher;
        let push = Push::Regulated {
            point: self.attachment.point - self.body.mass.com,
            direction: self.attachment.direction(heading),
            speed: p.speed,
            gain: p.gain,
            max_force: self.model.force_limit,
        };
        self.advance(push, steps);
        Ok(())
    }

    /// Lets the payload move freely for `duration` [s].
    pub fn free(&mut self, duration: f64) -> Result<(), SimError> {
        let steps = self.steps_for(duration)?;
        self.advance(Push::None, steps);
        Ok(())
    }

    fn steps_for(&self, duration: f64) -> Result<usize, SimError> {
        finite("duration", duration)?;
        if !(0.0..=MAX_DURATION).contains(&duration) {
            return Err(SimError::OutOfRange {
                what: "duration",
                value: duration,
                range: format!("[0, {MAX_DURATION}] s"),
            });
        }
        let steps = (duration / self.model.dt_physics()).round();
        if steps > MAX_STEPS_PER_CALL {
            return Err(SimError::OutOfRange {
                what: "duration",
                value: duration,
                range: format!(
                    "at most {MAX_STEPS_PER_CALL:e} physics steps of {} s per call",
                    self.model.dt_physics()
                ),
            });
        }
        Ok(steps as usize)
    }

    fn advance(&mut self, push: Push, steps: usize) {
        let h = self.model.dt_physics();
        for _ in 0..steps {
            dynamics::step(&mut self.state, &self.body, push, h);
            self.time += h;
        }
    }

    /// The payload's state.
    pub fn state(&self) -> SimState {
        let s = &self.state;
        SimState {
            x: s.position.x,
            y: s.position.y,
            theta: s.yaw,
            vx: s.velocity.x,
            vy: s.velocity.y,
            omega: s.omega,
            t: self.time,
        }
    }

    /// The attachment point in the world frame [m].
    pub fn attachment_world(&self) -> Vec2 {
        self.state.position + rotate(self.attachment.point - self.body.mass.com, self.state.yaw)
    }

    /// The body's physics (mass properties, contact).
    pub fn body(&self) -> &Body {
        &self.body
    }

    /// The model.
    pub fn model(&self) -> &Arc<Model> {
        &self.model
    }

    /// Kinetic energy [J].
    pub fn kinetic_energy(&self) -> f64 {
        self.state.kinetic_energy(self.body.mass.mass, self.body.mass.inertia)
    }
}
