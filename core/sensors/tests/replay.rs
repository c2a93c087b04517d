//! The real-log path: a synthetic robot log (rendered head-camera images + odometry, written
//! with physhsi-record's Foxglove schemas) replayed through the estimator, estimates read back.

use nalgebra::{UnitQuaternion, Vector3};
use physhsi_perception::camera::{CameraMount, PinholeCamera};
use physhsi_perception::se3::{Pose, pose_from, relative};
use physhsi_perception::tag::TagLayout;
use physhsi_record::{OdometrySample, Recorder, RecordingReader, Time, topics};
use physhsi_sensors::render::{RenderOptions, Renderer};
use physhsi_sensors::replay::{EstimateRecord, ReplayArgs, STATE_TOPIC, replay};
use physhsi_sensors::rig::torso_in_base_neutral;
use physhsi_sensors::scene::{Scene, SceneBox, TagPlacement};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

const TAG_ID: u32 = 5;
const TAG_SIZE: f32 = 0.15;

/// A tag standing 0.3 m above the ground, 1 m tall post-like box, at world (3, 0).
fn scene() -> (Scene, Pose) {
    let half = Vector3::new(0.2, 0.2, 0.2);
    let tag_in_box = SceneBox::front_face_tag(&half);
    let box_pose = pose_from(
        Vector3::new(3.0, 0.0, 0.2),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f32::consts::PI),
    );
    let scene = Scene::tagged_box_on_ground(
        200,
        90,
        box_pose,
        half,
        TagPlacement { tag: TagLayout::new(TAG_ID, TAG_SIZE).unwrap(), tag_in_box },
    );
    (scene, box_pose * tag_in_box)
}

/// The base walking along +x from x = −1 to x = 2 over 6 s (odometry frame offset by a
/// non-trivial pose, as on a robot whose odometry frame is not the world).
fn base(t: f64) -> Pose {
    pose_from(Vector3::new(-1.0 + 0.5 * t as f32, 0.0, 0.75), UnitQuaternion::identity())
}

fn write_log(path: &std::path::Path) {
    let (scene, _) = scene();
    let camera = PinholeCamera::d455();
    let renderer = Renderer::new(camera, RenderOptions::default()).unwrap();
    let camera_in_base = CameraMount::paper().camera_in_base(&torso_in_base_neutral());
    let odom_origin =
        pose_from(Vector3::new(5.0, -2.0, 0.1), UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.7));
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut rec = Recorder::create(path).unwrap();
    for k in 0..=60 {
        let t = 0.1 * k as f64;
        let time = Time::from_secs_f64(t).unwrap();
        let sample = OdometrySample {
            frame_id: topics::ODOM_FRAME.to_owned(),
            body_frame_id: "pelvis".to_owned(),
            pose: odom_origin * base(t),
            linear_velocity: Vector3::zeros(),
            angular_velocity: Vector3::zeros(),
        };
        rec.odometry(topics::ODOMETRY, time, &sample).unwrap();
        if k % 2 == 0 {
            let image = renderer.render(&scene, &(base(t) * camera_in_base), &mut rng).unwrap();
            rec.mono8_image(topics::CAMERA_IMAGE, time, "camera", 640, 480, image.pixels()).unwrap();
        }
    }
    rec.finish().unwrap();
}

#[test]
fn replay_switches_from_coarse_to_fine_and_writes_foxglove_estimates() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("walk.mcap");
    write_log(&log);
    let (_, tag_world) = scene();
    // The user's coarse tag position, in the base frame at the first odometry message,
    // 0.3 m off.
    let truth_b0 = relative(&base(0.0), &tag_world).translation.vector;
    let args = ReplayArgs {
        log: log.clone(),
        out: Some(dir.path().join("estimates.mcap")),
        object: None,
        coarse: Some(truth_b0 + Vector3::new(0.0, 0.3, 0.0)),
        tag_id: TAG_ID,
        tag_size: TAG_SIZE,
        dynamic: false,
        official: false,
        image_topic: topics::CAMERA_IMAGE.to_owned(),
        odometry_topic: topics::ODOMETRY.to_owned(),
        calibration_topic: topics::CAMERA_CALIBRATION.to_owned(),
    };
    let estimates = replay(&args).unwrap();
    assert_eq!(estimates.len(), 61);
    let first = &estimates[0].1;
    assert!((first.pose.translation.vector - args.coarse.unwrap()).norm() < 1e-4, "starts coarse");

    let reader = RecordingReader::open(dir.path().join("estimates.mcap")).unwrap();
    let records: Vec<EstimateRecord> = reader
        .json_messages::<EstimateRecord>(STATE_TOPIC, Some("physhsi.ObjectEstimate"))
        .unwrap()
        .map(|m| m.unwrap().message)
        .collect();
    assert_eq!(records.len(), 61);
    assert_eq!(records[0].state, "coarse");
    let fine: Vec<_> = records.iter().zip(&estimates).filter(|(r, _)| r.state == "fine").collect();
    assert!(fine.len() > 10, "the tag is seen over most of the walk: {}", fine.len());
    // Once fine, the estimate is the tag pose within 2 % of the distance + 1 cm inside the
    // mask's 2.5 m range, 4 % + 1 cm beyond (a 0.15 m tag seen obliquely from above is
    // 10–14 px tall there).
    for (r, (t, e)) in &fine {
        let truth = relative(&base(*t), &tag_world).translation.vector;
        let err = (e.pose.translation.vector - truth).norm();
        let d = truth.norm();
        let bound = if d < 2.5 { 0.02 * d + 0.01 } else { 0.04 * d + 0.01 };
        assert!(err < bound, "t = {t}: error {err} m at {d} m");
        assert_eq!(r.position_m, <[f32; 3]>::from(e.pose.translation.vector));
    }
    let poses =
        reader.messages::<physhsi_record::messages::PoseInFrame>(topics::OBJECT_ESTIMATE).unwrap().count();
    assert_eq!(poses, 61);
}

#[test]
fn replay_of_a_log_without_odometry_says_what_is_missing() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("empty.mcap");
    let mut rec = Recorder::create(&log).unwrap();
    rec.mono8_image(topics::CAMERA_IMAGE, Time::ZERO, "camera", 2, 1, &[0, 0]).unwrap();
    rec.finish().unwrap();
    let args = ReplayArgs::parse(&log, &["--coarse", "0,0,0"]).unwrap();
    let err = format!("{:#}", replay(&args).unwrap_err());
    assert!(err.contains("/odometry"), "{err}");
}
