//! Issue 17 item 3: the simulated robot's perception in the loop. A G1 held at its start pose
//! with a chair ahead: drifting odometry and rendered head-camera frames go through the tag
//! detector and the coarse-to-fine estimator, and the localization the runtime reads places the
//! chair relative to the pelvis within centimetres once its tag is in view, and where the
//! operator's coarse position put it (0.25–0.35 m off) while it is not.

use physhsi_core::deploy::PerceptionConfig;
use physhsi_core::deploy::robot::Localization;
use physhsi_core::deploy::sim_sensors::SimSensors;
use physhsi_core::env::{StepMemory, capture};
use physhsi_core::task::{EstimateState, Pose, Snapshot};
use physhsi_math::{Quat, Vec3, heading};
use physhsi_sim::{G1Model, ModelOptions, SimConfig, World};
use std::time::Duration;

fn model() -> Option<std::sync::Arc<G1Model>> {
    let assets = physhsi_assets::for_test("deploy_perception")?;
    Some(G1Model::load(&assets, &ModelOptions::default()).unwrap())
}

/// A world with the robot at its default standing pose at the origin facing +x, held there,
/// and a chair seat 0.45 m high whose centre is `distance` m ahead, turned by `yaw`.
fn scene(model: &std::sync::Arc<G1Model>, distance: f32, yaw: f32) -> (World, Snapshot) {
    let mut world = World::new(model.clone(), &SimConfig::default()).unwrap();
    world
        .add_static_box("chair", Vec3::new(0.2, 0.2, 0.01), Vec3::new(distance, 0.0, 0.44), yaw_quat(yaw))
        .unwrap();
    world.reset_to_default();
    world.set_root_fixed(true);
    let s = capture(&world, &StepMemory::at_reset(&world), 0);
    (world, s)
}

fn yaw_quat(yaw: f32) -> Quat {
    Quat::from_axis_angle(&nalgebra::Vector3::z_axis(), yaw)
}

/// The localization after `seconds` of the sensors at 50 Hz on the held robot.
fn localize(world: &World, s: &Snapshot, seconds: f32, seed: u64) -> (Localization, (u64, u64, u64)) {
    let mut sensors = SimSensors::new(&PerceptionConfig::default(), seed).unwrap();
    sensors.start(world, s, &["chair".to_string()]).unwrap();
    for _ in 0..(seconds * 50.0).round() as usize {
        sensors.step(0.02, &Pose::new(s.base.pos, s.base.rot), &s.links.torso).unwrap();
    }
    (sensors.localization(Duration::ZERO).unwrap().expect("odometry has arrived"), sensors.counts())
}

/// The chair's estimated position and heading relative to the pelvis, against the truth.
fn errors(loc: &Localization, s: &Snapshot) -> (EstimateState, f32, f32) {
    let chair = loc.objects.iter().find(|o| o.name == "chair").expect("the chair is localized");
    let truth = s.object("chair").unwrap();
    let estimated = loc.pelvis.rot.inverse_transform_vector(&(chair.pose.pos - loc.pelvis.pos));
    let true_rel = s.base.rot.inverse_transform_vector(&(truth.pose.pos - s.base.pos));
    let yaw_est = heading(&chair.pose.rot) - heading(&loc.pelvis.rot);
    let yaw_true = heading(&truth.pose.rot) - heading(&s.base.rot);
    let dyaw =
        (yaw_est - yaw_true + std::f32::consts::PI).rem_euclid(std::f32::consts::TAU) - std::f32::consts::PI;
    (chair.estimate.expect("a perception estimate"), (estimated - true_rel).norm(), dyaw.abs())
}

#[test]
fn a_chair_whose_tag_faces_the_camera_is_localized_within_centimetres() {
    let Some(model) = model() else { return };
    // Facing the robot: the seat's front face (+x of the chair) points back at the origin.
    let (world, s) = scene(&model, 1.2, std::f32::consts::PI);
    let (loc, (frames, rendered, detections)) = localize(&world, &s, 1.5, 3);
    let (state, position, yaw) = errors(&loc, &s);
    println!(
        "facing: {state:?}, error {position:.4} m, {:.2}°, frames {frames}, rendered {rendered}, detections {detections}",
        yaw.to_degrees()
    );
    assert_eq!(state, EstimateState::Fine);
    assert!(detections >= frames - 1 && frames >= 13, "{frames} frames, {detections} detections");
    assert!(position < 0.03, "fine position error {position} m");
    assert!(yaw < 3f32.to_radians(), "fine heading error {}°", yaw.to_degrees());
    // One seed fixes the noise of the odometry, the coarse offset and the images.
    assert_eq!(localize(&world, &s, 1.5, 3).0, loc);
}

#[test]
fn a_chair_whose_tag_faces_away_stays_at_the_operators_coarse_position() {
    let Some(model) = model() else { return };
    let (world, s) = scene(&model, 1.2, 0.0);
    let (loc, (frames, rendered, detections)) = localize(&world, &s, 1.5, 3);
    let (state, position, _) = errors(&loc, &s);
    println!("facing away: {state:?}, error {position:.4} m, frames {frames}, rendered {rendered}");
    assert_eq!(state, EstimateState::Coarse);
    assert_eq!((rendered, detections), (0, 0), "a tag facing away is never rendered");
    // The coarse offset is 0.25–0.35 m; 1.5 s of odometry drift adds about a centimetre.
    assert!((0.22..0.38).contains(&position), "coarse position error {position} m");
    // The coarse estimate carries no orientation: the identity of the odometry's start frame.
    let chair = loc.objects.iter().find(|o| o.name == "chair").unwrap();
    assert!(heading(&chair.pose.rot).abs() < 0.05, "{:?}", chair.pose.rot);
}

