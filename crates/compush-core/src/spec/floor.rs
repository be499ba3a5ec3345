//! `floor`: the floor's friction and what carries the payload's weight, with checks and limits.
//!
//! The coefficient, the integration tier, μ over the payload's underside and over the floor (the
//! μ map's parameters; its draw lives in the friction layer), and the support.

use serde::{Deserialize, Serialize};

use super::check::{count_within, finite, finite_pair, non_negative, positive};
use super::error::ConfigError;

/// Most feet `floor.support.points` may list.
pub const MAX_SUPPORT_POINTS: usize = 1024;

/// How floor friction is integrated over the contact patch.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FrictionTier {
    /// The patch as `floor.grid_cells` support elements across, Coulomb friction summed
    /// exactly over them: the fidelity tier.
    Grid,
    /// Ellipsoidal limit surface (Howe & Cutkosky 1996) about the centre of friction, with
    /// `f_max = Σ μ·p·dA` and `m_max = Σ μ·p·|r − r_cof|·dA` from the same pressure field.
    /// Exact at pure spin, but near pure translation it turns like a characteristic length
    /// `m_max/f_max` (57 mm on the uniform 86 mm disk) where Coulomb friction turns like R/2
    /// (43 mm): 1.78× too slowly per millimetre of moment arm, the quantity the CoM search
    /// measures. The `fast-push*` presets use it, the tier their published numbers were
    /// measured with; use `cubature`.
    Ellipsoid,
    /// The friction field compressed to at most 28 point supports (chosen among the
    /// integration cells, positive weights) that reproduce its moments up to degree 6 about the
    /// CoM (Tchakaloff's theorem; `geometry/cubature.rs`), stepped by the grid tier's exact solver. Its
    /// turning rate is within 2 % of the grid tier's for moment arms up to 10 mm and within 10 %
    /// up to R/2 (`tests/fast_tier_turns_like_the_grid.rs`), with an eighth of the grid's
    /// elements: the fast tier for reinforcement learning.
    Cubature,
    /// The study's own reading of its simulation: translational Coulomb friction `f_max` at
    /// the CoM plus a separate rotational Coulomb friction about z, `m = Σ μ·p·|r − com|·dA`,
    /// each with exact stick (`D(ξ) = f_max·|u| + m·|ω|`, a cylindrical limit surface). A push
    /// whose moment about the CoM stays below `m` does not turn the payload at all.
    Decoupled,
    /// The `cubature` tier's friction model (the same at most 28 point supports matching the
    /// field's moments up to degree 6, so the same limit surface, the same μ field and floor
    /// map, the same exact stick test) stepped by a cheaper solver: one pass over the supports
    /// gives the objective, gradient and Hessian with one square root and one division per
    /// support, summed lane-wise; a full Newton step that overshoots along its line is replaced
    /// by the secant root of the directional derivative; a payload turning about a support at
    /// rest is solved on that pivot's line and accepted by its exact subgradient condition;
    /// Newton stops once its step is below 1e-5 of the twist and takes that last step unchecked
    /// (quadratic convergence leaves ~1e-9). What it cannot certify goes to the exact solver.
    /// Trajectories differ from `cubature`'s by the solver's tolerance, not by the model; its
    /// turning rate is `cubature`'s (`tests/fast_tier_turns_like_the_grid.rs`). Opt-in
    /// (`floor.tier = "fast"`): no registered id uses it.
    Fast,
    /// The `fast` tier's solver on point supports fixed once per shape and reweighted at every
    /// reset, instead of compressed anew: a positive rule of degree 6 (`REWEIGHTED_DEGREE`,
    /// `geometry/cubature.rs`) for the bare underside (uniform density), whose nodes carry the body's
    /// maximum-entropy density solved on the nodes themselves (mean = the CoM, exactly), times μ
    /// under each node (the μ field, and the floor map at its refreshes). The CoM, the total
    /// force and the friction's centre stay exact; the higher moments are the fixed rule's
    /// approximation of the weighted field, held to the grid tier's turning rate by
    /// `tests/fast_tier_turns_like_the_grid.rs`. A reset solves a 2-unknown Newton over the
    /// nodes instead of a maximum-entropy field over the integration grid and a compression; a
    /// floor-map refresh evaluates the map at the nodes only. Bodies with point masses or feet,
    /// and CoMs outside the nodes' hull, take the `fast` tier's path. Opt-in
    /// (`floor.tier = "reweighted"`): no registered id uses it.
    Reweighted,
}

/// Variation of the friction coefficient over the payload's underside (body frame).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum MuField {
    /// `μ(r) = floor.mu` everywhere: the centre of friction is the CoM (the study's assumption).
    Uniform,
    /// `μ(r) = floor.mu · (1 + gradient · r)`, r from the centroid \[m\]; must stay positive over
    /// the whole shape.
    Linear {
        /// Relative change of μ per metre along x and y \[1/m\].
        gradient: [f64; 2],
    },
    /// Two materials: `μ = floor.mu · ratio` where `r · (cos a, sin a) > 0`, `floor.mu` elsewhere.
    Halves {
        /// Direction a of the high-side normal, from the payload's +x axis \[deg\].
        angle_deg: f64,
        /// Friction ratio of that half, > 0.
        ratio: f64,
    },
}

