//! The CI smoke run of carry_box, on the release's data: default starts put the box on its
//! platform away from the robot and it settles there, the observation is the 15-D box block in
//! every history slot, a small training run logs finite task terms, and the evaluation grades
//! episodes and reports the pick-up stage's rate.

use physhsi_core::learn::env::VecEnv;
use physhsi_core::run::smoke::{smoke_evaluation, smoke_settings, smoke_train};
use physhsi_core::run::{RunSettings, build_task};
use physhsi_task_carry_box::CarryBox;
use physhsi_task_carry_box::scene::{BOX, GOAL, START_PLATFORM, TARGET_PLATFORM};

fn settings(extra: &[&str]) -> RunSettings {
    smoke_settings(&CarryBox, extra)
}

/// Default starts: the box ≥ 0.7 m from the robot on its platform, 2 cm above it, the goal
/// half a box above the target platform; after half a second of standing the box rests on its
/// platform, upright.
#[test]
fn default_starts_put_the_box_on_its_platform_and_it_settles_there() {
    let Some(assets) =
        physhsi_assets::for_test("default_starts_put_the_box_on_its_platform_and_it_settles_there")
    else {
        return;
    };
    let mut s = settings(&["task.rsi.reference_probability=0.0", "env.reset.default_root_velocity=0.0"]);
    let mut built = build_task(&CarryBox, &mut s, &assets).unwrap();
    let spec = built.env.spec().clone();
    for (name, len) in [("box_pos", 3), ("box_rot6d", 6), ("box_size", 3), ("goal_pos", 3)] {
        for slot in ["t-0", "t-4"] {
            let key = format!("history[{slot}].task.{name}");
            assert_eq!(spec.actor_obs.find(&key).map(|(_, l)| l), Some(len), "{key} in {:?}", spec.actor_obs);
        }
    }
    built.env.reset(11).unwrap();
    let n = built.env.num_envs();
    let mut starts = Vec::new();
    for i in 0..n {
        let snap = built.env.snapshot(i).unwrap();
        let (b, p, t, g) = (
            snap.object(BOX).unwrap(),
            snap.object(START_PLATFORM).unwrap(),
            snap.object(TARGET_PLATFORM).unwrap(),
            snap.object(GOAL).unwrap(),
        );
        assert!(p.enabled && !g.enabled, "env {i}: the platform shows, the goal marker never collides");
        let gap = (b.pose.pos.z - b.half_extents.z) - (p.pose.pos.z + p.half_extents.z);
        assert!((gap - 0.02).abs() < 1e-4, "env {i}: the box starts {gap:.3} m above its platform");
        let d = (b.pose.pos - snap.base.pos).xy().norm();
        assert!(d >= 0.7 - 1e-4, "env {i}: the box is {d:.2} m from the robot");
        let under_goal = g.pose.pos.z - b.half_extents.z - (t.pose.pos.z + t.half_extents.z);
        assert!(under_goal.abs() < 1e-4, "env {i}: the goal is {under_goal:.3} m above its platform's top");
        starts.push(b.pose.pos.z);
    }
    let zero = physhsi_core::learn::linalg::Matrix::zeros(n, 29);
    for _ in 0..25 {
        built.env.step(&zero).unwrap();
    }
    for (i, z0) in starts.iter().enumerate() {
        let snap = built.env.snapshot(i).unwrap();
        if built.env.last_episode_ends().iter().any(|e| e.env == i) {
            continue;
        }
        let b = snap.object(BOX).unwrap();
        let drop = z0 - b.pose.pos.z;
        assert!((0.01..0.03).contains(&drop), "env {i}: the box dropped {drop:.3} m");
        assert!(b.lin_vel.norm() < 0.05, "env {i}: the box still moves at {:.3} m/s", b.lin_vel.norm());
    }
}

/// A short training run from pickUp clip starts, then the evaluation protocol with the pick-up
/// stage's rate beside the success rate.
#[test]
fn carry_box_trains_and_evaluates() {
    let Some(assets) = physhsi_assets::for_test("carry_box_trains_and_evaluates") else { return };
    let dir = tempfile::tempdir().unwrap();
    let clips =
        ["task.rsi.reference_probability=1.0", "task.rsi.loco_weight=0.0", "task.rsi.carry_with_weight=0.0"];
    let rows = smoke_train(&CarryBox, &assets, dir.path(), 4, &clips).unwrap();
    assert_eq!(rows.len(), 4);
    let (mut carry, mut pick) = (0.0, 0.0);
    for row in &rows {
        let terms = row["reward_terms"].as_object().expect("reward_terms");
        for name in ["loco", "carry", "pick", "put"] {
            let v = terms[name].as_f64().unwrap_or(f64::NAN);
            assert!(v.is_finite(), "reward term {name} = {v} in {row}");
        }
        carry += terms["carry"].as_f64().unwrap();
        pick += terms["pick"].as_f64().unwrap();
    }
    // pickUp starts begin with the box within reach: r_carry and r_pick are earned.
    assert!(carry > 0.0 && pick > 0.0, "carry {carry}, pick {pick}");
    let report = smoke_evaluation(&CarryBox, "carry_box", &assets, dir.path(), (4, 0.5), &[]).unwrap();
    assert_eq!(report.end_reasons.values().sum::<usize>(), 4);
    assert_eq!(report.reference_start_episodes, 0);
    let blown = report.end_reasons.get("blow_up").copied().unwrap_or(0);
    assert_eq!(report.graded_episodes, 4 - blown);
    // Half a second from a standing start ≥ 0.99 m from the box neither lifts nor places it.
    assert_eq!(report.success_rate_mean, 0.0);
    let picked = &report.stage_success_rates["picked_up"];
    assert_eq!(picked.per_seed, [0.0]);
    // From carryWith clip states the box starts in the hands: every graded episode has reached
    // the pick-up stage, and the report says so.
    let carried =
        ["task.rsi.reference_probability=1.0", "task.rsi.loco_weight=0.0", "task.rsi.pick_up_weight=0.0"];
    let report = smoke_evaluation(&CarryBox, "carry_box", &assets, dir.path(), (4, 0.5), &carried).unwrap();
    assert_eq!(report.reference_start_episodes, 4);
    assert_eq!(report.stage_success_rates["picked_up"].per_seed, [1.0], "{:?}", report.end_reasons);
}

/// Starts with the box in the hands (carryWith clip states) fit the box between them: without
/// the fit every such start blew up within a step (rapier's kick out of the overlap).
#[test]
fn carried_starts_fit_the_box_to_the_hands_and_do_not_blow_up() {
    let Some(assets) = physhsi_assets::for_test("carried_starts_fit_the_box_to_the_hands_and_do_not_blow_up")
    else {
        return;
    };
    let mut s = settings(&[
        "env.num_envs=16",
        "task.rsi.reference_probability=1.0",
        "task.rsi.loco_weight=0.0",
        "task.rsi.pick_up_weight=0.0",
    ]);
    let mut built = build_task(&CarryBox, &mut s, &assets).unwrap();
    built.env.reset(5).unwrap();
    for i in 0..16 {
        let snap = built.env.snapshot(i).unwrap();
        assert!(!snap.object(START_PLATFORM).unwrap().enabled, "env {i}: a carried box has no platform");
    }
    let zero = physhsi_core::learn::linalg::Matrix::zeros(16, 29);
    let mut blow_ups = 0;
    for _ in 0..10 {
        built.env.step(&zero).unwrap();
        blow_ups += built.env.last_episode_ends().iter().filter(|e| e.reason == "blow_up").count();
    }
    assert_eq!(blow_ups, 0);
}
