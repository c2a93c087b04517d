//! Conversions between nalgebra (f32) geometry and the Foxglove message structs (f64).
//!
//! Quaternions go through `physhsi-math`'s xyzw convention; Foxglove stores x, y, z, w too.
//! Reading back tolerates what other writers do: a missing position is the origin, a missing
//! orientation is the identity, a non-unit quaternion is normalised; a zero or non-finite
//! quaternion is an error.

use foxglove::messages::{Pose, Quaternion, Vector3 as FoxVector3};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use physhsi_math::{quat_from_xyzw, quat_to_xyzw};

use crate::error::{Result, invalid};

/// A nalgebra vector as a Foxglove vector.
pub fn vector_to_foxglove(v: &Vector3<f32>) -> FoxVector3 {
    FoxVector3 { x: f64::from(v.x), y: f64::from(v.y), z: f64::from(v.z) }
}

/// A Foxglove vector as a nalgebra vector (narrowed to f32).
pub fn vector_from_foxglove(v: &FoxVector3) -> Vector3<f32> {
    Vector3::new(v.x as f32, v.y as f32, v.z as f32)
}

/// A unit quaternion as a Foxglove quaternion (x, y, z, w).
pub fn quaternion_to_foxglove(q: &UnitQuaternion<f32>) -> Quaternion {
    let [x, y, z, w] = quat_to_xyzw(q);
    Quaternion { x: f64::from(x), y: f64::from(y), z: f64::from(z), w: f64::from(w) }
}

/// A Foxglove quaternion as a unit quaternion, normalising it.
///
/// Fails when the quaternion is zero or holds a non-finite component.
pub fn quaternion_from_foxglove(q: &Quaternion) -> Result<UnitQuaternion<f32>> {
    let xyzw = [q.x as f32, q.y as f32, q.z as f32, q.w as f32];
    let norm2: f32 = xyzw.iter().map(|c| c * c).sum();
    if !norm2.is_finite() || norm2 < 1e-12 {
        return Err(invalid(
            "quaternion",
            format!(
                "got (x {}, y {}, z {}, w {}); expected a finite, non-zero quaternion",
                q.x, q.y, q.z, q.w
            ),
        ));
    }
    Ok(quat_from_xyzw(xyzw))
}

/// An isometry as a Foxglove pose.
pub fn pose_to_foxglove(pose: &Isometry3<f32>) -> Pose {
    Pose {
        position: Some(vector_to_foxglove(&pose.translation.vector)),
        orientation: Some(quaternion_to_foxglove(&pose.rotation)),
    }
}

/// A Foxglove pose as an isometry (missing position = origin, missing orientation = identity).
pub fn pose_from_foxglove(pose: &Pose) -> Result<Isometry3<f32>> {
    let translation = pose.position.as_ref().map(vector_from_foxglove).unwrap_or_else(Vector3::zeros);
    let rotation = match &pose.orientation {
        Some(q) => quaternion_from_foxglove(q)?,
        None => UnitQuaternion::identity(),
    };
    Ok(Isometry3::from_parts(Translation3::from(translation), rotation))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pose_round_trip_keeps_translation_and_rotation() {
        let rotation = UnitQuaternion::from_euler_angles(0.3, -0.7, 2.1);
        let pose = Isometry3::from_parts(Translation3::new(1.5, -2.0, 0.25), rotation);
        let fox = pose_to_foxglove(&pose);
        let q = fox.orientation.expect("orientation is set");
        // Foxglove's xyzw must equal nalgebra's imaginary parts and real part.
        assert!((q.w - f64::from(rotation.w)).abs() < 1e-7);
        assert!((q.x - f64::from(rotation.i)).abs() < 1e-7);
        assert!((q.z - f64::from(rotation.k)).abs() < 1e-7);
        let back = pose_from_foxglove(&fox).expect("valid pose");
        assert!((back.translation.vector - pose.translation.vector).norm() < 1e-6);
        assert!(back.rotation.angle_to(&rotation) < 1e-5);
    }

    #[test]
    fn missing_fields_default_and_zero_quaternion_is_rejected() {
        let empty = pose_from_foxglove(&Pose::default()).expect("empty pose is the identity");
        assert_eq!(empty, Isometry3::identity());
        let zero = Pose { position: None, orientation: Some(Quaternion::default()) };
        let err = pose_from_foxglove(&zero).expect_err("zero quaternion");
        assert!(err.to_string().contains("non-zero quaternion"), "{err}");
        let scaled = Quaternion { x: 0.0, y: 0.0, z: 2.0, w: 2.0 };
        let q = quaternion_from_foxglove(&scaled).expect("non-unit quaternions are normalised");
        assert!((q.angle() - std::f32::consts::FRAC_PI_2).abs() < 1e-6);
    }
}
