//! Proofs that the off-policy learner learns (issue 7, deliverable 2): the point-mass reaching
//! toy solved to the same bound as PPO, and the AMP circle toy imitated with the style reward
//! alone; plus bit-identical training at 1 and 2 threads and a bit-exact resume through a
//! checkpoint and its replay buffer.
//!
//! Bounds (as the PPO toys): reaching — mean goal distance after 24 deterministic steps on 256
//! fresh envs < 0.15; circle — radial and speed errors < 0.25 over steps 10–40, while the
//! same setup with style weight 0 does not circulate (speed error > 0.5).

mod common;

use common::{Circle, CircleExpert, PointReach, circle_config, circle_errors, reach_config, reach_distance};
use physhsi_learn::config::{Algorithm, CriticKind, LearnConfig};
use physhsi_learn::offpolicy::{CriticHead, OffPolicyRunner};
use physhsi_learn::{IterationLog, OffPolicyRunner as Runner};

/// Small off-policy settings for the toys: 1 update per vector step, batch 256.
fn toy(mut c: LearnConfig, head: CriticHead) -> LearnConfig {
    c.algorithm = Algorithm::OffPolicy;
    let o = &mut c.off_policy;
    o.actor_hidden = vec![64, 64];
    o.critic_hidden = vec![64, 64];
    o.head = head;
    o.batch_size = 256;
    o.learning_starts = 10;
    o.buffer_mib = 16;
    o.gamma = 0.95;
    o.disc_updates_per_step = 1.0;
    o.exploration_std = [0.01, 0.3];
    o.updates_per_step = 2.0;
    c.amp.batch_size = 256;
    c.amp.learning_rate = 3e-4;
    c
}

fn reach(head: CriticHead) -> f32 {
    let cfg = toy(reach_config(CriticKind::Single, 4), head);
    let mut runner = Runner::new(cfg, PointReach::new(32, true), None, None).unwrap();
    let logs = runner.train(40).unwrap();
    let dist = reach_distance(&runner.inference_policy(), true);
    println!(
        "{:?}: return first {:.2} last {:.2}, final distance {dist:.3}",
        runner.cfg.off_policy.head,
        logs[0].episode_return,
        logs.last().unwrap().episode_return
    );
    dist
}

#[test]
fn off_policy_solves_point_reaching_with_scalar_and_distributional_critics() {
    let scalar = reach(CriticHead::Scalar);
    let c51 = reach(CriticHead::Distributional { atoms: 51, v_min: -30.0, v_max: 5.0 });
    assert!(scalar < 0.15, "scalar critic: the policy ends {scalar} from the goal");
    assert!(c51 < 0.15, "C51 critic: the policy ends {c51} from the goal");
}

fn circle(style: f32) -> (f32, f32) {
    let head = CriticHead::Distributional { atoms: 51, v_min: -2.0, v_max: 12.0 };
    let mut cfg = toy(circle_config(style, 7), head);
    cfg.amp.objective = physhsi_learn::losses::DiscObjective::LeastSquares;
    cfg.amp.grad_penalty = 0.5;
    let mut runner = Runner::new(cfg, Circle::new(32), Some(Box::new(CircleExpert)), None).unwrap();
    for l in runner.train(50).unwrap().iter().step_by(10) {
        println!(
            "it {:2} style {:.3} D(policy) {:+.3} D(ref) {:+.3} acc {:.2} q {:.2} critic loss {:.3}",
            l.iteration,
            l.reward_style,
            l.disc_logit_policy,
            l.disc_logit_expert,
            l.disc_accuracy,
            l.q_mean,
            l.value_loss
        );
    }
    circle_errors(&runner.inference_policy(), 1234)
}

#[test]
fn off_policy_amp_imitates_the_circle() {
    let (radial, speed) = circle(1.0);
    let (radial0, speed0) = circle(0.0);
    println!(
        "with style: radial {radial:.3} speed {speed:.3}; without: radial {radial0:.3} speed {speed0:.3}"
    );
    assert!(radial < 0.25 && speed < 0.25, "off-policy AMP strays from the circle: {radial}, {speed}");
    assert!(speed0 > 0.5, "without the style reward the policy should not circulate: {speed0}");
}

fn comparable(logs: &[IterationLog]) -> String {
    let mut logs = logs.to_vec();
    for l in &mut logs {
        l.env_steps_per_s = 0.0;
        l.time_split = Default::default();
    }
    serde_json::to_string(&logs).unwrap()
}

fn resume_config() -> LearnConfig {
    let mut c =
        toy(circle_config(0.5, 11), CriticHead::Distributional { atoms: 11, v_min: -2.0, v_max: 10.0 });
    c.steps_per_env = 10;
    c.save_every = 0;
    c.off_policy.batch_size = 64;
    c.amp.batch_size = 64;
    c
}

#[test]
fn resume_through_checkpoint_and_buffer_is_bit_exact_and_threads_do_not_matter() {
    let dir = tempfile::tempdir().unwrap();
    let mut straight =
        OffPolicyRunner::new(resume_config(), Circle::new(8), Some(Box::new(CircleExpert)), None).unwrap();
    let all = straight.train(6).unwrap();
    let mut first = OffPolicyRunner::new(
        resume_config(),
        Circle::new(8),
        Some(Box::new(CircleExpert)),
        Some(dir.path().to_path_buf()),
    )
    .unwrap();
    let a = first.train(3).unwrap();
    let ck = dir.path().join("model_3.ckpt");
    assert!(ck.is_file() && dir.path().join(physhsi_learn::offpolicy::REPLAY_FILE).is_file());
    let mut resumed =
        OffPolicyRunner::resume(&ck, None, Circle::new(8), Some(Box::new(CircleExpert)), None).unwrap();
    let b = resumed.train(3).unwrap();
    assert_eq!(comparable(&all), comparable(&[a, b].concat()), "resumed training diverged");
    assert_eq!(resumed.learner, straight.learner);

    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let mut r =
                OffPolicyRunner::new(resume_config(), Circle::new(8), Some(Box::new(CircleExpert)), None)
                    .unwrap();
            comparable(&r.train(3).unwrap())
        })
    };
    assert_eq!(run(1), run(2), "1 and 2 threads differ");
}