/// Floor contact parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FloorSpec {
    /// Coulomb friction coefficient payload–floor, > 0. Default 0.12. The study does not give
    /// it; reasoning: the robot moves the payload at all only if `max_force > μ·m·g`, i.e.
    /// μ < 0.4 / (0.18 · 9.81) ≈ 0.23 for the simulated 180 g disk and μ < 0.4 / (0.265 · 9.81)
    /// ≈ 0.154 for the experiment's 265 g composite, which the real robot did push. 0.12
    /// (laser-cut acrylic on a smooth coated floor) leaves both margins positive.
    pub mu: f64,
    /// Friction integration tier. Default `cubature` (the fast tier that turns like the
    /// exact Coulomb patch); `grid` for fidelity checks; `ellipsoid` only to reproduce the `fast-push*` presets.
    pub tier: FrictionTier,
    /// Support elements across the larger side of the shape for the `grid` tier, 2..=128.
    /// Default 16 (about 200 elements on the disk; the spin-down rate is within 0.5 % of the
    /// continuum's there).
    pub grid_cells: usize,
    /// Grid resolution across the larger side used to integrate the mass and pressure fields
    /// (inertia, `m_max`, centre of friction), 8..=512. Default 32 (about 800 cells on the disk;
    /// inertia is exact for a uniform body at any resolution since each cell's own second
    /// moment is integrated, and `m_max` is within 0.1 % of its value at 128).
    pub integration_cells: usize,
    /// Variation of μ over the payload's underside. Default uniform.
    pub mu_field: MuField,
    /// Gravitational acceleration \[m/s²\], > 0. Default 9.81.
    pub gravity: f64,
    /// Per-episode spread of μ: each episode scales every friction bound by a log-normal factor
    /// of unit mean and this standard deviation of its logarithm, ≥ 0, drawn from the physics
    /// stream (domain randomisation). Default 0 (μ exactly as given).
    pub mu_jitter: f64,
    /// Variation of μ over the floor (world frame), a fresh random map each episode from its
    /// own stream (see `friction/floor_map.rs`): `null` (off) or
    /// `{"amplitude": σ, "correlation_length": ℓ, "features": K}` with
    /// `μ_world(x) = μ·exp(σ·g(x) − σ²/2)`, g a unit-variance Gaussian random field of
    /// correlation length ℓ \[m\]; σ in \[0, 1\], ℓ ≥ 0.001 m, K in 1..=1024 (default 64).
    /// Multiplies `mu_field` and `mu_jitter`. Default `null`: the study's uniform floor.
    pub mu_map: Option<MuMap>,
    /// What carries the payload's weight (see `friction/support.rs`): `{"kind": "max_entropy"}` (the
    /// whole face, the default), `{"kind": "points", "points": [[x, y], ...]}` (feet, payload
    /// frame from the centroid \[m\]; 3..=1024 of them, strictly inside the shape, the CoM strictly
    /// inside their convex hull) or `{"kind": "plate_and_point_masses"}` (each point mass
    /// pressing the floor where it stands). Every friction tier takes each kind.
    pub support: SupportSpec,
}

impl Default for FloorSpec {
    fn default() -> Self {
        FloorSpec {
            mu: 0.12,
            tier: FrictionTier::Cubature,
            grid_cells: 16,
            integration_cells: 32,
            mu_field: MuField::Uniform,
            gravity: 9.81,
            mu_jitter: 0.0,
            mu_map: None,
            support: SupportSpec::MaxEntropy,
        }
    }
}

/// `floor.support`: what carries the payload's weight.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum SupportSpec {
    /// The whole face touches; maximum-entropy pressure with its centre at the CoM. The default.
    #[default]
    MaxEntropy,
    /// Feet at `points`: payload frame, from the centroid \[m\]; at least three, not all on one
    /// line, each strictly inside the shape, and the CoM strictly inside their convex hull (or
    /// the payload tips). Normal forces as a rigid plate on equal unilateral springs.
    Points {
        /// Foot positions `[x, y]` \[m\].
        points: Vec<[f64; 2]>,
    },
    /// The body's weight by its areal density, plus each point mass as a point load at its
    /// position.
    PlateAndPointMasses,
}

/// Default number of random Fourier features K. 64 terms make `g` close to Gaussian at every
/// point (a sum of 64 independent bounded terms; the log-normal's mean factor is then 1 within
/// σ⁴/(16·K) ≈ 0.1 % at σ = 1) while one evaluation stays 64 cosines per cell.
pub const DEFAULT_FEATURES: usize = 64;

/// Smallest accepted correlation length \[m\]: 1 mm. Below it the field varies faster than any
/// integration grid resolves (a 32-cell grid on the 172 mm disk has 5 mm cells, so the cells
/// would see uncorrelated μ that averages out), and the refresh distance ℓ/20 would fall under
/// 50 µm, i.e. a rebuild nearly every control step.
pub const MIN_CORRELATION_LENGTH: f64 = 1e-3;

