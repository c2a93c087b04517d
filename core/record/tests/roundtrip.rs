//! Write → read round trips for every message type the recorder writes, with content checks.

use std::collections::BTreeMap;

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use physhsi_record::messages::{
    CameraCalibration, CompressedImage, FrameTransforms, Odometry, PoseInFrame, PosesInFrame, RawImage,
    SceneUpdate, scene_entity_deletion,
};
use physhsi_record::{
    Color, Entity, ImageFormat, JsonSchema, Mono8Image, OdometrySample, PinholeIntrinsics, Primitive,
    Provenance, Recorder, RecordingReader, Shape, StepClock, Time, Transform, convert, topics,
};
use serde::{Deserialize, Serialize};

fn pose(x: f32, y: f32, z: f32, yaw: f32) -> Isometry3<f32> {
    Isometry3::from_parts(Translation3::new(x, y, z), UnitQuaternion::from_euler_angles(0.1, -0.2, yaw))
}

fn assert_pose_eq(a: &Isometry3<f32>, b: &Isometry3<f32>) {
    assert!((a.translation.vector - b.translation.vector).norm() < 1e-6, "{a:?} vs {b:?}");
    assert!(a.rotation.angle_to(&b.rotation) < 1e-5, "{a:?} vs {b:?}");
}

fn temp_path(name: &str) -> (tempfile::TempDir, std::path::PathBuf) {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join(name);
    (dir, path)
}

#[test]
fn frame_transforms_round_trip_at_50_hz() {
    let (_dir, path) = temp_path("tf.mcap");
    let clock = StepClock::POLICY_50HZ;
    let mut rec = Recorder::create(&path).expect("create");
    for step in 0..5_u64 {
        let s = step as f32;
        let transforms = [
            Transform::new("world", "pelvis", &pose(0.1 * s, 0.0, 0.78, 0.3 * s)),
            Transform::new("pelvis", "torso_link", &pose(0.0, 0.0, 0.05 * s, -0.1)),
        ];
        rec.frame_transforms(topics::TF, clock.at(step), &transforms).expect("write tf");
    }
    let finished = rec.finish().expect("finish");
    assert_eq!(finished.message_count, 5);
    assert_eq!(finished.channel_count, 1);

    let reader = RecordingReader::open(&path).expect("open");
    let channel = reader.channel(topics::TF).expect("tf channel");
    assert_eq!(channel.schema_name.as_deref(), Some("foxglove.FrameTransforms"));
    assert_eq!(channel.message_count, 5);
    let messages: Vec<_> = reader
        .messages::<FrameTransforms>(topics::TF)
        .expect("tf topic")
        .collect::<Result<_, _>>()
        .expect("decodes");
    assert_eq!(messages.len(), 5);
    for (step, stamped) in messages.iter().enumerate() {
        let s = step as f32;
        assert_eq!(stamped.log_time.nanos(), 20_000_000 * step as u64);
        let ts = &stamped.message.transforms;
        assert_eq!(ts.len(), 2);
        let stamp = ts[0].timestamp.expect("stamped");
        assert_eq!(Time::from_foxglove(&stamp), stamped.log_time);
        let pelvis = Transform::from_foxglove(&ts[0]).expect("valid");
        assert_eq!((pelvis.parent.as_str(), pelvis.child.as_str()), ("world", "pelvis"));
        assert_pose_eq(&pelvis.pose(), &pose(0.1 * s, 0.0, 0.78, 0.3 * s));
        let torso = Transform::from_foxglove(&ts[1]).expect("valid");
        assert_eq!(torso.child, "torso_link");
        assert_pose_eq(&torso.pose(), &pose(0.0, 0.0, 0.05 * s, -0.1));
    }
}

