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
use physhsi_core::run::RunSettings;
use physhsi_task_sit_down::SitDown;
use physhsi_tests::still_sit_down_env;

/// The tracking term column and the step output of 8 envs after one control step with zero
/// actions, from noise-free starts; the column is `None` when the env declares no such term.
fn one_step(assets: &physhsi_assets::Assets, extra: &[&str]) -> (Option<usize>, StepOut) {
    let mut env = still_sit_down_env(assets, extra);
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
    // The limit reads the clip by itself: without the tracking reward term it still ends them.
    let (_, out) = one_step(&assets, &[&strict[1..], &sit_clips[..]].concat());
    assert_eq!(out.episodes.iter().filter(|e| e.reason == "tracking_lost").count(), 8);
    let (_, out) = one_step(
        &assets,
        &[&strict[..], &["task.rsi.reference_probability=0.0", "task.scene.mode=full"]].concat(),
    );
    assert!(out.episodes.is_empty(), "{:?}", out.episodes);
    // Without the limit nothing ends after one step.
    let (_, out) = one_step(&assets, &[&["rewards.tracking.weight=1.0"][..], &sit_clips[..]].concat());
    assert!(out.episodes.is_empty(), "{:?}", out.episodes);
}

/// A staged run through the public API: a run without the term, a warm-started stage that adds
/// it (which `--resume` refuses: the reward terms differ), and the paper's evaluation of the
/// stage's policy, whose env has no tracking term.
#[test]
fn a_tracking_stage_warm_starts_from_a_plain_run_and_evaluates_without_the_term() {
    use physhsi_core::run::eval::{EvalPlan, evaluate};
    use physhsi_core::run::train::{TrainPlan, latest_checkpoint, train};
    use physhsi_core::task::{SceneSet, Task};
    let Some(assets) = physhsi_assets::for_test("a_tracking_stage_warm_starts_from_a_plain_run") else {
        return;
    };
    let small = |extra: &[&str]| {
        let mut sets = vec![
            "env.num_envs=8",
            "learn.steps_per_env=8",
            "learn.ppo.minibatches=2",
            "learn.ppo.epochs=1",
            "learn.networks.actor_hidden=[32]",
            "learn.networks.critic_hidden=[32]",
            "learn.amp.hidden=[32]",
            "learn.save_every=0",
            "task.episode_length_s=1.0",
        ];
        sets.extend_from_slice(extra);
        let sets: Vec<_> = sets.iter().map(|s| parse_set(s).unwrap()).collect();
        RunSettings::build(&SitDown, Profile::Paper, None, &sets).unwrap()
    };
    let plan = |dir: &std::path::Path, warm_start: Option<std::path::PathBuf>| TrainPlan {
        out_dir: dir.to_path_buf(),
        iterations: Some(2),
        resume: None,
        warm_start,
        time_limit: None,
        record: None,
    };
    let plain = tempfile::tempdir().unwrap();
    train(&SitDown, small(&[]), &assets, &plan(plain.path(), None)).unwrap();
    let plain_ck = latest_checkpoint(plain.path()).unwrap();

    let tracking = ["rewards.tracking.weight=1.0", "env.reference_max_pelvis_error=0.5"];
    let stage = tempfile::tempdir().unwrap();
    let mut resumed = plan(stage.path(), None);
    resumed.resume = Some(plain_ck.clone());
    let err = train(&SitDown, small(&tracking), &assets, &resumed).unwrap_err().to_string();
    assert!(err.contains("different env declaration"), "{err}");
    train(&SitDown, small(&tracking), &assets, &plan(stage.path(), Some(plain_ck))).unwrap();
    let log = std::fs::read_to_string(stage.path().join("train.jsonl")).unwrap();
    let first: serde_json::Value = serde_json::from_str(log.lines().next().unwrap()).unwrap();
    assert_eq!(first["iteration"], 0, "a warm start is a fresh run");
    assert!(first["reward_terms"][TRACKING_TERM].as_f64().is_some_and(f64::is_finite), "{first}");

    let eval_plan = EvalPlan {
        checkpoint: latest_checkpoint(stage.path()).unwrap(),
        episodes: 2,
        seeds: 1,
        scenes: "in_distribution".into(),
        starts: "default".into(),
        out_dir: stage.path().join("eval"),
        record: None,
    };
    let eval_settings = small(
        &SitDown
            .evaluation_overrides(SceneSet::InDistribution)
            .iter()
            .map(String::as_str)
            .collect::<Vec<_>>(),
    );
    let report = evaluate(&SitDown, "sit_down", eval_settings, &assets, &eval_plan).unwrap();
    assert_eq!(report.end_reasons.values().sum::<usize>(), 2);

    // A recipe's early termination on the clip is a training shaping, not the protocol's:
    // evaluated with a 5 cm limit, no episode ends as `tracking_lost`.
    let strict: Vec<String> = SitDown
        .evaluation_overrides(SceneSet::InDistribution)
        .into_iter()
        .chain(["env.reference_max_pelvis_error=0.05".to_string()])
        .collect();
    let strict_settings = small(&strict.iter().map(String::as_str).collect::<Vec<_>>());
    let strict_plan = EvalPlan { episodes: 4, out_dir: stage.path().join("eval_strict"), ..eval_plan };
    let report = evaluate(&SitDown, "sit_down", strict_settings, &assets, &strict_plan).unwrap();
    assert_eq!(report.end_reasons.values().sum::<usize>(), 4);
    assert!(!report.end_reasons.contains_key("tracking_lost"), "{:?}", report.end_reasons);
}
