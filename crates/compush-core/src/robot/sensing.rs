//! Motion-capture (OptiTrack) sensing model: latency, Gaussian noise, yaw quantisation and bursty occlusion of the payload pose.

use std::collections::VecDeque;

use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

use crate::geometry::CentroidPose;
use crate::spec::{OcclusionSpec, SensingSpec, MAX_LATENCY_STEPS};

/// One motion-capture measurement.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Measurement {
    /// Measured pose (noisy, delayed, quantised); while occluded, the last valid measurement held.
    pub pose: CentroidPose,
    /// `false` while the body is occluded (then `pose` is the held last valid pose).
    pub valid: bool,
}

/// Motion-capture system tracking the payload. Call [`Mocap::reset`] at the start of each episode.
///
/// Draw order of [`Mocap::measure`] (fixed, so a run is reproducible from its seeds):
/// 1. occlusion rng: one uniform in `[0, 1)` if occlusion is enabled;
/// 2. noise rng: one standard normal for yaw if `yaw_noise_deg > 0`;
/// 3. noise rng: one standard normal for x, then one for y, if `position_noise > 0`.
///
/// [`Mocap::reset`] makes draws 2 and 3 only. Noise is drawn on every step, occluded or not,
/// so that enabling occlusion leaves the noise on the visible frames unchanged (the two
/// sources have independent rngs and a fixed number of draws per step).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Mocap {
    /// Yaw noise std \[rad\].
    yaw_sigma: f64,
    /// Position noise std per axis \[m\].
    position_sigma: f64,
    /// Yaw quantum \[rad\]; `<= 0` disables.
    yaw_quantum: f64,
    /// Delay \[steps\], clamped to [`MAX_LATENCY_STEPS`].
    latency_steps: u32,
    /// Dropout model; `None` disables.
    occlusion: Option<OcclusionSpec>,
    /// The `latency_steps` most recent true poses, oldest first.
    line: VecDeque<CentroidPose>,
    /// Whether the chain is in the occluded state.
    occluded: bool,
    /// Last valid measured pose, held while occluded.
    last_valid: CentroidPose,
    /// Noise source: yaw, x, y draws.
    noise_rng: ChaCha8Rng,
    /// Occlusion source: one uniform per step.
    occlusion_rng: ChaCha8Rng,
}

impl Mocap {
    /// Builds the model; each noise source gets its own rng so that disabling one does not shift
    /// the others' draws. The state is as after a reset at the origin, without any draw;
    /// call [`Mocap::reset`] before measuring. An unvalidated spec never panics: `latency_steps`
    /// is clamped to [`MAX_LATENCY_STEPS`] and non-positive or NaN noise/quantum disable that effect.
    pub fn new(config: &SensingSpec, noise_rng: ChaCha8Rng, occlusion_rng: ChaCha8Rng) -> Self {
        let latency_steps = config.latency_steps.min(MAX_LATENCY_STEPS);
        Self {
            yaw_sigma: config.yaw_noise_deg.to_radians(),
            position_sigma: config.position_noise,
            yaw_quantum: config.yaw_quantum_deg.to_radians(),
            latency_steps,
            occlusion: config.occlusion.clone(),
            line: VecDeque::from(vec![CentroidPose::default(); latency_steps as usize]),
            occluded: false,
            last_valid: CentroidPose::default(),
            noise_rng,
            occlusion_rng,
        }
    }

    /// Start of an episode or phase: fills the latency line with `pose`, makes the body visible
    /// and returns a valid measurement of `pose` (noise and quantisation applied; no occlusion draw).
    pub fn reset(&mut self, pose: CentroidPose) -> Measurement {
        self.line.clear();
        self.line.resize(self.latency_steps as usize, pose);
        self.occluded = false;
        let measured = self.corrupt(pose);
        self.last_valid = measured;
        Measurement { pose: measured, valid: true }
    }

