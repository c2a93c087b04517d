//! The coarse-to-fine estimator: coarse propagation, the switch to fine, drop-outs bridged by
//! odometry (with and without drift), static/dynamic switching at ε, and bad inputs.

use nalgebra::{UnitQuaternion, Vector3};
use physhsi_perception::estimator::{CoarseToFineEstimator, EstimateState, EstimatorConfig, ObjectMotion};
use physhsi_perception::odometry::OdometrySample;
use physhsi_perception::se3::{Pose, pose_from, position_error, relative, rotation_error};

fn yaw(deg: f32) -> UnitQuaternion<f32> {
    UnitQuaternion::from_axis_angle(&Vector3::z_axis(), deg.to_radians())
}

/// The camera 0.4 m above and slightly ahead of the base, looking forward.
fn camera_in_base() -> Pose {
    pose_from(Vector3::new(0.1, 0.0, 0.4), physhsi_perception::camera::link_to_optical())
}

/// Tag 0.2 m above the object origin, face up.
fn tag_in_object() -> Pose {
    pose_from(Vector3::new(0.0, 0.0, 0.2), UnitQuaternion::identity())
}

struct World {
    object: Pose,
    estimator: CoarseToFineEstimator,
}

impl World {
    /// Base starts at the world origin; the object is 3 m ahead, turned 20°; the coarse
    /// position is off by `offset`.
    fn new(motion: ObjectMotion, config: fn(ObjectMotion, Pose) -> EstimatorConfig) -> Self {
        let object = pose_from(Vector3::new(3.0, 0.5, 0.0), yaw(20.0));
        let offset = Vector3::new(0.3, 0.0, 0.0);
        let estimator = CoarseToFineEstimator::new(
            config(motion, tag_in_object()),
            object.translation.vector + offset,
            0.0,
        )
        .unwrap();
        Self { object, estimator }
    }

    /// Odometry (exact, or with an error `drift` applied on top) and a frame at `t`.
    fn step(&mut self, t: f64, base: &Pose, drift: &Pose, detect: bool) {
        let odom = OdometrySample::new(t, drift * base).unwrap();
        self.estimator.push_odometry(odom).unwrap();
        let tag = relative(&(base * camera_in_base()), &(self.object * tag_in_object()));
        self.estimator.push_frame(t, &camera_in_base(), detect.then_some(&tag)).unwrap();
    }

    fn truth(&self, base: &Pose) -> Pose {
        relative(base, &self.object)
    }
}

fn base_at(x: f32, y: f32, heading: f32) -> Pose {
    pose_from(Vector3::new(x, y, 0.0), yaw(heading))
}

#[test]
fn coarse_estimate_follows_odometry_with_identity_orientation_then_switches_to_fine() {
    let mut w = World::new(ObjectMotion::Static, EstimatorConfig::paper);
    for i in 0..10 {
        let base = base_at(0.1 * i as f32, 0.0, 2.0 * i as f32);
        w.step(0.1 * i as f64, &base, &Pose::identity(), false);
        let e = w.estimator.estimate(0.1 * i as f64).unwrap();
        assert_eq!(e.state, EstimateState::Coarse);
        // The coarse error is exactly the 0.3 m offset, and the orientation is the world
        // identity seen from the base (the base's inverse rotation).
        assert!((position_error(&e.pose, &w.truth(&base)) - 0.3).abs() < 1e-4);
        assert!(e.pose.rotation.angle_to(&base.rotation.inverse()) < 1e-4);
        assert!((e.age - 0.1 * i as f64).abs() < 1e-9);
    }
    let base = base_at(1.0, 0.0, 20.0);
    w.step(1.0, &base, &Pose::identity(), true);
    let e = w.estimator.estimate(1.0).unwrap();
    assert_eq!(e.state, EstimateState::Fine);
    assert!(position_error(&e.pose, &w.truth(&base)) < 1e-4);
    assert!(rotation_error(&e.pose, &w.truth(&base)) < 1e-3);
    assert_eq!(e.age, 0.0);
}

#[test]
fn drop_out_with_exact_odometry_is_bridged_exactly() {
    let mut w = World::new(ObjectMotion::Static, EstimatorConfig::paper);
    w.step(0.0, &base_at(1.0, 0.0, 0.0), &Pose::identity(), true);
    // Turn 90° and side-step with the tag out of view (the robot turning to sit).
    for i in 1..=20 {
        let base = base_at(1.0 + 0.05 * i as f32, 0.02 * i as f32, 4.5 * i as f32);
        w.step(0.1 * i as f64, &base, &Pose::identity(), false);
        let e = w.estimator.estimate(0.1 * i as f64).unwrap();
        assert_eq!(e.state, EstimateState::Propagated);
        assert!(position_error(&e.pose, &w.truth(&base)) < 1e-4, "step {i}");
        assert!(rotation_error(&e.pose, &w.truth(&base)) < 1e-3, "step {i}");
        assert!((e.age - 0.1 * i as f64).abs() < 1e-9);
    }
}

