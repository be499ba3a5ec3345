//! Payload families: a seeded generator of payloads and floors over a base scenario, with a fixed
//! train split and a disjoint, held-out test split (the unseen-payloads track).
//!
//! A [`PayloadFamilySpec`] is data (`families/*.json`, one file per shipped family): ranges and
//! probabilities for the payload's shape (disks, axis-aligned rectangles, and star-shaped
//! polygons, convex or not, from a seeded generator), its mass and CoM, and the floor's μ, μ
//! field and support. [`PayloadFamilySpec::draw`] turns a base scenario and a draw seed into one
//! complete scenario, a pure function of the three: the base keeps everything it says about the
//! robot, the timing, the task, the sensing and the noise models, and the draw replaces the
//! payload (`payload`, all of it) and `floor.mu`, `floor.mu_field` and `floor.support` (the
//! other floor fields, the friction tier among them, stay the base's). The CoM is part of the
//! draw (`payload.com`, fixed per scenario; `task.com_sampling` is switched off).
//!
//! Every draw validates: a candidate that fails a check of its own (below) or [`Model::new`] is
//! thrown away and the next one is drawn from the same stream, so the scenario of a seed is
//! always the same. The checks keep the task well posed on every shape:
//!
//! - a polygon is star-shaped about its area centroid (the payload frame's origin), the
//!   centroid at least `com.edge_margin` inside every edge's line, so that each attachment ray
//!   from the centroid meets the edge once and the inward normal faces the inside;
//! - the CoM lies inside the shape, at least `com.edge_margin` from the edge (and inside the
//!   feet's convex hull by as much), and from every attachment point the line to it is within
//!   `com.max_heading_deg` of the inward normal, inside the ±90° the robot's heading can take;
//! - the robot can push it: `μ·(largest μ-field factor)·m·g ≤ max_load_fraction ·
//!   min(pusher.max_force, traction limit)`.
//!
//! **Splits.** Scenario `i` of a split is `draw(base, split_seed(split, i))`, where
//! [`PayloadFamilySpec::split_seed`] mixes the family's `seed` with `(i, split)` injectively: the
//! splits are fixed by `seed` alone, and no seed (so no draw) is ever in both. A benchmark
//! trains on `train` and is scored on `test` only.
//!
//! [`PayloadFamily`] holds a spec and a base with the [`Model`] of every scenario of both
//! splits, each built on first use and then shared (building is about a millisecond).

use std::f64::consts::TAU;
use std::sync::{Arc, OnceLock};

use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::check::{count_within, non_negative, ordered_count_range, ordered_range, positive, within};
use crate::error::ConfigError;
use crate::geometry::{convex_hull, Shape, Vec2};
use crate::model::Model;
use crate::perturbation::traction_limit;
use crate::scenario::{MuField, Scenario, ShapeSpec, SupportSpec};

/// The families shipped with the crate, as `(name, JSON text)`.
pub const FAMILIES: &[(&str, &str)] = &[("unseen-v1", include_str!("../families/unseen-v1.json"))];

/// Most scenarios a split may hold.
pub const MAX_SPLIT: usize = 1 << 16;
/// Most vertices of a generated polygon.
pub const MAX_GENERATED_VERTICES: usize = 64;
/// Most feet of a drawn support.
pub const MAX_DRAWN_FEET: usize = 16;
/// Candidates a draw tries before it gives up (a spec whose checks almost never pass).
pub const MAX_CANDIDATES: usize = 256;
/// CoM positions a candidate tries before it is thrown away.
const COM_TRIES: usize = 64;
/// Stream id of a draw's ChaCha8 stream (of the draw seed; no episode stream is seeded with it).
const DRAW_STREAM: u64 = 0x4641_4d49_4c59; // "FAMILY"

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
    /// ([`PayloadFamilySpec::split_seed`]). Default 12 (the issue that asked for the track).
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

fn u01(rng: &mut ChaCha8Rng) -> f64 {
    rng.random::<f64>()
}

/// Uniform on `[r[0], r[1])` (`r[0]` when they are equal).
fn uniform(rng: &mut ChaCha8Rng, r: [f64; 2]) -> f64 {
    r[0] + (r[1] - r[0]) * u01(rng)
}

/// Uniform on `r[0]..=r[1]`.
fn uniform_count(rng: &mut ChaCha8Rng, r: [usize; 2]) -> usize {
    let span = r[1] - r[0] + 1;
    r[0] + ((u01(rng) * span as f64) as usize).min(span - 1)
}

