//! The task environment's contract with the learner, checked on sit_down (issue 7): the
//! discriminator window across a reset (F3), blow-ups as truncations without style credit (F7),
//! and the critic reading the same feet as the actor (F8).

use physhsi_core::Profile;
use physhsi_core::config::parse_set;
use physhsi_core::env::TaskVecEnv;
use physhsi_core::learn::env::{StepOut, VecEnv};
use physhsi_core::learn::linalg::Matrix;
use physhsi_core::run::{RunSettings, build_task};
use physhsi_core::sim::RobotStateWrite;
use physhsi_core::task::NUM_JOINTS;
use physhsi_task_sit_down::SitDown;

fn env(profile: Profile, extra: &[&str]) -> Option<TaskVecEnv> {
    let assets = physhsi_assets::for_test("env_contract")?;
    let mut sets = vec!["env.num_envs=1", "env.threads=1", "observation.proprio.noise.enabled=false"];
    sets.extend_from_slice(extra);
    let sets: Vec<_> = sets.iter().map(|s| parse_set(s).unwrap()).collect();
    let mut settings = RunSettings::build(&SitDown, profile, None, &sets).unwrap();
    Some(build_task(&SitDown, &mut settings, &assets).unwrap().env)
}

fn step(env: &mut TaskVecEnv) -> StepOut {
    env.step(&Matrix::zeros(1, NUM_JOINTS)).unwrap()
}

/// F3: after a reset the window keeps the previous episode's frames (the release's rule) and
/// is reported invalid until all 10 frames belong to the new episode.
#[test]
fn the_discriminator_window_keeps_old_frames_and_is_invalid_until_refilled() {
    // 10-step episodes (0.2 s at 50 Hz), reference starts off so every episode stands.
    let Some(mut env) =
        env(Profile::Paper, &["task.episode_length_s=0.2", "task.rsi.reference_probability=0.0"])
    else {
        return;
    };
    env.reset(1).unwrap();
    let mut last = None;
    for k in 1..=10 {
        let out = step(&mut env);
        assert_eq!(out.amp_valid[0], k >= 9, "step {k} of the first episode");
        if out.dones[0] {
            last = Some(out.amp.unwrap().row(0).to_vec());
            assert_eq!(k, 10);
        }
    }
    let last = last.expect("the episode timed out at step 10");
    let frame = last.len() / 10;
    let first = step(&mut env);
    let w = first.amp.as_ref().unwrap().row(0);
    assert!(!first.amp_valid[0]);
    // [f_{T−7} … f_T, f_reset, f_1]: the oldest 8 frames are the previous window's newest 8.
    assert_eq!(&w[..8 * frame], &last[2 * frame..], "old frames were not kept");
    for k in 2..=9 {
        let out = step(&mut env);
        assert_eq!(out.amp_valid[0], k == 9, "step {k} of the second episode");
    }
}

/// F7: a blow-up is a truncation (bootstrapped), earns nothing, has an invalid window, and
/// reports the last valid observations as its terminal ones.
#[test]
fn a_blow_up_is_a_truncation_without_reward_or_style() {
    let Some(mut env) = env(Profile::Paper, &["task.rsi.reference_probability=0.0"]) else { return };
    env.reset(2).unwrap();
    let before = step(&mut env);
    assert!(!before.dones[0]);
    let w = env.world_mut(0).unwrap();
    let r = w.robot().clone();
    w.write_robot_state(&RobotStateWrite {
        root_pos: r.root_pos,
        root_rot: r.root_rot,
        lin_vel: r.lin_vel_world,
        ang_vel: r.ang_vel_world,
        q: r.q,
        qd: [500.0; NUM_JOINTS],
    })
    .unwrap();
    let out = step(&mut env);
    assert!(out.dones[0] && out.timeouts[0], "a blow-up must be a truncation");
    assert_eq!(out.episodes[0].reason, "blow_up");
    assert_eq!(out.episodes[0].success, None, "a garbage state is not graded");
    assert!(!out.amp_valid[0], "the stale window must not earn style");
    assert!(out.rewards.row(0).iter().all(|v| *v == 0.0));
    let t = &out.terminal_obs[0];
    assert_eq!(t.actor, before.obs.actor.row(0));
    assert_eq!(t.critic, before.obs.critic.row(0));
    assert_eq!(env.blowups(), 1);
}

/// F8: with the release's stale-foot quirk, the critic's proprioception shows the same
/// (one-step-old) feet as the actor's newest history frame.
#[test]
fn the_critic_sees_the_actors_feet() {
    let Some(mut env) = env(Profile::Official, &[]) else { return };
    env.reset(3).unwrap();
    for _ in 0..3 {
        let out = step(&mut env);
        let spec = env.spec();
        let (a0, _) = spec.actor_obs.find("history[t-0].end_effectors").unwrap();
        let (c0, _) = spec.critic_obs.find("clean.end_effectors").unwrap();
        assert_eq!(&out.obs.actor.row(0)[a0..a0 + 15], &out.obs.critic.row(0)[c0..c0 + 15]);
    }
}

/// F8: the release's per-task style weight reaches the official config (sitdown 0.35).
#[test]
fn the_official_sit_down_style_weight_is_the_releases() {
    let s = RunSettings::build(&SitDown, Profile::Official, None, &[]).unwrap();
    assert_eq!(s.learn.reward.style.weight(0), 0.35);
    let p = RunSettings::build(&SitDown, Profile::Paper, None, &[]).unwrap();
    assert_eq!(p.learn.reward.style.weight(0), 0.3);
    // A user's --set still wins over the task's default.
    let sets = vec![parse_set("learn.reward.style.value=0.2").unwrap()];
    let u = RunSettings::build(&SitDown, Profile::Official, None, &sets).unwrap();
    assert_eq!(u.learn.reward.style.weight(0), 0.2);
}
