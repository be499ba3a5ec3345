//! `floor.mu_map`, friction that varies over the floor (world frame), is a contract in four parts:
//! (a) the random-Fourier-feature field has the statistics its doc promises (unit-mean friction
//! factor, standard deviation σ of ln μ, correlation exp(−1/2) at one correlation length);
//! (b) it is deterministic and isolated: one seed gives one trajectory bit for bit, another seed
//! another, a map of zero amplitude changes nothing bit for bit, and switching the map on leaves
//! every other stream's draws (CoM draw, motion-capture noise, occlusion) unchanged;
//! (c) it is physics: pushed straight through its CoM, a payload turns on a map with a gradient
//! (the centre of friction moved off the CoM) while on a uniform floor it does not, and only the
//! friction changes (mass properties stay bit for bit); (d) a snapshot taken mid-episode with the
//! map on restores and continues bit for bit. Bad `floor.mu_map` values are rejected by name.

mod common;

use std::sync::Arc;
use std::time::Instant;

use compush_core::friction::body::Body;
use compush_core::friction::floor_map::FloorMap;
use compush_core::geometry::CentroidPose;
use compush_core::spec::MuMap;
use compush_core::task::{stream, streams};
use compush_core::{Episode, Model, Scenario, Vec2};
use serde_json::{json, Value};

fn draw(seed: u64, amplitude: f64, correlation_length: f64) -> FloorMap {
    FloorMap::draw(&MuMap { amplitude, correlation_length, features: 64 }, &mut stream(seed, streams::FLOOR))
}

fn mean_std(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1.0);
    (mean, var.sqrt())
}

#[test]
fn field_has_unit_mean_sigma_spread_and_squared_exponential_correlation() {
    let (sigma, l) = (0.2, 0.1);
    let (mut factors, mut logs, mut pairs, mut pairs2) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for seed in 0..400u64 {
        let m = draw(seed, sigma, l);
        for i in 0..25 {
            // Points 10ℓ apart, and for each a partner at distance ℓ and 2ℓ in a varying direction.
            let x = Vec2::new(1.0 * (i % 5) as f64, 1.0 * (i / 5) as f64);
            let a = 0.7 * i as f64 + 0.3 * seed as f64;
            let u = Vec2::new(a.cos(), a.sin());
            let f = m.factor(x);
            factors.push(f);
            logs.push(f.ln());
            pairs.push((m.g(x), m.g(x + u * l)));
            pairs2.push((m.g(x), m.g(x + u * (2.0 * l))));
        }
    }
    let (mean, std) = mean_std(&factors);
    assert!((mean - 1.0).abs() < 0.02, "mean friction factor {mean}, expected 1");
    let expected_std = (sigma * sigma).exp_m1().sqrt();
    assert!((std / expected_std - 1.0).abs() < 0.04, "std of the factor {std}, expected {expected_std}");
    assert!((std / sigma - 1.0).abs() < 0.05, "relative std of mu {std}, expected about sigma = {sigma}");
    let (log_mean, log_std) = mean_std(&logs);
    assert!((log_mean + 0.5 * sigma * sigma).abs() < 0.01, "mean of ln factor {log_mean}");
    assert!((log_std / sigma - 1.0).abs() < 0.04, "std of ln factor {log_std}, expected {sigma}");
    let corr = |p: &[(f64, f64)]| {
        let (a, b): (Vec<f64>, Vec<f64>) = p.iter().copied().unzip();
        let ((ma, sa), (mb, sb)) = (mean_std(&a), mean_std(&b));
        p.iter().map(|(x, y)| (x - ma) * (y - mb)).sum::<f64>() / ((p.len() as f64 - 1.0) * sa * sb)
    };
    let (c1, c2) = (corr(&pairs), corr(&pairs2));
    assert!((c1 - (-0.5f64).exp()).abs() < 0.03, "correlation at l: {c1}, expected {}", (-0.5f64).exp());
    assert!((c2 - (-2.0f64).exp()).abs() < 0.03, "correlation at 2l: {c2}, expected {}", (-2.0f64).exp());
}

fn lab(patch: Value) -> Arc<Model> {
    Arc::new(Model::new(common::scenario_from("fast-push-lab", patch)).unwrap())
}

fn map_patch(amplitude: f64, l: f64) -> Value {
    json!({"floor": {"mu_map": {"amplitude": amplitude, "correlation_length": l}}})
}

