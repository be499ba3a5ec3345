//! A wheel-slip event belongs to the episode it started in: the next episode starts with no
//! event in progress, however the previous one ended, whether it is reset with a seed (every
//! stream fresh from it) or without one (the slip stream continued).
//!
//! Regression: `Episode::reset(None, …)` cloned the previous episode's slip model whole, so an
//! event in progress at the end of one episode went on weakening and turning the first pushes of
//! the next.

mod common;

use std::sync::Arc;

use compush_core::{Episode, Model, Vec2};
use serde_json::{json, Value};

/// `paper-lab` with slip events that start within a few steps and outlast any episode.
fn slippery() -> Arc<Model> {
    let patch = json!({
        "slip": {"rate": 5.0, "mean_duration": 100.0, "force_loss": 0.5},
        "task": {"phase_time_limit": 6.0},
    });
    Arc::new(Model::new(common::scenario_from("paper-lab", patch)).unwrap())
}

const COM: Vec2 = Vec2::new(0.01, -0.008);

/// The slip model's time left in its current event, read from the episode's snapshot.
fn slip_remaining(episode: &Episode) -> f64 {
    let snapshot: Value = serde_json::from_str(&episode.snapshot()).unwrap();
    snapshot["state"]["slip"]["remaining"].as_f64().expect("the snapshot layout has state.slip.remaining")
}

/// An episode on `model` that has run a whole search and ended inside a slip event.
fn ended_inside_an_event(model: &Arc<Model>, seed: u64) -> Episode {
    let mut episode = Episode::new(Arc::clone(model), seed).unwrap();
    episode.reset(Some(seed), Some(COM)).unwrap();
    common::run_binary_search(&mut episode, 20_000);
    assert!(episode.is_done(), "the previous episode did not finish");
    assert!(slip_remaining(&episode) > 0.0, "the previous episode did not end inside a slip event");
    episode
}

#[test]
fn a_seeded_reset_does_not_depend_on_how_the_previous_episode_ended() {
    let model = slippery();
    let mut fresh = Episode::new(Arc::clone(&model), 42).unwrap();
    fresh.reset(Some(42), Some(COM)).unwrap();
    let mut reused = ended_inside_an_event(&model, 3);
    reused.reset(Some(42), Some(COM)).unwrap();
    assert_eq!(slip_remaining(&reused), 0.0);
    assert_eq!(common::run_binary_search(&mut reused, 2000), common::run_binary_search(&mut fresh, 2000));
}

#[test]
fn an_unseeded_reset_continues_the_slip_stream_but_not_the_event() {
    let model = slippery();
    let mut carried = ended_inside_an_event(&model, 3);
    // The same episode with its event ended by hand: the same slip stream, no event in progress.
    let mut snapshot: Value = serde_json::from_str(&carried.snapshot()).unwrap();
    snapshot["state"]["slip"]["remaining"] = json!(0.0);
    snapshot["state"]["slip"]["current"] = json!({"force_scale": 1.0, "heading_offset": 0.0});
    let mut ended = Episode::restore(&snapshot.to_string()).unwrap();
    carried.reset(None, Some(COM)).unwrap();
    ended.reset(None, Some(COM)).unwrap();
    assert_eq!(slip_remaining(&carried), 0.0, "a slip event carried into the next episode");
    assert_eq!(carried.snapshot(), ended.snapshot());
    assert_eq!(common::run_binary_search(&mut carried, 2000), common::run_binary_search(&mut ended, 2000));
}
