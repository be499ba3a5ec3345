//! A disk sliding without push (CoM at the centroid) decelerates at exactly μg: it stops at
//! t = v0/(μg) after v0²/(2μg), without turning. Exact stick makes the stop a finite event (the
//! velocity is exactly zero, not small), so the stop time is known to one physics step; a 1 ms
//! step keeps that under 1 % here. Both friction tiers must agree with the closed form.

mod common;

use serde_json::json;

fn slide(tier: &str) {
    let mut sim =
        common::simulator(json!({"floor": {"tier": tier}, "timing": {"dt_control": 0.02, "dt_physics": 0.001}}));
    let (mu, g) = (0.12, 9.81);
    let v0 = 0.2;
    sim.set_velocity(v0 * 0.6, v0 * 0.8, 0.0).unwrap();
    let h = sim.model().dt_physics();
    let mut steps = 0;
    while sim.state().vx != 0.0 || sim.state().vy != 0.0 {
        sim.free(h).unwrap();
        steps += 1;
        assert!(steps < 100_000, "{tier}: the disk never came to rest");
    }
    let s = sim.state();
    let t_expected = v0 / (mu * g);
    let d_expected = v0 * v0 / (2.0 * mu * g);
    let distance = s.x.hypot(s.y);
    assert!((s.t - t_expected).abs() <= 0.01 * t_expected, "{tier}: stopped at {} s, expected {t_expected} s", s.t);
    assert!((distance - d_expected).abs() <= 0.01 * d_expected, "{tier}: slid {distance} m, expected {d_expected} m");
    assert!(s.theta.abs() < 1e-12 && s.omega == 0.0, "{tier}: turned by {} rad", s.theta);
    // Exactly at rest: further free steps change nothing.
    sim.free(1.0).unwrap();
    assert_eq!((sim.state().x, sim.state().y), (s.x, s.y), "{tier}: crept after stopping");
}

#[test]
fn grid_tier_disk_slides_to_rest_at_v0_over_mu_g() {
    slide("grid");
}

#[test]
fn ellipsoid_tier_disk_slides_to_rest_at_v0_over_mu_g() {
    slide("ellipsoid");
}
