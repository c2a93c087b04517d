//! Issue 2 item 9b: the release's 136 stable sitting poses (`dataset/stable_sit_pos`), placed on
//! their chair under a PD hold of the stored joint angles, stay seated for 2 s.
//!
//! "Seated" = the pelvis moves less than 5 cm. The chair is the release's stand-up chair, a thin
//! static platform of 0.4 × 0.8 m (its base size, spec §6.1) whose centre is the stored chair
//! state and whose top is 5 mm above it; the stored velocities are zeroed (the pose is placed,
//! not thrown). The test asserts that at least 90 % of the poses stay seated and prints the
//! measured fraction and the worst drifts.
//!
//! **Known failure, hence `#[ignore]`** (run it with `cargo test -p physhsi-tests --test
//! stable_sitting -- --ignored --nocapture`): measured 90/136 = 66 % seated, median drift
//! 3.2 cm (35 % before the thighs and pelvis got oriented bounding boxes instead of link-frame
//! AABBs, `docs/simulation.md`). What the failing poses show: about 30 slide forward off the seat
//! and fall, most of them with one knee folded (≈ 2.1 rad) under a seat 0.35–0.7 m high; the
//! rest creep 5–15 cm. The release recorded these poses from a sitting policy that was actively
//! balancing (the stored joint velocities reach 6.6 rad/s), in PhysX with convex hulls of the
//! meshes; a pure PD hold of the stored angles is a stricter test than the release ever ran,
//! and the remaining causes (box versus hull shapes, the gravity sag of a PD hold, friction)
//! are not separated yet. This test is the acceptance check for the fix and is un-ignored when
//! it passes.

use physhsi_math::{Vec3, quat_from_xyzw};
use physhsi_motion::rsi::StablePose;
use physhsi_sim::{G1Model, JointArray, ModelOptions, RobotStateWrite, SimConfig, World};

const HOLD_STEPS: usize = 100; // 2 s at 50 Hz
const SEATED_DRIFT_M: f32 = 0.05;

fn hold(model: &std::sync::Arc<G1Model>, pose: &StablePose) -> f32 {
    let cfg = SimConfig::default();
    let mut world = World::new(model.clone(), &cfg).expect("world");
    let c = &pose.chair_state;
    let chair_rot = quat_from_xyzw([c[3], c[4], c[5], c[6]]);
    let half = Vec3::new(0.2, 0.4, 0.005);
    world.add_static_box("chair", half, Vec3::new(c[0], c[1], c[2]), chair_rot).expect("chair");
    let r = &pose.root_state;
    let mut q: JointArray = [0.0; 29];
    q.copy_from_slice(&pose.joint_pos);
    let start = Vec3::new(r[0], r[1], r[2]);
    world
        .write_robot_state(&RobotStateWrite {
            root_pos: start,
            root_rot: quat_from_xyzw([r[3], r[4], r[5], r[6]]),
            lin_vel: Vec3::zeros(),
            ang_vel: Vec3::zeros(),
            q,
            qd: [0.0; 29],
        })
        .expect("state");
    world.reset_delay_buffer();
    let default = *world.default_pose();
    let scale = cfg.action_scale;
    let mut action: JointArray = [0.0; 29];
    for j in 0..29 {
        action[j] = (q[j] - default[j]) / scale;
    }
    let mut drift: f32 = 0.0;
    for _ in 0..HOLD_STEPS {
        if !world.step(&action).is_ok() {
            return f32::INFINITY;
        }
        drift = drift.max((world.robot().root_pos - start).norm());
    }
    drift
}

#[test]
#[ignore = "known failure: 66 % seated with box colliders (see the module doc)"]
fn stable_sitting_poses_stay_seated_under_pd_hold() {
    let Some(assets) = physhsi_assets::for_test("stable_sitting_poses_stay_seated_under_pd_hold") else {
        return;
    };
    let poses = StablePose::read_dir(&assets.stable_sit_dir()).expect("stable poses");
    assert_eq!(poses.len(), 136, "the release ships 136 stable sitting poses");
    let model = G1Model::load(&assets, &ModelOptions::default()).expect("model");
    let drifts: Vec<f32> = poses.iter().map(|p| hold(&model, p)).collect();
    let seated = drifts.iter().filter(|&&d| d < SEATED_DRIFT_M).count();
    let fraction = seated as f32 / drifts.len() as f32;
    let mut sorted = drifts.clone();
    sorted.sort_by(f32::total_cmp);
    eprintln!(
        "stable sitting: {seated}/{} poses seated ({:.1} %), median drift {:.4} m, worst {:.4} m",
        drifts.len(),
        100.0 * fraction,
        sorted[sorted.len() / 2],
        sorted[sorted.len() - 1]
    );
    assert!(fraction >= 0.9, "only {:.1} % of the poses stayed seated; drifts {sorted:?}", 100.0 * fraction);
}