#[test]
fn drop_out_error_is_bounded_by_the_odometry_drift() {
    let mut w = World::new(ObjectMotion::Static, EstimatorConfig::paper);
    w.step(0.0, &base_at(1.0, 0.0, 0.0), &Pose::identity(), true);
    let mut worst = 0.0f32;
    for i in 1..=20 {
        let s = i as f32 / 20.0;
        // Drift grows to 8 cm and 2° of yaw in the odometry frame.
        let drift = pose_from(Vector3::new(0.06 * s, -0.05 * s, 0.0), yaw(2.0 * s));
        let base = base_at(1.0 + 0.05 * i as f32, 0.0, 3.0 * i as f32);
        w.step(0.1 * i as f64, &base, &drift, false);
        let e = w.estimator.estimate(0.1 * i as f64).unwrap();
        let err = position_error(&e.pose, &w.truth(&base));
        // Bound: the odometry error is a rigid motion (t, θ) of the start frame, so it moves
        // the object (at ‖p‖ from the start frame's origin) by at most ‖t‖ + ‖p‖·θ.
        let lever = w.object.translation.vector.norm();
        let bound = drift.translation.vector.norm() + lever * (2.0 * s).to_radians() + 1e-4;
        assert!(err <= bound, "step {i}: error {err} > bound {bound}");
        worst = worst.max(err);
    }
    assert!(worst > 0.03, "the drift must show up in the estimate ({worst})");
}

/// Detect once at 1.5 m, then walk straight at the object without the tag.
fn approach(
    motion: ObjectMotion,
    config: fn(ObjectMotion, Pose) -> EstimatorConfig,
) -> Vec<(f32, EstimateState)> {
    let mut w = World::new(motion, config);
    let object_xy = w.object.translation.vector.xy();
    let dir = object_xy.normalize();
    let heading = dir.y.atan2(dir.x).to_degrees();
    let at = |d: f32| {
        let p = object_xy - dir * d;
        base_at(p.x, p.y, heading)
    };
    w.step(0.0, &at(1.5), &Pose::identity(), true);
    let mut out = Vec::new();
    for (i, d) in [1.0f32, 0.7, 0.62, 0.58, 0.52, 0.8, 1.2].into_iter().enumerate() {
        let t = 0.1 * (i + 1) as f64;
        w.step(t, &at(d), &Pose::identity(), false);
        let e = w.estimator.estimate(t).unwrap();
        if e.state == EstimateState::Masked {
            assert_eq!(e.pose, Pose::identity(), "masked pose is the release's mask value");
        }
        out.push((d, e.state));
    }
    // Seeing the tag again ends the mask.
    w.step(1.0, &at(1.2), &Pose::identity(), true);
    out.push((1.2, w.estimator.estimate(1.0).unwrap().state));
    out
}

#[test]
fn dynamic_object_is_masked_below_epsilon_until_seen_again_static_never() {
    use EstimateState::{Fine, Masked, Propagated};
    let dynamic = approach(ObjectMotion::Dynamic, EstimatorConfig::paper);
    let states: Vec<_> = dynamic.iter().map(|(_, s)| *s).collect();
    // ε = 0.6: propagated at 1.0, 0.7, 0.62; masked from 0.58 on, also when the estimate says
    // it moves away (the carried box moves with the robot); fine again at the next detection.
    assert_eq!(states, [Propagated, Propagated, Propagated, Masked, Masked, Masked, Masked, Fine]);
    let release = approach(ObjectMotion::Dynamic, EstimatorConfig::release);
    assert_eq!(release[2].1, Masked, "ε = 0.65 masks at 0.62 m");
    assert_eq!(release[1].1, Propagated);
    let fixed = approach(ObjectMotion::Static, EstimatorConfig::paper);
    assert!(fixed[..7].iter().all(|(_, s)| *s == Propagated), "{fixed:?}");
}

