//! The CoM-search task: one episode of search phases, the agent-independent stop rule, the LoA intersection.
//!
//! For each attachment point in turn the agent sets a push heading every control step. A phase
//! converges when, over the trailing `t_check` seconds, the *measured* rotation of the payload
//! stayed below `theta_min` while the heading stayed within `heading_tol` of the one in force:
//! that heading is the line of action (LoA) through the attachment point, on which the centre
//! of friction lies (the study's stop rule made independent of the agent; see docs/method.md). After
//! the last phase the CoM estimate is the least-squares intersection of the LoAs.

use std::sync::Arc;

use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

use super::estimate::{in_region, intersection_covariance, line_offset_sds, LineSample, Tolerances};
use super::observation::{LineOfAction, Observation, HEADING_LIMIT};
use super::seeded::{stream, streams};
use super::window::StopWindow;
use crate::friction::body::{Body, FixedRule, NodeFields};
use crate::friction::dynamics::{self, PayloadState, Push};
use crate::friction::floor_map::{FloorMap, FloorState};
use crate::geometry::{CentroidPose, Vec2};
use crate::model::{rotate, Model};
use crate::robot::perturbation::{AttitudeCorrection, ForcePerturbation, WheelSlip};
use crate::robot::pusher::{point_speed_along, Pusher, PusherState};
use crate::robot::sensing::{Measurement, Mocap};
use crate::spec::check::finite_input;
use crate::spec::{ConfigError, SimError};
use crate::spec::{Scenario, StopRule};

/// The result of a finished episode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpisodeResult {
    /// True CoM, payload frame, from the centroid \[m\].
    pub com_true: Vec2,
    /// Least-squares intersection of the accepted lines (phases the stop rule ended; every
    /// phase's with `task.estimate_lines = "all"`); `None` when fewer than two were accepted or
    /// they are (nearly) parallel.
    pub com_estimate: Option<Vec2>,
    /// |estimate − true| \[m\]; `None` when degenerate.
    pub error: Option<f64>,
    /// Error as a percentage of the payload's diameter; `None` when degenerate.
    pub error_pct: Option<f64>,
    /// Simulated time of the whole episode, settling included \[s\].
    pub elapsed: f64,
    /// Number of phases the stop rule accepted.
    pub phases_converged: usize,
    /// One line per phase.
    pub lines: Vec<LineOfAction>,
    /// Whether the error is below `task.success_threshold_pct`.
    pub success: bool,
    /// Covariance of `com_estimate` \[m²\], payload frame (`task/estimate.rs`): from each used line's
    /// `offset_sd`; `None` without an estimate or when a used line has no stated uncertainty.
    #[serde(default)]
    pub com_covariance: Option<nalgebra::Matrix2<f64>>,
    /// Whether `com_true` lies in the 95 % region `(x − x̂)ᵀ Σ⁻¹ (x − x̂) ≤ χ²₂(0.95)` about the
    /// estimate; `None` without a covariance.
    #[serde(default)]
    pub com_in_region: Option<bool>,
}

/// The reward of one step as named terms; `total = error + time`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct RewardTerms {
    /// −error_weight · min(error/diameter, 1), on the final step only (−error_weight when degenerate).
    pub error: f64,
    /// −time_weight · simulated seconds of this step (settling included).
    pub time: f64,
}

impl RewardTerms {
    /// Sum of the terms.
    pub fn total(&self) -> f64 {
        self.error + self.time
    }
}

/// What one control step returns.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepOutcome {
    /// Observation after the step.
    pub observation: Observation,
    /// Reward terms of the step.
    pub reward: RewardTerms,
    /// Whether the last phase ended with this step.
    pub terminated: bool,
    /// Whether a phase ended with this step (the next step pushes at the next attachment).
    pub phase_ended: bool,
}

/// Least-squares intersection of lines (points `p_i`, unit directions `d_i`): minimises
/// `Σ |(I − d_i d_iᵀ)(x − p_i)|²`. `None` when the normal matrix is (nearly) singular, i.e. the
/// lines are (nearly) parallel (smallest eigenvalue below 1e-6 of the trace: about 0.1° apart).
pub fn intersect_lines(lines: &[(Vec2, Vec2)]) -> Option<Vec2> {
    let (mut a, mut b) = (nalgebra::Matrix2::<f64>::zeros(), Vec2::zeros());
    for (p, d) in lines {
        let d = d.normalize();
        let proj = nalgebra::Matrix2::identity() - d * d.transpose();
        a += proj;
        b += proj * p;
    }
    let trace = a.trace();
    let det = a.determinant();
    let disc = (0.25 * trace * trace - det).max(0.0).sqrt();
    let smallest = 0.5 * trace - disc;
    if trace.is_nan() || trace <= 0.0 || smallest < 1e-6 * trace {
        return None;
    }
    a.try_inverse().map(|inv| inv * b)
}

