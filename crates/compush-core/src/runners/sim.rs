//! Low-level simulator: the push physics without the task, for research and system identification.

use std::sync::Arc;

use serde::{Deserialize, Serialize};

use crate::friction::body::Body;
use crate::friction::dynamics::{self, PayloadState, Push};
use crate::geometry::Vec2;
use crate::model::{Attachment, Model};
use crate::robot::pusher::{point_speed_along, Pusher, PusherState};
use crate::spec::check::{finite_input, finite_pair};
use crate::spec::{ConfigError, SimError};

/// A payload on the floor with a robot attached at one edge point; world frame, CoM state.
#[derive(Debug, Clone)]
pub struct Simulator {
    model: Arc<Model>,
    body: Body,
    state: PayloadState,
    time: f64,
    attachment: Attachment,
    /// The scenario's pusher controller (derived from the model).
    pusher: Pusher,
    /// Its integral and delivered heading, kept across [`Simulator::push_regulated`] calls.
    pusher_state: PusherState,
    /// Physics steps into the current control step of the pusher (0 at a boundary).
    substep: usize,
    /// The body CoM of the last reset (payload frame, from the centroid \[m\]).
    body_com: Vec2,
    /// Polar angle of the attachment point \[deg\], as last given to [`Simulator::attach`].
    attachment_deg: f64,
    /// Asked every [`INTERRUPT_STEPS`] physics steps of a call whether to stop it (see
    /// [`Simulator::set_interrupt`]); not part of a snapshot.
    interrupt: Option<fn() -> bool>,
}

/// Physics steps between two calls of the interrupt check of [`Simulator::set_interrupt`]:
/// well under a millisecond of work on every tier, and the check is far cheaper than that.
pub const INTERRUPT_STEPS: usize = 4096;

/// Format version of [`Simulator::snapshot`]; bumped when its layout changes.
pub const SIM_SNAPSHOT_VERSION: u32 = 1;

/// What a simulator snapshot holds: the scenario and the state that is not derived from it.
#[derive(Serialize, Deserialize)]
struct SimSnapshot {
    version: u32,
    scenario: crate::spec::Scenario,
    body_com: Vec2,
    attachment_deg: f64,
    state: PayloadState,
    time: f64,
    pusher_state: PusherState,
    substep: usize,
}

/// Plain kinematic state of the payload's CoM, world frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimState {
    /// CoM x \[m\].
    pub x: f64,
    /// CoM y \[m\].
    pub y: f64,
    /// Yaw, unwrapped \[rad\].
    pub theta: f64,
    /// CoM velocity x \[m/s\].
    pub vx: f64,
    /// CoM velocity y \[m/s\].
    pub vy: f64,
    /// Angular velocity \[rad/s\].
    pub omega: f64,
    /// Simulated time since reset \[s\].
    pub t: f64,
}

/// Longest single call, to keep one call bounded \[s\].
const MAX_DURATION: f64 = 3600.0;
/// Most physics steps one call may take (about a second of CPU on the ellipsoid tier, a few
/// minutes on the grid tier: see [`Simulator::set_interrupt`]).
const MAX_STEPS_PER_CALL: f64 = 1e7;

impl Simulator {
    /// A simulator on `model`, payload at rest with its centroid at the origin, attached at the
    /// first attachment point.
    pub fn new(model: Arc<Model>) -> Simulator {
        let body = model.nominal_body.clone();
        let attachment = model.attachments[0];
        let state = PayloadState::at_rest(body.mass.com, 0.0);
        let pusher = Pusher::of(&model);
        let body_com = Vec2::new(model.scenario.payload.com[0], model.scenario.payload.com[1]);
        let attachment_deg = model.scenario.attachments_deg[0];
        Simulator {
            model,
            body,
            state,
            time: 0.0,
            attachment,
            pusher,
            pusher_state: PusherState::AT_REST,
            substep: 0,
            body_com,
            attachment_deg,
            interrupt: None,
        }
    }

    /// Installs (or with `None` removes) a check that a long [`Simulator::push`],
    /// [`Simulator::push_regulated`] or [`Simulator::free`] asks every [`INTERRUPT_STEPS`]
    /// physics steps whether to stop: a call may take up to 1e7 steps, minutes on the grid
    /// tier. When the check returns true the call stops, leaves the state as it was before the
    /// call, and returns [`SimError::Interrupted`]. (The Python binding installs one that sees
    /// pending signals, so Ctrl-C stops a long push.)
    pub fn set_interrupt(&mut self, check: Option<fn() -> bool>) {
        self.interrupt = check;
    }

    /// Whether the interrupt check, asked at physics step `k` of a call, wants it stopped.
    fn interrupted(&self, k: usize) -> bool {
        k % INTERRUPT_STEPS == INTERRUPT_STEPS - 1 && self.interrupt.is_some_and(|check| check())
    }

