//! Every invalid scenario field is rejected once, at construction, with an error that names the
//! field and shows the bad value; nothing invalid reaches the simulator.

mod common;

use compush_core::{ConfigError, Model, Scenario};
use serde_json::{json, Value};

fn rejected(patch: Value) -> ConfigError {
    let mut base = serde_json::to_value(Scenario::preset("paper-sim").unwrap()).unwrap();
    common::merge(&mut base, patch.clone());
    match Scenario::from_json(&base.to_string()) {
        Err(e) => e,
        Ok(s) => Model::new(s).err().unwrap_or_else(|| panic!("accepted invalid patch {patch}")),
    }
}

#[test]
fn each_invalid_field_is_named_in_the_error() {
    let cases: Vec<(Value, &str)> = vec![
        (json!({"payload": {"mass": -0.1}}), "payload.mass"),
        (json!({"payload": {"mass": 0.0}}), "payload.mass"),
        (json!({"payload": {"com": [0.2, 0.0]}}), "payload.com"),
        (json!({"payload": {"com": [0.0859, 0.0]}}), "payload.com"),
        (
            json!({"payload": {"point_masses": [{"mass": 0.1, "position": [0.1, 0.0]}]}}),
            "payload.point_masses[0].position",
        ),
        (
            json!({"payload": {"point_masses": [{"mass": -1.0, "position": [0.0, 0.0]}]}}),
            "payload.point_masses[0].mass",
        ),
        (json!({"payload": {"shape": {"kind": "disk", "radius": -1.0}}}), "payload.shape.radius"),
        (json!({"payload": {"shape": {"kind": "rectangle", "width": 0.1, "height": 0.0}}}), "payload.shape.height"),
        (
            json!({"payload": {"shape": {"kind": "polygon", "vertices": [[0.0, 0.0], [0.1, 0.1], [0.1, 0.0], [0.0, 0.1]]}}}),
            "payload.shape",
        ),
        (json!({"payload": {"shape": {"kind": "polygon", "vertices": [[0.0, 0.0], [0.1, 0.1]]}}}), "payload.shape"),
        (json!({"floor": {"mu": 0.0}}), "floor.mu"),
        (json!({"floor": {"mu": -0.3}}), "floor.mu"),
        (json!({"floor": {"mu_field": {"kind": "linear", "gradient": [-20.0, 0.0]}}}), "floor.mu_field"),
        (json!({"floor": {"mu_field": {"kind": "halves", "angle_deg": 0.0, "ratio": 0.0}}}), "floor.mu_field.ratio"),
        (json!({"floor": {"grid_cells": 1}}), "floor.grid_cells"),
        (json!({"floor": {"gravity": 0.0}}), "floor.gravity"),
        (json!({"pusher": {"max_force": 0.0}}), "pusher.max_force"),
        (json!({"pusher": {"speed": -0.01}}), "pusher.speed"),
        (json!({"attachments_deg": []}), "attachments_deg"),
        (json!({"timing": {"dt_control": 0.0}}), "timing.dt_control"),
        (json!({"timing": {"dt_physics": -0.001}}), "timing.dt_physics"),
        (json!({"timing": {"dt_physics": 0.003}}), "timing.dt_physics"),
        (json!({"timing": {"dt_physics": 0.05}}), "timing.dt_physics"),
        (json!({"task": {"theta_min_deg": 12.0}}), "task.theta_max_deg"),
        (json!({"task": {"t_check": 0.0}}), "task.t_check"),
        (json!({"task": {"phase_time_limit": 2.0}}), "task.phase_time_limit"),
        (json!({"task": {"min_valid_fraction": 1.5}}), "task.min_valid_fraction"),
        (json!({"task": {"com_sampling": {"radius": 0.09}}}), "task.com_sampling.radius"),
        (json!({"sensing": {"yaw_noise_deg": -1.0}}), "sensing.yaw_noise_deg"),
        (json!({"sensing": {"occlusion": {"mean_time_between": 0.0, "mean_duration": 0.2}}}), "sensing.occlusion"),
        (json!({"slip": {"force_loss": 1.5}}), "slip.force_loss"),
        (json!({"reward": {"time_weight": -1.0}}), "reward.time_weight"),
        // Accepted, these would abort the process (a window of 1e9 samples allocated up front)
        // or hang (1e300 physics steps in one call).
        (json!({"task": {"t_check": 1e9, "phase_time_limit": 2e9}}), "task.t_check"),
        (json!({"timing": {"dt_control": 1e-300, "dt_physics": 1e-300}}), "timing.dt_control"),
        (json!({"timing": {"dt_control": 0.02, "dt_physics": 1e-7}}), "timing.dt_physics"),
    ];
    for (patch, field) in cases {
        let err = rejected(patch.clone());
        let message = err.to_string();
        assert!(message.contains(field), "patch {patch}: error does not name `{field}`: {message}");
    }
}

