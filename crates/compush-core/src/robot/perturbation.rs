//! Imperfections of the real pushing robot acting on its push force: wheel slip and attitude-correction lag.

use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Exp1, StandardNormal};
use serde::{Deserialize, Serialize};

use crate::spec::{AttitudeSpec, SlipSpec};

/// Multiplier and rotation applied to the commanded push force, in the robot's body frame.
/// `Default` is [`ForcePerturbation::NONE`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ForcePerturbation {
    /// Factor on the force magnitude \[-\]; 1 leaves it unchanged.
    pub force_scale: f64,
    /// Rotation of the force direction \[rad\], counter-clockwise positive; 0 leaves it unchanged.
    pub heading_offset: f64,
}

impl ForcePerturbation {
    /// No perturbation: scale 1, offset 0.
    pub const NONE: Self = Self { force_scale: 1.0, heading_offset: 0.0 };

    /// Composition of two perturbations acting together: scales multiply, offsets add.
    #[must_use]
    pub fn then(self, other: Self) -> Self {
        Self {
            force_scale: self.force_scale * other.force_scale,
            heading_offset: self.heading_offset + other.heading_offset,
        }
    }
}

impl Default for ForcePerturbation {
    fn default() -> Self {
        Self::NONE
    }
}

/// Wheel-slip events: a Poisson process of rate `rate` in slip-free time, stepped once per control
/// step; each event lasts an exponential time and meanwhile scales the force by `1 - force_loss`
/// and rotates it by a heading error drawn once per event.
///
/// An event covers every step that starts while it is in progress, so its duration is rounded up
/// to whole steps (mean covered time ≈ `mean_duration + dt / 2`).
///
/// Draw order of [`WheelSlip::step`] (fixed, so a run is reproducible from its seed), only while
/// no event is in progress and `rate > 0`: one uniform in `[0, 1)` (does an event start?); if one
/// starts, one `Exp(1)` draw (its duration) then, if `heading_error_deg > 0`, one standard normal
/// (its heading error).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WheelSlip {
    /// Event hazard \[1/s\]; `<= 0` or NaN disables.
    rate: f64,
    /// Mean event length \[s\].
    mean_duration: f64,
    /// Force fraction lost during an event \[-\].
    force_loss: f64,
    /// Heading error std \[rad\].
    heading_sigma: f64,
    /// Time left in the current event \[s\]; `<= 0` means no event.
    remaining: f64,
    /// Perturbation of the current event.
    current: ForcePerturbation,
    /// Source of all slip draws.
    rng: ChaCha8Rng,
}

impl WheelSlip {
    /// Builds the model with its own rng, no event in progress. Never panics on an unvalidated config.
    pub fn new(config: &SlipSpec, rng: ChaCha8Rng) -> Self {
        Self {
            rate: config.rate,
            mean_duration: config.mean_duration,
            force_loss: config.force_loss,
            heading_sigma: config.heading_error_deg.to_radians(),
            remaining: 0.0,
            current: ForcePerturbation::NONE,
            rng,
        }
    }

    /// No event in progress; draws nothing. An episode reset without a seed calls it: the
    /// stream continues, an event does not carry into the next episode.
    pub fn reset(&mut self) {
        self.remaining = 0.0;
        self.current = ForcePerturbation::NONE;
    }

    /// Whether a slip event is in progress (the next [`WheelSlip::step`] continues it).
    pub fn in_event(&self) -> bool {
        self.remaining > 0.0
    }

    /// One control step of duration `dt` \[s\]: if no event is in progress, starts one with
    /// probability `1 - exp(-rate * dt)` (duration ~ Exp with mean `mean_duration`, heading error ~
    /// N(0, heading_error)); returns this step's perturbation (`NONE` outside events) and counts
    /// the event down by `dt`. A negative or NaN `dt` counts as 0.
    pub fn step(&mut self, dt: f64) -> ForcePerturbation {
        let dt = dt.max(0.0);
        if !self.in_event() {
            // Written so that a NaN rate also counts as disabled.
            let enabled = self.rate > 0.0;
            if !enabled {
                return ForcePerturbation::NONE;
            }
            let u: f64 = self.rng.random();
            // -expm1(-x) = 1 - exp(-x), accurate when rate * dt << 1.
            let starts = u < -(-self.rate * dt).exp_m1();
            if !starts {
                return ForcePerturbation::NONE;
            }
            let e: f64 = self.rng.sample(Exp1);
            self.remaining = self.mean_duration * e;
            let heading = if self.heading_sigma > 0.0 {
                let z: f64 = self.rng.sample(StandardNormal);
                self.heading_sigma * z
            } else {
                0.0
            };
            self.current = ForcePerturbation { force_scale: 1.0 - self.force_loss, heading_offset: heading };
            // The starting step is perturbed whatever the drawn length (rounding up to whole steps).
            self.remaining -= dt;
            return self.current;
        }
        self.remaining -= dt;
        self.current
    }
}
impl AttitudeSpec {
    /// Corrective yaw rate \[deg/s\] for an error `e_deg` \[deg\] (Eq. 3/5), signed like the error.
    fn rate_deg(&self, e_deg: f64) -> f64 {
        let mag = e_deg.abs();
        let u = if mag <= self.linear_threshold_deg { mag } else { self.gain_a * self.gain_b.powf(mag + self.gain_c) };
        // × 1.0 is exact: the default `rate_scale` gives Eq. 3/5's rate bit for bit.
        (u * self.rate_scale).min(self.max_rate_deg).copysign(e_deg)
    }
}

