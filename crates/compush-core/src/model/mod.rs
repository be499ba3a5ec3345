//! Layer 4, the model: a validated scenario with everything derived from it that does not depend on the episode.
//!
//! Uses [`crate::geometry`], [`crate::spec`] and [`crate::friction`]; the task layer adds the
//! observation bounds to [`Model`] (`Model::observation_bounds`), which need the observation's
//! layout.

use crate::friction::body::{first_point_mass_for_com, Body, Grids};
use crate::geometry::{Cell, MaxEntropyCells, Shape, Vec2};
use crate::spec::ConfigError;
use crate::spec::Scenario;

/// An attachment point on the payload's edge.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Attachment {
    /// Polar angle of the point from the centroid, payload frame \[rad\].
    pub angle: f64,
    /// The point, from the centroid, payload frame \[m\].
    pub point: Vec2,
    /// Unit inward normal of the edge there; headings are measured from it, counter-clockwise.
    pub inward_normal: Vec2,
}

impl Attachment {
    /// Unit push direction for `heading` \[rad\] from the inward normal, counter-clockwise.
    pub fn direction(&self, heading: f64) -> Vec2 {
        rotate(self.inward_normal, heading)
    }
}

/// Largest force \[N\] the robot's wheels can deliver before slipping: its weight times the
/// wheel-floor friction coefficient, `robot_mass [kg] * g [m/s^2] * wheel_mu [-]` (Coulomb).
/// A negative or NaN product gives 0, so `force.clamp(-limit, limit)` downstream cannot panic.
pub fn traction_limit(robot_mass: f64, wheel_mu: f64, g: f64) -> f64 {
    (robot_mass * g * wheel_mu).max(0.0)
}

/// Rotates `v` counter-clockwise by `angle` \[rad\].
pub fn rotate(v: Vec2, angle: f64) -> Vec2 {
    let (s, c) = angle.sin_cos();
    Vec2::new(c * v.x - s * v.y, s * v.x + c * v.y)
}

/// A validated scenario and its derived, episode-independent quantities. Built once; shared
/// (behind an `Arc`) by every episode that runs it.
#[derive(Debug, Clone)]
pub struct Model {
    /// The scenario as given.
    pub scenario: Scenario,
    /// The contact face, centred on its centroid.
    pub shape: Shape,
    /// Integration and support grids with μ.
    pub grids: Grids,
    /// The attachment points, in `attachments_deg` order.
    pub attachments: Vec<Attachment>,
    /// Physics substeps per control step.
    pub substeps: usize,
    /// Force the robot can deliver at most: `min(max_force, traction limit)` \[N\].
    pub force_limit: f64,
    /// The payload's diameter \[m\] (the study reports errors as a percentage of it).
    pub diameter: f64,
    /// The body's physics for `payload.com`, checked at construction.
    pub nominal_body: Body,
}

/// The disk of means a maximum-entropy field gets as the CoM is sampled.
#[derive(Debug, Clone, Copy)]
struct MeanDisk {
    /// Centre of the disk, payload frame, from the centroid \[m\].
    centre: Vec2,
    /// Its radius \[m\].
    radius: f64,
    /// What the mean is, for errors (`body CoM`, `total CoM`).
    what: &'static str,
}

/// A maximum-entropy field that a sampled CoM must be able to solve.
struct SampledField<'a> {
    /// The field's cells.
    cells: &'a [Cell],
    /// The same cells prepared for the solve.
    prepared: &'a MaxEntropyCells,
    /// The means the field gets.
    means: MeanDisk,
    /// The field's name for errors.
    name: &'static str,
}

/// Points on the sampling circle at which [`check_com_sampling`] solves the pressure fields.
const SAMPLING_RING_POINTS: usize = 64;

