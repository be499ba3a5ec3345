//! An off-CoM push turns the payload in the sense of its moment, and the heading that pushes
//! without turning passes through the centre of friction (Mason's voting theorem, Mason 1986,
//! "Mechanics and planning of manipulator pushing operations"), also when a non-uniform μ field
//! moves that centre away from the CoM, which the study assumed away. The zero-turn heading is
//! found by bisection on the steady turning rate under the speed-regulated push (quasi-static
//! pushing: with the speed held, inertia does not bias the line).

mod common;

use compush_core::Simulator;
use serde_json::{json, Value};

/// Steady turning rate after pushing `duration` at `heading` from the first attachment.
fn turning_rate(patch: &Value, heading: f64) -> f64 {
    let mut sim = common::simulator(patch.clone());
    sim.push_regulated(heading, 1.5).unwrap();
    sim.state().omega
}

/// The zero-turn heading by bisection on the turning rate's sign over ±60°.
fn zero_turn_heading(patch: &Value) -> f64 {
    let (mut lo, mut hi) = (-1.0_f64, 1.0_f64);
    let sign_lo = turning_rate(patch, lo).signum();
    assert_ne!(sign_lo, turning_rate(patch, hi).signum(), "no sign change over ±57°");
    for _ in 0..40 {
        let mid = 0.5 * (lo + hi);
        if turning_rate(patch, mid).signum() == sign_lo {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// Distance from `p` to the line through the first attachment point along `heading`.
fn distance_to_line(sim: &Simulator, heading: f64, p: [f64; 2]) -> f64 {
    let a = sim.model().attachments[0];
    let d = a.direction(heading);
    let q = [p[0] - a.point.x, p[1] - a.point.y];
    (q[0] * d.y - q[1] * d.x).abs()
}

#[test]
fn off_com_push_turns_the_payload_in_the_sense_of_its_moment() {
    for tier in ["grid", "ellipsoid"] {
        let patch = json!({"floor": {"tier": tier}});
        // Attached at (R, 0), inward normal −x: a positive heading points the force below the
        // centre, a clockwise (negative) moment about it.
        assert!(turning_rate(&patch, 0.3) < 0.0, "{tier}: +0.3 rad did not turn clockwise");
        assert!(turning_rate(&patch, -0.3) > 0.0, "{tier}: −0.3 rad did not turn counter-clockwise");
    }
}

#[test]
fn zero_turn_heading_passes_through_the_com_with_uniform_friction() {
    let com = [0.02268, -0.01512];
    for tier in ["grid", "ellipsoid"] {
        let patch = json!({"floor": {"tier": tier}, "payload": {"com": com}});
        let heading = zero_turn_heading(&patch);
        let sim = common::simulator(patch);
        let miss = distance_to_line(&sim, heading, com);
        assert!(miss < 0.5e-3, "{tier}: the zero-turn line misses the CoM by {} mm", miss * 1e3);
    }
}

#[test]
fn zero_turn_heading_passes_through_the_centre_of_friction_not_the_com() {
    let com = [0.0, 0.0];
    for tier in ["grid", "ellipsoid"] {
        // The upper half (y > 0) has twice the friction: the centre of friction moves up.
        let patch = json!({
            "floor": {"tier": tier, "mu_field": {"kind": "halves", "angle_deg": 90.0, "ratio": 2.0}},
            "payload": {"com": com}
        });
        let heading = zero_turn_heading(&patch);
        let sim = common::simulator(patch);
        let cof = sim.body().cof;
        assert!(cof.y > 0.005, "{tier}: centre of friction at {cof:?}, expected well above the CoM");
        let miss_cof = distance_to_line(&sim, heading, [cof.x, cof.y]);
        let miss_com = distance_to_line(&sim, heading, com);
        assert!(miss_cof < 0.5e-3, "{tier}: the zero-turn line misses the CoF by {} mm", miss_cof * 1e3);
        assert!(miss_com > 4e-3, "{tier}: the zero-turn line passes within {} mm of the CoM", miss_com * 1e3);
    }
}