/// Attitude lag of the real robot. It keeps itself normal to the payload's edge with its spare
/// rotational DOF; its yaw lags the payload's as the payload turns, and because it computes the
/// push in its own frame the delivered force is rotated by minus the attitude error.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AttitudeCorrection {
    /// Payload heading minus robot heading \[rad\], wrapped to (-pi, pi].
    error: f64,
    /// Controller parameters.
    config: AttitudeSpec,
}

impl AttitudeCorrection {
    /// Builds the model, aligned (error 0). Never panics on an unvalidated config.
    pub fn new(config: &AttitudeSpec) -> Self {
        Self { error: 0.0, config: config.clone() }
    }

    /// Aligned (error 0), as at attachment.
    pub fn reset(&mut self) {
        self.error = 0.0;
    }

    /// Current attitude error \[rad\]: payload heading minus robot heading, in (-pi, pi].
    pub fn error(&self) -> f64 {
        self.error
    }

    /// One control step of duration `dt` \[s\]: the payload turned by `payload_rotation` \[rad\]
    /// (CCW positive), which adds to the error; then the robot corrects at rate `u_r` over `dt`,
    /// never overshooting through zero. Returns the perturbation to apply during the NEXT step:
    /// `force_scale` 1, `heading_offset = -error`. Disabled: always `NONE`, error stays 0.
    pub fn step(&mut self, payload_rotation: f64, dt: f64) -> ForcePerturbation {
        if !self.config.enabled {
            return ForcePerturbation::NONE;
        }
        // Eq. 2 measures the error as an angle, e_r = atan2(n_o, n_r), so it lives in (-pi, pi].
        self.error = wrap_pi(self.error + payload_rotation);
        // The robot's controller holds u_r, computed from the error it sees, over the control
        // step (zero-order hold), hence one explicit step; stopping at zero avoids the overshoot
        // a large rate * dt would give.
        let dt = dt.max(0.0);
        let correction = self.config.rate_deg(self.error.to_degrees()).to_radians() * dt;
        // `within` is false for NaN too: a correction that cannot be computed completes the turn.
        let within = correction.abs() < self.error.abs();
        if within {
            self.error -= correction;
        } else {
            self.error = 0.0;
        }
        ForcePerturbation { force_scale: 1.0, heading_offset: -self.error }
    }
}

