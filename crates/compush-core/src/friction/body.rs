//! The payload's derived physics for one mass distribution: mass, inertia, pressure field and friction contact.
//!
//! Nothing here is typed in: mass properties are integrated over the shape, and the normal
//! pressure is the maximum-entropy field whose centre of pressure is the CoM. For a thin plate
//! that field is also the areal density we give a body whose CoM is offset (`payload.com`), so
//! that mass, inertia and pressure come from one distribution. The field is positive everywhere
//! (a linear field goes negative on a disk once the CoM is more than R/4 off the centroid).

use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

use super::support::{spring_normal_forces, SupportError};
use crate::geometry::cubature::{compress, CUBATURE_DEGREE, REWEIGHTED_DEGREE};
use crate::geometry::{Cell, GeometryError, MaxEntropyCells, Shape, Vec2};
use crate::spec::ConfigError;
use crate::spec::{FrictionTier, MuField, PayloadSpec, Scenario, SupportSpec};

/// Mass properties of the whole payload (body plus point masses), payload frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MassProperties {
    /// Total mass \[kg\].
    pub mass: f64,
    /// Centre of mass from the centroid \[m\].
    pub com: Vec2,
    /// Moment of inertia about the CoM, z axis \[kg·m²\].
    pub inertia: f64,
}

/// Floor friction as the solver sees it, positions relative to the CoM, payload frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Contact {
    /// Ellipsoidal limit surface about the centre of friction.
    Ellipsoid {
        /// Largest friction force, `Σ μ_i·n_i` \[N\].
        f_max: f64,
        /// Largest friction moment about the centre of friction, `Σ μ_i·n_i·|r_i − r_cof|` \[N·m\].
        m_max: f64,
        /// Centre of friction relative to the CoM \[m\].
        cof: Vec2,
        /// `Q` of the dissipation `D(ξ) = sqrt(ξᵀ Q ξ)` for the CoM twist ξ (see `friction/dynamics.rs`).
        q: Matrix3<f64>,
        /// `Q⁻¹`: the limit surface is `{w : wᵀ Q⁻¹ w ≤ 1}`.
        q_inv: Matrix3<f64>,
    },
    /// Translational Coulomb friction at the CoM plus a separate rotational Coulomb friction
    /// about z (the `decoupled` tier): `D(ξ) = f_max·|u| + m_spin·|ω|`.
    Decoupled {
        /// Largest friction force, `Σ μ_i·n_i` \[N\].
        f_max: f64,
        /// Largest friction moment about the CoM, `Σ μ_i·n_i·|r_i − com|` \[N·m\].
        m_spin: f64,
    },
    /// Support elements with their Coulomb bounds (the `grid`, `cubature` and `fast` tiers).
    Grid {
        /// Element positions relative to the CoM \[m\].
        points: Vec<Vec2>,
        /// Friction bound `μ_i · n_i` of each element \[N\].
        bounds: Vec<f64>,
        /// `Σ bounds` \[N\].
        f_max: f64,
        /// `Σ bounds_i · |points_i|`, the largest friction moment about the CoM \[N·m\].
        m_max_about_com: f64,
        /// Centre of friction of the elements relative to the CoM \[m\].
        cof: Vec2,
        /// Which solver steps these supports (the same friction model either way).
        #[serde(default)]
        solver: GridSolver,
    },
}