/// The mutable state of an episode: everything a snapshot must hold.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct State {
    /// The body's own CoM for this episode, from the centroid \[m\].
    body_com: Vec2,
    /// Per-episode friction factor (physics stream).
    friction_factor: f64,
    payload: PayloadState,
    time: f64,
    phase: usize,
    phase_start_time: f64,
    phase_start_yaw: f64,
    heading: f64,
    hold_anchor: f64,
    hold_start: f64,
    /// The measured centroid \[m, world\] when the hold began (`hold_start`), for the line's speed.
    #[serde(default)]
    hold_start_position: [f64; 2],
    window: StopWindow,
    measurement: Measurement,
    rate: f64,
    mocap: Mocap,
    slip: WheelSlip,
    attitude: AttitudeCorrection,
    attitude_perturbation: ForcePerturbation,
    /// The pusher's integral and delivered heading.
    pusher: PusherState,
    rng_com: ChaCha8Rng,
    rng_physics: ChaCha8Rng,
    lines: Vec<LineOfAction>,
    result: Option<EpisodeResult>,
    /// Control steps since the episode began (0 when a restored snapshot lacks the field).
    #[serde(default)]
    steps: u64,
    /// The floor's μ map, its stream and the last refresh pose; `None` while `floor.mu_map` is
    /// off, and then left out of the snapshot, so that a map-less episode's snapshot has no
    /// field for it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    floor: Option<FloorState>,
}

/// A snapshot: the scenario and the full episode state, RNG streams included.
#[derive(Serialize, Deserialize)]
struct Snapshot {
    version: u32,
    scenario: Scenario,
    state: State,
}

/// 2: the state gained the pusher's integral and delivered heading (`pusher`), the scenario
/// `pusher.mode`, `pusher.integral_time` and `pusher.response`.
const SNAPSHOT_VERSION: u32 = 2;

/// One CoM-search episode on a model. Deterministic: the same seed, model and actions give the
/// same trajectory bit for bit.
#[derive(Debug, Clone)]
pub struct Episode {
    model: Arc<Model>,
    body: Body,
    state: State,
    /// Per-model constants of the step, derived from `model` (never serialised).
    consts: StepConstants,
    /// `sin_cos` of the last payload yaw it was taken of (derived, never serialised).
    yaw_trig: TrigCache,
    /// `sin_cos` of the last push-direction angle (derived, never serialised).
    heading_trig: TrigCache,
    /// The `reweighted` tier's node fields for this episode's body CoM (derived, never
    /// serialised): a floor-map refresh changes μ under the nodes, not the density.
    node_fields: NodeFieldsMemo,
}

/// The body's fields on the `reweighted` tier's nodes (`FixedRule::fields`) for the body CoM
/// they were solved for. Solving them (a maximum-entropy Newton) was a third of a floor-map
/// refresh; the fields depend on the CoM only, so the memo returns the same bits.
#[derive(Debug, Clone, Default)]
struct NodeFieldsMemo {
    /// The body CoM of `fields`; `None` before the first solve.
    body_com: Option<Vec2>,
    /// `FixedRule::fields` at `body_com`.
    fields: Option<NodeFields>,
}

impl NodeFieldsMemo {
    /// `rule.fields(scenario, body_com)`, solved only when `body_com` differs (in bits) from the
    /// memo's.
    fn get(&mut self, rule: &FixedRule, scenario: &Scenario, body_com: Vec2) -> Option<&NodeFields> {
        let same = |c: &Vec2| c.x.to_bits() == body_com.x.to_bits() && c.y.to_bits() == body_com.y.to_bits();
        if !self.body_com.as_ref().is_some_and(same) {
            self.fields = rule.fields(scenario, body_com);
            self.body_com = Some(body_com);
        }
        self.fields.as_ref()
    }
}

/// The scenario quantities `Episode::step` needs, converted once per model instead of every
/// step (the same arithmetic, so the same bits).
#[derive(Debug, Clone, Copy)]
struct StepConstants {
    dt: f64,
    h: f64,
    substeps: usize,
    heading_tol: f64,
    theta_min: f64,
    stop_rule: StopRule,
    min_valid_fraction: f64,
    phase_time_limit: f64,
    pusher: Pusher,
    time_weight: f64,
    error_weight: f64,
    diameter: f64,
    /// What the estimate's uncertainty depends on (`task/estimate.rs`).
    tolerances: Tolerances,
}

