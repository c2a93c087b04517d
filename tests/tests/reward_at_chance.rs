//! Issue 7, F2: with the discriminator at chance, staying alive must not cost reward.
//!
//! A policy that only holds the default pose with the initial exploration noise (action
//! `σ_init·ε`) is run on sit_down with the paper profile's effective defaults; every step is
//! scored as the learner scores it — the env channel composed by the run's
//! [`RewardComposer`] (termination penalty included) plus the style channel at the style reward
//! an undecided discriminator gives (logit 0). If that per-step mean were negative, every step
//! alive would cost reward and ending the episode early would be optimal (what the 2-hour run
//! learned). The measured per-term means are printed (`--nocapture`).

use physhsi_core::Profile;
use physhsi_core::config::parse_set;
use physhsi_core::learn::env::VecEnv;
use physhsi_core::learn::linalg::Matrix;
use physhsi_core::learn::losses::style_reward;
use physhsi_core::learn::reward::RewardComposer;
use physhsi_core::run::{RunSettings, build_task};
use physhsi_task_sit_down::SitDown;
use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};

/// Mean per-step reward (and the mean of every weighted term) of the noisy standing policy.
fn standing_reward(extra: &[&str], steps: usize) -> (f32, Vec<(String, f32)>) {
    let assets =
        physhsi_assets::for_test("standing_reward_at_chance_is_not_negative").expect("checked by caller");
    let mut sets: Vec<_> =
        ["env.num_envs=16", "env.threads=1"].iter().map(|s| parse_set(s).unwrap()).collect();
    sets.extend(extra.iter().map(|s| parse_set(s).unwrap()));
    let mut settings = RunSettings::build(&SitDown, Profile::Paper, None, &sets).unwrap();
    let mut built = build_task(&SitDown, &mut settings, &assets).unwrap();
    let spec = built.env.spec();
    let learn = &settings.learn;
    let composer = RewardComposer::new(&learn.reward, &spec).unwrap();
    let (a_env, a_style) = composer.channel_coefs(learn.reward.style.weight(0));
    let chance = style_reward(learn.amp.objective, 0.0);
    let sigma = learn.networks.init_std;
    let n = built.env.num_envs();
    built.env.reset(3).unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let (mut total, mut count) = (0.0f64, 0usize);
    let mut per_term = vec![0.0f64; spec.reward_terms.len()];
    for _ in 0..steps {
        let data = (0..n * spec.action_dim)
            .map(|_| {
                let e: f64 = StandardNormal.sample(&mut rng);
                sigma * e as f32
            })
            .collect();
        let out = built.env.step(&Matrix { rows: n, cols: spec.action_dim, data }).unwrap();
        for e in 0..n {
            let terms = out.rewards.row(e);
            let r_env = composer.env_reward(terms, out.dones[e] && !out.timeouts[e]);
            total += (a_env * r_env + a_style * chance) as f64;
            for (acc, w) in per_term.iter_mut().zip(composer.weighted_terms(terms)) {
                *acc += (a_env * w) as f64;
            }
            count += 1;
        }
    }
    let names = spec.reward_terms.iter().map(|t| t.name.clone());
    (total as f32 / count as f32, names.zip(per_term.iter().map(|v| *v as f32 / count as f32)).collect())
}

#[test]
fn standing_reward_at_chance_is_not_negative() {
    if physhsi_assets::for_test("standing_reward_at_chance_is_not_negative").is_none() {
        return;
    }
    let (mean, terms) = standing_reward(&[], 100);
    println!("paper defaults: mean reward per step {mean:.4}; weighted terms {terms:?}");
    assert!(mean >= 0.0, "a standing policy with D at chance loses {mean} per step: dying would be optimal");
}

/// The measurement behind the paper profile's choices (run with `-- --ignored --nocapture`):
/// the per-step reward at chance for several exploration σ, torque-limit weights and the
/// literal style-weight start of the old ramp.
#[test]
#[ignore]
fn reward_at_chance_over_the_levers() {
    if physhsi_assets::for_test("reward_at_chance_over_the_levers").is_none() {
        return;
    }
    for extra in [
        vec!["learn.networks.init_std=1.0"],
        vec!["learn.networks.init_std=0.5"],
        vec!["learn.networks.init_std=0.3"],
        vec!["learn.networks.init_std=1.0", "rewards.regularization.torque_limits=-0.03"],
        vec!["learn.networks.init_std=1.0", "learn.reward.style.value=0.1"],
        vec!["learn.networks.init_std=0.5", "learn.reward.style.value=0.1"],
    ] {
        let (mean, terms) = standing_reward(&extra, 100);
        let big: Vec<_> = terms.iter().filter(|(_, v)| v.abs() > 1e-3).collect();
        println!("{extra:?}: {mean:+.4} per step; terms beyond 1e-3: {big:?}");
    }
}
