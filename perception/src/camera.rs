//! The pinhole camera model, the optical-frame convention and the head-camera mount.
//!
//! **Optical frame** (ROS `*_optical_frame`, OpenCV, AprilTag): origin at the centre of
//! projection, **z forward** along the optical axis, **x right** and **y down** in the image.
//! Pixel `(u, v)` has `u` growing to the right and `v` downwards; `(0, 0)` is the top-left corner
//! of the top-left pixel, so pixel centres sit at half-integers.
//!
//! **Mount** (paper appendix "Deployment Details", spec §10): the D455 bracket is fixed to
//! `torso_link` at an offset `(0.08, 0.01, 0.40)` m with a pitch of ≈ 40° (nose down); the
//! release's `d455_link` uses `(0.081719, 0.009997, 0.400382)` m and 0.8604 rad (49.3°), followed by
//! the fixed rotation rpy `(−π/2, 0, −π/2)` that turns the link frame (x forward, z up) into the
//! optical frame.

use crate::error::{PerceptionError, require_positive};
use crate::se3::{Pose, pose_from};
use nalgebra::{Point2, Point3, UnitQuaternion, Vector3};

/// An ideal (distortion-free) pinhole camera in the optical-frame convention.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PinholeCamera {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Focal length along x (pixels).
    pub fx: f32,
    /// Focal length along y (pixels).
    pub fy: f32,
    /// Principal point x (pixels).
    pub cx: f32,
    /// Principal point y (pixels).
    pub cy: f32,
}

/// Horizontal field of view of the D455 (paper §IV-C), degrees.
pub const D455_HFOV_DEG: f32 = 86.0;
/// Vertical field of view of the D455 (paper §IV-C), degrees.
pub const D455_VFOV_DEG: f32 = 57.0;

impl PinholeCamera {
    /// Builds the camera whose full horizontal and vertical fields of view (radians) span the
    /// image exactly: `fx = (width / 2) / tan(hfov / 2)`, `fy = (height / 2) / tan(vfov / 2)`,
    /// principal point at the image centre. Pixels are square only when the FOV ratio matches the
    /// aspect ratio (for the D455 values at 640×480 they are not: fx ≈ 343.2, fy ≈ 442.2).
    pub fn from_fov(width: u32, height: u32, hfov: f32, vfov: f32) -> Result<Self, PerceptionError> {
        for (field, size) in [("camera width", width), ("camera height", height)] {
            if size == 0 {
                return Err(PerceptionError::InvalidParameter {
                    field,
                    value: size.to_string(),
                    expected: "at least 1 pixel",
                });
            }
        }
        for (field, fov) in [("horizontal FOV", hfov), ("vertical FOV", vfov)] {
            if !(fov.is_finite() && fov > 0.0 && fov < std::f32::consts::PI) {
                return Err(PerceptionError::InvalidParameter {
                    field,
                    value: format!("{fov} rad"),
                    expected: "an angle in (0, π) radians",
                });
            }
        }
        let (w, h) = (width as f32, height as f32);
        Ok(Self {
            width,
            height,
            fx: 0.5 * w / (0.5 * hfov).tan(),
            fy: 0.5 * h / (0.5 * vfov).tan(),
            cx: 0.5 * w,
            cy: 0.5 * h,
        })
    }

    /// The paper's D455: 640×480 with 86° × 57°.
    pub fn d455() -> Self {
        let camera = Self::from_fov(640, 480, D455_HFOV_DEG.to_radians(), D455_VFOV_DEG.to_radians());
        camera.expect("the D455 constants are a valid camera")
    }

    /// Checks the intrinsics of a hand-built camera (focal lengths positive, principal point
    /// finite, size non-zero).
    pub fn validated(self) -> Result<Self, PerceptionError> {
        require_positive("fx", self.fx)?;
        require_positive("fy", self.fy)?;
        if !(self.cx.is_finite() && self.cy.is_finite()) || self.width == 0 || self.height == 0 {
            return Err(PerceptionError::InvalidParameter {
                field: "camera intrinsics",
                value: format!("{self:?}"),
                expected: "a finite principal point and a non-empty image",
            });
        }
        Ok(self)
    }

    /// Full horizontal field of view (radians) spanned by the image width.
    pub fn hfov(&self) -> f32 {
        2.0 * (0.5 * self.width as f32 / self.fx).atan()
    }

    /// Full vertical field of view (radians) spanned by the image height.
    pub fn vfov(&self) -> f32 {
        2.0 * (0.5 * self.height as f32 / self.fy).atan()
    }

    /// Projects a point given in the optical frame to pixel coordinates, or `None` when it is
    /// not in front of the camera (z ≤ 0). The pixel may fall outside the image.
    pub fn project(&self, p: &Point3<f32>) -> Option<Point2<f32>> {
        (p.z > 0.0).then(|| Point2::new(self.fx * p.x / p.z + self.cx, self.fy * p.y / p.z + self.cy))
    }

