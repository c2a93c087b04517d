//! Behaviour cloning on an env's reference actions (`learn.reference_actions`): the PPO term
//! pulls the policy mean onto the labels even against the reward, it anneals to nothing, and a
//! weight without labels is refused by name.
//!
//! The labels walk *away* from the goal (`−0.5·(g − p)`, offered by every other env), so a
//! policy that ends on them was moved there by the cloning term and not by the reward.

mod common;

use common::{PointReach, reach_config};
use physhsi_learn::config::CriticKind;
use physhsi_learn::{Matrix, Runner, VecEnv};

const GAIN: f32 = -0.5;

/// RMS difference between the trained deterministic policy and the labels on 256 fresh
/// observations, and the last iteration's logged cloning MSE.
fn train(weight: f32, anneal: usize, iterations: usize) -> (f32, f64) {
    let mut cfg = reach_config(CriticKind::Single, 4);
    cfg.reference_actions.weight = weight;
    cfg.reference_actions.anneal_iterations = anneal;
    let mut env = PointReach::new(64, true);
    env.reference_gain = Some(GAIN);
    let mut runner = Runner::new(cfg, env, None, None).unwrap();
    let logs = runner.train(iterations).unwrap();
    let last = logs.last().unwrap();
    let mut fresh = PointReach::new(256, true);
    let obs = fresh.reset(77).unwrap();
    let actions = runner.inference_policy().act(&obs.actor).unwrap();
    let labels =
        Matrix { rows: obs.actor.rows, cols: 2, data: obs.actor.data.iter().map(|x| GAIN * x).collect() };
    let sq: f32 = actions.data.iter().zip(&labels.data).map(|(a, l)| (a - l).powi(2)).sum();
    ((sq / actions.data.len() as f32).sqrt(), last.reference_action_mse)
}

#[test]
fn cloning_pulls_the_policy_onto_the_reference_actions() {
    let (cloned, mse) = train(5.0, 0, 40);
    let (free, free_mse) = train(0.0, 0, 40);
    println!("RMS to labels: cloned {cloned:.3} (logged MSE {mse:.4}), reward only {free:.3}");
    // Measured: cloned 0.05, reward only 2.1 (it heads for the goal, the labels away).
    assert!(cloned < 0.1, "the cloning term did not pull the policy onto the labels: {cloned}");
    assert!(free > 0.4, "without cloning the policy should follow the reward, not the labels: {free}");
    assert!(mse.is_finite() && mse < 0.02, "logged MSE {mse}");
    assert!(free_mse.is_nan(), "weight 0 logs no cloning MSE: {free_mse}");
}

#[test]
fn an_annealed_weight_hands_the_policy_back_to_the_reward() {
    // The weight reaches 0 after 10 of 60 iterations: the reward then moves the policy off the
    // labels again.
    let (annealed, mse) = train(5.0, 10, 60);
    println!("RMS to labels after annealing: {annealed:.3}");
    assert!(annealed > 0.4, "the policy still follows the labels after the weight reached 0: {annealed}");
    assert!(mse.is_nan(), "no cloning once annealed: {mse}");
}

#[test]
fn a_weight_without_reference_actions_is_refused_by_name() {
    let mut cfg = reach_config(CriticKind::Single, 4);
    cfg.reference_actions.weight = 1.0;
    let err =
        Runner::new(cfg, PointReach::new(8, true), None, None).err().expect("must be refused").to_string();
    assert!(err.contains("reference_actions.weight") && err.contains("no reference actions"), "{err}");
}
