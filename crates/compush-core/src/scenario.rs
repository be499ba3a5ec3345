//! The scenario: every parameter of a ComPush run as one serde type, loaded from JSON and validated once.
//!
//! Units: every field is SI (metres, kilograms, seconds, newtons) unless its name ends in
//! `_deg`, which marks an angle in degrees (the study's unit, kept at this edge because
//! people write these by hand). Inside the simulator everything is SI and radians.
//!
//! Defaults: every field has one, and the defaults are the `paper-sim` preset except
//! `pusher.mode` (default `regulated`; the study presets say `proportional`, the regulator they
//! were published with). Parameters the study does not give carry their reasoning in their doc
//! comment.

use serde::{Deserialize, Serialize};

use crate::check::{count_within, finite, finite_pair, non_negative, positive, within};
use crate::error::ConfigError;
use crate::family::PayloadFamilyRef;
use crate::floor_map::{MuMap, MAX_AMPLITUDE, MAX_FEATURES, MIN_CORRELATION_LENGTH};
use crate::geometry::{GeometryError, Shape, Vec2};
use crate::perturbation::{AttitudeSpec, SlipSpec};
use crate::sensing::SensingSpec;
pub use crate::support::SupportSpec;

/// One complete, self-contained description of a ComPush run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Scenario {
    /// Free-text name, e.g. the preset it came from. Default `"paper-sim"`.
    pub name: String,
    /// The pushed body.
    pub payload: PayloadSpec,
    /// Floor contact and friction.
    pub floor: FloorSpec,
    /// The pushing robot.
    pub pusher: PusherSpec,
    /// Attachment points, one search phase each, as polar angles of the boundary point seen
    /// from the payload's centroid, counter-clockwise from the payload's +x axis \[deg\].
    /// Default `[0, 90]` (the study's simulation; its experiment used `[180, 90]`). Two points
    /// 180° apart give parallel lines when the CoM is near the centroid; three or more make the
    /// estimate a least-squares intersection.
    pub attachments_deg: Vec<f64>,
    /// Time steps.
    pub timing: TimingSpec,
    /// The CoM-search task: stop rule and episode structure.
    pub task: TaskSpec,
    /// Motion-capture model. Default: ideal (no noise, no latency, no occlusion).
    pub sensing: SensingSpec,
    /// Wheel-slip model. Default: no slip.
    pub slip: SlipSpec,
    /// Attitude-correction model of the real robot. Default: disabled.
    pub attitude: AttitudeSpec,
    /// Reward weights.
    pub reward: RewardSpec,
}

impl Default for Scenario {
    fn default() -> Self {
        Scenario {
            name: "paper-sim".to_string(),
            payload: PayloadSpec::default(),
            floor: FloorSpec::default(),
            pusher: PusherSpec::default(),
            attachments_deg: vec![0.0, 90.0],
            timing: TimingSpec::default(),
            task: TaskSpec::default(),
            sensing: SensingSpec::default(),
            slip: SlipSpec::default(),
            attitude: AttitudeSpec::default(),
            reward: RewardSpec::default(),
        }
    }
}

/// The contact face's shape, in metres.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum ShapeSpec {
    /// A disk of the given radius \[m\].
    Disk {
        /// Radius \[m\]. The study's payload: 0.086 (172 mm diameter, 1/4 in acrylic).
        radius: f64,
    },
    /// An axis-aligned rectangle centred on the payload frame's origin.
    Rectangle {
        /// Extent along the payload's x axis \[m\].
        width: f64,
        /// Extent along the payload's y axis \[m\].
        height: f64,
    },
    /// Any simple polygon (convex or not), vertices in either winding \[m\]. The vertices are
    /// recentred on their area centroid, which becomes the payload frame's origin.
    Polygon {
        /// Vertices `[x, y]` \[m\], at least three, no self-intersection.
        vertices: Vec<[f64; 2]>,
    },
}

impl Default for ShapeSpec {
    fn default() -> Self {
        ShapeSpec::Disk { radius: 0.086 }
    }
}

/// A point mass placed on the payload (the study's experiment: a 100 g weight on the disk).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PointMassSpec {
    /// Mass \[kg\], > 0.
    pub mass: f64,
    /// Position from the centroid, payload frame \[m\]; must lie inside the shape.
    pub position: [f64; 2],
    /// Radius of the weight's round footprint \[m\], for its own inertia (½·m·r², a solid
    /// cylinder). Default 0 (a point).
    #[serde(default)]
    pub radius: f64,
}

/// The pushed body: shape and mass distribution.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PayloadSpec {
    /// Contact-face shape. Default: disk of radius 0.086 m.
    pub shape: ShapeSpec,
    /// Mass of the body itself, without `point_masses` \[kg\], > 0. Default 0.180 (the study's
    /// simulation); its experiment's disk was 0.165.
    pub mass: f64,
    /// Centre of mass of the body itself (without `point_masses`), from the centroid, payload
    /// frame \[m\]; must be strictly inside the shape. Default `[0, 0]` (uniform plate). An
    /// offset CoM is realised by the maximum-entropy areal density with that mean
    /// (`geometry::max_entropy_weights`), from which `Body::new` (`body.rs`) integrates the
    /// mass properties, inertia included.
    pub com: [f64; 2],
    /// Extra point masses; the total CoM then follows Eq. 1 of the study,
    /// `(m1·p1 + m2·p2) / (m1 + m2)`. Default none.
    pub point_masses: Vec<PointMassSpec>,
}

