//! Proof that PPO learns (issue items 7a and 7c): the point-mass reaching toy is solved with a
//! symmetric single critic, an asymmetric single critic and an asymmetric dual critic.
//!
//! Returns are in composed-reward units (paper composition: 0.7 × (−distance − 0.01·effort) per
//! step, 25 steps). Threshold: mean episode return of the last 5 of 60 iterations > −8 (the
//! untrained policy gets ≈ −20, measured −19.6 to −21.1; trained runs measured −4.1 to −4.3) and
//! a mean goal distance < 0.15 after 24 deterministic steps on 256 fresh envs (measured
//! 0.004–0.008).

mod common;

use common::{PointReach, reach_config, reach_distance};
use physhsi_learn::Runner;
use physhsi_learn::config::CriticKind;

fn solve(asymmetric: bool, critic: CriticKind) {
    let cfg = reach_config(critic, 3);
    let mut runner = Runner::new(cfg, PointReach::new(64, asymmetric), None, None).unwrap();
    let logs = runner.train(60).unwrap();
    let first = logs[0].episode_return;
    let last: f64 = logs[logs.len() - 5..].iter().map(|l| l.episode_return).sum::<f64>() / 5.0;
    // Deterministic evaluation on fresh envs: distance after a full episode.
    let dist = reach_distance(&runner.inference_policy(), asymmetric);
    println!(
        "asymmetric {asymmetric} {critic:?}: first return {first:.2}, last {last:.2}, final distance {dist:.3}"
    );
    assert!(first < -12.0, "the untrained policy should fail (return {first})");
    assert!(last > -8.0, "PPO did not solve the task: return {last}");
    assert!(dist < 0.15, "deterministic policy ends {dist} from the goal");
}

#[test]
fn ppo_solves_point_reaching() {
    solve(false, CriticKind::Single);
}

#[test]
fn asymmetric_critic_solves_point_reaching() {
    solve(true, CriticKind::Single);
}

#[test]
fn asymmetric_dual_critic_solves_point_reaching() {
    solve(true, CriticKind::Dual);
}
