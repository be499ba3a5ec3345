//! Planar shapes of the payload's contact face: polygons, their moments and boundary queries.
//!
//! Units are SI throughout: lengths in metres, areas in m², second moments of
//! area in m⁴, angles in radians.

use std::f64::consts::PI;
use std::fmt;

use serde::{Deserialize, Serialize};

/// A point or displacement in the plane \[m\].
pub type Vec2 = nalgebra::Vector2<f64>;

/// Polygons with |signed area| below this are rejected as degenerate \[m²\].
const MIN_AREA: f64 = 1e-12;

/// Points closer than this to a boundary do not count as strictly inside \[m\].
const BOUNDARY_TOL: f64 = 1e-12;

/// Number of sides of the polygon that stands in for a disk when clipping.
const DISK_OUTLINE_SIDES: usize = 256;

/// Clipped grid pieces smaller than this fraction of a full square are dropped.
pub(super) const MIN_PIECE_FRACTION: f64 = 1e-9;

/// Why a polygon (or another shape parameter) was rejected.
#[derive(Debug, Clone, PartialEq)]
pub enum GeometryError {
    /// Fewer than three vertices were given; `count` is how many there were.
    TooFewVertices {
        /// Number of vertices supplied.
        count: usize,
    },
    /// More than [`MAX_POLYGON_VERTICES`] vertices were given.
    TooManyVertices {
        /// Number of vertices supplied.
        count: usize,
    },
    /// A vertex has a NaN or infinite coordinate.
    NonFiniteVertex {
        /// Position of the offending vertex in the input list.
        index: usize,
    },
    /// A vertex equals its (cyclic) predecessor.
    DuplicateVertex {
        /// Position of the vertex that repeats its predecessor (0 when the
        /// last vertex equals the first).
        index: usize,
    },
    /// The polygon's |area| is below 1e-12 m².
    ZeroArea,
    /// Two non-adjacent edges intersect or touch, or two adjacent edges fold
    /// back over each other. Edge `k` runs from vertex `k` to vertex `k+1`
    /// (cyclically), in input order.
    SelfIntersecting {
        /// Index of the first offending edge.
        edge_a: usize,
        /// Index of the second offending edge.
        edge_b: usize,
    },
    /// A radius or side length \[m\] is not a finite positive number.
    NonPositiveRadius {
        /// The rejected value \[m\].
        radius: f64,
    },
    /// The prescribed mean of a maximum-entropy distribution is not strictly
    /// inside the convex hull of the cell centres (or so close to its edge that
    /// the dual solver cannot converge).
    TargetOutsideHull,
}

impl fmt::Display for GeometryError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            GeometryError::TooFewVertices { count } => {
                write!(f, "polygon needs at least 3 vertices, got {count}")
            }
            GeometryError::TooManyVertices { count } => {
                write!(f, "polygon has {count} vertices, more than the {MAX_POLYGON_VERTICES} allowed")
            }
            GeometryError::NonFiniteVertex { index } => {
                write!(f, "polygon vertex {index} has a non-finite coordinate")
            }
            GeometryError::DuplicateVertex { index } => {
                write!(f, "polygon vertex {index} repeats the previous vertex")
            }
            GeometryError::ZeroArea => {
                write!(f, "polygon area is below {MIN_AREA:e} m^2")
            }
            GeometryError::SelfIntersecting { edge_a, edge_b } => {
                write!(f, "polygon is not simple: edges {edge_a} and {edge_b} intersect or overlap")
            }
            GeometryError::NonPositiveRadius { radius } => {
                write!(f, "size must be finite and positive, got {radius} m")
            }
            GeometryError::TargetOutsideHull => {
                write!(f, "maximum-entropy target is not strictly inside the convex hull of the cell centres")
            }
        }
    }
}

impl std::error::Error for GeometryError {}

/// 2-D cross product (z component of a × b) \[m² for two lengths\].
pub(super) fn cross(a: Vec2, b: Vec2) -> f64 {
    a.x * b.y - a.y * b.x
}

/// Area \[m²\], first moment \[m³\] and polar second moment \[m⁴\] of the closed
/// vertex loop, all taken about `origin`.
///
/// Green's theorem turns each area integral into a sum over edges; with
/// `c_i = x_i y_{i+1} - x_{i+1} y_i` (coordinates relative to `origin`):
/// * A = ½ Σ c_i (shoelace formula),
/// * ∫ r dA = ⅙ Σ c_i (p_i + p_{i+1}),
/// * ∫ |r|² dA = 1/12 Σ c_i (x_i² + x_i x_{i+1} + x_{i+1}² + y_i² + y_i y_{i+1} + y_{i+1}²).
///
/// Because these are boundary integrals, degenerate back-and-forth edges (as
/// Sutherland–Hodgman produces for non-convex input) cancel exactly.
pub(super) fn loop_moments(vertices: &[Vec2], origin: Vec2) -> (f64, Vec2, f64) {
    let n = vertices.len();
    let mut area2 = 0.0;
    let mut first6 = Vec2::zeros();
    let mut second12 = 0.0;
    for i in 0..n {
        let a = vertices[i] - origin;
        let b = vertices[(i + 1) % n] - origin;
        let c = cross(a, b);
        area2 += c;
        first6 += (a + b) * c;
        second12 += c * (a.x * a.x + a.x * b.x + b.x * b.x + a.y * a.y + a.y * b.y + b.y * b.y);
    }
    (area2 / 2.0, first6 / 6.0, second12 / 12.0)
}