    /// One control step of duration `dt` \[s\]: pushes the true `pose` into the latency line, steps
    /// the occlusion chain (`p(visible -> occluded) = 1 - exp(-dt / mean_time_between)`,
    /// `p(occluded -> visible) = 1 - exp(-dt / mean_duration)`) and returns the pose from
    /// `latency_steps` steps earlier with noise then quantisation applied, or, while occluded,
    /// the last valid measurement flagged invalid. A non-positive or NaN `dt` never switches the chain.
    pub fn measure(&mut self, pose: CentroidPose, dt: f64) -> Measurement {
        let delayed = if self.latency_steps == 0 && self.line.is_empty() {
            // No delay: what the general path below returns, without the queue round trip.
            pose
        } else {
            self.line.push_back(pose);
            // The line holds latency_steps poses between calls, so the front is the pose pushed
            // latency_steps calls ago (this one when the latency is 0).
            let delayed = self.line.pop_front().unwrap_or(pose);
            // A deserialised state could carry a longer line; trim it rather than drift.
            while self.line.len() > self.latency_steps as usize {
                self.line.pop_front();
            }
            delayed
        };
        if let Some(occ) = &self.occlusion {
            let u: f64 = self.occlusion_rng.random();
            let mean = if self.occluded { occ.mean_duration } else { occ.mean_time_between };
            // -expm1(-x) = 1 - exp(-x), accurate when dt << mean.
            let p_switch = -(-dt / mean).exp_m1();
            if u < p_switch {
                self.occluded = !self.occluded;
            }
        }
        // Drawn even while occluded: keeps the noise stream aligned with the occlusion-free run.
        let measured = self.corrupt(delayed);
        if self.occluded {
            Measurement { pose: self.last_valid, valid: false }
        } else {
            self.last_valid = measured;
            Measurement { pose: measured, valid: true }
        }
    }

