//! The coarse-to-fine object estimator of paper §IV-A.
//!
//! * **Coarse**: at start the user gives the object position in the start frame `b_0` (read off a
//!   LiDAR point cloud); its orientation is the identity. Until the first detection the estimate
//!   is eq. (2): `T_{b_t}^{o_t} = (T_{b_0}^{b_t})⁻¹ T_{b_0}^{o_0}` with odometry `T_{b_0}^{b_t}`.
//! * **Fine**: a camera frame with a detection of the object's tag gives
//!   `T_{b_t'}^{o_t'} = T_{b_t'}^{c_t'} · T_{c_t'}^{tag} · (T_o^{tag})⁻¹` (camera pose from forward
//!   kinematics, tag pose from the detector, the tag's fixed placement on the object). The switch
//!   from coarse to fine is automatic at the first detection and is never undone.
//! * **Propagated**: when later frames lose the tag, the last detection and its camera pose are
//!   kept and moved with the odometry since then, eq. (3):
//!   `T_{b_t}^{o_t} = (T_{b_t'}^{b_t})⁻¹ T_{b_t'}^{c_t'} T_{c_t'}^{o_t'}`.
//! * **Masked** (dynamic objects only): while the tag is out of view and the estimated horizontal
//!   distance is below the grasp threshold ε (0.6 m paper, 0.65 m release), the object is
//!   assumed to move with the robot (it is being carried), so odometry propagation no longer
//!   applies and the estimate is masked (pose = identity, the release's masked values:
//!   position 0, identity rotation). The mask holds until the tag is detected again. Static
//!   objects (chairs, beds) are never masked: within ε they are still propagated.
//!
//! Timestamps: odometry and camera frames each arrive in increasing time order. A frame is applied
//! once odometry covering its timestamp has arrived (until then it waits in a queue), and the
//! base pose at the image time is interpolated from the recent odometry, so a detection is
//! anchored to where the robot was when the image was taken even when odometry arrives with
//! latency. Queries for times after the newest odometry use the newest odometry (no
//! extrapolation).

use crate::error::PerceptionError;
use crate::odometry::{OdometryHistory, OdometrySample};
use crate::se3::{Pose, pose_from, propagate_coarse, propagate_fine, relative, require_finite};
use nalgebra::{UnitQuaternion, Vector3};
use std::collections::VecDeque;

/// Whether the object can move with the robot.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ObjectMotion {
    /// Fixed in the world (chair, bed): always propagated when out of view.
    Static,
    /// Can be carried (box): masked when out of view within the grasp distance.
    Dynamic,
}

/// Where the current estimate comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EstimateState {
    /// The user's coarse position moved with odometry (eq. 2); the tag was never seen.
    Coarse,
    /// The tag is detected in the latest camera frame.
    Fine,
    /// The tag was seen before but not in the latest frame; the last detection moved with
    /// odometry (eq. 3).
    Propagated,
    /// A dynamic object out of view within the grasp distance: no pose is given.
    Masked,
}

impl EstimateState {
    /// Lower-case name for logs and tables: `coarse`, `fine`, `propagated`, `masked`.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Coarse => "coarse",
            Self::Fine => "fine",
            Self::Propagated => "propagated",
            Self::Masked => "masked",
        }
    }

    /// The state [`Self::name`] gives `name`, if any.
    pub fn from_name(name: &str) -> Option<Self> {
        [Self::Coarse, Self::Fine, Self::Propagated, Self::Masked].into_iter().find(|e| e.name() == name)
    }
}

/// The estimator's output, consumed by the tasks' `Mask` in deployment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObjectEstimate {
    /// `T_{b_t}^{o_t}`: the object in the current base frame (identity when masked).
    pub pose: Pose,
    /// Where the pose comes from.
    pub state: EstimateState,
    /// Seconds since the measurement the pose derives from (the coarse initialisation, or the
    /// image of the last detection).
    pub age: f64,
}