/// Distance \[m\] from `p` to the segment `a`–`b`.
fn point_segment_distance(p: Vec2, a: Vec2, b: Vec2) -> f64 {
    let e = b - a;
    let len2 = e.norm_squared();
    let t = if len2 > 0.0 { ((p - a).dot(&e) / len2).clamp(0.0, 1.0) } else { 0.0 };
    (p - (a + e * t)).norm()
}

/// Whether the closed segments `p1`–`p2` and `q1`–`q2` share at least one
/// point (proper crossing, touching, or collinear overlap), by the standard
/// orientation test.
fn segments_touch(p1: Vec2, p2: Vec2, q1: Vec2, q2: Vec2) -> bool {
    let orient = |a: Vec2, b: Vec2, c: Vec2| cross(b - a, c - a);
    // `c` lies in the bounding box of `a`–`b`; only called when collinear.
    let on_segment = |a: Vec2, b: Vec2, c: Vec2| {
        c.x >= a.x.min(b.x) && c.x <= a.x.max(b.x) && c.y >= a.y.min(b.y) && c.y <= a.y.max(b.y)
    };
    let d1 = orient(q1, q2, p1);
    let d2 = orient(q1, q2, p2);
    let d3 = orient(p1, p2, q1);
    let d4 = orient(p1, p2, q2);
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0)) && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0)) {
        return true;
    }
    (d1 == 0.0 && on_segment(q1, q2, p1))
        || (d2 == 0.0 && on_segment(q1, q2, p2))
        || (d3 == 0.0 && on_segment(p1, p2, q1))
        || (d4 == 0.0 && on_segment(p1, p2, q2))
}

/// Raw serialised form of [`Polygon`], validated on deserialisation so that a
/// deserialised polygon upholds the same invariants as one from [`Polygon::new`].
#[derive(Deserialize)]
struct RawPolygon {
    vertices: Vec<Vec2>,
}

impl TryFrom<RawPolygon> for Polygon {
    type Error = GeometryError;
    fn try_from(raw: RawPolygon) -> Result<Self, Self::Error> {
        Polygon::new(raw.vertices)
    }
}

/// Most vertices a polygon may have. A payload outline needs tens (the disk is integrated as a
/// 256-gon); the cap keeps validation and every per-vertex loop bounded (simplicity is checked
/// by a sort-and-sweep whose worst case is quadratic in the vertices whose x-ranges overlap).
pub const MAX_POLYGON_VERTICES: usize = 4096;

/// A simple polygon stored counter-clockwise; vertices in metres.
///
/// Invariants (enforced by [`Polygon::new`] and on deserialisation): at least
/// three finite vertices, no vertex equal to its cyclic predecessor, no
/// self-intersection, area ≥ 1e-12 m², counter-clockwise order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "RawPolygon")]
pub struct Polygon {
    vertices: Vec<Vec2>,
}

impl Polygon {
    /// Validates `vertices` \[m\] as a simple polygon and stores it
    /// counter-clockwise (a clockwise input is reversed, keeping its first
    /// vertex first).
    ///
    /// Checks, in order: count ≥ 3, finite coordinates, no vertex equal to its
    /// cyclic predecessor, no self-intersection, |area| ≥ 1e-12 m². Simplicity
    /// is checked before the area so that a symmetric bowtie, whose signed
    /// lobes cancel to zero area, is reported as `SelfIntersecting`; likewise
    /// an all-collinear vertex list folds back on itself and is reported as
    /// `SelfIntersecting`. Error indices refer to the input order. At most
    /// [`MAX_POLYGON_VERTICES`] vertices. The simplicity test sorts the edges
    /// by their left end and sweeps, testing only pairs whose x-ranges overlap:
    /// O(n log n + k) for k such pairs (a few per edge on payload outlines).
    pub fn new(vertices: Vec<Vec2>) -> Result<Polygon, GeometryError> {
        let n = vertices.len();
        if n < 3 {
            return Err(GeometryError::TooFewVertices { count: n });
        }
        if n > MAX_POLYGON_VERTICES {
            return Err(GeometryError::TooManyVertices { count: n });
        }
        if let Some(index) = vertices.iter().position(|v| !(v.x.is_finite() && v.y.is_finite())) {
            return Err(GeometryError::NonFiniteVertex { index });
        }
        if let Some(index) = (0..n).find(|&i| vertices[i] == vertices[(i + n - 1) % n]) {
            return Err(GeometryError::DuplicateVertex { index });
        }
        Self::check_simple(&vertices)?;
        let (area, _, _) = loop_moments(&vertices, vertices[0]);
        if area.abs() < MIN_AREA {
            return Err(GeometryError::ZeroArea);
        }
        let mut vertices = vertices;
        if area < 0.0 {
            vertices[1..].reverse();
        }
        Ok(Polygon { vertices })
    }