/// How the implicit step of point supports is solved (`friction/dynamics.rs`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GridSolver {
    /// Damped Newton to rounding, each sum in element order (the `grid` and `cubature` tiers,
    /// whose trajectories the golden hashes pin).
    #[default]
    Exact,
    /// Newton to a relative step of 1e-5 with lane-wise sums (the `fast` tier).
    Fast,
    /// [`GridSolver::Fast`], going on by a smoothed continuation with lane-wise sums where its
    /// Newton stalls by a kink, instead of handing the step to the exact solver (the
    /// `reweighted` tier).
    FastContinued,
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
    /// Point supports at `points` (from the CoM \[m\]) with Coulomb bounds `bounds` \[N\]: the
    /// grid and cubature tiers' contact, with the totals the stick test uses.
    pub fn grid(points: Vec<Vec2>, bounds: Vec<f64>) -> Contact {
        Contact::grid_solved_by(points, bounds, GridSolver::Exact)
    }

    /// [`Contact::grid`] stepped by `solver`.
    pub fn grid_solved_by(points: Vec<Vec2>, bounds: Vec<f64>, solver: GridSolver) -> Contact {
        let f_max: f64 = bounds.iter().sum();
        let m_max_about_com = points.iter().zip(&bounds).map(|(r, b)| b * r.norm()).sum();
        let cof = points.iter().zip(&bounds).map(|(r, b)| r * *b).sum::<Vec2>() / f_max;
        Contact::Grid { points, bounds, f_max, m_max_about_com, cof, solver }
    }

    /// [`Contact::grid_solved_by`] of a friction measure: points from the centroid with their
    /// bounds \[N\], re-centred on the CoM `com`.
    fn from_measure(measure: &[(Vec2, f64)], com: Vec2, solver: GridSolver) -> Contact {
        let points = measure.iter().map(|(r, _)| r - com).collect();
        Contact::grid_solved_by(points, measure.iter().map(|(_, b)| *b).collect(), solver)
    }
}

/// The payload's physics for one CoM: mass properties, friction contact, centre of friction.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Body {
    /// Mass properties.
    pub mass: MassProperties,
    /// Centre of friction from the centroid \[m\] (the CoM when μ is uniform).
    pub cof: Vec2,
    /// Friction model for the solver.
    pub contact: Contact,
}

/// Eq. 1 of the study: the total mass \[kg\] and CoM (from the centroid \[m\]) of the payload's
/// body, of CoM `body_com`, with its point masses: `CoM = Σ m_k p_k / Σ m_k`.
pub fn composite_com(payload: &PayloadSpec, body_com: Vec2) -> (f64, Vec2) {
    let mut mass = payload.mass;
    let mut first = body_com * payload.mass;
    for pm in &payload.point_masses {
        mass += pm.mass;
        first += Vec2::new(pm.position[0], pm.position[1]) * pm.mass;
    }
    (mass, first / mass)
}

/// Eq. 1 solved for the first point mass: where to put `payload.point_masses[0]` so that
/// [`composite_com`] with the body's own CoM `body_com` is `target` (from the centroid \[m\]),
/// the other masses staying where they are. `None` without point masses. The position is not
/// checked against the shape: building a model of the moved payload does that.
pub fn first_point_mass_for_com(payload: &PayloadSpec, body_com: Vec2, target: Vec2) -> Option<Vec2> {
    let first = payload.point_masses.first()?;
    let total = payload.mass + payload.point_masses.iter().map(|m| m.mass).fold(0.0, |a, m| a + m);
    let rest = payload.point_masses[1..]
        .iter()
        .fold(Vec2::zeros(), |acc, m| acc + Vec2::new(m.position[0], m.position[1]) * m.mass);
    Some((target * total - body_com * payload.mass - rest) / first.mass)
}

/// The integration grids of one shape, computed once per scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct Grids {
    /// Fine grid for mass properties and the ellipsoid tier's integrals.
    pub integration: Vec<Cell>,
    /// μ at each integration cell.
    pub integration_mu: Vec<f64>,
    /// Support elements of the grid tier (empty for the other tiers and for feet).
    pub support: Vec<Cell>,
    /// μ at each support element.
    pub support_mu: Vec<f64>,
    /// Point loads on the floor, from the centroid \[m\]: the feet of `floor.support.points`, or
    /// the point masses of `plate_and_point_masses`; empty for `max_entropy`.
    pub feet: Vec<Vec2>,
    /// μ under each point load.
    pub feet_mu: Vec<f64>,
    /// The integration cells prepared for the body's maximum-entropy density (their hull and
    /// areas, computed once per shape instead of at every reset).
    pub integration_max_entropy: MaxEntropyCells,
    /// The same for the support elements (the grid tier's own pressure field).
    pub support_max_entropy: MaxEntropyCells,
    /// The `reweighted` tier's fixed supports (`None` for the other tiers).
    pub reweighted: Option<FixedRule>,
}

