//! The robot's perception node (paper §IV-A): LiDAR odometry and head-camera frames in, the
//! [`Localization`] the runtime reads out.
//!
//! One [`CoarseToFineEstimator`] per tracked object: the operator's coarse position in the
//! odometry's start frame until the object's AprilTag is first detected, the tag's pose from
//! then on, moved with the odometry while the tag is out of view. The node is fed the tag
//! detections of every camera frame (the detector runs where the images are: a camera thread
//! on the robot, [`super::sim_sensors`] in a rehearsal); each detection goes to the object
//! whose tag id it carries. The
//! localization reports the pelvis at the newest odometry pose and every object at that pose
//! composed with its estimate, so an object's pose relative to the pelvis is the estimator's
//! `T_b^o`, whatever the odometry's drift; a dynamic object the estimator masks is left out (the
//! runtime then gives the policy the masked observation).
//!
//! **Static objects stand upright.** A chair or a bed does not tilt, but a tag's detected
//! orientation can: a small tag seen from a metre or more is subject to the planar pose
//! ambiguity, and its tilt error moves the object's centre by the lever arm from the tag to the
//! centre (measured in rehearsal: 0.2–0.3 m of error with every frame detected). So a static
//! object keeps only the heading of its estimated orientation, about the odometry frame's
//! vertical (FAST-LIO's frame is gravity-aligned; the simulated odometry starts upright), and
//! its centre is placed from the tag's position, which the detection does determine well.
//!
//! The same node serves a real G1 (FAST-LIO odometry, the D455's frames) and the simulated
//! robot ([`super::sim_sensors`]), which is what puts the whole chain in a rehearsal's loop.

use super::robot::{Localization, LocalizedObject};
use crate::task::{EstimateState, Pose};
use physhsi_math::Vec3;
use physhsi_perception::detect::TagDetection;
use physhsi_perception::estimator::{CoarseToFineEstimator, EstimatorConfig, ObjectMotion, stand_upright};
use physhsi_perception::odometry::OdometrySample;
use std::time::Duration;

/// An object the node localizes.
#[derive(Debug, Clone, PartialEq)]
pub struct TrackedObject {
    /// The task's name of the object (`chair`, `bed`, `box`, …).
    pub name: String,
    /// Half extents of its box (m), as the operator measured them.
    pub half_extents: Vec3,
    /// The tag36h11 id of its tag.
    pub tag_id: u32,
    /// `T_o^tag`: where the tag is fixed on the object.
    pub tag_in_object: Pose,
    /// Whether it can be carried (masked when out of view within the grasp distance).
    pub motion: ObjectMotion,
    /// The operator's coarse position of its centre in the odometry's start frame (m).
    pub coarse_in_start: Vec3,
}

/// The perception node: one estimator per object.
pub struct PerceptionNode {
    objects: Vec<(TrackedObject, CoarseToFineEstimator)>,
    latest_odometry: Option<OdometrySample>,
    frames: u64,
    detections: u64,
}

impl PerceptionNode {
    /// A node for `objects` (distinct tag ids), the estimators started at time `start` (s)
    /// with grasp distance `grasp_distance` (m).
    pub fn new(grasp_distance: f32, objects: Vec<TrackedObject>, start: f64) -> anyhow::Result<Self> {
        for (k, o) in objects.iter().enumerate() {
            if let Some(other) = objects[..k].iter().find(|p| p.tag_id == o.tag_id) {
                anyhow::bail!(
                    "perception: objects `{}` and `{}` both carry tag {}: expected one tag id per object",
                    other.name,
                    o.name,
                    o.tag_id
                );
            }
        }
        let objects = objects
            .into_iter()
            .map(|o| {
                let cfg = EstimatorConfig {
                    grasp_distance,
                    ..EstimatorConfig::paper(o.motion, o.tag_in_object.to_isometry())
                };
                let estimator = CoarseToFineEstimator::new(cfg, o.coarse_in_start, start)
                    .map_err(|e| anyhow::anyhow!("perception: object `{}`: {e}", o.name))?;
                Ok((o, estimator))
            })
            .collect::<anyhow::Result<Vec<_>>>()?;
        Ok(Self { objects, latest_odometry: None, frames: 0, detections: 0 })
    }

    /// Feeds one odometry sample (the pose of the pelvis in the odometry's start frame).
    pub fn push_odometry(&mut self, sample: OdometrySample) -> anyhow::Result<()> {
        for (_, estimator) in &mut self.objects {
            estimator.push_odometry(sample)?;
        }
        self.latest_odometry = Some(sample);
        Ok(())
    }

    /// Feeds the tag detections of one camera frame taken at `stamp` (s) with the camera at
    /// `camera_in_base` (forward kinematics at that time); frames come in time order. A frame
    /// without detections tells the estimators that the tags were out of view.
    pub fn push_frame(
        &mut self,
        stamp: f64,
        camera_in_base: &Pose,
        detections: &[TagDetection],
    ) -> anyhow::Result<()> {
        self.frames += 1;
        let camera = camera_in_base.to_isometry();
        for (object, estimator) in &mut self.objects {
            let seen = detections.iter().find(|d| d.id == object.tag_id).map(|d| &d.tag_in_camera);
            self.detections += u64::from(seen.is_some());
            estimator.push_frame(stamp, &camera, seen)?;
        }
        Ok(())
    }