impl StepConstants {
    fn of(model: &Model) -> Self {
        let s = &model.scenario;
        StepConstants {
            dt: s.timing.dt_control,
            h: model.dt_physics(),
            substeps: model.substeps,
            heading_tol: s.task.heading_tol_deg.to_radians(),
            theta_min: s.task.theta_min_deg.to_radians(),
            stop_rule: s.task.stop_rule,
            min_valid_fraction: s.task.min_valid_fraction,
            phase_time_limit: s.task.phase_time_limit,
            pusher: Pusher::of(model),
            time_weight: s.reward.time_weight,
            error_weight: s.reward.error_weight,
            diameter: model.diameter,
            tolerances: Tolerances {
                theta_min: s.task.theta_min_deg.to_radians(),
                window: s.task.t_check,
                heading_tol: s.task.heading_tol_deg.to_radians(),
                mu_map: s.floor.mu_map.as_ref().map(|m| (m.amplitude, m.correlation_length)),
            },
        }
    }
}

/// One-entry memo of `f64::sin_cos`: the same argument gives the same bits, so reusing the
/// last result when the argument repeats (the yaw after a control step is the next step's
/// first substep's yaw; a held heading repeats its direction) changes nothing.
#[derive(Debug, Clone, Copy)]
struct TrigCache {
    angle: f64,
    sin: f64,
    cos: f64,
}

impl TrigCache {
    const EMPTY: TrigCache = TrigCache { angle: f64::NAN, sin: f64::NAN, cos: f64::NAN };

    #[inline]
    fn sin_cos(&mut self, angle: f64) -> (f64, f64) {
        // Bitwise: NaN never matches, and 0.0 and -0.0 stay apart.
        if angle.to_bits() != self.angle.to_bits() {
            let (s, c) = angle.sin_cos();
            *self = TrigCache { angle, sin: s, cos: c };
        }
        (self.sin, self.cos)
    }
}

/// [`rotate`] with the angle's `sin_cos` given.
#[inline]
fn rotate_sc(v: Vec2, (s, c): (f64, f64)) -> Vec2 {
    Vec2::new(c * v.x - s * v.y, s * v.x + c * v.y)
}

impl Episode {
    /// A new episode on `model`, seeded with `seed`, reset and ready to step.
    pub fn new(model: Arc<Model>, seed: u64) -> Result<Episode, ConfigError> {
        let mut episode = Self::unreset(model, seed);
        episode.reset(Some(seed), None)?;
        Ok(episode)
    }

    /// An episode on `model` with its streams seeded from `seed`, not yet reset.
    fn unreset(model: Arc<Model>, seed: u64) -> Episode {
        let state = Self::fresh_state(&model, seed);
        let body = model.nominal_body.clone();
        Self::with_derived(model, body, state)
    }

    /// The episode of `model`, `body` and `state`, with what is derived from them (the step
    /// constants, empty memos) computed afresh, as after a restore.
    fn with_derived(model: Arc<Model>, body: Body, state: State) -> Episode {
        let consts = StepConstants::of(&model);
        Episode {
            model,
            body,
            state,
            consts,
            yaw_trig: TrigCache::EMPTY,
            heading_trig: TrigCache::EMPTY,
            node_fields: NodeFieldsMemo::default(),
        }
    }

    /// Starts a new episode on another model (a payload family's next scenario, say): afterwards
    /// the episode is exactly `Episode::new(model, seed)` followed by `reset(Some(seed), com)`,
    /// state, streams and trajectory bit for bit, whatever it ran before. A refused reset (a
    /// `com` outside this model's shape) leaves the episode as it was.
    pub fn reset_on(&mut self, model: Arc<Model>, seed: u64, com: Option<Vec2>) -> Result<Observation, ConfigError> {
        let mut episode = Self::unreset(model, seed);
        let observation = episode.reset(Some(seed), com)?;
        *self = episode;
        Ok(observation)
    }

    fn fresh_state(model: &Model, seed: u64) -> State {
        let s = &model.scenario;
        State {
            body_com: Vec2::zeros(),
            friction_factor: 1.0,
            payload: PayloadState::at_rest(Vec2::zeros(), 0.0),
            time: 0.0,
            phase: 0,
            phase_start_time: 0.0,
            phase_start_yaw: 0.0,
            heading: 0.0,
            hold_anchor: 0.0,
            hold_start: 0.0,
            hold_start_position: [0.0, 0.0],
            window: StopWindow::new(window_capacity(s)),
            measurement: Measurement { pose: CentroidPose { x: 0.0, y: 0.0, yaw: 0.0 }, valid: true },
            rate: 0.0,
            mocap: Mocap::new(&s.sensing, stream(seed, streams::MOCAP_NOISE), stream(seed, streams::OCCLUSION)),
            slip: WheelSlip::new(&s.slip, stream(seed, streams::SLIP)),
            attitude: AttitudeCorrection::new(&s.attitude),
            attitude_perturbation: ForcePerturbation::NONE,
            pusher: PusherState::AT_REST,
            rng_com: stream(seed, streams::COM),
            rng_physics: stream(seed, streams::PHYSICS),
            lines: Vec::new(),
            result: None,
            steps: 0,
            floor: None,
        }
    }

