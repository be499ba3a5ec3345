//! The unseen-payloads family: every draw is a valid, well-posed scenario (simple polygon, CoM
//! inside and reachable, pushable), reproducible from its seed, the splits disjoint; and an
//! episode reset onto another model is a fresh episode of it, bit for bit.
//!
//! `cargo test --release --test payload_families -- --nocapture` prints what the first draws
//! hold and how long a model takes to build.

mod common;

use std::collections::HashMap;
use std::sync::Arc;
use std::time::Instant;

use compush_core::geometry::{Shape, Vec2};
use compush_core::runners::batch::BatchOutput;
use compush_core::spec::{MuField, ShapeSpec, SupportSpec};
use compush_core::spec::{PayloadFamilyRef, FAMILIES};
use compush_core::{Batch, Episode, Model, PayloadFamily, PayloadFamilySpec, Scenario, Split, OBS_SIZE};

fn base() -> Scenario {
    Scenario::preset("paper-sim").unwrap()
}

fn family() -> PayloadFamily {
    PayloadFamily::new(PayloadFamilySpec::named("unseen-v1").unwrap(), base()).unwrap()
}

fn kind(s: &Scenario) -> &'static str {
    match &s.payload.shape {
        ShapeSpec::Disk { .. } => "disk",
        ShapeSpec::Rectangle { .. } => "rectangle",
        ShapeSpec::Polygon { vertices } => {
            let points: Vec<Vec2> = vertices.iter().map(|v| Vec2::new(v[0], v[1])).collect();
            if compush_core::geometry::convex_hull(&points).len() == points.len() {
                "convex polygon"
            } else {
                "non-convex polygon"
            }
        }
    }
}

/// Checks one drawn model against the family's promises; returns its kind.
fn check_draw(spec: &PayloadFamilySpec, model: &Model) -> &'static str {
    let s = &model.scenario;
    let name = &s.name;
    // A polygon is simple: its vertices make a valid polygon again (Polygon::new rejects any
    // self-intersection), and it is the shape the model runs.
    if let ShapeSpec::Polygon { vertices } = &s.payload.shape {
        let again = Shape::polygon(vertices.iter().map(|v| Vec2::new(v[0], v[1])).collect()).expect("simple");
        assert_eq!(again.diameter(), model.shape.diameter(), "{name}");
        assert!((3..=64).contains(&vertices.len()), "{name}");
    }
    // The CoM inside the shape, away from the edge; reachable from every attachment point.
    let com = Vec2::new(s.payload.com[0], s.payload.com[1]);
    assert!(model.shape.contains(com), "{name}: CoM {com:?} outside");
    assert!(model.shape.distance_to_boundary(com) >= spec.com.edge_margin, "{name}: CoM at the edge");
    for a in &model.attachments {
        let d = com - a.point;
        let angle = (d.dot(&a.inward_normal) / d.norm()).clamp(-1.0, 1.0).acos().to_degrees();
        assert!(angle <= spec.com.max_heading_deg + 1e-9, "{name}: the line to the CoM is {angle} deg off the normal");
    }
    assert!((model.nominal_body.mass.com - com).norm() < 1e-12, "{name}: the body's CoM is the drawn one");
    // Within the ranges; pushable by the robot.
    assert!((spec.mass[0]..=spec.mass[1]).contains(&s.payload.mass), "{name}");
    assert!((spec.mu[0]..=spec.mu[1]).contains(&s.floor.mu), "{name}");
    assert!(s.payload.point_masses.is_empty() && s.task.com_sampling.is_none() && s.task.payload_family.is_none());
    let load = s.floor.mu * (1.0 + spec.mu_field.max_variation) * s.payload.mass * s.floor.gravity;
    assert!(
        s.floor.mu * s.payload.mass * s.floor.gravity <= spec.max_load_fraction * model.force_limit + 1e-12,
        "{name}: load {load}"
    );
    if let SupportSpec::Points { points } = &s.floor.support {
        assert!((spec.support.count[0]..=spec.support.count[1]).contains(&points.len()), "{name}");
    }
    assert!(model.diameter > 0.0);
    kind(s)
}

