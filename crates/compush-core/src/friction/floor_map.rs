//! Friction that varies over the floor (world frame), drawn per episode: a log-normal μ map over a
//! stationary Gaussian random field realised with random Fourier features (Rahimi & Recht 2007,
//! "Random Features for Large-Scale Kernel Machines").
//!
//! Why: a μ gradient under the payload moves its centre of friction away from the CoM, so the
//! line of action an agent finds misses the CoM for a physical reason, and the turning rate at a
//! fixed heading drifts as the payload travels over the floor. `floor.mu_field` varies μ over the
//! payload's underside (it moves with the payload); this map stays put while the payload moves.
//!
//! The field: `g(x) = sqrt(2/K) Σ_k cos(ω_k·x + b_k)`, `ω_k ~ N(0, I/ℓ²)`, `b_k ~ U(0, 2π)`, has
//! zero mean, unit variance and correlation `E[g(x) g(x+d)] = exp(−|d|²/(2ℓ²))` over the draws
//! (a squared-exponential kernel of length ℓ), and tends to a Gaussian field as K grows. The
//! friction is `μ_world(x) = μ · exp(σ·g(x) − σ²/2)`: log-normal, so μ stays > 0 for any draw
//! (`μ·(1 + σ·g)` would need clipping, which biases the mean and puts kinks in the field) and has
//! unit mean factor (`E[exp(σg − σ²/2)] = 1` for Gaussian g), so the map adds spatial variation
//! without changing the floor's average friction; σ is the standard deviation of `ln μ`, the same
//! convention as `floor.mu_jitter` (for small σ, the relative standard deviation of μ:
//! `sqrt(exp(σ²) − 1)`, 0.202 at σ = 0.2).
//!
//! Applying it: the friction of each integration (and support) cell is the map at the cell
//! centre's world position times the payload-frame `mu_field` value, and the episode rebuilds its
//! `Body` from those cells with the unchanged `Body::new` (so every friction tier gets the map,
//! and mass properties stay bit for bit those of the uniform floor). The cells' world positions
//! change as the payload moves, so the rebuild is repeated when the centroid has moved more than
//! ℓ/20 or turned more than 2° since the last one (see [`FloorMap::needs_refresh`]).

use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};
use wide::f64x2;

use super::cosine::cos_lanes;

use super::body::{FixedRule, Grids};
use crate::geometry::{Cell, CentroidPose, Vec2};
use crate::spec::MuMap;

/// The refresh distance as a fraction of the correlation length: the friction is rebuilt when
/// the centroid has moved more than ℓ/20. The field's gradient has RMS 1/ℓ per unit of g, so
/// between refreshes `ln μ` changes by σ/20 RMS at a cell (5 % of the map's own spread), while a
/// payload pushed at 3 cm/s over a 10 cm map is rebuilt only every 0.17 s.
pub const REFRESH_DISTANCE_FRACTION: f64 = 1.0 / 20.0;

/// The refresh rotation \[deg\]: the friction is rebuilt when the payload has turned more than 2°
/// since the last refresh. That moves the rim of the study's 86 mm-radius disk by 3 mm, the
/// same order as ℓ/20 for maps of 6 cm and longer, so μ again changes by O(σ/20) there.
pub const REFRESH_ANGLE_DEG: f64 = 2.0;

/// One random Fourier feature `cos(ω·x + b)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Feature {
    /// Wave vector ω \[rad/m\], drawn from N(0, I/ℓ²).
    pub omega: [f64; 2],
    /// Phase b \[rad\], drawn from U(0, 2π).
    pub phase: f64,
}

/// One realisation of the floor's μ map: the drawn features and the spec's σ and ℓ.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FloorMap {
    /// σ, standard deviation of `ln μ` \[dimensionless\].
    pub amplitude: f64,
    /// ℓ, correlation length \[m\].
    pub correlation_length: f64,
    /// The K features.
    pub features: Vec<Feature>,
}