    /// Starts a new episode. `seed` re-seeds every stream (`None` continues them; a wheel-slip
    /// event in progress ends with the episode either way); `com` fixes
    /// the body's CoM (payload frame, from the centroid \[m\]) for this episode, overriding
    /// `task.com_sampling` and `payload.com`.
    pub fn reset(&mut self, seed: Option<u64>, com: Option<Vec2>) -> Result<Observation, ConfigError> {
        let model = Arc::clone(&self.model);
        let s = &model.scenario;
        let mut state = match seed {
            Some(seed) => Self::fresh_state(&model, seed),
            None => {
                let mut st = Self::fresh_state(&model, 0);
                st.mocap = self.state.mocap.clone();
                // The slip stream continues, but an event in progress ends with its episode.
                st.slip = self.state.slip.clone();
                st.slip.reset();
                st.rng_com = self.state.rng_com.clone();
                st.rng_physics = self.state.rng_physics.clone();
                st.floor = self.state.floor.clone();
                st
            }
        };
        let (body_com, field) = match com {
            Some(c) => (c, "com"),
            None => match &s.task.com_sampling {
                Some(sampling) => {
                    // Uniform over the disk: r = R·sqrt(U), angle = 2π·U.
                    let u: f64 = state.rng_com.random();
                    let a: f64 = state.rng_com.random();
                    let r = sampling.radius * u.sqrt();
                    let (sa, ca) = (std::f64::consts::TAU * a).sin_cos();
                    (Vec2::new(r * ca, r * sa), "task.com_sampling")
                }
                None => (Vec2::new(s.payload.com[0], s.payload.com[1]), "payload.com"),
            },
        };
        crate::spec::check::finite_pair(field, [body_com.x, body_com.y])?;
        let mut body = model.body(body_com, field)?;
        if s.floor.mu_jitter > 0.0 {
            // Log-normal with unit mean: exp(σ·N − σ²/2).
            let n: f64 = StandardNormal.sample(&mut state.rng_physics);
            let sigma = s.floor.mu_jitter;
            state.friction_factor = (sigma * n - 0.5 * sigma * sigma).exp();
            body = body.with_friction_scaled(state.friction_factor);
        }
        state.body_com = body_com;
        // The payload starts at rest with its centroid at the world origin.
        state.payload = PayloadState::at_rest(rotate(body.mass.com, 0.0), 0.0);
        self.body = body;
        self.state = state;
        self.draw_floor_map(seed)?;
        self.begin_phase(true);
        Ok(self.observation())
    }

    fn begin_phase(&mut self, first: bool) {
        let pose = self.centroid_pose_cached();
        let st = &mut self.state;
        if first {
            st.measurement = st.mocap.reset(pose);
        }
        st.phase_start_time = st.time;
        st.phase_start_yaw = st.measurement.pose.yaw;
        st.heading = 0.0;
        st.hold_anchor = 0.0;
        st.hold_start = st.time;
        st.hold_start_position = [st.measurement.pose.x, st.measurement.pose.y];
        st.window.clear();
        st.rate = 0.0;
        st.attitude.reset();
        st.attitude_perturbation = ForcePerturbation::NONE;
        st.pusher = PusherState::AT_REST;
    }

    /// True pose of the payload frame (centroid), world frame; the yaw's `sin_cos` is memoised
    /// for the next physics substep.
    #[inline]
    fn centroid_pose_cached(&mut self) -> CentroidPose {
        let p = &self.state.payload;
        let c = p.position - rotate_sc(self.body.mass.com, self.yaw_trig.sin_cos(p.yaw));
        CentroidPose { x: c.x, y: c.y, yaw: p.yaw }
    }

    /// `substeps` physics steps under `push`, reusing the memoised `sin_cos` of the yaw.
    #[inline]
    fn physics(&mut self, push: Push, h: f64, substeps: usize) {
        self.refresh_floor_if_moved();
        // One body, push and h for all substeps: a substep that starts as the last one did
        // (a payload at rest that stays at rest) reuses its solve, bit for bit the same.
        let mut last = None;
        for _ in 0..substeps {
            let sc = self.yaw_trig.sin_cos(self.state.payload.yaw);
            dynamics::step_with_sin_cos(&mut self.state.payload, &self.body, push, h, sc, &mut last);
        }
    }

    /// One control step with the environments' normalised `action`: ±1 is a heading of
    /// ±[`HEADING_LIMIT`] from the inward normal, values outside \[-1, 1\] are clipped, and a
    /// non-finite action is refused by name (`action`). The Gymnasium envs step through this,
    /// so that the mapping from action to heading lives in one place.
    pub fn step_action(&mut self, action: f64) -> Result<StepOutcome, SimError> {
        let action = finite_input("action", action)?;
        // Clip, then scale, in this order: an action gives bit for bit the heading of the
        // recorded trajectories (the golden hashes). The action is finite here.
        let clipped = action.clamp(-1.0, 1.0);
        self.step(clipped * HEADING_LIMIT)
    }

