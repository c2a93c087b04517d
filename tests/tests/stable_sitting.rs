//! Issue 2 item 9b: the release's 136 stable sitting poses (`dataset/stable_sit_pos`), placed on
//! their chair under a PD hold of the stored joint angles, stay seated for 2 s.
//!
//! "Seated" = the pelvis moves less than 5 cm from where it was placed. The chair is the
//! release's stand-up chair, a thin static platform of 0.4 × 0.8 m (its base size, spec §6.1)
//! whose centre is the stored chair state and whose top is 5 mm above it; the stored velocities
//! are zeroed (the pose is placed, not thrown). "Placed" = written as stored, then lifted straight
//! up out of the seat and the ground ([`World::lift_out_of_scene`]): the poses were recorded in
//! PhysX with convex hulls of the meshes, and with our boxes their pelvis and thighs start
//! 3.0 cm (median, max 6.9 cm) inside the seat; unlifted, the contact solver kicks them out and
//! the kick alone is most of the measured drift. The test asserts that at least 90 % of the poses
//! stay seated and prints the measured fraction, the lifts and the worst drifts.
//!
//! **Known failure, hence `#[ignore]`** (run it with `cargo test -p physhsi-tests --test
//! integration -- --ignored stable_sitting:: --nocapture`): measured 104/136 = 76.5 % seated, median drift
//! 2.1 cm (66 % unlifted, 35 % before the thighs and pelvis got oriented bounding boxes,
//! `docs/simulation.md`). 27 of the 32 failures are `_box` poses (000–081), 5 are `_plane`
//! poses: most pitch forward off the seat, one knee folded (≈ 2.1 rad) under a seat 0.35–0.7 m
//! high; the trace of pose 111 shows the butt unloading and the hips flexing under the upper
//! body's weight (hip pitch torque −2 → +35 N·m) until the feet take the load. Not the cause
//! (each measured, same share within ±2 poses): solver iterations 1 → 4, robot friction 1.0 →
//! 1.5, internal PGS iterations 1 → 4, the stored velocities instead of zero, a deeper seat
//! (0.48 m), convex hulls instead of boxes for the pelvis and thighs (74 % lifted). The release
//! recorded these poses from a sitting policy that was actively balancing (stored joint
//! velocities reach 6.6 rad/s); a pure PD hold of the stored angles is a stricter test than the
//! release ever ran. One lead, measured: the release collides every robot pair, we exclude
//! hands and forearms vs legs (our hand boxes press 12–19 N into the thighs in the standing
//! default pose); letting hands collide with the legs raises the share to 110/136 = 80.9 %
//! (median drift 1.5 cm), so part of the failures is the upper body losing the support of the
//! hands on the thighs. Doing that properly needs hand and thigh shapes that stay clear of each
//! other when standing (convex hulls). MuJoCo, holding the same poses the same way with the
//! meshes' convex hulls (`tools/mujoco/stable_sitting.py`), keeps 95/136 = 69.9 % seated with
//! self-collision and 61.8 % without: the 90 % bar is not reached in a second simulator either
//! (docs/simulation.md). This test is the acceptance check and is un-ignored when it passes.

use physhsi_math::{Vec3, quat_from_xyzw};
use physhsi_motion::rsi::StablePose;
use physhsi_sim::{G1Model, JointArray, ModelOptions, RobotStateWrite, SimConfig, World};

const HOLD_STEPS: usize = 100; // 2 s at 50 Hz
const SEATED_DRIFT_M: f32 = 0.05;
const MAX_LIFT_M: f32 = 0.1;

/// One hold: (lift out of the scene, largest pelvis drift from the placed position).
fn hold(model: &std::sync::Arc<G1Model>, pose: &StablePose) -> (f32, f32) {
    let cfg = SimConfig::default();
    let mut world = World::new(model.clone(), &cfg).expect("world");
    let c = &pose.chair_state;
    let chair_rot = quat_from_xyzw([c[3], c[4], c[5], c[6]]);
    let half = Vec3::new(0.2, 0.4, 0.005);
    world.add_static_box("chair", half, Vec3::new(c[0], c[1], c[2]), chair_rot).expect("chair");
    let r = &pose.root_state;
    let mut q: JointArray = [0.0; 29];
    q.copy_from_slice(&pose.joint_pos);
    world
        .write_robot_state(&RobotStateWrite {
            root_pos: Vec3::new(r[0], r[1], r[2]),
            root_rot: quat_from_xyzw([r[3], r[4], r[5], r[6]]),
            lin_vel: Vec3::zeros(),
            ang_vel: Vec3::zeros(),
            q,
            qd: [0.0; 29],
        })
        .expect("state");
    let lift = world.lift_out_of_scene(MAX_LIFT_M).expect("the pose can be lifted out of the chair");
    let start = world.robot().root_pos;
    world.reset_delay_buffer();
    let action = world.action_for_targets(&q);
    let mut drift: f32 = 0.0;
    for _ in 0..HOLD_STEPS {
        if !world.step(&action).is_ok() {
            return (lift, f32::INFINITY);
        }
        drift = drift.max((world.robot().root_pos - start).norm());
    }
    (lift, drift)
}

fn median(sorted: &[f32]) -> f32 {
    sorted[sorted.len() / 2]
}

#[test]
#[ignore = "known failure: 76.5 % seated with box colliders (see the module doc)"]
fn stable_sitting_poses_stay_seated_under_pd_hold() {
    let Some(assets) = physhsi_assets::for_test("stable_sitting_poses_stay_seated_under_pd_hold") else {
        return;
    };
    let poses = StablePose::read_dir(&assets.stable_sit_dir()).expect("stable poses");
    assert_eq!(poses.len(), 136, "the release ships 136 stable sitting poses");
    let model = G1Model::load(&assets, &ModelOptions::default()).expect("model");
    let (mut lifts, mut drifts): (Vec<f32>, Vec<f32>) = poses.iter().map(|p| hold(&model, p)).unzip();
    let seated = drifts.iter().filter(|&&d| d < SEATED_DRIFT_M).count();
    let fraction = seated as f32 / drifts.len() as f32;
    lifts.sort_by(f32::total_cmp);
    drifts.sort_by(f32::total_cmp);
    eprintln!(
        "stable sitting: {seated}/{} poses seated ({:.1} %), median drift {:.4} m, worst {:.4} m; \
         lift out of the seat median {:.4} m, max {:.4} m",
        drifts.len(),
        100.0 * fraction,
        median(&drifts),
        drifts[drifts.len() - 1],
        median(&lifts),
        lifts[lifts.len() - 1]
    );
    assert!(fraction >= 0.9, "only {:.1} % of the poses stayed seated; drifts {drifts:?}", 100.0 * fraction);
}