#[test]
fn frames_wait_for_odometry_that_covers_them() {
    let mut w = World::new(ObjectMotion::Static, EstimatorConfig::paper);
    let base = base_at(1.0, 0.0, 10.0);
    w.estimator.push_odometry(OdometrySample::new(0.0, base_at(0.9, 0.0, 10.0)).unwrap()).unwrap();
    let tag = relative(&(base * camera_in_base()), &(w.object * tag_in_object()));
    w.estimator.push_frame(0.1, &camera_in_base(), Some(&tag)).unwrap();
    assert_eq!(w.estimator.pending_frames(), 1);
    assert_eq!(w.estimator.estimate(0.1).unwrap().state, EstimateState::Coarse);
    // The late odometry for t = 0.1 arrives: the detection is anchored at the image time.
    w.estimator.push_odometry(OdometrySample::new(0.1, base).unwrap()).unwrap();
    assert_eq!(w.estimator.pending_frames(), 0);
    let e = w.estimator.estimate(0.1).unwrap();
    assert_eq!(e.state, EstimateState::Fine);
    assert!(position_error(&e.pose, &w.truth(&base)) < 1e-4);
}

#[test]
fn bad_inputs_give_clear_errors() {
    let mut w = World::new(ObjectMotion::Static, EstimatorConfig::paper);
    let err = w.estimator.estimate(0.0).unwrap_err().to_string();
    assert!(err.contains("odometry"), "no odometry yet: {err}");
    assert!(!w.estimator.has_odometry());
    w.step(0.5, &base_at(0.0, 0.0, 0.0), &Pose::identity(), false);
    assert!(w.estimator.has_odometry());
    let err = w.estimator.push_frame(0.4, &camera_in_base(), None).unwrap_err().to_string();
    assert!(err.contains("camera frame timestamp 0.4"), "{err}");
    let err = w
        .estimator
        .push_odometry(OdometrySample { stamp: 0.5, pose: Pose::identity() })
        .unwrap_err()
        .to_string();
    assert!(err.contains("odometry timestamp 0.5"), "{err}");
    let nan = pose_from(Vector3::new(f32::NAN, 0.0, 0.0), UnitQuaternion::identity());
    let err = w.estimator.push_frame(0.6, &nan, None).unwrap_err().to_string();
    assert!(err.contains("camera pose") && err.contains("NaN"), "{err}");
    let err = w.estimator.push_frame(0.6, &camera_in_base(), Some(&nan)).unwrap_err().to_string();
    assert!(err.contains("tag pose"), "{err}");
    assert!(w.estimator.estimate(-1.0).is_err());
    assert!(w.estimator.estimate(f64::NAN).is_err());
    let cfg = EstimatorConfig::paper(ObjectMotion::Dynamic, Pose::identity());
    let err = CoarseToFineEstimator::new(cfg, Vector3::new(f32::NAN, 0.0, 0.0), 0.0).unwrap_err().to_string();
    assert!(err.contains("coarse object position"), "{err}");
    let bad = EstimatorConfig { grasp_distance: -0.1, ..cfg };
    assert!(CoarseToFineEstimator::new(bad, Vector3::zeros(), 0.0).is_err());
}

#[test]
fn state_names_parse_back_and_nothing_else_does() {
    use physhsi_perception::estimator::EstimateState;
    for state in
        [EstimateState::Coarse, EstimateState::Fine, EstimateState::Propagated, EstimateState::Masked]
    {
        assert_eq!(EstimateState::from_name(state.name()), Some(state));
    }
    assert_eq!(EstimateState::from_name(""), None);
    assert_eq!(EstimateState::from_name("Fine"), None);
}

/// A static object's estimate tilted 0.3 rad about its x axis: stood upright it keeps its
/// heading, loses its tilt, and its tag stays exactly where the estimate had it.
#[test]
fn standing_an_estimate_upright_keeps_the_heading_and_the_tags_position() {
    use physhsi_perception::estimator::stand_upright;
    let tag_in_object = pose_from(Vector3::new(0.2, 0.0, -0.2), yaw(90.0));
    let level = pose_from(Vector3::new(1.0, 0.5, 0.4), yaw(30.0));
    let tilted = pose_from(
        level.translation.vector,
        level.rotation * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), 0.3),
    );
    let upright = stand_upright(&tilted, &tag_in_object);
    let tag = |object: &Pose| (object * tag_in_object).translation.vector;
    assert!((tag(&upright) - tag(&tilted)).norm() < 1e-6, "the tag stays put");
    assert!(upright.rotation.angle_to(&level.rotation) < 1e-6, "only the heading is left");
    assert!(position_error(&upright, &tilted) > 0.05, "the centre moves (0.3 rad × 0.28 m)");
    // A level estimate is unchanged.
    let same = stand_upright(&level, &tag_in_object);
    assert!(position_error(&same, &level) < 1e-6 && same.rotation.angle_to(&level.rotation) < 1e-6);
}