    /// Rejects non-adjacent edges that share a point and adjacent edges that
    /// fold back collinearly onto each other.
    fn check_simple(v: &[Vec2]) -> Result<(), GeometryError> {
        let n = v.len();
        let edge = |k: usize| (v[k], v[(k + 1) % n]);
        // Adjacent edges k and k+1 share vertex k+1; they overlap iff the
        // turn there is a full reversal (collinear, opposite directions). A
        // relative tolerance absorbs rounding in the cross product.
        for k in 0..n {
            let (a, b) = edge(k);
            let c = v[(k + 2) % n];
            let u = b - a;
            let w = c - b;
            if cross(u, w).abs() <= 1e-12 * u.norm() * w.norm() && u.dot(&w) < 0.0 {
                let (lo, hi) = (k, (k + 1) % n);
                return Err(GeometryError::SelfIntersecting { edge_a: lo.min(hi), edge_b: lo.max(hi) });
            }
        }
        // Sort-and-sweep: edges in order of their left end; an edge is tested against the
        // active edges whose right end lies at or beyond its left end. Every touching pair
        // overlaps in x, so every one is found; the first in input order is reported.
        let span = |k: usize| {
            let (a, b) = edge(k);
            (a.x.min(b.x), a.x.max(b.x))
        };
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by(|&a, &b| span(a).0.total_cmp(&span(b).0));
        let mut active: Vec<usize> = Vec::new();
        let mut first: Option<(usize, usize)> = None;
        for &k in &order {
            let (left, _) = span(k);
            active.retain(|&a| span(a).1 >= left);
            for &a in &active {
                let (i, j) = (a.min(k), a.max(k));
                // Adjacent edges share a vertex (edges 0 and n-1 through vertex 0).
                if j == i + 1 || (i == 0 && j == n - 1) {
                    continue;
                }
                let (p1, p2) = edge(i);
                let (q1, q2) = edge(j);
                if segments_touch(p1, p2, q1, q2) && first.is_none_or(|f| (i, j) < f) {
                    first = Some((i, j));
                }
            }
            active.push(k);
        }
        if let Some((edge_a, edge_b)) = first {
            return Err(GeometryError::SelfIntersecting { edge_a, edge_b });
        }
        Ok(())
    }

    /// The vertices in counter-clockwise order \[m\].
    pub fn vertices(&self) -> &[Vec2] {
        &self.vertices
    }

    /// Area \[m²\], positive (shoelace formula, computed about the first vertex
    /// to limit cancellation for polygons far from the origin).
    pub fn area(&self) -> f64 {
        loop_moments(&self.vertices, self.vertices[0]).0
    }

    /// Area centroid \[m\]: C = (1/6A) Σ c_i (p_i + p_{i+1}) (Green's theorem).
    pub fn centroid(&self) -> Vec2 {
        let o = self.vertices[0];
        let (a, first, _) = loop_moments(&self.vertices, o);
        o + first / a
    }

    /// Polar second moment of area about `p` \[m⁴\]: ∫ |r − p|² dA, from the
    /// exact polygon formula
    /// J = 1/12 Σ c_i (x_i² + x_i x_{i+1} + x_{i+1}² + y_i² + y_i y_{i+1} + y_{i+1}²)
    /// with coordinates taken relative to `p`.
    pub fn polar_second_moment_about(&self, p: Vec2) -> f64 {
        loop_moments(&self.vertices, p).2
    }

    /// Whether `p` \[m\] lies strictly inside: inside by the even–odd crossing
    /// rule and more than 1e-12 m from every edge.
    pub fn contains(&self, p: Vec2) -> bool {
        let n = self.vertices.len();
        let mut inside = false;
        for i in 0..n {
            let a = self.vertices[i];
            let b = self.vertices[(i + 1) % n];
            // Half-open rule on y so a ray through a vertex counts once.
            if (a.y > p.y) != (b.y > p.y) {
                let x_cross = a.x + (p.y - a.y) * (b.x - a.x) / (b.y - a.y);
                if p.x < x_cross {
                    inside = !inside;
                }
            }
        }
        inside && self.distance_to_boundary(p) > BOUNDARY_TOL
    }