/// Largest accepted amplitude σ (standard deviation of `ln μ`): 1. Up to there μ varies by a
/// factor `e^{±2σ}` ≤ 7.4 at two standard deviations, already beyond real floors (tens of
/// percent); above it the log-normal is dominated by rare peaks (the median factor
/// `e^{−σ²/2}` falls below 0.6 and the relative standard deviation `sqrt(e^{σ²} − 1)` above 1.3),
/// and the change of μ between refreshes, O(σ/20), is no longer small.
pub const MAX_AMPLITUDE: f64 = 1.0;

/// Largest accepted number of features: 1024 (a rebuild evaluates K cosines per cell).
pub const MAX_FEATURES: usize = 1024;

/// `floor.mu_map`: the parameters of the world-frame μ map. JSON:
/// `{"amplitude": σ, "correlation_length": ℓ, "features": K}` (`features` optional, default 64).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MuMap {
    /// σ: standard deviation of `ln μ` over the floor \[dimensionless\], in \[0, 1\]; for small σ the
    /// relative standard deviation of μ. Required. σ = 0 gives `μ` exactly everywhere.
    pub amplitude: f64,
    /// ℓ: correlation length of the field \[m\], ≥ 1 mm: μ at two points ℓ apart is correlated
    /// by `exp(−1/2)` in `ln μ`. Required.
    pub correlation_length: f64,
    /// K: number of random Fourier features, 1..=1024. Default 64. Cost: the map is
    /// re-evaluated at the support cells as the payload moves, K cosines a cell, more often the
    /// shorter ℓ is. Measured on `ComPush-v1` (a 2-core AMD EPYC VM, one `env.step`): 0.010 ms a
    /// step without a map, 0.045 ms with `paper-lab`'s (ℓ = 0.1 m, K = 64), 7.9 ms with ℓ = 2 mm
    /// and K = 1024.
    #[serde(default = "default_features")]
    pub features: usize,
}

fn default_features() -> usize {
    DEFAULT_FEATURES
}

impl FloorSpec {
    /// Checks the floor's own values, naming them `floor.…`.
    pub(crate) fn validate(&self) -> Result<(), ConfigError> {
        positive("floor.mu", self.mu, "")?;
        positive("floor.gravity", self.gravity, "m/s²")?;
        non_negative("floor.mu_jitter", self.mu_jitter, "")?;
        count_within("floor.grid_cells", self.grid_cells, 2, 128, "")?;
        count_within("floor.integration_cells", self.integration_cells, 8, 512, "")?;
        self.mu_field.validate()?;
        if let Some(m) = &self.mu_map {
            m.validate()?;
        }
        self.support.validate()
    }
}

impl MuField {
    /// Checks the field's parameters, naming them `floor.mu_field.…`.
    fn validate(&self) -> Result<(), ConfigError> {
        match self {
            MuField::Uniform => Ok(()),
            MuField::Linear { gradient } => finite_pair("floor.mu_field.gradient", *gradient),
            MuField::Halves { angle_deg, ratio } => {
                finite("floor.mu_field.angle_deg", *angle_deg, "deg")?;
                positive("floor.mu_field.ratio", *ratio, "")
            }
        }
    }
}

impl MuMap {
    /// Checks σ, ℓ and K against their limits, naming them `floor.mu_map.…`.
    fn validate(&self) -> Result<(), ConfigError> {
        non_negative("floor.mu_map.amplitude", self.amplitude, "")?;
        if self.amplitude > MAX_AMPLITUDE {
            return Err(ConfigError::invalid(
                "floor.mu_map.amplitude",
                self.amplitude,
                format!("must be at most {MAX_AMPLITUDE} (the standard deviation of ln mu)"),
            ));
        }
        positive("floor.mu_map.correlation_length", self.correlation_length, "m")?;
        if self.correlation_length < MIN_CORRELATION_LENGTH {
            return Err(ConfigError::invalid(
                "floor.mu_map.correlation_length",
                self.correlation_length,
                format!("must be at least {MIN_CORRELATION_LENGTH} m"),
            ));
        }
        count_within("floor.mu_map.features", self.features, 1, MAX_FEATURES, "")
    }
}

impl SupportSpec {
    /// Checks the feet's count and coordinates, naming them `floor.support.…`; that they stand
    /// inside the shape around the CoM needs the shape, which `Model::new` checks.
    fn validate(&self) -> Result<(), ConfigError> {
        if let SupportSpec::Points { points } = self {
            if !(3..=MAX_SUPPORT_POINTS).contains(&points.len()) {
                return Err(ConfigError::invalid(
                    "floor.support.points",
                    format!("{} points", points.len()),
                    format!(
                        "needs 3..={MAX_SUPPORT_POINTS} feet (fewer than three cannot keep the payload from tipping)"
                    ),
                ));
            }
            for (i, q) in points.iter().enumerate() {
                finite_pair(&format!("floor.support.points[{i}]"), *q)?;
            }
        }
        Ok(())
    }
}
