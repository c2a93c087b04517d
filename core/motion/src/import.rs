//! Converting a released `.pt` clip into the canonical [`Clip`]: the six robot keys are required
//! (any float dtype, converted to f32), every other key is kept in [`Clip::extras`], the object
//! comes from an [`ObjectRule`] and `contact_index` becomes the `contact` key frame.

use std::path::Path;

use crate::clip::{Clip, KeyFrame, Provenance};
use crate::joints::{DATA_BODY_NAMES, g1_joint_names};
use crate::objects::ObjectRule;
use crate::pt::{PtArchive, PyValue};

/// Frame rate of the released dataset (`dataset.frame_rate = 60`).
pub const DATA_FPS: f32 = 60.0;

/// The keys every released motion clip has, consumed by the canonical layout.
pub const ROBOT_KEYS: [&str; 6] =
    ["base_position", "base_quat", "base_height", "joint_position", "joint_velocity", "link_position"];

/// Options of [`clip_from_pt`].
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ImportOptions {
    /// Clip name; default: the file stem.
    pub name: Option<String>,
    /// Skill label; default: guessed from the file's folder (`pickUp`, `loco_direction` → `loco`, …).
    pub skill: Option<String>,
    /// Object rule; default: [`ObjectRule::detect`].
    pub rule: Option<ObjectRule>,
    /// Frame rate of the source; default [`DATA_FPS`].
    pub fps: Option<f32>,
}

/// Why a `.pt` could not become a clip; names the file and the key.
#[derive(Debug, thiserror::Error)]
#[error("{path}: {reason}")]
pub struct ImportError {
    /// The source file.
    pub path: String,
    /// What is wrong, naming the key.
    pub reason: String,
}

/// Builds the canonical clip of a released motion file.
pub fn clip_from_pt(archive: &PtArchive, opts: &ImportOptions) -> Result<Clip, ImportError> {
    let path = archive.path.display().to_string();
    let fail = |reason: String| ImportError { path: path.clone(), reason };
    let t = match archive.tensor("base_height") {
        Some(h) => h.shape().first().copied().unwrap_or(0),
        None => {
            return Err(fail(
                "key \"base_height\" is missing or not a tensor; is this a motion clip?".into(),
            ));
        }
    };
    let joints = g1_joint_names();
    let rows = |key: &str, shape: &[usize]| -> Result<Vec<f32>, ImportError> {
        let tensor =
            archive.tensor(key).ok_or_else(|| fail(format!("key {key:?} is missing or not a tensor")))?;
        if tensor.shape() != shape {
            return Err(fail(format!("key {key:?} has shape {:?}, expected {shape:?}", tensor.shape())));
        }
        tensor
            .to_f32_vec()
            .ok_or_else(|| fail(format!("key {key:?} has dtype {}, expected float", tensor.dtype().name())))
    };
    let nb = DATA_BODY_NAMES.len();
    let stem = archive.path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    let mut clip = Clip {
        name: opts.name.clone().unwrap_or(stem),
        fps: opts.fps.unwrap_or(DATA_FPS),
        joint_names: joints.clone(),
        body_names: DATA_BODY_NAMES.iter().map(|s| (*s).to_owned()).collect(),
        root_pos: rows("base_position", &[t, 3])?,
        root_quat: rows("base_quat", &[t, 4])?,
        base_height: rows("base_height", &[t])?,
        joint_pos: rows("joint_position", &[t, joints.len()])?,
        joint_vel: rows("joint_velocity", &[t, joints.len()])?,
        body_pos: rows("link_position", &[t, nb, 3])?,
        object: None,
        skill: opts.skill.clone().or_else(|| guess_skill(&archive.path)),
        stage: None,
        key_frames: Vec::new(),
        provenance: Provenance {
            source: path.clone(),
            source_bytes: std::fs::metadata(&archive.path).map(|m| m.len()).unwrap_or(0),
            source_keys: archive.entries.iter().map(|(k, _)| k.clone()).collect(),
            writer: concat!("physhsi-motion ", env!("CARGO_PKG_VERSION")).to_owned(),
            adjustments: Vec::new(),
        },
        extras: archive.entries.iter().filter(|(k, _)| !ROBOT_KEYS.contains(&k.as_str())).cloned().collect(),
    };
    if let Some(stage) =
        clip.skill.clone().filter(|s| ["pickUp", "carryWith", "putDown"].contains(&s.as_str()))
    {
        clip.stage = Some(stage);
    }
    if let Some(v) = archive.get("contact_index") {
        let idx = v
            .as_i64()
            .ok_or_else(|| fail(format!("key \"contact_index\" is a {}, expected an int", v.kind())))?;
        let frame = usize::try_from(idx).ok().filter(|&f| f < t);
        let frame = frame.ok_or_else(|| fail(format!("key \"contact_index\" = {idx} is outside 0..{t}")))?;
        clip.key_frames.push(KeyFrame { name: "contact".into(), frame });
    }
    let rule = opts.rule.unwrap_or_else(|| ObjectRule::detect(archive));
    rule.apply(archive, &mut clip).map_err(fail)?;
    clip.validate().map_err(|e| fail(e.reason))?;
    Ok(clip)
}

/// Whether a decoded file is a motion clip (has the robot keys) rather than e.g. a stable pose.
pub fn is_motion_clip(archive: &PtArchive) -> bool {
    ROBOT_KEYS.iter().all(|k| matches!(archive.get(k), Some(PyValue::Tensor(_))))
}

/// The release's skill name for a clip from its folder name (`loco_direction` → `loco`, the
/// styleloco folder → `loco`, `standUp` → `standup`, others as they are).
pub fn guess_skill(path: &Path) -> Option<String> {
    let folder = path.parent()?.file_name()?.to_string_lossy().into_owned();
    Some(match folder.as_str() {
        "loco_direction" | "dataset_styleloco" => "loco".to_owned(),
        "standUp" => "standup".to_owned(),
        _ => folder,
    })
}