    /// Whether an episode that has not terminated has run past `time_limit` \[s\] of simulated
    /// time: the envs' truncation rule (a terminated episode is never also truncated).
    pub fn past_time_limit(&self, time_limit: f64) -> bool {
        self.state.result.is_none() && self.state.time > time_limit
    }

    /// One control step with the agent's `heading` \[rad\] from the inward normal at the current
    /// attachment point, counter-clockwise; clipped to ±π/2. Non-finite headings are refused.
    pub fn step(&mut self, heading: f64) -> Result<StepOutcome, SimError> {
        finite_input("heading", heading)?;
        if self.state.result.is_some() {
            return Err(SimError::EpisodeOver);
        }
        let k = self.consts;
        let dt = k.dt;
        let heading = heading.clamp(-HEADING_LIMIT, HEADING_LIMIT);
        let slip = self.state.slip.step(dt);
        let pusher = k.pusher;
        let perturbation = pusher.perturbation(slip, self.state.attitude_perturbation);
        // The direction the robot delivers trails the commanded heading (`pusher.response`);
        // with no response it is the commanded heading itself.
        let delivered = pusher.respond(&mut self.state.pusher, heading);
        // The heading the stop rule judges: the command (`hold`) or what the robot delivers
        // (`spread`), the same bits when the robot responds at once.
        let judged = match k.stop_rule {
            StopRule::Hold => heading,
            StopRule::Spread => delivered,
        };
        {
            let st = &mut self.state;
            st.heading = heading;
            if (judged - st.hold_anchor).abs() > k.heading_tol {
                st.hold_anchor = judged;
                st.hold_start = st.time;
                st.hold_start_position = [st.measurement.pose.x, st.measurement.pose.y];
            }
        }
        let attachment = &self.model.attachments[self.state.phase];
        let point = attachment.point - self.body.mass.com;
        let direction =
            rotate_sc(attachment.inward_normal, self.heading_trig.sin_cos(delivered + perturbation.heading_offset));
        let push = pusher.push(&self.state.pusher, point, direction, perturbation.force_scale);
        let yaw_before = self.state.payload.yaw;
        let payload_before = self.state.payload;
        self.physics(push, k.h, k.substeps);
        if !self.state.payload.is_finite() {
            self.state.payload = payload_before;
            return Err(SimError::Diverged { what: "the payload's pose or velocity" });
        }
        let pose = self.centroid_pose_cached();
        if pusher.has_integral() {
            // The robot's odometry: the point's true speed along the direction it pushed.
            let sc = self.yaw_trig.sin_cos(self.state.payload.yaw);
            let v_along = point_speed_along(&self.state.payload, sc, point, direction);
            pusher.after_step(&mut self.state.pusher, v_along, dt);
        }
        let st = &mut self.state;
        st.time += dt;
        st.steps += 1;
        let previous_yaw = st.measurement.pose.yaw;
        st.measurement = st.mocap.measure(pose, dt);
        st.rate = if st.measurement.valid { (st.measurement.pose.yaw - previous_yaw) / dt } else { 0.0 };
        st.attitude_perturbation = st.attitude.step(st.payload.yaw - yaw_before, dt);
        st.window.push(st.measurement.pose.yaw, judged, st.measurement.valid);

        let mut reward = RewardTerms { error: 0.0, time: -k.time_weight * dt };
        let converged = self.converged();
        let timed_out = self.state.time - self.state.phase_start_time >= k.phase_time_limit - 1e-9;
        let mut phase_ended = false;
        if converged || timed_out {
            phase_ended = true;
            let settle = self.end_phase(converged);
            reward.time -= k.time_weight * settle;
            if let Some(result) = &self.state.result {
                reward.error = -k.error_weight * result.error.map_or(1.0, |e| (e / k.diameter).min(1.0));
            }
        }
        Ok(StepOutcome {
            observation: self.observation(),
            reward,
            terminated: self.state.result.is_some(),
            phase_ended,
        })
    }

    /// The agent-independent stop rule over the trailing window.
    fn converged(&self) -> bool {
        let k = &self.consts;
        let w = &self.state.window;
        if !w.is_full() || w.valid_fraction() < k.min_valid_fraction {
            return false;
        }
        let (hi, lo) = w.heading_extrema();
        if w.yaw_range() >= k.theta_min {
            return false;
        }
        match k.stop_rule {
            StopRule::Hold => {
                let tol = k.heading_tol;
                hi - self.state.heading <= tol && self.state.heading - lo <= tol
            }
            StopRule::Spread => hi - lo <= 2.0 * k.heading_tol,
        }
    }

