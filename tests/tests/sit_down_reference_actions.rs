//! The reference actions sit_down's env offers the learner (behaviour cloning,
//! `learn.reference_actions`): an episode that re-enacts a sitDown clip gets, with every
//! observation, the action whose PD targets are the clip's next frame, so commanding them
//! replays the clip; episodes with a random chair follow no clip and offer none. The env offers
//! them only when the learner's cloning weight is on.

use physhsi_core::learn::env::{Observations, VecEnv};
use physhsi_core::learn::linalg::Matrix;
use physhsi_core::rewards::TRACKING_TERM;
use physhsi_tests::{STILL_ENVS, sit_down_env, still_sit_down_env};

const ENVS: usize = STILL_ENVS;

fn env(assets: &physhsi_assets::Assets, extra: &[&str]) -> physhsi_core::env::TaskVecEnv {
    let on = ["rewards.tracking.weight=1.0", "learn.reference_actions.weight=1.0"];
    still_sit_down_env(assets, &[&on[..], extra].concat())
}

/// Mean tracking term over `steps` control steps from sitDown reference starts, commanding
/// the offered reference actions (`replay`) or zero actions.
fn mean_tracking(assets: &physhsi_assets::Assets, replay: bool, steps: usize) -> f32 {
    let sit_clips =
        ["task.rsi.reference_probability=1.0", "task.rsi.loco_weight=0.0", "task.rsi.sit_weight=1.0"];
    let mut env = env(assets, &sit_clips);
    let column = env.spec().reward_terms.iter().position(|t| t.name == TRACKING_TERM).unwrap();
    let mut obs = env.reset(5).unwrap();
    let mut sum = 0.0;
    for _ in 0..steps {
        let labels = obs.reference_actions.as_ref().expect("sit_down has reference motions");
        assert!(labels.present.iter().all(|p| *p), "every reference start re-enacts a clip");
        let actions = if replay { labels.actions.clone() } else { Matrix::zeros(ENVS, labels.actions.cols) };
        let out = env.step(&actions).unwrap();
        sum += (0..ENVS).map(|i| out.rewards.row(i)[column]).sum::<f32>();
        obs = out.obs;
    }
    sum / (steps * ENVS) as f32
}

#[test]
fn commanding_the_reference_actions_replays_the_clip() {
    let Some(assets) = physhsi_assets::for_test("commanding_the_reference_actions_replays_the_clip") else {
        return;
    };
    // 1.5 s. Measured: replay 0.79, zero actions 0.18 (the robot sinks toward the default
    // standing pose, away from the clip's). Mutations measured: labels in joint units instead
    // of action units 0.23, labels taken 10 frames (0.2 s) ahead 0.67.
    let replay = mean_tracking(&assets, true, 75);
    let zero = mean_tracking(&assets, false, 75);
    println!("mean tracking term over 1.5 s: replay {replay:.3}, zero actions {zero:.3}");
    assert!(replay > 0.72, "replaying the offered actions should follow the clip: {replay}");
    assert!(replay > zero + 0.4, "replay {replay} vs zero actions {zero}");
}

#[test]
fn random_chairs_offer_no_reference_actions() {
    let Some(assets) = physhsi_assets::for_test("random_chairs_offer_no_reference_actions") else {
        return;
    };
    let mut env = env(&assets, &["task.rsi.reference_probability=0.0", "task.scene.mode=full"]);
    let obs: Observations = env.reset(5).unwrap();
    let labels = obs.reference_actions.expect("the task has reference motions");
    assert!(labels.present.iter().all(|p| !p), "{:?}", labels.present);
    assert!(labels.actions.data.iter().all(|v| *v == 0.0));
    // Default starts placed as a clip starts re-enact that clip.
    let mut env = env_in_distribution(&assets);
    let labels = env.reset(5).unwrap().reference_actions.unwrap();
    assert!(labels.present.iter().all(|p| *p), "{:?}", labels.present);
    // Only a learner that clones asks for them: the same scenes without the weight offer none.
    let mut plain = still_sit_down_env(
        &assets,
        &["task.rsi.reference_probability=0.0", "task.scene.mode=in_distribution"],
    );
    assert!(plain.reset(5).unwrap().reference_actions.is_none());
}