impl Default for PayloadSpec {
    fn default() -> Self {
        PayloadSpec { shape: ShapeSpec::default(), mass: 0.180, com: [0.0, 0.0], point_masses: Vec::new() }
    }
}

/// How floor friction is integrated over the contact patch.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FrictionTier {
    /// The patch as `floor.grid_cells` support elements across, Coulomb friction summed
    /// exactly over them: the fidelity tier.
    Grid,
    /// Ellipsoidal limit surface (Howe & Cutkosky 1996) about the centre of friction, with
    /// `f_max = Σ μ·p·dA` and `m_max = Σ μ·p·|r − r_cof|·dA` from the same pressure field.
    /// Exact at pure spin, but near pure translation it turns like a characteristic length
    /// `m_max/f_max` (57 mm on the uniform 86 mm disk) where Coulomb friction turns like R/2
    /// (43 mm): 1.78× too slowly per millimetre of moment arm, the quantity the CoM search
    /// measures. Kept for the v0 environments' reproducibility; use `cubature`.
    Ellipsoid,
    /// The friction field compressed to at most 28 point supports (chosen among the
    /// integration cells, positive weights) that reproduce its moments up to degree 6 about the
    /// CoM (Tchakaloff's theorem; `cubature.rs`), stepped by the grid tier's exact solver. Its
    /// turning rate is within 2 % of the grid tier's for moment arms up to 10 mm and within 10 %
    /// up to R/2 (`tests/fast_tier_turns_like_the_grid.rs`), with an eighth of the grid's
    /// elements: the fast tier for reinforcement learning.
    Cubature,
    /// The study's own reading of its simulation: translational Coulomb friction `f_max` at
    /// the CoM plus a separate rotational Coulomb friction about z, `m = Σ μ·p·|r − com|·dA`,
    /// each with exact stick (`D(ξ) = f_max·|u| + m·|ω|`, a cylindrical limit surface). A push
    /// whose moment about the CoM stays below `m` does not turn the payload at all.
    Decoupled,
}

/// Variation of the friction coefficient over the payload's underside (body frame).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum MuField {
    /// `μ(r) = floor.mu` everywhere: the centre of friction is the CoM (the study's assumption).
    Uniform,
    /// `μ(r) = floor.mu · (1 + gradient · r)`, r from the centroid \[m\]; must stay positive over
    /// the whole shape.
    Linear {
        /// Relative change of μ per metre along x and y \[1/m\].
        gradient: [f64; 2],
    },
    /// Two materials: `μ = floor.mu · ratio` where `r · (cos a, sin a) > 0`, `floor.mu` elsewhere.
    Halves {
        /// Direction a of the high-side normal, from the payload's +x axis \[deg\].
        angle_deg: f64,
        /// Friction ratio of that half, > 0.
        ratio: f64,
    },
}

/// Floor contact parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FloorSpec {
    /// Coulomb friction coefficient payload–floor, > 0. Default 0.12. The study does not give
    /// it; reasoning: the robot moves the payload at all only if `max_force > μ·m·g`, i.e.
    /// μ < 0.4 / (0.18 · 9.81) ≈ 0.23 for the simulated 180 g disk and μ < 0.4 / (0.265 · 9.81)
    /// ≈ 0.154 for the experiment's 265 g composite, which the real robot did push. 0.12
    /// (laser-cut acrylic on a smooth coated floor) leaves both margins positive.
    pub mu: f64,
    /// Friction integration tier. Default `cubature` (the fast tier that turns like the
    /// exact Coulomb patch); `grid` for fidelity checks; `ellipsoid` only to reproduce v0.
    pub tier: FrictionTier,
    /// Support elements across the larger side of the shape for the `grid` tier, 2..=128.
    /// Default 16 (about 200 elements on the disk; the spin-down rate is within 0.5 % of the
    /// continuum's there).
    pub grid_cells: usize,
    /// Grid resolution across the larger side used to integrate the mass and pressure fields
    /// (inertia, `m_max`, centre of friction), 8..=512. Default 32 (about 800 cells on the disk;
    /// inertia is exact for a uniform body at any resolution since each cell's own second
    /// moment is integrated, and `m_max` is within 0.1 % of its value at 128).
    pub integration_cells: usize,
    /// Variation of μ over the payload's underside. Default uniform.
    pub mu_field: MuField,
    /// Gravitational acceleration \[m/s²\], > 0. Default 9.81.
    pub gravity: f64,
    /// Per-episode spread of μ: each episode scales every friction bound by a log-normal factor
    /// of unit mean and this standard deviation of its logarithm, ≥ 0, drawn from the physics
    /// stream (domain randomisation). Default 0 (μ exactly as given).
    pub mu_jitter: f64,
    /// Variation of μ over the floor (world frame), a fresh random map each episode from its
    /// own stream (see `floor_map.rs`): `null` (off) or
    /// `{"amplitude": σ, "correlation_length": ℓ, "features": K}` with
    /// `μ_world(x) = μ·exp(σ·g(x) − σ²/2)`, g a unit-variance Gaussian random field of
    /// correlation length ℓ \[m\]; σ in \[0, 1\], ℓ ≥ 0.001 m, K in 1..=1024 (default 64).
    /// Multiplies `mu_field` and `mu_jitter`. Default `null`: the study's uniform floor.
    pub mu_map: Option<MuMap>,
    /// What carries the payload's weight (see `support.rs`): `{"kind": "max_entropy"}` (the
    /// whole face, the default), `{"kind": "points", "points": [[x, y], ...]}` (feet, payload
    /// frame from the centroid \[m\]; 3..=1024 of them, strictly inside the shape, the CoM strictly
    /// inside their convex hull) or `{"kind": "plate_and_point_masses"}` (each point mass
    /// pressing the floor where it stands). Every friction tier takes each kind.
    pub support: SupportSpec,
}