    /// The heading of the line a phase ends on: the current command under `hold`; under
    /// `spread`, the middle of the delivered heading's span over the window for a converged
    /// phase ((h + h)/2 = h exactly, so a held heading is recorded as itself) and the last
    /// delivered heading for a timed-out one.
    fn line_heading(&self, converged: bool) -> f64 {
        let st = &self.state;
        match self.consts.stop_rule {
            StopRule::Hold => st.heading,
            StopRule::Spread if converged => {
                let (hi, lo) = st.window.heading_extrema();
                0.5 * (hi + lo)
            }
            StopRule::Spread => st.pusher.delivered_heading(),
        }
    }

    /// Records the phase's line; settles the payload and re-attaches, or finishes the episode.
    /// Returns the settling time \[s\].
    fn end_phase(&mut self, converged: bool) -> f64 {
        let model = Arc::clone(&self.model);
        let attachment = model.attachments[self.state.phase];
        let line_heading = self.line_heading(converged);
        let st = &mut self.state;
        let held = st.time - st.hold_start;
        let moved = Vec2::new(
            st.measurement.pose.x - st.hold_start_position[0],
            st.measurement.pose.y - st.hold_start_position[1],
        );
        st.lines.push(LineOfAction {
            point: attachment.point,
            direction: attachment.direction(line_heading),
            heading: line_heading,
            converged,
            duration: st.time - st.phase_start_time,
            speed: if held > 0.0 { moved.norm() / held } else { 0.0 },
            offset_sd: None,
        });
        if st.phase + 1 < model.attachments.len() {
            let settle = self.settle();
            self.state.phase += 1;
            self.begin_phase(false);
            settle
        } else {
            self.finish();
            0.0
        }
    }

    /// Lets the payload slide freely until it is at rest (exact stick makes that finite) or the
    /// settle limit passes, measuring every control step. Returns the time taken \[s\].
    fn settle(&mut self) -> f64 {
        let (dt, h, substeps) = (self.consts.dt, self.consts.h, self.consts.substeps);
        let settle_time_limit = self.model.scenario.task.settle_time_limit;
        let start = self.state.time;
        while !self.state.payload.is_at_rest() && self.state.time - start < settle_time_limit {
            self.physics(Push::None, h, substeps);
            let pose = self.centroid_pose_cached();
            self.state.time += dt;
            self.state.measurement = self.state.mocap.measure(pose, dt);
        }
        if !self.state.payload.is_at_rest() {
            // Re-attachment happens with the payload at rest: the robot holds it still.
            self.state.payload.velocity = Vec2::zeros();
            self.state.payload.omega = 0.0;
        }
        self.state.time - start
    }

    fn finish(&mut self) {
        let model = &self.model;
        let st = &self.state;
        let com_true = self.body.mass.com;
        // Only the lines the stop rule accepted carry information about the CoM: a phase that
        // ran out of time ends on whatever heading the agent last held (a do-nothing policy
        // holding ±90° leaves tangents, which meet at the centroid by symmetry, and scored a
        // near-perfect estimate on a centred CoM). Fewer than two accepted lines: no estimate.
        // `task.estimate_lines = "all"` (the `fast-push*` presets) counts every line.
        let used: Vec<usize> = (0..st.lines.len()).filter(|&i| model.line_in_estimate(&st.lines[i])).collect();
        let lines: Vec<(Vec2, Vec2)> = used.iter().map(|&i| (st.lines[i].point, st.lines[i].direction)).collect();
        let com_estimate = if lines.len() >= 2 { intersect_lines(&lines) } else { None };
        let error = com_estimate.map(|e| (e - com_true).norm());
        let error_pct = error.map(|e| 100.0 * e / model.diameter);
        let success = error_pct.is_some_and(|p| p < model.scenario.task.success_threshold_pct);
        let mut all_lines = st.lines.clone();
        let (mut com_covariance, mut com_in_region) = (None, None);
        if let Some(estimate) = com_estimate {
            // Only accepted lines have a stated band; a timed-out one (counted under
            // `estimate_lines = "all"`) leaves the estimate without a covariance.
            let samples: Vec<LineSample> = used
                .iter()
                .map(|&i| LineSample {
                    point: st.lines[i].point,
                    direction: st.lines[i].direction,
                    speed: st.lines[i].speed,
                })
                .collect();
            let sds = line_offset_sds(
                &self.body.contact,
                &model.grids.integration,
                &self.consts.tolerances,
                &samples,
                estimate,
            );
            let sds: Vec<Option<f64>> =
                used.iter().zip(sds).map(|(&i, sd)| sd.filter(|_| st.lines[i].converged)).collect();
            for (&i, sd) in used.iter().zip(&sds) {
                all_lines[i].offset_sd = *sd;
            }
            let directions: Vec<Vec2> = lines.iter().map(|(_, d)| *d).collect();
            com_covariance = intersection_covariance(&directions, &sds);
            com_in_region = com_covariance.as_ref().and_then(|c| in_region(estimate, c, com_true));
        }
        self.state.result = Some(EpisodeResult {
            com_true,
            com_estimate,
            error,
            error_pct,
            elapsed: st.time,
            phases_converged: st.lines.iter().filter(|l| l.converged).count(),
            lines: all_lines,
            success,
            com_covariance,
            com_in_region,
        });
    }

