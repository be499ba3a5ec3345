//! `task.payload_family` and the family files: payload families as data, their limits and checks.
//!
//! A [`PayloadFamilySpec`] is data (`families/*.json`, one file per shipped family): ranges and
//! probabilities for the payload's shape, mass and CoM and the floor's μ, μ field and support.
//! Drawing scenarios from it needs the model and lives with the runners.

use serde::{Deserialize, Serialize};

use super::check::{count_within, non_negative, ordered_count_range, ordered_range, positive, within};
use super::error::ConfigError;

/// The families shipped with the crate, as `(name, JSON text)`.
pub const FAMILIES: &[(&str, &str)] = &[("unseen-v1", include_str!("../../families/unseen-v1.json"))];

/// Most scenarios a split may hold.
pub const MAX_SPLIT: usize = 1 << 16;
/// Most vertices of a generated polygon.
pub const MAX_GENERATED_VERTICES: usize = 64;
/// Most feet of a drawn support.
pub const MAX_DRAWN_FEET: usize = 16;

/// The two splits of a family.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Split {
    /// The scenarios an agent may train on.
    Train,
    /// The held-out scenarios it is scored on.
    Test,
}

impl Split {
    /// `"train"` or `"test"`.
    pub fn as_str(self) -> &'static str {
        match self {
            Split::Train => "train",
            Split::Test => "test",
        }
    }

    /// The split named `name` (`"train"` or `"test"`).
    pub fn parse(name: &str) -> Option<Split> {
        match name {
            "train" => Some(Split::Train),
            "test" => Some(Split::Test),
            _ => None,
        }
    }
}

impl std::fmt::Display for Split {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// `task.payload_family`: a shipped family and the split whose scenarios the environments run.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PayloadFamilyRef {
    /// Name of a shipped family ([`FAMILIES`]), e.g. `"unseen-v1"`.
    pub name: String,
    /// `"train"` or `"test"`.
    pub split: Split,
}

/// A family of payloads and floors; every field has a default (the `unseen-v1` family's value).
/// Lengths in metres, masses in kilograms; a `[low, high]` pair is drawn uniformly.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PayloadFamilySpec {
    /// Free-text name; a drawn scenario is named `name:seed` (the draw seed in hex). Default
    /// `"unseen-v1"`.
    pub name: String,
    /// Seed of the splits: it alone fixes which scenarios `train` and `test` hold
    /// ([`PayloadFamilySpec::split_seed`]). Default 12; another seed gives other splits.
    pub seed: u64,
    /// Scenarios in the train split, 1..=65536. Default 256.
    pub n_train: usize,
    /// Scenarios in the test split, 1..=65536. Default 64: a 64-episode evaluation runs each
    /// once.
    pub n_test: usize,
    /// The shapes.
    pub shape: ShapeFamily,
    /// The payload's mass \[kg\], in \[1e-4, 1e3\]. Default `[0.10, 0.25]` (the study's disk: 0.18).
    pub mass: [f64; 2],
    /// The floor's friction coefficient, in \[1e-4, 10\]. Default `[0.08, 0.16]` (the study's
    /// floor, as identified: 0.12).
    pub mu: [f64; 2],
    /// How μ varies over the payload's underside.
    pub mu_field: MuFieldFamily,
    /// What carries the payload's weight.
    pub support: SupportFamily,
    /// Where the CoM is.
    pub com: ComFamily,
    /// Largest breakaway load of a push through the CoM, `μ·(largest μ-field factor)·m·g`, as a
    /// fraction of the force the robot can deliver (`min(pusher.max_force, traction limit)` of
    /// the base), in (0, 1]. Default 0.75: the study's disk needs 0.53 of its 0.4 N, and a
    /// payload at 1 would only just break away, leaving nothing for the regulator.
    pub max_load_fraction: f64,
}

