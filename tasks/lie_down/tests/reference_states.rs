//! The lieDown clips against the task's own tests: the release's lying end states pass the
//! success test (and their first frames do not), and lieDown clip starts are physically sound
//! (no blow-up within a second).

use physhsi_core::Profile;
use physhsi_core::env::{StepMemory, capture};
use physhsi_core::motion::library::{LibraryOptions, MotionLib};
use physhsi_core::motion::skills::SkillConfig;
use physhsi_core::sim::{G1Model, ModelOptions, SimConfig, StepHealth, World};
use physhsi_core::task::reset::{ResetConfig, exact_state};
use physhsi_core::task::{NUM_JOINTS, TaskEnv};
use physhsi_math::heading;
use physhsi_task_lie_down::config::LieDownConfig;
use physhsi_task_lie_down::env::LieDownEnv;
use physhsi_task_lie_down::scene::BedPlacement;
use physhsi_task_lie_down::stage::{ClipStages, LYING};
use rand::SeedableRng;

/// The state of `clip` at `time` written into a world holding the release's sofa where the
/// clip has its bed; the env's success test on it.
fn success_at(lib: &MotionLib, model: &std::sync::Arc<G1Model>, clip: usize, time: f32) -> bool {
    let state = lib.state(clip, time, true);
    let bed = state.object.expect("lieDown clips carry their bed");
    let mut world = World::new(model.clone(), &SimConfig::default()).unwrap();
    BedPlacement { point: bed.pos, yaw: heading(&bed.rot), size: [1.6, 0.8] }.build(&mut world).unwrap();
    world.write_robot_state(&exact_state(&state)).unwrap();
    let snap = capture(&world, &StepMemory::at_reset(&world), 0);
    let env = LieDownEnv::new(LieDownConfig::for_profile(Profile::Paper), ResetConfig::default(), None);
    env.succeeded(&snap)
}

#[test]
fn the_clips_lying_end_states_pass_the_success_test_and_their_starts_do_not() {
    let Some(assets) = physhsi_assets::for_test("the_clips_lying_end_states_pass_the_success_test") else {
        return;
    };
    let model = G1Model::load(&assets, &ModelOptions::default()).unwrap();
    let skills = SkillConfig::read(&assets.skill_config("liedown")).unwrap();
    let lib = MotionLib::from_skill_config(&skills, LibraryOptions::default()).unwrap();
    let lie = lib.skill_index("lieDown").unwrap();
    let clips: Vec<usize> = (0..lib.clips().len()).filter(|&i| lib.clips()[i].skill == lie).collect();
    assert_eq!(clips.len(), 6, "the release has six lieDown clips");
    for &clip in &clips {
        let end = lib.duration(clip);
        assert!(success_at(&lib, &model, clip, end), "clip {clip}: its last frame fails the success test");
        assert!(!success_at(&lib, &model, clip, 0.0), "clip {clip}: its first frame passes the success test");
    }
}

#[test]
fn lie_down_clip_starts_hold_without_blowing_up() {
    let Some(assets) = physhsi_assets::for_test("lie_down_clip_starts_hold_without_blowing_up") else {
        return;
    };
    let model = G1Model::load(&assets, &ModelOptions::default()).unwrap();
    let skills = SkillConfig::read(&assets.skill_config("liedown")).unwrap();
    let lib = std::sync::Arc::new(MotionLib::from_skill_config(&skills, LibraryOptions::default()).unwrap());
    let rsi = physhsi_core::task::kit::hybrid_rsi::HybridRsi::new(
        lib.clone(),
        "task.rsi.reference_probability",
        1.0,
        &[("loco", 0.0), ("lieDown", 1.0)],
    )
    .unwrap();
    let cfg = LieDownConfig::for_profile(Profile::Paper);
    let lie_skill = lib.skill_index("lieDown").unwrap();
    let clip_stages = ClipStages::new(&cfg.stage, &lib, &model, lie_skill, 0.02);
    let motion = std::sync::Arc::new(physhsi_task_lie_down::env::Motion {
        lie_skill: Some(lie_skill),
        rsi,
        clip_stages,
    });
    let mut blown = Vec::new();
    for seed in 0..24u64 {
        let mut world = World::new(model.clone(), &SimConfig::default()).unwrap();
        let mut env = LieDownEnv::new(cfg.clone(), ResetConfig::default(), Some(motion.clone()));
        env.build_scene(&mut world).unwrap();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        env.reset(&mut world, &mut rng).unwrap();
        world.reset_delay_buffer();
        for step in 0..50 {
            if let StepHealth::BlownUp(b) = world.step(&[0.0; NUM_JOINTS]) {
                blown.push((seed, step, b));
                break;
            }
        }
    }
    assert!(blown.is_empty(), "{} of 24 lieDown starts blew up: {blown:?}", blown.len());
}

/// The paper's stage rule, replayed along the clips: every lieDown clip sits on its bed at some
/// moment, so a start from its last frame begins in the lying stage and one from its first does
/// not.
#[test]
fn every_lie_down_clip_reaches_the_lying_stage() {
    let Some(assets) = physhsi_assets::for_test("every_lie_down_clip_reaches_the_lying_stage") else {
        return;
    };
    let model = G1Model::load(&assets, &ModelOptions::default()).unwrap();
    let skills = SkillConfig::read(&assets.skill_config("liedown")).unwrap();
    let lib = MotionLib::from_skill_config(&skills, LibraryOptions::default()).unwrap();
    let lie = lib.skill_index("lieDown").unwrap();
    let rule = LieDownConfig::for_profile(Profile::Paper).stage;
    let stages = ClipStages::new(&rule, &lib, &model, lie, 0.02);
    for clip in (0..lib.clips().len()).filter(|&i| lib.clips()[i].skill == lie) {
        assert_eq!(stages.tracker_at(&rule, clip, lib.duration(clip)).stage(), LYING, "clip {clip}");
        assert_eq!(stages.tracker_at(&rule, clip, 0.0).stage(), 0, "clip {clip}");
    }
}
