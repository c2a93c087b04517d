//! The motion library, windows and RSI on the released skill configs, and the canonical format
//! round trip of released clips.

use physhsi_motion::features::AmpLayout;
use physhsi_motion::format::{Expect, read_clip, write_clip};
use physhsi_motion::import::{ImportOptions, clip_from_pt};
use physhsi_motion::joints::g1_joint_names;
use physhsi_motion::library::{LibraryOptions, MotionLib};
use physhsi_motion::pt::read_pt;
use physhsi_motion::rsi::RsiSampler;
use physhsi_motion::skills::SkillConfig;
use physhsi_motion::windows::{WindowConfig, WindowSampler};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

#[test]
fn liedown_library_windows_and_rsi() {
    let assets = physhsi_assets::assets_or_skip!();
    let cfg = SkillConfig::read(&assets.skill_config("liedown")).expect("config");
    let lib = MotionLib::from_skill_config(&cfg, LibraryOptions::official("liedown")).expect("library");
    assert_eq!(lib.num_clips(), 17);
    let sampler = WindowSampler::new(&lib, WindowConfig::release(AmpLayout::LIE_DOWN)).expect("sampler");
    let mut out = Vec::new();
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    sampler.sample(&mut rng, 256, &mut out);
    assert_eq!(out.len(), 256 * 610);
    assert!(out.iter().all(|v| v.is_finite()));
    // Far clamp: the object's horizontal distance never exceeds 1.5 m in any frame.
    for f in out.chunks_exact(61) {
        assert!(f[57].hypot(f[58]) <= 1.5 + 1e-4, "{:?}", &f[57..61]);
    }
    let rsi = RsiSampler::new(&lib, &[("loco", 0.8), ("lieDown", 0.2)]).expect("skills");
    let lie = lib.skill_index("lieDown").expect("skill");
    for _ in 0..500 {
        let r = rsi.sample(&lib, &mut rng);
        let c = lib.lib_clip(r.state.clip);
        if let Some((lo, _)) = c.rsi_skipped_range {
            assert!(r.state.time * 60.0 < lo, "{} at frame {}", c.clip.name, r.state.time * 60.0);
        }
        if r.skill != lie {
            // Re-grounded loco: the lower ankle 5 cm above the floor.
            let ankle = r.state.end_effectors[2].z.min(r.state.end_effectors[3].z);
            assert!((ankle - 0.05).abs() < 0.01, "ankle at {ankle}");
        }
    }
}

#[test]
fn canonical_round_trip_of_a_released_clip_and_checks() {
    let assets = physhsi_assets::assets_or_skip!();
    let a = read_pt(&assets.dataset_dir().join("dataset_carrybox/pickUp/pickup1.pt")).expect("reads");
    let clip = clip_from_pt(&a, &ImportOptions::default()).expect("imports");
    assert_eq!(clip.key_frame("contact"), Some(107));
    assert_eq!(clip.skill.as_deref(), Some("pickUp"));
    let dir = tempfile::tempdir().expect("tmp");
    let path = dir.path().join("pickup1.clip.npz");
    write_clip(&path, &clip).expect("writes");
    let back = read_clip(&path, &Expect { joint_names: Some(g1_joint_names()), fps: Some(60.0) })
        .expect("reads back");
    assert_eq!(back, clip, "round trip is exact (extras are all tensors or ints here)");
    let e = read_clip(&path, &Expect { joint_names: None, fps: Some(50.0) }).unwrap_err().to_string();
    assert!(e.contains("fps 60") && e.contains("50"), "{e}");
    let mut names = g1_joint_names();
    names.swap(3, 4);
    let e = read_clip(&path, &Expect { joint_names: Some(names), fps: None }).unwrap_err().to_string();
    assert!(e.contains("joint 3"), "{e}");
}

#[test]
fn official_stand_up_uses_absolute_pelvis_height() {
    let assets = physhsi_assets::assets_or_skip!();
    let cfg = SkillConfig::read(&assets.skill_config("standup")).expect("config");
    let paper = MotionLib::from_skill_config(&cfg, LibraryOptions::default()).expect("library");
    let official = MotionLib::from_skill_config(&cfg, LibraryOptions::official("standup")).expect("library");
    let i = paper.skills()[paper.skill_index("standup").expect("skill")].clips[0];
    let (p, o) = (&paper.lib_clip(i).clip, &official.lib_clip(i).clip);
    // Official: base_height = pelvis z (after the −0.12 bias); paper: height above the ankles.
    assert!((o.base_height[10] - o.root_pos[3 * 10 + 2]).abs() < 1e-6);
    assert!(
        (p.base_height[10] - o.base_height[10]).abs() > 0.01,
        "{} vs {}",
        p.base_height[10],
        o.base_height[10]
    );
    assert!(official.lib_clip(i).clip.provenance.adjustments.iter().any(|a| a.contains("absolute pelvis z")));
}