fn env_in_distribution(assets: &physhsi_assets::Assets) -> physhsi_core::env::TaskVecEnv {
    env(assets, &["task.rsi.reference_probability=0.0", "task.scene.mode=in_distribution"])
}

/// How episodes started by `extra` end when every env commands its offered reference actions
/// (open-loop replay of the clips, with the paper's noise and randomization), over at most
/// `steps` control steps: successes, ended episodes and their end reasons.
fn replay_outcomes(
    assets: &physhsi_assets::Assets,
    extra: &[&str],
    steps: usize,
) -> (usize, usize, Vec<String>) {
    let base = ["env.num_envs=64", "env.threads=2", "learn.reference_actions.weight=1.0"];
    let mut env = sit_down_env(assets, &[&base[..], extra].concat());
    // A learner reports its progress; at 0 env steps an `[env.assist]` is at full strength.
    env.set_training_progress(0);
    let mut obs = env.reset(11).unwrap();
    let mut ended = [false; 64];
    let (mut successes, mut reasons) = (0, Vec::new());
    for _ in 0..steps {
        let out = env.step(&obs.reference_actions.as_ref().unwrap().actions).unwrap();
        for ep in out.episodes.iter().filter(|ep| !std::mem::replace(&mut ended[ep.env], true)) {
            successes += usize::from(ep.success == Some(true));
            reasons.push(ep.reason.clone());
        }
        obs = out.obs;
        if ended.iter().all(|e| *e) {
            break;
        }
    }
    (successes, reasons.len(), reasons)
}

/// Replaying the clips open-loop does not sit: the labels are a trajectory in time, not a
/// feedback law (the numbers `docs/learning.md` and `BENCHMARKS.md` quote). Measured: from
/// in-distribution default starts all 64 episodes tilt over (0.86 s on average); from sitDown
/// clip states 36 of the 37 episodes that end within 12 s tilt. Ignored: ≈ 30 s in release,
/// minutes in the dev profile.
#[test]
#[ignore = "slow: cargo test --release -p physhsi-tests --test integration -- --ignored sit_down_reference_actions::"]
fn replaying_the_clips_open_loop_does_not_sit() {
    let Some(assets) = physhsi_assets::for_test("replaying_the_clips_open_loop_does_not_sit") else {
        return;
    };
    let (successes, ended, reasons) = replay_outcomes(
        &assets,
        &["task.rsi.reference_probability=0.0", "task.scene.mode=in_distribution"],
        600,
    );
    println!("in-distribution default starts: {successes} successes, {ended} ended, {reasons:?}");
    assert_eq!((successes, ended), (0, 64));
    assert!(reasons.iter().all(|r| r == "tilt"), "{reasons:?}");
    let sit_clips =
        ["task.rsi.reference_probability=1.0", "task.rsi.loco_weight=0.0", "task.rsi.sit_weight=1.0"];
    let (successes, ended, reasons) = replay_outcomes(&assets, &sit_clips, 600);
    let tilted = reasons.iter().filter(|r| *r == "tilt").count();
    println!("sitDown clip states: {successes} successes, {ended} ended, {tilted} by tilt");
    assert!(successes <= 2 && tilted * 10 >= ended * 9, "{successes} {ended} {reasons:?}");
}

/// Even held up by the upright assist at full strength (`[env.assist]` 300 N·m/rad, 5
/// N·m·s/rad, the assisted recipe's), replaying the clips open-loop does not sit from the
/// default starts: the legs' PD torques overpower the spring. Measured (760 control steps, the
/// whole 15-s episode): in-distribution default starts 0 successes, 64 of 64 tilt; sitDown clip
/// states 19 successes (27 time-outs, 36 tilts, 1 blow-up), where without the assist 1 of the
/// 37 episodes that end within 12 s succeeds. Ignored: ≈ 50 s in release.
#[test]
#[ignore = "slow: cargo test --release -p physhsi-tests --test integration -- --ignored sit_down_reference_actions::"]
fn the_upright_assist_does_not_make_the_open_loop_replay_sit() {
    let Some(assets) = physhsi_assets::for_test("the_upright_assist_does_not_make_the_open_loop_replay_sit")
    else {
        return;
    };
    let assist = [
        "env.assist.upright_stiffness=300.0",
        "env.assist.upright_damping=5.0",
        "env.assist.full_until_env_steps=1000000000",
        "env.assist.zero_at_env_steps=2000000000",
    ];
    let default_starts = ["task.rsi.reference_probability=0.0", "task.scene.mode=in_distribution"];
    let (successes, ended, reasons) =
        replay_outcomes(&assets, &[&default_starts[..], &assist[..]].concat(), 760);
    println!("assisted, in-distribution default starts: {successes} successes, {ended} ended, {reasons:?}");
    assert_eq!((successes, ended), (0, 64));
    assert!(reasons.iter().all(|r| r == "tilt"), "{reasons:?}");
    let sit_clips =
        ["task.rsi.reference_probability=1.0", "task.rsi.loco_weight=0.0", "task.rsi.sit_weight=1.0"];
    let (successes, ended, reasons) = replay_outcomes(&assets, &[&sit_clips[..], &assist[..]].concat(), 760);
    println!("assisted, sitDown clip states: {successes} successes, {ended} ended, {reasons:?}");
    assert!((10..=30).contains(&successes), "{successes} {ended} {reasons:?}");
}

