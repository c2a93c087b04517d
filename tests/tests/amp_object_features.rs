//! The discriminator's view of the object tasks (issue 7, F1 and F9): the env computes the same
//! features as the motion library for the same state (sit_down), and for sit_down and lie_down
//! in both profiles the object feature does not tell reference from policy windows by itself.

use physhsi_core::Profile;
use physhsi_core::config::parse_set;
use physhsi_core::env::{StepMemory, capture, frame_features};
use physhsi_core::learn::env::VecEnv;
use physhsi_core::learn::linalg::Matrix;
use physhsi_core::motion::features::AmpLayout;
use physhsi_core::run::{RunSettings, build_task};
use physhsi_core::sim::{G1Model, ModelOptions, World};
use physhsi_core::task::reset::exact_state;
use physhsi_core::task::{NUM_JOINTS, Task};
use physhsi_task_lie_down::LieDown;
use physhsi_task_sit_down::SitDown;
use rand::SeedableRng;

fn settings(profile: Profile, extra: &[&str]) -> RunSettings {
    let sets: Vec<_> = extra.iter().map(|s| parse_set(s).unwrap()).collect();
    RunSettings::build(&SitDown, profile, None, &sets).unwrap()
}

/// F9: a reference state written into a world gives, through the env's feature code, the
/// features the motion library computes for it: joints and velocities exactly, and the
/// kinematic quantities (base height, end effectors) within the forward kinematics' agreement
/// with the data (2 cm).
#[test]
fn env_features_equal_the_motion_library_features_of_the_same_state() {
    let Some(assets) = physhsi_assets::for_test("env_features_equal_the_motion_library_features") else {
        return;
    };
    let s = settings(Profile::Paper, &[]);
    let model = G1Model::load(&assets, &ModelOptions::default()).unwrap();
    let ctx = physhsi_core::task::BuildContext {
        profile: s.profile,
        config: &s.task,
        assets: &assets,
        model: &model,
        reset: &s.env.reset,
    };
    let task_build = SitDown.build(&ctx).unwrap();
    let layout = task_build.amp_layout.unwrap();
    assert_eq!(layout, AmpLayout::PAPER_SIT_DOWN);
    let lib = task_build.motion.clone().unwrap();
    let mut world = World::new(model, &s.sim).unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    let names: Vec<(String, usize)> = layout.schema().iter().map(|(n, l)| (n.to_string(), *l)).collect();
    let mut worst: std::collections::BTreeMap<String, f32> = Default::default();
    for _ in 0..40 {
        let clip = lib.sample_clip(&mut rng, None);
        let t = lib.sample_time(&mut rng, clip);
        let state = lib.state(clip, t, true);
        let want = state.features(&layout);
        world.write_robot_state(&exact_state(&state)).unwrap();
        let snap = capture(&world, &StepMemory::at_reset(&world), 0);
        let mut got = vec![0.0; layout.dim()];
        frame_features(&layout, &snap, state.object, None, &mut got).unwrap();
        let mut at = 0;
        for (name, len) in &names {
            let err = (at..at + len).map(|k| (got[k] - want[k]).abs()).fold(0.0f32, f32::max);
            let w = worst.entry(name.clone()).or_default();
            *w = w.max(err);
            at += len;
        }
    }
    println!("largest env − library difference per feature: {worst:?}");
    for (name, err) in &worst {
        let bound = match name.as_str() {
            "h" | "p_ee_b" | "p_obj_b" => 0.02,
            _ => 1e-4,
        };
        assert!(
            *err <= bound,
            "feature `{name}` differs by {err} between env and motion library (bound {bound})"
        );
    }
}

/// The object slice of the newest frame of each window row.
fn object_features(windows: &Matrix, layout: &AmpLayout) -> Vec<[f32; 3]> {
    let frame = layout.dim();
    let mut at = 0;
    let mut off = None;
    for (name, len) in layout.schema() {
        if name == "p_obj_b" {
            off = Some(at);
        }
        at += len;
    }
    let off = off.expect("the layout has an object") + windows.cols - frame;
    (0..windows.rows)
        .map(|i| [windows.row(i)[off], windows.row(i)[off + 1], windows.row(i)[off + 2]])
        .collect()
}