    /// The current observation.
    pub fn observation(&self) -> Observation {
        let st = &self.state;
        let task = &self.model.scenario.task;
        let yaw = st.measurement.pose.yaw;
        let window_start =
            if st.window.is_full() { st.window.oldest_yaw().unwrap_or(st.phase_start_yaw) } else { st.phase_start_yaw };
        let phases = self.model.attachments.len() as f64;
        let rotation = yaw - st.phase_start_yaw;
        Observation {
            rotation_since_phase_start: {
                let limit = self.model.rotation_observation_limit();
                rotation.clamp(-limit, limit)
            },
            rotation_over_window: yaw - window_start,
            rotation_rate: st.rate,
            heading: st.heading,
            heading_hold_fraction: ((st.time - st.hold_start) / task.t_check).clamp(0.0, 1.0),
            phase_fraction: st.phase as f64 / phases,
            valid: st.measurement.valid,
            phase_time_fraction: ((st.time - st.phase_start_time) / task.phase_time_limit).clamp(0.0, 1.0),
        }
    }

    /// The result, once the episode has ended.
    pub fn result(&self) -> Option<&EpisodeResult> {
        self.state.result.as_ref()
    }

    /// Whether the episode has ended.
    pub fn is_done(&self) -> bool {
        self.state.result.is_some()
    }

    /// True kinematic state of the payload (world frame, CoM).
    pub fn payload(&self) -> &PayloadState {
        &self.state.payload
    }

    /// The pusher's controller state: the PI regulator's integral and the delivered heading.
    pub fn pusher(&self) -> &PusherState {
        &self.state.pusher
    }

    /// The latest measurement.
    pub fn measurement(&self) -> &Measurement {
        &self.state.measurement
    }

    /// The body's physics this episode (mass properties, contact).
    pub fn body(&self) -> &Body {
        &self.body
    }

    /// The model this episode runs.
    pub fn model(&self) -> &Arc<Model> {
        &self.model
    }

    /// Index of the current phase.
    pub fn phase(&self) -> usize {
        self.state.phase
    }

    /// Simulated time since the episode began \[s\].
    pub fn time(&self) -> f64 {
        self.state.time
    }

    /// Control steps since the episode began ([`Episode::step`] calls that stepped).
    pub fn steps(&self) -> u64 {
        self.state.steps
    }

    /// The lines found so far.
    pub fn lines(&self) -> &[LineOfAction] {
        &self.state.lines
    }

    /// The full state (scenario included) as JSON; [`Episode::restore`] continues it bit for bit.
    pub fn snapshot(&self) -> String {
        let snap =
            Snapshot { version: SNAPSHOT_VERSION, scenario: self.model.scenario.clone(), state: self.state.clone() };
        serde_json::to_string(&snap).expect("episode state always serialises")
    }

    /// Restores a snapshot made by [`Episode::snapshot`]; a scenario in it that fails
    /// validation is [`SimError::SnapshotScenario`], naming the field.
    pub fn restore(text: &str) -> Result<Episode, SimError> {
        let snap: Snapshot = serde_json::from_str(text).map_err(|e| SimError::Snapshot { message: e.to_string() })?;
        if snap.version != SNAPSHOT_VERSION {
            return Err(SimError::Snapshot {
                message: format!("version {} (expected {SNAPSHOT_VERSION})", snap.version),
            });
        }
        let model = Model::new(snap.scenario).map_err(SimError::SnapshotScenario)?;
        Self::restore_on(Arc::new(model), snap.state)
    }

    /// Restores a snapshot onto an already-built model of the same scenario (cheaper).
    pub fn restore_with_model(model: Arc<Model>, text: &str) -> Result<Episode, SimError> {
        let snap: Snapshot = serde_json::from_str(text).map_err(|e| SimError::Snapshot { message: e.to_string() })?;
        if snap.scenario != model.scenario {
            return Err(SimError::Snapshot { message: "the snapshot's scenario differs from the model's".into() });
        }
        Self::restore_on(model, snap.state)
    }