    /// Unsigned distance \[m\] from `p` to the nearest point of the boundary
    /// (inside or outside alike).
    pub fn distance_to_boundary(&self, p: Vec2) -> f64 {
        let n = self.vertices.len();
        (0..n)
            .map(|i| point_segment_distance(p, self.vertices[i], self.vertices[(i + 1) % n]))
            .fold(f64::INFINITY, f64::min)
    }

    /// Largest distance between two vertices \[m\] (equals the polygon's
    /// diameter, since the farthest pair of points of a polygon are vertices).
    pub fn diameter(&self) -> f64 {
        let v = &self.vertices;
        let mut best: f64 = 0.0;
        for i in 0..v.len() {
            for j in (i + 1)..v.len() {
                best = best.max((v[i] - v[j]).norm());
            }
        }
        best
    }

    /// A copy moved by `d` \[m\].
    pub fn translated(&self, d: Vec2) -> Polygon {
        Polygon { vertices: self.vertices.iter().map(|v| v + d).collect() }
    }

    /// Axis-aligned bounding box as (min corner, max corner) \[m\].
    pub fn bounding_box(&self) -> (Vec2, Vec2) {
        let mut lo = Vec2::repeat(f64::INFINITY);
        let mut hi = Vec2::repeat(f64::NEG_INFINITY);
        for v in &self.vertices {
            lo = lo.inf(v);
            hi = hi.sup(v);
        }
        (lo, hi)
    }

    /// Unit inward normal of edge `k` (from vertex k to k+1): the left normal,
    /// since the polygon is counter-clockwise.
    fn inward_normal(&self, k: usize) -> Vec2 {
        let n = self.vertices.len();
        let e = self.vertices[(k + 1) % n] - self.vertices[k];
        Vec2::new(-e.y, e.x) / e.norm()
    }

    /// Farthest intersection of the ray from `origin` along unit `dir` with
    /// the boundary, and the inward normal there (at a vertex, the normalised
    /// sum of both edges' inward normals).
    fn farthest_ray_hit(&self, origin: Vec2, dir: Vec2) -> Option<(Vec2, Vec2)> {
        // Tolerance on the edge parameter for treating a hit as a vertex hit;
        // it absorbs rounding in the ray direction (cos/sin of the angle).
        const VERTEX_TOL: f64 = 1e-9;
        let n = self.vertices.len();
        let mut best: Option<(f64, usize, f64)> = None; // (t, edge, s)
        for k in 0..n {
            let a = self.vertices[k] - origin;
            let e = self.vertices[(k + 1) % n] - self.vertices[k];
            let denom = cross(dir, e);
            // A ray parallel to an edge meets it only at its end vertices,
            // which the neighbouring edges report.
            if denom.abs() <= 1e-15 * e.norm() {
                continue;
            }
            // Solve t·dir = a + s·e.
            let t = cross(a, e) / denom;
            let s = cross(a, dir) / denom;
            let on_edge = (-VERTEX_TOL..=1.0 + VERTEX_TOL).contains(&s);
            if t >= 0.0 && on_edge && best.is_none_or(|(bt, _, _)| t > bt) {
                best = Some((t, k, s));
            }
        }
        let (t, k, s) = best?;
        let vertex = if s <= VERTEX_TOL {
            Some(k)
        } else if s >= 1.0 - VERTEX_TOL {
            Some((k + 1) % n)
        } else {
            None
        };
        match vertex {
            Some(v) => {
                let normal = self.inward_normal((v + n - 1) % n) + self.inward_normal(v);
                Some((self.vertices[v], normal.normalize()))
            }
            None => Some((origin + dir * t, self.inward_normal(k))),
        }
    }
}

/// The payload's contact face in its own frame, whose origin is the face's
/// centroid. Lengths in metres.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Shape {
    /// A disk of the given radius \[m\] centred on the origin.
    Disk {
        /// Radius \[m\].
        radius: f64,
    },
    /// A simple polygon \[m\]; [`Shape::polygon`] places its centroid at the origin.
    Polygon(Polygon),
}

impl Shape {
    /// A disk of radius `radius` \[m\]; the radius must be finite and positive.
    pub fn disk(radius: f64) -> Result<Shape, GeometryError> {
        if !(radius.is_finite() && radius > 0.0) {
            return Err(GeometryError::NonPositiveRadius { radius });
        }
        Ok(Shape::Disk { radius })
    }

    /// A `width` × `height` \[m\] rectangle centred on the origin, sides along
    /// the axes. A non-finite or non-positive side is reported as
    /// `NonPositiveRadius` carrying that side length.
    pub fn rectangle(width: f64, height: f64) -> Result<Shape, GeometryError> {
        for side in [width, height] {
            if !(side.is_finite() && side > 0.0) {
                return Err(GeometryError::NonPositiveRadius { radius: side });
            }
        }
        let (hw, hh) = (width / 2.0, height / 2.0);
        Polygon::new(vec![Vec2::new(-hw, -hh), Vec2::new(hw, -hh), Vec2::new(hw, hh), Vec2::new(-hw, hh)])
            .map(Shape::Polygon)
    }