/// The harness (`env.assist.harness`) at full strength carries the open-loop replay along the
/// clip: from in-distribution default starts (the chair placed as the clip places it) every
/// episode lasts to its time-out just after the longest clip (8.9 s), where the same replay
/// without it tilts over every time (above). Measured (8 envs, seed 3): with the harness 8 of 8
/// time-outs, 1 of them inside the success test (the open-loop joints do not place the pelvis
/// within 10 cm and 15°; a trained policy under the harness does in 60–85 % of its episodes,
/// BENCHMARKS.md "sit_down carried by a harness"); without it 8 of 8 tilts. With a share of
/// the harness drawn per episode (`env.assist.harness_per_episode = "uniform"`) some replays
/// stay up and others tilt (measured: 4 tilts, 4 time-outs), so a share that the slot ignored,
/// or applied to every env alike, fails here (mutation checked: with the share ignored, 8 of 8
/// time-outs).
#[test]
fn the_harness_keeps_the_open_loop_replay_up() {
    let Some(assets) = physhsi_assets::for_test("the_harness_keeps_the_open_loop_replay_up") else {
        return;
    };
    let starts = [
        "task.rsi.reference_probability=0.0",
        "task.scene.mode=in_distribution",
        "task.episode_length_s=9.5",
        "learn.reference_actions.weight=1.0",
    ];
    let harness = [
        "env.assist.harness=[2000.0, 200.0, 500.0, 10.0]",
        "env.assist.full_until_env_steps=1000000000",
        "env.assist.zero_at_env_steps=2000000000",
    ];
    let outcomes = |sets: &[&str]| {
        let mut env = still_sit_down_env(&assets, sets);
        env.set_training_progress(0);
        let mut obs = env.reset(3).unwrap();
        let mut ended = [false; ENVS];
        let mut out_of = Vec::new();
        for _ in 0..480 {
            let out = env.step(&obs.reference_actions.as_ref().unwrap().actions).unwrap();
            for ep in out.episodes.iter().filter(|ep| !std::mem::replace(&mut ended[ep.env], true)) {
                out_of.push((ep.success == Some(true), ep.reason.clone()));
            }
            obs = out.obs;
        }
        out_of
    };
    let carried = outcomes(&[&starts[..], &harness[..]].concat());
    let alone = outcomes(&starts);
    let drawn =
        outcomes(&[&starts[..], &harness[..], &["env.assist.harness_per_episode=\"uniform\""]].concat());
    println!("with the harness: {carried:?}\nwithout: {alone:?}\nat a share drawn per episode: {drawn:?}");
    let ends = |o: &[(bool, String)], reason: &str| o.iter().filter(|(_, r)| r == reason).count();
    assert_eq!(ends(&carried, "time_out"), ENVS, "the harness should keep every replay up: {carried:?}");
    assert_eq!(ends(&alone, "tilt"), ENVS, "without it every replay tilts over: {alone:?}");
    // Each episode's share of the harness is its own: the weakly held replays tilt, the
    // strongly held ones stay up.
    assert!(
        ends(&drawn, "tilt") > 0 && ends(&drawn, "time_out") > 0,
        "a share drawn per episode should keep some replays up and let others fall: {drawn:?}"
    );
}
