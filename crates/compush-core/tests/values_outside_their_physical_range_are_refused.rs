//! Every bounded parameter is refused outside its physical range with an error naming it, the
//! published table of ranges is the one the code checks, and a state that overflows anyway
//! raises `Diverged` and leaves the state as it was.

mod common;

use std::sync::Arc;

use common::scenario_from;
use compush_core::spec::PHYSICAL_RANGES;
use compush_core::{Model, SimError, Simulator};
use serde_json::json;

#[test]
fn values_past_their_ceiling_are_refused_naming_the_field() {
    // Values past their ceiling break a run: a featherweight payload pushed with astronomic
    // forces gives NaN at the second step; a mu_jitter of 40 makes snapshots unloadable.
    for (patch, field) in [
        (json!({"payload": {"mass": 1e-300}}), "payload.mass"),
        (json!({"pusher": {"max_force": 1e300}}), "pusher.max_force"),
        (json!({"pusher": {"wheel_mu": 1e300}}), "pusher.wheel_mu"),
        (json!({"pusher": {"speed": 1e10}}), "pusher.speed"),
        (json!({"pusher": {"gain": 1e300}}), "pusher.gain"),
        (json!({"floor": {"mu_jitter": 40.0}}), "floor.mu_jitter"),
        (json!({"floor": {"mu": 1e9}}), "floor.mu"),
        (json!({"attachments_deg": [1e300]}), "attachments_deg[0]"),
        (json!({"payload": {"point_masses": [{"mass": 1e9, "position": [0.0, 0.0]}]}}), "payload.point_masses[0].mass"),
        (json!({"sensing": {"yaw_noise_deg": 1e6}}), "sensing.yaw_noise_deg"),
        (json!({"slip": {"rate": 1e9}}), "slip.rate"),
    ] {
        let Err(err) = Model::new(scenario_from("paper-sim", patch.clone())) else { panic!("{patch} accepted") };
        assert_eq!(err.field(), Some(field), "{patch}: {err}");
        assert!(err.to_string().contains("must be in ["), "{patch}: {err}");
    }
}

#[test]
fn the_published_table_is_the_checked_one() {
    let doc = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/physics.md")).unwrap();
    for (field, lo, hi, unit) in PHYSICAL_RANGES {
        let row = format!("| `{field}` | {lo:e} | {hi:e} | {unit} |");
        assert!(doc.contains(&row), "docs/physics.md lacks the row {row}");
    }
}

#[test]
fn an_overflowing_state_raises_and_is_left_as_it_was() {
    let model = Arc::new(Model::new(scenario_from("paper-sim", json!({}))).unwrap());
    let mut sim = Simulator::new(model);
    sim.set_velocity(1e308, 0.0, 1e308).unwrap();
    let before = sim.state();
    assert!(matches!(sim.free(1.0), Err(SimError::Diverged { .. })));
    let after = sim.state();
    assert_eq!([before.x, before.vx, before.omega, before.t], [after.x, after.vx, after.omega, after.t]);
    assert!(matches!(sim.push(0.0, 1.7e308, 1.0), Err(SimError::Diverged { .. })));
}