#[test]
fn map_is_deterministic_per_seed_and_off_changes_nothing() {
    let on = lab(map_patch(0.3, 0.1));
    assert_eq!(common::run_seeded(&on, 5), common::run_seeded(&on, 5), "map on: same seed, different trajectories");
    assert_ne!(common::run_seeded(&on, 5), common::run_seeded(&on, 6), "map on: different seeds, same trajectory");
    let off = lab(json!({}));
    assert_ne!(
        common::run_seeded(&on, 5),
        common::run_seeded(&off, 5),
        "the map did not change the trajectory: the tests prove nothing"
    );
    let null = lab(json!({"floor": {"mu_map": null}}));
    assert_eq!(common::run_seeded(&null, 5), common::run_seeded(&off, 5), "mu_map: null differs from no mu_map");
    // A map of zero amplitude runs the whole hook (draws, refreshes, rebuilt bodies) with μ
    // exactly as without it: the trajectory must not move by one bit.
    let flat = lab(map_patch(0.0, 0.1));
    assert_eq!(
        common::run_seeded(&flat, 5),
        common::run_seeded(&off, 5),
        "a zero-amplitude map changed the trajectory"
    );
    // With the map off the snapshot carries no floor state (its layout is as before).
    let snap = Episode::new(off, 5).unwrap().snapshot();
    assert!(!snap.contains("\"refresh\""), "map-off snapshot carries a floor state");
}

/// Per step: the occlusion flag and the yaw noise (measured − true, latency off); and the CoM drawn.
fn other_draws(patch: Value) -> (Vec<bool>, Vec<f64>, Vec<f64>, Vec2) {
    let mut base = json!({"sensing": {"latency_steps": 0}, "task": {"com_sampling": {"radius": 0.02}}});
    common::merge(&mut base, patch);
    let model = lab(base);
    let mut e = Episode::new(model, 21).unwrap();
    e.reset(Some(21), None).unwrap();
    let com = e.body().mass.com;
    let (mut valid, mut noise, mut yaw) = (Vec::new(), Vec::new(), Vec::new());
    for k in 0..1500 {
        if e.step(0.3 * (k as f64 * 0.02).sin()).unwrap().terminated {
            break;
        }
        let m = e.measurement();
        valid.push(m.valid);
        if m.valid {
            noise.push(m.pose.yaw - e.payload().yaw);
        }
        yaw.push(e.payload().yaw);
    }
    (valid, noise, yaw, com)
}

#[test]
fn switching_the_map_on_leaves_the_other_streams_unchanged() {
    let (valid_on, noise_on, yaw_on, com_on) = other_draws(map_patch(0.5, 0.1));
    let (valid_off, noise_off, yaw_off, com_off) = other_draws(json!({}));
    assert_ne!(yaw_on, yaw_off, "the map did not change the trajectory: the test proves nothing");
    assert_eq!(com_on, com_off, "the CoM draw depends on the floor map");
    assert_eq!(valid_on, valid_off, "the occlusion pattern depends on the floor map");
    assert!(valid_on.iter().any(|v| !v), "no occlusion happened: the test proves nothing");
    assert_eq!(noise_on.len(), noise_off.len());
    for (k, (a, b)) in noise_on.iter().zip(&noise_off).enumerate() {
        assert!((a - b).abs() < 1e-12, "yaw noise draw {k} differs: {a} vs {b}");
    }
}

/// Pushes `paper-sim` (no noise, CoM at the centroid) straight through the CoM for 12 s;
/// returns the largest |yaw| [rad], the body's centre of friction at the start and at the end
/// (payload frame, from the centroid) and the episode.
fn push_through_com(patch: Value, seed: u64) -> (f64, Vec2, Vec2, Episode) {
    // 30 mm/s: the payload travels 0.36 m over the map, several correlation lengths.
    let mut base = json!({"task": {"t_check": 30.0}, "pusher": {"speed": 0.03}});
    common::merge(&mut base, patch);
    let model = common::model(base);
    let mut e = Episode::new(model, seed).unwrap();
    e.reset(Some(seed), Some(Vec2::zeros())).unwrap();
    let cof_start = e.body().cof;
    let mut max_yaw: f64 = 0.0;
    for _ in 0..600 {
        let out = e.step(0.0).unwrap();
        assert!(!out.phase_ended, "the phase ended early: the test proves nothing");
        max_yaw = max_yaw.max(e.payload().yaw.abs());
    }
    (max_yaw, cof_start, e.body().cof, e)
}