    /// The simulator as JSON text (scenario, body CoM, attachment, payload and pusher state);
    /// [`Simulator::restore`] continues it bit for bit.
    pub fn snapshot(&self) -> String {
        let snap = SimSnapshot {
            version: SIM_SNAPSHOT_VERSION,
            scenario: self.model.scenario.clone(),
            body_com: self.body_com,
            attachment_deg: self.attachment_deg,
            state: self.state,
            time: self.time,
            pusher_state: self.pusher_state,
            substep: self.substep,
        };
        serde_json::to_string(&snap).expect("simulator state always serialises")
    }

    /// Restores a [`Simulator::snapshot`]; the text is checked like any outside input (the
    /// scenario is validated, a failure being [`SimError::SnapshotScenario`]; the CoM and
    /// attachment are re-derived, the state must be finite).
    pub fn restore(text: &str) -> Result<Simulator, SimError> {
        let bad = |message: String| SimError::Snapshot { message };
        let snap: SimSnapshot = serde_json::from_str(text).map_err(|e| bad(e.to_string()))?;
        if snap.version != SIM_SNAPSHOT_VERSION {
            return Err(bad(format!("version {} (expected {SIM_SNAPSHOT_VERSION})", snap.version)));
        }
        let model = Model::new(snap.scenario).map_err(SimError::SnapshotScenario)?;
        let mut sim = Simulator::new(Arc::new(model));
        sim.reset(Some(snap.body_com)).map_err(|e| bad(e.to_string()))?;
        sim.attach(snap.attachment_deg).map_err(|e| bad(e.to_string()))?;
        let p = &snap.state;
        if ![p.position.x, p.position.y, p.yaw, p.velocity.x, p.velocity.y, p.omega, snap.time]
            .iter()
            .all(|x| x.is_finite())
            || snap.time < 0.0
        {
            return Err(bad("inconsistent state: non-finite payload state or time".into()));
        }
        if snap.substep >= sim.model.substeps.max(1) {
            return Err(bad("inconsistent state: substep beyond the control step".into()));
        }
        if !snap.pusher_state.is_finite() || snap.pusher_state.integral().abs() > sim.model.force_limit {
            return Err(bad("inconsistent state: pusher state out of range".into()));
        }
        sim.state = snap.state;
        sim.time = snap.time;
        sim.pusher_state = snap.pusher_state;
        sim.substep = snap.substep;
        Ok(sim)
    }

    /// Puts the payload at rest at the origin with the body CoM `com` (payload frame, from the
    /// centroid \[m\]), or `payload.com` when `None`.
    pub fn reset(&mut self, com: Option<Vec2>) -> Result<(), ConfigError> {
        let c = com.unwrap_or(Vec2::new(self.model.scenario.payload.com[0], self.model.scenario.payload.com[1]));
        finite_pair("com", [c.x, c.y])?;
        self.body = self.model.body(c, "com")?;
        self.body_com = c;
        self.state = PayloadState::at_rest(self.body.mass.com, 0.0);
        self.time = 0.0;
        self.restart_pusher();
        Ok(())
    }

    /// Sets the CoM velocity, world frame \[m/s, m/s, rad/s\].
    pub fn set_velocity(&mut self, vx: f64, vy: f64, omega: f64) -> Result<(), SimError> {
        self.state.velocity = Vec2::new(finite_input("vx", vx)?, finite_input("vy", vy)?);
        self.state.omega = finite_input("omega", omega)?;
        Ok(())
    }

    /// Moves the robot to the boundary point at polar angle `angle_deg` \[deg\] from the centroid.
    pub fn attach(&mut self, angle_deg: f64) -> Result<(), SimError> {
        let angle = finite_input("angle_deg", angle_deg)?.to_radians();
        let (point, inward_normal) = self.model.shape.boundary_point(angle).ok_or(SimError::OutOfRange {
            what: "angle_deg",
            value: angle_deg,
            range: "directions in which the shape has a boundary point".into(),
        })?;
        self.attachment = Attachment { angle, point, inward_normal };
        self.attachment_deg = angle_deg;
        self.restart_pusher();
        Ok(())
    }

    /// Pushes with a constant `force` \[N\] (negative pulls) along `heading` \[rad\] from the inward
    /// normal at the attachment point, for `duration` \[s\] rounded to whole physics steps. The
    /// scenario's pusher controller restarts afterwards (see [`Simulator::push_regulated`]).
    pub fn push(&mut self, heading: f64, force: f64, duration: f64) -> Result<(), SimError> {
        finite_input("heading", heading)?;
        finite_input("force", force)?;
        let steps = self.steps_for(duration)?;
        let push = Push::Constant {
            point: self.attachment.point - self.body.mass.com,
            direction: self.attachment.direction(heading),
            force,
        };
        self.restart_and_advance(push, steps)
    }