#[test]
fn every_draw_of_both_splits_and_beyond_is_a_valid_well_posed_scenario() {
    let fam = family();
    let spec = fam.spec().clone();
    let mut kinds: HashMap<&str, usize> = HashMap::new();
    let (mut fields, mut feet) = (HashMap::new(), 0);
    let start = Instant::now();
    let mut built = 0;
    for split in [Split::Train, Split::Test] {
        for i in 0..fam.len(split) {
            let model = fam.model(split, i).unwrap();
            built += 1;
            *kinds.entry(check_draw(&spec, &model)).or_default() += 1;
            let field = match model.scenario.floor.mu_field {
                MuField::Uniform => "uniform",
                MuField::Linear { .. } => "linear",
                MuField::Halves { .. } => "halves",
            };
            *fields.entry(field).or_insert(0) += 1;
            feet += usize::from(matches!(model.scenario.floor.support, SupportSpec::Points { .. }));
        }
    }
    let per_model = start.elapsed().as_secs_f64() / built as f64;
    // Seeds outside both splits too.
    for seed in 0..80 {
        check_draw(&spec, &spec.draw_model(&base(), seed).unwrap());
    }
    println!(
        "{built} models, {:.2} ms each (draw and build); kinds {kinds:?}; mu fields {fields:?}; on feet {feet}",
        per_model * 1e3
    );
    // Every kind the family promises turns up.
    for k in ["disk", "rectangle", "convex polygon", "non-convex polygon"] {
        assert!(kinds.get(k).copied().unwrap_or(0) >= 10, "{k}: {kinds:?}");
    }
    for f in ["uniform", "linear", "halves"] {
        assert!(fields.get(f).copied().unwrap_or(0) >= 20, "{f}: {fields:?}");
    }
    assert!(feet >= 20, "{feet} on feet");
}

#[test]
fn a_split_scenario_is_its_seeds_draw_and_the_splits_share_none() {
    let fam = family();
    let spec = fam.spec();
    let b = base();
    for i in [0, 17, 255] {
        let model = fam.model(Split::Train, i).unwrap();
        assert_eq!(model.scenario, spec.draw(&b, spec.split_seed(Split::Train, i)).unwrap());
        assert!(Arc::ptr_eq(&model, &fam.model(Split::Train, i).unwrap()), "built once, then shared");
    }
    let key = |s: &Scenario| format!("{:?}{:?}", s.payload, s.floor);
    let train: std::collections::HashSet<String> =
        (0..fam.len(Split::Train)).map(|i| key(&fam.model(Split::Train, i).unwrap().scenario)).collect();
    assert_eq!(train.len(), 256, "train scenarios repeat");
    for i in 0..fam.len(Split::Test) {
        assert!(!train.contains(&key(&fam.model(Split::Test, i).unwrap().scenario)), "test {i} is in train");
    }
    assert!(fam.model(Split::Test, 64).is_err());
}

#[test]
fn a_scenario_names_its_family_and_split() {
    let mut s = base();
    s.task.payload_family = Some(PayloadFamilyRef { name: "unseen-v1".into(), split: Split::Test });
    let model = Model::new(s.clone()).unwrap();
    let text = model.scenario.to_json();
    assert!(text.contains("\"payload_family\": {"), "{text}");
    assert_eq!(Scenario::from_json(&text).unwrap(), s);
    let (fam, split) = PayloadFamily::of_scenario(&s).unwrap().unwrap();
    assert_eq!(split, Split::Test);
    assert_eq!(fam.base(), &base(), "the family's base drops the reference");
    assert!(PayloadFamily::of_scenario(&base()).unwrap().is_none());
    s.task.payload_family = Some(PayloadFamilyRef { name: "unseen-v9".into(), split: Split::Train });
    assert_eq!(Model::new(s.clone()).unwrap_err().field(), Some("task.payload_family.name"));
    assert_eq!(PayloadFamily::of_scenario(&s).unwrap_err().field(), Some("task.payload_family.name"));
    assert_eq!(FAMILIES.len(), 1);
}