impl Default for FloorSpec {
    fn default() -> Self {
        FloorSpec {
            mu: 0.12,
            tier: FrictionTier::Cubature,
            grid_cells: 16,
            integration_cells: 32,
            mu_field: MuField::Uniform,
            gravity: 9.81,
            mu_jitter: 0.0,
            mu_map: None,
            support: SupportSpec::MaxEntropy,
        }
    }
}

/// How the robot turns its commanded speed (or force) into the push it delivers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PusherMode {
    /// P-only speed regulator, the behaviour before `pusher.mode` existed (bit for bit):
    /// force = clamp(`gain` · (`speed` − v), ±F_max), v the attachment point's speed along the
    /// push direction, F_max = min(`max_force`, traction limit). Known flaw: against a friction
    /// load F_friction the point moves at `speed` − F_friction/`gain`, not at `speed` (about
    /// 4 mm/s short of 0.03 m/s on `paper-sim`), and for `speed` below F_breakaway/`gain`
    /// (0.0042 m/s on `paper-sim`) the payload never moves at all. The study presets keep it
    /// so that their published trajectories (and the golden hash) stay as they are.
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
    /// h the physics step; see `pusher.rs`), unsaturated. Its speed error is force/gain, at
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
    /// `speed`; the v0 presets (`fast-push*`) say `"proportional"`, the behaviour they were
    /// published with.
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
    /// mm/s, from its time per line). v0 (`fast-push`) guessed 0.03.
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
    /// [`crate::point_pusher::PointPusher`] only: the rotary joint holds its point and does not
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
    fn validate(&self) -> Result<(), ConfigError> {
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

/// Time steps.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TimingSpec {
    /// Control (and measurement) period \[s\], > 0. Default 0.02 (50 Hz; motion capture runs at
    /// 100–240 Hz, so the measurement is never the bottleneck).
    pub dt_control: f64,
    /// Physics step \[s\], > 0, dividing `dt_control` into a whole number of substeps. Default
    /// 0.01 (2 substeps): after a 10 s off-CoM push (about 0.3 m) the end state is within
    /// 0.13 mm and 0.003° of the converged one (`tests/dt_convergence.rs`, docs/physics.md),
    /// far below the millimetre scale of CoM errors.
    pub dt_physics: f64,
}

impl Default for TimingSpec {
    fn default() -> Self {
        TimingSpec { dt_control: 0.02, dt_physics: 0.01 }
    }
}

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
    /// rotation no push reaches. Default `null`. The v0 environments clipped it at 2π, so that an
    /// agent differencing it went blind once a phase had turned the payload a full turn; their
    /// presets (`fast-push*`) set 2π to stay reproducible.
    pub rotation_observation_limit: Option<f64>,
    /// Which lines of action the CoM estimate intersects: `"accepted"` (the phases the stop rule
    /// ended; with fewer than two there is no estimate, the episode fails and takes the full
    /// error penalty) or `"all"` (timed-out phases too, on whatever heading the agent last
    /// held). Default `"accepted"`. `"all"` let a do-nothing policy score: holding ±90° on
    /// `paper-sim-3pt` with a centred CoM left three tangents meeting at the centroid; the v0
    /// presets (`fast-push*`) keep it so that their published numbers reproduce.
    pub estimate_lines: EstimateLines,
    /// Run a payload family's scenarios instead of this payload: `null` (the default) or
    /// `{"name": "unseen-v1", "split": "train"}` (a shipped family, `crates/compush-core/families/`,
    /// and `"train"` or `"test"`; see `family.rs`). The environments read it: each reset picks
    /// one of the split's scenarios (this scenario with the payload and floor drawn) and runs
    /// it ([`crate::Episode::reset_on`]); the split's scenarios are
    /// [`crate::family::PayloadFamily`]'s. An [`crate::Episode`] of this scenario itself runs its
    /// own payload.
    pub payload_family: Option<PayloadFamilyRef>,
    /// Which heading the stop rule judges, and how still it must be: `"hold"` (the default) or
    /// `"spread"` (see [`StopRule`]). The v2 presets (`paper-sim-v2`, `paper-lab-v2`) say
    /// `"spread"`; every earlier preset keeps `"hold"`, so its trajectories are unchanged.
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
    /// over the window: the v1 tolerance taken about the middle of the window's headings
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
    /// Every phase's line, timed-out ones included (v0).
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

