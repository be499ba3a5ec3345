//! A scenario that validates never fails at reset: `task.com_sampling` is checked, at load, for
//! every CoM it can draw (a radius of 0.0859 on the 86 mm disk, unchecked, fails about 4 resets
//! in 200).

mod common;

use std::sync::Arc;

use common::scenario_from;
use compush_core::{Episode, Model};
use serde_json::json;

/// Built, never printed: a model's Debug text holds every integration cell.
fn model(patch: serde_json::Value) -> Result<Model, compush_core::ConfigError> {
    Model::new(scenario_from("paper-sim", patch))
}

/// The largest radius the error message offers, parsed back.
fn largest_offered(err: &compush_core::ConfigError) -> f64 {
    let text = err.to_string();
    let tail = text.split("the largest radius that stays inside is ").nth(1).unwrap_or_else(|| panic!("{text}"));
    tail.split(' ').next().unwrap().parse().unwrap()
}

fn resets_all(m: Model, seeds: u64) {
    let mut e = Episode::new(Arc::new(m), 0).unwrap();
    for seed in 0..seeds {
        e.reset(Some(seed), None).unwrap_or_else(|err| panic!("seed {seed}: {err}"));
    }
}

#[test]
fn a_sampling_disk_past_the_pressure_fields_region_is_refused_at_load() {
    for patch in [
        json!({"task": {"com_sampling": {"radius": 0.0859}}}),
        json!({"task": {"com_sampling": {"radius": 0.085}}, "floor": {"integration_cells": 8}}),
        json!({"task": {"com_sampling": {"radius": 0.08}}, "floor": {"tier": "grid", "grid_cells": 4}}),
    ] {
        let Err(err) = model(patch.clone()) else { panic!("{patch} accepted") };
        assert_eq!(err.field(), Some("task.com_sampling.radius"), "{patch}: {err}");
    }
}

#[test]
fn the_largest_radius_offered_validates_and_every_reset_succeeds() {
    for base in
        [json!({}), json!({"floor": {"integration_cells": 8}}), json!({"floor": {"tier": "grid", "grid_cells": 4}})]
    {
        let mut patch = base.clone();
        patch["task"] = json!({"com_sampling": {"radius": 0.0859}});
        let Err(err) = model(patch.clone()) else { panic!("{patch} accepted") };
        let limit = largest_offered(&err);
        patch["task"] = json!({"com_sampling": {"radius": limit * 0.999}});
        resets_all(model(patch).unwrap_or_else(|e| panic!("{base}: {e}")), 500);
    }
}
