//! Issue 17 item 1: the deploy runtime builds the policy's input with training's builder. On
//! the same states, the actor input built from what a robot reports (joint state, IMU, the
//! localization; end effectors by forward kinematics) equals the training env's, value for
//! value, with the noise that only training adds switched off; and its layout is the policy's.

use physhsi_core::Profile;
use physhsi_core::config::parse_set;
use physhsi_core::deploy::robot::{Localization, LocalizedObject, RemoteButtons, RobotReading};
use physhsi_core::learn::env::VecEnv;
use physhsi_core::learn::linalg::Matrix;
use physhsi_core::run::deploy::DeployKit;
use physhsi_core::run::{RunSettings, build_task};
use physhsi_core::task::{Pose, SceneSet, Snapshot, Task};
use physhsi_task_sit_down::SitDown;
use std::time::Duration;

fn settings() -> RunSettings {
    let mut sets = SitDown.evaluation_overrides(SceneSet::InDistribution);
    sets.extend(
        [
            "env.num_envs=1",
            "observation.proprio.noise.enabled=false",
            "task.mask.coarse_offset_xy=0.0",
            "task.mask.coarse_offset_z=0.0",
            "task.mask.position_noise=0.0",
            "task.mask.rotation_noise_deg=0.0",
            "task.mask.rotation_offset_deg=0.0",
        ]
        .iter()
        .map(|s| s.to_string()),
    );
    let sets: Vec<_> = sets.iter().map(|s| parse_set(s).unwrap()).collect();
    RunSettings::build(&SitDown, Profile::Paper, None, &sets).unwrap()
}

/// What a robot and its localization would report in state `s`.
fn as_robot(s: &Snapshot) -> (RobotReading, Localization) {
    let reading = RobotReading {
        received: Duration::ZERO,
        q: s.q,
        qd: s.qd,
        tau_est: s.tau,
        imu_rot: s.base.rot,
        gyro: s.base.ang_vel_local(),
        buttons: RemoteButtons::default(),
    };
    let objects = s
        .objects
        .iter()
        .filter(|o| o.enabled)
        .map(|o| LocalizedObject {
            name: o.name.clone(),
            pose: o.pose,
            half_extents: o.half_extents,
            estimate: None,
        })
        .collect();
    (reading, Localization { received: Duration::ZERO, pelvis: Pose::new(s.base.pos, s.base.rot), objects })
}

#[test]
fn the_deploy_input_equals_the_training_input_on_the_same_states() {
    let Some(assets) = physhsi_assets::for_test("deploy_input") else { return };
    let mut settings = settings();
    let mut built = build_task(&SitDown, &mut settings, &assets).unwrap();
    let mut kit = DeployKit::new(&SitDown, &settings, &assets).unwrap();
    let mut input = kit.input().unwrap();
    assert_eq!(input.schema(), built.env.spec().actor_obs, "deploy and training layouts differ");
    input.reset();
    let mut obs = built.env.reset(5).unwrap();
    // Twelve steps with a small fixed action: the history fills and the robot moves.
    let action: Vec<f32> = (0..29).map(|j| 0.05 * ((j % 5) as f32 - 2.0)).collect();
    let schema = input.schema();
    let name_at = |k: usize| {
        let mut start = 0;
        for sl in &schema.slices {
            if k < start + sl.len {
                return format!("{}[{}]", sl.name, k - start);
            }
            start += sl.len;
        }
        String::new()
    };
    let mut worst = 0.0f32;
    for step in 0..12 {
        let s = built.env.snapshot(0).unwrap();
        let (r, loc) = as_robot(&s);
        let deployed = input.observe(&r, Some(&loc));
        let trained = obs.actor.row(0);
        assert_eq!(deployed.len(), trained.len());
        for (k, (a, b)) in deployed.iter().zip(trained).enumerate() {
            assert!(
                (a - b).abs() < 2e-4,
                "step {step}, value {k} ({}): deploy {a} vs training {b}",
                name_at(k)
            );
            worst = worst.max((a - b).abs());
        }
        let a: [f32; 29] = std::array::from_fn(|j| action[j]);
        input.acted(&a);
        let out = built.env.step(&Matrix { rows: 1, cols: 29, data: action.clone() }).unwrap();
        assert!(!out.dones[0], "the episode ended at step {step}");
        obs = out.obs;
    }
    eprintln!("largest deploy/training difference: {worst:e}");
}

/// A perception estimate reaches the policy relative to the pelvis as the localization has it:
/// the same estimate in an odometry frame turned and moved against the IMU's (drift) gives the
/// same input; and it bypasses the task's training-time mask, which a true pose goes through
/// (here with the mask's noise on, so the two differ).
#[test]
fn an_estimate_reaches_the_policy_relative_to_the_pelvis_whatever_the_odometry_frame() {
    use physhsi_core::task::EstimateState;
    let Some(assets) = physhsi_assets::for_test("deploy_input_estimates") else { return };
    let mut settings = settings();
    let mut built = build_task(&SitDown, &mut settings, &assets).unwrap();
    built.env.reset(5).unwrap();
    let s = built.env.snapshot(0).unwrap();
    let (r, truth) = as_robot(&s);
    let estimated = |loc: &Localization| Localization {
        objects: loc
            .objects
            .iter()
            .map(|o| LocalizedObject { estimate: Some(EstimateState::Fine), ..o.clone() })
            .collect(),
        ..loc.clone()
    };
    // The odometry frame: the world turned by 0.3 rad about z and shifted.
    let drift = nalgebra::Isometry3::new(
        nalgebra::Vector3::new(0.4, -0.2, 0.0),
        nalgebra::Vector3::new(0.0, 0.0, 0.3),
    );
    let moved = |p: &Pose| Pose::from_isometry(&(drift * p.to_isometry()));
    let mut drifted = estimated(&truth);
    drifted.pelvis = moved(&drifted.pelvis);
    for o in &mut drifted.objects {
        o.pose = moved(&o.pose);
    }
    // The mask's noise on: a true pose going through it changes the input.
    let noisy_mask = RunSettings::build(
        &SitDown,
        Profile::Paper,
        None,
        &[parse_set("task.mask.position_noise=0.05").unwrap()],
    )
    .unwrap();
    let input_for = |loc: &Localization| {
        let mut kit = DeployKit::new(&SitDown, &noisy_mask, &assets).unwrap();
        let mut input = kit.input().unwrap();
        input.reset();
        input.observe(&r, Some(loc))
    };
    let reference = input_for(&estimated(&truth));
    let worst = reference.iter().zip(input_for(&drifted)).map(|(a, b)| (a - b).abs()).fold(0.0, f32::max);
    assert!(worst < 1e-4, "the odometry frame changed the input by {worst}");
    let masked = input_for(&truth);
    let differs = reference.iter().zip(&masked).filter(|(a, b)| (*a - *b).abs() > 1e-3).count();
    assert!(differs > 0, "a true pose went through no mask noise, or the estimate did");
}