/// Runs the study's search to the end and hashes every step, together with the snapshot.
fn trajectory(ep: &mut Episode) -> (u64, String) {
    let start = ep.snapshot();
    (common::run_binary_search(ep, 40_000), start)
}

#[test]
fn reset_on_another_model_is_a_fresh_episode_of_it_bit_for_bit() {
    let fam = family();
    let sim = Arc::new(Model::new(base()).unwrap());
    for (i, com) in [(3, None), (40, None), (7, Some(Vec2::new(0.004, -0.003)))] {
        let drawn = fam.model(Split::Train, i).unwrap();
        let mut fresh = Episode::new(Arc::clone(&drawn), 99).unwrap();
        fresh.reset(Some(99), com).unwrap();
        let expected = trajectory(&mut fresh);
        // An episode that ran another scenario to its end, then is reset onto this one.
        let mut reused = Episode::new(Arc::clone(&sim), 5).unwrap();
        common::run_binary_search(&mut reused, 40_000);
        let obs = reused.reset_on(Arc::clone(&drawn), 99, com).unwrap();
        assert_eq!(obs, reused.observation());
        assert!(Arc::ptr_eq(reused.model(), &drawn));
        assert_eq!(trajectory(&mut reused), expected, "train {i}");
        assert!(reused.is_done(), "train {i}: the search did not finish");
    }
    // A refused reset leaves the episode as it was.
    let mut ep = Episode::new(Arc::clone(&sim), 1).unwrap();
    ep.step(0.1).unwrap();
    let before = ep.snapshot();
    let small = fam.model(Split::Train, 0).unwrap();
    assert!(ep.reset_on(small, 1, Some(Vec2::new(5.0, 0.0))).is_err());
    assert_eq!(ep.snapshot(), before);
    assert!(Arc::ptr_eq(ep.model(), &sim));
}

#[test]
fn a_batch_lane_reset_onto_a_model_follows_a_fresh_episode_of_it() {
    let fam = family();
    let sim = Arc::new(Model::new(base()).unwrap());
    let n = 3;
    let mut batch = Batch::new(vec![Arc::clone(&sim); n], &[1, 2, 3]).unwrap();
    let mut obs = vec![0.0f32; n * OBS_SIZE];
    let drawn = fam.model(Split::Test, 5).unwrap();
    batch.reset_on(1, Arc::clone(&drawn), 42, None, &mut obs).unwrap();
    let mut single = Episode::new(Arc::clone(&drawn), 42).unwrap();
    assert_eq!(&obs[OBS_SIZE..2 * OBS_SIZE], &single.observation().to_array());
    assert!(Arc::ptr_eq(batch.episode(0).unwrap().model(), &sim));
    assert!(Arc::ptr_eq(batch.episode(1).unwrap().model(), &drawn));
    let (mut r, mut re, mut rt) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let (mut term, mut phase) = (vec![false; n], vec![false; n]);
    for step in 0..500 {
        let h = 0.2 * (step as f64 * 0.05).sin();
        let out = BatchOutput {
            observations: &mut obs,
            rewards: &mut r,
            reward_error: &mut re,
            reward_time: &mut rt,
            terminated: &mut term,
            phase_ended: &mut phase,
        };
        batch.step(&[h; 3], out).unwrap();
        let o = single.step(h).unwrap();
        assert_eq!(&obs[OBS_SIZE..2 * OBS_SIZE], &o.observation.to_array(), "step {step}");
        assert_eq!(r[1], o.reward.total());
    }
    assert!(batch.reset_on(3, drawn, 0, None, &mut obs).is_err(), "index past the batch");
}