/// Regression: the sensing, slip and attitude sections were checked in a dialect of their own
/// that returned `(field, message)` pairs, wrapped into a `ConfigError` with an empty value and
/// the value folded into the reason; their errors now carry field path, value and accepted
/// range like every other section's.
#[test]
fn sensing_slip_and_attitude_errors_carry_field_value_and_range() {
    for (patch, field, value, reason) in [
        (
            json!({"sensing": {"yaw_noise_deg": -1.0}}),
            "sensing.yaw_noise_deg",
            "-1",
            "must be a finite number >= 0 [deg]",
        ),
        (json!({"sensing": {"latency_steps": 1001}}), "sensing.latency_steps", "1001", "must be in 0..=1000 [steps]"),
        (
            json!({"sensing": {"occlusion": {"mean_time_between": 0.0, "mean_duration": 0.2}}}),
            "sensing.occlusion.mean_time_between",
            "0",
            "must be a finite number > 0 [s]",
        ),
        (json!({"slip": {"force_loss": 1.5}}), "slip.force_loss", "1.5", "must be in [0, 1]"),
        (json!({"slip": {"mean_duration": -0.5}}), "slip.mean_duration", "-0.5", "must be a finite number > 0 [s]"),
        (json!({"attitude": {"gain_b": 0.5}}), "attitude.gain_b", "0.5", "must be a finite number >= 1"),
        (
            json!({"attitude": {"max_rate_deg": 0.0}}),
            "attitude.max_rate_deg",
            "0",
            "must be a finite number > 0 [deg/s]",
        ),
    ] {
        let err = rejected(patch.clone());
        let expected = ConfigError::Invalid { field: field.into(), value: value.into(), reason: reason.into() };
        assert_eq!(err, expected, "patch {patch}");
        assert_eq!(err.to_string(), format!("scenario field `{field}` = {value}: {reason}"));
    }
}

