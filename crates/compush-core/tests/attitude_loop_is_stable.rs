//! The attitude-correction loop (the study's Eq. 3/5, `AttitudeCorrection`) with `paper-lab`'s
//! parameters stays stable while the payload turns at a steady 1–20 °/s: the attitude error
//! e_r never grows. Per control step the error gains the payload's turn, e ← e + ω·dt, then
//! loses u_r(e)·dt, so in the linear branch (u_r = k·e, k = 1/s) it settles at the fixed point
//! e* = ω·(1 − k·dt)/k (the rate/gain relation ω/k, less one step's correction), which holds
//! while e* is at most the threshold (ω ≤ 5.1 °/s here). Faster, the exponential branch takes
//! over above the threshold, and since its rate there, A·B^(threshold + C) ≈ 28.8 °/s, exceeds
//! ω, it pins the error in [threshold − A·B^(threshold + C)·dt, threshold].

use compush_core::robot::perturbation::AttitudeCorrection;
use compush_core::Scenario;

const STEPS: usize = 3000;

/// The attitude error [deg] after each control step at a steady turn of `rate_deg` [deg/s].
fn errors(rate_deg: f64) -> (Vec<f64>, compush_core::spec::AttitudeSpec, f64) {
    let s = Scenario::preset("paper-lab").unwrap();
    let dt = s.timing.dt_control;
    let mut a = AttitudeCorrection::new(&s.attitude);
    let mut out = Vec::with_capacity(STEPS);
    for _ in 0..STEPS {
        let p = a.step(rate_deg.to_radians() * dt, dt);
        assert_eq!(p.heading_offset, -a.error(), "the force is rotated by minus the error");
        out.push(a.error().to_degrees());
    }
    (out, s.attitude, dt)
}

#[test]
fn paper_lab_attitude_config_is_the_studys() {
    let c = Scenario::preset("paper-lab").unwrap().attitude;
    assert!(c.enabled);
    assert_eq!((c.gain_a, c.gain_b, c.gain_c), (1.5, 1.1, 26.0));
    assert_eq!((c.linear_threshold_deg, c.max_rate_deg), (5.0, 180.0));
}

#[test]
fn linear_branch_settles_at_rate_over_gain() {
    for rate in [1.0, 2.0, 3.5, 5.0] {
        let (e, c, dt) = errors(rate);
        let k = 1.0; // u_r = e_r: [deg/s per deg]
        let fixed = rate * (1.0 - k * dt) / k;
        assert!(fixed <= c.linear_threshold_deg);
        // Monotone approach from 0, never above the fixed point.
        assert!(e.windows(2).all(|w| w[1] >= w[0] - 1e-12 && w[1] <= fixed + 1e-9), "{rate} °/s: not monotone");
        let last = *e.last().unwrap();
        assert!((last - fixed).abs() < 1e-9, "{rate} °/s: steady error {last}° vs ω(1 − k·dt)/k = {fixed}°");
        // Within a step's correction of the continuous-time relation ω/k.
        assert!((last - rate / k).abs() <= rate * dt + 1e-9);
    }
}

#[test]
fn faster_turns_are_pinned_at_the_threshold() {
    for rate in [6.0, 8.0, 10.0, 15.0, 20.0] {
        let (e, c, dt) = errors(rate);
        let edge_rate = c.gain_a * c.gain_b.powf(c.linear_threshold_deg + c.gain_c);
        assert!(edge_rate > rate && edge_rate < c.max_rate_deg);
        let (lo, hi) = (c.linear_threshold_deg - edge_rate * dt, c.linear_threshold_deg);
        let settled = &e[STEPS / 3..];
        assert!(
            settled.iter().all(|&x| x >= lo - 1e-9 && x <= hi + 1e-9),
            "{rate} °/s: error left [{lo}, {hi}]°: {:?}",
            (settled.iter().cloned().fold(f64::INFINITY, f64::min), settled.iter().cloned().fold(0.0, f64::max))
        );
        // Bounded, not growing: the last third's peak is no higher than the middle third's.
        let peak = |s: &[f64]| s.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        assert!(peak(&e[2 * STEPS / 3..]) <= peak(&e[STEPS / 3..2 * STEPS / 3]) + 1e-9, "{rate} °/s: error grows");
        // The linear relation would say ω(1 − dt) > threshold: the pinning is what holds it.
        assert!(rate * (1.0 - dt) > c.linear_threshold_deg);
    }
}

#[test]
fn turning_the_other_way_mirrors_the_error() {
    for rate in [3.0, 12.0] {
        let (pos, _, _) = errors(rate);
        let (neg, _, _) = errors(-rate);
        for (p, n) in pos.iter().zip(&neg) {
            assert_eq!(*p, -n);
        }
    }
}