    /// A polygon face from `vertices` \[m\], validated as in [`Polygon::new`]
    /// and translated so that its centroid is the origin.
    pub fn polygon(vertices: Vec<Vec2>) -> Result<Shape, GeometryError> {
        let p = Polygon::new(vertices)?;
        let c = p.centroid();
        Ok(Shape::Polygon(p.translated(-c)))
    }

    /// Exact area \[m²\] (π r² for a disk).
    pub fn area(&self) -> f64 {
        match self {
            Shape::Disk { radius } => PI * radius * radius,
            Shape::Polygon(p) => p.area(),
        }
    }

    /// Diameter \[m\]: 2r for a disk, largest vertex distance for a polygon.
    pub fn diameter(&self) -> f64 {
        match self {
            Shape::Disk { radius } => 2.0 * radius,
            Shape::Polygon(p) => p.diameter(),
        }
    }

    /// Whether `p` \[m\] is strictly inside (more than 1e-12 m from the boundary).
    pub fn contains(&self, p: Vec2) -> bool {
        match self {
            Shape::Disk { radius } => radius - p.norm() > BOUNDARY_TOL,
            Shape::Polygon(poly) => poly.contains(p),
        }
    }

    /// Unsigned distance \[m\] from `p` to the boundary.
    pub fn distance_to_boundary(&self, p: Vec2) -> f64 {
        match self {
            Shape::Disk { radius } => (radius - p.norm()).abs(),
            Shape::Polygon(poly) => poly.distance_to_boundary(p),
        }
    }

    /// Outline used for clipping \[m\]. A polygon is returned as is. The disk
    /// becomes a regular 256-gon (first vertex on +x) whose circumradius R is
    /// scaled so that its AREA equals π r² exactly: the n-gon's area is
    /// (n/2) R² sin(2π/n), so R = r √(2π / (n sin(2π/n))). With that choice the
    /// support grid's total area — and hence the mass it carries — matches
    /// the disk's. (As a bonus the polar moment then differs from π r⁴/2 only
    /// at O((2π/n)⁴), since the O((2π/n)²) terms cancel.)
    pub fn outline(&self) -> Polygon {
        match self {
            Shape::Disk { radius } => {
                let n = DISK_OUTLINE_SIDES;
                let theta = 2.0 * PI / n as f64;
                let big_r = radius * (2.0 * PI / (n as f64 * theta.sin())).sqrt();
                let vertices = (0..n)
                    .map(|k| {
                        let a = theta * k as f64;
                        Vec2::new(big_r * a.cos(), big_r * a.sin())
                    })
                    .collect();
                // A regular polygon with positive radius is simple and CCW, so
                // the O(n²) validation is skipped.
                Polygon { vertices }
            }
            Shape::Polygon(p) => p.clone(),
        }
    }