    /// Pushes along the commanded `heading` \[rad\] from the inward normal with the scenario's
    /// pusher (`pusher.mode`: proportional or PI speed regulator, constant force or kinematic
    /// drive; `pusher.response`) for `duration` \[s\] rounded to whole physics steps. No slip or
    /// attitude model acts here. As in an episode, the controller's state (the PI integral,
    /// the delivered heading) changes once per control step of `timing.dt_control`: the
    /// delivered heading at its start, the integral at its end. Control steps run on across
    /// calls; a new heading takes effect at once with no response, else from the next control
    /// step. [`Simulator::reset`], [`Simulator::attach`], [`Simulator::push`] and
    /// [`Simulator::free`] restart the controller (integral 0, delivered heading 0).
    pub fn push_regulated(&mut self, heading: f64, duration: f64) -> Result<(), SimError> {
        finite_input("heading", heading)?;
        let steps = self.steps_for(duration)?;
        let h = self.model.dt_physics();
        let (substeps, dt) = (self.model.substeps, self.model.scenario.timing.dt_control);
        let pusher = self.pusher;
        let point = self.attachment.point - self.body.mass.com;
        let mut current: Option<(Push, Vec2)> = None;
        let before = (self.state, self.time, self.pusher_state, self.substep);
        for k in 0..steps {
            if self.interrupted(k) {
                (self.state, self.time, self.pusher_state, self.substep) = before;
                return Err(SimError::Interrupted);
            }
            let (push, direction) = match current {
                Some(pd) if self.substep != 0 => pd,
                _ => {
                    let delivered = if self.substep == 0 || pusher.responds_at_once() {
                        pusher.respond(&mut self.pusher_state, heading)
                    } else {
                        self.pusher_state.delivered_heading()
                    };
                    let direction = self.attachment.direction(delivered);
                    let pd = (pusher.push(&self.pusher_state, point, direction, 1.0), direction);
                    current = Some(pd);
                    pd
                }
            };
            dynamics::step(&mut self.state, &self.body, push, h);
            self.time += h;
            self.substep += 1;
            if self.substep >= substeps {
                self.substep = 0;
                if pusher.has_integral() {
                    let v_along = point_speed_along(&self.state, self.state.yaw.sin_cos(), point, direction);
                    pusher.after_step(&mut self.pusher_state, v_along, dt);
                }
            }
        }
        if !self.state.is_finite() {
            (self.state, self.time, self.pusher_state, self.substep) = before;
            return Err(SimError::Diverged { what: "the payload's pose or velocity" });
        }
        Ok(())
    }

    /// Lets the payload move freely for `duration` \[s\]. The scenario's pusher controller
    /// restarts afterwards.
    pub fn free(&mut self, duration: f64) -> Result<(), SimError> {
        let steps = self.steps_for(duration)?;
        self.restart_and_advance(Push::None, steps)
    }

    /// The pusher controller's state (PI integral, delivered heading).
    pub fn pusher(&self) -> &PusherState {
        &self.pusher_state
    }

    fn restart_pusher(&mut self) {
        self.pusher_state = PusherState::AT_REST;
        self.substep = 0;
    }

    fn steps_for(&self, duration: f64) -> Result<usize, SimError> {
        finite_input("duration", duration)?;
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

    /// Restarts the pusher controller, then [`Simulator::advance`]; an error restores the
    /// controller too, so a refused call changes nothing.
    fn restart_and_advance(&mut self, push: Push, steps: usize) -> Result<(), SimError> {
        let before = (self.pusher_state, self.substep);
        self.restart_pusher();
        let out = self.advance(push, steps);
        if out.is_err() {
            (self.pusher_state, self.substep) = before;
        }
        out
    }

    /// `steps` physics steps with `push`; a non-finite result or an interrupt restores the
    /// state before them.
    fn advance(&mut self, push: Push, steps: usize) -> Result<(), SimError> {
        let h = self.model.dt_physics();
        let before = (self.state, self.time);
        for k in 0..steps {
            if self.interrupted(k) {
                (self.state, self.time) = before;
                return Err(SimError::Interrupted);
            }
            dynamics::step(&mut self.state, &self.body, push, h);
            self.time += h;
        }
        if !self.state.is_finite() {
            (self.state, self.time) = before;
            return Err(SimError::Diverged { what: "the payload's pose or velocity" });
        }
        Ok(())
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

    /// The body's physics (mass properties, contact).
    pub fn body(&self) -> &Body {
        &self.body
    }

    /// The model.
    pub fn model(&self) -> &Arc<Model> {
        &self.model
    }

    /// Kinetic energy \[J\].
    pub fn kinetic_energy(&self) -> f64 {
        self.state.kinetic_energy(self.body.mass.mass, self.body.mass.inertia)
    }
}
