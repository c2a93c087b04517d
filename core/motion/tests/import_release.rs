//! The importer against the released dataset: every file decodes, and selected tensors are
//! bit-identical to what Python's own `pickle` + `struct` read from the same archives
//! (values printed by `tests/tools/pt_reference.py`, copied here).

use std::path::PathBuf;

use physhsi_motion::import::{ImportOptions, clip_from_pt, is_motion_clip};
use physhsi_motion::pt::{DType, PyValue, Tensor, read_pt};

/// Wrapping u64 sum of the element bit patterns, the sequential f64 sum, first and last bits.
fn fingerprint(t: &Tensor) -> (u64, f64, u64, u64) {
    let bits: Vec<u64> = match t.dtype() {
        DType::F32 => t
            .bytes()
            .chunks_exact(4)
            .map(|c| u64::from(u32::from_le_bytes([c[0], c[1], c[2], c[3]])))
            .collect(),
        DType::F64 => {
            t.bytes().chunks_exact(8).map(|c| u64::from_le_bytes(c.try_into().expect("8 bytes"))).collect()
        }
        other => panic!("unexpected dtype {other:?}"),
    };
    let sum = t.to_f64_vec().expect("float").iter().fold(0.0, |a, b| a + b);
    (bits.iter().fold(0u64, |a, b| a.wrapping_add(*b)), sum, bits[0], bits[bits.len() - 1])
}

fn check(file: &str, key: &str, dtype: DType, shape: &[usize], expect: (u64, f64, u64, u64)) {
    let assets = physhsi_assets::assets_or_skip!();
    let path = assets.dataset_dir().join(file);
    let a = read_pt(&path).expect("file reads");
    let t = a.tensor(key).unwrap_or_else(|| panic!("{file}: no tensor {key}"));
    assert_eq!(t.dtype(), dtype, "{file} {key}");
    assert_eq!(t.shape(), shape, "{file} {key}");
    assert_eq!(fingerprint(t), expect, "{file} {key}");
}

#[test]
fn pickup1_is_bit_identical_to_the_python_reference() {
    let f = "dataset_carrybox/pickUp/pickup1.pt";
    check(f, "base_height", DType::F32, &[192], (203314931102, 121.53725004196167, 0x3f397a36, 0x3f36422c));
    check(f, "base_quat", DType::F32, &[192, 4], (1405856581492, 214.18069599417504, 0xbcd689fb, 0x3f498032));
    check(
        f,
        "joint_position",
        DType::F32,
        &[192, 29],
        (11763094263158, 143.9096745273996, 0x3ea85f3f, 0xbe127aea),
    );
    check(f, "link_position", DType::F32, &[192, 6, 3], (5616839464861, 24.91947398148477, 0x3e09e99a, 0x0));
    check(
        f,
        "box_pos_local",
        DType::F64,
        &[192, 3],
        (165270362740632864, 73.8781836231231, 0x3fe74d86f4de9be0, 0x3fbd71ab709d22b8),
    );
    let assets = physhsi_assets::assets_or_skip!();
    let a = read_pt(&assets.dataset_dir().join(f)).expect("reads");
    assert_eq!(a.get("contact_index"), Some(&PyValue::Int(107)));
    let keys: Vec<&str> = a.entries.iter().map(|(k, _)| k.as_str()).collect();
    assert_eq!(
        keys,
        [
            "base_height",
            "base_position",
            "base_quat",
            "base_linear_velocity",
            "base_angular_velocity",
            "joint_position",
            "joint_velocity",
            "link_position",
            "box_pos_local",
            "contact_index"
        ]
    );
}

#[test]
fn lie_down_float64_tensors_and_scalars_match() {
    let f = "dataset_liedown/lieDown/SAMP+__+Subject+__+lie_down_8_stageII.pt";
    check(
        f,
        "joint_position",
        DType::F64,
        &[496, 29],
        (978811199627984896, 1178.7237819902657, 0xbfc65ab5e0000000, 0x0),
    );
    check(
        f,
        "base_height",
        DType::F64,
        &[496],
        (10939543352744629832, 152.72690350731068, 0x3fe6c63aa2417188, 0xbfaa4f5a7a6f2ed0),
    );
    check(
        f,
        "base_velocity",
        DType::F32,
        &[496, 3],
        (2897938722901, 91.69802337884903, 0x3e520e82, 0xbc537e80),
    );
    let assets = physhsi_assets::assets_or_skip!();
    let a = read_pt(&assets.dataset_dir().join(f)).expect("reads");
    assert_eq!(a.get("chair_height_offset"), Some(&PyValue::Float(-0.06)));
    assert_eq!(a.get("link_angular_velocity"), Some(&PyValue::List(vec![])));
}

