//! Whether the head camera can see a tag: the geometry of the release's training-time mask
//! (spec §2.5; paper appendix "Observation Mask Strategy"), also used by the simulated camera to
//! decide whether a frame can contain the tag at all.
//!
//! A tag is visible when all three hold:
//! * **facing**: `cos ∠(n, ĉ) > c_f`, where `n` is the tag's outward normal in the world and `ĉ`
//!   the unit vector from the tag centre (the mean of its corners) to the camera; the release
//!   draws `c_f ~ U(cos 70°, cos 50°)` (paper: 60° ± 10°);
//! * **in field of view**: for **every** corner in the optical frame, `z > 0.1` m,
//!   `|atan2(x, z)| < hfov/2` and `|atan2(y, z)| < vfov/2`;
//! * **in range**: the norm of the mean corner position in the optical frame is `< 2.5` m.
//!
//! Corners are given in the order of [`crate::tag::TagLayout::corners`] (counter-clockwise seen
//! from the front of the tag), so the outward normal is `(c₁ − c₀) × (c₃ − c₀)` normalised.

use crate::error::PerceptionError;
use crate::se3::Pose;
use nalgebra::{Point3, Vector3};

/// The thresholds of the visibility test.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VisibilityParams {
    /// Full horizontal field of view (radians).
    pub hfov: f32,
    /// Full vertical field of view (radians).
    pub vfov: f32,
    /// Facing threshold `c_f`: the cosine the viewing angle must exceed.
    pub facing_cos: f32,
    /// Minimum depth of every corner in the optical frame (metres; release 0.1).
    pub min_depth: f32,
    /// Maximum distance from the camera to the tag centre (metres; release 2.5).
    pub max_distance: f32,
}

impl VisibilityParams {
    /// The paper's nominal values: D455 86° × 57°, facing angle 60°, depth 0.1 m, range 2.5 m.
    pub fn paper() -> Self {
        Self {
            hfov: crate::camera::D455_HFOV_DEG.to_radians(),
            vfov: crate::camera::D455_VFOV_DEG.to_radians(),
            facing_cos: 60f32.to_radians().cos(),
            min_depth: 0.1,
            max_distance: 2.5,
        }
    }

    /// Rejects non-finite or out-of-range thresholds.
    pub fn validated(self) -> Result<Self, PerceptionError> {
        for (field, v) in [("visibility hfov", self.hfov), ("visibility vfov", self.vfov)] {
            if !(v.is_finite() && v > 0.0 && v < std::f32::consts::PI) {
                return Err(PerceptionError::InvalidParameter {
                    field,
                    value: format!("{v} rad"),
                    expected: "an angle in (0, π) radians",
                });
            }
        }
        if !(self.facing_cos.is_finite() && (-1.0..=1.0).contains(&self.facing_cos)) {
            return Err(PerceptionError::InvalidParameter {
                field: "visibility facing_cos",
                value: self.facing_cos.to_string(),
                expected: "a cosine in [−1, 1]",
            });
        }
        crate::error::require_positive("visibility min_depth", self.min_depth)?;
        crate::error::require_positive("visibility max_distance", self.max_distance)?;
        Ok(self)
    }
}

/// The outcome of each condition of the visibility test.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Visibility {
    /// The tag faces the camera closely enough.
    pub facing: bool,
    /// All corners are in front of the camera and inside both field-of-view angles.
    pub in_fov: bool,
    /// The tag centre is within range.
    pub in_range: bool,
}

impl Visibility {
    /// All three conditions hold.
    pub fn visible(&self) -> bool {
        self.facing && self.in_fov && self.in_range
    }
}

/// Evaluates the visibility test for a tag with world corners `corners` (order as in
/// [`crate::tag::TagLayout::corners`]) seen by a camera whose optical frame has world pose
/// `camera_in_world`. Pure function; nothing is validated here (call
/// [`VisibilityParams::validated`] once when the parameters come from a user).
pub fn tag_visibility(
    camera_in_world: &Pose,
    corners: &[Point3<f32>; 4],
    params: &VisibilityParams,
) -> Visibility {
    let centre = Point3::from(corners.iter().map(|c| c.coords).sum::<Vector3<f32>>() / 4.0);
    let normal = (corners[1] - corners[0]).cross(&(corners[3] - corners[0])).normalize();
    let to_camera = (camera_in_world.translation.vector - centre.coords).normalize();
    let facing = normal.dot(&to_camera) > params.facing_cos;

    let local = corners.map(|c| camera_in_world.inverse_transform_point(&c));
    let (half_h, half_v) = (0.5 * params.hfov, 0.5 * params.vfov);
    let in_fov = local
        .iter()
        .all(|p| p.z > params.min_depth && p.x.atan2(p.z).abs() < half_h && p.y.atan2(p.z).abs() < half_v);
    let mean = local.iter().map(|p| p.coords).sum::<Vector3<f32>>() / 4.0;
    let in_range = mean.norm() < params.max_distance;
    Visibility { facing, in_fov, in_range }
}