/// The seat-front tag (0.22 m high) is below the head camera's view (40° down) within about
/// 0.8 m: such a chair is never rendered with its tag in the image and stays at the coarse
/// position, though it faces the robot (BENCHMARKS.md "perception in the loop": half the
/// in-distribution chairs start that close).
#[test]
fn a_chair_too_close_for_its_tag_to_be_in_view_stays_coarse() {
    let Some(model) = model() else { return };
    let (world, s) = scene(&model, 0.5, std::f32::consts::PI);
    let (loc, (_, rendered, detections)) = localize(&world, &s, 1.5, 3);
    assert_eq!((rendered, detections), (0, 0));
    assert_eq!(errors(&loc, &s).0, EstimateState::Coarse);
    let (world, s) = scene(&model, 0.9, std::f32::consts::PI);
    assert_eq!(errors(&localize(&world, &s, 1.5, 3).0, &s).0, EstimateState::Fine);
}

/// The robot's pelvis at the origin turned to `yaw`, and its torso as the held pose has it
/// relative to the pelvis, turned a further 0.15 rad about the waist (so the camera is not where
/// a neutral waist would put it).
fn turned(s: &Snapshot, yaw: f32) -> (Pose, Pose) {
    let pelvis = Pose::new(s.base.pos, yaw_quat(yaw) * s.base.rot).to_isometry();
    let start = Pose::new(s.base.pos, s.base.rot).to_isometry();
    let torso_rel = start.inverse() * s.links.torso.to_isometry();
    let waist = nalgebra::Isometry3::rotation(nalgebra::Vector3::z() * 0.15);
    (Pose::from_isometry(&pelvis), Pose::from_isometry(&(pelvis * waist * torso_rel)))
}

/// The sensor log of an episode re-runs offline to the node's own estimate: the G1 sees the
/// chair's tag for 1.2 s with its waist turned, then turns away (frames without an image follow,
/// and the estimate is propagated). `physhsi perception replay --object chair` on the log must
/// end where the node ended (same state; the same chair pose within 0.1 mm and 0.1 mrad), and the
/// log holds one camera pose per frame the node took and one image per frame rendered.
#[test]
fn a_rehearsals_sensor_log_replays_to_the_nodes_estimate() {
    use physhsi_record::messages::{FrameTransform, RawImage};
    use physhsi_record::{RecordingReader, topics};
    use physhsi_sensors::replay::{ReplayArgs, replay};
    let Some(model) = model() else { return };
    let (world, s) = scene(&model, 1.2, std::f32::consts::PI);
    let dir = tempfile::tempdir().unwrap();
    let mut sensors = SimSensors::new(&PerceptionConfig::default(), 5).unwrap();
    sensors.start(&world, &s, &["chair".to_string()]).unwrap();
    sensors.record_inputs(dir.path().to_path_buf()).unwrap();
    for k in 0..100 {
        let t = k as f32 * 0.02;
        let (pelvis, torso) = turned(&s, if t < 1.2 { 0.0 } else { 1.5 * (t - 1.2) });
        sensors.step(0.02, &pelvis, &torso).unwrap();
    }
    let node = sensors.localization(Duration::ZERO).unwrap().unwrap();
    let (frames, rendered, detections) = sensors.counts();
    sensors.finish_recording().unwrap();
    let chair = node.objects.iter().find(|o| o.name == "chair").unwrap();
    assert_eq!(chair.estimate, Some(EstimateState::Propagated), "turned away at the end");
    assert!(detections > 5 && rendered < frames, "{frames} frames, {rendered} rendered, {detections} seen");

    let log = dir.path().join("perception_001.mcap");
    let reader = RecordingReader::open(&log).unwrap();
    assert_eq!(
        reader.messages::<FrameTransform>(topics::CAMERA_POSE_IN_BASE).unwrap().count() as u64,
        frames
    );
    assert_eq!(reader.messages::<RawImage>(topics::CAMERA_IMAGE).unwrap().count() as u64, rendered);
    let out = dir.path().join("estimates.mcap");
    let args = ReplayArgs::parse(&log, &["--object", "chair", "--out", out.to_str().unwrap()]).unwrap();
    let estimates = replay(&args).unwrap();
    let (_, last) = estimates.last().unwrap();
    assert_eq!(last.state, EstimateState::Propagated);
    assert!(estimates.iter().any(|(_, e)| e.state == EstimateState::Fine));
    let replayed = node.pelvis.to_isometry() * last.pose;
    let (node_pose, replayed) = (chair.pose.to_isometry(), Pose::from_isometry(&replayed));
    let dp = (replayed.pos - chair.pose.pos).norm();
    let da = replayed.rot.angle_to(&node_pose.rotation);
    assert!(dp < 1e-4 && da < 1e-4, "replay {:?} vs node {:?}: {dp} m, {da} rad", replayed, chair.pose);
    // A log is named for its object: any other name says which ones it tracks.
    let e = replay(&ReplayArgs { object: Some("bed".into()), ..args }).unwrap_err().to_string();
    assert!(e.contains("bed") && e.contains("chair"), "{e}");
}