    fn restore_on(model: Arc<Model>, state: State) -> Result<Episode, SimError> {
        // A snapshot is data from outside: check what indexing and the solver rely on.
        let bad = |what: &str| Err(SimError::Snapshot { message: format!("inconsistent state: {what}") });
        if state.phase >= model.attachments.len() {
            return bad("phase index beyond the attachment list");
        }
        let p = &state.payload;
        if ![p.position.x, p.position.y, p.yaw, p.velocity.x, p.velocity.y, p.omega, state.time]
            .iter()
            .all(|x| x.is_finite())
        {
            return bad("non-finite payload state or time");
        }
        if !(state.friction_factor.is_finite() && state.friction_factor > 0.0) {
            return bad("friction factor must be finite and > 0");
        }
        let f = state.attitude_perturbation;
        if !(f.force_scale.is_finite() && (0.0..=1.0).contains(&f.force_scale) && f.heading_offset.is_finite()) {
            return bad("attitude perturbation out of range");
        }
        if !state.pusher.is_finite() || state.pusher.integral().abs() > model.force_limit {
            return bad("pusher integral or delivered heading out of range");
        }
        let mut body = model.body(state.body_com, "com").map_err(|e| SimError::Snapshot { message: e.to_string() })?;
        if state.friction_factor != 1.0 {
            body = body.with_friction_scaled(state.friction_factor);
        }
        if !floor_state_consistent(&model, &state) {
            return bad("floor map missing, unexpected, or not drawn for floor.mu_map");
        }
        let mut episode = Self::with_derived(model, body, state);
        if episode.state.floor.is_some() {
            episode.body = episode.floor_body().map_err(|e| SimError::Snapshot { message: e.to_string() })?;
        }
        Ok(episode)
    }

    /// At reset, with `floor.mu_map` on: draws this episode's map from the floor stream (fresh
    /// from `seed`, else continued) and puts the body's friction on it at the current pose.
    fn draw_floor_map(&mut self, seed: Option<u64>) -> Result<(), ConfigError> {
        let model = Arc::clone(&self.model);
        let Some(spec) = &model.scenario.floor.mu_map else {
            return Ok(());
        };
        let mut rng = match (seed, self.state.floor.take()) {
            (Some(seed), _) => stream(seed, streams::FLOOR),
            (None, Some(previous)) => previous.rng,
            (None, None) => stream(0, streams::FLOOR),
        };
        let map = FloorMap::draw(spec, &mut rng);
        let refresh = self.centroid_pose_cached();
        self.state.floor = Some(FloorState { rng, map, refresh });
        self.body = self.floor_body()?;
        Ok(())
    }

    /// With `floor.mu_map` on: rebuilds the friction on the map when the payload has moved or
    /// turned past the refresh thresholds (`FloorMap::needs_refresh`) since the last rebuild.
    #[inline]
    fn refresh_floor_if_moved(&mut self) {
        if self.state.floor.is_none() {
            return;
        }
        let pose = self.centroid_pose_cached();
        let Some(floor) = &mut self.state.floor else { return };
        if floor.map.needs_refresh(floor.refresh, pose) {
            floor.refresh = pose;
            // Cannot fail: the CoM was accepted at reset, and μ enters no fallible step of
            // `Body::new`; should it ever, the previous friction stays.
            if let Ok(body) = self.floor_body() {
                self.body = body;
            }
        }
    }

    /// The body with its friction on the floor map at the last refresh pose, the per-episode
    /// friction factor on top (as at reset); mass properties are those of `model.body`.
    fn floor_body(&mut self) -> Result<Body, ConfigError> {
        let m = &self.model;
        let Some(floor) = &self.state.floor else {
            return m.body(self.state.body_com, "com");
        };
        let fixed = m.grids.fixed_rule(&m.scenario).and_then(|rule| {
            let fields = self.node_fields.get(rule, &m.scenario, self.state.body_com)?;
            Some(Body::on_fixed_rule(&m.scenario, rule, &floor.map.world_mu(rule, floor.refresh), fields))
        });
        let body = match fixed {
            Some(body) => body,
            None => {
                let grids = floor.map.world_grids(&m.grids, floor.refresh);
                Body::new(&m.scenario, &m.shape, &grids, self.state.body_com, "com")?
            }
        };
        let factor = self.state.friction_factor;
        Ok(if factor != 1.0 { body.with_friction_scaled(factor) } else { body })
    }
}

/// Whether a restored state's floor map agrees with the scenario's `floor.mu_map`.
fn floor_state_consistent(model: &Model, state: &State) -> bool {
    match (&model.scenario.floor.mu_map, &state.floor) {
        (None, None) => true,
        (Some(spec), Some(f)) => {
            f.map.matches(spec) && [f.refresh.x, f.refresh.y, f.refresh.yaw].iter().all(|v| v.is_finite())
        }
        _ => false,
    }
}

fn window_capacity(s: &Scenario) -> usize {
    (s.task.t_check / s.timing.dt_control).round() as usize + 1
}