/// The physical range `[min, max]` of every bounded parameter, with its unit. Lower bounds of
/// zero or positivity are checked where the field is; these add the ceilings (and floors above
/// zero) that keep a run finite: values a small-robot pushing experiment can have, far enough
/// out that no real setup is refused, close enough that the integration cannot overflow (a
/// 1e-300 kg payload pushed with 1e300 N gave NaN at the second step, and a `mu_jitter` of 40
/// drew friction factors that underflowed to 0 and made snapshots unloadable). A `[]` in a name
/// stands for every index. docs/physics.md lists the table (a test keeps the two in step).
pub const PHYSICAL_RANGES: &[(&str, f64, f64, &str)] = &[
    ("payload.mass", 1e-4, 1e3, "kg"),
    ("payload.com[]", -10.0, 10.0, "m"),
    ("payload.point_masses[].mass", 1e-6, 1e3, "kg"),
    ("payload.point_masses[].position[]", -10.0, 10.0, "m"),
    ("payload.point_masses[].radius", 0.0, 10.0, "m"),
    ("payload.shape.radius", 1e-3, 10.0, "m"),
    ("payload.shape.width", 1e-3, 10.0, "m"),
    ("payload.shape.height", 1e-3, 10.0, "m"),
    ("payload.shape.vertices[][]", -10.0, 10.0, "m"),
    ("floor.mu", 1e-4, 10.0, "1"),
    ("floor.gravity", 0.1, 100.0, "m/s²"),
    ("floor.mu_jitter", 0.0, 2.0, "1"),
    ("floor.mu_field.gradient[]", -1e3, 1e3, "1/m"),
    ("floor.mu_field.ratio", 1e-3, 1e3, "1"),
    ("floor.support.points[][]", -10.0, 10.0, "m"),
    ("pusher.max_force", 1e-6, 1e4, "N"),
    ("pusher.speed", 1e-6, 10.0, "m/s"),
    ("pusher.gain", 1e-6, 1e6, "N/(m/s)"),
    ("pusher.integral_time", 1e-3, 1e3, "s"),
    ("pusher.robot_mass", 1e-3, 1e3, "kg"),
    ("pusher.wheel_mu", 1e-4, 10.0, "1"),
    ("pusher.contact_mu", 0.0, 10.0, "1"),
    ("pusher.response.time_constant", 1e-4, 100.0, "s"),
    ("pusher.response.max_rate_deg", 1e-3, 1e6, "deg/s"),
    ("attachments_deg[]", -3600.0, 3600.0, "deg"),
    ("task.t_check", 1e-4, 1e4, "s"),
    ("task.theta_min_deg", 1e-6, 360.0, "deg"),
    ("task.theta_max_deg", 1e-6, 3600.0, "deg"),
    ("task.heading_tol_deg", 0.0, 90.0, "deg"),
    ("task.phase_time_limit", 1e-4, 1e5, "s"),
    ("task.settle_time_limit", 1e-4, 1e5, "s"),
    ("task.success_threshold_pct", 1e-6, 1e3, "%"),
    ("task.rotation_observation_limit", 1e-6, 1e6, "rad"),
    ("reward.error_weight", 0.0, 1e6, "1"),
    ("reward.time_weight", 0.0, 1e6, "1/s"),
    ("sensing.yaw_noise_deg", 0.0, 180.0, "deg"),
    ("sensing.position_noise", 0.0, 1.0, "m"),
    ("sensing.yaw_quantum_deg", 0.0, 90.0, "deg"),
    ("sensing.occlusion.mean_time_between", 1e-4, 1e5, "s"),
    ("sensing.occlusion.mean_duration", 1e-4, 1e5, "s"),
    ("slip.rate", 0.0, 1e3, "1/s"),
    ("slip.mean_duration", 1e-4, 1e3, "s"),
    ("slip.heading_error_deg", 0.0, 180.0, "deg"),
    ("attitude.linear_threshold_deg", 0.0, 180.0, "deg"),
    ("attitude.gain_a", 0.0, 1e3, "deg/s"),
    ("attitude.gain_b", 0.0, 10.0, "1"),
    ("attitude.gain_c", -1e3, 1e3, "deg"),
    ("attitude.max_rate_deg", 0.0, 1e5, "deg/s"),
    ("attitude.rate_scale", 1e-3, 1e3, "1"),
];

/// Most feet `floor.support.points` may list.
pub const MAX_SUPPORT_POINTS: usize = 1024;

/// Smallest accepted control step \[s\].
pub const MIN_DT_CONTROL: f64 = 1e-4;
/// Smallest accepted physics step \[s\].
pub const MIN_DT_PHYSICS: f64 = 1e-5;
/// Most control steps a phase, its window or its settling may span (keeps buffers and loops bounded).
pub const MAX_STEPS_PER_PHASE: f64 = 1e7;

