//! Cross-check with the official Python MCAP readers: they must decode every message we write.
//!
//! Ignored by default (needs Python with `mcap` and `mcap-protobuf-support`). Run with
//! `pip install mcap mcap-protobuf-support` and
//! `PHYSHSI_MCAP_PYTHON=python3 cargo test -p physhsi-record --test python -- --ignored`.

use nalgebra::{Isometry3, Vector3};
use physhsi_record::{
    Color, Entity, ImageFormat, JsonSchema, OdometrySample, PinholeIntrinsics, Primitive, Provenance,
    Recorder, Shape, StepClock, Transform, topics,
};

#[test]
#[ignore = "needs Python with the mcap packages; see the module docs"]
fn python_mcap_decodes_the_recording() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("cross.mcap");
    let clock = StepClock::POLICY_50HZ;
    let schema = JsonSchema::new("physhsi.Audit", r#"{"type":"object"}"#).expect("schema");
    let mut rec = Recorder::create(&path).expect("create");
    rec.provenance(&Provenance {
        tool: "physhsi".into(),
        version: "0.1.0".into(),
        seed: Some(99),
        ..Provenance::default()
    })
    .expect("provenance");
    let box_entity = Entity::new("box", "world").with(Primitive::new(
        Shape::Box { size: Vector3::new(0.3, 0.2, 0.25) },
        Isometry3::translation(1.0, 0.0, 0.125),
        Color::CARDBOARD,
    ));
    let intrinsics = PinholeIntrinsics { width: 4, height: 2, fx: 2.0, fy: 2.0, cx: 2.0, cy: 1.0 };
    for step in 0..10_u64 {
        let t = clock.at(step);
        let pelvis = Isometry3::translation(0.01 * step as f32, 0.0, 0.78);
        rec.frame_transforms(topics::TF, t, &[Transform::new("world", "pelvis", &pelvis)]).expect("tf");
        rec.scene_snapshot(topics::SCENE, t, std::slice::from_ref(&box_entity)).expect("scene");
        rec.mono8_image(topics::CAMERA_IMAGE, t, "cam", 4, 2, &[0, 1, 2, 3, 4, 5, 6, 7]).expect("image");
        rec.compressed_image(
            topics::CAMERA_IMAGE_COMPRESSED,
            t,
            "cam",
            ImageFormat::Jpeg,
            &[0xFF, 0xD8, 0xFF, 0xD9],
        )
        .expect("jpeg");
        rec.camera_calibration(topics::CAMERA_CALIBRATION, t, "cam", &intrinsics).expect("calibration");
        rec.pose(topics::OBJECT_ESTIMATE, t, "pelvis", &pelvis).expect("pose");
        rec.poses("/trajectory", t, "world", &[pelvis, pelvis]).expect("poses");
        rec.odometry(
            topics::ODOMETRY,
            t,
            &OdometrySample {
                frame_id: "odom".into(),
                body_frame_id: "pelvis".into(),
                pose: pelvis,
                linear_velocity: Vector3::new(0.5, 0.0, 0.0),
                angular_velocity: Vector3::zeros(),
            },
        )
        .expect("odometry");
        rec.log_json(topics::AUDIT, t, &schema, &serde_json::json!({"step": step})).expect("json");
    }
    rec.finish().expect("finish");

    let python = std::env::var("PHYSHSI_MCAP_PYTHON").unwrap_or_else(|_| "python3".into());
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/python_check.py");
    let output = std::process::Command::new(&python).arg(script).arg(&path).output().expect("python runs");
    assert!(output.status.success(), "python failed: {}", String::from_utf8_lossy(&output.stderr));
    let summary: serde_json::Value = serde_json::from_slice(&output.stdout).expect("python prints JSON");
    println!("{summary:#}");
    assert!(summary["library"].as_str().expect("library").starts_with("physhsi-record/"), "{summary}");
    assert_eq!(summary["metadata"]["provenance"]["seed"], "99");
    let expected = [
        (topics::TF, "foxglove.FrameTransforms"),
        (topics::SCENE, "foxglove.SceneUpdate"),
        (topics::CAMERA_IMAGE, "foxglove.RawImage"),
        (topics::CAMERA_IMAGE_COMPRESSED, "foxglove.CompressedImage"),
        (topics::CAMERA_CALIBRATION, "foxglove.CameraCalibration"),
        (topics::OBJECT_ESTIMATE, "foxglove.PoseInFrame"),
        ("/trajectory", "foxglove.PosesInFrame"),
        (topics::ODOMETRY, "foxglove.Odometry"),
        (topics::AUDIT, "physhsi.Audit"),
    ];
    for (topic, schema_name) in expected {
        let entry = &summary["topics"][topic];
        assert_eq!(entry["schema"], schema_name, "{topic}: {entry}");
        assert_eq!(entry["count"], 10, "{topic}: {entry}");
    }
    let first_tf = &summary["topics"][topics::TF]["first"]["transforms"][0];
    assert_eq!(first_tf["child_frame_id"], "pelvis");
    let z = first_tf["translation"]["z"].as_f64().expect("z");
    assert!((z - 0.78).abs() < 1e-6, "{first_tf}");
    let cube = &summary["topics"][topics::SCENE]["first"]["entities"][0]["cubes"][0];
    assert!((cube["size"]["x"].as_f64().expect("x") - 0.3).abs() < 1e-6, "{cube}");
    let image = &summary["topics"][topics::CAMERA_IMAGE]["first"];
    assert_eq!((image["width"].as_u64(), image["encoding"].as_str()), (Some(4), Some("mono8")));
    assert_eq!(summary["topics"][topics::AUDIT]["first"]["step"], 0);
}
