//! No input makes the crate panic: arbitrary JSON text and mutated scenarios give `Ok` or a
//! `ConfigError`, and any heading, CoM, velocity, force or duration (NaN, ±inf, huge) gives
//! `Ok` or a `SimError`. Property tests with a fixed seed so that CI is reproducible.

mod common;

use std::sync::Arc;

use compush_core::{Episode, Model, Scenario, Simulator, Vec2};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, RngSeed, TestRunner};

fn runner(cases: u32) -> TestRunner {
    TestRunner::new_with_rng(
        Config { cases, failure_persistence: None, rng_seed: RngSeed::Fixed(7), ..Config::default() },
        proptest::test_runner::TestRng::deterministic_rng(RngAlgorithm::ChaCha),
    )
}

fn wild_f64() -> impl Strategy<Value = f64> {
    prop_oneof![
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(f64::NEG_INFINITY),
        Just(0.0),
        Just(-0.0),
        Just(1e300),
        Just(-1e300),
        Just(f64::MIN_POSITIVE),
        -10.0..10.0f64,
        any::<f64>(),
    ]
}

#[test]
fn arbitrary_json_text_never_panics_the_loader() {
    runner(512)
        .run(&".{0,200}", |text| {
            let _ = Model::from_json(&text);
            Ok(())
        })
        .unwrap();
}

/// Every numeric leaf of the paper-lab preset, by JSON pointer.
fn numeric_pointers(v: &serde_json::Value, at: String, out: &mut Vec<String>) {
    match v {
        serde_json::Value::Object(m) => m.iter().for_each(|(k, x)| numeric_pointers(x, format!("{at}/{k}"), out)),
        serde_json::Value::Array(a) => {
            a.iter().enumerate().for_each(|(i, x)| numeric_pointers(x, format!("{at}/{i}"), out))
        }
        serde_json::Value::Number(_) => out.push(at),
        _ => {}
    }
}

#[test]
fn any_numeric_field_set_to_any_value_never_panics_validation() {
    let base = serde_json::to_value(Scenario::preset("paper-lab").unwrap()).unwrap();
    let mut pointers = Vec::new();
    numeric_pointers(&base, String::new(), &mut pointers);
    let n = pointers.len();
    runner(400)
        .run(&(0..n, prop_oneof![-1e6..1e6f64, Just(0.0), Just(-1.0), Just(1e12), Just(1e-300)]), |(i, value)| {
            let mut v = base.clone();
            *v.pointer_mut(&pointers[i]).unwrap() = serde_json::json!(value);
            // JSON has no NaN/inf; the text form of huge values is tried too.
            if let Ok(s) = serde_json::from_value::<Scenario>(v) {
                if let Ok(model) = Model::new(s) {
                    // A valid scenario must also run a few steps without panicking.
                    let mut episode = Episode::new(Arc::new(model), 1).unwrap();
                    for _ in 0..20 {
                        if episode.step(0.1).is_err() {
                            break;
                        }
                    }
                }
            }
            Ok(())
        })
        .unwrap();
}

#[test]
fn wild_step_and_simulator_inputs_are_errors_or_clipped_never_panics() {
    let model = Arc::new(Model::new(Scenario::preset("paper-lab").unwrap()).unwrap());
    runner(300)
        .run(&(wild_f64(), wild_f64(), wild_f64(), wild_f64()), |(a, b, c, d)| {
            let mut episode = Episode::new(Arc::clone(&model), 3).unwrap();
            let r = episode.step(a);
            prop_assert_eq!(r.is_err(), !a.is_finite());
            let _ = episode.reset(None, Some(Vec2::new(b, c)));
            let _ = episode.step(d);
            let mut sim = Simulator::new(Arc::clone(&model));
            let _ = sim.reset(Some(Vec2::new(a, b)));
            let _ = sim.set_velocity(a, b, c);
            let _ = sim.attach(d);
            let _ = sim.push(a, b, c.abs().min(2.0));
            let _ = sim.push(0.1, 0.3, d);
            let _ = sim.push_regulated(a, 0.1);
            let _ = sim.free(c);
            let s = sim.state();
            // Finite inputs that were accepted keep the state finite.
            if [a, b, c, d].iter().all(|x| x.is_finite() && x.abs() < 1e3) {
                prop_assert!([s.x, s.y, s.theta, s.vx, s.vy, s.omega].iter().all(|x| x.is_finite()), "state {:?}", s);
            }
            Ok(())
        })
        .unwrap();
}

#[test]
fn simulator_refuses_calls_that_would_take_unbounded_steps() {
    let model = common::model(serde_json::json!({"timing": {"dt_control": 0.0001, "dt_physics": 0.00001}}));
    let mut sim = Simulator::new(model);
    let err = sim.free(3000.0).unwrap_err();
    assert!(err.to_string().contains("duration"), "{err}");
    sim.free(0.01).unwrap();
}

#[test]
fn non_finite_heading_is_refused_with_its_name_and_leaves_the_episode_unchanged() {
    let model = Arc::new(Model::new(Scenario::preset("paper-sim").unwrap()).unwrap());
    let mut episode = Episode::new(model, 0).unwrap();
    episode.step(0.2).unwrap();
    let before = episode.snapshot();
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let err = episode.step(bad).unwrap_err();
        assert!(err.to_string().contains("heading"), "{err}");
    }
    assert_eq!(episode.snapshot(), before, "a refused step changed the episode");
}