/// The presets shipped with the crate, as `(name, JSON text)`.
pub const PRESETS: &[(&str, &str)] = &[
    ("paper-sim", include_str!("../presets/paper-sim.json")),
    ("paper-lab", include_str!("../presets/paper-lab.json")),
    ("paper-sim-v2", include_str!("../presets/paper-sim-v2.json")),
    ("paper-lab-v2", include_str!("../presets/paper-lab-v2.json")),
    ("paper-sim-3pt", include_str!("../presets/paper-sim-3pt.json")),
    ("fast-push", include_str!("../presets/fast-push.json")),
    ("fast-push-lab", include_str!("../presets/fast-push-lab.json")),
    ("fast-push-3pt", include_str!("../presets/fast-push-3pt.json")),
];

/// The fields whose value is one of a few names, and the names (a unit test keeps them equal
/// to the enums'): a value of another JSON type gets a message that lists them, not serde's
/// "expected value at line 1 column 358" of text the Python package built.
pub const NAMED_VALUES: &[(&str, &[&str])] = &[
    ("floor.tier", &["grid", "ellipsoid", "cubature", "decoupled"]),
    ("pusher.mode", &["proportional", "regulated", "constant", "kinematic"]),
    ("task.estimate_lines", &["accepted", "all"]),
    ("task.stop_rule", &["hold", "spread"]),
];

/// The scenario's fields that are structs (sections), which JSON must write as objects: serde
/// would also read one from an array, element by element (`floor.mu_map: [0.3, 0.1]`). A test
/// checks that every object of the presets is listed.
pub const STRUCT_FIELDS: &[&str] = &[
    "payload",
    "payload.shape",
    "floor",
    "floor.mu_field",
    "floor.mu_map",
    "floor.support",
    "pusher",
    "pusher.response",
    "timing",
    "task",
    "task.com_sampling",
    "task.payload_family",
    "reward",
    "sensing",
    "sensing.occlusion",
    "slip",
    "attitude",
];

/// The field inside an internally tagged section (`pusher.response`, `floor.mu_field`, ...)
/// that a type error at `path` is about: serde buffers such a section and reports the section
/// itself (`pusher.response` for `"time_constant": "x"`). The one entry besides `kind` whose
/// JSON value is the one the message quotes; `None` when it is not exactly one.
fn tagged_field(root: &serde_json::Value, path: &str, message: &str) -> Option<String> {
    let quoted = message.strip_prefix("invalid type: ")?.split(", expected").next()?;
    let mut section = Some(root);
    for key in path.split('.') {
        section = section.and_then(|v| v.get(key));
    }
    let object = section?.as_object()?;
    object.get("kind")?;
    let describe = |v: &serde_json::Value| match v {
        serde_json::Value::String(s) => format!("string {s:?}"),
        serde_json::Value::Bool(b) => format!("boolean `{b}`"),
        serde_json::Value::Null => "null".into(),
        serde_json::Value::Array(_) => "sequence".into(),
        serde_json::Value::Object(_) => "map".into(),
        serde_json::Value::Number(n) => {
            if n.is_f64() {
                format!("floating point `{n}`")
            } else {
                format!("integer `{n}`")
            }
        }
    };
    let mut hits = object.iter().filter(|(k, v)| k.as_str() != "kind" && describe(v) == quoted);
    let (key, _) = hits.next()?;
    if hits.next().is_some() {
        return None;
    }
    Some(format!("{path}.{key}"))
}

impl Scenario {
    /// Parses a scenario from JSON (unknown fields are errors) without validating values.
    pub fn from_json(text: &str) -> Result<Scenario, ConfigError> {
        // serde would also read a struct from a JSON array, field by field in order.
        if !text.trim_start().starts_with('{') {
            return Err(ConfigError::Parse {
                field: "scenario".into(),
                message: "a scenario must be a JSON object ({...})".into(),
            });
        }
        let mut reader = serde_json::Deserializer::from_str(text);
        let parsed: Result<Scenario, _> = serde_path_to_error::deserialize(&mut reader);
        let scenario = match parsed {
            Ok(scenario) => scenario,
            Err(e) => {
                let path = e.path().to_string();
                let value: Option<serde_json::Value> = serde_json::from_str(text).ok();
                let inner = value.as_ref().and_then(|v| tagged_field(v, &path, &e.inner().to_string()));
                return Err(ConfigError::parse(inner.as_deref().unwrap_or(&path), e.inner()));
            }
        };
        // Trailing characters after the object (serde_json's `end`).
        reader.end().map_err(|e| ConfigError::parse("", &e))?;
        // serde reads a struct from a JSON array too, field by field in order; a section that
        // is a struct must be written as an object (or null where it is optional).
        if let Ok(value) = serde_json::from_str::<serde_json::Value>(text) {
            for path in STRUCT_FIELDS {
                let mut at = Some(&value);
                for key in path.split('.') {
                    at = at.and_then(|v| v.get(key));
                }
                if let Some(v) = at.filter(|v| !(v.is_object() || v.is_null())) {
                    return Err(ConfigError::Parse {
                        field: (*path).into(),
                        message: format!("must be a JSON object ({{...}}), got {v}"),
                    });
                }
            }
            if let Some(masses) = value.pointer("/payload/point_masses").and_then(|v| v.as_array()) {
                if let Some(i) = masses.iter().position(|m| !m.is_object()) {
                    return Err(ConfigError::Parse {
                        field: format!("payload.point_masses[{i}]"),
                        message: format!("must be a JSON object ({{...}}), got {}", masses[i]),
                    });
                }
            }
        }
        Ok(scenario)
    }