#[test]
fn scene_entities_update_in_place_and_hidden_ones_are_deleted() {
    let (_dir, path) = temp_path("scene.mcap");
    let chair = |height: f32| {
        let mut e = Entity::new("chair", "world").with(Primitive::new(
            Shape::Box { size: Vector3::new(0.5, 0.4, height) },
            pose(1.0, 2.0, 0.5 * height, 0.7),
            Color::BROWN,
        ));
        e.frame_locked = false;
        e
    };
    let ball = Entity::new("ball", "world").with(Primitive::new(
        Shape::Sphere { radius: 0.1 },
        pose(0.0, 0.0, 1.0, 0.0),
        Color::RED,
    ));
    let shin = Entity::new("left_shin", "left_knee_link")
        .with(Primitive::new(
            Shape::Cylinder { radius: 0.04, height: 0.3 },
            Isometry3::identity(),
            Color::GREY,
        ))
        .with(Primitive::capsule_between(
            Point3::new(0.0, 0.0, -0.3),
            Point3::new(0.0, 0.0, 0.0),
            0.05,
            Color::GREY,
        ));

    let mut rec = Recorder::create(&path).expect("create");
    rec.scene_snapshot(topics::SCENE, Time::ZERO, &[chair(0.45), ball.clone()]).expect("first");
    // The chair moves (same id, new size); the ball is hidden.
    rec.scene_snapshot(topics::SCENE, Time::from_nanos(20_000_000), &[chair(0.3)]).expect("second");
    rec.scene_update(topics::ROBOT_COLLISION, Time::ZERO, &[shin], &[]).expect("robot");
    rec.scene_update(topics::ROBOT_COLLISION, Time::from_nanos(1), &[], &["left_shin"])
        .expect("explicit deletion");
    rec.finish().expect("finish");

    let reader = RecordingReader::open(&path).expect("open");
    let updates: Vec<SceneUpdate> = reader
        .messages::<SceneUpdate>(topics::SCENE)
        .expect("scene topic")
        .map(|m| m.expect("decodes").message)
        .collect();
    assert_eq!(updates.len(), 2);
    assert!(updates[0].deletions.is_empty());
    let ids: Vec<&str> = updates[0].entities.iter().map(|e| e.id.as_str()).collect();
    assert_eq!(ids, ["chair", "ball"]);
    let first_chair = &updates[0].entities[0];
    assert!(!first_chair.frame_locked);
    let cube = first_chair.cubes[0];
    let size = cube.size.expect("size");
    assert!((size.x - 0.5).abs() < 1e-6 && (size.y - 0.4).abs() < 1e-6, "{size:?}");
    assert!((size.z - 0.45).abs() < 1e-6);
    let cube_pose = convert::pose_from_foxglove(&cube.pose.expect("pose")).expect("valid");
    assert_pose_eq(&cube_pose, &pose(1.0, 2.0, 0.225, 0.7));
    let color = cube.color.expect("colour");
    assert!((color.r - f64::from(Color::BROWN.r)).abs() < 1e-6);
    let ball_size = updates[0].entities[1].spheres[0].size.expect("size");
    assert!((ball_size.x - 0.2).abs() < 1e-6, "diameter = 2 r");

    // Second snapshot: the ball is deleted by id, the chair replaced with its new height.
    assert_eq!(updates[1].deletions.len(), 1);
    let deletion = &updates[1].deletions[0];
    assert_eq!(deletion.id, "ball");
    assert_eq!(deletion.r#type, scene_entity_deletion::Type::MatchingId as i32);
    assert_eq!(updates[1].entities.len(), 1);
    let new_height = updates[1].entities[0].cubes[0].size.expect("size").z;
    assert!((new_height - 0.3).abs() < 1e-6);

    let robot: Vec<SceneUpdate> = reader
        .messages::<SceneUpdate>(topics::ROBOT_COLLISION)
        .expect("robot topic")
        .map(|m| m.expect("decodes").message)
        .collect();
    let shin = &robot[0].entities[0];
    assert_eq!(shin.frame_id, "left_knee_link");
    assert!(shin.frame_locked);
    assert_eq!(shin.cylinders.len(), 2, "one cylinder + the capsule's body");
    assert_eq!(shin.spheres.len(), 2, "the capsule's two caps");
    assert_eq!(robot[1].deletions[0].id, "left_shin");
}

#[test]
fn images_and_calibration_round_trip() {
    let (_dir, path) = temp_path("camera.mcap");
    let (width, height) = (8_u32, 5_u32);
    let pixels: Vec<u8> = (0..width * height).map(|i| (i * 7 % 256) as u8).collect();
    let png = [0x89, b'P', b'N', b'G', b'\r', b'\n', 0x1A, b'\n', 1, 2, 3];
    let jpeg = [0xFF, 0xD8, 0xFF, 0xE0, 9, 9];
    let intrinsics =
        PinholeIntrinsics { width: 640, height: 480, fx: 303.9, fy: 303.9, cx: 319.5, cy: 239.5 };
    let t = Time::from_nanos(1_500_000_000);
    let mut rec = Recorder::create(&path).expect("create");
    rec.mono8_image(topics::CAMERA_IMAGE, t, "d455_optical", width, height, &pixels).expect("mono8");
    rec.compressed_image(topics::CAMERA_IMAGE_COMPRESSED, t, "d455_optical", ImageFormat::Png, &png)
        .expect("png");
    rec.compressed_image(topics::CAMERA_IMAGE_COMPRESSED, t, "d455_optical", ImageFormat::Jpeg, &jpeg)
        .expect("jpeg");
    rec.camera_calibration(topics::CAMERA_CALIBRATION, t, "d455_optical", &intrinsics).expect("calibration");
    let err = rec
        .mono8_image(topics::CAMERA_IMAGE, t, "d455_optical", width, height, &pixels[1..])
        .expect_err("short image");
    assert!(err.to_string().contains("8 × 5 = 40"), "{err}");
    let err = rec
        .compressed_image(topics::CAMERA_IMAGE_COMPRESSED, t, "cam", ImageFormat::Jpeg, &png)
        .expect_err("PNG bytes declared JPEG");
    assert!(err.to_string().contains("jpeg"), "{err}");
    rec.finish().expect("finish");

    let reader = RecordingReader::open(&path).expect("open");
    let raw: Vec<_> = reader
        .messages::<RawImage>(topics::CAMERA_IMAGE)
        .expect("image topic")
        .collect::<Result<_, _>>()
        .expect("decodes");
    assert_eq!(raw.len(), 1, "the rejected image was not written");
    assert_eq!(raw[0].log_time, t);
    assert_eq!(raw[0].message.frame_id, "d455_optical");
    let image = Mono8Image::from_raw_image(&raw[0].message).expect("mono8");
    assert_eq!(image, Mono8Image::new(width, height, pixels).expect("valid"));

    let compressed: Vec<CompressedImage> = reader
        .messages::<CompressedImage>(topics::CAMERA_IMAGE_COMPRESSED)
        .expect("compressed topic")
        .map(|m| m.expect("decodes").message)
        .collect();
    assert_eq!(compressed.len(), 2);
    assert_eq!(ImageFormat::of(&compressed[0]).ok(), Some(ImageFormat::Png));
    assert_eq!(compressed[0].data.as_ref(), png);
    assert_eq!(compressed[1].format, "jpeg");
    assert_eq!(compressed[1].data.as_ref(), jpeg);

    let calibration: Vec<CameraCalibration> = reader
        .messages::<CameraCalibration>(topics::CAMERA_CALIBRATION)
        .expect("calibration topic")
        .map(|m| m.expect("decodes").message)
        .collect();
    assert_eq!(calibration[0].frame_id, "d455_optical");
    assert_eq!(PinholeIntrinsics::from_calibration(&calibration[0]).ok(), Some(intrinsics));
}

#[test]
fn poses_and_odometry_round_trip() {
    let (_dir, path) = temp_path("poses.mcap");
    let estimate = pose(2.0, -0.5, 0.4, 1.2);
    let trajectory = [pose(0.0, 0.0, 0.8, 0.0), pose(0.5, 0.1, 0.8, 0.2)];
    let sample = OdometrySample {
        frame_id: topics::ODOM_FRAME.into(),
        body_frame_id: "pelvis".into(),
        pose: pose(1.0, 0.2, 0.78, 0.4),
        linear_velocity: Vector3::new(0.5, 0.0, 0.01),
        angular_velocity: Vector3::new(0.0, 0.0, 0.3),
    };
    let mut rec = Recorder::create(&path).expect("create");
    rec.pose(topics::OBJECT_ESTIMATE, Time::from_nanos(7), "pelvis", &estimate).expect("pose");
    rec.poses("/trajectory", Time::from_nanos(8), "world", &trajectory).expect("poses");
    rec.odometry(topics::ODOMETRY, Time::from_nanos(9), &sample).expect("odometry");
    rec.finish().expect("finish");

    let reader = RecordingReader::open(&path).expect("open");
    let single: Vec<_> = reader
        .messages::<PoseInFrame>(topics::OBJECT_ESTIMATE)
        .expect("pose topic")
        .collect::<Result<_, _>>()
        .expect("decodes");
    assert_eq!(single[0].log_time.nanos(), 7);
    assert_eq!(single[0].message.frame_id, "pelvis");
    let decoded = convert::pose_from_foxglove(&single[0].message.pose.expect("pose")).expect("valid pose");
    assert_pose_eq(&decoded, &estimate);

    let many: Vec<PosesInFrame> = reader
        .messages::<PosesInFrame>("/trajectory")
        .expect("poses topic")
        .map(|m| m.expect("decodes").message)
        .collect();
    assert_eq!(many[0].poses.len(), 2);
    for (fox, expected) in many[0].poses.iter().zip(&trajectory) {
        assert_pose_eq(&convert::pose_from_foxglove(fox).expect("valid"), expected);
    }

    let odometry: Vec<Odometry> = reader
        .messages::<Odometry>(topics::ODOMETRY)
        .expect("odometry topic")
        .map(|m| m.expect("decodes").message)
        .collect();
    let back = OdometrySample::from_foxglove(&odometry[0]).expect("valid");
    assert_eq!(back.frame_id, "odom");
    assert_eq!(back.body_frame_id, "pelvis");
    assert_pose_eq(&back.pose, &sample.pose);
    assert_eq!(back.linear_velocity, sample.linear_velocity);
    assert_eq!(back.angular_velocity, sample.angular_velocity);
}

/// An audit record like the one `sit_down` eval writes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
struct AuditStep {
    episode: u32,
    step: u64,
    pelvis_height_m: f32,
    reward_terms: BTreeMap<String, f32>,
    joint_torques_nm: Vec<f32>,
}

#[test]
fn json_logs_round_trip_with_derived_and_explicit_schemas() {
    let (_dir, path) = temp_path("audit.mcap");
    let schema = JsonSchema::derive::<AuditStep>("physhsi.AuditStep").expect("derivable");
    let explicit = JsonSchema::new(
        "physhsi.TrainStats",
        r#"{"type":"object","properties":{"iteration":{"type":"integer"},"mean_reward":{"type":"number"}}}"#,
    )
    .expect("valid schema");
    let steps: Vec<AuditStep> = (0..3)
        .map(|k| AuditStep {
            episode: 1,
            step: k,
            pelvis_height_m: 0.78 - 0.1 * k as f32,
            reward_terms: BTreeMap::from([
                ("sit_height".to_string(), 0.5 + k as f32),
                ("torque_penalty".to_string(), -0.01 * k as f32),
            ]),
            joint_torques_nm: vec![1.5, -2.25, k as f32],
        })
        .collect();
    let mut rec = Recorder::create(&path).expect("create");
    for (k, step) in steps.iter().enumerate() {
        rec.log_json(topics::AUDIT, StepClock::POLICY_50HZ.at(k as u64), &schema, step).expect("audit");
    }
    let stats = serde_json::json!({"iteration": 10, "mean_reward": 3.5});
    rec.log_json(topics::STATS, Time::ZERO, &explicit, &stats).expect("stats");
    let err = rec
        .log_json(topics::AUDIT, Time::ZERO, &explicit, &stats)
        .expect_err("a second schema on the audit topic");
    assert!(err.to_string().contains("physhsi.AuditStep"), "{err}");
    rec.finish().expect("finish");

    let reader = RecordingReader::open(&path).expect("open");
    let channel = reader.channel(topics::AUDIT).expect("audit channel");
    assert_eq!(channel.message_encoding, "json");
    assert_eq!(channel.schema_encoding.as_deref(), Some("jsonschema"));
    assert_eq!(reader.json_schema(topics::AUDIT).ok(), Some(schema));
    let back: Vec<AuditStep> = reader
        .json_messages::<AuditStep>(topics::AUDIT, Some("physhsi.AuditStep"))
        .expect("audit topic")
        .map(|m| m.expect("decodes").message)
        .collect();
    assert_eq!(back, steps);
    let untyped: Vec<serde_json::Value> = reader
        .json_messages(topics::STATS, None)
        .expect("stats topic")
        .map(|m| m.expect("decodes").message)
        .collect();
    assert_eq!(untyped, vec![stats]);
    let err = reader
        .json_messages::<AuditStep>(topics::AUDIT, Some("physhsi.Other"))
        .err()
        .expect("wrong schema name");
    assert!(err.to_string().contains("physhsi.Other"), "{err}");
}

#[test]
fn metadata_and_provenance_round_trip() {
    let (_dir, path) = temp_path("meta.mcap");
    let provenance = Provenance {
        tool: "physhsi".into(),
        version: "0.1.0".into(),
        command: "physhsi run sit_down --mode eval --record out.mcap".into(),
        seed: Some(1234),
        config: "[task]\nname = \"sit_down\"\n".into(),
        extra: BTreeMap::from([("checkpoint".to_string(), "ckpt_0100.bin".to_string())]),
    };
    let extra = BTreeMap::from([("envs".to_string(), "64".to_string())]);
    let mut rec = Recorder::create(&path).expect("create");
    rec.provenance(&provenance).expect("provenance");
    rec.metadata("run", &extra).expect("metadata");
    rec.finish().expect("finish");

    let reader = RecordingReader::open(&path).expect("open");
    assert_eq!(reader.provenance().ok().flatten(), Some(provenance));
    let names: Vec<&str> = reader.metadata().iter().map(|m| m.name.as_str()).collect();
    assert_eq!(names, ["provenance", "run"]);
    assert_eq!(reader.metadata()[1].entries, extra);
    assert!(reader.channels().is_empty());
}