    /// Camera frames fed so far, and the object detections in them.
    pub fn counts(&self) -> (u64, u64) {
        (self.frames, self.detections)
    }

    /// The localization at time `stamp` (s), stamped as received at `received`; `None` before
    /// the first odometry sample.
    pub fn localization(&mut self, stamp: f64, received: Duration) -> anyhow::Result<Option<Localization>> {
        let Some(odometry) = self.latest_odometry else { return Ok(None) };
        let pelvis = odometry.pose;
        let mut objects = Vec::new();
        for (object, estimator) in &mut self.objects {
            let estimate = estimator.estimate(stamp)?;
            if estimate.state == EstimateState::Masked {
                continue;
            }
            let mut pose = pelvis * estimate.pose;
            if object.motion == ObjectMotion::Static {
                pose = stand_upright(&pose, &object.tag_in_object.to_isometry());
            }
            let pose = Pose::from_isometry(&pose);
            objects.push(LocalizedObject {
                name: object.name.clone(),
                pose,
                half_extents: object.half_extents,
                estimate: Some(estimate.state),
            });
        }
        Ok(Some(Localization { received, pelvis: Pose::from_isometry(&pelvis), objects }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Isometry3, Point2, UnitQuaternion, Vector3};
    use physhsi_math::{Quat, heading, heading_quat};

    /// A chair 1.2 m ahead of a camera at the base origin (optical frame = base frame for the
    /// test), its tag on the front face 0.2 m before and 0.22 m below its centre, detected with
    /// its true position and its orientation tilted by `tilt` rad about the tag's horizontal
    /// axis (the planar pose ambiguity's direction for an upright tag).
    fn localized_chair(motion: ObjectMotion, tilt: f32) -> (Pose, Pose) {
        let chair = Pose::new(Vec3::new(1.2, 0.1, 0.44), Quat::from_axis_angle(&Vector3::z_axis(), 3.0));
        // Upright on the front face: tag x = the object's y, tag y = its z, tag z (out of the
        // face) = its x.
        let face = nalgebra::Rotation3::from_matrix_unchecked(nalgebra::Matrix3::from_columns(&[
            Vector3::y(),
            Vector3::z(),
            Vector3::x(),
        ]));
        let tag_in_object =
            Pose::new(Vec3::new(0.2, 0.0, -0.22), UnitQuaternion::from_rotation_matrix(&face));
        let tag = chair.to_isometry() * tag_in_object.to_isometry();
        let tilted = Isometry3::from_parts(
            tag.translation,
            tag.rotation * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), tilt),
        );
        let object = TrackedObject {
            name: "chair".into(),
            half_extents: Vec3::new(0.2, 0.2, 0.01),
            tag_id: 1,
            tag_in_object,
            motion,
            coarse_in_start: Vec3::new(1.0, 0.0, 0.4),
        };
        let mut node = PerceptionNode::new(0.6, vec![object], 0.0).unwrap();
        node.push_odometry(OdometrySample::new(0.0, Isometry3::identity()).unwrap()).unwrap();
        let detection = TagDetection {
            id: 1,
            hamming: 0,
            decision_margin: 50.0,
            corners: [Point2::origin(); 4],
            tag_in_camera: tilted,
        };
        node.push_frame(0.0, &Pose::new(Vec3::zeros(), Quat::identity()), &[detection]).unwrap();
        let loc = node.localization(0.0, Duration::ZERO).unwrap().unwrap();
        (loc.objects[0].pose, chair)
    }

    #[test]
    fn a_static_objects_tilted_detection_is_stood_upright_about_its_tag() {
        let (pose, chair) = localized_chair(ObjectMotion::Static, 0.0);
        assert!((pose.pos - chair.pos).norm() < 1e-5, "exact detection: {:?} vs {:?}", pose.pos, chair.pos);
        // A 25° tilt of the tag moves the centre by ≈ 0.3 m · 2 sin(12.5°) ≈ 0.13 m as detected;
        // stood upright, only the tilt's effect on the heading is left.
        let (pose, chair) = localized_chair(ObjectMotion::Static, 25f32.to_radians());
        assert!((pose.pos - chair.pos).norm() < 0.01, "upright: {:?} vs {:?}", pose.pos, chair.pos);
        assert!((heading(&pose.rot) - heading(&chair.rot)).abs() < 0.01);
        assert!(pose.rot.angle_to(&heading_quat(&pose.rot)) < 1e-6, "the orientation is a heading");
        // A dynamic object (a carried box may tilt) keeps the detection as it is.
        let (pose, chair) = localized_chair(ObjectMotion::Dynamic, 25f32.to_radians());
        assert!((pose.pos - chair.pos).norm() > 0.08, "{:?} vs {:?}", pose.pos, chair.pos);
    }
}