impl Default for PayloadFamilySpec {
    fn default() -> Self {
        PayloadFamilySpec {
            name: "unseen-v1".into(),
            seed: 12,
            n_train: 256,
            n_test: 64,
            shape: ShapeFamily::default(),
            mass: [0.10, 0.25],
            mu: [0.08, 0.16],
            mu_field: MuFieldFamily::default(),
            support: SupportFamily::default(),
            com: ComFamily::default(),
            max_load_fraction: 0.75,
        }
    }
}

/// The shape kinds, their weights and sizes.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ShapeFamily {
    /// Disks.
    pub disk: DiskFamily,
    /// Axis-aligned rectangles.
    pub rectangle: RectangleFamily,
    /// Star-shaped polygons.
    pub polygon: PolygonFamily,
}

/// Disks of a radius range.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DiskFamily {
    /// Relative weight of the kind, ≥ 0 (the kinds' weights must not all be 0). Default 1.
    pub weight: f64,
    /// Radius \[m\], in \[1e-3, 10\]. Default `[0.06, 0.11]` (the study's: 0.086).
    pub radius: [f64; 2],
}

impl Default for DiskFamily {
    fn default() -> Self {
        DiskFamily { weight: 1.0, radius: [0.06, 0.11] }
    }
}

/// Axis-aligned rectangles: the long side and the aspect drawn, then which axis is long (even odds).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RectangleFamily {
    /// Relative weight of the kind, ≥ 0. Default 1.
    pub weight: f64,
    /// The longer side \[m\], in \[1e-3, 10\]. Default `[0.12, 0.22]`.
    pub long_side: [f64; 2],
    /// Long side over short side, in \[1, 100\]. Default `[1, 2]`.
    pub aspect: [f64; 2],
}

impl Default for RectangleFamily {
    fn default() -> Self {
        RectangleFamily { weight: 1.0, long_side: [0.12, 0.22], aspect: [1.0, 2.0] }
    }
}

/// Star-shaped polygons from a seeded generator: `n` vertices at polar angles
/// `a0 + (k + angle_jitter·(u_k − ½))·2π/n` (a0 uniform, so the orientation is random) and radii
/// `r0·(1 + radius_jitter·(2v_k − 1))`, u and v uniform on \[0, 1). With the angles increasing the
/// polygon is simple; with probability `convex` its convex hull is taken instead.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PolygonFamily {
    /// Relative weight of the kind, ≥ 0. Default 2 (the kind with the most variety).
    pub weight: f64,
    /// Number of vertices n, in 3..=64. Default `[3, 10]`.
    pub vertices: [usize; 2],
    /// The mean radius r0 \[m\], in \[1e-3, 10\]. Default `[0.06, 0.11]`.
    pub radius: [f64; 2],
    /// Relative spread of the vertex radii about r0, in \[0, 0.9\]. Default 0.4 (radii within
    /// ±40 %: about half the outlines before the hull have a dent; never spikes).
    pub radius_jitter: f64,
    /// Spread of the vertex angles as a fraction of the angular step 2π/n, in \[0, 0.9\]. Default 0.4.
    pub angle_jitter: f64,
    /// Probability that the convex hull of the vertices is taken, in \[0, 1\]. Default 0.4.
    pub convex: f64,
}

impl Default for PolygonFamily {
    fn default() -> Self {
        PolygonFamily {
            weight: 2.0,
            vertices: [3, 10],
            radius: [0.06, 0.11],
            radius_jitter: 0.4,
            angle_jitter: 0.4,
            convex: 0.4,
        }
    }
}

/// The μ fields (see `floor.mu_field`), their weights, and how strong a non-uniform one may be.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MuFieldFamily {
    /// Relative weight of a uniform μ (centre of friction at the CoM), ≥ 0. Default 2.
    pub uniform: f64,
    /// Relative weight of a linear gradient, ≥ 0: direction uniform, strength uniform up to
    /// `max_variation` at the outline's farthest vertex. Default 1.
    pub linear: f64,
    /// Relative weight of two halves, ≥ 0: the dividing line through the centroid at a uniform
    /// angle, the log of the ratio uniform in ±ln(1 + `max_variation`). Default 1.
    pub halves: f64,
    /// Largest relative change of μ a non-uniform field makes, in \[0, 0.9\] (μ stays positive).
    /// Default 0.2: it moves the centre of friction a few millimetres off the CoM, an error
    /// floor no search beats (the lab track's floor map does the same).
    pub max_variation: f64,
}

