//! Snapshot round trip: save an episode mid-phase (RNG streams, latency line, occlusion chain,
//! slip event, stop window), restore it, continue both: identical bit for bit, to the end. The
//! Python env's pickling rests on this.

mod common;

use std::sync::Arc;

use compush_core::spec::FrictionTier;
use compush_core::{ConfigError, Episode, Model, Scenario, SimError, Simulator, Vec2};

#[test]
fn restored_snapshot_continues_bit_identically() {
    restored_snapshot_continues_bit_identically_on(Scenario::preset("paper-lab").unwrap());
}

/// The `reweighted` tier on the lab preset: a floor-map refresh there reuses the node fields
/// the episode solved at its reset (a memo that is not serialised), so a restored episode,
/// which solves them afresh, must continue with the same bits through every refresh.
#[test]
fn restored_snapshot_continues_bit_identically_on_the_reweighted_tier() {
    let mut scenario = Scenario::preset("paper-lab").unwrap();
    scenario.floor.tier = FrictionTier::Reweighted;
    restored_snapshot_continues_bit_identically_on(scenario);
}

fn restored_snapshot_continues_bit_identically_on(scenario: Scenario) {
    let model = Arc::new(Model::new(scenario).unwrap());
    let mut original = Episode::new(Arc::clone(&model), 11).unwrap();
    original.reset(Some(11), Some(Vec2::new(0.01, -0.005))).unwrap();
    let mut agent = common::BinarySearch::new(10f64.to_radians());
    let mut obs = original.observation();
    for _ in 0..700 {
        obs = original.step(agent.act(&obs)).unwrap().observation;
    }
    let snapshot = original.snapshot();
    let mut restored = Episode::restore(&snapshot).unwrap();
    let mut restored_on_model = Episode::restore_with_model(model, &snapshot).unwrap();
    assert_eq!(restored.snapshot(), snapshot, "restore then snapshot is not the identity");

    let (mut agent_b, mut agent_c) =
        (common::BinarySearch::new(10f64.to_radians()), common::BinarySearch::new(10f64.to_radians()));
    // The agents must share the original's memory: replay it by cloning the original agent's state.
    agent_b.clone_from_agent(&agent);
    agent_c.clone_from_agent(&agent);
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
    assert_eq!(original.result(), restored.result());
}

#[test]
fn corrupt_snapshot_is_an_error_not_a_panic() {
    assert!(Episode::restore("{}").is_err());
    assert!(Episode::restore("not json").is_err());
    let model = Arc::new(Model::new(Scenario::preset("paper-sim").unwrap()).unwrap());
    let other = Arc::new(Model::new(Scenario::preset("paper-lab").unwrap()).unwrap());
    let snapshot = Episode::new(model, 1).unwrap().snapshot();
    assert!(Episode::restore_with_model(other, &snapshot).is_err(), "a snapshot restored onto another scenario");
    // A hand-edited snapshot is refused, never a panic (index out of range, clamp with min > max).
    for (from, to) in [
        ("\"phase\":0", "\"phase\":7"),
        ("\"attitude_perturbation\":{\"force_scale\":1.0", "\"attitude_perturbation\":{\"force_scale\":-3.0"),
    ] {
        assert!(snapshot.contains(from), "snapshot layout changed: {from} not found");
        let corrupt = snapshot.replacen(from, to, 1);
        assert!(Episode::restore(&corrupt).is_err(), "corrupt snapshot ({to}) accepted");
    }
}

/// The simulator's snapshot continues bit for bit, and tampered text is refused, not trusted.
#[test]
fn simulator_snapshot_continues_bit_for_bit() {
    let model = Arc::new(Model::new(common::scenario_from("paper-sim", serde_json::json!({}))).unwrap());
    let mut a = Simulator::new(model);
    a.reset(Some(Vec2::new(0.01, -0.02))).unwrap();
    a.attach(30.0).unwrap();
    a.push_regulated(0.2, 0.77).unwrap();
    let text = a.snapshot();
    let mut b = Simulator::restore(&text).unwrap();
    for sim in [&mut a, &mut b] {
        sim.push_regulated(-0.1, 1.31).unwrap();
        sim.free(0.5).unwrap();
    }
    let (sa, sb) = (a.state(), b.state());
    assert_eq!(
        [sa.x, sa.y, sa.theta, sa.vx, sa.vy, sa.omega, sa.t].map(f64::to_bits),
        [sb.x, sb.y, sb.theta, sb.vx, sb.vy, sb.omega, sb.t].map(f64::to_bits)
    );
    let edited = |key: &str, value: serde_json::Value| {
        let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
        v[key] = value;
        v.to_string()
    };
    for (key, value) in [
        ("substep", serde_json::json!(9999)),
        ("time", serde_json::json!(-1.0)),
        ("version", serde_json::json!(99)),
        ("body_com", serde_json::json!([5.0, 5.0])),
        ("attachment_deg", serde_json::json!("north")),
    ] {
        assert!(Simulator::restore(&edited(key, value.clone())).is_err(), "{key} = {value} accepted");
    }
    assert!(Simulator::restore("{}").is_err());
}

/// Regression: a snapshot whose scenario fails validation was flattened into
/// `SimError::Snapshot { message }`, losing the field that `ConfigError::field` (and Python's
/// `ConfigError.field`) names; it is now the scenario's own error, for episodes and simulators.
#[test]
fn a_snapshot_with_an_invalid_scenario_keeps_the_scenario_error() {
    let model = Arc::new(Model::new(Scenario::preset("paper-sim").unwrap()).unwrap());
    let with_bad_mu = |text: String| {
        let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
        v["scenario"]["floor"]["mu"] = serde_json::json!(-0.5);
        v.to_string()
    };
    let expected = ConfigError::invalid("floor.mu", -0.5, "must be a finite number > 0");
    let episode = Episode::new(Arc::clone(&model), 3).unwrap().snapshot();
    let err = Episode::restore(&with_bad_mu(episode)).unwrap_err();
    assert_eq!(err, SimError::SnapshotScenario(expected.clone()));
    assert!(err.to_string().contains("`floor.mu` = -0.5"), "{err}");
    let mut sim = Simulator::new(model);
    sim.reset(None).unwrap();
    let err = Simulator::restore(&with_bad_mu(sim.snapshot())).unwrap_err();
    assert_eq!(err, SimError::SnapshotScenario(expected));
}