#[test]
fn unknown_fields_and_wrong_types_are_parse_errors_naming_the_key() {
    for (text, key, field) in [
        (r#"{"payload": {"masss": 0.2}}"#, "masss", "payload.masss"),
        (r#"{"flor": {}}"#, "flor", "flor"),
        (r#"{"floor": {"mu": "high"}}"#, "invalid type", "floor.mu"),
        (r#"{"floor": {"tier": "exact"}}"#, "exact", "floor.tier"),
        (r#"{"payload": {"shape": {"kind": "hexagon"}}}"#, "hexagon", "payload.shape.kind"),
        (r#"{"payload": {"com": [0.0, 0.0, 0.0]}}"#, "too many elements", "payload.com"),
        (
            r#"{"payload": {"point_masses": [{"mass": "x", "position": [0, 0]}]}}"#,
            "invalid type",
            "payload.point_masses[0].mass",
        ),
        (r#"{"floor": {"mu": 0.2}} trailing"#, "trailing", "scenario"),
        (r#"[1, 2]"#, "JSON object", "scenario"),
    ] {
        let err = Scenario::from_json(text).unwrap_err();
        assert!(matches!(err, ConfigError::Parse { .. }), "{text}: {err:?}");
        assert!(err.to_string().contains(key), "{text}: message does not mention {key}: {err}");
        assert_eq!(err.field(), Some(field), "{text}: {err}");
        // Positions in text the user may not have written are left out of type errors.
        if field != "scenario" {
            assert!(!err.to_string().contains("column"), "{text}: {err}");
        }
    }
}

#[test]
fn unknown_preset_lists_the_known_ones() {
    let err = Scenario::preset("paper-sum").unwrap_err();
    let message = err.to_string();
    assert!(
        message.contains("paper-sum") && message.contains("paper-sim") && message.contains("paper-lab"),
        "{message}"
    );
}

#[test]
fn every_shipped_preset_is_valid_and_round_trips_through_json() {
    for (name, _) in compush_core::spec::PRESETS {
        let scenario = Scenario::preset(name).unwrap();
        Model::new(scenario.clone()).unwrap_or_else(|e| panic!("preset {name} invalid: {e}"));
        assert_eq!(Scenario::from_json(&scenario.to_json()).unwrap(), scenario, "preset {name} does not round-trip");
    }
    // The defaults are the paper-sim preset (with its name).
    assert_eq!(Scenario::default(), Scenario::preset("paper-sim").unwrap());
}

#[test]
fn a_named_value_of_another_type_lists_the_names() {
    // (And a thin rectangle is refused for its integration grid, named as such.)
    let thin = common::scenario(
        serde_json::json!({"payload": {"shape": {"kind": "rectangle", "width": 0.002, "height": 0.07}}}),
    );
    let err = compush_core::Model::new(thin).unwrap_err().to_string();
    assert!(err.contains("raise floor.integration_cells") && err.contains("inside the shape, but"), "{err}");
    // Regression: `pusher.mode: 3`, `floor.tier: null` and `task.estimate_lines: true` said
    // "expected value at line 1 column 358", a column of JSON the user never wrote.
    for (field, value) in [
        ("pusher.mode", serde_json::json!(3)),
        ("floor.tier", serde_json::Value::Null),
        ("task.estimate_lines", serde_json::json!(true)),
        ("task.stop_rule", serde_json::json!([1])),
    ] {
        let (section, key) = field.split_once('.').unwrap();
        let mut doc = serde_json::to_value(compush_core::Scenario::preset("paper-sim").unwrap()).unwrap();
        doc[section][key] = value.clone();
        let err = compush_core::Scenario::from_json(&doc.to_string()).unwrap_err();
        let text = err.to_string();
        assert_eq!(err.field(), Some(field), "{text}");
        assert!(text.contains("expected one of \""), "{field} = {value}: {text}");
        assert!(!text.contains("line 1"), "{text}");
    }
}

#[test]
fn the_listed_names_are_the_enums_names() {
    // NAMED_VALUES is a copy of the enums' serde names: each name parses, and serde's own
    // message for an unknown name lists exactly them.
    for (field, names) in compush_core::spec::NAMED_VALUES {
        let (section, key) = field.split_once('.').unwrap();
        let base = serde_json::to_value(compush_core::Scenario::preset("paper-sim").unwrap()).unwrap();
        for name in *names {
            let mut doc = base.clone();
            doc[section][key] = serde_json::json!(name);
            assert!(compush_core::Scenario::from_json(&doc.to_string()).is_ok(), "{field} = {name}");
        }
        let mut doc = base.clone();
        doc[section][key] = serde_json::json!("no-such-name");
        let text = compush_core::Scenario::from_json(&doc.to_string()).unwrap_err().to_string();
        for name in *names {
            assert!(text.contains(&format!("`{name}`")), "{field}: {text} does not list {name}");
        }
        let listed = text.matches('`').count() / 2;
        // The field, the unknown name and every variant: as many names as the table, no more.
        assert_eq!(listed, names.len() + 2, "{field}: {text}");
    }
}

#[test]
fn a_section_written_as_an_array_is_refused() {
    // Regression: `floor.mu_map: [0.3, 0.1]` was read as a struct from an array, field by
    // field, which the top level refuses for good reason.
    for (patch, field) in [
        (json!({"floor": {"mu_map": [0.3, 0.1]}}), "floor.mu_map"),
        (json!({"sensing": {"occlusion": [8.0, 0.3]}}), "sensing.occlusion"),
        (json!({"slip": [0.2, 0.15, 0.5, 5.0]}), "slip"),
        (json!({"payload": {"point_masses": [[0.1, [0.0, 0.0], 0.01]]}}), "payload.point_masses[0]"),
    ] {
        let mut doc = serde_json::to_value(Scenario::preset("paper-sim").unwrap()).unwrap();
        common::merge(&mut doc, patch.clone());
        let err = Scenario::from_json(&doc.to_string()).unwrap_err();
        assert_eq!(err.field(), Some(field), "{patch}: {err}");
        assert!(err.to_string().contains("must be a JSON object"), "{err}");
    }
}

#[test]
fn every_section_of_the_presets_is_listed_as_one() {
    // STRUCT_FIELDS must name every object a scenario holds, or an array there slips through.
    fn objects(value: &Value, path: &str, out: &mut Vec<String>) {
        if let Value::Object(map) = value {
            if !path.is_empty() {
                out.push(path.to_string());
            }
            for (k, v) in map {
                let p = if path.is_empty() { k.clone() } else { format!("{path}.{k}") };
                objects(v, &p, out);
            }
        }
    }
    for preset in ["paper-sim", "paper-lab", "paper-lab-v2", "fast-push-lab"] {
        let doc = serde_json::to_value(Scenario::preset(preset).unwrap()).unwrap();
        let mut found = Vec::new();
        objects(&doc, "", &mut found);
        for path in found {
            assert!(compush_core::spec::STRUCT_FIELDS.contains(&path.as_str()), "{preset}: {path} not listed");
        }
    }
}

#[test]
fn a_type_error_inside_a_tagged_section_names_the_field() {
    // Regression: `pusher.response.time_constant: "x"` was reported as `pusher.response`.
    let mut doc = serde_json::to_value(Scenario::preset("paper-sim").unwrap()).unwrap();
    common::merge(&mut doc, json!({"pusher": {"response": {"kind": "lag", "time_constant": "x"}}}));
    let err = Scenario::from_json(&doc.to_string()).unwrap_err();
    assert_eq!(err.field(), Some("pusher.response.time_constant"), "{err}");
    assert!(err.to_string().contains("invalid type: string \"x\""), "{err}");
}
