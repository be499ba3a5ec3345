//! Where the payload's frame origin (its centroid) stands in the world.

use serde::{Deserialize, Serialize};

/// Pose of the payload's frame origin (its centroid) in the world frame: what motion capture
/// measures and where the floor's μ map is read. Default: the origin with yaw 0.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct CentroidPose {
    /// World x of the centroid \[m\].
    pub x: f64,
    /// World y of the centroid \[m\].
    pub y: f64,
    /// Heading \[rad\], unwrapped (followed continuously, so a rotation is a difference of yaws).
    pub yaw: f64,
}
