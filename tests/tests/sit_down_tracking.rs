//! The reference-tracking shaping term (`[rewards.tracking]`) on sit_down: absent at weight 0
//! (the paper), and when on, it follows the sitDown clip each episode re-enacts: from a
//! reference-state start the clip's pelvis, placed relative to the chair, is where the robot is
//! (the term near its maximum), while episodes with a random chair follow no clip and earn 0;
//! and the early termination when the pelvis strays from the clip's.

use physhsi_core::Profile;
use physhsi_core::config::parse_set;
use physhsi_core::learn::env::{StepOut, VecEnv};
use physhsi_core::learn::linalg::Matrix;
use physhsi_core::rewards::TRACKING_TERM;
use physhsi_core::run::{RunSettings, build_task};
use physhsi_task_sit_down::SitDown;

/// The tracking term column and the step output of 8 envs after one control step with zero
/// actions, from noise-free starts; the column is `None` when the env declares no such term.
fn one_step(assets: &physhsi_assets::Assets, extra: &[&str]) -> (Option<usize>, StepOut) {
    let mut sets = vec![
        "env.num_envs=8",
        "env.threads=1",
        "env.reset.default_root_velocity=0.0",
        "env.reset.reference_root_velocity=0.0",
        "env.reset.joint_noise=0.0",
    ];
    sets.extend_from_slice(extra);
    let sets: Vec<_> = sets.iter().map(|s| parse_set(s).unwrap()).collect();
    let mut settings = RunSettings::build(&SitDown, Profile::Paper, None, &sets).unwrap();
    let mut env = build_task(&SitDown, &mut settings, assets).unwrap().env;
    let column = env.spec().reward_terms.iter().position(|t| t.name == TRACKING_TERM);
    env.reset(3).unwrap();
    let out = env.step(&Matrix::zeros(8, env.spec().action_dim)).unwrap();
    (column, out)
}

/// The tracking term of the 8 envs after one step, `None` without the term.
fn tracking_after_one_step(assets: &physhsi_assets::Assets, extra: &[&str]) -> Option<Vec<f32>> {
    let (column, out) = one_step(assets, extra);
    let column = column?;
    Some((0..8).map(|i| out.rewards.row(i)[column]).collect())
}

#[test]
fn the_tracking_term_follows_the_clip_each_episode_re_enacts() {
    let Some(assets) = physhsi_assets::for_test("the_tracking_term_follows_the_clip_each_episode_re_enacts")
    else {
        return;
    };
    assert!(tracking_after_one_step(&assets, &[]).is_none(), "weight 0 must leave the term out");

    let on = "rewards.tracking.weight=1.0";
    let from_clips = tracking_after_one_step(
        &assets,
        &[on, "task.rsi.reference_probability=1.0", "task.rsi.loco_weight=0.0", "task.rsi.sit_weight=1.0"],
    )
    .unwrap();
    // One step after a noise-free reference start: the pelvis within millimetres of the clip's
    // (root part ≈ 1), the joints pulled a little toward the default pose by the zero action
    // (pose part 0.6-1); a wrong placement relative to the chair would leave the root part
    // near 0 and the value at most 0.6.
    assert!(from_clips.iter().all(|v| *v > 0.75), "{from_clips:?}");

    let random_chairs =
        tracking_after_one_step(&assets, &[on, "task.rsi.reference_probability=0.0", "task.scene.mode=full"])
            .unwrap();
    assert!(random_chairs.iter().all(|v| *v == 0.0), "no clip to follow: {random_chairs:?}");

    // Default-pose starts placed as a clip starts follow that clip: the pelvis is where the
    // clip's is, the standing default pose is not the clip's, so the value is positive but lower.
    let in_distribution = tracking_after_one_step(
        &assets,
        &[on, "task.rsi.reference_probability=0.0", "task.scene.mode=in_distribution"],
    )
    .unwrap();
    assert!(in_distribution.iter().all(|v| (0.3..0.8).contains(v)), "{in_distribution:?}");
}

/// `env.reference_max_pelvis_error` ends an episode that follows a clip once the pelvis is that
/// far from the clip's (here 0.1 mm: after one step every tracked episode has drifted that far),
/// and never one that follows no clip.
#[test]
fn losing_the_clip_ends_the_episode() {
    let Some(assets) = physhsi_assets::for_test("losing_the_clip_ends_the_episode") else { return };
    let strict = ["rewards.tracking.weight=1.0", "env.reference_max_pelvis_error=0.0001"];
    let sit_clips =
        ["task.rsi.reference_probability=1.0", "task.rsi.loco_weight=0.0", "task.rsi.sit_weight=1.0"];
    let (_, out) = one_step(&assets, &[&strict[..], &sit_clips[..]].concat());
    let reasons: Vec<&str> = out.episodes.iter().map(|e| e.reason.as_str()).collect();
    assert_eq!(reasons, vec!["tracking_lost"; 8]);
    let (_, out) = one_step(
        &assets,
        &[&strict[..], &["task.rsi.reference_probability=0.0", "task.scene.mode=full"]].concat(),
    );
    assert!(out.episodes.is_empty(), "{:?}", out.episodes);
    // Without the limit nothing ends after one step.
    let (_, out) = one_step(&assets, &[&["rewards.tracking.weight=1.0"][..], &sit_clips[..]].concat());
    assert!(out.episodes.is_empty(), "{:?}", out.episodes);
}