/// Index drawn with probability proportional to `weights` (not all 0).
fn pick(rng: &mut ChaCha8Rng, weights: &[f64]) -> usize {
    let total: f64 = weights.iter().sum();
    let mut u = u01(rng) * total;
    for (i, w) in weights.iter().enumerate() {
        if u < *w {
            return i;
        }
        u -= w;
    }
    // Rounding at the top end: the last kind with weight.
    weights.iter().rposition(|w| *w > 0.0).unwrap_or(0)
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

    /// Scenario `index` of `split` over `base`: `draw(base, split_seed(split, index))`. An index
    /// past the split is an error naming `index`.
    pub fn scenario(&self, base: &Scenario, split: Split, index: usize) -> Result<Scenario, ConfigError> {
        Ok(self.model(base, split, index)?.scenario)
    }

    /// [`PayloadFamilySpec::scenario`] with its model.
    pub fn model(&self, base: &Scenario, split: Split, index: usize) -> Result<Model, ConfigError> {
        let n = self.split_len(split);
        if index >= n {
            return Err(ConfigError::invalid("index", index, format!("the {split} split holds {n} scenarios")));
        }
        self.draw_model(base, self.split_seed(split, index))
    }

    /// One scenario of the family over `base`, a pure function of (family, base, seed): its own
    /// ChaCha8 stream of `seed`, candidates drawn from it until one passes every check and
    /// [`Model::new`] (see the module docs). The error names `family` when no candidate of
    /// [`MAX_CANDIDATES`] passed, and the base's field when the base itself is invalid.
    pub fn draw(&self, base: &Scenario, seed: u64) -> Result<Scenario, ConfigError> {
        Ok(self.draw_model(base, seed)?.scenario)
    }

    /// [`PayloadFamilySpec::draw`] with the model it validated.
    pub fn draw_model(&self, base: &Scenario, seed: u64) -> Result<Model, ConfigError> {
        self.validate()?;
        base.validate_values()?;
        let mut rng = crate::task::stream(seed, DRAW_STREAM);
        let mut last = String::new();
        for _ in 0..MAX_CANDIDATES {
            let candidate = match self.candidate(base, seed, &mut rng) {
                Ok(s) => s,
                Err(reason) => {
                    last = reason;
                    continue;
                }
            };
            match Model::new(candidate) {
                Ok(model) => return Ok(model),
                Err(e) => last = e.to_string(),
            }
        }
        Err(ConfigError::invalid(
            "family",
            &self.name,
            format!("no candidate of {MAX_CANDIDATES} for seed {seed} passed its checks; the last: {last}"),
        ))
    }

    /// One candidate scenario, or why it was thrown away.
    fn candidate(&self, base: &Scenario, seed: u64, rng: &mut ChaCha8Rng) -> Result<Scenario, String> {
        let (shape_spec, shape) = self.draw_shape(rng)?;
        let rmax = match &shape {
            Shape::Disk { radius } => *radius,
            Shape::Polygon(p) => p.vertices().iter().map(|v| v.norm()).fold(0.0, f64::max),
        };
        let mass = uniform(rng, self.mass);
        let mu = uniform(rng, self.mu);
        let (mu_field, largest_factor) = self.draw_mu_field(rng, rmax);
        let force_limit =
            base.pusher.max_force.min(traction_limit(base.pusher.robot_mass, base.pusher.wheel_mu, base.floor.gravity));
        let load = mu * largest_factor * mass * base.floor.gravity;
        if load > self.max_load_fraction * force_limit {
            return Err(format!(
                "breakaway load {load:.4} N is over {} of the robot's {force_limit:.4} N",
                self.max_load_fraction
            ));
        }
        let feet = if u01(rng) < self.support.feet { Some(self.draw_feet(rng, &shape)?) } else { None };
        let attachments = base
            .attachments_deg
            .iter()
            .map(|deg| shape.boundary_point(deg.to_radians()).ok_or_else(|| format!("no boundary point at {deg} deg")))
            .collect::<Result<Vec<_>, _>>()?;
        let com = self.draw_com(rng, &shape, &attachments, feet.as_deref())?;
        let mut s = base.clone();
        s.name = format!("{}:{seed:016x}", self.name);
        s.payload.shape = shape_spec;
        s.payload.mass = mass;
        s.payload.com = [com.x, com.y];
        s.payload.point_masses.clear();
        s.floor.mu = mu;
        s.floor.mu_field = mu_field;
        s.floor.support = match feet {
            Some(points) => SupportSpec::Points { points: points.iter().map(|p| [p.x, p.y]).collect() },
            None => SupportSpec::MaxEntropy,
        };
        s.task.com_sampling = None;
        s.task.payload_family = None;
        Ok(s)
    }

    /// The shape as scenario data and as geometry (a polygon recentred on its centroid, as
    /// the payload frame is).
    fn draw_shape(&self, rng: &mut ChaCha8Rng) -> Result<(ShapeSpec, Shape), String> {
        let s = &self.shape;
        let spec = match pick(rng, &[s.disk.weight, s.rectangle.weight, s.polygon.weight]) {
            0 => ShapeSpec::Disk { radius: uniform(rng, s.disk.radius) },
            1 => {
                let long = uniform(rng, s.rectangle.long_side);
                let short = long / uniform(rng, s.rectangle.aspect);
                if u01(rng) < 0.5 {
                    ShapeSpec::Rectangle { width: long, height: short }
                } else {
                    ShapeSpec::Rectangle { width: short, height: long }
                }
            }
            _ => {
                let p = &s.polygon;
                let n = uniform_count(rng, p.vertices);
                let r0 = uniform(rng, p.radius);
                let a0 = TAU * u01(rng);
                let step = TAU / n as f64;
                let mut points = Vec::with_capacity(n);
                for k in 0..n {
                    let a = a0 + step * (k as f64 + p.angle_jitter * (u01(rng) - 0.5));
                    let r = r0 * (1.0 + p.radius_jitter * (2.0 * u01(rng) - 1.0));
                    points.push(Vec2::new(r * a.cos(), r * a.sin()));
                }
                if u01(rng) < p.convex {
                    points = convex_hull(&points);
                }
                let shape = Shape::polygon(points).map_err(|e| e.to_string())?;
                let Shape::Polygon(poly) = &shape else { unreachable!("a polygon stays a polygon") };
                // Star-shaped about the centroid, with a margin: the centroid inside every
                // edge's line (the polygon is counter-clockwise, its inside on the left).
                let v = poly.vertices();
                for k in 0..v.len() {
                    let (a, b) = (v[k], v[(k + 1) % v.len()]);
                    let e = b - a;
                    let inside = (e.x * (-a.y) - e.y * (-a.x)) / e.norm();
                    if inside < self.com.edge_margin {
                        return Err(format!("the centroid is {inside:.4} m inside edge {k}'s line"));
                    }
                }
                ShapeSpec::Polygon { vertices: v.iter().map(|p| [p.x, p.y]).collect() }
            }
        };
        let shape = match &spec {
            ShapeSpec::Disk { radius } => Shape::disk(*radius),
            ShapeSpec::Rectangle { width, height } => Shape::rectangle(*width, *height),
            ShapeSpec::Polygon { vertices } => Shape::polygon(vertices.iter().map(|v| Vec2::new(v[0], v[1])).collect()),
        }
        .map_err(|e| e.to_string())?;
        Ok((spec, shape))
    }

    /// The μ field and its largest factor over the shape (`rmax`: its farthest point from the
    /// centroid \[m\]).
    fn draw_mu_field(&self, rng: &mut ChaCha8Rng, rmax: f64) -> (MuField, f64) {
        let f = &self.mu_field;
        let v = f.max_variation;
        match pick(rng, &[f.uniform, f.linear, f.halves]) {
            0 => (MuField::Uniform, 1.0),
            1 => {
                let a = TAU * u01(rng);
                let strength = v * u01(rng);
                let g = strength / rmax;
                (MuField::Linear { gradient: [g * a.cos(), g * a.sin()] }, 1.0 + strength)
            }
            _ => {
                let angle_deg = 360.0 * u01(rng);
                let ratio = ((2.0 * u01(rng) - 1.0) * (1.0 + v).ln()).exp();
                (MuField::Halves { angle_deg, ratio }, ratio.max(1.0))
            }
        }
    }

    /// Feet along evenly spaced rays from the centroid, each at a drawn fraction of the way to
    /// the edge.
    fn draw_feet(&self, rng: &mut ChaCha8Rng, shape: &Shape) -> Result<Vec<Vec2>, String> {
        let n = uniform_count(rng, self.support.count);
        let a0 = TAU * u01(rng);
        (0..n)
            .map(|k| {
                let a = a0 + TAU * k as f64 / n as f64;
                let reach = uniform(rng, self.support.reach);
                let (edge, _) = shape.boundary_point(a).ok_or_else(|| format!("no boundary point at {a} rad"))?;
                let foot = edge * reach;
                if shape.contains(foot) {
                    Ok(foot)
                } else {
                    Err(format!("foot {k} at {:?} is not inside the shape", [foot.x, foot.y]))
                }
            })
            .collect()
    }

    /// The CoM: uniform over the shape scaled by `com.spread`, tried until it passes the checks.
    fn draw_com(
        &self,
        rng: &mut ChaCha8Rng,
        shape: &Shape,
        attachments: &[(Vec2, Vec2)],
        feet: Option<&[Vec2]>,
    ) -> Result<Vec2, String> {
        let c = &self.com;
        let cos_max = c.max_heading_deg.to_radians().cos();
        let mut why = String::new();
        for _ in 0..COM_TRIES {
            let q = match shape {
                Shape::Disk { radius } => {
                    let (r, a) = (radius * u01(rng).sqrt(), TAU * u01(rng));
                    Vec2::new(r * a.cos(), r * a.sin())
                }
                Shape::Polygon(poly) => {
                    let (lo, hi) = poly.bounding_box();
                    let q = Vec2::new(lo.x + (hi.x - lo.x) * u01(rng), lo.y + (hi.y - lo.y) * u01(rng));
                    if !poly.contains(q) {
                        why = "no point of the bounding box inside the shape".into();
                        continue;
                    }
                    q
                }
            };
            let com = q * c.spread;
            if !shape.contains(com) || shape.distance_to_boundary(com) < c.edge_margin {
                why = "a CoM within com.edge_margin of the edge".into();
                continue;
            }
            let reachable = attachments.iter().all(|(point, normal)| {
                let d = com - point;
                d.norm() > 0.0 && d.dot(normal) >= cos_max * d.norm()
            });
            if !reachable {
                why = "a CoM whose line from an attachment point is beyond com.max_heading_deg".into();
                continue;
            }
            if let Some(feet) = feet {
                let margin = crate::support::hull_margin(feet, com).unwrap_or(f64::NEG_INFINITY);
                if margin < c.edge_margin {
                    why = "a CoM outside the feet's hull (less com.edge_margin)".into();
                    continue;
                }
            }
            return Ok(com);
        }
        Err(format!("no CoM in {COM_TRIES} tries: {why}"))
    }
}