/// Checks that every CoM `task.com_sampling` can draw gives a body that [`Body::new`] accepts, so
/// that no reset of a validated scenario fails: the body CoMs fill the disk of `radius` about
/// the centroid, and with point masses the total CoMs fill the disk `(Σ m_k·p_k)/M` of radius
/// `radius·m_body/M`. Each maximum-entropy field (the density, the pressure, the grid tier's
/// support pressure) needs its mean strictly inside the convex hull of its cells' centres, and
/// the feet need the total CoM strictly inside theirs; each disk must clear its hull, and the
/// fields are solved at points around each circle, where the solve is hardest.
fn check_com_sampling(scenario: &Scenario, shape: &Shape, grids: &Grids, radius: f64) -> Result<(), ConfigError> {
    use crate::friction::support::hull_margin;
    use crate::spec::FrictionTier;
    use crate::spec::SupportSpec;
    let fail = |reason: String| Err(ConfigError::invalid("task.com_sampling.radius", radius, reason));
    if shape.distance_to_boundary(Vec2::zeros()) <= radius || !shape.contains(Vec2::zeros()) {
        return fail("the sampling disk around the centroid must lie strictly inside the shape".into());
    }
    let p = &scenario.payload;
    let total = p.mass + p.point_masses.iter().map(|m| m.mass).sum::<f64>();
    let centre = p.point_masses.iter().map(|m| Vec2::new(m.position[0], m.position[1]) * m.mass).sum::<Vec2>() / total;
    let body_disk = MeanDisk { centre: Vec2::zeros(), radius, what: "body CoM" };
    let total_disk = MeanDisk { centre, radius: radius * p.mass / total, what: "total CoM" };
    let grid_tier = scenario.floor.tier == FrictionTier::Grid;
    // Every maximum-entropy solve of Body::new.
    let mut fields: Vec<SampledField<'_>> = vec![SampledField {
        cells: &grids.integration,
        prepared: &grids.integration_max_entropy,
        means: body_disk,
        name: "the density on the integration grid (floor.integration_cells)",
    }];
    match &scenario.floor.support {
        SupportSpec::MaxEntropy => {
            if !p.point_masses.is_empty() {
                fields.push(SampledField {
                    cells: &grids.integration,
                    prepared: &grids.integration_max_entropy,
                    means: total_disk,
                    name: "the pressure on the integration grid (floor.integration_cells)",
                });
            }
            if grid_tier {
                fields.push(SampledField {
                    cells: &grids.support,
                    prepared: &grids.support_max_entropy,
                    means: total_disk,
                    name: "the grid tier's pressure (floor.grid_cells)",
                });
            }
        }
        SupportSpec::PlateAndPointMasses if grid_tier => {
            fields.push(SampledField {
                cells: &grids.support,
                prepared: &grids.support_max_entropy,
                means: body_disk,
                name: "the grid tier's density (floor.grid_cells)",
            });
        }
        SupportSpec::PlateAndPointMasses => {}
        SupportSpec::Points { .. } => {
            let margin = hull_margin(&grids.feet, centre).unwrap_or(f64::NEG_INFINITY);
            if margin <= total_disk.radius {
                return fail(format!(
                    "the sampled CoMs must all lie strictly inside the convex hull of floor.support.points (or the payload tips): the total CoM reaches {} m from {:?}, the hull's edge is {margin} m away",
                    total_disk.radius, [centre.x, centre.y]
                ));
            }
        }
    }
    // The largest radius every field allows (each disk's radius scales with the radius).
    let mut largest = f64::INFINITY;
    let mut binding = "";
    for field in &fields {
        let centres: Vec<Vec2> = field.cells.iter().map(|c| c.center).collect();
        let margin = hull_margin(&centres, field.means.centre).unwrap_or(f64::NEG_INFINITY);
        let allowed = margin * radius / field.means.radius.max(f64::MIN_POSITIVE);
        if allowed < largest {
            (largest, binding) = (allowed, field.name);
        }
    }
    if radius >= largest {
        return fail(format!(
            "the CoMs it draws reach past the region where {binding} is defined (the convex hull of its cells' centres); the largest radius that stays inside is {:.6} m",
            largest.max(0.0)
        ));
    }
    for field in fields {
        let MeanDisk { centre: at, radius: r, what } = field.means;
        for k in 0..SAMPLING_RING_POINTS {
            let a = std::f64::consts::TAU * k as f64 / SAMPLING_RING_POINTS as f64;
            let mean = at + Vec2::new(r * a.cos(), r * a.sin());
            if field.prepared.weights(mean).is_err() {
                return fail(format!(
                    "{} cannot be solved for a {what} of [{}, {}] that the disk can draw; use a smaller radius",
                    field.name, mean.x, mean.y
                ));
            }
        }
    }
    Ok(())
}

