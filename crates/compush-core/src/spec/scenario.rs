//! The scenario: every parameter of a ComPush run as one serde type, loaded from JSON and validated once.
//!
//! Units: every field is SI (metres, kilograms, seconds, newtons) unless its name ends in
//! `_deg`, which marks an angle in degrees (the study's unit, kept at this edge because
//! people write these by hand). Inside the simulator everything is SI and radians.
//!
//! Defaults: every field has one, and the defaults are the `paper-sim` preset's values.
//! Parameters the study does not give carry their reasoning in their doc comment.

use serde::{Deserialize, Serialize};

use super::check::finite;
use super::error::ConfigError;
use super::floor::{FloorSpec, MuField, SupportSpec};
use super::payload::{PayloadSpec, ShapeSpec};
use super::perturbation::{AttitudeSpec, SlipSpec};
use super::pusher::{PushResponse, PusherSpec};
use super::sensing::SensingSpec;
use super::task::{RewardSpec, TaskSpec};
use super::timing::TimingSpec;
use crate::geometry::Shape;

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

/// The presets shipped with the crate, as `(name, JSON text)`.
pub const PRESETS: &[(&str, &str)] = &[
    ("paper-sim", include_str!("../../presets/paper-sim.json")),
    ("paper-lab", include_str!("../../presets/paper-lab.json")),
    ("paper-sim-v2", include_str!("../../presets/paper-sim-v2.json")),
    ("paper-lab-v2", include_str!("../../presets/paper-lab-v2.json")),
    ("paper-sim-3pt", include_str!("../../presets/paper-sim-3pt.json")),
    ("fast-push", include_str!("../../presets/fast-push.json")),
    ("fast-push-lab", include_str!("../../presets/fast-push-lab.json")),
    ("fast-push-3pt", include_str!("../../presets/fast-push-3pt.json")),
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
        self.payload.shape.build()
    }

    /// Checks every value that does not depend on derived geometry, section by section in
    /// field order (the first failure is the one reported), then every value against
    /// [`PHYSICAL_RANGES`]; `Model::new` checks the rest (CoM inside the shape, μ field
    /// positive over it).
    pub fn validate_values(&self) -> Result<(), ConfigError> {
        self.payload.validate()?;
        self.floor.validate()?;
        self.pusher.validate()?;
        if self.attachments_deg.is_empty() {
            return Err(ConfigError::invalid("attachments_deg", "[]", "at least one attachment angle is needed"));
        }
        for (i, a) in self.attachments_deg.iter().enumerate() {
            finite(&format!("attachments_deg[{i}]"), *a, "deg")?;
        }
        self.timing.validate()?;
        self.task.validate(&self.timing)?;
        self.reward.validate()?;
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
