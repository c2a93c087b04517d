//! Seated default starts are physically sound: held by the PD law at zero action (the seated
//! default pose), no start blows up within 2 s.

use physhsi_core::Profile;
use physhsi_core::sim::{DefaultPose, G1Model, ModelOptions, SimConfig, StepHealth, World};
use physhsi_core::task::TaskEnv;
use physhsi_core::task::reset::ResetConfig;
use physhsi_task_stand_up::config::StandUpConfig;
use physhsi_task_stand_up::env::StandUpEnv;
use rand::SeedableRng;

#[test]
fn seated_default_starts_hold_without_blowing_up() {
    let Some(assets) = physhsi_assets::for_test("seated_default_starts_hold_without_blowing_up") else {
        return;
    };
    let model = G1Model::load(&assets, &ModelOptions::default()).unwrap();
    let cfg = StandUpConfig::for_profile(Profile::Paper);
    let reset = ResetConfig { default_root_velocity: 0.0, ..ResetConfig::default() };
    let mut blown = Vec::new();
    for seed in 0..24u64 {
        let mut world = World::new(model.clone(), &SimConfig::default()).unwrap();
        world.set_default_pose(&model.default_pose(DefaultPose::Seated));
        let mut env = StandUpEnv::new(cfg.clone(), reset.clone(), None);
        env.build_scene(&mut world).unwrap();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        env.reset(&mut world, &mut rng).unwrap();
        world.reset_delay_buffer();
        let z0 = world.robot().root_pos.z;
        for step in 0..100 {
            if let StepHealth::BlownUp(b) = world.step(&[0.0; 29]) {
                blown.push((seed, step, z0, b));
                break;
            }
        }
    }
    assert!(blown.is_empty(), "{} of 24 seated starts blew up: {blown:?}", blown.len());
}
