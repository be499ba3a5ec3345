//! `pusher.mode`, `pusher.integral_time` and `pusher.response` parse from their documented JSON
//! forms, default as documented (mode `regulated`, integral time 0.2 s, response none; the
//! study presets say `proportional`), and bad values are rejected at construction with an
//! error naming the field path and showing the value.

use compush_core::{Model, PushResponse, PusherMode, Scenario};
use serde_json::json;

fn with_pusher(pusher: serde_json::Value) -> Result<Scenario, String> {
    let mut v = serde_json::to_value(Scenario::preset("paper-sim").unwrap()).unwrap();
    v["pusher"] = pusher;
    serde_json::from_value(v).map_err(|e| e.to_string())
}

#[test]
fn json_forms_and_defaults() {
    let d = Scenario::default().pusher;
    assert_eq!(d.mode, PusherMode::Regulated);
    assert_eq!(d.integral_time, 0.2);
    assert_eq!(d.response, PushResponse::None);
    // The v0 presets keep the proportional regulator they were published with; v1's run the PI one.
    for name in ["fast-push", "fast-push-lab", "fast-push-3pt"] {
        assert_eq!(Scenario::preset(name).unwrap().pusher.mode, PusherMode::Proportional, "{name}");
    }
    for name in ["paper-sim", "paper-lab", "paper-sim-3pt"] {
        assert_eq!(Scenario::preset(name).unwrap().pusher.mode, PusherMode::Regulated, "{name}");
    }
    for (text, mode) in [
        ("proportional", PusherMode::Proportional),
        ("regulated", PusherMode::Regulated),
        ("constant", PusherMode::Constant),
        ("kinematic", PusherMode::Kinematic),
    ] {
        assert_eq!(with_pusher(json!({"mode": text})).unwrap().pusher.mode, mode);
    }
    assert!(with_pusher(json!({"mode": "Regulated"})).is_err());
    let s = with_pusher(json!({"response": {"kind": "lag", "time_constant": 0.15}})).unwrap();
    assert_eq!(s.pusher.response, PushResponse::Lag { time_constant: 0.15 });
    let s = with_pusher(json!({"response": {"kind": "rate_limit", "max_rate_deg": 90}})).unwrap();
    assert_eq!(s.pusher.response, PushResponse::RateLimit { max_rate_deg: 90.0 });
    assert_eq!(with_pusher(json!({"response": {"kind": "none"}})).unwrap().pusher.response, PushResponse::None);
    assert!(with_pusher(json!({"response": {"kind": "lag", "tau": 0.1}})).is_err(), "unknown field accepted");
    assert!(with_pusher(json!({"response": {"kind": "lag"}})).is_err(), "missing time constant accepted");
    // Round trip through JSON.
    let s = with_pusher(json!({"mode": "kinematic", "response": {"kind": "rate_limit", "max_rate_deg": 45}})).unwrap();
    assert_eq!(Scenario::from_json(&s.to_json()).unwrap(), s);
}

#[test]
fn bad_values_name_the_field() {
    for (pusher, field, value) in [
        (json!({"integral_time": 0.0}), "pusher.integral_time", "0"),
        (json!({"integral_time": -0.2}), "pusher.integral_time", "-0.2"),
        (json!({"response": {"kind": "lag", "time_constant": 0.0}}), "pusher.response.time_constant", "0"),
        (json!({"response": {"kind": "lag", "time_constant": -1.0}}), "pusher.response.time_constant", "-1"),
        (json!({"response": {"kind": "rate_limit", "max_rate_deg": 0.0}}), "pusher.response.max_rate_deg", "0"),
        (json!({"response": {"kind": "rate_limit", "max_rate_deg": -5.0}}), "pusher.response.max_rate_deg", "-5"),
    ] {
        let err = Model::new(with_pusher(pusher.clone()).unwrap()).unwrap_err();
        assert_eq!(err.field(), Some(field), "{pusher}: {err}");
        let message = err.to_string();
        assert!(message.contains(value) && message.contains("> 0"), "{message}");
    }
    // Non-finite values cannot be written in JSON; set them directly.
    let mut s = Scenario::default();
    s.pusher.integral_time = f64::INFINITY;
    assert_eq!(Model::new(s.clone()).unwrap_err().field(), Some("pusher.integral_time"));
    s.pusher.integral_time = 0.2;
    s.pusher.response = PushResponse::Lag { time_constant: f64::NAN };
    assert_eq!(Model::new(s.clone()).unwrap_err().field(), Some("pusher.response.time_constant"));
    s.pusher.response = PushResponse::RateLimit { max_rate_deg: f64::INFINITY };
    assert_eq!(Model::new(s).unwrap_err().field(), Some("pusher.response.max_rate_deg"));
}
