//! The CI smoke run of stand_up, on the release's data: the scene and the starts are what the
//! task says (seated on the chair in the seated default pose, or in a stable sitting pose), a
//! small training run logs finite task terms, and the evaluation runs and grades episodes.

use physhsi_core::learn::env::VecEnv;
use physhsi_core::run::smoke::{smoke_evaluation, smoke_settings, smoke_train};
use physhsi_core::run::{RunSettings, build_task};
use physhsi_core::sim::DefaultPose;
use physhsi_task_stand_up::StandUp;
use physhsi_task_stand_up::rewards::{CHAIR, TARGET};

fn settings(extra: &[&str]) -> RunSettings {
    smoke_settings(&StandUp, extra)
}

/// Default starts sit on the chair: pelvis above the seat, seated joint targets, the goal 1–7 m
/// away; the observation is the paper's 12-D task block in every history slot.
#[test]
fn default_starts_are_seated_on_the_chair_with_a_goal_away_from_it() {
    let Some(assets) =
        physhsi_assets::for_test("default_starts_are_seated_on_the_chair_with_a_goal_away_from_it")
    else {
        return;
    };
    let mut s = settings(&[
        "task.rsi.reference_probability=0.0",
        "env.reset.default_root_velocity=0.0",
        "env.reset.joint_noise=0.0",
    ]);
    let mut built = build_task(&StandUp, &mut s, &assets).unwrap();
    let spec = built.env.spec().clone();
    assert!(spec.actor_obs.find("history[t-0].task.chair_rot6d").is_some(), "{:?}", spec.actor_obs);
    assert_eq!(spec.actor_obs.find("history[t-0].task.target_pos").map(|(_, l)| l), Some(3));
    assert_eq!(spec.critic_obs.find("true.target_pos").map(|(_, l)| l), Some(3));
    built.env.reset(3).unwrap();
    let model = physhsi_core::sim::G1Model::load(&assets, &Default::default()).unwrap();
    let seated = model.default_pose(DefaultPose::Seated);
    for i in 0..8 {
        let snap = built.env.snapshot(i).unwrap();
        let chair = snap.object(CHAIR).expect("a chair");
        let seat_z = chair.pose.pos.z + chair.half_extents.z;
        let above = snap.base.pos.z - seat_z;
        assert!((0.15..0.45).contains(&above), "env {i}: pelvis {above:.3} m above the seat");
        assert!((snap.base.pos - chair.pose.pos).xy().norm() < 0.05, "env {i}: pelvis over the seat centre");
        assert_eq!(snap.q_default, seated, "the seated pose is the PD target of a zero action");
        let goal = snap.object(TARGET).expect("a goal marker");
        assert!(!goal.enabled, "the marker is visual only");
        let d = (goal.pose.pos - snap.base.pos).xy().norm();
        assert!((0.9..7.1).contains(&d), "env {i}: goal {d:.2} m away");
    }
}

/// A short training run from the release's mix of starts, then the evaluation protocol.
#[test]
fn stand_up_trains_and_evaluates() {
    let Some(assets) = physhsi_assets::for_test("stand_up_trains_and_evaluates") else { return };
    let dir = tempfile::tempdir().unwrap();
    let rows = smoke_train(&StandUp, &assets, dir.path(), 4, &[]).unwrap();
    assert_eq!(rows.len(), 4);
    for row in &rows {
        let terms = row["reward_terms"].as_object().expect("reward_terms");
        for name in ["standup", "loco", "loco_near"] {
            let v = terms[name].as_f64().unwrap_or(f64::NAN);
            assert!(v.is_finite(), "reward term {name} = {v} in {row}");
        }
        // Seated starts earn part of r^standup, none of it is above its maximum of 1.
        let standup = terms["standup"].as_f64().unwrap();
        assert!(standup > 0.05 && standup <= 1.0, "standup {standup}");
    }
    let report = smoke_evaluation(&StandUp, "stand_up", &assets, dir.path(), (4, 0.5), &[]).unwrap();
    assert_eq!(report.end_reasons.values().sum::<usize>(), 4);
    assert_eq!(report.reference_start_episodes, 0);
    // Half a second from a seated start never reaches a goal 4–6 m away.
    assert_eq!(report.success_rate_mean, 0.0);
}