    /// Attachment point \[m\] on the boundary at polar angle `angle` \[rad\] from
    /// +x, measured at the origin (the centroid), and the unit INWARD normal
    /// there.
    ///
    /// Disk: exactly r(cos a, sin a) with normal −(cos a, sin a). Polygon: the
    /// FARTHEST intersection of the ray from the origin with the boundary (the
    /// outer edge a robot can reach), with the inward normal of the edge hit;
    /// at a vertex (edge parameter within 1e-9 of an end) the normalised sum
    /// of the two edges' inward normals. Returns `None` only if the ray hits
    /// nothing (possible when the centroid lies outside a non-convex polygon),
    /// or if `angle` is not finite.
    pub fn boundary_point(&self, angle: f64) -> Option<(Vec2, Vec2)> {
        if !angle.is_finite() {
            return None;
        }
        let dir = Vec2::new(angle.cos(), angle.sin());
        match self {
            Shape::Disk { radius } => Some((dir * *radius, -dir)),
            Shape::Polygon(p) => p.farthest_ray_hit(Vec2::zeros(), dir),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(x: f64, y: f64) -> Vec2 {
        Vec2::new(x, y)
    }

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol
    }

    fn unit_square() -> Vec<Vec2> {
        vec![v(0.0, 0.0), v(1.0, 0.0), v(1.0, 1.0), v(0.0, 1.0)]
    }

    /// 2 × 2 L: the unit square at the top right is missing.
    fn l_shape() -> Vec<Vec2> {
        vec![v(0.0, 0.0), v(2.0, 0.0), v(2.0, 1.0), v(1.0, 1.0), v(1.0, 2.0), v(0.0, 2.0)]
    }

    /// Thin-armed L whose centroid (9.5/7, 9.5/7) lies outside it, in the notch.
    fn long_l() -> Vec<Vec2> {
        vec![v(0.0, 0.0), v(4.0, 0.0), v(4.0, 1.0), v(1.0, 1.0), v(1.0, 4.0), v(0.0, 4.0)]
    }

    #[test]
    fn unit_square_moments() {
        let p = Polygon::new(unit_square()).unwrap();
        assert!(close(p.area(), 1.0, 1e-15));
        assert!((p.centroid() - v(0.5, 0.5)).norm() < 1e-15);
        // About the centroid: m (w² + h²)/12 = 1/6; about a corner add |c|² A = 1/2.
        assert!(close(p.polar_second_moment_about(v(0.5, 0.5)), 1.0 / 6.0, 1e-15));
        assert!(close(p.polar_second_moment_about(v(0.0, 0.0)), 2.0 / 3.0, 1e-15));
        assert!(close(p.diameter(), 2f64.sqrt(), 1e-15));
        assert_eq!(p.bounding_box(), (v(0.0, 0.0), v(1.0, 1.0)));
        assert!(close(p.distance_to_boundary(v(0.5, 0.5)), 0.5, 1e-15));
        assert!(close(p.distance_to_boundary(v(2.0, 0.5)), 1.0, 1e-15));
    }

    #[test]
    fn rectangle_moments() {
        let (w, h) = (3.0, 2.0);
        let s = Shape::rectangle(w, h).unwrap();
        let Shape::Polygon(p) = &s else { panic!("rectangle should be a polygon") };
        assert!(close(s.area(), w * h, 1e-14));
        assert!(p.centroid().norm() < 1e-15);
        let j = p.polar_second_moment_about(Vec2::zeros());
        assert!(close(j, w * h * (w * w + h * h) / 12.0, 1e-13));
        // Moved off the origin the moment about the new centroid is unchanged.
        let q = p.translated(v(10.0, -7.0));
        assert!(close(q.polar_second_moment_about(q.centroid()), 6.5, 1e-10));
        assert!(close(s.diameter(), 13f64.sqrt(), 1e-15));
        assert_eq!(Shape::rectangle(0.0, 1.0), Err(GeometryError::NonPositiveRadius { radius: 0.0 }));
    }

    #[test]
    fn triangle_moments() {
        let p = Polygon::new(vec![v(0.0, 0.0), v(4.0, 0.0), v(0.0, 3.0)]).unwrap();
        assert!(close(p.area(), 6.0, 1e-14));
        assert!((p.centroid() - v(4.0 / 3.0, 1.0)).norm() < 1e-15);
        // Polar moment about the centroid: A (a² + b² + c²) / 36 = 6·50/36.
        assert!(close(p.polar_second_moment_about(p.centroid()), 25.0 / 3.0, 1e-13));
    }

    #[test]
    fn clockwise_input_is_reordered() {
        let mut cw = unit_square();
        cw.reverse(); // (0,1), (1,1), (1,0), (0,0)
        let p = Polygon::new(cw.clone()).unwrap();
        assert!(close(p.area(), 1.0, 1e-15));
        let (signed, _, _) = loop_moments(p.vertices(), Vec2::zeros());
        assert!(signed > 0.0);
        assert_eq!(p.vertices()[0], cw[0]);
        assert_eq!(p.vertices(), &[v(0.0, 1.0), v(0.0, 0.0), v(1.0, 0.0), v(1.0, 1.0)]);
    }

    /// The O(n²) test the sweep replaced: every non-adjacent pair, first in input order.
    fn brute_force_first_touching_pair(v: &[Vec2]) -> Option<(usize, usize)> {
        let n = v.len();
        let edge = |k: usize| (v[k], v[(k + 1) % n]);
        for i in 0..n {
            for j in (i + 2)..n {
                if i == 0 && j == n - 1 {
                    continue;
                }
                let ((p1, p2), (q1, q2)) = (edge(i), edge(j));
                if segments_touch(p1, p2, q1, q2) {
                    return Some((i, j));
                }
            }
        }
        None
    }

    #[test]
    fn the_sweep_finds_the_same_first_crossing_as_the_pairwise_test() {
        use rand::{RngExt, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        for trial in 0..400 {
            let n = 3 + trial % 17;
            // Random points (often self-intersecting) and grid points (touching, collinear).
            let v: Vec<Vec2> = (0..n)
                .map(|_| {
                    if trial % 2 == 0 {
                        v(rng.random::<f64>(), rng.random::<f64>())
                    } else {
                        v(rng.random_range(0..4) as f64, rng.random_range(0..4) as f64)
                    }
                })
                .collect();
            if (0..n).any(|i| v[i] == v[(i + n - 1) % n]) {
                continue;
            }
            let sweep = match Polygon::check_simple(&v) {
                Err(GeometryError::SelfIntersecting { edge_a, edge_b }) => Some((edge_a, edge_b)),
                _ => None,
            };
            // The adjacent-fold check runs first in both; compare only the crossing search.
            let folded = matches!(sweep, Some((a, b)) if b == a + 1 || (a == 0 && b == n - 1));
            if !folded {
                assert_eq!(sweep, brute_force_first_touching_pair(&v), "trial {trial}: {v:?}");
            }
        }
    }

    #[test]
    fn vertex_count_is_capped_and_a_capped_circle_validates() {
        let circle = |n: usize| {
            (0..n).map(move |k| {
                let a = std::f64::consts::TAU * k as f64 / n as f64;
                v(0.1 * a.cos(), 0.1 * a.sin())
            })
        };
        assert!(Polygon::new(circle(MAX_POLYGON_VERTICES).collect()).is_ok());
        assert_eq!(
            Polygon::new(circle(MAX_POLYGON_VERTICES + 1).collect()),
            Err(GeometryError::TooManyVertices { count: MAX_POLYGON_VERTICES + 1 })
        );
    }

    #[test]
    fn invalid_polygons_are_rejected() {
        let bowtie = vec![v(0.0, 0.0), v(1.0, 1.0), v(1.0, 0.0), v(0.0, 1.0)];
        assert_eq!(Polygon::new(bowtie), Err(GeometryError::SelfIntersecting { edge_a: 0, edge_b: 2 }));
        let dup = vec![v(0.0, 0.0), v(1.0, 0.0), v(1.0, 0.0), v(0.0, 1.0)];
        assert_eq!(Polygon::new(dup), Err(GeometryError::DuplicateVertex { index: 2 }));
        let wrap_dup = vec![v(0.0, 0.0), v(1.0, 0.0), v(0.0, 1.0), v(0.0, 0.0)];
        assert_eq!(Polygon::new(wrap_dup), Err(GeometryError::DuplicateVertex { index: 0 }));
        assert_eq!(Polygon::new(vec![v(0.0, 0.0), v(1.0, 0.0)]), Err(GeometryError::TooFewVertices { count: 2 }));
        let nan = vec![v(0.0, 0.0), v(f64::NAN, 0.0), v(0.0, 1.0)];
        assert_eq!(Polygon::new(nan), Err(GeometryError::NonFiniteVertex { index: 1 }));
        let tiny = vec![v(0.0, 0.0), v(1e-7, 0.0), v(0.0, 1e-7)];
        assert_eq!(Polygon::new(tiny), Err(GeometryError::ZeroArea));
        // All collinear: folds back on itself.
        let flat = vec![v(0.0, 0.0), v(1.0, 0.0), v(2.0, 0.0)];
        assert!(matches!(Polygon::new(flat), Err(GeometryError::SelfIntersecting { .. })));
        // Two squares joined by a 1e-3 m wedge at (1, 1): simple, accepted.
        let near_pinch = vec![
            v(0.0, 0.0),
            v(1.0, 0.0),
            v(1.0, 1.0),
            v(2.0, 1.0),
            v(2.0, 2.0),
            v(1.0, 2.0),
            v(1.0, 1.0 + 1e-3),
            v(0.0, 1.0),
        ];
        assert!(Polygon::new(near_pinch).is_ok());
        // The same squares touching at the single point (1, 1): rejected.
        let pinch = vec![
            v(0.0, 0.0),
            v(1.0, 0.0),
            v(1.0, 1.0),
            v(2.0, 1.0),
            v(2.0, 2.0),
            v(1.0, 2.0),
            v(1.0, 1.0),
            v(0.0, 1.0),
        ];
        assert!(matches!(Polygon::new(pinch), Err(GeometryError::SelfIntersecting { .. })));
        assert_eq!(Shape::disk(-1.0), Err(GeometryError::NonPositiveRadius { radius: -1.0 }));
        assert!(Shape::disk(f64::NAN).is_err());
        let msg = GeometryError::NonPositiveRadius { radius: -2.5 }.to_string();
        assert!(msg.contains("-2.5"), "{msg}");
        let msg = GeometryError::TooFewVertices { count: 2 }.to_string();
        assert!(msg.contains('2'), "{msg}");
    }

    #[test]
    fn l_shape_area_centroid_contains() {
        let p = Polygon::new(l_shape()).unwrap();
        assert!(close(p.area(), 3.0, 1e-15));
        assert!((p.centroid() - v(5.0 / 6.0, 5.0 / 6.0)).norm() < 1e-15);
        // Three unit squares: 3·(1/6) + (0.5 + 2.5 + 2.5) about the origin.
        assert!(close(p.polar_second_moment_about(Vec2::zeros()), 6.0, 1e-14));
        assert!(!p.contains(v(1.5, 1.5)), "point in the notch");
        assert!(p.contains(v(0.5, 0.5)));
        assert!(p.contains(v(1.5, 0.5)));
        assert!(p.contains(v(0.5, 1.5)));
        assert!(!p.contains(v(1.0, 1.5)), "on the boundary");
        assert!(!p.contains(v(1.0, 0.0)), "on the boundary");
        assert!(!p.contains(v(3.0, 0.5)));
        assert!(close(p.distance_to_boundary(v(1.5, 1.5)), 0.5, 1e-15));
    }

    #[test]
    fn shape_polygon_is_recentred() {
        let s = Shape::polygon(l_shape()).unwrap();
        let Shape::Polygon(p) = &s else { panic!("expected polygon") };
        assert!(p.centroid().norm() < 1e-15);
        assert!(close(s.area(), 3.0, 1e-15));
        assert!((p.vertices()[0] - v(-5.0 / 6.0, -5.0 / 6.0)).norm() < 1e-15);
    }

    #[test]
    fn disk_outline_area_is_exact() {
        for r in [0.086, 1.0, 3.7] {
            let s = Shape::disk(r).unwrap();
            let o = s.outline();
            assert_eq!(o.vertices().len(), 256);
            let exact = PI * r * r;
            assert!(((o.area() - exact) / exact).abs() < 1e-12);
            assert!(o.centroid().norm() < 1e-15 * r.max(1.0) * 10.0);
            // The outline is a valid simple polygon.
            assert!(Polygon::new(o.vertices().to_vec()).is_ok());
        }
        let s = Shape::disk(0.5).unwrap();
        assert!(s.contains(v(0.49, 0.0)));
        assert!(!s.contains(v(0.5, 0.0)));
        assert!(close(s.distance_to_boundary(v(0.2, 0.0)), 0.3, 1e-15));
        assert!(close(s.diameter(), 1.0, 0.0));
    }

    #[test]
    fn disk_boundary_points() {
        let s = Shape::disk(0.086).unwrap();
        let (p, n) = s.boundary_point(0.0).unwrap();
        assert_eq!(p, v(0.086, 0.0));
        assert_eq!(n, v(-1.0, 0.0));
        let (p, n) = s.boundary_point(PI / 2.0).unwrap();
        assert!((p - v(0.0, 0.086)).norm() < 1e-17);
        assert!((n - v(0.0, -1.0)).norm() < 1e-16);
        assert!(s.boundary_point(f64::NAN).is_none());
    }

    #[test]
    fn square_boundary_points() {
        let w = 0.2;
        let s = Shape::rectangle(w, w).unwrap();
        let (p, n) = s.boundary_point(0.0).unwrap();
        assert!((p - v(w / 2.0, 0.0)).norm() < 1e-16);
        assert!((n - v(-1.0, 0.0)).norm() < 1e-16);
        let (p, n) = s.boundary_point(PI / 4.0).unwrap();
        assert_eq!(p, v(w / 2.0, w / 2.0), "vertex hit");
        let diag = -v(1.0, 1.0) / 2f64.sqrt();
        assert!((n - diag).norm() < 1e-15, "{n:?}");
        let (p, n) = s.boundary_point(PI).unwrap();
        assert!((p - v(-w / 2.0, 0.0)).norm() < 1e-16);
        assert!((n - v(1.0, 0.0)).norm() < 1e-16);
    }

    #[test]
    fn l_shape_boundary_points() {
        // Star-shaped from its centroid: ray along +x exits at x = 2.
        let s = Shape::polygon(l_shape()).unwrap();
        let (p, n) = s.boundary_point(0.0).unwrap();
        assert!((p - v(7.0 / 6.0, 0.0)).norm() < 1e-15);
        assert!((n - v(-1.0, 0.0)).norm() < 1e-15);

        // Centroid outside the shape: the ray along −x crosses the vertical
        // arm, entering at x = 1 and leaving at x = 0; the farthest is x = 0.
        let c = 9.5 / 7.0;
        let s = Shape::polygon(long_l()).unwrap();
        assert!(!s.contains(Vec2::zeros()));
        let (p, n) = s.boundary_point(PI).unwrap();
        assert!((p - v(-c, 0.0)).norm() < 1e-14, "{p:?}");
        assert!((n - v(1.0, 0.0)).norm() < 1e-15, "{n:?}");
        // Through the reflex vertex (1,1) to the outer corner (0,0).
        let (p, n) = s.boundary_point(5.0 * PI / 4.0).unwrap();
        assert!((p - v(-c, -c)).norm() < 1e-14, "{p:?}");
        assert!((n - v(1.0, 1.0) / 2f64.sqrt()).norm() < 1e-15, "{n:?}");
        // Into the notch: nothing to hit.
        assert!(s.boundary_point(0.0).is_none());
        assert!(s.boundary_point(PI / 4.0).is_none());
    }
    #[test]
    fn serde_round_trip_and_validation() {
        let s = Shape::polygon(l_shape()).unwrap();
        let json = serde_json::to_string(&s).unwrap();
        let back: Shape = serde_json::from_str(&json).unwrap();
        assert_eq!(back, s);
        let bad = r#"{"vertices":[[0,0],[1,1],[1,0],[0,1]]}"#;
        assert!(serde_json::from_str::<Polygon>(bad).is_err());
    }
}
