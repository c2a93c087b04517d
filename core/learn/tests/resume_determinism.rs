//! Bit-exact resume (2 k + resume 2 k env steps = 4 k env steps) and bit-identical training for
//! 1 and 2 rayon threads; bad checkpoints give clear errors.

mod common;

use common::{Circle, CircleExpert, PointReach, circle_config, reach_config};
use physhsi_learn::config::CriticKind;
use physhsi_learn::{IterationLog, Runner};

fn comparable(logs: &[IterationLog]) -> String {
    let mut logs = logs.to_vec();
    for l in &mut logs {
        l.env_steps_per_s = 0.0;
        l.time_split = Default::default();
    }
    serde_json::to_string(&logs).unwrap()
}

/// AMP, replay buffer, observation normalizers, dual critic and L2C2 all on, so every piece of
/// state must survive the checkpoint. 8 envs × 25 steps = 200 env steps per iteration.
fn resume_config() -> physhsi_learn::LearnConfig {
    let mut cfg = circle_config(0.5, 21);
    cfg.steps_per_env = 25;
    cfg.save_every = 0;
    cfg.amp.replay_capacity = 300;
    cfg.networks.normalize_obs = true;
    cfg
}

#[test]
fn two_k_plus_resumed_two_k_steps_equal_four_k_steps_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    let mut straight =
        Runner::new(resume_config(), Circle::new(8), Some(Box::new(CircleExpert)), None).unwrap();
    let all = straight.train(20).unwrap();
    assert_eq!(straight.state.env_steps, 4000);

    let mut first = Runner::new(
        resume_config(),
        Circle::new(8),
        Some(Box::new(CircleExpert)),
        Some(dir.path().to_path_buf()),
    )
    .unwrap();
    let head = first.train(10).unwrap();
    assert_eq!(first.state.env_steps, 2000);
    drop(first);
    let ckpt = dir.path().join("model_10.ckpt");
    let mut resumed =
        Runner::resume(&ckpt, None, Circle::new(8), Some(Box::new(CircleExpert)), None).unwrap();
    let tail = resumed.train(10).unwrap();

    assert!(
        straight.learner == resumed.learner,
        "networks, optimizer moments or learning rate differ after resume"
    );
    assert!(
        straight.state == resumed.state,
        "run state (RNG, observations, normalizers, replay) differs after resume"
    );
    assert_eq!(comparable(&all), comparable(&[head, tail].concat()));
    assert!(all.iter().any(|l| l.learning_rate != all[0].learning_rate) || all[0].disc_loss > 0.0);

    let text = std::fs::read_to_string(dir.path().join("train.csv")).unwrap();
    assert_eq!(text.lines().count(), 11, "header + 10 rows");
    assert!(text.lines().next().unwrap().contains("term/effort"));
    assert_eq!(std::fs::read_to_string(dir.path().join("train.jsonl")).unwrap().lines().count(), 10);
}

#[test]
fn damaged_or_foreign_checkpoints_are_rejected_with_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let runner = Runner::new(resume_config(), Circle::new(8), Some(Box::new(CircleExpert)), None).unwrap();
    let path = dir.path().join("c.ckpt");
    runner.save_checkpoint(&path).unwrap();
    let ck = physhsi_learn::Checkpoint::load(&path).unwrap();
    assert!(ck.learner == runner.learner && ck.state == runner.state && ck.env_state.is_some());
    let bytes = std::fs::read(&path).unwrap();

    let err = Runner::resume(&path, None, PointReach::new(8, false), None, None).err().unwrap().to_string();
    assert!(err.contains("different env declaration"), "{err}");

    std::fs::write(&path, &bytes[..bytes.len() / 2]).unwrap();
    let err = Runner::resume(&path, None, Circle::new(8), Some(Box::new(CircleExpert)), None)
        .err()
        .unwrap()
        .to_string();
    assert!(err.contains("truncated") && err.contains("c.ckpt"), "{err}");

    let mut flipped = bytes.clone();
    let last = flipped.len() - 1;
    flipped[last] ^= 0x40;
    std::fs::write(&path, &flipped).unwrap();
    let err = Runner::resume(&path, None, Circle::new(8), Some(Box::new(CircleExpert)), None)
        .err()
        .unwrap()
        .to_string();
    assert!(err.contains("checksum"), "{err}");
}

/// Widths above the fixed block sizes (64 neurons, 256 rows) so the products really split.
#[test]
fn training_is_bit_identical_for_one_and_two_threads() {
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let mut cfg = reach_config(CriticKind::Dual, 8);
            cfg.networks.actor_hidden = vec![130, 70];
            cfg.networks.critic_hidden = vec![130, 70];
            let mut reach = Runner::new(cfg, PointReach::new(64, true), None, None).unwrap();
            reach.train(2).unwrap();
            let mut cfg = circle_config(1.0, 9);
            cfg.amp.hidden = vec![130, 70];
            let mut circle = Runner::new(cfg, Circle::new(64), Some(Box::new(CircleExpert)), None).unwrap();
            circle.train(2).unwrap();
            (reach.learner, circle.learner)
        })
    };
    let (one, two) = (run(1), run(2));
    assert!(one.0 == two.0, "PPO learner differs between 1 and 2 threads");
    assert!(one.1 == two.1, "AMP learner differs between 1 and 2 threads");
}

/// A warm start takes the checkpoint's networks and normalizers into a fresh run (iteration 0,
/// fresh optimizer moments, the new config's seed), and refuses other layouts or shapes by name.
#[test]
fn a_warm_start_takes_networks_and_normalizers_into_a_fresh_run() {
    let dir = tempfile::tempdir().unwrap();
    let mut trained =
        Runner::new(resume_config(), Circle::new(8), Some(Box::new(CircleExpert)), None).unwrap();
    trained.train(3).unwrap();
    let path = dir.path().join("c.ckpt");
    trained.save_checkpoint(&path).unwrap();

    let mut next = resume_config();
    next.seed = 5;
    let warm =
        Runner::warm_start(&path, next.clone(), Circle::new(8), Some(Box::new(CircleExpert)), None).unwrap();
    assert!(warm.learner.ac == trained.learner.ac, "actor-critic not taken over");
    assert!(warm.learner.disc == trained.learner.disc, "discriminator not taken over");
    assert!(warm.state.actor_norm == trained.state.actor_norm && warm.state.actor_norm.is_some());
    assert!(warm.state.critic_norm == trained.state.critic_norm);
    assert_eq!((warm.state.iteration, warm.state.env_steps), (0, 0));
    let fresh = Runner::new(next.clone(), Circle::new(8), Some(Box::new(CircleExpert)), None).unwrap();
    assert!(warm.learner.opt == fresh.learner.opt, "optimizer moments must start fresh");
    assert!(warm.learner.ac != fresh.learner.ac);

    let err = Runner::warm_start(&path, next.clone(), PointReach::new(8, false), None, None)
        .err()
        .unwrap()
        .to_string();
    assert!(err.contains("cannot warm-start") && err.contains("actor observation"), "{err}");
    let mut wider = next;
    wider.networks.actor_hidden.push(8);
    let err = Runner::warm_start(&path, wider, Circle::new(8), Some(Box::new(CircleExpert)), None)
        .err()
        .unwrap()
        .to_string();
    assert!(err.contains("learn.networks differ"), "{err}");
}
