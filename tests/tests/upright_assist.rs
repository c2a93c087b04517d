//! The upright assist (`[env.assist]`, a training aid) acts only while a learner reports
//! training progress inside its schedule: the same sit_down env with zero actions from
//! default-pose starts tips over without a report, stands with a report at the start of the
//! schedule, and tips over again once the report is past its end.

use physhsi_core::learn::env::VecEnv;
use physhsi_core::learn::linalg::Matrix;
use physhsi_tests::{STILL_ENVS, still_sit_down_env};

/// Episodes ended by the task's termination within `steps` control steps of zero actions,
/// after reporting `progress` env steps (`None`: no report, as in evaluation).
fn terminations(assets: &physhsi_assets::Assets, progress: Option<u64>, steps: usize) -> usize {
    let assist = [
        "env.assist.upright_stiffness=300.0",
        "env.assist.upright_damping=5.0",
        "env.assist.full_until_env_steps=1000",
        "env.assist.zero_at_env_steps=2000",
        "task.rsi.reference_probability=0.0",
    ];
    let mut env = still_sit_down_env(assets, &assist);
    env.reset(3).unwrap();
    if let Some(n) = progress {
        env.set_training_progress(n);
    }
    let zero = Matrix::zeros(STILL_ENVS, env.spec().action_dim);
    let mut ended = 0;
    for _ in 0..steps {
        env.step(&zero).unwrap();
        ended += env.last_episode_ends().iter().filter(|e| e.terminated()).count();
    }
    ended
}

#[test]
fn the_assist_holds_the_robot_up_only_within_its_training_schedule() {
    let Some(assets) =
        physhsi_assets::for_test("the_assist_holds_the_robot_up_only_within_its_training_schedule")
    else {
        return;
    };
    // 2 s of zero actions: the passive default pose tips over in ≈ 0.9 s.
    let steps = 100;
    let unreported = terminations(&assets, None, steps);
    let assisted = terminations(&assets, Some(0), steps);
    let past_the_end = terminations(&assets, Some(2000), steps);
    println!(
        "terminations in 2 s: no report {unreported}, at 0 steps {assisted}, at 2000 steps {past_the_end}"
    );
    assert!(unreported >= STILL_ENVS, "without a report every env should fall: {unreported}");
    assert_eq!(assisted, 0, "at full strength no env should fall");
    assert!(past_the_end >= STILL_ENVS, "after the schedule every env should fall: {past_the_end}");
}
