//! The payload's derived physics for one mass distribution: mass, inertia, pressure field and friction contact.
//!
//! Nothing here is typed in: mass properties are integrated over the shape, and the normal
//! pressure is the maximum-entropy field whose centre of pressure is the CoM. For a thin plate
//! that field is also the areal density we give a body whose CoM is offset (`payload.com`), so
//! that mass, inertia and pressure come from one distribution. The field is positive everywhere
//! (a linear field goes negative on a disk once the CoM is more than R/4 off the centroid).

use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

use crate::cubature::{compress, CUBATURE_DEGREE};
use crate::error::ConfigError;
use crate::geometry::{max_entropy_weights, Cell, GeometryError, Shape, Vec2};
use crate::scenario::{FrictionTier, MuField, Scenario};

/// Mass properties of the whole payload (body plus point masses), payload frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MassProperties {
    /// Total mass [kg].
    pub mass: f64,
    /// Centre of mass from the centroid [m].
    pub com: Vec2,
    /// Moment of inertia about the CoM, z axis [kg·m²].
    pub inertia: f64,
}

/// Floor friction as the solver sees it, positions relative to the CoM, payload frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Contact {
    /// Ellipsoidal limit surface about the centre of friction.
    Ellipsoid {
        /// Largest friction force, `Σ μ_i·n_i` [N].
        f_max: f64,
        /// Largest friction moment about the centre of friction, `Σ μ_i·n_i·|r_i − r_cof|` [N·m].
        m_max: f64,
        /// Centre of friction relative to the CoM [m].
        cof: Vec2,
        /// `Q` of the dissipation `D(ξ) = sqrt(ξᵀ Q ξ)` for the CoM twist ξ (see dynamics.rs).
        q: Matrix3<f64>,
        /// `Q⁻¹`: the limit surface is `{w : wᵀ Q⁻¹ w ≤ 1}`.
        q_inv: Matrix3<f64>,
    },
    /// Translational Coulomb friction at the CoM plus a separate rotational Coulomb friction
    /// about z (the `decoupled` tier): `D(ξ) = f_max·|u| + m_spin·|ω|`.
    Decoupled {
        /// Largest friction force, `Σ μ_i·n_i` [N].
        f_max: f64,
        /// Largest friction moment about the CoM, `Σ μ_i·n_i·|r_i − com|` [N·m].
        m_spin: f64,
    },
    /// Support elements with their Coulomb bounds (the `grid` and `cubature` tiers).
    Grid {
        /// Element positions relative to the CoM [m].
        points: Vec<Vec2>,
        /// Friction bound `μ_i · n_i` of each element [N].
        bounds: Vec<f64>,
        /// `Σ bounds` [N].
        f_max: f64,
        /// `Σ bounds_i · |points_i|`, the largest friction moment about the CoM [N·m].
        m_max_about_com: f64,
        /// Centre of friction of the elements relative to the CoM [m].
        cof: Vec2,
    },
}

impl Contact {
    /// The ellipsoid tier's contact: `D(ξ)² = ξᵀ Q ξ = f²·|v_cof|² + m²·ω²` with
    /// `v_cof = u + ω ẑ × cof` the velocity of the centre of friction (Howe & Cutkosky 1996).
    pub fn ellipsoid(f_max: f64, m_max: f64, cof: Vec2) -> Contact {
        let t = Matrix3::new(1.0, 0.0, -cof.y, 0.0, 1.0, cof.x, 0.0, 0.0, 1.0);
        let a = Matrix3::from_diagonal(&Vector3::new(f_max * f_max, f_max * f_max, m_max * m_max));
        let q = t.transpose() * a * t;
        let q_inv = q.try_inverse().unwrap_or_else(Matrix3::zeros);
        Contact::Ellipsoid { f_max, m_max, cof, q, q_inv }
    }
}

impl Contact {
    /// Point supports at `points` (from the CoM [m]) with Coulomb bounds `bounds` [N]: the
    /// grid and cubature tiers' contact, with the totals the stick test uses.
    pub fn grid(points: Vec<Vec2>, bounds: Vec<f64>) -> Contact {
        let f_max: f64 = bounds.iter().sum();
        let m_max_about_com = points.iter().zip(&bounds).map(|(r, b)| b * r.norm()).sum();
        let cof = points.iter().zip(&bounds).map(|(r, b)| r * *b).sum::<Vec2>() / f_max;
        Contact::Grid { points, bounds, f_max, m_max_about_com, cof }
    }
}