#[test]
fn a_friction_gradient_turns_a_payload_pushed_through_its_com() {
    let (uniform_yaw, uniform_cof, _, _) = push_through_com(json!({}), 1);
    assert!(uniform_yaw < 1e-6, "a uniform floor turned a payload pushed through its CoM by {uniform_yaw} rad");
    assert!(uniform_cof.norm() < 1e-12);
    for seed in 1..=4 {
        let (yaw, cof_start, cof_end, e) = push_through_com(map_patch(0.5, 0.1), seed);
        assert!(yaw > 3f64.to_radians(), "seed {seed}: the map turned the payload by only {}°", yaw.to_degrees());
        assert!(cof_start.norm() > 1e-3, "seed {seed}: centre of friction only {cof_start:?} off the CoM");
        assert!((cof_end - cof_start).norm() > 1e-4, "seed {seed}: the friction was not refreshed as it moved");
        // Only the friction changes: mass properties are those of the uniform floor, bit for bit.
        let uniform = e.model().body(Vec2::zeros(), "com").unwrap();
        assert_eq!(e.body().mass, uniform.mass, "seed {seed}: the map changed the mass properties");
    }
}

#[test]
fn grid_tier_gets_the_map_too() {
    let patch = json!({"floor": {"tier": "grid", "mu_map": {"amplitude": 0.5, "correlation_length": 0.1}}});
    let (yaw, cof_start, _, _) = push_through_com(patch, 2);
    assert!(yaw > 3f64.to_radians(), "grid tier: the map turned the payload by only {}°", yaw.to_degrees());
    assert!(cof_start.norm() > 1e-3);
}

#[test]
fn snapshot_with_the_map_on_restores_bit_identically() {
    snapshot_restores_bit_identically(map_patch(0.4, 0.08));
}

/// The reweighted tier rebuilds its friction from the fixed rule at each refresh, and a restore
/// from its snapshot must rebuild the same one.
#[test]
fn snapshot_with_the_map_on_restores_bit_identically_on_the_reweighted_tier() {
    let mut patch = map_patch(0.4, 0.08);
    common::merge(&mut patch, json!({"floor": {"tier": "reweighted"}}));
    snapshot_restores_bit_identically(patch);
}

fn snapshot_restores_bit_identically(patch: Value) {
    let model = lab(patch);
    let mut original = Episode::new(Arc::clone(&model), 11).unwrap();
    original.reset(Some(11), Some(Vec2::new(0.01, -0.005))).unwrap();
    let mut agent = common::BinarySearch::new(10f64.to_radians());
    let mut obs = original.observation();
    for _ in 0..700 {
        obs = original.step(agent.act(&obs)).unwrap().observation;
    }
    let snapshot = original.snapshot();
    assert!(snapshot.contains("\"refresh\""), "the snapshot carries no floor state");
    let cof_at_snapshot = original.body().cof;
    let mut restored = Episode::restore(&snapshot).unwrap();
    let mut restored_on_model = Episode::restore_with_model(Arc::clone(&model), &snapshot).unwrap();
    assert_eq!(restored.snapshot(), snapshot, "restore then snapshot is not the identity");
    assert_eq!(restored.body(), original.body(), "the restored body differs");

    let (mut agent_b, mut agent_c) = (agent, agent);
    let (mut ha, mut hb, mut hc) = (common::Fnv::new(), common::Fnv::new(), common::Fnv::new());
    let (mut oa, mut ob, mut oc) = (obs, obs, obs);
    for step in 0..20_000 {
        let a = original.step(agent.act(&oa)).unwrap();
        let b = restored.step(agent_b.act(&ob)).unwrap();
        let c = restored_on_model.step(agent_c.act(&oc)).unwrap();
        (oa, ob, oc) = (a.observation, b.observation, c.observation);
        common::hash_step(&mut ha, &original, &oa);
        common::hash_step(&mut hb, &restored, &ob);
        common::hash_step(&mut hc, &restored_on_model, &oc);
        assert_eq!(ha.0, hb.0, "restored episode diverged at step {step} after the snapshot");
        assert_eq!(ha.0, hc.0, "episode restored on the shared model diverged at step {step}");
        if a.terminated {
            assert!(b.terminated && c.terminated);
            break;
        }
    }
    assert!(original.is_done());
    assert_ne!(original.body().cof, cof_at_snapshot, "no refresh after the snapshot: the test proves little");
    assert_eq!(original.result(), restored.result());
    // The reported error is measured against the true CoM, which the map does not move.
    let true_com = model.body(Vec2::new(0.01, -0.005), "com").unwrap().mass.com;
    assert_eq!(original.result().unwrap().com_true, true_com, "the map moved the CoM the error is measured against");

    // A reset without a seed continues the floor stream: the same in both.
    original.reset(None, None).unwrap();
    restored.reset(None, None).unwrap();
    assert_eq!(original.snapshot(), restored.snapshot());

    // A snapshot whose floor state was removed, or put on a map-off scenario, is refused.
    let mut v: Value = serde_json::from_str(&snapshot).unwrap();
    v["state"].as_object_mut().unwrap().remove("floor").unwrap();
    assert!(Episode::restore(&v.to_string()).is_err(), "map-on snapshot without its floor state accepted");
    let mut v: Value = serde_json::from_str(&snapshot).unwrap();
    v["scenario"]["floor"]["mu_map"] = Value::Null;
    assert!(Episode::restore(&v.to_string()).is_err(), "floor state accepted on a map-off scenario");
}