    /// The scenario as pretty JSON.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("a scenario always serialises")
    }

    /// A shipped preset by name.
    pub fn preset(name: &str) -> Result<Scenario, ConfigError> {
        PRESETS
            .iter()
            .find(|(n, _)| *n == name)
            .ok_or_else(|| ConfigError::UnknownPreset {
                name: name.to_string(),
                known: PRESETS.iter().map(|(n, _)| n.to_string()).collect(),
            })
            .and_then(|(_, text)| Scenario::from_json(text))
    }

    /// The shape as geometry, or the error naming `payload.shape`.
    pub fn build_shape(&self) -> Result<Shape, ConfigError> {
        let shape_err =
            |e: GeometryError| ConfigError::invalid("payload.shape", shape_label(&self.payload.shape), e.to_string());
        match &self.payload.shape {
            ShapeSpec::Disk { radius } => {
                positive("payload.shape.radius", *radius, "m")?;
                Shape::disk(*radius).map_err(shape_err)
            }
            ShapeSpec::Rectangle { width, height } => {
                positive("payload.shape.width", *width, "m")?;
                positive("payload.shape.height", *height, "m")?;
                Shape::rectangle(*width, *height).map_err(shape_err)
            }
            ShapeSpec::Polygon { vertices } => {
                Shape::polygon(vertices.iter().map(|v| Vec2::new(v[0], v[1])).collect()).map_err(shape_err)
            }
        }
    }

    /// Checks every value that does not depend on derived geometry; `Model::new` checks the
    /// rest (CoM inside the shape, μ field positive over it).
    pub fn validate_values(&self) -> Result<(), ConfigError> {
        let p = &self.payload;
        positive("payload.mass", p.mass, "kg")?;
        finite_pair("payload.com", p.com)?;
        for (i, pm) in p.point_masses.iter().enumerate() {
            positive(&format!("payload.point_masses[{i}].mass"), pm.mass, "kg")?;
            finite_pair(&format!("payload.point_masses[{i}].position"), pm.position)?;
            non_negative(&format!("payload.point_masses[{i}].radius"), pm.radius, "m")?;
        }
        let f = &self.floor;
        positive("floor.mu", f.mu, "")?;
        positive("floor.gravity", f.gravity, "m/s²")?;
        non_negative("floor.mu_jitter", f.mu_jitter, "")?;
        count_within("floor.grid_cells", f.grid_cells, 2, 128, "")?;
        count_within("floor.integration_cells", f.integration_cells, 8, 512, "")?;
        match &f.mu_field {
            MuField::Uniform => {}
            MuField::Linear { gradient } => finite_pair("floor.mu_field.gradient", *gradient)?,
            MuField::Halves { angle_deg, ratio } => {
                finite("floor.mu_field.angle_deg", *angle_deg, "deg")?;
                positive("floor.mu_field.ratio", *ratio, "")?;
            }
        }
        if let Some(m) = &f.mu_map {
            non_negative("floor.mu_map.amplitude", m.amplitude, "")?;
            if m.amplitude > MAX_AMPLITUDE {
                return Err(ConfigError::invalid(
                    "floor.mu_map.amplitude",
                    m.amplitude,
                    format!("must be at most {MAX_AMPLITUDE} (the standard deviation of ln mu)"),
                ));
            }
            positive("floor.mu_map.correlation_length", m.correlation_length, "m")?;
            if m.correlation_length < MIN_CORRELATION_LENGTH {
                return Err(ConfigError::invalid(
                    "floor.mu_map.correlation_length",
                    m.correlation_length,
                    format!("must be at least {MIN_CORRELATION_LENGTH} m"),
                ));
            }
            count_within("floor.mu_map.features", m.features, 1, MAX_FEATURES, "")?;
        }
        if let SupportSpec::Points { points } = &f.support {
            if !(3..=MAX_SUPPORT_POINTS).contains(&points.len()) {
                return Err(ConfigError::invalid(
                    "floor.support.points",
                    format!("{} points", points.len()),
                    format!(
                        "needs 3..={MAX_SUPPORT_POINTS} feet (fewer than three cannot keep the payload from tipping)"
                    ),
                ));
            }
            for (i, q) in points.iter().enumerate() {
                finite_pair(&format!("floor.support.points[{i}]"), *q)?;
            }
        }
        self.pusher.validate()?;
        if self.attachments_deg.is_empty() {
            return Err(ConfigError::invalid("attachments_deg", "[]", "at least one attachment angle is needed"));
        }
        for (i, a) in self.attachments_deg.iter().enumerate() {
            finite(&format!("attachments_deg[{i}]"), *a, "deg")?;
        }
        let t = &self.timing;
        positive("timing.dt_control", t.dt_control, "s")?;
        positive("timing.dt_physics", t.dt_physics, "s")?;
        // Bounds that keep every loop and buffer finite: a 100 µs control step is far below any
        // robot's, a 10 µs physics step below any need of this model.
        if !(MIN_DT_CONTROL..=1.0).contains(&t.dt_control) {
            return Err(ConfigError::invalid(
                "timing.dt_control",
                t.dt_control,
                format!("must be in [{MIN_DT_CONTROL}, 1] s"),
            ));
        }
        if t.dt_physics < MIN_DT_PHYSICS {
            return Err(ConfigError::invalid(
                "timing.dt_physics",
                t.dt_physics,
                format!("must be at least {MIN_DT_PHYSICS} s"),
            ));
        }
        if t.dt_physics > t.dt_control {
            return Err(ConfigError::invalid(
                "timing.dt_physics",
                t.dt_physics,
                format!("must not exceed timing.dt_control = {}", t.dt_control),
            ));
        }
        let ratio = t.dt_control / t.dt_physics;
        if (ratio - ratio.round()).abs() > 1e-6 * ratio || ratio.round() > 10_000.0 {
            return Err(ConfigError::invalid(
                "timing.dt_physics",
                t.dt_physics,
                format!(
                    "must divide timing.dt_control = {} into a whole number of substeps (at most 10000)",
                    t.dt_control
                ),
            ));
        }
        let k = &self.task;
        positive("task.t_check", k.t_check, "s")?;
        positive("task.theta_min_deg", k.theta_min_deg, "deg")?;
        positive("task.theta_max_deg", k.theta_max_deg, "deg")?;
        if k.theta_max_deg <= k.theta_min_deg {
            return Err(ConfigError::invalid(
                "task.theta_max_deg",
                k.theta_max_deg,
                format!("must exceed task.theta_min_deg = {}", k.theta_min_deg),
            ));
        }
        non_negative("task.heading_tol_deg", k.heading_tol_deg, "deg")?;
        within("task.min_valid_fraction", k.min_valid_fraction, 0.0, 1.0, "")?;
        positive("task.phase_time_limit", k.phase_time_limit, "s")?;
        if k.phase_time_limit <= k.t_check {
            return Err(ConfigError::invalid(
                "task.phase_time_limit",
                k.phase_time_limit,
                format!("must exceed task.t_check = {}", k.t_check),
            ));
        }
        if k.t_check < t.dt_control {
            return Err(ConfigError::invalid(
                "task.t_check",
                k.t_check,
                format!("must be at least timing.dt_control = {}", t.dt_control),
            ));
        }
        positive("task.settle_time_limit", k.settle_time_limit, "s")?;
        for (field, value) in [
            ("task.t_check", k.t_check),
            ("task.phase_time_limit", k.phase_time_limit),
            ("task.settle_time_limit", k.settle_time_limit),
        ] {
            if value / t.dt_control > MAX_STEPS_PER_PHASE {
                return Err(ConfigError::invalid(
                    field,
                    value,
                    format!(
                        "is more than {MAX_STEPS_PER_PHASE:e} control steps of timing.dt_control = {} s",
                        t.dt_control
                    ),
                ));
            }
        }
        if let Some(s) = &k.com_sampling {
            positive("task.com_sampling.radius", s.radius, "m")?;
        }
        positive("task.success_threshold_pct", k.success_threshold_pct, "%")?;
        if let Some(family) = &k.payload_family {
            if !crate::family::FAMILIES.iter().any(|(name, _)| *name == family.name) {
                let known: Vec<&str> = crate::family::FAMILIES.iter().map(|(n, _)| *n).collect();
                return Err(ConfigError::invalid(
                    "task.payload_family.name",
                    &family.name,
                    format!("no such family; the shipped ones are {}", known.join(", ")),
                ));
            }
        }
        if let Some(limit) = k.rotation_observation_limit {
            positive("task.rotation_observation_limit", limit, "rad")?;
        }
        non_negative("reward.error_weight", self.reward.error_weight, "")?;
        non_negative("reward.time_weight", self.reward.time_weight, "1/s")?;
        self.sensing.validate("sensing")?;
        self.slip.validate("slip")?;
        self.attitude.validate("attitude")?;
        for (field, key, value) in self.ranged_values() {
            let &(_, lo, hi, unit) =
                PHYSICAL_RANGES.iter().find(|(k, ..)| *k == key).expect("every ranged value has its range");
            if !(value.is_finite() && (lo..=hi).contains(&value)) {
                return Err(ConfigError::invalid(field, value, format!("must be in [{lo}, {hi}] {unit}")));
            }
        }
        Ok(())
    }

    /// Every value [`PHYSICAL_RANGES`] bounds: `(field path, range key, value)`.
    fn ranged_values(&self) -> Vec<(String, &'static str, f64)> {
        let mut out: Vec<(String, &'static str, f64)> = Vec::new();
        let mut one = |field: String, key: &'static str, v: f64| out.push((field, key, v));
        let p = &self.payload;
        one("payload.mass".into(), "payload.mass", p.mass);
        for (i, c) in p.com.iter().enumerate() {
            one(format!("payload.com[{i}]"), "payload.com[]", *c);
        }
        for (i, pm) in p.point_masses.iter().enumerate() {
            one(format!("payload.point_masses[{i}].mass"), "payload.point_masses[].mass", pm.mass);
            for (j, x) in pm.position.iter().enumerate() {
                one(format!("payload.point_masses[{i}].position[{j}]"), "payload.point_masses[].position[]", *x);
            }
            one(format!("payload.point_masses[{i}].radius"), "payload.point_masses[].radius", pm.radius);
        }
        match &p.shape {
            ShapeSpec::Disk { radius } => one("payload.shape.radius".into(), "payload.shape.radius", *radius),
            ShapeSpec::Rectangle { width, height } => {
                one("payload.shape.width".into(), "payload.shape.width", *width);
                one("payload.shape.height".into(), "payload.shape.height", *height);
            }
            ShapeSpec::Polygon { vertices } => {
                for (i, v) in vertices.iter().enumerate() {
                    for (j, x) in v.iter().enumerate() {
                        one(format!("payload.shape.vertices[{i}][{j}]"), "payload.shape.vertices[][]", *x);
                    }
                }
            }
        }
        let f = &self.floor;
        one("floor.mu".into(), "floor.mu", f.mu);
        one("floor.gravity".into(), "floor.gravity", f.gravity);
        one("floor.mu_jitter".into(), "floor.mu_jitter", f.mu_jitter);
        match &f.mu_field {
            MuField::Uniform => {}
            MuField::Linear { gradient } => {
                for (j, g) in gradient.iter().enumerate() {
                    one(format!("floor.mu_field.gradient[{j}]"), "floor.mu_field.gradient[]", *g);
                }
            }
            MuField::Halves { ratio, .. } => one("floor.mu_field.ratio".into(), "floor.mu_field.ratio", *ratio),
        }
        if let SupportSpec::Points { points } = &f.support {
            for (i, q) in points.iter().enumerate() {
                for (j, x) in q.iter().enumerate() {
                    one(format!("floor.support.points[{i}][{j}]"), "floor.support.points[][]", *x);
                }
            }
        }
        let u = &self.pusher;
        for (key, v) in [
            ("pusher.max_force", u.max_force),
            ("pusher.speed", u.speed),
            ("pusher.gain", u.gain),
            ("pusher.integral_time", u.integral_time),
            ("pusher.robot_mass", u.robot_mass),
            ("pusher.wheel_mu", u.wheel_mu),
            ("pusher.contact_mu", u.contact_mu),
        ] {
            one(key.into(), key, v);
        }
        match u.response {
            PushResponse::None => {}
            PushResponse::Lag { time_constant } => {
                one("pusher.response.time_constant".into(), "pusher.response.time_constant", time_constant)
            }
            PushResponse::RateLimit { max_rate_deg } => {
                one("pusher.response.max_rate_deg".into(), "pusher.response.max_rate_deg", max_rate_deg)
            }
        }
        for (i, a) in self.attachments_deg.iter().enumerate() {
            one(format!("attachments_deg[{i}]"), "attachments_deg[]", *a);
        }
        let k = &self.task;
        for (key, v) in [
            ("task.t_check", k.t_check),
            ("task.theta_min_deg", k.theta_min_deg),
            ("task.theta_max_deg", k.theta_max_deg),
            ("task.heading_tol_deg", k.heading_tol_deg),
            ("task.phase_time_limit", k.phase_time_limit),
            ("task.settle_time_limit", k.settle_time_limit),
            ("task.success_threshold_pct", k.success_threshold_pct),
            ("reward.error_weight", self.reward.error_weight),
            ("reward.time_weight", self.reward.time_weight),
            ("sensing.yaw_noise_deg", self.sensing.yaw_noise_deg),
            ("sensing.position_noise", self.sensing.position_noise),
            ("sensing.yaw_quantum_deg", self.sensing.yaw_quantum_deg),
            ("slip.rate", self.slip.rate),
            ("slip.mean_duration", self.slip.mean_duration),
            ("slip.heading_error_deg", self.slip.heading_error_deg),
            ("attitude.linear_threshold_deg", self.attitude.linear_threshold_deg),
            ("attitude.gain_a", self.attitude.gain_a),
            ("attitude.gain_b", self.attitude.gain_b),
            ("attitude.gain_c", self.attitude.gain_c),
            ("attitude.max_rate_deg", self.attitude.max_rate_deg),
            ("attitude.rate_scale", self.attitude.rate_scale),
        ] {
            one(key.into(), key, v);
        }
        if let Some(limit) = k.rotation_observation_limit {
            one("task.rotation_observation_limit".into(), "task.rotation_observation_limit", limit);
        }
        if let Some(o) = &self.sensing.occlusion {
            one(
                "sensing.occlusion.mean_time_between".into(),
                "sensing.occlusion.mean_time_between",
                o.mean_time_between,
            );
            one("sensing.occlusion.mean_duration".into(), "sensing.occlusion.mean_duration", o.mean_duration);
        }
        out
    }
}

fn shape_label(s: &ShapeSpec) -> String {
    match s {
        ShapeSpec::Disk { radius } => format!("disk(radius={radius})"),
        ShapeSpec::Rectangle { width, height } => format!("rectangle({width} x {height})"),
        ShapeSpec::Polygon { vertices } => format!("polygon({} vertices)", vertices.len()),
    }
}