    /// Noise (yaw, then x, y) then yaw quantisation.
    fn corrupt(&mut self, pose: CentroidPose) -> CentroidPose {
        let mut out = pose;
        if self.yaw_sigma > 0.0 {
            let z: f64 = self.noise_rng.sample(StandardNormal);
            out.yaw += self.yaw_sigma * z;
        }
        if self.position_sigma > 0.0 {
            let zx: f64 = self.noise_rng.sample(StandardNormal);
            let zy: f64 = self.noise_rng.sample(StandardNormal);
            out.x += self.position_sigma * zx;
            out.y += self.position_sigma * zy;
        }
        if self.yaw_quantum > 0.0 {
            // Nearest multiple, ties away from zero; an overflowing ratio (tiny quantum) keeps the yaw.
            let snapped = (out.yaw / self.yaw_quantum).round() * self.yaw_quantum;
            if snapped.is_finite() {
                out.yaw = snapped;
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn rngs(seed: u64) -> (ChaCha8Rng, ChaCha8Rng) {
        (ChaCha8Rng::seed_from_u64(seed), ChaCha8Rng::seed_from_u64(seed.wrapping_add(1_000_003)))
    }

    fn pose_at(i: usize) -> CentroidPose {
        let t = i as f64;
        CentroidPose { x: 0.01 * t, y: -0.003 * t + 0.5, yaw: 0.002 * t }
    }

    fn occluding(b: f64, d: f64) -> SensingSpec {
        SensingSpec {
            occlusion: Some(OcclusionSpec { mean_time_between: b, mean_duration: d }),
            ..SensingSpec::default()
        }
    }

    #[test]
    fn ideal_sensing_is_exact_and_draws_nothing() {
        let (n, o) = rngs(1);
        let mut m = Mocap::new(&SensingSpec::default(), n.clone(), o.clone());
        let first = m.reset(pose_at(7));
        assert_eq!(first, Measurement { pose: pose_at(7), valid: true });
        for i in 0..1000 {
            let meas = m.measure(pose_at(i), 0.01);
            assert_eq!(meas.pose, pose_at(i));
            assert!(meas.valid);
        }
        assert_eq!(m.noise_rng, n);
        assert_eq!(m.occlusion_rng, o);
    }

    #[test]
    fn latency_returns_pose_from_k_steps_earlier() {
        let k = 3;
        let cfg = SensingSpec { latency_steps: k, ..SensingSpec::default() };
        let (n, o) = rngs(2);
        let mut m = Mocap::new(&cfg, n, o);
        let start = CentroidPose { x: -1.0, y: 2.0, yaw: 0.3 };
        assert_eq!(m.reset(start).pose, start);
        for i in 0..50 {
            let meas = m.measure(pose_at(i), 0.01);
            let expected = if i < k as usize { start } else { pose_at(i - k as usize) };
            assert_eq!(meas.pose, expected, "step {i}");
        }
    }

    #[test]
    fn quantisation_snaps_yaw_to_nearest_multiple() {
        let cfg = SensingSpec { yaw_quantum_deg: 1.0, ..SensingSpec::default() };
        let (n, o) = rngs(3);
        let mut m = Mocap::new(&cfg, n, o);
        m.reset(CentroidPose::default());
        for (yaw_deg, expected_deg) in [(0.3, 0.0), (0.6, 1.0), (-1.6, -2.0), (359.4, 359.0)] {
            let p = CentroidPose { x: 0.25, y: 0.5, yaw: f64::to_radians(yaw_deg) };
            let meas = m.measure(p, 0.01);
            assert!(
                (meas.pose.yaw - f64::to_radians(expected_deg)).abs() < 1e-12,
                "{yaw_deg} deg -> {} deg",
                meas.pose.yaw.to_degrees()
            );
            assert_eq!((meas.pose.x, meas.pose.y), (0.25, 0.5));
        }
    }

    #[test]
    fn noise_std_matches_config() {
        let cfg = SensingSpec { yaw_noise_deg: 2.0, position_noise: 0.005, ..SensingSpec::default() };
        let (n, o) = rngs(4);
        let mut m = Mocap::new(&cfg, n, o);
        let truth = CentroidPose { x: 1.0, y: -2.0, yaw: 10.0 };
        m.reset(truth);
        let count = 20_000;
        let mut sums = [0.0; 3];
        let mut sq = [0.0; 3];
        for _ in 0..count {
            let p = m.measure(truth, 0.01).pose;
            let e = [p.x - truth.x, p.y - truth.y, p.yaw - truth.yaw];
            for j in 0..3 {
                sums[j] += e[j];
                sq[j] += e[j] * e[j];
            }
        }
        let sigmas = [0.005, 0.005, 2.0_f64.to_radians()];
        for j in 0..3 {
            let mean = sums[j] / count as f64;
            let std = (sq[j] / count as f64 - mean * mean).sqrt();
            assert!((std / sigmas[j] - 1.0).abs() < 0.03, "axis {j}: std {std} vs {}", sigmas[j]);
            assert!(mean.abs() < 4.0 * sigmas[j] / (count as f64).sqrt());
        }
    }

    #[test]
    fn occlusion_does_not_touch_noise_stream() {
        let noisy = SensingSpec { yaw_noise_deg: 1.0, position_noise: 0.002, ..SensingSpec::default() };
        let with_occ = SensingSpec { occlusion: occluding(0.5, 0.2).occlusion, ..noisy.clone() };
        let (n, o) = rngs(5);
        let mut a = Mocap::new(&noisy, n.clone(), o.clone());
        let mut b = Mocap::new(&with_occ, n, o);
        assert_eq!(a.reset(pose_at(0)), b.reset(pose_at(0)));
        let mut invalid = 0;
        for i in 0..5000 {
            let ma = a.measure(pose_at(i), 0.01);
            let mb = b.measure(pose_at(i), 0.01);
            assert!(ma.valid);
            if mb.valid {
                assert_eq!(ma.pose, mb.pose, "step {i}");
            } else {
                invalid += 1;
            }
        }
        assert!(invalid > 100, "occlusion must actually occur: {invalid}");
        // Same number of noise draws in both runs.
        assert_eq!(a.noise_rng, b.noise_rng);
    }

    #[test]
    fn occlusion_statistics_match_config() {
        let (b, d, dt) = (2.0, 0.5, 0.01);
        let (n, o) = rngs(6);
        let mut m = Mocap::new(&occluding(b, d), n, o);
        m.reset(CentroidPose::default());
        let steps = 1_000_000;
        let (mut occluded_steps, mut dropouts) = (0_u64, 0_u64);
        let mut was = false;
        for _ in 0..steps {
            let valid = m.measure(CentroidPose::default(), dt).valid;
            assert_eq!(valid, !m.occluded);
            if !valid {
                occluded_steps += 1;
                if !was {
                    dropouts += 1;
                }
            }
            was = !valid;
        }
        let fraction = occluded_steps as f64 / steps as f64;
        let expected = d / (d + b);
        assert!((fraction / expected - 1.0).abs() < 0.10, "fraction {fraction} vs {expected}");
        let mean_len = occluded_steps as f64 * dt / dropouts as f64;
        assert!((mean_len / d - 1.0).abs() < 0.15, "mean dropout {mean_len} vs {d}");
    }

    #[test]
    fn occluded_measurement_holds_last_valid() {
        let cfg = SensingSpec { yaw_noise_deg: 0.5, position_noise: 0.001, latency_steps: 2, ..occluding(0.3, 0.1) };
        let (n, o) = rngs(7);
        let mut m = Mocap::new(&cfg, n, o);
        let mut last = m.reset(pose_at(0));
        let mut held_steps = 0;
        for i in 1..5000 {
            let meas = m.measure(pose_at(i), 0.01);
            if meas.valid {
                last = meas;
            } else {
                held_steps += 1;
                assert_eq!(meas.pose, last.pose, "step {i}");
                assert!(m.occluded);
            }
        }
        assert!(held_steps > 100);
    }

    #[test]
    fn serde_round_trip_mid_run_continues_identically() {
        let cfg = SensingSpec {
            yaw_noise_deg: 0.5,
            position_noise: 0.001,
            latency_steps: 4,
            yaw_quantum_deg: 0.1,
            ..occluding(0.3, 0.1)
        };
        let (n, o) = rngs(8);
        let mut m = Mocap::new(&cfg, n, o);
        m.reset(pose_at(0));
        for i in 0..777 {
            m.measure(pose_at(i), 0.01);
        }
        let json = serde_json::to_string(&m).unwrap();
        let mut restored: Mocap = serde_json::from_str(&json).unwrap();
        assert_eq!(restored, m);
        for i in 777..2000 {
            assert_eq!(restored.measure(pose_at(i), 0.01), m.measure(pose_at(i), 0.01));
        }
        assert_eq!(restored, m);
    }

    #[test]
    fn unvalidated_config_and_odd_dt_do_not_panic() {
        let cfg = SensingSpec {
            yaw_noise_deg: -1.0,
            position_noise: f64::NAN,
            latency_steps: u32::MAX,
            yaw_quantum_deg: 1e-320,
            occlusion: Some(OcclusionSpec { mean_time_between: 0.0, mean_duration: -1.0 }),
        };
        let (n, o) = rngs(9);
        let mut m = Mocap::new(&cfg, n, o);
        m.reset(pose_at(0));
        for (i, dt) in [0.01, 0.0, -1.0, 1e300, f64::NAN, f64::INFINITY].into_iter().enumerate() {
            let meas = m.measure(pose_at(i), dt);
            assert!(meas.pose.yaw.is_finite());
        }
        assert_eq!(m.line.len(), MAX_LATENCY_STEPS as usize);
    }
}