impl FloorMap {
    /// Draws a map from `rng`: per feature ω_x, ω_y (normal, over ℓ) then b (uniform), in order.
    pub fn draw(spec: &MuMap, rng: &mut ChaCha8Rng) -> FloorMap {
        let inv_l = 1.0 / spec.correlation_length;
        let features = (0..spec.features)
            .map(|_| {
                let wx: f64 = StandardNormal.sample(rng);
                let wy: f64 = StandardNormal.sample(rng);
                let u: f64 = rng.random();
                Feature { omega: [wx * inv_l, wy * inv_l], phase: std::f64::consts::TAU * u }
            })
            .collect();
        FloorMap { amplitude: spec.amplitude, correlation_length: spec.correlation_length, features }
    }

    /// Whether this map was drawn for `spec` and holds only finite numbers (snapshot checks).
    pub fn matches(&self, spec: &MuMap) -> bool {
        self.amplitude == spec.amplitude
            && self.correlation_length == spec.correlation_length
            && self.features.len() == spec.features
            && self.features.iter().all(|f| f.omega.iter().chain([&f.phase]).all(|v| v.is_finite()))
    }

    /// The unit-variance field `g(x)` at world point `x` \[m\] \[dimensionless\].
    pub fn g(&self, x: Vec2) -> f64 {
        let sum: f64 = self.features.iter().map(|f| (f.omega[0] * x.x + f.omega[1] * x.y + f.phase).cos()).sum();
        (2.0 / self.features.len() as f64).sqrt() * sum
    }

    /// The friction factor `μ_world(x)/μ = exp(σ·g(x) − σ²/2)` at world point `x` \[m\], > 0.
    pub fn factor(&self, x: Vec2) -> f64 {
        let s = self.amplitude;
        (s * self.g(x) - 0.5 * s * s).exp()
    }

    /// `grids` with each cell's μ multiplied by the map's factor at the cell centre's world
    /// position for the payload frame at `pose` (centroid, world frame). The payload-frame μ
    /// (`mu_at`, which already carries `floor.mu`) times the factor is `μ_world × mu_at/μ`.
    pub fn world_grids(&self, grids: &Grids, pose: CentroidPose) -> Grids {
        let (s, c) = pose.yaw.sin_cos();
        let world = |r: Vec2| self.factor(Vec2::new(pose.x + c * r.x - s * r.y, pose.y + s * r.x + c * r.y));
        let scaled = |cells: &[Cell], mu: &[f64]| -> Vec<f64> {
            cells.iter().zip(mu).map(|(cell, m)| m * world(cell.center)).collect()
        };
        Grids {
            integration: grids.integration.clone(),
            integration_mu: scaled(&grids.integration, &grids.integration_mu),
            support: grids.support.clone(),
            support_mu: scaled(&grids.support, &grids.support_mu),
            feet: grids.feet.clone(),
            feet_mu: grids.feet.iter().zip(&grids.feet_mu).map(|(f, m)| m * world(*f)).collect(),
            integration_max_entropy: grids.integration_max_entropy.clone(),
            support_max_entropy: grids.support_max_entropy.clone(),
            // The fixed rule's μ on the map is `world_mu`'s; a body built from these grids is one
            // whose CoM the rule's nodes do not surround, which takes the integration grid.
            reweighted: None,
        }
    }

    /// μ under each node of the `reweighted` tier's `rule`, multiplied by the map's factor at the
    /// node's world position for the payload frame at `pose`: the map evaluated at the few nodes
    /// instead of at every integration cell, by [`FloorMap::factor_lanes`]'s arithmetic on the
    /// features laid out once per call as `FeatureLanes`.
    pub fn world_mu(&self, rule: &FixedRule, pose: CentroidPose) -> Vec<f64> {
        let (s, c) = pose.yaw.sin_cos();
        let (lanes, avx2) = (FeatureLanes::of(self), super::avx::enabled());
        let world = |r: Vec2| lanes.factor_on(Vec2::new(pose.x + c * r.x - s * r.y, pose.y + s * r.x + c * r.y), avx2);
        rule.nodes.iter().zip(&rule.mu).map(|(cell, m)| m * world(cell.center)).collect()
    }