/// A family over one base scenario, with the [`Model`] of every scenario of both splits built
/// on first use and shared from then on (by any number of threads).
#[derive(Debug)]
pub struct PayloadFamily {
    spec: PayloadFamilySpec,
    base: Scenario,
    train: Vec<OnceLock<Arc<Model>>>,
    test: Vec<OnceLock<Arc<Model>>>,
}

impl PayloadFamily {
    /// The family `spec` over `base` (its `task.payload_family`, if any, is dropped: the drawn
    /// scenarios are concrete). Validates both; draws nothing yet.
    pub fn new(spec: PayloadFamilySpec, mut base: Scenario) -> Result<PayloadFamily, ConfigError> {
        spec.validate()?;
        base.task.payload_family = None;
        base.validate_values()?;
        let train = (0..spec.n_train).map(|_| OnceLock::new()).collect();
        let test = (0..spec.n_test).map(|_| OnceLock::new()).collect();
        Ok(PayloadFamily { spec, base, train, test })
    }

    /// The family a scenario's `task.payload_family` names, over that scenario, and its split;
    /// `None` when the scenario names none.
    pub fn of_scenario(scenario: &Scenario) -> Result<Option<(PayloadFamily, Split)>, ConfigError> {
        let Some(reference) = &scenario.task.payload_family else {
            return Ok(None);
        };
        let spec = PayloadFamilySpec::named(&reference.name).map_err(|e| match e {
            ConfigError::Invalid { value, reason, .. } => {
                ConfigError::Invalid { field: "task.payload_family.name".into(), value, reason }
            }
            other => other,
        })?;
        Ok(Some((PayloadFamily::new(spec, scenario.clone())?, reference.split)))
    }