    /// The viewing ray through pixel coordinates `(u, v)` in the optical frame, scaled to z = 1.
    pub fn ray(&self, u: f32, v: f32) -> Vector3<f32> {
        Vector3::new((u - self.cx) / self.fx, (v - self.cy) / self.fy, 1.0)
    }

    /// Whether pixel coordinates lie inside the image.
    pub fn contains(&self, p: &Point2<f32>) -> bool {
        p.x >= 0.0 && p.y >= 0.0 && p.x < self.width as f32 && p.y < self.height as f32
    }
}

/// The fixed rotation rpy `(−π/2, 0, −π/2)` from the camera link frame (x forward, y left, z up)
/// to the optical frame (z forward, x right, y down).
pub fn link_to_optical() -> UnitQuaternion<f32> {
    use std::f32::consts::FRAC_PI_2;
    UnitQuaternion::from_euler_angles(-FRAC_PI_2, 0.0, -FRAC_PI_2)
}

/// Where the head camera sits on `torso_link`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraMount {
    /// Offset of the camera link from `torso_link` (metres, torso frame).
    pub offset: Vector3<f32>,
    /// Pitch of the camera link about the torso's y axis (radians; positive = looking down).
    pub pitch: f32,
}

impl CameraMount {
    /// The paper's bracket: offset (0.08, 0.01, 0.40) m, pitch ≈ 40°.
    pub fn paper() -> Self {
        Self { offset: Vector3::new(0.08, 0.01, 0.40), pitch: 40f32.to_radians() }
    }

    /// The release's `d455_link`: offset (0.081719, 0.009997, 0.400382) m, pitch 0.8604 rad (49.3°).
    pub fn release() -> Self {
        Self { offset: Vector3::new(0.081719, 0.009997, 0.400382), pitch: 0.8604 }
    }

    /// `T_torso^c`: the optical frame's pose in `torso_link`.
    pub fn camera_in_torso(&self) -> Pose {
        let link = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), self.pitch);
        pose_from(self.offset, link * link_to_optical())
    }

    /// `T_b^c`: the optical frame's pose in the base (pelvis) frame, given `T_b^torso` from
    /// forward kinematics.
    pub fn camera_in_base(&self, torso_in_base: &Pose) -> Pose {
        torso_in_base * self.camera_in_torso()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn d455_intrinsics_match_the_fov_formula_and_round_trip() {
        let c = PinholeCamera::d455();
        assert!((c.fx - 320.0 / 43f32.to_radians().tan()).abs() < 1e-3, "{c:?}");
        assert!((c.fy - 240.0 / 28.5f32.to_radians().tan()).abs() < 1e-3, "{c:?}");
        assert!((c.hfov().to_degrees() - 86.0).abs() < 1e-3);
        assert!((c.vfov().to_degrees() - 57.0).abs() < 1e-3);
        // A point on the right edge of the horizontal FOV projects to u = width.
        let edge = Point3::new(43f32.to_radians().tan(), 0.0, 1.0);
        let px = c.project(&edge).expect("in front");
        assert!((px.x - 640.0).abs() < 1e-2 && (px.y - 240.0).abs() < 1e-3, "{px:?}");
        // ray() inverts project() (up to depth).
        let p = Point3::new(0.3, -0.2, 2.0);
        let uv = c.project(&p).expect("in front");
        assert!((c.ray(uv.x, uv.y) * 2.0 - p.coords).norm() < 1e-5);
        assert!(c.project(&Point3::new(0.0, 0.0, -1.0)).is_none());
    }

    #[test]
    fn bad_camera_parameters_are_rejected() {
        assert!(PinholeCamera::from_fov(0, 480, 1.0, 1.0).is_err());
        let err = PinholeCamera::from_fov(640, 480, f32::NAN, 1.0).unwrap_err().to_string();
        assert!(err.contains("horizontal FOV"), "{err}");
        assert!(PinholeCamera::from_fov(640, 480, 1.0, 3.5).is_err());
        let mut c = PinholeCamera::d455();
        c.fx = -1.0;
        assert!(c.validated().is_err());
    }

    #[test]
    fn optical_axes_point_forward_right_down_in_the_link_frame() {
        let r = link_to_optical();
        assert!((r * Vector3::z() - Vector3::x()).norm() < 1e-6, "optical z = link forward");
        assert!((r * Vector3::x() + Vector3::y()).norm() < 1e-6, "optical x = link right (−y)");
        assert!((r * Vector3::y() + Vector3::z()).norm() < 1e-6, "optical y = link down (−z)");
    }

    #[test]
    fn mount_pitch_tilts_the_optical_axis_down() {
        for (mount, deg) in [(CameraMount::paper(), 40.0f32), (CameraMount::release(), 49.3)] {
            let c = mount.camera_in_torso();
            let axis = c.rotation * Vector3::z();
            // Looking forward and down by the pitch angle.
            let down = (-axis.z).asin().to_degrees();
            assert!((down - deg).abs() < 0.05, "{down} vs {deg}");
            assert!(axis.x > 0.0 && axis.y.abs() < 1e-6);
            assert_eq!(c.translation.vector, mount.offset);
        }
    }
}