/// The payload's physics for one CoM: mass properties, friction contact, centre of friction.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Body {
    /// Mass properties.
    pub mass: MassProperties,
    /// Centre of friction from the centroid [m] (the CoM when μ is uniform).
    pub cof: Vec2,
    /// Friction model for the solver.
    pub contact: Contact,
}

/// The integration grids of one shape, computed once per scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct Grids {
    /// Fine grid for mass properties and the ellipsoid tier's integrals.
    pub integration: Vec<Cell>,
    /// μ at each integration cell.
    pub integration_mu: Vec<f64>,
    /// Support elements of the grid tier (empty for the ellipsoid tier).
    pub support: Vec<Cell>,
    /// μ at each support element.
    pub support_mu: Vec<f64>,
}

impl Grids {
    /// Builds the grids and μ values, checking that μ stays positive over the shape.
    pub fn new(scenario: &Scenario, shape: &Shape) -> Result<Grids, ConfigError> {
        let floor = &scenario.floor;
        let integration = crate::geometry::support_grid(shape, floor.integration_cells);
        let support = match floor.tier {
            FrictionTier::Grid => crate::geometry::support_grid(shape, floor.grid_cells),
            FrictionTier::Ellipsoid | FrictionTier::Cubature | FrictionTier::Decoupled => Vec::new(),
        };
        let mu_at = |c: &Cell| mu_at(floor.mu, &floor.mu_field, c.center);
        let integration_mu: Vec<f64> = integration.iter().map(mu_at).collect();
        let support_mu: Vec<f64> = support.iter().map(mu_at).collect();
        if let Some(bad) = integration_mu.iter().chain(&support_mu).find(|m| !(m.is_finite() && **m > 0.0)) {
            return Err(ConfigError::invalid(
                "floor.mu_field",
                format!("{:?}", floor.mu_field),
                format!("gives mu = {bad} somewhere on the shape; mu must stay > 0 over the whole patch"),
            ));
        }
        Ok(Grids { integration, integration_mu, support, support_mu })
    }
}

/// μ at a point of the payload's underside (payload frame, from the centroid).
pub fn mu_at(mu: f64, field: &MuField, r: Vec2) -> f64 {
    match field {
        MuField::Uniform => mu,
        MuField::Linear { gradient } => mu * (1.0 + gradient[0] * r.x + gradient[1] * r.y),
        MuField::Halves { angle_deg, ratio } => {
            let a = angle_deg.to_radians();
            if r.x * a.cos() + r.y * a.sin() > 0.0 {
                mu * ratio
            } else {
                mu
            }
        }
    }
}

fn field_error(field: &str, value: Vec2, e: GeometryError) -> ConfigError {
    ConfigError::invalid(
        field,
        format!("[{}, {}]", value.x, value.y),
        format!("{e}: the CoM must lie strictly inside the shape"),
    )
}

impl Body {
    /// The same body with every friction bound multiplied by `factor` (> 0).
    pub fn with_friction_scaled(mut self, factor: f64) -> Body {
        match &mut self.contact {
            Contact::Ellipsoid { f_max, m_max, cof, .. } => {
                let scaled = Contact::ellipsoid(*f_max * factor, *m_max * factor, *cof);
                self.contact = scaled;
            }
            Contact::Decoupled { f_max, m_spin } => {
                *f_max *= factor;
                *m_spin *= factor;
            }
            Contact::Grid { bounds, f_max, m_max_about_com, .. } => {
                bounds.iter_mut().for_each(|b| *b *= factor);
                *f_max *= factor;
                *m_max_about_com *= factor;
            }
        }
        self
    }