    /// [`FloorMap::factor`] with the features' cosines taken two at a time by `cos_lanes` and
    /// summed lane-wise: the same field to ~1e-15 (a unit test holds 1e-13 of the factor) for
    /// a fraction of libm's time; libm's cosines were a fifth of a lab step on the
    /// `reweighted` tier (docs/performance.md).
    pub fn factor_lanes(&self, x: Vec2) -> f64 {
        FeatureLanes::of(self).factor_on(x, super::avx::enabled())
    }

    /// Whether the payload at `now` has moved more than ℓ·[`REFRESH_DISTANCE_FRACTION`] or turned
    /// more than [`REFRESH_ANGLE_DEG`] since the refresh at `last` (both centroid poses, world).
    pub fn needs_refresh(&self, last: CentroidPose, now: CentroidPose) -> bool {
        let d = REFRESH_DISTANCE_FRACTION * self.correlation_length;
        let (dx, dy) = (now.x - last.x, now.y - last.y);
        dx * dx + dy * dy > d * d || (now.yaw - last.yaw).abs() > REFRESH_ANGLE_DEG.to_radians()
    }
}

/// A map's features as three arrays (ω_x, ω_y, b), the layout the lane kernels load four or two
/// at a time from; built per refresh (K copies), where a refresh evaluates the map at every node.
pub(crate) struct FeatureLanes {
    omega_x: Vec<f64>,
    omega_y: Vec<f64>,
    phase: Vec<f64>,
    amplitude: f64,
}

impl FeatureLanes {
    pub(crate) fn of(map: &FloorMap) -> FeatureLanes {
        let f = &map.features;
        FeatureLanes {
            omega_x: f.iter().map(|f| f.omega[0]).collect(),
            omega_y: f.iter().map(|f| f.omega[1]).collect(),
            phase: f.iter().map(|f| f.phase).collect(),
            amplitude: map.amplitude,
        }
    }

    /// [`FloorMap::factor_lanes`] at `x`, with the features four at a time by the AVX2 kernel
    /// (`friction/avx.rs`, the same bits) when `avx2` is set, else two at a time here.
    #[inline(always)]
    fn factor_on(&self, x: Vec2, avx2: bool) -> f64 {
        let (px, py) = (f64x2::splat(x.x), f64x2::splat(x.y));
        let (mut sum, done) = match avx2
            .then(|| super::avx::feature_cosine_sum(&self.omega_x, &self.omega_y, &self.phase, x))
            .flatten()
        {
            Some((lanes, done)) => (f64x2::new(lanes), done),
            None => (f64x2::ZERO, 0),
        };
        let (wx, wy, phase) = (&self.omega_x[done..], &self.omega_y[done..], &self.phase[done..]);
        let pairs = wx.chunks_exact(2).zip(wy.chunks_exact(2)).zip(phase.chunks_exact(2));
        for ((wx, wy), phase) in pairs {
            let (wx, wy, phase) =
                (f64x2::new([wx[0], wx[1]]), f64x2::new([wy[0], wy[1]]), f64x2::new([phase[0], phase[1]]));
            sum += cos_lanes(wx * px + wy * py + phase);
        }
        let mut g = sum.reduce_add();
        if wx.len() % 2 == 1 {
            let last = wx.len() - 1;
            g += cos_lanes(f64x2::splat(wx[last] * x.x + wy[last] * x.y + phase[last])).to_array()[0];
        }
        let g = (2.0 / self.omega_x.len() as f64).sqrt() * g;
        let s = self.amplitude;
        (s * g - 0.5 * s * s).exp()
    }
}

