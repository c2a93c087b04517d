//! The CI smoke run of lie_down, on the release's data: default starts meet a bed away from the
//! robot, the observation is the 9-D bed block, a small training run logs finite task terms,
//! and the evaluation runs and grades episodes.

use physhsi_core::learn::env::VecEnv;
use physhsi_core::run::smoke::{smoke_evaluation, smoke_settings, smoke_train};
use physhsi_core::run::{RunSettings, build_task};
use physhsi_task_lie_down::LieDown;
use physhsi_task_lie_down::scene::{BED, bed_seat};

fn settings(extra: &[&str]) -> RunSettings {
    smoke_settings(&LieDown, extra)
}

/// Default starts stand in the default pose with the bed's footprint at least 0.5 m away, its
/// lying surface 0.2–0.5 m high; the task block is the bed's position and 6-D rotation.
#[test]
fn default_starts_stand_clear_of_the_bed() {
    let Some(assets) = physhsi_assets::for_test("default_starts_stand_clear_of_the_bed") else { return };
    let mut s = settings(&["task.rsi.reference_probability=0.0", "env.reset.default_root_velocity=0.0"]);
    let mut built = build_task(&LieDown, &mut s, &assets).unwrap();
    let spec = built.env.spec().clone();
    assert_eq!(
        spec.actor_obs.find("history[t-0].task.bed_pos").map(|(_, l)| l),
        Some(3),
        "{:?}",
        spec.actor_obs
    );
    assert_eq!(spec.actor_obs.find("history[t-0].task.bed_rot6d").map(|(_, l)| l), Some(6));
    built.env.reset(4).unwrap();
    for i in 0..8 {
        let snap = built.env.snapshot(i).unwrap();
        let bed = snap.object(BED).expect("a bed");
        let (point, _) = bed_seat(&snap).unwrap();
        assert!((0.2..=0.5).contains(&point.z), "env {i}: lying surface at {:.3} m", point.z);
        // The box reaches the ground.
        assert!((bed.pose.pos.z - bed.half_extents.z).abs() < 1e-4, "env {i}: the bed floats");
        let local = bed.pose.rot.inverse() * (snap.base.pos - bed.pose.pos);
        let outside = (local.x.abs() - bed.half_extents.x)
            .max(0.0)
            .hypot((local.y.abs() - bed.half_extents.y).max(0.0));
        assert!(outside >= 0.5 - 1e-4, "env {i}: the robot is {outside:.2} m from the bed");
    }
}

/// A short training run from the release's mix of starts, then the evaluation protocol.
#[test]
fn lie_down_trains_and_evaluates() {
    let Some(assets) = physhsi_assets::for_test("lie_down_trains_and_evaluates") else { return };
    let dir = tempfile::tempdir().unwrap();
    // Every reset a lieDown clip state: some start seated or lying on the bed.
    let clips = ["task.rsi.reference_probability=1.0", "task.rsi.loco_weight=0.0"];
    let rows = smoke_train(&LieDown, &assets, dir.path(), 4, &clips).unwrap();
    assert_eq!(rows.len(), 4);
    let (mut sit, mut lie, mut stage) = (0.0, 0.0, 0.0);
    for row in &rows {
        let terms = row["reward_terms"].as_object().expect("reward_terms");
        for name in ["loco", "sit", "lie"] {
            let v = terms[name].as_f64().unwrap_or(f64::NAN);
            assert!(v.is_finite(), "reward term {name} = {v} in {row}");
        }
        sit += terms["sit"].as_f64().unwrap();
        lie += terms["lie"].as_f64().unwrap();
        stage += row["info"]["lying_stage"].as_f64().unwrap();
    }
    // Clip starts begin next to or on the bed: r_sit is earned, and the starts past a clip's
    // seated moment begin in the lying stage, which the env hands to the reward terms
    // (`Snapshot::stage`): the lying terms are earned too.
    assert!(sit > 0.0, "no r_sit in {rows:?}");
    assert!(stage > 0.0 && lie > 0.0, "lying stage {stage}, lying terms {lie}");
    let report = smoke_evaluation(&LieDown, "lie_down", &assets, dir.path(), (4, 0.5), &[]).unwrap();
    assert_eq!(report.end_reasons.values().sum::<usize>(), 4);
    assert_eq!(report.reference_start_episodes, 0);
    // Every episode but a blown-up one is graded by the success test.
    assert_eq!(report.graded_episodes, 4 - report.end_reasons.get("blow_up").copied().unwrap_or(0));
    // Half a second from a standing start ≥ 0.9 m from the bed never lies on it.
    assert_eq!(report.success_rate_mean, 0.0);
}