    /// The spec.
    pub fn spec(&self) -> &PayloadFamilySpec {
        &self.spec
    }

    /// The base scenario (without `task.payload_family`).
    pub fn base(&self) -> &Scenario {
        &self.base
    }

    /// Number of scenarios in `split`.
    pub fn len(&self, split: Split) -> usize {
        self.spec.split_len(split)
    }

    /// The model of scenario `index` of `split`, built on the first call and shared after.
    pub fn model(&self, split: Split, index: usize) -> Result<Arc<Model>, ConfigError> {
        let slots = match split {
            Split::Train => &self.train,
            Split::Test => &self.test,
        };
        let Some(slot) = slots.get(index) else {
            return Err(ConfigError::invalid(
                "index",
                index,
                format!("the {split} split holds {} scenarios", slots.len()),
            ));
        };
        if let Some(model) = slot.get() {
            return Ok(Arc::clone(model));
        }
        let model = Arc::new(self.spec.model(&self.base, split, index)?);
        // Two threads may build the same model at once: the same draw, so either one will do.
        Ok(Arc::clone(slot.get_or_init(|| model)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn base() -> Scenario {
        Scenario::preset("paper-sim").unwrap()
    }

    #[test]
    fn the_shipped_family_is_the_default_spec() {
        assert_eq!(PayloadFamilySpec::named("unseen-v1").unwrap(), PayloadFamilySpec::default());
        let text = PayloadFamilySpec::default().to_json();
        assert_eq!(PayloadFamilySpec::from_json(&text).unwrap(), PayloadFamilySpec::default());
    }

    #[test]
    fn the_same_seed_draws_the_same_scenario_and_another_seed_another() {
        let spec = PayloadFamilySpec::default();
        let a = spec.draw(&base(), 5).unwrap();
        assert_eq!(a, spec.draw(&base(), 5).unwrap());
        assert_eq!(a.to_json(), spec.draw(&base(), 5).unwrap().to_json());
        let b = spec.draw(&base(), 6).unwrap();
        assert_ne!(a.payload, b.payload);
    }

    #[test]
    fn split_seeds_never_collide_and_the_seed_field_fixes_them() {
        let spec = PayloadFamilySpec::default();
        let mut seen = std::collections::HashSet::new();
        for split in [Split::Train, Split::Test] {
            for i in 0..spec.split_len(split) {
                assert!(seen.insert(spec.split_seed(split, i)), "{split} {i} repeats a seed");
            }
        }
        let other = PayloadFamilySpec { seed: 13, ..spec.clone() };
        assert_ne!(other.split_seed(Split::Train, 0), spec.split_seed(Split::Train, 0));
    }

    #[test]
    fn only_the_payload_and_floor_fields_are_drawn() {
        let spec = PayloadFamilySpec::default();
        let b = base();
        for seed in 0..20 {
            let s = spec.draw(&b, seed).unwrap();
            assert_eq!(
                (&s.pusher, &s.timing, &s.sensing, &s.attachments_deg),
                (&b.pusher, &b.timing, &b.sensing, &b.attachments_deg)
            );
            assert_eq!(
                (s.floor.tier, s.floor.gravity, s.floor.grid_cells),
                (b.floor.tier, b.floor.gravity, b.floor.grid_cells)
            );
            let mut task = s.task.clone();
            task.com_sampling = b.task.com_sampling.clone();
            assert_eq!(task, b.task);
        }
    }

    #[test]
    fn bad_fields_are_named() {
        let mut spec = PayloadFamilySpec::default();
        spec.shape.disk.radius = [0.2, 0.1];
        assert_eq!(spec.validate().unwrap_err().field(), Some("family.shape.disk.radius"));
        let spec = PayloadFamilySpec { n_test: 0, ..Default::default() };
        assert_eq!(spec.validate().unwrap_err().field(), Some("family.n_test"));
        let e = PayloadFamilySpec::from_json(r#"{"mass": [0.1, 0.2], "colour": 1}"#).unwrap_err();
        assert_eq!(e.field(), Some("family.colour"));
        assert_eq!(PayloadFamilySpec::named("nope").unwrap_err().field(), Some("family"));
        // A spec whose checks cannot pass says so instead of looping.
        let spec = PayloadFamilySpec { mass: [100.0, 100.0], ..Default::default() };
        let e = spec.draw(&base(), 0).unwrap_err();
        assert_eq!(e.field(), Some("family"), "{e}");
    }

    #[test]
    fn pick_follows_the_weights() {
        let mut rng = crate::task::stream(1, 1);
        let mut counts = [0usize; 3];
        for _ in 0..4000 {
            counts[pick(&mut rng, &[1.0, 0.0, 3.0])] += 1;
        }
        assert_eq!(counts[1], 0);
        assert!((900..1100).contains(&counts[0]), "{counts:?}");
        for _ in 0..100 {
            let n = uniform_count(&mut rng, [3, 5]);
            assert!((3..=5).contains(&n));
        }
    }
}