/// The map's part of an episode's state: its stream, this episode's map and the pose at which
/// the friction was last rebuilt. Serialised with the episode so a restore continues bit for bit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct FloorState {
    /// The floor stream (`streams::FLOOR`), continued by a reset without a seed.
    pub rng: ChaCha8Rng,
    /// This episode's map.
    pub map: FloorMap,
    /// Centroid pose (world) of the last friction rebuild.
    pub refresh: CentroidPose,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn map(amplitude: f64, l: f64) -> FloorMap {
        let mut rng = <ChaCha8Rng as rand::SeedableRng>::seed_from_u64(3);
        FloorMap::draw(&MuMap { amplitude, correlation_length: l, features: 64 }, &mut rng)
    }

    #[test]
    fn zero_amplitude_is_exactly_one() {
        let m = map(0.0, 0.1);
        assert_eq!(m.factor(Vec2::new(0.3, -1.2)), 1.0);
    }

    /// The lane-wise factor is the libm one to rounding, for odd and even feature counts, far
    /// from the origin too (arguments of tens of radians).
    #[test]
    fn lane_factor_is_the_libm_factor_to_rounding() {
        for features in [63, 64] {
            let mut rng = <ChaCha8Rng as rand::SeedableRng>::seed_from_u64(11);
            let m = FloorMap::draw(&MuMap { amplitude: 0.4, correlation_length: 0.05, features }, &mut rng);
            for k in 0..200 {
                let x = Vec2::new(-1.5 + 0.0173 * k as f64, 2.0 - 0.0119 * k as f64);
                let (a, b) = (m.factor(x), m.factor_lanes(x));
                assert!((a - b).abs() <= 1e-13 * a, "{features} features at {x:?}: {a} against {b}");
            }
        }
    }

    /// The AVX2 kernel (four features a pass) must give the SSE2 lanes' factor bit for bit, at
    /// feature counts that leave no remainder, a pair and a single feature for the SSE2 code.
    /// Without AVX2 the kernel must decline, so that the SSE2 lanes run.
    #[test]
    fn avx2_factor_is_the_sse2_factor_bit_for_bit() {
        if !crate::friction::avx::enabled() {
            let one = [1.0; 4];
            assert!(crate::friction::avx::feature_cosine_sum(&one, &one, &one, Vec2::zeros()).is_none());
            return;
        }
        for features in [1, 4, 62, 63, 64] {
            let mut rng = <ChaCha8Rng as rand::SeedableRng>::seed_from_u64(17);
            let m = FloorMap::draw(&MuMap { amplitude: 0.4, correlation_length: 0.05, features }, &mut rng);
            for k in 0..500 {
                let x = Vec2::new(-1.5 + 0.0173 * k as f64, 2.0 - 0.0119 * k as f64);
                let lanes = FeatureLanes::of(&m);
                let (sse2, avx2) = (lanes.factor_on(x, false), lanes.factor_on(x, true));
                assert_eq!(sse2.to_bits(), avx2.to_bits(), "{features} features at {x:?}: {sse2} against {avx2}");
            }
        }
    }

    /// The polynomial cosine against libm's over many periods, at the reduction's edges
    /// (odd and even multiples of π/2, where the sign flips) and for NaN.
    #[test]
    fn lane_cosine_is_libm_s_to_rounding() {
        let mut worst = 0.0f64;
        for k in -4000..4000 {
            for x in
                [k as f64 * 0.0137, k as f64 * std::f64::consts::FRAC_PI_2, (k as f64 + 0.5) * std::f64::consts::PI]
            {
                let lanes = cos_lanes(f64x2::new([x, -x])).to_array();
                for c in lanes {
                    worst = worst.max((c - x.cos()).abs());
                }
            }
        }
        assert!(worst < 4e-16 * 60.0, "largest difference from libm's cos: {worst:e}");
        assert!(cos_lanes(f64x2::splat(f64::NAN)).to_array()[0].is_nan());
    }

    #[test]
    fn refresh_thresholds() {
        let m = map(0.5, 0.2);
        let p = CentroidPose { x: 0.0, y: 0.0, yaw: 0.0 };
        assert!(!m.needs_refresh(p, CentroidPose { x: 0.0099, ..p }));
        assert!(m.needs_refresh(p, CentroidPose { x: 0.0101, ..p }));
        assert!(!m.needs_refresh(p, CentroidPose { yaw: 1.9f64.to_radians(), ..p }));
        assert!(m.needs_refresh(p, CentroidPose { yaw: -2.1f64.to_radians(), ..p }));
    }
}