/// Settings of the estimator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EstimatorConfig {
    /// Static or dynamic object.
    pub motion: ObjectMotion,
    /// Grasp distance threshold ε (metres, horizontal distance in the base frame).
    pub grasp_distance: f32,
    /// `T_o^{tag}`: where the tag is fixed on the object (object frame).
    pub tag_in_object: Pose,
    /// Seconds of odometry kept for interpolating at image timestamps.
    pub odometry_window: f64,
}

/// The paper's grasp distance threshold ε (hyper-parameter table).
pub const GRASP_DISTANCE_PAPER: f32 = 0.6;
/// The release's grasp distance threshold (spec §2.5).
pub const GRASP_DISTANCE_RELEASE: f32 = 0.65;

impl EstimatorConfig {
    /// Paper values: ε = 0.6 m, 2 s of odometry history.
    pub fn paper(motion: ObjectMotion, tag_in_object: Pose) -> Self {
        Self { motion, grasp_distance: GRASP_DISTANCE_PAPER, tag_in_object, odometry_window: 2.0 }
    }

    /// Release values: ε = 0.65 m.
    pub fn release(motion: ObjectMotion, tag_in_object: Pose) -> Self {
        Self { grasp_distance: GRASP_DISTANCE_RELEASE, ..Self::paper(motion, tag_in_object) }
    }
}

/// A static object's estimate `object` stood upright: its heading kept and its roll and pitch
/// removed, the centre placed so that its tag (at `tag_in_object` on it) stays where the estimate
/// put it. An object that stands on the floor does not tilt: the tilt of a pose computed from a
/// single tag is the detection's error, levered up by the tag's distance from the centre.
pub fn stand_upright(object: &Pose, tag_in_object: &Pose) -> Pose {
    let tag = object.translation.vector + object.rotation * tag_in_object.translation.vector;
    let rotation = physhsi_math::heading_quat(&object.rotation);
    pose_from(tag - rotation * tag_in_object.translation.vector, rotation)
}

/// The last detection with the camera pose and odometry at its image time.
#[derive(Debug, Clone, Copy)]
struct FineAnchor {
    stamp: f64,
    base_in_base_0: Pose,
    object_in_base: Pose,
}

/// The coarse-to-fine estimator for one object.
#[derive(Debug, Clone)]
pub struct CoarseToFineEstimator {
    config: EstimatorConfig,
    coarse_in_base_0: Pose,
    start: f64,
    odometry: OdometryHistory,
    anchor: Option<FineAnchor>,
    last_frame: Option<f64>,
    pending: VecDeque<Frame>,
    detected_in_last_frame: bool,
    masked: bool,
}

/// A validated camera frame waiting for odometry that covers its timestamp.
#[derive(Debug, Clone, Copy)]
struct Frame {
    stamp: f64,
    camera_in_base: Pose,
    tag_in_camera: Option<Pose>,
}

