use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::*;

#[test]
fn state_interpolates_between_frames_by_hand() {
    let lib = two_skill_lib();
    // t = 0.025 s is data frame 1.5: joint 3 = 0.4·1.5/60 = 0.01; root x = 0.5·0.025.
    let s = lib.state(0, 0.025, false);
    assert!((s.joint_pos[3] - 0.01).abs() < 1e-6, "{}", s.joint_pos[3]);
    assert!((s.root_pos.x - 0.0125).abs() < 1e-6);
    assert!((s.lin_vel - Vec3::new(0.5, 0.0, 0.0)).norm() < 1e-3);
    assert!((s.ang_vel - Vec3::new(0.0, 0.0, 0.3)).norm() < 1e-3);
    // Times past the end clamp to the last frame.
    let end = lib.state(0, 100.0, false);
    assert!((end.time - 119.0 / 60.0).abs() < 1e-5);
}

#[test]
fn grounding_puts_the_ankles_at_the_clearance() {
    let lib = two_skill_lib();
    let raw = lib.state(0, 0.5, false);
    let g = lib.state(0, 0.5, true);
    // z − (z − h) + 0.05 = h + 0.05 with h = 0.7.
    assert!((g.root_pos.z - 0.75).abs() < 1e-6, "{}", g.root_pos.z);
    assert!((raw.root_pos.z - 0.75).abs() < 1e-6, "synthetic pelvis is at 0.75 anyway");
    let mut c = linear_clip(60);
    c.root_pos.iter_mut().skip(2).step_by(3).for_each(|z| *z += 0.3);
    let lib = MotionLib::new(vec![spec(c, "walk", 1.0, None)], LibraryOptions::default()).expect("valid");
    assert!((lib.state(0, 0.2, false).root_pos.z - 1.05).abs() < 1e-6);
    assert!((lib.state(0, 0.2, true).root_pos.z - 0.75).abs() < 1e-6);
}

#[test]
fn clip_sampling_follows_the_weights() {
    let lib = two_skill_lib();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let n = 20_000;
    let b = (0..n).filter(|_| lib.sample_clip(&mut rng, None) == 1).count();
    let share = b as f64 / n as f64;
    assert!((share - 0.75).abs() < 0.015, "share of the weight-3 clip: {share}");
    let walk = lib.skill_index("walk").expect("skill");
    assert!((0..100).all(|_| lib.sample_clip(&mut rng, Some(walk)) == 0));
    assert!(lib.skill_index("fly").unwrap_err().to_string().contains("walk"));
}

#[test]
fn rsi_times_avoid_the_skipped_range_only_when_asked() {
    let lib = two_skill_lib();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let frames: Vec<f32> = (0..5000).map(|_| lib.sample_time(&mut rng, 1) * 60.0).collect();
    assert!(
        frames.iter().all(|&f| (0.0..100.0).contains(&f)),
        "max {:?}",
        frames.iter().cloned().fold(0.0, f32::max)
    );
    let mean = frames.iter().sum::<f32>() / frames.len() as f32;
    assert!((mean - 50.0).abs() < 2.0, "uniform over [0, 100): mean {mean}");
    let opts = LibraryOptions { honour_rsi_skipped_range: false, ..LibraryOptions::default() };
    let mut b = linear_clip(240);
    b.name = "b".into();
    let lib = MotionLib::new(vec![spec(b, "sit", 1.0, Some((100.0, 10000.0)))], opts).expect("valid");
    let inside = (0..2000).filter(|_| lib.sample_time(&mut rng, 0) * 60.0 > 100.0).count();
    assert!(inside > 1000, "ignoring the range samples the tail too: {inside}");
}

#[test]
fn library_rejects_wrong_fps_and_joint_order() {
    let mut c = linear_clip(30);
    c.fps = 50.0;
    let e =
        MotionLib::new(vec![spec(c, "walk", 1.0, None)], LibraryOptions::default()).unwrap_err().to_string();
    assert!(e.contains("fps 50") && e.contains("60"), "{e}");
    let mut c = linear_clip(30);
    c.joint_names.swap(0, 1);
    let e =
        MotionLib::new(vec![spec(c, "walk", 1.0, None)], LibraryOptions::default()).unwrap_err().to_string();
    assert!(e.contains("joint 0") && e.contains("left_hip_roll_joint"), "{e}");
}