impl Model {
    /// Validates `scenario` and derives its model; the error names the first bad field.
    pub fn new(scenario: Scenario) -> Result<Model, ConfigError> {
        scenario.validate_values()?;
        let shape = scenario.build_shape()?;
        let grids = Grids::new(&scenario, &shape)?;
        let mut attachments = Vec::with_capacity(scenario.attachments_deg.len());
        for (i, deg) in scenario.attachments_deg.iter().enumerate() {
            let angle = deg.to_radians();
            let (point, inward_normal) = shape.boundary_point(angle).ok_or_else(|| {
                ConfigError::invalid(
                    format!("attachments_deg[{i}]"),
                    deg,
                    "no boundary point of the shape lies in that direction",
                )
            })?;
            attachments.push(Attachment { angle, point, inward_normal });
        }
        let com = Vec2::new(scenario.payload.com[0], scenario.payload.com[1]);
        let nominal_body = Body::new(&scenario, &shape, &grids, com, "payload.com")?;
        if let Some(s) = &scenario.task.com_sampling {
            check_com_sampling(&scenario, &shape, &grids, s.radius)?;
        }
        let substeps = (scenario.timing.dt_control / scenario.timing.dt_physics).round() as usize;
        let force_limit = scenario.pusher.max_force.min(traction_limit(
            scenario.pusher.robot_mass,
            scenario.pusher.wheel_mu,
            scenario.floor.gravity,
        ));
        let diameter = shape.diameter();
        Ok(Model { scenario, shape, grids, attachments, substeps, force_limit, diameter, nominal_body })
    }

    /// Validates and builds from JSON text.
    pub fn from_json(text: &str) -> Result<Model, ConfigError> {
        Model::new(Scenario::from_json(text)?)
    }

    /// The body's physics for a body CoM `com` (payload frame, from the centroid).
    pub fn body(&self, com: Vec2, field: &str) -> Result<Body, ConfigError> {
        if com == Vec2::new(self.scenario.payload.com[0], self.scenario.payload.com[1]) {
            return Ok(self.nominal_body.clone());
        }
        Body::new(&self.scenario, &self.shape, &self.grids, com, field)
    }

    /// Bound on observation entry 0 \[rad\]: `task.rotation_observation_limit`, or by default a
    /// turn rate of 2π rad/s (the rate entry's own bound) sustained over a whole phase, a
    /// rotation no push reaches (finite, so that spaces stay finite for Gymnasium's checker).
    pub fn rotation_observation_limit(&self) -> f64 {
        let task = &self.scenario.task;
        task.rotation_observation_limit.unwrap_or(std::f64::consts::TAU * task.phase_time_limit)
    }

    /// Physics step \[s\].
    pub fn dt_physics(&self) -> f64 {
        self.scenario.timing.dt_control / self.substeps as f64
    }
}

/// The scenario and the reset CoM that realise the true (composite) CoM `com` [m, payload
/// frame, from the centroid], as the study's experiment did: without point masses, `scenario`
/// itself with the body's CoM `com` given at reset; with them, the first point mass moved to
/// where Eq. 1 puts the composite CoM at `com` ([`first_point_mass_for_com`], the body's own
/// CoM at `payload.com`), per-episode CoM sampling off, and no reset CoM. The result is not
/// validated: [`Model::new`] does that (a weight placed outside the shape names its field).
pub fn scenario_for_com(scenario: &Scenario, com: Vec2) -> (Scenario, Option<Vec2>) {
    let payload = &scenario.payload;
    let body_com = Vec2::new(payload.com[0], payload.com[1]);
    match first_point_mass_for_com(payload, body_com, com) {
        None => (scenario.clone(), Some(com)),
        Some(at) => {
            let mut moved = scenario.clone();
            moved.payload.point_masses[0].position = [at.x, at.y];
            moved.task.com_sampling = None;
            (moved, None)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn traction_limit_is_weight_times_mu() {
        assert!((traction_limit(2.0, 0.5, 9.81) - 9.81).abs() < 1e-12);
        assert_eq!(traction_limit(-1.0, 0.5, 9.81), 0.0);
        assert_eq!(traction_limit(f64::NAN, 0.5, 9.81), 0.0);
    }
}