#[test]
fn invalid_mu_map_values_are_named() {
    let m =
        |amplitude: f64, correlation_length: f64, features: usize| MuMap { amplitude, correlation_length, features };
    let cases = [
        (m(-0.1, 0.1, 64), "floor.mu_map.amplitude"),
        (m(1.5, 0.1, 64), "floor.mu_map.amplitude"),
        (m(f64::NAN, 0.1, 64), "floor.mu_map.amplitude"),
        (m(0.2, 0.0, 64), "floor.mu_map.correlation_length"),
        (m(0.2, f64::INFINITY, 64), "floor.mu_map.correlation_length"),
        (m(0.2, 0.0005, 64), "floor.mu_map.correlation_length"),
        (m(0.2, 0.1, 0), "floor.mu_map.features"),
        (m(0.2, 0.1, 2000), "floor.mu_map.features"),
    ];
    for (map, field) in cases {
        let mut s = Scenario::preset("paper-sim").unwrap();
        s.floor.mu_map = Some(map.clone());
        let err = Model::new(s).err().unwrap_or_else(|| panic!("accepted invalid mu_map {map:?}"));
        assert_eq!(err.field(), Some(field), "{map:?}: {err}");
    }
    let s = common::scenario(map_patch(0.2, 0.1));
    assert_eq!(s.floor.mu_map.as_ref().unwrap().features, 64, "features does not default to 64");
    assert!(Model::new(s).is_ok());
    let bad = json!({"floor": {"mu_map": {"amplitude": 0.2, "correlation_length": 0.1, "octaves": 3}}});
    let mut base = serde_json::to_value(Scenario::preset("paper-sim").unwrap()).unwrap();
    common::merge(&mut base, bad);
    assert!(serde_json::from_value::<Scenario>(base).is_err(), "unknown mu_map field accepted");
}

/// Cost of one friction refresh and how often it happens; run with `--ignored --nocapture`.
#[test]
#[ignore]
fn refresh_cost() {
    for tier in ["ellipsoid", "grid"] {
        let model = common::model(json!({"floor": {"tier": tier}}));
        let map = draw(1, 0.3, 0.1);
        let reps = 300;
        let t0 = Instant::now();
        for i in 0..reps {
            let pose = CentroidPose { x: 0.001 * i as f64, y: 0.0, yaw: 0.0 };
            let grids = map.world_grids(&model.grids, pose);
            std::hint::black_box(Body::new(&model.scenario, &model.shape, &grids, Vec2::zeros(), "com").unwrap());
        }
        let per = t0.elapsed().as_secs_f64() / reps as f64;
        let t0 = Instant::now();
        for i in 0..reps {
            let pose = CentroidPose { x: 0.001 * i as f64, y: 0.0, yaw: 0.0 };
            std::hint::black_box(map.world_grids(&model.grids, pose));
        }
        let grids_only = t0.elapsed().as_secs_f64() / reps as f64;
        println!(
            "{tier}: one refresh (world grids + Body::new, {} cells, {} support) = {:.1} µs, of which the map's \
             world grids {:.1} µs",
            model.grids.integration.len(),
            model.grids.support.len(),
            per * 1e6,
            grids_only * 1e6
        );
    }
    for (name, patch) in [("off", json!({})), ("on", map_patch(0.3, 0.1))] {
        let mut base = json!({"task": {"t_check": 100.0, "phase_time_limit": 110.0}});
        common::merge(&mut base, patch);
        let model = common::model(base);
        let mut e = Episode::new(model, 3).unwrap();
        e.reset(Some(3), Some(Vec2::zeros())).unwrap();
        let (mut refreshes, mut cof) = (0, e.body().cof);
        let t0 = Instant::now();
        for k in 0..1500 {
            e.step(0.3 * (k as f64 * 0.01).sin()).unwrap();
            if e.body().cof != cof {
                refreshes += 1;
                cof = e.body().cof;
            }
        }
        let wall = t0.elapsed().as_secs_f64();
        println!(
            "map {name}: 30 s episode (1500 control steps, {:.3} m travelled): {refreshes} refreshes, {:.1} µs/step",
            e.payload().position.norm(),
            wall / 1500.0 * 1e6
        );
    }
}
