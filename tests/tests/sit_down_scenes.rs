//! Where sit_down's default-pose starts put the chair in `in_distribution` mode: at the clip's
//! first frame by default (the paper's in-distribution scene), and later in the clip under the
//! reverse curriculum `task.scene.clip_phase`, never closer than `task.scene.min_distance`; and a
//! reference-start probability outside [0, 1] is refused by name.

use physhsi_core::Profile;
use physhsi_core::config::parse_set;
use physhsi_core::env::{StepMemory, capture};
use physhsi_core::run::RunSettings;
use physhsi_core::sim::{G1Model, ModelOptions, World};
use physhsi_core::task::{BuildContext, Task};
use physhsi_task_sit_down::SitDown;
use physhsi_task_sit_down::rewards::CHAIR;
use rand::SeedableRng;

/// Horizontal pelvis–seat distances after `n` default-pose resets with `extra` settings.
fn chair_distances(assets: &physhsi_assets::Assets, extra: &[&str], n: usize) -> Vec<f32> {
    let mut sets = vec!["task.scene.mode=in_distribution", "task.rsi.reference_probability=0.0"];
    sets.extend_from_slice(extra);
    let sets: Vec<_> = sets.iter().map(|s| parse_set(s).unwrap()).collect();
    let s = RunSettings::build(&SitDown, Profile::Paper, None, &sets).unwrap();
    let model = G1Model::load(assets, &ModelOptions::default()).unwrap();
    let ctx =
        BuildContext { profile: s.profile, config: &s.task, assets, model: &model, reset: &s.env.reset };
    let build = SitDown.build(&ctx).unwrap();
    let mut env = (build.make_env)(0).unwrap();
    let mut world = World::new(model, &s.sim).unwrap();
    env.build_scene(&mut world).unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
    (0..n)
        .map(|_| {
            env.reset(&mut world, &mut rng).unwrap();
            let snap = capture(&world, &StepMemory::at_reset(&world), 0);
            let chair = snap.object(CHAIR).expect("the chair is in the scene");
            (chair.pose.pos - snap.base.pos).xy().norm()
        })
        .collect()
}

#[test]
fn the_reverse_curriculum_places_the_chair_later_in_the_clip_but_never_too_close() {
    let Some(assets) = physhsi_assets::for_test("the_reverse_curriculum_places_the_chair_later") else {
        return;
    };
    // The clip's first frame: the four sitDown clips start 0.5-1.23 m from their chair.
    let start = chair_distances(&assets, &[], 40);
    assert!(start.iter().all(|d| (0.45..1.3).contains(d)), "{start:?}");
    let mean_start = start.iter().sum::<f32>() / start.len() as f32;
    assert!(mean_start > 0.75, "clip starts average {mean_start} m");
    // The last frame is seated: stepped back in 50 ms steps to the first instant 0.5 m away.
    let end = chair_distances(&assets, &["task.scene.clip_phase=[1.0, 1.0]"], 40);
    assert!(end.iter().all(|d| (0.5..0.6).contains(d)), "{end:?}");
    // A closer guard lets the chair come closer.
    let close =
        chair_distances(&assets, &["task.scene.clip_phase=[1.0, 1.0]", "task.scene.min_distance=0.3"], 40);
    assert!(close.iter().all(|d| (0.3..0.4).contains(d)), "{close:?}");
}

/// A reference-start probability outside [0, 1] is an error naming the key and the value.
#[test]
fn a_reference_probability_outside_zero_to_one_is_named() {
    let Some(assets) = physhsi_assets::for_test("a_reference_probability_outside_zero_to_one_is_named")
    else {
        return;
    };
    let sets = [parse_set("task.rsi.reference_probability=1.5").unwrap()];
    let s = RunSettings::build(&SitDown, Profile::Paper, None, &sets).unwrap();
    let model = G1Model::load(&assets, &ModelOptions::default()).unwrap();
    let ctx = BuildContext {
        profile: s.profile,
        config: &s.task,
        assets: &assets,
        model: &model,
        reset: &s.env.reset,
    };
    let err = SitDown.build(&ctx).err().expect("1.5 is no probability").to_string();
    assert!(err.contains("task.rsi.reference_probability") && err.contains("1.5"), "{err}");
}