#[test]
fn stable_pose_offset_views_match() {
    // These files store views with non-zero storage offsets into one shared storage.
    let f = "stable_sit_pos/000_box.pt";
    check(f, "dof_pos", DType::F32, &[29], (55946165161, 1.248394401744008, 0xbf9d8cfe, 0x3d32aeba));
    check(f, "dof_vel", DType::F32, &[29], (59623937590, -0.46856733434833586, 0xbe229edc, 0xbc575428));
    check(f, "root_states", DType::F32, &[13], (24098207613, 1.412455675075762, 0x3f6e0f8e, 0xba7b7b63));
    check(f, "chair_states", DType::F32, &[13], (7412400024, 1.3496270179748535, 0x3f800000, 0x0));
}

#[test]
fn sit_down_chair_keys_match() {
    let f = "dataset_sitdown/sitDown/SAMP+__+Subject+__+chair_mo003_stageII.pt";
    check(f, "chair_pos", DType::F32, &[534, 3], (2849046709242, 219.89435523748398, 0x3f840f2c, 0x3ef22a8d));
    check(f, "chair_quat", DType::F32, &[4], (6345361518, 0.3054976463317871, 0x3d92faf0, 0x3f36f95a));
}

fn all_pt_files(dir: &std::path::Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).expect("readable dataset dir") {
        let p = e.expect("entry").path();
        if p.is_dir() {
            all_pt_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "pt") {
            out.push(p);
        }
    }
}

#[test]
fn every_released_file_imports_with_its_shapes_and_dtypes() {
    let assets = physhsi_assets::assets_or_skip!();
    let mut files = Vec::new();
    all_pt_files(&assets.dataset_dir(), &mut files);
    assert_eq!(files.len(), 206);
    let (mut clips, mut poses) = (0, 0);
    for f in &files {
        let a = read_pt(f).unwrap_or_else(|e| panic!("{e}"));
        if is_motion_clip(&a) {
            let c = clip_from_pt(&a, &ImportOptions::default()).unwrap_or_else(|e| panic!("{e}"));
            let t = c.frames();
            assert!(t > 100, "{}: {t} frames", f.display());
            for key in ["base_position", "base_quat", "joint_position", "joint_velocity", "link_position"] {
                let s = a.tensor(key).expect("robot key").shape();
                assert_eq!(s[0], t, "{} {key}", f.display());
            }
            assert_eq!(a.tensor("joint_position").expect("key").shape(), [t, 29]);
            assert_eq!(a.tensor("link_position").expect("key").shape(), [t, 6, 3]);
            assert!(matches!(a.tensor("base_quat").expect("key").dtype(), DType::F32));
            // Unknown keys kept: every non-robot key is in the extras.
            assert_eq!(c.extras.len(), a.entries.len() - 6, "{}", f.display());
            let folder = f
                .parent()
                .and_then(|d| d.file_name())
                .map(|d| d.to_string_lossy().into_owned())
                .unwrap_or_default();
            let expected_rule = match folder.as_str() {
                "pickUp" | "carryWith" | "putDown" => Some("carried_box"),
                "loco_direction" => Some("far_target"),
                "sitDown" => Some("chair_from_data"),
                "lieDown" => Some("bed_at_last_frame"),
                "standUp" => Some("stand_up_chair"),
                _ => None,
            };
            assert_eq!(c.object.as_ref().map(|o| o.rule.as_str()), expected_rule, "{}", f.display());
            clips += 1;
        } else {
            let p = physhsi_motion::rsi::StablePose::from_pt(&a).unwrap_or_else(|e| panic!("{e}"));
            assert_eq!(p.joint_pos.len(), 29);
            poses += 1;
        }
    }
    assert_eq!((clips, poses), (70, 136));
}