/// Best accuracy of one threshold on `x` separating `a` (label 1) from `b` (label 0), with
/// balanced classes, either direction. Values are compared at 1 cm resolution: the clamp puts
/// far objects at 0.7 m in both, but reference windows are interpolated between data frames,
/// whose clamped directions differ, so they sit a few 10⁻⁵ m below it — a cue no smooth,
/// gradient-penalized discriminator can use.
fn threshold_accuracy(a: &[f32], b: &[f32]) -> f32 {
    let cm = |v: &[f32]| v.iter().map(|x| (x * 100.0).round() / 100.0).collect::<Vec<f32>>();
    let (a, b) = (&cm(a)[..], &cm(b)[..]);
    let mut cuts: Vec<f32> = a.iter().chain(b).copied().collect();
    cuts.sort_by(f32::total_cmp);
    let mut best = 0.5f32;
    for c in cuts {
        let fa = a.iter().filter(|x| **x > c).count() as f32 / a.len() as f32;
        let fb = b.iter().filter(|x| **x > c).count() as f32 / b.len() as f32;
        let acc = 0.5 * (fa + 1.0 - fb);
        best = best.max(acc).max(1.0 - acc);
    }
    best
}

/// F1, for both profiles' layouts of `task`: the object feature of reference windows and of the
/// policy's windows at the start of training (its reset distribution) share their ranges, and a
/// single threshold on the horizontal object distance tells them apart for at most 70 % of
/// windows. `radius` is the layouts' clamp.
fn object_features_overlap(task: &dyn Task, layouts: [(Profile, AmpLayout); 2], radius: f32) {
    let Some(assets) = physhsi_assets::for_test("reference_and_policy_object_features_overlap") else {
        return;
    };
    for (profile, layout) in layouts {
        let sets: Vec<_> =
            ["env.num_envs=256", "env.threads=1"].iter().map(|s| parse_set(s).unwrap()).collect();
        let mut s = RunSettings::build(task, profile, None, &sets).unwrap();
        let mut built = build_task(task, &mut s, &assets).unwrap();
        assert_eq!(built.env.spec().amp_obs.as_ref().map(|a| a.dim()), Some(10 * layout.dim()));
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2);
        let reference = built.expert.as_mut().unwrap().sample(2048, &mut rng).unwrap();
        let n = built.env.num_envs();
        let mut policy = Vec::new();
        for seed in 0..4 {
            built.env.reset(seed).unwrap();
            let out = built.env.step(&Matrix::zeros(n, NUM_JOINTS)).unwrap();
            policy.extend(object_features(out.amp.as_ref().unwrap(), &layout));
        }
        let reference = object_features(&reference, &layout);
        let dist = |v: &[[f32; 3]]| v.iter().map(|p| p[0].hypot(p[1])).collect::<Vec<f32>>();
        let (dr, dp) = (dist(&reference), dist(&policy));
        let max = |v: &[f32]| v.iter().copied().fold(0.0f32, f32::max);
        assert!(
            max(&dr) <= radius + 1e-4 && max(&dp) <= radius + 1e-4,
            "{profile:?}: distances beyond the clamp"
        );
        for k in 0..3 {
            let lo = |v: &[[f32; 3]]| v.iter().map(|p| p[k]).fold(f32::INFINITY, f32::min);
            let hi = |v: &[[f32; 3]]| v.iter().map(|p| p[k]).fold(f32::NEG_INFINITY, f32::max);
            assert!(
                lo(&policy) >= lo(&reference) - 0.3 && hi(&policy) <= hi(&reference) + 0.3,
                "{profile:?}: object axis {k} of the policy [{}, {}] outside the reference [{}, {}]",
                lo(&policy),
                hi(&policy),
                lo(&reference),
                hi(&reference)
            );
        }
        let q = |v: &[f32]| {
            let mut v = v.to_vec();
            v.sort_by(f32::total_cmp);
            [0.1, 0.25, 0.5, 0.75, 0.9].map(|p| v[((v.len() - 1) as f32 * p) as usize])
        };
        println!("{profile:?}: distance quantiles reference {:?} policy {:?}", q(&dr), q(&dp));
        let acc = threshold_accuracy(&dr, &dp);
        println!("{profile:?}: a threshold on the object distance separates {:.1} % of windows", 100.0 * acc);
        assert!(acc <= 0.7, "{profile:?}: the object distance alone separates {acc} of the windows");
    }
}

/// sit_down, clamped at 0.7 m (measured with the clamp: 63 %; without it the loco clips' fake
/// targets lie 10–13 m away and no training chair beyond 7.1 m, so one threshold at 8 m
/// separates ≈ 79 %).
#[test]
fn reference_and_policy_object_features_overlap() {
    let layouts = [(Profile::Paper, AmpLayout::PAPER_SIT_DOWN), (Profile::Official, AmpLayout::SIT_DOWN)];
    object_features_overlap(&SitDown, layouts, 0.7);
}

/// lie_down, clamped at 1.5 m.
#[test]
fn lie_down_reference_and_policy_object_features_overlap() {
    let layouts = [(Profile::Paper, AmpLayout::PAPER_LIE_DOWN), (Profile::Official, AmpLayout::LIE_DOWN)];
    object_features_overlap(&LieDown, layouts, 1.5);
}