impl Default for MuFieldFamily {
    fn default() -> Self {
        MuFieldFamily { uniform: 2.0, linear: 1.0, halves: 1.0, max_variation: 0.2 }
    }
}

/// The supports (see `floor.support`): the whole face, or feet.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SupportFamily {
    /// Probability that the payload stands on feet, in \[0, 1\]; otherwise its face carries it
    /// (`max_entropy`). Default 0.25.
    pub feet: f64,
    /// Number of feet, in 3..=16. Default `[3, 5]`.
    pub count: [usize; 2],
    /// Each foot's distance from the centroid as a fraction of the boundary's there, along
    /// rays evenly spaced from a uniform angle, in \[0.05, 0.95\]. Default `[0.6, 0.9]`.
    pub reach: [f64; 2],
}

impl Default for SupportFamily {
    fn default() -> Self {
        SupportFamily { feet: 0.25, count: [3, 5], reach: [0.6, 0.9] }
    }
}

/// Where the CoM may be.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ComFamily {
    /// The CoM is drawn uniformly over the shape scaled by this about its centroid, in (0, 1].
    /// Default 0.4 (on the study's disk: within 0.4·R = 34 mm; `ComPush-v1` draws within R/3).
    pub spread: f64,
    /// Least distance of the CoM from the edge and from the feet's hull, and of the centroid
    /// from every polygon edge's line \[m\], in \[0, 1\]. Default 0.01.
    pub edge_margin: f64,
    /// Largest angle between an attachment point's inward normal and the line from it to the
    /// CoM \[deg\], in (0, 90\]: the line of action must be a heading the robot can hold, away
    /// from the ±90° tangents. Default 60.
    pub max_heading_deg: f64,
}

impl Default for ComFamily {
    fn default() -> Self {
        ComFamily { spread: 0.4, edge_margin: 0.01, max_heading_deg: 60.0 }
    }
}

/// SplitMix64's finaliser: a bijection of u64 that spreads every input bit over the output.
fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

impl PayloadFamilySpec {
    /// A shipped family by name ([`FAMILIES`]).
    pub fn named(name: &str) -> Result<PayloadFamilySpec, ConfigError> {
        let (_, text) = FAMILIES.iter().find(|(n, _)| *n == name).ok_or_else(|| {
            let known: Vec<&str> = FAMILIES.iter().map(|(n, _)| *n).collect();
            ConfigError::invalid("family", name, format!("no such family; the shipped ones are {}", known.join(", ")))
        })?;
        PayloadFamilySpec::from_json(text)
    }

    /// Parses and validates a family from JSON (unknown fields are errors); errors name the
    /// field as `family.…`.
    pub fn from_json(text: &str) -> Result<PayloadFamilySpec, ConfigError> {
        if !text.trim_start().starts_with('{') {
            return Err(ConfigError::Parse {
                field: "family".into(),
                message: "a family must be a JSON object ({...})".into(),
            });
        }
        let mut reader = serde_json::Deserializer::from_str(text);
        let spec: PayloadFamilySpec = serde_path_to_error::deserialize(&mut reader).map_err(|e| {
            let path = e.path().to_string();
            let field = if path.is_empty() || path == "." { "family".to_string() } else { format!("family.{path}") };
            ConfigError::parse(&field, e.inner())
        })?;
        reader.end().map_err(|e| ConfigError::parse("family", &e))?;
        spec.validate()?;
        Ok(spec)
    }

