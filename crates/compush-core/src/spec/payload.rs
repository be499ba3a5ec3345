//! `payload`: the pushed body's shape, mass, CoM and point masses, and their checks.

use serde::{Deserialize, Serialize};

use super::check::{finite_pair, non_negative, positive};
use super::error::ConfigError;
use crate::geometry::{GeometryError, Shape, Vec2};

/// The contact face's shape, in metres.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum ShapeSpec {
    /// A disk of the given radius \[m\].
    Disk {
        /// Radius \[m\]. The study's payload: 0.086 (172 mm diameter, 1/4 in acrylic).
        radius: f64,
    },
    /// An axis-aligned rectangle centred on the payload frame's origin.
    Rectangle {
        /// Extent along the payload's x axis \[m\].
        width: f64,
        /// Extent along the payload's y axis \[m\].
        height: f64,
    },
    /// Any simple polygon (convex or not), vertices in either winding \[m\]. The vertices are
    /// recentred on their area centroid, which becomes the payload frame's origin.
    Polygon {
        /// Vertices `[x, y]` \[m\], at least three, no self-intersection.
        vertices: Vec<[f64; 2]>,
    },
}

impl Default for ShapeSpec {
    fn default() -> Self {
        ShapeSpec::Disk { radius: 0.086 }
    }
}

/// A point mass placed on the payload (the study's experiment: a 100 g weight on the disk).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PointMassSpec {
    /// Mass \[kg\], > 0.
    pub mass: f64,
    /// Position from the centroid, payload frame \[m\]; must lie inside the shape.
    pub position: [f64; 2],
    /// Radius of the weight's round footprint \[m\], for its own inertia (½·m·r², a solid
    /// cylinder). Default 0 (a point).
    #[serde(default)]
    pub radius: f64,
}

/// The pushed body: shape and mass distribution.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PayloadSpec {
    /// Contact-face shape. Default: disk of radius 0.086 m.
    pub shape: ShapeSpec,
    /// Mass of the body itself, without `point_masses` \[kg\], > 0. Default 0.180 (the study's
    /// simulation); its experiment's disk was 0.165.
    pub mass: f64,
    /// Centre of mass of the body itself (without `point_masses`), from the centroid, payload
    /// frame \[m\]; must be strictly inside the shape. Default `[0, 0]` (uniform plate). An
    /// offset CoM is realised by the maximum-entropy areal density with that mean
    /// (`geometry::max_entropy_weights`), from which `Body::new` (`friction/body.rs`) integrates the
    /// mass properties, inertia included.
    pub com: [f64; 2],
    /// Extra point masses; the total CoM then follows Eq. 1 of the study,
    /// `(m1·p1 + m2·p2) / (m1 + m2)`. Default none.
    pub point_masses: Vec<PointMassSpec>,
}

impl Default for PayloadSpec {
    fn default() -> Self {
        PayloadSpec { shape: ShapeSpec::default(), mass: 0.180, com: [0.0, 0.0], point_masses: Vec::new() }
    }
}

impl PayloadSpec {
    /// Checks the payload's own values, naming them `payload.…`; the shape is checked when
    /// it is built ([`ShapeSpec::build`]).
    pub(crate) fn validate(&self) -> Result<(), ConfigError> {
        positive("payload.mass", self.mass, "kg")?;
        finite_pair("payload.com", self.com)?;
        for (i, pm) in self.point_masses.iter().enumerate() {
            positive(&format!("payload.point_masses[{i}].mass"), pm.mass, "kg")?;
            finite_pair(&format!("payload.point_masses[{i}].position"), pm.position)?;
            non_negative(&format!("payload.point_masses[{i}].radius"), pm.radius, "m")?;
        }
        Ok(())
    }
}

impl ShapeSpec {
    /// The shape as geometry, or the error naming `payload.shape`.
    pub fn build(&self) -> Result<Shape, ConfigError> {
        let shape_err = |e: GeometryError| ConfigError::invalid("payload.shape", self.label(), e.to_string());
        match self {
            ShapeSpec::Disk { radius } => {
                positive("payload.shape.radius", *radius, "m")?;
                Shape::disk(*radius).map_err(shape_err)
            }
            ShapeSpec::Rectangle { width, height } => {
                positive("payload.shape.width", *width, "m")?;
                positive("payload.shape.height", *height, "m")?;
                Shape::rectangle(*width, *height).map_err(shape_err)
            }
            ShapeSpec::Polygon { vertices } => {
                Shape::polygon(vertices.iter().map(|v| Vec2::new(v[0], v[1])).collect()).map_err(shape_err)
            }
        }
    }

    /// A short description for error messages: `disk(radius=0.086)`.
    fn label(&self) -> String {
        match self {
            ShapeSpec::Disk { radius } => format!("disk(radius={radius})"),
            ShapeSpec::Rectangle { width, height } => format!("rectangle({width} x {height})"),
            ShapeSpec::Polygon { vertices } => format!("polygon({} vertices)", vertices.len()),
        }
    }
}