/// The body's fields on the `reweighted` tier's nodes, each a weight per node summing to 1.
#[derive(Debug, Clone, PartialEq)]
pub struct NodeFields {
    /// The plate's maximum-entropy areal density (mean: the body CoM).
    pub density: Vec<f64>,
    /// The pressure (mean: the total CoM) when point masses move it; `None`: the density.
    pub pressure: Option<Vec<f64>>,
}

/// The `reweighted` tier's point supports for one shape: a positive rule of degree
/// `REWEIGHTED_DEGREE` (6, `geometry/cubature.rs`) compressed once from the integration cells
/// at uniform density, each node a pseudo-cell (the chosen cell's centre, the rule's weight as its area, the cell's own
/// second moment scaled to that area), with μ under it.
#[derive(Debug, Clone, PartialEq)]
pub struct FixedRule {
    /// The nodes as pseudo-cells, from the centroid.
    pub nodes: Vec<Cell>,
    /// μ under each node (payload-frame μ field; times the floor map's factor on a map).
    pub mu: Vec<f64>,
    /// The nodes prepared for the maximum-entropy density.
    pub max_entropy: MaxEntropyCells,
}

impl FixedRule {
    /// The body's maximum-entropy fields on the nodes for a body CoM `body_com`: the density,
    /// and the pressure when point masses move the total CoM; `None` when a mean lies outside
    /// the nodes' hull (the `fast` tier's path then).
    pub(crate) fn fields(&self, scenario: &Scenario, body_com: Vec2) -> Option<NodeFields> {
        let density = self.max_entropy.weights(body_com).ok()?.0;
        let p = &scenario.payload;
        let pressure = if p.point_masses.is_empty() {
            None
        } else {
            Some(self.max_entropy.weights(composite_com(p, body_com).1).ok()?.0)
        };
        Some(NodeFields { density, pressure })
    }

    /// Compresses the bare underside's area measure over `integration` (with μ `mu` per cell).
    fn new(integration: &[Cell], mu: &[f64]) -> Option<FixedRule> {
        let centers: Vec<Vec2> = integration.iter().map(|c| c.center).collect();
        let areas: Vec<f64> = integration.iter().map(|c| c.area).collect();
        let rule = compress(&centers, &areas, Vec2::zeros(), REWEIGHTED_DEGREE)?;
        let nodes: Vec<Cell> = rule
            .indices
            .iter()
            .zip(&rule.weights)
            .map(|(&i, &w)| {
                let c = integration[i];
                Cell { center: c.center, area: w, second_moment: c.second_moment * (w / c.area) }
            })
            .collect();
        let mu = rule.indices.iter().map(|&i| mu[i]).collect();
        let max_entropy = MaxEntropyCells::new(&nodes);
        Some(FixedRule { nodes, mu, max_entropy })
    }
}

impl Grids {
    /// The `reweighted` tier's rule with the body's maximum-entropy fields on its nodes, when
    /// the tier applies: support `max_entropy` and the means strictly inside the nodes' hull.
    /// `None` sends the body down the `fast` tier's path.
    pub(crate) fn fixed_rule_fields(&self, scenario: &Scenario, body_com: Vec2) -> Option<(&FixedRule, NodeFields)> {
        let rule = self.fixed_rule(scenario)?;
        Some((rule, rule.fields(scenario, body_com)?))
    }

    /// The `reweighted` tier's rule, when the tier and the support model (`max_entropy`) apply.
    pub(crate) fn fixed_rule(&self, scenario: &Scenario) -> Option<&FixedRule> {
        let rule = self.reweighted.as_ref()?;
        matches!(scenario.floor.support, SupportSpec::MaxEntropy).then_some(rule)
    }