impl CoarseToFineEstimator {
    /// Starts an estimator at time `start` with the user's coarse object position in the start
    /// frame `b_0` (orientation identity, as in the paper).
    pub fn new(
        config: EstimatorConfig,
        coarse_position: Vector3<f32>,
        start: f64,
    ) -> Result<Self, PerceptionError> {
        crate::error::require_positive("grasp distance", config.grasp_distance)?;
        require_finite("tag placement on the object", &config.tag_in_object)?;
        let coarse_in_base_0 = require_finite(
            "coarse object position",
            &pose_from(coarse_position, UnitQuaternion::identity()),
        )?;
        if !start.is_finite() {
            return Err(PerceptionError::NonMonotonicStamp {
                what: "estimator start",
                previous: f64::NEG_INFINITY,
                got: start,
            });
        }
        Ok(Self {
            config,
            coarse_in_base_0,
            start,
            odometry: OdometryHistory::new(config.odometry_window)?,
            anchor: None,
            last_frame: None,
            pending: VecDeque::new(),
            detected_in_last_frame: false,
            masked: false,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &EstimatorConfig {
        &self.config
    }

    /// Feeds one odometry reading (strictly increasing timestamps).
    pub fn push_odometry(&mut self, sample: OdometrySample) -> Result<(), PerceptionError> {
        self.odometry.push(sample)?;
        self.apply_covered_frames();
        Ok(())
    }

    /// Feeds one processed camera frame taken at `stamp`: the camera pose `T_b^c` from forward
    /// kinematics at that time and, if the object's tag was detected, `T_c^{tag}`. Frames must
    /// come in non-decreasing time order. The frame takes effect as soon as odometry at or after
    /// `stamp` is available.
    pub fn push_frame(
        &mut self,
        stamp: f64,
        camera_in_base: &Pose,
        tag_in_camera: Option<&Pose>,
    ) -> Result<(), PerceptionError> {
        let previous = self.last_frame.unwrap_or(self.start);
        if !stamp.is_finite() || stamp < previous {
            return Err(PerceptionError::NonMonotonicStamp { what: "camera frame", previous, got: stamp });
        }
        let camera_in_base = require_finite("camera pose (forward kinematics)", camera_in_base)?;
        let tag_in_camera =
            tag_in_camera.map(|t| require_finite("tag pose from the detector", t)).transpose()?;
        self.last_frame = Some(stamp);
        self.pending.push_back(Frame { stamp, camera_in_base, tag_in_camera });
        self.apply_covered_frames();
        Ok(())
    }

    /// Whether at least one odometry sample has arrived (before that, [`Self::estimate`] fails).
    pub fn has_odometry(&self) -> bool {
        self.odometry.latest().is_some()
    }

    /// Number of frames still waiting for odometry.
    pub fn pending_frames(&self) -> usize {
        self.pending.len()
    }

    fn apply_covered_frames(&mut self) {
        let Some(latest) = self.odometry.latest().map(|s| s.stamp) else {
            return;
        };
        while let Some(frame) = self.pending.front().copied() {
            if frame.stamp > latest {
                break;
            }
            self.pending.pop_front();
            self.detected_in_last_frame = frame.tag_in_camera.is_some();
            let (Some(tag_in_camera), Some(base_in_base_0)) =
                (frame.tag_in_camera, self.odometry.pose_at(frame.stamp))
            else {
                continue;
            };
            self.masked = false;
            self.anchor = Some(FineAnchor {
                stamp: frame.stamp,
                base_in_base_0,
                object_in_base: frame.camera_in_base * tag_in_camera * self.config.tag_in_object.inverse(),
            });
        }
    }

    /// The estimate at time `stamp` (using the odometry available up to then).
    pub fn estimate(&mut self, stamp: f64) -> Result<ObjectEstimate, PerceptionError> {
        if !stamp.is_finite() || stamp < self.start {
            return Err(PerceptionError::NonMonotonicStamp {
                what: "estimate query",
                previous: self.start,
                got: stamp,
            });
        }
        let base_in_base_0 = self.odometry_at(stamp, "estimate query")?;
        let Some(anchor) = self.anchor else {
            return Ok(ObjectEstimate {
                pose: propagate_coarse(&base_in_base_0, &self.coarse_in_base_0),
                state: EstimateState::Coarse,
                age: stamp - self.start,
            });
        };
        let age = stamp - anchor.stamp;
        let since_anchor = relative(&anchor.base_in_base_0, &base_in_base_0);
        let pose = propagate_fine(&since_anchor, &Pose::identity(), &anchor.object_in_base);
        if self.detected_in_last_frame {
            return Ok(ObjectEstimate { pose, state: EstimateState::Fine, age });
        }
        let within_grasp = pose.translation.vector.xy().norm() < self.config.grasp_distance;
        if self.config.motion == ObjectMotion::Dynamic && (self.masked || within_grasp) {
            self.masked = true;
            return Ok(ObjectEstimate { pose: Pose::identity(), state: EstimateState::Masked, age });
        }
        Ok(ObjectEstimate { pose, state: EstimateState::Propagated, age })
    }

    fn odometry_at(&self, stamp: f64, what: &'static str) -> Result<Pose, PerceptionError> {
        self.odometry.pose_at(stamp).ok_or(PerceptionError::InvalidParameter {
            field: what,
            value: format!("t = {stamp} s"),
            expected: "at least one odometry sample before the first frame or query",
        })
    }
}
