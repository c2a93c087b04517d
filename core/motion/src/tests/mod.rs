//! Cross-module unit tests on synthetic clips (library, windows, RSI).

mod library;
mod rsi;
mod windows;

use crate::clip::Clip;
use crate::derived::tests::synthetic_clip;
use crate::library::{ClipSpec, Grounding, LibraryOptions, MotionLib};
use physhsi_math::Vec3;

/// A clip whose joint j moves linearly, q_j(t) = 0.1·(j + 1)·t, and base_height = 0.7.
fn linear_clip(frames: usize) -> Clip {
    let mut c = synthetic_clip(frames, 60.0, Vec3::new(0.5, 0.0, 0.0), Vec3::new(0.0, 0.0, 0.3));
    for i in 0..frames {
        for j in 0..29 {
            c.joint_pos[29 * i + j] = 0.1 * (j + 1) as f32 * i as f32 / 60.0;
        }
    }
    c
}

fn spec(clip: Clip, skill: &str, weight: f32, range: Option<(f32, f32)>) -> ClipSpec {
    ClipSpec {
        clip,
        skill: skill.into(),
        weight,
        rsi_skipped_range: range,
        grounding: Grounding::AnkleClearance { clearance: 0.05 },
    }
}

fn two_skill_lib() -> MotionLib {
    let mut a = linear_clip(120);
    a.name = "a".into();
    let mut b = linear_clip(240);
    b.name = "b".into();
    MotionLib::new(
        vec![spec(a, "walk", 1.0, None), spec(b, "sit", 3.0, Some((100.0, 10000.0)))],
        LibraryOptions::default(),
    )
    .expect("valid library")
}