    /// Builds the grids and μ values, checking that μ stays positive over the shape and that
    /// every foot stands strictly inside it.
    pub fn new(scenario: &Scenario, shape: &Shape) -> Result<Grids, ConfigError> {
        let floor = &scenario.floor;
        let integration = crate::geometry::support_grid(shape, floor.integration_cells);
        let feet: Vec<Vec2> = match &floor.support {
            SupportSpec::MaxEntropy => Vec::new(),
            SupportSpec::Points { points } => {
                let feet: Vec<Vec2> = points.iter().map(|p| Vec2::new(p[0], p[1])).collect();
                if let Some(i) = feet.iter().position(|f| !shape.contains(*f)) {
                    return Err(ConfigError::invalid(
                        format!("floor.support.points[{i}]"),
                        format!("[{}, {}]", feet[i].x, feet[i].y),
                        "a foot must stand strictly inside the shape (payload frame, from the centroid)",
                    ));
                }
                if super::support::hull_margin(&feet, Vec2::zeros()).is_err() {
                    return Err(ConfigError::invalid(
                        "floor.support.points",
                        format!("{points:?}"),
                        "the feet lie on one line: the payload would tip",
                    ));
                }
                feet
            }
            SupportSpec::PlateAndPointMasses => {
                scenario.payload.point_masses.iter().map(|pm| Vec2::new(pm.position[0], pm.position[1])).collect()
            }
        };
        let support = match (floor.tier, &floor.support) {
            (_, SupportSpec::Points { .. }) => Vec::new(),
            (FrictionTier::Grid, _) => crate::geometry::support_grid(shape, floor.grid_cells),
            (
                FrictionTier::Ellipsoid
                | FrictionTier::Cubature
                | FrictionTier::Decoupled
                | FrictionTier::Fast
                | FrictionTier::Reweighted,
                _,
            ) => Vec::new(),
        };
        let mu_of = |r: Vec2| mu_at(floor.mu, &floor.mu_field, r);
        let integration_mu: Vec<f64> = integration.iter().map(|c| mu_of(c.center)).collect();
        let support_mu: Vec<f64> = support.iter().map(|c| mu_of(c.center)).collect();
        let feet_mu: Vec<f64> = feet.iter().map(|f| mu_of(*f)).collect();
        if let Some(bad) =
            integration_mu.iter().chain(&support_mu).chain(&feet_mu).find(|m| !(m.is_finite() && **m > 0.0))
        {
            return Err(ConfigError::invalid(
                "floor.mu_field",
                format!("{:?}", floor.mu_field),
                format!("gives mu = {bad} somewhere on the shape; mu must stay > 0 over the whole patch"),
            ));
        }
        let integration_max_entropy = MaxEntropyCells::new(&integration);
        let support_max_entropy = MaxEntropyCells::new(&support);
        let reweighted = match floor.tier {
            FrictionTier::Reweighted => FixedRule::new(&integration, &integration_mu),
            _ => None,
        };
        Ok(Grids {
            integration,
            integration_mu,
            support,
            support_mu,
            feet,
            feet_mu,
            integration_max_entropy,
            support_max_entropy,
            reweighted,
        })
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
        // Body: maximum-entropy areal density with mean `body_com`. The CoM is inside the shape
        // (checked above), so a failure here is the integration grid's: a shape too thin for
        // `floor.integration_cells` cells across its widest extent, or a CoM within a cell of the
        // edge, leaves no cell centres around it (a 2 mm × 70 mm rectangle at 32 cells).
        // The `reweighted` tier: the density on its fixed nodes when they surround the CoM (no
        // point masses, pressure = density); otherwise the integration grid, as `fast`.
        if let Some((rule, fields)) = grids.fixed_rule_fields(scenario, body_com) {
            return Ok(Body::on_fixed_rule(scenario, rule, &rule.mu, &fields));
        }
        let (density, _) = grids.integration_max_entropy.weights(body_com).map_err(|e| match e {
            GeometryError::TargetOutsideHull => ConfigError::invalid(
                field,
                format!("[{}, {}]", body_com.x, body_com.y),
                format!(
                    "the CoM is inside the shape, but the integration grid's cells (floor.integration_cells = {}) \
                     do not surround it: the shape is too thin there for the grid, or the CoM too close to its \
                     edge; raise floor.integration_cells",
                    scenario.floor.integration_cells
                ),
            ),
            other => field_error(field, body_com, other),
        })?;
        for (i, pm) in p.point_masses.iter().enumerate() {
            let at = Vec2::new(pm.position[0], pm.position[1]);
            if !shape.contains(at) {
                return Err(ConfigError::invalid(
                    format!("payload.point_masses[{i}].position"),
                    format!("[{}, {}]", at.x, at.y),
                    "a point mass must lie strictly inside the shape",
                ));
            }
        }
        let (mass, com) = composite_com(p, body_com);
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

        // The friction measure: points (from the centroid) and their Coulomb bounds μ·N [N].
        let pressure_field = |cells: &MaxEntropyCells, mean: Vec2| {
            cells.weights(mean).map(|(w, _)| w).map_err(|e| field_error("payload", mean, e))
        };
        let cell_measure = |cells: &[Cell], share: &[f64], mu: &[f64], load: f64| -> Vec<(Vec2, f64)> {
            cells.iter().zip(share).zip(mu).map(|((c, w), m)| (c.center, m * w * load)).collect()
        };
        let point_mass_loads = || -> Vec<(Vec2, f64)> {
            grids
                .feet
                .iter()
                .zip(&grids.feet_mu)
                .zip(&p.point_masses)
                .map(|((f, mu), pm)| (*f, mu * pm.mass * g))
                .collect()
        };
        let measure: Vec<(Vec2, f64)> = match &scenario.floor.support {
            // The rigid face carries the whole weight with its centre of pressure at the total
            // CoM; the maximum-entropy field is the least-assuming positive field with that mean.
            // Without point masses the total CoM is the body's: the pressure is the density.
            SupportSpec::MaxEntropy => {
                let pressure = if p.point_masses.is_empty() {
                    density.clone()
                } else {
                    pressure_field(&grids.integration_max_entropy, com)?
                };
                cell_measure(&grids.integration, &pressure, &grids.integration_mu, weight)
            }
            SupportSpec::Points { points } => {
                let normal = spring_normal_forces(&grids.feet, com, weight).map_err(|e| {
                    let reason = match e {
                        SupportError::Tips => format!(
                            "the CoM [{}, {}] (from `{field}` and the point masses) is not strictly inside the feet's convex hull: the payload would tip",
                            com.x, com.y
                        ),
                        SupportError::Degenerate => "the feet lie on one line: the payload would tip".to_string(),
                        SupportError::NoSolution => "the feet's normal forces could not be balanced".to_string(),
                    };
                    ConfigError::invalid("floor.support.points", format!("{points:?}"), reason)
                })?;
                grids.feet.iter().zip(&grids.feet_mu).zip(&normal).map(|((f, mu), n)| (*f, mu * n)).collect()
            }
            SupportSpec::PlateAndPointMasses => {
                let mut m = cell_measure(&grids.integration, &density, &grids.integration_mu, p.mass * g);
                m.extend(point_mass_loads());
                m
            }
        };
        let sum_bound: f64 = measure.iter().map(|(_, b)| b).sum();
        let cof = measure.iter().map(|(r, b)| r * *b).sum::<Vec2>() / sum_bound;

        // The largest friction moment about a point: Σ μ·N·|r − o| over the measure.
        let moment_about = |o: Vec2| -> f64 { measure.iter().map(|(r, b)| b * (r - o).norm()).sum() };
        let solver = match scenario.floor.tier {
            FrictionTier::Fast => GridSolver::Fast,
            FrictionTier::Reweighted => GridSolver::FastContinued,
            _ => GridSolver::Exact,
        };
        let contact = match scenario.floor.tier {
            FrictionTier::Ellipsoid => Contact::ellipsoid(sum_bound, moment_about(cof), cof - com),
            FrictionTier::Decoupled => Contact::Decoupled { f_max: sum_bound, m_spin: moment_about(com) },
            // A measure of few atoms (feet) is its own exact rule.
            FrictionTier::Cubature | FrictionTier::Fast | FrictionTier::Reweighted
                if measure.len() <= crate::geometry::cubature::moment_count(CUBATURE_DEGREE) =>
            {
                Contact::from_measure(&measure, com, solver)
            }
            FrictionTier::Cubature | FrictionTier::Fast | FrictionTier::Reweighted => {
                // Point supports that reproduce the friction measure's moments up to degree 6
                // about the CoM (`geometry/cubature.rs`): its turning near pure translation.
                let centers: Vec<Vec2> = measure.iter().map(|(r, _)| *r).collect();
                let bounds: Vec<f64> = measure.iter().map(|(_, b)| *b).collect();
                let rule = compress(&centers, &bounds, com, CUBATURE_DEGREE).ok_or_else(|| {
                    let tier = match solver {
                        GridSolver::Fast => "fast",
                        GridSolver::FastContinued => "reweighted",
                        GridSolver::Exact => "cubature",
                    };
                    ConfigError::invalid("floor.tier", tier, "the friction field could not be compressed")
                })?;
                let points: Vec<Vec2> = rule.indices.iter().map(|i| centers[*i] - com).collect();
                Contact::grid_solved_by(points, rule.weights, solver)
            }
            FrictionTier::Grid => {
                let support: Vec<(Vec2, f64)> = match &scenario.floor.support {
                    // The support grid gets its own field so that its discrete centre of
                    // pressure is the CoM exactly.
                    SupportSpec::MaxEntropy => {
                        let pressure = pressure_field(&grids.support_max_entropy, com)?;
                        cell_measure(&grids.support, &pressure, &grids.support_mu, weight)
                    }
                    SupportSpec::Points { .. } => measure.clone(),
                    SupportSpec::PlateAndPointMasses => {
                        let density = pressure_field(&grids.support_max_entropy, body_com)?;
                        let mut m = cell_measure(&grids.support, &density, &grids.support_mu, p.mass * g);
                        m.extend(point_mass_loads());
                        m
                    }
                };
                Contact::from_measure(&support, com, solver)
            }
        };
        Ok(Body { mass: mass_props, cof, contact })
    }