    /// The family as pretty JSON.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("a family always serialises")
    }

    /// Checks every field; the error names it (`family.shape.disk.radius[1]`).
    pub fn validate(&self) -> Result<(), ConfigError> {
        count_within("family.n_train", self.n_train, 1, MAX_SPLIT, "")?;
        count_within("family.n_test", self.n_test, 1, MAX_SPLIT, "")?;
        let s = &self.shape;
        let weights = [s.disk.weight, s.rectangle.weight, s.polygon.weight];
        for (field, w) in ["disk", "rectangle", "polygon"].iter().zip(weights) {
            non_negative(&format!("family.shape.{field}.weight"), w, "")?;
        }
        if weights.iter().sum::<f64>() <= 0.0 {
            return Err(ConfigError::invalid(
                "family.shape",
                "all weights 0",
                "at least one shape kind needs a weight > 0",
            ));
        }
        ordered_range("family.shape.disk.radius", s.disk.radius, 1e-3, 10.0, "m")?;
        ordered_range("family.shape.rectangle.long_side", s.rectangle.long_side, 1e-3, 10.0, "m")?;
        ordered_range("family.shape.rectangle.aspect", s.rectangle.aspect, 1.0, 100.0, "")?;
        ordered_count_range("family.shape.polygon.vertices", s.polygon.vertices, 3, MAX_GENERATED_VERTICES)?;
        ordered_range("family.shape.polygon.radius", s.polygon.radius, 1e-3, 10.0, "m")?;
        within("family.shape.polygon.radius_jitter", s.polygon.radius_jitter, 0.0, 0.9, "")?;
        within("family.shape.polygon.angle_jitter", s.polygon.angle_jitter, 0.0, 0.9, "")?;
        within("family.shape.polygon.convex", s.polygon.convex, 0.0, 1.0, "")?;
        ordered_range("family.mass", self.mass, 1e-4, 1e3, "kg")?;
        ordered_range("family.mu", self.mu, 1e-4, 10.0, "")?;
        let f = &self.mu_field;
        for (field, w) in [("uniform", f.uniform), ("linear", f.linear), ("halves", f.halves)] {
            non_negative(&format!("family.mu_field.{field}"), w, "")?;
        }
        if f.uniform + f.linear + f.halves <= 0.0 {
            return Err(ConfigError::invalid(
                "family.mu_field",
                "all weights 0",
                "at least one μ field needs a weight > 0",
            ));
        }
        within("family.mu_field.max_variation", f.max_variation, 0.0, 0.9, "")?;
        within("family.support.feet", self.support.feet, 0.0, 1.0, "")?;
        ordered_count_range("family.support.count", self.support.count, 3, MAX_DRAWN_FEET)?;
        ordered_range("family.support.reach", self.support.reach, 0.05, 0.95, "")?;
        positive("family.com.spread", self.com.spread, "")?;
        within("family.com.spread", self.com.spread, 0.0, 1.0, "")?;
        within("family.com.edge_margin", self.com.edge_margin, 0.0, 1.0, "m")?;
        positive("family.com.max_heading_deg", self.com.max_heading_deg, "deg")?;
        within("family.com.max_heading_deg", self.com.max_heading_deg, 0.0, 90.0, "deg")?;
        positive("family.max_load_fraction", self.max_load_fraction, "")?;
        within("family.max_load_fraction", self.max_load_fraction, 0.0, 1.0, "")?;
        Ok(())
    }

    /// Number of scenarios in `split`.
    pub fn split_len(&self, split: Split) -> usize {
        match split {
            Split::Train => self.n_train,
            Split::Test => self.n_test,
        }
    }

    /// The draw seed of scenario `index` of `split`: `mix(seed) XOR (2·index + split)`, with
    /// `split` 0 for train and 1 for test. For a fixed `seed` the map from `(split, index)` is
    /// one to one, so the two splits never share a seed.
    pub fn split_seed(&self, split: Split, index: usize) -> u64 {
        let tag = match split {
            Split::Train => 0,
            Split::Test => 1,
        };
        mix(self.seed) ^ ((index as u64) << 1 | tag)
    }
}
