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

use crate::geometry::{convex_hull, Shape, Vec2};
use crate::model::traction_limit;
use crate::model::Model;
use crate::spec::ConfigError;
use crate::spec::{MuField, PayloadFamilySpec, Scenario, ShapeSpec, Split, SupportSpec};

/// Candidates a draw tries before it gives up (a spec whose checks almost never pass).
pub const MAX_CANDIDATES: usize = 256;
/// CoM positions a candidate tries before it is thrown away.
const COM_TRIES: usize = 64;
/// Stream id of a draw's ChaCha8 stream (of the draw seed; no episode stream is seeded with it).
const DRAW_STREAM: u64 = 0x4641_4d49_4c59; // "FAMILY"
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
                let margin = crate::friction::support::hull_margin(feet, com).unwrap_or(f64::NEG_INFINITY);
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
