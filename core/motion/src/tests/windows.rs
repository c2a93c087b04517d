use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::*;
use crate::features::AmpLayout;
use crate::windows::{StretchPer, WindowConfig, WindowSampler};

#[test]
fn window_sizes_for_every_layout() {
    let lib = two_skill_lib();
    for (layout, dim) in [
        (AmpLayout::PAPER_SIT_DOWN, 57),
        (AmpLayout::CarryBox, 60),
        (AmpLayout::SIT_DOWN, 61),
        (AmpLayout::LIE_DOWN, 61),
        (AmpLayout::STAND_UP, 61),
        (AmpLayout::StyleLoco, 57),
    ] {
        let cfg = WindowConfig::release(layout);
        assert_eq!(cfg.window_dim(), 10 * dim);
        let s = WindowSampler::new(&lib, cfg).expect("valid");
        let mut out = Vec::new();
        s.sample(&mut ChaCha8Rng::seed_from_u64(1), 7, &mut out);
        assert_eq!(out.len(), 7 * 10 * dim, "{layout:?}");
        assert!(out.iter().all(|v| v.is_finite()));
    }
}

#[test]
fn window_frames_are_policy_steps_times_the_stretch_apart() {
    let lib = two_skill_lib();
    for s in [0.9f32, 1.0, 1.1] {
        let cfg = WindowConfig { stretch: (s, s), ..WindowConfig::release(AmpLayout::StyleLoco) };
        let sampler = WindowSampler::new(&lib, cfg).expect("valid");
        let mut out = Vec::new();
        sampler.sample(&mut ChaCha8Rng::seed_from_u64(5), 50, &mut out);
        for w in out.chunks_exact(570) {
            for k in 1..10 {
                // Joint j (feature 1 + j) moves 0.1·(j+1) rad/s: one step of 0.02·s seconds.
                let j = 4;
                let d = w[k * 57 + 1 + j] - w[(k - 1) * 57 + 1 + j];
                let expect = 0.1 * (j + 1) as f32 * 0.02 * s;
                assert!((d - expect).abs() < 1e-5, "stretch {s}: step {k} moved {d}, expected {expect}");
            }
        }
    }
}

#[test]
fn stretch_per_batch_is_one_factor_and_per_window_varies() {
    let lib = two_skill_lib();
    let step = |w: &[f32]| w[57 + 5] - w[5];
    for (per, expect_one) in [(StretchPer::Batch, true), (StretchPer::Window, false)] {
        let cfg = WindowConfig { stretch_per: per, ..WindowConfig::release(AmpLayout::StyleLoco) };
        let sampler = WindowSampler::new(&lib, cfg).expect("valid");
        let mut out = Vec::new();
        sampler.sample(&mut ChaCha8Rng::seed_from_u64(9), 40, &mut out);
        let steps: Vec<f32> = out.chunks_exact(570).map(step).collect();
        let spread =
            steps.iter().cloned().fold(f32::MIN, f32::max) - steps.iter().cloned().fold(f32::MAX, f32::min);
        assert_eq!(spread < 1e-6, expect_one, "{per:?}: spread {spread}");
    }
}

#[test]
fn same_seed_same_windows() {
    let lib = two_skill_lib();
    let sampler = WindowSampler::new(&lib, WindowConfig::release(AmpLayout::SIT_DOWN)).expect("valid");
    let (mut a, mut b) = (Vec::new(), Vec::new());
    sampler.sample(&mut ChaCha8Rng::seed_from_u64(42), 16, &mut a);
    sampler.sample(&mut ChaCha8Rng::seed_from_u64(42), 16, &mut b);
    assert_eq!(a, b);
    sampler.sample(&mut ChaCha8Rng::seed_from_u64(43), 16, &mut b);
    assert_ne!(a, b);
}
