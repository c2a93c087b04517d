//! Batched stepping: thread-count independence and blow-up containment.

use physhsi_math::Vec3;
use physhsi_sim::*;
use rand::{Rng, SeedableRng};
use std::sync::Arc;

fn model() -> Option<Arc<G1Model>> {
    let assets = physhsi_assets::for_test(module_path!())?;
    Some(G1Model::load(&assets, &ModelOptions::default()).unwrap())
}

/// Runs 4 randomized envs for 15 control steps with seeded random actions and returns every
/// env's final joint positions and pelvis position, bit for bit.
fn trajectory(m: &Arc<G1Model>, threads: usize) -> Vec<Vec<u32>> {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    pool.install(|| {
        let mut batch = SimBatch::new(m.clone(), &SimConfig::default(), 4, 7).unwrap();
        batch.randomize(&DomainRandomization::for_profile(Profile::Official), &[0, 1, 2, 3]).unwrap();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        for _ in 0..15 {
            let actions: Vec<JointArray> =
                (0..4).map(|_| std::array::from_fn(|_| rng.random_range(-1.0..1.0))).collect();
            batch.step(&actions).unwrap();
        }
        batch
            .worlds()
            .iter()
            .map(|w| {
                let r = w.robot();
                r.q.iter().chain(r.root_pos.iter()).map(|v| v.to_bits()).collect()
            })
            .collect()
    })
}

#[test]
fn one_seed_gives_identical_trajectories_with_one_and_two_threads() {
    let Some(m) = model() else { return };
    let one = trajectory(&m, 1);
    let two = trajectory(&m, 2);
    assert_eq!(one, two);
    assert_ne!(one[0], one[1], "envs draw different parameters from their own streams");
}

#[test]
fn a_blown_up_env_is_flagged_counted_and_reset() {
    let Some(m) = model() else { return };
    let mut batch = SimBatch::new(m.clone(), &SimConfig::default(), 3, 1).unwrap();
    let mut s = RobotStateWrite {
        root_pos: Vec3::new(0.0, 0.0, 0.8),
        root_rot: physhsi_math::Quat::identity(),
        lin_vel: Vec3::zeros(),
        ang_vel: Vec3::zeros(),
        q: m.default_pose(DefaultPose::Standing),
        qd: [0.0; NUM_JOINTS],
    };
    s.qd[10] = 5.0e3;
    batch.worlds_mut()[1].write_robot_state(&s).unwrap();
    let zero = vec![[0.0; NUM_JOINTS]; 3];
    let h = batch.step(&zero).unwrap();
    assert!(h[0].is_ok() && h[2].is_ok());
    assert!(matches!(h[1], StepHealth::BlownUp(BlowUp::JointVelocity { joint: 10, .. })));
    assert_eq!(batch.stats().blow_ups, 1);
    assert_eq!(batch.stats().blow_ups_by_reason.get("joint_velocity"), Some(&1));
    assert_eq!(batch.stats().env_steps, 3);
    // Reset inside the step: the env is back at the default state and steps normally.
    assert!(batch.worlds()[1].blown_up().is_none());
    assert!((batch.worlds()[1].robot().root_pos.z - 0.8).abs() < 1e-4);
    assert!(batch.step(&zero).unwrap().iter().all(|h| h.is_ok()));
    assert!(batch.step(&zero[..2]).is_err(), "wrong action count is an error");
}

#[test]
fn worlds_and_batches_can_move_between_threads() {
    fn assert_send<T: Send>() {}
    assert_send::<World>();
    assert_send::<SimBatch>();
}