/// Wraps an angle \[rad\] to (-pi, pi]; NaN and infinities give NaN.
fn wrap_pi(a: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    let w = (a + PI).rem_euclid(TAU) - PI;
    if w == -PI {
        PI
    } else {
        w
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn slip(rate: f64, seed: u64) -> WheelSlip {
        let cfg = SlipSpec { rate, ..SlipSpec::default() };
        WheelSlip::new(&cfg, ChaCha8Rng::seed_from_u64(seed))
    }

    #[test]
    fn zero_rate_draws_nothing() {
        let rng = ChaCha8Rng::seed_from_u64(11);
        let mut s = WheelSlip::new(&SlipSpec::default(), rng.clone());
        for _ in 0..10_000 {
            assert_eq!(s.step(0.01), ForcePerturbation::NONE);
        }
        s.reset();
        assert_eq!(s.rng, rng);
    }

    #[test]
    fn event_frequency_and_effect_match_config() {
        let (rate, dt) = (2.0, 0.01);
        let cfg = SlipSpec::default();
        let mut s = slip(rate, 12);
        let (mut free_steps, mut events, mut event_steps) = (0_u64, 0_u64, 0_u64);
        let mut headings = Vec::new();
        for _ in 0..1_000_000 {
            let was_in_event = s.in_event();
            let p = s.step(dt);
            if !was_in_event {
                free_steps += 1;
            }
            // force_loss > 0, so every event step differs from NONE; a start is a perturbed
            // step that began with no event in progress (back-to-back events included).
            let started = !was_in_event && p != ForcePerturbation::NONE;
            if started {
                events += 1;
                headings.push(p.heading_offset);
            }
            if p != ForcePerturbation::NONE {
                event_steps += 1;
                assert_eq!(p.force_scale, 1.0 - cfg.force_loss);
            }
        }
        let freq = events as f64 / (free_steps as f64 * dt);
        assert!((freq / rate - 1.0).abs() < 0.05, "{freq} events/s vs {rate}");
        let mean_len = event_steps as f64 * dt / events as f64;
        let expected_len = cfg.mean_duration + dt / 2.0;
        assert!((mean_len / expected_len - 1.0).abs() < 0.05, "mean event {mean_len} s vs {expected_len} s");
        let n = headings.len() as f64;
        let std = (headings.iter().map(|h| h * h).sum::<f64>() / n).sqrt();
        let sigma = cfg.heading_error_deg.to_radians();
        assert!((std / sigma - 1.0).abs() < 0.05, "{std} vs {sigma}");
    }

    #[test]
    fn slip_serde_round_trip_continues_identically() {
        let mut s = slip(3.0, 13);
        for _ in 0..1234 {
            s.step(0.01);
        }
        let mut r: WheelSlip = serde_json::from_str(&serde_json::to_string(&s).unwrap()).unwrap();
        assert_eq!(r, s);
        for _ in 0..5000 {
            assert_eq!(r.step(0.01), s.step(0.01));
        }
    }

    #[test]
    fn perturbations_compose() {
        let a = ForcePerturbation { force_scale: 0.5, heading_offset: 0.1 };
        let b = ForcePerturbation { force_scale: 0.8, heading_offset: -0.3 };
        let ab = a.then(b);
        assert_eq!(ab.force_scale, 0.5 * 0.8);
        assert_eq!(ab.heading_offset, 0.1 + -0.3);
        assert_eq!(a.then(ForcePerturbation::NONE), a);
        assert_eq!(ForcePerturbation::default(), ForcePerturbation::NONE);
    }

    fn enabled() -> AttitudeSpec {
        AttitudeSpec { enabled: true, ..AttitudeSpec::default() }
    }

    /// Steps of 0.01 s for an initial 20 deg turn to decay below 0.5 deg; checks monotone, no overshoot.
    fn decay_steps(cfg: &AttitudeSpec) -> usize {
        let mut a = AttitudeCorrection::new(cfg);
        let mut p = a.step(20f64.to_radians(), 0.01);
        let mut prev = a.error();
        assert!(prev > 0.0 && prev < 20f64.to_radians());
        for i in 1..100_000 {
            assert_eq!(p.heading_offset, -a.error());
            assert_eq!(p.force_scale, 1.0);
            if a.error() < 0.5f64.to_radians() {
                return i;
            }
            p = a.step(0.0, 0.01);
            assert!(a.error() >= 0.0, "overshoot to {}", a.error());
            assert!(a.error() < prev, "not decaying");
            prev = a.error();
        }
        panic!("no decay");
    }

    #[test]
    fn attitude_decays_without_overshoot_faster_in_exponential_branch() {
        let exponential = decay_steps(&enabled());
        let linear = decay_steps(&AttitudeSpec { linear_threshold_deg: 90.0, ..enabled() });
        // Linear only: 20 -> 0.5 deg at 1/s takes ln(40) ≈ 3.7 s.
        assert!((360..=380).contains(&linear), "{linear}");
        assert!(exponential < linear - 100, "{exponential} vs {linear}");
        // A large step size snaps to zero instead of overshooting.
        let mut a = AttitudeCorrection::new(&enabled());
        a.step(0.3, 10.0);
        assert_eq!(a.error(), 0.0);
    }

    #[test]
    fn attitude_rate_is_capped_and_error_wrapped() {
        let mut a = AttitudeCorrection::new(&enabled());
        // 40 deg: 1.5 * 1.1^66 ≈ 814 deg/s, capped at 180 deg/s -> 1.8 deg in 0.01 s.
        a.step(40f64.to_radians(), 0.01);
        assert!((a.error().to_degrees() - 38.2).abs() < 1e-9, "{}", a.error());
        a.reset();
        assert_eq!(a.error(), 0.0);
        // +350 deg of payload turn is a -10 deg attitude error.
        a.step(350f64.to_radians(), 0.0);
        assert!((a.error().to_degrees() + 10.0).abs() < 1e-9, "{}", a.error());
    }

    #[test]
    fn disabled_attitude_returns_none() {
        let mut a = AttitudeCorrection::new(&AttitudeSpec::default());
        for _ in 0..10 {
            assert_eq!(a.step(0.5, 0.01), ForcePerturbation::NONE);
        }
        assert_eq!(a.error(), 0.0);
    }

    #[test]
    fn unvalidated_configs_and_odd_dt_do_not_panic() {
        let cfg = SlipSpec { rate: 1e300, mean_duration: -1.0, force_loss: f64::NAN, heading_error_deg: -3.0 };
        let mut s = WheelSlip::new(&cfg, ChaCha8Rng::seed_from_u64(14));
        let mut a = AttitudeCorrection::new(&AttitudeSpec {
            enabled: true,
            gain_b: -2.0,
            max_rate_deg: f64::NAN,
            ..AttitudeSpec::default()
        });
        for dt in [0.01, 0.0, -1.0, f64::NAN, f64::INFINITY, 1e300] {
            s.step(dt);
            a.step(1.0, dt);
            a.step(1e300, dt);
        }
    }
}