    /// The `reweighted` tier's body from the fields on the rule's nodes: mass properties from
    /// the density and the point masses (as `Body::new` from the integration grid), each node's
    /// bound `μ_i · p_i · M·g` from the pressure, the whole weight on the rigid face; `mu` is
    /// μ under each node (the rule's own, or on a floor map `FloorMap::world_mu`'s).
    pub(crate) fn on_fixed_rule(scenario: &Scenario, rule: &FixedRule, mu: &[f64], fields: &NodeFields) -> Body {
        let p = &scenario.payload;
        let body_com = rule.nodes.iter().zip(&fields.density).map(|(c, w)| c.center * *w).sum::<Vec2>();
        let (mass, com) = composite_com(p, body_com);
        let mut inertia: f64 = rule
            .nodes
            .iter()
            .zip(&fields.density)
            .map(|(c, w)| p.mass * w * ((c.center - com).norm_squared() + c.second_moment / c.area))
            .sum();
        for pm in &p.point_masses {
            let at = Vec2::new(pm.position[0], pm.position[1]);
            inertia += pm.mass * ((at - com).norm_squared() + 0.5 * pm.radius * pm.radius);
        }
        let weight = mass * scenario.floor.gravity;
        let pressure = fields.pressure.as_ref().unwrap_or(&fields.density);
        let bounds: Vec<f64> = pressure.iter().zip(mu).map(|(w, m)| m * w * weight).collect();
        let sum_bound: f64 = bounds.iter().sum();
        let cof = rule.nodes.iter().zip(&bounds).map(|(c, b)| c.center * *b).sum::<Vec2>() / sum_bound;
        let points = rule.nodes.iter().map(|c| c.center - com).collect();
        let contact = Contact::grid_solved_by(points, bounds, GridSolver::FastContinued);
        Body { mass: MassProperties { mass, com, inertia }, cof, contact }
    }
}