    /// Derives the payload's physics for a body CoM `body_com` (payload frame, from the centroid,
    /// without point masses). `field` names the scenario field the CoM came from, for errors.
    pub fn new(
        scenario: &Scenario,
        shape: &Shape,
        grids: &Grids,
        body_com: Vec2,
        field: &str,
    ) -> Result<Body, ConfigError> {
        let p = &scenario.payload;
        let g = scenario.floor.gravity;
        if !shape.contains(body_com) {
            return Err(ConfigError::invalid(
                field,
                format!("[{}, {}]", body_com.x, body_com.y),
                "the CoM must lie strictly inside the shape",
            ));
        }
        // Body: maximum-entropy areal density with mean `body_com`.
        let (density, _) =
            max_entropy_weights(&grids.integration, body_com).map_err(|e| field_error(field, body_com, e))?;
        let mut mass = p.mass;
        let mut first = body_com * p.mass;
        for (i, pm) in p.point_masses.iter().enumerate() {
            let at = Vec2::new(pm.position[0], pm.position[1]);
            if !shape.contains(at) {
                return Err(ConfigError::invalid(
                    format!("payload.point_masses[{i}].position"),
                    format!("[{}, {}]", at.x, at.y),
                    "a point mass must lie strictly inside the shape",
                ));
            }
            mass += pm.mass;
            first += at * pm.mass;
        }
        // Eq. 1 of the study: CoM = Σ m_k p_k / Σ m_k.
        let com = first / mass;
        let mut inertia = 0.0;
        for (c, w) in grids.integration.iter().zip(&density) {
            // Each cell's own second moment, scaled by the cell's share of the mass, plus the
            // parallel-axis term of its centroid.
            inertia += p.mass * w * ((c.center - com).norm_squared() + c.second_moment / c.area);
        }
        for pm in &p.point_masses {
            let at = Vec2::new(pm.position[0], pm.position[1]);
            inertia += pm.mass * ((at - com).norm_squared() + 0.5 * pm.radius * pm.radius);
        }
        let mass_props = MassProperties { mass, com, inertia };
        let weight = mass * g;

        // Pressure: the rigid plate carries the whole weight with its centre of pressure at the
        // total CoM; the maximum-entropy field is the least-assuming positive field with that mean.
        let pressure_field = |cells: &[Cell]| {
            max_entropy_weights(cells, com).map(|(w, _)| w).map_err(|e| field_error("payload", com, e))
        };
        // Without point masses the total CoM is the body's: the pressure is the density.
        let pressure = if p.point_masses.is_empty() { density.clone() } else { pressure_field(&grids.integration)? };
        let (mut sum_bound, mut first_bound) = (0.0, Vec2::zeros());
        for ((c, w), mu) in grids.integration.iter().zip(&pressure).zip(&grids.integration_mu) {
            let b = mu * w * weight;
            sum_bound += b;
            first_bound += c.center * b;
        }
        let cof = first_bound / sum_bound;

        // The largest friction moment about a point: Σ μ·p·dA·|r − o| over the integration grid.
        let moment_about = |o: Vec2| -> f64 {
            grids
                .integration
                .iter()
                .zip(&pressure)
                .zip(&grids.integration_mu)
                .map(|((c, w), mu)| mu * w * weight * (c.center - o).norm())
                .sum()
        };
        let contact = match scenario.floor.tier {
            FrictionTier::Ellipsoid => Contact::ellipsoid(sum_bound, moment_about(cof), cof - com),
            FrictionTier::Decoupled => Contact::Decoupled { f_max: sum_bound, m_spin: moment_about(com) },
            FrictionTier::Cubature => {
                // Point supports that reproduce the friction measure μ·p·dA's moments up to
                // degree 6 about the CoM (cubature.rs): its turning near pure translation.
                let centers: Vec<Vec2> = grids.integration.iter().map(|c| c.center).collect();
                let measure: Vec<f64> =
                    pressure.iter().zip(&grids.integration_mu).map(|(w, mu)| mu * w * weight).collect();
                let rule = compress(&centers, &measure, com, CUBATURE_DEGREE).ok_or_else(|| {
                    ConfigError::invalid("floor.tier", "cubature", "the friction field could not be compressed")
                })?;
                let points: Vec<Vec2> = rule.indices.iter().map(|i| centers[*i] - com).collect();
                let bounds = rule.weights;
                Contact::grid(points, bounds)
            }
            FrictionTier::Grid => {
                // The support grid gets its own field so that its discrete centre of pressure is
                // the CoM exactly.
                let pressure = pressure_field(&grids.support)?;
                let points: Vec<Vec2> = grids.support.iter().map(|c| c.center - com).collect();
                let bounds: Vec<f64> = pressure.iter().zip(&grids.support_mu).map(|(w, mu)| mu * w * weight).collect();
                Contact::grid(points, bounds)
            }
        };
        Ok(Body { mass: mass_props, cof, contact })
    }
}
