//! The G1 model read from the shared URDF: joint order, gains, limits, masses, frames.
#![allow(clippy::approx_constant)] // URDF limits are written with 4–6 decimals, e.g. 0.5236

use physhsi_sim::{DefaultPose, G1Model, Link, ModelOptions, NUM_JOINTS};

#[test]
fn joints_follow_joint_id_order_with_spec_gains_and_limits() {
    let assets = physhsi_assets::assets_or_skip!();
    let m = G1Model::load(&assets, &ModelOptions::default()).unwrap();
    let names: Vec<&str> = m.joints().iter().map(|j| j.name.as_str()).collect();
    assert_eq!(names.len(), NUM_JOINTS);
    assert_eq!(names[0], "left_hip_pitch_joint");
    assert_eq!(names[12], "waist_yaw_joint");
    assert_eq!(names[28], "right_wrist_yaw_joint");
    let j = |n: &str| &m.joints()[m.joint_index(n).unwrap()];
    // spec §1.2 torque limits and §10 position limits
    assert_eq!(j("left_hip_roll_joint").effort, 139.0);
    assert_eq!(j("right_knee_joint").effort, 139.0);
    assert_eq!(j("waist_roll_joint").effort, 35.0);
    assert_eq!(j("left_wrist_pitch_joint").effort, 5.0);
    assert!((j("left_knee_joint").lower + 0.087267).abs() < 1e-5);
    assert!((j("right_hip_roll_joint").upper - 0.5236).abs() < 1e-4);
    assert_eq!((j("left_knee_joint").kp, j("left_knee_joint").kd), (300.0, 4.0));
    assert_eq!((j("left_wrist_yaw_joint").kp, j("left_wrist_yaw_joint").kd), (20.0, 0.5));
    let d = m.default_pose(DefaultPose::Standing);
    assert_eq!((d[0], d[3], d[4], d[16], d[23], d[18]), (-0.1, 0.3, -0.2, 0.1, -0.1, 1.2));
    let s = m.default_pose(DefaultPose::Seated);
    assert_eq!((s[0], s[7], s[14], s[24]), (-1.2, -0.2, 0.6, 0.7));
}

#[test]
fn total_mass_and_fixed_frames_match_the_urdf() {
    let assets = physhsi_assets::assets_or_skip!();
    let m = G1Model::load(&assets, &ModelOptions::default()).unwrap();
    // spec §10: total URDF mass ≈ 33.34 kg (fixed-joint links merged, not lost)
    assert!((m.total_mass() - 33.34).abs() < 0.05, "{}", m.total_mass());
    let q = m.default_pose(DefaultPose::Standing);
    let (p, _) = m.link_pose_in_pelvis(Link::PelvisContact, &q);
    assert!((p - physhsi_math::Vec3::new(0.0, 0.0, -0.15)).norm() < 1e-6, "{p:?}");
    // mid360 = torso + (0.0002835, 0.00003, 0.41618); waist joints at 0 put the torso frame at
    // pelvis + (−0.0039635, 0, 0.044)
    let zero = [0.0; NUM_JOINTS];
    let (h, _) = m.link_pose_in_pelvis(Link::Mid360, &zero);
    let expect = physhsi_math::Vec3::new(-0.0039635 + 0.0002835, 0.00003, 0.044 + 0.41618);
    assert!((h - expect).norm() < 1e-5, "{h:?}");
}

#[test]
fn feet_rest_near_the_ground_at_the_default_height() {
    let assets = physhsi_assets::assets_or_skip!();
    let m = G1Model::load(&assets, &ModelOptions::default()).unwrap();
    let low = m.lowest_point_in_pelvis(&m.default_pose(DefaultPose::Standing));
    // release: pelvis at 0.8 m is the default standing height, i.e. soles ≈ 0.8 m below
    assert!((-0.82..-0.72).contains(&low), "lowest collision point {low} m below the pelvis");
    eprintln!("lowest point below pelvis at default pose: {low}");
}

/// A broken joint order file is named with the line and what was expected; a short one says how
/// many joints it has.
#[test]
fn a_bad_joint_order_file_is_named() {
    let assets = physhsi_assets::assets_or_skip!();
    let dir = std::env::temp_dir().join(format!("physhsi-joint-order-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let skipped = dir.join("skipped.txt");
    std::fs::write(&skipped, "0 left_hip_pitch_joint\n2 left_hip_roll_joint\n").unwrap();
    let err =
        G1Model::from_files(&assets.g1_urdf(), &skipped, &ModelOptions::default()).unwrap_err().to_string();
    assert!(
        err.contains("skipped.txt") && err.contains("line 2") && err.contains("expected index 1"),
        "{err}"
    );
    let short = dir.join("short.txt");
    std::fs::write(&short, "0 left_hip_pitch_joint\n").unwrap();
    let err =
        G1Model::from_files(&assets.g1_urdf(), &short, &ModelOptions::default()).unwrap_err().to_string();
    assert!(err.contains("short.txt") && err.contains("expected 29 joints, found 1"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}
