//! Typed errors of the core: invalid scenarios (naming the field) and refused simulation inputs.

use std::fmt;

/// The fields whose value is one of a few names, and the names (a unit test keeps them equal
/// to the enums'): a value of another JSON type gets a message that lists them, not serde's
/// "expected value at line 1 column 358" of text the Python package built.
pub const NAMED_VALUES: &[(&str, &[&str])] = &[
    ("floor.tier", &["grid", "ellipsoid", "cubature", "decoupled", "fast", "reweighted"]),
    ("pusher.mode", &["proportional", "regulated", "constant", "kinematic"]),
    ("task.estimate_lines", &["accepted", "all"]),
    ("task.stop_rule", &["hold", "spread"]),
];

/// A scenario that cannot be simulated, with the offending field named.
#[derive(Debug, Clone, PartialEq)]
pub enum ConfigError {
    /// The JSON text did not parse into a scenario (syntax, unknown field, wrong type).
    Parse {
        /// Dotted path of the field being read, e.g. `floor.mu` or `payload.com` (`scenario`
        /// for the document itself, e.g. a syntax error or a top level that is not an object).
        field: String,
        /// What was wrong there (serde's message, without a position in text the user may
        /// not have written; a syntax error keeps its line and column).
        message: String,
    },
    /// A field parsed but holds a value the simulator cannot accept.
    Invalid {
        /// Dotted path of the field, e.g. `payload.mass` or `attachments_deg[1]`.
        field: String,
        /// The offending value as written.
        value: String,
        /// What is allowed instead.
        reason: String,
    },
    /// A preset name that is not shipped.
    UnknownPreset {
        /// The name asked for.
        name: String,
        /// The names that exist.
        known: Vec<String>,
    },
}

impl ConfigError {
    /// Shorthand for [`ConfigError::Invalid`].
    pub fn invalid(field: impl Into<String>, value: impl fmt::Display, reason: impl Into<String>) -> Self {
        ConfigError::Invalid { field: field.into(), value: value.to_string(), reason: reason.into() }
    }

    /// The field this error is about: a dotted path (`floor.mu`), `scenario` for the document
    /// as a whole, `preset` for an unknown preset name.
    pub fn field(&self) -> Option<&str> {
        match self {
            ConfigError::Invalid { field, .. } | ConfigError::Parse { field, .. } => Some(field),
            ConfigError::UnknownPreset { .. } => Some("preset"),
        }
    }

    /// A parse error from serde_json at `path` (serde_path_to_error's `.`-joined path).
    pub fn parse(path: &str, error: &serde_json::Error) -> ConfigError {
        let field = if path.is_empty() || path == "." { "scenario".to_string() } else { path.to_string() };
        // Type and value errors carry the position in the JSON text; text built from a
        // dict by the Python package has positions the user never saw, and the path says more.
        let text = error.to_string();
        // serde_json reports a fixed-length array given too many elements (`[x, y, z]` for
        // `[x, y]`) as trailing characters inside that array.
        if field != "scenario" && text.starts_with("trailing characters") {
            return ConfigError::Parse { field, message: "too many elements for this fixed-length array".into() };
        }
        if let Some((_, names)) = NAMED_VALUES.iter().find(|(f, _)| *f == field) {
            if text.starts_with("expected value") || text.starts_with("invalid type") {
                let names: Vec<String> = names.iter().map(|n| format!("\"{n}\"")).collect();
                return ConfigError::Parse { field, message: format!("expected one of {}", names.join(", ")) };
            }
        }
        let message = match error.classify() {
            serde_json::error::Category::Syntax
            | serde_json::error::Category::Eof
            | serde_json::error::Category::Io => error.to_string(),
            serde_json::error::Category::Data => match text.rfind(" at line ") {
                Some(i) => text[..i].to_string(),
                None => text,
            },
        };
        ConfigError::Parse { field, message }
    }
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ConfigError::Parse { field, message } if field == "scenario" => write!(f, "scenario JSON: {message}"),
            ConfigError::Parse { field, message } => write!(f, "scenario field `{field}`: {message}"),
            ConfigError::Invalid { field, value, reason } => {
                write!(f, "scenario field `{field}` = {value}: {reason}")
            }
            ConfigError::UnknownPreset { name, known } => {
                write!(f, "unknown scenario preset {name:?}; known presets: {}", known.join(", "))
            }
        }
    }
}

impl std::error::Error for ConfigError {}

/// A simulation call that was refused; the simulation state is left unchanged.
#[derive(Debug, Clone, PartialEq)]
pub enum SimError {
    /// An input that must be a finite number was NaN or infinite.
    NonFinite {
        /// Which input.
        what: &'static str,
        /// Its value.
        value: f64,
    },
    /// An input outside the range the call accepts.
    OutOfRange {
        /// Which input.
        what: &'static str,
        /// Its value.
        value: f64,
        /// The accepted range, in words.
        range: String,
    },
    /// A step was asked of an episode that has already ended.
    EpisodeOver,
    /// A step produced a non-finite state (values at the edge of their ranges can overflow);
    /// the state is left as it was before the step.
    Diverged {
        /// What became non-finite.
        what: &'static str,
    },
    /// The interrupt check of [`crate::Simulator::set_interrupt`] (or of
    /// [`crate::robot::point_pusher::PointPusher::replay_interruptible`]) stopped a long call; the
    /// state is left as it was before the call.
    Interrupted,
    /// Buffer lengths of a batch call (or the seed list of a new batch) disagree with the
    /// batch size.
    BufferLength {
        /// Which buffer.
        what: &'static str,
        /// The length it must have.
        expected: usize,
        /// The length it has.
        actual: usize,
    },
    /// A snapshot that does not decode into a state of this version.
    Snapshot {
        /// serde_json's message.
        message: String,
    },
    /// A snapshot that decodes but whose scenario fails validation (hand-edited, or written by
    /// a version with other ranges): the scenario's own error, naming its field.
    SnapshotScenario(ConfigError),
    /// An index outside the batch.
    Index {
        /// The index asked for.
        index: usize,
        /// The batch size.
        len: usize,
    },
}

impl fmt::Display for SimError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SimError::NonFinite { what, value } => write!(f, "{what} must be finite, got {value}"),
            SimError::OutOfRange { what, value, range } => {
                write!(f, "{what} = {value} is outside {range}")
            }
            SimError::EpisodeOver => write!(f, "the episode has ended: call reset() before step()"),
            SimError::Interrupted => write!(f, "interrupted (the state is left as it was before this call)"),
            SimError::Diverged { what } => write!(
                f,
                "the simulation diverged: {what} became non-finite (the state is left as it was before this call; the scenario's values are too extreme to integrate)"
            ),
            SimError::BufferLength { what, expected, actual } => {
                write!(f, "{what} has length {actual}, expected {expected}")
            }
            SimError::Snapshot { message } => write!(f, "snapshot does not decode: {message}"),
            SimError::SnapshotScenario(e) => write!(f, "the snapshot's scenario is invalid: {e}"),
            SimError::Index { index, len } => {
                write!(f, "index {index} is outside the batch of {len}")
            }
        }
    }
}

impl std::error::Error for SimError {}
