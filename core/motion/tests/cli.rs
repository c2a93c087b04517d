//! The data commands end to end on released files: import (file, folder, YAML), export, smooth,
//! annotate → split, inspect.

use physhsi_motion::cli::DataCommand;
use physhsi_motion::format::{Expect, read_clip};
use physhsi_motion::npy::read_npz;
use physhsi_motion::pt::read_pt;

#[test]
fn export_writes_every_array_exactly() {
    let assets = physhsi_assets::assets_or_skip!();
    let src = assets.dataset_dir().join("dataset_liedown/lieDown/SAMP+__+Subject+__+lie_down_8_stageII.pt");
    let dir = tempfile::tempdir().expect("tmp");
    let npz = dir.path().join("lie.npz");
    DataCommand::Export { input: src.clone(), npz: npz.clone() }.run().expect("exports");
    let a = read_pt(&src).expect("reads");
    let z = read_npz(&npz, 1 << 30).expect("npz reads");
    for (k, v) in &a.entries {
        match v {
            physhsi_motion::pt::PyValue::Tensor(t) => assert_eq!(z.array(k), Some(t), "{k}"),
            physhsi_motion::pt::PyValue::Float(f) => {
                let t = z.array(k).expect("scalar exported");
                assert_eq!(t.shape(), [] as [usize; 0]);
                assert_eq!(t.as_f64_vec(), Some(vec![*f]));
            }
            physhsi_motion::pt::PyValue::List(l) => {
                assert_eq!(z.array(k).map(|t| t.shape().to_vec()), Some(vec![l.len()]))
            }
            other => panic!("unexpected {k}: {other:?}"),
        }
    }
}

#[test]
fn import_yaml_smooth_annotate_split_inspect() {
    let assets = physhsi_assets::assets_or_skip!();
    let dir = tempfile::tempdir().expect("tmp");
    let out = dir.path().join("clips");
    DataCommand::Import { input: assets.skill_config("standup"), out: out.clone(), skill: None }
        .run()
        .expect("imports");
    let clip_path = out.join("standup/SAMP+__+Subject+__+armchair002_stageII.clip.npz");
    let c = read_clip(&clip_path, &Expect::default()).expect("canonical clip");
    assert_eq!(c.skill.as_deref(), Some("standup"));
    assert!((c.root_pos[0]).abs() < 1e-6 && c.root_pos[1].abs() < 1e-6, "re-centred xy");
    // Stable poses import as pose files.
    let poses = dir.path().join("poses");
    DataCommand::Import {
        input: assets.stable_sit_dir().join("000_box.pt"),
        out: poses.clone(),
        skill: None,
    }
    .run()
    .expect("imports");
    assert!(poses.join("000_box.pose.json").is_file());
    let smooth = dir.path().join("s.clip.npz");
    DataCommand::Smooth { clip: clip_path.clone(), cutoff_hz: 6.0, no_root: false, out: smooth.clone() }
        .run()
        .expect("smooths");
    let carry = assets.dataset_dir().join("dataset_carrybox/carryWith/carrywith1.pt");
    let ann = dir.path().join("a.clip.npz");
    DataCommand::Annotate {
        clip: carry,
        pick_up: 30,
        place: 150,
        size: Some(vec![0.3, 0.3, 0.25]),
        out: ann.clone(),
    }
    .run()
    .expect("annotates");
    let parts = dir.path().join("parts");
    DataCommand::Split { clip: ann.clone(), out_dir: parts.clone(), margin: 0 }.run().expect("splits");
    let put = read_clip(&parts.join("carrywith1_putDown.clip.npz"), &Expect::default()).expect("part");
    assert_eq!(put.stage.as_deref(), Some("putDown"));
    let png = dir.path().join("a.png");
    DataCommand::Inspect { clip: ann, png: Some(png.clone()), json: true }.run().expect("inspects");
    assert!(std::fs::metadata(&png).expect("png").len() > 5000);
    let e = DataCommand::Inspect { clip: dir.path().join("missing.pt"), png: None, json: false }
        .run()
        .unwrap_err()
        .to_string();
    assert!(e.contains("missing.pt"), "{e}");
}
